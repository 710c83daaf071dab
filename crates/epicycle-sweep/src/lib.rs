//! # epicycle-sweep
//!
//! Parameter studies of a gearbox (`epicycle sweep STUDY.toml -o DIR`): a base gearbox
//! file, the fields to vary (grids and lists, and Monte Carlo draws from uniform, normal
//! and truncated normal distributions with a seed), and the analyses to run on every
//! variant. The results are Apache Parquet files, one row per variant:
//!
//! - `variant` (from 0), `grid_point`, `draw`;
//! - one column per varied field, named by its path (`mesh.sun_planet`), in the
//!   parameter's unit (the `unit` it names, else the unit of its values, else SI);
//! - `status` (`ok` or `failed`), `error` (the variant's message: a gearbox rule it
//!   breaks, or the analysis that failed), `warnings` (the gearbox's consistency findings);
//! - the analyses' outputs ([`analyses::columns`]), null for a failed variant;
//! - the provenance: `epicycle_version`, `study_hash` ([`Study::hash`]) and `seed`.
//!
//! The variants are numbered with the grid and list parameters in the file's order (the
//! last fastest), then the draws: variant `v` is grid point `v / samples`, draw
//! `v mod samples`. Draw `d` of every random parameter is the same at every grid point
//! (common random numbers), and depends on the seed, `d` and the parameter alone, so a
//! row does not depend on which thread, process or machine computes it.
//!
//! The rows are written `rows_per_file` at a time (`part-<first variant>.parquet`, each
//! written under a temporary name and renamed when whole), beside `_study.toml` (the study
//! text) and `_study.json` (the manifest: the columns and their units); readers of the
//! folder as a dataset skip names that start with `_` or `.`. A restarted study
//! skips the files already written for the same study hash; a folder that holds another
//! study's rows is refused unless forced.

#![warn(missing_docs)]

pub mod analyses;
pub mod parquet_out;
pub mod study;
pub mod variant;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use epicycle_core::FieldError;
use rayon::prelude::*;
use thiserror::Error;

pub use study::{Analyses, Base, SignalFormat, Study};
use variant::Cell;

/// Why a study could not run.
#[derive(Debug, Error)]
pub enum SweepError {
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The path is no study file: a folder, a device, over the size limit, not UTF-8.
    #[error("{path}: {message}")]
    NotAStudy {
        /// The path.
        path: String,
        /// Why.
        message: String,
    },
    /// The study file is not valid TOML.
    #[error("{source_name} is not valid TOML: {message}")]
    Syntax {
        /// The file.
        source_name: String,
        /// The parser's message.
        message: String,
    },
    /// The study file breaks its rules.
    #[error("{source_name}: {} error{} in the study:{}", errors.len(), if errors.len() == 1 { "" } else { "s" }, errors.iter().map(|e| format!("\n  - {e}")).collect::<String>())]
    Invalid {
        /// The file.
        source_name: String,
        /// Every error found.
        errors: Vec<FieldError>,
    },
    /// The output folder holds the rows of another study.
    #[error("{dir} holds the rows of another study (hash {found}; this study is {expected}): give another output folder, or --force to replace them")]
    OtherStudy {
        /// The folder.
        dir: String,
        /// The hash found there.
        found: String,
        /// This study's hash.
        expected: String,
    },
}

/// One variant's row.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Variant number (from 0).
    pub variant: u64,
    /// Grid point (`variant / samples`).
    pub grid_point: u64,
    /// Monte Carlo draw (`variant mod samples`).
    pub draw: u64,
    /// The parameters' values, SI, in the study's order.
    pub cells: Vec<Cell>,
    /// The outputs in the order of [`analyses::columns`], or the variant's error.
    pub outputs: Result<Vec<analyses::Out>, String>,
    /// The gearbox's consistency warnings.
    pub warnings: Vec<String>,
}

