//! Modal analysis: natural frequencies, M-normalised modes, their classes, energy
//! shares and participation factors.
//!
//! Modes are normalised so that `Phi^T M Phi = I` and `Phi^T K Phi = diag(omega^2)`; each
//! mode's sign is fixed so that its largest entry is positive (within a repeated group the
//! basis is whatever the solver returned). Frequencies are reported in Hz
//! (`f = omega / 2 pi`).

pub mod classify;
pub mod eigen;
pub mod energy;
pub mod rotating;
pub(crate) mod small;
pub mod symmetric;

use faer::{Mat, MatRef};
use serde::Serialize;

use crate::error::AnalysisError;
use crate::model::{Matrices, Model, ModelKind};

pub use classify::ModeClass;
pub use eigen::{generalized_eigh, GeneralizedEigen};
pub use energy::ComponentShare;
pub use symmetric::CyclicSymmetry;

/// `K a = lambda M a` for the matrices of `model` (or matrices of the same layout, such as
/// a shifted mean stiffness): through the planet-symmetry blocks ([`CyclicSymmetry`]) when
/// the model's layout has them and the matrices verify the symmetry to rounding, otherwise
/// by the dense [`generalized_eigh`]. Either way the result is every eigenvalue, ascending,
/// with M-orthonormal eigenvectors in the model's coordinates.
pub fn model_eigh(
    model: &Model,
    stiffness: MatRef<'_, f64>,
    mass: MatRef<'_, f64>,
) -> Result<GeneralizedEigen, AnalysisError> {
    if let Some(e) = CyclicSymmetry::of(model).and_then(|s| s.solve(stiffness, mass)) {
        return Ok(e);
    }
    generalized_eigh(stiffness, mass)
}

/// Tolerances of the modal analysis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModalOptions {
    /// A mode is rigid when `omega^2 <= rigid_tolerance * max(omega^2)`.
    pub rigid_tolerance: f64,
    /// Two frequencies are one repeated frequency when they differ by at most this
    /// fraction of the larger one.
    pub repeat_tolerance: f64,
}

impl Default for ModalOptions {
    fn default() -> Self {
        ModalOptions {
            rigid_tolerance: 1e-10,
            repeat_tolerance: 1e-6,
        }
    }
}

/// One mode of vibration.
#[derive(Debug, Clone, Serialize)]
pub struct Mode {
    /// Position in ascending frequency order, from 1.
    pub number: usize,
    /// Natural frequency, Hz (0 for rigid-body modes).
    pub frequency_hz: f64,
    /// Eigenvalue `omega^2` as computed, rad²/s² (tiny, possibly negative, for rigid modes).
    pub eigenvalue: f64,
    /// Index of the group of equal frequencies this mode belongs to, from 1.
    pub group: usize,
    /// Number of modes sharing this frequency.
    pub multiplicity: usize,
    /// The mode's class.
    pub class: ModeClass,
    /// A sentence describing the motion.
    pub description: String,
    /// M-normalised shape, one entry per coordinate (rad or m, per unit modal coordinate).
    pub shape: Vec<f64>,
    /// Kinetic and strain energy shares per component.
    pub shares: Vec<ComponentShare>,
    /// Component with the largest kinetic energy share.
    pub dominant_motion: String,
    /// Component with the largest strain energy share (none for rigid-body modes).
    pub dominant_strain: Option<String>,
    /// Participation factor about the shaft axis, `a^T M r` (kg^½ m): `r` a unit rigid
    /// rotation of the whole gearbox.
    pub participation_factor: f64,
    /// Effective mass (inertia) about the shaft axis over the total: `(a^T M r)^2 / r^T M r`.
    pub effective_mass_ratio: f64,
}

impl Mode {
    /// True unless this is a rigid-body mode (which stores no strain energy).
    pub fn strain_is_defined(&self) -> bool {
        self.class != ModeClass::RigidBody
    }

    /// Natural frequency, rad/s.
    pub fn omega(&self) -> f64 {
        self.frequency_hz * std::f64::consts::TAU
    }
}

