"""Campbell diagram, whirl mode shapes and the critical-speed table of the linear span.

About the straight span under the static bit force P0, circular whirl
``beta = a cos(w t), gamma = a sin(w t)`` of the N-mode span obeys the
gyroscopic eigenproblem (docs/analysis-linear.md §1), solved by
:mod:`drillvib.analysis.whirl` (the one solver of it)

.. math::
   :label: campbell

   (K_0 - w^2 M_l + 2\\Omega w G_r)\\,a = 0,

whose 2N real roots are N forward whirls (w > 0) and N backward whirls
(w < 0, reported as magnitudes).  At Omega = 0 both equal the non-rotating
natural frequencies.  The branches are followed from one speed to the next by
the modal assurance criterion (MAC) of their mode vectors, not by sorting, so a
crossing of two branches is followed through.

Critical speeds (all solved exactly for the speed-dependent branches, by
:func:`~drillvib.analysis.whirl.synchronous_speeds` and
:func:`~drillvib.analysis.whirl.parametric_speed`):

* unbalance, synchronous forward whirl: ``Omega = w_f(Omega)`` ->
  ``(K_0 - Omega^2 (M_l - 2 G_r)) a = 0``;
* bit excitation at n Omega: ``n Omega = w_f(Omega)`` or ``w_b(Omega)`` ->
  ``(K_0 - w^2 (M_l -/+ 2 G_r / n)) a = 0``, ``Omega = w / n``;
* parametric (principal): ``n Omega = w_f(Omega) + w_b(Omega)`` (= 2 omega
  without gyroscopics), Brent's method;
* axial and torsional resonances ``n Omega = omega`` with the natural
  frequencies of :mod:`drillvib.analysis.modal` (no speed dependence).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import scipy.optimize
import xarray as xr

from drillvib.analysis.modal import axial_natural_frequencies, lateral_stiffness, torsional_natural_frequencies
from drillvib.analysis.whirl import DIRECTIONS, parametric_speed, synchronous_speeds, whirl_modes
from drillvib.config.schema import Config
from drillvib.model.assembly import Model, assemble

__all__ = [
    "CriticalSpeed",
    "whirl_modes",
    "mac",
    "track_branches",
    "campbell",
    "lateral_mode_shapes",
    "critical_speeds",
    "critical_speed_table",
]


def _model(x: Model | Config) -> Model:
    return assemble(x) if isinstance(x, Config) else x


def mac(a: np.ndarray, b: np.ndarray, M: np.ndarray | None = None) -> float:
    """Modal assurance criterion (a^T M b)^2 / ((a^T M a)(b^T M b)) [-], 1 for the same shape."""
    M = np.eye(a.size) if M is None else M
    return float((a @ M @ b) ** 2 / ((a @ M @ a) * (b @ M @ b)))


def track_branches(K: np.ndarray, M: np.ndarray, G: np.ndarray, speeds) -> dict[str, np.ndarray]:
    """Whirl branches over ``speeds``, followed by mode shape (MAC, Hungarian assignment).

    Branch j at the first speed is the j-th lowest root of each direction; at each
    next speed the roots of a direction are assigned to the branches so that the sum
    of MAC with the previous vectors is largest, and vector signs are kept continuous.

    Returns
    -------
    dict with ``frequency`` (S, 2, N) [rad/s], ``shape`` (S, 2, N dof, N branch) and
    ``mac`` (S, 2, N), the MAC of each branch with itself at the previous speed.
    """
    speeds = np.asarray(speeds, dtype=float)
    n = K.shape[0]
    S = speeds.size
    freq = np.empty((S, 2, n))
    shape = np.empty((S, 2, n, n))
    macs = np.ones((S, 2, n))
    for i, om in enumerate(speeds):
        f, v = whirl_modes(K, M, G, om)
        if i > 0:
            for d in range(2):
                prev = shape[i - 1, d]
                P = np.array([[mac(prev[:, p], v[d, :, c], M) for c in range(n)] for p in range(n)])
                rows, cols = scipy.optimize.linear_sum_assignment(-P)
                order = cols[np.argsort(rows)]
                f[d], v[d] = f[d, order], v[d][:, order]
                macs[i, d] = P[np.arange(n), order]
                for j in range(n):
                    if prev[:, j] @ M @ v[d, :, j] < 0.0:
                        v[d, :, j] = -v[d, :, j]
        freq[i], shape[i] = f, v
    return {"frequency": freq, "shape": shape, "mac": macs}


def campbell(model: Model | Config, speeds=None, *, excitation_orders=None) -> xr.Dataset:
    """Campbell diagram of the lateral span: forward and backward whirl against rotary speed.

    Parameters
    ----------
    model : assembled model or config (N lateral modes)
    speeds : rotary speeds Omega [rad/s]; default 0..15 rad/s in 301 points
    excitation_orders : orders r of the excitation lines r Omega; default (1, n), n = ``wob.bit_factor``

    Returns
    -------
    Dataset: ``frequency(rotary_speed, direction, mode)`` [rad/s] with the branches
    tracked by MAC, ``split`` = forward - backward (the gyroscopic split),
    ``shape(rotary_speed, direction, dof, mode)`` (modal amplitudes, M-normalised),
    ``mac`` (with the previous speed), ``excitation(order, rotary_speed)`` = r Omega
    and ``parametric_line`` = n Omega / 2 (principal parametric resonance where it
    meets a branch mean).
    """
    m = _model(model)
    speeds = np.linspace(0.0, 15.0, 301) if speeds is None else np.asarray(speeds, dtype=float)
    nbit = int(m.data.p.bit_factor)
    if excitation_orders is None:
        excitation_orders = tuple(sorted({1, nbit} - {0}))
    orders = np.asarray(excitation_orders, dtype=int)
    K, M, G = lateral_stiffness(m), m.Ml, m.data.Gr
    tr = track_branches(K, M, G, speeds)
    N = K.shape[0]
    modes = np.arange(1, N + 1)
    dofs = [f"beta_{k}" for k in modes]
    ds = xr.Dataset(
        {
            "frequency": (
                ("rotary_speed", "direction", "mode"),
                tr["frequency"],
                {"units": "rad/s", "long_name": "whirl frequency (magnitude)"},
            ),
            "split": (
                ("rotary_speed", "mode"),
                tr["frequency"][:, 0] - tr["frequency"][:, 1],
                {"units": "rad/s", "long_name": "gyroscopic split, forward - backward"},
            ),
            "shape": (
                ("rotary_speed", "direction", "dof", "mode"),
                tr["shape"],
                {"units": "1/sqrt(kg)", "long_name": "whirl mode vector, a^T M a = 1"},
            ),
            "mac": (
                ("rotary_speed", "direction", "mode"),
                tr["mac"],
                {"units": "1", "long_name": "MAC with the same branch at the previous speed"},
            ),
            "excitation": (
                ("order", "rotary_speed"),
                orders[:, None] * speeds[None, :],
                {"units": "rad/s", "long_name": "excitation line r Omega"},
            ),
            "parametric_line": (
                ("rotary_speed",),
                0.5 * max(nbit, 1) * speeds,
                {"units": "rad/s", "long_name": "n Omega / 2 (principal parametric resonance)"},
            ),
        },
        coords={
            "rotary_speed": ("rotary_speed", speeds, {"units": "rad/s", "long_name": "rotary speed Omega"}),
            "direction": ("direction", list(DIRECTIONS)),
            "mode": ("mode", modes),
            "dof": ("dof", dofs),
            "order": ("order", orders),
        },
        attrs={
            "bit_factor": int(nbit),
            "static_weight_on_bit_n": m.data.p.wob_static,
            "equation": "(K0 - w^2 Ml + 2 Omega w Gr) a = 0 (docs/analysis-linear.md §1)",
        },
    )
    return ds


def lateral_mode_shapes(model: Model | Config, rotary_speed: float = 0.0, positions=None) -> xr.Dataset:
    """Whirl mode shapes along the span, ``sum_k a_k zeta_k(s)``, scaled to a largest |value| of 1.

    The sign is that of the mode vector ``a`` (its largest component positive).

    Parameters
    ----------
    rotary_speed : Omega [rad/s] (0: the non-rotating modes, forward = backward)
    positions : distances above the bit s [m]; default 101 points on [0, l1]
    """
    m = _model(model)
    l1 = m.span_length
    s = np.linspace(0.0, l1, 101) if positions is None else np.asarray(positions, dtype=float)
    freq, vec = whirl_modes(lateral_stiffness(m), m.Ml, m.data.Gr, rotary_speed)
    N = freq.shape[1]
    Z = m.lateral_basis.values(s).T  # (N, ns): the model's basis (model.lateral_basis)
    defl = np.einsum("dkj,ks->djs", vec, Z)
    defl = defl / np.abs(defl).max(axis=2, keepdims=True)  # sign: that of the mode vector (whirl_modes)
    return xr.Dataset(
        {
            "deflection": (("direction", "mode", "position"), defl, {"units": "1", "long_name": "mode shape"}),
            "frequency": (("direction", "mode"), freq, {"units": "rad/s"}),
        },
        coords={
            "direction": list(DIRECTIONS),
            "mode": np.arange(1, N + 1),
            "position": ("position", s, {"units": "m", "long_name": "distance above the bit s"}),
        },
        attrs={"rotary_speed": float(rotary_speed)},
    )


@dataclass(frozen=True)
class CriticalSpeed:
    """One row of the critical-speed table."""

    kind: str  # unbalance | bit | parametric | axial | torsional
    order: int  # n of n Omega
    mode: int  # mode number (1-based, ascending frequency)
    branch: str  # forward | backward | forward+backward | "" (axial, torsional)
    rotary_speed: float  # [rad/s]
    natural_frequency: float  # the frequency met at that speed [rad/s]
    condition: str

    def as_dict(self) -> dict:
        return asdict(self)


def critical_speeds(model: Model | Config, bit_factors=(1, 2, 3)) -> tuple[CriticalSpeed, ...]:
    """The critical-speed table, sorted by rotary speed (see the module docstring)."""
    m = _model(model)
    K, M, G = lateral_stiffness(m), m.Ml, m.data.Gr
    rows: list[CriticalSpeed] = []
    for k, w in enumerate(synchronous_speeds(K, M, G, 1.0, +1.0)):
        rows.append(CriticalSpeed("unbalance", 1, k + 1, "forward", float(w), float(w), f"Omega = w_f,{k + 1}(Omega)"))
    for n in bit_factors:
        for branch, sign in (("forward", +1.0), ("backward", -1.0)):
            tag = "w_f" if sign > 0 else "w_b"
            for k, w in enumerate(synchronous_speeds(K, M, G, float(n), sign)):
                rows.append(
                    CriticalSpeed("bit", n, k + 1, branch, float(w / n), float(w), f"{n} Omega = {tag},{k + 1}(Omega)")
                )
        for k in range(K.shape[0]):
            om = parametric_speed(K, M, G, n, k)
            rows.append(
                CriticalSpeed(
                    "parametric",
                    n,
                    k + 1,
                    "forward+backward",
                    om,
                    0.5 * n * om,
                    f"{n} Omega = w_f,{k + 1} + w_b,{k + 1} (= 2 w without gyroscopics)",
                )
            )
        for k, w in enumerate(axial_natural_frequencies(m)):
            rows.append(CriticalSpeed("axial", n, k + 1, "", float(w / n), float(w), f"{n} Omega = w_axial,{k + 1}"))
        tor = [w for w in torsional_natural_frequencies(m) if w > 1e-9]
        for k, w in enumerate(tor):
            rows.append(
                CriticalSpeed("torsional", n, k + 1, "", float(w / n), float(w), f"{n} Omega = w_torsional,{k + 1}")
            )
    return tuple(sorted(rows, key=lambda r: (r.rotary_speed, r.kind)))


def critical_speed_table(model: Model | Config, bit_factors=(1, 2, 3)) -> list[dict]:
    """:func:`critical_speeds` as JSON-ready dicts (speeds in rad/s)."""
    return [r.as_dict() for r in critical_speeds(model, bit_factors)]
