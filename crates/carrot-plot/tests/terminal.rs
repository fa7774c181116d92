//! Terminal renderings, snapshot-tested with colour off (and a check that
//! colour on only adds escape codes).

mod common;

use carrot_plot::figure::MAX_GRID_CELLS;
use carrot_plot::term::{self, Paint};
use carrot_plot::{compose, PolicyView};

fn strip_ansi(s: &str) -> String {
    let mut out = String::new();
    let mut chars = s.chars();
    while let Some(c) = chars.next() {
        if c == '\x1b' {
            for d in chars.by_ref() {
                if d == 'm' {
                    break;
                }
            }
        } else {
            out.push(c);
        }
    }
    out
}

#[test]
fn q_table_marks_every_greedy_value() {
    let m = common::grid();
    let q = common::solved(&m);
    insta::assert_snapshot!(term::qtable(&q, 3, Paint::new(false)));
}

#[test]
fn policy_map_sits_beside_the_map() {
    let m = common::grid();
    let q = common::solved(&m);
    let (policy, _) = compose::greedy(&q);
    let view = PolicyView { actions: &policy, action_names: m.action_names() };
    let text =
        term::policy_map(m.layout().unwrap(), m.terminal_states(), view, Paint::new(false), MAX_GRID_CELLS).unwrap();
    insta::assert_snapshot!(text);
}

#[test]
fn value_grid_aligns_values_and_keeps_letters() {
    let m = common::grid();
    let q = common::solved(&m);
    let (_, values) = compose::greedy(&q);
    let text =
        term::value_grid(m.layout().unwrap(), &values, m.terminal_states(), 2, Paint::new(false), MAX_GRID_CELLS)
            .unwrap();
    insta::assert_snapshot!(text);
}

#[test]
fn colour_on_adds_only_escape_codes() {
    let m = common::grid();
    let q = common::solved(&m);
    let (policy, values) = compose::greedy(&q);
    let layout = m.layout().unwrap();
    let view = PolicyView { actions: &policy, action_names: m.action_names() };
    let pairs = [
        (term::qtable(&q, 3, Paint::new(true)), term::qtable(&q, 3, Paint::new(false))),
        (
            term::policy_map(layout, m.terminal_states(), view, Paint::new(true), MAX_GRID_CELLS).unwrap(),
            term::policy_map(layout, m.terminal_states(), view, Paint::new(false), MAX_GRID_CELLS).unwrap(),
        ),
        (
            term::value_grid(layout, &values, m.terminal_states(), 2, Paint::new(true), MAX_GRID_CELLS).unwrap(),
            term::value_grid(layout, &values, m.terminal_states(), 2, Paint::new(false), MAX_GRID_CELLS).unwrap(),
        ),
    ];
    for (on, off) in pairs {
        assert!(on.contains("\x1b["), "no colour in {on:?}");
        assert!(!off.contains('\x1b'));
        assert_eq!(strip_ansi(&on), off);
    }
}

#[test]
fn a_policy_shorter_than_the_states_is_an_error() {
    let m = common::grid();
    let view = PolicyView { actions: &[0, 1], action_names: m.action_names() };
    let e = term::policy_map(m.layout().unwrap(), m.terminal_states(), view, Paint::new(false), MAX_GRID_CELLS);
    assert!(matches!(e, Err(carrot_plot::PlotError::Shape { what: "policy actions", .. })), "{e:?}");
}

#[test]
fn agent_map_puts_the_agent_on_its_cell() {
    let m = common::grid();
    let text = term::agent_map(m.layout().unwrap(), m.terminal_states(), 5, Paint::new(false), MAX_GRID_CELLS).unwrap();
    insta::assert_snapshot!(text);
}

#[test]
fn step_lines_name_states_actions_and_the_output_text() {
    let e = carrot_core::Experience {
        episode: 2,
        t: 7,
        state: 0,
        obs: 0,
        action: 1,
        reward: 1.5,
        next_state: 1,
        next_obs: 1,
        percept: None,
        terminated: true,
        truncated: false,
        text: "It makes me happy when you smile",
    };
    let names = ["happy".to_string(), "sad".to_string()];
    let acts = ["wait".to_string(), "smile".to_string()];
    insta::assert_snapshot!(term::step_line(&names, &acts, &e));
}

#[test]
fn show_prints_the_table_the_policy_map_and_the_values_of_a_grid() {
    let m = common::grid();
    let q = common::solved(&m);
    insta::assert_snapshot!(term::show(&q, Some(&m), 2, Paint::new(false)));
}

#[test]
fn show_without_a_grid_lists_the_policy() {
    let m = common::grid();
    let q = common::solved(&m);
    let text = term::show(&q, None, 2, Paint::new(false));
    assert!(text.contains("r0c0  down\n") && !text.contains("map"), "{text}");
}
