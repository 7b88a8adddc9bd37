"""Benchmark of the integration paths (issue 3): one JSON line with figures and ratios.

Paths, on the same model, equations and tolerance (rtol 1e-6, atol 1e-9):

  (a) compiled   drillvib.integrate.dopri5 RK45 loop (the default path)
  (b) scipy      solve_ivp(RK45) on the compiled right-hand side (the reference path)
  (c) python     solve_ivp(RK45) on the plain NumPy twin of the right-hand side,
                 the Python analogue of the paper's MATLAB ode45

(b) and (c) bound the step by the shortest Hertz contact (0.74 ms for the preset), which
scipy needs so as not to step over a contact; (a) checks its interpolant instead
(docs/solver.md, "Step bound and step budget").

Cases: the paper preset at Omega = 5.725 rad/s, fully coupled and axial-lateral, 100 s.
Also: cold start (fresh Numba cache: import, compile, 1 s run) and warm overhead.

    python benchmarks/bench_integrators.py [--duration 100] [--repeats 3] [--python-repeats 1]
        [--skip-python] [--skip-scipy] [--skip-cold]

The machine is shared and noisy: medians of --repeats runs are reported, and the ratios
are measured side by side in the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

from drillvib.config.toml import override, preset
from drillvib.integrate import compiled as ivp_compiled
from drillvib.integrate import reference as ivp_scipy
from drillvib.model.assembly import assemble
from drillvib.model.initial import initial_state


def _time(fn, repeats):
    walls, last = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        last = fn()
        walls.append(time.perf_counter() - t)
    return statistics.median(walls), walls, last


def _cold_start(seconds: float = 1.0) -> dict:
    """Wall time of a fresh process with an empty Numba cache, then with a warm cache."""
    code = (
        "import time; t = time.perf_counter();"
        "from drillvib.config import preset, override; from drillvib.simulate import simulate;"
        f"simulate(override(preset('paper'), {{'solver.duration': {seconds}}}));"
        "print(time.perf_counter() - t)"
    )
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("cold_start_s", "warm_cache_start_s"):
            t = time.perf_counter()
            r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
            out[label] = time.perf_counter() - t
            out[label + "_in_process"] = float(r.stdout.strip().splitlines()[-1])
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=100.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-python", action="store_true", help="skip path (c), the slow one")
    ap.add_argument("--python-repeats", type=int, default=1, help="repeats of path (c) (minutes each)")
    ap.add_argument("--skip-cold", action="store_true")
    ap.add_argument("--skip-scipy", action="store_true", help="skip path (b) (about a minute a run)")
    a = ap.parse_args(argv)
    rtol, atol, fs = 1e-6, 1e-9, 200.0
    result = {"duration_s": a.duration, "rtol": rtol, "repeats": a.repeats, "cpu_count": os.cpu_count()}
    for kind in ("coupled", "axial-lateral"):
        cfg = override(preset("paper"), {"model.kind": kind, "operation.rotary_speed": 5.725})
        m = assemble(cfg)
        y0 = initial_state(m)
        ivp_compiled.integrate(m, y0, 0.1, fs)  # compile / load from cache outside the timing
        paths = {"compiled": lambda m=m, y0=y0: ivp_compiled.integrate(m, y0, a.duration, fs, rtol=rtol, atol=atol)}
        if not a.skip_scipy:
            paths["scipy"] = lambda m=m, y0=y0: ivp_scipy.integrate(m, y0, a.duration, fs, rtol=rtol, atol=atol)
        if not a.skip_python:
            paths["python"] = lambda m=m, y0=y0: ivp_scipy.integrate(
                m, y0, a.duration, fs, rtol=rtol, atol=atol, compiled=False
            )
        row = {}
        for name, fn in paths.items():
            med, walls, integ = _time(fn, a.repeats if name != "python" else a.python_repeats)
            row[name] = {
                "median_wall_s": med,
                "walls_s": walls,
                "nfev": integ.nfev,
                "steps": integ.n_accepted,  # NaN where the path does not count them
                "rejected_steps": integ.n_rejected_steps,
                "impacts": int(len(integ.impacts)),
                "status": integ.status,
                "result": integ.result.label,
                "wall_per_100s_sim": med * 100.0 / a.duration,
                "ns_per_rhs_eval": 1e9 * med / max(integ.nfev, 1),
            }
            print(
                f"{kind:14s} {name:9s} median {med:8.3f} s  nfev {integ.nfev:9.0f}  impacts {len(integ.impacts):5d}",
                file=sys.stderr,
            )
        if "scipy" in row:
            row["ratio_scipy_over_compiled"] = row["scipy"]["median_wall_s"] / row["compiled"]["median_wall_s"]
        if "python" in row:
            row["ratio_python_over_compiled"] = row["python"]["median_wall_s"] / row["compiled"]["median_wall_s"]
        result[kind] = row
    # warm overhead: everything but the integration (assembly, initial state, dataset) for a tiny run
    from drillvib.simulate import simulate

    cfg = override(preset("paper"), {"solver.duration": 0.01})
    simulate(cfg)
    result["warm_overhead_s"], _, _ = _time(lambda: simulate(cfg), 5)
    if not a.skip_cold:
        result.update(_cold_start())
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
