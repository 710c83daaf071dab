"""Shared fixtures: the `epicycle` command-line binary the package is compared with.

The driver (crates/epicycle-cli/tests/python.rs) names it in EPICYCLE_BIN. Without it
(`maturin develop` then `pytest python/tests`), the newest binary of the repository's
build folders is taken (CARGO_TARGET_DIR, then target/, release or debug), and when
there is none it is built with `cargo build -p epicycle-cli`.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path
from typing import List

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXE = "epicycle.exe" if os.name == "nt" else "epicycle"


def _candidates() -> List[Path]:
    bases = []
    if os.environ.get("CARGO_TARGET_DIR"):
        bases.append(Path(os.environ["CARGO_TARGET_DIR"]))
    bases.append(ROOT / "target")
    return [b / profile / EXE for b in bases for profile in ("release", "debug")]


def find_cli() -> Path:
    """The `epicycle` binary: EPICYCLE_BIN, else the newest one built, else built now."""
    named = os.environ.get("EPICYCLE_BIN")
    if named:
        if not Path(named).is_file():
            pytest.fail(f"EPICYCLE_BIN={named} is not a file (it must name the epicycle binary)")
        return Path(named)
    found = [p for p in _candidates() if p.is_file()]
    if found:
        return max(found, key=lambda p: p.stat().st_mtime)
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.fail(
            "no epicycle binary: set EPICYCLE_BIN, or build one with "
            "`cargo build -p epicycle-cli` (cargo is not on PATH)"
        )
    out = subprocess.run(
        [cargo, "build", "-p", "epicycle-cli", "--message-format", "json"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    if out.returncode != 0:
        pytest.fail(f"cargo build -p epicycle-cli failed:\n{out.stderr[-3000:]}")
    for line in out.stdout.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg.get("executable"):
            if Path(msg["executable"]).name == EXE:
                return Path(msg["executable"])
    pytest.fail("cargo build -p epicycle-cli built no epicycle binary")
    raise AssertionError("unreachable")


@pytest.fixture(scope="session")
def cli() -> str:
    """The `epicycle` binary, whose output the package must reproduce."""
    return str(find_cli())
