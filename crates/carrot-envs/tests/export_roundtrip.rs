//! Every built-in can be written in the course and TOML formats, and reads
//! back to the same model: outcomes (next state, probability, reward,
//! terminated flag, percept, text), names, start, discount, terminal and
//! reset states. Only the grid layout, which neither format writes, is lost.

use carrot_core::Mdp;
use carrot_envs::delivery::delivery_grid;
use carrot_envs::grid4x4::grid4x4;
use carrot_envs::personality::personality;
use carrot_envs::robot_nav::robot_nav;
use carrot_formats::course::{parse_course, write_course};
use carrot_formats::toml_format::{parse_toml, write_toml};

type Row = (usize, usize, usize, f64, f64, bool);

/// Every outcome as `(state, action, next, prob, reward, terminated)`.
fn rows(m: &Mdp) -> Vec<Row> {
    let mut v = Vec::new();
    for s in 0..m.num_states() {
        for a in 0..m.num_actions() {
            v.extend(m.outcomes(s, a).map(|o| (s, a, o.next, o.prob, o.reward, o.terminated)));
        }
    }
    v
}

/// The model without its layout, as the formats give it back.
fn without_layout(m: &Mdp) -> Mdp {
    let mut m = m.clone();
    m.set_layout(None);
    m
}

fn assert_same(back: &Mdp, m: &Mdp, text: &str) {
    assert_eq!(rows(back), rows(m), "{text}");
    assert_eq!(back.state_names(), m.state_names());
    assert_eq!(back.action_names(), m.action_names());
    assert_eq!(back.start(), m.start());
    assert_eq!(back.discount(), m.discount());
    assert_eq!(back.terminal_states(), m.terminal_states());
    assert_eq!(back.reset_states(), m.reset_states());
    assert_eq!(back, &without_layout(m), "{text}");
}

fn course_round_trip(m: &Mdp) -> String {
    let text = write_course(m).unwrap_or_else(|e| panic!("{}: {e}", m.name()));
    let back = parse_course(&text, "exported.course").unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_same(&back, m, &text);
    text
}

fn toml_round_trip(m: &Mdp) -> String {
    let text = write_toml(m);
    let back = parse_toml(&text, "exported.toml").unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_same(&back, m, &text);
    text
}

#[test]
fn delivery_grid_writes_its_hazard_as_a_reset_state() {
    let m = delivery_grid();
    let text = course_round_trip(&m);
    assert!(text.contains("\nreset: 4\n"), "{text}");
    // s2 down and s4 right enter s5, which pays -10; s1 up bumps and pays -1
    assert!(text.contains("\n1 1 4 - 1\n"), "{text}");
    assert!(text.contains("\n3 3 4 - 1\n"), "{text}");
    assert!(text.contains("\n0 0 0 - 1\n"), "{text}");
    assert!(text.contains("\n0 -1\n"), "{text}");
    assert!(text.contains("\n4 -10\n"), "{text}");
    assert!(text.contains("\n8 10\n"), "{text}");
    // and the model read back still sends the robot from s2 straight to s1
    let back = parse_course(&text, "d.course").unwrap();
    let o: Vec<_> = back.outcomes(1, 1).map(|o| (o.next, o.prob, o.reward, o.terminated)).collect();
    assert_eq!(o, [(0, 1.0, -10.0, false)]);
    let text = toml_round_trip(&m);
    assert!(text.contains("reset = [\"s5\"]\n"), "{text}");
}

#[test]
fn the_grids_round_trip_with_and_without_slip() {
    for spec in
        ["delivery-grid", "delivery-grid:slip=0.2", "grid4x4", "grid4x4:slip=0.1", "robot-nav", "robot-nav:slip=0"]
    {
        let m = carrot_envs::make(spec).unwrap();
        course_round_trip(&m);
        toml_round_trip(&m);
    }
    let m = grid4x4();
    assert_eq!(m.reset_states(), [5, 10]);
    assert!(course_round_trip(&m).contains("\nreset: 5 10\n"));
    let m = robot_nav();
    assert!(m.reset_states().is_empty());
    assert!(!course_round_trip(&m).contains("reset:"));
}

#[test]
fn personality_round_trips_with_percepts_and_texts() {
    let m = personality();
    course_round_trip(&m);
    toml_round_trip(&m);
}

#[test]
fn every_registered_builtin_exports_in_both_formats() {
    // a simulator (drone-continuous) has no model to export
    for b in carrot_envs::registry::table().iter().filter(|b| b.info.forms != carrot_envs::registry::Forms::Simulator) {
        // the drone's default (23,328 states) takes minutes through TOML in a
        // debug build: a one-row city has every kind of outcome, in 864 states
        let spec = if b.info.name == "drone" { "drone:map=D.a" } else { b.info.name };
        let m = carrot_envs::make(spec).unwrap();
        // random MDPs and forest pay rewards per (state, action), the drone
        // per outcome (collisions, deliveries, battery used), which the
        // course format cannot write; it must say so rather than write them
        if matches!(b.info.name, "random" | "forest" | "drone") {
            assert!(carrot_formats::course::write_course(&m).is_err(), "{}", b.info.name);
        } else {
            course_round_trip(&m);
        }
        toml_round_trip(&m);
    }
}
