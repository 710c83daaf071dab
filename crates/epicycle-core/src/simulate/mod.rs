//! Time-domain simulation: the vibration an accelerometer on the ring housing measures,
//! healthy and faulty.
//!
//! `M x'' + C x' + K(t) x = F(t)` is integrated by [`newmark`] on the full model. `K(t)`
//! carries the mesh stiffness of [`crate::stiffness`] at the mesh phase reached by the
//! speed profile (constant, or a linear run-up: the mesh phase follows the speed). `F` is
//! an input torque on the sun and the load torque on the carrier that balances it (so no
//! rigid-body mode is driven), plus the impulses of planet-bearing defects. The motion
//! starts from the static deflection under that load.
//!
//! Sensor: the ring-planet mesh forces `k_rp,i(t) d_rp,i(t)` reach an accelerometer at
//! angle `theta_s` on the ring housing through the planet-pass path: a Gaussian window of
//! the angle between planet i (`psi_i` plus the carrier angle) and the sensor, width
//! `sigma`. The acceleration is that weighted force over the ring mass (the housing's
//! effective mass), m/s², plus white measurement noise at a given signal-to-noise ratio.
//!
//! Damping: modal (`C = M Phi diag(2 zeta omega) Phi^T M` over the elastic modes) or
//! Rayleigh (`C = a M + b K0` with `zeta` at the lowest and highest elastic frequency).

// Index loops read as the formulas in the dense assembly below.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod newmark;
mod rng;

use serde::Serialize;

use crate::error::{AnalysisError, FieldError, InvalidGearbox};
use crate::gearbox::{BearingGeometry, Gearbox};
use crate::geometry::Kinematics;
use crate::modal::{self, ModeClass};
use crate::model::{Component, Model};
use crate::stiffness::{Damage, DamagedGear};

pub use newmark::Newmark;

/// The memory one simulation may take with the analyses of its signal
/// ([`SimulationSettings::memory_bytes`]): 4 GiB. A longer run or a higher sample rate is
/// refused up front, naming the memory it would need.
pub const MEMORY_LIMIT_BYTES: f64 = 4.0 * 1024.0 * 1024.0 * 1024.0;

/// The signal-to-noise ratios accepted, dB. Below -100 dB the noise buries every line
/// even in the longest run (the processing gain of 2e8 samples is 83 dB); above 300 dB
/// the noise is below the rounding of the signal in double precision.
pub const SNR_RANGE_DB: (f64, f64) = (-100.0, 300.0);

/// Integration steps of one run, at most.
pub const MAX_STEPS: f64 = 2e8;

/// Longest run, s.
pub const MAX_DURATION_S: f64 = 3600.0;

/// A number for a message: plain when it reads well, in exponent form when it is very
/// large or very small.
pub(crate) fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A derived number for a message, to four significant digits.
pub(crate) fn sig(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        format!("{v}")
    } else if (1e-3..1e6).contains(&v.abs()) {
        let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.3e}")
    }
}

/// A size in bytes for a message: `12.3 GB`, `640 MB`.
pub fn bytes_text(b: f64) -> String {
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else {
        format!("{:.0} MB", (b / 1e6).max(1.0))
    }
}

/// The largest mesh deflection the linear model is run to: the smallest module of the
/// gears, m (at a deflection of one module the teeth would have moved through half their
/// working depth).
pub fn deflection_limit(g: &Gearbox) -> f64 {
    g.sun.module().min(g.planet.module()).min(g.ring.module())
}

const TAU: f64 = std::f64::consts::TAU;

/// Stiffness states whose one-step maps are kept (in phase, a healthy gearbox has three or
/// four; a damaged tooth multiplies them by the damaged gear's period).
const MAX_CACHED_STATES: usize = 512;

/// Where a planet bearing is damaged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BearingLocation {
    /// Outer race (turns with the planet): impacts at BPFO, modulated once per planet
    /// revolution relative to the carrier as the defect passes the load zone.
    OuterRace,
    /// Inner race (the carrier pin, fixed to the load zone): impacts at BPFI, unmodulated.
    InnerRace,
    /// A rolling element: impacts at twice BSF (it strikes both races), modulated at the
    /// cage speed relative to the pin (the load zone).
    RollingElement,
}

impl BearingLocation {
    /// The fault kind as written on the command line (`bearing-outer`, `bearing-inner`,
    /// `bearing-roller`).
    pub fn kind(self) -> &'static str {
        match self {
            BearingLocation::OuterRace => "bearing-outer",
            BearingLocation::InnerRace => "bearing-inner",
            BearingLocation::RollingElement => "bearing-roller",
        }
    }

    /// Impact frequency and load-zone modulation frequency per unit relative race speed
    /// `f_r` ([`crate::frequencies::bearing_defects`]): outer race BPFO modulated once per
    /// relative revolution; inner race (the pin, fixed to the load) BPFI unmodulated;
    /// rolling element 2 BSF modulated at the cage speed relative to the pin.
    pub fn orders(self, b: &BearingGeometry) -> (f64, f64) {
        let d = crate::frequencies::bearing_defects(b, 1.0);
        match self {
            BearingLocation::OuterRace => (d.bpfo_hz, 1.0),
            BearingLocation::InnerRace => (d.bpfi_hz, 0.0),
            BearingLocation::RollingElement => (2.0 * d.bsf_hz, d.cage_rel_pin_hz),
        }
    }

    /// Name in outputs.
    pub fn name(self) -> &'static str {
        match self {
            BearingLocation::OuterRace => "outer race",
            BearingLocation::InnerRace => "inner race",
            BearingLocation::RollingElement => "rolling element",
        }
    }
}

