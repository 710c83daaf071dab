//! `epicycle`: the command-line tool. Argument parsing and wiring only; the work is
//! done by `epicycle-core` and `epicycle-io`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use epicycle_core::model::equations;
use epicycle_core::simulate::{self, analysis, Damping, SimulationSettings, SpeedProfile};
use epicycle_core::{frequencies, modal, perturbation, signal, stability, Model, ModelKind};
use epicycle_io::output::{self, dynamics, frequencies as ofreq, signals, Format, Provenance};
use epicycle_io::{examples, units, LoadError, Loaded};

/// Writes to standard output; a closed pipe (`epicycle ... | head`) ends the program
/// quietly instead of panicking.
fn emit(text: &str) {
    use std::io::Write;
    let mut o = std::io::stdout().lock();
    if let Err(e) = o.write_all(text.as_bytes()).and_then(|_| o.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: cannot write to standard output: {e}");
        std::process::exit(1);
    }
}

macro_rules! out {
    ($($arg:tt)*) => { emit(&format!($($arg)*)) };
}

macro_rules! outln {
    ($($arg:tt)*) => {{ emit(&format!($($arg)*)); emit("\n"); }};
}

mod fe;
mod report;

/// Dynamics of planetary gearboxes: lumped models from Lagrange's equations, modes and
/// resonances. Without a FILE, commands use the built-in example `paper` (the paper's
/// case study, Table 1).
#[derive(Parser)]
#[command(name = "epicycle", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Natural frequencies and modes: frequency, multiplicity, class, energy shares,
    /// participation about the shaft axis.
    Modes {
        #[command(flatten)]
        input: Input,
        /// Output format.
        #[arg(long, value_enum, default_value_t = OutFormat::Table)]
        format: OutFormat,
    },
    /// Validates a gearbox file: every error at once, then the consistency warnings.
    Check {
        #[command(flatten)]
        input: Input,
    },
    /// Prints the equations of motion derived from the model's energy terms.
    Equations {
        #[command(flatten)]
        input: Input,
        /// Output format: plain text, LaTeX (an align environment) or JSON.
        #[arg(long, value_enum, default_value_t = EqFormat::Text)]
        format: EqFormat,
    },
    /// Mesh stiffness k(t) of every mesh over one carrier revolution, healthy and damaged
    /// (the paper's Fig. 6), with the contact ratios and the mesh frequency.
    Stiffness {
        #[command(flatten)]
        input: Input,
        /// Output format.
        #[arg(long, value_enum, default_value_t = DataFormat::Csv)]
        format: DataFormat,
        /// Samples per mesh period (1 to 10000).
        #[arg(long, default_value = "20", allow_hyphen_values = true)]
        samples: String,
        #[command(flatten)]
        out: OutputFile,
    },
    /// Possible and realised resonances of the time-varying mesh stiffness per component
    /// (perturbation method; the analogue of the paper's Table 3 and Fig. 5).
    Resonances {
        #[command(flatten)]
        input: Input,
        /// Output format.
        #[arg(long, value_enum, default_value_t = OutFormat::Table)]
        format: OutFormat,
        /// List every realisable candidate in the table, not only the realised ones.
        #[arg(long)]
        all: bool,
        /// Also write the first-order frequency response per component on a grid of mesh
        /// frequencies (the paper's Figs. 7 to 11) as CSV to this file.
        #[arg(long, value_name = "FILE")]
        response: Option<PathBuf>,
        /// Overwrite the --response file if it exists.
        #[arg(long)]
        force: bool,
    },
    /// Stability map: Floquet spectral radius and growth rate on a grid of sun speed and
    /// eps, with the first-order perturbation prediction on the same grid.
    Stability {
        #[command(flatten)]
        input: Input,
        /// Sun speed range, e.g. 100rpm..6000rpm.
        #[arg(long, default_value = "100rpm..6000rpm", allow_hyphen_values = true)]
        speed: String,
        /// Range of eps (relative mesh stiffness variation), e.g. 0..0.3.
        #[arg(long, default_value = "0..0.3", allow_hyphen_values = true)]
        eps: String,
        /// Grid size, speeds x eps values.
        #[arg(long, default_value = "200x200", allow_hyphen_values = true)]
        grid: String,
        /// Output format.
        #[arg(long, value_enum, default_value_t = DataFormat::Csv)]
        format: DataFormat,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        #[command(flatten)]
        out: OutputFile,
    },
    /// Characteristic frequencies (shafts, mesh and harmonics, planet pass, tooth-fault and
    /// bearing-defect frequencies, sidebands) at a sun speed, and the vulnerability table:
    /// where the excitations meet natural and realised resonance frequencies (Campbell data).
    Frequencies {
        #[command(flatten)]
        input: Input,
        /// Sun speed (default: the file's operating speed, or the middle of its range).
        #[arg(long, allow_hyphen_values = true)]
        speed: Option<String>,
        /// Speed range of the vulnerability table (default: the file's range, or 0 to twice
        /// the operating speed, or 0..6000rpm).
        #[arg(long, allow_hyphen_values = true)]
        range: Option<String>,
        /// Mesh harmonics to list (1 to 100).
        #[arg(long, default_value = "5", allow_hyphen_values = true)]
        harmonics: String,
        /// Sidebands on each side (0 to 20).
        #[arg(long, default_value = "3", allow_hyphen_values = true)]
        sidebands: String,
        /// Output format.
        #[arg(long, value_enum, default_value_t = OutFormat::Table)]
        format: OutFormat,
        /// Also write the Campbell diagram's lines (excitation frequency against speed) as
        /// CSV to this file.
        #[arg(long, value_name = "FILE")]
        campbell: Option<PathBuf>,
        /// Overwrite the --campbell file.
        #[arg(long)]
        force: bool,
    },
    /// Simulates the accelerometer signal on the ring housing, healthy or faulty; writes
    /// the time series (CSV, WAV), spectra, envelope and order spectra and a spectrogram
    /// into a folder, and lists the strongest peaks with the frequency each matches.
    Simulate {
        #[command(flatten)]
        input: Input,
        /// Duration (default: the file's [simulation] duration, or 1 s).
        #[arg(long, allow_hyphen_values = true)]
        duration: Option<String>,
        /// Output sample rate (default: the file's, or 51.2 kHz).
        #[arg(long, allow_hyphen_values = true)]
        sample_rate: Option<String>,
        /// Constant sun speed (default: the file's operating speed).
        #[arg(long, conflicts_with = "run_up", allow_hyphen_values = true)]
        speed: Option<String>,
        /// A linear run-up of the sun speed over the duration, e.g. 500rpm..3000rpm.
        #[arg(long, allow_hyphen_values = true)]
        run_up: Option<String>,
        /// Input torque on the sun (default: the file's, or 100 N m).
        #[arg(long, allow_hyphen_values = true)]
        torque: Option<String>,
        /// A fault, repeatable: sun-tooth:depth=0.3, planet-tooth:planet=2,depth=0.3,
        /// ring-tooth:depth=0.5, bearing-outer:planet=1,force=500N, bearing-inner:...,
        /// bearing-roller:...
        #[arg(long, allow_hyphen_values = true)]
        fault: Vec<String>,
        /// Measurement noise: signal-to-noise ratio in dB, from -100 to 300.
        #[arg(long, allow_hyphen_values = true)]
        snr: Option<String>,
        /// Seed of the noise and bearing slip, a whole number from 0 (default: the file's,
        /// or 1).
        #[arg(long, allow_hyphen_values = true)]
        seed: Option<String>,
        /// Damping model (default: the file's, or modal).
        #[arg(long, value_enum)]
        damping: Option<DampingArg>,
        /// Integration steps per output sample (1 to 64).
        #[arg(long, default_value = "1", allow_hyphen_values = true)]
        steps_per_sample: String,
        /// Sensor angle on the ring housing (default: the file's, or 0 deg).
        #[arg(long, allow_hyphen_values = true)]
        sensor_angle: Option<String>,
        /// Output folder (created; an existing non-empty folder needs --force).
        #[arg(long, short = 'o', default_value = "simulation")]
        output_dir: PathBuf,
        /// Overwrite files in the output folder.
        #[arg(long)]
        force: bool,
        /// Number of spectrum peaks to list.
        #[arg(long, default_value = "15", allow_hyphen_values = true)]
        peaks: String,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Finite-element modal analysis with Gmsh and CalculiX (packages `gmsh`,
    /// `calculix-ccx`), compared with the lumped models: the analogue of the paper's Tables
    /// 5 and 6. Every generated file (geometry script, mesh, deck, results) stays in the
    /// output folder.
    Fe {
        #[command(flatten)]
        input: Input,
        /// Number of modes (1 to 500).
        #[arg(long, default_value = "12", allow_hyphen_values = true)]
        modes: String,
        /// Element size away from the contacts.
        #[arg(long, default_value = "3mm", allow_hyphen_values = true)]
        size: String,
        /// Element size at the tooth contacts (default: a quarter of --size, at most half a
        /// module).
        #[arg(long, allow_hyphen_values = true)]
        contact_size: Option<String>,
        /// Element order: 1 (C3D4) or 2 (C3D10).
        #[arg(long, default_value = "2", allow_hyphen_values = true)]
        order: String,
        /// Module (default: the sun's, 2 r_s / Z_s).
        #[arg(long, allow_hyphen_values = true)]
        module: Option<String>,
        /// Face width (default: 10 modules).
        #[arg(long, allow_hyphen_values = true)]
        face_width: Option<String>,
        /// Leave out the carrier (plate and pins); the planets are then held by the meshes only.
        #[arg(long)]
        no_carrier: bool,
        /// Which tooth flanks are bonded: both (the paper) or the drive flanks only (those on
        /// the lumped model's lines of action).
        #[arg(long, value_enum, default_value_t = BondArg::Both)]
        bond: BondArg,
        /// Let the carrier turn (the paper holds it fixed).
        #[arg(long, conflicts_with = "no_carrier")]
        carrier_free: bool,
        /// Flank nodes closer than this many modules to the mating flank are bonded.
        #[arg(long, default_value = "0.05", allow_hyphen_values = true)]
        contact_tolerance: String,
        /// Output format of standard output (the folder always gets fe.json and fe.txt).
        #[arg(long, value_enum, default_value_t = OutFormat::Table)]
        format: OutFormat,
        /// Output folder (created; an existing non-empty folder needs --force).
        #[arg(long, short = 'o', default_value = "fe")]
        output_dir: PathBuf,
        /// Write into an existing non-empty output folder.
        #[arg(long)]
        force: bool,
        /// No progress messages.
        #[arg(long)]
        quiet: bool,
    },
    /// One self-contained HTML report of every analysis (gearbox, equations, modes with
    /// mode-shape pictures, energy, mesh stiffness, resonances, responses, stability map,
    /// Campbell diagram, simulated spectrum, FE comparison), each figure also as SVG and PNG.
    Report(report::ReportArgs),
    /// Writes a built-in example gearbox file (commented TOML) to standard output; without
    /// a name, lists them.
    Example {
        /// Example name (`paper`, `lin-parker-3`, `lin-parker-4`, `lin-parker-5`).
        #[arg(allow_hyphen_values = true)]
        name: Option<String>,
    },
}

#[derive(Args)]
struct Input {
    /// Gearbox file (TOML). Default: the built-in example `paper`.
    file: Option<PathBuf>,
    /// Use a built-in example instead of a file.
    #[arg(long, conflicts_with = "file", allow_hyphen_values = true)]
    example: Option<String>,
    /// Run this model instead of the one the file names (paper, paper-consistent, planar,
    /// torsional).
    #[arg(long, allow_hyphen_values = true)]
    model: Option<String>,
}

#[derive(Clone, Copy, ValueEnum)]
enum OutFormat {
    Table,
    Json,
    Csv,
}

#[derive(Clone, Copy, ValueEnum)]
enum BondArg {
    Both,
    Drive,
}

#[derive(Clone, Copy, ValueEnum)]
enum DampingArg {
    Modal,
    Rayleigh,
}

/// Parses one value with units of `kind` for flag `flag`.
fn parse_value(flag: &str, text: &str, kind: units::Kind) -> Result<f64> {
    let q = units::parse(text).map_err(|e| InputError(format!("--{flag} {text}: {e}")))?;
    let v = units::convert(&q, kind).map_err(|e| InputError(format!("--{flag} {text}: {e}")))?;
    if !v.is_finite() {
        bail!(InputError(format!("--{flag} {text}: must be finite")));
    }
    Ok(v)
}

const TO_RPM: f64 = 60.0 / std::f64::consts::TAU;

/// The error for a positive sun speed (rad/s) outside the limits every analysis takes
/// ([`epicycle_core::gearbox::MIN_SUN_RPM`] to [`epicycle_core::gearbox::MAX_SUN_RPM`]).
fn beyond_limits(flag: &str, text: &str, rad_s: f64) -> Option<InputError> {
    use epicycle_core::gearbox::{MAX_SUN_RPM, MIN_SUN_RPM};
    let rpm = rad_s * TO_RPM;
    if rpm > MAX_SUN_RPM {
        Some(InputError(format!(
            "--{flag} {text}: sun speeds must be at most {MAX_SUN_RPM:e} rpm (16.7 kHz, faster than any gearbox turns)"
        )))
    } else if rpm < MIN_SUN_RPM {
        Some(InputError(format!(
            "--{flag} {text}: sun speeds must be at least {MIN_SUN_RPM} rpm (one turn in 1000 minutes; slower, the shaft and mesh frequencies underflow)"
        )))
    } else {
        None
    }
}

/// The sun speed (rpm) a command runs at: the flag, or the file's operating speed.
fn sun_rpm(flag: Option<&str>, g: &epicycle_core::Gearbox) -> Result<f64> {
    match (flag, g.speed) {
        (Some(t), _) => {
            let v = parse_value("speed", t, units::Kind::Speed)?;
            if v <= 0.0 {
                bail!(InputError(format!(
                    "--speed {t}: the sun speed must be positive"
                )));
            }
            if let Some(e) = beyond_limits("speed", t, v) {
                bail!(e);
            }
            Ok(v * TO_RPM)
        }
        (None, Some(epicycle_core::gearbox::Speed::Constant { sun })) => Ok(sun * TO_RPM),
        (None, Some(epicycle_core::gearbox::Speed::Range { min, max })) => {
            Ok(0.5 * (min + max) * TO_RPM)
        }
        (None, None) => bail!(InputError(
            "no sun speed: give --speed (e.g. --speed 1500rpm) or [operating] speed in the file"
                .into()
        )),
    }
}

/// A whole number for `--flag` from `lo` to `hi`.
fn parse_count(flag: &str, text: &str, lo: u64, hi: u64) -> Result<u64> {
    let bad = || {
        InputError(format!(
            "--{flag} {text}: must be a whole number from {lo} to {hi}"
        ))
    };
    let v: u64 = text.trim().parse().map_err(|_| bad())?;
    if !(lo..=hi).contains(&v) {
        return Err(bad().into());
    }
    Ok(v)
}

/// A count that indexes memory (`usize`), from `lo` to `hi`.
fn parse_usize(flag: &str, text: &str, lo: usize, hi: usize) -> Result<usize> {
    // usize is 64 bits on every target this builds for; the bound keeps it exact.
    parse_count(flag, text, lo as u64, hi as u64).map(|v| v as usize)
}

/// The input errors of one command, collected so that all are reported at once.
#[derive(Default)]
struct Problems(Vec<String>);

impl Problems {
    /// The value, or `None` with its error kept.
    fn take<T>(&mut self, r: Result<T>) -> Option<T> {
        match r {
            Ok(v) => Some(v),
            Err(e) => {
                self.0.push(e.to_string());
                None
            }
        }
    }

    fn push(&mut self, p: impl Into<String>) {
        self.0.push(p.into());
    }

    /// An input error listing every problem (`N errors in the WHAT:` over a list when there
    /// are several, or `header` asks for one), or nothing to report.
    fn finish(self, what: &str, header: bool) -> Result<()> {
        match self.0.len() {
            0 => Ok(()),
            1 if !header => bail!(InputError(self.0[0].clone())),
            n => bail!(InputError(format!(
                "{n} error{} in the {what}:\n  - {}",
                if n == 1 { "" } else { "s" },
                self.0.join("\n  - ")
            ))),
        }
    }
}

/// The first folder above `path` that exists, when it is a file (nothing can be created
/// under it).
fn file_above(path: &std::path::Path) -> Option<&std::path::Path> {
    path.ancestors()
        .skip(1)
        .filter(|a| !a.as_os_str().is_empty())
        .find(|a| a.exists())
        .filter(|a| !a.is_dir())
}

/// Why `dir` cannot be the output folder of `--output-dir`: it is a file, a folder above it
/// is a file, or it is not empty and `force` is not given.
fn output_dir_problem(dir: &std::path::Path, force: bool) -> Option<String> {
    let d = dir.display();
    if dir.exists() && !dir.is_dir() {
        Some(format!(
            "--output-dir {d}: is a file, not a folder (-o names the folder to write into)"
        ))
    } else if let Some(f) = file_above(dir) {
        Some(format!(
            "--output-dir {d}: {} is a file, so the folder cannot be created",
            f.display()
        ))
    } else {
        occupied_dir(dir, force)
    }
}

/// Why `path` cannot be written as the output file of `--flag`: it is a folder, a folder
/// above it is a file, or it exists and `force` is not given.
fn output_file_problem(flag: &str, path: &std::path::Path, force: bool) -> Option<String> {
    let p = path.display();
    if path.is_dir() {
        Some(format!("--{flag} {p}: is a folder, not a file"))
    } else if let Some(f) = file_above(path) {
        Some(format!(
            "--{flag} {p}: {} is a file, so the folder cannot be created",
            f.display()
        ))
    } else if path.exists() && !force {
        Some(format!("{p} exists; use --force to overwrite it"))
    } else {
        None
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum DataFormat {
    Csv,
    Json,
}

#[derive(Args)]
struct OutputFile {
    /// Write to this file instead of standard output (folders are created as needed).
    #[arg(long, short = 'o', value_name = "FILE")]
    output: Option<PathBuf>,
    /// Overwrite the output file if it exists.
    #[arg(long)]
    force: bool,
}

impl OutputFile {
    fn write(&self, text: &str) -> Result<()> {
        write_file("output", self.output.as_deref(), self.force, text)
    }

    /// Why the output file cannot be written, checked before any work.
    fn problem(&self) -> Option<String> {
        self.output
            .as_deref()
            .and_then(|p| output_file_problem("output", p, self.force))
    }
}

/// The error for writing into `dir` when it exists and is not empty (or cannot be read)
/// and `force` is not given; `None` when writing may go ahead.
fn occupied_dir(dir: &std::path::Path, force: bool) -> Option<String> {
    let occupied = dir.exists()
        && std::fs::read_dir(dir)
            .map(|mut d| d.next().is_some())
            .unwrap_or(true);
    (occupied && !force).then(|| {
        format!(
            "{} exists and is not empty; use --force to overwrite its files",
            dir.display()
        )
    })
}

/// Writes to a file (never overwriting without `force`) or to standard output.
fn write_file(flag: &str, path: Option<&std::path::Path>, force: bool, text: &str) -> Result<()> {
    match path {
        None => {
            out!("{text}");
            Ok(())
        }
        Some(p) => {
            if let Some(problem) = output_file_problem(flag, p, force) {
                bail!(InputError(problem));
            }
            if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)
                    .with_context(|| format!("cannot create {}", dir.display()))?;
            }
            std::fs::write(p, text).with_context(|| format!("cannot write {}", p.display()))?;
            eprintln!("wrote {}", p.display());
            Ok(())
        }
    }
}

/// Parses `A..B` with units of `kind` (bare numbers SI).
fn parse_range(flag: &str, text: &str, kind: units::Kind) -> Result<(f64, f64)> {
    let bad = |why: String| InputError(format!("--{flag} {text}: {why}"));
    let (a, b) = text
        .split_once("..")
        .ok_or_else(|| bad("write a range as LOW..HIGH".into()))?;
    let conv = |s: &str| -> Result<f64, InputError> {
        let q = units::parse(s).map_err(&bad)?;
        units::convert(&q, kind).map_err(&bad)
    };
    let (lo, hi) = (conv(a)?, conv(b)?);
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return Err(bad("must be LOW..HIGH with LOW < HIGH".into()).into());
    }
    Ok((lo, hi))
}

