//! Inputs that are valid one by one but that double precision cannot resolve together: the
//! modal analysis refuses them with an ill-conditioning error that says which self-check
//! failed and where the extreme values are, instead of returning NaN or spurious modes.

mod common;
use common::Case;

use epicycle_core::gearbox::{MeshStiffness, Support};
use epicycle_core::{modal, AnalysisError, Model, ModelKind};

fn ill_conditioned(g: &Case) -> String {
    match modal::analyse(&Model::new(g, g.a.model)) {
        Err(AnalysisError::IllConditioned(m)) => m,
        Err(e) => panic!("expected an ill-conditioning error, got {e}"),
        Ok(m) => panic!(
            "expected an ill-conditioning error, got {} modes, {} rigid, checks {:?}",
            m.modes.len(),
            m.rigid_body_modes,
            m.checks
        ),
    }
}

#[test]
fn a_tiny_planet_mass_overflows_the_eigenvalues_and_is_named() {
    let mut g = common::paper();
    g.planet.mass = 1e-300;
    let m = ill_conditioned(&g);
    assert!(m.contains("not finite"), "{m}");
    assert!(m.contains("1.000e-300 (planet 1"), "{m}");
}

#[test]
fn a_tiny_planet_inertia_fails_the_residual_check() {
    let mut g = common::paper();
    g.planet.inertia = 1e-300;
    let m = ill_conditioned(&g);
    assert!(m.contains("planet 1 rotation"), "{m}");
}

#[test]
fn a_huge_mesh_stiffness_is_refused_not_turned_into_rigid_body_modes() {
    for k in [1e300, 1e308] {
        let mut g = common::paper();
        g.sun_planet_mesh = MeshStiffness::direct(k);
        let m = ill_conditioned(&g);
        assert!(m.contains("sun-planet mesh"), "{k}: {m}");
    }
    // Twelve orders of magnitude between the meshes and the bearings: the lowest modes
    // fall below the rigid-body tolerance and the count no longer matches the structure.
    let mut g = common::paper();
    g.sun_planet_mesh = MeshStiffness::direct(1e24);
    g.ring_planet_mesh = MeshStiffness::direct(1e24);
    let m = ill_conditioned(&g);
    assert!(m.contains("rigid-body mode"), "{m}");
}

#[test]
fn a_huge_planet_mass_fails_the_orthonormality_check() {
    let mut g = common::paper();
    g.planet.mass = 1e308;
    let m = ill_conditioned(&g);
    assert!(m.contains("orthonormality"), "{m}");
}

#[test]
fn the_structural_rigid_body_count_matches_every_model_on_valid_gearboxes() {
    for kind in ModelKind::ALL {
        let mut g = if kind == ModelKind::Planar {
            common::lin_parker(3)
        } else {
            common::paper()
        };
        g.a.model = kind;
        let model = Model::new(&g, g.a.model);
        let modes = modal::analyse(&model).expect("a valid gearbox resolves");
        assert_eq!(
            modes.rigid_body_modes,
            model.structural_rigid_body_modes(),
            "{kind}"
        );
    }
    // The planar model: Lin & Parker's supports leave one rigid rotation; without any
    // support more motions are free, and the rank of the strain forms and the eigen
    // solution (two independent counts) agree on how many.
    let mut g = common::lin_parker(4);
    assert_eq!(Model::new(&g, g.a.model).structural_rigid_body_modes(), 1);
    g.ring_support = Support::default();
    g.sun_support = Support::default();
    g.carrier_support = Support::default();
    let model = Model::new(&g, g.a.model);
    let modes = modal::analyse(&model).unwrap();
    assert!(model.structural_rigid_body_modes() > 1);
    assert_eq!(modes.rigid_body_modes, model.structural_rigid_body_modes());
}

#[test]
fn a_mass_matrix_broken_by_rounding_is_ill_conditioned_not_a_negative_mass() {
    for inertia in [1e-308, 5e-324] {
        let mut g = common::paper();
        g.carrier.inertia = inertia;
        let m = ill_conditioned(&g);
        assert!(
            m.contains("not positive definite in double precision"),
            "{m}"
        );
        assert!(m.contains("carrier rotation"), "{m}");
    }
}
