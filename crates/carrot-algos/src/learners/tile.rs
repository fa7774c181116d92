//! Linear Q-learning and SARSA over tile coding (Sutton & Barto §9.5.4 and
//! §10.1): function approximation as a learner like any other.
//!
//! The value of a pair is linear in binary features, `q(s, a, w) = Σ_i
//! w[i, a] x_i(s)`, where `x(s)` has exactly one active tile in each of `m`
//! tilings. A tiling divides coordinate `j` of the environment's feature
//! space ([`carrot_core::FeatureSpace`]) into tiles of its unit `u_j`, the
//! tiling `t` shifted by `o[t, j] = ((t (2 j + 1)) mod m) / m` of a tile
//! (the asymmetric offsets of §9.5.4), so the active tile of `s` in tiling `t` is
//!
//! ```text
//! tile_t(s) = Σ_j stride_j clamp(floor((x_j(s) - low_j) / u_j + o[t, j]), 0, tiles_j - 1)
//! tiles_j   = floor((high_j - low_j) / u_j + (m - 1) / m) + 1
//! ```
//!
//! The update is semi-gradient (the gradient of `q` with respect to `w` is
//! `x(S)`):
//!
//! ```text
//! initialise w = q0 / m (so every q(s, a) starts at q0)
//! for each episode:
//!     S <- reset();  A <- behaviour(q(S, .))          (ε-greedy, softmax or UCB, as the tabular learners)
//!     repeat:
//!         R, S', terminated, truncated <- step(A)
//!         target <- R                                   when terminated
//!                   R + gamma max_a q(S', a)            tile-q   (Q-learning)
//!                   R + gamma q(S', A'), A' <- behaviour(q(S', .))  tile-sarsa  (A' is then taken)
//!         delta <- target - q(S, A)
//!         w[i, A] <- w[i, A] + (alpha / m) delta        for each of the m active tiles i of S
//!         S <- S'
//!     until terminated or truncated
//! ```
//!
//! α is the step of the whole estimate (each of the m weights moves α/m,
//! as §9.5.4 recommends), a schedule per episode or per step; a rate
//! counted per visit counts the updates of each weight (`α(n_i)/m` for
//! weight `i` at its `n_i`-th update; the counts are as many as the
//! weights). A truncation bootstraps, a termination does not, as in every
//! learner.
//!
//! **Without features** (an environment that shows only indices, such as
//! every explicit model), the feature space is the observation index
//! alone, `[0, n - 1]` with unit 1, and one tiling: each tile is one
//! state, `w` is the Q-table, and the learners are exactly tabular
//! Q-learning and SARSA: the same tables, bit for bit, from the same seeds
//! and settings (tested).
//!
//! **Limits.** The weights, `m x Π_j tiles_j x A`, are checked before they
//! are allocated against the cap on table cells
//! ([`carrot_core::qtable::MAX_CELLS`], raised with
//! `CARROT_MAX_TABLE_CELLS=N`), at most [`MAX_DIMS`] coordinates and
//! [`MAX_TILINGS`] tilings. No hashing: every tile has its own weight.
//!
//! **The table.** [`Learner::table`] is the weights without features. With
//! features it is a snapshot: row `s` holds `q(S, .)` at the last point
//! acted on whose index was `s` (the initial value where none was), kept
//! when the environment counts its observations and `n x A` fits the cap
//! (otherwise the table has no rows). To act on the learned function
//! itself, run [`TileCoded::greedy`] through the episode loop.
//!
//! ```
//! use carrot_algos::learners::{Settings, Simulation, TileSarsa};
//! use carrot_core::{MdpEnv, Schedule};
//!
//! // Without features tile-sarsa is SARSA: it learns the delivery grid's first move.
//! let m = carrot_envs::delivery::delivery_grid();
//! let out = Simulation::new(MdpEnv::new(&m))
//!     .seed(0)
//!     .episodes(500)
//!     .learn::<TileSarsa>(&Settings { alpha: Schedule::constant(0.5), ..Settings::default() })?;
//! assert_eq!(out.q.greedy_first(0), 3); // right, from s1
//! # Ok::<(), carrot_algos::learners::LearnError>(())
//! ```

