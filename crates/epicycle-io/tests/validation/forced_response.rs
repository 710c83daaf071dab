//! The harmonic-balance forced response ([`epicycle_core::response`]) against the time
//! integration of [`epicycle_core::simulate`], an independent method (Newmark steps of
//! the physical equations with the exact stiffness switches, started from the static
//! deflection and run until the start-up transient has decayed): on several gear sets,
//! both models with planet bearings, both waveforms and several speeds, the settled mesh
//! deflections must be the balance's periodic solution.
//!
//! The time integration's own error is measured, not assumed: each comparison runs at two
//! step sizes, and the difference from the balance must shrink as the step does (the
//! average-acceleration scheme is second order), so what is left is the integrator's error
//! and not a disagreement of the two methods.

use epicycle_core::model::Component;
use epicycle_core::response::{self, Periodic, PlanetTransmissionError, TransmissionError};
use epicycle_core::settings::AnalysisSettings;
use epicycle_core::simulate::{self, SimulationSettings};
use epicycle_core::stiffness::Waveform;
use epicycle_core::{Gearbox, Model, ModelKind};

use super::carrier_rotation::example;

/// A comparison case: gearbox, model, waveform, eps, damping ratio and sun speeds.
struct Case {
    label: &'static str,
    gearbox: Gearbox,
    model: ModelKind,
    waveform: Waveform,
    eps: f64,
    zeta: f64,
    speeds: Vec<f64>,
}

fn settings(c: &Case) -> AnalysisSettings {
    let mut a = AnalysisSettings::with_model(c.model);
    a.mesh_variation.waveform = c.waveform.clone();
    a.mesh_variation.amplitude = c.eps;
    a
}

/// The largest difference between the integrated and the balanced mesh deflections over
/// the last `periods` mesh periods, relative to the largest dynamic deflection (the
/// deflection less its mean) of the balance; and that dynamic deflection, m.
fn compare(c: &Case, rpm: f64, steps_per_sample: usize, harmonics: usize) -> (f64, f64) {
    let mut g = c.gearbox.clone();
    g.damping_ratio = c.zeta;
    let a = settings(c);
    let torque = 100.0;
    let p = response::prepare(&g, &a, torque, harmonics).unwrap();
    let kin = epicycle_core::geometry::Kinematics::of(&g);
    let mesh_hz = kin.mesh_hz(rpm);
    let sol = p.system.solve(mesh_hz).unwrap();
    // The slowest elastic mode sets how long the start-up transient lasts.
    let slowest = p.system.omega.iter().copied().fold(f64::INFINITY, f64::min);
    let settle = 28.0 / (c.zeta * slowest);
    let periods = 3.0;
    let mut s = SimulationSettings::new(rpm);
    s.sample_rate = 100_000.0;
    s.steps_per_sample = steps_per_sample;
    s.duration = settle + periods / mesh_hz;
    s.input_torque = torque;
    s.keep_coordinates = true;
    let sim = simulate::simulate(&g, &a, &s, &|_| {}).unwrap();
    let coords = sim.coordinates.as_ref().unwrap();
    let model = Model::new(&g, c.model);
    let q = f64::from(p.system.period);
    let first = (settle * s.sample_rate) as usize;
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    for (m, comp) in p.mesh_components.iter().enumerate() {
        let term = model.terms.iter().find(|t| t.component == *comp).unwrap();
        let form = model.numeric_form(term);
        let d = &sol.deflection[m];
        for (i, &t) in sim.time_s.iter().enumerate().skip(first) {
            let x = (mesh_hz * t / q).rem_euclid(1.0);
            let hb = Periodic::evaluate(d, x);
            let integrated: f64 = form.iter().map(|&(j, f)| f * coords[j][i]).sum();
            worst = worst.max((integrated - hb).abs());
            scale = scale.max((hb - d[0].re).abs());
        }
    }
    (worst / scale, scale)
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            label: "Lin & Parker N=3, planar, rectangular",
            gearbox: example("lin_parker_1999_n3"),
            model: ModelKind::Planar,
            waveform: Waveform::Rectangular,
            eps: 0.2,
            zeta: 0.05,
            speeds: vec![700.0, 2300.0],
        },
        Case {
            label: "Lin & Parker N=5, planar, cosine",
            gearbox: example("lin_parker_1999_n5"),
            model: ModelKind::Planar,
            waveform: Waveform::Cosine,
            eps: 0.3,
            zeta: 0.05,
            speeds: vec![1100.0, 3100.0],
        },
        Case {
            label: "paper, paper model, rectangular",
            gearbox: example("paper"),
            model: ModelKind::Paper,
            waveform: Waveform::Rectangular,
            eps: 0.2,
            zeta: 0.05,
            speeds: vec![900.0, 4000.0],
        },
        Case {
            label: "Cooley & Parker N=4, planar, rectangular",
            gearbox: super::cooley_parker_2012::gearbox(4),
            model: ModelKind::Planar,
            waveform: Waveform::Rectangular,
            eps: 0.15,
            zeta: 0.05,
            speeds: vec![1500.0],
        },
    ]
}

/// The exact periodic response of a piecewise-constant (rectangular) stiffness, by
/// shooting: over each constant segment the state `z = [W y, y']` of the balanced modal
/// equations moves by the exponential of the augmented matrix `[[A, e], [0, 0]]` (`e` the
/// static load on `y''`), so one base period is `z -> Phi z + c` exactly and the periodic
/// state is `(I - Phi)^-1 c`. Returns the mesh deflections at `phases` (base periods).
fn shooting(
    g: &Gearbox,
    a: &AnalysisSettings,
    torque: f64,
    mesh_hz: f64,
    phases: &[f64],
) -> Vec<Vec<f64>> {
    use epicycle_core::perturbation::{self, Coupling};
    use epicycle_core::stability::{expm::expm, ParametricSystem};
    use faer::linalg::solvers::Solve;
    use faer::Mat;
    let model = Model::new(g, a.model);
    let p = perturbation::prepare(g, &a.mesh_variation, &model).unwrap();
    let coupling = Coupling::new(&p, &model, g.damping_ratio, a.perturbation.zeroth_order);
    let sys = ParametricSystem::new(&coupling, p.schedule.clone());
    let hb = response::prepare(g, a, torque, 1).unwrap();
    let n = sys.n();
    let n2 = 2 * n;
    let q = f64::from(p.schedule.period);
    let aug = |tau: f64, dt: f64| {
        let mut m = Mat::<f64>::zeros(n2, n2);
        sys.state_matrix(tau, &mut m);
        let full = Mat::<f64>::from_fn(n2 + 1, n2 + 1, |r, c| {
            if r < n2 && c < n2 {
                m[(r, c)] * dt
            } else if r >= n && r < n2 && c == n2 {
                hb.system.load[r - n] * dt
            } else {
                0.0
            }
        });
        expm(&full)
    };
    let bp = p.schedule.breakpoints();
    let segments: Vec<(f64, f64)> = bp
        .iter()
        .enumerate()
        .map(|(i, &t0)| (t0, if i + 1 < bp.len() { bp[i + 1] } else { q }))
        .filter(|(t0, t1)| t1 > t0)
        .collect();
    let mut period = Mat::<f64>::identity(n2 + 1, n2 + 1);
    for &(t0, t1) in &segments {
        period = &aug(0.5 * (t0 + t1), (t1 - t0) / mesh_hz) * &period;
    }
    let lhs = Mat::<f64>::from_fn(n2, n2, |r, c| f64::from(r == c) - period[(r, c)]);
    let rhs = Mat::<f64>::from_fn(n2, 1, |r, _| period[(r, n2)]);
    let z0 = lhs.partial_piv_lu().solve(&rhs);
    // The state at each phase: from the start of its segment.
    let mut starts = Vec::new();
    let mut z = Mat::<f64>::from_fn(n2 + 1, 1, |r, _| if r < n2 { z0[(r, 0)] } else { 1.0 });
    for &(t0, t1) in &segments {
        starts.push((t0, t1, z.clone()));
        z = &aug(0.5 * (t0 + t1), (t1 - t0) / mesh_hz) * &z;
    }
    phases
        .iter()
        .map(|&x| {
            let tau = x * q;
            let (t0, t1, z) = starts
                .iter()
                .find(|(t0, t1, _)| tau >= *t0 && tau < *t1)
                .unwrap();
            let zt = &aug(0.5 * (t0 + t1), (tau - t0) / mesh_hz) * z;
            sys.meshes
                .iter()
                .map(|(_, b)| (0..n).map(|i| b[i] * zt[(i, 0)] / sys.omega[i]).sum())
                .collect()
        })
        .collect()
}

/// The balance's largest deflection error against the exact shooting solution, relative
/// to the largest dynamic deflection, and its truncation estimate.
fn against_shooting(g: &Gearbox, a: &AnalysisSettings, rpm: f64, harmonics: usize) -> (f64, f64) {
    let torque = 100.0;
    let p = response::prepare(g, a, torque, harmonics).unwrap();
    let mesh_hz = epicycle_core::geometry::Kinematics::of(g).mesh_hz(rpm);
    let sol = p.system.solve(mesh_hz).unwrap();
    let half = p.system.halved().solve(mesh_hz).unwrap();
    // Phases off the breakpoints (the deflection is continuous there anyway).
    let phases: Vec<f64> = (0..97).map(|i| (i as f64 + 0.37) / 97.0).collect();
    let exact = shooting(g, a, torque, mesh_hz, &phases);
    let (mut worst, mut scale, mut halving) = (0.0f64, 0.0f64, 0.0f64);
    for (x, e) in phases.iter().zip(&exact) {
        for (m, d) in sol.deflection.iter().enumerate() {
            let hb = Periodic::evaluate(d, *x);
            worst = worst.max((hb - e[m]).abs());
            halving = halving.max((hb - Periodic::evaluate(&half.deflection[m], *x)).abs());
            scale = scale.max((e[m] - d[0].re).abs());
        }
    }
    (worst / scale, halving / scale)
}

