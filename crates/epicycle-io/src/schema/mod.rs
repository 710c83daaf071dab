//! The gearbox file (TOML), read in two stages.
//!
//! Stage 1 walks the TOML tree: known keys only, every value of the right type with a
//! unit of the right kind. Stage 2 builds the typed [`Gearbox`] (the physical system) and
//! its [`AnalysisSettings`] (model, speed, mesh variation, perturbation), and runs their
//! rules ([`AnalysisSettings::validate`]). Each stage reports all of its errors at once, each with the
//! field's path, the value and the rule. Consistency findings (tooth counts, radii,
//! modules, assembly, plausible inertias) are warnings, not errors.
//!
//! A bare number is read in SI units (m, kg, kg m², N/m, N m/rad, rad, rad/s).

use std::path::Path;

use epicycle_core::gearbox::{Gearbox, Warning};
use epicycle_core::{AnalysisSettings, FieldError, InvalidGearbox};
use thiserror::Error;
use toml::Table;

mod gears;
mod geometry;
mod operating;
mod reader;
mod simulation;
mod variation;

use reader::{cut, Reader};

/// The schema version this build reads.
pub const SCHEMA_VERSION: i64 = 1;

/// A gearbox read from a file, with the consistency warnings found.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The validated gearbox: the physical system.
    pub gearbox: Gearbox,
    /// How the file asks for it to be studied: `[model]`, `[operating]`,
    /// `[mesh_variation]` and `[perturbation]` (command-line flags override them).
    pub settings: AnalysisSettings,
    /// Simulation settings from the file's `[simulation]` section (command-line flags
    /// override them).
    pub simulation: SimulationDefaults,
    /// Consistency findings (not errors).
    pub warnings: Vec<Warning>,
    /// Where it came from (a path, or `built-in example 'paper'`).
    pub source: String,
}

/// The `[simulation]` section: defaults for `epicycle simulate`, all in SI.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimulationDefaults {
    /// Duration, s.
    pub duration: Option<f64>,
    /// Sample rate, Hz.
    pub sample_rate: Option<f64>,
    /// Run-up of the sun speed `(from, to)`, rpm.
    pub run_up_rpm: Option<(f64, f64)>,
    /// Input torque, N m.
    pub torque: Option<f64>,
    /// Faults, in the syntax of `--fault`.
    pub faults: Vec<epicycle_core::simulate::Fault>,
    /// Signal-to-noise ratio, dB.
    pub snr_db: Option<f64>,
    /// Noise seed.
    pub seed: Option<u64>,
    /// Rayleigh instead of modal damping.
    pub rayleigh: Option<bool>,
    /// Sensor angle, rad.
    pub sensor_angle: Option<f64>,
    /// The planet-pass window.
    pub sensor_window: Option<epicycle_core::simulate::PassWindow>,
    /// Its width, rad.
    pub sensor_width: Option<f64>,
    /// The housing's modes: frequency (Hz), damping ratio and effective mass (kg), the
    /// last two `None` for their defaults ([`SimulationDefaults::housing_modes`]).
    pub housing: Vec<(f64, Option<f64>, Option<f64>)>,
    /// Further sensors' angles, rad.
    pub extra_sensor_angles: Vec<f64>,
    /// The ring's elastic modes (`housing = "ring_modes.json"`, from `epicycle fe
    /// --ring-modes`), read and checked.
    pub ring_modes: Option<std::sync::Arc<epicycle_core::simulate::housing::RingModes>>,
    /// Tooth contact loss (`contact = true`).
    pub contact: Option<bool>,
    /// With contact loss: where the back flanks meet, m.
    pub backlash: Option<f64>,
    /// Radial clearance of every planet bearing, m (`bearing_clearance = "20 um"`).
    pub bearing_clearance: Option<f64>,
    /// The meshes' unloaded transmission error, peaks at mesh harmonics 1, 2, ..., m, per
    /// kind of mesh.
    pub transmission_error: epicycle_core::response::TransmissionError,
}

impl SimulationDefaults {
    /// The contact law the file asks for (`contact = true`, with its `backlash`), or
    /// `None` for linear meshes.
    pub fn contact_law(&self) -> Option<epicycle_core::response::nonlinear::Contact> {
        (self.contact == Some(true)).then_some(epicycle_core::response::nonlinear::Contact {
            backlash: self.backlash,
        })
    }

