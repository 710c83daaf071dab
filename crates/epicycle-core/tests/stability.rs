//! Floquet theory against its references: the Mathieu equation's known transition
//! curves, and the first-order perturbation predictions (Lin & Parker 2002) on the paper
//! and planar models.

mod common;
use common::Case;

use epicycle_core::geometry::ContactRatios;
use epicycle_core::model::Component;
use epicycle_core::perturbation::{self, CombinationKind, Coupling};
use epicycle_core::stability::{ParametricSystem, Prediction};
use epicycle_core::stiffness::{Damage, DamagedGear, MeshSchedule, MeshSignal, Waveform};
use epicycle_core::{Gearbox, Model};

const TAU: f64 = std::f64::consts::TAU;

/// `y'' + w^2 (1 + eps cos(Omega t)) y = 0`, optionally damped.
fn mathieu(w: f64, eps: f64, zeta: f64) -> ParametricSystem {
    ParametricSystem {
        omega: vec![w],
        zeta,
        meshes: vec![(w * w, vec![1.0])],
        schedule: MeshSchedule {
            waveform: Waveform::Cosine,
            amplitude: eps,
            period: 1,
            harmonics: 1,
            meshes: vec![MeshSignal {
                component: Component::SunPlanetMesh(0),
                phase: 0.0,
                contact_ratio: 1.5,
                window: None,
                steps: None,
            }],
            contact_ratios: ContactRatios {
                sun_planet: 1.5,
                ring_planet: 1.5,
                sun_planet_module: 1.0,
                ring_planet_module: 1.0,
            },
        },
        reference: vec![1.0],
    }
}

/// In Mathieu's form `y'' + (a - 2 q cos 2t) y = 0`: `a = 4 w^2 / Omega^2`, `q = a eps / 2`.
/// Returns the spectral radius at `(a, q)`.
fn mathieu_rho(a: f64, q: f64) -> f64 {
    let w = TAU * 10.0;
    let omega = 2.0 * w / a.sqrt();
    let sys = mathieu(w, 2.0 * q / a, 0.0);
    sys.floquet(omega / TAU).spectral_radius
}

#[test]
fn mathieu_first_and_second_tongues_at_q_0_2() {
    // Characteristic values (Abramowitz & Stegun 20.2.25), q = 0.2:
    // b1 = 1 - q - q^2/8 + q^3/64 - q^4/1536, a1 = 1 + q - q^2/8 - q^3/64 - q^4/1536,
    // b2 = 4 - q^2/12 + 5 q^4/13824, a2 = 4 + 5 q^2/12 - 763 q^4/13824.
    let q: f64 = 0.2;
    let b1 = 1.0 - q - q * q / 8.0 + q.powi(3) / 64.0 - q.powi(4) / 1536.0;
    let a1 = 1.0 + q - q * q / 8.0 - q.powi(3) / 64.0 - q.powi(4) / 1536.0;
    let b2 = 4.0 - q * q / 12.0 + 5.0 * q.powi(4) / 13824.0;
    let a2 = 4.0 + 5.0 * q * q / 12.0 - 763.0 * q.powi(4) / 13824.0;
    let unstable = |a: f64| mathieu_rho(a, q) > 1.0 + 1e-6;
    let stable = |a: f64| (mathieu_rho(a, q) - 1.0).abs() < 1e-8;
    for a in [
        b1 + 0.003,
        0.5 * (a1 + b1),
        a1 - 0.003,
        b2 + 0.002,
        0.5 * (a2 + b2),
        a2 - 0.002,
    ] {
        assert!(
            unstable(a),
            "a = {a} lies inside a tongue: rho = {}",
            mathieu_rho(a, q)
        );
    }
    for a in [b1 - 0.003, a1 + 0.003, 2.5, b2 - 0.002, a2 + 0.002] {
        assert!(
            stable(a),
            "a = {a} lies outside the tongues: rho = {}",
            mathieu_rho(a, q)
        );
    }
}

#[test]
fn mathieu_principal_growth_matches_perturbation() {
    // At Omega = 2 w the first-order exponent is eps w / 4 - zeta w.
    let w = TAU * 50.0;
    for (eps, zeta) in [(0.02, 0.0), (0.02, 0.002)] {
        let sys = mathieu(w, eps, zeta);
        let f = sys.floquet(2.0 * w / TAU);
        let predicted = eps * w / 4.0 - zeta * w;
        assert!(
            (f.growth_rate - predicted).abs() < 0.01 * predicted,
            "eps {eps} zeta {zeta}: {} vs {predicted}",
            f.growth_rate
        );
    }
}

