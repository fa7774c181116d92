//! The registry of prediction rules: one line each. [`PREDICTORS`] lists
//! them (for `--help` and the docs); [`with_predictor`] builds one by name
//! and hands it, as its own type, to a [`WithPredictor`], so that the
//! episode loop is compiled for each rule with no dynamic dispatch.

use carrot_core::EnvSpec;

use super::{PredictError, PredictSettings, Predictor};

/// A predictor's name, summary and the settings it reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PredictorInfo {
    /// The name `carrot predict --algorithm` takes.
    pub name: &'static str,
    /// One line for `--help`.
    pub summary: &'static str,
    /// The [`PredictSettings`] fields it reads beyond α, γ and V0.
    pub settings: &'static [&'static str],
}

/// Something to do with a predictor once it is built.
pub trait WithPredictor {
    /// What it produces.
    type Output;
    /// Do it with `predictor`.
    fn run<L: Predictor>(self, predictor: L) -> Self::Output;
}

macro_rules! registry {
    ($($name:literal => $ty:ty, [$($setting:literal),*], $summary:literal;)*) => {
        /// Every predictor, in the order `--help` lists them.
        pub const PREDICTORS: &[PredictorInfo] = &[
            $(PredictorInfo { name: $name, summary: $summary, settings: &[$($setting),*] },)*
        ];

        /// Build the predictor `name` and give it to `w`.
        pub fn with_predictor<W: WithPredictor>(
            name: &str,
            settings: &PredictSettings,
            spec: &EnvSpec,
            w: W,
        ) -> Result<W::Output, PredictError> {
            match name {
                $($name => Ok(w.run(<$ty as Predictor>::build(settings, spec)?)),)*
                _ => Err(PredictError::UnknownAlgorithm {
                    name: name.to_string(),
                    known: PREDICTORS.iter().map(|l| l.name).collect::<Vec<_>>().join(", "),
                }),
            }
        }
    };
}

registry! {
    "td0" => super::td0::TdZero, [],
        "TD(0): V(S) moves towards R + gamma V(S')";
    "nstep-td" => super::nstep_td::NStepTd, ["n"],
        "n-step TD: n rewards, then gamma^n V(S_t+n)";
    "mc" => super::mc::ConstantAlphaMc, ["visits"],
        "constant-alpha Monte Carlo: V(S_t) moves towards the return G_t (every or first visit)";
    "td-lambda" => super::td_lambda::TdLambda, ["lambda", "traces"],
        "TD(lambda): the TD error spread over the states by eligibility traces (accumulating by default)";
}