/// A fault to simulate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Fault {
    /// A damaged tooth (reduced mesh stiffness window; see [`crate::stiffness::Damage`]).
    Tooth(Damage),
    /// A local defect in the bearing of planet `planet` (from 0).
    Bearing {
        /// Planet index, from 0.
        planet: usize,
        /// Where the defect is.
        location: BearingLocation,
        /// Impulse force, N, applied for one integration step along the bearing's radial
        /// deflection.
        force: f64,
        /// Random slip: each interval between impacts varies uniformly by +- this fraction.
        slip: f64,
    },
}

/// The speed of the sun (input) over the simulation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum SpeedProfile {
    /// Constant speed, rpm.
    Constant {
        /// Sun speed, rpm.
        sun_rpm: f64,
    },
    /// A linear ramp over the whole duration, rpm.
    RunUp {
        /// Speed at t = 0, rpm.
        from_rpm: f64,
        /// Speed at the end, rpm.
        to_rpm: f64,
    },
}

impl SpeedProfile {
    /// Sun speed at time `t` of a run of `duration`, rpm.
    pub fn rpm(&self, t: f64, duration: f64) -> f64 {
        match *self {
            SpeedProfile::Constant { sun_rpm } => sun_rpm,
            SpeedProfile::RunUp { from_rpm, to_rpm } => {
                from_rpm + (to_rpm - from_rpm) * t / duration
            }
        }
    }

    /// Sun revolutions completed at time `t`.
    pub fn revolutions(&self, t: f64, duration: f64) -> f64 {
        match *self {
            SpeedProfile::Constant { sun_rpm } => sun_rpm / 60.0 * t,
            SpeedProfile::RunUp { from_rpm, to_rpm } => {
                (from_rpm * t + 0.5 * (to_rpm - from_rpm) * t * t / duration) / 60.0
            }
        }
    }

    /// The highest speed reached, rpm.
    pub fn max_rpm(&self) -> f64 {
        match *self {
            SpeedProfile::Constant { sun_rpm } => sun_rpm,
            SpeedProfile::RunUp { from_rpm, to_rpm } => from_rpm.max(to_rpm),
        }
    }
}

/// How damping enters the simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Damping {
    /// Modal damping ratio on every elastic mode.
    Modal,
    /// Rayleigh damping with the ratio met at the lowest and highest elastic frequency.
    Rayleigh,
}

/// Settings of a simulation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulationSettings {
    /// Duration, s.
    pub duration: f64,
    /// Output sample rate, Hz.
    pub sample_rate: f64,
    /// Integration steps per output sample (the step is tied to the sample rate).
    pub steps_per_sample: usize,
    /// Sun speed profile.
    pub speed: SpeedProfile,
    /// Input torque on the sun, N m, acting in the direction that presses the teeth
    /// together (the carrier carries the balancing load).
    pub input_torque: f64,
    /// Damping model (the ratio is the gearbox's `damping_ratio`).
    pub damping: Damping,
    /// Faults.
    pub faults: Vec<Fault>,
    /// Signal-to-noise ratio of the measurement noise, dB (none: no noise).
    pub snr_db: Option<f64>,
    /// Seed of the noise and slip generator.
    pub seed: u64,
    /// Sensor position on the ring, rad.
    pub sensor_angle: f64,
    /// Width (standard deviation) of the planet-pass window, rad.
    pub sensor_width: f64,
    /// Keep every coordinate's displacement at every sample.
    pub keep_coordinates: bool,
}

impl SimulationSettings {
    /// Defaults for a constant speed: 1 s at 51.2 kHz, 100 N m, modal damping, no faults,
    /// no noise, sensor at 0 rad with a window of 2 pi / (4 n) for n planets (set later).
    pub fn new(sun_rpm: f64) -> Self {
        SimulationSettings {
            duration: 1.0,
            sample_rate: 51_200.0,
            steps_per_sample: 1,
            speed: SpeedProfile::Constant { sun_rpm },
            input_torque: 100.0,
            damping: Damping::Modal,
            faults: Vec::new(),
            snr_db: None,
            seed: 1,
            sensor_angle: 0.0,
            sensor_width: 0.0,
            keep_coordinates: false,
        }
    }

    /// Output samples of the run, `round(duration * sample_rate)`, as a float (a huge
    /// product stays a number instead of wrapping).
    pub fn sample_count(&self) -> f64 {
        (self.duration * self.sample_rate).round()
    }

    /// Integration steps of the run.
    pub fn step_count(&self) -> f64 {
        self.sample_count() * self.steps_per_sample as f64
    }

    /// Sun revolutions over the run.
    pub fn sun_revolutions(&self) -> f64 {
        self.speed.revolutions(self.duration, self.duration)
    }

