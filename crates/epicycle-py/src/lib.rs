//! # epicycle-py
//!
//! The native part (`epicycle._epicycle`) of the Python package `epicycle`. It wraps
//! `epicycle-core` (the physics) and `epicycle-io` (the gearbox file, its validation and
//! units) and adds nothing of its own: every analysis is the one the command-line tool
//! runs, called the same way (`crates/epicycle-cli/src/commands/`). Results come back as
//! dictionaries of numpy arrays and plain values, which the Python layer
//! (`python/epicycle/`) turns into result objects.
//!
//! Gearboxes built from keyword arguments are converted to the same TOML table a file
//! holds and read by [`epicycle_io::load_str`], so every rule and message is the file's.
//!
//! Errors: bad input raises `epicycle.InputError` (a `ValueError`) carrying every
//! `(path, value, rule)` found; numerical failures raise `epicycle.AnalysisError` (a
//! `RuntimeError`).

#![warn(missing_docs)]

mod diagnose;
mod eigvals;
mod extra;
mod run;
mod signals;
mod sweep;

use epicycle_core::frequencies::{self, campbell, FrequencyError};
use epicycle_core::operating::Speed;
use epicycle_core::response::TransmissionError;
use epicycle_core::simulate::{self, Damping, SimulationSettings, SpeedProfile};
use epicycle_core::stiffness::energy::damage::DamageWindow;
use epicycle_core::{
    modal, perturbation, signal, stability, AnalysisError as CoreAnalysisError, FieldError, Model,
    ModelKind,
};
use epicycle_io::output::{self, dynamics, Provenance};
use epicycle_io::{examples, units, LoadError, Loaded};
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::exceptions::{
    PyFileNotFoundError, PyOSError, PyPermissionError, PyRuntimeError, PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

pyo3::create_exception!(
    epicycle,
    InputError,
    PyValueError,
    "Bad input: a gearbox field or an analysis option breaks a rule. `errors` lists every \
     (path, value, rule) found; `field`, `value` and `rule` are those of the first."
);
pyo3::create_exception!(
    epicycle,
    AnalysisError,
    PyRuntimeError,
    "A numerical analysis failed on a valid input (e.g. the eigen solver did not converge)."
);

/// A spectrum as `(frequencies in Hz, amplitudes)`.
type SpectrumPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

const TO_RPM: f64 = 60.0 / std::f64::consts::TAU;

/// Most speeds, or eps values, of a stability map (the command line's `--grid` bound).
const MAX_GRID: usize = 2000;

/// Most strings of a list argument (faults): an endless iterator is refused, not read.
const MAX_STRINGS: usize = 1000;

/// An `InputError` with every field error and the full message.
pub(crate) fn input_error(py: Python<'_>, message: &str, errors: &[FieldError]) -> PyErr {
    let err = PyErr::new::<InputError, _>(message.to_string());
    let value = err.value(py);
    let set = || -> PyResult<()> {
        let list: Vec<(String, String, String)> = errors
            .iter()
            .map(|e| (e.path.clone(), e.value.clone(), e.rule.clone()))
            .collect();
        let first = list.first().cloned().unwrap_or_default();
        value.setattr("errors", list)?;
        value.setattr("field", first.0)?;
        value.setattr("value", first.1)?;
        value.setattr("rule", first.2)?;
        Ok(())
    };
    match set() {
        Ok(()) => err,
        Err(e) => e,
    }
}

/// An `InputError` for one field.
fn field_error(
    py: Python<'_>,
    path: &str,
    value: impl Into<String>,
    rule: impl Into<String>,
) -> PyErr {
    let e = FieldError::new(path, value, rule);
    input_error(py, &e.to_string(), &[e])
}

/// An `InputError` for several problems at once (or `Ok` when there are none).
fn check(py: Python<'_>, what: &str, errors: Vec<FieldError>) -> PyResult<()> {
    if errors.is_empty() {
        return Ok(());
    }
    let n = errors.len();
    let mut msg = format!("{n} error{} in {what}:", if n == 1 { "" } else { "s" });
    for e in &errors {
        msg.push_str(&format!("\n  - {e}"));
    }
    Err(input_error(py, &msg, &errors))
}

/// A TOML syntax error as a field error: the path is the file (or `<string>`), the value
/// the place (`line 2, column 1`) and the rule the parser's reason (`duplicate key`).
fn syntax_error(source_name: &str, message: &str) -> FieldError {
    let first = message.lines().next().unwrap_or("");
    let place = first
        .split_once(" at ")
        .map(|(_, at)| at.trim().to_string())
        .unwrap_or_default();
    let reason = message
        .lines()
        .map(str::trim)
        .rfind(|l| !l.is_empty() && !l.starts_with('|') && !l.contains(" | "))
        .filter(|l| *l != first.trim())
        .unwrap_or(first.trim());
    FieldError::new(source_name, place, format!("must be valid TOML: {reason}"))
}

fn load_error(py: Python<'_>, e: LoadError) -> PyErr {
    match &e {
        // A file that is there but is no gearbox file (a folder, a FIFO, too large, not
        // UTF-8) is an input error naming it; a missing or unreadable file is the
        // operating system's error, as Python's own `open` raises it.
        LoadError::Io { path, source } => match source.kind() {
            std::io::ErrorKind::InvalidData | std::io::ErrorKind::InvalidInput => input_error(
                py,
                &e.to_string(),
                &[FieldError::new(path.clone(), "", source.to_string())],
            ),
            std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(e.to_string()),
            std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(e.to_string()),
            _ => PyOSError::new_err(e.to_string()),
        },
        LoadError::Syntax {
            source_name,
            message,
        } => input_error(py, &e.to_string(), &[syntax_error(source_name, message)]),
        LoadError::Invalid { invalid, .. } => input_error(py, &e.to_string(), &invalid.errors),
    }
}

fn analysis_error(py: Python<'_>, e: CoreAnalysisError) -> PyErr {
    match e {
        CoreAnalysisError::Invalid(i) => input_error(py, &i.to_string(), &i.errors),
        other => AnalysisError::new_err(other.to_string()),
    }
}

fn frequency_error(py: Python<'_>, e: FrequencyError) -> PyErr {
    match e {
        FrequencyError::InvalidSpeed { rpm } => field_error(
            py,
            "speed",
            format!("{rpm} rpm"),
            "the sun speed must be positive and finite",
        ),
        FrequencyError::InvalidSpeedRange { low, high } => field_error(
            py,
            "speed_range",
            format!("[{low} rpm, {high} rpm]"),
            "must be [low, high] with 0 <= low < high, both finite",
        ),
        FrequencyError::Gearbox(i) => input_error(py, &i.to_string(), &i.errors),
    }
}

/// Applies a model override the way `--model` does: set it, validate again.
fn with_model(py: Python<'_>, mut loaded: Loaded, model: Option<&str>) -> PyResult<Loaded> {
    if let Some(m) = model {
        let kind = ModelKind::from_name(m).ok_or_else(|| {
            let names: Vec<&str> = ModelKind::ALL.iter().map(|m| m.name()).collect();
            field_error(
                py,
                "model",
                format!("\"{m}\""),
                format!("unknown model; expected one of: {}", names.join(", ")),
            )
        })?;
        loaded.settings.model = kind;
        loaded.settings.validate(&loaded.gearbox).map_err(|e| {
            input_error(
                py,
                &format!("{} with model {m}: {e}", loaded.source),
                &e.errors,
            )
        })?;
        loaded.warnings = epicycle_core::geometry::consistency(&loaded.gearbox);
    }
    Ok(loaded)
}

// ---------------------------------------------------------------------------------------
// Keyword arguments to the TOML table of a gearbox file.

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// A number as a value in a message: plain, or in scientific notation when very large or
/// very small (`1e308`, not 309 digits).
fn show_f64(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-6..1e16).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

/// The `repr()` of a value, for messages (long ones shortened).
fn show(v: &Bound<'_, PyAny>) -> String {
    let r = v
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "<unprintable>".into());
    if r.chars().count() > 200 {
        let head: String = r.chars().take(200).collect();
        format!("{head}...")
    } else {
        r
    }
}

/// Converts a Python value to a TOML value, collecting every unconvertible field.
fn to_toml(v: &Bound<'_, PyAny>, path: &str, errors: &mut Vec<FieldError>) -> toml::Value {
    use toml::Value;
    if is_bool(v) {
        return Value::Boolean(v.is_truthy().unwrap_or_default());
    }
    if let Ok(s) = v.cast::<PyString>() {
        return match s.to_cow() {
            Ok(s) => Value::String(s.to_string()),
            Err(_) => {
                errors.push(FieldError::new(
                    path,
                    show(v),
                    "must be a string of valid Unicode",
                ));
                Value::Boolean(false)
            }
        };
    }
    if is_ndarray(v) {
        // A numpy array is taken as the (nested) list it holds; a 0-d one as its value.
        return match v.call_method0("tolist") {
            Ok(list) if !is_ndarray(&list) => to_toml(&list, path, errors),
            _ => {
                errors.push(FieldError::new(
                    path,
                    show(v),
                    "a numpy array must convert to a list",
                ));
                Value::Boolean(false)
            }
        };
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Value::Table(dict_to_table(d, path, errors));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        if let Ok(items) = v.try_iter() {
            for (i, item) in items.enumerate() {
                match item {
                    Ok(item) => out.push(to_toml(&item, &format!("{path}[{i}]"), errors)),
                    Err(e) => errors.push(FieldError::new(
                        format!("{path}[{i}]"),
                        show(v),
                        e.to_string(),
                    )),
                }
            }
        }
        return Value::Array(out);
    }
    if v.is_instance_of::<PyInt>()
        || (!v.is_instance_of::<PyFloat>() && v.hasattr("__index__").unwrap_or(false))
    {
        match v.extract::<i64>() {
            Ok(i) => return Value::Integer(i),
            Err(_) => {
                errors.push(FieldError::new(
                    path,
                    show(v),
                    "an integer must fit in 64 bits",
                ));
                return Value::Integer(0);
            }
        }
    }
    if let Ok(x) = v.extract::<f64>() {
        return Value::Float(x);
    }
    errors.push(FieldError::new(
        path,
        show(v),
        "must be a string (a value with its unit), a number (SI), a boolean, a dict (a table) or a list",
    ));
    Value::Boolean(false)
}

fn dict_to_table(d: &Bound<'_, PyDict>, path: &str, errors: &mut Vec<FieldError>) -> toml::Table {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let Ok(key) = k.extract::<String>() else {
            errors.push(FieldError::new(
                join(path, &show(&k)),
                show(&v),
                "keys must be strings",
            ));
            continue;
        };
        if v.is_none() {
            // `None` means "not given": the field takes its default.
            continue;
        }
        let p = join(path, &key);
        let value = to_toml(&v, &p, errors);
        t.insert(key, value);
    }
    t
}

// ---------------------------------------------------------------------------------------
// Arguments of the functions and methods. Every value is checked here and every problem
// is an `InputError` naming the argument, the value given and the rule (never a
// `TypeError` or an `OverflowError`); problems are collected, so that all are reported
// at once. `None` means "not given" (the default) wherever an argument has a default.

/// The argument, or `None` when it is absent or Python's `None`.
fn given<'a, 'py>(v: Option<&'a Bound<'py, PyAny>>) -> Option<&'a Bound<'py, PyAny>> {
    v.filter(|v| !v.is_none())
}

/// Whether `v` is a boolean (Python's or numpy's); a boolean is never taken as a number.
fn is_bool(v: &Bound<'_, PyAny>) -> bool {
    v.is_instance_of::<PyBool>()
        || v.get_type()
            .fully_qualified_name()
            .map(|n| {
                let n = n.to_string();
                n == "numpy.bool" || n == "numpy.bool_"
            })
            .unwrap_or(false)
}

/// Whether `v` is a numpy array (of any shape or type).
fn is_ndarray(v: &Bound<'_, PyAny>) -> bool {
    v.cast::<numpy::PyUntypedArray>().is_ok()
}

/// An integer argument in `[min, max]`: a Python or numpy integer (not a boolean, a
/// float or a string). `Some(None)`: not given; `None`: an error was recorded.
fn integer(
    v: Option<&Bound<'_, PyAny>>,
    name: &str,
    (min, max): (i128, i128),
    errors: &mut Vec<FieldError>,
) -> Option<Option<i128>> {
    let Some(v) = given(v) else {
        return Some(None);
    };
    let rule = format!("must be an integer from {min} to {max}");
    let r = if is_bool(v) {
        Err(format!("{rule}, not a boolean"))
    } else {
        match v.extract::<i128>() {
            Ok(i) if (min..=max).contains(&i) => Ok(i),
            _ => Err(rule),
        }
    };
    match r {
        Ok(i) => Some(Some(i)),
        Err(rule) => {
            errors.push(FieldError::new(name, show(v), rule));
            None
        }
    }
}

/// A real-number argument in `unit`: a finite Python or numpy number (not a boolean or
/// a string).
fn real(
    v: Option<&Bound<'_, PyAny>>,
    name: &str,
    unit: &str,
    errors: &mut Vec<FieldError>,
) -> Option<Option<f64>> {
    let Some(v) = given(v) else {
        return Some(None);
    };
    let x = if is_bool(v) || v.is_instance_of::<PyString>() {
        None
    } else {
        v.extract::<f64>().ok()
    };
    match x {
        Some(x) if x.is_finite() => Some(Some(x)),
        _ => {
            errors.push(FieldError::new(
                name,
                show(v),
                format!("must be a finite number ({unit})"),
            ));
            None
        }
    }
}

/// A string argument; `expected` completes the rule (`": one of ..."`).
fn text(
    v: Option<&Bound<'_, PyAny>>,
    name: &str,
    expected: &str,
    errors: &mut Vec<FieldError>,
) -> Option<Option<String>> {
    let Some(v) = given(v) else {
        return Some(None);
    };
    match v
        .cast::<PyString>()
        .map(|s| s.to_cow().map(|c| c.into_owned()))
    {
        Ok(Ok(s)) => Some(Some(s)),
        Ok(Err(_)) => {
            errors.push(FieldError::new(
                name,
                show(v),
                "must be a string of valid Unicode",
            ));
            None
        }
        Err(_) => {
            errors.push(FieldError::new(
                name,
                show(v),
                format!("must be a string{expected}"),
            ));
            None
        }
    }
}