/// A range of sun speeds, rad/s: `0 <= LOW < HIGH <= 1e6 rpm`.
fn speed_range(flag: &str, text: &str) -> Result<(f64, f64)> {
    let (lo, hi) = parse_range(flag, text, units::Kind::Speed)?;
    if lo < 0.0 {
        bail!(InputError(format!(
            "--{flag} {text}: speeds must not be negative"
        )));
    }
    if let Some(e) = beyond_limits(flag, text, hi) {
        bail!(e);
    }
    Ok((lo, hi))
}

fn parse_grid(text: &str) -> Result<(usize, usize)> {
    let bad = || {
        InputError(format!(
            "--grid {text}: write SPEEDSxEPS, e.g. 200x200, each from 2 to 2000"
        ))
    };
    let (a, b) = text.split_once('x').ok_or_else(bad)?;
    let (a, b): (usize, usize) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if !(2..=2000).contains(&a) || !(2..=2000).contains(&b) {
        return Err(bad().into());
    }
    Ok((a, b))
}

fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}

#[derive(Clone, Copy, ValueEnum)]
enum EqFormat {
    Text,
    Latex,
    Json,
}

/// An error whose message is complete for the user (exit code 2: bad input).
#[derive(Debug)]
struct InputError(String);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

fn load(input: &Input) -> Result<Loaded> {
    let loaded = match (&input.file, &input.example) {
        (Some(path), _) => epicycle_io::load_file(path),
        (None, Some(name)) => match examples::load(name) {
            Some(r) => r,
            None => {
                let names: Vec<&str> = examples::EXAMPLES.iter().map(|e| e.name).collect();
                return Err(InputError(format!(
                    "unknown example '{name}'; the examples are: {}",
                    names.join(", ")
                ))
                .into());
            }
        },
        (None, None) => Ok(examples::default_gearbox()),
    };
    let mut loaded = loaded.map_err(|e: LoadError| InputError(e.to_string()))?;
    if let Some(m) = &input.model {
        let kind = ModelKind::from_name(m).ok_or_else(|| {
            let names: Vec<&str> = ModelKind::ALL.iter().map(|m| m.name()).collect();
            InputError(format!(
                "--model: unknown model '{m}'; expected one of: {}",
                names.join(", ")
            ))
        })?;
        loaded.gearbox.model = kind;
        loaded
            .gearbox
            .validate()
            .map_err(|e| InputError(format!("{} with --model {m}: {e}", loaded.source)))?;
    }
    Ok(loaded)
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Modes { input, format } => {
            let loaded = load(&input)?;
            let model = Model::new(&loaded.gearbox);
            let modes = modal::analyse(&model).context("modal analysis failed")?;
            let p = Provenance::new(&loaded.gearbox.name, &loaded.source, &model);
            let format = match format {
                OutFormat::Table => Format::Table,
                OutFormat::Json => Format::Json,
                OutFormat::Csv => Format::Csv,
            };
            match format {
                Format::Table => out!("{}", output::modes_table(&p, &modes, &loaded.warnings)),
                Format::Json => outln!(
                    "{}",
                    serde_json::to_string_pretty(&output::modes_json(
                        &p,
                        &modes,
                        &loaded.warnings
                    ))?
                ),
                Format::Csv => out!("{}", output::modes_csv(&p, &modes)),
            }
        }
        Command::Fe {
            input,
            modes,
            size,
            contact_size,
            order,
            module,
            face_width,
            no_carrier,
            carrier_free,
            bond,
            contact_tolerance,
            format,
            output_dir,
            force,
            quiet,
        } => {
            let loaded = load(&input)?;
            let mut pr = Problems::default();
            let length = |pr: &mut Problems, flag: &str, v: Option<&String>| {
                let t = v?;
                match parse_value(flag, t, units::Kind::Length) {
                    Ok(x) if x > 0.0 => Some(x),
                    Ok(_) => {
                        pr.push(format!("--{flag} {t}: must be a positive length"));
                        None
                    }
                    Err(e) => {
                        pr.push(e.to_string());
                        None
                    }
                }
            };
            let (size_text, contact_text) = (size.clone(), contact_size.clone());
            let size = length(&mut pr, "size", Some(&size));
            let contact_size = length(&mut pr, "contact-size", contact_size.as_ref());
            let module = length(&mut pr, "module", module.as_ref());
            let face_width = length(&mut pr, "face-width", face_width.as_ref());
            let modes = pr.take(parse_usize("modes", &modes, 1, 500));
            let order = match order.trim() {
                "1" => Some(1u8),
                "2" => Some(2),
                _ => {
                    pr.push(format!("--order {order}: must be 1 (C3D4) or 2 (C3D10)"));
                    None
                }
            };
            let tolerance = pr.take(parse_value(
                "contact-tolerance",
                &contact_tolerance,
                units::Kind::Number,
            ));
            let defaults = epicycle_fe::FeSettings::default();
            let settings = epicycle_fe::FeSettings {
                modes: modes.unwrap_or(defaults.modes),
                size: size.unwrap_or(defaults.size),
                contact_size,
                order: order.unwrap_or(defaults.order),
                module,
                face_width,
                carrier: !no_carrier,
                carrier_free,
                bond: match bond {
                    BondArg::Both => epicycle_fe::Bond::Both,
                    BondArg::Drive => epicycle_fe::Bond::Drive,
                },
                contact_tolerance: tolerance.unwrap_or(defaults.contact_tolerance),
                ..Default::default()
            };
            // Lengths, modes and order were checked above, as written.
            for (f, v, r) in settings.validate() {
                if f == "contact-tolerance" && tolerance.is_some() {
                    pr.push(format!("--{f} {contact_tolerance}: {r}"));
                } else if !matches!(
                    f.as_str(),
                    "size"
                        | "contact-size"
                        | "module"
                        | "face-width"
                        | "modes"
                        | "order"
                        | "contact-tolerance"
                ) {
                    pr.push(format!("--{f} {v}: {r}"));
                }
            }
            if let Some(problem) = output_dir_problem(&output_dir, force) {
                pr.push(problem);
            }
            pr.finish("FE options", false)?;
            // The mesh the sizes would give, from the solid's volumes, before Gmsh runs.
            if let Ok(geo) = epicycle_fe::FeGeometry::of(&loaded.gearbox, &settings) {
                if let Some((f, v, r)) = epicycle_fe::pipeline::mesh_size_problem(&geo, &settings) {
                    let given = match f.as_str() {
                        "size" => size_text,
                        _ => contact_text.unwrap_or(format!("{v} (a quarter of --size)")),
                    };
                    bail!(InputError(format!("--{f} {given}: {r}")));
                }
            }
            fe::run(
                &loaded.gearbox,
                &settings,
                &output_dir,
                matches!(format, OutFormat::Json),
                quiet,
            )?;
        }
        Command::Check { input } => {
            let loaded = load(&input)?;
            let model = Model::new(&loaded.gearbox);
            outln!(
                "{}: valid gearbox '{}' ({} planets, model {}, {} DOF)",
                loaded.source,
                loaded.gearbox.name,
                loaded.gearbox.planet_count(),
                model.kind,
                model.dof()
            );
            if loaded.warnings.is_empty() {
                outln!("no consistency warnings");
            } else {
                outln!(
                    "{} consistency warning{}:",
                    loaded.warnings.len(),
                    if loaded.warnings.len() == 1 { "" } else { "s" }
                );
                for w in &loaded.warnings {
                    outln!("  - {w}");
                }
            }
        }
        Command::Equations { input, format } => {
            let loaded = load(&input)?;
            let model = Model::new(&loaded.gearbox);
            let eq = equations::derive(&model);
            match format {
                EqFormat::Json => outln!("{}", serde_json::to_string_pretty(&eq)?),
                EqFormat::Latex => {
                    outln!(
                        "% epicycle {}: equations of motion of model '{}' ({}), from {}",
                        env!("CARGO_PKG_VERSION"),
                        model.kind,
                        model.kind.description(),
                        loaded.source
                    );
                    outln!("\\begin{{align}}");
                    let n = eq.latex.len();
                    for (i, l) in eq.latex.iter().enumerate() {
                        outln!("  {l}{}", if i + 1 < n { " \\\\" } else { "" });
                    }
                    outln!("\\end{{align}}");
                }
                EqFormat::Text => out!("{}", equations_text(&eq, &model, &loaded)),
            }
        }
        Command::Stiffness {
            input,
            format,
            samples,
            out,
        } => {
            let loaded = load(&input)?;
            let mut pr = Problems::default();
            let samples = pr.take(parse_usize("samples", &samples, 1, 10_000));
            if let Some(p) = out.problem() {
                pr.push(p);
            }
            pr.finish("stiffness options", false)?;
            let samples = samples.unwrap_or(20);
            let g = &loaded.gearbox;
            let model = Model::new(g);
            let p = Provenance::new(&g.name, &loaded.source, &model);
            let rev = g.mesh_variation.revolution(g, samples);
            let text = match format {
                DataFormat::Csv => dynamics::stiffness_csv(&p, &g.mesh_variation, &rev),
                DataFormat::Json => format!(
                    "{}\n",
                    serde_json::to_string_pretty(&dynamics::stiffness_json(
                        &p,
                        &g.mesh_variation,
                        &rev
                    ))?
                ),
            };
            out.write(&text)?;
            eprintln!(
                "contact ratios: sun-planet {:.4}, ring-planet {:.4}; mesh frequency: {}",
                rev.contact_ratios.sun_planet,
                rev.contact_ratios.ring_planet,
                rev.mesh_hz
                    .map(|f| format!("{f:.3} Hz"))
                    .unwrap_or_else(|| "no operating speed given ([operating] speed)".into())
            );
        }
        Command::Resonances {
            input,
            format,
            all,
            response,
            force,
        } => {
            let loaded = load(&input)?;
            if let Some(p) = response
                .as_deref()
                .and_then(|path| output_file_problem("response", path, force))
            {
                bail!(InputError(p));
            }
            let g = &loaded.gearbox;
            let model = Model::new(g);
            let p = Provenance::new(&g.name, &loaded.source, &model);
            let grid = response
                .is_some()
                .then(perturbation::study::ResponseGrid::default);
            let (r, grid) =
                perturbation::study::resonances(g, grid).context("resonance analysis failed")?;
            match format {
                OutFormat::Table => out!(
                    "{}",
                    dynamics::resonances_table(&p, &g.mesh_variation, &r, all)
                ),
                OutFormat::Json => outln!(
                    "{}",
                    serde_json::to_string_pretty(&dynamics::resonances_json(
                        &p,
                        &g.mesh_variation,
                        &r
                    ))?
                ),
                OutFormat::Csv => out!("{}", dynamics::resonances_csv(&p, &r)),
            }
            if let (Some(path), Some(grid)) = (response, grid) {
                write_file(
                    "response",
                    Some(&path),
                    force,
                    &dynamics::response_csv(&p, &grid),
                )?;
            }
        }
        Command::Stability {
            input,
            speed,
            eps,
            grid,
            format,
            quiet,
            out,
        } => {
            let loaded = load(&input)?;
            let g = &loaded.gearbox;
            let mut pr = Problems::default();
            let range = match speed_range("speed", &speed) {
                Ok((lo, _)) if lo <= 0.0 => {
                    pr.push(format!("--speed {speed}: sun speeds must be positive"));
                    None
                }
                Ok((lo, hi)) => match beyond_limits("speed", &speed, lo) {
                    Some(e) => {
                        pr.push(e.to_string());
                        None
                    }
                    None => Some((lo, hi)),
                },
                other => pr.take(other),
            };
            let eps_range = match parse_range("eps", &eps, units::Kind::Number) {
                Ok((elo, ehi)) if elo < 0.0 || ehi >= 1.0 => {
                    pr.push(format!("--eps {eps}: eps must lie in [0, 1)"));
                    None
                }
                other => pr.take(other),
            };
            let grid = pr.take(parse_grid(&grid));
            if let Some(p) = out.problem() {
                pr.push(p);
            }
            pr.finish("stability options", false)?;
            // Every value is there: a missing one was reported above.
            let (Some((lo, hi)), Some((elo, ehi)), Some((ns, ne))) = (range, eps_range, grid)
            else {
                bail!(InputError("--speed, --eps, --grid: missing".into()));
            };
            let to_rpm = TO_RPM;
            let speeds = linspace(lo * to_rpm, hi * to_rpm, ns);
            let epss = linspace(elo, ehi, ne);
            let bar = indicatif::ProgressBar::with_draw_target(
                Some((ns * ne) as u64),
                if quiet {
                    indicatif::ProgressDrawTarget::hidden()
                } else {
                    indicatif::ProgressDrawTarget::stderr()
                },
            );
            bar.set_style(
                indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})")
                    .expect("valid template")
                    .progress_chars("=> "),
            );
            bar.set_message("Floquet map");
            let map =
                stability::stability_map(g, &speeds, &epss, &|done| bar.set_position(done as u64))
                    .context("stability analysis failed")?;
            bar.finish_and_clear();
            let model = Model::new(g);
            let p = Provenance::new(&g.name, &loaded.source, &model);
            let text = match format {
                DataFormat::Csv => dynamics::stability_csv(&p, &map),
                DataFormat::Json => format!(
                    "{}\n",
                    serde_json::to_string_pretty(&dynamics::stability_json(&p, &map))?
                ),
            };
            out.write(&text)?;
            if !quiet {
                let unstable = map
                    .growth_rate
                    .iter()
                    .flatten()
                    .filter(|&&x| x > 0.0)
                    .count();
                eprintln!("{unstable} of {} grid points unstable (Floquet); Floquet and perturbation agree at {:.1}% of the points", ns * ne, 100.0 * map.agreement());
            }
        }
        Command::Frequencies {
            input,
            speed,
            range,
            harmonics,
            sidebands,
            format,
            campbell,
            force,
        } => {
            let loaded = load(&input)?;
            let g = &loaded.gearbox;
            let mut pr = Problems::default();
            let harmonics = pr.take(parse_usize("harmonics", &harmonics, 1, 100));
            let sidebands = pr.take(parse_usize("sidebands", &sidebands, 0, 20));
            let rpm = pr.take(sun_rpm(speed.as_deref(), g));
            let to_rpm = TO_RPM;
            let span = match (&range, g.speed) {
                (Some(r), _) => pr
                    .take(speed_range("range", r))
                    .map(|(lo, hi)| (lo * to_rpm, hi * to_rpm)),
                (None, Some(epicycle_core::gearbox::Speed::Range { min, max })) => {
                    Some((min * to_rpm, max * to_rpm))
                }
                (None, Some(epicycle_core::gearbox::Speed::Constant { sun })) => {
                    Some((0.0, 2.0 * sun * to_rpm))
                }
                (None, None) => rpm.map(|r| (0.0, r.max(6000.0))),
            };
            if let Some(p) = campbell
                .as_deref()
                .and_then(|path| output_file_problem("campbell", path, force))
            {
                pr.push(p);
            }
            pr.finish("frequencies options", false)?;
            // Every value is there: a missing one was reported above.
            let (Some(harmonics), Some(sidebands), Some(rpm), Some(span)) =
                (harmonics, sidebands, rpm, span)
            else {
                bail!(InputError(
                    "--harmonics, --sidebands, --speed, --range: missing".into()
                ));
            };
            let model = Model::new(g);
            let p = Provenance::new(&g.name, &loaded.source, &model);
            let c = frequencies::characteristic(g, rpm, harmonics, sidebands)
                .map_err(|e| InputError(e.to_string()))?;
            let r = perturbation::analyse(g).context("perturbation analysis failed")?;
            let targets = frequencies::campbell::targets_from_resonances(&r);
            let v = frequencies::campbell::campbell(g, &targets, span, harmonics)
                .map_err(|e| InputError(e.to_string()))?;
            match format {
                OutFormat::Table => {
                    out!("{}", ofreq::characteristic_table(&p, &c));
                    out!("\n{}", ofreq::vulnerability_table(&p, &v));
                }
                OutFormat::Json => outln!(
                    "{}",
                    serde_json::to_string_pretty(&serde_json::json!({
                        "characteristic": ofreq::characteristic_json(&p, &c),
                        "vulnerability": ofreq::vulnerability_json(&p, &v),
                    }))?
                ),
                OutFormat::Csv => {
                    out!("{}", ofreq::characteristic_csv(&p, &c));
                    out!("{}", ofreq::vulnerability_csv(&p, &v));
                }
            }
            if let Some(path) = campbell {
                write_file(
                    "campbell",
                    Some(&path),
                    force,
                    &ofreq::campbell_lines_csv(&p, &v),
                )?;
            }
        }
        Command::Simulate {
            input,
            duration,
            sample_rate,
            speed,
            run_up,
            torque,
            fault,
            snr,
            seed,
            damping,
            steps_per_sample,
            sensor_angle,
            output_dir,
            force,
            peaks,
            quiet,
        } => {
            let loaded = load(&input)?;
            let g = &loaded.gearbox;
            let file = &loaded.simulation;
            let mut pr = Problems::default();
            // Each setting from its flag, else the file's [simulation] value, else the
            // default; `name` is what an error about it calls it.
            struct Source {
                name: String,
                parsed: bool,
            }
            let source = |flag: &str, text: &Option<String>, key: &str, in_file: bool| Source {
                name: match (text, in_file) {
                    (Some(t), _) => format!("--{flag} {t}"),
                    (None, true) => format!("simulation.{key} (the file)"),
                    (None, false) => format!("--{flag} (default)"),
                },
                parsed: true,
            };
            let pick = |pr: &mut Problems,
                        flag: &str,
                        text: &Option<String>,
                        kind: units::Kind,
                        from_file: Option<f64>,
                        default: f64,
                        src: &mut Source|
             -> f64 {
                match text {
                    Some(t) => match pr.take(parse_value(flag, t, kind)) {
                        Some(v) => v,
                        None => {
                            src.parsed = false;
                            default
                        }
                    },
                    None => from_file.unwrap_or(default),
                }
            };
            let mut duration_src =
                source("duration", &duration, "duration", file.duration.is_some());
            let duration_v = pick(
                &mut pr,
                "duration",
                &duration,
                units::Kind::Time,
                file.duration,
                1.0,
                &mut duration_src,
            );
            let mut rate_src = source(
                "sample-rate",
                &sample_rate,
                "sample_rate",
                file.sample_rate.is_some(),
            );
            let fs = pick(
                &mut pr,
                "sample-rate",
                &sample_rate,
                units::Kind::Frequency,
                file.sample_rate,
                51_200.0,
                &mut rate_src,
            );
            let mut torque_src = source("torque", &torque, "torque", file.torque.is_some());
            let torque_v = pick(
                &mut pr,
                "torque",
                &torque,
                units::Kind::Torque,
                file.torque,
                100.0,
                &mut torque_src,
            );
            let mut angle_src = source(
                "sensor-angle",
                &sensor_angle,
                "sensor_angle",
                file.sensor_angle.is_some(),
            );
            let angle = pick(
                &mut pr,
                "sensor-angle",
                &sensor_angle,
                units::Kind::Angle,
                file.sensor_angle,
                0.0,
                &mut angle_src,
            );
            let mut snr_src = source("snr", &snr, "snr_db", file.snr_db.is_some());
            let snr_v = match &snr {
                Some(t) => {
                    let v = pr.take(parse_value("snr", t, units::Kind::Number));
                    snr_src.parsed = v.is_some();
                    v
                }
                None => file.snr_db,
            };
            let seed_v = match &seed {
                Some(t) => pr.take(parse_count("seed", t, 0, u64::MAX)),
                None => file.seed,
            }
            .unwrap_or(1);
            let mut steps_src = source(
                "steps-per-sample",
                &Some(steps_per_sample.clone()),
                "",
                false,
            );
            let steps = pr
                .take(parse_usize("steps-per-sample", &steps_per_sample, 1, 64))
                .unwrap_or_else(|| {
                    steps_src.parsed = false;
                    1
                });
            let peaks = pr
                .take(parse_usize("peaks", &peaks, 0, usize::MAX))
                .unwrap_or(0);
            let damping = damping.unwrap_or(if file.rayleigh == Some(true) {
                DampingArg::Rayleigh
            } else {
                DampingArg::Modal
            });
            let file_run_up = speed.is_none().then_some(file.run_up_rpm).flatten();
            let mut speed_src = Source {
                name: match (&run_up, &speed, file_run_up, g.speed) {
                    (Some(r), _, _, _) => format!("--run-up {r}"),
                    (None, Some(t), _, _) => format!("--speed {t}"),
                    (None, None, Some(_), _) => "simulation.run_up (the file)".into(),
                    _ => "operating.speed (the file)".into(),
                },
                parsed: true,
            };
            let profile = match (&run_up, file_run_up) {
                (Some(r), _) => {
                    pr.take(speed_range("run-up", r))
                        .map(|(a, b)| SpeedProfile::RunUp {
                            // As before TO_RPM: the same rounding, so a run-up does not move.
                            from_rpm: a * 60.0 / std::f64::consts::TAU,
                            to_rpm: b * 60.0 / std::f64::consts::TAU,
                        })
                }
                (None, Some((from_rpm, to_rpm))) => Some(SpeedProfile::RunUp { from_rpm, to_rpm }),
                (None, None) => pr
                    .take(sun_rpm(speed.as_deref(), g))
                    .map(|sun_rpm| SpeedProfile::Constant { sun_rpm }),
            };
            if profile.is_none() {
                speed_src.parsed = false;
            }
            let file_faults = file.faults.len();
            let mut faults = file.faults.clone();
            for f in &fault {
                match epicycle_io::faults::parse(f) {
                    Ok(x) => faults.push(x),
                    Err(e) => pr.push(format!("--fault {e}")),
                }
            }
            let fault_name = match (file_faults, fault.len()) {
                (0, _) => "--fault".to_string(),
                (_, 0) => "simulation.faults (the file)".to_string(),
                _ => "--fault or simulation.faults (the file)".to_string(),
            };
            if let Some(problem) = output_dir_problem(&output_dir, force) {
                pr.push(problem);
            }
            let settings = SimulationSettings {
                duration: duration_v,
                sample_rate: fs,
                steps_per_sample: steps,
                // A placeholder when the speed is missing: its own error is reported, and
                // the rules about the speed are not.
                speed: profile.unwrap_or(SpeedProfile::Constant { sun_rpm: 1500.0 }),
                input_torque: torque_v,
                damping: match damping {
                    DampingArg::Modal => Damping::Modal,
                    DampingArg::Rayleigh => Damping::Rayleigh,
                },
                faults,
                snr_db: snr_v,
                seed: seed_v,
                sensor_angle: angle,
                sensor_width: 0.0,
                keep_coordinates: false,
            };
            // The rules of the core, with the settings' names turned into the flags (or
            // file keys) they came from; rules about a value that did not parse are left
            // out (its own error stands).
            match simulate::check(g, &settings) {
                Ok(()) => {}
                Err(epicycle_core::AnalysisError::Invalid(i)) => {
                    for e in i.errors {
                        let src = match e.path.as_str() {
                            "duration" => Some(&duration_src),
                            "sample_rate" => Some(&rate_src),
                            "steps_per_sample" => Some(&steps_src),
                            "speed" => Some(&speed_src),
                            "torque" => Some(&torque_src),
                            "snr" => Some(&snr_src),
                            "sensor_angle" => Some(&angle_src),
                            _ => None,
                        };
                        // The run's length and rate together (samples, steps, memory).
                        let both = e.path == "duration" && e.value.contains(" at ");
                        match (src, e.path.as_str()) {
                            (Some(s), _) if !s.parsed || (both && !rate_src.parsed) => {}
                            (Some(s), _) if both => pr.push(format!(
                                "{}, {}: {}, got {}",
                                s.name, rate_src.name, e.rule, e.value
                            )),
                            (Some(s), _) => {
                                pr.push(format!("{}: {}, got {}", s.name, e.rule, e.value))
                            }
                            (None, "fault") => {
                                pr.push(format!("{fault_name}: {}, got {}", e.rule, e.value))
                            }
                            (None, _) => pr.push(e.to_string()),
                        }
                    }
                }
                Err(other) => return Err(anyhow::Error::new(other)),
            }
            // The files' own limits: the WAV header holds a whole number of Hz (its other
            // limits are far beyond the memory limit, checked again when it is written),
            // and an order spectrum needs two angular samples.
            if rate_src.parsed && fs.is_finite() && fs >= 1.0 {
                if signals::wav_problem(fs.round(), 0).is_none() {
                    if signals::wav_problem(fs, 0).is_some() {
                        pr.push(format!(
                            "{}: must be a whole number of Hz (the WAV header needs one), got {fs} Hz",
                            rate_src.name
                        ));
                    }
                } else if let Some(why) = signals::wav_problem(fs.round(), 0) {
                    pr.push(format!("{}: {why}", rate_src.name));
                }
            }
            let run_up_profile = matches!(settings.speed, SpeedProfile::RunUp { .. });
            if run_up_profile && speed_src.parsed && duration_src.parsed {
                let revs = settings.sun_revolutions();
                let need = 2.0 / analysis::ORDER_SAMPLES_PER_REV as f64;
                if revs.is_nan() || revs < need {
                    pr.push(format!(
                        "{}: the run-up turns the sun {} revolutions in the duration; the order spectrum needs at least {need}",
                        speed_src.name,
                        revs
                    ));
                }
            }
            pr.finish("simulation options", true)?;
            let bar = indicatif::ProgressBar::with_draw_target(
                Some(1000),
                if quiet {
                    indicatif::ProgressDrawTarget::hidden()
                } else {
                    indicatif::ProgressDrawTarget::stderr()
                },
            );
            bar.set_style(
                indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {percent}% ({eta})")
                    .expect("valid template")
                    .progress_chars("=> "),
            );
            bar.set_message("simulating");
            let sim = simulate::simulate(g, &settings, &|f| {
                bar.set_position((f.clamp(0.0, 1.0) * 1000.0) as u64)
            })
            .map_err(|e| match e {
                epicycle_core::AnalysisError::Invalid(i) => {
                    anyhow::Error::new(InputError(i.to_string()))
                }
                other => anyhow::Error::new(other),
            })?;
            bar.finish_and_clear();
            // Every analysis is computed and checked finite before any file is written.
            let analyses = analysis::analyse(&sim, run_up_profile)?;
            write_simulation(
                g,
                &loaded,
                &settings,
                &sim,
                &analyses,
                &output_dir,
                peaks,
                quiet,
            )?;
        }
        Command::Report(args) => report::run(args)?,
        Command::Example { name } => match name {
            None => {
                outln!("built-in examples (epicycle example NAME > gearbox.toml):");
                for e in &examples::EXAMPLES {
                    outln!("  {:<14} {}", e.name, e.description);
                }
            }
            Some(n) => match examples::find(&n) {
                Some(e) => out!("{}", e.toml),
                None => {
                    let names: Vec<&str> = examples::EXAMPLES.iter().map(|e| e.name).collect();
                    bail!(InputError(format!(
                        "unknown example '{n}'; the examples are: {}",
                        names.join(", ")
                    )));
                }
            },
        },
    }
    Ok(())
}

