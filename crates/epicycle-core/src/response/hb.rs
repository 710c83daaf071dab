//! The harmonic balance of the linear time-periodic gearbox: the steady periodic response
//! to a static load through the time-varying mesh stiffness.
//!
//! In elastic modal coordinates `y` (the rigid-body motion carries no mesh deflection and
//! no load once the torques balance) the equations are
//! `y'' + 2 zeta W y' + W^2 y + sum_m k0_m (s_m(t) - s̄_m) b_m (b_m^T y) = f`,
//! with `W` the natural frequencies of the mean stiffness, `b_m = Phi^T e_m` the mesh
//! forms and `f = Phi^T F` the static load. The response is periodic with the base period
//! `T = q / f_mesh`: `y = sum_{k=-H..H} Y_k e^{i k Omega t}`, `Omega = 2 pi / T`.
//!
//! Balancing each harmonic gives `D_k Y_k + sum_m k0_m b_m sum_j c_{m,k-j} d_{m,j} = f
//! delta_k0`, with `D_k = diag(w_i^2 - (k Omega)^2 + 2 i zeta w_i k Omega)`, `c_{m,h}` the
//! Fourier coefficients of `s_m - s̄_m` and `d_{m,j} = b_m^T Y_j` the harmonics of the mesh
//! deflections. `D_k` is diagonal, so `Y_k` follows from the deflections, and the
//! unknowns shrink to the `M (2H + 1)` deflection harmonics (M meshes):
//! `d_{n,k} + sum_m k0_m G_{nm}(k) sum_j c_{m,k-j} d_{m,j} = b_n^T D_k^-1 f delta_k0`,
//! `G_{nm}(k) = b_n^T D_k^-1 b_m`. The response is real, `d_{-k} = conj(d_k)`, so the
//! system is solved in the real and imaginary parts of `d_0..d_H`: a real dense system of
//! the same size, solved by LU with partial pivoting (faer).
//!
//! A stiffness that jumps (the rectangular waveform, a damage window) makes the
//! acceleration jump, so the deflection's harmonics fall only as `1/k^3` until they pass
//! the highest natural frequency: the truncation error then falls about fourfold per
//! doubling of `H`. [`HarmonicBalance::halved`] gives the system with half the harmonics,
//! whose difference from this one estimates the error (from above).

use faer::linalg::solvers::Solve;
use faer::Mat;
use num_complex::Complex64 as C64;

const TAU: f64 = std::f64::consts::TAU;

/// The harmonic-balance system of a gearbox at one load, for any speed.
#[derive(Debug, Clone)]
pub struct HarmonicBalance {
    /// Elastic natural frequencies of the mean stiffness, rad/s.
    pub omega: Vec<f64>,
    /// Modal damping ratio.
    pub zeta: f64,
    /// Per mesh: `(k0, b = Phi^T e_m)`.
    pub meshes: Vec<(f64, Vec<f64>)>,
    /// Per mesh: the Fourier coefficients of `s_m - s̄_m` over the base period, harmonics
    /// `0..=2H` (`[0]` is 0).
    pub variation: Vec<Vec<C64>>,
    /// Modal static load `f = Phi^T F`, per elastic mode.
    pub load: Vec<f64>,
    /// Harmonics of the base frequency kept, `H`.
    pub harmonics: usize,
    /// Base period, mesh periods.
    pub period: u32,
    /// Harmonic modal forces beyond the static load: `(k, F_k per mode)`, the force
    /// `2 Re{F_k e^{i k Omega t}}` (k from 1; none for the gearbox's own excitation).
    pub forcing: Vec<(usize, Vec<C64>)>,
}

/// The steady periodic response at one speed.
#[derive(Debug, Clone)]
pub struct Periodic {
    /// Base frequency `f_mesh / q`, Hz.
    pub base_hz: f64,
    /// `modal[k][i]`: harmonic `k = 0..=H` of elastic modal coordinate `i` (the harmonic
    /// `-k` is its conjugate).
    pub modal: Vec<Vec<C64>>,
    /// `deflection[m][k]`: harmonic `k = 0..=H` of mesh `m`'s deflection, m.
    pub deflection: Vec<Vec<C64>>,
    /// The largest residual of the balanced equations relative to the load's scale
    /// (rounding and conditioning only; it is not the truncation).
    pub residual: f64,
}

