"""Tier 2: the compiled right-hand side against its NumPy twin, and its cost.

The two implementations share no code (loops + Schur complement vs matrix
algebra + LU solve), so they agree only to round-off: a few ulps of the
largest term in each equation.  With forces up to ~1e7 N against accelerations
of order 1e3 we allow 1e-9 of the largest |dy/dt| component (about 1e4 ulps).
"""

import numba
import numpy as np
import pytest
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from _support import cfg
from drillvib.model.assembly import assemble
from drillvib.model.borrow import borrowed
from drillvib.model.kernels import rhs_into, rhs_numba, rhs_python, work_size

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


@pytest.mark.parametrize("overrides", CASES, ids=[str(i) for i in range(len(CASES))])
def test_derived_bit_torque_matches_the_twin(overrides):
    # model.derived.bit_torque (vectorised: the compiled kernel's torque with Karnopp's band, the
    # force law otherwise) against the twin's bit torque one state at a time; round-off as above
    # (the holding torque is a Schur complement in one and an LU solve in the other)
    from drillvib.model.derived import bit_torque
    from drillvib.model.kernels import bit_torque_of_state

    m = assemble(cfg(**overrides))
    if not m.layout.coupled:
        pytest.skip("the axial-lateral model has no bit torque in its equations")
    t, Y = zip(*_states(m, np.random.default_rng(7), 40), strict=True)
    t, Y = np.array(t), np.array(Y)
    want = np.array([bit_torque_of_state(a, y, m.data) for a, y in zip(t, Y, strict=True)])
    np.testing.assert_allclose(bit_torque(m, t, Y), want, rtol=0, atol=ROUNDOFF * np.max(np.abs(want)))


def test_derived_series_from_the_force_laws():
    # the contact series of model.derived are the force laws summed over the stations, sample by sample
    from drillvib.model import derived
    from drillvib.physics import forces

    m = assemble(cfg(**{"model.lateral_modes": 2}))
    p, lay = m.data.p, m.layout
    t, Y = zip(*_states(m, np.random.default_rng(3), 30), strict=True)
    t, Y = np.array(t), np.array(Y)
    fn, ft, tq = derived.wall_contact(m, t, Y)
    assert np.count_nonzero(fn) > 5
    for i in range(t.size):
        q, qd = Y[i, : lay.nq], Y[i, lay.nq :]
        z = m.data.Zc
        _, _, tq1, fn1, ft1 = forces.wall_contact_forces(
            z @ q[lay.beta], z @ q[lay.gamma], z @ qd[lay.beta], z @ qd[lay.gamma], qd[lay.bha],
            clearance=p.clearance, stiffness=p.hertz_stiffness, friction=p.friction, radius=p.collar_radius,
            slip_scale=p.slip_speed,
        )  # fmt: skip
        # one station at a time vs all at once: the same products, summed in another order (a few ulps)
        np.testing.assert_allclose([fn[i], ft[i], tq[i]], [fn1.sum(), ft1.sum(), tq1.sum()], rtol=1e-12, atol=1e-9)
    s = derived.series(m, t, Y)
    assert set(s) >= {"contact_force", "bit_torque", "drive_torque", "whirl_speed", "bit_axial_displacement"}
    assert all(v.shape == t.shape for v in s.values())


@numba.njit(cache=True)
def _rhs_of_borrowed(t, y, d):
    out = np.empty(y.shape[0])
    tbit = rhs_into(t, borrowed(y), borrowed(d), out, np.empty(work_size(d)))
    return out, tbit


@intrinsic
def _unreferenced(typingctx, arr):
    """Whether an array has no reference-count handle (null meminfo): what borrowed makes."""

    def codegen(context, builder, signature, args):
        a = context.make_array(signature.args[0])(context, builder, args[0])
        return builder.icmp_unsigned("==", a.meminfo, cgutils.get_null_value(a.meminfo.type))

    return types.boolean(arr), codegen


@numba.njit(cache=True)
def _handles(d, nested):
    b, bn = borrowed(d), borrowed(nested)
    return (_unreferenced(d.Zc), _unreferenced(b.Zc), _unreferenced(b.Bq), _unreferenced(bn[0]),
            _unreferenced(bn[1][0]), _unreferenced(bn[1][1]), _unreferenced(nested[1][1]))  # fmt: skip


def test_borrowed_strips_every_array_and_only_the_copy():
    # every array of a named tuple, of a tuple inside a tuple and of a uniform tuple loses its
    # handle; the originals keep theirs
    m = assemble(cfg())
    got = _handles(m.data, (np.zeros(3), (np.ones(2), np.ones(4))))
    assert got == (False, True, True, True, True, True, False)


@pytest.mark.parametrize("overrides", CASES[:4], ids=[str(i) for i in range(4)])
def test_borrowed_data_gives_the_same_right_hand_side(overrides):
    # model.borrow.borrowed only switches reference counting off: the arrays, and so every
    # operation of the kernel, are the same, so the results agree to the bit (no tolerance)
    m = assemble(cfg(**overrides))
    for t, y in _states(m, np.random.default_rng(11), 20):
        got, _ = _rhs_of_borrowed(t, y, m.data)
        np.testing.assert_array_equal(got, rhs_numba(t, y, m.data))


def test_derived_contact_series_keep_the_force_laws_nan():
    # derived.wall_contact evaluates the force laws only where a station touches; where a
    # velocity is not finite the law's friction is NaN even out of contact, and so is the series
    from drillvib.model import derived
    from drillvib.physics import forces

    m = assemble(cfg())
    lay, d, p = m.layout, m.data, m.data.p
    t, Y = zip(*_states(m, np.random.default_rng(4), 12), strict=True)
    t, Y = np.array(t), np.array(Y)
    Y[:, lay.beta] *= 0.1  # out of contact
    Y[:, lay.gamma] *= 0.1
    Y[3, lay.nq + lay.beta.start] = np.nan
    fn, ft, tq = derived.wall_contact(m, t, Y)
    z = d.Zc[0]
    _, _, tq1, fn1, ft1 = forces.wall_contact_forces(
        Y[:, lay.beta] @ z, Y[:, lay.gamma] @ z, Y[:, lay.nq + lay.beta.start : lay.nq + lay.beta.stop] @ z,
        Y[:, lay.nq + lay.gamma.start : lay.nq + lay.gamma.stop] @ z, Y[:, lay.nq + lay.bha],
        clearance=d.clr[0], stiffness=d.khz[0], friction=p.friction, radius=d.rad[0], slip_scale=p.slip_speed,
    )  # fmt: skip
    assert np.isnan(ft[3]) and np.isnan(tq[3]) and np.count_nonzero(np.isnan(ft)) == 1
    np.testing.assert_array_equal(fn, fn1)
    np.testing.assert_array_equal(ft, ft1)  # NaN where the law's is (one station: the same sums)
