use super::*;

#[test]
fn beliefs_are_sparse_and_checked() {
    let b = Belief::from_dense(&[0.25, 0.0, 0.75]).unwrap();
    assert_eq!(b.states(), &[0, 2]);
    assert_eq!(b.dense(3), vec![0.25, 0.0, 0.75]);
    assert!((b.dot(&[4.0, 100.0, 0.0]) - 1.0).abs() < 1e-15);
    let c = Belief::from_dense(&[0.0, 1.0, 0.0]).unwrap();
    assert!((b.l1(&c) - 2.0).abs() < 1e-15);
    assert!(Belief::from_dense(&[0.5, 0.6]).is_err());
    assert!(Belief::from_dense(&[-0.5, 1.5]).is_err());
}

#[test]
fn pruning_drops_dominated_and_duplicate_vectors_and_keeps_order() {
    let mut set = AlphaSet::new(2);
    set.push(0, &[1.0, 0.0]);
    set.push(1, &[0.0, 1.0]);
    set.push(2, &[0.5, -1.0]); // dominated by the first
    set.push(0, &[1.0, 0.0]); // a duplicate of the first
    set.prune_dominated();
    assert_eq!(set.len(), 2);
    assert_eq!(set.actions(), &[0, 1]);
    let b = Belief::from_dense(&[0.3, 0.7]).unwrap();
    assert_eq!(set.value(&b), (0.7, 1));
}
