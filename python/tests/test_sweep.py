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
        seen: list = []
        remote = epicycle.sweep(TOLERANCE, tmp_path / "dask", client=client, progress=seen.append)
    assert seen[0] == 0.0 and seen[-1] == 1.0 and len(seen) == 4 and seen == sorted(seen)
    assert remote.engine == "dask" and remote.computed == 240 and remote.failed == 0
    a, b = rows(tmp_path / "local"), rows(tmp_path / "dask")
    assert a.num_rows == 240 and a.equals(b)
    # The same files, one per task.
    names = lambda d: sorted(p.name for p in d.glob("part-*.parquet"))  # noqa: E731
    assert names(tmp_path / "local") == names(tmp_path / "dask") and len(names(tmp_path / "dask")) == 3


def test_restart_skips_written_parts(tmp_path: Path) -> None:
    out = tmp_path / "run"
    seen: list = []
    first = epicycle.sweep(TOLERANCE, out, progress=seen.append)
    assert seen == [0.0, 80 / 240, 160 / 240, 1.0]
    parts = sorted(out.glob("part-*.parquet"))
    kept = parts[0].stat().st_mtime_ns
    parts[1].unlink()
    seen.clear()
    again = epicycle.sweep(TOLERANCE, out, progress=seen.append)
    assert (again.computed, again.skipped) == (80, 160)
    assert seen == [160 / 240, 1.0]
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


DATASET = ROOT / "examples" / "studies" / "fault_dataset.toml"


def test_fault_dataset_is_labelled_deterministic_and_equals_simulate(tmp_path: Path, cli: Path) -> None:
    import numpy as np

    local = epicycle.sweep(DATASET, tmp_path / "local")
    assert (local.variants, local.failed) == (96, 0)
    t = rows(tmp_path / "local")
    faults = t.column("simulation.faults").to_pylist()
    labels = list(zip(t.column("label.component").to_pylist(), t.column("label.fault").to_pylist(),
                      t.column("label.size").to_pylist(), t.column("label.planet").to_pylist()))
    expected = {
        "none": ("none", "healthy", 0.0, None),
        "sun-tooth:depth=0.1": ("sun", "tooth", 0.1, None),
        "sun-tooth:depth=0.3": ("sun", "tooth", 0.3, None),
        "planet-tooth:planet=2,depth=0.3": ("planet", "tooth", 0.3, 2),
        "ring-tooth:depth=0.3": ("ring", "tooth", 0.3, None),
    }
    for f, lab in zip(faults, labels):
        if f in expected:
            assert lab == expected[f], (f, lab)
        else:
            assert f == "bearing-outer:planet=1" and lab[:2] == ("planet-bearing", "bearing-outer") and lab[3] == 1
    # Every record has its own noise seed, and one file.
    seeds = t.column("signal.seed").to_pylist()
    assert len(set(seeds)) == 96 and min(seeds) >= 0
    files = t.column("signal.file").to_pylist()
    assert all((tmp_path / "local" / f).is_file() for f in files)

    # The same dataset from two Dask workers: the same index and the same bytes.
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        epicycle.sweep(DATASET, tmp_path / "dask", client=client)
    assert rows(tmp_path / "dask").equals(t)
    for f in files:
        assert (tmp_path / "dask" / f).read_bytes() == (tmp_path / "local" / f).read_bytes()

    # A record is `epicycle simulate` of its variant with its seed (an independent route:
    # the gearbox file's fields given as flags instead of set in its tree).
    r = t.slice(40, 1).to_pylist()[0]
    x = np.load(tmp_path / "local" / r["signal.file"])
    assert x.shape == (r["signal.samples"],) and x.dtype == np.float64
    out = tmp_path / "sim"
    proc = subprocess.run(
        [str(cli), "simulate", str(ROOT / "examples" / "paper.toml"), "--quiet", "-o", str(out),
         "--speed", f'{r["operating.speed"]}rpm', "--torque", f'{r["simulation.torque"]} N m',
         "--snr", str(r["simulation.snr_db"]), "--sensor-angle", f'{r["simulation.sensor_angle"]} deg',
         "--duration", "0.25s", "--sample-rate", "25.6kHz", "--seed", str(r["signal.seed"]),
         *([] if r["simulation.faults"] == "none" else ["--fault", r["simulation.faults"]])],
        capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    lines = [l for l in (out / "signal.csv").read_text().splitlines() if not l.startswith("#")]
    col = lines[0].split(",").index("acceleration_m_per_s2")
    y = np.array([float(l.split(",")[col]) for l in lines[1:]])
    assert y.shape == x.shape
    assert np.max(np.abs(x - y)) <= 1e-6 * np.max(np.abs(y)), np.max(np.abs(x - y))


def test_bad_arguments_are_input_errors_all_at_once(tmp_path: Path) -> None:
    with pytest.raises(epicycle.InputError) as e:
        epicycle.sweep(123, None, client=object(), force="yes", progress=1)  # type: ignore[arg-type]
    assert sorted(p for p, _, _ in e.value.errors) == ["client", "force", "output", "progress", "study"]
    assert e.value.field == "study"
    with pytest.raises(epicycle.InputError) as e:
        epicycle.study_info(b"study.toml")  # type: ignore[arg-type]
    assert e.value.field == "study"
    # A folder is no study file; a missing one is the operating system's error.
    with pytest.raises(epicycle.InputError):
        epicycle.sweep(tmp_path, tmp_path / "out")
    with pytest.raises(FileNotFoundError):
        epicycle.sweep(tmp_path / "missing.toml", tmp_path / "out")
