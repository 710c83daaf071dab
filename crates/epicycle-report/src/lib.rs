//! # epicycle-report
//!
//! Every analysis of one gearbox in one self-contained HTML file: the gearbox and its
//! consistency warnings, the derived equations of motion, the modes with mode-shape
//! pictures and energy shares, the mesh stiffness healthy and damaged (the paper's
//! Fig. 6), possible and realised resonances (Fig. 5), the component responses (Figs. 7
//! to 11), the stability map, the Campbell diagram, the simulated spectrum with labelled
//! peaks and, when given, the FE comparison. Each figure is also written as SVG and PNG.
//!
//! The physics is `epicycle-core`'s: this crate calls the same functions as the
//! command-line tool's `modes`, `stiffness`, `resonances --response`, `stability`,
//! `frequencies --campbell` and `simulate`, and only draws and formats their results.
//! The HTML has no scripts and loads nothing: the figures are inline SVG, the style is
//! inline CSS.
//!
//! ```no_run
//! let loaded = epicycle_io::examples::default_gearbox();
//! let settings = epicycle_report::Settings::for_loaded(&loaded, None);
//! let report = epicycle_report::build(&loaded, &settings, &|_, _| {}).unwrap();
//! report.write(std::path::Path::new("report")).unwrap();
//! ```

#![warn(missing_docs)]

mod compute;
pub mod diagnosis;
mod figures;
mod html;
pub mod plot;

use std::path::{Path, PathBuf};

use epicycle_core::operating::Speed;
use epicycle_core::simulate::{Fault, SimulationSettings};
use epicycle_core::Gearbox;
use epicycle_io::Loaded;

pub use compute::Results;

/// Everything the report's analyses take besides the gearbox. Every field is printed in
/// the report beside the figures it produced.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Sun speed of the simulation and of the characteristic frequencies, rpm.
    pub speed_rpm: f64,
    /// Where `speed_rpm` came from (for the report's text).
    pub speed_source: String,
    /// Speed range of the Campbell diagram, rpm (`0 <= low < high`).
    pub range_rpm: (f64, f64),
    /// Speed range of the stability map, rpm (positive).
    pub stability_rpm: (f64, f64),
    /// Range of eps of the stability map, in [0, 1).
    pub eps: (f64, f64),
    /// Stability grid: speeds x eps values.
    pub grid: (usize, usize),
    /// Mesh harmonics of the Campbell diagram.
    pub harmonics: usize,
    /// Simulation duration, s.
    pub duration: f64,
    /// Simulation sample rate, Hz.
    pub sample_rate: f64,
    /// Faults of the simulation.
    pub faults: Vec<Fault>,
    /// Input torque of the simulation and the forced response, N m: the file's
    /// `[simulation]` torque, or the simulation's default (100 N m). (At 0 the simulation
    /// runs unloaded and the forced response takes 100 N m.)
    pub torque: f64,
    /// Unloaded transmission error of the meshes at the mesh harmonics, m (peaks, per kind
    /// of mesh); from the file's `[simulation]`.
    pub transmission_error: epicycle_core::response::TransmissionError,
    /// Nonlinear tooth contact in the simulation (and the forced response's orbits with
    /// contact loss traced whatever the linear response does); from the file's
    /// `[simulation]` `contact` and `backlash`.
    pub contact: Option<epicycle_core::response::nonlinear::Contact>,
    /// Radial clearance of every planet bearing in the simulation (and the forced
    /// response's orbits then traced with it), m; from the file's `[simulation]`
    /// `bearing_clearance`.
    pub bearing_clearance: Option<f64>,
    /// Spectrum peaks to label.
    pub peaks: usize,
    /// FE results (`fe.json` of `epicycle fe -o DIR`), with the path they came from.
    pub fe: Option<(PathBuf, serde_json::Value)>,
    /// A diagnosis of a recorded signal (`epicycle report --signal FILE`), with the
    /// recording's description: the report then has a diagnosis section.
    pub diagnosis: Option<(String, epicycle_core::diagnose::Diagnosis)>,
}

