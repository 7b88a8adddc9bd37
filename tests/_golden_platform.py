"""The platform's libm, as the compiled kernels call it: a fingerprint for the golden master.

The kernels call ``exp``, ``sin``, ``cos``, ``tanh``, ``log`` and ``pow`` of the
C library through Numba.  glibc picks one of several implementations of these at
load time by the CPU's features (an FMA variant, an SSE2 variant...), and they
differ in the last bit for some arguments (measured on one AMD EPYC with glibc
2.36: the FMA and the SSE2 variants, selected with
``GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA``, differ in all six functions).
The coupled contact runs of the golden master amplify such a bit into other
evaluation counts within 2 s, so their pinned trajectories hold only on a
platform with the same libm.  :func:`libm_fingerprint` names that libm: a hash of
the six functions on 200 000 fixed arguments, computed in compiled code as the
kernels compute them.
"""

from __future__ import annotations

import hashlib
import math

import numba
import numpy as np

__all__ = ["libm_fingerprint"]


@numba.njit(cache=False)
def _evaluate(x, out):
    for i in range(x.size):
        a = abs(x[i])
        out[0, i] = math.exp(x[i])
        out[1, i] = math.sin(x[i])
        out[2, i] = math.cos(x[i])
        out[3, i] = math.tanh(x[i])
        out[4, i] = math.log(a + 1e-3)
        out[5, i] = a**1.5


def libm_fingerprint() -> str:
    """12 hex digits naming the libm the compiled kernels call on this platform."""
    x = np.random.default_rng(0).uniform(-40.0, 40.0, 200_000)
    out = np.empty((6, x.size))
    _evaluate(x, out)
    return hashlib.sha256(out.tobytes()).hexdigest()[:12]
