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
- :func:`sweep` -> :class:`Sweep` (a parameter study file, locally or on a Dask cluster;
  one Parquet row per variant)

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
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Type, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _epicycle
from ._epicycle import AnalysisError, InputError
from ._sweep import Sweep, study_info, sweep

__version__: str = _epicycle.__version__

__all__ = [
    "AnalysisError",
    "Campbell",
    "CarrierSpeedModes",
    "Diagnosis",
    "Frequencies",
    "FrequencyResponse",
    "Gearbox",
    "InputError",
    "LoadSharing",
    "ForcedResponse",
    "ContactResponse",
    "MeshStiffness",
    "Modes",
    "Peaks",
    "Quantity",
    "Resonances",
    "Simulation",
    "StabilityMap",
    "Sweep",
    "amplitude_spectrum",
    "diagnose",
    "envelope_spectrum",
    "example",
    "example_toml",
    "examples",
    "load",
    "loads",
    "order_spectrum",
    "spectrogram",
    "study_info",
    "sweep",
    "welch",
]

#: A quantity: a string with its unit (``"1500 rpm"``) or a bare number (Python or numpy):
#: rpm for a speed, SI units for anything else.
Quantity = Union[str, float, int, "np.floating[Any]", "np.integer[Any]"]
#: An unloaded transmission error: the peak at the mesh frequency, the peaks at mesh
#: harmonics 1, 2, ..., or a dict of each kind of mesh's (``{"sun_planet": "2 um",
#: "ring_planet": ["1 um", "0.3 um"]}``; a kind left out has none) and of planets with
#: their own (``"planets": [{"planet": 2, "sun_planet": "4 um"}]``, a mesh left out
#: keeping its kind's).
TransmissionErrorArg = Union[Quantity, Sequence[Quantity], Mapping[str, Any]]
#: An integer argument: a Python or numpy integer.
Integer = Union[int, "np.integer[Any]"]
#: A real-number argument: a Python or numpy number.
Real = Union[float, int, "np.floating[Any]", "np.integer[Any]"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]
#: A progress callback: called with the fraction done, from 0 to 1.
Progress = Callable[[float], Any]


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


def _with_help(cls: Any) -> Any:
    """Makes each documented field of a result dataclass a property carrying its
    docstring, so that ``help(Modes.frequencies_hz)`` shows the field's unit."""
    import ast
    import inspect
    import textwrap

    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    except (OSError, TypeError, SyntaxError):  # no source: the fields stay plain
        return cls
    body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
    docs: Dict[str, str] = {}
    for a, b in zip(body, body[1:]):
        if (
            isinstance(a, ast.AnnAssign)
            and isinstance(a.target, ast.Name)
            and isinstance(b, ast.Expr)
            and isinstance(b.value, ast.Constant)
            and isinstance(b.value.value, str)
        ):
            docs[a.target.id] = inspect.cleandoc(b.value.value)
    for f in dataclasses.fields(cls):
        if f.name not in docs:
            continue

        def get(self: Any, _n: str = f.name) -> Any:
            return self.__dict__[_n]

        def put(self: Any, value: Any, _n: str = f.name) -> None:
            self.__dict__[_n] = value  # only the dataclass's __init__ gets here

        setattr(cls, f.name, property(get, put, doc=docs[f.name]))
    return cls


def _pandas() -> Any:
    """pandas, imported when a table is asked for (it is not a dependency)."""
    try:
        import pandas  # type: ignore[import-untyped, unused-ignore]
    except ImportError as e:
        raise ImportError("to_dataframe needs pandas: pip install pandas") from e
    return pandas


def _deprecated(old: str, new: str) -> property:
    """A read-only alias of a renamed field that warns."""

    def get(self: Any) -> Any:
        import warnings

        warnings.warn(
            f"{type(self).__name__}.{old} is now {new} (the command line's JSON key)",
            DeprecationWarning,
            stacklevel=2,
        )
        return getattr(self, new)

    return property(get, doc=f"Deprecated: use ``{new}``.")


def _short(x: Any) -> str:
    """A value for a one-line summary or an HTML cell."""
    if isinstance(x, (float, np.floating)):
        return f"{float(x):.6g}"
    if isinstance(x, np.ndarray):
        return f"array{x.shape}"
    if isinstance(x, (list, tuple)) and len(x) > 6:
        return f"[{len(x)} items]"
    if isinstance(x, dict):
        return "{" + ", ".join(f"{k}: {_short(v)}" for k, v in x.items()) + "}"
    return str(x)


def _html_table(title: str, rows: Sequence[Tuple[str, Any, str]]) -> str:
    """A small HTML table: one row per ``(name, value, unit)``."""
    import html

    cells = "".join(
        f"<tr><td style='text-align:left'><code>{html.escape(n)}</code></td>"
        f"<td style='text-align:right'>{html.escape(_short(v))}</td>"
        f"<td style='text-align:left'>{html.escape(u)}</td></tr>"
        for n, v, u in rows
    )
    return (
        f"<table><caption style='text-align:left'><b>{html.escape(title)}</b></caption>"
        f"<tr><th>field</th><th>value</th><th>unit</th></tr>{cells}</table>"
    )


class _Result:
    """Base of the result classes: ``to_dict()``, ``to_dataframe()``, the one-line
    ``repr`` and the notebook table.

    A result of an analysis the command line runs keeps that command's JSON document:
    ``to_dict()`` is that document (the same keys and values as ``epicycle COMMAND
    --format json``), with what only the package computes added under its own keys."""

    def _document_dict(self) -> Optional[Dict[str, Any]]:
        text = self.__dict__.get("_document")
        if text is None:
            return None
        out: Dict[str, Any] = json.loads(text)
        return out

    def _extra(self) -> Dict[str, Any]:
        """What ``to_dict`` adds to the command line's document."""
        return {}

    def to_dict(self) -> Dict[str, Any]:
        """Plain, JSON-serialisable data: the command line's JSON document of this
        analysis (same keys, same values; see docs/python.md), plus what only the
        package computes. Numpy arrays become (nested) lists, NaN and infinities
        ``None``, so ``json.dumps(result.to_dict())`` works."""
        doc = self._document_dict()
        if doc is None:
            out: Dict[str, Any] = _plain(
                {
                    f.name: getattr(self, f.name)
                    for f in dataclasses.fields(self)  # type: ignore[arg-type]
                    if not f.name.startswith("_")
                }
            )
            return out
        doc.update(self._extra())
        plain: Dict[str, Any] = _plain(doc)
        return plain

    @property
    def version(self) -> str:
        """The epicycle version that computed the result (``epicycle_version``)."""
        return str(getattr(self, "epicycle_version", __version__))

    def _summary(self) -> str:
        return ", ".join(
            f"{f.name}={_short(getattr(self, f.name))}"
            for f in dataclasses.fields(self)  # type: ignore[arg-type]
            if not f.name.startswith("_")
        )[:120]

    def __repr__(self) -> str:
        return f"<{type(self).__name__}: {self._summary()}>"

    def _rows(self) -> List[Tuple[str, Any, str]]:
        """The rows of the notebook table: ``(name, value, unit)``."""
        return [
            (f.name, getattr(self, f.name), "")
            for f in dataclasses.fields(self)  # type: ignore[arg-type]
            if not f.name.startswith("_")
            and not isinstance(getattr(self, f.name), (np.ndarray, list, dict, _Result))
        ]

    def _repr_html_(self) -> str:
        return _html_table(f"{type(self).__name__}: {self._summary()}", self._rows())

    def _columns(self) -> Dict[str, Any]:
        raise TypeError(f"{type(self).__name__} has no table form")

    def to_dataframe(self) -> Any:
        """The result as a ``pandas.DataFrame`` (pandas is optional: an ``ImportError``
        says to install it when it is missing)."""
        pd = _pandas()
        return pd.DataFrame(self._columns())


