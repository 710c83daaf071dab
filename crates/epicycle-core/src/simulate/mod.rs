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
pub mod antialias;
mod clearance;
pub mod housing;
pub mod newmark;
pub mod rng;
mod run;

use serde::Serialize;

use crate::error::{AnalysisError, FieldError, InvalidGearbox};
use crate::gearbox::{BearingGeometry, Gearbox};
use crate::geometry::Kinematics;
use crate::modal::{self, ModeClass};
use crate::model::{Component, Model, ModelKind};
use crate::settings::AnalysisSettings;
use crate::stiffness::{Damage, DamagedGear, MeshVariation};

pub use clearance::BearingContact;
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

/// The error of a contact law's length `value` (m) under `field`, named `what` in the
/// rule: positive and at most [`deflection_limit`] (the contact laws' deflections stay
/// well below a module). `false` when it broke the rule.
fn contact_length_errors(
    g: &Gearbox,
    field: &str,
    what: &str,
    value: f64,
    e: &mut Vec<FieldError>,
) -> bool {
    let limit = deflection_limit(g);
    let good = value.is_finite() && value > 0.0 && value <= limit;
    if !good {
        e.push(FieldError::new(
            field,
            format!("{} m", crate::gearbox::short_number(value)),
            format!(
                "the {what} must be positive and at most the smallest module ({} mm)",
                sig(limit * 1e3)
            ),
        ));
    }
    good
}

/// The error of a backlash `b` (m), the same for the contact analysis and the simulation:
/// positive and at most [`deflection_limit`] (a backlash is a fraction of the module).
pub(crate) fn backlash_errors(g: &Gearbox, b: Option<f64>, e: &mut Vec<FieldError>) {
    if let Some(b) = b {
        contact_length_errors(g, "backlash", "backlash", b, e);
    }
}

/// The error of a planet-bearing clearance `c` (m), the same for the contact analysis and
/// the simulation: positive, at most [`deflection_limit`], and only with a model whose
/// planets sit on bearings (not the torsional one).
pub(crate) fn bearing_clearance_errors(
    g: &Gearbox,
    model: ModelKind,
    c: Option<f64>,
    e: &mut Vec<FieldError>,
) {
    let Some(c) = c else {
        return;
    };
    if contact_length_errors(g, "bearing_clearance", "planet-bearing clearance", c, e)
        && model == ModelKind::Torsional
    {
        e.push(FieldError::new(
            "bearing_clearance",
            format!("{} m", crate::gearbox::short_number(c)),
            "the torsional model has no planet bearings: choose the paper or the planar model",
        ));
    }
}

