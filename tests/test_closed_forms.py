"""Tier 2: the assembled model against closed-form solutions.

The sine shapes are exact eigenfunctions of the uniform simply supported
Rayleigh beam and of the uniform fixed-free bar, so the assumed-mode
frequencies must equal the closed forms up to the Gauss quadrature error of
the modal integrals (smooth trigonometric integrands with 24-32 nodes per
interval: relative error below 1e-12).  We use rel = 1e-10 for margin.
"""

import math

import numpy as np
import pytest

from _support import cfg, conservative
from drillvib.analysis import modal as linear
from drillvib.analysis import whirl
from drillvib.config.schema import Section, StringGeometry
from drillvib.integrate.reference import integrate
from drillvib.model.assembly import assemble
from drillvib.model.initial import initial_state

QUAD = 1e-10  # see the module docstring


def rayleigh_ss(k, sec, l1, P, spin=0.0):
    """Simply supported Rayleigh beam under axial force P (compression < 0), mode k.

    (rho A + rho I q^2) w^2 -/+ 2 rho I q^2 Omega w - (EI q^4 + P q^2) = 0, q = k pi / l1
    (forward whirl takes the + root of the gyroscopic term; Omega = 0: plain frequency).
    """
    q = k * math.pi / l1
    m = sec.density * sec.area + sec.density * sec.second_moment * q**2
    g = 2 * sec.density * sec.second_moment * q**2 * spin
    kk = sec.youngs_modulus * sec.second_moment * q**4 + P * q**2
    fwd = (g + math.sqrt(g * g + 4 * m * kk)) / (2 * m)
    bwd = (-g + math.sqrt(g * g + 4 * m * kk)) / (2 * m)
    return fwd, bwd


@pytest.mark.parametrize("n_modes", [1, 3])
def test_rayleigh_beam_under_axial_load(n_modes):
    c = cfg(**{"model.lateral_modes": n_modes})
    m = assemble(c)
    got = linear.lateral_natural_frequencies(m)
    want = [rayleigh_ss(k, c.collar, c.span.stabilizer_position, c.wob.static)[0] for k in range(1, n_modes + 1)]
    np.testing.assert_allclose(got, want, rtol=QUAD)


def test_paper_calibration_anchors():
    # Done-when of issue 2: 5.725 rad/s and 3.817 rad/s within 0.1 % (paper §3)
    s = linear.modes_summary(cfg())
    assert s["lateral_natural_frequency_rad_s"] == pytest.approx(5.725, rel=1e-3)
    assert s["parametric_resonance_speed_rad_s"]["3"] == pytest.approx(3.817, rel=1e-3)
    assert s["critical_whirl_speed_rad_s"] == pytest.approx(5.725, rel=1e-3)


def test_gyroscopic_whirl_branches():
    c = cfg()
    m = assemble(c)
    for spin in (0.0, 5.725, 50.0):
        bwd, fwd = whirl.whirl_frequencies(m, spin)
        f_ref, b_ref = rayleigh_ss(1, c.collar, c.span.stabilizer_position, c.wob.static, spin)
        assert fwd[0] == pytest.approx(f_ref, rel=QUAD)
        assert bwd[0] == pytest.approx(b_ref, rel=QUAD)
    b50, f50 = whirl.whirl_frequencies(m, 50.0)
    assert f50[0] > b50[0]  # gyroscopic stiffening of forward whirl


def test_buckling_load():
    c = cfg(**{"model.lateral_modes": 2})
    m = assemble(c)
    want = math.pi**2 * c.collar.youngs_modulus * c.collar.second_moment / c.span.stabilizer_position**2
    assert linear.buckling_load(m) == pytest.approx(want, rel=QUAD)
    assert c.buckling_load == pytest.approx(want, rel=1e-15)


def test_uniform_fixed_free_bar():
    sec = Section(name="collar", outer_diameter=0.2, inner_diameter=0.05, length=1000.0)
    c = cfg(**{"model.axial_modes": 4})
    from dataclasses import replace

    c = replace(c, string=StringGeometry(sections=(sec,)))
    m = assemble(c)
    cbar = math.sqrt(sec.youngs_modulus / sec.density)
    want = [(2 * i - 1) * math.pi * cbar / (2 * sec.length) for i in range(1, 5)]
    np.testing.assert_allclose(linear.axial_natural_frequencies(m), want, rtol=QUAD)


