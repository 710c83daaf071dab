#!/usr/bin/env python3
"""Reference timing for the `continuation` bench: the periodic orbits with tooth contact
loss traced over a speed range by harmonic balance (alternating frequency-time) and
pseudo-arclength continuation, written with numpy from the inputs Rust exports.

Usage: python3 continuation_numpy.py INPUT.json

INPUT.json (written by benches/continuation.rs): {"omega": [...] (rad/s), "zeta",
"b": [[per mode] per mesh] (each mesh's modal form, turned to its sense of compression),
"stiffness": [[per sample] per mesh] (k0_m s_m at the sample phases, N/m), "mean":
[per mesh] (k0_m times the mean of s_m), "load": [per mode], "harmonics": H, "period": q,
"from_hz", "to_hz", "max_step", "max_points"}.

The unknowns are the real and imaginary parts of the mesh-deflection harmonics d_0..d_H
(per mesh: Re d_0, then Re d_k, Im d_k). At base angular frequency W = 2 pi f / q, with
D_k,i = w_i^2 - (k W)^2 + 2 i zeta w_i k W and G_nm(k) = sum_i b_n,i b_m,i / D_k,i, the
residual is R = x - x_lin + [G(k) N_k], where N_m(t) = k0 s_m(t) g(d_m(t)) - k0 s_bar_m d_m(t)
(g(d) = d in contact, 0 apart) is sampled at the midpoints of S equal steps of the period
and transformed by a direct sum, and x_lin is the load's deflection b_n^T D_0^-1 f. The
Newton matrix is I + G(k) K with the harmonics of the tangent stiffness
k0 s g'(d) - k0 s_bar in place of K. The continuation is the same as epicycle's: scaled
unknowns (x / max|x_0|, f / range), a secant predictor, the arclength condition in the
corrector with dR/df by a forward difference (1e-7 relative, the nonlinear forces computed
once for both frequencies), up to 12 corrector steps to
a step of 1e-10, the step grown by 1.5 after at most 3 iterations and halved after more
than 6 or on failure. Each piece is vectorised with numpy; the matrix is assembled by
indexing (no Python loop over its entries) and solved by numpy.linalg.solve.

Prints {"numpy", "seconds", "orbits", "fold_hz", "end_hz"}; the time is of one run (the
whole continuation) after a warm-up of the first corrector solves.
"""

import json
import sys
import time


