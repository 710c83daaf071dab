//! Signal processing for simulated accelerometer signals: amplitude spectra, Welch power
//! spectral density, envelope (Hilbert) analysis, order tracking, spectrograms and peak
//! picking.
//!
//! ## Conventions
//!
//! - A signal is a `&[f64]` of samples taken at a uniform sample rate `fs` in Hz; sample
//!   `i` is at time `i / fs`. Every frequency is in Hz; orders are in cycles per shaft
//!   revolution.
//! - Spectra are **single-sided** with `n / 2 + 1` bins at `k fs / n` for a block of `n`
//!   samples (the last bin is the Nyquist frequency when `n` is even).
//! - **Amplitude spectra** ([`Spectrum`], [`OrderSpectrum`], [`Spectrogram`]) are scaled
//!   so that a sinusoid `A cos(2 pi f t + phase)` with `f` on a bin shows a peak of `A`:
//!   the bin magnitude is divided by the coherent gain of the window (the sum of its
//!   weights) and doubled except at DC and Nyquist. A constant `c` shows `c` at DC.
//! - **Power spectral densities** ([`Psd`]) are one-sided in units²/Hz: their integral
//!   over frequency is the mean square of the (mean-removed) signal.
//! - The Hann window is the periodic ("DFT-even") one, `w[i] = (1 - cos(2 pi i / n)) / 2`,
//!   whose sidelobes vanish exactly at the bins, so that on-bin sinusoids are read exactly.
//! - Functions never panic on bad input: they return a [`SignalError`]. Samples must be
//!   finite.
//!
//! The FFTs are computed by `realfft` (over `rustfft`), for any length.

use std::sync::Arc;

use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use serde::Serialize;
use thiserror::Error;

#[cfg(test)]
mod tests;

