"""`compacta campaign run`: plan the runs, skip the finished ones, execute the rest, write the summary.

    from compacta import campaign
    campaign.run("scenes/study_campaign.toml", "study/")                       # local pool, one run per core
    campaign.run("table.toml", "out/", scheduler="tcp://10.0.0.5:8786")        # an existing dask cluster
"""
from __future__ import annotations

import os
import sys
import time

from . import cost, identity, table as table_module
from .backends import DaskCluster, LocalPool, result_of
from .store import CampaignDirectory

POLL_SECONDS = 1.0
REFRESH_SECONDS = 5.0


def plan(campaign) -> list:
    """[{name, hash, spec, versions}] of a campaign's runs; CampaignError when two runs are the same run."""
    version_info = identity.versions()
    planned, seen = [], set()
    for spec in campaign.runs:
        compaction = identity.compaction_hash(spec, version_info)
        name = identity.run_name(spec, compaction)
        if compaction in seen:
            raise table_module.CampaignError(
                f"the table lists the same compaction twice ({name}); a campaign analyses each compaction once: "
                "give one of them different compaction settings or remove it")
        seen.add(compaction)
        planned.append({"name": name, "hash": identity.run_hash(spec, version_info), "compaction_hash": compaction,
                        "spec": spec.to_json(), "versions": version_info})
    return planned


def run(table, out, *, beds=None, m=None, scheduler: str | None = None, workers: int | None = None,
        dry_run: bool = False, retry_failed: bool = False, reanalyse: bool = False, workers_write: bool = False,
        report: bool = True, echo=None) -> dict:
    """Run a campaign table into directory `out`: only the runs of `beds` and exponents `m`, if given, while
    the directory's plan (what status and the report show) is the whole table. `reanalyse`: the selected done
    runs are analysed again from their recordings, by this compacta (a new statistic within the same analysis
    schema does not make a run pending by itself). Returns the counts {done, failed, computed}, or {planned,
    to_run, computed} for a dry run (planned: the selected runs). Messages go to `echo` (default: sys.stdout at
    the time of the call)."""
    echo = sys.stdout if echo is None else echo
    campaign = table if isinstance(table, table_module.Campaign) else table_module.load(table)
    planned = plan(campaign)
    chosen = table_module.restrict(campaign, beds, m).runs
    selected = [p for p, spec in zip(planned, campaign.runs) if spec in chosen]   # plan() refuses duplicates
    directory = CampaignDirectory(out)
    specs = {p["name"]: table_module.RunSpec.from_json(p["spec"]) for p in selected}
    recorded = {p["name"] for p in selected
                if directory.load_compaction(p["name"], p["compaction_hash"]) is not None}
    todo = [p for p in selected
            if (not directory.is_done(p["name"], p["hash"]) or (reanalyse and p["name"] in recorded))
            and (retry_failed or directory.load_error(p["name"], p["hash"]) is None)]
    reuse = {p["name"] for p in todo} & recorded
    finished = len(selected) - len(todo)
    to_compact = [specs[p["name"]] for p in todo if p["name"] not in reuse]
    to_analyse = [specs[p["name"]] for p in todo if p["name"] in reuse]
    if dry_run:
        n_workers = workers or os.cpu_count() or 1
        print(f"campaign {campaign.name}: {_selection(planned, selected)}, {finished} finished or failed, "
              f"{len(todo)} to run{_reuse_note(reuse)}", file=echo)
        print(cost.describe(cost.estimate(to_compact, n_workers, to_analyse)), file=echo)
        return {"planned": len(selected), "to_run": len(todo), "computed": 0}
    with directory.exclusive():
        directory.create(campaign, planned)
        directory.remove_stale_temporaries()
        # After the stale temporaries became partial recordings: a killed client's runs resume first.
        todo = submission_order(todo, reuse, _partial_densities(directory, todo),
                                {name: cost.run_seconds(spec) for name, spec in specs.items()})
        backend = DaskCluster(scheduler, workers_write=workers_write) if scheduler else LocalPool(workers)
        print(f"campaign {campaign.name}: {_selection(planned, selected)}, {finished} finished or failed (skipped), "
              f"{len(todo)} to run{_reuse_note(reuse)} on a {backend.kind} of {backend.workers} worker(s)", file=echo)
        print(cost.describe(cost.estimate(to_compact, backend.workers, to_analyse)), file=echo, flush=True)
        counts = _execute(directory, backend, todo, reuse, echo)
    if report:
        from . import summary as report_module  # heavy: its fits import scipy
        paths = report_module.write(directory)
        print(f"summary: {paths['summary']}; {len(paths['figures'])} figure(s) in {directory.figures_dir}", file=echo)
    return counts


