"""The report's manifest: what was run, where, with what, on which instances (issue 19).

:func:`write_report_data` is what :func:`reports.html.build_report` calls: it writes the
per-instance tables (:mod:`reports.instances`) and ``manifest.json`` next to ``index.html``
and returns what the page shows of them (the links, the manifest's sha256).

``manifest.json`` holds the profile (the store's tag of the run), the git commits and package
versions of the trials (from their records) and of the report, the machine that rendered it and
the hosts that ran the trials, the store's path, the sha256 of every data file, and one entry
per trial: its experiment, key, seed, status and the sha256 of its instance (see
:func:`instance_hashes` for what is hashed and how). It is written with sorted keys and no
timestamp, so rendering the same store on the same machine writes the same bytes, and the hash
printed in the report names the whole provenance.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import platform
from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

# The destroyed sets' encoding is the records' own (general-UED records store their hash).
from usnet_opt.hashing import DESTROYED_ENCODING, POSITIONS_ENCODING, positions_sha256
from usnet_opt.hashing import indices_sha256 as destroyed_sha256

__all__ = [
    "INSTANCE_KINDS",
    "MANIFEST_NAME",
    "MANIFEST_VERSION",
    "PACKAGES",
    "build_manifest",
    "destroyed_sha256",
    "file_sha256",
    "instance_hashes",
    "positions_sha256",
    "write_manifest",
    "write_report_data",
]

MANIFEST_NAME = "manifest.json"
#: Bumped whenever a field of the manifest changes meaning.
MANIFEST_VERSION = 1

#: Packages whose versions the manifest records (those not installed are recorded as such).
PACKAGES = ("usnet-opt", "numpy", "scipy", "pandas", "pyarrow", "networkx", "torch", "cvxpy", "clarabel",
            "pyscipopt", "casadi", "matplotlib", "jinja2", "weasyprint")

#: How each experiment builds its instance: ``"one-off"`` (the seeded swarm and the seeded
#: breaking UED of :func:`validation.experiments.profiles.one_off_instance`), ``"general"``
#: (the seeded swarm; a scenario's destructions are drawn during the run) or ``"none"`` (no
#: swarm: meta-training, the claims ledger); ``"scale"`` and ``"mdsg"`` are rebuilt by their own
#: experiments' builders (:func:`validation.experiments.scale.scale_instance`,
#: :func:`validation.experiments.mdsg_logs.mdsg_instance`); ``"stored"``: the trial stored its own
#: instance's hashes in its record (``swarm_sha256``, ``positions_sha256``, ``destroyed_sha256``), so
#: the report reads them instead of rebuilding the instance.
INSTANCE_KINDS: dict[str, str] = {
    "fig6": "one-off", "fig7": "one-off", "fig8": "one-off", "fig9": "none", "fig10": "one-off",
    "fig11": "one-off", "fig12": "one-off", "fig15_16": "general", "gaps": "one-off", "scale": "scale",
    "mdsg": "mdsg", "morphica": "stored", "limits": "stored", "claims": "none",
}

_POSITIONS_ENCODING = POSITIONS_ENCODING
_DESTROYED_ENCODING = DESTROYED_ENCODING


def file_sha256(path: str | os.PathLike[str]) -> str:
    """The sha256 (hex) of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@functools.lru_cache(maxsize=64)
def _swarm(n_uavs: int, swarm_seed: int) -> tuple[np.ndarray, str]:
    from validation.experiments.profiles import initial_swarm

    swarm = initial_swarm({"n_uavs": n_uavs, "swarm_seed": swarm_seed})
    return swarm, positions_sha256(swarm)


@functools.lru_cache(maxsize=4096)
def _one_off(n_uavs: int, swarm_seed: int, destroyed: int, seed: int) -> tuple[str, str, str]:
    # Keyed by what one_off_instance reads, so the labels of one instance share the work.
    from validation.experiments.profiles import one_off_instance

    swarm, indices, remaining = one_off_instance({"n_uavs": n_uavs, "swarm_seed": swarm_seed, "destroyed": destroyed}, seed)
    return positions_sha256(swarm), positions_sha256(remaining), destroyed_sha256(indices)


@functools.lru_cache(maxsize=64)
def _scale(n_uavs: int, destroyed_fraction: float, seed: int) -> tuple[str, str, str]:
    from validation.experiments.scale import scale_instance

    swarm, indices, remaining = scale_instance(n_uavs, destroyed_fraction, seed)
    return positions_sha256(swarm), destroyed_sha256(indices), positions_sha256(remaining)


@functools.lru_cache(maxsize=4096)
def _mdsg(destroyed: int, case: int) -> tuple[str, str, str]:
    from validation.experiments.mdsg_logs import mdsg_instance

    found, swarm, remaining = mdsg_instance(destroyed, case)
    return positions_sha256(swarm), destroyed_sha256(found.destroyed), positions_sha256(remaining)


