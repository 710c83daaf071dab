//! The generalized eigen solve split by the cyclic symmetry of equally spaced identical
//! planets.
//!
//! Let `R` be the map that moves planet i's coordinates to planet i + 1 (mod N), leaves
//! the central members' rotations alone and turns their translations `(x, y)` by
//! `beta = 2 pi / N`. With equally spaced identical planets `R` is a symmetry of the
//! gearbox: `R^T K R = K` and `R^T M R = M`. `R` is orthogonal, so K and M leave each of its
//! eigenspaces invariant, and in a basis of those eigenspaces (planet harmonics) they are
//! block diagonal. The classes of the planet harmonics `k = 0 .. N-1`:
//!
//! - `k = 0` (real): the central rotations and, per planet coordinate ("slot"), all
//!   planets moving alike; the rotational modes (and, in the paper models, the rigid one).
//! - `1 <= k < N/2` (complex, paired with `N - k`): per slot the planets moving as
//!   `e^{i k theta_i}`, `theta_i = 2 pi i / N`, and for `k = 1` the central translations
//!   `(e_x + i e_y) / sqrt 2`. A complex eigenvector `x` of the Hermitian block gives the
//!   two real M-orthonormal eigenvectors `sqrt 2 Re x`, `sqrt 2 Im x` (the cos/sin
//!   partners: each pair's frequency is solved once). The `k = 1` class holds the
//!   translational modes; when the block turns out real (no central translations, as in
//!   the paper models), a real solve is used.
//! - `k = N/2` for even N (real): the planets alternating.
//!
//! Applicability is detected from the model's coordinate layout (the crate's DOF order:
//! the central coordinates first, with translations as `x`, `y` pairs, then each planet's
//! coordinates together, the same kinds in the same order for every planet; any other
//! layout goes to the dense solver) and then verified numerically on the given matrices:
//! K and M symmetric, and `K R = R K`, `M R = R M`, to rounding, entry by entry relative
//! to `sqrt(|A_aa A_bb|)`. Commutation with `R` is exactly the statement that the
//! off-block entries of the transformed K and M vanish, and it costs `O(n^2)` instead of
//! the `O(n^3)` of the full transform. Unequally spaced planets in the
//! planar model, different planets, a mesh phasing or damage that breaks the symmetry of
//! the mean stiffness: the check fails and the caller uses the dense solver. (The paper
//! and torsional models' K and M do not depend on the planet angles, so the split is
//! exact for them at any spacing.)
//!
//! The result has the same meaning as [`super::generalized_eigh`]'s: every eigenvalue,
//! ascending, with M-orthonormal eigenvectors in the model's coordinates.
//!
//! Speed (the solve is called for every modal analysis and inside sweeps): nothing of the
//! layout goes on the heap, the blocks are built straight from the columns of K and M
//! (diagonal mass blocks directly), their capacity is a type parameter (6 for the usual
//! models), and the QL iterations of the two largest blocks run side by side
//! ([`super::small::ql_pair`]), which overlaps the latency of their square roots and
//! divisions. `benches/modal.rs` measures it against `scipy.linalg.eigh`.

use faer::{Mat, MatRef};
use num_complex::Complex64 as C64;

use super::eigen::GeneralizedEigen;
use super::small::{self, Block, Field, MAX};
use crate::model::{Component, Model};

/// Relative tolerance of the symmetry check (rounding of the assembled entries is a few
/// units of 1e-16 of the entries' scale).
const SYMMETRY_TOLERANCE: f64 = 1e-12;
/// A complex block whose imaginary parts are below this fraction of its scale is real.
const REAL_TOLERANCE: f64 = 1e-13;

/// The cyclic layout of a model's coordinates (not yet checked against any matrices).
#[derive(Debug, Clone)]
pub struct CyclicSymmetry {
    planets: usize,
    dof: usize,
    /// Central coordinates that `R` leaves alone (`rotations[..n_rotations]`).
    rotations: [usize; MAX_CENTRAL],
    n_rotations: usize,
    /// Central `(x, y)` pairs that `R` turns by `beta` (`translations[..n_translations]`).
    translations: [(usize, usize); MAX_CENTRAL / 2],
    n_translations: usize,
    /// `R e_c` per central coordinate c (the planets' images follow from the layout).
    central_images: [Image; MAX_CENTRAL],
    /// `(cos, sin)` of `2 pi m / N` for m = 0..N.
    trig: Vec<(f64, f64)>,
    /// The harmonic classes.
    classes: Vec<Class>,
    /// Number of central coordinates (they come first).
    central: usize,
    /// Coordinates per planet: planet i's j-th coordinate (slot j) is `central + i p + j`.
    per_planet: usize,
}

