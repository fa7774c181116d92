//! [`Server`]: serve an environment to any number of clients over TCP.
//!
//! Each connection gets its own environment, made by an [`EnvFactory`], and
//! its own thread; the number of connections open at once is bounded
//! (a client over the limit gets a `busy` error reply and is closed). The
//! server listens on loopback addresses only unless [`ServerConfig::public`]
//! is set. A request line longer than [`ServerConfig::max_line`] gets a
//! `line_too_long` reply and the connection is closed without the rest of the
//! line being kept; a connection silent for [`ServerConfig::idle_timeout`]
//! gets `idle_timeout` and is closed. [`ShutdownHandle::shutdown`] (or
//! SIGINT/SIGTERM, after [`ShutdownHandle::on_signals`]) stops accepting,
//! closes every connection between requests and makes [`Server::run`] return.
//!
//! # Seeds
//!
//! An explicit model is served as [`MdpEnv`] through [`SeededEnv`]: each
//! connection has its own generator, started as `seeded(0)`; a `reset` with
//! a seed replaces it by `seeded(seed)`, a `reset` without one continues it.
//! So the same seeds give the same episodes whatever else is connected.

use std::io::{self, BufReader, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use carrot_core::{seeded, CarrotRng, Env, EnvError, EnvSpec, Mdp, MdpEnv, Reset, Step};
use serde_json::Value;

use crate::client::RemoteEnv;
use crate::error::RemoteError;
use crate::protocol::{self, read_line_bounded, ErrorCode, LineRead};

/// One connection's environment, as the server drives it: seeds come in as
/// numbers (not as an RNG), and the model, if any, as gymnasium-json text.
pub trait Session {
    /// The spec sent for `spec`.
    fn spec(&self) -> &EnvSpec;
    /// Start an episode; `None` continues the session's own random stream.
    fn reset(&mut self, seed: Option<u64>) -> Result<Reset, EnvError>;
    /// Take a step (the server has checked the action range and the episode state).
    fn step(&mut self, action: usize) -> Result<Step, EnvError>;
    /// The output text of the last step.
    fn text(&self) -> &str;
    /// The explicit model as gymnasium-json text, if there is one.
    fn model_json(&mut self) -> Result<Option<String>, EnvError>;
}

/// Any [`Env`] with a generator of its own: the session for built-in
/// environments and explicit models.
#[derive(Debug)]
pub struct SeededEnv<E> {
    env: E,
    rng: CarrotRng,
    model: Option<Arc<str>>,
}

impl<E: Env> SeededEnv<E> {
    /// Wrap `env`; `model_json` is what `model` answers (`None`: `no_model`).
    pub fn new(env: E, model_json: Option<Arc<str>>) -> SeededEnv<E> {
        SeededEnv { env, rng: seeded(0), model: model_json }
    }
}

impl<E: Env> Session for SeededEnv<E> {
    fn spec(&self) -> &EnvSpec {
        self.env.spec()
    }
    fn reset(&mut self, seed: Option<u64>) -> Result<Reset, EnvError> {
        if let Some(s) = seed {
            self.rng = seeded(s);
        }
        self.env.reset(&mut self.rng)
    }
    fn step(&mut self, action: usize) -> Result<Step, EnvError> {
        self.env.step(action, &mut self.rng)
    }
    fn text(&self) -> &str {
        self.env.text()
    }
    fn model_json(&mut self) -> Result<Option<String>, EnvError> {
        Ok(self.model.as_deref().map(str::to_string))
    }
}

/// A child program as a session (the proxy case): seeds are passed through as they came.
impl Session for RemoteEnv {
    fn spec(&self) -> &EnvSpec {
        Env::spec(self)
    }
    fn reset(&mut self, seed: Option<u64>) -> Result<Reset, EnvError> {
        self.reset_seeded(seed).map_err(|e| EnvError::new(e.to_string()))
    }
    fn step(&mut self, action: usize) -> Result<Step, EnvError> {
        self.step_action(action).map_err(|e| EnvError::new(e.to_string()))
    }
    fn text(&self) -> &str {
        Env::text(self)
    }
    fn model_json(&mut self) -> Result<Option<String>, EnvError> {
        RemoteEnv::model_json(self).map_err(|e| EnvError::new(e.to_string()))
    }
}

/// A function that opens a new session.
pub type SessionFn = dyn Fn() -> Result<Box<dyn Session>, EnvError> + Send + Sync;

/// What the server serves: how each connection gets its own environment.
#[derive(Clone)]
pub enum EnvFactory {
    /// An explicit model, run as [`MdpEnv`]; `model` answers with `json`.
    Model {
        /// The model.
        mdp: Arc<Mdp>,
        /// Its gymnasium-json text.
        json: Arc<str>,
    },
    /// A child program, one per connection (a proxy).
    Program {
        /// The command line.
        command: String,
        /// The timeout for each of its replies.
        timeout: Duration,
    },
    /// Anything else.
    Custom(Arc<SessionFn>),
}

impl std::fmt::Debug for EnvFactory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EnvFactory::Model { mdp, .. } => write!(f, "EnvFactory::Model({})", mdp.name()),
            EnvFactory::Program { command, .. } => write!(f, "EnvFactory::Program({command:?})"),
            EnvFactory::Custom(_) => f.write_str("EnvFactory::Custom"),
        }
    }
}