use carrot_core::{
    argmax_random_ties, EnvSpec, EpisodeStats, Experience, FeatureError, FeatureSpace, Names, Observe, QTable, Schedule,
};
use rand::Rng;

use super::explore::Explorer;
use super::tabular::after;
use super::{LearnError, Learner, Settings};
use crate::driver::{Agent, Clock};

/// The default number of tilings m.
pub const TILINGS: usize = 8;
/// Most tilings (the active tiles of a state are kept on the stack).
pub const MAX_TILINGS: usize = 64;
/// Most coordinates of a feature space.
pub const MAX_DIMS: usize = 16;

/// The tilings of a feature space: which tile of each tiling a point is in.
#[derive(Debug, Clone, PartialEq)]
pub struct TileCoder {
    tilings: usize,
    low: Vec<f64>,
    inv_unit: Vec<f64>,
    tiles: Vec<usize>,
    strides: Vec<usize>,
    per_tiling: usize,
    /// `offsets[t * dims + j]`, in tiles, in [0, 1).
    offsets: Vec<f64>,
}

impl TileCoder {
    /// `tilings` tilings of `space` for `actions` actions, checked against
    /// [`MAX_DIMS`], [`MAX_TILINGS`] and the cap of `cap` weights.
    pub fn new(space: &FeatureSpace, tilings: usize, actions: usize, cap: usize) -> Result<TileCoder, FeatureError> {
        space.check()?;
        let dims = space.dims();
        if dims == 0 || dims > MAX_DIMS {
            return Err(FeatureError::Dimensions { dims, max: MAX_DIMS });
        }
        if tilings == 0 || tilings > MAX_TILINGS {
            return Err(FeatureError::Dimensions { dims: tilings, max: MAX_TILINGS });
        }
        let spill = (tilings - 1) as f64 / tilings as f64;
        let mut need: u128 = tilings as u128 * actions as u128;
        let mut tiles = Vec::with_capacity(dims);
        for j in 0..dims {
            let span = (space.high[j] - space.low[j]) / space.unit[j];
            // At most cap tiles along one coordinate, so the product below cannot overflow u128.
            let n = (span + spill).floor().min(cap as f64) as u128 + 1;
            need = need.saturating_mul(n);
            tiles.push(n as usize);
        }
        if need > cap as u128 {
            return Err(FeatureError::TooLarge {
                what: "the tile-coded weights (tilings x tiles x actions)",
                need,
                cap,
                setting: "CARROT_MAX_TABLE_CELLS=N",
            });
        }
        let mut strides = vec![0; dims];
        let mut per_tiling = 1;
        for j in 0..dims {
            strides[j] = per_tiling;
            per_tiling *= tiles[j];
        }
        let offsets = (0..tilings)
            .flat_map(|t| (0..dims).map(move |j| ((t * (2 * j + 1)) % tilings) as f64 / tilings as f64))
            .collect();
        Ok(TileCoder {
            tilings,
            low: space.low.clone(),
            inv_unit: space.unit.iter().map(|u| 1.0 / u).collect(),
            tiles,
            strides,
            per_tiling,
            offsets,
        })
    }

    /// The number of tilings m.
    pub fn tilings(&self) -> usize {
        self.tilings
    }

    /// Tiles in all the tilings.
    pub fn len(&self) -> usize {
        self.tilings * self.per_tiling
    }

