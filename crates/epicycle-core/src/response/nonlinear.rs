//! Nonlinear mesh contact: a mesh transmits force only in compression (tooth separation),
//! and with backlash the back flanks meet after a separation `b`. The periodic orbits are
//! found by harmonic balance with the alternating frequency-time scheme, traced over
//! speed by pseudo-arclength continuation (so that the branch can turn back at a fold
//! and the jumps and hysteresis between up- and down-sweeps show), each with its Floquet
//! stability.
//!
//! The mesh force is `W_m(t) = k0_m s_m(t) g(d_m(t))`, with `g(d) = d` in contact
//! (`d >= 0`), `0` while the flanks are apart (`-b <= d < 0`) and `d + b` on the back
//! flanks (`d < -b`). With the linear part of the mean stiffness kept on the left (the
//! modes), the balance in the deflection harmonics of [`super::hb`] becomes
//! `R(d) = d + G(k) N_k(d) - d_lin = 0`, `N_m(t) = k0_m s_m(t) g(d_m(t)) - k0_m s̄_m d_m(t)`:
//! the harmonics `N_k` come from samples of one period (the time part), and the Newton
//! step's Jacobian is the linear balance's matrix with the harmonics of the tangent
//! stiffness `k0_m s_m(t) g'(d_m(t)) - k0_m s̄_m` in place of `k0_m c_{m,h}`. Without contact
//! loss `g` is the identity and the balance is the linear one.
//!
//! The samples are midpoints of equal steps of the base period; the time-to-harmonic
//! transform is a direct sum over them with a precomputed table (at 64 to a few hundred
//! samples and up to 2H harmonics a table is as fast as an FFT and keeps the midpoints).
//!
//! Floquet stability: the variational equation of the orbit in the balanced modal state
//! `[W y, y']` with the tangent stiffness, piecewise constant over the sample steps, as a
//! product of matrix exponentials over one base period; the orbit is stable when the
//! spectral radius is below 1.

use faer::linalg::solvers::Solve;
use faer::Mat;
pub use num_complex::Complex64 as C64;

use super::hb::{harmonic, series_at, HarmonicBalance};
use crate::stiffness::MeshSchedule;

const TAU: f64 = std::f64::consts::TAU;

/// The most steps of the Floquet product over a period: the samples are taken in groups,
/// each step with the tangent stiffness of its group's middle sample.
pub const FLOQUET_STEPS: usize = 1024;

/// The contact law of every mesh.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Contact {
    /// Separation at which the back flanks meet, m (`None`: they never do).
    pub backlash: Option<f64>,
}

/// Where a mesh's flanks are for a deflection ([`Contact::flank`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flank {
    /// On the drive flanks (`d >= 0`).
    Drive,
    /// Apart (`-b <= d < 0`, or any `d < 0` without backlash).
    Apart,
    /// On the back flanks (`d < -b`).
    Back,
}

impl Contact {
    /// Which flanks touch at deflection `d`.
    pub fn flank(&self, d: f64) -> Flank {
        if d >= 0.0 {
            Flank::Drive
        } else {
            match self.backlash {
                Some(b) if d < -b => Flank::Back,
                _ => Flank::Apart,
            }
        }
    }

    /// `(g(d), g'(d))`.
    pub fn law(&self, d: f64) -> (f64, f64) {
        match self.flank(d) {
            Flank::Drive => (d, 1.0),
            Flank::Apart => (0.0, 0.0),
            Flank::Back => (d + self.backlash.unwrap_or(0.0), 1.0),
        }
    }
}

/// The smallest frequency excursion, relative to the range, that makes a turn of the
/// branch a fold: where the branch runs nearly perpendicular to the frequency axis
/// (at a fold, with short steps) the corrector's last digits can turn it back and forth
/// by far less.
const FOLD_EXCURSION: f64 = 1e-4;

/// The indices of the turning points of `hz` (in order along the branch, starting
/// towards rising or falling values as its first move goes): an extreme counts once the
/// values have gone back from it by more than `tolerance`.
fn turning_points(hz: &[f64], tolerance: f64) -> Vec<usize> {
    let mut folds = Vec::new();
    let Some(first) = hz.windows(2).map(|w| w[1] - w[0]).find(|d| *d != 0.0) else {
        return folds;
    };
    let mut rising = first > 0.0;
    let mut extreme = 0;
    for (i, &f) in hz.iter().enumerate().skip(1) {
        let ahead = if rising {
            f - hz[extreme]
        } else {
            hz[extreme] - f
        };
        if ahead > 0.0 {
            extreme = i;
        } else if -ahead > tolerance {
            folds.push(extreme);
            rising = !rising;
            extreme = i;
        }
    }
    folds
}

/// Euclidean distance of two states.
fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The nonlinear balance of a [`HarmonicBalance`] system.
pub struct NonlinearBalance<'a> {
    /// The linear system it extends.
    pub hb: &'a HarmonicBalance,
    /// The contact law.
    pub contact: Contact,
    /// `k0_m s_m` at each sample, N/m (`[m][s]`).
    stiffness: Vec<Vec<f64>>,
    /// `k0_m s̄_m`, N/m.
    mean: Vec<f64>,
    /// Sample phases (base periods).
    phases: Vec<f64>,
    /// `e^{i 2 pi k x_s}`, k = 0..=2H (`[s][k]`).
    z: Vec<Vec<C64>>,
    /// Per mesh, the unloaded transmission error at each sample, m (`[m][s]`; empty:
    /// none): the flanks are in contact while `d - e >= 0`.
    offset: Vec<Vec<f64>>,
    /// The system's coordinates that are meshes (the first ones; the rest are planet
    /// bearings with a clearance).
    meshes: usize,
    /// The planet bearings with a radial clearance, if any.
    clearance: Option<Clearance>,
    /// The couplings of the Newton step: `(force coordinate, deflection coordinate)`,
    /// every coordinate with itself, then the two directions of each bearing both ways.
    terms: Vec<(usize, usize)>,
}

/// Planet bearings with a radial clearance: the planet's centre moves freely within
/// `radius` of its pin's centre, and beyond it the bearing's springs act on the
/// deflection past the clearance, along the deflection.
#[derive(Debug, Clone)]
struct Clearance {
    /// Radial clearance, m.
    radius: f64,
    /// Per bearing, the system's coordinates of its two orthogonal directions.
    pairs: Vec<[usize; 2]>,
}