/// A gearbox's parametric system and its perturbation data at `eps` and `zeta`.
/// The gearbox at `eps` and `zeta`, its model, prepared schedule and coupling.
fn setup(g: &Case, eps: f64, zeta: f64) -> (Case, Model, perturbation::Prepared, Coupling) {
    let mut g = g.clone();
    g.a.mesh_variation.amplitude = eps;
    g.damping_ratio = zeta;
    let model = Model::new(&g, g.a.model);
    let p = perturbation::prepare(&g, &g.a.mesh_variation, &model).unwrap();
    let c = Coupling::new(&p, &model, zeta, g.a.perturbation.zeroth_order);
    (g, model, p, c)
}

fn system(
    g: &Case,
    eps: f64,
    zeta: f64,
) -> (
    ParametricSystem,
    Prediction,
    perturbation::ResonanceAnalysis,
) {
    let (g, model, p, c) = setup(g, eps, zeta);
    let r = perturbation::analyse_prepared(&g, &g.a, &model, &p, &c);
    (
        ParametricSystem::new(&c, p.schedule.clone()),
        Prediction::new(&c),
        r,
    )
}

/// `g` with a 30 % damaged tooth on `gear`, at one mesh harmonic (the base period is
/// the damaged gear's tooth count).
fn damaged(mut g: Case, gear: DamagedGear) -> Case {
    g.a.mesh_variation.harmonics = 1;
    g.a.mesh_variation.damage = Some(Damage {
        gear,
        depth: 0.3,
        extent: 1.0,
        ring_mesh: None,

        steps: None,
    });
    g
}

fn lin_parker_4() -> Case {
    let mut g = common::paper();
    g.a.model = epicycle_core::ModelKind::Planar;
    let m = 0.002;
    let alpha = 24.6f64.to_radians();
    g.pressure_angle = alpha;
    for (gear, z, mass, ir2) in [
        (&mut g.g.sun, 40u32, 0.4, 0.39),
        (&mut g.g.planet, 50, 0.66, 0.61),
        (&mut g.g.ring, 140, 2.35, 3.0),
    ] {
        gear.teeth = z;
        gear.pitch_radius = m * f64::from(z) / 2.0;
        gear.mass = mass;
        gear.inertia = ir2 * (gear.pitch_radius * alpha.cos()).powi(2);
    }
    g.carrier.radius = g.sun.pitch_radius + g.planet.pitch_radius;
    g.carrier.mass = Some(5.43);
    g.carrier.inertia = 6.29 * g.carrier.radius.powi(2);
    g.planet_angles = Gearbox::equally_spaced(4);
    g.sun_planet_mesh = epicycle_core::gearbox::MeshStiffness::direct(5e8);
    g.ring_planet_mesh = epicycle_core::gearbox::MeshStiffness::direct(5e8);
    g.planet_bearing = epicycle_core::gearbox::PlanetBearing {
        radial: 1e8,
        tangential: 1e8,
    };
    g.sun_support.translational = 1e8;
    g.carrier_support.translational = 1e8;
    g.ring_support.translational = 1e8;
    g.ring_support.torsional = 1e9 * (g.ring.pitch_radius * alpha.cos()).powi(2);
    g.validate().unwrap();
    g
}

/// Floquet growth rates at exact tuning of the strongest sum-type and principal
/// combinations, against the first-order prediction, undamped and damped.
fn growth_rates_agree(g: &Case) {
    for zeta in [0.0, 0.0005] {
        let eps = 0.01;
        let (sys, pred, r) = system(g, eps, zeta);
        for kind in [CombinationKind::Principal, CombinationKind::Sum] {
            let best = r
                .resonances
                .iter()
                .filter(|x| x.kind == kind && x.realisable && x.harmonic == 1)
                .max_by(|a, b| {
                    let ga = sys.perturbation_growth(a.mesh_hz, &pred);
                    let gb = sys.perturbation_growth(b.mesh_hz, &pred);
                    ga.total_cmp(&gb)
                })
                .unwrap();
            let floquet = sys.floquet(best.mesh_hz).growth_rate;
            let predicted = sys.perturbation_growth(best.mesh_hz, &pred);
            assert!(
                predicted > 0.0,
                "{kind:?} at {} Hz should be unstable at eps {eps}",
                best.excitation_hz
            );
            assert!(
                (floquet - predicted).abs() < 0.03 * predicted,
                "{kind:?} {:.2} Hz, zeta {zeta}: Floquet {floquet} vs perturbation {predicted}",
                best.excitation_hz
            );
        }
    }
}