    /// Whether there are no tiles (never: at least one per tiling).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The active tile of each tiling for the point `x`, in `out[..m]`.
    #[inline]
    pub fn active(&self, x: &[f64], out: &mut [usize; MAX_TILINGS]) {
        let dims = self.low.len();
        for (t, slot) in out.iter_mut().enumerate().take(self.tilings) {
            let mut i = t * self.per_tiling;
            let offsets = &self.offsets[t * dims..(t + 1) * dims];
            for (j, (&xj, &o)) in x[..dims].iter().zip(offsets).enumerate() {
                let v = ((xj - self.low[j]) * self.inv_unit[j] + o).floor();
                // NaN and -inf clamp to the first tile, +inf to the last.
                let k = if v >= 0.0 { (v as usize).min(self.tiles[j] - 1) } else { 0 };
                i += k * self.strides[j];
            }
            *slot = i;
        }
    }
}

/// Linear TD control over tile coding: Q-learning's target (`SARSA =
/// false`, [`TileQ`]) or SARSA's (`SARSA = true`, [`TileSarsa`]). See the
/// [module documentation](self).
#[derive(Debug, Clone)]
pub struct TileCoded<const SARSA: bool> {
    actions: usize,
    gamma: f64,
    alpha: Schedule,
    initial: f64,
    tilings: usize,
    explorer: Explorer,
    /// Observations the environment counts (`None`: it does not).
    count: Option<usize>,
    names: (Names, Names),
    /// Bound: the coder, the space it codes, and the weights `w[tile * A + a]`.
    coder: Option<(TileCoder, Option<FeatureSpace>)>,
    weights: Vec<f64>,
    /// Updates of each weight, for a rate counted per visit (else empty).
    visits: Vec<u64>,
    /// The features of the newest observation (the loop writes here).
    next: Vec<f64>,
    /// The active tiles of S.
    tiles: [usize; MAX_TILINGS],
    row: Vec<f64>,
    pending: Option<usize>,
    snapshot: Option<QTable>,
    last_alpha: f64,
    td_sum: f64,
    td_count: u64,
}

/// Linear Q-learning over tile coding.
pub type TileQ = TileCoded<false>;
/// Linear (semi-gradient) SARSA over tile coding.
pub type TileSarsa = TileCoded<true>;

impl<const SARSA: bool> TileCoded<SARSA> {
    /// With `m` tilings instead of [`TILINGS`] (before the first run).
    pub fn with_tilings(mut self, m: usize) -> Self {
        self.tilings = m;
        self.coder = None;
        self
    }

    /// The coder, once bound to an environment.
    pub fn coder(&self) -> Option<&TileCoder> {
        self.coder.as_ref().map(|(c, _)| c)
    }

    /// The weights, `w[tile * A + a]` (empty before the first run).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// `q(x, a)` for every action, at the active tiles `tiles`, into `row`.
    #[inline]
    fn values(weights: &[f64], actions: usize, tiles: &[usize], row: &mut [f64]) {
        row.fill(0.0);
        for &f in tiles {
            for (q, w) in row.iter_mut().zip(&weights[f * actions..(f + 1) * actions]) {
                *q += w;
            }
        }
    }

    /// `q(x, .)` at the point `x` (a feature vector of the bound space, or `[index]` without features).
    pub fn q(&self, x: &[f64]) -> Vec<f64> {
        let mut row = vec![0.0; self.actions];
        if let Some((coder, _)) = &self.coder {
            let mut tiles = [0; MAX_TILINGS];
            coder.active(x, &mut tiles);
            TileCoded::<SARSA>::values(&self.weights, self.actions, &tiles[..coder.tilings], &mut row);
        }
        row
    }

    /// The greedy policy of the learned function, as an agent of the
    /// episode loop (ties broken at random from the agent's stream).
    pub fn greedy(&self) -> Greedy<'_, SARSA> {
        Greedy { learner: self, x: Vec::new(), row: vec![0.0; self.actions] }
    }

    fn m(&self) -> usize {
        self.coder.as_ref().map_or(1, |(c, _)| c.tilings)
    }

    /// Make the newest observation (features, or `obs` without) the current one.
    #[inline]
    fn load(&mut self, obs: usize) -> [usize; MAX_TILINGS] {
        let mut tiles = [0; MAX_TILINGS];
        if let Some((coder, space)) = &self.coder {
            if space.is_none() {
                self.next[0] = obs as f64;
            }
            coder.active(&self.next, &mut tiles);
        }
        tiles
    }
}

