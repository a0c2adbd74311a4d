"""Benchmark of the main job: ``usnet-opt report --profile quick`` on a fresh store, then again
on the same store (every trial reused). Targets: under 10 minutes, then under 1 minute.

Usage: python benchmarks/bench_report.py [--out DIR] [--workers N]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import time
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="bench-report")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--profile", default="quick")
    args = parser.parse_args()
    out = Path(args.out)
    shutil.rmtree(out, ignore_errors=True)
    command = [sys.executable, "-m", "usnet_opt.cli", "report", "--profile", args.profile, "--out", str(out), "--no-progress"]
    if args.workers:
        command += ["--workers", str(args.workers)]
    times = []
    for label in ("fresh store", "same store"):
        start = time.perf_counter()
        completed = subprocess.run(command, capture_output=True, text=True)
        elapsed = time.perf_counter() - start
        times.append(elapsed)
        print(f"{label}: {elapsed:.1f} s (exit {completed.returncode})")
        if completed.returncode != 0:
            print(completed.stdout[-2000:], completed.stderr[-4000:])
            sys.exit(1)
    print(completed.stdout.strip())


if __name__ == "__main__":
    main()
