//! Figures drawn with plotters, rendered as SVG or PNG by [`render`].
//!
//! * [`LinePlot`]: curves against episodes with bands and a legend:
//!   learning curves (return per episode, rolling means, mean ± 95% CI
//!   across seeds, several runs overlaid) and ε/α schedules.
//! * [`GridHeatmap`]: a value per grid cell, coloured by value, with the
//!   policy's arrows (a value heatmap) or without (a state-visit heatmap).
//! * [`TableHeatmap`]: a table of values coloured by value, such as a
//!   Q-table with its greedy actions framed, or state-action visit counts.
//!
//! Text is drawn with DejaVu Sans, embedded in the program: PNGs need no
//! system fonts. Sizes and counts are bounded by [`PlotLimits`].

use std::sync::Once;

use carrot_core::{GridLayout, QTable};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::colour::{self, Rgb};
use crate::data::Curve;
use crate::error::PlotError;
use crate::grid::{self, Kind, PolicyView};

/// Default cap on a picture's width and height, in pixels.
pub const MAX_SIDE: u32 = 8192;
/// Default cap on the curves of one plot.
pub const MAX_CURVES: usize = 32;
/// Default number of points a curve is averaged down to before drawing.
pub const MAX_POINTS: usize = 2000;
/// Default cap on the rows of a table heatmap.
pub const MAX_TABLE_ROWS: usize = 1024;
/// Default cap on the cells of a grid heatmap.
pub const MAX_GRID_CELLS: usize = 10_000;

/// Bounds on what a figure may draw; raise the fields for larger pictures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlotLimits {
    /// Width and height, in pixels ([`MAX_SIDE`]).
    pub max_side: u32,
    /// Curves in one plot ([`MAX_CURVES`]).
    pub max_curves: usize,
    /// Points drawn per curve; longer curves are averaged down ([`MAX_POINTS`]).
    pub max_points: usize,
    /// Rows of a table heatmap ([`MAX_TABLE_ROWS`]).
    pub max_table_rows: usize,
    /// Cells of a grid heatmap ([`MAX_GRID_CELLS`]).
    pub max_grid_cells: usize,
}

impl Default for PlotLimits {
    fn default() -> PlotLimits {
        PlotLimits {
            max_side: MAX_SIDE,
            max_curves: MAX_CURVES,
            max_points: MAX_POINTS,
            max_table_rows: MAX_TABLE_ROWS,
            max_grid_cells: MAX_GRID_CELLS,
        }
    }
}

/// The file format of a picture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageFormat {
    /// Scalable vector graphics (text as text).
    Svg,
    /// A PNG bitmap (RGB, 8 bits).
    Png,
}

impl ImageFormat {
    /// The format a path's extension names (`.svg` or `.png`).
    pub fn of_path(path: &std::path::Path) -> Option<ImageFormat> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "svg" => Some(ImageFormat::Svg),
            "png" => Some(ImageFormat::Png),
            _ => None,
        }
    }

    /// [`ImageFormat::of_path`], or [`PlotError::UnknownImageFormat`] naming `path`.
    pub fn for_path(path: &std::path::Path) -> Result<ImageFormat, PlotError> {
        ImageFormat::of_path(path).ok_or_else(|| PlotError::UnknownImageFormat(path.display().to_string()))
    }
}

/// Something that can be drawn.
pub trait Figure {
    /// The size it is drawn at unless asked otherwise, in pixels.
    fn default_size(&self) -> (u32, u32);
    /// Draw on `root`, which is white.
    fn draw<DB>(&self, root: &DrawingArea<DB, Shift>, limits: &PlotLimits) -> Result<(), PlotError>
    where
        DB: DrawingBackend,
        DB::ErrorType: 'static;
}

const FONT: &str = "sans-serif";

fn register_fonts() {
    static FONTS: Once = Once::new();
    FONTS.call_once(|| {
        // The embedded fonts are valid TrueType; a failure would only leave text out.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
    });
}