    /// The simulation these defaults describe for gearbox `g` at sun speed `speed` (the
    /// `run_up` when the section gives one): every value the section leaves out at its
    /// documented default (1 s at 51.2 kHz, 100 N m, no faults, no noise, seed 1, modal
    /// damping, the sensor at 0 deg with its window's default width, the housing's modes).
    /// What `epicycle sweep` simulates for each variant; the command line and the Python
    /// package start from the same defaults and let their options override them.
    pub fn settings(
        &self,
        g: &epicycle_core::Gearbox,
        speed: epicycle_core::operating::Speed,
    ) -> epicycle_core::simulate::SimulationSettings {
        use epicycle_core::simulate::{Damping, SimulationSettings, SpeedProfile};
        let mut s = SimulationSettings::new(speed.representative_rpm());
        if let Some((from_rpm, to_rpm)) = self.run_up_rpm {
            s.speed = SpeedProfile::RunUp { from_rpm, to_rpm };
        }
        s.duration = self.duration.unwrap_or(s.duration);
        s.sample_rate = self.sample_rate.unwrap_or(s.sample_rate);
        s.input_torque = self.torque.unwrap_or(s.input_torque);
        s.faults = self.faults.clone();
        s.snr_db = self.snr_db;
        s.seed = self.seed.unwrap_or(s.seed);
        if self.rayleigh == Some(true) {
            s.damping = Damping::Rayleigh;
        }
        s.sensor_angle = self.sensor_angle.unwrap_or(s.sensor_angle);
        s.sensor_window = self.sensor_window.unwrap_or_default();
        s.sensor_width = self.sensor_width.unwrap_or(0.0);
        s.housing = self.housing_modes(g);
        s.ring_modes = self.ring_modes.clone();
        s.extra_sensor_angles = self.extra_sensor_angles.clone();
        s.contact = self.contact_law();
        s.bearing_clearance = self.bearing_clearance;
        s.transmission_error = self.transmission_error.clone();
        s
    }

    /// The housing's modes for gearbox `g`: a mode's damping defaults to
    /// [`epicycle_core::simulate::housing::DEFAULT_HOUSING_DAMPING`], its effective mass to
    /// the ring's.
    pub fn housing_modes(
        &self,
        g: &epicycle_core::Gearbox,
    ) -> Vec<epicycle_core::simulate::housing::HousingMode> {
        self.housing
            .iter()
            .map(|&(f, z, m)| epicycle_core::simulate::housing::HousingMode {
                frequency_hz: f,
                damping: z.unwrap_or(epicycle_core::simulate::housing::DEFAULT_HOUSING_DAMPING),
                mass: m.unwrap_or(g.ring.mass),
            })
            .collect()
    }
}

/// Why a gearbox file could not be read.
#[derive(Debug, Error)]
pub enum LoadError {
    /// The file could not be opened.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not valid TOML.
    #[error("{source_name} is not valid TOML: {message}")]
    Syntax {
        /// The file.
        source_name: String,
        /// The parser's message, with line and column.
        message: String,
    },
    /// The file breaks schema or gearbox rules.
    #[error("{source_name}: {invalid}")]
    Invalid {
        /// The file.
        source_name: String,
        /// Every error found.
        invalid: InvalidGearbox,
    },
}

impl LoadError {
    /// The field errors, when the file was readable TOML.
    pub fn field_errors(&self) -> &[FieldError] {
        match self {
            LoadError::Invalid { invalid, .. } => &invalid.errors,
            _ => &[],
        }
    }
}

/// The largest gearbox file read, in bytes (1 MiB). The built-in examples are 2 to 3 kB
/// and a file that sets every key with long comments stays under 20 kB; the limit is
/// fifty times that, and keeps the time and memory of reading and parsing small.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// Reads a gearbox file.
///
/// Only a regular file is opened: a FIFO, a directory, a socket or a device is refused
/// from its metadata, before opening (opening a FIFO would block until a writer comes).
/// Files over [`MAX_FILE_BYTES`] and text that is not UTF-8 are refused with a message.
pub fn load_file(path: &Path) -> Result<Loaded, LoadError> {
    let text = read_file(path)?;
    load_str_in(&text, &path.display().to_string(), path.parent())
}

/// Reads the text of a gearbox file, as [`load_file`] does before parsing it (the same
/// checks: a regular file, at most [`MAX_FILE_BYTES`], UTF-8). `load_str(&text,
/// &path.display().to_string())` on it is `load_file(path)`; the Python package keeps the
/// text so that a gearbox can be pickled without its file.
pub fn read_file(path: &Path) -> Result<String, LoadError> {
    read_text_file(path).map_err(|source| LoadError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// What a file that is not a regular file is, for messages.
fn file_kind(t: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_socket() {
            return "a socket";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
    }
    if t.is_dir() {
        "a directory"
    } else {
        "not a regular file"
    }
}

fn refuse(message: String) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidInput, message)
}

/// Checks that `meta` is a regular file no larger than [`MAX_FILE_BYTES`].
fn check_file(meta: &std::fs::Metadata) -> std::io::Result<()> {
    let t = meta.file_type();
    if !t.is_file() {
        return Err(refuse(format!(
            "it is {}, not a regular file; give a gearbox file (TOML)",
            file_kind(t)
        )));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(refuse(format!(
            "the file has {} bytes; a gearbox file is at most {MAX_FILE_BYTES} bytes (1 MiB)",
            meta.len()
        )));
    }
    Ok(())
}

/// Reads a regular file of at most [`MAX_FILE_BYTES`] as UTF-8 text.
fn read_text_file(path: &Path) -> std::io::Result<String> {
    read_text_file_limited(
        path,
        MAX_FILE_BYTES,
        "a gearbox file is at most 1048576 bytes (1 MiB)",
    )
}

