//! A small dense Hermitian-definite eigen solver, `H y = lambda M y`, for the blocks of
//! the cyclic-symmetry split ([`super::symmetric`]), real or complex.
//!
//! Hand-written because the blocks are tiny (3 to 6 unknowns for the built-in models):
//! faer's `self_adjoint_eigen` spends most of its time on set-up and allocation at these
//! sizes (about 5 us at n = 11, where the arithmetic is well under 1 us), and faer has no
//! generalized solver, so each block would also pay for its Cholesky and triangular
//! solves as separate calls. Here everything runs on arrays of a fixed capacity `C` (a
//! type parameter, at most [`MAX`]): Cholesky `M = L L^*`, `C = L^-1 H L^-*`, Householder
//! reduction of `C` to a Hermitian tridiagonal, a diagonal unitary that makes the
//! tridiagonal real, the implicit QL iteration with Wilkinson shifts (EISPACK `tql2`, one
//! rotation per step so that two problems can run side by side: [`ql_pair`]), and the
//! back-substitution `y = L^-* z`. One generic code serves `f64` and complex blocks.

// Dense linear algebra on fixed arrays reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use num_complex::Complex64 as C64;
use std::ops::{Add, Mul, Neg, Sub};

/// Largest block the solver takes: 9 is the largest block of the built-in models (the
/// planar model with two planets, whose k = N/2 class holds the three planet slots and the
/// three central translation pairs); larger blocks go to the dense solver.
pub const MAX: usize = 9;

/// The scalars of the blocks: `f64` or `Complex64`.
pub trait Field:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
    + PartialEq
    + std::fmt::Debug
{
    /// Zero.
    const ZERO: Self;
    /// Complex conjugate (identity for reals).
    fn conj(self) -> Self;
    /// Real part.
    fn re(self) -> f64;
    /// Squared modulus.
    fn abs2(self) -> f64;
    /// A real number as a scalar.
    fn real(x: f64) -> Self;
    /// Multiplication by a real number.
    fn scale(self, s: f64) -> Self;
}

impl Field for f64 {
    const ZERO: Self = 0.0;
    #[inline(always)]
    fn conj(self) -> Self {
        self
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self
    }
    #[inline(always)]
    fn abs2(self) -> f64 {
        self * self
    }
    #[inline(always)]
    fn real(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn scale(self, s: f64) -> Self {
        self * s
    }
}

impl Field for C64 {
    const ZERO: Self = C64::new(0.0, 0.0);
    #[inline(always)]
    fn conj(self) -> Self {
        C64::new(self.re, -self.im)
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self.re
    }
    #[inline(always)]
    fn abs2(self) -> f64 {
        self.re * self.re + self.im * self.im
    }
    #[inline(always)]
    fn real(x: f64) -> Self {
        C64::new(x, 0.0)
    }
    #[inline(always)]
    fn scale(self, s: f64) -> Self {
        C64::new(self.re * s, self.im * s)
    }
}

/// A square matrix of order at most `C` (the capacity), stored by rows. The capacity is a
/// type parameter so that the blocks of the usual models (order 6 or less) take a quarter
/// of the memory of the largest (the solve is bound by moving and clearing them as much
/// as by the arithmetic).
#[derive(Clone)]
pub struct Block<S: Field, const C: usize> {
    /// Order.
    pub n: usize,
    /// Entries, `a[i][j]`.
    pub a: [[S; C]; C],
}

impl<S: Field, const C: usize> Block<S, C> {
    /// A zero matrix of order `n` (at most `C`).
    pub fn zeros(n: usize) -> Self {
        assert!(n <= C, "block of order {n} exceeds {C}");
        Block {
            n,
            a: [[S::ZERO; C]; C],
        }
    }

    /// Entry `(i, j)`.
    #[inline(always)]
    pub fn get(&self, i: usize, j: usize) -> S {
        self.a[i][j]
    }

    /// Sets entry `(i, j)`.
    #[inline(always)]
    pub fn set(&mut self, i: usize, j: usize, v: S) {
        self.a[i][j] = v;
    }
}

/// Why the small solver gave up (the caller falls back to the dense solver).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SmallEigenError {
    /// The mass block has a non-positive pivot.
    NotPositiveDefinite,
    /// The QL iteration did not converge.
    NoConvergence,
}

