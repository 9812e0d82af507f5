"""The campaign table: a TOML file naming beds, hardening exponents, seeds and settings (doc/campaign.md).

    [campaign]
    beds = ["6k", "20k", "40k"]          # presets (compacta.presets) or names defined under [bed.NAME]
    m = [1, 1.5, 2, 3]                   # Storakers hardening exponents
    seeds = [1]                          # deposition seeds
    kappa = 245e9                        # plastic stiffness [Pa]

    [compaction]                         # fields of compacta.compaction.CompactionSettings
    rho_max = 0.95

    [analysis]                           # keyword arguments of compacta.stats.analyze
    auto_states = 8

    [bed.tiny]                           # a custom bed: N spheres of radius R in a die of diameter D [m]
    n = 300
    die_diameter = 3.6e-3
    radius = 220e-6

    [[override]]                         # settings for the grid runs that match bed / m / seed
    bed = "40k"
    compaction = { max_iterations = 400000 }

    [[run]]                              # a run outside the grid, with its own settings
    bed = "tiny"
    m = 2
    compaction = { max_iterations = 1 }

The grid is beds x m x seeds; every run is a RunSpec whose settings are complete (defaults filled in), so its
identity (identity.py) does not depend on how the table spelled it.
"""
from __future__ import annotations

import dataclasses
import inspect
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..presets import PRESETS
from .. import validation
from ..packing import default_seed

CAMPAIGN_LAW = "storakers"  # the grid runs over its hardening exponent m (compacta.laws has its parameters)
CAMPAIGN_KEYS = {"beds", "m", "seeds", "kappa", "name"}
TOP_KEYS = {"campaign", "compaction", "analysis", "bed", "override", "run"}
BED_KEYS = {"n", "die_diameter", "radius"}
RUN_KEYS = {"bed", "m", "seed", "compaction", "analysis"}
OVERRIDE_KEYS = RUN_KEYS


class CampaignError(ValueError):
    """A campaign table or directory that cannot be used, with the reason."""