/// Why a signal-processing request cannot be carried out.
#[derive(Debug, Clone, PartialEq, Error, Serialize)]
pub enum SignalError {
    /// The signal has no samples.
    #[error("the signal is empty: it has no samples")]
    EmptySignal,
    /// The sample rate is zero, negative, not finite or above [`MAX_SAMPLE_RATE`].
    #[error("the sample rate must be positive and at most 1e12 Hz, got {0} Hz")]
    InvalidSampleRate(f64),
    /// A sample's magnitude is above [`MAX_SAMPLE`].
    #[error("sample {index} of the signal is {value:e}: samples must be at most 1e150 in magnitude (their squares and sums must stay within double precision)")]
    SampleTooLarge {
        /// Index of the first offending sample.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A sample is NaN or infinite.
    #[error("sample {index} of the signal is not finite ({value})")]
    NonFiniteSample {
        /// Index of the first offending sample.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A segment length of zero samples was asked for.
    #[error("the segment length must be at least 1 sample, got 0")]
    ZeroSegment,
    /// The segment is longer than the signal.
    #[error("the segment ({segment} samples) is longer than the signal ({len} samples)")]
    SegmentTooLong {
        /// Requested segment length in samples.
        segment: usize,
        /// Length of the signal in samples.
        len: usize,
    },
    /// The overlap fraction is outside `[0, 1)`.
    #[error("the segment overlap must be a fraction in [0, 1), got {0}")]
    InvalidOverlap(f64),
    /// The band-pass band is not inside `(0, fs/2)` or its edges are not increasing.
    #[error("the band ({low} Hz, {high} Hz) must satisfy 0 < low < high < fs/2 = {nyquist} Hz")]
    InvalidBand {
        /// Lower edge in Hz.
        low: f64,
        /// Upper edge in Hz.
        high: f64,
        /// The Nyquist frequency `fs / 2` in Hz.
        nyquist: f64,
    },
    /// The band-pass band is so narrow that no frequency bin of the signal falls in it.
    #[error(
        "no frequency bin falls in the band ({low} Hz, {high} Hz): the bin spacing is {resolution} Hz"
    )]
    EmptyBand {
        /// Lower edge in Hz.
        low: f64,
        /// Upper edge in Hz.
        high: f64,
        /// Frequency resolution `fs / n` of the signal in Hz.
        resolution: f64,
    },
    /// The shaft angles and the signal have different lengths.
    #[error("shaft_revs has {revs} values but the signal has {signal} samples")]
    LengthMismatch {
        /// Length of the signal.
        signal: usize,
        /// Length of the shaft-angle vector.
        revs: usize,
    },
    /// A shaft angle is NaN or infinite.
    #[error("shaft angle {index} is not finite ({value})")]
    NonFiniteShaftAngle {
        /// Index of the first offending value.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The shaft angle does not increase strictly from one sample to the next.
    #[error(
        "shaft_revs must increase strictly, but shaft_revs[{index}] = {value} does not exceed the value before it ({previous})"
    )]
    NotIncreasing {
        /// Index of the first sample that does not increase.
        index: usize,
        /// Its value in revolutions.
        value: f64,
        /// The value before it in revolutions.
        previous: f64,
    },
    /// Zero samples per revolution were asked for.
    #[error("samples_per_rev must be at least 1, got 0")]
    ZeroSamplesPerRev,
    /// The shaft turns too little to give two samples on the angle grid.
    #[error(
        "the shaft turns only {revolutions} revolutions: fewer than 2 angular samples at {samples_per_rev} samples per revolution"
    )]
    TooFewRevolutions {
        /// Revolutions turned over the signal.
        revolutions: f64,
        /// Requested samples per revolution.
        samples_per_rev: usize,
    },
    /// The FFT library reported an error (an internal fault, not bad input).
    #[error("FFT failed: {0}")]
    Fft(String),
    /// Every sample has the same value: a fast kurtogram (of the signal less its mean)
    /// has no content in any band.
    #[error("the signal is constant (every sample is {0}): it has no frequency band to analyse")]
    ConstantSignal(f64),
    /// The signal is too short for level 1 of the fast kurtogram
    /// ([`crate::diagnose::kurtogram`]).
    #[error("the signal has {len} samples: the fast kurtogram needs at least {min} (level 1 splits [0, fs/2] into two bands, each of which must hold at least {band_samples} samples)")]
    TooShortForKurtogram {
        /// Length of the signal in samples.
        len: usize,
        /// The shortest length accepted, in samples.
        min: usize,
        /// The fewest samples a band must hold.
        band_samples: usize,
    },
    /// The fast kurtogram was asked for a level deeper than the signal's length allows.
    #[error("max_level {max_level} is too deep for a signal of {len} samples: its narrowest bands would hold fewer than {band_samples} samples; the deepest level this length allows is {deepest}")]
    KurtogramTooDeep {
        /// The requested deepest level.
        max_level: usize,
        /// Length of the signal in samples.
        len: usize,
        /// The deepest level the length allows.
        deepest: usize,
        /// The fewest samples a band must hold.
        band_samples: usize,
    },
    /// A count (a mesh order, a number of harmonics or sidebands) is zero.
    #[error("{name} must be at least 1, got 0")]
    ZeroCount {
        /// The name of the argument.
        name: &'static str,
    },
    /// The mesh order is above the highest order a time-synchronous average holds.
    #[error("mesh_order {mesh_order} is above {nyquist}, the highest order (L/2) a time-synchronous average of L = {len} samples holds")]
    MeshOrderAboveNyquist {
        /// The requested mesh order (the gear's tooth count).
        mesh_order: usize,
        /// Length of the average in samples (one revolution).
        len: usize,
        /// The highest order it holds, `len / 2`.
        nyquist: usize,
    },
    /// An order asked of a time-synchronous average (a harmonic of the mesh order or a
    /// sideband of it) lies outside the orders it holds.
    #[error("order {order} is outside the orders 1..={nyquist} that a time-synchronous average of {len} samples holds")]
    OrderOutOfRange {
        /// The order, in events per revolution (negative below order 0).
        order: i64,
        /// Length of the average in samples.
        len: usize,
        /// The highest order it holds, `len / 2`.
        nyquist: usize,
    },
    /// An indicator divides by the amplitude of the mesh order, which is zero.
    #[error("the time-synchronous average has zero amplitude at mesh order {order} (and the harmonics counted): {indicator} divides by it")]
    ZeroMeshAmplitude {
        /// The mesh order (or the harmonic) in events per revolution.
        order: usize,
        /// The indicator that needs it.
        indicator: &'static str,
    },
    /// The baseline residual variance of NA4 is not positive and finite.
    #[error("the baseline residual variance must be positive and finite, got {0}")]
    InvalidBaselineVariance(f64),
}