/// Solves `H y = lambda M y` for Hermitian `H` and Hermitian positive definite `M` (only
/// their lower triangles are read). Returns the eigenvalues (unsorted) in `values[..n]`
/// and the eigenvectors as the ROWS of the returned block (row c holds the eigenvector of
/// `values[c]`), with `Y^* M Y = I`. (The split solves its blocks through [`Reduced`],
/// pairing their QL iterations with [`ql_pair`]; this single-problem form serves the
/// tests.)
#[cfg(test)]
pub fn hermitian_definite<S: Field, const C: usize>(
    h: &Block<S, C>,
    m: &Block<S, C>,
    values: &mut [f64; C],
) -> Result<Block<S, C>, SmallEigenError> {
    let mut r = Reduced::new(h, m)?;
    r.ql_alone()?;
    r.finish();
    values.copy_from_slice(&r.ql.d);
    Ok(r.zt)
}

/// A problem `H y = lambda M y` reduced to a real symmetric tridiagonal, ready for the QL
/// iteration ([`Reduced::ql_alone`], or [`ql_pair`] for two problems side by side) and
/// then [`Reduced::finish`], which maps the eigenvectors back.
pub struct Reduced<S: Field, const C: usize> {
    /// The tridiagonal; after the QL iteration `ql.d[..n]` holds the eigenvalues
    /// (unsorted).
    pub ql: Ql<C>,
    /// Rows: the transposed eigenvector matrix of the tridiagonal's similarity transform,
    /// turned by every QL rotation as it is made; after [`Reduced::finish`], row c is the
    /// eigenvector of `ql.d[c]`.
    pub zt: Block<S, C>,
    /// The Cholesky factor of M (not formed for a diagonal M).
    l: Block<S, C>,
    /// `1 / L_ii`.
    inv_diag: [f64; C],
    /// Whether M is diagonal.
    diagonal: bool,
}

