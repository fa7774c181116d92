//! Planners on Gymnasium's environments: undiscounted, episodic, stochastic.

use carrot_algos::planners::{ModifiedPolicyIteration, PolicyIteration, Sweep, ValueIteration};

#[test]
fn policy_iteration_solves_slippery_cliff_walking_from_an_improper_start() {
    // γ = 1, and the default start policy (best immediate reward) walks into
    // walls forever: its values are -inf and every action of a slippery world
    // risks that region, so no single improvement step can rescue it.
    let m = carrot_envs::gym::make("CliffWalkingSlippery-v1").unwrap().unwrap();
    assert_eq!(m.discount(), 1.0);
    let pi = PolicyIteration::default().solve(&m, &mut ()).unwrap();
    let vi = ValueIteration { tolerance: 1e-10, ..Default::default() }.solve(&m, &mut ()).unwrap();
    let gs = ValueIteration { tolerance: 1e-10, sweep: Sweep::GaussSeidel, ..Default::default() }
        .solve(&m, &mut ())
        .unwrap();
    let mpi = ModifiedPolicyIteration { tolerance: 1e-10, ..Default::default() }.solve(&m, &mut ()).unwrap();
    let start = pi.values[36];
    assert!((start - -64.709).abs() < 1e-3, "{start}");
    for (name, v) in [("vi", &vi.values), ("gs", &gs.values), ("mpi", &mpi.values)] {
        assert!((v[36] - start).abs() < 1e-5, "{name}: {} vs {start}", v[36]);
    }
}
