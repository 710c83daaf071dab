//! `epicycle diagnose`: which predicted families stand out in a recording, and the verdict
//! per component.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use epicycle_core::diagnose::{self, DiagnoseSettings, Diagnosis, SpeedInput, TachoShaft};
use epicycle_core::operating::Speed;
use epicycle_core::Model;
use epicycle_io::output::{diagnosis as odiag, Provenance};
use epicycle_io::recording::{self, Recording};
use epicycle_io::units;
use epicycle_io::Loaded;

use crate::error::{InputError, Problems};
use crate::options::{Input, OutputDir, Quiet};
use crate::parse::{parse_range, parse_usize, parse_value, TO_RPM};

/// The shafts a tachometer can be on.
#[derive(Clone, Copy, ValueEnum)]
enum ShaftArg {
    Sun,
    Carrier,
}

/// The options of `epicycle diagnose`.
#[derive(Args)]
#[command(mut_arg("output_dir", |a| a.default_value("diagnosis")))]
pub(crate) struct DiagnoseArgs {
    /// The recording: WAV (any bit depth and channel count), CSV (a time column, or
    /// --sample-rate) or numpy .npy (with --sample-rate).
    signal: PathBuf,
    #[command(flatten)]
    input: Input,
    /// Sun speed: a value is the nominal speed, searched within +-20 % from the signal
    /// (`--exact-speed` takes it as exact); a range `LOW..HIGH` is searched (a run-up).
    /// Default: the file's operating speed.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "tacho")]
    speed: Option<String>,
    /// Take --speed as the exact, constant sun speed (no estimate).
    #[arg(long)]
    exact_speed: bool,
    /// The tachometer channel (1-based index or CSV column name).
    #[arg(long, allow_hyphen_values = true)]
    tacho: Option<String>,
    /// Tachometer pulses per turn of its shaft.
    #[arg(
        long,
        default_value = "1",
        allow_hyphen_values = true,
        requires = "tacho"
    )]
    pulses_per_rev: String,
    /// The shaft the tachometer is on.
    #[arg(long, value_enum, default_value = "sun", requires = "tacho")]
    tacho_shaft: ShaftArg,
    /// The channel to diagnose (1-based index or CSV column name). Default: the first,
    /// or in a signal.csv that `epicycle simulate` wrote, its acceleration column.
    #[arg(long, allow_hyphen_values = true)]
    channel: Option<String>,
    /// Sample rate of a CSV without a time column or of a .npy file.
    #[arg(long, allow_hyphen_values = true)]
    sample_rate: Option<String>,
    /// A recording of the same gearbox in health (same channel, speed source and sample
    /// rate rules): the verdict then compares against it.
    #[arg(long, value_name = "HEALTHY")]
    baseline: Option<PathBuf>,
    /// Mesh harmonics of the families and indicators (1 to 10).
    #[arg(long, default_value = "3", allow_hyphen_values = true)]
    harmonics: String,
    #[command(flatten)]
    out: OutputDir,
    #[command(flatten)]
    quiet: Quiet,
}

/// The speed source as the options give it (before the recording is read).
enum SpeedArg {
    Exact(f64),
    Search(f64, f64),
    Tacho {
        channel: String,
        pulses: f64,
        shaft: TachoShaft,
    },
}

/// The checked options.
struct Checked {
    speed: SpeedArg,
    sample_rate: Option<f64>,
    harmonics: usize,
}

