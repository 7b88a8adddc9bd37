"""Tier 1: each force law on its own, edge cases included."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from drillvib.physics import forces

KH, DC = 6.71e11, 0.05


def test_hertz_zero_below_and_at_clearance():
    assert forces.hertz_normal_force(0.0, DC, KH) == 0.0
    assert forces.hertz_normal_force(DC, DC, KH) == 0.0  # zero penetration: no force
    assert forces.hertz_normal_force(DC - 1e-9, DC, KH) == 0.0


def test_hertz_three_halves_power():
    # F(4d)/F(d) = 4^1.5 = 8 exactly for a 3/2-power law (round-off only: rel 1e-14)
    d = 1e-5
    f1 = forces.hertz_normal_force(DC + d, DC, KH)
    f4 = forces.hertz_normal_force(DC + 4 * d, DC, KH)
    assert f1 == pytest.approx(KH * d**1.5, rel=1e-12)  # r - Dc rounds d to ~1e-12 relative
    assert f4 / f1 == pytest.approx(8.0, rel=1e-10)


@given(st.floats(1e-6, 1e-3))
def test_hertz_potential_is_the_force_integral(pen):
    # dV/dr = F by a central difference with h = 1e-3 pen: truncation ~ (h/pen)^2 / 16 ~ 1e-7,
    # rounding of r +- h: ulp(0.05) / h <= 7e-18 / 1e-9 ~ 1e-8 (relative)
    r, h = DC + pen, 1e-3 * pen
    dv = (forces.hertz_potential(r + h, DC, KH) - forces.hertz_potential(r - h, DC, KH)) / (2 * h)
    assert dv == pytest.approx(forces.hertz_normal_force(r, DC, KH), rel=1e-5)


def test_smooth_sign_limits():
    assert forces.smooth_sign(0.0, 1e-3) == 0.0  # zero slip velocity: no friction
    assert forces.smooth_sign(1.0, 1e-3) == 1.0  # tanh(1000) rounds to 1
    assert forces.smooth_sign(-1.0, 1e-3) == -1.0
    assert forces.smooth_sign(1e-3, 1e-3) == pytest.approx(math.tanh(1.0))


def test_slip_velocity_spin_and_whirl():
    # pure spin, centre at rest: V = R theta_dot
    assert forces.contact_slip_velocity(0.06, 0.0, 0.0, 0.0, 0.1, 5.0) == pytest.approx(0.5)
    # forward whirl at rate w on radius r, no spin: V = r w
    r, w = 0.06, 3.0
    v = forces.contact_slip_velocity(r, 0.0, 0.0, r * w, 0.1, 0.0)
    assert v == pytest.approx(r * w)
    # backward rolling whirl r w = -R Omega: no slip
    assert forces.contact_slip_velocity(r, 0.0, 0.0, -0.1 * 5.0, 0.1, 5.0) == pytest.approx(0.0, abs=1e-15)
    # centre on the axis: whirl term defined as 0
    assert forces.contact_slip_velocity(0.0, 0.0, 1.0, 1.0, 0.1, 2.0) == pytest.approx(0.2)


def test_wall_contact_no_force_without_penetration():
    out = forces.wall_contact_forces(
        0.01, 0.02, 1.0, 1.0, 5.0, clearance=DC, stiffness=KH, friction=0.1, radius=0.1, slip_scale=1e-3
    )
    assert all(float(x) == 0.0 for x in out)


def test_wall_contact_directions_and_dissipation():
    v, w, pen = 0.03, 0.04, 1e-4  # r = 0.05 + pen along (0.6, 0.8)
    s = (DC + pen) / 0.05
    v, w = v * s, w * s
    fx, fy, tq, fn, ft = forces.wall_contact_forces(
        v, w, 0.0, 0.0, 5.0, clearance=DC, stiffness=KH, friction=0.1, radius=0.1, slip_scale=1e-3
    )
    assert fn == pytest.approx(KH * pen**1.5, rel=1e-9)
    # normal part points inwards, along -r_hat
    rh = np.array([v, w]) / math.hypot(v, w)
    th = np.array([-rh[1], rh[0]])
    f = np.array([fx, fy])
    assert f @ rh == pytest.approx(-fn, rel=1e-12)
    # surface moves along +t (spin > 0): friction opposes it, |F_t| = mu F_N
    assert f @ th == pytest.approx(-0.1 * fn, rel=1e-12)
    assert ft == pytest.approx(-0.1 * fn, rel=1e-12)
    assert tq == pytest.approx(0.1 * ft)  # torque = R F_t, resisting the spin
    # friction power F_t V_pc <= 0
    vpc = forces.contact_slip_velocity(v, w, 0.0, 0.0, 0.1, 5.0)
    assert ft * vpc < 0


def test_mud_drag_opposes_velocity_quadratically():
    fx, fy = forces.mud_drag_force_density(np.array([0.3]), np.array([0.4]), 1500.0, 1.0, 0.1)
    # |f| = rho_f C_D R |V|^2 = 1500 * 0.1 * 0.25, along -V
    assert math.hypot(fx[0], fy[0]) == pytest.approx(1500 * 0.1 * 0.25)
    assert fx[0] * 0.3 + fy[0] * 0.4 < 0
    fx0, fy0 = forces.mud_drag_force_density(0.0, 0.0, 1500.0, 1.0, 0.1)
    assert fx0 == 0.0 and fy0 == 0.0


def test_weight_on_bit():
    assert forces.weight_on_bit(0.0, -1e5, -5e4, 1) == -1e5
    assert forces.weight_on_bit(math.pi / 2, -1e5, -5e4, 1) == pytest.approx(-1.5e5)
    assert forces.weight_on_bit(math.pi / 6, -1e5, -5e4, 3) == pytest.approx(-1.5e5)


def test_bit_torque_laws():
    kw = dict(f0=0.0254, ft=0.0762, decay=0.02, speed_scale=0.05)
    w = 1e5
    # zero speed: no torque (regularised sign is 0)
    assert forces.bit_torque(0.0, 0.0, -w, **kw) == 0.0
    # sliding: -W (f0 + ft exp(-gamma |w|)) sgn(w); tanh(5/0.05) rounds to 1
    assert forces.bit_torque(5.0, 0.0, -w, **kw) == pytest.approx(-w * (0.0254 + 0.0762 * math.exp(-0.1)))
    assert forces.bit_torque(-5.0, 0.0, -w, **kw) == pytest.approx(w * (0.0254 + 0.0762 * math.exp(-0.1)))
    # velocity weakening: |T| decreases with speed
    assert abs(forces.bit_torque(8.0, 0.0, -w, **kw)) < abs(forces.bit_torque(2.0, 0.0, -w, **kw))
    # time-decay: depends on t, not on the speed magnitude
    td = dict(kw, law="time-decay")
    assert forces.bit_torque(2.0, 10.0, -w, **td) == pytest.approx(forces.bit_torque(8.0, 10.0, -w, **td))
    assert forces.bit_torque(5.0, 10.0, -w, **td) == pytest.approx(-w * (0.0254 + 0.0762 * math.exp(-0.2)))
    # bit off bottom (tension): no torque
    assert forces.bit_torque(5.0, 0.0, 1e4, **kw) == 0.0
    with pytest.raises(ValueError):
        forces.bit_torque(5.0, 0.0, -w, law="nope", **kw)


def test_bit_friction_is_the_one_choice_of_the_law():
    from drillvib.config.choices import BitLaw

    kw = dict(f0=0.0254, ft=0.0762, decay=0.02)
    speed, time = np.array([-3.0, 0.0, 2.0, 8.0]), np.array([0.0, 1.0, 10.0, 50.0])
    # codes (as the kernel record carries them) and labels (as the config spells them) agree exactly
    for law in BitLaw:
        assert np.array_equal(
            forces.bit_friction(speed, time, law=int(law), **kw), forces.bit_friction(speed, time, law=law.label, **kw)
        )
    vw = forces.bit_friction(speed, time, law=BitLaw.VELOCITY_WEAKENING, **kw)
    td = forces.bit_friction(speed, time, law=BitLaw.TIME_DECAY, **kw)
    np.testing.assert_allclose(vw, 0.0254 + 0.0762 * np.exp(-0.02 * np.abs(speed)), rtol=1e-15)
    np.testing.assert_allclose(td, 0.0254 + 0.0762 * np.exp(-0.02 * time), rtol=1e-15)
    # the sliding torques are -W mu_b sgn(omega); the Karnopp static torque is W mu_b at rest
    w = 1e5
    slide = forces.karnopp_bit_torque(speed, time, -w, 0.0, band=1e-3, law="time-decay", **kw)
    np.testing.assert_array_equal(slide[speed != 0], (-w * td * np.sign(speed))[speed != 0])
    held = forces.karnopp_bit_torque(0.0, time, -w, 1e9, band=1e-3, law="time-decay", **kw)
    np.testing.assert_array_equal(held, w * td)


def test_bit_weight_force():
    from drillvib.config.choices import BitWeight

    P = np.array([-1.5e5, -5e4, 2e4])
    assert forces.bit_weight_force(P, -1e5, BitWeight.DYNAMIC) is P
    np.testing.assert_array_equal(forces.bit_weight_force(P, -1e5, "static"), np.full(3, -1e5))
    with pytest.raises(ValueError):
        forces.bit_weight_force(P, -1e5, "nope")


def test_drive_torque():
    assert forces.drive_torque(2.0, 10.0, 5.0, 5.0, 90.0, 1342.0) == pytest.approx(0.0)  # on the reference
    assert forces.drive_torque(0.0, -1.0, 4.0, 5.0, 90.0, 1342.0) == pytest.approx(90.0 + 1342.0)
