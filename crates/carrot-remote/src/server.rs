//! [`Server`]: serve an environment to any number of clients over TCP.
//!
//! Each connection gets its own environment, made by an [`EnvFactory`], and
//! its own thread; the number of connections open at once is bounded. At
//! the limit, a new client takes the place of the connection idle the
//! longest, if that one has been idle for [`ServerConfig::evict_idle_after`]
//! (it gets `idle_timeout` and is closed); otherwise the newcomer gets
//! `busy`. Idle clients cannot lock others out, and active ones are not cut.
//! The server listens on loopback addresses only unless
//! [`ServerConfig::public`] is set.
//!
//! # Deadlines and memory
//!
//! A request line longer than [`ServerConfig::max_line`] gets a
//! `line_too_long` reply and the connection is closed without the rest of the
//! line being kept; a connection silent for [`ServerConfig::idle_timeout`],
//! or whose request line is not complete within it (one deadline, however
//! the bytes trickle in), gets `idle_timeout` and is closed. A reply the
//! client does not take within [`ServerConfig::write_timeout`] ends the
//! connection. A served model's text and spec are written from one shared
//! copy; a reply built for one connection is capped by
//! [`ServerConfig::max_reply_buffer`]. [`ShutdownHandle::shutdown`] (or
//! SIGINT/SIGTERM, after [`ShutdownHandle::on_signals`]) stops accepting,
//! closes every connection within about 50 ms, also in the middle of a
//! reply, and makes [`Server::run`] return.
//!
//! # Seeds
//!
//! An explicit model is served as [`MdpEnv`] through [`SeededEnv`]: each
//! connection has its own generator, started as `seeded(0)`; a `reset` with
//! a seed replaces it by `seeded(seed)`, a `reset` without one continues it.
//! So the same seeds give the same episodes whatever else is connected.

use std::io::{self, BufReader, Read};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use carrot_core::{seeded, CarrotRng, Env, EnvError, EnvSpec, Mdp, MdpEnv, Reset, Step};
use serde::de::IgnoredAny;
use serde::Deserialize;
use serde_json::value::RawValue;

use crate::client::{RemoteEnv, READ_BUFFER};
use crate::deadline::{write_all_until, DeadlineStream};
use crate::error::RemoteError;
use crate::limits::Limits;
use crate::protocol::{self, read_line_bounded, ErrorCode, LineRead};
pub use crate::shutdown::ShutdownHandle;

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
    /// The explicit model as gymnasium-json text, if there is one. It is
    /// written to the client from this text, not copied: share one text
    /// between sessions of the same model.
    fn model_json(&mut self) -> Result<Option<Arc<str>>, EnvError>;
    /// The reply line to `spec`; the default builds it from [`Session::spec`].
    /// Like the model, it is written from this text, not copied.
    fn spec_line(&self) -> Arc<str> {
        protocol::spec_reply(self.spec()).into()
    }
    /// The server's stop handle, given when the session opens: a session
    /// whose calls can block (a proxied program) gives up when it is shut
    /// down. The default ignores it.
    fn stop_on(&mut self, _stop: &ShutdownHandle) {}
}

/// Any [`Env`] with a generator of its own: the session for built-in
/// environments and explicit models.
#[derive(Debug)]
pub struct SeededEnv<E> {
    env: E,
    rng: CarrotRng,
    model: Option<Arc<str>>,
    spec_line: Arc<str>,
}

impl<E: Env> SeededEnv<E> {
    /// Wrap `env`; `model_json` is what `model` answers (`None`: `no_model`).
    pub fn new(env: E, model_json: Option<Arc<str>>) -> SeededEnv<E> {
        let spec_line = protocol::spec_reply(env.spec()).into();
        SeededEnv::sharing(env, model_json, spec_line)
    }

