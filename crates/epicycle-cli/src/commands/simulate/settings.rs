//! The settings of a simulation: each from its flag, else the file's `[simulation]`
//! value, else the default; every problem of them reported at once, named by where the
//! value came from.

use anyhow::Result;
use epicycle_core::simulate::{
    self, analysis, Damping, PassWindow, SimulationSettings, SpeedProfile,
};
use epicycle_io::output::signals;
use epicycle_io::{units, Loaded};

use super::{DampingArg, SimulateArgs, WindowArg};
use crate::error::Problems;
use crate::parse::{
    backlash_flag, bearing_clearance_flag, parse_count, parse_usize, parse_value, speed_range,
    transmission_error_flag,
};

/// Where a setting came from: `name` is what an error about it calls it; a rule about a
/// value that did not `parse` is left out (its own error stands).
struct Source {
    name: String,
    parsed: bool,
}

impl Source {
    /// The source of a setting from `--flag TEXT`, else the file's `simulation.KEY`, else
    /// the default.
    fn of(flag: &str, text: &Option<String>, key: &str, in_file: bool) -> Source {
        Source {
            name: match (text, in_file) {
                (Some(t), _) => format!("--{flag} {t}"),
                (None, true) => format!("simulation.{key} (the file)"),
                (None, false) => format!("--{flag} (default)"),
            },
            parsed: true,
        }
    }
}

/// The sources of the settings the core's rules speak of.
struct Sources {
    duration: Source,
    rate: Source,
    steps: Source,
    speed: Source,
    torque: Source,
    snr: Source,
    angle: Source,
    width: Source,
    transmission_error: Source,
    backlash: Source,
    bearing_clearance: Source,
}

impl Sources {
    /// The source of the setting at `path` in the core's errors.
    fn of_path(&self, path: &str) -> Option<&Source> {
        match path {
            "duration" => Some(&self.duration),
            "sample_rate" => Some(&self.rate),
            "steps_per_sample" => Some(&self.steps),
            "speed" => Some(&self.speed),
            "torque" => Some(&self.torque),
            "snr" => Some(&self.snr),
            "sensor_angle" => Some(&self.angle),
            "sensor_width" => Some(&self.width),
            "backlash" => Some(&self.backlash),
            "bearing_clearance" => Some(&self.bearing_clearance),
            // (`transmission_error` or, with several peaks, `transmission_error[l]`.)
            p if p.starts_with("transmission_error") => Some(&self.transmission_error),
            _ => None,
        }
    }
}

/// A value with units from `--flag TEXT`, else the file's, else `default`, with its
/// source; a flag that does not parse keeps its problem and gives `default`.
fn pick(
    pr: &mut Problems,
    (flag, key): (&str, &str),
    text: &Option<String>,
    kind: units::Kind,
    from_file: Option<f64>,
    default: f64,
) -> (f64, Source) {
    let mut src = Source::of(flag, text, key, from_file.is_some());
    let v = match text {
        Some(t) => pr.take(parse_value(flag, t, kind)).unwrap_or_else(|| {
            src.parsed = false;
            default
        }),
        None => from_file.unwrap_or(default),
    };
    (v, src)
}

/// The speed profile: `--run-up`, `--speed`, the file's run-up or its operating speed.
fn profile(
    args: &SimulateArgs,
    loaded: &Loaded,
    pr: &mut Problems,
) -> (Option<SpeedProfile>, Source) {
    let a = &loaded.settings;
    let speed = &args.speed.speed;
    let file_run_up = speed
        .is_none()
        .then_some(loaded.simulation.run_up_rpm)
        .flatten();
    let mut src = Source {
        name: match (&args.run_up, speed, file_run_up, a.speed) {
            (Some(r), _, _, _) => format!("--run-up {r}"),
            (None, Some(t), _, _) => format!("--speed {t}"),
            (None, None, Some(_), _) => "simulation.run_up (the file)".into(),
            _ => "operatina.speed (the file)".into(),
        },
        parsed: true,
    };
    let profile = match (&args.run_up, file_run_up) {
        (Some(r), _) => pr
            .take(speed_range("run-up", r))
            .map(|(a, b)| SpeedProfile::RunUp {
                // As before TO_RPM: the same rounding, so a run-up does not move.
                from_rpm: a * 60.0 / std::f64::consts::TAU,
                to_rpm: b * 60.0 / std::f64::consts::TAU,
            }),
        (None, Some((from_rpm, to_rpm))) => Some(SpeedProfile::RunUp { from_rpm, to_rpm }),
        (None, None) => pr
            .take(args.speed.rpm(a.speed))
            .map(|sun_rpm| SpeedProfile::Constant { sun_rpm }),
    };
    src.parsed = profile.is_some();
    (profile, src)
}

