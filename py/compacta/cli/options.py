"""What the subcommands' parsers share: the parser class, the defaults read from the compiled engine, the
help text of a default, and the registration of a subcommand that also runs alone."""
from __future__ import annotations

import argparse
import dataclasses
import re
import sys

from ..compiled import _compacta


# argparse takes "-3e-3" or "-inf" for an option (its own pattern knows only -3 and -.003), and then says
# "expected one argument": with this pattern such values reach the option, whose check names the problem.
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)(e[-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)


class Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER


def compaction_defaults() -> dict:
    """The fields of CompactionSettings() (empty without the compiled module)."""
    if _compacta is None:
        return {}
    from ..compaction import CompactionSettings  # optional: needs the compiled engine
    return dataclasses.asdict(CompactionSettings())


def law_registry():
    """compacta.laws, the registry of contact laws (None without the compiled module)."""
    if _compacta is None:
        return None
    from .. import laws  # optional: needs the compiled engine
    return laws


def shown(default) -> str:
    if default is None:
        return ""
    return f" (default {default:g})" if isinstance(default, float) else f" (default {default})"


def add_command(subparsers, name: str, help: str, doc: str, configure):
    """Registers subcommand `name` (help line `help`, description the first line of its module's `doc`),
    its options added by configure(parser)."""
    return configure(subparsers.add_parser(name, help=help, description=doc.splitlines()[0]))


def recording_command(subparsers, name: str, help: str, description: str, recording_help: str = "RUN.h5"):
    """Registers subcommand `name`, whose first argument is the recording it reads; returns its parser."""
    parser = subparsers.add_parser(name, help=help, description=description)
    parser.add_argument("recording", help=recording_help)
    return parser


def run_alone(prog: str, configure, main) -> None:
    """`python -m compacta.cli.<command>`: the subcommand's parser on its own, and main's exit status."""
    sys.exit(main(configure(argparse.ArgumentParser(prog=prog)).parse_args()))
