//! Planet-bearing clearance in the time integration: each planet's centre is free within a
//! radius `c` of its pin's centre, and beyond it the bearing's two springs act on the
//! deflection past the clearance, along the deflection
//! ([`crate::response::nonlinear::clearance_law`], the same law as the contact analysis).
//!
//! The stiffness matrix keeps the bearings' linear springs; what the clearance takes away
//! from them, `g(d) = k d - f(d)` (`k d min(1, c / r)` per direction, `r = |d|`), is a
//! force on the right-hand side. Each Newmark step is solved by fixed-point iteration on
//! that force at the step's end: the step's map from force to displacement is
//! `(K + 4 M / h^2 + 2 C / h)^-1`, and `g` changes by at most `k` per unit deflection, so
//! the iteration contracts by about `k h^2 / (4 m)` (a bearing's stiffness against the
//! planet's mass over the step), a few hundredths at the usual steps. It reuses the step's
//! factorisation; a step that does not converge is an error that asks for a shorter step.
//!
//! The static start is the equilibrium with the clearance: each planet pressed onto its
//! pin along its bearing force. Its first guess is the linear deflection with each
//! bearing's anchor moved by the clearance along its linear deflection (exact for equally
//! spaced identical planets), and Newton's method on the elastic modal coordinates
//! finishes it.

use faer::linalg::solvers::Solve;

use super::newmark::{Newmark, NotPositiveDefinite};
use crate::modal::{self, ModeClass};
use crate::model::{Component, Model};
use crate::response::nonlinear::clearance_law;

/// Fixed-point iterations per step before the step is refused.
const MAX_ITERATIONS: usize = 100;
/// A step has converged when no bearing deflection moves by more than this fraction of
/// the clearance (or of the largest bearing deflection, where that is larger) from one
/// iteration to the next.
const TOLERANCE: f64 = 1e-9;
/// Newton iterations of the static start.
const STATIC_ITERATIONS: usize = 50;
/// The static start has converged when its largest modal residual is this fraction of the
/// largest modal force.
const STATIC_TOLERANCE: f64 = 1e-11;

/// One planet's bearing: its two springs' stiffnesses (N/m) and forms (the deflection
/// along each direction as a linear form of the coordinates).
#[derive(Debug, Clone)]
struct Bearing {
    k: [f64; 2],
    forms: [Vec<(usize, f64)>; 2],
}

impl Bearing {
    fn deflection(&self, x: &[f64]) -> [f64; 2] {
        let d = |form: &[(usize, f64)]| form.iter().map(|&(i, a)| a * x[i]).sum::<f64>();
        [d(&self.forms[0]), d(&self.forms[1])]
    }
}

/// How one planet's bearing fared over a run with clearance.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BearingContact {
    /// The planet (`planet 1`, ...).
    pub planet: String,
    /// Time the planet spent off its pin (within the clearance), s.
    pub free_s: f64,
    /// Times it left its pin.
    pub lift_offs: usize,
    /// Largest bearing force, N.
    pub max_force_n: f64,
}

/// The planet bearings' clearance in a run: the law, the state saved at a step's start and
/// the tallies.
#[derive(Debug, Clone)]
pub(super) struct Clearance {
    radius: f64,
    bearings: Vec<Bearing>,
    saved: [Vec<f64>; 3],
    guess: Vec<f64>,
    /// Per bearing, whether the planet is off its pin at the current time.
    free: Vec<bool>,
    /// Per bearing, `r - c` at the current time.
    gap: Vec<f64>,
    pub(super) stats: Vec<BearingContact>,
    /// The most iterations a step took.
    pub(super) most_iterations: usize,
}

/// The planet bearings of `model` (a planet's two translational springs), in planet order.
fn bearings(model: &Model) -> Vec<(usize, Bearing)> {
    model
        .bearing_springs()
        .into_iter()
        .filter_map(|(c, springs)| match (c, <[_; 2]>::try_from(springs)) {
            (Component::PlanetBearing(i), Ok([(k0, f0), (k1, f1)])) => Some((
                i,
                Bearing {
                    k: [k0, k1],
                    forms: [f0, f1],
                },
            )),
            _ => None,
        })
        .collect()
}

/// The error of a step at time `t` (s) whose clearance force did not settle.
pub(super) fn unsettled(t: f64) -> crate::AnalysisError {
    crate::AnalysisError::SimulationFailed {
        cause: format!(
            "at {t:.6} s the planet bearings' clearance did not settle within one integration step: raise the steps per sample"
        ),
    }
}

