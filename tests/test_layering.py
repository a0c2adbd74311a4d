"""The architecture's layering: usnet_opt never imports solvers, validation or reports at import
time (checked in a fresh interpreter, after importing every usnet_opt module)."""

from __future__ import annotations

import subprocess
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
