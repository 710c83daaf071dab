//! Time-simulation throughput: 10 s of signal at 51.2 kHz for the paper's 11-DOF model,
//! beside `scipy.integrate.solve_ivp` on the same equations at matched accuracy, measured
//! in the same run. Target: at least 50x faster.
//!
//! **Rust.** [`simulate::simulate`] on the paper gearbox (Table 1 values, default
//! rectangular mesh stiffness with eps = 1e-3, modal damping 0.01), sun at 1500 rpm,
//! 100 N m, 10 s at 51 200 Hz with one Newmark step per sample: 511 999 steps. Best of
//! `RUST_RUNS` runs after a warm-up; wall time and steps per second.
//!
//! **The equations.** The bench rebuilds from the public API what `simulate` integrates,
//! `M x'' + C x' + K(t) x = F`: `M` from [`Model::matrices`], `C = M Phi diag(2 zeta
//! omega) Phi^T M` over the elastic modes of [`modal::analyse_with`], `K(t) = K_fixed +
//! sum_m k0_m s_m(tau) b_m b_m^T` with the non-mesh strain terms in `K_fixed`, each mesh's
//! form `b_m` and `k0_m` from the model's energy terms and `s_m` piecewise constant in the
//! mesh phase `tau = rev(t) * mesh_per_sun` (breakpoints of [`MeshSchedule::breakpoints`]
//! in [0, 1), the value of every mesh on every segment), the balanced load `F` (torque on
//! the sun, the carrier's share fixed by the rigid-body mode) and the static start `x0`.
//! Checked: a replay of those equations with [`simulate::Newmark`] reproduces `simulate`'s
//! coordinates (`REPLAY_TOLERANCE`), and the exported sensor weights reproduce its
//! recorded ring-planet mesh forces through the planet-pass window (its clean acceleration
//! also drops their static part and band-limits their jumps).
//!
//! **Accuracy.** Two observables, linear in the coordinates at each 51.2 kHz sample of the
//! first `SPAN_S`:
//! - `acceleration`, the clean accelerometer signal `simulate` outputs (the ring-planet
//!   mesh forces through the planet-pass window over the ring mass). The target is judged
//!   on it (`GATED`): it is the signal of the issue;
//! - `d_sp,1`, the first sun-planet mesh deflection: the elastic dynamics alone (the
//!   acceleration's RMS is mostly the quasi-static planet-pass modulation, which both
//!   solvers get right). For information.
//!
//! (Not the sun angle: it carries the undamped rigid-body mode, which the Newmark
//! rounding drifts, by 8e-9 rad in 0.1 s at 64 steps/sample, about 8 % of its
//! fluctuation.) Error of a run: the largest absolute deviation from a reference over the
//! span, relative to the RMS of the reference's fluctuation about its mean. Reference:
//! `simulate` with `FINE_STEPS` = 8 steps per sample; the 1-step run's error against it is
//! the accuracy to match.
//!
//! **scipy.** `benches/simulate_scipy.py` integrates the first-order form
//! `y' = [[0, I], [-M^-1 K(t), -M^-1 C]] y + [0, M^-1 F]` with `solve_ivp` (Radau, BDF and
//! LSODA with the exact Jacobian, and the explicit RK45 and DOP853; each in one call across
//! the stiffness switches, or one call per constant-stiffness segment), `t_eval` at the
//! samples, over `SPAN_S`. For each method and variant it tightens `rtol` by half decades
//! (`atol` = `rtol` times a per-component scale) until its errors against the same 8-step
//! Rust reference are no worse than the Rust 1-step run's; per observable the fastest
//! configuration that gets there (best of five runs) is the reference. Its time over
//! `SPAN_S` is scaled linearly to 10 s: the response is periodic after a few ms, so the
//! work per simulated second is constant (the script times half the span too, printed as
//! the fraction of the full span's time). Cross-check: the Rust error against scipy's
//! DOP853 at rtol 1e-12 falls by at least `CONVERGENCE_FACTOR` from 1 to 64 steps per
//! sample, i.e. Rust converges to scipy's solution of the exported equations.
//!
//! Run with `cargo bench -p epicycle-core --bench simulate`. Without python3, numpy or
//! scipy the Rust numbers are still printed (exit 0); a disagreement exits with 1.

