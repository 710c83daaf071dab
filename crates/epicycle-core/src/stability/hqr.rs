//! Eigenvalues of a small dense real matrix: Householder reduction to Hessenberg form,
//! then the Francis double-shift QR iteration with deflation (the classic EISPACK `hqr`
//! scheme; eigenvalues only).
//!
//! Written here because the stability map needs the spectral radius of tens of thousands
//! of 20 x 20 monodromy matrices, and faer's general eigen solver spends about 85 us per
//! call at that size on set-up, several times the arithmetic; this routine needs no
//! allocation beyond its inputs. [`super::ParametricSystem::floquet`] keeps using faer, so
//! the two check each other in the tests.

/// Eigenvalues `(re, im)` of the `n x n` row-major matrix `a` (overwritten). `None` if the
/// QR iteration does not converge (60 iterations for one eigenvalue).
pub fn eigenvalues(a: &mut [f64], n: usize) -> Option<Vec<(f64, f64)>> {
    assert_eq!(a.len(), n * n);
    let mut v = vec![0.0; 2 * n];
    let (mut wr, mut wi) = (vec![0.0; n], vec![0.0; n]);
    hessenberg(a, n, &mut v);
    hqr(a, n, &mut wr, &mut wi)?;
    Some(wr.into_iter().zip(wi).collect())
}

/// Spectral radius (largest modulus of the eigenvalues) of `a` (overwritten). Matrices up
/// to 64 x 64 need no allocation.
///
/// The matrix is first scaled by a power of two (exact) to a largest entry near 1, and
/// entries below `TINY` are set to zero: a slow point's monodromy holds modes decayed by
/// 1e-200 and more, whose products in the reduction fall into subnormal numbers, which
/// the processor computes a hundred times slower. The change is below `TINY * n` of the
/// largest entry, far below the radius's rounding bound.
pub fn spectral_radius(a: &mut [f64], n: usize) -> Option<f64> {
    assert_eq!(a.len(), n * n);
    const TINY: f64 = 1e-140;
    let largest = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if largest == 0.0 {
        return Some(0.0);
    }
    if !largest.is_finite() {
        return None;
    }
    let e = largest.log2().round() as i32;
    let scale = 2f64.powi(-e);
    for x in a.iter_mut() {
        *x *= scale;
        if x.abs() < TINY {
            *x = 0.0;
        }
    }
    spectral_radius_scaled(a, n).map(|r| r * 2f64.powi(e))
}

fn spectral_radius_scaled(a: &mut [f64], n: usize) -> Option<f64> {
    const STACK: usize = 64;
    let radius = |wr: &[f64], wi: &[f64]| {
        wr.iter()
            .zip(wi)
            .map(|(r, i)| r * r + i * i)
            .fold(0.0, f64::max)
            .sqrt()
    };
    if n <= STACK {
        let mut buf = [0.0; 4 * STACK];
        let (v, rest) = buf.split_at_mut(2 * STACK);
        let (wr, wi) = rest.split_at_mut(STACK);
        hessenberg(a, n, &mut v[..2 * n]);
        hqr(a, n, &mut wr[..n], &mut wi[..n])?;
        Some(radius(&wr[..n], &wi[..n]))
    } else {
        let mut v = vec![0.0; 2 * n];
        let (mut wr, mut wi) = (vec![0.0; n], vec![0.0; n]);
        hessenberg(a, n, &mut v);
        hqr(a, n, &mut wr, &mut wi)?;
        Some(radius(&wr, &wi))
    }
}