/// The force and tangent stiffness of a two-direction spring (stiffnesses `k`, N/m, along
/// two orthogonal directions) with a round clearance `c`, m, at deflection `d`, m: with
/// `r = |d|`, no force while `r <= c`, and `f_a = k_a d_a (1 - c / r)` beyond, whose
/// tangent is `k_a ((1 - c / r) delta_ab + c d_a d_b / r^3)`. It is continuous at
/// `r = c` and its tangent jumps there (an impact of the planet on its pin).
pub fn clearance_law(k: [f64; 2], c: f64, d: [f64; 2]) -> ([f64; 2], [[f64; 2]; 2]) {
    let r = (d[0] * d[0] + d[1] * d[1]).sqrt();
    if r <= c {
        return ([0.0; 2], [[0.0; 2]; 2]);
    }
    let open = 1.0 - c / r;
    let bend = c / (r * r * r);
    let f = [k[0] * d[0] * open, k[1] * d[1] * open];
    let t = [
        [
            k[0] * (open + bend * d[0] * d[0]),
            k[0] * bend * d[0] * d[1],
        ],
        [
            k[1] * bend * d[0] * d[1],
            k[1] * (open + bend * d[1] * d[1]),
        ],
    ];
    (f, t)
}

/// A periodic orbit.
#[derive(Debug, Clone)]
pub struct Orbit {
    /// Mesh frequency, Hz.
    pub mesh_hz: f64,
    /// The real unknowns (deflection harmonics, [`HarmonicBalance::col_re`]).
    pub x: Vec<f64>,
    /// Largest mesh force over the period, per mesh, N.
    pub max_force: Vec<f64>,
    /// Smallest approach of the flanks over the period (the mesh deflection less its
    /// transmission error), per mesh, m (below 0: separated).
    pub min_deflection: Vec<f64>,
    /// Largest fraction of the period any mesh spends out of contact.
    pub separated: f64,
    /// Per planet bearing with a clearance, its largest force over the period, N (empty
    /// without clearance).
    pub bearing_force: Vec<f64>,
    /// Largest fraction of the period any planet bearing spends within its clearance (the
    /// planet off its pin; 0 without clearance).
    pub bearing_free: f64,
    /// Floquet spectral radius, when computed.
    pub spectral_radius: Option<f64>,
    /// Newton iterations of its corrector.
    pub iterations: usize,
}

impl Orbit {
    /// Stable by Floquet (spectral radius below 1 by more than 1e-6), when computed.
    pub fn stable(&self) -> Option<bool> {
        self.spectral_radius.map(|r| r < 1.0 - 1e-6)
    }
}

/// How a branch is traced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContinuationOptions {
    /// Start and end of the mesh-frequency range, Hz (either order).
    pub from_hz: f64,
    /// End of the range, Hz.
    pub to_hz: f64,
    /// Largest arclength step, as a fraction of the range (scaled units).
    pub max_step: f64,
    /// The most orbits on the branch.
    pub max_points: usize,
    /// Floquet stability of every `floquet_every`-th orbit and of the orbits beside each
    /// fold (0: none). Between folds the stability changes only at other bifurcations
    /// (period doubling, torus), which a spot check every few orbits still sees.
    pub floquet_every: usize,
}

impl Default for ContinuationOptions {
    fn default() -> Self {
        ContinuationOptions {
            from_hz: 0.0,
            to_hz: 0.0,
            max_step: 0.01,
            max_points: 2000,
            floquet_every: 1,
        }
    }
}

/// A traced branch of periodic orbits.
#[derive(Debug, Clone)]
pub struct Branch {
    /// The orbits in order of arclength.
    pub orbits: Vec<Orbit>,
    /// Indices of the orbits where the mesh frequency turns back (folds).
    pub folds: Vec<usize>,
    /// Where the branch, having turned back, left the range through its start: the mesh
    /// frequency of its last orbit, Hz. It stops when the next orbit would lie at or below
    /// zero frequency or further beyond the start than the range is long: a branch that
    /// leans back that far is not the range's (seen on the paper's gearbox with 20 um of
    /// planet-bearing clearance over 100 to 6000 rpm: a long step from 108 to 85 rpm onto
    /// the branch below the start, then on towards zero speed, where before this rule it
    /// went on into negative frequencies). `None` when it reached the range's end (or its
    /// most orbits).
    pub left_range: Option<f64>,
}

impl<'a> NonlinearBalance<'a> {
    /// The balance of `hb` whose stiffness signals `schedule` gives, with `contact`, on
    /// `samples` points of the base period (at least `4 (2H + 1)`).
    pub fn new(
        hb: &'a HarmonicBalance,
        schedule: &MeshSchedule,
        contact: Contact,
        samples: usize,
    ) -> Self {
        // Coordinates beyond the schedule's meshes (planet bearings) have a constant
        // stiffness.
        let nm = schedule.meshes.len();
        let means: Vec<f64> = (0..hb.meshes.len())
            .map(|m| if m < nm { schedule.mean(m) } else { 1.0 })
            .collect();
        Self::with_signals(
            hb,
            &|m, tau| if m < nm { schedule.value(m, tau) } else { 1.0 },
            &means,
            contact,
            samples,
        )
    }

    /// As [`NonlinearBalance::new`] with the relative stiffness `value(m, tau)` (tau in mesh
    /// periods) and its means given directly.
    pub fn with_signals(
        hb: &'a HarmonicBalance,
        value: &dyn Fn(usize, f64) -> f64,
        means: &[f64],
        contact: Contact,
        samples: usize,
    ) -> Self {
        let h = hb.harmonics;
        let count = samples.max(4 * (2 * h + 1));
        let q = f64::from(hb.period);
        let phases: Vec<f64> = (0..count)
            .map(|s| (s as f64 + 0.5) / count as f64)
            .collect();
        let stiffness = hb
            .meshes
            .iter()
            .enumerate()
            .map(|(m, (k0, _))| phases.iter().map(|&x| k0 * value(m, x * q)).collect())
            .collect();
        let mean = hb
            .meshes
            .iter()
            .zip(means)
            .map(|((k0, _), s)| k0 * s)
            .collect();
        let z = phases
            .iter()
            .map(|&x| {
                (0..=2 * h)
                    .map(|k| C64::from_polar(1.0, TAU * k as f64 * x))
                    .collect()
            })
            .collect();
        NonlinearBalance {
            hb,
            contact,
            stiffness,
            mean,
            phases,
            z,
            offset: Vec::new(),
            meshes: hb.meshes.len(),
            clearance: None,
            terms: (0..hb.meshes.len()).map(|m| (m, m)).collect(),
        }
    }

    /// With planet bearings that have a radial clearance `radius`, m: the system's
    /// coordinates from the first of `pairs` on are not meshes but the bearings' two
    /// orthogonal directions (each pair one bearing, its springs' stiffness the
    /// coordinate's `k0`, whose linear part the modes keep), and the bearing force is
    /// [`clearance_law`]'s. The static load presses each planet through its clearance onto
    /// its pin; where the dynamic load lifts it off, the planet flies free.
    ///
    /// # Panics
    /// If a pair names a coordinate the system does not have.
    pub fn with_bearing_clearance(mut self, radius: f64, pairs: Vec<[usize; 2]>) -> Self {
        let total = self.hb.meshes.len();
        assert!(pairs.iter().flatten().all(|&c| c < total));
        self.meshes = pairs.iter().flatten().copied().min().unwrap_or(total);
        for &[a, b] in &pairs {
            self.terms.push((a, b));
            self.terms.push((b, a));
        }
        self.clearance = Some(Clearance { radius, pairs });
        self
    }

