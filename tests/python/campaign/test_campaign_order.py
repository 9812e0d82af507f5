"""The order a campaign submits its runs in: part-done compactions first (the furthest compacted first), then
longest first, analyses last."""
from compacta.campaign.runner import submission_order


def _names(runs):
    return [p["name"] for p in runs]


def test_partial_runs_resume_before_new_ones_and_analyses_come_last():
    todo = [{"name": n} for n in ("short", "analysed", "long", "resumed", "middle")]
    seconds = {"short": 10.0, "analysed": 1e6, "long": 300.0, "resumed": 1.0, "middle": 100.0}
    order = submission_order(todo, reuse={"analysed"}, partial={"resumed": 0.62}, seconds=seconds)
    assert _names(order) == ["resumed", "long", "middle", "short", "analysed"]


def test_the_furthest_compacted_partial_resumes_first_and_equal_estimates_keep_the_table_order():
    # The study's 20k rows are all charged the same mean: without the partial rank, two new runs started while
    # the two part-done ones waited.
    todo = [{"name": n} for n in ("m1", "m1.5", "m2", "m10", "m11", "m3")]
    order = submission_order(todo, reuse=set(), partial={"m1": 0.615, "m10": 0.6212, "m11": 0.6232},
                             seconds=dict.fromkeys(_names(todo), 7164.0))
    assert _names(order) == ["m11", "m10", "m1", "m1.5", "m2", "m3"]