/// The window applied to a block of samples before its FFT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Window {
    /// No window (all weights 1): exact for on-bin sinusoids, strong leakage otherwise.
    Rectangular,
    /// Periodic Hann window `(1 - cos(2 pi i / n)) / 2`: low leakage (sidelobes fall as
    /// `1/f³`), a main lobe of ±2 bins; exact on bins and, with [`peaks`] refinement,
    /// accurate between them.
    Hann,
}

/// A single-sided amplitude spectrum: a sinusoid of amplitude `A` on a bin shows `A`.
#[derive(Debug, Clone, Serialize)]
pub struct Spectrum {
    /// Bin frequencies in Hz, `k fs / n` for `k = 0 ..= n / 2`.
    pub freq_hz: Vec<f64>,
    /// Amplitude at each bin, in the units of the signal.
    pub amplitude: Vec<f64>,
}

/// A one-sided power spectral density estimate.
#[derive(Debug, Clone, Serialize)]
pub struct Psd {
    /// Bin frequencies in Hz, `k fs / segment` for `k = 0 ..= segment / 2`.
    pub freq_hz: Vec<f64>,
    /// Power spectral density at each bin in units²/Hz (one-sided: the integral over
    /// `[0, fs/2]` is the variance).
    pub psd: Vec<f64>,
}

/// A single-sided amplitude spectrum over shaft orders (cycles per revolution).
#[derive(Debug, Clone, Serialize)]
pub struct OrderSpectrum {
    /// Orders of the bins in cycles per revolution, `k samples_per_rev / m` for a
    /// resampled signal of `m` angular samples (see [`order_spectrum`]).
    pub order: Vec<f64>,
    /// Amplitude at each order, in the units of the signal.
    pub amplitude: Vec<f64>,
}

/// A short-time amplitude spectrum (Hann window) of a signal.
#[derive(Debug, Clone, Serialize)]
pub struct Spectrogram {
    /// Time of each segment's centre in s: `(start + (segment - 1) / 2) / fs`.
    pub time_s: Vec<f64>,
    /// Bin frequencies in Hz, `k fs / segment` for `k = 0 ..= segment / 2`.
    pub freq_hz: Vec<f64>,
    /// Amplitudes indexed `[time][freq]`, scaled as a [`Spectrum`].
    pub amplitude: Vec<Vec<f64>>,
}

/// A spectral peak, refined between bins.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peak {
    /// Frequency of the peak in Hz.
    pub freq_hz: f64,
    /// Amplitude of the peak, in the units of the spectrum.
    pub amplitude: f64,
}

/// The root-mean-square value of `x`; `0.0` for an empty slice.
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// The single-sided amplitude spectrum of the whole of `x` under `window`.
///
/// The mean is not removed (a constant `c` shows `c` at 0 Hz). Any length works; the
/// frequency resolution is `fs / x.len()`.
///
/// # Errors
/// An empty or non-finite signal, or a sample rate that is not positive and finite.
pub fn amplitude_spectrum(x: &[f64], fs: f64, window: Window) -> Result<Spectrum, SignalError> {
    amplitude_spectrum_planned(x, fs, window, &mut RealFftPlanner::new())
}

/// [`amplitude_spectrum`] with the plans of `planner` (a caller that transforms the same
/// length several times plans it once: for millions of points the plan's twiddle factors
/// cost as much as the transform).
pub(crate) fn amplitude_spectrum_planned(
    x: &[f64],
    fs: f64,
    window: Window,
    planner: &mut RealFftPlanner<f64>,
) -> Result<Spectrum, SignalError> {
    check_signal(x)?;
    check_fs(fs)?;
    let n = x.len();
    let w = window_weights(window, n);
    let r2c = planner.plan_fft_forward(n);
    Ok(Spectrum {
        freq_hz: bin_frequencies(n, fs),
        amplitude: windowed_amplitudes(x, &w, &r2c)?,
    })
}

