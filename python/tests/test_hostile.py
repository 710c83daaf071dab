"""Hostile input to the Python package (issue 11).

Every argument of every public function and method, and a structured-mutation fuzz of
the gearbox fields (as keyword arguments and as TOML files) and of the analysis options.
Each call must either raise ``epicycle.InputError`` naming the field or argument (its
path, the value and the rule), or return a result whose every number is finite. An
``epicycle.AnalysisError`` is accepted only when its message states a numerical cause.
Never ``OverflowError``, ``TypeError``, a ``PanicException``, a hang or an out-of-memory
kill.

The fuzz is deterministic (structured mutations, plus a few drawn with a fixed seed). It
runs in a child process (this file run as a script) under a memory limit and a per-case
watchdog, so that a hang or a crash names its case instead of stopping pytest; the child
writes one JSON line per case and this module checks them.
"""

from __future__ import annotations

import copy
import faulthandler
import itertools
import json
import math
import random
import re
import subprocess
import sys
import tempfile
import time
import tomllib
import traceback
from pathlib import Path
from typing import Any, Callable, Dict, Iterator, List, Optional, Sequence, Tuple

import numpy as np
import pytest

import epicycle
from epicycle import AnalysisError, Gearbox, InputError

SEED = 11
MODELS = ["paper", "paper-consistent", "planar", "torsional"]
#: Seconds a single case may take in the child before the watchdog ends it.
CASE_SECONDS = 10
#: Address-space limit of the child (bytes): a runaway allocation fails instead of
#: taking the machine.
MEMORY_LIMIT = 6 * 1024**3
#: Words of an AnalysisError message that state a numerical cause.
NUMERICAL_CAUSES = (
    "ill-conditioned",
    "ill conditioned",
    "did not converge",
    "not finite",
    "non-finite",
    "overflow",
    "underflow",
    "singular",
    "not positive definite",
)

Record = Dict[str, Any]
#: Told the label of each call before it is made (set in the child process).
PROGRESS: Optional[Callable[[str], None]] = None


# --- classifying one call ------------------------------------------------------------


def non_finite(value: Any, path: str = "") -> List[str]:
    """Paths of the non-finite numbers in a result (its documented NaNs excepted:
    the strain-energy shares of rigid-body modes, which store no strain energy)."""
    if isinstance(value, epicycle.Modes):
        out: List[str] = []
        for name in value.__dataclass_fields__:
            field = getattr(value, name)
            if name == "strain_energy_shares":
                elastic = np.array([c != "rigid-body" for c in value.classes], dtype=bool)
                field = field[elastic] if field.ndim == 2 else field
            out += non_finite(field, f"{path}.{name}")
        return out
    if hasattr(value, "__dataclass_fields__"):
        out = []
        for name in value.__dataclass_fields__:
            out += non_finite(getattr(value, name), f"{path}.{name}")
        return out
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "fc":
            bad = ~np.isfinite(value)
            if bad.any():
                first = tuple(int(i) for i in np.argwhere(bad)[0])
                return [f"{path}{list(first)} = {value[first]!r} ({int(bad.sum())} of {value.size})"]
        return []
    if isinstance(value, dict):
        out = []
        for k, v in value.items():
            out += non_finite(v, f"{path}[{k!r}]")
        return out
    if isinstance(value, (list, tuple)):
        if all(isinstance(v, (str, bool, int, type(None))) for v in value):
            return []
        out = []
        for i, v in enumerate(value):
            out += non_finite(v, f"{path}[{i}]")
        return out
    if isinstance(value, (float, np.floating)) and not math.isfinite(float(value)):
        return [f"{path} = {value!r}"]
    return []


def numerical_cause(message: str) -> bool:
    m = message.lower()
    return any(w in m for w in NUMERICAL_CAUSES)


def where(e: BaseException) -> str:
    """The innermost frame of a traceback, as ``file:line in function``."""
    frames = traceback.extract_tb(e.__traceback__)
    if not frames:
        return "?"
    f = frames[-1]
    return f"{Path(f.filename).name}:{f.lineno} in {f.name}"


def attempt(
    label: str, call: Callable[[], Any], names: Optional[Sequence[str]] = None
) -> Record:
    """Runs ``call`` and classifies what happened.

    ``names``: when given, an InputError must name one of them (a path equal to a name
    or starting with it followed by ``.`` or ``[``)."""
    if PROGRESS is not None:
        PROGRESS(label)
    rec = attempt_(label, call, names)
    return rec


def attempt_(label: str, call: Callable[[], Any], names: Optional[Sequence[str]]) -> Record:
    try:
        result = call()
    except InputError as e:
        errors = getattr(e, "errors", None)
        field = getattr(e, "field", "")
        rec: Record = {"label": label, "outcome": "input", "field": field}
        if not errors or not field or not all(p and r for p, _, r in errors):
            return {**rec, "outcome": "bad", "why": f"InputError without a field or rule: {e}"}
        if names:
            paths = [p for p, _, _ in errors]
            if not any(p == n or p.startswith((n + ".", n + "[")) for p in paths for n in names):
                return {
                    **rec,
                    "outcome": "bad",
                    "why": f"InputError names {paths}, not {list(names)}: {e}",
                }
        rec["paths"] = sorted({p for p, _, _ in errors})
        return rec
    except AnalysisError as e:
        if numerical_cause(str(e)):
            return {"label": label, "outcome": "analysis", "message": str(e)}
        return {
            "label": label,
            "outcome": "bad",
            "why": f"AnalysisError without a numerical cause: {e}",
        }
    except BaseException as e:  # noqa: B036 (PanicException derives from BaseException)
        if isinstance(e, (KeyboardInterrupt, SystemExit)):
            raise
        return {
            "label": label,
            "outcome": "bad",
            "why": f"{type(e).__name__}: {e}",
            "at": where(e),
        }
    bad = non_finite(result, type(result).__name__)
    if bad:
        return {"label": label, "outcome": "bad", "why": "non-finite numbers: " + "; ".join(bad[:3])}
    return {"label": label, "outcome": "ok", "result": result}


# --- the gearboxes -------------------------------------------------------------------


def example_fields(name: str) -> Dict[str, Any]:
    fields: Dict[str, Any] = tomllib.loads(epicycle.example_toml(name))
    return fields


