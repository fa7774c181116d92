//! PNG output decoded (size, not blank, known colours) and SVG output
//! parsed as XML.

mod common;

use carrot_plot::colour::{self, Rgb};
use carrot_plot::compose::{self, Run};
use carrot_plot::{
    render, Band, Curve, EpisodeMetrics, Field, Figure, GridHeatmap, ImageFormat, LinePlot, PlotError, PlotLimits,
    TableHeatmap,
};

struct Png {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Png {
    fn decode(bytes: &[u8]) -> Png {
        let dec = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        buf.truncate(info.buffer_size());
        Png { width: info.width, height: info.height, rgb: buf }
    }
    fn at(&self, x: u32, y: u32) -> Rgb {
        let i = 3 * (y * self.width + x) as usize;
        Rgb(self.rgb[i], self.rgb[i + 1], self.rgb[i + 2])
    }
    fn count(&self, c: Rgb) -> usize {
        self.rgb.chunks(3).filter(|p| p == &[c.0, c.1, c.2]).count()
    }
    fn distinct_colours(&self) -> usize {
        let mut v: Vec<&[u8]> = self.rgb.chunks(3).collect();
        v.sort();
        v.dedup();
        v.len()
    }
}

fn metrics(n: u64, slope: f64, seed: u64) -> Vec<EpisodeMetrics> {
    (0..n)
        .map(|e| EpisodeMetrics {
            episode: e,
            return_: slope * e as f64 + ((e * 7 + seed * 13) % 5) as f64,
            length: 10,
            epsilon: 0.99f64.powi(e as i32).max(0.05),
            alpha: 0.1,
            mean_abs_td: 0.0,
            terminated: true,
            truncated: false,
            greedy_value: None,
            first_action: None,
        })
        .collect()
}

fn runs() -> Vec<Run> {
    let mut v = Vec::new();
    for seed in 0..3 {
        v.push(Run { label: "α = 0.1".into(), metrics: metrics(400, 0.01, seed) });
        v.push(Run { label: "α = 0.5".into(), metrics: metrics(400, 0.02, seed) });
    }
    v
}

fn svg_root_children(bytes: &[u8]) -> usize {
    let text = std::str::from_utf8(bytes).unwrap();
    let doc = roxmltree::Document::parse(text).unwrap();
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.root_element().descendants().filter(|n| n.is_element()).count()
}

#[test]
fn learning_curve_png_has_its_size_and_shows_both_runs_colours() {
    let plot = compose::curves_plot("curves", &runs(), Field::Return, Some(20));
    assert_eq!(plot.curves.len(), 2);
    assert!(plot.curves.iter().all(|c| c.band.is_some()), "three seeds give a band");
    let png = Png::decode(&render(&plot, ImageFormat::Png, Some((640, 400)), &PlotLimits::default()).unwrap());
    assert_eq!((png.width, png.height), (640, 400));
    assert!(png.distinct_colours() > 20, "a blank or flat picture");
    assert!(png.count(Rgb(255, 255, 255)) < (640 * 400) as usize * 95 / 100);
    for i in 0..2 {
        // the lines and the legend swatches are drawn in the run's colour
        assert!(png.count(colour::run_colour(i)) > 200, "run {i} is missing");
    }
}

#[test]
fn learning_curve_svg_is_well_formed_xml_with_labels_and_legend() {
    let plot = compose::curves_plot("curves", &runs(), Field::Return, Some(20));
    let bytes = render(&plot, ImageFormat::Svg, None, &PlotLimits::default()).unwrap();
    assert!(svg_root_children(&bytes) > 50);
    let text = String::from_utf8(bytes).unwrap();
    for needle in ["episode (count)", "return per episode (sum of rewards)", "α = 0.5 (mean of 3 seeds ± 95% CI"] {
        assert!(text.contains(needle), "{needle} is missing");
    }
}

#[test]
fn a_single_run_gets_a_faint_raw_line_under_its_rolling_mean() {
    let one = vec![Run { label: "only".into(), metrics: metrics(100, 0.1, 0) }];
    let plot = compose::curves_plot("one", &one, Field::Return, Some(10));
    assert_eq!((plot.curves.len(), plot.faint.len()), (1, 1));
    assert!(plot.curves[0].band.is_none());
    assert_eq!(plot.curves[0].label, "only (rolling mean, 10 episodes)");
}

#[test]
fn schedule_svg_is_well_formed_xml() {
    let plot = compose::schedules_plot("schedules", &runs());
    assert_eq!(plot.curves.len(), 4);
    let bytes = render(&plot, ImageFormat::Svg, None, &PlotLimits::default()).unwrap();
    assert!(svg_root_children(&bytes) > 20);
}

#[test]
fn value_heatmap_png_paints_the_goal_gold_and_the_hazard_red() {
    let m = common::grid();
    let q = common::solved(&m);
    let (policy, values) = compose::greedy(&q);
    let h = compose::value_heatmap(&m, &q, &policy, &values).unwrap();
    let (w, hgt) = h.default_size();
    let png = Png::decode(&render(&h, ImageFormat::Png, None, &PlotLimits::default()).unwrap());
    assert_eq!((png.width, png.height), (w, hgt));
    // cells start at (10, 40); find the cell size from the layout of the figure
    let cell = ((w as i32 - 130 - 20) / 4).min((hgt as i32 - 40 - 20) / 3) as u32;
    let near_corner =
        |r: usize, c: usize| png.at(10 + c as u32 * cell + 3 + cell / 10, 40 + r as u32 * cell + 3 + cell / 10);
    assert_eq!(near_corner(2, 3), colour::GOAL);
    assert_eq!(near_corner(1, 3), colour::HAZARD);
    assert_eq!(near_corner(1, 1), colour::WALL);
    // the open cell next to the goal has the highest value: the top of the scale
    assert_eq!(near_corner(2, 2), colour::scale(1.0));
    // the start cell is framed in blue
    assert_eq!(png.at(10 + 1, 40 + cell / 2), colour::START);
}

#[test]
fn value_heatmap_svg_has_the_arrows_of_the_optimal_policy() {
    let m = common::grid();
    let q = common::solved(&m);
    let (policy, values) = compose::greedy(&q);
    let h = compose::value_heatmap(&m, &q, &policy, &values).unwrap();
    let bytes = render(&h, ImageFormat::Svg, None, &PlotLimits::default()).unwrap();
    assert!(svg_root_children(&bytes) > 12);
    let text = String::from_utf8(bytes).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let texts: Vec<&str> =
        doc.descendants().filter(|n| n.has_tag_name("text")).filter_map(|n| n.text()).map(str::trim).collect();
    for want in ["→", "↓", "G", "X"] {
        assert!(texts.contains(&want), "{want} missing from {texts:?}");
    }
}

#[test]
fn visit_and_q_table_heatmaps_render_as_png_and_svg() {
    let m = common::grid();
    let q = common::solved(&m);
    let t = TableHeatmap::q_table(&q, "Q");
    let png = Png::decode(&render(&t, ImageFormat::Png, None, &PlotLimits::default()).unwrap());
    assert_eq!((png.width, png.height), t.default_size());
    assert!(png.count(colour::scale(1.0)) > 50, "the largest Q value has the top colour");
    assert!(svg_root_children(&render(&t, ImageFormat::Svg, None, &PlotLimits::default()).unwrap()) > 40);
    let visits: Vec<f64> = (0..m.num_states()).map(|s| s as f64).collect();
    let layout = m.layout().unwrap();
    let v = GridHeatmap {
        title: "visits".into(),
        value_label: "visits".into(),
        layout,
        values: &visits,
        terminal: m.terminal_states(),
        policy: None,
        precision: Some(0),
    };
    assert!(svg_root_children(&render(&v, ImageFormat::Svg, None, &PlotLimits::default()).unwrap()) > 12);
    let png = Png::decode(&render(&v, ImageFormat::Png, None, &PlotLimits::default()).unwrap());
    assert!(png.distinct_colours() > 10);
}

#[test]
fn limits_and_bad_shapes_are_errors_not_panics() {
    let limits = PlotLimits::default();
    let empty = LinePlot::new("t", "y", vec![]);
    assert!(matches!(render(&empty, ImageFormat::Svg, None, &limits), Err(PlotError::Empty(_))));
    let bad = Curve {
        label: "x".into(),
        episodes: vec![0, 1],
        mean: vec![1.0, 2.0],
        band: Some(Band { lo: vec![0.0], hi: vec![1.0, 2.0] }),
    };
    let e = render(&LinePlot::new("t", "y", vec![bad]), ImageFormat::Png, None, &limits).unwrap_err();
    assert!(matches!(e, PlotError::Shape { what: "band lower edge", expected: 2, found: 1 }), "{e}");
    let ok = LinePlot::new("t", "y", vec![Curve::new("a", vec![1.0, 2.0])]);
    let e = render(&ok, ImageFormat::Png, Some((100_000, 10)), &limits).unwrap_err();
    assert!(matches!(e, PlotError::TooLarge { .. }), "{e}");
    let many = LinePlot::new("t", "y", vec![Curve::new("a", vec![1.0]); 33]);
    assert!(matches!(render(&many, ImageFormat::Svg, None, &limits), Err(PlotError::OverLimit { .. })));
    let m = common::grid();
    let short = [0.0; 3];
    let h = GridHeatmap {
        title: "t".into(),
        value_label: "v".into(),
        layout: m.layout().unwrap(),
        values: &short,
        terminal: m.terminal_states(),
        policy: None,
        precision: None,
    };
    let e = render(&h, ImageFormat::Png, None, &limits).unwrap_err();
    assert!(matches!(e, PlotError::Shape { what: "values", .. }), "{e}");
}

#[test]
fn non_finite_values_are_left_out_of_curves_without_failing() {
    let c = Curve::new("nan", vec![1.0, f64::NAN, f64::INFINITY, 2.0]);
    let bytes = render(&LinePlot::new("t", "y", vec![c]), ImageFormat::Svg, None, &PlotLimits::default()).unwrap();
    assert!(svg_root_children(&bytes) > 5);
}

#[test]
fn seed_suffixes_are_dropped_from_labels_so_seeds_group() {
    use std::path::Path;
    assert_eq!(compose::label_of_path(Path::new("out/alpha0.1-seed3.csv")), "alpha0.1");
    assert_eq!(compose::label_of_path(Path::new("q_seed12.jsonl")), "q");
    assert_eq!(compose::label_of_path(Path::new("seedless.csv")), "seedless");
    assert_eq!(compose::label_of_path(Path::new("run-seedX.csv")), "run-seedX");
}

#[test]
fn files_plot_groups_runs_and_adds_aggregated_curves_to_return_plots() {
    use carrot_plot::compose::{files_plot, YAxis};
    use carrot_plot::read::MetricsFile;
    let files = vec![
        ("a".to_string(), MetricsFile::Run(metrics(50, 0.1, 0))),
        ("a".to_string(), MetricsFile::Run(metrics(50, 0.1, 1))),
        ("b".to_string(), MetricsFile::Curves(vec![Curve::new("exp", vec![1.0, 2.0])])),
    ];
    let p = files_plot(files.clone(), YAxis::Field(Field::Return), Some(5), None);
    assert_eq!(p.curves.len(), 2);
    assert!(p.curves[0].band.is_some());
    let s = files_plot(files, YAxis::from_name("schedules").unwrap(), None, None);
    assert_eq!(s.curves.len(), 2, "ε and α of the one configuration");
}

#[test]
fn png_titles_are_drawn_with_the_embedded_font() {
    let m = common::grid();
    let visits = vec![1.0; m.num_states()];
    let fig = |title: &str| GridHeatmap {
        title: title.into(),
        value_label: String::new(),
        layout: m.layout().unwrap(),
        values: &visits,
        terminal: m.terminal_states(),
        policy: None,
        precision: None,
    };
    let dark_in_title = |title: &str| {
        let png = Png::decode(&render(&fig(title), ImageFormat::Png, None, &PlotLimits::default()).unwrap());
        (10..300).flat_map(|x| (8..34).map(move |y| (x, y))).filter(|&(x, y)| png.at(x, y).0 < 100).count()
    };
    assert_eq!(dark_in_title(""), 0);
    assert!(dark_in_title("Value of every cell") > 100, "no glyphs drawn");
}

#[test]
fn a_report_section_holds_the_curves_the_policy_map_and_the_q_table() {
    use carrot_plot::compose::SectionInput;
    use carrot_plot::html::Report;
    let m = common::grid();
    let q = common::solved(&m);
    let s = compose::section(
        SectionInput { title: "t".into(), mdp: Some(&m), q: Some(&q), runs: runs(), ..SectionInput::default() },
        &PlotLimits::default(),
    )
    .unwrap();
    let kinds: Vec<&str> = s.figures.iter().map(|f| f.kind.as_str()).collect();
    assert_eq!(kinds, ["learning-curve", "schedule", "policy-map", "q-table"]);
    assert_eq!(s.env.map.as_deref(), Some("S...\n.#.X\n...G\n"));
    let html = Report { sections: vec![s], ..Report::default() }.to_html();
    for f in ["data-kind=\"policy-map\"><svg", "data-kind=\"learning-curve\"><svg"] {
        assert!(html.contains(f), "{f}");
    }
    assert!(!html.contains("<?xml") && !html.contains("<script"));
}

// ------------------------------------------------------------------- drone

fn small_city() -> carrot_plot::drone::CityMap {
    // docs/drone.md's small map: two full-height buildings at (4, 3) and (4, 5), depot (1, 4), address (7, 4).
    let mut heights = vec![0; 81];
    heights[3 * 9 + 4] = 9;
    heights[5 * 9 + 4] = 9;
    carrot_plot::drone::CityMap {
        width: 9,
        height: 9,
        levels: 3,
        heights,
        trees: Vec::new(),
        marks: vec![(1, 4, 'D'), (7, 4, 'a')],
    }
}

fn straight_route() -> Vec<carrot_plot::drone::RoutePoint> {
    (0..=6)
        .map(|t| carrot_plot::drone::RoutePoint {
            x: 1.5 + t as f64,
            y: 4.5,
            z: if t == 0 || t == 6 { 0.0 } else { 1.0 },
            battery: 1.0 - 0.1 * t as f64,
        })
        .collect()
}

#[test]
fn a_drone_route_png_has_its_size_and_battery_coloured_pixels_along_the_route() {
    use carrot_plot::drone::{battery_colour, RouteMap};
    let (city, route) = (small_city(), straight_route());
    let fig = RouteMap { title: "route".into(), city: &city, route: &route };
    let (w, h) = fig.default_size();
    let png = Png::decode(&render(&fig, ImageFormat::Png, None, &PlotLimits::default()).unwrap());
    assert_eq!((png.width, png.height), (w, h));
    // The layout of the map: cells of `cell` pixels from (10, 40).
    let cell = ((w as i32 - 150) / 9).min((h as i32 - 60) / 9);
    for leg in route.windows(2) {
        // the middle of each leg, on row 4's centre line, is drawn in the battery colour at the leg's end
        let x = 10 + (((leg[0].x + leg[1].x) / 2.0) * cell as f64).round() as u32;
        let y = 40 + (4.5 * cell as f64).round() as u32;
        assert_eq!(png.at(x, y), battery_colour(leg[1].battery), "leg ending at x {}", leg[1].x);
    }
    // off the route, row 1 is open ground
    let ground = png.at(10 + (2.5 * cell as f64) as u32, 40 + (1.5 * cell as f64) as u32);
    assert_ne!(ground, battery_colour(0.9));
    assert!(png.count(battery_colour(0.4)) > 0);
}

#[test]
fn an_altitude_profile_svg_draws_the_building_under_the_route_and_parses() {
    use carrot_plot::drone::{AltitudeProfile, RoutePoint};
    let city = small_city();
    // a route that flies over the building at (4, 3)
    let route: Vec<RoutePoint> =
        (0..5).map(|t| RoutePoint { x: 2.5 + t as f64 * 0.5, y: 3.5, z: 2.0, battery: 0.8 }).collect();
    let fig = AltitudeProfile { title: "altitude".into(), city: &city, route: &route };
    let svg = render(&fig, ImageFormat::Svg, None, &PlotLimits::default()).unwrap();
    assert!(svg_root_children(&svg) > 10);
    let text = String::from_utf8(svg).unwrap();
    // the building's bars, in the building grey, under the points at x >= 4
    assert!(text.matches("#9696A0").count() >= 2, "no building bar");
    let png = Png::decode(&render(&fig, ImageFormat::Png, Some((600, 300)), &PlotLimits::default()).unwrap());
    assert_eq!((png.width, png.height), (600, 300));
    // An empty route and a city past the cap are errors, not pictures.
    let none = AltitudeProfile { title: String::new(), city: &city, route: &[] };
    assert!(matches!(render(&none, ImageFormat::Svg, None, &PlotLimits::default()), Err(PlotError::Empty(_))));
    let tiny = PlotLimits { max_grid_cells: 10, ..PlotLimits::default() };
    assert!(matches!(render(&fig, ImageFormat::Svg, None, &tiny), Err(PlotError::OverLimit { .. })));
}