// Index loops read as the formulas of the dense matrices below.
#![allow(clippy::needless_range_loop)]

mod common;

// The gearboxes of the core's integration tests, with the settings they are studied under.
#[path = "../tests/common.rs"]
mod gearboxes;

use common::*;
use gearboxes::Case;
use std::time::Instant;

use epicycle_core::geometry::Kinematics;
use epicycle_core::modal::{self, ModeClass};
use epicycle_core::model::{Component, Model};
use epicycle_core::simulate::{self, Newmark, SimulationSettings, SpeedProfile};
use epicycle_core::stiffness::MeshSchedule;
use serde_json::{json, Value};

/// Target: reference time over Rust time for 10 s of signal.
const TARGET_RATIO: f64 = 50.0;
const SUN_RPM: f64 = 1500.0;
const DURATION_S: f64 = 10.0;
const SAMPLE_RATE: f64 = 51_200.0;
/// Span of the accuracy comparison and of the reference's timing, s.
const SPAN_S: f64 = 0.1;
/// Steps per sample of the Rust reference solution.
const FINE_STEPS: usize = 8;
/// Steps per sample of the convergence check against scipy (the most `simulate` allows).
const FINEST_STEPS: usize = 64;
const RUST_RUNS: usize = 5;
/// The observable the target is judged on: the simulated signal.
const GATED: &str = "acceleration";
/// Replay of the exported equations against `simulate`, relative to each observable's
/// largest value: the replay steps with `Newmark::step`, `simulate` with the per-state
/// one-step maps (an explicit `K_eff^-1` product instead of triangular solves), so they
/// agree to accumulated rounding (1.4e-9 measured over 5120 steps), not bit for bit.
const REPLAY_TOLERANCE: f64 = 1e-8;
/// The exported sensor weights against `simulate`'s clean acceleration, on the same
/// coordinates: the same arithmetic.
const SENSOR_TOLERANCE: f64 = 1e-12;
/// Cross-check: the Rust error against scipy's tight solution must fall at least this
/// much from 1 to 64 steps per sample (first order, the stiffness switches being seen at
/// the next step, gives 64).
const CONVERGENCE_FACTOR: f64 = 16.0;

/// The paper's gearbox (Table 1), as in the crate's doc example: 2 + 3 * 3 = 11 DOF, in
/// phase as the paper analyses it (where docs/benchmarks.md's figures were measured; the
/// default sequential phasing of its teeth couples every mode of the map, see there).
fn paper_gearbox() -> Case {
    gearboxes::paper_in_phase()
}

fn settings(duration: f64, steps_per_sample: usize, keep_coordinates: bool) -> SimulationSettings {
    let mut s = SimulationSettings::new(SUN_RPM);
    s.duration = duration;
    s.sample_rate = SAMPLE_RATE;
    s.steps_per_sample = steps_per_sample;
    s.keep_coordinates = keep_coordinates;
    s
}

/// `M x'' + C x' + K(t) x = F` as `simulate` sets it up (modal damping, constant speed,
/// no faults). Matrices dense, row-major.
struct Equations {
    n: usize,
    mass: Vec<f64>,
    damping: Vec<f64>,
    k_fixed: Vec<f64>,
    /// `(k0, form)` per mesh, in the schedule's order.
    meshes: Vec<(f64, Form)>,
    load: Vec<f64>,
    x0: Vec<f64>,
    schedule: MeshSchedule,
    sun_rpm: f64,
    mesh_per_sun: f64,
    highest_hz: f64,
}

