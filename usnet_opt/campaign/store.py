"""Resumable SQLite store of campaign results, with Parquet export.

One SQLite file holds one row per trial key (a unique primary key, so a trial can never be
stored twice), written in its own transaction as soon as the trial finishes. The database runs
in WAL journal mode, so readers (a report, a test polling progress) never block the writing
campaign, and a campaign killed at any moment leaves a consistent file that loses at most the
trials that were still running.

Tables (schema version 3):

* ``trials``: one row per trial key: the trial (experiment, canonical JSON parameters, seed,
  version), its status (``"ok"`` with the metrics as JSON text, or ``"failed"`` with the error
  text and traceback), and its provenance: package version, git commit, preset name, trial
  function, wall time, host name, start and finish timestamps (UTC, ISO 8601), and the number
  of attempts. Nothing of how a trial was requested is in its key or its row.
* ``runs``: one row per campaign run: its *tag* (the report's profile, or none), when it started
  and finished, how many trials it planned per experiment, and how many it ran, skipped, saw
  fail, and found computed by another run at the same time; and who runs it (host name, pid
  namespace, pid) with the expiry of its leases, which its heartbeat renews.
* ``leases``: one row per trial a run is computing (:meth:`ResultStore.claim`), so that a
  concurrent run on the same store does not compute it too. A lease is released in the
  transaction that stores the trial, and dies with its run (:mod:`usnet_opt.campaign.leases`).
* ``plans``: the trial keys a tagged run planned, per experiment. The *current plan* of a tag and
  an experiment is that of the latest run with the tag that planned the experiment; a run whose
  plan equals the current one adds no rows. So one trial planned by two profiles is stored once
  and belongs to both, and a report reads the planned counts and its trials from the store alone.

A store of schema version 2 (no leases) is migrated to version 3 when opened: the ``leases``
table and the new ``runs`` columns are added, in one transaction, and nothing else changes; a
usnet-opt that reads version 2 only then refuses the store. A store of schema version 1 (where
the profile was a parameter of every trial, hence of its key) is refused with a message saying
so: none of its trials could be reused.

Metrics are stored as JSON text (never pickles). Non-finite floats in metrics (an infinite
gap, a NaN objective) are kept with Python's ``NaN`` / ``Infinity`` JSON extension, which
:mod:`json` and :mod:`pandas` read back.
"""

from __future__ import annotations

import json
import os
import sqlite3
from collections.abc import Iterable, Iterator, Mapping
from contextlib import AbstractContextManager, contextmanager
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING, Any

from usnet_opt.campaign.leases import Claims, RunOwner
from usnet_opt.errors import DataFileError, InvalidParameterError, parameter_message

if TYPE_CHECKING:  # pragma: no cover - typing only
    import pandas as pd

    from usnet_opt.campaign.trial import Trial

__all__ = ["ResultStore", "SCHEMA_VERSION", "STATUSES", "open_store"]

#: Version of the table layout below. A version 2 store is migrated (it lacks the leases only);
#: any other version is refused, never guessed at.
SCHEMA_VERSION = 3

#: The statuses a stored trial can have.
STATUSES = ("ok", "failed")

# Columns schema version 3 added to ``runs``: trials computed by another run, the run's owner, and
# when its leases die unless its heartbeat renews them (seconds since the epoch).
_RUN_LEASE_COLUMNS = (
    ("n_elsewhere", "INTEGER"),
    ("hostname", "TEXT"),
    ("pid", "INTEGER"),
    ("pid_namespace", "TEXT"),
    ("lease_expires_at", "REAL"),
)

_LEASES = """
CREATE TABLE IF NOT EXISTS leases (
    key TEXT PRIMARY KEY NOT NULL,
    run_id INTEGER NOT NULL REFERENCES runs (id),
    claimed_at REAL NOT NULL
);
CREATE INDEX IF NOT EXISTS leases_run ON leases (run_id);
"""

