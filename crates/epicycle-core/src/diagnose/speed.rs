//! The sun's angle over a recording: from a tachometer channel, from a speed the user
//! knows, or estimated from the vibration itself.
//!
//! Everything downstream (order tracking, the synchronous averages, the family levels)
//! works on the shaft angle, so the speed may vary: drift, run-up or run-down.
//!
//! **Tacholess estimate** ([`estimate_angle`]), in three stages:
//! 1. *Ridge.* Short Hann spectra (about 20 mesh periods each); in each, the sun speed `f`
//!    in the search band that maximises the harmonic comb `sum_h A_h(h Z f)` over the
//!    first mesh harmonics (each harmonic's amplitudes divided by their median in its
//!    search band, so that a structural resonance under one harmonic does not take over).
//!    The frame estimates are median-filtered and integrated to an angle. The comb sees the
//!    mesh family as one hump, so this is robust and follows fast run-ups, but it is biased
//!    by the family's asymmetry (the planets' phasing keeps lines like `Z_r - 1` and
//!    `Z_r + 2`, not `Z_r` itself), by up to about `n / (2 Z_r)`.
//! 2. *Scale.* The signal resampled on that angle is nearly order-locked. The averaged
//!    order spectrum (blocks of 8 carrier turns) is matched against the lines the ring
//!    sensor's mesh family predicts present ([`crate::stiffness::phasing::ring_mesh_family`]):
//!    the scale of the angle that puts most amplitude on them removes the bias.
//! 3. *Phase.* The strongest predicted line near the first mesh harmonic is isolated in
//!    the angle domain (a band of half an order each side), and the drift of its phase
//!    from a pure order is the residual angle error, which is removed (twice).
//!
//! Stage 3 needs the stage-2 angle within half an order of the line over the record, and
//! stage 2 needs the lines to stand above the noise; where they do not, the estimate is
//! refused ([`SpeedError::FamilyNotFound`]) and a tachometer or an exact speed is needed.

use rustfft::num_complex::Complex64 as C64;
use rustfft::FftPlanner;
use serde::Serialize;
use thiserror::Error;

use super::resample;

/// Why no shaft angle can be had.
#[derive(Debug, Clone, PartialEq, Error, Serialize)]
pub enum SpeedError {
    /// The tachometer channel never changes level.
    #[error("tacho: the channel is constant ({value}): it carries no pulses")]
    FlatTacho {
        /// Its value.
        value: f64,
    },
    /// Too few pulses to give a speed.
    #[error("tacho: {found} pulse(s) found; at least 3 are needed (a pulse is a rise through the middle of the channel's range)")]
    TooFewPulses {
        /// Pulses found.
        found: usize,
    },
    /// Two successive pulse intervals differ too much: a missed or extra pulse.
    #[error("tacho: the interval before pulse {pulse} ({interval_s:.6} s) is {ratio:.2} times the one before it: a missed or spurious pulse, or a wrong channel (intervals may change by at most a factor 1.8 from one to the next)")]
    PulseGap {
        /// Index of the pulse (0-based).
        pulse: usize,
        /// The interval, s.
        interval_s: f64,
        /// Its ratio to the one before.
        ratio: f64,
    },
    /// The pulses per revolution are not positive and finite.
    #[error("pulses-per-rev: must be positive and finite, got {0}")]
    InvalidPulses(f64),
    /// The search band of the estimate is not `0 < low <= high`.
    #[error(
        "speed: the search band must satisfy 0 < low <= high, got {low} to {high} Hz of the sun"
    )]
    InvalidBand {
        /// Low end, Hz.
        low: f64,
        /// High end, Hz.
        high: f64,
    },
    /// The record is too short for the estimate.
    #[error("the record is too short to estimate the speed: {duration_s:.4} s, and at least {needed_s:.4} s ({turns} carrier turns at the lowest speed searched) are needed")]
    TooShort {
        /// Its duration, s.
        duration_s: f64,
        /// Least duration, s.
        needed_s: f64,
        /// Carrier turns that takes.
        turns: f64,
    },
    /// The mesh family does not stand out of the signal.
    #[error("the mesh family is not found in the signal ({what}): the speed cannot be estimated from it; give a tachometer channel (--tacho) or the exact speed")]
    FamilyNotFound {
        /// What was missing.
        what: String,
    },
}

