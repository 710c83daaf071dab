"""A small typed use of the package: `mypy --strict` checks it against the stubs and
annotations (test_stubs_type_check_with_mypy_strict), then it runs."""

from __future__ import annotations

import json

import numpy as np
from numpy.typing import NDArray

import epicycle


def main() -> None:
    g: epicycle.Gearbox = epicycle.example("paper")
    modes: epicycle.Modes = g.modes()
    f: NDArray[np.float64] = modes.frequencies_hz
    shapes: NDArray[np.float64] = modes.shapes
    mass: NDArray[np.float64] = g.matrices()["mass"]
    print(float(np.max(np.abs(shapes.T @ mass @ shapes - np.eye(g.dof)))), f.shape)
    r: epicycle.Resonances = g.resonances(response_points=10)
    s: epicycle.StabilityMap = g.stability(np.array([1000.0, 2000.0]), [0.0, 0.1])
    q: epicycle.Frequencies = g.frequencies(speed="1500 rpm", harmonics=3)
    sim: epicycle.Simulation = g.simulate(speed="1500 rpm", duration="0.01 s", sample_rate=10_000)
    freq, amp = sim.spectrum()
    print(len(r.kind), s.unstable.shape, q.speeds["mesh_hz"], freq.shape, amp.shape)
    print(json.dumps(modes.to_dict())[:40])
    hz: NDArray[np.float64] = g.replace(sun={"teeth": 25}).natural_frequencies()
    peaks: epicycle.Peaks = sim.peaks(3)
    psd_f, psd = epicycle.welch(sim.acceleration, sim.sample_rate, segment=64)
    k: epicycle.MeshStiffness = g.mesh_stiffness(samples=5)
    print(hz.shape, peaks.at.shape, psd_f.shape, psd.shape, k.meshes[:1], modes.axis_inertia_kg_m2)
    try:
        epicycle.Gearbox(pressure_angle="20 deg")
    except epicycle.InputError as e:
        paths: list[str] = [p for p, _, _ in e.errors]
        first: str = e.field
        print(paths[:3], first, e.rule)


if __name__ == "__main__":
    main()