    /// [`clearance_law`] of the bearing on coordinates `pair` at deflection `d`, with a
    /// clearance of `radius` (the bearing's springs are the coordinates' mean stiffness).
    fn bearing_law(&self, pair: [usize; 2], radius: f64, d: [f64; 2]) -> ([f64; 2], [[f64; 2]; 2]) {
        clearance_law([self.mean[pair[0]], self.mean[pair[1]]], radius, d)
    }

    /// Number of the system's coordinates that are meshes.
    pub fn meshes(&self) -> usize {
        self.meshes
    }

    /// With an unloaded transmission error on every mesh: `e_m(tau) = sum_l 2 Re{E_ml
    /// e^{i 2 pi l tau}}` (tau in mesh periods, `te[m][l - 1] = E_ml`), turned by `sense[m]`
    /// as the system's meshes are. The
    /// mesh force becomes `k0_m s_m(t) g(d_m - e_m)`. The system `hb` must carry the
    /// error's linear forcing `sum_m b_m k0_m s_m e_m` ([`super::Prepared::with_transmission_error`]),
    /// which the nonlinear force then removes again
    /// (`N_m = k0_m s_m (g(d_m - e_m) + e_m) - k0_m s̄_m d_m`): without contact loss the
    /// balance is the linear one with the error, and the continuation starts from it.
    pub fn with_transmission_error(mut self, te: &[Vec<C64>], sense: &[f64]) -> Self {
        let q = f64::from(self.hb.period);
        self.offset = te
            .iter()
            .zip(sense)
            .map(|(e, sg)| {
                self.phases
                    .iter()
                    .map(|&x| sg * super::transmission_error_at(e, x * q))
                    .collect()
            })
            .collect();
        self
    }

    /// The transmission error of mesh `m` at sample `s`, m.
    fn error_at(&self, m: usize, s: usize) -> f64 {
        self.offset.get(m).map_or(0.0, |e| e[s])
    }

    /// `(g, g')` of mesh `m` at sample `s` with deflection `v`: of the flanks' approach
    /// `v - e`.
    fn law(&self, m: usize, s: usize, v: f64) -> (f64, f64) {
        self.contact.law(v - self.error_at(m, s))
    }

    /// Number of samples.
    pub fn samples(&self) -> usize {
        self.phases.len()
    }

    /// Mesh deflections at the samples (`[m][s]`).
    pub fn deflection_samples(&self, x: &[f64]) -> Vec<Vec<f64>> {
        self.hb
            .deflections(x)
            .iter()
            .map(|dm| self.z.iter().map(|z| series_at(dm, z)).collect())
            .collect()
    }

    /// Harmonics 0..=`top` of a sampled signal.
    fn harmonics_of(&self, v: &[f64], top: usize) -> Vec<C64> {
        let n = v.len() as f64;
        (0..=top)
            .map(|k| {
                v.iter()
                    .zip(&self.z)
                    .map(|(x, z)| z[k].conj() * *x)
                    .sum::<C64>()
                    / n
            })
            .collect()
    }

    /// The nonlinear forces' and the tangent stiffness's harmonics at `x`: `N[m][k]`
    /// (k = 0..=H, per coordinate) and `kappa[t][h]` (h = 0..=2H, per term of the Newton
    /// step), with the bearings' clearance scaled by `scale` (1: the clearance; below,
    /// the homotopy of [`NonlinearBalance::solve`]).
    fn forces(&self, x: &[f64], scale: f64) -> (Vec<Vec<C64>>, Vec<Vec<C64>>) {
        let h = self.hb.harmonics;
        let d = self.deflection_samples(x);
        let count = self.samples();
        let mut n = vec![vec![0.0; count]; d.len()];
        let mut k = vec![vec![0.0; count]; self.terms.len()];
        for (m, dm) in d.iter().enumerate().take(self.meshes) {
            for (s, &v) in dm.iter().enumerate() {
                let (g, dg) = self.law(m, s, v);
                let e = self.error_at(m, s);
                n[m][s] = self.stiffness[m][s] * (g + e) - self.mean[m] * v;
                k[m][s] = self.stiffness[m][s] * dg - self.mean[m];
            }
        }
        if let Some(c) = &self.clearance {
            let radius = c.radius * scale;
            for (p, &[a, b]) in c.pairs.iter().enumerate() {
                let ks = [self.mean[a], self.mean[b]];
                // Term `a` is coordinate `a` with itself; the cross terms follow them all.
                let cross = self.hb.meshes.len() + 2 * p;
                for s in 0..count {
                    let (f, t) = self.bearing_law([a, b], radius, [d[a][s], d[b][s]]);
                    n[a][s] = f[0] - ks[0] * d[a][s];
                    n[b][s] = f[1] - ks[1] * d[b][s];
                    k[a][s] = t[0][0] - ks[0];
                    k[b][s] = t[1][1] - ks[1];
                    k[cross][s] = t[0][1];
                    k[cross + 1][s] = t[1][0];
                }
            }
        }
        (
            n.iter().map(|v| self.harmonics_of(v, h)).collect(),
            k.iter().map(|v| self.harmonics_of(v, 2 * h)).collect(),
        )
    }

    /// The modal state `[y, y']` at t = 0 of the orbit `x` at `mesh_hz` (elastic modal
    /// coordinates): the balance's modal response to the orbit's nonlinear mesh forces.
    pub fn modal_state(&self, x: &[f64], mesh_hz: f64) -> Vec<f64> {
        let hb = self.hb;
        let w = hb.base_omega(mesh_hz);
        let y = self.modal_harmonics(x, mesh_hz);
        let n = hb.omega.len();
        let position =
            (0..n).map(|j| y[0][j].re + 2.0 * y[1..].iter().map(|yk| yk[j].re).sum::<f64>());
        let velocity = (0..n).map(|j| {
            2.0 * y
                .iter()
                .enumerate()
                .skip(1)
                .map(|(k, yk)| (yk[j] * C64::new(0.0, k as f64 * w)).re)
                .sum::<f64>()
        });
        position.chain(velocity).collect()
    }

    /// The orbit's elastic modal harmonics `Y[k][i]`, k = 0..=H (base harmonics; `-k` is
    /// the conjugate): the balance's modal response to its nonlinear mesh forces.
    pub fn modal_harmonics(&self, x: &[f64], mesh_hz: f64) -> Vec<Vec<C64>> {
        let (nh, _) = self.forces(x, 1.0);
        self.hb.modal_response(self.hb.base_omega(mesh_hz), &nh)
    }

