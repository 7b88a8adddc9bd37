"""Output sampling of the compiled loop: fixed-rate samples from each accepted step's interpolant."""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from drillvib.integrate.steps import dense

__all__ = ["Samples", "sample_step"]


class Samples(NamedTuple):
    """All output times of the run and the output array (written in place)."""

    t: np.ndarray  # (n_samples,) [s]
    out: np.ndarray  # (n_samples, n_state)


@numba.njit(cache=True, fastmath=False)
def sample_step(rc, t, h, t_new, samples, i_s):
    """Write the samples in (t, t_new] from the dense coefficients ``rc`` of the step [t, t + h].

    ``i_s`` is the first sample not yet written; returns the next one.
    """
    sample_t, out = samples.t, samples.out
    n_s = sample_t.shape[0]
    while i_s < n_s and sample_t[i_s] <= t_new:
        dense(rc, (sample_t[i_s] - t) / h, out[i_s])
        i_s += 1
    return i_s
