"""Borrowed arrays for compiled hot loops: the same arrays without reference counting.

Why: Numba counts references to every array a compiled function receives, with an
atomic increment on entry and decrement on exit, and removes the pair only when
nothing between them is a call.  The right-hand side
(:func:`drillvib.model.kernels.rhs_into`) calls ``tanh`` and ``exp``, so each of its
calls paid for the 25 arrays it is handed: about 0.2 us of a 0.75 us call of the
paper case, and the same again in every step, scan and sampling call of the
integrator (measured with ``benchmarks/bench_integrators.py``; the counts are in
the compiled code, ``inspect_llvm``).

:func:`borrowed` returns its argument with each array's reference-count handle
(its ``meminfo``) and Python parent set to null: Numba's increments and decrements
of a null handle do nothing, and the data, shape and strides are those of the
original.  The arrays stay what they are; only the counting stops.

**The rule of use.** A borrowed array does not keep its memory alive: borrow only
what the caller of the compiled function owns for the whole call (the arguments
a Python caller passed in), never an array the compiled function allocated
itself (Numba frees that at its last use), and never return a borrowed array or
keep it past the call.  :func:`drillvib.integrate.dopri5.make_run_chunk` borrows
its arguments on entry; every array it touches is one of them.

No library offers this: Numba's own ``carray`` builds an array without a handle
from a raw pointer, which is the same thing with the shape and strides spelled
out again by hand.  The test compares the right-hand side of borrowed and plain
data to the bit (``tests/test_kernels.py``).
"""

from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["borrowed"]


def _strip(context, builder, ty, val):
    """``val`` of Numba type ``ty`` with every array inside it (tuples recursively) unreferenced."""
    if isinstance(ty, types.Array):
        arr = context.make_array(ty)(context, builder, val)
        arr.meminfo = cgutils.get_null_value(arr.meminfo.type)
        arr.parent = cgutils.get_null_value(arr.parent.type)
        return arr._getvalue()
    if isinstance(ty, types.BaseTuple):
        for i, member in enumerate(ty.types):
            val = builder.insert_value(val, _strip(context, builder, member, builder.extract_value(val, i)), i)
    return val


@intrinsic
def borrowed(typingctx, value):
    """``value`` (an array, or a tuple or named tuple holding arrays) with reference counting off.

    Compiled code only; see the module docstring for when it is safe.
    """
    if not isinstance(value, (types.Array, types.BaseTuple)):
        return None
    sig = value(value)

    def codegen(context, builder, signature, args):
        return _strip(context, builder, signature.args[0], args[0])

    return sig, codegen
