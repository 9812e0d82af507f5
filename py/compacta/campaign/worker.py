"""What a worker does for one run: deposit (or find) the bed, compact, analyse, and hand back the result.

`execute` never raises for a failed run: a ConvergenceError or any other exception comes back as
{"status": "failed", "error": {...}} so that one bad run cannot stop a campaign. It runs the same way in a
local pool process and on a dask worker:

- tmp_dir given (the local pool, or --workers-write on a cluster with a shared filesystem): the recording is
  written to a temporary file in tmp_dir and only its path comes back; the client renames it into place.
- tmp_dir None (a dask cluster, the default): the recording is written to the worker's own temporary
  directory and its bytes come back with the analysis; the client writes both. No shared filesystem needed.
- recording given: the run's compaction exists; only the analysis runs (its settings changed, or it failed).
- partial given: a killed compaction's complete records (DIR/runs/NAME.partial.h5); the compaction resumes
  from the last one (compacta.resume) on the path the uninterrupted run takes, into the run's recording.

The bed comes from compacta.presets' cache on the worker (~/.cache/compacta/beds or $COMPACTA_CACHE): a
worker that lacks it deposits it (deterministic for a seed; 0.3 s for 6k) under the cache's file lock.
"""
from __future__ import annotations

import io
import os
import socket
import tempfile
import time
import traceback

from .. import presets, validation
from ..recording import RecordingError
from .identity import versions as worker_versions
from .table import RunSpec, compaction_settings

THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS")


def single_thread_environment(env=os.environ) -> None:
    """One thread per worker process: the campaign's parallelism is one run per core."""
    for name in THREAD_VARIABLES:
        env[name] = "1"


def execute(spec_json: dict, name: str, tmp_dir: str | None = None, versions: dict | None = None,
            recording=None, partial: str | None = None) -> dict:
    """Compact and analyse one run; returns a picklable dict (see the module docstring).

    versions: the client's identity.versions(); a worker whose code differs fails the run instead of computing
    other numbers under the same name. recording: the run's existing recording (a path, or its bytes on a
    cluster without a shared filesystem), to analyse it again without compacting."""
    single_thread_environment()
    spec = RunSpec.from_json(spec_json)
    result = {"name": name, "host": socket.gethostname(), "pid": os.getpid(), "started": time.time(),
              "compaction": None}
    own_dir = tempfile.mkdtemp(prefix="compacta-campaign-") if tmp_dir is None or isinstance(recording, bytes) \
        else None
    temporary = None              # a file of ours to remove at the end, unless it is handed back
    if recording is None:
        temporary = path = os.path.join(tmp_dir or own_dir, f".tmp-{name}-{os.getpid()}.h5")
    elif isinstance(recording, bytes):
        temporary = path = os.path.join(own_dir, f"{name}.h5")
        with open(path, "wb") as handle:
            handle.write(recording)
    else:
        path = os.fspath(recording)
    stage = "versions"
    try:
        if versions is not None and worker_versions() != versions:
            raise RuntimeError(f"this worker runs {worker_versions()}, the campaign was planned with {versions}: "
                               "install the client's compacta on the worker")
        if recording is None:
            stage = "compaction"
            scene = _resumed(partial, path, result) if partial else None
            if scene is None:
                stage = "bed"
                scene = _scene(spec, _bed(spec), name, path)
                stage = "compaction"
            result["compaction"], result["curve"] = _compact(scene)
            if "partial_refused" in result:
                result["compaction"]["partial_refused"] = result.pop("partial_refused")
            # The finished recording goes back even if the analysis fails: the next attempt only analyses it.
            if tmp_dir is None:
                with open(path, "rb") as handle:
                    result["recording_bytes"] = handle.read()
            else:
                result["recording_path"] = path
                temporary = None                 # the client renames it
        stage = "analysis"
        from ..analysis import analyze  # heavy: scipy
        cpu = time.process_time()
        analysis = analyze(path, **spec.analysis)
        result["analysis"] = analysis.json
        result["analysis_cpu_seconds"] = time.process_time() - cpu
        result["status"] = "done"
    except Exception as err:  # noqa: BLE001 - every failure is recorded, none stops the campaign
        result["status"] = "failed"
        result["error"] = {"type": type(err).__name__, "message": str(err), "stage": stage,
                           "traceback": traceback.format_exc(), **getattr(err, "campaign_context", {})}
    finally:
        if temporary is not None and os.path.exists(temporary):
            os.unlink(temporary)
        if own_dir is not None:
            os.rmdir(own_dir)
    result["seconds"] = time.time() - result["started"]
    return result


def _bed(spec):
    b = spec.bed
    return presets.cached_deposit(b["n"], b["die_diameter"], b["radius"], seed=b["seed"])


def _scene(spec, bed, name, recording):
    from ..compaction import build_scene, law_from  # needs the compiled engine
    settings = compaction_settings(spec)
    # The table's checks (table._check_ranges) again, now with the bed's rho0: rho_max below it is refused
    # here, naming the setting, rather than recording nothing.
    validation.compaction(settings, bed.relative_density(), lambda key: f"[compaction] {key}")
    law = law_from(**spec.law)  # the law's name and its parameters (compacta.laws)
    return build_scene(bed, law, settings, out=recording,
                       parameters={"preset": spec.bed["name"], "campaign_run": name})


def _resumed(partial, recording, result):
    """The scene that continues the partial recording into `recording` (its settings are the run's: the
    partial's name carries the run's compaction hash), or None when it cannot be resumed (a damaged one): the
    run then compacts from the start, and the result says why. A partial that reached rho_max (its client
    was killed during the analysis) is complete: its scene's punch is done at once, and the run analyses it."""
    from ..resume import resume_scene  # needs the compiled engine
    try:
        return resume_scene(partial, out=recording, finished=True)
    except (RecordingError, ValueError) as err:
        result["partial_refused"] = str(err)
        return None


def _compact(scene):
    from ..compaction import last_step, run_compaction  # needs the compiled engine
    curve = io.StringIO()
    cpu = time.process_time()
    resumed_at = int(scene.step)
    try:
        summary = run_compaction(scene, echo=curve)
    except Exception as err:
        # Where it stopped, for the error record: the last converged step and its density.
        err.campaign_context = {"step": last_step(scene), "density": float(scene.measure()["density"]),
                                "curve": curve.getvalue()}
        raise
    finally:
        scene["recorder"].close()
    # steps counts the whole compaction; the seconds of a resumed one are those after resumed_at_step (the
    # earlier steps ran in the killed process).
    summary = {"steps": resumed_at + summary["steps"], "seconds": summary["seconds"],
               "cpu_seconds": time.process_time() - cpu,
               "resumed_at_step": resumed_at, "final": {k: float(v) for k, v in summary["final"].items()}}
    return summary, curve.getvalue()