impl DiagnoseArgs {
    fn checked(&self, loaded: &Loaded) -> Result<Checked> {
        let mut pr = Problems::default();
        let sample_rate = self.sample_rate.as_deref().and_then(|t| {
            pr.take(
                parse_value("sample-rate", t, units::Kind::Frequency).and_then(|v| {
                    if v > 0.0 {
                        Ok(v)
                    } else {
                        bail!(InputError(format!("--sample-rate {t}: must be positive")))
                    }
                }),
            )
        });
        let harmonics = pr.take(parse_usize("harmonics", &self.harmonics, 1, 10));
        let speed = if let Some(ch) = &self.tacho {
            let pulses = pr.take(
                parse_value("pulses-per-rev", &self.pulses_per_rev, units::Kind::Number).and_then(
                    |v| {
                        if v > 0.0 && v <= 1e6 {
                            Ok(v)
                        } else {
                            bail!(InputError(format!(
                                "--pulses-per-rev {}: must be positive and at most 1e6",
                                self.pulses_per_rev
                            )))
                        }
                    },
                ),
            );
            if self.exact_speed {
                pr.push("--exact-speed: needs --speed, not --tacho");
            }
            pulses.map(|pulses| SpeedArg::Tacho {
                channel: ch.clone(),
                pulses,
                shaft: match self.tacho_shaft {
                    ShaftArg::Sun => TachoShaft::Sun,
                    ShaftArg::Carrier => TachoShaft::Carrier,
                },
            })
        } else {
            let given = match &self.speed {
                Some(t) if t.contains("..") => pr
                    .take(parse_range("speed", t, units::Kind::Speed))
                    .map(|(lo, hi)| (lo * TO_RPM, hi * TO_RPM, true)),
                Some(t) => pr
                    .take(parse_value("speed", t, units::Kind::Speed))
                    .map(|v| (v * TO_RPM, v * TO_RPM, false)),
                None => match loaded.settings.speed {
                    Some(Speed::Constant { sun }) => Some((sun * TO_RPM, sun * TO_RPM, false)),
                    Some(Speed::Range { min, max }) => Some((min * TO_RPM, max * TO_RPM, true)),
                    None => {
                        pr.push("no speed: give --speed (e.g. --speed 1500rpm), --tacho CHANNEL, or [operating] speed in the file");
                        None
                    }
                },
            };
            match given {
                Some((lo, hi, _)) if lo.is_nan() || lo <= 0.0 => {
                    pr.push(format!(
                        "--speed: the sun speed must be positive, got {lo} rpm{}",
                        if hi != lo {
                            format!(" to {hi} rpm")
                        } else {
                            String::new()
                        }
                    ));
                    None
                }
                Some((lo, hi, range)) if range => {
                    if self.exact_speed {
                        pr.push("--exact-speed: needs one speed, not a range");
                    }
                    Some(SpeedArg::Search(lo, hi))
                }
                Some((v, _, _)) if self.exact_speed => Some(SpeedArg::Exact(v)),
                Some((v, _, _)) => Some(SpeedArg::Search(0.8 * v, 1.2 * v)),
                None => None,
            }
        };
        pr.push_some(self.out.problem());
        pr.finish("diagnose options", false)?;
        let (Some(speed), Some(harmonics)) = (speed, harmonics) else {
            bail!(InputError("--speed, --harmonics: missing".into()));
        };
        Ok(Checked {
            speed,
            sample_rate,
            harmonics,
        })
    }
}

/// The acceleration column of the signal.csv `epicycle simulate` writes.
const SIMULATED_COLUMN: &str = "acceleration_m_per_s2";

/// Reads a recording and picks the channel and the tacho channel.
fn read(
    path: &Path,
    c: &Checked,
    channel: Option<&str>,
) -> Result<(Recording, Vec<f64>, Option<Vec<f64>>)> {
    let rec =
        recording::read_recording(path, c.sample_rate).map_err(|e| InputError(e.to_string()))?;
    let channel = channel.unwrap_or(if rec.names.iter().any(|n| n == SIMULATED_COLUMN) {
        SIMULATED_COLUMN
    } else {
        "1"
    });
    let mut pr = Problems::default();
    let x = pr.take(
        rec.channel(channel)
            .map(|x| x.to_vec())
            .map_err(|e| InputError(format!("--channel {channel}: {e}")).into()),
    );
    let tacho = match &c.speed {
        SpeedArg::Tacho { channel: t, .. } => pr.take(
            rec.channel(t)
                .map(|x| x.to_vec())
                .map_err(|e| InputError(format!("--tacho {t}: {e}")).into()),
        ),
        _ => None,
    };
    pr.finish(&format!("recording {}", path.display()), false)?;
    let Some(x) = x else {
        bail!(InputError("--channel: missing".into()));
    };
    Ok((rec, x, tacho))
}

