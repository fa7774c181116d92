//! The messages of protocol version 1 (JSON Lines) and the bounded line
//! reader both ends use. `docs/protocol.md` is the reference; this module
//! mirrors it field for field.
//!
//! Replies are parsed leniently in one respect only: unknown fields are
//! ignored, so that the protocol can grow.

use std::io::{self, BufRead};
use std::time::Duration;

use carrot_core::{EnvSpec, Reset, Step};
use serde::de::{DeserializeOwned, IgnoredAny};
use serde::Deserialize;
use serde_json::{json, Value};

use crate::error::{ReplyError, SpecError};
use crate::limits::{display_safe, Cap, Limits};

/// The protocol version this crate speaks.
pub const PROTOCOL_VERSION: u64 = 1;

/// Default limit on one line, in bytes, for a server reading requests (1 MiB).
pub const DEFAULT_MAX_REQUEST_LINE: usize = 1 << 20;

pub use crate::limits::DEFAULT_MAX_REPLY_LINE;

/// Default time a client waits for one reply.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(10);

/// The error codes of an error reply, `{"error":{"code":"...","message":"..."}}`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorCode {
    /// The line is not a JSON object, or a field is missing or has the wrong type.
    BadRequest,
    /// The `op` is not one of spec, reset, step, model, close.
    UnknownOp,
    /// The action is not an integer in `0..actions`.
    InvalidAction,
    /// A step before any reset.
    NoEpisode,
    /// A step after the episode terminated or was truncated (reset first).
    EpisodeOver,
    /// A `model` request to an environment without an explicit model.
    NoModel,
    /// The request line is longer than the server's limit; the connection is closed.
    LineTooLong,
    /// The server has reached its connection limit; the connection is closed.
    Busy,
    /// No request within the idle timeout; the connection is closed.
    IdleTimeout,
    /// The environment itself failed; the connection is closed.
    EnvFailed,
}

impl ErrorCode {
    /// Every code.
    pub const ALL: [ErrorCode; 10] = [
        ErrorCode::BadRequest,
        ErrorCode::UnknownOp,
        ErrorCode::InvalidAction,
        ErrorCode::NoEpisode,
        ErrorCode::EpisodeOver,
        ErrorCode::NoModel,
        ErrorCode::LineTooLong,
        ErrorCode::Busy,
        ErrorCode::IdleTimeout,
        ErrorCode::EnvFailed,
    ];

    /// The code as it is written on the wire.
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorCode::BadRequest => "bad_request",
            ErrorCode::UnknownOp => "unknown_op",
            ErrorCode::InvalidAction => "invalid_action",
            ErrorCode::NoEpisode => "no_episode",
            ErrorCode::EpisodeOver => "episode_over",
            ErrorCode::NoModel => "no_model",
            ErrorCode::LineTooLong => "line_too_long",
            ErrorCode::Busy => "busy",
            ErrorCode::IdleTimeout => "idle_timeout",
            ErrorCode::EnvFailed => "env_failed",
        }
    }

    /// The code for a wire string, if it is one of ours.
    pub fn parse(s: &str) -> Option<ErrorCode> {
        ErrorCode::ALL.into_iter().find(|c| c.as_str() == s)
    }
}

impl std::fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The reply to `{"op":"spec"}`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct SpecReply {
    /// The protocol version (must be 1).
    pub protocol: u64,
    /// Number of states; `None` (null) when the environment cannot count them.
    #[serde(default)]
    pub states: Option<usize>,
    /// Number of actions (at least 1).
    pub actions: usize,
    /// Number of percepts, if the environment emits percepts.
    #[serde(default)]
    pub percepts: Option<usize>,
    /// State names.
    #[serde(default)]
    pub state_names: Option<Vec<String>>,
    /// Action names.
    #[serde(default)]
    pub action_names: Option<Vec<String>>,
    /// Percept names.
    #[serde(default)]
    pub percept_names: Option<Vec<String>>,
    /// The discount γ.
    #[serde(default)]
    pub discount: Option<f64>,
    /// The time limit, if any.
    #[serde(default)]
    pub max_steps: Option<u32>,
}