/// Draw `figure` as `format` at `size` (its default size when `None`).
/// SVG comes back as UTF-8 text.
pub fn render<F: Figure>(
    figure: &F,
    format: ImageFormat,
    size: Option<(u32, u32)>,
    limits: &PlotLimits,
) -> Result<Vec<u8>, PlotError> {
    register_fonts();
    let (w, h) = size.unwrap_or_else(|| figure.default_size());
    if w > limits.max_side || h > limits.max_side || w == 0 || h == 0 {
        return Err(PlotError::TooLarge { width: w, height: h, max: limits.max_side });
    }
    match format {
        ImageFormat::Svg => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, (w, h)).into_drawing_area();
                root.fill(&WHITE).map_err(PlotError::draw)?;
                figure.draw(&root, limits)?;
                root.present().map_err(PlotError::draw)?;
            }
            Ok(text.into_bytes())
        }
        ImageFormat::Png => {
            let mut pixels = vec![0u8; w as usize * h as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut pixels, (w, h)).into_drawing_area();
                root.fill(&WHITE).map_err(PlotError::draw)?;
                figure.draw(&root, limits)?;
                root.present().map_err(PlotError::draw)?;
            }
            let mut out = Vec::new();
            let mut enc = png::Encoder::new(&mut out, w, h);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut writer = enc.write_header()?;
            writer.write_image_data(&pixels)?;
            writer.finish()?;
            Ok(out)
        }
    }
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

fn padded(lo: f64, hi: f64) -> (f64, f64) {
    // The axis's span must stay finite (1e308 - -1e308 is inf, and an
    // infinite axis never finishes its ticks): values past a quarter of
    // f64::MAX are drawn at the edge.
    const EDGE: f64 = f64::MAX / 4.0;
    let (lo, hi) = (lo.clamp(-EDGE, EDGE), hi.clamp(-EDGE, EDGE));
    if hi > lo {
        let pad = (hi - lo) * 0.05;
        (lo - pad, hi + pad)
    } else {
        (lo - 1.0, hi + 1.0)
    }
}

/// Curves against episodes.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    /// The title.
    pub title: String,
    /// The x-axis label, with units.
    pub x_label: String,
    /// The y-axis label, with units.
    pub y_label: String,
    /// The curves, each with a legend entry and its band.
    pub curves: Vec<Curve>,
    /// Raw series drawn faintly under the curves, without legend entries:
    /// `faint[i]` takes the colour of `curves[i]` (say, the return of each
    /// episode under its rolling mean).
    pub faint: Vec<Curve>,
}

impl LinePlot {
    /// A plot titled `title` of `curves` against episodes, with `y_label`.
    pub fn new(title: impl Into<String>, y_label: impl Into<String>, curves: Vec<Curve>) -> LinePlot {
        LinePlot {
            title: title.into(),
            x_label: "episode (count)".into(),
            y_label: y_label.into(),
            curves,
            faint: Vec::new(),
        }
    }
}

fn points(c: &Curve, ys: &[f64]) -> Vec<(f64, f64)> {
    c.episodes.iter().zip(ys).filter(|(_, y)| y.is_finite()).map(|(&x, &y)| (x as f64, y)).collect()
}

/// A line plot's size when none is asked for, in pixels (`carrot plot
/// --width`, `--height`).
pub const LINE_PLOT_SIZE: (u32, u32) = (900, 540);

impl Figure for LinePlot {
    fn default_size(&self) -> (u32, u32) {
        LINE_PLOT_SIZE
    }

    fn draw<DB>(&self, root: &DrawingArea<DB, Shift>, limits: &PlotLimits) -> Result<(), PlotError>
    where
        DB: DrawingBackend,
        DB::ErrorType: 'static,
    {
        if self.curves.is_empty() {
            return Err(PlotError::Empty("a line plot needs at least one curve"));
        }
        if self.curves.len() > limits.max_curves {
            return Err(PlotError::OverLimit {
                what: "curves in one plot",
                found: self.curves.len(),
                max: limits.max_curves,
                setting: "PlotLimits::max_curves",
            });
        }
        let prep = |cs: &[Curve]| -> Result<Vec<Curve>, PlotError> {
            cs.iter().map(|c| c.check().map(|()| c.downsampled(limits.max_points))).collect()
        };
        let (curves, faint) = (prep(&self.curves)?, prep(&self.faint)?);
        let all = || curves.iter().chain(&faint);
        let (x0, x1) = colour::finite_range(all().flat_map(|c| c.episodes.iter().map(|&e| e as f64)));
        let x1 = if x1 > x0 { x1 } else { x0 + 1.0 };
        let (y0, y1) = padded_range(all());
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FONT, 22).into_font())
            .margin(14)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(PlotError::draw)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| format!("{}", (y * 1000.0).round() / 1000.0 + 0.0))
            .y_desc(&self.y_label)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(215, 215, 215))
            .draw()
            .map_err(PlotError::draw)?;
        for (i, c) in faint.iter().enumerate() {
            let col = rgb(colour::run_colour(i)).mix(0.25);
            chart.draw_series(LineSeries::new(points(c, &c.mean), col.stroke_width(1))).map_err(PlotError::draw)?;
        }
        for (i, c) in curves.iter().enumerate() {
            let col = rgb(colour::run_colour(i));
            if let Some(b) = &c.band {
                let mut edge = points(c, &b.lo);
                edge.extend(points(c, &b.hi).into_iter().rev());
                chart
                    .draw_series(std::iter::once(Polygon::new(edge, col.mix(0.18).filled())))
                    .map_err(PlotError::draw)?;
            }
            let series =
                chart.draw_series(LineSeries::new(points(c, &c.mean), col.stroke_width(2))).map_err(PlotError::draw)?;
            if !c.label.is_empty() {
                series
                    .label(c.label.as_str())
                    .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 18, y + 5)], col.filled()));
            }
        }
        if curves.iter().any(|c| !c.label.is_empty()) {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerRight)
                .background_style(WHITE.mix(0.9))
                .border_style(RGBColor(160, 160, 160))
                .label_font((FONT, 14))
                .draw()
                .map_err(PlotError::draw)?;
        }
        Ok(())
    }
}

