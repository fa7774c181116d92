//! [`RemoteEnv`]: an environment that lives in another program, driven
//! over protocol 1, either as a child process (stdin/stdout) or over TCP.
//!
//! Every call sends one request line and reads one reply line, both within
//! one deadline, the timeout from the call's start (a program that stops
//! reading, or trickles its reply, is cut off there). A reply that is late,
//! is not JSON, misses a field, names a state outside the spec, or is over a
//! cap of [`Limits`] is an error that names the request and quotes the
//! reply; after such an error the connection is out of step and every later
//! call fails with [`RemoteError::Broken`].
//!
//! # Programs
//!
//! A program runs in a process group of its own, with one I/O thread that
//! writes each request and then reads its one reply (nothing is read ahead,
//! so at most one reply line is queued) and one thread that keeps the tail
//! of its standard error. Dropping the environment closes its input, gives
//! it 0.2 s to exit and kills the whole group.
//!
//! # Seeds
//!
//! [`Env::reset`] draws the seed it sends from the RNG it is given:
//! `rng.random::<u64>() >> 11`, a 53-bit integer, so that every language's
//! JSON parser (which may hold numbers as doubles) reads it exactly.

use std::io::{self, BufReader, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use carrot_core::{Env, EnvError, EnvSpec, Mdp, Reset, Step};
use rand::Rng;
use serde::de::DeserializeOwned;
use serde::Deserialize;
use serde_json::value::RawValue;
use serde_json::Value;

use crate::deadline::{write_all_until, DeadlineStream};
use crate::error::{quote, RemoteError, ReplyError};
use crate::limits::Limits;
use crate::protocol::{self, read_line_bounded, LineRead, ResetReply, SpecReply, StepReply};
use crate::shutdown::ShutdownHandle;

/// How many bytes of the program's standard error are kept for error messages.
const STDERR_TAIL: usize = 2048;

/// The read buffer on a program's output or a connection.
pub(crate) const READ_BUFFER: usize = 64 * 1024;

/// How long a program has to exit after its input is closed before its
/// process group is killed.
const EXIT_GRACE: Duration = Duration::from_millis(200);

/// What the I/O thread of a child reports for one request.
enum ChildEvent {
    /// The request line has been written to the program's stdin.
    Written,
    /// The reply line.
    Line(Vec<u8>),
    TooLong,
    Eof,
    ReadFailed(io::Error),
    WriteFailed,
}

/// Reply bytes handed from the I/O thread to the caller and not yet taken,
/// and the most there ever were.
#[derive(Debug, Default)]
struct Queued {
    now: AtomicUsize,
    peak: AtomicUsize,
}

impl Queued {
    fn add(&self, n: usize) {
        let now = self.now.fetch_add(n, Ordering::SeqCst) + n;
        self.peak.fetch_max(now, Ordering::SeqCst);
    }
    fn take(&self, n: usize) {
        self.now.fetch_sub(n, Ordering::SeqCst);
    }
}

struct ChildTransport {
    command: String,
    child: Child,
    /// Request lines for the I/O thread; `None` once closed (the thread then
    /// drops the program's stdin, which the program sees as the end of input).
    requests: Option<Sender<Vec<u8>>>,
    events: Receiver<ChildEvent>,
    queued: Arc<Queued>,
    stderr: Arc<Mutex<Vec<u8>>>,
    stderr_done: Receiver<()>,
    reaped: bool,
}

struct TcpTransport {
    addr: String,
    writer: TcpStream,
    reader: BufReader<DeadlineStream>,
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
    limits: Limits,
    reply: SpecReply,
    spec: EnvSpec,
    text: String,
    broken: Option<String>,
    stop: Option<ShutdownHandle>,
}

/// How often a request in progress looks at [`RemoteEnv::stop_on`]'s handle.
const STOP_TICK: Duration = Duration::from_millis(50);

impl std::fmt::Debug for RemoteEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RemoteEnv").field("spec", &self.spec).field("timeout", &self.timeout).finish_non_exhaustive()
    }
}