impl SpecReply {
    /// Check the reply's own consistency and its counts and names against
    /// `limits`. A name with a control character (a terminal escape code, a
    /// newline) is refused: names end up on terminals and in table headers.
    pub fn check(&self, limits: &Limits) -> Result<(), SpecError> {
        if self.protocol != PROTOCOL_VERSION {
            return Err(SpecError::Protocol(self.protocol));
        }
        if self.actions == 0 {
            return Err(SpecError::NoActions);
        }
        if self.states == Some(0) {
            return Err(SpecError::NoStates);
        }
        if let Some(g) = self.discount {
            if !(0.0..=1.0).contains(&g) {
                return Err(SpecError::Discount(g));
            }
        }
        let counts = [
            ("states", "state_names", &self.state_names, self.states, Cap::States),
            ("actions", "action_names", &self.action_names, Some(self.actions), Cap::Actions),
            ("percepts", "percept_names", &self.percept_names, self.percepts, Cap::Percepts),
        ];
        for (what, list, names, n, cap) in counts {
            if let Some(value) = n {
                let limit = limits.get(cap);
                if value > limit {
                    return Err(SpecError::OverCap { what, value, cap, limit });
                }
            }
            let Some(names) = names else { continue };
            if let Some(expected) = n {
                if names.len() != expected {
                    return Err(SpecError::NameCount { what: list, found: names.len(), expected });
                }
            }
            for (index, name) in names.iter().enumerate() {
                if name.len() > limits.max_name_bytes {
                    return Err(SpecError::NameTooLong {
                        what: list,
                        index,
                        len: name.len(),
                        limit: limits.max_name_bytes,
                    });
                }
                if name.chars().any(char::is_control) {
                    return Err(SpecError::ControlCharacter {
                        what: list,
                        index,
                        name: display_safe(name).into_owned(),
                    });
                }
            }
        }
        let rows = self.states.unwrap_or(0).max(self.percepts.unwrap_or(0));
        let cells = rows.saturating_mul(self.actions);
        if cells > limits.max_cells {
            return Err(SpecError::OverCells { rows, actions: self.actions, cells, limit: limits.max_cells });
        }
        Ok(())
    }

    /// The spec as carrot's vocabulary has it. A missing discount is 1.
    pub fn to_env_spec(&self) -> EnvSpec {
        EnvSpec {
            states: self.states,
            actions: self.actions,
            percepts: self.percepts,
            state_names: self.state_names.clone().unwrap_or_default().into(),
            action_names: self.action_names.clone().unwrap_or_default().into(),
            percept_names: self.percept_names.clone().unwrap_or_default().into(),
            discount: self.discount.unwrap_or(1.0),
            max_steps: self.max_steps,
        }
    }
}

/// The reply to `{"op":"reset"}`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ResetReply {
    /// The start state.
    pub state: usize,
    /// The percept sensed there.
    #[serde(default)]
    pub percept: Option<usize>,
    /// Free-form information.
    #[serde(default)]
    pub info: Option<Value>,
}

/// The reply to `{"op":"step"}`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct StepReply {
    /// The next state.
    pub state: usize,
    /// The percept sensed.
    #[serde(default)]
    pub percept: Option<usize>,
    /// The reward.
    pub reward: f64,
    /// The episode ended inside the MDP.
    pub terminated: bool,
    /// The episode was cut short from outside.
    pub truncated: bool,
    /// The output text of the transition.
    #[serde(default)]
    pub text: Option<String>,
    /// Free-form information.
    #[serde(default)]
    pub info: Option<Value>,
}

/// The body of an error reply.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ErrorBody {
    /// One of the [`ErrorCode`]s (other codes are passed on as they are).
    pub code: String,
    /// A message for people.
    #[serde(default)]
    pub message: String,
}