@_with_help
@dataclasses.dataclass(frozen=True, eq=False, repr=False)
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
    axis_inertia_kg_m2: float
    """``r^T M r`` for the unit rigid rotation, kg m^2."""
    effective_mass_ratio_sum: float
    """Sum of the effective-mass ratios (1 up to rounding)."""
    relative_residual: float
    """Largest ``||K a - w^2 M a|| / (||K|| + w^2 ||M||)``."""
    orthonormality_error: float
    """Largest entry of ``|Phi^T M Phi - I|``."""
    dof: int
    """Degrees of freedom (coordinates)."""
    model_description: str
    """What the model includes."""
    normalisation: str
    """How the shapes are normalised."""
    gearbox: str
    """The gearbox's name."""
    source: str
    """Where the gearbox came from (a path, ``keyword arguments``, a built-in example)."""
    epicycle_version: str
    """The epicycle version that computed it."""
    _document: str

    axis_inertia = _deprecated("axis_inertia", "axis_inertia_kg_m2")
    effective_mass_sum = _deprecated("effective_mass_sum", "effective_mass_ratio_sum")

    def _summary(self) -> str:
        f = self.frequencies_hz
        span = f"{float(f.min()):.1f}-{float(f.max()):.1f} Hz" if len(f) else "none"
        return f"{len(f)} modes, {span}, model {self.model}"

    def _rows(self) -> List[Tuple[str, Any, str]]:
        rows: List[Tuple[str, Any, str]] = [
            ("gearbox", self.gearbox, ""),
            ("model", self.model, ""),
            ("dof", self.dof, ""),
            ("rigid_body_modes", self.rigid_body_modes, ""),
            ("axis_inertia_kg_m2", self.axis_inertia_kg_m2, "kg m^2"),
        ]
        for k, (hz, c) in enumerate(zip(self.distinct_frequencies_hz, self._group_classes())):
            rows.append((f"group {k + 1}", float(hz), f"Hz ({c})"))
        return rows

    def _group_classes(self) -> List[str]:
        seen: Dict[int, str] = {}
        for g, c in zip(self.group.tolist(), self.classes):
            seen.setdefault(int(g), c)
        return [seen[g] for g in sorted(seen)]

    def _columns(self) -> Dict[str, Any]:
        """One row per mode, the command line's keys (``epicycle modes --format csv``)."""
        return {
            "number": np.arange(1, len(self.frequencies_hz) + 1),
            "frequency_hz": self.frequencies_hz,
            "group": self.group,
            "multiplicity": self.multiplicity,
            "class": self.classes,
            "dominant_motion": self.dominant_motion,
            "participation_factor_sqrt_kg_m": self.participation_factors,
            "effective_mass_ratio": self.effective_mass_ratios,
            "description": self.descriptions,
        }


@_with_help
@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class LoadSharing(_Result):
    """The planets' quasi-static loads with manufacturing errors (pin positions, run-out,
    tooth thickness), and the mesh load factor (``epicycle load-sharing``)."""

    torque_n_m: float
    """Input torque on the sun, N m."""
    sun_planet_load_n: FloatArray
    """Sun-planet mesh load per planet, N, shape ``(N,)``."""
    ring_planet_load_n: FloatArray
    """Ring-planet mesh load per planet, N, shape ``(N,)``."""
    k_gamma: float
    """Sun-planet mesh load factor, max over mean."""
    k_gamma_ring: float
    """Ring-planet mesh load factor, max over mean."""
    contact_loss: List[str]
    """Meshes pulled into tension (the linear result does not hold when not empty)."""
    rotation: Optional[Dict[str, Any]]
    """With run-out (the loads above are then the worst position's):
    ``period_carrier_revolutions``, ``samples``, ``samples_per_cycle``,
    ``worst_carrier_angle_deg``, ``k_gamma_min``, ``k_gamma_ring_max`` and ``curve``
    (``carrier_angle_deg``, ``k_gamma``); else None."""
    monte_carlo: Optional[Dict[str, Any]]
    """With a tolerance: ``tolerance_m``, ``runout_tolerance_m``, ``thickness_tolerance_m``,
    ``samples``, ``seed``, ``mean``, ``p50``, ``p95``, ``p99``, ``max``,
    ``contact_loss_samples`` and ``application`` (``source``, ``planets``, ``k_gamma``, and
    ``exceeded_by``, the fraction of the samples above that published value); else None."""
    k_gamma_samples: Optional[FloatArray]
    """With a tolerance: every sample's K_gamma, ascending; else None."""
    model: str
    """Model name."""
    gearbox: str
    """The gearbox's name."""
    source: str
    """Where the gearbox came from."""
    epicycle_version: str
    """The epicycle version that computed it."""
    _document: str

    def _summary(self) -> str:
        return f"{len(self.sun_planet_load_n)} planets, K_gamma {self.k_gamma:.4f}"

    def _columns(self) -> Dict[str, Any]:
        """One row per planet (``epicycle load-sharing --format csv``)."""
        return {
            "planet": np.arange(1, len(self.sun_planet_load_n) + 1),
            "sun_planet_load_n": self.sun_planet_load_n,
            "ring_planet_load_n": self.ring_planet_load_n,
        }


@_with_help
@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class ForcedResponse(_Result):
    """The steady response under load over sun speeds by harmonic balance (``epicycle
    response``): ``m`` meshes, ``b`` bearings, ``s`` speeds."""

    sun_rpm: FloatArray
    """Sun speeds, rpm, shape ``(s,)``."""
    mesh_hz: FloatArray
    """Mesh frequency at each speed, Hz, shape ``(s,)``."""
    mesh_names: List[str]
    """The meshes, sun-planet 1..N then ring-planet 1..N."""
    static_force_n: FloatArray
    """Mean quasi-static force per mesh, N, shape ``(m,)``."""
    static_te_pp_m: FloatArray
    """Peak-to-peak quasi-static mesh deflection (loaded static transmission error), m,
    shape ``(m,)``."""
    dynamic_factor: FloatArray
    """Largest dynamic mesh force over the static force, shape ``(m, s)``."""
    max_force_n: FloatArray
    """Largest dynamic mesh force, N, shape ``(m, s)``."""
    min_force_n: FloatArray
    """Smallest dynamic mesh force, N, shape ``(m, s)`` (below 0: contact loss)."""
    dte_pp_m: FloatArray
    """Peak-to-peak dynamic mesh deflection (dynamic transmission error), m, shape
    ``(m, s)``."""
    bearing_names: List[str]
    """The bearings and supports with translational springs."""
    bearing_max_force_n: FloatArray
    """Largest resultant bearing force, N, shape ``(b, s)``."""
    bearing_dynamic_force_n: FloatArray
    """Largest resultant of the bearing force less its mean, N, shape ``(b, s)``."""
    truncation: FloatArray
    """Truncation estimate per speed (difference from half the harmonics, relative to
    the dynamic deflection), shape ``(s,)``."""
    resolved: BoolArray
    """Where the estimate bounds the error: the stiffness is smooth or the kept harmonics
    reach the highest natural frequency, shape ``(s,)``."""
    contact_loss: BoolArray
    """Where a mesh force falls below zero (the linear result does not hold), ``(s,)``."""
    growth_rate: Optional[FloatArray]
    """Floquet growth rate per speed, 1/s, or None with ``stability=False``."""
    unstable: Optional[BoolArray]
    """Floquet unstable per speed, or None with ``stability=False``."""
    peaks: List[Dict[str, Any]]
    """The labelled peaks of the largest dynamic factor: ``sun_rpm``, ``mesh_hz``,
    ``dynamic_factor``, ``mesh``, ``mode_group``, ``mode_hz``, ``order``,
    ``excitation_hz``, ``share``."""
    harmonics: int
    """Mesh-frequency harmonics kept."""
    torque_n_m: float
    """Input torque on the sun, N m."""
    model: str
    """Model name."""
    gearbox: str
    """The gearbox's name."""
    source: str
    """Where the gearbox came from."""
    epicycle_version: str
    """The epicycle version that computed it."""
    _document: str

    def _summary(self) -> str:
        return (
            f"{len(self.sun_rpm)} speeds, largest K_v {float(self.dynamic_factor.max()):.4f}, "
            f"{len(self.peaks)} peaks, model {self.model}"
        )

    def _columns(self) -> Dict[str, Any]:
        """One row per speed (``epicycle response --format csv``)."""
        cols: Dict[str, Any] = {
            "sun_rpm": self.sun_rpm,
            "mesh_hz": self.mesh_hz,
            "truncation": self.truncation,
            "resolved": self.resolved,
            "contact_loss": self.contact_loss,
        }
        for i, name in enumerate(self.mesh_names):
            key = name.replace(" ", "_").replace("-", "_")
            cols[f"{key}_max_force_n"] = self.max_force_n[i]
            cols[f"{key}_min_force_n"] = self.min_force_n[i]
            cols[f"{key}_dynamic_factor"] = self.dynamic_factor[i]
            cols[f"{key}_dte_pp_m"] = self.dte_pp_m[i]
        for i, name in enumerate(self.bearing_names):
            key = name.replace(" ", "_").replace("-", "_")
            cols[f"{key}_max_force_n"] = self.bearing_max_force_n[i]
            cols[f"{key}_dynamic_force_n"] = self.bearing_dynamic_force_n[i]
        return cols


