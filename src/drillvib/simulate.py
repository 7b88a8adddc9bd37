"""``simulate``: a Config in, a labelled result Dataset out."""

from __future__ import annotations

import dataclasses
import math
import os
import warnings
from collections.abc import Callable

import numpy as np
import xarray as xr

from drillvib.config.schema import Config, ConfigError
from drillvib.integrate.common import step_budget
from drillvib.integrate.solvers import COMPILED_METHODS, Compiled, Scipy, solver_of
from drillvib.integrate.status import SimulationError
from drillvib.model.assembly import assemble
from drillvib.model.initial import initial_state
from drillvib.model.sensors import configured_sensors, sensor_series
from drillvib.results.dataset import build_dataset
from drillvib.results.sensors import add_sensors

__all__ = [
    "simulate",
    "PATHS",
    "COMPILED_METHODS",
    "result_size",
    "available_memory",
    "check_memory",
    "check_sensors",
    "with_configured_sensors",
]

#: the integrators' names (``solver=``)
PATHS = ("compiled", "scipy")


def _strategy(solver, path, compiled):
    if path is not None:
        warnings.warn("simulate(path=...) is deprecated: use solver=...", DeprecationWarning, stacklevel=3)
        if path not in PATHS:
            raise ValueError(f"path = {path!r}: must be one of {', '.join(PATHS)}")
        solver = path
    strategy = solver_of(solver)
    if compiled is not None:
        warnings.warn(
            "simulate(compiled=...) is deprecated: use solver=Scipy(compiled_rhs=...)", DeprecationWarning, stacklevel=3
        )
        if isinstance(strategy, Scipy):
            strategy = dataclasses.replace(strategy, compiled_rhs=bool(compiled))
    return strategy


#: derived time series of a result (drillvib.model.derived.series), a bound
N_DERIVED_SERIES = 16
#: copies of the samples a run holds at its peak: the integrator's output array, the
#: Dataset's q/qdot and derived series, and the netCDF bytes made in memory for the write
RESULT_COPIES = 3


def result_size(config: Config) -> tuple[int, int]:
    """``(samples, bytes)`` of the result of ``config``: the time series, one copy [1], [B].

    ``samples = floor(duration * sample_rate) + 1``; each holds the state ``[q, qdot]``
    (``2 nq`` floats, ``nq = M + 2N (+2 coupled)``) and the derived series, 8 bytes each.
    """
    s, m = config.solver, config.model
    n = math.floor(s.duration * s.sample_rate + 1e-9) + 1
    nq = m.axial_modes + 2 * m.lateral_modes + (2 if m.kind == "coupled" else 0)
    return n, n * 8 * (2 * nq + N_DERIVED_SERIES)