impl Clearance {
    /// The clearance `radius` (m) on every planet bearing of `model`.
    pub(super) fn new(model: &Model, radius: f64) -> Self {
        let bearings: Vec<(usize, Bearing)> = bearings(model);
        let n = bearings.len();
        Clearance {
            radius,
            stats: bearings
                .iter()
                .map(|(i, _)| BearingContact {
                    planet: format!("planet {}", i + 1),
                    free_s: 0.0,
                    lift_offs: 0,
                    max_force_n: 0.0,
                })
                .collect(),
            bearings: bearings.into_iter().map(|(_, b)| b).collect(),
            saved: [Vec::new(), Vec::new(), Vec::new()],
            guess: Vec::new(),
            free: vec![false; n],
            gap: vec![0.0; n],
            most_iterations: 0,
        }
    }

    /// Adds to `out` the force the clearance takes from the linear bearings at `x`:
    /// `sum_a (k_a d_a - f_a) form_a` per bearing.
    pub(super) fn add_relief(&self, x: &[f64], out: &mut [f64]) {
        for b in &self.bearings {
            let d = b.deflection(x);
            let (f, _) = clearance_law(b.k, self.radius, d);
            for a in 0..2 {
                let g = b.k[a] * d[a] - f[a];
                if g != 0.0 {
                    for &(i, w) in &b.forms[a] {
                        out[i] += g * w;
                    }
                }
            }
        }
    }

    /// The largest change of a bearing deflection between `x` and `y`, m.
    fn moved(&self, x: &[f64], y: &[f64]) -> f64 {
        self.bearings
            .iter()
            .map(|b| {
                let (p, q) = (b.deflection(x), b.deflection(y));
                (p[0] - q[0]).abs().max((p[1] - q[1]).abs())
            })
            .fold(0.0, f64::max)
    }

    /// Records the state at the run's start (the static deflection `x`).
    pub(super) fn start(&mut self, x: &[f64]) {
        for (j, b) in self.bearings.iter().enumerate() {
            let d = b.deflection(x);
            self.gap[j] = d[0].hypot(d[1]) - self.radius;
            self.free[j] = self.gap[j] <= 0.0;
        }
    }