@_with_help
@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class ContactResponse(_Result):
    """The periodic orbits with tooth separation over a speed range, by harmonic balance and
    arclength continuation (``epicycle response --contact``): ``o`` orbits along the
    branch, which can turn back at folds."""

    sun_rpm: FloatArray
    """Sun speed of each orbit, rpm, shape ``(o,)`` (not monotonic: the branch folds)."""
    mesh_hz: FloatArray
    """Mesh frequency of each orbit, Hz, shape ``(o,)``."""
    dynamic_factor: FloatArray
    """Largest mesh force over the static force, shape ``(o,)``."""
    separated: FloatArray
    """Largest fraction of the period a mesh is out of contact, shape ``(o,)``."""
    stable: List[Optional[bool]]
    """Floquet verdict where computed (every fifth orbit and beside each fold), else None."""
    resolved: BoolArray
    """Where the harmonics reach the highest natural frequency or the orbit keeps contact."""
    folds: List[Dict[str, Any]]
    """``sun_rpm``, ``mesh_hz``, ``dynamic_factor``, ``sweep`` (``up-sweep`` or
    ``down-sweep``: the sweep that jumps there)."""
    model: str
    """Model name."""
    gearbox: str
    """The gearbox's name."""
    source: str
    """Where the gearbox came from."""
    epicycle_version: str
    """The epicycle version that computed it."""
    _document: str
    bearing_free: Optional[FloatArray] = None
    """With ``bearing_clearance``: the largest fraction of the period a planet is off its
    pin, shape ``(o,)`` (else None)."""
    bearing_force_n: Optional[FloatArray] = None
    """With ``bearing_clearance``: the largest planet-bearing force over the period, N,
    shape ``(o,)`` (else None)."""

    def _summary(self) -> str:
        return f"{len(self.sun_rpm)} orbits, {len(self.folds)} folds, model {self.model}"

    def _columns(self) -> Dict[str, Any]:
        """One row per orbit (``epicycle response --contact --format csv``)."""
        return {
            "sun_rpm": self.sun_rpm,
            "mesh_hz": self.mesh_hz,
            "dynamic_factor": self.dynamic_factor,
            "separated": self.separated,
            "stable": self.stable,
            "resolved": self.resolved,
            **(
                {"bearing_free": self.bearing_free, "bearing_force_n": self.bearing_force_n}
                if self.bearing_free is not None
                else {}
            ),
        }


@_with_help
@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class CarrierSpeedModes(_Result):
    """Modes at a carrier speed, in the frame that turns with the carrier (Coriolis and
    centripetal terms, undamped), with the gearbox's critical speeds
    (``epicycle modes --carrier-speed``).

    ``n`` modes in ascending frequency; a divergent mode is at 0 Hz with a positive growth
    rate, a flutter pair shares its frequency with growth rates of both signs.
    """

    carrier_speed_rpm: float
    """The carrier speed, rpm."""
    frequencies_hz: FloatArray
    """Frequencies as seen from the carrier, Hz, shape ``(n,)``."""
    growth_rates: FloatArray
    """Real parts of the eigenvalues, 1/s (0 within ``growth_tolerance_per_s``), shape ``(n,)``."""
    motions: List[str]
    """``rigid-body``, ``stable``, ``divergence`` or ``flutter``, per mode."""
    classes: List[str]
    """Mode class of each mode's (complex) shape."""
    stable: bool
    """True when no mode grows at this speed."""
    stiffness_index: int
    """Negative eigenvalues of ``K0 - Omega^2 K_Omega``."""
    growth_tolerance_per_s: float
    """Growth rates below this count as zero, 1/s."""
    divergence_boundaries_rpm: FloatArray
    """Carrier speeds where a frequency passes through zero, rpm."""
    unstable_ranges: List[Dict[str, Any]]
    """Unstable carrier-speed ranges: ``kind``, ``from_rpm``, ``to_rpm`` (None: beyond the
    search), ``frequency_hz``."""
    searched_to_rpm: float
    """The critical-speed search's highest carrier speed, rpm."""
    model: str
    """Model name."""
    gearbox: str
    """The gearbox's name."""
    source: str
    """Where the gearbox came from."""
    epicycle_version: str
    """The epicycle version that computed it."""
    _document: str

    def _summary(self) -> str:
        state = "stable" if self.stable else "UNSTABLE"
        return (
            f"{len(self.frequencies_hz)} modes at {self.carrier_speed_rpm:.0f} rpm "
            f"carrier, {state}, {len(self.unstable_ranges)} unstable ranges"
        )

    def _columns(self) -> Dict[str, Any]:
        """One row per mode (``epicycle modes --carrier-speed --format csv``)."""
        return {
            "number": np.arange(1, len(self.frequencies_hz) + 1),
            "frequency_hz": self.frequencies_hz,
            "growth_rate_per_s": self.growth_rates,
            "motion": self.motions,
            "class": self.classes,
        }


@_with_help
@dataclasses.dataclass(frozen=True, eq=False, repr=False)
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


@_with_help
@dataclasses.dataclass(frozen=True, eq=False, repr=False)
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
    base_period: int
    """Mesh periods after which the stiffness schedule repeats (1 when healthy)."""
    mesh_variation: Dict[str, Any]
    """The mesh stiffness variation analysed (as the file's ``[mesh_variation]``, SI)."""
    sun_ring_phase: Optional[float]
    """The sun-ring mesh phase used, mesh periods (``None`` in phase): from the involute
    geometry with the default ``phasing = "geometry"``."""
    gearbox: str
    """The gearbox's name."""
    source: str
    """Where the gearbox came from (a path, ``keyword arguments``, a built-in example)."""
    epicycle_version: str
    """The epicycle version that computed it."""
    _document: str

    def _extra(self) -> Dict[str, Any]:
        return {"response": self.response.to_dict()}

    def _summary(self) -> str:
        realised = sorted({float(x) for v in self.realised_hz.values() for x in v})
        return (
            f"{len(self.excitation_hz)} candidates, {len(realised)} realised frequencies, "
            f"eps {self.eps:g}, model {self.model}"
        )

    def _columns(self) -> Dict[str, Any]:
        """One row per candidate resonance (the command line's keys)."""
        cols: Dict[str, Any] = {
            "excitation_hz": self.excitation_hz,
            "kind": self.kind,
            "harmonic": self.harmonic,
            "mesh_order": self.mesh_order,
            "mesh_hz": self.mesh_hz,
            "sun_rpm": self.sun_rpm,
            "coupling": self.coupling,
            "instability_half_width_hz": self.instability_half_width_hz,
            "realisable": self.realisable,
            "unstable_at_eps": self.unstable_at_eps,
            "in_operating_range": self.in_operating_range,
            "realised_for": [", ".join(r) for r in self.realised_for],
        }
        for j, g in enumerate(self.groups):
            cols[f"amplitude_{g}_m"] = self.amplitudes[:, j]
        return cols


@_with_help
@dataclasses.dataclass(frozen=True, eq=False, repr=False)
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
    spectral_radius_rounding: FloatArray
    """Rounding bound of each spectral radius, shape ``(e, s)``."""
    floquet_unstable: BoolArray
    """Floquet verdict (spectral radius above 1 beyond its rounding), shape ``(e, s)``."""
    floquet_unstable_rule: str
    """The rule of ``floquet_unstable``."""
    gearbox: str
    """The gearbox's name."""
    source: str
    """Where the gearbox came from (a path, ``keyword arguments``, a built-in example)."""
    epicycle_version: str
    """The epicycle version that computed it."""
    _document: str

    def _summary(self) -> str:
        return (
            f"{len(self.eps)} eps x {len(self.sun_rpm)} speeds "
            f"({float(self.sun_rpm.min()):.0f}-{float(self.sun_rpm.max()):.0f} rpm), "
            f"{int(self.floquet_unstable.sum())} unstable, model {self.model}"
        )

    def _columns(self) -> Dict[str, Any]:
        """Long form: one row per (eps, speed) grid point."""
        e, n = len(self.eps), len(self.sun_rpm)
        return {
            "eps": np.repeat(self.eps, n),
            "sun_rpm": np.tile(self.sun_rpm, e),
            "mesh_hz": np.tile(self.mesh_hz, e),
            "spectral_radius": self.spectral_radius.reshape(-1),
            "growth_rate": self.growth_rate.reshape(-1),
            "perturbation_growth_rate": self.perturbation_growth_rate.reshape(-1),
            "floquet_unstable": self.floquet_unstable.reshape(-1),
        }

    @property
    def unstable(self) -> BoolArray:
        """Where the Floquet growth rate is positive, shape ``(e, s)``."""
        out: BoolArray = self.growth_rate > 0.0
        return out


