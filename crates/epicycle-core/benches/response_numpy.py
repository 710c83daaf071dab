#!/usr/bin/env python3
"""Reference timing for the `response` bench: the harmonic balance of the mesh-deflection
harmonics at every speed, assembled and solved with numpy from the inputs Rust exports.

Usage: python3 response_numpy.py INPUT.json

INPUT.json (written by benches/response.rs): {"omega": [...] (rad/s), "zeta",
"k0": [per mesh], "b": [[per mode] per mesh], "c_re", "c_im": [[harmonics 0..2H] per
mesh] (Fourier coefficients of s_m minus its mean), "load": [per mode], "harmonics": H,
"period": q, "mesh_hz": [...]}.

For every speed, with Omega = 2 pi f_mesh / q and D_k = w^2 - (k Omega)^2 + 2 i zeta w k
Omega: G_nm(k) = sum_i b_n,i b_m,i / D_k,i, the complex system
d_n,k + sum_m k0_m G_nm(k) sum_j c_m,k-j d_m,j = b_n^T D_0^-1 f delta_k0 for
k = -H..H, rewritten in the real and imaginary parts of d_0..d_H (the response is real),
every speed's matrix built at once (numpy broadcasting) and all solved by one stacked
numpy.linalg.solve. Prints {"numpy", "seconds", "deflection_re", "deflection_im"}
(deflection[speed][mesh][k], k = 0..H); the time is the best of five after a warm-up.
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
    k0 = np.array(d["k0"])
    b = np.array(d["b"])  # mesh x mode
    c = np.array(d["c_re"]) + 1j * np.array(d["c_im"])  # mesh x (2H + 1)
    f = np.array(d["load"])
    h = d["harmonics"]
    q = d["period"]
    mesh_hz = np.array(d["mesh_hz"])
    nm = len(k0)
    ks = np.arange(-h, h + 1)

    def coeff(hh: np.ndarray) -> np.ndarray:
        """c_m,h for integer h (any sign), shape mesh x hh.shape."""
        a = np.abs(hh)
        v = np.where(a < c.shape[1], 1, 0)
        out = c[:, np.minimum(a, c.shape[1] - 1)] * v
        return np.where(hh >= 0, out, np.conj(out))

    # C[m, k, j] = c_m,k-j for k = 0..H (rows), j = -H..H (columns).
    kk = np.arange(0, h + 1)
    cmat = coeff(kk[:, None] - ks[None, :])  # mesh x (H+1) x (2H+1)

    def solve_all() -> np.ndarray:
        wb = 2 * np.pi * mesh_hz / q  # speeds
        kw = kk[None, :] * wb[:, None]  # speeds x (H+1)
        dyn = w[None, None, :] ** 2 - kw[:, :, None] ** 2 + 2j * zeta * w[None, None, :] * kw[:, :, None]
        inv = 1.0 / dyn  # speeds x (H+1) x modes
        g = np.einsum("ni,mi,ski->sknm", b, b, inv)  # speeds x k x n x m
        # Complex coefficient of d_m,j in row (n, k): k0_m G_nm(k) c_m,k-j.
        a = g[:, :, :, :, None] * (k0[:, None, None] * np.transpose(cmat, (0, 1, 2)))[None].transpose(0, 2, 1, 3)[:, :, None, :, :]
        # a: speeds x k x n x m x j (j = -H..H)
        ns = len(mesh_hz)
        stride = 2 * h + 1
        size = nm * stride
        mat = np.zeros((ns, size, size))
        rhs = np.zeros((ns, size))
        re_col = lambda m, j: m * stride + (0 if j == 0 else 2 * j - 1)
        im_col = lambda m, j: m * stride + 2 * j
        lin = np.einsum("ni,i,si->sn", b, f, inv[:, 0, :])
        for n in range(nm):
            for k in range(h + 1):
                rr = re_col(n, k)
                mat[:, rr, rr] += 1.0
                if k > 0:
                    ri = im_col(n, k)
                    mat[:, ri, ri] += 1.0
                else:
                    rhs[:, rr] = lin[:, n].real
                for m in range(nm):
                    coef = a[:, k, n, m, :]  # speeds x (2H+1), index j + H
                    a0 = coef[:, h]
                    mat[:, rr, re_col(m, 0)] += a0.real
                    if k > 0:
                        mat[:, im_col(n, k), re_col(m, 0)] += a0.imag
                    for j in range(1, h + 1):
                        plus = coef[:, h + j]
                        minus = coef[:, h - j]
                        cu = plus + minus
                        cv = (plus - minus) * 1j
                        mat[:, rr, re_col(m, j)] += cu.real
                        mat[:, rr, im_col(m, j)] += cv.real
                        if k > 0:
                            mat[:, im_col(n, k), re_col(m, j)] += cu.imag
                            mat[:, im_col(n, k), im_col(m, j)] += cv.imag
        return np.linalg.solve(mat, rhs[:, :, None])[:, :, 0]

    x = solve_all()
    best = float("inf")
    for _ in range(5):
        t = time.perf_counter()
        x = solve_all()
        best = min(best, time.perf_counter() - t)
    stride = 2 * h + 1
    re = []
    im = []
    for s in range(x.shape[0]):
        rs, ims = [], []
        for m in range(nm):
            base = m * stride
            r = [x[s, base]] + [x[s, base + 2 * k - 1] for k in range(1, h + 1)]
            i = [0.0] + [x[s, base + 2 * k] for k in range(1, h + 1)]
            rs.append(r)
            ims.append(i)
        re.append(rs)
        im.append(ims)
    print(json.dumps({"numpy": np.__version__, "seconds": best, "deflection_re": re, "deflection_im": im}))


if __name__ == "__main__":
    main()
