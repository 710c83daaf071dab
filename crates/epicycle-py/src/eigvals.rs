//! The natural frequencies alone, for design sweeps: the eigenvalues of `K a = w^2 M a`
//! without the classification, the energies and the checks of the modal analysis.
//!
//! The solve is the modal analysis's own: the planet-symmetry blocks of
//! `epicycle_core::modal::CyclicSymmetry` when the model has them (tiny blocks, solved by
//! the core's small dense solver), else the dense `generalized_eigh`. What a repeated
//! call needs (the matrices and the symmetry's layout) is built once per gearbox
//! ([`Solver::new`]); a call then only solves. A mode is rigid (0 Hz) under the modal
//! analysis's rule: `w^2 <= 1e-10 max(w^2)` (`ModalOptions::rigid_tolerance`).

use epicycle_core::modal::{self, CyclicSymmetry, ModalOptions};
use epicycle_core::{AnalysisError, Model};
use faer::Mat;

/// The matrices of a model and its symmetry layout, kept for repeated solves.
pub(crate) struct Solver {
    stiffness: Mat<f64>,
    mass: Mat<f64>,
    symmetry: Option<CyclicSymmetry>,
}

impl Solver {
    /// The matrices of `model` (checked finite) and its symmetry layout.
    pub(crate) fn new(model: &Model) -> Result<Solver, AnalysisError> {
        let m = model.checked_matrices()?;
        Ok(Solver {
            stiffness: m.stiffness,
            mass: m.mass,
            symmetry: CyclicSymmetry::of(model),
        })
    }

    /// The natural frequencies in Hz, ascending (rigid-body modes 0).
    pub(crate) fn natural_frequencies_hz(&self) -> Result<Vec<f64>, AnalysisError> {
        let (k, m) = (self.stiffness.as_ref(), self.mass.as_ref());
        let values = match self.symmetry.as_ref().and_then(|s| s.solve(k, m)) {
            Some(e) => e.values,
            None => modal::generalized_eigh(k, m)?.values,
        };
        let tolerance = ModalOptions::default().rigid_tolerance;
        let top = values.iter().fold(0.0f64, |t, v| t.max(*v));
        Ok(values
            .into_iter()
            .map(|w2| {
                if w2 <= tolerance * top {
                    0.0
                } else {
                    w2.sqrt() / std::f64::consts::TAU
                }
            })
            .collect())
    }
}
