//! The learner's flags of `carrot learn`: one flag per row of
//! [`carrot_lab::options::HYPERPARAMETERS`] (its name with `-` for `_`, its
//! help line and default, its kind of value), read back into
//! [`carrot_lab::LearnerOptions`]. Nothing here names a hyperparameter: a
//! new row is a new flag.

use std::ops::Deref;

use carrot_algos::learners::LEARNERS;
use carrot_lab::options::{Hyperparameter, Kind, HYPERPARAMETERS};
use carrot_lab::LearnerOptions;
use clap::builder::{PossibleValue, PossibleValuesParser};
use clap::{value_parser, Arg, ArgAction, ArgMatches, Command};

fn algorithm_help() -> String {
    LEARNERS.iter().map(|l| format!("{}: {}", l.name, l.summary)).collect::<Vec<_>>().join("; ")
}

/// The learner and its hyperparameters, as flags. Unset values come from
/// the environment's recipe, then from the learner's defaults.
#[derive(Debug, Clone, Default)]
pub struct LearnerArgs(pub LearnerOptions);

impl Deref for LearnerArgs {
    type Target = LearnerOptions;
    fn deref(&self) -> &LearnerOptions {
        &self.0
    }
}

impl LearnerArgs {
    /// The flags as the library's options.
    pub fn options(&self) -> LearnerOptions {
        self.0.clone()
    }
}

/// The flag of one hyperparameter. clap checks a number or a count as
/// such and a choice against its names; the text is then read by
/// [`LearnerOptions::set`].
fn flag(h: &'static Hyperparameter) -> Arg {
    let arg = Arg::new(h.name)
        .long(h.flag())
        .value_name(h.value_name)
        .action(ArgAction::Set)
        .help(h.help_line())
        .visible_aliases(h.aliases.iter().copied());
    match h.kind {
        Kind::Algorithm => arg.long_help(format!("{}. {}", h.help_line(), algorithm_help())),
        Kind::Schedule => arg.allow_hyphen_values(true).allow_negative_numbers(true),
        Kind::Number => arg.value_parser(value_parser!(f64)).allow_negative_numbers(true),
        Kind::Count => arg.value_parser(value_parser!(usize)),
        Kind::Choice(names) => {
            arg.value_parser(PossibleValuesParser::new(names.iter().map(|n| PossibleValue::new(n.name).help(n.help))))
        }
    }
}

impl clap::Args for LearnerArgs {
    fn augment_args(cmd: Command) -> Command {
        HYPERPARAMETERS.iter().fold(cmd, |cmd, h| cmd.arg(flag(h)))
    }
    fn augment_args_for_update(cmd: Command) -> Command {
        Self::augment_args(cmd)
    }
}

impl clap::FromArgMatches for LearnerArgs {
    fn from_arg_matches(m: &ArgMatches) -> Result<Self, clap::Error> {
        let mut args = LearnerArgs::default();
        args.update_from_arg_matches(m)?;
        Ok(args)
    }
    fn update_from_arg_matches(&mut self, m: &ArgMatches) -> Result<(), clap::Error> {
        for h in HYPERPARAMETERS {
            let Some(text) = m.get_raw(h.name).and_then(|mut v| v.next_back()) else { continue };
            let text = text.to_string_lossy();
            self.0
                .set(h.name, &text)
                .map_err(|e| clap::Error::raw(clap::error::ErrorKind::ValueValidation, format!("{e}\n")))?;
        }
        Ok(())
    }
}