_SCHEMA = """
CREATE TABLE IF NOT EXISTS schema_version (
    version INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS trials (
    key TEXT PRIMARY KEY NOT NULL,
    experiment TEXT NOT NULL,
    parameters TEXT NOT NULL,
    seed INTEGER NOT NULL,
    version TEXT,
    status TEXT NOT NULL CHECK (status IN ('ok', 'failed')),
    metrics TEXT,
    error TEXT,
    traceback TEXT,
    function TEXT,
    package_version TEXT,
    git_commit TEXT,
    preset TEXT,
    wall_time_s REAL,
    hostname TEXT,
    started_at TEXT,
    finished_at TEXT,
    attempts INTEGER NOT NULL DEFAULT 1
);
CREATE INDEX IF NOT EXISTS trials_experiment_status ON trials (experiment, status);
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    tag TEXT,
    started_at TEXT NOT NULL,
    finished_at TEXT,
    planned TEXT NOT NULL,
    n_ok INTEGER,
    n_failed INTEGER,
    n_skipped INTEGER,
    executor TEXT""" + "".join(f",\n    {name} {kind}" for name, kind in _RUN_LEASE_COLUMNS) + """
);
CREATE TABLE IF NOT EXISTS plans (
    run_id INTEGER NOT NULL REFERENCES runs (id),
    experiment TEXT NOT NULL,
    key TEXT NOT NULL,
    PRIMARY KEY (run_id, key)
);
CREATE INDEX IF NOT EXISTS plans_experiment ON plans (experiment, run_id);
""" + _LEASES

_RUN_COLUMNS = ("id", "tag", "started_at", "finished_at", "planned", "n_ok", "n_failed", "n_skipped", "executor",
                *(name for name, _ in _RUN_LEASE_COLUMNS))

_COLUMNS = (
    "key",
    "experiment",
    "parameters",
    "seed",
    "version",
    "status",
    "metrics",
    "error",
    "traceback",
    "function",
    "package_version",
    "git_commit",
    "preset",
    "wall_time_s",
    "hostname",
    "started_at",
    "finished_at",
    "attempts",
)

# A finished trial replaces a failed one (a retry) but never an ok one: results are immutable.
_UPSERT = f"""
INSERT INTO trials ({", ".join(_COLUMNS[:-1])}, attempts)
VALUES ({", ".join("?" for _ in _COLUMNS[:-1])}, 1)
ON CONFLICT (key) DO UPDATE SET
    {", ".join(f"{c} = excluded.{c}" for c in _COLUMNS[1:-1])},
    attempts = trials.attempts + 1
WHERE trials.status != 'ok'
"""


def _check_status(status: str | None, owner: str) -> None:
    if status is not None and status not in STATUSES:
        raise InvalidParameterError(
            parameter_message("status", owner, "'ok', 'failed' or None", status)
        )