impl EnvFactory {
    /// Serve an explicit model.
    pub fn model(mdp: Arc<Mdp>) -> EnvFactory {
        let json: Arc<str> = carrot_formats::gym_json::to_string(&mdp).into();
        EnvFactory::Model { mdp, json }
    }
    /// Serve a child program: each connection starts its own.
    pub fn program(command: impl Into<String>, timeout: Duration) -> EnvFactory {
        EnvFactory::Program { command: command.into(), timeout }
    }
    /// Serve sessions made by `f`.
    pub fn custom(f: impl Fn() -> Result<Box<dyn Session>, EnvError> + Send + Sync + 'static) -> EnvFactory {
        EnvFactory::Custom(Arc::new(f))
    }
    /// Open a session and run `f` on it.
    pub fn with_session<T>(&self, f: impl FnOnce(&mut dyn Session) -> T) -> Result<T, EnvError> {
        match self {
            EnvFactory::Model { mdp, json } => {
                let mut s = SeededEnv::new(MdpEnv::new(mdp), Some(Arc::clone(json)));
                Ok(f(&mut s))
            }
            EnvFactory::Program { command, timeout } => {
                let mut env = RemoteEnv::spawn(command, *timeout).map_err(|e| EnvError::new(e.to_string()))?;
                Ok(f(&mut env))
            }
            EnvFactory::Custom(make) => {
                let mut s = make()?;
                Ok(f(s.as_mut()))
            }
        }
    }
}

/// Limits of a [`Server`].
#[derive(Debug, Clone, PartialEq)]
pub struct ServerConfig {
    /// Allow addresses other than loopback.
    pub public: bool,
    /// Connections served at once; more are refused with `busy`.
    pub max_connections: usize,
    /// A connection silent this long is closed.
    pub idle_timeout: Duration,
    /// The longest request line accepted, in bytes.
    pub max_line: usize,
}

impl Default for ServerConfig {
    /// Loopback only, 64 connections, 5 minutes idle, 1 MiB lines.
    fn default() -> ServerConfig {
        ServerConfig {
            public: false,
            max_connections: 64,
            idle_timeout: Duration::from_secs(300),
            max_line: protocol::DEFAULT_MAX_REQUEST_LINE,
        }
    }
}

/// Stops a running [`Server`]. Cheap to clone.
#[derive(Debug, Clone, Default)]
pub struct ShutdownHandle(Arc<AtomicBool>);

impl ShutdownHandle {
    /// Ask the server to stop.
    pub fn shutdown(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
    /// Whether a stop was asked for.
    pub fn is_shut_down(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
    /// Stop on SIGINT or SIGTERM (and SIGHUP). A process can install this once.
    pub fn on_signals(&self) -> Result<(), RemoteError> {
        let me = self.clone();
        ctrlc::set_handler(move || me.shutdown()).map_err(|e| RemoteError::Signal(e.to_string()))
    }
}

/// What a finished [`Server::run`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ServeSummary {
    /// Connections served.
    pub served: u64,
    /// Connections refused with `busy`.
    pub refused: u64,
}

/// A bound TCP server. See the module documentation.
#[derive(Debug)]
pub struct Server {
    listener: TcpListener,
    local: SocketAddr,
    config: ServerConfig,
    shutdown: ShutdownHandle,
}

/// How often blocked reads and the accept loop look at the shutdown flag.
const TICK: Duration = Duration::from_millis(50);

impl Server {
    /// Bind `addr` (`"127.0.0.1:0"` picks a free port; see [`Server::local_addr`]).
    /// Refuses non-loopback addresses unless `config.public`.
    pub fn bind(addr: &str, config: ServerConfig) -> Result<Server, RemoteError> {
        let bind_err = |source| RemoteError::Bind { addr: addr.to_string(), source };
        let addrs: Vec<SocketAddr> = addr.to_socket_addrs().map_err(bind_err)?.collect();
        if addrs.is_empty() {
            return Err(bind_err(io::Error::new(io::ErrorKind::NotFound, "the address resolves to nothing")));
        }
        if !config.public {
            if let Some(a) = addrs.iter().find(|a| !a.ip().is_loopback()) {
                return Err(RemoteError::NotLoopback { addr: a.to_string() });
            }
        }
        let listener = TcpListener::bind(&addrs[..]).map_err(bind_err)?;
        let local = listener.local_addr().map_err(bind_err)?;
        listener.set_nonblocking(true).map_err(bind_err)?;
        Ok(Server { listener, local, config, shutdown: ShutdownHandle::default() })
    }

