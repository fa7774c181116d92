//! Figures and report sections put together from a model, a Q-table and
//! the metrics of runs: what `carrot plot`, `carrot learn --plot` and
//! `carrot report` draw.

use carrot_core::{Mdp, QTable};

use crate::data::{default_window, Curve, EpisodeMetrics, Field};
use crate::error::PlotError;
use crate::figure::{render, GridHeatmap, ImageFormat, LinePlot, PlotLimits, TableHeatmap};
use crate::grid::PolicyView;
use crate::html::{EnvSummary, FigureSvg, Section};

/// One run's metrics and its label; runs that share a label are seeds of
/// one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// The configuration's label (the legend entry).
    pub label: String,
    /// Its episodes.
    pub metrics: Vec<EpisodeMetrics>,
}

fn groups(runs: &[Run]) -> Vec<(&str, Vec<&[EpisodeMetrics]>)> {
    let mut out: Vec<(&str, Vec<&[EpisodeMetrics]>)> = Vec::new();
    for r in runs {
        match out.iter_mut().find(|g| g.0 == r.label) {
            Some(g) => g.1.push(&r.metrics),
            None => out.push((&r.label, vec![&r.metrics])),
        }
    }
    out
}

/// `field` against episodes, one curve per configuration, smoothed by a
/// rolling mean of `window` episodes (the default window when `None`). A
/// single run is also drawn faintly per episode under its rolling mean;
/// several seeds of one configuration become the mean of their rolling
/// means, with a band of mean ± 95% CI across seeds.
pub fn curves_plot(title: &str, runs: &[Run], field: Field, window: Option<usize>) -> LinePlot {
    let mut plot = LinePlot::new(title, field.axis_label(), Vec::new());
    let longest = runs.iter().map(|r| r.metrics.len()).max().unwrap_or(0);
    let w = window.unwrap_or_else(|| default_window(longest));
    let gs = groups(runs);
    let single = gs.iter().all(|g| g.1.len() == 1);
    for (label, seeds) in &gs {
        let raw: Vec<Curve> = seeds.iter().map(|m| Curve::of_field(*label, m, field)).collect();
        let smooth: Vec<Curve> = raw.iter().map(|c| c.rolling(w)).collect();
        let mut c = Curve::across(*label, &smooth);
        let suffix = match (seeds.len(), w > 1) {
            (1, true) => format!(" (rolling mean, {w} episodes)"),
            (1, false) => String::new(),
            (n, true) => format!(" (mean of {n} seeds ± 95% CI, rolling {w})"),
            (n, false) => format!(" (mean of {n} seeds ± 95% CI)"),
        };
        c.label = format!("{label}{suffix}");
        if single && w > 1 {
            plot.faint.extend(raw);
        }
        plot.curves.push(c);
    }
    plot
}

/// ε and α against episodes for each configuration (the first seed's).
pub fn schedules_plot(title: &str, runs: &[Run]) -> LinePlot {
    let mut curves = Vec::new();
    for (label, seeds) in groups(runs) {
        for field in [Field::Epsilon, Field::Alpha] {
            if let Some(first) = seeds.first() {
                curves.push(Curve::of_field(format!("{label}: {}", field.name()), first, field));
            }
        }
    }
    LinePlot::new(title, "ε, α (probability, step size)", curves)
}

/// The greedy policy of `q` (ties to the first action) and its state values
/// `max_a Q(s, a)`.
pub fn greedy(q: &QTable) -> (Vec<usize>, Vec<f64>) {
    (0..q.rows()).map(|s| (q.greedy_first(s), q.max(s))).unzip()
}

/// The value heatmap of `q`'s greedy policy on `mdp`'s grid; `None` when
/// the model is not a grid or the table is not over its states.
pub fn value_heatmap<'a>(mdp: &'a Mdp, q: &QTable, policy: &'a [usize], values: &'a [f64]) -> Option<GridHeatmap<'a>> {
    let layout = mdp.layout()?;
    if q.rows() != mdp.num_states() {
        return None;
    }
    Some(GridHeatmap {
        title: format!("{}: greedy policy and value max_a Q(s, a)", mdp.name()),
        value_label: "value (expected return)".into(),
        layout,
        values,
        terminal: mdp.terminal_states(),
        policy: Some(PolicyView { actions: policy, action_names: mdp.action_names() }),
        precision: Some(2),
    })
}

/// The map of a grid model, one line a row (`None` when it is no grid).
pub fn map_text(mdp: &Mdp) -> Option<String> {
    let l = mdp.layout()?;
    Some(l.cells.chunks(l.cols.max(1)).map(|row| row.iter().collect::<String>() + "\n").collect())
}

/// The environment summary of `mdp`.
pub fn env_summary(mdp: &Mdp) -> EnvSummary {
    EnvSummary {
        name: mdp.name().to_string(),
        states: mdp.num_states(),
        actions: mdp.num_actions(),
        discount: mdp.discount(),
        max_steps: mdp.max_steps(),
        map: map_text(mdp),
    }
}

fn svg(kind: &str, caption: String, bytes: Vec<u8>) -> FigureSvg {
    FigureSvg { kind: kind.into(), caption, svg: String::from_utf8_lossy(&bytes).into_owned() }
}