#[test]
fn paper_model_floquet_matches_perturbation_at_small_eps() {
    growth_rates_agree(&common::paper());
}

#[test]
fn planar_model_floquet_matches_perturbation_at_small_eps() {
    growth_rates_agree(&lin_parker_4());
}

#[test]
fn principal_tongue_edges_where_predicted() {
    // Undamped, the first-order tongue is h Omega in (2 w - 2 Gamma, 2 w + 2 Gamma); find
    // Floquet's edges by bisection and compare (in phase: sequential phasing puts
    // combination tongues within three half-widths of this one).
    let g = common::paper_in_phase();
    let eps = 0.01;
    let (sys, _pred, r) = system(&g, eps, 0.0);
    let x = r
        .resonances
        .iter()
        .filter(|x| x.kind == CombinationKind::Principal && x.realisable && x.harmonic == 1)
        .max_by(|a, b| {
            a.instability_half_width_hz
                .total_cmp(&b.instability_half_width_hz)
        })
        .unwrap();
    let centre = x.mesh_hz;
    let half = x.instability_half_width_hz;
    assert!(half > 0.0);
    let unstable = |f: f64| sys.floquet(f).spectral_radius > 1.0 + 1e-9;
    assert!(unstable(centre));
    let edge = |outside: f64| {
        let (mut a, mut b) = (centre, outside);
        assert!(!unstable(b), "{b} Hz should be outside the tongue");
        for _ in 0..50 {
            let m = 0.5 * (a + b);
            if unstable(m) {
                a = m
            } else {
                b = m
            }
        }
        0.5 * (a + b)
    };
    let upper = edge(centre + 3.0 * half);
    let lower = edge(centre - 3.0 * half);
    let width = upper - lower;
    assert!(
        (width - 2.0 * half).abs() < 0.03 * 2.0 * half,
        "Floquet width {width} Hz vs predicted {} Hz",
        2.0 * half
    );
    assert!(
        (0.5 * (upper + lower) - centre).abs() < 0.05 * half,
        "tongue centre"
    );
}

#[test]
fn difference_combinations_are_stable() {
    // Undamped: at a strongly coupled difference combination the multipliers stay on the
    // unit circle (first order: no instability for symmetric stiffness). At eps = 0.05 the
    // planar model is unstable in a narrow band (mesh 1088.8 to 1089.1 Hz) beside its
    // 1089.11 Hz difference value; the band is gone at eps = 0.02 and 0.01, so it is a
    // higher-order effect, and eps = 0.01 keeps the test in the first-order regime.
    for g in [common::paper(), lin_parker_4()] {
        let (sys, pred, r) = system(&g, 0.01, 0.0);
        let diffs: Vec<_> = r
            .resonances
            .iter()
            .filter(|x| x.kind == CombinationKind::Difference && x.realisable && x.harmonic == 1)
            .collect();
        assert!(!diffs.is_empty());
        for x in diffs {
            let rho = sys.floquet(x.mesh_hz).spectral_radius;
            // Skip the few that sit on a sum or principal tongue of other modes.
            if sys.perturbation_growth(x.mesh_hz, &pred) > 0.0 {
                continue;
            }
            assert!(
                rho < 1.0 + 1e-7,
                "difference {:.2} Hz: rho {rho}",
                x.excitation_hz
            );
        }
    }
}

#[test]
fn segment_sweep_equals_matrix_exponentials() {
    let g = common::paper();
    let (sys, _, _) = system(&g, 0.05, 0.01);
    let sweep = sys
        .segment_sweep()
        .expect("rectangular waveform is piecewise constant");
    for f in [30.0, 131.0, 250.28, 777.7, 3843.7] {
        let a = sys.floquet(f);
        let b = sys.floquet_swept(&sweep, f);
        assert!(
            (a.spectral_radius - b.spectral_radius).abs() < 1e-8,
            "{f} Hz: {} vs {}",
            a.spectral_radius,
            b.spectral_radius
        );
    }
}

