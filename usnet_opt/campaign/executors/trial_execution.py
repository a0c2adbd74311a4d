"""What every executor runs for one trial: the trial function found by name, called, its outcome.

Trial functions are addressed by an importable ``"module:function"`` string
(:func:`resolve_function`, :func:`function_path`), which spawned workers and Dask workers
import themselves; no closure ever needs pickling. :func:`execute_trial` turns a task into an
outcome and never raises for a failing trial: exceptions raised inside it, a non-dict return
value, and metrics that cannot be written as JSON become ``"failed"`` outcomes with the error
text and traceback. Each outcome carries its provenance (:func:`package_version`,
:func:`git_commit`). :func:`limit_threads` caps the BLAS/OpenMP threads of a worker.
"""

from __future__ import annotations

import functools
import importlib
import json
import os
import socket
import subprocess
import sys
import time
import traceback as traceback_module
from collections.abc import Callable, Mapping
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.json_ready import to_json_ready

__all__ = [
    "resolve_function",
    "function_path",
    "package_version",
    "git_commit",
    "execute_trial",
    "limit_threads",
]

#: Environment variables that cap the thread pools of OpenMP, BLAS and friends in local workers.
_THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)


# -- trial functions ----------------------------------------------------------------------------
def resolve_function(path: str) -> Callable[[dict[str, Any], int], Mapping[str, Any]]:
    """Import and return the trial function named by ``"package.module:function"``.

    Parameters
    ----------
    path : str
        ``"module:function"``; the function part may be dotted (``"module:Class.method"``).

    Returns
    -------
    callable
        The trial function (imports are cached per process).

    Raises
    ------
    InvalidParameterError
        If ``path`` is not of the form ``"module:function"``, or does not name a callable.
    """
    if not isinstance(path, str) or path.count(":") != 1 or not all(path.split(":")):
        raise InvalidParameterError(
            parameter_message("function", "resolve_function", "a 'module:function' string", path)
        )
    return _resolve_cached(path)


@functools.lru_cache(maxsize=256)
def _resolve_cached(path: str) -> Callable[[dict[str, Any], int], Mapping[str, Any]]:
    module_name, qualname = path.split(":")
    try:
        target: Any = importlib.import_module(module_name)
    except ImportError as exc:
        raise InvalidParameterError(
            f"The trial function {path!r} cannot be imported: module {module_name!r} failed to import ({exc})."
        ) from exc
    for part in qualname.split("."):
        try:
            target = getattr(target, part)
        except AttributeError as exc:
            raise InvalidParameterError(
                f"The trial function {path!r} cannot be imported: {module_name!r} has no attribute {qualname!r}."
            ) from exc
    if not callable(target):
        raise InvalidParameterError(
            f"The trial function {path!r} must be callable. Got a {type(target).__name__} instead."
        )
    return target


def function_path(function: str | Callable[..., Any]) -> str:
    """Return the ``"module:function"`` address of a trial function (a string is checked, kept).

    A callable must be importable by that address (a module-level function), because worker
    processes import it by name; lambdas and nested functions are refused.

    Parameters
    ----------
    function : str or callable
        A ``"module:function"`` string (checked by importing it) or a module-level function.

    Raises
    ------
    InvalidParameterError
        If the function cannot be addressed or imported by name.
    """
    if isinstance(function, str):
        resolve_function(function)
        return function
    if not callable(function):
        raise InvalidParameterError(
            parameter_message(
                "function_or_registry", "run_campaign", "a 'module:function' string, a function or a mapping", function
            )
        )
    module = getattr(function, "__module__", None)
    qualname = getattr(function, "__qualname__", None)
    if not module or not qualname or "<" in qualname:
        raise InvalidParameterError(
            f"The trial function {function!r} must be a module-level function that workers can import "
            f"by 'module:function'. Got {qualname!r} from module {module!r} instead."
        )
    path = f"{module}:{qualname}"
    if module == "__main__" or resolve_function(path) is not function:
        raise InvalidParameterError(
            f"The trial function {function!r} must be importable as {path!r} by worker processes "
            f"(functions defined in __main__ or replaced after definition are not)."
        )
    return path


# -- provenance -------------------------------------------------------------------------------
@functools.lru_cache(maxsize=1)
def package_version() -> str | None:
    """``usnet_opt.__version__`` if defined, else the installed distribution's version, else None."""
    import usnet_opt

    version = getattr(usnet_opt, "__version__", None)
    if version:
        return str(version)
    from importlib import metadata

    try:
        return metadata.version("usnet-opt")
    except Exception:  # noqa: BLE001 - not installed, or broken metadata: provenance is best effort
        return None


