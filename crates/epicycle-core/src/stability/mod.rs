//! Parametric stability of the time-varying mesh stiffness: Floquet theory, checked
//! against the first-order perturbation boundaries (Lin & Parker 2002).
//!
//! In elastic modal coordinates (rigid-body modes carry no mesh deflection and decouple
//! exactly) the state `z = [y, y']` obeys `z' = A(t) z`,
//! `A = [[0, I], [-(W^2 + P(t)), -2 zeta W]]`, `P(t) = sum_m k0_m (s_m(t) - s̄_m) b_m b_m^T`
//! (computed in the balanced coordinates `[W y, y']`).
//! The monodromy matrix is the state transition over one base period `T = q / f_mesh`;
//! the motion is unstable when its spectral radius `rho` exceeds 1, with growth rate
//! `ln(rho) / T`.
//!
//! - Piecewise-constant stiffness (rectangular waveform, damage windows): the exact product
//!   of matrix exponentials over the constant segments.
//! - Smooth waveforms: the fourth-order Magnus integrator (two Gauss points and one
//!   commutator per step, each step an exact exponential), with at least 32 steps per
//!   mesh period and steps short against the fastest mode.
//!
//! Perturbation prediction for a sum or principal combination `h Omega_b ~ omega_a + omega_b`
//! with coupling singular value `s` of `D_h[G_a, G_b]`: `Gamma = s / (4 sqrt(omega_a omega_b))`,
//! detuning `sigma = h Omega_b - omega_a - omega_b`, modal damping `mu = zeta omega`; the
//! exponent is `-(mu_a + mu_b)/2 + Re sqrt(Gamma^2 + ((mu_a - mu_b)/2 + i sigma/2)^2)`.
//! Difference combinations give no instability at first order.

pub mod expm;
pub mod hqr;
pub mod map;
pub mod split;

use faer::Mat;

use crate::perturbation::Coupling;
use crate::stiffness::MeshSchedule;

pub use map::{stability_map, stability_map_with, MapOptions, StabilityMap};
pub use split::Part;

const TAU: f64 = std::f64::consts::TAU;

/// A damped parametric system in elastic modal coordinates.
#[derive(Debug, Clone)]
pub struct ParametricSystem {
    /// Natural frequencies, rad/s (no rigid-body modes).
    pub omega: Vec<f64>,
    /// Modal damping ratio.
    pub zeta: f64,
    /// Per mesh: `(k0, b = Phi^T e_m)`.
    pub meshes: Vec<(f64, Vec<f64>)>,
    /// The relative stiffness signals.
    pub schedule: MeshSchedule,
    /// The relative stiffness each mesh had when the modes were computed (`s̄_m`).
    pub reference: Vec<f64>,
}

impl ParametricSystem {
    /// The system of a gearbox's coupling data and schedule.
    pub fn new(coupling: &Coupling, schedule: MeshSchedule) -> Self {
        let reference = (0..schedule.meshes.len())
            .map(|m| schedule.mean(m))
            .collect();
        ParametricSystem {
            omega: coupling.omega.clone(),
            zeta: coupling.zeta,
            meshes: coupling.meshes.clone(),
            schedule,
            reference,
        }
    }

    /// Number of modal coordinates.
    pub fn n(&self) -> usize {
        self.omega.len()
    }

    /// The state matrix at `tau` (mesh periods) into `a` (2N x 2N), in the balanced
    /// coordinates `z = [W y, y']`: `[[0, W], [-(W^2 + P) W^-1, -2 zeta W]]`. The
    /// similarity `diag(W, I)` leaves the monodromy's eigenvalues unchanged and brings the
    /// norm of `A h` from `omega^2 h` down to `omega h`, which the matrix exponential's
    /// scaling and squaring pays for in squarings.
    pub fn state_matrix(&self, tau: f64, a: &mut Mat<f64>) {
        let n = self.n();
        a.fill(0.0);
        for i in 0..n {
            a[(i, n + i)] = self.omega[i];
            a[(n + i, i)] = -self.omega[i];
            a[(n + i, n + i)] = -2.0 * self.zeta * self.omega[i];
        }
        for (m, (k0, b)) in self.meshes.iter().enumerate() {
            let c = k0 * (self.schedule.value(m, tau) - self.reference[m]);
            if c == 0.0 {
                continue;
            }
            for i in 0..n {
                let ci = c * b[i];
                for j in 0..n {
                    a[(n + i, j)] -= ci * b[j] / self.omega[j];
                }
            }
        }
    }

    /// The monodromy matrix over one base period at mesh frequency `mesh_hz`.
    ///
    /// A piecewise-constant schedule whose base period holds several mesh periods (a
    /// damaged tooth) repeats the same healthy mesh period between the damage windows: the
    /// map over one healthy mesh period is computed once and raised to the length of each
    /// run by repeated squaring ([`ParametricSystem::monodromy_repeating`]); otherwise, and
    /// always without damage, the product over every constant segment
    /// ([`ParametricSystem::monodromy_segments`]).
    pub fn monodromy(&self, mesh_hz: f64) -> Mat<f64> {
        self.monodromy_with_factors(mesh_hz).0
    }

    /// [`ParametricSystem::monodromy`] and the number of matrix exponentials multiplied
    /// to form it (one per constant segment, or one per Magnus step), for its rounding
    /// bound. Through the repeated healthy periods the count is that of the product over
    /// every segment: `M_h^r` carries the rounding of `M_h` `r` times.
    fn monodromy_with_factors(&self, mesh_hz: f64) -> (Mat<f64>, usize) {
        self.monodromy_repeating_with_factors(mesh_hz)
            .unwrap_or_else(|| self.monodromy_segments_with_factors(mesh_hz))
    }

    /// The mesh periods `k` (of `0..period`) that a damage window of some mesh overlaps
    /// by more than 1e-12 mesh periods (the breakpoints' own resolution: a window that ends
    /// exactly where a period starts leaves that period healthy).
    fn damaged_periods(&self) -> Vec<bool> {
        let q = f64::from(self.schedule.period);
        (0..self.schedule.period)
            .map(|k| {
                self.schedule.meshes.iter().any(|m| match m.window {
                    Some((start, extent, depth)) if depth != 0.0 => {
                        let a = (f64::from(k) - start).rem_euclid(q);
                        a < extent - 1e-12 || a + 1.0 > q + 1e-12
                    }
                    _ => false,
                })
            })
            .collect()
    }

    /// [`ParametricSystem::monodromy`] through the repeated healthy mesh periods: the
    /// product over the mesh periods `k = 0..q`, each damaged one from its constant
    /// segments (cut at the integers), each run of `r` healthy ones as `M_h^r`, `M_h` the
    /// map over one healthy mesh period. `None` when it does not apply (a smooth
    /// waveform, a base period of one mesh period, or no healthy mesh period).
    pub fn monodromy_repeating(&self, mesh_hz: f64) -> Option<Mat<f64>> {
        self.monodromy_repeating_with_factors(mesh_hz).map(|x| x.0)
    }