/// A boolean argument: `True` or `False` (Python's or numpy's).
fn flag(
    v: Option<&Bound<'_, PyAny>>,
    name: &str,
    errors: &mut Vec<FieldError>,
) -> Option<Option<bool>> {
    let Some(v) = given(v) else {
        return Some(None);
    };
    if is_bool(v) {
        if let Ok(b) = v.is_truthy() {
            return Some(Some(b));
        }
    }
    errors.push(FieldError::new(name, show(v), "must be True or False"));
    None
}

/// A list of strings (a list, tuple, numpy array or other iterable of `str`); one string
/// is a list of one (`faults="sun-tooth:depth=0.3"`), never its characters. The items
/// that are not strings are recorded as `name[i]`.
fn strings(
    v: Option<&Bound<'_, PyAny>>,
    name: &str,
    what: &str,
    errors: &mut Vec<FieldError>,
) -> Vec<String> {
    let Some(v) = given(v) else {
        return Vec::new();
    };
    let rule = format!("must be a string or a list of strings ({what})");
    if v.is_instance_of::<PyString>() {
        let path = format!("{name}[0]");
        return text(Some(v), &path, &format!(" ({what})"), errors)
            .flatten()
            .into_iter()
            .collect();
    }
    if v.is_instance_of::<pyo3::types::PyBytes>() {
        errors.push(FieldError::new(name, show(v), format!("{rule}, not bytes")));
        return Vec::new();
    }
    let Ok(items) = v.try_iter() else {
        errors.push(FieldError::new(name, show(v), rule));
        return Vec::new();
    };
    let mut out = Vec::new();
    for (i, item) in items.enumerate() {
        if i == MAX_STRINGS {
            errors.push(FieldError::new(
                name,
                show(v),
                format!("at most {MAX_STRINGS} strings"),
            ));
            break;
        }
        let path = format!("{name}[{i}]");
        match item {
            Ok(item) => {
                if let Some(Some(s)) = text(Some(&item), &path, &format!(" ({what})"), errors) {
                    out.push(s);
                }
            }
            Err(e) => {
                errors.push(FieldError::new(path, show(v), e.to_string()));
                break;
            }
        }
    }
    out
}

/// The items of a pair argument `(low, high)` (a tuple, list, array or other iterable
/// of two values, not a string).
fn pair<'py>(
    v: &Bound<'py, PyAny>,
    name: &str,
    errors: &mut Vec<FieldError>,
) -> Option<[Bound<'py, PyAny>; 2]> {
    let items: Option<Vec<Bound<'py, PyAny>>> = if v.is_instance_of::<PyString>() {
        None
    } else {
        v.try_iter()
            .ok()
            .and_then(|it| it.take(3).collect::<PyResult<Vec<_>>>().ok())
    };
    match items.map(<[Bound<'py, PyAny>; 2]>::try_from) {
        Some(Ok(p)) => Some(p),
        _ => {
            errors.push(FieldError::new(name, show(v), "must be a pair (low, high)"));
            None
        }
    }
}

/// A pair of real numbers `(low, high)` in `unit`; `None` when not given.
fn real_pair(
    v: Option<&Bound<'_, PyAny>>,
    name: &str,
    unit: &str,
    errors: &mut Vec<FieldError>,
) -> Option<Option<(f64, f64)>> {
    let Some(v) = given(v) else {
        return Some(None);
    };
    let [a, b] = pair(v, name, errors)?;
    let a = real(Some(&a), &format!("{name}[0]"), unit, errors);
    let b = real(Some(&b), &format!("{name}[1]"), unit, errors);
    match (a, b) {
        (Some(Some(a)), Some(Some(b))) => Some(Some((a, b))),
        _ => None,
    }
}

/// The rules of one axis of a stability map: not empty, at most [`MAX_GRID`] values,
/// each `ok`.
fn grid_axis(
    (name, unit): (&str, &str),
    values: &[f64],
    ok: fn(f64) -> bool,
    (empty, rule): (&str, &str),
    errors: &mut Vec<FieldError>,
) {
    if values.is_empty() {
        errors.push(FieldError::new(name, "[]", empty));
    }
    if values.len() > MAX_GRID {
        errors.push(FieldError::new(
            name,
            format!("{} values", values.len()),
            format!("at most {MAX_GRID} values (as the command line's --grid)"),
        ));
    }
    if let Some(bad) = values.iter().find(|v| !ok(**v)) {
        errors.push(FieldError::new(
            name,
            format!("{}{unit}", show_f64(*bad)),
            rule,
        ));
    }
}

/// A one-dimensional array of real numbers: a numpy array, a list, a tuple or another
/// array-like of Python or numpy integers and floats (a number is an array of one).
/// Strings, booleans, `None` and complex numbers are refused, not converted.
fn array1(v: &Bound<'_, PyAny>, name: &str, errors: &mut Vec<FieldError>) -> Option<Vec<f64>> {
    let refuse = |errors: &mut Vec<FieldError>, value: String, rule: &str| {
        errors.push(FieldError::new(name, value, rule));
        None
    };
    let rule = "must be a number or a one-dimensional array of real numbers";
    if v.is_none()
        || v.is_instance_of::<PyString>()
        || v.is_instance_of::<pyo3::types::PyBytes>()
        || v.is_instance_of::<PyDict>()
        || v.is_instance_of::<pyo3::types::PySet>()
        || v.is_instance_of::<pyo3::types::PyFrozenSet>()
    {
        return refuse(errors, show(v), rule);
    }
    let converted = (|| -> PyResult<Option<Bound<'_, PyAny>>> {
        let np = v.py().import("numpy")?;
        let a = np.call_method1("asarray", (v,))?;
        let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
        if !matches!(kind.as_str(), "i" | "u" | "f") {
            return Ok(None);
        }
        Ok(Some(a))
    })();
    let a = match converted {
        Ok(Some(a)) => a,
        _ => return refuse(errors, show(v), rule),
    };
    let ndim: usize = a.getattr("ndim").and_then(|n| n.extract()).unwrap_or(0);
    if ndim > 1 {
        let shape = a
            .getattr("shape")
            .map(|s| show(&s))
            .unwrap_or_else(|_| "?".into());
        return refuse(errors, format!("shape {shape}"), "must be one-dimensional");
    }
    let as_f64 = (|| -> PyResult<Vec<f64>> {
        let f = a
            .call_method1("astype", ("float64",))?
            .call_method1("reshape", (-1,))?;
        Ok(f.extract::<PyReadonlyArray1<'_, f64>>()?
            .as_array()
            .to_vec())
    })();
    match as_f64 {
        Ok(x) => Some(x),
        Err(_) => refuse(errors, show(v), rule),
    }
}

/// A bare number for a speed is in rpm; times this it is in rad/s (the factor of the
/// unit `rpm`, so that `1500` and `"1500 rpm"` give the same number).
const RPM_TO_RAD_S: f64 = 2.0 * std::f64::consts::PI / 60.0;

/// Reads a quantity argument: a string with units (`"1500 rpm"`, `"2 s"`) or a bare
/// number, and returns it in SI units. A bare number (or a string without a unit) is in
/// SI units, except for a speed: rpm, the unit the results use (`sun_rpm`) and the
/// stability map takes.
fn quantity(
    v: &Bound<'_, PyAny>,
    name: &str,
    kind: units::Kind,
    errors: &mut Vec<FieldError>,
) -> Option<f64> {
    let speed = kind == units::Kind::Speed;
    let rule = || {
        if speed {
            "must be a finite number (rpm) or a string with units (a speed, e.g. \"1500 rpm\", \"157 rad/s\", \"25 Hz\")".to_string()
        } else {
            format!(
                "must be a finite number or a string with units ({})",
                kind.describe()
            )
        }
    };
    let bare = |x: f64| if speed { x * RPM_TO_RAD_S } else { x };
    let r = if let Ok(s) = v.cast::<PyString>() {
        match s.to_cow() {
            Ok(text) => units::parse(&text)
                .and_then(|q| {
                    let x = units::convert(&q, kind)?;
                    Ok(if q.bare { bare(x) } else { x })
                })
                .map_err(|e| (format!("\"{text}\""), e)),
            Err(_) => Err((show(v), rule())),
        }
    } else if is_bool(v) {
        Err((show(v), rule()))
    } else {
        v.extract::<f64>().map(bare).map_err(|_| (show(v), rule()))
    };
    match r {
        Ok(x) if x.is_finite() => Some(x),
        Ok(_) => {
            errors.push(FieldError::new(name, show(v), "must be finite"));
            None
        }
        Err((value, rule)) => {
            errors.push(FieldError::new(name, value, rule));
            None
        }
    }
}

/// The sensor path of `simulate(housing=...)`: a ring-modes file of `epicycle fe
/// --ring-modes` (a path), or a list of housing modes (each a dict with `frequency` and
/// optional `damping` and `mass`; an empty list: the ring's mass alone). `None`: an error
/// was recorded.
#[allow(clippy::type_complexity)]
fn housing_arg(
    v: &Bound<'_, PyAny>,
    ring_mass: f64,
    errors: &mut Vec<FieldError>,
) -> Option<(
    Vec<epicycle_core::simulate::housing::HousingMode>,
    Option<std::sync::Arc<epicycle_core::simulate::housing::RingModes>>,
)> {
    use epicycle_core::simulate::housing::{HousingMode, DEFAULT_HOUSING_DAMPING};
    let rule = "must be the path of a ring-modes file (epicycle fe --ring-modes) or a list of modes, [{\"frequency\": \"3 kHz\", \"damping\": 0.02, \"mass\": \"5 kg\"}]";
    if v.is_instance_of::<PyString>() || v.hasattr("__fspath__").unwrap_or(false) {
        let Ok(path) = v.extract::<std::path::PathBuf>() else {
            errors.push(FieldError::new("housing", show(v), rule));
            return None;
        };
        return match epicycle_io::ring_modes::read(&path) {
            Ok(r) => {
                let problems = r.problems("housing");
                if problems.is_empty() {
                    Some((Vec::new(), Some(std::sync::Arc::new(r))))
                } else {
                    errors.extend(problems);
                    None
                }
            }
            Err(e) => {
                errors.push(FieldError::new("housing", show(v), e));
                None
            }
        };
    }
    let (Ok(items), false) = (v.try_iter(), v.is_instance_of::<PyDict>()) else {
        errors.push(FieldError::new("housing", show(v), rule));
        return None;
    };
    let before = errors.len();
    let mut modes = Vec::new();
    for (i, item) in items.enumerate() {
        let at = format!("housing[{i}]");
        let Ok(item) = item else {
            errors.push(FieldError::new(&at, show(v), rule));
            break;
        };
        let Ok(d) = item.cast::<PyDict>() else {
            errors.push(FieldError::new(
                &at,
                show(&item),
                "must be a dict: {\"frequency\": \"3 kHz\", \"damping\": 0.02, \"mass\": \"5 kg\"}",
            ));
            continue;
        };
        for k in d.keys() {
            let known = k
                .extract::<String>()
                .is_ok_and(|k| matches!(k.as_str(), "frequency" | "damping" | "mass"));
            if !known {
                errors.push(FieldError::new(
                    format!("{at}.{}", show(&k)),
                    show(&k),
                    "unknown key: a mode has frequency, damping and mass",
                ));
            }
        }
        let get = |k: &str| d.get_item(k).ok().flatten();
        let f = get("frequency");
        if f.is_none() {
            errors.push(FieldError::new(
                format!("{at}.frequency"),
                "missing",
                "every mode needs its frequency",
            ));
        }
        let f = opt_quantity(
            f.as_ref(),
            &format!("{at}.frequency"),
            units::Kind::Frequency,
            errors,
        );
        let z = real(
            get("damping").as_ref(),
            &format!("{at}.damping"),
            "ratio",
            errors,
        );
        let m = opt_quantity(
            get("mass").as_ref(),
            &format!("{at}.mass"),
            units::Kind::Mass,
            errors,
        );
        if let (Some(Some(f)), Some(z), Some(m)) = (f, z, m) {
            modes.push(HousingMode {
                frequency_hz: f,
                damping: z.unwrap_or(DEFAULT_HOUSING_DAMPING),
                mass: m.unwrap_or(ring_mass),
            });
        }
    }
    (errors.len() == before).then_some((modes, None))
}

fn opt_quantity(
    v: Option<&Bound<'_, PyAny>>,
    name: &str,
    kind: units::Kind,
    errors: &mut Vec<FieldError>,
) -> Option<Option<f64>> {
    match given(v) {
        None => Some(None),
        Some(v) => quantity(v, name, kind, errors).map(Some),
    }
}

/// Reads a `(low, high)` pair of quantities.
fn range(
    v: &Bound<'_, PyAny>,
    name: &str,
    kind: units::Kind,
    errors: &mut Vec<FieldError>,
) -> Option<(f64, f64)> {
    let [a, b] = pair(v, name, errors)?;
    let a = quantity(&a, &format!("{name}[0]"), kind, errors);
    let b = quantity(&b, &format!("{name}[1]"), kind, errors);
    let (a, b) = (a?, b?);
    if b <= a {
        errors.push(FieldError::new(
            name,
            show(v),
            "must be (low, high) with low < high",
        ));
        return None;
    }
    if kind == units::Kind::Speed && !(b * TO_RPM).is_finite() {
        errors.push(FieldError::new(
            name,
            show(v),
            "the speeds must be finite in rpm too",
        ));
        return None;
    }
    Some((a, b))
}