/// In-place Householder reduction to upper Hessenberg form (a similarity); `work` is work
/// space of length 2n.
fn hessenberg(a: &mut [f64], n: usize, work: &mut [f64]) {
    let (v, w) = work.split_at_mut(n);
    for k in 0..n.saturating_sub(2) {
        let norm: f64 = (k + 1..n)
            .map(|i| a[i * n + k] * a[i * n + k])
            .sum::<f64>()
            .sqrt();
        if norm == 0.0 {
            continue;
        }
        let alpha = if a[(k + 1) * n + k] > 0.0 {
            -norm
        } else {
            norm
        };
        let m = n - k - 1;
        for i in 0..m {
            v[i] = a[(k + 1 + i) * n + k];
        }
        v[0] -= alpha;
        let vv: f64 = v[..m].iter().map(|x| x * x).sum();
        if vv == 0.0 {
            continue;
        }
        // A <- H A on rows k+1..n: w = v^T A, then A -= (2 / vv) v w, row by row (the
        // rows are contiguous).
        w.fill(0.0);
        for i in 0..m {
            let row = &a[(k + 1 + i) * n..(k + 2 + i) * n];
            for (wj, &x) in w.iter_mut().zip(row) {
                *wj += v[i] * x;
            }
        }
        for i in 0..m {
            let f = 2.0 * v[i] / vv;
            let row = &mut a[(k + 1 + i) * n..(k + 2 + i) * n];
            for (x, &wj) in row.iter_mut().zip(w.iter()) {
                *x -= f * wj;
            }
        }
        // A <- A H: columns k+1..n.
        for i in 0..n {
            let s: f64 = (0..m).map(|j| a[i * n + k + 1 + j] * v[j]).sum();
            let f = 2.0 * s / vv;
            for j in 0..m {
                a[i * n + k + 1 + j] -= f * v[j];
            }
        }
        for i in k + 2..n {
            a[i * n + k] = 0.0;
        }
    }
}

fn sign(a: f64, b: f64) -> f64 {
    if b >= 0.0 {
        a.abs()
    } else {
        -a.abs()
    }
}