    /// Wrap `env`, answering `spec` with `spec_line` (the reply line to
    /// `spec` for `env`'s spec, shared between the sessions of one model).
    pub fn sharing(env: E, model_json: Option<Arc<str>>, spec_line: Arc<str>) -> SeededEnv<E> {
        SeededEnv { env, rng: seeded(0), model: model_json, spec_line }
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
    fn model_json(&mut self) -> Result<Option<Arc<str>>, EnvError> {
        Ok(self.model.clone())
    }
    fn spec_line(&self) -> Arc<str> {
        Arc::clone(&self.spec_line)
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
    fn model_json(&mut self) -> Result<Option<Arc<str>>, EnvError> {
        RemoteEnv::model_json(self).map(|m| m.map(Arc::from)).map_err(|e| EnvError::new(e.to_string()))
    }
    fn stop_on(&mut self, stop: &ShutdownHandle) {
        RemoteEnv::stop_on(self, stop.clone());
    }
}

/// A function that opens a new session.
pub type SessionFn = dyn Fn() -> Result<Box<dyn Session>, EnvError> + Send + Sync;

/// What the server serves: how each connection gets its own environment.
#[derive(Clone)]
pub enum EnvFactory {
    /// An explicit model, run as [`MdpEnv`]; `model` answers with `json`.
    /// Every connection shares the one text of the model and of its spec.
    Model {
        /// The model.
        mdp: Arc<Mdp>,
        /// Its gymnasium-json text.
        json: Arc<str>,
        /// The reply line to `spec`.
        spec_line: Arc<str>,
    },
    /// A child program, one per connection (a proxy).
    Program {
        /// The command line.
        command: String,
        /// The timeout for each of its replies.
        timeout: Duration,
        /// The caps on its replies (so on what one connection holds of them).
        limits: Limits,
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
        let spec_line: Arc<str> = protocol::spec_reply(MdpEnv::new(&mdp).spec()).into();
        EnvFactory::Model { mdp, json, spec_line }
    }
    /// Serve a child program: each connection starts its own, with the default [`Limits`].
    pub fn program(command: impl Into<String>, timeout: Duration) -> EnvFactory {
        EnvFactory::program_with(command, timeout, Limits::default())
    }
    /// Serve a child program, its replies held to `limits`.
    pub fn program_with(command: impl Into<String>, timeout: Duration, limits: Limits) -> EnvFactory {
        EnvFactory::Program { command: command.into(), timeout, limits }
    }
    /// Serve sessions made by `f`.
    pub fn custom(f: impl Fn() -> Result<Box<dyn Session>, EnvError> + Send + Sync + 'static) -> EnvFactory {
        EnvFactory::Custom(Arc::new(f))
    }
    /// Open a session and run `f` on it.
    pub fn with_session<T>(&self, f: impl FnOnce(&mut dyn Session) -> T) -> Result<T, EnvError> {
        match self {
            EnvFactory::Model { mdp, json, spec_line } => {
                let mut s = SeededEnv::sharing(MdpEnv::timed(mdp), Some(Arc::clone(json)), Arc::clone(spec_line));
                Ok(f(&mut s))
            }
            EnvFactory::Program { command, timeout, limits } => {
                let mut env =
                    RemoteEnv::spawn_with(command, *timeout, *limits).map_err(|e| EnvError::new(e.to_string()))?;
                Ok(f(&mut env))
            }
            EnvFactory::Custom(make) => {
                let mut s = make()?;
                Ok(f(s.as_mut()))
            }
        }
    }
}

/// Limits of a [`Server`]. One connection holds at most `max_line` +
/// `max_reply_buffer` + 64 KiB of its own (a request line, a reply being
/// built, a read buffer) plus its environment (for a served model,
/// [`MdpEnv`] copies the spec's names); a served model's text and spec
/// reply are shared by all connections, so the server's memory is bounded
/// by `max_connections` times that, plus one model.
#[derive(Debug, Clone, PartialEq)]
pub struct ServerConfig {
    /// Allow addresses other than loopback.
    pub public: bool,
    /// Connections served at once. When a client arrives at the limit, the
    /// connection idle the longest is closed for it (`idle_timeout`) if it
    /// has been idle at least `evict_idle_after`; otherwise the newcomer
    /// gets `busy`.
    pub max_connections: usize,
    /// A connection silent this long is closed; a request line must also be
    /// complete within this time of the previous request (a client that
    /// trickles a line is cut off too).
    pub idle_timeout: Duration,
    /// Under pressure (at `max_connections`), a connection idle this long
    /// may be closed to make room for a new client.
    pub evict_idle_after: Duration,
    /// A reply the client does not take within this time is abandoned and
    /// the connection closed.
    pub write_timeout: Duration,
    /// The longest request line accepted, in bytes.
    pub max_line: usize,
    /// The most bytes a reply built for one connection may have (spec,
    /// reset and step replies, errors); a longer one is refused with
    /// `env_failed`. A served model and its spec are never built per
    /// connection: they are written from the one shared text.
    pub max_reply_buffer: usize,
}

/// Default [`ServerConfig::max_connections`].
pub const DEFAULT_MAX_CONNECTIONS: usize = 64;
/// Default [`ServerConfig::idle_timeout`].
pub const DEFAULT_IDLE_TIMEOUT: Duration = Duration::from_secs(300);
/// Default [`ServerConfig::evict_idle_after`].
pub const DEFAULT_EVICT_IDLE_AFTER: Duration = Duration::from_secs(1);
/// Default [`ServerConfig::write_timeout`].
pub const DEFAULT_WRITE_TIMEOUT: Duration = Duration::from_secs(30);
/// Default [`ServerConfig::max_reply_buffer`] (16 MiB).
pub const DEFAULT_MAX_REPLY_BUFFER: usize = 16 << 20;

impl Default for ServerConfig {
    /// Loopback only, 64 connections, 5 minutes idle (1 s when full), 30 s
    /// to take a reply, 1 MiB request lines, 16 MiB built replies.
    fn default() -> ServerConfig {
        ServerConfig {
            public: false,
            max_connections: DEFAULT_MAX_CONNECTIONS,
            idle_timeout: DEFAULT_IDLE_TIMEOUT,
            evict_idle_after: DEFAULT_EVICT_IDLE_AFTER,
            write_timeout: DEFAULT_WRITE_TIMEOUT,
            max_line: protocol::DEFAULT_MAX_REQUEST_LINE,
            max_reply_buffer: DEFAULT_MAX_REPLY_BUFFER,
        }
    }
}

/// What a finished [`Server::run`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ServeSummary {
    /// Connections served.
    pub served: u64,
    /// Connections refused with `busy`.
    pub refused: u64,
    /// Idle connections closed to make room for a new client.
    pub evicted: u64,
    /// The largest reply built for one connection, in bytes (at most
    /// [`ServerConfig::max_reply_buffer`]; shared texts are not built).
    pub peak_reply_buffer: usize,
}

/// A bound TCP server. See the module documentation.
#[derive(Debug)]
pub struct Server {
    listener: TcpListener,
    local: SocketAddr,
    config: ServerConfig,
    shutdown: ShutdownHandle,
}

/// How often blocked reads and writes, and the accept loop, look at the
/// shutdown flag (so a stop takes about this long, whatever clients do).
const TICK: Duration = Duration::from_millis(50);

/// One connection as the accept loop sees it.
#[derive(Debug)]
struct Slot {
    /// Milliseconds after the server's start at which the last request was
    /// answered; [`IN_REQUEST`] while one is being answered.
    last_request_ms: AtomicU64,
    /// Set by the accept loop: close this connection to make room.
    evict: AtomicBool,
}

/// [`Slot::last_request_ms`] of a connection answering a request: it is never
/// the longest idle, so a request in progress is not cut for a newcomer (a
/// client slow to take its reply is bounded by the write deadline instead).
const IN_REQUEST: u64 = u64::MAX;

/// What the connections share.
struct Shared {
    factory: EnvFactory,
    config: ServerConfig,
    stop: ShutdownHandle,
    started: Instant,
    peak_reply_buffer: AtomicUsize,
}

impl Shared {
    fn now_ms(&self) -> u64 {
        u64::try_from(self.started.elapsed().as_millis()).unwrap_or(u64::MAX)
    }
}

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

