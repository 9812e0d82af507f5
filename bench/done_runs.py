"""The done runs a study's benchmarks read: from campaign directories or from analysis JSON files."""
from __future__ import annotations

import json
import os

from compacta.campaign.store import CampaignDirectory


def runs(sources):
    """(name, analysis, recording path) of each source: a campaign directory (its done runs) or an analysis
    JSON of `compacta analyze` beside its recording (same name, .h5)."""
    for source in sources:
        if os.path.isdir(source):
            directory = CampaignDirectory(source)
            for run, state in directory.states():
                if state == "done":
                    yield (run["name"], directory.load_analysis(run["name"], run["hash"]),
                           str(directory.recording(run["name"])))
        else:
            with open(source) as f:
                yield os.path.basename(source)[:-len(".json")], json.load(f), source[:-len(".json")] + ".h5"


def onset_records(analysis) -> tuple:
    """The records of the last unjammed and the first loaded state: the ends of the onset bracket (the
    analysis gives their densities, taken from its own per-record table, so they match it exactly)."""
    steps, onset = analysis["steps"], analysis["jamming"]["onset"]
    by_rho = dict(zip(steps["rho"], steps["record"]))
    return by_rho[onset["last_unjammed_rho"]], by_rho[onset["first_loaded_rho"]]
