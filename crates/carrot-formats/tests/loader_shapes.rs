//! Past the parsers: well-formed files of any declared shape or size load
//! as a table or fail with an error, never a panic, an abort or an
//! allocation past the caps (`carrot_core::qtable::MAX_CELLS`).

use carrot_core::TableError;
use carrot_formats::qtable_io::{npy_header, parse_qtable_csv, parse_qtable_json, parse_qtable_npy};
use carrot_formats::transitions::{parse_csv, parse_jsonl};
use carrot_formats::ErrorKind;
use proptest::prelude::*;

/// A well-formed `.npy` file: a header of `shape` and `bytes` of data.
fn npy(shape: &[usize], bytes: usize) -> Vec<u8> {
    let mut v = npy_header("<f8", shape);
    v.resize(v.len() + bytes, 0);
    v
}

fn table_error(e: &carrot_formats::FormatError) -> Option<&TableError> {
    match &e.kind {
        ErrorKind::Table(t) => Some(t.as_ref()),
        _ => None,
    }
}

#[test]
fn npy_tables_without_actions_are_refused() {
    let e = parse_qtable_npy(&npy(&[5, 0], 0), "q.npy").unwrap_err();
    assert_eq!(table_error(&e), Some(&TableError::NoActions { rows: 5 }));
    assert_eq!(e.to_string(), "q.npy: a Q-table needs at least one action, found 5 states x 0 actions");
}

#[test]
fn npy_shaped_zero_by_u64_max_is_refused_without_overflow() {
    let e = parse_qtable_npy(&npy(&[0, usize::MAX], 0), "q.npy").unwrap_err();
    assert!(matches!(table_error(&e), Some(TableError::TooLarge { rows: 0, .. })), "{e}");
    assert!(e.to_string().contains("raise it with CARROT_MAX_TABLE_CELLS=N"), "{e}");
}

#[test]
fn npy_of_128_bytes_shaped_a_billion_by_zero_is_refused_without_allocating() {
    let f = npy(&[1_000_000_000, 0], 0);
    assert_eq!(f.len(), 128);
    let e = parse_qtable_npy(&f, "q.npy").unwrap_err();
    assert_eq!(table_error(&e), Some(&TableError::NoActions { rows: 1_000_000_000 }));
}

#[test]
fn json_tables_with_no_actions_are_refused() {
    let e = parse_qtable_json("{\"states\": [\"a\", \"b\"], \"actions\": [], \"q\": [[], []]}", "q.json").unwrap_err();
    assert_eq!(table_error(&e), Some(&TableError::NoActions { rows: 2 }));
}

#[test]
fn logs_with_huge_state_indices_parse_and_leave_the_cap_to_the_learner() {
    // The log itself is small; the table it implies is checked where it is sized.
    let text = "episode,t,state,action,reward,next_state,percept,terminated,truncated,text\n\
                0,0,2000000000,0,1,0,,true,false,\n";
    let rows = parse_csv("log.csv", text).unwrap();
    assert_eq!(rows[0].state, 2_000_000_000);
    assert!(matches!(carrot_core::qtable::check_shape(rows[0].state + 1, 1), Err(TableError::TooLarge { .. })));
}