/// The paper's gearbox with the mesh stiffness from its gears (the gearbox file's `[gears]`
/// defaults, a 25 mm face, `rho_f` 0.3, the ring's tips shortened 0.15 modules), five
/// harmonics of each mesh's curve, as the file loader builds it.
fn paper_with_geometry_stiffness() -> Case {
    use epicycle_core::gearbox::{GearBody, GearGeometry, MeshStiffness};
    let mut g = common::paper();
    let m = 2.0 * g.sun.pitch_radius / f64::from(g.sun.teeth);
    let [sun, planet, ring] = GearGeometry::default_body_radii(&g, m, [0.0; 3]);
    let body = |r: f64, k: f64| GearBody {
        profile_shift: 0.0,
        body_radius: r,
        tip_shortening: k,
    };
    let gg = GearGeometry {
        module: m,
        face_width: 0.025,
        rack_tip_radius: 0.3,
        youngs_modulus: 206e9,
        poisson_ratio: 0.3,
        sun: body(sun, 0.0),
        planet: body(planet, 0.0),
        ring: body(ring, 0.15),
    };
    let meshes = epicycle_core::stiffness::energy::gearbox::meshes(&g, &gg, 5).unwrap();
    g.sun_planet_mesh = MeshStiffness::direct(meshes.sun_planet_fourier.k0);
    g.ring_planet_mesh = MeshStiffness::direct(meshes.ring_planet_fourier.k0);
    g.a.mesh_variation.waveform = meshes.waveform().0;
    g.gear_geometry = Some(gg);
    g
}

/// The smooth waveforms' sweep (the commutator-free Magnus integrator on block-diagonal
/// steps) converges to the multipliers of the Magnus products of `floquet` (a different
/// fourth-order scheme), and at the map's step count it lies within a fifth of the
/// rounding bound of the converged value, at slow and fast meshes, on the paper's and the
/// planar model and with the stiffness from the paper's gears.
#[test]
fn smooth_sweep_converges_to_the_magnus_products() {
    use epicycle_core::stability::SMOOTH_SWEEP_STEPS;
    let five = vec![
        (0.6, 0.2),
        (-0.3, 0.1),
        (0.15, -0.1),
        (0.05, 0.02),
        (-0.02, 0.01),
    ];
    let mut cases = Vec::new();
    for mut g in [common::paper(), common::lin_parker(3)] {
        g.a.mesh_variation.waveform = Waveform::Fourier {
            coefficients: five.clone(),
        };
        cases.push((g, 0.2));
    }
    // The paper's gearbox with the stiffness from its gears, where the Magnus products at
    // 32 steps per harmonic were 3.3 rounding bounds off at a 58 Hz mesh.
    cases.push((paper_with_geometry_stiffness(), 0.2237));
    for (g, eps) in cases {
        let (sys, _, _) = system(&g, eps, 0.01);
        let steps = |k: usize| sys.smooth_sweep(k * five.len()).expect("a smooth sweep");
        let (map, fine, finer) = (steps(SMOOTH_SWEEP_STEPS), steps(256), steps(512));
        for f in [20.0, 58.3, 145.7, 777.7, 3843.7] {
            let at = format!("{:?} {f} Hz", g.a.model);
            let m = sys.floquet(f);
            let (a, b, c) = (
                sys.floquet_swept(&map, f),
                sys.floquet_swept(&fine, f),
                sys.floquet_swept(&finer, f),
            );
            let bound = b.rounding;
            println!(
                "{at}: sweep {:.10} (256: {:.10}, 512: {:.10}), Magnus {:.10}, bound {bound:.1e}",
                a.spectral_radius, b.spectral_radius, c.spectral_radius, m.spectral_radius
            );
            // Converged: 256 and 512 steps per harmonic agree far inside the bound.
            assert!(
                (b.spectral_radius - c.spectral_radius).abs() < 0.01 * bound,
                "{at}"
            );
            assert!(
                (a.spectral_radius - b.spectral_radius).abs() < 0.2 * bound,
                "{at}: the map's sweep"
            );
            // The Magnus products (the fallback) converge more slowly: 0.75 rounding bounds
            // off at the paper geometry's 58 Hz mesh even at 64 steps per harmonic.
            assert!(
                (m.spectral_radius - b.spectral_radius).abs() < bound,
                "{at}: the Magnus products"
            );
        }
    }
}

