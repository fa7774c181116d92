//! [`RemoteEnv`]: an environment that lives in another program, driven
//! over protocol 1, either as a child process (stdin/stdout) or over TCP.
//!
//! Every call sends one request line and waits at most the timeout for one
//! reply line. A reply that is late, is not JSON, misses a field, or names a
//! state outside the spec is an error that names the request and quotes the
//! reply; after such an error the connection is out of step and every later
//! call fails with [`RemoteError::Broken`].
//!
//! # Seeds
//!
//! [`Env::reset`] draws the seed it sends from the RNG it is given:
//! `rng.random::<u64>() >> 11`, a 53-bit integer, so that every language's
//! JSON parser (which may hold numbers as doubles) reads it exactly.

use std::io::{self, BufReader, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use carrot_core::{Env, EnvError, EnvSpec, Mdp, Reset, Step};
use rand::Rng;
use serde::de::DeserializeOwned;
use serde_json::Value;

use crate::error::{quote, RemoteError};
use crate::protocol::{self, read_line_bounded, LineRead, ResetReply, SpecReply, StepReply, DEFAULT_MAX_REPLY_LINE};

/// How many bytes of the program's standard error are kept for error messages.
const STDERR_TAIL: usize = 2048;

/// A line (or the end) read from the child by the reader thread.
enum ChildLine {
    Line(Vec<u8>),
    TooLong,
    Eof,
    Failed(io::Error),
}

struct ChildTransport {
    command: String,
    child: Child,
    stdin: Option<ChildStdin>,
    lines: Receiver<ChildLine>,
    stderr: Arc<Mutex<Vec<u8>>>,
    stderr_done: Receiver<()>,
}

struct TcpTransport {
    addr: String,
    writer: TcpStream,
    reader: BufReader<TcpStream>,
    buf: Vec<u8>,
}

enum Transport {
    Child(Box<ChildTransport>),
    Tcp(TcpTransport),
}

/// An environment program, driven over protocol 1. Implements [`Env`].
pub struct RemoteEnv {
    transport: Transport,
    timeout: Duration,
    max_line: usize,
    reply: SpecReply,
    spec: EnvSpec,
    text: String,
    broken: Option<String>,
}

impl std::fmt::Debug for RemoteEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RemoteEnv").field("spec", &self.spec).field("timeout", &self.timeout).finish_non_exhaustive()
    }
}