fn dense(a: &faer::Mat<f64>) -> Vec<f64> {
    let n = a.nrows();
    (0..n * n).map(|k| a[(k / n, k % n)]).collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn equations(g: &Case, s: &SimulationSettings) -> Equations {
    let SpeedProfile::Constant { sun_rpm } = s.speed else {
        panic!("the bench runs at constant speed");
    };
    let model = Model::new(g, g.a.model);
    let mats = model.matrices();
    let modes = modal::analyse_with(&model, &mats, Default::default()).expect("modes");
    let n = model.dof();
    let schedule = g.a.mesh_variation.schedule(g);
    assert!(schedule.piecewise_constant());
    // The bearing and support stiffness: K0 without its mesh part.
    let k_fixed: Vec<f64> = (0..n * n)
        .map(|k| mats.stiffness[(k / n, k % n)] - mats.mesh_stiffness[(k / n, k % n)])
        .collect();
    let meshes: Vec<(f64, Form)> = schedule
        .meshes
        .iter()
        .map(|sig| {
            let t = model
                .terms
                .iter()
                .find(|t| t.component == sig.component)
                .expect("mesh term");
            (t.coefficient.eval(&model.symbols), model.numeric_form(t))
        })
        .collect();
    let m = dense(&mats.mass);
    let elastic: Vec<&modal::Mode> = modes
        .modes
        .iter()
        .filter(|x| x.class != ModeClass::RigidBody)
        .collect();
    let mut c = vec![0.0; n * n];
    for md in &elastic {
        let mp: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| m[i * n + j] * md.shape[j]).sum())
            .collect();
        let w = 2.0 * g.damping_ratio * md.omega();
        for i in 0..n {
            for j in 0..n {
                c[i * n + j] += w * mp[i] * mp[j];
            }
        }
    }
    // Unit torques on the sun and the carrier; the carrier's share balances the sun's in
    // the rigid-body mode.
    let torque = |body: Component| -> Vec<f64> {
        let mut f = vec![0.0; n];
        for (i, co) in model.coordinates.iter().enumerate() {
            if co.body == body && co.rotation {
                f[i] += 1.0 / model.axis_rotation[i];
            }
        }
        f
    };
    let (f_sun, f_car) = (torque(Component::Sun), torque(Component::Carrier));
    let rigid = modes
        .modes
        .iter()
        .find(|x| x.class == ModeClass::RigidBody)
        .expect("the paper model has a rigid-body mode");
    let ratio = -dot(&rigid.shape, &f_sun) / dot(&rigid.shape, &f_car);
    let mut load: Vec<f64> = (0..n)
        .map(|i| s.input_torque * (f_sun[i] + ratio * f_car[i]))
        .collect();
    let mut x0 = vec![0.0; n];
    for md in &elastic {
        let p = dot(&md.shape, &load) / md.omega().powi(2);
        for i in 0..n {
            x0[i] += p * md.shape[i];
        }
    }
    // The torque presses the teeth together (positive first sun-planet deflection).
    if meshes[0].1.iter().map(|&(i, a)| a * x0[i]).sum::<f64>() < 0.0 {
        load.iter_mut().for_each(|f| *f = -*f);
        x0.iter_mut().for_each(|x| *x = -*x);
    }
    Equations {
        n,
        mass: m,
        damping: c,
        k_fixed,
        meshes,
        load,
        x0,
        sun_rpm,
        mesh_per_sun: Kinematics::of(g).mesh_per_sun,
        highest_hz: modes
            .modes
            .iter()
            .map(|x| x.frequency_hz)
            .fold(0.0, f64::max),
        schedule,
    }
}

impl Equations {
    fn stiffness(&self, s: &[f64]) -> Vec<f64> {
        let n = self.n;
        let mut k = self.k_fixed.clone();
        for ((k0, form), si) in self.meshes.iter().zip(s) {
            let w = k0 * si;
            for &(i, a) in form {
                for &(j, b) in form {
                    k[i * n + j] += w * a * b;
                }
            }
        }
        k
    }

    fn values(&self, t: f64) -> Vec<f64> {
        // As `simulate`: sun revolutions times the mesh order.
        let tau = self.sun_rpm / 60.0 * t * self.mesh_per_sun;
        (0..self.meshes.len())
            .map(|m| self.schedule.value(m, tau))
            .collect()
    }