#[test]
fn stability_map_marks_the_predicted_tongues() {
    let g = common::paper_in_phase();
    let kin = epicycle_core::geometry::Kinematics::of(&g);
    // Around the strongest principal tongue of the paper model (250.28 Hz at mesh order 1).
    let centre = kin.sun_rpm(250.279);
    let speeds: Vec<f64> = (0..41)
        .map(|i| centre * (0.99 + 0.0005 * i as f64))
        .collect();
    let map =
        epicycle_core::stability::stability_map(&g, &g.a, &speeds, &[0.0, 0.05, 0.1], &|_| {})
            .unwrap();
    assert!(
        map.growth_rate[0].iter().all(|&x| x < 0.0),
        "eps = 0 is stable everywhere"
    );
    assert!(
        map.growth_rate[2].iter().any(|&x| x > 0.0),
        "eps = 0.1 opens the tongue"
    );
    assert!(map.agreement() > 0.9, "agreement {}", map.agreement());
}

/// The split map (independent parts, copies once) against the full monodromy at every
/// point: the spectral radii agree to 1e-9 relative. Returns the number of parts of the
/// last eps row's system.
fn split_map_equals_full_map(g: &Case, label: &str) {
    use epicycle_core::stability::{stability_map_with, MapOptions};
    let kin = epicycle_core::geometry::Kinematics::of(g);
    // Speeds whose mesh frequencies sweep the low band's sums (incl. principal tongues)
    // and some of the high band.
    let speeds: Vec<f64> = (0..24)
        .map(|i| kin.sun_rpm(40.0 * 1.23f64.powi(i)))
        .collect();
    let eps = [0.0, 0.05, 0.17, 0.3];
    let split = stability_map_with(g, &g.a, &speeds, &eps, MapOptions::default(), &|_| {}).unwrap();
    let full = stability_map_with(
        g,
        &g.a,
        &speeds,
        &eps,
        MapOptions {
            split: false,
            ..MapOptions::default()
        },
        &|_| {},
    )
    .unwrap();
    let mut worst: f64 = 0.0;
    for (a, b) in split
        .spectral_radius
        .iter()
        .flatten()
        .zip(full.spectral_radius.iter().flatten())
    {
        assert!(a.is_finite() && b.is_finite(), "{label}: {a} vs {b}");
        worst = worst.max((a - b).abs() / b);
    }
    assert!(
        worst < 1e-9,
        "{label}: split vs full spectral radius differ by {worst:e}"
    );
    let unstable = split
        .growth_rate
        .iter()
        .flatten()
        .filter(|&&x| x > 0.0)
        .count();
    assert!(unstable > 0, "{label}: the grid should reach some tongue");
}

fn with_phasing(mut g: Case, parker_lin: bool, zeta: f64) -> Case {
    if parker_lin {
        g.a.mesh_variation.phasing = epicycle_core::stiffness::Phasing::ParkerLin { sun_ring: 0.3 };
    }
    g.damping_ratio = zeta;
    g
}

/// The parts of a gearbox's parametric system: `(modes per part, copies)`.
fn parts_of(g: &Case) -> Vec<(usize, usize)> {
    let (sys, _, _) = system(g, 0.1, g.damping_ratio);
    let mut parts: Vec<(usize, usize)> = sys
        .split()
        .iter()
        .map(|p| (p.modes.len(), p.copies))
        .collect();
    parts.sort();
    parts
}

