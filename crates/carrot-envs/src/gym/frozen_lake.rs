//! FrozenLake, exactly as Gymnasium 1.4's `FrozenLakeEnv` builds `P`.
//!
//! The agent walks on a frozen lake from `S` to `G`; `H` cells are holes.
//! States are the cells, `row * ncol + col`; actions are 0 left, 1 down,
//! 2 right, 3 up. Entering `G` or `H` terminates the episode; `G` and `H`
//! are terminal states, and each of their actions keeps Gymnasium's single
//! outcome `(1.0, s, 0, terminated)`, so that the exported model is
//! Gymnasium's `P` outcome for outcome.
//!
//! When the lake is slippery, an action `a` has three outcomes, in the order
//! `(a - 1) % 4, a, (a + 1) % 4`, with probabilities `fail, success, fail`
//! where `fail = (1 - success_rate) / 2` (computed in that order, as
//! Gymnasium does, so the floats agree to the bit). Duplicates (two moves
//! into the same wall) are kept as separate outcomes.
//!
//! Rewards follow `reward_schedule = (goal, hole, frozen)`: the reward of a
//! move is the schedule's entry for the cell entered (`S` counts as frozen).

use carrot_core::{Direction, GridLayout, Mdp, MdpBuilder, OutcomeSpec};

use super::GymError;
use crate::error::EnvsError;
use crate::options::Options;

/// Gymnasium's `MAPS["4x4"]`.
pub const MAP_4X4: [&str; 4] = ["SFFF", "FHFH", "FFFH", "HFFG"];

/// Gymnasium's `MAPS["8x8"]`.
pub const MAP_8X8: [&str; 8] =
    ["SFFFFFFF", "FFFFFFFF", "FFFHFFFF", "FFFFFHFF", "FFFHFFFF", "FHHFFFHF", "FHFFHFHF", "FFFHFFFG"];

/// Action names, in Gymnasium's numbering.
pub const ACTIONS: [&str; 4] = ["left", "down", "right", "up"];

/// Which lake to walk on.
#[derive(Debug, Clone, PartialEq)]
pub enum FrozenLakeMap {
    /// `map_name="4x4"` (the default).
    Named4x4,
    /// `map_name="8x8"`.
    Named8x8,
    /// `desc=[...]`: rows of `S`, `F`, `H`, `G`, all of one length.
    Custom(Vec<String>),
    /// `desc=generate_random_map(size, p, seed)`: see [`random_map`].
    Random {
        /// Side of the square grid (at least 2).
        size: usize,
        /// Probability that a cell is frozen.
        p: f64,
        /// numpy seed of the generator.
        seed: u64,
    },
}

/// The arguments of Gymnasium's `FrozenLakeEnv`, plus the time limit.
///
/// `Default` is `gym.make("FrozenLake-v1")`: the 4x4 map, slippery with
/// success rate 1/3, rewards `(1, 0, 0)`, 100 steps.
#[derive(Debug, Clone, PartialEq)]
pub struct FrozenLakeOptions {
    /// The map.
    pub map: FrozenLakeMap,
    /// `is_slippery`.
    pub is_slippery: bool,
    /// `success_rate`: the probability of moving as intended when slippery.
    pub success_rate: f64,
    /// `reward_schedule`: rewards for entering a goal, a hole, a frozen cell.
    pub reward_schedule: [f64; 3],
    /// The time limit (Gymnasium's `max_episode_steps`).
    pub max_steps: Option<u32>,
}

impl Default for FrozenLakeOptions {
    fn default() -> Self {
        FrozenLakeOptions {
            map: FrozenLakeMap::Named4x4,
            is_slippery: true,
            success_rate: 1.0 / 3.0,
            reward_schedule: [1.0, 0.0, 0.0],
            max_steps: Some(100),
        }
    }
}

const KEYS: [&str; 8] = ["map", "slippery", "success_rate", "reward_schedule", "size", "p", "seed", "max_steps"];

/// The option keys [`FrozenLakeOptions::parse`] accepts.
pub const OPTION_KEYS: &[(&str, &str)] = &[
    ("map", "4x4 | 8x8 | random | rows separated by '/', e.g. SFFF/FHFH/FFFH/HFFG (default 4x4)"),
    ("slippery", "true | false (alias is_slippery; default true)"),
    ("success_rate", "probability of moving as intended when slippery (default 1/3)"),
    ("reward_schedule", "goal/hole/frozen rewards, e.g. 1/-1/0 (default 1/0/0)"),
    ("size", "side of a random map (default 8)"),
    ("p", "probability that a cell of a random map is frozen (default 0.8)"),
    ("seed", "numpy seed of a random map (default 0)"),
    ("max_steps", "time limit, or none (default 200 for map=8x8, else 100)"),
];