    /// Newmark on these equations, as `simulate` steps: coordinates `[coordinate][sample]`.
    fn replay(&self, s: &SimulationSettings) -> Vec<Vec<f64>> {
        let steps = s.steps_per_sample;
        let h = 1.0 / (s.sample_rate * steps as f64);
        let samples = (s.duration * s.sample_rate).round() as usize;
        let mut sv = self.values(0.0);
        let mut k = self.stiffness(&sv);
        let mut nm = Newmark::new(&self.mass, &self.damping, self.n, h);
        nm.init(&self.x0, &vec![0.0; self.n], &k, &self.load)
            .expect("init");
        let mut out = vec![Vec::with_capacity(samples); self.n];
        let push = |x: &[f64], out: &mut Vec<Vec<f64>>| {
            for (col, &xi) in out.iter_mut().zip(x) {
                col.push(xi);
            }
        };
        push(&nm.x, &mut out);
        // As `simulate`: a mesh that switches within a step holds its old state for the
        // part of the step before its breakpoint (the step takes the time-weighted
        // stiffness), the next step the new state.
        let tau_of = |t: f64| self.sun_rpm / 60.0 * t * self.mesh_per_sun;
        let q = f64::from(self.schedule.period);
        let bps: Vec<Vec<f64>> = (0..self.meshes.len())
            .map(|m| self.schedule.mesh_breakpoints(m))
            .collect();
        let mut after_mix = false;
        for step in 1..=(samples - 1) * steps {
            let (t0, t1) = (tau_of((step - 1) as f64 * h), tau_of(step as f64 * h));
            let v = self.values(step as f64 * h);
            let switched = v != sv;
            let mut changed = switched || after_mix;
            if switched {
                let mix: Vec<f64> = (0..v.len())
                    .map(|m| {
                        if v[m] == sv[m] {
                            return v[m];
                        }
                        let base = (t0 / q).floor() * q;
                        let at = [base, base + q]
                            .iter()
                            .flat_map(|b| bps[m].iter().map(move |x| b + x))
                            .filter(|x| *x > t0 && *x <= t1)
                            .fold(t1, |_, x| x);
                        let before = (at - t0) / (t1 - t0);
                        sv[m] * before + v[m] * (1.0 - before)
                    })
                    .collect();
                k = self.stiffness(&mix);
                sv = v;
                changed = true;
            } else if after_mix {
                k = self.stiffness(&sv);
            }
            after_mix = switched;
            nm.step(&k, changed, &self.load).expect("step");
            if step % steps == 0 {
                push(&nm.x, &mut out);
            }
        }
        out
    }

