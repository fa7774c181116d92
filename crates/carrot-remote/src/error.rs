//! [`RemoteError`]: everything that can go wrong while driving or serving an
//! environment program. Every variant that concerns a request names it (the
//! request line as sent) and, where a reply was at fault, quotes that line.

use std::time::Duration;

use thiserror::Error;

use crate::limits::Cap;

/// A failure of the protocol, of the program, or of the connection.
#[derive(Debug, Error)]
pub enum RemoteError {
    /// The command line could not be split into words.
    #[error("cannot run the environment command {command:?}: {what}")]
    BadCommand {
        /// The command line.
        command: String,
        /// What is wrong with it.
        what: String,
    },
    /// The program could not be started.
    #[error("cannot start the environment program `{command}`: {source}")]
    Spawn {
        /// The command line.
        command: String,
        /// The system's reason.
        source: std::io::Error,
    },
    /// No connection to the server.
    #[error("cannot connect to the environment server at {addr}: {source}")]
    Connect {
        /// The address.
        addr: String,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The program exited (or closed its output) before it answered.
    #[error("the environment program `{command}` exited ({status}) before it answered the request {request}{}", stderr_tail(.stderr))]
    Exited {
        /// The command line.
        command: String,
        /// The request line that went unanswered.
        request: String,
        /// The exit status, as the system reports it.
        status: String,
        /// The last lines the program wrote to its standard error.
        stderr: String,
    },
    /// The server closed the connection before it answered.
    #[error("the environment server at {addr} closed the connection before it answered the request {request}")]
    Closed {
        /// The address.
        addr: String,
        /// The request line.
        request: String,
    },
    /// The reply is not a JSON object.
    #[error("the request {request} got a reply that is not JSON ({error}): {line}")]
    NotJson {
        /// The request line.
        request: String,
        /// The reply, quoted (cut after 200 characters).
        line: String,
        /// What the JSON parser said.
        error: String,
    },
    /// No reply within the timeout.
    #[error("the request {request} got no reply within {} s", fmt_secs(*.timeout))]
    Timeout {
        /// The request line.
        request: String,
        /// The timeout.
        timeout: Duration,
    },
    /// The reply is JSON but breaks the protocol (a missing field, a state out of range).
    #[error("the request {request} got a reply that breaks the protocol: {what}: {line}")]
    Protocol {
        /// The request line.
        request: String,
        /// What is wrong.
        what: String,
        /// The reply, quoted (cut after 200 characters).
        line: String,
    },
    /// The environment answered with an error reply.
    #[error("the request {request} was refused with error `{}`: {}", crate::limits::display_safe(.code), crate::limits::display_safe(.message))]
    Reply {
        /// The request line.
        request: String,
        /// The error code (see [`crate::ErrorCode`]).
        code: String,
        /// The environment's message.
        message: String,
    },
    /// The spec is not one carrot can use: inconsistent, or over a cap of [`crate::Limits`].
    #[error("the request {request} got a spec that is refused: {source}: {line}")]
    Spec {
        /// The request line.
        request: String,
        /// What is wrong.
        source: SpecError,
        /// The reply, quoted (cut after 200 characters).
        line: String,
    },
    /// The request could not be written within the timeout: the other side is not reading.
    #[error("the request {request} could not be sent within {} s: the environment is not reading its input", fmt_secs(*.timeout))]
    WriteTimeout {
        /// The request line.
        request: String,
        /// The timeout.
        timeout: Duration,
    },
    /// The reply is longer than the line limit ([`crate::Limits::max_reply_line`]).
    #[error("the request {request} got a reply longer than {max} bytes (the cap {}; raise it with {})", Cap::ReplyLine, Cap::ReplyLine.how_to_raise())]
    LineTooLong {
        /// The request line.
        request: String,
        /// The limit.
        max: usize,
    },
    /// The agent asked for an action the spec does not have.
    #[error("action {action} is out of range: the environment's spec has actions 0..{actions}")]
    ActionOutOfRange {
        /// The action.
        action: usize,
        /// Number of actions in the spec.
        actions: usize,
    },
    /// Reading or writing failed.
    #[error("the request {request} failed: {source}")]
    Io {
        /// The request line.
        request: String,
        /// The system's reason.
        source: std::io::Error,
    },
    /// A request in progress was given up because its server (or the run) is stopping.
    #[error("the request {request} was given up: carrot is stopping")]
    Stopped {
        /// The request line.
        request: String,
    },
    /// An earlier failure left the connection in an unknown state.
    #[error("the environment cannot be used after an earlier failure: {0}")]
    Broken(String),
    /// The model reply does not describe a valid model.
    #[error("the request {request} got a model that is not valid: {what}")]
    Model {
        /// The request line.
        request: String,
        /// What is wrong.
        what: String,
    },
    /// The server could not bind.
    #[error("cannot listen on {addr}: {source}")]
    Bind {
        /// The address.
        addr: String,
        /// The system's reason.
        source: std::io::Error,
    },
    /// A non-loopback address without the public flag.
    #[error("refusing to listen on {addr}: it is not a loopback address (allow it with the public flag)")]
    NotLoopback {
        /// The address.
        addr: String,
    },
    /// The signal handler could not be installed.
    #[error("cannot install the SIGINT/SIGTERM handler: {0}")]
    Signal(String),
}

/// Why a reply line did not decode ([`crate::protocol::decode_reply`]).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ReplyError {
    /// The line is not a JSON object.
    #[error("the reply is not a JSON object: {0}")]
    NotJson(String),
    /// An error reply.
    #[error("the reply is the error `{}`: {}", crate::limits::display_safe(.code), crate::limits::display_safe(.message))]
    Refused {
        /// Its code.
        code: String,
        /// Its message.
        message: String,
    },
    /// An error reply without a code.
    #[error("the reply is an error reply that is not one: {0}")]
    BadErrorReply(String),
    /// A JSON object without the fields the request's reply has.
    #[error("the reply misses or mistypes a field: {0}")]
    Fields(String),
}

