//! The city the drone flies over: a height map with a depot, delivery
//! addresses and the patrol loops of other drones.
//!
//! # Map text
//!
//! One line per row of the grid, row 0 at the top (north), column 0 at the
//! left (west); every row has the same length. A cell is
//!
//! | char      | cell                                                        |
//! |-----------|-------------------------------------------------------------|
//! | `.`       | open ground                                                 |
//! | `T`       | a tree: a low obstacle, blocks altitude 0 only              |
//! | `1`..`9`  | a building that many levels tall (blocks altitudes below it)|
//! | `D`       | the depot (open ground; exactly one)                        |
//! | `a`..`z`  | a delivery address (open ground), numbered in reading order |
//!
//! A building at least as tall as the number of altitude levels blocks the
//! whole column. Blank lines and lines starting with `#` are ignored. A line
//! `patrol x:y:z x:y:z ...` adds the loop of another drone: the cells it
//! visits in turn, one per step, then again from the first (colons, so that
//! a map fits in a spec's comma-separated options, rows separated by `/`).

use rand::Rng;

use super::DroneError;

/// Most cells a city may have (columns x rows).
pub const MAX_CELLS: usize = 1 << 16;
/// Most altitude levels.
pub const MAX_LEVELS: usize = 16;
/// Most delivery addresses.
pub const MAX_ADDRESSES: usize = 26;
/// Most patrol loops (other drones).
pub const MAX_PATROLS: usize = 8;
/// Longest common period of the patrol loops (the number of phases).
pub const MAX_PERIOD: usize = 720;

/// A grid of column heights with a depot, addresses and patrol loops.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct City {
    /// Columns (x).
    pub width: usize,
    /// Rows (y).
    pub height: usize,
    /// Altitude levels, 0 (the ground) to `levels - 1`.
    pub levels: usize,
    /// The map character of each cell, row-major (`.`, `T`, `1`..`9`, `D`, `a`..).
    pub cells: Vec<u8>,
    /// The depot `(x, y)`.
    pub depot: (usize, usize),
    /// The delivery addresses `(x, y)`, in reading order.
    pub addresses: Vec<(usize, usize)>,
    /// The loops of other drones: cells `(x, y, z)` visited one per step.
    pub patrols: Vec<Vec<(usize, usize, usize)>>,
}

impl City {
    /// How many altitude levels, from the ground up, cell `(x, y)` blocks.
    #[inline]
    pub fn obstacle_height(&self, x: usize, y: usize) -> usize {
        cell_height(self.cells[y * self.width + x])
    }

    /// Whether `(x, y, z)` is inside a building or a tree.
    #[inline]
    pub fn blocked(&self, x: usize, y: usize, z: usize) -> bool {
        z < self.obstacle_height(x, y)
    }

    /// Parse a map text (see the [module documentation](self)) with
    /// `levels` altitude levels.
    pub fn parse(text: &str, levels: usize) -> Result<City, DroneError> {
        check_levels(levels)?;
        let mut rows: Vec<&[u8]> = Vec::new();
        let mut patrols = Vec::new();
        for (n, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            if let Some(rest) = line.strip_prefix("patrol") {
                patrols.push(parse_patrol(n + 1, rest)?);
                continue;
            }
            rows.push(line.as_bytes());
        }
        let height = rows.len();
        let width = rows.first().map_or(0, |r| r.len());
        if width == 0 {
            return Err(DroneError::BadMap("the map has no rows".into()));
        }
        if width.saturating_mul(height) > MAX_CELLS {
            return Err(DroneError::BadMap(format!("a {width}x{height} map has more than {MAX_CELLS} cells")));
        }
        let mut cells = Vec::with_capacity(width * height);
        for (y, row) in rows.iter().enumerate() {
            if row.len() != width {
                return Err(DroneError::BadMap(format!("row {y} has {} cells, row 0 has {width}", row.len())));
            }
            for (x, &c) in row.iter().enumerate() {
                if !matches!(c, b'.' | b'T' | b'1'..=b'9' | b'D' | b'a'..=b'z') {
                    return Err(DroneError::BadMap(format!(
                        "row {y}, column {x}: expected one of . T 1-9 D a-z, found {:?}",
                        c as char
                    )));
                }
                cells.push(c);
            }
        }
        City::from_cells(width, height, levels, cells, patrols)
    }

