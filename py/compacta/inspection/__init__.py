"""Looking into a scene or a recording from Python: summaries, numpy views, selections.

    rec = compacta.open("run.h5")
    rec                          # summary: N, walls, law, rho and sigma range, contact counts
    s = rec[-1]                  # a State (any record; rec.at(rho=0.8) picks the nearest density)
    s.pairs.force                # numpy arrays of the pair contacts, s.walls.force of the wall contacts
    s.particles.position         # (N, 3); radius, contacts, overlap_sum, force_sum, net_force, q6
    s.particles[s.bulk]          # a selection is a mask; indexing a view with it gives a smaller view
    s.pairs[s.strong]            # contacts carrying more than the mean non-zero force

A live Scene gives the same State with scene.state(), and prints a summary of its engines and walls.
The bulk and rattler definitions are those of compacta.stats.coordination (SPEC section 5).
"""
from .state import DEFAULT_EPS_TOL, DEFAULT_GAP_IN_RADII, State, state_of_record, state_of_scene
from .summary import recording_summary, scene_summary
from .views import Pairs, Particles, WallContacts

__all__ = ["State", "Particles", "Pairs", "WallContacts", "state_of_record", "state_of_scene",
           "recording_summary", "scene_summary", "DEFAULT_EPS_TOL", "DEFAULT_GAP_IN_RADII"]
