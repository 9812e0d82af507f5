"""The contact laws by name: one registry for every place that names a law by a string.

It is built from the compiled module's registration (``_compacta.contact_laws()``, pkg/contact/ContactLaws.hpp),
so a law registered there is known here with its parameters, defaults, ranges and recording attributes:
`compaction.law_from`, the `--law` choices and law options of `compacta compact`, `validation.law`, a
recording's law (`compacta resume`, the analysis' hardening exponent, the inspection summary) and the campaign
workers go through it::

    law = laws.make("storakers", kappa=245e9, m=5)        # compacta.StorakersPlastic(kappa=..., m=...)
    laws.defaults("hertz")                               # {'E': 1e10, 'nu': 0.3}
    laws.from_parameters(recording.parameters, path)     # the law a recording was made with
"""
from __future__ import annotations

from .compiled import require_engine

_compacta = require_engine()  # this module needs the compiled engine

DEFAULT_LAW = "storakers"  # what `compacta compact` uses without --law: the study's plastic law

LAWS = {d["name"]: d for d in _compacta.contact_laws()}  # name -> description, in registration order
# Forces are proportional to a stiffness; times (2R)^power, where power depends on its unit, it is a force
# (validation.stiffness checks that force against double precision's range).
STIFFNESS_LENGTH_POWER = {"Pa": 2, "N/m": 1}


def names() -> list:
    return list(LAWS)


def describe(name: str) -> dict:
    """The description of the law `name`; a ValueError names an unknown one and the known ones."""
    if name not in LAWS:
        raise ValueError(f"unknown contact law {name!r}: choose {_choices()}")
    return LAWS[name]


def _choices() -> str:
    return ", ".join(repr(n) for n in LAWS)


def law_class(name: str):
    return getattr(_compacta, describe(name)["class"])


def classes() -> tuple:
    """The Python class of every registered law (compacta exports each under its name)."""
    return tuple(law_class(name) for name in LAWS)


def parameters(name: str) -> list:
    """The declared parameters of a law: dicts of keyword, attribute, doc, unit, default, range, stiffness."""
    return describe(name)["parameters"]


def defaults(name: str) -> dict:
    """keyword -> default of the law's parameters."""
    return {p["keyword"]: p["default"] for p in parameters(name)}


def make(name: str, **values):
    """The law `name` with these parameters (the declared defaults for those left out); a ValueError names an
    unknown law, a TypeError a keyword the law does not declare."""
    cls = law_class(name)
    known = set(defaults(name)) | ({"unloading"} if describe(name)["unloading"] is not None else set())
    unknown = sorted(set(values) - known)
    if unknown:
        raise TypeError(f"the {name!r} law has no parameter {unknown[0]!r} (its parameters: "
                        f"{', '.join(sorted(known))})")
    return cls(**values)


def name_of(law) -> str:
    """The registry name of a law object ("hertz" for a HertzElastic)."""
    if not isinstance(law, classes()):
        raise TypeError(f"law must be a contact law ({', '.join(c.__name__ for c in classes())}), got {law!r}")
    return type(law).name


def check_options() -> None:
    """A keyword two laws share is one `compacta compact` option: its default and unit must agree."""
    seen = {}
    for name in LAWS:
        for p in parameters(name):
            other = seen.setdefault(p["keyword"], (name, p))
            if (other[1]["default"], other[1]["unit"]) != (p["default"], p["unit"]):
                raise RuntimeError(f"laws {other[0]!r} and {name!r} both declare {p['keyword']!r} with different "
                                   f"defaults or units: one --{p['keyword']} option cannot serve both")


def cli_options() -> dict:
    """keyword -> (default, help) of every law parameter, for `compacta compact --KEYWORD`."""
    check_options()
    options = {}
    for name in LAWS:
        for p in parameters(name):
            unit = f" [{p['unit']}]" if p["unit"] else ""
            default, text = options.get(p["keyword"], (p["default"], ""))
            text = (text + "; " if text else "") + f"{describe(name)['class']}: {p['doc']}{unit}"
            options[p["keyword"]] = (default, text)
    return options


def values_from(name: str, source) -> dict:
    """keyword -> value of the law's parameters, read as attributes of `source` (parsed CLI arguments)."""
    return {p["keyword"]: getattr(source, p["keyword"]) for p in parameters(name)}


def from_parameters(recorded: dict, where: str = "recording parameters", error=ValueError):
    """The law a recording's /parameters describe (its law and each declared parameter's attribute, with the
    unloading's when /parameters@unloading is set); `error` (a ValueError; the readers give RecordingError)
    names what is missing or unknown."""
    name = recorded.get("law")
    if name is None:
        raise error(f"{where}: /parameters lack 'law', so the contact law is unknown")
    name = name.decode() if isinstance(name, bytes) else str(name)
    if name not in LAWS:
        raise error(f"{where}: /parameters@law must be one of {_choices()}, got {name!r}")
    law = describe(name)

    def read(params) -> dict:
        missing = [p["attribute"] for p in params if p["attribute"] not in recorded]
        if missing:
            raise error(f"{where}: /parameters lack {missing[0]!r} (the {name!r} law's "
                                   f"{next(p['doc'] for p in params if p['attribute'] == missing[0])})")
        bad = [p["attribute"] for p in params if isinstance(recorded[p["attribute"]], (str, bytes, bool))
               or not isinstance(recorded[p["attribute"]], (int, float))]
        if bad:
            raise error(f"{where}: /parameters@{bad[0]} is {recorded[bad[0]]!r}, not a number")
        return {p["keyword"]: float(recorded[p["attribute"]]) for p in params}

    values = read(law["parameters"])
    if "unloading" in recorded:
        if law["unloading"] is None:
            raise error(f"{where}: /parameters@unloading is set but the {name!r} law has no unloading")
        values["unloading"] = _compacta.ElasticUnloading(**read(law["unloading"]))
    return law_class(name)(**values)


def recorded_values(recorded: dict) -> list:
    """(keyword, value or None, unit) of each parameter of the recorded law, for display; [] when the law is
    missing or unknown."""
    law = LAWS.get(recorded.get("law"))
    if law is None:
        return []
    return [(p["keyword"], float(recorded[p["attribute"]]) if p["attribute"] in recorded else None, p["unit"])
            for p in law["parameters"]]
