"""The initial step size rule of Hairer, Norsett & Wanner (*Solving ODEs I*, II.4).

Written here so that no path imports SciPy's private ``_ivp`` package; it
performs the same floating-point operations as SciPy's
``scipy.integrate._ivp.common.select_initial_step`` (which ``solve_ivp`` uses),
and ``tests/test_contract.py`` checks that the two agree bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def rms_norm(x: np.ndarray) -> float:
    """Root-mean-square norm ``||x||_2 / sqrt(n)`` [units of x]."""
    return np.linalg.norm(x) / x.size**0.5


def initial_step(
    fun: Callable[[float, np.ndarray], np.ndarray],
    t0: float,
    y0: np.ndarray,
    t_bound: float,
    max_step: float,
    f0: np.ndarray,
    direction: float,
    order: float,
    rtol: float,
    atol: float,
) -> float:
    """A first step size [s] for an explicit Runge-Kutta method.

    Parameters
    ----------
    fun : the right-hand side ``fun(t, y)``; called once, at ``t0 + h0``.
    t0, y0 : initial time [s] and state [SI].
    t_bound : end of the interval [s]; the step never passes it.
    max_step : largest step allowed [s] (``inf``: none).
    f0 : ``fun(t0, y0)``.
    direction : +1 or -1, the direction of integration.
    order : order of the error estimator (4 for RK45, 7 for DOP853); the error
        is ``O(h^(order + 1))``.
    rtol, atol : the tolerances [1], [SI].

    Returns
    -------
    float
        ``min(100 h0, h1, |t_bound - t0|, max_step)`` with (algorithm of II.4)

        .. math::

            d_0 = \\|y_0\\|,\\quad d_1 = \\|f_0\\|,\\quad h_0 = 0.01\\, d_0 / d_1,\\quad
            d_2 = \\|f(t_0 + h_0, y_0 + h_0 f_0) - f_0\\| / h_0,\\quad
            h_1 = (0.01 / \\max(d_1, d_2))^{1/(\\mathrm{order}+1)}

        in the RMS norm scaled by ``atol + rtol |y0|`` (``h0 = 1e-6`` when
        ``d0`` or ``d1`` is below 1e-5; ``h1 = max(1e-6, 1e-3 h0)`` when ``d1``
        and ``d2`` are both below 1e-15).
    """
    if y0.size == 0:
        return np.inf
    interval_length = abs(t_bound - t0)
    if interval_length == 0.0:
        return 0.0
    scale = atol + np.abs(y0) * rtol
    d0 = rms_norm(y0 / scale)
    d1 = rms_norm(f0 / scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, interval_length)  # never beyond t_bound
    y1 = y0 + h0 * direction * f0
    f1 = fun(t0 + h0 * direction, y1)
    d2 = rms_norm((f1 - f0) / scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1 / (order + 1))
    return min(100 * h0, h1, interval_length, max_step)
