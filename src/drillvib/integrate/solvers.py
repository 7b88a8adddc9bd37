"""Integrators as strategies: ``simulate(config, solver=Compiled())`` or ``solver="scipy"``.

As diffrax passes ``solver=Dopri5()`` to ``diffeqsolve`` and SciPy takes
``method=`` in ``solve_ivp``, :func:`drillvib.simulate.simulate` takes a small,
frozen strategy object (or its name) that integrates an assembled model.
Every strategy fills the same :class:`~drillvib.integrate.result.Integration`
(status, message, statistics) and declares what it locates.

==========  ==========================================  ======================
strategy    integrator                                  locates
==========  ==========================================  ======================
Compiled    compiled Dormand-Prince 5(4) / 8(5,3) loop  contacts; stick phases
            (:mod:`drillvib.integrate.compiled`)        (Karnopp, coupled)
Scipy       :func:`scipy.integrate.solve_ivp`, any of   contacts; stick phases
            its methods (:mod:`~.reference`)            (Karnopp, coupled)
==========  ==========================================  ======================
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

import drillvib.integrate.compiled as _compiled
import drillvib.integrate.reference as _reference
from drillvib.integrate.result import Integration
from drillvib.model.assembly import Model

__all__ = ["Compiled", "Scipy", "SOLVERS", "solver_of", "COMPILED_METHODS"]

#: the methods of the compiled loop (:data:`drillvib.integrate.compiled.COMPILED_METHODS`)
COMPILED_METHODS = _compiled.COMPILED_METHODS


@dataclass(frozen=True)
class Compiled:
    """The compiled loop (default).  ``method``: ``"RK45"`` or ``"DOP853"``; None: ``solver.method``."""

    method: str | None = None
    chunk: float = 1.0  # simulated time per call into compiled code [s]

    name = "compiled"

    def check(self, method: str) -> None:
        """Raise ``ValueError`` for a method this integrator does not offer
        (:func:`drillvib.integrate.compiled.check_method`)."""
        _compiled.check_method(method)

    def integrate(
        self,
        model: Model,
        y0: np.ndarray,
        duration: float,
        sample_rate: float,
        *,
        method: str,
        rtol: float,
        atol: float,
        max_step: float,
        max_steps: float,
        progress: Callable[[float], None] | None = None,
    ) -> Integration:
        """Integrate ``model`` over [0, duration]; see :func:`drillvib.integrate.compiled.integrate`."""
        return _compiled.integrate(
            model, y0, duration, sample_rate, method=self.method or method, rtol=rtol, atol=atol, max_step=max_step,
            max_steps=max_steps, chunk=self.chunk, progress=progress,
        )  # fmt: skip


@dataclass(frozen=True)
class Scipy:
    """:func:`scipy.integrate.solve_ivp` (the reference path).

    ``method``: any of solve_ivp's (None: ``solver.method``); ``compiled_rhs``:
    the Numba right-hand side (False: its NumPy twin, slow).
    """

    method: str | None = None
    compiled_rhs: bool = True
    chunk: float = 1.0  # simulated time per solve_ivp call [s]

    name = "scipy"

    def check(self, method: str) -> None:
        """Any method solve_ivp knows is accepted (it raises for the others)."""

    def integrate(
        self,
        model: Model,
        y0: np.ndarray,
        duration: float,
        sample_rate: float,
        *,
        method: str,
        rtol: float,
        atol: float,
        max_step: float,
        max_steps: float,
        progress: Callable[[float], None] | None = None,
    ) -> Integration:
        """Integrate ``model`` over [0, duration]; see :func:`drillvib.integrate.reference.integrate`."""
        return _reference.integrate(
            model, y0, duration, sample_rate, method=self.method or method, rtol=rtol, atol=atol,
            max_step=max_step, max_steps=max_steps, compiled=self.compiled_rhs, chunk=self.chunk,
            progress=progress,
        )  # fmt: skip


#: name -> default strategy
SOLVERS = {"compiled": Compiled(), "scipy": Scipy()}


def solver_of(solver: str | Compiled | Scipy) -> Compiled | Scipy:
    """The strategy of a name (``"compiled"``, ``"scipy"``) or a strategy itself."""
    if isinstance(solver, str):
        if solver not in SOLVERS:
            raise ValueError(f"solver = {solver!r}: must be one of {', '.join(SOLVERS)} or a strategy object")
        return SOLVERS[solver]
    if not callable(getattr(solver, "integrate", None)):
        raise TypeError(f"solver = {solver!r}: not a name nor an integrator strategy (Compiled(), Scipy())")
    return solver