/// Most central coordinates the split takes (the planar model has 9).
const MAX_CENTRAL: usize = 16;

/// The image of a unit vector under `R`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Image {
    /// `R e_c = e_i`: planet coordinates (next planet) and central rotations (itself).
    Perm(usize),
    /// A central translation `(x, y)` turned by `beta`: `e_x -> cos e_x + sin e_y`
    /// (`false`), `e_y -> -sin e_x + cos e_y` (`true`).
    Turn(usize, usize, bool),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum ClassKind {
    /// `k = 0` or `k = N/2`: real basis, one real eigenvector per block eigenvector.
    Real,
    /// `1 <= k < N/2`: complex basis, two real eigenvectors per block eigenvector.
    Complex,
}

#[derive(Debug, Clone)]
struct Class {
    kind: ClassKind,
    /// Harmonic number.
    k: usize,
    /// Central rotations in the basis (k = 0).
    rotations: bool,
    /// Central translations in the basis (k = 1, or N = 2).
    translations: bool,
    /// Order of the block.
    size: usize,
}

impl CyclicSymmetry {
    /// The layout of `model`, if it has two or more planets with identical coordinate
    /// lists and the blocks fit the small solver; `None` otherwise.
    pub fn of(model: &Model) -> Option<CyclicSymmetry> {
        let n = model.planets;
        let dof = model.dof();
        if !(2..=64).contains(&n) {
            return None;
        }
        let coords = &model.coordinates;
        // The crate's layout: the central coordinates first, then each planet's
        // coordinates together, planet by planet, the same kinds in the same order.
        let p = coords
            .iter()
            .filter(|c| c.body == Component::Planet(0))
            .count();
        let central = dof.checked_sub(p * n)?;
        if p == 0 || central > MAX_CENTRAL || dof > 8 * MAX {
            return None;
        }
        // (Nested loops: an integer division per coordinate costs more than the check.)
        for (i, planet) in coords[central..].chunks(p).enumerate() {
            for (c, first) in planet.iter().zip(&coords[central..central + p]) {
                if c.body != Component::Planet(i)
                    || c.kind != first.kind
                    || c.rotation != first.rotation
                {
                    return None;
                }
            }
        }
        let mut rotations = [0; MAX_CENTRAL];
        let mut translations = [(0, 0); MAX_CENTRAL / 2];
        let mut central_images = [Image::Perm(0); MAX_CENTRAL];
        let (mut r, mut t) = (0, 0);
        let mut pending_x: Option<(usize, Component)> = None;
        for (q, c) in coords[..central].iter().enumerate() {
            match c.body {
                Component::Planet(_) => return None,
                _ if c.rotation => {
                    if pending_x.is_some() {
                        return None;
                    }
                    rotations[r] = q;
                    central_images[q] = Image::Perm(q);
                    r += 1;
                }
                body => match pending_x.take() {
                    None if c.name.starts_with('x') => pending_x = Some((q, body)),
                    Some((x, xb)) if xb == body && c.name.starts_with('y') => {
                        translations[t] = (x, q);
                        central_images[x] = Image::Turn(x, q, false);
                        central_images[q] = Image::Turn(x, q, true);
                        t += 1;
                    }
                    _ => return None,
                },
            }
        }
        if pending_x.is_some() {
            return None;
        }
        // cos and sin of 2 pi m / N, the upper half mirrored from the lower (exactly
        // symmetric, and half the calls).
        let mut trig = vec![(1.0, 0.0); n];
        for m in 1..=n / 2 {
            let (sm, cm) = (std::f64::consts::TAU * m as f64 / n as f64).sin_cos();
            trig[m] = (cm, sm);
            trig[n - m] = (cm, -sm);
        }
        let mut classes = Vec::with_capacity(n / 2 + 2);
        classes.push(Class {
            kind: ClassKind::Real,
            k: 0,
            rotations: true,
            translations: false,
            size: r + p,
        });
        for k in 1..n.div_ceil(2) {
            classes.push(Class {
                kind: ClassKind::Complex,
                k,
                rotations: false,
                translations: k == 1,
                size: p + if k == 1 { t } else { 0 },
            });
        }
        if n.is_multiple_of(2) {
            classes.push(Class {
                kind: ClassKind::Real,
                k: n / 2,
                rotations: false,
                translations: n == 2,
                size: p + if n == 2 { 2 * t } else { 0 },
            });
        }
        let total: usize = classes
            .iter()
            .map(|c| match c.kind {
                ClassKind::Real => c.size,
                ClassKind::Complex => 2 * c.size,
            })
            .sum();
        if total != dof || classes.iter().any(|c| c.size > MAX) {
            return None;
        }
        classes.retain(|c| c.size > 0);
        Some(CyclicSymmetry {
            central,
            per_planet: p,
            planets: n,
            dof,
            rotations,
            n_rotations: r,
            translations,
            n_translations: t,
            central_images,
            trig,
            classes,
        })
    }

