"""epicycle: dynamics of single-stage planetary gearboxes.

Python bindings of the epicycle Rust crates. A :class:`Gearbox` comes from a gearbox
file (:func:`load`), TOML text (:func:`loads`), a built-in example (:func:`example`) or
keyword arguments (``Gearbox(pressure_angle="20 deg", sun={...}, ...)``, the same fields
as the file, validated by the same rules). Its analyses return result objects whose
numeric fields are numpy arrays and whose ``to_dict()`` gives plain, JSON-serialisable
data:

- :meth:`Gearbox.modes` -> :class:`Modes` (natural frequencies and M-orthonormal shapes)
- :meth:`Gearbox.resonances` -> :class:`Resonances` (perturbation analysis, response grid)
- :meth:`Gearbox.stability` -> :class:`StabilityMap` (Floquet map on a speed x eps grid)
- :meth:`Gearbox.frequencies` -> :class:`Frequencies` (characteristic frequencies, Campbell)
- :meth:`Gearbox.simulate` -> :class:`Simulation` (accelerometer signal on the ring housing)

Conventions (as in docs/models.md): SI units inside; frequencies in Hz, speeds in rpm where
a name says ``_rpm``; every array's unit is in its name or its field's documentation.
Quantities given to the analyses are strings with units (``"1500 rpm"``, ``"2 s"``,
``"51.2 kHz"``) or bare numbers (Python or numpy): a bare speed is in rpm in every
analysis (``speed``, ``speed_range``, ``run_up``, ``speeds_rpm``), every other bare number
in SI units (s, Hz, N m, rad). The gearbox's own fields (``Gearbox(**fields)``, files)
follow the file format: bare numbers SI there, a speed in rad/s. Numpy arrays and scalars
are taken wherever lists and numbers are. A :class:`Gearbox` pickles and copies (for
multiprocessing, joblib, Dask).

Errors: bad input raises :class:`InputError`, a ``ValueError`` whose ``errors`` lists
every ``(path, value, rule)`` found (``field``, ``value`` and ``rule`` are the first's);
a numerical failure on valid input raises :class:`AnalysisError`, a ``RuntimeError``;
a missing or unreadable file raises ``OSError`` (``FileNotFoundError``,
``PermissionError``), and a path that is no gearbox file (a folder, a FIFO, more than
1 MiB, not UTF-8) raises :class:`InputError` naming the path.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Type, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _epicycle
from ._epicycle import AnalysisError, InputError

__version__: str = _epicycle.__version__

__all__ = [
    "AnalysisError",
    "Campbell",
    "Frequencies",
    "FrequencyResponse",
    "Gearbox",
    "InputError",
    "Modes",
    "Quantity",
    "Resonances",
    "Simulation",
    "StabilityMap",
    "amplitude_spectrum",
    "envelope_spectrum",
    "example",
    "example_toml",
    "examples",
    "load",
    "loads",
]

#: A quantity: a string with its unit (``"1500 rpm"``) or a bare number (Python or numpy):
#: rpm for a speed, SI units for anything else.
Quantity = Union[str, float, int, "np.floating[Any]", "np.integer[Any]"]
#: An integer argument: a Python or numpy integer.
Integer = Union[int, "np.integer[Any]"]
#: A real-number argument: a Python or numpy number.
Real = Union[float, int, "np.floating[Any]", "np.integer[Any]"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]


def _plain(value: Any) -> Any:
    """Converts a result value to JSON-serialisable data (arrays to lists, NaN to None)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.floating, float)):
        x = float(value)
        return x if math.isfinite(x) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


class _Result:
    """Base of the result classes: ``to_dict()``."""

    def to_dict(self) -> Dict[str, Any]:
        """Every field as plain data: numpy arrays become (nested) lists, NaN and
        infinities become ``None``, so ``json.dumps(result.to_dict())`` works."""
        out: Dict[str, Any] = _plain(self)
        return out