    /// The residual `R(x)` at mesh frequency `mesh_hz` from the nonlinear forces'
    /// harmonics `nh` at `x` (they do not depend on the frequency; only `G(k)` does).
    fn residual_at(&self, x: &[f64], mesh_hz: f64, nh: &[Vec<C64>]) -> Vec<f64> {
        let w = self.hb.base_omega(mesh_hz);
        self.assemble_residual(x, w, &self.hb.transfer(w), nh)
    }

    fn assemble_residual(
        &self,
        x: &[f64],
        w: f64,
        g: &[Vec<Vec<C64>>],
        nh: &[Vec<C64>],
    ) -> Vec<f64> {
        let hb = self.hb;
        let lin = hb.linear_deflection(w);
        let mut r: Vec<f64> = x.iter().zip(&lin).map(|(a, b)| a - b).collect();
        let nm = hb.meshes.len();
        for k in 0..=hb.harmonics {
            for n in 0..nm {
                let v: C64 = (0..nm).map(|m| g[k][n][m] * nh[m][k]).sum();
                r[hb.col_re(n, k)] += v.re;
                if k > 0 {
                    r[hb.col_im(n, k)] += v.im;
                }
            }
        }
        r
    }

    /// `dR/df` at `x` and `mesh_hz` by a forward difference from the residual `r` there
    /// (the balance depends on the frequency through `G(k)` only, so the nonlinear
    /// forces' harmonics `nh` at `x` serve both ends).
    fn frequency_derivative(
        &self,
        x: &[f64],
        mesh_hz: f64,
        r: &[f64],
        nh: &[Vec<C64>],
    ) -> Vec<f64> {
        let df = 1e-7 * mesh_hz.abs().max(1e-3);
        let r2 = self.residual_at(x, mesh_hz + df, nh);
        r2.iter().zip(r).map(|(b, a)| (b - a) / df).collect()
    }

    /// The residual `R(x)` at mesh frequency `mesh_hz`, and its Jacobian.
    pub fn residual(&self, x: &[f64], mesh_hz: f64) -> (Vec<f64>, Mat<f64>) {
        let (r, j, _) = self.residual_and_forces(x, mesh_hz, 1.0);
        (r, j)
    }

    /// As [`NonlinearBalance::residual`], with the nonlinear forces' harmonics it used
    /// (the bearings' clearance scaled by `scale`).
    fn residual_and_forces(
        &self,
        x: &[f64],
        mesh_hz: f64,
        scale: f64,
    ) -> (Vec<f64>, Mat<f64>, Vec<Vec<C64>>) {
        let hb = self.hb;
        let w = hb.base_omega(mesh_hz);
        let g = hb.transfer(w);
        let (nh, kh) = self.forces(x, scale);
        let r = self.assemble_residual(x, w, &g, &nh);
        let j = hb.matrix_with(&g, &self.terms, &|t, hh| harmonic(&kh[t], hh));
        (r, j, nh)
    }

    /// Newton's method from `x0` at `mesh_hz`: the orbit, or `None` when it does not
    /// converge in 60 steps (a step below 1e-10 of the largest unknown).
    ///
    /// With bearing clearance, if that fails, the start is moved so that every planet is
    /// pressed through its clearance along its mean deflection (the static load's way),
    /// and the steps are damped (halved until the residual falls): within the clearance a planet
    /// held by its two meshes alone is free to roll between the sun and the ring, so a
    /// full step that lands a planet inside it can throw the iteration far off. If that
    /// fails, the clearance is grown from 0 in eight steps, each started from the last
    /// one's orbit (each step plain, then damped).
    pub fn solve(&self, mesh_hz: f64, x0: &[f64]) -> Option<(Vec<f64>, usize)> {
        let plain = self.newton(mesh_hz, x0, 1.0, false);
        let Some(c) = &self.clearance else {
            return plain;
        };
        if plain.is_some() {
            return plain;
        }
        let mut pressed = x0.to_vec();
        for &[a, b] in &c.pairs {
            let (ia, ib) = (self.hb.col_re(a, 0), self.hb.col_re(b, 0));
            let r = pressed[ia].hypot(pressed[ib]);
            if r > 0.0 {
                let grow = (r + c.radius) / r;
                pressed[ia] *= grow;
                pressed[ib] *= grow;
            }
        }
        if let Some(found) = self.newton(mesh_hz, &pressed, 1.0, true) {
            return Some(found);
        }
        let mut x = x0.to_vec();
        let mut total = 0;
        for step in 1..=8 {
            let scale = f64::from(step) / 8.0;
            let (next, it) = self
                .newton(mesh_hz, &x, scale, false)
                .or_else(|| self.newton(mesh_hz, &x, scale, true))?;
            x = next;
            total += it;
        }
        Some((x, total))
    }

    /// Newton's method with the bearings' clearance scaled by `scale`, its steps halved
    /// (at most ten times) until the largest residual falls when `damped`.
    fn newton(
        &self,
        mesh_hz: f64,
        x0: &[f64],
        scale: f64,
        damped: bool,
    ) -> Option<(Vec<f64>, usize)> {
        let size = |r: &[f64]| r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut x = x0.to_vec();
        for it in 1..=60 {
            let (r, j, _) = self.residual_and_forces(&x, mesh_hz, scale);
            let rhs = Mat::<f64>::from_fn(r.len(), 1, |i, _| r[i]);
            let dx = j.partial_piv_lu().solve(&rhs);
            let dx: Vec<f64> = (0..x.len()).map(|i| dx[(i, 0)]).collect();
            let largest = x.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
            let mut lambda = 1.0;
            if damped {
                let before = size(&r);
                for _ in 0..10 {
                    let trial: Vec<f64> = x.iter().zip(&dx).map(|(a, d)| a - lambda * d).collect();
                    let (nh, _) = self.forces(&trial, scale);
                    if size(&self.residual_at(&trial, mesh_hz, &nh)) < before {
                        break;
                    }
                    lambda *= 0.5;
                }
            }
            let mut step = 0.0f64;
            for (xi, d) in x.iter_mut().zip(&dx) {
                *xi -= lambda * d;
                step = step.max((lambda * d).abs());
            }
            if !step.is_finite() {
                return None;
            }
            if lambda == 1.0 && step <= 1e-10 * largest {
                return Some((x, it));
            }
        }
        None
    }

