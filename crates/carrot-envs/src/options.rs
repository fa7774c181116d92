//! The one parser of environment specs and their options: [`split_spec`]
//! and [`Options`]. The registry, Gymnasium's environments and recipes
//! read theirs through it.

use crate::error::EnvsError;

/// Split a spec into its name and its option text: `frozen-lake:map=8x8`
/// is `("frozen-lake", "map=8x8")`, `delivery-grid` is `("delivery-grid", "")`.
/// The one place a spec is split: the registry, Gymnasium ids and recipes use it.
pub fn split_spec(spec: &str) -> (&str, &str) {
    let spec = spec.trim();
    match spec.split_once(':') {
        Some((n, o)) => (n.trim(), o),
        None => (spec, ""),
    }
}

/// The options of a spec: `key=value` pairs in the order given. The one
/// parser of environment options: the registry's built-ins, Gymnasium's
/// environments ([`crate::gym`]) and the drone all read theirs through it.
/// Keys are read ignoring case, with `-` for `_` (`Slippery`, `step-reward`).
///
/// ```
/// use carrot_envs::Options;
/// let o = Options::parse("robot-nav", "slip=0.1, step_reward=-0.02").unwrap();
/// assert_eq!(o.probability_or("slip", 0.2).unwrap(), 0.1);
/// assert_eq!(o.f64_or("step_reward", -0.04).unwrap(), -0.02);
/// assert_eq!(o.f64_or("discount", 1.0).unwrap(), 1.0);
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Options {
    env: String,
    pairs: Vec<(String, String)>,
}

impl Options {
    /// No options, for the environment `env`.
    pub fn empty(env: &str) -> Options {
        Options { env: env.to_string(), pairs: Vec::new() }
    }

    /// Parse `key=value,key=value` (spaces around keys and values are
    /// ignored; an empty text means no options). `env` names the environment
    /// in error messages.
    pub fn parse(env: &str, text: &str) -> Result<Options, EnvsError> {
        let mut pairs: Vec<(String, String)> = Vec::new();
        if text.trim().is_empty() {
            return Ok(Options { env: env.to_string(), pairs });
        }
        for item in text.split(',') {
            let malformed = || EnvsError::MalformedOption { env: env.to_string(), item: item.trim().to_string() };
            let (key, value) = item.split_once('=').ok_or_else(malformed)?;
            let (key, value) = (key.trim().to_ascii_lowercase().replace('-', "_"), value.trim());
            if key.is_empty() || value.is_empty() {
                return Err(malformed());
            }
            if pairs.iter().any(|(k, _)| *k == key) {
                return Err(EnvsError::DuplicateOption { env: env.to_string(), key });
            }
            pairs.push((key, value.to_string()));
        }
        Ok(Options { env: env.to_string(), pairs })
    }

    /// The environment these options are for.
    pub fn env(&self) -> &str {
        &self.env
    }

    /// Whether no option was given.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// The `(key, value)` pairs in the order given.
    pub fn pairs(&self) -> impl Iterator<Item = (&str, &str)> {
        self.pairs.iter().map(|(k, v)| (k.as_str(), v.as_str()))
    }

