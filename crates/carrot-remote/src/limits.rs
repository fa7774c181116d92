//! [`Limits`]: the caps on what a remote environment may make carrot hold.
//!
//! Everything carrot allocates because of a program's or a server's reply is
//! sized from a value checked against one of these caps first. A reply over
//! a cap is an error ([`crate::RemoteError::Spec`],
//! [`crate::RemoteError::LineTooLong`]) that names the cap, its value and
//! how to raise it; it never becomes an allocation, a panic or an abort.
//! `docs/protocol.md` lists the same caps.
//!
//! | cap | default | what it bounds | raised by |
//! |---|---|---|---|
//! | [`Limits::max_states`] | 2^24 | `states` in a spec, so the Q-table a learner allocates | `--env-max-states` |
//! | [`Limits::max_actions`] | 2^16 | `actions` in a spec | [`Limits`] only |
//! | [`Limits::max_percepts`] | 2^24 | `percepts` in a spec | [`Limits`] only |
//! | [`Limits::max_cells`] | 2^28 | `states` (or `percepts`) × `actions`: the cells of a learner's Q-table (2 GiB of `f64`) | `--env-max-states` (16 cells per state) |
//! | [`Limits::max_name_bytes`] | 1024 | the length of one state, action or percept name | [`Limits`] only |
//! | [`Limits::max_reply_line`] | 256 MiB | one reply line, so the bytes held per environment | [`Limits`] only |
//!
//! The name lists of a spec must be exactly as long as the counts they name
//! (they are read within the reply line's cap, then checked).
//!
//! # Memory per environment
//!
//! The client reads a reply only when a request waits for it: at most one
//! reply line (at most [`Limits::max_reply_line`] bytes) is queued between
//! the thread that reads a program's output and the caller, plus a 64 KiB
//! read buffer. A program that floods replies blocks on its own full pipe
//! instead of filling carrot's memory. Replies are decoded straight into
//! their fields (a `model` reply is kept as its text until the model parser
//! reads it), so decoding costs about the reply's size again.

use std::fmt;

/// Default cap on the states a spec may declare (2^24 = 16 777 216).
pub const DEFAULT_MAX_STATES: usize = 1 << 24;

/// Default cap on the actions a spec may declare (2^16 = 65 536).
pub const DEFAULT_MAX_ACTIONS: usize = 1 << 16;

/// Default cap on the percepts a spec may declare (2^24).
pub const DEFAULT_MAX_PERCEPTS: usize = 1 << 24;

/// Default cap on the Q-table cells a spec implies, rows (states or
/// percepts) times actions: 2^28, 2 GiB of `f64` values.
pub const DEFAULT_MAX_CELLS: usize = 1 << 28;

/// Default cap on the length of one name in a spec, in bytes.
pub const DEFAULT_MAX_NAME_BYTES: usize = 1024;

/// Default limit on one reply line read by a client (256 MiB: a `model` reply can be large).
pub const DEFAULT_MAX_REPLY_LINE: usize = 256 << 20;

/// One of the caps of [`Limits`] (or of [`crate::ServerConfig`]), as named in errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cap {
    /// [`Limits::max_states`].
    States,
    /// [`Limits::max_actions`].
    Actions,
    /// [`Limits::max_percepts`].
    Percepts,
    /// [`Limits::max_cells`].
    Cells,
    /// [`Limits::max_name_bytes`].
    NameBytes,
    /// [`Limits::max_reply_line`].
    ReplyLine,
}

impl Cap {
    /// Every cap: its setting and how a user raises it.
    const TABLE: [(Cap, &'static str, &'static str); 6] = [
        (Cap::States, "max_states", "--env-max-states"),
        (Cap::Actions, "max_actions", "the environment variable CARROT_ENV_MAX_ACTIONS"),
        (Cap::Percepts, "max_percepts", "the environment variable CARROT_ENV_MAX_PERCEPTS"),
        (Cap::Cells, "max_cells", "--env-max-states (it allows 16 cells per state)"),
        (Cap::NameBytes, "max_name_bytes", "the environment variable CARROT_ENV_MAX_NAME_BYTES"),
        (Cap::ReplyLine, "max_reply_line", "the environment variable CARROT_ENV_MAX_REPLY_LINE"),
    ];

    fn row(self) -> (&'static str, &'static str) {
        let (_, setting, raise) = Cap::TABLE.iter().find(|(c, ..)| *c == self).copied().unwrap_or((self, "", ""));
        (setting, raise)
    }

    /// The name of the setting (`max_states`).
    pub fn setting(self) -> &'static str {
        self.row().0
    }

    /// How to raise it (a carrot flag where there is one, else the [`Limits`] field).
    pub fn how_to_raise(self) -> &'static str {
        self.row().1
    }
}

impl fmt::Display for Cap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.setting())
    }
}