    /// A city from its cells, finding the depot and the addresses, and
    /// checking the patrols and that every address can be reached.
    fn from_cells(
        width: usize,
        height: usize,
        levels: usize,
        cells: Vec<u8>,
        patrols: Vec<Vec<(usize, usize, usize)>>,
    ) -> Result<City, DroneError> {
        let at = |i: usize| (i % width, i / width);
        let depots: Vec<usize> = (0..cells.len()).filter(|&i| cells[i] == b'D').collect();
        if depots.len() != 1 {
            return Err(DroneError::BadMap(format!("a map needs exactly one depot D, this one has {}", depots.len())));
        }
        let addresses: Vec<(usize, usize)> =
            (0..cells.len()).filter(|&i| cells[i].is_ascii_lowercase()).map(at).collect();
        if addresses.is_empty() || addresses.len() > MAX_ADDRESSES {
            return Err(DroneError::BadMap(format!(
                "a map needs 1 to {MAX_ADDRESSES} delivery addresses (a-z), this one has {}",
                addresses.len()
            )));
        }
        let city = City { width, height, levels, cells, depot: at(depots[0]), addresses, patrols };
        city.check_patrols()?;
        let reach = city.reachable_from_depot();
        if let Some(&(x, y)) = city.addresses.iter().find(|&&(x, y)| !reach[y * width + x]) {
            return Err(DroneError::BadMap(format!("the address at ({x}, {y}) cannot be reached from the depot")));
        }
        Ok(city)
    }

    fn check_patrols(&self) -> Result<(), DroneError> {
        if self.patrols.len() > MAX_PATROLS {
            return Err(DroneError::BadMap(format!(
                "at most {MAX_PATROLS} patrol loops, found {}",
                self.patrols.len()
            )));
        }
        for (j, p) in self.patrols.iter().enumerate() {
            if p.is_empty() {
                return Err(DroneError::BadMap(format!("patrol {j} has no cells")));
            }
            for &(x, y, z) in p {
                if x >= self.width || y >= self.height || z == 0 || z >= self.levels || self.blocked(x, y, z) {
                    return Err(DroneError::BadMap(format!(
                        "patrol {j}: cell ({x}, {y}, {z}) is outside the map, on the ground or inside an obstacle"
                    )));
                }
            }
        }
        let period = self.period(self.patrols.len());
        if period > MAX_PERIOD {
            return Err(DroneError::BadMap(format!(
                "the patrol loops have a common period of {period} steps, more than {MAX_PERIOD}"
            )));
        }
        Ok(())
    }

    /// The common period of the first `drones` patrol loops (the least
    /// common multiple of their lengths; 1 with none).
    pub fn period(&self, drones: usize) -> usize {
        self.patrols.iter().take(drones).fold(1usize, |acc, p| {
            let l = p.len().max(1);
            (acc / gcd(acc, l)).saturating_mul(l)
        })
    }

    /// Ground cells reachable from the depot by taking off, flying and
    /// landing, over 4-neighbour moves at altitude 1 and above.
    fn reachable_from_depot(&self) -> Vec<bool> {
        let (w, h, l) = (self.width, self.height, self.levels);
        let idx = |x: usize, y: usize, z: usize| (z * h + y) * w + x;
        let mut seen = vec![false; w * h * l];
        let mut stack = vec![(self.depot.0, self.depot.1, 0usize)];
        seen[idx(self.depot.0, self.depot.1, 0)] = true;
        let mut ground = vec![false; w * h];
        while let Some((x, y, z)) = stack.pop() {
            if z == 0 {
                ground[y * w + x] = true;
            }
            let mut next: [(isize, isize, isize); 6] =
                [(0, 0, 1), (0, 0, -1), (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0)];
            if z == 0 {
                // landed: only take off
                next = [(0, 0, 1); 6];
            }
            for (dx, dy, dz) in next {
                let (nx, ny, nz) = (x as isize + dx, y as isize + dy, z as isize + dz);
                if nx < 0 || ny < 0 || nz < 0 || nx >= w as isize || ny >= h as isize || nz >= l as isize {
                    continue;
                }
                let (nx, ny, nz) = (nx as usize, ny as usize, nz as usize);
                if !self.blocked(nx, ny, nz) && !seen[idx(nx, ny, nz)] {
                    seen[idx(nx, ny, nz)] = true;
                    stack.push((nx, ny, nz));
                }
            }
        }
        ground
    }