    /// Serve until shut down; returns after every connection has closed
    /// (within about 50 ms of the stop; a proxied program's request in
    /// progress is given up, and the program gets 0.2 s to exit before its
    /// process group is killed).
    pub fn run(self, factory: EnvFactory) -> Result<ServeSummary, RemoteError> {
        let shared = Arc::new(Shared {
            factory,
            config: self.config,
            stop: self.shutdown.clone(),
            started: Instant::now(),
            peak_reply_buffer: AtomicUsize::new(0),
        });
        let config = &shared.config;
        let mut workers: Vec<(JoinHandle<()>, Arc<Slot>)> = Vec::new();
        let refusing = Arc::new(AtomicUsize::new(0));
        let mut summary = ServeSummary::default();
        while !self.shutdown.is_shut_down() {
            match self.listener.accept() {
                Ok((stream, _peer)) => {
                    let _ = stream.set_nonblocking(false);
                    let _ = stream.set_nodelay(true);
                    workers.retain(|(w, _)| !w.is_finished());
                    let live = workers.iter().filter(|(_, s)| !s.evict.load(Ordering::SeqCst)).count();
                    if live >= config.max_connections {
                        if evict_longest_idle(&workers, &shared) {
                            summary.evicted += 1;
                        } else {
                            summary.refused += 1;
                            refuse_busy(stream, config.max_connections, &refusing);
                            continue;
                        }
                    }
                    summary.served += 1;
                    let slot = Arc::new(Slot {
                        last_request_ms: AtomicU64::new(shared.now_ms()),
                        evict: AtomicBool::new(false),
                    });
                    let (sh, sl) = (Arc::clone(&shared), Arc::clone(&slot));
                    workers.push((thread::spawn(move || serve_connection(stream, &sh, &sl)), slot));
                }
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => thread::sleep(Duration::from_millis(5)),
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                // Out of file descriptors and the like: wait for connections to close.
                Err(_) => thread::sleep(TICK),
            }
        }
        for (w, _) in workers {
            let _ = w.join();
        }
        summary.peak_reply_buffer = shared.peak_reply_buffer.load(Ordering::SeqCst);
        Ok(summary)
    }
}