@_with_help
@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class Campbell(_Result):
    """Campbell diagram data: excitation lines, targets (natural and realised resonance
    frequencies) and their crossings inside the speed range."""

    speed_range_sun_rpm: FloatArray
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
    operating_speed: Optional[Dict[str, Any]]
    """The gearbox's operating speed and its window, rpm (``None`` without one)."""
    mesh_harmonics: int
    """Mesh harmonics drawn."""
    bearing_geometry_given: bool
    """Whether the planet bearing geometry was given (defect lines drawn)."""
    note: Optional[str]
    """A note on what is missing, or ``None``."""
    model: str
    """Model name."""
    gearbox: str
    """The gearbox's name."""
    source: str
    """Where the gearbox came from (a path, ``keyword arguments``, a built-in example)."""
    epicycle_version: str
    """The epicycle version that computed it."""
    _document: str

    speed_range_rpm = _deprecated("speed_range_rpm", "speed_range_sun_rpm")

    def _summary(self) -> str:
        lo, hi = self.speed_range_sun_rpm
        return (
            f"{len(self.line_names)} lines, {len(self.target_names)} targets, "
            f"{len(self.crossing_sun_rpm)} crossings in {lo:.0f}-{hi:.0f} rpm"
        )

    def _columns(self) -> Dict[str, Any]:
        """One row per crossing of an excitation line with a target."""
        return {
            "sun_rpm": self.crossing_sun_rpm,
            "excitation": self.crossing_excitations,
            "order_per_sun_rev": self.crossing_orders,
            "target": self.crossing_targets,
            "target_hz": self.crossing_target_hz,
            "in_operating_range": self.crossing_in_operating_range,
        }


@_with_help
@dataclasses.dataclass(frozen=True, eq=False, repr=False)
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
    bearing_geometry_given: bool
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
    """Campbell lines, targets and crossings (the command line's ``vulnerability``)."""
    model: str
    """Model name."""
    teeth: Dict[str, int]
    """Tooth counts: ``sun``, ``planet``, ``ring``."""
    planets: int
    """Number of planets."""
    note: Optional[str]
    """A note on what is missing, or ``None``."""
    gearbox: str
    """The gearbox's name."""
    source: str
    """Where the gearbox came from (a path, ``keyword arguments``, a built-in example)."""
    epicycle_version: str
    """The epicycle version that computed it."""
    present_at_ring_sensor: List[Optional[bool]]
    """Per frequency: for the mesh harmonics and the ring-sensor mesh family (kind
    ``mesh_family``, ``h f_m + k f_c``), whether the planets' mesh phasing lets the line
    through to a sensor on the ring (the planetary sideband rule); ``None`` for the other
    kinds."""
    mode_excitation: Optional[List[Dict[str, Any]]]
    """Per mesh harmonic: ``mesh_harmonic``, ``planet_harmonics`` (the planet harmonics m of
    the modes it drives, Parker 2000) and ``families`` (``rotational``, ``translational``,
    ``planet``); ``None`` for unequally spaced planets."""
    _document: str

    bearing_geometry = _deprecated("bearing_geometry", "bearing_geometry_given")

    def _summary(self) -> str:
        return (
            f"{len(self.names)} frequencies at {self.speeds['sun_rpm']:.1f} rpm, mesh "
            f"{self.speeds['mesh_hz']:.2f} Hz, model {self.model}"
        )

    def _rows(self) -> List[Tuple[str, Any, str]]:
        return [(n, float(h), "Hz") for n, h in zip(self.names, self.hz)]

    def _columns(self) -> Dict[str, Any]:
        """One row per characteristic frequency (the command line's keys)."""
        return {
            "name": self.names,
            "kind": self.kinds,
            "frequency_hz": self.hz,
            "order_per_sun_rev": self.orders,
            "description": self.descriptions,
        }


@_with_help
@dataclasses.dataclass(frozen=True, eq=False, repr=False)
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
    extra_sensors: FloatArray
    """The further sensors' signals (``sensor_angle`` given as a list, or the file's
    ``[simulation] extra_sensors``), m/s^2, shape ``(k, t)``."""
    extra_sensor_angles_rad: List[float]
    """Their angles on the ring, rad."""
    ring_mesh_force: FloatArray
    """Ring-planet mesh force of each planet, N, shape ``(planets, t)``."""
    coordinates: Optional[FloatArray]
    """Coordinates (rad or m), shape ``(dof, t)``, when ``keep_coordinates=True``."""
    coordinate_names: List[str]
    """Coordinate names."""
    impacts_s: FloatArray
    """Times of the bearing-defect impacts, s."""
    integration_step_s: float
    """Integration step, s."""
    highest_natural_hz: float
    """Highest natural frequency of the model, Hz."""
    static_sun_mesh_deflection_m: float
    """Static deflection of the first sun-planet mesh under the load, m."""
    separation: List[Dict[str, Any]]
    """With ``contact=True``: per mesh, ``mesh``, ``separated_s`` (the time its flanks were
    apart), ``losses`` (of contact) and ``back_contacts``; else empty."""
    bearing_contact: List[Dict[str, Any]]
    """With ``bearing_clearance``: per planet, ``planet``, ``free_s`` (the time it was off
    its pin, within the clearance), ``lift_offs`` and ``max_force_n`` (its largest bearing
    force, N); else empty."""
    sensor: str
    """The path from the meshes to the sensor that ran, in words (where the sensor sits,
    its window, what the forces are divided by)."""
    settings: Dict[str, Any]
    """The settings that ran, in SI units (speeds in rpm)."""
    samples: int
    """Number of samples."""
    bearing_impacts: int
    """Number of bearing-defect impacts."""
    rms_m_per_s2: float
    """RMS of the signal, m/s^2."""
    damping_ratio: float
    """Modal damping ratio."""
    mesh_variation: Dict[str, Any]
    """The mesh stiffness variation simulated (SI)."""
    sun_ring_phase: Optional[float]
    """The sun-ring mesh phase used, mesh periods (``None`` in phase)."""
    gearbox: str
    """The gearbox's name."""
    source: str
    """Where the gearbox came from (a path, ``keyword arguments``, a built-in example)."""
    epicycle_version: str
    """The epicycle version that computed it."""
    _document: str
    _gearbox: "Gearbox"

    step_s = _deprecated("step_s", "integration_step_s")

    def _extra(self) -> Dict[str, Any]:
        """The signal's arrays beside the summary (``summary.json``)."""
        return {
            "sample_rate": self.sample_rate,
            "time_s": self.time_s,
            "sun_rpm": self.sun_rpm,
            "sun_revolutions": self.sun_revolutions,
            "acceleration": self.acceleration,
            "acceleration_clean": self.acceleration_clean,
            "ring_mesh_force": self.ring_mesh_force,
            "coordinates": self.coordinates,
            "coordinate_names": self.coordinate_names,
            "impacts_s": self.impacts_s,
        }

    def _summary(self) -> str:
        return (
            f"{self.samples} samples at {self.sample_rate:g} Hz "
            f"({self.samples / self.sample_rate:g} s), rms {self.rms_m_per_s2:.4g} m/s^2, "
            f"model {self.model}"
        )

    def _rows(self) -> List[Tuple[str, Any, str]]:
        return [
            ("gearbox", self.gearbox, ""),
            ("model", self.model, ""),
            ("samples", self.samples, ""),
            ("sample_rate", self.sample_rate, "Hz"),
            ("rms_m_per_s2", self.rms_m_per_s2, "m/s^2"),
            ("integration_step_s", self.integration_step_s, "s"),
            ("highest_natural_hz", self.highest_natural_hz, "Hz"),
            ("static_sun_mesh_deflection_m", self.static_sun_mesh_deflection_m, "m"),
            ("bearing_impacts", self.bearing_impacts, ""),
        ]

    def _columns(self) -> Dict[str, Any]:
        """The time series: one row per sample."""
        cols: Dict[str, Any] = {
            "time_s": self.time_s,
            "sun_rpm": self.sun_rpm,
            "sun_revolutions": self.sun_revolutions,
            "acceleration": self.acceleration,
            "acceleration_clean": self.acceleration_clean,
        }
        for i, row in enumerate(self.ring_mesh_force):
            cols[f"ring_mesh_force_{i + 1}_N"] = row
        return cols

    @property
    def run_up(self) -> bool:
        """Whether the sun speed ramps (a run-up) rather than stays constant."""
        return bool(self.settings.get("speed", {}).get("kind") == "run-up")

    def peaks(self, count: Integer = 15) -> "Peaks":
        """The ``count`` strongest peaks, labelled with the characteristic frequencies,
        as ``epicycle simulate`` prints them (and writes ``peaks.csv``): of the order
        spectrum (orders of the sun shaft) for a run-up, else of the amplitude spectrum,
        labelled at the highest speed."""
        d = self._gearbox._core.peaks(
            self.acceleration,
            self.sample_rate,
            self.sun_revolutions,
            float(np.max(self.sun_rpm)),
            self.run_up,
            count,
        )
        return Peaks(**d)

    def welch(
        self, segment: Optional[Integer] = None, overlap: Real = 0.5
    ) -> Tuple[FloatArray, FloatArray]:
        """Welch PSD of the signal (as ``welch.csv``): ``(freq_hz, psd in (m/s^2)^2/Hz)``."""
        return welch(self.acceleration, self.sample_rate, segment, overlap)

    def spectrogram(
        self, segment: Optional[Integer] = None, overlap: Real = 0.5
    ) -> Tuple[FloatArray, FloatArray, FloatArray]:
        """Spectrogram of the signal (as ``spectrogram.csv``): ``(time_s, freq_hz,
        amplitude in m/s^2 of shape (time, freq))``."""
        return spectrogram(self.acceleration, self.sample_rate, segment, overlap)

    def order_spectrum(
        self, samples_per_rev: Optional[Integer] = None
    ) -> Tuple[FloatArray, FloatArray]:
        """Order spectrum (orders of the sun shaft) of the signal with its mean removed
        (as ``order_spectrum.csv`` of a run-up): ``(order, amplitude in m/s^2)``."""
        x = self.acceleration - float(np.mean(self.acceleration))
        return order_spectrum(x, self.sample_rate, self.sun_revolutions, samples_per_rev)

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