    /// The address actually bound (with the port chosen by the system).
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// A handle that stops [`Server::run`].
    pub fn shutdown_handle(&self) -> ShutdownHandle {
        self.shutdown.clone()
    }

    /// Serve until shut down; returns after every connection has closed.
    pub fn run(self, factory: EnvFactory) -> Result<ServeSummary, RemoteError> {
        let factory = Arc::new(factory);
        let config = Arc::new(self.config);
        let mut workers: Vec<JoinHandle<()>> = Vec::new();
        let mut summary = ServeSummary::default();
        while !self.shutdown.is_shut_down() {
            match self.listener.accept() {
                Ok((stream, _peer)) => {
                    let _ = stream.set_nonblocking(false);
                    let _ = stream.set_nodelay(true);
                    workers.retain(|w| !w.is_finished());
                    if workers.len() >= config.max_connections {
                        summary.refused += 1;
                        let msg = format!("the server is serving its limit of {} connections", config.max_connections);
                        let _ = stream.set_write_timeout(Some(Duration::from_secs(1)));
                        let mut s = &stream;
                        let _ = s.write_all(format!("{}\n", protocol::error_reply(ErrorCode::Busy, &msg)).as_bytes());
                        linger_close(&stream);
                        continue;
                    }
                    summary.served += 1;
                    let (f, c, stop) = (Arc::clone(&factory), Arc::clone(&config), self.shutdown.clone());
                    workers.push(thread::spawn(move || serve_connection(stream, &f, &c, &stop)));
                }
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => thread::sleep(Duration::from_millis(5)),
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                // Out of file descriptors and the like: wait for connections to close.
                Err(_) => thread::sleep(TICK),
            }
        }
        for w in workers {
            let _ = w.join();
        }
        Ok(summary)
    }
}

/// At most this much of what a client is still sending is read (and
/// dropped) before its connection is closed.
const LINGER_BYTES: usize = 256 * 1024;

/// Half-close, then read (and drop) what the peer is still sending, for a
/// moment and up to [`LINGER_BYTES`], so that our last reply reaches it
/// before the socket closes (closing with unread input would reset the
/// connection and could destroy the reply in flight).
fn linger_close(stream: &TcpStream) {
    let _ = stream.shutdown(Shutdown::Write);
    let _ = stream.set_read_timeout(Some(Duration::from_millis(50)));
    let deadline = Instant::now() + Duration::from_millis(250);
    let mut sink = [0u8; 16 * 1024];
    let mut s = stream;
    let mut drained = 0;
    while Instant::now() < deadline && drained < LINGER_BYTES {
        match s.read(&mut sink) {
            Ok(0) => break,
            Ok(n) => drained += n,
            Err(e) if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut) => {}
            Err(_) => break,
        }
    }
}

fn send(stream: &TcpStream, line: &str) -> io::Result<()> {
    let mut s = stream;
    let mut out = String::with_capacity(line.len() + 1);
    out.push_str(line);
    out.push('\n');
    s.write_all(out.as_bytes())
}

fn serve_connection(stream: TcpStream, factory: &EnvFactory, config: &ServerConfig, stop: &ShutdownHandle) {
    let _ = stream.set_write_timeout(Some(config.idle_timeout.max(Duration::from_secs(1))));
    let opened = factory.with_session(|session| run_session(&stream, session, config, stop));
    match opened {
        Ok(Ok(Ending::Linger)) => linger_close(&stream),
        Ok(_) => {
            let _ = stream.shutdown(Shutdown::Both);
        }
        Err(e) => {
            let _ = send(&stream, &protocol::error_reply(ErrorCode::EnvFailed, &e.message));
            linger_close(&stream);
        }
    }
}

