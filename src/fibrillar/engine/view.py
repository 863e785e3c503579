"""A read-only view of the array at a step, for observers that ask for it (the ``fibrillar_array`` hook).

Drawing the fibres on the surface at a chosen path position (the paper's
figure 4) needs each fibre's mode, tip, shaft angle and force there. Computing
it costs a pass over the array per step, so an engine computes it only when
an observer implements the hook (:func:`wants_view`).
"""

from __future__ import annotations

import numpy as np

#: one row per fibre
ARRAY_DTYPE = np.dtype(
    [
        ("mode", np.int8),  # fibrillar.physics.modes.Mode
        ("tip_x", np.float64),  # world tip position, m
        ("tip_y", np.float64),
        ("theta", np.float64),  # shaft angle from +x, tip to root, rad
        ("force_x", np.float64),  # force the fibre exerts on the surface, N (y > 0 tensile)
        ("force_y", np.float64),
    ]
)


def wants_view(hooks) -> bool:
    """True if any observer registered with ``hooks`` implements ``fibrillar_array``."""
    return bool(hooks.hook.fibrillar_array.get_hookimpls())


def as_view(columns: np.ndarray) -> np.ndarray:
    """The structured, read-only view from an (n, 6) float array of the columns of ARRAY_DTYPE."""
    view = np.empty(len(columns), dtype=ARRAY_DTYPE)
    for j, name in enumerate(ARRAY_DTYPE.names or ()):
        view[name] = columns[:, j]
    view.flags.writeable = False
    return view
