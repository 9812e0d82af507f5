"""compacta: quasi-static die compaction of granular beds.

A scene script builds a Scene, gives it an engine list and runs it::

    import compacta as cp
    bed = cp.presets.bed("6k", seed=1)
    scene = cp.Scene.die(bed, law=cp.StorakersPlastic(kappa=245e9, m=5))
    scene.engines = [cp.PunchController(strain_increment=1.6e-2, until=cp.density(0.85), label="punch"),
                     cp.NeighbourCollider(search="grid", label="collider"),
                     cp.LbfgsRelaxation(tol=1e-9, label="relax"),  # or FireRelaxation, NewtonRelaxation
                     cp.Hdf5Recorder("m5.h5")]
    scene.run_until(lambda s: s["punch"].done)

The same engine list as README.md and `compacta compact` (compaction.build_scene).
"""
from .recording import Recording, RecordingError, open  # noqa: A004 - compacta.open reads a recording
from .bed import Bed, random_loose_bed

try:
    import _compacta  # the compiled engine, built into build/python
except ImportError as _err:  # statistics and the recording reader work without it
    _compacta = None
    _import_error = _err
else:
    from _compacta import (CompactaError, ConvergenceError, InputError, Engine, HertzElastic,
                           StorakersPlastic, ElasticUnloading, PowerLaw, UnloadingLaw, threads, set_threads)
    from .engines import (PunchController, NeighbourCollider, NewtonRelaxation,
                          FireRelaxation, LbfgsRelaxation, GradientFlowRelaxation,
                          Hdf5Recorder, density, pressure)
    from .engines import IsotropicCompression, packing_fraction
    from .engines import PunchWithdrawal
    from .scene import Scene
    from . import packing, presets, periodic  # noqa: F401

__version__ = "0.1.0"


def require_engine():
    """Raise a clear error when the compiled module is missing."""
    if _compacta is None:
        raise ImportError(f"compacta's compiled module _compacta is not importable ({_import_error}); build it "
                          "with cmake and put build/python on PYTHONPATH (build/bin/compacta does this)")
