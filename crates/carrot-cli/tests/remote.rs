//! End-to-end tests of environment programs, `carrot serve`, `carrot sample`
//! and offline learning, through the `carrot` binary. They run the Python
//! examples under `python/examples/` with `python3`.

use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use serde_json::Value;

fn carrot() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_carrot"));
    c.current_dir(repo());
    c
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn run(args: &[&str]) -> Output {
    carrot().args(args).output().expect("the carrot binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn ok(args: &[&str]) -> String {
    let out = run(args);
    assert!(out.status.success(), "carrot {args:?} failed: {}{}", text(&out.stdout), text(&out.stderr));
    text(&out.stdout)
}

fn json_of(args: &[&str]) -> Value {
    let out = ok(args);
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("carrot {args:?} printed no JSON ({e}): {out}"))
}

fn path_str(p: &Path) -> &str {
    p.to_str().expect("temporary paths are UTF-8")
}

const PERSONALITY: &str = "python3 python/examples/personality_env.py";
const CORRIDOR: &str = "python3 python/examples/corridor_env.py";

/// The corridor of `python/examples/corridor_env.py` as a TOML model: entering
/// c4 pays 10 and ends the episode, entering any other cell costs 1.
fn corridor_toml() -> String {
    let mut s = String::from(
        "name = \"corridor\"\ndiscount = 0.9\nstates = [\"c0\", \"c1\", \"c2\", \"c3\", \"c4\"]\n\
         actions = [\"left\", \"right\"]\nterminal = [\"c4\"]\nstart = { c0 = 1 }\n\n\
         [state_rewards]\nc0 = -1\nc1 = -1\nc2 = -1\nc3 = -1\nc4 = 10\n",
    );
    for i in 0..4 {
        let (left, right) = (i.max(1) - 1, i + 1);
        for (action, to) in [("left", left), ("right", right)] {
            s.push_str(&format!(
                "\n[[transition]]\nfrom = \"c{i}\"\naction = \"{action}\"\nto = \"c{to}\"\nprobability = 1\n"
            ));
        }
    }
    s
}

#[test]
fn a_deterministic_program_learns_the_same_table_as_the_in_process_model() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("corridor.toml");
    std::fs::write(&model, corridor_toml()).unwrap();
    let (local, remote) = (dir.path().join("local.csv"), dir.path().join("remote.csv"));
    let common = ["--episodes", "40", "--seed", "3", "--eval-episodes", "0"];
    ok(&[&["learn", path_str(&model), "--out", path_str(&local)], &common[..]].concat());
    ok(&[&["learn", "--env-cmd", CORRIDOR, "--out", path_str(&remote)], &common[..]].concat());
    let (a, b) = (std::fs::read(&local).unwrap(), std::fs::read(&remote).unwrap());
    assert!(text(&a).starts_with("state,left,right\nc0,"), "{}", text(&a));
    assert_eq!(text(&a), text(&b), "the program's table must equal the model's, byte for byte");
}

#[test]
fn a_stochastic_program_learns_as_well_as_the_in_process_model_and_evaluates() {
    let dir = tempfile::tempdir().unwrap();
    let (local, remote) = (dir.path().join("local.csv"), dir.path().join("remote.csv"));
    let common = ["--episodes", "50", "--max-episode-steps", "50", "--seed", "2", "--eval-episodes", "0"];
    ok(&[&["learn", "personality", "--out", path_str(&local)], &common[..]].concat());
    let report = ok(&[&["learn", "--env-cmd", PERSONALITY, "--out", path_str(&remote)], &common[..]].concat());
    assert!(report.contains("50 episodes, 2500 steps"), "{report}");
    let grade = |q: &Path| json_of(&["eval", "personality", path_str(q), "--json", "--episodes", "1"]);
    let (l, r) = (grade(&local), grade(&remote));
    let (lv, rv, best) = (l["policy_value"].as_f64(), r["policy_value"].as_f64(), l["optimal_value"].as_f64());
    let (Some(lv), Some(rv), Some(best)) = (lv, rv, best) else { panic!("no exact grade: {l} {r}") };
    assert!((lv - rv).abs() <= 0.05 * best.abs(), "in-process {lv}, program {rv}, optimum {best}");
    assert!(rv >= 0.95 * best, "the program's table is far from optimal: {rv} vs {best}");
    // The table also runs back in the program.
    let ev = json_of(&[
        "eval",
        "--env-cmd",
        PERSONALITY,
        path_str(&remote),
        "--json",
        "--episodes",
        "3",
        "--max-episode-steps",
        "20",
    ]);
    assert_eq!(ev["episodes"], 3, "{ev}");
    assert_eq!(ev["mean_length"], 20.0, "personality never terminates: {ev}");
}