impl<S: Field, const C: usize> Reduced<S, C> {
    /// Cholesky `M = L L^*`, `C = L^-1 H L^-*`, and the unitary reduction of `C` to a real
    /// symmetric tridiagonal.
    pub fn new(h: &Block<S, C>, m: &Block<S, C>) -> Result<Reduced<S, C>, SmallEigenError> {
        let n = h.n;
        debug_assert_eq!(m.n, n);
        // Cholesky M = L L^*, L lower with a real positive diagonal; C = L^-1 H L^-*.
        let mut l = Block::<S, C>::zeros(n);
        let mut a = Block::<S, C>::zeros(n);
        let mut inv_diag = [0.0; C];
        let diagonal = (1..n).all(|i| (0..i).all(|j| m.a[i][j] == S::ZERO));
        if diagonal {
            // A diagonal mass block (every block of the planar model, the planet blocks of the
            // paper models): C_ij = H_ij / sqrt(m_i m_j).
            for i in 0..n {
                let d = m.a[i][i].re();
                if d.is_nan() || d <= 0.0 {
                    return Err(SmallEigenError::NotPositiveDefinite);
                }
                inv_diag[i] = 1.0 / d.sqrt();
            }
            for i in 0..n {
                for j in 0..=i {
                    a.a[i][j] = h.a[i][j].scale(inv_diag[i] * inv_diag[j]);
                }
            }
        } else {
            for j in 0..n {
                let mut d = m.a[j][j].re();
                for k in 0..j {
                    d -= l.a[j][k].abs2();
                }
                if d.is_nan() || d <= 0.0 {
                    return Err(SmallEigenError::NotPositiveDefinite);
                }
                let ljj = d.sqrt();
                l.a[j][j] = S::real(ljj);
                let inv = 1.0 / ljj;
                inv_diag[j] = inv;
                for i in j + 1..n {
                    let mut s = m.a[i][j];
                    for k in 0..j {
                        s = s - l.a[i][k] * l.a[j][k].conj();
                    }
                    l.a[i][j] = s.scale(inv);
                }
            }
            // X = L^-1 H (full H from its lower triangle), then C = L^-1 X^*.
            let mut x = Block::<S, C>::zeros(n);
            for c in 0..n {
                for i in 0..n {
                    let mut s = if i >= c { h.a[i][c] } else { h.a[c][i].conj() };
                    for k in 0..i {
                        s = s - l.a[i][k] * x.a[k][c];
                    }
                    x.a[i][c] = s.scale(inv_diag[i]);
                }
            }
            for c in 0..n {
                for i in 0..n {
                    let mut s = x.a[c][i].conj();
                    for k in 0..i {
                        s = s - l.a[i][k] * a.a[k][c];
                    }
                    a.a[i][c] = s.scale(inv_diag[i]);
                }
            }
        }
        // Hermitian against rounding (the diagonal path filled the lower triangle only).
        for i in 0..n {
            a.a[i][i] = S::real(a.a[i][i].re());
            for j in 0..i {
                let v = if diagonal {
                    a.a[i][j]
                } else {
                    (a.a[i][j] + a.a[j][i].conj()).scale(0.5)
                };
                a.a[i][j] = v;
                a.a[j][i] = v.conj();
            }
        }
        // Householder reduction to tridiagonal form, A = Q T Q^*, with W = Q^T accumulated
        // (the QL rotations then combine rows of W, contiguous in memory).
        let mut w = Block::<S, C>::zeros(n);
        for i in 0..n {
            w.a[i][i] = S::real(1.0);
        }
        let mut v = [S::ZERO; C];
        let mut p = [S::ZERO; C];
        for k in 0..n.saturating_sub(2) {
            let r = n - k - 1;
            let tail: f64 = (k + 2..n).map(|i| a.a[i][k].abs2()).sum();
            if tail == 0.0 {
                continue;
            }
            let x0 = a.a[k + 1][k];
            let norm = (x0.abs2() + tail).sqrt();
            let a0 = x0.abs2().sqrt();
            let phase = if a0 > 0.0 {
                x0.scale(1.0 / a0)
            } else {
                S::real(1.0)
            };
            let alpha = phase.scale(-norm);
            v[0] = phase.scale(a0 + norm);
            for i in 1..r {
                v[i] = a.a[k + 1 + i][k];
            }
            let vv = 2.0 * norm * (norm + a0);
            let beta = 2.0 / vv;
            // p = beta B v over the trailing block B = A[k+1.., k+1..].
            for i in 0..r {
                let mut s = S::ZERO;
                for j in 0..r {
                    s = s + a.a[k + 1 + i][k + 1 + j] * v[j];
                }
                p[i] = s.scale(beta);
            }
            let mut vp = 0.0;
            for i in 0..r {
                vp += (v[i].conj() * p[i]).re();
            }
            let kk = 0.5 * beta * vp;
            for i in 0..r {
                p[i] = p[i] - v[i].scale(kk);
            }
            for i in 0..r {
                for j in 0..r {
                    let e = &mut a.a[k + 1 + i][k + 1 + j];
                    *e = *e - v[i] * p[j].conj() - p[i] * v[j].conj();
                }
            }
            a.a[k + 1][k] = alpha;
            a.a[k][k + 1] = alpha.conj();
            for i in k + 2..n {
                a.a[i][k] = S::ZERO;
                a.a[k][i] = S::ZERO;
            }
            // Q <- Q (I - beta v v^*), i.e. W <- (I - beta conj(v) v^T) W on rows k+1..n.
            for col in 0..n {
                let mut s = S::ZERO;
                for j in 0..r {
                    s = s + v[j] * w.a[k + 1 + j][col];
                }
                let s = s.scale(beta);
                for i in 0..r {
                    let e = &mut w.a[k + 1 + i][col];
                    *e = *e - v[i].conj() * s;
                }
            }
        }
        // Real tridiagonal: T' = D^* T D with a diagonal of phases, Z = Q D (Z^T = D W).
        let mut d = [0.0; C];
        let mut e = [0.0; C];
        let mut ph = S::real(1.0);
        for j in 0..n {
            d[j] = a.a[j][j].re();
            if j > 0 {
                let sub = a.a[j][j - 1];
                let mag = sub.abs2().sqrt();
                e[j - 1] = mag;
                if mag > 0.0 {
                    ph = (sub * ph).scale(1.0 / mag);
                }
                if ph != S::real(1.0) {
                    for col in 0..n {
                        w.a[j][col] = w.a[j][col] * ph;
                    }
                }
            }
        }
        let mut zt = w;
        // QL deflates from the top: when the top is the large end, run it on the reversed
        // tridiagonal (that is QR on this one; LAPACK's dsteqr makes the same choice).
        if n > 1 && d[n - 1].abs() < d[0].abs() {
            d[..n].reverse();
            e[..n - 1].reverse();
            for i in 0..n / 2 {
                zt.a.swap(i, n - 1 - i);
            }
        }
        Ok(Reduced {
            ql: Ql::new(n, d, e),
            zt,
            l,
            inv_diag,
            diagonal,
        })
    }