/// The `model` argument: a model name (checked by [`with_model`]), or `None`.
fn model_name(
    model: Option<&Bound<'_, PyAny>>,
    errors: &mut Vec<FieldError>,
) -> Option<Option<String>> {
    let names: Vec<&str> = ModelKind::ALL.iter().map(|m| m.name()).collect();
    text(
        model,
        "model",
        &format!(": one of {}", names.join(", ")),
        errors,
    )
}

/// Where a simulation setting came from.
#[derive(Clone, Copy)]
enum Origin {
    /// The method's argument.
    Argument,
    /// The gearbox's `[simulation]` section.
    File,
    /// The default.
    Default,
}

// ---------------------------------------------------------------------------------------
// Conversions of results.

/// A `speeds_rpm` argument: sun speeds in rpm within the analyses' limits; `empty` is the
/// rule when none is given.
fn sun_speeds(v: &Bound<'_, PyAny>, empty: &str, errors: &mut Vec<FieldError>) -> Option<Vec<f64>> {
    let speeds = array1(v, "speeds_rpm", errors);
    if let Some(s) = &speeds {
        grid_axis(
            ("speeds_rpm", " rpm"),
            s,
            |x| epicycle_core::operating::speed_error("speeds_rpm", x).is_none(),
            (empty, epicycle_core::operating::SPEED_RULE),
            errors,
        );
    }
    speeds
}

/// A `torque` argument: a torque quantity, positive and at most
/// [`epicycle_core::loadsharing::MAX_TORQUE`], 100 N m when not given; `None` with the
/// error kept.
fn torque_arg(v: Option<&Bound<'_, PyAny>>, errors: &mut Vec<FieldError>) -> Option<f64> {
    use epicycle_core::loadsharing::MAX_TORQUE;
    match opt_quantity(v, "torque", units::Kind::Torque, errors) {
        Some(Some(t)) if t > 0.0 && t <= MAX_TORQUE => Some(t),
        Some(Some(t)) => {
            errors.push(FieldError::new(
                "torque",
                format!("{} N m", show_f64(t)),
                format!("the torque must be positive and at most {MAX_TORQUE:e} N m"),
            ));
            None
        }
        Some(None) => Some(100.0),
        None => None,
    }
}

fn arr1<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, v)
}

fn arr2<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    f: impl Fn(usize, usize) -> f64,
) -> Bound<'py, PyArray2<f64>> {
    PyArray2::from_owned_array(py, Array2::from_shape_fn((rows, cols), |(i, j)| f(i, j)))
}

fn rows2<'py>(py: Python<'py>, rows: &[Vec<f64>], cols: usize) -> Bound<'py, PyArray2<f64>> {
    arr2(py, rows.len(), cols, |i, j| rows[i][j])
}

