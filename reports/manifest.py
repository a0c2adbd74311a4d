"""The report's manifest: what was run, where, with what, on which instances (issue 19).

:func:`write_report_data` is what :func:`reports.html.build_report` calls: it writes the
per-instance tables (:mod:`reports.instances`) and ``manifest.json`` next to ``index.html``
and returns what the page shows of them (the links, the manifest's sha256).

``manifest.json`` holds the profile (the store's tag of the run), the git commits and package
versions of the trials (from their records) and of the report, the machine that rendered it and
the hosts that ran the trials, the store's path, the sha256 of every data file, and one entry
per trial: its experiment, key, seed, status and the sha256 of its instance, which the trial
stored in its record (see :func:`instance_hashes` for what is hashed and how; the report
rebuilds no instance). It is written with sorted keys and no
timestamp, so rendering the same store on the same machine writes the same bytes, and the hash
printed in the report names the whole provenance.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

# The encodings the trials hash their instances with (validation.experiments.base.InstanceHashes).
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
    "instance_kinds",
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

_POSITIONS_ENCODING = POSITIONS_ENCODING
_DESTROYED_ENCODING = DESTROYED_ENCODING
_HASH_FIELDS = ("swarm_sha256", "positions_sha256", "destroyed_sha256")


def instance_kinds() -> dict[str, str]:
    """How each experiment builds its instance, as its declaration says
    (:attr:`validation.experiments.base.Experiment.instance_kind`, one of
    :data:`validation.experiments.base.INSTANCE_KIND_CHOICES`).

    Examples
    --------
    >>> instance_kinds()["fig11"], instance_kinds()["claims"]
    ('one-off', 'none')
    """
    from validation.experiments import declarations

    return {name: declaration.instance_kind for declaration in declarations() for name in declaration.names}


def __getattr__(name: str) -> Any:
    # INSTANCE_KINDS follows the experiments' declarations (and register_experiment).
    if name == "INSTANCE_KINDS":
        return instance_kinds()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def file_sha256(path: str | os.PathLike[str]) -> str:
    """The sha256 (hex) of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def instance_hashes(
    experiment: str, parameters: Mapping[str, Any], seed: int, metrics: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """The hashes of a trial's instance, as the trial stored them in its record.

    The trial that built the instance hashed it
    (:class:`validation.experiments.base.InstanceHashes`, the record's ``instance``); the report
    reads the hashes and never rebuilds an instance. The N = 1,000 benchmark's records
    (``morphica``, ``limits``) store the same hashes as fields of their own.

    Parameters
    ----------
    experiment : str
        The trial's experiment (:func:`instance_kinds` names its kind; an unknown one gives
        ``"unknown"``).
    parameters : mapping
        The trial's parameters (``destroyed`` counts the destroyed UAVs of a record that stores
        no count of its own).
    seed : int
        The trial's seed (unused: the record holds the hashes of its instance).
    metrics : mapping, optional
        The trial's stored record (None for a failed trial).

    Returns
    -------
    dict
        ``kind``; ``swarm_sha256``: the initial swarm (:func:`positions_sha256`);
        ``positions_sha256``: the positions the trial's method starts from (the remaining UAVs
        after a one-off UED; the whole swarm for a general UED); ``destroyed_sha256``: the
        destroyed set (:func:`destroyed_sha256`; for a general UED the UAVs its events destroyed);
        ``n_destroyed``. Every hash is None for an experiment without a swarm, and for a trial
        that stored none (a failed trial: ``error`` says so).

    Examples
    --------
    >>> instance_hashes("claims", {}, 0)["positions_sha256"] is None
    True
    >>> instance_hashes("fig11", {"destroyed": 2}, 0, {"instance": {"swarm_sha256": "a", "positions_sha256": "b",
    ...                                                             "destroyed_sha256": "c", "n_destroyed": 2}})["swarm_sha256"]
    'a'
    """
    kind = instance_kinds().get(experiment, "unknown")
    out: dict[str, Any] = {"kind": kind, "swarm_sha256": None, "positions_sha256": None, "destroyed_sha256": None,
                           "n_destroyed": None}
    if kind == "none":
        return out
    recorded = dict(metrics or {})
    stored = recorded.get("instance") if isinstance(recorded.get("instance"), Mapping) else recorded
    if not all(isinstance(stored.get(name), str) for name in _HASH_FIELDS):
        # A failed trial stored no record; it is listed, not dropped.
        out["error"] = "The trial stored no hashes of its instance (it failed, or its record predates them)."
        return out
    count = stored.get("n_destroyed", parameters.get("destroyed"))
    out.update({name: stored[name] for name in _HASH_FIELDS}, n_destroyed=None if count is None else int(count))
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
