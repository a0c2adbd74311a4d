"""Progress reporting of a campaign: a tqdm bar on stderr.

The bar counts the trials this run evaluates (``done/total`` with tqdm's rate and ETA, so the
remaining count is ``total - done``), and its postfix shows how many of them failed, how many
trials were skipped because the store already had them, and, when another run on the same store
computes some of them, how many it computed (``elsewhere``) and how many this run waits for. On
a terminal it refreshes often; when stderr is not a terminal (a log file, CI) it writes a line
at most every 30 s and at the end.
"""

from __future__ import annotations

import sys
from typing import IO, Any

__all__ = ["CampaignProgress"]

#: Refresh interval (seconds) when stderr is not a terminal, to keep logs short.
NON_TTY_INTERVAL_S = 30.0


class CampaignProgress:
    """Progress of one campaign run.

    Parameters
    ----------
    total : int
        Number of trials this run will evaluate (or see another run evaluate).
    skipped : int, optional
        Trials not run because the store already holds them (shown in the postfix).
    enabled : bool, optional
        False disables all output.
    file : file-like, optional
        Where to write (default: ``sys.stderr`` at construction time).
    description : str, optional
        Label in front of the bar.

    Attributes
    ----------
    ok, failed, skipped : int
        Counts so far.
    elsewhere : int
        Trials of ``total`` another run computed and stored while this one ran.
    """

    def __init__(
        self,
        total: int,
        *,
        skipped: int = 0,
        enabled: bool = True,
        file: IO[str] | None = None,
        description: str = "campaign",
    ) -> None:
        self.total = total
        self.ok = 0
        self.failed = 0
        self.skipped = skipped
        self.elsewhere = 0
        self._waiting = 0
        self._bar: Any = None
        if not enabled:
            return
        from tqdm import tqdm

        stream = file if file is not None else sys.stderr
        is_tty = bool(getattr(stream, "isatty", lambda: False)())
        self._bar = tqdm(
            total=total,
            desc=description,
            unit="trial",
            file=stream,
            mininterval=0.1 if is_tty else NON_TTY_INTERVAL_S,
            maxinterval=NON_TTY_INTERVAL_S * 2 if not is_tty else 10.0,
            dynamic_ncols=is_tty,
            leave=True,
        )
        self._bar.set_postfix(self._postfix(), refresh=False)

    def _postfix(self) -> dict[str, int]:
        postfix = {"failed": self.failed, "skipped": self.skipped}
        if self.elsewhere:
            postfix["elsewhere"] = self.elsewhere
        if self._waiting:
            postfix["waiting"] = self._waiting
        return postfix

    @property
    def done(self) -> int:
        """Trials finished in this run (ok or failed)."""
        return self.ok + self.failed

    @property
    def remaining(self) -> int:
        """Trials of this run not finished yet (here or elsewhere)."""
        return self.total - self.done - self.elsewhere

    def update(self, status: str) -> None:
        """Count one finished trial.

        Parameters
        ----------
        status : {"ok", "failed"}
            The trial's status.
        """
        if status == "ok":
            self.ok += 1
        else:
            self.failed += 1
        if self._bar is not None:
            self._bar.set_postfix(self._postfix(), refresh=False)
            self._bar.update(1)

    def computed_elsewhere(self) -> None:
        """Count one trial another run on the store computed and stored (this run will not)."""
        self.elsewhere += 1
        if self._bar is not None:
            self._bar.set_postfix(self._postfix(), refresh=False)
            self._bar.update(1)

    def waiting_for(self, count: int) -> None:
        """Show that this run waits for ``count`` trials another run is computing (0: none)."""
        if count != self._waiting:
            self._waiting = count
            if self._bar is not None:
                self._bar.set_postfix(self._postfix())

    def close(self) -> None:
        """Draw the final state and release the bar (idempotent)."""
        if self._bar is not None:
            self._bar.set_postfix(self._postfix(), refresh=False)
            self._bar.close()
            self._bar = None

    def __enter__(self) -> CampaignProgress:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
