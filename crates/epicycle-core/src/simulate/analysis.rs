//! The analyses of a simulated signal that `epicycle simulate` writes: the amplitude
//! spectrum and the order spectrum of the signal with its mean removed, the Welch PSD, the
//! envelope spectrum and the spectrogram. In one place so that the command-line tool runs
//! them as [`super::SimulationSettings::memory_bytes`] counts them, and every result is
//! checked to be finite before anything is written.

use crate::error::AnalysisError;
use crate::signal::{self, OrderSpectrum, Psd, SignalError, Spectrogram, Spectrum};

use super::{sig, Simulation};

/// Segment of the Welch PSD, samples (the whole signal when shorter).
pub const WELCH_SEGMENT: usize = 1 << 14;

/// Segment of the spectrogram, samples (the whole signal when shorter).
pub const SPECTROGRAM_SEGMENT: usize = 4096;

/// Angular samples per sun revolution of the order spectrum.
pub const ORDER_SAMPLES_PER_REV: usize = 256;

/// Peak heap bytes per output sample of [`analyse`] beyond the simulation's own series
/// (the signal without its mean, the spectra, the envelope, the spectrogram and the FFT
/// work space of the worst length). `tests/simulate_limits.rs` measures it.
pub const BYTES_PER_SAMPLE: f64 = 350.0;

/// Peak heap bytes per point of the order spectrum (the resampled signal, its spectrum
/// and the FFT work space).
pub const BYTES_PER_ORDER_POINT: f64 = 220.0;

/// Bytes that do not grow with the run (segments, plans, the model), counted once.
pub const FIXED_BYTES: f64 = 64.0 * 1024.0 * 1024.0;

/// The analyses of one simulated signal.
#[derive(Debug, Clone)]
pub struct SignalAnalyses {
    /// Mean of the signal (the static load), m/s².
    pub mean: f64,
    /// Amplitude spectrum (Hann) of the signal with its mean removed.
    pub spectrum: Spectrum,
    /// Welch PSD, segments of [`WELCH_SEGMENT`] samples overlapping by half.
    pub welch: Psd,
    /// Envelope spectrum of the whole signal.
    pub envelope: Spectrum,
    /// Spectrogram, segments of [`SPECTROGRAM_SEGMENT`] samples overlapping by half.
    pub spectrogram: Spectrogram,
    /// Order spectrum (orders of the sun shaft, [`ORDER_SAMPLES_PER_REV`] samples per
    /// revolution) of the signal with its mean removed, when asked for.
    pub order: Option<OrderSpectrum>,
}

fn failed(what: &str) -> impl Fn(SignalError) -> AnalysisError + '_ {
    move |e| AnalysisError::SimulationFailed {
        cause: format!("{what}: {e}"),
    }
}

/// The first value of `v` that is not finite, as an error naming `what`.
fn finite(what: &str, v: &[f64], peak: f64) -> Result<(), AnalysisError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(AnalysisError::SimulationFailed {
            cause: format!(
                "value {i} of the {what} is {}: the signal (up to {} m/s^2) is too large for it in double precision",
                v[i],
                sig(peak)
            ),
        }),
    }
}

/// Runs every analysis of the signal `sim.acceleration` (the order spectrum only with
/// `order`) and checks that every value is finite.
///
/// # Errors
/// [`AnalysisError::SimulationFailed`] naming the analysis whose result is not finite,
/// or the signal-processing error (a run-up too short for the order spectrum).
pub fn analyse(sim: &Simulation, order: bool) -> Result<SignalAnalyses, AnalysisError> {
    let x = &sim.acceleration;
    let fs = sim.sample_rate;
    let peak = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    finite("signal", x, peak)?;
    let mean = x.iter().sum::<f64>() / x.len().max(1) as f64;
    if !mean.is_finite() {
        return Err(AnalysisError::SimulationFailed {
            cause: format!(
                "the mean of the signal overflows: the signal reaches {} m/s^2",
                sig(peak)
            ),
        });
    }
    let ac: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let spectrum =
        signal::amplitude_spectrum(&ac, fs, signal::Window::Hann).map_err(failed("spectrum"))?;
    finite("amplitude spectrum", &spectrum.amplitude, peak)?;
    let order = if order {
        let o = signal::order_spectrum(&ac, fs, &sim.sun_revolutions, ORDER_SAMPLES_PER_REV)
            .map_err(failed("order spectrum"))?;
        finite("order spectrum", &o.amplitude, peak)?;
        Some(o)
    } else {
        None
    };
    drop(ac);
    let welch = signal::welch(x, fs, x.len().min(WELCH_SEGMENT), 0.5).map_err(failed("Welch"))?;
    finite("Welch PSD", &welch.psd, peak)?;
    let envelope = signal::envelope_spectrum(x, fs, None).map_err(failed("envelope"))?;
    finite("envelope spectrum", &envelope.amplitude, peak)?;
    let spectrogram = signal::spectrogram(x, fs, x.len().min(SPECTROGRAM_SEGMENT), 0.5)
        .map_err(failed("spectrogram"))?;
    for row in &spectrogram.amplitude {
        finite("spectrogram", row, peak)?;
    }
    Ok(SignalAnalyses {
        mean,
        spectrum,
        welch,
        envelope,
        spectrogram,
        order,
    })
}