    fn monodromy_repeating_with_factors(&self, mesh_hz: f64) -> Option<(Mat<f64>, usize)> {
        let period = self.schedule.period as usize;
        if !self.schedule.piecewise_constant() || period < 2 {
            return None;
        }
        let damaged = self.damaged_periods();
        let healthy = damaged.iter().position(|d| !d)?;
        let q = period as f64;
        let n2 = 2 * self.n();
        let mut bp = self.schedule.breakpoints();
        bp.extend((1..period).map(|k| k as f64));
        bp.sort_by(f64::total_cmp);
        bp.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        let mut a = Mat::<f64>::zeros(n2, n2);
        // The map over the segments inside mesh period k.
        let mut period_map = |k: usize| {
            let (lo, hi) = (k as f64, (k + 1) as f64);
            let mut phi = Mat::<f64>::identity(n2, n2);
            let mut count = 0usize;
            for (i, &t0) in bp.iter().enumerate() {
                let t1 = if i + 1 < bp.len() { bp[i + 1] } else { q };
                if t1 <= t0 || t0 < lo - 1e-12 || t1 > hi + 1e-12 {
                    continue;
                }
                self.state_matrix(0.5 * (t0 + t1), &mut a);
                let h = (t1 - t0) / mesh_hz;
                let e = expm::expm(&Mat::from_fn(n2, n2, |r, c| a[(r, c)] * h));
                phi = &e * &phi;
                count += 1;
            }
            (phi, count)
        };
        let (mh, per_healthy) = period_map(healthy);
        let mut phi = Mat::<f64>::identity(n2, n2);
        let mut factors = 0usize;
        let mut k = 0;
        while k < period {
            if damaged[k] {
                let (m, c) = period_map(k);
                phi = &m * &phi;
                factors += c;
                k += 1;
            } else {
                let r = damaged[k..].iter().take_while(|d| !**d).count();
                phi = &power(&mh, r) * &phi;
                factors += r * per_healthy;
                k += r;
            }
        }
        Some((phi, factors))
    }

    /// The monodromy matrix as the product over every constant segment of the base period
    /// (or the Magnus steps of a smooth waveform): the reference of
    /// [`ParametricSystem::monodromy_repeating`].
    pub fn monodromy_segments(&self, mesh_hz: f64) -> Mat<f64> {
        self.monodromy_segments_with_factors(mesh_hz).0
    }

    fn monodromy_segments_with_factors(&self, mesh_hz: f64) -> (Mat<f64>, usize) {
        let mut factors = 0usize;
        let n2 = 2 * self.n();
        let q = f64::from(self.schedule.period);
        let mut phi = Mat::<f64>::identity(n2, n2);
        let mut a = Mat::<f64>::zeros(n2, n2);
        let bp = self.schedule.breakpoints();
        let seconds = |dtau: f64| dtau / mesh_hz;
        let omega_max = self.omega.iter().cloned().fold(0.0, f64::max);
        for (i, &t0) in bp.iter().enumerate() {
            let t1 = if i + 1 < bp.len() { bp[i + 1] } else { q };
            if t1 <= t0 {
                continue;
            }
            if self.schedule.piecewise_constant() {
                self.state_matrix(0.5 * (t0 + t1), &mut a);
                let h = seconds(t1 - t0);
                let e = expm::expm(&Mat::from_fn(n2, n2, |r, c| a[(r, c)] * h));
                phi = &e * &phi;
                factors += 1;
            } else {
                // Fourth-order Magnus, on the steps of the sweep's integrator (at least).
                let per_period = (SMOOTH_SWEEP_STEPS * self.smooth_harmonics()) as f64;
                let steps = ((t1 - t0) * per_period)
                    .max(seconds(t1 - t0) * omega_max / 2.0)
                    .ceil()
                    .max(1.0) as usize;
                let dt = (t1 - t0) / steps as f64;
                let h = seconds(dt);
                let (g1, g2) = (0.5 - 3f64.sqrt() / 6.0, 0.5 + 3f64.sqrt() / 6.0);
                let mut a2 = Mat::<f64>::zeros(n2, n2);
                for k in 0..steps {
                    let t = t0 + k as f64 * dt;
                    self.state_matrix(t + g1 * dt, &mut a);
                    self.state_matrix(t + g2 * dt, &mut a2);
                    let comm = &(&a2 * &a) - &(&a * &a2);
                    let c = 3f64.sqrt() / 12.0 * h * h;
                    let om = Mat::from_fn(n2, n2, |r, s| {
                        0.5 * h * (a[(r, s)] + a2[(r, s)]) + c * comm[(r, s)]
                    });
                    phi = &expm::expm(&om) * &phi;
                }
                factors += steps;
            }
        }
        (phi, factors)
    }

    fn smooth_harmonics(&self) -> usize {
        match &self.schedule.waveform {
            crate::stiffness::Waveform::Fourier { coefficients } => coefficients.len().max(1),
            crate::stiffness::Waveform::Geometry {
                sun_planet,
                ring_planet,
            } => sun_planet.len().max(ring_planet.len()).max(1),
            _ => 1,
        }
    }

    /// Spectral radius of the monodromy matrix, its rounding bound
    /// ([`rounding_bound`]) and the growth rate `ln(rho) / T` (1/s).
    pub fn floquet(&self, mesh_hz: f64) -> Floquet {
        let (phi, factors) = self.monodromy_with_factors(mesh_hz);
        let rho = phi
            .eigenvalues()
            .map(|ev| ev.iter().map(|z| z.norm()).fold(0.0, f64::max))
            .unwrap_or(f64::NAN);
        let bound = rounding_bound(phi.nrows(), factors, phi.norm_l2());
        self.floquet_from_radius(rho, bound, mesh_hz)
    }

    /// The Floquet result of a spectral radius and its rounding bound at `mesh_hz`
    /// (growth rate `ln(rho) / T`).
    pub fn floquet_from_radius(&self, rho: f64, rounding: f64, mesh_hz: f64) -> Floquet {
        let period = f64::from(self.schedule.period) / mesh_hz;
        Floquet {
            spectral_radius: rho,
            rounding,
            growth_rate: rho.ln() / period,
        }
    }

    /// The perturbation prediction of the largest Floquet exponent (1/s) at `mesh_hz`,
    /// from the coupling matrices of the current schedule.
    pub fn perturbation_growth(&self, mesh_hz: f64, prediction: &Prediction) -> f64 {
        self.perturbation_growth_among(mesh_hz, prediction.combinations.iter())
    }