/// A Python program that answers spec and reset, and fails at the fifth step in the way `fault` says.
fn faulty_program(dir: &Path, name: &str, fault: &str) -> String {
    let script = format!(
        r#"import json, sys, time
n = 0
for line in sys.stdin:
    op = json.loads(line).get("op")
    if op == "spec":
        out = {{"protocol": 1, "states": 3, "actions": 2}}
    elif op == "reset":
        out = {{"state": 0}}
    elif op == "step":
        n += 1
        if n == 5:
            {fault}
        out = {{"state": 1, "reward": 1.0, "terminated": False, "truncated": False}}
    else:
        out = {{}}
    sys.stdout.write(json.dumps(out) + "\n")
    sys.stdout.flush()
"#
    );
    let path = dir.join(name);
    std::fs::write(&path, script).unwrap();
    format!("python3 {}", path_str(&path))
}

#[test]
fn a_failing_program_exits_4_names_the_request_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("crash.py", "sys.stderr.write('boom\\n'); sys.exit(3)", vec!["exited", "boom"]),
        ("garbage.py", "print('this is not json', flush=True); continue", vec!["not JSON", "\"this is not json\""]),
        ("hang.py", "time.sleep(30)", vec!["no reply within 1 s"]),
    ];
    for (name, fault, expected) in cases {
        let cmd = faulty_program(dir.path(), name, fault);
        let out = dir.path().join(format!("{name}.csv"));
        let res = run(&["learn", "--env-cmd", &cmd, "--episodes", "3", "--env-timeout", "1", "--out", path_str(&out)]);
        let err = text(&res.stderr);
        assert_eq!(res.status.code(), Some(4), "{name}: {err}");
        assert!(err.contains(r#"the request {"op":"step","action":"#), "{name} must name the request: {err}");
        assert!(err.contains("episode 0, step 4"), "{name}: {err}");
        for e in expected {
            assert!(err.contains(e), "{name}: expected {e:?} in: {err}");
        }
        assert!(!out.exists(), "{name}: a failed run must not write {}", out.display());
    }
}

#[test]
fn keep_partial_keeps_what_a_failed_run_has_under_the_partial_name() {
    let dir = tempfile::tempdir().unwrap();
    let cmd = faulty_program(dir.path(), "crash.py", "sys.exit(3)");
    let q = dir.path().join("q.csv");
    let res = run(&["learn", "--env-cmd", &cmd, "--episodes", "3", "--out", path_str(&q), "--keep-partial"]);
    assert_eq!(res.status.code(), Some(4));
    assert!(text(&res.stderr).contains("(--keep-partial)"), "{}", text(&res.stderr));
    assert!(!q.exists(), "a failed run never writes --out itself");
    let kept = dir.path().join("q.partial.csv");
    assert!(
        text(&res.stderr).contains(&format!("wrote what the run had to {}", kept.display())),
        "{}",
        text(&res.stderr)
    );
    assert!(std::fs::read_to_string(&kept).unwrap().starts_with("state,0,1\n"));

    let t = dir.path().join("t.csv");
    let args = ["sample", "--env-cmd", &cmd, "--episodes", "3", "--max-episode-steps", "3", "--out", path_str(&t)];
    let res = run(&args);
    assert_eq!(res.status.code(), Some(4), "{}", text(&res.stderr));
    assert!(text(&res.stderr).contains("episode 1, step 1"), "{}", text(&res.stderr));
    assert!(!t.exists(), "no --keep-partial: nothing written");
    let res = run(&[&args[..], &["--keep-partial"]].concat());
    assert_eq!(res.status.code(), Some(4));
    assert!(text(&res.stderr).contains("wrote the 4 transitions sampled to"), "{}", text(&res.stderr));
    assert!(!t.exists(), "a failed run never writes --out itself");
    let rows = std::fs::read_to_string(dir.path().join("t.partial.csv")).unwrap();
    assert_eq!(
        rows,
        "episode,t,state,action,reward,next_state,percept,terminated,truncated,text\n\
         0,0,0,1,1,1,,false,false,\n0,1,1,0,1,1,,false,false,\n0,2,1,0,1,1,,false,true,\n\
         1,0,0,1,1,1,,false,false,\n",
        "the third row is cut by --max-episode-steps (truncated); actions come from seed 0"
    );
}

/// Kills the server when the test ends, whether it passed or not.
struct ServerGuard(Child);

impl Drop for ServerGuard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn start_server(args: &[&str]) -> (ServerGuard, String) {
    let mut child = carrot()
        .arg("serve")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("carrot serve starts");
    let stdout = child.stdout.take().expect("piped stdout");
    let guard = ServerGuard(child);
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        let _ = BufReader::new(stdout).read_line(&mut line);
        let _ = tx.send(line);
    });
    let line = rx.recv_timeout(Duration::from_secs(10)).expect("the server prints its address within 10 s");
    let addr = line.trim().strip_prefix("listening on ").unwrap_or_else(|| panic!("first line: {line:?}")).to_string();
    (guard, addr)
}