/// Decode a reply line as `T`, or say why not. The line is decoded twice,
/// straight into fields: once for `error` (everything else is skipped, not
/// kept), once as `T`; no JSON tree of the whole line is built, so decoding
/// costs about the size of what `T` keeps. Unknown fields are ignored.
pub fn decode_reply<T: DeserializeOwned>(line: &[u8]) -> Result<T, ReplyError> {
    #[derive(Deserialize)]
    struct Envelope {
        #[serde(default)]
        error: Option<Value>,
    }
    if line.iter().find(|b| !b.is_ascii_whitespace()) != Some(&b'{') {
        return Err(match serde_json::from_slice::<IgnoredAny>(line) {
            Ok(_) => ReplyError::NotJson(String::from("expected a JSON object")),
            Err(e) => ReplyError::NotJson(e.to_string()),
        });
    }
    let envelope: Envelope = serde_json::from_slice(line).map_err(|e| ReplyError::NotJson(e.to_string()))?;
    if let Some(err) = envelope.error {
        return Err(match serde_json::from_value::<ErrorBody>(err) {
            Ok(b) => ReplyError::Refused { code: b.code, message: b.message },
            Err(e) => ReplyError::BadErrorReply(e.to_string()),
        });
    }
    serde_json::from_slice::<T>(line).map_err(|e| ReplyError::Fields(e.to_string()))
}

