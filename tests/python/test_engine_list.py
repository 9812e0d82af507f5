"""scene.engines is a list whose changes reach the compiled scene: an engine appended, inserted, replaced or
deleted in place runs (or stops running) from the next step, and a bad change is refused whole."""
from __future__ import annotations

import pytest

compacta = pytest.importorskip("compacta")
if compacta._compacta is None:
    pytest.skip("the compiled module _compacta is not built", allow_module_level=True)

R = 220e-6
D = 12 * R


class Counter(compacta.Engine):
    """Remembers the steps it ran at."""

    def __init__(self, label):
        super().__init__(label)
        self.seen = []

    def run(self, scene):
        self.seen.append(scene.step)


def test_append_insert_replace_and_delete_reach_the_scene():
    scene = compacta.Scene()
    first, second, third = Counter("first"), Counter("second"), Counter("third")
    scene.engines = [first]
    scene.run(2)
    scene.engines.append(second)
    scene.run(2)
    assert first.seen == [0, 1, 2, 3]
    assert second.seen == [2, 3]
    scene.engines.insert(0, third)
    assert [e.label for e in scene.engines] == ["third", "first", "second"]
    del scene.engines[1]
    scene.run(1)
    assert first.seen == [0, 1, 2, 3]
    assert second.seen == [2, 3, 4] and third.seen == [4]
    scene.engines[0] = first
    scene.run(1)
    assert first.seen == [0, 1, 2, 3, 5] and third.seen == [4]
    scene.engines.remove(second)
    scene.engines += [third]
    scene.run(1)
    assert first.seen[-1] == 6 and third.seen[-1] == 6 and second.seen[-1] == 5
    assert scene["third"] is third
    assert scene.engines == [first, third]


def test_a_recorder_appended_in_place_records(tmp_path):
    bed = compacta.random_loose_bed(60, D, R, seed=4, density=0.15)
    scene = compacta.Scene.die(bed, law=compacta.StorakersPlastic(kappa=245e9, m=5))
    scene.engines = [compacta.PunchController(strain_increment=2e-2, jamming_increment=0, label="punch"),
                     compacta.NeighbourCollider(label="collider"),
                     compacta.LbfgsRelaxation(tol=1e-9, label="relax")]
    scene.run(1)
    recorder = compacta.Hdf5Recorder(tmp_path / "late.h5", ["punch"], label="recorder")
    scene.engines.append(recorder)
    scene.run(2)
    assert recorder.records == 2
    with compacta.open(tmp_path / "late.h5") as rec:
        assert len(rec) == 2


def test_a_bad_change_raises_and_leaves_the_list_as_it_was():
    scene = compacta.Scene()
    counter = Counter("counter")
    scene.engines = [counter]
    with pytest.raises(TypeError, match="compacta engines, got str"):
        scene.engines.append("relax")
    with pytest.raises(ValueError, match="labels must be unique"):
        scene.engines.append(Counter("counter"))
    with pytest.raises(ValueError, match="labels must be unique"):
        scene.engines.extend([Counter("a"), Counter("a")])
    assert scene.engines == [counter]
    scene.run(1)
    assert counter.seen == [0]
