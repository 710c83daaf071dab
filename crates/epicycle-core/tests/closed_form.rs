//! Closed-form cases that check the eigen path and the models.

mod common;

use epicycle_core::modal::{self, generalized_eigh, ModeClass};
use epicycle_core::{Model, ModelKind};
use faer::Mat;

const TAU: f64 = std::f64::consts::TAU;

#[test]
fn one_dof_oscillator() {
    let (m, k) = (3.0, 1.2e7);
    let e = generalized_eigh(
        Mat::from_fn(1, 1, |_, _| k).as_ref(),
        Mat::from_fn(1, 1, |_, _| m).as_ref(),
    )
    .unwrap();
    assert!((e.values[0] - k / m).abs() < 1e-12 * k / m);
    // M-normalised: a^2 m = 1.
    assert!((e.vectors[(0, 0)].powi(2) * m - 1.0).abs() < 1e-14);
}

#[test]
fn two_dof_chain_with_unequal_masses() {
    // ground -k1- m1 -k2- m2: omega^2 roots of m1 m2 w^4 - (m1 k2 + m2 (k1 + k2)) w^2 + k1 k2 = 0.
    let (m1, m2, k1, k2) = (2.0, 0.5, 3e6, 1e6);
    let mass = Mat::from_fn(2, 2, |i, j| {
        if i != j {
            0.0
        } else if i == 0 {
            m1
        } else {
            m2
        }
    });
    let stiff = Mat::from_fn(2, 2, |i, j| match (i, j) {
        (0, 0) => k1 + k2,
        (1, 1) => k2,
        _ => -k2,
    });
    let e = generalized_eigh(stiff.as_ref(), mass.as_ref()).unwrap();
    let (a, b, c) = (m1 * m2, -(m1 * k2 + m2 * (k1 + k2)), k1 * k2);
    let d = (b * b - 4.0 * a * c).sqrt();
    let roots = [(-b - d) / (2.0 * a), (-b + d) / (2.0 * a)];
    for (got, want) in e.values.iter().zip(roots) {
        assert!((got - want).abs() < 1e-12 * want, "{got} vs {want}");
    }
}

#[test]
fn paper_model_planet_x_mode_is_sqrt_kb_plus_2k_cos2_over_m() {
    // With sun and carrier at rest and k_sp = k_rp = k, each planet's tangential
    // coordinate decouples: omega^2 = (k_b + 2 k cos^2 alpha) / m_p, multiplicity n - 1.
    let g = common::paper();
    let modes = modal::analyse(&Model::new(&g, g.a.model)).unwrap();
    let k = g.sun_planet_mesh.value;
    let w2 =
        (g.planet_bearing.tangential + 2.0 * k * g.pressure_angle.cos().powi(2)) / g.planet.mass;
    let f = w2.sqrt() / TAU;
    let group = modes
        .groups
        .iter()
        .find(|x| (x.frequency_hz - f).abs() < 1e-9 * f)
        .expect("the planet x mode");
    assert_eq!(group.modes.len(), g.planet_count() - 1);
}

#[test]
fn paper_model_planet_theta_y_block_is_a_two_by_two_problem() {
    // The (theta_i, y_i) block with sun and carrier at rest:
    // M = diag(I_p, m_p), K = [[2 k r_p^2, 2 k r_p s], [2 k r_p s, k_b + 2 k s^2]].
    let g = common::paper();
    let modes = modal::analyse(&Model::new(&g, g.a.model)).unwrap();
    let (k, kb, rp, s) = (
        g.sun_planet_mesh.value,
        g.planet_bearing.radial,
        g.planet.pitch_radius,
        g.pressure_angle.sin(),
    );
    let (ip, mp) = (g.planet.inertia, g.planet.mass);
    let (k11, k12, k22) = (2.0 * k * rp * rp, 2.0 * k * rp * s, kb + 2.0 * k * s * s);
    // det(K - w2 M) = 0: ip mp w4 - (k11 mp + k22 ip) w2 + (k11 k22 - k12^2) = 0.
    let (a, b, c) = (ip * mp, -(k11 * mp + k22 * ip), k11 * k22 - k12 * k12);
    let d = (b * b - 4.0 * a * c).sqrt();
    for w2 in [(-b - d) / (2.0 * a), (-b + d) / (2.0 * a)] {
        let f = w2.sqrt() / TAU;
        let group = modes
            .groups
            .iter()
            .find(|x| (x.frequency_hz - f).abs() < 1e-9 * f)
            .unwrap_or_else(|| panic!("{f} Hz missing"));
        assert_eq!(
            group.modes.len(),
            2,
            "planet modes at {f} Hz have multiplicity n - 1"
        );
    }
}