@_with_help
@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class Peaks(_Result):
    """The strongest spectrum peaks of a simulation, labelled (``epicycle simulate``)."""

    axis: str
    """What ``at`` is: ``freq (Hz)`` or ``order`` (per sun revolution)."""
    at: FloatArray
    """Peak frequency, Hz (or order), shape ``(p,)``."""
    amplitude: FloatArray
    """Peak amplitude, m/s^2, shape ``(p,)``."""
    label: List[Optional[str]]
    """The characteristic frequency matched, or ``None``."""
    label_at: List[Optional[float]]
    """Its frequency, Hz (or order), or ``None``."""
    table: str
    """The table as ``epicycle simulate`` prints it."""
    csv: str
    """The CSV ``epicycle simulate`` writes to ``peaks.csv``."""

    def _summary(self) -> str:
        return f"{len(self.at)} peaks ({self.axis})"

    def _columns(self) -> Dict[str, Any]:
        return {"at": self.at, "amplitude": self.amplitude, "label": self.label,
                "label_at": self.label_at}


@_with_help
@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class MeshStiffness(_Result):
    """The mesh stiffness over one carrier revolution (``epicycle stiffness``); ``t``
    samples, one row per mesh."""

    model: str
    """Model name."""
    mesh_variation: Dict[str, Any]
    """The mesh stiffness variation (SI)."""
    sun_ring_phase: Optional[float]
    """The sun-ring mesh phase used, mesh periods (``None`` in phase)."""
    contact_ratio: Dict[str, float]
    """Contact ratios ``sun_planet`` and ``ring_planet``."""
    mesh_hz: Optional[float]
    """Mesh frequency at the operating speed, Hz (``None`` without one)."""
    tau_mesh_periods: FloatArray
    """Time in mesh periods, shape ``(t,)``."""
    carrier_angle_deg: FloatArray
    """Carrier angle, deg, shape ``(t,)``."""
    time_s: Optional[FloatArray]
    """Time at the operating speed, s (``None`` without one)."""
    meshes: List[str]
    """Mesh names (``sun-planet 1``, ...)."""
    healthy_N_per_m: FloatArray
    """Healthy stiffness of each mesh, N/m, shape ``(meshes, t)``."""
    damaged_N_per_m: List[Optional[FloatArray]]
    """Damaged stiffness of each mesh, N/m (``None`` for a healthy mesh)."""
    gearbox: str
    """The gearbox's name."""
    source: str
    """Where the gearbox came from (a path, ``keyword arguments``, a built-in example)."""
    epicycle_version: str
    """The epicycle version that computed it."""
    _document: str

    def _summary(self) -> str:
        return f"{len(self.meshes)} meshes x {len(self.tau_mesh_periods)} samples"

    def _columns(self) -> Dict[str, Any]:
        cols: Dict[str, Any] = {
            "tau_mesh_periods": self.tau_mesh_periods,
            "carrier_angle_deg": self.carrier_angle_deg,
        }
        if self.time_s is not None:
            cols["time_s"] = self.time_s
        for name, h, d in zip(self.meshes, self.healthy_N_per_m, self.damaged_N_per_m):
            cols[f"{name} healthy_N_per_m"] = h
            if d is not None:
                cols[f"{name} damaged_N_per_m"] = d
        return cols


def _provenance(doc: Dict[str, Any]) -> Dict[str, Any]:
    return {
        "gearbox": doc["gearbox"],
        "source": doc["source"],
        "epicycle_version": doc["epicycle_version"],
    }


