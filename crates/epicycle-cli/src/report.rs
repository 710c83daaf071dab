//! `epicycle report`: every analysis in one self-contained HTML file, with each figure as
//! SVG and PNG.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use epicycle_io::units;
use epicycle_report::{ReportError, Settings};

use crate::{
    beyond_limits, load, output_dir_problem, parse_grid, parse_range, parse_usize, parse_value,
    speed_range, Input, InputError, TO_RPM,
};
use epicycle_core::simulate;

/// The options of `epicycle report`.
#[derive(Args)]
pub struct ReportArgs {
    #[command(flatten)]
    input: Input,
    /// Output folder (created; an existing non-empty folder needs --force). It gets
    /// report.html and figures/NAME.svg, figures/NAME.png.
    #[arg(long, short = 'o', default_value = "report")]
    output_dir: PathBuf,
    /// Include the FE comparison from this folder's fe.json (written by `epicycle fe -o
    /// DIR`).
    #[arg(long, value_name = "DIR")]
    fe: Option<PathBuf>,
    /// Sun speed of the simulation and the characteristic frequencies (default: the file's
    /// operating speed, or 1500 rpm).
    #[arg(long, allow_hyphen_values = true)]
    speed: Option<String>,
    /// Speed range of the Campbell diagram and the stability map, e.g. 0rpm..6000rpm
    /// (default: the file's range, or 0 to 6000 rpm; the map starts at 1/60 of the top).
    #[arg(long, allow_hyphen_values = true)]
    range: Option<String>,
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
    /// A fault of the simulation, repeatable (the `simulate --fault` syntax); added to the
    /// file's [simulation] faults. A fault the model cannot simulate (a bearing fault on
    /// the torsional model) is an error, wherever it comes from.
    #[arg(long, allow_hyphen_values = true)]
    fault: Vec<String>,
    /// Spectrum peaks to label (0 to 100).
    #[arg(long, default_value = "10", allow_hyphen_values = true)]
    peaks: String,
    /// Write into an existing non-empty output folder, replacing its files.
    #[arg(long)]
    force: bool,
    /// No progress bar and no summary on standard error.
    #[arg(long)]
    quiet: bool,
}

/// The value, or `None` with its error added to `problems`.
fn take<T>(problems: &mut Vec<String>, r: Result<T>) -> Option<T> {
    match r {
        Ok(v) => Some(v),
        Err(e) => {
            problems.push(e.to_string());
            None
        }
    }
}