/// The settings and the number of peaks to list, checked: the options', the core's
/// rules and the output files' limits, all reported at once.
pub(super) fn checked(args: &SimulateArgs, loaded: &Loaded) -> Result<(SimulationSettings, usize)> {
    let mut pr = Problems::default();
    let (settings, sources, peaks) = gather(args, loaded, &mut pr);
    let fault_name = args.fault.source_name(loaded.simulation.faults.len());
    pr.push_some(args.out.problem());
    core_rules(
        &loaded.gearbox,
        &loaded.settings,
        &settings,
        &sources,
        fault_name,
        &mut pr,
    )?;
    file_limits(&settings, &sources, &mut pr);
    pr.finish("simulation options", true)?;
    Ok((settings, peaks))
}

/// The values with units, each with its source.
struct Measured {
    duration: (f64, Source),
    rate: (f64, Source),
    torque: (f64, Source),
    angle: (f64, Source),
    extra: Vec<f64>,
    width: (f64, Source),
    snr: (Option<f64>, Source),
}

/// The duration, sample rate, torque, sensor angle and noise the options and the file
/// give; the problems of the options are kept in `pr`.
fn measured(args: &SimulateArgs, loaded: &Loaded, pr: &mut Problems) -> Measured {
    use units::Kind;
    let file = &loaded.simulation;
    let duration = pick(
        pr,
        ("duration", "duration"),
        &args.duration,
        Kind::Time,
        file.duration,
        1.0,
    );
    let rate = pick(
        pr,
        ("sample-rate", "sample_rate"),
        &args.sample_rate,
        Kind::Frequency,
        file.sample_rate,
        51_200.0,
    );
    let torque = pick(
        pr,
        ("torque", "torque"),
        &args.torque,
        Kind::Torque,
        file.torque,
        100.0,
    );
    // `--sensor-angle A[,B,...]`: the main sensor, then the further ones.
    let mut parts = args
        .sensor_angle
        .as_deref()
        .map(|t| {
            t.split(',')
                .map(|s| s.trim().to_string())
                .collect::<Vec<_>>()
        })
        .unwrap_or_default()
        .into_iter();
    let first = parts.next();
    let angle = pick(
        pr,
        ("sensor-angle", "sensor_angle"),
        &first,
        Kind::Angle,
        file.sensor_angle,
        0.0,
    );
    let extra: Vec<f64> = if args.sensor_angle.is_some() {
        parts
            .filter_map(|t| pr.take(parse_value("sensor-angle", &t, Kind::Angle)))
            .collect()
    } else {
        file.extra_sensor_angles.clone()
    };
    let width = pick(
        pr,
        ("sensor-width", "sensor_width"),
        &args.sensor_width,
        Kind::Angle,
        file.sensor_width,
        0.0,
    );
    let mut snr_src = Source::of("snr", &args.snr, "snr_db", file.snr_db.is_some());
    let snr = match &args.snr {
        Some(t) => {
            let v = pr.take(parse_value("snr", t, Kind::Number));
            snr_src.parsed = v.is_some();
            v
        }
        None => file.snr_db,
    };
    Measured {
        duration,
        rate,
        torque,
        angle,
        extra,
        width,
        snr: (snr, snr_src),
    }
}

