"""Parameter studies: :func:`sweep` runs a study file (the format of ``epicycle sweep``,
docs/sweep.md) on this machine or on a Dask cluster, and writes the same Parquet files
either way: one row per variant, ``rows_per_file`` rows a file.

On a cluster each task is one file: a worker reads the study file, computes its rows
through the Rust core and writes ``part-<first variant>.parquet`` into the output folder.
So the study file, the base gearbox file and the output folder must be on a file system
every worker sees (the paths are made absolute here); the workers need this package
installed. Rows do not depend on where they are computed: a variant's draws come from the
study's seed, the draw and the parameter alone.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

from . import _epicycle
from ._epicycle import InputError

PathLike = Union[str, "os.PathLike[str]"]


def _short(v: Any) -> str:
    r = repr(v)
    return r if len(r) <= 80 else r[:77] + "..."


def _checked(**args: Any) -> None:
    """Raises one InputError with every bad argument: ``study`` and ``output`` must be
    paths (str or os.PathLike), ``force`` a bool, ``client`` None or a Dask client."""
    errors = []
    for name in ("study", "output"):
        if name in args:
            v = args[name]
            ok = isinstance(v, str) or (isinstance(v, os.PathLike) and isinstance(os.fspath(v), str))
            if not ok or (isinstance(v, str) and (v == "" or "\0" in v)):
                errors.append((name, _short(v), "a path (str or os.PathLike), not empty"))
    if "force" in args and not isinstance(args["force"], bool) and type(args["force"]).__name__ != "bool_":
        errors.append(("force", _short(args["force"]), "True or False"))
    if args.get("progress") is not None and not callable(args["progress"]):
        errors.append(("progress", _short(args["progress"]), "a callable given the fraction done, or None"))
    if "client" in args and args["client"] is not None:
        c = args["client"]
        if not (callable(getattr(c, "map", None)) and callable(getattr(c, "gather", None))):
            errors.append(("client", _short(c), "a dask.distributed.Client (with map and gather), or None for this machine"))
    if errors:
        e = InputError(
            f"{len(errors)} error{'s' if len(errors) > 1 else ''} in the arguments:"
            + "".join(f"\n  - {p}: {r}, got {v}" for p, v, r in errors)
        )
        e.errors = errors  # type: ignore[attr-defined]
        e.field, e.value, e.rule = errors[0]  # type: ignore[attr-defined]
        raise e


def _part(study: str, output: str, first: int, end: int) -> Tuple[int, int, int]:
    """One Dask task: the rows ``first..end`` written; returns ``(first, end, failed)``."""
    return first, end, _epicycle.sweep_part(study, output, first, end)


@dataclasses.dataclass(frozen=True)
class Sweep:
    """What :func:`sweep` did, and where the rows are.

    ``variants``: rows of the study; ``computed``: rows this run wrote; ``skipped``: rows
    found already written (a restarted study); ``failed``: rows of this run whose variant
    failed (status ``failed``, with its error); ``files``: Parquet files of the study;
    ``output``: the folder; ``engine``: ``"local"`` or ``"dask"``; ``seconds``: the
    wall-clock time of the run; ``manifest``: the study's ``_study.json`` (columns, units,
    hash, provenance).
    """

    variants: int
    computed: int
    skipped: int
    failed: int
    files: int
    output: str
    engine: str
    seconds: float
    manifest: Dict[str, Any]

    def table(self) -> Any:
        """The rows as a ``pyarrow.Table``, in variant order (needs ``pyarrow``)."""
        try:
            import pyarrow.dataset as ds
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Sweep.table() needs pyarrow: pip install pyarrow") from e
        t = ds.dataset(self.output, format="parquet").to_table()
        return t.sort_by("variant")

    def to_pandas(self) -> Any:
        """The rows as a ``pandas.DataFrame`` (needs ``pyarrow`` and ``pandas``)."""
        return self.table().to_pandas()


def study_info(study: PathLike) -> Dict[str, Any]:
    """The study file read and checked (raises :class:`InputError` with every error):
    its name, hash, number of variants, parts and manifest."""
    _checked(study=study)
    info = _epicycle.sweep_study(os.fspath(study))
    info["manifest"] = json.loads(info["manifest"])
    return info


def sweep(
    study: PathLike,
    output: PathLike = "sweep",
    client: Optional[Any] = None,
    force: bool = False,
    progress: Optional[Callable[[float], Any]] = None,
) -> Sweep:
    """Runs the study file ``study`` into the folder ``output`` and returns a
    :class:`Sweep`.

    Without ``client`` the rows are computed here, on every core (the Rust core's thread
    pool), exactly as ``epicycle sweep STUDY -o OUTPUT`` does, one Parquet file at a time:
    Ctrl-C stops the study between files (a restart skips the files written).
    ``progress``, a callable, is given the fraction of rows done (0 to 1) after each
    file. With a
    ``dask.distributed.Client`` each Parquet file is one task on the cluster
    (``client.map``); the rows are identical to the local run's. Either way the parts
    already written for this study are skipped, and a folder that holds another study's
    rows raises :class:`InputError` unless ``force``.
    """
    _checked(study=study, output=output, force=force, client=client, progress=progress)
    path = os.path.abspath(os.fspath(study))
    out = os.path.abspath(os.fspath(output))
    started = time.perf_counter()
    info = _epicycle.sweep_study(path)
    todo: List[Tuple[int, int]] = _epicycle.sweep_prepare(path, out, bool(force))
    total = int(info["variants"])
    done = total - sum(b - a for a, b in todo)
    if progress is not None:
        progress(done / total if total else 1.0)
    results: List[Tuple[int, int, int]] = []
    if client is None:
        # One file at a time, each computed on every core by the Rust core: between
        # files the interpreter runs, so Ctrl-C stops the study (the files written stay,
        # and a restart skips them) and `progress` hears of each file.
        for a, b in todo:
            results.append(_part(path, out, a, b))
            done += b - a
            if progress is not None:
                progress(done / total)
        engine = "local"
    else:
        futures = client.map(
            _part,
            [path] * len(todo),
            [out] * len(todo),
            [a for a, _ in todo],
            [b for _, b in todo],
            pure=False,
        )
        if progress is None:
            results = client.gather(futures)
        else:
            from distributed import as_completed

            for fut in as_completed(futures):
                a, b, f = fut.result()
                results.append((a, b, f))
                done += b - a
                progress(done / total)
        engine = "dask"
    computed = sum(b - a for a, b, _ in results)
    s = {
        "variants": total,
        "computed": computed,
        "skipped": total - computed,
        "failed": sum(f for _, _, f in results),
        "files": len(info["parts"]),
    }
    seconds = time.perf_counter() - started
    with open(os.path.join(out, "_study.json"), encoding="utf-8") as f:
        manifest = json.load(f)
    return Sweep(
        variants=int(s["variants"]),
        computed=int(s["computed"]),
        skipped=int(s["skipped"]),
        failed=int(s["failed"]),
        files=int(s["files"]),
        output=out,
        engine=engine,
        seconds=seconds,
        manifest=manifest,
    )