/// [`read_text_file`] with the size limit `limit` (bytes), `what` saying why.
pub(crate) fn read_text_file_limited(
    path: &Path,
    limit: u64,
    what: &str,
) -> std::io::Result<String> {
    use std::io::Read;
    // Looked at before opening: opening a FIFO blocks.
    check_file(&std::fs::metadata(path)?)?;
    let file = std::fs::File::open(path)?;
    // Looked at again on the open file, in case the path changed in between.
    check_file(&file.metadata()?)?;
    let mut bytes = Vec::new();
    // A file can grow, and some (in /proc) report no size: never read more than the limit.
    file.take(limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(refuse(format!(
            "the file has more than {limit} bytes; {what}"
        )));
    }
    if bytes.starts_with(&[0xFF, 0xFE]) || bytes.starts_with(&[0xFE, 0xFF]) {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "the file is UTF-16 text; save it as UTF-8",
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let line = 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count();
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "the file is not UTF-8 text: byte {at} (line {line}) is 0x{:02X}; save it as UTF-8",
                bytes[at]
            ),
        )
    })
}

/// The warning for a file that asks for in-phase meshing although its teeth make the
/// planets mesh in sequence: planet `i` meshes in phase with planet 1 only when
/// `Z_s psi_i / 2 pi` and `Z_r psi_i / 2 pi` are whole (Parker & Lin 2004).
fn in_phase_contradiction(g: &Gearbox) -> Option<Warning> {
    let turns = |z: u32, psi: f64| f64::from(z) * psi / std::f64::consts::TAU;
    let off = |x: f64| (x - x.round()).abs() > 1e-6;
    g.planet_angles.iter().enumerate().skip(1).find_map(|(i, &psi)| {
        let (s, r) = (turns(g.sun.teeth, psi), turns(g.ring.teeth, psi));
        (off(s) || off(r)).then(|| Warning {
            path: "mesh_variation.phasing".into(),
            message: format!(
                "in-phase meshing contradicts the teeth: at planet {} ({:.2} deg), Z_s psi / 360 deg = {s:.3} and Z_r psi / 360 deg = {r:.3} are not both whole, so the planets mesh in sequence; phasing = \"geometry\" (the default) follows the teeth (in-phase stays an idealisation)",
                i + 1,
                psi.to_degrees()
            ),
        })
    })
}

/// Reads a gearbox from TOML text; `source_name` names it in messages. The files it
/// names (`[simulation] housing = "ring_modes.json"`) are found from the working folder.
pub fn load_str(text: &str, source_name: &str) -> Result<Loaded, LoadError> {
    load_str_in(text, source_name, None)
}

/// [`load_str`] for the text of a file in folder `base`: the files it names are found
/// from there (from the working folder when `None`).
pub fn load_str_in(
    text: &str,
    source_name: &str,
    base: Option<&Path>,
) -> Result<Loaded, LoadError> {
    let table: Table = text
        .parse()
        .map_err(|e: toml::de::Error| LoadError::Syntax {
            source_name: source_name.to_string(),
            // The parser quotes the offending line; a very long one is cut.
            message: e
                .to_string()
                .trim()
                .lines()
                .map(|l| cut(l.to_string()))
                .collect::<Vec<_>>()
                .join("\n"),
        })?;
    load_table_in(&table, source_name, base)
}

/// [`load_str_in`] for a TOML table already parsed: a gearbox file's tree, for example
/// one a parameter study has changed in some fields (`epicycle sweep`). The same two
/// stages and the same errors as for the text.
pub fn load_table_in(
    table: &Table,
    source_name: &str,
    base: Option<&Path>,
) -> Result<Loaded, LoadError> {
    let invalid = |errors| LoadError::Invalid {
        source_name: source_name.to_string(),
        invalid: InvalidGearbox { errors },
    };
    let mut r = Reader {
        base: base.map(Path::to_path_buf),
        ..Reader::default()
    };
    let raw = r.read(table);
    let simulation = r.simulation(table, raw.as_ref().map(|(g, _)| g));
    if !r.errors.is_empty() {
        return Err(invalid(r.errors));
    }
    let Some((gearbox, settings)) = raw else {
        // Every path that reads nothing reports an error; this is a bug if it happens.
        return Err(invalid(vec![FieldError::new(
            "(file)",
            "no gearbox",
            "internal error: the file was read without errors but no gearbox was built; please report this",
        )]));
    };
    settings.validate(&gearbox).map_err(|e| invalid(e.errors))?;
    let mut warnings = epicycle_core::geometry::consistency(&gearbox);
    let forced_in_phase = table
        .get("mesh_variation")
        .and_then(|t| t.get("phasing"))
        .and_then(|v| v.as_str())
        == Some("in-phase");
    if forced_in_phase {
        warnings.extend(in_phase_contradiction(&gearbox));
    }
    Ok(Loaded {
        warnings,
        gearbox,
        settings,
        simulation: simulation.unwrap_or_default(),
        source: source_name.to_string(),
    })
}