class ResultStore:
    """A campaign result store backed by one SQLite file.

    Parameters
    ----------
    path : str or os.PathLike
        The SQLite file; created (with its parent folder) when missing.

    Raises
    ------
    DataFileError
        If the file is not an SQLite database, is not a campaign store, or was written with a
        schema version this package does not know.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> with ResultStore(pathlib.Path(tempfile.mkdtemp()) / "results.sqlite") as store:
    ...     store.summary()["total"]
    0
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self._connection: sqlite3.Connection | None = None
        self._open()

    # -- opening and schema -------------------------------------------------------------------
    def _open(self) -> None:
        if self.path.is_dir():
            raise DataFileError(f"The result store path {str(self.path)!r} is a folder, not a file.")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            # isolation_level=None: transactions are explicit (BEGIN IMMEDIATE ... COMMIT).
            connection = sqlite3.connect(self.path, timeout=60.0, isolation_level=None)
        except sqlite3.Error as exc:
            raise DataFileError(f"Cannot open the result store {str(self.path)!r}: {exc}.") from exc
        try:
            self._initialise(connection)
        except BaseException:
            connection.close()
            raise
        self._connection = connection

    def _initialise(self, connection: sqlite3.Connection) -> None:
        where = str(self.path)
        try:
            tables = {
                row[0] for row in connection.execute("SELECT name FROM sqlite_master WHERE type = 'table'")
            }
        except sqlite3.DatabaseError as exc:
            raise DataFileError(f"The file {where!r} is not a usnet-opt result store (SQLite says: {exc}).") from exc
        if tables and "schema_version" not in tables:
            raise DataFileError(
                f"The file {where!r} is an SQLite database but not a usnet-opt result store "
                f"(it has no schema_version table; tables: {sorted(tables)})."
            )
        if "schema_version" in tables:
            versions = [row[0] for row in connection.execute("SELECT version FROM schema_version")]
            if versions == [1]:
                raise DataFileError(
                    f"The result store {where!r} was written by an older usnet-opt (schema version 1, where the "
                    f"profile was part of every trial's key, so none of its trials can be reused); this usnet-opt "
                    f"reads schema version {SCHEMA_VERSION}. Start a new store (another --store path, or delete "
                    f"this file), or use the usnet-opt version that wrote it."
                )
            if versions not in ([2], [SCHEMA_VERSION]):
                found = versions[0] if len(versions) == 1 else versions
                raise DataFileError(
                    f"The result store {where!r} has schema version {found!r}, but this usnet-opt "
                    f"reads schema version {SCHEMA_VERSION} only (and migrates version 2 to it). Use the "
                    f"usnet-opt version that wrote it, or start a new store."
                )
        # WAL: readers never block the writer; a killed writer leaves a consistent database.
        mode = connection.execute("PRAGMA journal_mode = WAL").fetchone()[0]
        if str(mode).lower() != "wal":  # e.g. some network file systems
            raise DataFileError(f"The result store {where!r} cannot use WAL journal mode (got {mode!r}).")
        connection.execute("PRAGMA foreign_keys = ON")
        if tables:
            if versions == [2]:
                _migrate_from_2(connection)
        else:
            with _transaction(connection):
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        connection.execute(statement)
                # Another process may have created the store between our check and BEGIN.
                if connection.execute("SELECT COUNT(*) FROM schema_version").fetchone()[0] == 0:
                    connection.execute("INSERT INTO schema_version (version) VALUES (?)", (SCHEMA_VERSION,))

    @property
    def connection(self) -> sqlite3.Connection:
        """The open SQLite connection (raises if the store was closed)."""
        if self._connection is None:
            raise DataFileError(f"The result store {str(self.path)!r} is closed.")
        return self._connection

    def close(self) -> None:
        """Close the connection (idempotent)."""
        if self._connection is not None:
            self._connection.close()
            self._connection = None

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"ResultStore({str(self.path)!r})"

    def _transaction(self) -> AbstractContextManager[sqlite3.Connection]:
        return _transaction(self.connection)

    # -- writing ------------------------------------------------------------------------------
    def write(
        self, trial: Trial, outcome: Mapping[str, Any], *, function: str | None = None, run_id: int | None = None
    ) -> bool:
        """Store the outcome of one finished trial in its own transaction.

        Parameters
        ----------
        trial : Trial
            The trial that ran.
        outcome : Mapping[str, object]
            What :func:`usnet_opt.campaign.executors.execute_trial` returns: ``status``
            (``"ok"`` or ``"failed"``), ``metrics_json`` (ok) or ``error`` / ``traceback``
            (failed), and provenance fields (``wall_time_s``, ``hostname``, ``started_at``,
            ``finished_at``, ``package_version``, ``git_commit``).
        function : str, optional
            The ``"module:function"`` that evaluated the trial.
        run_id : int, optional
            The run that computed it: its lease on the trial (:meth:`claim`) is released in the
            same transaction.

        Returns
        -------
        bool
            True if the row was written; False if the trial was already stored as ok (an ok
            result is never overwritten).
        """
        status = outcome.get("status")
        _check_status(status, "ResultStore.write")
        if status is None:
            raise InvalidParameterError(parameter_message("status", "ResultStore.write", "'ok' or 'failed'", None))
        metrics = outcome.get("metrics_json") if status == "ok" else None
        if status == "ok" and not isinstance(metrics, str):
            raise InvalidParameterError(
                parameter_message("metrics_json", "ResultStore.write", "JSON text for an ok trial", metrics)
            )
        values = (
            trial.key,
            trial.experiment,
            json.dumps(trial.parameters, sort_keys=True, separators=(",", ":"), allow_nan=False),
            trial.seed,
            trial.version,
            status,
            metrics,
            outcome.get("error") if status == "failed" else None,
            outcome.get("traceback") if status == "failed" else None,
            function,
            outcome.get("package_version"),
            outcome.get("git_commit"),
            trial.preset,
            outcome.get("wall_time_s"),
            outcome.get("hostname"),
            outcome.get("started_at"),
            outcome.get("finished_at"),
        )
        with self._transaction() as connection:
            cursor = connection.execute(_UPSERT, values)
            written = cursor.rowcount > 0
            if run_id is not None:
                connection.execute("DELETE FROM leases WHERE key = ? AND run_id = ?", (trial.key, int(run_id)))
        return written

    def delete(self, keys: Iterable[str]) -> int:
        """Delete stored trials, e.g. to force them to run again.

        Parameters
        ----------
        keys : iterable of str
            Trial keys; unknown keys are ignored.

        Returns
        -------
        int
            Number of rows deleted.
        """
        keys = list(keys)
        with self._transaction() as connection:
            return sum(connection.execute("DELETE FROM trials WHERE key = ?", (key,)).rowcount for key in keys)

    # -- runs and their plans ------------------------------------------------------------------
    def begin_run(
        self,
        trials: Iterable[Trial],
        *,
        tag: str | None = None,
        executor: str | None = None,
        owner: RunOwner | None = None,
    ) -> int:
        """Record the start of a campaign run and, for a tagged run, its plan.

        Parameters
        ----------
        trials : iterable of Trial
            The distinct trials the run plans (its plan per experiment).
        tag : str, optional
            What the run is for, e.g. the report's profile. The run's trials become the tag's
            current plan of each experiment they belong to; other experiments keep theirs.
        executor : str, optional
            Description of the executor, kept with the run.
        owner : RunOwner, optional
            The process running it, whose exit ends the run's leases (default: the caller).

        Returns
        -------
        int
            The run's id (for :meth:`claim` and :meth:`finish_run`).

        Raises
        ------
        InvalidParameterError
            If ``tag`` is not a non-empty string or None.
        """
        if tag is not None and (not isinstance(tag, str) or not tag):
            raise InvalidParameterError(parameter_message("tag", "ResultStore.begin_run", "a non-empty string or None", tag))
        owner = RunOwner.current() if owner is None else owner
        planned: dict[str, dict[str, None]] = {}  # experiment -> ordered set of keys
        for trial in trials:
            planned.setdefault(trial.experiment, {})[trial.key] = None
        counts = {experiment: len(keys) for experiment, keys in planned.items()}
        with self._transaction() as connection:
            cursor = connection.execute(
                "INSERT INTO runs (tag, started_at, planned, executor, hostname, pid, pid_namespace)"
                " VALUES (?, ?, ?, ?, ?, ?, ?)",
                (tag, _now(), json.dumps(counts, sort_keys=True), executor, owner.hostname, owner.pid,
                 owner.pid_namespace),
            )
            run_id = int(cursor.lastrowid)
            if tag is not None:
                current = self._plans(tag, current=True)
                for experiment, keys in planned.items():
                    # An unchanged plan adds no rows: re-running a report does not grow the store.
                    if set(keys) != set(current.get(experiment, ())):
                        connection.executemany(
                            "INSERT INTO plans (run_id, experiment, key) VALUES (?, ?, ?)",
                            [(run_id, experiment, key) for key in keys],
                        )
        return run_id

    def finish_run(self, run_id: int, *, n_ok: int, n_failed: int, n_skipped: int, n_elsewhere: int = 0) -> None:
        """Record the end of a run begun with :meth:`begin_run` (an interrupted run has none),
        and release the leases it still holds.

        Parameters
        ----------
        run_id : int
        n_ok, n_failed : int
            Trials the run evaluated that succeeded / failed.
        n_skipped : int
            Trials it did not run because the store held them when it started.
        n_elsewhere : int, optional
            Trials it did not run because another run held them, and stored them meanwhile.
        """
        with self._transaction() as connection:
            connection.execute(
                "UPDATE runs SET finished_at = ?, n_ok = ?, n_failed = ?, n_skipped = ?, n_elsewhere = ?,"
                " lease_expires_at = NULL WHERE id = ?",
                (_now(), int(n_ok), int(n_failed), int(n_skipped), int(n_elsewhere), int(run_id)),
            )
            connection.execute("DELETE FROM leases WHERE run_id = ?", (int(run_id),))

    # -- leases ---------------------------------------------------------------------------------
    def claim(
        self,
        run_id: int,
        keys: Iterable[str],
        *,
        expected_attempts: Mapping[str, int],
        now: float,
        duration_s: float,
        limit: int | None = None,
    ) -> Claims:
        """Lease trials to a run, in one transaction, unless stored or leased by a live run.

        The keys are examined in order until ``limit`` of them are claimed. A key is *done* if
        the store holds it as ok, or with other attempts than ``expected_attempts`` says (it
        was stored, or a failure retried, since the run planned it); *held* if another run
        leases it and that run is live; otherwise it is leased to ``run_id`` (taking over the
        lease of a dead run). A run is live until it finishes, its lease expiry
        (``now + duration_s`` at its last claim or :meth:`renew_leases`) passes, or its owner
        is known to be gone (:meth:`usnet_opt.campaign.leases.RunOwner.is_gone`). Claiming
        renews the claiming run's leases.

        Parameters
        ----------
        run_id : int
            The claiming run (:meth:`begin_run`).
        keys : iterable of str
            Trial keys, in the order to examine them.
        expected_attempts : Mapping[str, int]
            Attempts of each key stored when the run planned it; absent keys: 0 (not stored).
        now : float
            The time, in seconds since the epoch (every run on the store uses the same clock).
        duration_s : float
            How long the run's leases last without a renewal.
        limit : int, optional
            Claim at most this many keys (None: every claimable key).

        Returns
        -------
        Claims
            The examined keys, claimed, held or done (unexamined keys are in none).
        """
        claimed: list[str] = []
        held: list[str] = []
        done: list[str] = []
        live: dict[int, bool] = {}
        run_id = int(run_id)
        with self._transaction() as connection:
            connection.execute("UPDATE runs SET lease_expires_at = ? WHERE id = ? AND finished_at IS NULL",
                               (now + duration_s, run_id))
            for key in keys:
                if limit is not None and len(claimed) >= limit:
                    break
                stored = connection.execute("SELECT status, attempts FROM trials WHERE key = ?", (key,)).fetchone()
                if stored is not None and (stored[0] == "ok" or stored[1] != expected_attempts.get(key, 0)):
                    done.append(key)
                    continue
                lease = connection.execute("SELECT run_id FROM leases WHERE key = ?", (key,)).fetchone()
                if lease is not None and lease[0] != run_id:
                    if lease[0] not in live:
                        live[lease[0]] = self._run_is_live(lease[0], now)
                    if live[lease[0]]:
                        held.append(key)
                        continue
                connection.execute(
                    "INSERT INTO leases (key, run_id, claimed_at) VALUES (?, ?, ?) ON CONFLICT (key) DO UPDATE SET"
                    " run_id = excluded.run_id, claimed_at = excluded.claimed_at",
                    (key, run_id, now),
                )
                claimed.append(key)
        return Claims(tuple(claimed), tuple(held), tuple(done))

    def _run_is_live(self, run_id: int, now: float) -> bool:
        row = self.connection.execute(
            "SELECT finished_at, lease_expires_at, hostname, pid, pid_namespace FROM runs WHERE id = ?", (run_id,)
        ).fetchone()
        if row is None or row[0] is not None or row[1] is None or row[1] <= now:
            return False
        hostname, pid, namespace = row[2], row[3], row[4]
        return hostname is None or pid is None or not RunOwner(hostname, int(pid), namespace).is_gone()

    def renew_leases(self, run_id: int, *, now: float, duration_s: float) -> None:
        """The heartbeat of an unfinished run: its leases now last until ``now + duration_s``.

        Parameters
        ----------
        run_id : int
        now : float
            Seconds since the epoch.
        duration_s : float
        """
        with self._transaction() as connection:
            connection.execute("UPDATE runs SET lease_expires_at = ? WHERE id = ? AND finished_at IS NULL",
                               (now + duration_s, int(run_id)))

    def release_leases(self, run_id: int) -> int:
        """Release every lease of a run (it stopped): another run may claim those trials at once.

        Parameters
        ----------
        run_id : int

        Returns
        -------
        int
            How many leases were released.
        """
        with self._transaction() as connection:
            return connection.execute("DELETE FROM leases WHERE run_id = ?", (int(run_id),)).rowcount

    def leases(self) -> list[dict[str, Any]]:
        """The current leases, oldest claim first: ``key``, ``run_id``, ``claimed_at`` and the
        run's ``hostname``, ``pid`` and ``lease_expires_at`` (seconds since the epoch)."""
        names = ("key", "run_id", "claimed_at", "hostname", "pid", "lease_expires_at")
        rows = self.connection.execute(
            "SELECT l.key, l.run_id, l.claimed_at, r.hostname, r.pid, r.lease_expires_at FROM leases l"
            " JOIN runs r ON r.id = l.run_id ORDER BY l.claimed_at, l.rowid"
        )
        return [dict(zip(names, row)) for row in rows]

    def runs(self, tag: str | None = None) -> list[dict[str, Any]]:
        """The recorded runs (of one tag, or all), oldest first, ``planned`` decoded from JSON."""
        query = f"SELECT {', '.join(_RUN_COLUMNS)} FROM runs"
        rows = self.connection.execute(query + (" WHERE tag = ?" if tag is not None else "") + " ORDER BY id",
                                       () if tag is None else (tag,))
        out = []
        for row in rows:
            run = dict(zip(_RUN_COLUMNS, row))
            run["planned"] = json.loads(run["planned"])
            out.append(run)
        return out

    def tags(self) -> list[str]:
        """The tags of the recorded runs, sorted."""
        return [row[0] for row in self.connection.execute("SELECT DISTINCT tag FROM runs WHERE tag IS NOT NULL ORDER BY tag")]

    def plan(self, tag: str, *, current: bool = True) -> dict[str, list[str]]:
        """The trial keys planned under ``tag``, per experiment.

        Parameters
        ----------
        tag : str
        current : bool, optional
            True (default): the current plan of each experiment (its latest tagged run's);
            False: every key any run with the tag ever planned.

        Returns
        -------
        dict
            ``{experiment: [key, ...]}``; empty for a tag no run had.
        """
        return self._plans(tag, current=current)

    def _plans(self, tag: str | None, *, current: bool) -> dict[str, list[str]]:
        if current:
            query = (
                "SELECT p.experiment, p.key FROM plans p JOIN ("
                "  SELECT p2.experiment AS experiment, MAX(p2.run_id) AS run_id FROM plans p2"
                "  JOIN runs r ON r.id = p2.run_id WHERE r.tag = ? GROUP BY p2.experiment"
                ") latest ON latest.experiment = p.experiment AND latest.run_id = p.run_id ORDER BY p.rowid"
            )
        else:
            query = "SELECT p.experiment, p.key FROM plans p JOIN runs r ON r.id = p.run_id WHERE r.tag = ? ORDER BY p.rowid"
        out: dict[str, dict[str, None]] = {}
        for experiment, key in self.connection.execute(query, (tag,)):
            out.setdefault(experiment, {})[key] = None
        return {experiment: list(keys) for experiment, keys in out.items()}

    def _tags_by_key(self) -> dict[str, list[str]]:
        """Key -> the tags whose current plan holds it."""
        out: dict[str, list[str]] = {}
        for tag in self.tags():
            for keys in self._plans(tag, current=True).values():
                for key in keys:
                    out.setdefault(key, []).append(tag)
        return out

    # -- reading ------------------------------------------------------------------------------
    def statuses(self, keys: Iterable[str] | None = None) -> dict[str, str]:
        """Return ``{key: status}`` of stored trials.

        Parameters
        ----------
        keys : iterable of str, optional
            Only these keys (those not stored are absent from the answer); all trials if None.
        """
        return {key: status for key, (status, _) in self.stored_states(keys).items()}

    def stored_states(self, keys: Iterable[str] | None = None) -> dict[str, tuple[str, int]]:
        """Return ``{key: (status, attempts)}`` of stored trials, read at one instant.

        Parameters
        ----------
        keys : iterable of str, optional
            Only these keys (those not stored are absent from the answer); all trials if None.
        """
        found = {key: (status, int(attempts))
                 for key, status, attempts in self.connection.execute("SELECT key, status, attempts FROM trials")}
        if keys is None:
            return found
        return {key: found[key] for key in keys if key in found}

    def __contains__(self, key: object) -> bool:
        return (
            isinstance(key, str)
            and self.connection.execute("SELECT 1 FROM trials WHERE key = ?", (key,)).fetchone() is not None
        )

    def __len__(self) -> int:
        return int(self.connection.execute("SELECT COUNT(*) FROM trials").fetchone()[0])

    def records(
        self, experiment: str | None = None, status: str | None = "ok", *, tag: str | None = None
    ) -> list[dict[str, Any]]:
        """Return stored trials as dicts, ordered by experiment, then key.

        Parameters
        ----------
        experiment : str, optional
            Only this experiment (all experiments if None).
        status : {"ok", "failed", None}, optional
            Only trials with this status (default ``"ok"``); None for all.
        tag : str, optional
            Only trials of the tag's current plan (:meth:`plan`); all trials if None.

        Returns
        -------
        list of dict
            One dict per trial with the columns of the store; ``parameters`` and ``metrics`` are
            decoded from JSON (``metrics`` is None for a failed trial), and ``tags`` lists the
            tags whose current plan holds the trial.
        """
        _check_status(status, "ResultStore.records")
        clauses, arguments = [], []
        if experiment is not None:
            clauses.append("experiment = ?")
            arguments.append(experiment)
        if status is not None:
            clauses.append("status = ?")
            arguments.append(status)
        where = f"WHERE {' AND '.join(clauses)}" if clauses else ""
        query = f"SELECT {', '.join(_COLUMNS)} FROM trials {where} ORDER BY experiment, key"
        tags = self._tags_by_key()
        return [
            _decoded(row, tags)
            for row in self.connection.execute(query, arguments)
            if tag is None or tag in tags.get(row[0], ())
        ]

    def get(self, key: str) -> dict[str, Any] | None:
        """Return one stored record, as :meth:`records` does, or None.

        Parameters
        ----------
        key : str
            The trial key (any status).
        """
        query = f"SELECT {', '.join(_COLUMNS)} FROM trials WHERE key = ?"
        row = self.connection.execute(query, (key,)).fetchone()
        return None if row is None else _decoded(row, self._tags_by_key())

    def summary(self) -> dict[str, Any]:
        """Count stored trials: ``{"total", "ok", "failed", "by_experiment": {name: {...}}}``."""
        counts: dict[str, dict[str, int]] = {}
        rows = self.connection.execute(
            "SELECT experiment, status, COUNT(*) FROM trials GROUP BY experiment, status ORDER BY experiment"
        )
        for experiment, status, count in rows:
            entry = counts.setdefault(experiment, {"total": 0, "ok": 0, "failed": 0})
            entry[status] += count
            entry["total"] += count
        return {
            "total": sum(entry["total"] for entry in counts.values()),
            "ok": sum(entry["ok"] for entry in counts.values()),
            "failed": sum(entry["failed"] for entry in counts.values()),
            "by_experiment": counts,
        }

    def to_pandas(self, experiment: str | None = None, status: str | None = None) -> pd.DataFrame:
        """Return the stored trials as a DataFrame, parameters and metrics flattened.

        Every top-level parameter becomes a column ``param.<name>`` and every top-level metric
        a column ``metric.<name>``: the value itself where it is a scalar (number, bool, string,
        None), its JSON text otherwise (lists, dicts), so the frame can be written to Parquet.
        A column whose scalars mix strings with numbers is stored as JSON text throughout.
        The full ``parameters`` and ``metrics``, and the trial's ``tags``, are also kept as JSON
        text columns.

        Parameters
        ----------
        experiment : str, optional
            Only this experiment.
        status : {"ok", "failed", None}, optional
            Only trials with this status (default: all).
        """
        import pandas as pd

        records = self.records(experiment=experiment, status=status)
        base = [name for name in _COLUMNS if name not in ("parameters", "metrics")] + ["tags", "parameters", "metrics"]
        flat_names: dict[str, None] = {}  # ordered set of flattened column names
        for record in records:
            for prefix, values in (("param.", record["parameters"]), ("metric.", record["metrics"] or {})):
                for name in values:
                    flat_names[prefix + name] = None
        columns: dict[str, list[Any]] = {name: [] for name in base}
        columns.update({name: [] for name in flat_names})
        for record in records:
            for name in base:
                value = record[name]
                if name in ("tags", "parameters", "metrics") and value is not None:
                    value = json.dumps(value, sort_keys=True)
                columns[name].append(value)
            for name in flat_names:
                prefix, _, inner = name.partition(".")
                source = record["parameters"] if prefix == "param" else (record["metrics"] or {})
                columns[name].append(source.get(inner))  # absent -> None (missing)
        for name in flat_names:
            values = _flatten_column(columns[name])
            present = [value for value in values if value is not None]
            if present and len(present) < len(values) and all(
                isinstance(value, int) and not isinstance(value, bool) for value in present
            ):
                # Integers with gaps (a metric failed trials lack) stay integers, not floats.
                columns[name] = pd.array(values, dtype="Int64")
            else:
                columns[name] = values
        return pd.DataFrame(columns)

    def export_parquet(
        self, path: str | os.PathLike[str], *, experiment: str | None = None, status: str | None = None
    ) -> Path:
        """Write :meth:`to_pandas` to a Parquet file (pyarrow engine).

        Parameters
        ----------
        path : str or os.PathLike
            The Parquet file to write (its folder is created).
        experiment : str, optional
            Only this experiment.
        status : {"ok", "failed", None}, optional
            Only trials with this status (default: all).

        Returns
        -------
        pathlib.Path
            The written file.
        """
        path = Path(path)
        frame = self.to_pandas(experiment=experiment, status=status)
        path.parent.mkdir(parents=True, exist_ok=True)
        frame.to_parquet(path, engine="pyarrow", index=False)
        return path


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


