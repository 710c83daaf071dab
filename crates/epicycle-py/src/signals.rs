//! The signal analyses of `epicycle simulate` (Welch PSD, spectrogram, order spectrum,
//! labelled peaks) as functions of the package.

use epicycle_core::simulate::analysis::{
    ORDER_SAMPLES_PER_REV, SPECTROGRAM_SEGMENT, WELCH_SEGMENT,
};
use epicycle_core::{frequencies, signal, FieldError};
use epicycle_io::output::signals as osignals;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{arr1, arr2, array1, check, integer, real, signal_args, signal_error, SpectrumPair};

/// `segment` (samples, default `default` or the signal's length if shorter) and
/// `overlap` (a fraction in [0, 1), default 0.5).
fn segment_and_overlap(
    n: Option<usize>,
    segment: Option<&Bound<'_, PyAny>>,
    overlap: Option<&Bound<'_, PyAny>>,
    default: usize,
    errors: &mut Vec<FieldError>,
) -> (Option<usize>, Option<f64>) {
    let seg = integer(segment, "segment", (1, 1 << 26), errors)
        .map(|s| s.map_or(n.unwrap_or(default).min(default), |s| s as usize));
    if let (Some(s), Some(n)) = (seg, n) {
        if s > n {
            errors.push(FieldError::new(
                "segment",
                s.to_string(),
                format!("must be at most the signal's length ({n} samples)"),
            ));
        }
    }
    let ov = match real(overlap, "overlap", "a fraction", errors) {
        Some(Some(o)) if (0.0..1.0).contains(&o) => Some(o),
        Some(Some(o)) => {
            errors.push(FieldError::new(
                "overlap",
                o.to_string(),
                "must lie in [0, 1) (a fraction of the segment)",
            ));
            None
        }
        Some(None) => Some(0.5),
        None => None,
    };
    (seg, ov)
}

/// Welch power spectral density (Hann segments).
#[pyfunction]
#[pyo3(signature = (x, sample_rate, segment=None, overlap=None))]
pub(crate) fn welch<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    sample_rate: &Bound<'py, PyAny>,
    segment: Option<&Bound<'py, PyAny>>,
    overlap: Option<&Bound<'py, PyAny>>,
) -> PyResult<SpectrumPair<'py>> {
    let mut errors = Vec::new();
    let (x, fs) = signal_args(x, sample_rate, &mut errors);
    let n = x.as_ref().map(Vec::len);
    let (seg, ov) = segment_and_overlap(n, segment, overlap, WELCH_SEGMENT, &mut errors);
    check(py, "the Welch PSD's arguments", errors)?;
    let (x, fs) = (x.expect("checked"), fs.expect("checked"));
    let p = signal::welch(&x, fs, seg.expect("checked"), ov.expect("checked"))
        .map_err(|e| signal_error(py, e))?;
    Ok((arr1(py, p.freq_hz), arr1(py, p.psd)))
}

/// Short-time amplitude spectra (Hann segments): `(time_s, freq_hz, amplitude)` with
/// `amplitude[time, freq]`.
#[pyfunction]
#[pyo3(signature = (x, sample_rate, segment=None, overlap=None))]
#[allow(clippy::type_complexity)]
pub(crate) fn spectrogram<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    sample_rate: &Bound<'py, PyAny>,
    segment: Option<&Bound<'py, PyAny>>,
    overlap: Option<&Bound<'py, PyAny>>,
) -> PyResult<(
    Bound<'py, numpy::PyArray1<f64>>,
    Bound<'py, numpy::PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
)> {
    let mut errors = Vec::new();
    let (x, fs) = signal_args(x, sample_rate, &mut errors);
    let n = x.as_ref().map(Vec::len);
    let (seg, ov) = segment_and_overlap(n, segment, overlap, SPECTROGRAM_SEGMENT, &mut errors);
    check(py, "the spectrogram's arguments", errors)?;
    let (x, fs) = (x.expect("checked"), fs.expect("checked"));
    let s = signal::spectrogram(&x, fs, seg.expect("checked"), ov.expect("checked"))
        .map_err(|e| signal_error(py, e))?;
    let rows = s.amplitude.len();
    let cols = s.freq_hz.len();
    let a = arr2(py, rows, cols, |i, j| s.amplitude[i][j]);
    Ok((arr1(py, s.time_s), arr1(py, s.freq_hz), a))
}

