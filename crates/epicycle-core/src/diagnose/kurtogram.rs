//! The fast kurtogram (Antoni 2007, "Fast computation of the kurtogram for the detection
//! of transient faults", Mechanical Systems and Signal Processing 21, 108-124): the
//! spectral kurtosis of a signal over a dyadic-plus-thirds partition of `[0, fs/2]`, used
//! to find the frequency band where repetitive transients (a spalled bearing race, a
//! cracked tooth) stand out most above stationary noise; the band then serves envelope
//! analysis ([`crate::signal::envelope`]).
//!
//! ## The partition
//!
//! Level `k` (`k = 0, 1, 2, ...`) splits `[0, fs/2]` into `2^k` equal bands of width
//! `fs / 2^(k+1)`. Between levels `k` and `k + 1` (for `k >= 1`) lies the 1/3-level `k +
//! log2(3) - 1` (1.585, 2.585, ..., shown as 1.6, 2.6, ... on Antoni's plot), which splits
//! it into `3 · 2^(k-1)` bands. A kurtogram to `max_level` holds the levels `0, 1, 1.6,
//! 2, 2.6, ..., max_level - 0.4, max_level`, as Antoni's does. Every level's value is
//! `log2` of its number of bands.
//!
//! ## Spectral kurtosis
//!
//! The kurtosis of a band is that of its complex envelope `c` (Antoni's definition):
//! `K = <|c|^4> / <|c|^2>^2 - 2`, with `<.>` the mean over the envelope's samples. It is 0
//! for stationary Gaussian noise (a circular complex Gaussian has `<|c|^4> = 2
//! <|c|^2>^2`), -1 for a tone (a constant envelope) and large and positive for a band
//! dominated by repetitive transients: a train of decaying bursts of decay time `tau`
//! every `T` s gives about `T / tau - 2` without noise.
//!
//! ## Implementation: an FFT filter bank
//!
//! Antoni computes the bands with a tree of quasi-analytic FIR filters, decimating by two
//! at each split. This module computes the same partition with an FFT filter bank
//! instead: one real FFT of the whole signal; then, for each band, the bins of the band
//! (positive frequencies only, so that the result is analytic), weighted by a smooth
//! taper and moved to baseband (the band's lowest bin to 0 Hz: a frequency shift does not
//! change `|c|`), go through one complex DFT of a length `M` slightly above the band's
//! number of bins, which gives the band's decimated complex envelope (`M` samples over
//! the whole record). Why: the bands are exactly the partition asked for, with their
//! edges exactly where the fast kurtogram puts them and a flat passband (the short FIR
//! filters of the tree have neither); there is no filter start-up transient; and each
//! level costs about one complex FFT of `1.25 n / 2` points, whatever its number of bands.
//!
//! `realfft`, the crate's FFT, has no complex transform: the length-`M` complex DFT is
//! computed by one real FFT of length `2 M` of the interleaved real and imaginary parts
//! and one pass that separates the two, fused with the sums of `|c|^2` and `|c|^4` (see
//! `EnvelopePower` in the source). The band transforms run in single precision (`f32`:
//! their FFTs take about 0.6 times as long as in `f64`), except where a level's transform
//! has the signal's own length (level 0 when `n / 2` is a product of 2, 3 and 5), which
//! reuses the signal's double-precision plan. The signal's FFT, the band weights and the
//! sums are in double precision. Floating point keeps the relative precision of every
//! band whatever its level, so the envelope's power is exact to about `1e-7` of the
//! band's own and the kurtosis to about `1e-6`, a thousand times below the estimator's
//! own scatter (`2 / sqrt(M)` for Gaussian noise, at least `1.6e-3`). The levels run in
//! parallel (rayon).
//!
//! Speed: 3 million samples to the default level 8 (16 levels) took about 0.57 s of CPU
//! time per call (release build) on this project's 2-core test machine while another
//! build ran beside it, a quarter of it in planning FFTs of new lengths and about 0.11 s
//! in the signal's own FFT before the levels start; with both cores free that would be
//! about 0.35 s of wall time.
//!
//! - **Taper.** At each interior band edge `e` the weight rises (or falls) over `e ±
//!   delta`, `delta = bandwidth / 8`, along the quintic smooth step `s(t) = 6 t^5 - 15
//!   t^4 + 10 t^3`, `t = (f - e + delta) / (2 delta)`. It is `C²`, so the band's impulse
//!   response decays as `1/t^4` and is below 0.5 % of its peak beyond 6 / bandwidth s.
//!   The weights of two neighbouring bands add up to 1 at every frequency (`s(t) + s(1 -
//!   t) = 1`), so each level's bank splits the spectrum without gaps or double counting.
//!   A band is flat over its central 3/4, at half amplitude on its edges, and spans 1.25
//!   times its width. The edges at 0 Hz and `fs/2` are not tapered (the spectrum stops
//!   there).
//! - **Mean and Nyquist.** The DC bin is dropped (the signal's mean is removed); the
//!   Nyquist bin of an even length takes half weight, as in an analytic signal.
//! - **Wrap-around.** The FFT treats the record as periodic, so the join of its last
//!   sample to its first acts as one more point of the signal (a step there if the ends
//!   differ). The envelope samples within 6 / bandwidth s of the join (at each end) are
//!   left out of the kurtosis, as a time-domain filter's start-up samples would be.
//! - **Empty bands.** A band whose energy (over the samples kept) is at most `1e-24` of
//!   the signal's (rounding noise of the FFT, as in the stop band of a band-limited
//!   synthetic signal) is given kurtosis 0 instead of the kurtosis of rounding errors.
//!
//! The number of bins of a band is `n / 2^(k+1)` at level `k` for `n` samples: the number
//! of samples of its critically decimated envelope. A level is allowed when its narrowest
//! bands hold at least [`MIN_BAND_SAMPLES`] of them; the kurtosis is taken over `M + 1 -
//! 2 g` envelope samples, `M ≈ 1.25` times the bins and `g` the wrap-around guard.

