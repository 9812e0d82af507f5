"""What the one C++ declaration of an engine's parameters gives Python.

Every engine's Params struct declares each field once in C++: its name, type, default (the member initializer),
range or choices, and a one-line doc (core/Parameters.hpp). The bindings publish that declaration as
<Engine>.Params.declaration(). From it this module derives the engine classes' keywords and docstrings, the
command-line options and their help, and the reading back of a recording's /parameters (compacta.settings
writes them), so that none of them repeats a default or a range."""
from __future__ import annotations

import argparse
import math


def declaration(engine_class) -> list[dict]:
    """The declared fields of an engine class's Params, in declaration order: dicts with name, type ('float',
    'int', 'bool' or 'str'), optional (None allowed: automatic), default, doc, and low, high, low_open,
    high_open (a number's range) or choices (a text's)."""
    return engine_class.Params.declaration()


def field(engine_class, name: str) -> dict:
    """One declared field of an engine class; KeyError naming the class's fields if it has none of that name."""
    for entry in declaration(engine_class):
        if entry["name"] == name:
            return entry
    raise KeyError(f"{engine_class.__name__} has no parameter {name!r}; parameters: {', '.join(names(engine_class))}")


def names(engine_class) -> list[str]:
    """The keyword parameters of an engine class: its declared fields, in declaration order."""
    return [entry["name"] for entry in declaration(engine_class)]


def build(engine_class, given: dict):
    """engine_class.Params with each keyword given set on the field of that name, the declared defaults for the
    rest. An unknown keyword is a TypeError that lists the known ones; a wrong type is a TypeError and a value
    out of range a compacta.InputError (a ValueError), each naming the field (raised by the binding)."""
    params = engine_class.Params()
    known = names(engine_class)
    for key, value in given.items():
        if key not in known:
            raise TypeError(f"{engine_class.__name__}: unknown parameter {key!r}; "
                            f"parameters: {', '.join(known)}, label")
        setattr(params, key, value)
    return params


def range_text(entry: dict) -> str:
    """A declared field's range or choices as a reader writes them: "(0, 1)", ">= 1", "'grid' or 'cg'"; "" for a
    flag."""
    if "choices" in entry:
        quoted = [f"'{c}'" for c in entry["choices"]]
        return ", ".join(quoted[:-1]) + (" or " if len(quoted) > 1 else "") + quoted[-1]
    if entry["type"] == "bool":
        return ""
    low, high = entry["low"], entry["high"]
    if math.isfinite(low) and math.isfinite(high):
        return f"{'(' if entry['low_open'] else '['}{low:g}, {high:g}{')' if entry['high_open'] else ']'}"
    if math.isfinite(low):
        return f"{'>' if entry['low_open'] else '>='} {low:g}"
    if math.isfinite(high):
        return f"{'<' if entry['high_open'] else '<='} {high:g}"
    return "finite"


def contains(entry: dict, value) -> bool:
    """Whether a number lies in a declared field's range (as the C++ check decides: NaN and inf lie in none)."""
    if not math.isfinite(value):
        return False
    low_ok = value > entry["low"] if entry["low_open"] else value >= entry["low"]
    high_ok = value < entry["high"] if entry["high_open"] else value <= entry["high"]
    return low_ok and high_ok


def _shown(value) -> str:
    return "None" if value is None else f"{value:g}" if isinstance(value, float) else repr(value)


def _rst(text: str) -> str:
    """Plain text safe in reStructuredText (the API reference renders the docstrings): |r| is no substitution."""
    return text.replace("|", "\\|")


def docstring(engine_class) -> str:
    """The parameter list of an engine class's docstring, one line per declared field."""
    lines = ["Parameters (keywords; the defaults and ranges are the C++ declaration's):"]
    for entry in declaration(engine_class):
        limits = range_text(entry)
        lines.append(f"    {entry['name']} ({entry['type']}{', or None' if entry['optional'] else ''}; default "
                     f"{_shown(entry['default'])}{'; ' + limits if limits else ''}): {_rst(entry['doc'])}")
    return "\n".join(lines)


def cli_option(name: str) -> str:
    """A field's command-line option: jamming_span -> --jamming-span."""
    return "--" + name.replace("_", "-")


def add_cli_option(parser: argparse.ArgumentParser, name: str, entry: dict, *, default=None, doc=None) -> None:
    """The command-line option --<name> of a declared field (entry), its type, choices, default and help from
    the declaration (default and doc may replace the declared ones: a command's own default, e.g. a density
    target a compaction needs). A flag whose default is True becomes --no-<name>, one whose default is False
    --<name>; the parsed value lands in args.<name> either way."""
    default = entry["default"] if default is None else default
    help_text = (entry["doc"] if doc is None else doc).replace("%", "%%")
    option = cli_option(name)
    if entry["type"] == "bool":
        if default:
            parser.add_argument("--no-" + option[2:], dest=name, action="store_false",
                                help=f"turn off, which is on by default: {help_text}")
        else:
            parser.add_argument(option, dest=name, action="store_true", help=help_text)
        return
    kind = {"float": float, "int": int, "str": str}[entry["type"]]
    limits = "" if "choices" in entry else range_text(entry)
    shown = "automatic" if default is None else _shown(default)
    parser.add_argument(option, dest=name, type=kind, default=default, choices=entry.get("choices"),
                        help=f"{help_text} (default {shown}" + (f"; {limits}" if limits else "") + ")")


def from_recorded(entry: dict, value):
    """A recording's /parameters attribute (a number, or a text) as the declared field's type."""
    if entry["type"] == "bool":
        return bool(float(value))
    if entry["type"] == "int":
        return int(float(value))
    if entry["type"] == "float":
        return float(value)
    return value.decode() if isinstance(value, bytes) else str(value)
