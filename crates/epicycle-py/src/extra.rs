//! Helpers of the gearbox's smaller methods: its file fields, the report, the labelled
//! peaks of a simulation.

use std::path::PathBuf;

use epicycle_core::simulate::analysis::ORDER_SAMPLES_PER_REV;
use epicycle_core::{signal, FieldError};
use epicycle_io::Loaded;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::{check, input_error, integer, opt_quantity, pair, real, run, signal_args};

/// A TOML value as plain Python data (dates, which no gearbox field takes, as text).
fn value<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    use toml::Value;
    Ok(match v {
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(x) => x.into_pyobject(py)?.into_any(),
        Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| value(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Table(t) => table(py, t)?.into_any(),
    })
}

fn table<'py>(py: Python<'py>, t: &toml::Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in t {
        d.set_item(k, value(py, v)?)?;
    }
    Ok(d)
}

/// The fields of the TOML text `text` (already read once without errors), with `model`
/// set when a model override applies.
pub(crate) fn fields<'py>(
    py: Python<'py>,
    text: &str,
    model: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut t: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| PyRuntimeError::new_err(e.to_string()))?;
    if let Some(m) = model {
        t.insert("model".into(), toml::Value::String(m.into()));
    }
    table(py, &t)
}

/// Writes the report of `loaded` into `folder` with the command line's defaults
/// (`Settings::for_gearbox`), the stability `grid` `(speeds, eps values)`, `duration`
/// and `sample_rate` changed when given.
#[allow(clippy::too_many_arguments)]
pub(crate) fn report(
    py: Python<'_>,
    loaded: &Loaded,
    folder: &Bound<'_, PyAny>,
    grid: Option<&Bound<'_, PyAny>>,
    duration: Option<&Bound<'_, PyAny>>,
    sample_rate: Option<&Bound<'_, PyAny>>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<String>> {
    let mut errors = Vec::new();
    let dir: Option<PathBuf> = if folder.is_none() || crate::is_bool(folder) {
        None
    } else {
        folder.extract::<PathBuf>().ok()
    };
    if dir.is_none() {
        errors.push(FieldError::new(
            "folder",
            crate::show(folder),
            "must be a folder path (a str or an os.PathLike)",
        ));
    }
    let grid = match crate::given(grid) {
        None => Some(None),
        Some(v) => pair(v, "grid", &mut errors).and_then(|[a, b]| {
            let a = integer(Some(&a), "grid[0]", (2, 2000), &mut errors).flatten();
            let b = integer(Some(&b), "grid[1]", (2, 2000), &mut errors).flatten();
            Some(Some((a? as usize, b? as usize)))
        }),
    };
    let duration = opt_quantity(
        duration,
        "duration",
        epicycle_io::units::Kind::Time,
        &mut errors,
    );
    let fs = opt_quantity(
        sample_rate,
        "sample_rate",
        epicycle_io::units::Kind::Frequency,
        &mut errors,
    );
    check(py, "the report options", errors)?;
    let mut s = epicycle_report::Settings::for_loaded(loaded, None);
    if let Some(g) = grid.flatten() {
        s.grid = g;
    }
    if let Some(d) = duration.flatten() {
        s.duration = d;
    }
    if let Some(f) = fs.flatten() {
        s.sample_rate = f;
    }
    let problems = s.validate();
    if !problems.is_empty() {
        let errors: Vec<FieldError> = problems
            .into_iter()
            .map(|(f, v, r)| FieldError::new(f, v, r))
            .collect();
        return check(py, "the report options", errors).map(|()| Vec::new());
    }
    let l = loaded.clone();
    let built = run::run(py, progress, move |t| {
        epicycle_report::build(&l, &s, &|_, f| t.tick(f))
    })?;
    let report = built.map_err(|e| match e {
        epicycle_report::ReportError::Settings(_) | epicycle_report::ReportError::Input(_) => {
            input_error(py, &e.to_string(), &[])
        }
        other => crate::AnalysisError::new_err(other.to_string()),
    })?;
    let dir = dir.expect("checked");
    let written = report
        .write(&dir)
        .map_err(|e| pyo3::exceptions::PyOSError::new_err(e.to_string()))?;
    Ok(written.iter().map(|p| p.display().to_string()).collect())
}

/// The labelled peaks of a simulated signal, as `epicycle simulate` finds them.
#[allow(clippy::too_many_arguments)]
pub(crate) fn peaks<'py>(
    py: Python<'py>,
    loaded: &epicycle_io::Loaded,
    x: &Bound<'py, PyAny>,
    sample_rate: &Bound<'py, PyAny>,
    sun_revolutions: &Bound<'py, PyAny>,
    max_rpm: f64,
    run_up: bool,
    count: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut errors = Vec::new();
    let (x, fs) = signal_args(x, sample_rate, &mut errors);
    let revs = crate::array1(sun_revolutions, "sun_revolutions", &mut errors);
    let count = integer(count, "count", (1, 1000), &mut errors);
    let _ = real(None, "max_rpm", "rpm", &mut errors);
    check(py, "the peaks' arguments", errors)?;
    let (x, fs, revs) = (
        x.expect("checked"),
        fs.expect("checked"),
        revs.expect("checked"),
    );
    let count = count.expect("checked").map_or(15, |c| c as usize);
    let mean = x.iter().sum::<f64>() / x.len().max(1) as f64;
    let ac: Vec<f64> = x.iter().map(|v| v - mean).collect();
    if run_up {
        let o = signal::order_spectrum(&ac, fs, &revs, ORDER_SAMPLES_PER_REV)
            .map_err(|e| crate::signal_error(py, e))?;
        let step = o.order.get(1).copied().unwrap_or(1.0);
        let spectrum = signal::Spectrum {
            freq_hz: o.order,
            amplitude: o.amplitude,
        };
        crate::signals::labelled_peaks(py, loaded, spectrum, 60.0, count, step, true)
    } else {
        let spectrum = signal::amplitude_spectrum(&ac, fs, signal::Window::Hann)
            .map_err(|e| crate::signal_error(py, e))?;
        let df = fs / x.len() as f64;
        crate::signals::labelled_peaks(py, loaded, spectrum, max_rpm, count, df, false)
    }
}
