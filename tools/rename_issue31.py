"""Issue 31, point 2: one name per quantity, as a rename that can be run again on any tree.

The names (the table of :mod:`usnet_opt.methods.solver_result` is the reference):

* J_s of a plan, of a solver's answer or of a run: ``J_s_m`` in every layer (Python attribute,
  JSON key, record field, CSV column); the plan's J_s inside a run's record is ``plan_J_s_m``.
  Replaces ``Plan.max_displacement``, ``SimulationResult.max_displacement``, ``"max_displacement_m"``,
  ``"plan_max_displacement_m"``, ``SolverResult.objective`` and ``objective_m``.
* the proven lower bound: ``lower_bound_m`` (replaces ``SolverResult.lower_bound``, the gap study's
  ``lower_bound`` and ``solver_lower_bound``, now ``solver_lower_bound_m``, and the benchmark
  entries' ``bound_m``).
* the plan: ``targets`` (replaces ``SolverResult.positions``); the status: one ``Status`` enum.
* the gap: ``gap`` is the relative gap |U - L| / min(|U|, |L|) (``solvers.result.relative_gap``)
  wherever it appears; the Laplacian's smallest non-zero eigenvalue that
  ``validation.properties.check_eigen_cluster_count`` reported as ``gap`` is ``spectral_gap``.

The old Python names stay as deprecated aliases (one release) where they are defined, on lines
marked ``rename: keep``, which this script never touches; old JSON keys are read back with a
DeprecationWarning by ``Plan.from_dict`` and ``SolverResult.from_dict``.

Usage (from the repository root; run it again after a merge, it changes only what is left)::

    python tools/rename_issue31.py            # rewrite the files, list what changed
    python tools/rename_issue31.py --check    # exit 1 when something is left to rename

Not renamed, on purpose: the GCN's training objective and on-line result (``usnet_opt/gcn``,
``validation/claims/gcn.py``: another object's field) and ``gcn_max_displacement_m``; the
simulate command's JSON (``displacement_at_connection_m``, its name of the run's J_s, and its
key ``plan_max_displacement_m``, see :data:`SIMULATE_JSON`: its owner deprecates keys through
``usnet_opt.sim.simulator.DEPRECATED_KEYS``); the solvers' internal incumbents
(``TreeSearchOutcome.objective``/``lower_bound``, ``Incumbent.objective``, the merges' results);
the benchmarks' own output keys (``"objective"``, ``"lower_bound"`` of bench_exact/bench_solvers).

Exact commands the lead runs after merging the other branches (then the tests of the files listed)::

    .venv/bin/python tools/rename_issue31.py && .venv/bin/python tools/rename_issue31.py --check
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

#: Folders scanned, and the suffixes of the files read.
FOLDERS = ("usnet_opt", "solvers", "validation", "reports", "tests", "benchmarks", "docs")
SUFFIXES = (".py", ".md", ".j2", ".html", ".txt")

#: Files no rule touches: this script and its test, and the module that defines the aliases and their table.
SKIPPED = {"tools/rename_issue31.py", "tests/tools/test_rename_issue31.py", "usnet_opt/methods/solver_result.py"}

#: Lines holding this marker are never changed (alias definitions, old-key readers).
KEEP = "rename: keep"

#: Paths whose ``.max_displacement`` is the GCN's objects' field, not a plan's or a run's.
GCN_PATHS = ("usnet_opt/gcn/", "tests/usnet_opt/gcn/", "validation/claims/gcn.py")

#: The simulate command's JSON prints ``plan_J_s_m`` and keeps ``plan_max_displacement_m`` as a
#: deprecated alias (``DEPRECATED_KEYS``), so these files name the old key on purpose.
SIMULATE_JSON = ("usnet_opt/sim/simulator.py", "usnet_opt/commands/simulate.py", "tests/usnet_opt/commands/test_simulate.py")

#: Where ``"lower_bound"`` is the gap study's column (its rows, tables and claims).
GAP_STUDY_PATHS = ("validation/experiments/gap_study.py", "validation/gaps.py", "tests/validation/test_gaps.py",
                   "reports/html.py", "reports/compare.py", "tests/reports/test_instances.py",
                   "validation/claims/optimality.py")

_WORD = r"(?<![A-Za-z0-9_])"

#: (pattern, replacement, applies to path) in order.
RULES: list[tuple[re.Pattern[str], str, object]] = [
    _PLAN_KEY := (re.compile(_WORD + r"plan_max_displacement_m\b"), "plan_J_s_m", lambda path: path not in SIMULATE_JSON),
    _KEY := (re.compile(_WORD + r"max_displacement_m\b"), "J_s_m", None),
    (re.compile(r"\.max_displacement\b(?!_)"), ".J_s_m", lambda path: not path.startswith(GCN_PATHS)),
    # SimulationResult's (and its trace's) field and its constructor keyword (a local name stays).
    (re.compile(r"^(\s+)max_displacement: float \| None$", re.M), r"\1J_s_m: float | None",
     lambda path: path == "usnet_opt/sim/simulator.py"),
    (re.compile(r"(?<![\w.])max_displacement=(?!=)"), "J_s_m=", lambda path: path == "usnet_opt/sim/simulator.py"),
    (re.compile(r"^(\s+)max_displacement : float or None$", re.M), r"\1J_s_m : float or None",
     lambda path: path == "usnet_opt/sim/simulator.py"),
    # ExactCheck's J_s (validation.check) and the solver account's last-release name.
    _OBJECTIVE_KEY := (re.compile(_WORD + r"objective_m\b"), "J_s_m", None),
    # J_s and the bound of the benchmark figures' entries, and of bench_ml_dagl's rows.
    (re.compile(_WORD + r"plan_js_m\b"), "plan_J_s_m", None),
    (re.compile(_WORD + r"js_m\b"), "J_s_m", None),
    (re.compile(r"(?<=\.)bound_m\b|^(\s+)bound_m(?=( :|:))"), lambda m: (m.group(1) or "") + "lower_bound_m",
     lambda path: path in ("reports/benchmark_figures.py", "reports/benchmark_tables.py")),
    # The gap study's bounds are in metres like every other bound.
    _SOLVER_BOUND_KEY := (re.compile(_WORD + r"solver_lower_bound\b(?!_)"), "solver_lower_bound_m", None),
    _BOUND_KEY := (re.compile(r'"lower_bound"'), '"lower_bound_m"', lambda path: path in GAP_STUDY_PATHS),
    _BOUND_FIELD := (re.compile(r"^(\s+)lower_bound( ?: float)"), r"\1lower_bound_m\2",
                     lambda path: path == "validation/experiments/gap_study.py"),
    (re.compile(r"(?<![\w.])lower_bound=float\(row\["), "lower_bound_m=float(row[",
     lambda path: path == "validation/experiments/gap_study.py"),
    (re.compile(r"solver_lower_bound_m, lower_bound,"), "solver_lower_bound_m, lower_bound_m,",
     lambda path: path == "validation/gaps.py"),
    (re.compile(r"\brow\.lower_bound\b(?!_)|the gap study's ``lower_bound``"),
     lambda m: m.group(0).replace("lower_bound", "lower_bound_m"), lambda path: path == "reports/benchmark_figures.py"),
    # A set that listed the old and the new name lists the name once.
    (re.compile(r'"J_s_m", "J_s_m", '), '"J_s_m", ', None),
    (re.compile(r'"lower_bound_m", "solver_lower_bound_m", "lower_bound_m"'), '"lower_bound_m", "solver_lower_bound_m"', None),
]

#: The rules that change stored keys (record fields, plan dicts): a module they change is bumped.
_STORED_KEY_RULES = (_PLAN_KEY, _KEY, _OBJECTIVE_KEY, _SOLVER_BOUND_KEY, _BOUND_KEY, _BOUND_FIELD)

#: Receiver-specific renames of SolverResult's deprecated attributes outside solvers/ (whose own
#: code and tests use the new names): ``path -> [(pattern, replacement)]``.
SOLVER_RESULT_USES: dict[str, list[tuple[str, str]]] = {
    "validation/experiments/scale.py": [
        (r"\bheuristic\.objective\b", "heuristic.J_s_m"),
        (r'\bheuristic\.info\.get\("stopped_by", "already connected"\)', '(heuristic.details.stopped_by or "already connected")'),
    ],
    "benchmarks/bench_exact.py": [
        (r"\bplan\.objective\b", "plan.J_s_m"),
        (r"\bresult\.positions\b", "result.targets"),
        (r"\bresult\.objective\b", "result.J_s_m"),
        (r"\bresult\.lower_bound\b(?!_)", "result.lower_bound_m"),
        (r'\bresult\.info\.get\("lower_bound_name"\)', "result.lower_bound_name"),
        (r'\bresult\.info\.get\("a_priori_bound"\)', "result.details.a_priori_bound_m"),
        (r'\bresult\.info\.get\("heuristic_objective"\)', "result.details.heuristic_J_s_m"),
        (r'\(result\.info\.get\("tree_search"\) or \{\}\)', "(result.details.tree_search or {})"),
        (r'\bresult\.info\.get\("(\w+)"\)', r"result.details.\1"),
    ],
    "benchmarks/bench_solvers.py": [
        (r"\b(base|better|result)\.objective\b", r"\1.J_s_m"),
        (r"\b(exact|result)\.lower_bound\b(?!_)", r"\1.lower_bound_m"),
        (r'\bresult\.info\.get\("lower_bound_name"\)', "result.lower_bound_name"),
        (r'\bresult\.info\.get\("a_priori_bound"\)', "result.details.a_priori_bound_m"),
        (r'\bresult\.info\.get\("heuristic_objective"\)', "result.details.heuristic_J_s_m"),
        (r'\(result\.info\.get\("tree_search"\) or \{\}\)', "(result.details.tree_search or {})"),
        (r'\bresult\.info\.get\("(\w+)"\)', r"result.details.\1"),
    ],
    # A solver's account is one SolverResult: typed details (only the MISOCP's have a trace).
    "validation/gaps.py": [
        (r'\bsolver\.details\.get\("trace"\)', 'getattr(solver.details, "trace", None)'),
        (r"\bstatus=solver\.status if solver", "status=solver.status.value if solver"),
    ],
    # The Laplacian's smallest non-zero eigenvalue is a spectral gap, not a solver's gap.
    "validation/properties.py": [
        (r'"gap": gap\b', '"spectral_gap": gap'),
        (r'"max_displacement": float\(', '"J_s_m": float('),
        (r'problems\.append\("max_displacement"\)', 'problems.append("J_s_m")'),
        (r"``max_displacement``", "``J_s_m``"),
        (r"``details\['gap'\]``", "``details['spectral_gap']``"),
        (r"while ``gap >= tolerance``", "while ``spectral_gap >= tolerance``"),
    ],
    "tests/validation/test_properties.py": [
        (r'details\["gap"\]', 'details["spectral_gap"]'),
        (r'details\["max_displacement"\]', 'details["J_s_m"]'),
        (r"dataclasses\.replace\(result, max_displacement=", "dataclasses.replace(result, J_s_m="),
        (r'"max_displacement" in prop\.check_reported_js', '"J_s_m" in prop.check_reported_js'),
    ],
    "docs/exact-solver.md": [
        (r"`a_priori_bound`, the bound", "`a_priori_bound_m`, the bound"),
    ],
    "docs/campaigns.md": [
        (r'the solver\'s `details\["trace"\]`', "the solver's `details.trace`"),
    ],
    "benchmarks/bench_promptness.py": [
        (r"\bplan\.objective, plan\.positions\b", "plan.J_s_m, plan.targets"),
    ],
}


#: An experiment module whose stored keys (record fields, plan dicts) a rule changes has its trial
#: versions bumped, once per run that changes them, so that the store recomputes its stale trials.
#: SimulationResult keeps its last-release name for one release (inserted after its field once).
_SIMULATION_ALIAS = """
    @property
    def max_displacement(self) -> float | None:  # rename: keep
        \"\"\"Deprecated (one release, issue 31): :attr:`J_s_m`.\"\"\"
        from usnet_opt.methods.solver_result import warn_renamed

        warn_renamed("SimulationResult.max_displacement", "SimulationResult.J_s_m")  # rename: keep
        return self.J_s_m