    /// Estimated peak memory, bytes, of [`simulate`] on `g` followed by
    /// [`analysis::analyse`] of its signal (what `epicycle simulate` keeps; the report and
    /// the Python package keep less). Per output sample: the time, speed, revolutions and
    /// both accelerations, one ring-planet mesh force per planet, every coordinate when
    /// kept, the signal with its mean removed, its spectrum, the envelope and its
    /// spectrum, the spectrogram and the FFT work space (sized for the worst case, a
    /// prime length); per order-spectrum point (run-up) the resampled signal and its
    /// spectrum; one time per bearing impact; and the one-step maps kept for a
    /// piecewise-constant stiffness. Measured against a counting allocator in
    /// `tests/simulate_limits.rs`.
    pub fn memory_bytes(&self, g: &Gearbox) -> f64 {
        let n = g.planet_count() as f64;
        let dof = Model::new(g).dof() as f64;
        let samples = self.sample_count().max(0.0);
        let series = 8.0 * (5.0 + n + if self.keep_coordinates { dof } else { 0.0 });
        let per_sample = series + analysis::BYTES_PER_SAMPLE;
        let order_points = match self.speed {
            SpeedProfile::RunUp { .. } => {
                self.sun_revolutions().abs() * analysis::ORDER_SAMPLES_PER_REV as f64
            }
            SpeedProfile::Constant { .. } => 0.0,
        };
        // Bearing impacts: at most one per fault and step, and about one per defect
        // period (at most 1.5 with the slip).
        let kin = Kinematics::of(g);
        let rel_revs = self.sun_revolutions().abs() * kin.planet_relative_per_sun;
        let impacts: f64 = self
            .faults
            .iter()
            .map(|f| match (f, g.bearing_geometry) {
                (Fault::Bearing { location, .. }, Some(b)) => {
                    (1.5 * rel_revs * location.orders(&b).0 + 1.0).min(self.step_count())
                }
                _ => 0.0,
            })
            .sum();
        // Vectors grow by doubling: twice the bytes of the impact times.
        let impact_bytes = 16.0 * impacts;
        let maps = MAX_CACHED_STATES as f64 * 8.0 * (3.0 * dof * dof + dof);
        samples * per_sample
            + order_points * analysis::BYTES_PER_ORDER_POINT
            + impact_bytes
            + maps
            + analysis::FIXED_BYTES
    }
}

/// A simulated run.
#[derive(Debug, Clone, Serialize)]
pub struct Simulation {
    /// Model that ran.
    pub model: String,
    /// Output sample rate, Hz.
    pub sample_rate: f64,
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// Sun speed at each sample, rpm.
    pub sun_rpm: Vec<f64>,
    /// Sun revolutions completed at each sample.
    pub sun_revolutions: Vec<f64>,
    /// The accelerometer signal with noise, m/s².
    pub acceleration: Vec<f64>,
    /// The same without noise, m/s².
    pub acceleration_clean: Vec<f64>,
    /// Ring-planet mesh force of each planet at each sample, N (`[planet][sample]`).
    pub ring_mesh_force: Vec<Vec<f64>>,
    /// Coordinates (`[coordinate][sample]`) when kept.
    pub coordinates: Option<Vec<Vec<f64>>>,
    /// Coordinate names.
    pub coordinate_names: Vec<String>,
    /// Times of the bearing-defect impacts, s.
    pub impacts_s: Vec<f64>,
    /// Integration step, s.
    pub step_s: f64,
    /// Highest natural frequency of the model, Hz.
    pub highest_natural_hz: f64,
    /// Static mesh deflection of the first sun-planet mesh under the load, m.
    pub static_sun_mesh_deflection_m: f64,
}

/// Checks simulation settings against the gearbox, all errors at once. The paths are
/// the settings' names (`duration`, `sample_rate`, `steps_per_sample`, `speed`, `torque`,
/// `snr`, `sensor_angle`, `sensor_width`, `fault`). [`check`] adds the rules that need the
/// static solution (the torque).
pub fn validate(
    g: &Gearbox,
    s: &SimulationSettings,
    highest_natural_hz: f64,
) -> Result<(), InvalidGearbox> {
    let e = settings_errors(g, s, highest_natural_hz);
    if e.is_empty() {
        Ok(())
    } else {
        Err(InvalidGearbox { errors: e })
    }
}

