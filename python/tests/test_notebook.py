"""A newcomer's package (issue "A codebase and a package that newcomers can live in"):
file fields and `replace`, short reprs and notebook tables, `to_dataframe`, units in
`help()`, the command line's key names, progress and Ctrl-C, the natural frequencies
alone, and what the command line has (peaks, Welch, spectrogram, order spectrum, mesh
stiffness, equations, report)."""

from __future__ import annotations

import csv
import io
import json
import os
import pydoc
import signal
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path
from typing import Any, Dict, List

import numpy as np
import pytest

import epicycle
from epicycle import Gearbox, InputError

SHORT: Dict[str, Any] = {"speed": "1500 rpm", "duration": "0.05 s", "sample_rate": "10 kHz"}


def run(cli: str, *args: str) -> str:
    out = subprocess.run([cli, *args], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out.stdout


# --- 1. file fields and replace -------------------------------------------------------


@pytest.mark.parametrize("name", list(epicycle.examples()))
def test_to_dict_round_trips_every_example(name: str) -> None:
    g = epicycle.example(name)
    fields = g.to_dict()
    json.dumps(fields)
    assert Gearbox(**fields) == g
    # With a model override too (it is one of the fields).
    t = epicycle.example(name, model="torsional")
    assert t.to_dict()["model"] == "torsional"
    assert Gearbox(**t.to_dict()) == t


def test_replace_changes_one_field_and_validates() -> None:
    g = epicycle.example("paper")
    g2 = g.replace(sun={"teeth": 25})
    assert g2 != g
    assert g2.to_dict()["sun"] == {**g.to_dict()["sun"], "teeth": 25}
    assert g2.to_si_dict()["sun"]["mass"] == g.to_si_dict()["sun"]["mass"]
    assert g2.to_si_dict()["sun"]["teeth"] == 25
    assert g.to_si_dict()["sun"]["teeth"] == 23  # the original is unchanged
    assert g.replace(model="torsional").model == "torsional"
    assert g.replace() == g
    with pytest.raises(InputError) as info:
        g.replace(sun={"teeth": -3})
    assert info.value.field == "sun.teeth" and "-3" in info.value.value
    # None removes a field: its default applies.
    assert g.replace(damping_ratio=0.05).replace(damping_ratio=None).to_si_dict()[
        "damping_ratio"
    ] == g.to_si_dict()["damping_ratio"]


# --- 2. repr, notebook tables, data frames, help -----------------------------------


def results() -> Dict[str, Any]:
    g = epicycle.example("paper")
    f = g.frequencies(speed="1500 rpm")
    return {
        "gearbox": g,
        "modes": g.modes(),
        "resonances": g.resonances(response_points=20),
        "stability": g.stability([1000.0, 2000.0, 3000.0], [0.0, 0.1]),
        "frequencies": f,
        "campbell": f.campbell,
        "simulation": g.simulate(**SHORT),
        "stiffness": g.mesh_stiffness(),
    }


def test_reprs_are_one_short_line_and_tables_are_html() -> None:
    for name, r in results().items():
        text = repr(r)
        assert "\n" not in text and len(text) < 160 and text.startswith("<"), (name, text)
        html = r._repr_html_()
        assert html.startswith("<table>") and "</table>" in html, name
    m = epicycle.example("paper").modes()
    assert repr(m) == "<Modes: 11 modes, 0.0-4056.8 Hz, model paper>"
    html = epicycle.example("paper")._repr_html_()
    assert "sun.pitch_radius" in html and "kg m^2" in html and "N/m" in html


def test_help_shows_each_fields_unit() -> None:
    assert "Hz" in pydoc.render_doc(epicycle.Modes.frequencies_hz)
    assert "kg m^2" in pydoc.render_doc(epicycle.Modes.axis_inertia_kg_m2)
    assert "1/s" in pydoc.render_doc(epicycle.StabilityMap.growth_rate)
    assert "m/s^2" in pydoc.render_doc(epicycle.Simulation.acceleration)
    assert "N/m" in pydoc.render_doc(epicycle.MeshStiffness.healthy_N_per_m)
    # Fields stay read-only.
    m = epicycle.example("paper").modes()
    with pytest.raises(AttributeError):
        m.model = "x"  # type: ignore[misc]


def frames() -> Dict[str, Any]:
    r = results()
    return {k: v for k, v in r.items() if k != "gearbox"}


def test_to_dataframe_without_pandas_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)  # `import pandas` raises ImportError
    for name, r in frames().items():
        with pytest.raises(ImportError, match="to_dataframe needs pandas: pip install pandas"):
            r.to_dataframe()


