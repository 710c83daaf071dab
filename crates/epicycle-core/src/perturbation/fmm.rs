//! Fast summation of Cauchy sums `F_c(f) = sum_p rho_pc / (f - z_p)` at real points `f`,
//! for sources `z_p` anywhere in the complex plane and several weight channels `c`: a
//! fast multipole method with a dual-tree traversal (a binary tree over the sorted
//! targets, a two-dimensional k-d tree over the sources). Only `Re F` is accumulated.
//!
//! Expansions about a source box (centre `c_s`, radius `r_s`: every source within `r_s` of
//! `c_s`) and a target box (centre `c_t` on the real axis, half-width `r_t`) are used when
//! `r_s + r_t <= THETA d`, `d = |c_t - c_s|`, with `p` terms such that
//! `theta'^p / (1 - theta') <= TRUNCATION`, `theta' = (r_s + r_t) / d`. Multipole moments
//! are exact (translating the first `p` moments of the children gives the first `p` of the
//! parent), local expansions are polynomials (translating them down is exact), so the only
//! truncation is that of the double series `sum_m sum_l` of a far interaction, bounded by
//! `sum_p |rho_p| theta'^p / (d (1 - theta'))` for all three far forms (multipole to local,
//! multipole to point, point to local).
//!
//! Besides `Re F_c`, every target receives two bounds per channel for the caller's error
//! estimate: the truncation bound of its far interactions, and an upper bound of
//! `sum_p m_pc / |f - z_p|` for the given masses `m_pc >= |rho_pc|` (the size of the terms,
//! to which rounding errors are proportional).
//!
//! Every interaction is a small matrix product (kernel matrix times weights, `channels`
//! columns), grouped per target box and done by `faer`'s matrix multiplication; the
//! targets are split into segments summed in parallel.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use num_complex::Complex64 as C64;
use rayon::prelude::*;

/// Separation ratio for far interactions.
const THETA: f64 = 0.3;
/// Truncation bound of one far interaction, relative to `sum |rho| / (d (1 - theta'))`.
const TRUNCATION: f64 = 1e-15;
/// The largest number of expansion terms: [`order`] at `THETA`.
pub const P_MAX: usize = 29;
/// Targets per leaf of the target tree.
const TARGET_LEAF: usize = 16;
/// Sources per leaf of the source tree.
const SOURCE_LEAF: usize = 4;
/// Pairs below which two boxes that are not well separated are summed directly.
const DIRECT_PAIRS: usize = 64;

/// Terms needed at separation ratio `theta` (at most [`P_MAX`]).
fn order(theta: f64) -> usize {
    if theta <= 1e-300 {
        return 1;
    }
    let p = ((TRUNCATION * (1.0 - theta)).ln() / theta.ln()).ceil();
    (p.max(1.0) as usize).min(P_MAX)
}

/// Scale of an expansion of a box of radius `r` (positive, so that point boxes divide
/// safely: their moments vanish beyond the first).
fn scale(r: f64) -> f64 {
    r.max(1e-250)
}

/// `|z|` without libm's `hypot` (no overflow at the magnitudes here).
fn abs(z: C64) -> f64 {
    (z.re * z.re + z.im * z.im).sqrt()
}

/// A vector of `len` zeros, written rather than allocated zeroed: `vec![0.0; len]` takes
/// fresh pages from the kernel's zero page, and the first write to each (these vectors are
/// accumulated into, read before written) then costs a copy-on-write fault and a TLB
/// shootdown across the threads; written zeros cost one ordinary fault per page.
pub(super) fn zeroed(len: usize) -> Vec<f64> {
    let mut v = Vec::with_capacity(len);
    v.resize(len, 0.0);
    v
}

/// `dst (m x n) += alpha a (m x k) b (k x n)`, all row-major.
pub(super) fn gemm(
    dst: &mut [f64],
    m: usize,
    n: usize,
    a: &[f64],
    k: usize,
    b: &[f64],
    alpha: f64,
) {
    if m == 0 || n == 0 || k == 0 {
        return;
    }
    matmul(
        MatMut::from_row_major_slice_mut(&mut dst[..m * n], m, n),
        Accum::Add,
        MatRef::from_row_major_slice(&a[..m * k], m, k),
        MatRef::from_row_major_slice(&b[..k * n], k, n),
        alpha,
        Par::Seq,
    );
}

/// Binomial coefficients `C(n, k)` for `n < 2 P_MAX`.
struct Binomials {
    c: Vec<f64>,
}

impl Binomials {
    const N: usize = 2 * P_MAX;

    fn new() -> Self {
        let n = Self::N;
        let mut c = vec![0.0; n * n];
        for i in 0..n {
            c[i * n] = 1.0;
            for k in 1..=i {
                c[i * n + k] =
                    c[(i - 1) * n + k - 1] + if k < i { c[(i - 1) * n + k] } else { 0.0 };
            }
        }
        Binomials { c }
    }

    fn get(&self, n: usize, k: usize) -> f64 {
        self.c[n * Self::N + k]
    }
}

struct TargetNode {
    lo: usize,
    hi: usize,
    c: f64,
    r: f64,
    kids: Option<[usize; 2]>,
}

