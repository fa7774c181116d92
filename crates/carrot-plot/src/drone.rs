//! Pictures of a drone's flight over a city (docs/drone.md): the route
//! drawn over the buildings from above, coloured by battery
//! ([`RouteMap`]); the altitude along the route with the buildings under
//! it ([`AltitudeProfile`]); and the city with the drone as terminal text
//! ([`city_text`]).
//!
//! The data is plain ([`CityMap`], [`RoutePoint`]): this crate knows no
//! environment, the caller fills them in (the CLI from `carrot_envs::drone`).

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::colour::{self, Rgb};
use crate::error::PlotError;
use crate::figure::{Figure, PlotLimits};
use crate::term::Paint;

/// A city from above: a grid of obstacle heights with its marked cells.
#[derive(Debug, Clone, PartialEq)]
pub struct CityMap {
    /// Columns.
    pub width: usize,
    /// Rows (row 0 is north, drawn at the top).
    pub height: usize,
    /// Altitude levels of the city (0 is the ground).
    pub levels: usize,
    /// The obstacle height of each cell, row-major: 0 open, 1 a tree or a
    /// one-level building, `levels` or more a building that blocks the column.
    pub heights: Vec<usize>,
    /// Whether each cell is a tree (a low obstacle), row-major (empty: none).
    pub trees: Vec<bool>,
    /// Cells with a letter: the depot `D` and the addresses `a`, `b`, ...
    pub marks: Vec<(usize, usize, char)>,
}

impl CityMap {
    fn check(&self, limits: &PlotLimits) -> Result<(), PlotError> {
        let cells = self.width.saturating_mul(self.height);
        if cells == 0 {
            return Err(PlotError::Empty("the city has no cells"));
        }
        if cells > limits.max_grid_cells {
            return Err(PlotError::OverLimit {
                what: "cells of a city map",
                found: cells,
                max: limits.max_grid_cells,
                setting: "PlotLimits::max_grid_cells",
            });
        }
        if self.heights.len() != cells {
            return Err(PlotError::Shape { what: "city heights", expected: cells, found: self.heights.len() });
        }
        if !self.trees.is_empty() && self.trees.len() != cells {
            return Err(PlotError::Shape { what: "city trees", expected: cells, found: self.trees.len() });
        }
        Ok(())
    }

    fn tree(&self, i: usize) -> bool {
        self.trees.get(i).copied().unwrap_or(false)
    }

    /// The fill of cell `i`: ground, a tree, or a building shaded by height.
    fn fill(&self, i: usize) -> Rgb {
        let h = self.heights[i];
        if self.tree(i) {
            return TREE;
        }
        if h == 0 {
            return GROUND;
        }
        let t = (h.min(self.levels) as f64 / self.levels.max(1) as f64).clamp(0.0, 1.0);
        let grey = (190.0 - 120.0 * t).round() as u8;
        Rgb(grey, grey, grey + 8)
    }

    /// The obstacle height under the point `(x, y)` (0 off the map).
    fn height_at(&self, x: f64, y: f64) -> usize {
        if !(x >= 0.0 && y >= 0.0) {
            return 0;
        }
        let (c, r) = (x as usize, y as usize);
        if c >= self.width || r >= self.height {
            return 0;
        }
        self.heights[r * self.width + c].min(self.levels)
    }
}

/// One point of a route.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoutePoint {
    /// East, in cells (a cell's centre is `i + 0.5`).
    pub x: f64,
    /// South, in cells.
    pub y: f64,
    /// Altitude, in levels.
    pub z: f64,
    /// Battery left, from 0 (empty) to 1 (full).
    pub battery: f64,
}

