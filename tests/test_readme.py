"""README.md holds what it promises: its commands run as written and its facts match the code.

The commands are taken from the README's code blocks (``\\`` continuations joined, ``#`` comments
dropped, the ``usnet-opt`` part of ``... && .venv/bin/usnet-opt ...`` chains kept), in the order
they appear, and run in one temporary folder, so earlier outputs (``swarm.csv``,
``remaining.csv``) feed later commands. The long ones (the quick report, ``verify``, the
general-UED simulation with CR-MGCM and the MORPHICA report) run only with ``-m slow``, after the
others; the ``paper`` report is parsed (options and output paths), not run. The README's Python
block runs too, and the commands of ``docs/*.md`` are parsed.

The facts checked: at most 200 lines; exactly two set-up commands, the ones ``.ci/run`` runs;
every subcommand has an example; the instance sets and the methods it names are the registered
ones; the pin it quotes is in ``constraints.txt``; its links and the docs' links resolve.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from usnet_opt.cli import build_parser, main
from usnet_opt.commands._common import check_outputs

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").glob("*.md"))
#: The README is for users; measurements and reference material live elsewhere (issue 31).
MAX_LINES = 200
#: Commands that take minutes, or more than a few seconds: run only with ``-m slow``.
SLOW = (
    "report --profile quick",
    "verify",
    "simulate --positions swarm.csv --scenario",
    "report --only morphica",
)
#: Commands far too long for any test run: parsed only.
PARSED_ONLY = ("report --profile paper",)

TEXT = README.read_text()


def readme_commands(text: str) -> list[list[str]]:
    """The ``usnet-opt`` command lines (argv without the program) of the code blocks of ``text``."""
    commands: list[list[str]] = []
    for block in re.findall(r"^```[a-z]*\n(.*?)^```", text, flags=re.S | re.M):
        for line in block.replace("\\\n", " ").splitlines():
            for part in line.split("&&"):
                words = shlex.split(part, comments=True)
                if words and Path(words[0]).name == "usnet-opt" and words[1:] not in commands:
                    commands.append(words[1:])
    return commands


def _section(text: str, heading: str) -> str:
    """The body of the ``## heading`` section of ``text`` (up to the next ``## ``)."""
    start = text.index(f"\n## {heading}\n")
    end = text.find("\n## ", start + 1)
    return text[start : end if end >= 0 else None]


def _kind(argv: list[str]) -> str:
    line = " ".join(argv)
    if any(line.startswith(prefix) for prefix in PARSED_ONLY):
        return "parsed"
    return "slow" if any(line.startswith(prefix) for prefix in SLOW) else "default"


COMMANDS = readme_commands(TEXT)
DOC_COMMANDS = [(path.name, argv) for path in DOCS for argv in readme_commands(path.read_text())]


def _run_in_order(kinds: set[str], folder: Path, monkeypatch) -> None:
    import torch

    monkeypatch.chdir(folder)
    threads = torch.get_num_threads()
    failures = []
    for argv in COMMANDS:
        if _kind(argv) not in kinds:
            continue
        try:
            status = main(argv)
        except SystemExit as stop:  # argparse refused the command line, or printed --help
            status = stop.code
        finally:
            torch.set_num_threads(threads)  # meta-train --threads must not leak into other tests
        if status != 0:
            failures.append(f"usnet-opt {shlex.join(argv)} -> exit {status}")
    assert not failures, "\n".join(failures)


def test_the_readme_is_at_most_200_lines():
    assert len(TEXT.splitlines()) <= MAX_LINES


def test_the_readme_has_the_commands_it_promises():
    names = [argv[0] for argv in COMMANDS]
    subparsers = next(action for action in build_parser()._actions if action.dest == "command")
    missing = sorted(set(subparsers.choices) - set(names))
    assert not missing, f"subcommands without an example in the README: {missing}"
    assert ["--help"] in COMMANDS
    # The plan examples read remaining.csv, so a command before them must write it.
    first_reader = next(i for i, argv in enumerate(COMMANDS) if "remaining.csv" in argv)
    assert COMMANDS[first_reader][0] == "simulate" and "--out-remaining" in COMMANDS[first_reader]
    # The N = 1,000 benchmark: a case flown, its limit bracketed, and the report's two experiments.
    lines = [" ".join(argv) for argv in COMMANDS]
    assert any(line.startswith("simulate --instance-set morphica-n1000") for line in lines)
    assert any(line.startswith("bound --instance-set morphica-n1000") and "--speed" in line for line in lines)
    assert any(line.startswith("report --only morphica --only limits") for line in lines)