impl<const SARSA: bool> Agent for TileCoded<SARSA> {
    #[inline]
    fn start<R: Rng + ?Sized>(&mut self, _clock: &Clock, obs: usize, _rng: &mut R) {
        self.tiles = self.load(obs);
        self.pending = None;
    }

    #[inline]
    fn act<R: Rng + ?Sized>(&mut self, clock: &Clock, obs: usize, rng: &mut R) -> usize {
        let m = self.m();
        TileCoded::<SARSA>::values(&self.weights, self.actions, &self.tiles[..m], &mut self.row);
        if let Some(snap) = &mut self.snapshot {
            if obs < snap.rows() {
                snap.row_mut(obs).copy_from_slice(&self.row);
            }
        }
        match self.pending.take() {
            Some(a) => a,
            None => self.explorer.choose(&self.row, obs, clock, rng),
        }
    }

    #[inline]
    fn update<R: Rng + ?Sized>(&mut self, clock: &Clock, e: &Experience<'_>, rng: &mut R) {
        let (m, na) = (self.m(), self.actions);
        let next_tiles = self.load(e.next_obs);
        TileCoded::<SARSA>::values(&self.weights, na, &self.tiles[..m], &mut self.row);
        let q_sa = self.row[e.action];
        let bootstrap = if e.terminated {
            0.0
        } else {
            TileCoded::<SARSA>::values(&self.weights, na, &next_tiles[..m], &mut self.row);
            if SARSA {
                let a2 = self.explorer.choose(&self.row, e.next_obs, &after(clock), rng);
                self.pending = Some(a2);
                self.gamma * self.row[a2]
            } else {
                self.gamma * self.row.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            }
        };
        let delta = e.reward + bootstrap - q_sa;
        for &f in &self.tiles[..m] {
            let i = f * na + e.action;
            let n = match self.visits.get_mut(i) {
                Some(n) => {
                    *n += 1;
                    *n
                }
                None => 0,
            };
            let alpha = self.alpha.at(clock.episode, clock.total_steps, n);
            self.last_alpha = alpha;
            self.weights[i] += if m == 1 { alpha * delta } else { alpha / m as f64 * delta };
        }
        self.td_sum += delta.abs();
        self.td_count += 1;
        self.tiles = next_tiles;
    }

    fn finish<R: Rng + ?Sized>(&mut self, _clock: &Clock, stats: &mut EpisodeStats, _rng: &mut R) {
        stats.epsilon = self.explorer.last();
        stats.alpha = self.last_alpha;
        stats.mean_abs_td = if self.td_count == 0 { 0.0 } else { self.td_sum / self.td_count as f64 };
        self.td_sum = 0.0;
        self.td_count = 0;
    }

    fn bind_features(&mut self, space: Option<&FeatureSpace>) -> Result<(), FeatureError> {
        if self.coder.as_ref().is_some_and(|(_, bound)| bound.as_ref() == space) {
            return Ok(());
        }
        let cap = carrot_core::qtable::max_cells();
        let (coder, snapshot) = match space {
            Some(space) => {
                let coder = TileCoder::new(space, self.tilings, self.actions, cap)?;
                let fits = self.count.filter(|&n| (n as u128) * (self.actions as u128) <= cap as u128);
                let snap = fits.map(|n| QTable::new(n, self.actions, self.initial, Vec::new(), self.names.1.clone()));
                (coder, snap)
            }
            None => {
                let n = self.count.ok_or(FeatureError::Uncounted)?;
                let index = FeatureSpace {
                    names: vec!["observation".into()],
                    low: vec![0.0],
                    high: vec![n.saturating_sub(1) as f64],
                    unit: vec![1.0],
                };
                (TileCoder::new(&index, 1, self.actions, cap)?, None)
            }
        };
        let m = coder.tilings;
        self.weights = vec![self.initial / m as f64; coder.len() * self.actions];
        self.visits = if self.alpha.counts_visits() { vec![0; self.weights.len()] } else { Vec::new() };
        self.next = vec![0.0; space.map_or(1, FeatureSpace::dims)];
        self.snapshot = snapshot;
        self.coder = Some((coder, space.cloned()));
        Ok(())
    }

