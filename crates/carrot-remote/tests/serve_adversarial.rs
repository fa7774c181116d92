//! `carrot serve` under attack, on loopback only and bounded in time: many
//! clients at once, idle and slow clients, unread large replies.

mod common;

use std::io::{BufRead, Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Barrier};
use std::thread;
use std::time::{Duration, Instant};

use carrot_remote::{EnvFactory, RemoteEnv, ServerConfig};
use common::{ask, code, ring, within, Running, TIMEOUT};

fn personality() -> EnvFactory {
    EnvFactory::model(Arc::new(carrot_envs::personality::personality()))
}

#[test]
fn two_hundred_clients_connected_at_once_are_all_served() {
    let config = ServerConfig { max_connections: 256, ..ServerConfig::default() };
    let server = Running::start(personality(), config);
    let addr = server.addr.to_string();
    let all_in = Arc::new(Barrier::new(200));
    let clients: Vec<_> = (0..200u64)
        .map(|i| {
            let (addr, all_in) = (addr.clone(), Arc::clone(&all_in));
            thread::spawn(move || {
                let mut env = RemoteEnv::connect(&addr, TIMEOUT).unwrap();
                all_in.wait();
                env.reset_seeded(Some(i)).unwrap();
                for t in 0..10 {
                    env.step_action(t % 4).unwrap();
                }
                env.close().unwrap();
            })
        })
        .collect();
    for c in clients {
        c.join().unwrap();
    }
    let summary = server.stop();
    assert_eq!((summary.served, summary.refused, summary.evicted), (200, 0, 0));
}