/// Diagnoses one recording.
fn run(
    loaded: &Loaded,
    c: &Checked,
    path: &Path,
    channel: Option<&str>,
    baseline: Option<&Diagnosis>,
) -> Result<(Recording, Diagnosis)> {
    let (rec, x, tacho) = read(path, c, channel)?;
    let speed = match &c.speed {
        SpeedArg::Exact(rpm) => SpeedInput::Exact { sun_hz: rpm / 60.0 },
        SpeedArg::Search(lo, hi) => SpeedInput::Estimate {
            low_hz: lo / 60.0,
            high_hz: hi / 60.0,
        },
        SpeedArg::Tacho { pulses, shaft, .. } => SpeedInput::Tacho {
            signal: tacho.as_deref().unwrap_or(&[]),
            pulses_per_rev: *pulses,
            shaft: *shaft,
        },
    };
    let settings = DiagnoseSettings {
        phasing: loaded.settings.mesh_variation.phasing,
        mesh_harmonics: c.harmonics,
    };
    let d = diagnose::diagnose(
        &loaded.gearbox,
        &x,
        rec.sample_rate,
        speed,
        &settings,
        baseline,
    )
    .map_err(|e| InputError(format!("{}: {e}", path.display())))?;
    Ok((rec, d))
}

/// Runs `epicycle diagnose`.
pub(crate) fn exec(args: DiagnoseArgs) -> Result<()> {
    let loaded = args.input.load()?;
    let c = args.checked(&loaded)?;
    let base = match &args.baseline {
        Some(b) => Some(run(&loaded, &c, b, args.channel.as_deref(), None)?.1),
        None => None,
    };
    let (rec, d) = run(
        &loaded,
        &c,
        &args.signal,
        args.channel.as_deref(),
        base.as_ref(),
    )?;
    let model = Model::new(&loaded.gearbox, loaded.settings.model);
    let p = Provenance::new(&loaded.gearbox.name, &loaded.source, &model);
    let source = format!(
        "{} ({}, channel {}{})",
        args.signal.display(),
        rec.detail,
        args.channel.as_deref().unwrap_or("default"),
        args.baseline
            .as_ref()
            .map(|b| format!("; baseline {}", b.display()))
            .unwrap_or_default()
    );
    let dir = &args.out.output_dir;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let files = odiag::write_all(dir, &p, &source, &d)
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", dir.display()))?;
    let figures = epicycle_report::diagnosis::figures(&d);
    let mut written: Vec<String> = files;
    for (name, plot) in figures {
        let png = plot
            .png((1000, 560))
            .map_err(|e| anyhow::anyhow!("figure {name}: {e}"))?;
        let path = dir.join(format!("{name}.png"));
        std::fs::write(&path, png).with_context(|| format!("cannot write {}", path.display()))?;
        written.push(format!("{name}.png"));
    }
    print!("{}", odiag::verdict_table(&p, &source, &d));
    args.quiet.note(format_args!(
        "wrote {} files to {}: {}",
        written.len(),
        dir.display(),
        written.join(", ")
    ));
    Ok(())
}

/// The diagnosis `epicycle report --signal FILE` shows: the recording's default channel,
/// at the sun speed `rpm` taken as exact (`exact`) or estimated within +-20 % of it;
/// with the recording's description.
pub(crate) fn for_report(
    loaded: &Loaded,
    path: &Path,
    rpm: f64,
    exact: bool,
) -> Result<(String, Diagnosis)> {
    let c = Checked {
        speed: if exact {
            SpeedArg::Exact(rpm)
        } else {
            SpeedArg::Search(0.8 * rpm, 1.2 * rpm)
        },
        sample_rate: None,
        harmonics: 3,
    };
    let (rec, d) = run(loaded, &c, path, None, None)
        .map_err(|e| InputError(format!("--signal {}: {e:#}", path.display())))?;
    Ok((format!("{} ({})", path.display(), rec.detail), d))
}