/// A local expansion (real parts, `order x nc`, row-major) with the bounds of the far
/// interactions it holds.
struct Local {
    order: usize,
    b: Vec<f64>,
    trunc: Vec<f64>,
    mass: Vec<f64>,
}

impl Local {
    fn new(nc: usize) -> Self {
        Local {
            order: 0,
            b: Vec::new(),
            trunc: vec![0.0; nc],
            mass: vec![0.0; nc],
        }
    }

    fn grow(&mut self, p: usize, nc: usize) {
        if p > self.order {
            self.b.resize(p * nc, 0.0);
            self.order = p;
        }
    }
}

/// One segment of sorted targets with its tree and sums.
struct Segment {
    f: Vec<f64>,
    nodes: Vec<TargetNode>,
    locals: Vec<Option<Local>>,
    re: Vec<f64>,
    trunc: Vec<f64>,
    mass: Vec<f64>,
    /// The interactions with the current batch of sources, and the work space that sums
    /// them (both reused from batch to batch).
    lists: Lists,
    scratch: Scratch,
}

/// From this many targets on, [`Targets`] sums them in 8 parts in parallel.
pub const PARALLEL_TARGETS: usize = 4096;

/// The targets and the sums accumulated so far.
pub struct Targets {
    nc: usize,
    segments: Vec<Segment>,
    /// The last batch of sources in tree order (its buffers reused by the next batch:
    /// fresh allocations of this size cost page faults and TLB flushes on every batch).
    sources: Sources,
    moments: Moments,
    bin: Binomials,
}

/// Sums at the sorted targets (`i * nc + c`).
pub struct Sums {
    /// `Re F`.
    pub re: Vec<f64>,
    /// Truncation bound of `|F|`.
    pub trunc: Vec<f64>,
    /// Upper bound of `sum_p m_pc / |f - z_p|`.
    pub mass: Vec<f64>,
}

impl Targets {
    /// The tree of `sorted` (ascending, finite) targets with `nc` channels.
    pub fn new(sorted: Vec<f64>, nc: usize) -> Self {
        let m = sorted.len();
        // A fixed number of segments (summed in parallel), so that the results do not
        // depend on the number of threads.
        let parts = if m < PARALLEL_TARGETS { 1 } else { 8 };
        let size = m.div_ceil(parts.max(1)).max(1);
        let segments = sorted
            .chunks(size)
            .map(|f| {
                let mut nodes = Vec::new();
                build_targets(f, 0, f.len(), &mut nodes);
                let count = nodes.len();
                Segment {
                    f: f.to_vec(),
                    nodes,
                    locals: (0..count).map(|_| None).collect(),
                    re: zeroed(f.len() * nc),
                    trunc: zeroed(f.len() * nc),
                    mass: zeroed(f.len() * nc),
                    lists: Lists::default(),
                    scratch: Scratch::default(),
                }
            })
            .collect();
        Targets {
            nc,
            segments,
            sources: Sources::empty(nc),
            moments: Moments::default(),
            bin: Binomials::new(),
        }
    }

    /// Adds the sources `z` with weights `rho_re + i rho_im` and masses (`nc` per source,
    /// source-major).
    pub fn add(&mut self, z: &[C64], rho_re: &[f64], rho_im: &[f64], mass: &[f64]) {
        let nc = self.nc;
        if z.is_empty() || self.segments.is_empty() || nc == 0 {
            return;
        }
        self.sources.fill(z, rho_re, rho_im, mass);
        let sources = &self.sources;
        self.segments
            .par_iter_mut()
            .for_each(|seg| seg.traverse(sources, nc));
        let mut orders = vec![0usize; sources.nodes.len()];
        for seg in &self.segments {
            for (o, &p) in orders.iter_mut().zip(&seg.lists.orders) {
                *o = (*o).max(p);
            }
        }
        sources.moments(&orders, &self.bin, &mut self.moments);
        let (moments, bin) = (&self.moments, &self.bin);
        self.segments
            .par_iter_mut()
            .for_each(|seg| seg.apply(sources, moments, nc, bin));
    }

    /// Finishes the sums (translates the local expansions down to the targets).
    #[cfg(test)]
    pub fn finish(self) -> Sums {
        let len: usize = self.segments.iter().map(|s| s.re.len()).sum();
        let mut sums = Sums::zero(len);
        self.finish_segments().add_to(&mut sums);
        sums
    }

    /// Finishes the sums, segment by segment, and lets the sources and moments go: the
    /// sums stay in their segments until [`Finished::add_to`] adds them up (one copy of
    /// the targets' sums less than concatenating them first).
    pub fn finish_segments(mut self) -> Finished {
        let nc = self.nc;
        let bin = &self.bin;
        self.segments
            .par_iter_mut()
            .for_each(|seg| seg.finish(nc, bin));
        Finished {
            segments: self
                .segments
                .into_iter()
                .map(|seg| [seg.re, seg.trunc, seg.mass])
                .collect(),
        }
    }
}

/// The finished sums of [`Targets`], per segment (`[re, trunc, mass]`, in target order).
pub struct Finished {
    segments: Vec<[Vec<f64>; 3]>,
}

