#!/usr/bin/env python3
"""Reference timing for the `diagnose` bench: the same diagnosis pipeline as
`epicycle_core::diagnose::diagnose` with a tachometer, written with numpy and scipy, on the
same record.

Usage: python3 diagnose_numpy.py INPUT.json

INPUT.json (written by benches/diagnose.rs):
    {"signal": path, "tacho": path (raw little-endian float64 files),
     "fs": Hz, "pulses_per_rev": float, "sun_per_shaft": float,
     "teeth": [Z_s, Z_p, Z_r], "planet_angles": [rad], "carrier_per_sun": float,
     "mesh_per_sun": float, "samples_per_mesh": m, "level": the kurtogram's deepest level,
     "mesh_harmonics": h, "runs": best of}

The steps, each as the Rust pipeline does it (docs/diagnose.md):
1. tachometer pulses (rise through mid-range with hysteresis, instants interpolated
   linearly) and the sun angle between them by the monotone cubic interpolant
   (scipy's PchipInterpolator, Fritsch-Carlson);
2. the record resampled on the carrier angle at Z_r m points per turn (Catmull-Rom at
   the fractional sample positions), low-passed first where the grid is coarser;
3. the carrier average, the planets' pass phase from its first mesh harmonic's
   envelope, McFadden's Hann pass windows, the planet and sun averages;
4. the fast kurtogram by an FFT filter bank (levels 0, 1, 1.6, ..., level; quintic
   tapers at the band edges; kurtosis of each band's complex envelope, the wrap-around
   guard left out), the envelope in the best band (FFT band-pass and Hilbert
   transform), resampled on the carrier angle;
5. the Hann amplitude spectra of the record, of the angle grid and of the envelope grid;
6. FM0, FM4 and NA4 of the sun and planet averages (regular part: the mesh harmonics,
   shaft orders and first sidebands).

Prints JSON: the best time (s) over `runs` calls after one warm-up, the versions, and
the values the Rust bench cross-checks (the kurtogram's best band, the order spectrum at
the first mesh order, the sun average's FM4).
"""

import json
import sys
import time

try:
    import numpy as np
    import scipy
    from scipy.interpolate import PchipInterpolator
except ImportError as e:  # the bench prints Rust's numbers alone
    print(json.dumps({"error": f"numpy/scipy not available: {e}"}))
    sys.exit(0)

TAU = 2.0 * np.pi


def tacho_revs(tacho, pulses_per_rev, sun_per_shaft):
    lo, hi = tacho.min(), tacho.max()
    mid, arm = lo + 0.5 * (hi - lo), lo + 0.4 * (hi - lo)
    a, b = tacho[:-1], tacho[1:]
    rise = np.nonzero((a < mid) & (b >= mid))[0]
    below = np.nonzero(a < arm)[0]
    edges = []
    last = -1
    for i in rise:
        # armed: the channel went below 40 % since the last pulse (or at the start)
        k = np.searchsorted(below, last + 1)
        if (k < len(below) and below[k] <= i) or (last < 0 and tacho[0] < arm):
            edges.append(i + (mid - a[i]) / (b[i] - a[i]))
            last = i
    edges = np.asarray(edges)
    revs = np.arange(len(edges)) / pulses_per_rev * sun_per_shaft
    start, stop = int(np.ceil(edges[0])), int(np.floor(edges[-1]))
    t = np.arange(start, stop + 1, dtype=float)
    return start, PchipInterpolator(edges, revs)(t)


def low_pass(x, fs, cut):
    s = np.fft.rfft(x)
    s[np.fft.rfftfreq(len(x), 1.0 / fs) > cut] = 0.0
    return np.fft.irfft(s, len(x))


def to_angle(x, revs, spr):
    n = min(len(x), len(revs))
    j0, j1 = int(np.ceil(revs[0] * spr)), int(np.floor(revs[n - 1] * spr))
    a = np.arange(j0, j1 + 1) / spr
    p = np.interp(a, revs[:n], np.arange(n, dtype=float))
    k = np.minimum(np.floor(p).astype(np.int64), n - 2)
    t = p - k
    xm1, x0, x1 = x[np.maximum(k - 1, 0)], x[k], x[k + 1]
    x2 = x[np.minimum(k + 2, n - 1)]
    v = x0 + 0.5 * t * (x1 - xm1 + t * (2 * xm1 - 5 * x0 + 4 * x1 - x2
                                        + t * (3 * (x0 - x1) + x2 - xm1)))
    return j0, v