/// The sun's angle over (part of) a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct AngleTrack {
    /// The first sample the angle covers (a tachometer covers only the span between its
    /// first and last pulse).
    pub start: usize,
    /// Sun angle, revolutions from an arbitrary zero, at samples `start ..`.
    pub sun_revs: Vec<f64>,
    /// How it was obtained, for the outputs.
    pub method: String,
}

impl AngleTrack {
    /// A constant sun speed (Hz) over `len` samples at `fs`.
    pub fn constant(sun_hz: f64, fs: f64, len: usize) -> AngleTrack {
        AngleTrack {
            start: 0,
            sun_revs: (0..len).map(|i| sun_hz * i as f64 / fs).collect(),
            method: format!("constant sun speed {:.6} rpm, as given", sun_hz * 60.0),
        }
    }

    /// Lowest, mean and highest sun speed, rpm: the speed averaged over each stretch of
    /// `window_revs` sun turns (one carrier turn is a fair choice: the angle's
    /// sample-to-sample noise does not count as speed).
    pub fn rpm_range(&self, fs: f64, window_revs: f64) -> (f64, f64, f64) {
        let r = &self.sun_revs;
        let n = r.len();
        if n < 2 {
            return (0.0, 0.0, 0.0);
        }
        let mean = (r[n - 1] - r[0]) * fs / (n - 1) as f64;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut i = 0;
        while i < n - 1 {
            let j = r.partition_point(|v| *v < r[i] + window_revs).min(n - 1);
            if j <= i {
                break;
            }
            let v = (r[j] - r[i]) * fs / (j - i) as f64;
            lo = lo.min(v);
            hi = hi.max(v);
            if j == n - 1 {
                break;
            }
            i = j;
        }
        if !lo.is_finite() {
            (lo, hi) = (mean, mean);
        }
        (lo * 60.0, mean * 60.0, hi * 60.0)
    }
}

/// The sun angle from a tachometer channel with `pulses_per_rev` pulses per turn of a
/// shaft that turns `sun_per_shaft` times slower than... precisely: the sun turns
/// `sun_per_shaft` revolutions per revolution of the tachometer's shaft (1 for a sun
/// tachometer, `(Z_s + Z_r) / Z_s` for one on the carrier).
///
/// A pulse is a rise through the middle of the channel's range after it has been below
/// 40 % of the range (hysteresis against noise); its instant is interpolated linearly
/// between the two samples around the crossing. The angle between pulses is the
/// monotone cubic (Fritsch-Carlson) interpolant through the pulse instants, so a
/// varying speed is followed smoothly; the track covers the samples from the first pulse
/// to the last.
///
/// # Errors
/// A constant channel, fewer than 3 pulses, or two successive intervals differing by
/// more than a factor 1.8 (a missed or spurious pulse).
pub fn tacho_angle(
    tacho: &[f64],
    fs: f64,
    pulses_per_rev: f64,
    sun_per_shaft: f64,
) -> Result<AngleTrack, SpeedError> {
    if !(pulses_per_rev.is_finite() && pulses_per_rev > 0.0) {
        return Err(SpeedError::InvalidPulses(pulses_per_rev));
    }
    let (lo, hi) = tacho
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        });
    if tacho.is_empty() || hi - lo <= 1e-12 * hi.abs().max(lo.abs()) || hi <= lo {
        return Err(SpeedError::FlatTacho {
            value: tacho.first().copied().unwrap_or(0.0),
        });
    }
    let mid = lo + 0.5 * (hi - lo);
    let arm = lo + 0.4 * (hi - lo);
    let mut armed = tacho[0] < arm;
    let mut edges: Vec<f64> = Vec::new();
    for i in 1..tacho.len() {
        let (a, b) = (tacho[i - 1], tacho[i]);
        if a < arm {
            armed = true;
        }
        if armed && a < mid && b >= mid {
            edges.push((i - 1) as f64 + (mid - a) / (b - a));
            armed = false;
        }
    }
    if edges.len() < 3 {
        return Err(SpeedError::TooFewPulses { found: edges.len() });
    }
    for k in 2..edges.len() {
        let (d0, d1) = (edges[k - 1] - edges[k - 2], edges[k] - edges[k - 1]);
        let ratio = d1 / d0;
        if !(1.0 / 1.8..=1.8).contains(&ratio) {
            return Err(SpeedError::PulseGap {
                pulse: k,
                interval_s: d1 / fs,
                ratio,
            });
        }
    }
    let revs: Vec<f64> = (0..edges.len())
        .map(|k| k as f64 / pulses_per_rev * sun_per_shaft)
        .collect();
    let start = edges[0].ceil() as usize;
    let end = edges[edges.len() - 1].floor() as usize;
    let at: Vec<f64> = (start..=end).map(|i| i as f64).collect();
    let sun_revs = pchip(&edges, &revs, &at);
    Ok(AngleTrack {
        start,
        sun_revs,
        method: format!(
            "tachometer: {} pulses at {pulses_per_rev} per turn of a shaft turning {:.6} sun turns",
            edges.len(),
            sun_per_shaft
        ),
    })
}

