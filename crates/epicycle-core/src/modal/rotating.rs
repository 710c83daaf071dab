//! Modes of a turning carrier: gyroscopic and centripetal effects.
//!
//! In the frame that turns with the carrier at `Omega` (rad/s) every mesh and bearing keeps
//! its place, and the model's equations gain a Coriolis and a centripetal term
//! (Cooley & Parker 2012):
//!
//! `M q'' + Omega G q' + (K0 - Omega^2 K_Omega) q = 0`,
//!
//! `G` skew-symmetric and `K_Omega` symmetric positive semi-definite, both from the model's
//! [`Translation`](crate::model::Translation)s ([`crate::model::RotatingMatrices`]). The
//! coordinates, and so the frequencies reported here, are those of the carrier frame.
//! Rotations carry no such term: a body turning in its own plane has no gyroscopic moment
//! about an in-plane axis.
//!
//! **Solution.** With `M = L L^T` and `q = L^-T y` the equations read
//! `y'' + Omega Ĝ y' + K̂(Omega) y = 0`, `Ĝ = L^-1 G L^-T`,
//! `K̂ = L^-1 (K0 - Omega^2 K_Omega) L^-T`; the first-order form with the state
//! `(y, y'/s)`, `s^2` the largest eigenvalue of `L^-1 K0 L^-T` (a scaling that keeps both
//! blocks of the state matrix of one size), goes to the non-symmetric eigen solver. Its `2n`
//! eigenvalues `lambda` come in sets `lambda, -lambda, conj(lambda), -conj(lambda)` (the
//! system is conservative). Each mode is the eigenvalue of the set with `Im lambda > 0` (or,
//! when the set is real, `Re lambda >= 0`), reported as the frequency `Im lambda / 2 pi` and
//! the growth rate `Re lambda`:
//! - *stable*: `lambda` imaginary, `|Re lambda| <= GROWTH_TOLERANCE s`;
//! - *divergence*: `lambda` real and positive (a static buckling: the frequency has fallen to
//!   zero and the stiffness no longer holds the motion);
//! - *flutter*: `lambda` complex (two frequencies have met and left the imaginary axis);
//! - *rigid-body*: the null space of `K̂(Omega)` (a double zero eigenvalue per motion).
//!
//! The stiffness `K0 - Omega^2 K_Omega` becomes singular at the *divergence boundaries*,
//! the speeds `Omega_d` with `(K0 - Omega_d^2 K_Omega) phi = 0` (a symmetric eigenproblem):
//! a frequency passes through zero there. Whether the motion is then unstable depends on the
//! gyroscopic coupling (a positive-definite stiffness is always stable; past a boundary it
//! may be stabilised), so the instabilities themselves come from the eigenvalues along a
//! speed sweep, their onsets refined by bisection.

use faer::{c64, Mat, Side};
use serde::Serialize;

use super::classify::Classifier;
use super::eigen::{congruence, mass_factor};
use super::ModeClass;
use crate::error::AnalysisError;
use crate::model::{Model, ModelKind};

/// Growth rates `|Re lambda|` at most this times the scale `s` (the largest natural
/// frequency at rest, rad/s) count as zero: the rounding of the eigen solver is about
/// `1e-14 s` on the built-in gearboxes.
pub const GROWTH_TOLERANCE: f64 = 1e-8;

/// The highest carrier speed the inputs take, rpm.
pub const MAX_CARRIER_RPM: f64 = 1e7;

/// rad/s per rpm.
pub const RAD_S_PER_RPM: f64 = std::f64::consts::TAU / 60.0;

/// How a mode moves at a given carrier speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Motion {
    /// Zero frequency, no deformation.
    RigidBody,
    /// An oscillation of constant amplitude.
    Stable,
    /// Exponential growth at zero frequency.
    Divergence,
    /// Oscillation of growing (or decaying) amplitude: a complex eigenvalue.
    Flutter,
}

impl Motion {
    /// The name used in outputs.
    pub fn name(self) -> &'static str {
        match self {
            Motion::RigidBody => "rigid-body",
            Motion::Stable => "stable",
            Motion::Divergence => "divergence",
            Motion::Flutter => "flutter",
        }
    }

    /// True for a divergence or a flutter that grows.
    pub fn is_unstable(self) -> bool {
        matches!(self, Motion::Divergence | Motion::Flutter)
    }
}