impl HarmonicBalance {
    /// Number of unknowns of the real system, `M (2H + 1)`.
    pub fn unknowns(&self) -> usize {
        self.meshes.len() * (2 * self.harmonics + 1)
    }

    /// The same system with half the harmonics (at least one): the difference of the two
    /// solutions is about three times the truncation error of this one when the error
    /// falls fourfold per doubling, and more when it falls faster.
    pub fn halved(&self) -> HarmonicBalance {
        HarmonicBalance {
            harmonics: (self.harmonics / 2).max(1),
            ..self.clone()
        }
    }

    /// `c_{m,h}` for any integer `h` (conjugate symmetric, zero beyond `2H`).
    pub fn c(&self, m: usize, h: i64) -> C64 {
        harmonic(&self.variation[m], h)
    }

    /// `1 / D_k` per mode at base angular frequency `w_base`.
    fn inverse_dynamic(&self, k: i64, w_base: f64) -> Vec<C64> {
        let kw = k as f64 * w_base;
        self.omega
            .iter()
            .map(|&w| 1.0 / C64::new(w * w - kw * kw, 2.0 * self.zeta * w * kw))
            .collect()
    }

    /// Harmonic `k` of mesh `m`'s stiffness-variation force from the deflection
    /// harmonics `d` (`d[m][j]`, j = 0..=H): `k0_m sum_j c_{m,k-j} d_{m,j}`.
    fn mesh_variation_force(&self, m: usize, k: i64, d: &[Vec<C64>]) -> C64 {
        let h = self.harmonics as i64;
        let mut s = C64::new(0.0, 0.0);
        for j in -h..=h {
            let dj = if j >= 0 {
                d[m][j as usize]
            } else {
                d[m][(-j) as usize].conj()
            };
            s += self.c(m, k - j) * dj;
        }
        s * self.meshes[m].0
    }

    /// Base angular frequency at mesh frequency `mesh_hz`, rad/s.
    pub fn base_omega(&self, mesh_hz: f64) -> f64 {
        TAU * mesh_hz / f64::from(self.period)
    }

    /// Index of `Re d_{m,k}` among the real unknowns (`Re d_0`, then `Re d_k, Im d_k` for
    /// k = 1..=H, per mesh).
    pub fn col_re(&self, m: usize, k: usize) -> usize {
        m * (2 * self.harmonics + 1) + if k == 0 { 0 } else { 2 * k - 1 }
    }

    /// Index of `Im d_{m,k}` (k >= 1).
    pub fn col_im(&self, m: usize, k: usize) -> usize {
        m * (2 * self.harmonics + 1) + 2 * k
    }

    /// `G_{nm}(k)` for k = 0..=H at base angular frequency `w_base`.
    pub fn transfer(&self, w_base: f64) -> Vec<Vec<Vec<C64>>> {
        let n = self.omega.len();
        (0..=self.harmonics as i64)
            .map(|k| {
                let inv = self.inverse_dynamic(k, w_base);
                self.meshes
                    .iter()
                    .map(|(_, bn)| {
                        self.meshes
                            .iter()
                            .map(|(_, bm)| (0..n).map(|i| inv[i] * (bn[i] * bm[i])).sum::<C64>())
                            .collect()
                    })
                    .collect()
            })
            .collect()
    }

    /// The real matrix `I + G(k) W` of the deflection harmonics, where the coupling of
    /// `d_{m,j}` into harmonic `k` is `weight(m, k - j)` (for the linear balance
    /// `k0_m c_{m,k-j}`; for the nonlinear one's Newton step, the harmonics of the
    /// tangent stiffness less its mean).
    pub fn matrix(&self, g: &[Vec<Vec<C64>>], weight: &dyn Fn(usize, i64) -> C64) -> Mat<f64> {
        let diagonal: Vec<(usize, usize)> = (0..self.meshes.len()).map(|m| (m, m)).collect();
        self.matrix_with(g, &diagonal, weight)
    }