    /// [`ParametricSystem::perturbation_growth`] over some of the combinations only.
    pub fn perturbation_growth_among<'a>(
        &self,
        mesh_hz: f64,
        combinations: impl Iterator<Item = &'a Combination>,
    ) -> f64 {
        let omega_b = TAU * mesh_hz / f64::from(self.schedule.period);
        let mut best = self.slowest_decay();
        for c in combinations {
            let sigma = c.harmonic as f64 * omega_b - (c.wa + c.wb);
            let (mean, gamma, delta) = c.terms(self.zeta);
            // Re sqrt(z) for z = Gamma^2 + (delta + i sigma / 2)^2, in real arithmetic.
            let re = gamma * gamma + delta * delta - 0.25 * sigma * sigma;
            let im = delta * sigma;
            // Re sqrt(z) = sqrt((|z| + re) / 2), or |im| / (2 sqrt((|z| - re) / 2)) for
            // re < 0, where the first form cancels (far from tuning, |z| ~ -re ~ sigma^2:
            // it returned rounding noise of order sqrt(1e-16) sigma). |z| without libm's
            // hypot, which costs more than the rest of the loop (no overflow here).
            let modulus = (re * re + im * im).sqrt();
            let root_re = if re >= 0.0 {
                (0.5 * (modulus + re)).sqrt()
            } else {
                let t = (0.5 * (modulus - re)).sqrt();
                if t > 0.0 {
                    0.5 * im.abs() / t
                } else {
                    0.0
                }
            };
            best = best.max(-mean + root_re);
        }
        best
    }

    /// Per mesh frequency of `mesh_hz`, the indices of `prediction`'s combinations that
    /// can raise [`ParametricSystem::perturbation_growth`] there by more than
    /// [`GROWTH_PRUNING`] times the slowest modal decay. A combination's exponent
    /// `-(mu_a + mu_b)/2 + Re sqrt(Gamma^2 + (delta + i sigma/2)^2)` falls monotonically
    /// with the detuning `|sigma|` (towards `-min(mu_a, mu_b)`, never above the slowest
    /// decay), so it exceeds the slowest decay plus the margin only within a band
    /// `|h Omega_b - omega_a - omega_b| < sigma_max`, from `Re sqrt(z) = u`:
    /// `sigma^2 = 4 (Gamma^2 + delta^2 - u^2) u^2 / (u^2 - delta^2)`. The growth over the
    /// listed combinations differs from the growth over all by at most the margin.
    pub fn combinations_near(&self, prediction: &Prediction, mesh_hz: &[f64]) -> Vec<Vec<u32>> {
        let base = self.slowest_decay();
        let tol = GROWTH_PRUNING * base.abs().max(f64::MIN_POSITIVE);
        let q = f64::from(self.schedule.period);
        let mut order: Vec<usize> = (0..mesh_hz.len()).collect();
        order.sort_by(|&a, &b| mesh_hz[a].total_cmp(&mesh_hz[b]));
        let sorted: Vec<f64> = order.iter().map(|&k| mesh_hz[k]).collect();
        let mut near = vec![Vec::new(); mesh_hz.len()];
        for (i, c) in prediction.combinations.iter().enumerate() {
            let (mean, gamma, delta) = c.terms(self.zeta);
            let u = base + mean + tol;
            let top = gamma * gamma + delta * delta - u * u;
            if top <= 0.0 {
                // Never above the slowest decay plus the margin, even in tune.
                continue;
            }
            let below = u * u - delta * delta;
            let sigma_max = if below > 0.0 {
                (4.0 * top * u * u / below).sqrt()
            } else {
                f64::INFINITY
            };
            // The band in mesh frequency, widened by 1e-9 for rounding.
            let centre = c.wa + c.wb;
            let to_hz = q / (TAU * c.harmonic as f64);
            let lo = (centre - sigma_max) * to_hz * (1.0 - 1e-9);
            let hi = (centre + sigma_max) * to_hz * (1.0 + 1e-9);
            let first = sorted.partition_point(|&f| f < lo);
            for &k in &order[first..] {
                if mesh_hz[k] > hi {
                    break;
                }
                near[k].push(i as u32);
            }
        }
        near
    }

    /// `-min_k zeta omega_k`: the growth rate without any combination.
    fn slowest_decay(&self) -> f64 {
        -self
            .omega
            .iter()
            .map(|w| self.zeta * w)
            .fold(f64::INFINITY, f64::min)
    }

    /// [`ParametricSystem::relevant_combinations`] of [`Prediction::new`], without the
    /// eigenvalue problems of the blocks that cannot contribute: every singular value of a
    /// block is at most its Frobenius norm, so a block whose norm lies below the singular
    /// value a combination of its two mode groups needs to be kept is skipped (with a
    /// margin of 1e-9 for rounding). A damaged gear's hundreds of base harmonics couple
    /// most mode groups only weakly; the result is the same combinations, in the same order.
    pub fn relevant_prediction(&self, coupling: &Coupling) -> Prediction {
        let base = self.slowest_decay();
        let mg = &coupling.mode_groups;
        let n = coupling.n();
        let all = Prediction::collect(coupling, |h, a, b| {
            let dh = &coupling.d[h - 1];
            let (wa, wb) = (mg[a].1, mg[b].1);
            let (mua, mub) = (self.zeta * wa, self.zeta * wb);
            let delta = 0.5 * (mua - mub);
            let t = base - 1e-9 * base.abs() + 0.5 * (mua + mub);
            let gamma_min = if t > 0.0 {
                (t * t - delta * delta).max(0.0).sqrt()
            } else {
                0.0
            };
            let s_min = 4.0 * (wa * wb).sqrt() * gamma_min;
            let frobenius = mg[b]
                .0
                .iter()
                .flat_map(|&j| mg[a].0.iter().map(move |&k| dh[j * n + k].norm_sqr()))
                .sum::<f64>()
                .sqrt();
            frobenius * (1.0 + 1e-9) >= s_min
        });
        self.relevant_combinations(&all)
    }

    /// The combinations of `prediction` that can raise
    /// [`ParametricSystem::perturbation_growth`] above the slowest modal decay at some
    /// speed: since `Re sqrt(Gamma^2 + (delta + i sigma/2)^2) <= sqrt(Gamma^2 + delta^2)`,
    /// a combination with `-(mu_a + mu_b)/2 + sqrt(Gamma^2 + delta^2) <= -min zeta omega`
    /// never does, at any detuning. The growth computed from the result is identical.
    pub fn relevant_combinations(&self, prediction: &Prediction) -> Prediction {
        let base = self.slowest_decay();
        Prediction {
            combinations: prediction
                .combinations
                .iter()
                .filter(|c| {
                    let (mean, gamma, delta) = c.terms(self.zeta);
                    let bound = -mean + (gamma * gamma + delta * delta).sqrt();
                    // Kept unless clearly below: a margin far above the rounding of both.
                    bound > base - 1e-9 * base.abs()
                })
                .copied()
                .collect(),
        }
    }
}