def _merge(base: Dict[str, Any], changes: Dict[str, Any]) -> Dict[str, Any]:
    """``base`` with ``changes``: nested dicts merge, ``None`` removes a field (its
    default applies), anything else replaces."""
    out = dict(base)
    for k, v in changes.items():
        if v is None:
            out.pop(k, None)
        elif isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = v
    return out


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
        """The gearbox's file fields, as ``Gearbox(**fields)`` takes them:
        ``Gearbox(**g.to_dict()) == g``. These are the fields the gearbox was read
        from (the file's table, the keyword arguments or the example), values with
        units as strings as written (``"22.85 mm"``), bare numbers SI, with the model
        override as ``model``. For the validated gearbox in SI numbers see
        :meth:`to_si_dict`."""
        out: Dict[str, Any] = self._core.fields()
        return out

    def to_si_dict(self) -> Dict[str, Any]:
        """The validated gearbox in SI units (m, kg, kg m^2, N/m, rad, rad/s) as plain
        data: every field with its default filled in (not a form ``Gearbox()`` takes)."""
        out: Dict[str, Any] = json.loads(self._core.to_json())
        return out

    def replace(self, **changes: Any) -> "Gearbox":
        """A new gearbox with the given file fields changed, validated by the same
        rules: ``g.replace(sun={"teeth": 25})`` changes the sun's tooth count and keeps
        its other fields (nested dicts merge; ``None`` removes a field so that its
        default applies; anything else replaces). ``model=...`` changes the model."""
        return Gearbox(**_merge(self.to_dict(), changes))

    def natural_frequencies(self) -> FloatArray:
        """The natural frequencies alone, Hz, ascending (rigid-body modes 0 Hz), for
        design sweeps: the eigenvalues of ``K a = w^2 M a`` without the shapes and
        checks of :meth:`modes` (the same values to rounding). The model's matrices are
        built once per gearbox."""
        return self._core.natural_frequencies()

    def mesh_stiffness(self, samples: Integer = 20, fault: Optional[str] = None) -> MeshStiffness:
        """The mesh stiffness k(t) of every mesh over one carrier revolution
        (``epicycle stiffness``), ``samples`` per mesh period (1 to 10000). ``fault`` puts
        a damaged tooth in place of the gearbox's, in the ``--fault`` syntax
        (``"sun-tooth:depth=0.3"``; with ``[gears]`` in physical units:
        ``"sun-tooth:crack=1mm"``, ``"ring-tooth:spall=2mm,spall_depth=0.2mm"``,
        ``"planet-tooth:chip=1mm"``, ``"sun-tooth:broken"``)."""
        doc = json.loads(self._core.mesh_stiffness(samples, fault))
        meshes = doc["meshes"]
        return MeshStiffness(
            model=doc["model"],
            mesh_variation=doc["mesh_variation"],
            contact_ratio=doc["contact_ratio"],
            sun_ring_phase=doc["sun_ring_phase"],
            mesh_hz=doc["mesh_hz"],
            tau_mesh_periods=np.array(doc["tau_mesh_periods"], dtype=np.float64),
            carrier_angle_deg=np.array(doc["carrier_angle_deg"], dtype=np.float64),
            time_s=None if doc["time_s"] is None else np.array(doc["time_s"], dtype=np.float64),
            meshes=[m["mesh"] for m in meshes],
            healthy_N_per_m=np.array([m["healthy_N_per_m"] for m in meshes], dtype=np.float64),
            damaged_N_per_m=[
                None if m["damaged_N_per_m"] is None
                else np.array(m["damaged_N_per_m"], dtype=np.float64)
                for m in meshes
            ],
            _document=json.dumps(doc),
            **_provenance(doc),
        )

    def mesh_pairs(self, samples: Integer = 20) -> Dict[str, Any]:
        """The mesh stiffness from the tooth geometry, pair by pair (``epicycle stiffness
        --pairs --format json``): for the sun-planet and ring-planet meshes over one mesh
        period (``samples`` instants), the total stiffness (N/m) and, for every tooth pair
        in contact, its stiffness, load share, contact radii and the stiffness of each term
        (bending, shear, axial, fillet foundation of each tooth, Hertz). Needs a
        ``[gears]`` section (``Gearbox.replace(gears={"face_width": "20 mm"})``)."""
        result: Dict[str, Any] = json.loads(self._core.mesh_pairs(samples))
        return result

    def tooth_damage(self, fault: str) -> Dict[str, Any]:
        """A damaged tooth in physical units (the ``--fault`` syntax; needs ``[gears]``:
        ``"sun-tooth:crack=1mm,angle=45deg"``, ``"planet-tooth:planet=2,spall=2mm,
        spall_depth=0.2mm,flank=ring"``, ``"ring-tooth:chip=1mm"``,
        ``"sun-tooth:broken"``) by the potential-energy method: ``damage``, the equivalent
        window the analyses use (``depth``, ``extent`` in mesh periods; a planet's
        ``ring_mesh``), and ``windows``, per mesh the tooth meets (``kind``: ``external``
        sun-planet, ``internal`` ring-planet), the healthy and damaged stiffness (N/m) at
        the instants ``u`` (mesh periods from its pair's first contact), their ``ratio``,
        ``mean_loss`` and ``min_ratio``. The arrays are numpy arrays."""
        doc: Dict[str, Any] = json.loads(self._core.tooth_damage(fault))
        for w in doc["windows"]:
            for key in ("u", "healthy", "damaged", "ratio"):
                w[key] = np.array(w[key], dtype=np.float64)
        return doc

    def diagnose(
        self,
        x: ArrayLike,
        sample_rate: Real,
        speed: Optional[Quantity] = None,
        speed_range: Optional[Tuple[Quantity, Quantity]] = None,
        exact_speed: bool = False,
        tacho: Optional[ArrayLike] = None,
        pulses_per_rev: Optional[Real] = None,
        tacho_shaft: Optional[str] = None,
        baseline: Optional[ArrayLike] = None,
        harmonics: Optional[Integer] = None,
    ) -> "Diagnosis":
        """Diagnoses the record ``x`` of a sensor on the ring, sampled at
        ``sample_rate`` Hz, as ``epicycle diagnose``: the speed from ``tacho`` (a
        tachometer channel, ``pulses_per_rev`` per turn of ``tacho_shaft``, "sun" or
        "carrier"), or ``speed`` taken as exact with ``exact_speed``, or estimated from
        the signal within +-20 % of ``speed`` (default: the file's) or within
        ``speed_range``; ``baseline`` (a healthy record of the same gearbox, same
        sample rate) turns the verdict into a comparison."""
        d = self._core.diagnose(
            x,
            sample_rate,
            speed,
            speed_range,
            exact_speed,
            tacho,
            pulses_per_rev,
            tacho_shaft,
            baseline,
            harmonics,
        )
        return Diagnosis(d)

    def equations(self) -> Dict[str, Any]:
        """The equations of motion derived from the model's energy terms, as
        ``epicycle equations --format json``: ``coordinates``, ``parameters`` (SI),
        ``kinetic``, ``strain``, ``deflections``, ``text`` and ``latex`` (one equation per
        coordinate) and ``notes``."""
        out: Dict[str, Any] = json.loads(self._core.equations())
        return out

    def report(
        self,
        folder: Union[str, "os.PathLike[str]"],
        grid: Optional[Tuple[Integer, Integer]] = None,
        duration: Optional[Quantity] = None,
        sample_rate: Optional[Quantity] = None,
        progress: Optional[Progress] = None,
    ) -> str:
        """Writes the report (``epicycle report``: every analysis as figures in one
        HTML page) into ``folder``, with the command line's defaults; ``grid`` (speeds,
        eps values) of the stability map (default 60 x 60), ``duration`` (s) and
        ``sample_rate`` (Hz) of the simulation change them. Returns the path of
        ``report.html``. Existing files of the folder are replaced. ``progress`` is
        called with the fraction done; Ctrl-C interrupts it."""
        written = self._core.report(os.fspath(folder), grid, duration, sample_rate, progress)
        return written[0]

    def matrices(self) -> Dict[str, FloatArray]:
        """The model's ``mass``, mean ``stiffness`` and ``mesh_stiffness`` matrices (SI,
        DOF order), each of shape ``(dof, dof)``."""
        return self._core.matrices()

    def load_sharing(
        self,
        torque: Optional[Quantity] = None,
        pin_errors: Optional[Union[str, Sequence[str]]] = None,
        tolerance: Optional[Quantity] = None,
        samples: Integer = 2000,
        seed: Integer = 1,
        runout: Optional[Union[str, Sequence[str]]] = None,
        tooth_thickness: Optional[Union[str, Sequence[str]]] = None,
        runout_tolerance: Optional[str] = None,
        thickness_tolerance: Optional[Quantity] = None,
    ) -> LoadSharing:
        """The planets' quasi-static loads under ``torque`` (on the sun, default 100 N m)
        with pin position errors ``pin_errors`` in the ``--pin-error`` syntax
        (``"1:tangential=20um,radial=-5um"``), run-outs ``runout`` in the ``--runout``
        syntax (``"sun:eccentricity=10um,angle=30deg"``, ``"2:runout=20um"``; the loads are
        then the worst over the rotation) and tooth-thickness deviations
        ``tooth_thickness`` (``"2:-20um"``), the mesh load factor, and with ``tolerance``
        (a true-position diameter, e.g. ``"20 um"``), ``runout_tolerance`` (``"20um"`` or
        ``"sun=20um,planets=15um"``) or ``thickness_tolerance`` (a band's width) the
        distribution of K_gamma over ``samples`` random error sets from ``seed``
        (``epicycle load-sharing``). Bare torques are in N m, bare lengths in m."""
        d = self._core.load_sharing(
            torque,
            pin_errors,
            tolerance,
            samples,
            seed,
            runout,
            tooth_thickness,
            runout_tolerance,
            thickness_tolerance,
        )
        doc = json.loads(d["document"])
        return LoadSharing(
            torque_n_m=doc["torque_n_m"],
            sun_planet_load_n=d["sun_planet_load_n"],
            ring_planet_load_n=d["ring_planet_load_n"],
            k_gamma=doc["k_gamma"],
            k_gamma_ring=doc["k_gamma_ring"],
            contact_loss=doc["contact_loss"],
            rotation=doc["rotation"],
            monte_carlo=doc["monte_carlo"],
            k_gamma_samples=d["k_gamma_samples"],
            model=doc["model"],
            _document=d["document"],
            **_provenance(doc),
        )

    def response(
        self,
        speeds_rpm: ArrayLike,
        torque: Optional[Quantity] = None,
        harmonics: Optional[Integer] = None,
        stability: bool = True,
        progress: Optional[Progress] = None,
        transmission_error: Optional[TransmissionErrorArg] = None,
    ) -> ForcedResponse:
        """The steady periodic response under ``torque`` (on the sun, default 100 N m) at
        each sun speed of ``speeds_rpm`` (numbers in rpm) by harmonic balance with
        ``harmonics`` mesh harmonics (default 12): dynamic mesh forces and factors,
        transmission errors, bearing forces, labelled peaks, and with ``stability`` the
        Floquet growth rate per speed (``epicycle response``; docs/forced-response.md).
        ``transmission_error`` (e.g. ``"2 um"``, or a list of peaks at mesh harmonics 1, 2,
        ...: ``["2 um", "0.5 um"]``, of every mesh; or a dict of each kind of mesh's:
        ``{"sun_planet": "2 um", "ring_planet": ["1 um", "0.3 um"]}``) adds the meshes'
        unloaded transmission error, each in its own phase. Runs without the GIL, in parallel;
        ``progress`` gets the fraction done."""
        d = self._core.response(
            speeds_rpm, torque, harmonics, bool(stability), progress, transmission_error
        )
        doc = json.loads(d["document"])
        r = doc["response"]
        return ForcedResponse(
            sun_rpm=d["sun_rpm"],
            mesh_hz=d["mesh_hz"],
            mesh_names=[m["name"] for m in r["meshes"]],
            static_force_n=np.array([m["static_force_n"] for m in r["meshes"]]),
            static_te_pp_m=np.array([m["static_te_pp_m"] for m in r["meshes"]]),
            dynamic_factor=d["dynamic_factor"],
            max_force_n=d["max_force_n"],
            min_force_n=d["min_force_n"],
            dte_pp_m=d["dte_pp_m"],
            bearing_names=[b["name"] for b in r["bearings"]],
            bearing_max_force_n=d["bearing_max_force_n"],
            bearing_dynamic_force_n=d["bearing_dynamic_force_n"],
            truncation=d["truncation"],
            resolved=np.array(r["resolved"], dtype=bool),
            contact_loss=np.array(r["contact_loss"], dtype=bool),
            growth_rate=None if r["growth_rate"] is None else np.array(r["growth_rate"]),
            unstable=None if r["unstable"] is None else np.array(r["unstable"], dtype=bool),
            peaks=r["peaks"],
            harmonics=r["harmonics"],
            torque_n_m=r["torque_nm"],
            model=doc["model"],
            _document=d["document"],
            **_provenance(doc),
        )

    def contact_response(
        self,
        speeds_rpm: ArrayLike,
        torque: Optional[Quantity] = None,
        harmonics: Optional[Integer] = None,
        backlash: Optional[Quantity] = None,
        stability: bool = True,
        transmission_error: Optional[TransmissionErrorArg] = None,
        bearing_clearance: Optional[Quantity] = None,
    ) -> ContactResponse:
        """The periodic orbits with tooth separation (and back-flank contact after
        ``backlash``) between the two sun speeds ``speeds_rpm`` (rpm), traced by arclength
        continuation with their folds and Floquet stability (``epicycle response
        --contact``; docs/forced-response.md); ``transmission_error`` (e.g. ``"2 um"``, a
        list of peaks at mesh harmonics 1, 2, ..., or a dict of each kind of mesh's, as
        :meth:`response` takes it) adds the meshes' unloaded transmission error, the flanks
        touching while the deflection exceeds it; ``bearing_clearance`` (e.g. ``"20 um"``)
        gives every planet bearing that radial clearance (``--bearing-clearance``; not with
        the torsional model)."""
        d = self._core.contact_response(
            speeds_rpm,
            torque,
            harmonics,
            backlash,
            bool(stability),
            transmission_error,
            bearing_clearance,
        )
        doc = json.loads(d["document"])
        r = doc["contact_response"]
        return ContactResponse(
            sun_rpm=d["sun_rpm"],
            mesh_hz=d["mesh_hz"],
            dynamic_factor=d["dynamic_factor"],
            separated=d["separated"],
            stable=r["stable"],
            resolved=np.array(r["resolved"], dtype=bool),
            folds=r["folds"],
            model=doc["model"],
            _document=d["document"],
            bearing_free=d.get("bearing_free"),
            bearing_force_n=d.get("bearing_force_n"),
            **_provenance(doc),
        )

    def carrier_speed_modes(
        self, carrier_speed: Quantity, critical_up_to: Optional[Quantity] = None
    ) -> CarrierSpeedModes:
        """Modes at ``carrier_speed`` in the carrier frame, with the Coriolis and
        centripetal terms of the turning carrier, and the critical speeds (divergence and
        flutter) searched up to ``critical_up_to`` (default 1.25 times the highest
        divergence boundary) (``epicycle modes --carrier-speed``). Bare speeds are in rpm.
        Either sense of rotation gives the same modes: give the speed's size."""
        d = self._core.carrier_speed_modes(carrier_speed, critical_up_to)
        doc = json.loads(d["document"])
        crit = doc["critical_speeds"]
        return CarrierSpeedModes(
            carrier_speed_rpm=doc["carrier_speed_rpm"],
            frequencies_hz=d["frequencies_hz"],
            growth_rates=d["growth_rates"],
            motions=d["motions"],
            classes=d["classes"],
            stable=doc["stable"],
            stiffness_index=doc["stiffness_index"],
            growth_tolerance_per_s=doc["growth_tolerance_per_s"],
            divergence_boundaries_rpm=d["divergence_boundaries_rpm"],
            unstable_ranges=crit["unstable_ranges"],
            searched_to_rpm=crit["searched_to_rpm"],
            model=doc["model"],
            _document=d["document"],
            **_provenance(doc),
        )

    def modes(self) -> Modes:
        """Natural frequencies and M-orthonormal modes (``epicycle modes``)."""
        d = self._core.modes()
        doc = json.loads(d["document"])
        d["axis_inertia_kg_m2"] = d.pop("axis_inertia")
        d["effective_mass_ratio_sum"] = d.pop("effective_mass_sum")
        d["_document"] = d.pop("document")
        return Modes(
            dof=doc["dof"],
            model_description=doc["model_description"],
            normalisation=doc["normalisation"],
            **_provenance(doc),
            **d,
        )

    def resonances(
        self,
        response_points: Optional[Integer] = None,
        response_max_hz: Optional[Real] = None,
        progress: Optional[Progress] = None,
    ) -> Resonances:
        """Possible and realised resonances (``epicycle resonances``) with the first-order
        response on ``response_points`` mesh frequencies up to ``response_max_hz`` Hz
        (default: the gearbox's ``[perturbation] grid_points``, up to 1.1 times the
        highest realisable resonance). ``progress`` is called with the fraction done
        (0, then 1); Ctrl-C interrupts the wait."""
        d = self._core.resonances(response_points, response_max_hz, progress)
        d["response"] = FrequencyResponse(**d["response"])
        doc = json.loads(d["document"])
        d["_document"] = d.pop("document")
        return Resonances(
            base_period=doc["analysis"]["base_period"],
            mesh_variation=doc["mesh_variation"],
            sun_ring_phase=doc["sun_ring_phase"],
            **_provenance(doc),
            **d,
        )

    def stability(
        self, speeds_rpm: ArrayLike, eps: ArrayLike, progress: Optional[Progress] = None
    ) -> StabilityMap:
        """Floquet stability map (``epicycle stability``) on sun speeds ``speeds_rpm``
        (numbers in rpm, positive: a list, a numpy array or one number, as every bare
        speed of the package) times ``eps`` values (in [0, 1)); the work runs without the
        GIL, in parallel. ``progress`` is called with the fraction of grid points done
        (about every 50 ms); Ctrl-C (``KeyboardInterrupt``) stops it within a grid
        point."""
        d = self._core.stability(speeds_rpm, eps, progress)
        doc = json.loads(d["document"])
        d["_document"] = d.pop("document")
        return StabilityMap(
            floquet_unstable_rule=doc["floquet_unstable_rule"], **_provenance(doc), **d
        )

    def frequencies(
        self,
        speed: Optional[Quantity] = None,
        speed_range: Optional[Union[Tuple[Quantity, Quantity], ArrayLike]] = None,
        harmonics: Integer = 5,
        sidebands: Integer = 3,
        progress: Optional[Progress] = None,
    ) -> Frequencies:
        """Characteristic frequencies at sun speed ``speed`` (default: the gearbox's
        operating speed, or the middle of its range) and the vulnerability/Campbell data
        over ``speed_range`` ``(low, high)`` (default: the gearbox's range, or 0 to twice
        the operating speed) (``epicycle frequencies``). Bare speeds are in rpm
        (``speed=1500`` is ``"1500 rpm"``). ``progress`` is called with the fraction done
        (0, then 1); Ctrl-C interrupts the wait."""
        d = self._core.frequencies(speed, speed_range, harmonics, sidebands, progress)
        doc = json.loads(d.pop("document"))
        ch, vu = doc["characteristic"], doc["vulnerability"]
        cb = d["campbell"]
        cb["speed_range_sun_rpm"] = cb.pop("speed_range_rpm")
        d["campbell"] = Campbell(
            operating_speed=vu["operating_speed"],
            mesh_harmonics=vu["mesh_harmonics"],
            bearing_geometry_given=vu["bearing_geometry_given"],
            note=vu["note"],
            model=vu["model"],
            _document=json.dumps(vu),
            **_provenance(vu),
            **cb,
        )
        d["bearing_geometry_given"] = d.pop("bearing_geometry")
        return Frequencies(
            model=ch["model"],
            teeth=ch["teeth"],
            planets=ch["planets"],
            note=ch["note"],
            present_at_ring_sensor=[x["present_at_ring_sensor"] for x in ch["frequencies"]],
            mode_excitation=ch["mode_excitation"],
            _document=json.dumps(doc),
            **_provenance(ch),
            **d,
        )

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
        sensor_angle: Optional[Union[Quantity, Sequence[Quantity]]] = None,
        sensor_window: Optional[str] = None,
        sensor_width: Optional[Quantity] = None,
        housing: Optional[Union[str, "os.PathLike[str]", Sequence[Mapping[str, Any]]]] = None,
        keep_coordinates: bool = False,
        progress: Optional[Progress] = None,
        contact: Optional[bool] = None,
        backlash: Optional[Quantity] = None,
        transmission_error: Optional[TransmissionErrorArg] = None,
        bearing_clearance: Optional[Quantity] = None,
    ) -> Simulation:
        """Simulates the accelerometer signal on the ring housing (``epicycle simulate``).

        ``speed`` (constant sun speed) or ``run_up`` (a linear ramp ``(from, to)``),
        bare numbers in rpm; ``duration`` (s), ``sample_rate`` (Hz), ``torque`` (N m, zero
        or positive: it acts in the direction that presses the teeth together, and a
        negative one raises :class:`InputError`) and ``sensor_angle`` (rad) take bare
        numbers in SI units; every one takes a string with units. ``faults``: one fault
        or a list of them in the ``--fault`` syntax (``"sun-tooth:depth=0.3"``);
        ``damping`` ``"modal"`` or ``"rayleigh"``; ``seed`` an integer from 0;
        ``sensor_angle`` may be a list: the main sensor, then further ones
        (``Simulation.extra_sensors``);
        ``sensor_window`` how the sensor hears each passing planet, ``"gaussian"``,
        ``"hann"`` or ``"distance"``, ``sensor_width`` its width (rad, or a string with
        units). ``housing`` is the path from the ring to the sensor: a list of housing
        modes, each a dict ``{"frequency": "2 kHz", "damping": 0.02, "mass": "5 kg"}``
        (damping 0.02 and the ring's mass when left out; ``[]`` for the ring's mass alone),
        or the path of the ``ring_modes.json`` that ``epicycle fe --ring-modes`` writes (the
        ring's elastic modes; the window is then not used). Options left as ``None`` take
        the gearbox's ``[simulation]`` values, then
        1 s, 51.2 kHz, 100 N m, no noise, seed 1, modal damping, sensor at 0 deg, a
        Gaussian window a quarter of the planet spacing wide (Hann: half). The integration runs
        without the GIL; ``progress`` is called with the fraction simulated (about every
        50 ms) and Ctrl-C (``KeyboardInterrupt``) stops it. ``contact=True`` lets the
        teeth separate (a mesh transmits force only in compression; ``backlash``, a length,
        where the back flanks meet), and ``Simulation.separation`` says how long each mesh
        was apart. ``transmission_error`` (``"2 um"``, a list of peaks at mesh harmonics 1,
        2, ..., or a dict of each kind of mesh's, as :meth:`response` takes it) adds the
        meshes' unloaded transmission error, each in its own phase.
        ``bearing_clearance`` (a length, ``"20 um"``) gives every planet bearing that radial
        clearance (not with the torsional model): the run starts with each planet pressed on
        its pin by the load, and ``Simulation.bearing_contact`` says how long each planet
        was off its pin and its largest bearing force.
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
            sensor_window,
            sensor_width,
            housing,
            keep_coordinates,
            progress,
            contact,
            backlash,
            transmission_error,
            bearing_clearance,
        )
        d["settings"] = json.loads(d["settings"])
        d["separation"] = json.loads(d["separation"])
        d["bearing_contact"] = json.loads(d["bearing_contact"])
        doc = json.loads(d["document"])
        d["_document"] = d.pop("document")
        d["integration_step_s"] = d.pop("step_s")
        return Simulation(
            samples=doc["samples"],
            bearing_impacts=doc["bearing_impacts"],
            rms_m_per_s2=doc["rms_m_per_s2"],
            damping_ratio=doc["damping_ratio"],
            mesh_variation=doc["mesh_variation"],
            sun_ring_phase=doc["sun_ring_phase"],
            sensor=doc["sensor"],
            _gearbox=self,
            **_provenance(doc),
            **d,
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Gearbox):
            return NotImplemented
        return self._core.same_as(other._core)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (
            f"<Gearbox {self.name!r}: {self.planets} planets, model {self.model}, "
            f"{self.dof} dof, from {self.source}>"
        )

    def _repr_html_(self) -> str:
        d = self.to_si_dict()
        rows: List[Tuple[str, Any, str]] = [
            ("name", self.name, ""),
            ("source", self.source, ""),
            ("model", self.model, f"{self.dof} dof"),
            ("planets", self.planets, ""),
        ]
        units = {"pitch_radius": "m", "mass": "kg", "inertia": "kg m^2", "teeth": ""}
        for part in ("sun", "planet", "ring", "carrier"):
            section = d.get(part)
            if isinstance(section, dict):
                for key, value in section.items():
                    if isinstance(value, (int, float)) and not isinstance(value, bool):
                        rows.append((f"{part}.{key}", value, units.get(key, "SI")))
        if isinstance(d.get("pressure_angle"), (int, float)):
            rows.append(("pressure_angle", math.degrees(d["pressure_angle"]), "deg"))
        for part, key in (
            ("sun_planet_mesh", "value"),
            ("ring_planet_mesh", "value"),
            ("planet_bearing", "radial"),
            ("planet_bearing", "tangential"),
        ):
            value = (d.get(part) or {}).get(key)
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                rows.append((f"{part}.{key}", value, "N/m"))
        if isinstance(d.get("damping_ratio"), (int, float)):
            rows.append(("damping_ratio", d["damping_ratio"], ""))
        return _html_table(repr(self), rows)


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


def welch(
    x: ArrayLike,
    sample_rate: Real,
    segment: Optional[Integer] = None,
    overlap: Real = 0.5,
) -> Tuple[FloatArray, FloatArray]:
    """Welch power spectral density of ``x`` sampled at ``sample_rate`` Hz (Hann
    segments of ``segment`` samples, default 16384 or the signal's length, overlapping
    by ``overlap``, a fraction in [0, 1)): ``(freq_hz, psd)``, psd in units of ``x``
    squared per Hz (its integral is the variance)."""
    return _epicycle.welch(x, sample_rate, segment, overlap)


def spectrogram(
    x: ArrayLike,
    sample_rate: Real,
    segment: Optional[Integer] = None,
    overlap: Real = 0.5,
) -> Tuple[FloatArray, FloatArray, FloatArray]:
    """Short-time amplitude spectra of ``x`` (Hann segments of ``segment`` samples,
    default 4096 or the signal's length, overlapping by ``overlap``): ``(time_s, freq_hz,
    amplitude)``, ``amplitude[time, freq]`` in the units of ``x``, ``time_s`` each
    segment's centre."""
    return _epicycle.spectrogram(x, sample_rate, segment, overlap)


