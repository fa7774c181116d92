//! The stated baseline for the drone where no model exists to grade
//! against: the shortest route flown by a fixed rule.
//!
//! For each address, a breadth-first search over the cells of one
//! *cruise level* (the highest altitude from which the address can be
//! reached from the depot; the top level in every preset) gives each cell
//! its distance to the address, moving along the drone's 4 or 8 headings
//! and treating buildings and trees as walls. The other drones are
//! ignored. In state `s` the rule is, in order:
//!
//! 1. over the address: stop (`hover`) if moving, else `descend` (landing
//!    there delivers);
//! 2. below or above the cruise level: stop if moving, else `ascend` or
//!    `descend` towards it;
//! 3. at the cruise level, heading along the route (a heading whose next
//!    cell is one step closer; the current heading when it is one): speed
//!    up (`forward`) to the length of the straight stretch ahead (at most
//!    the top speed), slow down (`backward`) when faster, else coast
//!    (`ascend`, which at the top level changes nothing);
//! 4. not heading along the route: turn one point towards it (`turn-left`
//!    or `turn-right`) when that is the route's heading and the speed is at
//!    most 1 (the turn's move is then a step of the route), else stop
//!    first, then turn.
//!
//! An action that would more likely than not hit something (another
//! drone's patrol crossing the route) is replaced by `hover`: the drone
//! waits. A gust that pushes the drone off the route is followed by the
//! route from where it lands; from a cell with no route the drone hovers. The
//! rule reads nothing but the state index, so it runs on the simulator,
//! on the explicit model and on the continuous drone's discretized index
//! alike.

use super::{action, Drone, Outcomes, DIRS8};

/// A cell with no route to the address.
const NO_ROUTE: u32 = u32::MAX;

/// The baseline policy of one drone environment (see the [module documentation](self)).
#[derive(Debug, Clone)]
pub struct Baseline {
    drone: Drone,
    /// The cruise level of each address.
    cruise: Vec<usize>,
    /// `dist[d][y * W + x]`: the moves from `(x, y)` to address `d` at its cruise level.
    dist: Vec<Vec<u32>>,
}

impl Baseline {
    /// The baseline for `drone`: one search per address, `O(W H Z D)`.
    pub fn new(drone: &Drone) -> Baseline {
        let c = drone.city();
        let (mut cruise, mut dist) = (Vec::new(), Vec::new());
        for &(ax, ay) in &c.addresses {
            let (x0, y0) = c.depot;
            let best = (1..c.levels)
                .rev()
                .map(|z| (z, Baseline::search(drone, (ax, ay), z)))
                .find(|(_, d)| d[y0 * c.width + x0] != NO_ROUTE);
            let (z, d) = best.unwrap_or_else(|| {
                let top = c.levels.saturating_sub(1).max(1);
                (top, Baseline::search(drone, (ax, ay), top))
            });
            cruise.push(z);
            dist.push(d);
        }
        Baseline { drone: drone.clone(), cruise, dist }
    }

    /// The distance (in moves along the headings) from every cell to `to` at level `z`.
    fn search(drone: &Drone, to: (usize, usize), z: usize) -> Vec<u32> {
        let c = drone.city();
        let (w, h) = (c.width, c.height);
        let mut dist = vec![NO_ROUTE; w * h];
        let mut queue = std::collections::VecDeque::with_capacity(w * h);
        if c.blocked(to.0, to.1, z) {
            return dist;
        }
        dist[to.1 * w + to.0] = 0;
        queue.push_back(to);
        let step = 8 / drone.config().headings;
        while let Some((x, y)) = queue.pop_front() {
            let d = dist[y * w + x];
            for &(dx, dy) in DIRS8.iter().step_by(step) {
                // the cell that reaches (x, y) moving along (dx, dy)
                let (px, py) = (x as isize - dx, y as isize - dy);
                if px < 0 || py < 0 || px >= w as isize || py >= h as isize {
                    continue;
                }
                let (px, py) = (px as usize, py as usize);
                if !c.blocked(px, py, z) && dist[py * w + px] == NO_ROUTE {
                    dist[py * w + px] = d + 1;
                    queue.push_back((px, py));
                }
            }
        }
        dist
    }