/// Monotone piecewise-cubic (Fritsch-Carlson) interpolation of `(x, y)` (strictly
/// increasing `x`, non-decreasing `y`) at `at`, held linear with the end slopes beyond.
/// Written here: a dozen lines, and no crate of the field offers it alone.
pub(crate) fn pchip(x: &[f64], y: &[f64], at: &[f64]) -> Vec<f64> {
    let n = x.len();
    let h: Vec<f64> = (0..n - 1).map(|i| x[i + 1] - x[i]).collect();
    let s: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    let mut d = vec![0.0; n];
    d[0] = s[0];
    d[n - 1] = s[n - 2];
    for i in 1..n - 1 {
        if s[i - 1] * s[i] <= 0.0 {
            d[i] = 0.0;
        } else {
            let (w1, w2) = (2.0 * h[i] + h[i - 1], h[i] + 2.0 * h[i - 1]);
            d[i] = (w1 + w2) / (w1 / s[i - 1] + w2 / s[i]);
        }
    }
    let mut k = 0usize;
    at.iter()
        .map(|&t| {
            if t <= x[0] {
                return y[0] + d[0] * (t - x[0]);
            }
            if t >= x[n - 1] {
                return y[n - 1] + d[n - 1] * (t - x[n - 1]);
            }
            while k + 2 < n && x[k + 1] < t {
                k += 1;
            }
            while k > 0 && x[k] > t {
                k -= 1;
            }
            let u = (t - x[k]) / h[k];
            let (u2, u3) = (u * u, u * u * u);
            let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
            let h10 = u3 - 2.0 * u2 + u;
            let h01 = -2.0 * u3 + 3.0 * u2;
            let h11 = u3 - u2;
            h00 * y[k] + h10 * h[k] * d[k] + h01 * y[k + 1] + h11 * h[k] * d[k + 1]
        })
        .collect()
}

/// What the tacholess estimate needs of the gearbox.
#[derive(Debug, Clone)]
pub struct EstimateSetup {
    /// Mesh cycles per sun turn (`Z_r Z_s / (Z_s + Z_r)`).
    pub mesh_per_sun: f64,
    /// Carrier turns per sun turn.
    pub carrier_per_sun: f64,
    /// Ring teeth `Z_r`: the mesh order per carrier turn.
    pub ring_teeth: u32,
    /// The carrier orders of the ring sensor's mesh family that the planets' phasing
    /// lets through, for the first three mesh harmonics, with their planet sums.
    pub present_orders: Vec<(i64, f64)>,
    /// The spacing of those lines, carrier orders (`n` for equally spaced planets, 1
    /// otherwise).
    pub line_spacing: f64,
}