fn mat<'py>(py: Python<'py>, m: &faer::Mat<f64>) -> Bound<'py, PyArray2<f64>> {
    arr2(py, m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// A gearbox, validated, with where it came from and its consistency warnings. The
/// Python class `epicycle.Gearbox` wraps it.
///
/// It keeps the TOML text it was read from and the model override applied to it, its
/// [`GearboxCore::state`]: `load_str(text, source, model)` builds it again (the pickling
/// of `epicycle.Gearbox`), with no file to read.
#[pyclass(module = "epicycle._epicycle", frozen)]
pub struct GearboxCore {
    loaded: Loaded,
    /// The TOML text read (the file's, the example's, or the keyword arguments' table).
    text: String,
    /// The model override applied to it, if any.
    model: Option<String>,
    /// The model's matrices and symmetry layout, built on first use (the natural
    /// frequencies of a design sweep need nothing else).
    mats: std::sync::OnceLock<eigvals::Solver>,
}

impl GearboxCore {
    /// The gearbox read from `text` (named `source`) with the model override `model`.
    fn read(py: Python<'_>, text: String, source: &str, model: Option<String>) -> PyResult<Self> {
        // The files a gearbox file names (its ring modes) are found beside it, also when a
        // pickled gearbox is read again from its text.
        let file = std::path::Path::new(source);
        let base = file.is_file().then(|| file.parent()).flatten();
        let loaded =
            epicycle_io::load_str_in(&text, source, base).map_err(|e| load_error(py, e))?;
        Ok(GearboxCore {
            loaded: with_model(py, loaded, model.as_deref())?,
            text,
            model,
            mats: std::sync::OnceLock::new(),
        })
    }

    fn g(&self) -> &epicycle_core::Gearbox {
        &self.loaded.gearbox
    }

    /// The settings the gearbox is studied under (model, speed, mesh variation,
    /// perturbation).
    fn a(&self) -> &epicycle_core::AnalysisSettings {
        &self.loaded.settings
    }

    /// Where a result came from, as the command line's JSON says it.
    /// A tooth fault in the `--fault` syntax (an error as the field `fault`): its damage
    /// and, in physical units, its windows; `None` when not given or not valid.
    fn tooth_fault(
        &self,
        fault: Option<&Bound<'_, PyAny>>,
        errors: &mut Vec<FieldError>,
    ) -> Option<(epicycle_core::stiffness::Damage, Vec<DamageWindow>)> {
        let spec = text(
            fault,
            "fault",
            " in the --fault syntax, e.g. \"sun-tooth:crack=1mm\"",
            errors,
        )??;
        match epicycle_io::faults::parse_tooth(&spec, Some(self.g())) {
            Ok(found) => Some(found),
            Err(e) => {
                errors.push(FieldError::new("fault", format!("\"{spec}\""), e));
                None
            }
        }
    }

    fn provenance(&self) -> Provenance {
        let g = self.g();
        Provenance::new(&g.name, &self.loaded.source, &Model::new(g, self.a().model))
    }

    /// The sun speed (rpm) of an analysis: the argument, or the file's operating speed.
    fn sun_rpm(
        &self,
        speed: Option<&Bound<'_, PyAny>>,
        errors: &mut Vec<FieldError>,
    ) -> Option<f64> {
        match (
            opt_quantity(speed, "speed", units::Kind::Speed, errors)?,
            self.a().speed,
        ) {
            (Some(s), _) if s > 0.0 && (s * TO_RPM).is_finite() => Some(s * TO_RPM),
            (Some(s), _) => {
                errors.push(FieldError::new(
                    "speed",
                    format!("{} rpm", show_f64(s * TO_RPM)),
                    "the sun speed must be positive and finite (in rpm too)",
                ));
                None
            }
            (None, Some(Speed::Constant { sun })) => Some(sun * TO_RPM),
            (None, Some(Speed::Range { min, max })) => Some(0.5 * (min + max) * TO_RPM),
            (None, None) => {
                errors.push(FieldError::new(
                    "speed",
                    "None",
                    "no sun speed: give speed=\"1500 rpm\" or [operating] speed in the gearbox",
                ));
                None
            }
        }
    }
}

#[pymethods]
impl GearboxCore {
    /// The gearbox's name.
    #[getter]
    fn name(&self) -> String {
        self.g().name.clone()
    }

    /// Where it came from (a path, `keyword arguments`, `built-in example 'paper'`).
    #[getter]
    fn source(&self) -> String {
        self.loaded.source.clone()
    }

    /// The model name (`paper`, `paper-consistent`, `planar`, `torsional`).
    #[getter]
    fn model(&self) -> String {
        self.a().model.name().to_string()
    }

    /// Number of planets.
    #[getter]
    fn planets(&self) -> usize {
        self.g().planet_count()
    }

    /// Number of degrees of freedom of the model.
    #[getter]
    fn dof(&self) -> usize {
        Model::new(self.g(), self.a().model).dof()
    }

    /// Coordinate names, in DOF order.
    #[getter]
    fn coordinates(&self) -> Vec<String> {
        Model::new(self.g(), self.a().model)
            .coordinates
            .iter()
            .map(|c| c.name.clone())
            .collect()
    }

    /// Consistency warnings as `(path, message)`.
    #[getter]
    fn warnings(&self) -> Vec<(String, String)> {
        self.loaded
            .warnings
            .iter()
            .map(|w| (w.path.clone(), w.message.clone()))
            .collect()
    }

    /// The file's fields this gearbox was read from (the TOML table, with its model
    /// override), as `from_fields` takes them.
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        extra::fields(py, &self.text, self.model.as_deref())
    }

    /// The natural frequencies alone, Hz, ascending (rigid-body modes 0).
    fn natural_frequencies<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let solver = match self.mats.get() {
            Some(s) => s,
            None => {
                let s = eigvals::Solver::new(&Model::new(self.g(), self.a().model))
                    .map_err(|e| analysis_error(py, e))?;
                let _ = self.mats.set(s);
                self.mats.get().expect("just set")
            }
        };
        let hz = solver
            .natural_frequencies_hz()
            .map_err(|e| analysis_error(py, e))?;
        Ok(PyArray1::from_vec(py, hz))
    }

    /// The mesh stiffness over one carrier revolution (as `epicycle stiffness --format
    /// json`), `samples` per mesh period: the JSON text.
    ///
    /// `fault` (optional) puts a damaged tooth in place of the gearbox's, in the `--fault`
    /// syntax (`"sun-tooth:depth=0.3"`, or with `[gears]` `"sun-tooth:crack=1mm"`,
    /// `"ring-tooth:spall=2mm,spall_depth=0.2mm"`, `"planet-tooth:chip=1mm"`,
    /// `"sun-tooth:broken"`).
    #[pyo3(signature = (samples=None, fault=None))]
    fn mesh_stiffness(
        &self,
        py: Python<'_>,
        samples: Option<&Bound<'_, PyAny>>,
        fault: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<String> {
        let mut errors = Vec::new();
        let samples = integer(samples, "samples", (1, 10_000), &mut errors);
        let (g, a) = (self.g(), self.a());
        let mut mv = a.mesh_variation.clone();
        if let Some((damage, _)) = self.tooth_fault(fault, &mut errors) {
            mv.damage = Some(damage);
            errors.extend(mv.validate(g).into_iter().map(|e| {
                FieldError::new("fault", e.value.clone(), format!("{}: {}", e.path, e.rule))
            }));
        }
        check(py, "the stiffness options", errors)?;
        let samples = samples.expect("checked").map_or(20, |s| s as usize);
        let rev = mv.revolution(g, a.speed, samples);
        Ok(dynamics::stiffness_json(&self.provenance(), g, &mv, &rev).to_string())
    }

    /// A damaged tooth in physical units (the `--fault` syntax, with `[gears]`: e.g.
    /// `"sun-tooth:crack=1mm"`, `"planet-tooth:planet=2,spall=2mm,spall_depth=0.2mm,flank=ring"`,
    /// `"ring-tooth:chip=1mm"`, `"sun-tooth:broken"`) from the potential-energy method: the
    /// JSON text of `{"fault", "damage", "windows"}`, `damage` the equivalent window the
    /// analyses use (`depth`, `extent` in mesh periods, a planet's `ring_mesh`), `windows`
    /// the healthy and damaged stiffness (N/m) over the tooth's engagement in each mesh it
    /// meets (`kind` external: sun-planet, internal: ring-planet; `u` in mesh periods from
    /// the instant its pair enters contact; `ratio`, `mean_loss`, `min_ratio`).
    fn tooth_damage(&self, py: Python<'_>, fault: &Bound<'_, PyAny>) -> PyResult<String> {
        let mut errors = Vec::new();
        let parsed = self.tooth_fault(Some(fault), &mut errors);
        if let Some((_, windows)) = &parsed {
            if windows.is_empty() {
                errors.push(FieldError::new(
                    "fault",
                    "a fraction",
                    "give the damage in physical units (crack=, spall=, chip= or broken, with [gears]): a depth fraction has no tooth to compute",
                ));
            }
        }
        check(py, "the tooth damage", errors)?;
        let (damage, windows) = parsed.expect("checked");
        let spec: String = fault.extract()?;
        Ok(serde_json::json!({"fault": spec, "damage": damage, "windows": windows}).to_string())
    }

    /// The mesh stiffness from the tooth geometry pair by pair (as `epicycle stiffness
    /// --pairs --format json`), `samples` per mesh period: the JSON text. An
    /// `InputError` naming `gears` when the gearbox has no `[gears]` section.
    #[pyo3(signature = (samples=None))]
    fn mesh_pairs(&self, py: Python<'_>, samples: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
        let mut errors = Vec::new();
        let samples = integer(samples, "samples", (1, 10_000), &mut errors);
        let g = self.g();
        if g.gear_geometry.is_none() {
            errors.push(FieldError::new(
                "gears",
                "missing",
                "the gearbox has no [gears] section (the tooth geometry; see [mesh] stiffness = \"geometry\")",
            ));
        }
        check(py, "the stiffness options", errors)?;
        let samples = samples.expect("checked").map_or(20, |s| s as usize);
        let gg = g.gear_geometry.expect("checked");
        // The file loader checked the geometry: it builds.
        let doc = epicycle_io::output::pairs::pairs_json(&self.provenance(), g, &gg, samples)
            .map_err(PyRuntimeError::new_err)?;
        Ok(doc.to_string())
    }

    /// The equations of motion (as `epicycle equations --format json`): the JSON text.
    fn equations(&self) -> PyResult<String> {
        let eq = epicycle_core::model::equations::derive(&Model::new(self.g(), self.a().model));
        serde_json::to_string(&eq).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// Writes the report (as `epicycle report`) into `folder`: the paths written.
    #[pyo3(signature = (folder, grid=None, duration=None, sample_rate=None, progress=None))]
    fn report(
        &self,
        py: Python<'_>,
        folder: &Bound<'_, PyAny>,
        grid: Option<&Bound<'_, PyAny>>,
        duration: Option<&Bound<'_, PyAny>>,
        sample_rate: Option<&Bound<'_, PyAny>>,
        progress: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Vec<String>> {
        extra::report(
            py,
            &self.loaded,
            folder,
            grid,
            duration,
            sample_rate,
            progress,
        )
    }

    /// The `count` strongest peaks of a simulated signal labelled with the characteristic
    /// frequencies (as `epicycle simulate`'s table and `peaks.csv`): of the order
    /// spectrum for a run-up, else of the amplitude spectrum at `max_rpm`.
    #[pyo3(signature = (x, sample_rate, sun_revolutions, max_rpm, run_up, count=None))]
    #[allow(clippy::too_many_arguments)]
    fn peaks<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        sample_rate: &Bound<'py, PyAny>,
        sun_revolutions: &Bound<'py, PyAny>,
        max_rpm: f64,
        run_up: bool,
        count: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        extra::peaks(
            py,
            &self.loaded,
            x,
            sample_rate,
            sun_revolutions,
            max_rpm,
            run_up,
            count,
        )
    }

    /// Diagnoses the record `x` of a ring sensor (as `epicycle diagnose`).
    #[pyo3(signature = (x, sample_rate, speed=None, speed_range=None, exact_speed=false, tacho=None, pulses_per_rev=None, tacho_shaft=None, baseline=None, harmonics=None))]
    #[allow(clippy::too_many_arguments)]
    fn diagnose<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        sample_rate: &Bound<'py, PyAny>,
        speed: Option<&Bound<'py, PyAny>>,
        speed_range: Option<&Bound<'py, PyAny>>,
        exact_speed: bool,
        tacho: Option<&Bound<'py, PyAny>>,
        pulses_per_rev: Option<&Bound<'py, PyAny>>,
        tacho_shaft: Option<&Bound<'py, PyAny>>,
        baseline: Option<&Bound<'py, PyAny>>,
        harmonics: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        diagnose::run(
            self,
            py,
            diagnose::Args {
                x,
                sample_rate,
                speed,
                speed_range,
                exact_speed,
                tacho,
                pulses_per_rev,
                tacho_shaft,
                baseline,
                harmonics,
            },
        )
    }

    /// The gearbox in SI units as JSON text.
    fn to_json(&self) -> PyResult<String> {
        // The gearbox's fields with the settings it is studied under beside them.
        let err = |e: serde_json::Error| PyRuntimeError::new_err(e.to_string());
        let mut v = serde_json::to_value(self.g()).map_err(err)?;
        let a = serde_json::to_value(self.a()).map_err(err)?;
        if let (Some(v), serde_json::Value::Object(a)) = (v.as_object_mut(), a) {
            v.extend(a);
        }
        serde_json::to_string(&v).map_err(err)
    }

    /// Whether two gearboxes are the same (every SI field equal; name and settings, the
    /// model included).
    fn same_as(&self, other: &GearboxCore) -> bool {
        self.g() == other.g() && self.a() == other.a()
    }

    /// The same gearbox with another model.
    fn with_model(&self, py: Python<'_>, model: &Bound<'_, PyAny>) -> PyResult<GearboxCore> {
        let mut errors = Vec::new();
        let model = model_name(Some(model), &mut errors);
        check(py, "the arguments", errors)?;
        let model = model.flatten();
        if model.is_none() {
            return Err(field_error(
                py,
                "model",
                "None",
                "must be a model name (paper, paper-consistent, planar, torsional)",
            ));
        }
        Ok(GearboxCore {
            loaded: with_model(py, self.loaded.clone(), model.as_deref())?,
            text: self.text.clone(),
            model,
            mats: std::sync::OnceLock::new(),
        })
    }

    /// What builds this gearbox again: `(text, source, model)` for
    /// `load_str(text, source, model)` (the TOML text read, where it came from, and the
    /// model override or `None`).
    fn state(&self) -> (String, String, Option<String>) {
        (
            self.text.clone(),
            self.loaded.source.clone(),
            self.model.clone(),
        )
    }

    /// Mass, mean stiffness and mesh stiffness matrices (SI, DOF order).
    fn matrices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = Model::new(self.g(), self.a().model)
            .checked_matrices()
            .map_err(|e| analysis_error(py, e))?;
        let d = PyDict::new(py);
        d.set_item("mass", mat(py, &m.mass))?;
        d.set_item("stiffness", mat(py, &m.stiffness))?;
        d.set_item("mesh_stiffness", mat(py, &m.mesh_stiffness))?;
        Ok(d)
    }

    /// Modal analysis (as `epicycle modes`).
    fn modes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let g = self.g().clone();
        let kind = self.a().model;
        let modes = py
            .detach(move || modal::analyse(&Model::new(&g, kind)))
            .map_err(|e| analysis_error(py, e))?;
        let document =
            output::modes_json(&self.provenance(), &modes, &self.loaded.warnings).to_string();
        let n = modes.modes.len();
        let dof = modes.coordinates.len();
        let components: Vec<String> = modes
            .modes
            .first()
            .map(|m| m.shares.iter().map(|s| s.component.clone()).collect())
            .unwrap_or_default();
        let nc = components.len();
        let d = PyDict::new(py);
        d.set_item("model", modes.model.name())?;
        d.set_item("coordinates", modes.coordinates.clone())?;
        d.set_item("coordinate_units", modes.coordinate_units.clone())?;
        let col = |f: &dyn Fn(&modal::Mode) -> f64| arr1(py, modes.modes.iter().map(f).collect());
        d.set_item("frequencies_hz", col(&|m| m.frequency_hz))?;
        d.set_item("eigenvalues", col(&|m| m.eigenvalue))?;
        d.set_item("participation_factors", col(&|m| m.participation_factor))?;
        d.set_item("effective_mass_ratios", col(&|m| m.effective_mass_ratio))?;
        d.set_item(
            "multiplicity",
            PyArray1::from_vec(
                py,
                modes.modes.iter().map(|m| m.multiplicity as i64).collect(),
            ),
        )?;
        d.set_item(
            "group",
            PyArray1::from_vec(py, modes.modes.iter().map(|m| m.group as i64).collect()),
        )?;
        d.set_item("shapes", arr2(py, dof, n, |i, k| modes.modes[k].shape[i]))?;
        d.set_item(
            "classes",
            modes
                .modes
                .iter()
                .map(|m| m.class.name())
                .collect::<Vec<_>>(),
        )?;
        d.set_item(
            "descriptions",
            modes
                .modes
                .iter()
                .map(|m| m.description.clone())
                .collect::<Vec<_>>(),
        )?;
        d.set_item(
            "dominant_motion",
            modes
                .modes
                .iter()
                .map(|m| m.dominant_motion.clone())
                .collect::<Vec<_>>(),
        )?;
        d.set_item("components", components)?;
        d.set_item(
            "kinetic_energy_shares",
            arr2(py, n, nc, |k, c| modes.modes[k].shares[c].kinetic),
        )?;
        d.set_item(
            "strain_energy_shares",
            arr2(py, n, nc, |k, c| {
                let m = &modes.modes[k];
                if m.strain_is_defined() {
                    m.shares[c].strain.unwrap_or(f64::NAN)
                } else {
                    f64::NAN
                }
            }),
        )?;
        d.set_item(
            "distinct_frequencies_hz",
            arr1(py, modes.distinct_frequencies_hz()),
        )?;
        d.set_item("rigid_body_modes", modes.rigid_body_modes)?;
        d.set_item("axis_inertia", modes.axis_inertia)?;
        d.set_item("effective_mass_sum", modes.effective_mass_sum)?;
        d.set_item("relative_residual", modes.checks.relative_residual)?;
        d.set_item("orthonormality_error", modes.checks.orthonormality_error)?;
        d.set_item("document", document)?;
        Ok(d)
    }

    /// Quasi-static load sharing with manufacturing errors (as `epicycle load-sharing`):
    /// `torque` on the sun (default 100 N m), `pin_errors`, `runout` and `tooth_thickness`
    /// in the syntax of `--pin-error`, `--runout` and `--tooth-thickness`, and with
    /// `tolerance`, `runout_tolerance` or `thickness_tolerance` the Monte Carlo
    /// distribution.
    #[pyo3(signature = (torque=None, pin_errors=None, tolerance=None, samples=None, seed=None, runout=None, tooth_thickness=None, runout_tolerance=None, thickness_tolerance=None))]
    #[allow(clippy::too_many_arguments)]
    fn load_sharing<'py>(
        &self,
        py: Python<'py>,
        torque: Option<&Bound<'py, PyAny>>,
        pin_errors: Option<&Bound<'py, PyAny>>,
        tolerance: Option<&Bound<'py, PyAny>>,
        samples: Option<&Bound<'py, PyAny>>,
        seed: Option<&Bound<'py, PyAny>>,
        runout: Option<&Bound<'py, PyAny>>,
        tooth_thickness: Option<&Bound<'py, PyAny>>,
        runout_tolerance: Option<&Bound<'py, PyAny>>,
        thickness_tolerance: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        use epicycle_core::loadsharing::{
            monte_carlo_with, ManufacturingErrors, StaticSystem, Tolerances, MAX_SAMPLES,
            MAX_TOLERANCE,
        };
        use epicycle_io::output::load_sharing::{load_sharing_json, LoadSharingRun};
        use epicycle_io::pin_errors as spec;
        let mut errors = Vec::new();
        let model = Model::new(self.g(), self.a().model);
        if model.translations.is_empty() {
            errors.push(FieldError::new(
                "model",
                model.kind.name(),
                "the model has no planet translations, so a pin error has nothing to act on: use the planar or a paper model",
            ));
        }
        let torque = torque_arg(torque, &mut errors);
        let mut made = ManufacturingErrors::default();
        let planets = model.planets;
        for (name, syntax) in [
            (
                "pin_errors",
                "in the --pin-error syntax, e.g. \"1:tangential=20um\"",
            ),
            (
                "runout",
                "in the --runout syntax, e.g. \"sun:eccentricity=10um,angle=30deg\"",
            ),
            (
                "tooth_thickness",
                "in the --tooth-thickness syntax, e.g. \"2:-20um\"",
            ),
        ] {
            let arg = match name {
                "pin_errors" => pin_errors,
                "runout" => runout,
                _ => tooth_thickness,
            };
            for (i, t) in strings(arg, name, syntax, &mut errors).iter().enumerate() {
                let r = match name {
                    "pin_errors" => spec::parse(t, planets).map(|e| made.pins.push(e)),
                    "runout" => spec::parse_runout(t, planets).map(|e| made.runout.push(e)),
                    _ => spec::parse_thickness(t, planets).map(|e| made.thickness.push(e)),
                };
                if let Err(e) = r {
                    errors.push(FieldError::new(
                        format!("{name}[{i}]"),
                        format!("\"{t}\""),
                        e,
                    ));
                }
            }
        }
        let tolerance = match opt_quantity(tolerance, "tolerance", units::Kind::Length, &mut errors)
        {
            Some(Some(t)) if (0.0..=MAX_TOLERANCE).contains(&t) => Some(Some(t)),
            Some(Some(t)) => {
                errors.push(FieldError::new(
                    "tolerance",
                    format!("{} m", show_f64(t)),
                    format!(
                        "the tolerance must be between 0 and {} mm",
                        MAX_TOLERANCE * 1e3
                    ),
                ));
                None
            }
            other => other,
        };
        let mut tolerances = Tolerances::default();
        let runout_tol = strings(
            runout_tolerance,
            "runout_tolerance",
            "in the --runout-tolerance syntax, e.g. \"20um\" or \"sun=20um,planets=15um\"",
            &mut errors,
        );
        for t in &runout_tol {
            if let Err(e) = spec::parse_runout_tolerance(t, &mut tolerances) {
                errors.push(FieldError::new("runout_tolerance", format!("\"{t}\""), e));
            }
        }
        let thickness_tol = opt_quantity(
            thickness_tolerance,
            "thickness_tolerance",
            units::Kind::Length,
            &mut errors,
        );
        match thickness_tol {
            Some(Some(t)) if (0.0..=spec::MAX_GEAR_ERROR).contains(&t) => tolerances.thickness = t,
            Some(Some(t)) => errors.push(FieldError::new(
                "thickness_tolerance",
                format!("{} m", show_f64(t)),
                "the tolerance must be between 0 and 10 mm",
            )),
            _ => {}
        }
        let samples = integer(samples, "samples", (1, MAX_SAMPLES as i128), &mut errors);
        let seed = integer(seed, "seed", (0, u64::MAX.into()), &mut errors);
        check(py, "the load-sharing options", errors)?;
        let torque = torque.expect("checked");
        let tolerance = tolerance.expect("checked");
        tolerances.position = tolerance.unwrap_or(0.0);
        let wanted =
            tolerance.is_some() || !runout_tol.is_empty() || matches!(thickness_tol, Some(Some(_)));
        let samples = samples.expect("checked").map_or(2000, |s| s as usize);
        let seed = seed.expect("checked").map_or(1, |s| s as u64);
        let g = self.g().clone();
        let sys = py
            .detach(|| StaticSystem::new(&g, &model))
            .map_err(|e| analysis_error(py, e))?;
        let mut errors = Vec::new();
        for e in sys.unsupported(&made) {
            errors.push(FieldError::new("runout", model.kind.name(), e));
        }
        for e in sys.unsupported_tolerances(&tolerances) {
            errors.push(FieldError::new("runout_tolerance", model.kind.name(), e));
        }
        check(py, "the load-sharing options", errors)?;
        let (s, dist) = py
            .detach(|| -> Result<_, epicycle_core::AnalysisError> {
                let s = sys.solve_errors(torque, &made)?;
                let d = if wanted {
                    Some(monte_carlo_with(&sys, torque, &tolerances, samples, seed)?)
                } else {
                    None
                };
                Ok((s, d))
            })
            .map_err(|e| analysis_error(py, e))?;
        let run = LoadSharingRun {
            torque,
            errors: &made,
            result: &s,
            distribution: dist.as_ref(),
        };
        let document = load_sharing_json(&self.provenance(), &run).to_string();
        let d = PyDict::new(py);
        d.set_item("sun_planet_load_n", arr1(py, s.sun_planet.clone()))?;
        d.set_item("ring_planet_load_n", arr1(py, s.ring_planet.clone()))?;
        d.set_item(
            "k_gamma_samples",
            dist.as_ref().map(|x| arr1(py, x.k_gamma.clone())),
        )?;
        d.set_item("document", document)?;
        Ok(d)
    }

    /// The forced response under load over sun speeds `speeds_rpm` by harmonic balance
    /// (as `epicycle response`): `torque` on the sun (default 100 N m), `harmonics` mesh
    /// harmonics (default 12), the Floquet stability of each speed unless `stability` is
    /// false.
    #[pyo3(signature = (speeds_rpm, torque=None, harmonics=None, stability=true, progress=None, transmission_error=None))]
    #[allow(clippy::too_many_arguments)]
    fn response<'py>(
        &self,
        py: Python<'py>,
        speeds_rpm: &Bound<'py, PyAny>,
        torque: Option<&Bound<'py, PyAny>>,
        harmonics: Option<&Bound<'py, PyAny>>,
        stability: bool,
        progress: Option<&Bound<'py, PyAny>>,
        transmission_error: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        use epicycle_core::response::{self, ResponseOptions, DEFAULT_HARMONICS};
        use epicycle_io::output::response::response_json;
        let mut errors = Vec::new();
        let speeds = sun_speeds(speeds_rpm, "give at least one sun speed", &mut errors);
        let torque = torque_arg(torque, &mut errors);
        let te = transmission_error_arg(transmission_error, &mut errors);
        let harmonics = integer(
            harmonics,
            "harmonics",
            (1, response::MAX_HARMONICS as i128),
            &mut errors,
        );
        if let (Some(s), Some(t), Some(h), Some(e)) = (&speeds, torque, harmonics, &te) {
            let o = ResponseOptions {
                sun_rpm: s.clone(),
                torque: t,
                harmonics: h.map_or(DEFAULT_HARMONICS, |h| h as usize),
                stability,
                transmission_error: e.clone(),
            };
            errors.extend(
                response::option_errors(self.g(), self.a(), &o)
                    .into_iter()
                    .filter(|e| e.path != "speed" && e.path != "torque"),
            );
        }
        check(py, "the response options", errors)?;
        let o = ResponseOptions {
            sun_rpm: speeds.expect("checked"),
            torque: torque.expect("checked"),
            harmonics: harmonics
                .expect("checked")
                .map_or(DEFAULT_HARMONICS, |h| h as usize),
            stability,
            transmission_error: te.expect("checked"),
        };
        let g = self.g().clone();
        let a = self.a().clone();
        let total = o.sun_rpm.len().max(1) as f64;
        let r = run::run(py, progress, move |t| {
            response::forced_response(&g, &a, &o, &|done| t.tick(done as f64 / total))
        })?
        .map_err(|e| analysis_error(py, e))?;
        let document = response_json(&self.provenance(), &r).to_string();
        let ns = r.sun_rpm.len();
        let per_mesh = |f: &dyn Fn(&response::MeshResponse) -> &Vec<f64>| {
            let rows: Vec<Vec<f64>> = r.meshes.iter().map(|m| f(m).clone()).collect();
            rows2(py, &rows, ns)
        };
        let d = PyDict::new(py);
        d.set_item("sun_rpm", arr1(py, r.sun_rpm.clone()))?;
        d.set_item("mesh_hz", arr1(py, r.mesh_hz.clone()))?;
        d.set_item("dynamic_factor", per_mesh(&|m| &m.dynamic_factor))?;
        d.set_item("max_force_n", per_mesh(&|m| &m.max_force_n))?;
        d.set_item("min_force_n", per_mesh(&|m| &m.min_force_n))?;
        d.set_item("dte_pp_m", per_mesh(&|m| &m.dte_pp_m))?;
        let per_bearing = |f: &dyn Fn(&response::BearingResponse) -> &Vec<f64>| {
            let rows: Vec<Vec<f64>> = r.bearings.iter().map(|b| f(b).clone()).collect();
            rows2(py, &rows, ns)
        };
        d.set_item("bearing_max_force_n", per_bearing(&|b| &b.max_force_n))?;
        d.set_item(
            "bearing_dynamic_force_n",
            per_bearing(&|b| &b.dynamic_amplitude_n),
        )?;
        d.set_item("truncation", arr1(py, r.truncation.clone()))?;
        d.set_item("document", document)?;
        Ok(d)
    }

    /// The periodic orbits with tooth separation between two sun speeds by arclength
    /// continuation (as `epicycle response --contact`); `bearing_clearance`, a length, is the
    /// radial clearance of every planet bearing (as `--bearing-clearance`).
    #[pyo3(signature = (speeds_rpm, torque=None, harmonics=None, backlash=None, stability=true, transmission_error=None, bearing_clearance=None))]
    #[allow(clippy::too_many_arguments)]
    fn contact_response<'py>(
        &self,
        py: Python<'py>,
        speeds_rpm: &Bound<'py, PyAny>,
        torque: Option<&Bound<'py, PyAny>>,
        harmonics: Option<&Bound<'py, PyAny>>,
        backlash: Option<&Bound<'py, PyAny>>,
        stability: bool,
        transmission_error: Option<&Bound<'py, PyAny>>,
        bearing_clearance: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        use epicycle_core::response::{self, ContactOptions, ResponseOptions, DEFAULT_HARMONICS};
        use epicycle_io::output::response::contact_json;
        let mut errors = Vec::new();
        let speeds = sun_speeds(
            speeds_rpm,
            "give the two sun speeds the continuation runs between",
            &mut errors,
        );
        if let Some(v) = &speeds {
            if v.len() != 2 || v.first() == v.last() {
                errors.push(FieldError::new(
                    "speeds_rpm",
                    format!("{} speeds", v.len()),
                    "give two different sun speeds, the ends of the range",
                ));
            }
        }
        let torque = torque_arg(torque, &mut errors);
        let harmonics = integer(
            harmonics,
            "harmonics",
            (1, response::MAX_HARMONICS as i128),
            &mut errors,
        );
        let backlash = opt_quantity(backlash, "backlash", units::Kind::Length, &mut errors);
        let bearing_clearance = opt_quantity(
            bearing_clearance,
            "bearing_clearance",
            units::Kind::Length,
            &mut errors,
        );
        let te = transmission_error_arg(transmission_error, &mut errors);
        if let Some(e) = &te {
            // Its range rule, whatever the other arguments (the harmonics it needs are
            // checked with the balance's own).
            let probe = ResponseOptions {
                sun_rpm: vec![1000.0, 1001.0],
                torque: 100.0,
                harmonics: e.highest_harmonic().max(1),
                stability: false,
                transmission_error: e.clone(),
            };
            errors.extend(
                response::option_errors(self.g(), self.a(), &probe)
                    .into_iter()
                    .filter(|x| x.path.starts_with("transmission_error")),
            );
        }
        check(py, "the contact-response options", errors)?;
        let o = ResponseOptions {
            sun_rpm: speeds.expect("checked"),
            torque: torque.expect("checked"),
            harmonics: harmonics
                .expect("checked")
                .map_or(DEFAULT_HARMONICS, |h| h as usize),
            stability: false,
            transmission_error: te.expect("checked"),
        };
        let c = ContactOptions {
            backlash: backlash.expect("checked"),
            bearing_clearance: bearing_clearance.expect("checked"),
            floquet_every: if stability {
                ContactOptions::default().floquet_every
            } else {
                0
            },
            ..ContactOptions::default()
        };
        let g = self.g().clone();
        let a = self.a().clone();
        let r = py
            .detach(move || response::contact_response(&g, &a, &o, &c))
            .map_err(|e| analysis_error(py, e))?;
        let document = contact_json(&self.provenance(), &r).to_string();
        let d = PyDict::new(py);
        d.set_item("sun_rpm", arr1(py, r.sun_rpm.clone()))?;
        d.set_item("mesh_hz", arr1(py, r.mesh_hz.clone()))?;
        d.set_item("dynamic_factor", arr1(py, r.dynamic_factor.clone()))?;
        d.set_item("separated", arr1(py, r.separated.clone()))?;
        if r.bearing_clearance_m.is_some() {
            d.set_item("bearing_free", arr1(py, r.bearing_free.clone()))?;
            d.set_item("bearing_force_n", arr1(py, r.bearing_force_n.clone()))?;
        }
        d.set_item("document", document)?;
        Ok(d)
    }

    /// Modes at a carrier speed in the carrier frame, with the critical speeds (as
    /// `epicycle modes --carrier-speed`).
    #[pyo3(signature = (carrier_speed, critical_up_to=None))]
    fn carrier_speed_modes<'py>(
        &self,
        py: Python<'py>,
        carrier_speed: &Bound<'py, PyAny>,
        critical_up_to: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        use epicycle_core::modal::rotating::{self, MAX_CARRIER_RPM, RAD_S_PER_RPM};
        let mut errors = Vec::new();
        let limit = MAX_CARRIER_RPM * RAD_S_PER_RPM;
        let speed = |v: Option<&Bound<'py, PyAny>>,
                     name: &str,
                     positive: bool,
                     errors: &mut Vec<FieldError>| {
            let w = match opt_quantity(v, name, units::Kind::Speed, errors)? {
                Some(w) => w,
                None => {
                    errors.push(FieldError::new(
                        name,
                        "None",
                        "a carrier speed is required (e.g. \"3000 rpm\")",
                    ));
                    return None;
                }
            };
            if !(w.is_finite() && w <= limit && (w > 0.0 || (!positive && w == 0.0))) {
                errors.push(FieldError::new(
                    name,
                    format!("{} rpm", show_f64(w / RAD_S_PER_RPM)),
                    format!(
                        "a carrier speed must be {} and at most {MAX_CARRIER_RPM:e} rpm (either sense of rotation gives the same modes: give its size)",
                        if positive { "positive" } else { "zero or positive" }
                    ),
                ));
                return None;
            }
            Some(w)
        };
        let w = speed(Some(carrier_speed), "carrier_speed", false, &mut errors);
        let up_to = match given(critical_up_to) {
            None => Some(None),
            Some(v) => speed(Some(v), "critical_up_to", true, &mut errors).map(Some),
        };
        check(py, "the carrier-speed options", errors)?;
        let (w, up_to) = (w.expect("checked"), up_to.expect("checked"));
        let g = self.g().clone();
        let kind = self.a().model;
        let study = py
            .detach(move || {
                rotating::carrier_speed_study(
                    &Model::new(&g, kind),
                    w,
                    up_to,
                    rotating::SEARCH_POINTS,
                )
            })
            .map_err(|e| analysis_error(py, e))?;
        let document =
            output::rotating_json(&self.provenance(), &study, &self.loaded.warnings).to_string();
        let m = &study.at.modes;
        let d = PyDict::new(py);
        d.set_item(
            "frequencies_hz",
            arr1(py, m.iter().map(|x| x.frequency_hz).collect()),
        )?;
        d.set_item(
            "growth_rates",
            arr1(py, m.iter().map(|x| x.growth_rate).collect()),
        )?;
        d.set_item(
            "motions",
            m.iter().map(|x| x.motion.name()).collect::<Vec<_>>(),
        )?;
        d.set_item(
            "classes",
            m.iter().map(|x| x.class.name()).collect::<Vec<_>>(),
        )?;
        d.set_item(
            "divergence_boundaries_rpm",
            arr1(py, study.critical.divergence_boundaries_rpm.clone()),
        )?;
        d.set_item("document", document)?;
        Ok(d)
    }

    /// Resonance analysis (as `epicycle resonances`), with the response on a grid of
    /// `response_points` mesh frequencies up to `response_max_hz` (default: the file's
    /// grid points, up to 1.1 times the highest realisable resonance).
    #[pyo3(signature = (response_points=None, response_max_hz=None, progress=None))]
    fn resonances<'py>(
        &self,
        py: Python<'py>,
        response_points: Option<&Bound<'py, PyAny>>,
        response_max_hz: Option<&Bound<'py, PyAny>>,
        progress: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut errors = Vec::new();
        let points = integer(
            response_points,
            "response_points",
            (1, 1_000_000),
            &mut errors,
        );
        let max_hz = real(response_max_hz, "response_max_hz", "Hz", &mut errors);
        if let Some(Some(h)) = max_hz {
            if !(h > 0.0 && h <= perturbation::study::MAX_RESPONSE_HZ) {
                errors.push(FieldError::new(
                    "response_max_hz",
                    show_f64(h),
                    "must be positive and at most 1e9 Hz",
                ));
            }
        }
        check(py, "the resonance options", errors)?;
        let response_points = points.flatten().map(|p| p as usize);
        let response_max_hz = max_hz.flatten();
        let g = self.g().clone();
        let a = self.a().clone();
        let (r, grid) = run::run(py, progress, move |_| -> Result<_, CoreAnalysisError> {
            let grid = perturbation::study::ResponseGrid {
                max_hz: response_max_hz,
                points: response_points,
            };
            let (r, grid) = perturbation::study::resonances(&g, &a, Some(grid))?;
            Ok((r, grid.expect("a response grid was asked for")))
        })?
        .map_err(|e| analysis_error(py, e))?;
        let provenance = self.provenance();
        let document = serde_json::to_string(&dynamics::resonances_json(
            &provenance,
            self.g(),
            &self.a().mesh_variation,
            &r,
        ))
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let ng = r.groups.len();
        let d = PyDict::new(py);
        d.set_item("model", r.model.clone())?;
        d.set_item("eps", r.eps)?;
        d.set_item("waveform", r.waveform.clone())?;
        d.set_item("harmonics", r.harmonics)?;
        d.set_item("damping_ratio", r.damping_ratio)?;
        d.set_item("zeroth_order", r.zeroth_order.clone())?;
        d.set_item("threshold", r.threshold)?;
        d.set_item("groups", r.groups.clone())?;
        d.set_item("max_amplitude", arr1(py, r.max_amplitude.clone()))?;
        let res = &r.resonances;
        let col =
            |f: &dyn Fn(&perturbation::Resonance) -> f64| arr1(py, res.iter().map(f).collect());
        d.set_item("excitation_hz", col(&|x| x.excitation_hz))?;
        d.set_item("mesh_order", col(&|x| x.mesh_order))?;
        d.set_item("mesh_hz", col(&|x| x.mesh_hz))?;
        d.set_item("sun_rpm", col(&|x| x.sun_rpm))?;
        d.set_item("coupling", col(&|x| x.coupling))?;
        d.set_item(
            "instability_half_width_hz",
            col(&|x| x.instability_half_width_hz),
        )?;
        d.set_item(
            "harmonic",
            PyArray1::from_vec(py, res.iter().map(|x| x.harmonic as i64).collect()),
        )?;
        d.set_item(
            "kind",
            res.iter().map(|x| x.kind.name()).collect::<Vec<_>>(),
        )?;
        d.set_item(
            "mode_groups",
            PyArray2::from_owned_array(
                py,
                Array2::from_shape_fn((res.len(), 2), |(i, j)| {
                    let (a, b) = res[i].groups;
                    (if j == 0 { a } else { b }) as i64
                }),
            ),
        )?;
        d.set_item(
            "mode_frequencies_hz",
            arr2(py, res.len(), 2, |i, j| {
                let (a, b) = res[i].mode_frequencies_hz;
                if j == 0 {
                    a
                } else {
                    b
                }
            }),
        )?;
        d.set_item(
            "realisable",
            PyArray1::from_vec(py, res.iter().map(|x| x.realisable).collect()),
        )?;
        d.set_item(
            "unstable_at_eps",
            PyArray1::from_vec(py, res.iter().map(|x| x.unstable_at_eps).collect()),
        )?;
        d.set_item(
            "in_operating_range",
            res.iter().map(|x| x.in_operating_range).collect::<Vec<_>>(),
        )?;
        d.set_item(
            "amplitudes",
            arr2(py, res.len(), ng, |i, j| {
                res[i].amplitudes.get(j).copied().unwrap_or(f64::NAN)
            }),
        )?;
        d.set_item(
            "realised_for",
            res.iter()
                .map(|x| x.realised_for.clone())
                .collect::<Vec<_>>(),
        )?;
        d.set_item("possible_hz", arr1(py, r.possible_hz.clone()))?;
        let realised = PyDict::new(py);
        for (name, hz) in &r.realised_hz {
            realised.set_item(name, arr1(py, hz.clone()))?;
        }
        d.set_item("realised_hz", realised)?;
        d.set_item("natural_hz", arr1(py, r.natural_hz.clone()))?;
        let resp = PyDict::new(py);
        resp.set_item("groups", grid.groups.clone())?;
        resp.set_item("mesh_hz", arr1(py, grid.mesh_hz.clone()))?;
        resp.set_item("sun_rpm", arr1(py, grid.sun_rpm.clone()))?;
        resp.set_item("amplitudes", rows2(py, &grid.amplitudes, grid.groups.len()))?;
        d.set_item("response", resp)?;
        d.set_item("document", document)?;
        Ok(d)
    }

    /// Stability map (as `epicycle stability`) on `speeds_rpm x eps`.
    #[pyo3(signature = (speeds_rpm, eps, progress=None))]
    fn stability<'py>(
        &self,
        py: Python<'py>,
        speeds_rpm: &Bound<'py, PyAny>,
        eps: &Bound<'py, PyAny>,
        progress: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut errors = Vec::new();
        let speeds = array1(speeds_rpm, "speeds_rpm", &mut errors);
        let epss = array1(eps, "eps", &mut errors);
        if let Some(v) = &speeds {
            grid_axis(
                ("speeds_rpm", " rpm"),
                v,
                |s| epicycle_core::operating::speed_error("speeds_rpm", s).is_none(),
                (
                    "give at least one sun speed",
                    epicycle_core::operating::SPEED_RULE,
                ),
                &mut errors,
            );
        }
        if let Some(v) = &epss {
            grid_axis(
                ("eps", ""),
                v,
                |e| (0.0..1.0).contains(&e),
                ("give at least one eps value", "eps must lie in [0, 1)"),
                &mut errors,
            );
        }
        check(py, "the stability options", errors)?;
        let (speeds, epss) = (speeds.expect("checked"), epss.expect("checked"));
        let g = self.g().clone();
        let a = self.a().clone();
        let total = (speeds.len() * epss.len()).max(1) as f64;
        let map = run::run(py, progress, move |t| {
            stability::stability_map(&g, &a, &speeds, &epss, &|done| t.tick(done as f64 / total))
        })?
        .map_err(|e| analysis_error(py, e))?;
        let document = dynamics::stability_json(&self.provenance(), &map).to_string();
        let d = PyDict::new(py);
        let ns = map.sun_rpm.len();
        d.set_item("model", map.model.clone())?;
        d.set_item("waveform", map.waveform.clone())?;
        d.set_item("damping_ratio", map.damping_ratio)?;
        d.set_item("sun_rpm", arr1(py, map.sun_rpm.clone()))?;
        d.set_item("mesh_hz", arr1(py, map.mesh_hz.clone()))?;
        d.set_item("eps", arr1(py, map.eps.clone()))?;
        d.set_item("spectral_radius", rows2(py, &map.spectral_radius, ns))?;
        d.set_item("growth_rate", rows2(py, &map.growth_rate, ns))?;
        d.set_item(
            "perturbation_growth_rate",
            rows2(py, &map.perturbation_growth_rate, ns),
        )?;
        d.set_item("agreement", map.agreement())?;
        d.set_item(
            "spectral_radius_rounding",
            rows2(py, &map.spectral_radius_rounding, ns),
        )?;
        d.set_item(
            "floquet_unstable",
            PyArray2::from_owned_array(
                py,
                Array2::from_shape_fn((map.floquet_unstable.len(), ns), |(i, j)| {
                    map.floquet_unstable[i][j]
                }),
            ),
        )?;
        d.set_item("document", document)?;
        Ok(d)
    }

    /// Characteristic frequencies and the Campbell/vulnerability data (as
    /// `epicycle frequencies`).
    #[pyo3(signature = (speed=None, speed_range=None, harmonics=None, sidebands=None, progress=None))]
    fn frequencies<'py>(
        &self,
        py: Python<'py>,
        speed: Option<&Bound<'py, PyAny>>,
        speed_range: Option<&Bound<'py, PyAny>>,
        harmonics: Option<&Bound<'py, PyAny>>,
        sidebands: Option<&Bound<'py, PyAny>>,
        progress: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let g = self.g();
        let mut errors = Vec::new();
        let harmonics = integer(harmonics, "harmonics", (1, 100), &mut errors);
        let sidebands = integer(sidebands, "sidebands", (0, 20), &mut errors);
        let rpm = self.sun_rpm(speed, &mut errors);
        let span = match given(speed_range) {
            Some(r) => range(r, "speed_range", units::Kind::Speed, &mut errors)
                .map(|(a, b)| (a * TO_RPM, b * TO_RPM)),
            None => match self.a().speed {
                Some(Speed::Range { min, max }) => Some((min * TO_RPM, max * TO_RPM)),
                Some(Speed::Constant { sun }) => Some((0.0, 2.0 * sun * TO_RPM)),
                None => rpm.map(|r| (0.0, r.max(6000.0))),
            },
        };
        check(py, "the frequency options", errors)?;
        let (rpm, span) = (rpm.expect("checked"), span.expect("checked"));
        let harmonics = harmonics.expect("checked").map_or(5, |h| h as usize);
        let sidebands = sidebands.expect("checked").map_or(3, |s| s as usize);
        let c = frequencies::characteristic(
            g,
            &self.a().mesh_variation.phasing,
            rpm,
            harmonics,
            sidebands,
        )
        .map_err(|e| frequency_error(py, e))?;
        let gc = g.clone();
        let a = self.a().clone();
        let r = run::run(py, progress, move |_| perturbation::analyse(&gc, &a))?
            .map_err(|e| analysis_error(py, e))?;
        let targets = campbell::targets_from_resonances(&r);
        let v = campbell::for_analysis(g, self.a(), &targets, span, harmonics)
            .map_err(|e| frequency_error(py, e))?;
        let p = self.provenance();
        let document = serde_json::json!({
            "characteristic": epicycle_io::output::frequencies::characteristic_json(&p, &c),
            "vulnerability": epicycle_io::output::frequencies::vulnerability_json(&p, &v),
        })
        .to_string();
        let d = PyDict::new(py);
        d.set_item("document", document)?;
        let s = &c.speeds;
        let speeds = PyDict::new(py);
        speeds.set_item("sun_rpm", s.sun_rpm)?;
        speeds.set_item("sun_hz", s.sun_hz)?;
        speeds.set_item("carrier_rpm", s.carrier_rpm)?;
        speeds.set_item("carrier_hz", s.carrier_hz)?;
        speeds.set_item("mesh_hz", s.mesh_hz)?;
        speeds.set_item("planet_relative_hz", s.planet_relative_hz)?;
        speeds.set_item("planet_absolute_hz", s.planet_absolute_hz)?;
        speeds.set_item("planet_pass_hz", s.planet_pass_hz)?;
        d.set_item("speeds", speeds)?;
        d.set_item("mesh_harmonics", harmonics)?;
        d.set_item("sidebands", sidebands)?;
        d.set_item("bearing_geometry", c.bearing_geometry)?;
        let f = &c.frequencies;
        d.set_item(
            "names",
            f.iter().map(|x| x.name.clone()).collect::<Vec<_>>(),
        )?;
        d.set_item("kinds", f.iter().map(|x| x.kind.name()).collect::<Vec<_>>())?;
        d.set_item("hz", arr1(py, f.iter().map(|x| x.hz).collect()))?;
        d.set_item("orders", arr1(py, f.iter().map(|x| x.order).collect()))?;
        d.set_item(
            "descriptions",
            f.iter().map(|x| x.description.clone()).collect::<Vec<_>>(),
        )?;
        let cb = PyDict::new(py);
        cb.set_item("speed_range_rpm", arr1(py, v.speed_range_rpm.to_vec()))?;
        cb.set_item(
            "target_names",
            v.targets.iter().map(|t| t.name.clone()).collect::<Vec<_>>(),
        )?;
        cb.set_item(
            "target_kinds",
            v.targets.iter().map(|t| t.kind.name()).collect::<Vec<_>>(),
        )?;
        cb.set_item(
            "target_hz",
            arr1(py, v.targets.iter().map(|t| t.hz).collect()),
        )?;
        cb.set_item(
            "line_names",
            v.lines
                .iter()
                .map(|l| l.excitation.clone())
                .collect::<Vec<_>>(),
        )?;
        cb.set_item(
            "line_orders",
            arr1(py, v.lines.iter().map(|l| l.order).collect()),
        )?;
        cb.set_item(
            "line_hz",
            arr2(py, v.lines.len(), 2, |i, j| v.lines[i].hz[j]),
        )?;
        let x = &v.crossings;
        cb.set_item(
            "crossing_excitations",
            x.iter().map(|c| c.excitation.clone()).collect::<Vec<_>>(),
        )?;
        cb.set_item(
            "crossing_orders",
            arr1(py, x.iter().map(|c| c.order).collect()),
        )?;
        cb.set_item(
            "crossing_targets",
            x.iter().map(|c| c.target.clone()).collect::<Vec<_>>(),
        )?;
        cb.set_item(
            "crossing_target_hz",
            arr1(py, x.iter().map(|c| c.target_hz).collect()),
        )?;
        cb.set_item(
            "crossing_sun_rpm",
            arr1(py, x.iter().map(|c| c.sun_rpm).collect()),
        )?;
        cb.set_item(
            "crossing_in_operating_range",
            x.iter().map(|c| c.in_operating_range).collect::<Vec<_>>(),
        )?;
        d.set_item("campbell", cb)?;
        Ok(d)
    }

    /// Simulated accelerometer signal (as `epicycle simulate`, without the files).
    /// Options left as `None` take the gearbox's `[simulation]` values, then the CLI's
    /// defaults.
    #[pyo3(signature = (speed=None, run_up=None, duration=None, sample_rate=None, torque=None,
        faults=None, snr_db=None, seed=None, damping=None, steps_per_sample=None,
        sensor_angle=None, sensor_window=None, sensor_width=None, housing=None,
        keep_coordinates=None, progress=None, contact=None, backlash=None,
        transmission_error=None, bearing_clearance=None))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        speed: Option<&Bound<'py, PyAny>>,
        run_up: Option<&Bound<'py, PyAny>>,
        duration: Option<&Bound<'py, PyAny>>,
        sample_rate: Option<&Bound<'py, PyAny>>,
        torque: Option<&Bound<'py, PyAny>>,
        faults: Option<&Bound<'py, PyAny>>,
        snr_db: Option<&Bound<'py, PyAny>>,
        seed: Option<&Bound<'py, PyAny>>,
        damping: Option<&Bound<'py, PyAny>>,
        steps_per_sample: Option<&Bound<'py, PyAny>>,
        sensor_angle: Option<&Bound<'py, PyAny>>,
        sensor_window: Option<&Bound<'py, PyAny>>,
        sensor_width: Option<&Bound<'py, PyAny>>,
        housing: Option<&Bound<'py, PyAny>>,
        keep_coordinates: Option<&Bound<'py, PyAny>>,
        progress: Option<&Bound<'py, PyAny>>,
        contact: Option<&Bound<'py, PyAny>>,
        backlash: Option<&Bound<'py, PyAny>>,
        transmission_error: Option<&Bound<'py, PyAny>>,
        bearing_clearance: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let g = self.g();
        let file = &self.loaded.simulation;
        let mut errors = Vec::new();
        // Each setting with where it came from, so that the settings' own rules (checked
        // by the simulation) name the argument, or the file's `[simulation]` key.
        let mut pick = |v: Option<&Bound<'py, PyAny>>,
                        name: &str,
                        kind,
                        from_file: Option<f64>,
                        default: f64| {
            let origin = match (given(v), from_file) {
                (Some(_), _) => Origin::Argument,
                (None, Some(_)) => Origin::File,
                (None, None) => Origin::Default,
            };
            let x = opt_quantity(v, name, kind, &mut errors)
                .map(|x| x.or(from_file).unwrap_or(default));
            (x, origin)
        };
        let (dur, o_dur) = pick(duration, "duration", units::Kind::Time, file.duration, 1.0);
        let (fs, o_fs) = pick(
            sample_rate,
            "sample_rate",
            units::Kind::Frequency,
            file.sample_rate,
            51_200.0,
        );
        let (tq, o_tq) = pick(torque, "torque", units::Kind::Torque, file.torque, 100.0);
        // `sensor_angle`: one angle, or a list (the main sensor first, then the further
        // ones, which then replace the file's `extra_sensors`).
        let (main_angle, extra_items): (Option<Bound<'py, PyAny>>, Vec<Bound<'py, PyAny>>) =
            match given(sensor_angle) {
                Some(v) if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() => {
                    let items: Vec<Bound<'py, PyAny>> = v
                        .try_iter()
                        .map(|it| it.filter_map(Result::ok).collect())
                        .unwrap_or_default();
                    let mut it = items.into_iter();
                    (it.next(), it.collect())
                }
                other => (other.cloned(), Vec::new()),
            };
        let listed = given(sensor_angle)
            .is_some_and(|v| v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>());
        let (angle, o_angle) = pick(
            main_angle.as_ref(),
            "sensor_angle",
            units::Kind::Angle,
            file.sensor_angle,
            0.0,
        );
        let (width, o_width) = pick(
            sensor_width,
            "sensor_width",
            units::Kind::Angle,
            file.sensor_width,
            0.0,
        );
        let extra_angles: Vec<f64> = if listed {
            extra_items
                .iter()
                .enumerate()
                .filter_map(|(i, v)| {
                    opt_quantity(
                        Some(v),
                        &format!("sensor_angle[{}]", i + 1),
                        units::Kind::Angle,
                        &mut errors,
                    )
                    .flatten()
                })
                .collect()
        } else {
            file.extra_sensor_angles.clone()
        };
        let run_up = given(run_up);
        let speed = given(speed);
        if let (Some(r), Some(_)) = (run_up, speed) {
            errors.push(FieldError::new(
                "run_up",
                show(r),
                "give either speed or run_up, not both",
            ));
        }
        let file_run_up = speed.is_none().then_some(file.run_up_rpm).flatten();
        let o_speed = match (run_up, file_run_up) {
            (Some(_), _) => Origin::Argument,
            (None, Some(_)) => Origin::File,
            (None, None) => Origin::Default,
        };
        let profile = match (run_up, file_run_up) {
            (Some(r), _) => range(r, "run_up", units::Kind::Speed, &mut errors).map(|(a, b)| {
                SpeedProfile::RunUp {
                    from_rpm: a * TO_RPM,
                    to_rpm: b * TO_RPM,
                }
            }),
            (None, Some((from_rpm, to_rpm))) => Some(SpeedProfile::RunUp { from_rpm, to_rpm }),
            (None, None) => self
                .sun_rpm(speed, &mut errors)
                .map(|sun_rpm| SpeedProfile::Constant { sun_rpm }),
        };
        let fault_specs = strings(
            faults,
            "faults",
            "in the --fault syntax, e.g. \"sun-tooth:depth=0.3\"",
            &mut errors,
        );
        let mut all_faults = file.faults.clone();
        for (i, f) in fault_specs.iter().enumerate() {
            match epicycle_io::faults::parse_for(f, Some(g)) {
                Ok(x) => all_faults.push(x),
                Err(e) => errors.push(FieldError::new(
                    format!("faults[{i}]"),
                    format!("\"{f}\""),
                    e,
                )),
            }
        }
        let snr = real(snr_db, "snr_db", "dB", &mut errors);
        let o_snr = if given(snr_db).is_some() {
            Origin::Argument
        } else {
            Origin::File
        };
        let seed = integer(seed, "seed", (0, u64::MAX.into()), &mut errors);
        let steps = integer(steps_per_sample, "steps_per_sample", (1, 64), &mut errors);
        let keep = flag(keep_coordinates, "keep_coordinates", &mut errors);
        let contact = flag(contact, "contact", &mut errors);
        let backlash = opt_quantity(backlash, "backlash", units::Kind::Length, &mut errors);
        let te = transmission_error_arg(transmission_error, &mut errors);
        let clearance_given = given(bearing_clearance).is_some();
        let clearance = opt_quantity(
            bearing_clearance,
            "bearing_clearance",
            units::Kind::Length,
            &mut errors,
        );
        // The arguments, else the file's `[simulation]` contact, backlash and error.
        let te_given = given(transmission_error).is_some();
        let contact_on = |c: Option<bool>| c.unwrap_or(file.contact == Some(true));
        if let (Some(Some(b)), Some(c)) = (backlash, contact) {
            if !contact_on(c) {
                errors.push(FieldError::new(
                    "backlash",
                    format!("{b} m"),
                    "needs contact=True (the back flanks meet only when the teeth can separate)",
                ));
            }
        }
        let damping = match text(
            damping,
            "damping",
            ": \"modal\" or \"rayleigh\"",
            &mut errors,
        ) {
            None => None,
            Some(None) => {
                if file.rayleigh == Some(true) {
                    Some(Damping::Rayleigh)
                } else {
                    Some(Damping::Modal)
                }
            }
            Some(Some(d)) if d == "modal" => Some(Damping::Modal),
            Some(Some(d)) if d == "rayleigh" => Some(Damping::Rayleigh),
            Some(Some(other)) => {
                errors.push(FieldError::new(
                    "damping",
                    format!("\"{other}\""),
                    "must be \"modal\" or \"rayleigh\"",
                ));
                None
            }
        };
        let window = match text(
            sensor_window,
            "sensor_window",
            ": \"gaussian\", \"hann\" or \"distance\"",
            &mut errors,
        ) {
            None => None,
            Some(None) => Some(file.sensor_window.unwrap_or_default()),
            Some(Some(w)) => match epicycle_core::simulate::PassWindow::parse(&w) {
                Some(w) => Some(w),
                None => {
                    errors.push(FieldError::new(
                        "sensor_window",
                        format!("\"{w}\""),
                        "must be \"gaussian\", \"hann\" or \"distance\"",
                    ));
                    None
                }
            },
        };
        let path = match given(housing) {
            None => Some((file.housing_modes(g), file.ring_modes.clone())),
            Some(h) => housing_arg(h, g.ring.mass, &mut errors),
        };
        let housing_given = given(housing).is_some();
        check(py, "the simulation options", errors)?;
        let (housing_modes, ring_modes) = path.expect("checked");
        let settings = SimulationSettings {
            duration: dur.expect("checked"),
            sample_rate: fs.expect("checked"),
            steps_per_sample: steps.expect("checked").map_or(1, |s| s as usize),
            speed: profile.expect("checked"),
            input_torque: tq.expect("checked"),
            damping: damping.expect("checked"),
            faults: all_faults,
            snr_db: snr.expect("checked").or(file.snr_db),
            seed: seed
                .expect("checked")
                .map(|s| s as u64)
                .or(file.seed)
                .unwrap_or(1),
            sensor_angle: angle.expect("checked"),
            sensor_width: width.expect("checked"),
            sensor_window: window.expect("checked"),
            housing: housing_modes,
            ring_modes,
            extra_sensor_angles: extra_angles.clone(),
            keep_coordinates: keep.expect("checked").unwrap_or(false),
            contact: contact_on(contact.expect("checked")).then_some(
                epicycle_core::response::nonlinear::Contact {
                    backlash: backlash.expect("checked").or(file.backlash),
                },
            ),
            bearing_clearance: clearance.expect("checked").or(file.bearing_clearance),
            transmission_error: if te_given {
                te.expect("checked")
            } else {
                file.transmission_error.clone()
            },
        };
        // The simulation's names of its settings (the command line's flags) to this
        // method's arguments, or to the file's keys for the settings taken from it.
        let faults_given = !fault_specs.is_empty();
        let rename = |path: &str| -> String {
            let named = |arg: &str, origin: Origin| match origin {
                Origin::File => format!("simulation.{arg}"),
                Origin::Argument | Origin::Default => arg.to_string(),
            };
            match path {
                "duration" => named("duration", o_dur),
                "sample_rate" => named("sample_rate", o_fs),
                "torque" => named("torque", o_tq),
                "sensor_angle" => named("sensor_angle", o_angle),
                "sensor_width" => named("sensor_width", o_width),
                p if p.starts_with("housing") && housing_given => p.to_string(),
                p if p.starts_with("housing") => format!("simulation.{p}"),
                p if p.starts_with("sensor_angles[") => {
                    let k = p
                        .trim_start_matches("sensor_angles[")
                        .trim_end_matches(']')
                        .parse::<usize>()
                        .unwrap_or(1);
                    if listed {
                        format!("sensor_angle[{k}]")
                    } else {
                        format!("simulation.extra_sensors[{}]", k - 1)
                    }
                }
                "snr" => named("snr_db", o_snr),
                "bearing_clearance" if !clearance_given => "simulation.bearing_clearance".into(),
                "fault" if faults_given => "faults".to_string(),
                "fault" => "simulation.faults".to_string(),
                "speed" if matches!(settings.speed, SpeedProfile::RunUp { .. }) => {
                    named("run_up", o_speed)
                }
                other => other.to_string(),
            }
        };
        let gc = g.clone();
        let a = self.a().clone();
        let st = settings.clone();
        let sim = run::run(py, progress, move |t| {
            simulate::simulate(&gc, &a, &st, &|f| t.tick(f))
        })?
        .map_err(|e| match e {
            CoreAnalysisError::Invalid(i) => {
                let errors = i
                    .errors
                    .into_iter()
                    .map(|e| FieldError::new(rename(&e.path), e.value, e.rule))
                    .collect();
                check(py, "the simulation options", errors)
                    .err()
                    .unwrap_or_else(|| AnalysisError::new_err("invalid settings"))
            }
            other => analysis_error(py, other),
        })?;
        let n = sim.time_s.len();
        let rms = signal::rms(&sim.acceleration);
        let impacts = sim.impacts_s.len();
        let d = PyDict::new(py);
        d.set_item("model", sim.model.clone())?;
        d.set_item("sample_rate", sim.sample_rate)?;
        d.set_item("time_s", arr1(py, sim.time_s))?;
        d.set_item("sun_rpm", arr1(py, sim.sun_rpm))?;
        d.set_item("sun_revolutions", arr1(py, sim.sun_revolutions))?;
        d.set_item("acceleration", arr1(py, sim.acceleration))?;
        d.set_item("acceleration_clean", arr1(py, sim.acceleration_clean))?;
        d.set_item("ring_mesh_force", rows2(py, &sim.ring_mesh_force, n))?;
        d.set_item("extra_sensors", rows2(py, &sim.extra_sensors, n))?;
        d.set_item("extra_sensor_angles_rad", extra_angles)?;
        match &sim.coordinates {
            Some(c) => d.set_item("coordinates", rows2(py, c, n))?,
            None => d.set_item("coordinates", py.None())?,
        }
        d.set_item("coordinate_names", sim.coordinate_names.clone())?;
        d.set_item("impacts_s", arr1(py, sim.impacts_s))?;
        d.set_item("step_s", sim.step_s)?;
        d.set_item("highest_natural_hz", sim.highest_natural_hz)?;
        d.set_item(
            "static_sun_mesh_deflection_m",
            sim.static_sun_mesh_deflection_m,
        )?;
        d.set_item(
            "separation",
            serde_json::to_string(&sim.separation)
                .map_err(|e| PyRuntimeError::new_err(e.to_string()))?,
        )?;
        d.set_item(
            "bearing_contact",
            serde_json::to_string(&sim.bearing_contact)
                .map_err(|e| PyRuntimeError::new_err(e.to_string()))?,
        )?;
        d.set_item(
            "settings",
            serde_json::to_string(&settings).map_err(|e| PyRuntimeError::new_err(e.to_string()))?,
        )?;
        // As `summary.json` of `epicycle simulate`, without the files' own entries.
        let p = self.provenance();
        let document = serde_json::json!({
            "epicycle_version": env!("CARGO_PKG_VERSION"),
            "gearbox": p.gearbox,
            "source": p.source,
            "model": p.model,
            "settings": settings,
            "mesh_variation": self.a().mesh_variation,
            "sun_ring_phase": self.a().mesh_variation.phasing.sun_ring(g),
            "damping_ratio": g.damping_ratio,
            "samples": n,
            "integration_step_s": sim.step_s,
            "highest_natural_hz": sim.highest_natural_hz,
            "static_sun_mesh_deflection_m": sim.static_sun_mesh_deflection_m,
            "sensor": settings.sensor_path(g),
            "bearing_impacts": impacts,
            "rms_m_per_s2": rms,
            "separation": sim.separation,
            "bearing_contact": sim.bearing_contact,
        })
        .to_string();
        d.set_item("document", document)?;
        Ok(d)
    }
}

