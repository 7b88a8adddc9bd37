"""Tier 2: energy conservation with every dissipative and driving term off, and the
power balance with all of them on.

Tolerances. DOP853 at rtol = 1e-11 keeps the local error of each step below
rtol |y|; over n steps the energy error is bounded by about n * rtol * E with
n ~ 1e4 here, i.e. 1e-7 E: that is the bound asserted for conservation.  The
power balance integrates the sampled power with the cumulative Simpson rule at
20 kHz; its quadrature error is O(h^4 P'''') on the smooth parts and larger
at each contact edge, where dP/dt jumps.  Measured residual: 5e-7 of the
energy exchanged (the integral of sum |P|); leaving out any one power term
raises it to at least 1.7e-3 (mud drag, the smallest).  The bound 1e-4 sits
between the two, 200x above the measured residual.
"""

import dataclasses

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson

from _support import cfg, conservative, into_the_wall
from drillvib.integrate.reference import integrate
from drillvib.model import energy
from drillvib.model.assembly import assemble
from drillvib.model.initial import initial_state


def _energies(m, res, **kw):
    return energy.mechanical_energy(m, res.t, res.y, **kw)  # vectorised over the samples


# n ~ 4 s / 0.74 ms (the contact-bounded step) ~ 5.4e3 steps at rtol 1e-11: n rtol ~ 5e-8
CONSERVATION = 1e-7


@pytest.mark.parametrize("cubic", [True, False])
def test_coupled_energy_conserved_with_contact(cubic):
    # Hertz impacts, unbalance and gyroscopic exchange with the free BHA angle
    c = conservative(**{"model.cubic_stiffening": cubic})
    m = assemble(c)
    res = integrate(m, into_the_wall(m, initial_state(m)), 4.0, 500.0, method="DOP853", rtol=1e-11, atol=1e-13)
    assert res.status == 0
    assert res.n_entries >= 10  # it really bounced on the wall
    e = _energies(m, res)
    assert np.max(np.abs(e - e[0])) / abs(e[0]) < CONSERVATION


def test_axial_lateral_jacobi_integral_conserved():
    # theta = Omega t prescribed: with e0 = 0 and Pf = 0 the Lagrangian has no explicit time,
    # so T2 - T0 + V (T0 constant, gyroscopic T1 excluded) is conserved
    c = conservative(**{"model.kind": "axial-lateral", "unbalance.eccentricity": 0.0})
    m = assemble(c)
    res = integrate(m, into_the_wall(m, initial_state(m)), 4.0, 500.0, method="DOP853", rtol=1e-11, atol=1e-13)
    e = _energies(m, res)
    assert res.n_entries >= 10
    assert np.max(np.abs(e - e[0])) / abs(e[0]) < CONSERVATION


def test_energy_error_is_integration_error():
    # the drift falls with the tolerance: no term of E is missing (a missing term would not converge)
    c = conservative(**{"model.kind": "axial-lateral", "unbalance.eccentricity": 0.0})
    m = assemble(c)
    drift = []
    for rtol in (1e-9, 1e-11):
        res = integrate(m, into_the_wall(m, initial_state(m)), 2.0, 500.0, method="DOP853", rtol=rtol, atol=rtol * 1e-2)
        e = _energies(m, res)
        drift.append(np.max(np.abs(e - e[0])) / abs(e[0]))
    assert drift[1] < drift[0] / 10  # 100x tighter tolerance; order-8 error shrinks far more than 10x


def test_power_balance_coupled_everything_on():
    # all terms on, fluctuating WOB, contact (starts in the wall), stick-slip-prone bit law
    c = cfg()
    m = assemble(c)
    fs = 20000.0
    res = integrate(m, into_the_wall(m, initial_state(m)), 1.5, fs, method="DOP853", rtol=1e-11, atol=1e-13)
    assert res.status == 0 and res.n_entries >= 1
    e = _energies(m, res, include_wob=False)
    terms = energy.powers(m, res.t, res.y)  # each term an array over the samples
    p = sum(terms.values())
    pabs = sum(np.abs(v) for v in terms.values())
    work = cumulative_simpson(p, x=res.t, initial=0.0)
    exchanged = cumulative_simpson(pabs, x=res.t, initial=0.0)[-1]
    resid = np.max(np.abs((e - e[0]) - work))
    assert resid < 1e-4 * exchanged


