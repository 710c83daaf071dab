//! # epicycle-py
//!
//! The native part (`epicycle._epicycle`) of the Python package `epicycle`. It wraps
//! `epicycle-core` (the physics) and `epicycle-io` (the gearbox file, its validation and
//! units) and adds nothing of its own: every analysis is the one the command-line tool
//! runs, called the same way (`crates/epicycle-cli/src/main.rs`). Results come back as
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

use epicycle_core::frequencies::{self, campbell, FrequencyError};
use epicycle_core::gearbox::Speed;
use epicycle_core::geometry::Kinematics;
use epicycle_core::simulate::{self, Damping, SimulationSettings, SpeedProfile};
use epicycle_core::{
    modal, perturbation, signal, stability, AnalysisError as CoreAnalysisError, FieldError, Model,
    ModelKind,
};
use epicycle_io::{examples, units, LoadError, Loaded};
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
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

/// An `InputError` with every field error and the full message.
fn input_error(py: Python<'_>, message: &str, errors: &[FieldError]) -> PyErr {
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

fn load_error(py: Python<'_>, e: LoadError) -> PyErr {
    match &e {
        LoadError::Io { .. } => PyOSError::new_err(e.to_string()),
        LoadError::Syntax { message, .. } => input_error(
            py,
            &e.to_string(),
            &[FieldError::new("", "", message.clone())],
        ),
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
        loaded.gearbox.model = kind;
        loaded.gearbox.validate().map_err(|e| {
            input_error(
                py,
                &format!("{} with model {m}: {e}", loaded.source),
                &e.errors,
            )
        })?;
        loaded.warnings = loaded.gearbox.consistency();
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

fn show(v: &Bound<'_, PyAny>) -> String {
    v.repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "<unprintable>".into())
}

/// Converts a Python value to a TOML value, collecting every unconvertible field.
fn to_toml(v: &Bound<'_, PyAny>, path: &str, errors: &mut Vec<FieldError>) -> toml::Value {
    use toml::Value;
    if v.is_instance_of::<PyBool>() {
        return Value::Boolean(v.extract::<bool>().unwrap_or_default());
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Value::String(s.to_string());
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
// Quantities given to the analyses: a string with units or a bare SI number.

/// Reads a quantity argument: `"1500 rpm"` or a bare number in SI units.
fn quantity(
    v: &Bound<'_, PyAny>,
    name: &str,
    kind: units::Kind,
    errors: &mut Vec<FieldError>,
) -> Option<f64> {
    let r = if let Ok(s) = v.cast::<PyString>() {
        let text = s.to_string();
        units::parse(&text)
            .and_then(|q| units::convert(&q, kind))
            .map_err(|e| (format!("\"{text}\""), e))
    } else if v.is_instance_of::<PyBool>() {
        Err((
            show(v),
            format!(
                "must be a number or a string with units ({})",
                kind.describe()
            ),
        ))
    } else {
        v.extract::<f64>().map_err(|_| {
            (
                show(v),
                format!(
                    "must be a number or a string with units ({})",
                    kind.describe()
                ),
            )
        })
    };
    match r {
        Ok(x) if x.is_finite() => Some(x),
        Ok(x) => {
            errors.push(FieldError::new(name, x.to_string(), "must be finite"));
            None
        }
        Err((value, rule)) => {
            errors.push(FieldError::new(name, value, rule));
            None
        }
    }
}

fn opt_quantity(
    v: Option<&Bound<'_, PyAny>>,
    name: &str,
    kind: units::Kind,
    errors: &mut Vec<FieldError>,
) -> Option<Option<f64>> {
    match v {
        None => Some(None),
        Some(v) if v.is_none() => Some(None),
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
    let items: Vec<Bound<'_, PyAny>> = match v.try_iter() {
        Ok(it) if !v.is_instance_of::<PyString>() => it.filter_map(Result::ok).collect(),
        _ => Vec::new(),
    };
    if items.len() != 2 {
        errors.push(FieldError::new(name, show(v), "must be a pair (low, high)"));
        return None;
    }
    let a = quantity(&items[0], &format!("{name}[0]"), kind, errors);
    let b = quantity(&items[1], &format!("{name}[1]"), kind, errors);
    let (a, b) = (a?, b?);
    if b <= a {
        errors.push(FieldError::new(
            name,
            show(v),
            "must be (low, high) with low < high",
        ));
        return None;
    }
    Some((a, b))
}

// ---------------------------------------------------------------------------------------
// Conversions of results.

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
#[pyclass(module = "epicycle._epicycle", frozen)]
pub struct GearboxCore {
    loaded: Loaded,
}

impl GearboxCore {
    fn g(&self) -> &epicycle_core::Gearbox {
        &self.loaded.gearbox
    }

    /// The sun speed (rpm) of an analysis: the argument, or the file's operating speed.
    fn sun_rpm(
        &self,
        speed: Option<&Bound<'_, PyAny>>,
        errors: &mut Vec<FieldError>,
    ) -> Option<f64> {
        match (
            opt_quantity(speed, "speed", units::Kind::Speed, errors)?,
            self.g().speed,
        ) {
            (Some(s), _) if s > 0.0 => Some(s * TO_RPM),
            (Some(s), _) => {
                errors.push(FieldError::new(
                    "speed",
                    format!("{s} rad/s"),
                    "the sun speed must be positive",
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
        self.g().model.name().to_string()
    }

    /// Number of planets.
    #[getter]
    fn planets(&self) -> usize {
        self.g().planet_count()
    }

    /// Number of degrees of freedom of the model.
    #[getter]
    fn dof(&self) -> usize {
        Model::new(self.g()).dof()
    }

    /// Coordinate names, in DOF order.
    #[getter]
    fn coordinates(&self) -> Vec<String> {
        Model::new(self.g())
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

    /// The gearbox in SI units as JSON text.
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(self.g()).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// Whether two gearboxes are the same (every SI field equal; name and model included).
    fn same_as(&self, other: &GearboxCore) -> bool {
        self.g() == other.g()
    }

    /// The same gearbox with another model.
    fn with_model(&self, py: Python<'_>, model: &str) -> PyResult<GearboxCore> {
        Ok(GearboxCore {
            loaded: with_model(py, self.loaded.clone(), Some(model))?,
        })
    }

    /// Mass, mean stiffness and mesh stiffness matrices (SI, DOF order).
    fn matrices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = Model::new(self.g()).matrices();
        let d = PyDict::new(py);
        d.set_item("mass", mat(py, &m.mass))?;
        d.set_item("stiffness", mat(py, &m.stiffness))?;
        d.set_item("mesh_stiffness", mat(py, &m.mesh_stiffness))?;
        Ok(d)
    }

    /// Modal analysis (as `epicycle modes`).
    fn modes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let g = self.g().clone();
        let modes = py
            .detach(move || modal::analyse(&Model::new(&g)))
            .map_err(|e| analysis_error(py, e))?;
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
        Ok(d)
    }

    /// Resonance analysis (as `epicycle resonances`), with the response on a grid of
    /// `response_points` mesh frequencies up to `response_max_hz` (default: the file's
    /// grid points, up to 1.1 times the highest realisable resonance).
    #[pyo3(signature = (response_points=None, response_max_hz=None))]
    fn resonances<'py>(
        &self,
        py: Python<'py>,
        response_points: Option<usize>,
        response_max_hz: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut errors = Vec::new();
        if let Some(p) = response_points {
            if !(1..=1_000_000).contains(&p) {
                errors.push(FieldError::new(
                    "response_points",
                    p.to_string(),
                    "must be from 1 to 1000000",
                ));
            }
        }
        if let Some(h) = response_max_hz {
            if !(h.is_finite() && h > 0.0) {
                errors.push(FieldError::new(
                    "response_max_hz",
                    h.to_string(),
                    "must be positive and finite",
                ));
            }
        }
        check(py, "the resonance options", errors)?;
        let g = self.g().clone();
        let (r, grid) = py
            .detach(move || -> Result<_, CoreAnalysisError> {
                let model = Model::new(&g);
                let prepared = perturbation::prepare(&g, &model)?;
                let coupling = perturbation::Coupling::new(
                    &prepared,
                    &model,
                    g.damping_ratio,
                    g.perturbation.zeroth_order,
                );
                let r = perturbation::analyse_prepared(&g, &model, &prepared, &coupling);
                let grid = perturbation::response::grid(
                    &coupling,
                    &Kinematics::of(&g),
                    response_max_hz.unwrap_or(r.response_max_hz()),
                    response_points.unwrap_or(g.perturbation.grid_points),
                );
                Ok((r, grid))
            })
            .map_err(|e| analysis_error(py, e))?;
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
        Ok(d)
    }

    /// Stability map (as `epicycle stability`) on `speeds_rpm x eps`.
    fn stability<'py>(
        &self,
        py: Python<'py>,
        speeds_rpm: PyReadonlyArray1<'py, f64>,
        eps: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let speeds = speeds_rpm.as_array().to_vec();
        let epss = eps.as_array().to_vec();
        let mut errors = Vec::new();
        if speeds.is_empty() {
            errors.push(FieldError::new(
                "speeds_rpm",
                "[]",
                "give at least one sun speed",
            ));
        }
        if let Some(bad) = speeds.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
            errors.push(FieldError::new(
                "speeds_rpm",
                format!("{bad} rpm"),
                "sun speeds must be positive and finite",
            ));
        }
        if epss.is_empty() {
            errors.push(FieldError::new("eps", "[]", "give at least one eps value"));
        }
        if let Some(bad) = epss
            .iter()
            .find(|e| !(e.is_finite() && (0.0..1.0).contains(*e)))
        {
            errors.push(FieldError::new(
                "eps",
                bad.to_string(),
                "eps must lie in [0, 1)",
            ));
        }
        check(py, "the stability options", errors)?;
        let g = self.g().clone();
        let map = py
            .detach(move || stability::stability_map(&g, &speeds, &epss, &|_| {}))
            .map_err(|e| analysis_error(py, e))?;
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
        Ok(d)
    }

    /// Characteristic frequencies and the Campbell/vulnerability data (as
    /// `epicycle frequencies`).
    #[pyo3(signature = (speed=None, speed_range=None, harmonics=5, sidebands=3))]
    fn frequencies<'py>(
        &self,
        py: Python<'py>,
        speed: Option<&Bound<'py, PyAny>>,
        speed_range: Option<&Bound<'py, PyAny>>,
        harmonics: i64,
        sidebands: i64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let g = self.g();
        let mut errors = Vec::new();
        if !(1..=100).contains(&harmonics) {
            errors.push(FieldError::new(
                "harmonics",
                harmonics.to_string(),
                "must be from 1 to 100",
            ));
        }
        if !(0..=20).contains(&sidebands) {
            errors.push(FieldError::new(
                "sidebands",
                sidebands.to_string(),
                "must be from 0 to 20",
            ));
        }
        let rpm = self.sun_rpm(speed, &mut errors);
        let span = match speed_range.filter(|r| !r.is_none()) {
            Some(r) => range(r, "speed_range", units::Kind::Speed, &mut errors)
                .map(|(a, b)| (a * TO_RPM, b * TO_RPM)),
            None => match g.speed {
                Some(Speed::Range { min, max }) => Some((min * TO_RPM, max * TO_RPM)),
                Some(Speed::Constant { sun }) => Some((0.0, 2.0 * sun * TO_RPM)),
                None => rpm.map(|r| (0.0, r.max(6000.0))),
            },
        };
        check(py, "the frequency options", errors)?;
        let (rpm, span) = (rpm.expect("checked"), span.expect("checked"));
        let (harmonics, sidebands) = (harmonics as usize, sidebands as usize);
        let c = frequencies::characteristic(g, rpm, harmonics, sidebands)
            .map_err(|e| frequency_error(py, e))?;
        let gc = g.clone();
        let r = py
            .detach(move || perturbation::analyse(&gc))
            .map_err(|e| analysis_error(py, e))?;
        let targets = campbell::targets_from_resonances(&r);
        let v =
            campbell::campbell(g, &targets, span, harmonics).map_err(|e| frequency_error(py, e))?;
        let d = PyDict::new(py);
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
        faults=Vec::new(), snr_db=None, seed=None, damping=None, steps_per_sample=1,
        sensor_angle=None, keep_coordinates=false))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        speed: Option<&Bound<'py, PyAny>>,
        run_up: Option<&Bound<'py, PyAny>>,
        duration: Option<&Bound<'py, PyAny>>,
        sample_rate: Option<&Bound<'py, PyAny>>,
        torque: Option<&Bound<'py, PyAny>>,
        faults: Vec<String>,
        snr_db: Option<f64>,
        seed: Option<u64>,
        damping: Option<String>,
        steps_per_sample: usize,
        sensor_angle: Option<&Bound<'py, PyAny>>,
        keep_coordinates: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let g = self.g();
        let file = &self.loaded.simulation;
        let mut errors = Vec::new();
        let mut pick = |v: Option<&Bound<'py, PyAny>>,
                        name: &str,
                        kind,
                        from_file: Option<f64>,
                        default: f64| {
            opt_quantity(v, name, kind, &mut errors).map(|x| x.or(from_file).unwrap_or(default))
        };
        let dur = pick(duration, "duration", units::Kind::Time, file.duration, 1.0);
        let fs = pick(
            sample_rate,
            "sample_rate",
            units::Kind::Frequency,
            file.sample_rate,
            51_200.0,
        );
        let tq = pick(torque, "torque", units::Kind::Torque, file.torque, 100.0);
        let angle = pick(
            sensor_angle,
            "sensor_angle",
            units::Kind::Angle,
            file.sensor_angle,
            0.0,
        );
        let run_up = run_up.filter(|r| !r.is_none());
        let speed = speed.filter(|s| !s.is_none());
        if let (Some(r), Some(_)) = (run_up, speed) {
            errors.push(FieldError::new(
                "run_up",
                show(r),
                "give either speed or run_up, not both",
            ));
        }
        let profile = match (run_up, speed.is_none().then_some(file.run_up_rpm).flatten()) {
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
        let mut all_faults = file.faults.clone();
        for (i, f) in faults.iter().enumerate() {
            match epicycle_io::faults::parse(f) {
                Ok(x) => all_faults.push(x),
                Err(e) => errors.push(FieldError::new(
                    format!("faults[{i}]"),
                    format!("\"{f}\""),
                    e,
                )),
            }
        }
        let damping = match damping.as_deref() {
            None => {
                if file.rayleigh == Some(true) {
                    Some(Damping::Rayleigh)
                } else {
                    Some(Damping::Modal)
                }
            }
            Some("modal") => Some(Damping::Modal),
            Some("rayleigh") => Some(Damping::Rayleigh),
            Some(other) => {
                errors.push(FieldError::new(
                    "damping",
                    format!("\"{other}\""),
                    "must be \"modal\" or \"rayleigh\"",
                ));
                None
            }
        };
        check(py, "the simulation options", errors)?;
        let settings = SimulationSettings {
            duration: dur.expect("checked"),
            sample_rate: fs.expect("checked"),
            steps_per_sample,
            speed: profile.expect("checked"),
            input_torque: tq.expect("checked"),
            damping: damping.expect("checked"),
            faults: all_faults,
            snr_db: snr_db.or(file.snr_db),
            seed: seed.or(file.seed).unwrap_or(1),
            sensor_angle: angle.expect("checked"),
            sensor_width: 0.0,
            keep_coordinates,
        };
        let gc = g.clone();
        let st = settings.clone();
        let sim = py
            .detach(move || simulate::simulate(&gc, &st, &|_| {}))
            .map_err(|e| analysis_error(py, e))?;
        let n = sim.time_s.len();
        let d = PyDict::new(py);
        d.set_item("model", sim.model.clone())?;
        d.set_item("sample_rate", sim.sample_rate)?;
        d.set_item("time_s", arr1(py, sim.time_s))?;
        d.set_item("sun_rpm", arr1(py, sim.sun_rpm))?;
        d.set_item("sun_revolutions", arr1(py, sim.sun_revolutions))?;
        d.set_item("acceleration", arr1(py, sim.acceleration))?;
        d.set_item("acceleration_clean", arr1(py, sim.acceleration_clean))?;
        d.set_item("ring_mesh_force", rows2(py, &sim.ring_mesh_force, n))?;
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
            "settings",
            serde_json::to_string(&settings).map_err(|e| PyRuntimeError::new_err(e.to_string()))?,
        )?;
        Ok(d)
    }
}

/// Reads a gearbox file; `model` overrides the file's model.
#[pyfunction]
#[pyo3(signature = (path, model=None))]
fn load_file(
    py: Python<'_>,
    path: std::path::PathBuf,
    model: Option<&str>,
) -> PyResult<GearboxCore> {
    let loaded = epicycle_io::load_file(&path).map_err(|e| load_error(py, e))?;
    Ok(GearboxCore {
        loaded: with_model(py, loaded, model)?,
    })
}

/// Reads a gearbox from TOML text.
#[pyfunction]
#[pyo3(signature = (text, source="<string>", model=None))]
fn load_str(
    py: Python<'_>,
    text: &str,
    source: &str,
    model: Option<&str>,
) -> PyResult<GearboxCore> {
    let loaded = epicycle_io::load_str(text, source).map_err(|e| load_error(py, e))?;
    Ok(GearboxCore {
        loaded: with_model(py, loaded, model)?,
    })
}

/// Builds a gearbox from the fields of a gearbox file given as a dict (values with
/// units as strings, bare numbers SI); `schema_version` defaults to the current one.
#[pyfunction]
fn from_fields(py: Python<'_>, fields: &Bound<'_, PyDict>) -> PyResult<GearboxCore> {
    let mut errors = Vec::new();
    let mut table = dict_to_table(fields, "", &mut errors);
    check(py, "the gearbox", errors)?;
    table
        .entry("schema_version")
        .or_insert(toml::Value::Integer(epicycle_io::schema::SCHEMA_VERSION));
    let text = toml::to_string(&table).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let loaded =
        epicycle_io::load_str(&text, "keyword arguments").map_err(|e| load_error(py, e))?;
    Ok(GearboxCore { loaded })
}

/// A built-in example by name.
#[pyfunction]
#[pyo3(signature = (name="paper", model=None))]
fn example(py: Python<'_>, name: &str, model: Option<&str>) -> PyResult<GearboxCore> {
    let loaded = match examples::load(name) {
        Some(r) => r.map_err(|e| load_error(py, e))?,
        None => {
            let names: Vec<&str> = examples::EXAMPLES.iter().map(|e| e.name).collect();
            return Err(field_error(
                py,
                "example",
                format!("\"{name}\""),
                format!("unknown example; the examples are: {}", names.join(", ")),
            ));
        }
    };
    Ok(GearboxCore {
        loaded: with_model(py, loaded, model)?,
    })
}

/// The built-in examples as `(name, description, toml)`.
#[pyfunction]
fn examples_list() -> Vec<(&'static str, &'static str, &'static str)> {
    examples::EXAMPLES
        .iter()
        .map(|e| (e.name, e.description, e.toml))
        .collect()
}

fn signal_error(py: Python<'_>, e: signal::SignalError) -> PyErr {
    field_error(py, "signal", "", e.to_string())
}

/// One-sided amplitude spectrum of `x` sampled at `sample_rate` Hz.
#[pyfunction]
#[pyo3(signature = (x, sample_rate, window="hann"))]
fn amplitude_spectrum<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    sample_rate: f64,
    window: &str,
) -> PyResult<SpectrumPair<'py>> {
    let w = match window {
        "hann" => signal::Window::Hann,
        "rectangular" => signal::Window::Rectangular,
        other => {
            return Err(field_error(
                py,
                "window",
                format!("\"{other}\""),
                "must be \"hann\" or \"rectangular\"",
            ))
        }
    };
    let x = x.as_array().to_vec();
    let s = signal::amplitude_spectrum(&x, sample_rate, w).map_err(|e| signal_error(py, e))?;
    Ok((arr1(py, s.freq_hz), arr1(py, s.amplitude)))
}

/// Envelope spectrum of `x` (optionally band-passed to `band` Hz first).
#[pyfunction]
#[pyo3(signature = (x, sample_rate, band=None))]
fn envelope_spectrum<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    sample_rate: f64,
    band: Option<(f64, f64)>,
) -> PyResult<SpectrumPair<'py>> {
    let x = x.as_array().to_vec();
    let s = signal::envelope_spectrum(&x, sample_rate, band).map_err(|e| signal_error(py, e))?;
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
    Ok(())
}
