"""The monitoring mechanism of Sec. IV-A: an individual database (IDB) per UAV.

UAV i holds ``known_positions[i, j]`` (its individual position of UAV j, eq. id_1) and
``iisr[i, j]`` (whether j is in its individual index set of RUAVs, the IISR). At every step:

* eq. id_1 -- every remaining UAV broadcasts its position to its RUAV cluster (multi-hop, no
  delay); receivers store it, everyone else keeps the stale entry;
* eq. id_3 -- the remaining neighbours of a UAV destroyed at this step drop it from their IISR;
* eq. id_4 -- the IISRs of each cluster are intersected and shared.

Everything is vectorised per cluster (numpy fancy indexing and ``np.logical_and.reduce``), never
per pair of UAVs: an update of a 200-UAV swarm costs about a millisecond.

Two models of who hears what are offered:

* ``ghost_relays=False`` (the paper's text, the default): broadcasts travel over the link graph of
  the remaining UAVs only, and a destruction is noticed by the remaining UAVs linked to the
  destroyed one;
* ``ghost_relays=True`` (the published comparison code): destroyed UAVs, frozen where they died,
  still relay broadcasts, and a destruction is noticed by every UAV reachable from the destroyed
  one over the graph of *all* UAVs. Information is then nearly global right after a destruction.
  IISRs are still intersected within clusters of remaining UAVs, as in the paper.

Who heard whom. eq. id_1 makes a broadcast reach exactly the sender's cluster at step t (no
delay), so each UAV also knows which members of its IISR it did *not* hear from at this step:
those are in another cluster (or destroyed without its knowledge). :attr:`MonitoringState.heard_group`
records the broadcast group of every UAV at the last update, :meth:`MonitoringState.heard_from`
lists whom a UAV heard, and :meth:`MonitoringState.hears_whole_iisr` says whether it heard every
member of its IISR -- the only case in which it can know that the RUAV graph is a CCN (used by
CR-MGCM's ``connectivity_test="broadcasts"``, see ``usnet_opt.methods.crmgcm``). Without ghost
relays the UAVs heard are exactly the UAV's cluster; with ghost relays they can span several
clusters (dead relays between them), so hearing everybody no longer implies a CCN.

The remarks of Sec. IV-C are checked by :func:`remaining_in_every_iisr` (I_t is a subset of every
IISR) and :func:`matches_global_information` (at a connected step every database equals the
global information D_G,t). The second remark needs one assumption the paper leaves implicit:
a destroyed UAV none of whose neighbours survived its destruction is never noticed by eq. id_3
(nobody is left to notice), so it stays in every IISR for good; the position part of the remark
still holds. :func:`matches_global_information` reports the two parts separately.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from usnet_opt._validation import as_positions
from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.graph import cluster_labels
from usnet_opt.links import DEFAULT_LINK_MODEL, LinkModel

__all__ = [
    "MonitoringState",
    "remaining_in_every_iisr",
    "matches_global_information",
    "check_remarks",
]


class MonitoringState:
    """Individual databases of N UAVs, updated by eqs. id_1, id_3 and id_4 (Sec. IV-A).

    Parameters
    ----------
    initial_positions : array (N, 3)
        The layout at t = 0 before any destruction; every database starts as the global
        information D_G,0 (all positions known exactly, every UAV in every IISR).
    link_model : LinkModel
        Decides who hears whom (120 m threshold by default).
    ghost_relays : bool
        False (default): the paper's model. True: the published comparison's model, in which
        destroyed UAVs still relay broadcasts and destructions are searched over the graph of
        all UAVs (see the module docstring).

    Attributes
    ----------
    known_positions : ndarray (N, N, 3)
        ``known_positions[i, j]`` is UAV i's individual position of UAV j.
    iisr : ndarray (N, N) of bool
        ``iisr[i, j]`` is True when UAV i believes UAV j remains.
    heard_group : ndarray (N,) of int
        The broadcast group of each UAV at the last update (eq. id_1): UAV i heard UAV j's
        broadcast iff both are remaining and ``heard_group[i] == heard_group[j]``; -1 for
        destroyed UAVs. All zeros before the first update (the CCN at t = 0).
    updates : int
        Number of calls of :meth:`update`.

    Examples
    --------
    >>> X = np.array([[0.0, 0, 0], [100, 0, 0], [200, 0, 0]])
    >>> state = MonitoringState(X)
    >>> state.update(X, np.array([True, False, True]), np.array([1]))
    >>> state.iisr.astype(int).tolist()  # both neighbours of UAV 1 noticed its destruction
    [[1, 0, 1], [1, 1, 1], [1, 0, 1]]
    """

    def __init__(
        self,
        initial_positions: np.ndarray,
        *,
        link_model: LinkModel = DEFAULT_LINK_MODEL,
        ghost_relays: bool = False,
    ) -> None:
        positions = as_positions(initial_positions, "MonitoringState", name="initial_positions")
        if not isinstance(ghost_relays, (bool, np.bool_)):
            raise InvalidParameterError(parameter_message("ghost_relays", "MonitoringState", "a bool", ghost_relays))
        n = positions.shape[0]
        self.link_model = link_model
        self.ghost_relays = bool(ghost_relays)
        self.n = n
        # D_i,0 = D_G,0 for every UAV (the USNET is a CCN at t = 0).
        self.known_positions = np.broadcast_to(positions, (n, n, 3)).copy()
        self.iisr = np.ones((n, n), dtype=bool)
        self.heard_group = np.zeros(n, dtype=int)
        self.updates = 0

    # ------------------------------------------------------------------ update
    def update(self, positions: np.ndarray, alive: np.ndarray, destroyed_now: np.ndarray) -> None:
        """One step of the monitoring mechanism: eqs. id_3, id_1 and id_4, in that order.

        Parameters
        ----------
        positions : array (N, 3)
            True positions of all UAVs (destroyed ones frozen where they died).
        alive : array (N,) of bool
            Membership of I_t after this step's destructions.
        destroyed_now : array of int
            UAVs destroyed at this step (their remaining neighbours notice, eq. id_3).
        """
        positions = as_positions(positions, "MonitoringState.update")
        alive = np.asarray(alive, dtype=bool)
        destroyed_now = np.asarray(destroyed_now, dtype=int).ravel()
        if positions.shape[0] != self.n or alive.shape != (self.n,):
            raise InvalidParameterError(
                f"MonitoringState.update needs positions of shape ({self.n}, 3) and alive of shape ({self.n},). "
                f"Got {positions.shape} and {alive.shape} instead."
            )
        if destroyed_now.size and (destroyed_now.min() < 0 or destroyed_now.max() >= self.n):
            raise InvalidParameterError(
                parameter_message("destroyed_now", "MonitoringState.update", f"indices in [0, {self.n - 1}]", destroyed_now.tolist())
            )
        self.updates += 1
        remaining = np.flatnonzero(alive)
        self.heard_group = np.full(self.n, -1, dtype=int)
        if remaining.size == 0:
            return
        # Clusters of the remaining UAVs: the groups that share IISRs (eq. id_4) and, without
        # ghost relays, the groups that hear each other's broadcasts (eq. id_1).
        _, labels = cluster_labels(positions[remaining], self.link_model)
        clusters = _groups(labels, remaining)
        if self.ghost_relays:
            # Components of the graph of all UAVs, destroyed ones included as relays.
            _, all_labels = cluster_labels(positions, self.link_model)
            self._notice_over_components(all_labels, remaining, destroyed_now)
            broadcast_groups = [(members[alive[members]], members[alive[members]]) for members in _groups(all_labels, np.arange(self.n))]
        else:
            self._notice_by_neighbours(positions, remaining, destroyed_now)
            broadcast_groups = [(members, members) for members in clusters]
        # eq. id_1: every receiver of a group stores the current positions of its senders.
        for group, (receivers, senders) in enumerate(broadcast_groups):
            if receivers.size and senders.size:
                self.known_positions[receivers[:, None], senders[None, :]] = positions[senders][None, :, :]
                self.heard_group[receivers] = group
        # eq. id_4: the IISRs of a cluster are intersected and shared by all of its members.
        for members in clusters:
            if members.size > 1:
                self.iisr[members] = np.logical_and.reduce(self.iisr[members], axis=0)

    def _notice_by_neighbours(self, positions: np.ndarray, remaining: np.ndarray, destroyed: np.ndarray) -> None:
        """eq. id_3: remaining UAVs linked to a destroyed UAV drop it from their IISR."""
        if destroyed.size == 0:
            return
        gaps = np.linalg.norm(positions[remaining][:, None, :] - positions[destroyed][None, :, :], axis=-1)
        noticed = np.asarray(self.link_model.linked(gaps), dtype=bool)  # (remaining, destroyed)
        block = self.iisr[remaining[:, None], destroyed[None, :]]
        self.iisr[remaining[:, None], destroyed[None, :]] = block & ~noticed

    def _notice_over_components(self, all_labels: np.ndarray, remaining: np.ndarray, destroyed: np.ndarray) -> None:
        """Published model: every UAV reachable from a destroyed UAV over the graph of all UAVs
        drops it."""
        if destroyed.size == 0:
            return
        reached = all_labels[remaining][:, None] == all_labels[destroyed][None, :]
        block = self.iisr[remaining[:, None], destroyed[None, :]]
        self.iisr[remaining[:, None], destroyed[None, :]] = block & ~reached

    # ------------------------------------------------------------------ views
    def view_of(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """UAV i's view of the swarm: the indices in its IISR and its individual positions of
        them, ``(indices (m,), positions (m, 3))``."""
        i = int(i)
        if not 0 <= i < self.n:
            raise InvalidParameterError(parameter_message("i", "MonitoringState.view_of", f"in [0, {self.n - 1}]", i))
        indices = np.flatnonzero(self.iisr[i])
        return indices, self.known_positions[i, indices].copy()

    def heard_from(self, i: int) -> np.ndarray:
        """The remaining UAVs whose broadcasts reached UAV i at the last update (eq. id_1), i
        itself included; empty when i is destroyed."""
        i = int(i)
        if not 0 <= i < self.n:
            raise InvalidParameterError(parameter_message("i", "MonitoringState.heard_from", f"in [0, {self.n - 1}]", i))
        if self.heard_group[i] < 0:
            return np.zeros(0, dtype=int)
        return np.flatnonzero(self.heard_group == self.heard_group[i])

    def hears_whole_iisr(self) -> np.ndarray:
        """Per UAV: did it hear every member of its IISR at the last update?

        Broadcasts reach the whole cluster at once (eq. id_1), so an IISR member that UAV i did
        not hear from is outside its cluster or destroyed: only when this is True can UAV i know
        that the RUAV graph is a CCN (the converse of the remark of Sec. IV-C that every database
        equals D_G,t at a connected step). Stale individual positions never enter this test.
        Without ghost relays True implies that the RUAV graph is a CCN (I_t lies within the
        IISR, which lies within the UAV's cluster); the converse fails only for a destroyed UAV
        that nobody noticed (it stays in the IISRs and is never heard). With ghost relays the
        UAVs heard may span several clusters, so True says nothing about connectivity.

        Returns
        -------
        ndarray (N,) of bool
            False for destroyed UAVs.
        """
        groups = self.heard_group
        unheard = self.iisr & (groups[None, :] != groups[:, None])
        return (groups >= 0) & ~unheard.any(axis=1)

    def distinct_views(self, alive: np.ndarray) -> list[np.ndarray]:
        """Group the remaining UAVs whose views (IISR and positions over it) are identical.

        After broadcasting, all UAVs of one cluster share one view, so the groups are usually
        the clusters (or unions of clusters whose information happens to agree).

        Returns
        -------
        list of ndarray of int
            UAV indices per group, groups ordered by their lowest index.
        """
        alive = np.asarray(alive, dtype=bool)
        groups: dict[bytes, list[np.ndarray]] = {}
        remaining = np.flatnonzero(alive)
        # Candidates: the broadcast groups of the last update, whose members usually share one
        # view (eqs. id_1 and id_4). Each candidate is checked bit for bit in one vectorised
        # comparison; only a candidate whose members differ is split UAV by UAV. The partition
        # is the same as keying every UAV separately, at a fraction of the Python work.
        for candidate in _groups(self.heard_group[remaining], remaining):
            if candidate.size > 1 and self._same_view(candidate):
                groups.setdefault(self._view_key(int(candidate[0])), []).append(candidate)
                continue
            for i in candidate:
                groups.setdefault(self._view_key(int(i)), []).append(np.array([i]))
        merged = (np.sort(np.concatenate(parts)) for parts in groups.values())
        return sorted(merged, key=lambda g: int(g[0]))

    def _view_key(self, i: int) -> bytes:
        # The view's identity: its IISR and the positions over it (entries outside the IISR do
        # not influence any decision).
        row = self.iisr[i]
        return row.tobytes() + self.known_positions[i, row].tobytes()

    def _same_view(self, members: np.ndarray) -> bool:
        """Whether every UAV of ``members`` holds the view of the first, bit for bit."""
        rows = self.iisr[members]
        if not np.array_equal(rows, np.broadcast_to(rows[0], rows.shape)):
            return False
        columns = np.flatnonzero(rows[0])
        # Compared as integers: bytes equality, as the keys (0.0 and -0.0 differ, NaN equals NaN).
        known = self.known_positions[members[:, None], columns[None, :]].view(np.int64)
        return bool(np.array_equal(known, np.broadcast_to(known[0], known.shape)))

    def snapshot(self) -> dict[str, Any]:
        """Copies of the databases and of the last broadcast groups (for tests and inspection)."""
        return {
            "known_positions": self.known_positions.copy(),
            "iisr": self.iisr.copy(),
            "heard_group": self.heard_group.copy(),
        }


def _groups(labels: np.ndarray, indices: np.ndarray) -> list[np.ndarray]:
    """Split ``indices`` by ``labels`` (one array per label, in label order)."""
    order = np.argsort(labels, kind="stable")
    boundaries = np.flatnonzero(np.diff(labels[order])) + 1
    return [indices[chunk] for chunk in np.split(order, boundaries)]


def remaining_in_every_iisr(state: MonitoringState, alive: np.ndarray) -> bool:
    """Sec. IV-C: I_t is a subset of the IISR of every remaining UAV (an IISR never drops a
    remaining UAV)."""
    alive = np.asarray(alive, dtype=bool)
    return bool(np.all(state.iisr[np.ix_(alive, alive)]))


def matches_global_information(
    state: MonitoringState, positions: np.ndarray, alive: np.ndarray
) -> dict[str, np.ndarray]:
    """Per remaining UAV: does its database equal the global information D_G,t?

    Returns
    -------
    dict
        ``"positions"``: bool per remaining UAV, its individual positions of all remaining UAVs
        are the true ones; ``"iisr"``: bool per remaining UAV, its IISR equals I_t;
        ``"uavs"``: the remaining UAVs' indices (the order of both arrays).
        Individual positions of destroyed UAVs are not compared: only the remaining UAVs'
        positions enter any decision.
    """
    positions = as_positions(positions, "matches_global_information")
    alive = np.asarray(alive, dtype=bool)
    remaining = np.flatnonzero(alive)
    known = state.known_positions[np.ix_(remaining, remaining)]
    exact_positions = np.all(known == positions[remaining][None, :, :], axis=(1, 2))
    exact_iisr = np.all(state.iisr[remaining] == alive[None, :], axis=1)
    return {"uavs": remaining, "positions": exact_positions, "iisr": exact_iisr}


def check_remarks(
    state: MonitoringState,
    positions: np.ndarray,
    alive: np.ndarray,
    *,
    link_model: LinkModel | None = None,
) -> dict[str, Any]:
    """Both remarks of Sec. IV-C at one step, as a JSON-ready dict.

    Keys: ``subset`` (I_t within every IISR), ``connected`` (the remaining UAVs form a CCN),
    ``positions_global`` and ``iisr_global`` (every database equals D_G,t in that part; None
    when the step is not connected, where the remark says nothing).
    """
    from usnet_opt.graph import is_connected

    model = link_model if link_model is not None else state.link_model
    alive = np.asarray(alive, dtype=bool)
    connected = is_connected(np.asarray(positions, dtype=float)[alive], model)
    report: dict[str, Any] = {
        "subset": remaining_in_every_iisr(state, alive),
        "connected": bool(connected),
        "positions_global": None,
        "iisr_global": None,
    }
    if connected:
        match = matches_global_information(state, positions, alive)
        report["positions_global"] = bool(match["positions"].all())
        report["iisr_global"] = bool(match["iisr"].all())
    return report