def available_memory() -> float:
    """Memory available to a new allocation [B]: ``MemAvailable`` of /proc/meminfo, else
    the free physical pages; ``inf`` where neither is known."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return math.inf


def check_memory(config: Config) -> None:
    """Refuse (:class:`ConfigError`) a run whose samples cannot fit in the available memory.

    The estimate is :data:`RESULT_COPIES` x :func:`result_size`; the memory
    :func:`available_memory`.  Cheaper than the ``MemoryError`` (or the swap
    storm) the allocation would give, and said before any work.
    """
    s = config.solver
    n, size = result_size(config)
    need, have = RESULT_COPIES * size, available_memory()
    if need > have:
        raise ConfigError(
            f"solver.duration x solver.sample_rate = {s.duration:.6g} s x {s.sample_rate:.6g} Hz = {n:.3g} samples: "
            f"the result needs ~{need:.3g} bytes of memory, {have:.3g} are available; shorten the run or lower "
            "the sample rate"
        )


def _duration(t_span) -> float:
    t0, t1 = (float(v) for v in t_span)
    if t0 != 0.0:
        raise ValueError(f"t_span = {tuple(t_span)}: runs start at t = 0 (the drive's reference angle is Omega t)")
    if not t1 > 0.0:
        raise ValueError(f"t_span = {tuple(t_span)}: the end must be > 0 [s]")
    return t1


def with_configured_sensors(ds: xr.Dataset, model) -> xr.Dataset:
    """``ds`` with the logs of the configuration's sensors (``sensors.positions``), if it has any.

    :func:`drillvib.results.sensors.add_sensors` on the run's own states; a
    sensor beyond the lateral model is an error of the configuration (ValueError,
    one line).
    """
    sensors = configured_sensors(model.config)
    return add_sensors(ds, sensors, model) if sensors else ds


def check_sensors(model, y0: np.ndarray) -> None:
    """ConfigError (one line) for a configured sensor the model cannot carry, before any integration.

    Each sensor's record at the initial state: a sensor beyond the lateral model or
    outside its component fails here, not after the run.
    """
    sensors = configured_sensors(model.config)
    if not sensors:
        return
    try:
        sensor_series(model, np.zeros(1), np.asarray(y0, dtype=float)[None, :], sensors)
    except ValueError as exc:
        raise ConfigError(f"sensors.positions: {exc}") from None


def simulate(
    config: Config,
    *,
    solver: str | Compiled | Scipy = "compiled",
    y0: np.ndarray | None = None,
    t_span: tuple[float, float] | None = None,
    max_steps: int | None = None,
    progress: Callable[[float], None] | None = None,
    throw: bool = False,
    path: str | None = None,
    compiled: bool | None = None,
) -> xr.Dataset:
    """Simulate one run of ``config`` and return its result Dataset.

    Parameters
    ----------
    config : the complete parameter set (``config.model.kind`` picks the
        axial-lateral or the fully coupled model; ``config.solver`` the method,
        tolerances, duration, output sample rate, step bound and budget).
    solver : the integrator: ``"compiled"`` (default; :class:`Compiled`, the
        compiled Dormand-Prince loop with located events, ``solver.method``
        RK45 or DOP853) or ``"scipy"`` (:class:`Scipy`,
        :func:`scipy.integrate.solve_ivp` with ``config.solver.method`` on the
        compiled right-hand side, the reference), or a strategy object such as
        ``Scipy(method="Radau")``.
    y0 : initial state [q, qdot] in SI (see ``Dataset.dof`` for the order);
        default :func:`drillvib.model.initial.initial_state`.
    t_span : ``(0, T)``: simulate T [s] instead of ``config.solver.duration``
        (the result's config records T).
    max_steps : step budget, accepted + rejected steps [1]; default
        ``max(1000, solver.max_steps_per_second * duration)``.
    progress : called with the simulated time reached after each chunk; a
        ``KeyboardInterrupt`` raised in it stops the run (status -2).
    throw : raise :class:`~drillvib.integrate.status.SimulationError`, which
        carries the partial result, instead of returning a failed or
        interrupted one.
    path : deprecated alias of ``solver`` (``"compiled"`` or ``"scipy"``).
    compiled : deprecated: ``solver=Scipy(compiled_rhs=...)``.

    Returns
    -------
    xarray.Dataset
        Time series, located impacts and stick phases; in ``attrs``:
        ``status`` (0 finished, -1 solver failure, -2 interrupted),
        ``result`` (the :class:`~drillvib.integrate.status.Status` label),
        ``message``, the statistics ``nfev``, ``n_steps``,
        ``n_rejected_steps``, ``wall_time_s`` (NaN where the integrator cannot
        count them) and the declarations ``locates_contacts``,
        ``locates_sticks`` (see :func:`drillvib.integrate.result.result_attrs`).
        A failed or interrupted run keeps everything computed before it
        stopped.

    Raises
    ------
    ConfigError
        Before any work, when the samples cannot fit in the available memory
        (:func:`check_memory`).
    SimulationError
        With ``throw=True``, when the run did not succeed.

    Examples
    --------
    >>> import drillvib
    >>> cfg = drillvib.override(drillvib.preset("paper"), {"solver.duration": 1.0})
    >>> ds = drillvib.simulate(cfg)
    >>> ds.attrs["result"], ds.sizes["time"], ds.attrs["locates_sticks"]
    ('success', 201, 1)
    """
    strategy = _strategy(solver, path, compiled)
    if t_span is not None:
        config = dataclasses.replace(config, solver=dataclasses.replace(config.solver, duration=_duration(t_span)))
    s = config.solver
    strategy.check(getattr(strategy, "method", None) or s.method)
    check_memory(config)
    model = assemble(config)
    y0 = initial_state(model) if y0 is None else np.asarray(y0, dtype=float)
    if y0.shape != (2 * model.layout.nq,):
        raise ValueError(f"y0 has shape {y0.shape}: must be ({2 * model.layout.nq},) for {model.layout.names()}")
    check_sensors(model, y0)
    budget = step_budget(s.max_steps_per_second, s.duration) if max_steps is None else float(max_steps)
    integ = strategy.integrate(
        model, y0, s.duration, s.sample_rate, method=s.method, rtol=s.rtol, atol=s.atol, max_step=s.max_step,
        max_steps=budget, progress=progress,
    )  # fmt: skip
    ds = with_configured_sensors(build_dataset(model, integ, y0), model)
    if throw and not integ.success:
        raise SimulationError(ds, integ.result, integ.message)
    return ds