/// The I/O thread of a child: for each request, write it, say so, read one
/// reply line and hand it over. It reads nothing that was not asked for, so
/// at most one reply line is ever queued.
fn child_io(
    mut stdin: ChildStdin,
    stdout: ChildStdout,
    requests: Receiver<Vec<u8>>,
    events: Sender<ChildEvent>,
    queued: Arc<Queued>,
    max_line: usize,
) {
    let mut r = BufReader::with_capacity(READ_BUFFER, stdout);
    let mut buf = Vec::new();
    while let Ok(request) = requests.recv() {
        if stdin.write_all(&request).and_then(|_| stdin.flush()).is_err() {
            let _ = events.send(ChildEvent::WriteFailed);
            return;
        }
        if events.send(ChildEvent::Written).is_err() {
            return;
        }
        buf.clear();
        let event = match read_line_bounded(&mut r, &mut buf, max_line) {
            Ok(LineRead::Line) => {
                queued.add(buf.len());
                ChildEvent::Line(std::mem::take(&mut buf))
            }
            Ok(LineRead::Eof) => ChildEvent::Eof,
            Ok(LineRead::TooLong) => ChildEvent::TooLong,
            Err(e) => ChildEvent::ReadFailed(e),
        };
        let last = !matches!(event, ChildEvent::Line(_));
        if events.send(event).is_err() || last {
            return;
        }
    }
}

/// The process groups of the programs running now (spawned, not yet
/// reaped), for [`kill_all_programs`].
static GROUPS: Mutex<Vec<u32>> = Mutex::new(Vec::new());

/// The stop every request of this process also looks at ([`stop_requests_on`]).
static PROCESS_STOP: std::sync::OnceLock<ShutdownHandle> = std::sync::OnceLock::new();

/// From now on, every request of every [`RemoteEnv`] of this process (the
/// `spec` request of a spawn or a connect too) gives up within about 50 ms
/// once `stop` is shut down ([`RemoteError::Stopped`]), as
/// [`RemoteEnv::stop_on`] does for one: what a command-line interrupt
/// uses, so that a silent program never holds a stopped run. Set once; a
/// second call is ignored.
pub fn stop_requests_on(stop: ShutdownHandle) {
    let _ = PROCESS_STOP.set(stop);
}

/// Kill the process group of every environment program this process runs
/// (what they started goes with them): for a signal handler about to end
/// the process without dropping its [`RemoteEnv`]s (destructors do not run
/// on `std::process::exit`).
pub fn kill_all_programs() {
    let groups: Vec<u32> = GROUPS.lock().map(|mut g| g.drain(..).collect()).unwrap_or_default();
    for pgid in groups {
        kill_group(pgid);
    }
}

fn forget_group(pgid: u32) {
    if let Ok(mut g) = GROUPS.lock() {
        g.retain(|&p| p != pgid);
    }
}

/// Kill every process in the group `pgid` (the program and whatever it started).
fn kill_group(pgid: u32) {
    if let Ok(pgid) = libc::pid_t::try_from(pgid) {
        if pgid > 1 {
            // SAFETY: kill(2) has no memory-safety preconditions; a negative
            // pid names the process group the program leads.
            unsafe {
                libc::kill(-pgid, libc::SIGKILL);
            }
        }
    }
}

impl RemoteEnv {
    /// Start `command_line` (split into words as a POSIX shell would, without
    /// running a shell) and ask for its spec, with the default [`Limits`].
    /// Its standard error is kept (the last 2 KiB) for error messages.
    pub fn spawn(command_line: &str, timeout: Duration) -> Result<RemoteEnv, RemoteError> {
        RemoteEnv::spawn_with(command_line, timeout, Limits::default())
    }

