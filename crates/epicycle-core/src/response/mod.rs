//! Forced response across the speed range under load: the steady periodic response of the
//! time-periodic gearbox to its input torque, by harmonic balance ([`hb`]).
//!
//! The excitation is the static load acting through the time-varying mesh stiffness: at
//! each instant of the mesh cycle the stiffness, and so the static deflection, differs,
//! which is the loaded static transmission error of every mesh (`W / k(t)` for a mesh
//! alone). At a speed the response is periodic with the base period (one mesh period, or
//! the damaged gear's revolution); from it come, per mesh, the dynamic mesh force
//! `W_m(t) = k0_m s_m(t) d_m(t)` (the exact stiffness signal times the balanced
//! deflection), its dynamic factor `K_v = max W_m / W_m,static` against the mean
//! quasi-static force, the dynamic transmission error (the mesh deflection's
//! peak-to-peak, against the quasi-static one), and per bearing the resultant force of
//! its translational springs. Each peak of the dynamic factor over speed is labelled with
//! the mode group and the excitation order (harmonic of the mesh frequency) that carry the
//! most of the peak mesh's dynamic deflection there.
//!
//! Within a parametric instability the periodic solution exists but is unstable: the
//! gearbox does not settle on it. [`ResponseOptions::stability`] adds the Floquet growth
//! rate at every speed ([`crate::stability`]) so that those speeds are marked.
//!
//! Conventions: sun speeds in rpm, forces in N, deflections in m; mesh forces positive
//! in compression, which is the sense of each mesh's static force (the torque presses
//! every mesh's teeth together; a mesh whose model deflection is negative under it, as the
//! paper model's ring-planet meshes, is turned); the damping
//! is the gearbox's modal damping ratio on the modes of the mean stiffness (the same
//! damping as [`crate::simulate::Damping::Modal`] without damage).

pub mod hb;
pub mod nonlinear;

use num_complex::Complex64 as C64;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::error::{AnalysisError, FieldError, InvalidGearbox};
use crate::gearbox::{short_number, Gearbox};
use crate::geometry::Kinematics;
use crate::modal::ModeClass;
use crate::model::{Component, Model};
use crate::perturbation::{self, Coupling};
use crate::settings::AnalysisSettings;
pub use hb::{HarmonicBalance, Periodic};

/// Mesh-frequency harmonics kept by default.
pub const DEFAULT_HARMONICS: usize = 12;
/// The most mesh-frequency harmonics an analysis keeps.
pub const MAX_HARMONICS: usize = 100;
/// The largest harmonic-balance system solved at each speed (real unknowns): a dense LU of
/// this size takes about a second.
pub const MAX_UNKNOWNS: usize = 2400;
/// The most speeds of one sweep.
pub const MAX_POINTS: usize = 100_000;
/// A peak of the dynamic increment `K_v - 1` must stand this far (relative to its own
/// increment) above the higher of the minima on its two sides.
const PEAK_PROMINENCE: f64 = 0.1;
/// The most peaks listed.
const MAX_PEAKS: usize = 24;

/// What to compute.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResponseOptions {
    /// Sun speeds, rpm.
    pub sun_rpm: Vec<f64>,
    /// Input torque on the sun, N m (positive; the carrier carries the balancing load).
    pub torque: f64,
    /// Mesh-frequency harmonics kept (a damaged gear's base period of `q` mesh periods
    /// keeps `q` times as many base harmonics).
    pub harmonics: usize,
    /// Also the Floquet growth rate at each speed.
    pub stability: bool,
    /// The meshes' unloaded transmission error ([`TransmissionError`], none by default;
    /// [`Prepared::with_transmission_error`]).
    pub transmission_error: TransmissionError,
}

impl ResponseOptions {
    /// Default harmonics, stability on, 100 N m, no unloaded transmission error.
    pub fn new(sun_rpm: Vec<f64>) -> Self {
        ResponseOptions {
            sun_rpm,
            torque: 100.0,
            harmonics: DEFAULT_HARMONICS,
            stability: true,
            transmission_error: TransmissionError::default(),
        }
    }
}

/// The meshes' unloaded transmission error: its peaks at the mesh frequency and its
/// harmonics, `[A_1, A_2, ...]` for mesh harmonics 1, 2, ..., m, one list for the
/// sun-planet meshes and one for the ring-planet meshes (two gear pairs, often made to
/// different grades), and planets whose meshes have their own (a planet from another
/// batch). Every mesh has it in its own mesh phase:
/// `e_m(tau) = sum_l A_l cos(2 pi l (tau - gamma_m))`. Empty lists or zeros: none.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct TransmissionError {
    /// Peaks of every sun-planet mesh, m.
    pub sun_planet: Vec<f64>,
    /// Peaks of every ring-planet mesh, m.
    pub ring_planet: Vec<f64>,
    /// Planets with their own peaks, in place of the lists above for their meshes.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub planets: Vec<PlanetTransmissionError>,
}

/// One planet's own transmission error ([`TransmissionError::planets`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct PlanetTransmissionError {
    /// The planet, from 1 (as the faults name them).
    pub planet: usize,
    /// Peaks of its sun-planet mesh, m (`None`: those of every sun-planet mesh).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sun_planet: Option<Vec<f64>>,
    /// Peaks of its ring-planet mesh, m (`None`: those of every ring-planet mesh).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ring_planet: Option<Vec<f64>>,
}

impl TransmissionError {
    /// The same peaks on every mesh.
    pub fn uniform(peaks: &[f64]) -> Self {
        TransmissionError {
            sun_planet: peaks.to_vec(),
            ring_planet: peaks.to_vec(),
            planets: Vec::new(),
        }
    }

    /// No error on any mesh (every peak zero).
    pub fn is_zero(&self) -> bool {
        self.all_lists()
            .iter()
            .all(|(_, p)| p.iter().all(|a| *a == 0.0))
    }

    /// Whether every mesh has the same peaks (both kinds alike, no planet of its own).
    pub fn is_uniform(&self) -> bool {
        self.planets.is_empty() && self.sun_planet == self.ring_planet
    }

    /// The peaks of mesh `mesh`: its planet's own where given, else those of its kind (a
    /// ring-planet mesh has the ring-planet list, every other the sun-planet one).
    pub fn peaks(&self, mesh: Component) -> &[f64] {
        let own = |i: usize, ring: bool| {
            self.planets
                .iter()
                .find(|p| p.planet == i + 1)
                .and_then(|p| if ring { &p.ring_planet } else { &p.sun_planet }.as_deref())
        };
        match mesh {
            Component::RingPlanetMesh(i) => own(i, true).unwrap_or(&self.ring_planet),
            Component::SunPlanetMesh(i) => own(i, false).unwrap_or(&self.sun_planet),
            _ => &self.sun_planet,
        }
    }

    /// The highest mesh harmonic with a peak other than zero (0: none).
    pub fn highest_harmonic(&self) -> usize {
        let last = |p: &[f64]| p.iter().rposition(|a| *a != 0.0).map_or(0, |l| l + 1);
        self.all_lists()
            .iter()
            .map(|(_, p)| last(p))
            .max()
            .unwrap_or(0)
    }

    /// The lists with their names in the inputs: `("", peaks)` when every mesh has the
    /// same, else `sun_planet`, `ring_planet` and each planet's
    /// (`planets[j].sun_planet`, `planets[j].ring_planet`, `j` from 1).
    pub fn lists(&self) -> Vec<(String, &[f64])> {
        if self.is_uniform() {
            vec![(String::new(), &self.sun_planet[..])]
        } else {
            self.all_lists()
        }
    }

