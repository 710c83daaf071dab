"""Parameter studies from Python: the local run equals the command line's, a Dask
LocalCluster with two worker processes writes the same rows, a restarted study skips
what is written, and a bad study file raises InputError with every error."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

import epicycle

# A missing pyarrow or dask.distributed fails these tests (.ci/run installs both).
import distributed
import pyarrow.dataset as ds

ROOT = Path(__file__).resolve().parents[2]
TOLERANCE = ROOT / "examples" / "studies" / "tolerance.toml"


def rows(folder: Path):
    return ds.dataset(str(folder), format="parquet").to_table().sort_by("variant")


def test_local_sweep_equals_the_command_line(tmp_path: Path, cli: Path) -> None:
    s = epicycle.sweep(TOLERANCE, tmp_path / "py")
    assert (s.variants, s.computed, s.skipped, s.failed, s.engine) == (240, 240, 0, 0, "local")
    assert s.files == 3 and s.manifest["variants"] == 240
    proc = subprocess.run([str(cli), "sweep", str(TOLERANCE), "-o", str(tmp_path / "cli"), "--quiet"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    a, b = rows(tmp_path / "py"), rows(tmp_path / "cli")
    assert a.num_rows == 240 and a.equals(b)
    assert set(a.column("status").to_pylist()) == {"ok"}
    # Provenance in every row.
    assert set(a.column("study_hash").to_pylist()) == {s.manifest["study_hash"]}
    assert set(a.column("epicycle_version").to_pylist()) == {epicycle.__version__}
    # The grid columns are in the units the study writes them in.
    assert sorted(set(a.column("operating.speed").to_pylist())) == [1500.0, 3000.0]


def test_dask_local_cluster_writes_the_same_rows(tmp_path: Path) -> None:
    local = epicycle.sweep(TOLERANCE, tmp_path / "local")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        remote = epicycle.sweep(TOLERANCE, tmp_path / "dask", client=client)
    assert remote.engine == "dask" and remote.computed == 240 and remote.failed == 0
    a, b = rows(tmp_path / "local"), rows(tmp_path / "dask")
    assert a.num_rows == 240 and a.equals(b)
    # The same files, one per task.
    names = lambda d: sorted(p.name for p in d.glob("part-*.parquet"))  # noqa: E731
    assert names(tmp_path / "local") == names(tmp_path / "dask") and len(names(tmp_path / "dask")) == 3


def test_restart_skips_written_parts(tmp_path: Path) -> None:
    out = tmp_path / "run"
    first = epicycle.sweep(TOLERANCE, out)
    parts = sorted(out.glob("part-*.parquet"))
    kept = parts[0].stat().st_mtime_ns
    parts[1].unlink()
    again = epicycle.sweep(TOLERANCE, out)
    assert (again.computed, again.skipped) == (80, 160)
    assert parts[0].stat().st_mtime_ns == kept
    whole = epicycle.sweep(TOLERANCE, tmp_path / "whole")
    assert rows(out).num_rows == first.variants and rows(out).equals(rows(tmp_path / "whole"))
    assert whole.computed == 240


def test_bad_study_raises_input_error_with_every_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(
        'schema_version = 1\nexample = "paper"\nsamples = 5\ncolour = "red"\n'
        '[[vary]]\nfield = "mesh.sun_planett"\nvalues = ["1e8 N/m"]\n'
        '[[vary]]\nfield = "planet.mass"\nuniform = { low = "2 kg", high = "1 kg" }\n'
        "[analyses]\nmodes = true\nfrequencies = true\n"
    )
    with pytest.raises(epicycle.InputError) as e:
        epicycle.sweep(bad, tmp_path / "out")
    paths = [p for p, _, _ in e.value.errors]
    assert "colour" in paths and "vary[0].field" in paths and "vary[1].uniform" in paths
    assert "analyses.frequencies" in paths
    assert not (tmp_path / "out").exists()


def test_another_study_in_the_folder_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "out"
    epicycle.sweep(TOLERANCE, out)
    other = tmp_path / "other.toml"
    other.write_text('schema_version = 1\nexample = "paper"\n[[vary]]\nfield = "planet.mass"\n'
                     'values = ["1 kg", "2 kg"]\n[analyses]\nmodes = true\n')
    with pytest.raises(epicycle.InputError) as e:
        epicycle.sweep(other, out)
    assert e.value.field == "output"
    s = epicycle.sweep(other, out, force=True)
    assert s.computed == 2 and rows(out).num_rows == 2
    info = epicycle.study_info(other)
    assert info["variants"] == 2 and json.dumps(info["manifest"])