"""


#: Modules whose specs hold records the renames leave alone: only these record types' versions
#: are bumped there (morphica's certified limits are costly to recompute and keep their keys).
ONLY_RECORDS = {"validation/experiments/morphica_n1000.py": ("Record",)}


def _bump_versions(text: str, path: str, bumped: dict[str, str]) -> str:
    """Each ``version="N"`` of the module's specs becomes ``version="N+1"`` (of :data:`ONLY_RECORDS`' types
    where the module is listed there), with a comment that says why; ``bumped`` gets each
    experiment's new version by name."""
    records = ONLY_RECORDS.get(path)
    prefix = r"(?<![A-Za-z0-9_])(?:" + "|".join(records) + r"), " if records else ""
    pattern = re.compile(r"^(\s*)(.*" + prefix + r'version=")(\d+)"', re.M)

    def bump(match: re.Match[str]) -> str:
        new = str(int(match.group(3)) + 1)
        names = re.findall(r'ExperimentSpec\(\s*"([^"]+)"', text[: match.start()])
        if names:
            bumped[names[-1]] = new
        return (f"{match.group(1)}# Version {new}: issue 31's names (J_s_m, plan_J_s_m, lower_bound_m).\n"
                f'{match.group(1)}{match.group(2)}{new}"')

    return pattern.sub(bump, text)