impl Finished {
    /// Adds these sums to `sums` (of the same targets and channels).
    pub fn add_to(&self, sums: &mut Sums) {
        let mut at = 0;
        for [re, trunc, mass] in &self.segments {
            let range = at..at + re.len();
            for (a, b) in [
                (&mut sums.re[range.clone()], re),
                (&mut sums.trunc[range.clone()], trunc),
                (&mut sums.mass[range], mass),
            ] {
                a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
            }
            at += re.len();
        }
    }
}

impl Sums {
    /// Zero sums of `len` values (targets times channels).
    pub fn zero(len: usize) -> Self {
        Sums {
            re: zeroed(len),
            trunc: zeroed(len),
            mass: zeroed(len),
        }
    }
}

/// Work space of one target box's interactions.
#[derive(Default)]
struct Scratch {
    /// Kernel matrices: `[Re K | -Im K]` and `|K|`.
    ka: Vec<f64>,
    kc: Vec<f64>,
    /// Weights: `[Re rho; Im rho]` (or the moments'), and the masses.
    wa: Vec<f64>,
    wc: Vec<f64>,
}

impl Segment {
    fn apply(&mut self, s: &Sources, moments: &Moments, nc: usize, bin: &Binomials) {
        let lists = std::mem::take(&mut self.lists);
        let mut scr = std::mem::take(&mut self.scratch);
        for (t, items) in lists.by_target() {
            self.direct(t, items, s, nc, &mut scr);
            self.m2p(t, items, s, moments, nc, &mut scr);
            self.p2l(t, items, s, nc, &mut scr);
            self.m2l(t, items, s, moments, nc, bin, &mut scr);
        }
        self.lists = lists;
        self.scratch = scr;
    }

    /// The interaction lists of this segment's tree with the sources' tree.
    fn traverse(&mut self, s: &Sources, nc: usize) {
        let mut lists = std::mem::take(&mut self.lists);
        traverse(self, s, nc, &mut lists);
        self.lists = lists;
    }

    /// Direct sums: `Re F += Re(K rho)`, masses `+= |K| m`, `K_ij = 1 / (f_i - z_j)`.
    fn direct(&mut self, t: usize, items: &[Item], s: &Sources, nc: usize, scr: &mut Scratch) {
        let ranges: Vec<(usize, usize)> = items
            .iter()
            .filter(|it| it.kind == Kind::Direct)
            .map(|it| (s.nodes[it.s].lo, s.nodes[it.s].hi))
            .collect();
        let k: usize = ranges.iter().map(|(a, b)| b - a).sum();
        if k == 0 {
            return;
        }
        let tn = &self.nodes[t];
        let nt = tn.hi - tn.lo;
        stack_rows(&ranges, &[&s.rho_re, &s.rho_im], nc, &mut scr.wa);
        stack_rows(&ranges, &[&s.mass], nc, &mut scr.wc);
        let k2 = 2 * k;
        for (v, len) in [(&mut scr.ka, nt * k2), (&mut scr.kc, nt * k)] {
            v.clear();
            v.resize(len, 0.0);
        }
        for (i, &f) in self.f[tn.lo..tn.hi].iter().enumerate() {
            let mut col = 0;
            for &(a, b) in &ranges {
                for zj in &s.z[a..b] {
                    // 1 / (f - z) = (dx + i dy) / |.|^2, dx = f - Re z, dy = Im z.
                    let (dx, dy) = (f - zj.re, zj.im);
                    let q = 1.0 / (dx * dx + dy * dy);
                    scr.ka[i * k2 + col] = dx * q;
                    scr.ka[i * k2 + k + col] = -dy * q;
                    scr.kc[i * k + col] = q.sqrt();
                    col += 1;
                }
            }
        }
        let (lo, hi) = (tn.lo * nc, tn.hi * nc);
        gemm(&mut self.re[lo..hi], nt, nc, &scr.ka, k2, &scr.wa, 1.0);
        gemm(&mut self.mass[lo..hi], nt, nc, &scr.kc, k, &scr.wc, 1.0);
    }

    /// Multipoles at the targets: `F = sum_m a_m s^m / (f - c)^(m + 1)`.
    fn m2p(
        &mut self,
        t: usize,
        items: &[Item],
        s: &Sources,
        moments: &Moments,
        nc: usize,
        scr: &mut Scratch,
    ) {
        let used: Vec<&Item> = items.iter().filter(|it| it.kind == Kind::M2P).collect();
        if used.is_empty() {
            return;
        }
        let tn = &self.nodes[t];
        let nt = tn.hi - tn.lo;
        let k: usize = used.iter().map(|it| it.p).sum();
        let k2 = 2 * k;
        stack_moments(&used, moments, nc, &mut scr.wa);
        scr.ka.clear();
        scr.ka.resize(nt * k2, 0.0);
        for (i, &f) in self.f[tn.lo..tn.hi].iter().enumerate() {
            let mut col = 0;
            for it in &used {
                let sn = &s.nodes[it.s];
                let w = (C64::new(f, 0.0) - sn.c).inv();
                let x = w * scale(sn.r);
                let mut pw = w;
                for _ in 0..it.p {
                    scr.ka[i * k2 + col] = pw.re;
                    scr.ka[i * k2 + k + col] = -pw.im;
                    pw *= x;
                    col += 1;
                }
            }
        }
        let (lo, hi) = (tn.lo * nc, tn.hi * nc);
        gemm(&mut self.re[lo..hi], nt, nc, &scr.ka, k2, &scr.wa, 1.0);
        // The bounds of a far interaction depend on the boxes only: they go with the
        // local expansion's, which every target of the box receives.
        let local = self.locals[t].get_or_insert_with(|| Local::new(nc));
        for it in &used {
            let (tb, mb) = bounds(tn, &s.nodes[it.s], it.p);
            for c in 0..nc {
                local.trunc[c] += s.node_mass[it.s * nc + c] * tb;
                local.mass[c] += s.node_mass[it.s * nc + c] * mb;
            }
        }
    }