/// One mode at a carrier speed.
#[derive(Debug, Clone, Serialize)]
pub struct RotatingMode {
    /// Position in ascending frequency order, from 1.
    pub number: usize,
    /// Frequency in the carrier frame, Hz: `Im lambda / 2 pi`.
    pub frequency_hz: f64,
    /// Growth rate `Re lambda`, 1/s (positive: the amplitude grows as `exp(rate t)`).
    pub growth_rate: f64,
    /// Stable, divergence, flutter or rigid-body.
    pub motion: Motion,
    /// The class of the mode shape (rotational, translational, planet, ...), decided on the
    /// real and imaginary parts of the complex shape together.
    pub class: ModeClass,
}

/// All modes at one carrier speed.
#[derive(Debug, Clone, Serialize)]
pub struct RotatingModes {
    /// Carrier speed, rad/s.
    pub carrier_speed: f64,
    /// Carrier speed, rpm.
    pub carrier_speed_rpm: f64,
    /// The modes, ascending in frequency (divergent ones, at zero frequency, first).
    pub modes: Vec<RotatingMode>,
    /// True when no mode grows.
    pub stable: bool,
    /// Number of negative eigenvalues of `K0 - Omega^2 K_Omega` (its index): 0 below the
    /// first divergence boundary; an odd index is always unstable (Kelvin-Tait-Chetaev).
    pub stiffness_index: usize,
}

impl RotatingModes {
    /// The largest growth rate, 1/s (0 when stable).
    pub fn largest_growth_rate(&self) -> f64 {
        self.modes
            .iter()
            .filter(|m| m.motion.is_unstable())
            .map(|m| m.growth_rate)
            .fold(0.0, f64::max)
    }
}

/// A speed range in which the carrier-frame system is unstable.
#[derive(Debug, Clone, Serialize)]
pub struct Instability {
    /// Divergence or flutter (the kind at the onset).
    pub kind: Motion,
    /// Onset speed, rad/s.
    pub from: f64,
    /// Onset speed, rpm.
    pub from_rpm: f64,
    /// Speed where it ends, rad/s (`None`: still unstable at the end of the sweep).
    pub to: Option<f64>,
    /// Speed where it ends, rpm.
    pub to_rpm: Option<f64>,
    /// Frequency of the unstable mode just past the onset, Hz (0 for a divergence).
    pub frequency_hz: f64,
}

/// The critical speeds of a gearbox up to a carrier speed.
#[derive(Debug, Clone, Serialize)]
pub struct CriticalSpeeds {
    /// Speeds where `K0 - Omega^2 K_Omega` becomes singular (a frequency passes through
    /// zero), ascending, rad/s.
    pub divergence_boundaries: Vec<f64>,
    /// The same in rpm.
    pub divergence_boundaries_rpm: Vec<f64>,
    /// The unstable speed ranges found by the sweep, ascending.
    pub instabilities: Vec<Instability>,
    /// The sweep's highest speed, rad/s.
    pub swept_to: f64,
    /// The number of sweep speeds (the onsets are then bisected to `1e-9` relative).
    pub sweep_points: usize,
}

/// The carrier-frame system of a model, ready to be solved at any speed.
pub struct RotatingSystem {
    n: usize,
    /// `L^-T` (to map `y` back to `q`).
    l_inv_t: Mat<f64>,
    k: Mat<f64>,
    g: Mat<f64>,
    k_omega: Mat<f64>,
    /// `s`: the largest natural frequency at rest, rad/s.
    scale: f64,
    classifier: Classifier,
    model: Model,
}

fn symmetric_part(a: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| 0.5 * (a[(i, j)] + a[(j, i)]))
}

fn eigvalsh(a: &Mat<f64>) -> Result<(Vec<f64>, Mat<f64>), AnalysisError> {
    let n = a.nrows();
    let evd = symmetric_part(a)
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| AnalysisError::EigenNoConvergence { size: n })?;
    Ok(((0..n).map(|i| evd.S()[i]).collect(), evd.U().to_owned()))
}