/// `x` low-passed at `cut` Hz by an FFT brick wall (the bins above `cut` set to zero; the
/// record taken as periodic), the anti-alias filter before a resampling on a grid
/// coarser than the time samples. `x` is non-empty and finite (the callers check).
pub(crate) fn low_pass(x: &[f64], fs: f64, cut: f64) -> Result<Vec<f64>, SignalError> {
    let n = x.len();
    let mut planner = RealFftPlanner::<f64>::new();
    let r2c = planner.plan_fft_forward(n);
    let c2r = planner.plan_fft_inverse(n);
    let mut input = x.to_vec();
    let mut spectrum = r2c.make_output_vec();
    fft_forward(&r2c, &mut input, &mut spectrum)?;
    for (k, c) in spectrum.iter_mut().enumerate() {
        if k as f64 * fs / n as f64 > cut {
            *c = Complex::new(0.0, 0.0);
        }
    }
    // The bins kept are below the Nyquist bin, and the DC bin is real: the inverse's
    // input is consistent.
    spectrum[0].im = 0.0;
    let mut out = c2r.make_output_vec();
    fft_inverse(&c2r, &mut spectrum, &mut out)?;
    Ok(out.iter().map(|v| v / n as f64).collect())
}

/// Welch's averaged-periodogram estimate of the one-sided power spectral density.
///
/// `x` is cut into segments of `segment` samples that overlap by the fraction `overlap`
/// (`floor(overlap * segment)` samples; trailing samples that do not fill a segment are
/// dropped). Each segment has its mean removed, is weighted by a Hann window and its
/// periodogram is scaled by `1 / (fs sum(w²))` and doubled except at DC and Nyquist; the
/// periodograms are averaged. The integral of the result over frequency estimates the
/// variance of the signal (Parseval).
///
/// # Errors
/// An empty or non-finite signal, a bad sample rate, `segment` zero or longer than the
/// signal, or `overlap` outside `[0, 1)`.
pub fn welch(x: &[f64], fs: f64, segment: usize, overlap: f64) -> Result<Psd, SignalError> {
    check_signal(x)?;
    check_fs(fs)?;
    let step = segment_step(x.len(), segment, overlap)?;
    let w = window_weights(Window::Hann, segment);
    let norm = fs * w.iter().map(|v| v * v).sum::<f64>();
    let r2c = RealFftPlanner::<f64>::new().plan_fft_forward(segment);
    let bins = segment / 2 + 1;
    let mut psd = vec![0.0; bins];
    let mut count = 0usize;
    let mut input = r2c.make_input_vec();
    let mut output = r2c.make_output_vec();
    for start in (0..=x.len() - segment).step_by(step) {
        let seg = &x[start..start + segment];
        let mean = seg.iter().sum::<f64>() / segment as f64;
        for ((dst, &v), &wi) in input.iter_mut().zip(seg).zip(&w) {
            *dst = (v - mean) * wi;
        }
        fft_forward(&r2c, &mut input, &mut output)?;
        for (k, (p, c)) in psd.iter_mut().zip(&output).enumerate() {
            *p += single_sided_factor(k, segment) * c.norm_sqr();
        }
        count += 1;
    }
    let scale = 1.0 / (norm * count as f64);
    psd.iter_mut().for_each(|p| *p *= scale);
    Ok(Psd {
        freq_hz: bin_frequencies(segment, fs),
        psd,
    })
}

/// The envelope of `x`: the magnitude of its analytic signal `x + i H[x]`, with the
/// Hilbert transform `H` computed by FFT over the whole signal (so the signal is treated
/// as periodic; expect end effects over a few periods of the lowest frequency present).
///
/// With `band = Some((low, high))`, `x` is first band-pass filtered by an FFT brick wall
/// that keeps the bins with `low <= f <= high` (the usual first step of envelope
/// analysis: isolate a resonance excited by the impacts or modulation of interest). The
/// DC and Nyquist bins take no part in the Hilbert transform.
///
/// # Errors
/// An empty or non-finite signal, a bad sample rate, a band outside `0 < low < high <
/// fs/2`, or a band that contains no bin.
pub fn envelope(x: &[f64], fs: f64, band: Option<(f64, f64)>) -> Result<Vec<f64>, SignalError> {
    envelope_planned(x, fs, band, &mut RealFftPlanner::new())
}