/// The stability map with a damaged tooth (one symmetry-broken part whose healthy
/// segments hold repeated modes, swept through clusters of coinciding pairs) against the
/// products of matrix exponentials at every point: equal within the rounding bound the map
/// states, on several gear sets and damaged gears.
#[test]
fn damaged_map_sweep_equals_matrix_exponentials() {
    use epicycle_core::stability::{stability_map_with, MapOptions};
    for (name, g, gear) in [
        ("paper, sun", common::paper(), DamagedGear::Sun),
        ("paper, ring", common::paper(), DamagedGear::Ring),
        ("paper, planet 2", common::paper(), DamagedGear::Planet(1)),
        (
            "Lin-Parker N=3, sun",
            common::lin_parker(3),
            DamagedGear::Sun,
        ),
        ("Lin-Parker N=4, ring", lin_parker_4(), DamagedGear::Ring),
        (
            "Lin-Parker N=5, planet 1",
            common::lin_parker(5),
            DamagedGear::Planet(0),
        ),
    ] {
        let mut g = damaged(g, gear);
        g.damping_ratio = 0.02;
        let kin = epicycle_core::geometry::Kinematics::of(&g);
        let speeds: Vec<f64> = (0..9).map(|i| kin.sun_rpm(60.0 * 1.5f64.powi(i))).collect();
        let eps = [0.0, 0.12, 0.25];
        let swept =
            stability_map_with(&g, &g.a, &speeds, &eps, MapOptions::default(), &|_| {}).unwrap();
        let reference = stability_map_with(
            &g,
            &g.a,
            &speeds,
            &eps,
            MapOptions {
                sweep: false,
                ..MapOptions::default()
            },
            &|_| {},
        )
        .unwrap();
        let mut worst: f64 = 0.0;
        for ((a, b), (da, db)) in swept
            .spectral_radius
            .iter()
            .flatten()
            .zip(reference.spectral_radius.iter().flatten())
            .zip(
                swept
                    .spectral_radius_rounding
                    .iter()
                    .flatten()
                    .zip(reference.spectral_radius_rounding.iter().flatten()),
            )
        {
            worst = worst.max((a - b).abs() / da.max(*db));
        }
        eprintln!("{name}: worst difference {worst:.3e} of the rounding bound");
        // Measured 2e-7 to 3e-6 of the bound; the old per-pair residual check let
        // accurate but nearly parallel eigenvectors through, 0.3 to 7 bounds off.
        assert!(
            worst <= 1e-3,
            "{name}: sweep and exponentials differ by {worst:e} bounds"
        );
    }
}

#[test]
fn split_map_equals_full_map_paper_model() {
    for parker_lin in [false, true] {
        for zeta in [0.0, 0.01] {
            let g = with_phasing(common::paper(), parker_lin, zeta);
            split_map_equals_full_map(&g, &format!("paper, Parker-Lin {parker_lin}, zeta {zeta}"));
        }
    }
}

#[test]
fn split_map_equals_full_map_planar_model() {
    for parker_lin in [false, true] {
        for zeta in [0.0, 0.01] {
            let g = with_phasing(lin_parker_4(), parker_lin, zeta);
            split_map_equals_full_map(&g, &format!("planar, Parker-Lin {parker_lin}, zeta {zeta}"));
        }
    }
}

#[test]
fn in_phase_meshes_split_by_planet_harmonic() {
    // Paper model, 3 planets: 10 elastic modes; k = 0 (4 rotational modes) and the k = 1
    // planet modes, cos and sin partners apart and identical (3 modes, twice).
    assert_eq!(parts_of(&common::paper_in_phase()), vec![(3, 2), (4, 1)]);
    // Planar, 4 planets (1 rigid mode): k = 0 (5 elastic), k = 1 (translational, cos and
    // sin coupled: 12), k = 2 (planet modes, 3).
    assert_eq!(parts_of(&lin_parker_4()), vec![(3, 1), (5, 1), (12, 1)]);
    // Parker-Lin phasing with Z_s = 23 on 3 planets (sun mesh phases 0, 2/3, 1/3) and
    // 40 on 4 (0, 0, 0, 0 for the sun; the ring's 140 / 4 = 35 also in phase) .
    assert_eq!(
        parts_of(&with_phasing(common::paper(), true, 0.01)),
        vec![(10, 1)]
    );
    // The default, from the geometry, is sequential too.
    assert_eq!(parts_of(&common::paper()), vec![(10, 1)]);
    // A damaged tooth on one planet breaks the symmetry too.
    let mut g = common::paper_in_phase();
    g.a.mesh_variation.damage = Some(epicycle_core::stiffness::Damage {
        gear: epicycle_core::stiffness::DamagedGear::Planet(0),
        depth: 0.3,
        extent: 0.5,
        ring_mesh: None,

        steps: None,
    });
    let parts = parts_of(&g);
    assert!(parts.len() < 3, "damage on planet 1: {parts:?}");
}