def enriched_paper() -> Dict[str, Any]:
    """The paper's gearbox with every optional section the paper-type models use."""
    d = example_fields("paper")
    d["model"] = "paper-consistent"
    d["ring"]["teeth"] = 71
    d["mesh"]["sun_planet"] = {"body": "1e9 N/m", "tooth": "2e8 N/m", "contact": "1e9 N/m"}
    d["operating"] = {"speed": "1500 rpm"}
    d["mesh_variation"] = {
        "waveform": "fourier",
        "fourier": [[0.05, 0.0], [0.01, 0.02]],
        "eps": 0.05,
        "harmonics": 2,
    }
    d["planets"]["bearing"] = {
        "rollers": 10,
        "roller_diameter": "6 mm",
        "pitch_diameter": "30 mm",
        "contact_angle": "0 deg",
    }
    d["perturbation"] = {"zeroth_order": "equal-amplitude", "threshold": 0.7, "grid_points": 40}
    d["simulation"] = {
        "duration": "5 ms",
        "sample_rate": "40 kHz",
        "torque": "100 N m",
        "faults": ["sun-tooth:depth=0.3", "bearing-outer:planet=2,force=500N,slip=0.02"],
        "snr_db": 20,
        "seed": 3,
        "damping": "modal",
        "sensor_angle": "10 deg",
    }
    return d


def enriched_planar() -> Dict[str, Any]:
    """Lin & Parker's planar gearbox with the optional fields of the planar model."""
    d = example_fields("lin-parker-3")
    d["damping_ratio"] = 0.02
    d["sun"]["base_radius"] = "37 mm"
    d["planets"]["angles"] = ["0 deg", "120 deg", "240 deg"]
    del d["planets"]["bearing_stiffness"]
    d["planets"]["bearing_stiffness_radial"] = "1e8 N/m"
    d["planets"]["bearing_stiffness_tangential"] = "2e8 N/m"
    d["carrier"]["radius"] = "90 mm"
    d["operating"] = {"speed_range": ["500 rpm", "3000 rpm"]}
    d["mesh_variation"] = {
        "waveform": "cosine",
        "eps": 0.05,
        "harmonics": 2,
        "phasing": "parker-lin",
        "sun_ring_phase": 0.25,
    }
    d["perturbation"] = {"grid_points": 30}
    d["simulation"] = {
        "duration": "4 ms",
        "sample_rate": "40 kHz",
        "run_up": ["500 rpm", "1500 rpm"],
        "damping": "rayleigh",
    }
    return d


def damaged(name: str, damage: Dict[str, Any]) -> Dict[str, Any]:
    """An example with a damaged tooth (``[mesh_variation.damage]``) and a speed."""
    d = example_fields(name)
    d["operating"] = {"speed": "1500 rpm"}
    d["mesh_variation"] = {"damage": damage}
    return d


#: Bases whose fields are mutated only in the seeded multi-field cases (their fields are
#: a subset of another base's: lin-parker-3 of planar+).
SEEDED_ONLY = {"lin-parker-3"}


def bases() -> Dict[str, Dict[str, Any]]:
    return {
        "paper": example_fields("paper"),
        "lin-parker-3": example_fields("lin-parker-3"),
        "paper+": enriched_paper(),
        "planar+": enriched_planar(),
        "paper+damage": damaged("paper", {"gear": "planet", "planet": 2, "depth": 0.3, "extent": 1.0}),
    }


# --- TOML text of a field dict (tomllib only reads) ----------------------------------


class NotToml(Exception):
    """The value has no TOML form (None, an object, an integer beyond 64 bits)."""


def toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        if not -(2**63) <= v < 2**63:
            raise NotToml(repr(v))
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(float(v))
    if isinstance(v, str):
        try:
            v.encode("utf-8")
        except UnicodeEncodeError as e:
            raise NotToml(repr(v)) from e
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        items = [f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items() if x is not None]
        return "{ " + ", ".join(items) + " }" if items else "{}"
    raise NotToml(repr(v))


def toml_text(fields: Dict[str, Any]) -> str:
    """A document with every field at the top level (sections as inline tables)."""
    return "".join(f"{toml_key(k)} = {toml_value(v)}\n" for k, v in fields.items() if v is not None)


BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def toml_key(k: Any) -> str:
    k = str(k)
    return k if BARE_KEY.match(k) else json.dumps(k, ensure_ascii=False)


# --- mutations -----------------------------------------------------------------------

Path_ = Tuple[Any, ...]
MISSING = object()
NUMBER_UNIT = re.compile(r"^\s*([-+0-9.eE]+)\s*(.*)$")


def leaves(d: Any, prefix: Path_ = ()) -> Iterator[Tuple[Path_, Any]]:
    """Every field of a gearbox dict: scalars, lists (and their items) and tables."""
    items = d.items() if isinstance(d, dict) else enumerate(d)
    for k, v in items:
        p = prefix + (k,)
        yield p, v
        if isinstance(v, (dict, list)):
            yield from leaves(v, p)


def show_path(p: Path_) -> str:
    out = ""
    for k in p:
        out += f"[{k}]" if isinstance(k, int) else (f".{k}" if out else k)
    return out


def with_value(d: Any, p: Path_, v: Any) -> Any:
    """``d`` with the field at ``p`` set to ``v`` (or removed): the tables and lists on
    the way are copied, the rest is shared (nothing here changes a field dict)."""
    out = copy.copy(d)
    if len(p) > 1:
        out[p[0]] = with_value(d[p[0]], p[1:], v)
    elif v is MISSING:
        del out[p[0]]
    else:
        out[p[0]] = v
    return out


