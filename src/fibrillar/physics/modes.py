"""The five contact modes of section 5 and the causes of a transition between them."""

from __future__ import annotations

from enum import IntEnum


class Mode(IntEnum):
    """A fibre's contact mode (section 5). The values are the paper's mode numbers."""

    NONE = 0  #: no contact: the fibre rests at (L0, theta0)
    STABLE = 1  #: stable tip contact: the tip is held where it touched
    SLIDING = 2  #: the tip slides along the surface at the friction limit (or walks along its peel curve, 9.6)
    DETACHING = 3  #: pulled off or peeled: retracting to L0, swinging back towards theta0
    SIDE = 4  #: the shaft rests on the surface (side contact)


class Cause(IntEnum):
    """Why an event happened. ``str(cause)`` is the name written to the event log."""

    TIP_TOUCHED = 0  #: a free tip, or the contact point of a shaft in side contact, reached the surface
    FRICTION_LIMIT = 1  #: a held tip's force reached the friction (shear) limit: it slides
    ADHESION_LIMIT = 2  #: the force reached the pull-off or peel limit: the tip detaches
    SHAFT_TOUCHED = 3  #: the shaft (not the tip) touched the surface
    REENGAGED = 4  #: a detaching fibre's tip touched the surface during swing-back
    SURFACE_LEFT = 5  #: a shaft in side contact came free
    LIMIT_HOLDS = 6  #: a sliding tip's force is back inside the envelope: it holds again
    SWUNG_BACK = 7  #: a detaching fibre swung back to theta0 without touching anything
    #: a held tip's force reached its peel limit against its lean, below the slide floor, with its fibre pressing it
    #: back onto the surface: its contact walks on along the peel curve (docs/model.md 9.6, "A held tip at the
    #: reverse corner"); or, sliding off, it reached its floor with more shear than its law holds below it: its
    #: contact walks on along the floor (9.6, "A held tip at the floor")
    PEELING = 8
    # the markers (MARKERS) last: a code below BUCKLING_ONSET is a transition's (the compiled step profile's test)
    BUCKLING_ONSET = 9  #: the axial compression reached the Euler load
    BUCKLING_RELEASE = 10  #: the axial compression fell below the Euler load
    STEP_LIMIT = 11  #: the per-step event budget ran out (reported; see docs/model.md)

    def __str__(self) -> str:
        return self.name.lower()


#: causes that change no mode
MARKERS = frozenset({Cause.BUCKLING_ONSET, Cause.BUCKLING_RELEASE, Cause.STEP_LIMIT})


# plain ints for the hot loops and compiled code (an IntEnum attribute costs more than the arithmetic there)
NONE, STABLE, SLIDING, DETACHING, SIDE = (int(m) for m in Mode)
(
    TIP_TOUCHED,
    FRICTION_LIMIT,
    ADHESION_LIMIT,
    SHAFT_TOUCHED,
    REENGAGED,
    SURFACE_LEFT,
    LIMIT_HOLDS,
    SWUNG_BACK,
    PEELING,
    BUCKLING_ONSET,
    BUCKLING_RELEASE,
    STEP_LIMIT,
) = (int(c) for c in Cause)
