//! First-order amplitudes at many mesh frequencies at once, for long base periods (a
//! damaged tooth: `H = harmonics x q` base harmonics, every candidate of every harmonic).
//!
//! The dense sum ([`Coupling::channel_amplitudes`]) costs `2 H n` lines of `n x channels`
//! terms at each mesh frequency, and the candidates number `~H G^2`: quadratic in `H`. Here
//! the same sum is rewritten exactly as one Cauchy sum per channel and evaluated at all
//! frequencies together by a fast multipole method ([`super::fmm`]).
//!
//! **The pole form.** Line `(h, k, sigma)` has the forcing frequency
//! `nu = h beta f + sigma omega_k` (`f` the mesh frequency in Hz, `beta = 2 pi / q`) and the
//! response `x_c(f) = sum_j g_cj H_j(nu)`, `g_cj = out_cj D_h[j,k] C_k / 2`. With
//! `H_j(nu) = 1/(omega_j^2 - nu^2 + 2 i zeta omega_j nu)` and its roots
//! `p_j^± = ± omega_dj + i zeta omega_j` (`omega_dj = omega_j sqrt(1 - zeta^2)`),
//! `H_j = (1/(nu - p_j^-) - 1/(nu - p_j^+)) / (2 omega_dj)`, so `x_c` is a sum of simple
//! poles in `f` at `z = (p_j^± - sigma omega_k) / (h beta)`, all in the upper half plane,
//! with residues `r = ∓ g_cj / (2 omega_dj h beta)`. For real `f`,
//! `|x_c(f)|^2 = x_c(f) conj(x_c(f))` and `conj(x_c(conj f))` has its poles in the lower
//! half plane, so `|x_c(f)|^2 = 2 Re sum_p r_p xt_p / (f - z_p)` with
//! `xt_p = conj(x_c(conj z_p)) = sum_j' conj(g_cj') Theta_j'(p)`,
//! `Theta_j'(p) = 1/(omega_j'^2 - p^2 - 2 i zeta omega_j' p)`. The squared amplitude of a
//! channel, `S_c(f) = sum over lines |x_c|^2`, is one Cauchy sum over `4 n^2 H` poles.
//! Undamped (`zeta = 0`) the poles reach the real axis and this form does not exist.
//!
//! **Accuracy.** The residues `r xt` are of order `|r|^2 / Im z`, much larger than the
//! contributions of far poles, which cancel: the sum loses the factor
//! `sum_p m_p / |f - z_p| / S(f)` (`m_p >= |r_p xt_p|` the size of the terms) to rounding.
//! The multipole method returns, per frequency and channel, a bound of its truncation error
//! and of that sum of sizes; the error estimate of `S` is
//! `2 (truncation + ROUNDING_FACTOR eps sum_p m_p / |f - z_p|)`, turned into a bound of each
//! group amplitude. Every frequency whose bound exceeds [`AMPLITUDE_TOLERANCE`] relative is
//! evaluated by the dense sum instead (on the paper's gearbox, a few dozen candidates of the
//! lowest harmonics, where the amplitude is small against the terms; on Lin & Parker's,
//! none).

use num_complex::Complex64 as C64;
use rayon::prelude::*;

use super::{fmm, Coupling};

const TAU: f64 = std::f64::consts::TAU;

/// Relative accuracy of every amplitude the fast path keeps; frequencies whose error bound
/// is larger are evaluated by the dense sum.
pub const AMPLITUDE_TOLERANCE: f64 = 1e-10;
/// Poles per batch of the multipole sum (bounds the memory: about 300 bytes per pole for
/// twelve channels).
const BATCH: usize = 1 << 17;
/// Groups of batches summed in parallel (a fixed number, so that the results do not depend
/// on the number of threads); each group adds its batches to one set of targets in turn.
const GROUPS: usize = 2;
/// Dense work (complex multiply-adds) above which the fast path is used. Below it the
/// dense sum is fast, and its results stay bit-identical (every healthy gearbox with the
/// default five harmonics is far below).
const DENSE_WORK: f64 = 1e9;

/// Group amplitudes with error bounds.
#[derive(Debug, Clone)]
pub struct Bounded {
    /// `values[i][g]`: amplitude of group `g` at frequency `i`, m.
    pub values: Vec<Vec<f64>>,
    /// `errors[i][g]`: bound of its error, m (zero for the dense sum).
    pub errors: Vec<Vec<f64>>,
}

