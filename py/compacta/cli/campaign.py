"""`compacta campaign run|status|report`: registered by dispatch.py through add_parser(subparsers)."""
from __future__ import annotations

import json
import sys

from .. import validation
from ..campaign import overview as status, runner
from ..campaign.notes import RunNotes, select
from ..campaign.store import CampaignDirectory
from ..campaign.table import CampaignError


def add_parser(subparsers):
    parser = subparsers.add_parser("campaign", help="run, watch and summarise a campaign of compactions",
                                   description="A campaign: every bed x m x seed of a TOML table compacted and "
                                               "analysed (doc/campaign.md).")
    sub = parser.add_subparsers(dest="campaign_command", required=True)
    run = sub.add_parser("run", help="compact and analyse every run of a table that is not finished")
    run.add_argument("table", metavar="CAMPAIGN.toml")
    run.add_argument("--out", required=True, metavar="DIR", help="campaign directory (created; resumed if it exists)")
    run.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="an existing dask.distributed scheduler "
                     "(default: a local pool of single-threaded processes)")
    run.add_argument("--workers", type=int, help="local pool size (default: one per core)")
    run.add_argument("--workers-write", action="store_true",
                     help="with --scheduler: workers write recordings into DIR themselves (DIR must be the same "
                          "path on every worker); default: they send them back")
    run.add_argument("--beds", nargs="+", metavar="BED", help="only the runs of these beds (e.g. --beds 6k)")
    run.add_argument("--m", nargs="+", type=float, metavar="M", help="only the runs at these exponents "
                     "(e.g. --beds 40k --m 1 10); the directory's plan stays the whole table")
    run.add_argument("--retry-failed", action="store_true", help="run the failed runs again")
    run.add_argument("--reanalyse", action="store_true", help="analyse the done runs again from their "
                     "recordings (after an upgrade that adds statistics)")
    run.add_argument("--dry-run", action="store_true", help="print the plan and its estimated cost only")
    run.add_argument("--no-report", action="store_true", help="do not write the summary at the end")
    run.set_defaults(func=_run)
    status = sub.add_parser("status", help="done, running, failed and pending runs of a campaign directory")
    status.add_argument("dir", metavar="DIR")
    status.add_argument("--json", action="store_true", help="print the status as JSON")
    status.set_defaults(func=_status)
    note = sub.add_parser("note", help="record why runs are left (shown by status and the report until the "
                                       "run is done)")
    note.add_argument("dir", metavar="DIR")
    note.add_argument("--beds", nargs="+", metavar="BED", help="the runs of these beds (default: any)")
    note.add_argument("--m", nargs="+", type=float, metavar="M", help="the runs at these exponents (default: any)")
    note.add_argument("--seeds", nargs="+", type=int, metavar="SEED", help="the runs of these seeds (default: any)")
    what = note.add_mutually_exclusive_group(required=True)
    what.add_argument("--reason", help="the reason, one line")
    what.add_argument("--clear", action="store_true", help="remove the selected runs' notes (no selection: "
                      "every note)")
    note.set_defaults(func=_note)
    report = sub.add_parser("report", help="write DIR/summary.json and DIR/figures/")
    report.add_argument("dir", metavar="DIR")
    report.add_argument("--bed", help="bed of the distribution and fabric figures (default: the first)")
    report.set_defaults(func=_report)
    return parser


def _guard(action):
    try:
        return action()
    except CampaignError as err:
        print(f"compacta campaign: error: {err}", file=sys.stderr)
        return 2


def _run(args) -> int:
    if args.workers is not None:
        validation.integer("--workers", args.workers, 1)
    if not args.dry_run:
        validation.output_folder(args.out, "--out")

    def action():
        counts = runner.run(args.table, args.out, beds=args.beds, m=args.m, scheduler=args.scheduler,
                            workers=args.workers, dry_run=args.dry_run, retry_failed=args.retry_failed,
                            reanalyse=args.reanalyse, workers_write=args.workers_write, report=not args.no_report)
        return 1 if counts.get("failed") else 0
    return _guard(action)


def _status(args) -> int:

    def action():
        info = status.collect(args.dir)
        print(json.dumps(info, indent=1) if args.json else status.format_status(info))
        return 0
    return _guard(action)


def _note(args) -> int:
    def action():
        reason = None if args.clear else " ".join(args.reason.split())
        if reason == "":
            raise CampaignError("--reason is empty: say why the runs are left, or use --clear")
        directory = CampaignDirectory(args.dir)
        plan = directory.plan()
        notes = RunNotes(directory)
        if reason is None and not (args.beds or args.m or args.seeds):
            count = len(notes.load())
            notes.set(None, None)            # every note, also those of runs no longer in the plan
            print(f"cleared {count} note(s)")
            return 0
        names = select(plan, beds=args.beds, m=args.m, seeds=args.seeds)
        notes.set(names, reason)
        print(f"{'cleared the notes of' if reason is None else 'noted'} {len(names)} run(s)")
        return 0
    return _guard(action)


def _report(args) -> int:
    from ..campaign import summary as report  # heavy: its fits import scipy

    def action():
        paths = report.write(args.dir, bed=args.bed)
        print(f"{paths['summary']}")
        for p in paths["figures"]:
            print(p)
        return 0
    return _guard(action)