    /// A city generated from `seed`: buildings of random heights on about
    /// 18% of the cells, trees on 8%, the depot and `addresses` addresses on
    /// open ground, and `patrols` loops that fly back and forth over
    /// `period / 2 + 1` cells of a row (period even, at least 2). Maps are
    /// drawn until every address can be reached (at most 1000 draws).
    pub fn generate(
        width: usize,
        height: usize,
        levels: usize,
        addresses: usize,
        patrols: usize,
        period: usize,
        seed: u64,
    ) -> Result<City, DroneError> {
        check_levels(levels)?;
        if width < 3 || height < 3 || width.saturating_mul(height) > MAX_CELLS {
            return Err(DroneError::BadMap(format!(
                "a generated city is 3x3 to {MAX_CELLS} cells, not {width}x{height}"
            )));
        }
        if addresses == 0 || addresses > MAX_ADDRESSES || addresses + 1 > width * height / 4 {
            return Err(DroneError::BadMap(format!("{addresses} addresses do not fit a {width}x{height} city")));
        }
        if patrols > MAX_PATROLS || period < 2 || period & 1 == 1 || period / 2 + 1 > width {
            return Err(DroneError::BadMap(format!(
                "{patrols} patrols of period {period}: expected at most {MAX_PATROLS} loops of an even period \
                 from 2 to twice the width"
            )));
        }
        let mut rng = carrot_core::seeded(seed);
        for _ in 0..1000 {
            let mut cells = vec![b'.'; width * height];
            for c in cells.iter_mut() {
                let r: f64 = rng.random();
                if r < 0.18 {
                    *c = b'0' + rng.random_range(1..=levels.min(9)) as u8;
                } else if r < 0.26 {
                    *c = b'T';
                }
            }
            let mut open: Vec<usize> = (0..cells.len()).collect();
            let mut pick = |rng: &mut carrot_core::CarrotRng| {
                let k = rng.random_range(0..open.len());
                open.swap_remove(k)
            };
            cells[pick(&mut rng)] = b'D';
            for a in 0..addresses {
                cells[pick(&mut rng)] = b'a' + a as u8;
            }
            let mut loops = Vec::with_capacity(patrols);
            let span = period / 2 + 1;
            for _ in 0..patrols {
                for _ in 0..100 {
                    let z = rng.random_range(1..levels);
                    let y = rng.random_range(0..height);
                    let x0 = rng.random_range(0..=width - span);
                    let row: Vec<(usize, usize, usize)> = (x0..x0 + span).map(|x| (x, y, z)).collect();
                    if row.iter().all(|&(x, y, z)| z >= cell_height(cells[y * width + x])) {
                        let back = row[1..span - 1].iter().rev().copied();
                        loops.push(row.iter().copied().chain(back).collect());
                        break;
                    }
                }
            }
            if loops.len() < patrols {
                continue;
            }
            if let Ok(city) = City::from_cells(width, height, levels, cells, loops) {
                return Ok(city);
            }
        }
        Err(DroneError::BadMap(format!(
            "no {width}x{height} city with reachable addresses in 1000 draws from seed {seed}"
        )))
    }

    /// The map text of this city (rows, then one `patrol` line per loop).
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        for row in self.cells.chunks(self.width) {
            s.push_str(&String::from_utf8_lossy(row));
            s.push('\n');
        }
        for p in &self.patrols {
            s.push_str("patrol");
            for &(x, y, z) in p {
                s.push_str(&format!(" {x}:{y}:{z}"));
            }
            s.push('\n');
        }
        s
    }
}

/// How many levels from the ground a map character blocks.
fn cell_height(c: u8) -> usize {
    match c {
        b'T' => 1,
        b'1'..=b'9' => usize::from(c - b'0'),
        _ => 0,
    }
}

fn check_levels(levels: usize) -> Result<(), DroneError> {
    if (2..=MAX_LEVELS).contains(&levels) {
        Ok(())
    } else {
        Err(DroneError::BadMap(format!("altitude levels must be 2 to {MAX_LEVELS}, found {levels}")))
    }
}

fn parse_patrol(line: usize, rest: &str) -> Result<Vec<(usize, usize, usize)>, DroneError> {
    rest.split_whitespace()
        .map(|cell| {
            let v: Vec<Option<usize>> = cell.split(':').map(|n| n.parse().ok()).collect();
            match v[..] {
                [Some(x), Some(y), Some(z)] => Ok((x, y, z)),
                _ => Err(DroneError::BadMap(format!("line {line}: patrol cell {cell:?} is not x:y:z"))),
            }
        })
        .collect()
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}
