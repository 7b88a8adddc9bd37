"""The coded equations of motion against an independent SymPy derivation.

``drillvib.verification`` derives the one-mode (M = N = 1) equations of both
models from the energies and virtual works of docs/model.md §2 (exact shape
integrals, Lagrange's equations, partial velocities).  These tests check

(a) the coded modal matrices of ``drillvib.model.assembly.assemble`` against the exact
    integrals, coefficient by coefficient;
(b) the accelerations of ``kernels.rhs_python`` and ``kernels.rhs_numba``
    against M^-1 f of the derivation at many random states (both models, wall
    contact and free flight, with and without cubic stiffening, both bit laws,
    other geometries), and that the comparison detects a single flipped term;
(c) the gyroscopic sign: the forward whirl frequency rises with spin;
plus the bookkeeping: the compact equations printed in docs/model.md are the
derived ones, and SymPy's own LagrangesMethod gives the same mass matrix and
conservative forcing as the hand-written Lagrange operator.

The SymPy work is cached (functools.cache in drillvib.verification, module-scoped fixtures).
"""

from __future__ import annotations

import dataclasses
import zlib

import numpy as np
import pytest
import sympy as sp

from drillvib.config.schema import Config, Section, Span, StringGeometry
from drillvib.model import kernels
from drillvib.model.assembly import assemble
from drillvib.verification import derivation as D

# (a) Gauss-Legendre quadrature with n nodes integrates an analytic integrand with
# an error ~ (b-a)^(2n+1) (n!)^4 / ((2n+1) ((2n)!)^3) max|f^(2n)|.  The lateral
# integrands have wave numbers <= 4 pi / l1 and 32 nodes on [0, l1]: bound ~1e-57
# relative; the axial ones (wave number pi / l, 24 nodes per section): smaller
# still.  So the coded coefficients differ from the exact ones only by round-off:
# a 24..32-term weighted sum (and one division for the inverses), ~ 32 eps ~ 4e-15
# relative, except the coupling c_al, whose phi'(x) = (pi/2l) cos(pi x / 2l) is
# evaluated at x = l - s near the bit, where cos is near its zero: relative error
# ~ eps l / s, observed 2.5e-14 for l / l1 = 100.  1e-12 leaves a margin of 40.
RTOL_COEF = 1e-12

# (b) Per component, |qdd_kernel - qdd_derived| <= RTOL_ACC * scale, where
# scale = |M^-1| (F + |M| |qdd|) (NumericEOM.scale) and F sums, over the additive
# terms tau of f, |tau| plus the argument sensitivities |dtau/da| A(a) of the
# sin/cos/exp/tanh/Max(., 0) in tau (A(a): sum of |terms of a|; this covers the
# phase n Omega t ~ 1e3 rad late in a run, the penetration r - D_c and the slip
# speed, which are differences of nearly equal numbers).  A backward-stable
# evaluation of M^-1 f has an error of a small multiple of eps * scale: each side
# rounds every term a few times (<~ 10 eps), the kernel's coefficients carry
# <~ 3e-14 (see RTOL_COEF), the 3..5-unknown solve <~ 10 eps.  Together
# <~ 5e-14 (observed <= 6e-16); 1e-12 leaves a margin of ~20 and is still more
# than 6 orders of magnitude below the smallest effect of flipping any one term
# (test_flipped_term_is_detected).
RTOL_ACC = 1e-12
# a flipped term must show up at least this far above the tolerance
DETECT = 1e3 * RTOL_ACC

N_STATES = 60


def _variant(kind: str, geometry: str = "paper", **groups) -> Config:
    """Config of ``kind`` with the named group fields replaced."""
    base = Config()
    if geometry == "other":
        # a different two-section string: 7 3/4 in collar span of 15 m, 5 1/2 in pipe
        base = Config(
            string=StringGeometry(
                sections=(
                    Section(name="collar", outer_diameter=0.197, inner_diameter=0.0714, length=15.0),
                    Section(name="drill pipe", outer_diameter=0.1397, inner_diameter=0.1186, length=1485.0),
                )
            ),
            span=Span(stabilizer_position=15.0),
        )
    groups.setdefault("model", {})
    groups["model"] = {"kind": kind, **groups["model"]}
    # the symbolic model writes sgn(bit speed) as tanh(w / w_eps): pin the regularised form
    # (Karnopp's holding torque is checked against the NumPy twin in test_kernels.py)
    groups["bit"] = {"stick_model": "regularised", **groups.get("bit", {})}
    return dataclasses.replace(base, **{g: dataclasses.replace(getattr(base, g), **kw) for g, kw in groups.items()})