/// Writes a simulation's files (streamed, never held whole in memory) and prints its
/// peaks. The analyses were checked finite before.
#[allow(clippy::too_many_arguments)]
fn write_simulation(
    g: &epicycle_core::Gearbox,
    loaded: &Loaded,
    settings: &SimulationSettings,
    sim: &simulate::Simulation,
    a: &analysis::SignalAnalyses,
    dir: &std::path::Path,
    count: usize,
    quiet: bool,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let model = Model::new(g);
    let p = Provenance::new(&g.name, &loaded.source, &model);
    let fs = settings.sample_rate;
    let x = &sim.acceleration;
    let faults: Vec<String> = settings.faults.iter().map(|f| format!("{f:?}")).collect();
    let desc = format!(
        "speed {}; torque {} N m; duration {} s at {} Hz; damping {:?} (ratio {}); faults: {}; snr: {}",
        match settings.speed {
            SpeedProfile::Constant { sun_rpm } => format!("{sun_rpm:.1} rpm (sun)"),
            SpeedProfile::RunUp { from_rpm, to_rpm } => format!("run-up {from_rpm:.1} to {to_rpm:.1} rpm (sun)"),
        },
        settings.input_torque,
        settings.duration,
        fs,
        settings.damping,
        g.damping_ratio,
        if faults.is_empty() { "none".into() } else { faults.join(" + ") },
        settings.snr_db.map(|s| format!("{s} dB")).unwrap_or_else(|| "no noise".into())
    );
    // Each file through a buffer; `T` is what the writer returns.
    fn write<T>(
        dir: &std::path::Path,
        name: &str,
        body: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<T>,
    ) -> Result<T> {
        use std::io::Write;
        let path = dir.join(name);
        let f = std::fs::File::create(&path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        let mut w = std::io::BufWriter::new(f);
        let out = body(&mut w).with_context(|| format!("cannot write {}", path.display()))?;
        w.flush()
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(out)
    }
    let unit = "m_per_s2";
    write(dir, "signal.csv", |w| {
        signals::write_signal_csv(w, &p, sim, &desc)
    })?;
    let full_scale = write(dir, "signal.wav", |w| signals::write_wav_f32(w, x, fs))?;
    write(dir, "spectrum.csv", |w| {
        signals::write_spectrum_csv(w, &p, "amplitude spectrum (Hann)", &a.spectrum, unit)
    })?;
    write(dir, "welch.csv", |w| {
        signals::write_psd_csv(w, &p, &a.welch, unit)
    })?;
    write(dir, "envelope_spectrum.csv", |w| {
        signals::write_spectrum_csv(w, &p, "envelope spectrum", &a.envelope, unit)
    })?;
    write(dir, "spectrogram.csv", |w| {
        signals::write_spectrogram_csv(w, &p, &a.spectrogram, unit)
    })?;
    let mut files = vec![
        "signal.csv",
        "signal.wav",
        "spectrum.csv",
        "welch.csv",
        "envelope_spectrum.csv",
        "spectrogram.csv",
    ];
    let run_up = a.order.is_some();
    let (peaks_table, peaks_csv) = if let Some(ord) = &a.order {
        write(dir, "order_spectrum.csv", |w| {
            signals::write_order_csv(w, &p, ord, unit)
        })?;
        files.push("order_spectrum.csv");
        // Label order peaks with the characteristic orders (frequencies per sun revolution).
        let c =
            frequencies::characteristic(g, 60.0, 10, 3).map_err(|e| InputError(e.to_string()))?;
        let list = frequencies::for_labelling(&c.frequencies, 5);
        let as_spec = signal::Spectrum {
            freq_hz: ord.order.clone(),
            amplitude: ord.amplitude.clone(),
        };
        let step = ord.order.get(1).copied().unwrap_or(1.0);
        let found = signal::peaks(&as_spec, count, 3.0 * step);
        let labelled: Vec<signals::LabelledPeak> = found
            .iter()
            .map(|pk| signals::LabelledPeak {
                at: pk.freq_hz,
                amplitude: pk.amplitude,
                label: frequencies::label(pk.freq_hz, &list, 0.25 * step)
                    .map(|l| (l.name.clone(), l.order)),
            })
            .collect();
        signals::peaks_text(&labelled, "order", unit)
    } else {
        let rpm = settings.speed.max_rpm();
        let c =
            frequencies::characteristic(g, rpm, 10, 3).map_err(|e| InputError(e.to_string()))?;
        let list = frequencies::for_labelling(&c.frequencies, 5);
        // The refined peak frequencies are within a few hundredths of a bin (Hann).
        let df = fs / x.len() as f64;
        let found = signal::peaks(&a.spectrum, count, 3.0 * df);
        let labelled: Vec<signals::LabelledPeak> = found
            .iter()
            .map(|pk| signals::LabelledPeak {
                at: pk.freq_hz,
                amplitude: pk.amplitude,
                label: frequencies::label(pk.freq_hz, &list, 0.25 * df)
                    .map(|l| (l.name.clone(), l.hz)),
            })
            .collect();
        signals::peaks_text(&labelled, "freq (Hz)", unit)
    };
    write(dir, "peaks.csv", |w| w.write_all(peaks_csv.as_bytes()))?;
    files.push("peaks.csv");
    let summary = serde_json::json!({
        "epicycle_version": env!("CARGO_PKG_VERSION"),
        "gearbox": g.name,
        "source": loaded.source,
        "model": model.kind.name(),
        "settings": settings,
        "mesh_variation": g.mesh_variation,
        "damping_ratio": g.damping_ratio,
        "samples": x.len(),
        "integration_step_s": sim.step_s,
        "highest_natural_hz": sim.highest_natural_hz,
        "static_sun_mesh_deflection_m": sim.static_sun_mesh_deflection_m,
        "bearing_impacts": sim.impacts_s.len(),
        "wav_full_scale_m_per_s2": full_scale,
        "rms_m_per_s2": signal::rms(x),
        "files": files,
    });
    let summary_text = format!("{}\n", serde_json::to_string_pretty(&summary)?);
    write(dir, "summary.json", |w| {
        w.write_all(summary_text.as_bytes())
    })?;
    files.push("summary.json");
    outln!(
        "epicycle {} - simulated accelerometer signal on the ring housing",
        env!("CARGO_PKG_VERSION")
    );
    outln!(
        "gearbox: {} ({})\nmodel:   {} - {}",
        g.name,
        loaded.source,
        model.kind,
        model.kind.description()
    );
    outln!("{desc}");
    outln!("{} samples, integration step {:.3e} s; static sun-planet mesh deflection {:.3e} m; WAV full scale {:.4e} m/s^2", x.len(), sim.step_s, sim.static_sun_mesh_deflection_m, full_scale);
    outln!(
        "\nstrongest peaks ({}):\n{peaks_table}",
        if run_up {
            "order spectrum, orders of the sun shaft"
        } else {
            "amplitude spectrum"
        }
    );
    if !quiet {
        eprintln!(
            "wrote {} files to {}: {}",
            files.len(),
            dir.display(),
            files.join(", ")
        );
    }
    Ok(())
}

fn equations_text(eq: &equations::Equations, model: &Model, loaded: &Loaded) -> String {
    let mut o = String::new();
    o.push_str(&format!(
        "epicycle {} - equations of motion\n",
        env!("CARGO_PKG_VERSION")
    ));
    o.push_str(&format!(
        "gearbox: {} ({})\n",
        loaded.gearbox.name, loaded.source
    ));
    o.push_str(&format!(
        "model:   {} - {}\n\n",
        model.kind,
        model.kind.description()
    ));
    o.push_str(&format!(
        "coordinates ({} DOF): {}\n",
        eq.coordinates.len(),
        eq.coordinates.join(", ")
    ));
    o.push_str("parameters (SI):\n");
    for (name, v) in &eq.parameters {
        o.push_str(&format!("  {name:<14} = {v:.6e}\n"));
    }
    o.push_str("\nkinetic energy T = sum of:\n");
    for t in &eq.kinetic {
        o.push_str(&format!("  {t}\n"));
    }
    o.push_str("\nstrain energy U = sum of:\n");
    for t in &eq.strain {
        o.push_str(&format!("  {t}\n"));
    }
    o.push_str("\nmesh deflections (positive when the teeth are compressed):\n");
    for d in &eq.deflections {
        o.push_str(&format!("  {d}\n"));
    }
    o.push_str("\nLagrange's equations d/dt(dT/dq') + dU/dq = 0, one per coordinate [q]:\n");
    for l in &eq.text {
        o.push_str(&format!("  {l}\n"));
    }
    if !eq.notes.is_empty() {
        o.push_str("\nnotes:\n");
        for n in &eq.notes {
            o.push_str(&format!("  {n}\n"));
        }
    }
    o
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.downcast_ref::<InputError>().is_some() {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
