"""Capture what solver libraries write straight to the process's stdout or stderr.

Bonmin and Cbc print their logs to file descriptor 1, and SCIP's LP solver writes some warnings
(e.g. "Cannot set feasibility tolerance ... without GMP") to descriptor 2, past the logging
that Python or SCIP controls. Redirected to a file while the solver runs, that text goes into
the result's log instead of interleaving with progress bars and JSON output.
"""

from __future__ import annotations

import contextlib
import os
import sys
from typing import Iterator

__all__ = ["captured_descriptor", "read_text"]


@contextlib.contextmanager
def captured_descriptor(descriptor: int, path: str) -> Iterator[None]:
    """Send what is written to file ``descriptor`` (1: stdout, 2: stderr) into ``path`` (appended).

    Python's own buffer of that stream is flushed before and after, so nothing written before
    the block lands in the file and nothing written in it is lost.
    """
    if descriptor not in (1, 2):
        raise ValueError(f"captured_descriptor: descriptor must be 1 (stdout) or 2 (stderr), got {descriptor!r}")
    stream = sys.stdout if descriptor == 1 else sys.stderr
    stream.flush()
    saved = os.dup(descriptor)
    try:
        with open(path, "ab") as target:
            os.dup2(target.fileno(), descriptor)
            try:
                yield
            finally:
                stream.flush()
                os.dup2(saved, descriptor)
    finally:
        os.close(saved)


def read_text(path: str) -> str:
    """The file's text ('' when it does not exist); undecodable bytes are replaced."""
    if os.path.exists(path):
        with open(path, errors="replace") as handle:
            return handle.read()
    return ""
