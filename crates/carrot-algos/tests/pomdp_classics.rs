//! The classic problems of Cassandra's collection (tests/data/pomdp, and
//! tiger in examples/): carrot reads each at its published size, and its
//! bounds at the start belief overlap the interval APPL's SARSOP reaches
//! on the same file (docs/pomdp.md gives both, with times).
//!
//! Every bound holds after any number of trials, so an iteration budget
//! (the same bits on every machine) keeps the larger problems quick: the
//! test is that two independent solvers' bounds on the same optimum
//! intersect, which a misread file or an unsound bound would break.

use carrot_algos::pomdp::{Budget, Hsvi, Pomdp, PomdpStop};

fn load(rel: &str) -> carrot_core::Mdp {
    let path = format!("{}/../../{rel}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    carrot_formats::cassandra::parse(&text, rel, &[]).unwrap()
}

/// (file, states, actions, percepts, SARSOP's lower and upper bound at the
/// start belief: `pomdpsol FILE --timeout 60`, APPL SARSOP at commit d914110 of
/// github.com/AdaCompNUS/sarsop, default precision 1e-3).
const CLASSICS: &[(&str, usize, usize, usize, f64, f64, u64)] = &[
    ("examples/tiger.POMDP", 2, 3, 2, 19.3711, 19.3721, 1000),
    ("tests/data/pomdp/4x3.95.POMDP", 11, 4, 6, 1.88988, 1.89085, 1000),
    ("tests/data/pomdp/cheese.95.POMDP", 11, 4, 7, 3.48525, 3.48624, 1000),
    ("tests/data/pomdp/network.POMDP", 7, 4, 2, NETWORK.0, NETWORK.1, 40),
    ("tests/data/pomdp/hallway.POMDP", 60, 5, 21, HALLWAY.0, HALLWAY.1, 4),
    ("tests/data/pomdp/hallway2.POMDP", 92, 5, 17, HALLWAY2.0, HALLWAY2.1, 2),
];

const NETWORK: (f64, f64) = (293.185, 293.347);
const HALLWAY: (f64, f64) = (0.9884, 1.21323);
const HALLWAY2: (f64, f64) = (0.351034, 0.906177);

#[test]
fn carrots_bounds_on_the_classic_problems_overlap_sarsops() {
    for &(file, s, a, o, lo, hi, trials) in CLASSICS {
        let m = load(file);
        assert_eq!((m.num_states(), m.num_actions(), m.num_percepts()), (s, a, Some(o)), "{file}");
        let p = Pomdp::new(&m, None).unwrap();
        let budget = Budget { max_iterations: Some(trials), ..Budget::default() };
        let r = Hsvi { target_gap: 1e-3, budget, tolerance: 1e-9 }.solve(&p).bounds;
        assert!(r.lower <= hi + 1e-9 && lo <= r.upper + 1e-9, "{file}: carrot {r:?}, SARSOP [{lo}, {hi}]");
        if trials >= 1000 {
            // The small ones converge: two brackets of width 1e-3 on one number.
            assert_eq!(r.stop, PomdpStop::Converged, "{file}: {r:?}");
        }
    }
}