impl RotatingSystem {
    /// Builds the carrier-frame system of `model`.
    pub fn new(model: &Model) -> Result<Self, AnalysisError> {
        let m = model.checked_matrices()?;
        let r = model.rotating_matrices();
        let n = model.dof();
        let llt = mass_factor(m.mass.as_ref())?;
        let l = llt.L();
        let k = symmetric_part(&congruence(l, m.stiffness.as_ref()));
        let g = congruence(l, r.gyroscopic.as_ref());
        let g = Mat::from_fn(n, n, |i, j| 0.5 * (g[(i, j)] - g[(j, i)]));
        let k_omega = symmetric_part(&congruence(l, r.centripetal.as_ref()));
        let mut l_inv_t = Mat::<f64>::identity(n, n);
        l.transpose()
            .solve_upper_triangular_in_place(l_inv_t.as_mut());
        let (values, _) = eigvalsh(&k)?;
        let top = values.iter().cloned().fold(0.0, f64::max);
        if !(top.is_finite() && top > 0.0) {
            return Err(AnalysisError::IllConditioned(
                "the stiffness matrix has no positive eigenvalue: nothing holds the gearbox".into(),
            ));
        }
        Ok(RotatingSystem {
            n,
            l_inv_t,
            k,
            g,
            k_omega,
            scale: top.sqrt(),
            classifier: Classifier::new(model, &m.mass),
            model: model.clone(),
        })
    }

    /// The scale `s`: the largest natural frequency at rest, rad/s.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// `K̂(Omega)`, the mass-normalised stiffness at carrier speed `omega`.
    fn stiffness_at(&self, omega: f64) -> Mat<f64> {
        let w2 = omega * omega;
        Mat::from_fn(self.n, self.n, |i, j| {
            self.k[(i, j)] - w2 * self.k_omega[(i, j)]
        })
    }

    /// The modes at carrier speed `omega` (rad/s, either sense).
    ///
    /// While the stiffness `K̂(Omega)` is positive semi-definite the system is stable and
    /// its eigenvalues are those of the real skew-symmetric
    /// `B = [[0, K̂^1/2], [-K̂^1/2, -Omega Ĝ]]` (state `(K̂^1/2 y, y')`), solved as the
    /// Hermitian `i B`: imaginary to rounding by construction, and accurate where the
    /// non-symmetric solver loses digits (repeated frequencies). Past a divergence boundary
    /// the non-symmetric solver of the module's first-order form is used.
    pub fn at(&self, omega: f64) -> Result<RotatingModes, AnalysisError> {
        if !omega.is_finite() {
            return Err(AnalysisError::IllConditioned(format!(
                "the carrier speed {omega} rad/s is not finite"
            )));
        }
        let n = self.n;
        let s = self.scale;
        let kh = self.stiffness_at(omega);
        let (kvals, kvecs) = eigvalsh(&kh)?;
        let zero = 1e-10 * s * s;
        let rigid = kvals.iter().filter(|v| v.abs() <= zero).count();
        let stiffness_index = kvals.iter().filter(|&&v| v < -zero).count();
        // (Re lambda, Im lambda, y) of each mode that is not a rigid-body motion.
        let found = if stiffness_index == 0 {
            self.hermitian(omega, &kvals, &kvecs, n - rigid)?
        } else {
            self.general(omega, &kh, rigid)?
        };
        if found
            .iter()
            .any(|(re, im, _)| !(re.is_finite() && im.is_finite()))
        {
            return Err(AnalysisError::IllConditioned(format!(
                "the carrier-frame eigenvalues at {omega} rad/s are not finite"
            )));
        }
        let tol = GROWTH_TOLERANCE * s;
        let mut modes: Vec<RotatingMode> = (0..rigid)
            .map(|_| RotatingMode {
                number: 0,
                frequency_hz: 0.0,
                growth_rate: 0.0,
                motion: Motion::RigidBody,
                class: ModeClass::RigidBody,
            })
            .collect();
        for (re, im, y) in &found {
            let motion = if im.abs() <= tol {
                if *re > tol {
                    Motion::Divergence
                } else {
                    // A real pair within rounding of zero: at a boundary.
                    Motion::Stable
                }
            } else if re.abs() > tol {
                Motion::Flutter
            } else {
                Motion::Stable
            };
            // q = L^-T y: the real and imaginary parts of the shape.
            let q = |part: &dyn Fn(usize) -> f64| -> Vec<f64> {
                (0..n)
                    .map(|i| (0..n).map(|j| self.l_inv_t[(i, j)] * part(j)).sum())
                    .collect()
            };
            let shapes = [q(&|j| y[j].re), q(&|j| y[j].im)];
            let class = self
                .classifier
                .classify(&shapes, &[0, 1], false, &self.model)
                .0;
            modes.push(RotatingMode {
                number: 0,
                frequency_hz: if motion == Motion::Divergence {
                    0.0
                } else {
                    im.abs() / std::f64::consts::TAU
                },
                growth_rate: *re,
                motion,
                class,
            });
        }
        modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
        for (i, m) in modes.iter_mut().enumerate() {
            m.number = i + 1;
        }
        let stable = !modes
            .iter()
            .any(|m| m.motion.is_unstable() && m.growth_rate > 0.0);
        Ok(RotatingModes {
            carrier_speed: omega,
            carrier_speed_rpm: omega / RAD_S_PER_RPM,
            modes,
            stable,
            stiffness_index,
        })
    }