def test_to_dataframe_with_pandas_when_installed() -> None:
    try:
        import pandas  # type: ignore[import-untyped, unused-ignore]  # noqa: F401
    except ImportError:
        # pandas is optional; the frames' columns are checked without it below.
        pandas = None
    r = frames()
    cols = {k: v._columns() for k, v in r.items()}
    assert len(cols["modes"]["frequency_hz"]) == 11
    assert len(cols["stability"]["eps"]) == 6
    assert len(cols["simulation"]["time_s"]) == 500
    assert len(cols["frequencies"]["name"]) == len(r["frequencies"].names)
    if pandas is not None:
        df = r["modes"].to_dataframe()
        assert list(df["frequency_hz"]) == r["modes"].frequencies_hz.tolist()
        assert df.shape[0] == 11
        s = r["stability"].to_dataframe()
        assert s.shape[0] == 6 and set(s.columns) >= {"eps", "sun_rpm", "growth_rate"}
        assert r["resonances"].to_dataframe().shape[0] == len(r["resonances"].excitation_hz)
        assert r["simulation"].to_dataframe().shape[0] == 500


def test_old_names_warn_and_still_work() -> None:
    r = results()
    pairs = [
        (r["modes"], "axis_inertia", "axis_inertia_kg_m2"),
        (r["modes"], "effective_mass_sum", "effective_mass_ratio_sum"),
        (r["frequencies"], "bearing_geometry", "bearing_geometry_given"),
        (r["simulation"], "step_s", "integration_step_s"),
    ]
    for obj, old, new in pairs:
        with pytest.warns(DeprecationWarning, match=new):
            assert getattr(obj, old) == getattr(obj, new)
    with pytest.warns(DeprecationWarning):
        assert np.array_equal(r["campbell"].speed_range_rpm, r["campbell"].speed_range_sun_rpm)


# --- 3. the command line's keys --------------------------------------------------------


def keys(x: Any, path: str = "") -> set:
    """Every key path of a JSON document (list items merged)."""
    out = set()
    if isinstance(x, dict):
        for k, v in x.items():
            out.add(f"{path}.{k}")
            out |= keys(v, f"{path}.{k}")
    elif isinstance(x, list):
        for v in x:
            out |= keys(v, f"{path}[]")
    return out


def same(a: Any, b: Any) -> bool:
    if isinstance(b, (str, bool)):
        return bool(a == b)
    return bool(a == pytest.approx(b, rel=1e-9))


def scalars(doc: Dict[str, Any]) -> Dict[str, Any]:
    return {k: v for k, v in doc.items() if isinstance(v, (str, int, float, bool))}