    /// [`HarmonicBalance::matrix`] with couplings between coordinates: term `t = (a, b)`
    /// of `terms` puts `d_{b,j}` into coordinate `a`'s force with `weight(t, k - j)` (a
    /// two-dimensional spring, as a planet bearing with clearance, couples its two
    /// directions).
    pub fn matrix_with(
        &self,
        g: &[Vec<Vec<C64>>],
        terms: &[(usize, usize)],
        weight: &dyn Fn(usize, i64) -> C64,
    ) -> Mat<f64> {
        let nm = self.meshes.len();
        let h = self.harmonics;
        let size = self.unknowns();
        let mut a = Mat::<f64>::zeros(size, size);
        for k in 0..=h {
            let ki = k as i64;
            for nr in 0..nm {
                let (row_re, row_im) = (self.col_re(nr, k), self.col_im(nr, k));
                a[(row_re, self.col_re(nr, k))] += 1.0;
                if k > 0 {
                    a[(row_im, self.col_im(nr, k))] += 1.0;
                }
                for (t, &(mf, m)) in terms.iter().enumerate() {
                    let gk = g[k][nr][mf];
                    // d_{m,0} is real.
                    let a0 = gk * weight(t, ki);
                    a[(row_re, self.col_re(m, 0))] += a0.re;
                    if k > 0 {
                        a[(row_im, self.col_re(m, 0))] += a0.im;
                    }
                    for j in 1..=h {
                        let ji = j as i64;
                        // d_j = u + i v, d_-j = u - i v.
                        let plus = gk * weight(t, ki - ji);
                        let minus = gk * weight(t, ki + ji);
                        let cu = plus + minus;
                        let cv = (plus - minus) * C64::new(0.0, 1.0);
                        a[(row_re, self.col_re(m, j))] += cu.re;
                        a[(row_re, self.col_im(m, j))] += cv.re;
                        if k > 0 {
                            a[(row_im, self.col_re(m, j))] += cu.im;
                            a[(row_im, self.col_im(m, j))] += cv.im;
                        }
                    }
                }
            }
        }
        a
    }

    /// The deflection harmonics the load alone gives, `b_n^T D_k^-1 F_k`: the static load
    /// at k = 0 and the harmonic forcing, as the real right-hand side.
    pub fn linear_deflection(&self, w_base: f64) -> Vec<f64> {
        let n = self.omega.len();
        let mut rhs = vec![0.0; self.unknowns()];
        let inv0 = self.inverse_dynamic(0, w_base);
        let forced: Vec<(usize, &Vec<C64>, Vec<C64>)> = self
            .forcing
            .iter()
            .filter(|(k, _)| (1..=self.harmonics).contains(k))
            .map(|(k, f)| (*k, f, self.inverse_dynamic(*k as i64, w_base)))
            .collect();
        for (nr, (_, b)) in self.meshes.iter().enumerate() {
            let lin: C64 = (0..n).map(|i| inv0[i] * (b[i] * self.load[i])).sum();
            rhs[self.col_re(nr, 0)] = lin.re;
            for (k, f, inv) in &forced {
                let k = *k;
                let v: C64 = (0..n).map(|i| inv[i] * f[i] * b[i]).sum();
                rhs[self.col_re(nr, k)] += v.re;
                rhs[self.col_im(nr, k)] += v.im;
            }
        }
        rhs
    }

    /// The real unknowns holding the deflection harmonics `d[m][k]` (as many as both
    /// keep; the rest zero): the inverse of [`HarmonicBalance::deflections`].
    pub fn unknowns_of(&self, d: &[Vec<C64>]) -> Vec<f64> {
        let mut x = vec![0.0; self.unknowns()];
        for (m, dm) in d.iter().enumerate().take(self.meshes.len()) {
            for (k, v) in dm.iter().enumerate().take(self.harmonics + 1) {
                x[self.col_re(m, k)] = v.re;
                if k > 0 {
                    x[self.col_im(m, k)] = v.im;
                }
            }
        }
        x
    }

    /// The deflection harmonics `d[m][k]`, k = 0..=H, from the real unknowns `x`.
    pub fn deflections(&self, x: &[f64]) -> Vec<Vec<C64>> {
        (0..self.meshes.len())
            .map(|m| {
                (0..=self.harmonics)
                    .map(|k| {
                        let im = if k == 0 { 0.0 } else { x[self.col_im(m, k)] };
                        C64::new(x[self.col_re(m, k)], im)
                    })
                    .collect()
            })
            .collect()
    }