/// Computes the row of variant `v`; a signal (a dataset study) is written into the
/// study folder `dir` (not written when `None`). A panic in an analysis (a bug) is caught
/// and becomes the variant's error, so that it does not stop the study.
pub fn row(study: &Study, v: u64, dir: Option<&Path>) -> Row {
    let cells = variant::cells(&study.parameters, study.seed, study.samples, v);
    let (outputs, warnings) = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        outputs(study, v, &cells, dir)
    }))
    .unwrap_or_else(|payload| {
        let what = epicycle_core::error::panic_message(payload.as_ref())
            .unwrap_or_else(|| "no message".into());
        (
            Err(format!(
                "internal error: the analysis panicked ({what}); please report this with the study file"
            )),
            Vec::new(),
        )
    });
    Row {
        variant: v,
        grid_point: v / study.samples,
        draw: v % study.samples,
        cells,
        outputs,
        warnings,
    }
}

/// The outputs (or the error) and the consistency warnings of variant `v` with values
/// `cells`: the base gearbox's tree with the fields set, loaded, analysed.
fn outputs(
    study: &Study,
    v: u64,
    cells: &[Cell],
    dir: Option<&Path>,
) -> (Result<Vec<analyses::Out>, String>, Vec<String>) {
    let mut table = study.base_table.clone();
    for (p, c) in study.parameters.iter().zip(cells) {
        if let Err(rule) = variant::set(&mut table, &p.steps, c) {
            return (Err(format!("{}: {rule}", p.field)), Vec::new());
        }
    }
    let loaded = match epicycle_io::load_table_in(
        &table,
        &format!("variant {v}"),
        study.base_dir.as_deref(),
    ) {
        Ok(l) => l,
        Err(e) => return (Err(variant_error(&e)), Vec::new()),
    };
    let specs: Vec<String> = table
        .get("simulation")
        .and_then(|s| s.get("faults"))
        .and_then(toml::Value::as_array)
        .map(|a| {
            a.iter()
                .filter_map(|f| f.as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default();
    let context = analyses::Context {
        dir,
        variant: v,
        noise_seed: variant::noise_seed(study.seed, v),
        study_seed: study.seed,
        specs: &specs,
    };
    let warnings = loaded
        .warnings
        .iter()
        .map(|w| format!("{}: {}", w.path, w.message))
        .collect();
    (analyses::run(&loaded, &study.analyses, context), warnings)
}

/// Writes the file `path` whole or not at all: `write` fills a hidden temporary file
/// beside it (`.NAME.tmp`, which readers of the folder skip), renamed to `path` when it
/// has finished. The error names the file.
pub(crate) fn write_whole<T>(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> Result<T, String>,
) -> Result<T, String> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    let file =
        std::fs::File::create(&tmp).map_err(|e| format!("cannot create {}: {e}", tmp.display()))?;
    let mut w = std::io::BufWriter::new(file);
    let value = write(&mut w)?;
    std::io::Write::flush(&mut w).map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
    drop(w);
    std::fs::rename(&tmp, path)
        .map_err(|e| format!("cannot move {} to {}: {e}", tmp.display(), path.display()))?;
    Ok(value)
}

/// Whether a file name is a part of a study (`part-<n>.parquet`), or a part's temporary
/// file (`.part-<n>.parquet.tmp`) when `temporary`.
fn is_part(name: &str, temporary: bool) -> bool {
    if temporary {
        name.starts_with(".part-") && name.ends_with(".parquet.tmp")
    } else {
        name.starts_with("part-") && name.ends_with(".parquet")
    }
}

/// A variant's load error, with every field error on one line.
fn variant_error(e: &epicycle_io::LoadError) -> String {
    let fields = e.field_errors();
    if fields.is_empty() {
        e.to_string()
    } else {
        fields
            .iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join("; ")
    }
}

/// The rows of variants `range`, computed in parallel (in variant order); signals are
/// written into `dir` when given.
pub fn rows(
    study: &Study,
    range: std::ops::Range<u64>,
    dir: Option<&Path>,
    done: &(dyn Fn(u64) + Sync),
) -> Vec<Row> {
    range
        .into_par_iter()
        .map(|v| {
            let r = row(study, v, dir);
            done(1);
            r
        })
        .collect()
}

/// The variant ranges of the study's files, in order.
pub fn parts(study: &Study) -> Vec<std::ops::Range<u64>> {
    let n = study.variants();
    let step = study.rows_per_file as u64;
    (0..n.div_ceil(step))
        .map(|k| k * step..((k + 1) * step).min(n))
        .collect()
}

/// The file of the part that starts at variant `first`.
pub fn part_path(dir: &Path, first: u64) -> PathBuf {
    dir.join(format!("part-{first:010}.parquet"))
}

/// The study file's copy in the output folder (a leading `_`, so that Parquet readers
/// of the folder, such as `pyarrow.dataset` and `pandas.read_parquet`, skip it).
pub const STUDY_COPY: &str = "_study.toml";
/// The manifest in the output folder.
pub const MANIFEST: &str = "_study.json";
/// The folder of a dataset's signal files (a leading `_`, so that reading the study
/// folder as a Parquet dataset skips it).
pub const SIGNALS: &str = "_signals";

/// What a run did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Summary {
    /// Variants of the study.
    pub variants: u64,
    /// Rows computed and written by this run.
    pub computed: u64,
    /// Rows found already written (a restarted study).
    pub skipped: u64,
    /// Rows of this run whose variant failed.
    pub failed: u64,
    /// The Parquet files of the study.
    pub files: usize,
}

/// Prepares the output folder: creates it, refuses (or with `force` clears) another
/// study's rows, writes [`STUDY_COPY`] and [`MANIFEST`], and removes temporary files left by
/// an interrupted run.
///
/// # Errors
/// [`SweepError::OtherStudy`], or the file system's error.
pub fn prepare_dir(study: &Study, dir: &Path, force: bool) -> Result<(), SweepError> {
    let io = |p: &Path, e: std::io::Error| SweepError::Io {
        path: p.display().to_string(),
        message: e.to_string(),
    };
    if dir.exists() && !dir.is_dir() {
        return Err(SweepError::Io {
            path: dir.display().to_string(),
            message: "exists and is not a folder; give a folder for the study's files".into(),
        });
    }
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let hash = study.hash();
    let manifest = dir.join(MANIFEST);
    if manifest.exists() {
        let found = std::fs::read_to_string(&manifest)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| v["study_hash"].as_str().map(str::to_string))
            .unwrap_or_else(|| "unreadable".into());
        if found != hash {
            if !force {
                return Err(SweepError::OtherStudy {
                    dir: dir.display().to_string(),
                    found,
                    expected: hash,
                });
            }
            for entry in std::fs::read_dir(dir).map_err(|e| io(dir, e))?.flatten() {
                let name = entry.file_name().to_string_lossy().into_owned();
                if is_part(&name, false) || is_part(&name, true) {
                    std::fs::remove_file(entry.path()).map_err(|e| io(&entry.path(), e))?;
                }
            }
        }
    }
    if !manifest.exists() {
        // Parts without a manifest (a manifest deleted by hand): another study's rows
        // would be read with this one's, so they are refused (or with `force` removed).
        let foreign = std::fs::read_dir(dir)
            .map_err(|e| io(dir, e))?
            .flatten()
            .filter(|e| is_part(&e.file_name().to_string_lossy(), false))
            .filter(|e| parquet_out::footer(&e.path()).is_none_or(|(h, _)| h != hash))
            .map(|e| e.path())
            .collect::<Vec<_>>();
        if let Some(first) = foreign.first() {
            if !force {
                return Err(SweepError::OtherStudy {
                    dir: dir.display().to_string(),
                    found: parquet_out::footer(first)
                        .map_or_else(|| "unreadable".into(), |(h, _)| h),
                    expected: hash,
                });
            }
            for p in &foreign {
                std::fs::remove_file(p).map_err(|e| io(p, e))?;
            }
        }
    }
    for entry in std::fs::read_dir(dir).map_err(|e| io(dir, e))?.flatten() {
        if is_part(&entry.file_name().to_string_lossy(), true) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).map_err(|e| io(&p, e))
    };
    write(STUDY_COPY, &study.text)?;
    write(MANIFEST, &manifest_json(study))?;
    Ok(())
}