/// A set of modes sharing one frequency.
#[derive(Debug, Clone, Serialize)]
pub struct ModeGroup {
    /// Group number, from 1.
    pub group: usize,
    /// Frequency, Hz (mean of the members).
    pub frequency_hz: f64,
    /// Numbers of the member modes.
    pub modes: Vec<usize>,
    /// The class.
    pub class: ModeClass,
}

/// Self-checks of the eigen solution.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ModalChecks {
    /// `max_k ||K a_k - omega_k^2 M a_k|| / ((||K|| + omega_k^2 ||M||) ||a_k||)`, Frobenius norms.
    pub relative_residual: f64,
    /// `max |Phi^T M Phi - I|`.
    pub orthonormality_error: f64,
    /// `max |(Phi^T K Phi)_jk| for j != k`, relative to the largest eigenvalue.
    pub stiffness_offdiagonal: f64,
}

/// The result of a modal analysis.
#[derive(Debug, Clone, Serialize)]
pub struct Modes {
    /// The model that ran.
    pub model: ModelKind,
    /// Coordinate names, in the order of the mode shapes.
    pub coordinates: Vec<String>,
    /// Units of the coordinates.
    pub coordinate_units: Vec<&'static str>,
    /// All modes, ascending.
    pub modes: Vec<Mode>,
    /// Groups of equal frequencies.
    pub groups: Vec<ModeGroup>,
    /// Number of rigid-body modes.
    pub rigid_body_modes: usize,
    /// Polar moment of inertia of the whole gearbox about the shaft axis, `r^T M r`, kg m².
    pub axis_inertia: f64,
    /// Sum of the effective-mass ratios (1 when every mode is kept).
    pub effective_mass_sum: f64,
    /// Self-checks.
    pub checks: ModalChecks,
    /// Tolerances used.
    pub options: ModalOptions,
}

impl Modes {
    /// Mode shapes as the columns of a matrix (`Phi`).
    pub fn shape_matrix(&self) -> Mat<f64> {
        let n = self.coordinates.len();
        Mat::from_fn(n, self.modes.len(), |i, k| self.modes[k].shape[i])
    }

    /// The distinct frequencies (one per group), Hz.
    pub fn distinct_frequencies_hz(&self) -> Vec<f64> {
        self.groups.iter().map(|g| g.frequency_hz).collect()
    }
}