/// The settings the options and the file give, and their sources; the problems of the
/// options are kept in `pr`.
fn gather(
    args: &SimulateArgs,
    loaded: &Loaded,
    pr: &mut Problems,
) -> (SimulationSettings, Sources, usize) {
    let file = &loaded.simulation;
    let m = measured(args, loaded, pr);
    let seed = match &args.seed {
        Some(t) => pr.take(parse_count("seed", t, 0, u64::MAX)),
        None => file.seed,
    }
    .unwrap_or(1);
    let steps_text = Some(args.steps_per_sample.clone());
    let mut steps_src = Source::of("steps-per-sample", &steps_text, "", false);
    let steps = pr
        .take(parse_usize(
            "steps-per-sample",
            &args.steps_per_sample,
            1,
            64,
        ))
        .unwrap_or_else(|| {
            steps_src.parsed = false;
            1
        });
    let peaks = pr
        .take(parse_usize("peaks", &args.peaks, 0, usize::MAX))
        .unwrap_or(0);
    let rayleigh = match args.damping {
        Some(d) => matches!(d, DampingArg::Rayleigh),
        None => file.rayleigh == Some(true),
    };
    // The flags, else the file's `[simulation]` contact, backlash and transmission error.
    let contact = args.contact || file.contact == Some(true);
    let flag_backlash = backlash_flag(pr, contact, args.backlash.as_deref());
    // (A flag that did not parse keeps its own error; the core's rule is then left out.)
    let backlash_source = Source {
        parsed: flag_backlash.is_some(),
        ..Source::of(
            "backlash",
            &args.backlash,
            "backlash",
            file.backlash.is_some(),
        )
    };
    let backlash = flag_backlash.flatten().or(file.backlash);
    // (The bearings' clearance needs no contact loss in the meshes.)
    let flag_clearance = bearing_clearance_flag(pr, true, args.bearing_clearance.as_deref());
    let clearance_source = Source {
        parsed: flag_clearance.is_some(),
        ..Source::of(
            "bearing-clearance",
            &args.bearing_clearance,
            "bearing_clearance",
            file.bearing_clearance.is_some(),
        )
    };
    let bearing_clearance = flag_clearance.flatten().or(file.bearing_clearance);
    let transmission_error = if args.transmission_error.is_empty() {
        file.transmission_error.clone()
    } else {
        transmission_error_flag(pr, &args.transmission_error).unwrap_or_default()
    };
    let (profile, speed_src) = profile(args, loaded, pr);
    let faults = args.fault.with_file(&loaded.gearbox, &file.faults, pr);
    let settings = SimulationSettings {
        duration: m.duration.0,
        sample_rate: m.rate.0,
        steps_per_sample: steps,
        // A placeholder when the speed is missing: its own error is reported, and
        // the rules about the speed are not.
        speed: profile.unwrap_or(SpeedProfile::Constant { sun_rpm: 1500.0 }),
        input_torque: m.torque.0,
        damping: if rayleigh {
            Damping::Rayleigh
        } else {
            Damping::Modal
        },
        faults,
        snr_db: m.snr.0,
        seed,
        sensor_angle: m.angle.0,
        sensor_width: m.width.0,
        sensor_window: match args.sensor_window {
            Some(WindowArg::Gaussian) => PassWindow::Gaussian,
            Some(WindowArg::Hann) => PassWindow::Hann,
            Some(WindowArg::Distance) => PassWindow::Distance,
            None => file.sensor_window.unwrap_or_default(),
        },
        housing: file.housing_modes(&loaded.gearbox),
        ring_modes: file.ring_modes.clone(),
        extra_sensor_angles: m.extra.clone(),
        keep_coordinates: false,
        contact: contact.then_some(epicycle_core::response::nonlinear::Contact { backlash }),
        bearing_clearance,
        transmission_error,
    };
    let sources = Sources {
        duration: m.duration.1,
        rate: m.rate.1,
        steps: steps_src,
        speed: speed_src,
        torque: m.torque.1,
        snr: m.snr.1,
        angle: m.angle.1,
        width: m.width.1,
        transmission_error: Source::of(
            "transmission-error",
            &(!args.transmission_error.is_empty())
                .then(|| args.transmission_error.join(" --transmission-error ")),
            "transmission_error",
            !file.transmission_error.is_zero(),
        ),
        backlash: backlash_source,
        bearing_clearance: clearance_source,
    };
    (settings, sources, peaks)
}