def instance_hashes(
    experiment: str, parameters: Mapping[str, Any], seed: int, metrics: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """The hashes of a trial's instance, recomputed with the experiment's own instance builder.

    Parameters
    ----------
    experiment : str
        The trial's experiment (a key of :data:`INSTANCE_KINDS`; others give kind ``"unknown"``).
    parameters : mapping
        The trial's parameters (``n_uavs``, ``swarm_seed``, ``destroyed`` where it has them).
    seed : int
        The trial's seed (it draws the destruction).

    Returns
    -------
    dict
        ``kind``; ``swarm_sha256``: the initial swarm (:func:`positions_sha256`);
        ``positions_sha256``: the positions the trial's method starts from (the remaining UAVs
        after a one-off UED; the whole swarm for a general UED); ``destroyed_sha256``: the
        destroyed set (:func:`destroyed_sha256`; for a general UED, whose destructions are drawn
        during the run, the union of the UAVs its events destroyed, as the trial's record stores
        it in ``metrics``); ``n_destroyed``; and ``error`` when the instance could not be
        rebuilt (every hash None then). Experiments without a swarm give None hashes.

    Examples
    --------
    >>> instance_hashes("claims", {}, 0)["positions_sha256"] is None
    True
    """
    from usnet_opt.errors import UsnetError

    kind = INSTANCE_KINDS.get(experiment, "unknown")
    out: dict[str, Any] = {"kind": kind, "swarm_sha256": None, "positions_sha256": None, "destroyed_sha256": None,
                           "n_destroyed": None}
    n_uavs, swarm_seed = int(parameters.get("n_uavs", 200)), int(parameters.get("swarm_seed", 0))
    try:
        if kind == "one-off":
            destroyed = int(parameters["destroyed"])
            swarm, remaining, indices = _one_off(n_uavs, swarm_seed, destroyed, int(seed))
            out.update(swarm_sha256=swarm, positions_sha256=remaining, destroyed_sha256=indices, n_destroyed=destroyed)
        elif kind == "scale":
            swarm, indices, remaining = _scale(int(parameters["n_uavs"]), float(parameters["destroyed_fraction"]), int(seed))
            out.update(swarm_sha256=swarm, positions_sha256=remaining, destroyed_sha256=indices,
                       n_destroyed=int(round(float(parameters["destroyed_fraction"]) * int(parameters["n_uavs"]))))
        elif kind == "mdsg":
            swarm, indices, remaining = _mdsg(int(parameters["destroyed"]), int(seed))
            out.update(swarm_sha256=swarm, positions_sha256=remaining, destroyed_sha256=indices,
                       n_destroyed=int(parameters["destroyed"]))
        elif kind == "stored":
            recorded = dict(metrics or {})
            out.update(swarm_sha256=recorded.get("swarm_sha256"), positions_sha256=recorded.get("positions_sha256"),
                       destroyed_sha256=recorded.get("destroyed_sha256"), n_destroyed=int(parameters["destroyed"]))
        elif kind == "general":
            _, swarm = _swarm(n_uavs, swarm_seed)
            recorded = dict(metrics or {})
            out.update(swarm_sha256=swarm, positions_sha256=swarm, destroyed_sha256=recorded.get("destroyed_sha256"),
                       n_destroyed=sum(count for _, count in recorded.get("events", ())) if "events" in recorded else None)
    except (UsnetError, KeyError, TypeError, ValueError) as exc:
        # A trial whose instance cannot be rebuilt (it failed for that reason) is listed, not dropped.
        out["error"] = f"{type(exc).__name__}: {exc}"
    return out


def _versions() -> dict[str, str]:
    from importlib import metadata

    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def _machine() -> dict[str, Any]:
    try:
        memory = int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, OSError, ValueError):  # not POSIX
        memory = None
    try:
        available = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        available = os.cpu_count()
    return {
        "hostname": platform.node(),
        "system": platform.system(),
        "release": platform.release(),
        "machine": platform.machine(),
        "processor": platform.processor() or None,
        "python": f"{platform.python_implementation()} {platform.python_version()}",
        "cpu_count": os.cpu_count(),
        "cpus_available": available,
        "memory_bytes": memory,
    }


def _counts(records: Sequence[Mapping[str, Any]], field: str) -> dict[str, int]:
    return dict(sorted(Counter(str(r.get(field)) for r in records).items()))


