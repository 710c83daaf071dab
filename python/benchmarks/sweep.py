"""Benchmark: a parameter study from Python, three ways, on the same variants (modal
analyses of the paper's gearbox, the sun-planet mesh stiffness drawn uniformly):

- ``epicycle.sweep(study)``: the local run (the Rust core, every core);
- ``epicycle.sweep(study, client=...)``: one Dask task per Parquet file on a
  ``LocalCluster`` of 2 worker processes (the cluster's start is not counted);
- the hand-written Python loops a user writes without it: ``Gearbox.replace`` and
  ``modes()`` (the study's analysis) or ``natural_frequencies()`` (the eigenvalues
  alone) per variant, on fewer variants, scaled.

Prints the times, the Dask path's overhead per task (its time minus the local run's,
over the number of tasks) and the loop's ratio; not a test.

    python python/benchmarks/sweep.py [variants] [rows_per_file]
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

import numpy as np

import epicycle


def main() -> None:
    variants = int(sys.argv[1]) if len(sys.argv) > 1 else 20_000
    per_file = int(sys.argv[2]) if len(sys.argv) > 2 else 500
    import distributed  # noqa: PLC0415  (only this benchmark needs it)

    with tempfile.TemporaryDirectory() as tmp:
        study = os.path.join(tmp, "study.toml")
        with open(study, "w", encoding="utf-8") as f:
            f.write(
                'schema_version = 1\nexample = "paper"\nseed = 1\n'
                f"samples = {variants}\nrows_per_file = {per_file}\n"
                '[[vary]]\nfield = "mesh.sun_planet"\n'
                'uniform = { low = "4e8 N/m", high = "6e8 N/m" }\n'
                "[analyses]\nmodes = true\n"
            )
        tasks = -(-variants // per_file)
        local = epicycle.sweep(study, os.path.join(tmp, "local"))
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                      dashboard_address=None) as cluster, \
                distributed.Client(cluster) as client:
            client.run(lambda: None)  # the workers are up
            remote = epicycle.sweep(study, os.path.join(tmp, "dask"), client=client)
        assert local.table().equals(remote.table()), "the Dask rows differ from the local rows"

        # The Python loops, on the study's own draws: the same modal analysis as the
        # study's (modes()), and the eigenvalues alone (natural_frequencies()).
        draws = local.table().column("mesh.sun_planet").to_numpy()
        loop_n = min(1000, variants)
        g = epicycle.example("paper")
        loops = {}
        for name in ("modes", "natural_frequencies"):
            t0 = time.perf_counter()
            for k in draws[:loop_n]:
                getattr(g.replace(mesh={"sun_planet": float(k)}), name)()
            loops[name] = (time.perf_counter() - t0) * variants / loop_n

    print(f"{variants} modal analyses, {tasks} files of {per_file} rows:")
    print(f"  epicycle.sweep, local:              {local.seconds:7.2f} s")
    print(f"  epicycle.sweep, Dask (2 workers):   {remote.seconds:7.2f} s  "
          f"(overhead {1e3 * (remote.seconds - local.seconds) / tasks:.1f} ms per task)")
    for name, loop_s in loops.items():
        print(f"  Python loop, Gearbox.replace + {name}() ({loop_n} scaled): {loop_s:7.2f} s  "
              f"({loop_s / local.seconds:.1f}x the local sweep)")


if __name__ == "__main__":
    main()