struct Client {
    reader: BufReader<TcpStream>,
    writer: TcpStream,
}

impl Client {
    fn connect(addr: &str) -> Client {
        let s = TcpStream::connect(addr).expect("connects");
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        Client { reader: BufReader::new(s.try_clone().unwrap()), writer: s }
    }
    fn send(&mut self, line: &[u8]) -> Option<Value> {
        self.writer.write_all(line).ok()?;
        self.writer.write_all(b"\n").ok()?;
        let mut reply = String::new();
        match self.reader.read_line(&mut reply) {
            Ok(n) if n > 0 => Some(serde_json::from_str(&reply).unwrap_or_else(|e| panic!("{e}: {reply}"))),
            _ => None,
        }
    }
}

#[test]
fn serve_answers_python_and_rust_clients_and_survives_garbage() {
    let (_server, addr) = start_server(&["personality", "--listen", "127.0.0.1:0", "--max-line", "4096"]);
    assert!(addr.starts_with("127.0.0.1:"), "{addr}");

    // A client that stays connected while the others misbehave.
    let mut steady = Client::connect(&addr);
    assert_eq!(steady.send(br#"{"op":"spec"}"#).unwrap()["states"], 4);
    assert!(steady.send(br#"{"op":"reset","seed":5}"#).unwrap()["state"].is_u64());

    let agent = Command::new("python3")
        .current_dir(repo())
        .args(["python/examples/random_agent.py", &addr, "--episodes", "3", "--seed", "1", "--max-steps", "20"])
        .output()
        .expect("python3 runs");
    let out = text(&agent.stdout);
    assert!(agent.status.success(), "{out}{}", text(&agent.stderr));
    assert!(out.contains("episode 2: 20 steps"), "{out}");
    assert!(out.contains("\"mean_return\""), "{out}");

    let mut bad = Client::connect(&addr);
    let reply = bad.send(b"this is garbage").expect("an error reply");
    assert_eq!(reply["error"]["code"], "bad_request", "{reply}");
    assert!(bad.send(br#"{"op":"dance"}"#).expect("a reply")["error"]["code"].is_string());

    // A line over --max-line gets an error reply or a closed connection, never a hang.
    let mut long = Client::connect(&addr);
    let huge = vec![b'x'; 64 * 1024];
    if let Some(r) = long.send(&huge) {
        assert!(r["error"]["code"].is_string(), "{r}");
    }

    // 50 clients at once, each with its own environment.
    let mut many: Vec<Client> = (0..50).map(|_| Client::connect(&addr)).collect();
    for c in &mut many {
        assert_eq!(c.send(br#"{"op":"reset","seed":1}"#).expect("served")["state"], 0);
    }

    let step = steady.send(br#"{"op":"step","action":0}"#).expect("still served");
    assert!(step["reward"].is_number() && step["terminated"] == false, "{step}");
}

#[test]
fn serve_refuses_a_public_address_without_public() {
    let res = run(&["serve", "personality", "--listen", "0.0.0.0:0"]);
    assert_eq!(res.status.code(), Some(2));
    assert!(text(&res.stderr).contains("--public"), "{}", text(&res.stderr));
}

#[test]
fn serve_stops_cleanly_on_sigterm() {
    let (mut server, addr) = start_server(&["delivery-grid"]);
    let mut c = Client::connect(&addr);
    assert_eq!(c.send(br#"{"op":"spec"}"#).unwrap()["actions"], 4);
    drop(c);
    let pid = server.0.id().to_string();
    let killed = Command::new("kill").args(["-TERM", &pid]).status().expect("kill runs");
    assert!(killed.success());
    let mut waited = None;
    for _ in 0..100 {
        if let Ok(Some(st)) = server.0.try_wait() {
            waited = Some(st);
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = waited.expect("the server exits within 2 s of SIGTERM");
    assert!(status.success(), "{status:?}");
}

/// The greedy (first-best) actions of a delivery-grid table, and the path they take from s1.
fn greedy_path(q: &Value) -> Vec<String> {
    let rows = q["q"].as_array().expect("a q array");
    let names: Vec<&str> = q["states"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    let mut s = 0usize;
    let mut path = vec![names[0].to_string()];
    for _ in 0..10 {
        if names[s] == "s9" {
            break;
        }
        let row: Vec<f64> = rows[s].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        let best = (0..4).fold(0, |b, a| if row[a] > row[b] { a } else { b });
        let (r, c) = (s / 3, s % 3);
        let (r, c) = match best {
            0 => (r.saturating_sub(1), c),
            1 => ((r + 1).min(2), c),
            2 => (r, c.saturating_sub(1)),
            _ => (r, (c + 1).min(2)),
        };
        s = r * 3 + c;
        path.push(names[s].to_string());
    }
    path
}

#[test]
fn offline_learning_from_a_random_log_recovers_the_optimal_policy() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("t.csv");
    let said = ok(&[
        "sample",
        "delivery-grid",
        "--episodes",
        "200",
        "--policy",
        "random",
        "--seed",
        "1",
        "--out",
        path_str(&log),
    ]);
    assert!(said.contains("(200 episodes)"), "{said}");
    let rows = std::fs::read_to_string(&log).unwrap();
    assert!(rows.starts_with("episode,t,state,action,reward,next_state,percept,terminated,truncated,text\n0,0,0,"));
    assert_eq!(rows.lines().filter(|l| l.contains(",true,false,")).count(), 200, "every episode reaches s9");

    for method in ["model", "batch"] {
        let q = dir.path().join(format!("q_{method}.json"));
        let args = ["learn", "delivery-grid", "--from", path_str(&log), "--offline", method, "--out", path_str(&q)];
        let v = json_of(&[&args[..], &["--json", "--eval-episodes", "10"]].concat());
        let algorithm = if method == "model" { "certainty-equivalence" } else { "batch-q-learning" };
        assert_eq!(v["algorithm"], algorithm, "{v}");
        assert_eq!(v["grade"]["optimal"], true, "{method}: {v}");
        assert_eq!(v["coverage"]["unseen"], 4, "{method}: {v}");
        assert_eq!(v["coverage"]["unseen_first"][0], "s5/up", "{method}: {v}");
        assert_eq!(v["coverage"]["end_only_states"][0], "s9", "{method}: {v}");
        assert_eq!(v["evaluation"]["goal_rate"], 1.0, "{method}: {v}");

        let table: Value = serde_json::from_str(&std::fs::read_to_string(&q).unwrap()).unwrap();
        let q_s1_right = table["q"][0][3].as_f64().unwrap();
        assert!((q_s1_right - 4.58).abs() < 1e-6, "{method}: Q(s1, right) = {q_s1_right}");
        let path = greedy_path(&table);
        assert_eq!(path.first().map(String::as_str), Some("s1"));
        assert_eq!(path.last().map(String::as_str), Some("s9"), "{method}: {path:?}");
        assert_eq!(path.len(), 5, "{method}: four moves: {path:?}");
        assert!(!path.iter().any(|s| s == "s5"), "{method}: {path:?}");

        let report = ok(&args);
        assert!(report.contains("4 never seen: s5/up, s5/down, s5/left, s5/right"), "{report}");
    }
}

#[test]
fn sample_with_an_epsilon_greedy_policy_and_bad_policies() {
    let dir = tempfile::tempdir().unwrap();
    let q = dir.path().join("q.csv");
    ok(&["learn", "delivery-grid", "--seed", "1", "--out", path_str(&q), "--eval-episodes", "0"]);
    let t = dir.path().join("t.jsonl");
    let policy = format!("epsilon:0.1:{}", path_str(&q));
    ok(&["sample", "delivery-grid", "--episodes", "20", "--policy", &policy, "--seed", "4", "--out", path_str(&t)]);
    let lines: Vec<Value> =
        std::fs::read_to_string(&t).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.iter().filter(|r| r["terminated"] == true).count(), 20);
    assert!(lines.len() < 20 * 10, "a near-greedy policy takes short paths: {} rows", lines.len());
    assert_eq!(lines[0]["episode"], 0);
    assert_eq!(lines[0]["t"], 0);

    for bad in ["epsilon:x:q.csv", "epsilon:1.5:q.csv", "epsilon:0.1", "no-such-table.csv", "greedy"] {
        let out = dir.path().join("never.csv");
        let res = run(&["sample", "delivery-grid", "--policy", bad, "--out", path_str(&out)]);
        assert_eq!(res.status.code(), Some(2), "{bad}: {}", text(&res.stderr));
        assert!(text(&res.stderr).contains("bad --policy"), "{bad}: {}", text(&res.stderr));
        assert!(!out.exists());
    }
}

#[test]
fn help_shows_examples() {
    for cmd in ["serve", "sample"] {
        let out = ok(&[cmd, "--help"]);
        assert!(out.contains("Examples:"), "{cmd}: {out}");
    }
}