/// The rules of the core, with the settings' names turned into the flags (or file keys)
/// they came from; rules about a value that did not parse are left out (its own error
/// stands).
fn core_rules(
    g: &epicycle_core::Gearbox,
    a: &epicycle_core::AnalysisSettings,
    settings: &SimulationSettings,
    sources: &Sources,
    fault_name: &str,
    pr: &mut Problems,
) -> Result<()> {
    let errors = match simulate::check(g, a, settings) {
        Ok(()) => return Ok(()),
        Err(epicycle_core::AnalysisError::Invalid(i)) => i.errors,
        Err(other) => return Err(anyhow::Error::new(other)),
    };
    let rate = &sources.rate;
    for e in errors {
        // The run's length and rate together (samples, steps, memory).
        let both = e.path == "duration" && e.value.contains(" at ");
        match (sources.of_path(&e.path), e.path.as_str()) {
            (Some(s), _) if !s.parsed || (both && !rate.parsed) => {}
            (Some(s), _) if both => pr.push(format!(
                "{}, {}: {}, got {}",
                s.name, rate.name, e.rule, e.value
            )),
            // (Which list of the transmission error, and which peak.)
            (Some(s), p) if p.starts_with("transmission_error") && p != "transmission_error" => {
                pr.push(format!("{} ({p}): {}, got {}", s.name, e.rule, e.value))
            }
            (Some(s), _) => pr.push(format!("{}: {}, got {}", s.name, e.rule, e.value)),
            (None, "fault") => pr.push(format!("{fault_name}: {}, got {}", e.rule, e.value)),
            (None, p) if p.starts_with("sensor_angles") => pr.push(format!(
                "{} (sensor {}): {}, got {}",
                sources.angle.name,
                p.trim_start_matches("sensor_angles[")
                    .trim_end_matches(']')
                    .parse::<usize>()
                    .map_or(0, |i| i + 1),
                e.rule,
                e.value
            )),
            (None, p) if p == "housing" || p.starts_with("housing.") => pr.push(format!(
                "simulation.{p} (the file): {}, got {}",
                e.rule, e.value
            )),
            (None, p) if p.starts_with("housing[") => pr.push(format!(
                "simulation.{p} (the file): {}, got {}",
                e.rule, e.value
            )),
            (None, _) => pr.push(e.to_string()),
        }
    }
    Ok(())
}

/// The files' own limits: the WAV header holds a whole number of Hz (its other limits are
/// far beyond the memory limit, checked again when it is written), and an order spectrum
/// needs two angular samples.
fn file_limits(settings: &SimulationSettings, sources: &Sources, pr: &mut Problems) {
    let fs = settings.sample_rate;
    let rate = &sources.rate;
    if rate.parsed && fs.is_finite() && fs >= 1.0 {
        if signals::wav_problem(fs.round(), 0).is_none() {
            if signals::wav_problem(fs, 0).is_some() {
                pr.push(format!(
                    "{}: must be a whole number of Hz (the WAV header needs one), got {fs} Hz",
                    rate.name
                ));
            }
        } else if let Some(why) = signals::wav_problem(fs.round(), 0) {
            pr.push(format!("{}: {why}", rate.name));
        }
    }
    let run_up = matches!(settings.speed, SpeedProfile::RunUp { .. });
    if run_up && sources.speed.parsed && sources.duration.parsed {
        let revs = settings.sun_revolutions();
        let need = 2.0 / analysis::ORDER_SAMPLES_PER_REV as f64;
        if revs.is_nan() || revs < need {
            pr.push(format!(
                "{}: the run-up turns the sun {} revolutions in the duration; the order spectrum needs at least {need}",
                sources.speed.name, revs
            ));
        }
    }
}