impl RemoteEnv {
    /// Start `command_line` (split into words as a POSIX shell would, without
    /// running a shell) and ask for its spec. Its standard error is kept
    /// (the last 2 KiB) for error messages.
    pub fn spawn(command_line: &str, timeout: Duration) -> Result<RemoteEnv, RemoteError> {
        let words = shell_words::split(command_line)
            .map_err(|e| RemoteError::BadCommand { command: command_line.to_string(), what: e.to_string() })?;
        let Some((program, args)) = words.split_first() else {
            return Err(RemoteError::BadCommand { command: command_line.to_string(), what: "it is empty".into() });
        };
        let mut child = Command::new(program)
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|source| RemoteError::Spawn { command: command_line.to_string(), source })?;
        let (stdin, stdout, stderr) = match (child.stdin.take(), child.stdout.take(), child.stderr.take()) {
            (Some(a), Some(b), Some(c)) => (a, b, c),
            _ => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(RemoteError::Spawn {
                    command: command_line.to_string(),
                    source: io::Error::other("the program's pipes could not be opened"),
                });
            }
        };
        let max_line = DEFAULT_MAX_REPLY_LINE;
        let (tx, lines) = mpsc::channel();
        thread::spawn(move || {
            let mut r = BufReader::with_capacity(64 * 1024, stdout);
            let mut buf = Vec::new();
            loop {
                let msg = match read_line_bounded(&mut r, &mut buf, max_line) {
                    Ok(LineRead::Line) => ChildLine::Line(std::mem::take(&mut buf)),
                    Ok(LineRead::Eof) => ChildLine::Eof,
                    Ok(LineRead::TooLong) => ChildLine::TooLong,
                    Err(e) => ChildLine::Failed(e),
                };
                let last = !matches!(msg, ChildLine::Line(_));
                if tx.send(msg).is_err() || last {
                    return;
                }
            }
        });
        let tail = Arc::new(Mutex::new(Vec::new()));
        let (done_tx, stderr_done) = mpsc::channel();
        let keep = Arc::clone(&tail);
        thread::spawn(move || {
            let mut stderr = stderr;
            let mut chunk = [0u8; 4096];
            while let Ok(n) = stderr.read(&mut chunk) {
                if n == 0 {
                    break;
                }
                if let Ok(mut t) = keep.lock() {
                    t.extend_from_slice(&chunk[..n]);
                    if t.len() > STDERR_TAIL {
                        let cut = t.len() - STDERR_TAIL;
                        t.drain(..cut);
                    }
                }
            }
            let _ = done_tx.send(());
        });
        let transport = Transport::Child(Box::new(ChildTransport {
            command: command_line.to_string(),
            child,
            stdin: Some(stdin),
            lines,
            stderr: tail,
            stderr_done,
        }));
        RemoteEnv::start(transport, timeout, max_line)
    }

    /// Connect to a server (`carrot serve`, or any program speaking protocol
    /// 1 over TCP) and ask for its spec.
    pub fn connect(addr: &str, timeout: Duration) -> Result<RemoteEnv, RemoteError> {
        let connect_err = |source| RemoteError::Connect { addr: addr.to_string(), source };
        let mut last = io::Error::new(io::ErrorKind::NotFound, "the address resolves to nothing");
        let mut stream = None;
        for a in addr.to_socket_addrs().map_err(connect_err)? {
            match TcpStream::connect_timeout(&a, timeout) {
                Ok(s) => {
                    stream = Some(s);
                    break;
                }
                Err(e) => last = e,
            }
        }
        let stream = stream.ok_or_else(|| connect_err(last))?;
        let _ = stream.set_nodelay(true);
        let reader = BufReader::with_capacity(64 * 1024, stream.try_clone().map_err(connect_err)?);
        let transport =
            Transport::Tcp(TcpTransport { addr: addr.to_string(), writer: stream, reader, buf: Vec::new() });
        RemoteEnv::start(transport, timeout, DEFAULT_MAX_REPLY_LINE)
    }

    fn start(transport: Transport, timeout: Duration, max_line: usize) -> Result<RemoteEnv, RemoteError> {
        let placeholder = SpecReply {
            protocol: protocol::PROTOCOL_VERSION,
            states: None,
            actions: 1,
            percepts: None,
            state_names: None,
            action_names: None,
            percept_names: None,
            discount: None,
            max_steps: None,
        };
        let mut env = RemoteEnv {
            transport,
            timeout,
            max_line,
            spec: placeholder.to_env_spec(),
            reply: placeholder,
            text: String::new(),
            broken: None,
        };
        let request = protocol::spec_request();
        let (reply, line): (SpecReply, Vec<u8>) = env.call(&request)?;
        if let Err(what) = reply.check() {
            return Err(env.fail(RemoteError::Protocol { request, what, line: quote(&line) }));
        }
        env.spec = reply.to_env_spec();
        env.reply = reply;
        Ok(env)
    }

    /// The spec exactly as the program sent it (the discount may be absent).
    pub fn spec_reply(&self) -> &SpecReply {
        &self.reply
    }

    /// The time each request may take.
    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    /// Change the time each request may take (the `spec` request of
    /// [`spawn`](RemoteEnv::spawn) and [`connect`](RemoteEnv::connect) used the
    /// one given there, which also covers the program's start-up).
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.timeout = timeout;
    }

    /// Start an episode, with the given seed (or none: the program continues its own stream).
    pub fn reset_seeded(&mut self, seed: Option<u64>) -> Result<Reset, RemoteError> {
        let request = protocol::reset_request(seed);
        let (r, line): (ResetReply, Vec<u8>) = self.call(&request)?;
        self.check_indices(&request, &line, r.state, r.percept)?;
        self.text.clear();
        Ok(Reset { state: r.state, percept: r.percept })
    }

    /// Take `action`. An action outside the spec is refused here, before it is sent.
    pub fn step_action(&mut self, action: usize) -> Result<Step, RemoteError> {
        if action >= self.spec.actions {
            return Err(RemoteError::ActionOutOfRange { action, actions: self.spec.actions });
        }
        let request = protocol::step_request(action);
        let (r, line): (StepReply, Vec<u8>) = self.call(&request)?;
        self.check_indices(&request, &line, r.state, r.percept)?;
        if !r.reward.is_finite() {
            let what = String::from("`reward` is not a finite number");
            return Err(self.fail(RemoteError::Protocol { request, what, line: quote(&line) }));
        }
        self.text = r.text.unwrap_or_default();
        Ok(Step {
            state: r.state,
            percept: r.percept,
            reward: r.reward,
            terminated: r.terminated,
            truncated: r.truncated,
        })
    }

    /// The program's explicit model as gymnasium-json text, or `None` when it
    /// answers `no_model`.
    pub fn model_json(&mut self) -> Result<Option<String>, RemoteError> {
        let request = protocol::model_request();
        match self.call::<Value>(&request) {
            Ok((v, line)) => match v.get("model") {
                Some(m) if m.is_object() => Ok(Some(m.to_string())),
                _ => {
                    let what = String::from("expected an object in field `model`");
                    Err(self.fail(RemoteError::Protocol { request, what, line: quote(&line) }))
                }
            },
            Err(RemoteError::Reply { code, .. }) if code == protocol::ErrorCode::NoModel.as_str() => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// The program's explicit model, parsed, or `None` when it has none.
    pub fn model(&mut self) -> Result<Option<Mdp>, RemoteError> {
        let Some(text) = self.model_json()? else { return Ok(None) };
        carrot_formats::gym_json::parse(&text, "the model reply")
            .map(Some)
            .map_err(|e| RemoteError::Model { request: protocol::model_request(), what: e.to_string() })
    }

    /// Say goodbye: send `close`, wait for `{}` and (for a program) its exit.
    pub fn close(mut self) -> Result<(), RemoteError> {
        let request = protocol::close_request();
        self.call::<Value>(&request)?;
        self.broken = Some(String::from("the connection was closed"));
        if let Transport::Child(c) = &mut self.transport {
            c.stdin = None;
            let deadline = Instant::now() + self.timeout;
            while Instant::now() < deadline {
                if let Ok(Some(_)) = c.child.try_wait() {
                    return Ok(());
                }
                thread::sleep(Duration::from_millis(5));
            }
        }
        Ok(())
    }

    fn check_indices(
        &mut self,
        request: &str,
        line: &[u8],
        state: usize,
        percept: Option<usize>,
    ) -> Result<(), RemoteError> {
        let what = match (self.spec.states, percept, self.spec.percepts) {
            (Some(n), _, _) if state >= n => format!("state {state} is out of range: the spec has states 0..{n}"),
            (_, Some(p), Some(n)) if p >= n => format!("percept {p} is out of range: the spec has percepts 0..{n}"),
            (_, Some(p), None) if self.spec.states.is_some_and(|n| p >= n) => {
                format!("percept {p} is out of range: the spec declares no percepts, so percepts are states")
            }
            _ => return Ok(()),
        };
        Err(self.fail(RemoteError::Protocol { request: request.to_string(), what, line: quote(line) }))
    }

    fn fail(&mut self, e: RemoteError) -> RemoteError {
        if self.broken.is_none() {
            self.broken = Some(e.to_string());
        }
        e
    }

    /// Send `request`, read one reply and decode it as `T` (after checking
    /// it is JSON and not an error reply). Returns the reply line too.
    fn call<T: DeserializeOwned>(&mut self, request: &str) -> Result<(T, Vec<u8>), RemoteError> {
        if let Some(why) = &self.broken {
            return Err(RemoteError::Broken(why.clone()));
        }
        let line = match self.exchange(request) {
            Ok(l) => l,
            Err(e) => return Err(self.fail(e)),
        };
        let value: Value = match serde_json::from_slice(&line) {
            Ok(v @ Value::Object(_)) => v,
            Ok(_) => {
                let e = RemoteError::NotJson {
                    request: request.to_string(),
                    line: quote(&line),
                    error: String::from("expected a JSON object"),
                };
                return Err(self.fail(e));
            }
            Err(err) => {
                let e =
                    RemoteError::NotJson { request: request.to_string(), line: quote(&line), error: err.to_string() };
                return Err(self.fail(e));
            }
        };
        if let Some(err) = value.get("error") {
            return match serde_json::from_value::<protocol::ErrorBody>(err.clone()) {
                // A refusal leaves the connection in step: no `fail`.
                Ok(b) => Err(RemoteError::Reply { request: request.to_string(), code: b.code, message: b.message }),
                Err(e) => Err(self.fail(RemoteError::Protocol {
                    request: request.to_string(),
                    what: format!("bad error reply: {e}"),
                    line: quote(&line),
                })),
            };
        }
        match serde_json::from_value::<T>(value) {
            Ok(t) => Ok((t, line)),
            Err(e) => Err(self.fail(RemoteError::Protocol {
                request: request.to_string(),
                what: e.to_string(),
                line: quote(&line),
            })),
        }
    }

    /// Write the request line and read the reply line, within the timeout.
    fn exchange(&mut self, request: &str) -> Result<Vec<u8>, RemoteError> {
        let timeout = self.timeout;
        let max = self.max_line;
        let req = || request.to_string();
        match &mut self.transport {
            Transport::Child(c) => {
                let written = match c.stdin.as_mut() {
                    Some(stdin) => stdin
                        .write_all(request.as_bytes())
                        .and_then(|_| stdin.write_all(b"\n"))
                        .and_then(|_| stdin.flush()),
                    None => Err(io::Error::new(io::ErrorKind::BrokenPipe, "stdin closed")),
                };
                if written.is_err() {
                    return Err(c.exited(request));
                }
                match c.lines.recv_timeout(timeout) {
                    Ok(ChildLine::Line(l)) => Ok(l),
                    Ok(ChildLine::TooLong) => Err(RemoteError::LineTooLong { request: req(), max }),
                    Ok(ChildLine::Failed(source)) => Err(RemoteError::Io { request: req(), source }),
                    Ok(ChildLine::Eof) | Err(RecvTimeoutError::Disconnected) => Err(c.exited(request)),
                    Err(RecvTimeoutError::Timeout) => Err(RemoteError::Timeout { request: req(), timeout }),
                }
            }
            Transport::Tcp(t) => {
                let io_err = |source| RemoteError::Io { request: req(), source };
                let mut w = &t.writer;
                w.write_all(format!("{request}\n").as_bytes()).map_err(io_err)?;
                let deadline = Instant::now() + timeout;
                t.buf.clear();
                loop {
                    let left = deadline.saturating_duration_since(Instant::now());
                    if left.is_zero() {
                        return Err(RemoteError::Timeout { request: req(), timeout });
                    }
                    t.writer.set_read_timeout(Some(left)).map_err(io_err)?;
                    match read_line_bounded(&mut t.reader, &mut t.buf, max) {
                        Ok(LineRead::Line) => return Ok(std::mem::take(&mut t.buf)),
                        Ok(LineRead::Eof) => return Err(RemoteError::Closed { addr: t.addr.clone(), request: req() }),
                        Ok(LineRead::TooLong) => return Err(RemoteError::LineTooLong { request: req(), max }),
                        Err(e) if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut) => continue,
                        Err(e) if e.kind() == io::ErrorKind::ConnectionReset => {
                            return Err(RemoteError::Closed { addr: t.addr.clone(), request: req() })
                        }
                        Err(e) => return Err(io_err(e)),
                    }
                }
            }
        }
    }
}