fn settings_errors(
    g: &Gearbox,
    s: &SimulationSettings,
    highest_natural_hz: f64,
) -> Vec<FieldError> {
    let mut e = Vec::new();
    let duration_ok = s.duration.is_finite() && s.duration > 0.0;
    let rate_ok = s.sample_rate.is_finite() && s.sample_rate > 0.0;
    if !duration_ok {
        e.push(FieldError::new(
            "duration",
            format!("{} s", num(s.duration)),
            "must be positive",
        ));
    } else if s.duration > MAX_DURATION_S {
        e.push(FieldError::new(
            "duration",
            format!("{} s", num(s.duration)),
            format!("at most {MAX_DURATION_S} s"),
        ));
    }
    if !rate_ok {
        e.push(FieldError::new(
            "sample_rate",
            format!("{} Hz", num(s.sample_rate)),
            "must be positive",
        ));
    } else if s.sample_rate < 2.0 * highest_natural_hz {
        e.push(FieldError::new(
            "sample_rate",
            format!("{} Hz", num(s.sample_rate)),
            format!("must be at least twice the highest natural frequency ({highest_natural_hz:.1} Hz), i.e. {:.0} Hz", 2.0 * highest_natural_hz),
        ));
    }
    let steps_ok = (1..=64).contains(&s.steps_per_sample);
    if !steps_ok {
        e.push(FieldError::new(
            "steps_per_sample",
            s.steps_per_sample.to_string(),
            "must be from 1 to 64",
        ));
    }
    if duration_ok && rate_ok && s.duration <= MAX_DURATION_S {
        let at = format!("{} s at {} Hz", num(s.duration), num(s.sample_rate));
        if s.sample_count() < 64.0 {
            e.push(FieldError::new(
                "duration",
                at.clone(),
                "must give at least 64 samples",
            ));
        }
        if steps_ok && s.step_count() > MAX_STEPS {
            e.push(FieldError::new(
                "duration",
                format!("{at} with {} steps per sample", s.steps_per_sample),
                format!(
                    "more than {MAX_STEPS:e} integration steps ({}): shorten the duration or lower the sample rate",
                    sig(s.step_count())
                ),
            ));
        }
        let need = s.memory_bytes(g);
        if need > MEMORY_LIMIT_BYTES {
            e.push(FieldError::new(
                "duration",
                at,
                format!(
                    "would need about {} of memory ({} samples), more than the limit of {}: shorten the duration or lower the sample rate",
                    bytes_text(need),
                    num(s.sample_count()),
                    bytes_text(MEMORY_LIMIT_BYTES)
                ),
            ));
        }
    }
    let speed_ok = match s.speed {
        SpeedProfile::Constant { sun_rpm } if !(sun_rpm.is_finite() && sun_rpm > 0.0) => {
            e.push(FieldError::new(
                "speed",
                format!("{} rpm", num(sun_rpm)),
                "must be positive",
            ));
            false
        }
        SpeedProfile::RunUp { from_rpm, to_rpm }
            if !(from_rpm.is_finite() && to_rpm.is_finite() && from_rpm >= 0.0 && to_rpm > 0.0) =>
        {
            e.push(FieldError::new(
                "speed",
                format!("{}..{} rpm", num(from_rpm), num(to_rpm)),
                "a run-up needs finite speeds, from >= 0 and to > 0",
            ));
            false
        }
        _ => true,
    };
    if speed_ok && rate_ok && steps_ok {
        // The stiffness is sampled at the integration step: a mesh period shorter than two
        // steps is aliased and the run means nothing.
        let rpm = s.speed.max_rpm();
        let mesh_hz = Kinematics::of(g).mesh_hz(rpm);
        let half_rate = 0.5 * s.sample_rate * s.steps_per_sample as f64;
        if mesh_hz.is_nan() || mesh_hz >= half_rate {
            e.push(FieldError::new(
                "speed",
                format!("{} rpm", num(rpm)),
                format!(
                    "the mesh frequency there ({} Hz) must be below half the integration rate (sample rate x steps per sample / 2 = {} Hz): lower the speed or raise the sample rate",
                    sig(mesh_hz),
                    sig(half_rate)
                ),
            ));
        }
    }
    if !s.input_torque.is_finite() {
        e.push(FieldError::new(
            "torque",
            format!("{} N m", num(s.input_torque)),
            "must be finite",
        ));
    }
    if let Some(snr) = s.snr_db {
        let (lo, hi) = SNR_RANGE_DB;
        if !snr.is_finite() {
            e.push(FieldError::new(
                "snr",
                format!("{} dB", num(snr)),
                "must be finite",
            ));
        } else if !(lo..=hi).contains(&snr) {
            e.push(FieldError::new(
                "snr",
                format!("{} dB", num(snr)),
                format!("must lie in [{lo}, {hi}] dB: below, the noise buries every line even in the longest run; above, it is below the rounding of the signal"),
            ));
        }
    }
    if !(s.sensor_angle.is_finite() && s.sensor_angle.abs() <= TAU) {
        e.push(FieldError::new(
            "sensor_angle",
            format!("{} deg", sig(s.sensor_angle.to_degrees())),
            "must lie in [-360, 360] deg (a position on the ring housing)",
        ));
    }
    if !(s.sensor_width.is_finite() && s.sensor_width >= 0.0) {
        e.push(FieldError::new(
            "sensor_width",
            num(s.sensor_width),
            "must be zero (default) or positive",
        ));
    }
    let n = g.planet_count();
    let teeth_faults = s
        .faults
        .iter()
        .filter(|f| matches!(f, Fault::Tooth(_)))
        .count();
    if teeth_faults > 1 {
        e.push(FieldError::new(
            "fault",
            format!("{teeth_faults} tooth faults"),
            "at most one damaged tooth per run",
        ));
    }
    let model = Model::new(g);
    let has_planet_bearings = model
        .terms
        .iter()
        .any(|t| matches!(t.component, Component::PlanetBearing(_)));
    let limit = deflection_limit(g);
    for f in &s.faults {
        match *f {
            Fault::Tooth(d) => {
                if let DamagedGear::Planet(i) = d.gear {
                    if i >= n {
                        e.push(FieldError::new(
                            "fault",
                            format!("planet-tooth on planet {}", i + 1),
                            format!("the gearbox has {n} planets"),
                        ));
                    }
                }
                if !(0.0..1.0).contains(&d.depth) {
                    e.push(FieldError::new(
                        "fault",
                        format!("depth={}", num(d.depth)),
                        "the depth must lie in [0, 1)",
                    ));
                }
                if !(d.extent > 0.0 && d.extent.is_finite()) {
                    e.push(FieldError::new(
                        "fault",
                        format!("extent={}", num(d.extent)),
                        "the extent must be positive (mesh periods)",
                    ));
                }
            }
            Fault::Bearing {
                planet,
                force,
                slip,
                location,
            } => {
                let what = format!("{} on planet {}", location.kind(), planet + 1);
                if planet >= n {
                    e.push(FieldError::new(
                        "fault",
                        what.clone(),
                        format!("the gearbox has {n} planets"),
                    ));
                }
                if !has_planet_bearings {
                    e.push(FieldError::new(
                        "fault",
                        what.clone(),
                        format!(
                            "the {} model has no planet-bearing coordinates (its planet bearings are rigid): simulate bearing faults with the paper, paper-consistent or planar model",
                            model.kind
                        ),
                    ));
                }
                if g.bearing_geometry.is_none() {
                    e.push(FieldError::new("fault", format!("bearing {}", location.name()), "needs the bearing geometry: [planets.bearing] rollers, roller_diameter, pitch_diameter"));
                }
                if !(force.is_finite() && force > 0.0) {
                    e.push(FieldError::new(
                        "fault",
                        format!("force={} N", num(force)),
                        "the impulse force must be positive and finite",
                    ));
                } else if has_planet_bearings {
                    // A force that would deflect the bearing by more than a module
                    // statically is beyond any defect the linear model describes.
                    let k = g.planet_bearing.radial;
                    if k > 0.0 && force > k * limit {
                        e.push(FieldError::new(
                            "fault",
                            format!("force={} N", num(force)),
                            format!(
                                "the impulse force must be at most the radial bearing stiffness times the smallest module ({} N/m x {} mm = {} N): a larger force leaves the linear model",
                                sig(k),
                                sig(limit * 1e3),
                                sig(k * limit)
                            ),
                        ));
                    }
                }
                if !(0.0..0.5).contains(&slip) {
                    e.push(FieldError::new(
                        "fault",
                        format!("slip={}", num(slip)),
                        "the slip must lie in [0, 0.5)",
                    ));
                }
            }
        }
    }
    e
}

