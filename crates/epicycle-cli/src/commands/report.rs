//! `epicycle report`: every analysis in one self-contained HTML file, with each figure as
//! SVG and PNG.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use epicycle_core::simulate;
use epicycle_io::{units, Loaded};
use epicycle_report::{ReportError, Settings};

use crate::error::{InputError, Problems};
use crate::options::{
    output_dir_problem, progress_bar, Faults, Input, Quiet, SpeedRange, SunSpeed,
};
use crate::parse::{eps_range, parse_grid, parse_usize, parse_value};

/// The options of `epicycle report`.
#[derive(Args)]
#[command(mut_arg("speed", |a| a.help(
    "Sun speed of the simulation and the characteristic frequencies (default: the file's \
     operating speed, or 1500 rpm)"
)))]
#[command(mut_arg("range", |a| a.help(
    "Speed range of the Campbell diagram and the stability map, e.g. 0rpm..6000rpm \
     (default: the file's range, or 0 to 6000 rpm; the map starts at 1/60 of the top)"
)))]
#[command(mut_arg("fault", |a| a.help(
    "A fault of the simulation, repeatable (the `simulate --fault` syntax); added to the \
     file's [simulation] faults. A fault the model cannot simulate (a bearing fault on the \
     torsional model) is an error, wherever it comes from"
)))]
#[command(mut_arg("quiet", |a| a.help("No progress bar and no summary on standard error")))]
pub(crate) struct ReportArgs {
    #[command(flatten)]
    input: Input,
    /// Output folder (created; an existing non-empty folder needs --force). It gets
    /// report.html and figures/NAME.svg, figures/NAME.png.
    // Not the `OutputDir` group: `--force` stands further down the help.
    #[arg(long, short = 'o', default_value = "report")]
    output_dir: PathBuf,
    /// Include the FE comparison from this folder's fe.json (written by `epicycle fe -o
    /// DIR`).
    #[arg(long, value_name = "DIR")]
    fe: Option<PathBuf>,
    /// Add a diagnosis of this recording (WAV, or CSV with a time column; its first
    /// channel, or the acceleration column of a signal.csv `epicycle simulate` wrote):
    /// at the --speed given taken as exact, or without --speed estimated from the
    /// recording within +-20 % of the file's speed (as `epicycle diagnose`).
    #[arg(long, value_name = "FILE")]
    signal: Option<PathBuf>,
    #[command(flatten)]
    speed: SunSpeed,
    #[command(flatten)]
    range: SpeedRange,
    /// Range of eps of the stability map.
    #[arg(long, default_value = "0..0.3", allow_hyphen_values = true)]
    eps: String,
    /// Stability grid, speeds x eps values.
    #[arg(long, default_value = "60x60", allow_hyphen_values = true)]
    grid: String,
    /// Mesh harmonics of the Campbell diagram (1 to 100).
    #[arg(long, default_value = "5", allow_hyphen_values = true)]
    harmonics: String,
    /// Duration of the simulated signal.
    #[arg(long, default_value = "1s", allow_hyphen_values = true)]
    duration: String,
    /// Sample rate of the simulated signal (default: the file's, or 51.2 kHz).
    #[arg(long, allow_hyphen_values = true)]
    sample_rate: Option<String>,
    #[command(flatten)]
    fault: Faults,
    /// Spectrum peaks to label (0 to 100).
    #[arg(long, default_value = "10", allow_hyphen_values = true)]
    peaks: String,
    /// Write into an existing non-empty output folder, replacing its files.
    #[arg(long)]
    force: bool,
    #[command(flatten)]
    quiet: Quiet,
}

/// The FE comparison of `--fe DIR`: the path of its fe.json and the JSON, or why it cannot
/// be used.
fn read_fe(dir: &Path) -> Result<(PathBuf, serde_json::Value), String> {
    let path = dir.join("fe.json");
    let (d, p) = (dir.display(), path.display());
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!("--fe {d}: cannot read {p} ({e}); write it with `epicycle fe -o {d}`")
    })?;
    match serde_json::from_str::<serde_json::Value>(&text) {
        Ok(v) if v.pointer("/comparison/rows").is_some_and(|r| r.is_array()) => Ok((path, v)),
        Ok(_) => Err(format!(
            "--fe {d}: {p} has no comparison.rows array (not written by `epicycle fe`)"
        )),
        Err(e) => Err(format!("--fe {d}: {p} is not JSON: {e}")),
    }
}

/// Puts `value` into `slot` when it parsed.
fn set<T>(slot: &mut T, value: Option<T>) {
    if let Some(v) = value {
        *slot = v;
    }
}

