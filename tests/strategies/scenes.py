"""Random valid scenes for the property tests: every law option, every surface, every effect on or off.

:func:`scene_tables` draws a scene's tables (a dict for :func:`fibrillar.scene.files.scene_from_dict`) that
validation accepts almost always: the ranges below keep the surface's crests below the backing
(``Delta + A/2 < L0 sin theta0`` for the nominal fibre, docs/model.md section 6) and the loading leg rising
more than Delta, so a test can call ``hypothesis.assume`` on the rare refusal without hypothesis giving up on
too many filtered examples. :func:`scenes` builds them, assuming away a refusal.

Drawn: the tip law (JKR: work of adhesion, friction coefficient, adhesive offset ratio; Kendall: work of
adhesion, ``peel_angle``, ``compression_shear``, ``compression_friction_coefficient``, zero half the time, the
default), the lean theta0 (past vertical too), the spreads, the surface (flat, the 2 cm sphere, or a sinusoid
of any phase, steep enough for side contact), Delta, the drag (0: load-pull), both directions, every
``[effects]`` switch, the step (5-80 nm) and optionally the paper's scheme.
"""

from __future__ import annotations

import math

from hypothesis import assume
from hypothesis import strategies as st

from fibrillar.scene.files import SceneError, scene_from_dict

#: the nominal rest length, m (the scene's default)
NOMINAL_LENGTH = 18.5e-6
#: the fibre count of the random-scene property (docs/model.md 9.15's bound is N times one tip's)
EIGHT = st.just(8)


def _float(lo: float, hi: float, steps: int = 1000):
    """One of ``steps + 1`` evenly spaced values from lo to hi, rounded to 4 significant figures: readable in a
    failure report, and never a tiny or subnormal number that would underflow in a product."""
    return st.integers(0, steps).map(lambda k: float(f"{lo + (hi - lo) * k / steps:.4g}"))


@st.composite
def tips(draw) -> dict:
    law = draw(st.sampled_from(["jkr", "kendall"]))
    tip: dict = {"law": law}
    if draw(st.booleans()):  # half the scenes with the law's defaults (Table 1)
        return tip
    tip["work_of_adhesion"] = draw(_float(0.01, 0.1))
    if law == "jkr":
        tip["friction_coefficient"] = draw(_float(0.05, 0.5))
        tip["adhesive_offset_ratio"] = draw(st.one_of(st.sampled_from([1.0, 2.0, 3.0]), _float(1.0, 6.0)))
    else:
        tip["peel_angle"] = draw(st.sampled_from(["force", "shaft"]))
        tip["compression_shear"] = draw(st.sampled_from(["peel", "max"]))
        tip["compression_friction_coefficient"] = draw(st.one_of(st.just(0.0), _float(0.0, 0.5)))
    return tip


#: the surfaces drawn by default; ``SURFACES + ("self_affine",)`` adds random self-affine profiles
SURFACES = ("flat", "sphere", "sinusoid")


@st.composite
def scene_tables(draw, count=EIGHT, schemes=("continuous",), surfaces=SURFACES) -> dict:
    """A scene's tables; ``count`` a strategy for the number of fibres, ``schemes`` those to draw from, ``surfaces``
    the surface kinds (a self-affine profile: rms height 0.1-1.5 um, H 0.3-0.9, cut-offs 0.2-2 and 5-30 um, its
    own seed; validation refuses one whose highest crest reaches the backing, and it is assumed away)."""
    angle = draw(_float(25.0, 155.0))
    spread = draw(_float(0.0, 8.0)) if draw(st.booleans()) else 0.0
    length_spread = draw(_float(0.0, 2e-6)) if draw(st.booleans()) else 0.0
    # the crests (Delta + A/2 above the surface's origin) stay below the nominal fibre's root by 1 um
    room = NOMINAL_LENGTH * math.sin(math.radians(angle)) - 1e-6
    kind = draw(st.sampled_from(list(surfaces)))
    surface: dict = {"kind": kind}
    half = 0.0
    if kind == "sinusoid":
        amplitude = draw(_float(0.2e-6, min(5e-6, room)))
        surface.update(amplitude=amplitude, wavelength=draw(_float(1e-6, 35e-6)), phase_deg=draw(_float(0.0, 360.0)))
        half = amplitude / 2
    elif kind == "self_affine":
        rms = draw(_float(0.1e-6, min(1.5e-6, room / 4)))
        surface.update(rms_height=rms, hurst=draw(_float(0.3, 0.9, 60)), short_cutoff=draw(_float(0.2e-6, 2e-6)),
                       long_cutoff=draw(_float(5e-6, 30e-6)), seed=draw(st.integers(0, 10_000)))  # fmt: skip
        half = 3 * rms  # the crests of a Gaussian profile, about; validation checks the real ones
    indentation = draw(_float(0.2e-6, max(0.2e-6, min(4e-6, room - half))))
    data = {
        "seed": draw(st.integers(0, 10_000)),
        "array": {
            "count": draw(count),
            "angle_deg": angle,
            "angle_spread_deg": min(spread, angle - 1.0, 179.0 - angle),
            "length_spread": length_spread,
        },
        "tip": draw(tips()),
        "surface": surface,
        "path": {
            "indentation": indentation,
            "load_distance": 8e-6,  # at 60 deg it rises 6.9 um, more than any Delta drawn
            "approach_angle_deg": 60.0,
            "drag_distance": draw(st.one_of(st.just(0.0), _float(0.0, 5e-6))),
            "unload_distance": 6e-6,
            "direction": draw(st.sampled_from(["with_grain", "against_grain"])),
        },
        "effects": {name: draw(st.booleans()) for name in ("sliding", "buckling", "side_contact", "reattachment")},
        "numerics": {
            "step": draw(st.one_of(st.sampled_from([5e-9, 20e-9, 80e-9]), _float(5e-9, 80e-9))),
            "scheme": draw(st.sampled_from(schemes)),
        },
    }
    return data


@st.composite
def scenes(draw, count=EIGHT, schemes=("continuous",), engine: str | None = None, surfaces=SURFACES):
    """Valid scenes (a refusal by validation is assumed away: rare, see the module's docstring)."""
    data = draw(scene_tables(count=count, schemes=schemes, surfaces=surfaces))
    if engine is not None and data["numerics"]["scheme"] == "continuous":
        data["numerics"]["engine"] = engine
    try:
        return scene_from_dict(data)
    except SceneError:
        assume(False)