/// Dense row-major copy of a faer matrix.
fn dense(a: &faer::Mat<f64>) -> Vec<f64> {
    let n = a.nrows();
    (0..n * n).map(|k| a[(k / n, k % n)]).collect()
}

/// Generalized force of a torque `t` on the rotation coordinate of `body`.
fn torque_force(model: &Model, body: Component, t: f64, f: &mut [f64]) {
    for (i, c) in model.coordinates.iter().enumerate() {
        if c.body == body && c.rotation {
            // q = (dq/dtheta) theta: virtual work t d theta = F dq.
            f[i] += t / model.axis_rotation[i];
        }
    }
}

/// The model, its modes and the static solution of a run whose settings passed every
/// check.
struct Setup {
    /// The gearbox with the tooth fault as its damage.
    g: Gearbox,
    model: Model,
    mats: crate::model::Matrices,
    modes: modal::Modes,
    highest: f64,
    /// Generalized load of the input torque and its balancing carrier load.
    load: Vec<f64>,
    /// Static deflection under `load` in the elastic subspace.
    x0: Vec<f64>,
    /// Static deflection of the first sun-planet mesh, m.
    static_sun: f64,
}

/// The load of `torque` on the sun with the balancing carrier load, its static
/// deflection in the elastic subspace, and the first sun-planet mesh's static deflection
/// (the signs turned so that it presses the teeth together).
fn static_solution(model: &Model, modes: &modal::Modes, torque: f64) -> (Vec<f64>, Vec<f64>, f64) {
    let n = model.dof();
    let elastic: Vec<&modal::Mode> = modes
        .modes
        .iter()
        .filter(|x| x.class != ModeClass::RigidBody)
        .collect();
    let mut f_sun = vec![0.0; n];
    torque_force(model, Component::Sun, 1.0, &mut f_sun);
    let mut f_car = vec![0.0; n];
    torque_force(model, Component::Carrier, 1.0, &mut f_car);
    let rigid: Vec<&modal::Mode> = modes
        .modes
        .iter()
        .filter(|x| x.class == ModeClass::RigidBody)
        .collect();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let load_ratio = match rigid.first() {
        Some(r) if dot(&r.shape, &f_car).abs() > 0.0 => {
            -dot(&r.shape, &f_sun) / dot(&r.shape, &f_car)
        }
        _ => 0.0,
    };
    let mut load: Vec<f64> = (0..n)
        .map(|i| torque * (f_sun[i] + load_ratio * f_car[i]))
        .collect();
    // Static deflection in the elastic subspace: x = sum phi phi^T F / w^2.
    let mut x0 = vec![0.0; n];
    for md in &elastic {
        let p = dot(&md.shape, &load) / md.omega().powi(2);
        for i in 0..n {
            x0[i] += p * md.shape[i];
        }
    }
    let first_mesh = model
        .terms
        .iter()
        .find(|t| t.component == Component::SunPlanetMesh(0))
        .map(|t| model.numeric_form(t))
        .unwrap_or_default();
    let mut static_sun = first_mesh.iter().map(|&(i, a)| a * x0[i]).sum::<f64>();
    // The torque acts in the direction that presses the teeth together (a positive mesh
    // deflection in the model's convention), whatever the sign convention of the angles.
    if static_sun < 0.0 {
        load.iter_mut().for_each(|f| *f = -*f);
        x0.iter_mut().for_each(|x| *x = -*x);
        static_sun = -static_sun;
    }
    (load, x0, static_sun)
}

/// Validates the gearbox and the settings (every error at once, including the torque's
/// static deflection) and solves the modes and the static load.
fn setup(g: &Gearbox, settings: &SimulationSettings) -> Result<Setup, AnalysisError> {
    g.validate()?;
    let model = Model::new(g);
    let mats = model.checked_matrices()?;
    let modes = modal::analyse_with(&model, &mats, Default::default())?;
    let highest = modes
        .modes
        .iter()
        .map(|m| m.frequency_hz)
        .fold(0.0, f64::max);
    let mut errors = settings_errors(g, settings, highest);
    let (load, x0, static_sun) = static_solution(&model, &modes, settings.input_torque);
    let limit = deflection_limit(g);
    if settings.input_torque.is_finite() && (static_sun.is_nan() || static_sun > limit) {
        errors.push(FieldError::new(
            "torque",
            format!("{} N m", num(settings.input_torque)),
            format!(
                "the static sun-planet mesh deflection under it ({} mm) must be at most the smallest module ({} mm): the linear mesh model needs deflections well below a tooth's size",
                sig(static_sun * 1e3),
                sig(limit * 1e3)
            ),
        ));
    }
    if !errors.is_empty() {
        return Err(InvalidGearbox { errors }.into());
    }
    // A tooth fault is the mesh stiffness's damage window.
    let mut g = g.clone();
    let mut tooth_fault = false;
    for f in &settings.faults {
        if let Fault::Tooth(d) = f {
            g.mesh_variation.damage = Some(*d);
            tooth_fault = true;
        }
    }
    // The damage window's rules broken by the tooth fault are the fault's errors (the
    // gearbox's own damage, if any, was checked with it and is replaced).
    g.validate().map_err(|mut e| {
        if tooth_fault {
            for fe in &mut e.errors {
                if let Some(key) = fe.path.strip_prefix("mesh_variation.damage") {
                    let key = key.trim_start_matches('.');
                    if !key.is_empty() {
                        fe.value = format!("{key}={}", fe.value);
                    }
                    fe.path = "fault".into();
                }
            }
        }
        e
    })?;
    Ok(Setup {
        g,
        model,
        mats,
        modes,
        highest,
        load,
        x0,
        static_sun,
    })
}

