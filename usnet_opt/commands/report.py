"""``usnet-opt report``: run (or reuse) the paper's experiments and write the HTML/PDF report.

Data flow: validation's experiments (the claims ledger among them) -> campaign trials, the run
tagged with the profile -> executor -> SQLite store -> reports -> ``index.html`` and
``report.pdf``. A second run with the same store reuses every finished trial, also one the other
profile planned.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from usnet_opt.commands._common import json_default


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``report`` parser (its ``--out`` and ``--store`` are checked before any work starts)."""
    from usnet_opt.commands._common import OutputPath, add_command, add_seed_argument

    parser = add_command(
        subparsers,
        "report",
        help="run the experiments (quick or paper profile) and write the HTML and PDF report",
        description=(
            "Run every experiment of the profile that the store does not hold yet (Figs. 6-17, the optimality-gap "
            "study and the claims ledger), then render a self-contained index.html and report.pdf from the store. "
            "Progress bars on stderr count the trials and the rendering's steps (--no-progress hides them)."
        ),
        examples=[
            "usnet-opt report --profile quick --out report",
            "usnet-opt report --only fig11 --no-pdf --out report-fig11",
            "usnet-opt report --method hero --method crmgc-paper --no-pdf --out report-hero   # compare these only",
            "usnet-opt report --render-only --out report            # re-render what the store holds",
            "usnet-opt report --profile paper --executor dask-local --workers 8",
            "usnet-opt report --profile paper --estimate --workers 2   # what it would cost, before running it",
            "usnet-opt report --profile paper --slice 0.25 --out report-paper   # every stratum, a quarter of its seeds",
            "usnet-opt report --profile paper --executor dask://10.0.0.5:8786   # an existing Dask scheduler",
            "usnet-opt report --compare before/results.sqlite after/results.sqlite --out compare   # regression or noise?",
        ],
    )
    parser.add_argument("--profile", choices=("quick", "paper"), default="quick", help="experiment sizes (default: %(default)s)")
    parser.add_argument("--out", default="report", help="output folder (default: %(default)s)")
    parser.add_argument("--store", default=None, help="SQLite result store (default: OUT/results.sqlite)")
    parser.add_argument(
        "--executor", default="local",
        help="'local' (process pool, default), 'in-process', 'dask-local' (a Dask LocalCluster) or 'dask://HOST:PORT' "
        "(a running Dask scheduler: see docs/campaigns.md, 'Dask clusters')",
    )
    parser.add_argument("--workers", type=int, default=None,
                        help="worker processes (default: the CPUs available); with --estimate, the worker count of "
                        "the wall-time estimate")
    parser.add_argument("--estimate", action="store_true",
                        help="run nothing and store nothing: time a small stratified sample of each experiment's "
                        "trials on local processes and print trials, median s per trial and CPU-hours per "
                        "experiment, and the wall time at --workers")
    parser.add_argument("--sample-per-experiment", type=int, default=None, metavar="K",
                        help="with --estimate: trials timed per experiment and method label (default: 2)")
    parser.add_argument("--sample-time-limit", type=float, default=None, metavar="SECONDS",
                        help="with --estimate: stop a sampled trial after this long and count it as a lower bound "
                        "(default: 60)")
    add_seed_argument(parser, option="--sample-seed", help="with --estimate: the sample's seed (default: 0)")
    parser.add_argument("--slice", type=float, default=None, metavar="FRACTION",
                        help="a stratified slice of the profile: of every stratum (trials that differ only in their "
                        "seed), the ceil(FRACTION x n) of lowest seed, so that every figure keeps its points with "
                        "fewer repetitions; run, estimated (--estimate) or rendered (--render-only) under its own tag "
                        "'PROFILE [slice FRACTION]'; a later run of the whole profile on the same store runs only the rest")
    parser.add_argument("--only", action="append", default=None, metavar="EXPERIMENT",
                        help="run and render only these experiments (repeatable; e.g. fig11, claims)")
    parser.add_argument("--method", action="append", default=None, metavar="METHOD",
                        help="compare only these methods (repeatable): any registered method, an installed package's "
                        "too, or a setting label such as crmgc-paper; runs the comparisons (fig11, fig12, fig15_16, gaps) "
                        "unless --only says otherwise, as a run of its own tag PROFILE[methods: ...]")
    parser.add_argument("--retry-failed", action="store_true", help="run trials again that the store holds as failed")
    parser.add_argument("--no-pdf", action="store_true", help="write only the HTML report")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bars (campaign and rendering)")
    parser.add_argument("--render-only", action="store_true", help="do not run anything: render what the store holds")
    parser.add_argument("--compare", nargs=2, default=None, metavar=("STORE_A", "STORE_B"),
                        help="run nothing: compare store B with the baseline store A per experiment and metric (Wilcoxon "
                        "or Mann-Whitney, Holm-corrected, factor 1.1) and write OUT/compare.html and OUT/compare.csv")
    parser.add_argument("--json", action="store_true", help="print a JSON summary")
    parser.set_defaults(func=run, outputs=(OutputPath("--out", kind="folder"), OutputPath("--store")),
                        parameter_options={"executor": "--executor", "workers": "--workers"})