/// The request line for `spec`.
pub fn spec_request() -> String {
    String::from(r#"{"op":"spec"}"#)
}

/// The request line for `reset`, with or without a seed.
pub fn reset_request(seed: Option<u64>) -> String {
    match seed {
        Some(s) => format!(r#"{{"op":"reset","seed":{s}}}"#),
        None => String::from(r#"{"op":"reset"}"#),
    }
}

/// The request line for `step`.
pub fn step_request(action: usize) -> String {
    format!(r#"{{"op":"step","action":{action}}}"#)
}

/// The request line for `model`.
pub fn model_request() -> String {
    String::from(r#"{"op":"model"}"#)
}

/// The request line for `close`.
pub fn close_request() -> String {
    String::from(r#"{"op":"close"}"#)
}

/// A JSON object written field by field, in the order given (the wire
/// order of the documentation).
struct Obj(String);

impl Obj {
    fn new() -> Obj {
        Obj(String::from("{"))
    }
    fn field(mut self, key: &str, value: Value) -> Obj {
        if self.0.len() > 1 {
            self.0.push(',');
        }
        self.0.push_str(&Value::String(key.to_string()).to_string());
        self.0.push(':');
        self.0.push_str(&value.to_string());
        self
    }
    fn field_if(self, key: &str, value: Option<Value>) -> Obj {
        match value {
            Some(v) => self.field(key, v),
            None => self,
        }
    }
    fn finish(mut self) -> String {
        self.0.push('}');
        self.0
    }
}

fn names(v: &[String]) -> Option<Value> {
    (!v.is_empty()).then(|| json!(v))
}

/// The reply line to `spec` for an environment with this spec.
pub fn spec_reply(spec: &EnvSpec) -> String {
    Obj::new()
        .field("protocol", json!(PROTOCOL_VERSION))
        .field("states", json!(spec.states))
        .field("actions", json!(spec.actions))
        .field_if("percepts", spec.percepts.map(|p| json!(p)))
        .field_if("state_names", names(&spec.state_names))
        .field_if("action_names", names(&spec.action_names))
        .field_if("percept_names", names(&spec.percept_names))
        .field("discount", json!(spec.discount))
        .field_if("max_steps", spec.max_steps.map(|n| json!(n)))
        .finish()
}

/// The reply line to `reset`.
pub fn reset_reply(r: &Reset) -> String {
    Obj::new().field("state", json!(r.state)).field_if("percept", r.percept.map(|p| json!(p))).finish()
}

/// The reply line to `step`; `text` is left out when empty.
pub fn step_reply(s: &Step, text: &str) -> String {
    Obj::new()
        .field("state", json!(s.state))
        .field_if("percept", s.percept.map(|p| json!(p)))
        .field("reward", json!(s.reward))
        .field("terminated", json!(s.terminated))
        .field("truncated", json!(s.truncated))
        .field_if("text", (!text.is_empty()).then(|| json!(text)))
        .finish()
}

/// What comes before the model's text in a `model` reply.
pub const MODEL_REPLY_OPEN: &str = r#"{"model":"#;
/// What comes after it.
pub const MODEL_REPLY_CLOSE: &str = "}";

/// The reply line to `model`, given the gymnasium-json text of the model
/// (the server writes the same three parts without joining them).
pub fn model_reply(model_json: &str) -> String {
    [MODEL_REPLY_OPEN, model_json.trim(), MODEL_REPLY_CLOSE].concat()
}

/// An error reply line.
pub fn error_reply(code: ErrorCode, message: &str) -> String {
    json!({"error": {"code": code.as_str(), "message": message}}).to_string()
}

/// What [`read_line_bounded`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineRead {
    /// A complete line is in the buffer (without its `\n` or `\r\n`).
    Line,
    /// End of input with nothing pending.
    Eof,
    /// The line is longer than the limit; the rest of it was not read.
    TooLong,
}

/// Read one line into `buf`, never holding more than `max` bytes of it.
///
/// `buf` is appended to and not cleared, so that a read interrupted by a
/// timeout (an `Err` of kind `WouldBlock` or `TimedOut`) can be resumed by
/// calling again; clear it after each [`LineRead::Line`]. A last line
/// without a newline counts as a line.
pub fn read_line_bounded<R: BufRead + ?Sized>(r: &mut R, buf: &mut Vec<u8>, max: usize) -> io::Result<LineRead> {
    loop {
        let avail = match r.fill_buf() {
            Ok(a) => a,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if avail.is_empty() {
            return Ok(if buf.is_empty() { LineRead::Eof } else { LineRead::Line });
        }
        match avail.iter().position(|&b| b == b'\n') {
            Some(i) => {
                if buf.len() + i > max {
                    return Ok(LineRead::TooLong);
                }
                buf.extend_from_slice(&avail[..i]);
                r.consume(i + 1);
                if buf.last() == Some(&b'\r') {
                    buf.pop();
                }
                return Ok(LineRead::Line);
            }
            None => {
                let n = avail.len();
                if buf.len() + n > max {
                    return Ok(LineRead::TooLong);
                }
                buf.extend_from_slice(avail);
                r.consume(n);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounded_lines() {
        let mut r = io::BufReader::with_capacity(4, &b"ab\r\ncdefgh\nxyz"[..]);
        let mut buf = Vec::new();
        assert_eq!(read_line_bounded(&mut r, &mut buf, 5).unwrap(), LineRead::Line);
        assert_eq!(buf, b"ab");
        buf.clear();
        assert_eq!(read_line_bounded(&mut r, &mut buf, 5).unwrap(), LineRead::TooLong);
    }

    #[test]
    fn last_line_without_newline_and_eof() {
        let mut r = io::BufReader::new(&b"xyz"[..]);
        let mut buf = Vec::new();
        assert_eq!(read_line_bounded(&mut r, &mut buf, 5).unwrap(), LineRead::Line);
        assert_eq!(buf, b"xyz");
        buf.clear();
        assert_eq!(read_line_bounded(&mut r, &mut buf, 5).unwrap(), LineRead::Eof);
    }

    #[test]
    fn codes_round_trip() {
        for c in ErrorCode::ALL {
            assert_eq!(ErrorCode::parse(c.as_str()), Some(c));
        }
        assert_eq!(ErrorCode::parse("nope"), None);
    }

    #[test]
    fn spec_reply_omits_absent_fields_and_keeps_null_states() {
        let spec = EnvSpec {
            states: None,
            actions: 2,
            percepts: None,
            state_names: vec![].into(),
            action_names: vec!["l".into(), "r".into()].into(),
            percept_names: vec![].into(),
            discount: 0.9,
            max_steps: None,
        };
        assert_eq!(
            spec_reply(&spec),
            r#"{"protocol":1,"states":null,"actions":2,"action_names":["l","r"],"discount":0.9}"#
        );
        let back: SpecReply = serde_json::from_str(&spec_reply(&spec)).unwrap();
        assert_eq!(back.to_env_spec(), spec);
    }
}