    fn all_lists(&self) -> Vec<(String, &[f64])> {
        let mut out = vec![
            ("sun_planet".to_string(), &self.sun_planet[..]),
            ("ring_planet".to_string(), &self.ring_planet[..]),
        ];
        for (j, p) in self.planets.iter().enumerate() {
            if let Some(s) = &p.sun_planet {
                out.push((format!("planets[{}].sun_planet", j + 1), &s[..]));
            }
            if let Some(r) = &p.ring_planet {
                out.push((format!("planets[{}].ring_planet", j + 1), &r[..]));
            }
        }
        out
    }
}

/// One mesh's response over the speeds.
#[derive(Debug, Clone, Serialize)]
pub struct MeshResponse {
    /// The mesh (`sun-planet mesh 1`).
    pub name: String,
    /// Key without spaces (`sun_planet_mesh_1`).
    pub key: String,
    /// Mean quasi-static mesh force under the torque, N: the static load the dynamic
    /// factor is taken against.
    pub static_force_n: f64,
    /// Largest quasi-static mesh force over the period, N.
    pub quasi_static_max_n: f64,
    /// Peak-to-peak quasi-static mesh deflection (the loaded static transmission error),
    /// m.
    pub static_te_pp_m: f64,
    /// Largest dynamic mesh force over the period at each speed, N.
    pub max_force_n: Vec<f64>,
    /// Smallest, N (negative: the teeth would have to pull, so they separate).
    pub min_force_n: Vec<f64>,
    /// `max_force_n / static_force_n`.
    pub dynamic_factor: Vec<f64>,
    /// Peak-to-peak dynamic mesh deflection (dynamic transmission error), m.
    pub dte_pp_m: Vec<f64>,
}

/// One bearing's (or support's) response over the speeds.
#[derive(Debug, Clone, Serialize)]
pub struct BearingResponse {
    /// The bearing (`planet bearing 1`, `sun support`).
    pub name: String,
    /// Key without spaces.
    pub key: String,
    /// Resultant of the mean quasi-static force, N.
    pub static_force_n: f64,
    /// Largest resultant force over the period at each speed, N.
    pub max_force_n: Vec<f64>,
    /// Largest resultant of the force less its mean at each speed, N.
    pub dynamic_amplitude_n: Vec<f64>,
}

/// A peak of the largest dynamic factor over speed, with what drives it.
#[derive(Debug, Clone, Serialize)]
pub struct Peak {
    /// Sun speed, rpm.
    pub sun_rpm: f64,
    /// Mesh frequency, Hz.
    pub mesh_hz: f64,
    /// The dynamic factor there.
    pub dynamic_factor: f64,
    /// The mesh with that factor.
    pub mesh: String,
    /// Mode group that carries the most of its dynamic deflection (from 1, as in the modal
    /// analysis).
    pub mode_group: usize,
    /// That group's natural frequency, Hz.
    pub mode_hz: f64,
    /// Its excitation order: the harmonic of the mesh frequency (a fraction `k / q` with a
    /// damaged gear's base period).
    pub order: f64,
    /// The excitation frequency `order * mesh_hz`, Hz.
    pub excitation_hz: f64,
    /// Share of the mesh's dynamic deflection (root-sum-square) from that mode group and
    /// order.
    pub share: f64,
}

/// The forced response over the speeds.
#[derive(Debug, Clone, Serialize)]
pub struct ForcedResponse {
    /// Model that ran.
    pub model: String,
    /// Waveform of the mesh stiffness variation.
    pub waveform: String,
    /// Its amplitude `eps`.
    pub eps: f64,
    /// Modal damping ratio.
    pub damping_ratio: f64,
    /// Input torque on the sun, N m.
    pub torque_nm: f64,
    /// The meshes' unloaded transmission error, its peaks at mesh harmonics 1, 2, ..., m.
    pub transmission_error_m: TransmissionError,
    /// Mesh-frequency harmonics kept.
    pub harmonics: usize,
    /// Base period, mesh periods.
    pub period: u32,
    /// Real unknowns of the balance at each speed.
    pub unknowns: usize,
    /// Sun speeds, rpm.
    pub sun_rpm: Vec<f64>,
    /// Mesh frequencies, Hz.
    pub mesh_hz: Vec<f64>,
    /// Per mesh.
    pub meshes: Vec<MeshResponse>,
    /// Per bearing and support with translational stiffness.
    pub bearings: Vec<BearingResponse>,
    /// The truncation estimate at each speed: the largest difference of the mesh
    /// deflections from the balance with half the harmonics, relative to the largest
    /// dynamic deflection ([`HarmonicBalance::halved`]; an estimate from above while the
    /// error falls at least fourfold per doubling).
    pub truncation: Vec<f64>,
    /// False where the stiffness jumps (rectangular waveform, damage window) and the
    /// highest kept excitation, `H f_mesh / q` with `H` the base harmonics, falls short
    /// of the highest natural frequency: the jumps then excite modes the balance leaves
    /// out, and [`ForcedResponse::truncation`] is no bound (raise the harmonics or use a
    /// smooth waveform). A smooth waveform's harmonics end, and it is always true.
    pub resolved: Vec<bool>,
    /// Highest natural frequency, Hz.
    pub highest_natural_hz: f64,
    /// True where some mesh force falls below zero: the teeth separate, and the linear
    /// model no longer holds there.
    pub contact_loss: Vec<bool>,
    /// Floquet growth rate at each speed, 1/s (with [`ResponseOptions::stability`]).
    pub growth_rate: Option<Vec<f64>>,
    /// Floquet unstable at each speed: the periodic response is not reached there.
    pub unstable: Option<Vec<bool>>,
    /// Natural frequencies of the elastic mode groups, Hz (the Campbell diagram's lines).
    pub mode_hz: Vec<f64>,
    /// The labelled peaks, in order of speed.
    pub peaks: Vec<Peak>,
}

impl ForcedResponse {
    /// The largest dynamic factor over the meshes at each speed, with its mesh index.
    pub fn worst_factor(&self) -> Vec<(f64, usize)> {
        (0..self.sun_rpm.len())
            .map(|j| {
                self.meshes
                    .iter()
                    .enumerate()
                    .map(|(m, r)| (r.dynamic_factor[j], m))
                    .fold((f64::NEG_INFINITY, 0), |a, b| if b.0 > a.0 { b } else { a })
            })
            .collect()
    }
}

/// The index and value of the largest entry of `v` (the first of equals; `(0, -inf)` for
/// an empty slice).
pub fn largest(v: &[f64]) -> (usize, f64) {
    v.iter().enumerate().fold(
        (0, f64::NEG_INFINITY),
        |a, (j, &x)| if x > a.1 { (j, x) } else { a },
    )
}