use std::sync::Arc;

use rayon::prelude::*;
use realfft::num_complex::Complex;
use realfft::{FftNum, RealFftPlanner, RealToComplex};
use serde::Serialize;

use crate::signal::{check_fs, check_signal, fft_forward, has_nyquist_bin, SignalError};

/// The fewest samples (bins, or critically decimated envelope samples) a band must hold
/// for its kurtosis to be estimated: 64.
pub const MIN_BAND_SAMPLES: usize = 64;

/// The deepest level [`default_max_level`] chooses, however long the signal: 8 (bands of
/// `fs / 512`).
pub const DEFAULT_LEVEL_CAP: usize = 8;

/// The half-width of the taper about each interior band edge, as a fraction of the
/// band's width.
const TAPER_FRACTION: f64 = 1.0 / 8.0;

/// The envelope samples left out at each end of the (circular) record, in periods of
/// the band's width (`GUARD_PERIODS / bandwidth` s).
const GUARD_PERIODS: f64 = 6.0;

/// A band whose energy is below this fraction of the signal's has kurtosis 0.
const EMPTY_BAND: f64 = 1e-24;

/// One band of the partition and its spectral kurtosis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Band {
    /// Lower edge in Hz.
    pub low_hz: f64,
    /// Upper edge in Hz.
    pub high_hz: f64,
    /// Centre frequency in Hz, `(low_hz + high_hz) / 2`.
    pub centre_hz: f64,
    /// Width in Hz, `high_hz - low_hz` (`fs / 2^(level + 1)`).
    pub bandwidth_hz: f64,
    /// Level of the band: `log2` of the number of bands at its level (`k`, or `k +
    /// log2(3) - 1` for the 1/3-levels).
    pub level: f64,
    /// Spectral kurtosis of the band's complex envelope, `<|c|^4> / <|c|^2>^2 - 2`
    /// (dimensionless: 0 for Gaussian noise, -1 for a tone).
    pub kurtosis: f64,
}

/// One row of the kurtogram: the spectral kurtosis of every band of one level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KurtogramLevel {
    /// The level, `log2(bands)`: `k` for the dyadic levels, `k + log2(3) - 1` (1.585,
    /// 2.585, ...) for the 1/3-levels.
    pub level: f64,
    /// Number of equal bands splitting `[0, fs/2]`: `2^k`, or `3 · 2^(k-1)`.
    pub bands: usize,
    /// Spectral kurtosis of each band, from the lowest frequency up (`bands` values).
    pub kurtosis: Vec<f64>,
}

/// The fast kurtogram of a signal.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Kurtogram {
    /// The levels from the coarsest (level 0, the whole band) to the finest.
    pub levels: Vec<KurtogramLevel>,
    /// The band of the largest kurtosis over all levels (ties: the coarser level, then
    /// the lower band).
    pub best: Band,
    /// The sample rate of the signal in Hz.
    pub fs: f64,
}

impl Kurtogram {
    /// Band `band` (counted from 0 Hz up) of the level at index `level_index` of
    /// [`Kurtogram::levels`], with its edges in Hz and its kurtosis; `None` when either
    /// index is out of range.
    pub fn band(&self, level_index: usize, band: usize) -> Option<Band> {
        let level = self.levels.get(level_index)?;
        let kurtosis = *level.kurtosis.get(band)?;
        Some(band_of(level, band, kurtosis, self.fs))
    }
}

/// The edge `i` (of `bands + 1`) of a level's partition of `[0, top]`; the last edge is
/// exactly `top`, so that the bands tile the interval exactly.
fn edge(i: usize, bands: usize, top: f64) -> f64 {
    if i >= bands {
        top
    } else {
        top * i as f64 / bands as f64
    }
}

fn band_of(level: &KurtogramLevel, i: usize, kurtosis: f64, fs: f64) -> Band {
    let nyquist = fs / 2.0;
    let low_hz = edge(i, level.bands, nyquist);
    let high_hz = edge(i + 1, level.bands, nyquist);
    Band {
        low_hz,
        high_hz,
        centre_hz: 0.5 * (low_hz + high_hz),
        bandwidth_hz: high_hz - low_hz,
        level: level.level,
        kurtosis,
    }
}

/// The deepest level a signal of `len` samples allows (its narrowest bands hold at least
/// [`MIN_BAND_SAMPLES`] bins, `len / 2^(level+1) >= 64`); `None` when even level 0 does
/// not (fewer than 128 samples).
fn deepest_level(len: usize) -> Option<usize> {
    let per_band = len / (2 * MIN_BAND_SAMPLES);
    // The largest k with 2^k <= per_band.
    (per_band >= 1).then(|| per_band.ilog2() as usize)
}

/// The shortest signal the fast kurtogram accepts, in samples: level 1's two bands must
/// hold [`MIN_BAND_SAMPLES`] samples each (256 samples).
pub const MIN_KURTOGRAM_LEN: usize = 4 * MIN_BAND_SAMPLES;

/// The default deepest level for a signal of `len` samples: the deepest level whose
/// narrowest bands still hold [`MIN_BAND_SAMPLES`] (64) samples, `floor(log2(len /
/// 128))`, capped at [`DEFAULT_LEVEL_CAP`] (8). It is 0 for fewer than 256 samples (too
/// short for [`fast_kurtogram`], which needs level 1).
pub fn default_max_level(len: usize) -> usize {
    deepest_level(len).unwrap_or(0).min(DEFAULT_LEVEL_CAP)
}