def _issue31_versions(text: str) -> dict[str, str]:
    """The experiments of a module whose version carries this script's comment, and that version."""
    found = {}
    for match in re.finditer(r"^\s*# Version (\d+): issue 31's names.*\n.*version=\"(\d+)\"", text, re.M):
        names = re.findall(r'ExperimentSpec\(\s*"([^"]+)"', text[: match.start()])
        if names and match.group(1) == match.group(2):
            found[names[-1]] = match.group(2)
    return found


def _pin_versions(text: str, bumped: dict[str, str]) -> str:
    """The versions pinned in tests/validation/experiments/test_specs.py, moved to ``bumped``."""
    for name, version in bumped.items():
        text = re.sub(rf'"{re.escape(name)}": "\d+"', f'"{name}": "{version}"', text)
    return text


def _changes_keys(line: str, path: str) -> bool:
    if KEEP in line:
        return False
    return any(pattern.search(line) for pattern, _, applies in _STORED_KEY_RULES
               if applies is None or applies(path))


def _with_simulation_alias(text: str) -> str:
    if "def max_displacement(self)" in text:
        return text
    field_line = re.search(r"^    J_s_m: float \| None\n", text, re.M)
    if field_line is None:
        raise SystemExit("usnet_opt/sim/simulator.py: SimulationResult's field 'J_s_m: float | None' not found; "
                         "add its deprecated alias 'max_displacement' by hand.")
    return text[: field_line.end()] + _SIMULATION_ALIAS + "\n" + text[field_line.end():]