def mutations(v: Any) -> List[Tuple[str, Any]]:
    """The structured mutations of a field's value: zero, negative, NaN, infinities,
    +-1e308, tiny, a wrong unit, wrong types, missing."""
    common: List[Tuple[str, Any]] = [
        ("missing", MISSING),
        ("string", "abc"),
        ("empty string", ""),
        ("bool", True),
        ("list", [1.0, 2.0]),
        ("table", {"x": 1}),
        ("None", None),
    ]
    if isinstance(v, bool):
        return [("zero", 0), ("flipped", not v)] + common
    if isinstance(v, int):
        return [
            ("zero", 0),
            ("negative", -v if v else -1),
            ("one", 1),
            ("float", v + 0.5),
            ("NaN", math.nan),
            ("inf", math.inf),
            ("1e308", 1e308),
            ("large int", 10**6),
            ("huge int", 10**18),
            ("beyond 64 bits", 2**64),
            ("numpy int", np.int64(v)),
        ] + common
    if isinstance(v, float):
        return [
            ("zero", 0.0),
            ("negative", -v if v else -1.0),
            ("NaN", math.nan),
            ("inf", math.inf),
            ("-inf", -math.inf),
            ("1e308", 1e308),
            ("-1e308", -1e308),
            ("tiny", 1e-300),
            ("subnormal", 5e-324),
            ("numpy float", np.float64(v)),
            ("with a unit", f"{v} kg"),
        ] + common
    if isinstance(v, str):
        m = NUMBER_UNIT.match(v)
        if m and m.group(2) and _is_number(m.group(1)):
            x, unit = float(m.group(1)), m.group(2)
            wrong = "1 m" if "g" in unit else "1 kg"
            return [
                ("zero", f"0 {unit}"),
                ("negative", f"{-abs(x)} {unit}"),
                ("NaN", f"nan {unit}"),
                ("inf", f"inf {unit}"),
                ("1e308", f"1e308 {unit}"),
                ("-1e308", f"-1e308 {unit}"),
                ("1e308 with a prefix", f"1e308 G{unit}" if unit[0] in "mNsgrJP" else f"1e308 {unit}"),
                ("tiny", f"1e-300 {unit}"),
                ("bare NaN", math.nan),
                ("bare inf", math.inf),
                ("bare 1e308", 1e308),
                ("bare -1e308", -1e308),
                ("bare zero", 0),
                ("wrong unit", wrong),
                ("unknown unit", "1 furlong"),
                ("no number", unit),
                ("two numbers", f"1 2 {unit}"),
            ] + common
        return [
            ("nonsense", "nonsense"),
            ("upper case", v.upper()),
            ("padded", f" {v} "),
            ("long", "x" * 10_000),
            ("lone surrogate", "\ud800"),
            ("number", 1),
        ] + common
    if isinstance(v, list):
        return [
            ("empty list", []),
            ("one more", v + v[-1:]),
            ("one fewer", v[:-1]),
            ("numpy array", np.array(v)),
            ("nested", [v]),
            ("string", "abc"),
            ("missing", MISSING),
        ]
    if isinstance(v, dict):
        return [
            ("empty table", {}),
            ("unknown key", {**v, "unknown": 1}),
            ("string", "abc"),
            ("list", [v]),
            ("missing", MISSING),
        ]
    return common


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


# --- the analyses of a gearbox -------------------------------------------------------

#: A case: its description and the calls it makes (each an attempt's record).
Case = Tuple[str, Callable[[], List[Record]]]


def sim_rate(g: Gearbox) -> float:
    """A sample rate above twice the highest natural frequency (or 20 kHz)."""
    try:
        top = float(np.max(g.modes().frequencies_hz))
    except (InputError, AnalysisError):
        return 20_000.0
    return max(20_000.0, 2.5 * top) if math.isfinite(top) else 20_000.0


def has_damage(fields: Dict[str, Any]) -> bool:
    mv = fields.get("mesh_variation")
    return isinstance(mv, dict) and "damage" in mv


#: The mutations whose gearboxes get the slower analyses too (resonances, stability,
#: frequencies): the extreme values, where the numerics break. The others (valid
#: alternatives, numpy values) get the matrices, the modes and a simulation.
EXTREME = {
    "zero", "negative", "one", "1e308", "-1e308", "tiny", "subnormal", "1e308 with a prefix",
    "bare 1e308", "bare -1e308", "bare zero", "large int", "huge int",
}


def analyses(g: Gearbox, fields: Dict[str, Any], heavy: bool) -> List[Record]:
    """The analyses of ``g`` on tiny problems: matrices, modes, a very short simulation
    (with the file's options where it has them) and, when ``heavy``, resonances, a
    one-point stability map and frequencies. With a damaged tooth the resonance analyses
    and the stability map take seconds to minutes (reported in issue 11), so they are
    left to the bases without one."""
    has_speed = isinstance(fields.get("operating"), dict)
    speed = None if has_speed else "1500 rpm"
    out = [attempt("matrices", g.matrices), attempt("modes", g.modes)]
    if heavy and not has_damage(fields):
        out += [
            attempt("resonances", lambda: g.resonances(response_points=8)),
            attempt("stability", lambda: g.stability([1500.0], [0.05])),
            attempt("frequencies", lambda: g.frequencies(speed=speed, harmonics=2, sidebands=1)),
            attempt("carrier_speed_modes", lambda: g.carrier_speed_modes("3000 rpm")),
            attempt("load_sharing", lambda: g.load_sharing(100, None, "20 um", 20)),
            attempt("load_sharing", lambda: g.load_sharing(100, None, None, 10, 1, "1:eccentricity=10um", "1:-10um",
                                                           "planets=10um", "20 um")),
            attempt("response", lambda: g.response([1500.0, 3000.0], 100, 4)),
        ]
    sim = fields.get("simulation")
    if isinstance(sim, dict) and sim:
        # The file's own options: a mutation of [simulation] is exercised as given.
        own = "run_up" in sim or has_speed
        out.append(attempt("simulate", lambda: g.simulate(speed=None if own else speed)))
    else:
        fs = sim_rate(g)
        out.append(
            attempt("simulate", lambda: g.simulate(speed=speed, duration=100.0 / fs, sample_rate=fs))
        )
    return out


def identity(g: Gearbox) -> str:
    """A gearbox's fields without its name (a renamed gearbox is analysed once)."""
    d = g.to_dict()
    d.pop("name", None)
    return json.dumps(d, sort_keys=True)


