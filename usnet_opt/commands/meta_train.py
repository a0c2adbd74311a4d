"""``usnet-opt meta-train``: off-line meta-learning of CR-MGC into a parameter store.

Example::

    usnet-opt meta-train --n-min 2 --n-max 200 --episodes 400 --out meta/

Resumable per n: run the same command again after a stop and finished n are skipped. Loss
curves (Fig. 9) go to ``OUT/curves/*.json`` and ``OUT/curves.csv``. The command line and the
wall time of the run that finished the store are recorded in its manifest (``"command"``,
``"wall_time_s"``).

The shipped store (``usnet_opt/gcn/data/meta``, ``CRMGC(meta_store="shipped")``) records the
command that made it in its manifest; :mod:`usnet_opt.gcn.meta` says why those options.
"""

from __future__ import annotations

import argparse
import json

__all__ = ["register", "run"]


def _buckets(text: str) -> list[tuple[int, int]]:
    out = []
    for part in text.split(","):
        low, _, high = part.partition("-")
        try:
            out.append((int(low), int(high)))
        except ValueError:
            raise argparse.ArgumentTypeError(f"--buckets expects LOW-HIGH[,LOW-HIGH...]; got {text!r}") from None
    return out


def _schedule(text: str) -> tuple[tuple[int, float], ...]:
    out = []
    for part in text.split(","):
        start, _, rate = part.partition(":")
        try:
            out.append((int(start), float(rate)))
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"--meta-lr-schedule expects EPISODE:RATE[,EPISODE:RATE...]; got {text!r}"
            ) from None
    if not out or out[0][0] != 0 or any(b[0] <= a[0] for a, b in zip(out, out[1:])) or any(r <= 0 for _, r in out):
        raise argparse.ArgumentTypeError(
            f"--meta-lr-schedule must start at episode 0, with increasing episodes and positive rates; got {text!r}"
        )
    return tuple(out)


def _command_line(args) -> str:
    """The run as one explicit command line (every option that shapes the store, defaults included)."""
    import shlex

    parts = ["usnet-opt", "meta-train", "--mode", args.mode, "--n-min", str(args.n_min), "--n-max", str(args.n_max)]
    if args.buckets:
        parts += ["--buckets", ",".join(f"{lo}-{hi}" for lo, hi in args.buckets)]
    for flag, value in (("--episodes", args.episodes), ("--preset", args.preset), ("--width", args.width),
                        ("--layers", args.layers), ("--seed", args.seed), ("--meta-update", args.meta_update),
                        ("--meta-lr", args.meta_lr), ("--guard", args.guard), ("--threads", args.threads)):
        if value is not None:
            parts += [flag, str(value)]
    if args.meta_lr_schedule:
        parts += ["--meta-lr-schedule", ",".join(f"{e}:{r:g}" for e, r in args.meta_lr_schedule)]
    parts += ["--out", str(args.out)]
    return " ".join(shlex.quote(p) for p in parts)