fn dim() -> impl Strategy<Value = usize> {
    prop_oneof![0usize..5, Just(usize::MAX), Just(1usize << 32), any::<usize>(), Just(1_000_000_000usize)]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Any shape with any amount of data: a table of that shape or an error.
    #[test]
    fn npy_of_any_shape_and_size_loads_or_fails(shape in prop::collection::vec(dim(), 0..4), bytes in 0usize..200) {
        let f = npy(&shape, bytes);
        if let Ok(q) = parse_qtable_npy(&f, "q.npy") {
            prop_assert_eq!(q.values().len() * 8, bytes);
            prop_assert!(q.actions() > 0);
        }
    }

    /// CSV and JSON tables of any small shape, with rows of any length.
    #[test]
    fn csv_and_json_of_any_shape_load_or_fail(states in 0usize..6, actions in 0usize..6, lens in prop::collection::vec(0usize..7, 0..6)) {
        let names: Vec<String> = (0..actions).map(|a| format!("a{a}")).collect();
        let mut csv = format!("state{}\n", names.iter().map(|n| format!(",{n}")).collect::<String>());
        let mut rows = Vec::new();
        for s in 0..states {
            let n = lens.get(s).copied().unwrap_or(actions);
            csv.push_str(&format!("s{s}{}\n", ",1".repeat(n)));
            rows.push(format!("[{}]", vec!["1"; n].join(",")));
        }
        let json = format!(
            "{{\"states\": [{}], \"actions\": [{}], \"q\": [{}]}}",
            (0..states).map(|s| format!("\"s{s}\"")).collect::<Vec<_>>().join(","),
            names.iter().map(|n| format!("\"{n}\"")).collect::<Vec<_>>().join(","),
            rows.join(","),
        );
        for q in [parse_qtable_csv(&csv, "q.csv"), parse_qtable_json(&json, "q.json")].into_iter().flatten() {
            prop_assert_eq!(q.values().len(), states * actions);
            prop_assert!(q.actions() > 0);
        }
    }

    /// Model archives declaring any shape, with arrays of any small length.
    #[test]
    fn npz_models_of_any_shape_load_or_fail(ns in dim(), na in dim(), lens in prop::collection::vec(0usize..6, 6),
                                            next in prop::collection::vec(any::<u32>(), 0..6)) {
        use carrot_formats::qtable_io::{npz_bytes, NpyArray};
        // a shape whose data fits a test: as drawn, or with one dimension 0
        let (ns, na) = if ns.checked_mul(na).is_some_and(|n| n <= 64) { (ns, na) } else if ns % 2 == 0 { (ns, 0) } else { (0, na) };
        let f64s = |n: usize| NpyArray::F64 { shape: vec![n], data: vec![0.5; n] };
        let members = vec![
            ("offsets", NpyArray::I64 { shape: vec![lens[0]], data: (0..lens[0] as i64).collect() }),
            ("next", NpyArray::U32 { shape: vec![next.len()], data: next.clone() }),
            ("prob", f64s(lens[1])),
            ("terminates", NpyArray::Bool { shape: vec![lens[2]], data: vec![false; lens[2]] }),
            ("reward", NpyArray::F64 { shape: vec![ns, na], data: vec![0.0; ns * na] }),
            ("terminal", NpyArray::Bool { shape: vec![lens[3]], data: vec![false; lens[3]] }),
            ("start", f64s(lens[4])),
            ("discount", NpyArray::F64 { shape: vec![], data: vec![0.9] }),
        ];
        let bytes = npz_bytes(&members).unwrap();
        let npz = carrot_formats::registry::by_name("npz").unwrap();
        if let Ok(m) = carrot_formats::registry::parse_bytes(&bytes, "m.npz", npz, &Default::default()) {
            prop_assert_eq!((m.num_states(), m.num_actions()), (ns, na));
        }
    }

    /// Every row of the table registry: what it writes reads back, and any edit of it reads or fails.
    #[test]
    fn every_table_format_round_trips_and_survives_edits(rows in 0usize..5, actions in 1usize..5,
                                                        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..4)) {
        let q = carrot_core::QTable::try_new(rows, actions, 0.25, vec![], vec![]).unwrap();
        for f in carrot_formats::qtable_io::TABLE_FILES {
            let mut b = (f.write_qtable)(&q, &Default::default(), "q").unwrap();
            let back = (f.read_qtable)(&b, "q").unwrap();
            prop_assert_eq!(back.values(), q.values());
            for (i, v) in &edits {
                let i = i.index(b.len());
                b[i] = *v;
            }
            if let Ok(t) = (f.read_qtable)(&b, "q") {
                prop_assert!(t.actions() > 0);
            }
        }
    }

    /// gym-json files declaring any counts against short tables.
    #[test]
    fn gym_json_of_any_declared_size_loads_or_fails(ns in any::<u64>(), na in any::<u64>(), rows in 0usize..3) {
        let p = vec!["[[[1.0, 0, 0.0, false]]]"; rows].join(",");
        let initial = vec!["1.0"; rows].join(",");
        let text = format!("{{\"states\": {ns}, \"actions\": {na}, \"P\": [{p}], \"initial\": [{initial}]}}");
        if let Ok(m) = carrot_formats::gym_json::parse(&text, "g.json") {
            prop_assert_eq!(m.num_states() as u64, ns);
        }
    }

    /// Logs with any indices parse (they are checked where they size a table).
    #[test]
    fn logs_with_any_indices_parse_or_fail(state in any::<u64>(), action in any::<u64>(), next in any::<u64>()) {
        let csv = format!("episode,t,state,action,reward,next_state,percept,terminated,truncated,text\n\
                           0,0,{state},{action},0,{next},,false,false,\n");
        let jsonl = format!("{{\"episode\":0,\"t\":0,\"state\":{state},\"action\":{action},\"reward\":0,\
                             \"next_state\":{next},\"terminated\":false,\"truncated\":false}}\n");
        for rows in [parse_csv("l.csv", &csv), parse_jsonl("l.jsonl", &jsonl)].into_iter().flatten() {
            let t = &rows[0];
            let shape = carrot_core::qtable::check_shape(t.state.max(t.next_state).saturating_add(1), t.action.saturating_add(1));
            if let Ok(cells) = shape {
                prop_assert!(cells <= carrot_core::qtable::MAX_CELLS);
            }
        }
    }
}

proptest! {
    // each case may name a million states: fewer cases
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Cassandra files declaring any counts, with the expansions that cost the most, under small caps:
    /// a model within them, or an error, and never more outcomes than the cap.
    #[test]
    fn cassandra_files_of_any_declared_size_build_within_the_caps(
        ns in prop_oneof![1usize..40, 1usize..1_000_000], na in prop_oneof![1usize..4, 1usize..1_000_000],
        no in prop::option::of(1usize..50), body in prop::sample::select(vec![
            "T: * uniform\n", "T: * identity\n", "T: * : * : 0 1\n", "T: * : * uniform\nO: * uniform\n",
            "T: * : 0 reset\nT: * : * : * 0.5\n", "", "T: 0 : 0 : 0 1\nR: * : * : * : * 1\n",
        ])) {
        use carrot_formats::limits::Limits;
        let obs = no.map_or(String::new(), |k| format!("observations: {k}\n"));
        let text = format!("states: {ns}\nactions: {na}\n{obs}{body}");
        let limits = Limits { outcomes: 20_000, entry_updates: 200_000, ..Limits::default() };
        if let Ok(m) = carrot_formats::cassandra::parse_with(&text, "c.pomdp", &[], &limits) {
            prop_assert!(m.num_transitions() <= 20_000);
        }
    }
}