    #[inline]
    fn feature_buffer(&mut self) -> Option<&mut [f64]> {
        match &self.coder {
            Some((_, Some(_))) => Some(&mut self.next),
            _ => None,
        }
    }
}

impl<const SARSA: bool> Learner for TileCoded<SARSA> {
    fn build(s: &Settings, spec: &EnvSpec, observe: Observe, initial: Option<QTable>) -> Result<Self, LearnError> {
        super::tabular::check(s)?;
        if initial.is_some() {
            return Err(super::SettingError::NoInitialTable("tile coding").into());
        }
        let na = spec.actions;
        if na == 0 {
            return Err(LearnError::Run(crate::driver::RunError::NoActions));
        }
        let gamma = s.gamma.unwrap_or(spec.discount);
        if !(0.0..=1.0).contains(&gamma) {
            return Err(super::SettingError::Gamma(gamma).into());
        }
        Ok(TileCoded {
            actions: na,
            gamma,
            alpha: s.alpha,
            initial: s.initial_q,
            tilings: TILINGS,
            explorer: Explorer::new(s.exploration, na),
            count: observe.count(spec),
            names: (observe.shared_names(spec).clone(), spec.action_names.clone()),
            coder: None,
            weights: Vec::new(),
            visits: Vec::new(),
            next: Vec::new(),
            tiles: [0; MAX_TILINGS],
            row: vec![0.0; na],
            pending: None,
            snapshot: None,
            last_alpha: s.alpha.value(1),
            td_sum: 0.0,
            td_count: 0,
        })
    }

    fn table(&self) -> QTable {
        let (rows, actions) = (&self.names.0, &self.names.1);
        match (&self.coder, &self.snapshot) {
            (Some((_, None)), _) => {
                let n = self.weights.len() / self.actions;
                let names = if rows.len() == n { rows.clone() } else { Names::default() };
                let mut q = QTable::new(n, self.actions, 0.0, names, actions.clone());
                q.values_mut().copy_from_slice(&self.weights);
                q
            }
            (_, Some(snap)) => snap.clone(),
            _ => {
                let n = self.count.filter(|&n| n * self.actions <= carrot_core::qtable::max_cells()).unwrap_or(0);
                let names = if rows.len() == n { rows.clone() } else { Names::default() };
                QTable::new(n, self.actions, self.initial, names, actions.clone())
            }
        }
    }
}

/// The greedy policy of a [`TileCoded`] learner, as an agent: it sees the
/// same features and learns nothing.
#[derive(Debug, Clone)]
pub struct Greedy<'a, const SARSA: bool> {
    learner: &'a TileCoded<SARSA>,
    x: Vec<f64>,
    row: Vec<f64>,
}

