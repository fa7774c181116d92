//! Pictures for Jupyter (`_repr_svg_`/`_repr_html_` of `carrot.Mdp`,
//! `carrot.Learned` and a solve result): carrot-plot's figures, the ones
//! `carrot plot` and `carrot report` draw, as SVG text.

use carrot_core::QTable;
use carrot_formats::metrics::EpisodeMetrics;
use carrot_plot::compose::{curves_plot, value_heatmap, Run};
use carrot_plot::{render, Field, ImageFormat, PlotLimits};
use numpy::PyReadonlyArray1;
use pyo3::prelude::*;

use crate::error::{Error, Result};
use crate::model::PyMdp;

fn svg<F: carrot_plot::Figure>(figure: &F) -> Result<String> {
    let bytes = render(figure, ImageFormat::Svg, None, &PlotLimits::default())
        .map_err(|e| Error::Argument(format!("drawing: {e}")))?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// The policy map and value heatmap of a grid model (`carrot plot`'s
/// heatmap): `values` and `policy` per state. None for a model with no grid.
#[pyfunction]
pub fn _svg_grid(
    model: &PyMdp,
    values: PyReadonlyArray1<'_, f64>,
    policy: PyReadonlyArray1<'_, i64>,
) -> Result<Option<String>> {
    let m = &model.mdp;
    let (s, a) = (m.num_states(), m.num_actions());
    let values: Vec<f64> = values.as_array().iter().copied().collect();
    let policy: Vec<usize> = policy.as_array().iter().map(|&x| usize::try_from(x).unwrap_or(0).min(a - 1)).collect();
    if values.len() != s || policy.len() != s {
        return Err(Error::Argument(format!("expected S = {s} values and actions")));
    }
    // the heatmap reads the table only for its shape
    let q = QTable::from_values(s, a, vec![0.0; s * a], m.state_names().to_vec(), m.action_names().to_vec())
        .map_err(|e| Error::Argument(format!("q: {e}")))?;
    match value_heatmap(m, &q, &policy, &values) {
        Some(fig) => Ok(Some(svg(&fig)?)),
        None => Ok(None),
    }
}

/// A learning curve (`carrot plot`'s): the return per episode and its rolling mean.
#[pyfunction]
pub fn _svg_curve(
    title: &str,
    returns: PyReadonlyArray1<'_, f64>,
    lengths: PyReadonlyArray1<'_, u64>,
) -> Result<String> {
    let (r, l) = (returns.as_array(), lengths.as_array());
    let metrics = r
        .iter()
        .zip(l)
        .enumerate()
        .map(|(i, (&ret, &len))| EpisodeMetrics {
            episode: i as u64,
            return_: ret,
            length: len,
            epsilon: f64::NAN,
            alpha: f64::NAN,
            mean_abs_td: f64::NAN,
            terminated: false,
            truncated: false,
            greedy_value: None,
            first_action: None,
        })
        .collect();
    svg(&curves_plot(title, &[Run { label: title.to_string(), metrics }], Field::Return, None))
}
