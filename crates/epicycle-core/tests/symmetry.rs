//! The planet-symmetry split of the eigen solve against the dense solver: same
//! eigenvalues, same eigenspaces (also of the repeated frequencies), M-orthonormal vectors
//! with small residuals; and the fall-back when the symmetry does not hold.

mod common;
use common::Case;

use epicycle_core::gearbox::Gearbox;
use epicycle_core::modal::{self, CyclicSymmetry, GeneralizedEigen};
use epicycle_core::{Model, ModelKind};
use faer::Mat;

fn with(mut g: Case, kind: ModelKind, planets: usize) -> Case {
    g.a.model = kind;
    g.planet_angles = Gearbox::equally_spaced(planets);
    g
}

/// Every case the split must handle: `(label, gearbox)`.
fn cases() -> Vec<(String, Case)> {
    let mut out = Vec::new();
    for n in [3, 4, 5] {
        out.push((
            format!("paper n={n}"),
            with(common::paper(), ModelKind::Paper, n),
        ));
        out.push((
            format!("paper-consistent n={n}"),
            with(common::paper(), ModelKind::PaperConsistent, n),
        ));
        out.push((
            format!("torsional n={n}"),
            with(common::paper(), ModelKind::Torsional, n),
        ));
        out.push((format!("planar N={n}"), common::lin_parker(n)));
    }
    // Two planets (the k = N/2 class carries the central translations) and six (two
    // complex planet-only classes and a real one).
    out.push(("planar N=2".into(), common::lin_parker(2)));
    out.push(("planar N=6".into(), common::lin_parker(6)));
    out.push((
        "paper n=6".into(),
        with(common::paper(), ModelKind::Paper, 6),
    ));
    out
}

fn max_abs(a: &Mat<f64>) -> f64 {
    let mut m: f64 = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            m = m.max(a[(i, j)].abs());
        }
    }
    m
}

/// Compares the split solution with the dense one.
fn compare(label: &str, k: &Mat<f64>, m: &Mat<f64>, ours: &GeneralizedEigen) {
    let dense = modal::generalized_eigh(k.as_ref(), m.as_ref()).unwrap();
    let n = k.nrows();
    assert_eq!(ours.values.len(), n, "{label}");
    assert_eq!(ours.vectors.ncols(), n, "{label}");
    let lmax = dense.values.iter().cloned().fold(0.0, f64::max);
    // Eigenvalues ascending and equal to 1e-10 relative; rigid-body eigenvalues (rounding
    // noise around 0) relative to the largest, as the bench compares them with scipy's.
    for w in ours.values.windows(2) {
        assert!(w[0] <= w[1], "{label}: not ascending {w:?}");
    }
    for (a, b) in ours.values.iter().zip(&dense.values) {
        let scale = if b.abs() > 1e-10 * lmax {
            b.abs()
        } else {
            lmax
        };
        assert!(
            (a - b).abs() <= 1e-10 * scale,
            "{label}: eigenvalue {a} vs dense {b}"
        );
    }
    // M-orthonormality and residuals.
    let x = &ours.vectors;
    let g = x.transpose() * m * x;
    let eye = Mat::<f64>::identity(n, n);
    let orth = max_abs(&(&g - &eye));
    assert!(orth < 1e-12, "{label}: X^T M X - I = {orth:e}");
    let (kn, mn) = (k.norm_l2(), m.norm_l2());
    for c in 0..n {
        let xc = x.col(c).to_owned();
        let r = k * &xc - m * &xc * faer::Scale(ours.values[c]);
        let rel = r.norm_l2() / ((kn + ours.values[c].abs() * mn) * xc.norm_l2());
        assert!(rel < 1e-13, "{label}: residual of mode {c}: {rel:e}");
    }
    // Eigenspaces: groups of equal eigenvalues (from the dense solve) span the same
    // subspace, i.e. the same X_g X_g^T.
    let mut start = 0;
    while start < n {
        let mut end = start + 1;
        let scale = |v: f64| v.abs().max(1e-10 * lmax);
        while end < n
            && (dense.values[end] - dense.values[start]).abs() <= 1e-9 * scale(dense.values[start])
        {
            end += 1;
        }
        let proj = |e: &GeneralizedEigen| {
            let xg = e.vectors.subcols(start, end - start);
            xg * xg.transpose()
        };
        let (pd, ps) = (proj(&dense), proj(ours));
        let diff = max_abs(&(&pd - &ps)) / max_abs(&pd);
        assert!(
            diff < 1e-8,
            "{label}: eigenspace of modes {start}..{end} differs by {diff:e}"
        );
        start = end;
    }
}

#[test]
fn split_solve_agrees_with_the_dense_solver() {
    for (label, g) in cases() {
        let model = Model::new(&g, g.a.model);
        let mats = model.matrices();
        let sym = CyclicSymmetry::of(&model).unwrap_or_else(|| panic!("{label}: no layout"));
        let ours = sym
            .solve(mats.stiffness.as_ref(), mats.mass.as_ref())
            .unwrap_or_else(|| panic!("{label}: symmetry not verified"));
        compare(&label, &mats.stiffness, &mats.mass, &ours);
        // What the modal analysis uses is the split.
        let used = modal::model_eigh(&model, mats.stiffness.as_ref(), mats.mass.as_ref()).unwrap();
        assert_eq!(used.values, ours.values, "{label}");
    }
}