/// What is wrong with a spec reply ([`crate::SpecReply::check`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SpecError {
    /// `protocol` is not 1.
    #[error("protocol {0} is not supported (this side speaks protocol 1)")]
    Protocol(u64),
    /// `actions` is 0.
    #[error("`actions` must be at least 1")]
    NoActions,
    /// `states` is 0.
    #[error("`states` must be at least 1 (or null)")]
    NoStates,
    /// `discount` is outside [0, 1].
    #[error("`discount` must be in [0, 1], found {0}")]
    Discount(f64),
    /// A name list does not have as many names as its count.
    #[error("`{what}` has {found} names, expected {expected}")]
    NameCount {
        /// The list (`state_names`).
        what: &'static str,
        /// Names found.
        found: usize,
        /// The count.
        expected: usize,
    },
    /// A count is over its cap.
    #[error("it declares {value} {what}, more than the cap of {limit} ({cap}); raise it with {}", .cap.how_to_raise())]
    OverCap {
        /// What is counted (`states`).
        what: &'static str,
        /// The count declared.
        value: usize,
        /// The cap.
        cap: Cap,
        /// The cap's value.
        limit: usize,
    },
    /// The Q-table the spec implies is over [`crate::Limits::max_cells`].
    #[error("it implies {rows} rows × {actions} actions = {cells} Q-table cells, more than the cap of {limit} ({}); raise it with {}", Cap::Cells, Cap::Cells.how_to_raise())]
    OverCells {
        /// States, or percepts if there are more.
        rows: usize,
        /// Actions.
        actions: usize,
        /// Their product (saturated).
        cells: usize,
        /// The cap's value.
        limit: usize,
    },
    /// A name is longer than [`crate::Limits::max_name_bytes`].
    #[error("`{what}[{index}]` is {len} bytes long, more than the cap of {limit} ({}); raise it with {}", Cap::NameBytes, Cap::NameBytes.how_to_raise())]
    NameTooLong {
        /// The list (`state_names`).
        what: &'static str,
        /// The name's index.
        index: usize,
        /// Its length in bytes.
        len: usize,
        /// The cap's value.
        limit: usize,
    },
    /// A name contains a control character (such as a terminal escape code).
    #[error("`{what}[{index}]` contains a control character, which would reach the terminal raw: \"{name}\"")]
    ControlCharacter {
        /// The list (`state_names`).
        what: &'static str,
        /// The name's index.
        index: usize,
        /// The name, with its control characters escaped ([`crate::limits::display_safe`]).
        name: String,
    },
}

fn stderr_tail(s: &str) -> String {
    if s.trim().is_empty() {
        String::from("; it wrote nothing to stderr")
    } else {
        format!("; its stderr ends with:\n{}", terminal_safe(s.trim_end()))
    }
}

/// A program's text as it is safe to print on a terminal: control
/// characters other than newlines and tabs (escape sequences, carriage
/// returns, C1 controls, DEL) written as `\u{..}` escapes.
pub(crate) fn terminal_safe(text: &str) -> String {
    text.chars()
        .map(|c| if c.is_control() && c != '\n' && c != '\t' { c.escape_unicode().to_string() } else { c.to_string() })
        .collect()
}

fn fmt_secs(d: Duration) -> String {
    let s = d.as_secs_f64();
    if s.fract() == 0.0 {
        format!("{}", s as u64)
    } else {
        format!("{s:.3}")
    }
}

/// A line quoted for an error message: JSON-style escapes, cut after 200 characters.
pub(crate) fn quote(line: &[u8]) -> String {
    let text = String::from_utf8_lossy(line);
    let mut cut: String = text.chars().take(200).collect();
    if text.chars().nth(200).is_some() {
        cut.push_str("...");
    }
    format!("{cut:?}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_programs_stderr_and_error_replies_reach_the_terminal_with_escapes_escaped() {
        let e = RemoteError::Exited {
            command: "p".into(),
            request: "{}".into(),
            status: "exit status: 1".into(),
            stderr: "line one\n\u{1b}]0;owned\u{7}\u{1b}[2Jline two\r".into(),
        };
        let text = e.to_string();
        assert!(!text.chars().any(|c| c.is_control() && c != '\n'), "{text:?}");
        assert!(text.contains("line one\n") && text.contains("\\u{1b}[2Jline two"), "{text:?}");
        let e = RemoteError::Reply { request: "{}".into(), code: "x\u{1b}[31m".into(), message: "m\u{9b}1J".into() };
        assert!(!e.to_string().chars().any(char::is_control), "{:?}", e.to_string());
        let e = ReplyError::Refused { code: "\u{1b}c".into(), message: "\u{7}".into() };
        assert!(!e.to_string().chars().any(char::is_control), "{:?}", e.to_string());
    }
}