def gearbox_case(
    fields: Dict[str, Any],
    folder: Path,
    seen: set,
    same_as: Optional[Dict[str, Any]] = None,
    heavy: bool = True,
) -> List[Record]:
    """One mutated gearbox, through keyword arguments and through a TOML file (the two
    must agree), then its analyses when it is valid (once per distinct gearbox).
    ``same_as``: fields that must give the same gearbox (numpy values for Python ones)."""
    records: List[Record] = []
    kw = attempt("Gearbox(**fields)", lambda: Gearbox(**fields))
    records.append(kw)
    if same_as is not None:
        plain = attempt("Gearbox(**plain fields)", lambda: Gearbox(**same_as))
        if plain["outcome"] != kw["outcome"] or (
            kw["outcome"] == "ok" and plain["result"] != kw["result"]
        ):
            records.append(
                {"label": "numpy vs Python values", "outcome": "bad",
                 "why": f"numpy values gave {kw['outcome']}, Python values {plain['outcome']}"}
            )
    try:
        text: Optional[str] = toml_text(fields)
    except NotToml:
        text = None
    if text is not None:
        path = folder / "mutated.toml"
        path.write_text(text, encoding="utf-8")
        from_file = attempt("epicycle.load", lambda: epicycle.load(path))
        path.unlink()  # (rewriting a file in place is slow on some file systems)
        records.append(from_file)
        # One set of rules: the keyword gearbox and the file agree.
        why = None
        if {kw["outcome"], from_file["outcome"]} <= {"ok", "input"}:
            if kw["outcome"] != from_file["outcome"]:
                why = f"keywords gave {kw['outcome']}, the file {from_file['outcome']}"
            elif kw["outcome"] == "input" and kw["paths"] != from_file["paths"]:
                why = f"keywords name {kw['paths']}, the file {from_file['paths']}"
            elif kw["outcome"] == "ok" and kw["result"] != from_file["result"]:
                why = "different gearboxes"
        if why:
            records.append({"label": "keywords vs file", "outcome": "bad", "why": why})
    if kw["outcome"] == "ok":
        g = kw["result"]
        key = (identity(g), json.dumps(fields.get("simulation"), default=repr))
        if key not in seen:
            seen.add(key)
            records += analyses(g, fields, heavy)
    return records


def gearbox_cases(folder: Path) -> Iterator[Case]:
    """Every field of every base, each mutation in turn; then multi-field mutations
    drawn with the fixed seed."""
    rng = random.Random(SEED)
    seen: set = set()
    all_bases = bases()
    for base, fields in all_bases.items():
        yield f"{base}: as given", lambda f=fields: gearbox_case(f, folder, seen)
        if base in SEEDED_ONLY:
            continue
        for p, v in list(leaves(fields)):
            if p == ("schema_version",):
                continue
            for name, m in mutations(v):
                mutated = with_value(fields, p, m)
                shown = "" if m is MISSING else f" ({_short(m)})"
                same = fields if name.startswith("numpy") else None
                yield (
                    f"{base}: {show_path(p)} {name}{shown}",
                    lambda f=mutated, s=same, h=name in EXTREME: gearbox_case(f, folder, seen, s, h),
                )
    # Several fields at once (every error reported, none a crash), with a model drawn
    # too.
    names = list(all_bases)
    for k in range(60):
        base = rng.choice(names)
        mutated = all_bases[base]
        desc = []
        for _ in range(3):
            paths = [p for p, _ in leaves(mutated) if p != ("schema_version",)]
            p = rng.choice(paths)
            name, m = rng.choice(mutations(_get(mutated, p)))
            mutated = with_value(mutated, p, m)
            desc.append(f"{show_path(p)} {name}")
        mutated = with_value(mutated, ("model",), rng.choice(MODELS))
        desc.append(f"model {mutated['model']}")
        yield f"{base}: seeded {k}: " + ", ".join(desc), lambda f=mutated: gearbox_case(f, folder, seen)


def _get(d: Any, p: Path_) -> Any:
    for k in p:
        d = d[k]
    return d


def _short(v: Any) -> str:
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."


# --- the analysis options ------------------------------------------------------------

NAN, INF = math.nan, math.inf
#: Values that are not numbers at all, tried on every numeric argument.
NOT_NUMBERS: List[Any] = ["abc", "", True, [1.0], {"x": 1}, object(), 1 + 2j]