def build_manifest(
    records: Sequence[Mapping[str, Any]],
    *,
    store_path: str | os.PathLike[str],
    profile: str | None,
    only: Sequence[str] | None = None,
    data_files: Mapping[str, str] | None = None,
) -> dict[str, Any]:
    """The manifest of the report of ``records`` (a JSON-ready dict).

    Parameters
    ----------
    records : sequence of dict
        The store records the report uses (ok and failed).
    store_path : str or os.PathLike
        The result store (recorded as an absolute path).
    profile : str or None
        The store's tag of the run (None: every record).
    only : sequence of str, optional
        The experiments the report was restricted to.
    data_files : mapping of str to str, optional
        ``{path relative to the report: sha256}`` of the data files written beside it.

    Returns
    -------
    dict
    """
    from usnet_opt.campaign.executors import git_commit
    from validation.experiments import experiment_names

    order = {name: i for i, name in enumerate(experiment_names())}
    ordered = sorted(records, key=lambda r: (order.get(r["experiment"], len(order)), r["experiment"], r["key"]))
    instances = [
        {"experiment": r["experiment"], "key": r["key"], "seed": r["seed"], "status": r.get("status"),
         **instance_hashes(r["experiment"], r.get("parameters") or {}, r["seed"], r.get("metrics"))}
        for r in ordered
    ]
    return {
        "manifest_version": MANIFEST_VERSION,
        "profile": profile,
        "only": None if only is None else list(only),
        "store": {
            "path": str(Path(store_path).resolve()),
            "trials": len(records),
            "ok": sum(1 for r in records if r.get("status") == "ok"),
            "failed": sum(1 for r in records if r.get("status") == "failed"),
        },
        "git_commit": {"report": git_commit(), "trials": _counts(records, "git_commit")},
        "package_versions": {"report": _versions(), "trials": {"usnet-opt": _counts(records, "package_version")}},
        "machine": {"report": _machine(), "trial_hosts": _counts(records, "hostname")},
        "encoding": {"positions_sha256": _POSITIONS_ENCODING, "swarm_sha256": _POSITIONS_ENCODING,
                     "destroyed_sha256": _DESTROYED_ENCODING},
        "data_files": dict(sorted((data_files or {}).items())),
        "instances": instances,
    }


def write_manifest(manifest: Mapping[str, Any], path: str | os.PathLike[str]) -> str:
    """Write ``manifest`` as JSON (sorted keys, indent 2, a final newline); return its sha256."""
    from usnet_opt.json_ready import to_json_ready

    text = json.dumps(to_json_ready(manifest), sort_keys=True, indent=2, allow_nan=False) + "\n"
    data = text.encode("utf-8")
    Path(path).write_bytes(data)
    return hashlib.sha256(data).hexdigest()


def write_report_data(
    store_path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    profile: str | None,
    only: Sequence[str] | None = None,
) -> dict[str, Any]:
    """Write the per-instance tables and ``manifest.json`` of a report into ``out_dir``.

    The records are those the report uses: the current plan of ``profile`` (every record when
    None), restricted to ``only``.

    Parameters
    ----------
    store_path : str or os.PathLike
        An existing result store.
    out_dir : str or os.PathLike
        The report's folder (created when missing).
    profile : str or None
        The store's tag of the run.
    only : sequence of str, optional
        Only these experiments.

    Returns
    -------
    dict
        What the report shows: ``manifest`` (its file name), ``manifest_sha256``,
        ``instances`` (how many trials it lists) and ``tables`` (per experiment: ``experiment``,
        ``rows``, the ``csv`` and ``parquet`` paths relative to ``out_dir``, and ``error``: why
        no table was written, else None).

    Raises
    ------
    DataFileError
        If the store does not exist or is not a result store.
    InvalidParameterError
        If ``only`` names an unknown experiment.
    """
    from reports.instances import write_instance_tables
    from usnet_opt.campaign import ResultStore
    from usnet_opt.errors import DataFileError
    from validation.experiments import check_experiment_names

    chosen = check_experiment_names(only, "build_report")
    path = Path(store_path)
    if not path.is_file():  # ResultStore would create it
        raise DataFileError(f"The result store {str(path)!r} does not exist; run the campaign first.")
    with ResultStore(path) as store:
        records = store.records(status=None, tag=profile)
    if chosen is not None:
        records = [r for r in records if r["experiment"] in chosen]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = write_instance_tables(records, out)
    tables, hashes = [], {}
    for experiment, entry in written.items():
        if "error" in entry:
            tables.append({"experiment": experiment, "rows": 0, "csv": None, "parquet": None, "error": entry["error"]})
            continue
        csv_name, parquet_name = (entry[kind].relative_to(out).as_posix() for kind in ("csv", "parquet"))
        tables.append({"experiment": experiment, "rows": entry["rows"], "csv": csv_name, "parquet": parquet_name,
                       "error": None})
        hashes[csv_name], hashes[parquet_name] = file_sha256(entry["csv"]), file_sha256(entry["parquet"])
    manifest = build_manifest(records, store_path=path, profile=profile, only=chosen, data_files=hashes)
    digest = write_manifest(manifest, out / MANIFEST_NAME)
    return {"manifest": MANIFEST_NAME, "manifest_sha256": digest, "instances": len(manifest["instances"]), "tables": tables}
