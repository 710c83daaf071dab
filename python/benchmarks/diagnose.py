"""Benchmark: Gearbox.diagnose() on 60 s at 51.2 kHz (3,072,000 samples) from Python,
the call overhead included, against the same tachometer pipeline written in numpy/scipy
(crates/epicycle-core/benches/diagnose_numpy.py) on the same record, in the same process.
The record is epicycle's simulated paper gearbox at 1500 rpm with a damaged sun tooth and
20 dB of noise, as in `cargo bench -p epicycle-core --bench diagnose`. Prints the best of
RUNS calls after a warm-up, and the ratio; not a test.

    python python/benchmarks/diagnose.py
"""

from __future__ import annotations

import importlib.util
import pathlib
import tempfile
import time
from typing import Callable

import numpy as np

import epicycle

RUNS = 5


def best(f: Callable[[], object]) -> float:
    """The best of RUNS calls after one warm-up, seconds."""
    f()
    times = []
    for _ in range(RUNS):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def numpy_pipeline() -> object:
    path = (
        pathlib.Path(__file__).resolve().parents[2]
        / "crates"
        / "epicycle-core"
        / "benches"
        / "diagnose_numpy.py"
    )
    spec = importlib.util.spec_from_file_location("diagnose_numpy", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main() -> None:
    g = epicycle.example("paper")
    sim = g.simulate(
        speed="1500rpm",
        duration="60s",
        sample_rate="51.2kHz",
        faults="sun-tooth:depth=0.3",
        snr_db=20,
    )
    x = np.asarray(sim.acceleration)
    tacho = np.where(np.mod(sim.sun_revolutions, 1.0) < 0.1, 1.0, 0.0)
    fs = float(sim.sample_rate)
    rust = best(lambda: g.diagnose(x, fs, tacho=tacho))
    exact = best(lambda: g.diagnose(x, fs, speed="1500rpm", exact_speed=True))
    print(f"epicycle from Python, {len(x)} samples: tachometer {rust:.3f} s, exact speed {exact:.3f} s")
    try:
        module = numpy_pipeline()
    except ImportError as e:
        print(f"numpy/scipy reference not measured: {e}")
        return
    # The pipeline's parameters as the library derives them: the teeth and planet angles
    # of the gearbox, m samples per mesh cycle (the grid at least as fine as the time
    # samples, even), the kurtogram's deepest level (bands at least twice the mesh
    # frequency wide, at most 8).
    si = g.to_si_dict()
    zs, zp, zr = si["sun"]["teeth"], si["planet"]["teeth"], si["ring"]["teeth"]
    carrier_per_sun = zs / (zs + zr)
    mesh_per_sun = zr * carrier_per_sun
    fm = 25.0 * mesh_per_sun
    m = int(np.ceil(fs / fm))
    m += m % 2
    level = min(8, int(np.floor(np.log2(len(x) / 128))))
    while level > 1 and 0.5 * fs / 2**level < 2 * fm:
        level -= 1
    with tempfile.TemporaryDirectory() as tmp:
        sig, tac = pathlib.Path(tmp) / "x.f64", pathlib.Path(tmp) / "t.f64"
        x.astype("<f8").tofile(sig)
        tacho.astype("<f8").tofile(tac)
        inp = {
            "signal": str(sig),
            "tacho": str(tac),
            "fs": fs,
            "pulses_per_rev": 1.0,
            "sun_per_shaft": 1.0,
            "teeth": [zs, zp, zr],
            "planet_angles": si["planet_angles"],
            "carrier_per_sun": carrier_per_sun,
            "mesh_per_sun": mesh_per_sun,
            "samples_per_mesh": m,
            "level": level,
            "mesh_harmonics": 3,
            "runs": RUNS,
        }
        xs = np.fromfile(sig, dtype="<f8")
        ts = np.fromfile(tac, dtype="<f8")
        ref = best(lambda: module.diagnose(inp, xs, ts))  # type: ignore[attr-defined]
    print(f"numpy/scipy, the same pipeline with the tachometer: {ref:.3f} s; epicycle {ref / rust:.1f}x faster")


if __name__ == "__main__":
    main()