    /// The central rotations.
    fn rotations(&self) -> &[usize] {
        &self.rotations[..self.n_rotations]
    }

    /// The central translation pairs.
    fn translations(&self) -> &[(usize, usize)] {
        &self.translations[..self.n_translations]
    }

    /// `R e_c`.
    fn image(&self, c: usize) -> Image {
        match c.checked_sub(self.central) {
            None => self.central_images[c],
            // The same slot of the next planet (the last planet's goes to planet 0).
            Some(q) => {
                let (next, span) = (q + self.per_planet, self.dof - self.central);
                Image::Perm(self.central + if next >= span { next - span } else { next })
            }
        }
    }

    /// `e^{i k theta_i}` as `(cos, sin)` for the planets i = 0..N (the index k i mod N is
    /// stepped: no integer division).
    fn harmonics(&self, k: usize) -> impl Iterator<Item = (f64, f64)> + '_ {
        let n = self.planets;
        (0..n).scan(0, move |m, _| {
            let h = self.trig[*m];
            *m += k;
            if *m >= n {
                *m -= n;
            }
            Some(h)
        })
    }

    /// Planet i's coordinate in slot j.
    fn slot(&self, j: usize, i: usize) -> usize {
        self.central + i * self.per_planet + j
    }

    /// Number of planets.
    pub fn planets(&self) -> usize {
        self.planets
    }

    /// The order and kind of every block: `(harmonic k, order, complex)`; a complex block
    /// stands for two real eigenvectors per eigenvalue.
    pub fn blocks(&self) -> Vec<(usize, usize, bool)> {
        self.classes
            .iter()
            .map(|c| (c.k, c.size, c.kind == ClassKind::Complex))
            .collect()
    }

    /// Whether `a` commutes with `R` to rounding (the off-block entries of the transformed
    /// matrix vanish): `(R^T A R)[a][b] = A[a][b]` for every entry, within
    /// [`SYMMETRY_TOLERANCE`] of `sqrt(|A_aa A_bb|)`, and A symmetric. False for
    /// non-finite entries.
    pub fn commutes(&self, a: MatRef<'_, f64>) -> bool {
        let mut buf = Vec::new();
        let mut cols = Cols([&[]; 8 * MAX]);
        self.columns(a, &mut buf, &mut cols) && self.commutes_dense(&cols) != Commutes::No
    }

    /// The columns of `a` as slices into `cols`: straight from `a` when it is
    /// column-major, else through a copy in `buf`; false if its size is not the model's.
    fn columns<'a>(&self, a: MatRef<'a, f64>, buf: &'a mut Vec<f64>, cols: &mut Cols<'a>) -> bool {
        let n = self.dof;
        if a.nrows() != n || a.ncols() != n || n > 8 * MAX {
            return false;
        }
        for (j, c) in cols.0[..n].iter_mut().enumerate() {
            match a.col(j).try_as_col_major() {
                Some(v) => *c = v.as_slice(),
                None => {
                    // Not column-major (a transposed view, say): through a copy.
                    buf.clear();
                    buf.extend((0..n).flat_map(|j| (0..n).map(move |i| a[(i, j)])));
                    for (c, chunk) in cols.0.iter_mut().zip(buf.chunks(n)) {
                        *c = chunk;
                    }
                    break;
                }
            }
        }
        true
    }

    /// [`CyclicSymmetry::commutes`] on the columns (either storage order: the test is
    /// the same for `A` and `A^T`), telling a diagonal `A` apart.
    fn commutes_dense(&self, a: &Cols<'_>) -> Commutes {
        let n = self.dof;
        let mut root = [0.0; 8 * MAX];
        if n > root.len() {
            return Commutes::No;
        }
        for (i, r) in root[..n].iter_mut().enumerate() {
            *r = a.0[i][i].abs().sqrt();
        }
        let col = |j: usize| a.0[j];
        // A diagonal matrix (the planar model's M): R^T A R = A when the diagonal entries
        // agree along every orbit of R (a turned pair needs equal x and y entries).
        // (Zero test by bits without the sign, so that it vectorizes; NaN is not zero.)
        let nonzero = |v: &[f64]| v.iter().fold(0u64, |acc, x| acc | (x.to_bits() << 1)) != 0;
        if (0..n).all(|j| {
            let c = col(j);
            !nonzero(&c[..j]) && !nonzero(&c[j + 1..])
        }) {
            let orbits_agree = (0..n).all(|c| {
                let other = match self.image(c) {
                    Image::Perm(p) => p,
                    Image::Turn(x, y, _) => {
                        if c == x {
                            y
                        } else {
                            x
                        }
                    }
                };
                (a.0[c][c] - a.0[other][other]).abs() <= SYMMETRY_TOLERANCE * root[c] * root[other]
            });
            return if orbits_agree {
                Commutes::Diagonal
            } else {
                Commutes::No
            };
        }
        // `<=` is false for NaN: non-finite entries fail. Branch-free inner loops: the
        // flags are combined with `&` and tested once per column.
        let mut ok = true;
        // Column by column, on and below the diagonal (A and R^T A R are then symmetric
        // too): column b of R^T A R is R^T v with v = A R e_b. R^T moves planet i + 1's
        // entries to planet i (planet 0's to the last), keeps the central rotations and
        // turns the central translations back. Each entry is also checked against its
        // mirror A[b][a] (symmetry).
        let (c1, s1) = self.trig[usize::from(self.planets > 1)];
        let (c0, p) = (self.central, self.per_planet);
        let mut turned = [0.0; 8 * MAX];
        for b in 0..n {
            let cb = col(b);
            let lim = SYMMETRY_TOLERANCE * root[b];
            let v: &[f64] = match self.image(b) {
                Image::Perm(pb) => col(pb),
                Image::Turn(x, y, turn_y) => {
                    let (wx, wy) = if turn_y { (-s1, c1) } else { (c1, s1) };
                    for ((t, &u), &w) in turned.iter_mut().zip(col(x)).zip(col(y)) {
                        *t = wx * u + wy * w;
                    }
                    &turned[..n]
                }
            };
            let mut entry = |a: usize, rotated: f64| {
                let (x, l) = (cb[a], lim * root[a]);
                ok &= ((rotated - x).abs() <= l) & ((col(a)[b] - x).abs() <= l);
            };
            // Planet rows a >= b: planets 0 .. N-2 from the next planet, the last from
            // planet 0.
            let start = b.max(c0);
            for a in start..n.saturating_sub(p).max(start) {
                entry(a, v[a + p]);
            }
            for a in start.max(n - p)..n {
                entry(a, v[a + p + c0 - n]);
            }
            for &r in self.rotations().iter().filter(|&&r| r >= b) {
                entry(r, v[r]);
            }
            for &(x, y) in self.translations() {
                // (R e_x)^T v = c v_x + s v_y; (R e_y)^T v = -s v_x + c v_y.
                if x >= b {
                    entry(x, c1 * v[x] + s1 * v[y]);
                }
                if y >= b {
                    entry(y, c1 * v[y] - s1 * v[x]);
                }
            }
            if !ok {
                return Commutes::No;
            }
        }
        Commutes::Yes
    }

    /// The basis vectors of a class, as `(coordinate, weight)` entries appended to
    /// `entries`, with the start of each vector appended to `starts` (the vector ends where
    /// the next one starts: the caller pushes a final end).
    fn basis(&self, cl: &Class, entries: &mut Vec<(usize, C64)>, starts: &mut Vec<usize>) {
        let nn = self.planets;
        if cl.rotations {
            for &r in self.rotations() {
                starts.push(entries.len());
                entries.push((r, C64::new(1.0, 0.0)));
            }
        }
        if cl.translations {
            let h = std::f64::consts::FRAC_1_SQRT_2;
            for &(x, y) in self.translations() {
                match cl.kind {
                    ClassKind::Complex => {
                        starts.push(entries.len());
                        entries.push((x, C64::new(h, 0.0)));
                        entries.push((y, C64::new(0.0, h)));
                    }
                    ClassKind::Real => {
                        starts.push(entries.len());
                        entries.push((x, C64::new(1.0, 0.0)));
                        starts.push(entries.len());
                        entries.push((y, C64::new(1.0, 0.0)));
                    }
                }
            }
        }
        let w = 1.0 / (nn as f64).sqrt();
        for j in 0..self.per_planet {
            starts.push(entries.len());
            for (i, (c, s)) in self.harmonics(cl.k).enumerate() {
                entries.push((self.slot(j, i), C64::new(w * c, w * s)));
            }
        }
    }

    /// The blocks `B^* K B` and `B^* M B` of a class (lower triangles and diagonals), K and
    /// M symmetric, in one pass over the basis; for a diagonal M its block is the diagonal
    /// `sum |w|^2 M_ii` (the basis vectors of a class have disjoint supports).
    #[allow(clippy::too_many_arguments)]
    fn blocks_of<S: Weight, const C: usize>(
        &self,
        cl: &Class,
        k: &Cols<'_>,
        m: &Cols<'_>,
        mass_diagonal: bool,
        entries: &[(usize, C64)],
        starts: &[usize],
        out_k: &mut Block<S, C>,
        out_m: &mut Block<S, C>,
    ) {
        let nn = self.planets;
        let first_slot = cl.size - self.per_planet;
        out_k.n = cl.size;
        out_m.n = cl.size;
        // e^{i k th_d} for d = 0..N, once.
        let mut phase = [(1.0, 0.0); 64];
        for (ph, h) in phase[..nn].iter_mut().zip(self.harmonics(cl.k)) {
            *ph = h;
        }
        let both = !mass_diagonal;
        for r in 0..cl.size {
            let er = &entries[starts[r]..starts[r + 1]];
            for c in 0..=r {
                let (vk, vm) = if c >= first_slot {
                    // Planet slot against planet slot: A commutes with R (checked), so one
                    // planet's row suffices:
                    // sum_{i,i'} e^{-ik th_i} A[i][i'] e^{ik th_i'} / N = sum_d A[0][d] e^{ik th_d}.
                    let (jr, jc) = (r - first_slot, c - first_slot);
                    let (rk, rm) = (k.0[self.slot(jr, 0)], m.0[self.slot(jr, 0)]);
                    let (mut ak, mut am) = (S::ZERO, S::ZERO);
                    for (i, &ph) in phase[..nn].iter().enumerate() {
                        let q = self.slot(jc, i);
                        ak = ak + S::harmonic(rk[q], ph);
                        if both {
                            am = am + S::harmonic(rm[q], ph);
                        }
                    }
                    (ak, am)
                } else {
                    let ec = &entries[starts[c]..starts[c + 1]];
                    let (mut ak, mut am) = (S::ZERO, S::ZERO);
                    for &(i, wi) in er {
                        let (rk, rm) = (k.0[i], m.0[i]);
                        let (mut ik, mut im) = (S::ZERO, S::ZERO);
                        for &(j, wj) in ec {
                            let w = S::weight(wj);
                            ik = ik + w.scale(rk[j]);
                            if both {
                                im = im + w.scale(rm[j]);
                            }
                        }
                        let wi = S::weight(wi).conj();
                        ak = ak + wi * ik;
                        am = am + wi * im;
                    }
                    (ak, am)
                };
                out_k.set(r, c, vk);
                out_m.set(r, c, vm);
            }
            if mass_diagonal {
                let d: f64 = er.iter().map(|&(i, w)| w.norm_sqr() * m.0[i][i]).sum();
                out_m.set(r, r, S::real(d));
            }
        }
    }

    /// Solves `K a = lambda M a` through the blocks. `None` when the matrices do not have
    /// the symmetry (to rounding) or a block fails (then use the dense solver, which also
    /// reports the errors).
    pub fn solve(&self, k: MatRef<'_, f64>, m: MatRef<'_, f64>) -> Option<GeneralizedEigen> {
        let n = self.dof;
        let (mut kbuf, mut mbuf) = (Vec::new(), Vec::new());
        let (mut kd, mut md) = (Cols([&[]; 8 * MAX]), Cols([&[]; 8 * MAX]));
        if !(self.columns(k, &mut kbuf, &mut kd) && self.columns(m, &mut mbuf, &mut md)) {
            return None;
        }
        if self.commutes_dense(&kd) == Commutes::No {
            return None;
        }
        let mass_diagonal = match self.commutes_dense(&md) {
            Commutes::No => return None,
            Commutes::Yes => false,
            Commutes::Diagonal => true,
        };
        // Every class's basis, once: class ci's vectors start at starts[first[ci]..].
        let mut entries = Vec::with_capacity(self.planets * n);
        let mut starts = Vec::with_capacity(n + 1);
        // Small fixed buffers on the stack (dof <= 8 MAX, at most 33 classes).
        let mut first = [0usize; 40];
        for (ci, cl) in self.classes.iter().enumerate() {
            first[ci] = starts.len();
            self.basis(cl, &mut entries, &mut starts);
        }
        starts.push(entries.len());
        let basis = Basis {
            entries: &entries,
            starts: &starts,
            first: &first,
        };
        // Blocks sized for the largest class (most models: order 6 or less).
        if self.classes.iter().all(|c| c.size <= SMALL) {
            self.solve_blocks::<SMALL>(&kd, &md, mass_diagonal, &basis)
        } else {
            self.solve_blocks::<MAX>(&kd, &md, mass_diagonal, &basis)
        }
    }

    /// The blocks of the split, their eigenproblems and the eigenvectors in the model's
    /// coordinates, with blocks of capacity `C`.
    fn solve_blocks<const C: usize>(
        &self,
        kd: &Cols<'_>,
        md: &Cols<'_>,
        mass_diagonal: bool,
        basis: &Basis<'_>,
    ) -> Option<GeneralizedEigen> {
        let n = self.dof;
        let entries = basis.entries;
        // Per class: the block reduced to a tridiagonal, real or complex.
        let mut reduced: Vec<Reduced<C>> = Vec::with_capacity(self.classes.len());
        let (mut rk, mut rm) = (Block::<f64, C>::zeros(C), Block::<f64, C>::zeros(C));
        let (mut hk, mut hm) = (Block::<C64, C>::zeros(C), Block::<C64, C>::zeros(C));
        for (ci, cl) in self.classes.iter().enumerate() {
            let st = basis.class(ci, cl);
            // (The blocks are reused: each class writes every entry it reads.)
            if cl.kind == ClassKind::Real {
                self.blocks_of(cl, kd, md, mass_diagonal, entries, st, &mut rk, &mut rm);
                reduced.push(Reduced::Real(small::Reduced::new(&rk, &rm).ok()?));
            } else {
                self.blocks_of(cl, kd, md, mass_diagonal, entries, st, &mut hk, &mut hm);
                if is_real(&hk) && is_real(&hm) {
                    // No central translations (the paper models): a real solve.
                    real_part(&hk, &mut rk);
                    real_part(&hm, &mut rm);
                    reduced.push(Reduced::Real(small::Reduced::new(&rk, &rm).ok()?));
                } else {
                    reduced.push(Reduced::Complex(small::Reduced::new(&hk, &hm).ok()?));
                }
            }
        }
        // The QL iterations: the larger blocks two at a time side by side (the two largest
        // together, and so on), the small ones (a few rotations) alone; then the
        // eigenvectors.
        let mut by_size = [0usize; 40];
        let count = reduced.len();
        for (i, slot) in by_size[..count].iter_mut().enumerate() {
            *slot = i;
        }
        by_size[..count].sort_by_key(|&i| std::cmp::Reverse(reduced[i].order()));
        let paired = by_size[..count]
            .iter()
            .filter(|&&i| reduced[i].order() >= PAIR_ORDER)
            .count()
            / 2
            * 2;
        for pair in by_size[..paired].chunks_exact(2) {
            let (i, j) = (pair[0].min(pair[1]), pair[0].max(pair[1]));
            let (lo, hi) = reduced.split_at_mut(j);
            let ok = match (&mut lo[i], &mut hi[0]) {
                (Reduced::Real(a), Reduced::Real(b)) => small::ql_pair(a, b),
                (Reduced::Real(a), Reduced::Complex(b)) => small::ql_pair(a, b),
                (Reduced::Complex(a), Reduced::Real(b)) => small::ql_pair(a, b),
                (Reduced::Complex(a), Reduced::Complex(b)) => small::ql_pair(a, b),
            };
            ok.ok()?;
        }
        for &i in &by_size[paired..count] {
            match &mut reduced[i] {
                Reduced::Real(r) => r.ql_alone(),
                Reduced::Complex(r) => r.ql_alone(),
            }
            .ok()?;
        }
        for r in reduced.iter_mut() {
            match r {
                Reduced::Real(r) => r.finish(),
                Reduced::Complex(r) => r.finish(),
            }
        }
        // Eigenvalues in ascending order: (value, class, block row).
        let mut order_buf = [(0.0, 0usize, 0usize); 8 * MAX];
        let mut len = 0;
        for (ci, cl) in self.classes.iter().enumerate() {
            let d = match &reduced[ci] {
                Reduced::Real(r) => &r.ql.d,
                Reduced::Complex(r) => &r.ql.d,
            };
            for (row, &lambda) in d[..cl.size].iter().enumerate() {
                order_buf[len] = (lambda, ci, row);
                len += 1;
            }
        }
        let order = &mut order_buf[..len];
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        // Back to the model's coordinates: every coordinate is in exactly one basis vector
        // of a class (and the other entries of the column are zero).
        let mut values = Vec::with_capacity(n);
        let mut vectors = Mat::<f64>::zeros(n, n);
        let mut out = 0;
        for &(lambda, ci, row) in order.iter() {
            let cl = &self.classes[ci];
            let st = basis.class(ci, cl);
            let vector = |b: usize| &entries[st[b]..st[b + 1]];
            // Real class: x; complex class: sqrt 2 Re x and sqrt 2 Im x; x = sum_b y_b
            // (basis vector b), and every coordinate is in one basis vector of the class.
            let s2 = std::f64::consts::SQRT_2;
            match (cl.kind, &reduced[ci]) {
                (ClassKind::Real, Reduced::Real(r)) => {
                    let col = column(&mut vectors, out);
                    for b in 0..cl.size {
                        let y = r.zt.get(row, b);
                        for &(i, w) in vector(b) {
                            col[i] = w.re * y;
                        }
                    }
                }
                (ClassKind::Complex, r) => {
                    for (part, im) in [(0, false), (1, true)] {
                        let col = column(&mut vectors, out + part);
                        for b in 0..cl.size {
                            let y = r.entry(row, b).scale(s2);
                            for &(i, w) in vector(b) {
                                let v = w * y;
                                col[i] = if im { v.im } else { v.re };
                            }
                        }
                    }
                }
                // Real classes are solved in real arithmetic: not reached.
                (ClassKind::Real, Reduced::Complex(_)) => return None,
            }
            let parts = match cl.kind {
                ClassKind::Real => 1,
                ClassKind::Complex => 2,
            };
            for _ in 0..parts {
                values.push(lambda);
            }
            out += parts;
        }
        debug_assert_eq!(out, n);
        Some(GeneralizedEigen { values, vectors })
    }
}