/// The errors of the options, all at once (paths `speed`, `torque`, `harmonics`).
pub fn option_errors(g: &Gearbox, s: &AnalysisSettings, o: &ResponseOptions) -> Vec<FieldError> {
    let mut e = Vec::new();
    if o.sun_rpm.is_empty() || o.sun_rpm.len() > MAX_POINTS {
        e.push(FieldError::new(
            "speed",
            format!("{} speeds", o.sun_rpm.len()),
            format!("a sweep takes 1 to {MAX_POINTS} speeds"),
        ));
    }
    if let Some(bad) = o
        .sun_rpm
        .iter()
        .find_map(|&r| crate::operating::speed_error("speed", r))
    {
        e.push(bad);
    }
    if !(o.torque > 0.0 && o.torque <= crate::loadsharing::MAX_TORQUE) {
        e.push(FieldError::new(
            "torque",
            format!("{} N m", short_number(o.torque)),
            format!(
                "the input torque must be positive and at most {:e} N m",
                crate::loadsharing::MAX_TORQUE
            ),
        ));
    }
    crate::simulate::transmission_error_errors(g, &o.transmission_error, o.harmonics, &mut e);
    let q = s.mesh_variation.damage_period(g) as usize;
    if !(1..=MAX_HARMONICS).contains(&o.harmonics) {
        e.push(FieldError::new(
            "harmonics",
            o.harmonics.to_string(),
            format!("from 1 to {MAX_HARMONICS} mesh-frequency harmonics"),
        ));
    } else {
        let meshes = 2 * g.planet_count();
        e.extend(unknowns_error(
            meshes,
            q,
            o.harmonics,
            &format!("{meshes} meshes"),
        ));
    }
    e
}

/// The error of `coordinates` unknown deflections (named by `what`) over a base period of
/// `q` mesh periods with `harmonics` mesh harmonics, when their real unknowns exceed
/// [`MAX_UNKNOWNS`].
fn unknowns_error(
    coordinates: usize,
    q: usize,
    harmonics: usize,
    what: &str,
) -> Option<FieldError> {
    let unknowns = coordinates * (2 * harmonics * q + 1);
    (unknowns > MAX_UNKNOWNS).then(|| {
        let most = (MAX_UNKNOWNS / coordinates).saturating_sub(1) / (2 * q);
        FieldError::new(
            "harmonics",
            harmonics.to_string(),
            format!(
                "{what} over a base period of {q} mesh periods with {harmonics} mesh harmonics make {unknowns} unknowns at each speed, above the {MAX_UNKNOWNS} a dense solve takes in about a second: keep at most {most} harmonics{}",
                if q > 1 { " (the damaged tooth makes the period long)" } else { "" }
            ),
        )
    })
}

/// Every mesh's complex amplitudes `E_ml = (A_l / 2) e^{-i 2 pi l gamma_m}` of the
/// transmission error `te` (peaks `[A_1, A_2, ...]` at the mesh harmonics, those of the
/// mesh's kind), each in its mesh's phase `gamma_m`:
/// `e_m(tau) = sum_l A_l cos(2 pi l (tau - gamma_m))` ([`transmission_error_at`]).
pub fn transmission_error_amplitudes(
    te: &TransmissionError,
    schedule: &crate::stiffness::MeshSchedule,
) -> Vec<Vec<C64>> {
    schedule
        .meshes
        .iter()
        .map(|m| {
            te.peaks(m.component)
                .iter()
                .enumerate()
                .map(|(i, a)| {
                    let l = (i + 1) as f64;
                    C64::from_polar(0.5 * a, -std::f64::consts::TAU * l * m.phase)
                })
                .collect()
        })
        .collect()
}

/// A mesh's unloaded transmission error at `tau` mesh periods from its complex amplitudes
/// `e` at mesh harmonics 1, 2, ... ([`Prepared::transmission_error`]), m.
pub fn transmission_error_at(e: &[C64], tau: f64) -> f64 {
    e.iter()
        .enumerate()
        .map(|(i, el)| {
            let l = (i + 1) as f64;
            2.0 * (el * C64::from_polar(1.0, std::f64::consts::TAU * l * tau)).re
        })
        .sum()
}

/// A bearing's springs: `(stiffness, deflection form in modal coordinates)` each.
pub type Springs = Vec<(f64, Vec<f64>)>;

/// The harmonic-balance system of gearbox `g` under `s` at input torque `torque`, with the
/// bearing outputs and mesh names.
pub struct Prepared {
    /// The system.
    pub system: HarmonicBalance,
    /// The input torque it is loaded with, N m.
    pub torque: f64,
    /// The mesh schedule (the harmonics of the balance's coefficients).
    pub schedule: crate::stiffness::MeshSchedule,
    /// Per mesh: its component.
    pub mesh_components: Vec<Component>,
    /// Per bearing: its component and its springs as `(stiffness, modal row)`.
    pub bearings: Vec<(Component, Springs)>,
    /// Mode group of each elastic mode (index into the modal analysis's groups, from 1),
    /// with its frequency, Hz.
    pub mode_group: Vec<(usize, f64)>,
    /// Per mesh, the complex amplitudes `E_ml` of its unloaded transmission error at the
    /// mesh harmonics `l = 1, 2, ...` (index `l - 1`),
    /// `e_m(t) = sum_l 2 Re{E_ml e^{i 2 pi l f_mesh t}}`, m (empty: none;
    /// [`Prepared::with_transmission_error`], [`transmission_error_at`]).
    pub transmission_error: Vec<Vec<C64>>,
}

impl Prepared {
    /// Highest natural frequency, Hz.
    pub fn highest_natural_hz(&self) -> f64 {
        self.mode_group.iter().map(|x| x.1).fold(0.0, f64::max)
    }

    /// Whether the balance resolves the response at `mesh_hz`: true unless something kinks
    /// the mesh forces (a stiffness that jumps, as a rectangular waveform or a damage
    /// window, or `kinks`: a loss of contact) while the highest kept excitation,
    /// `H f_mesh / q` with `H` the base harmonics, falls short of the highest natural
    /// frequency. Kinks ring every mode; a smooth stiffness's harmonics end.
    pub fn resolved(&self, mesh_hz: f64, kinks: bool) -> bool {
        let s = &self.schedule;
        let jumps = s.meshes.iter().any(|m| m.window.is_some())
            || (s.waveform == crate::stiffness::Waveform::Rectangular && s.amplitude > 0.0);
        let reach = self.system.harmonics as f64 / f64::from(self.system.period);
        !(jumps || kinks) || reach * mesh_hz >= self.highest_natural_hz()
    }

    /// Adds the unloaded transmission error `te` (peaks `[A_1, A_2, ...]` at the mesh
    /// frequency and its harmonics, m, per kind of mesh) to the meshes, each in its own
    /// phase: `e_m(tau) = sum_l A_l cos(2 pi l (tau - gamma_m))` along its deflection (a
    /// profile error that repeats on every tooth), a displacement excitation. The mesh force becomes
    /// `k_m(t) (d_m - e_m)`, so the modes are forced by `sum_m b_m k_m(t) e_m(t)`: its
    /// harmonics, the stiffness's convolved with the error's, go into the balance's
    /// forcing (and its mean into the static load).
    pub fn with_transmission_error(mut self, te: &TransmissionError) -> Self {
        if te.is_zero() {
            return self;
        }
        let q = self.system.period as i64;
        let h = self.system.harmonics as i64;
        let n = self.system.omega.len();
        let te = transmission_error_amplitudes(te, &self.schedule);
        let means: Vec<f64> = (0..te.len()).map(|m| self.schedule.mean(m)).collect();
        let mut forcing: Vec<(usize, Vec<C64>)> = Vec::new();
        for k in 0..=h {
            let mut f = vec![C64::new(0.0, 0.0); n];
            for (m, (k0, b)) in self.system.meshes.iter().enumerate() {
                let mut ke = C64::new(0.0, 0.0);
                for (i, &e) in te[m].iter().enumerate() {
                    let lq = (i as i64 + 1) * q;
                    ke += self.system.c(m, k - lq) * e + self.system.c(m, k + lq) * e.conj();
                    if k == lq {
                        ke += e * means[m];
                    }
                }
                let ke = ke * *k0;
                for (fi, bi) in f.iter_mut().zip(b) {
                    *fi += ke * *bi;
                }
            }
            if k == 0 {
                for (l, fi) in self.system.load.iter_mut().zip(&f) {
                    *l += fi.re;
                }
            } else {
                forcing.push((k as usize, f));
            }
        }
        self.system.forcing = forcing;
        self.transmission_error = te;
        self
    }
}

