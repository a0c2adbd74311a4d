"""Does ``usnet-opt plan --method misocp --time-limit T`` keep its promise (issue 32)?

The promise: the command's wall time, process start-up included, is at most T plus 10% of T or
0.5 s, whichever is larger. A limit below the command's minimum (1 s) is refused with exit 2
before any solve; its row says so and times the refusal. Each run is a fresh process (``python -m usnet_opt.cli plan ...``),
timed from before it is started until it has exited, on seeded instances as in
``bench_exact.py``: for seed s the swarm is ``generate_connected_swarm(200, seed=s)`` and
``200 - n`` UAVs chosen by ``numpy.random.default_rng(s).choice(200, 200 - n, replace=False)``
are removed; only destructions that disconnect the swarm and whose a-priori bound does not
already prove the improved tree-SOCP plan optimal are kept (the first ones from
``--first-seed``), so that the solve has work to do.

Each row gives n, the seed, T, the measured wall time, the promised bound, whether it was kept,
the time before the solve started (interpreter, imports, reading the file: the command's
``time_before_solve_s``; the solver gets what is left, ``solver_time_limit_s``), the solve's own
time (the plan's ``wall_time_s``), the status and the gap. Load averages are printed before and after.

``--cli`` runs another checkout's command line (e.g. ``--cli "python -m usnet_opt.cli"`` with
``PYTHONPATH`` set to it) for a before/after comparison on the same machine.

Usage: python benchmarks/bench_time_limits.py [--sizes 50 110] [--limits 0.001 0.5 1 3 10]
       [--instances 1] [--first-seed 0] [--repeats 1] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_exact import open_instances  # noqa: E402


def promised_s(limit: float) -> float:
    """The wall time the command may take: T plus 10% of T or 0.5 s, whichever is larger."""
    return limit + max(0.1 * limit, 0.5)


def run_once(cli: list[str], positions: Path, limit: float) -> dict:
    """One ``plan --method misocp --time-limit limit`` in a fresh process: its wall time and JSON."""
    environment = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    argv = [*cli, "plan", "--positions", str(positions), "--method", "misocp", "--time-limit", repr(limit),
            "--json", "--no-progress"]
    start = time.perf_counter()
    done = subprocess.run(argv, capture_output=True, text=True, env=environment, check=False)
    wall = time.perf_counter() - start
    if done.returncode == 2 and "--time-limit" in done.stderr:
        # A limit below the command's minimum is refused before any work (issue 32): that is a
        # kept promise too, if the refusal itself is prompt.
        return {"limit_s": limit, "wall_s": wall, "promised_s": promised_s(limit), "kept": wall <= promised_s(limit),
                "before_solve_s": None, "solve_s": None, "status": "refused (exit 2)", "gap": None}
    if done.returncode not in (0, 1):
        raise RuntimeError(f"{shlex.join(argv)} exited {done.returncode}:\n{done.stderr[-2000:]}")
    payload = json.loads(done.stdout.strip().splitlines()[-1])
    solver = payload.get("solver") or {}
    before = payload.get("time_before_solve_s")
    return {
        "limit_s": limit,
        "wall_s": wall,
        "promised_s": promised_s(limit),
        "kept": wall <= promised_s(limit),
        # What the command spent before the solve; None for a command line that does not report it.
        "before_solve_s": before,
        "solve_s": float(payload["wall_time_s"]),
        "status": solver.get("status"),
        "gap": solver.get("gap"),
    }


def load() -> str:
    return " ".join(f"{value:.2f}" for value in os.getloadavg())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[50, 110])
    parser.add_argument("--limits", type=float, nargs="+", default=[0.001, 0.5, 1.0, 3.0, 10.0])
    parser.add_argument("--instances", type=int, default=1, help="open instances per size")
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--cli", default=f"{shlex.quote(sys.executable)} -m usnet_opt.cli",
                        help="the command line to time (default: this interpreter's usnet_opt.cli)")
    parser.add_argument("--json", type=Path, default=None, help="append each row as a JSON line here")
    args = parser.parse_args(argv)
    from usnet_opt.swarm import save_positions

    cli = shlex.split(args.cli)
    print(f"load before: {load()}  (cli: {args.cli})", flush=True)
    header = "| n | seed | T (s) | wall (s) | promised (s) | kept | before solve (s) | solve (s) | status | gap |"
    print(header)
    print("|" + "---|" * (header.count("|") - 1))
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for n in args.sizes:
            for seed, positions in open_instances(n, args.instances, args.first_seed, True):
                path = save_positions(Path(folder) / f"n{n}-seed{seed}.csv", positions)
                for limit in args.limits:
                    for _ in range(args.repeats):
                        row = {"n": n, "seed": seed, **run_once(cli, path, limit)}
                        rows.append(row)
                        before = "n/a" if row["before_solve_s"] is None else f"{row['before_solve_s']:.2f}"
                        gap = "n/a" if row["gap"] is None else f"{row['gap']:.2e}"
                        solve = "n/a" if row["solve_s"] is None else f"{row['solve_s']:.2f}"
                        print(f"| {n} | {seed} | {limit:g} | {row['wall_s']:.2f} | {row['promised_s']:.2f} | "
                              f"{'yes' if row['kept'] else 'NO'} | {before} | {solve} | "
                              f"{row['status']} | {gap} |", flush=True)
                        if args.json is not None:
                            with args.json.open("a") as handle:
                                handle.write(json.dumps({**row, "cli": args.cli}) + "\n")
    kept = sum(row["kept"] for row in rows)
    print(f"kept {kept} of {len(rows)}; load after: {load()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
