"""`compacta run SCRIPT [ARGS...]`: run a Python scene script."""
from __future__ import annotations

import argparse
import os
import runpy
import sys

from .. import validation
from .errors import DEBUG_VARIABLE, ScriptError


def add_parser(sub):
    run = sub.add_parser("run", help="run a Python scene script")
    run.add_argument("scene", help="scene script, e.g. scenes/die_compaction.py")
    run.add_argument("scene_args", nargs=argparse.REMAINDER, help="arguments passed to the script")
    run.set_defaults(func=_run)


def _run(args) -> int:
    validation.input_file(args.scene, "scene script")
    validation.protect(args.scene, "the scene script being run")
    sys.argv = [args.scene, *args.scene_args]
    try:
        runpy.run_path(args.scene, run_name="__main__")
    except Exception as err:  # noqa: BLE001 - any error of the script is one line (KeyboardInterrupt passes)
        if os.environ.get(DEBUG_VARIABLE):
            raise
        raise ScriptError(args.scene, err) from None
    return 0