    /// The stable case: the `count` largest frequencies of the Hermitian `i B`.
    fn hermitian(
        &self,
        omega: f64,
        kvals: &[f64],
        kvecs: &Mat<f64>,
        count: usize,
    ) -> Result<Vec<(f64, f64, Vec<c64>)>, AnalysisError> {
        let n = self.n;
        let root = Mat::from_fn(n, n, |i, j| {
            (0..n)
                .map(|k| kvecs[(i, k)] * kvals[k].max(0.0).sqrt() * kvecs[(j, k)])
                .sum::<f64>()
        });
        // i B: B[0..n, n..] = K^1/2, B[n.., 0..n] = -K^1/2, B[n.., n..] = -Omega G.
        let h = Mat::<c64>::from_fn(2 * n, 2 * n, |i, j| {
            let b = match (i < n, j < n) {
                (true, true) => 0.0,
                (true, false) => root[(i, j - n)],
                (false, true) => -root[(i - n, j)],
                (false, false) => -omega * self.g[(i - n, j - n)],
            };
            c64::new(0.0, b)
        });
        let evd = h
            .self_adjoint_eigen(Side::Lower)
            .map_err(|_| AnalysisError::EigenNoConvergence { size: 2 * n })?;
        // i B v = mu v means B v = -i mu v: the frequency is -mu; the most negative mu first.
        let u = evd.U();
        Ok((0..count)
            .map(|k| {
                let y: Vec<c64> = (0..n).map(|i| u[(n + i, k)]).collect();
                (0.0, -evd.S()[k].re, y)
            })
            .collect())
    }