    /// The QL iteration of this problem alone.
    pub fn ql_alone(&mut self) -> Result<(), SmallEigenError> {
        let mut st = START;
        while self.step(&mut st)? {}
        Ok(())
    }

    /// One step of the QL iteration, its rotation applied to the rows of `zt`; false when
    /// done.
    #[inline(always)]
    fn step(&mut self, st: &mut Sweep) -> Result<bool, SmallEigenError> {
        match self.ql.step(st)? {
            Step::Done => Ok(false),
            Step::Restart => Ok(true),
            Step::Rotation { i, c, s } => {
                let n = self.ql.n;
                let (lo, hi) = self.zt.a.split_at_mut(i + 1);
                let (zi, zn) = (&mut lo[i][..n], &mut hi[0][..n]);
                for (a, b) in zi.iter_mut().zip(zn.iter_mut()) {
                    let (x, f) = (*a, *b);
                    *b = x.scale(s) + f.scale(c);
                    *a = x.scale(c) - f.scale(s);
                }
                Ok(true)
            }
        }
    }

    /// Maps back, `y = L^-* z`: row c of `zt` becomes the M-orthonormal eigenvector of
    /// `ql.d[c]`.
    pub fn finish(&mut self) {
        let n = self.ql.n;
        let zt = &mut self.zt;
        let (l, inv_diag) = (&self.l, &self.inv_diag);
        if self.diagonal {
            for c in 0..n {
                for i in 0..n {
                    zt.a[c][i] = zt.a[c][i].scale(inv_diag[i]);
                }
            }
        } else {
            for c in 0..n {
                for i in (0..n).rev() {
                    let mut s = zt.a[c][i];
                    for j in i + 1..n {
                        s = s - l.a[j][i].conj() * zt.a[c][j];
                    }
                    zt.a[c][i] = s.scale(inv_diag[i]);
                }
            }
        }
    }
}

/// `sqrt(a^2 + b^2)`: libm's `hypot` costs about as much as the rest of a QL sweep at
/// these sizes; its overflow protection is kept for the rare out-of-range case.
#[inline(always)]
fn hyp(a: f64, b: f64) -> f64 {
    let s = a * a + b * b;
    if s.is_finite() && s >= f64::MIN_POSITIVE {
        s.sqrt()
    } else {
        a.hypot(b)
    }
}

fn sign(a: f64, b: f64) -> f64 {
    if b >= 0.0 {
        a.abs()
    } else {
        -a.abs()
    }
}

/// Largest number of QL sweeps per eigenvalue before giving up.
const MAX_SWEEPS: usize = 60;

/// The implicit QL iteration with Wilkinson shifts on a symmetric tridiagonal `(d, e)`
/// (`e[i]` couples `i` and `i + 1`; EISPACK `tql2`, Numerical Recipes `tqli`), written as a
/// state machine that advances one plane rotation per step, so that [`ql_pair`] can run
/// two independent problems side by side: each rotation waits on the square root and
/// division of the one before, and interleaving two blocks of a split overlaps those waits
/// (the eigenvector updates fill the rest of the wait).
pub struct Ql<const C: usize> {
    /// Order.
    pub n: usize,
    /// Diagonal; the eigenvalues when done.
    pub d: [f64; C],
    /// Off-diagonal.
    pub e: [f64; C],
}

/// What one QL step did.
enum Step {
    /// Every eigenvalue is isolated.
    Done,
    /// An off-diagonal entry vanished inside a sweep: the sweep starts again.
    Restart,
    /// Rows i and i + 1 of the transposed eigenvector matrix turn by
    /// `(z_i, z_i+1) <- (c z_i - s z_i+1, s z_i + c z_i+1)`.
    Rotation { i: usize, c: f64, s: f64 },
}