def submission_order(todo, reuse, partial, seconds) -> list:
    """The runs of `todo` in the order they are submitted. Runs that resume a partial recording (`partial`:
    name -> the density it reached) come first, the furthest compacted first: their compaction is part done,
    and a campaign that spans sessions would otherwise start new runs while the part-done ones wait (what
    they cost so far earns nothing until they finish). Then the other compactions, longest first by `seconds`
    (name -> estimated seconds), which gives the shortest wall time. The runs whose recording exists (`reuse`)
    are only analysed: last. Ties keep the table's order."""
    def rank(p):
        name = p["name"]
        if name in reuse:
            return (2, 0.0)
        if name in partial:
            return (0, -partial[name])
        return (1, -seconds[name])
    return sorted(todo, key=rank)


def _partial_densities(directory, todo) -> dict:
    """name -> the density of its partial recording, for the runs of `todo` that resume one."""
    progress = {p["name"]: directory.progress(p["name"], running=False)
                for p in todo if directory.partial(p["name"]).exists()}
    return {name: reached["rho"] for name, reached in progress.items() if reached is not None}


def _selection(planned, selected) -> str:
    if len(selected) == len(planned):
        return f"{len(planned)} runs"
    return f"{len(selected)} of its {len(planned)} runs selected"


def _reuse_note(reuse) -> str:
    return f" ({len(reuse)} of them only analysed: their recordings exist)" if reuse else ""


def _execute(directory, backend, todo, reuse, echo) -> dict:
    from tqdm import tqdm
    started_at = time.time()
    counts = {"done": 0, "failed": 0, "computed": 0}
    futures, running, completed = {}, set(), set()
    queue = list(todo)
    # Runs are submitted as workers free up, a few ahead: a recording sent to a cluster worker for analysis
    # is read only when its run is submitted.
    in_flight = 2 * backend.workers + 1
    bar = None
    try:
        tmp_dir = str(directory.runs_dir)
        bar = tqdm(total=len(todo), unit="run", desc="campaign", file=sys.stderr, dynamic_ncols=True)
        directory.set_running(running, started_at)
        pending = set()
        last_refresh = time.monotonic()
        while pending or queue:
            while queue and len(pending) < in_flight:
                p = queue.pop(0)
                recording = directory.recording(p["name"]) if p["name"] in reuse else None
                partial = directory.partial(p["name"])
                partial = partial if recording is None and partial.exists() else None
                future = backend.submit(p["spec"], p["name"], tmp_dir, p["versions"], recording, partial)
                futures[future] = p
                pending.add(future)
                directory.log("submitted", p["name"], analysis_only=recording is not None,
                              partial=partial is not None)
            done = backend.wait(pending, POLL_SECONDS)
            changed = _note_starts(backend, running, completed)
            for future in done:
                pending.discard(future)
                p = futures[future]
                running.discard(p["name"])
                completed.add(p["name"])
                state = directory.store(p, result_of(future))
                counts[state] += 1
                counts["computed"] += 1
                bar.update(1)
                if state == "failed":
                    error = directory.load_error(p["name"], p["hash"]) or {}
                    bar.write(f"failed: {p['name']}: {error.get('type')}: {str(error.get('message'))[:200]}")
                changed = True
            if changed:
                last_refresh = time.monotonic()
                directory.set_running(running, started_at)
                bar.set_postfix(done=counts["done"], running=len(running), failed=counts["failed"])
            elif time.monotonic() - last_refresh > REFRESH_SECONDS:
                bar.refresh()             # tqdm redraws only when told: keep elapsed and remaining moving
                last_refresh = time.monotonic()
    except BaseException:
        backend.terminate()
        raise
    finally:
        if bar is not None:
            bar.close()
        backend.close()
        directory.clear_client()
    print(f"campaign: {counts['done']} done, {counts['failed']} failed in {time.time() - started_at:.1f} s",
          file=echo)
    return counts


def _note_starts(backend, running: set, completed: set) -> bool:
    # On a cluster the announcement of a start can arrive after the result itself.
    names = [n for n in backend.started() if n not in completed]
    running.update(names)
    return bool(names)