impl Settings {
    /// The defaults for a gearbox file: its operating speed (or 1500 rpm), its speed range
    /// (or 0 to 6000 rpm, at least twice the operating speed), eps 0 to 0.3 on a 60 x 60
    /// grid, 5 mesh harmonics, 1 s of signal at 51.2 kHz without faults, 10 peaks; the
    /// torque, transmission error, contact and planet-bearing clearance of the file's
    /// `[simulation]`.
    pub fn for_loaded(loaded: &Loaded, fe: Option<(PathBuf, serde_json::Value)>) -> Settings {
        let to_rpm = 60.0 / std::f64::consts::TAU;
        let speed = loaded.settings.speed;
        let (speed_rpm, speed_source) = match speed {
            Some(Speed::Constant { sun }) => (sun * to_rpm, "the file's operating speed".into()),
            Some(Speed::Range { min, max }) => (
                0.5 * (min + max) * to_rpm,
                "the middle of the file's speed range".into(),
            ),
            None => (
                1500.0,
                "the report's default (the file gives no operating speed)".into(),
            ),
        };
        let range_rpm = match speed {
            Some(Speed::Range { min, max }) => (min * to_rpm, max * to_rpm),
            _ => (0.0, (2.0 * speed_rpm).max(6000.0)),
        };
        Settings {
            speed_rpm,
            speed_source,
            range_rpm,
            stability_rpm: Settings::stability_range(range_rpm),
            eps: (0.0, 0.3),
            grid: (60, 60),
            harmonics: 5,
            duration: 1.0,
            sample_rate: 51_200.0,
            faults: Vec::new(),
            torque: loaded
                .simulation
                .torque
                .unwrap_or_else(|| SimulationSettings::new(speed_rpm).input_torque),
            transmission_error: loaded.simulation.transmission_error.clone(),
            contact: loaded.simulation.contact_law(),
            bearing_clearance: loaded.simulation.bearing_clearance,
            peaks: 10,
            fe,
            diagnosis: None,
        }
    }

    /// The stability map's speeds for a Campbell range: the same range, starting at no
    /// less than 1/60 of its top (the map needs positive speeds).
    pub fn stability_range(range_rpm: (f64, f64)) -> (f64, f64) {
        (range_rpm.0.max(range_rpm.1 / 60.0), range_rpm.1)
    }

    /// Every setting that is out of its domain, as `(flag, value, rule)`.
    pub fn validate(&self) -> Vec<(String, String, String)> {
        let mut e = Vec::new();
        let mut bad = |f: &str, v: String, r: &str| e.push((f.to_string(), v, r.to_string()));
        if !(self.speed_rpm.is_finite() && self.speed_rpm > 0.0) {
            bad(
                "speed",
                format!("{} rpm", self.speed_rpm),
                "must be positive",
            );
        }
        let (lo, hi) = self.range_rpm;
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
            bad(
                "range",
                format!("{lo} rpm..{hi} rpm"),
                "must be LOW..HIGH with 0 <= LOW < HIGH",
            );
        }
        let (slo, shi) = self.stability_rpm;
        if !(slo.is_finite() && shi.is_finite() && slo > 0.0 && shi > slo) {
            bad(
                "range",
                format!("{slo} rpm..{shi} rpm (stability map)"),
                "the stability map needs positive speeds LOW < HIGH",
            );
        }
        let (elo, ehi) = self.eps;
        if !(elo.is_finite() && ehi.is_finite() && elo >= 0.0 && ehi < 1.0 && ehi > elo) {
            bad(
                "eps",
                format!("{elo}..{ehi}"),
                "must be LOW..HIGH inside [0, 1) with LOW < HIGH",
            );
        }
        let (ns, ne) = self.grid;
        if !(2..=2000).contains(&ns) || !(2..=2000).contains(&ne) {
            bad("grid", format!("{ns}x{ne}"), "each from 2 to 2000");
        }
        if !(1..=100).contains(&self.harmonics) {
            bad(
                "harmonics",
                self.harmonics.to_string(),
                "must be from 1 to 100",
            );
        }
        if !(self.duration.is_finite() && self.duration > 0.0 && self.duration <= 600.0) {
            bad(
                "duration",
                format!("{} s", self.duration),
                "must be positive, at most 600 s",
            );
        }
        if !(self.sample_rate.is_finite() && self.sample_rate >= 1.0) {
            bad(
                "sample-rate",
                format!("{} Hz", self.sample_rate),
                "must be at least 1 Hz",
            );
        }
        if self.peaks > 100 {
            bad("peaks", self.peaks.to_string(), "at most 100");
        }
        e
    }

    /// The simulation settings of the report's spectrum.
    pub fn simulation(&self) -> SimulationSettings {
        let mut s = SimulationSettings::new(self.speed_rpm);
        s.duration = self.duration;
        s.sample_rate = self.sample_rate;
        s.faults = self.faults.clone();
        s.input_torque = self.torque;
        s.transmission_error = self.transmission_error.clone();
        s.contact = self.contact;
        s.bearing_clearance = self.bearing_clearance;
        s
    }
}

/// Errors of the report.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// Settings out of their domain: `(flag, value, rule)` each.
    #[error("{}", .0.iter().map(|(f, v, r)| format!("--{f} {v}: {r}")).collect::<Vec<_>>().join("\n"))]
    Settings(Vec<(String, String, String)>),
    /// An analysis refused the gearbox or its settings (bad input).
    #[error("{0}")]
    Input(String),
    /// An analysis failed.
    #[error("{what}: {source}")]
    Analysis {
        /// Which analysis.
        what: &'static str,
        /// Why.
        source: epicycle_core::AnalysisError,
    },
    /// A figure could not be drawn.
    #[error("figure {name}: {why}")]
    Figure {
        /// The figure's file name.
        name: String,
        /// Why.
        why: String,
    },
    /// A file could not be written.
    #[error("cannot write {}: {source}", .path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// One figure of the report.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File name without extension (`campbell`, `mode-3`).
    pub name: String,
    /// A one-line title.
    pub title: String,
    /// What it shows and which settings produced it.
    pub caption: String,
    /// The drawing as SVG text (inlined in the HTML).
    pub svg: String,
    /// The drawing as PNG bytes.
    pub png: Vec<u8>,
}