/// Mark the connection idle the longest for closing, if it has been idle
/// at least [`ServerConfig::evict_idle_after`]; false if none has.
fn evict_longest_idle(workers: &[(JoinHandle<()>, Arc<Slot>)], shared: &Shared) -> bool {
    let now = shared.now_ms();
    let min_idle = u64::try_from(shared.config.evict_idle_after.as_millis()).unwrap_or(u64::MAX);
    let oldest = workers
        .iter()
        .map(|(_, s)| s)
        .filter(|s| !s.evict.load(Ordering::SeqCst))
        .map(|s| (s, s.last_request_ms.load(Ordering::SeqCst)))
        .filter(|&(_, last)| last != IN_REQUEST)
        .min_by_key(|&(_, last)| last);
    match oldest {
        Some((s, last)) if now.saturating_sub(last) >= min_idle => {
            s.evict.store(true, Ordering::SeqCst);
            true
        }
        _ => false,
    }
}

/// At most this many `busy` replies are being delivered at once; past
/// that, a client over the limit is closed without one.
const MAX_REFUSING: usize = 64;

/// Tell a client over the limit that the server is busy, and close, in a
/// thread of its own, so that a client that does not read cannot slow the
/// accept loop down.
fn refuse_busy(stream: TcpStream, max_connections: usize, refusing: &Arc<AtomicUsize>) {
    if refusing.fetch_add(1, Ordering::SeqCst) >= MAX_REFUSING {
        refusing.fetch_sub(1, Ordering::SeqCst);
        let _ = stream.shutdown(Shutdown::Both);
        return;
    }
    let refusing = Arc::clone(refusing);
    thread::spawn(move || {
        let msg = format!("the server is serving its limit of {max_connections} connections, none of them idle");
        let line = format!("{}\n", protocol::error_reply(ErrorCode::Busy, &msg));
        let _ = write_all_until(&stream, line.as_bytes(), Instant::now() + TICK * 4, TICK, &|| false);
        linger_close(&stream);
        refusing.fetch_sub(1, Ordering::SeqCst);
    });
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

/// A reply: built for this connection, or a text shared with others.
enum Reply {
    Built(String),
    /// A whole reply line (the spec).
    Shared(Arc<str>),
    /// A model's text, sent as `{"model":TEXT}`.
    Model(Arc<str>),
}

impl Reply {
    fn error(code: ErrorCode, message: &str) -> Reply {
        Reply::Built(protocol::error_reply(code, message))
    }
}

/// One connection's writing side: every write has the deadline
/// [`ServerConfig::write_timeout`] and stops when the server stops or the
/// connection is evicted.
struct Conn<'a> {
    stream: &'a TcpStream,
    shared: &'a Shared,
    slot: &'a Slot,
}