def test_powers_are_dissipative_where_they_should_be():
    c = cfg(**{"initial.lateral_displacement": 0.055})
    m = assemble(c)
    y = initial_state(m)
    y[m.layout.nq + m.layout.beta.start] = 0.3  # lateral velocity into the wall
    p = energy.powers(m, 0.0, y)
    for k in ("damping", "drag", "friction", "pipe_damping"):
        assert p[k] <= 0.0, k


@pytest.mark.parametrize("kind", ["coupled", "axial-lateral"])
def test_vectorised_energy_matches_one_state_at_a_time(kind):
    # the same formulas for samples and for one state, at random states (two lateral modes, nine
    # stations, contact at some): agreement to rounding, 1e-13 of the largest magnitude (einsum
    # and the per-state products sum in different orders: measured differences ~1e-16)
    c = cfg(**{"model.kind": kind, "model.lateral_modes": 2})
    m = assemble(c)
    rng = np.random.default_rng(9)
    t = np.linspace(0.0, 1.0, 12)
    Y = initial_state(m) + rng.normal(scale=0.02, size=(t.size, 2 * m.layout.nq))  # 4 and 6 of 12 in contact
    lay = m.layout
    r = np.hypot(Y[:, lay.beta] @ m.data.Zc.T, Y[:, lay.gamma] @ m.data.Zc.T)
    assert 0 < np.sum(np.any(r > m.clearance, axis=1)) < t.size  # some samples in contact, some not
    for f in (energy.kinetic_energy, energy.elastic_energy, energy.wob_potential, energy.mechanical_energy):
        many = f(m, t, Y)
        one = np.array([f(m, a, b) for a, b in zip(t, Y, strict=True)])
        assert many.shape == t.shape and isinstance(f(m, t[0], Y[0]), float)
        np.testing.assert_allclose(many, one, rtol=0, atol=1e-13 * np.max(np.abs(one)), err_msg=f.__name__)
    many = energy.powers(m, t, Y)
    for k, v in many.items():
        one = np.array([energy.powers(m, a, b)[k] for a, b in zip(t, Y, strict=True)])
        np.testing.assert_allclose(v, one, rtol=0, atol=1e-13 * max(np.max(np.abs(one)), 1e-300), err_msg=k)
    # the mass matrix's quadratic form is the kinetic energy
    nq = m.layout.nq
    Mm = energy.mass_matrix(m, t, Y)
    T2 = 0.5 * np.einsum("ni,nij,nj->n", Y[:, nq:], Mm, Y[:, nq:])
    np.testing.assert_allclose(T2, energy.kinetic_energy(m, t, Y), rtol=1e-12)


@pytest.mark.slow
def test_power_balance_of_a_bha_with_every_term_on():
    """The whole BHA in a 30 degree hole: gravity (V_g), every station's own clearance and stiffness
    (an undergauge contact stabilizer with its own blade stiffness), drag on its own quadrature,
    friction, the drive, stick-slip-prone bit law, fluctuating WOB.

    Bound 1e-6 of the energy exchanged: measured residual 4e-9; leaving out the smallest
    power (mud drag) raises it to 2.4e-5 (damping 6.8e-5, WOB 5.5e-4, the others 1e-2 and
    more), so the bound sits between, 200x above the measurement.
    """
    from drillvib.config.toml import override, preset

    c = override(preset("land-12in"), {"model.kind": "coupled", "model.lateral_modes": 3, "hole.inclination": "30 deg",
                                       "string.sections.3.support": "contact", "string.sections.3.blade_diameter": "12 in",
                                       "string.sections.3.contact_stiffness": 2e10})  # fmt: skip
    m = assemble(c)
    assert np.any(m.data.gX) and np.unique(m.data.khz).size == 2
    # the whole 1 mm perturbation across the low side, which the default start scales down to keep the wall
    # load near its static value (model.initial.PERTURBATION_LOAD): here it makes the contacts whose power is checked
    y0 = initial_state(dataclasses.replace(m, initial_lateral_displacement=0.0))
    y0[m.layout.gamma.start] += 1e-3
    res = integrate(m, y0, 0.5, 20000.0, method="DOP853", rtol=1e-11, atol=1e-13)
    assert res.status == 0 and res.n_entries >= 1
    e = _energies(m, res, include_wob=False)
    terms = energy.powers(m, res.t, res.y)
    assert terms["drag"].any() and terms["friction"].any()
    work = cumulative_simpson(sum(terms.values()), x=res.t, initial=0.0)
    exchanged = cumulative_simpson(sum(np.abs(v) for v in terms.values()), x=res.t, initial=0.0)[-1]
    assert np.max(np.abs((e - e[0]) - work)) < 1e-6 * exchanged