#[test]
fn torsional_planet_modes_closed_form() {
    // Sun and carrier at rest: I_p theta'' + (k_sp + k_rp) r_bp^2 theta = 0 per planet.
    let mut g = common::paper();
    g.a.model = ModelKind::Torsional;
    g.planet_angles = epicycle_core::Gearbox::equally_spaced(4);
    let modes = modal::analyse(&Model::new(&g, g.a.model)).unwrap();
    let rbp = g.planet.base_radius(g.pressure_angle);
    let w2 = (g.sun_planet_mesh.value + g.ring_planet_mesh.value) * rbp * rbp / g.planet.inertia;
    let f = w2.sqrt() / TAU;
    let group = modes
        .groups
        .iter()
        .find(|x| (x.frequency_hz - f).abs() < 1e-9 * f)
        .unwrap();
    assert_eq!(group.modes.len(), 3);
    assert_eq!(group.class, ModeClass::Planet);
}

#[test]
fn rigid_body_kinematics_paper_and_consistent() {
    // Printed model: phi/psi = 2 r_c cos(alpha) / r_s; consistent: 2 r_c / r_s.
    let mut g = common::paper();
    for (kind, expected) in [
        (
            ModelKind::Paper,
            2.0 * g.carrier.radius * g.pressure_angle.cos() / g.sun.pitch_radius,
        ),
        (
            ModelKind::PaperConsistent,
            2.0 * g.carrier.radius / g.sun.pitch_radius,
        ),
        (
            ModelKind::Torsional,
            2.0 * g.carrier.radius / g.sun.pitch_radius,
        ),
    ] {
        g.a.model = kind;
        let modes = modal::analyse(&Model::new(&g, g.a.model)).unwrap();
        assert_eq!(modes.rigid_body_modes, 1, "{kind}");
        let a = &modes.modes[0].shape;
        assert!(
            (a[0] / a[1] - expected).abs() < 1e-9 * expected,
            "{kind}: {} vs {expected}",
            a[0] / a[1]
        );
        // and the rigid mode strains no mesh: K a = 0.
        assert!(modes.modes[0].eigenvalue.abs() < 1e-6, "{kind}");
    }
}

#[test]
fn consistent_model_rigid_ratio_equals_tooth_ratio_for_consistent_geometry() {
    // With Z_r = Z_s + 2 Z_p and one module, 2 r_c / r_s = 1 + Z_r / Z_s.
    let mut g = common::paper();
    g.a.model = ModelKind::PaperConsistent;
    let m = 0.002;
    g.sun.teeth = 20;
    g.planet.teeth = 25;
    g.ring.teeth = 70;
    g.sun.pitch_radius = m * 20.0 / 2.0;
    g.planet.pitch_radius = m * 25.0 / 2.0;
    g.ring.pitch_radius = m * 70.0 / 2.0;
    g.carrier.radius = g.sun.pitch_radius + g.planet.pitch_radius;
    let modes = modal::analyse(&Model::new(&g, g.a.model)).unwrap();
    let a = &modes.modes[0].shape;
    assert!((a[0] / a[1] - (1.0 + 70.0 / 20.0)).abs() < 1e-9);
}