/// On every rectangular case the balance converges to the exact periodic solution as the
/// harmonics grow (the acceleration jumps with the stiffness, so the error falls about
/// fourfold per doubling once the harmonics pass the highest natural frequency), and the
/// halving estimate the analysis reports bounds the true error from above.
#[test]
fn rectangular_balance_converges_to_the_exact_periodic_solution() {
    for c in cases()
        .into_iter()
        .filter(|c| c.waveform == Waveform::Rectangular)
    {
        let mut g = c.gearbox.clone();
        g.damping_ratio = c.zeta;
        let a = settings(&c);
        let top = response::prepare(&g, &a, 100.0, 1)
            .unwrap()
            .system
            .omega
            .iter()
            .copied()
            .fold(0.0, f64::max)
            / std::f64::consts::TAU;
        for &rpm in &c.speeds {
            let mesh_hz = epicycle_core::geometry::Kinematics::of(&g).mesh_hz(rpm);
            let runs: Vec<(usize, f64, f64, f64)> = [16, 32, 64]
                .iter()
                .map(|&h| {
                    let (err, est) = against_shooting(&g, &a, rpm, h);
                    let reach = h as f64 * mesh_hz / top;
                    println!(
                        "{} at {rpm} rpm, H = {h}: error {err:.2e}, estimate {est:.2e}, H f_mesh / f_top = {reach:.2}",
                        c.label
                    );
                    (h, err, est, reach)
                })
                .collect();
            for w in runs.windows(2) {
                assert!(w[1].1 < 0.5 * w[0].1, "{} at {rpm} rpm: {runs:?}", c.label);
            }
            // Where the kept harmonics reach the highest natural frequency (the analysis's
            // `resolved`), the halving estimate bounds the error.
            for &(h, err, est, reach) in &runs {
                if reach >= 1.0 {
                    assert!(
                        err <= est,
                        "{} at {rpm} rpm, H = {h}: error {err} above its estimate {est}",
                        c.label
                    );
                }
            }
            assert!(runs[2].1 < 2.5e-2, "{} at {rpm} rpm: {runs:?}", c.label);
        }
    }
}

/// Smooth stiffness (cosine): the settled time integration is the balance to the
/// integrator's second order (the difference falls about sixteenfold when the step is
/// quartered) and within 1e-3 of the dynamic deflection at the finer step.
#[test]
fn smooth_balance_is_the_settled_time_integration() {
    for c in cases()
        .into_iter()
        .filter(|c| c.waveform == Waveform::Cosine)
    {
        for &rpm in &c.speeds {
            let (coarse, scale) = compare(&c, rpm, 2, 16);
            let (fine, _) = compare(&c, rpm, 8, 16);
            println!("{} at {rpm} rpm: dynamic deflection {scale:.3e} m, difference {coarse:.2e} (h), {fine:.2e} (h/4)", c.label);
            assert!(
                fine < coarse / 12.0,
                "{} at {rpm} rpm: {coarse} then {fine}",
                c.label
            );
            assert!(fine < 1e-3, "{} at {rpm} rpm: {fine}", c.label);
        }
    }
}

/// Rectangular stiffness: the time integration takes a switch inside a step as the
/// time-weighted stiffness, which is first order, so its difference from the (converged)
/// balance falls about fourfold when the step is quartered: it is the integrator's error.
#[test]
fn rectangular_time_integration_converges_to_the_balance() {
    for c in cases()
        .into_iter()
        .filter(|c| c.waveform == Waveform::Rectangular)
    {
        for &rpm in &c.speeds {
            let (coarse, scale) = compare(&c, rpm, 2, 64);
            let (fine, _) = compare(&c, rpm, 8, 64);
            println!("{} at {rpm} rpm: dynamic deflection {scale:.3e} m, difference {coarse:.2e} (h), {fine:.2e} (h/4)", c.label);
            assert!(
                fine < coarse / 3.0,
                "{} at {rpm} rpm: {coarse} then {fine}",
                c.label
            );
        }
    }
}

