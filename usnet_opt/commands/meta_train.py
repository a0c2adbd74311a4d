"""``usnet-opt meta-train``: off-line meta-learning of CR-MGC into a parameter store.

Example::

    usnet-opt meta-train --n-min 2 --n-max 200 --episodes 400 --out meta/

Resumable per n: run the same command again after a stop and finished n are skipped. Loss
curves (Fig. 9) go to ``OUT/curves/*.json`` and ``OUT/curves.csv``.
"""

from __future__ import annotations

import argparse
import json
import sys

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


def register(subparsers) -> None:
    """Add the ``meta-train`` parser."""
    parser = subparsers.add_parser(
        "meta-train",
        help="meta-train the CR-MGC GCN for n = n-min..n-max (resumable)",
        description="Off-line meta-learning of Algorithm 2 into a safetensors store with a JSON manifest.",
    )
    parser.add_argument("--n-min", type=int, default=2, help="smallest number of remaining UAVs (default 2)")
    parser.add_argument("--n-max", type=int, default=200, help="largest number of remaining UAVs (default 200)")
    parser.add_argument("--episodes", type=int, default=None, help="U0, meta episodes per n (default: the preset's)")
    parser.add_argument("--out", required=True, help="store directory (created, or resumed when it exists)")
    parser.add_argument("--preset", default="fair", choices=["fair", "paper", "reference-code"],
                        help="GCN settings (default: fair, the toolkit's default CR-MGC)")
    parser.add_argument("--width", type=int, default=None, help="hidden width (default: the preset's)")
    parser.add_argument("--layers", type=int, default=None, help="number of layers Q (default 8)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--mode", default="per-n", choices=["per-n", "shared", "buckets"],
                        help="one network per n (paper), one shared, or one per n-bucket")
    parser.add_argument("--buckets", type=_buckets, default=None, help="for --mode buckets: e.g. 2-50,51-100,101-200")
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's choice)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run)


def run(args) -> int:
    """Run the meta-training; returns the exit status."""
    import torch

    from usnet_opt.errors import UsnetError
    from usnet_opt.gcn.meta import meta_train_range
    from usnet_opt.gcn.presets import gcn_settings

    if args.threads:
        torch.set_num_threads(args.threads)
    try:
        settings = gcn_settings(args.preset, width=args.width, layers=args.layers)
        summary = meta_train_range(
            args.out, n_min=args.n_min, n_max=args.n_max, settings=settings, seed=args.seed,
            episodes=args.episodes, mode=args.mode, buckets=args.buckets, progress=not args.no_progress,
        )
    except UsnetError as exc:
        print(f"usnet-opt meta-train: {exc}", file=sys.stderr)
        return 2
    summary = {"out": str(args.out), "preset": args.preset, "width": settings.width, "layers": settings.layers, **summary}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"trained {len(summary['trained'])}, skipped {len(summary['skipped'])} (already stored), "
              f"{summary['time_s']:.1f} s, store {summary['store_bytes'] / 1e6:.1f} MB in {args.out}")
    return 0