/// What goes into one section of a report.
#[derive(Debug, Clone, Default)]
pub struct SectionInput<'a> {
    /// The section's title.
    pub title: String,
    /// The model, when it is known.
    pub mdp: Option<&'a Mdp>,
    /// The learned table, if any.
    pub q: Option<&'a QTable>,
    /// Runs (seeds) for the learning curves.
    pub runs: Vec<Run>,
    /// Aggregated curves (an experiment's), drawn as they are.
    pub curves: Vec<Curve>,
    /// Hyperparameters.
    pub hyperparameters: Vec<(String, String)>,
    /// The evaluation.
    pub evaluation: Vec<(String, String)>,
    /// The grade against the optimum (empty without one).
    pub grade: Vec<(String, String)>,
    /// Cells of the summary row.
    pub summary: Vec<(String, String)>,
}

/// Render every figure the input allows into a report section: learning
/// curves, schedules, the value heatmap with policy arrows (grids) or the
/// policy as a list, and the Q-table heatmap.
pub fn section(input: SectionInput<'_>, limits: &PlotLimits) -> Result<Section, PlotError> {
    let mut s = Section {
        title: input.title.clone(),
        env: input.mdp.map(env_summary).unwrap_or_default(),
        hyperparameters: input.hyperparameters,
        evaluation: input.evaluation,
        grade: input.grade,
        summary: input.summary,
        ..Section::default()
    };
    if !input.runs.is_empty() {
        let plot = curves_plot("Learning curve", &input.runs, Field::Return, None);
        s.figures.push(svg(
            "learning-curve",
            "Return per episode (undiscounted sum of rewards) against episodes.".into(),
            render(&plot, ImageFormat::Svg, None, limits)?,
        ));
        let sched = schedules_plot("Exploration and step size", &input.runs);
        s.figures.push(svg(
            "schedule",
            "ε (exploration) and α (step size) in force at the end of each episode.".into(),
            render(&sched, ImageFormat::Svg, None, limits)?,
        ));
    }
    if !input.curves.is_empty() {
        let plot = LinePlot::new("Learning curves", Field::Return.axis_label(), input.curves);
        s.figures.push(svg(
            "learning-curve",
            "Mean return per episode across seeds, with its 95% confidence band.".into(),
            render(&plot, ImageFormat::Svg, None, limits)?,
        ));
    }
    if let Some(q) = input.q {
        let (policy, values) = greedy(q);
        match input.mdp.and_then(|m| value_heatmap(m, q, &policy, &values)) {
            Some(h) => s.figures.push(svg(
                "policy-map",
                "Greedy policy (arrows) and its value max_a Q(s, a) per cell; walls grey, goals gold, hazards red, \
                 the start framed in blue."
                    .into(),
                render(&h, ImageFormat::Svg, None, limits)?,
            )),
            None => {
                let terminal = input.mdp.map_or_else(|| vec![false; q.rows()], |m| m.terminal_states().to_vec());
                let terminal = if terminal.len() == q.rows() { terminal } else { vec![false; q.rows()] };
                s.texts.push((
                    "Greedy policy".into(),
                    carrot_report::policy_list(q.row_names(), &policy, &terminal, q.action_names()),
                ));
            }
        }
        if q.rows() <= limits.max_table_rows {
            let t = TableHeatmap::q_table(q, "Q-table");
            s.figures.push(svg(
                "q-table",
                "Q(s, a) per state and action, coloured by value; each state's greedy action is framed in red.".into(),
                render(&t, ImageFormat::Svg, None, limits)?,
            ));
        }
    }
    Ok(s)
}

/// The legend label of a metrics file: its file name without the
/// extension and without a final seed part (`-seed3`, `_seed3`, `.seed3`),
/// so that the seeds of one configuration share a label and are drawn as
/// their mean with a 95% band.
pub fn label_of_path(path: &std::path::Path) -> String {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let lower = stem.to_ascii_lowercase();
    if let Some(i) = lower.rfind("seed") {
        let digits = &stem[i + 4..];
        let sep = stem[..i].chars().last();
        if !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()) && matches!(sep, Some('-' | '_' | '.')) {
            return stem[..i - 1].to_string();
        }
    }
    stem
}

/// What `carrot plot` draws on the y axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum YAxis {
    /// One field of the metrics.
    Field(Field),
    /// ε and α together.
    Schedules,
}

impl YAxis {
    /// `schedules` or a field's name.
    pub fn from_name(name: &str) -> Option<YAxis> {
        if name == "schedules" {
            return Some(YAxis::Schedules);
        }
        Field::from_name(name).map(YAxis::Field)
    }
}

/// The plot of labelled files: runs (metrics files; the same label makes
/// seeds of one configuration) and aggregated curves (drawn as they are,
/// for a return plot). `title` defaults to what is plotted.
pub fn files_plot(
    files: Vec<(String, crate::read::MetricsFile)>,
    y: YAxis,
    window: Option<usize>,
    title: Option<&str>,
) -> LinePlot {
    let mut runs = Vec::new();
    let mut curves = Vec::new();
    for (label, f) in files {
        match f {
            crate::read::MetricsFile::Run(metrics) => runs.push(Run { label, metrics }),
            crate::read::MetricsFile::Curves(cs) => curves.extend(cs),
        }
    }
    let mut plot = match y {
        YAxis::Schedules => schedules_plot(title.unwrap_or("Exploration and step size"), &runs),
        YAxis::Field(field) => curves_plot(title.unwrap_or("Learning curve"), &runs, field, window),
    };
    if y == YAxis::Field(Field::Return) {
        plot.curves.extend(curves);
    }
    plot
}