/// A finished report: the HTML and the figures.
#[derive(Debug, Clone)]
pub struct Report {
    /// The self-contained HTML page.
    pub html: String,
    /// The figures, in the order of the page.
    pub figures: Vec<Figure>,
}

/// The file name of the HTML page inside the output folder.
pub const HTML_FILE: &str = "report.html";
/// The folder of the figure files inside the output folder.
pub const FIGURE_DIR: &str = "figures";

impl Report {
    /// Writes `report.html` and `figures/NAME.svg`, `figures/NAME.png` into `dir`
    /// (created as needed; existing files are replaced, the caller decides whether
    /// that is allowed). Returns the paths written.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, ReportError> {
        let figdir = dir.join(FIGURE_DIR);
        std::fs::create_dir_all(&figdir).map_err(|source| ReportError::Write {
            path: figdir.clone(),
            source,
        })?;
        let mut written = Vec::new();
        let mut put = |path: PathBuf, bytes: &[u8]| -> Result<(), ReportError> {
            std::fs::write(&path, bytes).map_err(|source| ReportError::Write {
                path: path.clone(),
                source,
            })?;
            written.push(path);
            Ok(())
        };
        put(dir.join(HTML_FILE), self.html.as_bytes())?;
        for f in &self.figures {
            put(figdir.join(format!("{}.svg", f.name)), f.svg.as_bytes())?;
            put(figdir.join(format!("{}.png", f.name)), &f.png)?;
        }
        Ok(written)
    }
}

/// Progress callback: the current step's name and the fraction of the whole report done.
pub type Progress<'a> = &'a (dyn Fn(&str, f64) + Sync);

/// Runs every analysis, draws every figure and writes the page.
pub fn build(
    loaded: &Loaded,
    settings: &Settings,
    progress: Progress,
) -> Result<Report, ReportError> {
    let problems = settings.validate();
    if !problems.is_empty() {
        return Err(ReportError::Settings(problems));
    }
    let results = compute::run(loaded, settings, progress)?;
    progress("drawing figures", 0.9);
    let figures = figures::all(&results, settings)?;
    progress("writing the page", 0.99);
    let html = html::page(&results, settings, &figures);
    progress("done", 1.0);
    Ok(Report { html, figures })
}

/// True when the gearbox is the paper's case study (Table 1 as printed, whatever its
/// name; the model is a setting): then the paper's values stand beside epicycle's.
pub fn is_paper_case(g: &Gearbox) -> bool {
    let mut p = Gearbox::paper_table1();
    p.name = g.name.clone();
    *g == p
}

/// The paper's Table 2: its six modal frequencies, Hz, in the order printed.
pub const PAPER_TABLE2_HZ: [f64; 6] = [240.0, 326.0, 1083.0, 1680.0, 6688.0, 6302.0];

/// The paper's Table 3: resonance frequencies of the gearbox members, Hz.
pub const PAPER_TABLE3_HZ: [(&str, &[f64]); 4] = [
    ("sun", &[14.0, 75.0, 88.0, 297.0]),
    ("carrier", &[310.0, 398.0]),
    ("planets", &[400.0, 473.0]),
    ("bearings", &[6065.0, 13404.0]),
];

/// The paper's Table 5, its FE modes: `(frequency in Hz, participation factor about the
/// shaft axis, ratio of effective mass to total mass about it)`, as printed.
// -0.318 is the paper's printed participation factor, not an approximation of -1/pi.
#[allow(clippy::approx_constant)]
pub const PAPER_TABLE5: [(f64, f64, f64); 6] = [
    (242.06, 3.10e-4, 9.22e-7),
    (334.025, -0.318, 0.9795),
    (554.147, -1.26e-3, 1.54e-5),
    (558.907, -6.12e-4, 3.61e-6),
    (1092.23, -5.98e-4, 3.45e-6),
    (1518.31, 9.90e-4, 9.52e-8),
];

/// The resonances the paper's Figs. 7 to 11 show per component group: `(group, figure,
/// frequencies in Hz)`.
pub const PAPER_FIGS_7_TO_11_HZ: [(&str, u32, &[f64]); 5] = [
    ("sun", 7, &[473.0]),
    ("carrier", 8, &[323.0, 473.0]),
    ("planets", 9, &[297.0, 473.0]),
    ("bearings x", 10, &[6465.0, 6938.0]),
    (
        "bearings y",
        11,
        &[6065.0, 6140.0, 6153.0, 6350.0, 6463.0, 6538.0, 6539.0],
    ),
];