/// The constant segments of a piecewise-constant system, each state matrix brought once
/// to real block-diagonal form, for sweeping the speed. Each `A_i` has conjugate pairs
/// `sigma +- i w` (positive stiffness, damping below critical), so with the real basis
/// `V_i = [Re v, Im v, ...]`, `exp(A_i h) = V_i R_i(h) V_i^-1` with `R_i(h)` the 2 x 2
/// blocks `e^{sigma h} [[cos w h, sin w h], [-sin w h, cos w h]]`. Pairs that coincide
/// (the repeated modes of a symmetric gear set) have no well-defined eigenvectors of
/// their own: such a cluster gets an orthonormal basis of its invariant subspace instead
/// and a small full block `C` of `V^-1 A V`, whose exponential `exp(C h)` is taken at
/// each speed ([`Block`]). At every speed only the segment durations change, and the
/// monodromy is similar to `W_S R_S ... W_1 R_1` with `W_i = V_(i+1)^-1 V_i`: a few real
/// 2N x 2N products.
#[derive(Debug, Clone)]
pub struct SegmentSweep {
    n2: usize,
    durations: Vec<f64>,
    /// Per segment, its state (an index into `blocks`).
    states: Vec<usize>,
    /// Per state, its diagonal blocks in the order of its basis `V`'s columns.
    blocks: Vec<Vec<Block>>,
    /// Per segment, its link `W_i` (an index into `links`).
    link_of: Vec<usize>,
    /// The distinct links, row-major `n2 x n2`.
    links: Vec<Vec<f64>>,
    /// The order of the products: single segments, and runs that repeat the segments of
    /// one healthy mesh period (a damaged tooth), taken as one product raised to a power.
    program: Vec<Step>,
}

/// One diagonal block of a segment's real block-diagonal form.
#[derive(Debug, Clone, PartialEq)]
enum Block {
    /// A simple conjugate pair `sigma +- i w` on the columns `[Re v, Im v]`.
    Pair { sigma: f64, w: f64 },
    /// Coinciding pairs on an orthonormal basis of their invariant subspace: the
    /// exponential of their block `C` of `V^-1 A V`.
    Cluster(Box<expm::ClusterExp>),
}

impl Block {
    fn size(&self) -> usize {
        match self {
            Block::Pair { .. } => 2,
            Block::Cluster(c) => c.size(),
        }
    }
}

/// A block while the basis is assembled: a cluster's `C` is known only once `V^-1` is.
enum Layout {
    Pair {
        sigma: f64,
        w: f64,
    },
    /// `size / 2` coinciding pairs around `centre` (`sigma + i w`, the pairs' mean).
    Cluster {
        size: usize,
        centre: (f64, f64),
    },
}

impl Layout {
    fn size(&self) -> usize {
        match self {
            Layout::Pair { .. } => 2,
            Layout::Cluster { size, .. } => *size,
        }
    }
}

/// Conjugate pairs closer than this (relative to the largest eigenvalue modulus) may form
/// one [`Block::Cluster`]. The repeated modes of a symmetric gear set split by rounding,
/// about 1e-10 relative; distinct modes that close would leave an error the sweep's check
/// refuses.
const CLUSTER_TOLERANCE: f64 = 1e-7;

/// A real basis `V` of `a` (2n x 2n, n conjugate pairs) that brings it to block-diagonal
/// form `B`, with `V^-1` and the blocks; `None` when `a` has real eigenvalues, or no basis
/// found gives `||V^-1 A V - B|| <= SWEEP_BLOCK_LIMIT ||A||` with `V` conditioned better
/// than [`SWEEP_CONDITION_LIMIT`].
///
/// A simple pair takes the real and imaginary parts of its eigenvector. A cluster of `k`
/// coinciding pairs around `lambda` takes the `2k` right singular vectors of the real
/// matrix `(A - lambda I)(A - conj(lambda) I) = A^2 - 2 Re(lambda) A + |lambda|^2 I` with the
/// smallest singular values: an orthonormal basis of the cluster's real invariant
/// subspace, which is well determined even where the individual eigenvectors are not
/// (faer's eigenvectors of a double eigenvalue can miss `A v = lambda v` by 1e-4
/// relative, or be accurate but nearly parallel, which `V^-1` amplifies). Hand-written
/// because faer offers no invariant-subspace routine.
///
/// Three attempts, cheapest first (a simple pair costs one rotation per speed, a cluster
/// a small exponential): every pair simple; clusters around the pairs the first attempt
/// found in error; clusters of every coinciding pair.
fn real_block_basis(
    a: &Mat<f64>,
    n: usize,
    eye: &Mat<f64>,
) -> Option<(Mat<f64>, Mat<f64>, Vec<Block>)> {
    let n2 = 2 * n;
    let evd = a.eigen().ok()?;
    let upper: Vec<usize> = (0..n2).filter(|&k| evd.S()[k].im > 0.0).collect();
    if upper.len() != n {
        return None;
    }
    let basis = |joinable: &[bool]| assemble_block_basis(a, &evd, &upper, joinable, eye);
    match basis(&vec![false; n]) {
        Ok(found) => return Some(found),
        Err(Some(bad)) => {
            if let Ok(found) = basis(&bad) {
                return Some(found);
            }
        }
        Err(None) => {}
    }
    basis(&vec![true; n]).ok()
}

