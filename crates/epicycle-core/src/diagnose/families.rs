//! The level of each predicted line, and of each family of lines, above the local noise
//! floor of an order spectrum.
//!
//! **Line level.** The spectrum is an amplitude spectrum over carrier orders, uniform
//! bins. A line's amplitude is the larger of the two bins that bracket its predicted
//! order. The floor is the median of the bins within 40 bins each side, leaving out the
//! 3 nearest each side, turned into the root-mean-square amplitude of Gaussian noise
//! (Hann bins of noise are Rayleigh-distributed: the RMS is `1 / sqrt(ln 2) = 1.201`
//! times the median). The expected square of the larger of two noise bins is 1.5 times
//! the mean square, so `level = 10 log10(A^2 / (1.5 floor^2))` reads 0 dB on average
//! where there is only noise.
//!
//! **Family level.** The same ratio over all the family's usable lines together,
//! `10 log10(sum A^2 / (1.5 sum floor^2))`: for `L` lines of pure noise it is a mean of
//! `L` exponential variables, so 6 dB (four times the noise power) is far out of its
//! range (one line alone exceeds it with probability `e^-4 = 1.8 %`, three together with
//! 0.02 %).
//!
//! **Lines left out.** A healthy planetary gearbox heard on the ring has lines at every
//! whole carrier order (the mesh family and the planet passes); a fault line that falls on
//! or near a whole carrier order (within [`WHOLE_ORDER_GAP`], or two bins where they are
//! wider) cannot tell a fault from health, so it is left out of the family's level and
//! counted as such. So is a line that two fault families predict alike.

use serde::Serialize;

/// A predicted line: its name, carrier order and frequency (Hz) at the mean speed.
pub type Line = (String, f64, f64);

/// A spectrum over carrier orders on uniform bins.
#[derive(Debug, Clone, Copy)]
pub struct OrderAxis<'a> {
    /// Bin spacing, orders.
    pub resolution: f64,
    /// Amplitudes, bin `k` at order `k resolution`.
    pub amplitude: &'a [f64],
}

/// One line's level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LineLevel {
    /// The line's name (as [`crate::frequencies`] gives it).
    pub name: String,
    /// Carrier order.
    pub carrier_order: f64,
    /// Frequency at the record's mean speed, Hz.
    pub hz: f64,
    /// Amplitude (signal units).
    pub amplitude: f64,
    /// Local noise floor (RMS amplitude of the noise bins).
    pub floor: f64,
    /// Level above the floor, dB.
    pub db: f64,
}

/// The level of a family of lines in one spectrum.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FamilyLevel {
    /// Family name (`sun fault`, `outer race fault`, `mesh`).
    pub family: String,
    /// The spectrum it was read in (`order`, `envelope order`).
    pub spectrum: String,
    /// The usable lines, strongest first.
    pub lines: Vec<LineLevel>,
    /// Lines left out: on a whole carrier order, shared with another family, or beyond
    /// the spectrum.
    pub left_out: usize,
    /// Family level above the floor, dB (`None` without a usable line).
    pub level_db: Option<f64>,
    /// Usable lines at least 6 dB above their floor.
    pub lines_above: usize,
}

/// Lines within this many carrier orders of a whole order are left out: the healthy lines
/// there are 40 to 50 dB above the floor, and their window's skirt (a Hann window's falls
/// as the cube of the distance in bins) reaches a few bins.
pub const WHOLE_ORDER_GAP: f64 = 0.1;
/// Level (dB) at or above which a family stands out of the noise.
pub const FAMILY_DB: f64 = 6.0;
/// Bins each side of a line for its floor.
const FLOOR_HALF_WIDTH: usize = 40;
/// Bins each side of a line left out of its floor.
const FLOOR_GAP: usize = 3;

