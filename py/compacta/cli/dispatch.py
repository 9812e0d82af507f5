"""The top-level `compacta` parser, which registers every subcommand, and the run of the one asked for:
every failure a user can cause ends in one line on stderr and a non-zero exit."""
from __future__ import annotations

import argparse
import os
import signal
import sys

from . import analyze, campaign, compact, deposit, export, render, resume, run, view
from .errors import DEBUG_VARIABLE, ScriptError
from .options import Parser

DESCRIPTION = "The compacta command line: run a scene script, deposit a bed, compact a die, analyze a recording."
# In the order `compacta --help` lists them.
COMMANDS = (run, compact, resume, deposit, analyze, export, render, view, campaign)


def main(argv=None) -> int:
    stop_on_signals()
    try:  # building the parser imports most of compacta: an interrupt can land here too
        args = _parser().parse_args(argv)
    except KeyboardInterrupt as stop:
        return _interrupted("compacta", stop)
    return _guarded(args)


def _parser() -> argparse.ArgumentParser:
    parser = Parser(prog="compacta", description=DESCRIPTION)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def stop_on_signals():
    """SIGTERM and SIGHUP end a run as Ctrl-C does: KeyboardInterrupt(signal number), one line, no traceback."""

    def stop(signum, _frame):
        raise KeyboardInterrupt(signum)
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), stop)


def _guarded(args) -> int:
    """Runs the command; every failure a user can cause ends in one line on stderr and a non-zero exit."""
    command = f"compacta {args.command}"
    if os.environ.get(DEBUG_VARIABLE):  # a developer's view: every failure with its traceback
        return args.func(args) or 0
    try:
        return args.func(args) or 0
    except KeyboardInterrupt as stop:
        return _interrupted(command, stop, getattr(args, "interrupt_note", ""))
    except ScriptError as err:
        print(f"{command}: error: {err}", file=sys.stderr)
        return 1
    except MemoryError:
        print(f"{command}: error: out of memory; use a smaller bed (--n, --diameter, --radius)", file=sys.stderr)
        return 1
    except (ValueError, OSError, ArithmeticError) as err:  # bad input: a clear message, not a traceback
        print(f"{command}: error: {_one_line(err)}", file=sys.stderr)
        return 2
    except RuntimeError as err:  # compacta.CompactaError, ConvergenceError (step and residual in the text)
        hint = ""
        if type(err).__name__ == "ConvergenceError" and getattr(args, "out", None):
            hint = f"; the recording {args.out} keeps the completed steps"
        print(f"{command}: error: {_one_line(err)}{hint}", file=sys.stderr)
        return 1


def _interrupted(command: str, stop: KeyboardInterrupt, note: str = "") -> int:
    """One line for an interrupt (KeyboardInterrupt(signal number) from stop_on_signals, or Ctrl-C)."""
    signum = stop.args[0] if stop.args and isinstance(stop.args[0], int) else signal.SIGINT
    print(f"{command}: interrupted by {signal.Signals(signum).name}{note}", file=sys.stderr)
    return 128 + int(signum)


def _one_line(err) -> str:
    text = " ".join(str(err).split())
    return text if text else type(err).__name__