    /// [`spawn`](RemoteEnv::spawn) with the given caps.
    ///
    /// The program runs in a process group of its own; when the
    /// `RemoteEnv` is dropped (or the program fails) the whole group is
    /// killed, so that a program started through `bash -c` leaves nothing behind.
    pub fn spawn_with(command_line: &str, timeout: Duration, limits: Limits) -> Result<RemoteEnv, RemoteError> {
        use std::os::unix::process::CommandExt;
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
            .process_group(0)
            .spawn()
            .map_err(|source| RemoteError::Spawn { command: command_line.to_string(), source })?;
        let (stdin, stdout, stderr) = match (child.stdin.take(), child.stdout.take(), child.stderr.take()) {
            (Some(a), Some(b), Some(c)) => (a, b, c),
            _ => {
                kill_group(child.id());
                let _ = child.kill();
                let _ = child.wait();
                return Err(RemoteError::Spawn {
                    command: command_line.to_string(),
                    source: io::Error::other("the program's pipes could not be opened"),
                });
            }
        };
        if let Ok(mut g) = GROUPS.lock() {
            g.push(child.id());
        }
        let (requests, requests_rx) = mpsc::channel();
        let (events_tx, events) = mpsc::channel();
        let queued = Arc::new(Queued::default());
        let q = Arc::clone(&queued);
        let max_line = limits.max_reply_line;
        thread::spawn(move || child_io(stdin, stdout, requests_rx, events_tx, q, max_line));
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
            requests: Some(requests),
            events,
            queued,
            stderr: tail,
            stderr_done,
            reaped: false,
        }));
        RemoteEnv::start(transport, timeout, limits)
    }

    /// Connect to a server (`carrot serve`, or any program speaking protocol
    /// 1 over TCP) and ask for its spec, with the default [`Limits`].
    pub fn connect(addr: &str, timeout: Duration) -> Result<RemoteEnv, RemoteError> {
        RemoteEnv::connect_with(addr, timeout, Limits::default())
    }

    /// [`connect`](RemoteEnv::connect) with the given caps.
    pub fn connect_with(addr: &str, timeout: Duration, limits: Limits) -> Result<RemoteEnv, RemoteError> {
        let connect_err = |source| RemoteError::Connect { addr: addr.to_string(), source };
        let mut last = io::Error::new(io::ErrorKind::NotFound, "the address resolves to nothing");
        let mut stream = None;
        // One deadline for all the addresses the name resolves to.
        let deadline = Instant::now() + timeout;
        for a in addr.to_socket_addrs().map_err(connect_err)? {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                last = io::Error::new(io::ErrorKind::TimedOut, "no address answered within the timeout");
                break;
            }
            match TcpStream::connect_timeout(&a, left) {
                Ok(s) => {
                    stream = Some(s);
                    break;
                }
                Err(e) => last = e,
            }
        }
        let stream = stream.ok_or_else(|| connect_err(last))?;
        let _ = stream.set_nodelay(true);
        let reader =
            BufReader::with_capacity(READ_BUFFER, DeadlineStream::new(stream.try_clone().map_err(connect_err)?));
        let transport =
            Transport::Tcp(TcpTransport { addr: addr.to_string(), writer: stream, reader, buf: Vec::new() });
        RemoteEnv::start(transport, timeout, limits)
    }

    fn start(transport: Transport, timeout: Duration, limits: Limits) -> Result<RemoteEnv, RemoteError> {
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
            limits,
            spec: placeholder.to_env_spec(),
            reply: placeholder,
            text: String::new(),
            broken: None,
            stop: None,
        };
        let request = protocol::spec_request();
        let (reply, line): (SpecReply, Vec<u8>) = env.call(&request)?;
        if let Err(source) = reply.check(&env.limits) {
            return Err(env.fail(RemoteError::Spec { request, source, line: quote(&line) }));
        }
        env.spec = reply.to_env_spec();
        env.reply = reply;
        Ok(env)
    }

    /// The spec exactly as the program sent it (the discount may be absent).
    pub fn spec_reply(&self) -> &SpecReply {
        &self.reply
    }

    /// The caps this environment's replies are held to.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// The most reply bytes that were ever queued between the thread reading
    /// a program's output and the caller (0 over TCP, where the caller reads
    /// itself). The reader reads only the reply a request waits for, so this
    /// is at most one reply line: at most [`Limits::max_reply_line`].
    pub fn peak_queued_bytes(&self) -> usize {
        match &self.transport {
            Transport::Child(c) => c.queued.peak.load(Ordering::SeqCst),
            Transport::Tcp(_) => 0,
        }
    }

    /// The time each request may take.
    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    /// Change the time each request may take, writing the request and
    /// reading the whole reply (the `spec` request of
    /// [`spawn`](RemoteEnv::spawn) and [`connect`](RemoteEnv::connect) used the
    /// one given there, which also covers the program's start-up).
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.timeout = timeout;
    }

    /// Give up a request in progress within about 50 ms once `stop` is shut
    /// down ([`RemoteError::Stopped`]), instead of waiting out the timeout: a
    /// server proxying this environment stops promptly.
    pub fn stop_on(&mut self, stop: ShutdownHandle) {
        self.stop = Some(stop);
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
    /// answers `no_model`. The text is taken from the reply as it is, not
    /// decoded and encoded again.
    pub fn model_json(&mut self) -> Result<Option<String>, RemoteError> {
        #[derive(Deserialize)]
        struct ModelReply {
            model: Box<RawValue>,
        }
        let request = protocol::model_request();
        match self.call::<ModelReply>(&request) {
            Ok((r, line)) => {
                if r.model.get().starts_with('{') {
                    Ok(Some(r.model.get().to_string()))
                } else {
                    let what = String::from("expected an object in field `model`");
                    Err(self.fail(RemoteError::Protocol { request, what, line: quote(&line) }))
                }
            }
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
            c.requests = None;
            c.wait_for_exit(self.timeout);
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
        let protocol_error =
            |what: String| RemoteError::Protocol { request: request.to_string(), what, line: quote(&line) };
        let e = match protocol::decode_reply::<T>(&line) {
            Ok(t) => return Ok((t, line)),
            // A refusal leaves the connection in step: no `fail`.
            Err(ReplyError::Refused { code, message }) => {
                return Err(RemoteError::Reply { request: request.to_string(), code, message })
            }
            Err(ReplyError::NotJson(error)) => {
                RemoteError::NotJson { request: request.to_string(), line: quote(&line), error }
            }
            Err(ReplyError::BadErrorReply(e)) => protocol_error(format!("bad error reply: {e}")),
            Err(ReplyError::Fields(e)) => protocol_error(e),
        };
        Err(self.fail(e))
    }

    /// Write the request line and read the reply line, both within one
    /// deadline, `timeout` from now: a program or server that reads slowly,
    /// or trickles its reply a byte at a time, is cut off at the deadline.
    fn exchange(&mut self, request: &str) -> Result<Vec<u8>, RemoteError> {
        let timeout = self.timeout;
        let max = self.limits.max_reply_line;
        let deadline = Instant::now() + timeout;
        let req = || request.to_string();
        let stop = self.stop.clone().or_else(|| PROCESS_STOP.get().cloned());
        let stopping = || stop.as_ref().is_some_and(ShutdownHandle::is_shut_down);
        let tick = if stop.is_some() { STOP_TICK.min(timeout) } else { timeout };
        let mut line = Vec::with_capacity(request.len() + 1);
        line.extend_from_slice(request.as_bytes());
        line.push(b'\n');
        match &mut self.transport {
            Transport::Child(c) => {
                let sent = c.requests.as_ref().is_some_and(|r| r.send(line).is_ok());
                if !sent {
                    return Err(c.exited(request));
                }
                let mut written = false;
                loop {
                    if stopping() {
                        return Err(RemoteError::Stopped { request: req() });
                    }
                    let now = Instant::now();
                    let left = deadline.saturating_duration_since(now);
                    match c.events.recv_timeout(left.min(tick)) {
                        Ok(ChildEvent::Written) => written = true,
                        Ok(ChildEvent::Line(l)) => {
                            c.queued.take(l.len());
                            return Ok(l);
                        }
                        Ok(ChildEvent::TooLong) => return Err(RemoteError::LineTooLong { request: req(), max }),
                        Ok(ChildEvent::ReadFailed(source)) => return Err(RemoteError::Io { request: req(), source }),
                        Ok(ChildEvent::Eof | ChildEvent::WriteFailed) | Err(RecvTimeoutError::Disconnected) => {
                            return Err(c.exited(request))
                        }
                        Err(RecvTimeoutError::Timeout) if Instant::now() < deadline => {}
                        Err(RecvTimeoutError::Timeout) if written => {
                            return Err(RemoteError::Timeout { request: req(), timeout })
                        }
                        Err(RecvTimeoutError::Timeout) => {
                            return Err(RemoteError::WriteTimeout { request: req(), timeout })
                        }
                    }
                }
            }
            Transport::Tcp(t) => {
                let io_err = |source| RemoteError::Io { request: req(), source };
                match write_all_until(&t.writer, &line, deadline, tick, &stopping) {
                    Ok(()) => {}
                    Err(e) if e.kind() == io::ErrorKind::ConnectionAborted && stopping() => {
                        return Err(RemoteError::Stopped { request: req() })
                    }
                    Err(e) if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut) => {
                        return Err(RemoteError::WriteTimeout { request: req(), timeout })
                    }
                    Err(e) => return Err(io_err(e)),
                }
                t.reader.get_mut().set_deadline(deadline, tick);
                t.buf.clear();
                loop {
                    if stopping() {
                        return Err(RemoteError::Stopped { request: req() });
                    }
                    match read_line_bounded(&mut t.reader, &mut t.buf, max) {
                        Ok(LineRead::Line) => return Ok(std::mem::take(&mut t.buf)),
                        Ok(LineRead::Eof) => return Err(RemoteError::Closed { addr: t.addr.clone(), request: req() }),
                        Ok(LineRead::TooLong) => return Err(RemoteError::LineTooLong { request: req(), max }),
                        Err(e) if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut) => {
                            if Instant::now() >= deadline {
                                return Err(RemoteError::Timeout { request: req(), timeout });
                            }
                        }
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
    /// Whether the program has exited, without reaping it: while it is not
    /// reaped, its pid (and so its process group's id) cannot be reused,
    /// and [`kill_group`] cannot hit another process.
    fn has_exited(&self) -> bool {
        if self.reaped {
            return true;
        }
        let pid: libc::id_t = self.child.id();
        // SAFETY: `info` is a zeroed siginfo_t that waitid fills in; WNOWAIT
        // leaves the child waitable, so std's Child still reaps it.
        unsafe {
            let mut info: libc::siginfo_t = std::mem::zeroed();
            let r = libc::waitid(libc::P_PID, pid, &mut info, libc::WEXITED | libc::WNOHANG | libc::WNOWAIT);
            r != 0 || info.si_pid() != 0
        }
    }

    /// Wait up to `grace` for the program to exit; true if it did.
    fn wait_for_exit(&mut self, grace: Duration) -> bool {
        let deadline = Instant::now() + grace;
        loop {
            if self.has_exited() {
                return true;
            }
            if Instant::now() >= deadline {
                return false;
            }
            thread::sleep(Duration::from_millis(2));
        }
    }

    /// Kill the program's process group (what it started goes with it, also
    /// when the program itself has exited) and reap the program.
    fn kill(&mut self) -> Option<std::process::ExitStatus> {
        if self.reaped {
            return None;
        }
        forget_group(self.child.id());
        kill_group(self.child.id());
        let _ = self.child.kill();
        self.reaped = true;
        self.child.wait().ok()
    }

    /// The program has gone: collect its exit status and the tail of its stderr.
    fn exited(&mut self, request: &str) -> RemoteError {
        self.requests = None;
        let exited = self.wait_for_exit(Duration::from_secs(2));
        let status = match (self.kill(), exited) {
            (Some(s), true) => s.to_string(),
            (_, false) => String::from("it closed its output and was killed"),
            (None, true) => String::from("its status is unknown"),
        };
        let _ = self.stderr_done.recv_timeout(Duration::from_millis(500));
        let stderr = self.stderr.lock().map(|t| String::from_utf8_lossy(&t).into_owned()).unwrap_or_default();
        RemoteError::Exited { command: self.command.clone(), request: request.to_string(), status, stderr }
    }
}

impl Drop for RemoteEnv {
    /// Says `close` if the connection is in step, then: a program gets its
    /// input closed and 0.2 s to exit, then its whole process group
    /// is killed (also when it exited: what it started goes too); a
    /// connection is shut down.
    fn drop(&mut self) {
        match &mut self.transport {
            Transport::Child(c) => {
                if let Some(requests) = c.requests.take() {
                    if self.broken.is_none() && !c.has_exited() {
                        let _ = requests.send(format!("{}\n", protocol::close_request()).into_bytes());
                    }
                }
                c.wait_for_exit(EXIT_GRACE);
                c.kill();
            }
            Transport::Tcp(t) => {
                if self.broken.is_none() {
                    let close = format!("{}\n", protocol::close_request());
                    let _ =
                        write_all_until(&t.writer, close.as_bytes(), Instant::now() + EXIT_GRACE, EXIT_GRACE, &|| {
                            false
                        });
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
