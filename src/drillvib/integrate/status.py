"""How a run ended: :class:`Status`, with an actionable message per member, and :class:`SimulationError`.

Modelled on diffrax's ``RESULTS`` (one member per way a solve can end, each
with a message that says what to do) and on SciPy's ``OdeResult.status``
(``0`` success, ``-1`` failure), which :attr:`Status.code` keeps as the
``status`` attribute of a result (plus ``-2``: interrupted, the finished part
kept), so that a reader that only checks ``status != 0`` keeps working.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["Status", "SimulationError"]


class Status(IntEnum):
    """The way an integration ended (``attrs["result"]`` holds its :attr:`label`)."""

    SUCCESS = 0
    NONFINITE_STATE = 1
    STEP_TOO_SMALL = 2
    STEP_BUDGET_SPENT = 3
    SOLVER_FAILED = 4  # a failure SciPy reports with a reason of its own
    INTERRUPTED = 5

    @property
    def code(self) -> int:
        """SciPy's convention: 0 success, -1 solver failure; -2 interrupted (``attrs["status"]``)."""
        if self is Status.SUCCESS:
            return 0
        return -2 if self is Status.INTERRUPTED else -1

    @property
    def label(self) -> str:
        """``"step_budget_spent"``...: the name written to ``attrs["result"]``."""
        return self.name.lower()

    @property
    def failed(self) -> bool:
        """True for a solver failure (not for success, not for an interruption)."""
        return self.code == -1

    def message(self, detail: str = "") -> str:
        """What happened and what to do; ``detail`` (a number, SciPy's own words) is inserted."""
        return _MESSAGES[self].format(detail=detail)

    @classmethod
    def of(cls, label: str) -> Status:
        """The member of a label read back from ``attrs["result"]``."""
        return cls[label.upper()]


_MESSAGES = {
    Status.SUCCESS: "finished",
    Status.NONFINITE_STATE: (
        "non-finite state (NaN or inf): the motion diverged. Check the parameters and the "
        "initial state; if the divergence is numerical, a smaller solver.rtol helps"
    ),
    Status.STEP_TOO_SMALL: (
        "step size too small (below 10 ulp of t): the equations are too stiff or discontinuous "
        "here for an explicit method. Check the parameters, or try solver='scipy' with "
        "solver.method = 'Radau'"
    ),
    Status.STEP_BUDGET_SPENT: (
        "step budget of {detail} steps spent (accepted + rejected). If the case is legitimately "
        "hard (dense contact chatter needs ~2e4 steps per simulated second), raise "
        "solver.max_steps_per_second or pass max_steps="
    ),
    Status.SOLVER_FAILED: "{detail}",
    Status.INTERRUPTED: "interrupted (KeyboardInterrupt); the finished part is kept",
}


class SimulationError(RuntimeError):
    """A run that did not succeed, raised by ``simulate(..., throw=True)``.

    Attributes
    ----------
    result : xarray.Dataset
        The partial result: everything computed before the run stopped, with
        ``attrs["status"]``, ``attrs["result"]`` and ``attrs["message"]``.
    status : Status
        How the run ended.
    """

    def __init__(self, result, status: Status, message: str):
        super().__init__(message)
        self.result = result
        self.status = status
