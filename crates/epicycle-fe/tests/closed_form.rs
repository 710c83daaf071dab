//! The FE pipeline (Gmsh script, mesh reading, CalculiX deck, `.dat` and `.frd` reading)
//! against closed forms, with a mesh convergence study printed (`cargo test -p epicycle-fe
//! --test closed_form -- --nocapture` shows it).
//!
//! These tests need the `gmsh` and `ccx` programs (Debian packages `gmsh` and
//! `calculix-ccx`); without them they fail, naming the package: they never pass silently.

use std::f64::consts::PI;
use std::path::PathBuf;

use epicycle_fe::calculix::{Deck, Fix, FrdModes};
use epicycle_fe::gmsh::{GeoScript, Slab};
use epicycle_fe::mesh::Mesh;
use epicycle_fe::pipeline::{mesh_script, solve};
use epicycle_fe::Material;

const STEEL: Material = Material {
    name: "steel",
    youngs_modulus: 2.0e11,
    poisson_ratio: 0.3,
    density: 7850.0,
};

fn workdir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("epicycle-fe-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(
    name: &str,
    script: String,
    fixes: impl Fn(&Mesh) -> Vec<(String, Vec<u64>, (u8, u8))>,
    modes: usize,
    range: Option<(f64, f64)>,
) -> (Mesh, FrdModes) {
    let dir = workdir(name);
    let mesh = mesh_script(&dir, "model", &script).unwrap_or_else(|e| panic!("{e}"));
    let fx = fixes(&mesh);
    let deck = Deck {
        bodies: mesh.bodies.clone(),
        material: STEEL,
        nsets: fx
            .iter()
            .map(|(n, ids, _)| (n.clone(), ids.clone()))
            .collect(),
        cylindrical: vec![],
        fixes: fx
            .iter()
            .map(|(n, _, d)| Fix {
                nset: n.clone(),
                dofs: *d,
            })
            .collect(),
        ties: vec![],
        modes,
        contacts: Vec::new(),
        preload: None,
        range_hz: range,
    };
    let (_, frd) = solve(&dir, &deck).unwrap_or_else(|e| panic!("{e}"));
    let _ = std::fs::remove_dir_all(&dir);
    (mesh, frd)
}

/// Share of the squared displacement along each axis.
fn direction_shares(frd: &FrdModes, mode: usize) -> [f64; 3] {
    let mut s = [0.0; 3];
    for u in &frd.shapes[mode] {
        for k in 0..3 {
            s[k] += u[k] * u[k];
        }
    }
    let t: f64 = s.iter().sum();
    s.map(|v| v / t)
}

/// Cantilever 300 x 10 x 15 mm clamped at x = 0: the first two bending modes in y (thin
/// direction) and the first in z, against Euler-Bernoulli `f = (beta L)^2 / (2 pi L^2)
/// sqrt(E I / (rho A))`, beta L = 1.8751, 4.6941. The beam theory itself is off by the
/// shear, rotary inertia and clamping effects, O((beta L)^2 (h/L)^2): Timoshenko's
/// correction alone is -0.07 % for the first mode and -0.4 % for the second. Measured on
/// the finest mesh (2.5 mm): +0.15 %, -0.01 %, -0.36 %; the figure of docs/fe.md, 0.4 %,
/// is the tolerance.
#[test]
fn cantilever_bending_frequencies_converge_to_beam_theory() {
    let (l, h, b): (f64, f64, f64) = (0.3, 0.010, 0.015);
    let area = h * b;
    let eb = |beta_l: f64, i: f64| {
        beta_l * beta_l / (2.0 * PI * l * l)
            * (STEEL.youngs_modulus * i / (STEEL.density * area)).sqrt()
    };
    let (iy, iz) = (b * h.powi(3) / 12.0, h * b.powi(3) / 12.0);
    let want = [eb(1.8751, iy), eb(1.8751, iz), eb(4.6941, iy)];
    println!(
        "cantilever convergence (Euler-Bernoulli: {:.2}, {:.2}, {:.2} Hz)",
        want[0], want[1], want[2]
    );
    println!(
        "{:>8} {:>8} {:>10} {:>10} {:>10}",
        "size_mm", "dof", "y1_err_%", "z1_err_%", "y2_err_%"
    );
    let mut errors = Vec::new();
    for size in [0.010, 0.005, 0.0025] {
        let mut s = GeoScript::new(size, 2);
        s.block("BEAM", l, h, b);
        let (mesh, frd) = run(
            &format!("beam{}", (size * 1e4) as u32),
            s.finish(),
            |m| {
                let ids = m
                    .node_ids
                    .iter()
                    .zip(&m.coords)
                    .filter(|(_, c)| c[0].abs() < 1e-9)
                    .map(|(&i, _)| i)
                    .collect();
                vec![("CLAMP".into(), ids, (1, 3))]
            },
            6,
            None,
        );
        // Classify by the dominant direction of motion.
        let mut y = Vec::new();
        let mut z = Vec::new();
        for k in 0..frd.shapes.len() {
            let d = direction_shares(&frd, k);
            if d[1] > 0.9 {
                y.push(frd.frequency_hz[k]);
            } else if d[2] > 0.9 {
                z.push(frd.frequency_hz[k]);
            }
        }
        assert!(
            y.len() >= 2 && !z.is_empty(),
            "modes not found: y {y:?}, z {z:?}"
        );
        let got = [y[0], z[0], y[1]];
        let err: Vec<f64> = got
            .iter()
            .zip(want)
            .map(|(g, w)| 100.0 * (g - w) / w)
            .collect();
        println!(
            "{:>8.1} {:>8} {:>10.3} {:>10.3} {:>10.3}",
            size * 1e3,
            mesh.stats().dofs,
            err[0],
            err[1],
            err[2]
        );
        errors.push(err);
    }
    let finest = errors.last().unwrap();
    for (k, e) in finest.iter().enumerate() {
        assert!(
            e.abs() < 0.4,
            "mode {k}: {e:.3} % from beam theory on the finest mesh"
        );
    }
    // The change between successive meshes shrinks (the solution converges).
    for (k, ((e0, e1), e2)) in errors[0].iter().zip(&errors[1]).zip(&errors[2]).enumerate() {
        let d1 = (e1 - e0).abs();
        let d2 = (e2 - e1).abs();
        assert!(
            d2 < d1,
            "mode {k}: refinement changes {d1:.4} then {d2:.4} %"
        );
    }
}