@dataclasses.dataclass(frozen=True, eq=False)
class Modes(_Result):
    """Natural frequencies and modes (``epicycle modes``).

    ``n`` modes of a model with ``dof`` coordinates, in ascending frequency. Shapes are
    M-orthonormal (``shapes.T @ M @ shapes = I`` with ``M = gearbox.matrices()["mass"]``),
    each mode's largest entry positive.
    """

    model: str
    """Model name."""
    coordinates: List[str]
    """Coordinate names, DOF order (see the conventions in docs/models.md)."""
    coordinate_units: List[str]
    """Unit of each coordinate (``rad`` or ``m``)."""
    frequencies_hz: FloatArray
    """Natural frequencies, Hz, shape ``(n,)``."""
    eigenvalues: FloatArray
    """Eigenvalues ``omega^2``, rad^2/s^2, shape ``(n,)``."""
    participation_factors: FloatArray
    """Participation factor about the shaft axis, sqrt(kg) m, shape ``(n,)``."""
    effective_mass_ratios: FloatArray
    """Effective-mass ratio about the shaft axis (sums to 1), shape ``(n,)``."""
    multiplicity: IntArray
    """Number of modes sharing each mode's frequency, shape ``(n,)``."""
    group: IntArray
    """Index (from 1) of each mode's group of equal frequencies, shape ``(n,)``."""
    shapes: FloatArray
    """Mode shapes as columns, shape ``(dof, n)`` (rad or m per unit modal coordinate)."""
    classes: List[str]
    """Mode class (``rigid-body``, ``low-band``, ``translational``, ...)."""
    descriptions: List[str]
    """A sentence per mode describing the motion."""
    dominant_motion: List[str]
    """Component with the largest kinetic energy share, per mode."""
    components: List[str]
    """Components of the energy-share columns."""
    kinetic_energy_shares: FloatArray
    """Kinetic energy fraction per component, shape ``(n, len(components))``."""
    strain_energy_shares: FloatArray
    """Strain energy fraction per component, shape ``(n, len(components))`` (NaN for
    rigid-body modes, which store none)."""
    distinct_frequencies_hz: FloatArray
    """One frequency per group, Hz."""
    rigid_body_modes: int
    """Number of zero-frequency modes."""
    axis_inertia: float
    """``r^T M r`` for the unit rigid rotation, kg m^2."""
    effective_mass_sum: float
    """Sum of the effective-mass ratios (1 up to rounding)."""
    relative_residual: float
    """Largest ``||K a - w^2 M a|| / (||K|| + w^2 ||M||)``."""
    orthonormality_error: float
    """Largest entry of ``|Phi^T M Phi - I|``."""


@dataclasses.dataclass(frozen=True, eq=False)
class FrequencyResponse(_Result):
    """First-order response per component group on a grid of mesh frequencies (the
    paper's Figs. 7 to 11); ``p`` grid points."""

    groups: List[str]
    """Component groups, the columns of ``amplitudes``."""
    mesh_hz: FloatArray
    """Mesh frequency, Hz, shape ``(p,)``."""
    sun_rpm: FloatArray
    """Sun speed at each mesh frequency, rpm, shape ``(p,)``."""
    amplitudes: FloatArray
    """First-order amplitude, m, shape ``(p, len(groups))``."""


@dataclasses.dataclass(frozen=True, eq=False)
class Resonances(_Result):
    """Possible and realised resonances of the time-varying mesh stiffness
    (``epicycle resonances``); one entry per candidate combination (``r`` of them)."""

    model: str
    """Model name."""
    eps: float
    """Relative mesh stiffness variation."""
    waveform: str
    """Waveform of the variation."""
    harmonics: int
    """Mesh harmonics kept."""
    damping_ratio: float
    """Modal damping ratio."""
    zeroth_order: str
    """Zeroth-order amplitudes (``equal-energy`` or ``equal-amplitude``)."""
    threshold: float
    """Realised when within [threshold, 1] of the component's largest amplitude."""
    groups: List[str]
    """Component groups, the columns of ``amplitudes``."""
    max_amplitude: FloatArray
    """Largest amplitude per group, m, shape ``(len(groups),)``."""
    excitation_hz: FloatArray
    """Frequency of the resonance, Hz, shape ``(r,)``."""
    mesh_order: FloatArray
    """Mesh frequency / excitation frequency, shape ``(r,)``."""
    mesh_hz: FloatArray
    """Mesh frequency at which it occurs, Hz, shape ``(r,)``."""
    sun_rpm: FloatArray
    """Sun speed at which it occurs, rpm, shape ``(r,)``."""
    coupling: FloatArray
    """Coupling strength (singular value of the modal mesh coupling block), 1/s^2,
    shape ``(r,)``."""
    instability_half_width_hz: FloatArray
    """Half width of the instability tongue in mesh frequency, Hz, shape ``(r,)``."""
    harmonic: IntArray
    """Mesh harmonic, shape ``(r,)``."""
    kind: List[str]
    """Combination kind (``principal``, ``sum``, ``difference``, ...)."""
    mode_groups: IntArray
    """The two mode groups combined, shape ``(r, 2)``."""
    mode_frequencies_hz: FloatArray
    """Their frequencies, Hz, shape ``(r, 2)``."""
    realisable: BoolArray
    """Whether the combination is realisable, shape ``(r,)``."""
    unstable_at_eps: BoolArray
    """Whether it is unstable at ``eps``, shape ``(r,)``."""
    in_operating_range: List[Optional[bool]]
    """Inside the operating range (``None`` without one)."""
    amplitudes: FloatArray
    """First-order amplitude per component group, m, shape ``(r, len(groups))``."""
    realised_for: List[List[str]]
    """Groups for which the resonance is realised."""
    possible_hz: FloatArray
    """Possible resonance frequencies, Hz."""
    realised_hz: Dict[str, FloatArray]
    """Realised resonance frequencies per group, Hz."""
    natural_hz: FloatArray
    """Natural frequencies, Hz."""
    response: FrequencyResponse
    """The response on a grid of mesh frequencies."""