def test_to_dict_keys_and_names_are_the_cli_json(cli: str, tmp_path: Path) -> None:
    g = epicycle.example("lin-parker-3")
    ex = ["--example", "lin-parker-3"]
    cases = [
        (g.modes(), json.loads(run(cli, "modes", *ex, "--format", "json")), set(), None),
        (
            g.resonances(),
            json.loads(run(cli, "resonances", *ex, "--format", "json")),
            {"response"},
            "analysis",
        ),
        (
            g.stability(np.linspace(1000.0, 3000.0, 3), np.linspace(0.0, 0.2, 3)),
            json.loads(run(cli, "stability", *ex, "--speed", "1000rpm..3000rpm", "--eps",
                           "0..0.2", "--grid", "3x3", "--format", "json", "--quiet")),
            set(),
            "map",
        ),
        (
            g.mesh_stiffness(),
            json.loads(run(cli, "stiffness", *ex, "--format", "json")),
            set(),
            None,
        ),
    ]
    for result, ref, extra, section in cases:
        mine = result.to_dict()
        assert keys(mine) == keys(ref) | {f".{k}" for k in extra} | {
            p for k in extra for p in keys(mine[k], f".{k}")
        }, type(result).__name__
        # Every scalar of the document is an attribute of the same name and value.
        for doc in [ref] + ([ref[section]] if section else []):
            for k, v in scalars(doc).items():
                assert same(getattr(result, k), v), (k, v)
        assert result.source == ref["source"] == "built-in example 'lin-parker-3'"
        assert result.version == ref["epicycle_version"] == epicycle.__version__
    f = g.frequencies(speed="1500 rpm")
    ref = json.loads(run(cli, "frequencies", *ex, "--speed", "1500rpm", "--format", "json"))
    assert keys(f.to_dict()) == keys(ref)
    for k, v in scalars(ref["characteristic"]).items():
        assert same(getattr(f, k), v), k
    for k, v in scalars(ref["vulnerability"]).items():
        assert same(getattr(f.campbell, k), v), k
    assert f.campbell.to_dict() == json.loads(json.dumps(ref["vulnerability"]))
    # simulate: summary.json (without the files' own entries) and the signal.
    out = tmp_path / "sim"
    run(cli, "simulate", *ex, "--speed", "1500rpm", "--duration", "0.02s", "--sample-rate",
        "30kHz", "-o", str(out), "--quiet")
    summary = json.loads((out / "summary.json").read_text())
    sim = g.simulate(speed="1500 rpm", duration="0.02 s", sample_rate="30 kHz")
    mine = sim.to_dict()
    assert set(summary) - set(mine) == {"files", "wav_full_scale_m_per_s2"}
    for k, v in scalars(summary).items():
        if k != "wav_full_scale_m_per_s2":
            assert same(getattr(sim, k), v), k
    assert mine["settings"] == summary["settings"]


# --- 4. progress and Ctrl-C ----------------------------------------------------------


def test_progress_is_called_with_fractions() -> None:
    g = epicycle.example("paper")
    seen: List[float] = []
    g.stability(np.linspace(500.0, 3000.0, 6), [0.0, 0.1], progress=seen.append)
    assert seen[0] == 0.0 and seen[-1] == 1.0
    assert all(0.0 <= a <= b <= 1.0 for a, b in zip(seen, seen[1:]))
    for call in (
        lambda p: g.simulate(**SHORT, progress=p),
        lambda p: g.resonances(response_points=10, progress=p),
        lambda p: g.frequencies(speed=1500, progress=p),
    ):
        seen = []
        call(seen.append)
        assert seen[0] == 0.0 and seen[-1] == 1.0
    # An exception raised by the callback stops the analysis and reaches the caller.
    def stop(f: float) -> None:
        if f > 0.0:
            raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        g.stability(np.linspace(500.0, 3000.0, 200), np.linspace(0.0, 0.3, 50), progress=stop)


