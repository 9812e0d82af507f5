"""Shared by the tests that compare recordings: a recording's records as comparable values (a path reproduced
bit for bit). The launcher of the build under test is conftest.py's `launcher` fixture."""
import compacta


def comparable_records(path) -> list:
    """Every record: its step, positions, pair and wall forces (as bytes), and every observable but the
    timings and the collider's rebuilds (a collider that started elsewhere builds its list at other steps,
    for the same touching pairs)."""
    with compacta.open(path) as rec:
        names = sorted(n for n in rec.observables if not n.endswith("_seconds") and n != "collider_rebuilds")
        return [(int(rec.steps[k]), rec.positions(k).tobytes(), rec.pair_contacts(k)["force"].tobytes(),
                 rec.wall_contacts(k)["force"].tobytes(), tuple(float(rec.observable(n)[k]) for n in names))
                for k in range(len(rec))]