fn padded_range<'a>(curves: impl Iterator<Item = &'a Curve>) -> (f64, f64) {
    let (lo, hi) = colour::finite_range(curves.flat_map(|c| {
        let band = c.band.iter().flat_map(|b| b.lo.iter().chain(&b.hi));
        c.mean.iter().chain(band).copied()
    }));
    padded(lo, hi)
}

/// A value per cell of a grid: coloured by value, with the policy's
/// arrows when there is one. Walls are dark grey, goals gold and hazards
/// red; the start cell has a blue frame.
#[derive(Debug, Clone)]
pub struct GridHeatmap<'a> {
    /// The title.
    pub title: String,
    /// What the values are, with units (the colour bar's label).
    pub value_label: String,
    /// The grid.
    pub layout: &'a GridLayout,
    /// One value per state.
    pub values: &'a [f64],
    /// Which states are terminal.
    pub terminal: &'a [bool],
    /// The policy to draw, if any.
    pub policy: Option<PolicyView<'a>>,
    /// Digits after the point of the values written in the cells (`None`: none written).
    pub precision: Option<usize>,
}

impl Figure for GridHeatmap<'_> {
    fn default_size(&self) -> (u32, u32) {
        let cell = (560 / self.layout.cols.max(self.layout.rows).max(1)).clamp(24, 96) as u32;
        (cell * self.layout.cols as u32 + 150, cell * self.layout.rows as u32 + 70)
    }

    fn draw<DB>(&self, root: &DrawingArea<DB, Shift>, limits: &PlotLimits) -> Result<(), PlotError>
    where
        DB: DrawingBackend,
        DB::ErrorType: 'static,
    {
        let marks = grid::marks(self.layout, self.terminal, self.policy, limits.max_grid_cells)?;
        grid::check(self.layout, &[("values", self.values.len())], limits.max_grid_cells)?;
        let (rows, cols) = (self.layout.rows, self.layout.cols);
        if rows == 0 || cols == 0 {
            return Err(PlotError::Empty("the grid has no cells"));
        }
        let scaled = |m: &grid::Mark| m.state.filter(|_| matches!(m.kind, Kind::Open | Kind::Start));
        let (lo, hi) = colour::finite_range(marks.iter().filter_map(scaled).map(|s| self.values[s]));
        let (w, h) = root.dim_in_pixel();
        let title_h = 40i32;
        let bar_w = 130i32;
        let cell = (((w as i32 - bar_w - 20) / cols as i32).min((h as i32 - title_h - 20) / rows as i32)).max(4);
        let (ox, oy) = (10i32, title_h);
        root.draw(&Text::new(self.title.clone(), (ox, 10), (FONT, 20).into_font())).map_err(PlotError::draw)?;
        for (i, m) in marks.iter().enumerate() {
            let (r, c) = ((i / cols) as i32, (i % cols) as i32);
            let (x, y) = (ox + c * cell, oy + r * cell);
            let v = m.state.map(|s| self.values[s]);
            let fill = match m.kind {
                Kind::Wall => colour::WALL,
                Kind::Goal => colour::GOAL,
                Kind::Hazard => colour::HAZARD,
                Kind::Open | Kind::Start => colour::scale(colour::unit(v.unwrap_or(lo), lo, hi)),
            };
            root.draw(&Rectangle::new([(x, y), (x + cell, y + cell)], rgb(fill).filled())).map_err(PlotError::draw)?;
            root.draw(&Rectangle::new([(x, y), (x + cell, y + cell)], RGBColor(255, 255, 255).stroke_width(1)))
                .map_err(PlotError::draw)?;
            let ink = rgb(colour::ink_on(fill));
            let centre = |size: i32| {
                TextStyle::from((FONT, size).into_font()).color(&ink).pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                ))
            };
            if m.kind == Kind::Start {
                let t = (cell / 16).max(2);
                root.draw(&Rectangle::new(
                    [(x + t / 2, y + t / 2), (x + cell - t / 2, y + cell - t / 2)],
                    rgb(colour::START).stroke_width(t as u32),
                ))
                .map_err(PlotError::draw)?;
            }
            let label = match (m.kind, m.symbol) {
                (Kind::Wall, _) => None,
                (Kind::Goal | Kind::Hazard, _) => Some(m.letter.to_string()),
                (_, Some(sym)) => Some(sym.to_string()),
                (_, None) => None,
            };
            let value_text = self.precision.zip(v).filter(|_| matches!(m.kind, Kind::Open | Kind::Start));
            let (label_y, value_y) = if value_text.is_some() && label.is_some() {
                (y + cell * 2 / 5, y + cell * 3 / 4)
            } else {
                (y + cell / 2, y + cell / 2)
            };
            if let Some(l) = label {
                root.draw(&Text::new(l, (x + cell / 2, label_y), centre((cell * 2 / 5).max(6))))
                    .map_err(PlotError::draw)?;
            }
            if let Some((p, v)) = value_text {
                root.draw(&Text::new(format!("{v:.p$}"), (x + cell / 2, value_y), centre((cell / 5).max(6))))
                    .map_err(PlotError::draw)?;
            }
        }
        colour_bar(root, (ox + cols as i32 * cell + 20, oy), (rows as i32 * cell).max(60), lo, hi, &self.value_label)
    }
}