impl<const SARSA: bool> Agent for Greedy<'_, SARSA> {
    #[inline]
    fn act<R: Rng + ?Sized>(&mut self, _clock: &Clock, obs: usize, rng: &mut R) -> usize {
        let l = self.learner;
        if let Some((coder, space)) = &l.coder {
            if space.is_none() {
                self.x[0] = obs as f64;
            }
            let mut tiles = [0; MAX_TILINGS];
            coder.active(&self.x, &mut tiles);
            TileCoded::<SARSA>::values(&l.weights, l.actions, &tiles[..coder.tilings], &mut self.row);
        }
        argmax_random_ties(&self.row, rng)
    }

    fn bind_features(&mut self, space: Option<&FeatureSpace>) -> Result<(), FeatureError> {
        let bound = self.learner.coder.as_ref().map(|(_, s)| s.as_ref());
        if bound != Some(space) {
            // Not the space it learned in: its tiles would mean nothing here.
            return Err(FeatureError::Mismatch {
                learned: bound.flatten().map_or(0, FeatureSpace::dims),
                shown: space.map_or(0, FeatureSpace::dims),
            });
        }
        self.x = vec![0.0; space.map_or(1, FeatureSpace::dims)];
        Ok(())
    }

    #[inline]
    fn feature_buffer(&mut self) -> Option<&mut [f64]> {
        match &self.learner.coder {
            Some((_, Some(_))) => Some(&mut self.x),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn space(high: &[f64], unit: &[f64]) -> FeatureSpace {
        FeatureSpace {
            names: (0..high.len()).map(|j| format!("x{j}")).collect(),
            low: vec![0.0; high.len()],
            high: high.to_vec(),
            unit: unit.to_vec(),
        }
    }

    #[test]
    fn tilings_are_offset_so_nearby_points_share_some_tiles_but_not_all() {
        let c = TileCoder::new(&space(&[9.0, 9.0], &[1.0, 1.0]), 8, 1, 1 << 20).unwrap();
        assert_eq!(c.tiles, vec![10, 10]);
        let (mut a, mut b, mut far) = ([0; MAX_TILINGS], [0; MAX_TILINGS], [0; MAX_TILINGS]);
        c.active(&[3.2, 4.6], &mut a);
        c.active(&[3.5, 4.6], &mut b);
        c.active(&[6.0, 1.0], &mut far);
        let shared = (0..8).filter(|&t| a[t] == b[t]).count();
        assert!(shared > 0 && shared < 8, "{shared}");
        assert_eq!((0..8).filter(|&t| a[t] == far[t]).count(), 0);
        // every tile index lies in its own tiling
        for (t, &i) in a[..8].iter().enumerate() {
            assert!((t * 100..(t + 1) * 100).contains(&i));
        }
    }

    #[test]
    fn an_integer_coordinate_of_unit_one_is_never_mixed_with_its_neighbours() {
        let c = TileCoder::new(&space(&[3.0], &[1.0]), 8, 1, 1 << 20).unwrap();
        let mut tiles = [[0; MAX_TILINGS]; 4];
        for (h, t) in tiles.iter_mut().enumerate() {
            c.active(&[h as f64], t);
        }
        for t in 0..8 {
            let distinct: std::collections::HashSet<_> = tiles.iter().map(|x| x[t]).collect();
            assert_eq!(distinct.len(), 4, "tiling {t}");
        }
    }

    #[test]
    fn weights_past_the_cap_are_refused_before_anything_is_allocated() {
        let e = TileCoder::new(&space(&[1e6, 1e6], &[1.0, 1.0]), 8, 7, 1 << 26).unwrap_err();
        assert!(matches!(e, FeatureError::TooLarge { cap, .. } if cap == 1 << 26), "{e}");
        let huge = TileCoder::new(&space(&[1e300; 16], &[1e-300; 16]), 64, 7, 1 << 26).unwrap_err();
        assert!(matches!(huge, FeatureError::TooLarge { .. }), "{huge}");
        let bad = TileCoder::new(&space(&[f64::NAN], &[1.0]), 8, 7, 1 << 26).unwrap_err();
        assert!(matches!(bad, FeatureError::Bounds { .. }), "{bad}");
        let dims = TileCoder::new(&space(&[1.0; 17], &[1.0; 17]), 8, 7, 1 << 26).unwrap_err();
        assert!(matches!(dims, FeatureError::Dimensions { dims: 17, .. }), "{dims}");
    }
}
