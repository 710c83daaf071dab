//! Time-synchronous averages of a planetary gearbox recorded on the ring: the carrier's,
//! and the sun's and each planet's by windowing around the planets' passes (McFadden
//! 1991, "A technique for calculating the time domain averages of the vibration of the
//! individual planet gears and the sun gear in an epicyclic gearbox", JSV 144).
//!
//! The signal is first resampled on the carrier's angle at `m` samples per mesh cycle
//! (`Z_r m` per carrier turn), so grid point `j` is at mesh phase `j / m` cycles.
//!
//! - **Carrier (and ring).** Grid point `j` falls in bucket `j mod Z_r m` of one carrier
//!   turn; each bucket is the mean of its points. A ring tooth is fixed in space, so its
//!   damage repeats once per carrier turn for each planet that meets it.
//! - **Planet `p`.** The sensor hears planet `p` best while it passes. A Hann window of a
//!   full width of `1 / n` turn, centred on the pass (the `n` windows of equally spaced
//!   planets add up to one), weights each point; the planet meets the ring at tooth
//!   `Z_r theta_c` (mesh cycles) of its own turn relative to the carrier, so the point
//!   falls in bucket `j mod Z_p m` of planet `p`'s average (one planet turn relative to
//!   the carrier, `Z_p` mesh cycles). Each bucket is the weighted mean of its points.
//! - **Sun.** The sun tooth meeting planet `p` is at `Z_r theta_c - Z_s psi_p / 2 pi`
//!   mesh cycles of the sun's turn relative to the carrier (`Z_s` cycles), so every
//!   planet's windowed points add to one sun average, planet `p`'s shifted by
//!   `Z_s psi_p / 2 pi` cycles (rounded to the grid).
//!
//! The passes are found from the signal ([`pass_phase`]): the planets' passes modulate
//! the mesh vibration's amplitude, and the pattern of their angles `psi_p` is fitted to
//! the envelope of the carrier average. Without a once-per-turn reference on the
//! carrier the numbering of equally spaced planets is defined up to a cyclic shift:
//! planet 1 is the one that passes the sensor nearest the record's zero angle.

use rustfft::num_complex::Complex64 as C64;
use rustfft::FftPlanner;
use serde::Serialize;

use super::resample::AngleGrid;

const TAU: f64 = std::f64::consts::TAU;

/// The synchronous averages.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Averages {
    /// Samples per mesh cycle `m`.
    pub samples_per_mesh: usize,
    /// Carrier turns averaged.
    pub carrier_turns: f64,
    /// One carrier turn, `Z_r m` samples.
    pub carrier: Vec<f64>,
    /// One turn of the sun relative to the carrier, `Z_s m` samples.
    pub sun: Vec<f64>,
    /// One turn of each planet relative to the carrier, `Z_p m` samples.
    pub planets: Vec<Vec<f64>>,
    /// Carrier angle (turns from the record's zero) at which planet 1 passes the sensor.
    pub pass_phase: f64,
    /// The least summed window weight of a bucket, relative to the mean, over the sun's
    /// and planets' averages: how evenly the passes covered their turns (0 = a bucket
    /// was never seen).
    pub coverage: f64,
}

/// Teeth and planet angles for the averages.
#[derive(Debug, Clone)]
pub struct Layout {
    /// `Z_s`.
    pub sun: u32,
    /// `Z_p`.
    pub planet: u32,
    /// `Z_r`.
    pub ring: u32,
    /// Planet angles `psi_p`, rad.
    pub planet_angles: Vec<f64>,
}

/// The carrier average alone: bucket `j mod Z_r m` of one turn.
fn carrier_average(grid: &AngleGrid, layout: &Layout, m: usize) -> Vec<f64> {
    let len = layout.ring as usize * m;
    let j0 = (grid.first * grid.spr as f64).round() as i64;
    turn_average(grid.values.len(), j0, len, |j| grid.values[j])
}

/// The average over turns of `value(j)` at the grid points `j < count`: point `j` falls in
/// bucket `(j0 + j) mod len` (`len` points per turn); an empty bucket is 0.
fn turn_average(count: usize, j0: i64, len: usize, value: impl Fn(usize) -> f64) -> Vec<f64> {
    let mut sum = vec![0.0; len];
    let mut hits = vec![0.0; len];
    for j in 0..count {
        let b = (j0 + j as i64).rem_euclid(len as i64) as usize;
        sum[b] += value(j);
        hits[b] += 1.0;
    }
    sum.iter()
        .zip(&hits)
        .map(|(s, c)| if *c > 0.0 { s / c } else { 0.0 })
        .collect()
}