impl Coupling {
    /// Amplitude per component group (max over members) at each of `mesh_hz`, m: the same
    /// as [`Coupling::group_amplitudes`] at each frequency, through the fast path when the
    /// dense work is large (then each value is within [`AMPLITUDE_TOLERANCE`] relative of
    /// the dense one).
    pub fn group_amplitudes_many(&self, mesh_hz: &[f64]) -> Vec<Vec<f64>> {
        self.bounded_group_amplitudes(mesh_hz).values
    }

    /// [`Coupling::group_amplitudes_many`] with the error bound of each value.
    pub fn bounded_group_amplitudes(&self, mesh_hz: &[f64]) -> Bounded {
        self.bounded_with(mesh_hz, self.dense_work(mesh_hz.len()) > DENSE_WORK)
    }

    /// [`Coupling::bounded_group_amplitudes`] through the fast path (where it exists)
    /// whatever the dense work: what the tests compare with the dense sum on gearboxes small
    /// enough for it.
    #[doc(hidden)]
    pub fn bounded_group_amplitudes_fast(&self, mesh_hz: &[f64]) -> Bounded {
        self.bounded_with(mesh_hz, true)
    }

    fn bounded_with(&self, mesh_hz: &[f64], fast: bool) -> Bounded {
        if fast {
            if let Some(mut b) = self.group_amplitudes_fast(mesh_hz) {
                let redo: Vec<usize> = (0..mesh_hz.len())
                    .filter(|&i| {
                        b.values[i].iter().zip(&b.errors[i]).any(|(v, e)| {
                            !(v.is_finite() && e.is_finite() && *e <= AMPLITUDE_TOLERANCE * v)
                        })
                    })
                    .collect();
                b.set_dense(self, mesh_hz, &redo);
                return b;
            }
        }
        Bounded::dense(self, mesh_hz)
    }

    /// The dense work of `targets` frequencies, in complex multiply-adds.
    fn dense_work(&self, targets: usize) -> f64 {
        let nonzero: usize = self
            .d
            .iter()
            .map(|dh| dh.iter().filter(|x| **x != C64::new(0.0, 0.0)).count())
            .sum();
        targets as f64 * 2.0 * nonzero as f64 * (self.out.len() as f64 + 2.0)
    }