impl ChildTransport {
    /// The program has gone: collect its exit status and the tail of its stderr.
    fn exited(&mut self, request: &str) -> RemoteError {
        self.stdin = None;
        let deadline = Instant::now() + Duration::from_secs(2);
        let status = loop {
            match self.child.try_wait() {
                Ok(Some(s)) => break s.to_string(),
                Ok(None) if Instant::now() < deadline => thread::sleep(Duration::from_millis(5)),
                Ok(None) => {
                    let _ = self.child.kill();
                    let _ = self.child.wait();
                    break String::from("it closed its output and was killed");
                }
                Err(e) => break format!("its status is unknown: {e}"),
            }
        };
        let _ = self.stderr_done.recv_timeout(Duration::from_millis(500));
        let stderr = self.stderr.lock().map(|t| String::from_utf8_lossy(&t).into_owned()).unwrap_or_default();
        RemoteError::Exited { command: self.command.clone(), request: request.to_string(), status, stderr }
    }
}

impl Drop for RemoteEnv {
    fn drop(&mut self) {
        match &mut self.transport {
            Transport::Child(c) => {
                if let Ok(Some(_)) = c.child.try_wait() {
                    return;
                }
                if self.broken.is_none() {
                    if let Some(stdin) = c.stdin.as_mut() {
                        let _ = stdin.write_all(b"{\"op\":\"close\"}\n");
                        let _ = stdin.flush();
                    }
                }
                c.stdin = None;
                let deadline = Instant::now() + Duration::from_millis(200);
                while Instant::now() < deadline {
                    if let Ok(Some(_)) = c.child.try_wait() {
                        return;
                    }
                    thread::sleep(Duration::from_millis(2));
                }
                let _ = c.child.kill();
                let _ = c.child.wait();
            }
            Transport::Tcp(t) => {
                if self.broken.is_none() {
                    let mut w = &t.writer;
                    let _ = w.write_all(b"{\"op\":\"close\"}\n");
                }
                let _ = t.writer.shutdown(std::net::Shutdown::Both);
            }
        }
    }
}

impl Env for RemoteEnv {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// Sends `reset` with the seed `rng.random::<u64>() >> 11` (53 bits).
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Reset, EnvError> {
        let seed = rng.random::<u64>() >> 11;
        self.reset_seeded(Some(seed)).map_err(|e| EnvError::new(e.to_string()))
    }

    fn step<R: Rng + ?Sized>(&mut self, action: usize, _rng: &mut R) -> Result<Step, EnvError> {
        self.step_action(action).map_err(|e| EnvError::new(e.to_string()))
    }

    fn text(&self) -> &str {
        &self.text
    }
}