/// [`real_block_basis`] with clusters of the coinciding pairs among which at least one is
/// `joinable`. On failure, the pairs whose rows or columns of `V^-1 A V - B` are in error
/// (`None` when the basis is singular or ill-conditioned instead).
#[allow(clippy::type_complexity)]
fn assemble_block_basis(
    a: &Mat<f64>,
    evd: &faer::linalg::solvers::Eigen<f64>,
    upper: &[usize],
    joinable: &[bool],
    eye: &Mat<f64>,
) -> Result<(Mat<f64>, Mat<f64>, Vec<Block>), Option<Vec<bool>>> {
    let n = upper.len();
    let n2 = 2 * n;
    let lambda = |k: usize| evd.S()[upper[k]];
    let scale = (0..n).map(|k| lambda(k).norm()).fold(0.0, f64::max);
    // Clusters: connected components of "closer than the tolerance, one of them joinable".
    let mut cluster: Vec<usize> = (0..n).collect();
    for i in 0..n {
        for j in 0..i {
            if (joinable[i] || joinable[j])
                && (lambda(i) - lambda(j)).norm() <= CLUSTER_TOLERANCE * scale
            {
                let (ci, cj) = (cluster[i], cluster[j]);
                for c in cluster.iter_mut() {
                    if *c == ci {
                        *c = cj;
                    }
                }
            }
        }
    }
    let mut v = Mat::<f64>::zeros(n2, n2);
    let mut layout = Vec::new();
    let mut members_of = Vec::new();
    // A^2, for the clusters' invariant subspaces (computed once, when one is needed).
    let mut a2: Option<Mat<f64>> = None;
    let mut col = 0;
    let u = evd.U();
    for root in 0..n {
        let members: Vec<usize> = (0..n).filter(|&k| cluster[k] == root).collect();
        match members.len() {
            0 => continue,
            1 => {
                let k = members[0];
                for r in 0..n2 {
                    let z = u[(r, upper[k])];
                    v[(r, col)] = z.re;
                    v[(r, col + 1)] = z.im;
                }
                layout.push(Layout::Pair {
                    sigma: lambda(k).re,
                    w: lambda(k).im,
                });
                col += 2;
            }
            k => {
                let size = 2 * k;
                if size > expm::SMALL {
                    return Err(None);
                }
                let mean = members.iter().map(|&m| lambda(m)).sum::<faer::c64>() / k as f64;
                let a2 = a2.get_or_insert_with(|| a * a);
                let q = Mat::from_fn(n2, n2, |r, c| {
                    let diag = if r == c { mean.norm_sqr() } else { 0.0 };
                    a2[(r, c)] - 2.0 * mean.re * a[(r, c)] + diag
                });
                let svd = q.svd().map_err(|_| None)?;
                let mut order: Vec<usize> = (0..n2).collect();
                order.sort_by(|&x, &y| svd.S()[x].total_cmp(&svd.S()[y]));
                for (j, &c) in order[..size].iter().enumerate() {
                    for r in 0..n2 {
                        v[(r, col + j)] = svd.V()[(r, c)];
                    }
                }
                layout.push(Layout::Cluster {
                    size,
                    centre: (mean.re, mean.im),
                });
                col += size;
            }
        }
        members_of.push(members);
    }
    let inv = faer::linalg::solvers::Solve::solve(&v.partial_piv_lu(), eye);
    let cond = v.norm_l2() * inv.norm_l2();
    if !(cond.is_finite() && cond < SWEEP_CONDITION_LIMIT) {
        return Err(None);
    }
    // V^-1 A V: the clusters' blocks are taken from it, and what lies outside the blocks
    // (or differs from a simple pair's [[sigma, w], [-w, sigma]]) is the error.
    let mut e = &inv * &(a * &v);
    let mut c0 = 0;
    let mut starts = Vec::new();
    let mut blocks = Vec::with_capacity(layout.len());
    for l in &layout {
        let m = l.size();
        starts.push(c0);
        blocks.push(match *l {
            Layout::Pair { sigma, w } => {
                e[(c0, c0)] -= sigma;
                e[(c0, c0 + 1)] -= w;
                e[(c0 + 1, c0)] += w;
                e[(c0 + 1, c0 + 1)] -= sigma;
                Block::Pair { sigma, w }
            }
            Layout::Cluster { centre, .. } => {
                let matrix = (0..m * m).map(|k| e[(c0 + k / m, c0 + k % m)]).collect();
                for i in 0..m {
                    for j in 0..m {
                        e[(c0 + i, c0 + j)] = 0.0;
                    }
                }
                Block::Cluster(Box::new(expm::ClusterExp::new(
                    matrix, m, centre.0, centre.1,
                )))
            }
        });
        c0 += m;
    }
    let limit = SWEEP_BLOCK_LIMIT * a.norm_l2();
    let error = e.norm_l2();
    if error.is_nan() || limit.is_nan() {
        return Err(None);
    }
    if error > limit {
        // Each block's share: the norms of its rows and columns of the error.
        let mut bad = vec![false; n];
        for ((block, &c0), members) in blocks.iter().zip(&starts).zip(&members_of) {
            let m = block.size();
            let share = (0..n2)
                .flat_map(|r| (c0..c0 + m).map(move |c| (r, c)))
                .map(|(r, c)| e[(r, c)].powi(2) + e[(c, r)].powi(2))
                .sum::<f64>()
                .sqrt();
            if share > limit / (n as f64).sqrt() {
                for &k in members {
                    bad[k] = true;
                }
            }
        }
        return Err(Some(bad));
    }
    Ok((v, inv, blocks))
}

/// One step of a [`SegmentSweep`]'s product.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Step {
    /// Segment `i`.
    Single(usize),
    /// Segments `start..start + len`, `count` times over. `block`: the `start` of the
    /// first run of the program with the same segments (the same states and durations
    /// within the same tolerance as the repetitions of a run), whose block product and
    /// powers serve this run too (a damaged ring's tooth meets each planet in turn, and
    /// the healthy stretches between are the same block). `exit`: the link (an index into
    /// the sweep's links) from the basis of segment `start`'s state, where the block's
    /// product ends, to that of the segment after the run.
    Repeat {
        start: usize,
        len: usize,
        count: usize,
        block: usize,
        exit: usize,
    },
}

impl SegmentSweep {
    /// The same sweep with every segment taken one by one (the reference of the repeated
    /// runs).
    pub fn every_segment(&self) -> SegmentSweep {
        SegmentSweep {
            program: (0..self.durations.len()).map(Step::Single).collect(),
            ..self.clone()
        }
    }

    /// Whether some run of segments is taken as a power.
    pub fn has_repeats(&self) -> bool {
        self.program
            .iter()
            .any(|s| matches!(s, Step::Repeat { .. }))
    }
}

/// The product program of a sweep: runs of `len`-segment blocks that repeat exactly (same
/// states, durations equal to 1e-12 relative) become powers; `len` 0 gives single steps.
fn program(states: &[usize], durations: &[f64], len: usize) -> Vec<Step> {
    let s = states.len();
    let same = |a: usize, b: usize| {
        states[a] == states[b]
            && (durations[a] - durations[b]).abs()
                <= 1e-12 * durations[a].abs().max(durations[b].abs())
    };
    let mut out = Vec::new();
    let mut i = 0;
    while i < s {
        if len > 0 && i + 2 * len <= s {
            let mut count = 1;
            while i + (count + 1) * len <= s && (0..len).all(|j| same(i + j, i + count * len + j)) {
                count += 1;
            }
            if count >= 2 {
                let block = out
                    .iter()
                    .find_map(|step| match *step {
                        Step::Repeat { start, len: l, .. }
                            if l == len && (0..len).all(|j| same(start + j, i + j)) =>
                        {
                            Some(start)
                        }
                        _ => None,
                    })
                    .unwrap_or(i);
                out.push(Step::Repeat {
                    start: i,
                    len,
                    count,
                    block,
                    // Set once the links are known.
                    exit: usize::MAX,
                });
                i += count * len;
                continue;
            }
        }
        out.push(Step::Single(i));
        i += 1;
    }
    out
}

/// Work space of [`ParametricSystem::spectral_radius_swept`] (reused across points).
#[derive(Debug, Clone, Default)]
pub struct SweepScratch {
    x: Vec<f64>,
    y: Vec<f64>,
    block: Vec<f64>,
    /// The powers of the blocks formed at the current point: `(block, exponent, matrix)`,
    /// the first `powers_used` of them valid (the others' buffers kept for the next).
    powers: Vec<(usize, usize, Vec<f64>)>,
    powers_used: usize,
}

