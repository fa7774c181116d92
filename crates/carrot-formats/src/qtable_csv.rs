//! Q-tables as CSV, shaped like the slide's table: the header `state,<action
//! names>`, then one named row per state, in order. Numbers are written in
//! their shortest form that reads back exactly.
//!
//! A time-aware table (one layer per step of a horizon `H`) has the header
//! `steps_left,state,<action names>` and its rows layer by layer, from
//! `steps_left = H` (the first step) down to 1, each layer's states in order.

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

/// The CSV text of a Q-table: `state,<action names>`, then one named row
/// per state (`steps_left,state,...` for a time-aware table).
pub fn qtable_to_csv(q: &QTable) -> String {
    let mut o = String::from(if q.horizon().is_some() { "steps_left,state" } else { "state" });
    for a in q.action_names() {
        o.push(',');
        o.push_str(&csv_field(a));
    }
    o.push('\n');
    let (layer, horizon) = (q.states().max(1), q.horizon().unwrap_or(0) as usize);
    for s in 0..q.rows() {
        if horizon > 0 {
            let _ = write!(o, "{},", horizon - s / layer);
        }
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
    // A time-aware table's first column, steps_left, and its values in row order.
    let mut timed = false;
    let mut steps_left: Vec<(u32, usize)> = Vec::new();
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
                timed = rec.get(0).map(str::trim) == Some("steps_left") && rec.get(1).map(str::trim) == Some("state");
                if timed {
                    if rec.len() < 3 {
                        return Err(FormatError::expected(
                            file,
                            line,
                            col(2) - 1,
                            "at least one action name after `steps_left,state`",
                            "none",
                        ));
                    }
                    header = Some(rec.iter().skip(2).map(|s| s.trim().to_string()).collect());
                    continue;
                }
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
                let first = usize::from(timed);
                if timed {
                    let f = rec.get(0).unwrap_or("").trim();
                    match f.parse::<u32>() {
                        Ok(t) if t > 0 => steps_left.push((t, line)),
                        _ => return Err(FormatError::expected(file, line, 1, "steps left (at least 1)", &quoted(f))),
                    }
                }
                if timed && rec.len() != h.len() + 2 {
                    return Err(FormatError::invalid(
                        file,
                        line,
                        1,
                        format!(
                            "expected {} fields (steps left, a state name and {} values), found {}",
                            h.len() + 2,
                            h.len(),
                            rec.len()
                        ),
                    ));
                }
                if !timed && rec.len() != h.len() + 1 {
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
                rows.push(rec[first].trim().to_string());
                for i in first + 1..rec.len() {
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
    let q = QTable::from_values(n, actions.len(), values, rows, actions).map_err(|e| FormatError::table(file, e))?;
    if !timed {
        return Ok(q);
    }
    // steps_left runs H, ..., H (one layer), H-1, ..., down to 1: H layers of n / H rows.
    let Some(&(horizon, _)) = steps_left.first() else {
        return Err(FormatError::whole_file(
            ErrorKind::Invalid,
            file,
            "expected at least one row of a time-aware table",
        ));
    };
    let per = n / horizon as usize;
    if per == 0 || per * horizon as usize != n {
        return Err(FormatError::whole_file(
            ErrorKind::Invalid,
            file,
            format!("expected {horizon} layers of equal size (steps_left {horizon} down to 1), found {n} rows"),
        ));
    }
    for (i, &(t, line)) in steps_left.iter().enumerate() {
        let want = horizon - (i / per) as u32;
        if t != want {
            return Err(FormatError::invalid(
                file,
                line,
                1,
                format!("expected steps_left {want} (layers of {per} states from {horizon} down to 1), found {t}"),
            ));
        }
    }
    q.with_horizon(horizon).map_err(|e| FormatError::table(file, e))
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
