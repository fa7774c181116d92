//! Q-tables as CSV, shaped like the slide's table: the header `state,<action
//! names>`, then one named row per state, in order. Numbers are written in
//! their shortest form that reads back exactly.

use std::fmt::Write as _;

use carrot_core::QTable;

use crate::error::{quoted, ErrorKind, FormatError};

pub(crate) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) || s.trim() != s {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The CSV text of a Q-table: `state,<action names>`, then one named row per state.
pub fn qtable_to_csv(q: &QTable) -> String {
    let mut o = String::from("state");
    for a in q.action_names() {
        o.push(',');
        o.push_str(&csv_field(a));
    }
    o.push('\n');
    for s in 0..q.rows() {
        o.push_str(&csv_field(&q.row_names()[s]));
        for v in q.row(s) {
            let _ = write!(o, ",{v}");
        }
        o.push('\n');
    }
    o
}

/// Parses the CSV text of a Q-table.
pub fn parse_qtable_csv(text: &str, file: &str) -> Result<QTable, FormatError> {
    let mut rdr = csv::ReaderBuilder::new().has_headers(false).flexible(true).from_reader(text.as_bytes());
    let mut header: Option<Vec<String>> = None;
    let mut rows = Vec::new();
    let mut values = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(1, |p| p.line() as usize);
            FormatError::syntax(file, line, 1, format!("expected CSV, found {e}"))
        })?;
        let line = rec.position().map_or(1, |p| p.line() as usize);
        // Column of field i: one past the previous fields and their commas (exact when unquoted).
        let col = |i: usize| 1 + rec.iter().take(i).map(|f| f.chars().count() + 1).sum::<usize>();
        match &header {
            None => {
                if rec.get(0).map(str::trim) != Some("state") {
                    return Err(FormatError::expected(
                        file,
                        line,
                        1,
                        "a header starting with `state`",
                        &quoted(rec.get(0).unwrap_or("")),
                    ));
                }
                if rec.len() < 2 {
                    return Err(FormatError::expected(
                        file,
                        line,
                        col(1) - 1,
                        "at least one action name after `state`",
                        "none",
                    ));
                }
                header = Some(rec.iter().skip(1).map(|s| s.trim().to_string()).collect());
            }
            Some(h) => {
                if rec.len() != h.len() + 1 {
                    return Err(FormatError::invalid(
                        file,
                        line,
                        1,
                        format!(
                            "expected {} fields (a state name and {} values), found {}",
                            h.len() + 1,
                            h.len(),
                            rec.len()
                        ),
                    ));
                }
                rows.push(rec[0].trim().to_string());
                for i in 1..rec.len() {
                    let f = rec[i].trim();
                    match f.parse::<f64>() {
                        Ok(v) => values.push(v),
                        Err(_) => return Err(FormatError::expected(file, line, col(i), "a number", &quoted(f))),
                    }
                }
            }
        }
    }
    let Some(actions) = header else {
        return Err(FormatError::whole_file(
            ErrorKind::Syntax,
            file,
            "expected a header `state,<action names>`, found an empty file",
        ));
    };
    let n = rows.len();
    QTable::from_values(n, actions.len(), values, rows, actions).map_err(|e| FormatError::table(file, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qtable_io::tests::table;

    #[test]
    fn csv_is_the_slides_table_and_round_trips() {
        let mut q = QTable::new(2, 2, 0.0, vec!["s1".into(), "s2".into()], vec!["up".into(), "right".into()]);
        q.set(0, 1, -0.1);
        q.set(1, 0, -0.271);
        assert_eq!(qtable_to_csv(&q), "state,up,right\ns1,0,-0.1\ns2,-0.271,0\n");
        let q = table();
        assert_eq!(parse_qtable_csv(&qtable_to_csv(&q), "q.csv").unwrap(), q);
    }
}
