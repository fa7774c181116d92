//! SIGTERM stops a server cleanly (its own test binary: the handler is process-wide).

use std::process::Command;
use std::sync::Arc;
use std::thread;
use std::time::Duration;

use carrot_remote::{EnvFactory, RemoteEnv, Server, ServerConfig};

#[test]
fn sigterm_stops_the_server_and_closes_its_connections() {
    let server = Server::bind("127.0.0.1:0", ServerConfig::default()).unwrap();
    let addr = server.local_addr().to_string();
    server.shutdown_handle().on_signals().unwrap();
    let mdp = Arc::new(carrot_envs::personality::personality());
    let running = thread::spawn(move || server.run(EnvFactory::model(mdp)).unwrap());
    let mut env = RemoteEnv::connect(&addr, Duration::from_secs(10)).unwrap();
    env.reset_seeded(Some(1)).unwrap();
    let status = Command::new("kill").args(["-TERM", &std::process::id().to_string()]).status().unwrap();
    assert!(status.success());
    let summary = running.join().unwrap();
    assert_eq!(summary.served, 1);
    assert!(env.step_action(0).is_err(), "the connection was closed");
}