def _check_options(args: argparse.Namespace) -> None:
    """Refuse bad --workers, --executor and --estimate options before anything is planned or run."""
    from usnet_opt.campaign import get_executor
    from usnet_opt.campaign.executors import parse_dask_address
    from usnet_opt.commands._common import check_int_option
    from usnet_opt.errors import InvalidParameterError, option_message

    if args.workers is not None:
        check_int_option(args.workers, "--workers", "report", minimum=1)
    if args.slice is not None:
        if not 0 < args.slice <= 1:
            raise InvalidParameterError(option_message("--slice", "report", "a number in (0, 1]", args.slice))
        if args.compare:
            raise InvalidParameterError(option_message("--slice", "report", "used without --compare", args.slice))
    if not args.estimate:
        for option in ("sample_per_experiment", "sample_time_limit"):
            if getattr(args, option) is not None:
                raise InvalidParameterError(option_message(
                    "--" + option.replace("_", "-"), "report", "given together with --estimate", getattr(args, option)))
        # An unknown executor or a malformed dask:// address is refused here, before the campaign
        # is planned; a scheduler that does not answer is reported when the campaign starts.
        if "://" in args.executor:
            parse_dask_address(args.executor, parameter="--executor", owner="usnet-opt report")
        get_executor(args.executor, workers=args.workers)
        return
    if args.sample_per_experiment is not None:
        check_int_option(args.sample_per_experiment, "--sample-per-experiment", "report", minimum=1)
    if args.sample_time_limit is not None and not args.sample_time_limit > 0:
        raise InvalidParameterError(option_message("--sample-time-limit", "report", "a number of seconds > 0",
                                                   args.sample_time_limit))
    if args.compare or args.render_only:
        raise InvalidParameterError(option_message(
            "--estimate", "report", "used without --compare and --render-only (it runs nothing either)", True))


def _estimate(args: argparse.Namespace, trials: list, registry: dict, store: Path) -> int:
    """``--estimate``: time a sample of the profile's trials and print what the campaign would cost."""
    from usnet_opt.campaign.estimate import DEFAULT_SAMPLE_PER_EXPERIMENT, DEFAULT_SAMPLE_TIME_LIMIT_S, estimate
    from usnet_opt.commands._common import emit

    result = estimate(
        trials, registry, workers=args.workers,
        per_experiment=args.sample_per_experiment or DEFAULT_SAMPLE_PER_EXPERIMENT,
        seed=args.sample_seed,
        time_limit_s=args.sample_time_limit if args.sample_time_limit is not None else DEFAULT_SAMPLE_TIME_LIMIT_S,
        store=store, progress=not args.no_progress,
    )
    title = (f"estimate of profile {args.profile!r}" + (f", slice {args.slice:g}" if args.slice is not None else "")
             + (f" ({', '.join(args.only)})" if args.only else ""))
    emit({"profile": args.profile, "slice": args.slice, "only": args.only, "store": str(store), **result.to_dict()},
         as_json=args.json,
         lines=[title, "", result.text_table()])
    return 0