/// Order spectrum: `x` resampled at `samples_per_rev` points per shaft revolution
/// (`shaft_revolutions`, increasing, one per sample), then its amplitude spectrum
/// against the order (events per revolution).
#[pyfunction]
#[pyo3(signature = (x, sample_rate, shaft_revolutions, samples_per_rev=None))]
pub(crate) fn order_spectrum<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    sample_rate: &Bound<'py, PyAny>,
    shaft_revolutions: &Bound<'py, PyAny>,
    samples_per_rev: Option<&Bound<'py, PyAny>>,
) -> PyResult<SpectrumPair<'py>> {
    let mut errors = Vec::new();
    let (x, fs) = signal_args(x, sample_rate, &mut errors);
    let revs = array1(shaft_revolutions, "shaft_revolutions", &mut errors);
    if let (Some(x), Some(r)) = (&x, &revs) {
        if x.len() != r.len() {
            errors.push(FieldError::new(
                "shaft_revolutions",
                format!("{} values", r.len()),
                format!("must have one value per sample ({})", x.len()),
            ));
        }
    }
    let spr = integer(
        samples_per_rev,
        "samples_per_rev",
        (2, 1 << 16),
        &mut errors,
    );
    check(py, "the order spectrum's arguments", errors)?;
    let spr = spr
        .expect("checked")
        .map_or(ORDER_SAMPLES_PER_REV, |s| s as usize);
    let o = signal::order_spectrum(
        &x.expect("checked"),
        fs.expect("checked"),
        &revs.expect("checked"),
        spr,
    )
    .map_err(|e| match e {
        signal::SignalError::TooFewRevolutions { .. }
        | signal::SignalError::NotIncreasing { .. }
        | signal::SignalError::NonFiniteShaftAngle { .. } => {
            crate::field_error(py, "shaft_revolutions", "", e.to_string())
        }
        other => signal_error(py, other),
    })?;
    Ok((arr1(py, o.order), arr1(py, o.amplitude)))
}

/// The `count` strongest peaks of a spectrum (`at`, `amplitude`; bins of width `step`)
/// labelled with the characteristic frequencies of the gearbox at sun speed `rpm`, under
/// its file's mesh phasing (as
/// `epicycle simulate` does), the value each label takes by `order`. Returns a dict of
/// lists and the CSV `epicycle simulate` writes to `peaks.csv`.
pub(crate) fn labelled_peaks<'py>(
    py: Python<'py>,
    loaded: &epicycle_io::Loaded,
    spectrum: signal::Spectrum,
    rpm: f64,
    count: usize,
    step: f64,
    order: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let c = frequencies::characteristic(
        &loaded.gearbox,
        &loaded.settings.mesh_variation.phasing,
        rpm,
        10,
        3,
    )
    .map_err(|e| crate::frequency_error(py, e))?;
    let list = frequencies::for_labelling(&c.frequencies, 5);
    let found = signal::peaks(&spectrum, count, 3.0 * step);
    let labelled: Vec<osignals::LabelledPeak> = found
        .iter()
        .map(|pk| osignals::LabelledPeak {
            at: pk.freq_hz,
            amplitude: pk.amplitude,
            label: frequencies::label(pk.freq_hz, &list, 0.25 * step)
                .map(|l| (l.name.clone(), if order { l.order } else { l.hz })),
        })
        .collect();
    let axis = if order { "order" } else { "freq (Hz)" };
    let (table, csv) = osignals::peaks_text(&labelled, axis, "m_per_s2");
    let d = PyDict::new(py);
    d.set_item("at", arr1(py, labelled.iter().map(|p| p.at).collect()))?;
    d.set_item(
        "amplitude",
        arr1(py, labelled.iter().map(|p| p.amplitude).collect()),
    )?;
    d.set_item(
        "label",
        labelled
            .iter()
            .map(|p| p.label.as_ref().map(|l| l.0.clone()))
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "label_at",
        labelled
            .iter()
            .map(|p| p.label.as_ref().map(|l| l.1))
            .collect::<Vec<_>>(),
    )?;
    d.set_item("axis", axis)?;
    d.set_item("table", table)?;
    d.set_item("csv", csv)?;
    Ok(d)
}
