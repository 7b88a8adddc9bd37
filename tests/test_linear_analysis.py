"""Linear analysis (issue 4): Campbell diagram, critical speeds, Floquet, torsional stability, CLI.

Tiers (house style): 1 = consistency of each piece with the simulated model and with
its own definition; 2 = independent solutions (closed forms, Mathieu transition curves,
Hill's infinite determinant, the fixed-table limit of the torsional chain);
4 = the paper's findings at the tolerance they support.  Every tolerance says why.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from scipy.special import mathieu_a, mathieu_b

from _support import cfg
from drillvib.analysis import campbell as cb
from drillvib.analysis import floquet as fq
from drillvib.analysis import modal as linear
from drillvib.analysis import torsion as ts
from drillvib.analysis import whirl
from drillvib.cli.main import main
from drillvib.model.assembly import assemble
from drillvib.model.kernels import rhs_numba
from drillvib.model.statics import lateral_stiffness
from drillvib.physics import forces

# --------------------------------------------------------------------------- helpers


def one_mode_mathieu_boundaries(system: fq.LateralSystem, r: int) -> tuple[float, float]:
    """Edges (in nu = n Omega) of tongue r of m q'' + (k + Pf g sin nu t) q = 0, from the Mathieu curves.

    With nu t = 2z + pi/2 the equation is y'' + (a - 2 q cos 2z) y = 0 with
    a = 4k/(m nu^2), q = 2 Pf g/(m nu^2) (sign of q immaterial): a/q = 2k/(|Pf| g) is fixed,
    so the edges are where the ray a = kappa q meets b_r(q) and a_r(q).
    """
    m, k, g = system.mass[0, 0], system.stiffness[0, 0], system.geometric[0, 0]
    kappa = 2.0 * k / (abs(system.fluctuation) * g)
    out = []
    for curve in (mathieu_b, mathieu_a):
        q = scipy.optimize.brentq(lambda q, c=curve: c(r, q) - kappa * q, 1e-9, 50.0, xtol=1e-15)
        out.append(2.0 * math.sqrt(k / (m * kappa * q)))
    return min(out), max(out)


def hill_max_multiplier(system: fq.LateralSystem, speed: float, n: int, harmonics: int = 12) -> float:
    """|mu|max from Hill's infinite determinant of the complex-coordinate equation (independent of Phi(T)).

    z = beta + i gamma obeys M z'' + (C - 2i Omega G) z' + (K0 + Pf (S sin nu t + Sc cos nu t)) z = 0;
    z = e^{s t} sum_k c_k e^{i k nu t} gives a quadratic eigenproblem in s; mu = exp(s T) for the
    exponents in the central strip |Im s| <= nu/2 (the truncation spoils only the outer ones).
    """
    N, nu = system.n_modes, n * speed
    M, K0 = system.mass, system.stiffness
    D = system.damping - 2j * speed * system.gyroscopic
    S, Sc = fq.parametric_stiffness(system, nu)
    lower = system.fluctuation * (S / 2j + Sc / 2)  # multiplies c_{k-1}
    upper = system.fluctuation * (-S / 2j + Sc / 2)  # multiplies c_{k+1}
    ks = np.arange(-harmonics, harmonics + 1)
    nb = ks.size
    Cb = np.zeros((nb * N, nb * N), complex)
    Kb = np.zeros_like(Cb)
    for i, k in enumerate(ks):
        b = slice(i * N, (i + 1) * N)
        Cb[b, b] = 2j * k * nu * M + D
        Kb[b, b] = -((k * nu) ** 2) * M + 1j * k * nu * D + K0
        if i > 0:
            Kb[b, slice((i - 1) * N, i * N)] = lower
        if i < nb - 1:
            Kb[b, slice((i + 1) * N, (i + 2) * N)] = upper
    Mb = np.kron(np.eye(nb), M).astype(complex)
    Z, I = np.zeros_like(Mb), np.eye(nb * N)
    ev = scipy.linalg.eigvals(np.block([[Z, I], [-Kb, -Cb]]), np.block([[I, Z], [Z, Mb]]))
    ev = ev[np.abs(ev.imag) <= 0.5 * nu * (1 + 1e-9)]
    return float(np.exp(ev.real.max() * 2.0 * math.pi / nu))


# --------------------------------------------------------------------------- Floquet, tier 1


@pytest.mark.parametrize("axial_response", [False, True])
def test_state_matrix_is_the_kernels_linearisation(axial_response):
    # A(t) must be the Jacobian of the simulated axial-lateral equations (rhs_numba) with
    # respect to the lateral state, about beta = gamma = 0 and the axial state the linearisation
    # assumes (alpha = 0, or its steady forced response).  No drag (its derivative at zero speed
    # is zero but a finite difference sees -c |h|); the cubic term leaves an O(h^2 k3) error:
    # with h = 1e-6 m that is 1e-5 N/m against stiffnesses ~1e5 N/m, so rtol 1e-8 of max|A|.
    om, n = 3.9, 3
    c = cfg(
        **{
            "model.kind": "axial-lateral",
            "model.lateral_modes": 2,
            "model.axial_modes": 2,
            "mud.drag_coefficient": 0.0,
            "wob.bit_factor": n,
            "operation.rotary_speed": om,
        }
    )
    m = assemble(c)
    sysm = fq.lateral_system(m, axial_response=axial_response)
    A0, As, Ac = fq.state_matrices(sysm, om, n)
    Ma, N = m.layout.n_axial, m.layout.n_lateral
    nq = Ma + 2 * N
    nu = n * om
    if axial_response:
        H = sysm.axial_stiffness - nu**2 * sysm.axial_mass + 1j * nu * sysm.axial_damping
        amp = np.linalg.solve(H, sysm.axial_load.astype(complex)) * sysm.fluctuation
    for t in (0.1, 0.37, 1.2):
        y = np.zeros(2 * nq)
        if axial_response:
            y[:Ma] = (amp * np.exp(1j * nu * t)).imag
            y[nq : nq + Ma] = (1j * nu * amp * np.exp(1j * nu * t)).imag
        lat = list(range(Ma, nq)) + list(range(nq + Ma, 2 * nq))
        J = np.empty((4 * N, 4 * N))
        for col, idx in enumerate(lat):
            h = 1e-6
            yp, ym = y.copy(), y.copy()
            yp[idx] += h
            ym[idx] -= h
            J[:, col] = (rhs_numba(t, yp, m.data)[lat] - rhs_numba(t, ym, m.data)[lat]) / (2 * h)
        A = A0 + math.sin(nu * t) * As + math.cos(nu * t) * Ac
        np.testing.assert_allclose(J, A, rtol=0, atol=1e-8 * np.abs(A).max())


def test_monodromy_compiled_agrees_with_solve_ivp_and_has_order_8():
    # The fixed-step RK8 against solve_ivp DOP853 at rtol 1e-12 (atol 1e-14) over one period:
    # the default step (0.1 rad of the fastest motion) is measured within 1e-12; allow 1e-9.
    # Order: errors at steps 1.6, 0.8, 0.4 rad over a long period (Omega = 0.5, n = 1: 72 rad of
    # lateral motion) are 2e-4 .. 4e-9, far above round-off, so log2 of their ratios measures the
    # order; DOP853's 8th-order solution must give 7..9 (measured 7.7 and 7.9).
    s = fq.lateral_system(cfg())
    for om, n in ((3.7, 3), (11.43, 1), (0.5, 1)):
        ref = fq.monodromy(s, om, n, method="scipy")
        assert np.abs(fq.monodromy(s, om, n) - ref).max() < 1e-9
    ref = fq.monodromy(s, 0.5, 1, method="scipy")
    err = [np.abs(fq.monodromy(s, 0.5, 1, step_radians=h) - ref).max() for h in (1.6, 0.8, 0.4)]
    orders = np.log2(np.array(err[:-1]) / np.array(err[1:]))
    assert np.all((orders > 7.0) & (orders < 9.0)), orders


def test_liouville_determinant_of_the_monodromy():
    # det Phi(T) = exp(int tr A dt) = exp(-2 tr(Ml^-1 Cl) T): the gyroscopic and stiffness
    # blocks are traceless.  Integration error ~1e-12 relative: rtol 1e-9.
    s = fq.lateral_system(cfg(**{"model.lateral_modes": 2}))
    for om, n in ((3.8, 3), (6.0, 1)):
        T = 2 * math.pi / (n * om)
        want = math.exp(-2.0 * np.trace(np.linalg.solve(s.mass, s.damping)) * T)
        assert np.linalg.det(fq.monodromy(s, om, n)) == pytest.approx(want, rel=1e-9)


def test_multipliers_do_not_depend_on_the_sign_of_the_fluctuation():
    # -Pf sin(nu t) = Pf sin(nu (t + T/2)): the same monodromy up to similarity.  Both are
    # computed to ~1e-12, so rtol 1e-9.
    s = fq.lateral_system(cfg())
    for om in (3.7, 3.85):
        assert fq.max_multiplier(s, om, 3) == pytest.approx(fq.max_multiplier(s.with_fluctuation(5e4), om, 3), rel=1e-9)


# --------------------------------------------------------------------------- Floquet, tier 2


@pytest.mark.parametrize("n", [1, 3])
def test_floquet_intervals_match_the_mathieu_transition_curves(n):
    # One mode, no gyroscopic term, no damping: m q'' + (k + Pf g sin n Omega t) q = 0 is a Mathieu
    # equation; its tongues r = 1 (n Omega ~ 2 omega), 2 (~ omega), 3 (~ 2 omega / 3) are bounded by
    # b_r and a_r (scipy.special, independent of our integrator).  Our boundaries are Brent roots to
    # xtol 1e-9 rad/s of |mu| - 1 - 1e-6; at an undamped edge |mu| - 1 grows like the square root of
    # the distance, so the threshold moves an edge by ~1e-12 relative.  Measured agreement: 4e-11
    # relative.  rtol 1e-7 leaves room for the Mathieu routines' own accuracy.
    s = fq.lateral_system(cfg()).without(gyroscopic=True, damping=True)
    ivs = fq.instability_intervals(s, n, (3.0 / n, 13.0 / n))
    want = [one_mode_mathieu_boundaries(s, r) for r in (3, 2, 1)]  # ascending speed
    assert len(ivs) == 3
    for iv, (lo, hi) in zip(ivs, want):
        assert iv.low * n == pytest.approx(lo, rel=1e-7)
        assert iv.high * n == pytest.approx(hi, rel=1e-7)
        assert iv.max_multiplier > 1.0 and iv.low < iv.speed_at_max < iv.high


@pytest.mark.parametrize("axial_response", [False, True])
@pytest.mark.parametrize("modes", [1, 2])
def test_max_multiplier_matches_hills_determinant(modes, axial_response):
    # With gyroscopics, damping, two modes and the axial response: |mu|max from the monodromy
    # against Hill's truncated infinite determinant (12 harmonics each side, an eigenvalue method
    # that never integrates).  Measured difference <= 5e-11; rtol 1e-8.  The speeds are in, at the
    # edge of and outside the principal tongues of n = 3 and n = 1.
    s = fq.lateral_system(cfg(**{"model.lateral_modes": modes}), axial_response=axial_response)
    for om, n in ((3.7, 3), (3.81, 3), (3.95, 3), (4.2, 3), (5.725, 1), (11.43, 1), (2.0, 1)):
        assert fq.max_multiplier(s, om, n) == pytest.approx(hill_max_multiplier(s, om, n), rel=1e-8)


def test_damping_shrinks_the_principal_tongue_and_removes_the_higher_ones():
    # Linear damping raises the threshold of every tongue: the damped interval must lie strictly
    # inside the undamped one, with a smaller multiplier, and the narrow tongues r = 2, 3 (undamped
    # |mu|max 1.02 and 1.003) cannot beat the 1 % damping's decay exp(-2 pi zeta omega/nu) ~ 0.94.
    s = fq.lateral_system(cfg())
    damped = fq.instability_intervals(s, 1, (3.0, 13.0))
    undamped = fq.instability_intervals(s.without(damping=True), 1, (3.0, 13.0))
    assert len(damped) == 1 and len(undamped) == 3
    assert undamped[2].low < damped[0].low < damped[0].high < undamped[2].high
    assert damped[0].max_multiplier < undamped[2].max_multiplier


def test_stability_chart():
    # Pf = 0 is a damped linear system: every |mu| < 1.  The unstable set grows with |Pf|
    # (for the principal tongue in this damped system), the chart equals max_multiplier pointwise.
    s = fq.lateral_system(cfg())
    speeds = np.array([3.6, 3.75, 3.82, 3.9, 4.1])
    ds = fq.stability_chart(s, 3, speeds, np.array([0.0, -2.5e4, -5e4, -8e4]))
    assert ds.max_multiplier.dims == ("fluctuation", "rotary_speed")
    assert not ds.unstable.sel(fluctuation=0.0).any()
    u = ds.unstable.values
    assert np.all(u[1:] >= u[:-1]) and u[-1].sum() > u[1].sum()
    assert float(ds.max_multiplier.sel(fluctuation=-5e4, rotary_speed=3.82)) == pytest.approx(
        fq.max_multiplier(s, 3.82, 3),
        rel=1e-12,  # same computation
    )


def test_paper_preset_intervals():
    # Tier 4, paper §3: a three-cone bit (n = 3) at 3.817 rad/s grows (Figs 14-15, parametric
    # resonance) and the n = 1 runs at 4.8, 5.725 and 8 rad/s settle to limit cycles, so 3.817 must
    # lie in an n = 3 interval and none of 4.8, 5.725, 8 in an n = 1 interval.  The principal
    # tongue must be centred near 2 omega / n (within its half-width, ~4 %).
    s = fq.lateral_system(cfg())
    ivs3 = fq.instability_intervals(s, 3)
    assert any(iv.low < 3.817 < iv.high for iv in ivs3)
    ivs1 = fq.instability_intervals(s, 1)
    for om in (4.8, 5.725, 8.0):
        assert not any(iv.low <= om <= iv.high for iv in ivs1)
    w = linear.lateral_natural_frequencies(assemble(cfg()))[0]
    assert any(abs(iv.speed_at_max - 2 * w) < 0.04 * 2 * w for iv in ivs1)


# --------------------------------------------------------------------------- Campbell


@pytest.mark.parametrize("modes", [1, 3])
def test_campbell_at_zero_speed_equals_the_modal_frequencies(modes):
    # At Omega = 0 both whirl directions are the non-rotating frequencies of (K0, Ml); two
    # eigen-solvers of the same matrices (the gyroscopic pencil vs eigh) agree to ~1e-14: rtol 1e-10.
    m = assemble(cfg(**{"model.lateral_modes": modes}))
    ds = cb.campbell(m, [0.0, 1.0])
    want = linear.lateral_natural_frequencies(m)
    for d in cb.DIRECTIONS:
        np.testing.assert_allclose(ds.frequency.sel(rotary_speed=0.0, direction=d).values, want, rtol=1e-10)


def rayleigh_whirl(k, sec, l1, P, spin):
    """Closed-form whirl of the uniform simply supported Rayleigh beam, mode k (forward, backward) [rad/s]."""
    q = k * math.pi / l1
    m = sec.density * sec.area + sec.density * sec.second_moment * q**2
    g = 2 * sec.density * sec.second_moment * q**2 * spin
    kk = sec.youngs_modulus * sec.second_moment * q**4 + P * q**2
    root = math.sqrt(g * g + 4 * m * kk)
    return (g + root) / (2 * m), (root - g) / (2 * m)


def test_campbell_branches_three_modes():
    # N = 3: forward branches rise and backward fall with speed (strictly), each equals the closed
    # form of the Rayleigh beam (quadrature error of the modal integrals < 1e-12: rtol 1e-10), and
    # the uniform collar's modes do not mix (diagonal modal matrices), so MAC = 1 to round-off and
    # the tracked branch k is mode k at every speed.
    c = cfg(**{"model.lateral_modes": 3})
    speeds = np.linspace(0.0, 60.0, 61)
    ds = cb.campbell(c, speeds)
    f = ds.frequency
    assert np.all(np.diff(f.sel(direction="forward").values, axis=0) > 0)
    assert np.all(np.diff(f.sel(direction="backward").values, axis=0) < 0)
    assert float(ds.mac.min()) > 1 - 1e-12
    for k in (1, 2, 3):
        for om in (0.0, 15.0, 60.0):
            fw, bw = rayleigh_whirl(k, c.collar, c.span.stabilizer_position, c.wob.static, om)
            assert float(f.sel(rotary_speed=om, direction="forward", mode=k)) == pytest.approx(fw, rel=1e-10)
            assert float(f.sel(rotary_speed=om, direction="backward", mode=k)) == pytest.approx(bw, rel=1e-10)
        v = ds.shape.sel(direction="forward", mode=k).values  # (speed, dof)
        assert np.all(np.argmax(np.abs(v), axis=1) == k - 1)
    np.testing.assert_allclose(ds.split.values, (f.sel(direction="forward") - f.sel(direction="backward")).values)
    np.testing.assert_allclose(ds.excitation.sel(order=1).values, speeds)


def test_tracking_follows_a_crossing():
    # Two uncoupled modes, omega = 1 and 2, the first with a strong gyroscopic term (G/M = 1): its
    # forward whirl Omega + sqrt(Omega^2 + 1) crosses the second (constant 2) at Omega = 0.75.
    # Sorting would swap the labels there; tracking by MAC must keep each branch on its closed form.
    K, M, G = np.diag([1.0, 4.0]), np.eye(2), np.diag([1.0, 0.0])
    speeds = np.linspace(0.0, 2.0, 41)
    tr = cb.track_branches(K, M, G, speeds)
    fw = tr["frequency"][:, 0, :]
    np.testing.assert_allclose(fw[:, 0], speeds + np.sqrt(speeds**2 + 1), rtol=1e-12)
    np.testing.assert_allclose(fw[:, 1], 2.0, rtol=1e-12)
    assert np.any(fw[:, 0] > fw[:, 1])  # the crossing is inside the range


def test_mode_shapes_are_the_sine_modes():
    # Uncoupled uniform span: mode k along the span is sin(k pi s / l1) (largest modal component > 0).
    c = cfg(**{"model.lateral_modes": 3})
    ds = cb.lateral_mode_shapes(c, rotary_speed=5.0)
    s = ds.position.values
    l1 = c.span.stabilizer_position
    for k in (1, 2, 3):
        want = np.sin(k * math.pi * s / l1)
        for d in cb.DIRECTIONS:
            np.testing.assert_allclose(ds.deflection.sel(direction=d, mode=k).values, want, atol=1e-12)


def test_critical_speed_rows_satisfy_their_conditions():
    # Each row is checked against whirl.whirl_frequencies at the row's speed (an independent
    # eigen-solve): unbalance Omega = w_f, bit n Omega = w_f or w_b, parametric n Omega = w_f + w_b.
    # Both solve the same matrices: residual rtol 1e-9.  Axial/torsional rows are omega / n.
    m = assemble(cfg())
    rows = cb.critical_speeds(m)
    kinds = {r.kind for r in rows}
    assert kinds == {"unbalance", "bit", "parametric", "axial", "torsional"}
    for r in rows:
        bw, fw = whirl.whirl_frequencies(m, r.rotary_speed)
        n = r.order
        if r.kind == "unbalance" or (r.kind == "bit" and r.branch == "forward"):
            assert n * r.rotary_speed == pytest.approx(fw[r.mode - 1], rel=1e-9)
        elif r.kind == "bit":
            assert n * r.rotary_speed == pytest.approx(bw[r.mode - 1], rel=1e-9)
        elif r.kind == "parametric":
            assert n * r.rotary_speed == pytest.approx(fw[r.mode - 1] + bw[r.mode - 1], rel=1e-9)
    unb = [r for r in rows if r.kind == "unbalance"]
    assert unb[0].rotary_speed == pytest.approx(whirl.critical_whirl_speeds(m)[0], rel=1e-12)
    # one parametric-speed formula: the table's rows are what ``drillvib modes`` reports, to the bit
    summary = linear.parametric_resonance_speeds(m)
    for n in (1, 2, 3):
        par = [r for r in rows if r.kind == "parametric" and r.order == n and r.mode == 1][0]
        assert par.rotary_speed == summary[str(n)]
    assert [r.rotary_speed for r in rows] == sorted(r.rotary_speed for r in rows)


def test_one_whirl_solver_and_the_exact_parametric_speed():
    # signed_whirl_roots and whirl_modes read the same eigenproblem: equal to the last bit
    m = assemble(cfg(**{"model.lateral_modes": 3}))
    K, M, G = lateral_stiffness(m), m.Ml, m.data.Gr
    for om in (0.0, 5.725, 40.0):
        f, _ = whirl.whirl_modes(K, M, G, om)
        np.testing.assert_array_equal(whirl.signed_whirl_roots(K, M, G, om), np.concatenate([f[0], -f[1]]))
    # the exact speed differs from 2 omega_1 / n by the gyroscopic correction, (G/M Omega/omega)^2
    # ~ 1e-8 relative here: above the Brent tolerance (1e-14), below 1e-6
    w1 = linear.lateral_natural_frequencies(m)[0]
    for n in (1, 3):
        exact = whirl.parametric_speed(K, M, G, n, 0)
        fw, bw = whirl.whirl_modes(K, M, G, exact)[0]
        assert n * exact == pytest.approx(fw[0] + bw[0], rel=1e-12)
        assert 1e-10 < abs(exact / (2 * w1 / n) - 1) < 1e-6
        # Floquet's refinement grid is centred on the same speeds (rounded to 1e-12 rad/s)
        assert np.min(np.abs(fq.predicted_resonances(fq.lateral_system(m), n) - exact)) <= 1e-12
    # the unbalance resonance is the order-1 forward synchronous speed
    np.testing.assert_array_equal(whirl.critical_whirl_speeds(m), whirl.synchronous_speeds(K, M, G, 1.0, 1.0))


# --------------------------------------------------------------------------- torsion


@pytest.mark.parametrize("stick", ["regularised", "karnopp"])
@pytest.mark.parametrize("law", ["velocity-weakening", "time-decay"])
def test_bit_torque_slope_is_the_derivative_of_the_law(law, stick):
    # Against a central difference of the law the kernel uses (forces.bit_torque with its tanh sign,
    # or forces.karnopp_bit_torque, whose sliding branch has the exact sign outside the 1e-3 rad/s
    # stick band): step 1e-5 rad/s, truncation h^2 T'''/6 ~1e-8 of T' at the steepest point (tanh
    # at 0.4 of its scale); rtol 1e-6.  Near zero speed the tanh regularisation dominates (slope < 0,
    # the regularised stick); at 5.725 rad/s the velocity-weakening law gives
    # W ft gamma e^{-gamma Omega} > 0 and the time-decay law ~0.
    c = cfg(**{"bit.law": law, "bit.stick_model": stick})
    P = c.wob.static
    kw = dict(f0=c.bit.f0, ft=c.bit.ft, decay=c.bit.gamma, law=law)

    def T(w):
        if stick == "karnopp":
            return forces.karnopp_bit_torque(w, 1e9, P, 0.0, band=c.bit.stick_band, **kw)
        return forces.bit_torque(w, 1e9, P, speed_scale=c.bit.regularisation_speed, **kw)

    for om in (0.02, 0.1, 5.725):
        h = 1e-5
        fd = (T(om + h) - T(om - h)) / (2 * h)
        got = ts.bit_torque_slope(assemble(c).p, P, om, time=1e9)
        assert got == pytest.approx(float(fd), rel=1e-6, abs=1e-9)
    s = ts.bit_torque_slope(assemble(c).p, P, 5.725)
    if law == "velocity-weakening":
        assert s == pytest.approx(1e5 * c.bit.ft * c.bit.decay * math.exp(-c.bit.decay * 5.725), rel=1e-12)
    else:
        assert abs(s) < 1e-12


def test_undamped_torsional_eigenvalues_are_the_natural_frequencies():
    # No drive damping, no pipe damping, ft = f0 = 0 (zero bit slope): eigenvalues are +-i omega_k
    # of linear.torsional_natural_frequencies (same matrices, different solver: rtol 1e-10) with
    # real parts at round-off (< 1e-12 omega): the verdict is 'marginal'.
    c = cfg(**{"drive.damping": 0.0, "torsion.pipe_damping": 0.0, "bit.ft": 0.0, "bit.f0": 0.0})
    m = assemble(c)
    ev = ts.torsional_eigenvalues(m, 5.725)
    want = linear.torsional_natural_frequencies(m)
    np.testing.assert_allclose(np.sort(np.abs(ev.imag))[::2], want, rtol=1e-10)
    np.testing.assert_allclose(np.sort(np.abs(ev.imag))[1::2], want, rtol=1e-10)
    assert np.abs(ev.real).max() < 1e-12 * want.max()
    assert ts.torsional_stability(m, 5.725).verdict == "marginal"


def test_stability_flips_where_the_bit_slope_beats_the_pipe_damping():
    # With the rotary table held (J_T = 1e7 kg m^2, 1.8e5 times J_C) the BHA mode is
    # J_C x'' + (c_dp - s) x' + K_dp x = 0: unstable exactly when s > c_dp, growing at (s - c_dp)/(2 J_C).
    # The table's residual motion shifts the threshold by O(J_C/J_T) (measured s* = c_dp (1 + 1.1e-5)),
    # so s = c_dp (1 -/+ 1e-3) must give stable/unstable; s is set through bit.ft, which also checks
    # the slope formula.  Growth rates: abs tolerance 5e-5 1/s covers that shift (2e-5 1/s).
    base = cfg(**{"drive.table_inertia": 1e7})
    cdp, om, W, gam = base.torsion.pipe_damping, 5.725, -base.wob.static, base.bit.decay
    m = assemble(base)
    jc = m.bha_inertia
    assert ts.critical_bit_slope(m) == pytest.approx(cdp, rel=1e-4)
    for f, verdict in ((1 - 1e-3, "stable"), (1 + 1e-3, "unstable")):
        ft = f * cdp / (W * gam * math.exp(-gam * om))
        r = ts.torsional_stability(cfg(**{"drive.table_inertia": 1e7, "bit.ft": ft}), om)
        assert r.verdict == verdict
        assert r.bha_mode_growth_rate == pytest.approx((f - 1) * cdp / (2 * jc), abs=5e-5)
        assert r.bha_mode_frequency == pytest.approx(math.sqrt(m.pipe_stiffness / jc), rel=1e-3)
    # the preset (finite table): the verdict flips at critical_bit_slope, which exceeds c_dp
    # because the table's drive adds damping; brentq located it to 1e-10
    m = assemble(cfg())
    sstar = ts.critical_bit_slope(m)
    assert sstar > cdp
    assert ts.torsional_stability(m, 5.725, bit_slope=sstar * (1 - 1e-6)).verdict == "stable"
    assert ts.torsional_stability(m, 5.725, bit_slope=sstar * (1 + 1e-6)).verdict == "unstable"


def test_paper_preset_is_torsionally_stable_at_the_papers_speeds():
    # docs/parameters.md chose c_dp = 200 N m s/rad so that steady rotation is linearly stable
    # (BHA-mode real parts about -0.83 to -0.93 1/s for 3.8-8 rad/s); check the verdict and that range.
    ds = ts.torsional_stability_sweep(cfg(), [4.8, 5.725, 8.0])
    assert bool(ds.stable.all())
    assert np.all((ds.bha_mode_growth_rate > -0.95) & (ds.bha_mode_growth_rate < -0.8))
    assert np.all(ds.bit_slope < ds.attrs["critical_bit_slope"])


# --------------------------------------------------------------------------- CLI


def test_cli_stability_json(capsys):
    # --range around the n = 3 tongue: the CLI's plumbing and output, at half the scan of the
    # full range (the full-range intervals are test_paper_preset_intervals)
    rc = main(["stability", "--json", "--preset", "paper", "--bit-factor", "3", "--range", "3", "5"])
    out, _ = capsys.readouterr()
    assert rc == 0
    d = json.loads(out)
    ivs = d["instability_intervals_rad_s"]
    assert d["bit_factor"] == 3 and len(ivs) == len(d["max_multipliers"]) >= 1
    assert all(len(p) == 2 and p[0] < p[1] for p in ivs)
    assert any(lo < 3.817 < hi for lo, hi in ivs)
    assert all(mu > 1 for mu in d["max_multipliers"])
    kinds = {r["kind"] for r in d["critical_speeds"]}
    assert {"unbalance", "bit", "parametric", "axial", "torsional"} <= kinds
    assert d["torsional_stability"]["verdict"] == "stable"
    assert d["torsional_stability"]["rotary_speed_rad_s"] == pytest.approx(5.725)


def test_cli_stability_default_bit_factor_and_text(capsys):
    rc = main(["stability", "--set", "wob.bit_factor=1", "--range", "10", "13"])
    out, _ = capsys.readouterr()
    assert rc == 0 and "bit factor 1" in out and "critical speeds" in out and "torsion" in out


@pytest.mark.parametrize(
    "args,needle",
    [
        (["stability", "--bit-factor", "0"], "bit factor"),
        (["stability", "--bit-factor", "three"], "--bit-factor"),
        (["stability", "--set", "wob.static=1"], "wob.static"),
        (["stability", "--range", "5", "1"], "--range"),
        (["stability", "--preset", "nope"], "nope"),
    ],
)
def test_cli_stability_bad_input(capsys, args, needle):
    rc = main(args)
    out, err = capsys.readouterr()
    assert rc == 2
    assert err.startswith("drillvib: error:") and needle in err
    assert len(err.strip().splitlines()) == 1


def test_cli_axial_response_narrows_the_tongue(capsys):
    # the forced axial modes add their own strain to the parametric stiffness; for the
    # preset it partly offsets P(t) G_l (measured: [11.05, 11.85] inside [10.99, 11.90],
    # docs/analysis-linear.md). The option must reach the analysis and be reported.
    import json

    from drillvib.cli.main import main

    rc = main(["stability", "--json", "--range", "10", "13"])  # the principal n = 1 tongue
    base = json.loads(capsys.readouterr()[0])
    rc2 = main(["stability", "--json", "--axial-response", "--range", "10", "13"])
    full = json.loads(capsys.readouterr()[0])
    assert rc == rc2 == 0
    assert base["axial_response"] is False and full["axial_response"] is True
    (lo, hi), (flo, fhi) = base["instability_intervals_rad_s"][0], full["instability_intervals_rad_s"][0]
    assert lo < flo < fhi < hi