/// Runs `epicycle report`.
pub fn run(a: ReportArgs) -> Result<()> {
    let loaded = load(&a.input)?;
    let g = &loaded.gearbox;
    let to_rpm = TO_RPM;
    let mut problems: Vec<String> = Vec::new();
    let fe = match &a.fe {
        None => None,
        Some(dir) => {
            let path = dir.join("fe.json");
            match std::fs::read_to_string(&path) {
                Err(e) => {
                    problems.push(format!(
                        "--fe {}: cannot read {} ({e}); write it with `epicycle fe -o {}`",
                        dir.display(),
                        path.display(),
                        dir.display()
                    ));
                    None
                }
                Ok(text) => match serde_json::from_str::<serde_json::Value>(&text) {
                    Ok(v) if v.pointer("/comparison/rows").is_some_and(|r| r.is_array()) => {
                        Some((path, v))
                    }
                    Ok(_) => {
                        problems.push(format!(
                            "--fe {}: {} has no comparison.rows array (not written by `epicycle fe`)",
                            dir.display(),
                            path.display()
                        ));
                        None
                    }
                    Err(e) => {
                        problems.push(format!(
                            "--fe {}: {} is not JSON: {e}",
                            dir.display(),
                            path.display()
                        ));
                        None
                    }
                },
            }
        }
    };
    let mut s = Settings::for_gearbox(g, fe);
    if let Some(t) = &a.speed {
        if let Some(v) = take(&mut problems, parse_value("speed", t, units::Kind::Speed)) {
            if v <= 0.0 {
                problems.push(format!("--speed {t}: the sun speed must be positive"));
            } else if let Some(e) = beyond_limits("speed", t, v) {
                problems.push(e.to_string());
            } else {
                s.speed_rpm = v * to_rpm;
                s.speed_source = "--speed".into();
            }
        }
    }
    if let Some(t) = &a.range {
        match speed_range("range", t) {
            Ok((lo, hi)) => {
                s.range_rpm = (lo * to_rpm, hi * to_rpm);
                s.stability_rpm = Settings::stability_range(s.range_rpm);
            }
            Err(e) => problems.push(e.to_string()),
        }
    }
    match parse_range("eps", &a.eps, units::Kind::Number) {
        Ok((lo, hi)) if lo < 0.0 || hi >= 1.0 => {
            problems.push(format!("--eps {}: eps must lie in [0, 1)", a.eps))
        }
        Ok(e) => s.eps = e,
        Err(e) => problems.push(e.to_string()),
    }
    match parse_grid(&a.grid) {
        Ok(gr) => s.grid = gr,
        Err(e) => problems.push(e.to_string()),
    }
    if let Some(h) = take(
        &mut problems,
        parse_usize("harmonics", &a.harmonics, 1, 100),
    ) {
        s.harmonics = h;
    }
    if let Some(p) = take(&mut problems, parse_usize("peaks", &a.peaks, 0, 100)) {
        s.peaks = p;
    }
    if let Some(d) = take(
        &mut problems,
        parse_value("duration", &a.duration, units::Kind::Time),
    ) {
        s.duration = d;
    }
    s.sample_rate = match &a.sample_rate {
        Some(t) => take(
            &mut problems,
            parse_value("sample-rate", t, units::Kind::Frequency),
        )
        .unwrap_or(s.sample_rate),
        None => loaded.simulation.sample_rate.unwrap_or(s.sample_rate),
    };
    s.faults = loaded.simulation.faults.clone();
    for f in &a.fault {
        match epicycle_io::faults::parse(f) {
            Ok(x) => s.faults.push(x),
            Err(e) => problems.push(format!("--fault {e}")),
        }
    }
    if problems.is_empty() {
        // The value as the flag gave it, where it was given.
        problems.extend(s.validate().into_iter().map(|(f, v, r)| {
            let given = match f.as_str() {
                "duration" => Some(a.duration.clone()),
                "sample-rate" => a.sample_rate.clone(),
                _ => None,
            };
            format!("--{f} {}: {r}", given.unwrap_or(v))
        }));
    }
    if problems.is_empty() {
        // The simulation's own rules (its memory, the faults the model can simulate), before
        // the other analyses run.
        let fault_name = match (loaded.simulation.faults.len(), a.fault.len()) {
            (0, _) => "--fault",
            (_, 0) => "simulation.faults (the file)",
            _ => "--fault or simulation.faults (the file)",
        };
        match simulate::check(g, &s.simulation()) {
            Ok(()) => {}
            Err(epicycle_core::AnalysisError::Invalid(i)) => {
                let duration = format!("--duration {}", a.duration);
                let rate = match &a.sample_rate {
                    Some(t) => format!("--sample-rate {t}"),
                    None if loaded.simulation.sample_rate.is_some() => {
                        "simulation.sample_rate (the file)".into()
                    }
                    None => "--sample-rate (default)".into(),
                };
                let speed = match &a.speed {
                    Some(t) => format!("--speed {t}"),
                    None => format!("--speed (default: {})", s.speed_source),
                };
                for e in i.errors {
                    let name = match e.path.as_str() {
                        // The run's length and rate together (samples, steps, memory).
                        "duration" if e.value.contains(" at ") => format!("{duration}, {rate}"),
                        "duration" => duration.clone(),
                        "sample_rate" => rate.clone(),
                        "speed" => speed.clone(),
                        "fault" => fault_name.to_string(),
                        _ => {
                            problems.push(e.to_string());
                            continue;
                        }
                    };
                    problems.push(format!("{name}: {}, got {}", e.rule, e.value));
                }
            }
            Err(other) => return Err(anyhow::Error::new(other).context("the simulation")),
        }
    }
    let dir = &a.output_dir;
    if let Some(problem) = output_dir_problem(dir, a.force) {
        problems.push(problem);
    }
    if !problems.is_empty() {
        bail!(InputError(format!(
            "{} error{} in the report options:\n  - {}",
            problems.len(),
            if problems.len() == 1 { "" } else { "s" },
            problems.join("\n  - ")
        )));
    }

    let show = !a.quiet && std::io::stderr().is_terminal();
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(1000),
        if show {
            indicatif::ProgressDrawTarget::stderr()
        } else {
            indicatif::ProgressDrawTarget::hidden()
        },
    );
    bar.set_style(
        indicatif::ProgressStyle::with_template("report: {msg:<18} [{bar:40}] {percent}% ({eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let progress = |step: &str, f: f64| {
        bar.set_message(step.to_string());
        bar.set_position((f.clamp(0.0, 1.0) * 1000.0) as u64);
    };
    let report = epicycle_report::build(&loaded, &s, &progress).map_err(|e| match e {
        ReportError::Settings(_) | ReportError::Input(_) => {
            anyhow::Error::new(InputError(e.to_string()))
        }
        other => anyhow::Error::new(other),
    })?;
    bar.finish_and_clear();
    let written = report
        .write(dir)
        .with_context(|| format!("writing the report into {}", dir.display()))?;
    let html = dir.join(epicycle_report::HTML_FILE);
    crate::emit(&format!("{}\n", html.display()));
    if !a.quiet {
        eprintln!(
            "wrote {} files to {}: {} and {} figures as SVG and PNG in {}/",
            written.len(),
            dir.display(),
            epicycle_report::HTML_FILE,
            report.figures.len(),
            epicycle_report::FIGURE_DIR
        );
    }
    Ok(())
}
