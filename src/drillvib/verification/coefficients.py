"""The exact shape integrals and one-mode modal coefficients (docs/model.md §3).

The integrals are done by SymPy on the two-section string: collar on
0 <= s <= l1 (the lateral span), pipe on l1 <= s <= l, s = l - x the distance
above the bit.  Everything is SI.
"""

from __future__ import annotations

import functools

from drillvib.verification.symbols import PHI_X, S_CONTACT, ZETA, ZETA_S, ZETA_SS, P, phi_shape, s, x, zeta_shape
from drillvib.verification.sympy_required import sp

_l, _l1 = P["l"], P["l_1"]


def span_integral(expr: sp.Expr) -> sp.Expr:
    """Exact integral over the lateral span 0 <= s <= l1 (expanded term by term)."""
    out = sp.integrate(sp.expand(expr), (s, 0, _l1), conds="none")
    return sp.simplify(out)


def axial_integral(density_collar: sp.Expr, density_pipe: sp.Expr, f: sp.Expr) -> sp.Expr:
    """Exact integral of density*f(x) over the two-section string.

    Collar: l - l1 <= x <= l (the span, s in [0, l1]); pipe: 0 <= x <= l - l1.
    """
    fc = sp.integrate(sp.expand(f), (x, _l - _l1, _l), conds="none")
    fp = sp.integrate(sp.expand(f), (x, 0, _l - _l1), conds="none")
    return sp.simplify(density_collar * fc + density_pipe * fp)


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
        "m_a": axial_integral(rhoA, rp * Ap, phi_shape(x) ** 2),
        "k_a": axial_integral(EA, Ep * Ap, PHI_X**2),
        "b_phi": sp.simplify(phi_shape(_l - _l1)),
        "m_l": span_integral(rhoA * ZETA**2 + rhoI * ZETA_S**2),
        "k_l": span_integral(EI * ZETA_SS**2),
        "g_l": span_integral(ZETA_S**2),
        "G": span_integral(rhoI * ZETA_S**2),
        "e_R": span_integral(rhoA * e0 * ZETA),
        "c_al": span_integral(sp.Rational(1, 2) * EA * PHI_X.subs(x, _l - s) * ZETA_S**2),
        "k_3": span_integral(sp.Rational(1, 2) * EA * ZETA_S**4),
        # zeta = sin(pi s / l1) >= 0 on the span, so |zeta|^3 = zeta^3
        "d": span_integral(P["rho_f"] * P["C_D"] * P["R"] * ZETA**3),
        "zeta_c": zeta_shape(S_CONTACT),
        "J_u": span_integral(rhoA * e0**2),
    }
    return out