/// Amplitude and floor of a line at `order`, or `None` beyond the spectrum.
pub fn line_amplitude(axis: OrderAxis, order: f64) -> Option<(f64, f64)> {
    let a = axis.amplitude;
    let u = order / axis.resolution;
    if u.is_nan() || u < 0.0 {
        return None;
    }
    let i = u.floor() as usize;
    if i + 1 >= a.len() {
        return None;
    }
    let amp = a[i].max(a[i + 1]);
    let lo = i.saturating_sub(FLOOR_HALF_WIDTH);
    let hi = (i + 1 + FLOOR_HALF_WIDTH).min(a.len() - 1);
    let mut v: Vec<f64> = (lo..=hi)
        .filter(|&k| k + FLOOR_GAP < i || k > i + 1 + FLOOR_GAP)
        .map(|k| a[k])
        .collect();
    if v.len() < 8 {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let floor = v[v.len() / 2] / std::f64::consts::LN_2.sqrt();
    Some((amp, floor))
}

fn db(power: f64, noise: f64) -> f64 {
    if noise > 0.0 {
        10.0 * (power / (1.5 * noise)).log10()
    } else if power > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

/// The level of the family `family` whose lines are `(name, carrier order, Hz)`, in the
/// spectrum `axis` called `spectrum`.
pub fn family_level(family: &str, spectrum: &str, axis: OrderAxis, lines: &[Line]) -> FamilyLevel {
    levels(family, spectrum, axis, lines, true)
}

/// The levels of several fault families read in the same spectrum: each as
/// [`family_level`], and a line that another family also predicts (to within two bins)
/// is left out of both, since it cannot tell them apart.
pub fn family_levels(
    spectrum: &str,
    axis: OrderAxis,
    families: &[(String, Vec<Line>)],
) -> Vec<FamilyLevel> {
    let tol = 2.0 * axis.resolution;
    let mut all: Vec<(f64, usize)> = families
        .iter()
        .enumerate()
        .flat_map(|(k, (_, l))| l.iter().map(move |x| (x.1, k)))
        .collect();
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    let shared = |order: f64, k: usize| {
        let i = all.partition_point(|x| x.0 < order - tol);
        all[i..]
            .iter()
            .take_while(|x| x.0 <= order + tol)
            .any(|x| x.1 != k)
    };
    families
        .iter()
        .enumerate()
        .map(|(k, (name, lines))| {
            let own: Vec<(String, f64, f64)> =
                lines.iter().filter(|l| !shared(l.1, k)).cloned().collect();
            let mut f = family_level(name, spectrum, axis, &own);
            f.left_out += lines.len() - own.len();
            f
        })
        .collect()
}

/// [`family_level`] keeping the lines on whole carrier orders: the mesh family's own level.
pub fn whole_order_level(
    family: &str,
    spectrum: &str,
    axis: OrderAxis,
    lines: &[Line],
) -> FamilyLevel {
    levels(family, spectrum, axis, lines, false)
}

fn levels(
    family: &str,
    spectrum: &str,
    axis: OrderAxis,
    lines: &[Line],
    leave_whole: bool,
) -> FamilyLevel {
    let tol = if leave_whole {
        (2.0 * axis.resolution).max(WHOLE_ORDER_GAP)
    } else {
        -1.0
    };
    let mut out = Vec::new();
    let mut left_out = 0;
    let (mut p, mut q) = (0.0, 0.0);
    for (name, order, hz) in lines {
        if (order - order.round()).abs() <= tol {
            left_out += 1;
            continue;
        }
        match line_amplitude(axis, *order) {
            Some((a, f)) => {
                p += a * a;
                q += f * f;
                out.push(LineLevel {
                    name: name.clone(),
                    carrier_order: *order,
                    hz: *hz,
                    amplitude: a,
                    floor: f,
                    db: db(a * a, f * f).min(400.0),
                });
            }
            None => left_out += 1,
        }
    }
    out.sort_by(|a, b| b.db.total_cmp(&a.db));
    let lines_above = out.iter().filter(|l| l.db >= FAMILY_DB).count();
    FamilyLevel {
        family: family.to_string(),
        spectrum: spectrum.to_string(),
        level_db: (!out.is_empty()).then(|| db(p, q).min(400.0)),
        lines: out,
        left_out,
        lines_above,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_reads_near_zero_db_and_a_line_reads_its_level() {
        // Rayleigh "noise" bins from a deterministic sequence, one line of 10x the RMS.
        let mut state = 12345u64;
        let mut uni = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let n = 20000;
        let mut a: Vec<f64> = (0..n)
            .map(|_| (-2.0 * uni().ln()).sqrt() / std::f64::consts::SQRT_2)
            .collect();
        // Noise of unit RMS: E[A^2] = 1.
        let axis = OrderAxis {
            resolution: 0.01,
            amplitude: &a,
        };
        let lines: Vec<(String, f64, f64)> = (0..200)
            .map(|i| (format!("l{i}"), 0.505 + 0.9 * i as f64 + 0.3, 0.0))
            .collect();
        let f = family_level("noise", "order", axis, &lines);
        let level = f.level_db.unwrap();
        assert!(level.abs() < 0.8, "{level}");
        a[10_030] = 10.0;
        let axis = OrderAxis {
            resolution: 0.01,
            amplitude: &a,
        };
        let l = family_level("one", "order", axis, &[("x".into(), 100.305, 0.0)]);
        let d = l.lines[0].db;
        // 20 log10(10) - 10 log10(1.5) = 18.2 dB, with the floor's own scatter.
        assert!((d - 18.2).abs() < 1.5, "{d}");
        // A line on a whole order is left out.
        let w = family_level("whole", "order", axis, &[("w".into(), 100.0, 0.0)]);
        assert_eq!((w.left_out, w.level_db), (1, None));
    }
}