@functools.lru_cache(maxsize=1)
def git_commit() -> str | None:
    """The git commit (``git rev-parse HEAD``) of the checkout holding usnet_opt, or None.

    None when git is missing, the package is not in a git checkout, or git does not answer in
    time; provenance is best effort and must never fail a trial.
    """
    # This module's own folder: usnet_opt.__file__ is None when usnet_opt is (mis)resolved as
    # a namespace package, e.g. shadowed by a tests/usnet_opt folder on sys.path.
    folder = Path(__file__).resolve().parent
    try:
        completed = subprocess.run(
            ["git", "-C", str(folder), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    commit = completed.stdout.strip()
    if completed.returncode != 0 or len(commit) < 7:
        return None
    return commit


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


def execute_trial(function: str, payload: Mapping[str, Any]) -> dict[str, Any]:
    """Evaluate one trial and return its outcome; never raises for a failing trial.

    This is what every executor runs (in a worker process, a Dask worker, or in-process).

    Parameters
    ----------
    function : str
        ``"module:function"`` of the trial function ``f(parameters: dict, seed: int) -> dict``.
    payload : Mapping[str, object]
        ``{"key": str, "parameters": dict, "seed": int}``; the function receives a fresh copy
        of the parameters, so a function that mutates them cannot affect other trials.

    Returns
    -------
    dict
        ``key``, ``status`` (``"ok"`` / ``"failed"``), ``metrics_json`` (JSON text of the
        returned metrics, ok only), ``error`` and ``traceback`` (failed only), ``wall_time_s``,
        ``started_at``, ``finished_at`` (UTC ISO 8601), ``hostname``, ``package_version`` and
        ``git_commit``.
    """
    started_at = _now()
    start = time.perf_counter()
    outcome: dict[str, Any] = {"key": payload["key"], "status": "failed", "metrics_json": None,
                               "error": None, "traceback": None}
    try:
        trial_function = resolve_function(function)
        parameters = json.loads(json.dumps(payload["parameters"]))
        metrics = trial_function(parameters, int(payload["seed"]))
        if not isinstance(metrics, Mapping):
            raise TypeError(
                f"The trial function {function!r} must return a dict of metrics. "
                f"Got a {type(metrics).__name__} instead."
            )
        # Metrics are serialised here, in the worker, so unserialisable metrics fail this trial
        # (with a traceback pointing at it) rather than the parent process.
        outcome["metrics_json"] = json.dumps(to_json_ready(dict(metrics)), sort_keys=True)
        outcome["status"] = "ok"
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - a failing trial is data, not a crash
        outcome["error"] = f"{type(exc).__name__}: {exc}"
        outcome["traceback"] = traceback_module.format_exc()
    outcome["wall_time_s"] = time.perf_counter() - start
    outcome["started_at"] = started_at
    outcome["finished_at"] = _now()
    outcome["hostname"] = socket.gethostname()
    outcome["package_version"] = package_version()
    outcome["git_commit"] = git_commit()
    return outcome


def _failed_outcome(key: str, error: BaseException | str, tb: str | None = None) -> dict[str, Any]:
    """Outcome of a trial whose execution failed outside the trial function (dead worker...)."""
    text = error if isinstance(error, str) else f"{type(error).__name__}: {error}"
    if tb is None and isinstance(error, BaseException):
        tb = "".join(traceback_module.format_exception(type(error), error, error.__traceback__))
    now = _now()
    return {
        "key": key,
        "status": "failed",
        "metrics_json": None,
        "error": text,
        "traceback": tb,
        "wall_time_s": None,
        "started_at": None,
        "finished_at": now,
        "hostname": None,
        "package_version": package_version(),
        "git_commit": git_commit(),
    }



def limit_threads() -> None:
    """Cap OpenMP/BLAS threads and solver helper processes at one in this process, unless set.

    Sets ``OMP_NUM_THREADS`` and friends to 1 where the environment does not set them (acting on
    libraries loaded afterwards), sets ``USNET_OPT_SOLVER_PROCESSES=1`` likewise (a solver must
    not start helper processes beside a worker that already has a core), and, when torch is
    already imported, lowers its intra-op threads to ``OMP_NUM_THREADS``: a worker that imported
    torch before the cap would otherwise run one thread per core in every worker. Idempotent
    and cheap, so Dask trials call it before each trial.
    """
    for variable in _THREAD_VARIABLES:
        os.environ.setdefault(variable, "1")
    os.environ.setdefault("USNET_OPT_SOLVER_PROCESSES", "1")
    torch = sys.modules.get("torch")
    if torch is not None:
        try:
            wanted = max(1, int(os.environ["OMP_NUM_THREADS"]))
        except ValueError:  # an unparsable value: the safe reading
            wanted = 1
        if torch.get_num_threads() > wanted:
            torch.set_num_threads(wanted)