    /// The reference's inputs.
    fn to_json(&self, observables: &[(&Observable, Vec<f64>, f64)]) -> Value {
        let rows = |a: &[f64]| -> Vec<Vec<f64>> { a.chunks(self.n).map(<[f64]>::to_vec).collect() };
        let q = f64::from(self.schedule.period);
        let bp = self.schedule.breakpoints();
        let segments: Vec<Value> = bp
            .iter()
            .enumerate()
            .filter_map(|(i, &t0)| {
                let t1 = bp.get(i + 1).copied().unwrap_or(q);
                (t1 > t0).then(|| {
                    let mid = 0.5 * (t0 + t1);
                    let s: Vec<f64> = (0..self.meshes.len())
                        .map(|m| self.schedule.value(m, mid))
                        .collect();
                    json!({"t0": t0, "t1": t1, "s": s})
                })
            })
            .collect();
        json!({
            "mass": rows(&self.mass),
            "damping": rows(&self.damping),
            "k_fixed": rows(&self.k_fixed),
            "meshes": self.meshes.iter().map(|(k0, form)| json!({
                "k0": k0,
                "form": form.iter().map(|&(i, a)| json!([i, a])).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "load": self.load,
            "x0": self.x0,
            "period": q,
            "segments": segments,
            "mesh_rate": self.sun_rpm / 60.0 * self.mesh_per_sun,
            "highest_hz": self.highest_hz,
            "sample_rate": SAMPLE_RATE,
            "span": SPAN_S,
            "observables": observables.iter().map(|(o, reference, target)| {
                let mut v = o.to_json();
                v["reference"] = json!(reference);
                v["target_error"] = json!(target);
                v
            }).collect::<Vec<_>>(),
        })
    }
}

/// A linear form on the coordinates: `(index, coefficient)` pairs.
type Form = Vec<(usize, f64)>;

/// A linear functional of the coordinates at every sample of the span:
/// `value_k = sum_terms w_k (form . x_k)` (`w_k = 1` without weights).
struct Observable {
    name: &'static str,
    terms: Vec<(Form, Option<Vec<f64>>)>,
}

impl Observable {
    fn eval(&self, x: &[Vec<f64>]) -> Vec<f64> {
        (0..x[0].len())
            .map(|k| {
                self.terms
                    .iter()
                    .map(|(form, w)| {
                        let d: f64 = form.iter().map(|&(i, a)| a * x[i][k]).sum();
                        w.as_ref().map_or(d, |w| w[k] * d)
                    })
                    .sum()
            })
            .collect()
    }

    fn of(&self, sim: &simulate::Simulation) -> Vec<f64> {
        self.eval(sim.coordinates.as_ref().expect("coordinates kept"))
    }

    fn to_json(&self) -> Value {
        json!({
            "name": self.name,
            "terms": self.terms.iter().map(|(form, w)| json!({
                "form": form.iter().map(|&(i, a)| json!([i, a])).collect::<Vec<_>>(),
                "weights": w,
            })).collect::<Vec<_>>(),
        })
    }
}

/// The observables: the clean accelerometer signal (as `simulate` records it: the
/// ring-planet mesh forces `k0 s(t) d_rp,i` through the Gaussian planet-pass window over
/// the ring mass, here as per-sample weights on each ring-planet deflection), and the first
/// sun-planet mesh deflection.
fn observables(
    g: &Case,
    eq: &Equations,
    s: &SimulationSettings,
    time_s: &[f64],
) -> Vec<Observable> {
    let mut acceleration = Observable {
        name: "acceleration",
        terms: Vec::new(),
    };
    let mut planet = 0;
    for (mi, sig) in eq.schedule.meshes.iter().enumerate() {
        if !matches!(sig.component, Component::RingPlanetMesh(_)) {
            continue;
        }
        let (k0, form) = &eq.meshes[mi];
        let w: Vec<f64> = time_s
            .iter()
            .map(|&t| window(g, s, planet, t) * (k0 * eq.values(t)[mi]) / g.ring.mass)
            .collect();
        acceleration.terms.push((form.clone(), Some(w)));
        planet += 1;
    }
    assert_eq!(eq.schedule.meshes[0].component, Component::SunPlanetMesh(0));
    let deflection = Observable {
        name: "d_sp,1",
        terms: vec![(eq.meshes[0].1.clone(), None)],
    };
    vec![acceleration, deflection]
}

/// The Gaussian planet-pass window of planet `planet` at time `t`, as `simulate` weights
/// its ring-planet mesh force.
fn window(g: &Case, s: &SimulationSettings, planet: usize, t: f64) -> f64 {
    let kin = Kinematics::of(g);
    let sigma = if s.sensor_width > 0.0 {
        s.sensor_width
    } else {
        std::f64::consts::TAU / (4.0 * g.planet_count() as f64)
    };
    let pi = std::f64::consts::PI;
    let revs = s.speed.revolutions(t, s.duration);
    let ang = g.planet_angles[planet] + std::f64::consts::TAU * revs * kin.carrier_per_sun
        - s.sensor_angle;
    let wrapped = (ang + pi).rem_euclid(std::f64::consts::TAU) - pi;
    (-0.5 * (wrapped / sigma).powi(2)).exp()
}

/// Largest deviation from `reference`, relative to the RMS of the reference's fluctuation
/// about its mean.
fn error(x: &[f64], reference: &[f64]) -> f64 {
    let len = reference.len() as f64;
    let mean = reference.iter().sum::<f64>() / len;
    let rms = (reference.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / len).sqrt();
    if x.len() != reference.len() {
        return f64::INFINITY;
    }
    x.iter()
        .zip(reference)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / rms
}

fn main() {
    if let Ok(load) = std::fs::read_to_string("/proc/loadavg") {
        println!("load average at start: {}", load.trim());
    }
    let g = paper_gearbox();
    g.validate().expect("bench gearbox is valid");
    let mut failed = false;

    // 1. Rust, 10 s.
    let full = settings(DURATION_S, 1, false);
    let run = || {
        let t = Instant::now();
        let out = simulate::simulate(&g, &g.a, &full, &|_| {}).expect("simulation");
        (t.elapsed().as_secs_f64(), out)
    };
    let (_, out) = run();
    let rust_s = (0..RUST_RUNS)
        .map(|_| run().0)
        .fold(f64::INFINITY, f64::min);
    let steps = out.time_s.len() - 1;
    println!(
        "Rust simulate: {} model, {} s at {} Hz, {} Newmark steps of {:.3} us, highest natural \
         frequency {:.1} Hz; best of {RUST_RUNS}: {rust_s:.3} s, {:.3e} steps/s",
        out.model,
        DURATION_S,
        SAMPLE_RATE,
        steps,
        out.step_s * 1e6,
        out.highest_natural_hz,
        steps as f64 / rust_s
    );

    // 2. The equations, replayed against simulate.
    let coarse_settings = settings(SPAN_S, 1, true);
    let fine_settings = settings(SPAN_S, FINE_STEPS, true);
    let coarse = simulate::simulate(&g, &g.a, &coarse_settings, &|_| {}).expect("simulation");
    let fine = simulate::simulate(&g, &g.a, &fine_settings, &|_| {}).expect("simulation");
    let finest = simulate::simulate(&g, &g.a, &settings(SPAN_S, FINEST_STEPS, true), &|_| {})
        .expect("simulation");
    let eq = equations(&g, &coarse_settings);
    // Compared on the mesh deflection and the clean acceleration: `simulate` steps with
    // each stiffness state's one-step map, the replay with `Newmark::step`; the two are
    // algebraically identical, but their rounding differs, and the undamped rigid-body
    // rotation, which carries no mesh deflection, integrates that difference into the raw
    // coordinates.
    let mut replay_err: f64 = 0.0;
    for (sim, s) in [(&coarse, &coarse_settings), (&fine, &fine_settings)] {
        let re = eq.replay(s);
        for o in observables(&g, &eq, s, &sim.time_s) {
            let (a, b) = (o.of(sim), o.eval(&re));
            let big = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (x, y) in a.iter().zip(&b) {
                replay_err = replay_err.max((x - y).abs() / big);
            }
        }
    }
    let replay_ok = replay_err <= REPLAY_TOLERANCE;
    failed |= !replay_ok;
    println!(
        "exported equations replayed with Newmark vs simulate (1 and {FINE_STEPS} steps/sample): \
         max difference {replay_err:.1e} of the observables' largest values ({})",
        if replay_ok {
            "same equations"
        } else {
            "MISMATCH"
        }
    );
    // Same first samples in the 10 s run and the short one.
    let head = &out.acceleration_clean[..coarse.acceleration_clean.len()];
    if head != coarse.acceleration_clean.as_slice() {
        println!("note: the 10 s run's first {SPAN_S} s differ from the short run's");
    }

    // 3. Observables and the accuracy of the 1-step run.
    let obs = observables(&g, &eq, &coarse_settings, &coarse.time_s);
    let acc = obs[0].of(&coarse);
    // Against the recorded ring-planet mesh forces through the same window: `simulate`'s
    // clean acceleration also drops the forces' static part and band-limits their jumps
    // (its recorder's anti-aliasing), which a linear functional of the sampled
    // coordinates does not hold.
    let recorded: Vec<f64> = coarse
        .time_s
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            coarse
                .ring_mesh_force
                .iter()
                .enumerate()
                .map(|(p, f)| window(&g, &coarse_settings, p, t) * f[k])
                .sum::<f64>()
                / g.ring.mass
        })
        .collect();
    let sensor_err = error(&acc, &recorded);
    let sensor_ok = sensor_err <= SENSOR_TOLERANCE;
    failed |= !sensor_ok;
    println!(
        "exported sensor weights on simulate's coordinates vs its recorded ring-planet mesh \
         forces through the window: max difference {sensor_err:.1e} of its RMS ({})",
        if sensor_ok { "same signal" } else { "MISMATCH" }
    );
    let runs = [(1, &coarse), (FINE_STEPS, &fine), (FINEST_STEPS, &finest)];
    // (observable, 8-step reference, 1-step error)
    let accuracy: Vec<(&Observable, Vec<f64>, f64)> = obs
        .iter()
        .map(|o| {
            let reference = o.of(&fine);
            let e = error(&o.of(&coarse), &reference);
            (o, reference, e)
        })
        .collect();
    println!(
        "accuracy of the 1-step run over the first {SPAN_S} s ({} samples) against Rust with \
         {FINE_STEPS} steps/sample (max error over the RMS of the fluctuation about the mean):",
        coarse.time_s.len()
    );
    for (o, _, e) in &accuracy {
        println!(
            "  {:<13} {e:.2e}{}",
            o.name,
            if o.name == GATED { "  (gated)" } else { "" }
        );
    }
    println!();

    // 4. scipy.
    let input = eq.to_json(&accuracy);
    let scipy = run_python("simulate_scipy.py", &input);
    // (observable, label, seconds for 10 s, error, continuous variant)
    let mut references: Vec<(&str, String, f64, f64, bool)> = Vec::new();
    match &scipy {
        Ok(v) => {
            println!(
                "python {}, numpy {}, scipy {}",
                v["python"].as_str().unwrap_or("?"),
                v["numpy"].as_str().unwrap_or("?"),
                v["scipy"].as_str().unwrap_or("?")
            );
            println!(
                "solve_ivp over {SPAN_S} s, t_eval at the samples; errors as above against Rust \
                 {FINE_STEPS}-step; time: best of {} runs for the configurations meeting a target:",
                v["runs"].as_u64().unwrap_or(0)
            );
            let header: Vec<String> = accuracy
                .iter()
                .map(|(o, _, e)| format!("{} <= {e:.2e}", o.name))
                .collect();
            println!(
                "  {:<7} {:<11} {:>7} {:>9} {:>8} {:>10}  {}",
                "method",
                "variant",
                "rtol",
                "time s",
                "nfev",
                "10 s est.",
                header.join("  ")
            );
            for a in v["attempts"].as_array().into_iter().flatten() {
                let secs = a["best_seconds"]
                    .as_f64()
                    .or(a["seconds"].as_f64())
                    .unwrap_or(f64::NAN);
                let errs: Vec<String> = accuracy
                    .iter()
                    .map(|(o, _, target)| {
                        let e = a["errors"][o.name].as_f64().unwrap_or(f64::INFINITY);
                        format!(
                            "{:>w$}",
                            format!("{e:.2e} {}", if e <= *target { "ok" } else { "  " }),
                            w = o.name.len() + 12
                        )
                    })
                    .collect();
                println!(
                    "  {:<7} {:<11} {:>7.1e} {:>9.3} {:>8} {:>10.2}  {}{}",
                    a["method"].as_str().unwrap_or("?"),
                    a["variant"].as_str().unwrap_or("?"),
                    a["rtol"].as_f64().unwrap_or(f64::NAN),
                    secs,
                    a["nfev"].as_u64().unwrap_or(0),
                    secs * DURATION_S / SPAN_S,
                    errs.join("  "),
                    if a["success"].as_bool() == Some(false) {
                        format!("  (failed: {})", a["message"].as_str().unwrap_or("?"))
                    } else {
                        String::new()
                    }
                );
            }
            // Cross-check: Rust converges to scipy's tight solution as the step shrinks.
            let tight = &v["tightest"];
            println!(
                "cross-check against scipy {} ({}) rtol {:.1e}, Rust error at 1 / {FINE_STEPS} / \
                 {FINEST_STEPS} steps per sample:",
                tight["method"].as_str().unwrap_or("?"),
                tight["variant"].as_str().unwrap_or("?"),
                tight["rtol"].as_f64().unwrap_or(f64::NAN),
            );
            for o in &obs {
                let exact = f64s(&tight["series"][o.name]);
                let errs: Vec<f64> = runs
                    .iter()
                    .map(|(_, sim)| error(&o.of(sim), &exact))
                    .collect();
                let converges = errs[2] <= errs[0] / CONVERGENCE_FACTOR;
                failed |= !converges;
                println!(
                    "  {:<13} {:.2e} / {:.2e} / {:.2e} ({})",
                    o.name,
                    errs[0],
                    errs[1],
                    errs[2],
                    if converges {
                        "Rust converges to scipy's solution"
                    } else {
                        "MISMATCH"
                    }
                );
            }
            for (o, _, _) in &accuracy {
                for (key, continuous) in [("chosen", false), ("chosen_continuous", true)] {
                    let Some(c) = v[key][o.name].as_object() else {
                        continue;
                    };
                    if continuous && v["chosen"][o.name] == v[key][o.name] {
                        continue;
                    }
                    let secs = c["seconds"].as_f64().unwrap_or(f64::NAN);
                    let half = c["seconds_half"].as_f64().unwrap_or(f64::NAN);
                    let label = format!(
                        "{} ({}), rtol {:.1e}",
                        c["method"].as_str().unwrap_or("?"),
                        c["variant"].as_str().unwrap_or("?"),
                        c["rtol"].as_f64().unwrap_or(f64::NAN)
                    );
                    println!(
                        "fastest meeting {}{}: {label}, {secs:.3} s over {SPAN_S} s, {half:.3} s \
                         over its first half ({:.2})",
                        o.name,
                        if continuous { " in one call" } else { "" },
                        half / secs
                    );
                    references.push((
                        o.name,
                        label,
                        secs * DURATION_S / SPAN_S,
                        c["error"].as_f64().unwrap_or(f64::NAN),
                        continuous,
                    ));
                }
            }
        }
        Err(e) => {
            println!("scipy reference NOT measured: {e}");
            println!(
                "(install python3 with numpy and scipy for the comparison; Rust numbers follow)"
            );
        }
    }
    println!();

    // 5. Table.
    println!(
        "{:<13} {:<40} {:>10} {:>9} {:>8}",
        "matched on", "10 s at 51.2 kHz, paper model (11 DOF)", "time s", "error", "ratio"
    );
    let mut verdict = format!("target {TARGET_RATIO}x: not measured");
    for (o, _, e) in &accuracy {
        println!(
            "{:<13} {:<40} {:>10.3} {:>9.2e} {:>8}",
            o.name, "Rust simulate (Newmark, 1 step/sample)", rust_s, e, "1x"
        );
        for (name, label, t, err, continuous) in &references {
            if name != &o.name {
                continue;
            }
            let ratio = t / rust_s;
            println!(
                "{:<13} {:<40} {:>10.2} {:>9.2e} {:>7.1}x",
                "",
                format!("scipy {label}"),
                t,
                err,
                ratio
            );
            if o.name == GATED && !continuous {
                verdict = format!(
                    "target {TARGET_RATIO}x on the {GATED}: ratio {ratio:.1}x, {}",
                    if ratio >= TARGET_RATIO {
                        "met"
                    } else {
                        "NOT met"
                    }
                );
            }
        }
    }
    println!("{verdict}");
    println!(
        "(Rust: best of {RUST_RUNS} runs of the full {DURATION_S} s; scipy: best time over the \
         first {SPAN_S} s scaled linearly to {DURATION_S} s; ratio = scipy time over Rust time; \
         gated: the fastest configuration of either variant)"
    );
    if let Ok(load) = std::fs::read_to_string("/proc/loadavg") {
        println!("load average at the end: {}", load.trim());
    }
    if failed {
        eprintln!("error: the reference disagrees with Rust (see above)");
        std::process::exit(1);
    }
}
