//! Serving environments over TCP, to Rust and Python clients, under faults.

mod common;

use std::io::{BufRead, Read, Write};
use std::process::Command;
use std::sync::Arc;
use std::thread;
use std::time::Duration;

use carrot_core::{seeded, Env, MdpEnv};
use carrot_remote::{EnvFactory, RemoteEnv, RemoteError, Server, ServerConfig};
use common::{ask, test_python, Running, TIMEOUT};

fn personality() -> EnvFactory {
    EnvFactory::model(Arc::new(carrot_envs::personality::personality()))
}

#[test]
fn a_served_model_gives_the_same_episodes_as_in_process() {
    let server = Running::start(personality(), ServerConfig::default());
    let mdp = carrot_envs::personality::personality();
    let mut remote = server.connect();
    assert_eq!(remote.spec(), MdpEnv::new(&mdp).spec());
    let mut local = MdpEnv::timed(&mdp);
    // The remote env sends rng.random::<u64>() >> 11 as the seed; the server
    // runs the episode from seeded(seed), which the in-process run mirrors.
    let mut agent = seeded(42);
    for episode in 0..3 {
        let mut probe = agent.clone();
        let seed = rand::Rng::random::<u64>(&mut probe) >> 11;
        let mut env_rng = seeded(seed);
        assert_eq!(remote.reset(&mut agent).unwrap(), local.reset(&mut env_rng).unwrap());
        for t in 0..50 {
            let a = (episode + t) % 4;
            assert_eq!(remote.step(a, &mut agent).unwrap(), local.step(a, &mut env_rng).unwrap());
            assert_eq!(remote.text(), local.text());
        }
    }
    assert!(remote.model().unwrap().is_some());
    drop(remote);
    assert_eq!(server.stop().served, 1);
}

