"""Benchmark: Gearbox.natural_frequencies() against a bare generalized eigenvalue
solve on the same matrices (scipy.linalg.eigh(K, M, eigvals_only=True), or numpy's
eigvalsh on the Cholesky-reduced problem when scipy is missing), timed from Python with
the call overhead included. Prints the ratio; not a test.

    python python/benchmarks/natural_frequencies.py [example ...]
"""

from __future__ import annotations

import sys
import timeit
from typing import Callable

import numpy as np

import epicycle


def reference(k: np.ndarray, m: np.ndarray) -> "tuple[str, Callable[[], object]]":
    try:
        import scipy.linalg  # type: ignore[import-untyped, unused-ignore]

        return "scipy.linalg.eigh(K, M, eigvals_only=True)", lambda: scipy.linalg.eigh(
            k, m, eigvals_only=True
        )
    except ImportError:

        def reduced() -> object:
            lower = np.linalg.cholesky(m)
            x = np.linalg.solve(lower, k)
            c = np.linalg.solve(lower, x.T)
            return np.linalg.eigvalsh(c)

        return "numpy eigvalsh of L^-1 K L^-T (scipy missing)", reduced


def best(f: Callable[[], object], number: int) -> float:
    """The best of 7 runs of `number` calls, seconds per call."""
    return min(timeit.repeat(f, number=number, repeat=7)) / number


def main() -> None:
    names = sys.argv[1:] or list(epicycle.examples())
    for name in names:
        g = epicycle.example(name)
        mats = g.matrices()
        k, m = mats["stiffness"], mats["mass"]
        what, ref = reference(k, m)
        g.natural_frequencies()  # builds the cached matrices once
        mine = best(g.natural_frequencies, 2000)
        theirs = best(ref, 2000)
        print(
            f"{name:14s} dof {g.dof:3d}: natural_frequencies {mine * 1e6:7.2f} us, "
            f"{what} {theirs * 1e6:7.2f} us, ratio {theirs / mine:5.2f}x"
        )


if __name__ == "__main__":
    main()