class Diagnosis:
    """A diagnosis (``Gearbox.diagnose``, ``epicycle.diagnose``): ``verdict`` (one dict
    per component: ``component``, ``status`` "alarm"/"ok"/"not assessed", ``summary``,
    ``evidence``), ``families`` (each predicted family's level in dB above the local
    noise floor, with its lines), ``averages`` (condition indicators of the carrier,
    sun and planet averages), ``speed``, ``envelope_band``; the spectra and averages as
    numpy arrays; ``document`` the whole result as ``epicycle diagnose`` writes it in
    diagnosis.json."""

    def __init__(self, d: Dict[str, Any]) -> None:
        self.document: Dict[str, Any] = json.loads(d.pop("document"))
        self.verdict: List[Dict[str, Any]] = self.document["verdict"]
        self.families: List[Dict[str, Any]] = self.document["families"]
        self.averages: List[Dict[str, Any]] = self.document["averages"]
        self.speed: Dict[str, Any] = self.document["speed"]
        self.envelope_band: Dict[str, Any] = self.document["envelope_band"]
        self.spectrum_hz: FloatArray = d["spectrum_hz"]
        self.spectrum: FloatArray = d["spectrum"]
        self.order: FloatArray = d["order"]
        self.order_spectrum: FloatArray = d["order_spectrum"]
        self.envelope_order: FloatArray = d["envelope_order"]
        self.envelope_order_spectrum: FloatArray = d["envelope_order_spectrum"]
        self.carrier_average: Optional[FloatArray] = d.get("carrier_average")
        self.sun_average: Optional[FloatArray] = d.get("sun_average")
        self.planet_averages: List[FloatArray] = d.get("planet_averages", [])

    def status(self, component: str) -> str:
        """The status of ``component`` ("sun", "planets", "ring", "planet bearings")."""
        for v in self.verdict:
            if v["component"] == component:
                return str(v["status"])
        raise KeyError(component)

    def alarms(self) -> List[str]:
        """The components in alarm."""
        return [str(v["component"]) for v in self.verdict if v["status"] == "alarm"]

    def to_dict(self) -> Dict[str, Any]:
        """The whole result (as diagnosis.json holds it)."""
        return dict(self.document)

    def __repr__(self) -> str:
        rows = ", ".join(f"{v['component']}: {v['status']}" for v in self.verdict)
        return f"Diagnosis({rows}; sun {self.speed['sun_rpm_mean']:.1f} rpm, {self.speed['source']})"