/// The basis vectors of every class: class ci's vectors start at
/// `starts[first[ci]..]`, each vector's `(coordinate, weight)` entries run from its start
/// to the next.
struct Basis<'a> {
    entries: &'a [(usize, C64)],
    starts: &'a [usize],
    first: &'a [usize],
}

impl Basis<'_> {
    /// The starts of class `ci`'s vectors, and the end of its last.
    fn class(&self, ci: usize, cl: &Class) -> &[usize] {
        &self.starts[self.first[ci]..self.first[ci] + cl.size + 1]
    }
}

/// The capacity of the blocks of the usual models (planar: 6, paper: 5, torsional: 4).
const SMALL: usize = 6;

/// The columns of a matrix of at most `8 MAX` rows (only the first `dof` are set); by
/// symmetry column `i` is also row `i`.
struct Cols<'a>([&'a [f64]; 8 * MAX]);

/// What [`CyclicSymmetry::commutes_dense`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Commutes {
    /// Not symmetric, or not commuting with `R`, or not finite.
    No,
    /// Symmetric and commuting with `R`.
    Yes,
    /// Diagonal, and commuting with `R`.
    Diagonal,
}

/// A block reduced for the QL iteration (a few per solve, kept inline: boxing them would
/// cost an allocation each).
#[allow(clippy::large_enum_variant)]
enum Reduced<const C: usize> {
    Real(small::Reduced<f64, C>),
    Complex(small::Reduced<C64, C>),
}