/// `transmission_error=`: of every mesh, a length (the peak at the mesh frequency) or a
/// list of them (the peaks at mesh harmonics 1, 2, ...), each with units or a bare number
/// in m; or a dict of each kind of mesh's (`{"sun_planet": ..., "ring_planet": ...}`, a
/// kind left out has none); `None`: none.
fn transmission_error_arg(
    v: Option<&Bound<'_, PyAny>>,
    errors: &mut Vec<FieldError>,
) -> Option<TransmissionError> {
    let Some(v) = given(v) else {
        return Some(TransmissionError::default());
    };
    if let Ok(d) = v.cast::<PyDict>() {
        let mut te = TransmissionError::default();
        let mut ok = true;
        if d.is_empty() {
            errors.push(FieldError::new(
                "transmission_error",
                "{}",
                "an empty dict: give sun_planet, ring_planet or both",
            ));
            return None;
        }
        for (k, x) in d.iter() {
            let key: String = k.extract().unwrap_or_else(|_| k.to_string());
            let name = format!("transmission_error.{key}");
            if key == "planets" {
                match planet_errors(&x, &name, errors) {
                    Some(p) => te.planets = p,
                    None => ok = false,
                }
                continue;
            }
            let peaks = te_peaks(&x, &name, errors);
            match (key.as_str(), peaks) {
                ("sun_planet", Some(p)) => te.sun_planet = p,
                ("ring_planet", Some(p)) => te.ring_planet = p,
                ("sun_planet" | "ring_planet", None) => ok = false,
                // (The known kinds are still checked, so that every error shows at once.)
                _ => errors.push(FieldError::new(
                    name,
                    key,
                    "unknown kind of mesh; expected sun_planet, ring_planet or planets",
                )),
            }
        }
        return ok.then_some(te);
    }
    te_peaks(v, "transmission_error", errors).map(|p| TransmissionError::uniform(&p))
}

