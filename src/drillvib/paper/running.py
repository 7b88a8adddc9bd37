"""Running the paper's cases: one sweep of :mod:`drillvib.sweep` per configuration.

Every configuration (the preset, the contact variant, each sensitivity variant,
the parametric cases) is one sweep over ``model.kind`` x ``operation.rotary_speed``
in its own folder under the reproduction's case folder, so an interrupted
reproduction resumes where it stopped and the cases run on local processes or
a Dask cluster like any sweep (:func:`drillvib.sweep.run`).  Two configurations
that are the same sweep (same case keys) run once.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import xarray as xr

from drillvib.config.schema import Config
from drillvib.results.dataset import read_netcdf
from drillvib.sweep import MODEL, SPEED, SweepError, define, run

__all__ = ["SPEED", "MODEL", "CaseRunner"]


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9.=+-]+", "_", name).strip("_") or "case"


class CaseRunner:
    """Runs configurations as sweeps under ``folder`` and hands back their summaries and results.

    Parameters
    ----------
    folder : where the sweep folders go (one per configuration, named after it).
    workers : local worker processes; ``0`` runs in this process.
    scheduler : a Dask scheduler, as for :func:`drillvib.sweep.run`.
    progress : called with a short message as each sweep starts.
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
        self._done: dict[str, tuple[Path, xr.Dataset]] = {}  # sweep id -> (folder, summary)

    def sweep(self, name: str, base: Config, models: Sequence[str], speeds: Sequence[float]) -> tuple[Path, xr.Dataset]:
        """Run ``base`` for ``models`` x ``speeds`` [rad/s]; (sweep folder, summary Dataset)."""
        sw = define(base, {MODEL: list(models), SPEED: [float(s) for s in speeds]})
        if sw.sweep_id in self._done:
            return self._done[sw.sweep_id]
        self.say(f"{name}: {len(speeds)} speeds x {len(models)} models")
        res = run(
            sw,
            self.folder / _slug(name),
            workers=self._workers(),
            scheduler=self.scheduler,
            progress=False,
            if_changed="new",
        )
        bad = [f for f in res.failures if f["outcome"] == "error"]
        if bad:
            raise SweepError(f"{name}: {len(bad)} case(s) raised; first: {bad[0]['message']}")
        self._done[sw.sweep_id] = (res.folder, res.summary)
        return self._done[sw.sweep_id]

    def _workers(self) -> int | None:
        """``workers`` as :func:`drillvib.sweep.run` takes it: 1 or fewer is this process."""
        if self.scheduler is None:
            return 0 if self.workers <= 1 else self.workers
        if self.scheduler == "local-cluster":
            return self.workers if self.workers >= 1 else None
        return None  # a running cluster has its own workers

    @staticmethod
    def dataset(folder: Path, summary: xr.Dataset, coords: Mapping[str, Any]) -> xr.Dataset:
        """The result of one case of a sweep (read from its file, ``cases/<case>.nc``)."""
        key = str(summary["case"].sel(coords).item())
        return read_netcdf(folder / "cases" / f"{key}.nc")
