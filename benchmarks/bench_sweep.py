"""Sweep throughput and parallel efficiency (issue 5's benchmark; a script, not a timed test).

The issue's case: 200 rotary speeds x 100 s, both models (400 cases), on this machine's
cores.  Three runs of the same sweep, each into a fresh folder:

* local processes, 1 worker      -> T1
* local processes, 2 workers     -> T2, efficiency T1 / (2 T2)
* Dask LocalCluster, 2 workers   -> Td, efficiency T1 / (2 Td)

Times are end to end as a user sees them (worker start-up, writing every case file, the
summary), so a small sweep understates the efficiency.  ``--cases-keep metrics`` runs the
same sweeps keeping the metrics only (no case files, docs/sweeps.md "What a case keeps").  The three summaries are also
compared to the bit (timings aside).  Prints one JSON line.

    python benchmarks/bench_sweep.py                     # the issue's size
    python benchmarks/bench_sweep.py --speeds 20         # a few minutes on 2 cores
    python benchmarks/bench_sweep.py --speeds 20 --cases-keep metrics
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import xarray as xr

from drillvib._version import __version__
from drillvib.config.toml import override, preset
from drillvib.sweep import define, run


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", type=int, default=200, help="number of rotary speeds (default 200)")
    ap.add_argument("--duration", type=float, default=100.0, help="simulated time per case [s] (default 100)")
    ap.add_argument("--omega-min", type=float, default=3.0, help="lowest speed [rad/s]")
    ap.add_argument("--omega-max", type=float, default=9.0, help="highest speed [rad/s]")
    ap.add_argument("--workers", type=int, default=2, help="workers of the parallel runs (default 2)")
    ap.add_argument("--skip-dask", action="store_true", help="leave out the Dask LocalCluster run")
    ap.add_argument("--keep", type=Path, default=None, help="keep the sweep folders under this folder")
    ap.add_argument(
        "--cases-keep",
        choices=("dataset", "metrics"),
        default="dataset",
        help="what each case keeps: its netCDF file and metrics (default), or its metrics only",
    )
    a = ap.parse_args(argv)

    speeds = [float(f"{w:.6g}") for w in np.linspace(a.omega_min, a.omega_max, a.speeds)]
    sw = define(
        override(preset("paper"), {"solver.duration": a.duration}),
        {"model.kind": "both", "operation.rotary_speed": speeds},
    )
    root = Path(tempfile.mkdtemp(prefix="bench_sweep_", dir=a.keep))
    runs = [("local_1", {"workers": 1}), (f"local_{a.workers}", {"workers": a.workers})]
    if not a.skip_dask:
        runs.append((f"dask_localcluster_{a.workers}", {"workers": a.workers, "scheduler": "local-cluster"}))
    out: dict = {
        "benchmark": "drillvib sweep",
        "drillvib_version": __version__,
        "cases": sw.size,
        "speeds": a.speeds,
        "models": 2,
        "duration_s": a.duration,
        "cases_keep": a.cases_keep,
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
    }
    summaries = {}
    try:
        for name, kw in runs:
            t = time.perf_counter()
            res = run(sw, root / name, progress=False, keep=a.cases_keep, **kw)
            wall = time.perf_counter() - t
            assert res.n_run == sw.size, f"{name}: {res.n_run} of {sw.size} cases ran"
            integ = float(np.nansum(res.summary["wall_time_s"].values))
            out[name] = {
                "executor": res.executor,
                "wall_s": round(wall, 3),
                "cases_per_min": round(60 * sw.size / wall, 2),
                "integration_cpu_s": round(integ, 3),  # sum of the per-case integrator times
                "failed": res.n_failed + res.n_errors,
            }
            summaries[name] = res.summary.drop_vars("wall_time_s")
            print(f"# {name}: {wall:.1f} s", file=sys.stderr, flush=True)
            if a.keep is None:  # 4 MB a case: do not hold three sweeps on disk
                shutil.rmtree(root / name, ignore_errors=True)
        t1 = out["local_1"]["wall_s"]
        for name, _ in runs[1:]:
            out[f"efficiency_{name}"] = round(t1 / (a.workers * out[name]["wall_s"]), 3)
        first = next(iter(summaries.values()))
        out["bit_identical"] = all(first.identical(s) for s in summaries.values())
        xr.testing.assert_identical(first, summaries[runs[-1][0]])
    finally:
        if a.keep is None:
            shutil.rmtree(root, ignore_errors=True)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