/// Blocks of at least this order have their QL iterations paired.
const PAIR_ORDER: usize = 4;

impl<const C: usize> Reduced<C> {
    /// Entry `b` of the block eigenvector in row `row` (after `finish`).
    #[inline(always)]
    fn entry(&self, row: usize, b: usize) -> C64 {
        match self {
            Reduced::Real(r) => C64::new(r.zt.get(row, b), 0.0),
            Reduced::Complex(r) => r.zt.get(row, b),
        }
    }

    /// The order of the block.
    fn order(&self) -> usize {
        match self {
            Reduced::Real(r) => r.ql.n,
            Reduced::Complex(r) => r.ql.n,
        }
    }
}

/// Column `j` of an owned (column-major) matrix, as a slice.
fn column(a: &mut Mat<f64>, j: usize) -> &mut [f64] {
    a.col_mut(j)
        .try_as_col_major_mut()
        .expect("an owned matrix is column-major")
        .as_slice_mut()
}

/// The real part of a block that [`is_real`] accepted (lower triangle), into `out`.
fn real_part<const C: usize>(b: &Block<C64, C>, out: &mut Block<f64, C>) {
    out.n = b.n;
    for i in 0..b.n {
        for j in 0..=i {
            out.set(i, j, b.get(i, j).re);
        }
    }
}

