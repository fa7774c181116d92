//! An error quotes at most a bounded part of the input (40 characters and
//! `...`), however much of it is wrong: a 1 MB token, string or array in a
//! message would reach the terminal whole.

use carrot_formats::qtable_io::{parse_policy, parse_qtable_json, TableFormat};

const MB: usize = 1 << 20;

fn bounded(message: String) {
    assert!(message.len() < 300, "{} bytes: {}...", message.len(), &message[..300]);
    assert!(message.contains("..."), "{message}");
}

#[test]
fn a_huge_wrong_value_in_a_json_table_is_quoted_shortened() {
    let big = "y".repeat(MB);
    let cell = format!("{{\"states\": [\"a\"], \"actions\": [\"x\"], \"q\": [[\"{big}\"]]}}");
    bounded(parse_qtable_json(&cell, "q.json").unwrap_err().to_string());
    let row = format!("{{\"states\": [\"a\"], \"actions\": [\"x\"], \"q\": [\"{big}\"]}}");
    bounded(parse_qtable_json(&row, "q.json").unwrap_err().to_string());
    let names = format!("{{\"states\": \"{big}\", \"actions\": [\"x\"], \"q\": []}}");
    bounded(parse_qtable_json(&names, "q.json").unwrap_err().to_string());
    let policy = format!("{{\"s1\": [\"{big}\"]}}");
    bounded(parse_policy(&policy, "p.json", TableFormat::Json).unwrap_err().to_string());
}

#[test]
fn a_huge_index_in_a_course_file_is_quoted_shortened() {
    let text = format!("states: 2\n0 0 {} 0 1\n", "9".repeat(MB));
    bounded(carrot_formats::course::parse_course(&text, "m.course").unwrap_err().to_string());
}