/// Steps per harmonic and mesh period of [`ParametricSystem::smooth_sweep`] in the map,
/// and the least of the Magnus products of [`ParametricSystem::floquet`] (which add steps
/// at slow speeds, where a period holds many periods of the fastest mode). The sweep's
/// step count cannot follow the speed (its matrices are decomposed once for every speed),
/// so it is set for the slowest. Measured against the converged value (2560 steps), the
/// paper's gearbox with the stiffness from its geometry (five harmonics, eps 0.224, a 58 Hz
/// mesh, rounding bound 2.7e-6): 32 steps per harmonic leave 4.8e-6, 64 leave 2.4e-7, 128
/// 1.4e-8; the Magnus products at 32 left 8.9e-6, 3.3 rounding bounds, and are why this is
/// 64 for them too.
pub const SMOOTH_SWEEP_STEPS: usize = 64;

/// Relative margin of [`ParametricSystem::combinations_near`]: a combination is left out
/// at a speed where it cannot raise the predicted growth rate above the slowest modal
/// decay by more than this fraction of it. (The first-order prediction's own error is far
/// larger; with a smaller margin the combinations of the slowest mode, which approach the
/// slowest decay from above, keep bands over most of the speeds, at a sixth of a damaged
/// map's time for nothing.)
pub const GROWTH_PRUNING: f64 = 1e-6;

/// Eigenvector matrices worse conditioned than this fall back to the matrix exponential.
const SWEEP_CONDITION_LIMIT: f64 = 1e7;
/// Block forms with a larger error `||V^-1 A V - B|| / ||A||` fall back to the matrix
/// exponential. Each segment's exponential then carries a relative error of about this
/// much, far below the rounding bound of the spectral radius (`sqrt((f + 1) n eps)`, 1e-7
/// and up). Separated eigenvalues give about 1e-15. Accurate but nearly parallel
/// eigenvectors of coinciding pairs (the paper model's full system) gave errors of 1e-9 to
/// 1e-6 through `V^-1`, and spectral radii 7 rounding bounds off the exponentials'; such
/// pairs become clusters.
const SWEEP_BLOCK_LIMIT: f64 = 1e-11;

impl ParametricSystem {
    /// Block-diagonalises the constant segments; `None` for smooth waveforms, real
    /// eigenvalues or an ill-conditioned basis (then [`ParametricSystem::floquet`] is used).
    pub fn segment_sweep(&self) -> Option<SegmentSweep> {
        if !self.schedule.piecewise_constant() {
            return None;
        }
        let n = self.n();
        let n2 = 2 * n;
        let q = f64::from(self.schedule.period);
        let bp = self.schedule.breakpoints();
        let mut durations = Vec::new();
        let mut a = Mat::<f64>::zeros(n2, n2);
        let eye = Mat::<f64>::identity(n2, n2);
        // Per segment: its start and its state (the meshes' values, an index into `seen`);
        // per state its basis, inverse and blocks, decomposed once.
        let mut starts = Vec::new();
        let mut states = Vec::new();
        let mut seen: Vec<Vec<u64>> = Vec::new();
        let mut bases: Vec<(Mat<f64>, Mat<f64>)> = Vec::new();
        let mut blocks = Vec::new();
        for (i, &t0) in bp.iter().enumerate() {
            let t1 = if i + 1 < bp.len() { bp[i + 1] } else { q };
            if t1 <= t0 {
                continue;
            }
            let mid = 0.5 * (t0 + t1);
            let key: Vec<u64> = (0..self.schedule.meshes.len())
                .map(|m| self.schedule.value(m, mid).to_bits())
                .collect();
            let state = match seen.iter().position(|k| *k == key) {
                Some(k) => k,
                None => {
                    self.state_matrix(mid, &mut a);
                    let (v, inv, b) = real_block_basis(&a, n, &eye)?;
                    bases.push((v, inv));
                    blocks.push(b);
                    seen.push(key);
                    seen.len() - 1
                }
            };
            starts.push(t0);
            states.push(state);
            durations.push(t1 - t0);
        }
        // Per segment the link to the next segment's basis, one per pair of states.
        let s = states.len();
        let mut pairs_seen: Vec<(usize, usize)> = Vec::new();
        let mut links: Vec<Vec<f64>> = Vec::new();
        // The link `V_to^-1 V_from` of a pair `(from, to)` of states, formed once.
        let mut link = |key: (usize, usize)| {
            pairs_seen
                .iter()
                .position(|k| *k == key)
                .unwrap_or_else(|| {
                    let w = &bases[key.1].1 * &bases[key.0].0;
                    links.push((0..n2 * n2).map(|k| w[(k / n2, k % n2)]).collect());
                    pairs_seen.push(key);
                    pairs_seen.len() - 1
                })
        };
        let link_of = (0..s)
            .map(|i| link((states[i], states[(i + 1) % s])))
            .collect();
        // With a damaged tooth: the segments that start in one healthy mesh period are the
        // block that repeats between the damage windows.
        let len = match self.damaged_periods().iter().position(|d| !d) {
            Some(k) if self.schedule.period > 1 => {
                let k = k as f64;
                starts.iter().filter(|&&t| t >= k && t < k + 1.0).count()
            }
            _ => 0,
        };
        let mut program = program(&states, &durations, len);
        // Each run's exit: from its first state's basis to the next segment's. The run's
        // last link `V_next^-1 V_last` is this exit times the block's own last link
        // `V_first^-1 V_last`, so the run is the block's power followed by the exit.
        for step in &mut program {
            if let Step::Repeat {
                start,
                len,
                count,
                exit,
                ..
            } = step
            {
                *exit = link((states[*start], states[(*start + *len * *count) % s]));
            }
        }
        Some(SegmentSweep {
            n2,
            durations,
            states,
            blocks,
            link_of,
            links,
            program,
        })
    }

    /// The map's sweep: [`ParametricSystem::segment_sweep`] for a piecewise-constant
    /// schedule, else [`ParametricSystem::smooth_sweep`] on [`SMOOTH_SWEEP_STEPS`] steps per
    /// harmonic of the waveform and mesh period; `None` where neither applies.
    pub fn sweep(&self) -> Option<SegmentSweep> {
        self.segment_sweep()
            .or_else(|| self.smooth_sweep(SMOOTH_SWEEP_STEPS * self.smooth_harmonics()))
    }

