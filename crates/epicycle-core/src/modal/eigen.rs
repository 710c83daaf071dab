//! The generalized symmetric-definite eigenproblem `K a = lambda M a`.
//!
//! faer has no generalized symmetric solver, so the problem is reduced to a standard
//! one by the Cholesky factor of M: with `M = L L^T`, `C = L^-1 K L^-T` is symmetric with
//! the same eigenvalues, and `a = L^-T v` for its eigenvectors `v`. The vectors that come
//! out satisfy `A^T M A = I` up to rounding.

use faer::linalg::solvers::Llt;
use faer::{Mat, MatRef, Side};

use crate::error::AnalysisError;

/// Eigenvalues (ascending) and M-orthonormal eigenvectors (columns) of `K a = lambda M a`.
#[derive(Debug, Clone)]
pub struct GeneralizedEigen {
    /// Eigenvalues `lambda = omega^2`, ascending, rad²/s².
    pub values: Vec<f64>,
    /// Eigenvectors as columns, `A^T M A = I`.
    pub vectors: Mat<f64>,
}

fn check_finite(a: MatRef<'_, f64>, matrix: &'static str) -> Result<(), AnalysisError> {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            if !a[(i, j)].is_finite() {
                return Err(AnalysisError::NonFinite {
                    matrix,
                    row: i,
                    col: j,
                });
            }
        }
    }
    Ok(())
}

/// The Cholesky factor `M = L L^T` of a mass matrix, refused with the first non-positive
/// pivot when M is not positive definite.
pub(crate) fn mass_factor(mass: MatRef<'_, f64>) -> Result<Llt<f64>, AnalysisError> {
    mass.llt(Side::Lower).map_err(|_| {
        // Find the first non-positive pivot for the message.
        let pivot = (0..mass.nrows())
            .find(|&k| {
                let sub = mass.submatrix(0, 0, k + 1, k + 1);
                sub.llt(Side::Lower).is_err()
            })
            .unwrap_or(0);
        AnalysisError::MassNotPositiveDefinite { pivot }
    })
}

/// `L^-1 A L^-T` for a lower-triangular `L` and any square `A`: `X = L^-1 A`, then
/// `Y = L^-1 X^T = L^-1 A^T L^-T`, whose transpose it is.
pub(crate) fn congruence(l: MatRef<'_, f64>, a: MatRef<'_, f64>) -> Mat<f64> {
    let mut x = a.to_owned();
    l.solve_lower_triangular_in_place(x.as_mut());
    let mut y = x.transpose().to_owned();
    l.solve_lower_triangular_in_place(y.as_mut());
    y.transpose().to_owned()
}

/// Solves `K a = lambda M a` for symmetric K and symmetric positive definite M.
pub fn generalized_eigh(
    stiffness: MatRef<'_, f64>,
    mass: MatRef<'_, f64>,
) -> Result<GeneralizedEigen, AnalysisError> {
    let n = mass.nrows();
    check_finite(mass, "mass")?;
    check_finite(stiffness, "stiffness")?;
    let llt = mass_factor(mass)?;
    let l = llt.L();
    let mut c = congruence(l, stiffness);
    // Symmetrize against rounding.
    for i in 0..n {
        for j in 0..i {
            let v = 0.5 * (c[(i, j)] + c[(j, i)]);
            c[(i, j)] = v;
            c[(j, i)] = v;
        }
    }
    let evd = c
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| AnalysisError::EigenNoConvergence { size: n })?;
    let values: Vec<f64> = (0..n).map(|i| evd.S()[i]).collect();
    let mut vectors = evd.U().to_owned();
    l.transpose()
        .solve_upper_triangular_in_place(vectors.as_mut());
    Ok(GeneralizedEigen { values, vectors })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_dof_chain_matches_closed_form() {
        // m1 = m2 = m, springs k (ground-m1) and k (m1-m2):
        // omega^2 = (3 -+ sqrt 5) / 2 * k / m.
        let (m, k) = (2.0, 800.0);
        let mass = Mat::from_fn(2, 2, |i, j| if i == j { m } else { 0.0 });
        let stiff = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 0) => 2.0 * k,
            (1, 1) => k,
            _ => -k,
        });
        let e = generalized_eigh(stiff.as_ref(), mass.as_ref()).unwrap();
        let s5 = 5f64.sqrt();
        let expect = [(3.0 - s5) / 2.0 * k / m, (3.0 + s5) / 2.0 * k / m];
        for (got, want) in e.values.iter().zip(expect) {
            assert!((got - want).abs() < 1e-12 * want, "{got} vs {want}");
        }
    }

    #[test]
    fn non_positive_mass_is_an_error_naming_the_pivot() {
        let mass = Mat::from_fn(3, 3, |i, j| if i == j { [1.0, 2.0, 0.0][i] } else { 0.0 });
        let stiff = Mat::<f64>::identity(3, 3);
        match generalized_eigh(stiff.as_ref(), mass.as_ref()) {
            Err(AnalysisError::MassNotPositiveDefinite { pivot }) => assert_eq!(pivot, 2),
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn nan_is_reported() {
        let mass = Mat::<f64>::identity(2, 2);
        let mut stiff = Mat::<f64>::identity(2, 2);
        stiff[(1, 0)] = f64::NAN;
        assert!(matches!(
            generalized_eigh(stiff.as_ref(), mass.as_ref()),
            Err(AnalysisError::NonFinite {
                matrix: "stiffness",
                row: 1,
                col: 0
            })
        ));
    }
}