    /// Sources into the local expansion: `b_l = -sum rho r^l / (z - c)^(l + 1)`.
    fn p2l(&mut self, t: usize, items: &[Item], s: &Sources, nc: usize, scr: &mut Scratch) {
        let used: Vec<&Item> = items.iter().filter(|it| it.kind == Kind::P2L).collect();
        if used.is_empty() {
            return;
        }
        let (tc, sc) = (self.nodes[t].c, scale(self.nodes[t].r));
        let p = used.iter().map(|it| it.p).max().unwrap_or(0);
        let ranges: Vec<(usize, usize)> = used
            .iter()
            .map(|it| (s.nodes[it.s].lo, s.nodes[it.s].hi))
            .collect();
        let k: usize = ranges.iter().map(|(a, b)| b - a).sum();
        let k2 = 2 * k;
        stack_rows(&ranges, &[&s.rho_re, &s.rho_im], nc, &mut scr.wa);
        scr.ka.clear();
        scr.ka.resize(p * k2, 0.0);
        let mut col = 0;
        for &(a, b) in &ranges {
            for zj in &s.z[a..b] {
                let u = (*zj - tc).inv();
                let x = u * sc;
                let mut pw = -u;
                for l in 0..p {
                    scr.ka[l * k2 + col] = pw.re;
                    scr.ka[l * k2 + k + col] = -pw.im;
                    pw *= x;
                }
                col += 1;
            }
        }
        let local = self.locals[t].get_or_insert_with(|| Local::new(nc));
        local.grow(p, nc);
        gemm(&mut local.b, p, nc, &scr.ka, k2, &scr.wa, 1.0);
        for it in &used {
            let (tb, mb) = bounds(&self.nodes[t], &s.nodes[it.s], it.p);
            for c in 0..nc {
                local.trunc[c] += s.node_mass[it.s * nc + c] * tb;
                local.mass[c] += s.node_mass[it.s * nc + c] * mb;
            }
        }
    }

    /// Multipoles into the local expansion:
    /// `b_l = sum_m a_m C(m + l, l) X^m Y^l / D`, `D = c_t - c_s`, `X = s_s / D`,
    /// `Y = -s_t / D` (scaled coefficients).
    #[allow(clippy::too_many_arguments)]
    fn m2l(
        &mut self,
        t: usize,
        items: &[Item],
        s: &Sources,
        moments: &Moments,
        nc: usize,
        bin: &Binomials,
        scr: &mut Scratch,
    ) {
        let used: Vec<&Item> = items.iter().filter(|it| it.kind == Kind::M2L).collect();
        if used.is_empty() {
            return;
        }
        let (tc, st) = (self.nodes[t].c, scale(self.nodes[t].r));
        let p = used.iter().map(|it| it.p).max().unwrap_or(0);
        let k: usize = used.iter().map(|it| it.p).sum();
        let k2 = 2 * k;
        stack_moments(&used, moments, nc, &mut scr.wa);
        scr.ka.clear();
        scr.ka.resize(p * k2, 0.0);
        let mut col = 0;
        let mut xp = [C64::new(0.0, 0.0); P_MAX];
        let mut yp = [C64::new(0.0, 0.0); P_MAX];
        for it in &used {
            let sn = &s.nodes[it.s];
            let inv = (C64::new(tc, 0.0) - sn.c).inv();
            let x = inv * scale(sn.r);
            let y = -inv * st;
            xp[0] = inv;
            yp[0] = C64::new(1.0, 0.0);
            for q in 1..p.max(it.p) {
                if q < it.p {
                    xp[q] = xp[q - 1] * x;
                }
                if q < p {
                    yp[q] = yp[q - 1] * y;
                }
            }
            for (l, yl) in yp[..p].iter().enumerate() {
                for (m, xm) in xp[..it.p].iter().enumerate() {
                    let v = xm * yl * bin.get(m + l, l);
                    scr.ka[l * k2 + col + m] = v.re;
                    scr.ka[l * k2 + k + col + m] = -v.im;
                }
            }
            col += it.p;
        }
        let local = self.locals[t].get_or_insert_with(|| Local::new(nc));
        local.grow(p, nc);
        gemm(&mut local.b, p, nc, &scr.ka, k2, &scr.wa, 1.0);
        for it in &used {
            let (tb, mb) = bounds(&self.nodes[t], &s.nodes[it.s], it.p);
            for c in 0..nc {
                local.trunc[c] += s.node_mass[it.s * nc + c] * tb;
                local.mass[c] += s.node_mass[it.s * nc + c] * mb;
            }
        }
    }