VARIANTS = {
    "coupled": lambda: _variant("coupled"),
    "coupled-no-cubic": lambda: _variant("coupled", model={"cubic_stiffening": False}),
    "coupled-time-decay": lambda: _variant("coupled", bit={"law": "time-decay", "time_decay": 0.05}),
    "coupled-static-weight": lambda: _variant("coupled", bit={"weight": "static", "decay": 0.3}),
    # |Pf| > |P0|: the bit force turns tensile part of the time (W = max(-P, 0) = 0)
    "coupled-3cone-tension": lambda: _variant(
        "coupled",
        wob={"bit_factor": 3, "static": -2e4, "fluctuation": -5e4},
        unbalance={"eccentricity": 0.0},
        model={"static_axial_equilibrium": False},
    ),
    "coupled-other": lambda: _variant(
        "coupled",
        "other",
        bit={"law": "time-decay", "f0": 0.04, "decay": 0.7, "time_decay": 0.5},
        contact={"friction_coefficient": 0.3, "slip_regularisation": 1e-2},
        mud={"drag_coefficient": 1.3},
        unbalance={"eccentricity": 0.01},
        operation={"rotary_speed": 8.0},
        model={"cubic_stiffening": False},
        damping={"axial_ratio": 0.1, "lateral_ratio": 0.05},
        torsion={"pipe_damping": 300.0, "bha_extra_inertia": 20.0},
    ),
    "axial-lateral": lambda: _variant("axial-lateral"),
    "axial-lateral-no-cubic": lambda: _variant(
        "axial-lateral", model={"cubic_stiffening": False}, wob={"bit_factor": 3}
    ),
    "axial-lateral-other": lambda: _variant(
        "axial-lateral",
        "other",
        operation={"rotary_speed": 3.817},
        contact={"friction_coefficient": 0.25},
        model={"static_axial_equilibrium": False},
    ),
}


@pytest.fixture(scope="module")
def derivations():
    return {k: D.derive(k) for k in D.KINDS}


@pytest.fixture(scope="module")
def built(derivations):
    """name -> (cfg, Model, NumericEOM), built once per module."""
    out = {}
    for name, make in VARIANTS.items():
        cfg = make()
        model = assemble(cfg)
        out[name] = (cfg, model, D.numeric(cfg.model.kind, cfg, model.data))
    return out


def random_states(cfg: Config, n: int, seed: int) -> list[tuple[float, np.ndarray]]:
    """(t, y) pairs: a third free, a third in wall contact, a third near the axis.

    A quarter of the states have the contact slip speed |V_pc| and (coupled) the
    bit speed |lambda_dot| inside the tanh regularisation band.
    """
    rng = np.random.default_rng(seed)
    coupled = cfg.model.kind == "coupled"
    nq = 5 if coupled else 3
    dc = cfg.contact.clearance
    R = cfg.collar.outer_radius
    out = []
    for i in range(n):
        q, qd = np.zeros(nq), np.zeros(nq)
        q[0], qd[0] = rng.uniform(-1e-2, 1e-2), rng.uniform(-0.2, 0.2)
        r = (rng.uniform(0.2, 0.98) * dc, rng.uniform(1.0001, 1.04) * dc, rng.uniform(1e-4, 1e-2))[i % 3]
        ph = rng.uniform(0, 2 * np.pi)
        q[1], q[2] = r * np.cos(ph), r * np.sin(ph)
        if coupled:
            q[4] = rng.uniform(-20, 20)
            q[3] = q[4] - rng.uniform(-0.5, 1.5)
            qd[3] = rng.uniform(0, 10)
            qd[4] = rng.uniform(-2, 2) * cfg.bit.regularisation_speed if i % 4 == 0 else rng.uniform(-3, 12)
            thd = qd[4]
        else:
            thd = cfg.operation.rotary_speed
        vr = rng.uniform(-1, 1)  # radial speed
        if i % 4 == 1:  # slip speed V_pc = r phi_dot + R theta_dot within the band
            vt = rng.uniform(-2, 2) * cfg.contact.slip_regularisation - R * thd
        else:
            vt = rng.uniform(-1, 1)
        qd[1] = vr * np.cos(ph) - vt * np.sin(ph)
        qd[2] = vr * np.sin(ph) + vt * np.cos(ph)
        out.append((rng.uniform(0, 100), np.concatenate([q, qd])))
    return out


