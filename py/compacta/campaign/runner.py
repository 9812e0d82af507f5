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
    planned, seen = [], {}
    for spec in campaign.runs:
        digest = identity.run_hash(spec, version_info)
        name = identity.run_name(spec, digest)
        if digest in seen:
            raise table_module.CampaignError(f"the table lists the same run twice ({name}); "
                                             "give one of them different settings or remove it")
        seen[digest] = name
        planned.append({"name": name, "hash": digest, "spec": spec.to_json(), "versions": version_info})
    return planned


def run(table, out, *, beds=None, scheduler: str | None = None, workers: int | None = None, dry_run: bool = False,
        retry_failed: bool = False, workers_write: bool = False, report: bool = True, echo=sys.stdout) -> dict:
    """Run a campaign table into directory `out` (only the runs of `beds`, if given); returns the counts
    {done, failed, computed}, or {planned, to_run, computed} for a dry run."""
    campaign = table if isinstance(table, table_module.Campaign) else table_module.load(table)
    if beds:
        campaign = table_module.restrict(campaign, beds)
    planned = plan(campaign)
    directory = CampaignDirectory(out)
    specs = {p["name"]: table_module.RunSpec.from_json(p["spec"]) for p in planned}
    todo = [p for p in planned if not directory.is_done(p["name"], p["hash"])
            and (retry_failed or not directory.error(p["name"]).exists())]
    finished = len(planned) - len(todo)
    todo.sort(key=lambda p: -cost.run_seconds(specs[p["name"]]))     # longest first: the shortest wall time
    if dry_run:
        n_workers = workers or os.cpu_count() or 1
        print(f"campaign {campaign.name}: {len(planned)} runs, {finished} finished or failed, {len(todo)} to run",
              file=echo)
        print(cost.describe(cost.estimate([specs[p["name"]] for p in todo], n_workers)), file=echo)
        return {"planned": len(planned), "to_run": len(todo), "computed": 0}
    with directory.exclusive():
        directory.create(campaign, planned)
        directory.remove_stale_temporaries()
        backend = DaskCluster(scheduler, workers_write=workers_write) if scheduler else LocalPool(workers)
        print(f"campaign {campaign.name}: {len(planned)} runs, {finished} finished or failed (skipped), "
              f"{len(todo)} to run on a {backend.kind} of {backend.workers} worker(s)", file=echo)
        print(cost.describe(cost.estimate([specs[p["name"]] for p in todo], backend.workers)), file=echo, flush=True)
        counts = _execute(directory, backend, todo, echo)
    if report:
        from . import summary as report_module
        paths = report_module.write(directory)
        print(f"summary: {paths['summary']}; {len(paths['figures'])} figure(s) in {directory.figures_dir}", file=echo)
    return counts


def _execute(directory, backend, todo, echo) -> dict:
    from tqdm import tqdm
    started_at = time.time()
    counts = {"done": 0, "failed": 0, "computed": 0}
    futures, running, completed = {}, set(), set()
    bar = None
    try:
        tmp_dir = str(directory.runs_dir)
        for p in todo:
            futures[backend.submit(p["spec"], p["name"], tmp_dir, p["versions"])] = p
            directory.log("submitted", p["name"])
        bar = tqdm(total=len(todo), unit="run", desc="campaign", file=sys.stderr, dynamic_ncols=True)
        directory.set_running(running, started_at)
        pending = set(futures)
        last_refresh = time.monotonic()
        while pending:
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
                    bar.write(f"failed: {p['name']}: {directory.load_error(p['name']).get('message', '')[:200]}")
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
