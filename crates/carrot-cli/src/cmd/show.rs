//! `carrot show`: a Q-table and its greedy policy.

use carrot_core::Observe;

use crate::app::ShowArgs;
use crate::envarg;
use crate::error::Result;
use crate::output;

pub fn run(args: ShowArgs) -> Result<()> {
    let q = carrot_formats::qtable_io::read_qtable(&args.qfile)?;
    let model = match &args.env {
        Some(e) => Some(envarg::load_model(e, &Default::default())?),
        None => None,
    };
    if let Some(m) = &model {
        carrot_lab::grading::check_fit(
            &q,
            &carrot_core::EnvSpec::of(m),
            Observe::State,
            &args.qfile.display().to_string(),
        )?;
    }
    let choice = match args.color {
        crate::app::ColorKind::Auto => carrot_plot::term::ColorChoice::Auto,
        crate::app::ColorKind::Always => carrot_plot::term::ColorChoice::Always,
        crate::app::ColorKind::Never => carrot_plot::term::ColorChoice::Never,
    };
    let no_color = std::env::var_os("NO_COLOR");
    if carrot_plot::term::use_colour(choice, std::io::IsTerminal::is_terminal(&std::io::stdout()), no_color.as_deref())
    {
        // Coloured: greedy actions highlighted, the policy beside the map, values coloured per cell.
        let paint = carrot_plot::term::Paint::new(true);
        return output::print(&carrot_plot::term::show(&q, model.as_ref(), args.precision, paint));
    }
    let mut out = carrot_report::qtable(&q, args.precision);
    out.push_str("\nGreedy policy (ties to the first action)\n");
    out.push_str(&carrot_report::greedy_policy(&q, model.as_ref(), Observe::State));
    output::print(&out)
}
