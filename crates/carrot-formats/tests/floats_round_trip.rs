//! Every number carrot writes reads back bit for bit, in every format that
//! carries numbers: Q-tables (CSV, JSON, npy), metrics (CSV, JSON Lines),
//! curves, and models (every writable format). The values are random bit
//! patterns, with subnormals, ±0, the extremes and the non-finite values
//! mixed in. (serde_json needs its `float_roundtrip` feature for JSON: its
//! default parser is up to 1 ulp off.)

use carrot_core::{Mdp, MdpBuilder, OutcomeSpec, QTable};
use carrot_formats::metrics::{
    metrics_row, read_metrics_file, read_metrics_from, write_curves, CurvePoint, EpisodeMetrics, MetricsFile,
    MetricsLimits,
};
use carrot_formats::qtable_io::TABLE_FILES;
use carrot_formats::registry::{parse_bytes, to_bytes, ReadOptions, FORMATS};
use carrot_formats::transitions::TransitionFormat;
use proptest::prelude::*;

/// Any f64, weighted towards the values that break float parsers.
fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => any::<u64>().prop_map(f64::from_bits),
        1 => (1u64..(1 << 52)).prop_map(f64::from_bits), // positive subnormals
        1 => (1u64..(1 << 52)).prop_map(|b| -f64::from_bits(b)),
        1 => prop::sample::select(vec![
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            f64::from_bits(1),
            0.42638364028995507,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ]),
    ]
}

/// Any finite f64 ([`any_f64`] without inf and NaN).
fn any_finite() -> impl Strategy<Value = f64> {
    any_f64().prop_map(|x| if x.is_finite() { x } else { 1.0 })
}

/// The same number: the same bits, or both NaN (a format writes every NaN as `NaN`).
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn same_all(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(&x, &y)| same(x, y))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn every_qtable_format_reads_back_every_bit(values in prop::collection::vec(any_f64(), 6)) {
        let mut q = QTable::new(3, 2, 0.0, vec!["a".into(), "b".into(), "c".into()], vec!["x".into(), "y".into()]);
        for (i, &v) in values.iter().enumerate() {
            q.set(i / 2, i % 2, v);
        }
        for f in TABLE_FILES {
            let bytes = (f.write_qtable)(&q, &serde_json::Map::new(), "q").unwrap();
            let back = (f.read_qtable)(&bytes, "q").unwrap();
            prop_assert!(same_all(back.values(), q.values()), "{}: {:?} read back as {:?}", f.extension, q.values(), back.values());
        }
    }

    #[test]
    fn metrics_rows_read_back_every_bit(
        r in any_f64(), e in any_f64(), a in any_f64(), td in any_f64(), g in any_f64()
    ) {
        let m = EpisodeMetrics {
            episode: 0, return_: r, length: 3, epsilon: e, alpha: a, mean_abs_td: td,
            terminated: true, truncated: false, greedy_value: Some(g), first_action: None,
        };
        for (format, header) in [
            (TransitionFormat::Csv, "episode,return,length,epsilon,alpha,mean_abs_td,terminated,truncated,greedy_value,first_action\n"),
            (TransitionFormat::Jsonl, ""),
        ] {
            let text = format!("{header}{}", metrics_row(&m, format));
            let back = read_metrics_from(text.as_bytes(), "m", format, &MetricsLimits::default()).unwrap();
            let MetricsFile::Run(rows) = back else { panic!("a run's metrics") };
            let b = rows[0];
            prop_assert!(
                same(b.return_, r) && same(b.epsilon, e) && same(b.alpha, a) && same(b.mean_abs_td, td)
                    && same(b.greedy_value.unwrap(), g),
                "{format:?}: {text:?} read back as {b:?}"
            );
        }
    }

    #[test]
    fn curves_read_back_every_bit(mean in any_f64(), ci in any_finite()) {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("curves.csv");
        let point = CurvePoint { env: "e".into(), config: "c".into(), episode: 1, n: 2, mean, ci95: ci.abs() };
        write_curves(&p, std::slice::from_ref(&point)).unwrap();
        let MetricsFile::Curves(back) = read_metrics_file(&p).unwrap() else { panic!("curves") };
        prop_assert!(same(back[0].mean, mean) && same(back[0].ci95, ci.abs()), "{:?}", back[0]);
    }

    #[test]
    fn every_model_format_reads_back_every_bit(
        rewards in prop::collection::vec(any_finite(), 4),
        p in (1u64..(1 << 52)).prop_map(|m| f64::from_bits(0x3fe0_0000_0000_0000 | m) - 0.5),
        discount in (0u64..=(1 << 52)).prop_map(|m| f64::from_bits(0x3ff0_0000_0000_0000 | m) - 1.0),
    ) {
        // two states, two actions: pair (0, 0) splits p / 1 - p
        let mut b = MdpBuilder::new(2, 2);
        b.outcome(0, 0, OutcomeSpec::new(0, p, rewards[0])).outcome(0, 0, OutcomeSpec::new(1, 1.0 - p, rewards[0]));
        b.outcome(0, 1, OutcomeSpec::new(1, 1.0, rewards[1]));
        b.outcome(1, 0, OutcomeSpec::new(0, 1.0, rewards[2]));
        b.outcome(1, 1, OutcomeSpec::new(1, 1.0, rewards[3]));
        b.discount(discount).start(vec![(0, 1.0)]);
        let Ok(m) = b.build() else { return Ok(()) };
        for f in FORMATS.iter().filter(|f| f.write.is_some()) {
            let Ok(bytes) = to_bytes(&m, f, "m") else { continue }; // a format may refuse what it cannot say
            let back: Mdp = parse_bytes(&bytes, "m", f, &ReadOptions::default()).unwrap();
            prop_assert!(same_all(back.probabilities(), m.probabilities()), "{}: {:?} vs {:?}", f.name, back.probabilities(), m.probabilities());
            prop_assert!(same_all(back.expected_rewards(), m.expected_rewards()), "{}: {:?} vs {:?}", f.name, back.expected_rewards(), m.expected_rewards());
            if f.expresses.discount {
                prop_assert!(same(back.discount(), m.discount()), "{}: {} vs {}", f.name, back.discount(), m.discount());
            }
        }
    }
}