impl FrozenLakeOptions {
    /// The options of `FrozenLake8x8-v1`.
    pub fn map_8x8() -> Self {
        FrozenLakeOptions { map: FrozenLakeMap::Named8x8, max_steps: Some(200), ..Default::default() }
    }

    /// Read parsed options on top of `base` (`map=8x8,slippery=false,success_rate=0.5`).
    /// See [`OPTION_KEYS`].
    pub fn from_options(base: FrozenLakeOptions, mut o: Options) -> Result<Self, EnvsError> {
        let aliases =
            [("map_name", "map"), ("desc", "map"), ("is_slippery", "slippery"), ("rewards", "reward_schedule")];
        o.check_keys_with_aliases(&KEYS, &aliases)?;
        let gym = |error| EnvsError::Gym { env: o.env().to_string(), error };
        let mut f = base;
        let mut random = matches!(f.map, FrozenLakeMap::Random { .. });
        match o.get("map") {
            None => {}
            Some("4x4") => f.map = FrozenLakeMap::Named4x4,
            Some("8x8") => f.map = FrozenLakeMap::Named8x8,
            Some("random") => random = true,
            Some(rows) => {
                let rows: Vec<String> = rows.split('/').map(str::to_string).collect();
                check_map(&rows).map_err(gym)?;
                f.map = FrozenLakeMap::Custom(rows);
            }
        }
        f.is_slippery = o.bool_or("slippery", f.is_slippery)?;
        f.success_rate = o.f64_or("success_rate", f.success_rate)?;
        if let Some(value) = o.get("reward_schedule") {
            let parts: Vec<&str> = value.split('/').collect();
            if parts.len() != 3 {
                return Err(o.bad("reward_schedule", value, "three rewards goal/hole/frozen, e.g. 1/-1/0"));
            }
            for (slot, part) in f.reward_schedule.iter_mut().zip(parts) {
                *slot = crate::options::number(part.trim()).filter(|x| x.is_finite()).ok_or_else(|| {
                    o.bad("reward_schedule", value, "three finite rewards goal/hole/frozen, e.g. 1/-1/0")
                })?;
            }
        }
        let size = o.usize_or("size", 8)?;
        let p = o.f64_or("p", 0.8)?;
        let seed = o.u64_or("seed", 0)?;
        let random_keys = ["size", "p", "seed"].iter().any(|k| o.get(k).is_some());
        if random {
            f.map = FrozenLakeMap::Random { size, p, seed };
        } else if random_keys {
            return Err(o.bad("map", "(not random)", "map=random when size, p or seed is given"));
        }
        f.max_steps = match o.get("max_steps") {
            Some(_) => o.steps_or("max_steps", None)?,
            None if f.map == FrozenLakeMap::Named8x8 => Some(200),
            None => f.max_steps,
        };
        Ok(f)
    }

    /// Parse carrot-style options, `key=value` separated by commas, on top of
    /// `base` (`map=8x8,slippery=false,success_rate=0.5`). See [`OPTION_KEYS`].
    pub fn parse_onto(base: FrozenLakeOptions, text: &str) -> Result<Self, EnvsError> {
        Self::from_options(base, Options::parse("frozen-lake", text)?)
    }

    /// Parse carrot-style options on top of the defaults.
    pub fn parse(text: &str) -> Result<Self, EnvsError> {
        Self::parse_onto(Self::default(), text)
    }

    /// The rows of the map these options describe (generating a random one if asked).
    pub fn rows(&self) -> Result<Vec<String>, GymError> {
        match &self.map {
            FrozenLakeMap::Named4x4 => Ok(MAP_4X4.iter().map(|s| s.to_string()).collect()),
            FrozenLakeMap::Named8x8 => Ok(MAP_8X8.iter().map(|s| s.to_string()).collect()),
            FrozenLakeMap::Custom(rows) => {
                check_map(rows)?;
                Ok(rows.clone())
            }
            FrozenLakeMap::Random { size, p, seed } => random_map(*size, *p, *seed),
        }
    }
}