def register(subparsers) -> None:
    """Add the ``meta-train`` parser."""
    from usnet_opt.commands._common import OutputPath, add_command, add_seed_argument

    parser = add_command(
        subparsers,
        "meta-train",
        help="meta-train the CR-MGC GCN for n = n-min..n-max (resumable)",
        description=(
            "Off-line meta-learning of Algorithm 2 into a safetensors store with a JSON manifest. Resumable per n: "
            "run the same command again after a stop and finished n are skipped. A progress bar on stderr counts "
            "the episodes (--no-progress hides it)."
        ),
        examples=[
            "usnet-opt meta-train --n-min 2 --n-max 200 --episodes 400 --out meta/",
            "usnet-opt meta-train --mode shared --n-min 2 --n-max 20 --episodes 50 --out meta-small/ --json",
            "usnet-opt plan --positions remaining.csv --method crmgc --option meta_store=meta/   # use the store",
        ],
    )
    parser.add_argument("--n-min", type=int, default=2, help="smallest number of remaining UAVs (default 2)")
    parser.add_argument("--n-max", type=int, default=200, help="largest number of remaining UAVs (default 200)")
    parser.add_argument("--episodes", type=int, default=None, help="U0, meta episodes per n (default: the preset's)")
    parser.add_argument("--out", required=True, help="store directory (created, or resumed when it exists)")
    parser.add_argument("--preset", default="fair", choices=["fair", "paper", "reference-code"],
                        help="GCN settings (default: fair, the toolkit's default CR-MGC)")
    parser.add_argument("--width", type=int, default=None, help="hidden width (default: the preset's)")
    parser.add_argument("--layers", type=int, default=None, help="number of layers Q (default 8)")
    add_seed_argument(parser, help="seed of the meta-training (default: 0)")
    parser.add_argument("--mode", default="per-n", choices=["per-n", "shared", "buckets"],
                        help="one network per n (paper), one shared, or one per n-bucket")
    parser.add_argument("--buckets", type=_buckets, default=None, help="for --mode buckets: e.g. 2-50,51-100,101-200")
    parser.add_argument("--meta-update", default=None, choices=["gradient", "adam-delta"],
                        help="eqs. (support_set_update)/(query_set_update) as printed, or the code's Adam-delta "
                        "(default: the preset's)")
    parser.add_argument("--meta-lr", type=float, default=None,
                        help="alpha_meta of the printed update (--meta-update gradient; default: the preset's)")
    parser.add_argument("--meta-lr-schedule", type=_schedule, default=None,
                        help="Adam learning rates of --meta-update adam-delta as EPISODE:RATE,... "
                        "(default: the preset's, the code's 0:1e-3,100:1e-4,250:1e-5)")
    parser.add_argument("--guard", default="none", choices=["none", "connected"],
                        help="apply a query step only when it leaves the query output connected (default: none)")
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's choice)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(
        func=run,
        outputs=(OutputPath("--out", kind="folder"),),
        parameter_options={
            "n_min": "--n-min", "n_max": "--n-max", "episodes": "--episodes", "width": "--width", "layers": "--layers",
            "mode": "--mode", "buckets": "--buckets", "meta_update": "--meta-update", "meta_learning_rate": "--meta-lr",
            "meta_lr_schedule": "--meta-lr-schedule", "guard": "--guard",
        },
    )


def run(args) -> int:
    """Run the meta-training; returns the exit status."""
    import time

    from usnet_opt.commands._common import check_int_option

    if args.threads is not None:
        check_int_option(args.threads, "--threads", "meta-train", minimum=1)

    import torch

    from usnet_opt.gcn.meta import meta_train_range
    from usnet_opt.gcn.presets import gcn_settings
    from usnet_opt.gcn.store import MetaStore

    if args.threads:
        torch.set_num_threads(args.threads)
    guard = None if args.guard == "none" else args.guard
    start = time.perf_counter()
    # Errors (UsnetError) reach usnet_opt.cli.main, which words them in this command's options.
    settings = gcn_settings(
        args.preset, width=args.width, layers=args.layers, meta_update=args.meta_update,
        meta_learning_rate=args.meta_lr, meta_lr_schedule=args.meta_lr_schedule,
    )
    summary = meta_train_range(
        args.out, n_min=args.n_min, n_max=args.n_max, settings=settings, seed=args.seed,
        episodes=args.episodes, mode=args.mode, buckets=args.buckets, guard=guard, progress=not args.no_progress,
    )
    if summary["trained"]:
        # Provenance of the run that (last) added entries; a no-op resume leaves it as it was.
        MetaStore.open(args.out).annotate(
            command=_command_line(args),
            wall_time_s=round(time.perf_counter() - start, 1),
            torch_threads=torch.get_num_threads(),
            torch_version=torch.__version__,
        )
    summary = {"out": str(args.out), "preset": args.preset, "width": settings.width, "layers": settings.layers,
               "guard": guard, "meta_update": settings.meta_update, **summary}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"trained {len(summary['trained'])}, skipped {len(summary['skipped'])} (already stored), "
              f"{summary['time_s']:.1f} s, store {summary['store_bytes'] / 1e6:.1f} MB in {args.out}")
    return 0
