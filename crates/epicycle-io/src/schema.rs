//! The gearbox file (TOML), read in two stages.
//!
//! Stage 1 walks the TOML tree: known keys only, every value of the right type with a
//! unit of the right kind. Stage 2 builds the typed [`Gearbox`] and runs its rules
//! ([`Gearbox::validate`]). Each stage reports all of its errors at once, each with the
//! field's path, the value and the rule. Consistency findings (tooth counts, radii,
//! modules, assembly, plausible inertias) are warnings, not errors.
//!
//! A bare number is read in SI units (m, kg, kg m², N/m, N m/rad, rad, rad/s).

use std::path::Path;

use epicycle_core::gearbox::{
    BearingGeometry, Carrier, Gear, Gearbox, MeshStiffness, PlanetBearing, Speed, Support, Warning,
    MAX_PLANETS, MAX_TEETH, PLANETS_RULE, TEETH_RULE,
};
use epicycle_core::geometry::ToothForm;
use epicycle_core::perturbation::{PerturbationSettings, ZerothOrder};
use epicycle_core::stiffness::{Damage, DamagedGear, MeshVariation, Phasing, Waveform};
use epicycle_core::{FieldError, InvalidGearbox, ModelKind};
use thiserror::Error;
use toml::{Table, Value};

use crate::units::{self, Kind};

/// The schema version this build reads.
pub const SCHEMA_VERSION: i64 = 1;