def main() -> None:
    try:
        import numpy as np
    except ImportError as e:
        print(json.dumps({"error": f"numpy is missing: {e}"}))
        return
    d = json.load(open(sys.argv[1]))
    w = np.array(d["omega"])
    zeta = d["zeta"]
    b = np.array(d["b"])  # mesh x mode
    stiff = np.array(d["stiffness"])  # mesh x sample
    mean = np.array(d["mean"])  # mesh
    load = np.array(d["load"])
    h = d["harmonics"]
    q = d["period"]
    nm, ns = stiff.shape
    stride = 2 * h + 1
    size = nm * stride
    phases = (np.arange(ns) + 0.5) / ns
    z = np.exp(2j * np.pi * np.outer(phases, np.arange(2 * h + 1)))  # sample x k
    zc = np.conj(z)
    ks = np.arange(h + 1)
    # Slots of the real unknowns within a mesh's block.
    re_slot = np.array([0] + [2 * k - 1 for k in range(1, h + 1)])
    im_slot = np.array([2 * k for k in range(1, h + 1)])

    def transfer(f_hz: float) -> np.ndarray:
        wb = 2 * np.pi * f_hz / q
        kw = ks * wb
        dyn = w[None, :] ** 2 - kw[:, None] ** 2 + 2j * zeta * w[None, :] * kw[:, None]
        return np.einsum("ni,mi,ki->knm", b, b, 1.0 / dyn)  # k x n x m

    def linear(f_hz: float) -> np.ndarray:
        inv0 = 1.0 / (w**2)
        x = np.zeros(size)
        x[np.arange(nm) * stride] = b @ (inv0 * load)
        return x

    def harmonics_of(x: np.ndarray) -> np.ndarray:
        blk = x.reshape(nm, stride)
        dh = np.zeros((nm, h + 1), dtype=complex)
        dh[:, 0] = blk[:, 0]
        dh[:, 1:] = blk[:, re_slot[1:]] + 1j * blk[:, im_slot]
        return dh

    def forces(x: np.ndarray):
        dh = harmonics_of(x)
        dt = dh[:, 0].real[:, None] + 2.0 * (dh[:, 1:] @ z[:, 1 : h + 1].T).real  # mesh x sample
        contact = dt >= 0.0
        g = np.where(contact, dt, 0.0)
        n_t = stiff * g - mean[:, None] * dt
        k_t = stiff * contact - mean[:, None]
        nh = (n_t @ zc[:, : h + 1]) / ns  # mesh x (H + 1)
        kh = (k_t @ zc) / ns  # mesh x (2H + 1)
        return nh, kh

    def assemble_residual(x: np.ndarray, g: np.ndarray, nh: np.ndarray, lin: np.ndarray) -> np.ndarray:
        v = np.einsum("knm,mk->nk", g, nh)  # n x k
        r = (x - lin).reshape(nm, stride).copy()
        r[:, 0] += v[:, 0].real
        r[:, re_slot[1:]] += v[:, 1:].real
        r[:, im_slot] += v[:, 1:].imag
        return r.reshape(size)

    kk = ks[:, None]
    jj = ks[None, :]

    def jacobian(g: np.ndarray, kh: np.ndarray) -> np.ndarray:
        # weight(m, hh) = kh[m, hh] for hh >= 0, its conjugate at -hh.
        def weight(hh: np.ndarray) -> np.ndarray:  # hh: k x j -> m x k x j
            a = np.abs(hh)
            out = kh[:, np.minimum(a, 2 * h)] * (a <= 2 * h)
            return np.where(hh >= 0, out, np.conj(out))

        plus = np.einsum("knm,mkj->kjnm", g, weight(kk - jj))
        minus = np.einsum("knm,mkj->kjnm", g, weight(kk + jj))
        minus[:, 0] = 0.0  # d_0 is real: its column takes the k - 0 term alone
        cu = plus + minus
        cv = (plus - minus) * 1j
        a4 = np.zeros((stride, stride, nm, nm))
        a4[re_slot[:, None], re_slot[None, :]] = cu.real
        a4[re_slot[:, None], im_slot[None, :]] = cv.real[:, 1:]
        a4[im_slot[:, None], re_slot[None, :]] = cu.imag[1:, :]
        a4[im_slot[:, None], im_slot[None, :]] = cv.imag[1:, 1:]
        a = a4.transpose(2, 0, 3, 1).reshape(size, size)
        a[np.diag_indices(size)] += 1.0
        return a

    def residual(x: np.ndarray, f: float):
        g = transfer(f)
        nh, kh = forces(x)
        return assemble_residual(x, g, nh, linear(f)), jacobian(g, kh)

    def solve(f: float, x0: np.ndarray):
        x = x0.copy()
        for it in range(1, 61):
            r, j = residual(x, f)
            dx = np.linalg.solve(j, r)
            x -= dx
            step = np.abs(dx).max()
            if not np.isfinite(step):
                return None
            if step <= 1e-10 * max(np.abs(x).max(), 1e-300):
                return x, it
        return None

    def corrector(pred: np.ndarray, t: np.ndarray, sx: float, sf: float):
        v = pred.copy()
        for it in range(1, 13):
            x = v[:size] * sx
            f = v[size] * sf
            g = transfer(f)
            nh, kh = forces(x)  # once: only G(k) depends on f
            r = assemble_residual(x, g, nh, linear(f))
            j = jacobian(g, kh)
            df = 1e-7 * max(abs(f), 1e-3)
            r2 = assemble_residual(x, transfer(f + df), nh, linear(f + df))
            a = np.zeros((size + 1, size + 1))
            a[:size, :size] = j * sx
            a[:size, size] = (r2 - r) / df * sf
            a[size] = t
            rhs = np.append(r, t @ (v - pred))
            dv = np.linalg.solve(a, rhs)
            v -= dv
            step = np.abs(dv).max()
            if not np.isfinite(step):
                return None
            if step <= 1e-10 and np.isfinite(np.abs(r).max()):
                return v, it
        return None

    def continuation():
        lo, hi = d["from_hz"], d["to_hz"]
        rng = hi - lo
        start = solve(lo, linear(lo))
        if start is None:
            raise RuntimeError(f"no orbit at {lo} Hz")
        x, _ = start
        sx = max(np.abs(x).max(), 1e-300)
        sf = abs(rng)
        v = np.append(x / sx, lo / sf)
        # The first tangent: dx/df = -J^-1 dR/df at the first orbit, scaled.
        g = transfer(lo)
        nh, kh = forces(x)
        r = assemble_residual(x, g, nh, linear(lo))
        df = 1e-7 * max(abs(lo), 1e-3)
        r2 = assemble_residual(x, transfer(lo + df), nh, linear(lo + df))
        z = np.linalg.solve(jacobian(g, kh), -(r2 - r) / df)
        t = np.append(z * sf / sx * np.sign(rng), np.sign(rng))
        t /= np.linalg.norm(t)
        ds = 0.5 * d["max_step"]
        far = None
        freqs = [lo]
        while len(freqs) < d["max_points"]:
            pred = v + ds * t
            out = corrector(pred, t, sx, sf)
            # A corrected point more than four steps away left the branch: halve the step,
            # unless halving it halved that distance too (a corner of the branch).
            if out is not None:
                ratio = np.linalg.norm(out[0] - v) / ds
                corner = far is not None and abs(ratio / far - 1.0) < 0.1
                far = ratio if ratio > 4.0 and not corner else None
                if ratio > 4.0 and not corner:
                    out = None
            else:
                far = None
            if out is None:
                ds *= 0.5
                if ds < 1e-6:
                    raise RuntimeError(f"stalled at {v[size] * sf} Hz")
                continue
            nv, iterations = out
            step = nv - v
            t = step / np.linalg.norm(step)
            v = nv
            f = v[size] * sf
            freqs.append(f)
            if (f - hi) * np.sign(rng) >= 0.0:
                break
            if iterations <= 3:
                ds = min(ds * 1.5, d["max_step"])
            elif iterations > 6:
                ds *= 0.5
        # Folds: turns of the frequency by more than 1e-4 of the range.
        folds = []
        tol = 1e-4 * abs(rng)
        moves = [b - a for a, b in zip(freqs, freqs[1:]) if b != a]
        rising, extreme = (moves[0] > 0.0 if moves else True), 0
        for i in range(1, len(freqs)):
            ahead = freqs[i] - freqs[extreme] if rising else freqs[extreme] - freqs[i]
            if ahead > 0.0:
                extreme = i
            elif -ahead > tol:
                folds.append(freqs[extreme])
                rising, extreme = not rising, i
        return freqs, folds

    # Warm-up: the first orbit's Newton solve (numpy's and LAPACK's first calls).
    solve(d["from_hz"], linear(d["from_hz"]))
    t0 = time.perf_counter()
    freqs, folds = continuation()
    seconds = time.perf_counter() - t0
    print(json.dumps({"numpy": np.__version__, "seconds": seconds, "orbits": len(freqs),
                      "fold_hz": folds, "end_hz": freqs[-1]}))


if __name__ == "__main__":
    main()