/// `planets=` of a transmission error: a list of dicts `{"planet": N, "sun_planet": ...,
/// "ring_planet": ...}` (a mesh left out keeps its kind's peaks).
fn planet_errors(
    v: &Bound<'_, PyAny>,
    name: &str,
    errors: &mut Vec<FieldError>,
) -> Option<Vec<epicycle_core::response::PlanetTransmissionError>> {
    if !(v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>()) {
        errors.push(FieldError::new(
            name,
            v.to_string(),
            "must be a list of dicts: [{\"planet\": 2, \"sun_planet\": \"3 um\"}]",
        ));
        return None;
    }
    let items: Vec<Bound<'_, PyAny>> = v
        .try_iter()
        .map(|it| it.filter_map(Result::ok).collect())
        .unwrap_or_default();
    let mut out = Vec::new();
    let mut ok = true;
    for (j, it) in items.iter().enumerate() {
        let at = format!("{name}[{}]", j + 1);
        let Ok(d) = it.cast::<PyDict>() else {
            errors.push(FieldError::new(
                at,
                it.to_string(),
                "must be a dict: {\"planet\": 2, \"sun_planet\": \"3 um\"}",
            ));
            ok = false;
            continue;
        };
        let mut p = epicycle_core::response::PlanetTransmissionError::default();
        let before = errors.len();
        for (k, x) in d.iter() {
            let key: String = k.extract().unwrap_or_else(|_| k.to_string());
            let field = format!("{at}.{key}");
            match key.as_str() {
                "planet" => match x.extract::<i64>() {
                    Ok(i) if i >= 1 && !x.is_instance_of::<PyBool>() => p.planet = i as usize,
                    _ => {
                        errors.push(FieldError::new(
                            field,
                            x.to_string(),
                            "must be a whole number from 1 (the planet, as the faults name it)",
                        ));
                        ok = false;
                    }
                },
                "sun_planet" => match te_peaks(&x, &field, errors) {
                    Some(v) => p.sun_planet = Some(v),
                    None => ok = false,
                },
                "ring_planet" => match te_peaks(&x, &field, errors) {
                    Some(v) => p.ring_planet = Some(v),
                    None => ok = false,
                },
                _ => {
                    errors.push(FieldError::new(
                        field,
                        key,
                        "unknown key; expected planet, sun_planet or ring_planet",
                    ));
                    ok = false;
                }
            }
        }
        if p.planet == 0 && errors.len() == before {
            errors.push(FieldError::new(
                format!("{at}.planet"),
                "missing",
                "name the planet (\"planet\": 2)",
            ));
            ok = false;
        }
        out.push(p);
    }
    ok.then_some(out)
}

