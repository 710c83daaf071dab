//! The time integration of [`super::simulate`]: the mesh stiffness tracked over time, the
//! bearing faults' impacts, the Newmark steps (with the one-step maps of recurring
//! stiffness states reused) and the sensor recording each sample.

use super::clearance::Clearance;
use super::newmark::{self, Newmark};
use super::{
    deflection_limit, dense, rng, sig, BearingFault, Setup, Simulation, SimulationSettings,
    MAX_CACHED_STATES, TAU,
};
use crate::error::AnalysisError;
use crate::gearbox::Gearbox;
use crate::geometry::Kinematics;
use crate::model::{Component, Model};
use crate::response::nonlinear::{Contact, Flank};
use crate::stiffness::MeshSchedule;

/// Per mesh its mean stiffness and deflection form, and the stiffness without the meshes.
pub(super) struct Meshes {
    n: usize,
    terms: Vec<(f64, Vec<(usize, f64)>)>,
    /// The bearing and support stiffness: K0 without its mesh part (row-major).
    fixed: Vec<f64>,
}

impl Meshes {
    pub(super) fn new(
        model: &Model,
        mats: &crate::model::Matrices,
        schedule: &MeshSchedule,
    ) -> Self {
        let terms = schedule
            .meshes
            .iter()
            .map(|sig| {
                let t = model
                    .terms
                    .iter()
                    .find(|t| t.component == sig.component)
                    .expect("every mesh of the schedule is a term of its model");
                (t.coefficient.eval(&model.symbols), model.numeric_form(t))
            })
            .collect();
        let fixed = dense(&(&mats.stiffness - &mats.mesh_stiffness));
        Meshes {
            n: model.dof(),
            terms,
            fixed,
        }
    }

    /// The stiffness matrix at relative mesh stiffnesses `s` into `k`.
    fn build(&self, s: &[f64], k: &mut [f64]) {
        let n = self.n;
        k.copy_from_slice(&self.fixed);
        for ((k0, form), si) in self.terms.iter().zip(s) {
            let w = k0 * si;
            for &(i, a) in form {
                for &(j, b) in form {
                    k[i * n + j] += w * a * b;
                }
            }
        }
    }
}

/// The relative mesh stiffnesses over time: a piecewise-constant stiffness only changes
/// at the meshes' breakpoints, so the next one is tracked instead of evaluating every mesh
/// at every step.
struct Tracker<'a> {
    schedule: &'a MeshSchedule,
    breakpoints: Vec<Vec<f64>>,
    next_change: f64,
    values: Vec<f64>,
    /// The values before the last change.
    previous: Vec<f64>,
}

impl<'a> Tracker<'a> {
    fn new(schedule: &'a MeshSchedule, tau0: f64) -> Self {
        let count = schedule.meshes.len();
        let mut t = Tracker {
            schedule,
            breakpoints: (0..count).map(|mi| schedule.mesh_breakpoints(mi)).collect(),
            next_change: 0.0,
            values: (0..count).map(|mi| schedule.value(mi, tau0)).collect(),
            previous: Vec::new(),
        };
        t.previous = t.values.clone();
        if schedule.piecewise_constant() {
            t.next_change = t.next_break(tau0);
        }
        t
    }