/// [`envelope`] with the plans of `planner` (see [`amplitude_spectrum_planned`]).
pub(crate) fn envelope_planned(
    x: &[f64],
    fs: f64,
    band: Option<(f64, f64)>,
    planner: &mut RealFftPlanner<f64>,
) -> Result<Vec<f64>, SignalError> {
    check_signal(x)?;
    check_fs(fs)?;
    let n = x.len();
    if let Some((low, high)) = band {
        check_band(low, high, fs)?;
    }
    let r2c = planner.plan_fft_forward(n);
    let c2r = planner.plan_fft_inverse(n);
    let mut input = x.to_vec();
    let mut spectrum = r2c.make_output_vec();
    fft_forward(&r2c, &mut input, &mut spectrum)?;

    let even_nyquist = has_nyquist_bin(n).then_some(n / 2);
    let filtered: Vec<f64> = match band {
        None => x.to_vec(),
        Some((low, high)) => {
            let df = fs / n as f64;
            let mut kept = 0usize;
            for (k, c) in spectrum.iter_mut().enumerate() {
                let f = k as f64 * df;
                if f < low || f > high {
                    *c = Complex::new(0.0, 0.0);
                } else {
                    kept += 1;
                }
            }
            if kept == 0 {
                return Err(SignalError::EmptyBand {
                    low,
                    high,
                    resolution: df,
                });
            }
            // The band excludes DC and Nyquist, so the inverse input is consistent.
            let mut half = spectrum.clone();
            let mut out = c2r.make_output_vec();
            fft_inverse(&c2r, &mut half, &mut out)?;
            out.iter().map(|v| v / n as f64).collect()
        }
    };

    // H[x] has the spectrum -i sign(f) X(f): on the positive bins multiply by -i, and drop
    // DC and Nyquist (whose Hilbert transform is zero).
    let mut hilbert_spec: Vec<Complex<f64>> = spectrum
        .iter()
        .enumerate()
        .map(|(k, c)| {
            if k == 0 || Some(k) == even_nyquist {
                Complex::new(0.0, 0.0)
            } else {
                Complex::new(c.im, -c.re)
            }
        })
        .collect();
    let mut hilbert = c2r.make_output_vec();
    fft_inverse(&c2r, &mut hilbert_spec, &mut hilbert)?;
    let scale = 1.0 / n as f64;
    Ok(filtered
        .iter()
        .zip(&hilbert)
        .map(|(re, im)| magnitude(*re, im * scale))
        .collect())
}

/// The envelope spectrum of `x`: the Hann amplitude spectrum of [`envelope`]`(x, fs,
/// band)` with its mean removed. Amplitude modulation `(1 + m cos(2 pi fm t))` of a
/// carrier of unit amplitude shows a line of height `m` at `fm`.
///
/// # Errors
/// As [`envelope`].
pub fn envelope_spectrum(
    x: &[f64],
    fs: f64,
    band: Option<(f64, f64)>,
) -> Result<Spectrum, SignalError> {
    let mut env = envelope(x, fs, band)?;
    let mean = env.iter().sum::<f64>() / env.len() as f64;
    env.iter_mut().for_each(|v| *v -= mean);
    amplitude_spectrum(&env, fs, Window::Hann)
}