/// One list of a transmission error's peaks named `name`: a length or a list of lengths.
fn te_peaks(v: &Bound<'_, PyAny>, name: &str, errors: &mut Vec<FieldError>) -> Option<Vec<f64>> {
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v
            .try_iter()
            .map(|it| it.filter_map(Result::ok).collect())
            .unwrap_or_default();
        return items
            .iter()
            .enumerate()
            .map(|(i, x)| {
                let name = format!("{name}[{}]", i + 1);
                opt_quantity(Some(x), &name, units::Kind::Length, errors).map(|t| t.unwrap_or(0.0))
            })
            .collect();
    }
    opt_quantity(Some(v), name, units::Kind::Length, errors).map(|t| t.into_iter().collect())
}

/// Reads a gearbox file; `model` overrides the file's model.
#[pyfunction]
#[pyo3(signature = (path, model=None))]
fn load_file(
    py: Python<'_>,
    path: &Bound<'_, PyAny>,
    model: Option<&Bound<'_, PyAny>>,
) -> PyResult<GearboxCore> {
    let mut errors = Vec::new();
    let file = if path.is_none() || is_bool(path) {
        None
    } else {
        path.extract::<std::path::PathBuf>().ok()
    };
    if file.is_none() {
        errors.push(FieldError::new(
            "path",
            show(path),
            "must be a file path (a str or an os.PathLike)",
        ));
    }
    let model = model_name(model, &mut errors);
    check(py, "the arguments", errors)?;
    // As `epicycle_io::load_file`, keeping the text read.
    let file = file.expect("checked");
    let text = epicycle_io::read_file(&file).map_err(|e| load_error(py, e))?;
    GearboxCore::read(py, text, &file.display().to_string(), model.flatten())
}

