//! Course and textbook fidelity, end to end: slip and reward conventions as
//! the textbooks write them (Russell & Norvig's utilities, Sutton & Barto's
//! Example 4.1), grades that say what they graded, and honest stops.

mod util;

use serde_json::Value;
use util::{carrot, fails, json, ok, path, repo, stderr, stdout, tmp};

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("expected a number, found {v}"))
}

fn values(v: &Value) -> Vec<f64> {
    v["values"].as_array().expect("values").iter().map(num).collect()
}

fn names(v: &Value) -> Vec<String> {
    v["states"].as_array().expect("states").iter().map(|s| s.as_str().unwrap().to_string()).collect()
}

fn example(name: &str) -> String {
    repo().join("examples").join(name).display().to_string()
}

/// The map of `examples/rn-maze.grid`: `g` +1, `b` -1, `.` and `S` -0.04, `#` walls.
const MAZE: [&str; 6] = ["g . . . # g", ". b . . b .", "# . g . . b", ". . S . # .", "b # . g . .", ". . . b . g"];

/// Russell & Norvig's value iteration, written out independently of carrot:
/// U(s) = R(s) + γ max_a Σ P(s'|s,a) U(s'), the intended move 0.8 and each
/// side 0.1, bumping into a wall or the edge keeps the agent in place, no
/// terminal states. Returns U by cell name `r<row>c<col>`.
fn book_value_iteration(map: &[&str], gamma: f64) -> Vec<(String, f64)> {
    let grid: Vec<Vec<char>> = map.iter().map(|r| r.chars().filter(|c| !c.is_whitespace()).collect()).collect();
    let (rows, cols) = (grid.len() as i64, grid[0].len() as i64);
    let reward = |c: char| match c {
        'g' => 1.0,
        'b' => -1.0,
        _ => -0.04,
    };
    let open = |r: i64, c: i64| r >= 0 && c >= 0 && r < rows && c < cols && grid[r as usize][c as usize] != '#';
    // up, down, left, right, and the two sides of each
    let moves = [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)];
    let sides = [[2usize, 3usize], [2, 3], [0, 1], [0, 1]];
    let mut u = vec![vec![0.0f64; cols as usize]; rows as usize];
    for _ in 0..100_000 {
        let mut next = u.clone();
        let mut delta = 0.0f64;
        for r in 0..rows {
            for c in 0..cols {
                if !open(r, c) {
                    continue;
                }
                let to = |m: usize| {
                    let (nr, nc) = (r + moves[m].0, c + moves[m].1);
                    if open(nr, nc) {
                        u[nr as usize][nc as usize]
                    } else {
                        u[r as usize][c as usize]
                    }
                };
                let best = (0..4)
                    .map(|a| 0.8 * to(a) + 0.1 * to(sides[a][0]) + 0.1 * to(sides[a][1]))
                    .fold(f64::NEG_INFINITY, f64::max);
                let new = reward(grid[r as usize][c as usize]) + gamma * best;
                delta = delta.max((new - u[r as usize][c as usize]).abs());
                next[r as usize][c as usize] = new;
            }
        }
        u = next;
        if delta < 1e-13 {
            break;
        }
    }
    let mut out = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            if open(r, c) {
                out.push((format!("r{r}c{c}"), u[r as usize][c as usize]));
            }
        }
    }
    out
}

