"""Independent symbolic derivation of the one-mode equations of motion (SymPy).

This module re-derives, from the energies and virtual works of docs/model.md
§2, the equations of motion of both models for one axial and one lateral mode
per direction (M = N = 1):

* ``"axial-lateral"``: q = (alpha, beta, gamma), spin angle theta = Omega t
  prescribed;
* ``"coupled"``: q = (alpha, beta, gamma, phi_T, lambda), theta = lambda.

Nothing here is taken from :mod:`drillvib.model.kernels`: the shape integrals are
done exactly by SymPy on the two-section string (collar on 0 <= s <= l1, pipe
on l1 <= s <= l, s = l - x the distance above the bit), Lagrange's equations
(eq. 11) are formed by differentiating T and V, and the non-conservative
forces come from their virtual work (partial velocities).  The result is

    M(t, q) qddot = f(t, q, qdot)

with the mass matrix ``M = d2T / dqdot2`` and the forcing split into named
parts (one per energy term or force), so that a test can compare it, term by
term or as accelerations, with the coded right-hand side.

Public API
----------
:func:`derive`             cached :class:`Derivation` of one model (SymPy objects)
:func:`coefficients`       exact one-mode modal coefficients (SymPy expressions)
:func:`compact_equations`  the same equations written with named coefficients
:func:`parameter_values`   numbers for the parameter symbols, from a Config
:func:`coefficient_values` the modal coefficients evaluated for a Config
:func:`numeric`            lambdified M(t, q, qd), f(t, q, qd), qddot, dy/dt
:func:`whirl_frequencies`  forward/backward whirl of the linearised derivation

Everything is SI.  SymPy is an optional dependency, the extra ``verify``
(``pip install drillvib[verify]``; the ``test`` extra has it too): without it,
importing this module raises one ImportError that says so.  Nothing outside
:mod:`drillvib.verification` imports SymPy, and the package never imports
this module itself.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

try:
    import sympy as sp
except ImportError as exc:  # an optional extra: say which, in one line
    raise ImportError("drillvib.verification needs SymPy: pip install drillvib[verify]") from exc

__all__ = [
    "P",
    "KINDS",
    "Derivation",
    "NumericEOM",
    "derive",
    "coefficients",
    "compact_equations",
    "parameter_values",
    "coefficient_values",
    "numeric",
    "whirl_frequencies",
    "latex_equations",
    "latex_coefficients",
    "FLIPPABLE",
]

KINDS = ("coupled", "axial-lateral")

# --------------------------------------------------------------------------- symbols

t = sp.Symbol("t", real=True)
s = sp.Symbol("s", real=True)  # distance above the bit
x = sp.Symbol("x", real=True)  # distance below the hook, x = l - s

_pos = dict(positive=True)
_real = dict(real=True)

#: parameter symbols, by name (the names are used by :func:`parameter_values`)
P: dict[str, sp.Symbol] = {
    # collar (span) and pipe sections
    "rho_c": sp.Symbol("rho_c", **_pos),
    "A_c": sp.Symbol("A_c", **_pos),
    "I_c": sp.Symbol("I_c", **_pos),
    "E_c": sp.Symbol("E_c", **_pos),
    "rho_p": sp.Symbol("rho_p", **_pos),
    "A_p": sp.Symbol("A_p", **_pos),
    "E_p": sp.Symbol("E_p", **_pos),
    "l": sp.Symbol("l", **_pos),
    "l_1": sp.Symbol("l_1", **_pos),
    "R": sp.Symbol("R", **_pos),
    # unbalance, wall, mud
    "e_0": sp.Symbol("e_0", nonnegative=True),
    "K_h": sp.Symbol("K_h", nonnegative=True),
    "D_c": sp.Symbol("D_c", **_pos),
    "mu": sp.Symbol("mu", nonnegative=True),
    "v_eps": sp.Symbol("v_epsilon", **_pos),
    "rho_f": sp.Symbol("rho_f", nonnegative=True),
    "C_D": sp.Symbol("C_D", nonnegative=True),
    # weight on bit
    "P_0": sp.Symbol("P_0", **_real),
    "P_f": sp.Symbol("P_f", **_real),
    "n": sp.Symbol("n", nonnegative=True),
    "P_bal": sp.Symbol("P_bal", **_real),
    # operation, bit torque
    "Omega": sp.Symbol("Omega", nonnegative=True),
    "f_0": sp.Symbol("f_0", nonnegative=True),
    "f_t": sp.Symbol("f_t", nonnegative=True),
    "g_b": sp.Symbol("gamma_b", nonnegative=True),  # decay parameter of eq. 20
    "w_eps": sp.Symbol("omega_epsilon", **_pos),
    "law": sp.Symbol("L_law", nonnegative=True),  # 0 velocity-weakening, 1 time-decay
    "w_dyn": sp.Symbol("L_W", nonnegative=True),  # 1: W = -P(t), 0: W = -P0
    # torsion chain
    "J_T": sp.Symbol("J_T", **_pos),
    "J_C0": sp.Symbol("J_C0", **_pos),  # BHA inertia without the unbalance term
    "K_dp": sp.Symbol("K_dp", **_pos),
    "c_dp": sp.Symbol("c_dp", nonnegative=True),
    "K_up": sp.Symbol("K_up", nonnegative=True),
    "C_up": sp.Symbol("C_up", nonnegative=True),
    # options and damping
    "chi": sp.Symbol("chi", nonnegative=True),  # 1: cubic stiffening kept
    "c_a": sp.Symbol("c_a", nonnegative=True),  # axial modal damping (KernelData.Ca)
    "c_l": sp.Symbol("c_l", nonnegative=True),  # lateral modal damping (KernelData.Cl)
}

# generalised coordinates and velocities
alpha, beta, gamma, phiT, lam = sp.symbols("alpha beta gamma phi_T lambda", real=True)
alpha_d, beta_d, gamma_d, phiT_d, lam_d = sp.symbols("alpha_d beta_d gamma_d phi_T_d lambda_d", real=True)
alpha_dd, beta_dd, gamma_dd, phiT_dd, lam_dd = sp.symbols("alpha_dd beta_dd gamma_dd phi_T_dd lambda_dd", real=True)
_COORDS = {
    "coupled": (
        (alpha, beta, gamma, phiT, lam),
        (alpha_d, beta_d, gamma_d, phiT_d, lam_d),
        (alpha_dd, beta_dd, gamma_dd, phiT_dd, lam_dd),
    ),
    "axial-lateral": ((alpha, beta, gamma), (alpha_d, beta_d, gamma_d), (alpha_dd, beta_dd, gamma_dd)),
}

#: LaTeX names of the state symbols (for docs/model.md)
LATEX_NAMES = {
    alpha_d: r"\dot\alpha",
    beta_d: r"\dot\beta",
    gamma_d: r"\dot\gamma",
    phiT_d: r"\dot\phi_T",
    lam_d: r"\dot\lambda",
    alpha_dd: r"\ddot\alpha",
    beta_dd: r"\ddot\beta",
    gamma_dd: r"\ddot\gamma",
    phiT_dd: r"\ddot\phi_T",
    lam_dd: r"\ddot\lambda",
    P["J_C0"]: r"J_{C0}",
    P["P_bal"]: r"P_{\mathrm{bal}}",
    P["law"]: r"L",
    P["g_b"]: r"\gamma_b",
    P["v_eps"]: r"v_\varepsilon",
    P["w_eps"]: r"\omega_\varepsilon",
}

# --------------------------------------------------------------------------- shapes

_l, _l1 = P["l"], P["l_1"]


def phi_shape(xx: sp.Expr) -> sp.Expr:
    """Axial fixed-free mode, amplitude-normalised: sin(pi x / (2 l)) (eq. 16)."""
    return sp.sin(sp.pi * xx / (2 * _l))


def zeta_shape(ss: sp.Expr) -> sp.Expr:
    """Lateral simply supported mode, amplitude-normalised: sin(pi s / l1) (eq. 17)."""
    return sp.sin(sp.pi * ss / _l1)


_phi_x = sp.diff(phi_shape(x), x)  # d phi / dx
_zeta = zeta_shape(s)
_zeta_s = sp.diff(_zeta, s)
_zeta_ss = sp.diff(_zeta, s, 2)
#: the contact station for one lateral mode: mid-span
S_CONTACT = _l1 / 2


def _span_integral(expr: sp.Expr) -> sp.Expr:
    """Exact integral over the lateral span 0 <= s <= l1 (expanded term by term)."""
    out = sp.integrate(sp.expand(expr), (s, 0, _l1), conds="none")
    return sp.simplify(out)


def _axial_integral(density_collar: sp.Expr, density_pipe: sp.Expr, f: sp.Expr) -> sp.Expr:
    """Exact integral of density*f(x) over the two-section string.

    Collar: l - l1 <= x <= l (the span, s in [0, l1]); pipe: 0 <= x <= l - l1.
    """
    fc = sp.integrate(sp.expand(f), (x, _l - _l1, _l), conds="none")
    fp = sp.integrate(sp.expand(f), (x, 0, _l - _l1), conds="none")
    return sp.simplify(density_collar * fc + density_pipe * fp)


# --------------------------------------------------------------------------- coefficients


@functools.cache
def coefficients() -> dict[str, sp.Expr]:
    """Exact one-mode modal coefficients (SymPy expressions of the parameters).

    Names (docs/model.md §3):

    ``m_a``  axial modal mass, int rhoA phi^2 dx over the string
    ``k_a``  axial stiffness, int EA phi_x^2 dx over the string
    ``b_phi`` phi at the top of the span, phi(x = l - l1)
    ``m_l``  lateral modal mass, int (rhoA zeta^2 + rhoI zeta_s^2) ds
    ``k_l``  bending stiffness, int EI zeta_ss^2 ds
    ``g_l``  geometric stiffness per unit axial force, int zeta_s^2 ds
    ``G``    gyroscopic coefficient, rhoI int zeta_s^2 ds (equations carry 2 G)
    ``e_R``  unbalance coefficient, rhoA e0 int zeta ds
    ``c_al`` axial-lateral coupling, (1/2) EA int phi_x(l - s) zeta_s^2 ds
    ``k_3``  cubic stiffening, (1/2) EA int zeta_s^4 ds
    ``d``    mud drag, rho_f C_D R int zeta^2 |zeta| ds
    ``zeta_c`` lateral shape at the contact station s = l1/2
    ``J_u``  unbalance inertia folded into J_C, rhoA e0^2 l1
    """
    rc, Ac, Ic, Ec = P["rho_c"], P["A_c"], P["I_c"], P["E_c"]
    rp, Ap, Ep = P["rho_p"], P["A_p"], P["E_p"]
    e0 = P["e_0"]
    rhoA, rhoI, EA, EI = rc * Ac, rc * Ic, Ec * Ac, Ec * Ic
    out = {
        "m_a": _axial_integral(rhoA, rp * Ap, phi_shape(x) ** 2),
        "k_a": _axial_integral(EA, Ep * Ap, _phi_x**2),
        "b_phi": sp.simplify(phi_shape(_l - _l1)),
        "m_l": _span_integral(rhoA * _zeta**2 + rhoI * _zeta_s**2),
        "k_l": _span_integral(EI * _zeta_ss**2),
        "g_l": _span_integral(_zeta_s**2),
        "G": _span_integral(rhoI * _zeta_s**2),
        "e_R": _span_integral(rhoA * e0 * _zeta),
        "c_al": _span_integral(sp.Rational(1, 2) * EA * _phi_x.subs(x, _l - s) * _zeta_s**2),
        "k_3": _span_integral(sp.Rational(1, 2) * EA * _zeta_s**4),
        # zeta = sin(pi s / l1) >= 0 on the span, so |zeta|^3 = zeta^3
        "d": _span_integral(P["rho_f"] * P["C_D"] * P["R"] * _zeta**3),
        "zeta_c": zeta_shape(S_CONTACT),
        "J_u": _span_integral(rhoA * e0**2),
    }
    return out


#: symbols standing for the coefficients in :func:`compact_equations`
C: dict[str, sp.Symbol] = {
    "m_a": sp.Symbol("m_a"),
    "k_a": sp.Symbol("k_a"),
    "b_phi": sp.Symbol("b_phi"),
    "m_l": sp.Symbol("m_l"),
    "k_l": sp.Symbol("k_l"),
    "g_l": sp.Symbol("g_l"),
    "G": sp.Symbol("G"),
    "e_R": sp.Symbol("e_R"),
    "c_al": sp.Symbol("c_al"),
    "k_3": sp.Symbol("k_3"),
    "d": sp.Symbol("d"),
    "zeta_c": sp.Symbol("zeta_c"),
    "J_u": sp.Symbol("J_u"),
}
LATEX_NAMES.update(
    {
        C["b_phi"]: r"b_\varphi",
        C["c_al"]: r"c_{al}",
        C["e_R"]: r"e_R",
        C["zeta_c"]: r"\zeta_c",
        C["J_u"]: r"J_u",
    }
)

# --------------------------------------------------------------------------- forces


def spin(kind: str) -> tuple[sp.Expr, sp.Expr]:
    """(theta, theta_dot): the collar angle and spin speed of the model."""
    if kind == "coupled":
        return lam, lam_d
    return P["Omega"] * t, P["Omega"]


def axial_force(kind: str) -> sp.Expr:
    """P(t) = P0 + Pf sin(n theta) (eq. 9), compression negative."""
    th, _ = spin(kind)
    return P["P_0"] + P["P_f"] * sp.sin(P["n"] * th)


def contact_quantities(kind: str, zc: sp.Expr) -> dict[str, sp.Expr]:
    """Wall contact at the station (eqs. 3-6, 21), with zeta(s_c) = ``zc``.

    Returns r, the slip speed V_pc, F_N, F_t and the force components F_x, F_y
    on the collar centre.  F_N acts along -r_hat, F_t along t_hat = (-w, v)/r.
    """
    _, thd = spin(kind)
    v, w = zc * beta, zc * gamma
    vd, wd = zc * beta_d, zc * gamma_d
    r = sp.sqrt(v**2 + w**2)
    vpc = (v * wd - w * vd) / r + P["R"] * thd
    fn = P["K_h"] * sp.Max(r - P["D_c"], 0) ** sp.Rational(3, 2)
    ft = -P["mu"] * fn * sp.tanh(vpc / P["v_eps"])
    fx = (-fn * v - ft * w) / r
    fy = (-fn * w + ft * v) / r
    return {"r": r, "V_pc": vpc, "F_N": fn, "F_t": ft, "F_x": fx, "F_y": fy}


def bit_torque() -> sp.Expr:
    """T_bit = -W (f0 + ft exp(-gamma_b a)) tanh(lambda_dot / w_eps), W = max(-P_W, 0).

    a = |lambda_dot| for the velocity-weakening law (L = 0), a = t for the
    literal time-decay law of eq. 20 (L = 1); P_W = P(t) (dynamic weight,
    L_W = 1) or P0 (static weight, L_W = 0).
    """
    pw = P["w_dyn"] * axial_force("coupled") + (1 - P["w_dyn"]) * P["P_0"]
    wob = sp.Max(-pw, 0)
    arg = (1 - P["law"]) * sp.Abs(lam_d) + P["law"] * t
    return -wob * (P["f_0"] + P["f_t"] * sp.exp(-P["g_b"] * arg)) * sp.tanh(lam_d / P["w_eps"])


# --------------------------------------------------------------------------- derivation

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
        sg = _signs(flip)
        m = _msum(sg[k] * v for k, v in self.mass_parts.items())
        f = _msum(sg[k] * v for k, v in self.forcing.items())
        return m * sp.Matrix(self.qdd) - f


def _msum(mats):
    return functools.reduce(lambda a, b: a + b, mats)


def _signs(flip) -> dict[str, int]:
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
    q, qd, qdd = _COORDS[kind]
    coupled = kind == "coupled"
    th, thd = spin(kind)
    half = sp.Rational(1, 2)
    rc, Ac, Ic, Ec = P["rho_c"], P["A_c"], P["I_c"], P["E_c"]
    rhoA, rhoI, EA, EI = rc * Ac, rc * Ic, Ec * Ac, Ec * Ic
    e0 = P["e_0"]

    # displacement fields: u = phi alpha (dynamic part), v = zeta beta, w = zeta gamma
    vd, wd = _zeta * beta_d, _zeta * gamma_d
    vs, ws = _zeta_s * beta, _zeta_s * gamma
    vsd, wsd = _zeta_s * beta_d, _zeta_s * gamma_d
    vss, wss = _zeta_ss * beta, _zeta_ss * gamma

    # ---- kinetic energy, by part
    T: dict[str, sp.Expr] = {}
    T["T_axial"] = half * alpha_d**2 * _axial_integral(rhoA, P["rho_p"] * P["A_p"], phi_shape(x) ** 2)
    # mass centre at (v + e0 cos th, w + e0 sin th): velocity (vd - e0 thd sin th, wd + e0 thd cos th)
    unb = half * rhoA * ((vd - e0 * thd * sp.sin(th)) ** 2 + (wd + e0 * thd * sp.cos(th)) ** 2)
    T_lat_density = half * rhoA * (vd**2 + wd**2)
    T["T_lateral"] = _span_integral(T_lat_density)
    # unbalance part: everything in the mass-centre energy beyond the centre's own
    T["T_unbalance"] = _span_integral(unb - T_lat_density)
    T["T_rotary"] = _span_integral(half * rhoI * (vsd**2 + wsd**2))
    # axial angular velocity of a slice: thd - (1/2)(v_s w_s_dot - w_s v_s_dot); polar
    # inertia 2 rho I; the (thd^2) part is inside J_C, the cross term is kept:
    T["T_gyro"] = _span_integral(rhoI * thd * (ws * vsd - vs * wsd))
    if coupled:
        T["T_torsion"] = half * P["J_T"] * phiT_d**2 + half * P["J_C0"] * lam_d**2
    # ---- strain energy, by part
    V: dict[str, sp.Expr] = {}
    V["V_axial"] = half * alpha**2 * _axial_integral(EA, P["E_p"] * P["A_p"], _phi_x**2)
    V["V_bending"] = _span_integral(half * EI * (vss**2 + wss**2))
    eps_d = _phi_x.subs(x, _l - s) * alpha  # dynamic axial strain u_x on the span
    L2 = vs**2 + ws**2
    V["V_coupling"] = _span_integral(EA * half * eps_d * L2)
    V["V_cubic"] = P["chi"] * _span_integral(EA * sp.Rational(1, 8) * L2**2)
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
        Qg[idx[sym]] = _span_integral(-Pt * (vs * sp.diff(vs, sym) + ws * sp.diff(ws, sym)))
    Q["Q_wob_geometric"] = Qg
    Qd = zero.copy()
    Qd[idx[alpha]] = -P["c_a"] * alpha_d
    Qd[idx[beta]] = -P["c_l"] * beta_d
    Qd[idx[gamma]] = -P["c_l"] * gamma_d
    Q["Q_damping"] = Qd
    # mud drag f = -rho_f C_D R V |V|, V = (vd, wd); |V| = zeta sqrt(bd^2 + gd^2), zeta >= 0
    speed = _zeta * sp.sqrt(beta_d**2 + gamma_d**2)
    fdx = -P["rho_f"] * P["C_D"] * P["R"] * vd * speed
    fdy = -P["rho_f"] * P["C_D"] * P["R"] * wd * speed
    Qh = zero.copy()
    for sym, symd in ((beta, beta_d), (gamma, gamma_d)):
        Qh[idx[sym]] = _span_integral(fdx * sp.diff(vd, symd) + fdy * sp.diff(wd, symd))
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


# --------------------------------------------------------------------------- numbers


def _two_sections(cfg):
    secs = cfg.string.sections
    l1 = cfg.span.stabilizer_position
    if len(secs) != 2 or abs(secs[0].length - l1) > 1e-9 * l1:
        raise ValueError(
            "derivation.py covers a two-section string whose bottom section is exactly the "
            f"span (got {len(secs)} sections, bottom length {secs[0].length:g} m, l1 = {l1:g} m)"
        )
    if cfg.model.axial_modes != 1 or cfg.model.lateral_modes != 1:
        raise ValueError("derivation.py covers one axial and one lateral mode (M = N = 1)")
    if cfg.contact.stations not in (0, 1):
        raise ValueError("derivation.py covers the single mid-span contact station")
    return secs[0], secs[1]


def parameter_values(cfg, data=None) -> dict[sp.Symbol, float]:
    """Numbers for the symbols :data:`P`, from a Config (and Ca, Cl from KernelData).

    Geometry comes from the Section properties, J_T, J_C0, K_dp from
    :func:`drillvib.model.torsional_properties` (J_C0 is the BHA inertia
    *without* the unbalance term, which the derivation adds itself).  Only the
    modal damping matrices are taken from ``data`` (assembled if not given).
    """
    from drillvib.model.assembly import assemble, torsional_properties

    col, pipe = _two_sections(cfg)
    if data is None:
        data = assemble(cfg).data
    jt, jc0, kdp = torsional_properties(cfg)
    vals = {
        "rho_c": col.density,
        "A_c": col.area,
        "I_c": col.second_moment,
        "E_c": col.youngs_modulus,
        "rho_p": pipe.density,
        "A_p": pipe.area,
        "E_p": pipe.youngs_modulus,
        "l": cfg.string.length,
        "l_1": cfg.span.stabilizer_position,
        "R": col.outer_radius,
        "e_0": cfg.unbalance.eccentricity,
        "K_h": cfg.contact.hertz_stiffness,
        "D_c": cfg.contact.clearance,
        "mu": cfg.contact.friction_coefficient,
        "v_eps": cfg.contact.slip_regularisation,
        "rho_f": cfg.mud.density,
        "C_D": cfg.mud.drag_coefficient,
        "P_0": cfg.wob.static,
        "P_f": cfg.wob.fluctuation,
        "n": float(cfg.wob.bit_factor),
        "P_bal": cfg.wob.static if cfg.model.static_axial_equilibrium else 0.0,
        "Omega": cfg.operation.rotary_speed,
        "f_0": cfg.bit.f0,
        "f_t": cfg.bit.ft,
        # the two laws have their own decay parameter (s/rad and 1/s)
        "g_b": cfg.bit.decay if cfg.bit.law == "velocity-weakening" else cfg.bit.time_decay,
        "w_eps": cfg.bit.regularisation_speed,
        "law": 0.0 if cfg.bit.law == "velocity-weakening" else 1.0,
        "w_dyn": 1.0 if cfg.bit.weight == "dynamic" else 0.0,
        "J_T": jt,
        "J_C0": jc0,
        "K_dp": kdp,
        "c_dp": cfg.torsion.pipe_damping,
        "K_up": cfg.drive.stiffness,
        "C_up": cfg.drive.damping,
        "chi": 1.0 if cfg.model.cubic_stiffening else 0.0,
        "c_a": float(np.asarray(data.Ca)[0, 0]),
        "c_l": float(np.asarray(data.Cl)[0, 0]),
    }
    return {P[k]: float(v) for k, v in vals.items()}


_DPS = 40  # decimal digits for evaluating the exact coefficient formulas


def _hp(values: dict[sp.Symbol, float]) -> dict[sp.Symbol, sp.Float]:
    # the exact binary value of each double, carried with _DPS digits
    return {k: sp.Float(v, _DPS) for k, v in values.items()}


def coefficient_values(cfg) -> dict[str, float]:
    """:func:`coefficients` evaluated for ``cfg`` (with _DPS digits, then rounded to float).

    Exact formulas such as 1 - cos(pi l1 / (2 l)) lose digits in double
    precision; evaluating them with 40 digits keeps every coefficient correctly
    rounded.
    """
    vals = _hp(parameter_values(cfg))
    return {k: float(sp.N(e.subs(vals), _DPS)) for k, e in coefficients().items()}


@dataclass
class NumericEOM:
    """Lambdified one-mode equations of one model for one set of numbers.

    ``mass_parts`` and ``parts`` are the lambdified contributions of each named
    T, V or Q part (docs/model.md §2); M and f are their sums.  ``flip`` in
    :meth:`qdd` / :meth:`rhs` reverses the sign of the named parts.
    """

    kind: str
    nq: int
    mass_parts: dict[str, Callable]  # part(t, q, qd) -> (nq, nq)
    parts: dict[str, Callable]  # part(t, q, qd) -> (nq,)
    force_abs: Callable  # sum over the additive terms of f of |term| -> (nq,)

    def mass(self, t_: float, q_, qd_, flip: tuple[str, ...] = ()) -> np.ndarray:
        """M(t, q)."""
        sg = _signs(flip)
        return sum(sg[k] * fn(t_, q_, qd_) for k, fn in self.mass_parts.items())

    def force(self, t_: float, q_, qd_, flip: tuple[str, ...] = ()) -> np.ndarray:
        """f(t, q, qd)."""
        sg = _signs(flip)
        return sum(sg[k] * fn(t_, q_, qd_) for k, fn in self.parts.items())

    def qdd(self, t_: float, q_, qd_, flip: tuple[str, ...] = ()) -> np.ndarray:
        """Generalised accelerations M^-1 f."""
        return np.linalg.solve(self.mass(t_, q_, qd_, flip), self.force(t_, q_, qd_, flip))

    def rhs(self, t_: float, y: np.ndarray, flip: tuple[str, ...] = ()) -> np.ndarray:
        """dy/dt for y = [q, qd] (the layout of drillvib.model.Layout)."""
        q_, qd_ = y[: self.nq], y[self.nq :]
        return np.concatenate([qd_, self.qdd(t_, q_, qd_, flip)])

    def scale(self, t_: float, y: np.ndarray) -> np.ndarray:
        """Round-off scale of qdd: |M^-1| (F + |M| |qdd|), F = :func:`_terms_abs` of f.

        F sums the magnitudes of the additive terms of f and the sensitivities
        to the rounding of transcendental-function arguments; a backward-stable
        evaluation of M^-1 f is accurate to a small multiple of the machine
        epsilon times this, component by component.
        """
        q_, qd_ = y[: self.nq], y[self.nq :]
        m = self.mass(t_, q_, qd_)
        a = np.linalg.solve(m, self.force(t_, q_, qd_))
        return np.abs(np.linalg.inv(m)) @ (self.force_abs(t_, q_, qd_) + np.abs(m) @ np.abs(a))


def _abs_sum(e: sp.Expr) -> sp.Expr:
    """Sum of the magnitudes of the additive terms of ``e`` (its round-off size)."""
    return sum((sp.Abs(a) for a in sp.Add.make_args(sp.expand(e))), sp.Integer(0))


def _terms_abs(e: sp.Expr) -> sp.Expr:
    """Round-off magnitude of ``e``: sum over its additive terms tau of |tau|, plus,
    for each elementary function f(a) in tau (sin, cos, exp, tanh, Max(a, 0)),
    |dtau/da| * A(a) with A(a) the sum of the magnitudes of a's terms.

    The second part is the conditioning of the function's argument: a computed
    with a relative error eps in each of its terms changes tau by about
    eps A(a) |dtau/da|.  Examples: the phase n Omega t of the bit force (hundreds
    of radians late in a run), the penetration r - D_c inside the Hertz law and
    the slip speed inside tanh (both differences of nearly equal numbers).
    """
    u = sp.Dummy("u", positive=True)
    out = sp.Integer(0)
    for term in sp.Add.make_args(sp.expand(e)):
        out += sp.Abs(term)
        atoms = list(term.atoms(sp.sin, sp.cos, sp.exp, sp.tanh)) + list(term.atoms(sp.Max))
        for fn in atoms:
            if isinstance(fn, sp.Max):
                arg = [x_ for x_ in fn.args if x_.free_symbols]
                if len(arg) != 1:
                    continue
                a_, dtau = arg[0], sp.diff(term.subs(fn, u), u).subs(u, fn)
                # d Max(a, 0)/da = 1 where it matters (a > 0); 0 otherwise
                dtau = dtau * sp.Piecewise((1, a_ > 0), (0, True))
            else:
                a_ = fn.args[0]
                if not a_.free_symbols:
                    continue
                dtau = sp.diff(term.subs(fn, fn.func(u)), u).subs(u, a_)
            out += sp.Abs(dtau) * _abs_sum(a_)
    return out


def numeric(kind: str, cfg, data=None) -> NumericEOM:
    """Lambdified M(t, q, qd), f(t, q, qd) of :func:`derive` (kind) for ``cfg``.

    The parameter numbers are substituted with 40 digits before lambdifying, so
    the exact shape-integral formulas are evaluated without cancellation; only
    the state-dependent arithmetic is done in double precision.
    """
    der = derive(kind)
    vals = _hp(parameter_values(cfg, data))
    args = (t, der.q, der.qd)
    nq = len(der.q)

    def num(e):
        return sp.N(e.subs(vals), _DPS)

    def mat(m):
        fn = sp.lambdify(args, m.applyfunc(num).tolist(), modules="numpy")
        return lambda t_, q_, qd_: np.array(fn(t_, tuple(q_), tuple(qd_)), dtype=float).reshape(nq, nq)

    def vec(m):
        fn = sp.lambdify(args, list(m), modules="numpy")
        return lambda t_, q_, qd_: np.array(fn(t_, tuple(q_), tuple(qd_)), dtype=float).reshape(nq)

    parts_e = {k: m.applyfunc(num) for k, m in der.forcing.items()}
    fabs_e = sp.Matrix([sum((_terms_abs(p[i]) for p in parts_e.values()), sp.Integer(0)) for i in range(nq)])
    return NumericEOM(
        kind=kind,
        nq=nq,
        mass_parts={k: mat(m) for k, m in der.mass_parts.items()},
        parts={k: vec(m) for k, m in parts_e.items()},
        force_abs=vec(fabs_e),
    )


# --------------------------------------------------------------------------- whirl


def whirl_frequencies(
    kind: str, values: dict[sp.Symbol, float], spin_speed: float, flip: tuple[str, ...] = ()
) -> tuple[float, float]:
    """(forward, backward) whirl frequencies [rad/s] of the linearised lateral equations.

    Linearised about beta = gamma = 0 at the spin ``spin_speed`` (Omega, or
    lambda_dot in the coupled model), without damping, drag (zero slope at zero
    velocity), contact, unbalance, WOB fluctuation and axial coupling (alpha = 0).
    The lateral pair then is m_l qdd + 2 G w J qd + k q = 0, J = [[0, 1], [-1, 0]];
    the eigenvalue i omega with eigenvector (1, -i) is a forward whirl
    beta + i gamma ~ exp(i omega t) (X -> Y, the spin's sense) and (1, +i) a
    backward one.  Returns the positive frequencies of the two branches.
    ``flip`` as in :meth:`Derivation.residual`.
    """
    der = derive(kind)
    lin = {P["c_l"]: 0, P["P_f"]: 0, P["e_0"]: 0, P["K_h"]: 0, P["rho_f"]: 0, alpha: 0, alpha_d: 0}
    lin.update({P["Omega"]: spin_speed})
    if kind == "coupled":
        lin.update({lam_d: spin_speed, lam_dd: 0, lam: 0})
    res = der.residual(flip)
    ib, ig = der.q.index(beta), der.q.index(gamma)
    eqs = [res[ib], res[ig]]
    xs = [beta, gamma, beta_d, gamma_d, beta_dd, gamma_dd]
    zero = {v_: 0 for v_ in xs}
    # Jacobian of the two lateral residuals in (q, qd, qdd) at the origin
    sub = {k: v_ for k, v_ in values.items() if k not in lin}
    jac = [[float(sp.N(sp.diff(e, v_).subs(lin).subs(zero).subs(_hp(sub)), _DPS)) for v_ in xs] for e in eqs]
    Jm = np.array(jac)
    K, Cm, Mm = Jm[:, 0:2], Jm[:, 2:4], Jm[:, 4:6]
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(Mm, K), -np.linalg.solve(Mm, Cm)]])
    ev, vec = np.linalg.eig(A)
    up = [(lam_i.imag, vv) for lam_i, vv in zip(ev, vec.T, strict=True) if lam_i.imag > 0]
    if len(up) != 2:
        raise RuntimeError(f"expected two oscillating lateral pairs, got eigenvalues {ev}")
    (w1, v1), (w2, v2) = up
    if abs(w1 - w2) <= 1e-12 * max(w1, w2):
        return w1, w2  # no spin: the branches coincide, eigenvectors are arbitrary
    # sense of the whirl: Im(conj(beta) gamma) < 0 for (1, -i), a forward whirl
    sense1 = np.imag(np.conj(v1[0]) * v1[1])
    sense2 = np.imag(np.conj(v2[0]) * v2[1])
    if not sense1 * sense2 < 0:
        raise RuntimeError(f"could not separate the whirl branches: {ev}")
    return (w1, w2) if sense1 < 0 else (w2, w1)


def latex_equations(kind: str = "coupled") -> list[str]:
    """LaTeX of :func:`compact_equations` (one string per equation, = 0)."""
    return [sp.latex(e, symbol_names=LATEX_NAMES) + " = 0" for e in compact_equations(kind)]


def latex_coefficients() -> dict[str, str]:
    """LaTeX of the exact coefficient formulas."""
    return {k: sp.latex(v, symbol_names=LATEX_NAMES) for k, v in coefficients().items()}


if __name__ == "__main__":  # pragma: no cover - print the equations for docs/model.md
    for k, v in latex_coefficients().items():
        print(f"{k} = {v}")
    for kd in KINDS:
        print(kd)
        for e in latex_equations(kd):
            print("  ", e)
