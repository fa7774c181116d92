//! The colours of carrot's pictures, shared by the plots and the terminal:
//! a value scale (viridis), a palette for overlaid runs, and the fixed
//! colours of a grid's special cells.

/// An RGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

/// Walls.
pub const WALL: Rgb = Rgb(64, 64, 64);
/// Goal cells (terminal cells that are not hazards).
pub const GOAL: Rgb = Rgb(255, 200, 40);
/// Hazards.
pub const HAZARD: Rgb = Rgb(200, 40, 40);
/// The start cell's frame.
pub const START: Rgb = Rgb(30, 120, 255);
/// Background.
pub const BACKGROUND: Rgb = Rgb(255, 255, 255);

/// Stops of matplotlib's viridis, low to high.
const VIRIDIS: [Rgb; 9] = [
    Rgb(68, 1, 84),
    Rgb(71, 45, 123),
    Rgb(59, 82, 139),
    Rgb(44, 114, 142),
    Rgb(33, 145, 140),
    Rgb(39, 173, 129),
    Rgb(92, 200, 99),
    Rgb(170, 220, 50),
    Rgb(253, 231, 37),
];

/// The value scale at `t` in [0, 1] (clamped; NaN is the low end).
pub fn scale(t: f64) -> Rgb {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + (q as f64 - p as f64) * f).round() as u8;
    Rgb(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Where `v` falls between `lo` and `hi`, in [0, 1] (0.5 when they are equal).
pub fn unit(v: f64, lo: f64, hi: f64) -> f64 {
    if hi > lo {
        ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
    } else {
        0.5
    }
}

/// The smallest and largest finite value (`(0, 0)` when there is none).
pub fn finite_range(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if lo <= hi {
        (lo, hi)
    } else {
        (0.0, 0.0)
    }
}

/// Black or white, whichever reads better on `bg`.
pub fn ink_on(bg: Rgb) -> Rgb {
    let lum = 0.299 * bg.0 as f64 + 0.587 * bg.1 as f64 + 0.114 * bg.2 as f64;
    if lum > 140.0 {
        Rgb(0, 0, 0)
    } else {
        Rgb(255, 255, 255)
    }
}

/// Colours of overlaid runs (Tableau 10), used in turn.
pub const PALETTE: [Rgb; 10] = [
    Rgb(31, 119, 180),
    Rgb(255, 127, 14),
    Rgb(44, 160, 44),
    Rgb(214, 39, 40),
    Rgb(148, 103, 189),
    Rgb(140, 86, 75),
    Rgb(227, 119, 194),
    Rgb(127, 127, 127),
    Rgb(188, 189, 34),
    Rgb(23, 190, 207),
];

/// The colour of the `i`-th run.
pub fn run_colour(i: usize) -> Rgb {
    PALETTE[i % PALETTE.len()]
}

/// The nearest colour of the xterm 256-colour cube (indices 16..=231).
pub fn xterm256(c: Rgb) -> u8 {
    let level = |v: u8| -> u8 {
        // cube levels 0, 95, 135, 175, 215, 255
        if v < 48 {
            0
        } else if v < 115 {
            1
        } else {
            ((v as u16 - 35) / 40) as u8
        }
    };
    16 + 36 * level(c.0) + 6 * level(c.1) + level(c.2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scale_runs_from_purple_to_yellow_and_clamps() {
        assert_eq!(scale(0.0), VIRIDIS[0]);
        assert_eq!(scale(1.0), VIRIDIS[8]);
        assert_eq!(scale(7.0), VIRIDIS[8]);
        assert_eq!(scale(f64::NAN), VIRIDIS[0]);
        assert_eq!(unit(5.0, 5.0, 5.0), 0.5);
    }

    #[test]
    fn xterm_cube_maps_the_corners() {
        assert_eq!(xterm256(Rgb(0, 0, 0)), 16);
        assert_eq!(xterm256(Rgb(255, 255, 255)), 231);
        assert_eq!(xterm256(Rgb(255, 0, 0)), 196);
    }
}