/// The errors of the unloaded transmission error's peaks at the mesh harmonics
/// (`peaks[l]` at harmonic `l + 1`, m, of each kind of mesh), the same for the forced
/// response and the simulation: each from 0 to [`deflection_limit`], and none above the
/// `harmonics` kept. One list of every mesh is named `transmission_error` for a single
/// peak and `transmission_error[l]` for several; the lists of the two kinds of mesh
/// `transmission_error.sun_planet[l]` and `transmission_error.ring_planet[l]`, a planet's
/// own `transmission_error.planets[j].sun_planet[l]` (its number must name a planet, once).
pub(crate) fn transmission_error_errors(
    g: &Gearbox,
    te: &crate::response::TransmissionError,
    harmonics: usize,
    e: &mut Vec<FieldError>,
) {
    let limit = deflection_limit(g);
    let n = g.planet_count();
    for (j, p) in te.planets.iter().enumerate() {
        let path = format!("transmission_error.planets[{}].planet", j + 1);
        if !(1..=n).contains(&p.planet) {
            e.push(FieldError::new(
                path,
                p.planet.to_string(),
                format!("the planet must be from 1 to the planet count ({n})"),
            ));
        } else if te.planets[..j].iter().any(|q| q.planet == p.planet) {
            e.push(FieldError::new(
                path,
                p.planet.to_string(),
                "a planet's own transmission error is given once",
            ));
        }
    }
    for (kind, peaks) in te.lists() {
        for (l, a) in peaks.iter().enumerate() {
            let path = match (kind.as_str(), peaks.len()) {
                ("", 1) => "transmission_error".to_string(),
                ("", _) => format!("transmission_error[{}]", l + 1),
                (k, _) => format!("transmission_error.{k}[{}]", l + 1),
            };
            if !(a.is_finite() && (0.0..=limit).contains(a)) {
                e.push(FieldError::new(
                    path,
                    format!("{} m", crate::gearbox::short_number(*a)),
                    format!(
                        "the unloaded transmission error must be from 0 to the smallest module ({} mm)",
                        sig(limit * 1e3)
                    ),
                ));
            } else if l + 1 > harmonics && *a != 0.0 {
                e.push(FieldError::new(
                    path,
                    format!(
                        "{} m at mesh harmonic {}",
                        crate::gearbox::short_number(*a),
                        l + 1
                    ),
                    format!(
                        "above the {harmonics} mesh harmonics kept: raise the harmonics or leave it out"
                    ),
                ));
            }
        }
    }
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
        let [outer, inner, roller] = crate::frequencies::bearing_impact_orders(b);
        match self {
            BearingLocation::OuterRace => outer,
            BearingLocation::InnerRace => inner,
            BearingLocation::RollingElement => roller,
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
// A tooth fault carries its window's shape inline (two arrays of 16 steps) so that faults
// stay `Copy` values in the settings; a handful of them per run, so the size costs nothing.
#[allow(clippy::large_enum_variant)]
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

impl Fault {
    /// In words, for output headers: the damaged tooth's window(s), or the bearing defect
    /// with its impulse and slip.
    pub fn describe(&self) -> String {
        match self {
            Fault::Tooth(d) => format!("damaged {}", d.describe()),
            Fault::Bearing {
                planet,
                location,
                force,
                slip,
            } => format!(
                "{} on planet {}, impulse {force} N, slip {slip}",
                location.kind(),
                planet + 1
            ),
        }
    }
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

/// How strongly the sensor on the ring hears a planet's ring-planet mesh, as a function of
/// the planet's angle `theta` from the sensor (the time-varying planet-pass weighting; the
/// width `w` is [`SimulationSettings::window_width`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum PassWindow {
    /// `exp(-theta^2 / (2 w^2))`, `w` by default a quarter of the planet spacing.
    #[default]
    Gaussian,
    /// `cos^2(pi theta / (2 w))` for `|theta| < w`, 0 beyond: a planet is heard only within
    /// `w` of the sensor, by default half the planet spacing (the windows of neighbours
    /// meet).
    Hann,
    /// The distance weighting: `1 / (1 + (d / l)^2)`, `d = 2 r_r sin(|theta| / 2)` the chord
    /// from the planet's ring mesh to the sensor and `l = r_r w` (by default a quarter of
    /// the planet spacing): the path's gain falls with the distance the vibration travels
    /// round the ring, and never reaches zero.
    Distance,
}

impl PassWindow {
    /// Name in files and outputs.
    pub fn name(self) -> &'static str {
        match self {
            PassWindow::Gaussian => "gaussian",
            PassWindow::Hann => "hann",
            PassWindow::Distance => "distance",
        }
    }

    /// The window of a name ([`PassWindow::name`]).
    pub fn parse(name: &str) -> Option<PassWindow> {
        [PassWindow::Gaussian, PassWindow::Hann, PassWindow::Distance]
            .into_iter()
            .find(|w| w.name() == name)
    }

    /// The weight at angle `theta` (rad, any value: taken modulo a turn) for width `w`.
    pub fn weight(self, theta: f64, w: f64) -> f64 {
        let t = theta - TAU * (theta / TAU).round();
        match self {
            PassWindow::Gaussian => (-0.5 * (t / w).powi(2)).exp(),
            PassWindow::Hann => {
                if t.abs() < w {
                    (0.5 * std::f64::consts::PI * t / w).cos().powi(2)
                } else {
                    0.0
                }
            }
            PassWindow::Distance => 1.0 / (1.0 + (2.0 * (0.5 * t).sin() / w).powi(2)),
        }
    }

    /// The default width for `n` planets, rad: half the planet spacing for Hann, a
    /// quarter otherwise.
    pub fn default_width(self, n: usize) -> f64 {
        let spacing = TAU / n.max(1) as f64;
        match self {
            PassWindow::Hann => 0.5 * spacing,
            _ => 0.25 * spacing,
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
    /// Input torque on the sun, N m, zero or positive, acting in the direction that
    /// presses the teeth together (the carrier carries the balancing load); a negative
    /// one is refused by the settings' rules.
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
    /// Width of the planet-pass window, rad (0: the window's default,
    /// [`PassWindow::default_width`]).
    pub sensor_width: f64,
    /// The planet-pass window.
    pub sensor_window: PassWindow,
    /// The housing's modes between the ring and the sensor ([`housing`]); none: the ring's
    /// mass alone (the acceleration is the windowed force over the ring mass).
    pub housing: Vec<housing::HousingMode>,
    /// The ring's elastic modes ([`housing::RingModes`], from `epicycle fe --ring-modes`)
    /// as the path instead of the window and the housing's modes; outputs name them
    /// through [`SimulationSettings::sensor_path`].
    #[serde(skip)]
    pub ring_modes: Option<std::sync::Arc<housing::RingModes>>,
    /// Further accelerometers on the ring, rad: each records like the one at
    /// `sensor_angle` (same window, housing and noise rule) into
    /// [`Simulation::extra_sensors`].
    pub extra_sensor_angles: Vec<f64>,
    /// Keep every coordinate's displacement at every sample.
    pub keep_coordinates: bool,
    /// Tooth contact loss (and backlash) in the meshes: each mesh transmits
    /// `k0 s(t) g(d)` with the law of [`crate::response::nonlinear::Contact`] (no force
    /// while its flanks are apart) instead of `k0 s(t) d`. `None`: linear meshes.
    pub contact: Option<crate::response::nonlinear::Contact>,
    /// Radial clearance of every planet bearing, m ([`crate::response::nonlinear::clearance_law`]:
    /// the planet's centre free within it of its pin's centre; beyond it the bearing's
    /// springs act on the deflection past it). `None`: linear bearings. The run starts from
    /// the static deflection with the clearance (each planet pressed onto its pin).
    pub bearing_clearance: Option<f64>,
    /// The meshes' unloaded transmission error ([`crate::response::TransmissionError`]:
    /// peaks at mesh harmonics 1, 2, ... per kind of mesh, none by default): `e_m(tau) =
    /// sum_l A_l cos(2 pi l (tau - gamma_m))` along the mesh's deflection, in its own
    /// phase, so that it transmits `k0 s(t) (d - e)`
    /// ([`crate::response::Prepared::with_transmission_error`]).
    pub transmission_error: crate::response::TransmissionError,
}

impl SimulationSettings {
    /// The width of the sensor's window, rad: `sensor_width`, or the window's default for
    /// the gearbox's planets when it is 0 (the default).
    pub fn window_width(&self, g: &Gearbox) -> f64 {
        if self.sensor_width > 0.0 {
            self.sensor_width
        } else {
            self.sensor_window.default_width(g.planet_count())
        }
    }

    /// The path from the meshes to the sensor that a run takes, in words (for outputs):
    /// where the sensor sits, its window and what it divides by.
    pub fn sensor_path(&self, g: &Gearbox) -> String {
        let more = if self.extra_sensor_angles.is_empty() {
            String::new()
        } else {
            let a: Vec<String> = self
                .extra_sensor_angles
                .iter()
                .map(|a| format!("{:.1}", a.to_degrees()))
                .collect();
            format!("; further sensors alike at {} deg", a.join(", "))
        };
        if let Some(r) = &self.ring_modes {
            let kept = r
                .modes
                .iter()
                .filter(|m| m.frequency_hz < 0.5 * self.sample_rate)
                .count();
            let top = r
                .modes
                .iter()
                .map(|m| m.frequency_hz)
                .filter(|&f| f < 0.5 * self.sample_rate)
                .fold(0.0, f64::max);
            return format!(
                "accelerometer on the ring's outer surface at {:.1} deg, radial: each planet's ring-planet mesh force less its static part drives the ring's elastic modes ({} of {} modes below half the sample rate, up to {} Hz; {}), their radial accelerations at the sensor summed; no planet-pass window",
                self.sensor_angle.to_degrees(),
                kept,
                r.modes.len(),
                num(top),
                r.source
            ) + &more;
        }
        format!(
            "accelerometer on the ring at {:.1} deg: each planet's ring-planet mesh force less its static part, weighted by {} in the planet's angle from the sensor, summed over the planets and {}",
            self.sensor_angle.to_degrees(),
            match self.sensor_window {
                PassWindow::Gaussian => format!(
                    "a Gaussian window (standard deviation {:.1} deg)",
                    self.window_width(g).to_degrees()
                ),
                PassWindow::Hann => format!(
                    "a Hann window ({:.1} deg either side)",
                    self.window_width(g).to_degrees()
                ),
                PassWindow::Distance => format!(
                    "the distance weighting 1 / (1 + (chord / (r_r {:.1} deg))^2)",
                    self.window_width(g).to_degrees()
                ),
            },
            if self.housing.is_empty() {
                format!("divided by the ring mass ({} kg); no housing modes", g.ring.mass)
            } else {
                let modes: Vec<String> = self
                    .housing
                    .iter()
                    .map(|m| {
                        format!(
                            "{} Hz, damping {}, {} kg",
                            num(m.frequency_hz),
                            num(m.damping),
                            num(m.mass)
                        )
                    })
                    .collect();
                format!(
                    "passed through the housing's modes (frequency, damping, effective mass: {}), their accelerations summed",
                    modes.join("; ")
                )
            }
        ) + &more
    }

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
            sensor_window: PassWindow::Gaussian,
            housing: Vec::new(),
            ring_modes: None,
            extra_sensor_angles: Vec::new(),
            keep_coordinates: false,
            contact: None,
            bearing_clearance: None,
            transmission_error: crate::response::TransmissionError::default(),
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

    /// Estimated peak memory, bytes, of [`simulate`] on `g` (with model `model`) followed by
    /// [`analysis::analyse`] of its signal (what `epicycle simulate` keeps; the report and
    /// the Python package keep less). Per output sample: the time, speed, revolutions and
    /// both accelerations, one ring-planet mesh force per planet, every coordinate when
    /// kept, the signal with its mean removed, its spectrum, the envelope and its
    /// spectrum, the spectrogram and the FFT work space (sized for the worst case, a
    /// prime length); per order-spectrum point (run-up) the resampled signal and its
    /// spectrum; one time per bearing impact; and the one-step maps kept for a
    /// piecewise-constant stiffness. Measured against a counting allocator in
    /// `tests/simulate_limits.rs`.
    pub fn memory_bytes(&self, g: &Gearbox, model: ModelKind) -> f64 {
        let n = g.planet_count() as f64;
        let dof = Model::new(g, model).dof() as f64;
        let samples = self.sample_count().max(0.0);
        let extra = 2.0 * self.extra_sensor_angles.len() as f64;
        let series = 8.0 * (5.0 + n + extra + if self.keep_coordinates { dof } else { 0.0 });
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
    /// The further sensors' accelerations (with noise when asked), m/s^2, in the order of
    /// [`SimulationSettings::extra_sensor_angles`].
    pub extra_sensors: Vec<Vec<f64>>,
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
    /// With [`SimulationSettings::contact`]: per mesh, how long and how often its flanks
    /// were apart.
    pub separation: Vec<Separation>,
    /// With [`SimulationSettings::bearing_clearance`]: per planet, how long it was off its
    /// pin and its largest bearing force.
    pub bearing_contact: Vec<BearingContact>,
}

/// How long and how often one mesh's flanks were apart in a run with contact loss.
#[derive(Debug, Clone, Serialize)]
pub struct Separation {
    /// The mesh (`sun-planet mesh 1`, ...).
    pub mesh: String,
    /// Time spent out of contact (between the flanks or on the back flanks), s.
    pub separated_s: f64,
    /// Losses of contact.
    pub losses: usize,
    /// Of which onto the back flanks (with backlash).
    pub back_contacts: usize,
}

/// Checks simulation settings against the gearbox and its model, all errors at once. The paths are
/// the settings' names (`duration`, `sample_rate`, `steps_per_sample`, `speed`, `torque`,
/// `snr`, `sensor_angle`, `sensor_width`, `fault`). [`check`] adds the rules that need the
/// static solution (the torque).
pub fn validate(
    g: &Gearbox,
    model: ModelKind,
    s: &SimulationSettings,
    highest_natural_hz: f64,
) -> Result<(), InvalidGearbox> {
    let e = settings_errors(g, model, s, highest_natural_hz);
    if e.is_empty() {
        Ok(())
    } else {
        Err(InvalidGearbox { errors: e })
    }
}

/// Every rule of the settings, by group: the run's length and rates, the speed, the
/// signal (torque, noise, sensor) and the faults.
fn settings_errors(
    g: &Gearbox,
    model: ModelKind,
    s: &SimulationSettings,
    highest_natural_hz: f64,
) -> Vec<FieldError> {
    let mut e = Vec::new();
    let (rate_ok, steps_ok) = run_length_errors(g, model, s, highest_natural_hz, &mut e);
    speed_errors(g, s, rate_ok && steps_ok, &mut e);
    signal_errors(g, s, &mut e);
    bearing_clearance_errors(g, model, s.bearing_clearance, &mut e);
    fault_errors(g, model, s, &mut e);
    e
}

/// The duration, sample rate and steps per sample, and the step count and memory they
/// give; whether the rate and the steps are valid.
fn run_length_errors(
    g: &Gearbox,
    model: ModelKind,
    s: &SimulationSettings,
    highest_natural_hz: f64,
    e: &mut Vec<FieldError>,
) -> (bool, bool) {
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
        let need = s.memory_bytes(g, model);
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
    (rate_ok, steps_ok)
}

/// The speed profile, and its mesh frequency against the integration rate (when the rate
/// is valid).
fn speed_errors(g: &Gearbox, s: &SimulationSettings, rate_ok: bool, e: &mut Vec<FieldError>) {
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
    if speed_ok && rate_ok {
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
}

/// The input torque, the noise and the sensor.
fn signal_errors(g: &Gearbox, s: &SimulationSettings, e: &mut Vec<FieldError>) {
    // (Every harmonic of the simulated error is integrated: none is above those kept.)
    transmission_error_errors(g, &s.transmission_error, usize::MAX, e);
    backlash_errors(g, s.contact.and_then(|c| c.backlash), e);
    if !s.input_torque.is_finite() {
        e.push(FieldError::new(
            "torque",
            format!("{} N m", num(s.input_torque)),
            "must be finite",
        ));
    } else if s.input_torque < 0.0 {
        // The load is always applied in the direction that presses the teeth together
        // (see `static_solution`): a sign would be dropped, not honoured.
        e.push(FieldError::new(
            "torque",
            format!("{} N m", num(s.input_torque)),
            "must not be negative: the simulation applies the torque in the direction that presses the teeth together, so a sign would be dropped, not honoured",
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
    if s.extra_sensor_angles.len() > 64 {
        e.push(FieldError::new(
            "sensor_angles",
            format!("{} sensors", s.extra_sensor_angles.len() + 1),
            "at most 65 sensors",
        ));
    }
    for (i, a) in s.extra_sensor_angles.iter().enumerate() {
        if !(a.is_finite() && a.abs() <= TAU) {
            e.push(FieldError::new(
                format!("sensor_angles[{}]", i + 1),
                format!("{} deg", sig(a.to_degrees())),
                "must lie in [-360, 360] deg (a position on the ring housing)",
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
    for (i, m) in s.housing.iter().enumerate() {
        let at = |k: &str| format!("housing[{i}].{k}");
        if !(m.frequency_hz.is_finite()
            && m.frequency_hz > 0.0
            && m.frequency_hz < 0.5 * s.sample_rate)
        {
            e.push(FieldError::new(
                at("frequency"),
                format!("{} Hz", sig(m.frequency_hz)),
                format!(
                    "must be positive and below half the sample rate ({} Hz)",
                    sig(0.5 * s.sample_rate)
                ),
            ));
        }
        if !(m.damping.is_finite() && m.damping > 0.0 && m.damping < 1.0) {
            e.push(FieldError::new(
                at("damping"),
                num(m.damping),
                "must lie in (0, 1)",
            ));
        }
        if !(m.mass.is_finite() && (1e-3..1e12).contains(&m.mass)) {
            e.push(FieldError::new(
                at("mass"),
                format!("{} kg", sig(m.mass)),
                "must lie in [1 g, 1e12 kg): an effective mass of the housing at the sensor",
            ));
        }
    }
    if let Some(r) = &s.ring_modes {
        e.extend(r.problems("housing"));
        if !s.housing.is_empty() {
            e.push(FieldError::new(
                "housing",
                format!("{} housing modes and the ring's modes", s.housing.len()),
                "give either the housing's modes or the ring's modes from `epicycle fe --ring-modes`, not both",
            ));
        }
        if r.modes
            .iter()
            .all(|m| m.frequency_hz >= 0.5 * s.sample_rate)
        {
            e.push(FieldError::new(
                "housing",
                format!("{} ring modes", r.modes.len()),
                format!(
                    "needs a mode below half the sample rate ({} Hz)",
                    sig(0.5 * s.sample_rate)
                ),
            ));
        }
    }
    if !(s.sensor_width.is_finite() && s.sensor_width >= 0.0 && s.sensor_width <= TAU) {
        e.push(FieldError::new(
            "sensor_width",
            format!("{} deg", sig(s.sensor_width.to_degrees())),
            "must be zero (the window's default) or positive, at most 360 deg",
        ));
    }
}

/// The faults: at most one damaged tooth, each fault's own rules and what the model needs
/// for it.
fn fault_errors(g: &Gearbox, kind: ModelKind, s: &SimulationSettings, e: &mut Vec<FieldError>) {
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
    let model = Model::new(g, kind);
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

/// The generalized load of a unit torque on the sun with the carrier torque that balances
/// it on the rigid-body motion (no carrier torque without one).
pub(crate) fn balanced_torque_load(model: &Model, modes: &modal::Modes) -> Vec<f64> {
    let n = model.dof();
    let mut f_sun = vec![0.0; n];
    torque_force(model, Component::Sun, 1.0, &mut f_sun);
    let mut f_car = vec![0.0; n];
    torque_force(model, Component::Carrier, 1.0, &mut f_car);
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let ratio = match modes.modes.iter().find(|x| x.class == ModeClass::RigidBody) {
        Some(r) if dot(&r.shape, &f_car).abs() > 0.0 => {
            -dot(&r.shape, &f_sun) / dot(&r.shape, &f_car)
        }
        _ => 0.0,
    };
    (0..n).map(|i| f_sun[i] + ratio * f_car[i]).collect()
}

/// The static deflection under `load` in the elastic subspace:
/// `x = sum phi phi^T F / omega^2` over the elastic modes.
pub(crate) fn elastic_deflection(modes: &modal::Modes, load: &[f64]) -> Vec<f64> {
    let mut x = vec![0.0; load.len()];
    for md in modes
        .modes
        .iter()
        .filter(|x| x.class != ModeClass::RigidBody)
    {
        let p = md.shape.iter().zip(load).map(|(a, b)| a * b).sum::<f64>() / md.omega().powi(2);
        for (xi, s) in x.iter_mut().zip(&md.shape) {
            *xi += p * s;
        }
    }
    x
}

/// The model, its modes and the static solution of a run whose settings passed every
/// check.
struct Setup {
    g: Gearbox,
    /// The mesh variation with the tooth fault as its damage.
    variation: MeshVariation,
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

/// The first sun-planet mesh's deflection at coordinates `x`, m (0 without one).
fn sun_mesh_deflection(model: &Model, x: &[f64]) -> f64 {
    model
        .terms
        .iter()
        .find(|t| t.component == Component::SunPlanetMesh(0))
        .map_or(0.0, |t| {
            model.numeric_form(t).iter().map(|&(i, a)| a * x[i]).sum()
        })
}

/// The load of `torque` on the sun with the balancing carrier load, its static
/// deflection in the elastic subspace, and the first sun-planet mesh's static deflection
/// (the signs turned so that it presses the teeth together).
pub(crate) fn static_solution(
    model: &Model,
    modes: &modal::Modes,
    torque: f64,
) -> (Vec<f64>, Vec<f64>, f64) {
    let mut load: Vec<f64> = balanced_torque_load(model, modes)
        .iter()
        .map(|f| torque * f)
        .collect();
    let mut x0 = elastic_deflection(modes, &load);
    let mut static_sun = sun_mesh_deflection(model, &x0);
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
fn setup(
    g: &Gearbox,
    a: &AnalysisSettings,
    settings: &SimulationSettings,
) -> Result<Setup, AnalysisError> {
    a.validate(g)?;
    let model = Model::new(g, a.model);
    let mats = model.checked_matrices()?;
    let modes = modal::analyse_with(&model, &mats, Default::default())?;
    let highest = modes
        .modes
        .iter()
        .map(|m| m.frequency_hz)
        .fold(0.0, f64::max);
    let mut errors = settings_errors(g, a.model, settings, highest);
    let (load, mut x0, mut static_sun) = static_solution(&model, &modes, settings.input_torque);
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
    if let Some(c) = settings.bearing_clearance {
        x0 = clearance::Clearance::new(&model, c)
            .static_deflection(&modes, &load, &x0)
            .ok_or_else(|| AnalysisError::SimulationFailed {
                cause: format!(
                    "the static deflection with the planet-bearing clearance ({} um) did not converge",
                    num(c * 1e6)
                ),
            })?;
        static_sun = sun_mesh_deflection(&model, &x0);
    }
    // A tooth fault is the mesh stiffness's damage window.
    let mut a = a.clone();
    let mut tooth_fault = false;
    for f in &settings.faults {
        if let Fault::Tooth(d) = f {
            a.mesh_variation.damage = Some(*d);
            tooth_fault = true;
        }
    }
    // The damage window's rules broken by the tooth fault are the fault's errors (the
    // gearbox's own damage, if any, was checked with it and is replaced).
    a.validate(g).map_err(|mut e| {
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
        g: g.clone(),
        variation: a.mesh_variation,
        model,
        mats,
        modes,
        highest,
        load,
        x0,
        static_sun,
    })
}

/// Checks a run without running it: the gearbox and its analysis settings `a` (the model
/// and the mesh variation), every setting (all errors at once, as
/// [`AnalysisError::Invalid`]), the memory it needs and the torque's static deflection.
/// [`simulate`] runs the same checks first; a front end calls this to report the errors
/// before other work.
pub fn check(
    g: &Gearbox,
    a: &AnalysisSettings,
    settings: &SimulationSettings,
) -> Result<(), AnalysisError> {
    setup(g, a, settings).map(|_| ())
}

/// Runs a simulation of gearbox `g` under analysis settings `a` (its model and mesh
/// variation; a tooth fault of `settings` replaces the variation's damage); `progress`
/// receives the fraction done (0 to 1) now and then.
///
/// The steps: the checks and the static solution ([`check`]); the mesh terms and the
/// fixed stiffness; the damping matrix; the bearing faults' forms; the time integration
/// with the sensor recording each sample (`run.rs`); then the measurement noise and the
/// final finiteness check.
///
/// # Errors
/// [`AnalysisError::Invalid`] for a gearbox or settings that break a rule (see
/// [`check`]); [`AnalysisError::SimulationFailed`] when the response leaves the linear
/// model's range (a mesh deflection beyond the smallest module: a parametric instability
/// or a resonance driven too hard) or a value is not finite.
pub fn simulate(
    g: &Gearbox,
    a: &AnalysisSettings,
    settings: &SimulationSettings,
    progress: &dyn Fn(f64),
) -> Result<Simulation, AnalysisError> {
    let setup = setup(g, a, settings)?;
    let schedule = setup.variation.schedule(&setup.g);
    let meshes = run::Meshes::new(&setup.model, &setup.mats, &schedule);
    let damping = damping_matrix(
        settings.damping,
        setup.g.damping_ratio,
        &setup.mats,
        &setup.modes,
    );
    let mut rng = rng::Rng::new(settings.seed);
    let faults = bearing_faults(&setup.g, &setup.model, settings, &mut rng)?;
    let mut out = run::integrate(
        &setup, settings, &schedule, &meshes, &damping, faults, &mut rng, progress,
    )?;
    add_noise(&mut out, settings.snr_db, &mut rng);
    check_finite(&out, setup.g.ring.mass)?;
    Ok(out)
}

/// The damping matrix (row-major `n x n`): modal, `C = M Phi diag(2 zeta w) Phi^T M` over
/// the elastic modes, or Rayleigh, `C = a M + b K0` with the ratio `zeta` at the lowest
/// and highest elastic frequencies.
fn damping_matrix(
    damping: Damping,
    zeta: f64,
    mats: &crate::model::Matrices,
    modes: &modal::Modes,
) -> Vec<f64> {
    let elastic: Vec<&modal::Mode> = modes
        .modes
        .iter()
        .filter(|x| x.class != ModeClass::RigidBody)
        .collect();
    let n = mats.mass.nrows();
    let c = match damping {
        Damping::Modal => {
            let phi = faer::Mat::from_fn(n, elastic.len(), |i, j| elastic[j].shape[i]);
            let mphi = &mats.mass * &phi;
            let weighted = faer::Mat::from_fn(n, elastic.len(), |i, j| {
                2.0 * zeta * elastic[j].omega() * mphi[(i, j)]
            });
            &weighted * mphi.transpose()
        }
        Damping::Rayleigh => {
            let (w1, w2) = (
                elastic.first().map(|x| x.omega()).unwrap_or(1.0),
                elastic.last().map(|x| x.omega()).unwrap_or(1.0),
            );
            let (a, b) = (2.0 * zeta * w1 * w2 / (w1 + w2), 2.0 * zeta / (w1 + w2));
            faer::Mat::from_fn(n, n, |i, j| {
                a * mats.mass[(i, j)] + b * mats.stiffness[(i, j)]
            })
        }
    };
    dense(&c)
}

/// A bearing fault's radial deflection form, impulse and defect order, with the phase of
/// its next impact.
struct BearingFault {
    form: Vec<(usize, f64)>,
    force: f64,
    slip: f64,
    order: f64,
    modulation: f64,
    next: f64,
}

/// The bearing faults of `settings` on the model's radial bearing coordinates.
fn bearing_faults(
    g: &Gearbox,
    model: &Model,
    settings: &SimulationSettings,
    rng: &mut rng::Rng,
) -> Result<Vec<BearingFault>, AnalysisError> {
    let mut faults = Vec::new();
    for f in &settings.faults {
        let Fault::Bearing {
            planet,
            location,
            force,
            slip,
        } = *f
        else {
            continue;
        };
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
            .find(|t| t.component == Component::PlanetBearing(planet) && t.label.contains("radial"))
            .ok_or_else(|| {
                refuse(format!(
                    "the {} model has no radial bearing coordinate for this planet",
                    model.kind
                ))
            })?;
        faults.push(BearingFault {
            form: model.numeric_form(term),
            force,
            slip,
            order,
            modulation,
            next: 1.0 + slip * rng.symmetric(),
        });
    }
    Ok(faults)
}

/// Measurement noise at the requested SNR, relative to the signal's AC RMS: the main
/// sensor's, then each further sensor's own (they are noisy in place).
fn add_noise(out: &mut Simulation, snr_db: Option<f64>, rng: &mut rng::Rng) {
    out.acceleration = out.acceleration_clean.clone();
    let Some(snr) = snr_db else {
        return;
    };
    let noisy = |x: &mut Vec<f64>, rng: &mut rng::Rng| {
        let len = x.len().max(1) as f64;
        let mean = x.iter().sum::<f64>() / len;
        let rms = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / len).sqrt();
        let sd = rms / 10f64.powf(snr / 20.0);
        for a in x.iter_mut() {
            *a += sd * rng.gaussian();
        }
    };
    noisy(&mut out.acceleration, rng);
    for x in out.extra_sensors.iter_mut() {
        noisy(x, rng);
    }
}

/// Every mesh deflection stayed below a module, so the forces are finite; the
/// acceleration divides them by the ring mass, which can still overflow.
fn check_finite(out: &Simulation, ring_mass: f64) -> Result<(), AnalysisError> {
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
    Ok(())
}
