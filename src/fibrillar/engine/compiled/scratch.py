"""Scratch space on the stack for a compiled rule: the rules run without numba's runtime (NRT), so they cannot
allocate an array, but a rule may keep a small one in its own stack frame.

:func:`memo` returns a float64 array of :data:`MEMO_SIZE` entries, undefined until written. In compiled code it
lives in the calling function's stack frame (an intrinsic, lowered into its caller: an ``alloca`` in the entry
block), so it is valid until that function returns and must not be returned or kept (numba refuses to return an
array made without its runtime anyway); called from Python (the rules run as Python, ``[numerics] engine =
"python"``) it is a fresh numpy array. It is the memo of ``rules.clearance``'s scans: side contact's clearing
angle (``rules.solve_angle``) carries in it what it learnt of a shaft's samples from one angle to the next
(docs/model.md 9.7, "Samples carried from angle to angle"), in a memo of the same layout that each fibre keeps in
its row of the state from step to step ("... and from step to step"); every other scan starts it afresh
(``rules.fresh``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from llvmlite import ir  # type: ignore[import-untyped]
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, register_jitable

from fibrillar.engine.numerics import SHAFT_SAMPLES_MAX

#: the samples of a block: the memo keeps an angle and a lowest bound per block
MEMO_BLOCK = 16


@register_jitable
def memo_layout(n: int) -> tuple[int, int, int, int, int]:
    """Where the memo of a shaft sampled at ``n`` fractions keeps what: entry 0 whether it holds anything (NaN if
    not, else the last angle scanned), entries 1 .. n a bound on each sample's clearance, then from ``angles`` for
    each block of MEMO_BLOCK samples the angle its entries are bounds at, from ``lows`` the lowest of them, at
    ``lowest`` the index of the lowest sample at the last angle, and at ``root`` (two entries) the root's position
    relative to the surface's origin at which every entry is a bound (a memo kept from step to step,
    rules.carry_memo). Returns (angles, lows, lowest, root, size)."""
    blocks = (n + MEMO_BLOCK - 1) // MEMO_BLOCK
    angles = n + 1
    lows = angles + blocks
    lowest = lows + blocks
    root = lowest + 1
    return angles, lows, lowest, root, root + 2


#: the stack memo's entries: room for the most samples a shaft is given
MEMO_SIZE = memo_layout(SHAFT_SAMPLES_MAX + 1)[4]


@intrinsic
def memo(typingctx: Any) -> Any:
    array = types.Array(types.float64, 1, "C")

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        # in the function's entry block: an alloca in a loop's body would take fresh stack at every pass
        data = cgutils.alloca_once(builder, ir.DoubleType(), size=MEMO_SIZE)
        out = context.make_array(array)(context, builder)
        intp = context.get_value_type(types.intp)
        itemsize = context.get_abi_sizeof(ir.DoubleType())
        context.populate_array(
            out,
            data=data,
            shape=cgutils.pack_array(builder, [ir.Constant(intp, MEMO_SIZE)]),
            strides=cgutils.pack_array(builder, [ir.Constant(intp, itemsize)]),
            itemsize=ir.Constant(intp, itemsize),
            meminfo=None,
        )
        return out._getvalue()

    return array(), codegen


class _AlsoPython(type(memo)):  # type: ignore[misc]
    """numba's intrinsic, callable from Python too: an intrinsic is lowered into its caller, but cannot run as
    Python, and the rules do (``[numerics] engine = "python"``)."""

    def __call__(self, *args: Any, **kwargs: Any) -> np.ndarray:
        return np.full(MEMO_SIZE, np.nan)


memo.__class__ = _AlsoPython
