"""The parts' functions called through function pointers: the rules compiled once, for every law and surface.

A bound engine (:mod:`fibrillar.engine.compiled.build`) that imports a law's or a surface's compiled functions
inlines them into the rules, and so compiles the rules again for every combination (35-40 s of CPU each). Here
each function of a part is compiled on its own into a small C-callable *thunk* (``numba.cfunc``, cached on disk
beside the bound copies), and the rules call it through its address, which they read at run time from the
part's *buffer*: an int64 array holding the thunks' addresses (:data:`HEADER` words) and then the part's params
as numba holds them in memory (a record's pointer, a NamedTuple's struct, a float64 array's struct). Every
law's and every surface's buffer has the same numba type, so one compilation of the rules serves them all, and
a new part costs only its thunks' compilation (a second or two). Which scenes run so is
:func:`fibrillar.engine.compiled.thunks.bind`'s choice: all but a bundled law on a bundled analytic surface.

The thunks' calling convention is ``void f(i8* params, double a_1 .. a_n, double* out)``: the params' address
(inside the buffer), the function's float arguments, and where to write its outputs. The thunk reads the params
back as their numba type (:func:`reader`) and calls the part's own compiled function on them, so a result is
computed by the very code the bound copy ran, bit for bit; the call costs about 5 ns more than an inlined one
(docs/performance.md, "Compilation").

The params are written into the buffer by a function compiled without reference counting: an array inside
them is held as numba's struct with no meminfo, pointing at the numpy array's data, so the buffer is valid
while the part's params live; the buffer's own memory holds a reference to them (:func:`pack`), so they live
as long as it does.

A scene's effects (fibrillar.physics.effect) are called the same way at each change of mode, by
:func:`call_effects`, but need no buffer: their constants are in the run's constants C and their state in the
fibre's row of S, so their thunk takes those two addresses, and its own address is held in C (its bits, at
``rules.EFFECTS``).
"""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

import numba
import numpy as np
from llvmlite import ir  # type: ignore[import-untyped]
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

#: words of a buffer before the params: the addresses of a part's thunks, one per function of its role (ROLES)
HEADER = 4

#: a role's functions the rules call through the buffer: (name, float arguments, outputs), in slot order
ROLES = {
    "law": (("hold_margin", 3, 1), ("slide_floor", 1, 1), ("shear_limits", 2, 2)),
    "surface": (("height", 1, 1), ("slope", 1, 1), ("bounds", 2, 3)),
}


def _thunk_type(nargs: int) -> ir.FunctionType:
    dbl = ir.DoubleType()
    return ir.FunctionType(ir.VoidType(), [ir.IntType(8).as_pointer(), *[dbl] * nargs, dbl.as_pointer()])


def _call_codegen(nout: int):
    def codegen(context, builder, signature, args):
        buf, slot, *floats = args
        data = context.make_array(signature.args[0])(context, builder, buf).data  # i64*
        address = builder.load(builder.gep(data, [slot]))
        fn = builder.inttoptr(address, _thunk_type(len(floats)).as_pointer())
        params = builder.bitcast(builder.gep(data, [ir.Constant(ir.IntType(64), HEADER)]), ir.IntType(8).as_pointer())
        # in the function's entry block: an alloca in a loop's body would take fresh stack at every call
        out = cgutils.alloca_once(builder, ir.DoubleType(), size=nout)
        builder.call(fn, [params, *floats, out])
        values = [builder.load(builder.gep(out, [ir.Constant(ir.IntType(32), k)])) for k in range(nout)]
        if nout == 1:
            return values[0]
        return context.make_tuple(builder, signature.return_type, values)

    return codegen


def _returns(nout: int) -> Any:
    return types.float64 if nout == 1 else types.UniTuple(types.float64, nout)


