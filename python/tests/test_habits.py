"""Habits of numpy and Jupyter users (issue 12, item 5).

Pickling and copying a gearbox (multiprocessing, joblib, Dask), numpy arrays and scalars
wherever a list or a number is taken, one fault string as one fault, a negative torque,
a negative seed, and one unit for a bare-number speed in every analysis (rpm).
"""

from __future__ import annotations

import copy
import math
import pickle
from pathlib import Path
from typing import Any, Dict

import numpy as np
import pytest

import epicycle
from epicycle import Gearbox, InputError

ROOT = Path(__file__).resolve().parents[2]
SHORT: Dict[str, Any] = {"duration": "5 ms", "sample_rate": "20 kHz"}


def lin_parker_fields() -> Dict[str, Any]:
    """The lin-parker-3 example's fields, as keyword arguments."""
    import tomllib

    return tomllib.loads(epicycle.example_toml("lin-parker-3"))


# --- 1. pickle and copy ------------------------------------------------------------


def gearboxes() -> Dict[str, Gearbox]:
    fields = lin_parker_fields()
    fields["simulation"] = {"duration": "5 ms", "sample_rate": "30 kHz", "torque": "50 N m"}
    return {
        "example": epicycle.example("paper"),
        "example with model": epicycle.example("lin-parker-4", model="torsional"),
        "with_model": epicycle.example("paper").with_model("paper-consistent"),
        "file": epicycle.load(ROOT / "examples" / "lin_parker_1999_n3.toml"),
        "toml": epicycle.loads(epicycle.example_toml("lin-parker-5"), source="mine.toml"),
        "keywords": Gearbox(**fields),
    }


@pytest.mark.parametrize("how", ["pickle", "deepcopy", "copy"])
@pytest.mark.parametrize("name", list(gearboxes()))
def test_a_gearbox_pickles_and_copies(name: str, how: str) -> None:
    g = gearboxes()[name]
    if how == "pickle":
        back = pickle.loads(pickle.dumps(g, protocol=pickle.HIGHEST_PROTOCOL))
        assert pickle.loads(pickle.dumps(g, protocol=0)) == g
    elif how == "deepcopy":
        back = copy.deepcopy(g)
    else:
        back = copy.copy(g)
    assert isinstance(back, Gearbox)
    assert back == g
    assert (back.name, back.model, back.source, back.warnings) == (g.name, g.model, g.source, g.warnings)
    assert np.array_equal(back.modes().frequencies_hz, g.modes().frequencies_hz)
    assert back.to_dict() == g.to_dict()


def test_a_pickled_gearbox_keeps_its_simulation_section() -> None:
    g = gearboxes()["keywords"]
    back = pickle.loads(pickle.dumps(g))
    a = g.simulate(speed="1500 rpm")
    b = back.simulate(speed="1500 rpm")
    assert a.settings == b.settings and a.settings["input_torque"] == 50.0
    assert np.array_equal(a.acceleration, b.acceleration)


def test_a_pickled_gearbox_from_a_file_needs_the_file_no_more(tmp_path: Path) -> None:
    path = tmp_path / "g.toml"
    path.write_text(epicycle.example_toml("lin-parker-3"))
    g = epicycle.load(path)
    data = pickle.dumps(g)
    path.unlink()
    back = pickle.loads(data)
    assert back == g and back.source == str(path)


def test_gearboxes_go_through_a_process_pool() -> None:
    import concurrent.futures
    import multiprocessing

    g = epicycle.example("paper")
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
        freqs = pool.submit(_first_frequencies, g).result(timeout=120)
    assert freqs == [float(f) for f in g.modes().frequencies_hz[:5]]


def _first_frequencies(g: Gearbox) -> list[float]:
    return [float(f) for f in g.modes().frequencies_hz[:5]]


# --- 2. numpy arrays and scalars -----------------------------------------------------