/// Builds the system of `g` under `s` at `torque` with `mesh_harmonics` mesh harmonics.
///
/// # Errors
/// Those of the modal analysis of the mean stiffness.
pub fn prepare(
    g: &Gearbox,
    s: &AnalysisSettings,
    torque: f64,
    mesh_harmonics: usize,
) -> Result<Prepared, AnalysisError> {
    let model = Model::new(g, s.model);
    let p = perturbation::prepare(g, &s.mesh_variation, &model)?;
    let coupling = Coupling::new(&p, &model, g.damping_ratio, s.perturbation.zeroth_order);
    let q = p.schedule.period as usize;
    let h = mesh_harmonics * q;
    let mut schedule = p.schedule.clone();
    schedule.harmonics = 2 * h;
    let variation = (0..schedule.meshes.len())
        .map(|m| {
            let mut c = schedule.coefficients(m);
            c[0] = C64::new(0.0, 0.0);
            c
        })
        .collect();
    let elastic: Vec<&crate::modal::Mode> = p
        .modes
        .modes
        .iter()
        .filter(|m| m.class != ModeClass::RigidBody)
        .collect();
    let (load, _, _) = crate::simulate::static_solution(&model, &p.modes, torque);
    let modal_row = |form: &[(usize, f64)]| -> Vec<f64> {
        elastic
            .iter()
            .map(|md| form.iter().map(|&(i, a)| a * md.shape[i]).sum())
            .collect()
    };
    let modal_load = modal_row(&load.iter().copied().enumerate().collect::<Vec<_>>());
    let bearings: Vec<(Component, Springs)> = model
        .bearing_springs()
        .into_iter()
        .map(|(c, springs)| {
            let rows = springs
                .iter()
                .map(|(k, form)| (*k, modal_row(form)))
                .collect();
            (c, rows)
        })
        .collect();
    let mode_group = elastic
        .iter()
        .map(|md| (md.group, md.frequency_hz))
        .collect();
    Ok(Prepared {
        torque,
        system: HarmonicBalance {
            omega: coupling.omega.clone(),
            zeta: coupling.zeta,
            meshes: coupling.meshes.clone(),
            variation,
            load: modal_load,
            harmonics: h,
            period: p.schedule.period,
            forcing: Vec::new(),
        },
        mesh_components: schedule.meshes.iter().map(|m| m.component).collect(),
        schedule,
        bearings,
        mode_group,
        transmission_error: Vec::new(),
    })
}

/// Sample phases over the base period (in base periods, [0, 1)): an even grid with both
/// sides of every stiffness breakpoint, where a piecewise-constant force jumps.
fn sample_phases(p: &Prepared) -> Vec<f64> {
    let h = p.system.harmonics;
    let count = (16 * h).max(256);
    let q = f64::from(p.system.period);
    let mut x: Vec<f64> = (0..count).map(|i| i as f64 / count as f64).collect();
    for b in p.schedule.breakpoints() {
        let b = b / q;
        x.push((b + 1e-9).rem_euclid(1.0));
        x.push((b - 1e-9).rem_euclid(1.0));
    }
    x
}

/// What one speed gives.
struct AtSpeed {
    max_force: Vec<f64>,
    min_force: Vec<f64>,
    dte_pp: Vec<f64>,
    bearing_max: Vec<f64>,
    bearing_dynamic: Vec<f64>,
    truncation: f64,
}

/// Evaluates a solution over the samples: per mesh its force range and deflection range,
/// per bearing its largest resultant and largest dynamic resultant, and the means.
struct Evaluator<'a> {
    p: &'a Prepared,
    phases: Vec<f64>,
    /// `stiffness[m][s]`: `k0_m s_m` at each sample, N/m.
    stiffness: Vec<Vec<f64>>,
    /// `z[s][k] = e^{i 2 pi k x_s}`, k = 0..=H.
    z: Vec<Vec<C64>>,
    /// Mean relative stiffness `s̄_m` per mesh.
    mean_stiffness: Vec<f64>,
    /// The unloaded transmission error at each sample (`[m][s]`, m; empty: none).
    te: Vec<Vec<f64>>,
}

struct Evaluated {
    force: Vec<(f64, f64, f64)>,
    deflection_pp: Vec<f64>,
    bearing: Vec<(f64, f64, f64)>,
}

impl<'a> Evaluator<'a> {
    fn new(p: &'a Prepared) -> Self {
        let phases = sample_phases(p);
        let mean_stiffness = (0..p.system.meshes.len())
            .map(|m| p.schedule.mean(m))
            .collect();
        let q = f64::from(p.system.period);
        let stiffness = p
            .system
            .meshes
            .iter()
            .enumerate()
            .map(|(m, (k0, _))| {
                phases
                    .iter()
                    .map(|&x| k0 * p.schedule.value(m, x * q))
                    .collect()
            })
            .collect();
        let z = phases
            .iter()
            .map(|&x| {
                (0..=p.system.harmonics)
                    .map(|k| C64::from_polar(1.0, std::f64::consts::TAU * k as f64 * x))
                    .collect()
            })
            .collect();
        let te = p
            .transmission_error
            .iter()
            .map(|e| {
                phases
                    .iter()
                    .map(|&x| transmission_error_at(e, q * x))
                    .collect()
            })
            .collect();
        Evaluator {
            p,
            phases,
            te,
            stiffness,
            z,
            mean_stiffness,
        }
    }

    fn series(&self, c: &[C64], s: usize) -> f64 {
        hb::series_at(c, &self.z[s])
    }

    /// The largest difference of the mesh deflections of `b` from `a`'s, relative to the
    /// largest dynamic deflection of `a` (0 when `a` has none).
    fn difference(&self, a: &Periodic, b: &Periodic) -> f64 {
        let (mut worst, mut scale) = (0.0f64, 0.0f64);
        for (da, db) in a.deflection.iter().zip(&b.deflection) {
            for s in 0..self.phases.len() {
                let va = self.series(da, s);
                worst = worst.max((va - self.series(db, s)).abs());
                scale = scale.max((va - da[0].re).abs());
            }
        }
        if scale > 0.0 {
            worst / scale
        } else {
            0.0
        }
    }