def option_cases() -> Iterator[Case]:
    """Each analysis option of a valid gearbox in turn set to hostile values; every
    InputError must name that option."""
    paper = epicycle.example("paper")
    planar = epicycle.example("lin-parker-3")
    sim_kw: Dict[str, Any] = {"speed": "1500 rpm", "duration": "5 ms", "sample_rate": "20 kHz"}

    def case(desc: str, call: Callable[[], Any], names: Sequence[str]) -> Case:
        return desc, lambda: [attempt(desc, call, names)]

    ints = [0, -1, 1, 2**31, 2**63, 2**64, -(2**64), 10**30, 1.5, 2.0, NAN, INF, "5", None,
            np.int64(3), np.uint8(3), np.int64(-1), np.float64(3.0), np.bool_(True)]
    floats = [0, -1.0, NAN, INF, -INF, 1e308, -1e308, 1e-308, 5e-324, 10**400, None]

    def numbers(v: float) -> List[Any]:
        """Hostile numbers, and a valid ``v`` as numpy scalars and arrays."""
        return floats + [np.float64(v), np.float32(v), np.int64(round(v)), np.array(v), np.array([v])]
    for v in ints + NOT_NUMBERS:
        yield case(f"resonances(response_points={v!r})", lambda v=v: paper.resonances(response_points=v), ["response_points"])
    for v in numbers(5000.0) + NOT_NUMBERS + ["1 kHz"]:
        yield case(f"resonances(response_max_hz={v!r})", lambda v=v: paper.resonances(response_points=8, response_max_hz=v), ["response_max_hz"])

    arrays: List[Any] = [[], [0.0], [-1.0], [NAN], [INF], [1e308], [1e-308], [5e-324], "1500",
                         ["1500"], None, [None], [True], np.array([[1.0]]), np.int64(1500),
                         [2**70], {1500.0}, 1500.0, (1000.0, 2000.0), np.array([1500], dtype=np.int32),
                         np.array([1500.0], dtype=np.float32), [1 + 1j], object()]
    for v in arrays:
        yield case(f"stability(speeds_rpm={v!r:.50})", lambda v=v: paper.stability(v, [0.05]), ["speeds_rpm"])
    for v in arrays + [[1.0], [0.999999], [-0.1], [1e-300]]:
        yield case(f"stability(eps={v!r:.50})", lambda v=v: paper.stability([1500.0], v), ["eps"])

    speeds = numbers(157.0) + NOT_NUMBERS + ["1500 rpm", "1500", "1500 kg", "fast", "-1500 rpm", "nan rpm", "1e308 rpm"]
    for v in speeds:
        yield case(f"frequencies(speed={v!r:.50})", lambda v=v: paper.frequencies(speed=v), ["speed"])
    lengths = numbers(2e-5) + NOT_NUMBERS + ["20 um", "1 kg", "-5 um", "nan m", "1e308 m"]
    for v in lengths:
        yield case(f"load_sharing(tolerance={v!r:.50})", lambda v=v: paper.load_sharing(100, None, v, 20), ["tolerance"])
    for v in numbers(100.0) + NOT_NUMBERS + ["100 N m", "100 kg", "-5 N m", "1e308 N m"]:
        yield case(f"load_sharing(torque={v!r:.50})", lambda v=v: planar.load_sharing(v), ["torque"])
    for v in ints + NOT_NUMBERS:
        yield case(f"load_sharing(samples={v!r})", lambda v=v: paper.load_sharing(100, None, "20 um", v), ["samples"])
    for v in ["", "1", "1:", "0:tangential=1um", "4:tangential=1um", "1:tangential=1 kg", "1:axial=1um",
              "1:tangential=1e308m", "1:tangential=nan m", ["1:tangential=1um", 3], 5, b"1:radial=1um"]:
        yield case(f"load_sharing(pin_errors={v!r:.50})", lambda v=v: paper.load_sharing(100, v), ["pin_errors", "pin_errors[0]", "pin_errors[1]"])
    for v in ["", "sun", "sun:", "moon:eccentricity=1um", "1:eccentricity=-1um", "1:runout=1 kg", "1:angle=3deg",
              "1:eccentricity=1um,runout=2um", "4:eccentricity=1um", "1:eccentricity=nan m", "1:eccentricity=1e308m",
              "1:eccentricity=1um,angle=1e308 deg", ["1:eccentricity=1um", 3], 5, "sun:eccentricity=1um",
              "2:runout=20um,angle=90deg"]:
        yield case(f"load_sharing(runout={v!r:.50})", lambda v=v: paper.load_sharing(100, None, None, 20, 1, v), ["runout", "runout[0]", "runout[1]"])
    for v in ["", "1", "1:", "0:-1um", "4:-1um", "1:1 kg", "1:nan m", "1:1e308 m", 5, ["1:-1um", 3], "2:-20um"]:
        yield case(f"load_sharing(tooth_thickness={v!r:.50})", lambda v=v: paper.load_sharing(100, None, None, 20, 1, None, v), ["tooth_thickness", "tooth_thickness[0]", "tooth_thickness[1]"])
    for v in ["20um", "planets=10um", "planet=1um", "-1um", "nan m", "1e308 m", "sun=1 kg", 5, 2e-5, ["planets=1um"], ""]:
        yield case(f"load_sharing(runout_tolerance={v!r:.50})", lambda v=v: paper.load_sharing(100, None, None, 20, 1, None, None, v), ["runout_tolerance", "runout_tolerance[0]"])
    for v in lengths:
        yield case(f"load_sharing(thickness_tolerance={v!r:.50})", lambda v=v: paper.load_sharing(100, None, None, 20, 1, None, None, None, v), ["thickness_tolerance"])
    for v in numbers(100.0) + NOT_NUMBERS + ["100 N m", "100 kg", "-5 N m", "1e308 N m"]:
        yield case(f"response(torque={v!r:.50})", lambda v=v: paper.response([1500.0], v, 2, False), ["torque"])
    for v in ints + NOT_NUMBERS:
        yield case(f"response(harmonics={v!r})", lambda v=v: paper.response([1500.0], 100, v, False), ["harmonics"])
    for v in numbers(2e-6) + NOT_NUMBERS + ["2 um", "1 kg", "-5 um", "nan m", "1e308 m", "1 m"]:
        yield case(f"response(transmission_error={v!r:.50})", lambda v=v: paper.response([1500.0], 100, 2, False, None, v), ["transmission_error"])
    for v in numbers(5e-5) + NOT_NUMBERS + ["50 um", "1 kg", "-5 um", "nan m", "1e308 m", "1 m"]:
        yield case(f"contact_response(backlash={v!r:.50})", lambda v=v: paper.contact_response([1500.0, 1510.0], 100, 2, v, False), ["backlash"])
    for v in numbers(2e-6) + NOT_NUMBERS + ["2 um", "1 kg", "-5 um", "nan m", "1e308 m", "1 m"]:
        yield case(f"contact_response(transmission_error={v!r:.50})", lambda v=v: paper.contact_response([1500.0, 1510.0], 100, 2, None, False, v), ["transmission_error"])
    for v in numbers(2e-5) + NOT_NUMBERS + ["20 um", "1 kg", "-5 um", "nan m", "1e308 m", "1 m"]:
        yield case(f"contact_response(bearing_clearance={v!r:.50})", lambda v=v: paper.contact_response([1500.0, 1510.0], 100, 2, None, False, bearing_clearance=v), ["bearing_clearance"])
    for v in arrays + [[0.0], [-5.0], [1e300]]:
        yield case(f"response(speeds_rpm={v!r:.50})", lambda v=v: paper.response(v, 100, 2, False), ["speeds_rpm"])
    for v in speeds:
        yield case(f"carrier_speed_modes(carrier_speed={v!r:.50})", lambda v=v: planar.carrier_speed_modes(v), ["carrier_speed"])
        if v is not None:
            yield case(f"carrier_speed_modes(critical_up_to={v!r:.50})", lambda v=v: paper.carrier_speed_modes("3000 rpm", v), ["critical_up_to"])
    pairs: List[Any] = [(0, 100), (-1, 100), (100, 100), (200, 100), (100, 1e308), (0, 1e-300),
                        (NAN, 100), (0, INF), ("500 rpm", "3000 rpm"), ("500 rpm", "3000 kg"),
                        "ab", (1,), (1, 2, 3), [], None, np.array([0.0, 100.0]), {1: 2},
                        iter((0.0, 100.0)), (True, 100), ("a", "b"), 100.0]
    for v in pairs:
        yield case(f"frequencies(speed_range={v!r:.50})", lambda v=v: paper.frequencies(speed="1500 rpm", speed_range=v), ["speed_range"])
    for name in ["harmonics", "sidebands"]:
        for v in ints + NOT_NUMBERS + [100, 101, 20, 21]:
            yield case(f"frequencies({name}={v!r})", lambda n=name, v=v: paper.frequencies(speed="1500 rpm", **{n: v}), [name])

    def sim(g: Gearbox, **kw: Any) -> Any:
        return g.simulate(**{**sim_kw, **kw})

    quantity_args = {
        "speed": speeds,
        "duration": numbers(0.005) + NOT_NUMBERS + ["5 ms", "1 kg", "-5 ms", "nan s", "1e308 s", 3601.0],
        "sample_rate": numbers(20000.0) + NOT_NUMBERS + ["20 kHz", "1 kg", "1e308 Hz"],
        "torque": numbers(100.0) + NOT_NUMBERS + ["100 N m", "100 kg", "1e308 N m"],
        "sensor_angle": numbers(0.5) + NOT_NUMBERS + ["90 deg", "1 kg", "1e308 deg"],
        "bearing_clearance": numbers(2e-5) + NOT_NUMBERS + ["20 um", "1 kg", "-5 um", "nan m", "1e308 m", "1 m", "1e-300 m"],
    }
    for name, values in quantity_args.items():
        for v in values:
            if name == "sample_rate" and v is None:
                continue  # the default 51.2 kHz is slow for 5 ms; not hostile
            # The number of integration steps is a rule of duration and sample_rate.
            names = [name, "duration"] if name == "sample_rate" else [name]
            yield case(f"simulate({name}={v!r:.50})", lambda n=name, v=v: sim(paper, **{n: v}), names)
    for v in pairs:
        # Without a run-up (None) there is no speed at all.
        names = ["run_up"] if v is not None else ["speed"]
        yield case(f"simulate(run_up={v!r:.50})", lambda v=v, n=names: sim(paper, speed=None, run_up=v), names)
    yield case("simulate(speed and run_up)", lambda: sim(paper, run_up=(100.0, 200.0)), ["run_up", "speed"])
    for v in ints + NOT_NUMBERS + [2**64 - 1]:
        yield case(f"simulate(seed={v!r})", lambda v=v: sim(paper, seed=v, snr_db=10), ["seed"])
    for v in numbers(20.0) + NOT_NUMBERS + ["20", -400.0, 400.0]:
        yield case(f"simulate(snr_db={v!r:.50})", lambda v=v: sim(paper, snr_db=v), ["snr_db"])
    for v in ints + NOT_NUMBERS + [10**6]:
        yield case(f"simulate(steps_per_sample={v!r})", lambda v=v: sim(paper, steps_per_sample=v), ["steps_per_sample", "duration"])
    for v in ["", "viscous", "MODAL", "rayleigh", "modal", None] + NOT_NUMBERS[2:]:
        yield case(f"simulate(damping={v!r})", lambda v=v: sim(paper, damping=v), ["damping"])
    for v in [True, False, None, "yes", "", 1, 0, 2, np.bool_(True), [True]]:
        yield case(f"simulate(keep_coordinates={v!r})", lambda v=v: sim(paper, keep_coordinates=v), ["keep_coordinates"])
    faults: List[Any] = [
        "sun-tooth:depth=0.3", [1], None, [None], [""], ["sun-tooth"], ["sun-tooth:depth"],
        ["sun-tooth:depth=nan"], ["sun-tooth:depth=inf"], ["sun-tooth:depth=-1"],
        ["sun-tooth:depth=1"], ["sun-tooth:depth=1e308"], ["sun-tooth:depth=0.3,extent=1e308"],
        ["sun-tooth:depth=0.3,extent=0"], ["sun-tooth:depth=0.3,extent=-1"],
        ["sun-tooth:depth=0.3,extent=nan"], ["planet-tooth:planet=99,depth=0.3"],
        ["planet-tooth:planet=0,depth=0.3"], ["planet-tooth:planet=99999999999999999999,depth=0.3"],
        ["planet-tooth:planet=1.5,depth=0.3"], ["ring-tooth:depth=0.3 kg"],
        ["bearing-outer"], ["bearing-outer:force=nan"], ["sun-tooth:depth=0.3", "sun-tooth:depth=0.3"],
        ["sun-tooth:depth=0.3,depth=0.5"], ("sun-tooth:depth=0.3",), np.array(["sun-tooth:depth=0.3"]),
        {"sun-tooth:depth=0.3"}, 1, [b"sun-tooth:depth=0.3"], itertools.repeat("sun-tooth:depth=0.3"),
    ]
    for v in faults:
        yield case(f"simulate(faults={v!r:.60})", lambda v=v: sim(paper, faults=v), ["faults"])
    # The planar model, with the planet bearing geometry, for the bearing faults.
    bearing = dict(example_fields("lin-parker-3"))
    bearing["planets"] = {**bearing["planets"], "bearing": {"rollers": 10, "roller_diameter": "6 mm", "pitch_diameter": "30 mm", "contact_angle": "0 deg"}}
    gb = Gearbox(**bearing)
    fs = {"sample_rate": "60 kHz"}
    for v in [["bearing-outer:force=nan"], ["bearing-outer:force=inf N"], ["bearing-outer:force=1e308N"],
              ["bearing-outer:force=-1N"], ["bearing-outer:force=0N"], ["bearing-inner:slip=-1"],
              ["bearing-inner:slip=1e308"], ["bearing-roller:slip=1"], ["bearing-roller:planet=4"],
              ["bearing-outer:planet=1,force=500N,slip=0.01"]]:
        yield case(f"planar simulate(faults={v!r:.60})", lambda v=v: sim(gb, faults=v, **fs), ["faults"])
    yield case("planar simulate(run_up)", lambda: sim(planar, speed=None, run_up=("500 rpm", "3000 rpm"), sample_rate="60 kHz"), ["run_up"])

    # The spectra.
    signal = np.sin(np.linspace(0.0, 20.0, 256))
    xs: List[Any] = [[], [1.0], [NAN], [0.0, INF], [1e308, -1e308, 1e308, 0.0], [5e-324] * 8, None,
                     "abc", [None], [True, False], np.ones((4, 4)), np.arange(16), 3.0, {1: 2},
                     [1 + 1j], [2**70], object()]
    for v in xs:
        yield case(f"amplitude_spectrum(x={v!r:.50})", lambda v=v: epicycle.amplitude_spectrum(v, 100.0), ["x"])
        yield case(f"envelope_spectrum(x={v!r:.50})", lambda v=v: epicycle.envelope_spectrum(v, 100.0), ["x"])
    for v in numbers(100.0) + NOT_NUMBERS + ["1 kHz"]:
        yield case(f"amplitude_spectrum(sample_rate={v!r:.50})", lambda v=v: epicycle.amplitude_spectrum(signal, v), ["sample_rate"])
        yield case(f"envelope_spectrum(sample_rate={v!r:.50})", lambda v=v: epicycle.envelope_spectrum(signal, v), ["sample_rate"])
    for v in ["", "HANN", "flat-top", None, 1, True, ["hann"]]:
        yield case(f"amplitude_spectrum(window={v!r})", lambda v=v: epicycle.amplitude_spectrum(signal, 100.0, v), ["window"])
    for v in pairs + [(10.0, 20.0), (10.0, 50.0), (10.0, 10.001), (-10.0, 20.0)]:
        yield case(f"envelope_spectrum(band={v!r:.50})", lambda v=v: epicycle.envelope_spectrum(signal, 100.0, v), ["band"])

    # Loading.
    for v in [None, 1, True, b"/nonexistent.toml", ["a.toml"], object()]:
        yield case(f"load({v!r:.40})", lambda v=v: epicycle.load(v), ["path"])
    for v in [None, 1, b"schema_version = 1", ["x"], "", "\0", "x = 1\n" * 3, "[" * 10_000, "a = " + "[" * 10_000,
              "schema_version = 99999999999999999999", "schema_version = 1\n" * 2]:
        yield case(f"loads({v!r:.40})", lambda v=v: epicycle.loads(v), ["text", "<string>", "schema_version", "x"])
    for v in [None, 1, "", "PAPER", "nonsense", True, ["paper"]]:
        yield case(f"example({v!r})", lambda v=v: epicycle.example(v), ["example"])
        yield case(f"example_toml({v!r})", lambda v=v: epicycle.example_toml(v), ["example"])
    for v in [1, "", "PAPER", "nonsense", True, ["paper"], b"paper"]:
        yield case(f"example(model={v!r})", lambda v=v: epicycle.example("paper", model=v), ["model"])
        yield case(f"loads(model={v!r})", lambda v=v: epicycle.loads(epicycle.example_toml("paper"), model=v), ["model"])
        yield case(f"with_model({v!r})", lambda v=v: paper.with_model(v), ["model"])
    for v in [None, 1, b"x", ["x"]]:
        yield case(f"loads(source={v!r})", lambda v=v: epicycle.loads("schema_version = 1", source=v), ["source", "pressure_angle"])
    for v in ["abc", [1], 1, True, np.array([1.0])]:
        yield case(f"Gearbox(sun={v!r})", lambda v=v: Gearbox(**{**example_fields("paper"), "sun": v}), ["sun"])