/// A free thin ring (mean radius 100 mm, radial thickness 4 mm, axial width 8 mm): its
/// in-plane flexural modes n = 2, 3 (each a pair) against the thin-ring result
/// `omega_n = sqrt(E I / (rho A R^4)) n (n^2 - 1) / sqrt(n^2 + 1)`, `I = b t^3 / 12`.
/// Thin-ring theory is off by O((t/R)^2) = 0.16 %; docs/fe.md's figure, 0.2 %, is the
/// tolerance on the finest mesh (2 mm), and the change between successive meshes (8, 4,
/// 2 mm) must shrink.
#[test]
fn free_ring_in_plane_flexural_modes() {
    let (r, t, b): (f64, f64, f64) = (0.1, 0.004, 0.008);
    let base = (STEEL.youngs_modulus * t * t / (12.0 * STEEL.density * r.powi(4))).sqrt();
    let theory = |n: f64| base * n * (n * n - 1.0) / (n * n + 1.0).sqrt() / (2.0 * PI);
    println!(
        "free ring convergence (thin ring: n=2 {:.2} Hz, n=3 {:.2} Hz)",
        theory(2.0),
        theory(3.0)
    );
    println!(
        "{:>8} {:>8} {:>10} {:>10}",
        "size_mm", "dof", "n2_err_%", "n3_err_%"
    );
    let mut errors = Vec::new();
    for size in [0.008, 0.004, 0.002] {
        let mut s = GeoScript::new(size, 2);
        s.annulus(
            "RING",
            r - t / 2.0,
            r + t / 2.0,
            Slab {
                z0: -b / 2.0,
                height: b,
            },
        );
        // Free: search from 1 Hz so the six rigid-body modes (0 Hz) are left out.
        let (mesh, frd) = run(
            &format!("ring{}", (size * 1e4) as u32),
            s.finish(),
            |_| vec![],
            20,
            Some((1.0, 1e5)),
        );
        let in_plane: Vec<f64> = (0..frd.shapes.len())
            .filter(|&k| {
                let d = direction_shares(&frd, k);
                d[0] + d[1] > 0.95
            })
            .map(|k| frd.frequency_hz[k])
            .collect();
        assert!(in_plane.len() >= 4, "in-plane modes: {in_plane:?}");
        // Pairs: the two n = 2 modes and the two n = 3 modes coincide.
        assert!(
            (in_plane[0] - in_plane[1]).abs() < 5e-3 * in_plane[0],
            "{in_plane:?}"
        );
        assert!(
            (in_plane[2] - in_plane[3]).abs() < 5e-3 * in_plane[2],
            "{in_plane:?}"
        );
        let e2 = 100.0 * (in_plane[0] - theory(2.0)) / theory(2.0);
        let e3 = 100.0 * (in_plane[2] - theory(3.0)) / theory(3.0);
        println!(
            "{:>8.1} {:>8} {:>10.3} {:>10.3}",
            size * 1e3,
            mesh.stats().dofs,
            e2,
            e3
        );
        errors.push([e2, e3]);
    }
    let [e2, e3] = *errors.last().unwrap();
    assert!(
        e2.abs() < 0.2 && e3.abs() < 0.2,
        "n=2 {e2:.3} %, n=3 {e3:.3} % from thin-ring theory on the finest mesh"
    );
    // The change between successive meshes shrinks (the solution converges).
    for (k, ((e0, e1), e2)) in errors[0].iter().zip(&errors[1]).zip(&errors[2]).enumerate() {
        let d1 = (e1 - e0).abs();
        let d2 = (e2 - e1).abs();
        assert!(
            d2 < d1,
            "n = {}: refinement changes {d1:.4} then {d2:.4} %",
            k + 2
        );
    }
}