    /// The fast path alone: group amplitudes at `mesh_hz` with their error bounds, no dense
    /// fallback (`None` when the pole form does not exist: no damping, or no modes or
    /// channels, or a non-finite frequency). The reference for it is
    /// [`Coupling::group_amplitudes`].
    #[doc(hidden)]
    pub fn group_amplitudes_fast(&self, mesh_hz: &[f64]) -> Option<Bounded> {
        let n = self.n();
        let nc = self.out.len();
        let ng = self.groups.len();
        if !(self.zeta > 0.0 && self.zeta < 1.0) || n == 0 || nc == 0 {
            return None;
        }
        if mesh_hz.iter().any(|f| !f.is_finite()) {
            return None;
        }
        // Distinct sorted targets.
        let mut sorted: Vec<f64> = mesh_hz.to_vec();
        sorted.sort_by(f64::total_cmp);
        sorted.dedup();
        let index: Vec<usize> = mesh_hz
            .iter()
            .map(|f| sorted.partition_point(|x| x < f))
            .collect();
        let form = PoleForm::new(self);
        // The lines of the harmonics that are whole multiples of the mesh frequency carry
        // the healthy mesh's variation, far stronger than the damage's own lines. In the
        // pole form their large residues can cost the weak damage resonances their digits
        // (the rounding of a Cauchy sum grows with its terms, not with its value), so their
        // poles are summed apart: where the sum of both sets is not accurate enough, those
        // `harmonics` lines (of `harmonics x q`) are added by the dense sum instead, at that
        // frequency only.
        let q = self.q as usize;
        let direct = |h: usize| q > 1 && h.is_multiple_of(q);
        let (whole, damage): (Vec<usize>, Vec<usize>) =
            (1..=self.d.len()).partition(|&h| direct(h));
        let (own, own_chunks) = form.sums(self, &sorted, &damage);
        let (healthy, healthy_chunks) = form.sums(self, &sorted, &whole);
        // The multipole sums' rounding (kernel, expansions and translations), the residues'
        // (sums over the modes, and over the active meshes' real and imaginary parts) and
        // the sum over the chunks.
        let rounding = (16.0
            + own_chunks.max(healthy_chunks) as f64
            + 2.0 * n as f64
            + 2.0 * self.meshes.len() as f64
            + 4.0 * fmm::P_MAX as f64)
            * f64::EPSILON;
        // Per channel: the value and error bound with both sets in the pole form, or, where
        // that bound is above the tolerance, with the whole harmonics by the dense sum.
        let channel = |u: usize, c: usize, whole: Option<&[f64]>| -> (f64, f64) {
            let i = u * nc + c;
            let bound = |s: &fmm::Sums| s.trunc[i] + rounding * s.mass[i];
            match whole {
                None => (
                    2.0 * (own.re[i] + healthy.re[i]),
                    2.0 * (bound(&own) + bound(&healthy)),
                ),
                Some(w) => (2.0 * own.re[i] + w[c], 2.0 * bound(&own)),
            }
        };
        let accurate = |u: usize, c: usize, whole: Option<&[f64]>| {
            let (s, e) = channel(u, c, whole);
            // (The amplitude's relative error is about half the power's: a margin.)
            s.is_finite() && e.is_finite() && e <= AMPLITUDE_TOLERANCE * s
        };
        let need: Vec<usize> = (0..sorted.len())
            .filter(|&u| !whole.is_empty() && (0..nc).any(|c| !accurate(u, c, None)))
            .collect();
        let whole_power: Vec<Vec<f64>> = need
            .par_iter()
            .map(|&u| self.channel_powers(sorted[u], direct))
            .collect();
        let mut whole_of: Vec<Option<usize>> = vec![None; sorted.len()];
        for (i, &u) in need.iter().enumerate() {
            whole_of[u] = Some(i);
        }
        let mut values = Vec::with_capacity(mesh_hz.len());
        let mut errors = Vec::with_capacity(mesh_hz.len());
        for &u in &index {
            // Per group: the computed maximum and the range the true one can take.
            let mut a = vec![0.0f64; ng];
            let mut hi = vec![0.0f64; ng];
            let mut lo = vec![0.0f64; ng];
            let whole = whole_of[u].map(|i| whole_power[i].as_slice());
            for c in 0..nc {
                let (s, e) = channel(u, c, whole);
                let g = self.channel_group[c];
                a[g] = a[g].max(s.max(0.0).sqrt());
                hi[g] = hi[g].max((s + e).max(0.0).sqrt());
                lo[g] = lo[g].max((s - e).max(0.0).sqrt());
            }
            let err: Vec<f64> = (0..ng).map(|g| (hi[g] - a[g]).max(a[g] - lo[g])).collect();
            values.push(a);
            errors.push(err);
        }
        Some(Bounded { values, errors })
    }
}

/// What the poles of every harmonic share: the roots, the conjugate responses `Theta`
/// folded with each mesh, and the classes of equal natural frequency.
///
/// `xt` of the pole of root `js` for the lines `(h, k)` is
/// `sum_j' conj(f_j') out_cj' Theta_j'(js)`, `f_j' = D_h[j', k] C_k / 2`. With
/// `D_h = sum_m gamma_hm b_m b_m^T` it is
/// `sum_m conj(gamma_hm) b_m[k] C_k / 2 Y_m(c, js)`, `Y_m(c, js) = sum_j' b_m[j'] out_cj'
/// Theta_j'(js)` tabulated once: a harmonic then costs its active meshes (one to five off
/// the whole harmonics for a damaged tooth) instead of a sum over every mode.
struct PoleForm {
    n: usize,
    nc: usize,
    meshes: usize,
    zeta: f64,
    /// Damped natural frequencies, rad/s.
    wd: Vec<f64>,
    /// Distinct natural frequencies (rad/s) and the class of each mode among them: modes of
    /// equal frequency (the repeated pairs, exactly equal) share their poles, whose
    /// residues are summed.
    uniq: Vec<f64>,
    class: Vec<usize>,
    /// `Y_m(c, js)` at `(m * nc + c) * 2n + js` (real and imaginary parts), and the bound
    /// `sum_j' |b_m[j'] out_cj'| |Theta_j'(js)|` of its terms.
    y_re: Vec<f64>,
    y_im: Vec<f64>,
    y_abs: Vec<f64>,
}