@dataclass
class RunSpec:
    """One compaction and its analysis: everything that decides its result."""

    bed: dict                 # name, n, die_diameter, radius, seed
    law: dict                 # name = CAMPAIGN_LAW, m, kappa (compaction.law_from(**law) builds it)
    compaction: dict          # every CompactionSettings field
    analysis: dict            # every keyword of stats.analyze that the table may set

    @property
    def m(self) -> float:
        return self.law["m"]

    def to_json(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_json(cls, data: dict) -> "RunSpec":
        return cls(**{k: data[k] for k in ("bed", "law", "compaction", "analysis")})


@dataclass
class Campaign:
    name: str
    runs: list = field(default_factory=list)      # RunSpec, grid order then [[run]] order
    source: str = ""                              # the TOML text, copied into the campaign directory


def compaction_defaults() -> dict:
    from ..compaction import CompactionSettings  # needs the compiled engine
    values = dataclasses.asdict(CompactionSettings())
    values["fields"] = list(values["fields"])
    return values


def analysis_defaults() -> dict:
    from ..analysis import analyze  # heavy: scipy
    return {name: p.default for name, p in inspect.signature(analyze).parameters.items()
            if p.default is not inspect.Parameter.empty}


def load(path) -> Campaign:
    """Parse and check a campaign table; CampaignError names the first problem."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise CampaignError(f"{path}: cannot read the campaign table ({err.strerror})") from None
    except UnicodeDecodeError as err:
        raise CampaignError(f"{path}: the campaign table is not UTF-8 text (byte {err.start}); TOML is UTF-8") \
            from None
    return parse(text, name=path.stem)


def parse(text: str, name: str = "campaign") -> Campaign:
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise CampaignError(f"campaign table is not valid TOML: {err}") from None
    _unknown(table, TOP_KEYS, "the table")
    head = table.get("campaign")
    if not isinstance(head, dict):
        raise CampaignError("the table needs a [campaign] section with beds and m")
    _unknown(head, CAMPAIGN_KEYS, "[campaign]")
    beds = _bed_definitions(table.get("bed", {}))
    bed_names = _list(head, "beds", str, "[campaign]")
    for b in bed_names:
        if b not in beds:
            raise CampaignError(f"[campaign] beds: unknown bed {b!r}; presets are {', '.join(PRESETS)}, "
                                f"custom beds are defined under [bed.NAME]")
    m_values = [_exponent(m, "[campaign] m") for m in _list(head, "m", (int, float), "[campaign]")]
    from ..laws import defaults  # needs the compiled engine
    seeds = _list(head, "seeds", int, "[campaign]") if "seeds" in head else [default_seed()]
    kappa = _positive(head["kappa"] if "kappa" in head else defaults(CAMPAIGN_LAW)["kappa"], "[campaign] kappa")
    compaction_base = compaction_defaults()
    analysis_base = analysis_defaults()
    compaction = _settings(table.get("compaction", {}), compaction_base, "[compaction]")
    analysis = _settings(table.get("analysis", {}), analysis_base, "[analysis]")
    overrides = [_entry(o, OVERRIDE_KEYS, f"[[override]] {k + 1}", compaction_base, analysis_base)
                 for k, o in enumerate(_tables(table.get("override", []), "override"))]

    def make(bed_name, m, seed, extra_compaction=None, extra_analysis=None):
        comp = {**compaction_base, **compaction}
        ana = {**analysis_base, **analysis}
        if extra_compaction is None:            # a grid run: the overrides that match it apply
            for o in overrides:
                if all(o.get(key, value) == value for key, value in (("bed", bed_name), ("m", m), ("seed", seed))):
                    comp.update(o.get("compaction", {}))
                    ana.update(o.get("analysis", {}))
        else:
            comp.update(extra_compaction)
            ana.update(extra_analysis or {})
        comp["fields"] = list(comp["fields"])
        return RunSpec(bed={"name": bed_name, **beds[bed_name], "seed": seed},
                       law={"name": CAMPAIGN_LAW, "m": float(m), "kappa": kappa},
                       compaction=comp, analysis=ana)

    runs = [make(b, m, s) for b in bed_names for m in m_values for s in seeds]
    for k, extra in enumerate(_tables(table.get("run", []), "run")):
        entry = _entry(extra, RUN_KEYS, f"[[run]] {k + 1}", compaction_base, analysis_base)
        for key in ("bed", "m"):
            if key not in entry:
                raise CampaignError(f"[[run]] {k + 1} needs '{key}'")
        if entry["bed"] not in beds:
            raise CampaignError(f"[[run]] {k + 1}: unknown bed {entry['bed']!r}")
        runs.append(make(entry["bed"], entry["m"], entry.get("seed", seeds[0]),
                         entry.get("compaction", {}), entry.get("analysis", {})))
    if not runs:
        raise CampaignError("the campaign has no runs: give [campaign] beds and m, or [[run]] tables")
    for spec in runs:
        _check_ranges(spec)
    return Campaign(name=str(head.get("name", name)), runs=runs, source=text)


def compaction_settings(spec: RunSpec):
    """The run's CompactionSettings (its fields as the tuple the settings hold)."""
    from ..compaction import CompactionSettings  # needs the compiled engine
    values = dict(spec.compaction)
    values["fields"] = tuple(values["fields"])
    return CompactionSettings(**values)


def _check_ranges(spec: RunSpec) -> None:
    """The run's settings through the checks `compacta compact` and `compacta analyze` make
    (compacta.validation), so a value out of range stops the table rather than failing on the workers. The
    checks against the bed's initial density wait for the bed (the worker makes them)."""
    where = f"run {spec.bed['name']} m={spec.law['m']:g} seed={spec.bed['seed']}"
    try:
        validation.compaction(compaction_settings(spec), None, lambda key: f"[compaction] {key}")
        a = spec.analysis
        validation.analysis_settings(a["eps_tol"], a["gap_in_radii"], a["bins"], a["cutoff"],
                                     lambda key: f"[analysis] {key}")
    except ValueError as err:
        raise CampaignError(f"{where}: {err}") from None


def restrict(campaign: Campaign, beds=None, m=None) -> Campaign:
    """The campaign's runs on these beds and at these exponents only (None: all of them), identities unchanged;
    CampaignError naming a bed or an exponent that has no runs."""
    runs = campaign.runs
    if beds:
        names = {r.bed["name"] for r in runs}
        unknown = sorted(set(beds) - names)
        if unknown:
            raise CampaignError(f"bed(s) {', '.join(unknown)} have no runs in campaign {campaign.name!r} "
                                f"(its beds: {', '.join(sorted(names))})")
        runs = [r for r in runs if selects(r.bed["name"], r.m, r.bed["seed"], beds=beds)]
    if m:
        exponents = {float(r.m) for r in runs}
        unknown = sorted(set(float(v) for v in m) - exponents)
        if unknown:
            raise CampaignError(f"m = {', '.join(f'{v:g}' for v in unknown)} has no runs in campaign "
                                f"{campaign.name!r}{' on these beds' if beds else ''} (its m: "
                                f"{', '.join(f'{v:g}' for v in sorted(exponents))})")
        runs = [r for r in runs if selects(r.bed["name"], r.m, r.bed["seed"], exponents=m)]
    return Campaign(name=campaign.name, runs=runs, source=campaign.source)


def selects(bed: str, m: float, seed: int, beds=None, exponents=None, seeds=None) -> bool:
    """Whether a run of this bed, m and seed is among the beds, exponents and seeds asked for (None or empty:
    any). `campaign run --beds/--m` and `campaign note` select runs with it."""
    return ((not beds or bed in set(beds)) and (not exponents or float(m) in {float(v) for v in exponents})
            and (not seeds or int(seed) in {int(v) for v in seeds}))


def _bed_definitions(custom) -> dict:
    beds = {name: dict(values) for name, values in PRESETS.items()}
    if not isinstance(custom, dict):
        raise CampaignError("[bed] must be tables [bed.NAME] with n, die_diameter, radius")
    for name, values in custom.items():
        where = f"[bed.{name}]"
        if name in PRESETS:
            raise CampaignError(f"{where}: {name!r} is a preset name; give the custom bed another name")
        if not isinstance(values, dict):
            raise CampaignError(f"{where} must be a table with n, die_diameter, radius")
        _unknown(values, BED_KEYS, where)
        missing = BED_KEYS - set(values)
        if missing:
            raise CampaignError(f"{where} lacks {', '.join(sorted(missing))}")
        n = values["n"]
        if not isinstance(n, int) or isinstance(n, bool) or n < 1:
            raise CampaignError(f"{where} n must be a positive integer, got {n!r}")
        beds[name] = {"n": n, "die_diameter": _positive(values["die_diameter"], f"{where} die_diameter"),
                      "radius": _positive(values["radius"], f"{where} radius")}
    return beds


def _entry(entry, keys, where, compaction_base, analysis_base) -> dict:
    _unknown(entry, keys, where)
    out = dict(entry)
    if "m" in out:
        out["m"] = _exponent(out["m"], f"{where} m")
    if "seed" in out and (not isinstance(out["seed"], int) or isinstance(out["seed"], bool)):
        raise CampaignError(f"{where} seed must be an integer, got {out['seed']!r}")
    if "compaction" in out:
        out["compaction"] = _settings(out["compaction"], compaction_base, f"{where} compaction")
    if "analysis" in out:
        out["analysis"] = _settings(out["analysis"], analysis_base, f"{where} analysis")
    return out


def _settings(values, defaults, where) -> dict:
    """Settings checked against the keys and the kinds of the code's defaults (a number where the default is
    a number, ...), so a wrong value stops the table here rather than failing every run on the workers."""
    if not isinstance(values, dict):
        raise CampaignError(f"{where} must be a table")
    _unknown(values, set(defaults), where)
    for key, value in values.items():
        default = defaults[key]
        if isinstance(default, bool):
            ok = isinstance(value, bool)
        elif isinstance(default, (int, float)):
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            ok = ok and (isinstance(value, int) or not isinstance(default, int))
        elif isinstance(default, str):
            ok = isinstance(value, str) or (key == "states" and isinstance(value, list))
        elif isinstance(default, (list, tuple)):
            ok = isinstance(value, list)
        else:                              # None: the code picks a value (e.g. max_iterations)
            ok = isinstance(value, (int, float, str)) and not isinstance(value, bool)
        if not ok:
            raise CampaignError(f"{where} {key} = {value!r}: expected a value like the default {default!r}")
    return dict(values)


def _unknown(values: dict, known: set, where: str) -> None:
    extra = sorted(set(values) - set(known))
    if extra:
        raise CampaignError(f"{where}: unknown key(s) {', '.join(extra)}; known: {', '.join(sorted(known))}")


def _tables(value, key):
    if isinstance(value, dict):
        value = [value]
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise CampaignError(f"[[{key}]] entries must be tables")
    return value


def _list(values, key, kind, where) -> list:
    if key not in values:
        raise CampaignError(f"{where} needs '{key}'")
    items = values[key]
    if not isinstance(items, list) or not items:
        raise CampaignError(f"{where} {key} must be a non-empty list, got {items!r}")
    for item in items:
        if not isinstance(item, kind) or isinstance(item, bool):
            raise CampaignError(f"{where} {key}: {item!r} is not a {getattr(kind, '__name__', 'number')}")
    if len(set(items)) != len(items):
        raise CampaignError(f"{where} {key} lists a value twice: {items}")
    return list(items)


def _exponent(m, where) -> float:
    if not isinstance(m, (int, float)) or isinstance(m, bool) or not math.isfinite(m) or m < 1:
        raise CampaignError(f"{where}: hardening exponents are numbers >= 1, got {m!r}")
    return float(m)


def _positive(value, where) -> float:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value) or value <= 0:
        raise CampaignError(f"{where} must be a positive number, got {value!r}")
    return float(value)
