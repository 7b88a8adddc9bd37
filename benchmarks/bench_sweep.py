"""Sweep throughput: where a case's time goes, cases per second, bytes per case, parallel efficiency.

The issue's case is the paper preset, 1000 rotary speeds x 100 s, both models (2000 cases),
target <= 60 s wall on a 2-core machine with the integration >= 80 % of the worker time.
Runs of the same sweep, each into a fresh folder:

* local processes, 1 worker      -> T1
* local processes, N workers     -> TN, efficiency T1 / (N TN)
* Dask LocalCluster, N workers   -> Td, efficiency T1 / (N Td)   (--skip-dask leaves it out)
* a running Dask cluster         -> Tc, efficiency T1 / (N Tc)   (--scheduler tcp://HOST:PORT)

Times are end to end as a user sees them (worker start-up, the store writes, the summary).
For each run the breakdown of the workers' time, summed over the cases (each case's
``timing`` in its journal line): ``integrate_s`` (the integrator alone), ``build_s`` (the
rest of the simulation: assembly, initial state, labelling the Dataset), ``metrics_s``,
``other_s`` (the rest of the case in its worker: config parsing, key check, decimation),
and outside the cases ``startup_idle_ipc_s`` = N x wall - worker time (process start,
imports, the round trips, idle workers at the end); ``integration_share`` =
``integrate_s`` / worker time; ``driver_write_s``: the store writes of the driver.  The
summaries of all runs are compared to the bit (timings aside).  Prints one JSON line.

    python benchmarks/bench_sweep.py                         # the issue's size (2000 cases)
    python benchmarks/bench_sweep.py --speeds 100            # 200 cases: a minute on 2 cores
    python benchmarks/bench_sweep.py --speeds 20 --keep series --decimate 10
    dask scheduler --port 8786 & DASK_CONFIG=folder/ dask worker tcp://127.0.0.1:8786 --nthreads 1 --nworkers 2 &
    python benchmarks/bench_sweep.py --speeds 100 --skip-dask --scheduler tcp://127.0.0.1:8786

(``folder/`` holding the ``drillvib.yaml`` of docs/sweeps.md, "The workers' memory setting", as the
LocalCluster run has it; without it the cluster's cases run slower, which the figures show.)
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import xarray as xr

from drillvib._version import __version__
from drillvib.config.toml import override, preset
from drillvib.sweep import define, run


def _bytes(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())


def _import_s() -> float:
    """Wall time of a fresh interpreter importing what a worker imports [s] (median of 3)."""
    out = []
    for _ in range(3):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import drillvib.sweep.case"], check=True)
        out.append(time.perf_counter() - t)
    return float(np.median(out))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", type=int, default=1000, help="number of rotary speeds (default 1000)")
    ap.add_argument("--duration", type=float, default=100.0, help="simulated time per case [s] (default 100)")
    ap.add_argument("--omega-min", type=float, default=3.0, help="lowest speed [rad/s]")
    ap.add_argument("--omega-max", type=float, default=8.995, help="highest speed [rad/s]")
    ap.add_argument("--workers", type=int, default=2, help="workers of the parallel runs (default 2)")
    ap.add_argument("--skip-dask", action="store_true", help="leave out the Dask LocalCluster run")
    ap.add_argument(
        "--scheduler",
        default=None,
        help="also run on this Dask cluster (tcp://HOST:PORT; --workers: how many workers it has)",
    )
    ap.add_argument("--skip-serial", action="store_true", help="leave out the 1-worker run (no efficiency)")
    ap.add_argument("--keep-folders", type=Path, default=None, help="keep the sweep folders under this folder")
    ap.add_argument("--keep", choices=("metrics", "series"), default="metrics", help="what each case keeps")
    ap.add_argument("--decimate", type=int, default=1, help="with --keep series: every N-th sample")
    a = ap.parse_args(argv)

    speeds = [float(f"{w:.6g}") for w in np.linspace(a.omega_min, a.omega_max, a.speeds)]
    sw = define(
        override(preset("paper"), {"solver.duration": a.duration}),
        {"model.kind": "both", "operation.rotary_speed": speeds},
    )
    root = Path(tempfile.mkdtemp(prefix="bench_sweep_", dir=a.keep_folders))
    runs = [] if a.skip_serial else [("local_1", {"workers": 1})]
    runs.append((f"local_{a.workers}", {"workers": a.workers}))
    if not a.skip_dask:
        runs.append((f"dask_localcluster_{a.workers}", {"workers": a.workers, "scheduler": "local-cluster"}))
    if a.scheduler:
        runs.append((f"dask_tcp_{a.workers}", {"scheduler": a.scheduler}))
    out: dict = {
        "benchmark": "drillvib sweep",
        "drillvib_version": __version__,
        "cases": sw.size,
        "speeds": a.speeds,
        "models": 2,
        "duration_s": a.duration,
        "keep": a.keep,
        "decimate": a.decimate,
        "cpu_count": os.cpu_count(),
        "load_average_1min_at_start": round(os.getloadavg()[0], 2),
        "python": platform.python_version(),
        "worker_import_s": round(_import_s(), 3),
    }
    summaries = {}
    try:
        for name, kw in runs:
            t = time.perf_counter()
            res = run(sw, root / name, progress=False, keep=a.keep, decimate=a.decimate, **kw)
            wall = time.perf_counter() - t
            assert res.n_run == sw.size, f"{name}: {res.n_run} of {sw.size} cases ran"
            n = int(kw.get("workers", a.workers))
            tm = res.timing
            worker = tm["worker_s"]
            out[name] = {
                "executor": res.executor,
                "wall_s": round(wall, 3),
                "cases_per_s": round(sw.size / wall, 2),
                "integration_share": round(tm["integrate_s"] / worker, 3),
                "worker_s": round(worker, 3),
                "integrate_s": round(tm["integrate_s"], 3),
                "build_s": round(tm["simulate_s"] - tm["integrate_s"], 3),
                "metrics_s": round(tm["metrics_s"], 3),
                "other_s": round(worker - tm["simulate_s"] - tm["metrics_s"], 3),
                "startup_idle_ipc_s": round(n * wall - worker, 3),
                "driver_write_s": round(tm["write_s"], 3),
                "bytes_per_case": round(_bytes(root / name) / sw.size),
                "failed": res.n_failed + res.n_errors,
            }
            summaries[name] = res.summary.drop_vars("wall_time_s")
            print(f"# {name}: {wall:.1f} s", file=sys.stderr, flush=True)
            if a.keep_folders is None:
                shutil.rmtree(root / name, ignore_errors=True)
        if not a.skip_serial:
            t1 = out["local_1"]["wall_s"]
            for name, _ in runs[1:]:
                out[f"efficiency_{name}"] = round(t1 / (a.workers * out[name]["wall_s"]), 3)
        first = next(iter(summaries.values()))
        out["bit_identical"] = all(first.identical(s) for s in summaries.values())
        xr.testing.assert_identical(first, summaries[runs[-1][0]])
    finally:
        if a.keep_folders is None:
            shutil.rmtree(root, ignore_errors=True)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
