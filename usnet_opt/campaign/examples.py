"""Demonstration and test trial functions for :mod:`usnet_opt.campaign`.

They live in the package (not under ``tests/``) because spawned and Dask worker processes
import trial functions by their ``"module:function"`` address, e.g.
``"usnet_opt.campaign.examples:square"``. They have no scientific content; each shows one
behaviour of the runner: a pure seeded computation, a slow trial, a failing trial, a trial that
kills its process, a CPU-bound trial (the speed-up benchmark's), one that reports the threads
its worker process may use, and one that logs each computation of it and can wait for a signal
(the concurrent-runs tests').
"""

from __future__ import annotations

import json
import os
import signal
import time
from typing import Any

import numpy as np

__all__ = ["square", "sleepy", "fail_when", "bad_metrics", "exit_when", "cpu_burn", "thread_report", "logged"]


def square(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Return ``x**2`` and a seeded noisy copy of it (a pure function of its inputs).

    Parameters
    ----------
    parameters : dict
        ``{"x": number}``; an optional ``"tag"`` is echoed back.
    seed : int
        Seeds the noise.

    Returns
    -------
    dict
        ``{"x", "square", "noisy", "seed", "samples", "tag"}``; ``samples`` is a list (stored as
        JSON text when flattened).

    Examples
    --------
    >>> square({"x": 3}, seed=0)["square"]
    9
    >>> square({"x": 3}, seed=0) == square({"x": 3}, seed=0)
    True
    """
    x = parameters["x"]
    rng = np.random.default_rng(seed)
    samples = rng.normal(size=3)
    return {
        "x": x,
        "square": x * x,
        "noisy": float(x * x + samples[0]),
        "seed": seed,
        "samples": samples.round(12).tolist(),
        "tag": parameters.get("tag"),
    }


def sleepy(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Sleep ``parameters["sleep_s"]`` seconds, then return :func:`square`'s record.

    Used to keep trials in flight while a test interrupts a campaign.

    Parameters
    ----------
    parameters : dict
        ``{"x": number, "sleep_s": seconds}``.
    seed : int
        Seed of the :func:`square` record.
    """
    time.sleep(float(parameters["sleep_s"]))
    return square(parameters, seed)


def fail_when(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Raise ``ValueError`` when ``parameters["x"]`` is in ``parameters["fail_on"]``; else :func:`square`.

    Parameters
    ----------
    parameters : dict
        ``{"x": number, "fail_on": [numbers]}``.
    seed : int
        Seed of the :func:`square` record.

    Examples
    --------
    >>> fail_when({"x": 1, "fail_on": [2]}, seed=0)["square"]
    1
    >>> fail_when({"x": 2, "fail_on": [2]}, seed=0)
    Traceback (most recent call last):
    ...
    ValueError: fail_when was asked to fail for x=2
    """
    if parameters["x"] in parameters.get("fail_on", []):
        raise ValueError(f"fail_when was asked to fail for x={parameters['x']}")
    return square(parameters, seed)


def logged(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Log that this trial is being computed, wait for a gate file if asked, then :func:`fail_when`.

    Each call appends one JSON line (``x``, ``seed``, process id) to ``parameters["log"]``
    before anything else, so the log counts how often each trial was computed, across every
    process that computed it (appends of one short line are atomic). With ``parameters["gate"]``
    it then waits until that file exists, so a test can hold trials in flight until it has seen
    what it wants (e.g. two runs each leasing trials), without guessing how long that takes.

    Parameters
    ----------
    parameters : dict
        ``{"x": number, "log": path, "gate": path (optional), "gate_timeout_s": seconds
        (default 120), "fail_on": [numbers] (optional)}``.
    seed : int
        Seed of the :func:`square` record.

    Raises
    ------
    TimeoutError
        If the gate file does not appear within ``gate_timeout_s`` (the trial fails, and a
        test waiting for it sees why, instead of hanging).
    ValueError
        When ``x`` is in ``fail_on``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> log = pathlib.Path(tempfile.mkdtemp()) / "log.jsonl"
    >>> logged({"x": 3, "log": str(log)}, seed=0)["square"]
    9
    >>> json.loads(log.read_text())["x"]
    3
    """
    with open(parameters["log"], "a", encoding="utf-8") as log:
        log.write(json.dumps({"x": parameters["x"], "seed": seed, "pid": os.getpid()}) + "\n")
    gate = parameters.get("gate")
    if gate is not None:
        timeout_s = float(parameters.get("gate_timeout_s", 120.0))
        deadline = time.monotonic() + timeout_s
        while not os.path.exists(gate):
            if time.monotonic() > deadline:
                raise TimeoutError(f"logged: the gate file {gate!r} did not appear within {timeout_s:g} s")
            time.sleep(0.01)
    return fail_when(parameters, seed)


def bad_metrics(parameters: dict[str, Any], seed: int) -> Any:
    """Return something the runner must reject: a list (``kind="list"``) or unserialisable metrics.

    With ``kind="object"`` the metrics hold an ``object()``, which has no JSON form. Either way
    the trial is stored as failed, with the reason, and the campaign goes on.

    Parameters
    ----------
    parameters : dict
        ``{"kind": "list" | "object"}``.
    seed : int
        Echoed in the list.
    """
    if parameters.get("kind", "list") == "list":
        return [seed]
    return {"value": object()}


def exit_when(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Kill the worker process (``os._exit``) when ``parameters["x"]`` is in ``parameters["exit_on"]``.

    Simulates a trial that crashes its process (a segfault, the out-of-memory killer); only for
    process-pool executors -- in-process it would end the caller. Otherwise :func:`square`.

    Parameters
    ----------
    parameters : dict
        ``{"x": number, "exit_on": [numbers], "sleep_s": seconds before exiting}``.
    seed : int
        Seed of the :func:`square` record.
    """
    if parameters["x"] in parameters.get("exit_on", []):
        time.sleep(float(parameters.get("sleep_s", 0.0)))
        os._exit(3)
    return square(parameters, seed)


def cpu_burn(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Spend CPU time in pure Python: ``parameters["iterations"]`` steps of a seeded integer recurrence.

    The work holds the GIL and uses no BLAS or OpenMP, so its time on N workers measures the
    executor's parallelism alone (no thread pools to oversubscribe, no memory bandwidth limit).
    The result is a pure function of the inputs.

    Parameters
    ----------
    parameters : dict
        ``{"iterations": int}``; an optional ``"x"`` is echoed back.
    seed : int
        Start of the recurrence.

    Returns
    -------
    dict
        ``{"x", "iterations", "value"}``.

    Examples
    --------
    >>> cpu_burn({"iterations": 1000}, seed=1) == cpu_burn({"iterations": 1000}, seed=1)
    True
    >>> cpu_burn({"iterations": 10}, seed=1)["value"] != cpu_burn({"iterations": 10}, seed=2)["value"]
    True
    """
    iterations = int(parameters["iterations"])
    value = seed & 0xFFFFFFFF
    for _ in range(iterations):
        value = (value * 1103515245 + 12345) & 0x7FFFFFFF  # the C standard's LCG: integer work only
    return {"x": parameters.get("x"), "iterations": iterations, "value": value}


def thread_report(parameters: dict[str, Any], seed: int) -> dict[str, Any]:
    """Report the threads this trial's process may use: thread variables, torch's threads, the CPUs.

    A campaign of N workers must not run N x (cores) threads; this trial shows what each worker
    actually allows. With ``parameters["torch"]`` true (default) it imports torch, as the GCN
    experiments do, and reports ``torch.get_num_threads()``.

    Parameters
    ----------
    parameters : dict
        ``{"torch": bool}`` (optional).
    seed : int
        Echoed back.

    Returns
    -------
    dict
        ``{"pid", "seed", "env": {variable: value or None}, "torch_threads": int or None,
        "solver_processes": value of USNET_OPT_SOLVER_PROCESSES or None, "sigint_ignored": bool}``
        (whether the process ignores Ctrl-C, as the campaign's own workers do).
    """
    from usnet_opt.campaign.executors.trial_execution import _THREAD_VARIABLES

    torch_threads = None
    if parameters.get("torch", True):
        import torch

        torch_threads = int(torch.get_num_threads())
    return {
        "pid": os.getpid(),
        "seed": seed,
        "env": {variable: os.environ.get(variable) for variable in _THREAD_VARIABLES},
        "torch_threads": torch_threads,
        "solver_processes": os.environ.get("USNET_OPT_SOLVER_PROCESSES"),
        "sigint_ignored": signal.getsignal(signal.SIGINT) is signal.SIG_IGN,
    }