/// The caps a client applies to a remote environment's replies. See the module documentation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// The most states a spec may declare.
    pub max_states: usize,
    /// The most actions a spec may declare.
    pub max_actions: usize,
    /// The most percepts a spec may declare.
    pub max_percepts: usize,
    /// The most Q-table cells a spec may imply: states (or percepts, if
    /// more) times actions.
    pub max_cells: usize,
    /// The longest name in a spec, in bytes.
    pub max_name_bytes: usize,
    /// The longest reply line, in bytes (a `model` reply can be large).
    pub max_reply_line: usize,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            max_states: DEFAULT_MAX_STATES,
            max_actions: DEFAULT_MAX_ACTIONS,
            max_percepts: DEFAULT_MAX_PERCEPTS,
            max_cells: DEFAULT_MAX_CELLS,
            max_name_bytes: DEFAULT_MAX_NAME_BYTES,
            max_reply_line: DEFAULT_MAX_REPLY_LINE,
        }
    }
}

impl Limits {
    /// Q-table cells allowed per allowed state when the state cap is raised
    /// ([`Limits::with_max_states`]).
    pub const CELLS_PER_STATE: usize = 16;

    /// The default caps with `max_states` states, and at least 16 cells per
    /// state (what `--env-max-states` sets).
    pub fn with_max_states(max_states: usize) -> Limits {
        let d = Limits::default();
        Limits { max_states, max_cells: d.max_cells.max(max_states.saturating_mul(Limits::CELLS_PER_STATE)), ..d }
    }

    /// [`Limits::with_max_states`], with the caps no flag sets raised (or
    /// lowered) by the environment variables `CARROT_ENV_MAX_ACTIONS`,
    /// `CARROT_ENV_MAX_PERCEPTS`, `CARROT_ENV_MAX_NAME_BYTES` and
    /// `CARROT_ENV_MAX_REPLY_LINE` when they hold a number: what the
    /// command line uses, and what its messages name.
    pub fn from_env_with_max_states(max_states: usize) -> Limits {
        let var = |name: &str, default: usize| {
            std::env::var(name).ok().and_then(|v| v.trim().parse().ok()).filter(|&v| v > 0).unwrap_or(default)
        };
        let d = Limits::with_max_states(max_states);
        Limits {
            max_actions: var("CARROT_ENV_MAX_ACTIONS", d.max_actions),
            max_percepts: var("CARROT_ENV_MAX_PERCEPTS", d.max_percepts),
            max_name_bytes: var("CARROT_ENV_MAX_NAME_BYTES", d.max_name_bytes),
            max_reply_line: var("CARROT_ENV_MAX_REPLY_LINE", d.max_reply_line),
            ..d
        }
    }

    /// The value of `cap`.
    pub fn get(&self, cap: Cap) -> usize {
        match cap {
            Cap::States => self.max_states,
            Cap::Actions => self.max_actions,
            Cap::Percepts => self.max_percepts,
            Cap::Cells => self.max_cells,
            Cap::NameBytes => self.max_name_bytes,
            Cap::ReplyLine => self.max_reply_line,
        }
    }
}

/// A name as it is safe to print on a terminal: control characters
/// (escape sequences, newlines, C1 controls, DEL) are written as `\u{..}`
/// escapes; anything else is unchanged.
pub fn display_safe(name: &str) -> std::borrow::Cow<'_, str> {
    if !name.chars().any(char::is_control) {
        return std::borrow::Cow::Borrowed(name);
    }
    let mut out = String::with_capacity(name.len() + 8);
    for c in name.chars() {
        if c.is_control() {
            out.push_str(&c.escape_unicode().to_string());
        } else {
            out.push(c);
        }
    }
    std::borrow::Cow::Owned(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_cap_has_a_setting_and_a_way_to_raise_it() {
        for (cap, setting, raise) in Cap::TABLE {
            assert_eq!(cap.setting(), setting);
            assert_eq!(cap.how_to_raise(), raise);
            assert!(!setting.is_empty() && !raise.is_empty());
        }
    }

    #[test]
    fn raising_max_states_raises_the_cells_cap_with_it() {
        assert_eq!(Limits::with_max_states(10), Limits { max_states: 10, ..Limits::default() });
        let big = Limits::with_max_states(1 << 30);
        assert_eq!((big.max_states, big.max_cells), (1 << 30, 1 << 34));
        assert_eq!(Limits::with_max_states(usize::MAX).max_cells, usize::MAX);
    }

    #[test]
    fn display_safe_escapes_terminal_escape_codes_and_keeps_plain_names() {
        assert_eq!(display_safe("left"), "left");
        assert_eq!(display_safe("été ←"), "été ←");
        assert_eq!(display_safe("\u{1b}[31mred\u{7}"), "\\u{1b}[31mred\\u{7}");
        assert_eq!(display_safe("a\nb\u{9b}c\u{7f}"), "a\\u{a}b\\u{9b}c\\u{7f}");
    }
}
