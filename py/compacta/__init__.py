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
from .version import __version__  # noqa: F401

from .compiled import _compacta, require_engine  # noqa: F401 - compacta._compacta, compacta.require_engine

if _compacta is not None:  # statistics and the recording reader work without the compiled engine (but for a
    # recording's contact law, compacta.laws)
    from _compacta import (CompactaError, ConvergenceError, InputError, Engine, ElasticUnloading, PowerLaw,
                           UnloadingLaw, threads, set_threads)
    from . import laws
    globals().update({law.__name__: law for law in laws.classes()})  # every registered law: HertzElastic, ...
    from .engines import (PunchController, NeighbourCollider, NewtonRelaxation,
                          FireRelaxation, LbfgsRelaxation, GradientFlowRelaxation,
                          Hdf5Recorder, density, pressure)
    from .engines import IsotropicCompression, packing_fraction
    from .engines import PunchWithdrawal
    from .scene import Scene
    from . import packing, presets, periodic  # noqa: F401