    /// The orbit's measures at `x`.
    pub fn orbit(&self, mesh_hz: f64, x: Vec<f64>, iterations: usize, floquet: bool) -> Orbit {
        let d = self.deflection_samples(&x);
        let mut max_force = Vec::new();
        let mut min_deflection = Vec::new();
        let mut separated = 0.0f64;
        for (m, dm) in d.iter().enumerate().take(self.meshes) {
            let mut hi = f64::NEG_INFINITY;
            let mut lo = f64::INFINITY;
            let mut out = 0usize;
            for (s, &v) in dm.iter().enumerate() {
                let (g, dg) = self.law(m, s, v);
                hi = hi.max(self.stiffness[m][s] * g);
                lo = lo.min(v - self.error_at(m, s));
                if dg == 0.0 {
                    out += 1;
                }
            }
            max_force.push(hi);
            min_deflection.push(lo);
            separated = separated.max(out as f64 / dm.len() as f64);
        }
        let mut bearing_force = Vec::new();
        let mut bearing_free = 0.0f64;
        if let Some(c) = &self.clearance {
            for &[a, b] in &c.pairs {
                let mut hi = 0.0f64;
                let mut free = 0usize;
                for (&da, &db) in d[a].iter().zip(&d[b]) {
                    let (f, _) = self.bearing_law([a, b], c.radius, [da, db]);
                    let size = f[0].hypot(f[1]);
                    hi = hi.max(size);
                    if size == 0.0 {
                        free += 1;
                    }
                }
                bearing_force.push(hi);
                bearing_free = bearing_free.max(free as f64 / self.samples() as f64);
            }
        }
        let spectral_radius = floquet.then(|| self.spectral_radius(&x, mesh_hz));
        Orbit {
            mesh_hz,
            x,
            max_force,
            min_deflection,
            separated,
            bearing_force,
            bearing_free,
            spectral_radius,
            iterations,
        }
    }

    /// Floquet spectral radius of the orbit `x` at `mesh_hz`: the product over equal steps
    /// (the samples, or groups of them up to [`FLOQUET_STEPS`] steps) of the exponentials
    /// of the variational equation's state matrix in `[W y, y']`, with the tangent
    /// stiffness at the step's middle sample.
    // The sample index runs over two tables (stiffness and deflection) at once.
    #[allow(clippy::needless_range_loop)]
    pub fn spectral_radius(&self, x: &[f64], mesh_hz: f64) -> f64 {
        let hb = self.hb;
        let n = hb.omega.len();
        let n2 = 2 * n;
        let d = self.deflection_samples(x);
        let samples = self.samples();
        let group = samples.div_ceil(FLOQUET_STEPS);
        let steps = samples / group;
        let h = TAU / hb.base_omega(mesh_hz) / steps as f64;
        let mut phi = Mat::<f64>::identity(n2, n2);
        for step in 0..steps {
            let s = step * group + group / 2;
            let mut a = Mat::<f64>::zeros(n2, n2);
            for i in 0..n {
                let w = hb.omega[i];
                a[(i, n + i)] = w * h;
                a[(n + i, i)] = -w * h;
                a[(n + i, n + i)] = -2.0 * hb.zeta * w * h;
            }
            // The tangent stiffness less its mean, `kap`, between the forms `bp` and `bq`.
            let mut couple = |kap: f64, bp: &[f64], bq: &[f64]| {
                if kap == 0.0 {
                    return;
                }
                for i in 0..n {
                    for j in 0..n {
                        a[(n + i, j)] -= kap * bp[i] * bq[j] / hb.omega[j] * h;
                    }
                }
            };
            for (m, (_, b)) in hb.meshes.iter().enumerate().take(self.meshes) {
                let kap = self.stiffness[m][s] * self.law(m, s, d[m][s]).1 - self.mean[m];
                couple(kap, b, b);
            }
            if let Some(c) = &self.clearance {
                for &pair in &c.pairs {
                    let (_, t) = self.bearing_law(pair, c.radius, [d[pair[0]][s], d[pair[1]][s]]);
                    for (p, &cp) in pair.iter().enumerate() {
                        for (q, &cq) in pair.iter().enumerate() {
                            let mean = if p == q { self.mean[cp] } else { 0.0 };
                            couple(t[p][q] - mean, &hb.meshes[cp].1, &hb.meshes[cq].1);
                        }
                    }
                }
            }
            phi = &crate::stability::expm::expm(&a) * &phi;
        }
        let mut dense: Vec<f64> = (0..n2 * n2).map(|k| phi[(k / n2, k % n2)]).collect();
        crate::stability::hqr::spectral_radius(&mut dense, n2).unwrap_or(f64::INFINITY)
    }