#[test]
fn the_course_maze_states_its_slip_unambiguously_and_solve_prints_the_books_utilities() {
    let file = example("rn-maze.grid");
    let text = std::fs::read_to_string(&file).unwrap();
    // the slip as the textbooks write it, and the book's reward convention
    assert!(text.lines().any(|l| l.trim() == "move: 0.8"), "{text}");
    assert!(!text.lines().any(|l| l.trim_start().starts_with("slip:")), "{text}");
    assert!(text.lines().any(|l| l.trim() == "reward_paid: for_being_in"), "{text}");
    assert!(text.lines().any(|l| l.trim() == "discount: 0.99"), "{text}");
    // the file's map is the one the independent value iteration models
    let map: Vec<&str> = text.lines().filter(|l| !l.contains(':') && !l.starts_with("//") && !l.is_empty()).collect();
    assert_eq!(map, MAZE);
    assert!(MAZE.iter().all(|r| !r.contains('G') && !r.contains('X')), "no terminal states");

    let v = json(&["solve", &file, "--json"]);
    assert_eq!(v["reward_paid"], "for_being_in");
    assert_eq!(v["termination"], "converged");
    let got: Vec<(String, f64)> = names(&v).into_iter().zip(values(&v)).collect();
    let want = book_value_iteration(&MAZE, 0.99);
    assert_eq!(got.len(), want.len());
    for ((gn, gu), (wn, wu)) in got.iter().zip(&want) {
        assert_eq!(gn, wn);
        // solve guarantees ||V - V*|| < ε/2 = 5e-9, so U = R + γV is as close
        assert!((gu - wu).abs() < 1e-8, "{gn}: carrot {gu}, the book's value iteration {wu}");
    }
    // the text report prints the same utilities and says which convention they are in
    let out = ok(&["solve", &file]);
    assert!(out.contains("U* (utilities, Russell & Norvig's convention)"), "{out}");
    assert!(out.contains("rewards are paid for being in a state"), "{out}");
    let start = want.iter().find(|(n, _)| n == "r3c2").unwrap().1;
    assert!(out.contains(&format!("start value {start:.6}")), "{out}");
}

#[test]
fn robot_nav_solve_prints_russell_and_norvigs_figure_17_3_utilities() {
    let v = json(&["solve", "robot-nav", "--json"]);
    assert_eq!(v["reward_paid"], "for_being_in");
    let got: Vec<(String, f64)> = names(&v).into_iter().zip(values(&v)).collect();
    for (cell, book) in [
        ("(1,1)", 0.705),
        ("(1,2)", 0.762),
        ("(1,3)", 0.812),
        ("(2,1)", 0.655),
        ("(2,3)", 0.868),
        ("(3,1)", 0.611),
        ("(3,2)", 0.660),
        ("(3,3)", 0.918),
        ("(4,1)", 0.388),
        ("(4,3)", 1.0),
        ("(4,2)", -1.0),
    ] {
        let u = got.iter().find(|(n, _)| n == cell).unwrap().1;
        assert!((u - book).abs() <= 5e-4, "{cell}: {u} vs the book's {book}");
    }
    assert!((num(&v["start_value"]) - 0.705).abs() <= 5e-4, "{v}");
    // Q is the same number in both conventions: Q((1,1), forward) = Σ P U(s')
    let q_forward = num(&v["q"][7][0]);
    let u = |n: &str| got.iter().find(|(m, _)| m == n).unwrap().1;
    assert!((q_forward - (0.8 * u("(1,2)") + 0.1 * u("(1,1)") + 0.1 * u("(2,1)"))).abs() < 1e-9);
    let out = ok(&["solve", "robot-nav"]);
    assert!(out.contains("(1,1)  0.705") && out.contains("(4,1)  0.388"), "{out}");
}

