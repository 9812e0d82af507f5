"""The text a Scene, a Recording or a State shows when printed (or evaluated in IPython).

>>> import compacta
>>> bed = compacta.random_loose_bed(40, 3e-3, 2.2e-4, seed=1, density=0.2)
>>> scene = compacta.Scene.die(bed, compacta.StorakersPlastic(kappa=245e9, m=5))
>>> scene.engines = [compacta.PunchController(strain_increment=2e-2, until=compacta.density(0.5), label="punch"),
...                  compacta.NeighbourCollider(search="grid", label="collider"),
...                  compacta.LbfgsRelaxation(tol=1e-9, label="relax")]
>>> scene["punch"].done                    # engines are found by their label
False
>>> steps = scene.run_until(lambda s: s["punch"].done)
>>> print(scene)                           # doctest: +ELLIPSIS
Scene after step ...: N = 40, R = 0.00022 m, law StorakersPlastic(...)
  walls: lower_punch plane z = 0 m; upper_punch plane z = 0.000504794 m; die cylinder R = 0.0015 m
  engines:
    punch PunchController (strain increment 0.02, target rho 0.5, done)
    collider NeighbourCollider (search grid)
    relax LbfgsRelaxation (tol 1e-09)
  rho = 0.5000, sigma_up = ... Pa, sigma_low = ... Pa, die pressure = ... Pa
  contacts: ... pair (... non-zero), ... wall (... non-zero); bulk Z = ..., rattlers ...
>>> print(compacta.Scene())                 # an empty scene (no law yet) prints too
Scene before its first step: N = 0, R = -, law none set
  walls: none
  engines: none
  (no die measures)
  contacts: 0 pair (0 non-zero), 0 wall (0 non-zero); bulk Z = n/a (no bulk particles), rattlers 0
>>> s = scene.state()                      # the same views as a recorded state
>>> len(s.pairs) == len(scene.pair_contacts()["i"])
True
"""
from __future__ import annotations

import numpy as np

from .state import state_of_scene
from .text import contacts_line as _contacts_line, measures_line as _measures_line, number as _g
from .text import state_summary  # noqa: F401 - compacta.inspection.summary.state_summary

ENGINE_STATE = (("strain_increment", "strain increment"), ("strain", "strain"), ("step", "step"),
                ("search", "search"), ("target_density", "target rho"), ("target_pressure", "target sigma"),
                ("tol", "tol"), ("path", "file"), ("records", "records"))


def _engine_line(engine) -> str:
    parts = []
    for attribute, name in ENGINE_STATE:
        try:
            value = getattr(engine, attribute)
        except Exception:  # noqa: BLE001 - an engine property may need a scene; leave it out
            continue
        if callable(value) or value in (None, "") or (isinstance(value, float) and value == 0.0):
            continue
        parts.append(f"{name} {_g(value) if isinstance(value, float) else value}")
    if getattr(engine, "done", False) is True:
        parts.append("done")
    label = f"{engine.label} " if engine.label else ""
    return f"{label}{engine.type_name}" + (f" ({', '.join(parts)})" if parts else "")


def _wall_line(wall) -> str:
    if wall["kind"] == "cylinder":
        return f"{wall['name']} cylinder R = {_g(wall['radius'])} m"
    point, normal = wall["point"], wall["normal"]
    if tuple(normal[:2]) == (0.0, 0.0):
        return f"{wall['name']} plane z = {_g(point[2])} m"
    return f"{wall['name']} plane through {tuple(map(float, point))} normal {tuple(map(float, normal))}"


def scene_summary(scene) -> str:
    state = state_of_scene(scene)
    radius = f"{_g(float(state.radii.mean()))} m" if state.n else "-"
    law = repr(scene.law) if getattr(scene, "law", None) is not None else "none set"
    engines = "".join(f"\n    {_engine_line(e)}" for e in scene.engines) or " none"
    walls = "; ".join(_wall_line(w) for w in scene.walls) or "none"
    when = f"after step {scene.step - 1}" if scene.step > 0 else "before its first step"  # steps count from 0
    return "\n".join([f"Scene {when}: N = {state.n}, R = {radius}, law {law}",
                      f"  walls: {walls}", f"  engines:{engines}", _measures_line(state),
                      _contacts_line(state)])


def _range(values, fmt) -> str:
    values = np.asarray(values, float)
    if values.size == 0:
        return "-"
    return f"{format(values[0], fmt)} -> {format(values[-1], fmt)}"


def recording_summary(rec) -> str:
    n = len(rec)
    p = rec.parameters
    from ..laws import recorded_values  # needs the compiled engine, which the rest of the summary does not
    law = p.get("law", "?")
    values = recorded_values(p)
    if values:
        law += " (" + ", ".join(f"{k} = {_g(np.nan if v is None else v)}{' ' + u if u else ''}"
                                for k, v, u in values) + ")"
    radius = f"{_g(float(rec.radii.mean()))} m" if rec.n_particles else "-"
    steps = f"steps {int(rec.steps[0])}..{int(rec.steps[-1])}" if len(rec.steps) else "no steps"
    walls = ", ".join(f"{name} ({kind})" for name, kind in zip(rec.wall_names, rec.wall_kinds)) or "none"
    lines = [f"Recording {rec.path}: {n} records ({steps}), N = {rec.n_particles}, R = {radius}",
             f"  law {law}; die radius {_g(float(p.get('die_radius', 0.0)))} m; walls: {walls}",
             f"  fields: {', '.join(rec.fields)}"]
    obs = rec.observables
    if "density" in obs:
        line = f"  rho {_range(obs['density'], '.4f')}"
        if "density" in obs and len(obs["density"]):
            densest = int(np.argmax(obs["density"]))
            if densest < len(obs["density"]) - 1:      # the run unloaded after its densest record (springback)
                line += f" (densest {obs['density'][densest]:.4f} at record {densest})"
        if "sigma_upper" in obs:
            line += f", sigma_up {_range(obs['sigma_upper'], '.4g')} Pa"
            if len(obs["sigma_upper"]):
                peak = int(np.argmax(obs["sigma_upper"]))
                if 0 < peak < len(obs["sigma_upper"]) - 1:   # a peak inside the run: the end values hide it
                    line += f", peak {obs['sigma_upper'][peak]:.4g} Pa at record {peak}"
        if "jammed" in obs and np.any(obs["jammed"] > 0.5):
            first = int(np.argmax(obs["jammed"] > 0.5))
            line += f"; jammed from record {first} (rho {obs['density'][first]:.4f})"
        lines.append(line)
    if n and rec.has("contacts") and rec.has("walls"):
        try:
            last = rec[n - 1]
        except ValueError as err:
            lines.append(f"  last record: {err}")
        else:
            lines.append(f"  last record (step {last.step}):" + _contacts_line(last)[len("  contacts:"):])
    lines.append("  rec[k] (or rec.at(rho=...)) is a State: .particles, .pairs, .walls, .bulk, .rattlers, .strong")
    return "\n".join(lines)