/// Where a QL iteration stands (kept in registers while it runs).
#[derive(Clone, Copy)]
struct Sweep {
    /// The eigenvalue being isolated.
    l: usize,
    /// The sweep's lower end.
    m: usize,
    /// Sweeps spent on `l`.
    sweeps: usize,
    /// Next rotation of the sweep acts on rows `i - 1, i`; `i == l` when no sweep runs.
    i: usize,
    s: f64,
    c: f64,
    p: f64,
    g: f64,
}

impl<const C: usize> Ql<C> {
    fn new(n: usize, d: [f64; C], mut e: [f64; C]) -> Ql<C> {
        if n > 0 {
            e[n - 1] = 0.0;
        }
        Ql { n, d, e }
    }

    /// Advances by one rotation (after starting a sweep when none runs).
    #[inline(always)]
    fn step(&mut self, st: &mut Sweep) -> Result<Step, SmallEigenError> {
        let n = self.n;
        let (d, e) = (&mut self.d, &mut self.e);
        if st.i == st.l {
            // Start a sweep: find the unreduced block l..=m.
            loop {
                let l = st.l;
                if l >= n {
                    return Ok(Step::Done);
                }
                let mut m = l;
                while m + 1 < n {
                    let dd = d[m].abs() + d[m + 1].abs();
                    if e[m].abs() <= f64::EPSILON * dd {
                        break;
                    }
                    m += 1;
                }
                if m == l {
                    st.l += 1;
                    st.i = st.l;
                    st.sweeps = 0;
                    continue;
                }
                st.sweeps += 1;
                if st.sweeps > MAX_SWEEPS {
                    return Err(SmallEigenError::NoConvergence);
                }
                let g = (d[l + 1] - d[l]) / (2.0 * e[l]);
                let r = hyp(g, 1.0);
                st.g = d[m] - d[l] + e[l] / (g + sign(r, g));
                (st.s, st.c, st.p) = (1.0, 1.0, 0.0);
                st.m = m;
                st.i = m;
                break;
            }
        }
        let (l, m) = (st.l, st.m);
        st.i -= 1;
        let i = st.i;
        let f = st.s * e[i];
        let b = st.c * e[i];
        let r = hyp(f, st.g);
        e[i + 1] = r;
        if r == 0.0 {
            // Deflation inside the sweep: restart from l.
            d[i + 1] -= st.p;
            e[m] = 0.0;
            st.i = l;
            return Ok(Step::Restart);
        }
        // Two divisions side by side: one step shorter than 1/r and two products.
        let (s, c) = (f / r, st.g / r);
        let g = d[i + 1] - st.p;
        let r = (d[i] - g) * s + 2.0 * c * b;
        let p = s * r;
        d[i + 1] = g + p;
        st.g = c * r - b;
        (st.s, st.c, st.p) = (s, c, p);
        if i == l {
            d[l] -= p;
            e[l] = st.g;
            e[m] = 0.0;
        }
        Ok(Step::Rotation { i, c, s })
    }
}

const START: Sweep = Sweep {
    l: 0,
    m: 0,
    sweeps: 0,
    i: 0,
    s: 1.0,
    c: 1.0,
    p: 0.0,
    g: 0.0,
};