    /// Per mesh `(max force, min force, mean force)`, its deflection's peak-to-peak, and
    /// per bearing `(max resultant, max dynamic resultant, mean resultant)`.
    fn evaluate(&self, sol: &Periodic) -> Evaluated {
        let samples = self.phases.len();
        let mut force = Vec::new();
        let mut deflection_pp = Vec::new();
        for (m, d) in sol.deflection.iter().enumerate() {
            let (mut hi, mut lo, mut dhi, mut dlo) = (
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
            );
            for s in 0..samples {
                let v = self.series(d, s);
                let e = self.te.get(m).map_or(0.0, |t| t[s]);
                let w = self.stiffness[m][s] * (v - e);
                hi = hi.max(w);
                lo = lo.min(w);
                dhi = dhi.max(v);
                dlo = dlo.min(v);
            }
            // The mean force from the harmonics, `k0 (s̄ d_0 + sum_{j != 0} c_-j d_j)`: the
            // term that the balance at harmonic 0 sets against the load, so the means
            // carry the torque exactly, whatever the truncation.
            let (k0, _) = &self.p.system.meshes[m];
            let c = &self.p.system.variation[m];
            // Less the mean of `k e`, `2 k0 sum_l Re{conj(c_lq) E_l}`, with a transmission
            // error.
            let q = self.p.system.period as usize;
            let ke = self.p.transmission_error.get(m).map_or(0.0, |e| {
                e.iter()
                    .enumerate()
                    .map(|(i, el)| {
                        let c_lq = c.get((i + 1) * q).copied().unwrap_or_default();
                        2.0 * (c_lq.conj() * el).re
                    })
                    .sum()
            });
            let mean = k0
                * (self.mean_stiffness[m] * d[0].re
                    + 2.0
                        * d[1..]
                            .iter()
                            .zip(&c[1..])
                            .map(|(dj, cj)| (cj.conj() * dj).re)
                            .sum::<f64>()
                    - ke);
            force.push((hi, lo, mean));
            deflection_pp.push(dhi - dlo);
        }
        let bearing = self
            .p
            .bearings
            .iter()
            .map(|(_, springs)| {
                let series: Vec<Vec<C64>> = springs
                    .iter()
                    .map(|(k, row)| sol.output(row).iter().map(|c| c * *k).collect())
                    .collect();
                let mean: f64 = series.iter().map(|c| c[0].re.powi(2)).sum::<f64>().sqrt();
                let (mut hi, mut dyn_hi) = (0.0f64, 0.0f64);
                for s in 0..samples {
                    let (mut r, mut d) = (0.0, 0.0);
                    for c in &series {
                        let v = self.series(c, s);
                        r += v * v;
                        d += (v - c[0].re).powi(2);
                    }
                    hi = hi.max(r.sqrt());
                    dyn_hi = dyn_hi.max(d.sqrt());
                }
                (hi, dyn_hi, mean)
            })
            .collect();
        Evaluated {
            force,
            deflection_pp,
            bearing,
        }
    }
}

/// Computes the forced response of gearbox `g` under `s` (its model, mesh variation and
/// damage) for `o`; `progress` receives the number of speeds done.
///
/// # Errors
/// [`AnalysisError::Invalid`] for options that break a rule ([`option_errors`], and a
/// torque whose static mesh deflection is beyond the linear model's range), with the
/// gearbox's own errors; those of the modal analysis; [`AnalysisError::SimulationFailed`]
/// when the balance is singular at a speed (an undamped gearbox on a resonance).
pub fn forced_response(
    g: &Gearbox,
    s: &AnalysisSettings,
    o: &ResponseOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<ForcedResponse, AnalysisError> {
    let mut errors = s.validate(g).err().map(|e| e.errors).unwrap_or_default();
    errors.extend(option_errors(g, s, o));
    if !errors.is_empty() {
        return Err(InvalidGearbox { errors }.into());
    }
    let p = prepare(g, s, o.torque, o.harmonics)?.with_transmission_error(&o.transmission_error);
    let ev = Evaluator::new(&p);
    let QuasiStatic {
        solution: quasi,
        evaluated: qs,
        sense,
    } = quasi_static(&p, &ev)?;
    let limit = crate::simulate::deflection_limit(g);
    let largest = quasi
        .deflection
        .iter()
        .map(|d| d[0].re.abs())
        .fold(0.0, f64::max);
    if largest.is_nan() || largest > limit {
        return Err(InvalidGearbox {
            errors: vec![FieldError::new(
                "torque",
                format!("{} N m", short_number(o.torque)),
                format!(
                    "the static mesh deflection under it ({} mm) must be at most the smallest module ({} mm): the linear mesh model needs deflections well below a tooth's size",
                    crate::simulate::sig(largest * 1e3),
                    crate::simulate::sig(limit * 1e3)
                ),
            )],
        }
        .into());
    }
    let kin = Kinematics::of(g);
    let mesh_hz: Vec<f64> = o.sun_rpm.iter().map(|&r| kin.mesh_hz(r)).collect();
    let halved = p.system.halved();
    let done = AtomicUsize::new(0);
    let results: Vec<Option<AtSpeed>> = mesh_hz
        .par_iter()
        .map(|&f| {
            let sol = p.system.solve(f)?;
            let half = halved.solve(f)?;
            let mut e = ev.evaluate(&sol);
            turn(&mut e, &sense);
            let truncation = ev.difference(&sol, &half);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
            Some(AtSpeed {
                max_force: e.force.iter().map(|x| x.0).collect(),
                min_force: e.force.iter().map(|x| x.1).collect(),
                dte_pp: e.deflection_pp,
                bearing_max: e.bearing.iter().map(|x| x.0).collect(),
                bearing_dynamic: e.bearing.iter().map(|x| x.1).collect(),
                truncation,
            })
        })
        .collect();
    let mut at = Vec::with_capacity(results.len());
    for (r, rpm) in results.into_iter().zip(&o.sun_rpm) {
        match r {
            Some(x) => at.push(x),
            None => {
                return Err(AnalysisError::SimulationFailed {
                    cause: format!(
                        "the harmonic balance is singular at {} rpm (an undamped resonance): give the gearbox a damping ratio",
                        short_number(*rpm)
                    ),
                })
            }
        }
    }
    let meshes: Vec<MeshResponse> = p
        .mesh_components
        .iter()
        .enumerate()
        .map(|(m, c)| {
            let w0 = qs.force[m].2;
            MeshResponse {
                name: c.label(),
                key: c.key(),
                static_force_n: w0,
                quasi_static_max_n: qs.force[m].0,
                static_te_pp_m: qs.deflection_pp[m],
                max_force_n: at.iter().map(|a| a.max_force[m]).collect(),
                min_force_n: at.iter().map(|a| a.min_force[m]).collect(),
                dynamic_factor: at.iter().map(|a| a.max_force[m] / w0).collect(),
                dte_pp_m: at.iter().map(|a| a.dte_pp[m]).collect(),
            }
        })
        .collect();
    let bearings = p
        .bearings
        .iter()
        .enumerate()
        .map(|(b, (c, _))| BearingResponse {
            name: c.label(),
            key: c.key(),
            static_force_n: qs.bearing[b].2,
            max_force_n: at.iter().map(|a| a.bearing_max[b]).collect(),
            dynamic_amplitude_n: at.iter().map(|a| a.bearing_dynamic[b]).collect(),
        })
        .collect();
    let (growth_rate, unstable) = if o.stability {
        let map = crate::stability::stability_map(
            g,
            s,
            &o.sun_rpm,
            &[s.mesh_variation.amplitude],
            &|_| {},
        )?;
        (
            Some(map.growth_rate[0].clone()),
            Some(map.floquet_unstable[0].clone()),
        )
    } else {
        (None, None)
    };
    let resolved = mesh_hz.iter().map(|&f| p.resolved(f, false)).collect();
    let mut mode_hz: Vec<(usize, f64)> = p.mode_group.clone();
    mode_hz.dedup_by_key(|x| x.0);
    let mut out = ForcedResponse {
        model: s.model.name().into(),
        waveform: s.mesh_variation.waveform.name().into(),
        eps: s.mesh_variation.amplitude,
        damping_ratio: g.damping_ratio,
        torque_nm: o.torque,
        transmission_error_m: o.transmission_error.clone(),
        harmonics: o.harmonics,
        period: p.system.period,
        unknowns: p.system.unknowns(),
        sun_rpm: o.sun_rpm.clone(),
        mesh_hz,
        meshes,
        bearings,
        truncation: at.iter().map(|a| a.truncation).collect(),
        resolved,
        highest_natural_hz: p.highest_natural_hz(),
        contact_loss: at
            .iter()
            .map(|a| a.min_force.iter().any(|&w| w < 0.0))
            .collect(),
        growth_rate,
        unstable,
        mode_hz: mode_hz.iter().map(|x| x.1).collect(),
        peaks: Vec::new(),
    };
    out.peaks = peaks(&p, &out);
    check_finite(&out)?;
    Ok(out)
}

/// Every number of the result is finite, or the error names the first that is not.
fn check_finite(r: &ForcedResponse) -> Result<(), AnalysisError> {
    let mut series: Vec<(String, &Vec<f64>)> = vec![("truncation".into(), &r.truncation)];
    for m in &r.meshes {
        series.push((format!("{} maximum force", m.name), &m.max_force_n));
        series.push((format!("{} minimum force", m.name), &m.min_force_n));
        series.push((format!("{} dynamic factor", m.name), &m.dynamic_factor));
        series.push((format!("{} transmission error", m.name), &m.dte_pp_m));
    }
    for b in &r.bearings {
        series.push((format!("{} force", b.name), &b.max_force_n));
        series.push((format!("{} dynamic force", b.name), &b.dynamic_amplitude_n));
    }
    if let Some(g) = &r.growth_rate {
        series.push(("Floquet growth rate".into(), g));
    }
    for (name, v) in series {
        if let Some(j) = v.iter().position(|x| !x.is_finite()) {
            return Err(AnalysisError::SimulationFailed {
                cause: format!(
                    "the {name} at {} rpm is not a finite number: the gearbox's values are out of the range the balance can represent",
                    short_number(r.sun_rpm[j])
                ),
            });
        }
    }
    let statics = r
        .meshes
        .iter()
        .map(|m| {
            (
                m.name.as_str(),
                [m.static_force_n, m.quasi_static_max_n, m.static_te_pp_m],
            )
        })
        .chain(
            r.bearings
                .iter()
                .map(|b| (b.name.as_str(), [b.static_force_n, 0.0, 0.0])),
        );
    for (name, v) in statics {
        if v.iter().any(|x| !x.is_finite()) {
            return Err(AnalysisError::SimulationFailed {
                cause: format!("the static solution of the {name} is not a finite number"),
            });
        }
    }
    Ok(())
}

/// What the nonlinear contact analysis takes beyond [`ResponseOptions`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactOptions {
    /// Separation at which the back flanks meet, m (`None`: they never do).
    pub backlash: Option<f64>,
    /// Radial clearance of every planet bearing, m: the planet's centre moves freely
    /// within it of its pin's centre (half a bearing's diametral internal clearance;
    /// `None`: the bearings are linear springs).
    pub bearing_clearance: Option<f64>,
    /// Samples of the base period for the frequency-time transform.
    pub samples: usize,
    /// Floquet stability every this many orbits (and beside every fold; 0: none).
    pub floquet_every: usize,
}

