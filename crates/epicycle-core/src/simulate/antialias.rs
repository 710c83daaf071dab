//! The recorder's anti-aliasing filter, applied to the steps of the mesh forces.
//!
//! A rectangular mesh stiffness switches instantly, so the ring-planet mesh forces the
//! sensor hears jump at every switch, and their spectrum falls only as `1 / k` over the
//! mesh harmonics `k`. Sampled as they are, the harmonics above the Nyquist frequency fold
//! back into the band: on the paper's gearbox at 1800 rpm and 25.6 kHz, the 48th mesh
//! harmonic (25,185 Hz) reappears at 415.0 Hz, 0.018 m/s² and 30 dB above the noise, a line
//! no accelerometer behind a data acquisition system records (every such system low-passes
//! the signal before sampling it). Near planet fault-family orders these aliases read as
//! faults.
//!
//! The record here is what a delta-sigma acquisition (the common kind) gives: the signal
//! through a linear-phase low-pass with its cut-off at [`CUTOFF`] times the sample rate,
//! then sampled. The smooth part of each mesh force (the stiffness state times a
//! deflection that varies slowly against the samples) is sampled as it is; each jump, at
//! its exact instant `t0` and of size `df`, is replaced by the filter's step response: the
//! samples within [`HALF_WIDTH`] samples of `t0` receive `df (B(t - t0) - H(t - t0))`, `B`
//! the band-limited step (the integral of the filter's impulse response) and `H` the unit
//! step the plain samples hold. This is the band-limited step method of sound synthesis
//! (Stilson & Smith 1996, "Alias-free digital synthesis of classic analog waveforms").
//! Written here since no crate of the field provides it for arbitrary jump instants.

/// Cut-off of the low-pass (its −6 dB point), as a fraction of the sample rate.
pub const CUTOFF: f64 = 0.45;
/// Half-length of the filter, samples.
pub const HALF_WIDTH: usize = 32;
/// Table points per sample.
const PHASES: usize = 256;

/// The band-limited step `B(u)`, `u` in samples, tabulated on `[-HALF_WIDTH, HALF_WIDTH]`.
#[derive(Debug, Clone)]
pub struct BandLimitedStep {
    table: Vec<f64>,
}

impl Default for BandLimitedStep {
    fn default() -> Self {
        Self::new()
    }
}

impl BandLimitedStep {
    /// The step of a windowed-sinc low-pass (Blackman window, about 74 dB of stopband
    /// attenuation) at [`CUTOFF`], normalised to rise from 0 to 1.
    pub fn new() -> Self {
        let half = HALF_WIDTH as f64;
        let points = 2 * HALF_WIDTH * PHASES;
        let du = 1.0 / PHASES as f64;
        let kernel = |u: f64| {
            let x = u / half;
            let w = 0.42
                + 0.5 * (std::f64::consts::PI * x).cos()
                + 0.08 * (2.0 * std::f64::consts::PI * x).cos();
            let a = 2.0 * CUTOFF * u;
            let sinc = if a == 0.0 {
                1.0
            } else {
                (std::f64::consts::PI * a).sin() / (std::f64::consts::PI * a)
            };
            2.0 * CUTOFF * sinc * w
        };
        // The integral by Simpson's rule on each table interval.
        let mut table = Vec::with_capacity(points + 1);
        let mut acc = 0.0;
        table.push(0.0);
        for i in 0..points {
            let a = -half + i as f64 * du;
            acc += du / 6.0 * (kernel(a) + 4.0 * kernel(a + 0.5 * du) + kernel(a + du));
            table.push(acc);
        }
        let total = acc;
        table.iter_mut().for_each(|v| *v /= total);
        BandLimitedStep { table }
    }

    /// `B(u) - H(u)`: what a sample `u` samples after a unit jump (negative before it) must
    /// receive; zero beyond the filter's half-length.
    pub fn residual(&self, u: f64) -> f64 {
        let half = HALF_WIDTH as f64;
        let step = if u >= 0.0 { 1.0 } else { 0.0 };
        if !(u > -half && u < half) {
            return 0.0;
        }
        let x = (u + half) * PHASES as f64;
        let i = (x.floor() as usize).min(self.table.len() - 2);
        let f = x - i as f64;
        self.table[i] * (1.0 - f) + self.table[i + 1] * f - step
    }

