"""epicycle.diagnose from Python: records simulated by the package itself, healthy and
with a damaged sun tooth, at two speeds; the tachometer path from the simulated sun
angle; bad arguments refused with InputError naming each field."""

import numpy as np
import pytest

import epicycle


@pytest.fixture(scope="module")
def paper() -> epicycle.Gearbox:
    return epicycle.example()


def record(g: epicycle.Gearbox, rpm: float, faults=(), seed=1):
    return g.simulate(
        speed=rpm, duration=6.0, sample_rate=25600.0, faults=faults, snr_db=20.0, seed=seed
    )


@pytest.mark.parametrize("rpm", [1200.0, 1800.0])
def test_a_sun_tooth_is_found_on_the_sun_and_health_against_a_baseline_is_quiet(paper, rpm):
    healthy = record(paper, rpm, seed=2)
    base = record(paper, rpm, seed=3)
    faulty = record(paper, rpm, faults="sun-tooth:depth=0.3", seed=4)
    fs = 25600.0
    d = epicycle.diagnose(faulty.acceleration, fs, paper, speed=rpm, exact_speed=True)
    assert d.status("sun") == "alarm", d
    assert d.speed["source"] == "exact"
    h = epicycle.diagnose(
        healthy.acceleration, fs, paper, speed=rpm, exact_speed=True, baseline=base.acceleration
    )
    assert h.alarms() == [], h
    assert h.document["baseline"] is True
    # The spectra come as arrays on their axes.
    assert d.order.shape == d.order_spectrum.shape and d.order[1] > 0
    assert len(d.planet_averages) == 3


def test_the_tachometer_and_the_estimate_give_the_speed(paper):
    sim = record(paper, 1500.0, seed=5)
    tacho = np.where(np.mod(sim.sun_revolutions, 1.0) < 0.1, 1.0, 0.0)
    t = paper.diagnose(sim.acceleration, 25600.0, tacho=tacho)
    e = paper.diagnose(sim.acceleration, 25600.0, speed_range=("1400 rpm", "1600 rpm"))
    assert t.speed["source"] == "tacho" and e.speed["source"] == "estimate"
    assert abs(t.speed["sun_rpm_mean"] - 1500.0) < 0.5
    assert abs(e.speed["sun_rpm_mean"] - 1500.0) < 1.5


def test_bad_arguments_are_refused_with_every_field(paper):
    with pytest.raises(epicycle.InputError) as e:
        paper.diagnose(np.zeros(10), -1.0, harmonics=0, tacho_shaft="moon")
    text = str(e.value)
    for field in ("sample_rate", "harmonics", "tacho_shaft"):
        assert field in text, text
    # A silent record long enough: refused with its reason.
    with pytest.raises(epicycle.InputError, match="silent"):
        paper.diagnose(np.full(100_000, 0.5), 25600.0, speed=1500.0, exact_speed=True)