/// The manifest: the study, its hash, its size and every column with its unit.
pub fn manifest_json(study: &Study) -> String {
    let parameters: Vec<serde_json::Value> = study
        .parameters
        .iter()
        .map(|p| {
            serde_json::json!({
                "column": p.field,
                "unit": p.unit,
                "kind": match &p.kind {
                    variant::ParameterKind::Values(_) => "values",
                    variant::ParameterKind::Grid { log: true, .. } => "log grid",
                    variant::ParameterKind::Grid { .. } => "grid",
                    variant::ParameterKind::Random(variant::Distribution::Uniform { .. }) => "uniform",
                    variant::ParameterKind::Random(variant::Distribution::Normal { low, high, .. })
                        if low.is_finite() || high.is_finite() => "truncated normal",
                    variant::ParameterKind::Random(_) => "normal",
                },
            })
        })
        .collect();
    let outputs: Vec<serde_json::Value> = analyses::columns(&study.analyses)
        .iter()
        .map(|c| serde_json::json!({ "column": c.name, "description": c.description }))
        .collect();
    let v = serde_json::json!({
        "study": study.name,
        "source": study.source,
        "gearbox": study.base_name(),
        "study_hash": study.hash(),
        "epicycle_version": env!("CARGO_PKG_VERSION"),
        "seed": study.seed,
        "variants": study.variants(),
        "grid_points": study.grid_points(),
        "samples": study.samples,
        "rows_per_file": study.rows_per_file,
        "files": parts(study).len(),
        "analyses": study.analyses.names(),
        "parameters": parameters,
        "outputs": outputs,
    });
    serde_json::to_string_pretty(&v).expect("a JSON value serialises") + "\n"
}