    /// The sweep of a smooth waveform (Fourier or geometry): the fourth-order
    /// commutator-free Magnus integrator of Blanes & Moan (2006) on `steps_per_period`
    /// equal steps per mesh period, each step the product of two exponentials of fixed
    /// matrices, `exp(h (a1 A_1 + a2 A_2)) exp(h (a2 A_1 + a1 A_2))` with `A_1`, `A_2` the
    /// state matrix at the step's Gauss points (`1/2 -+ sqrt(3)/6`) and `a1, a2 = (3 -+ 2
    /// sqrt(3)) / 12`. Those matrices do not depend on the speed (only `h` does), so each is
    /// block-diagonalised once, as a constant segment is, and every speed costs a product
    /// per exponential instead of a matrix exponential and a commutator per step. `None` for
    /// a piecewise-constant schedule, or where a matrix has real eigenvalues or an
    /// ill-conditioned basis (then [`ParametricSystem::floquet`] is used).
    pub fn smooth_sweep(&self, steps_per_period: usize) -> Option<SegmentSweep> {
        if self.schedule.piecewise_constant() || steps_per_period == 0 {
            return None;
        }
        let n = self.n();
        let n2 = 2 * n;
        let steps = self.schedule.period as usize * steps_per_period;
        let dt = f64::from(self.schedule.period) / steps as f64;
        let r3 = 3f64.sqrt();
        let (g1, g2) = (0.5 - r3 / 6.0, 0.5 + r3 / 6.0);
        let (w1, w2) = ((3.0 - 2.0 * r3) / 12.0, (3.0 + 2.0 * r3) / 12.0);
        let eye = Mat::<f64>::identity(n2, n2);
        let (mut a1, mut a2) = (Mat::<f64>::zeros(n2, n2), Mat::<f64>::zeros(n2, n2));
        let mut bases: Vec<(Mat<f64>, Mat<f64>)> = Vec::with_capacity(2 * steps);
        let mut blocks = Vec::with_capacity(2 * steps);
        for k in 0..steps {
            let t = k as f64 * dt;
            self.state_matrix(t + g1 * dt, &mut a1);
            self.state_matrix(t + g2 * dt, &mut a2);
            // The first factor applied weighs the earlier Gauss point more.
            for (c1, c2) in [(w2, w1), (w1, w2)] {
                let m = Mat::from_fn(n2, n2, |r, c| c1 * a1[(r, c)] + c2 * a2[(r, c)]);
                let (v, inv, b) = real_block_basis(&m, n, &eye)?;
                bases.push((v, inv));
                blocks.push(b);
            }
        }
        let s = bases.len();
        let links: Vec<Vec<f64>> = (0..s)
            .map(|i| {
                let w = &bases[(i + 1) % s].1 * &bases[i].0;
                (0..n2 * n2).map(|k| w[(k / n2, k % n2)]).collect()
            })
            .collect();
        Some(SegmentSweep {
            n2,
            durations: vec![dt; s],
            states: (0..s).collect(),
            blocks,
            link_of: (0..s).collect(),
            links,
            program: (0..s).map(Step::Single).collect(),
        })
    }

    /// [`ParametricSystem::floquet`] through a prepared sweep.
    pub fn floquet_swept(&self, sweep: &SegmentSweep, mesh_hz: f64) -> Floquet {
        let (rho, bound) = self.spectral_radius_swept(sweep, mesh_hz, &mut SweepScratch::default());
        self.floquet_from_radius(rho, bound, mesh_hz)
    }

    /// The monodromy's spectral radius through a prepared sweep and its rounding bound
    /// ([`rounding_bound`], for the product `W_S R_S ... W_1 R_1` whose eigenvalues are
    /// computed), with reusable work space (no allocation once `scratch` has grown to
    /// size, except inside the eigenvalue routine's small buffers).
    pub fn spectral_radius_swept(
        &self,
        sweep: &SegmentSweep,
        mesh_hz: f64,
        scratch: &mut SweepScratch,
    ) -> (f64, f64) {
        let n2 = sweep.n2;
        let SweepScratch {
            x,
            y,
            block,
            powers,
            powers_used,
        } = scratch;
        // Powers of equal blocks are formed once at this speed.
        *powers_used = 0;
        x.clear();
        x.resize(n2 * n2, 0.0);
        y.clear();
        y.resize(n2 * n2, 0.0);
        for i in 0..n2 {
            x[i * n2 + i] = 1.0;
        }
        for step in &sweep.program {
            match *step {
                Step::Single(i) => apply_segment(sweep, i, mesh_hz, x, y),
                Step::Repeat {
                    len,
                    count,
                    block: id,
                    exit,
                    ..
                } => {
                    // The block's product from the identity, raised to `count`, applied;
                    // then the exit link to the basis of the segment after the run (a
                    // different state). A power already formed for an equal block is
                    // reused.
                    let cached = powers[..*powers_used]
                        .iter()
                        .position(|(b, e, _)| *b == id && *e == count);
                    let at = match cached {
                        Some(at) => at,
                        None => {
                            block.clear();
                            block.resize(n2 * n2, 0.0);
                            for i in 0..n2 {
                                block[i * n2 + i] = 1.0;
                            }
                            for i in id..id + len {
                                apply_segment(sweep, i, mesh_hz, block, y);
                            }
                            if *powers_used == powers.len() {
                                powers.push((0, 0, Vec::new()));
                            }
                            let slot = &mut powers[*powers_used];
                            (slot.0, slot.1) = (id, count);
                            matrix_power(block, count, n2, &mut slot.2, y);
                            *powers_used += 1;
                            *powers_used - 1
                        }
                    };
                    multiply(&powers[at].2, x, n2, y);
                    std::mem::swap(x, y);
                    multiply(&sweep.links[exit], x, n2, y);
                    std::mem::swap(x, y);
                }
            }
        }
        y.copy_from_slice(x);
        let frobenius = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        let rho = hqr::spectral_radius(y, n2).unwrap_or_else(|| {
            Mat::from_fn(n2, n2, |i, j| x[i * n2 + j])
                .eigenvalues()
                .map(|ev| ev.iter().map(|z| z.norm()).fold(0.0, f64::max))
                .unwrap_or(f64::NAN)
        });
        (rho, rounding_bound(n2, sweep.durations.len(), frobenius))
    }
}

/// Bound on the rounding error of a computed spectral radius: `||Phi||_F sqrt((f + 1) n
/// eps)` for an `n x n` monodromy `Phi` formed as a product of `f` factors, `eps` the
/// machine epsilon (`f64::EPSILON`).
///
/// Each of the `f` products is exact to within `n eps` of the product of its factors'
/// norms, and the Hessenberg QR iteration is backward stable to about `n eps ||Phi||`, so
/// the computed multipliers are exact for a matrix within `E = (f + 1) n eps ||Phi||_F` of
/// the monodromy. A simple, well-conditioned multiplier moves by about `E`; a double one
/// moves by up to `sqrt(E ||Phi||)`, and a neutral (undamped) gearbox has double
/// multipliers on the unit circle: its symmetric pairs, identical parts, and the
/// multipliers that meet at every tongue edge. The bound is that square root. Measured on
/// undamped maps of the paper and planar models (rectangular and cosine waveforms, eps 0
/// to 0.3), neutral radii stay within `1e-6` of the bound from 1 on the split parts the
/// map computes and within `2e-3` of it on the full system, and the weakest genuine
/// instability lies 150 times above it or more. A spectral radius within this bound of 1
/// is neutral: rounding cannot decide between stable and unstable.
pub fn rounding_bound(n: usize, factors: usize, frobenius_norm: f64) -> f64 {
    frobenius_norm * ((factors as f64 + 1.0) * n as f64 * f64::EPSILON).sqrt()
}