#: Lines whose meaning the rename turns around, rewritten first and then kept: ``path -> [(pattern,
#: replacement)]``. The report's test of a renamed metric renamed J_s_m away; now it renames the
#: old name back in.
TURNED_AROUND: dict[str, list[tuple[str, str]]] = {
    "tests/reports/test_html.py": [
        ('metrics["J_s_m"] = metrics.pop("max_displacement_m")', 'metrics["max_displacement_m"] = metrics.pop("J_s_m")'),
        (r"missing: \['max_displacement_m'\]; unknown: \['J_s_m'\]", r"missing: \['J_s_m'\]; unknown: \['max_displacement_m'\]"),
    ],
}


def _rewrite_line(line: str, path: str) -> str:
    if KEEP in line:
        return line
    for old, new in TURNED_AROUND.get(path, ()):
        if old in line:
            ending = "\n" if line.endswith("\n") else ""
            return line[: len(line) - len(ending)].replace(old, new) + f"  # {KEEP}" + ending
    for pattern, replacement, applies in RULES:
        if applies is None or applies(path):
            line = pattern.sub(replacement, line)
    for pattern, replacement in SOLVER_RESULT_USES.get(path, ()):
        line = re.sub(pattern, replacement, line)
    return line


def rewrite(text: str, path: str) -> str:
    """``text`` of the file at ``path`` (relative, with /) after every rule, line by line."""
    return "".join(_rewrite_line(line, path) for line in text.splitlines(keepends=True))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", nargs="?", default=".", help="the repository root (default: .)")
    parser.add_argument("--check", action="store_true", help="change nothing; exit 1 when a rename is left")
    args = parser.parse_args(argv)
    root = Path(args.root)
    changed = []
    bumped: dict[str, str] = {}
    for folder in FOLDERS:
        for file in sorted((root / folder).rglob("*")):
            relative = file.relative_to(root).as_posix()
            if not file.is_file() or file.suffix not in SUFFIXES or relative in SKIPPED or "/.venv/" in relative:
                continue
            text = file.read_text(encoding="utf-8")
            new = rewrite(text, relative)
            if relative == "usnet_opt/sim/simulator.py" and new != text:
                new = _with_simulation_alias(new)
            if relative.startswith("validation/experiments/") and any(
                    _changes_keys(line, relative) for line in text.splitlines()):
                new = _bump_versions(new, relative, bumped)
            if new != text:
                changed.append(relative)
                if not args.check:
                    file.write_text(new, encoding="utf-8")
    # The pins follow every version this script set, also one a merge brought in unchanged.
    for module in sorted((root / "validation" / "experiments").glob("*.py")):
        for name, version in _issue31_versions(module.read_text(encoding="utf-8")).items():
            bumped.setdefault(name, version)
    pins = root / "tests" / "validation" / "experiments" / "test_specs.py"
    if bumped and pins.is_file():
        text = pins.read_text(encoding="utf-8")
        new = _pin_versions(text, bumped)
        if new != text:
            if pins.relative_to(root).as_posix() not in changed:
                changed.append(pins.relative_to(root).as_posix())
            if not args.check:
                pins.write_text(new, encoding="utf-8")
    for relative in changed:
        print(("to rename: " if args.check else "renamed: ") + relative)
    return 1 if args.check and changed else 0


if __name__ == "__main__":
    sys.exit(main())