@dataclasses.dataclass(frozen=True, eq=False)
class StabilityMap(_Result):
    """Floquet stability map on a grid of sun speeds (``s``) and eps values (``e``)
    (``epicycle stability``), with the first-order perturbation prediction. Rows are eps
    values, columns speeds."""

    model: str
    """Model name."""
    waveform: str
    """Waveform of the mesh stiffness variation."""
    damping_ratio: float
    """Modal damping ratio."""
    sun_rpm: FloatArray
    """Sun speeds, rpm, shape ``(s,)``."""
    mesh_hz: FloatArray
    """Mesh frequency at each speed, Hz, shape ``(s,)``."""
    eps: FloatArray
    """Eps values, shape ``(e,)``."""
    spectral_radius: FloatArray
    """Floquet spectral radius, shape ``(e, s)`` (> 1: unstable)."""
    growth_rate: FloatArray
    """Floquet growth rate ``ln(rho) / T``, 1/s, shape ``(e, s)``."""
    perturbation_growth_rate: FloatArray
    """Perturbation prediction of the growth rate, 1/s, shape ``(e, s)``."""
    agreement: float
    """Fraction of grid points where Floquet and perturbation agree on stability."""

    @property
    def unstable(self) -> BoolArray:
        """Where the Floquet growth rate is positive, shape ``(e, s)``."""
        out: BoolArray = self.growth_rate > 0.0
        return out


@dataclasses.dataclass(frozen=True, eq=False)
class Campbell(_Result):
    """Campbell diagram data: excitation lines, targets (natural and realised resonance
    frequencies) and their crossings inside the speed range."""

    speed_range_rpm: FloatArray
    """``[low, high]`` sun speed, rpm."""
    target_names: List[str]
    """Targets' names."""
    target_kinds: List[str]
    """``natural`` or ``realised``."""
    target_hz: FloatArray
    """Targets' frequencies, Hz."""
    line_names: List[str]
    """Excitation of each line."""
    line_orders: FloatArray
    """Order (frequency per sun revolution) of each line."""
    line_hz: FloatArray
    """Line frequency at the two ends of the speed range, Hz, shape ``(lines, 2)``."""
    crossing_excitations: List[str]
    """Excitation of each crossing."""
    crossing_orders: FloatArray
    """Its order."""
    crossing_targets: List[str]
    """Target it meets."""
    crossing_target_hz: FloatArray
    """Target frequency, Hz."""
    crossing_sun_rpm: FloatArray
    """Sun speed of the crossing, rpm."""
    crossing_in_operating_range: List[Optional[bool]]
    """Inside the operating range (``None`` without one)."""


@dataclasses.dataclass(frozen=True, eq=False)
class Frequencies(_Result):
    """Characteristic frequencies at one sun speed and the Campbell/vulnerability data
    (``epicycle frequencies``); ``f`` frequencies."""

    speeds: Dict[str, float]
    """Shaft speeds and base frequencies: ``sun_rpm``, ``sun_hz``, ``carrier_rpm``,
    ``carrier_hz``, ``mesh_hz``, ``planet_relative_hz``, ``planet_absolute_hz``,
    ``planet_pass_hz``."""
    mesh_harmonics: int
    """Mesh harmonics listed."""
    sidebands: int
    """Sidebands on each side."""
    bearing_geometry: bool
    """Whether the planet bearing geometry was given (defect frequencies listed)."""
    names: List[str]
    """Name of each frequency."""
    kinds: List[str]
    """Kind of each frequency (``shaft``, ``mesh``, ``planet_pass``, ...)."""
    hz: FloatArray
    """Frequencies, Hz, shape ``(f,)``."""
    orders: FloatArray
    """Orders (per sun revolution), shape ``(f,)``."""
    descriptions: List[str]
    """Formula or description of each."""
    campbell: Campbell
    """Campbell lines, targets and crossings."""