/// A vertical colour bar from `lo` (bottom) to `hi` (top) with its label.
fn colour_bar<DB>(
    root: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    height: i32,
    lo: f64,
    hi: f64,
    label: &str,
) -> Result<(), PlotError>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let steps = 32;
    for k in 0..steps {
        let t = 1.0 - (k as f64 + 0.5) / steps as f64;
        let (y0, y1) = (y + k * height / steps, y + (k + 1) * height / steps);
        root.draw(&Rectangle::new([(x, y0), (x + 16, y1)], rgb(colour::scale(t)).filled())).map_err(PlotError::draw)?;
    }
    let style = TextStyle::from((FONT, 12).into_font());
    root.draw(&Text::new(format_tick(hi), (x + 20, y), style.clone())).map_err(PlotError::draw)?;
    root.draw(&Text::new(format_tick(lo), (x + 20, y + height - 12), style.clone())).map_err(PlotError::draw)?;
    let words = wrap(label, 16);
    for (i, line) in words.iter().enumerate() {
        root.draw(&Text::new(line.clone(), (x, y + height + 8 + 14 * i as i32), style.clone()))
            .map_err(PlotError::draw)?;
    }
    Ok(())
}

fn format_tick(v: f64) -> String {
    if v.abs() >= 1000.0 || (v != 0.0 && v.abs() < 0.01) {
        format!("{v:.2e}")
    } else {
        format!("{v:.2}")
    }
}

fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split_whitespace() {
        match lines.last_mut() {
            Some(l) if l.chars().count() + 1 + word.chars().count() <= width => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// A table of values coloured by value: rows by columns, with one framed
/// cell per row (such as the greedy action of a Q-table).
#[derive(Debug, Clone)]
pub struct TableHeatmap<'a> {
    /// The title.
    pub title: String,
    /// What the values are, with units.
    pub value_label: String,
    /// Row names.
    pub row_names: &'a [String],
    /// Column names.
    pub col_names: &'a [String],
    /// Values, row-major.
    pub values: &'a [f64],
    /// The framed column of each row, if any.
    pub marked: Vec<Option<usize>>,
    /// Digits after the point written in the cells (`None`: none written).
    pub precision: Option<usize>,
}

impl<'a> TableHeatmap<'a> {
    /// A Q-table with each row's greedy action framed (ties to the first).
    pub fn q_table(q: &'a QTable, title: impl Into<String>) -> TableHeatmap<'a> {
        TableHeatmap {
            title: title.into(),
            value_label: "Q(s, a): expected return".into(),
            row_names: q.row_names(),
            col_names: q.action_names(),
            values: q.values(),
            marked: (0..q.rows()).map(|s| Some(q.greedy_first(s))).collect(),
            precision: Some(2),
        }
    }
}

impl Figure for TableHeatmap<'_> {
    fn default_size(&self) -> (u32, u32) {
        let rows = self.row_names.len().max(1) as u32;
        let row_h = (600 / rows).clamp(6, 28);
        let cols = self.col_names.len().max(1) as u32;
        (140 + cols * 80 + 150, 90 + rows * row_h)
    }

    fn draw<DB>(&self, root: &DrawingArea<DB, Shift>, limits: &PlotLimits) -> Result<(), PlotError>
    where
        DB: DrawingBackend,
        DB::ErrorType: 'static,
    {
        let (nr, nc) = (self.row_names.len(), self.col_names.len());
        if nr > limits.max_table_rows {
            return Err(PlotError::OverLimit {
                what: "table rows",
                found: nr,
                max: limits.max_table_rows,
                setting: "PlotLimits::max_table_rows",
            });
        }
        if nr == 0 || nc == 0 {
            return Err(PlotError::Empty("the table has no cells"));
        }
        if self.values.len() != nr * nc {
            return Err(PlotError::Shape { what: "table values", expected: nr * nc, found: self.values.len() });
        }
        let (lo, hi) = colour::finite_range(self.values.iter().copied());
        let (w, h) = root.dim_in_pixel();
        let (left, top, bar_w) = (140i32, 70i32, 150i32);
        let cw = ((w as i32 - left - bar_w) / nc as i32).max(4);
        let rh = ((h as i32 - top - 20) / nr as i32).max(2);
        root.draw(&Text::new(self.title.clone(), (10, 10), (FONT, 20).into_font())).map_err(PlotError::draw)?;
        let anchor = |h| plotters::style::text_anchor::Pos::new(h, plotters::style::text_anchor::VPos::Center);
        use plotters::style::text_anchor::HPos;
        let head = TextStyle::from((FONT, 14).into_font()).pos(anchor(HPos::Center));
        for (a, name) in self.col_names.iter().enumerate() {
            root.draw(&Text::new(name.clone(), (left + a as i32 * cw + cw / 2, top - 14), head.clone()))
                .map_err(PlotError::draw)?;
        }
        let font = (rh * 3 / 5).clamp(6, 14);
        let row_style = TextStyle::from((FONT, font).into_font()).pos(anchor(HPos::Right));
        let show_values = self.precision.filter(|_| rh >= 12 && cw >= 40);
        for (s, name) in self.row_names.iter().enumerate() {
            let y = top + s as i32 * rh;
            if rh >= 8 {
                root.draw(&Text::new(name.clone(), (left - 6, y + rh / 2), row_style.clone()))
                    .map_err(PlotError::draw)?;
            }
            for a in 0..nc {
                let v = self.values[s * nc + a];
                let fill = colour::scale(colour::unit(v, lo, hi));
                let x = left + a as i32 * cw;
                root.draw(&Rectangle::new([(x, y), (x + cw, y + rh)], rgb(fill).filled())).map_err(PlotError::draw)?;
                if self.marked.get(s).copied().flatten() == Some(a) {
                    let t = (rh / 8).clamp(1, 3);
                    root.draw(&Rectangle::new(
                        [(x + t / 2, y + t / 2), (x + cw - t / 2 - 1, y + rh - t / 2 - 1)],
                        RGBColor(230, 30, 30).stroke_width(t as u32),
                    ))
                    .map_err(PlotError::draw)?;
                }
                if let Some(p) = show_values {
                    let ink = rgb(colour::ink_on(fill));
                    let style = TextStyle::from((FONT, font).into_font()).color(&ink).pos(anchor(HPos::Center));
                    root.draw(&Text::new(format!("{v:.p$}"), (x + cw / 2, y + rh / 2), style))
                        .map_err(PlotError::draw)?;
                }
            }
        }
        colour_bar(root, (left + nc as i32 * cw + 20, top), (nr as i32 * rh).clamp(60, 400), lo, hi, &self.value_label)
    }
}