#[test]
fn the_python_random_agent_plays_against_the_server() {
    let server = Running::start(personality(), ServerConfig::default());
    let agent = format!("{}/../../python/examples/random_agent.py", env!("CARGO_MANIFEST_DIR"));
    let out = Command::new("python3")
        .args([agent.as_str(), &server.addr.to_string(), "--episodes", "3", "--max-steps", "20", "--seed", "1"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("episode 2: 20 steps"), "{stdout}");
    assert!(stdout.contains(r#""episodes": 3"#), "{stdout}");
    server.stop();
}

#[test]
fn garbage_and_protocol_misuse_get_error_replies_and_the_connection_stays_usable() {
    let server = Running::start(personality(), ServerConfig::default());
    let (mut s, mut r) = server.raw();
    let code = |reply: String| {
        let v: serde_json::Value = serde_json::from_str(&reply).unwrap();
        v["error"]["code"].as_str().unwrap_or("none").to_string()
    };
    assert_eq!(code(ask(&mut s, &mut r, "\u{1b}[31mhello\u{0}")), "bad_request");
    assert_eq!(code(ask(&mut s, &mut r, "[1,2,3]")), "bad_request");
    // A blank line gets its reply too: a client that sent one is not left waiting.
    assert_eq!(code(ask(&mut s, &mut r, "")), "bad_request");
    assert_eq!(code(ask(&mut s, &mut r, "  \t")), "bad_request");
    assert_eq!(code(ask(&mut s, &mut r, r#"{"op":"dance"}"#)), "unknown_op");
    assert_eq!(code(ask(&mut s, &mut r, r#"{"op":"step","action":0}"#)), "no_episode");
    assert_eq!(ask(&mut s, &mut r, r#"{"op":"reset","seed":7,"extra":"ignored"}"#), r#"{"state":0,"percept":0}"#);
    assert_eq!(code(ask(&mut s, &mut r, r#"{"op":"step","action":4}"#)), "invalid_action");
    assert_eq!(code(ask(&mut s, &mut r, r#"{"op":"step","action":-1}"#)), "invalid_action");
    assert_eq!(code(ask(&mut s, &mut r, r#"{"op":"step"}"#)), "bad_request");
    assert_eq!(code(ask(&mut s, &mut r, r#"{"op":"reset","seed":1.5}"#)), "bad_request");
    assert!(ask(&mut s, &mut r, r#"{"op":"step","action":0}"#).contains(r#""terminated":false"#));
    assert!(
        ask(&mut s, &mut r, r#"{"op":"spec"}"#).starts_with(r#"{"protocol":1,"states":4,"actions":4,"percepts":4,"#)
    );
    assert_eq!(ask(&mut s, &mut r, r#"{"op":"close"}"#), "{}");
    let mut rest = String::new();
    assert_eq!(r.read_line(&mut rest).unwrap(), 0, "closed after close");
    server.stop();
}

#[test]
fn a_step_after_termination_is_refused_until_reset() {
    let mdp = Arc::new(carrot_envs::delivery::delivery_grid());
    let server = Running::start(EnvFactory::model(mdp), ServerConfig::default());
    let mut env = server.connect();
    env.reset_seeded(Some(0)).unwrap();
    // s1 -> right, right, down, down: the goal.
    let mut last = None;
    for a in [3, 3, 1, 1] {
        last = Some(env.step_action(a).unwrap());
    }
    assert!(last.unwrap().terminated);
    let e = env.step_action(0).unwrap_err();
    assert!(matches!(&e, RemoteError::Reply { code, .. } if code == "episode_over"), "{e}");
    env.reset_seeded(None).unwrap();
    env.step_action(0).unwrap();
    server.stop();
}

#[test]
fn a_100_mb_line_is_refused_and_others_are_still_served() {
    let server = Running::start(personality(), ServerConfig::default());
    let mut other = server.connect();
    other.reset_seeded(Some(1)).unwrap();
    let (s, mut r) = server.raw();
    let mut w = s.try_clone().unwrap();
    let writer = thread::spawn(move || {
        let chunk = vec![b'x'; 64 * 1024];
        let mut sent = 0usize;
        while sent < 100 << 20 {
            if w.write_all(&chunk).is_err() {
                return sent;
            }
            sent += chunk.len();
        }
        sent
    });
    let mut reply = String::new();
    r.read_line(&mut reply).unwrap();
    assert!(reply
        .starts_with(r#"{"error":{"code":"line_too_long","message":"the request line is longer than 1048576 bytes"#));
    let sent = writer.join().unwrap();
    assert!(sent < 100 << 20, "the server closed the connection instead of reading 100 MB ({sent} bytes sent)");
    // Everyone else is still served.
    other.step_action(0).unwrap();
    server.connect().reset_seeded(None).unwrap();
    server.stop();
}

#[test]
fn fifty_clients_at_once_are_all_served() {
    let server = Running::start(personality(), ServerConfig::default());
    let addr = server.addr.to_string();
    let clients: Vec<_> = (0..50u64)
        .map(|i| {
            let addr = addr.clone();
            thread::spawn(move || {
                let mut env = RemoteEnv::connect(&addr, TIMEOUT).unwrap();
                env.reset_seeded(Some(i)).unwrap();
                let mut total = 0.0;
                for t in 0..20 {
                    total += env.step_action(t % 4).unwrap().reward;
                }
                env.close().unwrap();
                (i, total)
            })
        })
        .collect();
    let mdp = carrot_envs::personality::personality();
    for c in clients {
        let (i, total) = c.join().unwrap();
        // Each connection has its own environment: the same seed gives the same return as in process.
        let mut local = MdpEnv::timed(&mdp);
        let mut rng = seeded(i);
        local.reset(&mut rng).unwrap();
        let want: f64 = (0..20).map(|t| local.step(t % 4, &mut rng).unwrap().reward).sum();
        assert_eq!(total, want, "client {i}");
    }
    assert_eq!(server.stop().served, 50);
}

#[test]
fn connections_over_the_limit_are_refused_with_busy() {
    let config = ServerConfig { max_connections: 2, ..ServerConfig::default() };
    let server = Running::start(personality(), config);
    let a = server.connect();
    let b = server.connect();
    let e = RemoteEnv::connect(&server.addr.to_string(), TIMEOUT).unwrap_err();
    assert!(matches!(&e, RemoteError::Reply { code, .. } if code == "busy"), "{e}");
    drop((a, b));
    // Once they are gone, there is room again (the server notices within a moment).
    let mut ok = None;
    for _ in 0..100 {
        if let Ok(env) = RemoteEnv::connect(&server.addr.to_string(), TIMEOUT) {
            ok = Some(env);
            break;
        }
        thread::sleep(Duration::from_millis(20));
    }
    assert!(ok.is_some());
    drop(ok);
    let summary = server.stop();
    assert!(summary.refused >= 1);
}

#[test]
fn idle_connections_are_closed_with_a_reason() {
    let config = ServerConfig { idle_timeout: Duration::from_millis(200), ..ServerConfig::default() };
    let server = Running::start(personality(), config);
    let (_s, mut r) = server.raw();
    let mut reply = String::new();
    r.read_line(&mut reply).unwrap();
    assert!(reply.contains(r#""code":"idle_timeout""#), "{reply}");
    let mut rest = Vec::new();
    assert_eq!(r.read_to_end(&mut rest).unwrap_or(0), 0);
    server.stop();
}

#[test]
fn a_child_program_is_served_one_per_connection_and_a_crash_stays_with_its_client() {
    let corridor = format!("python3 {}/../../python/examples/corridor_env.py 4", env!("CARGO_MANIFEST_DIR"));
    let server = Running::start(EnvFactory::program(corridor, TIMEOUT), ServerConfig::default());
    let mut a = server.connect();
    let mut b = server.connect();
    assert_eq!(a.spec().states, Some(4));
    a.reset_seeded(Some(1)).unwrap();
    b.reset_seeded(Some(2)).unwrap();
    assert_eq!(a.step_action(1).unwrap().state, 1);
    assert_eq!(a.step_action(1).unwrap().state, 2);
    assert_eq!(b.step_action(1).unwrap().state, 1, "b has its own corridor");
    assert!(a.model().unwrap().is_some(), "the model is passed through");
    drop((a, b));
    server.stop();

    let crash = format!("python3 {}/tests/programs/fault_env.py crash", env!("CARGO_MANIFEST_DIR"));
    let server = Running::start(EnvFactory::program(crash, TIMEOUT), ServerConfig::default());
    let mut a = server.connect();
    let mut b = server.connect();
    a.reset_seeded(None).unwrap();
    a.step_action(1).unwrap();
    let e = a.step_action(1).unwrap_err().to_string();
    assert!(e.contains("env_failed") && e.contains("exit status: 3") && e.contains("ZeroDivisionError"), "{e}");
    b.reset_seeded(None).unwrap();
    b.step_action(1).unwrap();
    server.connect().reset_seeded(None).unwrap();
    server.stop();
}

#[test]
fn only_loopback_unless_public() {
    let e = Server::bind("0.0.0.0:0", ServerConfig::default()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "refusing to listen on 0.0.0.0:0: it is not a loopback address (allow it with the public flag)"
    );
}

#[test]
fn shutdown_closes_idle_connections_and_returns() {
    let server = Running::start(personality(), ServerConfig::default());
    let mut env = server.connect();
    env.reset_seeded(None).unwrap();
    let summary = server.stop();
    assert_eq!(summary.served, 1);
    assert!(env.step_action(0).is_err(), "the connection is gone");
}

#[test]
fn the_gymnasium_wrapper_passes_gymnasiums_env_checker() {
    // CI points CARROT_TEST_PYTHON at a venv with gymnasium; there, and
    // whenever CI=true, a missing gymnasium is a failure, not a skip.
    let Some(python) = test_python("gymnasium") else { return };
    let server = Running::start(personality(), ServerConfig::default());
    let script = format!(
        "import sys; sys.path.insert(0, {python:?})\n\
         from carrot_env import CarrotGymEnv\n\
         from gymnasium.utils.env_checker import check_env\n\
         env = CarrotGymEnv('127.0.0.1', {port}, observe='percept')\n\
         assert env.observation_space.n == 4 and env.action_space.n == 4\n\
         check_env(env, skip_render_check=True)\n\
         obs, info = env.reset(seed=5)\n\
         obs, r, term, trunc, info = env.step(0)\n\
         assert r in (10.0, -5.0) and 'text' in info, (r, info)\n\
         env.close()\n\
         print('ok')",
        python = format!("{}/../../python", env!("CARGO_MANIFEST_DIR")),
        port = server.addr.port()
    );
    let out = Command::new(&python).args(["-c", &script]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "ok");
    server.stop();
}

/// A session whose steps take longer than the client waits.
struct Slow(carrot_core::EnvSpec);

impl carrot_remote::Session for Slow {
    fn spec(&self) -> &carrot_core::EnvSpec {
        &self.0
    }
    fn reset(&mut self, _seed: Option<u64>) -> Result<carrot_core::Reset, carrot_core::EnvError> {
        Ok(carrot_core::Reset { state: 0, percept: None })
    }
    fn step(&mut self, _action: usize) -> Result<carrot_core::Step, carrot_core::EnvError> {
        thread::sleep(Duration::from_millis(600));
        Ok(carrot_core::Step { state: 0, percept: None, reward: 0.0, terminated: false, truncated: false })
    }
    fn text(&self) -> &str {
        ""
    }
    fn model_json(&mut self) -> Result<Option<Arc<str>>, carrot_core::EnvError> {
        Ok(None)
    }
}

#[test]
fn a_slow_server_times_out_and_a_custom_session_is_served() {
    let spec = carrot_core::EnvSpec::of(&carrot_envs::personality::personality());
    let factory = EnvFactory::custom(move || Ok(Box::new(Slow(spec.clone())) as Box<dyn carrot_remote::Session>));
    let server = Running::start(factory, ServerConfig::default());
    let mut env = server.connect();
    env.set_timeout(Duration::from_millis(200));
    assert_eq!(env.model().unwrap(), None, "no_model means None");
    env.reset_seeded(Some(1)).unwrap();
    let msg = env.step_action(0).unwrap_err().to_string();
    assert_eq!(msg, r#"the request {"op":"step","action":0} got no reply within 0.200 s"#);
    drop(env);
    server.stop();
}
