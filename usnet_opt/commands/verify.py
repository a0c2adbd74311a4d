"""``usnet-opt verify``: run the claims ledger and print each verdict with its evidence."""

from __future__ import annotations

import argparse
import json
import sys
import textwrap
from pathlib import Path

from usnet_opt.commands._common import OutputPath, add_command, add_seed_argument
from usnet_opt.json_ready import to_json_ready

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``verify`` parser (its ``--out`` is checked before any claim runs)."""
    parser = add_command(
        subparsers,
        "verify",
        help="check the paper's claims (ledger of verdicts and evidence)",
        description=(
            "Run every check of the claims ledger (validation.claims) at its default, seeded size and print a table "
            "of verdicts: holds, holds with correction, fails, not reproducible, not checkable. The whole ledger "
            "takes several minutes; a progress bar on stderr counts the claims (--no-progress hides it)."
        ),
        examples=[
            "usnet-opt verify",
            "usnet-opt verify --list",
            "usnet-opt verify --only link-range-120m --only algorithm-1-minimal --out claims-two.json",
        ],
        exit_one="a check itself crashed (whatever the verdicts of the others)",
    )
    parser.add_argument("--only", action="append", default=None, metavar="ID", help="run only this claim (repeatable)")
    parser.add_argument("--list", action="store_true", help="list the claim ids and exit")
    add_seed_argument(parser, help="seed of the checks' random instances (default: 0)")
    parser.add_argument("--out", default="claims.json", help="write the ledger as JSON here (default: %(default)s)")
    parser.add_argument("--json", action="store_true", help="print the ledger as one JSON object instead of a table")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    parser.set_defaults(func=run, outputs=(OutputPath("--out", unless="list"),), parameter_options={"only": "--only"})


def _print_table(records: list[dict]) -> None:
    width = max(len(r["id"]) for r in records)
    print(f"{'claim':<{width}}  {'verdict':<22}  {'time':>6}  source")
    for record in records:
        verdict = record["verdict"] if record["status"] == "ok" else "CHECK CRASHED"
        print(f"{record['id']:<{width}}  {verdict:<22}  {record['time_s']:5.1f}s  {record['source']}")
    print()
    for record in records:
        print(f"[{record['id']}] {record['statement']}")
        if record["status"] != "ok":
            print(f"  check crashed: {record.get('error')}")
            continue
        evidence = json.dumps(to_json_ready(record["evidence"]))
        print(textwrap.indent(textwrap.fill(f"evidence: {evidence[:600]}{'...' if len(evidence) > 600 else ''}", 110), "  "))
        if record.get("corrected_statement"):
            print(textwrap.indent(textwrap.fill(f"corrected: {record['corrected_statement']}", 110), "  "))
        if record.get("size_note"):
            print(textwrap.indent(textwrap.fill(f"size: {record['size_note']}", 110), "  "))


def run(args: argparse.Namespace) -> int:
    """Run the ledger; returns 1 when a check crashed, else 0."""
    from validation.claims import CLAIMS, run_ledger

    if args.list:
        for claim in CLAIMS.values():
            print(f"{claim.id:<32} {claim.source}")
        return 0
    records = run_ledger(only=args.only, seed=args.seed, progress=not args.no_progress)
    crashed = [r for r in records if r["status"] != "ok"]
    payload = to_json_ready({"seed": args.seed, "claims": records, "crashed": [r["id"] for r in crashed]})
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(payload, indent=2))
    if args.json:
        json.dump(payload, sys.stdout)
        sys.stdout.write("\n")
    else:
        _print_table(records)
        if args.out:
            print(f"\nledger written to {args.out}")
    return 1 if crashed else 0