#[test]
fn sutton_and_bartos_example_4_1_values_from_a_uniform_random_policy_file() {
    // Figure 4.1, k = ∞: the value of the equiprobable random policy
    let want = [0.0, -14., -20., -22., -14., -18., -20., -20., -20., -20., -18., -14., -22., -20., -14., 0.0];
    let grid = example("sb-gridworld.grid");
    let d = tmp();
    let wide = path(&d, "uniform.csv");
    let long = path(&d, "uniform-long.csv");
    let json_file = path(&d, "uniform.json");
    let mut wide_text = String::from("state,P(up),P(down),P(left),P(right)\n");
    let mut long_text = String::from("state,action,probability\n");
    let mut json_text = Vec::new();
    for s in 1..=14 {
        wide_text.push_str(&format!("{s},0.25,0.25,0.25,0.25\n"));
        for a in ["up", "down", "left", "right"] {
            long_text.push_str(&format!("{s},{a},0.25\n"));
        }
        json_text.push(format!("\"{s}\": {{\"up\": 0.25, \"down\": 0.25, \"left\": 0.25, \"right\": 0.25}}"));
    }
    std::fs::write(&wide, wide_text).unwrap();
    std::fs::write(&long, long_text).unwrap();
    std::fs::write(&json_file, format!("{{{}}}", json_text.join(", "))).unwrap();
    for policy in [wide.clone(), long, json_file] {
        let v = json(&["evaluate-policy", &grid, &policy, "--json"]);
        assert_eq!(v["policy"], "stochastic policy", "{policy}");
        let got = values(&v);
        assert_eq!(got.len(), 16);
        for (s, (g, w)) in got.iter().zip(want).enumerate() {
            assert!((g - w).abs() < 1e-9, "{policy}: state {s}: {g} vs {w}");
        }
    }
    let out = ok(&["evaluate-policy", &grid, &wide]);
    assert!(out.contains("stochastic policy") && out.contains("-22.0000"), "{out}");
}

#[test]
fn stochastic_policy_files_that_do_not_fit_say_where() {
    let d = tmp();
    let grid = example("sb-gridworld.grid");
    let bad = path(&d, "bad.csv");
    std::fs::write(&bad, "state,P(up),P(down),P(left),P(right)\n1,0.5,0.25,0.25,0.25\n2,0.25,0.25,0.25,0.25\n")
        .unwrap();
    fails(&["evaluate-policy", &grid, &bad], 3, "line 2: state '1': the probabilities sum to 1.25, expected 1");
    fails(&["evaluate-policy", &grid, &bad], 3, "state '3' has no distribution (it is not terminal)");
    std::fs::write(&bad, "state,P(up),P(jump)\n1,0.5,0.5\n").unwrap();
    fails(&["evaluate-policy", &grid, &bad], 3, "no action is named 'jump'");
    std::fs::write(&bad, "state,action,probability\n1,up,2\n").unwrap();
    fails(&["evaluate-policy", &grid, &bad], 3, "bad.csv:2: expected a probability in [0, 1], found \"2\"");
}

#[test]
fn grid_files_with_the_ambiguous_slip_are_refused_showing_both_readings() {
    let d = tmp();
    let f = path(&d, "m.grid");
    std::fs::write(&f, "slip: 0.2\nS . G\n").unwrap();
    fails(&["check", &f], 3, "intended 0.8, each side 0.1 (`move: 0.8`)");
    fails(&["check", &f], 3, "intended 0.6, each side 0.2 (`slip_each_side: 0.2`)");
    std::fs::write(&f, "slip_each_side: 0.1\nS . G\n").unwrap();
    let v = json(&["solve", &f, "--json"]);
    assert_eq!(v["termination"], "converged");
}

#[test]
fn grid_files_past_the_cell_cap_are_refused_naming_the_cap() {
    let d = tmp();
    let f = path(&d, "big.grid");
    // 501 rows of 500 cells: one row past MAX_GRID_CELLS
    let mut text = String::from("S");
    text.push_str(&".".repeat(499));
    text.push('\n');
    for _ in 0..500 {
        text.push_str(&".".repeat(500));
        text.push('\n');
    }
    std::fs::write(&f, text).unwrap();
    fails(
        &["check", &f],
        3,
        "big.grid:501:1: the map has more than 250000 cells (the grid reader's limit, MAX_GRID_CELLS",
    );
}