impl PoleForm {
    fn new(cp: &Coupling) -> Self {
        let (n, nc, zeta) = (cp.n(), cp.out.len(), cp.zeta);
        let meshes = cp.meshes.len();
        let wd: Vec<f64> = cp
            .omega
            .iter()
            .map(|w| w * (1.0 - zeta * zeta).sqrt())
            .collect();
        // Roots p_j^+ (index 2j) and p_j^- (2j + 1), and Theta_j'(js).
        let n2 = 2 * n;
        let roots: Vec<C64> = (0..n2)
            .map(|js| {
                let j = js / 2;
                let s = if js % 2 == 0 { 1.0 } else { -1.0 };
                C64::new(s * wd[j], zeta * cp.omega[j])
            })
            .collect();
        let theta: Vec<C64> = (0..n * n2)
            .map(|i| {
                let (jp, p) = (i / n2, roots[i % n2]);
                let w = cp.omega[jp];
                (C64::new(w * w, 0.0) - p * p - C64::new(0.0, 2.0 * zeta * w) * p).inv()
            })
            .collect();
        let size = meshes * nc * n2;
        let (mut y_re, mut y_im, mut y_abs) = (vec![0.0; size], vec![0.0; size], vec![0.0; size]);
        for (m, (_, b)) in cp.meshes.iter().enumerate() {
            for c in 0..nc {
                let at = (m * nc + c) * n2;
                for jp in 0..n {
                    let g = b[jp] * cp.out[c][jp];
                    if g == 0.0 {
                        continue;
                    }
                    for js in 0..n2 {
                        let t = theta[jp * n2 + js];
                        y_re[at + js] += g * t.re;
                        y_im[at + js] += g * t.im;
                        y_abs[at + js] += g.abs() * t.norm();
                    }
                }
            }
        }
        let mut uniq: Vec<f64> = Vec::new();
        let class: Vec<usize> = cp
            .omega
            .iter()
            .map(|&w| match uniq.iter().position(|&u| u == w) {
                Some(i) => i,
                None => {
                    uniq.push(w);
                    uniq.len() - 1
                }
            })
            .collect();
        PoleForm {
            n,
            nc,
            meshes,
            zeta,
            wd,
            uniq,
            class,
            y_re,
            y_im,
            y_abs,
        }
    }

    /// Pole slots per harmonic: (class of j, root, class of k).
    fn slots(&self) -> usize {
        let nu = self.uniq.len();
        nu * 2 * nu
    }

    /// The Cauchy sums of the poles of `harmonics` (from 1) at the `sorted` targets, `nc`
    /// channels, and the number of batches they were summed in.
    fn sums(&self, cp: &Coupling, sorted: &[f64], harmonics: &[usize]) -> (fmm::Sums, usize) {
        let nc = self.nc;
        let slots = self.slots();
        // The harmonics in chunks of about BATCH poles, each chunk's poles summed at every
        // target by its own multipole sum, the chunks in parallel (a fixed split: the
        // results do not depend on the number of threads).
        // (A whole number of batches per group, of equal size, balances the groups.)
        let batches = (harmonics.len() * 2 * slots)
            .div_ceil(BATCH)
            .div_ceil(GROUPS)
            * GROUPS;
        let per_chunk = harmonics.len().div_ceil(batches.max(1)).max(1);
        let chunks: Vec<&[usize]> = harmonics.chunks(per_chunk).collect();
        // The chunks in a fixed number of groups, each group's chunks added in turn to one
        // set of targets: the targets' sums (each the size of every target times every
        // channel) are allocated once per group rather than once per chunk, which for a
        // damaged ring (hundreds of harmonics, tens of thousands of targets) had the
        // allocator clearing fresh pages for most of the run.
        // (Each batch also sums its targets in parallel, but building a batch's source tree
        // and moments is sequential: groups keep both cores busy there.)
        let groups: Vec<&[&[usize]]> = chunks
            .chunks(chunks.len().div_ceil(GROUPS).max(1))
            .collect();
        let partial: Vec<fmm::Finished> = groups
            .par_iter()
            .map(|group| {
                let mut targets = fmm::Targets::new(sorted.to_vec(), nc);
                let mut batch = Batch::new(self, group.iter().map(|c| c.len()).max());
                for chunk in group.iter() {
                    batch.clear();
                    for &h in chunk.iter() {
                        batch.push_harmonic(self, cp, h);
                    }
                    targets.add(&batch.z, &batch.rho_re, &batch.rho_im, &batch.mass);
                }
                targets.finish_segments()
            })
            .collect();
        let mut sums = fmm::Sums::zero(sorted.len() * nc);
        for p in &partial {
            p.add_to(&mut sums);
        }
        (sums, chunks.len())
    }
}

