//! Helpers shared by the test files: a server on a loopback port, raw
//! clients, and the test programs.

#![allow(dead_code)]

use std::io::{BufRead, BufReader, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::mpsc;
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use carrot_remote::{EnvFactory, RemoteEnv, ServeSummary, Server, ServerConfig, ShutdownHandle};

pub const TIMEOUT: Duration = Duration::from_secs(10);

/// A server running on a free loopback port, in a thread of this process.
pub struct Running {
    pub addr: SocketAddr,
    pub stop: ShutdownHandle,
    pub thread: JoinHandle<ServeSummary>,
}

impl Running {
    pub fn start(factory: EnvFactory, config: ServerConfig) -> Running {
        let server = Server::bind("127.0.0.1:0", config).unwrap();
        let addr = server.local_addr();
        assert!(addr.ip().is_loopback() && addr.port() != 0);
        let stop = server.shutdown_handle();
        let thread = thread::spawn(move || server.run(factory).unwrap());
        Running { addr, stop, thread }
    }
    pub fn connect(&self) -> RemoteEnv {
        RemoteEnv::connect(&self.addr.to_string(), TIMEOUT).unwrap()
    }
    pub fn raw(&self) -> (TcpStream, BufReader<TcpStream>) {
        let s = TcpStream::connect(self.addr).unwrap();
        s.set_read_timeout(Some(TIMEOUT)).unwrap();
        let r = BufReader::new(s.try_clone().unwrap());
        (s, r)
    }
    pub fn stop(self) -> ServeSummary {
        self.stop.shutdown();
        self.thread.join().unwrap()
    }
}

/// Send one request line on a raw connection and read one reply line.
pub fn ask(s: &mut TcpStream, r: &mut BufReader<TcpStream>, line: &str) -> String {
    s.write_all(format!("{line}\n").as_bytes()).unwrap();
    let mut reply = String::new();
    r.read_line(&mut reply).unwrap();
    reply.trim_end().to_string()
}

/// The error code of a reply line (`none` if it is not an error).
pub fn code(reply: &str) -> String {
    let v: serde_json::Value = serde_json::from_str(reply).unwrap_or_else(|e| panic!("{e}: {reply:?}"));
    v["error"]["code"].as_str().unwrap_or("none").to_string()
}

/// A test program under `tests/programs/`, run with `python3`.
pub fn program(file: &str, mode: &str) -> String {
    format!("python3 {}/tests/programs/{file} {mode}", env!("CARGO_MANIFEST_DIR"))
}

/// Run `f` in a thread and wait at most `bound` for it: a call that should
/// honour a deadline fails the test instead of hanging it.
pub fn within<T: Send + 'static>(bound: Duration, f: impl FnOnce() -> T + Send + 'static) -> (T, Duration) {
    let (tx, rx) = mpsc::channel();
    let start = Instant::now();
    thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(bound) {
        Ok(v) => (v, start.elapsed()),
        Err(_) => panic!("not done within {bound:?}"),
    }
}

/// A model with `n` states in a ring and two actions (stay, move on), for large replies.
pub fn ring(n: usize) -> carrot_core::Mdp {
    let mut b = carrot_core::MdpBuilder::new(n, 2);
    for s in 0..n {
        b.outcome(s, 0, carrot_core::OutcomeSpec::new(s, 1.0, 0.0));
        b.outcome(s, 1, carrot_core::OutcomeSpec::new((s + 1) % n, 0.5, 1.0));
        b.outcome(s, 1, carrot_core::OutcomeSpec::new(s, 0.5, 0.0));
    }
    b.build().unwrap()
}

/// The Python interpreter to test with, if it can import `module`:
/// `CARROT_TEST_PYTHON`, else `python3`. Where a missing one would make a
/// test pass without checking anything, it fails instead: when
/// `CARROT_TEST_PYTHON` names an interpreter, and under CI (`CI=true`, as
/// `.ci/run` runs). Elsewhere (a plain `cargo test` on a machine without the
/// module) it says what is not checked and returns `None`.
pub fn test_python(module: &str) -> Option<String> {
    let chosen = std::env::var("CARROT_TEST_PYTHON").ok();
    let python = chosen.clone().unwrap_or_else(|| "python3".into());
    let import = format!("import {module}");
    let have = std::process::Command::new(&python).args(["-c", &import]).output().is_ok_and(|o| o.status.success());
    if have {
        return Some(python);
    }
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    assert!(chosen.is_none(), "CARROT_TEST_PYTHON={python} cannot import {module}");
    assert!(!ci, "CI=true but {python} cannot import {module} (set CARROT_TEST_PYTHON to a venv that has it)");
    eprintln!("{python} cannot import {module}: not checked here (set CARROT_TEST_PYTHON; under CI this fails)");
    None
}