def _worst(num: D.NumericEOM, fn, states, flip=()) -> float:
    """Largest |qdd_fn - qdd_derived| / scale over the states and components."""
    nq = num.nq
    worst = 0.0
    for t, y in states:
        ref = num.rhs(t, y, flip)
        got = fn(t, y)
        err = np.abs(got[nq:] - ref[nq:]) / num.scale(t, y)
        assert np.array_equal(got[:nq], y[nq:])  # dq/dt = qd
        worst = max(worst, float(err.max()))
    return worst


# --------------------------------------------------------------------------- (a)


def _coded_coefficients(model) -> dict[str, float]:
    d = model.data
    return {
        "m_a": float(model.Ma[0, 0]),
        "1/m_a": float(d.Ma_inv[0, 0]),
        "k_a": float(d.Ka[0, 0]),
        "b_phi": float(d.bphi[0]),
        "m_l": float(model.Ml[0, 0]),
        "1/m_l": float(d.Ml_inv[0, 0]),
        "k_l": float(d.Kl[0, 0]),
        "g_l": float(d.Gl[0, 0]),
        "G": float(d.Gr[0, 0]),
        "e_R": float(d.eR[0]),
        # the kernel integrates the strain fields at the span quadrature points:
        # EA int phi_x zeta_s^2 ds = 2 c_al, EA int zeta_s^4 ds = 2 k_3, rho_f C_D R int |zeta|^3 = d
        "c_al": 0.5 * float(np.sum(d.wEA * d.Fsq[:, 0] * d.Zsq[:, 0] ** 2)),
        "k_3": 0.5 * float(np.sum(d.wEA * d.Zsq[:, 0] ** 4)),
        "d": float(np.sum(d.wdrag * np.abs(d.Zq[:, 0]) ** 3)),
        "zeta_c": float(d.Zc[0, 0]),
        "J_C": float(d.p.bha_inertia),
    }


@pytest.mark.parametrize("name", ["coupled", "coupled-other", "axial-lateral-other"])
def test_modal_coefficients_match_exact_integrals(built, name):
    cfg, model, _ = built[name]
    exact = D.coefficient_values(cfg)
    vals = D.parameter_values(cfg, model.data)
    exact["1/m_a"] = 1.0 / exact["m_a"]
    exact["1/m_l"] = 1.0 / exact["m_l"]
    exact["J_C"] = vals[D.P["J_C0"]] + exact["J_u"]
    coded = _coded_coefficients(model)
    for key, value in coded.items():
        assert value == pytest.approx(exact[key], rel=RTOL_COEF), key
    # the contact station of one lateral mode is mid-span
    assert model.station_positions.tolist() == pytest.approx([cfg.span.stabilizer_position / 2], rel=1e-15)


def test_exact_coefficients_have_the_textbook_closed_forms():
    """The SymPy integrals against hand-done ones (checks the integration itself)."""
    c = D.coefficients()
    p = D.P
    pi, l1 = sp.pi, p["l_1"]
    rhoA, rhoI = p["rho_c"] * p["A_c"], p["rho_c"] * p["I_c"]
    expect = {
        "m_l": rhoA * l1 / 2 + rhoI * pi**2 / (2 * l1),
        "k_l": p["E_c"] * p["I_c"] * pi**4 / (2 * l1**3),
        "g_l": pi**2 / (2 * l1),
        "G": rhoI * pi**2 / (2 * l1),
        "e_R": 2 * rhoA * p["e_0"] * l1 / pi,
        "k_3": sp.Rational(3, 16) * p["E_c"] * p["A_c"] * pi**4 / l1**3,
        "d": 4 * p["rho_f"] * p["C_D"] * p["R"] * l1 / (3 * pi),
        "zeta_c": sp.Integer(1),
        "J_u": rhoA * p["e_0"] ** 2 * l1,
        # a uniform string (collar = pipe) gives the textbook fixed-free bar
    }
    for key, value in expect.items():
        assert sp.simplify(c[key] - value) == 0, key
    uniform = {p["rho_p"]: p["rho_c"], p["A_p"]: p["A_c"], p["E_p"]: p["E_c"]}
    assert sp.simplify(c["m_a"].subs(uniform) - rhoA * p["l"] / 2) == 0
    assert sp.simplify(c["k_a"].subs(uniform) - p["E_c"] * p["A_c"] * pi**2 / (8 * p["l"])) == 0