def test_numpy_arrays_are_taken_where_lists_are() -> None:
    plain = lin_parker_fields()
    plain["planets"]["angles"] = ["0 deg", "120 deg", "240 deg"]
    for angles in (
        np.radians([0, 120, 240]),
        np.deg2rad(np.array([0, 120, 240], dtype=np.int64)),
        [np.float64(0.0), np.float32(np.radians(120)), np.radians(240)],
        np.radians(np.array([0.0, 120.0, 240.0], dtype=np.float32)).astype(np.float64),
    ):
        fields = lin_parker_fields()
        fields["planets"]["angles"] = angles
        g = Gearbox(**fields)
        assert np.allclose(g.to_si_dict()["planet_angles"], np.radians([0, 120, 240]), rtol=1e-6)
    fields = lin_parker_fields()
    fields["planets"]["angles"] = np.radians([0, 120, 240])
    assert np.array_equal(Gearbox(**fields).modes().frequencies_hz, Gearbox(**plain).modes().frequencies_hz)

    g = epicycle.example("paper")
    a = g.stability(np.linspace(1000.0, 3000.0, 3), np.array([0.0, 0.1]))
    b = g.stability([1000.0, 2000.0, 3000.0], [0.0, 0.1])
    assert np.array_equal(a.growth_rate, b.growth_rate)
    a = g.stability(np.arange(1000, 3001, 1000), np.array([0, 1]) / 10)
    assert np.array_equal(a.growth_rate, b.growth_rate)

    s1 = g.simulate(run_up=np.array([500.0, 3000.0]), **SHORT)
    s2 = g.simulate(run_up=("500 rpm", "3000 rpm"), **SHORT)
    assert np.array_equal(s1.acceleration, s2.acceleration)
    f1 = g.frequencies(speed="1500 rpm", speed_range=np.array([0, 3000]))
    f2 = g.frequencies(speed="1500 rpm", speed_range=("0 rpm", "3000 rpm"))
    assert np.array_equal(f1.campbell.crossing_sun_rpm, f2.campbell.crossing_sun_rpm)
    s3 = g.simulate(speed="1500 rpm", faults=np.array(["sun-tooth:depth=0.3"]), **SHORT)
    s4 = g.simulate(speed="1500 rpm", faults=["sun-tooth:depth=0.3"], **SHORT)
    assert np.array_equal(s3.acceleration, s4.acceleration)
    x = np.sin(np.linspace(0.0, 200.0, 2048))
    e1 = epicycle.envelope_spectrum(x, np.float64(1000.0), band=np.array([50.0, 200.0]))
    e2 = epicycle.envelope_spectrum(list(x), 1000.0, band=(50.0, 200.0))
    assert np.array_equal(e1[1], e2[1])


def test_numpy_scalars_are_taken_where_numbers_are() -> None:
    g = epicycle.example("paper")
    kw = dict(
        speed=np.float64(1500.0), duration=np.float64(0.005), sample_rate=np.int64(20000),
        torque=np.float32(50.0), snr_db=np.float64(20.0), seed=np.int64(3),
        steps_per_sample=np.int32(2), sensor_angle=np.float64(0.5),
    )
    a = g.simulate(**kw)
    b = g.simulate(**{k: v.item() for k, v in kw.items()})
    assert np.array_equal(a.acceleration, b.acceleration)
    f1 = g.frequencies(speed=np.int64(1500), harmonics=np.int64(3), sidebands=np.uint8(2))
    f2 = g.frequencies(speed=1500, harmonics=3, sidebands=2)
    assert np.array_equal(f1.hz, f2.hz)
    r1 = g.resonances(response_points=np.int64(10), response_max_hz=np.float64(3000.0))
    r2 = g.resonances(response_points=10, response_max_hz=3000.0)
    assert np.array_equal(r1.response.amplitudes, r2.response.amplitudes)
    fields = lin_parker_fields()
    fields["planets"]["count"] = np.int64(3)
    fields["sun"]["teeth"] = np.int32(fields["sun"]["teeth"])
    assert Gearbox(**fields) == Gearbox(**lin_parker_fields())


# --- 3. one fault string --------------------------------------------------------------


def test_one_fault_string_is_one_fault() -> None:
    g = epicycle.example("paper")
    one = g.simulate(speed="1500 rpm", faults="sun-tooth:depth=0.3", **SHORT)
    listed = g.simulate(speed="1500 rpm", faults=["sun-tooth:depth=0.3"], **SHORT)
    assert np.array_equal(one.acceleration, listed.acceleration)
    assert one.settings == listed.settings and len(one.settings["faults"]) == 1
    healthy = g.simulate(speed="1500 rpm", **SHORT)
    assert not np.array_equal(one.acceleration, healthy.acceleration)
    # A bad one is named as the first of the list would be.
    with pytest.raises(InputError) as info:
        g.simulate(speed="1500 rpm", faults="gear-explodes", **SHORT)
    assert info.value.field == "faults[0]"


