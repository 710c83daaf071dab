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
                // Fourth-order Magnus.
                let per_period = 32.0 * self.smooth_harmonics() as f64;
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
        let omega_b = TAU * mesh_hz / f64::from(self.schedule.period);
        let mut best = self.slowest_decay();
        for c in &prediction.combinations {
            let sigma = c.harmonic as f64 * omega_b - (c.wa + c.wb);
            let (mua, mub) = (self.zeta * c.wa, self.zeta * c.wb);
            let gamma = c.singular / (4.0 * (c.wa * c.wb).sqrt());
            let delta = 0.5 * (mua - mub);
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
            best = best.max(-0.5 * (mua + mub) + root_re);
        }
        best
    }

    /// `-min_k zeta omega_k`: the growth rate without any combination.
    fn slowest_decay(&self) -> f64 {
        -self
            .omega
            .iter()
            .map(|w| self.zeta * w)
            .fold(f64::INFINITY, f64::min)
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
                    let (mua, mub) = (self.zeta * c.wa, self.zeta * c.wb);
                    let gamma = c.singular / (4.0 * (c.wa * c.wb).sqrt());
                    let delta = 0.5 * (mua - mub);
                    let bound = -0.5 * (mua + mub) + (gamma * gamma + delta * delta).sqrt();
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
/// blocks `e^{sigma h} [[cos w h, sin w h], [-sin w h, cos w h]]`. At every speed only
/// the segment durations change, and the monodromy is similar to
/// `W_S R_S ... W_1 R_1` with `W_i = V_(i+1)^-1 V_i`: a few real 2N x 2N products.
#[derive(Debug, Clone)]
pub struct SegmentSweep {
    n2: usize,
    durations: Vec<f64>,
    /// Per segment, per pair: `(sigma, w)`.
    pairs: Vec<Vec<(f64, f64)>>,
    /// `W_i`, row-major `n2 x n2`.
    links: Vec<Vec<f64>>,
    /// The order of the products: single segments, and runs that repeat the segments of
    /// one healthy mesh period (a damaged tooth), taken as one product raised to a power.
    program: Vec<Step>,
}

/// One step of a [`SegmentSweep`]'s product.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Step {
    /// Segment `i`.
    Single(usize),
    /// Segments `start..start + len`, `count` times over.
    Repeat {
        start: usize,
        len: usize,
        count: usize,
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
                out.push(Step::Repeat {
                    start: i,
                    len,
                    count,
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
    power: Vec<f64>,
}

/// Eigenvector matrices worse conditioned than this fall back to the matrix exponential.
const SWEEP_CONDITION_LIMIT: f64 = 1e7;
/// Eigen decompositions with a larger relative residual `||A V - V B|| / (||A|| ||V||)`
/// fall back to the matrix exponential. Well-separated eigenvalues give about 1e-16; the
/// paper model's full 20 x 20 system (exactly double pairs, arbitrary basis) up to 1e-9,
/// still within 1e-8 of the exponentials' spectral radius; the planar model's
/// translational pairs 1e-6 to 1e-4, which are not.
const SWEEP_RESIDUAL_LIMIT: f64 = 1e-8;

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
        let mut pairs = Vec::new();
        let mut vs: Vec<Mat<f64>> = Vec::new();
        let mut vinv: Vec<Mat<f64>> = Vec::new();
        let mut a = Mat::<f64>::zeros(n2, n2);
        let eye = Mat::<f64>::identity(n2, n2);
        // Per segment: its start and its state (the meshes' values, an index into `seen`).
        let mut starts = Vec::new();
        let mut states = Vec::new();
        let mut seen: Vec<Vec<u64>> = Vec::new();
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
                    seen.push(key);
                    seen.len() - 1
                }
            };
            self.state_matrix(mid, &mut a);
            let evd = a.eigen().ok()?;
            let upper: Vec<usize> = (0..n2).filter(|&k| evd.S()[k].im > 0.0).collect();
            if upper.len() != n {
                return None;
            }
            let u = evd.U();
            let v = Mat::from_fn(n2, n2, |r, c| {
                let z = u[(r, upper[c / 2])];
                if c % 2 == 0 {
                    z.re
                } else {
                    z.im
                }
            });
            // The eigenvectors must satisfy A V = V B to rounding. faer's eigenvectors of an
            // exactly repeated eigenvalue (the planar model's translational pairs) can miss
            // by 1e-4 relative, which the products over the segments would carry into the
            // spectral radius: such a segment is left to the matrix exponential.
            let mut residual = 0.0;
            for (k, &e) in upper.iter().enumerate() {
                let (sigma, w) = (evd.S()[e].re, evd.S()[e].im);
                for r in 0..n2 {
                    let (mut av0, mut av1) = (0.0, 0.0);
                    for j in 0..n2 {
                        av0 += a[(r, j)] * v[(j, 2 * k)];
                        av1 += a[(r, j)] * v[(j, 2 * k + 1)];
                    }
                    let vb0 = sigma * v[(r, 2 * k)] - w * v[(r, 2 * k + 1)];
                    let vb1 = w * v[(r, 2 * k)] + sigma * v[(r, 2 * k + 1)];
                    residual += (av0 - vb0).powi(2) + (av1 - vb1).powi(2);
                }
            }
            let limit = SWEEP_RESIDUAL_LIMIT * a.norm_l2() * v.norm_l2();
            if residual.is_nan() || limit.is_nan() || residual.sqrt() > limit {
                return None;
            }
            let inv = faer::linalg::solvers::Solve::solve(&v.partial_piv_lu(), &eye);
            let cond = v.norm_l2() * inv.norm_l2();
            if !(cond.is_finite() && cond < SWEEP_CONDITION_LIMIT) {
                return None;
            }
            starts.push(t0);
            states.push(state);
            durations.push(t1 - t0);
            pairs.push(
                upper
                    .iter()
                    .map(|&k| (evd.S()[k].re, evd.S()[k].im))
                    .collect(),
            );
            vs.push(v);
            vinv.push(inv);
        }
        let s = vs.len();
        let links = (0..s)
            .map(|i| {
                let w = &vinv[(i + 1) % s] * &vs[i];
                (0..n2 * n2).map(|k| w[(k / n2, k % n2)]).collect()
            })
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
        let program = program(&states, &durations, len);
        Some(SegmentSweep {
            n2,
            durations,
            pairs,
            links,
            program,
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
        let SweepScratch { x, y, block, power } = scratch;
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
                Step::Repeat { start, len, count } => {
                    // The block's product from the identity, raised to `count`, applied.
                    block.clear();
                    block.resize(n2 * n2, 0.0);
                    for i in 0..n2 {
                        block[i * n2 + i] = 1.0;
                    }
                    for i in start..start + len {
                        apply_segment(sweep, i, mesh_hz, block, y);
                    }
                    matrix_power(block, count, n2, power, y);
                    multiply(power, x, n2, y);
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

/// One segment of a sweep applied to `x` (row-major `n2 x n2`): the rotations of its
/// pairs, then `x <- W_i x` (through `y`).
fn apply_segment(sweep: &SegmentSweep, i: usize, mesh_hz: f64, x: &mut Vec<f64>, y: &mut Vec<f64>) {
    let n2 = sweep.n2;
    let (d, pairs, w) = (sweep.durations[i], &sweep.pairs[i], &sweep.links[i]);
    let h = d / mesh_hz;
    // With A V = V B, B's 2 x 2 block on (Re v, Im v) is [[sigma, w], [-w, sigma]],
    // whose exponential is e^{sigma h} [[cos, sin], [-sin, cos]] (w h).
    for (k, &(sigma, om)) in pairs.iter().enumerate() {
        let g = (sigma * h).exp();
        let (sn, c) = (om * h).sin_cos();
        let (c, sn) = (c * g, sn * g);
        let (lo, hi) = x.split_at_mut((2 * k + 1) * n2);
        let (r0, r1) = (&mut lo[2 * k * n2..], &mut hi[..n2]);
        for (a, b) in r0.iter_mut().zip(r1.iter_mut()) {
            let (x0, x1) = (*a, *b);
            *a = c * x0 + sn * x1;
            *b = -sn * x0 + c * x1;
        }
    }
    multiply(w, x, n2, y);
    std::mem::swap(x, y);
}

/// `out = a b`, all row-major `n2 x n2`.
fn multiply(a: &[f64], b: &[f64], n2: usize, out: &mut Vec<f64>) {
    out.clear();
    out.resize(n2 * n2, 0.0);
    for i in 0..n2 {
        let oi = &mut out[i * n2..(i + 1) * n2];
        for (k, &aik) in a[i * n2..(i + 1) * n2].iter().enumerate() {
            if aik != 0.0 {
                for (v, &bk) in oi.iter_mut().zip(&b[k * n2..(k + 1) * n2]) {
                    *v += aik * bk;
                }
            }
        }
    }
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

/// The sum and principal combinations of a coupling.
#[derive(Debug, Clone, Default)]
pub struct Prediction {
    /// All of them, with every singular value of each block.
    pub combinations: Vec<Combination>,
}

impl Prediction {
    /// Collects the sum and principal combinations of a coupling.
    pub fn new(coupling: &Coupling) -> Self {
        let mut combinations = Vec::new();
        let mg = &coupling.mode_groups;
        for h in 1..=coupling.d.len() {
            for a in 0..mg.len() {
                for b in a..mg.len() {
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