def test_torsion_scalars_match_independent_formulas(built):
    for name in ("coupled", "coupled-other"):
        cfg, model, _ = built[name]
        col, pipe = cfg.string.sections
        jp = pipe.density * 2 * pipe.second_moment * pipe.length
        jc = col.density * 2 * col.second_moment * col.length
        # tolerance: a handful of roundings in either formula
        assert model.data.p.table_inertia == pytest.approx(cfg.drive.table_inertia + 2 * jp / 3, rel=1e-14)
        j_u = col.density * col.area * cfg.span.stabilizer_position * cfg.unbalance.eccentricity**2
        assert model.data.p.bha_inertia == pytest.approx(jc + jp / 3 + cfg.torsion.bha_extra_inertia + j_u, rel=1e-14)
        kdp = pipe.youngs_modulus / (2 * (1 + pipe.poissons_ratio)) * 2 * pipe.second_moment / pipe.length
        assert model.data.p.pipe_stiffness == pytest.approx(kdp, rel=1e-14)
        assert model.data.p.collar_radius == col.outer_diameter / 2
        assert model.data.p.wob_balance == (cfg.wob.static if cfg.model.static_axial_equilibrium else 0.0)


# --------------------------------------------------------------------------- (b)


@pytest.mark.parametrize("name", list(VARIANTS))
@pytest.mark.parametrize("impl", ["python", "numba"])
def test_kernel_accelerations_match_derivation(built, name, impl):
    cfg, model, num = built[name]
    fn = {"python": kernels.rhs_python, "numba": kernels.rhs_numba}[impl]
    states = random_states(cfg, N_STATES, seed=zlib.crc32(name.encode()))
    worst = _worst(num, lambda t, y: fn(t, y, model.data), states)
    assert worst <= RTOL_ACC, f"{name}/{impl}: worst relative error {worst:.3g}"


def test_random_states_cover_contact_and_regularisation_bands(built):
    cfg, _, num = built["coupled"]
    states = random_states(cfg, N_STATES, seed=0)
    dc = cfg.contact.clearance
    r = [np.hypot(y[1], y[2]) for _, y in states]
    assert sum(ri > dc for ri in r) >= N_STATES // 4
    assert sum(ri < dc for ri in r) >= N_STATES // 2
    assert sum(abs(y[5 + 4]) < cfg.bit.regularisation_speed * 2 for _, y in states) >= N_STATES // 8
    # in contact the contact force is the largest part of the lateral forcing
    t, y = next((t, y) for t, y in states if np.hypot(y[1], y[2]) > dc)
    assert abs(num.parts["Q_contact_normal"](t, y[:5], y[5:])[1]) > 0


def test_flipped_term_is_detected(built):
    """Reversing the sign of any one energy term or force breaks test (b)."""
    for name in ("coupled", "axial-lateral"):
        cfg, model, num = built[name]
        states = random_states(cfg, 24, seed=7)
        for part in num.parts:
            worst = _worst(num, lambda t, y, d=model.data: kernels.rhs_python(t, y, d), states, flip=(part,))
            assert worst > DETECT, f"{name}: flipping {part} went unnoticed ({worst:.3g})"


# --------------------------------------------------------------------------- (c)


