"""Runge-Kutta tableaus of the compiled steps, read from SciPy's public solver classes.

The Dormand-Prince 5(4) pair is :class:`scipy.integrate.RK45` (class attributes
``A``, ``B``, ``C``, ``E``); Dormand-Prince 8(5,3) with its 7th-order dense
output is :class:`scipy.integrate.DOP853` (``A``, ``B``, ``C``, ``E3``, ``E5``,
``D``, ``A_EXTRA``, ``C_EXTRA``).  Only Hairer's continuous extension of RK45
(``contd5``) is not in SciPy (whose RK45 interpolates with its own quartic ``P``):
its coefficients are written here.  ``tests/test_contract.py`` checks every
array bit for bit against the literal tables the compiled loop was pinned with.

The arrays are module globals, which Numba freezes into the compiled code as
constants.

References
----------
J. R. Dormand and P. J. Prince, "A family of embedded Runge-Kutta formulae",
J. Comput. Appl. Math. 6 (1980) 19-26, doi:10.1016/0771-050X(80)90013-3.
E. Hairer, S. P. Norsett and G. Wanner, *Solving Ordinary Differential
Equations I*, 2nd ed., Springer 1993, II.5 (DOP853) and II.6 (``contd5``),
doi:10.1007/978-3-540-78862-1.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.integrate import DOP853, RK45

__all__ = ["RK45_A", "RK45_C", "RK45_E", "CONTD5", "DOP853_TABLEAU", "Dop853Tableau"]

# ---------------------------------------------------------------- Dormand-Prince 5(4)
#: stage matrix (7, 7): rows 1..5 of RK45.A, row 6 = the 5th-order weights B, so that the
#: last stage point is y_new and K[6] = f(t + h, y_new) (first same as last)
RK45_A = np.zeros((7, 7))
RK45_A[1:6, :5] = RK45.A[1:]
RK45_A[6, :6] = RK45.B
#: stage times (7,): RK45.C and 1 for the FSAL stage
RK45_C = np.append(RK45.C, 1.0)
#: error weights y5 - y4 (7,); SciPy's E is y4 - y5 (the norm squares it). ``0.0 - E``
#: keeps the zero entry +0.0
RK45_E = 0.0 - RK45.E

#: Hairer's contd5 weights (DOPRI5, Solving ODEs I, II.6) of K[0], K[2..6]
CONTD5 = (
    -12715105075.0 / 11282082432.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
)


# ---------------------------------------------------------------- Dormand-Prince 8(5,3)
class Dop853Tableau(NamedTuple):
    """DOP853 (12 stages, the FSAL stage and 3 dense-output stages), as SciPy's ``DOP853``.

    ``A`` (16, 16) and ``C`` (16,) stack the 12 stages, the FSAL stage (row 12: ``B``,
    time 1) and the 3 extra stages of the dense output (``A_EXTRA``, ``C_EXTRA``).
    """

    A: np.ndarray  # (16, 16)
    B: np.ndarray  # (12,)
    C: np.ndarray  # (16,)
    E3: np.ndarray  # (13,) 3rd-order error weights
    E5: np.ndarray  # (13,) 5th-order error weights
    D: np.ndarray  # (4, 16) dense-output weights


def _dop853() -> Dop853Tableau:
    s = DOP853.n_stages
    A = np.zeros((s + 4, s + 4))
    A[:s, :s] = DOP853.A
    A[s, :s] = DOP853.B
    A[s + 1 :] = DOP853.A_EXTRA
    C = np.concatenate([DOP853.C, [1.0], DOP853.C_EXTRA])

    def c(a):
        return np.ascontiguousarray(a, dtype=np.float64)

    return Dop853Tableau(c(A), c(DOP853.B), c(C), c(DOP853.E3), c(DOP853.E5), c(DOP853.D))


#: the public DOP853 tableau (also for :mod:`drillvib.analysis.floquet`)
DOP853_TABLEAU = _dop853()