/// The sun angle estimated from the vibration `x` alone (module documentation), the sun
/// speed searched in `[low_hz, high_hz]`.
///
/// # Errors
/// A bad band, a record shorter than 16 carrier turns at the lowest speed (or too short
/// for the ridge's frames), or a mesh family that does not stand out.
pub fn estimate_angle(
    x: &[f64],
    fs: f64,
    setup: &EstimateSetup,
    low_hz: f64,
    high_hz: f64,
) -> Result<AngleTrack, SpeedError> {
    if !(low_hz.is_finite() && high_hz.is_finite() && low_hz > 0.0 && low_hz <= high_hz) {
        return Err(SpeedError::InvalidBand {
            low: low_hz,
            high: high_hz,
        });
    }
    let duration = x.len() as f64 / fs;
    let turns = 16.0;
    let needed = turns / (low_hz * setup.carrier_per_sun);
    if duration < needed {
        return Err(SpeedError::TooShort {
            duration_s: duration,
            needed_s: needed,
            turns,
        });
    }
    let coarse = ridge(x, fs, setup, low_hz, high_hz)?;
    // Stages 2 and 3 resample the signal on a grid of `estimate_spr` points per carrier
    // turn, coarser than the time samples: what lies above the grid's Nyquist order at the
    // lowest speed searched is filtered out first. Unfiltered, the mesh harmonics above it
    // folded into the first harmonic's band as a phase modulation that stage 3 took for
    // angle error and wrote into every line: a healthy record then read a sun fault
    // family of 15 dB (the paper's gearbox at 1800 rpm, 25.6 kHz).
    let grid_hz = estimate_spr(setup) as f64 * low_hz * setup.carrier_per_sun;
    let filtered;
    let x = if grid_hz < fs {
        filtered = crate::signal::low_pass(x, fs, 0.45 * grid_hz).map_err(|e| {
            SpeedError::FamilyNotFound {
                what: e.to_string(),
            }
        })?;
        &filtered[..]
    } else {
        x
    };
    let scaled = rescale(x, setup, coarse)?;
    let mut track = scaled;
    for _ in 0..2 {
        track = refine_phase(x, setup, track)?;
    }
    // The last correction is least sure within the band-pass's reach of the ends: those
    // stretches are left out of the track.
    let crop = 2.0 / (0.45 * setup.line_spacing) / setup.carrier_per_sun;
    let r = &track.sun_revs;
    let (first, last) = (r[0], r[r.len() - 1]);
    let a = r.partition_point(|v| *v < first + crop);
    let b = r.partition_point(|v| *v <= last - crop);
    if b > a + 1 {
        track.sun_revs = track.sun_revs[a..b].to_vec();
        track.start += a;
    }
    let (lo, mean, hi) = track.rpm_range(fs, 1.0 / setup.carrier_per_sun);
    track.method = format!(
        "estimated from the signal (mesh-harmonic ridge, family scale, phase of the strongest mesh-family line): sun {lo:.1} to {hi:.1} rpm, mean {mean:.3} rpm"
    );
    Ok(track)
}