def averages(j0, v, teeth, psis, m):
    zs, zp, zr = teeth
    spr, n = zr * m, len(psis)
    jj = j0 + np.arange(len(v))
    b = np.mod(jj, spr)
    carrier = np.bincount(b, v, spr) / np.maximum(np.bincount(b, None, spr), 1)
    # pass phase: the envelope of the first mesh harmonic's band against Gaussian bumps
    spec = np.fft.fft(carrier)
    band = np.zeros_like(spec)
    b0, b1 = max(zr // 2, 1), min(3 * zr // 2, spr // 2)
    band[b0:b1 + 1] = spec[b0:b1 + 1]
    env = np.abs(np.fft.ifft(band))
    env -= env.mean()
    width = 1.0 / (6.0 * n)
    grid = np.arange(spr) / spr
    # the correlation with the train of bumps, by FFT (circular)
    u = grid - np.round(grid)
    bump = np.exp(-0.5 * (u / width) ** 2)
    train = sum(np.roll(bump, int(round(-(psi - psis[0]) / TAU * spr))) for psi in psis)
    score = np.real(np.fft.ifft(np.fft.fft(env) * np.conj(np.fft.fft(train))))
    passp = np.argmax(score) / spr
    sun_sum, sun_w = np.zeros(zs * m), np.zeros(zs * m)
    planets = []
    half = 0.5 / n
    for psi in psis:
        centre = passp - (psi - psis[0]) / TAU
        u = grid - centre
        u -= np.round(u)
        window = np.where(np.abs(u) >= half, 0.0, np.cos(np.pi * u * n) ** 2)
        w = window[b]
        keep = w != 0.0
        wk, vk, jk = w[keep], v[keep], jj[keep]
        bp = np.mod(jk, zp * m)
        s, ws = np.bincount(bp, wk * vk, zp * m), np.bincount(bp, wk, zp * m)
        planets.append(np.where(ws > 0, s / np.where(ws > 0, ws, 1), 0.0))
        shift = int(round(zs * psi / TAU * m))
        bs = np.mod(jk - shift, zs * m)
        sun_sum += np.bincount(bs, wk * vk, zs * m)
        sun_w += np.bincount(bs, wk, zs * m)
    sun = np.where(sun_w > 0, sun_sum / np.where(sun_w > 0, sun_w, 1), 0.0)
    return carrier, sun, planets


def smooth_step(t):
    t = np.clip(t, 0.0, 1.0)
    return t ** 3 * (10 - 15 * t + 6 * t ** 2)


def kurtogram(x, fs, level):
    n = len(x)
    spec = np.fft.rfft(x - x.mean())
    spec[0] = 0.0
    if n % 2 == 0:
        spec[-1] *= 0.5
    df = fs / n
    f = np.arange(len(spec)) * df
    duration = n / fs
    levels = [(0, 1)]
    for k in range(1, level + 1):
        levels.append((k, 2 ** k))
        if k < level:
            levels.append((k + np.log2(3) - 1, 3 * 2 ** (k - 1)))
    best = (-np.inf, None)
    total = float(np.sum(np.abs(spec) ** 2))
    for lev, count in levels:
        width = 0.5 * fs / count
        delta = width / 8
        for i in range(count):
            lo, hi = i * width, (i + 1) * width
            a = max(int(np.floor((lo - delta) / df)), 0)
            z = min(int(np.ceil((hi + delta) / df)), len(spec) - 1)
            w = np.ones(z - a + 1)
            ff = f[a:z + 1]
            if i > 0:
                w *= smooth_step((ff - lo + delta) / (2 * delta))
            if i < count - 1:
                w *= 1.0 - smooth_step((ff - hi + delta) / (2 * delta))
            c = np.fft.ifft(spec[a:z + 1] * w)
            mm = len(c)
            g = int(np.ceil(6.0 / width / (duration / mm)))
            p = np.abs(c[g:mm + 1 - g]) ** 2
            if len(p) == 0:
                continue
            e2 = p.mean()
            kurt = (p * p).mean() / e2 ** 2 - 2 if e2 * len(p) > 1e-24 * total else 0.0
            if kurt > best[0]:
                best = (kurt, (lev, lo, hi))
    return best


def envelope(x, fs, lo, hi):
    n = len(x)
    s = np.fft.rfft(x)
    f = np.fft.rfftfreq(n, 1.0 / fs)
    s[(f < lo) | (f > hi)] = 0.0
    filtered = np.fft.irfft(s, n)
    h = np.fft.irfft(-1j * s, n)
    return np.hypot(filtered, h)


def hann_spectrum(x):
    n = len(x)
    w = 0.5 * (1 - np.cos(TAU * np.arange(n) / n))
    a = np.abs(np.fft.rfft(x * w)) / w.sum()
    a[1:] *= 2
    if n % 2 == 0:
        a[-1] /= 2
    return a


def indicators(avg, mesh_order, harmonics):
    spec = np.fft.rfft(avg)
    regular = np.zeros_like(spec)
    for k in range(1, harmonics + 1):
        for o in (k * mesh_order - 1, k * mesh_order, k * mesh_order + 1):
            if 0 <= o < len(spec):
                regular[o] = spec[o]
    regular[1] = spec[1]
    reg = np.fft.irfft(regular, len(avg))
    diff = avg - reg
    d = diff - diff.mean()
    fm0 = (avg.max() - avg.min()) / np.sum(np.abs(regular))
    fm4 = len(d) * np.sum(d ** 4) / np.sum(d ** 2) ** 2
    return fm0, fm4


def diagnose(inp, x, tacho):
    fs = inp["fs"]
    zs, zp, zr = inp["teeth"]
    psis = np.asarray(inp["planet_angles"])
    m = inp["samples_per_mesh"]
    start, sun_revs = tacho_revs(tacho, inp["pulses_per_rev"], inp["sun_per_shaft"])
    xs = x[start:start + len(sun_revs)]
    carrier_revs = sun_revs * inp["carrier_per_sun"]
    sun_hz_lo = np.min(np.diff(sun_revs)) * fs
    fm_lo = sun_hz_lo * inp["mesh_per_sun"]
    spr = zr * m
    inp_x = low_pass(xs, fs, 0.45 * m * fm_lo) if m * fm_lo < fs else xs
    j0, grid = to_angle(inp_x, carrier_revs, spr)
    carrier, sun, planets = averages(j0, grid, (zs, zp, zr), psis, m)
    kurt, (lev, lo, hi) = kurtogram(xs, fs, inp["level"])
    df = fs / len(xs)
    env = envelope(xs, fs, max(lo, 2 * df), min(hi, 0.5 * fs - 2 * df))
    env -= env.mean()
    _, env_grid = to_angle(env, carrier_revs, spr)
    spectrum = hann_spectrum(xs)
    order = hann_spectrum(grid)
    env_order = hann_spectrum(env_grid)
    h = inp["mesh_harmonics"]
    ind = [indicators(sun, zs, h)] + [indicators(p, zp, h) for p in planets]
    # the order spectrum at the first mesh order (Z_r per carrier turn)
    resolution = spr / len(grid)
    mesh_bin = int(round(zr / resolution))
    return {
        "band": [lev, lo, hi],
        "kurtosis": kurt,
        "mesh_order_amplitude": float(order[mesh_bin]),
        "sun_fm4": float(ind[0][1]),
        "spectra": [len(spectrum), len(order), len(env_order)],
    }


def main():
    inp = json.load(open(sys.argv[1]))
    x = np.fromfile(inp["signal"], dtype="<f8")
    tacho = np.fromfile(inp["tacho"], dtype="<f8")
    out = diagnose(inp, x, tacho)
    best = np.inf
    for _ in range(inp["runs"]):
        t = time.perf_counter()
        out = diagnose(inp, x, tacho)
        best = min(best, time.perf_counter() - t)
    out.update({
        "seconds": best,
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "scipy": scipy.__version__,
    })
    print(json.dumps(out))


if __name__ == "__main__":
    main()