/// One segment of a sweep applied to `x` (row-major `n2 x n2`): the exponentials of its
/// diagonal blocks, then `x <- W_i x` (through `y`).
fn apply_segment(sweep: &SegmentSweep, i: usize, mesh_hz: f64, x: &mut Vec<f64>, y: &mut Vec<f64>) {
    let n2 = sweep.n2;
    let d = sweep.durations[i];
    let blocks = &sweep.blocks[sweep.states[i]];
    let w = &sweep.links[sweep.link_of[i]];
    let h = d / mesh_hz;
    let mut r0 = 0;
    for block in blocks {
        match *block {
            // B's 2 x 2 block on (Re v, Im v) is [[sigma, w], [-w, sigma]], whose
            // exponential is e^{sigma h} [[cos, sin], [-sin, cos]] (w h).
            Block::Pair { sigma, w: om } => {
                let g = (sigma * h).exp();
                let (sn, c) = (om * h).sin_cos();
                let (c, sn) = (c * g, sn * g);
                let (lo, hi) = x.split_at_mut((r0 + 1) * n2);
                let (row0, row1) = (&mut lo[r0 * n2..], &mut hi[..n2]);
                for (a, b) in row0.iter_mut().zip(row1.iter_mut()) {
                    let (x0, x1) = (*a, *b);
                    *a = c * x0 + sn * x1;
                    *b = -sn * x0 + c * x1;
                }
            }
            Block::Cluster(ref cluster) => {
                let size = cluster.size();
                let mut e = [0.0; expm::SMALL * expm::SMALL];
                cluster.exp_into(h, &mut e[..size * size]);
                // x[rows, :] <- E x[rows, :], row by row on contiguous rows (the old rows
                // kept in `y`, which the product below overwrites anyway).
                let rows = r0 * n2..(r0 + size) * n2;
                y.clear();
                y.extend_from_slice(&x[rows]);
                for r in 0..size {
                    let row = &mut x[(r0 + r) * n2..(r0 + r + 1) * n2];
                    row.iter_mut().for_each(|v| *v = 0.0);
                    for l in 0..size {
                        let el = e[r * size + l];
                        for (v, o) in row.iter_mut().zip(&y[l * n2..(l + 1) * n2]) {
                            *v += el * o;
                        }
                    }
                }
            }
        }
        r0 += block.size();
    }
    multiply(w, x, n2, y);
    std::mem::swap(x, y);
}

/// `out = a b`, all row-major `n2 x n2`, through faer's matrix product (SIMD kernels, no
/// allocation at these sizes).
fn multiply(a: &[f64], b: &[f64], n2: usize, out: &mut Vec<f64>) {
    use faer::{Accum, MatMut, MatRef, Par};
    out.clear();
    out.resize(n2 * n2, 0.0);
    faer::linalg::matmul::matmul(
        MatMut::from_row_major_slice_mut(out, n2, n2),
        Accum::Replace,
        MatRef::from_row_major_slice(a, n2, n2),
        MatRef::from_row_major_slice(b, n2, n2),
        1.0,
        Par::Seq,
    );
}

/// `out = base^count` (count >= 1) by repeated squaring; `base` and `tmp` are overwritten.
fn matrix_power(
    base: &mut Vec<f64>,
    count: usize,
    n2: usize,
    out: &mut Vec<f64>,
    tmp: &mut Vec<f64>,
) {
    let mut first = true;
    let mut r = count;
    while r > 0 {
        if r & 1 == 1 {
            if first {
                out.clear();
                out.extend_from_slice(base);
                first = false;
            } else {
                multiply(base, out, n2, tmp);
                std::mem::swap(out, tmp);
            }
        }
        r >>= 1;
        if r > 0 {
            multiply(base, base, n2, tmp);
            std::mem::swap(base, tmp);
        }
    }
}

/// `m^r` (r >= 1) by repeated squaring.
fn power(m: &Mat<f64>, r: usize) -> Mat<f64> {
    let mut base = m.clone();
    let mut out: Option<Mat<f64>> = None;
    let mut r = r;
    while r > 0 {
        if r & 1 == 1 {
            out = Some(match out {
                Some(o) => &base * &o,
                None => base.clone(),
            });
        }
        r >>= 1;
        if r > 0 {
            base = &base * &base;
        }
    }
    out.unwrap_or_else(|| Mat::identity(m.nrows(), m.ncols()))
}

/// Floquet result at one operating point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Floquet {
    /// Largest modulus of the monodromy matrix's eigenvalues.
    pub spectral_radius: f64,
    /// Bound on the rounding error of `spectral_radius` ([`rounding_bound`]).
    pub rounding: f64,
    /// `ln(rho) / T`, 1/s (positive: growing, when `unstable`).
    pub growth_rate: f64,
}

impl Floquet {
    /// Unstable: the spectral radius exceeds 1 by more than its rounding bound. A radius
    /// within the bound of 1 is neutral (an undamped system off its tongues), below it
    /// stable.
    pub fn unstable(&self) -> bool {
        self.spectral_radius > 1.0 + self.rounding
    }
}

/// One sum or principal combination for the perturbation prediction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Combination {
    /// Base harmonic.
    pub harmonic: usize,
    /// Frequencies of the two groups, rad/s.
    pub wa: f64,
    /// Second group's frequency, rad/s.
    pub wb: f64,
    /// Singular value of the coupling block (one entry per singular value).
    pub singular: f64,
}

impl Combination {
    /// `((mu_a + mu_b) / 2, Gamma, delta)` at modal damping ratio `zeta`: the mean modal
    /// decay, the coupling `s / (4 sqrt(w_a w_b))` and the half-difference of the decays.
    fn terms(&self, zeta: f64) -> (f64, f64, f64) {
        let (mua, mub) = (zeta * self.wa, zeta * self.wb);
        let gamma = self.singular / (4.0 * (self.wa * self.wb).sqrt());
        (0.5 * (mua + mub), gamma, 0.5 * (mua - mub))
    }
}

/// The sum and principal combinations of a coupling.
#[derive(Debug, Clone, Default)]
pub struct Prediction {
    /// All of them, with every singular value of each block.
    pub combinations: Vec<Combination>,
}

impl Prediction {
    /// Collects the sum and principal combinations of a coupling.
    pub fn new(coupling: &Coupling) -> Self {
        Self::collect(coupling, |_, _, _| true)
    }

    /// The combinations of the blocks `(h, a, b)` (base harmonic, mode groups `a <= b`)
    /// that `solve` accepts, from the singular values of each accepted block.
    fn collect(coupling: &Coupling, solve: impl Fn(usize, usize, usize) -> bool) -> Self {
        let mut combinations = Vec::new();
        let mg = &coupling.mode_groups;
        for h in 1..=coupling.d.len() {
            for a in 0..mg.len() {
                for b in a..mg.len() {
                    if !solve(h, a, b) {
                        continue;
                    }
                    for s in coupling.block_singular_values(h, &mg[a].0, &mg[b].0) {
                        if s > 0.0 {
                            combinations.push(Combination {
                                harmonic: h,
                                wa: mg[a].1,
                                wb: mg[b].1,
                                singular: s,
                            });
                        }
                    }
                }
            }
        }
        Prediction { combinations }
    }
}
