//! Parameter studies (`epicycle.sweep`): the study file read and checked, the output
//! folder prepared, and one part (a Parquet file of rows) computed: what the local run
//! (one part after another) and each Dask task call. The rows are those of `epicycle sweep`: the same crate
//! (`epicycle-sweep`) computes and writes them.

use std::path::PathBuf;

use epicycle_core::FieldError;
use epicycle_sweep::{Study, SweepError};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::input_error;

/// A study error as the Python exception a user expects: `InputError` (with every
/// `(path, value, rule)`) for the study file and for a folder of another study,
/// `FileNotFoundError` or `OSError` for the file system.
fn sweep_error(py: Python<'_>, e: SweepError) -> PyErr {
    let message = e.to_string();
    match e {
        SweepError::Invalid { errors, .. } => input_error(py, &message, &errors),
        SweepError::Syntax { source_name, message: m } => {
            input_error(py, &message, &[FieldError::new(source_name, "", m)])
        }
        SweepError::OtherStudy { dir, found, .. } => input_error(
            py,
            &message,
            &[FieldError::new(
                "output",
                dir,
                format!("the folder holds the rows of another study (hash {found}); give another folder or force=True"),
            )],
        ),
        SweepError::NotAStudy { path, message: m } => {
            input_error(py, &message, &[FieldError::new("study", path, m)])
        }
        SweepError::Io { message: m, .. } if m.contains("No such file") => {
            PyFileNotFoundError::new_err(message)
        }
        SweepError::Io { .. } => PyOSError::new_err(message),
    }
}

fn load(py: Python<'_>, path: &std::path::Path) -> PyResult<Study> {
    Study::load(path).map_err(|e| sweep_error(py, e))
}

/// The study file read and checked: its name, hash, size, parts and manifest (JSON).
#[pyfunction]
pub(crate) fn sweep_study<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let s = load(py, &path)?;
    let d = PyDict::new(py);
    d.set_item("name", &s.name)?;
    d.set_item("source", &s.source)?;
    d.set_item("gearbox", s.base_name())?;
    d.set_item("study_hash", s.hash())?;
    d.set_item("variants", s.variants())?;
    d.set_item("grid_points", s.grid_points())?;
    d.set_item("samples", s.samples)?;
    d.set_item("seed", s.seed)?;
    d.set_item("rows_per_file", s.rows_per_file)?;
    d.set_item("analyses", s.analyses.names())?;
    let parts: Vec<(u64, u64)> = epicycle_sweep::parts(&s)
        .iter()
        .map(|r| (r.start, r.end))
        .collect();
    d.set_item("parts", parts)?;
    d.set_item("manifest", epicycle_sweep::manifest_json(&s))?;
    Ok(d)
}

/// Prepares the output folder (as `epicycle sweep` does) and returns the parts not yet
/// written, as `(first, end)` variant ranges.
#[pyfunction]
pub(crate) fn sweep_prepare(
    py: Python<'_>,
    path: PathBuf,
    output: PathBuf,
    force: bool,
) -> PyResult<Vec<(u64, u64)>> {
    let s = load(py, &path)?;
    epicycle_sweep::prepare_dir(&s, &output, force).map_err(|e| sweep_error(py, e))?;
    Ok(epicycle_sweep::pending(&s, &output)
        .iter()
        .map(|r| (r.start, r.end))
        .collect())
}

/// Computes and writes the part of variants `first..end` (one of the study's parts) into
/// `output`; returns the number of failed variants. What a Dask task runs.
#[pyfunction]
pub(crate) fn sweep_part(
    py: Python<'_>,
    path: PathBuf,
    output: PathBuf,
    first: u64,
    end: u64,
) -> PyResult<u64> {
    let s = load(py, &path)?;
    if !epicycle_sweep::parts(&s)
        .iter()
        .any(|r| r.start == first && r.end == end)
    {
        return Err(input_error(
            py,
            &format!(
                "variants {first}..{end} are not a part of the study (parts of {} rows)",
                s.rows_per_file
            ),
            &[FieldError::new(
                "part",
                format!("{first}..{end}"),
                "one of the study's parts (epicycle.sweep_parts)",
            )],
        ));
    }
    py.detach(|| epicycle_sweep::write_part(&s, &output, first..end, &|_| {}))
        .map_err(|e| sweep_error(py, e))
}
