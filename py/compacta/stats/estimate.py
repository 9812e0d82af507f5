"""A fitted value with its 95 % confidence interval, and its JSON form."""
from __future__ import annotations

import math
from dataclasses import dataclass


def finite_or_none(value):
    """JSON has no NaN or infinity: an undetermined number is written as null."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


@dataclass
class Estimate:
    """value, and ci95 = (low, high); an end is None when the data do not bound it.

    at_bound marks an end that stopped at a constraint of the model (for example rho_c <= the lowest
    loaded density) rather than at the 95 % level: the true interval may extend beyond it.
    identifiable = False says the data do not determine the parameter (the interval is (None, None)
    and `reason` says why); the value is then one point of a flat likelihood, not an estimate.
    """

    value: float
    ci95: tuple
    at_bound: tuple = (False, False)
    identifiable: bool = True
    reason: str = ""

    def to_json(self) -> dict:
        out = {"value": finite_or_none(self.value),
               "ci95": [finite_or_none(self.ci95[0]), finite_or_none(self.ci95[1])]}
        if any(self.at_bound):
            out["ci95_at_bound"] = [bool(b) for b in self.at_bound]
        if not self.identifiable:
            out["identifiable"] = False
            out["not_identifiable"] = self.reason
        return out

    def not_identified(self, reason: str) -> "Estimate":
        return Estimate(self.value, (None, None), self.at_bound, False, reason)

    def contains(self, truth: float) -> bool:
        low, high = self.ci95
        return (low is None or low <= truth) and (high is None or truth <= high)

    def mapped(self, function, increasing: bool = True) -> "Estimate":
        """The estimate of function(parameter) for a monotone function: the interval maps end to end."""
        def apply(v):
            return None if v is None else function(v)
        low, high = apply(self.ci95[0]), apply(self.ci95[1])
        bounds = self.at_bound
        if not increasing:
            low, high = high, low
            bounds = bounds[::-1]
        return Estimate(function(self.value), (low, high), tuple(bounds), self.identifiable, self.reason)


def exact(value: float) -> Estimate:
    """A quantity fixed by the model (a constrained parameter): its interval is the point itself."""
    return Estimate(value, (value, value))