/// The levels of a kurtogram to `max_level`: `(level, bands)` for `0, 1, 1.6, 2, 2.6, ...,
/// max_level`.
fn level_plan(max_level: usize) -> Vec<(f64, usize)> {
    let third = 3f64.log2() - 1.0;
    let mut plan = vec![(0.0, 1)];
    for k in 1..=max_level {
        plan.push((k as f64, 1usize << k));
        if k < max_level {
            plan.push((k as f64 + third, 3usize << (k - 1)));
        }
    }
    plan
}

/// The smallest length `>= n` of the form `2^a 3^b 5^c` (fast for `rustfft`).
fn fast_len(n: usize) -> usize {
    let n = n.max(1);
    let mut best = n.next_power_of_two();
    let mut p5 = 1usize;
    while p5 < best {
        let mut p35 = p5;
        while p35 < best {
            let mut p = p35;
            while p < n {
                p *= 2;
            }
            best = best.min(p);
            p35 *= 3;
        }
        p5 *= 5;
    }
    best
}

/// The floating-point types of the band transforms (see the module documentation):
/// `f32`, and `f64` where a level reuses the signal's own FFT plan.
trait Sample: FftNum + Into<f64> {
    /// `v` rounded to this type.
    fn of(v: f64) -> Self;
}

impl Sample for f32 {
    fn of(v: f64) -> f32 {
        v as f32
    }
}

impl Sample for f64 {
    fn of(v: f64) -> f64 {
        v
    }
}

/// The squared magnitudes of a complex DFT of length `m`, computed by one real FFT of
/// length `2 m` (`realfft`, the crate's FFT, has no complex transform of its own).
///
/// The band's spectrum `y` (`m` complex values) is written interleaved, `(Re y_0, Im
/// y_0, Re y_1, ...)`, as a real sequence of length `2 m`, whose real FFT is `H_k = A_k +
/// e^(-i pi k / m) B_k` (`k = 0 ..= m`) with `A` and `B` the length-`m` DFTs of `Re y` and
/// `Im y`. Then `Z_k = A_k + i B_k`, the DFT of `y`, follows from `A_k = (H_k +
/// conj(H_(m-k))) / 2` and `B_k = e^(i pi k / m) (H_k - conj(H_(m-k))) / 2`. Since
/// `|DFT(y)_k| = |IDFT(y)_(m-k)|`, `|Z_k|` is the band's envelope read backwards in time,
/// which leaves its moments (and the guard at both ends) unchanged.
struct EnvelopePower<T: Sample> {
    m: usize,
    r2c: Arc<dyn RealToComplex<T>>,
    /// `e^(i pi k / m)`, `k = 0 ..= m / 2`.
    twiddle: Vec<Complex<f64>>,
    /// The interleaved band spectrum (the FFT's input, overwritten by each transform).
    input: Vec<T>,
    half: Vec<Complex<T>>,
    scratch: Vec<Complex<T>>,
}

impl<T: Sample> EnvelopePower<T> {
    /// For the transform `r2c` of length `2 m`.
    fn new(r2c: Arc<dyn RealToComplex<T>>) -> Self {
        let m = r2c.len() / 2;
        // e^(i pi k / m) as coarse[k / s] fine[k % s], s ≈ sqrt(m / 2): about sqrt(2 m)
        // sines and cosines instead of m / 2 (within a few ulps of the direct values).
        let count = m / 2 + 1;
        let step = (count as f64).sqrt().ceil() as usize;
        let angle = |k: usize| Complex::from_polar(1.0, std::f64::consts::PI * k as f64 / m as f64);
        let fine: Vec<Complex<f64>> = (0..step).map(angle).collect();
        let twiddle = (0..count.div_ceil(step))
            .flat_map(|j| {
                let coarse = angle(j * step);
                fine.iter().map(move |&f| coarse * f)
            })
            .take(count)
            .collect();
        EnvelopePower {
            m,
            input: r2c.make_input_vec(),
            half: r2c.make_output_vec(),
            scratch: r2c.make_scratch_vec(),
            r2c,
            twiddle,
        }
    }

    /// Transforms the spectrum written in `self.input`.
    fn transform(&mut self) -> Result<(), SignalError> {
        self.r2c
            .process_with_scratch(&mut self.input, &mut self.half, &mut self.scratch)
            .map_err(|e| SignalError::Fft(e.to_string()))
    }

    /// `(p_k, p_(m-k))`, `p = 4 |Z|^2`, for `k <= m / 2`, after
    /// [`EnvelopePower::transform`]: both from `h = H_k` and `g = H_(m-k)` and the twiddle
    /// `t = e^(i pi k / m)`. With `s = h + conj(g)` and `d = t (h - conj(g))`, `2 Z_k = s +
    /// i d` and `2 Z_(m-k) = conj(s) + i conj(d)`, so `p_k, p_(m-k) = |s|^2 + |d|^2 ± 2
    /// Im(s conj(d))`.
    ///
    /// Computed as `|d|^2 = |u|^2` and `Im(s conj(d)) = Im(conj(t) s conj(u))`, `u = h -
    /// conj(g)`.
    #[inline]
    fn pair(h: Complex<T>, g: Complex<T>, t: Complex<f64>) -> (f64, f64) {
        let h = Complex::new(h.re.into(), h.im.into());
        let g = Complex::<f64>::new(g.re.into(), -g.im.into());
        let s = h + g;
        let u = h - g;
        let w = s * u.conj();
        let a = s.norm_sqr() + u.norm_sqr();
        let b = 2.0 * (t.re * w.im - t.im * w.re);
        (a + b, a - b)
    }

    /// [`EnvelopePower::pair`] at `k <= m / 2`.
    fn power_pair(&self, k: usize) -> (f64, f64) {
        Self::pair(self.half[k], self.half[self.m - k], self.twiddle[k])
    }

    /// `4 |Z_k|^2` for any `k < m` (what [`EnvelopePower::moments`] sums).
    #[cfg(test)]
    fn power(&self, k: usize) -> f64 {
        if 2 * k <= self.m {
            self.power_pair(k).0
        } else {
            self.power_pair(self.m - k).1
        }
    }