def test_ctrl_c_interrupts_a_long_stability_map() -> None:
    child = textwrap.dedent(
        """
        import sys, time, numpy as np, epicycle
        g = epicycle.example("paper")
        print("ready", flush=True)
        start = time.monotonic()
        try:
            g.stability(np.linspace(100.0, 6000.0, 2000), np.linspace(0.0, 0.3, 2000))
        except KeyboardInterrupt:
            print("interrupted", time.monotonic() - start, flush=True)
            sys.exit(0)
        print("finished", time.monotonic() - start, flush=True)
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", child], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "ready"
    import time

    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0, out
    word, seconds = out.split()
    assert word == "interrupted"
    # Half a second of work, then the interrupt within a poll step (50 ms) or a grid
    # point: well under 1.5 s in all.
    assert float(seconds) < 1.5, seconds


# --- 5. the natural frequencies alone --------------------------------------------------


@pytest.mark.parametrize("name", list(epicycle.examples()))
def test_natural_frequencies_are_the_modes(name: str) -> None:
    g = epicycle.example(name)
    hz = g.natural_frequencies()
    ref = g.modes().frequencies_hz
    assert hz.shape == ref.shape and hz.dtype == np.float64
    assert np.allclose(hz, ref, rtol=1e-9, atol=1e-9 * float(ref.max()))
    assert np.array_equal(hz == 0.0, ref == 0.0)
    assert np.array_equal(g.natural_frequencies(), hz)  # cached matrices, same numbers


# --- 6. what the command line has ------------------------------------------------------


def test_peaks_welch_and_spectrogram_equal_the_cli(cli: str, tmp_path: Path) -> None:
    g = epicycle.example("paper")
    out = tmp_path / "sim"
    run(cli, "simulate", "--speed", "1500rpm", "--duration", "0.05s", "--sample-rate", "10kHz",
        "--peaks", "8", "-o", str(out), "--quiet")
    sim = g.simulate(**SHORT)
    peaks = sim.peaks(8)
    assert len(peaks.at) == 8
    ref = (out / "peaks.csv").read_text()
    assert peaks.csv.splitlines()[1:] == ref.splitlines()[1:]  # line 1: the provenance
    rows = list(csv.reader(io.StringIO(ref), delimiter=","))
    assert rows  # the CSV has rows
    freq, psd = sim.welch()
    table = np.loadtxt(out / "welch.csv", delimiter=",", comments="#", skiprows=2)
    assert np.allclose(freq, table[:, 0], rtol=1e-6) and np.allclose(psd, table[:, 1], rtol=1e-5)
    t, f, a = sim.spectrogram()
    assert a.shape == (len(t), len(f))
    # A module function takes any signal.
    x = np.sin(2 * np.pi * 1000.0 * np.arange(4096) / 8192.0)
    fw, pw = epicycle.welch(x, 8192.0, segment=1024)
    assert abs(fw[np.argmax(pw)] - 1000.0) < 8.0 + 1e-9
    with pytest.raises(InputError) as info:
        epicycle.welch(x, 8192.0, segment=10_000, overlap=1.5)
    assert [p for p, _, _ in info.value.errors] == ["segment", "overlap"]


def test_order_spectrum_of_a_run_up(cli: str, tmp_path: Path) -> None:
    g = epicycle.example("paper")
    sim = g.simulate(run_up=(500, 3000), duration="0.2 s", sample_rate="10 kHz")
    assert sim.run_up
    order, amp = sim.order_spectrum()
    assert order.shape == amp.shape and np.all(np.isfinite(amp))
    out = tmp_path / "sim"
    run(cli, "simulate", "--run-up", "500rpm..3000rpm", "--duration", "0.2s", "--sample-rate",
        "10kHz", "--peaks", "5", "-o", str(out), "--quiet")
    table = np.loadtxt(out / "order_spectrum.csv", delimiter=",", comments="#", skiprows=2)
    assert np.allclose(order, table[:, 0], rtol=1e-6, atol=1e-6)
    assert np.allclose(amp, table[:, 1], rtol=1e-5, atol=1e-9 * float(amp.max()))
    assert sim.peaks(5).csv.splitlines()[1:] == (out / "peaks.csv").read_text().splitlines()[1:]
    with pytest.raises(InputError) as info:
        epicycle.order_spectrum([1.0, 2.0], 10.0, [0.0])
    assert info.value.field == "shaft_revolutions"


def test_mesh_stiffness_and_equations_equal_the_cli(cli: str) -> None:
    g = epicycle.example("paper")
    k = g.mesh_stiffness(samples=10)
    ref = json.loads(run(cli, "stiffness", "--samples", "10", "--format", "json"))
    assert k.to_dict() == ref
    assert k.healthy_N_per_m.shape == (len(k.meshes), len(k.tau_mesh_periods))
    assert g.equations() == json.loads(run(cli, "equations", "--format", "json"))
    with pytest.raises(InputError) as info:
        g.mesh_stiffness(samples=0)
    assert info.value.field == "samples"


def test_report_writes_the_clis_files(cli: str, tmp_path: Path) -> None:
    g = epicycle.example("paper")
    page = g.report(tmp_path / "py", grid=(4, 3), duration="0.05 s")
    assert Path(page) == tmp_path / "py" / "report.html"
    run(cli, "report", "--grid", "4x3", "--duration", "0.05s", "-o", str(tmp_path / "cli"),
        "--quiet")
    mine = sorted(p.name for p in (tmp_path / "py" / "figures").iterdir())
    ref = sorted(p.name for p in (tmp_path / "cli" / "figures").iterdir())
    assert mine == ref and len(mine) > 4
    assert "<html" in Path(page).read_text().lower()
    with pytest.raises(InputError) as info:
        g.report(tmp_path / "bad", grid=(1, 3))
    assert info.value.field == "grid[0]"