def _check(buf: Any) -> None:
    if not (isinstance(buf, types.Array) and buf.dtype == types.int64 and buf.ndim == 1):
        raise numba.core.errors.TypingError(f"a part's buffer is a 1-D int64 array, not {buf}")


# the calls the rules make, one per shape (float arguments, outputs): module-level names, so that a cached
# bound copy finds them again


@intrinsic
def call_1_1(typingctx, buf, slot, a):
    """The buffer's thunk ``slot`` on one float: one float."""
    _check(buf)
    return _returns(1)(buf, slot, a), _call_codegen(1)


@intrinsic
def call_2_2(typingctx, buf, slot, a, b):
    """The buffer's thunk ``slot`` on two floats: two floats."""
    _check(buf)
    return _returns(2)(buf, slot, a, b), _call_codegen(2)


@intrinsic
def call_2_3(typingctx, buf, slot, a, b):
    """The buffer's thunk ``slot`` on two floats: three floats."""
    _check(buf)
    return _returns(3)(buf, slot, a, b), _call_codegen(3)


@intrinsic
def call_3_1(typingctx, buf, slot, a, b, c):
    """The buffer's thunk ``slot`` on three floats: one float."""
    _check(buf)
    return _returns(1)(buf, slot, a, b, c), _call_codegen(1)


def _effects_type() -> ir.FunctionType:
    dbl = ir.DoubleType()
    return ir.FunctionType(ir.VoidType(), [dbl.as_pointer(), dbl.as_pointer(), dbl, dbl, dbl, dbl.as_pointer()])


@intrinsic
def call_effects(typingctx, C, at, S, i, before, after, cause):
    """A scene's effects at a change of fibre ``i``'s mode (rules.transition): the thunk whose address is held in
    the bits of ``C[at]`` (thunks.effects_thunk; C is the run's constants, float64), called on C's data, the
    address of row i of the state S, and the three codes; returns the fibre's law scale after the change. An
    effect's constants are in C and its state in that row (build.effect_slots), so no buffer is needed, and one
    compilation of the rules serves every set of effects."""
    for array in (C, S):  # C-contiguous: the thunk reads C and the row of S as contiguous floats
        if not (isinstance(array, types.Array) and array.dtype == types.float64 and array.layout == "C"):
            raise numba.core.errors.TypingError(f"the effects' call takes C-contiguous float64 arrays, not {array}")

    def codegen(context, builder, signature, args):
        c_arr = context.make_array(signature.args[0])(context, builder, args[0])
        s_arr = context.make_array(signature.args[2])(context, builder, args[2])
        word = builder.bitcast(builder.gep(c_arr.data, [args[1]]), ir.IntType(64).as_pointer())
        fn = builder.inttoptr(builder.load(word), _effects_type().as_pointer())
        offset = builder.mul(args[3], builder.extract_value(s_arr.strides, 0))  # row i, in bytes
        row = builder.gep(builder.bitcast(s_arr.data, ir.IntType(8).as_pointer()), [offset])
        out = cgutils.alloca_once(builder, ir.DoubleType())
        builder.call(fn, [c_arr.data, builder.bitcast(row, ir.DoubleType().as_pointer()), *args[4:], out])
        return builder.load(out)

    return types.float64(C, at, S, i, before, after, cause), codegen


@intrinsic
def has_thunk(typingctx, C, at):
    """True if ``C[at]`` holds a thunk's address (its bits are not all zero): compared as an integer, never as a
    float, since the address read as a float is a denormal, which a process with denormals-are-zero set (a
    library built with fast-math can set it) would compare equal to 0."""
    if not (isinstance(C, types.Array) and C.dtype == types.float64):
        raise numba.core.errors.TypingError(f"has_thunk takes a float64 array, not {C}")

    def codegen(context, builder, signature, args):
        data = context.make_array(signature.args[0])(context, builder, args[0]).data
        word = builder.load(builder.bitcast(builder.gep(data, [args[1]]), ir.IntType(64).as_pointer()))
        return builder.icmp_unsigned("!=", word, ir.Constant(ir.IntType(64), 0))

    return types.boolean(C, at), codegen