/// The QL iterations of two independent problems side by side, one rotation of each in
/// turn, until both are done.
pub fn ql_pair<A: Field, B: Field, const C: usize>(
    a: &mut Reduced<A, C>,
    b: &mut Reduced<B, C>,
) -> Result<(), SmallEigenError> {
    let (mut sa, mut sb) = (START, START);
    let (mut live_a, mut live_b) = (true, true);
    while live_a && live_b {
        live_a = a.step(&mut sa)?;
        live_b = b.step(&mut sb)?;
    }
    while live_a && a.step(&mut sa)? {}
    while live_b && b.step(&mut sb)? {}
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    fn rng(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    }

    /// Residual, M-orthonormality and eigenvalues against faer (through the real
    /// 2n x 2n form of a complex problem).
    fn check<S: Field>(h: &Block<S, MAX>, m: &Block<S, MAX>, to_c: impl Fn(S) -> C64) {
        let n = h.n;
        let mut values = [0.0; MAX];
        let y = hermitian_definite(h, m, &mut values).expect("solves");
        let hc = |i: usize, j: usize| to_c(h.get(i, j));
        let mc = |i: usize, j: usize| to_c(m.get(i, j));
        let scale = (0..n).map(|i| hc(i, i).norm()).fold(0.0, f64::max)
            + values[..n].iter().map(|v| v.abs()).fold(0.0, f64::max);
        for c in 0..n {
            for i in 0..n {
                let (mut hy, mut my) = (C64::new(0.0, 0.0), C64::new(0.0, 0.0));
                for j in 0..n {
                    hy += hc(i, j) * to_c(y.get(c, j));
                    my += mc(i, j) * to_c(y.get(c, j));
                }
                assert!((hy - my * values[c]).norm() < 1e-12 * scale, "residual");
            }
            for c2 in 0..n {
                let mut g = C64::new(0.0, 0.0);
                for i in 0..n {
                    for j in 0..n {
                        g += to_c(y.get(c2, i)).conj() * mc(i, j) * to_c(y.get(c, j));
                    }
                }
                let want = if c == c2 { 1.0 } else { 0.0 };
                assert!((g - want).norm() < 1e-12, "Y^* M Y at {c2},{c}: {g}");
            }
        }
        // Eigenvalues against faer on the real form [[A, -B], [B, A]] (each doubled).
        let real = |f: &dyn Fn(usize, usize) -> C64| {
            Mat::from_fn(2 * n, 2 * n, |i, j| {
                let z = f(i % n, j % n);
                match (i < n, j < n) {
                    (true, true) | (false, false) => z.re,
                    (true, false) => -z.im,
                    (false, true) => z.im,
                }
            })
        };
        let dense = crate::modal::generalized_eigh(real(&hc).as_ref(), real(&mc).as_ref()).unwrap();
        let mut ours: Vec<f64> = values[..n].to_vec();
        ours.sort_by(f64::total_cmp);
        for (k, v) in ours.iter().enumerate() {
            for w in [dense.values[2 * k], dense.values[2 * k + 1]] {
                assert!((v - w).abs() < 1e-12 * scale, "{v} vs {w}");
            }
        }
    }

    #[test]
    fn random_real_and_complex_blocks() {
        let mut seed = 7u64;
        for n in [9usize, 8, 6, 5, 3, 2, 1] {
            for _ in 0..4 {
                // Real: H symmetric, M = B B^T + n I.
                let mut h = Block::<f64, MAX>::zeros(n);
                let mut m = Block::<f64, MAX>::zeros(n);
                let b: Vec<f64> = (0..n * n).map(|_| rng(&mut seed)).collect();
                for i in 0..n {
                    for j in 0..=i {
                        let v = rng(&mut seed);
                        h.set(i, j, v);
                        h.set(j, i, v);
                        let mv: f64 = (0..n).map(|k| b[i * n + k] * b[j * n + k]).sum::<f64>()
                            + if i == j { n as f64 } else { 0.0 };
                        m.set(i, j, mv);
                        m.set(j, i, mv);
                    }
                }
                check(&h, &m, |x| C64::new(x, 0.0));
                // Complex Hermitian.
                let mut hc = Block::<C64, MAX>::zeros(n);
                let mut mc = Block::<C64, MAX>::zeros(n);
                let bc: Vec<C64> = (0..n * n)
                    .map(|_| C64::new(rng(&mut seed), rng(&mut seed)))
                    .collect();
                for i in 0..n {
                    for j in 0..=i {
                        let v = if i == j {
                            C64::new(rng(&mut seed), 0.0)
                        } else {
                            C64::new(rng(&mut seed), rng(&mut seed))
                        };
                        hc.set(i, j, v);
                        hc.set(j, i, v.conj());
                        let mut mv: C64 =
                            (0..n).map(|k| bc[i * n + k] * bc[j * n + k].conj()).sum();
                        if i == j {
                            mv = C64::new(mv.re + n as f64, 0.0);
                        }
                        mc.set(i, j, mv);
                        mc.set(j, i, mv.conj());
                    }
                }
                check(&hc, &mc, |x| x);
            }
        }
    }

    #[test]
    fn paired_problems_give_what_each_gives_alone() {
        // Each problem's arithmetic is the same in the pair and alone, so the results are
        // identical to the bit; the pair only interleaves the two.
        let mut seed = 11u64;
        let mut spd = |n: usize| {
            let mut h = Block::<f64, 6>::zeros(n);
            let mut m = Block::<f64, 6>::zeros(n);
            for i in 0..n {
                m.set(i, i, 1.0 + rng(&mut seed).abs());
                for j in 0..=i {
                    h.set(i, j, rng(&mut seed));
                }
            }
            (h, m)
        };
        let (h1, m1) = spd(6);
        let (h2, m2) = spd(4);
        let mut hc = Block::<C64, 6>::zeros(5);
        let mut mc = Block::<C64, 6>::zeros(5);
        for i in 0..5 {
            mc.set(i, i, C64::new(2.0 + i as f64, 0.0));
            hc.set(i, i, C64::new(h1.get(i, i), 0.0));
            for j in 0..i {
                hc.set(i, j, C64::new(h1.get(i, j), h2.get(i.min(3), j)));
            }
        }
        let alone = |h: &Block<f64, 6>, m: &Block<f64, 6>| {
            let mut r = Reduced::new(h, m).unwrap();
            r.ql_alone().unwrap();
            r.finish();
            (r.ql.d, r.zt.a)
        };
        let mut a = Reduced::new(&h1, &m1).unwrap();
        let mut b = Reduced::new(&h2, &m2).unwrap();
        ql_pair(&mut a, &mut b).unwrap();
        a.finish();
        b.finish();
        assert_eq!((a.ql.d, a.zt.a), alone(&h1, &m1));
        assert_eq!((b.ql.d, b.zt.a), alone(&h2, &m2));
        // A real and a complex problem side by side.
        let mut a = Reduced::new(&h1, &m1).unwrap();
        let mut c = Reduced::new(&hc, &mc).unwrap();
        ql_pair(&mut a, &mut c).unwrap();
        a.finish();
        c.finish();
        let mut c_alone = Reduced::new(&hc, &mc).unwrap();
        c_alone.ql_alone().unwrap();
        c_alone.finish();
        assert_eq!((a.ql.d, a.zt.a), alone(&h1, &m1));
        assert_eq!(c.ql.d, c_alone.ql.d);
        assert_eq!(c.zt.a, c_alone.zt.a);
    }

    #[test]
    fn repeated_and_zero_eigenvalues() {
        // H = diag(0, 2, 2, 2, 5) rotated by a fixed orthogonal matrix; M = I.
        let n = 5;
        let mut q = Mat::<f64>::identity(n, n);
        let mut seed = 3u64;
        // A product of a few Givens rotations.
        for _ in 0..12 {
            let (i, j) = (
                (rng(&mut seed) + 0.5) * n as f64,
                (rng(&mut seed) + 0.5) * n as f64,
            );
            let (i, j) = (i as usize % n, j as usize % n);
            if i == j {
                continue;
            }
            let t = rng(&mut seed) * 6.0;
            let (c, s) = (t.cos(), t.sin());
            for r in 0..n {
                let (a, b) = (q[(r, i)], q[(r, j)]);
                q[(r, i)] = c * a - s * b;
                q[(r, j)] = s * a + c * b;
            }
        }
        let diag = [0.0, 2.0, 2.0, 2.0, 5.0];
        let mut h = Block::<f64, MAX>::zeros(n);
        let mut m = Block::<f64, MAX>::zeros(n);
        for i in 0..n {
            m.set(i, i, 1.0);
            for j in 0..n {
                h.set(i, j, (0..n).map(|k| q[(i, k)] * diag[k] * q[(j, k)]).sum());
            }
        }
        check(&h, &m, |x| C64::new(x, 0.0));
        let mut values = [0.0; MAX];
        hermitian_definite(&h, &m, &mut values).unwrap();
        let mut v = values[..n].to_vec();
        v.sort_by(f64::total_cmp);
        for (a, b) in v.iter().zip(diag) {
            assert!((a - b).abs() < 1e-14 * 5.0, "{a} vs {b}");
        }
    }

    #[test]
    fn indefinite_mass_is_refused() {
        let mut h = Block::<f64, MAX>::zeros(2);
        let mut m = Block::<f64, MAX>::zeros(2);
        h.set(0, 0, 1.0);
        h.set(1, 1, 1.0);
        m.set(0, 0, 1.0);
        m.set(1, 1, -1.0);
        let mut values = [0.0; MAX];
        assert_eq!(
            hermitian_definite(&h, &m, &mut values).err(),
            Some(SmallEigenError::NotPositiveDefinite)
        );
    }
}