const GROUND: Rgb = Rgb(246, 243, 234);
const TREE: Rgb = Rgb(120, 180, 110);
const MARK: Rgb = Rgb(30, 120, 255);
/// Most points of a route drawn (longer routes are refused).
pub const MAX_ROUTE_POINTS: usize = 100_000;

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// The colour of a battery level in [0, 1]: red when empty, through yellow, to green when full.
pub fn battery_colour(b: f64) -> Rgb {
    let b = if b.is_nan() { 0.0 } else { b.clamp(0.0, 1.0) };
    let (lo, mid, hi) = ((215.0, 48.0, 39.0), (254.0, 224.0, 80.0), (26.0, 152.0, 80.0));
    let lerp = |p: (f64, f64, f64), q: (f64, f64, f64), t: f64| {
        let m = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
        Rgb(m(p.0, q.0), m(p.1, q.1), m(p.2, q.2))
    };
    if b < 0.5 {
        lerp(lo, mid, b * 2.0)
    } else {
        lerp(mid, hi, (b - 0.5) * 2.0)
    }
}

fn check_route(route: &[RoutePoint]) -> Result<(), PlotError> {
    if route.is_empty() {
        return Err(PlotError::Empty("a route needs at least one point"));
    }
    if route.len() > MAX_ROUTE_POINTS {
        return Err(PlotError::OverLimit {
            what: "points of a route",
            found: route.len(),
            max: MAX_ROUTE_POINTS,
            setting: "drone::MAX_ROUTE_POINTS",
        });
    }
    Ok(())
}

fn font(size: i32) -> TextStyle<'static> {
    TextStyle::from(("sans-serif", size).into_font())
}

fn centred(size: i32, ink: &RGBColor) -> TextStyle<'_> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    font(size).color(ink).pos(Pos::new(HPos::Center, VPos::Center))
}

/// The city from above with the route over it: each leg coloured by the
/// battery left at its end, a dot per step, the start ringed; buildings
/// shaded by height (darker is taller), trees green, the depot and the
/// addresses lettered.
#[derive(Debug, Clone)]
pub struct RouteMap<'a> {
    /// The title.
    pub title: String,
    /// The city.
    pub city: &'a CityMap,
    /// The route, one point per step from the start.
    pub route: &'a [RoutePoint],
}

impl Figure for RouteMap<'_> {
    fn default_size(&self) -> (u32, u32) {
        let cell = (560 / self.city.width.max(self.city.height).max(1)).clamp(16, 72) as u32;
        (cell * self.city.width as u32 + 150, cell * self.city.height as u32 + 70)
    }

    fn draw<DB>(&self, root: &DrawingArea<DB, Shift>, limits: &PlotLimits) -> Result<(), PlotError>
    where
        DB: DrawingBackend,
        DB::ErrorType: 'static,
    {
        let c = self.city;
        c.check(limits)?;
        check_route(self.route)?;
        let (w, h) = root.dim_in_pixel();
        let (ox, oy, bar_w) = (10i32, 40i32, 130i32);
        let cell = (((w as i32 - bar_w - 20) / c.width as i32).min((h as i32 - oy - 20) / c.height as i32)).max(4);
        root.draw(&Text::new(self.title.clone(), (ox, 10), font(20))).map_err(PlotError::draw)?;
        for r in 0..c.height {
            for col in 0..c.width {
                let i = r * c.width + col;
                let (x, y) = (ox + col as i32 * cell, oy + r as i32 * cell);
                let fill = c.fill(i);
                root.draw(&Rectangle::new([(x, y), (x + cell, y + cell)], rgb(fill).filled()))
                    .map_err(PlotError::draw)?;
                root.draw(&Rectangle::new([(x, y), (x + cell, y + cell)], RGBColor(255, 255, 255).stroke_width(1)))
                    .map_err(PlotError::draw)?;
                if c.heights[i] > 0 && !c.tree(i) && cell >= 18 {
                    let label = c.heights[i].to_string();
                    let ink = rgb(colour::ink_on(fill));
                    root.draw(&Text::new(label, (x + cell / 2, y + cell / 2), centred(cell / 3, &ink)))
                        .map_err(PlotError::draw)?;
                }
            }
        }
        for &(col, r, letter) in &c.marks {
            if col < c.width && r < c.height {
                let (x, y) = (ox + col as i32 * cell, oy + r as i32 * cell);
                let t = (cell / 14).max(2);
                root.draw(&Rectangle::new(
                    [(x + t / 2, y + t / 2), (x + cell - t / 2, y + cell - t / 2)],
                    rgb(MARK).stroke_width(t as u32),
                ))
                .map_err(PlotError::draw)?;
                let ink = rgb(MARK);
                root.draw(&Text::new(letter.to_string(), (x + cell / 4, y + cell / 4), centred(cell / 3, &ink)))
                    .map_err(PlotError::draw)?;
            }
        }
        let px = |p: &RoutePoint| {
            let fx = if p.x.is_finite() { p.x.clamp(0.0, c.width as f64) } else { 0.0 };
            let fy = if p.y.is_finite() { p.y.clamp(0.0, c.height as f64) } else { 0.0 };
            (ox + (fx * cell as f64).round() as i32, oy + (fy * cell as f64).round() as i32)
        };
        let stroke = (cell / 8).clamp(2, 8) as u32;
        for leg in self.route.windows(2) {
            let col = rgb(battery_colour(leg[1].battery));
            root.draw(&PathElement::new(vec![px(&leg[0]), px(&leg[1])], col.stroke_width(stroke)))
                .map_err(PlotError::draw)?;
        }
        let dot = (cell / 8).clamp(2, 8);
        for p in self.route {
            root.draw(&Circle::new(px(p), dot, rgb(battery_colour(p.battery)).filled())).map_err(PlotError::draw)?;
        }
        root.draw(&Circle::new(px(&self.route[0]), dot * 2, rgb(MARK).stroke_width(2))).map_err(PlotError::draw)?;
        battery_bar(root, (ox + c.width as i32 * cell + 20, oy), (c.height as i32 * cell).max(60))
    }
}

