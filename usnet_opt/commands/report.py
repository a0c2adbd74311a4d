"""``usnet-opt report``: run (or reuse) the paper's experiments and write the HTML/PDF report.

Data flow: validation's experiment specs and the claims ledger -> campaign trials -> executor ->
SQLite store -> reports -> ``index.html`` and ``report.pdf``. A second run with the same store
reuses every finished trial.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from usnet_opt.commands._common import json_default


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "report",
        help="run the experiments (quick or paper profile) and write the HTML and PDF report",
        description=(
            "Run every experiment of the profile that the store does not hold yet (Figs. 6-17, the optimality-gap "
            "study and the claims ledger), then render a self-contained index.html and report.pdf from the store."
        ),
    )
    parser.add_argument("--profile", choices=("quick", "paper"), default="quick", help="experiment sizes (default: %(default)s)")
    parser.add_argument("--out", default="report", help="output folder (default: %(default)s)")
    parser.add_argument("--store", default=None, help="SQLite result store (default: OUT/results.sqlite)")
    parser.add_argument(
        "--executor", default="local",
        help="'local' (process pool, default), 'in-process', 'dask-local' (a Dask LocalCluster) or 'dask://HOST:PORT'",
    )
    parser.add_argument("--workers", type=int, default=None, help="worker processes (default: the CPUs available)")
    parser.add_argument("--only", action="append", default=None, metavar="EXPERIMENT",
                        help="run and render only these experiments (repeatable; e.g. fig11, claims)")
    parser.add_argument("--retry-failed", action="store_true", help="run trials again that the store holds as failed")
    parser.add_argument("--no-pdf", action="store_true", help="write only the HTML report")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    parser.add_argument("--render-only", action="store_true", help="do not run anything: render what the store holds")
    parser.add_argument("--json", action="store_true", help="print a JSON summary")
    parser.set_defaults(func=run)


def campaign_for(profile: str, only: list[str] | None):
    """All trials of the report (experiments and claims) and the trial-function registry."""
    from usnet_opt.campaign import Trial
    from validation.claims import claim_ids
    from validation.experiments import campaign_trials, trial_registry

    experiments = None if only is None else [name for name in only if name != "claims"]
    trials = campaign_trials(profile, only=experiments) if experiments is None or experiments else []
    if only is None or "claims" in only:
        trials += [Trial("claims", {"id": claim_id, "profile": profile}, seed=0, version="2") for claim_id in claim_ids()]
    registry = {**trial_registry(), "claims": "validation.claims:claim_trial"}
    return trials, registry


def run(args: argparse.Namespace) -> int:
    from usnet_opt.campaign import run_campaign

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    store = Path(args.store) if args.store else out / "results.sqlite"
    start = time.perf_counter()
    summary: dict[str, object] = {"profile": args.profile, "store": str(store), "out": str(out)}
    if not args.render_only:
        trials, registry = campaign_for(args.profile, args.only)
        result = run_campaign(
            trials, registry, store, executor=args.executor, workers=args.workers,
            retry_failed=args.retry_failed, progress=not args.no_progress,
        )
        summary["campaign"] = result.to_dict()
    campaign_time = time.perf_counter() - start
    from reports.html import build_report

    paths = build_report(store, out, profile=args.profile, only=args.only)
    html_path = Path(paths["html"]) if isinstance(paths, dict) else Path(paths)
    summary["html"] = str(html_path)
    if not args.no_pdf:
        from reports.pdf import build_pdf

        summary["pdf"] = str(build_pdf(html_path, out / "report.pdf"))
    summary["campaign_time_s"] = campaign_time
    summary["total_time_s"] = time.perf_counter() - start
    if args.json:
        json.dump(summary, sys.stdout, default=json_default)
        sys.stdout.write("\n")
    else:
        campaign = summary.get("campaign", {})
        if campaign:
            print(f"trials: {json.dumps(campaign, default=json_default)[:400]}")
        print(f"report: {summary['html']}" + (f" and {summary['pdf']}" if "pdf" in summary else ""))
        print(f"store:  {store}  (time {summary['total_time_s']:.1f} s)")
    return 0