#[test]
fn block_structure_of_the_planar_model() {
    // N = 5: k = 0 (3 central rotations + 3 planet coordinates), k = 1 (3 central
    // translation pairs + 3, complex), k = 2 (planets only, complex: the planet modes of
    // multiplicity N - 3 = 2).
    let sym = CyclicSymmetry::of(&common::lin_parker(5).model()).unwrap();
    assert_eq!(
        sym.blocks(),
        vec![(0, 6, false), (1, 6, true), (2, 3, true)]
    );
    // N = 4: the k = 2 = N/2 class is real (multiplicity 1).
    let sym = CyclicSymmetry::of(&common::lin_parker(4).model()).unwrap();
    assert_eq!(
        sym.blocks(),
        vec![(0, 6, false), (1, 6, true), (2, 3, false)]
    );
    // The paper model, 3 planets: 5 and 3 (twice).
    let sym = CyclicSymmetry::of(&common::paper().model()).unwrap();
    assert_eq!(sym.blocks(), vec![(0, 5, false), (1, 3, true)]);
}

#[test]
fn unequally_spaced_planets_fall_back_in_the_planar_model() {
    let mut g = common::lin_parker(4);
    g.planet_angles = vec![0.0, 1.5, 3.2, 4.6];
    let model = Model::new(&g, g.a.model);
    let mats = model.matrices();
    let sym = CyclicSymmetry::of(&model).expect("the layout is still cyclic");
    assert!(!sym.commutes(mats.stiffness.as_ref()));
    assert!(sym
        .solve(mats.stiffness.as_ref(), mats.mass.as_ref())
        .is_none());
    // The modal analysis still runs, on the dense solver.
    let used = modal::model_eigh(&model, mats.stiffness.as_ref(), mats.mass.as_ref()).unwrap();
    let dense = modal::generalized_eigh(mats.stiffness.as_ref(), mats.mass.as_ref()).unwrap();
    assert_eq!(used.values, dense.values);
}

#[test]
fn paper_model_does_not_depend_on_the_spacing() {
    // K and M of the paper model do not contain the planet angles: the split is exact for
    // any spacing, and it must agree with the dense solver there too.
    let mut g = common::paper();
    g.planet_angles = vec![0.0, 1.9, 4.4];
    let model = Model::new(&g, g.a.model);
    let mats = model.matrices();
    let sym = CyclicSymmetry::of(&model).unwrap();
    let ours = sym
        .solve(mats.stiffness.as_ref(), mats.mass.as_ref())
        .expect("paper model is symmetric at any spacing");
    compare("paper, unequal spacing", &mats.stiffness, &mats.mass, &ours);
}

#[test]
fn a_different_planet_breaks_the_symmetry() {
    for g in [common::paper(), common::lin_parker(3)] {
        let model = Model::new(&g, g.a.model);
        let mut mats = model.matrices();
        // Stiffen one planet coordinate of the last planet by 1e-9: far above rounding.
        let last = model.dof() - 1;
        mats.stiffness[(last, last)] *= 1.0 + 1e-9;
        let sym = CyclicSymmetry::of(&model).unwrap();
        assert!(sym
            .solve(mats.stiffness.as_ref(), mats.mass.as_ref())
            .is_none());
        let mut mats = model.matrices();
        mats.mass[(last, last)] *= 1.0 + 1e-9;
        assert!(sym
            .solve(mats.stiffness.as_ref(), mats.mass.as_ref())
            .is_none());
        // Non-finite entries are refused (the dense solver reports them).
        let mut mats = model.matrices();
        mats.stiffness[(0, 0)] = f64::NAN;
        assert!(sym
            .solve(mats.stiffness.as_ref(), mats.mass.as_ref())
            .is_none());
    }
}

#[test]
fn an_asymmetric_or_coupling_change_is_refused() {
    for g in [common::paper(), common::lin_parker(5)] {
        let model = Model::new(&g, g.a.model);
        let sym = CyclicSymmetry::of(&model).unwrap();
        let last = model.dof() - 1;
        // One triangle only: K is no longer symmetric.
        let mut mats = model.matrices();
        let v = mats.stiffness[(last, 0)];
        mats.stiffness[(last, 0)] = v + 1e-6 * mats.stiffness[(last, last)].abs();
        assert!(sym
            .solve(mats.stiffness.as_ref(), mats.mass.as_ref())
            .is_none());
        // Both triangles: symmetric, but the last planet couples to the first central
        // coordinate differently from the others.
        mats.stiffness[(0, last)] = mats.stiffness[(last, 0)];
        assert!(sym
            .solve(mats.stiffness.as_ref(), mats.mass.as_ref())
            .is_none());
    }
}

#[test]
fn another_coordinate_order_goes_to_the_dense_solver() {
    // The planar model with its coordinates reversed: the same gearbox, but not the
    // crate's layout, so no split; the modal analysis gives the same frequencies.
    let model = common::lin_parker(4).model();
    let mats = model.matrices();
    let n = model.dof();
    let mut reversed = model.clone();
    reversed.coordinates.reverse();
    reversed.axis_rotation.reverse();
    assert!(CyclicSymmetry::of(&reversed).is_none());
    let k = Mat::from_fn(n, n, |i, j| mats.stiffness[(n - 1 - i, n - 1 - j)]);
    let m = Mat::from_fn(n, n, |i, j| mats.mass[(n - 1 - i, n - 1 - j)]);
    let used = modal::model_eigh(&reversed, k.as_ref(), m.as_ref()).unwrap();
    let split = modal::model_eigh(&model, mats.stiffness.as_ref(), mats.mass.as_ref()).unwrap();
    // Relative for the elastic modes; the rigid one is rounding noise of the largest.
    let largest = split.values[n - 1];
    for (a, b) in used.values.iter().zip(&split.values) {
        assert!(
            (a - b).abs() <= 1e-9 * b.abs() + 1e-12 * largest,
            "{a} vs {b}"
        );
    }
}

#[test]
fn one_planet_has_no_split() {
    let g = with(common::paper(), ModelKind::Paper, 1);
    assert!(CyclicSymmetry::of(&Model::new(&g, g.a.model)).is_none());
}