/// The order spectrum of `x`: computed-order tracking.
///
/// `shaft_revs[i]` is the cumulative shaft angle in revolutions at sample `i`, strictly
/// increasing. `x` is resampled by linear interpolation onto the uniform angle grid
/// `shaft_revs[0] + j / samples_per_rev`, `j = 0 .. m` with `m = floor(R
/// samples_per_rev)` for the `R` revolutions turned (the grid spans `[first, last)`, one
/// period), and the Hann amplitude spectrum of the resampled signal is returned over
/// orders (cycles per revolution), `k samples_per_rev / m` up to `samples_per_rev / 2`. A
/// component locked to the shaft at order `q` shows a sharp line at `q` whatever the speed
/// profile; for a whole number of revolutions the resolution is exactly `1 / R` and whole
/// orders fall on bins.
///
/// `fs` is only validated: the resampling uses the shaft angles alone. Choose
/// `samples_per_rev` so that the highest order present stays below `samples_per_rev / 2`
/// (there is no anti-alias filter). Linear interpolation between time samples attenuates
/// a component of frequency `f` by about `(pi f / fs)² / 3` on average: 0.8 % at `fs =
/// 20 f`, 0.4 % at `fs = 30 f`.
///
/// # Errors
/// An empty or non-finite signal, a bad sample rate, `shaft_revs` of another length,
/// non-finite or not strictly increasing, `samples_per_rev` zero, or a run that turns
/// less than two angular samples.
pub fn order_spectrum(
    x: &[f64],
    fs: f64,
    shaft_revs: &[f64],
    samples_per_rev: usize,
) -> Result<OrderSpectrum, SignalError> {
    check_signal(x)?;
    check_fs(fs)?;
    if shaft_revs.len() != x.len() {
        return Err(SignalError::LengthMismatch {
            signal: x.len(),
            revs: shaft_revs.len(),
        });
    }
    if let Some((index, &value)) = shaft_revs.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(SignalError::NonFiniteShaftAngle { index, value });
    }
    if let Some(i) = (1..shaft_revs.len()).find(|&i| shaft_revs[i] <= shaft_revs[i - 1]) {
        return Err(SignalError::NotIncreasing {
            index: i,
            value: shaft_revs[i],
            previous: shaft_revs[i - 1],
        });
    }
    if samples_per_rev == 0 {
        return Err(SignalError::ZeroSamplesPerRev);
    }
    let first = shaft_revs[0];
    let last = shaft_revs[shaft_revs.len() - 1];
    let revolutions = last - first;
    let spr = samples_per_rev as f64;
    // The grid covers [first, last) as one period: m = floor(revolutions * spr) points, so
    // that a whole number of revolutions R gives an order resolution of exactly 1 / R.
    // A tiny tolerance keeps R spr whole when it is whole up to rounding.
    let points = (revolutions * spr * (1.0 + 1e-12)).floor();
    if points < 2.0 {
        return Err(SignalError::TooFewRevolutions {
            revolutions,
            samples_per_rev,
        });
    }
    let m = points as usize;
    let mut resampled = Vec::with_capacity(m);
    let mut i = 0usize;
    for j in 0..m {
        let angle = (first + j as f64 / spr).min(last);
        while i + 2 < shaft_revs.len() && shaft_revs[i + 1] < angle {
            i += 1;
        }
        let (a0, a1) = (shaft_revs[i], shaft_revs[i + 1]);
        let t = ((angle - a0) / (a1 - a0)).clamp(0.0, 1.0);
        resampled.push(x[i] + t * (x[i + 1] - x[i]));
    }
    let spectrum = amplitude_spectrum(&resampled, spr, Window::Hann)?;
    Ok(OrderSpectrum {
        order: spectrum.freq_hz,
        amplitude: spectrum.amplitude,
    })
}

/// The spectrogram of `x`: Hann amplitude spectra (scaled as [`amplitude_spectrum`], mean
/// not removed) of segments of `segment` samples overlapping by the fraction `overlap`
/// (`floor(overlap * segment)` samples; trailing samples that do not fill a segment are
/// dropped).
///
/// # Errors
/// As [`welch`].
pub fn spectrogram(
    x: &[f64],
    fs: f64,
    segment: usize,
    overlap: f64,
) -> Result<Spectrogram, SignalError> {
    check_signal(x)?;
    check_fs(fs)?;
    let step = segment_step(x.len(), segment, overlap)?;
    let w = window_weights(Window::Hann, segment);
    let r2c = RealFftPlanner::<f64>::new().plan_fft_forward(segment);
    let mut time_s = Vec::new();
    let mut amplitude = Vec::new();
    for start in (0..=x.len() - segment).step_by(step) {
        time_s.push((start as f64 + (segment as f64 - 1.0) / 2.0) / fs);
        amplitude.push(windowed_amplitudes(&x[start..start + segment], &w, &r2c)?);
    }
    Ok(Spectrogram {
        time_s,
        freq_hz: bin_frequencies(segment, fs),
        amplitude,
    })
}