#[test]
fn solve_stopped_at_the_iteration_limit_exits_5_and_says_so() {
    let o = carrot(&["solve", "delivery-grid", "--max-iterations", "2"]);
    assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
    let out = stdout(&o);
    let header = out.lines().next().unwrap();
    assert!(header.contains("stopped at the iteration limit (2 sweeps), residual "), "{header}");
    assert!(header.contains("bound ||V - V*|| <= γ/(1-γ)·residual = "), "{header}");
    assert!(stderr(&o).contains("not converged") && stderr(&o).contains("--allow-unconverged"), "{}", stderr(&o));
    // the results are still reported, and --allow-unconverged accepts them
    assert!(out.contains("V*"), "{out}");
    let v = json(&["solve", "delivery-grid", "--max-iterations", "2", "--allow-unconverged", "--json"]);
    assert_eq!(v["termination"], "max-iterations");
    assert!(num(&v["error_bound"]) > 0.0, "{v}");
    // γ = 1 has no bound, and says so
    let o = carrot(&["solve", "robot-nav", "--max-iterations", "3"]);
    assert_eq!(o.status.code(), Some(5));
    assert!(stdout(&o).contains("no bound on ||V - V*|| at γ = 1"), "{}", stdout(&o));
    // a run that converges says by which rule
    let out = ok(&["solve", "delivery-grid"]);
    assert!(out.contains("stopping rule: residual < ε(1-γ)/(2γ) = 5.56e-10, so ||V - V*|| < ε/2"), "{out}");
}

#[test]
fn solve_at_discount_one_stops_by_the_documented_rule_and_near_v_star() {
    let exact = json(&["solve", "FrozenLake-v1", "--method", "pi", "--json"]);
    let vi = json(&["solve", "FrozenLake-v1", "--json"]);
    assert!(vi["stopping_rule"].as_str().unwrap().contains("estimated distance to V*"), "{vi}");
    let dist = values(&vi).iter().zip(values(&exact)).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(dist < 1e-8, "||V - V*|| = {dist:e}");
}

#[test]
fn divergence_at_a_discount_below_one_is_not_blamed_on_discount_one() {
    let d = tmp();
    let f = path(&d, "huge.toml");
    std::fs::write(
        &f,
        "discount = 0.9\nstates = [\"a\"]\nactions = [\"stay\"]\n[[transition]]\nfrom = \"a\"\naction = \"stay\"\n\
         to = \"a\"\nreward = 1e308\n",
    )
    .unwrap();
    let o = carrot(&["solve", &f]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("with discount 0.9") && !err.contains("discount 1"), "{err}");
}

/// From s0, `go` ends the episode with +1 and `stay` detours to s1, which
/// offers the same choice; the table is right in s0 and wrong in s1.
const DETOUR: &str = "name = \"detour\"\ndiscount = 0.9\nstates = [\"s0\", \"s1\", \"end\"]\n\
actions = [\"go\", \"stay\"]\nterminal = [\"end\"]\nstart = \"s0\"\n\
[[transition]]\nfrom = \"s0\"\naction = \"go\"\nto = \"end\"\nreward = 1.0\n\
[[transition]]\nfrom = \"s0\"\naction = \"stay\"\nto = \"s1\"\n\
[[transition]]\nfrom = \"s1\"\naction = \"go\"\nto = \"end\"\nreward = 1.0\n\
[[transition]]\nfrom = \"s1\"\naction = \"stay\"\nto = \"s1\"\n";