impl Default for ContactOptions {
    fn default() -> Self {
        ContactOptions {
            backlash: None,
            bearing_clearance: None,
            samples: 512,
            floquet_every: 5,
        }
    }
}

/// Where the branch turns back: a jump of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct Fold {
    /// Sun speed, rpm.
    pub sun_rpm: f64,
    /// Mesh frequency, Hz.
    pub mesh_hz: f64,
    /// The largest dynamic factor there.
    pub dynamic_factor: f64,
    /// `up-sweep` (the branch turns back while the speed rose: a rising speed jumps off
    /// it here) or `down-sweep`.
    pub sweep: String,
}

/// The branch of periodic orbits with nonlinear contact over a speed range.
#[derive(Debug, Clone, Serialize)]
pub struct ContactResponse {
    /// Model that ran.
    pub model: String,
    /// Waveform of the mesh stiffness variation.
    pub waveform: String,
    /// Its amplitude.
    pub eps: f64,
    /// Modal damping ratio.
    pub damping_ratio: f64,
    /// Input torque, N m.
    pub torque_nm: f64,
    /// Mesh harmonics kept.
    pub harmonics: usize,
    /// Backlash, m (none: the back flanks never meet).
    pub backlash_m: Option<f64>,
    /// Radial clearance of the planet bearings, m (none: linear bearings).
    pub bearing_clearance_m: Option<f64>,
    /// The meshes' unloaded transmission error, its peaks at mesh harmonics 1, 2, ..., m
    /// (the flanks touch while the deflection exceeds it).
    pub transmission_error_m: TransmissionError,
    /// Samples of the period.
    pub samples: usize,
    /// Mean static force per mesh (the linear quasi-static one), N.
    pub static_force_n: Vec<f64>,
    /// Per orbit, in order along the branch: sun speed, rpm.
    pub sun_rpm: Vec<f64>,
    /// Mesh frequency, Hz.
    pub mesh_hz: Vec<f64>,
    /// Largest dynamic factor over the meshes.
    pub dynamic_factor: Vec<f64>,
    /// Largest fraction of the period a mesh is out of contact.
    pub separated: Vec<f64>,
    /// With bearing clearance: per orbit, the largest fraction of the period a planet is
    /// off its pin (its bearing within the clearance; empty without clearance).
    pub bearing_free: Vec<f64>,
    /// With bearing clearance: per orbit, the largest planet-bearing force over the
    /// period and the planets, N (empty without clearance).
    pub bearing_force_n: Vec<f64>,
    /// With bearing clearance: the planet-bearing force of the quasi-static orbit
    /// (mesh frequency 0) with the clearance, N (the same on every planet when they
    /// share equally; 0 without clearance).
    pub static_bearing_force_n: f64,
    /// Floquet spectral radius where computed.
    pub spectral_radius: Vec<Option<f64>>,
    /// Stable where computed.
    pub stable: Vec<Option<bool>>,
    /// False where a mesh loses contact (or the stiffness jumps) and the kept harmonics
    /// fall short of the highest natural frequency: each loss and regain of contact rings
    /// every mode, and the orbit is then only approximate (raise the harmonics).
    pub resolved: Vec<bool>,
    /// Highest natural frequency, Hz.
    pub highest_natural_hz: f64,
    /// The folds.
    pub folds: Vec<Fold>,
    /// Where the branch, having turned back, left the speed range through its start, sun
    /// rpm (at zero speed, or further beyond the start than the range is long); the orbits
    /// past it are not traced, and the range's end is not reached
    /// ([`nonlinear::Branch::left_range`]). `None` when the branch reached the end.
    pub left_range_rpm: Option<f64>,
}

/// The system of `p` with every mesh turned to deflect positively in compression (the
/// sense of its static force: contact is lost when the deflection falls below zero), and
/// the mean static force of every mesh, N.
///
/// # Errors
/// [`AnalysisError::SimulationFailed`] when the quasi-static balance is singular or a
/// static force underflows.
pub fn contact_system(p: &Prepared) -> Result<(HarmonicBalance, Vec<f64>), AnalysisError> {
    contact_system_turned(p).map(|(s, f, _)| (s, f))
}

/// [`contact_system`] and the sign each mesh was turned by.
///
/// # Errors
/// As [`contact_system`].
pub fn contact_system_turned(
    p: &Prepared,
) -> Result<(HarmonicBalance, Vec<f64>, Vec<f64>), AnalysisError> {
    let q = quasi_static(p, &Evaluator::new(p))?;
    let mut system = p.system.clone();
    for ((_, b), sg) in system.meshes.iter_mut().zip(&q.sense) {
        b.iter_mut().for_each(|v| *v *= sg);
    }
    Ok((
        system,
        q.evaluated.force.iter().map(|f| f.2).collect(),
        q.sense,
    ))
}