# --- direct checks -------------------------------------------------------------------


def paths_of(call: Callable[[], Any]) -> List[str]:
    with pytest.raises(InputError) as info:
        call()
    e = info.value
    assert e.field == e.errors[0][0] and all(p and r for p, _, r in e.errors), e.errors
    return sorted(p for p, _, _ in e.errors)


def test_bad_arguments_are_input_errors_all_at_once() -> None:
    g = epicycle.example("paper")
    assert paths_of(
        lambda: g.simulate(
            speed="1500 rpm", seed=-1, steps_per_sample=2**70, snr_db="loud",
            keep_coordinates="yes", damping=1, faults=[1], duration=True,
        )
    ) == ["damping", "duration", "faults[0]", "keep_coordinates", "seed", "snr_db", "steps_per_sample"]
    assert paths_of(lambda: g.resonances(response_points=-1, response_max_hz="1 kHz")) == [
        "response_max_hz", "response_points"]
    assert paths_of(lambda: g.stability(None, [2.0])) == ["eps", "speeds_rpm"]
    assert paths_of(lambda: g.frequencies(speed="fast", harmonics=1.5, sidebands=-1)) == [
        "harmonics", "sidebands", "speed"]
    assert paths_of(lambda: epicycle.amplitude_spectrum(None, "fast", 1)) == [
        "sample_rate", "window", "x"]
    assert paths_of(lambda: epicycle.envelope_spectrum([0.0, math.nan], -1.0, (1.0,))) == [
        "band", "sample_rate", "x[1]"]
    assert paths_of(lambda: epicycle.load(None, model=1)) == ["model", "path"]
    assert paths_of(lambda: epicycle.loads(b"schema_version = 1", model=True)) == ["model", "text"]
    # The messages name the value and the rule.
    with pytest.raises(InputError) as info:
        g.simulate(speed="1500 rpm", seed=-1)
    assert (info.value.field, info.value.value) == ("seed", "-1")
    assert "integer from 0 to 18446744073709551615" in info.value.rule
    assert "seed" in str(info.value)


