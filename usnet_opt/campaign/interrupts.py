"""Ctrl-C (SIGINT) handling shared by the campaign runner and its executors.

A campaign is stopped by Ctrl-C at one of two moments, and both must leave the store whole:

* while an outcome is being written: :func:`deferred_sigint` holds the interrupt until the
  write's transaction is committed, so a trial that finished is never lost to a Ctrl-C that
  arrived a millisecond later;
* while the executor stops its workers: :func:`shielded_from_sigint` swallows further Ctrl-Cs
  (saying once that the stop is under way) so that an impatient second Ctrl-C cannot break
  the teardown halfway and leave worker processes or a Dask cluster behind. Every teardown
  step it guards has its own time limit, so it cannot hang.

Both act only in the main thread, and only when SIGINT has Python's default handler: a process
that ignores SIGINT (a background job, ``nohup``) or installed its own handler keeps it.
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["deferred_sigint", "shielded_from_sigint"]


def _owns_sigint() -> bool:
    """True when this thread may replace the SIGINT handler and the handler is Python's own."""
    return (
        threading.current_thread() is threading.main_thread()
        and signal.getsignal(signal.SIGINT) is signal.default_int_handler
    )


@contextmanager
def deferred_sigint() -> Iterator[None]:
    """Run the block to its end, then raise the KeyboardInterrupt a Ctrl-C asked for meanwhile.

    Examples
    --------
    >>> with deferred_sigint():
    ...     pass
    """
    if not _owns_sigint():
        yield
        return
    received: list[int] = []

    def remember(signum: int, frame: Any) -> None:
        received.append(signum)

    signal.signal(signal.SIGINT, remember)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if received:
        raise KeyboardInterrupt


@contextmanager
def shielded_from_sigint(message: str = "stopping the workers; finished trials are stored") -> Iterator[None]:
    """Run a teardown block that further Ctrl-Cs do not interrupt (they print ``message`` once).

    Parameters
    ----------
    message : str, optional
        What a second Ctrl-C prints on stderr.

    Examples
    --------
    >>> with shielded_from_sigint():
    ...     pass
    """
    if not _owns_sigint():
        yield
        return
    told: list[bool] = []

    def tell(signum: int, frame: Any) -> None:
        if not told:
            told.append(True)
            print(f"usnet-opt: {message} ...", file=sys.stderr, flush=True)

    signal.signal(signal.SIGINT, tell)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