/// The quasi-static solution, evaluated with every mesh turned to its sense of compression.
struct QuasiStatic {
    solution: Periodic,
    evaluated: Evaluated,
    /// Per mesh, the sign of its static force in the model's deflection: the torque
    /// presses every mesh's teeth together, whatever the sign of the model's deflection
    /// (the paper model's ring-planet deflections are negative under it).
    sense: Vec<f64>,
}

/// Mesh forces in each mesh's sense of compression (`sense`, [`QuasiStatic::sense`]).
fn turn(e: &mut Evaluated, sense: &[f64]) {
    for (f, s) in e.force.iter_mut().zip(sense) {
        if *s < 0.0 {
            *f = (-f.1, -f.0, -f.2);
        }
    }
}

/// Solves and evaluates the quasi-static balance of `p` (at mesh frequency 0), each mesh
/// turned to its sense of compression.
///
/// # Errors
/// [`AnalysisError::SimulationFailed`] when the balance is singular or a static force is
/// not a normal positive number (the dynamic factor divides by it).
fn quasi_static(p: &Prepared, ev: &Evaluator) -> Result<QuasiStatic, AnalysisError> {
    let solution = p
        .system
        .solve(0.0)
        .ok_or_else(|| AnalysisError::SimulationFailed {
            cause: "the quasi-static balance is singular".into(),
        })?;
    let mut evaluated = ev.evaluate(&solution);
    let sense: Vec<f64> = evaluated.force.iter().map(|f| f.2.signum()).collect();
    turn(&mut evaluated, &sense);
    if let Some((m, f)) = evaluated
        .force
        .iter()
        .enumerate()
        .find(|(_, f)| !(f.2.is_normal() && f.2 > 0.0))
    {
        return Err(AnalysisError::SimulationFailed {
            cause: format!(
                "the static force of the {} under {} N m is {} N: it underflows (a torque too small for double precision, or masses and stiffnesses too many orders of magnitude apart), and the dynamic factor has nothing to be taken against",
                p.mesh_components[m].label(),
                short_number(p.torque),
                short_number(f.2)
            ),
        });
    }
    Ok(QuasiStatic {
        solution,
        evaluated,
        sense,
    })
}

/// The errors of the contact options `c` for gearbox `g` under `s`, beside
/// [`option_errors`]: the backlash and the planet-bearing clearance each positive and at
/// most the smallest module (the largest deflection the model is run to), and the
/// clearance only with a model whose planets sit on bearings (not the torsional one); the
/// bearings' coordinates join the meshes' among the unknowns, under the same bound.
pub fn contact_option_errors(
    g: &Gearbox,
    s: &AnalysisSettings,
    o: &ResponseOptions,
    c: &ContactOptions,
) -> Vec<FieldError> {
    let mut errors = Vec::new();
    crate::simulate::backlash_errors(g, c.backlash, &mut errors);
    let before = errors.len();
    crate::simulate::bearing_clearance_errors(g, s.model, c.bearing_clearance, &mut errors);
    if c.bearing_clearance.is_some()
        && errors.len() == before
        && (1..=MAX_HARMONICS).contains(&o.harmonics)
    {
        let q = s.mesh_variation.damage_period(g) as usize;
        let meshes = 2 * g.planet_count();
        // (Only where the meshes alone are within the bound: else option_errors said it.)
        if unknowns_error(meshes, q, o.harmonics, "").is_none() {
            let coordinates = 2 * meshes;
            errors.extend(unknowns_error(
                coordinates,
                q,
                o.harmonics,
                &format!("with the planet-bearing clearance, {coordinates} coordinates (the meshes and the bearings' two directions)"),
            ));
        }
    }
    errors
}

/// Adds the planet bearings of `p` to `system` as coordinates after its meshes (each
/// bearing's two springs, with no stiffness variation), for a balance with bearing
/// clearance; the pairs of coordinates, one per planet.
pub fn add_planet_bearings(system: &mut HarmonicBalance, p: &Prepared) -> Vec<[usize; 2]> {
    let len = system
        .variation
        .first()
        .map_or(2 * system.harmonics + 1, Vec::len);
    let mut pairs = Vec::new();
    for (component, springs) in &p.bearings {
        if !matches!(component, Component::PlanetBearing(_)) || springs.len() != 2 {
            continue;
        }
        let first = system.meshes.len();
        for spring in springs {
            system.meshes.push(spring.clone());
            system.variation.push(vec![C64::new(0.0, 0.0); len]);
        }
        pairs.push([first, first + 1]);
    }
    pairs
}