    /// `(number, sum p, sum p^2)` of `p_k = 4 |Z_k|^2` over `k = guard ..= m - guard`
    /// (a range symmetric under `k -> m - k`, taken in pairs), `1 <= guard <= m / 2`.
    fn moments(&self, guard: usize) -> (usize, f64, f64) {
        let m = self.m;
        // Pairs (k, m - k) with k < m - k, k = guard .. ceil(m / 2): H_k ascending, H_(m-k)
        // descending (read from the end of its slice), in four independent lanes so that
        // the sums pipeline.
        let top = m.div_ceil(2);
        let hs = &self.half[guard..top];
        let gs = &self.half[m + 1 - top..m + 1 - guard];
        let ts = &self.twiddle[guard..top];
        let mut s2 = [0.0; 4];
        let mut s4 = [0.0; 4];
        let mut h4 = hs.chunks_exact(4);
        let mut t4 = ts.chunks_exact(4);
        let mut g4 = gs.rchunks_exact(4);
        for ((h, t), g) in (&mut h4).zip(&mut t4).zip(&mut g4) {
            for lane in 0..4 {
                let (p, q) = Self::pair(h[lane], g[3 - lane], t[lane]);
                s2[lane] += p + q;
                s4[lane] += p * p + q * q;
            }
        }
        let (mut t2, mut t4s) = (s2.iter().sum::<f64>(), s4.iter().sum::<f64>());
        for ((&h, &t), &g) in h4
            .remainder()
            .iter()
            .zip(t4.remainder())
            .zip(g4.remainder().iter().rev())
        {
            let (p, q) = Self::pair(h, g, t);
            t2 += p + q;
            t4s += p * p + q * q;
        }
        if m.is_multiple_of(2) && guard <= m / 2 {
            // k = m / 2 is its own mirror.
            let p = self.power_pair(m / 2).0;
            t2 += p;
            t4s += p * p;
        }
        (m + 1 - 2 * guard, t2, t4s)
    }
}

/// The spectral kurtosis of each of the `bands` bands of one level, from the one-sided
/// spectrum of a signal of `n` samples (scaled to a largest magnitude of 1; DC cleared,
/// Nyquist bin halved); bands whose energy is at most `empty` have kurtosis 0.
///
/// The level's transforms run in single precision, except when their length is the
/// signal's (`2 m = n`: level 0 when `n / 2` is a product of 2, 3 and 5), where the
/// signal's double-precision plan `signal_plan` is reused instead of planning anew.
fn level_kurtosis(
    spectrum: &[Complex<f64>],
    signal_plan: &Arc<dyn RealToComplex<f64>>,
    bands: usize,
    empty: f64,
) -> Result<Vec<f64>, SignalError> {
    let n = signal_plan.len();
    let m = level_length(n, bands);
    if 2 * m == n {
        let envelope = EnvelopePower::new(Arc::clone(signal_plan));
        bands_kurtosis(spectrum, n, envelope, bands, empty)
    } else {
        let plan = RealFftPlanner::<f32>::new().plan_fft_forward(2 * m);
        bands_kurtosis(spectrum, n, EnvelopePower::new(plan), bands, empty)
    }
}

/// The bins of band `i` of `bands` with a nonzero weight, `(lo, hi)` inclusive, for a
/// signal of `n` samples: the band's edges widened by the taper, within the positive
/// frequencies `1 ..= n/2`.
fn support(n: usize, bands: usize, i: usize) -> (usize, usize) {
    let nyquist_bins = n as f64 / 2.0;
    let delta = TAPER_FRACTION * nyquist_bins / bands as f64;
    let lo = if i == 0 {
        1
    } else {
        ((edge(i, bands, nyquist_bins) - delta).ceil() as usize).max(1)
    };
    let hi = if i + 1 == bands {
        n / 2
    } else {
        ((edge(i + 1, bands, nyquist_bins) + delta).floor() as usize).min(n / 2)
    };
    (lo, hi.max(lo))
}

/// The transform length `m` of a level of `bands` bands: the smallest fast length that
/// holds the widest band's support (at least 4, so that the guard keeps a sample).
fn level_length(n: usize, bands: usize) -> usize {
    let widest = (0..bands)
        .map(|i| {
            let (lo, hi) = support(n, bands, i);
            hi + 1 - lo
        })
        .max()
        .unwrap_or(1);
    fast_len(widest.max(4))
}