def diagnose(
    x: ArrayLike,
    sample_rate: Real,
    gearbox: Optional["Gearbox"] = None,
    **options: Any,
) -> Diagnosis:
    """Diagnoses the record ``x`` (numpy array) of a sensor on the ring of ``gearbox``
    (default: the built-in example ``paper``); ``options`` as ``Gearbox.diagnose``."""
    g = gearbox if gearbox is not None else example()
    return g.diagnose(x, sample_rate, **options)


def order_spectrum(
    x: ArrayLike,
    sample_rate: Real,
    shaft_revolutions: ArrayLike,
    samples_per_rev: Optional[Integer] = None,
) -> Tuple[FloatArray, FloatArray]:
    """Order spectrum: ``x`` resampled at ``samples_per_rev`` (default 256) points per
    revolution of a shaft whose revolutions at each sample are ``shaft_revolutions``
    (increasing), then its amplitude spectrum: ``(order, amplitude)``, order in events
    per revolution."""
    return _epicycle.order_spectrum(x, sample_rate, shaft_revolutions, samples_per_rev)


def envelope_spectrum(
    x: ArrayLike, sample_rate: float, band: Optional[Tuple[float, float]] = None
) -> Tuple[FloatArray, FloatArray]:
    """Envelope spectrum of ``x`` (band-passed to ``band`` Hz first when given):
    ``(freq_hz, amplitude)``."""
    return _epicycle.envelope_spectrum(x, sample_rate, band)