/// Traces the periodic orbits of `g` under `s` with nonlinear contact from the first to
/// the last speed of `o` (its torque and harmonics; its stability flag is ignored: `c`
/// says where Floquet runs).
///
/// # Errors
/// As [`forced_response`] for the options; [`AnalysisError::SimulationFailed`] when the
/// continuation does not converge.
pub fn contact_response(
    g: &Gearbox,
    s: &AnalysisSettings,
    o: &ResponseOptions,
    c: &ContactOptions,
) -> Result<ContactResponse, AnalysisError> {
    let mut errors = s.validate(g).err().map(|e| e.errors).unwrap_or_default();
    errors.extend(option_errors(g, s, o));
    if o.sun_rpm.len() < 2 {
        errors.push(FieldError::new(
            "speed",
            format!("{} speeds", o.sun_rpm.len()),
            "the continuation runs between two speeds",
        ));
    }
    errors.extend(contact_option_errors(g, s, o, c));
    if !errors.is_empty() {
        return Err(InvalidGearbox { errors }.into());
    }
    let p = prepare(g, s, o.torque, o.harmonics)?.with_transmission_error(&o.transmission_error);
    let (mut system, static_force, sense) = contact_system_turned(&p)?;
    let pairs = match c.bearing_clearance {
        Some(_) => add_planet_bearings(&mut system, &p),
        None => Vec::new(),
    };
    let mut nl = nonlinear::NonlinearBalance::new(
        &system,
        &p.schedule,
        nonlinear::Contact {
            backlash: c.backlash,
        },
        c.samples,
    );
    if !p.transmission_error.is_empty() {
        nl = nl.with_transmission_error(&p.transmission_error, &sense);
    }
    let mut static_bearing_force = 0.0;
    if let Some(clearance) = c.bearing_clearance {
        nl = nl.with_bearing_clearance(clearance, pairs);
        // The quasi-static orbit with the clearance: each planet pressed onto its pin.
        let start = system
            .solve(0.0)
            .ok_or_else(|| AnalysisError::SimulationFailed {
                cause: "the quasi-static balance is singular".into(),
            })?;
        let x0 = system.unknowns_of(&start.deflection);
        let (x, it) = nl
            .solve(0.0, &x0)
            .ok_or_else(|| AnalysisError::SimulationFailed {
                cause: "the quasi-static orbit with the planet-bearing clearance did not converge"
                    .into(),
            })?;
        static_bearing_force = nl
            .orbit(0.0, x, it, false)
            .bearing_force
            .iter()
            .copied()
            .fold(0.0, f64::max);
    }
    let kin = Kinematics::of(g);
    let (lo, hi) = (o.sun_rpm[0], o.sun_rpm[o.sun_rpm.len() - 1]);
    let (from_hz, to_hz) = (kin.mesh_hz(lo), kin.mesh_hz(hi));
    let trace = |max_step: f64| {
        nl.continuation(&nonlinear::ContinuationOptions {
            from_hz,
            to_hz,
            max_step,
            floquet_every: c.floquet_every,
            ..Default::default()
        })
    };
    let coarse = nonlinear::ContinuationOptions::default().max_step;
    let mut branch = trace(coarse).map_err(|cause| AnalysisError::SimulationFailed { cause })?;
    // A branch that left the range through its start has so far always been a long step
    // past a sharp peak landing on the branch below the start (the paper's gearbox with
    // 20 um of clearance over 100 to 6000 rpm: from 108 to 85 rpm in one step), so it is
    // traced once more with steps ten times shorter, and kept if that gets further.
    if branch.left_range.is_some() {
        let reach = |b: &nonlinear::Branch| {
            b.orbits
                .iter()
                .map(|o| (o.mesh_hz - from_hz) / (to_hz - from_hz))
                .fold(f64::NEG_INFINITY, f64::max)
        };
        if let Ok(fine) = trace(0.1 * coarse) {
            if reach(&fine) > reach(&branch) {
                branch = fine;
            }
        }
    }
    let factor = |orbit: &nonlinear::Orbit| {
        orbit
            .max_force
            .iter()
            .zip(&static_force)
            .map(|(w, s)| w / s)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let folds = branch
        .folds
        .iter()
        .map(|&i| {
            let o = &branch.orbits[i];
            let rising = o.mesh_hz > branch.orbits[i - 1].mesh_hz;
            Fold {
                sun_rpm: kin.sun_rpm(o.mesh_hz),
                mesh_hz: o.mesh_hz,
                dynamic_factor: factor(o),
                sweep: if rising { "up-sweep" } else { "down-sweep" }.into(),
            }
        })
        .collect();
    let out = ContactResponse {
        model: s.model.name().into(),
        waveform: s.mesh_variation.waveform.name().into(),
        eps: s.mesh_variation.amplitude,
        damping_ratio: g.damping_ratio,
        torque_nm: o.torque,
        harmonics: o.harmonics,
        backlash_m: c.backlash,
        bearing_clearance_m: c.bearing_clearance,
        transmission_error_m: o.transmission_error.clone(),
        samples: nl.samples(),
        static_force_n: static_force.clone(),
        sun_rpm: branch
            .orbits
            .iter()
            .map(|x| kin.sun_rpm(x.mesh_hz))
            .collect(),
        mesh_hz: branch.orbits.iter().map(|x| x.mesh_hz).collect(),
        dynamic_factor: branch.orbits.iter().map(factor).collect(),
        separated: branch.orbits.iter().map(|x| x.separated).collect(),
        bearing_free: match c.bearing_clearance {
            Some(_) => branch.orbits.iter().map(|x| x.bearing_free).collect(),
            None => Vec::new(),
        },
        bearing_force_n: branch
            .orbits
            .iter()
            .filter_map(|x| x.bearing_force.iter().copied().reduce(f64::max))
            .collect(),
        static_bearing_force_n: static_bearing_force,
        spectral_radius: branch.orbits.iter().map(|x| x.spectral_radius).collect(),
        stable: branch.orbits.iter().map(|x| x.stable()).collect(),
        resolved: branch
            .orbits
            .iter()
            .map(|x| p.resolved(x.mesh_hz, x.separated > 0.0 || x.bearing_free > 0.0))
            .collect(),
        highest_natural_hz: p.highest_natural_hz(),
        folds,
        left_range_rpm: branch.left_range.map(|f| kin.sun_rpm(f)),
    };
    if let Some(j) = out.bearing_force_n.iter().position(|v| !v.is_finite()) {
        return Err(AnalysisError::SimulationFailed {
            cause: format!(
                "the planet-bearing force at {} rpm is not a finite number",
                short_number(out.sun_rpm[j])
            ),
        });
    }
    if let Some(j) = out.dynamic_factor.iter().position(|v| !v.is_finite()) {
        return Err(AnalysisError::SimulationFailed {
            cause: format!(
                "the dynamic factor at {} rpm is not a finite number",
                short_number(out.sun_rpm[j])
            ),
        });
    }
    Ok(out)
}

/// Indices of the local maxima of `v` that stand [`PEAK_PROMINENCE`] above the higher of
/// the lowest values between them and the nearest higher point on either side.
pub fn prominent_maxima(v: &[f64]) -> Vec<usize> {
    let n = v.len();
    let mut out = Vec::new();
    for i in 0..n {
        let left_ok = i == 0 || v[i] > v[i - 1];
        let right_ok = i + 1 == n || v[i] >= v[i + 1];
        if !(left_ok && right_ok) || i == 0 || i + 1 == n {
            continue;
        }
        let base = |range: &mut dyn Iterator<Item = usize>| {
            let mut low = v[i];
            for j in range {
                if v[j] > v[i] {
                    break;
                }
                low = low.min(v[j]);
            }
            low
        };
        let left = base(&mut (0..i).rev());
        let right = base(&mut (i + 1..n));
        let floor = left.max(right);
        if v[i] - floor >= PEAK_PROMINENCE * v[i].abs() {
            out.push(i);
        }
    }
    out
}

/// The peaks of the largest dynamic factor, each labelled from its speed's solution.
fn peaks(p: &Prepared, r: &ForcedResponse) -> Vec<Peak> {
    let worst = r.worst_factor();
    let values: Vec<f64> = worst.iter().map(|w| w.0 - 1.0).collect();
    let mut idx = prominent_maxima(&values);
    idx.sort_by(|&a, &b| values[b].total_cmp(&values[a]));
    idx.truncate(MAX_PEAKS);
    idx.sort_unstable();
    let q = f64::from(p.system.period);
    idx.into_iter()
        .filter_map(|j| {
            let (factor, m) = worst[j];
            if values[j] <= 0.0 {
                return None;
            }
            let sol = p.system.solve(r.mesh_hz[j])?;
            let b = &p.system.meshes[m].1;
            // The dynamic deflection of mesh m split by mode group and harmonic.
            let mut parts: Vec<(usize, usize, f64)> = Vec::new();
            let mut total = 0.0;
            for (k, y) in sol.modal.iter().enumerate().skip(1) {
                for (i, &(group, _)) in p.mode_group.iter().enumerate() {
                    let v = (y[i] * b[i]).norm_sqr();
                    total += v;
                    match parts.iter_mut().find(|x| x.0 == group && x.1 == k) {
                        Some(x) => x.2 += v,
                        None => parts.push((group, k, v)),
                    }
                }
            }
            let best = parts.iter().max_by(|a, b| a.2.total_cmp(&b.2))?;
            let mode_hz = p
                .mode_group
                .iter()
                .find(|x| x.0 == best.0)
                .map(|x| x.1)
                .unwrap_or(0.0);
            let order = best.1 as f64 / q;
            Some(Peak {
                sun_rpm: r.sun_rpm[j],
                mesh_hz: r.mesh_hz[j],
                dynamic_factor: factor,
                mesh: r.meshes[m].name.clone(),
                mode_group: best.0,
                mode_hz,
                order,
                excitation_hz: order * r.mesh_hz[j],
                share: if total > 0.0 {
                    (best.2 / total).sqrt()
                } else {
                    0.0
                },
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prominent_maxima_skip_ripples() {
        let v = [1.0, 1.2, 1.0, 1.001, 1.0005, 1.5, 1.4, 1.43, 1.0];
        assert_eq!(prominent_maxima(&v), vec![1, 5]);
    }
}
