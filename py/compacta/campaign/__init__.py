"""Campaigns: many compactions and their analyses from one TOML table, resumable, on a local pool or an
existing dask.distributed cluster (doc/campaign.md).

    from compacta import campaign
    campaign.run("scenes/study_campaign.toml", "study/")            # compute what is not finished
    campaign.status("study/")                                       # {"counts": ..., "runs": [...]}
    campaign.report("study/")                                       # study/summary.json, study/figures/

Modules: table (the TOML format), identity (run hashes), worker (one run), backends (local pool, dask),
store (the directory), runner, cost (the estimate), overview (status), fits (across m), summary (report), figures;
the command line is compacta.cli.campaign.
"""
from .overview import collect
from .runner import run as _run
from .table import Campaign, CampaignError, RunSpec, load, parse

__all__ = ["Campaign", "CampaignError", "RunSpec", "load", "parse", "run", "status", "report"]


def run(table, out, **options):
    return _run(table, out, **options)


def status(directory):
    return collect(directory)


def report(directory, bed=None):
    from .summary import write  # heavy: its fits import scipy
    return write(directory, bed=bed)