/// [`level_kurtosis`] with the level's transform in `envelope`.
fn bands_kurtosis<T: Sample>(
    spectrum: &[Complex<f64>],
    n: usize,
    mut envelope: EnvelopePower<T>,
    bands: usize,
    empty: f64,
) -> Result<Vec<f64>, SignalError> {
    let m = envelope.m;
    let nyquist_bins = n as f64 / 2.0;
    let width = nyquist_bins / bands as f64;
    let delta = TAPER_FRACTION * width;
    let inverse_span = 1.0 / (2.0 * delta);
    // The envelope samples kept are j = guard ..= m - guard (k = m - j: the same range).
    let guard = ((GUARD_PERIODS * m as f64 / width).ceil() as usize).clamp(1, m / 2);

    let mut kurtosis = Vec::with_capacity(bands);
    for i in 0..bands {
        let (lo, hi) = support(n, bands, i);
        let count = hi + 1 - lo;
        let a = edge(i, bands, nyquist_bins);
        let b = edge(i + 1, bands, nyquist_bins);
        // Bins lo .. rise_end lie on the rising taper (f < a + delta), fall_start ..= hi
        // on the falling one (f > b - delta), those between have weight 1; since the band
        // is 8 delta wide the two tapers never overlap.
        let rise_end = if i > 0 {
            ((a + delta).ceil() as usize).clamp(lo, lo + count)
        } else {
            lo
        };
        let fall_start = if i + 1 < bands {
            ((b - delta).floor() as usize + 1).clamp(rise_end, lo + count)
        } else {
            lo + count
        };
        // Write the weighted bins interleaved, (re, im), then zeros up to 2 m.
        let (head, rest) = envelope.input.split_at_mut(2 * count);
        let (rising, head) = head.split_at_mut(2 * (rise_end - lo));
        let (flat, falling) = head.split_at_mut(2 * (fall_start - rise_end));
        let tapered = |out: &mut [T], first: usize, weight: &dyn Fn(f64) -> f64| {
            let bins = &spectrum[first..first + out.len() / 2];
            for (j, (slot, &x)) in out.chunks_exact_mut(2).zip(bins).enumerate() {
                let w = weight((first + j) as f64);
                slot[0] = T::of(w * x.re);
                slot[1] = T::of(w * x.im);
            }
        };
        tapered(rising, lo, &|f| smooth_step((f - a + delta) * inverse_span));
        for (slot, x) in flat
            .chunks_exact_mut(2)
            .zip(&spectrum[rise_end..fall_start])
        {
            slot[0] = T::of(x.re);
            slot[1] = T::of(x.im);
        }
        tapered(falling, fall_start, &|f| {
            1.0 - smooth_step((f - b + delta) * inverse_span)
        });
        rest.fill(T::of(0.0));
        envelope.transform()?;
        let (used, s2, s4) = envelope.moments(guard);
        // s2 / (4 used) is the band's energy sum |w X|^2 (Parseval, over the kept samples).
        kurtosis.push(if s2 > 4.0 * used as f64 * empty {
            used as f64 * s4 / (s2 * s2) - 2.0
        } else {
            0.0
        });
    }
    Ok(kurtosis)
}

/// The quintic smooth step: 0 for `t <= 0`, 1 for `t >= 1`, `6t^5 - 15t^4 + 10t^3`
/// between (`s(t) + s(1 - t) = 1`).
fn smooth_step(t: f64) -> f64 {
    if t <= 0.0 {
        0.0
    } else if t >= 1.0 {
        1.0
    } else {
        t * t * t * (t * (6.0 * t - 15.0) + 10.0)
    }
}

/// The fast kurtogram of `x` sampled at `fs` Hz, to level `max_level` (see the [module
/// documentation](self) for the partition, the definition and the FFT filter bank).
///
/// `max_level = 0` gives level 0 alone (the whole band `[0, fs/2]`). Use
/// [`default_max_level`]`(x.len())` for the deepest level the length supports, capped at
/// 8. The cost is one real FFT of `x` and, per level, band transforms of about `1.25
/// x.len() / 2` complex points in all.
///
/// # Errors
/// An empty or non-finite signal, a bad sample rate, a constant signal, fewer than
/// [`MIN_KURTOGRAM_LEN`] (256) samples, or a `max_level` whose narrowest bands would hold
/// fewer than [`MIN_BAND_SAMPLES`] (64) bins (`x.len() < 2^(max_level + 7)`).
pub fn fast_kurtogram(x: &[f64], fs: f64, max_level: usize) -> Result<Kurtogram, SignalError> {
    check_signal(x)?;
    check_fs(fs)?;
    let n = x.len();
    if n < MIN_KURTOGRAM_LEN {
        return Err(SignalError::TooShortForKurtogram {
            len: n,
            min: MIN_KURTOGRAM_LEN,
            band_samples: MIN_BAND_SAMPLES,
        });
    }
    let deepest = deepest_level(n).unwrap_or(0);
    if max_level > deepest {
        return Err(SignalError::KurtogramTooDeep {
            max_level,
            len: n,
            deepest,
            band_samples: MIN_BAND_SAMPLES,
        });
    }
    // Scale to a largest magnitude of 1 (the kurtosis does not depend on scale), so that
    // fourth powers of the envelopes stay within double precision for any valid sample.
    let peak = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if x.iter().all(|&v| v == x[0]) {
        return Err(SignalError::ConstantSignal(x[0]));
    }
    let mut input: Vec<f64> = x.iter().map(|v| v / peak).collect();
    let r2c = RealFftPlanner::<f64>::new().plan_fft_forward(n);
    let mut spectrum = r2c.make_output_vec();
    fft_forward(&r2c, &mut input, &mut spectrum)?;
    drop(input);
    let reference: f64 = spectrum.iter().map(|c| c.norm_sqr()).sum();
    spectrum[0] = Complex::new(0.0, 0.0);
    let top_bin = n / 2;
    if has_nyquist_bin(n) {
        spectrum[top_bin] *= 0.5;
    }
    let empty = EMPTY_BAND * reference;

    // The levels are independent: compute them in parallel (each with its own FFT plans
    // and buffers); `collect` keeps their order.
    let levels = level_plan(max_level)
        .into_par_iter()
        .map(|(level, bands)| {
            Ok(KurtogramLevel {
                level,
                bands,
                kurtosis: level_kurtosis(&spectrum, &r2c, bands, empty)?,
            })
        })
        .collect::<Result<Vec<_>, SignalError>>()?;

    // The largest kurtosis; a strict comparison keeps the first (coarser, lower) on ties.
    let mut best = (0usize, 0usize);
    for (li, level) in levels.iter().enumerate() {
        for (bi, &k) in level.kurtosis.iter().enumerate() {
            if k > levels[best.0].kurtosis[best.1] {
                best = (li, bi);
            }
        }
    }
    let best = band_of(&levels[best.0], best.1, levels[best.0].kurtosis[best.1], fs);
    Ok(Kurtogram { levels, best, fs })
}

#[cfg(test)]
pub(super) mod test_noise {
    //! A small deterministic Gaussian generator for the tests of this module and of
    //! [`super::super::indicators`]: xorshift64* and the Box-Muller transform.