#[test]
fn eval_shows_both_grades_for_a_table_optimal_from_the_start_but_wrong_elsewhere() {
    let d = tmp();
    let (model, q, good) = (path(&d, "detour.toml"), path(&d, "q.csv"), path(&d, "good.csv"));
    std::fs::write(&model, DETOUR).unwrap();
    std::fs::write(&q, "state,go,stay\ns0,1,0.9\ns1,0.5,0.95\nend,0,0\n").unwrap();
    ok(&["solve", &model, "--out", &good]);
    let out = ok(&["eval", &model, &q, "--episodes", "10"]);
    assert!(
        out.contains("  ratio 1.0000 from the start, 0.5000 from all 2 reachable states; optimal_action_share 0.5000"),
        "{out}"
    );
    let v = json(&["eval", &model, &q, "--episodes", "10", "--json"]);
    assert_eq!((num(&v["ratio"]), num(&v["ratio_all"])), (1.0, 0.5), "{v}");
    assert_eq!((num(&v["policy_value_all"]), num(&v["optimal_value_all"])), (0.5, 1.0), "{v}");
    assert!((num(&v["max_q_error"]) - 0.5).abs() < 1e-12 && (num(&v["max_q_error_greedy"]) - 0.05).abs() < 1e-12);
    // grade ranks by the start by default, and by all states when asked, saying which
    let g = json(&["grade", &model, &q, &good, "--format", "json"]);
    assert_eq!(g["grade_from"], "start");
    assert_eq!((num(&g["grades"][0]["ratio"]), num(&g["grades"][1]["ratio"])), (1.0, 1.0), "{g}");
    let g = json(&["grade", &model, &q, &good, "--format", "json", "--grade-from", "all"]);
    assert_eq!(g["grade_from"], "all");
    assert_eq!(g["grades"][0]["file"], good.as_str());
    assert_eq!((num(&g["grades"][0]["ratio"]), num(&g["grades"][1]["ratio"])), (1.0, 0.5), "{g}");
    let text = ok(&["grade", &model, &q, &good, "--grade-from", "all"]);
    assert!(
        text.lines().next().unwrap().contains("from all reachable states (uniform): optimal value 1.000000"),
        "{text}"
    );
}

/// The optimal-action share over all reachable states of each seed's table.
fn shares(v: &Value) -> Vec<f64> {
    v["seeds"].as_array().unwrap().iter().map(|r| num(&r["optimal_action_share"])).collect()
}

#[test]
fn the_default_start_covers_an_episodic_maze_and_learns_every_reachable_cell() {
    let maze = example("maze.grid");
    let args = ["learn", &maze, "--seeds", "0..10", "--json", "--progress", "none", "--eval-episodes", "0"];
    // From the model's start alone, the cells far from the path are barely tried.
    let mut alone = args.to_vec();
    alone.extend(["--cover-visits", "0"]);
    let before = shares(&json(&alone));
    assert!(before.iter().filter(|&&s| s == 1.0).count() <= 5, "{before:?}");
    // The default goes on from exploring starts until every reachable pair was tried 30 times.
    let after = shares(&json(&args));
    assert!(after.iter().filter(|&&s| s == 1.0).count() >= 9, "{after:?}");
    let one = json(&["learn", &maze, "--seed", "3", "--json", "--progress", "none", "--eval-episodes", "0"]);
    let pass = &one["stats"]["covering_pass"];
    assert_eq!(pass["min_visits"], 30);
    assert_eq!(pass["left"], 0);
    assert!(num(&pass["episodes"]) > 0.0);
    assert!(num(&one["coverage"]["least_visited"]["visits"]) >= 30.0);
    // The run's own episodes are what was asked for; the pass's are apart.
    assert_eq!(one["stats"]["episodes"], one["hyperparameters"]["budget"]["episodes"]);
    let text = ok(&["learn", &maze, "--seed", "3", "--progress", "none", "-q", "--eval-episodes", "0"]);
    assert!(text.contains("start: the model's start distribution, then "), "{text}");
    assert!(text.contains("episodes from exploring starts covered the "), "{text}");
}

#[test]
fn an_explicit_model_start_a_step_budget_or_a_replay_runs_no_covering_pass() {
    let maze = example("maze.grid");
    for extra in [&["--start", "model"][..], &["--steps", "500"], &["--first-actions", "right", "--episodes", "50"]] {
        let mut args = vec!["learn", &maze, "--json", "--progress", "none", "--eval-episodes", "0"];
        args.extend_from_slice(extra);
        let v = json(&args);
        assert!(v["stats"]["covering_pass"].is_null(), "{extra:?}: {}", v["stats"]);
        assert!(v["hyperparameters"]["cover_visits"].is_null(), "{extra:?}");
    }
    // the refresher's first update stays one step
    let v =
        json(&["learn", "delivery-grid", "--first-actions", "right", "--steps", "1", "--json", "--eval-episodes", "0"]);
    assert_eq!(v["stats"]["steps"], 1);
}