/// The poles of a batch of harmonics with their weights and masses (`nc` per pole), and
/// the work space that builds them.
struct Batch {
    z: Vec<C64>,
    rho_re: Vec<f64>,
    rho_im: Vec<f64>,
    mass: Vec<f64>,
    /// Per harmonic: the summed residues per (class of j, root, class of k) and channel.
    acc_re: Vec<f64>,
    acc_im: Vec<f64>,
    acc_m: Vec<f64>,
    /// Per (h, k): `f_j = D_h[j, k] C_k / 2`.
    f: Vec<C64>,
    /// Per harmonic, `xt` (with its bound) per `k`, channel and root (`k`-major).
    xt_re: Vec<f64>,
    xt_im: Vec<f64>,
    xt_abs: Vec<f64>,
    /// Per harmonic: the meshes of non-zero weight, the rows of their `Y` tables
    /// (`[Y_re; Y_im]` and `|Y|`), and the weights `conj(gamma_hm) b_m[k] C_k / 2` per `k`
    /// (`[re | -im]`, `[im | re]` and `|.|`), the factors of `xt = W Y`.
    active: Vec<usize>,
    y: Vec<f64>,
    y_abs: Vec<f64>,
    w_re: Vec<f64>,
    w_im: Vec<f64>,
    w_abs: Vec<f64>,
}

impl Batch {
    fn new(form: &PoleForm, harmonics: Option<usize>) -> Self {
        let (n, nc, slots) = (form.n, form.nc, form.slots());
        let cap = 2 * slots * harmonics.unwrap_or(0);
        Batch {
            z: Vec::with_capacity(cap),
            rho_re: Vec::with_capacity(cap * nc),
            rho_im: Vec::with_capacity(cap * nc),
            mass: Vec::with_capacity(cap * nc),
            acc_re: vec![0.0; slots * nc],
            acc_im: vec![0.0; slots * nc],
            acc_m: vec![0.0; slots * nc],
            f: vec![C64::new(0.0, 0.0); n],
            xt_re: vec![0.0; n * nc * 2 * n],
            xt_im: vec![0.0; n * nc * 2 * n],
            xt_abs: vec![0.0; n * nc * 2 * n],
            active: Vec::with_capacity(form.meshes),
            y: Vec::new(),
            y_abs: Vec::new(),
            w_re: Vec::new(),
            w_im: Vec::new(),
            w_abs: Vec::new(),
        }
    }

    fn clear(&mut self) {
        self.z.clear();
        self.rho_re.clear();
        self.rho_im.clear();
        self.mass.clear();
    }