    /// The first breakpoint of any mesh after `tau`.
    fn next_break(&self, tau: f64) -> f64 {
        let q = f64::from(self.schedule.period);
        let base = (tau / q).floor() * q;
        let x = tau - base;
        self.breakpoints
            .iter()
            .map(|bp| match bp.iter().find(|&&b| b > x) {
                Some(&b) => base + b,
                None => base + q + bp[0],
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The part of the step from mesh position `from` to `to` before mesh `mi`'s
    /// breakpoint in it (the last one there; 0 without one).
    fn before_break(&self, mi: usize, from: f64, to: f64) -> f64 {
        let q = f64::from(self.schedule.period);
        let first = (from / q).floor();
        let mut at = from;
        for base in [first * q, (first + 1.0) * q] {
            for &b in &self.breakpoints[mi] {
                let t = base + b;
                if t > from && t <= to {
                    at = t;
                }
            }
        }
        (at - from) / (to - from)
    }

    /// The values at `tau`; whether any changed.
    fn update(&mut self, tau: f64) -> bool {
        if tau < self.next_change {
            return false;
        }
        let mut changed = false;
        self.previous.copy_from_slice(&self.values);
        for (mi, sv) in self.values.iter_mut().enumerate() {
            let v = self.schedule.value(mi, tau);
            if v != *sv {
                *sv = v;
                changed = true;
            }
        }
        if self.schedule.piecewise_constant() {
            self.next_change = self.next_break(tau);
        }
        changed
    }
}

/// The ring-mounted accelerometer: the ring-planet mesh forces, each weighted by the
/// planet's angular distance from the sensor, over the ring mass; and the check that the
/// linear mesh model still holds.
struct Sensor<'a> {
    settings: &'a SimulationSettings,
    g: &'a Gearbox,
    kin: Kinematics,
    meshes: &'a Meshes,
    /// Planet of each ring-planet mesh, by mesh index.
    ring_planet: Vec<Option<usize>>,
    /// Angular width of the sensor's window, rad.
    width: f64,
    names: Vec<String>,
    limit: f64,
    static_sun: f64,
    /// The static force of each mesh under the load, N: `k0 e_m . x0`. An accelerometer
    /// does not see a static force, so the sensor takes each ring-planet mesh force less
    /// its static part.
    static_force: Vec<f64>,
    /// The housing between the ring and each sensor (the main one first), when it has
    /// modes.
    housing: Vec<super::housing::HousingFilter>,
    /// The ring's elastic modes, when they are the path.
    ring: Option<super::housing::RingFilter>,
    /// Each planet's dynamic ring-mesh force and angle at the current sample.
    ring_forces: Vec<(f64, f64)>,
    /// The jumps of the ring-planet mesh forces: planet, instant (in samples from the
    /// first) and size, N.
    jumps: Vec<(usize, f64, f64)>,
    /// Every sensor's angle, the main one first.
    angles: Vec<f64>,
    /// The meshes' contact law, when they can separate.
    contact: Option<Contact>,
    /// Per mesh, the sign of its static force: its sense of compression.
    sense: Vec<f64>,
    /// Each mesh's unloaded transmission error at the current sample, m (zeros without
    /// one): the flanks' approach is `d - e`.
    pub(super) error: Vec<f64>,
}

/// Every mesh's unloaded transmission error over the mesh phase: `e_m(tau) = sum_l A_l
/// cos(2 pi l (tau - gamma_m))`, as the forced response takes it.
pub(super) struct MeshErrors {
    /// Per mesh, its complex amplitudes at the mesh harmonics
    /// ([`crate::response::transmission_error_amplitudes`]).
    amplitudes: Vec<Vec<num_complex::Complex64>>,
}

impl MeshErrors {
    /// `None` without an error.
    fn new(te: &crate::response::TransmissionError, schedule: &MeshSchedule) -> Option<Self> {
        if te.is_zero() {
            return None;
        }
        Some(MeshErrors {
            amplitudes: crate::response::transmission_error_amplitudes(te, schedule),
        })
    }

    /// Each mesh's error at mesh phase `tau` into `out`, m.
    fn at(&self, tau: f64, out: &mut [f64]) {
        for (o, e) in out.iter_mut().zip(&self.amplitudes) {
            *o = crate::response::transmission_error_at(e, tau);
        }
    }
}

/// The force law's `g(d)` of a mesh deflection `d` (in the model's sense; `sense` the
/// sign of the mesh's static deflection, its sense of compression): `d` for linear meshes.
fn transmitted(contact: Option<Contact>, sense: f64, d: f64) -> f64 {
    contact.map_or(d, |c| sense * c.law(sense * d).0)
}

/// The sign of a static deflection: the mesh's sense of compression (the paper model's
/// ring-planet deflections are negative under the load), positive without load.
fn sense_of(d: f64) -> f64 {
    if d < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// Every mesh's flanks' approach `d - e` at `x`, turned by its `sense`, into `out` (a
/// buffer of the contact states, reused at every step).
fn approach(meshes: &Meshes, sense: &[f64], x: &[f64], e: &[f64], out: &mut [f64]) {
    for (o, (((_, form), sg), ei)) in out.iter_mut().zip(meshes.terms.iter().zip(sense).zip(e)) {
        *o = sg * (form.iter().map(|&(i, a)| a * x[i]).sum::<f64>() - ei);
    }
}

/// A flank state's weights in a step: the stiffness's (0 apart) and the back flanks'.
fn weights(f: Flank) -> (f64, f64) {
    match f {
        Flank::Drive => (1.0, 0.0),
        Flank::Apart => (0.0, 0.0),
        Flank::Back => (1.0, 1.0),
    }
}

impl<'a> Sensor<'a> {
    fn new(
        setup: &'a Setup,
        settings: &'a SimulationSettings,
        schedule: &MeshSchedule,
        meshes: &'a Meshes,
    ) -> Self {
        let g = &setup.g;
        let mut ring_planet = vec![None; schedule.meshes.len()];
        let mut names = Vec::new();
        for (mi, m) in schedule.meshes.iter().enumerate() {
            names.push(match m.component {
                Component::SunPlanetMesh(i) => format!("sun-planet mesh {}", i + 1),
                Component::RingPlanetMesh(i) => {
                    ring_planet[mi] = Some(i);
                    format!("ring-planet mesh {}", i + 1)
                }
                other => format!("{other:?}"),
            });
        }
        let width = settings.window_width(g);
        let mut sensor = Sensor {
            settings,
            g,
            kin: Kinematics::of(g),
            meshes,
            ring_planet,
            width,
            names,
            limit: deflection_limit(g),
            static_sun: setup.static_sun,
            static_force: meshes
                .terms
                .iter()
                .map(|(k0, form)| k0 * form.iter().map(|&(i, a)| a * setup.x0[i]).sum::<f64>())
                .collect(),
            housing: if settings.housing.is_empty() {
                Vec::new()
            } else {
                vec![
                    super::housing::HousingFilter::new(
                        &settings.housing,
                        1.0 / settings.sample_rate
                    );
                    1 + settings.extra_sensor_angles.len()
                ]
            },
            ring: settings
                .ring_modes
                .as_ref()
                .map(|r| super::housing::RingFilter::new(r, 1.0 / settings.sample_rate)),
            ring_forces: Vec::new(),
            jumps: Vec::new(),
            angles: std::iter::once(settings.sensor_angle)
                .chain(settings.extra_sensor_angles.iter().copied())
                .collect(),
            contact: settings.contact,
            sense: Vec::new(),
            error: vec![0.0; meshes.terms.len()],
        };
        sensor.sense = sensor.static_force.iter().map(|&f| sense_of(f)).collect();
        sensor
    }

    /// Records a sample; an error when a mesh deflection is not a number or leaves the
    /// linear model's range (beyond the smallest module: an instability, a resonance
    /// driven too hard), where the run stops. The sensor's signal itself is formed at the
    /// end ([`Sensor::finish`]), once every jump of the mesh forces is known.
    fn record(
        &mut self,
        t: f64,
        x: &[f64],
        s: &[f64],
        out: &mut Simulation,
    ) -> Result<(), AnalysisError> {
        let settings = self.settings;
        let duration = settings.duration;
        let mut worst = (0.0f64, 0usize);
        for (mi, (k0, form)) in self.meshes.terms.iter().enumerate() {
            let d: f64 = form.iter().map(|&(i, a)| a * x[i]).sum();
            if !worst.0.is_nan() && (d.is_nan() || d.abs() > worst.0) {
                worst = (d.abs(), mi);
            }
            if let Some(p) = self.ring_planet[mi] {
                let g = transmitted(self.contact, self.sense[mi], d - self.error[mi]);
                out.ring_mesh_force[p].push(k0 * s[mi] * g);
            }
        }
        out.time_s.push(t);
        out.sun_rpm.push(settings.speed.rpm(t, duration));
        out.sun_revolutions
            .push(settings.speed.revolutions(t, duration));
        if let Some(cs) = out.coordinates.as_mut() {
            for (ci, col) in cs.iter_mut().enumerate() {
                col.push(x[ci]);
            }
        }
        self.within_range(worst, t)
    }

    /// Notes the jumps of the ring-planet mesh forces where the stiffness states change
    /// from `old` to `new` in the step ending at `t` (of `h` s), each mesh's switch at the
    /// part `before` of the step, at the deflections of `x`.
    fn jumps(&mut self, old: &[f64], new: &[f64], before: &[f64], t: f64, h: f64, x: &[f64]) {
        let fs = self.settings.sample_rate;
        for (mi, (k0, form)) in self.meshes.terms.iter().enumerate() {
            let Some(p) = self.ring_planet[mi] else {
                continue;
            };
            let ds = new[mi] - old[mi];
            if ds == 0.0 {
                continue;
            }
            let d: f64 = form.iter().map(|&(i, a)| a * x[i]).sum();
            self.jumps.push((
                p,
                (t - (1.0 - before[mi]) * h) * fs,
                k0 * ds * transmitted(self.contact, self.sense[mi], d - self.error[mi]),
            ));
        }
    }

    /// The sensors' signals from the recorded mesh forces: each force less its static
    /// part, its jumps band-limited ([`super::antialias`]), weighted by the planet's
    /// window and taken through the transfer path.
    fn finish(&mut self, out: &mut Simulation) {
        let settings = self.settings;
        let np = out.ring_mesh_force.len();
        let mut stat = vec![0.0; np];
        for (mi, p) in self.ring_planet.iter().enumerate() {
            if let Some(p) = p {
                stat[*p] = self.static_force[mi];
            }
        }
        let mut dynamic: Vec<Vec<f64>> = out
            .ring_mesh_force
            .iter()
            .zip(&stat)
            .map(|(f, s0)| f.iter().map(|v| v - s0).collect())
            .collect();
        let step = super::antialias::BandLimitedStep::new();
        for &(p, t0, df) in &self.jumps {
            step.add_jump(&mut dynamic[p], t0, df);
        }
        for (i, revs) in out.sun_revolutions.iter().enumerate() {
            let carrier_angle = TAU * revs * self.kin.carrier_per_sun;
            let mut acc = vec![0.0; self.angles.len()];
            self.ring_forces.clear();
            for (p, f) in dynamic.iter().enumerate() {
                let theta = self.g.planet_angles[p] + carrier_angle;
                if self.ring.is_some() {
                    self.ring_forces.push((f[i], theta));
                    continue;
                }
                for (a, angle) in acc.iter_mut().zip(&self.angles) {
                    *a += settings.sensor_window.weight(theta - angle, self.width) * f[i];
                }
            }
            if let Some(ring) = self.ring.as_mut() {
                ring.push(&self.ring_forces, &self.angles, &mut acc);
            }
            for (j, u) in acc.into_iter().enumerate() {
                let a = match self.housing.get_mut(j) {
                    _ if self.ring.is_some() => u,
                    Some(h) => h.push(u),
                    None => u / self.g.ring.mass,
                };
                match j {
                    0 => out.acceleration_clean.push(a),
                    _ => out.extra_sensors[j - 1].push(a),
                }
            }
        }
    }

    fn within_range(&self, (d, mi): (f64, usize), t: f64) -> Result<(), AnalysisError> {
        if !(d.is_nan() || d > self.limit) {
            return Ok(());
        }
        let cause = if d.is_nan() {
            format!(
                "the deflection of the {} is not a number at t = {t:.6} s (an input too large for double precision)",
                self.names[mi]
            )
        } else {
            format!(
                "the deflection of the {} reaches {} mm at t = {t:.6} s, more than the smallest module ({} mm), where the linear mesh model ends: the operating point is parametrically unstable or a resonance or a bearing impulse drives it too hard (static deflection {} mm)",
                self.names[mi],
                sig(d * 1e3),
                sig(self.limit * 1e3),
                sig(self.static_sun * 1e3)
            )
        };
        Err(AnalysisError::SimulationFailed { cause })
    }
}

/// The output with its series empty and sized for `samples`.
fn empty_output(
    setup: &Setup,
    settings: &SimulationSettings,
    samples: usize,
    h: f64,
) -> Simulation {
    let n = setup.model.dof();
    let np = setup.g.planet_count();
    Simulation {
        model: setup.model.kind.name().into(),
        sample_rate: settings.sample_rate,
        time_s: Vec::with_capacity(samples),
        sun_rpm: Vec::with_capacity(samples),
        sun_revolutions: Vec::with_capacity(samples),
        acceleration: Vec::new(),
        acceleration_clean: Vec::with_capacity(samples),
        extra_sensors: vec![Vec::with_capacity(samples); settings.extra_sensor_angles.len()],
        ring_mesh_force: vec![Vec::with_capacity(samples); np],
        coordinates: settings
            .keep_coordinates
            .then(|| vec![Vec::with_capacity(samples); n]),
        coordinate_names: setup
            .model
            .coordinates
            .iter()
            .map(|c| c.name.clone())
            .collect(),
        impacts_s: Vec::new(),
        step_s: h,
        highest_natural_hz: setup.highest,
        static_sun_mesh_deflection_m: setup.static_sun,
        separation: Vec::new(),
        bearing_contact: Vec::new(),
    }
}

/// The bearing faults' impacts due by relative revolution `rel_revs` (planet against
/// carrier) at time `t`: `force` is the load plus each impact's impulse force.
fn bearing_impacts(
    faults: &mut [BearingFault],
    rel_revs: f64,
    t: f64,
    load: &[f64],
    force: &mut [f64],
    rng: &mut rng::Rng,
    impacts: &mut Vec<f64>,
) {
    force.copy_from_slice(load);
    for bf in faults.iter_mut() {
        if rel_revs * bf.order < bf.next {
            continue;
        }
        bf.next += 1.0 + bf.slip * rng.symmetric();
        let gain = if bf.modulation > 0.0 {
            0.5 * (1.0 + (TAU * rel_revs * bf.modulation).cos())
        } else {
            1.0
        };
        for &(i, a) in &bf.form {
            force[i] += bf.force * gain * a;
        }
        impacts.push(t);
    }
}

/// The meshes' contact states in a run with contact loss: each step is taken with the
/// states it starts in; where a mesh's deflection crosses a flank within the step, the step
/// is taken again with that mesh's stiffness (and back-flank force) weighted by the part
/// of the step spent in each state, the crossing found by linear interpolation of the
/// deflection (as the stiffness breakpoints are). The time and the losses of contact are
/// tallied per mesh.
struct Contacts {
    law: Contact,
    /// Per mesh: the sign of its static force (its sense of compression); the
    /// deflections below are turned by it.
    sense: Vec<f64>,
    /// Per mesh: where its flanks are.
    state: Vec<Flank>,
    /// Per mesh over the step: the stiffness's weight (1 in contact, 0 apart) and the
    /// back flanks' weight.
    factor: Vec<f64>,
    back: Vec<f64>,
    /// The state before the step (x, v, a) and the deflections there.
    saved: [Vec<f64>; 3],
    d0: Vec<f64>,
    d1: Vec<f64>,
    /// The transmission error at the start and the end of the step (zeros without one).
    e0: Vec<f64>,
    e1: Vec<f64>,
    stats: Vec<super::Separation>,
}

impl Contacts {
    fn new(
        law: Contact,
        meshes: &Meshes,
        sense: &[f64],
        x0: &[f64],
        e: &[f64],
        names: &[String],
    ) -> Self {
        let mut c = Contacts {
            law,
            sense: sense.to_vec(),
            state: Vec::new(),
            factor: Vec::new(),
            back: Vec::new(),
            saved: [Vec::new(), Vec::new(), Vec::new()],
            d0: vec![0.0; meshes.terms.len()],
            d1: vec![0.0; meshes.terms.len()],
            e0: vec![0.0; meshes.terms.len()],
            e1: e.to_vec(),
            stats: names
                .iter()
                .map(|mesh| super::Separation {
                    mesh: mesh.clone(),
                    separated_s: 0.0,
                    losses: 0,
                    back_contacts: 0,
                })
                .collect(),
        };
        approach(meshes, &c.sense, x0, e, &mut c.d0);
        c.state = c.d0.iter().map(|&d| law.flank(d)).collect();
        c.pure();
        c
    }

    /// The weights of the current states.
    fn pure(&mut self) {
        (self.factor, self.back) = self.state.iter().map(|&f| weights(f)).unzip();
    }

    /// The relative stiffnesses of the step: `s` times each mesh's weight.
    fn effective(&self, s: &[f64], out: &mut [f64]) {
        for ((o, v), f) in out.iter_mut().zip(s).zip(&self.factor) {
            *o = v * f;
        }
    }

    /// The step's force: `base` less the back flanks' `k0 s b` along each mesh's form
    /// in its sense (the back flanks transmit `k0 s (d + b)` in the turned deflection).
    fn force(&self, meshes: &Meshes, s: &[f64], base: &[f64], out: &mut [f64]) {
        out.copy_from_slice(base);
        let Some(b) = self.law.backlash else {
            return;
        };
        for (mi, (k0, form)) in meshes.terms.iter().enumerate() {
            let w = self.back[mi] * k0 * s[mi] * b * self.sense[mi];
            if w != 0.0 {
                for &(i, a) in form {
                    out[i] -= w * a;
                }
            }
        }
    }

    fn save(&mut self, integ: &Newmark) {
        for (buf, v) in self.saved.iter_mut().zip([&integ.x, &integ.v, &integ.a]) {
            buf.clear();
            buf.extend_from_slice(v);
        }
    }

    /// After a step from the saved state: `false` when every mesh stayed in its state (the
    /// time apart tallied); else the integrator is put back and the weights mixed for the
    /// step to be taken again.
    fn crossed(&mut self, integ: &mut Newmark, meshes: &Meshes, h: f64, e: &[f64]) -> bool {
        self.e0.copy_from_slice(&self.e1);
        self.e1.copy_from_slice(e);
        approach(meshes, &self.sense, &self.saved[0], &self.e0, &mut self.d0);
        approach(meshes, &self.sense, &integ.x, &self.e1, &mut self.d1);
        let law = self.law;
        let new: Vec<Flank> = self.d1.iter().map(|&d| law.flank(d)).collect();
        let apart = |f: Flank| if f == Flank::Drive { 0.0 } else { 1.0 };
        for mi in 0..new.len() {
            let (old, to) = (self.state[mi], new[mi]);
            if old == to {
                self.stats[mi].separated_s += h * apart(old);
                continue;
            }
            // The flank crossed: the back flank at -b between apart and back, else the
            // drive flank at 0.
            let edge = match (old, to) {
                (Flank::Apart, Flank::Back) | (Flank::Back, Flank::Apart) => {
                    -law.backlash.unwrap_or(0.0)
                }
                _ => 0.0,
            };
            let (d0, d1) = (self.d0[mi], self.d1[mi]);
            let before = if d1 != d0 {
                ((edge - d0) / (d1 - d0)).clamp(0.0, 1.0)
            } else {
                0.5
            };
            let ((w0, b0), (w1, b1)) = (weights(old), weights(to));
            self.factor[mi] = w0 * before + w1 * (1.0 - before);
            self.back[mi] = b0 * before + b1 * (1.0 - before);
            let st = &mut self.stats[mi];
            st.separated_s += h * (apart(old) * before + apart(to) * (1.0 - before));
            st.losses += usize::from(old == Flank::Drive);
            st.back_contacts += usize::from(to == Flank::Back);
        }
        if new == self.state {
            return false;
        }
        self.state = new;
        integ.x.copy_from_slice(&self.saved[0]);
        integ.v.copy_from_slice(&self.saved[1]);
        integ.a.copy_from_slice(&self.saved[2]);
        true
    }
}

/// Adds the transmission error's force `k0 s w e` along each mesh's form to `out` (the
/// mesh transmits `k0 s (d - e)`; `w` its contact weight, 1 without contact loss).
fn add_error_force(meshes: &Meshes, s: &[f64], w: Option<&[f64]>, e: &[f64], out: &mut [f64]) {
    for (mi, (k0, form)) in meshes.terms.iter().enumerate() {
        let f = k0 * s[mi] * w.map_or(1.0, |w| w[mi]) * e[mi];
        if f != 0.0 {
            for &(i, a) in form {
                out[i] += f * a;
            }
        }
    }
}

/// The Newmark integration from the static deflection, each sample recorded by the
/// sensor.
#[allow(clippy::too_many_arguments)]
pub(super) fn integrate(
    setup: &Setup,
    settings: &SimulationSettings,
    schedule: &MeshSchedule,
    meshes: &Meshes,
    damping: &[f64],
    mut faults: Vec<BearingFault>,
    rng: &mut rng::Rng,
    progress: &dyn Fn(f64),
) -> Result<Simulation, AnalysisError> {
    let n = setup.model.dof();
    let kin = Kinematics::of(&setup.g);
    let steps = settings.steps_per_sample;
    let h = 1.0 / (settings.sample_rate * steps as f64);
    let samples = (settings.duration * settings.sample_rate).round() as usize;
    let mesh_tau = |t: f64| settings.speed.revolutions(t, settings.duration) * kin.mesh_per_sun;
    let mut tracker = Tracker::new(schedule, mesh_tau(0.0));
    let mut k = vec![0.0; n * n];
    let mut sensor = Sensor::new(setup, settings, schedule, meshes);
    let te = MeshErrors::new(&settings.transmission_error, schedule);
    if let Some(te) = &te {
        te.at(mesh_tau(0.0), &mut sensor.error);
    }
    let mut contacts = settings.contact.map(|law| {
        Contacts::new(
            law,
            meshes,
            &sensor.sense,
            &setup.x0,
            &sensor.error,
            &sensor.names,
        )
    });
    // The relative stiffnesses a step takes (with contact loss, times each mesh's
    // contact weight) and its force (less the back flanks' part).
    let mut eff = tracker.values.clone();
    let mut f_step = setup.load.clone();
    let build = |s: &[f64], c: &Option<Contacts>, eff: &mut Vec<f64>, k: &mut [f64]| match c {
        Some(c) => {
            c.effective(s, eff);
            meshes.build(eff, k);
        }
        None => meshes.build(s, k),
    };
    build(&tracker.values, &contacts, &mut eff, &mut k);
    let mass = dense(&setup.mats.mass);
    let mut integ = Newmark::new(&mass, damping, n, h);
    let model = &setup.model;
    let bad =
        |e: newmark::NotPositiveDefinite| crate::modal::mass_broken_by_rounding(model, e.pivot);
    if let Some(c) = &contacts {
        c.force(meshes, &tracker.values, &setup.load, &mut f_step);
    }
    if te.is_some() {
        let w = contacts.as_ref().map(|c| c.factor.as_slice());
        add_error_force(meshes, &tracker.values, w, &sensor.error, &mut f_step);
    }
    let mut clearance = settings
        .bearing_clearance
        .map(|c| Clearance::new(&setup.model, c));
    let mut relieved = f_step.clone();
    if let Some(cl) = clearance.as_mut() {
        cl.start(&setup.x0);
        cl.add_relief(&setup.x0, &mut relieved);
    }
    integ
        .init(&setup.x0, &vec![0.0; n], &k, &relieved)
        .map_err(bad)?;
    // M, C and K are finite and M is positive definite (the modal analysis checked them),
    // so an effective stiffness that fails its factorisation is one rounding has broken.
    let bad_step = |e: newmark::NotPositiveDefinite| {
        AnalysisError::IllConditioned(format!(
            "{e} at coordinate {}. {}",
            model.coordinate_name(e.pivot),
            model.scale_spread()
        ))
    };
    let mut out = empty_output(setup, settings, samples, h);
    sensor.record(0.0, &integ.x, &tracker.values, &mut out)?;
    let load = &setup.load;
    let mut force = load.clone();
    let total = samples.saturating_sub(1) * steps;
    let report_every = (total / 100).max(1);
    // With a constant load and a piecewise-constant stiffness (a few recurring states),
    // each state's one-step map is reused.
    // (Not with contact loss: its states follow the motion; nor with a transmission error,
    // whose force changes at every step.)
    let reuse = faults.is_empty()
        && schedule.piecewise_constant()
        && contacts.is_none()
        && te.is_none()
        && clearance.is_none();
    let mut cache: Vec<(Vec<u64>, newmark::Propagator)> = Vec::new();
    let mut key: Vec<u64> = vec![0; meshes.terms.len()];
    let mut current: Option<usize> = None;
    // A mesh that switches within a step holds its old state for the part of the step
    // before the switch: the step takes the time-weighted stiffness (the next one the new
    // state). Switching at the step instead would move each switch onto the step grid, and
    // that periodic error of the switching instants excites the gearbox at the aliases of
    // the mesh harmonics (on the paper's gearbox at 1800 rpm and 25.6 kHz, a line at
    // 124 Hz beside the 125 Hz mode).
    let piecewise = schedule.piecewise_constant();
    let mut before = vec![0.0; meshes.terms.len()];
    let mut mix = tracker.values.clone();
    let mut after_mix = false;
    let mut contact_changed = false;
    let mut tau_prev = mesh_tau(0.0);
    for step in 1..=total {
        let t = step as f64 * h;
        let tau = mesh_tau(t);
        let switched = tracker.update(tau);
        // (A switch means the step crossed a breakpoint: `tau > tau_prev`.)
        let mixed = switched && piecewise && tau > tau_prev;
        if mixed {
            let (old, new) = (&tracker.previous, &tracker.values);
            for mi in 0..mix.len() {
                before[mi] = if new[mi] == old[mi] {
                    0.0
                } else {
                    tracker.before_break(mi, tau_prev, tau)
                };
                mix[mi] = old[mi] * before[mi] + new[mi] * (1.0 - before[mi]);
            }
            sensor.jumps(old, new, &before, t, h, &integ.x);
            build(&mix, &contacts, &mut eff, &mut k);
        } else if switched || after_mix || contact_changed {
            build(&tracker.values, &contacts, &mut eff, &mut k);
        }
        let changed = switched || after_mix || contact_changed;
        after_mix = mixed;
        contact_changed = false;
        tau_prev = tau;
        if !faults.is_empty() {
            let rel_revs =
                settings.speed.revolutions(t, settings.duration) * kin.planet_relative_per_sun;
            bearing_impacts(
                &mut faults,
                rel_revs,
                t,
                load,
                &mut force,
                rng,
                &mut out.impacts_s,
            );
        }
        if let Some(te) = &te {
            te.at(tau, &mut sensor.error);
        }
        if contacts.is_some() || te.is_some() || clearance.is_some() {
            // The step in the contact states it starts in, and again with the states mixed
            // where a mesh crossed a flank within it; the transmission error's force at
            // the step's end.
            let s: &[f64] = if mixed { &mix } else { &tracker.values };
            let base = if faults.is_empty() { load } else { &force };
            let error = &sensor.error;
            let step_force = |c: &Option<Contacts>, f: &mut Vec<f64>| {
                match c {
                    Some(c) => c.force(meshes, s, base, f),
                    None => f.copy_from_slice(base),
                }
                if te.is_some() {
                    let w = c.as_ref().map(|c| c.factor.as_slice());
                    add_error_force(meshes, s, w, error, f);
                }
            };
            step_force(&contacts, &mut f_step);
            if let Some(c) = contacts.as_mut() {
                c.save(&integ);
            }
            // A step, with the clearance's force iterated to its end where there is one.
            let mut take = |integ: &mut Newmark, k: &[f64], refactor: bool, f: &[f64]| {
                let Some(cl) = clearance.as_mut() else {
                    return integ.step(k, refactor, f).map_err(bad_step);
                };
                if cl
                    .step(integ, k, refactor, f, &mut relieved)
                    .map_err(bad_step)?
                {
                    Ok(())
                } else {
                    Err(super::clearance::unsettled(t))
                }
            };
            take(&mut integ, &k, changed || mixed, &f_step)?;
            let redo = match contacts.as_mut() {
                Some(c) => c.crossed(&mut integ, meshes, h, error),
                None => false,
            };
            if redo {
                build(s, &contacts, &mut eff, &mut k);
                step_force(&contacts, &mut f_step);
                take(&mut integ, &k, true, &f_step)?;
                contacts.as_mut().expect("a redo has contacts").pure();
                contact_changed = true;
            }
            if let Some(cl) = clearance.as_mut() {
                cl.tally(&integ.x, h);
            }
        } else {
            match current {
                _ if mixed => {
                    current = None;
                    let f = if faults.is_empty() { load } else { &force };
                    integ.step(&k, true, f).map_err(bad_step)?;
                }
                Some(i) if reuse && !changed => integ.step_with(&cache[i].1),
                _ if reuse => {
                    for (kb, v) in key.iter_mut().zip(&tracker.values) {
                        *kb = v.to_bits();
                    }
                    let i = match cache.iter().position(|(kk, _)| *kk == key) {
                        Some(i) => i,
                        None => {
                            // A new state: the only allocation, a few times per run.
                            if cache.len() >= MAX_CACHED_STATES {
                                cache.clear();
                            }
                            cache
                                .push((key.clone(), integ.propagator(&k, load).map_err(bad_step)?));
                            cache.len() - 1
                        }
                    };
                    current = Some(i);
                    integ.step_with(&cache[i].1);
                }
                _ => {
                    let f = if faults.is_empty() { load } else { &force };
                    integ.step(&k, changed, f).map_err(bad_step)?;
                }
            }
        }
        if step % steps == 0 {
            sensor.record(t, &integ.x, &tracker.values, &mut out)?;
        }
        if step % report_every == 0 {
            progress(step as f64 / total as f64);
        }
    }
    sensor.finish(&mut out);
    if let Some(c) = contacts {
        out.separation = c.stats;
    }
    if let Some(c) = clearance {
        out.bearing_contact = c.stats;
    }
    progress(1.0);
    Ok(out)
}