    /// Traces the branch of orbits from `o.from_hz` to `o.to_hz` by pseudo-arclength
    /// continuation, starting from the linear response.
    ///
    /// # Errors
    /// A message when the first orbit does not converge or the continuation stalls
    /// (the step falls below 1e-6 of the range), naming the mesh frequency.
    pub fn continuation(&self, o: &ContinuationOptions) -> Result<Branch, String> {
        let hb = self.hb;
        let range = o.to_hz - o.from_hz;
        if !(range.is_finite() && range != 0.0) {
            return Err("the continuation needs two different mesh frequencies".into());
        }
        let start = hb
            .solve(o.from_hz)
            .ok_or_else(|| format!("the linear balance is singular at {} Hz", o.from_hz))?;
        let x0 = hb.unknowns_of(&start.deflection);
        let (x, it) = self
            .solve(o.from_hz, &x0)
            .ok_or_else(|| format!("no periodic orbit converged at {} Hz", o.from_hz))?;
        let sx = x.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
        let sf = range.abs();
        let size = x.len();
        // Scaled state v = (x / sx, f / sf).
        let scaled =
            |x: &[f64], f: f64| -> Vec<f64> { x.iter().map(|v| v / sx).chain([f / sf]).collect() };
        let mut orbits = vec![self.orbit(o.from_hz, x.clone(), it, false)];
        let mut v = scaled(&x, o.from_hz);
        // The first tangent: `dx/df = -J^-1 dR/df` at the first orbit (in the scaled
        // state), towards the end of the range.
        let mut tangent = vec![0.0; size + 1];
        tangent[size] = range.signum();
        {
            let (r, j, nh) = self.residual_and_forces(&x, o.from_hz, 1.0);
            let dr = self.frequency_derivative(&x, o.from_hz, &r, &nh);
            let rhs = Mat::<f64>::from_fn(size, 1, |i, _| -dr[i]);
            let z = j.partial_piv_lu().solve(&rhs);
            let t: Vec<f64> = (0..size)
                .map(|i| z[(i, 0)] * sf / sx * range.signum())
                .chain([range.signum()])
                .collect();
            let norm = t.iter().map(|a| a * a).sum::<f64>().sqrt();
            if norm.is_finite() {
                tangent = t.iter().map(|a| a / norm).collect();
            }
        }
        let mut ds = 0.5 * o.max_step;
        let min_step = 1e-6;
        // The last refused point's distance over the step, if the last try was refused.
        let mut far: Option<f64> = None;
        let mut left_range = None;
        while orbits.len() < o.max_points {
            let pred: Vec<f64> = v.iter().zip(&tangent).map(|(a, t)| a + ds * t).collect();
            // A corrected point more than four steps from the last one has left the
            // branch for another part of it across a sharp turn (the corrector only keeps
            // to the hyperplane through the prediction): the step is halved instead. But
            // where halving the step halves that distance too (within 10 %), the points
            // close in on the last one: the branch itself turns a corner there (a contact
            // law's kink can make it), and the point is taken.
            let corrected = match self.corrector(&pred, &tangent, sx, sf) {
                Some((nv, it)) => {
                    let ratio = distance(&nv, &v) / ds;
                    let corner = far.is_some_and(|r| (ratio / r - 1.0).abs() < 0.1);
                    far = (ratio > 4.0 && !corner).then_some(ratio);
                    (ratio <= 4.0 || corner).then_some((nv, it))
                }
                None => {
                    far = None;
                    None
                }
            };
            match corrected {
                Some((nv, iterations)) => {
                    let f = nv[size] * sf;
                    if f * o.from_hz.signum() <= 0.0
                        || (o.from_hz - f) * range.signum() > range.abs()
                    {
                        left_range = Some(v[size] * sf);
                        break;
                    }
                    let step: Vec<f64> = nv.iter().zip(&v).map(|(a, b)| a - b).collect();
                    let norm = step.iter().map(|s| s * s).sum::<f64>().sqrt();
                    if norm == 0.0 {
                        return Err(format!("the continuation stalled at {f:.6} Hz"));
                    }
                    tangent = step.iter().map(|s| s / norm).collect();
                    v = nv;
                    let xs: Vec<f64> = v[..size].iter().map(|a| a * sx).collect();
                    orbits.push(self.orbit(f, xs, iterations, false));
                    if (f - o.to_hz) * range.signum() >= 0.0 {
                        break;
                    }
                    if iterations <= 3 {
                        ds = (ds * 1.5).min(o.max_step);
                    } else if iterations > 6 {
                        ds *= 0.5;
                    }
                }
                None => {
                    ds *= 0.5;
                    if ds < min_step {
                        return Err(format!(
                            "the continuation stalled at {:.6} Hz (the arclength step fell below {min_step:e} of the range)",
                            v[size] * sf
                        ));
                    }
                }
            }
        }
        let hz: Vec<f64> = orbits.iter().map(|x| x.mesh_hz).collect();
        let folds = turning_points(&hz, FOLD_EXCURSION * range.abs());
        if o.floquet_every > 0 {
            // The orbits' Floquet products are independent: on rayon's pool.
            use rayon::prelude::*;
            let last = orbits.len() - 1;
            orbits.par_iter_mut().enumerate().for_each(|(i, orbit)| {
                let beside = folds.iter().any(|&f| i + 2 >= f && i <= f + 2);
                if i % o.floquet_every == 0 || beside || i == last {
                    orbit.spectral_radius = Some(self.spectral_radius(&orbit.x, orbit.mesh_hz));
                }
            });
        }
        Ok(Branch {
            orbits,
            folds,
            left_range,
        })
    }

