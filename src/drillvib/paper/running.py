"""Running the paper's cases: one sweep of :mod:`drillvib.sweep` per configuration.

Every configuration (the preset, the contact variant, each sensitivity variant,
the parametric cases) is one sweep over ``model.kind`` x ``operation.rotary_speed``
in its own folder under the reproduction's case folder, so an interrupted
reproduction resumes where it stopped and the cases run on local processes or
a Dask cluster like any sweep (:func:`drillvib.sweep.run`).  Two configurations
that are the same sweep (same case keys) run once.

A case keeps its time series (``keep="series"``, a netCDF file) only if a
figure draws it; every other case keeps its metrics only (``keep="metrics"``:
its line of the sweep's index), which is all the findings read
(:func:`drillvib.paper.measures.run_metrics_of`, the same numbers to the bit).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Collection, Sequence
from pathlib import Path
from typing import Any

import xarray as xr

from drillvib.config.schema import Config
from drillvib.paper.measures import run_metrics_of
from drillvib.sweep import MODEL, SPEED, Case, LocalPool, SweepError, SweepResult, define, run

__all__ = ["SPEED", "MODEL", "CaseRunner"]


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9.=+-]+", "_", name).strip("_") or "case"


class CaseRunner:
    """Runs configurations as sweeps under ``folder`` and hands back their results.

    Parameters
    ----------
    folder : where the sweep folders go (one per configuration, named after it).
    workers : local worker processes, one :class:`~drillvib.sweep.LocalPool`
        shared by every sweep (started once); ``0`` or ``1`` runs in this process.
    scheduler : a Dask scheduler, as for :func:`drillvib.sweep.run`.
    progress : called with a short message as each sweep starts.

    A context manager: the shared worker processes end with the ``with`` block
    (or :meth:`close`).
    """

    def __init__(
        self,
        folder: str | Path,
        *,
        workers: int = 0,
        scheduler: Any = None,
        progress: Callable[[str], None] | None = None,
    ):
        self.folder = Path(folder)
        self.workers = workers
        self.scheduler = scheduler
        self.say = progress or (lambda msg: None)
        self._pool = LocalPool(workers) if scheduler is None and workers > 1 else None
        # sweep id -> (the result, the (model, speed) cases that kept their dataset)
        self._done: dict[str, tuple[SweepResult, frozenset[tuple[str, float]]]] = {}

    def sweep(
        self,
        name: str,
        base: Config,
        models: Sequence[str],
        speeds: Sequence[float],
        *,
        datasets: Collection[tuple[str, float]] = (),
    ) -> SweepResult:
        """Run ``base`` for ``models`` x ``speeds`` [rad/s]; the sweep's result.

        ``datasets``: the ``(model, speed)`` cases whose time series are kept
        (the figures' cases); the others keep their metrics only.
        """
        sw = define(base, {MODEL: list(models), SPEED: [float(s) for s in speeds]})
        want = frozenset((str(k), float(om)) for k, om in datasets)
        if sw.sweep_id in self._done:
            res, kept = self._done[sw.sweep_id]
            if want <= kept:
                return res
            want |= kept

        def keep(case: Case) -> str:
            return "series" if (case.coords[MODEL], case.coords[SPEED]) in want else "metrics"

        self.say(f"{name}: {len(speeds)} speeds x {len(models)} models")
        res = run(
            sw,
            self.folder / _slug(name),
            **self._executor(),
            progress=False,
            if_changed="new",
            keep=keep,
        )
        bad = [f for f in res.failures if f["outcome"] == "error"]
        if bad:
            raise SweepError(f"{name}: {len(bad)} case(s) raised; first: {bad[0]['message']}")
        self._done[sw.sweep_id] = (res, want)
        return res

    def close(self) -> None:
        """End the shared worker processes (a later sweep starts new ones)."""
        if self._pool is not None:
            self._pool.close()

    def __enter__(self) -> CaseRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _executor(self) -> dict[str, Any]:
        """``workers`` and ``scheduler`` as :func:`drillvib.sweep.run` takes them."""
        if self._pool is not None:
            return {"scheduler": self._pool}
        return {"workers": self._workers(), "scheduler": self.scheduler}

    def _workers(self) -> int | None:
        """``workers`` as :func:`drillvib.sweep.run` takes it: 1 or fewer is this process."""
        if self.scheduler is None:
            return 0 if self.workers <= 1 else self.workers
        if self.scheduler == "local-cluster":
            return self.workers if self.workers >= 1 else None
        return None  # a running cluster has its own workers

    @staticmethod
    def dataset(result: SweepResult, model: str, speed: float) -> xr.Dataset:
        """The time series of one case (one that kept its dataset: :meth:`sweep`'s ``datasets``)."""
        return result.dataset({MODEL: model, SPEED: speed})

    @staticmethod
    def metrics(result: SweepResult, model: str, speed: float) -> dict:
        """What the reproduction records of one case, from the sweep's summary (any case)."""
        one = result.summary.sel({MODEL: model, SPEED: speed})
        return run_metrics_of({str(v): one[v].item() for v in one.data_vars})
