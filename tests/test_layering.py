"""The architecture's layering: usnet_opt never imports solvers, validation or reports at import
time (checked in a fresh interpreter, after importing every usnet_opt module)."""

from __future__ import annotations

import subprocess
from pathlib import Path
import sys

CHECK = r"""
import importlib, pkgutil, sys
import usnet_opt
for info in pkgutil.walk_packages(usnet_opt.__path__, "usnet_opt."):
    importlib.import_module(info.name)
bad = sorted(m for m in sys.modules if m.split(".")[0] in {"solvers", "validation", "reports"})
print(",".join(bad))
"""


def test_core_does_not_import_upper_layers():
    completed = subprocess.run([sys.executable, "-c", CHECK], capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stderr
    assert completed.stdout.strip() == "", f"usnet_opt imported {completed.stdout.strip()} at import time"


#: Each package and the packages above it that it may not import, even inside a function (the
#: command line, usnet_opt/commands and usnet_opt/cli.py, is the one place that reaches upwards).
LAYERS_ABOVE = {"usnet_opt": {"solvers", "validation", "reports"}, "solvers": {"validation", "reports"},
                "validation": {"reports"}}


ROOT = Path(__file__).resolve().parents[1]


def _upward_imports(root, package: str, banned: set[str]) -> list[str]:
    import ast

    found = []
    for path in sorted((root / package).rglob("*.py")):
        relative = path.relative_to(root)
        if package == "usnet_opt" and (relative.parts[1] == "commands" or relative.name == "cli.py"):
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            found += [f"{relative}:{node.lineno} imports {name}" for name in names if name.split(".")[0] in banned]
    return found


def test_no_module_imports_a_layer_above_it_even_inside_a_function():
    found = [line for package, banned in LAYERS_ABOVE.items() for line in _upward_imports(ROOT, package, banned)]
    assert not found, "\n".join(found)


def test_the_upward_import_scan_sees_inside_functions_and_spares_the_command_line(tmp_path):
    (tmp_path / "usnet_opt" / "commands").mkdir(parents=True)
    late = "def f():\n    from reports.statistics import wilson_interval\n    import solvers.bounds\n"
    (tmp_path / "usnet_opt" / "model.py").write_text(late)
    (tmp_path / "usnet_opt" / "commands" / "plan.py").write_text(late)
    (tmp_path / "usnet_opt" / "cli.py").write_text(late)
    found = _upward_imports(tmp_path, "usnet_opt", LAYERS_ABOVE["usnet_opt"])
    assert found == ["usnet_opt/model.py:2 imports reports.statistics", "usnet_opt/model.py:3 imports solvers.bounds"]