    /// Newton's method on the balance plus the arclength condition
    /// `t . (v - pred) = 0`, in the scaled state; the state and its iterations.
    fn corrector(&self, pred: &[f64], t: &[f64], sx: f64, sf: f64) -> Option<(Vec<f64>, usize)> {
        let size = pred.len() - 1;
        let mut v = pred.to_vec();
        for it in 1..=12 {
            let x: Vec<f64> = v[..size].iter().map(|a| a * sx).collect();
            let f = v[size] * sf;
            let (r, j, nh) = self.residual_and_forces(&x, f, 1.0);
            let dr = self.frequency_derivative(&x, f, &r, &nh);
            let mut a = Mat::<f64>::zeros(size + 1, size + 1);
            let mut rhs = Mat::<f64>::zeros(size + 1, 1);
            for i in 0..size {
                for k in 0..size {
                    a[(i, k)] = j[(i, k)] * sx;
                }
                a[(i, size)] = dr[i] * sf;
                rhs[(i, 0)] = r[i];
            }
            let mut c = 0.0;
            for k in 0..=size {
                a[(size, k)] = t[k];
                c += t[k] * (v[k] - pred[k]);
            }
            rhs[(size, 0)] = c;
            let dv = a.partial_piv_lu().solve(&rhs);
            let mut step = 0.0f64;
            for (k, vk) in v.iter_mut().enumerate() {
                *vk -= dv[(k, 0)];
                step = step.max(dv[(k, 0)].abs());
            }
            if !step.is_finite() {
                return None;
            }
            let scale = r.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            if step <= 1e-10 && scale.is_finite() {
                return Some((v, it));
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: f64 = 100.0;
    const ZETA: f64 = 0.05;
    /// Static deflection 1, harmonic force amplitude `A` times the static load.
    const A: f64 = 0.25;

    /// The single-degree-of-freedom clearance (one-sided spring) oscillator
    /// `y'' + 2 zeta w y' + w^2 g(y) = w^2 (1 + A cos(W_f t))`, as a one-mode, one-mesh
    /// balance: the mesh is the spring, the static load presses it to a deflection of 1.
    fn oscillator(h: usize) -> HarmonicBalance {
        HarmonicBalance {
            omega: vec![W],
            zeta: ZETA,
            meshes: vec![(W * W, vec![1.0])],
            variation: vec![vec![C64::new(0.0, 0.0); 2 * h + 1]],
            load: vec![W * W],
            harmonics: h,
            period: 1,
            forcing: vec![(1, vec![C64::new(0.5 * A * W * W, 0.0)])],
        }
    }

    fn balance(hb: &HarmonicBalance) -> NonlinearBalance<'_> {
        NonlinearBalance::with_signals(hb, &|_, _| 1.0, &[1.0], Contact { backlash: None }, 1024)
    }

    /// The oscillator integrated in time (RK4, 4000 steps a period) from `(y, v)` for
    /// `periods` periods at forcing frequency `f` Hz; the range of y over the last period.
    fn integrate(f: f64, y0: f64, v0: f64, periods: usize) -> (f64, f64) {
        let steps = 4000;
        let h = 1.0 / f / steps as f64;
        let acc = |t: f64, y: f64, v: f64| {
            let g = y.max(0.0);
            W * W * (1.0 + A * (TAU * f * t).cos()) - 2.0 * ZETA * W * v - W * W * g
        };
        let (mut y, mut v, mut t) = (y0, v0, 0.0);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in 0..periods {
            for _ in 0..steps {
                let (k1y, k1v) = (v, acc(t, y, v));
                let (k2y, k2v) = (
                    v + 0.5 * h * k1v,
                    acc(t + 0.5 * h, y + 0.5 * h * k1y, v + 0.5 * h * k1v),
                );
                let (k3y, k3v) = (
                    v + 0.5 * h * k2v,
                    acc(t + 0.5 * h, y + 0.5 * h * k2y, v + 0.5 * h * k2v),
                );
                let (k4y, k4v) = (v + h * k3v, acc(t + h, y + h * k3y, v + h * k3v));
                y += h / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y);
                v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
                t += h;
                if p + 1 == periods {
                    lo = lo.min(y);
                    hi = hi.max(y);
                }
            }
        }
        (lo, hi)
    }

    #[test]
    fn folds_are_turns_beyond_the_tolerance() {
        // Up to 5, back to 2 (a wiggle of 1e-6 on the way), up to 9.
        let hz = [0.0, 1.0, 5.0, 4.0, 3.0, 3.000001, 2.999999, 2.0, 4.0, 9.0];
        assert_eq!(turning_points(&hz, 1e-3), vec![2, 7]);
        assert_eq!(turning_points(&hz, 1e-9), vec![2, 4, 5, 7]);
        assert!(turning_points(&[1.0, 2.0, 3.0], 1e-3).is_empty());
        assert!(turning_points(&[1.0], 1e-3).is_empty());
    }

    #[test]
    fn without_contact_loss_the_linear_balance() {
        // Far below resonance the deflection stays positive: one Newton step from the
        // linear solution and no change.
        let hb = oscillator(8);
        let nl = balance(&hb);
        let f = 3.0;
        let lin = hb.solve(f).unwrap();
        let x0 = hb.unknowns_of(&lin.deflection);
        let (x, _) = nl.solve(f, &x0).unwrap();
        for (a, b) in x.iter().zip(&x0) {
            assert!((a - b).abs() < 1e-12, "{a} {b}");
        }
        let o = nl.orbit(f, x, 1, true);
        assert_eq!(o.separated, 0.0);
        assert!(o.stable().unwrap());
    }

    /// The softening clearance oscillator: past the loss of contact its resonance bends
    /// to lower frequency, the branch folds twice, the orbits between the folds are
    /// unstable and those outside them stable, and the time integration settles on the
    /// lower or the upper stable orbit depending on where it starts: the jump and the
    /// hysteresis between an up- and a down-sweep.
    #[test]
    fn clearance_oscillator_folds_and_time_integration_finds_both_stable_orbits() {
        let hb = oscillator(24);
        let nl = balance(&hb);
        let f_n = W / TAU;
        let branch = nl
            .continuation(&ContinuationOptions {
                from_hz: 0.6 * f_n,
                to_hz: 1.3 * f_n,
                max_step: 0.01,
                max_points: 3000,
                floquet_every: 1,
            })
            .unwrap();
        assert_eq!(branch.folds.len(), 2, "folds {:?}", branch.folds);
        let (f1, f2) = (
            branch.orbits[branch.folds[0]].mesh_hz,
            branch.orbits[branch.folds[1]].mesh_hz,
        );
        let (lo_f, hi_f) = (f1.min(f2), f1.max(f2));
        assert!(
            lo_f < f_n && hi_f < 1.05 * f_n,
            "softening: folds at {f1} and {f2} Hz, natural {f_n}"
        );
        // Between the folds the middle part is unstable, the outer parts stable. At a fold
        // a multiplier passes through 1 (as the square root of the distance), so within
        // 1e-3 of a fold's frequency the step of the Floquet product decides the sign:
        // those orbits are not judged.
        let (a, b) = (branch.folds[0], branch.folds[1]);
        let near_fold =
            |o: &Orbit| (o.mesh_hz - f1).abs() < 1e-3 * f1 || (o.mesh_hz - f2).abs() < 1e-3 * f2;
        for (i, o) in branch.orbits.iter().enumerate() {
            if near_fold(o) {
                continue;
            }
            let want = !(a < i && i < b);
            assert_eq!(o.stable(), Some(want), "orbit {i} at {} Hz", o.mesh_hz);
        }
        // At a frequency between the folds: the orbits of the lower and upper stable parts.
        let f = 0.5 * (lo_f + hi_f);
        let crossing = |range: std::ops::Range<usize>| {
            range
                .into_iter()
                .find(|&i| {
                    let (p, q) = (&branch.orbits[i], &branch.orbits[i + 1]);
                    (p.mesh_hz - f) * (q.mesh_hz - f) <= 0.0
                })
                .unwrap()
        };
        let first = crossing(0..a);
        let last = crossing(b..branch.orbits.len() - 1);
        // Each orbit at f: its range, and its state (y, y') at t = 0.
        let polish = |i: usize| {
            let (x, _) = nl.solve(f, &branch.orbits[i].x).unwrap();
            let d = nl.deflection_samples(&x);
            let lo = d[0].iter().copied().fold(f64::INFINITY, f64::min);
            let hi = d[0].iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let state = nl.modal_state(&x, f);
            ((lo, hi), (state[0], state[1]))
        };
        let ((small, _), (large, start)) = {
            let (p, q) = (polish(first), polish(last));
            if p.0 .1 - p.0 .0 < q.0 .1 - q.0 .0 {
                (p, q)
            } else {
                (q, p)
            }
        };
        // From the static deflection at rest: the small orbit. From the large orbit's
        // state: the large one, which is therefore an attractor too. (Measured: 7e-8 and
        // 1.3e-6 of the amplitude; the bound leaves room for the 24 harmonics' truncation
        // and the integrator's step.)
        let from_rest = integrate(f, 1.0, 0.0, 300);
        let from_large = integrate(f, start.0, start.1, 300);
        for (got, want) in [(from_rest, small), (from_large, large)] {
            let amp = want.1 - want.0;
            assert!(
                (got.0 - want.0).abs() < 1e-5 * amp && (got.1 - want.1).abs() < 1e-5 * amp,
                "time integration {got:?}, balance {want:?}"
            );
        }
        assert!(large.1 - large.0 > 1.5 * (small.1 - small.0));
    }
}

#[cfg(test)]
mod bearing_clearance_tests {
    use super::*;

    const W: f64 = 100.0;
    const ZETA: f64 = 0.05;
    /// Radial clearance, m (the unit of length here).
    const C: f64 = 1.0;
    /// Rotating force per unit mass, as `W^2` times a deflection of 0.2 clearances.
    const F: f64 = 0.2 * W * W * C;
    /// A weak linear spring (`KAPPA^2` per unit mass) that centres the free circle: without
    /// it the circle within the clearance may sit anywhere in it (a neutral mean).
    const KAPPA: f64 = 0.1 * W;

    /// The modes' natural frequency, rad/s: both springs.
    fn wm() -> f64 {
        (W * W + KAPPA * KAPPA).sqrt()
    }