    /// Any case: the non-symmetric solver of the first-order form with the state
    /// `(y, y'/s)`; one eigenvalue per set (`Im > 0`, or `Re >= 0` when real), the `2 rigid`
    /// nearest zero left out.
    fn general(
        &self,
        omega: f64,
        kh: &Mat<f64>,
        rigid: usize,
    ) -> Result<Vec<(f64, f64, Vec<c64>)>, AnalysisError> {
        let n = self.n;
        let s = self.scale;
        let a = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
            (true, true) => 0.0,
            (true, false) => {
                if i == j - n {
                    s
                } else {
                    0.0
                }
            }
            (false, true) => -kh[(i - n, j)] / s,
            (false, false) => -omega * self.g[(i - n, j - n)],
        });
        let evd = a
            .eigen()
            .map_err(|_| AnalysisError::EigenNoConvergence { size: 2 * n })?;
        let lambda: Vec<(f64, f64)> = (0..2 * n).map(|k| (evd.S()[k].re, evd.S()[k].im)).collect();
        let mut order: Vec<usize> = (0..2 * n).collect();
        order.sort_by(|&x, &y| {
            let (a, b) = (lambda[x], lambda[y]);
            a.0.hypot(a.1).total_cmp(&b.0.hypot(b.1))
        });
        let tol = GROWTH_TOLERANCE * s;
        let key = |k: usize| {
            let (re, im) = lambda[k];
            if im.abs() > tol {
                (im, 0.0)
            } else {
                (0.0, re)
            }
        };
        let mut rest: Vec<usize> = order[2 * rigid..].to_vec();
        rest.sort_by(|&x, &y| {
            let (a, b) = (key(x), key(y));
            b.0.total_cmp(&a.0).then(b.1.total_cmp(&a.1))
        });
        rest.truncate(n - rigid);
        let u = evd.U();
        Ok(rest
            .iter()
            .map(|&k| {
                let y: Vec<c64> = (0..n).map(|i| u[(i, k)]).collect();
                (lambda[k].0, lambda[k].1, y)
            })
            .collect())
    }

    /// The divergence boundaries: every speed `Omega_d > 0` with
    /// `det(K0 - Omega_d^2 K_Omega) = 0`, ascending, rad/s. A body whose centripetal term
    /// nothing holds (a translation with no support, no mesh and no bearing) gives a
    /// boundary at 0.
    pub fn divergence_boundaries(&self) -> Result<Vec<f64>, AnalysisError> {
        let n = self.n;
        let s2 = self.scale * self.scale;
        let (d, z) = eigvalsh(&self.k)?;
        let range: Vec<usize> = (0..n).filter(|&i| d[i] > 1e-10 * s2).collect();
        let null: Vec<usize> = (0..n).filter(|&i| d[i] <= 1e-10 * s2).collect();
        let ko_norm = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| self.k_omega[(i, j)].powi(2))
            .sum::<f64>()
            .sqrt();
        let mut out = Vec::new();
        // K_Omega on the null space of K0: softening that nothing resists.
        let unheld = null.iter().any(|&c| {
            (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| self.k_omega[(i, j)] * z[(j, c)])
                        .sum::<f64>()
                        .powi(2)
                })
                .sum::<f64>()
                .sqrt()
                > 1e-10 * ko_norm
        });
        if unheld {
            out.push(0.0);
        }
        // C = D^-1/2 Z_r^T K_Omega Z_r D^-1/2; Omega_d = 1 / sqrt(nu) for its eigenvalues nu.
        let m = range.len();
        let kz = Mat::from_fn(n, m, |i, b| {
            (0..n)
                .map(|j| self.k_omega[(i, j)] * z[(j, range[b])])
                .sum::<f64>()
        });
        let c = Mat::from_fn(m, m, |a, b| {
            let v: f64 = (0..n).map(|i| z[(i, range[a])] * kz[(i, b)]).sum();
            v / (d[range[a]] * d[range[b]]).sqrt()
        });
        let (nu, _) = eigvalsh(&c)?;
        let top = nu.iter().cloned().fold(0.0, f64::max);
        let mut speeds: Vec<f64> = nu
            .iter()
            .filter(|&&v| v > 1e-12 * top && v > 0.0)
            .map(|v| 1.0 / v.sqrt())
            .collect();
        speeds.sort_by(f64::total_cmp);
        out.extend(speeds);
        Ok(out)
    }

    /// Critical speeds up to `up_to` rad/s (default: 1.25 times the highest divergence
    /// boundary, or 2 times the scale when there is none): the divergence boundaries and
    /// the unstable ranges, from `points` equally spaced speeds (at least 2) with each
    /// change of stability bisected.
    pub fn critical_speeds(
        &self,
        up_to: Option<f64>,
        points: usize,
    ) -> Result<CriticalSpeeds, AnalysisError> {
        let points = points.max(2);
        let boundaries = self.divergence_boundaries()?;
        let up_to = up_to.unwrap_or_else(|| {
            boundaries
                .last()
                .map_or(2.0 * self.scale, |x| 1.25 * x.max(1e-3 * self.scale))
        });
        let speeds: Vec<f64> = (0..points)
            .map(|i| up_to * i as f64 / (points - 1) as f64)
            .collect();
        let state: Vec<bool> = self.sweep(&speeds)?.iter().map(|m| m.stable).collect();
        let divergence_from = |from: f64| Instability {
            kind: Motion::Divergence,
            from,
            from_rpm: from / RAD_S_PER_RPM,
            to: None,
            to_rpm: None,
            frequency_hz: 0.0,
        };
        let mut instabilities = Vec::new();
        // The range being swept through; unstable from the start of the sweep when the
        // first speed is.
        let mut open: Option<Instability> = (!state[0]).then(|| divergence_from(0.0));
        for i in 1..points {
            if state[i] == state[i - 1] {
                continue;
            }
            let (mut lo, mut hi) = (speeds[i - 1], speeds[i]);
            let lo_stable = state[i - 1];
            while hi - lo > 1e-9 * hi {
                let mid = 0.5 * (lo + hi);
                if self.at(mid)?.stable == lo_stable {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            if lo_stable {
                // Onset at `hi`: the first unstable speed.
                let at = self.at(hi)?;
                let worst = at
                    .modes
                    .iter()
                    .filter(|m| m.motion.is_unstable() && m.growth_rate > 0.0)
                    .max_by(|a, b| a.growth_rate.total_cmp(&b.growth_rate));
                open = Some(Instability {
                    kind: worst.map_or(Motion::Divergence, |m| m.motion),
                    frequency_hz: worst.map_or(0.0, |m| m.frequency_hz),
                    ..divergence_from(hi)
                });
            } else if let Some(mut o) = open.take() {
                o.to = Some(lo);
                o.to_rpm = Some(lo / RAD_S_PER_RPM);
                instabilities.push(o);
            }
        }
        instabilities.extend(open);
        Ok(CriticalSpeeds {
            divergence_boundaries_rpm: boundaries.iter().map(|w| w / RAD_S_PER_RPM).collect(),
            divergence_boundaries: boundaries,
            instabilities,
            swept_to: up_to,
            sweep_points: points,
        })
    }

    /// The model kind.
    pub fn model_kind(&self) -> ModelKind {
        self.model.kind
    }

    /// The modes at each of `speeds` (rad/s), in parallel: the data of a frequency-versus-
    /// speed (Campbell) plot.
    pub fn sweep(&self, speeds: &[f64]) -> Result<Vec<RotatingModes>, AnalysisError> {
        use rayon::prelude::*;
        speeds.par_iter().map(|&w| self.at(w)).collect()
    }
}

/// Sweep points of a critical-speed search by default.
pub const SEARCH_POINTS: usize = 400;

/// The analysis `epicycle modes --carrier-speed` runs: the modes at one carrier speed and
/// the critical speeds up to `search_to`.
#[derive(Debug, Clone, Serialize)]
pub struct CarrierSpeedStudy {
    /// The model.
    pub model: ModelKind,
    /// The modes at the requested speed.
    pub at: RotatingModes,
    /// The critical speeds.
    pub critical: CriticalSpeeds,
    /// [`GROWTH_TOLERANCE`] times the scale: growth rates below it are zero, 1/s.
    pub growth_tolerance: f64,
    /// The number of bodies that translate in the model (none in the torsional model, on
    /// which a carrier speed has no effect).
    pub translating_bodies: usize,
}

/// Runs [`CarrierSpeedStudy`] on `model` at `carrier_speed` rad/s, the critical speeds up to
/// `search_to` rad/s (default: [`RotatingSystem::critical_speeds`]'s) at `points` speeds.
pub fn carrier_speed_study(
    model: &Model,
    carrier_speed: f64,
    search_to: Option<f64>,
    points: usize,
) -> Result<CarrierSpeedStudy, AnalysisError> {
    let sys = RotatingSystem::new(model)?;
    Ok(CarrierSpeedStudy {
        model: model.kind,
        at: sys.at(carrier_speed)?,
        critical: sys.critical_speeds(search_to, points)?,
        growth_tolerance: GROWTH_TOLERANCE * sys.scale(),
        translating_bodies: model.translations.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{coord, Component, CoordinateKind, EnergyKind, TermBuilder, Translation};
    use crate::symbolic::{Monomial, Symbols};

    /// One body of mass `m` on springs `kx`, `ky` fixed in the turning frame: the classic
    /// rotating anisotropic oscillator.
    fn body(m: f64, kx: f64, ky: f64) -> Model {
        let mut s = Symbols::default();
        let mass = s.add("m", "m", m);
        let (sx, sy) = (s.add("k_x", "k_x", kx), s.add("k_y", "k_y", ky));
        let one = Monomial::number(1.0);
        let mut b = TermBuilder::new(&s);
        for (j, k) in [(0, &sx), (1, &sy)] {
            b.push(
                EnergyKind::Kinetic,
                mass.clone(),
                vec![(j, one.clone())],
                Component::Sun,
                "m",
            );
            b.push(
                EnergyKind::Strain,
                k.clone(),
                vec![(j, one.clone())],
                Component::SunSupport,
                "k",
            );
        }
        let terms = b.terms;
        Model {
            kind: ModelKind::Planar,
            coordinates: vec![
                coord(
                    "x_s",
                    "x_s",
                    CoordinateKind::Length,
                    Component::Sun,
                    false,
                    1.0,
                ),
                coord(
                    "y_s",
                    "y_s",
                    CoordinateKind::Length,
                    Component::Sun,
                    false,
                    1.0,
                ),
            ],
            translations: vec![Translation::central(Component::Sun, mass.clone(), 0)],
            symbols: s,
            terms,
            axis_rotation: vec![0.0, 0.0],
            planets: 0,
        }
    }

    /// The roots `s^2` of `s^4 + s^2 (wx^2 + wy^2 + 2 W^2) + (wx^2 - W^2)(wy^2 - W^2) = 0`.
    fn closed_form(wx: f64, wy: f64, w: f64) -> (f64, f64) {
        let b = wx * wx + wy * wy + 2.0 * w * w;
        let c = (wx * wx - w * w) * (wy * wy - w * w);
        let d = (b * b - 4.0 * c).sqrt();
        ((-b - d) / 2.0, (-b + d) / 2.0)
    }

    #[test]
    fn an_isotropic_body_splits_by_the_carrier_speed_and_stays_stable_past_its_boundary() {
        let (m, k): (f64, f64) = (2.0, 8.0e6);
        let w0 = (k / m).sqrt();
        let sys = RotatingSystem::new(&body(m, k, k)).unwrap();
        let b = sys.divergence_boundaries().unwrap();
        assert_eq!(b.len(), 2);
        assert!(b.iter().all(|x| (x - w0).abs() < 1e-12 * w0), "{b:?}");
        for f in [0.1, 0.5, 0.99, 1.5, 3.0] {
            let w = f * w0;
            let at = sys.at(w).unwrap();
            let got: Vec<f64> = at.modes.iter().map(|m| m.frequency_hz * TAU).collect();
            let want = [(w0 - w).abs(), w0 + w];
            for (g, e) in got.iter().zip(want) {
                assert!((g - e).abs() < 1e-9 * w0, "at {f} w0: {got:?} vs {want:?}");
            }
            // Past the boundary the stiffness is negative in both directions, and the
            // Coriolis force holds the body: stable, the even index of Kelvin-Tait-Chetaev.
            assert!(at.stable, "at {f} w0");
            assert_eq!(at.stiffness_index, if f > 1.0 { 2 } else { 0 });
            assert!(at.modes.iter().all(|m| m.class == ModeClass::Translational));
        }
        let c = sys.critical_speeds(Some(3.0 * w0), 31).unwrap();
        assert!(c.instabilities.is_empty(), "{:?}", c.instabilities);
    }

    const TAU: f64 = std::f64::consts::TAU;

    #[test]
    fn an_anisotropic_body_diverges_between_its_two_frequencies() {
        let (m, kx, ky): (f64, f64, f64) = (1.5, 3.0e6, 12.0e6);
        let (wx, wy) = ((kx / m).sqrt(), (ky / m).sqrt());
        let sys = RotatingSystem::new(&body(m, kx, ky)).unwrap();
        let b = sys.divergence_boundaries().unwrap();
        assert!(
            (b[0] - wx).abs() < 1e-12 * wx && (b[1] - wy).abs() < 1e-12 * wy,
            "{b:?}"
        );
        for f in [0.3, 0.8, 1.2, 1.6, 1.95, 2.5, 4.0] {
            let w = f * wx;
            let at = sys.at(w).unwrap();
            let (s2a, s2b) = closed_form(wx, wy, w);
            if w > wx && w < wy {
                // One real pair: divergence at the rate sqrt(s2b), and one oscillation.
                assert!(!at.stable && s2b > 0.0);
                let d = &at.modes[0];
                assert_eq!(d.motion, Motion::Divergence);
                assert!((d.growth_rate - s2b.sqrt()).abs() < 1e-9 * wy, "{f}");
                let o = &at.modes[1];
                assert!((o.frequency_hz * TAU - (-s2a).sqrt()).abs() < 1e-9 * wy);
            } else {
                assert!(at.stable, "{f}");
                let got: Vec<f64> = at.modes.iter().map(|m| m.frequency_hz * TAU).collect();
                let want = [(-s2b).sqrt(), (-s2a).sqrt()];
                for (g, e) in got.iter().zip(want) {
                    assert!((g - e).abs() < 1e-9 * wy, "at {f} wx: {got:?} vs {want:?}");
                }
            }
        }
        let c = sys.critical_speeds(Some(3.0 * wy), 40).unwrap();
        assert_eq!(c.instabilities.len(), 1, "{:?}", c.instabilities);
        let u = &c.instabilities[0];
        assert_eq!(u.kind, Motion::Divergence);
        assert!((u.from - wx).abs() < 1e-8 * wx, "{} vs {wx}", u.from);
        let to = u.to.unwrap();
        assert!((to - wy).abs() < 1e-8 * wy, "{to} vs {wy}");
    }
}
