"""A compiled function called by its address, so that its machine code is generated once, not once per caller.

numba links the code of everything a compiled function calls into that function's own module and optimises
and generates machine code for the whole module again (docs/performance.md, "Compilation"). The step loop
(``steps.run_steps``) calls the fibres' loop (``steps.advance_fibres``), which holds the whole rule set: called
directly, the rule set was compiled twice more, once for the loop and once for the step loop (about 5 s of a
first run's 40). Called through its address, which the driver reads from the loop's compiled overload
(:func:`address`) and passes in, the step loop's own compilation holds none of the rules, and its cached machine
code depends on none of them. The call is numba's own calling convention (the callee's status and exception
propagate as from a direct call: a plugin's KernelFault still reaches the driver); it costs one indirect call
per call, a few per step.

Where the rules run as Python (``[numerics] engine = "python"``) the "address" is the function itself, and
:func:`call_i64` calls it.
"""

from __future__ import annotations

from typing import Any

import numba
from numba import types
from numba.core import cgutils
from numba.core.dispatcher import Dispatcher
from numba.extending import intrinsic, overload


def call_i64(address: Any, args: tuple) -> Any:
    """The compiled function at ``address`` (an int64) on the tuple ``args``, returning an int64; as Python,
    ``address`` is the function."""
    return address(*args)


@intrinsic
def _call_i64(typingctx, address, args):
    if not isinstance(address, types.Integer) or not isinstance(args, types.BaseTuple):
        raise numba.core.errors.TypingError(f"call_i64 takes an integer address and a tuple, not {address}, {args}")

    def codegen(context, builder, signature, llargs):
        argtypes = list(signature.args[1].types)
        values = [builder.extract_value(llargs[1], k) for k in range(len(argtypes))]
        fnty = context.call_conv.get_function_type(types.int64, argtypes)
        fn = builder.inttoptr(llargs[0], fnty.as_pointer())
        status, out = context.call_conv.call_function(builder, fn, types.int64, argtypes, values)
        with cgutils.if_unlikely(builder, status.is_error):
            context.call_conv.return_status_propagate(builder, status)
        return out

    return types.int64(address, args), codegen


@overload(call_i64)
def _call_i64_overload(address, args):
    def impl(address, args):
        return _call_i64(address, args)

    return impl


def address(function: Any, args: tuple) -> Any:
    """The address of ``function``'s native code compiled for the numba types of ``args`` (compiled, or loaded
    from the disk cache, if it is not yet): what :func:`call_i64` calls. The function itself where it runs as
    Python. ``args`` must be the very values (or values of the same numba types) the caller passes."""
    if not isinstance(function, Dispatcher):
        return function
    signature = tuple(numba.typeof(a) for a in args)
    function.compile(signature)
    compiled: Any = function.overloads[signature]  # a CompileResult: its library and function descriptor
    return compiled.library.get_pointer_to_function(compiled.fndesc.llvm_func_name)
