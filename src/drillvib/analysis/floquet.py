"""Parametric resonance of the lateral span: Floquet analysis of the linearised equations.

About the straight span (no contact, the quadratic mud drag and the cubic
stiffening vanish at first order; the unbalance is a forcing and is left out of
the homogeneous problem), the lateral modal coordinates ``q = [beta, gamma]``
of the axial-lateral model (theta = Omega t) obey (docs/analysis-linear.md §2)

.. math::
   :label: floquet-lateral

   M_l\\ddot\\beta + C_l\\dot\\beta + 2\\Omega G_r\\dot\\gamma + K(t)\\beta = 0,\\qquad
   M_l\\ddot\\gamma + C_l\\dot\\gamma - 2\\Omega G_r\\dot\\beta + K(t)\\gamma = 0,

   K(t) = K_0 + P_f\\,[S\\sin(n\\Omega t) + S_c\\cos(n\\Omega t)],

with ``K_0`` = :func:`drillvib.model.statics.lateral_stiffness` (stiffness under P0),
``S = G_l`` (the geometric stiffness of the fluctuating bit force of eq. 9,
``P(t) G_l`` in eq. 23) and ``S_c = 0``.  With ``axial_response=True`` the
steady forced response of the axial modes to ``P_f sin(n Omega t)`` (eq. 22)
adds its dynamic strain of the span, ``sum_i alpha_i(t) E_i`` with
``E_i = int EA phi_i' zeta_s zeta_s^T ds``, to ``S`` and ``S_c``: that is the
complete linearisation of the simulated axial-lateral equations about their
periodic axial state.  The default (``False``) keeps ``P(t) G_l`` only.

The 4N-dimensional first-order system ``x' = A(t) x`` is periodic with the
forcing period ``T = 2 pi / (n Omega)``; its monodromy matrix
``Phi(T)`` (``Phi' = A Phi``, ``Phi(0) = I``) has the Floquet multipliers as
eigenvalues, and the motion is parametrically unstable where the largest
multiplier ``|mu|max > 1``.  ``Phi(T)`` is integrated by a compiled fixed-step
8th-order Runge-Kutta (the 12-stage DOP853 tableau of Hairer, with SciPy's
coefficients) with a step of at most ``step_radians / rho(A)`` (rho the
spectral radius of A over the period), or by ``scipy.integrate.solve_ivp``
(DOP853, rtol 1e-12) as the reference; the tests compare the two and both with
the Mathieu transition curves.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numba
import numpy as np
import scipy.optimize
import xarray as xr
from scipy.integrate import DOP853, solve_ivp

from drillvib.analysis.modal import lateral_stiffness
from drillvib.analysis.whirl import parametric_speed, signed_whirl_roots
from drillvib.config.schema import Config
from drillvib.model.assembly import Model, assemble

__all__ = [
    "LateralSystem",
    "Interval",
    "lateral_system",
    "parametric_stiffness",
    "state_matrices",
    "monodromy",
    "floquet_multipliers",
    "max_multiplier",
    "predicted_resonances",
    "instability_intervals",
    "stability_chart",
]

# 8th-order solution of DOP853: 12 stages (the public class attributes of scipy.integrate.DOP853)
_RK_A = np.ascontiguousarray(DOP853.A, dtype=np.float64)
_RK_B = np.ascontiguousarray(DOP853.B, dtype=np.float64)
_RK_C = np.ascontiguousarray(DOP853.C, dtype=np.float64)

#: default speed range of the interval search [rad/s]
SPEED_RANGE = (0.5, 15.0)
#: most fixed RK8 steps of one monodromy matrix (a paper span needs ~10^2..10^4; at ~1 us a step, 10^7 is seconds
#: per speed and a scan of hundreds of speeds would take hours): beyond it the input is refused
MAX_STEPS = 10_000_000


@dataclass(frozen=True, eq=False)
class LateralSystem:
    """Matrices of eq. (floquet-lateral) for N lateral modes (SI, modal coordinates [m]).

    ``axial_*`` are ``None`` unless the forced axial response is included.
    """

    mass: np.ndarray  # (N, N) M_l [kg]
    damping: np.ndarray  # (N, N) C_l [N s/m]
    gyroscopic: np.ndarray  # (N, N) G_r [kg]; the force is 2 Omega G_r (gamma', -beta')
    stiffness: np.ndarray  # (N, N) K_0 under P0 [N/m]
    geometric: np.ndarray  # (N, N) G_l, stiffness per unit axial force [1/m]
    fluctuation: float  # P_f [N]
    axial_mass: np.ndarray | None = None  # (M, M) [kg]
    axial_damping: np.ndarray | None = None  # (M, M) [N s/m]
    axial_stiffness: np.ndarray | None = None  # (M, M) [N/m]
    axial_load: np.ndarray | None = None  # (M,) phi_i(l - l1), generalised force per unit P [-]
    axial_strain: np.ndarray | None = None  # (M, N, N) E_i [N/m^2]

    @property
    def n_modes(self) -> int:
        return self.stiffness.shape[0]

    def with_fluctuation(self, fluctuation: float) -> LateralSystem:
        """The same system with another amplitude P_f [N]."""
        return replace(self, fluctuation=float(fluctuation))

    def without(self, *, gyroscopic: bool = False, damping: bool = False) -> LateralSystem:
        """A copy with the gyroscopic and/or damping matrices set to zero (for checks)."""
        out = self
        if gyroscopic:
            out = replace(out, gyroscopic=np.zeros_like(out.gyroscopic))
        if damping:
            out = replace(out, damping=np.zeros_like(out.damping))
        return out


@dataclass(frozen=True)
class Interval:
    """One interval of rotary speed with parametric instability."""

    low: float  # [rad/s]
    high: float  # [rad/s]
    max_multiplier: float  # largest |mu| inside [-]
    speed_at_max: float  # [rad/s]
    bit_factor: int
    at_range_edge: bool = False  # True if it is cut by the ends of the search range


def _model(x: Model | Config) -> Model:
    return assemble(x) if isinstance(x, Config) else x


def _system(x: LateralSystem | Model | Config) -> LateralSystem:
    return x if isinstance(x, LateralSystem) else lateral_system(x)


def lateral_system(
    model: Model | Config, *, fluctuation: float | None = None, axial_response: bool = False
) -> LateralSystem:
    """The linearised lateral system of ``model`` (eq. floquet-lateral).

    Parameters
    ----------
    model : assembled model or config (any number of lateral modes N)
    fluctuation : P_f [N]; default ``wob.fluctuation`` of the config
    axial_response : include the dynamic span strain of the forced axial modes
    """
    m = _model(model)
    d = m.data
    pf = m.data.p.wob_fluctuation if fluctuation is None else float(fluctuation)
    sys_ = LateralSystem(
        mass=np.array(m.Ml, dtype=float),
        damping=np.array(d.Cl, dtype=float),
        gyroscopic=np.array(d.Gr, dtype=float),
        stiffness=lateral_stiffness(m),
        geometric=np.array(d.Gl, dtype=float),
        fluctuation=pf,
    )
    if not axial_response:
        return sys_
    # E_i = sum_q w EA phi_i'(l - s_q) zeta_s(s_q) zeta_s(s_q)^T  (kernel: h = wEA eps)
    E = np.einsum("q,qi,qk,ql->ikl", d.wEA, d.Fsq, d.Zsq, d.Zsq)
    return replace(
        sys_,
        axial_mass=np.array(m.Ma, dtype=float),
        axial_damping=np.array(d.Ca, dtype=float),
        axial_stiffness=np.array(d.Ka, dtype=float),
        axial_load=np.array(d.bphi, dtype=float),
        axial_strain=E,
    )


def parametric_stiffness(system: LateralSystem, forcing_frequency: float) -> tuple[np.ndarray, np.ndarray]:
    """(S, S_c): the stiffness per unit P_f multiplying sin and cos of n Omega t [1/m].

    With the axial response: alpha = Im(A e^{i nu t}) per unit P_f, with
    (K_a - nu^2 M_a + i nu C_a) A = phi(l - l1) (eq. 22 with P = P_f sin nu t),
    so S = G_l + sum Re(A_i) E_i and S_c = sum Im(A_i) E_i.
    """
    S = system.geometric.copy()
    Sc = np.zeros_like(S)
    if system.axial_strain is not None:
        nu = forcing_frequency
        H = system.axial_stiffness - nu**2 * system.axial_mass + 1j * nu * system.axial_damping
        amp = np.linalg.solve(H, system.axial_load.astype(complex))
        S = S + np.tensordot(amp.real, system.axial_strain, axes=1)
        Sc = np.tensordot(amp.imag, system.axial_strain, axes=1)
    return S, Sc


def state_matrices(system: LateralSystem, rotary_speed: float, bit_factor: int) -> tuple[np.ndarray, ...]:
    """(A0, As, Ac) with A(t) = A0 + sin(n Omega t) As + cos(n Omega t) Ac, x = [beta, gamma, beta', gamma'].

    A0 = [[0, I], [-M^-1 K0, -M^-1 D]], D = [[C, 2 Omega G], [-2 Omega G, C]] (4N x 4N).
    """
    N = system.n_modes
    nu = bit_factor * rotary_speed
    Minv = np.linalg.inv(system.mass)
    S, Sc = parametric_stiffness(system, nu)
    Z = np.zeros((N, N))
    G2 = 2.0 * rotary_speed * system.gyroscopic
    D = np.block([[system.damping, G2], [-G2, system.damping]])
    M2inv = np.block([[Minv, Z], [Z, Minv]])

    def blk(K):
        return np.block([[K, Z], [Z, K]])

    Z2, I2 = np.zeros((2 * N, 2 * N)), np.eye(2 * N)
    A0 = np.block([[Z2, I2], [-M2inv @ blk(system.stiffness), -M2inv @ D]])
    As = np.block([[Z2, Z2], [-M2inv @ blk(system.fluctuation * S), Z2]])
    Ac = np.block([[Z2, Z2], [-M2inv @ blk(system.fluctuation * Sc), Z2]])
    return A0, As, Ac


@numba.njit(cache=True, fastmath=False)
def _monodromy_rk8(A0, As, Ac, nu, period, nsteps, a, b, c):
    """Phi(period) of Phi' = (A0 + sin(nu t) As + cos(nu t) Ac) Phi, Phi(0) = I, by nsteps equal RK8 steps.

    The state matrix is first order in form, A = [[0, I], [X(t), Y]] (``state_matrices``): the top
    half of each stage product A Z is the bottom half of Z, copied, and the bottom half skips the
    structural zeros.  Every entry is still the sum over k of A[r, k] Z[k, s] in ascending k (and
    each stage sum in ascending j), so the result is bit for bit that of the plain triple loop;
    the loops run with the column index innermost, which the compiler vectorises.
    """
    n = A0.shape[0]
    h2 = n // 2
    ns = b.shape[0]
    Y = np.eye(n)
    K = np.zeros((ns, n, n))
    Zs = np.empty((n, n))
    At = np.empty((h2, n))  # the bottom rows of A(t)
    h = period / nsteps
    for step in range(nsteps):
        t0 = step * h
        for i in range(ns):
            for r in range(n):
                for s in range(n):
                    Zs[r, s] = Y[r, s]
            for j in range(i):
                if a[i, j] != 0.0:
                    ha = h * a[i, j]
                    for r in range(n):
                        for s in range(n):
                            Zs[r, s] += ha * K[j, r, s]
            ti = t0 + c[i] * h
            si = math.sin(nu * ti)
            ci = math.cos(nu * ti)
            for r in range(h2):
                for s in range(n):
                    At[r, s] = A0[h2 + r, s] + si * As[h2 + r, s] + ci * Ac[h2 + r, s]
            for r in range(h2):
                for s in range(n):
                    K[i, r, s] = Zs[h2 + r, s]
                    K[i, h2 + r, s] = 0.0
            for r in range(h2):
                for k in range(n):
                    x = At[r, k]
                    if x != 0.0:
                        for s in range(n):
                            K[i, h2 + r, s] += x * Zs[k, s]
        for i in range(ns):
            if b[i] != 0.0:
                hb = h * b[i]
                for r in range(n):
                    for s in range(n):
                        Y[r, s] += hb * K[i, r, s]
    return Y


def _first_order_form(A0, As, Ac) -> bool:
    """Whether A(t) = [[0, I], [X(t), Y]] (the form ``_monodromy_rk8`` relies on)."""
    h = A0.shape[0] // 2
    top = np.hstack([np.zeros((h, h)), np.eye(h)])
    return bool(np.array_equal(A0[:h], top) and not As[:h].any() and not Ac[:h].any())


def _spectral_radius(A0, As, Ac, samples: int = 16) -> float:
    ph = 2.0 * np.pi * np.arange(samples) / samples
    stack = np.array([A0 + math.sin(p) * As + math.cos(p) * Ac for p in ph])
    return float(np.max(np.abs(np.linalg.eigvals(stack))))


def monodromy(
    system: LateralSystem,
    rotary_speed: float,
    bit_factor: int,
    *,
    method: str = "compiled",
    step_radians: float = 0.1,
    rtol: float = 1e-12,
    atol: float = 1e-14,
) -> np.ndarray:
    """Monodromy matrix Phi(T), T = 2 pi / (n Omega), of eq. (floquet-lateral) (4N x 4N).

    Parameters
    ----------
    rotary_speed : Omega [rad/s], > 0
    bit_factor : n (integer >= 1)
    method : ``"compiled"`` (fixed-step RK8, step <= step_radians / rho(A)) or ``"scipy"``
        (solve_ivp DOP853 with ``rtol``, ``atol``)
    """
    if not rotary_speed > 0.0 or bit_factor < 1:
        raise ValueError(f"monodromy needs rotary_speed > 0 and bit_factor >= 1 (got {rotary_speed}, {bit_factor})")
    nu = bit_factor * rotary_speed
    period = 2.0 * math.pi / nu
    A0, As, Ac = state_matrices(system, rotary_speed, bit_factor)
    if method == "compiled":
        if not _first_order_form(A0, As, Ac):
            raise ValueError("monodromy: the state matrix is not of the first-order form [[0, I], [X, Y]]")
        radius = _spectral_radius(A0, As, Ac)
        steps = period * radius / step_radians if math.isfinite(radius) else math.inf
        if not steps <= MAX_STEPS:
            raise ValueError(
                f"monodromy: the fastest mode ({radius:.3g} rad/s) needs {steps:.3g} RK8 steps per forcing period "
                f"(at most {MAX_STEPS:.0e}): the stiffnesses and masses are far outside a drill string's "
                "(check densities, moduli and lengths)"
            )
        nsteps = max(16, math.ceil(steps))
        return _monodromy_rk8(A0, As, Ac, nu, period, nsteps, _RK_A, _RK_B, _RK_C)
    if method == "scipy":
        n = A0.shape[0]

        def f(t, y):
            return ((A0 + math.sin(nu * t) * As + math.cos(nu * t) * Ac) @ y.reshape(n, n)).ravel()

        sol = solve_ivp(f, (0.0, period), np.eye(n).ravel(), method="DOP853", rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(f"monodromy: solve_ivp failed: {sol.message}")
        return sol.y[:, -1].reshape(n, n)
    raise ValueError(f"monodromy method {method!r}: must be 'compiled' or 'scipy'")


def floquet_multipliers(system: LateralSystem, rotary_speed: float, bit_factor: int, **kw) -> np.ndarray:
    """Eigenvalues mu of the monodromy matrix, by decreasing modulus [-].

    A multiplier is mu = exp(s T) for a Floquet exponent s: the growth rate of that
    solution is ln|mu| / T [1/s], T = 2 pi / (n Omega).  ``**kw`` as :func:`monodromy`.
    """
    mu = np.linalg.eigvals(monodromy(system, rotary_speed, bit_factor, **kw))
    return mu[np.argsort(-np.abs(mu))]


def max_multiplier(system: LateralSystem, rotary_speed: float, bit_factor: int, **kw) -> float:
    """Largest Floquet multiplier modulus |mu|max [-] (> 1: parametrically unstable)."""
    return float(np.max(np.abs(floquet_multipliers(system, rotary_speed, bit_factor, **kw))))


def predicted_resonances(system: LateralSystem, bit_factor: int, orders=(1, 2, 3, 4)) -> np.ndarray:
    """Speeds where n Omega = (w_a - w_b) / k for two signed whirl roots w_a > w_b [rad/s].

    The whirl roots are +omega_f,j (forward) and -omega_b,j (backward), from
    :func:`drillvib.analysis.whirl.signed_whirl_roots`.  The pairs (forward j,
    backward j) give the principal (k = 1) and higher parametric resonances
    k n Omega = omega_f,j + omega_b,j (= 2 omega_j without gyroscopics), solved
    exactly by :func:`drillvib.analysis.whirl.parametric_speed` (order k n); the
    other pairs are combination resonances, found by fixed-point iteration on the
    speed dependence of the roots.  Used only to refine the scan of
    :func:`instability_intervals` where narrow tongues can hide.
    """
    K, M, G = system.stiffness, system.mass, system.gyroscopic
    base = signed_whirl_roots(K, M, G, 0.0)
    n = system.n_modes
    out = []
    for a in range(base.size):
        for b in range(base.size):
            if base[a] <= base[b]:
                continue
            for k in orders:
                if a < n and b == n + a:  # forward j with backward j: a parametric resonance
                    try:
                        out.append(parametric_speed(K, M, G, k * bit_factor, a))
                    except ValueError:  # complex whirl roots (buckled span): no prediction
                        pass
                    continue
                om = (base[a] - base[b]) / (k * bit_factor)
                for _ in range(4):
                    r = signed_whirl_roots(K, M, G, om)
                    om = (r[a] - r[b]) / (k * bit_factor)
                out.append(om)
    out = np.array(out)
    return np.unique(np.round(out[np.isfinite(out)], 12))


#: the screening scan of :func:`instability_intervals`: step factor over the requested step, and the
#: margin below 1 + threshold under which a screened speed is not recomputed
SCREEN_FACTOR = 3.0
SCREEN_MARGIN = 1e-3


def _scan(system: LateralSystem, speeds: np.ndarray, bit_factor: int, level: float, progress, **kw) -> np.ndarray:
    """|mu|max at every speed: screened with a coarser step where ``level`` is finite (see instability_intervals)."""
    screened = level < math.inf and kw.get("method", "compiled") == "compiled"
    kw_scan = dict(kw, step_radians=SCREEN_FACTOR * kw.get("step_radians", 0.1)) if screened else kw
    mus = np.empty(speeds.size)
    for i, om in enumerate(speeds):
        mus[i] = max_multiplier(system, om, bit_factor, **kw_scan)
        if screened and mus[i] > level - SCREEN_MARGIN:
            mus[i] = max_multiplier(system, om, bit_factor, **kw)
        if progress is not None:
            progress(i + 1, speeds.size)
    return mus


def instability_intervals(
    system: LateralSystem | Model | Config,
    bit_factor: int,
    speed_range: tuple[float, float] = SPEED_RANGE,
    *,
    n_scan: int = 400,
    threshold: float = 1e-6,
    xtol: float = 1e-9,
    screen: bool = True,
    progress: Callable[[int, int], None] | None = None,
    **kw,
) -> tuple[Interval, ...]:
    """Intervals of rotary speed where |mu|max > 1 + threshold, for bit factor n.

    A uniform scan of ``n_scan`` speeds, refined by 241-point grids within ±3 % of each
    :func:`predicted_resonances` speed (spacing 0.025 % there, for the narrow higher-order
    tongues; a tongue narrower than the local spacing can be missed).  With ``screen`` (and
    the compiled monodromy) each scan speed is first integrated with a step
    ``SCREEN_FACTOR`` times larger, and recomputed with the requested step where that
    screened |mu|max exceeds 1 + threshold - ``SCREEN_MARGIN``: the screen's error in
    |mu|max (measured 1.2e-10 on the paper preset, tests/test_stability_speed.py) is far below the margin, so
    every scan speed is classified as the unscreened scan classifies it and the intervals
    are the same numbers (the same Brent brackets on the same function).  Then each
    boundary is refined by Brent's method on |mu|max(Omega) - 1 - threshold to ``xtol``
    [rad/s], and the largest multiplier inside is found by a bounded scalar search.
    ``threshold`` (default 1e-6) keeps round-off of an undamped system, whose
    multipliers are exactly on the unit circle outside the tongues, from counting as
    instability; it moves a boundary by about threshold / (d|mu|/dOmega).

    Parameters
    ----------
    system : the linearised span (:func:`lateral_system`), or a model or config
    bit_factor : n of P(t) = P0 + P_f sin(n Omega t), integer >= 1
    speed_range : (low, high) rotary speeds searched [rad/s], 0 < low < high
    n_scan : number of uniformly spaced scan speeds
    threshold : |mu|max above 1 + threshold counts as unstable [-]
    xtol : absolute tolerance of the boundaries [rad/s]
    screen : screen the scan with a coarser step (see above); False: every scan speed at the requested step
    progress : called as ``progress(done, total)`` after each scan speed (for a progress display)
    **kw : passed to :func:`monodromy` (``method``, ``step_radians``)

    Returns
    -------
    The intervals, ascending in speed (an empty tuple if none); ``at_range_edge``
    marks one that is cut by an end of ``speed_range``.
    """
    system = _system(system)
    lo, hi = float(speed_range[0]), float(speed_range[1])
    if not 0.0 < lo < hi:
        raise ValueError(f"speed range ({lo}, {hi}): must satisfy 0 < low < high [rad/s]")
    grid = [np.linspace(lo, hi, n_scan)]
    for om in predicted_resonances(system, bit_factor):
        if lo <= om * 1.03 and om * 0.97 <= hi:
            grid.append(np.linspace(max(lo, 0.97 * om), min(hi, 1.03 * om), 241))
    speeds = np.unique(np.concatenate(grid))
    level = 1.0 + threshold
    mus = _scan(system, speeds, bit_factor, level if screen else math.inf, progress, **kw)
    unstable = mus > level

    def g(om):
        return max_multiplier(system, om, bit_factor, **kw) - level

    out = []
    i = 0
    while i < len(speeds):
        if not unstable[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(speeds) and unstable[j + 1]:
            j += 1
        edge = i == 0 or j == len(speeds) - 1
        a = speeds[i] if i == 0 else scipy.optimize.brentq(g, speeds[i - 1], speeds[i], xtol=xtol)
        b = speeds[j] if j == len(speeds) - 1 else scipy.optimize.brentq(g, speeds[j], speeds[j + 1], xtol=xtol)
        k = i + int(np.argmax(mus[i : j + 1]))
        best_om, best_mu = speeds[k], mus[k]
        if b > a:
            res = scipy.optimize.minimize_scalar(
                lambda om: -max_multiplier(system, om, bit_factor, **kw),
                bounds=(a if k == i else speeds[k - 1], b if k == j else speeds[k + 1]),
                method="bounded",
                options={"xatol": 1e-7},
            )
            if -res.fun > best_mu:
                best_om, best_mu = float(res.x), float(-res.fun)
        out.append(Interval(float(a), float(b), float(best_mu), float(best_om), int(bit_factor), bool(edge)))
        i = j + 1
    return tuple(out)


def stability_chart(
    system: LateralSystem | Model | Config,
    bit_factor: int,
    speeds: np.ndarray,
    fluctuations: np.ndarray,
    *,
    threshold: float = 1e-6,
    **kw,
) -> xr.Dataset:
    """|mu|max over a grid of (P_f, Omega): the Ince-Strutt chart of the span.

    Parameters
    ----------
    speeds : rotary speeds Omega [rad/s], > 0
    fluctuations : amplitudes P_f [N] (the sign does not matter: -P_f is a shift by T/2)

    Returns
    -------
    Dataset with ``max_multiplier(fluctuation, rotary_speed)`` and
    ``unstable = max_multiplier > 1 + threshold``.
    """
    system = _system(system)
    speeds = np.asarray(speeds, dtype=float)
    fluctuations = np.asarray(fluctuations, dtype=float)
    mu = np.empty((fluctuations.size, speeds.size))
    for i, pf in enumerate(fluctuations):
        s = system.with_fluctuation(pf)
        for j, om in enumerate(speeds):
            mu[i, j] = max_multiplier(s, om, bit_factor, **kw)
    ds = xr.Dataset(
        {
            "max_multiplier": (
                ("fluctuation", "rotary_speed"),
                mu,
                {"units": "1", "long_name": "largest Floquet multiplier |mu|"},
            ),
            "unstable": (
                ("fluctuation", "rotary_speed"),
                mu > 1.0 + threshold,
                {"long_name": f"|mu| > 1 + {threshold:g}"},
            ),
        },
        coords={
            "fluctuation": ("fluctuation", fluctuations, {"units": "N", "long_name": "WOB fluctuation amplitude P_f"}),
            "rotary_speed": ("rotary_speed", speeds, {"units": "rad/s", "long_name": "rotary speed Omega"}),
        },
        attrs={"bit_factor": int(bit_factor), "threshold": threshold, "static_weight_on_bit_note": "K_0 under P0"},
    )
    return ds