fn check_map(rows: &[String]) -> Result<(), GymError> {
    let bad = |why: String| Err(GymError::BadMap(why));
    if rows.is_empty() || rows[0].is_empty() {
        return bad("the map is empty".into());
    }
    let cols = rows[0].chars().count();
    for (r, row) in rows.iter().enumerate() {
        if row.chars().count() != cols {
            return bad(format!("row {r} ({row:?}) has {} cells, row 0 has {cols}", row.chars().count()));
        }
        if let Some((c, ch)) = row.chars().enumerate().find(|(_, ch)| !"SFHG".contains(*ch)) {
            return bad(format!("row {r}, column {c}: expected one of S F H G, found {ch:?}"));
        }
    }
    if !rows.iter().any(|r| r.contains('S')) {
        return bad("the map has no start cell S".into());
    }
    if rows.len().checked_mul(cols).is_none_or(|n| n > carrot_core::MAX_STATES) {
        return bad(format!("a {}x{cols} map is too large", rows.len()));
    }
    Ok(())
}

/// Gymnasium's `generate_random_map(size, p, seed)`, draw for draw.
///
/// Gymnasium seeds `Generator(PCG64(SeedSequence(seed)))` and repeats
/// `np_random.choice(["F", "H"], (size, size), p=[p, 1 - p])` until the map
/// has a path from `S` (top left) to `G` (bottom right). `choice` draws one
/// uniform `u` per cell in row-major order and picks `F` when
/// `u < p / (p + (1 - p))`. This function does the same with
/// [`carrot_core::rng::numpy_seeded`], so the same seed gives the same map.
///
/// Two differences, both where Gymnasium would loop forever: `size` must be
/// at least 2, and after 100 000 invalid maps this gives up with an error.
/// `p` above 1 is taken as 1, as in Gymnasium; `p` below 0 is an error.
pub fn random_map(size: usize, p: f64, seed: u64) -> Result<Vec<String>, GymError> {
    use rand::Rng;
    if !(2..=4096).contains(&size) {
        return Err(GymError::BadValue {
            key: "size".into(),
            value: size.to_string(),
            expected: "a map side from 2 to 4096".into(),
        });
    }
    if p.is_nan() || p < 0.0 || p.is_infinite() {
        return Err(GymError::BadValue {
            key: "p".into(),
            value: p.to_string(),
            expected: "a probability in [0, 1]".into(),
        });
    }
    let p = p.min(1.0);
    let cdf0 = p / (p + (1.0 - p));
    let mut rng = carrot_core::rng::numpy_seeded(seed);
    let mut board = vec![b'F'; size * size];
    for _ in 0..100_000 {
        for cell in board.iter_mut() {
            let u: f64 = rng.random();
            *cell = if u < cdf0 { b'F' } else { b'H' };
        }
        board[0] = b'S';
        board[size * size - 1] = b'G';
        if has_path(&board, size) {
            return Ok(board.chunks(size).map(|r| String::from_utf8_lossy(r).into_owned()).collect());
        }
    }
    Err(GymError::BadMap(format!("no valid {size}x{size} map with p={p} found in 100000 tries")))
}

/// Gymnasium's `is_valid`: is `G` reachable from (0, 0) through non-holes?
fn has_path(board: &[u8], size: usize) -> bool {
    let mut seen = vec![false; board.len()];
    let mut stack = vec![0usize];
    while let Some(i) = stack.pop() {
        if std::mem::replace(&mut seen[i], true) {
            continue;
        }
        let (r, c) = (i / size, i % size);
        let mut neighbours = [None; 4];
        if r + 1 < size {
            neighbours[0] = Some(i + size);
        }
        if c + 1 < size {
            neighbours[1] = Some(i + 1);
        }
        if r > 0 {
            neighbours[2] = Some(i - size);
        }
        if c > 0 {
            neighbours[3] = Some(i - 1);
        }
        for n in neighbours.into_iter().flatten() {
            if board[n] == b'G' {
                return true;
            }
            if board[n] != b'H' {
                stack.push(n);
            }
        }
    }
    false
}

