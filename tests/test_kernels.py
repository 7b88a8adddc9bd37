"""Tier 2: the compiled right-hand side against its NumPy twin, and its cost.

The two implementations share no code (loops + Schur complement vs matrix
algebra + LU solve), so they agree only to round-off: a few ulps of the
largest term in each equation.  With forces up to ~1e7 N against accelerations
of order 1e3 we allow 1e-9 of the largest |dy/dt| component (about 1e4 ulps).
"""

import numpy as np
import pytest

from _support import cfg
from drillvib.model.assembly import assemble
from drillvib.model.kernels import rhs_numba, rhs_python

ROUNDOFF = 1e-9  # see the module docstring

CASES = [
    {},
    {"model.kind": "axial-lateral"},
    {"model.axial_modes": 3, "model.lateral_modes": 3},
    {"model.kind": "axial-lateral", "model.axial_modes": 2, "model.lateral_modes": 4, "contact.stations": 5},
    {"model.cubic_stiffening": False, "bit.law": "time-decay"},
    {"bit.weight": "static", "model.static_axial_equilibrium": False, "wob.bit_factor": 3},
    # Karnopp with a wide band: most sampled states stick (holding torque, saturated or not)
    {"bit.stick_model": "karnopp", "bit.stick_band": 8.0},
    {"bit.stick_model": "karnopp", "bit.stick_band": 8.0, "bit.law": "time-decay", "model.lateral_modes": 2},
]


def _states(m, rng, n=100):
    lay = m.layout
    nq = lay.nq
    for _ in range(n):
        y = rng.normal(size=2 * nq)
        y[lay.alpha] *= 1e-3
        y[lay.beta] *= 0.03
        y[lay.gamma] *= 0.03
        y[nq + lay.alpha.start : nq + lay.gamma.stop] *= 0.5
        if lay.coupled:
            y[lay.table] *= 100.0
            y[lay.bha] *= 100.0
            y[nq + lay.table] = 5.0 + rng.normal()
            y[nq + lay.bha] = 5.0 * rng.normal()
        yield float(rng.uniform(0, 100)), y


@pytest.mark.parametrize("overrides", CASES, ids=[str(i) for i in range(len(CASES))])
def test_compiled_matches_twin(overrides):
    m = assemble(cfg(**overrides))
    rng = np.random.default_rng(12345)
    n_contact = 0
    for t, y in _states(m, rng):
        a = rhs_numba(t, y, m.data)
        b = rhs_python(t, y, m.data)
        np.testing.assert_allclose(a, b, rtol=0, atol=ROUNDOFF * np.max(np.abs(b)))
        v = m.data.Zc @ y[m.layout.beta]
        w = m.data.Zc @ y[m.layout.gamma]
        n_contact += int(np.any(np.hypot(v, w) > m.config.contact.clearance))
    assert n_contact > 5  # the sample really exercises the wall contact


def test_twin_detects_a_changed_term():
    # the comparison can fail: perturb one modal coefficient and it must
    m = assemble(cfg())
    y = next(_states(m, np.random.default_rng(1), 1))[1]
    d2 = m.data._replace(Gr=m.data.Gr * 1.001)
    assert not np.allclose(rhs_numba(1.0, y, d2), rhs_python(1.0, y, m.data), rtol=0, atol=ROUNDOFF * 1e3)