/// The scalars of the blocks, built from the complex basis weights.
trait Weight: Field {
    /// A basis weight (real classes have real weights: the real part).
    fn weight(w: C64) -> Self;
    /// `x e^{i phi}` from `(cos phi, sin phi)` (real classes: `phi` is 0 or pi).
    fn harmonic(x: f64, trig: (f64, f64)) -> Self;
}

impl Weight for f64 {
    #[inline(always)]
    fn weight(w: C64) -> f64 {
        w.re
    }
    #[inline(always)]
    fn harmonic(x: f64, (c, _): (f64, f64)) -> f64 {
        x * c
    }
}

impl Weight for C64 {
    #[inline(always)]
    fn weight(w: C64) -> C64 {
        w
    }
    #[inline(always)]
    fn harmonic(x: f64, (c, s): (f64, f64)) -> C64 {
        C64::new(x * c, x * s)
    }
}

/// Whether a Hermitian block's imaginary parts vanish to rounding.
fn is_real<const C: usize>(b: &Block<C64, C>) -> bool {
    let mut scale: f64 = 0.0;
    let mut imag: f64 = 0.0;
    for r in 0..b.n {
        for c in 0..=r {
            let v = b.get(r, c);
            scale = scale.max(v.re.abs());
            imag = imag.max(v.im.abs());
        }
    }
    imag <= REAL_TOLERANCE * scale
}

impl<S: Field, const C: usize> std::fmt::Debug for Block<S, C> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Block({}x{})", self.n, self.n)
    }
}