#[test]
fn pruned_combinations_give_the_same_prediction() {
    for (g, zeta) in [
        (common::paper(), 0.01),
        (common::paper(), 0.0),
        (lin_parker_4(), 0.01),
        (damaged(common::paper(), DamagedGear::Ring), 0.0),
        (damaged(lin_parker_4(), DamagedGear::Sun), 0.01),
        (damaged(lin_parker_4(), DamagedGear::Planet(1)), 0.02),
    ] {
        let (sys, pred, _) = system(&g, 0.2, zeta);
        let relevant = sys.relevant_combinations(&pred);
        assert!(relevant.combinations.len() <= pred.combinations.len());
        let pruned = sys.relevant_prediction(&setup(&g, 0.2, zeta).3);
        assert_eq!(pruned.combinations, relevant.combinations);
        if zeta > 0.0 {
            assert!(
                relevant.combinations.len() < pred.combinations.len(),
                "damping prunes some combinations"
            );
        }
        let freqs: Vec<f64> = (0..400).map(|i| 20.0 * 1.02f64.powi(i)).collect();
        for &f in &freqs {
            assert_eq!(
                sys.perturbation_growth(f, &pred),
                sys.perturbation_growth(f, &relevant),
                "{f} Hz"
            );
        }
        // Per speed, only the combinations whose detuning band holds it: the same growth
        // within the stated margin of the slowest decay, from fewer combinations.
        let near = sys.combinations_near(&relevant, &freqs);
        let slowest = sys
            .omega
            .iter()
            .map(|w| zeta * w)
            .fold(f64::INFINITY, f64::min);
        let margin = epicycle_core::stability::GROWTH_PRUNING * slowest;
        let mut kept = 0;
        for (&f, idx) in freqs.iter().zip(&near) {
            kept += idx.len();
            let all = sys.perturbation_growth(f, &relevant);
            let some = sys.perturbation_growth_among(
                f,
                idx.iter().map(|&i| &relevant.combinations[i as usize]),
            );
            assert!(
                some <= all && all - some <= margin,
                "{f} Hz: {some} vs {all}"
            );
        }
        // Measured at a margin of 1e-12: 30 % to 60 % of the combinations kept with
        // damping (those of the slowest mode keep wide bands: they approach the slowest
        // decay from above).
        if zeta > 0.0 {
            assert!(
                kept < relevant.combinations.len() * freqs.len(),
                "the bands leave out some combinations: {kept}"
            );
        }
    }
}

