//! No parser panics: random bytes, and random mutations of valid files, for
//! every row of the format registry.

use carrot_formats::load::parse_model;
use carrot_formats::qtable_io::{
    parse_npy, parse_policy, parse_qtable_csv, parse_qtable_json, parse_qtable_npy, TableFormat,
};
use carrot_formats::registry::{detect_bytes, detect_content};
use carrot_formats::registry::{parse_bytes, ReadOptions, FORMATS};
use carrot_formats::transitions::TransitionFormat;
use proptest::prelude::*;

const COURSE: &str =
    "# personality\nstates: happy sad mad bored\nactions: smile hit\npercepts: smile cry glare snore\n\
terminal: 1 2 3\nstart: 0\ndiscount: 0.9\nmax_steps: 50\n0 0 0 0 0.8 It makes me happy when you smile\n\
0 0 2 2 0.2 Argh! Quit smiling at me!!!\n0 1 0 0 0.1 Oh, Im so happy I dont care if you hit me\n\
0 1 2 2 0.6 HEY!!! Quit hitting me\n0 1 1 1 0.3 Boo hoo, dont be hitting me\n0 10\n1 -10\n2 -5\n3 0\n";

const TOML: &str = "name = \"two\"\ndiscount = 0.9\nstates = [\"a\", \"b\"]\nactions = [\"go\"]\nterminal = [\"b\"]\n\
start = { a = 1.0 }\n[state_rewards]\nb = 1\n[[transition]]\nfrom = \"a\"\naction = \"go\"\nto = \"b\"\nprobability = 1.0\n";

const GRID: &str =
    "// grid\nactions: f b l r\nlegend: m=-5\nslip_each_side: 0.05\nhazard: reset\nmax_steps: 9\nS . m\n. X .\n# . G\n";

const CSV: &str = "state,up,down\ns1,0,-0.1\ns2,-0.271,4.58\n";
const METRICS: &str = "episode,return,length,epsilon,alpha,mean_abs_td,terminated,truncated,greedy_value\n\
0,-3.5,4,1,0.5,0.25,true,false,\n1,inf,2,0.9,0.5,0.125,1,0,0.75\n";
const METRICS_JSONL: &str = "{\"episode\":0,\"return\":\"-inf\",\"length\":4,\"epsilon\":1,\"alpha\":0.5,\"mean_abs_td\":0.25,\"terminated\":true,\"truncated\":false,\"greedy_value\":null}\n";
const CURVES: &str = "env,config,episode,n,mean,ci95\nlake,\"q, a=0.1\",0,3,1.0,0.5\nlake,b,0,1,2.0,\n";
/// Policy files of every kind (see `policy_io`), for states a, b and actions up, down.
const POLICIES: &[&str] = &[
    "state,action\na,up\nb,1\n",
    "{\"a\": \"down\", \"b\": \"up\"}",
    "state,t0,t1\na,up,down\nb,down,up\n",
    "{\"a\": [\"up\"], \"b\": [\"down\"]}",
    "state,P(up),P(down)\na,0.5,0.5\nb,0,1\n",
    "state,action,probability\na,up,0.5\nb,down,1\na,down,0.5\n",
    "{\"a\": {\"up\": 0.5, \"down\": 0.5}, \"b\": {\"1\": 1}}",
];
const JSON: &str = "{\"env\": \"x\", \"states\": [\"a\"], \"actions\": [\"x\", \"y\"], \"q\": [[1.5, \"-inf\"]]}";

fn all_parsers(text: &str) {
    for f in FORMATS {
        let _ = parse_model(text, "fuzz", f);
    }
    let _ = carrot_formats::course::parse_course_files(text, "t", text, "r");
    let _ = carrot_formats::grid::parse_grid_world(text, "fuzz");
    let _ = detect_content(text);
    let _ = parse_qtable_csv(text, "q.csv");
    let _ = parse_qtable_json(text, "q.json");
    let _ = parse_policy(text, "p.csv", TableFormat::Csv);
    let _ = parse_policy(text, "p.json", TableFormat::Json);
    let _ = parse_qtable_npy(text.as_bytes(), "q.npy");
    let limits = carrot_formats::metrics::MetricsLimits::default();
    for format in [TransitionFormat::Csv, TransitionFormat::Jsonl] {
        let _ = carrot_formats::metrics::read_metrics_from(text.as_bytes(), "m", format, &limits);
    }
}