def run(args: argparse.Namespace) -> int:
    _check_options(args)
    if args.compare:
        return _compare(args)
    from usnet_opt.campaign import CampaignInterrupted, SchedulerLostError, run_campaign
    from validation.experiments import campaign_trials, check_experiment_names, trial_registry
    from validation.experiments.variants import check_method_labels

    # An unknown --only or --method name is an error before anything runs (it would plan nothing).
    check_experiment_names(args.only, "usnet-opt report", parameter="--only")
    methods = check_method_labels(args.method, "usnet-opt report", parameter="--method")
    from usnet_opt.campaign.slicing import slice_tag, stratified_slice

    # A restricted comparison and a slice are runs of their own tags, so that neither replaces
    # the profile's plan nor is reported as the whole profile.
    tag = slice_tag(args.profile if methods is None else f"{args.profile} [methods: {', '.join(methods)}]", args.slice)

    def planned() -> list:
        trials = campaign_trials(args.profile, only=args.only, methods=methods)
        return trials if args.slice is None else stratified_slice(trials, args.slice)

    if args.estimate:
        store = Path(args.store) if args.store else Path(args.out) / "results.sqlite"
        return _estimate(args, planned(), trial_registry(), store)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    store = Path(args.store) if args.store else out / "results.sqlite"
    start, start_cpu = time.perf_counter(), _cpu_seconds()
    summary: dict[str, object] = {"profile": args.profile, "tag": tag, "store": str(store), "out": str(out)}
    if not args.render_only:
        # The profile tags the run: trials both profiles plan are stored once and read by both.
        try:
            result = run_campaign(
                planned(), trial_registry(), store,
                executor=args.executor, workers=args.workers, retry_failed=args.retry_failed,
                progress=not args.no_progress, tag=tag,
            )
        except CampaignInterrupted as stop:
            # What was kept and how to resume; the CLI then says "interrupted" and exits 130.
            print(f"usnet-opt report: {stop}", file=sys.stderr)
            raise
        except SchedulerLostError as lost:
            # What was kept, and the command that resumes (the CLI prints it as one line, exit 2).
            raise SchedulerLostError(lost.address, f"{lost} The command: {_command_line(args)}") from None
        summary["campaign"] = result.to_dict()
    campaign_end, campaign_end_cpu = time.perf_counter(), _cpu_seconds()
    summary.update(_render(args, store, out, tag))
    summary["campaign_time_s"] = campaign_end - start
    summary["campaign_cpu_s"] = campaign_end_cpu - start_cpu
    summary["render_time_s"] = time.perf_counter() - campaign_end
    summary["render_cpu_s"] = _cpu_seconds() - campaign_end_cpu
    summary["total_time_s"] = time.perf_counter() - start
    if args.json:
        json.dump(summary, sys.stdout, default=json_default)
        sys.stdout.write("\n")
    else:
        campaign = summary.get("campaign", {})
        if campaign:
            print(f"trials: {json.dumps(campaign, default=json_default)[:400]}")
            if campaign.get("n_elsewhere"):
                print(f"        {campaign['n_elsewhere']} of them were not run here because another run on this store "
                      "was computing them; it stored them, and this report includes them")
        print(f"report: {summary['html']}" + (f" and {summary['pdf']}" if "pdf" in summary else ""))
        print(f"store:  {store}  (time {summary['total_time_s']:.1f} s)")
    return 0


def _cpu_seconds() -> float:
    """CPU seconds of this process and of its children that have ended (the local campaign's worker
    processes; a Dask cluster's workers are not counted)."""
    try:
        import resource
    except ImportError:  # not POSIX: this process only
        return time.process_time()
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _render(args: argparse.Namespace, store: Path, out: Path, tag: str) -> dict[str, str]:
    """The HTML (and PDF) of the store, with a bar on stderr counting the rendering's steps: one per
    figure and section, the data, the page and the PDF (``--no-progress`` hides it)."""
    from reports.html import build_report, report_steps
    from usnet_opt.commands._common import step_progress

    pdf = not args.no_pdf
    bar = step_progress(len(report_steps(only=args.only, pdf=pdf)), description="report", unit="step",
                        enabled=not args.no_progress)

    def advance(step: str, done: int, total: int) -> None:
        if bar is not None:
            bar.set_postfix_str(step, refresh=False)
            bar.update(1)

    try:
        paths = build_report(store, out, profile=tag, only=args.only, pdf=pdf, progress=advance)
    finally:
        if bar is not None:
            bar.close()
    return {"html": str(paths.html), **({"pdf": str(paths.pdf)} if paths.pdf is not None else {})}


def _command_line(args: argparse.Namespace) -> str:
    """This run's command line, quoted for a shell."""
    import shlex

    return shlex.join(["usnet-opt", *getattr(args, "argv", ["report"])])


def _compare(args: argparse.Namespace) -> int:
    """``--compare STORE_A STORE_B``: the changes of B against A, as a table, compare.html and compare.csv."""
    from reports.compare import compare_stores, write_comparison

    store_a, store_b = args.compare
    comparison = compare_stores(store_a, store_b, only=args.only)
    paths = write_comparison(comparison, Path(args.out))
    if args.json:
        json.dump({**comparison.to_dict(), **{name: str(path) for name, path in paths.items()}}, sys.stdout,
                  default=json_default)
        sys.stdout.write("\n")
    else:
        print(comparison.text_table())
        print(f"comparison: {paths['html']} and {paths['csv']}")
    return 0