/// The largest difference over the last base period between the time integration of the
/// modal equations with the contact law (RK4 in `y`; the mesh forces `k0 s(t) g(d - e(t))`
/// evaluated in time, not from harmonics, under the torque's modal load `load` alone),
/// started from the orbit's state, and the orbit's mesh deflections, relative to its
/// largest dynamic deflection. `error(m, tau)` is mesh `m`'s unloaded transmission error
/// at `tau` mesh periods, in its turned sense (0: none). With `bearings` (a radial
/// clearance and the pairs of the system's coordinates that are planet bearings), their
/// forces are [`clearance_law`]'s and their deflections are compared too.
///
/// [`clearance_law`]: epicycle_core::response::nonlinear::clearance_law
#[allow(clippy::too_many_arguments)]
fn integrate_from_orbit(
    nl: &epicycle_core::response::nonlinear::NonlinearBalance,
    p: &response::Prepared,
    x: &[f64],
    mesh_hz: f64,
    omega_h: f64,
    periods: usize,
    load: &[f64],
    error: &dyn Fn(usize, f64) -> f64,
    bearings: Option<(f64, &[[usize; 2]])>,
) -> f64 {
    use epicycle_core::response::nonlinear::clearance_law;
    let sys = nl.hb;
    let n = sys.omega.len();
    let q = f64::from(sys.period);
    let means: Vec<f64> = (0..nl.meshes()).map(|m| p.schedule.mean(m)).collect();
    let d = sys.deflections(x);
    let mut state = nl.modal_state(x, mesh_hz);
    let rhs = |t: f64, z: &[f64]| -> Vec<f64> {
        let tau = mesh_hz * t;
        let mut acc: Vec<f64> = (0..n)
            .map(|j| {
                load[j] - 2.0 * sys.zeta * sys.omega[j] * z[n + j] - sys.omega[j].powi(2) * z[j]
            })
            .collect();
        for (m, (k0, b)) in sys.meshes.iter().enumerate().take(nl.meshes()) {
            let dm: f64 = (0..n).map(|j| b[j] * z[j]).sum();
            let force =
                k0 * p.schedule.value(m, tau) * (dm - error(m, tau)).max(0.0) - k0 * means[m] * dm;
            for j in 0..n {
                acc[j] -= b[j] * force;
            }
        }
        if let Some((radius, pairs)) = bearings {
            for &[a, c] in pairs {
                let (ka, ba) = (&sys.meshes[a].0, &sys.meshes[a].1);
                let (kc, bc) = (&sys.meshes[c].0, &sys.meshes[c].1);
                let da: f64 = (0..n).map(|j| ba[j] * z[j]).sum();
                let dc: f64 = (0..n).map(|j| bc[j] * z[j]).sum();
                let (f, _) = clearance_law([*ka, *kc], radius, [da, dc]);
                // The modes carry the springs' linear part.
                let (fa, fc) = (f[0] - ka * da, f[1] - kc * dc);
                for j in 0..n {
                    acc[j] -= ba[j] * fa + bc[j] * fc;
                }
            }
        }
        z[n..].iter().copied().chain(acc).collect()
    };
    // Steps short against the fastest mode (omega h = 0.05).
    let f_base = mesh_hz / q;
    let top = sys.omega.iter().copied().fold(0.0, f64::max);
    let per_period = ((top / f_base / omega_h).ceil() as usize).max(2000);
    let h = 1.0 / f_base / per_period as f64;
    let (mut t, mut err, mut scale) = (0.0, 0.0f64, 0.0f64);
    for period in 0..periods {
        for step in 0..per_period {
            let k1 = rhs(t, &state);
            let s2: Vec<f64> = state
                .iter()
                .zip(&k1)
                .map(|(a, b)| a + 0.5 * h * b)
                .collect();
            let k2 = rhs(t + 0.5 * h, &s2);
            let s3: Vec<f64> = state
                .iter()
                .zip(&k2)
                .map(|(a, b)| a + 0.5 * h * b)
                .collect();
            let k3 = rhs(t + 0.5 * h, &s3);
            let s4: Vec<f64> = state.iter().zip(&k3).map(|(a, b)| a + h * b).collect();
            let k4 = rhs(t + h, &s4);
            for j in 0..2 * n {
                state[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
            t += h;
            if period + 1 == periods {
                let phase = ((step + 1) as f64 / per_period as f64).rem_euclid(1.0);
                for (m, (_, b)) in sys.meshes.iter().enumerate() {
                    let integrated: f64 = (0..n).map(|j| b[j] * state[j]).sum();
                    let balanced = Periodic::evaluate(&d[m], phase);
                    err = err.max((integrated - balanced).abs());
                    scale = scale.max((balanced - d[m][0].re).abs());
                }
            }
        }
    }
    err / scale
}

/// The contact system of `g` under `a` at `torque` with `h` mesh harmonics, each mesh
/// turned to compress positively, with its planet bearings added as coordinates (for a
/// balance with bearing clearance): the prepared gearbox, the system and the bearings'
/// pairs of coordinates.
fn with_planet_bearings(
    g: &Gearbox,
    a: &AnalysisSettings,
    torque: f64,
    h: usize,
) -> (
    response::Prepared,
    response::HarmonicBalance,
    Vec<[usize; 2]>,
) {
    let p = response::prepare(g, a, torque, h).unwrap();
    let (mut sys, _, _) = response::contact_system_turned(&p).unwrap();
    let pairs = response::add_planet_bearings(&mut sys, &p);
    (p, sys, pairs)
}

/// The least static mesh deflection of `g` under `a` at 100 N m (each mesh in its sense of
/// compression), m.
fn least_static_deflection(g: &Gearbox, a: &AnalysisSettings, h: usize) -> f64 {
    let plain = response::prepare(g, a, 100.0, h).unwrap();
    let (sys, _) = response::contact_system(&plain).unwrap();
    sys.solve(0.0)
        .unwrap()
        .deflection
        .iter()
        .map(|d| d[0].re)
        .fold(f64::INFINITY, f64::min)
}

/// Contact loss: near a primary resonance under a light load the teeth separate, the
/// branch folds (softening: the upper branch leans to lower speed), and the stable orbits
/// that lose contact are periodic solutions of a time integration with the same contact
/// law. Each loss and regain of contact is a kink of the mesh force that rings every mode,
/// so (as with a stiffness that jumps) the balance converges once its harmonics reach the
/// highest natural frequency: there the difference is 2e-5 to 2e-4 of the dynamic
/// deflection (measured), 15 to 20 times less than with 16 harmonics, which do not reach
/// it.
#[test]
fn nonlinear_orbits_are_periodic_solutions_of_the_time_integration() {
    use epicycle_core::response::nonlinear::{Contact, NonlinearBalance};
    let (g, a) = light_paper();
    let kin = epicycle_core::geometry::Kinematics::of(&g);
    let p16 = response::prepare(&g, &a, 100.0, 16).unwrap();
    let (sys16, _) = response::contact_system(&p16).unwrap();
    let nl16 = NonlinearBalance::new(&sys16, &p16.schedule, Contact { backlash: None }, 512);
    let (branch, _, _) = paper_branch(&nl16, &kin);
    let lowest = branch
        .orbits
        .iter()
        .map(|o| o.mesh_hz)
        .fold(f64::INFINITY, f64::min);
    assert!(
        lowest < kin.mesh_hz(180.0),
        "softening: the branch leans below the start"
    );
    let top_hz = sys16.omega.iter().copied().fold(0.0, f64::max) / std::f64::consts::TAU;
    let mut checked = 0;
    for o in branch
        .orbits
        .iter()
        .filter(|o| o.separated > 0.05)
        .step_by(150)
    {
        if nl16.spectral_radius(&o.x, o.mesh_hz) >= 1.0 {
            continue;
        }
        // The same orbit with harmonics reaching 1.25 times the highest natural frequency.
        let h = ((1.25 * top_hz / o.mesh_hz).ceil() as usize).min(100);
        let ph = response::prepare(&g, &a, 100.0, h).unwrap();
        let (sysh, _) = response::contact_system(&ph).unwrap();
        let nlh =
            NonlinearBalance::new(&sysh, &ph.schedule, Contact { backlash: None }, 8 * h + 64);
        let x0 = sysh.unknowns_of(&sys16.deflections(&o.x));
        let (xh, _) = nlh.solve(o.mesh_hz, &x0).unwrap();
        let none = |_: usize, _: f64| 0.0;
        let e16 = integrate_from_orbit(
            &nl16,
            &p16,
            &o.x,
            o.mesh_hz,
            0.05,
            10,
            &sys16.load,
            &none,
            None,
        );
        let eh = integrate_from_orbit(&nlh, &ph, &xh, o.mesh_hz, 0.05, 10, &sysh.load, &none, None);
        println!(
            "orbit at {:.2} rpm, out of contact {:.0} % of the period: difference {e16:.2e} with 16 harmonics, {eh:.2e} with {h}",
            kin.sun_rpm(o.mesh_hz),
            100.0 * o.separated
        );
        assert!(eh < 5e-4, "{eh}");
        assert!(eh < 0.1 * e16, "{eh} {e16}");
        checked += 1;
    }
    assert!(
        checked >= 2,
        "{checked} stable orbits with contact loss checked"
    );
}

/// The static load with planet-bearing clearance, in closed form: on equally spaced
/// identical planets each planet carries its share whatever its bearing, so the meshes'
/// forces, hence their deflections, and the bearings' forces are those without
/// clearance, and each planet sits the clearance further along its bearing force
/// (isotropic bearings: `|d| = |d_lin| + c`, the same direction). Without stiffness
/// variation, on the paper model and the planar one.
#[test]
fn the_static_load_presses_each_planet_its_clearance_further_along_its_bearing_force() {
    use epicycle_core::response::nonlinear::{Contact, NonlinearBalance};
    for (name, model) in [
        ("paper", ModelKind::Paper),
        ("lin_parker_1999_n3", ModelKind::Planar),
    ] {
        let g = example(name);
        let mut a = AnalysisSettings::with_model(model);
        a.mesh_variation.amplitude = 0.0;
        let (p, sys, pairs) = with_planet_bearings(&g, &a, 100.0, 4);
        let lin = sys.solve(0.0).unwrap();
        for c in [5e-6, 20e-6, 100e-6] {
            let nl = NonlinearBalance::new(&sys, &p.schedule, Contact { backlash: None }, 64)
                .with_bearing_clearance(c, pairs.clone());
            let (x, it) = nl.solve(0.0, &sys.unknowns_of(&lin.deflection)).unwrap();
            let d = sys.deflections(&x);
            let orbit = nl.orbit(0.0, x, it, false);
            for (m, (dm, lm)) in d.iter().zip(&lin.deflection).enumerate().take(nl.meshes()) {
                let (got, want) = (dm[0].re, lm[0].re);
                assert!(
                    (got - want).abs() < 1e-9 * want.abs(),
                    "{name} mesh {m}: {got} {want}"
                );
            }
            for (i, &[ia, ib]) in pairs.iter().enumerate() {
                let (la, lb) = (lin.deflection[ia][0].re, lin.deflection[ib][0].re);
                let (da, db) = (d[ia][0].re, d[ib][0].re);
                let (r_lin, r) = (la.hypot(lb), da.hypot(db));
                assert!(
                    (r - (r_lin + c)).abs() < 1e-9 * r,
                    "{name} planet {i}: {r} against {r_lin} + {c}"
                );
                assert!(
                    (la * db - lb * da).abs() < 1e-9 * r * r_lin,
                    "{name} planet {i}: turned"
                );
                let k = sys.meshes[ia].0;
                let f_lin = k * r_lin;
                let f = orbit.bearing_force[i];
                assert!(
                    (f - f_lin).abs() < 1e-9 * f_lin,
                    "{name} planet {i}: {f} N against {f_lin} N"
                );
            }
            assert_eq!(orbit.bearing_free, 0.0);
        }
    }
}

/// Planet bearings with a radial clearance: with the planets pressed on their pins by the
/// torque (on the paper's gearbox, 1562 N a bearing at 50 N m against 20 um of clearance)
/// and the meshes in contact, the bearing forces are smooth and the balance converges as
/// fast as the linear one: its orbits are periodic solutions of a time integration with
/// the same two contact laws (meshes in compression only, the round clearance), for the
/// meshes' and the bearings' deflections alike, on the paper model and the planar one.
/// Near the resonance the meshes lose contact (a kink), and there the orbits with 16
/// harmonics are approximate, as without clearance.
#[test]
fn bearing_clearance_orbits_are_periodic_solutions_of_the_time_integration() {
    use epicycle_core::response::nonlinear::{Contact, ContinuationOptions, NonlinearBalance};
    let clearance = 20e-6;
    for (name, model, range) in [
        ("paper", ModelKind::Paper, (120.0, 230.0)),
        ("lin_parker_1999_n3", ModelKind::Planar, (300.0, 900.0)),
    ] {
        let (mut g, mut a) = light_paper();
        if name != "paper" {
            g = example(name);
            g.damping_ratio = 0.02;
            a.model = model;
        }
        let kin = epicycle_core::geometry::Kinematics::of(&g);
        let h = 16;
        let (p, sys, pairs) = with_planet_bearings(&g, &a, 50.0, h);
        assert_eq!(pairs.len(), g.planet_count(), "{name}");
        let nl = NonlinearBalance::new(&sys, &p.schedule, Contact { backlash: None }, 8 * h + 64)
            .with_bearing_clearance(clearance, pairs.clone());
        let branch = nl
            .continuation(&ContinuationOptions {
                from_hz: kin.mesh_hz(range.0),
                to_hz: kin.mesh_hz(range.1),
                floquet_every: 0,
                ..Default::default()
            })
            .unwrap();
        let (mut smooth, mut kinked) = (Vec::new(), Vec::new());
        for o in branch.orbits.iter().step_by(25) {
            if nl.spectral_radius(&o.x, o.mesh_hz) >= 1.0 {
                continue;
            }
            let e = integrate_from_orbit(
                &nl,
                &p,
                &o.x,
                o.mesh_hz,
                0.05,
                10,
                &sys.load,
                &|_, _| 0.0,
                Some((clearance, &pairs)),
            );
            println!(
                "{name} at {:.1} rpm: separated {:.0} %, off the pin {:.0} %, bearing force up to {:.0} N: difference {e:.2e}",
                kin.sun_rpm(o.mesh_hz),
                100.0 * o.separated,
                100.0 * o.bearing_free,
                o.bearing_force.iter().copied().fold(0.0, f64::max)
            );
            if o.separated == 0.0 && o.bearing_free == 0.0 {
                smooth.push(e);
            } else {
                kinked.push((o, e));
            }
        }
        assert!(
            smooth.len() >= 3,
            "{name}: {} smooth orbits checked",
            smooth.len()
        );
        let worst = smooth.iter().copied().fold(0.0, f64::max);
        assert!(worst < 1e-6, "{name}: smooth orbits differ by {worst:e}");
        // An orbit that loses contact, again with harmonics reaching 1.25 times the
        // highest natural frequency: then it is the time integration's.
        let top_hz = sys.omega.iter().copied().fold(0.0, f64::max) / std::f64::consts::TAU;
        // (On the paper's gearbox; the planar range here stays below its resonances.)
        assert_eq!(!kinked.is_empty(), name == "paper", "{name}");
        let Some((o, e16)) = kinked
            .iter()
            .max_by(|a, b| a.0.mesh_hz.total_cmp(&b.0.mesh_hz))
            .map(|&(o, e)| (o.clone(), e))
        else {
            continue;
        };
        let hh = ((1.25 * top_hz / o.mesh_hz).ceil() as usize).min(100);
        let (ph, sysh, pairs_h) = with_planet_bearings(&g, &a, 50.0, hh);
        let nlh =
            NonlinearBalance::new(&sysh, &ph.schedule, Contact { backlash: None }, 8 * hh + 64)
                .with_bearing_clearance(clearance, pairs_h.clone());
        let (xh, _) = nlh
            .solve(o.mesh_hz, &sysh.unknowns_of(&sys.deflections(&o.x)))
            .unwrap();
        let eh = integrate_from_orbit(
            &nlh,
            &ph,
            &xh,
            o.mesh_hz,
            0.05,
            10,
            &sysh.load,
            &|_, _| 0.0,
            Some((clearance, &pairs_h)),
        );
        println!(
            "{name} at {:.1} rpm with {hh} harmonics: difference {eh:.2e} (16: {e16:.2e})",
            kin.sun_rpm(o.mesh_hz)
        );
        assert!(
            eh < 5e-4 && eh < 0.1 * e16,
            "{name}: {eh:e} with {hh}, {e16:e} with 16"
        );
    }
}

/// An unloaded transmission error without stiffness variation (eps = 0) is a plain
/// harmonic displacement excitation: with peaks at the mesh frequency and its second
/// harmonic, the balance's deflection at each of them must be the modal frequency response
/// at that frequency to `sum_m b_m k0_m e_ml`, computed here directly, and the static part
/// must be the torque's alone. With the variation on, the response is linear in the error
/// (doubling it doubles the change it makes) and the harmonics superpose (the change of
/// both is the sum of the changes of each).
#[test]
fn transmission_error_is_the_modal_frequency_response() {
    use epicycle_core::response::nonlinear::C64;
    for (g, model) in [
        (example("paper"), ModelKind::Paper),
        (example("lin_parker_1999_n3"), ModelKind::Planar),
    ] {
        let mut a = AnalysisSettings::with_model(model);
        a.mesh_variation.amplitude = 0.0;
        let peaks = [2e-6, 0.7e-6];
        let base = response::prepare(&g, &a, 100.0, 8).unwrap();
        let with = response::prepare(&g, &a, 100.0, 8)
            .unwrap()
            .with_transmission_error(&TransmissionError::uniform(&peaks));
        let sys = &with.system;
        let kin = epicycle_core::geometry::Kinematics::of(&g);
        for rpm in [700.0, 2300.0] {
            let f = kin.mesh_hz(rpm);
            let sol = sys.solve(f).unwrap();
            let plain = base.system.solve(f).unwrap();
            for l in 1..=peaks.len() {
                let w = std::f64::consts::TAU * f * l as f64;
                for (n, (_, bn)) in sys.meshes.iter().enumerate() {
                    let mut want = C64::new(0.0, 0.0);
                    for (i, &wi) in sys.omega.iter().enumerate() {
                        let d = C64::new(wi * wi - w * w, 2.0 * sys.zeta * wi * w);
                        let force: C64 = sys
                            .meshes
                            .iter()
                            .zip(&with.transmission_error)
                            .map(|((k0, bm), e)| e[l - 1] * (k0 * bm[i]))
                            .sum();
                        want += force * bn[i] / d;
                    }
                    let got = sol.deflection[n][l];
                    assert!(
                        (got - want).norm() < 1e-9 * want.norm(),
                        "{l}: {got} {want}"
                    );
                    assert!(
                        (sol.deflection[n][0].re - plain.deflection[n][0].re).abs()
                            < 1e-12 * plain.deflection[n][0].re.abs()
                    );
                }
            }
            // Each mesh's error is the profile error in its own phase: the second
            // harmonic turns twice as far as the first.
            for (e, m) in with.transmission_error.iter().zip(&with.schedule.meshes) {
                let turn = |z: C64, l: f64| {
                    (z.arg() + std::f64::consts::TAU * l * m.phase)
                        .rem_euclid(std::f64::consts::TAU)
                };
                assert!(turn(e[0], 1.0).min(std::f64::consts::TAU - turn(e[0], 1.0)) < 1e-12);
                assert!(turn(e[1], 2.0).min(std::f64::consts::TAU - turn(e[1], 2.0)) < 1e-12);
            }
        }
        // Linear in the error with the variation on, and the harmonics superpose.
        a.mesh_variation.amplitude = 0.2;
        let f = kin.mesh_hz(1500.0);
        let prepared = |te: &TransmissionError| {
            response::prepare(&g, &a, 100.0, 8)
                .unwrap()
                .with_transmission_error(te)
        };
        let d = |amp: &[f64]| {
            prepared(&TransmissionError::uniform(amp))
                .system
                .solve(f)
                .unwrap()
                .deflection
        };
        let (d0, d1, d2) = (d(&[]), d(&peaks[..1]), d(&[2.0 * peaks[0]]));
        let (second, both) = (d(&[0.0, peaks[1]]), d(&peaks));
        // Each kind of mesh with its own error: the sun-planet meshes' alone, the
        // ring-planet meshes' alone (another list), and both together.
        let (sun_te, ring_te) = (
            TransmissionError {
                sun_planet: peaks.to_vec(),
                ring_planet: Vec::new(),
                ..Default::default()
            },
            TransmissionError {
                sun_planet: Vec::new(),
                ring_planet: vec![1.3e-6, 0.0, 0.4e-6],
                ..Default::default()
            },
        );
        let kinds = TransmissionError {
            sun_planet: sun_te.sun_planet.clone(),
            ring_planet: ring_te.ring_planet.clone(),
            ..Default::default()
        };
        let solved = |te: &TransmissionError| prepared(te).system.solve(f).unwrap().deflection;
        let (sun_only, ring_only, each) = (solved(&sun_te), solved(&ring_te), solved(&kinds));
        // A kind of mesh without an error has none in the balance's forcing.
        let p = prepared(&sun_te);
        for (e, m) in p.transmission_error.iter().zip(&p.schedule.meshes) {
            let ring = matches!(m.component, Component::RingPlanetMesh(_));
            assert_eq!(e.iter().all(|z| z.norm() == 0.0), ring, "{:?}", m.component);
        }
        for m in 0..d0.len() {
            for k in 0..d0[m].len() {
                let one = d1[m][k] - d0[m][k];
                let two = d2[m][k] - d0[m][k];
                let scale = d0[m][0].norm();
                assert!((two - one * 2.0).norm() <= 1e-9 * scale, "{m} {k}");
                let sum = one + (second[m][k] - d0[m][k]);
                assert!(
                    (both[m][k] - d0[m][k] - sum).norm() <= 1e-9 * scale,
                    "{m} {k}"
                );
                // The kinds superpose too: each mesh's change is the sum of the changes
                // the two kinds' errors make alone.
                let kinds_sum = (sun_only[m][k] - d0[m][k]) + (ring_only[m][k] - d0[m][k]);
                assert!(
                    (each[m][k] - d0[m][k] - kinds_sum).norm() <= 1e-9 * scale,
                    "{m} {k}"
                );
            }
        }
        // And the ring-planet meshes' error changes the response (the test is not empty).
        let change = (0..d0.len())
            .flat_map(|m| (1..d0[m].len()).map(move |k| (m, k)))
            .map(|(m, k)| (ring_only[m][k] - d0[m][k]).norm())
            .fold(0.0, f64::max);
        assert!(change > 1e-3 * d0[0][0].norm(), "{change}");
    }
}

/// Contact with an unloaded transmission error: while the flanks stay in contact the
/// orbit is the linear balance with the error (its forcing), and where the error opens
/// them it is a periodic solution of a time integration that puts the error in the
/// contact law (`k s g(d - e)`) under the torque's load alone, an independent formulation.
#[test]
fn contact_with_a_transmission_error_is_the_linear_balance_until_the_flanks_open() {
    use epicycle_core::response::nonlinear::{Contact, NonlinearBalance, C64};
    let (g, a) = light_paper();
    let kin = epicycle_core::geometry::Kinematics::of(&g);
    let rpm = 1500.0;
    let f = kin.mesh_hz(rpm);
    let static_d = least_static_deflection(&g, &a, 8);
    assert!(static_d > 0.0);
    // A small error: no separation, the linear balance with the error.
    let small = 0.1 * static_d;
    let p = response::prepare(&g, &a, 100.0, 8)
        .unwrap()
        .with_transmission_error(&TransmissionError::uniform(&[small]));
    let (sys, _, sense) = response::contact_system_turned(&p).unwrap();
    let nl = NonlinearBalance::new(&sys, &p.schedule, Contact { backlash: None }, 512)
        .with_transmission_error(&p.transmission_error, &sense);
    let linear = sys.solve(f).unwrap();
    let (x, _) = nl.solve(f, &vec![0.0; sys.unknowns()]).unwrap();
    let orbit = nl.orbit(f, x.clone(), 0, false);
    assert_eq!(orbit.separated, 0.0);
    for (m, dm) in sys.deflections(&x).iter().enumerate() {
        for (k, v) in dm.iter().enumerate() {
            assert!(
                (v - linear.deflection[m][k]).norm() < 1e-9 * static_d,
                "mesh {m} harmonic {k}: {v} against {}",
                linear.deflection[m][k]
            );
        }
    }
    // An error of 1.5 times the static deflection opens the flanks every mesh cycle. Each
    // opening is a kink that rings every mode: with harmonics reaching 2.5 and 5 times the
    // highest natural frequency the difference falls about fivefold (measured: 6.9e-4 and
    // 1.3e-4; 4.3e-3 at 1.25 times, 3.5e-5 at 10 times).
    let top_hz = sys.omega.iter().copied().fold(0.0, f64::max) / std::f64::consts::TAU;
    let big = 1.5 * static_d;
    let mut diffs = Vec::new();
    for reach in [2.5, 5.0] {
        let h = ((reach * top_hz / f).ceil() as usize).min(100);
        let p = response::prepare(&g, &a, 100.0, h)
            .unwrap()
            .with_transmission_error(&TransmissionError::uniform(&[big]));
        let (sys, _, sense) = response::contact_system_turned(&p).unwrap();
        let nl = NonlinearBalance::new(&sys, &p.schedule, Contact { backlash: None }, 8 * h + 64)
            .with_transmission_error(&p.transmission_error, &sense);
        let x0 = sys.unknowns_of(&sys.solve(f).unwrap().deflection);
        let (x, _) = nl.solve(f, &x0).unwrap();
        let orbit = nl.orbit(f, x.clone(), 0, true);
        assert!(orbit.separated > 0.05, "{}", orbit.separated);
        assert!(orbit.min_deflection.iter().all(|d| *d < 0.0));
        assert!(orbit.stable() == Some(true));
        let (plain_h, _) =
            response::contact_system(&response::prepare(&g, &a, 100.0, h).unwrap()).unwrap();
        let te = p.transmission_error.clone();
        let error = |m: usize, tau: f64| {
            sense[m] * 2.0 * (te[m][0] * C64::from_polar(1.0, std::f64::consts::TAU * tau)).re
        };
        let diff = integrate_from_orbit(&nl, &p, &x, f, 0.05, 10, &plain_h.load, &error, None);
        println!(
            "transmission error {:.3} um (static deflection {:.3} um) at {rpm} rpm, {h} harmonics: out of contact {:.0} % of the period, spectral radius {:.4}, difference from the time integration {diff:.2e}",
            big * 1e6,
            static_d * 1e6,
            100.0 * orbit.separated,
            orbit.spectral_radius.unwrap()
        );
        diffs.push(diff);
    }
    assert!(diffs[1] < 5e-4, "{diffs:?}");
    assert!(diffs[1] < 0.35 * diffs[0], "{diffs:?}");
}

/// Parker's mesh-phasing rule (Parker 2000) persists in the nonlinear regime, as
/// Ambarisha & Parker (2007) report: with equally spaced planets meshing in their
/// sequential phases, mesh harmonic `l` drives only the modes of planet harmonic `m` with
/// `l Z_s -+ m` a multiple of `N` (rotational for `m = 0`, translational for `m = 1`,
/// planet modes otherwise). The rule follows from the gearbox's cyclic symmetry, which
/// contact loss keeps, so an orbit that separates for part of every mesh period must still
/// put every harmonic of the mesh frequency into the allowed family alone (energy fraction
/// elsewhere below 1e-20). Checked on two tooth-count sets that between them reach all
/// three families (Lin & Parker N = 3, Z_s = 40: l = 1, 2 translational, l = 3
/// rotational; N = 4 with Z_s = 42, Z_p = 48, Z_r = 138: odd l planet modes, even l
/// rotational), at the two deepest separations the linear response shows over 300 to
/// 6270 rpm (damping 0.005, cosine eps 0.4, an unloaded transmission error of 0.3 times
/// the static deflection in each mesh's own phase), with samples of the period a multiple
/// of N so that the sampled period keeps the symmetry (with 385 samples instead of 384
/// the rotational modes take 4.6e-9 of the first harmonic: the check sees it).
#[test]
fn the_mesh_phasing_rule_persists_when_the_flanks_separate() {
    use epicycle_core::modal::ModeClass;
    use epicycle_core::response::nonlinear::{Contact, NonlinearBalance, C64};
    use epicycle_core::stiffness::phasing::{mode_excitation, ModeFamily};
    let mut n4 = example("lin_parker_1999_n4");
    (n4.sun.teeth, n4.planet.teeth, n4.ring.teeth) = (42, 48, 138);
    for (name, mut g, samples) in [
        ("Lin & Parker N = 3", example("lin_parker_1999_n3"), 384),
        ("N = 4, Z_s = 42", n4, 512),
    ] {
        g.damping_ratio = 0.005;
        let mut a = AnalysisSettings::with_model(ModelKind::Planar);
        a.mesh_variation.waveform = Waveform::Cosine;
        a.mesh_variation.amplitude = 0.4;
        let h = 8;
        let static_d = least_static_deflection(&g, &a, h);
        let p = response::prepare(&g, &a, 100.0, h)
            .unwrap()
            .with_transmission_error(&TransmissionError::uniform(&[0.3 * static_d]));
        let (sys, _, sense) = response::contact_system_turned(&p).unwrap();
        let nl = NonlinearBalance::new(&sys, &p.schedule, Contact { backlash: None }, samples)
            .with_transmission_error(&p.transmission_error, &sense);
        let te = p.transmission_error.clone();
        let error = |m: usize, tau: f64| {
            sense[m] * 2.0 * (te[m][0] * C64::from_polar(1.0, std::f64::consts::TAU * tau)).re
        };
        // The elastic modes' classes, in the balance's order.
        let modes = epicycle_core::modal::analyse(&Model::new(&g, ModelKind::Planar)).unwrap();
        let class = elastic_classes(&g);
        let elastic: Vec<f64> = modes
            .modes
            .iter()
            .filter(|m| m.class != ModeClass::RigidBody)
            .map(|m| m.omega())
            .collect();
        assert_eq!(class.len(), sys.omega.len());
        for (a, b) in elastic.iter().zip(&sys.omega) {
            assert!((a - b).abs() <= 1e-9 * b, "{a} {b}");
        }
        let kin = epicycle_core::geometry::Kinematics::of(&g);
        // The speeds where the linear response would pull the teeth (its least deflection
        // over the period below zero), deepest first.
        let mut pulling: Vec<(f64, f64)> = (0..200)
            .map(|i| 300.0 + 30.0 * i as f64)
            .filter_map(|rpm| {
                let sol = sys.solve(kin.mesh_hz(rpm))?;
                let least = sol
                    .deflection
                    .iter()
                    .enumerate()
                    .map(|(m, d)| {
                        (0..256)
                            .map(|s| {
                                let tau = s as f64 / 256.0;
                                (Periodic::evaluate(d, tau) - error(m, tau)) / d[0].re
                            })
                            .fold(f64::INFINITY, f64::min)
                    })
                    .fold(f64::INFINITY, f64::min);
                (least < 0.0).then_some((rpm, least))
            })
            .collect();
        pulling.sort_by(|a, b| a.1.total_cmp(&b.1));
        println!("{name}: linear contact loss at {pulling:?}");
        let mut checked = 0;
        for &(rpm, _) in &pulling {
            let f = kin.mesh_hz(rpm);
            let x0 = sys.unknowns_of(&sys.solve(f).unwrap().deflection);
            // (Newton from the linear response; an orbit it does not reach is skipped.)
            let Some((x, _)) = nl.solve(f, &x0) else {
                continue;
            };
            let orbit = nl.orbit(f, x.clone(), 0, false);
            if orbit.separated < 0.05 {
                continue;
            }
            let y = nl.modal_harmonics(&x, f);
            for (l, yl) in y.iter().enumerate().skip(1) {
                let allowed = mode_excitation(&g, &a.mesh_variation.phasing, l)
                    .unwrap()
                    .families;
                let energy = |c: ModeClass| -> f64 {
                    yl.iter()
                        .zip(&class)
                        .filter(|(_, k)| **k == c)
                        .map(|(v, _)| v.norm_sqr())
                        .sum()
                };
                let total: f64 = yl.iter().map(|v| v.norm_sqr()).sum();
                let mut kept = 0.0;
                for (family, c) in [
                    (ModeFamily::Rotational, ModeClass::Rotational),
                    (ModeFamily::Translational, ModeClass::Translational),
                    (ModeFamily::Planet, ModeClass::Planet),
                ] {
                    let e = energy(c) / total;
                    if allowed.contains(&family) {
                        kept += e;
                    } else {
                        assert!(
                            e < 1e-20,
                            "{name} at {rpm} rpm, harmonic {l}: {family:?} modes carry {e:.2e} of it"
                        );
                    }
                }
                assert!(kept > 1.0 - 1e-12, "{name} {rpm} {l}: {kept}");
                if l <= 4 {
                    println!(
                        "{name} at {rpm} rpm (out of contact {:.0} % of the period): harmonic {l} in {allowed:?} modes alone",
                        100.0 * orbit.separated
                    );
                }
            }
            checked += 1;
            if checked == 2 {
                break;
            }
        }
        assert_eq!(checked, 2, "{name}: orbits with contact loss checked");
    }
}

/// The classes of the elastic modes of `g`'s planar model, in the balance's order.
fn elastic_classes(g: &Gearbox) -> Vec<epicycle_core::modal::ModeClass> {
    use epicycle_core::modal::ModeClass;
    epicycle_core::modal::analyse(&Model::new(g, ModelKind::Planar))
        .unwrap()
        .modes
        .iter()
        .filter(|m| m.class != ModeClass::RigidBody)
        .map(|m| m.class)
        .collect()
}

/// Parker's mesh phasing rule for the unloaded transmission error: with equally spaced
/// planets, every mesh's error in its own phase, and each kind of mesh its own peaks
/// (the sun-planet and ring-planet lists differ, harmonics 1 to 4), the response at mesh
/// harmonic `l` lies in the one mode family the rule allows (rotational when `l Z_s / N`
/// is whole, translational when `(l Z_s +- 1) / N` is, planet modes otherwise), on three
/// gear sets whose harmonics reach all three families. Without stiffness variation the
/// error is the only excitation at the mesh harmonics, so this checks the error's phasing
/// of each kind of mesh alone; both kinds obey the same rule since `Z_r = -Z_s` modulo `N`
/// for equally spaced planets.
#[test]
fn the_transmission_error_of_each_kind_of_mesh_obeys_the_phasing_rule() {
    use epicycle_core::modal::ModeClass;
    use epicycle_core::stiffness::phasing::{mode_excitation, ModeFamily};
    let mut n4 = example("lin_parker_1999_n4");
    (n4.sun.teeth, n4.planet.teeth, n4.ring.teeth) = (42, 48, 138);
    let mut n5 = example("lin_parker_1999_n5");
    (n5.sun.teeth, n5.planet.teeth, n5.ring.teeth) = (41, 49, 139);
    let te = TransmissionError {
        sun_planet: vec![1e-6, 0.5e-6, 0.3e-6, 0.2e-6],
        ring_planet: vec![0.7e-6, 0.1e-6, 0.4e-6, 0.25e-6],
        ..Default::default()
    };
    let mut seen = std::collections::BTreeSet::new();
    for (name, g) in [
        ("Lin & Parker N = 3", example("lin_parker_1999_n3")),
        ("N = 4, Z_s = 42", n4),
        ("N = 5, Z_s = 41", n5),
    ] {
        let mut a = AnalysisSettings::with_model(ModelKind::Planar);
        a.mesh_variation.amplitude = 0.0;
        let p = response::prepare(&g, &a, 100.0, 6)
            .unwrap()
            .with_transmission_error(&te);
        let class = elastic_classes(&g);
        assert_eq!(class.len(), p.system.omega.len());
        let kin = epicycle_core::geometry::Kinematics::of(&g);
        for rpm in [800.0, 2600.0] {
            let sol = p.system.solve(kin.mesh_hz(rpm)).unwrap();
            for l in 1..=te.highest_harmonic() {
                let yl = &sol.modal[l];
                let allowed = mode_excitation(&g, &a.mesh_variation.phasing, l)
                    .unwrap()
                    .families;
                let total: f64 = yl.iter().map(|v| v.norm_sqr()).sum();
                assert!(total > 0.0, "{name} {rpm} {l}: no response");
                let mut kept = 0.0;
                for (family, c) in [
                    (ModeFamily::Rotational, ModeClass::Rotational),
                    (ModeFamily::Translational, ModeClass::Translational),
                    (ModeFamily::Planet, ModeClass::Planet),
                ] {
                    let e: f64 = yl
                        .iter()
                        .zip(&class)
                        .filter(|(_, k)| **k == c)
                        .map(|(v, _)| v.norm_sqr())
                        .sum::<f64>()
                        / total;
                    if allowed.contains(&family) {
                        kept += e;
                        seen.insert(format!("{family:?}"));
                    } else {
                        assert!(
                            e < 1e-20,
                            "{name} at {rpm} rpm, harmonic {l}: {family:?} modes carry {e:.2e} of it"
                        );
                    }
                }
                assert!(kept > 1.0 - 1e-12, "{name} {rpm} {l}: {kept}");
                if rpm == 800.0 {
                    println!("{name}, harmonic {l}: in {allowed:?} modes alone");
                }
            }
        }
    }
    // The three sets together reach every family, so the rule was tested on each.
    assert_eq!(seen.len(), 3, "{seen:?}");
    // One planet with its own error breaks the planets' cyclic symmetry, and with it the
    // rule: its first harmonic reaches the families the rule shuts out. Its own peaks go
    // to its two meshes alone.
    let g = example("lin_parker_1999_n3");
    let mut a = AnalysisSettings::with_model(ModelKind::Planar);
    a.mesh_variation.amplitude = 0.0;
    let mut odd = te.clone();
    odd.planets = vec![PlanetTransmissionError {
        planet: 2,
        sun_planet: Some(vec![3e-6]),
        ring_planet: None,
    }];
    let p = response::prepare(&g, &a, 100.0, 6)
        .unwrap()
        .with_transmission_error(&odd);
    for (e, m) in p.transmission_error.iter().zip(&p.schedule.meshes) {
        let want = match m.component {
            Component::SunPlanetMesh(1) => 3e-6,
            Component::SunPlanetMesh(_) => te.sun_planet[0],
            _ => te.ring_planet[0],
        };
        assert!(
            (2.0 * e[0].norm() - want).abs() < 1e-18,
            "{:?}",
            m.component
        );
    }
    let class = elastic_classes(&g);
    let kin = epicycle_core::geometry::Kinematics::of(&g);
    let y1 = &p.system.solve(kin.mesh_hz(800.0)).unwrap().modal[1];
    let total: f64 = y1.iter().map(|v| v.norm_sqr()).sum();
    let outside: f64 = y1
        .iter()
        .zip(&class)
        .filter(|(_, k)| **k != ModeClass::Translational)
        .map(|(v, _)| v.norm_sqr())
        .sum();
    println!(
        "Lin & Parker N = 3 with planet 2's own error: {:.2e} of the first harmonic outside the translational modes",
        outside / total
    );
    assert!(outside > 1e-3 * total, "{outside} {total}");
}

/// The paper's gearbox under a light load near its softening resonance (damping 0.02, a
/// cosine variation of 20 %): where the contact tests' teeth separate.
fn light_paper() -> (Gearbox, AnalysisSettings) {
    let mut g = example("paper");
    g.damping_ratio = 0.02;
    let mut a = AnalysisSettings::with_model(ModelKind::Paper);
    a.mesh_variation.waveform = Waveform::Cosine;
    a.mesh_variation.amplitude = 0.2;
    (g, a)
}

/// The branch of `nl` from 180 to 260 rpm (no Floquet) and its two folds' mesh
/// frequencies, ascending, Hz.
fn paper_branch(
    nl: &epicycle_core::response::nonlinear::NonlinearBalance,
    kin: &epicycle_core::geometry::Kinematics,
) -> (epicycle_core::response::nonlinear::Branch, f64, f64) {
    let branch = nl
        .continuation(&epicycle_core::response::nonlinear::ContinuationOptions {
            from_hz: kin.mesh_hz(180.0),
            to_hz: kin.mesh_hz(260.0),
            floquet_every: 0,
            ..Default::default()
        })
        .unwrap();
    assert_eq!(branch.folds.len(), 2, "{:?}", branch.folds);
    let (a, b) = (
        branch.orbits[branch.folds[0]].mesh_hz,
        branch.orbits[branch.folds[1]].mesh_hz,
    );
    (branch, a.min(b), a.max(b))
}

/// A settled run against an orbit ([`run_against_orbit`]).
#[derive(Debug, Clone, Copy)]
struct AgainstOrbit {
    /// The largest difference of the mesh deflections, relative to the orbit's largest
    /// dynamic deflection.
    difference: f64,
    /// The largest fraction of the compared samples any mesh spent between its flanks.
    apart: f64,
    /// Losses of contact and back-flank contacts the run reported.
    losses: usize,
    back: usize,
    /// With a planet-bearing clearance: the largest fraction of the compared samples any
    /// planet spent off its pin.
    free: f64,
}

/// The settled run of [`simulate::simulate`] with contact law `law` (and the planet-bearing
/// `clearance`, m, if any) at the orbit `x` of a balance of `p` (with the planet bearings
/// added when there is a clearance; mesh frequency `mesh_hz`) against it, per step count
/// of `steps`, over 20 mesh periods.
#[allow(clippy::too_many_arguments)]
fn run_against_orbit(
    g: &Gearbox,
    a: &AnalysisSettings,
    p: &response::Prepared,
    law: Option<epicycle_core::response::nonlinear::Contact>,
    clearance: Option<f64>,
    torque: f64,
    x: &[f64],
    mesh_hz: f64,
    steps: &[usize],
) -> Vec<AgainstOrbit> {
    let (mut sys, _, sense) = response::contact_system_turned(p).unwrap();
    if clearance.is_some() {
        response::add_planet_bearings(&mut sys, p);
    }
    let d = sys.deflections(x);
    let kin = epicycle_core::geometry::Kinematics::of(g);
    let model = Model::new(g, a.model);
    let q = f64::from(sys.period);
    let slowest = sys.omega.iter().copied().fold(f64::INFINITY, f64::min);
    let settle = 28.0 / (g.damping_ratio * slowest);
    let rate = 100_000.0;
    steps
        .iter()
        .map(|&steps| {
            let mut s = SimulationSettings::new(kin.sun_rpm(mesh_hz));
            s.sample_rate = rate;
            s.steps_per_sample = steps;
            s.duration = settle + 20.0 / mesh_hz;
            s.input_torque = torque;
            s.keep_coordinates = true;
            s.contact = law;
            s.bearing_clearance = clearance;
            let sim = simulate::simulate(g, a, &s, &|_| {}).unwrap();
            let coords = sim.coordinates.as_ref().unwrap();
            let first = (settle * rate) as usize;
            let (mut worst, mut scale, mut most) = (0.0f64, 0.0f64, 0usize);
            for (m, comp) in p.mesh_components.iter().enumerate() {
                let term = model.terms.iter().find(|t| t.component == *comp).unwrap();
                let form = model.numeric_form(term);
                let mut apart = 0;
                for (i, &t) in sim.time_s.iter().enumerate().skip(first) {
                    let balanced = Periodic::evaluate(&d[m], (mesh_hz * t / q).rem_euclid(1.0));
                    let integrated: f64 =
                        sense[m] * form.iter().map(|&(j, f)| f * coords[j][i]).sum::<f64>();
                    worst = worst.max((integrated - balanced).abs());
                    scale = scale.max((balanced - d[m][0].re).abs());
                    // (Apart: between the flanks, not on the back ones.)
                    let back = law.is_some_and(|l| l.backlash.is_some_and(|b| integrated < -b));
                    apart += usize::from(integrated < 0.0 && !back);
                }
                most = most.max(apart);
            }
            let window = (sim.time_s.len() - first) as f64;
            // Each planet's bearing deflection from its two springs' forms.
            let mut free = 0.0f64;
            if let Some(c) = clearance {
                for i in 0..g.planet_count() {
                    let forms: Vec<Vec<(usize, f64)>> = model
                        .bearing_springs()
                        .into_iter()
                        .find(|(c, _)| *c == Component::PlanetBearing(i))
                        .map(|(_, springs)| springs.into_iter().map(|(_, f)| f).collect())
                        .unwrap_or_default();
                    assert_eq!(forms.len(), 2);
                    let along = |f: &[(usize, f64)], k: usize| {
                        f.iter().map(|&(j, w)| w * coords[j][k]).sum::<f64>()
                    };
                    let off = (first..sim.time_s.len())
                        .filter(|&k| along(&forms[0], k).hypot(along(&forms[1], k)) <= c)
                        .count();
                    free = free.max(off as f64 / window);
                }
            }
            AgainstOrbit {
                difference: worst / scale,
                apart: most as f64 / window,
                losses: sim.separation.iter().map(|s| s.losses).sum(),
                back: sim.separation.iter().map(|s| s.back_contacts).sum(),
                free,
            }
        })
        .collect()
}

/// The simulation with contact loss (`SimulationSettings::contact`: Newmark steps of the
/// physical equations, each flank crossing located within its step by the interpolated
/// deflection) against the nonlinear balance, an independent method. At a speed where the
/// branch has one orbit and it loses contact (beyond the folds' interval, so that the run
/// from the static deflection can only settle there), the settled mesh deflections must be
/// the orbit's, the difference shrinking with the step until the balance's own truncation
/// (about 3e-5 with harmonics to 1.6 times the highest natural frequency) is what is left,
/// and the time each mesh is apart must be the orbit's. The same with a backlash small
/// enough for the back flanks to be struck.
#[test]
fn the_simulation_with_contact_loss_settles_on_the_balanced_orbit() {
    use epicycle_core::response::nonlinear::{Contact, NonlinearBalance};
    let (g, a) = light_paper();
    let kin = epicycle_core::geometry::Kinematics::of(&g);
    let open = Contact { backlash: None };
    let p16 = response::prepare(&g, &a, 100.0, 16).unwrap();
    let (sys16, _) = response::contact_system(&p16).unwrap();
    let nl16 = NonlinearBalance::new(&sys16, &p16.schedule, open, 512);
    let (branch, lo, hi) = paper_branch(&nl16, &kin);
    // The stable orbit that loses contact furthest beyond the folds' interval.
    let o = branch
        .orbits
        .iter()
        .filter(|o| o.separated > 0.05 && (o.mesh_hz < lo || o.mesh_hz > hi))
        .filter(|o| nl16.spectral_radius(&o.x, o.mesh_hz) < 1.0)
        .max_by(|x, y| {
            let beyond = |o: &&epicycle_core::response::nonlinear::Orbit| {
                (o.mesh_hz - hi).max(lo - o.mesh_hz)
            };
            beyond(x).total_cmp(&beyond(y))
        })
        .expect("a stable orbit with contact loss beyond the folds");
    println!(
        "folds at {:.2} and {:.2} rpm; the orbit at {:.2} rpm, out of contact {:.1} % of the period",
        kin.sun_rpm(lo),
        kin.sun_rpm(hi),
        kin.sun_rpm(o.mesh_hz),
        100.0 * o.separated
    );
    assert!(o.mesh_hz > hi + 0.05 * (hi - lo) || o.mesh_hz < lo - 0.05 * (hi - lo));
    // The orbit with harmonics reaching 1.6 times the highest natural frequency.
    let top_hz = sys16.omega.iter().copied().fold(0.0, f64::max) / std::f64::consts::TAU;
    let h = ((1.6 * top_hz / o.mesh_hz).ceil() as usize).min(100);
    let ph = response::prepare(&g, &a, 100.0, h).unwrap();
    let (sysh, _) = response::contact_system(&ph).unwrap();
    // The furthest the flanks part on the orbit: a backlash of half that is struck.
    let apart = -o
        .min_deflection
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    assert!(apart > 0.0);
    for law in [
        open,
        Contact {
            backlash: Some(0.5 * apart),
        },
    ] {
        let nlh = NonlinearBalance::new(&sysh, &ph.schedule, law, 8 * h + 64);
        let (xh, _) = nlh
            .solve(o.mesh_hz, &sysh.unknowns_of(&sys16.deflections(&o.x)))
            .unwrap();
        assert!(nlh.spectral_radius(&xh, o.mesh_hz) < 1.0, "a stable orbit");
        let orbit = nlh.orbit(o.mesh_hz, xh.clone(), 0, false);
        let runs = run_against_orbit(
            &g,
            &a,
            &ph,
            Some(law),
            None,
            100.0,
            &xh,
            o.mesh_hz,
            &[1, 2, 4],
        );
        for (steps, r) in [1, 2, 4].iter().zip(&runs) {
            println!(
                "{law:?}, {h} harmonics, {steps} steps per sample: difference {:.2e} of the dynamic deflection; apart {:.1} % (the orbit {:.1} %), {} losses of contact, {} back-flank contacts",
                r.difference,
                100.0 * r.apart,
                100.0 * orbit.separated,
                r.losses,
                r.back
            );
            assert!(
                (r.apart - orbit.separated).abs() < 0.01,
                "{} {}",
                r.apart,
                orbit.separated
            );
            assert!(r.losses > 0, "the run reports its losses of contact");
            assert_eq!(r.back > 0, law.backlash.is_some(), "back-flank contacts");
        }
        let e: Vec<f64> = runs.iter().map(|r| r.difference).collect();
        assert!(e[2] < 1e-4, "{e:?}");
        assert!(e[0] > 1.5 * e[2], "the step's error shrinks: {e:?}");
    }
}

/// Run-up and run-down with contact loss (a 30 s sweep through the softening resonance of
/// the paper's gearbox): the time integration against the nonlinear balance's branch and
/// its Floquet stability. Rising, the motion stays on the branch without separation until
/// that branch ends at its upper fold, and the teeth start to part there (within 1 %).
/// Falling, they keep parting below that fold: the hysteresis. The falling sweep does not
/// reach the lower fold: the branch with separation is unstable by Floquet over a band
/// below the upper fold (measured: 189 to 235 rpm), where the motion is not that orbit,
/// and the sweep leaves the separation inside the folds' interval (measured: 187 rpm,
/// folds at 164 and 211.5 rpm).
#[test]
fn a_slow_sweep_shows_the_hysteresis_of_the_balance() {
    use epicycle_core::response::nonlinear::{Contact, NonlinearBalance};
    use epicycle_core::simulate::SpeedProfile;
    let (g, a) = light_paper();
    let kin = epicycle_core::geometry::Kinematics::of(&g);
    let law = Contact { backlash: None };
    let p16 = response::prepare(&g, &a, 100.0, 16).unwrap();
    let (sys16, _, sense) = response::contact_system_turned(&p16).unwrap();
    let nl16 = NonlinearBalance::new(&sys16, &p16.schedule, law, 512);
    let (branch, lo, hi) = paper_branch(&nl16, &kin);
    let (lower, upper) = (kin.sun_rpm(lo), kin.sun_rpm(hi));
    let model = Model::new(&g, ModelKind::Paper);
    let term = model
        .terms
        .iter()
        .find(|t| t.component == p16.mesh_components[0])
        .unwrap();
    let form = model.numeric_form(term);
    // The speed at each sample at which the first mesh is apart (its turned deflection
    // below zero), over a sweep from `from` to `to` rpm.
    let sweep = |from: f64, to: f64| -> Vec<f64> {
        let mut s = SimulationSettings::new(from);
        s.speed = SpeedProfile::RunUp {
            from_rpm: from,
            to_rpm: to,
        };
        s.duration = 30.0;
        s.sample_rate = 20_000.0;
        s.input_torque = 100.0;
        s.keep_coordinates = true;
        s.contact = Some(law);
        let sim = simulate::simulate(&g, &a, &s, &|_| {}).unwrap();
        let c = sim.coordinates.as_ref().unwrap();
        (0..sim.time_s.len())
            .filter(|&i| sense[0] * form.iter().map(|&(j, f)| f * c[j][i]).sum::<f64>() < 0.0)
            .map(|i| sim.sun_rpm[i])
            .collect()
    };
    let (lo, hi) = (0.7 * lower, 1.2 * upper);
    let up = sweep(lo, hi);
    let down = sweep(hi, lo);
    let onset = up.iter().copied().fold(f64::INFINITY, f64::min);
    let end = down.iter().copied().fold(f64::INFINITY, f64::min);
    // The branch's orbits with separation between the falling sweep's end and the upper
    // fold that Floquet finds unstable.
    let unstable: Vec<f64> = branch
        .orbits
        .iter()
        .step_by(5)
        .filter(|o| o.separated > 0.0)
        .filter(|o| (end..upper).contains(&kin.sun_rpm(o.mesh_hz)))
        .filter(|o| nl16.spectral_radius(&o.x, o.mesh_hz) > 1.0)
        .map(|o| kin.sun_rpm(o.mesh_hz))
        .collect();
    println!(
        "folds of the balance at {lower:.1} and {upper:.1} rpm; rising, the teeth first part at {onset:.1} rpm; falling, last at {end:.1} rpm; {} unstable orbits with separation between",
        unstable.len()
    );
    assert!(onset >= upper && onset < 1.01 * upper, "{onset} {upper}");
    assert!(
        end > lower && end < upper - 0.25 * (upper - lower),
        "hysteresis inside the folds: {end} in ({lower}, {upper})"
    );
    assert!(!unstable.is_empty());
}

/// Where no mesh separates, the simulation with the contact law is the linear one (it
/// takes every step without the one-step maps the linear run reuses, so they agree to
/// rounding: 1e-10 of the largest mesh force, measured 3e-13 to 9e-12), and it reports no
/// loss of contact; on two gear sets, healthy and with a
/// damaged tooth, at a constant speed and a run-up.
#[test]
fn without_separation_the_contact_simulation_is_the_linear_one() {
    use epicycle_core::response::nonlinear::Contact;
    use epicycle_core::simulate::SpeedProfile;
    use epicycle_core::stiffness::{Damage, DamagedGear};
    for (name, kind) in [
        ("paper", ModelKind::Paper),
        ("lin_parker_1999_n4", ModelKind::Planar),
    ] {
        let g = example(name);
        for damaged in [false, true] {
            let mut a = AnalysisSettings::with_model(kind);
            if damaged {
                a.mesh_variation.damage = Some(Damage {
                    gear: DamagedGear::Sun,
                    depth: 0.3,
                    extent: 1.0,
                    ring_mesh: None,
                    steps: None,
                });
            }
            for speed in [
                SpeedProfile::Constant { sun_rpm: 1500.0 },
                SpeedProfile::RunUp {
                    from_rpm: 1000.0,
                    to_rpm: 2000.0,
                },
            ] {
                let mut s = SimulationSettings::new(1500.0);
                s.speed = speed;
                s.duration = 0.05;
                s.input_torque = 500.0;
                let linear = simulate::simulate(&g, &a, &s, &|_| {}).unwrap();
                s.contact = Some(Contact {
                    backlash: Some(1e-4),
                });
                let contact = simulate::simulate(&g, &a, &s, &|_| {}).unwrap();
                assert!(contact
                    .separation
                    .iter()
                    .all(|m| m.losses == 0 && m.back_contacts == 0 && m.separated_s == 0.0));
                assert!(linear.separation.is_empty());
                // (The mesh forces themselves: the signal is their small dynamic part, in
                // which the rounding of the static force is a thousand times larger.)
                let (mut worst, mut scale) = (0.0f64, 0.0f64);
                for (x, y) in linear.ring_mesh_force.iter().zip(&contact.ring_mesh_force) {
                    for (u, v) in x.iter().zip(y) {
                        worst = worst.max((u - v).abs());
                        scale = scale.max(u.abs());
                    }
                }
                println!(
                    "{name}, damaged {damaged}, {speed:?}: largest difference {:.1e} of the largest mesh force",
                    worst / scale
                );
                assert!(
                    worst <= 1e-10 * scale,
                    "{name} {damaged}: {worst} of {scale}"
                );
            }
        }
    }
}

/// The simulation with an unloaded transmission error (`SimulationSettings::
/// transmission_error`, its force `k0 s(t) e(t)` at every Newmark step) against the
/// balance with the same error ([`response::Prepared::with_transmission_error`]): peaks at
/// the mesh frequency and its second harmonic, a smooth stiffness variation (so the
/// balance converges fast and what is left is the integrator's error), on two gear sets
/// and two speeds each; the difference must be small and shrink with the step (second
/// order: about fourfold per halving).
#[test]
fn the_simulated_transmission_error_is_the_balanced_one() {
    // Each kind of mesh with its own error (the sun-planet meshes two harmonics, the
    // ring-planet meshes another first harmonic), and planet 2's ring-planet mesh its own.
    let peaks = TransmissionError {
        sun_planet: vec![2e-6, 0.5e-6],
        ring_planet: vec![1e-6],
        planets: vec![PlanetTransmissionError {
            planet: 2,
            sun_planet: None,
            ring_planet: Some(vec![1.5e-6, 0.3e-6]),
        }],
    };
    for (name, kind, speeds) in [
        ("lin_parker_1999_n3", ModelKind::Planar, [700.0, 2300.0]),
        ("paper", ModelKind::Paper, [900.0, 4000.0]),
    ] {
        let mut g = example(name);
        g.damping_ratio = 0.05;
        let mut a = AnalysisSettings::with_model(kind);
        a.mesh_variation.waveform = Waveform::Cosine;
        a.mesh_variation.amplitude = 0.2;
        let p = response::prepare(&g, &a, 100.0, 16)
            .unwrap()
            .with_transmission_error(&peaks);
        let plain = response::prepare(&g, &a, 100.0, 16).unwrap();
        let kin = epicycle_core::geometry::Kinematics::of(&g);
        let model = Model::new(&g, kind);
        let slowest = p.system.omega.iter().copied().fold(f64::INFINITY, f64::min);
        let settle = 28.0 / (g.damping_ratio * slowest);
        for rpm in speeds {
            let mesh_hz = kin.mesh_hz(rpm);
            let sol = p.system.solve(mesh_hz).unwrap();
            let without = plain.system.solve(mesh_hz).unwrap();
            let mut errors = Vec::new();
            let (mut effect, mut dynamic) = (0.0f64, 0.0f64);
            for steps in [1, 2] {
                let mut s = SimulationSettings::new(rpm);
                s.sample_rate = 100_000.0;
                s.steps_per_sample = steps;
                s.duration = settle + 3.0 / mesh_hz;
                s.input_torque = 100.0;
                s.keep_coordinates = true;
                s.transmission_error = peaks.clone();
                let sim = simulate::simulate(&g, &a, &s, &|_| {}).unwrap();
                let coords = sim.coordinates.as_ref().unwrap();
                let first = (settle * s.sample_rate) as usize;
                let (mut worst, mut scale) = (0.0f64, 0.0f64);
                for (m, comp) in p.mesh_components.iter().enumerate() {
                    let term = model.terms.iter().find(|t| t.component == *comp).unwrap();
                    let form = model.numeric_form(term);
                    for (i, &t) in sim.time_s.iter().enumerate().skip(first) {
                        let x = (mesh_hz * t).rem_euclid(1.0);
                        let hb = Periodic::evaluate(&sol.deflection[m], x);
                        let integrated: f64 = form.iter().map(|&(j, f)| f * coords[j][i]).sum();
                        worst = worst.max((integrated - hb).abs());
                        scale = scale.max((hb - sol.deflection[m][0].re).abs());
                        let no_error = Periodic::evaluate(&without.deflection[m], x);
                        effect = effect.max((hb - no_error).abs());
                    }
                }
                errors.push(worst / scale);
                dynamic = scale;
            }
            println!(
                "{name} at {rpm} rpm: the error changes the dynamic deflection by up to {:.0} %; difference from the balance {:.2e} (1 step per sample), {:.2e} (2)",
                100.0 * effect / dynamic,
                errors[0],
                errors[1]
            );
            // (The error matters: without it the balance's deflection is another one.)
            assert!(effect > 0.1 * dynamic, "{effect} {dynamic}");
            assert!(errors[1] < 1e-3, "{errors:?}");
            assert!(errors[1] < 0.4 * errors[0], "second order: {errors:?}");
        }
    }
}

/// Planet-bearing clearance in the time integration (`SimulationSettings::bearing_clearance`:
/// Newmark steps of the physical equations with the clearance's force iterated to each
/// step's end, started from the static deflection with the planets pressed on their pins)
/// against the nonlinear balance with the same round clearance, an independent method, on
/// the paper's gearbox at 50 N m with 20 um. Where the branch has one stable orbit, the
/// settled mesh deflections must be the orbit's:
/// - with the meshes in contact (a smooth orbit), to the integrator's own error, which
///   falls by about four times when the step is halved (second order);
/// - where the teeth separate (the branch beyond its upper fold), against the orbit with
///   harmonics to 1.6 times the highest natural frequency, with the time apart the
///   orbit's.
#[test]
fn the_simulation_with_bearing_clearance_settles_on_the_balanced_orbit() {
    use epicycle_core::response::nonlinear::{Contact, ContinuationOptions, NonlinearBalance};
    let (g, a) = light_paper();
    let kin = epicycle_core::geometry::Kinematics::of(&g);
    let (clearance, torque, h) = (20e-6, 50.0, 16);
    let open = Contact { backlash: None };
    let (p, sys, pairs) = with_planet_bearings(&g, &a, torque, h);
    let nl = NonlinearBalance::new(&sys, &p.schedule, open, 8 * h + 64)
        .with_bearing_clearance(clearance, pairs.clone());
    let branch = nl
        .continuation(&ContinuationOptions {
            from_hz: kin.mesh_hz(120.0),
            to_hz: kin.mesh_hz(260.0),
            floquet_every: 0,
            ..Default::default()
        })
        .unwrap();
    assert_eq!(branch.folds.len(), 2, "{:?}", branch.folds);
    let folds: Vec<f64> = branch
        .folds
        .iter()
        .map(|&i| branch.orbits[i].mesh_hz)
        .collect();
    let (lo, hi) = (folds[0].min(folds[1]), folds[0].max(folds[1]));
    println!(
        "folds at {:.2} and {:.2} rpm",
        kin.sun_rpm(lo),
        kin.sun_rpm(hi)
    );
    let unique = |o: &&epicycle_core::response::nonlinear::Orbit| {
        (o.mesh_hz < lo - 0.05 * (hi - lo) || o.mesh_hz > hi + 0.05 * (hi - lo))
            && nl.spectral_radius(&o.x, o.mesh_hz) < 1.0
    };
    // Smooth orbits at three speeds.
    for rpm in [125.0, 150.0, 250.0] {
        let o = branch
            .orbits
            .iter()
            .filter(unique)
            .filter(|o| o.separated == 0.0 && o.bearing_free == 0.0)
            .min_by(|x, y| {
                let off = |o: &epicycle_core::response::nonlinear::Orbit| {
                    (kin.sun_rpm(o.mesh_hz) - rpm).abs()
                };
                off(x).total_cmp(&off(y))
            })
            .expect("a smooth stable orbit");
        let runs = run_against_orbit(
            &g,
            &a,
            &p,
            Some(open),
            Some(clearance),
            torque,
            &o.x,
            o.mesh_hz,
            &[1, 2],
        );
        println!(
            "smooth orbit at {:.2} rpm: difference {:.2e} (1 step a sample), {:.2e} (2)",
            kin.sun_rpm(o.mesh_hz),
            runs[0].difference,
            runs[1].difference
        );
        for r in &runs {
            assert_eq!(r.apart, 0.0);
            assert_eq!(r.free, 0.0);
            assert_eq!(r.losses, 0);
        }
        // (Measured 4.8e-7 to 3.1e-6: the faster the mesh, the fewer steps a period.)
        assert!(runs[1].difference < 1e-5, "{runs:?}");
        let ratio = runs[0].difference / runs[1].difference;
        assert!((3.0..5.0).contains(&ratio), "second order: {ratio}");
    }
    // The stable orbit that loses contact furthest beyond the folds.
    let o = branch
        .orbits
        .iter()
        .filter(unique)
        .filter(|o| o.separated > 0.05)
        .max_by(|x, y| x.mesh_hz.total_cmp(&y.mesh_hz))
        .expect("a stable orbit with contact loss beyond the folds");
    let top_hz = sys.omega.iter().copied().fold(0.0, f64::max) / std::f64::consts::TAU;
    let hh = ((1.6 * top_hz / o.mesh_hz).ceil() as usize).min(100);
    let (ph, sysh, pairs_h) = with_planet_bearings(&g, &a, torque, hh);
    let nlh = NonlinearBalance::new(&sysh, &ph.schedule, open, 8 * hh + 64)
        .with_bearing_clearance(clearance, pairs_h);
    let (xh, _) = nlh
        .solve(o.mesh_hz, &sysh.unknowns_of(&sys.deflections(&o.x)))
        .unwrap();
    let orbit = nlh.orbit(o.mesh_hz, xh.clone(), 0, false);
    let runs = run_against_orbit(
        &g,
        &a,
        &ph,
        Some(open),
        Some(clearance),
        torque,
        &xh,
        o.mesh_hz,
        &[1, 2, 4],
    );
    for (steps, r) in [1, 2, 4].iter().zip(&runs) {
        println!(
            "orbit at {:.2} rpm, {hh} harmonics, {steps} steps a sample: difference {:.2e}; apart {:.1} % (the orbit {:.1} %), off the pins {:.1} % (the orbit {:.1} %)",
            kin.sun_rpm(o.mesh_hz),
            r.difference,
            100.0 * r.apart,
            100.0 * orbit.separated,
            100.0 * r.free,
            100.0 * orbit.bearing_free
        );
        assert!((r.apart - orbit.separated).abs() < 0.01, "{r:?}");
        assert!((r.free - orbit.bearing_free).abs() < 0.01, "{r:?}");
        assert!(r.losses > 0);
    }
    let e: Vec<f64> = runs.iter().map(|r| r.difference).collect();
    assert!(e[2] < 1e-4, "{e:?}");
    assert!(e[0] > 1.5 * e[2], "the step's error shrinks: {e:?}");
}

/// A branch that turns back and leaves the speed range through its start stops there and
/// says so (`Branch::left_range`), instead of going on to zero and negative frequencies: on
/// the paper's gearbox as shipped (100 N m, 12 harmonics) with 20 um of planet-bearing
/// clearance, the branch from 100 rpm over 100 to 6000 rpm turns back at 108 rpm and heads
/// for zero speed (a long step, a hundredth of the range, lands it on the branch below the
/// start; over 100 to 1000 rpm it passes 108 rpm). Every orbit kept lies at a positive
/// frequency and no further below the start than the range is long; from 200 rpm the
/// branch reaches the range's end. The user's call (`response::contact_response`) traces
/// such a branch again with steps ten times shorter: over 100 to 6000 rpm it then passes
/// 108 rpm without a fold and reaches the range's end.
#[test]
fn a_branch_that_leaves_the_range_through_its_start_stops_there() {
    use epicycle_core::response::nonlinear::{Contact, ContinuationOptions, NonlinearBalance};
    let g = example("paper");
    let a = AnalysisSettings::with_model(ModelKind::Paper);
    let kin = epicycle_core::geometry::Kinematics::of(&g);
    let (p, sys, pairs) = with_planet_bearings(&g, &a, 100.0, 12);
    let nl = NonlinearBalance::new(&sys, &p.schedule, Contact { backlash: None }, 512)
        .with_bearing_clearance(20e-6, pairs);
    for (from_rpm, leaves) in [(100.0, true), (200.0, false)] {
        let (from, to) = (kin.mesh_hz(from_rpm), kin.mesh_hz(6035.0));
        let branch = nl
            .continuation(&ContinuationOptions {
                from_hz: from,
                to_hz: to,
                floquet_every: 0,
                ..Default::default()
            })
            .unwrap();
        let last = branch.orbits.last().unwrap().mesh_hz;
        println!(
            "from {from_rpm} rpm: {} orbits, the last at {:.1} rpm; left the range: {:?}",
            branch.orbits.len(),
            kin.sun_rpm(last),
            branch.left_range.map(|f| kin.sun_rpm(f))
        );
        assert!(branch
            .orbits
            .iter()
            .all(|o| o.mesh_hz > 0.0 && o.mesh_hz >= from - (to - from)));
        assert_eq!(branch.left_range.is_some(), leaves);
        if leaves {
            assert_eq!(branch.left_range, Some(last));
            assert!(last < from);
        } else {
            assert!(last >= to);
        }
    }
    let o = epicycle_core::response::ResponseOptions {
        stability: false,
        ..epicycle_core::response::ResponseOptions::new(vec![100.0, 6000.0])
    };
    let c = epicycle_core::response::ContactOptions {
        bearing_clearance: Some(20e-6),
        floquet_every: 0,
        ..Default::default()
    };
    let r = epicycle_core::response::contact_response(&g, &a, &o, &c).unwrap();
    let top = r.sun_rpm.iter().copied().fold(0.0, f64::max);
    let bottom = r.sun_rpm.iter().copied().fold(f64::INFINITY, f64::min);
    println!(
        "the user's call: {} orbits from {bottom:.1} to {top:.1} rpm, folds {:?}",
        r.sun_rpm.len(),
        r.folds.iter().map(|f| f.sun_rpm).collect::<Vec<_>>()
    );
    assert_eq!(r.left_range_rpm, None);
    assert!(top >= 6000.0 && bottom >= 100.0 - 1e-9, "{bottom} {top}");
    assert!(r.folds.is_empty(), "{:?}", r.folds);
}