/// Stage 1: the harmonic-comb ridge, integrated to an angle.
fn ridge(
    x: &[f64],
    fs: f64,
    setup: &EstimateSetup,
    low_hz: f64,
    high_hz: f64,
) -> Result<AngleTrack, SpeedError> {
    let zm = setup.mesh_per_sun;
    // About 20 mesh periods at the lowest speed, at most a quarter of the record.
    let want = (20.0 / (low_hz * zm) * fs).clamp(64.0, x.len() as f64 / 4.0);
    let mut seg = 1usize;
    while (seg * 2) as f64 <= want {
        seg *= 2;
    }
    if seg < 64 {
        return Err(SpeedError::TooShort {
            duration_s: x.len() as f64 / fs,
            needed_s: 256.0 / fs,
            turns: 0.0,
        });
    }
    let sg =
        crate::signal::spectrogram(x, fs, seg, 0.5).map_err(|e| SpeedError::FamilyNotFound {
            what: e.to_string(),
        })?;
    let df = fs / seg as f64;
    let nyq = fs / 2.0;
    let harmonics = ((0.9 * nyq / (high_hz * zm)).floor() as usize).clamp(1, 5);
    // Candidate sun speeds, fine enough for a quarter bin at the highest harmonic.
    let step = df / (4.0 * harmonics as f64 * zm);
    let count = (((high_hz - low_hz) / step).ceil() as usize).max(1) + 1;
    let grid: Vec<f64> = (0..count)
        .map(|i| low_hz + (high_hz - low_hz) * i as f64 / (count - 1).max(1) as f64)
        .collect();
    let amp_at = |a: &[f64], f: f64| {
        let u = f / df;
        let i = u.floor() as usize;
        if i + 1 >= a.len() {
            return 0.0;
        }
        let t = u - i as f64;
        a[i] * (1.0 - t) + a[i + 1] * t
    };
    // Each frame's comb scores, scaled to its best, and the ridge through them that
    // collects the most score with the speed changing by at most 2 % of the top of the
    // band from one frame to the next (dynamic programming): a frame where noise or a
    // subharmonic wins locally does not pull the ridge away.
    let mut times = Vec::with_capacity(sg.time_s.len());
    let mut frames: Vec<Vec<f64>> = Vec::with_capacity(sg.time_s.len());
    for (t, a) in sg.time_s.iter().zip(&sg.amplitude) {
        let mut norm = Vec::with_capacity(harmonics);
        for h in 1..=harmonics {
            let (f0, f1) = (
                h as f64 * zm * low_hz * 0.95,
                h as f64 * zm * high_hz * 1.05,
            );
            let (i0, i1) = (
                (f0 / df) as usize,
                ((f1 / df).ceil() as usize).min(a.len() - 1),
            );
            let mut v: Vec<f64> = a[i0.min(i1)..=i1].to_vec();
            v.sort_by(f64::total_cmp);
            let med = v.get(v.len() / 2).copied().unwrap_or(0.0);
            norm.push(if med > 0.0 { 1.0 / med } else { 0.0 });
        }
        let score = |f: f64| -> f64 {
            (1..=harmonics)
                .map(|h| amp_at(a, h as f64 * zm * f) * norm[h - 1])
                .sum()
        };
        let mut scores: Vec<f64> = grid.iter().map(|&f| score(f)).collect();
        let top = scores.iter().cloned().fold(0.0, f64::max);
        if top > 0.0 {
            scores.iter_mut().for_each(|v| *v /= top);
        }
        times.push(*t);
        frames.push(scores);
    }
    if times.is_empty() {
        return Err(SpeedError::FamilyNotFound {
            what: "no spectrogram frame".into(),
        });
    }
    let reach = ((0.02 * high_hz / (grid[1.min(grid.len() - 1)] - grid[0]).max(1e-300)).ceil()
        as usize)
        .max(1);
    let g = grid.len();
    let mut value = frames[0].clone();
    let mut from: Vec<Vec<u32>> = Vec::with_capacity(frames.len());
    from.push((0..g as u32).collect());
    for f in frames.iter().skip(1) {
        let mut next = vec![0.0; g];
        let mut back = vec![0u32; g];
        for i in 0..g {
            let (a, b) = (i.saturating_sub(reach), (i + reach).min(g - 1));
            let (mut bj, mut bv) = (i, f64::NEG_INFINITY);
            for (j, v) in value.iter().enumerate().take(b + 1).skip(a) {
                if *v > bv {
                    bv = *v;
                    bj = j;
                }
            }
            next[i] = bv + f[i];
            back[i] = bj as u32;
        }
        value = next;
        from.push(back);
    }
    let mut i = value
        .iter()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |(bi, bv), (k, v)| {
            if *v > bv {
                (k, *v)
            } else {
                (bi, bv)
            }
        })
        .0;
    let mut path = vec![0usize; frames.len()];
    for t in (0..frames.len()).rev() {
        path[t] = i;
        i = from[t][i] as usize;
    }
    // Each frame's point refined by a parabola through its scores.
    let med: Vec<f64> = path
        .iter()
        .zip(&frames)
        .map(|(&k, sc)| {
            let mut f = grid[k];
            if k > 0 && k + 1 < g {
                let (l, c, r) = (sc[k - 1], sc[k], sc[k + 1]);
                let den = l - 2.0 * c + r;
                if den < 0.0 {
                    f += (0.5 * (l - r) / den).clamp(-1.0, 1.0) * (grid[1] - grid[0]);
                }
            }
            f
        })
        .collect();
    // Averaged over about one carrier turn: a fault modulates the mesh family faster
    // than that, and each frame sees another phase of it.
    let hop = if times.len() > 1 {
        times[1] - times[0]
    } else {
        1.0
    };
    let reach = ((0.5 / (low_hz * setup.carrier_per_sun)) / hop).round() as usize;
    let med: Vec<f64> = (0..med.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(reach), (i + reach + 1).min(med.len()));
            med[a..b].iter().sum::<f64>() / (b - a) as f64
        })
        .collect();
    let sun_revs = integrate_speed(&times, &med, fs, x.len());
    Ok(AngleTrack {
        start: 0,
        sun_revs,
        method: String::new(),
    })
}