/// How a session ended.
enum Ending {
    /// Closed normally.
    Closed,
    /// Closed after an error reply the client should still read.
    Linger,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Phase {
    NoEpisode,
    Running,
    Over,
}

fn run_session(
    stream: &TcpStream,
    session: &mut dyn Session,
    config: &ServerConfig,
    stop: &ShutdownHandle,
) -> io::Result<Ending> {
    stream.set_read_timeout(Some(TICK))?;
    let mut reader = BufReader::with_capacity(64 * 1024, stream);
    let mut buf = Vec::new();
    let mut phase = Phase::NoEpisode;
    let mut last = Instant::now();
    loop {
        if stop.is_shut_down() {
            return Ok(Ending::Closed);
        }
        match read_line_bounded(&mut reader, &mut buf, config.max_line) {
            Ok(LineRead::Eof) => return Ok(Ending::Closed),
            Ok(LineRead::TooLong) => {
                let msg = format!("the request line is longer than {} bytes; closing the connection", config.max_line);
                send(stream, &protocol::error_reply(ErrorCode::LineTooLong, &msg))?;
                return Ok(Ending::Linger);
            }
            Ok(LineRead::Line) => {
                last = Instant::now();
                let line = std::mem::take(&mut buf);
                if line.iter().all(u8::is_ascii_whitespace) {
                    continue;
                }
                let (reply, after) = answer(&line, session, &mut phase);
                send(stream, &reply)?;
                if let Some(ending) = after {
                    return Ok(ending);
                }
            }
            Err(e) if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut) => {
                if last.elapsed() >= config.idle_timeout {
                    let msg = format!("no request for {} s; closing the connection", config.idle_timeout.as_secs_f64());
                    send(stream, &protocol::error_reply(ErrorCode::IdleTimeout, &msg))?;
                    return Ok(Ending::Linger);
                }
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
}

/// The reply to one request line, and whether the connection ends after it.
fn answer(line: &[u8], session: &mut dyn Session, phase: &mut Phase) -> (String, Option<Ending>) {
    let bad = |msg: String| (protocol::error_reply(ErrorCode::BadRequest, &msg), None);
    let v: Value = match serde_json::from_slice(line) {
        Ok(v) => v,
        Err(e) => return bad(format!("the request is not JSON: {e}")),
    };
    let Some(obj) = v.as_object() else { return bad(String::from("the request must be a JSON object")) };
    let Some(op) = obj.get("op") else { return bad(String::from("the request has no field `op`")) };
    let Some(op) = op.as_str() else { return bad(format!("`op` must be a string, found {op}")) };
    let failed = |e: EnvError| (protocol::error_reply(ErrorCode::EnvFailed, &e.message), Some(Ending::Linger));
    match op {
        "spec" => (protocol::spec_reply(session.spec()), None),
        "reset" => {
            let seed = match obj.get("seed") {
                None | Some(Value::Null) => None,
                Some(s) => match s.as_u64() {
                    Some(s) => Some(s),
                    None => return bad(format!("`seed` must be a non-negative integer, found {s}")),
                },
            };
            match session.reset(seed) {
                Ok(r) => {
                    *phase = Phase::Running;
                    (protocol::reset_reply(&r), None)
                }
                Err(e) => failed(e),
            }
        }
        "step" => {
            let actions = session.spec().actions;
            let action = match obj.get("action") {
                None => return bad(String::from("`step` needs the field `action`")),
                Some(a) => match a.as_u64() {
                    Some(a) if a < actions as u64 => a as usize,
                    _ => {
                        let msg = format!("action {a} is out of range: the environment has actions 0..{actions}");
                        return (protocol::error_reply(ErrorCode::InvalidAction, &msg), None);
                    }
                },
            };
            match *phase {
                Phase::NoEpisode => {
                    let msg = "step before reset: send {\"op\":\"reset\"} first";
                    return (protocol::error_reply(ErrorCode::NoEpisode, msg), None);
                }
                Phase::Over => {
                    let msg = "the episode is over (terminated or truncated): send {\"op\":\"reset\"} to start another";
                    return (protocol::error_reply(ErrorCode::EpisodeOver, msg), None);
                }
                Phase::Running => {}
            }
            match session.step(action) {
                Ok(s) => {
                    if s.terminated || s.truncated {
                        *phase = Phase::Over;
                    }
                    (protocol::step_reply(&s, session.text()), None)
                }
                Err(e) => failed(e),
            }
        }
        "model" => match session.model_json() {
            Ok(Some(m)) => (protocol::model_reply(&m), None),
            Ok(None) => {
                (protocol::error_reply(ErrorCode::NoModel, "this environment has no explicit model to send"), None)
            }
            Err(e) => failed(e),
        },
        "close" => (String::from("{}"), Some(Ending::Closed)),
        other => {
            let msg = format!("unknown op {other:?}: expected spec, reset, step, model or close");
            (protocol::error_reply(ErrorCode::UnknownOp, &msg), None)
        }
    }
}