    /// The raw value of `key`, if given.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.pairs.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    /// Reject any key not in `accepted`, naming it, suggesting the closest
    /// accepted key when it looks like a typo, and listing the accepted ones.
    pub fn check_keys(&self, accepted: &[&'static str]) -> Result<(), EnvsError> {
        match self.pairs.iter().find(|(k, _)| !accepted.contains(&k.as_str())) {
            Some((k, _)) => Err(EnvsError::UnknownOption {
                env: self.env.clone(),
                key: k.clone(),
                hint: carrot_core::suggest::did_you_mean(k, accepted),
                accepted: accepted.to_vec(),
            }),
            None => Ok(()),
        }
    }

    /// Read each `(alias, key)`'s alias as its key (`is_slippery` as
    /// `slippery`); both given is a key given twice.
    pub fn resolve_aliases(&mut self, aliases: &[(&str, &str)]) -> Result<(), EnvsError> {
        for (alias, key) in aliases {
            if let Some(i) = self.pairs.iter().position(|(k, _)| k == alias) {
                if self.get(key).is_some() {
                    return Err(EnvsError::DuplicateOption { env: self.env.clone(), key: key.to_string() });
                }
                self.pairs[i].0 = key.to_string();
            }
        }
        Ok(())
    }

    /// [`Options::check_keys`] after [`Options::resolve_aliases`]: what an
    /// environment with aliased keys does first.
    pub fn check_keys_with_aliases(
        &mut self,
        accepted: &[&'static str],
        aliases: &[(&str, &str)],
    ) -> Result<(), EnvsError> {
        self.resolve_aliases(aliases)?;
        self.check_keys(accepted)
    }

    /// The text `name` or `name:key=value,...` that these options complete.
    pub fn spec(&self) -> String {
        if self.pairs.is_empty() {
            return self.env.clone();
        }
        let list: Vec<String> = self.pairs.iter().map(|(k, v)| format!("{k}={v}")).collect();
        format!("{}:{}", self.env, list.join(","))
    }

    /// An error for `key=value`, saying what was `expected`.
    pub fn bad(&self, key: &str, value: &str, expected: &str) -> EnvsError {
        EnvsError::BadOptionValue {
            env: self.env.clone(),
            key: key.to_string(),
            value: value.to_string(),
            expected: expected.to_string(),
        }
    }

    /// `key` as a finite number (a fraction such as `1/3` is computed as
    /// Python would, `1.0 / 3.0`), or `default` when not given.
    pub fn f64_or(&self, key: &str, default: f64) -> Result<f64, EnvsError> {
        match self.get(key) {
            None => Ok(default),
            Some(v) => number(v).filter(|x| x.is_finite()).ok_or_else(|| self.bad(key, v, "a finite number")),
        }
    }

    /// `key` as a time limit: a positive number of steps, or `none`; `default` when not given.
    pub fn steps_or(&self, key: &str, default: Option<u32>) -> Result<Option<u32>, EnvsError> {
        match self.get(key) {
            None => Ok(default),
            Some(v) if v.eq_ignore_ascii_case("none") => Ok(None),
            Some(v) => match v.parse::<u32>() {
                Ok(n) if n > 0 => Ok(Some(n)),
                _ => Err(self.bad(key, v, "a positive number of steps, or none")),
            },
        }
    }

    /// `key` as a number in [0, 1] (a probability, a discount), or `default`.
    pub fn probability_or(&self, key: &str, default: f64) -> Result<f64, EnvsError> {
        match self.get(key) {
            None => Ok(default),
            Some(v) => match number(v) {
                Some(x) if (0.0..=1.0).contains(&x) => Ok(x),
                _ => Err(self.bad(key, v, "a number in [0, 1]")),
            },
        }
    }

    /// `key` as a non-negative integer, or `default`.
    pub fn usize_or(&self, key: &str, default: usize) -> Result<usize, EnvsError> {
        match self.get(key) {
            None => Ok(default),
            Some(v) => v.parse::<usize>().map_err(|_| self.bad(key, v, "a non-negative integer")),
        }
    }

    /// `key` as a 64-bit non-negative integer (a seed), or `default`.
    pub fn u64_or(&self, key: &str, default: u64) -> Result<u64, EnvsError> {
        match self.get(key) {
            None => Ok(default),
            Some(v) => v.parse::<u64>().map_err(|_| self.bad(key, v, "a non-negative integer")),
        }
    }

    /// `key` as a boolean (`true`/`false`, `yes`/`no`, `on`/`off`, `1`/`0`, any case), or `default`.
    pub fn bool_or(&self, key: &str, default: bool) -> Result<bool, EnvsError> {
        match self.get(key).map(|v| (v, v.to_ascii_lowercase())) {
            None => Ok(default),
            Some((_, l)) if matches!(l.as_str(), "true" | "yes" | "on" | "1") => Ok(true),
            Some((_, l)) if matches!(l.as_str(), "false" | "no" | "off" | "0") => Ok(false),
            Some((v, _)) => Err(self.bad(key, v, "true or false")),
        }
    }

    /// `key` as one of `choices`, or `default`.
    pub fn choice_or<'a>(&'a self, key: &str, choices: &[&str], default: &'a str) -> Result<&'a str, EnvsError> {
        match self.get(key) {
            None => Ok(default),
            Some(v) if choices.contains(&v) => Ok(v),
            Some(v) => Err(self.bad(key, v, &format!("one of {}", choices.join(", ")))),
        }
    }
}

/// A number, or a fraction `a/b` computed as `a / b`.
pub(crate) fn number(v: &str) -> Option<f64> {
    match v.split_once('/') {
        Some((a, b)) => Some(a.trim().parse::<f64>().ok()? / b.trim().parse::<f64>().ok()?),
        None => v.parse().ok(),
    }
}