@contextmanager
def _transaction(connection: sqlite3.Connection) -> Iterator[sqlite3.Connection]:
    """One write transaction (``BEGIN IMMEDIATE``: it holds the write lock from its start, so what
    it reads cannot change before it commits), rolled back on any error, Ctrl-C included."""
    connection.execute("BEGIN IMMEDIATE")
    try:
        yield connection
        connection.execute("COMMIT")
    except BaseException:
        if connection.in_transaction:
            connection.execute("ROLLBACK")
        raise


def _migrate_from_2(connection: sqlite3.Connection) -> None:
    """Add schema version 3's leases to a version 2 store, in one transaction (nothing else changes)."""
    with _transaction(connection):
        # Another process may have migrated it between our check and BEGIN.
        if [row[0] for row in connection.execute("SELECT version FROM schema_version")] == [2]:
            for name, kind in _RUN_LEASE_COLUMNS:
                connection.execute(f"ALTER TABLE runs ADD COLUMN {name} {kind}")
            for statement in _LEASES.split(";"):
                if statement.strip():
                    connection.execute(statement)
            connection.execute("UPDATE schema_version SET version = ?", (SCHEMA_VERSION,))


def _decoded(row: tuple[Any, ...], tags: Mapping[str, list[str]]) -> dict[str, Any]:
    """One ``trials`` row as a record dict: JSON columns decoded, the trial's tags added."""
    record = dict(zip(_COLUMNS, row))
    record["parameters"] = json.loads(record["parameters"])
    record["metrics"] = json.loads(record["metrics"]) if record["metrics"] is not None else None
    record["tags"] = sorted(tags.get(record["key"], ()))
    return record


def _flatten_column(values: list[Any]) -> list[Any]:
    """Scalars stay; containers, or scalars of kinds Parquet cannot share, become JSON text."""
    kinds = set()
    for value in values:
        if value is None:
            continue
        if isinstance(value, (dict, list)):
            kinds.add("container")
        elif isinstance(value, str):
            kinds.add("str")
        elif isinstance(value, bool):
            kinds.add("bool")
        else:
            kinds.add("number")
    if len(kinds) <= 1 and "container" not in kinds:
        return values
    return [None if value is None else json.dumps(value, sort_keys=True) for value in values]


def open_store(store: ResultStore | str | os.PathLike[str]) -> tuple[ResultStore, bool]:
    """Return ``(store, owned)``: the store itself, or a new one opened from a path (owned=True)."""
    if isinstance(store, ResultStore):
        return store, False
    if isinstance(store, (str, os.PathLike)):
        return ResultStore(store), True
    raise InvalidParameterError(
        parameter_message("store", "run_campaign", "a ResultStore or a path", type(store).__name__)
    )