    /// `n` samples of standard Gaussian noise from `seed`.
    pub(in crate::diagnose) fn gaussian(n: usize, seed: u64) -> Vec<f64> {
        let mut state = seed.wrapping_mul(0x2545_F491_4F6C_DD1D) | 1;
        let mut uniform = move || {
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            let r = state.wrapping_mul(0x2545_F491_4F6C_DD1D);
            // In (0, 1]: never 0, so the logarithm is finite.
            ((r >> 11) as f64 + 1.0) / (1u64 << 53) as f64
        };
        let mut out = Vec::with_capacity(n + 1);
        while out.len() < n {
            let radius = (-2.0 * uniform().ln()).sqrt();
            let (s, c) = (std::f64::consts::TAU * uniform()).sin_cos();
            out.push(radius * c);
            out.push(radius * s);
        }
        out.truncate(n);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::test_noise::gaussian;
    use super::*;
    use std::f64::consts::TAU;

    fn mean_square(x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64
    }

    #[test]
    fn gaussian_noise_is_near_zero_in_every_band() {
        let x = gaussian(1 << 16, 11);
        let k = fast_kurtogram(&x, 1000.0, 4).unwrap();
        let levels: Vec<f64> = k.levels.iter().map(|l| l.level).collect();
        assert_eq!(levels.len(), 8, "{levels:?}");
        let mut worst = 0.0f64;
        for level in &k.levels {
            assert_eq!(level.kurtosis.len(), level.bands);
            for &v in &level.kurtosis {
                worst = worst.max(v.abs());
            }
        }
        assert!(worst < 0.3, "largest |kurtosis| of white noise {worst}");
        // A looser check that the estimator is really near 0, not merely bounded.
        assert!(k.levels[0].kurtosis[0].abs() < 0.05, "{:?}", k.levels[0]);
    }

    /// A train of decaying 6 kHz bursts every 10 ms (decay time 1 ms) at 20 kHz, plus
    /// white noise at a signal-to-noise ratio of -5 dB by power.
    fn impulse_train(n: usize, seed: u64) -> (Vec<f64>, f64) {
        let fs = 20_000.0;
        let (f0, tau, period) = (6000.0, 1e-3, 10e-3);
        let burst: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                // Time since the last impact (impacts at 2 ms + j * 10 ms).
                let since = (t - 2e-3).rem_euclid(period);
                (-since / tau).exp() * (TAU * f0 * since).sin()
            })
            .collect();
        let noise = gaussian(n, seed);
        let snr_db: f64 = -5.0;
        let scale = (mean_square(&burst) / mean_square(&noise) / 10f64.powf(snr_db / 10.0)).sqrt();
        let x = burst
            .iter()
            .zip(&noise)
            .map(|(b, e)| b + scale * e)
            .collect();
        (x, fs)
    }

    #[test]
    fn resonance_impulses_are_found_in_their_band() {
        // Without noise the bursts' envelope e^(-t / tau) every T gives T / tau - 2 = 8;
        // the noise and the bands' time resolution bring the best band down to about 2.1
        // (level 2.6, 5000 to 6667 Hz), the whole band to about 0.5.
        let (x, fs) = impulse_train(1 << 16, 5);
        let k = fast_kurtogram(&x, fs, default_max_level(x.len())).unwrap();
        let best = k.best;
        assert!(
            best.low_hz <= 6000.0 && 6000.0 <= best.high_hz,
            "best band {best:?}"
        );
        assert!(best.kurtosis > 2.0, "best band {best:?}");
        let whole = k.levels[0].kurtosis[0];
        assert!(
            whole < best.kurtosis / 3.0,
            "level 0 kurtosis {whole} against the best {}",
            best.kurtosis
        );
        // The best band is one of the partition's and carries the kurtogram's maximum.
        let max = k
            .levels
            .iter()
            .flat_map(|l| l.kurtosis.iter().copied())
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(best.kurtosis, max);
    }

    #[test]
    fn a_tone_has_kurtosis_minus_one() {
        // A tone of unit amplitude at the centre of band 1 of level 3 ([1250, 2500] Hz at
        // 20 kHz), off the FFT bins, in white noise of standard deviation 0.1: the band's
        // tone-to-noise power ratio is 0.5 / (0.01 / 8) = 400, for which a tone in
        // circular Gaussian noise gives -rho^2 / (1 + rho)^2 = -0.995.
        let (n, fs, f0) = (1 << 15, 20_000.0, 1877.3);
        let noise = gaussian(n, 3);
        let x: Vec<f64> = (0..n)
            .map(|i| (TAU * f0 * i as f64 / fs + 0.4).cos() + 0.1 * noise[i])
            .collect();
        let k = fast_kurtogram(&x, fs, 4).unwrap();
        let level3 = k.levels.iter().find(|l| l.level == 3.0).unwrap();
        let v = level3.kurtosis[1];
        assert!((v + 1.0).abs() < 0.02, "kurtosis of the tone's band {v}");
        // The bands holding noise alone stay near 0 (|K| <= 0.09 here).
        for (i, &v) in level3.kurtosis.iter().enumerate() {
            if i != 1 {
                assert!(v.abs() < 0.3, "band {i}: {v}");
            }
        }
    }

    #[test]
    fn bands_tile_the_half_band_exactly() {
        let fs = 48_000.0;
        let x = gaussian(1 << 12, 1);
        let k = fast_kurtogram(&x, fs, default_max_level(x.len())).unwrap();
        assert_eq!(default_max_level(x.len()), 5);
        let expected = [
            (0.0, 1),
            (1.0, 2),
            (3f64.log2() - 1.0 + 1.0, 3),
            (2.0, 4),
            (3f64.log2() + 1.0, 6),
            (3.0, 8),
            (3f64.log2() + 2.0, 12),
            (4.0, 16),
            (3f64.log2() + 3.0, 24),
            (5.0, 32),
        ];
        assert_eq!(k.levels.len(), expected.len());
        for (li, (level, &(value, bands))) in k.levels.iter().zip(&expected).enumerate() {
            assert_eq!(level.bands, bands, "level {li}");
            assert!((level.level - value).abs() < 1e-12, "level {li}");
            assert!((level.level - (bands as f64).log2()).abs() < 1e-12);
            let mut previous = 0.0;
            for b in 0..bands {
                let band = k.band(li, b).unwrap();
                assert_eq!(band.low_hz, previous, "level {li} band {b}");
                assert!(band.high_hz > band.low_hz);
                let width = fs / 2.0 / bands as f64;
                assert!((band.bandwidth_hz - width).abs() <= 1e-9 * width);
                assert!((band.centre_hz - 0.5 * (band.low_hz + band.high_hz)).abs() < 1e-9);
                assert_eq!(band.level, level.level);
                assert_eq!(band.kurtosis, level.kurtosis[b]);
                previous = band.high_hz;
            }
            assert_eq!(previous, fs / 2.0, "level {li} ends at Nyquist");
            assert!(k.band(li, bands).is_none());
        }
        assert!(k.band(k.levels.len(), 0).is_none());
    }

    #[test]
    fn envelope_power_matches_the_direct_sum() {
        for m in [4, 5, 8, 15, 16, 97, 1000] {
            let noise = gaussian(2 * m, m as u64);
            let y: Vec<Complex<f64>> = (0..m)
                .map(|k| Complex::new(noise[2 * k], noise[2 * k + 1]))
                .collect();
            let plan = RealFftPlanner::<f32>::new().plan_fft_forward(2 * m);
            let mut envelope = EnvelopePower::new(plan);
            for (slot, &v) in envelope.input.iter_mut().zip(&noise) {
                *slot = v as f32;
            }
            envelope.transform().unwrap();
            let mut p = Vec::new();
            for k in 0..m {
                // The envelope z_j = sum_l y_l e^(2 pi i j l / m) at j = m - k.
                let j = (m - k) % m;
                let direct: Complex<f64> = (0..m)
                    .map(|l| y[l] * Complex::from_polar(1.0, TAU * (j * l) as f64 / m as f64))
                    .sum();
                let got = envelope.power(k) / 4.0;
                let want = direct.norm_sqr();
                // Single precision: relative errors near 1e-7 of the band's power.
                assert!(
                    (got - want).abs() < 1e-5 * m as f64,
                    "m {m} k {k}: {got} vs {want}"
                );
                p.push(envelope.power(k));
            }
            for guard in [1, 2, m / 2] {
                let (used, s2, s4) = envelope.moments(guard);
                let kept = &p[guard..=m - guard];
                assert_eq!(used, kept.len(), "m {m} guard {guard}");
                let want2: f64 = kept.iter().sum();
                let want4: f64 = kept.iter().map(|v| v * v).sum();
                assert!((s2 - want2).abs() <= 1e-12 * want2, "m {m} guard {guard}");
                assert!((s4 - want4).abs() <= 1e-12 * want4, "m {m} guard {guard}");
            }
        }
    }

    /// The kurtosis of band `i` of a level of `bands` bands by the definitions alone:
    /// the weighted bins of the band, a direct (slow) inverse DFT of the level's length,
    /// the guarded moments.
    fn direct_band_kurtosis(x: &[f64], bands: usize, i: usize) -> f64 {
        let n = x.len();
        let mut input = x.to_vec();
        let r2c = RealFftPlanner::<f64>::new().plan_fft_forward(n);
        let mut spectrum = r2c.make_output_vec();
        r2c.process(&mut input, &mut spectrum).unwrap();
        let half = n as f64 / 2.0;
        let width = half / bands as f64;
        let delta = width / 8.0;
        let (a, b) = (i as f64 * width, (i + 1) as f64 * width);
        let weight = |k: usize| {
            let f = k as f64;
            let rise = if i == 0 {
                1.0
            } else {
                smooth_step((f - a + delta) / (2.0 * delta))
            };
            let fall = if i + 1 == bands {
                1.0
            } else {
                1.0 - smooth_step((f - b + delta) / (2.0 * delta))
            };
            let nyquist = if n.is_multiple_of(2) && k == n / 2 {
                0.5
            } else {
                1.0
            };
            rise * fall * nyquist
        };
        let bins: Vec<(usize, Complex<f64>)> = (1..=n / 2)
            .map(|k| (k, spectrum[k] * weight(k)))
            .filter(|(_, y)| y.norm() > 0.0)
            .collect();
        let m = level_length(n, bands);
        let lo = bins[0].0;
        let guard = ((6.0 * m as f64 / width).ceil() as usize).clamp(1, m / 2);
        let (mut s2, mut s4, mut count) = (0.0, 0.0, 0.0);
        for t in guard..=m - guard {
            let z: Complex<f64> = bins
                .iter()
                .map(|&(k, y)| y * Complex::from_polar(1.0, TAU * ((k - lo) * t) as f64 / m as f64))
                .sum();
            let p = z.norm_sqr();
            s2 += p;
            s4 += p * p;
            count += 1.0;
        }
        count * s4 / (s2 * s2) - 2.0
    }

    #[test]
    fn bands_match_a_direct_computation() {
        // Impulses in noise, so that the kurtosis differs from band to band; n = 1200 has
        // fractional band edges at the 1/3-levels and a level 0 on the signal's own
        // (double-precision) plan.
        let n = 1200;
        let mut x = gaussian(n, 21);
        for start in [100, 500, 900] {
            for j in 0..30 {
                x[start + j] += 4.0 * (-(j as f64) / 6.0).exp() * (2.2 * j as f64).sin();
            }
        }
        let k = fast_kurtogram(&x, 1.0, 2).unwrap();
        assert_eq!(
            2 * level_length(n, 1),
            n,
            "level 0 reuses the signal's plan"
        );
        for level in &k.levels {
            for (i, &got) in level.kurtosis.iter().enumerate() {
                let want = direct_band_kurtosis(&x, level.bands, i);
                assert!(
                    (got - want).abs() < 1e-5,
                    "level {} band {i}: {got} vs {want}",
                    level.level
                );
            }
        }
        // The comparison is not between near-equal values: the bands differ.
        let all: Vec<f64> = k.levels.iter().flat_map(|l| l.kurtosis.clone()).collect();
        let spread = all.iter().fold(f64::MIN, |a, &b| a.max(b))
            - all.iter().fold(f64::MAX, |a, &b| a.min(b));
        assert!(spread > 0.1, "{all:?}");
    }

    #[test]
    fn the_taper_splits_unity_between_neighbours() {
        for i in 0..=100 {
            let t = i as f64 / 100.0;
            assert!((smooth_step(t) + smooth_step(1.0 - t) - 1.0).abs() < 1e-14);
        }
        assert_eq!(smooth_step(-0.5), 0.0);
        assert_eq!(smooth_step(1.5), 1.0);
    }

    #[test]
    fn default_levels_and_fast_lengths() {
        assert_eq!(default_max_level(0), 0);
        assert_eq!(default_max_level(255), 0);
        assert_eq!(default_max_level(256), 1);
        assert_eq!(default_max_level(511), 1);
        assert_eq!(default_max_level(512), 2);
        assert_eq!(default_max_level(1 << 16), 8);
        assert_eq!(default_max_level(3_000_000), 8);
        assert_eq!(deepest_level(3_000_000), Some(14));
        let smooth = |mut r: usize| {
            for p in [2, 3, 5] {
                while r.is_multiple_of(p) {
                    r /= p;
                }
            }
            r == 1
        };
        for n in 1..2000 {
            let m = fast_len(n);
            assert!(m >= n && smooth(m), "{n} -> {m}");
            assert!((n..m).all(|j| !smooth(j)), "{n} -> {m}");
        }
    }

    #[test]
    fn errors_name_the_problem() {
        let msg = |r: Result<Kurtogram, SignalError>| r.unwrap_err().to_string();
        assert_eq!(
            msg(fast_kurtogram(&[], 1000.0, 1)),
            "the signal is empty: it has no samples"
        );
        let mut x = gaussian(1024, 2);
        x[7] = f64::NAN;
        assert!(msg(fast_kurtogram(&x, 1000.0, 1)).contains("sample 7 of the signal is not finite"));
        let x = gaussian(1024, 2);
        assert!(msg(fast_kurtogram(&x, 0.0, 1)).contains("sample rate must be positive"));
        assert!(msg(fast_kurtogram(&x, f64::NAN, 1)).contains("sample rate must be positive"));
        let short = gaussian(255, 2);
        assert_eq!(
            msg(fast_kurtogram(&short, 1000.0, 1)),
            "the signal has 255 samples: the fast kurtogram needs at least 256 (level 1 splits [0, fs/2] into two bands, each of which must hold at least 64 samples)"
        );
        assert!(fast_kurtogram(&gaussian(256, 2), 1000.0, 1).is_ok());
        assert_eq!(
            msg(fast_kurtogram(&x, 1000.0, 4)),
            "max_level 4 is too deep for a signal of 1024 samples: its narrowest bands would hold fewer than 64 samples; the deepest level this length allows is 3"
        );
        assert!(fast_kurtogram(&x, 1000.0, 3).is_ok());
        assert_eq!(
            msg(fast_kurtogram(&[2.5; 1024], 1000.0, 3)),
            "the signal is constant (every sample is 2.5): it has no frequency band to analyse"
        );
    }

    #[test]
    fn level_zero_only_and_extreme_scales() {
        let x = gaussian(4096, 9);
        let k = fast_kurtogram(&x, 1000.0, 0).unwrap();
        assert_eq!(k.levels.len(), 1);
        assert_eq!(k.best.low_hz, 0.0);
        assert_eq!(k.best.high_hz, 500.0);
        // Kurtosis does not depend on scale, even at the edges of double precision.
        let reference = fast_kurtogram(&x, 1000.0, 3).unwrap();
        for scale in [1e-300, 1e140] {
            let y: Vec<f64> = x.iter().map(|v| v * scale).collect();
            let k = fast_kurtogram(&y, 1000.0, 3).unwrap();
            for (a, b) in k.levels.iter().zip(&reference.levels) {
                for (p, q) in a.kurtosis.iter().zip(&b.kurtosis) {
                    assert!(p.is_finite() && (p - q).abs() < 1e-6, "{scale}: {p} {q}");
                }
            }
        }
    }

    #[test]
    fn a_band_without_content_has_kurtosis_zero() {
        // A tone on an FFT bin in the lowest eighth: the other bands of level 3 hold only
        // the tone's taper leakage (none beyond the support) and rounding.
        let (n, fs) = (4096, 8192.0);
        let x: Vec<f64> = (0..n)
            .map(|i| (TAU * 100.0 * i as f64 / fs).sin())
            .collect();
        let k = fast_kurtogram(&x, fs, 3).unwrap();
        let level3 = k.levels.iter().find(|l| l.level == 3.0).unwrap();
        assert!(
            (level3.kurtosis[0] + 1.0).abs() < 1e-6,
            "{:?}",
            level3.kurtosis
        );
        assert!(
            level3.kurtosis[2..].iter().all(|&v| v == 0.0),
            "{:?}",
            level3.kurtosis
        );
        assert!(k.best.kurtosis == 0.0 && k.best.level > 0.0, "{:?}", k.best);
    }
}