/// The `count` largest local maxima of `s`, at least `min_separation_hz` apart, sorted by
/// amplitude descending.
///
/// A local maximum is a bin higher than its left neighbour and not lower than its right
/// one (the first and last bins count when higher than their single neighbour). Each
/// interior maximum is refined by fitting a parabola to the logarithm of the three
/// amplitudes around it: the vertex gives the frequency (`f_k + p df`) and the amplitude
/// (maxima whose neighbours are below `1e-9` of them, as an on-bin tone without a window,
/// are left as they are). For a Hann spectrum of an isolated sinusoid `d` bins off a bin
/// this is the closed-form bias of the method: the frequency is within 1.6 % of a bin for
/// every `d` (0.8 % at `d = 0.1`, 1.6 % near `d = 0.3`), the amplitude within 1.5 % for
/// `|d| <= 0.3`, rising to +3.8 % at the half-bin worst case `d = 0.5`. Peaks are taken greedily from the highest, skipping
/// any closer than `min_separation_hz` (refined frequencies) to one already taken.
/// Non-finite or non-positive amplitudes are never peaks; a malformed spectrum (lengths
/// differing) is read over the shorter of its two vectors.
pub fn peaks(s: &Spectrum, count: usize, min_separation_hz: f64) -> Vec<Peak> {
    let n = s.freq_hz.len().min(s.amplitude.len());
    let a = &s.amplitude[..n];
    let f = &s.freq_hz[..n];
    let usable = |v: f64| v.is_finite() && v > 0.0;
    let mut candidates = Vec::new();
    for i in 0..n {
        if !usable(a[i]) {
            continue;
        }
        let left_ok = i == 0 || a[i] > a[i - 1] || a[i - 1].is_nan();
        let right_ok = i + 1 == n || a[i] >= a[i + 1] || a[i + 1].is_nan();
        if n > 1 && !(left_ok && right_ok) {
            continue;
        }
        candidates.push(refine(f, a, i));
    }
    candidates.sort_by(|p, q| q.amplitude.total_cmp(&p.amplitude));
    let separation = if min_separation_hz.is_finite() {
        min_separation_hz.max(0.0)
    } else {
        0.0
    };
    let mut chosen: Vec<Peak> = Vec::with_capacity(count.min(candidates.len()));
    for p in candidates {
        if chosen.len() >= count {
            break;
        }
        if chosen
            .iter()
            .all(|q| (q.freq_hz - p.freq_hz).abs() >= separation)
        {
            chosen.push(p);
        }
    }
    chosen
}

/// Parabolic interpolation of the log amplitude over bins `i - 1, i, i + 1`.
fn refine(f: &[f64], a: &[f64], i: usize) -> Peak {
    let unrefined = Peak {
        freq_hz: f[i],
        amplitude: a[i],
    };
    if i == 0 || i + 1 >= a.len() {
        return unrefined;
    }
    let (l, c, r) = (a[i - 1], a[i], a[i + 1]);
    // Neighbours at rounding level (an on-bin tone without a window) carry no shape.
    let floor = c * 1e-9;
    if !(l > floor && r > floor && l.is_finite() && r.is_finite()) {
        return unrefined;
    }
    let (alpha, beta, gamma) = (l.ln(), c.ln(), r.ln());
    let curvature = alpha - 2.0 * beta + gamma;
    if curvature >= 0.0 || !curvature.is_finite() {
        return unrefined;
    }
    let p = (0.5 * (alpha - gamma) / curvature).clamp(-0.5, 0.5);
    let df = if p >= 0.0 {
        f[i + 1] - f[i]
    } else {
        f[i] - f[i - 1]
    };
    Peak {
        freq_hz: f[i] + p * df,
        amplitude: (beta - 0.25 * (alpha - gamma) * p).exp(),
    }
}

/// The largest sample magnitude a signal analysis takes: spectra and envelopes square and
/// sum samples, and `1e150` squared times any realistic length stays far below the
/// overflow of double precision (about `1.8e308`).
pub const MAX_SAMPLE: f64 = 1e150;

/// The highest sample rate a signal analysis takes, Hz (a terahertz: far beyond any
/// vibration sensor, and low enough that every bin frequency stays finite).
pub const MAX_SAMPLE_RATE: f64 = 1e12;

pub(crate) fn check_signal(x: &[f64]) -> Result<(), SignalError> {
    if x.is_empty() {
        return Err(SignalError::EmptySignal);
    }
    match x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((index, &value)) => Err(SignalError::NonFiniteSample { index, value }),
        None => match x.iter().enumerate().find(|(_, v)| v.abs() > MAX_SAMPLE) {
            Some((index, &value)) => Err(SignalError::SampleTooLarge { index, value }),
            None => Ok(()),
        },
    }
}

pub(crate) fn check_fs(fs: f64) -> Result<(), SignalError> {
    if fs > 0.0 && fs <= MAX_SAMPLE_RATE {
        Ok(())
    } else {
        Err(SignalError::InvalidSampleRate(fs))
    }
}

fn check_band(low: f64, high: f64, fs: f64) -> Result<(), SignalError> {
    let nyquist = fs / 2.0;
    if low > 0.0 && low < high && high < nyquist {
        Ok(())
    } else {
        Err(SignalError::InvalidBand { low, high, nyquist })
    }
}