    /// Translates the local expansions down: to internal children exactly, and evaluates
    /// them at the targets of leaf children.
    fn finish(&mut self, nc: usize, bin: &Binomials) {
        let mut x = Vec::new();
        for t in 0..self.nodes.len() {
            let Some(local) = self.locals[t].take() else {
                continue;
            };
            let (c1, r1) = (self.nodes[t].c, self.nodes[t].r);
            match self.nodes[t].kids {
                Some(kids) => {
                    for k in kids {
                        let (c2, r2) = (self.nodes[k].c, self.nodes[k].r);
                        let child = self.locals[k].get_or_insert_with(|| Local::new(nc));
                        l2l(&local, c1, r1, child, c2, r2, nc, bin);
                    }
                }
                None => {
                    let (lo, hi) = (self.nodes[t].lo, self.nodes[t].hi);
                    let p = local.order;
                    x.clear();
                    x.resize((hi - lo) * p, 0.0);
                    for (i, &f) in self.f[lo..hi].iter().enumerate() {
                        let u = (f - c1) / scale(r1);
                        let mut pw = 1.0;
                        for l in 0..p {
                            x[i * p + l] = pw;
                            pw *= u;
                        }
                    }
                    gemm(
                        &mut self.re[lo * nc..hi * nc],
                        hi - lo,
                        nc,
                        &x,
                        p,
                        &local.b,
                        1.0,
                    );
                    for i in lo..hi {
                        for c in 0..nc {
                            self.trunc[i * nc + c] += local.trunc[c];
                            self.mass[i * nc + c] += local.mass[c];
                        }
                    }
                }
            }
        }
    }
}

/// Truncation and mass factors of a far interaction (to multiply by the source box's
/// mass): `theta'^p / (d (1 - theta'))` and `1 / (d (1 - theta'))`.
fn bounds(t: &TargetNode, s: &SourceNode, p: usize) -> (f64, f64) {
    let d = abs(C64::new(t.c, 0.0) - s.c);
    let theta = (t.r + s.r) / d;
    let m = 1.0 / (d * (1.0 - theta));
    (m * theta.powi(p as i32), m)
}

/// The rows `ranges` of row-major `nc`-column matrices, stacked: every range of the first
/// matrix, then every range of the next (the real parts, then the imaginary parts).
fn stack_rows(ranges: &[(usize, usize)], parts: &[&[f64]], nc: usize, out: &mut Vec<f64>) {
    out.clear();
    for v in parts {
        for &(a, b) in ranges {
            out.extend_from_slice(&v[a * nc..b * nc]);
        }
    }
}

/// The first `p` moments of each item's source box, stacked: the real parts of every
/// item, then the imaginary parts.
fn stack_moments(items: &[&Item], moments: &Moments, nc: usize, out: &mut Vec<f64>) {
    out.clear();
    for it in items {
        out.extend_from_slice(&moments.get(it.s).0[..it.p * nc]);
    }
    for it in items {
        out.extend_from_slice(&moments.get(it.s).1[..it.p * nc]);
    }
}

/// Local expansion of a parent (`c1`, `r1`) translated to a child (`c2`, `r2`), added:
/// `b2_l = sum_k b1_k C(k, l) (s2 / s1)^l ((c2 - c1) / s1)^(k - l)`.
#[allow(clippy::too_many_arguments)]
fn l2l(
    parent: &Local,
    c1: f64,
    r1: f64,
    child: &mut Local,
    c2: f64,
    r2: f64,
    nc: usize,
    bin: &Binomials,
) {
    for c in 0..nc {
        child.trunc[c] += parent.trunc[c];
        child.mass[c] += parent.mass[c];
    }
    let p = parent.order;
    if p == 0 {
        return;
    }
    child.grow(p, nc);
    let (s1, s2) = (scale(r1), scale(r2));
    let alpha = s2 / s1;
    let t = (c2 - c1) / s1;
    let mut tp = [0.0; P_MAX];
    tp[0] = 1.0;
    for k in 1..p {
        tp[k] = tp[k - 1] * t;
    }
    let mut m = vec![0.0; p * p];
    let mut ap = 1.0;
    for l in 0..p {
        for k in l..p {
            m[l * p + k] = bin.get(k, l) * tp[k - l] * ap;
        }
        ap *= alpha;
    }
    gemm(&mut child.b, p, nc, &m, p, &parent.b, 1.0);
}

fn build_targets(f: &[f64], lo: usize, hi: usize, nodes: &mut Vec<TargetNode>) -> usize {
    let id = nodes.len();
    let (a, b) = (f[lo], f[hi - 1]);
    nodes.push(TargetNode {
        lo,
        hi,
        c: 0.5 * (a + b),
        r: 0.5 * (b - a),
        kids: None,
    });
    if hi - lo > TARGET_LEAF {
        let mid = lo + (hi - lo) / 2;
        let k0 = build_targets(f, lo, mid, nodes);
        let k1 = build_targets(f, mid, hi, nodes);
        nodes[id].kids = Some([k0, k1]);
    }
    id
}