def test_two_dof_torsional_chain():
    c = cfg()
    m = assemble(c)
    jt, jc, kdp, kup = m.table_inertia_total, m.bha_inertia, m.pipe_stiffness, c.drive.stiffness
    # det(K - w^2 J) = 0: jt jc w^4 - ((kup + kdp) jc + kdp jt) w^2 + kup kdp = 0
    b = (kup + kdp) * jc + kdp * jt
    disc = math.sqrt(b * b - 4 * jt * jc * kup * kdp)
    want = sorted(math.sqrt((b + s * disc) / (2 * jt * jc)) for s in (-1, 1))
    np.testing.assert_allclose(linear.torsional_natural_frequencies(m), want, rtol=1e-12)


def _period(t, x):
    """Mean period from upward zero crossings, each located by linear interpolation."""
    i = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    assert i.size >= 2, "fewer than two upward zero crossings: no period to measure"
    tc = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    return float(np.mean(np.diff(tc)))


def test_simulated_lateral_free_vibration_period():
    # non-rotating, undamped, no unbalance, tiny amplitude (cubic terms ~1e-9 relative)
    c = cfg(
        **{
            "model.kind": "axial-lateral",
            "operation.rotary_speed": 0.0,
            "unbalance.eccentricity": 0.0,
            "damping.lateral_ratio": 0.0,
            "damping.axial_ratio": 0.0,
            "mud.drag_coefficient": 0.0,
            "wob.fluctuation": 0.0,
            "initial.lateral_displacement": 1e-5,
        }
    )
    m = assemble(c)
    # 3.5 s: three upward crossings, two periods of 1.10 s (the error does not shrink with more:
    # measured -7.03e-9 relative at 3.5 s and at 12 s, the cubic terms; at a third of the cost)
    res = integrate(m, initial_state(m), 3.5, 2000.0, method="DOP853", rtol=1e-10, atol=1e-14)
    per = _period(res.t, res.y[:, m.layout.beta.start])
    want = 2 * math.pi / rayleigh_ss(1, c.collar, c.span.stabilizer_position, c.wob.static)[0]
    # linear interpolation of the crossings at 2 kHz: error ~ (dt w)^2 x''/x' ~ 1e-6 of a period
    assert per == pytest.approx(want, rel=1e-5)


def test_simulated_torsional_free_vibration():
    # free torsional chain: motor reference at rest (Omega = 0), so K_up is a spring to ground;
    # no damping, no bit torque, span at rest
    c = conservative(
        **{
            "drive.stiffness": 90.0,
            "operation.rotary_speed": 0.0,
            "initial.lateral_displacement": 0.0,
            "unbalance.eccentricity": 0.0,
        }
    )
    m = assemble(c)
    y0 = initial_state(m)
    lay = m.layout
    nq = lay.nq
    # excite the higher mode: lambda and phi_T in opposite directions, zero mean speed
    y0[nq + lay.table], y0[nq + lay.bha] = 0.0, 0.0
    y0[lay.table], y0[lay.bha] = 0.0, 0.0
    J = np.diag([m.table_inertia_total, m.bha_inertia])
    K = np.array([[90.0 + m.pipe_stiffness, -m.pipe_stiffness], [-m.pipe_stiffness, m.pipe_stiffness]])
    import scipy.linalg

    w2, vec = scipy.linalg.eigh(K, J)
    y0[lay.table], y0[lay.bha] = 0.01 * vec[:, 1]
    # 4.5 s: three upward crossings, two periods of 1.41 s (measured error 1e-12 relative, 2e-13 over 10 s)
    res = integrate(m, y0, 4.5, 2000.0, method="DOP853", rtol=1e-10, atol=1e-14)
    per = _period(res.t, res.y[:, lay.bha])
    assert per == pytest.approx(2 * math.pi / math.sqrt(w2[1]), rel=1e-5)  # as above


def test_axial_slope_near_the_bit_is_the_same_function():
    # cos(k (l - s)) = (-1)^(i+1) sin(k s): the two forms agree to the direct form's
    # cancellation error, eps * l / s ~ 2e-16 * 1000 / 0.1 ~ 2e-12 relative
    from drillvib.physics import shapes

    s = np.linspace(0.1, 20.0, 50)
    for i in (1, 2, 7):
        direct = shapes.axial_shape_dx(1000.0 - s, i, 1000.0)
        np.testing.assert_allclose(shapes.axial_shape_dx_above_bit(s, i, 1000.0), direct, rtol=5e-12)
