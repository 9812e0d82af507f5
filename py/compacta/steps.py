"""How every output numbers the steps of a scene: from 0."""
from __future__ import annotations


def last_step(scene) -> int:
    """The number of the step the scene completed last, as every output numbers it: steps count from 0.
    The recorder writes a step's record during the step, while scene.step still counts the steps before it,
    and errors name the step they stop; so after k steps scene.step == k and the last one was step k - 1
    (-1 before the first)."""
    return int(scene.step) - 1