/// States a, b and the terminal c; actions up and down.
fn policy_model() -> carrot_core::Mdp {
    use carrot_core::OutcomeSpec;
    let mut b = carrot_core::MdpBuilder::new(3, 2);
    b.outcome(0, 0, OutcomeSpec::new(1, 1.0, 0.0)).outcome(0, 1, OutcomeSpec::new(2, 1.0, 1.0));
    b.outcome(1, 0, OutcomeSpec::new(2, 1.0, 1.0)).outcome(1, 1, OutcomeSpec::new(0, 1.0, 0.0));
    b.state_names(vec!["a".into(), "b".into(), "c".into()]).action_names(vec!["up".into(), "down".into()]);
    b.terminal(2).start(vec![(0, 1.0)]);
    b.build().unwrap()
}

/// A valid file with a few bytes replaced, inserted or removed.
fn mutated(base: &'static str) -> impl Strategy<Value = String> {
    let pool: Vec<char> = " \n\t:=#.-0123456789eE[]{}\"',SGXabc\u{e9}\u{1F955}".chars().collect();
    prop::collection::vec((any::<prop::sample::Index>(), 0u8..3, prop::sample::select(pool)), 1..6).prop_map(
        move |edits| {
            let mut chars: Vec<char> = base.chars().collect();
            for (at, op, c) in edits {
                let i = at.index(chars.len() + 1);
                match op {
                    0 if i < chars.len() => chars[i] = c,
                    1 => chars.insert(i, c),
                    _ if i < chars.len() => {
                        chars.remove(i);
                    }
                    _ => {}
                }
            }
            chars.into_iter().collect()
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let text = String::from_utf8_lossy(&bytes);
        all_parsers(&text);
        let _ = parse_npy(&bytes, "x.npy");
        let mut npy = b"\x93NUMPY\x01\x00".to_vec();
        npy.extend_from_slice(&bytes);
        let _ = parse_npy(&npy, "x.npy");
    }

    #[test]
    fn mutated_course_files_never_panic(text in mutated(COURSE)) { all_parsers(&text); }

    #[test]
    fn mutated_toml_files_never_panic(text in mutated(TOML)) { all_parsers(&text); }

    #[test]
    fn mutated_policy_files_never_panic(text in (0..POLICIES.len()).prop_flat_map(|i| mutated(POLICIES[i]))) {
        let dir = tempfile::tempdir().unwrap();
        let m = policy_model();
        for name in ["p.csv", "p.json"] {
            let path = dir.path().join(name);
            std::fs::write(&path, &text).unwrap();
            let _ = carrot_formats::policy_io::read_policy_file(&m, &path);
        }
    }

    #[test]
    fn mutated_grid_files_never_panic(text in mutated(GRID)) { all_parsers(&text); }

    #[test]
    fn mutated_tables_never_panic(csv in mutated(CSV), json in mutated(JSON)) {
        all_parsers(&csv);
        all_parsers(&json);
    }

    #[test]
    fn mutated_metrics_and_curves_files_never_panic(csv in mutated(METRICS), jsonl in mutated(METRICS_JSONL), curves in mutated(CURVES)) {
        all_parsers(&csv);
        all_parsers(&jsonl);
        all_parsers(&curves);
    }

    #[test]
    fn mutated_npy_never_panics(edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6)) {
        let mut b = carrot_formats::qtable_io::npy_bytes(&carrot_formats::qtable_io::NpyArray::F64 {
            shape: vec![2, 3],
            data: vec![0.5; 6],
        })
        .unwrap();
        for (i, v) in edits {
            let i = i.index(b.len());
            b[i] = v;
        }
        let _ = parse_npy(&b, "x.npy");
        let _ = parse_qtable_npy(&b, "x.npy");
    }

    /// Every row of the registry, through the same entry point, with text and with bytes.
    #[test]
    fn every_model_format_survives_random_text(text in mutated(COURSE), bytes in prop::collection::vec(any::<u8>(), 0..120)) {
        let opts = ReadOptions { terminal: vec!["0".into()], ..ReadOptions::default() };
        for f in FORMATS {
            let _ = parse_model(&text, "fuzz", f);
            let _ = parse_model(&String::from_utf8_lossy(&bytes), "fuzz", f);
            let _ = parse_bytes(&bytes, "fuzz", f, &ReadOptions::default());
            let _ = parse_bytes(text.as_bytes(), "fuzz", f, &opts);
        }
        let _ = detect_bytes(&bytes);
    }

    /// What every writer writes, mutated, read back by every reader.
    #[test]
    fn mutated_written_files_never_panic(edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6)) {
        let model = parse_model(COURSE, "p.course", carrot_formats::registry::by_name("course").unwrap()).unwrap();
        for w in FORMATS.iter().filter(|f| f.write.is_some()) {
            let Ok(mut b) = carrot_formats::registry::to_bytes(&model, w, "m") else { continue };
            for (i, v) in &edits {
                let i = i.index(b.len());
                b[i] = *v;
            }
            for f in FORMATS {
                let _ = parse_bytes(&b, "m", f, &ReadOptions::default());
            }
        }
    }
}