# --- 4. a negative torque ---------------------------------------------------------------


def test_a_negative_torque_is_refused_naming_the_field() -> None:
    g = epicycle.example("paper")
    for torque in ("-100 N m", -100.0, np.float64(-1.0), "-1e-3 N m"):
        with pytest.raises(InputError) as info:
            g.simulate(speed="1500 rpm", torque=torque, **SHORT)
        assert info.value.field == "torque", info.value.errors
        assert "negative" in info.value.rule and "presses the teeth together" in info.value.rule
    import tomllib

    fields = tomllib.loads(epicycle.example_toml("paper"))
    fields["simulation"] = {"torque": "-100 N m"}
    with pytest.raises(InputError) as info:
        Gearbox(**fields).simulate(speed="1500 rpm", **SHORT)
    assert info.value.field == "simulation.torque"
    # Zero and positive torques run as before.
    assert np.all(np.isfinite(g.simulate(speed="1500 rpm", torque=0.0, **SHORT).acceleration))
    assert g.simulate(speed="1500 rpm", torque="100 N m", **SHORT).settings["input_torque"] == 100.0


# --- 5. a negative seed -------------------------------------------------------------------


def test_a_negative_seed_is_an_input_error() -> None:
    g = epicycle.example("paper")
    for seed in (-1, np.int64(-1), -(2**70)):
        with pytest.raises(InputError) as info:
            g.simulate(speed="1500 rpm", seed=seed, snr_db=10.0, **SHORT)
        assert info.value.field == "seed"


# --- 6. bare-number speeds are rpm everywhere --------------------------------------------


def test_a_bare_speed_is_rpm_in_every_analysis() -> None:
    g = epicycle.example("paper")
    f_bare = g.frequencies(speed=1500, speed_range=(0, 3000))
    f_unit = g.frequencies(speed="1500 rpm", speed_range=("0 rpm", "3000 rpm"))
    assert f_bare.speeds == f_unit.speeds
    assert math.isclose(f_bare.speeds["sun_rpm"], 1500.0, rel_tol=1e-12)
    assert np.allclose(f_bare.campbell.speed_range_sun_rpm, [0.0, 3000.0], rtol=1e-12)
    assert np.array_equal(f_bare.campbell.crossing_sun_rpm, f_unit.campbell.crossing_sun_rpm)
    # A unit-less string is a bare number too; unit strings keep their units.
    assert g.frequencies(speed="1500").speeds == f_unit.speeds
    rad_s = 1500.0 * 2.0 * math.pi / 60.0
    assert math.isclose(g.frequencies(speed=f"{rad_s} rad/s").speeds["sun_rpm"], 1500.0, rel_tol=1e-12)
    assert math.isclose(g.frequencies(speed="25 Hz").speeds["sun_rpm"], 1500.0, rel_tol=1e-12)

    s_bare = g.simulate(speed=1500.0, **SHORT)
    s_unit = g.simulate(speed="1500 rpm", **SHORT)
    assert np.array_equal(s_bare.acceleration, s_unit.acceleration)
    assert math.isclose(s_bare.settings["speed"]["sun_rpm"], 1500.0, rel_tol=1e-12)
    r_bare = g.simulate(run_up=(500, 3000), **SHORT)
    r_unit = g.simulate(run_up=("500 rpm", "3000 rpm"), **SHORT)
    assert np.array_equal(r_bare.acceleration, r_unit.acceleration)
    assert r_bare.settings["speed"]["from_rpm"] == pytest.approx(500.0, rel=1e-12)

    # The same bare number in the stability map is the same speed.
    m = g.stability([1500.0], [0.0])
    assert math.isclose(m.mesh_hz[0], f_bare.speeds["mesh_hz"], rel_tol=1e-12)

    # The rules name the speed in rpm.
    with pytest.raises(InputError) as info:
        g.frequencies(speed=-1500)
    assert info.value.field == "speed" and "rpm" in info.value.value
    with pytest.raises(InputError) as info:
        g.frequencies(speed=True)
    assert "rpm" in info.value.rule


def test_the_docs_list_the_bare_number_units() -> None:
    page = (ROOT / "docs" / "python.md").read_text()
    for arg in ("speeds_rpm", "speed_range", "run_up", "duration", "sample_rate", "torque",
                "sensor_angle", "response_max_hz", "snr_db"):
        assert f"`{arg}`" in page, arg