def test_every_slow_or_parsed_prefix_names_a_readme_command():
    lines = [" ".join(argv) for argv in COMMANDS]
    for prefix in SLOW + PARSED_ONLY:
        assert any(line.startswith(prefix) for line in lines), f"no README command starts with {prefix!r}"


def test_the_two_set_up_commands_are_the_ones_ci_runs():
    blocks = re.findall(r"^```bash\n(.*?)^```", _section(TEXT, "Set-up on a fresh machine"), flags=re.S | re.M)
    assert len(blocks) == 2
    install_and_report, install_and_test = (block.strip().split(" && ") for block in blocks)
    assert install_and_report[:2] == install_and_test[:2], "both start with the same install"
    venv, install = install_and_report[:2]
    assert "-c constraints.txt" in install
    assert install_and_report[2].endswith("usnet-opt report --profile quick --out report")
    test = install_and_test[2]
    assert "pytest" in test
    # .ci/run installs into .venv and runs the test command, each as written in the README.
    ci_lines = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert venv in ci_lines and install in ci_lines and test in ci_lines


def test_the_pin_the_readme_quotes_is_in_the_constraints():
    pins = re.findall(r"`(torch==[\w.+]+)`", TEXT)
    assert pins, "the README names the torch pin"
    constraints = {line.split("#")[0].strip() for line in (ROOT / "constraints.txt").read_text().splitlines()}
    assert set(pins) <= constraints


def test_the_instance_sets_the_readme_names_are_the_registered_ones():
    from usnet_opt.sim.instance_sets import INSTANCE_SETS

    section = _section(TEXT, "The N = 1,000 benchmark and certified limits")
    named = set(re.findall(r"`(morphica-n\d+|mdsg)`", section))
    assert named == set(INSTANCE_SETS)


def test_the_methods_the_readme_lists_are_the_registered_ones():
    from usnet_opt.methods.registry import available_methods, method_entry

    listing = TEXT[TEXT.index("Methods (`--method`):") : TEXT.index("`--option KEY=VALUE`")]
    listed = set(re.findall(r"`([a-z][a-z0-9-]*)`", listing))
    assert listed <= set(available_methods())
    # Every method the toolkit itself ships (not a plugin registered by another test) is listed.
    shipped = {name for name in available_methods() if method_entry(name).__module__.split(".")[0] in ("usnet_opt", "solvers")}
    assert shipped <= listed, f"not listed: {sorted(shipped - listed)}"


@pytest.mark.parametrize("path", [README, *DOCS], ids=lambda path: path.name)
def test_relative_links_resolve(path):
    links = re.findall(r"\]\(([^)#]+)\)", path.read_text())
    broken = [link for link in links if "://" not in link and not (path.parent / link).exists()]
    assert not broken


def test_readme_extraction_joins_continuations_and_drops_comments():
    text = "```bash\nusnet-opt swarm --n 3 \\\n    --out a.csv   # note\npython3 x && .venv/bin/usnet-opt verify\n```\n"
    assert readme_commands(text) == [["swarm", "--n", "3", "--out", "a.csv"], ["verify"]]


@pytest.mark.parametrize("argv", [a for a in COMMANDS if _kind(a) == "parsed"], ids=shlex.join)
def test_the_paper_report_command_parses(argv, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args = build_parser().parse_args(argv)
    check_outputs(args)


@pytest.mark.parametrize("doc, argv", DOC_COMMANDS, ids=[f"{doc}: {shlex.join(argv)}" for doc, argv in DOC_COMMANDS])
def test_the_docs_commands_parse(doc, argv, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args = build_parser().parse_args(argv)
    check_outputs(args)


def test_readme_commands_run_as_written(tmp_path, monkeypatch, capsys):
    _run_in_order({"default"}, tmp_path, monkeypatch)
    assert (tmp_path / "remaining.csv").is_file() and (tmp_path / "targets.csv").is_file()


def test_readme_python_block_runs(tmp_path, monkeypatch, capsys):
    (block,) = re.findall(r"^```python\n(.*?)^```", _section(TEXT, "Python"), flags=re.S | re.M)
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "readme_example"}
    exec(compile(block, "README.md (Python)", "exec"), namespace)
    assert namespace["plan"].connected and namespace["result"].steps_to_connect is not None
    assert namespace["plan"].solver.lower_bound_m <= namespace["plan"].J_s_m + 1e-6


@pytest.mark.slow
def test_readme_long_commands_run_as_written(tmp_path, monkeypatch, capsys):
    # With the others, in order: a long one may read what an earlier one wrote (swarm.csv).
    _run_in_order({"default", "slow"}, tmp_path, monkeypatch)
    assert (tmp_path / "report" / "index.html").is_file() and (tmp_path / "claims.json").is_file()
    assert (tmp_path / "report-morphica" / "index.html").is_file()
