//! The natural frequencies alone, for design sweeps: the eigenvalues of `K a = w^2 M a`
//! without the eigenvectors, the classification and the checks of the modal analysis.
//!
//! The problem is reduced as in `epicycle_core::modal::eigen::generalized_eigh` (Cholesky
//! factor `M = L L^T`, `C = L^-1 K L^-T`, symmetrised) and `C`'s eigenvalues are computed
//! by faer's self-adjoint solver without vectors. A mode is rigid (0 Hz) under the modal
//! analysis's rule: `w^2 <= 1e-10 max(w^2)` (`ModalOptions::rigid_tolerance`).
//!
//! This belongs in `epicycle-core` (`modal`, beside `generalized_eigh`); it lives here
//! until the core takes it, to leave the core's files alone.

use epicycle_core::AnalysisError;
use faer::{Mat, Side};

/// The rigid-mode tolerance of the modal analysis (`ModalOptions::default()`).
const RIGID_TOLERANCE: f64 = 1e-10;

/// The natural frequencies in Hz, ascending, of the stiffness and mass matrices (SI).
pub(crate) fn natural_frequencies_hz(
    stiffness: &Mat<f64>,
    mass: &Mat<f64>,
) -> Result<Vec<f64>, AnalysisError> {
    let n = mass.nrows();
    let finite = |m: &Mat<f64>| (0..n).all(|j| (0..n).all(|i| m[(i, j)].is_finite()));
    if !finite(mass) || !finite(stiffness) {
        return Err(AnalysisError::IllConditioned(
            "the model's matrices are not finite".into(),
        ));
    }
    let llt = mass
        .llt(Side::Lower)
        .map_err(|_| AnalysisError::MassNotPositiveDefinite { pivot: 0 })?;
    let l = llt.L();
    let mut x = stiffness.to_owned();
    l.solve_lower_triangular_in_place(x.as_mut());
    let mut c = x.transpose().to_owned();
    l.solve_lower_triangular_in_place(c.as_mut());
    for i in 0..n {
        for j in 0..i {
            let v = 0.5 * (c[(i, j)] + c[(j, i)]);
            c[(i, j)] = v;
            c[(j, i)] = v;
        }
    }
    let mut values = c
        .self_adjoint_eigenvalues(Side::Lower)
        .map_err(|_| AnalysisError::EigenNoConvergence { size: n })?;
    values.sort_by(f64::total_cmp);
    let top = values.iter().fold(0.0f64, |m, v| m.max(*v));
    Ok(values
        .into_iter()
        .map(|w2| {
            if w2 <= RIGID_TOLERANCE * top {
                0.0
            } else {
                w2.sqrt() / std::f64::consts::TAU
            }
        })
        .collect())
}
