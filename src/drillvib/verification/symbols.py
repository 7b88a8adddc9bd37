"""The symbols of the one-mode derivation: time, arc lengths, parameters, coordinates, shapes.

Everything the other modules of :mod:`drillvib.verification` build on
(docs/model.md §2): the parameter symbols :data:`P`, the coefficient symbols
:data:`C` of the compact equations, the generalised coordinates of each model
(:data:`COORDS`), the LaTeX names used to print them, and the one-mode shapes
with their derivatives.  Everything is SI.
"""

from __future__ import annotations

from drillvib.verification.sympy_required import sp

KINDS = ("coupled", "axial-lateral")

# --------------------------------------------------------------------------- symbols

t = sp.Symbol("t", real=True)
s = sp.Symbol("s", real=True)  # distance above the bit
x = sp.Symbol("x", real=True)  # distance below the hook, x = l - s

_pos = dict(positive=True)
_real = dict(real=True)

#: parameter symbols, by name (the names are used by :func:`drillvib.verification.numeric.parameter_values`)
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
COORDS = {
    "coupled": (
        (alpha, beta, gamma, phiT, lam),
        (alpha_d, beta_d, gamma_d, phiT_d, lam_d),
        (alpha_dd, beta_dd, gamma_dd, phiT_dd, lam_dd),
    ),
    "axial-lateral": ((alpha, beta, gamma), (alpha_d, beta_d, gamma_d), (alpha_dd, beta_dd, gamma_dd)),
}

#: symbols standing for the coefficients in :func:`drillvib.verification.equations.compact_equations`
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

#: LaTeX names of the state and coefficient symbols (for docs/model.md)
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
    C["b_phi"]: r"b_\varphi",
    C["c_al"]: r"c_{al}",
    C["e_R"]: r"e_R",
    C["zeta_c"]: r"\zeta_c",
    C["J_u"]: r"J_u",
}

# --------------------------------------------------------------------------- shapes

_l, _l1 = P["l"], P["l_1"]


def phi_shape(xx: sp.Expr) -> sp.Expr:
    """Axial fixed-free mode, amplitude-normalised: sin(pi x / (2 l)) (eq. 16)."""
    return sp.sin(sp.pi * xx / (2 * _l))


def zeta_shape(ss: sp.Expr) -> sp.Expr:
    """Lateral simply supported mode, amplitude-normalised: sin(pi s / l1) (eq. 17)."""
    return sp.sin(sp.pi * ss / _l1)


#: the shapes and their derivatives: d phi / dx, zeta(s), d zeta / ds, d2 zeta / ds2
PHI_X = sp.diff(phi_shape(x), x)
ZETA = zeta_shape(s)
ZETA_S = sp.diff(ZETA, s)
ZETA_SS = sp.diff(ZETA, s, 2)
#: the contact station for one lateral mode: mid-span
S_CONTACT = _l1 / 2