    /// One Newmark step of `integ` with stiffness `k` (refactorised first when
    /// `k_changed`) and force `f` (without the clearance's), the clearance's force taken at
    /// the step's end by fixed-point iteration. `buf` is a work vector of the force's
    /// length. `Ok(false)`: the iteration did not converge (the integrator is left at the
    /// last iterate).
    pub(super) fn step(
        &mut self,
        integ: &mut Newmark,
        k: &[f64],
        k_changed: bool,
        f: &[f64],
        buf: &mut Vec<f64>,
    ) -> Result<bool, NotPositiveDefinite> {
        for (s, v) in self.saved.iter_mut().zip([&integ.x, &integ.v, &integ.a]) {
            s.clear();
            s.extend_from_slice(v);
        }
        // The first guess: the end of the step as its start's velocity carries it.
        let h = integ.step_size();
        self.guess.clear();
        self.guess
            .extend(integ.x.iter().zip(&integ.v).map(|(x, v)| x + h * v));
        // A fraction of the clearance, or of the bearings' deflection where that is larger
        // (a clearance far below the deflection cannot be resolved beyond its rounding).
        let largest = self
            .bearings
            .iter()
            .map(|b| {
                let d = b.deflection(&self.saved[0]);
                d[0].hypot(d[1])
            })
            .fold(self.radius, f64::max);
        let tol = TOLERANCE * largest;
        for it in 0..MAX_ITERATIONS {
            buf.clear();
            buf.extend_from_slice(f);
            self.add_relief(&self.guess, buf);
            if it > 0 {
                integ.x.copy_from_slice(&self.saved[0]);
                integ.v.copy_from_slice(&self.saved[1]);
                integ.a.copy_from_slice(&self.saved[2]);
            }
            integ.step(k, k_changed && it == 0, buf)?;
            let moved = self.moved(&integ.x, &self.guess);
            self.guess.copy_from_slice(&integ.x);
            if moved <= tol {
                self.most_iterations = self.most_iterations.max(it + 1);
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// Tallies a step of length `h` that ended at `x`: the time off the pin (the part of
    /// the step on each side of the clearance by linear interpolation of `r - c`), the
    /// lift-offs and the largest force.
    pub(super) fn tally(&mut self, x: &[f64], h: f64) {
        for (j, b) in self.bearings.iter().enumerate() {
            let d = b.deflection(x);
            let gap = d[0].hypot(d[1]) - self.radius;
            let free = gap <= 0.0;
            let before = self.gap[j];
            let st = &mut self.stats[j];
            st.free_s += h * match (self.free[j], free) {
                (true, true) => 1.0,
                (false, false) => 0.0,
                // The part of the step within the clearance.
                (was, _) => {
                    let at = if gap != before {
                        (before / (before - gap)).clamp(0.0, 1.0)
                    } else {
                        0.5
                    };
                    if was {
                        at
                    } else {
                        1.0 - at
                    }
                }
            };
            st.lift_offs += usize::from(free && !self.free[j]);
            let (f, _) = clearance_law(b.k, self.radius, d);
            st.max_force_n = st.max_force_n.max(f[0].hypot(f[1]));
            self.free[j] = free;
            self.gap[j] = gap;
        }
    }

    /// The static deflection with the clearance under `load`, from the linear one
    /// `x_lin` (both in the elastic subspace of `modes`); `None` when Newton's method does
    /// not converge.
    pub(super) fn static_deflection(
        &self,
        modes: &modal::Modes,
        load: &[f64],
        x_lin: &[f64],
    ) -> Option<Vec<f64>> {
        let elastic: Vec<&modal::Mode> = modes
            .modes
            .iter()
            .filter(|m| m.class != ModeClass::RigidBody)
            .collect();
        let ne = elastic.len();
        let n = load.len();
        let c = self.radius;
        // The first guess: each bearing's anchor moved by `c` along its linear deflection
        // (the force `k c d_hat` of that move on the linear system).
        let mut moved = load.to_vec();
        for b in &self.bearings {
            let d = b.deflection(x_lin);
            let r = d[0].hypot(d[1]);
            if r > 0.0 {
                for a in 0..2 {
                    let g = b.k[a] * c * d[a] / r;
                    for &(i, w) in &b.forms[a] {
                        moved[i] += g * w;
                    }
                }
            }
        }
        let x_of = |y: &[f64]| -> Vec<f64> {
            let mut x = vec![0.0; n];
            for (m, yi) in elastic.iter().zip(y) {
                for (xi, s) in x.iter_mut().zip(&m.shape) {
                    *xi += yi * s;
                }
            }
            x
        };
        let project =
            |v: &[f64], m: &modal::Mode| m.shape.iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
        let mut y: Vec<f64> = elastic
            .iter()
            .map(|m| project(&moved, m) / m.omega().powi(2))
            .collect();
        // The bearings' forms in modal coordinates.
        let rows: Vec<[Vec<f64>; 2]> = self
            .bearings
            .iter()
            .map(|b| {
                let row = |form: &[(usize, f64)]| -> Vec<f64> {
                    elastic
                        .iter()
                        .map(|m| form.iter().map(|&(i, a)| a * m.shape[i]).sum())
                        .collect()
                };
                [row(&b.forms[0]), row(&b.forms[1])]
            })
            .collect();
        // The residual and the size of the modal forces it balances (its scale).
        let residual = |y: &[f64]| -> (Vec<f64>, f64) {
            let x = x_of(y);
            let mut f = load.to_vec();
            self.add_relief(&x, &mut f);
            let mut size = 0.0f64;
            let r = elastic
                .iter()
                .zip(y)
                .map(|(m, yi)| {
                    let p = project(&f, m);
                    size = size.max(p.abs()).max((m.omega().powi(2) * yi).abs());
                    m.omega().powi(2) * yi - p
                })
                .collect();
            (r, size)
        };
        let norm = |r: &[f64]| r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let converged = |(r, size): &(Vec<f64>, f64)| norm(r) <= STATIC_TOLERANCE * *size;
        let mut r = residual(&y);
        for _ in 0..STATIC_ITERATIONS {
            if converged(&r) {
                return Some(x_of(&y));
            }
            let (res, _) = &r;
            // Jacobian: Omega^2 - sum over bearings of B^T (diag k - T) B.
            let x = x_of(&y);
            let mut jac = faer::Mat::<f64>::from_fn(ne, ne, |i, j| {
                if i == j {
                    elastic[i].omega().powi(2)
                } else {
                    0.0
                }
            });
            for (b, row) in self.bearings.iter().zip(&rows) {
                let (_, t) = clearance_law(b.k, c, b.deflection(&x));
                for a in 0..2 {
                    for e in 0..2 {
                        let relief = if a == e { b.k[a] } else { 0.0 } - t[a][e];
                        if relief == 0.0 {
                            continue;
                        }
                        for i in 0..ne {
                            for j in 0..ne {
                                jac[(i, j)] -= row[a][i] * relief * row[e][j];
                            }
                        }
                    }
                }
            }
            let rhs = faer::Mat::<f64>::from_fn(ne, 1, |i, _| -res[i]);
            let step = jac.partial_piv_lu().solve(&rhs);
            // Halve the step until the residual falls.
            let mut t = 1.0;
            let before = norm(res);
            loop {
                let trial: Vec<f64> = (0..ne).map(|i| y[i] + t * step[(i, 0)]).collect();
                let rt = residual(&trial);
                if norm(&rt.0) < before || t < 1e-6 {
                    y = trial;
                    r = rt;
                    break;
                }
                t *= 0.5;
            }
            if !r.0.iter().all(|v| v.is_finite()) {
                return None;
            }
        }
        converged(&r).then(|| x_of(&y))
    }
}