def test_settings_rules_name_the_argument_or_the_file_key() -> None:
    g = epicycle.example("paper")
    base = {"speed": "1500 rpm", "duration": "5 ms", "sample_rate": "20 kHz"}
    assert paths_of(lambda: g.simulate(**{**base, "sample_rate": "1 kHz", "duration": "0.1 s"})) == ["sample_rate"]
    assert paths_of(lambda: g.simulate(**{**base, "faults": ["planet-tooth:planet=9,depth=0.3"]})) == ["faults"]
    assert paths_of(lambda: g.simulate(speed=None, run_up=(-10.0, 100.0), duration="5 ms", sample_rate="20 kHz")) == ["run_up"]
    fields = example_fields("paper")
    fields["simulation"] = {"sample_rate": "1 kHz", "duration": "0.1 s"}
    from_file = Gearbox(**fields)
    assert paths_of(lambda: from_file.simulate(speed="1500 rpm")) == ["simulation.sample_rate"]


def test_numpy_values_and_none_are_the_python_values_and_defaults() -> None:
    g = epicycle.example("paper")
    a = g.resonances(response_points=np.int64(12), response_max_hz=np.float32(3000.0))
    b = g.resonances(response_points=12, response_max_hz=3000.0)
    assert np.array_equal(a.response.amplitudes, b.response.amplitudes)
    kw = {"duration": "5 ms", "sample_rate": "20 kHz", "snr_db": 10.0}
    s1 = g.simulate(speed=np.float64(157.0), seed=np.uint64(7), steps_per_sample=np.int8(2), **kw)
    s2 = g.simulate(speed=157.0, seed=7, steps_per_sample=2, **kw)
    assert np.array_equal(s1.acceleration, s2.acceleration)
    s3 = g.simulate(speed=157.0, faults=None, damping=None, keep_coordinates=None, steps_per_sample=None, **kw)
    assert np.array_equal(s3.acceleration, g.simulate(speed=157.0, **kw).acceleration)
    assert g.frequencies(speed=157.0, harmonics=None, sidebands=None).names == g.frequencies(speed=157.0).names
    m1 = g.stability(np.array([1500], dtype=np.int32), np.float32(0.0625)).growth_rate
    assert np.array_equal(m1, g.stability([1500.0], [0.0625]).growth_rate)
    # A numpy array where the gearbox file takes a list; numpy scalars for numbers.
    fields = example_fields("lin-parker-3")
    fields["planets"]["angles"] = np.array([0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0])
    fields["planets"]["count"] = np.int64(3)
    fields["sun"]["mass"] = np.float32(0.4)
    plain = example_fields("lin-parker-3")
    plain["planets"]["angles"] = [0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0]
    plain["sun"]["mass"] = float(np.float32(0.4))
    assert Gearbox(**fields) == Gearbox(**plain)
    # Booleans are never numbers.
    for call in (lambda: g.resonances(response_points=True), lambda: g.frequencies(speed=157.0, harmonics=np.True_)):
        assert paths_of(call)