/// Francis double-shift QR on an upper Hessenberg matrix; eigenvalues into `wr`, `wi`.
fn hqr(a: &mut [f64], n: usize, wr: &mut [f64], wi: &mut [f64]) -> Option<()> {
    let at = |i: usize, j: usize| i * n + j;
    let mut anorm = 0.0;
    for i in 0..n {
        for j in i.saturating_sub(1)..n {
            anorm += a[at(i, j)].abs();
        }
    }
    let mut nn = n as isize - 1;
    let mut t = 0.0;
    while nn >= 0 {
        let mut its = 0;
        loop {
            let nu = nn as usize;
            // Find a negligible subdiagonal element a[l][l-1].
            let mut l = nu;
            while l >= 1 {
                let mut s = a[at(l - 1, l - 1)].abs() + a[at(l, l)].abs();
                if s == 0.0 {
                    s = anorm;
                }
                if a[at(l, l - 1)].abs() + s == s {
                    a[at(l, l - 1)] = 0.0;
                    break;
                }
                l -= 1;
            }
            let mut x = a[at(nu, nu)];
            if l == nu {
                wr[nu] = x + t;
                wi[nu] = 0.0;
                nn -= 1;
                break;
            }
            let mut y = a[at(nu - 1, nu - 1)];
            let mut w = a[at(nu, nu - 1)] * a[at(nu - 1, nu)];
            if l == nu - 1 {
                let p = 0.5 * (y - x);
                let q = p * p + w;
                let mut z = q.abs().sqrt();
                x += t;
                if q >= 0.0 {
                    z = p + sign(z, p);
                    wr[nu - 1] = x + z;
                    wr[nu] = if z != 0.0 { x - w / z } else { x + z };
                    wi[nu - 1] = 0.0;
                    wi[nu] = 0.0;
                } else {
                    wr[nu - 1] = x + p;
                    wr[nu] = x + p;
                    wi[nu - 1] = -z;
                    wi[nu] = z;
                }
                nn -= 2;
                break;
            }
            if its == 60 {
                return None;
            }
            if its == 10 || its == 20 {
                // Exceptional shift.
                t += x;
                for i in 0..=nu {
                    a[at(i, i)] -= x;
                }
                let s = a[at(nu, nu - 1)].abs() + a[at(nu - 1, nu - 2)].abs();
                x = 0.75 * s;
                y = x;
                w = -0.4375 * s * s;
            }
            its += 1;
            // Form the shift; look for two consecutive small subdiagonal elements.
            let mut m = nu - 2;
            let (mut p, mut q, mut r);
            loop {
                let z = a[at(m, m)];
                let rr = x - z;
                let ss = y - z;
                p = (rr * ss - w) / a[at(m + 1, m)] + a[at(m, m + 1)];
                q = a[at(m + 1, m + 1)] - z - rr - ss;
                r = a[at(m + 2, m + 1)];
                let s = p.abs() + q.abs() + r.abs();
                p /= s;
                q /= s;
                r /= s;
                if m == l {
                    break;
                }
                let u = a[at(m, m - 1)].abs() * (q.abs() + r.abs());
                let v = p.abs() * (a[at(m - 1, m - 1)].abs() + z.abs() + a[at(m + 1, m + 1)].abs());
                if u + v == v {
                    break;
                }
                m -= 1;
            }
            for i in m + 2..=nu {
                a[at(i, i - 2)] = 0.0;
                if i != m + 2 {
                    a[at(i, i - 3)] = 0.0;
                }
            }
            // Double QR step on rows l..=nu and columns m..=nu.
            let mut k = m;
            while k < nu {
                if k != m {
                    p = a[at(k, k - 1)];
                    q = a[at(k + 1, k - 1)];
                    r = if k != nu - 1 {
                        a[at(k + 2, k - 1)]
                    } else {
                        0.0
                    };
                    x = p.abs() + q.abs() + r.abs();
                    if x != 0.0 {
                        p /= x;
                        q /= x;
                        r /= x;
                    }
                }
                let s = sign((p * p + q * q + r * r).sqrt(), p);
                if s != 0.0 {
                    if k == m {
                        if l != m {
                            a[at(k, k - 1)] = -a[at(k, k - 1)];
                        }
                    } else {
                        a[at(k, k - 1)] = -s * x;
                    }
                    p += s;
                    x = p / s;
                    y = q / s;
                    let z = r / s;
                    q /= p;
                    r /= p;
                    for j in k..=nu {
                        let mut pp = a[at(k, j)] + q * a[at(k + 1, j)];
                        if k != nu - 1 {
                            pp += r * a[at(k + 2, j)];
                            a[at(k + 2, j)] -= pp * z;
                        }
                        a[at(k + 1, j)] -= pp * y;
                        a[at(k, j)] -= pp * x;
                    }
                    let mmin = if nu < k + 3 { nu } else { k + 3 };
                    for i in l..=mmin {
                        let mut pp = x * a[at(i, k)] + y * a[at(i, k + 1)];
                        if k != nu - 1 {
                            pp += z * a[at(i, k + 2)];
                            a[at(i, k + 2)] -= pp * r;
                        }
                        a[at(i, k + 1)] -= pp * q;
                        a[at(i, k)] -= pp;
                    }
                }
                k += 1;
            }
        }
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    fn sorted(mut v: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
        v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        v
    }

    fn check_against_faer(m: &Mat<f64>) {
        let n = m.nrows();
        let mut a: Vec<f64> = (0..n * n).map(|k| m[(k / n, k % n)]).collect();
        let ours = sorted(eigenvalues(&mut a, n).expect("converges"));
        let theirs = sorted(
            m.eigenvalues()
                .unwrap()
                .iter()
                .map(|z| (z.re, z.im))
                .collect(),
        );
        let scale = theirs
            .iter()
            .map(|(r, i)| r.hypot(*i))
            .fold(1e-300, f64::max);
        for (x, y) in ours.iter().zip(&theirs) {
            assert!(
                (x.0 - y.0).abs() + (x.1 - y.1).abs() < 1e-10 * scale,
                "{x:?} vs {y:?}"
            );
        }
    }

    #[test]
    fn matches_faer_on_pseudo_random_matrices() {
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for n in [1usize, 2, 3, 5, 8, 13, 20, 30] {
            for _ in 0..5 {
                let m = Mat::from_fn(n, n, |_, _| rnd());
                check_against_faer(&m);
            }
        }
    }

    #[test]
    fn rotations_triangular_and_repeated() {
        let n = 6;
        // Block rotation: eigenvalues on the unit circle.
        let mut m = Mat::<f64>::zeros(n, n);
        for k in 0..3 {
            let th = 0.3 + k as f64;
            m[(2 * k, 2 * k)] = th.cos();
            m[(2 * k, 2 * k + 1)] = th.sin();
            m[(2 * k + 1, 2 * k)] = -th.sin();
            m[(2 * k + 1, 2 * k + 1)] = th.cos();
        }
        check_against_faer(&m);
        let mut a: Vec<f64> = (0..n * n).map(|k| m[(k / n, k % n)]).collect();
        assert!((spectral_radius(&mut a, n).unwrap() - 1.0).abs() < 1e-14);
        // Upper triangular with a repeated diagonal.
        let t = Mat::from_fn(5, 5, |i, j| {
            if j >= i {
                if i == j {
                    [2.0, 2.0, -1.0, 0.5, 2.0][i]
                } else {
                    0.3
                }
            } else {
                0.0
            }
        });
        check_against_faer(&t);
        check_against_faer(&Mat::<f64>::identity(4, 4));
    }
}
