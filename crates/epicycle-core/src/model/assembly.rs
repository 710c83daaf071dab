//! The one assembly: energy terms to M, K0 and Kv.

use faer::Mat;

use super::{EnergyKind, Model};

/// The matrices of `M q'' + K(t) q = 0`, `K(t) = K0 + eps f(t) Kv`.
#[derive(Debug, Clone)]
pub struct Matrices {
    /// Mass matrix, from the kinetic terms: `M = sum m a a^T`.
    pub mass: Mat<f64>,
    /// Mean stiffness matrix, from the strain terms: `K0 = sum k e e^T`.
    pub stiffness: Mat<f64>,
    /// The mesh part of K0 (the terms whose stiffness varies in time): `Kv`.
    pub mesh_stiffness: Mat<f64>,
}

/// Adds `c v v^T` to `a` for a sparse vector `v`.
fn add_outer(a: &mut Mat<f64>, c: f64, v: &[(usize, f64)]) {
    for &(i, vi) in v {
        for &(j, vj) in v {
            a[(i, j)] += c * vi * vj;
        }
    }
}

/// Assembles M, K0 and Kv from the model's energy terms.
pub fn assemble(model: &Model) -> Matrices {
    let n = model.dof();
    let mut mass = Mat::zeros(n, n);
    let mut stiffness = Mat::zeros(n, n);
    let mut mesh_stiffness = Mat::zeros(n, n);
    for term in &model.terms {
        let c = term.coefficient.eval(&model.symbols);
        let v = model.numeric_form(term);
        match term.kind {
            EnergyKind::Kinetic => add_outer(&mut mass, c, &v),
            EnergyKind::Strain => {
                add_outer(&mut stiffness, c, &v);
                if term.component.is_mesh() {
                    add_outer(&mut mesh_stiffness, c, &v);
                }
            }
        }
    }
    Matrices {
        mass,
        stiffness,
        mesh_stiffness,
    }
}

/// The matrices a turning carrier adds, per unit carrier speed `Omega` (rad/s): in the
/// carrier's frame `M q'' + Omega G q' + (K0 - Omega^2 K_Omega) q = 0`.
#[derive(Debug, Clone)]
pub struct RotatingMatrices {
    /// Gyroscopic (Coriolis) matrix `G`, skew-symmetric, kg:
    /// `sum 2 m (a_t a_r^T - a_r a_t^T)` over the translating bodies.
    pub gyroscopic: Mat<f64>,
    /// Centripetal softening `K_Omega`, symmetric positive semi-definite, kg:
    /// `sum m (c_r c_r^T + c_t c_t^T)` over the bodies' centripetal forms.
    pub centripetal: Mat<f64>,
}

/// Assembles `G` and `K_Omega` from the model's translations ([`super::Translation`]).
pub fn assemble_rotating(model: &Model) -> RotatingMatrices {
    let n = model.dof();
    let mut gyroscopic = Mat::zeros(n, n);
    let mut centripetal = Mat::zeros(n, n);
    for t in &model.translations {
        let m = t.mass.eval(&model.symbols);
        let radial = model.numeric(&t.radial);
        let tangential = model.numeric(&t.tangential);
        for &(i, ti) in &tangential {
            for &(j, rj) in &radial {
                gyroscopic[(i, j)] += 2.0 * m * ti * rj;
                gyroscopic[(j, i)] -= 2.0 * m * ti * rj;
            }
        }
        for form in &t.centripetal {
            add_outer(&mut centripetal, m, &model.numeric(form));
        }
    }
    RotatingMatrices {
        gyroscopic,
        centripetal,
    }
}