/// The angle (revolutions) at every sample from speeds (Hz) at instants `times` (s),
/// interpolated monotonically and held constant beyond the ends.
fn integrate_speed(times: &[f64], speeds: &[f64], fs: f64, len: usize) -> Vec<f64> {
    let at: Vec<f64> = (0..len).map(|i| i as f64 / fs).collect();
    let f = if times.len() >= 2 {
        let mut v = pchip(times, speeds, &at);
        for (t, s) in at.iter().zip(v.iter_mut()) {
            if *t <= times[0] {
                *s = speeds[0];
            } else if *t >= times[times.len() - 1] {
                *s = speeds[speeds.len() - 1];
            }
        }
        v
    } else {
        vec![speeds[0]; len]
    };
    let mut revs = Vec::with_capacity(len);
    let mut acc = 0.0;
    for i in 0..len {
        if i > 0 {
            acc += 0.5 * (f[i - 1] + f[i]) / fs;
        }
        revs.push(acc);
    }
    revs
}

/// Samples per carrier turn for the estimate's angle-domain work: 8 per mesh cycle.
fn estimate_spr(setup: &EstimateSetup) -> usize {
    8 * setup.ring_teeth as usize
}

/// Stage 2: the scale of the angle that aligns the averaged order spectrum with the
/// predicted family lines.
fn rescale(x: &[f64], setup: &EstimateSetup, coarse: AngleTrack) -> Result<AngleTrack, SpeedError> {
    let spr = estimate_spr(setup);
    let carrier: Vec<f64> = coarse
        .sun_revs
        .iter()
        .map(|r| r * setup.carrier_per_sun)
        .collect();
    let y = resample::to_angle(&x[coarse.start..], &carrier, spr).values;
    let block = 8 * spr;
    if y.len() < block {
        return Err(SpeedError::FamilyNotFound {
            what: "fewer than 8 carrier turns".into(),
        });
    }
    // Averaged amplitude spectrum over blocks of 8 turns (bin = 1/8 order).
    let mut planner = FftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(block);
    let w: Vec<f64> = (0..block)
        .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / block as f64).cos())
        .collect();
    let mut avg = vec![0.0; block / 2];
    let mut blocks = 0usize;
    let mut buf = vec![C64::new(0.0, 0.0); block];
    for start in (0..=y.len() - block).step_by(block / 2) {
        for (b, (v, wi)) in buf.iter_mut().zip(y[start..start + block].iter().zip(&w)) {
            *b = C64::new(v * wi, 0.0);
        }
        fft.process(&mut buf);
        for (a, b) in avg.iter_mut().zip(&buf) {
            *a += b.norm();
        }
        blocks += 1;
    }
    avg.iter_mut().for_each(|a| *a /= blocks as f64);
    let per_order = 8.0; // bins per order
    let amp = |o: f64| {
        let u = o * per_order;
        let i = u.floor() as usize;
        if i + 1 >= avg.len() {
            return 0.0;
        }
        let t = u - i as f64;
        avg[i] * (1.0 - t) + avg[i + 1] * t
    };
    let lines: Vec<f64> = setup
        .present_orders
        .iter()
        .filter(|(o, _)| *o > 0 && (*o as f64) * 1.06 < 0.5 * spr as f64)
        .map(|(o, _)| *o as f64)
        .collect();
    if lines.is_empty() {
        return Err(SpeedError::FamilyNotFound {
            what: "no predicted line below the angular Nyquist order".into(),
        });
    }
    let top = lines.iter().cloned().fold(0.0, f64::max);
    let span = 0.06;
    let step = 0.1 / (per_order * top);
    let count = (2.0 * span / step).ceil() as usize + 1;
    let mut best = (1.0, f64::NEG_INFINITY);
    let mut scores = Vec::with_capacity(count);
    for i in 0..count {
        let s = 1.0 - span + i as f64 * step;
        let score: f64 = lines.iter().map(|o| amp(o * s)).sum();
        scores.push(score);
        if score > best.1 {
            best = (s, score);
        }
    }
    // The aligned comb must stand out of the scores of the other scales.
    let mut sorted = scores.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    if best.1.is_nan() || best.1 <= 2.0 * median {
        return Err(SpeedError::FamilyNotFound {
            what: format!(
                "the best alignment of the predicted lines carries {:.2} times the median alignment, less than 2",
                best.1 / median.max(f64::MIN_POSITIVE)
            ),
        });
    }
    // The ridge's bias is at most about half the lines' spacing over the mesh order, so
    // an alignment further from its speed than that (and half a per cent for the ridge's
    // own scatter) is another comb's, not the mesh family's: on damaged records whose
    // sidebands pass the test above, such locks were 3.6 to 3.8 % off and named the wrong
    // components, where the right ones lie within 0.3 %.
    let bias = setup.line_spacing / (2.0 * f64::from(setup.ring_teeth));
    if (best.0 - 1.0).abs() > bias + 0.005 {
        return Err(SpeedError::FamilyNotFound {
            what: format!(
                "the predicted lines align best {:.2} % from the ridge's speed, more than the ridge's bias can be ({:.2} %)",
                100.0 * (best.0 - 1.0),
                100.0 * (bias + 0.005)
            ),
        });
    }
    // The lines sit at o / (1 + e) on the coarse angle, so the true angle is s times it.
    let s = best.0;
    Ok(AngleTrack {
        start: coarse.start,
        sun_revs: coarse.sun_revs.iter().map(|r| r * s).collect(),
        method: String::new(),
    })
}