@dataclasses.dataclass(frozen=True, eq=False)
class Simulation(_Result):
    """A simulated accelerometer signal on the ring housing (``epicycle simulate``);
    ``t`` samples."""

    model: str
    """Model that ran."""
    sample_rate: float
    """Output sample rate, Hz."""
    time_s: FloatArray
    """Sample times, s, shape ``(t,)``."""
    sun_rpm: FloatArray
    """Sun speed, rpm, shape ``(t,)``."""
    sun_revolutions: FloatArray
    """Sun revolutions completed, shape ``(t,)``."""
    acceleration: FloatArray
    """Accelerometer signal with noise, m/s^2, shape ``(t,)``."""
    acceleration_clean: FloatArray
    """The same without noise, m/s^2, shape ``(t,)``."""
    ring_mesh_force: FloatArray
    """Ring-planet mesh force of each planet, N, shape ``(planets, t)``."""
    coordinates: Optional[FloatArray]
    """Coordinates (rad or m), shape ``(dof, t)``, when ``keep_coordinates=True``."""
    coordinate_names: List[str]
    """Coordinate names."""
    impacts_s: FloatArray
    """Times of the bearing-defect impacts, s."""
    step_s: float
    """Integration step, s."""
    highest_natural_hz: float
    """Highest natural frequency of the model, Hz."""
    static_sun_mesh_deflection_m: float
    """Static deflection of the first sun-planet mesh under the load, m."""
    settings: Dict[str, Any]
    """The settings that ran, in SI units (speeds in rpm)."""

    def spectrum(self, window: str = "hann") -> Tuple[FloatArray, FloatArray]:
        """Amplitude spectrum of the signal with its mean removed: ``(freq_hz,
        amplitude in m/s^2)``."""
        x = self.acceleration - float(np.mean(self.acceleration))
        return amplitude_spectrum(x, self.sample_rate, window)

    def envelope_spectrum(
        self, band: Optional[Tuple[float, float]] = None
    ) -> Tuple[FloatArray, FloatArray]:
        """Envelope spectrum of the signal: ``(freq_hz, amplitude in m/s^2)``."""
        return envelope_spectrum(self.acceleration, self.sample_rate, band)