/// A vertical bar of the battery colours, full at the top.
fn battery_bar<DB>(root: &DrawingArea<DB, Shift>, (x, y): (i32, i32), height: i32) -> Result<(), PlotError>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let steps = 32;
    for k in 0..steps {
        let t = 1.0 - (k as f64 + 0.5) / steps as f64;
        let (y0, y1) = (y + k * height / steps, y + (k + 1) * height / steps);
        root.draw(&Rectangle::new([(x, y0), (x + 16, y1)], rgb(battery_colour(t)).filled()))
            .map_err(PlotError::draw)?;
    }
    root.draw(&Text::new("full", (x + 20, y), font(12))).map_err(PlotError::draw)?;
    root.draw(&Text::new("empty", (x + 20, y + height - 12), font(12))).map_err(PlotError::draw)?;
    root.draw(&Text::new("battery", (x, y + height + 8), font(12))).map_err(PlotError::draw)?;
    Ok(())
}

/// The altitude along the route against the step, over the heights of
/// the obstacles under each point (grey bars), the line coloured by battery.
#[derive(Debug, Clone)]
pub struct AltitudeProfile<'a> {
    /// The title.
    pub title: String,
    /// The city (for the heights under the route).
    pub city: &'a CityMap,
    /// The route, one point per step from the start.
    pub route: &'a [RoutePoint],
}