/// Stage 3: the phase of the strongest predicted line near the first mesh harmonic
/// corrects the angle.
fn refine_phase(
    x: &[f64],
    setup: &EstimateSetup,
    track: AngleTrack,
) -> Result<AngleTrack, SpeedError> {
    let spr = estimate_spr(setup);
    let carrier: Vec<f64> = track
        .sun_revs
        .iter()
        .map(|r| r * setup.carrier_per_sun)
        .collect();
    let grid = resample::to_angle(&x[track.start..], &carrier, spr);
    let y = &grid.values;
    let m = y.len();
    let mut planner = FftPlanner::<f64>::new();
    let mut spec: Vec<C64> = y.iter().map(|v| C64::new(*v, 0.0)).collect();
    planner.plan_fft_forward(m).process(&mut spec);
    let turns = m as f64 / spr as f64;
    let zr = i64::from(setup.ring_teeth);
    // The strongest predicted line of the first harmonic's family (orders within n of Z_r).
    let bin = |o: f64| (o * turns).round() as usize;
    let candidates: Vec<i64> = setup
        .present_orders
        .iter()
        .map(|(o, _)| *o)
        .filter(|o| (o - zr).abs() <= zr / 2 && *o > 0)
        .collect();
    let strength = |o: i64| {
        let b = bin(o as f64);
        (b.saturating_sub(1)..=(b + 1).min(m / 2))
            .map(|k| spec[k].norm())
            .fold(0.0, f64::max)
    };
    let Some(&line) = candidates
        .iter()
        .max_by(|a, b| strength(**a).total_cmp(&strength(**b)))
    else {
        return Err(SpeedError::FamilyNotFound {
            what: "no predicted line near the first mesh harmonic".into(),
        });
    };
    let o = line as f64;
    // The band: up to nearly half the spacing of the present lines each side (they are `n`
    // orders apart for equally spaced planets), so that a local speed error of up to that
    // over the order leaves the line inside it.
    let half = setup.line_spacing * 0.45;
    let (b0, b1) = (bin(o - half), bin(o + half));
    let mut band = vec![C64::new(0.0, 0.0); m];
    let top = b1.min(m / 2);
    if b0 <= top {
        band[b0..=top].copy_from_slice(&spec[b0..=top]);
    }
    planner.plan_fft_inverse(m).process(&mut band);
    // Phase drift from the pure order: delta(theta) = -(phi - 2 pi o theta) / (2 pi o).
    let tau = std::f64::consts::TAU;
    let mut delta = Vec::with_capacity(m);
    let mut prev = 0.0f64;
    let mut unwrap = 0.0f64;
    for (j, z) in band.iter().enumerate() {
        let theta = j as f64 / spr as f64;
        let raw = z.arg() - tau * o * (theta - theta.floor());
        let mut d = raw + unwrap;
        while d - prev > std::f64::consts::PI {
            d -= tau;
            unwrap -= tau;
        }
        while d - prev < -std::f64::consts::PI {
            d += tau;
            unwrap += tau;
        }
        prev = d;
        delta.push(-d / (tau * o));
    }
    // The band-pass is circular: within about two reciprocal bandwidths of the record's
    // ends its phase is not the line's. There the correction goes on along the straight
    // line through its values over the next stretch inside.
    let edge = ((2.0 / half) * spr as f64).ceil() as usize;
    if 4 * edge + 2 < m {
        let slope0 = (delta[2 * edge] - delta[edge]) / edge as f64;
        let slope1 = (delta[m - 1 - edge] - delta[m - 1 - 2 * edge]) / edge as f64;
        let (a, b) = (delta[edge], delta[m - 1 - edge]);
        for (j, d) in delta.iter_mut().enumerate().take(edge) {
            *d = a - slope0 * (edge - j) as f64;
        }
        for (k, d) in delta[m - edge..].iter_mut().enumerate() {
            *d = b + slope1 * (k + 1) as f64;
        }
    }
    // Remove the mean (the angle's zero is arbitrary) and correct every sample's angle.
    let mean = delta.iter().sum::<f64>() / m as f64;
    let grid_angles: Vec<f64> = (0..m).map(|j| grid.first + j as f64 / spr as f64).collect();
    let corr = pchip(
        &grid_angles,
        &delta.iter().map(|d| d - mean).collect::<Vec<_>>(),
        &carrier,
    );
    let sun_revs: Vec<f64> = carrier
        .iter()
        .zip(&corr)
        .map(|(c, d)| (c - d) / setup.carrier_per_sun)
        .collect();
    if sun_revs.windows(2).any(|w| w[1].is_nan() || w[1] <= w[0]) {
        return Err(SpeedError::FamilyNotFound {
            what: "the phase of the mesh-family line does not give an increasing angle".into(),
        });
    }
    Ok(AngleTrack {
        start: track.start,
        sun_revs,
        method: String::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper gearbox's estimate set-up by hand: Z_s = 23, Z_r = 73, three equally
    /// spaced planets, the ring-sensor lines the sequential phasing lets through.
    fn setup() -> EstimateSetup {
        let carrier_per_sun = 23.0 / 96.0;
        EstimateSetup {
            mesh_per_sun: 73.0 * carrier_per_sun,
            carrier_per_sun,
            ring_teeth: 73,
            present_orders: [69, 72, 75, 78, 141, 144, 147, 150]
                .iter()
                .map(|&o| (o, 1.0))
                .collect(),
            line_spacing: 3.0,
        }
    }

    /// The present lines at 25 Hz of the sun over 20 carrier turns, and a coarse angle of
    /// a sun speed `1 + e` times the truth.
    fn record(e: f64) -> (Vec<f64>, AngleTrack) {
        let s = setup();
        let (fs, sun_hz) = (25_600.0, 25.0);
        let len = (20.0 / (sun_hz * s.carrier_per_sun) * fs) as usize;
        let x = (0..len)
            .map(|i| {
                let carrier = sun_hz * s.carrier_per_sun * i as f64 / fs;
                s.present_orders
                    .iter()
                    .map(|(o, _)| (std::f64::consts::TAU * *o as f64 * carrier).cos())
                    .sum()
            })
            .collect();
        let coarse = AngleTrack {
            start: 0,
            sun_revs: (0..len)
                .map(|i| (1.0 + e) * sun_hz * i as f64 / fs)
                .collect(),
            method: String::new(),
        };
        (x, coarse)
    }

    #[test]
    fn the_scale_corrects_a_coarse_speed_within_the_ridges_bias() {
        let (x, coarse) = record(0.01);
        let scaled = rescale(&x, &setup(), coarse).expect("a 1 % error is within the bias");
        let r = &scaled.sun_revs;
        let speed = (r[r.len() - 1] - r[0]) / ((r.len() - 1) as f64 / 25_600.0);
        assert!((speed / 25.0 - 1.0).abs() < 2e-4, "{speed} Hz");
    }

    #[test]
    fn an_alignment_further_than_the_ridges_bias_is_refused() {
        // The lines align cleanly (the comb's ratio is large), but 3.8 % from the coarse
        // speed: more than the ridge can be off (3 / 146 + 0.5 % = 2.55 %).
        let (x, coarse) = record(0.04);
        match rescale(&x, &setup(), coarse) {
            Err(SpeedError::FamilyNotFound { what }) => {
                assert!(what.contains("more than the ridge's bias"), "{what}")
            }
            other => panic!("not refused: {other:?}"),
        }
    }
}
