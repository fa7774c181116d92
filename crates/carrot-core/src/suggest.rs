//! "Did you mean": the closest known name to a mistyped one.

/// The edit distance between `a` and `b`, ignoring case.
fn distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.to_lowercase().chars().collect();
    let b: Vec<char> = b.to_lowercase().chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// The known name closest to `given`, if it is close enough to be a typo
/// (at most a third of its length away, or equal ignoring case and `-`/`_`).
pub fn did_you_mean<'a>(given: &str, known: &[&'a str]) -> Option<&'a str> {
    let squash = |s: &str| s.to_lowercase().replace(['-', '_'], "");
    if let Some(k) = known.iter().find(|k| squash(k) == squash(given)) {
        return Some(k);
    }
    let limit = (given.chars().count() / 3).max(1);
    known.iter().map(|k| (distance(given, k), *k)).filter(|&(d, _)| d <= limit).min_by_key(|&(d, _)| d).map(|(_, k)| k)
}

#[cfg(test)]
mod tests {
    use super::did_you_mean;

    #[test]
    fn a_misspelt_name_gets_the_closest_known_one() {
        let known = ["FrozenLake-v1", "FrozenLake8x8-v1", "delivery-grid", "sarsa", "expected-sarsa"];
        assert_eq!(did_you_mean("frozenlake-v1", &known), Some("FrozenLake-v1"));
        assert_eq!(did_you_mean("delivery_grid", &known), Some("delivery-grid"));
        assert_eq!(did_you_mean("sarssa", &known), Some("sarsa"));
        assert_eq!(did_you_mean("cartpole", &known), None);
    }
}