fn matvec(a: &Mat<f64>, x: &[f64]) -> Vec<f64> {
    (0..a.nrows())
        .map(|i| (0..a.ncols()).map(|j| a[(i, j)] * x[j]).sum())
        .collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// The largest residual and orthonormality error a solution may have: well-posed gearboxes
/// give 1e-16 to 1e-13; a larger error means the masses and stiffnesses span more orders
/// of magnitude than double precision resolves.
pub const SELF_CHECK_TOLERANCE: f64 = 1e-8;

/// Refuses a solution that double precision could not resolve, naming the check that failed
/// and the extreme mass and stiffness entries.
fn check_conditioning(
    model: &Model,
    eig: &GeneralizedEigen,
    omega: &[f64],
    relative_residual: f64,
    orthonormality_error: f64,
) -> Result<(), AnalysisError> {
    let n = model.dof();
    let finite = eig.values.iter().all(|v| v.is_finite())
        && (0..n).all(|j| (0..n).all(|i| eig.vectors[(i, j)].is_finite()));
    let expected_rigid = model.structural_rigid_body_modes();
    let found_rigid = omega.iter().filter(|&&w| w == 0.0).count();
    let finding = if !finite {
        "the eigenvalues or mode shapes are not finite numbers (they overflow)".to_string()
    } else if relative_residual.is_nan() || relative_residual > SELF_CHECK_TOLERANCE {
        format!(
            "the eigen solution's relative residual is {relative_residual:.2e} (at most {SELF_CHECK_TOLERANCE:e} is accepted)"
        )
    } else if orthonormality_error.is_nan() || orthonormality_error > SELF_CHECK_TOLERANCE {
        format!(
            "the mode shapes' orthonormality error |Phi^T M Phi - I| is {orthonormality_error:.2e} (at most {SELF_CHECK_TOLERANCE:e} is accepted)"
        )
    } else if found_rigid != expected_rigid {
        format!(
            "the solution has {found_rigid} zero frequencies but the model has {expected_rigid} rigid-body mode{} by its structure: frequencies below {:.0e} of the highest cannot be told from zero",
            if expected_rigid == 1 { "" } else { "s" },
            ModalOptions::default().rigid_tolerance.sqrt()
        )
    } else {
        return Ok(());
    };
    Err(AnalysisError::IllConditioned(format!(
        "{finding}. {}",
        model.scale_spread()
    )))
}

/// The error for a mass matrix whose Cholesky factorisation fails at coordinate `pivot`
/// although every mass and inertia is positive (the gearbox's rules): rounding has broken
/// it, so the combination of values is ill-conditioned.
pub(crate) fn mass_broken_by_rounding(model: &Model, pivot: usize) -> AnalysisError {
    AnalysisError::IllConditioned(format!(
        "the mass matrix is not positive definite in double precision (at coordinate {}), although every mass and inertia is positive. {}",
        model.coordinate_name(pivot),
        model.scale_spread()
    ))
}

/// Runs the modal analysis of a model with the default tolerances.
pub fn analyse(model: &Model) -> Result<Modes, AnalysisError> {
    analyse_with(model, &model.checked_matrices()?, ModalOptions::default())
}

/// Runs the modal analysis of a model whose matrices are already assembled.
pub fn analyse_with(
    model: &Model,
    matrices: &Matrices,
    options: ModalOptions,
) -> Result<Modes, AnalysisError> {
    let m = &matrices.mass;
    let k = &matrices.stiffness;
    let eig = model_eigh(model, k.as_ref(), m.as_ref()).map_err(|e| match e {
        // Every mass and inertia of a model is positive (the gearbox's rules), so a mass
        // matrix that fails its Cholesky factorisation is one rounding has broken.
        AnalysisError::MassNotPositiveDefinite { pivot } => mass_broken_by_rounding(model, pivot),
        // The symmetric QR iteration converges for every finite symmetric matrix in exact
        // arithmetic; when it does not, the entries span too many orders of magnitude.
        AnalysisError::EigenNoConvergence { size } => AnalysisError::IllConditioned(format!(
            "the symmetric eigen solver did not converge on the {size} x {size} problem. {}",
            model.scale_spread()
        )),
        other => other,
    })?;
    let n = model.dof();
    let lambda_max = eig.values.iter().cloned().fold(0.0, f64::max);
    let rigid_limit = options.rigid_tolerance * lambda_max;

    // Shapes with a fixed sign: largest entry positive.
    let mut shapes: Vec<Vec<f64>> = (0..n)
        .map(|c| (0..n).map(|i| eig.vectors[(i, c)]).collect())
        .collect();
    for s in &mut shapes {
        let big = s
            .iter()
            .cloned()
            .fold(0.0, |a: f64, b| if b.abs() > a.abs() { b } else { a });
        if big < 0.0 {
            s.iter_mut().for_each(|v| *v = -*v);
        }
    }

    // Checks.
    let mut relative_residual: f64 = 0.0;
    let mut orthonormality_error: f64 = 0.0;
    let mut stiffness_offdiagonal: f64 = 0.0;
    let frob = |a: &Mat<f64>| a.norm_l2();
    let (k_norm, m_norm) = (frob(k), frob(m));
    let m_shapes: Vec<Vec<f64>> = shapes.iter().map(|s| matvec(m, s)).collect();
    let k_shapes: Vec<Vec<f64>> = shapes.iter().map(|s| matvec(k, s)).collect();
    for a in 0..n {
        let lam = eig.values[a];
        let r: Vec<f64> = k_shapes[a]
            .iter()
            .zip(&m_shapes[a])
            .map(|(x, y)| x - lam * y)
            .collect();
        let scale = (k_norm + lam.abs() * m_norm) * norm(&shapes[a]);
        if scale > 0.0 {
            relative_residual = relative_residual.max(norm(&r) / scale);
        }
        for (b, shape_b) in shapes.iter().enumerate() {
            let mab = dot(shape_b, &m_shapes[a]);
            let target = if a == b { 1.0 } else { 0.0 };
            orthonormality_error = orthonormality_error.max((mab - target).abs());
            if a != b && lambda_max > 0.0 {
                stiffness_offdiagonal =
                    stiffness_offdiagonal.max(dot(shape_b, &k_shapes[a]).abs() / lambda_max);
            }
        }
    }

    let omega: Vec<f64> = eig
        .values
        .iter()
        .map(|&l| if l <= rigid_limit { 0.0 } else { l.sqrt() })
        .collect();
    check_conditioning(model, &eig, &omega, relative_residual, orthonormality_error)?;

    // Groups of equal frequencies.
    let mut group_of = vec![0usize; n];
    let mut groups_idx: Vec<Vec<usize>> = Vec::new();
    for a in 0..n {
        let joins = a > 0 && {
            let prev = omega[a - 1];
            (omega[a] == 0.0 && prev == 0.0)
                || (prev > 0.0 && (omega[a] - prev).abs() <= options.repeat_tolerance * omega[a])
        };
        if !joins {
            groups_idx.push(Vec::new());
        }
        groups_idx.last_mut().unwrap().push(a);
        group_of[a] = groups_idx.len() - 1;
    }

    let r = &model.axis_rotation;
    let m_r = matvec(m, r);
    let axis_inertia = dot(r, &m_r);
    let kinds = classify::Classifier::new(model, m);

    let mut modes = Vec::with_capacity(n);
    for a in 0..n {
        let g = &groups_idx[group_of[a]];
        let rigid = omega[a] == 0.0;
        let (class, description) = kinds.classify(&shapes, g, rigid, model);
        let shares = energy::shares(model, &shapes[a], rigid);
        let dominant_motion = shares
            .iter()
            .max_by(|x, y| x.kinetic.total_cmp(&y.kinetic))
            .map(|s| s.component.clone())
            .unwrap_or_default();
        let dominant_strain = if rigid {
            None
        } else {
            shares
                .iter()
                .filter_map(|s| s.strain.map(|v| (v, s)))
                .max_by(|x, y| x.0.total_cmp(&y.0))
                .map(|(_, s)| s.component.clone())
        };
        let gamma = dot(&shapes[a], &m_r);
        modes.push(Mode {
            number: a + 1,
            frequency_hz: omega[a] / std::f64::consts::TAU,
            eigenvalue: eig.values[a],
            group: group_of[a] + 1,
            multiplicity: g.len(),
            class,
            description,
            shape: shapes[a].clone(),
            shares,
            dominant_motion,
            dominant_strain,
            participation_factor: gamma,
            effective_mass_ratio: if axis_inertia > 0.0 {
                gamma * gamma / axis_inertia
            } else {
                0.0
            },
        });
    }
    let groups = groups_idx
        .iter()
        .enumerate()
        .map(|(i, g)| ModeGroup {
            group: i + 1,
            frequency_hz: g.iter().map(|&a| modes[a].frequency_hz).sum::<f64>() / g.len() as f64,
            modes: g.iter().map(|&a| a + 1).collect(),
            class: modes[g[0]].class,
        })
        .collect();
    let effective_mass_sum = modes.iter().map(|m| m.effective_mass_ratio).sum();
    let rigid_body_modes = omega.iter().filter(|&&w| w == 0.0).count();
    Ok(Modes {
        model: model.kind,
        coordinates: model.coordinates.iter().map(|c| c.name.clone()).collect(),
        coordinate_units: model.coordinates.iter().map(|c| c.unit()).collect(),
        modes,
        groups,
        rigid_body_modes,
        axis_inertia,
        effective_mass_sum,
        checks: ModalChecks {
            relative_residual,
            orthonormality_error,
            stiffness_offdiagonal,
        },
        options,
    })
}