def test_toml_syntax_errors_name_the_source_and_the_place() -> None:
    with pytest.raises(InputError) as info:
        epicycle.loads("schema_version = 1\nschema_version = 1\n", source="mine.toml")
    e = info.value
    assert (e.field, e.value) == ("mine.toml", "line 2, column 1")
    assert e.rule == "must be valid TOML: duplicate key"


def test_paths_that_are_no_gearbox_file_are_input_errors(tmp_path: Path) -> None:
    import os

    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * (2 << 20))
    latin = tmp_path / "latin.toml"
    latin.write_bytes(b'name = "Getriebe f\xfcr"\n')
    for path, words in [
        (tmp_path, "regular file"),
        (fifo, "regular file"),
        (big, "1 MiB"),
        (latin, "UTF-8"),
    ]:
        with pytest.raises(InputError) as info:
            epicycle.load(str(path))
        assert info.value.field == str(path), info.value
        assert words in info.value.rule, info.value
    with pytest.raises(FileNotFoundError):
        epicycle.load(str(tmp_path / "missing.toml"))


# --- the child process and its checks -------------------------------------------------


def _child(kind: str, start: int) -> None:
    """Runs the cases of ``kind`` from number ``start``, one JSON line before and one
    after each."""
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))

    def emit(rec: Record) -> None:
        sys.stdout.write(json.dumps(rec, default=repr) + "\n")
        sys.stdout.flush()

    global PROGRESS
    PROGRESS = lambda label: emit({"call": label})  # noqa: E731
    with tempfile.TemporaryDirectory() as folder:
        cases = gearbox_cases(Path(folder)) if kind == "gearbox" else option_cases()
        for i, (desc, run) in enumerate(cases):
            if i < start:
                continue
            emit({"start": i, "case": desc})
            faulthandler.dump_traceback_later(CASE_SECONDS, exit=True)
            t0 = time.perf_counter()
            records = run()
            seconds = time.perf_counter() - t0
            faulthandler.cancel_dump_traceback_later()
            for r in records:
                r.pop("result", None)
            emit({"i": i, "case": desc, "records": records, "seconds": seconds})


def run_child(kind: str) -> List[Record]:
    """Runs the cases of ``kind`` in child processes. A case that hangs past
    ``CASE_SECONDS``, crashes the interpreter or exhausts the memory limit is recorded as
    broken, and the cases after it run in a new child."""
    done: List[Record] = []
    start = 0
    while True:
        proc = subprocess.run(
            [sys.executable, __file__, kind, str(start)],
            capture_output=True,
            text=True,
            timeout=900,
        )
        lines = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
        done += [r for r in lines if "records" in r]
        if proc.returncode == 0:
            return done
        started = [r for r in lines if "start" in r]
        calls = [r["call"] for r in lines if "call" in r]
        if not started:
            pytest.fail(f"the {kind} fuzz did not start (exit status {proc.returncode}):\n{proc.stderr[-4000:]}")
        last = started[-1]
        tail = " | ".join(line for line in proc.stderr.strip().splitlines()[-6:])
        done.append(
            {
                "i": last["start"],
                "case": last["case"],
                "records": [
                    {
                        "label": calls[-1] if calls else "the case",
                        "outcome": "bad",
                        "why": f"hung > {CASE_SECONDS} s, crashed or ran out of memory "
                        f"(exit status {proc.returncode}): {tail}",
                    }
                ],
            }
        )
        start = last["start"] + 1


def check_records(kind: str, done: List[Record]) -> None:
    bad, analysis = [], []
    counts = {"ok": 0, "input": 0, "analysis": 0, "bad": 0}
    for rec in done:
        for r in rec["records"]:
            counts[r["outcome"]] += 1
            if r["outcome"] == "bad":
                at = f" (at {r['at']})" if "at" in r else ""
                bad.append(f"{rec['case']} | {r['label']}: {r['why']}{at}")
            elif r["outcome"] == "analysis":
                analysis.append(f"{rec['case']} | {r['label']}: {r['message']}")
    print(f"{kind} fuzz: {len(done)} cases, outcomes {counts}")
    if analysis:
        print(f"AnalysisErrors with a numerical cause ({len(analysis)}):")
        for a in analysis:
            print("  " + a)
    assert not bad, f"{len(bad)} calls broke the rules:\n" + "\n".join(bad)


def test_gearbox_field_mutations() -> None:
    done = run_child("gearbox")
    assert len(done) > 1000
    check_records("gearbox", done)


def test_analysis_option_mutations() -> None:
    done = run_child("options")
    assert len(done) > 500
    check_records("options", done)


if __name__ == "__main__":
    _child(sys.argv[1], int(sys.argv[2]))