impl Conn<'_> {
    fn closing(&self) -> bool {
        self.shared.stop.is_shut_down() || self.slot.evict.load(Ordering::SeqCst)
    }

    fn send(&self, reply: &Reply) -> io::Result<()> {
        let deadline = Instant::now() + self.shared.config.write_timeout;
        let stop = || self.closing();
        let parts: [&str; 3] = match reply {
            Reply::Built(line) => {
                self.shared.peak_reply_buffer.fetch_max(line.len(), Ordering::SeqCst);
                ["", line, ""]
            }
            Reply::Shared(line) => ["", line, ""],
            Reply::Model(text) => [protocol::MODEL_REPLY_OPEN, text.trim(), protocol::MODEL_REPLY_CLOSE],
        };
        for part in parts.into_iter().chain(["\n"]) {
            write_all_until(self.stream, part.as_bytes(), deadline, TICK, &stop)?;
        }
        Ok(())
    }
}

fn serve_connection(stream: TcpStream, shared: &Shared, slot: &Slot) {
    let conn = Conn { stream: &stream, shared, slot };
    let opened = shared.factory.with_session(|session| run_session(&conn, session));
    match opened {
        Ok(Ok(Ending::Linger)) => linger_close(&stream),
        Ok(_) => {
            let _ = stream.shutdown(Shutdown::Both);
        }
        Err(e) => {
            let _ = conn.send(&Reply::error(ErrorCode::EnvFailed, &e.message));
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

fn run_session(conn: &Conn<'_>, session: &mut dyn Session) -> io::Result<Ending> {
    session.stop_on(&conn.shared.stop);
    let config = &conn.shared.config;
    let mut reader = BufReader::with_capacity(READ_BUFFER, DeadlineStream::new(conn.stream.try_clone()?));
    let mut buf = Vec::new();
    let mut phase = Phase::NoEpisode;
    let mut last = Instant::now();
    loop {
        if conn.shared.stop.is_shut_down() {
            return Ok(Ending::Closed);
        }
        if conn.slot.evict.load(Ordering::SeqCst) {
            let msg = format!(
                "no request for {:.1} s while the server is full; closing the connection to make room",
                last.elapsed().as_secs_f64()
            );
            let _ = write_all_until(
                conn.stream,
                format!("{}\n", protocol::error_reply(ErrorCode::IdleTimeout, &msg)).as_bytes(),
                Instant::now() + TICK * 4,
                TICK,
                &|| conn.shared.stop.is_shut_down(),
            );
            return Ok(Ending::Linger);
        }
        reader.get_mut().set_deadline(last + config.idle_timeout, TICK);
        match read_line_bounded(&mut reader, &mut buf, config.max_line) {
            Ok(LineRead::Eof) => return Ok(Ending::Closed),
            Ok(LineRead::TooLong) => {
                let msg = format!("the request line is longer than {} bytes; closing the connection", config.max_line);
                conn.send(&Reply::error(ErrorCode::LineTooLong, &msg))?;
                return Ok(Ending::Linger);
            }
            Ok(LineRead::Line) => {
                let line = std::mem::take(&mut buf);
                conn.slot.last_request_ms.store(IN_REQUEST, Ordering::SeqCst);
                let (reply, after) = answer(&line, session, &mut phase, config.max_reply_buffer);
                drop(line);
                conn.send(&reply)?;
                conn.slot.last_request_ms.store(conn.shared.now_ms(), Ordering::SeqCst);
                last = Instant::now();
                if let Some(ending) = after {
                    return Ok(ending);
                }
            }
            Err(e) if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut) => {
                if last.elapsed() >= config.idle_timeout {
                    let msg = if buf.is_empty() {
                        format!("no request for {} s; closing the connection", config.idle_timeout.as_secs_f64())
                    } else {
                        format!(
                            "the request line was not complete within {} s; closing the connection",
                            config.idle_timeout.as_secs_f64()
                        )
                    };
                    conn.send(&Reply::error(ErrorCode::IdleTimeout, &msg))?;
                    return Ok(Ending::Linger);
                }
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
}

/// The reply to one request line, and whether the connection ends after it.
fn answer(line: &[u8], session: &mut dyn Session, phase: &mut Phase, max_reply: usize) -> (Reply, Option<Ending>) {
    let (reply, after) = answer_built(line, session, phase);
    match reply {
        Reply::Built(text) if text.len() > max_reply => {
            let msg = format!(
                "the reply would be {} bytes, more than the server's cap of {max_reply} (max_reply_buffer; raise it \
                 with --max-reply-buffer)",
                text.len()
            );
            (Reply::error(ErrorCode::EnvFailed, &msg), Some(Ending::Linger))
        }
        reply => (reply, after),
    }
}

/// A request's fields, as raw JSON text: decoding one builds no JSON tree,
/// so a request costs about its own length whatever it holds (other fields
/// are skipped, not kept).
#[derive(Deserialize)]
struct RawRequest<'a> {
    #[serde(borrow, default)]
    op: Option<&'a RawValue>,
    #[serde(borrow, default)]
    seed: Option<&'a RawValue>,
    #[serde(borrow, default)]
    action: Option<&'a RawValue>,
}

fn answer_built(line: &[u8], session: &mut dyn Session, phase: &mut Phase) -> (Reply, Option<Ending>) {
    let bad = |msg: String| (Reply::error(ErrorCode::BadRequest, &msg), None);
    // A field's JSON text for a message, cut after 200 characters.
    let raw = |v: &RawValue| {
        let text = v.get();
        match text.char_indices().nth(200) {
            Some((i, _)) => format!("{}...", &text[..i]),
            None => text.to_string(),
        }
    };
    if line.iter().all(u8::is_ascii_whitespace) {
        // Every line gets its reply, a blank one too (docs/protocol.md): a client waiting on it is not left hanging.
        return bad(String::from("the request line is blank: expected a JSON object such as {\"op\":\"spec\"}"));
    }
    if line.iter().find(|b| !b.is_ascii_whitespace()) != Some(&b'{') {
        return match serde_json::from_slice::<IgnoredAny>(line) {
            Ok(_) => bad(String::from("the request must be a JSON object")),
            Err(e) => bad(format!("the request is not JSON: {e}")),
        };
    }
    let req: RawRequest<'_> = match serde_json::from_slice(line) {
        Ok(r) => r,
        Err(e) => return bad(format!("the request is not JSON: {e}")),
    };
    let Some(op) = req.op else { return bad(String::from("the request has no field `op`")) };
    let Ok(op) = serde_json::from_str::<std::borrow::Cow<'_, str>>(op.get()) else {
        return bad(format!("`op` must be a string, found {}", raw(op)));
    };
    let failed = |e: EnvError| (Reply::error(ErrorCode::EnvFailed, &e.message), Some(Ending::Linger));
    match op.as_ref() {
        "spec" => (Reply::Shared(session.spec_line()), None),
        "reset" => {
            let seed = match req.seed {
                None => None,
                Some(s) => match serde_json::from_str::<u64>(s.get()) {
                    Ok(s) => Some(s),
                    Err(_) => return bad(format!("`seed` must be a non-negative integer, found {}", raw(s))),
                },
            };
            match session.reset(seed) {
                Ok(r) => {
                    *phase = Phase::Running;
                    (Reply::Built(protocol::reset_reply(&r)), None)
                }
                Err(e) => failed(e),
            }
        }
        "step" => {
            let actions = session.spec().actions;
            let action = match req.action {
                None => return bad(String::from("`step` needs the field `action`")),
                Some(a) => match serde_json::from_str::<u64>(a.get()) {
                    Ok(a) if a < actions as u64 => a as usize,
                    _ => {
                        let msg =
                            format!("action {} is out of range: the environment has actions 0..{actions}", raw(a));
                        return (Reply::error(ErrorCode::InvalidAction, &msg), None);
                    }
                },
            };
            match *phase {
                Phase::NoEpisode => {
                    let msg = "step before reset: send {\"op\":\"reset\"} first";
                    return (Reply::error(ErrorCode::NoEpisode, msg), None);
                }
                Phase::Over => {
                    let msg = "the episode is over (terminated or truncated): send {\"op\":\"reset\"} to start another";
                    return (Reply::error(ErrorCode::EpisodeOver, msg), None);
                }
                Phase::Running => {}
            }
            match session.step(action) {
                Ok(s) => {
                    if s.terminated || s.truncated {
                        *phase = Phase::Over;
                    }
                    (Reply::Built(protocol::step_reply(&s, session.text())), None)
                }
                Err(e) => failed(e),
            }
        }
        "model" => match session.model_json() {
            Ok(Some(m)) => (Reply::Model(m), None),
            Ok(None) => (Reply::error(ErrorCode::NoModel, "this environment has no explicit model to send"), None),
            Err(e) => failed(e),
        },
        "close" => (Reply::Built(String::from("{}")), Some(Ending::Closed)),
        other => {
            let msg = format!("unknown op {other:?}: expected spec, reset, step, model or close");
            (Reply::error(ErrorCode::UnknownOp, &msg), None)
        }
    }
}