    /// Adds the band-limited form of a jump of `df` at sample time `t0` (in samples, from
    /// the first sample) to `series`.
    pub fn add_jump(&self, series: &mut [f64], t0: f64, df: f64) {
        if series.is_empty() || !t0.is_finite() {
            return;
        }
        let half = HALF_WIDTH as f64;
        let lo = (t0 - half).ceil().max(0.0) as usize;
        let hi = ((t0 + half).floor().max(0.0) as usize).min(series.len() - 1);
        for (i, v) in series.iter_mut().enumerate().take(hi + 1).skip(lo) {
            *v += df * self.residual(i as f64 - t0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square wave sampled plainly aliases; with its jumps band-limited, the content left
    /// at the alias frequencies is below the filter's stopband, while the in-band harmonics
    /// keep their amplitude.
    #[test]
    fn a_band_limited_square_wave_has_no_aliases() {
        let fs = 25_600.0;
        let f0 = 524.6875; // the paper's mesh frequency at 1800 rpm
        let n = 1 << 15;
        let duty = 0.37;
        let bls = BandLimitedStep::new();
        let plain: Vec<f64> = (0..n)
            .map(|i| {
                let ph = (i as f64 / fs * f0).fract();
                if ph < duty {
                    1.0
                } else {
                    0.0
                }
            })
            .collect();
        let mut limited = plain.clone();
        let periods = (n as f64 / fs * f0).ceil() as usize + 1;
        for k in 0..periods {
            for (ph, df) in [(0.0, 1.0), (duty, -1.0)] {
                let t0 = (k as f64 + ph) / f0 * fs;
                bls.add_jump(&mut limited, t0, df);
            }
        }
        // The amplitude at frequency f by a Blackman-windowed DFT over the middle part
        // (away from the record's ends, where jumps before the record are missing).
        let amp = |x: &[f64], f: f64| {
            let (a, b) = (2 * HALF_WIDTH, n - 2 * HALF_WIDTH);
            let m = (b - a) as f64;
            let (mut re, mut im, mut ws) = (0.0, 0.0, 0.0);
            for (i, v) in x.iter().enumerate().take(b).skip(a) {
                let u = (i - a) as f64 / m;
                let w = 0.42 - 0.5 * (std::f64::consts::TAU * u).cos()
                    + 0.08 * (2.0 * std::f64::consts::TAU * u).cos();
                let ph = std::f64::consts::TAU * f * i as f64 / fs;
                re += w * v * ph.cos();
                im += w * v * ph.sin();
                ws += w;
            }
            2.0 * (re * re + im * im).sqrt() / ws
        };
        // The 48th harmonic folds to fs - 48 f0 = 415 Hz.
        let alias = fs - 48.0 * f0;
        let (ap, al) = (amp(&plain, alias), amp(&limited, alias));
        let fundamental = amp(&plain, f0);
        assert!(ap > 1e-3 * fundamental, "plain alias {ap} vs {fundamental}");
        assert!(
            al < 1e-5 * fundamental,
            "band-limited alias {al} vs {fundamental}"
        );
        // In band (up to 0.4 fs) the harmonics keep the square wave's own amplitudes,
        // 2 |sin(pi k duty)| / (pi k), to 0.1 %.
        for k in [1.0, 3.0, 10.0, 19.0] {
            let exact =
                2.0 * (std::f64::consts::PI * k * duty).sin().abs() / (std::f64::consts::PI * k);
            let l = amp(&limited, k * f0);
            assert!(
                (exact - l).abs() <= 1e-3 * exact,
                "harmonic {k}: {exact} vs {l}"
            );
        }
    }

    #[test]
    fn the_step_rises_from_zero_to_one() {
        let b = BandLimitedStep::new();
        assert_eq!(b.residual(-40.0), 0.0);
        assert_eq!(b.residual(40.0), 0.0);
        assert!(b.residual(1e-9 - HALF_WIDTH as f64).abs() < 1e-6);
        assert!(b.residual(HALF_WIDTH as f64 - 1e-9).abs() < 1e-6);
        // Symmetric: B(u) + B(-u) = 1.
        for u in [0.3, 1.7, 5.2] {
            assert!((b.residual(u) + b.residual(-u)).abs() < 1e-9);
        }
    }
}
