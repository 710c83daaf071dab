//! The whole gearbox (the paper's Table 1, made consistent) through Gmsh and CalculiX on a
//! coarse mesh, checked from outside: CalculiX's own participation factors against the
//! ones recomputed from the mode shapes epicycle reads, and the reduction of the first
//! mode against the lumped model of the same geometry.
//!
//! Needs `gmsh` and `ccx` (Debian packages `gmsh`, `calculix-ccx`); fails without them.

use epicycle_core::Gearbox;
use epicycle_fe::calculix::parse_frd;
use epicycle_fe::compare::nodal_weights;
use epicycle_fe::mesh::Mesh;
use epicycle_fe::pipeline;
use epicycle_fe::FeSettings;

#[test]
fn paper_gearbox_on_a_coarse_mesh() {
    let dir = std::env::temp_dir().join(format!("epicycle-fe-gearbox-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let settings = FeSettings {
        modes: 6,
        size: 8e-3,
        contact_size: Some(2e-3),
        ..FeSettings::default()
    };
    let log = std::cell::RefCell::new(Vec::new());
    let progress = |m: &str| log.borrow_mut().push(m.to_string());
    let report = pipeline::run(
        &Gearbox::paper_table1(),
        epicycle_core::ModelKind::Paper,
        &settings,
        &dir,
        &progress,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    println!("{}", report.table("paper"));

    // Every generated file is kept.
    for f in [
        "gearbox.geo",
        "mesh.inp",
        "sets.inp",
        "deck.inp",
        "deck.dat",
        "deck.frd",
        "gmsh.log",
        "ccx.log",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    assert!(
        log.borrow().iter().any(|m| m.starts_with("mesh:")),
        "{:?}",
        log.borrow()
    );
    // Every contact bonds nodes; the mesh is sound.
    assert_eq!(report.ties.len(), 9);
    assert!(
        report
            .ties
            .iter()
            .all(|t| t.slave_nodes > 0 && t.master_faces > 0),
        "{:?}",
        report.ties
    );
    assert!(report.mesh.quality_min > 0.0);
    let f: Vec<f64> = report
        .results
        .modes
        .iter()
        .map(|m| m.frequency_hz)
        .collect();
    assert_eq!(f.len(), 6);
    assert!(f.windows(2).all(|w| w[0] <= w[1]) && f[0] > 0.0, "{f:?}");

    // CalculiX's participation factor about z, Gamma = phi^T M r with M its consistent
    // mass matrix and r the unit rotation about the shaft axis, recomputed from the mode
    // shapes epicycle reads: sum over the elements of rho * integral(u_h . r) dV, exact for
    // the element's shape functions (`consistent_participation_z`), sign included. On this
    // mesh the two agree to 0.004 %; the lumped-mass sum sum m_i (x u_y - y u_x), printed
    // beside it, is 0.15 % off, which is why the consistent form is the one compared.
    let mesh = Mesh::parse_inp(&std::fs::read_to_string(dir.join("mesh.inp")).unwrap()).unwrap();
    let frd = parse_frd(&std::fs::read_to_string(dir.join("deck.frd")).unwrap()).unwrap();
    let w = nodal_weights(&mesh);
    let row_of: std::collections::HashMap<u64, usize> =
        frd.nodes.iter().enumerate().map(|(r, &n)| (n, r)).collect();
    let rho = settings.material.density;
    let (k, biggest) = report
        .results
        .modes
        .iter()
        .enumerate()
        .max_by(|a, b| {
            a.1.participation[5]
                .abs()
                .total_cmp(&b.1.participation[5].abs())
        })
        .unwrap();
    // Node i's displacement in mode k (zero for a node CalculiX does not list).
    let u = |i: usize| {
        row_of
            .get(&mesh.node_ids[i])
            .map(|&r| frd.shapes[k][r])
            .unwrap_or([0.0; 3])
    };
    let consistent = rho * consistent_participation_z(&mesh, &u);
    let lumped: f64 = (0..mesh.coords.len())
        .map(|i| {
            let (p, d) = (mesh.coords[i], u(i));
            rho * w[i] * (p[0] * d[1] - p[1] * d[0])
        })
        .sum();
    let ccx = biggest.participation[5];
    println!(
        "mode {}: participation about z {ccx:.6e} (CalculiX), {consistent:.6e} (consistent \
         mass, from the shapes; {:+.4} %), {lumped:.6e} (lumped mass; {:+.2} %)",
        k + 1,
        100.0 * (consistent - ccx) / ccx,
        100.0 * (lumped - ccx) / ccx
    );
    assert!(
        (consistent - ccx).abs() < PARTICIPATION_TOLERANCE * ccx.abs(),
        "participation about z: {consistent} from the shapes vs {ccx} from CalculiX (sign \
         included)"
    );

    // The first mode is the gears' torsional mode: rigid-body motions describe it, and the
    // planar model of the same geometry has the same shape (mass-weighted MAC).
    let first = &report.comparison.rows[0];
    assert!(first.rigid_fraction > 0.9, "{first:?}");
    let m = first.best_match.as_ref().expect("a lumped match");
    assert!(m.mac > 0.8, "{first:?}");

    // The lumped model of the geometry, written as a gearbox file, reads back through the
    // file loader and gives the same frequencies.
    let loaded =
        epicycle_io::schema::load_file(&dir.join("lumped.toml")).unwrap_or_else(|e| panic!("{e}"));
    let modes = epicycle_core::modal::analyse(&epicycle_core::Model::new(
        &loaded.gearbox,
        loaded.settings.model,
    ))
    .unwrap();
    let from_file: Vec<f64> = modes
        .modes
        .iter()
        .filter(|m| m.class != epicycle_core::modal::ModeClass::RigidBody)
        .map(|m| m.frequency_hz)
        .collect();
    let c = &report.comparison.lumped_frequencies_hz;
    assert_eq!(from_file.len(), c.len());
    for (a, b) in from_file.iter().zip(c) {
        assert!((a - b).abs() < 1e-9 * b, "{a} vs {b}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Relative agreement required between CalculiX's participation factor and the one
/// recomputed from the shapes: docs/fe.md's 0.1 % (measured on the 8 mm mesh: 0.004 %;
/// the `.frd` file prints displacements to 6 significant digits).
const PARTICIPATION_TOLERANCE: f64 = 1e-3;

/// `sum_e integral_e u_h . r dV` with `r = (-y, x, 0)` (the unit rotation about z) and `u_h`
/// the displacement interpolated by the element's shape functions (C3D4: linear; C3D10:
/// quadratic, Abaqus node order), integrated exactly. With barycentric coordinates `l_b`,
/// `r` is linear, `r = sum_b l_b r(corner b)`, and `integral N_a l_b dV` is, for the C3D10
/// corner `a = i`: `0` (b = i) or `-V/60`; for the mid-side node of edge (i, j): `V/15`
/// (b in {i, j}) or `V/30`; for C3D4 (`N_a = l_a`): `V/10` (b = a) or `V/20`.
fn consistent_participation_z(mesh: &Mesh, u: &dyn Fn(usize) -> [f64; 3]) -> f64 {
    const EDGES: [(usize, usize); 6] = [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)];
    let mut total = 0.0;
    for e in &mesh.elements {
        let v = mesh.tet_volume(e).abs();
        let corners: Vec<[f64; 3]> = e.nodes[..4].iter().map(|&n| mesh.coords[n]).collect();
        // u_a . r(corner b)
        let dot = |a: usize, b: usize| {
            let d = u(e.nodes[a]);
            let p = corners[b];
            p[0] * d[1] - p[1] * d[0]
        };
        for b in 0..4 {
            if e.nodes.len() == 4 {
                for a in 0..4 {
                    total += if a == b { v / 10.0 } else { v / 20.0 } * dot(a, b);
                }
            } else {
                for a in 0..4 {
                    if a != b {
                        total -= v / 60.0 * dot(a, b);
                    }
                }
                for (m, &(i, j)) in EDGES.iter().enumerate() {
                    let w = if b == i || b == j { v / 15.0 } else { v / 30.0 };
                    total += w * dot(4 + m, b);
                }
            }
        }
    }
    total
}

/// The same gearbox meshed twice gives the same mesh, node for node (Gmsh on one thread),
/// so an FE run can be repeated.
#[test]
fn the_same_script_gives_the_same_mesh() {
    let settings = FeSettings {
        size: 8e-3,
        contact_size: Some(2e-3),
        ..FeSettings::default()
    };
    let geo = epicycle_fe::FeGeometry::of(&Gearbox::paper_table1(), &settings).unwrap();
    let script = epicycle_fe::gmsh::gearbox_script(&geo, 8e-3, 2e-3, 2).unwrap();
    let meshes: Vec<Mesh> = (0..2)
        .map(|k| {
            let dir =
                std::env::temp_dir().join(format!("epicycle-fe-repeat-{k}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            let m =
                pipeline::mesh_script(&dir, "gearbox", &script).unwrap_or_else(|e| panic!("{e}"));
            let _ = std::fs::remove_dir_all(&dir);
            m
        })
        .collect();
    assert_eq!(meshes[0].node_ids, meshes[1].node_ids);
    assert_eq!(meshes[0].coords, meshes[1].coords);
    assert_eq!(meshes[0].elements.len(), meshes[1].elements.len());
}