#: the effects' thunk's numba signature: (C's data, the fibre's row of S, before, after, cause, the law scale out)
EFFECTS_SIGNATURE = types.void(
    types.CPointer(types.float64), types.CPointer(types.float64), types.float64, types.float64, types.float64,
    types.CPointer(types.float64),
)  # fmt: skip


def call_name(nargs: int, nout: int) -> str:
    """The intrinsic above that calls a thunk of ``nargs`` floats and ``nout`` outputs."""
    name = f"call_{nargs}_{nout}"
    if name not in globals():
        raise ValueError(f"no call for a part's function of {nargs} floats and {nout} outputs")
    return name


def thunk_signature(nargs: int) -> Any:
    """The numba signature of a thunk of ``nargs`` float arguments."""
    return types.void(types.voidptr, *[types.float64] * nargs, types.CPointer(types.float64))


# -- the params in the buffer, and read back in a thunk --------------------------------------------------------


def _value_size(ty: Any) -> int:
    from numba.core.registry import cpu_target

    context = cpu_target.target_context
    return int(context.get_abi_sizeof(context.get_value_type(ty)))


@functools.cache
def reader(ty: Any) -> Any:
    """An intrinsic ``read(p)`` returning the value of numba type ``ty`` held at the address ``p`` (a voidptr)."""

    @intrinsic
    def read(typingctx, p):
        def codegen(context, builder, signature, args):
            ptr = builder.bitcast(args[0], context.get_value_type(ty).as_pointer())
            return builder.load(ptr)

        return ty(p), codegen

    return read


@intrinsic
def _write(typingctx, value, out):
    """Store ``value`` as numba holds it at the data of ``out`` (an int64 array) after its header."""

    def codegen(context, builder, signature, args):
        data = context.make_array(signature.args[1])(context, builder, args[1]).data
        start = builder.gep(data, [ir.Constant(ir.IntType(64), HEADER)])
        builder.store(args[0], builder.bitcast(start, context.get_value_type(signature.args[0]).as_pointer()))
        return context.get_dummy_value()

    return types.none(value, out), codegen


@intrinsic
def put(typingctx, out, k, value):
    """``out[k] = value`` for ``out`` a thunk's float64 pointer (numba.carray needs reference counting)."""

    def codegen(context, builder, signature, args):
        builder.store(args[2], builder.gep(args[0], [args[1]]))
        return context.get_dummy_value()

    return types.none(out, k, types.float64), codegen


# without reference counting: an array in the params is stored with no meminfo, and so outlives this call
@numba.njit(cache=True, _nrt=False)  # type: ignore[call-overload]  # _nrt: numba's own option
def _store(value, out):
    _write(value, out)


class _Held(bytearray):
    """A buffer's memory, holding the params the buffer points into: an array made on it (np.frombuffer) keeps
    it, and so them, alive, however the buffer is passed on (a test that keeps only the rules' params)."""

    params: Any


def pack(addresses: tuple[int, ...], params: Any) -> np.ndarray:
    """The buffer of a part whose thunks are at ``addresses`` (slot order) and whose params are ``params`` (which
    it keeps alive)."""
    if len(addresses) > HEADER:
        raise ValueError(f"a part has at most {HEADER} functions called through pointers")
    words = -(-_value_size(numba.typeof(params)) // 8)
    held = _Held(8 * (HEADER + words))
    held.params = params
    buffer = np.frombuffer(held, dtype=np.int64)
    buffer[: len(addresses)] = addresses
    _store(params, buffer)
    return buffer


class Through(NamedTuple):
    """In place of a kernel, for :func:`fibrillar.engine.compiled.build.engine_steps`: every part of ``role`` is
    called through its buffer (the copy's kernels of the role are build.through_code's)."""

    role: str
