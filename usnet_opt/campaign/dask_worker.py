"""Preload of the Dask workers that the ``dask-local`` executor starts (``dask_setup``).

Distributed imports this module in every worker process of the LocalCluster and calls
:func:`dask_setup`, in the worker's main thread, before any trial runs. It makes those workers
behave like the local pool's:

* they ignore SIGINT. Ctrl-C in a terminal (or ``timeout -s INT``) signals the whole process
  group, the LocalCluster's workers included; without this each worker shuts itself down
  mid-trial, prints its tracebacks, and is restarted by its nanny while the campaign stops.
  The campaign process owns Ctrl-C: it cancels the trials and stops the cluster;
* they cap OpenMP/BLAS threads and solver helper processes at one per worker where the
  environment does not say otherwise (see :func:`usnet_opt.campaign.executors.limit_threads`).

Workers of a cluster the user started (``dask worker``) do not load it: Ctrl-C in their own
terminal must still stop them. Their trials cap threads per task instead.
"""

from __future__ import annotations

import signal
import threading
from typing import Any

__all__ = ["dask_setup"]


def dask_setup(worker: Any) -> None:
    """Distributed's preload hook: ignore SIGINT and cap threads in this worker process.

    Parameters
    ----------
    worker : distributed.Worker
        The worker being started (unused: the settings are per process).
    """
    from usnet_opt.campaign.executors import limit_threads

    if threading.current_thread() is threading.main_thread():  # signals are set from there only
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    limit_threads()