    /// The modal response `Y_k = D_k^-1 (F_k - P_k)` from the deflection harmonics and the
    /// mesh forces' harmonics `p[m][k]` beyond the mean stiffness (k = 0..=H).
    pub fn modal_response(&self, w_base: f64, p: &[Vec<C64>]) -> Vec<Vec<C64>> {
        let n = self.omega.len();
        (0..=self.harmonics)
            .map(|k| {
                let inv = self.inverse_dynamic(k as i64, w_base);
                (0..n)
                    .map(|i| {
                        let mut f = if k == 0 {
                            C64::new(self.load[i], 0.0)
                        } else {
                            self.forcing
                                .iter()
                                .filter(|(kk, _)| *kk == k)
                                .map(|(_, v)| v[i])
                                .sum()
                        };
                        for (m, (_, b)) in self.meshes.iter().enumerate() {
                            f -= p[m][k] * b[i];
                        }
                        inv[i] * f
                    })
                    .collect()
            })
            .collect()
    }

    /// The steady periodic response at mesh frequency `mesh_hz` (0: the quasi-static
    /// response, the static deflection at each instant of the mesh cycle). `None` when
    /// the balanced system is singular or its solution is not finite (on a parametric
    /// resonance of an undamped system).
    pub fn solve(&self, mesh_hz: f64) -> Option<Periodic> {
        let n = self.omega.len();
        let nm = self.meshes.len();
        let h = self.harmonics;
        let hi = h as i64;
        let w_base = self.base_omega(mesh_hz);
        let size = self.unknowns();
        let g = self.transfer(w_base);
        let a = self.matrix(&g, &|m, hh| self.c(m, hh) * self.meshes[m].0);
        let lin = self.linear_deflection(w_base);
        let rhs = Mat::<f64>::from_fn(size, 1, |i, _| lin[i]);
        let x = a.partial_piv_lu().solve(&rhs);
        if (0..size).any(|i| !x[(i, 0)].is_finite()) {
            return None;
        }
        let xs: Vec<f64> = (0..size).map(|i| x[(i, 0)]).collect();
        let deflection = self.deflections(&xs);
        let p: Vec<Vec<C64>> = (0..nm)
            .map(|m| {
                (0..=hi)
                    .map(|k| self.mesh_variation_force(m, k, &deflection))
                    .collect()
            })
            .collect();
        let modal = self.modal_response(w_base, &p);
        // Residual: the deflections the modal response gives against those solved for.
        let scale = deflection
            .iter()
            .flatten()
            .map(|d| d.norm())
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        let mut residual = 0.0f64;
        for (m, (_, b)) in self.meshes.iter().enumerate() {
            for k in 0..=h {
                let d: C64 = (0..n).map(|i| modal[k][i] * b[i]).sum();
                residual = residual.max((d - deflection[m][k]).norm() / scale);
            }
        }
        Some(Periodic {
            base_hz: mesh_hz / f64::from(self.period),
            modal,
            deflection,
            residual,
        })
    }
}

/// Harmonic `h` (any integer) of a real signal from its harmonics `c[0..]`: `c_-h` is the
/// conjugate of `c_h`, and harmonics beyond the list are zero.
pub fn harmonic(c: &[C64], h: i64) -> C64 {
    match c.get(h.unsigned_abs() as usize) {
        Some(&v) if h >= 0 => v,
        Some(&v) => v.conj(),
        None => C64::new(0.0, 0.0),
    }
}

/// The real signal `c_0 + 2 sum_k Re{c_k z_k}` from its harmonics `c[k]` and the table
/// `z[k] = e^{i k theta}` of one instant (k from 0; the shorter of the two sets the terms).
pub fn series_at(c: &[C64], z: &[C64]) -> f64 {
    c[0].re
        + 2.0
            * c[1..]
                .iter()
                .zip(&z[1..])
                .map(|(a, b)| (a * b).re)
                .sum::<f64>()
}

