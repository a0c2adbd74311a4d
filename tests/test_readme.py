"""Every ``usnet-opt`` command of README.md runs as written.

The commands are taken from the README's code blocks (``\\`` continuations joined, ``#`` comments
dropped, the ``usnet-opt`` part of ``... && .venv/bin/usnet-opt ...`` chains kept), in the order
they appear, and run in one temporary folder, so earlier outputs (``swarm.csv``,
``remaining.csv``) feed later commands. The long ones (the quick report, ``verify``, the
general-UED simulation with CR-MGCM and the shipped store's meta-training: 8 and 5 s of CPU of the
default commands' 17 s) run only with ``-m slow``, after the others; the ``paper`` report is
parsed (options and output paths), not run.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from usnet_opt.cli import build_parser, main
from usnet_opt.commands._common import check_outputs

README = Path(__file__).resolve().parents[1] / "README.md"
#: Commands that take minutes, or more than a few seconds: run only with ``-m slow``.
SLOW = ("report --profile quick", "verify", "simulate --positions swarm.csv --scenario", "meta-train --mode shared")
#: Commands far too long for any test run: parsed only.
PARSED_ONLY = ("report --profile paper",)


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


def _kind(argv: list[str]) -> str:
    line = " ".join(argv)
    if any(line.startswith(prefix) for prefix in PARSED_ONLY):
        return "parsed"
    return "slow" if any(line.startswith(prefix) for prefix in SLOW) else "default"


COMMANDS = readme_commands(README.read_text())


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
        except SystemExit as stop:  # argparse refused the command line
            status = stop.code
        finally:
            torch.set_num_threads(threads)  # meta-train --threads must not leak into other tests
        if status != 0:
            failures.append(f"usnet-opt {shlex.join(argv)} -> exit {status}")
    assert not failures, "\n".join(failures)


def test_the_readme_has_the_commands_it_promises():
    names = [argv[0] for argv in COMMANDS]
    for name in ("swarm", "simulate", "plan", "bound", "meta-train", "verify", "report"):
        assert name in names
    # The plan examples read remaining.csv, so a command before them must write it.
    first_reader = next(i for i, argv in enumerate(COMMANDS) if "remaining.csv" in argv)
    assert COMMANDS[first_reader][0] == "simulate" and "--out-remaining" in COMMANDS[first_reader]


def test_readme_extraction_joins_continuations_and_drops_comments():
    text = "```bash\nusnet-opt swarm --n 3 \\\n    --out a.csv   # note\npython3 x && .venv/bin/usnet-opt verify\n```\n"
    assert readme_commands(text) == [["swarm", "--n", "3", "--out", "a.csv"], ["verify"]]


@pytest.mark.parametrize("argv", [a for a in COMMANDS if _kind(a) == "parsed"], ids=shlex.join)
def test_the_paper_report_command_parses(argv, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args = build_parser().parse_args(argv)
    check_outputs(args)


def test_readme_commands_run_as_written(tmp_path, monkeypatch, capsys):
    _run_in_order({"default"}, tmp_path, monkeypatch)
    assert (tmp_path / "remaining.csv").is_file() and (tmp_path / "targets.csv").is_file()


@pytest.mark.slow
def test_readme_long_commands_run_as_written(tmp_path, monkeypatch, capsys):
    # With the others, in order: a long one may read what an earlier one wrote (swarm.csv).
    _run_in_order({"default", "slow"}, tmp_path, monkeypatch)
    assert (tmp_path / "report" / "index.html").is_file() and (tmp_path / "claims.json").is_file()
