"""``simulate``: a Config in, a labelled result Dataset out."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import xarray as xr

from drillvib.integrate import compiled as ivp_compiled
from drillvib.integrate import reference as ivp_scipy
from drillvib.model.initial import initial_state
from drillvib.model.assembly import assemble
from drillvib.config.schema import Config
from drillvib.results.dataset import build_dataset

PATHS = ("compiled", "scipy")
COMPILED_METHODS = ("RK45", "DOP853")


def simulate(
    config: Config,
    *,
    y0: np.ndarray | None = None,
    path: str = "compiled",
    compiled: bool = True,
    progress: Callable[[float], None] | None = None,
) -> xr.Dataset:
    """Simulate one run of ``config`` and return its result Dataset.

    Parameters
    ----------
    config : the complete parameter set (``config.model.kind`` picks the
        axial-lateral or the fully coupled model; ``config.solver`` the method,
        tolerances, duration and output sample rate).
    y0 : initial state [q, qdot] in SI (see ``Dataset.dof`` for the order);
        default :func:`drillvib.initial.initial_state`.
    path : integration path. ``"compiled"`` (default): the compiled
        Dormand-Prince 5(4) loop of :mod:`drillvib.dopri5` with located
        contact events; ``"scipy"``: :func:`scipy.integrate.solve_ivp` with
        ``config.solver.method`` on the compiled right-hand side (the
        reference path).
    compiled : scipy path only: use the Numba right-hand side (``False``: its
        NumPy twin, slow).
    progress : called with the simulated time reached after each chunk.

    Returns
    -------
    xarray.Dataset
        Time series, located impacts, ``attrs["status"]`` (0 finished, -1
        solver failure, -2 interrupted) and ``attrs["message"]``; a failed or
        interrupted run keeps everything computed before it stopped.
    """
    if path not in PATHS:
        raise ValueError(f"path = {path!r}: must be one of {', '.join(PATHS)}")
    model = assemble(config)
    y0 = initial_state(model) if y0 is None else np.asarray(y0, dtype=float)
    if y0.shape != (2 * model.layout.nq,):
        raise ValueError(f"y0 has shape {y0.shape}: must be ({2 * model.layout.nq},) for {model.layout.names()}")
    s = config.solver
    common = dict(method=s.method, rtol=s.rtol, atol=s.atol, max_step=s.max_step, progress=progress)
    if path == "compiled":
        if s.method not in COMPILED_METHODS:
            raise ValueError(
                f"solver.method = {s.method!r}: the compiled path offers {', '.join(COMPILED_METHODS)}; "
                "use path='scipy' for the others"
            )
        integ = ivp_compiled.integrate(
            model, y0, s.duration, s.sample_rate, max_steps_per_second=s.max_steps_per_second, **common
        )
    else:
        integ = ivp_scipy.integrate(model, y0, s.duration, s.sample_rate, compiled=compiled, **common)
    return build_dataset(model, integ, y0)