impl Periodic {
    /// A real periodic signal from its harmonics `c[k]`, k = 0..=H, at base-period phase
    /// `x` in [0, 1): `c_0 + 2 sum Re{c_k e^{i 2 pi k x}}`.
    pub fn evaluate(c: &[C64], x: f64) -> f64 {
        let z = C64::from_polar(1.0, TAU * x);
        let mut p = C64::new(1.0, 0.0);
        let mut v = c[0].re;
        for ck in &c[1..] {
            p *= z;
            v += 2.0 * (ck * p).re;
        }
        v
    }

    /// Harmonics `0..=H` of a linear output `sum_i row_i y_i` of the modal coordinates.
    pub fn output(&self, row: &[f64]) -> Vec<C64> {
        self.modal
            .iter()
            .map(|y| y.iter().zip(row).map(|(a, b)| a * *b).sum())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One mode, one mesh: `y'' + 2 zeta w y' + (w^2 + k0 eps cos(Omega t)) y = f`. With
    /// eps = 0 the static deflection `f / w^2`; with eps small, the first harmonic
    /// `-k0 eps/2 * y0 / D_1` to first order.
    fn oscillator(eps: f64, h: usize) -> HarmonicBalance {
        let mut c = vec![C64::new(0.0, 0.0); 2 * h + 1];
        c[1] = C64::new(0.5 * eps, 0.0);
        HarmonicBalance {
            omega: vec![100.0],
            zeta: 0.05,
            meshes: vec![(1000.0, vec![1.0])],
            variation: vec![c],
            load: vec![20.0],
            harmonics: h,
            period: 1,
            forcing: Vec::new(),
        }
    }

    #[test]
    fn without_variation_the_static_deflection() {
        let p = oscillator(0.0, 4).solve(7.0).unwrap();
        assert!((p.deflection[0][0].re - 20.0 / 1e4).abs() < 1e-15);
        assert!(p.deflection[0][1..].iter().all(|d| d.norm() == 0.0));
    }

    #[test]
    fn small_variation_matches_first_order() {
        let eps = 1e-4;
        let f = 9.0;
        let p = oscillator(eps, 6).solve(f).unwrap();
        let y0 = 20.0 / 1e4;
        let w = TAU * f;
        let d1 = C64::new(1e4 - w * w, 2.0 * 0.05 * 100.0 * w);
        let first = -1000.0 * 0.5 * eps * y0 / d1;
        assert!((p.deflection[0][1] - first).norm() < 1e-6 * first.norm());
        assert!(p.residual < 1e-12);
        // The second harmonic is second order in eps.
        assert!(p.deflection[0][2].norm() < 1e-3 * first.norm());
    }

    /// The balanced solution satisfies the ODE at points of the period: the time-domain
    /// residual of the truncated series falls as harmonics are added.
    #[test]
    fn the_series_satisfies_the_equation_as_harmonics_grow() {
        let eps = 0.4;
        let f = 11.0;
        let residual = |h: usize| {
            let sys = oscillator(eps, h);
            let p = sys.solve(f).unwrap();
            let w = TAU * f;
            let mut worst = 0.0f64;
            for s in 0..64 {
                let x = s as f64 / 64.0;
                let y = Periodic::evaluate(&p.modal.iter().map(|v| v[0]).collect::<Vec<_>>(), x);
                // The first and second derivatives of the series.
                let series = |order: i32| {
                    let z = C64::from_polar(1.0, TAU * x);
                    let mut v = 0.0;
                    let mut zk = C64::new(1.0, 0.0);
                    for (k, m) in p.modal.iter().enumerate().skip(1) {
                        zk *= z;
                        let ik = C64::new(0.0, k as f64 * w);
                        v += 2.0 * (m[0] * zk * ik.powi(order)).re;
                    }
                    v
                };
                let (v, a) = (series(1), series(2));
                let r =
                    a + 2.0 * 0.05 * 100.0 * v + (1e4 + 1000.0 * eps * (TAU * x).cos()) * y - 20.0;
                worst = worst.max(r.abs() / 20.0);
            }
            worst
        };
        let (r2, r4, r8) = (residual(2), residual(4), residual(8));
        assert!(r4 < 0.1 * r2, "{r2} {r4}");
        assert!(r8 < 1e-3 * r4, "{r4} {r8}");
        assert!(r8 < 1e-9, "{r8}");
    }
}