impl ReportArgs {
    /// The settings the options and the file give; the options' problems kept in `pr`.
    fn settings(&self, loaded: &Loaded, pr: &mut Problems) -> Settings {
        let fe = self.fe.as_deref().and_then(|dir| match read_fe(dir) {
            Ok(fe) => Some(fe),
            Err(problem) => {
                pr.push(problem);
                None
            }
        });
        let mut s = Settings::for_loaded(loaded, fe);
        if let Some(rpm) = pr.take(self.speed.given_rpm()).flatten() {
            s.speed_rpm = rpm;
            s.speed_source = "--speed".into();
        }
        if let Some(range) = pr.take(self.range.given_rpm()).flatten() {
            s.range_rpm = range;
            s.stability_rpm = Settings::stability_range(s.range_rpm);
        }
        set(&mut s.eps, pr.take(eps_range(&self.eps)));
        set(&mut s.grid, pr.take(parse_grid(&self.grid)));
        set(
            &mut s.harmonics,
            pr.take(parse_usize("harmonics", &self.harmonics, 1, 100)),
        );
        set(
            &mut s.peaks,
            pr.take(parse_usize("peaks", &self.peaks, 0, 100)),
        );
        let duration = parse_value("duration", &self.duration, units::Kind::Time);
        set(&mut s.duration, pr.take(duration));
        s.sample_rate = match &self.sample_rate {
            Some(t) => pr
                .take(parse_value("sample-rate", t, units::Kind::Frequency))
                .unwrap_or(s.sample_rate),
            None => loaded.simulation.sample_rate.unwrap_or(s.sample_rate),
        };
        s.faults = self
            .fault
            .with_file(&loaded.gearbox, &loaded.simulation.faults, pr);
        s
    }

    /// The settings' own rules, with each value named as the flag gave it.
    fn settings_rules(&self, s: &Settings, pr: &mut Problems) {
        for (f, v, r) in s.validate() {
            let given = match f.as_str() {
                "duration" => Some(self.duration.clone()),
                "sample-rate" => self.sample_rate.clone(),
                _ => None,
            };
            pr.push(format!("--{f} {}: {r}", given.unwrap_or(v)));
        }
    }

    /// The simulation's own rules (its memory, the faults the model can simulate), with the
    /// settings' names turned into the flags (or file keys) they came from.
    fn simulation_rules(&self, loaded: &Loaded, s: &Settings, pr: &mut Problems) -> Result<()> {
        let errors = match simulate::check(&loaded.gearbox, &loaded.settings, &s.simulation()) {
            Ok(()) => return Ok(()),
            Err(epicycle_core::AnalysisError::Invalid(i)) => i.errors,
            Err(other) => return Err(anyhow::Error::new(other).context("the simulation")),
        };
        let fault_name = self.fault.source_name(loaded.simulation.faults.len());
        let duration = format!("--duration {}", self.duration);
        let rate = match &self.sample_rate {
            Some(t) => format!("--sample-rate {t}"),
            None if loaded.simulation.sample_rate.is_some() => {
                "simulation.sample_rate (the file)".into()
            }
            None => "--sample-rate (default)".into(),
        };
        let speed = match &self.speed.speed {
            Some(t) => format!("--speed {t}"),
            None => format!("--speed (default: {})", s.speed_source),
        };
        for e in errors {
            let name = match e.path.as_str() {
                // The run's length and rate together (samples, steps, memory).
                "duration" if e.value.contains(" at ") => format!("{duration}, {rate}"),
                "duration" => duration.clone(),
                "sample_rate" => rate.clone(),
                "speed" => speed.clone(),
                "fault" => fault_name.to_string(),
                _ => {
                    pr.push(e.to_string());
                    continue;
                }
            };
            pr.push(format!("{name}: {}, got {}", e.rule, e.value));
        }
        Ok(())
    }

    /// The settings, checked: the options', the settings' and the simulation's rules (each
    /// only when the ones before hold) and the output folder's, all reported at once.
    fn checked_settings(&self, loaded: &Loaded) -> Result<Settings> {
        let mut pr = Problems::default();
        let s = self.settings(loaded, &mut pr);
        if pr.is_empty() {
            self.settings_rules(&s, &mut pr);
        }
        if pr.is_empty() {
            self.simulation_rules(loaded, &s, &mut pr)?;
        }
        pr.push_some(output_dir_problem(&self.output_dir, self.force));
        pr.finish("report options", true)?;
        Ok(s)
    }
}

/// Runs `epicycle report`.
pub(crate) fn exec(a: ReportArgs) -> Result<()> {
    let loaded = a.input.load()?;
    let s = a.checked_settings(&loaded)?;
    let show = !a.quiet.quiet && std::io::stderr().is_terminal();
    let bar = progress_bar(
        1000,
        "report: {msg:<18} [{bar:40}] {percent}% ({eta})",
        show,
    );
    let progress = |step: &str, f: f64| {
        bar.set_message(step.to_string());
        bar.set_position((f.clamp(0.0, 1.0) * 1000.0) as u64);
    };
    let mut s = s;
    if let Some(path) = &a.signal {
        s.diagnosis = Some(crate::commands::diagnose::for_report(
            &loaded,
            path,
            s.speed_rpm,
            a.speed.speed.is_some(),
        )?);
    }
    let report = epicycle_report::build(&loaded, &s, &progress).map_err(|e| match e {
        ReportError::Settings(_) | ReportError::Input(_) => {
            anyhow::Error::new(InputError(e.to_string()))
        }
        other => anyhow::Error::new(other),
    })?;
    bar.finish_and_clear();
    let dir = &a.output_dir;
    let written = report
        .write(dir)
        .with_context(|| format!("writing the report into {}", dir.display()))?;
    let html = dir.join(epicycle_report::HTML_FILE);
    outln!("{}", html.display());
    a.quiet.note(format_args!(
        "wrote {} files to {}: {} and {} figures as SVG and PNG in {}/",
        written.len(),
        dir.display(),
        epicycle_report::HTML_FILE,
        report.figures.len(),
        epicycle_report::FIGURE_DIR
    ));
    Ok(())
}