@pytest.mark.parametrize("kind", D.KINDS)
def test_forward_whirl_rises_with_spin(built, kind):
    cfg, _, _ = built[kind]
    vals = D.parameter_values(cfg)
    c = D.coefficient_values(cfg)
    m, k = c["m_l"], c["k_l"] + cfg.wob.static * c["g_l"]
    spins = [1.0, 5.0, 10.0, 20.0, 40.0]
    fwd, bwd = zip(*(D.whirl_frequencies(kind, vals, w) for w in spins), strict=True)
    assert all(np.diff(fwd) > 0) and all(np.diff(bwd) < 0)
    # m w^2 -/+ 2 G W w - k = 0: w_f w_b = k / m and w_f - w_b = 2 G W / m.
    # Tolerances: eigenvalues of a 4x4 of norm ~40 carry ~1e-14 absolute error,
    # i.e. ~1e-15 relative on w and <~ 1e-9 relative on the small difference.
    for w, f, b in zip(spins, fwd, bwd, strict=True):
        assert f * b == pytest.approx(k / m, rel=1e-12)
        assert f - b == pytest.approx(2 * c["G"] * w / m, rel=1e-7)
    # with the gyroscopic term reversed the forward branch would fall instead
    f1, _ = D.whirl_frequencies(kind, vals, 1.0, flip=("T_gyro",))
    f2, _ = D.whirl_frequencies(kind, vals, 20.0, flip=("T_gyro",))
    assert f2 < f1


def test_kernel_whirl_matches_derivation(built):
    """Finite-difference linearisation of rhs_python: the same whirl branches."""
    cfg = _variant(
        "axial-lateral",
        unbalance={"eccentricity": 0.0},
        wob={"fluctuation": 0.0},
        damping={"lateral_ratio": 0.0, "axial_ratio": 0.0},
        operation={"rotary_speed": 20.0},
    )
    model = assemble(cfg)
    h = 1e-7  # central differences: the quadratic terms (drag, coupling) cancel exactly
    A = np.zeros((4, 4))
    idx = [1, 2, 4, 5]  # beta, gamma, beta_d, gamma_d
    for j, col in enumerate(idx):
        yp, ym = np.zeros(6), np.zeros(6)
        yp[col], ym[col] = h, -h
        A[:, j] = (kernels.rhs_python(0.0, yp, model.data) - kernels.rhs_python(0.0, ym, model.data))[idx] / (2 * h)
    ev = np.linalg.eigvals(A)
    got = sorted(e.imag for e in ev if e.imag > 0)
    f, b = D.whirl_frequencies("axial-lateral", D.parameter_values(cfg, model.data), 20.0)
    # the residual cubic term contributes (k_3/k_l) h^2 ~ 1e-16; round-off eps/h ~ 1e-9
    assert got == pytest.approx(sorted([b, f]), rel=1e-8)


# --------------------------------------------------------------------------- bookkeeping


@pytest.mark.parametrize("kind", D.KINDS)
def test_compact_equations_are_the_derived_ones(derivations, kind):
    """The equations printed in docs/model.md (compact form) are identical to the derivation."""
    der = derivations[kind]
    coef = {D.C[k]: v for k, v in D.coefficients().items()}
    diff = der.residual() - D.compact_equations(kind).subs(coef)
    assert [sp.simplify(e) for e in diff] == [0] * len(der.q)


@pytest.mark.parametrize("kind", D.KINDS)
def test_lagranges_method_agrees(derivations, kind):
    """sympy.physics.mechanics.LagrangesMethod on the same T - V: same M and conservative forcing."""
    from sympy.physics.mechanics import LagrangesMethod, dynamicsymbols

    der = derivations[kind]
    qs = dynamicsymbols(" ".join(f"q{i}" for i in range(len(der.q))))
    tt = dynamicsymbols._t
    to_dyn = {D.t: tt}
    to_dyn.update({a: b.diff(tt) for a, b in zip(der.qd, qs, strict=True)})
    to_dyn.update(dict(zip(der.q, qs, strict=True)))
    L = (sum(der.T.values()) - sum(der.V.values())).subs(to_dyn)
    lm = LagrangesMethod(L, qs)
    lm.form_lagranges_equations()
    back = {b.diff(tt): a for a, b in zip(der.qd, qs, strict=True)}
    back.update({b: a for a, b in zip(der.q, qs, strict=True)})
    back[tt] = D.t
    mass = lm.mass_matrix.subs(back)
    forcing = lm.forcing.subs(back)
    conservative = sum((der.forcing[k] for k in list(der.T) + list(der.V)), sp.zeros(len(der.q), 1))
    assert (mass - der.mass).applyfunc(sp.simplify) == sp.zeros(len(der.q))
    assert (forcing - conservative).applyfunc(sp.simplify) == sp.zeros(len(der.q), 1)