    /// The environment the rule flies.
    pub fn drone(&self) -> &Drone {
        &self.drone
    }

    /// The cruise level of address `d`.
    pub fn cruise_level(&self, d: usize) -> usize {
        self.cruise[d]
    }

    /// The route's distance from `(x, y)` to address `d` (`None`: no route).
    pub fn distance(&self, d: usize, x: usize, y: usize) -> Option<u32> {
        let v = self.dist[d][y * self.drone.city().width + x];
        (v != NO_ROUTE).then_some(v)
    }

    /// The cell one move along heading `h` from `(x, y)`, if it is on the map.
    fn next(&self, x: usize, y: usize, h: usize) -> Option<(usize, usize)> {
        let (dx, dy) = DIRS8[h * (8 / self.drone.config().headings)];
        let (nx, ny) = (x as isize + dx, y as isize + dy);
        let c = self.drone.city();
        (nx >= 0 && ny >= 0 && nx < c.width as isize && ny < c.height as isize).then_some((nx as usize, ny as usize))
    }

    /// Whether heading `h` from `(x, y)` is a step of the route to `d`.
    fn on_route(&self, d: usize, x: usize, y: usize, h: usize) -> bool {
        match (self.distance(d, x, y), self.next(x, y, h).and_then(|(nx, ny)| self.distance(d, nx, ny))) {
            (Some(here), Some(there)) => there + 1 == here,
            _ => false,
        }
    }

    /// The action the rule takes in state `s`: the route's ([`Baseline::route_action`]),
    /// or `hover` (wait) when that action would more likely than not hit
    /// something (another drone crossing the route).
    pub fn action(&self, s: usize) -> usize {
        let a = self.route_action(s);
        let mut out = Outcomes::default();
        self.drone.outcomes(s, a, &mut out);
        let hit: f64 = out.as_slice().iter().filter(|o| o.event.collided()).map(|o| o.prob).sum();
        if hit > 0.5 {
            action::HOVER
        } else {
            a
        }
    }

    /// The action of steps 1 to 4 of the rule in state `s`, before the check for collisions.
    pub fn route_action(&self, s: usize) -> usize {
        let st = self.drone.decode(s);
        let c = self.drone.config();
        let hd = c.headings;
        let dest = self.drone.city().addresses[st.dest];
        let stop_then = |a: usize| if st.speed > 0 { action::HOVER } else { a };
        if (st.x, st.y) == dest {
            return stop_then(action::DESCEND);
        }
        let cruise = self.cruise[st.dest];
        if st.z < cruise {
            return stop_then(action::ASCEND);
        }
        if st.z > cruise {
            return stop_then(action::DESCEND);
        }
        let want = if self.on_route(st.dest, st.x, st.y, st.heading) {
            st.heading
        } else {
            // the route's heading fewest turns away (clockwise first on a tie)
            match (1..=hd / 2)
                .flat_map(|k| [(st.heading + k) % hd, (st.heading + hd - k) % hd])
                .find(|&h| self.on_route(st.dest, st.x, st.y, h))
            {
                Some(h) => h,
                None => return action::HOVER,
            }
        };
        if want == st.heading {
            // the straight stretch ahead, at most the top speed
            let (mut x, mut y, mut run) = (st.x, st.y, 0);
            while run < c.max_speed && self.on_route(st.dest, x, y, want) {
                (x, y) = self.next(x, y, want).unwrap_or((x, y));
                run += 1;
            }
            let target = run.max(1);
            return if st.speed < target {
                action::FORWARD
            } else if st.speed > target {
                action::BACKWARD
            } else if st.z + 1 == self.drone.city().levels {
                action::ASCEND // at the top level: nothing changes, the drone coasts
            } else if st.speed == c.max_speed {
                action::FORWARD // at the top speed: nothing changes
            } else {
                action::HOVER // below the top level, a speed under the top cannot be held
            };
        }
        let right = (want + hd - st.heading) % hd;
        let turn = if right <= hd / 2 { action::TURN_RIGHT } else { action::TURN_LEFT };
        let one_turn = right == 1 || right == hd - 1;
        if one_turn && st.speed <= 1 {
            turn
        } else {
            stop_then(turn)
        }
    }
}