/// Validates the segmentation and returns the hop between segment starts.
fn segment_step(len: usize, segment: usize, overlap: f64) -> Result<usize, SignalError> {
    if segment == 0 {
        return Err(SignalError::ZeroSegment);
    }
    if segment > len {
        return Err(SignalError::SegmentTooLong { segment, len });
    }
    if !(0.0..1.0).contains(&overlap) {
        return Err(SignalError::InvalidOverlap(overlap));
    }
    let overlapping = ((overlap * segment as f64).floor() as usize).min(segment - 1);
    Ok(segment - overlapping)
}

fn window_weights(window: Window, n: usize) -> Vec<f64> {
    match window {
        Window::Rectangular => vec![1.0; n],
        // A one-sample periodic Hann window would be all zero: use the identity instead.
        Window::Hann if n == 1 => vec![1.0],
        Window::Hann => {
            // cos(2 pi i / n) by rotation from an exact value every ANCHOR samples (a
            // cosine per sample costs as much as the transform for millions of points);
            // the rotation's rounding stays below 2 ANCHOR eps, about 3e-14.
            const ANCHOR: usize = 64;
            let step = 2.0 * std::f64::consts::PI / n as f64;
            let (s1, c1) = step.sin_cos();
            let mut w = Vec::with_capacity(n);
            let (mut c, mut s) = (1.0, 0.0);
            for i in 0..n {
                if i % ANCHOR == 0 {
                    (s, c) = (step * i as f64).sin_cos();
                }
                w.push(0.5 * (1.0 - c));
                (c, s) = (c * c1 - s * s1, s * c1 + c * s1);
            }
            w
        }
    }
}

/// `|re + i im|`: the square root of the sum of squares, or `hypot` where that would
/// overflow or underflow (libm's `hypot` is several times slower, which shows over
/// millions of bins).
fn magnitude(re: f64, im: f64) -> f64 {
    let m = (re * re + im * im).sqrt();
    if m.is_finite() && m > 1e-150 {
        m
    } else {
        re.hypot(im)
    }
}

fn bin_frequencies(n: usize, fs: f64) -> Vec<f64> {
    (0..=n / 2).map(|k| k as f64 * fs / n as f64).collect()
}

/// Whether a block of `n` samples has a bin at exactly `fs / 2` (`n` even).
/// (Bitwise rather than `is_multiple_of`, which needs Rust 1.87 > the workspace's 1.80.)
pub(crate) fn has_nyquist_bin(n: usize) -> bool {
    n & 1 == 0
}

/// 2 for the bins that stand for a positive and a negative frequency, 1 at DC and at the
/// Nyquist bin of an even length.
pub(crate) fn single_sided_factor(k: usize, n: usize) -> f64 {
    if k == 0 || (has_nyquist_bin(n) && k == n / 2) {
        1.0
    } else {
        2.0
    }
}

/// The single-sided amplitudes of `x` weighted by `w`, corrected for the coherent gain.
fn windowed_amplitudes(
    x: &[f64],
    w: &[f64],
    r2c: &Arc<dyn RealToComplex<f64>>,
) -> Result<Vec<f64>, SignalError> {
    let n = x.len();
    let mut input: Vec<f64> = x.iter().zip(w).map(|(v, wi)| v * wi).collect();
    let mut output = r2c.make_output_vec();
    fft_forward(r2c, &mut input, &mut output)?;
    let gain: f64 = w.iter().sum();
    Ok(output
        .iter()
        .enumerate()
        .map(|(k, c)| single_sided_factor(k, n) * magnitude(c.re, c.im) / gain)
        .collect())
}

pub(crate) fn fft_forward(
    r2c: &Arc<dyn RealToComplex<f64>>,
    input: &mut [f64],
    output: &mut [Complex<f64>],
) -> Result<(), SignalError> {
    r2c.process(input, output)
        .map_err(|e| SignalError::Fft(e.to_string()))
}

pub(crate) fn fft_inverse(
    c2r: &Arc<dyn ComplexToReal<f64>>,
    input: &mut [Complex<f64>],
    output: &mut [f64],
) -> Result<(), SignalError> {
    // The DC bin (and the Nyquist bin of an even length) of a real signal are real.
    let n = output.len();
    if let Some(c) = input.first_mut() {
        c.im = 0.0;
    }
    if has_nyquist_bin(n) {
        if let Some(c) = input.last_mut() {
            c.im = 0.0;
        }
    }
    c2r.process(input, output)
        .map_err(|e| SignalError::Fft(e.to_string()))
}