/// A gearbox read from a file, with the consistency warnings found.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The validated gearbox.
    pub gearbox: Gearbox,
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
    let text = read_text_file(path).map_err(|source| LoadError::Io {
        path: path.display().to_string(),
        source,
    })?;
    load_str(&text, &path.display().to_string())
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
    use std::io::Read;
    // Looked at before opening: opening a FIFO blocks.
    check_file(&std::fs::metadata(path)?)?;
    let file = std::fs::File::open(path)?;
    // Looked at again on the open file, in case the path changed in between.
    check_file(&file.metadata()?)?;
    let mut bytes = Vec::new();
    // A file can grow, and some (in /proc) report no size: never read more than the limit.
    file.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(refuse(format!(
            "the file has more than {MAX_FILE_BYTES} bytes; a gearbox file is at most {MAX_FILE_BYTES} bytes (1 MiB)"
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

/// Reads a gearbox from TOML text; `source_name` names it in messages.
pub fn load_str(text: &str, source_name: &str) -> Result<Loaded, LoadError> {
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
    let invalid = |errors| LoadError::Invalid {
        source_name: source_name.to_string(),
        invalid: InvalidGearbox { errors },
    };
    let mut r = Reader::default();
    let raw = r.read(&table);
    let simulation = r.simulation(&table);
    if !r.errors.is_empty() {
        return Err(invalid(r.errors));
    }
    let Some(gearbox) = raw else {
        // Every path that reads nothing reports an error; this is a bug if it happens.
        return Err(invalid(vec![FieldError::new(
            "(file)",
            "no gearbox",
            "internal error: the file was read without errors but no gearbox was built; please report this",
        )]));
    };
    gearbox.validate().map_err(|e| invalid(e.errors))?;
    Ok(Loaded {
        warnings: gearbox.consistency(),
        gearbox,
        simulation: simulation.unwrap_or_default(),
        source: source_name.to_string(),
    })
}

#[derive(Default)]
struct Reader {
    errors: Vec<FieldError>,
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// The longest value quoted in a message, in characters; a longer one is cut there.
const MAX_SHOWN_CHARS: usize = 200;

/// A value as the file wrote it, for messages (cut after [`MAX_SHOWN_CHARS`] characters).
fn show(v: &Value) -> String {
    cut(match v {
        Value::String(s) => format!("\"{s}\""),
        other => other.to_string(),
    })
}

/// `text`, or its first [`MAX_SHOWN_CHARS`] characters and its length when longer.
fn cut(text: String) -> String {
    if text.len() <= MAX_SHOWN_CHARS {
        return text;
    }
    let n = text.chars().count();
    if n <= MAX_SHOWN_CHARS {
        return text;
    }
    let head: String = text.chars().take(MAX_SHOWN_CHARS).collect();
    format!("{head}... ({n} characters)")
}

/// A torsional stiffness as written: N m/rad, or N/m referred to the base radius.
#[derive(Clone, Copy)]
enum Torsional {
    PerRadian(f64),
    ReferredToRadius(f64),
}

impl Torsional {
    fn si(self, radius: f64) -> f64 {
        match self {
            Torsional::PerRadian(k) => k,
            Torsional::ReferredToRadius(k) => k * radius * radius,
        }
    }
}

/// An inertia as written: I (kg m²), or I / r² (kg) with r the base radius.
#[derive(Clone, Copy)]
enum Inertia {
    Absolute(f64),
    OverRadiusSquared(f64),
}

impl Inertia {
    fn si(self, radius: f64) -> f64 {
        match self {
            Inertia::Absolute(i) => i,
            Inertia::OverRadiusSquared(i) => i * radius * radius,
        }
    }
}

/// How a gear's size was given.
#[derive(Clone, Copy)]
enum Size {
    Pitch(f64),
    Base(f64),
    /// A size key was present but unreadable (already reported).
    Bad,
    Absent,
}

struct RawGear {
    teeth: Option<u32>,
    size: Size,
    mass: Option<f64>,
    inertia: Option<Inertia>,
    bearing: Option<f64>,
    torsional: Option<Torsional>,
}

/// The sign rule a number must obey.
#[derive(Clone, Copy, PartialEq)]
enum Sign {
    Any,
    Positive,
    NonNegative,
}

impl Reader {
    fn err(&mut self, path: impl Into<String>, value: impl Into<String>, rule: impl Into<String>) {
        self.errors.push(FieldError::new(path, value, rule));
    }

    fn keys(&mut self, path: &str, t: &Table, allowed: &[&str]) {
        for k in t.keys() {
            if !allowed.contains(&k.as_str()) {
                self.err(
                    join(path, &cut(k.clone())),
                    show(&t[k]),
                    format!("unknown key; expected one of: {}", allowed.join(", ")),
                );
            }
        }
    }

    fn table<'a>(
        &mut self,
        root: &'a Table,
        path: &str,
        key: &str,
        required: bool,
    ) -> Option<&'a Table> {
        let p = join(path, key);
        match root.get(key) {
            Some(Value::Table(t)) => Some(t),
            Some(other) => {
                self.err(p, show(other), "must be a table ([section])");
                None
            }
            None => {
                if required {
                    self.err(p, "missing", "this section is required");
                }
                None
            }
        }
    }

    /// A number of the given kind in SI, checked against `sign`, reported at `p` with the
    /// value as written.
    fn value(&mut self, p: &str, v: &Value, kind: Kind, sign: Sign) -> Option<f64> {
        let q = match v {
            Value::Integer(i) => Ok(units::Quantity {
                value: *i as f64,
                dim: units::Dim::default(),
                bare: true,
            }),
            Value::Float(f) => Ok(units::Quantity {
                value: *f,
                dim: units::Dim::default(),
                bare: true,
            }),
            Value::String(s) => units::parse(s),
            _ => Err(format!(
                "must be a number or a string with a unit: {}",
                kind.describe()
            )),
        };
        // `convert` returns only finite values.
        match q.and_then(|q| units::convert(&q, kind)) {
            Ok(x) if sign == Sign::Positive && x <= 0.0 => {
                self.err(p, show(v), "must be positive");
                None
            }
            Ok(x) if sign == Sign::NonNegative && x < 0.0 => {
                self.err(p, show(v), "must be zero or positive");
                None
            }
            Ok(x) => Some(x),
            Err(rule) => {
                self.err(p, show(v), rule);
                None
            }
        }
    }

    /// A quantity at `path.key`: `None` when absent (an error when required) or bad.
    fn quantity(
        &mut self,
        path: &str,
        t: &Table,
        key: &str,
        kind: Kind,
        sign: Sign,
        required: bool,
    ) -> Option<f64> {
        let p = join(path, key);
        match t.get(key) {
            None => {
                if required {
                    self.err(p, "missing", format!("required: {}", kind.describe()));
                }
                None
            }
            Some(v) => self.value(&p, v, kind, sign),
        }
    }

    /// A number in `[lo, hi)`, `default` when absent.
    fn ranged(
        &mut self,
        path: &str,
        t: &Table,
        key: &str,
        default: f64,
        lo: f64,
        hi: f64,
    ) -> Option<f64> {
        let Some(v) = t.get(key) else {
            return Some(default);
        };
        let p = join(path, key);
        let x = self.value(&p, v, Kind::Number, Sign::Any)?;
        if !(x >= lo && x < hi) {
            self.err(p, show(v), format!("must lie in [{lo}, {hi})"));
            return None;
        }
        Some(x)
    }

    fn integer(&mut self, path: &str, t: &Table, key: &str, required: bool) -> Option<i64> {
        let p = join(path, key);
        match t.get(key) {
            None => {
                if required {
                    self.err(p, "missing", "required: a positive integer");
                }
                None
            }
            Some(Value::Integer(i)) => Some(*i),
            Some(other) => {
                self.err(p, show(other), "must be a positive integer");
                None
            }
        }
    }

    fn string<'a>(
        &mut self,
        path: &str,
        t: &'a Table,
        key: &str,
        choices: &[&str],
    ) -> Option<Option<&'a str>> {
        match t.get(key) {
            None => Some(None),
            Some(Value::String(s)) if choices.contains(&s.as_str()) => Some(Some(s.as_str())),
            Some(v) => {
                self.err(
                    join(path, key),
                    show(v),
                    format!("expected one of: {}", choices.join(", ")),
                );
                None
            }
        }
    }

    fn teeth(&mut self, path: &str, t: &Table) -> Option<u32> {
        let z = self.integer(path, t, "teeth", true)?;
        if z <= 0 {
            self.err(
                join(path, "teeth"),
                z.to_string(),
                "must be a positive integer",
            );
            return None;
        }
        match u32::try_from(z) {
            Ok(z) if z <= MAX_TEETH => Some(z),
            _ => {
                self.err(join(path, "teeth"), z.to_string(), TEETH_RULE);
                None
            }
        }
    }

    /// Reports `a` and `b` given together; returns which one is present.
    fn either(&mut self, path: &str, t: &Table, a: &str, b: &str) -> (bool, bool) {
        let (ha, hb) = (t.contains_key(a), t.contains_key(b));
        if ha && hb {
            self.err(
                join(path, b),
                show(&t[b]),
                format!("give either {a} or {b}, not both"),
            );
        }
        (ha, hb)
    }

    fn inertia(&mut self, path: &str, t: &Table) -> Option<Inertia> {
        match self.either(path, t, "inertia", "inertia_over_r2") {
            (true, true) => None,
            (true, false) => self
                .quantity(path, t, "inertia", Kind::Inertia, Sign::Positive, true)
                .map(Inertia::Absolute),
            (false, true) => self
                .quantity(path, t, "inertia_over_r2", Kind::Mass, Sign::Positive, true)
                .map(Inertia::OverRadiusSquared),
            (false, false) => {
                self.err(
                    join(path, "inertia"),
                    "missing",
                    "required: a moment of inertia (SI: kg m^2; e.g. \"0.39 kg m^2\"), or inertia_over_r2 (I / r^2 in kg, r the base radius)",
                );
                None
            }
        }
    }

    fn torsional(&mut self, path: &str, t: &Table) -> Option<Torsional> {
        let p = join(path, "torsional_stiffness");
        let v = t.get("torsional_stiffness")?;
        if let Value::String(s) = v {
            if let Ok(q) = units::parse(s) {
                if units::has_unit_of(&q, Kind::Stiffness) {
                    return self
                        .value(&p, v, Kind::Stiffness, Sign::NonNegative)
                        .map(Torsional::ReferredToRadius);
                }
            }
        }
        match self.value(&p, v, Kind::TorsionalStiffness, Sign::NonNegative) {
            Some(k) => Some(Torsional::PerRadian(k)),
            None => {
                if let Some(e) = self.errors.last_mut() {
                    if e.rule.starts_with("wrong unit") {
                        e.rule
                            .push_str(", or N/m referred to the base radius (Lin & Parker's k_u)");
                    }
                }
                None
            }
        }
    }

    fn gear(&mut self, root: &Table, key: &str, central: bool) -> Option<RawGear> {
        let t = self.table(root, "", key, true)?;
        let mut allowed = vec![
            "teeth",
            "pitch_radius",
            "base_radius",
            "mass",
            "inertia",
            "inertia_over_r2",
        ];
        if central {
            allowed.extend(["bearing_stiffness", "torsional_stiffness"]);
        }
        self.keys(key, t, &allowed);
        let teeth = self.teeth(key, t);
        let size = match self.either(key, t, "pitch_radius", "base_radius") {
            (true, true) => Size::Bad,
            (true, false) => self
                .quantity(key, t, "pitch_radius", Kind::Length, Sign::Positive, true)
                .map_or(Size::Bad, Size::Pitch),
            (false, true) => self
                .quantity(key, t, "base_radius", Kind::Length, Sign::Positive, true)
                .map_or(Size::Bad, Size::Base),
            (false, false) => Size::Absent,
        };
        let mass = self.quantity(key, t, "mass", Kind::Mass, Sign::Positive, true);
        let inertia = self.inertia(key, t);
        let (bearing, torsional) = if central {
            (
                self.quantity(
                    key,
                    t,
                    "bearing_stiffness",
                    Kind::Stiffness,
                    Sign::NonNegative,
                    false,
                ),
                self.torsional(key, t),
            )
        } else {
            (None, None)
        };
        Some(RawGear {
            teeth,
            size,
            mass,
            inertia,
            bearing,
            torsional,
        })
    }

    fn mesh(&mut self, t: &Table, key: &str) -> Option<MeshStiffness> {
        let path = join("mesh", key);
        match t.get(key) {
            None => {
                self.err(path, "missing", "required: a stiffness (e.g. \"1e8 N/m\") or a table {body, tooth, contact} (eq. 4)");
                None
            }
            Some(Value::Table(parts)) => {
                self.keys(&path, parts, &["body", "tooth", "contact"]);
                let b = self.quantity(&path, parts, "body", Kind::Stiffness, Sign::Positive, true);
                let to =
                    self.quantity(&path, parts, "tooth", Kind::Stiffness, Sign::Positive, true);
                let c = self.quantity(
                    &path,
                    parts,
                    "contact",
                    Kind::Stiffness,
                    Sign::Positive,
                    true,
                );
                Some(MeshStiffness::series(b?, to?, c?))
            }
            Some(v) => self
                .value(&path, v, Kind::Stiffness, Sign::Positive)
                .map(MeshStiffness::direct),
        }
    }

    fn bearing_geometry(&mut self, t: &Table) -> Option<Option<BearingGeometry>> {
        let Some(b) = self.table(t, "planets", "bearing", false) else {
            return Some(None);
        };
        let p = "planets.bearing";
        self.keys(
            p,
            b,
            &[
                "rollers",
                "roller_diameter",
                "pitch_diameter",
                "contact_angle",
            ],
        );
        let rollers = self.integer(p, b, "rollers", true).and_then(|n| {
            if (3..=1000).contains(&n) {
                Some(n as u32)
            } else {
                self.err(
                    "planets.bearing.rollers",
                    n.to_string(),
                    "must be an integer from 3 to 1000",
                );
                None
            }
        });
        let d = self.quantity(p, b, "roller_diameter", Kind::Length, Sign::Positive, true);
        let pd = self.quantity(p, b, "pitch_diameter", Kind::Length, Sign::Positive, true);
        let angle = match b.get("contact_angle") {
            None => Some(0.0),
            Some(v) => match self.value(
                "planets.bearing.contact_angle",
                v,
                Kind::Angle,
                Sign::NonNegative,
            ) {
                Some(a) if a < std::f64::consts::FRAC_PI_2 => Some(a),
                Some(_) => {
                    self.err(
                        "planets.bearing.contact_angle",
                        show(v),
                        "must lie in [0, 90) deg",
                    );
                    None
                }
                None => None,
            },
        };
        if let (Some(d), Some(pd)) = (d, pd) {
            if d >= pd {
                self.err(
                    "planets.bearing.roller_diameter",
                    show(&b["roller_diameter"]),
                    "must be smaller than the pitch diameter",
                );
                return None;
            }
        }
        Some(Some(BearingGeometry {
            rollers: rollers?,
            roller_diameter: d?,
            pitch_diameter: pd?,
            contact_angle: angle?,
        }))
    }

    #[allow(clippy::type_complexity)]
    fn planets(
        &mut self,
        root: &Table,
    ) -> (
        Option<usize>,
        Option<Option<Vec<f64>>>,
        Option<PlanetBearing>,
        Option<Option<BearingGeometry>>,
    ) {
        let Some(t) = self.table(root, "", "planets", true) else {
            return (None, None, None, Some(None));
        };
        let p = "planets";
        self.keys(
            p,
            t,
            &[
                "count",
                "angles",
                "bearing_stiffness",
                "bearing_stiffness_radial",
                "bearing_stiffness_tangential",
                "bearing",
            ],
        );
        let geometry = self.bearing_geometry(t);
        let count = self.integer(p, t, "count", true).and_then(|n| {
            if n < 1 {
                self.err(
                    "planets.count",
                    n.to_string(),
                    "a planetary gearbox needs at least one planet",
                );
                None
            } else if n > MAX_PLANETS as i64 {
                self.err("planets.count", n.to_string(), PLANETS_RULE);
                None
            } else {
                usize::try_from(n).ok()
            }
        });
        let angles = match t.get("angles") {
            None => Some(None),
            Some(Value::Array(items)) => {
                let list: Vec<Option<f64>> = items
                    .iter()
                    .enumerate()
                    .map(|(i, a)| {
                        self.value(&format!("planets.angles[{i}]"), a, Kind::Angle, Sign::Any)
                    })
                    .collect();
                let mut ok = true;
                if let Some(n) = count {
                    if items.len() != n {
                        self.err(
                            "planets.angles",
                            format!("{} angles", items.len()),
                            format!("must list one angle per planet ({n})"),
                        );
                        ok = false;
                    }
                }
                list.into_iter()
                    .collect::<Option<Vec<f64>>>()
                    .filter(|_| ok)
                    .map(Some)
            }
            Some(other) => {
                self.err(
                    "planets.angles",
                    show(other),
                    "must be a list of angles, e.g. [\"0 deg\", \"120 deg\", \"240 deg\"]",
                );
                None
            }
        };
        let has = |k: &str| t.contains_key(k);
        let (h_both, h_rad, h_tan) = (
            has("bearing_stiffness"),
            has("bearing_stiffness_radial"),
            has("bearing_stiffness_tangential"),
        );
        let bearing = if h_both && (h_rad || h_tan) {
            self.err(
                "planets.bearing_stiffness",
                show(&t["bearing_stiffness"]),
                "give either bearing_stiffness or the radial and tangential pair, not both",
            );
            None
        } else if h_both {
            self.quantity(
                p,
                t,
                "bearing_stiffness",
                Kind::Stiffness,
                Sign::Positive,
                true,
            )
            .map(|k| PlanetBearing {
                radial: k,
                tangential: k,
            })
        } else if !h_rad && !h_tan {
            self.err("planets.bearing_stiffness", "missing", "required: a stiffness (e.g. \"1e9 N/m\"), or bearing_stiffness_radial and bearing_stiffness_tangential");
            None
        } else if h_rad != h_tan {
            let missing = if h_rad {
                "bearing_stiffness_tangential"
            } else {
                "bearing_stiffness_radial"
            };
            self.err(
                format!("planets.{missing}"),
                "missing",
                "the radial and tangential bearing stiffnesses go together",
            );
            None
        } else {
            let radial = self.quantity(
                p,
                t,
                "bearing_stiffness_radial",
                Kind::Stiffness,
                Sign::Positive,
                true,
            );
            let tangential = self.quantity(
                p,
                t,
                "bearing_stiffness_tangential",
                Kind::Stiffness,
                Sign::Positive,
                true,
            );
            radial
                .zip(tangential)
                .map(|(radial, tangential)| PlanetBearing { radial, tangential })
        };
        (count, angles, bearing, geometry)
    }

    fn speed(&mut self, root: &Table) -> Option<Option<Speed>> {
        let Some(t) = self.table(root, "", "operating", false) else {
            return Some(None);
        };
        self.keys("operating", t, &["speed", "speed_range"]);
        match (t.get("speed"), t.get("speed_range")) {
            (Some(_), Some(v)) => {
                self.err(
                    "operating.speed_range",
                    show(v),
                    "give either speed or speed_range, not both",
                );
                None
            }
            (Some(_), None) => self
                .quantity("operating", t, "speed", Kind::Speed, Sign::Positive, true)
                .map(|sun| Some(Speed::Constant { sun })),
            (None, Some(Value::Array(items))) if items.len() == 2 => {
                let lo = self.value(
                    "operating.speed_range[0]",
                    &items[0],
                    Kind::Speed,
                    Sign::NonNegative,
                );
                let hi = self.value(
                    "operating.speed_range[1]",
                    &items[1],
                    Kind::Speed,
                    Sign::Positive,
                );
                let (min, max) = (lo?, hi?);
                if max <= min {
                    self.err(
                        "operating.speed_range",
                        show(&t["speed_range"]),
                        "must be [low, high] with low < high",
                    );
                    return None;
                }
                Some(Some(Speed::Range { min, max }))
            }
            (None, Some(v)) => {
                self.err(
                    "operating.speed_range",
                    show(v),
                    "must be [low, high], e.g. [\"500 rpm\", \"3000 rpm\"]",
                );
                None
            }
            (None, None) => Some(None),
        }
    }

    fn mesh_variation(&mut self, root: &Table, planets: Option<usize>) -> Option<MeshVariation> {
        let Some(t) = self.table(root, "", "mesh_variation", false) else {
            return Some(MeshVariation::default());
        };
        let p = "mesh_variation";
        self.keys(
            p,
            t,
            &[
                "waveform",
                "eps",
                "harmonics",
                "phasing",
                "sun_ring_phase",
                "fourier",
                "addendum",
                "dedendum",
                "damage",
            ],
        );
        let d = MeshVariation::default();
        // Every key is read before anything is combined, so one bad value hides no other.
        let waveform_name = self.string(p, t, "waveform", &["rectangular", "cosine", "fourier"]);
        let fourier = match t.get("fourier") {
            None => None,
            Some(Value::Array(items)) => {
                let mut out = Some(Vec::new());
                for (i, it) in items.iter().enumerate() {
                    match it {
                        Value::Array(pair) if pair.len() == 2 => {
                            let a = self.value(
                                &format!("{p}.fourier[{i}][0]"),
                                &pair[0],
                                Kind::Number,
                                Sign::Any,
                            );
                            let b = self.value(
                                &format!("{p}.fourier[{i}][1]"),
                                &pair[1],
                                Kind::Number,
                                Sign::Any,
                            );
                            match (a, b, out.as_mut()) {
                                (Some(a), Some(b), Some(v)) => v.push((a, b)),
                                _ => out = None,
                            }
                        }
                        other => {
                            self.err(format!("{p}.fourier[{i}]"), show(other), "must be a pair [a_h, b_h] (cos and sin coefficients of harmonic h)");
                            out = None;
                        }
                    }
                }
                out
            }
            Some(other) => {
                self.err(
                    format!("{p}.fourier"),
                    show(other),
                    "must be a list of [a_h, b_h] pairs",
                );
                None
            }
        };
        let waveform = match waveform_name {
            None => None,
            Some(name) => {
                let is_fourier = name == Some("fourier");
                if !is_fourier && t.contains_key("fourier") {
                    self.err(
                        format!("{p}.fourier"),
                        show(&t["fourier"]),
                        "only used with waveform = \"fourier\"",
                    );
                }
                match name {
                    None | Some("rectangular") => Some(Waveform::Rectangular),
                    Some("cosine") => Some(Waveform::Cosine),
                    _ => {
                        if !t.contains_key("fourier") {
                            self.err(
                                format!("{p}.fourier"),
                                "missing",
                                "required with waveform = \"fourier\": a list of [a_h, b_h] pairs",
                            );
                        }
                        fourier.map(|coefficients| Waveform::Fourier { coefficients })
                    }
                }
            }
        };
        let eps = match t.get("eps") {
            None => Some(d.amplitude),
            Some(v) => match self.value(&format!("{p}.eps"), v, Kind::Number, Sign::Any) {
                Some(x) if !(0.0..1.0).contains(&x) => {
                    self.err(format!("{p}.eps"), show(v), "must lie in [0, 1): the relative variation of the mesh stiffness, which must stay positive");
                    None
                }
                other => other,
            },
        };
        let harmonics = match t.get("harmonics") {
            None => Some(d.harmonics),
            Some(Value::Integer(h)) if (1..=200).contains(h) => Some(*h as usize),
            Some(v) => {
                self.err(
                    format!("{p}.harmonics"),
                    show(v),
                    "must be an integer from 1 to 200",
                );
                None
            }
        };
        let phasing = match self.string(p, t, "phasing", &["in-phase", "parker-lin"]) {
            None => None,
            Some(None | Some("in-phase")) => {
                if t.contains_key("sun_ring_phase") {
                    self.err(
                        format!("{p}.sun_ring_phase"),
                        show(&t["sun_ring_phase"]),
                        "only used with phasing = \"parker-lin\"",
                    );
                }
                Some(Phasing::InPhase)
            }
            Some(_) => self
                .ranged(p, t, "sun_ring_phase", 0.0, 0.0, 1.0)
                .map(|sun_ring| Phasing::ParkerLin { sun_ring }),
        };
        let coefficient = |r: &mut Reader, key: &str, default: f64| -> Option<f64> {
            let x = r.ranged(p, t, key, default, 0.0, 3.0)?;
            if x == 0.0 {
                r.err(
                    format!("{p}.{key}"),
                    show(&t[key]),
                    "must lie in (0, 3): a positive multiple of the module",
                );
                return None;
            }
            Some(x)
        };
        let addendum = coefficient(self, "addendum", 1.0);
        let dedendum = coefficient(self, "dedendum", 1.25);
        let damage = match self.table(t, p, "damage", false) {
            None => Some(None),
            Some(dt) => self.damage(dt, planets).map(Some),
        };
        Some(MeshVariation {
            waveform: waveform?,
            amplitude: eps?,
            harmonics: harmonics?,
            phasing: phasing?,
            tooth: ToothForm {
                addendum: addendum?,
                dedendum: dedendum?,
            },
            damage: damage?,
        })
    }

    fn damage(&mut self, dt: &Table, planets: Option<usize>) -> Option<Damage> {
        let dp = "mesh_variation.damage";
        self.keys(dp, dt, &["gear", "planet", "depth", "extent"]);
        let gear = match dt.get("gear") {
            Some(Value::String(s)) if s == "sun" || s == "ring" => {
                if dt.contains_key("planet") {
                    self.err(
                        format!("{dp}.planet"),
                        show(&dt["planet"]),
                        "only used with gear = \"planet\"",
                    );
                }
                Some(if s == "sun" {
                    DamagedGear::Sun
                } else {
                    DamagedGear::Ring
                })
            }
            Some(Value::String(s)) if s == "planet" => {
                let i = match dt.get("planet") {
                    None => Some(1),
                    Some(_) => self.integer(dp, dt, "planet", false),
                };
                match (i, planets) {
                    (Some(i), Some(n)) if i < 1 || usize::try_from(i).map_or(true, |i| i > n) => {
                        self.err(
                            format!("{dp}.planet"),
                            i.to_string(),
                            format!("there are {n} planets, numbered from 1"),
                        );
                        None
                    }
                    (Some(i), _) if i < 1 => {
                        self.err(
                            format!("{dp}.planet"),
                            i.to_string(),
                            "planets are numbered from 1",
                        );
                        None
                    }
                    // i >= 1; without a valid planet count (reported) any index will do.
                    (Some(i), _) => Some(DamagedGear::Planet(
                        usize::try_from(i - 1).unwrap_or(usize::MAX),
                    )),
                    (None, _) => None,
                }
            }
            Some(v) => {
                self.err(
                    format!("{dp}.gear"),
                    show(v),
                    "expected one of: sun, planet, ring",
                );
                None
            }
            None => {
                self.err(
                    format!("{dp}.gear"),
                    "missing",
                    "required: sun, planet or ring",
                );
                None
            }
        };
        let depth = match dt.get("depth") {
            None => {
                self.err(
                    format!("{dp}.depth"),
                    "missing",
                    "required: the fraction of mesh stiffness lost, in [0, 1)",
                );
                None
            }
            Some(v) => match self.value(&format!("{dp}.depth"), v, Kind::Number, Sign::Any) {
                Some(x) if (0.0..1.0).contains(&x) => Some(x),
                Some(_) => {
                    self.err(
                        format!("{dp}.depth"),
                        show(v),
                        "must lie in [0, 1): the fraction of mesh stiffness lost",
                    );
                    None
                }
                None => None,
            },
        };
        let extent = match dt.get("extent") {
            None => Some(1.0),
            Some(v) => self.value(&format!("{dp}.extent"), v, Kind::Number, Sign::Positive),
        };
        Some(Damage {
            gear: gear?,
            depth: depth?,
            extent: extent?,
        })
    }

    fn perturbation(&mut self, root: &Table) -> Option<PerturbationSettings> {
        let d = PerturbationSettings::default();
        let Some(t) = self.table(root, "", "perturbation", false) else {
            return Some(d);
        };
        let p = "perturbation";
        self.keys(p, t, &["zeroth_order", "threshold", "grid_points"]);
        let zeroth_order =
            match self.string(p, t, "zeroth_order", &["equal-energy", "equal-amplitude"]) {
                Some(Some("equal-amplitude")) => Some(ZerothOrder::EqualAmplitude),
                Some(_) => Some(ZerothOrder::EqualEnergy),
                None => None,
            };
        let threshold = match t.get("threshold") {
            None => Some(d.threshold),
            Some(v) => match self.value("perturbation.threshold", v, Kind::Number, Sign::Any) {
                Some(x) if x > 0.0 && x <= 1.0 => Some(x),
                Some(_) => {
                    self.err(
                        "perturbation.threshold",
                        show(v),
                        "must lie in (0, 1] (the paper: 0.8)",
                    );
                    None
                }
                None => None,
            },
        };
        let grid_points = match t.get("grid_points") {
            None => Some(d.grid_points),
            Some(Value::Integer(n)) if (10..=1_000_000).contains(n) => Some(*n as usize),
            Some(v) => {
                self.err(
                    "perturbation.grid_points",
                    show(v),
                    "must be an integer from 10 to 1000000 (the paper: 1200)",
                );
                None
            }
        };
        Some(PerturbationSettings {
            zeroth_order: zeroth_order?,
            threshold: threshold?,
            grid_points: grid_points?,
        })
    }

    fn simulation(&mut self, root: &Table) -> Option<SimulationDefaults> {
        let t = self.table(root, "", "simulation", false)?;
        let p = "simulation";
        self.keys(
            p,
            t,
            &[
                "duration",
                "sample_rate",
                "run_up",
                "torque",
                "faults",
                "snr_db",
                "seed",
                "damping",
                "sensor_angle",
            ],
        );
        let mut d = SimulationDefaults {
            duration: self.quantity(p, t, "duration", Kind::Time, Sign::Positive, false),
            sample_rate: self.quantity(p, t, "sample_rate", Kind::Frequency, Sign::Positive, false),
            torque: self.quantity(p, t, "torque", Kind::Torque, Sign::Any, false),
            sensor_angle: self.quantity(p, t, "sensor_angle", Kind::Angle, Sign::Any, false),
            snr_db: self.quantity(p, t, "snr_db", Kind::Number, Sign::Any, false),
            ..Default::default()
        };
        if let Some(v) = t.get("seed") {
            match v {
                Value::Integer(i) if *i >= 0 => d.seed = Some(*i as u64),
                other => self.err(
                    "simulation.seed",
                    show(other),
                    "must be a non-negative integer",
                ),
            }
        }
        if let Some(Some(name)) = self.string(p, t, "damping", &["modal", "rayleigh"]) {
            d.rayleigh = Some(name == "rayleigh");
        }
        match t.get("run_up") {
            None => {}
            Some(Value::Array(items)) if items.len() == 2 => {
                let to_rpm = 60.0 / std::f64::consts::TAU;
                let a = self.value(
                    "simulation.run_up[0]",
                    &items[0],
                    Kind::Speed,
                    Sign::NonNegative,
                );
                let b = self.value(
                    "simulation.run_up[1]",
                    &items[1],
                    Kind::Speed,
                    Sign::Positive,
                );
                if let (Some(a), Some(b)) = (a, b) {
                    let (a, b) = (a * to_rpm, b * to_rpm);
                    for (i, x) in [a, b].into_iter().enumerate() {
                        if !x.is_finite() {
                            self.err(
                                format!("simulation.run_up[{i}]"),
                                show(&items[i]),
                                "must be a finite number: in rpm it overflows the largest double, about 1.8e308",
                            );
                        }
                    }
                    if a.is_finite() && b.is_finite() {
                        d.run_up_rpm = Some((a, b));
                    }
                }
            }
            Some(v) => self.err(
                "simulation.run_up",
                show(v),
                "must be [from, to], e.g. [\"500 rpm\", \"3000 rpm\"]",
            ),
        }
        match t.get("faults") {
            None => {}
            Some(Value::Array(items)) => {
                for (i, it) in items.iter().enumerate() {
                    match it {
                        Value::String(spec) => match crate::faults::parse(spec) {
                            Ok(f) => d.faults.push(f),
                            Err(e) => self.err(format!("simulation.faults[{i}]"), show(it), e),
                        },
                        other => self.err(
                            format!("simulation.faults[{i}]"),
                            show(other),
                            "must be a fault string, e.g. \"sun-tooth:depth=0.3\"",
                        ),
                    }
                }
            }
            Some(v) => self.err(
                "simulation.faults",
                show(v),
                "must be a list of fault strings",
            ),
        }
        Some(d)
    }

    fn read(&mut self, root: &Table) -> Option<Gearbox> {
        self.keys(
            "",
            root,
            &[
                "schema_version",
                "name",
                "model",
                "pressure_angle",
                "module",
                "damping_ratio",
                "sun",
                "planet",
                "ring",
                "carrier",
                "planets",
                "mesh",
                "operating",
                "mesh_variation",
                "perturbation",
                "simulation",
            ],
        );
        match root.get("schema_version") {
            Some(Value::Integer(v)) if *v == SCHEMA_VERSION => {}
            Some(v) => self.err(
                "schema_version",
                show(v),
                format!("this epicycle reads schema_version = {SCHEMA_VERSION}"),
            ),
            None => self.err(
                "schema_version",
                "missing",
                format!("required: schema_version = {SCHEMA_VERSION}"),
            ),
        }
        let name = match root.get("name") {
            Some(Value::String(s)) => s.clone(),
            Some(v) => {
                self.err("name", show(v), "must be a string");
                String::new()
            }
            None => "unnamed gearbox".into(),
        };
        let model = match root.get("model") {
            None => Some(ModelKind::Paper),
            Some(Value::String(s)) => ModelKind::from_name(s).or_else(|| {
                let names: Vec<&str> = ModelKind::ALL.iter().map(|m| m.name()).collect();
                self.err(
                    "model",
                    show(&root["model"]),
                    format!("unknown model; expected one of: {}", names.join(", ")),
                );
                None
            }),
            Some(v) => {
                self.err("model", show(v), "must be a string naming the model");
                None
            }
        };
        let alpha = match root.get("pressure_angle") {
            None => {
                self.err(
                    "pressure_angle",
                    "missing",
                    format!("required: {}", Kind::Angle.describe()),
                );
                None
            }
            Some(v) => match self.value("pressure_angle", v, Kind::Angle, Sign::Any) {
                Some(a) if a > 0.0 && a < 45f64.to_radians() => Some(a),
                Some(a) => {
                    let hint = if matches!(v, Value::Integer(_) | Value::Float(_))
                        && a > 0.0
                        && a < 45.0
                    {
                        format!(" (a bare number is read in radians: {} rad = {:.1} deg; write \"{} deg\")", a, a.to_degrees(), a)
                    } else {
                        String::new()
                    };
                    self.err(
                        "pressure_angle",
                        show(v),
                        format!("must lie strictly between 0 deg and 45 deg{hint}"),
                    );
                    None
                }
                None => None,
            },
        };
        let module = self.quantity("", root, "module", Kind::Length, Sign::Positive, false);
        let module_given = root.contains_key("module");
        let damping_ratio = self.ranged("", root, "damping_ratio", 0.01, 0.0, 1.0);

        let sun = self.gear(root, "sun", true);
        let planet = self.gear(root, "planet", false);
        let ring = self.gear(root, "ring", true);

        let mut carrier = None;
        if let Some(t) = self.table(root, "", "carrier", true) {
            self.keys(
                "carrier",
                t,
                &[
                    "radius",
                    "mass",
                    "inertia",
                    "inertia_over_r2",
                    "bearing_stiffness",
                    "torsional_stiffness",
                ],
            );
            let radius = self.quantity("carrier", t, "radius", Kind::Length, Sign::Positive, false);
            let radius_ok = radius.is_some() || !t.contains_key("radius");
            let mass = self.quantity("carrier", t, "mass", Kind::Mass, Sign::Positive, false);
            let mass_ok = mass.is_some() || !t.contains_key("mass");
            if model == Some(ModelKind::Planar) && !t.contains_key("mass") {
                self.err(
                    "carrier.mass",
                    "missing",
                    "the planar model needs the carrier's mass",
                );
            }
            let inertia = self.inertia("carrier", t);
            let bearing = self.quantity(
                "carrier",
                t,
                "bearing_stiffness",
                Kind::Stiffness,
                Sign::NonNegative,
                false,
            );
            let torsional = self.torsional("carrier", t);
            let torsional_ok = torsional.is_some() || !t.contains_key("torsional_stiffness");
            let bearing_ok = bearing.is_some() || !t.contains_key("bearing_stiffness");
            if radius_ok && mass_ok && torsional_ok && bearing_ok {
                carrier = inertia.map(|i| (radius, mass, i, bearing, torsional));
            }
        }
        let (count, angles, planet_bearing, bearing_geometry) = self.planets(root);
        let (mut k_sp, mut k_rp) = (None, None);
        if let Some(t) = self.table(root, "", "mesh", true) {
            self.keys("mesh", t, &["sun_planet", "ring_planet"]);
            k_sp = self.mesh(t, "sun_planet");
            k_rp = self.mesh(t, "ring_planet");
        }
        let speed = self.speed(root);
        let mesh_variation = self.mesh_variation(root, count);
        let perturbation = self.perturbation(root);

        // Pitch radii: as given, from the base radius (needs the pressure angle), or from
        // the module and the teeth.
        let mut pitch = |name: &str, g: &Option<RawGear>| -> Option<f64> {
            let g = g.as_ref()?;
            match g.size {
                Size::Pitch(r) => Some(r),
                Size::Base(rb) => alpha.map(|a| rb / a.cos()),
                Size::Bad => None,
                Size::Absent => match (module, g.teeth) {
                    (Some(m), Some(z)) => Some(m * f64::from(z) / 2.0),
                    _ => {
                        if !module_given {
                            self.err(
                                join(name, "pitch_radius"),
                                "missing",
                                "required: pitch_radius, base_radius, or a top-level module",
                            );
                        }
                        None
                    }
                },
            }
        };
        let rs = pitch("sun", &sun);
        let rp = pitch("planet", &planet);
        let rr = pitch("ring", &ring);
        if !self.errors.is_empty() {
            return None;
        }
        let (alpha, sun, planet, ring) = (alpha?, sun?, planet?, ring?);
        let (rs, rp, rr) = (rs?, rp?, rr?);
        let (carrier_radius, carrier_mass, carrier_inertia, carrier_bearing, carrier_torsional) =
            carrier?;
        let rc = carrier_radius.unwrap_or(rs + rp);
        let make = |g: &RawGear, r: f64| -> Option<Gear> {
            Some(Gear {
                teeth: g.teeth?,
                pitch_radius: r,
                mass: g.mass?,
                inertia: g.inertia?.si(r * alpha.cos()),
            })
        };
        let support = |g: &RawGear, r: f64| Support {
            translational: g.bearing.unwrap_or(0.0),
            torsional: g.torsional.map(|k| k.si(r)).unwrap_or(0.0),
        };
        let n = count?;
        Some(Gearbox {
            name,
            model: model?,
            sun_support: support(&sun, rs * alpha.cos()),
            ring_support: support(&ring, rr * alpha.cos()),
            carrier_support: Support {
                translational: carrier_bearing.unwrap_or(0.0),
                torsional: carrier_torsional.map(|k| k.si(rc)).unwrap_or(0.0),
            },
            sun: make(&sun, rs)?,
            planet: make(&planet, rp)?,
            ring: make(&ring, rr)?,
            carrier: Carrier {
                radius: rc,
                mass: carrier_mass,
                inertia: carrier_inertia.si(rc),
            },
            planet_angles: angles?.unwrap_or_else(|| Gearbox::equally_spaced(n)),
            pressure_angle: alpha,
            sun_planet_mesh: k_sp?,
            ring_planet_mesh: k_rp?,
            planet_bearing: planet_bearing?,
            bearing_geometry: bearing_geometry?,
            damping_ratio: damping_ratio?,
            speed: speed?,
            mesh_variation: mesh_variation?,
            perturbation: perturbation?,
        })
    }
}