/// Carrier angle (turns, in `[0, 1)`) at which planet 1 passes the sensor, fitted to the
/// amplitude modulation of the carrier average `carrier` (one turn): the envelope of its
/// band of the first mesh harmonic (orders `Z_r / 2` to `3 Z_r / 2`) is correlated with
/// a train of Gaussian bumps (a sixth of the planet spacing wide) at the planets'
/// relative positions `-psi_p / 2 pi`; of the equally good fits of equally spaced
/// planets, the one nearest the zero angle is taken.
pub fn pass_phase(carrier: &[f64], layout: &Layout) -> f64 {
    let len = carrier.len();
    let n = layout.planet_angles.len().max(1);
    if len < 4 {
        return 0.0;
    }
    let zr = layout.ring as usize;
    let mut planner = FftPlanner::<f64>::new();
    let mut spec: Vec<C64> = carrier.iter().map(|v| C64::new(*v, 0.0)).collect();
    planner.plan_fft_forward(len).process(&mut spec);
    let (b0, b1) = ((zr / 2).max(1), (3 * zr / 2).min(len / 2));
    let mut band = vec![C64::new(0.0, 0.0); len];
    band[b0..=b1].copy_from_slice(&spec[b0..=b1]);
    planner.plan_fft_inverse(len).process(&mut band);
    let env: Vec<f64> = band.iter().map(|z| z.norm()).collect();
    let mean = env.iter().sum::<f64>() / len as f64;
    let env: Vec<f64> = env.iter().map(|e| e - mean).collect();
    let width = 1.0 / (6.0 * n as f64);
    let psi1 = layout.planet_angles.first().copied().unwrap_or(0.0);
    let template = |d: f64| -> f64 {
        layout
            .planet_angles
            .iter()
            .map(|psi| {
                let mut u = d + (psi - psi1) / TAU;
                u -= u.round();
                (-0.5 * (u / width).powi(2)).exp()
            })
            .sum()
    };
    // Correlation at every grid shift (len^2 / step: the template is cheap, a coarse
    // step then a fine one).
    let score = |delta: f64| -> f64 {
        let step = (len / 512).max(1);
        (0..len)
            .step_by(step)
            .map(|j| env[j] * template(j as f64 / len as f64 - delta))
            .sum()
    };
    let coarse = 720usize;
    let scores: Vec<f64> = (0..coarse)
        .map(|i| score(i as f64 / coarse as f64))
        .collect();
    let best = scores.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    // Equally good maxima (within 1 %): the one nearest zero.
    let mut chosen = 0.0;
    let mut nearest = f64::INFINITY;
    for i in 0..coarse {
        let (l, c, r) = (
            scores[(i + coarse - 1) % coarse],
            scores[i],
            scores[(i + 1) % coarse],
        );
        if c >= l && c >= r && c >= best - 0.01 * best.abs() {
            let mut d = i as f64 / coarse as f64;
            let den = l - 2.0 * c + r;
            if den < 0.0 {
                d += 0.5 * (l - r) / den / coarse as f64;
            }
            let dist = (d - d.round()).abs();
            if dist < nearest {
                nearest = dist;
                chosen = d.rem_euclid(1.0);
            }
        }
    }
    chosen
}

/// Each planet's pass window at every grid position of one carrier turn: a Hann window of
/// a full width of `1 / n` turn centred on the planet's pass (`pass - (psi_p - psi_1) /
/// 2 pi`), zero elsewhere; `[planet][j mod spr]`.
fn pass_windows(layout: &Layout, spr: usize, pass: f64) -> Vec<Vec<f64>> {
    let n = layout.planet_angles.len().max(1);
    let psi1 = layout.planet_angles.first().copied().unwrap_or(0.0);
    let half = 0.5 / n as f64;
    layout
        .planet_angles
        .iter()
        .map(|psi| {
            let centre = pass - (psi - psi1) / TAU;
            (0..spr)
                .map(|k| {
                    let mut u = k as f64 / spr as f64 - centre;
                    u -= u.round();
                    if u.abs() >= half {
                        0.0
                    } else {
                        (std::f64::consts::PI * u * n as f64).cos().powi(2)
                    }
                })
                .collect()
        })
        .collect()
}

/// The shift (grid points) of planet `psi`'s points in the sun's average:
/// `Z_s psi / 2 pi` mesh cycles.
fn sun_shift(layout: &Layout, psi: f64, m: usize) -> i64 {
    (f64::from(layout.sun) * psi / TAU * m as f64).round() as i64
}

