"""CR-MGC (Sec. III, Algorithm 2) as the ``crmgc`` planner of the method registry.

On-line part: VRG with eta and epsilon, meta parameters for the n remaining UAVs from a
:class:`~usnet_opt.gcn.store.MetaStore` (``meta_store="shipped"`` is the store shipped with the
package, :func:`usnet_opt.gcn.store.shipped_store_path`), M episodes of training, the best
iterate as targets. ``info["initialisation"]`` says which start was used: ``"meta"``, or
``"random"``.

Which start. The default ``meta_store="auto"`` starts from the shipped meta initialisation
wherever it applies, the paper's own argument for few on-line episodes (Sec. III-C): when the
network's settings are those it was trained for (width, layers, bias, output of the ``fair``
preset) and it covers n (2..200); elsewhere (another width, n > 200, GCN-2017's Kipf-Welling
propagation) from random parameters, with ``initialisation_reason`` in the info. A store named
explicitly (``"shipped"`` or a directory) is strict: other network settings raise
:class:`~usnet_opt.errors.DataFileError`, and an n it does not cover starts randomly with a
:class:`~usnet_opt.gcn.store.MetaStoreCoverageWarning` (a ``UserWarning``, printed on stderr by
Python's default warning filter, so also by the CLI) naming the store, n and what the store
covers, recording ``meta_store_missing_n`` and ``initialisation_reason`` in the info.
``meta_store=None`` always starts randomly.
The plan's ``info`` says whether the GCN's own output is connected (``gcn_connected``). When
it is not, the default ``fallback="gco"`` returns the GCO's X^{k*} instead (connected by
construction when the GCO converges) and records ``fallback_used``;
``fallback=None`` reproduces the paper without that safety net. ``Planner.plan`` re-checks the
connectivity of whatever is returned, so a disconnected plan is never reported as healed.

A measured caveat (benchmarks/bench_crmgc.py): at the paper's eta = 0.3 the VRG is nearly
complete, so I - H L_v is nearly the averaging matrix and after the first layer every UAV has
the same features: the network sends all UAVs to one point (a connected but poor plan, J_s
around 600 m). A sparser VRG (eta = 0.75 as in the authors' code, or 1.0) lets the output differ
per UAV; with ``output="displacement", surrogate="mst"`` it then finds much shorter connected
plans on many instances.

CR-MGCM (or any caller) can run the on-line part on an arbitrary subset of positions, reusing
stored meta parameters::

    planner = CRMGC(meta_store="meta/")          # loads Gamma*_n per n on demand, cached
    plan = planner.plan(subset, seed=7)          # plan.targets, plan.info["gcn_connected"], ...
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from usnet_opt.errors import InvalidParameterError, parameter_message
from usnet_opt.graph import is_connected
from usnet_opt.links import LinkModel
from usnet_opt.methods.base import Planner
from usnet_opt.methods.gco import contracting_gco
from usnet_opt.params import GCOParameters

__all__ = ["CRMGC", "AUTO_META_STORE", "AUTO_SINGLE_THREAD_SIZE", "online_threads"]

#: The default ``meta_store``: the shipped meta initialisation where it applies (module docstring).
AUTO_META_STORE = "auto"

#: Up to this many hidden activations (n UAVs x width) the on-line training runs on one torch
#: thread. Measured (benchmarks/bench_crmgc.py --section threads): at n = 190 and width 128 or
#: 500 a second intra-op thread saves little on an idle 2-core machine, and on a busy one it made
#: each episode 4-13 times slower (OpenMP threads waiting on descheduled peers).
AUTO_SINGLE_THREAD_SIZE = 200 * 512


def online_threads(n: int, width: int, *, available: int) -> int:
    """torch intra-op threads for one on-line training of ``n`` UAVs at ``width`` (the policy).

    One thread up to :data:`AUTO_SINGLE_THREAD_SIZE` hidden activations, else ``available`` (torch's
    current setting, which campaign workers cap at one).

    Examples
    --------
    >>> online_threads(190, 128, available=2)
    1
    >>> online_threads(2000, 128, available=2)
    2
    """
    return 1 if int(n) * int(width) <= AUTO_SINGLE_THREAD_SIZE else max(1, int(available))


class CRMGC(Planner):
    """Communication-relaxed meta graph convolution (the planner of problem P1).

    Parameters
    ----------
    preset : {"fair", "paper", "reference-code"}
        GCN settings (:mod:`usnet_opt.gcn.presets`): eta, epsilon, width, M, early stop, ...
    width, layers, episodes : int, optional
        Override the preset's hidden width, Q and M.
    meta_store : str, Path or None
        ``"auto"`` (the default): the shipped meta initialisation where its network and n range
        apply, a random start elsewhere (module docstring). A directory of stored meta
        parameters, or ``"shipped"`` for the store shipped with the package (a local directory of
        either name is ``"./shipped"``, ``"./auto"``): strict, a store that does not cover n
        starts randomly with a :class:`~usnet_opt.gcn.store.MetaStoreCoverageWarning`. None:
        random initialisation.
    fallback : {"gco", None}
        What to return when the GCN output is disconnected.
    surrogate : {None, "mst", "algebraic"}
        Differentiable connectivity term added to the loss (see :mod:`usnet_opt.gcn.loss`).
    seed : int, optional
        Fixes the initialisation / dropout seed; otherwise the ``seed`` of :meth:`plan` is used.
    threads : int, "auto" or None
        torch intra-op threads while training (restored afterwards). ``"auto"`` (the default) is
        the thread policy of :func:`online_threads`: one thread for the paper's sizes, torch's own
        setting beyond. None leaves torch's setting; an int forces it.
    **overrides
        Any other :class:`~usnet_opt.gcn.presets.GCNSettings` field (output, learning_rate,
        eta, epsilon, dropout, surrogate_weight, ...). ``area`` is the swarm's area that the
        network's frame is mapped onto (:mod:`usnet_opt.area`): None (the default) derives it
        from each plan's positions, the paper's area for a swarm inside it; an instance set
        passes its own, e.g. ``area=(2250, 2250, 100)``.

    Examples
    --------
    >>> planner = CRMGC(width=8, layers=2, episodes=3)
    >>> planner.describe()["preset"]
    'fair'
    """

    name: ClassVar[str] = "crmgc"
    label = "CR-MGC"
    colour = "#d62728"
    display_order = 10
    information_used: ClassVar[str] = "global positions of the remaining UAVs"
    propagation: ClassVar[str] = "gco"

    def __init__(
        self,
        *,
        preset: str = "fair",
        width: int | None = None,
        layers: int | None = None,
        episodes: int | None = None,
        meta_store: str | Path | None = AUTO_META_STORE,
        fallback: str | None = "gco",
        surrogate: str | None = None,
        seed: int | None = None,
        threads: int | str | None = "auto",
        **overrides: Any,
    ) -> None:
        from usnet_opt.gcn.presets import gcn_settings
        from usnet_opt.gcn.store import SHIPPED, shipped_store_path

        if fallback not in ("gco", None):
            raise InvalidParameterError(parameter_message("fallback", type(self).__name__, "'gco' or None", fallback))
        self.preset = preset
        self.settings = gcn_settings(
            preset, width=width, layers=layers, episodes=episodes, surrogate=surrogate, **overrides
        )
        # The literal names (not Paths) select the shipped store; it is resolved now so that a
        # build without the package data fails at construction, not in the middle of a run.
        named = isinstance(meta_store, str) and meta_store in (SHIPPED, AUTO_META_STORE)
        self.meta_store_name = meta_store if named else (str(meta_store) if meta_store is not None else None)
        # "auto" is lenient: the shipped network is CR-MGC's, for its GCO propagation only.
        self._strict_store = self.meta_store_name != AUTO_META_STORE
        if named and (self._strict_store or self.propagation == "gco"):
            self.meta_store: Path | None = shipped_store_path()
        else:
            self.meta_store = Path(meta_store) if meta_store is not None and not named else None
        self.fallback = fallback
        self.seed = seed
        if not (threads is None or threads == "auto" or (isinstance(threads, int) and threads >= 1)):
            raise InvalidParameterError(parameter_message("threads", type(self).__name__, "'auto', None or an int >= 1", threads))
        self.threads = threads
        self._store = None
        # Loaded (and sha256-verified) once per store entry: a shared store is read once.
        self._states: dict[str, Any] = {}

    def describe(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "kind": self.kind,
            "preset": self.preset,
            "settings": self.settings.to_dict(),
            "meta_store": self.meta_store_name,
            "meta_store_path": str(self.meta_store) if self.meta_store is not None else None,
            "fallback": self.fallback,
            "seed": self.seed,
            "threads": self.threads,
        }

    def initial_state(self, n: int):
        """(state dict or None, "meta" | "random") for n remaining UAVs.

        A store that does not cover n gives ``(None, "random")`` with a
        :class:`~usnet_opt.gcn.store.MetaStoreCoverageWarning`.

        Raises
        ------
        DataFileError
            The store is missing or unreadable, its network settings differ from the planner's,
            or the file for n fails its sha256 check.
        """
        if self.meta_store is None:
            return None, "random"
        from usnet_opt.errors import DataFileError
        from usnet_opt.gcn.store import MetaStore, MetaStoreCoverageWarning

        if self._store is None:
            self._store = MetaStore.open(self.meta_store)
        # Refused before anything else, also for an n the store lacks: a mismatched store is
        # a configuration error, not a coverage gap (except for the lenient default).
        try:
            self._store.check_settings(self.settings)
        except DataFileError:
            if self._strict_store:
                raise
            return None, "random"
        if not self._store.has(n):
            if not self._strict_store:
                return None, "random"
            reason = self._coverage_gap(n)["initialisation_reason"]
            warnings.warn(f"CR-MGC: {reason}; starting from a random initialisation.", MetaStoreCoverageWarning,
                          stacklevel=2)
            return None, "random"
        key = self._store.key_for(n)
        assert key is not None
        if key not in self._states:
            self._states[key] = self._store.load(n, settings=self.settings, key=key)
        return self._states[key], "meta"

    def _coverage_gap(self, n: int) -> dict[str, Any]:
        """Plan-info entries saying why the opened store gave no parameters for n."""
        assert self._store is not None
        if not self._strict_store:
            from usnet_opt.errors import DataFileError

            try:
                self._store.check_settings(self.settings)
            except DataFileError as error:
                return {"initialisation_reason": f"the shipped meta initialisation does not fit: {error}"}
            return {"meta_store_missing_n": int(n),
                    "initialisation_reason": f"the shipped meta initialisation covers {self._store.describe_coverage()}"}
        where = (self.meta_store_name if self.meta_store_name == str(self.meta_store)
                 else f"{self.meta_store_name} ({self.meta_store})")
        reason = (f"the meta-parameter store {where} has no parameters for n = {n} remaining UAVs "
                  f"(it covers {self._store.describe_coverage()})")
        return {"meta_store_missing_n": int(n), "initialisation_reason": reason}

    def _with_threads(self, work, n: int):
        if self.threads is None:
            return work()
        import torch

        previous = torch.get_num_threads()
        wanted = online_threads(n, self.settings.width, available=previous) if self.threads == "auto" else int(self.threads)
        if wanted == previous:
            return work()
        torch.set_num_threads(wanted)
        try:
            return work()
        finally:
            torch.set_num_threads(previous)

    def _train(self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None):
        from usnet_opt.gcn.online import train_online

        state, how = self.initial_state(len(positions))
        # No loss curve is kept: only the iterates that may become the plan have their clusters
        # counted (the plan is the same, see train_online's ``trace``).
        result = train_online(
            positions, settings=self.settings.for_positions(positions), initial_state=state,
            propagation=self.propagation,  # type: ignore[arg-type]
            link_model=link_model, seed=seed, trace=False,
        )
        return result, how

    def _targets(
        self, positions: np.ndarray, *, link_model: LinkModel, seed: int | None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        seed = self.seed if self.seed is not None else seed
        base = {"preset": self.preset, "width": self.settings.width, "layers": self.settings.layers,
                "surrogate": self.settings.surrogate, "fallback": self.fallback}
        if len(positions) < 2 or is_connected(positions, link_model):
            return positions.copy(), {**base, "already_connected": True, "gcn_connected": True,
                                      "fallback_used": False, "episodes": 0, "initialisation": None}
        result, how = self._with_threads(lambda: self._train(positions, link_model=link_model, seed=seed), len(positions))
        info: dict[str, Any] = {**base, "already_connected": False, "initialisation": how, **result.summary(),
                                "fallback_used": False, "k_star": None}
        if self.meta_store is not None:
            info["meta_store"] = self.meta_store_name
        if how == "random" and self._store is not None:
            info.update(self._coverage_gap(len(positions)))
        targets = result.targets
        if not result.connected and self.fallback == "gco":
            # The GCO planner's iteration, at epsilon = 0.99 where the settings' epsilon oscillates.
            gco, epsilon_used, oscillated = contracting_gco(
                positions, eta=self.settings.eta, epsilon=self.settings.epsilon,
                eta_reading=self.settings.eta_reading, link_model=link_model,
                max_iterations=GCOParameters().max_iterations, graph=result.graph,
            )
            info["k_star"] = gco.k_star
            info["fallback_reason"] = gco.reason
            if oscillated:
                info["fallback_epsilon"] = epsilon_used
            if gco.converged:
                targets = gco.positions
                info["fallback_used"] = True
        return targets, info