class Gearbox:
    """A validated planetary gearbox.

    ``Gearbox(**fields)`` builds one from the fields of a gearbox file (see the table in
    docs/file-format.md): top-level keys as keyword arguments, sections as dicts, values
    with units as strings (``"22.85 mm"``) or bare numbers in SI units.
    ``schema_version`` defaults to 1. The fields are checked by the same rules as a file,
    every error at once::

        g = Gearbox(
            pressure_angle="20 deg",
            sun={"teeth": 23, "pitch_radius": "22.85 mm", "mass": "309 g", "inertia": 0.39},
            planet={"teeth": 24, "pitch_radius": "23 mm", "mass": 1.816, "inertia": 0.61},
            ring={"teeth": 73, "pitch_radius": "149 mm", "mass": 1.224, "inertia": 6.29},
            carrier={"inertia": "3 kg m^2"},
            planets={"count": 3, "bearing_stiffness": "1e9 N/m"},
            mesh={"sun_planet": "1e8 N/m", "ring_planet": 1e8},
        )

    Use :func:`load`, :func:`loads` or :func:`example` for files, TOML text and the
    built-in examples. Gearboxes compare equal when every SI field is equal.

    A gearbox pickles (``pickle``, ``copy.copy``, ``copy.deepcopy``) as the TOML text it
    was read from, where it came from and its model override: it goes to other processes
    (multiprocessing, joblib, Dask) and comes back equal, with its ``[simulation]``
    section, without its file.
    """

    _core: _epicycle.GearboxCore

    def __init__(self, **fields: Any) -> None:
        self._core = _epicycle.from_fields(fields)

    @classmethod
    def _wrap(cls, core: _epicycle.GearboxCore) -> "Gearbox":
        g = cls.__new__(cls)
        g._core = core
        return g

    def __reduce__(self) -> Tuple[Any, Tuple[Any, ...]]:
        text, source, model = self._core.state()
        return (_gearbox_from_state, (type(self), text, source, model))

    @classmethod
    def from_file(
        cls, path: Union[str, "os.PathLike[str]"], model: Optional[str] = None
    ) -> "Gearbox":
        """Reads a gearbox file (TOML); ``model`` overrides the file's model."""
        return cls._wrap(_epicycle.load_file(path, model))

    @classmethod
    def from_toml(
        cls, text: str, model: Optional[str] = None, source: str = "<string>"
    ) -> "Gearbox":
        """Reads a gearbox from TOML text; ``source`` names it in messages."""
        return cls._wrap(_epicycle.load_str(text, source, model))

    @classmethod
    def example(cls, name: str = "paper", model: Optional[str] = None) -> "Gearbox":
        """A built-in example (``paper``, ``lin-parker-3``, ``lin-parker-4``,
        ``lin-parker-5``)."""
        return cls._wrap(_epicycle.example(name, model))

    @property
    def name(self) -> str:
        """The gearbox's name."""
        return self._core.name

    @property
    def source(self) -> str:
        """Where it came from: a path, ``keyword arguments``, ``built-in example 'paper'``."""
        return self._core.source

    @property
    def model(self) -> str:
        """Model name: ``paper``, ``paper-consistent``, ``planar`` or ``torsional``."""
        return self._core.model

    @property
    def planets(self) -> int:
        """Number of planets."""
        return self._core.planets

    @property
    def dof(self) -> int:
        """Degrees of freedom of the model."""
        return self._core.dof

    @property
    def coordinates(self) -> List[str]:
        """Coordinate names in DOF order."""
        return self._core.coordinates

    @property
    def warnings(self) -> List[Tuple[str, str]]:
        """Consistency warnings (suspicious but possible), as ``(path, message)``."""
        return self._core.warnings

    def with_model(self, model: str) -> "Gearbox":
        """The same gearbox analysed with another model."""
        return Gearbox._wrap(self._core.with_model(model))

    def to_dict(self) -> Dict[str, Any]:
        """The validated gearbox in SI units (m, kg, kg m^2, N/m, rad, rad/s) as plain data."""
        out: Dict[str, Any] = json.loads(self._core.to_json())
        return out

    def matrices(self) -> Dict[str, FloatArray]:
        """The model's ``mass``, mean ``stiffness`` and ``mesh_stiffness`` matrices (SI,
        DOF order), each of shape ``(dof, dof)``."""
        return self._core.matrices()

    def modes(self) -> Modes:
        """Natural frequencies and M-orthonormal modes (``epicycle modes``)."""
        return Modes(**self._core.modes())

    def resonances(
        self,
        response_points: Optional[Integer] = None,
        response_max_hz: Optional[Real] = None,
    ) -> Resonances:
        """Possible and realised resonances (``epicycle resonances``) with the first-order
        response on ``response_points`` mesh frequencies up to ``response_max_hz`` Hz
        (default: the gearbox's ``[perturbation] grid_points``, up to 1.1 times the
        highest realisable resonance)."""
        d = self._core.resonances(response_points, response_max_hz)
        d["response"] = FrequencyResponse(**d["response"])
        return Resonances(**d)

    def stability(self, speeds_rpm: ArrayLike, eps: ArrayLike) -> StabilityMap:
        """Floquet stability map (``epicycle stability``) on sun speeds ``speeds_rpm``
        (numbers in rpm, positive: a list, a numpy array or one number, as every bare
        speed of the package) times ``eps`` values (in [0, 1)); the work runs without the
        GIL, in parallel."""
        return StabilityMap(
            **self._core.stability(speeds_rpm, eps)
        )

    def frequencies(
        self,
        speed: Optional[Quantity] = None,
        speed_range: Optional[Union[Tuple[Quantity, Quantity], ArrayLike]] = None,
        harmonics: Integer = 5,
        sidebands: Integer = 3,
    ) -> Frequencies:
        """Characteristic frequencies at sun speed ``speed`` (default: the gearbox's
        operating speed, or the middle of its range) and the vulnerability/Campbell data
        over ``speed_range`` ``(low, high)`` (default: the gearbox's range, or 0 to twice
        the operating speed) (``epicycle frequencies``). Bare speeds are in rpm
        (``speed=1500`` is ``"1500 rpm"``)."""
        d = self._core.frequencies(speed, speed_range, harmonics, sidebands)
        d["campbell"] = Campbell(**d["campbell"])
        return Frequencies(**d)

    def simulate(
        self,
        speed: Optional[Quantity] = None,
        run_up: Optional[Union[Tuple[Quantity, Quantity], ArrayLike]] = None,
        duration: Optional[Quantity] = None,
        sample_rate: Optional[Quantity] = None,
        torque: Optional[Quantity] = None,
        faults: Union[str, Sequence[str]] = (),
        snr_db: Optional[Real] = None,
        seed: Optional[Integer] = None,
        damping: Optional[str] = None,
        steps_per_sample: Integer = 1,
        sensor_angle: Optional[Quantity] = None,
        keep_coordinates: bool = False,
    ) -> Simulation:
        """Simulates the accelerometer signal on the ring housing (``epicycle simulate``).

        ``speed`` (constant sun speed) or ``run_up`` (a linear ramp ``(from, to)``),
        bare numbers in rpm; ``duration`` (s), ``sample_rate`` (Hz), ``torque`` (N m, zero
        or positive: it acts in the direction that presses the teeth together, and a
        negative one raises :class:`InputError`) and ``sensor_angle`` (rad) take bare
        numbers in SI units; every one takes a string with units. ``faults``: one fault
        or a list of them in the ``--fault`` syntax (``"sun-tooth:depth=0.3"``);
        ``damping`` ``"modal"`` or ``"rayleigh"``; ``seed`` an integer from 0. Options
        left as ``None`` take the gearbox's ``[simulation]`` values, then 1 s, 51.2 kHz,
        100 N m, no noise, seed 1, modal damping, sensor at 0 deg. The integration runs
        without the GIL.
        """
        d = self._core.simulate(
            speed,
            run_up,
            duration,
            sample_rate,
            torque,
            faults,
            snr_db,
            seed,
            damping,
            steps_per_sample,
            sensor_angle,
            keep_coordinates,
        )
        d["settings"] = json.loads(d["settings"])
        return Simulation(**d)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Gearbox):
            return NotImplemented
        return self._core.same_as(other._core)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (
            f"Gearbox(name={self.name!r}, model={self.model!r}, planets={self.planets}, "
            f"dof={self.dof}, source={self.source!r})"
        )