/// The grid of `epicycle stability` with its defaults: 200 sun speeds from 100 to 6000 rpm
/// by 200 values of eps from 0 to 0.3.
fn cli_default_grid() -> (Vec<f64>, Vec<f64>) {
    let lin = |lo: f64, hi: f64, n: usize| -> Vec<f64> {
        (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect()
    };
    (lin(100.0, 6000.0, 200), lin(0.0, 0.3, 200))
}

#[test]
fn map_two_methods_agree_at_99_9_percent_of_the_200_x_200_points() {
    // README and docs/resonances-and-stability.md: "the map's two methods agree at 99.9 %
    // of the 200 x 200 points of `epicycle stability` on Table 1 (99.5 % in phase)"
    // (damping 0.01, rectangular waveform, the file's defaults, whose phasing follows the
    // teeth). Regenerate: `epicycle stability -o map.csv` (the agreement is in the header),
    // and with `[mesh_variation] phasing = "in-phase"` added to `epicycle example paper`.
    // Measured: 39956 of 40000 points (99.89 %), in phase 39802 (99.505 %).
    let (speeds, eps) = cli_default_grid();
    for (g, at_least) in [(common::paper(), 0.9985), (common::paper_in_phase(), 0.995)] {
        let map =
            epicycle_core::stability::stability_map(&g, &g.a, &speeds, &eps, &|_| {}).unwrap();
        assert_eq!(map.damping_ratio, 0.01);
        let agreement = map.agreement();
        println!(
            "200 x 200 map, damping 0.01, {:?}: agreement {agreement:.5}",
            g.a.mesh_variation.phasing
        );
        assert!(
            agreement >= at_least,
            "{:?}: agreement {agreement}",
            g.a.mesh_variation.phasing
        );
    }
}

/// How an undamped map's points split: neutral and unstable counts, and the unstable
/// point nearest 1 as `(rho - 1 in rounding bounds, eps, rpm)`.
struct NeutralSplit {
    neutral: usize,
    unstable: usize,
    closest: (f64, f64, f64),
}

/// The CLI's default 200 x 200 map of `g` without damping, checking at every point that
/// the rounding bound is small and that a neutral point reads within 1 % of it.
fn undamped_map(mut g: Case) -> (epicycle_core::stability::StabilityMap, NeutralSplit) {
    g.damping_ratio = 0.0;
    let (speeds, eps) = cli_default_grid();
    let map = epicycle_core::stability::stability_map(&g, &g.a, &speeds, &eps, &|_| {}).unwrap();
    let mut split = NeutralSplit {
        neutral: 0,
        unstable: 0,
        closest: (f64::INFINITY, 0.0, 0.0),
    };
    for (r, &e) in eps.iter().enumerate() {
        for (c, &rpm) in speeds.iter().enumerate() {
            let (rho, bound) = (
                map.spectral_radius[r][c],
                map.spectral_radius_rounding[r][c],
            );
            assert!(bound > 0.0 && bound < 1e-5, "bound {bound}");
            if map.floquet_unstable[r][c] {
                split.unstable += 1;
                let ratio = (rho - 1.0) / bound;
                if ratio < split.closest.0 {
                    split.closest = (ratio, e, rpm);
                }
            } else {
                split.neutral += 1;
                assert!(
                    (rho - 1.0).abs() <= 0.01 * bound,
                    "eps {e}, {rpm} rpm: rho - 1 = {:e} vs bound {bound:e}",
                    rho - 1.0
                );
            }
        }
    }
    (map, split)
}

#[test]
fn undamped_map_reads_neutral_as_neutral() {
    // Without damping every multiplier off the tongues lies on the unit circle: the
    // computed spectral radius is 1 to rounding, and must read as neutral, not unstable.
    // The split is clear-cut: every point is either within 1 % of its rounding bound of 1
    // (neutral) or more than 100 bounds above it (unstable). In phase, where the figures
    // below were measured; the default sequential phasing is checked after it.
    let (map, split) = undamped_map(common::paper_in_phase());
    let (neutral, unstable) = (split.neutral, split.unstable);
    let (ratio, e, rpm) = split.closest;
    assert!(
        ratio > 100.0,
        "eps {e}, {rpm} rpm: rho - 1 is only {ratio:.1} bounds"
    );
    // eps = 0: constant stiffness, neutral everywhere.
    assert!(map.floquet_unstable[0].iter().all(|&u| !u));
    let agreement = map.agreement();
    let bounds: Vec<f64> = map
        .spectral_radius_rounding
        .iter()
        .flatten()
        .copied()
        .collect();
    println!(
        "undamped 200 x 200 map: {neutral} neutral, {unstable} unstable; agreement \
         {agreement:.4}; rounding bounds {:.2e} to {:.2e}",
        bounds.iter().copied().fold(f64::INFINITY, f64::min),
        bounds.iter().copied().fold(0.0, f64::max)
    );
    assert!(agreement >= UNDAMPED_AGREEMENT, "agreement {agreement}");
}

#[test]
fn undamped_map_reads_neutral_as_neutral_with_the_teeth_phasing() {
    // The same with the phasing of the teeth (sequential on Table 1): more, narrower
    // combination tongues, so some unstable points sit closer to 1; every neutral point
    // still reads within 1 % of its bound, and every unstable one lies clear of rounding.
    let (map, split) = undamped_map(common::paper());
    let (neutral, unstable, closest) = (split.neutral, split.unstable, split.closest.0);
    println!("undamped 200 x 200 map, sequential: {neutral} neutral, {unstable} unstable; closest unstable point {closest:.1} bounds above 1; agreement {:.4}", map.agreement());
    assert!(unstable > 0 && neutral > unstable);
    assert!(closest > 10.0, "an unstable point {closest} bounds above 1");
}

/// The undamped map's agreement, measured when the neutral tolerance was introduced:
/// 38860 of 40000 points (before it, neutral points counted as unstable and the agreement
/// was 0.062).
const UNDAMPED_AGREEMENT: f64 = 0.9715;

#[test]
fn mathieu_neutral_stable_and_unstable() {
    // Undamped: outside the tongues neutral (rho = 1 to its bound), inside unstable.
    let w = TAU * 10.0;
    let (q, a_out, a_in) = (0.2, 2.5, 1.0);
    let point = |a: f64, zeta: f64| {
        let omega = 2.0 * w / f64::sqrt(a);
        mathieu(w, 2.0 * q / a, zeta).floquet(omega / TAU)
    };
    let f = point(a_out, 0.0);
    assert!(!f.unstable(), "{f:?}");
    assert!((f.spectral_radius - 1.0).abs() <= f.rounding, "{f:?}");
    assert!(f.rounding > 0.0 && f.rounding < 1e-6, "{f:?}");
    assert!(point(a_in, 0.0).unstable());
    // Damped: outside the tongues the radius is below 1 by far more than the bound.
    let f = point(a_out, 0.01);
    assert!(
        !f.unstable() && f.spectral_radius < 1.0 - 100.0 * f.rounding,
        "{f:?}"
    );
}