/// Checks a run without running it: the gearbox, every setting (all errors at once, as
/// [`AnalysisError::Invalid`]), the memory it needs and the torque's static deflection.
/// [`simulate`] runs the same checks first; a front end calls this to report the errors
/// before other work.
pub fn check(g: &Gearbox, settings: &SimulationSettings) -> Result<(), AnalysisError> {
    setup(g, settings).map(|_| ())
}

/// Runs a simulation; `progress` receives the fraction done (0 to 1) now and then.
///
/// # Errors
/// [`AnalysisError::Invalid`] for a gearbox or settings that break a rule (see
/// [`check`]); [`AnalysisError::SimulationFailed`] when the response leaves the linear
/// model's range (a mesh deflection beyond the smallest module: a parametric instability
/// or a resonance driven too hard) or a value is not finite.
pub fn simulate(
    g: &Gearbox,
    settings: &SimulationSettings,
    progress: &dyn Fn(f64),
) -> Result<Simulation, AnalysisError> {
    let Setup {
        g,
        model,
        mats,
        modes,
        highest,
        load,
        x0,
        static_sun,
    } = setup(g, settings)?;
    let n = model.dof();
    let schedule = g.mesh_variation.schedule(&g);
    let kin = Kinematics::of(&g);

    // Mesh terms and the fixed (bearing, support) stiffness.
    let mut meshes: Vec<(f64, Vec<(usize, f64)>)> = Vec::new();
    // The bearing and support stiffness: K0 without its mesh part.
    let k_fixed: Vec<f64> = dense(&mats.stiffness)
        .iter()
        .zip(dense(&mats.mesh_stiffness))
        .map(|(k, kv)| k - kv)
        .collect();
    for sig in &schedule.meshes {
        let t = model
            .terms
            .iter()
            .find(|t| t.component == sig.component)
            .expect("mesh term");
        meshes.push((t.coefficient.eval(&model.symbols), model.numeric_form(t)));
    }

    // Damping.
    let m = dense(&mats.mass);
    let elastic: Vec<&modal::Mode> = modes
        .modes
        .iter()
        .filter(|x| x.class != ModeClass::RigidBody)
        .collect();
    let zeta = g.damping_ratio;
    let mut c = vec![0.0; n * n];
    match settings.damping {
        Damping::Modal => {
            // C = M Phi diag(2 zeta w) Phi^T M.
            let mphi: Vec<Vec<f64>> = elastic
                .iter()
                .map(|md| {
                    (0..n)
                        .map(|i| (0..n).map(|j| m[i * n + j] * md.shape[j]).sum())
                        .collect()
                })
                .collect();
            for (md, mp) in elastic.iter().zip(&mphi) {
                let w = 2.0 * zeta * md.omega();
                for i in 0..n {
                    for j in 0..n {
                        c[i * n + j] += w * mp[i] * mp[j];
                    }
                }
            }
        }
        Damping::Rayleigh => {
            let (w1, w2) = (
                elastic.first().map(|x| x.omega()).unwrap_or(1.0),
                elastic.last().map(|x| x.omega()).unwrap_or(1.0),
            );
            let (a, b) = (2.0 * zeta * w1 * w2 / (w1 + w2), 2.0 * zeta / (w1 + w2));
            let k0 = dense(&mats.stiffness);
            for i in 0..n * n {
                c[i] = a * m[i] + b * k0[i];
            }
        }
    }

    // Loads (input torque on the sun, the balancing load on the carrier) and the static
    // deflection were solved by `setup`.

    // Bearing faults: radial deflection forms and defect orders.
    let mut rng = rng::Rng::new(settings.seed);
    struct BearingFault {
        form: Vec<(usize, f64)>,
        force: f64,
        slip: f64,
        order: f64,
        modulation: f64,
        next: f64,
    }
    let mut bearing_faults: Vec<BearingFault> = Vec::new();
    for f in &settings.faults {
        if let Fault::Bearing {
            planet,
            location,
            force,
            slip,
        } = *f
        {
            // `setup` refused bearing faults without a geometry or planet bearings; the
            // errors below are for a model that would name its terms otherwise.
            let what = format!("{} on planet {}", location.kind(), planet + 1);
            let refuse = |rule: String| -> AnalysisError {
                InvalidGearbox {
                    errors: vec![FieldError::new("fault", what.clone(), rule)],
                }
                .into()
            };
            let geometry = g.bearing_geometry.ok_or_else(|| {
                refuse("needs the bearing geometry: [planets.bearing] rollers, roller_diameter, pitch_diameter".into())
            })?;
            let (order, modulation) = location.orders(&geometry);
            let term = model
                .terms
                .iter()
                .find(|t| {
                    t.component == Component::PlanetBearing(planet) && t.label.contains("radial")
                })
                .ok_or_else(|| {
                    refuse(format!(
                        "the {} model has no radial bearing coordinate for this planet",
                        model.kind
                    ))
                })?;
            bearing_faults.push(BearingFault {
                form: model.numeric_form(term),
                force,
                slip,
                order,
                modulation,
                next: 1.0 + slip * rng.symmetric(),
            });
        }
    }

    // Integration.
    let fs = settings.sample_rate;
    let steps = settings.steps_per_sample;
    let h = 1.0 / (fs * steps as f64);
    let samples = (settings.duration * fs).round() as usize;
    let duration = settings.duration;
    let mesh_tau = |t: f64| settings.speed.revolutions(t, duration) * kin.mesh_per_sun;
    let mut svals: Vec<f64> = (0..meshes.len())
        .map(|mi| schedule.value(mi, mesh_tau(0.0)))
        .collect();
    let mut k = vec![0.0; n * n];
    let build_k = |s: &[f64], k: &mut [f64]| {
        k.copy_from_slice(&k_fixed);
        for ((k0, form), si) in meshes.iter().zip(s) {
            let w = k0 * si;
            for &(i, a) in form {
                for &(j, b) in form {
                    k[i * n + j] += w * a * b;
                }
            }
        }
    };
    build_k(&svals, &mut k);
    let mut integ = Newmark::new(&m, &c, n, h);
    let bad =
        |e: newmark::NotPositiveDefinite| crate::modal::mass_broken_by_rounding(&model, e.pivot);
    integ.init(&x0, &vec![0.0; n], &k, &load).map_err(bad)?;
    // M, C and K are finite and M is positive definite (the modal analysis checked them),
    // so an effective stiffness that fails its factorisation is one rounding has broken.
    let bad_step = |e: newmark::NotPositiveDefinite| {
        AnalysisError::IllConditioned(format!(
            "{e} at coordinate {}. {}",
            model.coordinate_name(e.pivot),
            crate::modal::scale_spread(&model)
        ))
    };
    let mut force = load.clone();
    let np = g.planet_count();
    let rp_index: Vec<usize> = (0..meshes.len())
        .filter(|&mi| matches!(schedule.meshes[mi].component, Component::RingPlanetMesh(_)))
        .collect();
    let sigma = if settings.sensor_width > 0.0 {
        settings.sensor_width
    } else {
        TAU / (4.0 * np as f64)
    };
    let mut out = Simulation {
        model: model.kind.name().into(),
        sample_rate: fs,
        time_s: Vec::with_capacity(samples),
        sun_rpm: Vec::with_capacity(samples),
        sun_revolutions: Vec::with_capacity(samples),
        acceleration: Vec::new(),
        acceleration_clean: Vec::with_capacity(samples),
        ring_mesh_force: vec![Vec::with_capacity(samples); np],
        coordinates: settings
            .keep_coordinates
            .then(|| vec![Vec::with_capacity(samples); n]),
        coordinate_names: model.coordinates.iter().map(|c| c.name.clone()).collect(),
        impacts_s: Vec::new(),
        step_s: h,
        highest_natural_hz: highest,
        static_sun_mesh_deflection_m: static_sun,
    };
    let ring_mass = g.ring.mass;
    // Planet of each ring-planet mesh, by mesh index.
    let mut rp_planet: Vec<Option<usize>> = vec![None; meshes.len()];
    for (p, &mi) in rp_index.iter().enumerate() {
        rp_planet[mi] = Some(p);
    }
    // Records a sample; returns the largest mesh deflection (NaN if any is NaN) and its
    // mesh.
    let record = |t: f64, x: &[f64], s: &[f64], out: &mut Simulation| -> (f64, usize) {
        let revs = settings.speed.revolutions(t, duration);
        let carrier_angle = TAU * revs * kin.carrier_per_sun;
        let mut acc = 0.0;
        let mut worst = (0.0f64, 0usize);
        for (mi, (k0, form)) in meshes.iter().enumerate() {
            let d: f64 = form.iter().map(|&(i, a)| a * x[i]).sum();
            if !worst.0.is_nan() && (d.is_nan() || d.abs() > worst.0) {
                worst = (d.abs(), mi);
            }
            if let Some(p) = rp_planet[mi] {
                let fmesh = k0 * s[mi] * d;
                let ang = g.planet_angles[p] + carrier_angle - settings.sensor_angle;
                let wrapped = ang - TAU * (ang / TAU).round();
                acc += (-0.5 * (wrapped / sigma).powi(2)).exp() * fmesh;
                out.ring_mesh_force[p].push(fmesh);
            }
        }
        out.time_s.push(t);
        out.sun_rpm.push(settings.speed.rpm(t, duration));
        out.sun_revolutions.push(revs);
        out.acceleration_clean.push(acc / ring_mass);
        if let Some(cs) = out.coordinates.as_mut() {
            for (ci, col) in cs.iter_mut().enumerate() {
                col.push(x[ci]);
            }
        }
        worst
    };
    // The linear model holds while every mesh deflection stays below a module; a run that
    // leaves that range (an instability, a resonance driven too hard) stops there.
    let limit = deflection_limit(&g);
    let mesh_name = |mi: usize| match schedule.meshes[mi].component {
        Component::SunPlanetMesh(i) => format!("sun-planet mesh {}", i + 1),
        Component::RingPlanetMesh(i) => format!("ring-planet mesh {}", i + 1),
        other => format!("{other:?}"),
    };
    let outside = |(d, mi): (f64, usize), t: f64| -> Option<AnalysisError> {
        (d.is_nan() || d > limit).then(|| AnalysisError::SimulationFailed {
            cause: if d.is_nan() {
                format!(
                    "the deflection of the {} is not a number at t = {t:.6} s (an input too large for double precision)",
                    mesh_name(mi)
                )
            } else {
                format!(
                    "the deflection of the {} reaches {} mm at t = {t:.6} s, more than the smallest module ({} mm), where the linear mesh model ends: the operating point is parametrically unstable or a resonance or a bearing impulse drives it too hard (static deflection {} mm)",
                    mesh_name(mi),
                    sig(d * 1e3),
                    sig(limit * 1e3),
                    sig(static_sun * 1e3)
                )
            },
        })
    };
    if let Some(e) = outside(record(0.0, &integ.x, &svals, &mut out), 0.0) {
        return Err(e);
    }
    let total = samples.saturating_sub(1) * steps;
    let report_every = (total / 100).max(1);
    // A piecewise-constant stiffness only changes at the meshes' breakpoints: track the
    // next one instead of evaluating every mesh at every step.
    let piecewise = schedule.piecewise_constant();
    let q = f64::from(schedule.period);
    let mesh_bp: Vec<Vec<f64>> = (0..meshes.len())
        .map(|mi| schedule.mesh_breakpoints(mi))
        .collect();
    let next_break = |mi: usize, tau: f64| -> f64 {
        let base = (tau / q).floor() * q;
        let x = tau - base;
        match mesh_bp[mi].iter().find(|&&b| b > x) {
            Some(&b) => base + b,
            None => base + q + mesh_bp[mi][0],
        }
    };
    let mut next_change = if piecewise {
        let tau0 = mesh_tau(0.0);
        (0..meshes.len())
            .map(|mi| next_break(mi, tau0))
            .fold(f64::INFINITY, f64::min)
    } else {
        0.0
    };
    let mut cache: Vec<(Vec<u64>, newmark::Propagator)> = Vec::new();
    let mut key: Vec<u64> = vec![0; meshes.len()];
    let mut current: Option<usize> = None;
    for step in 1..=total {
        let t = step as f64 * h;
        let tau = mesh_tau(t);
        let mut changed = false;
        if tau >= next_change {
            for (mi, sv) in svals.iter_mut().enumerate() {
                let v = schedule.value(mi, tau);
                if v != *sv {
                    *sv = v;
                    changed = true;
                }
            }
            if piecewise {
                next_change = (0..meshes.len())
                    .map(|mi| next_break(mi, tau))
                    .fold(f64::INFINITY, f64::min);
            }
        }
        if changed {
            build_k(&svals, &mut k);
        }
        if !bearing_faults.is_empty() {
            force.copy_from_slice(&load);
            let rel_revs = settings.speed.revolutions(t, duration) * kin.planet_relative_per_sun;
            for bf in bearing_faults.iter_mut() {
                let phase = rel_revs * bf.order;
                if phase >= bf.next {
                    bf.next += 1.0 + bf.slip * rng.symmetric();
                    let gain = if bf.modulation > 0.0 {
                        0.5 * (1.0 + (TAU * rel_revs * bf.modulation).cos())
                    } else {
                        1.0
                    };
                    for &(i, a) in &bf.form {
                        force[i] += bf.force * gain * a;
                    }
                    out.impacts_s.push(t);
                }
            }
        }
        if bearing_faults.is_empty() && piecewise {
            // The load is constant and the stiffness takes a few recurring states: reuse
            // each state's one-step map.
            if changed || current.is_none() {
                for (kb, v) in key.iter_mut().zip(&svals) {
                    *kb = v.to_bits();
                }
                current = Some(match cache.iter().position(|(kk, _)| *kk == key) {
                    Some(i) => i,
                    None => {
                        // A new state: the only allocation, a few times per run.
                        if cache.len() >= MAX_CACHED_STATES {
                            cache.clear();
                        }
                        cache.push((key.clone(), integ.propagator(&k, &load).map_err(bad_step)?));
                        cache.len() - 1
                    }
                });
            }
            integ.step_with(&cache[current.expect("set above")].1);
        } else {
            let f = if bearing_faults.is_empty() {
                &load
            } else {
                &force
            };
            integ.step(&k, changed, f).map_err(bad_step)?;
        }
        if step % steps == 0 {
            if let Some(e) = outside(record(t, &integ.x, &svals, &mut out), t) {
                return Err(e);
            }
        }
        if step % report_every == 0 {
            progress(step as f64 / total as f64);
        }
    }
    progress(1.0);
    // Measurement noise at the requested SNR, relative to the signal's AC RMS.
    out.acceleration = out.acceleration_clean.clone();
    if let Some(snr) = settings.snr_db {
        let mean =
            out.acceleration_clean.iter().sum::<f64>() / out.acceleration_clean.len().max(1) as f64;
        let rms = (out
            .acceleration_clean
            .iter()
            .map(|x| (x - mean).powi(2))
            .sum::<f64>()
            / out.acceleration_clean.len().max(1) as f64)
            .sqrt();
        let sd = rms / 10f64.powf(snr / 20.0);
        for a in out.acceleration.iter_mut() {
            *a += sd * rng.gaussian();
        }
    }
    // Every mesh deflection stayed below a module, so the forces are finite; the
    // acceleration divides them by the ring mass.
    for (what, series) in [
        ("acceleration without noise", &out.acceleration_clean),
        ("acceleration with noise", &out.acceleration),
    ] {
        if let Some(i) = series.iter().position(|v| !v.is_finite()) {
            let fmax = out
                .ring_mesh_force
                .iter()
                .flatten()
                .fold(0.0f64, |m, f| m.max(f.abs()));
            return Err(AnalysisError::SimulationFailed {
                cause: format!(
                    "the {what} is not finite at t = {:.6} s: ring-planet mesh forces up to {} N over the ring mass {} kg overflow double precision",
                    out.time_s.get(i).copied().unwrap_or(0.0),
                    sig(fmax),
                    num(ring_mass)
                ),
            });
        }
    }
    Ok(out)
}