struct SourceNode {
    lo: usize,
    hi: usize,
    c: C64,
    r: f64,
    kids: Option<[usize; 2]>,
}

/// Sources in tree order with their k-d tree.
struct Sources {
    nc: usize,
    /// The tree order: `perm[i]` is the caller's index of the `i`-th source.
    perm: Vec<usize>,
    z: Vec<C64>,
    rho_re: Vec<f64>,
    rho_im: Vec<f64>,
    mass: Vec<f64>,
    nodes: Vec<SourceNode>,
    /// Per node, per channel: the sum of the masses.
    node_mass: Vec<f64>,
}

impl Sources {
    fn empty(nc: usize) -> Self {
        Sources {
            nc,
            perm: Vec::new(),
            z: Vec::new(),
            rho_re: Vec::new(),
            rho_im: Vec::new(),
            mass: Vec::new(),
            nodes: Vec::new(),
            node_mass: Vec::new(),
        }
    }

    /// These sources in tree order with their tree (replacing the previous ones).
    fn fill(&mut self, z: &[C64], rho_re: &[f64], rho_im: &[f64], mass: &[f64]) {
        let (n, nc) = (z.len(), self.nc);
        let perm = &mut self.perm;
        perm.clear();
        perm.extend(0..n);
        let nodes = &mut self.nodes;
        nodes.clear();
        build_sources(z, perm, 0, n, nodes);
        let gather = |v: &[f64], out: &mut Vec<f64>| {
            out.clear();
            // (Reserved at once: grown pole by pole, a batch of this size is copied some
            // twenty times over, into fresh pages each time.)
            out.reserve(n * nc);
            for &i in perm.iter() {
                out.extend_from_slice(&v[i * nc..(i + 1) * nc]);
            }
        };
        gather(rho_re, &mut self.rho_re);
        gather(rho_im, &mut self.rho_im);
        gather(mass, &mut self.mass);
        let mass = &self.mass;
        self.z.clear();
        self.z.reserve(n);
        self.z.extend(perm.iter().map(|&i| z[i]));
        let node_mass = &mut self.node_mass;
        node_mass.clear();
        node_mass.resize(nodes.len() * nc, 0.0);
        for (k, node) in nodes.iter().enumerate().rev() {
            match node.kids {
                Some([a, b]) => {
                    for c in 0..nc {
                        node_mass[k * nc + c] = node_mass[a * nc + c] + node_mass[b * nc + c];
                    }
                }
                None => {
                    for j in node.lo..node.hi {
                        for c in 0..nc {
                            node_mass[k * nc + c] += mass[j * nc + c];
                        }
                    }
                }
            }
        }
    }

    /// Multipole moments `a_m = sum rho ((z - c) / s)^m` of every node up to the order its
    /// interactions need: from the sources for a node with few of them, else from the
    /// children's moments (which then need as many).
    fn moments(&self, orders: &[usize], bin: &Binomials, out: &mut Moments) {
        let nc = self.nc;
        let mut order = orders.to_vec();
        let from_sources = |k: usize, p: usize| {
            let node = &self.nodes[k];
            node.kids.is_none() || node.hi - node.lo <= 2 * p
        };
        for k in 0..self.nodes.len() {
            if let Some(kids) = self.nodes[k].kids {
                if order[k] > 0 && !from_sources(k, order[k]) {
                    for c in kids {
                        order[c] = order[c].max(order[k]);
                    }
                }
            }
        }
        out.recycle(self.nodes.len());
        let Moments {
            re,
            im,
            pool,
            ka,
            kb,
        } = out;
        let take = |pool: &mut Vec<Vec<f64>>, len: usize| {
            let mut v = pool.pop().unwrap_or_default();
            v.clear();
            v.resize(len, 0.0);
            v
        };
        for k in (0..self.nodes.len()).rev() {
            let p = order[k];
            if p == 0 {
                continue;
            }
            let node = &self.nodes[k];
            let mut mr = take(pool, p * nc);
            let mut mi = take(pool, p * nc);
            let s = scale(node.r);
            if from_sources(k, p) {
                // A = P rho with P_mj = ((z_j - c) / s)^m.
                let ns = node.hi - node.lo;
                ka.clear();
                ka.resize(p * ns, 0.0);
                kb.clear();
                kb.resize(p * ns, 0.0);
                for (j, zj) in self.z[node.lo..node.hi].iter().enumerate() {
                    let t = (*zj - node.c) / s;
                    let mut pw = C64::new(1.0, 0.0);
                    for m in 0..p {
                        ka[m * ns + j] = pw.re;
                        kb[m * ns + j] = pw.im;
                        pw *= t;
                    }
                }
                let (rr, ri) = (
                    &self.rho_re[node.lo * nc..node.hi * nc],
                    &self.rho_im[node.lo * nc..node.hi * nc],
                );
                gemm(&mut mr, p, nc, ka, ns, rr, 1.0);
                gemm(&mut mr, p, nc, kb, ns, ri, -1.0);
                gemm(&mut mi, p, nc, ka, ns, ri, 1.0);
                gemm(&mut mi, p, nc, kb, ns, rr, 1.0);
            } else if let Some(kids) = node.kids {
                for ch in kids {
                    // a_m += sum_k C(m, k) a1_k alpha^k t^(m - k).
                    let cn = &self.nodes[ch];
                    let alpha = scale(cn.r) / s;
                    let t = (cn.c - node.c) / s;
                    let mut tp = [C64::new(0.0, 0.0); P_MAX];
                    tp[0] = C64::new(1.0, 0.0);
                    for q in 1..p {
                        tp[q] = tp[q - 1] * t;
                    }
                    ka.clear();
                    ka.resize(p * p, 0.0);
                    kb.clear();
                    kb.resize(p * p, 0.0);
                    let mut ap = 1.0;
                    for kk in 0..p {
                        for m in kk..p {
                            let v = tp[m - kk] * (bin.get(m, kk) * ap);
                            ka[m * p + kk] = v.re;
                            kb[m * p + kk] = v.im;
                        }
                        ap *= alpha;
                    }
                    let (cr, ci) = (&re[ch][..p * nc], &im[ch][..p * nc]);
                    gemm(&mut mr, p, nc, ka, p, cr, 1.0);
                    gemm(&mut mr, p, nc, kb, p, ci, -1.0);
                    gemm(&mut mi, p, nc, ka, p, ci, 1.0);
                    gemm(&mut mi, p, nc, kb, p, cr, 1.0);
                }
                // Children's moments not used by an interaction of their own are done with.
                for ch in kids {
                    if orders[ch] == 0 {
                        pool.push(std::mem::take(&mut re[ch]));
                        pool.push(std::mem::take(&mut im[ch]));
                    }
                }
            }
            re[k] = mr;
            im[k] = mi;
        }
    }
}

