"""Demonstration and test trial functions for :mod:`usnet_opt.campaign`.

They live in the package (not under ``tests/``) because spawned and Dask worker processes
import trial functions by their ``"module:function"`` address, e.g.
``"usnet_opt.campaign.examples:square"``. They have no scientific content; each shows one
behaviour of the runner: a pure seeded computation, a slow trial, and a failing trial.
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

__all__ = ["square", "sleepy", "fail_when", "bad_metrics", "exit_when"]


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
