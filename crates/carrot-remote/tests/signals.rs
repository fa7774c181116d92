//! SIGTERM stops a server cleanly (its own test binary: the handler is process-wide).

mod common;

use std::io::Write;
use std::process::Command;
use std::sync::Arc;
use std::thread;
use std::time::{Duration, Instant};

use carrot_remote::{EnvFactory, RemoteEnv, Server, ServerConfig};
use common::{ring, within, TIMEOUT};

#[test]
fn sigterm_stops_the_server_within_two_seconds_closing_idle_slow_and_unread_connections() {
    let server = Server::bind("127.0.0.1:0", ServerConfig::default()).unwrap();
    let addr = server.local_addr();
    server.shutdown_handle().on_signals().unwrap();
    let running = thread::spawn(move || server.run(EnvFactory::model(Arc::new(ring(100_000)))).unwrap());
    let mut env = RemoteEnv::connect(&addr.to_string(), TIMEOUT).unwrap();
    env.reset_seeded(Some(1)).unwrap();
    // A client that asked for the large model and does not read it, one
    // that sent half a line, and one that said nothing.
    let mut unread = std::net::TcpStream::connect(addr).unwrap();
    unread.write_all(b"{\"op\":\"model\"}\n").unwrap();
    let mut half = std::net::TcpStream::connect(addr).unwrap();
    half.write_all(br#"{"op":"re"#).unwrap();
    let _silent = std::net::TcpStream::connect(addr).unwrap();
    thread::sleep(Duration::from_millis(200));
    let start = Instant::now();
    let status = Command::new("kill").args(["-TERM", &std::process::id().to_string()]).status().unwrap();
    assert!(status.success());
    let (summary, _) = within(Duration::from_secs(10), move || running.join().unwrap());
    let took = start.elapsed();
    eprintln!("the server stopped {took:?} after SIGTERM");
    assert!(took < Duration::from_secs(2), "the server stopped {took:?} after SIGTERM");
    assert_eq!(summary.served, 4);
    assert!(env.step_action(0).is_err(), "the connection was closed");
}
