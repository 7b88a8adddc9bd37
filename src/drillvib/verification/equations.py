"""Lagrange's equations of the one-mode models, from the energies and virtual works (SymPy).

:func:`derive` forms T and V of each part (docs/model.md §2), integrates them
over the string, and writes Lagrange's equations (eq. 11) as
M(t, q) qddot = f(t, q, qdot), with M and f split into named parts
(:data:`FLIPPABLE`).  :func:`compact_equations` writes the same equations with
the coefficient symbols :data:`~drillvib.verification.symbols.C`, the form
printed in docs/model.md §3.  Everything is SI.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from drillvib.verification.coefficients import axial_integral, span_integral
from drillvib.verification.forces import axial_force, bit_torque, contact_quantities, spin
from drillvib.verification.symbols import (
    COORDS,
    KINDS,
    PHI_X,
    S_CONTACT,
    ZETA,
    ZETA_S,
    ZETA_SS,
    C,
    P,
    alpha,
    alpha_d,
    alpha_dd,
    beta,
    beta_d,
    beta_dd,
    gamma,
    gamma_d,
    gamma_dd,
    lam,
    lam_d,
    lam_dd,
    phi_shape,
    phiT,
    phiT_d,
    phiT_dd,
    s,
    t,
    x,
    zeta_shape,
)
from drillvib.verification.sympy_required import sp

_l, _l1 = P["l"], P["l_1"]

#: names of the parts that :func:`derive` can flip (mutation tests)
FLIPPABLE = (
    "T_axial",
    "T_lateral",
    "T_unbalance",
    "T_rotary",
    "T_gyro",
    "T_torsion",
    "V_axial",
    "V_bending",
    "V_coupling",
    "V_cubic",
    "V_torsion",
    "Q_wob_axial",
    "Q_wob_geometric",
    "Q_damping",
    "Q_drag",
    "Q_contact_normal",
    "Q_contact_friction",
    "Q_drive",
    "Q_pipe_damping",
    "Q_bit",
)


@dataclass(frozen=True)
class Derivation:
    """The derived one-mode equations M(t, q) qdd = f(t, q, qd) of one model."""

    kind: str
    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    qdd: tuple[sp.Symbol, ...]
    T: dict[str, sp.Expr]  # kinetic-energy parts (already integrated over the string)
    V: dict[str, sp.Expr]  # strain-energy parts
    Q: dict[str, sp.Matrix]  # generalised non-conservative forces, by part
    mass_parts: dict[str, sp.Matrix]  # d2T/dqd2 of each T part
    forcing: dict[str, sp.Matrix]  # additive parts of f, named like T/V/Q parts

    @property
    def mass(self) -> sp.Matrix:
        """Mass matrix M(t, q) = d2T/dqd2."""
        return _msum(self.mass_parts.values())

    @property
    def f(self) -> sp.Matrix:
        """Total forcing f(t, q, qd)."""
        return _msum(self.forcing.values())

    def residual(self, flip: tuple[str, ...] = ()) -> sp.Matrix:
        """M qdd - f (the equations of motion written as ... = 0).

        ``flip`` names parts (:data:`FLIPPABLE`) whose sign is reversed: a
        deliberately wrong model, to show that a test can fail.
        """
        sg = part_signs(flip)
        m = _msum(sg[k] * v for k, v in self.mass_parts.items())
        f = _msum(sg[k] * v for k, v in self.forcing.items())
        return m * sp.Matrix(self.qdd) - f


def _msum(mats):
    return functools.reduce(lambda a, b: a + b, mats)


def part_signs(flip) -> dict[str, int]:
    bad = set(flip) - set(FLIPPABLE)
    if bad:
        raise ValueError(f"flip = {sorted(bad)}: must be among {FLIPPABLE}")
    return {k: (-1 if k in flip else 1) for k in FLIPPABLE}


def _lagrange_forcing(Tp: sp.Expr, q, qd) -> sp.Matrix:
    """Velocity and explicit-time terms of Lagrange's equations for one T part.

    d/dt(dT/dqd_j) - dT/dq_j = sum_k M_jk qdd_k - f_j with
    f_j = dT/dq_j - sum_k d2T/(dqd_j dq_k) qd_k - d2T/(dqd_j dt).
    """
    rows = []
    for qj, qdj in zip(q, qd, strict=True):
        p = sp.diff(Tp, qdj)
        dp = sum(sp.diff(p, qk) * qdk for qk, qdk in zip(q, qd, strict=True)) + sp.diff(p, t)
        rows.append(sp.diff(Tp, qj) - dp)
    return sp.Matrix(rows)


@functools.cache
def derive(kind: str = "coupled") -> Derivation:
    """Derive the one-mode equations of ``kind`` from the energies (cached per process)."""
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r}: must be one of {KINDS}")
    q, qd, qdd = COORDS[kind]
    coupled = kind == "coupled"
    th, thd = spin(kind)
    half = sp.Rational(1, 2)
    rc, Ac, Ic, Ec = P["rho_c"], P["A_c"], P["I_c"], P["E_c"]
    rhoA, rhoI, EA, EI = rc * Ac, rc * Ic, Ec * Ac, Ec * Ic
    e0 = P["e_0"]

    # displacement fields: u = phi alpha (dynamic part), v = zeta beta, w = zeta gamma
    vd, wd = ZETA * beta_d, ZETA * gamma_d
    vs, ws = ZETA_S * beta, ZETA_S * gamma
    vsd, wsd = ZETA_S * beta_d, ZETA_S * gamma_d
    vss, wss = ZETA_SS * beta, ZETA_SS * gamma

    # ---- kinetic energy, by part
    T: dict[str, sp.Expr] = {}
    T["T_axial"] = half * alpha_d**2 * axial_integral(rhoA, P["rho_p"] * P["A_p"], phi_shape(x) ** 2)
    # mass centre at (v + e0 cos th, w + e0 sin th): velocity (vd - e0 thd sin th, wd + e0 thd cos th)
    unb = half * rhoA * ((vd - e0 * thd * sp.sin(th)) ** 2 + (wd + e0 * thd * sp.cos(th)) ** 2)
    T_lat_density = half * rhoA * (vd**2 + wd**2)
    T["T_lateral"] = span_integral(T_lat_density)
    # unbalance part: everything in the mass-centre energy beyond the centre's own
    T["T_unbalance"] = span_integral(unb - T_lat_density)
    T["T_rotary"] = span_integral(half * rhoI * (vsd**2 + wsd**2))
    # axial angular velocity of a slice: thd - (1/2)(v_s w_s_dot - w_s v_s_dot); polar
    # inertia 2 rho I; the (thd^2) part is inside J_C, the cross term is kept:
    T["T_gyro"] = span_integral(rhoI * thd * (ws * vsd - vs * wsd))
    if coupled:
        T["T_torsion"] = half * P["J_T"] * phiT_d**2 + half * P["J_C0"] * lam_d**2
    # ---- strain energy, by part
    V: dict[str, sp.Expr] = {}
    V["V_axial"] = half * alpha**2 * axial_integral(EA, P["E_p"] * P["A_p"], PHI_X**2)
    V["V_bending"] = span_integral(half * EI * (vss**2 + wss**2))
    eps_d = PHI_X.subs(x, _l - s) * alpha  # dynamic axial strain u_x on the span
    L2 = vs**2 + ws**2
    V["V_coupling"] = span_integral(EA * half * eps_d * L2)
    V["V_cubic"] = P["chi"] * span_integral(EA * sp.Rational(1, 8) * L2**2)
    if coupled:
        V["V_torsion"] = half * P["K_dp"] * (lam - phiT) ** 2

    # ---- virtual work of the non-conservative and prescribed forces
    nq = len(q)
    zero = sp.zeros(nq, 1)
    idx = {sym: i for i, sym in enumerate(q)}
    Q: dict[str, sp.Matrix] = {}
    Pt = axial_force(kind)
    # bit force, with the quasi-static compression u_st of the span (eqs. 10, 12, 15)
    Qa = zero.copy()
    Qa[idx[alpha]] = (Pt - P["P_bal"]) * phi_shape(_l - _l1)
    Q["Q_wob_axial"] = Qa
    # geometric stiffness: delta W = -P int (v_s delta v_s + w_s delta w_s) ds
    Qg = zero.copy()
    for sym in (beta, gamma):
        Qg[idx[sym]] = span_integral(-Pt * (vs * sp.diff(vs, sym) + ws * sp.diff(ws, sym)))
    Q["Q_wob_geometric"] = Qg
    Qd = zero.copy()
    Qd[idx[alpha]] = -P["c_a"] * alpha_d
    Qd[idx[beta]] = -P["c_l"] * beta_d
    Qd[idx[gamma]] = -P["c_l"] * gamma_d
    Q["Q_damping"] = Qd
    # mud drag f = -rho_f C_D R V |V|, V = (vd, wd); |V| = zeta sqrt(bd^2 + gd^2), zeta >= 0
    speed = ZETA * sp.sqrt(beta_d**2 + gamma_d**2)
    fdx = -P["rho_f"] * P["C_D"] * P["R"] * vd * speed
    fdy = -P["rho_f"] * P["C_D"] * P["R"] * wd * speed
    Qh = zero.copy()
    for sym, symd in ((beta, beta_d), (gamma, gamma_d)):
        Qh[idx[sym]] = span_integral(fdx * sp.diff(vd, symd) + fdy * sp.diff(wd, symd))
    Q["Q_drag"] = Qh
    # wall contact: forces at the material point of the collar surface touching the wall;
    # its velocity is (vd, wd) + R thd t_hat, so the partial velocities are
    # d/d(beta_d) = zeta_c x_hat, d/d(gamma_d) = zeta_c y_hat, d/d(lambda_d) = R t_hat
    zc = zeta_shape(S_CONTACT)
    cq = contact_quantities(kind, zc)
    r = cq["r"]
    vc, wc = zc * beta, zc * gamma
    that = (-wc / r, vc / r)
    rhat = (vc / r, wc / r)
    fn_vec = (-cq["F_N"] * rhat[0], -cq["F_N"] * rhat[1])
    ft_vec = (cq["F_t"] * that[0], cq["F_t"] * that[1])
    for name, fv in (("Q_contact_normal", fn_vec), ("Q_contact_friction", ft_vec)):
        Qc = zero.copy()
        Qc[idx[beta]] = fv[0] * zc
        Qc[idx[gamma]] = fv[1] * zc
        if coupled:
            Qc[idx[lam]] = sp.simplify(P["R"] * (fv[0] * that[0] + fv[1] * that[1]))
        Q[name] = Qc
    if coupled:
        Qdr = zero.copy()
        Qdr[idx[phiT]] = P["K_up"] * (P["Omega"] * t - phiT) + P["C_up"] * (P["Omega"] - phiT_d)
        Q["Q_drive"] = Qdr
        # pipe damping from the Rayleigh function (1/2) c_dp (lambda_d - phi_T_d)^2
        D = half * P["c_dp"] * (lam_d - phiT_d) ** 2
        Q["Q_pipe_damping"] = sp.Matrix([-sp.diff(D, v_) for v_ in qd])
        Qb = zero.copy()
        Qb[idx[lam]] = bit_torque()
        Q["Q_bit"] = Qb

    # ---- Lagrange's equations (eq. 11): M = d2T/dqd2, one block per T part
    mass_parts = {k: sp.hessian(Tp, qd).applyfunc(sp.simplify) for k, Tp in T.items()}
    forcing: dict[str, sp.Matrix] = {}
    for k, Tp in T.items():
        forcing[k] = _lagrange_forcing(Tp, q, qd).applyfunc(sp.simplify)
    for k, Vp in V.items():
        forcing[k] = sp.Matrix([-sp.diff(Vp, qj) for qj in q]).applyfunc(sp.simplify)
    forcing.update(Q)
    return Derivation(kind=kind, q=q, qd=qd, qdd=qdd, T=T, V=V, Q=Q, mass_parts=mass_parts, forcing=forcing)


# --------------------------------------------------------------------------- compact form


def compact_equations(kind: str = "coupled") -> sp.Matrix:
    """The one-mode equations as residuals (= 0), written with the coefficient symbols :data:`C`.

    This is the form printed in docs/model.md §3; the tests check that it is
    identical to :func:`derive`'s result once the coefficients are substituted.
    """
    c = C
    coupled = kind == "coupled"
    th, thd = spin(kind)
    Pt = axial_force(kind)
    cq = contact_quantities(kind, c["zeta_c"])
    L2 = beta**2 + gamma**2
    spd = sp.sqrt(beta_d**2 + gamma_d**2)
    stiff = c["k_l"] + Pt * c["g_l"] + 2 * c["c_al"] * alpha + P["chi"] * c["k_3"] * L2
    ea = c["m_a"] * alpha_dd + P["c_a"] * alpha_d + c["k_a"] * alpha + c["c_al"] * L2 - (Pt - P["P_bal"]) * c["b_phi"]
    if coupled:
        inert_b = c["m_l"] * beta_dd + (c["G"] * gamma - c["e_R"] * sp.sin(lam)) * lam_dd
        inert_g = c["m_l"] * gamma_dd + (c["e_R"] * sp.cos(lam) - c["G"] * beta) * lam_dd
    else:
        inert_b = c["m_l"] * beta_dd
        inert_g = c["m_l"] * gamma_dd
    eb = (
        inert_b
        + 2 * c["G"] * thd * gamma_d
        - c["e_R"] * thd**2 * sp.cos(th)
        + P["c_l"] * beta_d
        + stiff * beta
        + c["d"] * beta_d * spd
        - c["zeta_c"] * cq["F_x"]
    )
    eg = (
        inert_g
        - 2 * c["G"] * thd * beta_d
        - c["e_R"] * thd**2 * sp.sin(th)
        + P["c_l"] * gamma_d
        + stiff * gamma
        + c["d"] * gamma_d * spd
        - c["zeta_c"] * cq["F_y"]
    )
    if not coupled:
        return sp.Matrix([ea, eb, eg])
    twist, twistd = lam - phiT, lam_d - phiT_d
    eT = (
        P["J_T"] * phiT_dd
        - P["K_dp"] * twist
        - P["c_dp"] * twistd
        - P["K_up"] * (P["Omega"] * t - phiT)
        - P["C_up"] * (P["Omega"] - phiT_d)
    )
    el = (
        (P["J_C0"] + c["J_u"]) * lam_dd
        + (c["G"] * gamma - c["e_R"] * sp.sin(lam)) * beta_dd
        + (c["e_R"] * sp.cos(lam) - c["G"] * beta) * gamma_dd
        + P["K_dp"] * twist
        + P["c_dp"] * twistd
        - bit_torque()
        - P["R"] * cq["F_t"]
    )
    return sp.Matrix([ea, eb, eg, eT, el])
