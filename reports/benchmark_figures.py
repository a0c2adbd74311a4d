"""The solver-benchmark view of the report (issue 19): performance profiles and gap over time.

Solver benchmarks (MIPLIB-style reports, Dolan and Moré [1]_) rate methods by *performance
profiles*: for each method s, rho_s(tau) is the share of the instances on which its cost is at
most tau times a reference. Three references are drawn, for the gap study (``gaps``) and the
one-off sweep (``fig11``, whose instances are the pairs (destroyed count, seed): runs with the
same pair faced the same destruction):

* ``"bound"``: J_s [m] over the best certified lower bound on the optimal J_s of the instance
  (the gap study's ``lower_bound_m``, the one-off record's ``lower_bound_m``); a ratio within
  :data:`solvers.result.OPTIMALITY_GAP` of 1 counts as 1, so rho_s(1) is the share proven optimal, and the curve stays below 1 wherever a ratio may still be the
  bound's fault rather than the plan's;
* ``"best"``: J_s over the best J_s any method reached on the instance (Dolan and Moré's own
  ratio: rho_s(1) is the share of instances the method wins, ties counting for each);
* ``"time"``: the time to the plan over the fastest method's on the instance.

A plan that is not connected (a one-off run that did not heal), a planner that raised and a
method with no record of an instance are failures: an infinite ratio, within no tau. So each
curve climbs to the share of instances the method connected, and stays there. A run that hit
its time limit is scored at the limit. The tau axis is logarithmic, from 1 to
:func:`tau_limit` of the ratios drawn (the largest finite ratio, times 1.05, at least 2), and
the axis label states it.

Anytime behaviour of the MISOCP (its ``trace``, :mod:`solvers.misocp.solve`): U(t) and L(t)
are the best plan's J_s and the best proven bound t seconds into the solve (the values of the
last event at or before t); before the first event there is no plan. Then

* the relative gap g(t) = (U(t) - L(t)) / U(t), in [0, 1] (1 without a plan);
* the primal gap gamma(t) = (U(t) - U*) / U(t) against the best known plan U* of the instance
  (Berthold's primal gap for U >= U* > 0 [2]_, 1 without a plan);
* the primal integral P(T) = integral of gamma over [0, T] and the primal-dual integral
  PD(T) = integral of g over [0, T], in seconds, T the time limit (after the solve ended its
  last values hold): smaller is better, T (the limit) is the worst.

Figures follow :mod:`reports.figures`: :class:`~matplotlib.figure.Figure` objects on the Agg
canvas, methods named, coloured and ordered by :func:`reports.styles.method_label`,
``method_colour`` and ``method_order``, records read as typed records only.

References
----------
.. [1] E. D. Dolan and J. J. Moré, "Benchmarking optimization software with performance
   profiles", Math. Program. 91 (2002).
.. [2] T. Berthold, "Measuring the impact of primal heuristics", Oper. Res. Lett. 41 (2013);
   T. Achterberg, T. Berthold and G. Hendel, "Rounding and propagation heuristics for
   mixed integer programming", Operations Research Proceedings 2011 (2012).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullFormatter

from reports.evidence import counted
from reports.figure_spec import FigureSpec
from reports.styles import format_value, method_colour, method_label, method_order, new_figure
from reports.records import number, read_rows
from reports.statistics import performance_profile, performance_ratios
from solvers.result import OPTIMALITY_GAP

__all__ = [
    "PROFILE_KINDS",
    "BenchmarkEntry",
    "AnytimeCurve",
    "benchmark_instances",
    "profile_ratios",
    "tau_limit",
    "profile_curves",
    "anytime_curves",
    "figure_profiles_gaps",
    "figure_profiles_one_off",
    "figure_anytime",
    "measure_profiles_gaps",
    "measure_profiles_one_off",
    "measure_anytime",
    "BENCHMARK_FIGURES",
]

#: The profiles drawn, with their axis labels.
PROFILE_KINDS: dict[str, str] = {
    "bound": r"$J_s$ / certified lower bound",
    "best": r"$J_s$ / best known $J_s$",
    "time": "time to the plan / fastest",
}
#: The smallest upper end of a tau axis (a narrower one hides how close the curves are).
_MIN_TAU_LIMIT = 2.0


@dataclass(frozen=True)
class BenchmarkEntry:
    """One method on one instance, as the benchmark view rates it.

    Attributes
    ----------
    J_s_m : float or None
        J_s [m] of a connected plan (a healed one-off run); None for a failure.
    lower_bound_m : float or None
        The best certified lower bound on the instance's optimal J_s [m].
    time_s : float or None
        Time to the plan [s], scored at ``time_limit_s`` when the run timed out; None when
        unknown (a controller keeps no plan, a planner that raised).
    timed_out : bool
        Whether the run stopped at its time limit.
    time_limit_s : float or None
    """

    J_s_m: float | None
    lower_bound_m: float | None
    time_s: float | None
    timed_out: bool
    time_limit_s: float | None


def _gap_entry(row: Any) -> BenchmarkEntry:
    timed_out = row.status == "time_limit"
    limit = number(row.time_limit_s)
    time_s = number(row.wall_time_s)
    if timed_out and limit is not None:
        time_s = limit
    return BenchmarkEntry(number(row.J_s_m) if row.connected else None, number(row.lower_bound_m), time_s, timed_out, limit)


def _one_off_entry(record: Any) -> BenchmarkEntry:
    js = number(record.J_s_m) if record.healed else None
    return BenchmarkEntry(js, number(record.lower_bound_m), number(record.plan_time_s), False, None)


def benchmark_instances(records: Iterable[Mapping[str, Any]], experiment: str) -> dict[tuple, dict[str, BenchmarkEntry]]:
    """Instance -> method -> :class:`BenchmarkEntry`, for ``"gaps"`` or ``"fig11"``.

    Parameters
    ----------
    records : iterable of dict
        Store records (others than the experiment's are ignored).
    experiment : {"gaps", "fig11"}

    Returns
    -------
    dict
        Keyed by (destroyed, seed); methods by trial label (the gap study's planner label).
        For ``"fig11"``, only the instances on which every label has a record: a profile
        compares methods on one instance set, and the paper profile runs the field's learned
        methods on the first seeds of each count only
        (:attr:`validation.experiments.profiles.Sizes.oneoff_reps_by_label`), so an instance a
        method did not run is left out rather than scored as its failure. (A trial that raised
        leaves its instance out too; the report lists it under the failed trials.)
    """
    out: dict[tuple, dict[str, BenchmarkEntry]] = {}
    for row in read_rows(records, experiment):
        record = row.record
        key = (int(record.destroyed), row.seed)
        if experiment == "gaps":
            out.setdefault(key, {}).update({entry.planner: _gap_entry(entry) for entry in record.rows})
        else:
            out.setdefault(key, {})[record.label] = _one_off_entry(record)
    if experiment == "fig11":
        labels = {label for entries in out.values() for label in entries}
        out = {key: entries for key, entries in out.items() if set(entries) == labels}
    return out


def profile_ratios(instances: Mapping[tuple, Mapping[str, BenchmarkEntry]], kind: str) -> dict[str, np.ndarray]:
    """Per method, its ratio on each instance (instances in sorted order) for one profile.

    Parameters
    ----------
    instances : mapping
        From :func:`benchmark_instances`.
    kind : {"bound", "best", "time"}
        See the module doc. For ``"time"`` only methods with a time on some instance are kept.

    Returns
    -------
    dict of str to ndarray
        Ratios >= 1; ``inf`` for a failure or a missing record.
    """
    if kind not in PROFILE_KINDS:
        raise ValueError(f"The 'kind' parameter of profile_ratios must be one of {sorted(PROFILE_KINDS)}. Got {kind!r} instead.")
    keys = sorted(instances, key=lambda key: (key[0], -1 if key[1] is None else key[1]))
    methods = method_order({name for entries in instances.values() for name in entries})
    empty = BenchmarkEntry(None, None, None, False, None)

    def entry(key: tuple, method: str) -> BenchmarkEntry:
        return instances[key].get(method, empty)

    if kind == "bound":
        out = {}
        for method in methods:
            ratios = []
            for key in keys:
                e = entry(key, method)
                ok = e.J_s_m is not None and e.lower_bound_m is not None and e.lower_bound_m > 0
                ratio = e.J_s_m / e.lower_bound_m if ok else math.inf
                # A plan within the optimality gap of its bound is proven optimal: it counts at
                # tau = 1, as the solvers' own status would.
                ratios.append(1.0 if ratio <= 1.0 + OPTIMALITY_GAP else ratio)
            out[method] = np.asarray(ratios, dtype=float)
        return out
    if kind == "best":
        return performance_ratios({m: [entry(k, m).J_s_m for k in keys] for m in methods})
    # A failed plan is a failed solve, however fast; times of 0 (a clock's resolution) are
    # floored at 1 us so every ratio is defined.
    timed = [m for m in methods if any(entry(k, m).time_s is not None for k in keys)]
    return performance_ratios({
        m: [None if entry(k, m).J_s_m is None or entry(k, m).time_s is None else max(entry(k, m).time_s, 1e-6) for k in keys]
        for m in timed
    })


def tau_limit(ratios_by_method: Mapping[str, np.ndarray]) -> float:
    """The upper end of the tau axis: 1.05 x the largest finite ratio, at least 2.

    Examples
    --------
    >>> round(tau_limit({"a": np.array([1.0, 3.0, np.inf])}), 6)
    3.15
    >>> tau_limit({"a": np.array([np.inf])})
    2.0
    """
    finite = [float(v) for ratios in ratios_by_method.values() for v in ratios if math.isfinite(v)]
    return max(_MIN_TAU_LIMIT, 1.05 * max(finite, default=1.0))


def profile_curves(ratios_by_method: Mapping[str, np.ndarray]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The profiles rho_s(tau) as step functions: (taus, rho per method).

    ``taus`` runs from 1 to :func:`tau_limit` through every finite ratio, so drawing
    ``rho`` with ``where="post"`` steps is exact.
    """
    finite = [float(v) for ratios in ratios_by_method.values() for v in ratios if math.isfinite(v)]
    taus = np.unique(np.concatenate(([1.0], finite, [tau_limit(ratios_by_method)])))
    return taus, performance_profile(ratios_by_method, taus)


#: Labels along one log axis at most: a panel a third of the page wide holds about this many.
_MAX_LOG_LABELS = 6


def _log_tick_text(value: float, _position: Any = None) -> str:
    """A log axis' tick label: plain numbers, powers of ten beyond 10^4 and below 10^-3 as 10^k.

    Examples
    --------
    >>> _log_tick_text(20.0), _log_tick_text(1e5), _log_tick_text(0.5)
    ('20', '$10^{5}$', '0.5')
    """
    if value <= 0:
        return ""
    exponent = math.log10(value)
    if (value >= 1e4 or value < 1e-3) and abs(exponent - round(exponent)) < 1e-9:
        return f"$10^{{{round(exponent)}}}$"
    return f"{value:g}"


def _log_axis(ax: Any, low: float, high: float) -> None:
    """A log x axis from ``low`` to ``high`` labelled in plain numbers, with no more labels than
    fit: 1, 2 and 5 per decade on a short range, 1 and 3 or the decades alone on longer ones,
    evenly spaced ticks on a range under half a decade (where a log axis has no decade tick)."""
    ax.set_xscale("log")
    ax.set_xlim(low, high)
    decades = math.log10(high / low) if high > low > 0 else 0.0
    if decades < 0.5:
        locator: Any = MaxNLocator(nbins=4)
    else:
        subs = next((s for s in ((1.0, 2.0, 5.0), (1.0, 3.0), (1.0,)) if decades * len(s) < _MAX_LOG_LABELS), (1.0,))
        locator = LogLocator(subs=subs, numticks=_MAX_LOG_LABELS + 1)
    ax.xaxis.set_major_locator(locator)
    ax.xaxis.set_major_formatter(FuncFormatter(_log_tick_text))
    ax.xaxis.set_minor_formatter(NullFormatter())


def _draw_profiles(axes: Sequence[Any], instances: Mapping[tuple, Mapping[str, BenchmarkEntry]]) -> list[str]:
    """One panel per profile kind; returns the methods drawn (for the figure's legend)."""
    drawn: list[str] = []
    for ax, (kind, xlabel) in zip(axes, PROFILE_KINDS.items()):
        ratios = profile_ratios(instances, kind)
        if not ratios:
            ax.set_axis_off()
            continue
        taus, rho = profile_curves(ratios)
        for index, method in enumerate(ratios):
            ax.step(taus, rho[method], where="post", color=method_colour(method, index), linewidth=1.4,
                    label=method_label(method))
            if method not in drawn:
                drawn.append(method)
        _log_axis(ax, 1.0, float(taus[-1]))
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel(f"tau: {xlabel}\n(tau from 1 to {format_value(float(taus[-1]))})", fontsize=8)
        ax.grid(alpha=0.3, which="major")
    axes[0].set_ylabel(r"share of instances, ratio $\leq$ tau")
    return drawn


def _profiles_figure(records: Iterable[Mapping[str, Any]], experiment: str) -> Figure | None:
    instances = benchmark_instances(records, experiment)
    if not instances:
        return None
    figure, axes = new_figure(1, 3, width=9.6, height=3.9)
    _draw_profiles(list(axes[0]), instances)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside lower center", ncol=min(5, max(1, len(labels))), fontsize=7, frameon=False)
    return figure


def figure_profiles_gaps(records: Iterable[Mapping[str, Any]]) -> Figure | None:
    """Performance profiles of the gap study's planners (module doc): J_s / certified bound,
    J_s / best known, time."""
    return _profiles_figure(records, "gaps")


def figure_profiles_one_off(records: Iterable[Mapping[str, Any]]) -> Figure | None:
    """Performance profiles of the one-off sweep's methods (module doc); the time panel has the
    planners only (a controller keeps no plan)."""
    return _profiles_figure(records, "fig11")


def _profiles_measure(records: Iterable[Mapping[str, Any]], experiment: str) -> str:
    instances = benchmark_instances(records, experiment)
    if not instances:
        return "No records."
    bound = profile_ratios(instances, "bound")
    best = profile_ratios(instances, "best")
    parts = []
    for method in bound:
        within = float(np.mean(bound[method] <= 1.05))
        wins = float(np.mean(best[method] <= 1.0))
        parts.append(f"{method_label(method)} {100 * within:.0f}% / {100 * wins:.0f}%")
    return (f"Over {counted(len(instances), 'instance')}, share within 5% of the certified bound / share best known: "
            + ", ".join(parts) + ".")


def measure_profiles_gaps(records: Iterable[Mapping[str, Any]]) -> str:
    """One line: per planner, the share within 5% of the bound and the share of wins."""
    return _profiles_measure(records, "gaps")


def measure_profiles_one_off(records: Iterable[Mapping[str, Any]]) -> str:
    """One line: per method, the share within 5% of the bound and the share of wins."""
    return _profiles_measure(records, "fig11")


# -- the MISOCP over time ----------------------------------------------------------------------
@dataclass(frozen=True)
class AnytimeCurve:
    """The anytime record of one solve on one instance (module doc for the definitions).

    Attributes
    ----------
    destroyed : int
    seed : int or None
    status : str or None
        The solve's status.
    times : ndarray
        Event times [s] since the solve started (step function, a value holds until the next).
    upper, lower : ndarray
        U(t) and L(t) at each event [m].
    best_known_m : float
        U*, the best known plan of the instance.
    horizon_s : float
        T: the time limit (or the last event when there is none).
    """

    destroyed: int
    seed: int | None
    status: str | None
    times: np.ndarray
    upper: np.ndarray
    lower: np.ndarray
    best_known_m: float
    horizon_s: float

    @property
    def gap(self) -> np.ndarray:
        """g = (U - L) / U at each event."""
        return np.clip((self.upper - self.lower) / self.upper, 0.0, 1.0)

    @property
    def primal_gap(self) -> np.ndarray:
        """gamma = (U - U*) / U at each event."""
        return np.clip((self.upper - self.best_known_m) / self.upper, 0.0, 1.0)

    def _integral(self, values: np.ndarray) -> float:
        # 1 before the first event (no plan yet); each value holds until the next event, the
        # last one until T.
        edges = np.minimum(np.concatenate((self.times, [self.horizon_s])), self.horizon_s)
        return float(min(self.times[0], self.horizon_s) + np.sum(values * np.diff(edges)))

    @property
    def primal_integral(self) -> float:
        """P(T) = integral of gamma over [0, T] [s]."""
        return self._integral(self.primal_gap)

    @property
    def gap_integral(self) -> float:
        """PD(T) = integral of g over [0, T] [s] (the primal-dual integral)."""
        return self._integral(self.gap)

    def first_time_within(self, gap: float) -> float | None:
        """The first time [s] at which g <= ``gap``; None when never."""
        hits = np.nonzero(self.gap <= gap)[0]
        return float(self.times[hits[0]]) if len(hits) else None


def anytime_curves(records: Iterable[Mapping[str, Any]], planner: str = "misocp") -> list[AnytimeCurve]:
    """The traces of ``planner``'s rows of the gap study, one per instance (sorted).

    Rows without a trace (a planner that raised, an instance connected from the start) are
    left out.
    """
    curves = []
    for row in read_rows(records, "gaps"):
        for entry in row.record.rows:
            if entry.planner != planner or not entry.trace:
                continue
            trace = np.asarray(entry.trace, dtype=float)
            best = number(entry.best_known_m)
            best = float(trace[:, 1].min()) if best is None else min(best, float(trace[:, 1].min()))
            limit = number(entry.time_limit_s)
            horizon = max(limit if limit is not None else 0.0, float(trace[-1, 0]))
            curves.append(AnytimeCurve(int(row.record.destroyed), row.seed, entry.status, trace[:, 0], trace[:, 1],
                                       trace[:, 2], best, horizon))
    return sorted(curves, key=lambda c: (c.destroyed, -1 if c.seed is None else c.seed))


def figure_anytime(records: Iterable[Mapping[str, Any]]) -> Figure | None:
    """The MISOCP over time: relative gap g(t) (left) and primal gap gamma(t) (right) per
    gap-study instance, on a log time axis (module doc)."""
    curves = anytime_curves(records)
    if not curves:
        return None
    figure, axes = new_figure(1, 2, width=9.6, height=3.6)
    ax_gap, ax_primal = axes[0]
    start = max(1e-3, 0.5 * min(float(c.times[0]) for c in curves if c.times[0] > 0) if any(c.times[0] > 0 for c in curves) else 1e-3)
    end = max(c.horizon_s for c in curves)
    for index, curve in enumerate(curves):
        times = np.concatenate(([start], curve.times, [curve.horizon_s]))
        name = f"{curve.destroyed} destroyed, seed {curve.seed}"
        for ax, values, integral in ((ax_gap, curve.gap, curve.gap_integral), (ax_primal, curve.primal_gap, curve.primal_integral)):
            series = np.concatenate(([1.0], values, [values[-1]]))
            ax.step(np.maximum(times, start), series, where="post", color=method_colour("", index), linewidth=1.3,
                    label=f"{name} ({'PD' if ax is ax_gap else 'P'} = {integral:.3g} s)")
    for ax, ylabel in ((ax_gap, "relative gap (U - L) / U"), (ax_primal, "primal gap (U - U*) / U")):
        _log_axis(ax, start, end * 1.05)
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("time since the solve started [s]")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3, which="major")
        ax.legend(fontsize=7, loc="upper right")
    return figure


def measure_anytime(records: Iterable[Mapping[str, Any]]) -> str:
    """One line: per instance, the primal integral, the primal-dual integral and when the gap
    closed."""
    curves = anytime_curves(records)
    if not curves:
        return "No MISOCP traces stored."
    parts = []
    for curve in curves:
        closed = curve.first_time_within(1e-4)
        parts.append(f"{curve.destroyed} destroyed, seed {curve.seed}: P = {curve.primal_integral:.3g} s, "
                     f"PD = {curve.gap_integral:.3g} s of T = {curve.horizon_s:g} s, "
                     + (f"gap closed at {closed:.3g} s" if closed is not None else f"final gap {format_value(float(curve.gap[-1]))}"))
    return "; ".join(parts) + "."


_PROFILE_CAPTION = (
    "Dolan-Moré performance profiles: a curve gives, per method, the share of instances on which its ratio is at most "
    "tau (log tau axis from 1 to 1.05 x the largest finite ratio, at least 2; the axis label states the end). Left: "
    "J_s over the instance's best certified lower bound (the curve at tau = 1 is the share proven optimal, a ratio "
    "within 1e-4 of 1 counting as 1; at tau = 1.05: proven within 5%). Middle: J_s over the best J_s any method reached (at tau = 1: the share of instances won, ties "
    "counting for each). Right: time to the plan over the fastest method's. A plan that is not connected, a planner that "
    "raised and a missing record are failures (within no tau), so each curve levels off at the share of instances the "
    "method connected; a run stopped by its time limit is scored at the limit."
)

BENCHMARK_FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec("profiles-gaps", "Benchmark (ours)", "Performance profiles of the gap study", ("gaps",), "gaps",
               figure_profiles_gaps, measure_profiles_gaps,
               _PROFILE_CAPTION + " Instances: the gap study's (destroyed count, seed); time: the planner's wall time."),
    FigureSpec("profiles-one-off", "Benchmark (ours)", "Performance profiles of the one-off sweep", ("fig11",), "fig11",
               figure_profiles_one_off, measure_profiles_one_off,
               _PROFILE_CAPTION + " Instances: the one-off sweep's (destroyed count, seed), the same destruction for every "
               "method, on the instances every method ran; J_s is the largest displacement when the network reconnects "
               "(a run that did not heal within the "
               "horizon is a failure); the bound is solvers.bounds.best_lower_bound of the instance (no solver's proven "
               "bound, so weaker than the gap study's); time: the first plan's wall time, planners only."),
    FigureSpec("anytime-misocp", "Benchmark (ours)", "The MISOCP over time", ("gaps",), "gaps", figure_anytime, measure_anytime,
               "The MISOCP's anytime record on each gap-study instance: U(t) is its best connected plan's J_s and L(t) its "
               "best proven lower bound t seconds into the solve (log time axis; 1 before its first plan). Left: the "
               "relative gap g(t) = (U - L) / U; right: the primal gap gamma(t) = (U - U*) / U, U* the best J_s any planner "
               "reached on the instance. P (primal integral) and PD (primal-dual integral) are the integrals of gamma and of "
               "g over [0, T], T the time limit, in seconds (smaller is better; T is the worst). The solver keeps at most 64 "
               "events; a thinned trace holds values longer than they held, which overstates the integrals."),
)
