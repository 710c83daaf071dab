"""Tests of the Python package `epicycle` (run by `cargo test --workspace` through
crates/epicycle-cli/tests/python.rs, which builds the wheel, installs it into a fresh
virtual environment and sets EPICYCLE_BIN to the `epicycle` binary; without it the
`cli` fixture of conftest.py finds or builds the binary)."""

from __future__ import annotations

import ast
import json
import math
import os
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any, Dict, List

import numpy as np
import pytest

import epicycle
from epicycle import AnalysisError, Gearbox, InputError

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = {
    "paper": ROOT / "examples" / "paper.toml",
    "lin-parker-3": ROOT / "examples" / "lin_parker_1999_n3.toml",
    "lin-parker-4": ROOT / "examples" / "lin_parker_1999_n4.toml",
    "lin-parker-5": ROOT / "examples" / "lin_parker_1999_n5.toml",
}
MODELS = ["paper", "paper-consistent", "planar", "torsional"]


def run_json(cli: str, *args: str) -> Any:
    out = subprocess.run([cli, *args], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def close(a: float, b: float, rel: float = 1e-9) -> bool:
    return abs(a - b) <= rel * max(abs(a), abs(b), 1.0)


# --- loading -------------------------------------------------------------------------


def test_the_installed_package_is_the_built_one() -> None:
    # Imported from the wheel (with its native module), not from the source folder.
    assert Path(epicycle._epicycle.__file__).suffix in {".so", ".pyd"}
    if os.environ.get("EPICYCLE_EXPECT_WHEEL"):
        # The driver installs the wheel; `maturin develop` links the source folder.
        assert "site-packages" in Path(epicycle.__file__).parts


def test_examples_and_files_load_the_same_gearbox() -> None:
    assert set(epicycle.examples()) == set(EXAMPLES)
    for name, path in EXAMPLES.items():
        from_example = epicycle.example(name)
        from_file = epicycle.load(path)
        assert from_example == from_file, name
        assert from_file.source == str(path)
        assert from_example.source == f"built-in example '{name}'"
        assert epicycle.loads(epicycle.example_toml(name)) == from_file
    paper = epicycle.example()
    assert (paper.model, paper.planets, paper.dof) == ("paper", 3, 11)
    assert paper.coordinates[:2] == ["phi", "psi"]
    assert len(paper.coordinates) == 11
    # Table 1 as printed is inconsistent, and says so (as `epicycle check`).
    assert any(path.startswith("ring") for path, _ in paper.warnings)


def test_model_override_validates_again() -> None:
    torsional = epicycle.example("lin-parker-3", model="torsional")
    assert torsional.model == "torsional"
    assert torsional.dof == 2 + 3
    assert epicycle.example("paper").with_model("paper-consistent").model == "paper-consistent"
    with pytest.raises(InputError) as e:
        epicycle.example("paper", model="nonsense")
    assert e.value.field == "model"
    assert "paper-consistent" in e.value.rule


def test_keyword_gearbox_equals_the_file(tmp_path: Path) -> None:
    for name, path in EXAMPLES.items():
        fields = tomllib.loads(path.read_text())
        assert Gearbox(**fields) == epicycle.load(path), name
    # Written by hand: units as strings, some values as bare SI numbers, schema_version
    # defaulted.
    g = Gearbox(
        name="Paper case study (Table 1 as printed)",
        model="paper",
        pressure_angle="20 deg",
        damping_ratio=0.01,
        sun={"teeth": 23, "pitch_radius": "22.85 mm", "mass": "309 g", "inertia": 0.39},
        planet={"teeth": 24, "pitch_radius": "23 mm", "mass": "1816 g", "inertia": 0.61},
        ring={"teeth": 73, "pitch_radius": "149 mm", "mass": "1224 g", "inertia": 6.29},
        carrier={"inertia": "3.00 kg m^2"},
        planets={"count": 3, "bearing_stiffness": 1e9},
        mesh={"sun_planet": "1e8 N/m", "ring_planet": 1e8},
    )
    assert g == epicycle.example("paper")
    assert g.source == "keyword arguments"
    # A changed field is a different gearbox.
    fields = tomllib.loads(EXAMPLES["paper"].read_text())
    fields["planets"]["bearing_stiffness"] = "2e9 N/m"
    assert Gearbox(**fields) != epicycle.example("paper")
    # None means "not given" (the default applies).
    fields = tomllib.loads(EXAMPLES["paper"].read_text())
    fields["damping_ratio"] = None
    assert Gearbox(**fields).to_si_dict()["damping_ratio"] == 0.01


def test_gearbox_to_si_dict_is_si_and_json() -> None:
    d = epicycle.example().to_si_dict()
    json.dumps(d, allow_nan=False)
    assert d["sun"]["teeth"] == 23
    assert close(d["sun"]["mass"], 0.309, 1e-12)
    assert close(d["sun"]["pitch_radius"], 0.02285, 1e-12)
    assert close(d["pressure_angle"], math.radians(20.0), 1e-12)


# --- errors --------------------------------------------------------------------------


def paper_fields() -> Dict[str, Any]:
    fields: Dict[str, Any] = tomllib.loads(EXAMPLES["paper"].read_text())
    return fields


def test_bad_keyword_fields_raise_input_error_with_every_path(tmp_path: Path) -> None:
    fields = paper_fields()
    fields["planet"]["mass"] = "-1.816 kg"
    fields["pressure_angle"] = 20  # a bare number is SI: 20 rad
    fields["sun"]["colour"] = "red"
    with pytest.raises(ValueError) as info:
        Gearbox(**fields)
    e = info.value
    assert isinstance(e, InputError)
    paths = [p for p, _, _ in e.errors]
    assert "planet.mass" in paths
    assert "pressure_angle" in paths
    assert "sun.colour" in paths
    assert e.field == e.errors[0][0]
    (value, rule) = next((v, r) for p, v, r in e.errors if p == "planet.mass")
    assert "-1.816" in value and "positive" in rule
    assert "planet.mass" in str(e)
    # The same fields in a file give the same errors (one set of rules).
    bad = tmp_path / "bad.toml"
    bad.write_text(
        EXAMPLES["paper"].read_text()
        .replace('mass = "1816 g"', 'mass = "-1.816 kg"')
        .replace('pressure_angle = "20 deg"', "pressure_angle = 20")
        .replace('teeth = 23\n', 'teeth = 23\ncolour = "red"\n')
    )
    with pytest.raises(InputError) as from_file:
        epicycle.load(bad)
    assert sorted(from_file.value.errors) == sorted(e.errors)


def test_unconvertible_values_name_their_path() -> None:
    fields = paper_fields()
    fields["sun"]["mass"] = object()
    fields["planets"]["angles"] = ["0 deg", object(), "240 deg"]
    with pytest.raises(InputError) as info:
        Gearbox(**fields)
    paths = [p for p, _, _ in info.value.errors]
    assert paths == ["sun.mass", "planets.angles[1]"]


def test_unknown_section_units_and_syntax() -> None:
    with pytest.raises(InputError) as info:
        Gearbox(**{**paper_fields(), "gearbox": {"x": 1}})
    assert info.value.field == "gearbox"
    fields = paper_fields()
    fields["sun"]["mass"] = "309 m"
    with pytest.raises(InputError) as info:
        Gearbox(**fields)
    assert info.value.field == "sun.mass"
    with pytest.raises(InputError) as info:
        epicycle.loads("schema_version = = 1")
    assert "TOML" in str(info.value)
    with pytest.raises(OSError):
        epicycle.load("/nonexistent/gearbox.toml")
    with pytest.raises(InputError) as info:
        epicycle.example("nonexistent")
    assert info.value.field == "example"


def test_analysis_error_is_a_runtime_error() -> None:
    assert issubclass(AnalysisError, RuntimeError)
    assert issubclass(InputError, ValueError)
    assert not issubclass(AnalysisError, ValueError)


# --- modes ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", list(EXAMPLES))
@pytest.mark.parametrize("model", MODELS)
def test_modes_equal_the_cli_json(cli: str, name: str, model: str) -> None:
    args = [cli, "modes", "--example", name, "--model", model, "--format", "json"]
    proc = subprocess.run(args, capture_output=True, text=True)
    if proc.returncode == 2:
        # Bad input for the CLI (e.g. the paper's Table 1 has no carrier mass for the
        # planar model): an InputError naming the same field here.
        with pytest.raises(InputError) as info:
            epicycle.example(name, model=model)
        assert info.value.errors and all(p in proc.stderr for p, _, _ in info.value.errors)
        return
    assert proc.returncode == 0, proc.stderr
    ref = json.loads(proc.stdout)
    m = epicycle.example(name, model=model).modes()
    assert m.model == ref["model"] == model
    assert len(m.frequencies_hz) == len(ref["modes"])
    for k, r in enumerate(ref["modes"]):
        assert close(m.frequencies_hz[k], r["frequency_hz"]), (k, m.frequencies_hz[k], r)
        assert m.classes[k] == r["class"]
        assert m.multiplicity[k] == r["multiplicity"]
        assert close(m.participation_factors[k], r["participation_factor_sqrt_kg_m"], 1e-6)
    assert m.rigid_body_modes == ref["rigid_body_modes"]
    assert m.coordinates == [c["name"] for c in ref["coordinates"]]


@pytest.mark.parametrize("name", ["paper", "lin-parker-3", "lin-parker-5"])
def test_carrier_speed_modes_equal_the_cli_json(cli: str, name: str) -> None:
    args = [cli, "modes", "--example", name, "--carrier-speed", "20000rpm", "--format", "json"]
    proc = subprocess.run(args, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    ref = json.loads(proc.stdout)
    m = epicycle.example(name).carrier_speed_modes("20000 rpm")
    assert m.to_dict() == json.loads(json.dumps(ref))
    assert len(m.frequencies_hz) == len(ref["modes"])
    for k, r in enumerate(ref["modes"]):
        assert close(m.frequencies_hz[k], r["frequency_hz"]), (k, r)
        assert m.motions[k] == r["motion"] and m.classes[k] == r["class"]
    assert m.stable == ref["stable"]
    # At rest the carrier-frame modes are the modal analysis; either sense gives the same.
    rest = epicycle.example(name).carrier_speed_modes(0)
    assert np.allclose(rest.frequencies_hz, epicycle.example(name).modes().frequencies_hz, rtol=1e-9, atol=1e-9)
    assert m.to_dataframe is not None and len(m.unstable_ranges) == len(ref["critical_speeds"]["unstable_ranges"])


def test_load_sharing_equals_the_cli_json(cli: str) -> None:
    args = [cli, "load-sharing", "--example", "lin-parker-4", "--torque", "500Nm",
            "--pin-error", "1:tangential=30um", "--pin-error", "3:radial=-10um",
            "--tolerance", "20um", "--samples", "300", "--seed", "5", "--format", "json"]
    proc = subprocess.run(args, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    ref = json.loads(proc.stdout)
    r = epicycle.example("lin-parker-4").load_sharing(
        "500 N m", ["1:tangential=30um", "3:radial=-10um"], "20 um", 300, 5
    )
    assert r.to_dict() == json.loads(json.dumps(ref))
    assert r.k_gamma == ref["k_gamma"] > 1.0
    assert r.k_gamma_samples is not None and len(r.k_gamma_samples) == 300
    assert abs(float(np.mean(r.k_gamma_samples)) - ref["monte_carlo"]["mean"]) < 1e-12
    assert np.allclose(r.sun_planet_load_n, ref["sun_planet_load_n"], rtol=0, atol=0)
    # Without errors: equal shares; one string is one pin error.
    assert abs(epicycle.example("paper").load_sharing().k_gamma - 1.0) < 1e-10
    one = epicycle.example("paper").load_sharing(100, "2:tangential=5um")
    assert one.k_gamma > 1.0 and one.monte_carlo is None
    with pytest.raises(InputError) as info:
        epicycle.example("paper").load_sharing(-1, ["7:tangential=1um"], "1 m", 0)
    assert {p for p, _, _ in info.value.errors} >= {"torque", "pin_errors[0]", "tolerance", "samples"}


def test_load_sharing_with_runout_and_thickness_equals_the_cli_json(cli: str) -> None:
    args = [cli, "load-sharing", "--example", "lin-parker-4", "--torque", "500Nm",
            "--runout", "sun:eccentricity=10um,angle=30deg", "--runout", "2:runout=20um",
            "--tooth-thickness", "3:-15um", "--runout-tolerance", "sun=20um,planets=10um",
            "--thickness-tolerance", "30um", "--samples", "60", "--seed", "4", "--format", "json"]
    proc = subprocess.run(args, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    ref = json.loads(proc.stdout)
    r = epicycle.example("lin-parker-4").load_sharing(
        "500 N m", None, None, 60, 4, ["sun:eccentricity=10um,angle=30deg", "2:runout=20um"],
        "3:-15um", "sun=20um,planets=10um", "30 um",
    )
    assert r.to_dict() == json.loads(json.dumps(ref))
    assert r.rotation is not None and r.rotation["period_carrier_revolutions"] == 10
    assert r.k_gamma >= max(r.rotation["curve"]["k_gamma"])
    assert r.k_gamma_samples is not None and len(r.k_gamma_samples) == 60
    # Errors named together; the paper model does not translate its sun.
    with pytest.raises(InputError) as info:
        epicycle.example("paper").load_sharing(
            100, None, None, 20, 1, "sun:eccentricity=1um", "9:-1um", "sun=2um", "-1 um"
        )
    assert {p for p, _, _ in info.value.errors} >= {"tooth_thickness[0]", "thickness_tolerance"}
    with pytest.raises(InputError) as info:
        epicycle.example("paper").load_sharing(100, None, None, 20, 1, "sun:eccentricity=1um", None, "sun=2um")
    assert {p for p, _, _ in info.value.errors} == {"runout", "runout_tolerance"}


def test_response_equals_the_cli_json(cli: str) -> None:
    args = [cli, "response", "--example", "lin-parker-3", "--speed", "1000rpm..4000rpm",
            "--points", "30", "--torque", "200Nm", "--harmonics", "16", "--format", "json"]
    proc = subprocess.run(args, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    ref = json.loads(proc.stdout)
    speeds = ref["response"]["sun_rpm"]
    r = epicycle.example("lin-parker-3").response(speeds, "200 N m", 16)
    assert r.to_dict() == json.loads(json.dumps(ref))
    assert r.dynamic_factor.shape == (6, 30) and r.bearing_max_force_n.shape[1] == 30
    assert np.array_equal(r.dynamic_factor[0], ref["response"]["meshes"][0]["dynamic_factor"])
    assert r.unstable is not None and r.growth_rate is not None
    assert (r.dynamic_factor >= 1.0).all() and r.to_dataframe is not None
    # Without the stability: no growth rates; bad options are reported together.
    q = epicycle.example("paper").response([1500.0, 3000.0], stability=False)
    assert q.unstable is None and q.growth_rate is None and len(q.sun_rpm) == 2
    te = epicycle.example("paper").response([1500.0, 3000.0], stability=False, transmission_error="2 um")
    assert te.to_dict()["response"]["transmission_error_m"] == {"sun_planet": [2e-6], "ring_planet": [2e-6]}
    assert not np.array_equal(te.max_force_n, q.max_force_n)
    # Peaks at mesh harmonics 1 and 2, as the command's comma-separated list.
    ref = run_json(cli, "response", "--speed", "1500rpm..3000rpm", "--points", "2", "--no-stability",
                   "--transmission-error", "2um,0.5um", "--format", "json")
    multi = epicycle.example("paper").response(ref["response"]["sun_rpm"], stability=False,
                                               transmission_error=["2 um", "0.5 um"])
    assert multi.to_dict() == json.loads(json.dumps(ref))
    assert multi.to_dict()["response"]["transmission_error_m"]["ring_planet"] == [2e-6, 5e-7]
    assert not np.array_equal(multi.max_force_n, te.max_force_n)
    # Each kind of mesh its own, as the command's repeated flag with a kind.
    ref = run_json(cli, "response", "--speed", "1500rpm..3000rpm", "--points", "2", "--no-stability",
                   "--transmission-error", "sun-planet:2um", "--transmission-error", "ring-planet:1um,0.3um",
                   "--format", "json")
    kinds = epicycle.example("paper").response(ref["response"]["sun_rpm"], stability=False,
                                               transmission_error={"sun_planet": "2 um",
                                                                   "ring_planet": ["1 um", "0.3 um"]})
    assert kinds.to_dict() == json.loads(json.dumps(ref))
    assert not np.array_equal(kinds.max_force_n, te.max_force_n)
    # A planet with its own error, as the command's planet-N prefix.
    ref = run_json(cli, "response", "--speed", "1500rpm..3000rpm", "--points", "2", "--no-stability",
                   "--transmission-error", "2um", "--transmission-error", "planet-2/sun-planet:5um",
                   "--format", "json")
    own = epicycle.example("paper").response(ref["response"]["sun_rpm"], stability=False,
                                             transmission_error={"sun_planet": "2 um", "ring_planet": "2 um",
                                                                 "planets": [{"planet": 2, "sun_planet": "5 um"}]})
    assert own.to_dict() == json.loads(json.dumps(ref))
    assert own.to_dict()["response"]["transmission_error_m"]["planets"] == [{"planet": 2, "sun_planet": [5e-6]}]
    with pytest.raises(InputError) as info:
        epicycle.example("paper").response([1500.0], transmission_error={"planets": [{"planet": 9, "sun_planet": "1 um"},
                                                                                    {"sun_planet": "1 um"}, 3]})
    assert {p for p, _, _ in info.value.errors} == {"transmission_error.planets[2].planet",
                                                    "transmission_error.planets[3]"}
    with pytest.raises(InputError) as info:
        epicycle.example("paper").response([1500.0], transmission_error={"planet": "1 um", "ring_planet": "1 km"})
    assert {p for p, _, _ in info.value.errors} == {"transmission_error.planet", "transmission_error.ring_planet[1]"}
    with pytest.raises(InputError) as info:
        epicycle.example("paper").response([1500.0], None, 2, False, None, ["1 um", "1 km", "1 um"])
    assert {p for p, _, _ in info.value.errors} == {"transmission_error[2]", "transmission_error[3]"}
    with pytest.raises(InputError) as info:
        epicycle.example("paper").response([-1.0], -5, 0)
    assert {p for p, _, _ in info.value.errors} >= {"speeds_rpm", "torque", "harmonics"}


def test_contact_response_equals_the_cli_json(cli: str, tmp_path: Any) -> None:
    text = subprocess.run([cli, "example", "paper"], capture_output=True, text=True).stdout
    text = (text.replace("# [mesh_variation]", "[mesh_variation]").replace("# eps = 1e-3", "eps = 0.2")
            .replace("damping_ratio = 0.01", "damping_ratio = 0.02")
            .replace('# waveform = "rectangular"', 'waveform = "cosine" #', 1))
    path = tmp_path / "contact.toml"
    path.write_text(text)
    proc = subprocess.run([cli, "response", str(path), "--contact", "--speed", "190rpm..240rpm",
                           "--format", "json"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    ref = json.loads(proc.stdout)
    r = epicycle.load(str(path)).contact_response([190.0, 240.0])
    assert r.to_dict() == json.loads(json.dumps(ref))
    assert [f["sweep"] for f in r.folds] == ["up-sweep", "down-sweep"]
    assert r.separated.max() > 0.2 and len(r.stable) == len(r.sun_rpm)
    with pytest.raises(InputError) as info:
        epicycle.example("paper").contact_response([100.0], -1, 0, "-5 um", True, "-1 um")
    assert {p for p, _, _ in info.value.errors} >= {"speeds_rpm", "torque", "harmonics",
                                                    "transmission_error"}
    # With an unloaded transmission error in the contact law, as the command.
    proc = subprocess.run([cli, "response", str(path), "--contact", "--speed", "190rpm..200rpm",
                           "--transmission-error", "1um", "--no-stability", "--format", "json"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    r = epicycle.load(str(path)).contact_response([190.0, 200.0], None, None, None, False, "1 um")
    assert r.to_dict() == json.loads(json.dumps(json.loads(proc.stdout)))
    assert r.to_dict()["contact_response"]["transmission_error_m"] == {"sun_planet": [1e-6], "ring_planet": [1e-6]}
    # With planet-bearing clearance, as the command.
    proc = subprocess.run([cli, "response", str(path), "--contact", "--speed", "190rpm..195rpm",
                           "--bearing-clearance", "20um", "--no-stability", "--format", "json"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    r = epicycle.load(str(path)).contact_response([190.0, 195.0], None, None, None, False, None,
                                                  "20 um")
    assert r.to_dict() == json.loads(json.dumps(json.loads(proc.stdout)))
    assert r.to_dict()["contact_response"]["bearing_clearance_m"] == 2e-5
    assert r.bearing_force_n is not None and len(r.bearing_force_n) == len(r.sun_rpm)
    assert r.bearing_force_n.min() > 0.0 and r.bearing_free is not None
    with pytest.raises(InputError) as info:
        epicycle.example("paper").contact_response([190.0, 195.0], None, None, None, False, None,
                                                   "-1 um")
    assert "bearing_clearance" in {p for p, _, _ in info.value.errors}


def test_paper_modes_match_the_pinned_values() -> None:
    # crates/epicycle-io/tests/validation/paper_table2.rs, same tolerance.
    pinned = [
        (0.0, 1),
        (65.520131, 2),
        (76.817653, 1),
        (125.139480, 1),
        (3778.204850, 2),
        (3778.220253, 1),
        (4051.141865, 2),
        (4056.820116, 1),
    ]
    m = epicycle.example("paper").modes()
    assert len(m.distinct_frequencies_hz) == len(pinned)
    for f, (p, mult) in zip(m.distinct_frequencies_hz, pinned):
        assert abs(f - p) <= 1e-6 * max(p, 1.0)
    assert [int(n) for n in np.bincount(m.group)[1:]] == [mult for _, mult in pinned]


@pytest.mark.parametrize("name", ["paper", "lin-parker-4"])
def test_shapes_are_mass_orthonormal(name: str) -> None:
    g = epicycle.example(name)
    mats = g.matrices()
    m = g.modes()
    n = g.dof
    assert mats["mass"].shape == mats["stiffness"].shape == (n, n)
    assert m.shapes.shape == (n, n)
    assert m.frequencies_hz.shape == (n,)
    phi = m.shapes
    assert np.max(np.abs(phi.T @ mats["mass"] @ phi - np.eye(n))) < 1e-10
    k_modal = phi.T @ mats["stiffness"] @ phi
    scale = float(np.max(m.eigenvalues))
    assert np.max(np.abs(k_modal - np.diag(m.eigenvalues))) < 1e-9 * scale
    elastic = np.array([c != "rigid-body" for c in m.classes])
    assert np.allclose(np.sqrt(m.eigenvalues[elastic]) / (2 * np.pi), m.frequencies_hz[elastic])
    assert np.all(m.frequencies_hz[~elastic] == 0.0) and (~elastic).sum() == m.rigid_body_modes
    assert m.kinetic_energy_shares.shape == (n, len(m.components))
    assert np.allclose(m.kinetic_energy_shares.sum(axis=1), 1.0)
    assert math.isclose(float(m.effective_mass_ratios.sum()), 1.0, rel_tol=1e-9)
    assert m.orthonormality_error < 1e-10


# --- resonances, stability, frequencies, simulation -----------------------------------


def test_resonances_shapes_and_cli(cli: str) -> None:
    g = epicycle.example("paper")
    r = g.resonances(response_points=50)
    n, ng = len(r.excitation_hz), len(r.groups)
    assert n > 0 and ng > 0
    for a in (r.mesh_order, r.mesh_hz, r.sun_rpm, r.coupling, r.instability_half_width_hz):
        assert a.shape == (n,) and a.dtype == np.float64
    assert r.harmonic.shape == (n,) and r.realisable.shape == (n,) and r.realisable.dtype == bool
    assert r.mode_groups.shape == (n, 2) and r.mode_frequencies_hz.shape == (n, 2)
    assert r.amplitudes.shape == (n, ng)
    assert len(r.kind) == len(r.realised_for) == len(r.in_operating_range) == n
    assert r.response.amplitudes.shape == (50, len(r.response.groups))
    assert r.response.mesh_hz.shape == r.response.sun_rpm.shape == (50,)
    ref = run_json(cli, "resonances", "--format", "json")["analysis"]
    assert len(ref["resonances"]) == n
    for k, x in enumerate(ref["resonances"]):
        assert close(r.excitation_hz[k], x["excitation_hz"])
        assert bool(r.realisable[k]) == x["realisable"]
        assert r.realised_for[k] == x["realised_for"]
    assert set(r.realised_hz) == {name for name, _ in ref["realised_hz"]}
    # Default grid: the gearbox's grid_points (1200, the paper's).
    assert g.resonances().response.mesh_hz.shape == (1200,)


def test_stability_map_shapes_and_cli(cli: str) -> None:
    g = epicycle.example("paper")
    speeds = np.linspace(1000.0, 3000.0, 3)
    eps = np.array([0.0, 0.1, 0.2])
    s = g.stability(speeds, eps)
    assert s.spectral_radius.shape == s.growth_rate.shape == (3, 3)
    assert s.perturbation_growth_rate.shape == (3, 3)
    assert np.array_equal(s.sun_rpm, speeds) and np.array_equal(s.eps, eps)
    # Damped and unmodulated: stable.
    assert np.all(s.growth_rate[0] < 0.0)
    # The mesh frequency of each speed is the characteristic one.
    for rpm, mesh in zip(s.sun_rpm, s.mesh_hz):
        assert close(mesh, g.frequencies(speed=f"{rpm} rpm").speeds["mesh_hz"])
    ref = run_json(
        cli, "stability", "--speed", "1000rpm..3000rpm", "--eps", "0..0.2",
        "--grid", "3x3", "--format", "json", "--quiet",
    )["map"]
    assert np.allclose(s.spectral_radius, np.array(ref["spectral_radius"]), rtol=1e-9, atol=0)
    # Array-likes are accepted; bad grids are InputErrors.
    assert g.stability([1500.0], 0.05).growth_rate.shape == (1, 1)
    with pytest.raises(InputError) as info:
        g.stability([-5.0, 100.0], [0.0, 1.5])
    assert [p for p, _, _ in info.value.errors] == ["speeds_rpm", "eps"]
    with pytest.raises(InputError):
        g.stability(np.ones((2, 2)), [0.1])


def test_frequencies_cli_and_kinematics(cli: str) -> None:
    g = epicycle.example("paper")
    f = g.frequencies(speed="1500 rpm")
    assert f.hz.shape == f.orders.shape == (len(f.names),)
    assert len(f.kinds) == len(f.descriptions) == len(f.names)
    s = f.speeds
    # Ring fixed: the mesh frequency is Z_r times the carrier frequency, and the planet
    # pass n times it.
    assert close(s["mesh_hz"], 73 * s["carrier_hz"])
    assert close(s["planet_pass_hz"], 3 * s["carrier_hz"])
    assert close(s["sun_rpm"], 1500.0)
    # A bare speed is in rpm (as in the stability map); rad/s with its unit.
    assert close(g.frequencies(speed=1500.0).speeds["mesh_hz"], s["mesh_hz"])
    assert close(g.frequencies(speed=f"{1500.0 * 2 * math.pi / 60} rad/s").speeds["mesh_hz"], s["mesh_hz"])
    ref = run_json(cli, "frequencies", "--speed", "1500rpm", "--format", "json")
    names = [x["name"] for x in ref["characteristic"]["frequencies"]]
    assert f.names == names
    assert np.allclose(f.hz, [x["frequency_hz"] for x in ref["characteristic"]["frequencies"]])
    c = f.campbell
    assert c.line_hz.shape == (len(c.line_names), 2)
    assert len(c.crossing_sun_rpm) == len(c.crossing_targets) == len(c.crossing_excitations)
    assert np.all((c.crossing_sun_rpm >= 0.0) & (c.crossing_sun_rpm <= c.speed_range_sun_rpm[1]))
    with pytest.raises(InputError) as info:
        g.frequencies()  # Table 1 has no operating speed
    assert info.value.field == "speed"
    with pytest.raises(InputError) as info:
        g.frequencies(speed="1500 kg", harmonics=0)
    assert sorted(p for p, _, _ in info.value.errors) == ["harmonics", "speed"]


def test_simulation_shapes_units_and_spectrum() -> None:
    g = epicycle.example("paper")
    sim = g.simulate(speed="1500 rpm", duration="0.05 s", sample_rate="10 kHz")
    t = sim.time_s
    assert t.shape == (500,)
    assert np.allclose(np.diff(t), 1e-4)
    for a in (sim.sun_rpm, sim.sun_revolutions, sim.acceleration, sim.acceleration_clean):
        assert a.shape == (500,)
    assert np.allclose(sim.sun_rpm, 1500.0)
    assert sim.ring_mesh_force.shape == (3, 500)
    assert sim.coordinates is None
    # No noise asked for: the noisy and clean signals are the same.
    assert np.array_equal(sim.acceleration, sim.acceleration_clean)
    assert sim.settings["speed"]["kind"] == "constant"
    assert sim.settings["speed"]["sun_rpm"] == pytest.approx(1500.0, rel=1e-12)
    assert sim.settings["duration"] == pytest.approx(0.05, rel=1e-12)
    freq, amp = sim.spectrum()
    assert freq.shape == amp.shape == (251,)
    assert freq[1] == pytest.approx(20.0)  # fs / n
    kept = g.simulate(speed=1500, duration=0.01, sample_rate=10000, keep_coordinates=True)
    assert kept.coordinates is not None and kept.coordinates.shape == (g.dof, 100)
    assert len(kept.coordinate_names) == g.dof


def test_simulated_spectrum_shows_the_mesh_family() -> None:
    # The signature of a healthy gearbox (docs/simulation.md): the mesh family stands far
    # above the background of the spectrum. The paper's teeth phase the planets in
    # sequence, so the ring sensor hears the first mesh harmonic at f_m - f_c and
    # f_m + 2 f_c (the sideband rule); in phase, at f_m itself.
    g = epicycle.example("paper")
    speeds = g.frequencies(speed="1500 rpm").speeds
    fm, fc = speeds["mesh_hz"], speeds["carrier_hz"]

    def level(gearbox: epicycle.Gearbox, f: float) -> float:
        sim = gearbox.simulate(speed="1500 rpm", duration="0.5 s", sample_rate="10 kHz")
        freq, amp = sim.spectrum()
        return float(np.max(amp[np.abs(freq - f) <= 2 * freq[1]])) / float(np.median(amp))

    assert level(g, fm - fc) > 100.0 and level(g, fm + 2 * fc) > 100.0
    assert level(g.replace(mesh_variation={"phasing": "in-phase"}), fm) > 100.0


def test_simulation_with_contact_loss_equals_the_cli(cli: str, tmp_path: Path) -> None:
    # Near the softening resonance of the paper's gearbox under a light load the teeth
    # separate (docs/forced-response.md); the separation the package reports is the CLI's.
    path = tmp_path / "paper-light.toml"
    text = EXAMPLES["paper"].read_text().replace("damping_ratio = 0.01", "damping_ratio = 0.02")
    path.write_text(text + '\n[mesh_variation]\nwaveform = "cosine"\neps = 0.2\n')
    g = epicycle.load(path)
    options = dict(speed="237.5 rpm", duration="0.5 s", sample_rate="20 kHz", torque="100 N m")
    sim = g.simulate(contact=True, backlash="0.1 um", **options)
    assert len(sim.separation) == 6
    assert all(m["losses"] > 0 and m["back_contacts"] > 0 for m in sim.separation)
    assert sim.settings["contact"] == {"backlash": 1e-7}
    out = tmp_path / "run"
    args = [cli, "simulate", str(path), "--speed", "237.5rpm", "--duration", "0.5s"]
    args += ["--sample-rate", "20kHz", "--torque", "100Nm", "--contact", "--backlash", "0.1um"]
    proc = subprocess.run([*args, "--quiet", "-o", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    for ours, theirs in zip(sim.separation, summary["separation"]):
        assert ours["mesh"] == theirs["mesh"] and ours["losses"] == theirs["losses"]
        assert close(ours["separated_s"], theirs["separated_s"])
    # Linear meshes report none; a backlash needs the contact.
    assert g.simulate(**options).separation == []
    with pytest.raises(InputError) as info:
        g.simulate(backlash="50 um", seed=-1, **options)
    assert sorted(p for p, _, _ in info.value.errors) == ["backlash", "seed"]


def test_simulation_with_bearing_clearance_equals_the_cli(cli: str, tmp_path: Path) -> None:
    # With no torque the planets start free in their clearance and a transmission error
    # makes them rattle: the time off the pins and the lift-offs are the CLI's, and the
    # file's [simulation] bearing_clearance is what the argument gives.
    g = epicycle.example("paper")
    options = dict(speed="1000 rpm", duration="0.05 s", sample_rate="20 kHz", torque="0 N m")
    options.update(contact=True, transmission_error="5 um")
    sim = g.simulate(bearing_clearance="20 um", **options)
    assert sim.settings["bearing_clearance"] == 2e-5
    assert [b["planet"] for b in sim.bearing_contact] == ["planet 1", "planet 2", "planet 3"]
    assert all(b["free_s"] > 0 and b["lift_offs"] > 0 for b in sim.bearing_contact)
    out = tmp_path / "run"
    args = [cli, "simulate", "--speed", "1000rpm", "--duration", "0.05s", "--sample-rate", "20kHz"]
    args += ["--torque", "0Nm", "--contact", "--transmission-error", "5um"]
    args += ["--bearing-clearance", "20um", "--quiet", "-o", str(out)]
    proc = subprocess.run(args, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    for ours, theirs in zip(sim.bearing_contact, summary["bearing_contact"]):
        assert ours["planet"] == theirs["planet"] and ours["lift_offs"] == theirs["lift_offs"]
        assert close(ours["free_s"], theirs["free_s"])
        assert close(ours["max_force_n"], theirs["max_force_n"])
    path = tmp_path / "clearance.toml"
    text = EXAMPLES["paper"].read_text()
    path.write_text(text + '\n[simulation]\nbearing_clearance = "20 um"\n')
    from_file = epicycle.load(path).simulate(**options)
    assert from_file.bearing_contact == sim.bearing_contact
    # Linear bearings report none; the torsional model has no planet bearings.
    assert g.simulate(**options).bearing_contact == []
    with pytest.raises(InputError) as info:
        g.replace(model="torsional").simulate(bearing_clearance="20 um", **options)
    assert [p for p, _, _ in info.value.errors] == ["bearing_clearance"]
    with pytest.raises(InputError) as info:
        epicycle.load(path).simulate(**{**options, "torque": "-1 N m"}, bearing_clearance="-1 um")
    assert sorted(p for p, _, _ in info.value.errors) == ["bearing_clearance", "torque"]


def test_simulation_with_a_transmission_error() -> None:
    g = epicycle.example("paper")
    options = dict(speed="1500 rpm", duration="0.1 s", sample_rate="20 kHz")
    te = g.simulate(transmission_error=["2 um", "0.5 um"], **options)
    assert te.settings["transmission_error"] == {"sun_planet": [2e-6, 5e-7], "ring_planet": [2e-6, 5e-7]}
    assert abs(te.rms_m_per_s2 - g.simulate(**options).rms_m_per_s2) > 0.01 * te.rms_m_per_s2
    with pytest.raises(InputError) as info:
        g.simulate(transmission_error=["1 um", "-1 um"], **options)
    assert [p for p, _, _ in info.value.errors] == ["transmission_error[2]"]
    # Each kind of mesh its own: the ring-planet meshes' error changes the signal.
    sun = g.simulate(transmission_error={"sun_planet": ["2 um", "0.5 um"]}, **options)
    assert sun.settings["transmission_error"] == {"sun_planet": [2e-6, 5e-7], "ring_planet": []}
    assert abs(sun.rms_m_per_s2 - te.rms_m_per_s2) > 0.01 * te.rms_m_per_s2


def test_simulation_bad_options_all_at_once() -> None:
    g = epicycle.example("paper")
    with pytest.raises(InputError) as info:
        g.simulate(
            speed="1500 rpm",
            duration="1 kg",
            faults=["sun-tooth:depth=0.3", "gear-explodes"],
            damping="viscous",
        )
    paths = [p for p, _, _ in info.value.errors]
    assert sorted(paths) == ["damping", "duration", "faults[1]"]
    # The settings' own rules (as the CLI's): a second stage, also an InputError.
    with pytest.raises(InputError) as info:
        g.simulate(speed="1500 rpm", duration="-1 s")
    assert info.value.field == "duration"
    assert "positive" in info.value.rule
    with pytest.raises(InputError) as info:
        g.simulate(duration="0.01 s")  # no speed anywhere
    assert info.value.field == "speed"
    with pytest.raises(InputError):
        g.simulate(speed="1500 rpm", run_up=("500 rpm", "3000 rpm"))


def test_spectra_of_a_known_signal() -> None:
    fs, n = 1000.0, 1000
    t = np.arange(n) / fs
    x = 2.0 * np.sin(2 * np.pi * 50.0 * t)
    freq, amp = epicycle.amplitude_spectrum(x, fs)
    k = int(np.argmax(amp))
    assert freq[k] == pytest.approx(50.0)
    assert amp[k] == pytest.approx(2.0, rel=1e-9)
    carrier = (1.0 + 0.5 * np.cos(2 * np.pi * 10.0 * t)) * np.sin(2 * np.pi * 200.0 * t)
    ef, ea = epicycle.envelope_spectrum(carrier, fs)
    assert ef[int(np.argmax(ea))] == pytest.approx(10.0)


# --- to_dict, stubs ------------------------------------------------------------------


def test_to_dict_round_trips_through_json() -> None:
    g = epicycle.example("paper")
    results: List[Any] = [
        g.modes(),
        g.resonances(response_points=20),
        g.stability([1000.0, 2000.0], [0.0, 0.1]),
        g.frequencies(speed="1500 rpm"),
        g.simulate(speed="1500 rpm", duration="0.01 s", sample_rate="10 kHz"),
    ]
    for r in results:
        d = r.to_dict()
        text = json.dumps(d, allow_nan=False)
        assert json.loads(text) == d
    # The command line's document (epicycle modes --format json), records per mode.
    modes = results[0].to_dict()
    assert [m["frequency_hz"] for m in modes["modes"]] == results[0].frequencies_hz.tolist()
    assert all(len(m["shape"]) == g.dof for m in modes["modes"])
    # The rigid-body mode stores no strain energy (null, as the command line writes it).
    assert modes["modes"][0]["strain_energy_share"] is None
    # What only the package computes is added under its own key.
    assert isinstance(results[1].to_dict()["response"]["amplitudes"], list)
    assert results[4].to_dict()["acceleration"] == results[4].acceleration.tolist()


def stub_names(tree: ast.Module) -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            out[node.name] = {n.name for n in node.body if isinstance(n, ast.FunctionDef)} | {
                n.target.id for n in node.body
                if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)
            }
        elif isinstance(node, ast.FunctionDef):
            out[node.name] = None
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[node.target.id] = None
    return out


def test_native_stubs_match_the_module() -> None:
    native = epicycle._epicycle
    stub = Path(epicycle.__file__).with_name("_epicycle.pyi")
    assert stub.is_file(), "the stubs are installed with the package"
    assert Path(epicycle.__file__).with_name("py.typed").is_file()
    names = stub_names(ast.parse(stub.read_text()))
    public = {n for n in dir(native) if not n.startswith("_")} | {"__version__"}
    assert set(names) == public
    core_methods = {n for n in dir(native.GearboxCore) if not n.startswith("_")}
    assert names["GearboxCore"] == core_methods
    assert {"errors", "field", "value", "rule"} <= names["InputError"]


def test_results_fields_are_documented_and_complete() -> None:
    # Every class and public function has a docstring; every result field is filled.
    for name in epicycle.__all__:
        obj = getattr(epicycle, name)
        if callable(obj) and name != "Quantity":
            assert obj.__doc__, name
    g = epicycle.example("paper")
    m = g.modes()
    assert all(getattr(m, f) is not None for f in m.__dataclass_fields__)


def test_stubs_type_check_with_mypy_strict(tmp_path: Path) -> None:
    usage = Path(__file__).with_name("typed_usage.py")
    proc = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--no-incremental",
         "--cache-dir", str(tmp_path / "mypy"), str(usage)],
        capture_output=True,
        text=True,
    )
    if "No module named mypy" in proc.stderr:
        pytest.fail("mypy is missing: pip install mypy")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    # And the file runs.
    run = subprocess.run([sys.executable, str(usage)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


def python_block(page: str) -> str:
    """The first ```python block of a page of the repository's documentation."""
    text = (ROOT / page).read_text()
    return text.split("```python\n", 1)[1].split("```", 1)[0]


def test_readme_example_runs() -> None:
    # The short example of README.md; the full one is docs/python.md's (below).
    namespace: Dict[str, Any] = {}
    exec(compile(python_block("README.md"), "README.md (Python)", "exec"), namespace)
    json.dumps(namespace["data"], allow_nan=False)


def test_docs_python_example_runs() -> None:
    namespace: Dict[str, Any] = {}
    code = python_block("docs/python.md")
    exec(compile(code, "docs/python.md (Python)", "exec"), namespace)
    # The page's keyword gearbox is Table 1 again (some values as bare SI numbers).
    assert np.allclose(
        namespace["g2"].modes().frequencies_hz,
        epicycle.example("paper").modes().frequencies_hz,
        rtol=1e-12,
        atol=1e-9,
    )
    json.dumps(namespace["data"], allow_nan=False)
