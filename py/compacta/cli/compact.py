"""`compacta compact`: deposit (cached) or load a bed, compact it in the die and record it."""
from __future__ import annotations

import sys

from .. import parameters, presets, validation
from ..compiled import engine_default, require_engine
from ..packing import validate
from ..steps import last_step
from .options import compaction_defaults, law_registry, shown as _shown

DEFAULT_N, DEFAULT_DIAMETER, DEFAULT_RADIUS = 1000, 5.4e-3, 220e-6  # the 6k die's aspect at 1000 spheres


def add_parser(sub):
    p = sub.add_parser("compact", help="compact a deposited bed in the die and record it",
                       description="A die compaction: deposit (cached) or load a bed, push the upper punch to "
                                   "the target density, print the compaction curve and write an HDF5 recording.")
    p.add_argument("--preset", choices=["6k", "20k", "40k"], help="the study's bed (overrides --n/--diameter/--radius)")
    p.add_argument("--bed", metavar="BED.h5", help="start from a bed file written by 'compacta deposit'")
    # --n, --diameter, --radius and --seed default to None, so that giving one with --bed or --preset (which name
    # the bed themselves) is refused rather than ignored; bed_options fills in the defaults shown here.
    p.add_argument("--n", type=int, help=f"number of spheres (default {DEFAULT_N})")
    p.add_argument("--diameter", type=float, help=f"die diameter D [m] (default {DEFAULT_DIAMETER:g})")
    p.add_argument("--radius", type=float, help=f"sphere radius R [m] (default {DEFAULT_RADIUS:g})")
    # Defaults are read from where they are written: the deposition's Params, law_from, CompactionSettings.
    settings, laws = compaction_defaults(), law_registry()
    seed = engine_default(lambda engine: engine.BallisticDeposition.Params().seed)
    p.add_argument("--seed", type=int, help="deposition seed" + _shown(seed) + " (with --preset: its seed)")
    # The laws and their parameters (one option per keyword) are the registry's, compacta.laws.
    p.add_argument("--law", choices=laws.names() if laws else None, default=laws.DEFAULT_LAW if laws else None,
                   help="contact law" + _shown(laws.DEFAULT_LAW if laws else None))
    for keyword, (default, text) in (laws.cli_options() if laws else {}).items():
        p.add_argument(f"--{keyword}", type=float, default=default, help=text + _shown(default))
    # The compaction settings: one option each, its default, range and help from the engines' C++ declaration
    # (compacta.settings.ENGINE_SETTINGS); rho_max is the punch's target_density with the study's default.
    if engine_default(lambda _: True):
        from ..settings import ENGINE_SETTINGS  # needs the compiled engine
        for name in ENGINE_SETTINGS:
            _add_setting_option(p, name)
    p.add_argument("--relaxation", choices=["fire", "lbfgs", "newton", "gradient_flow"],
                   default=settings.get("relaxation"),
                   help="static solver: L-BFGS, FIRE, Newton (FIRE finishes the solves it crawls through) or the "
                        "gradient-flow reference (slow); all stop at the same criterion. On the 6k bed to rho = 0.95 "
                        "FIRE takes 1.2x (m = 1) to 2.3x (m = 5) the CPU time of L-BFGS (studies/performance.md)"
                        + _shown(settings.get("relaxation")))
    p.add_argument("--threads", type=int, default=1,
                   help="threads of the energy evaluation (default 1); the run is the same bits for any number")
    p.add_argument("--die-curvature", action="store_true", help="concave die wall radius correction")
    p.add_argument("--out", default="compaction.h5", help="recording to write (default compaction.h5)")
    p.add_argument("--quiet", action="store_true", help="do not print the compaction curve")
    p.set_defaults(func=_compact)


def _add_setting_option(p, name: str) -> None:
    """The option of one engine setting: the declaration's type, range and help, CompactionSettings' default (the
    engine's own, but for rho_max, whose declared 0 means no target: a compaction takes the study's 0.85)."""
    from ..settings import CompactionSettings, setting_declaration  # needs the compiled engine
    parameters.add_cli_option(p, name, setting_declaration(name), default=getattr(CompactionSettings(), name),
                              doc="stop at this relative density" if name == "rho_max" else None)


def compaction_settings(args):
    """The CompactionSettings the parsed options name: every setting from the option of its name."""
    from ..settings import CompactionSettings  # needs the compiled engine
    return CompactionSettings(**{f: getattr(args, f) for f in CompactionSettings.__dataclass_fields__
                                 if hasattr(args, f)})


