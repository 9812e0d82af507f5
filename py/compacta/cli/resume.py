"""`compacta resume`: continue a compaction recorded by `compacta compact` from its last complete record."""
from __future__ import annotations

import sys

from .. import validation
from ..steps import last_step
from .compact import print_overlap_warning


def add_parser(sub):
    p = sub.add_parser("resume", help="continue a killed (or finished) 'compacta compact' run from its recording",
                       description="Continue a compaction from the last complete record of its recording, with "
                                   "the settings it was made with, on the path the uninterrupted run would have "
                                   "taken. The records continue in the same file (or in --out). Resume only a "
                                   "run whose process has ended.")
    p.add_argument("recording", help="recording written by 'compacta compact'")
    p.add_argument("--out", help="write the continued recording here instead (the input is left as it is)")
    p.add_argument("--rho-max", type=float, help="a new target density (default: the recorded run's)")
    p.add_argument("--max-iterations", type=int,
                   help="solver iterations per step before it fails (default: the recorded run's)")
    p.add_argument("--quiet", action="store_true", help="do not print the compaction curve")
    p.set_defaults(func=_resume)


def _resume(args) -> int:
    validation.input_file(args.recording, "recording")
    if args.out is not None:
        validation.output_path(args.out, "--out", inputs=[args.recording])
    if args.rho_max is not None:  # the range of compact's --rho-max: the punch's declared target_density
        from ..settings import setting_declaration  # needs the compiled engine
        validation.declared("--rho-max", args.rho_max, setting_declaration("rho_max"))
    if args.max_iterations is not None:
        validation.integer("--max-iterations", args.max_iterations, 1, validation.MAX_ITERATIONS)
    from ..compaction import run_compaction  # needs the compiled engine
    from ..resume import resume_scene  # needs the compiled engine
    scene = resume_scene(args.recording, out=args.out, rho_max=args.rho_max, max_iterations=args.max_iterations)
    out = args.out or args.recording
    args.interrupt_note = (f": the recording {out} keeps every completed step; continue it with "
                           f"`compacta resume {out}`")
    m = scene.measure()
    print(f"resumed {args.recording} after step {last_step(scene)} at rho = {m['density']:.4f}; recording: {out}")
    summary = run_compaction(scene, echo=None if args.quiet else sys.stdout)
    final = summary["final"]
    print(f"done: {summary['steps']} more steps in {summary['seconds']:.1f} s, rho = {final['density']:.4f}, "
          f"sigma_up = {final['sigma_upper']:.4e} Pa; recording: {out}")
    print_overlap_warning(summary)
    return 0