/// Reads a gearbox from TOML text.
#[pyfunction]
#[pyo3(signature = (text, source=None, model=None))]
fn load_str(
    py: Python<'_>,
    text: &Bound<'_, PyAny>,
    source: Option<&Bound<'_, PyAny>>,
    model: Option<&Bound<'_, PyAny>>,
) -> PyResult<GearboxCore> {
    let mut errors = Vec::new();
    let body = match self::text(Some(text), "text", " (the TOML text)", &mut errors) {
        Some(None) => {
            errors.push(FieldError::new(
                "text",
                "None",
                "must be a string (the TOML text)",
            ));
            None
        }
        t => t.flatten(),
    };
    let source = self::text(source, "source", " (a name for messages)", &mut errors);
    let model = model_name(model, &mut errors);
    check(py, "the arguments", errors)?;
    let source = source.flatten().unwrap_or_else(|| "<string>".to_string());
    GearboxCore::read(py, body.expect("checked"), &source, model.flatten())
}

/// Builds a gearbox from the fields of a gearbox file given as a dict (values with
/// units as strings, bare numbers SI); `schema_version` defaults to the current one.
#[pyfunction]
fn from_fields(py: Python<'_>, fields: &Bound<'_, PyAny>) -> PyResult<GearboxCore> {
    let Ok(fields) = fields.cast::<PyDict>() else {
        return Err(field_error(
            py,
            "fields",
            show(fields),
            "must be a dict of the gearbox file's fields",
        ));
    };
    let mut errors = Vec::new();
    let mut table = dict_to_table(fields, "", &mut errors);
    check(py, "the gearbox", errors)?;
    table
        .entry("schema_version")
        .or_insert(toml::Value::Integer(epicycle_io::schema::SCHEMA_VERSION));
    let text = toml::to_string(&table).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    GearboxCore::read(py, text, "keyword arguments", None)
}

/// A built-in example by name.
#[pyfunction]
#[pyo3(signature = (name=None, model=None))]
fn example(
    py: Python<'_>,
    name: Option<&Bound<'_, PyAny>>,
    model: Option<&Bound<'_, PyAny>>,
) -> PyResult<GearboxCore> {
    let names: Vec<&str> = examples::EXAMPLES.iter().map(|e| e.name).collect();
    let mut errors = Vec::new();
    let name = text(
        name,
        "example",
        &format!(": one of {}", names.join(", ")),
        &mut errors,
    );
    let model = model_name(model, &mut errors);
    check(py, "the arguments", errors)?;
    let name = name.flatten().unwrap_or_else(|| "paper".to_string());
    let Some(e) = examples::find(&name) else {
        return Err(field_error(
            py,
            "example",
            format!("\"{name}\""),
            format!("unknown example; the examples are: {}", names.join(", ")),
        ));
    };
    // As `examples::load`, keeping the text.
    let source = format!("built-in example '{}'", e.name);
    GearboxCore::read(py, e.toml.to_string(), &source, model.flatten())
}

/// The built-in examples as `(name, description, toml)`.
#[pyfunction]
fn examples_list() -> Vec<(&'static str, &'static str, &'static str)> {
    examples::EXAMPLES
        .iter()
        .map(|e| (e.name, e.description, e.toml))
        .collect()
}

/// A signal and its sample rate, checked: every sample finite, the rate positive and
/// finite (all problems at once; the spectra check them too, but one at a time).
fn signal_args(
    x: &Bound<'_, PyAny>,
    sample_rate: &Bound<'_, PyAny>,
    errors: &mut Vec<FieldError>,
) -> (Option<Vec<f64>>, Option<f64>) {
    let x = array1(x, "x", errors);
    if let Some(x) = &x {
        if x.is_empty() {
            errors.push(FieldError::new("x", "[]", "must have at least one sample"));
        }
        if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            errors.push(FieldError::new(
                format!("x[{i}]"),
                v.to_string(),
                "every sample must be finite",
            ));
        } else if let Some((i, v)) = x
            .iter()
            .enumerate()
            .find(|(_, v)| v.abs() > signal::MAX_SAMPLE)
        {
            errors.push(FieldError::new(
                format!("x[{i}]"),
                show_f64(*v),
                "every sample must be at most 1e150 in magnitude (squares and sums must stay within double precision)",
            ));
        }
    }
    let fs = match real(Some(sample_rate), "sample_rate", "Hz", errors) {
        Some(Some(fs)) if fs > 0.0 && fs <= signal::MAX_SAMPLE_RATE => Some(fs),
        Some(Some(fs)) => {
            errors.push(FieldError::new(
                "sample_rate",
                format!("{} Hz", show_f64(fs)),
                "must be positive and at most 1e12 Hz",
            ));
            None
        }
        Some(None) => {
            errors.push(FieldError::new(
                "sample_rate",
                "None",
                "must be a finite number (Hz)",
            ));
            None
        }
        None => None,
    };
    (x, fs)
}

/// A spectrum's error on checked arguments: the band's rules name `band`; anything else
/// (a signal that overflowed on the way) is a numerical failure.
fn signal_error(py: Python<'_>, e: signal::SignalError) -> PyErr {
    use signal::SignalError as E;
    match e {
        E::InvalidBand { low, high, nyquist } => field_error(
            py,
            "band",
            format!("({} Hz, {} Hz)", show_f64(low), show_f64(high)),
            format!("must satisfy 0 < low < high < sample_rate / 2 = {nyquist} Hz"),
        ),
        E::EmptyBand {
            low,
            high,
            resolution,
        } => field_error(
            py,
            "band",
            format!("({} Hz, {} Hz)", show_f64(low), show_f64(high)),
            format!("must hold a frequency bin: the bin spacing is {resolution} Hz"),
        ),
        other => AnalysisError::new_err(format!("the spectrum failed: {other}")),
    }
}

/// One-sided amplitude spectrum of `x` sampled at `sample_rate` Hz.
#[pyfunction]
#[pyo3(signature = (x, sample_rate, window=None))]
fn amplitude_spectrum<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    sample_rate: &Bound<'py, PyAny>,
    window: Option<&Bound<'py, PyAny>>,
) -> PyResult<SpectrumPair<'py>> {
    let mut errors = Vec::new();
    let (x, fs) = signal_args(x, sample_rate, &mut errors);
    let rule = "must be \"hann\" or \"rectangular\"";
    let w = match text(
        window,
        "window",
        ": \"hann\" or \"rectangular\"",
        &mut errors,
    ) {
        Some(None) => Some(signal::Window::Hann),
        Some(Some(w)) if w == "hann" => Some(signal::Window::Hann),
        Some(Some(w)) if w == "rectangular" => Some(signal::Window::Rectangular),
        Some(Some(other)) => {
            errors.push(FieldError::new("window", format!("\"{other}\""), rule));
            None
        }
        None => None,
    };
    check(py, "the spectrum's arguments", errors)?;
    let (x, fs, w) = (
        x.expect("checked"),
        fs.expect("checked"),
        w.expect("checked"),
    );
    let s = signal::amplitude_spectrum(&x, fs, w).map_err(|e| signal_error(py, e))?;
    Ok((arr1(py, s.freq_hz), arr1(py, s.amplitude)))
}

/// Envelope spectrum of `x` (optionally band-passed to `band` Hz first).
#[pyfunction]
#[pyo3(signature = (x, sample_rate, band=None))]
fn envelope_spectrum<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    sample_rate: &Bound<'py, PyAny>,
    band: Option<&Bound<'py, PyAny>>,
) -> PyResult<SpectrumPair<'py>> {
    let mut errors = Vec::new();
    let (x, fs) = signal_args(x, sample_rate, &mut errors);
    let band = real_pair(band, "band", "Hz", &mut errors);
    check(py, "the spectrum's arguments", errors)?;
    let (x, fs) = (x.expect("checked"), fs.expect("checked"));
    let s = signal::envelope_spectrum(&x, fs, band.expect("checked"))
        .map_err(|e| signal_error(py, e))?;
    Ok((arr1(py, s.freq_hz), arr1(py, s.amplitude)))
}

/// The native module `epicycle._epicycle`.
#[pymodule]
fn _epicycle(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("AnalysisError", py.get_type::<AnalysisError>())?;
    m.add_class::<GearboxCore>()?;
    m.add_function(wrap_pyfunction!(load_file, m)?)?;
    m.add_function(wrap_pyfunction!(load_str, m)?)?;
    m.add_function(wrap_pyfunction!(from_fields, m)?)?;
    m.add_function(wrap_pyfunction!(example, m)?)?;
    m.add_function(wrap_pyfunction!(examples_list, m)?)?;
    m.add_function(wrap_pyfunction!(amplitude_spectrum, m)?)?;
    m.add_function(wrap_pyfunction!(envelope_spectrum, m)?)?;
    m.add_function(wrap_pyfunction!(signals::welch, m)?)?;
    m.add_function(wrap_pyfunction!(signals::spectrogram, m)?)?;
    m.add_function(wrap_pyfunction!(signals::order_spectrum, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_study, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_prepare, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_part, m)?)?;
    Ok(())
}