/// The multipole moments of the source nodes (empty for a node no interaction uses), with
/// the buffers of a previous batch kept for reuse.
#[derive(Default)]
struct Moments {
    re: Vec<Vec<f64>>,
    im: Vec<Vec<f64>>,
    pool: Vec<Vec<f64>>,
    ka: Vec<f64>,
    kb: Vec<f64>,
}

impl Moments {
    /// Returns every node's buffers to the pool and makes room for `nodes` nodes.
    fn recycle(&mut self, nodes: usize) {
        for v in self.re.drain(..).chain(self.im.drain(..)) {
            if v.capacity() > 0 {
                self.pool.push(v);
            }
        }
        self.re.resize_with(nodes, Vec::new);
        self.im.resize_with(nodes, Vec::new);
    }

    fn get(&self, k: usize) -> (&[f64], &[f64]) {
        (&self.re[k], &self.im[k])
    }
}

fn build_sources(
    z: &[C64],
    perm: &mut [usize],
    lo: usize,
    hi: usize,
    nodes: &mut Vec<SourceNode>,
) -> usize {
    let id = nodes.len();
    let slice = &perm[lo..hi];
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &i in slice {
        x0 = x0.min(z[i].re);
        x1 = x1.max(z[i].re);
        y0 = y0.min(z[i].im);
        y1 = y1.max(z[i].im);
    }
    let c = C64::new(0.5 * (x0 + x1), 0.5 * (y0 + y1));
    // The radius about the centre, with a relative margin for the rounding of the
    // distances (the bounds rely on every source lying inside).
    let r = slice.iter().map(|&i| abs(z[i] - c)).fold(0.0, f64::max) * (1.0 + 1e-12);
    nodes.push(SourceNode {
        lo,
        hi,
        c,
        r,
        kids: None,
    });
    if hi - lo > SOURCE_LEAF && r > 0.0 {
        let mid = (hi - lo) / 2;
        let along_x = x1 - x0 >= y1 - y0;
        perm[lo..hi].select_nth_unstable_by(mid, |&a, &b| {
            if along_x {
                z[a].re.total_cmp(&z[b].re)
            } else {
                z[a].im.total_cmp(&z[b].im)
            }
        });
        let k0 = build_sources(z, perm, lo, lo + mid, nodes);
        let k1 = build_sources(z, perm, lo + mid, hi, nodes);
        nodes[id].kids = Some([k0, k1]);
    }
    id
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Direct,
    M2P,
    P2L,
    M2L,
}

#[derive(Debug, Clone, Copy)]
struct Item {
    t: usize,
    s: usize,
    p: usize,
    kind: Kind,
}

#[derive(Default)]
struct Lists {
    /// Sorted by target box.
    items: Vec<Item>,
    /// Per source node: the moments' order its interactions need.
    orders: Vec<usize>,
}

impl Lists {
    /// The items grouped by target box.
    fn by_target(&self) -> impl Iterator<Item = (usize, &[Item])> {
        self.items.chunk_by(|a, b| a.t == b.t).map(|g| (g[0].t, g))
    }
}