    /// Appends the poles of harmonic `h` (from 1): per slot, `sigma = +-1`.
    fn push_harmonic(&mut self, form: &PoleForm, cp: &Coupling, h: usize) {
        let (n, nc, nu) = (form.n, form.nc, form.uniq.len());
        let n2 = 2 * n;
        let zero = C64::new(0.0, 0.0);
        let dh = &cp.d[h - 1];
        let gamma = &cp.weights[h - 1];
        let hb = h as f64 * TAU / f64::from(cp.q);
        self.acc_re.iter_mut().for_each(|v| *v = 0.0);
        self.acc_im.iter_mut().for_each(|v| *v = 0.0);
        self.acc_m.iter_mut().for_each(|v| *v = 0.0);
        // xt_k(c, js) = sum_m w_km Y_m(c, js) for every k at once (one matrix product per
        // part), with the bound sum_m |w_km| |Y|_m(c, js).
        self.active.clear();
        self.active
            .extend((0..form.meshes).filter(|&m| gamma[m] != zero));
        let (ma, row) = (self.active.len(), nc * n2);
        self.y.clear();
        self.y_abs.clear();
        for part in [&form.y_re, &form.y_im] {
            for &m in &self.active {
                self.y.extend_from_slice(&part[m * row..(m + 1) * row]);
            }
        }
        for &m in &self.active {
            self.y_abs
                .extend_from_slice(&form.y_abs[m * row..(m + 1) * row]);
        }
        for v in [&mut self.w_re, &mut self.w_im] {
            v.clear();
            v.resize(n * 2 * ma, 0.0);
        }
        self.w_abs.clear();
        self.w_abs.resize(n * ma, 0.0);
        for k in 0..n {
            for (i, &m) in self.active.iter().enumerate() {
                let w = gamma[m].conj() * (cp.meshes[m].1[k] * 0.5 * cp.c0[k]);
                self.w_re[k * 2 * ma + i] = w.re;
                self.w_re[k * 2 * ma + ma + i] = -w.im;
                self.w_im[k * 2 * ma + i] = w.im;
                self.w_im[k * 2 * ma + ma + i] = w.re;
                self.w_abs[k * ma + i] = w.norm();
            }
        }
        for v in [&mut self.xt_re, &mut self.xt_im, &mut self.xt_abs] {
            v.iter_mut().for_each(|x| *x = 0.0);
        }
        fmm::gemm(&mut self.xt_re, n, row, &self.w_re, 2 * ma, &self.y, 1.0);
        fmm::gemm(&mut self.xt_im, n, row, &self.w_im, 2 * ma, &self.y, 1.0);
        fmm::gemm(&mut self.xt_abs, n, row, &self.w_abs, ma, &self.y_abs, 1.0);
        for k in 0..n {
            let mut any = false;
            for j in 0..n {
                self.f[j] = dh[j * n + k] * (0.5 * cp.c0[k]);
                any |= self.f[j] != zero;
            }
            if !any {
                continue;
            }
            let (xt_re, xt_im, xt_abs) = (
                &self.xt_re[k * row..(k + 1) * row],
                &self.xt_im[k * row..(k + 1) * row],
                &self.xt_abs[k * row..(k + 1) * row],
            );
            for j in 0..n {
                if self.f[j] == zero {
                    continue;
                }
                for s in 0..2 {
                    let js = 2 * j + s;
                    let slot = (form.class[j] * 2 + s) * nu + form.class[k];
                    let sign = if s == 0 { -1.0 } else { 1.0 };
                    let base = self.f[j] * (sign / (2.0 * form.wd[j] * hb));
                    for c in 0..nc {
                        let r = base * cp.out[c][j];
                        let xt = C64::new(xt_re[c * n2 + js], xt_im[c * n2 + js]);
                        let v = r * xt;
                        self.acc_re[slot * nc + c] += v.re;
                        self.acc_im[slot * nc + c] += v.im;
                        self.acc_m[slot * nc + c] +=
                            (r.re * r.re + r.im * r.im).sqrt() * xt_abs[c * n2 + js];
                    }
                }
            }
        }
        let zeta = form.zeta;
        for slot in 0..form.slots() {
            let m = &self.acc_m[slot * nc..(slot + 1) * nc];
            if m.iter().all(|x| *x == 0.0) {
                continue;
            }
            let (uj, s, uk) = (slot / (2 * nu), (slot / nu) % 2, slot % nu);
            let w = form.uniq[uj];
            let root = C64::new(
                if s == 0 { 1.0 } else { -1.0 } * w * (1.0 - zeta * zeta).sqrt(),
                zeta * w,
            );
            for sigma in [1.0, -1.0] {
                self.z.push((root - sigma * form.uniq[uk]) / hb);
                self.rho_re
                    .extend_from_slice(&self.acc_re[slot * nc..(slot + 1) * nc]);
                self.rho_im
                    .extend_from_slice(&self.acc_im[slot * nc..(slot + 1) * nc]);
                self.mass.extend_from_slice(m);
            }
        }
    }
}

impl Bounded {
    /// Every frequency by the dense sum.
    pub fn dense(coupling: &Coupling, mesh_hz: &[f64]) -> Bounded {
        let mut b = Bounded {
            values: vec![Vec::new(); mesh_hz.len()],
            errors: vec![Vec::new(); mesh_hz.len()],
        };
        let all: Vec<usize> = (0..mesh_hz.len()).collect();
        b.set_dense(coupling, mesh_hz, &all);
        b
    }

    /// Replaces the frequencies `which` by the dense sum (exact, error zero).
    pub fn set_dense(&mut self, coupling: &Coupling, mesh_hz: &[f64], which: &[usize]) {
        let dense: Vec<Vec<f64>> = which
            .par_iter()
            .map(|&i| coupling.group_amplitudes(mesh_hz[i]))
            .collect();
        for (&i, v) in which.iter().zip(dense) {
            self.errors[i] = vec![0.0; v.len()];
            self.values[i] = v;
        }
    }
}
