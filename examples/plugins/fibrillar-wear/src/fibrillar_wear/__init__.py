"""Worn tips: each time a tip detaches it loses a set fraction f of its work of adhesion (example effect).

A tip pulled off a surface leaves some of its adhesive behind, or picks up dust, so its next contact adheres
less (contamination and wear of dry adhesives: Autumn et al. 2014, fouling of gecko setae; Gillies & Fearing
2014 assume a clean tip). This effect models the simplest form of it: after the k-th detachment (an
``adhesion_limit`` event: a pull-off or a peel) the tip's work of adhesion is ``(1 - f)^k W``.

The effect tells the engine so by scaling the tip's law in force by ``a = (1 - f)^k`` (its ``law_scale``;
docs/model.md 9.19). For the JKR law that is exactly W -> (1 - f)^k W: both its forces are proportional to W
(F_JKR = 3/2 pi R W, F_o = 3 F_JKR) and mu is dimensionless. For the Kendall law it is W -> a W in the
inextensible limit, F = W b / (1 - cos alpha), where the peel force is proportional to W; where the tape's
stretch matters (small angles, F_max = sqrt(2 W b^2 d E) ~ sqrt(W)) the scale takes off more than a lower W would.
"""

from __future__ import annotations

from typing import NamedTuple

from pydantic import Field

from fibrillar import Cause, Effect, KindParams, hookimpl, scalar

__all__ = ["Wear", "WearConstants", "WearParams"]

#: the cause of a detachment, as the hooks receive it (a float code)
DETACHED = float(Cause.ADHESION_LIMIT)


class WearParams(KindParams):
    """The ``[effects.wear]`` table."""

    fraction: float = Field(
        0.1, ge=0, le=0.99, description="f, the fraction of its work of adhesion a tip loses at each detachment"
    )


class WearConstants(NamedTuple):
    """What the hooks read: the fraction kept at each detachment, 1 - f."""

    kept: float


class Wear(Effect):
    """A tip's work of adhesion falls by the fraction f at each detachment."""

    name = "wear"
    Params = WearParams
    Constants = WearConstants
    #: per fibre: how many times its tip has detached, and the fraction of its work of adhesion left
    state = {"detachments": 0.0, "adhesion": 1.0}

    def constants(self) -> WearConstants:
        return WearConstants(1.0 - self.params.fraction)

    @scalar
    def on_transition(c, state, before, after, cause):
        """At a detachment: one more, and the work of adhesion times 1 - f."""
        if cause == DETACHED:
            state[0] += 1.0
            state[1] *= c.kept

    @scalar
    def law_scale(c, state):
        """The tip law scaled by the fraction of the work of adhesion left (every envelope force is ~ W)."""
        return state[1]


@hookimpl
def fibrillar_effects():
    return [Wear]