/// The carrier, sun and planet averages of `grid` (the signal on the carrier's angle at
/// `Z_r m` samples per turn).
pub fn averages(grid: &AngleGrid, layout: &Layout, m: usize) -> Averages {
    let carrier = carrier_average(grid, layout, m);
    let pass = pass_phase(&carrier, layout);
    let n = layout.planet_angles.len();
    let (zs, zp) = (layout.sun as usize * m, layout.planet as usize * m);
    let j0 = (grid.first * grid.spr as f64).round() as i64;
    let spr = grid.spr as i64;
    let windows = pass_windows(layout, grid.spr, pass);
    let mut sun_sum = vec![0.0; zs];
    let mut sun_w = vec![0.0; zs];
    let mut planets = Vec::with_capacity(n);
    let mut least: f64 = f64::INFINITY;
    for (psi, window) in layout.planet_angles.iter().zip(&windows) {
        let shift = sun_shift(layout, *psi, m);
        let mut sum = vec![0.0; zp];
        let mut wsum = vec![0.0; zp];
        for (j, v) in grid.values.iter().enumerate() {
            let jj = j0 + j as i64;
            let w = window[jj.rem_euclid(spr) as usize];
            if w == 0.0 {
                continue;
            }
            let b = jj.rem_euclid(zp as i64) as usize;
            sum[b] += w * v;
            wsum[b] += w;
            let bs = (jj - shift).rem_euclid(zs as i64) as usize;
            sun_sum[bs] += w * v;
            sun_w[bs] += w;
        }
        least = least.min(relative_least(&wsum));
        planets.push(
            sum.iter()
                .zip(&wsum)
                .map(|(s, w)| if *w > 0.0 { s / w } else { 0.0 })
                .collect(),
        );
    }
    least = least.min(relative_least(&sun_w));
    let sun = sun_sum
        .iter()
        .zip(&sun_w)
        .map(|(s, w)| if *w > 0.0 { s / w } else { 0.0 })
        .collect();
    Averages {
        samples_per_mesh: m,
        carrier_turns: grid.values.len() as f64 / grid.spr as f64,
        carrier,
        sun,
        planets,
        pass_phase: pass,
        coverage: if least.is_finite() { least } else { 0.0 },
    }
}

fn relative_least(w: &[f64]) -> f64 {
    let mean = w.iter().sum::<f64>() / w.len().max(1) as f64;
    if mean > 0.0 {
        w.iter().cloned().fold(f64::INFINITY, f64::min) / mean
    } else {
        0.0
    }
}

/// `x` (one turn) with the DFT bins of the orders for which `remove` is true set to zero:
/// the residual and difference signals of the averages.
pub fn without_orders(x: &[f64], remove: impl Fn(usize) -> bool) -> Vec<f64> {
    let len = x.len();
    if len == 0 {
        return Vec::new();
    }
    let mut planner = FftPlanner::<f64>::new();
    let mut spec: Vec<C64> = x.iter().map(|v| C64::new(*v, 0.0)).collect();
    planner.plan_fft_forward(len).process(&mut spec);
    for (k, s) in spec.iter_mut().enumerate() {
        let order = k.min(len - k);
        if remove(order) {
            *s = C64::new(0.0, 0.0);
        }
    }
    planner.plan_fft_inverse(len).process(&mut spec);
    spec.iter().map(|z| z.re / len as f64).collect()
}

/// Which gear average a replay plays back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gear {
    /// The sun's average (heard through every planet's window).
    Sun,
    /// Planet `p`'s average (0-based; heard through its own window).
    Planet(usize),
}

/// What a sun or planet average `avg` (one turn of that gear, as [`averages`] builds it)
/// puts into the carrier average: the average played back at every grid point through
/// the planets' windows, as the sensor would hear it, then averaged over carrier turns
/// like the signal. A fault on the sun or a planet of a gear set whose tooth counts share
/// factors lands on few carrier angles and so shows in the carrier average too; this is
/// that share, which the ring's indicators take out.
pub fn carrier_share(
    grid: &AngleGrid,
    layout: &Layout,
    m: usize,
    pass: f64,
    avg: &[f64],
    gear: Gear,
) -> Vec<f64> {
    let (zs, zp) = (layout.sun as usize * m, layout.planet as usize * m);
    let j0 = (grid.first * grid.spr as f64).round() as i64;
    let spr = grid.spr as i64;
    let windows = pass_windows(layout, grid.spr, pass);
    let shifts: Vec<i64> = layout
        .planet_angles
        .iter()
        .map(|psi| sun_shift(layout, *psi, m))
        .collect();
    let len = layout.ring as usize * m;
    // Played back at every grid point, then averaged over carrier turns like the signal.
    turn_average(grid.values.len(), j0, len, |j| {
        let jj = j0 + j as i64;
        let k = jj.rem_euclid(spr) as usize;
        let mut v = 0.0;
        for (p, window) in windows.iter().enumerate() {
            if matches!(gear, Gear::Planet(q) if q != p) || window[k] == 0.0 {
                continue;
            }
            let b = match gear {
                Gear::Sun => (jj - shifts[p]).rem_euclid(zs as i64) as usize,
                Gear::Planet(_) => jj.rem_euclid(zp as i64) as usize,
            };
            v += window[k] * avg.get(b).copied().unwrap_or(0.0);
        }
        v
    })
}
