"""The Numba internals that :mod:`drillvib.model.borrow` relies on, pinned one by one.

``borrowed`` is a Numba ``intrinsic`` that writes a null reference-count handle into an
array's struct.  That uses names that are not Numba's public API: the array's data model
(its ``meminfo`` and ``parent`` members), ``BaseContext.make_array``, ``cgutils.get_null_value``
and the NRT's rule that an increment or decrement of a null handle does nothing.  pyproject.toml
bounds numba above (``<0.69``); when that bound is raised, this file says exactly which of the
internals moved, instead of a crash or a silent leak somewhere in the integrator.

Every check is exact (names, members, a source line, a reference count): nothing here has a
tolerance.
"""

from __future__ import annotations

import inspect
import sys

import numba
import numpy as np
import pytest
from numba import types
from numba.core import cgutils
from numba.core.base import BaseContext
from numba.core.datamodel import default_manager
from numba.core.runtime import nrtdynmod
from numba.extending import intrinsic

from drillvib.model.borrow import borrowed

pytestmark = pytest.mark.unit

UPGRADE = (
    "drillvib.model.borrow relies on this Numba internal; numba {version} changed it. "
    "Adapt borrow.py (or drop it: the integrator works without it, about 30 % slower) "
    "before raising the numba bound in pyproject.toml."
)


def _msg(what: str) -> str:
    return f"{what}: " + UPGRADE.format(version=numba.__version__)


def test_the_public_names_borrow_imports_are_there():
    assert isinstance(intrinsic, object) and callable(intrinsic), _msg("numba.extending.intrinsic")
    assert isinstance(types.Array, type) and isinstance(types.BaseTuple, type), _msg("numba.types.Array, BaseTuple")
    assert callable(getattr(cgutils, "get_null_value", None)), _msg("numba.core.cgutils.get_null_value")
    assert callable(getattr(BaseContext, "make_array", None)), _msg("numba.core.base.BaseContext.make_array")


@pytest.mark.parametrize("ndim", [1, 2])
def test_the_array_struct_has_the_members_borrow_nulls(ndim):
    # borrow._strip sets arr.meminfo and arr.parent of the struct make_array builds
    model = default_manager.lookup(types.Array(types.float64, ndim, "C"))
    fields = tuple(getattr(model, "_fields", ()))
    assert "meminfo" in fields and "parent" in fields, _msg(f"the array data model's members are {fields}")


@pytest.mark.parametrize("define", ["_define_nrt_incref", "_define_nrt_decref"])
def test_the_runtime_skips_a_null_handle(define):
    # what makes a null meminfo safe: NRT_incref and NRT_decref return at once on a null pointer
    fn = getattr(nrtdynmod, define, None)
    assert fn is not None, _msg(f"numba.core.runtime.nrtdynmod.{define}")
    src = inspect.getsource(fn)
    assert "get_null_value(ptr.type)" in src and "ret_void()" in src.split("if_unlikely(builder, is_null)")[1][:80], (
        _msg(f"{define} no longer returns early on a null handle")
    )


@numba.njit(cache=True)
def _touch(a):
    # a call between entry and exit keeps Numba's increment/decrement pair (borrow.py's docstring)
    return np.sum(a) + np.tanh(a[0])


@numba.njit(cache=True)
def _sum_borrowed(a, pair):
    b = borrowed(a)
    p = borrowed(pair)
    return _touch(b) + _touch(p[0]) + _touch(p[1])


@intrinsic
def _is_unreferenced(typingctx, arr):
    def codegen(context, builder, signature, args):
        a = context.make_array(signature.args[0])(context, builder, args[0])
        return builder.icmp_unsigned("==", a.meminfo, cgutils.get_null_value(a.meminfo.type))

    return types.boolean(arr), codegen


@numba.njit(cache=True)
def _borrowed_is_unreferenced(a):
    return _is_unreferenced(borrowed(a)), _is_unreferenced(a)


def test_borrowed_compiles_runs_and_leaves_the_reference_counts_alone():
    a = np.linspace(0.0, 1.0, 7)
    pair = (np.arange(3.0), np.ones(4))
    before = [sys.getrefcount(x) for x in (a, *pair)]
    want = _touch.py_func(a) + _touch.py_func(pair[0]) + _touch.py_func(pair[1])
    for _ in range(100):  # a leaked or doubled count would show in the counts after 100 calls
        got = _sum_borrowed(a, pair)
    assert got == want, _msg("a borrowed array reads different data")
    assert [sys.getrefcount(x) for x in (a, *pair)] == before, _msg("borrowed arrays changed Python reference counts")
    assert _borrowed_is_unreferenced(a) == (True, False), _msg("the meminfo written by borrowed is not null")