impl Figure for AltitudeProfile<'_> {
    fn default_size(&self) -> (u32, u32) {
        (900, 360)
    }

    fn draw<DB>(&self, root: &DrawingArea<DB, Shift>, limits: &PlotLimits) -> Result<(), PlotError>
    where
        DB: DrawingBackend,
        DB::ErrorType: 'static,
    {
        let c = self.city;
        c.check(limits)?;
        check_route(self.route)?;
        let steps = (self.route.len() - 1).max(1) as f64;
        let top = c.levels.max(1) as f64;
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 20).into_font())
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5..steps + 0.5, 0.0..top)
            .map_err(PlotError::draw)?;
        chart
            .configure_mesh()
            .x_desc("step")
            .y_desc("altitude (levels)")
            .y_labels(c.levels.max(1) + 1)
            .x_labels(self.route.len().clamp(2, 21))
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| format!("{y:.0}"))
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 15))
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(215, 215, 215))
            .draw()
            .map_err(PlotError::draw)?;
        let buildings = self.route.iter().enumerate().filter_map(|(t, p)| {
            let h = c.height_at(p.x, p.y) as f64;
            (h > 0.0).then(|| {
                let t = t as f64;
                Rectangle::new([(t - 0.45, 0.0), (t + 0.45, h.min(top))], RGBColor(150, 150, 160).filled())
            })
        });
        chart.draw_series(buildings).map_err(PlotError::draw)?;
        let at = |t: usize, p: &RoutePoint| (t as f64, if p.z.is_finite() { p.z.clamp(0.0, top) } else { 0.0 });
        for (t, leg) in self.route.windows(2).enumerate() {
            let col = rgb(battery_colour(leg[1].battery));
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![at(t, &leg[0]), at(t + 1, &leg[1])],
                    col.stroke_width(3),
                )))
                .map_err(PlotError::draw)?;
        }
        chart
            .draw_series(
                self.route
                    .iter()
                    .enumerate()
                    .map(|(t, p)| Circle::new(at(t, p), 4, rgb(battery_colour(p.battery)).filled())),
            )
            .map_err(PlotError::draw)?;
        Ok(())
    }
}

/// The city as text, one character per cell: `.` open, `T` a tree, a
/// digit a building's height (`#` as tall as the city or taller), the
/// depot and addresses by letter, `o` the cells of `route`, and the drone
/// at `drone` (`x`, `y`, altitude): `@` in the air, `^` landed, on a
/// coloured cell when colour is on.
pub fn city_text(
    city: &CityMap,
    route: &[(usize, usize)],
    drone: Option<(usize, usize, usize)>,
    paint: Paint,
    limits: &PlotLimits,
) -> Result<String, PlotError> {
    city.check(limits)?;
    let mut out = String::with_capacity((city.width * 2 + 1) * city.height);
    for r in 0..city.height {
        for col in 0..city.width {
            let i = r * city.width + col;
            let h = city.heights[i];
            let mark = city.marks.iter().find(|m| m.0 == col && m.1 == r).map(|m| m.2);
            let base = match (mark, h) {
                (Some(ch), _) => ch,
                _ if city.tree(i) => 'T',
                (None, 0) => '.',
                (None, h) if h >= city.levels => '#',
                (None, h) => char::from_digit(h.min(9) as u32, 10).unwrap_or('#'),
            };
            let here = drone.filter(|d| d.0 == col && d.1 == r);
            let cell = match here {
                Some((_, _, 0)) => paint.on_bg("^", colour::START),
                Some(_) => paint.on_bg("@", colour::START),
                None if route.contains(&(col, r)) && base == '.' => paint.strong("o", MARK),
                None => base.to_string(),
            };
            out.push_str(&cell);
            out.push(' ');
        }
        out.pop();
        out.push('\n');
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_battery_scale_runs_from_red_to_green() {
        assert_eq!(battery_colour(0.0), Rgb(215, 48, 39));
        assert_eq!(battery_colour(1.0), Rgb(26, 152, 80));
        assert_eq!(battery_colour(f64::NAN), battery_colour(0.0));
    }

    #[test]
    fn the_city_text_marks_the_route_and_the_drone() {
        let city = CityMap {
            width: 3,
            height: 1,
            levels: 3,
            heights: vec![0, 0, 3],
            trees: Vec::new(),
            marks: vec![(0, 0, 'D')],
        };
        let t = city_text(&city, &[(1, 0)], None, Paint::new(false), &PlotLimits::default()).unwrap();
        assert_eq!(t, "D o #\n");
        let t = city_text(&city, &[], Some((1, 0, 2)), Paint::new(false), &PlotLimits::default()).unwrap();
        assert_eq!(t, "D @ #\n");
    }
}
