//! `--horizon` of `solve`, `grade` and `evaluate-policy`: a number of
//! steps, the environment's time limit, or none.

use carrot_core::Mdp;

/// A horizon given on the command line: a number of steps, `limit` (the
/// environment's time limit) or `none` (infinite).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HorizonArg {
    /// H steps.
    Steps(u32),
    /// The environment's time limit (infinite if it has none).
    Limit,
    /// Infinite.
    Infinite,
}

impl HorizonArg {
    /// The horizon for model `m` (`None`: infinite).
    pub fn resolve(self, m: &Mdp) -> Option<u32> {
        match self {
            HorizonArg::Steps(h) => Some(h),
            HorizonArg::Limit => m.max_steps(),
            HorizonArg::Infinite => None,
        }
    }
}

/// A `--horizon` that does not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BadHorizon {
    /// Zero steps.
    #[error("the horizon must be at least 1 step (use `none` for an infinite horizon)")]
    Zero,
    /// Neither a number nor a word it knows.
    #[error("expected a number of steps, `limit` (the environment's time limit) or `none`, found '{0}'")]
    Unknown(String),
}

/// Parse `--horizon`: a positive number of steps, `limit` or `none`.
pub fn parse_horizon(s: &str) -> Result<HorizonArg, BadHorizon> {
    match s.trim() {
        "limit" => Ok(HorizonArg::Limit),
        "none" | "inf" | "infinite" => Ok(HorizonArg::Infinite),
        t => match t.parse::<u32>() {
            Ok(0) => Err(BadHorizon::Zero),
            Ok(h) => Ok(HorizonArg::Steps(h)),
            Err(_) => Err(BadHorizon::Unknown(t.to_string())),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_horizon_is_steps_limit_or_none_and_anything_else_says_what_it_expected() {
        assert_eq!(parse_horizon(" 5 "), Ok(HorizonArg::Steps(5)));
        assert_eq!(parse_horizon("limit"), Ok(HorizonArg::Limit));
        assert_eq!(parse_horizon("inf"), Ok(HorizonArg::Infinite));
        assert_eq!(parse_horizon("0"), Err(BadHorizon::Zero));
        assert_eq!(parse_horizon("x"), Err(BadHorizon::Unknown("x".into())));
    }
}