def _gearbox_from_state(
    cls: Type[Gearbox], text: str, source: str, model: Optional[str]
) -> Gearbox:
    """A pickled gearbox back (see :meth:`Gearbox.__reduce__`)."""
    g: Gearbox = cls.__new__(cls)
    g._core = _epicycle.load_str(text, source, model)
    return g


def load(path: Union[str, "os.PathLike[str]"], model: Optional[str] = None) -> Gearbox:
    """Reads a gearbox file (TOML); ``model`` overrides the file's model."""
    return Gearbox.from_file(path, model)


def loads(text: str, model: Optional[str] = None, source: str = "<string>") -> Gearbox:
    """Reads a gearbox from TOML text."""
    return Gearbox.from_toml(text, model, source)


def example(name: str = "paper", model: Optional[str] = None) -> Gearbox:
    """A built-in example gearbox (default: the paper's case study, Table 1)."""
    return Gearbox.example(name, model)


def examples() -> Dict[str, str]:
    """The built-in examples' names and descriptions."""
    return {name: description for name, description, _ in _epicycle.examples_list()}


def example_toml(name: str = "paper") -> str:
    """A built-in example as its commented TOML file (``epicycle example NAME``)."""
    if name is None:
        name = "paper"  # as example(None)
    for n, _, text in _epicycle.examples_list():
        if n == name:
            return text
    example(name)  # raises InputError naming the examples
    raise AssertionError("unreachable")


def amplitude_spectrum(
    x: ArrayLike, sample_rate: float, window: str = "hann"
) -> Tuple[FloatArray, FloatArray]:
    """One-sided amplitude spectrum of ``x`` sampled at ``sample_rate`` Hz:
    ``(freq_hz, amplitude)`` (amplitude in the units of ``x``); ``window`` is ``"hann"``
    or ``"rectangular"``."""
    return _epicycle.amplitude_spectrum(x, sample_rate, window)


def envelope_spectrum(
    x: ArrayLike, sample_rate: float, band: Optional[Tuple[float, float]] = None
) -> Tuple[FloatArray, FloatArray]:
    """Envelope spectrum of ``x`` (band-passed to ``band`` Hz first when given):
    ``(freq_hz, amplitude)``."""
    return _epicycle.envelope_spectrum(x, sample_rate, band)