#[test]
fn sixty_four_idle_and_slow_clients_do_not_lock_out_a_new_client() {
    let config = ServerConfig::default();
    assert_eq!(config.max_connections, 64);
    let evict_after = config.evict_idle_after;
    let server = Running::start(personality(), config);
    // 32 clients that asked for the spec and went silent...
    let mut idle: Vec<_> = (0..32)
        .map(|_| {
            let (mut s, mut r) = server.raw();
            assert!(ask(&mut s, &mut r, r#"{"op":"spec"}"#).starts_with(r#"{"protocol":1"#));
            (s, r)
        })
        .collect();
    // ...and 32 that trickle a request line that never ends, a byte every 20 ms.
    let trickling = Arc::new(AtomicBool::new(true));
    let slow: Vec<_> = (0..32)
        .map(|_| {
            let (mut s, _r) = server.raw();
            let go = Arc::clone(&trickling);
            thread::spawn(move || {
                let _ = s.write_all(br#"{"op":"spec""#);
                while go.load(Ordering::SeqCst) && s.write_all(b" ").is_ok() {
                    thread::sleep(Duration::from_millis(20));
                }
            })
        })
        .collect();
    // Once they have all been idle long enough, a newcomer takes the place of the longest idle.
    thread::sleep(evict_after + Duration::from_millis(300));
    let (mut env, took) = within(Duration::from_secs(5), {
        let addr = server.addr.to_string();
        move || RemoteEnv::connect(&addr, TIMEOUT).unwrap()
    });
    eprintln!("with 64 idle and slow clients, a new client got in after {took:?}");
    assert!(took < Duration::from_secs(2), "the new client waited {took:?}");
    env.reset_seeded(Some(1)).unwrap();
    env.step_action(0).unwrap();
    let (_, r) = &mut idle[0];
    let mut reply = String::new();
    r.read_line(&mut reply).unwrap();
    assert_eq!(code(&reply), "idle_timeout", "{reply}");
    assert!(reply.contains("while the server is full"), "{reply}");
    // A second newcomer, too.
    server.connect().reset_seeded(None).unwrap();
    trickling.store(false, Ordering::SeqCst);
    for t in slow {
        t.join().unwrap();
    }
    drop((env, idle));
    let summary = server.stop();
    assert_eq!(summary.refused, 0);
    assert!(summary.evicted >= 2, "{summary:?}");
}

#[test]
fn a_client_trickling_a_request_line_is_cut_off_within_twice_the_idle_timeout() {
    let idle = Duration::from_millis(500);
    let server = Running::start(personality(), ServerConfig { idle_timeout: idle, ..ServerConfig::default() });
    let (mut s, mut r) = server.raw();
    let go = Arc::new(AtomicBool::new(true));
    let keep = Arc::clone(&go);
    let trickler = thread::spawn(move || {
        let _ = s.write_all(br#"{"op":"spec""#);
        // Faster than the server's read tick: each read gets a byte.
        while keep.load(Ordering::SeqCst) && s.write_all(b" ").is_ok() {
            thread::sleep(Duration::from_millis(10));
        }
    });
    let start = Instant::now();
    let mut reply = String::new();
    r.read_line(&mut reply).unwrap();
    let took = start.elapsed();
    assert_eq!(code(&reply), "idle_timeout", "{reply}");
    assert!(reply.contains("was not complete within 0.5 s"), "{reply}");
    eprintln!("a trickling client was cut off after {took:?} (idle timeout {idle:?})");
    assert!(took < 2 * idle, "cut off after {took:?}");
    go.store(false, Ordering::SeqCst);
    trickler.join().unwrap();
    server.stop();
}

#[test]
fn a_client_not_reading_its_reply_is_dropped_within_twice_the_write_timeout() {
    let write_timeout = Duration::from_millis(500);
    let config = ServerConfig {
        max_connections: 1,
        write_timeout,
        evict_idle_after: Duration::from_secs(3600),
        ..ServerConfig::default()
    };
    let mdp = Arc::new(ring(100_000));
    let server = Running::start(EnvFactory::model(mdp), config);
    let (mut stuck, _r) = server.raw();
    stuck.write_all(b"{\"op\":\"model\"}\n").unwrap();
    // The only slot is taken by a client that does not read: newcomers are
    // busy until the write deadline frees it.
    let start = Instant::now();
    let addr = server.addr.to_string();
    let (served, took) = within(Duration::from_secs(5), move || loop {
        match RemoteEnv::connect(&addr, TIMEOUT) {
            Ok(env) => break env,
            Err(_) => thread::sleep(Duration::from_millis(20)),
        }
    });
    eprintln!("a client not reading was dropped, its slot taken after {took:?} (write timeout {write_timeout:?})");
    assert!(took < 2 * write_timeout + Duration::from_millis(500), "the slot was freed after {:?}", start.elapsed());
    drop(served);
    let summary = server.stop();
    assert!(summary.refused >= 1, "the stuck client held the slot for a while: {summary:?}");
}

#[test]
fn unread_large_model_replies_are_not_copied_per_connection_and_others_are_still_served() {
    let mdp = Arc::new(ring(100_000));
    let factory = EnvFactory::model(Arc::clone(&mdp));
    let EnvFactory::Model { json, .. } = &factory else { unreachable!() };
    let model_len = json.trim().len();
    assert!(model_len > 5 << 20, "the model text is large ({model_len} bytes)");
    let config = ServerConfig::default();
    let cap = config.max_reply_buffer;
    let server = Running::start(factory, config);
    // 16 clients ask for the model and never read it.
    let stuck: Vec<_> = (0..16)
        .map(|_| {
            let (mut s, r) = server.raw();
            s.write_all(b"{\"op\":\"model\"}\n").unwrap();
            (s, r)
        })
        .collect();
    // Meanwhile another client is served, and one reads the whole model.
    let mut env = server.connect();
    env.reset_seeded(Some(3)).unwrap();
    env.step_action(1).unwrap();
    let text = env.model_json().unwrap().unwrap();
    assert_eq!(text.len(), model_len);
    // The stop does not wait for the clients that do not read.
    let (summary, took) = within(Duration::from_secs(5), move || server.stop());
    eprintln!("with 16 unread {model_len}-byte model replies: stop took {took:?}, {summary:?}");
    assert!(took < Duration::from_secs(2), "the stop took {took:?}");
    assert!(summary.peak_reply_buffer <= cap, "{summary:?}");
    assert!(
        summary.peak_reply_buffer < 4096,
        "only small replies were built per connection, not the {model_len}-byte model: {summary:?}"
    );
    let mut rest = Vec::new();
    let (_, mut r) = stuck.into_iter().next().unwrap();
    let _ = r.read_to_end(&mut rest);
    assert!(rest.len() < model_len + 20, "a stuck client gets at most its reply");
}

/// A session whose steps take a while.
struct SlowStep(carrot_core::EnvSpec);

impl carrot_remote::Session for SlowStep {
    fn spec(&self) -> &carrot_core::EnvSpec {
        &self.0
    }
    fn reset(&mut self, _seed: Option<u64>) -> Result<carrot_core::Reset, carrot_core::EnvError> {
        Ok(carrot_core::Reset { state: 0, percept: None })
    }
    fn step(&mut self, _action: usize) -> Result<carrot_core::Step, carrot_core::EnvError> {
        thread::sleep(Duration::from_millis(500));
        Ok(carrot_core::Step { state: 1, percept: None, reward: 1.0, terminated: false, truncated: false })
    }
    fn text(&self) -> &str {
        ""
    }
    fn model_json(&mut self) -> Result<Option<Arc<str>>, carrot_core::EnvError> {
        Ok(None)
    }
}

#[test]
fn a_connection_answering_a_request_is_not_closed_for_a_newcomer() {
    let spec = carrot_core::EnvSpec::of(&carrot_envs::personality::personality());
    let factory = EnvFactory::custom(move || Ok(Box::new(SlowStep(spec.clone())) as Box<dyn carrot_remote::Session>));
    let config = ServerConfig { max_connections: 1, evict_idle_after: Duration::ZERO, ..ServerConfig::default() };
    let server = Running::start(factory, config);
    let mut first = server.connect();
    first.reset_seeded(Some(1)).unwrap();
    let stepping = thread::spawn(move || first.step_action(0).map(|s| s.state));
    thread::sleep(Duration::from_millis(150));
    let e = RemoteEnv::connect(&server.addr.to_string(), TIMEOUT).unwrap_err();
    assert!(e.to_string().contains("`busy`"), "{e}");
    assert_eq!(stepping.join().unwrap().unwrap(), 1, "the step in progress got its reply");
    let summary = server.stop();
    assert_eq!((summary.refused, summary.evicted), (1, 0));
}

#[test]
fn fifty_clients_over_the_limit_that_never_read_do_not_stall_the_server() {
    let config =
        ServerConfig { max_connections: 1, evict_idle_after: Duration::from_secs(3600), ..ServerConfig::default() };
    let server = Running::start(personality(), config);
    let mut holder = server.connect();
    // Each is refused with `busy`; none reads its reply or closes.
    let start = Instant::now();
    let refused: Vec<_> = (0..50).map(|_| std::net::TcpStream::connect(server.addr).unwrap()).collect();
    // Connections are accepted in order: once a 51st client has its `busy`, the 50 were refused.
    let (mut s, mut r) = server.raw();
    s.write_all(b"{\"op\":\"spec\"}\n").unwrap();
    let mut reply = String::new();
    r.read_line(&mut reply).unwrap();
    assert_eq!(code(&reply), "busy", "{reply}");
    holder.reset_seeded(Some(1)).unwrap();
    for t in 0..20 {
        holder.step_action(t % 4).unwrap();
    }
    drop(holder);
    let (summary, _) = within(Duration::from_secs(5), move || server.stop());
    let took = start.elapsed();
    eprintln!("50 unread busy refusals, a 51st read, the holder's 21 requests and the stop took {took:?}");
    assert!(took < Duration::from_secs(2), "{took:?}");
    assert_eq!((summary.served, summary.refused), (1, 51));
    drop(refused);
}

#[test]
fn a_stop_does_not_wait_for_a_hanging_proxied_program() {
    let hang = common::program("fault_env.py", "hang");
    let server = Running::start(EnvFactory::program(hang, TIMEOUT), ServerConfig::default());
    let mut env = server.connect();
    env.reset_seeded(None).unwrap();
    env.step_action(1).unwrap();
    // The program never answers this one (it sleeps for a minute); the proxy would wait 10 s.
    let stepping = thread::spawn(move || env.step_action(1).map(|s| s.state));
    thread::sleep(Duration::from_millis(200));
    let start = Instant::now();
    let (summary, _) = within(Duration::from_secs(5), move || server.stop());
    let took = start.elapsed();
    eprintln!("with a proxied program hanging mid-request, the stop took {took:?}");
    assert!(took < Duration::from_secs(2), "the stop took {took:?}");
    assert_eq!(summary.served, 1);
    assert!(stepping.join().unwrap().is_err(), "the client's request ended with the connection");
}