/// Fills `lists` with the interactions of the segment's tree with the sources' tree.
fn traverse(seg: &Segment, s: &Sources, nc: usize, lists: &mut Lists) {
    let ncf = nc as f64;
    let Lists { items, orders } = lists;
    items.clear();
    orders.clear();
    orders.resize(s.nodes.len(), 0);
    if seg.nodes.is_empty() || s.nodes.is_empty() {
        return;
    }
    let mut stack = vec![(0usize, 0usize)];
    while let Some((ti, si)) = stack.pop() {
        let tn = &seg.nodes[ti];
        let sn = &s.nodes[si];
        let (nt, ns) = (tn.hi - tn.lo, sn.hi - sn.lo);
        let d = abs(C64::new(tn.c, 0.0) - sn.c);
        let direct = (ns * nt) as f64 * (3.0 * ncf + 8.0);
        if tn.r + sn.r <= THETA * d {
            let p = order((tn.r + sn.r) / d);
            let pf = p as f64;
            // Costs in flops, the kernel matrices included.
            let m2p = nt as f64 * pf * (2.0 * ncf + 8.0);
            let p2l = ns as f64 * pf * (2.0 * ncf + 8.0);
            let m2l = pf * pf * (2.0 * ncf + 8.0);
            let best = direct.min(m2p).min(p2l).min(m2l);
            let kind = if best == direct {
                Kind::Direct
            } else if best == m2l {
                Kind::M2L
            } else if best == p2l {
                Kind::P2L
            } else {
                Kind::M2P
            };
            if matches!(kind, Kind::M2L | Kind::M2P) {
                orders[si] = orders[si].max(p);
            }
            items.push(Item {
                t: ti,
                s: si,
                p,
                kind,
            });
            continue;
        }
        if ns * nt <= DIRECT_PAIRS {
            items.push(Item {
                t: ti,
                s: si,
                p: 0,
                kind: Kind::Direct,
            });
            continue;
        }
        match (tn.kids, sn.kids) {
            (None, None) => items.push(Item {
                t: ti,
                s: si,
                p: 0,
                kind: Kind::Direct,
            }),
            (Some([a, b]), None) => {
                stack.push((a, si));
                stack.push((b, si));
            }
            (None, Some([a, b])) => {
                stack.push((ti, a));
                stack.push((ti, b));
            }
            (Some([a, b]), Some([c, e])) => {
                if tn.r >= sn.r {
                    stack.push((a, si));
                    stack.push((b, si));
                } else {
                    stack.push((ti, c));
                    stack.push((ti, e));
                }
            }
        }
    }
    items.sort_by_key(|it| it.t);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn orders_meet_the_truncation_bound() {
        assert_eq!(order(THETA), P_MAX);
        for theta in [0.01, 0.1, 0.2, 0.3, THETA] {
            let p = order(theta);
            assert!(theta.powi(p as i32) / (1.0 - theta) <= TRUNCATION * 1.000001);
            assert!(p == 1 || theta.powi(p as i32 - 1) / (1.0 - theta) > TRUNCATION);
        }
    }

    #[test]
    fn matches_the_direct_sum_within_its_bounds() {
        let mut st = 7u64;
        let nc = 3;
        // Sources near the real axis over six decades (heights proportional to the
        // distance from the origin, some far above), targets spread over the same range.
        let n = 20_000;
        let mut z = Vec::new();
        let (mut rr, mut ri, mut m) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..n {
            let x =
                10f64.powf(6.0 * lcg(&mut st) - 3.0) * if lcg(&mut st) < 0.3 { -1.0 } else { 1.0 };
            let y = if lcg(&mut st) < 0.05 {
                x.abs() * 3.0 * lcg(&mut st)
            } else {
                (0.001 + 0.05 * lcg(&mut st)) * x.abs()
            };
            z.push(C64::new(x, y));
            for _ in 0..nc {
                let (a, b) = (lcg(&mut st) - 0.5, lcg(&mut st) - 0.5);
                rr.push(a);
                ri.push(b);
                m.push(a.hypot(b));
            }
        }
        let mut f: Vec<f64> = (0..6000)
            .map(|_| 10f64.powf(6.0 * lcg(&mut st) - 3.0))
            .collect();
        f.sort_by(f64::total_cmp);
        let mut t = Targets::new(f.clone(), nc);
        let h = n / 2;
        t.add(&z[..h], &rr[..h * nc], &ri[..h * nc], &m[..h * nc]);
        t.add(&z[h..], &rr[h * nc..], &ri[h * nc..], &m[h * nc..]);
        let sums = t.finish();
        for (i, &fi) in f.iter().enumerate() {
            for c in 0..nc {
                let (mut exact, mut mass) = (0.0, 0.0);
                for j in 0..n {
                    let inv = (C64::new(fi, 0.0) - z[j]).inv();
                    exact += (C64::new(rr[j * nc + c], ri[j * nc + c]) * inv).re;
                    mass += m[j * nc + c] * inv.norm();
                }
                let got = sums.re[i * nc + c];
                let err = (got - exact).abs();
                assert!(
                    err <= sums.trunc[i * nc + c] + 1e-13 * mass,
                    "target {fi}: {got} vs {exact}, truncation bound {}",
                    sums.trunc[i * nc + c]
                );
                assert!(sums.mass[i * nc + c] >= mass * (1.0 - 1e-12));
                assert!(sums.mass[i * nc + c] <= 4.0 * mass);
            }
        }
    }
}