    /// A mass on an isotropic two-direction spring with a round clearance, driven by a
    /// force of constant size turning at the forcing frequency:
    /// `z'' + 2 zeta Wm z' + KAPPA^2 z + W^2 (1 - C/|z|)^+ z = F e^{i Omega t}`
    /// (`z = x + i y`, `Wm^2 = W^2 + KAPPA^2`), as a two-mode balance whose two
    /// coordinates are one bearing.
    fn rotor(h: usize) -> HarmonicBalance {
        HarmonicBalance {
            omega: vec![wm(), wm()],
            zeta: ZETA,
            meshes: vec![(W * W, vec![1.0, 0.0]), (W * W, vec![0.0, 1.0])],
            variation: vec![vec![C64::new(0.0, 0.0); 2 * h + 1]; 2],
            load: vec![0.0, 0.0],
            harmonics: h,
            period: 1,
            // x = F cos(Omega t) = 2 Re{F/2 e^{i Omega t}}, y = F sin(Omega t).
            forcing: vec![(1, vec![C64::new(0.5 * F, 0.0), C64::new(0.0, -0.5 * F)])],
        }
    }

    /// The circular orbits' closed form: a centred circle of radius `R` turning with the
    /// force solves the equation exactly when
    /// `R |KAPPA^2 + W^2 (1 - C/R)^+ - Omega^2 + 2 i zeta Wm Omega| = F`. Its relative
    /// residual at radius `r` and forcing `omega`, rad/s.
    fn circle_residual(r: f64, omega: f64) -> f64 {
        let spring = KAPPA * KAPPA + if r > C { W * W * (1.0 - C / r) } else { 0.0 };
        let d = C64::new(spring - omega * omega, 2.0 * ZETA * wm() * omega);
        (r * d.norm() - F).abs() / F
    }

    /// The radial clearance as a two-dimensional contact law: the orbits are the exact
    /// circles of the closed form (the force on a circle is a pure first harmonic, so
    /// the balance carries no truncation), the branch runs from the planet pressed onto
    /// its pin at low frequency over a fold to the free circle within the clearance, and
    /// the Floquet multipliers say which of the three coexisting circles are stable.
    #[test]
    fn round_clearance_rotor_follows_the_closed_form_through_its_folds() {
        let h = 3;
        let hb = rotor(h);
        let nl = NonlinearBalance::with_signals(
            &hb,
            &|_, _| 1.0,
            &[1.0, 1.0],
            Contact { backlash: None },
            64,
        )
        .with_bearing_clearance(C, vec![[0, 1]]);
        assert_eq!(nl.meshes(), 0);
        let (from, to) = (0.3 * W / TAU, 1.5 * W / TAU);
        let branch = nl
            .continuation(&ContinuationOptions {
                from_hz: from,
                to_hz: to,
                max_step: 0.005,
                max_points: 4000,
                floquet_every: 1,
            })
            .unwrap();
        let last = branch.orbits.last().unwrap();
        assert!(last.mesh_hz >= to, "the branch ends at {} Hz", last.mesh_hz);
        let mut worst = 0.0f64;
        let mut harmonics = 0.0f64;
        let radius = |o: &Orbit| {
            let d = hb.deflections(&o.x);
            (2.0 * d[0][1].norm(), d)
        };
        for o in &branch.orbits {
            let (r, d) = radius(o);
            worst = worst.max(circle_residual(r, TAU * o.mesh_hz));
            // A circle: y lags x by a quarter period, nothing at other harmonics.
            assert!((d[1][1] - d[0][1] * C64::new(0.0, -1.0)).norm() < 1e-9 * r);
            for k in [0, 2, 3] {
                harmonics = harmonics.max(d[0][k].norm().max(d[1][k].norm()) / r);
            }
        }
        assert!(worst < 1e-9, "closed form residual {worst:e}");
        assert!(harmonics < 1e-9, "other harmonics {harmonics:e}");
        // Two folds: where the pressed circle's branch turns back (the discriminant of
        // its quadratic in R vanishes), and where it meets the free circle at R = C
        // (`C |KAPPA^2 - Omega^2 + i D Omega| = F`, `D = 2 zeta Wm`).
        let damp = 2.0 * ZETA * wm();
        assert_eq!(branch.folds.len(), 2, "folds {:?}", branch.folds);
        let upper = {
            // a R^2 + b R + c = 0 with a = S^2 + (D O)^2, S = Wm^2 - O^2,
            // b = -2 S W^2 C, c = W^4 C^2 - F^2: the largest O with real roots.
            let disc = |o: f64| {
                let s = wm() * wm() - o * o;
                let a = s * s + (damp * o).powi(2);
                (2.0 * s * W * W * C).powi(2) - 4.0 * a * (W.powi(4) * C * C - F * F)
            };
            let (mut lo, mut hi) = (0.6 * W, W);
            assert!(disc(lo) > 0.0 && disc(hi) < 0.0);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if disc(mid) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            lo / TAU
        };
        let lower = {
            // (K^2 - O^2)^2 + D^2 O^2 = (F / C)^2, a quadratic in u = O^2:
            // u^2 + (D^2 - 2 K^2) u + K^4 - (F / C)^2 = 0.
            let k2 = KAPPA * KAPPA;
            let b = damp * damp - 2.0 * k2;
            let c = k2 * k2 - (F / C).powi(2);
            ((-b + (b * b - 4.0 * c).sqrt()) / 2.0).sqrt() / TAU
        };
        let (f1, f2) = (
            branch.orbits[branch.folds[0]].mesh_hz,
            branch.orbits[branch.folds[1]].mesh_hz,
        );
        // The folds found are orbits on either side of the turning point, one step of
        // the continuation (at most 0.005 of the range) from it.
        let step = 0.005 * (to - from);
        assert!(
            (f1 - upper).abs() < step,
            "upper fold {f1} Hz, closed form {upper}"
        );
        assert!(
            (f2 - lower).abs() < step,
            "lower fold {f2} Hz, closed form {lower}"
        );
        // Stability: the pressed circle below the upper fold and the free circle are
        // stable, the middle one between the folds is not.
        let (i1, i2) = (branch.folds[0], branch.folds[1]);
        assert!(i2 > i1 + 10, "the middle branch has {} orbits", i2 - i1 - 1);
        let mut checked = [0usize; 2];
        for (i, o) in branch.orbits.iter().enumerate() {
            let near =
                (o.mesh_hz - upper).abs() < 2.0 * step || (o.mesh_hz - lower).abs() < 2.0 * step;
            if near {
                continue;
            }
            let Some(stable) = o.stable() else { continue };
            let middle = i > i1 && i < i2;
            assert_eq!(
                stable, !middle,
                "orbit {i} at {} Hz (folds {i1}, {i2})",
                o.mesh_hz
            );
            checked[usize::from(middle)] += 1;
            let (r, _) = radius(o);
            assert_eq!(o.bearing_free > 0.0, r <= C, "orbit {i}: radius {r}");
        }
        assert!(
            checked[0] > 50 && checked[1] > 10,
            "stability checked {checked:?}"
        );
    }
}
