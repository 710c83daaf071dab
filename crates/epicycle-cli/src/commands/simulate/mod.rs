//! `epicycle simulate`: the accelerometer signal on the ring housing, its analyses written
//! into a folder, and the strongest peaks.

mod files;
mod settings;

use anyhow::Result;
use clap::{Args, ValueEnum};
use epicycle_core::simulate::{self, analysis, SpeedProfile};

use crate::error::InputError;
use crate::options::{Faults, Input, OutputDir, Quiet, SunSpeed};

/// The damping models.
#[derive(Clone, Copy, ValueEnum)]
enum DampingArg {
    Modal,
    Rayleigh,
}

/// The planet-pass windows.
#[derive(Clone, Copy, ValueEnum)]
enum WindowArg {
    Gaussian,
    Hann,
    Distance,
}

/// The options of `epicycle simulate`.
#[derive(Args)]
#[command(mut_arg("speed", |a| a
    .help("Constant sun speed (default: the file's operating speed)")
    .conflicts_with("run_up")))]
#[command(mut_arg("output_dir", |a| a.default_value("simulation")))]
pub(crate) struct SimulateArgs {
    #[command(flatten)]
    input: Input,
    /// Duration (default: the file's [simulation] duration, or 1 s).
    #[arg(long, allow_hyphen_values = true)]
    duration: Option<String>,
    /// Output sample rate (default: the file's, or 51.2 kHz).
    #[arg(long, allow_hyphen_values = true)]
    sample_rate: Option<String>,
    #[command(flatten)]
    speed: SunSpeed,
    /// A linear run-up of the sun speed over the duration, e.g. 500rpm..3000rpm.
    #[arg(long, allow_hyphen_values = true)]
    run_up: Option<String>,
    /// Input torque on the sun (default: the file's, or 100 N m).
    #[arg(long, allow_hyphen_values = true)]
    torque: Option<String>,
    #[command(flatten)]
    fault: Faults,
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
    /// Sensor angle on the ring housing (default: the file's, or 0 deg); a comma-separated
    /// list (`0deg,90deg`) places more sensors, the first the main one (spectra, peaks,
    /// WAV), every one a column of signal.csv.
    #[arg(long, allow_hyphen_values = true)]
    sensor_angle: Option<String>,
    /// How the sensor hears each planet as it passes: gaussian, hann (zero beyond its
    /// width) or distance (falling with the chord to the planet) (default: the file's, or
    /// gaussian).
    #[arg(long, value_enum)]
    sensor_window: Option<WindowArg>,
    /// Width of the planet-pass window (default: the file's, or a quarter of the planet
    /// spacing; half of it for hann).
    #[arg(long, allow_hyphen_values = true)]
    sensor_width: Option<String>,
    #[command(flatten)]
    out: OutputDir,
    /// Number of spectrum peaks to list.
    #[arg(long, default_value = "15", allow_hyphen_values = true)]
    peaks: String,
    /// Tooth contact loss: a mesh transmits force only while its flanks touch (in
    /// compression), so that a resonance driven hard enough makes the teeth separate.
    #[arg(long)]
    contact: bool,
    /// With --contact: the back flanks meet after this separation (e.g. 50um); without it
    /// they never do.
    #[arg(long, allow_hyphen_values = true)]
    backlash: Option<String>,
    /// Radial clearance of every planet bearing (e.g. 20um): the planet's centre moves
    /// freely that far from its pin's centre (half the bearing's diametral internal
    /// clearance) before the bearing carries load; the run starts with each planet pressed
    /// onto its pin by the load. Not with the torsional model.
    #[arg(long, allow_hyphen_values = true)]
    bearing_clearance: Option<String>,
    /// Unloaded transmission error, each mesh in its own mesh phase: of every mesh, the
    /// peak at the mesh frequency (e.g. 2um) or the peaks at mesh harmonics 1, 2, ...
    /// (2um,0.5um); or, repeated, of each kind of mesh (sun-planet:2um,
    /// ring-planet:3um,1um); and beside either a planet's own (planet-2:4um,
    /// planet-2/ring-planet:4um).
    #[arg(long, allow_hyphen_values = true)]
    transmission_error: Vec<String>,
    #[command(flatten)]
    quiet: Quiet,
}

/// Runs `epicycle simulate`.
pub(crate) fn exec(args: SimulateArgs) -> Result<()> {
    let loaded = args.input.load()?;
    let g = &loaded.gearbox;
    let a = &loaded.settings;
    let (settings, peaks) = settings::checked(&args, &loaded)?;
    let bar = args.quiet.bar(1000, "{msg} [{bar:40}] {percent}% ({eta})");
    bar.set_message("simulating");
    let sim = simulate::simulate(g, a, &settings, &|f| {
        bar.set_position((f.clamp(0.0, 1.0) * 1000.0) as u64)
    })
    .map_err(|e| match e {
        epicycle_core::AnalysisError::Invalid(i) => anyhow::Error::new(InputError(i.to_string())),
        other => anyhow::Error::new(other),
    })?;
    bar.finish_and_clear();
    // Every analysis is computed and checked finite before any file is written.
    let run_up = matches!(settings.speed, SpeedProfile::RunUp { .. });
    let analyses = analysis::analyse(&sim, run_up)?;
    let run = files::Run {
        loaded: &loaded,
        settings: &settings,
        sim: &sim,
        analyses: &analyses,
    };
    run.write(&args.out.output_dir, peaks, &args.quiet)
}