/// Build FrozenLake as Gymnasium does (see the module docs).
pub fn frozen_lake(opts: &FrozenLakeOptions) -> Result<Mdp, GymError> {
    if !(0.0..=1.0).contains(&opts.success_rate) {
        return Err(GymError::BadValue {
            key: "success_rate".into(),
            value: opts.success_rate.to_string(),
            expected: "a probability in [0, 1]".into(),
        });
    }
    if let Some(r) = opts.reward_schedule.iter().find(|r| !r.is_finite()) {
        return Err(GymError::BadValue {
            key: "reward_schedule".into(),
            value: r.to_string(),
            expected: "finite rewards".into(),
        });
    }
    let rows = opts.rows()?;
    let desc: Vec<Vec<u8>> = rows.iter().map(|r| r.as_bytes().to_vec()).collect();
    let (nrow, ncol) = (desc.len(), desc[0].len());
    let ns = nrow * ncol;
    let success = opts.success_rate;
    let fail = (1.0 - success) / 2.0;
    let to_s = |r: usize, c: usize| r * ncol + c;
    let inc = |r: usize, c: usize, a: usize| match a {
        0 => (r, c.saturating_sub(1)),
        1 => ((r + 1).min(nrow - 1), c),
        2 => (r, (c + 1).min(ncol - 1)),
        _ => (r.saturating_sub(1), c),
    };
    let [goal, hole, frozen] = opts.reward_schedule;
    let entered = |r: usize, c: usize, a: usize| {
        let (nr, nc) = inc(r, c, a);
        let letter = desc[nr][nc];
        let reward = match letter {
            b'G' => goal,
            b'H' => hole,
            _ => frozen,
        };
        OutcomeSpec::new(to_s(nr, nc), 0.0, reward).terminates(letter == b'G' || letter == b'H')
    };
    let mut b = MdpBuilder::new(ns, 4);
    let name = match &opts.map {
        FrozenLakeMap::Named8x8 => "FrozenLake8x8".to_string(),
        _ => "FrozenLake".to_string(),
    };
    b.name(name);
    for (r, row) in desc.iter().enumerate() {
        for (c, &letter) in row.iter().enumerate() {
            let s = to_s(r, c);
            for a in 0..4 {
                if letter == b'G' || letter == b'H' {
                    b.outcome(s, a, OutcomeSpec::new(s, 1.0, 0.0).terminates(true));
                } else if opts.is_slippery {
                    for d in [(a + 3) % 4, a, (a + 1) % 4] {
                        let mut o = entered(r, c, d);
                        o.prob = if d == a { success } else { fail };
                        b.outcome(s, a, o);
                    }
                } else {
                    let mut o = entered(r, c, a);
                    o.prob = 1.0;
                    b.outcome(s, a, o);
                }
            }
            if letter == b'G' || letter == b'H' {
                b.terminal(s);
            }
        }
    }
    let starts = desc.iter().flatten().filter(|&&l| l == b'S').count() as f64;
    let start: Vec<(usize, f64)> =
        desc.iter().flatten().enumerate().filter(|(_, &l)| l == b'S').map(|(s, _)| (s, 1.0 / starts)).collect();
    b.start(start);
    b.state_names((0..ns).map(|s| format!("r{}c{}", s / ncol, s % ncol)).collect());
    b.action_names(ACTIONS.iter().map(|s| s.to_string()).collect());
    b.discount(1.0);
    b.max_steps(opts.max_steps);
    b.layout(GridLayout {
        rows: nrow,
        cols: ncol,
        cells: desc.iter().flatten().map(|&l| l as char).collect(),
        cell_state: (0..ns).map(|s| Some(s as u32)).collect(),
        action_dirs: vec![Some(Direction::Left), Some(Direction::Down), Some(Direction::Right), Some(Direction::Up)],
    });
    Ok(b.build()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_by_four_slippery_matches_gymnasium_shape() {
        let m = frozen_lake(&FrozenLakeOptions::default()).unwrap();
        assert_eq!((m.num_states(), m.num_actions()), (16, 4));
        assert_eq!(m.action_names(), ["left", "down", "right", "up"]);
        assert_eq!((m.discount(), m.max_steps()), (1.0, Some(100)));
        assert_eq!(m.start(), &[(0, 1.0)]);
        // P[0][0] = [(1/3, 0, 0, False), (1/3, 0, 0, False), (1/3, 4, 0, False)]: up, left clamp; down.
        let o: Vec<_> = m.outcomes(0, 0).map(|o| (o.prob, o.next, o.reward, o.terminated)).collect();
        let third = 1.0 / 3.0;
        let fail = (1.0 - third) / 2.0;
        assert_eq!(o, [(fail, 0, 0.0, false), (third, 0, 0.0, false), (fail, 4, 0.0, false)]);
        // 14 right: down -> 14 (edge), right -> 15 (goal, +1), up -> 10.
        let o: Vec<_> = m.outcomes(14, 2).map(|o| (o.next, o.reward, o.terminated)).collect();
        assert_eq!(o, [(14, 0.0, false), (15, 1.0, true), (10, 0.0, false)]);
        for s in 0..16 {
            for a in 0..4 {
                let n = m.outcomes(s, a).count();
                let absorbing = [5, 7, 11, 12, 15].contains(&s);
                assert_eq!(n, if absorbing { 1 } else { 3 }, "({s}, {a})");
                assert_eq!(m.is_terminal(s), absorbing);
            }
        }
        let hole: Vec<_> = m.outcomes(5, 3).map(|o| (o.prob, o.next, o.reward, o.terminated)).collect();
        assert_eq!(hole, [(1.0, 5, 0.0, true)]);
        let layout = m.layout().unwrap();
        assert_eq!((layout.rows, layout.cols, layout.cells[5]), (4, 4, 'H'));
    }

    #[test]
    fn not_slippery_and_reward_schedule() {
        let o = FrozenLakeOptions::parse("map=8x8,slippery=false,reward_schedule=5/-1/-0.5").unwrap();
        assert_eq!(o.max_steps, Some(200));
        let m = frozen_lake(&o).unwrap();
        assert_eq!(m.num_states(), 64);
        let step: Vec<_> = m.outcomes(0, 2).map(|o| (o.prob, o.next, o.reward)).collect();
        assert_eq!(step, [(1.0, 1, -0.5)]);
        // 8x8: (2, 3) is a hole; from (1, 3) down.
        let step: Vec<_> = m.outcomes(11, 1).map(|o| (o.next, o.reward, o.terminated)).collect();
        assert_eq!(step, [(19, -1.0, true)]);
        let step: Vec<_> = m.outcomes(55, 1).map(|o| (o.next, o.reward, o.terminated)).collect();
        assert_eq!(step, [(63, 5.0, true)]);
    }

    #[test]
    fn success_rate_probabilities() {
        let m = frozen_lake(&FrozenLakeOptions::parse("success_rate=0.5").unwrap()).unwrap();
        let p: Vec<f64> = m.outcomes(0, 1).map(|o| o.prob).collect();
        assert_eq!(p, [0.25, 0.5, 0.25]);
    }

    #[test]
    fn custom_map_with_two_starts() {
        let m = frozen_lake(&FrozenLakeOptions::parse("map=SFS/FHF/FFG").unwrap()).unwrap();
        assert_eq!(m.start(), &[(0, 0.5), (2, 0.5)]);
        assert_eq!(m.layout().unwrap().cols, 3);
    }

    #[test]
    fn random_map_matches_gymnasium() {
        // gymnasium 1.4.0, numpy 2.4.6:
        //   generate_random_map(size=5, p=0.8, seed=3)
        assert_eq!(random_map(5, 0.8, 3).unwrap(), ["SFHFF", "FFFFF", "FFFFF", "HFFFF", "FHFFG"]);
        //   generate_random_map(size=4, p=0.5, seed=0)
        assert_eq!(random_map(4, 0.5, 0).unwrap(), ["SFHF", "HFFH", "FFHF", "HFFG"]);
        //   generate_random_map(size=8, p=0.8, seed=0)
        let eight = ["SFFFHHFF", "FHHFHFFF", "HFFFFFFF", "FFHHFFFF", "FFFFFHHF", "FFFFFHFF", "FHFFHFFF", "FFFFFFFG"];
        assert_eq!(random_map(8, 0.8, 0).unwrap(), eight);
        assert!(random_map(1, 0.8, 0).is_err());
        assert!(random_map(2, 0.0, 0).is_err());
    }

    #[test]
    fn bad_options_are_explained() {
        let e = FrozenLakeOptions::parse("slipery=true").unwrap_err().to_string();
        assert!(e.contains("frozen-lake: unknown option `slipery` (did you mean `slippery`?)"), "{e}");
        let e = FrozenLakeOptions::parse("slippery=maybe").unwrap_err().to_string();
        assert!(e.contains("option `slippery=maybe`: expected true or false"), "{e}");
        let e = FrozenLakeOptions::parse("map=SFF/FH").unwrap_err().to_string();
        assert!(e.contains("row 1 (\"FH\") has 2 cells, row 0 has 3"), "{e}");
        let e = FrozenLakeOptions::parse("map=SFX/FFG").unwrap_err().to_string();
        assert!(e.contains("row 0, column 2: expected one of S F H G, found 'X'"), "{e}");
        assert!(frozen_lake(&FrozenLakeOptions::parse("success_rate=1.5").unwrap()).is_err());
    }
}