/// Whether the part starting at `first` with `len` rows is already written for this study.
pub fn part_done(study: &Study, dir: &Path, first: u64, len: u64) -> bool {
    parquet_out::footer(&part_path(dir, first))
        .is_some_and(|(h, n)| h == study.hash() && n == len as i64)
}

/// The parts of the study not yet written in `dir` (all of them in a new folder).
pub fn pending(study: &Study, dir: &Path) -> Vec<std::ops::Range<u64>> {
    parts(study)
        .into_iter()
        .filter(|r| !part_done(study, dir, r.start, r.end - r.start))
        .collect()
}

/// Computes and writes one part (the rows of `range`): what a Dask worker runs. Returns
/// the number of failed variants.
///
/// # Errors
/// The Parquet writer's or the file system's error.
pub fn write_part(
    study: &Study,
    dir: &Path,
    range: std::ops::Range<u64>,
    done: &(dyn Fn(u64) + Sync),
) -> Result<u64, SweepError> {
    let first = range.start;
    if study.analyses.signal.is_some() {
        let signals = dir.join(SIGNALS);
        std::fs::create_dir_all(&signals).map_err(|e| SweepError::Io {
            path: signals.display().to_string(),
            message: e.to_string(),
        })?;
    }
    let rows = rows(study, range, Some(dir), done);
    let failed = rows.iter().filter(|r| r.outputs.is_err()).count() as u64;
    let path = part_path(dir, first);
    let units: serde_json::Value = study
        .parameters
        .iter()
        .map(|p| (p.field.clone(), serde_json::json!(p.unit)))
        .collect::<serde_json::Map<_, _>>()
        .into();
    parquet_out::write(
        &path,
        &study.parameters,
        &analyses::columns(&study.analyses),
        &rows,
        &study.hash(),
        study.seed,
        &[
            (parquet_out::FIRST_KEY.into(), first.to_string()),
            ("epicycle.units".into(), units.to_string()),
            ("epicycle.study".into(), study.name.clone()),
        ],
    )
    .map_err(|message| SweepError::Io {
        path: path.display().to_string(),
        message,
    })?;
    Ok(failed)
}

/// Runs the whole study into `dir`: every part not yet written, in order, each part's
/// variants in parallel. `progress(done, total)` is called as rows complete (skipped rows
/// count as done at the start).
///
/// # Errors
/// As [`prepare_dir`] and [`write_part`]. A failed variant is not an error: it is a row
/// with status `failed`.
pub fn run(
    study: &Study,
    dir: &Path,
    force: bool,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<Summary, SweepError> {
    prepare_dir(study, dir, force)?;
    let total = study.variants();
    let files = parts(study).len();
    let todo = pending(study, dir);
    let skipped = total - todo.iter().map(|r| r.end - r.start).sum::<u64>();
    let done = AtomicU64::new(skipped);
    progress(skipped, total);
    let mut failed = 0;
    for r in &todo {
        failed += write_part(study, dir, r.clone(), &|n| {
            let d = done.fetch_add(n, Ordering::Relaxed) + n;
            progress(d, total);
        })?;
    }
    Ok(Summary {
        variants: total,
        computed: total - skipped,
        skipped,
        failed,
        files,
    })
}