def bed_options(args) -> None:
    """ValueError when --n, --diameter, --radius (or --seed, with --bed) are given along with the --bed or
    --preset that names the bed; otherwise fills in their defaults."""
    given = [f"--{name}" for name in ("n", "diameter", "radius") if getattr(args, name) is not None]
    if args.bed and args.seed is not None:
        given.append("--seed")
    source = "--bed" if args.bed else "--preset" if args.preset else None
    if source and given:
        raise ValueError(f"{source} names the bed, so {', '.join(given)} cannot be given with it: "
                         f"{'the bed file holds its own N, D and R' if args.bed else 'the preset fixes N, D and R'}")
    for name, default in (("n", DEFAULT_N), ("diameter", DEFAULT_DIAMETER), ("radius", DEFAULT_RADIUS)):
        if getattr(args, name) is None:
            setattr(args, name, default)
    if args.seed is None:
        args.seed = engine_default(lambda engine: engine.BallisticDeposition.Params().seed)


def bed_for(args):
    """The bed a compact-like command names: a bed file, a preset or explicit N, D, R (cached)."""
    if args.bed:
        return presets.bed_file_load(args.bed)
    if args.preset:
        return presets.bed(args.preset, seed=args.seed)
    return presets.cached_deposit(args.n, args.diameter, args.radius, seed=args.seed)


def _compact(args) -> int:
    # Everything the run needs is checked before the bed is deposited or the output touched.
    if args.bed and args.preset:
        raise ValueError("give either --bed or --preset, not both: both name the bed")
    bed_options(args)
    if args.bed:
        validation.input_file(args.bed, "--bed")
    validation.output_path(args.out, "--out", inputs=[args.bed])
    validation.integer("--threads", args.threads, 1, 4096)
    if args.linear_solver == "cg" and args.relaxation != "newton":
        raise ValueError(f"--linear-solver cg is Newton's linear solver, and --relaxation {args.relaxation} solves no "
                         f"linear systems: give --relaxation newton, or leave --linear-solver out")
    if not args.bed and not args.preset:
        validate(args.n, args.diameter, args.radius, args.seed)
        validation.memory(args.n, args.diameter, args.radius)
        validation.law(args.law, args, radius=args.radius)
    _compacta = require_engine()
    from ..compaction import build_scene, law_from, run_compaction  # needs the engine
    from ..laws import values_from  # needs the engine
    bed = bed_for(args)
    validation.bed(bed, args.bed or "the deposited bed")
    validation.law(args.law, args, radius=bed.radius)
    law = law_from(args.law, **values_from(args.law, args))
    settings = compaction_settings(args)
    print(f"bed: N = {bed.n}, D = {bed.die_diameter:g} m, R = {bed.radius:g} m, rho0 = {bed.relative_density():.4f}; "
          f"law {law!r}")
    for warning in validation.compaction(settings, bed.relative_density()):
        print(warning, file=sys.stderr)
    if args.linear_solver == "cg":
        print("warning: --linear-solver cg is for experiments: a punch step takes thousands to tens of thousands "
              "of CG iterations, many times the time of the default cholmod", file=sys.stderr)
    scene = build_scene(bed, law, settings, out=args.out, parameters={"preset": args.preset or "custom"})
    _compacta.set_threads(args.threads)
    args.interrupt_note = (f": the recording {args.out} keeps every completed step; continue it with "
                           f"`compacta resume {args.out}`")
    summary = run_compaction(scene, echo=None if args.quiet else sys.stdout)
    final = summary["final"]
    print(f"done: {summary['steps']} steps ({_numbered(scene)}) in {summary['seconds']:.1f} s, "
          f"rho = {final['density']:.4f}, "
          f"sigma_up = {final['sigma_upper']:.4e} Pa; recording: {args.out}")
    print_overlap_warning(summary)
    return 0


def print_overlap_warning(summary) -> None:
    """After a run: a warning when its largest overlap left the range of the small-overlap contact laws."""
    warning = validation.overlap_warning(summary.get("max_overlap_ratio", 0.0), summary.get("max_overlap_density"))
    if warning:
        print(warning, file=sys.stderr)


def _numbered(scene) -> str:
    """How the steps of a finished run are numbered: from 0, as the curve, the recording and errors do."""
    return f"steps 0..{last_step(scene)}"


