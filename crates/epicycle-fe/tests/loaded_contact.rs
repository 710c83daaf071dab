//! The whole gearbox (the paper's Table 1, made consistent) on the coarse mesh with loaded
//! frictionless contact between the teeth (`ContactModel::Loaded`) against the same mesh
//! with bonded teeth, checked from outside the contact model: the static state's torque
//! balance from CalculiX's own reactions, the torque passing through the ring meshes, and
//! the torsional mode against the bonded model and the lumped model of the same geometry.
//!
//! Needs `gmsh` and `ccx` (Debian packages `gmsh`, `calculix-ccx`); fails without them.

use epicycle_core::Gearbox;
use epicycle_fe::pipeline;
use epicycle_fe::{ContactModel, FeSettings};

fn run(contact: ContactModel, ring_tip_shortening: Option<f64>, name: &str) -> pipeline::FeReport {
    let dir = std::env::temp_dir().join(format!("epicycle-fe-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let settings = FeSettings {
        modes: 4,
        size: 8e-3,
        contact_size: Some(2e-3),
        contact,
        ring_tip_shortening,
        ..FeSettings::default()
    };
    let progress = |m: &str| eprintln!("{name}: {m}");
    let report = pipeline::run(
        &Gearbox::paper_table1(),
        epicycle_core::ModelKind::Paper,
        &settings,
        &dir,
        &progress,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    println!("{}", report.table("paper"));
    let _ = std::fs::remove_dir_all(&dir);
    report
}

#[test]
fn loaded_contact_carries_the_torque_and_softens_the_bonded_mode() {
    let loaded = run(ContactModel::LOADED_DEFAULT, None, "loaded");
    // The ring's tip is shortened to clear the planet's form circle (the paper's set reaches
    // 110 um below it), so that no tip touches a fillet; the unloaded flanks have backlash.
    let tip = loaded.geometry.ring_tip_shortening;
    assert!(tip > 0.0 && tip < 0.2, "{tip}");
    assert_eq!(loaded.geometry.backlash, 0.04);
    let state = loaded.loaded.as_ref().expect("the loaded state");
    // Six contact pairs (three planets, two meshes each), every one with faces on both
    // sides; the pins stay bonded.
    assert_eq!(state.pairs.len(), 6);
    assert!(
        state
            .pairs
            .iter()
            .all(|p| p.slave_faces > 0 && p.master_faces > 0),
        "{:?}",
        state.pairs
    );
    assert_eq!(loaded.ties.len(), 3);
    // The sweep rises. (The torque the second run reaches at the interpolated rotation is
    // reported, not pinned: CalculiX's contact state at one rotation depends on the
    // increments that led there, by up to a third of the torque here; docs/fe.md.)
    println!(
        "sweep {:?}; torque {:.3} N m (asked {}); ring {:.3}, carrier {:.3} N m",
        state.sweep,
        state.torque,
        state.torque_target,
        state.support_torques[0],
        state.support_torques[1]
    );
    assert_eq!(state.sweep.len(), pipeline::SWEEP_STEPS);
    assert!(state.sweep.windows(2).all(|w| w[1].1 > w[0].1), "{state:?}");
    assert!(state.torque > 0.0, "{state:?}");
    // The static state balances: the moments of the reactions at the sun bore, the ring's
    // outer surface and the carrier bore sum to zero. CalculiX stops iterating when the
    // force residual is 0.5 % of the mean force, which the moments of the large ring and
    // carrier reactions carry: 2 % of the largest of the three is allowed.
    let torques = [
        state.torque,
        state.support_torques[0],
        state.support_torques[1],
    ];
    let sum: f64 = torques.iter().sum();
    let largest = torques.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    assert!(sum.abs() < 0.02 * largest, "imbalance {sum} N m: {state:?}");
    // The torque passes through the ring-planet contacts: with the carrier held the planets
    // are idlers, the ring's support holds it against turning with the planets (the same
    // sense as the sun's drive), and the carrier's takes the difference.
    assert!(
        state.support_torques[0] > 0.5 * state.torque && state.support_torques[1] < 0.0,
        "the ring and carrier reactions: {state:?}"
    );

    // The torsional mode: rigid-body motions describe it, the lumped model has the same
    // shape, and it lies below the bonded model's on the same geometry and mesh sizes
    // (bonding welds a band of both flanks, loaded contact touches the loaded flank only).
    let bonded = run(ContactModel::Bonded, Some(tip), "bonded");
    assert_eq!(bonded.geometry.backlash, 0.0);
    let (l1, b1) = (&loaded.comparison.rows[0], &bonded.comparison.rows[0]);
    assert!(l1.rigid_fraction > 0.9, "{l1:?}");
    let ml = l1.geometry_match.as_ref().expect("a PE lumped match");
    let mb = b1.geometry_match.as_ref().expect("a PE lumped match");
    // Both are the lumped model's first mode, its torsional one. (The loaded mode's MAC was
    // 0.79 to 0.82 on three Gmsh meshes of these sizes, the bonded one's 0.88 to 0.89:
    // Gmsh meshes on two threads and does not repeat a mesh exactly.)
    assert!(ml.mac > 0.7 && mb.mac > 0.8, "{ml:?} {mb:?}");
    assert_eq!((ml.lumped_mode, mb.lumped_mode), (1, 1));
    println!(
        "torsional mode: loaded {:.1} Hz ({:+.1} % against the PE lumped model), bonded {:.1} Hz ({:+.1} %)",
        l1.frequency_hz, ml.difference_percent, b1.frequency_hz, mb.difference_percent
    );
    assert!(l1.frequency_hz < b1.frequency_hz, "{l1:?} {b1:?}");
    // docs/fe.md: the gap to the lumped model falls to less than half the bonded one.
    assert!(
        ml.difference_percent.abs() < 0.5 * mb.difference_percent.abs(),
        "{ml:?} {mb:?}"
    );
}
