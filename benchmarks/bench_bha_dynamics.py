"""Benchmark of the whole BHA in time: cost against basis size and contact stations (one JSON line).

The template BHA is the ``land-12in`` preset (three stabilizers, 311 ft of BHA in a
12-1/4 in hole), fully coupled, in a vertical hole, 100 s at 200 Hz, rtol 1e-6,
atol 1e-9, every contact station on (the default: 4h+1 per free span, h the
largest number of half-waves of a basis shape in it).

* **Basis size.**  ``--modes`` lateral modes per direction (default 1, 2, 3, 4, 6, 8):
  the compiled path's wall time (median of ``--repeats``), its right-hand-side
  evaluations and steps, the stations, and the cost per evaluation.
* **Stations.**  At 6 modes, ``contact.stations`` per free span (default the
  automatic count, then 1, 5, 10, 20).
* **Against solve_ivp.**  At 6 modes, scipy's ``solve_ivp(RK45)`` on the same
  compiled right-hand side (``drillvib.integrate.reference``, with its step bound
  at the shortest Hertz contact), side by side: the ratio scipy / compiled.

Target (the issue): 100 s of the template with 6 modes, every station, coupled,
in <= 1 s on one core of the 2-core development machine.

    python benchmarks/bench_bha_dynamics.py [--duration 100] [--repeats 3] [--modes 1,2,3,4,6,8]
        [--stations 0,1,5,10,20] [--skip-scipy] [--inclination "0 deg"]

The machine is shared and noisy: medians of --repeats runs, ratios measured side by side.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

from drillvib.config.toml import override, preset
from drillvib.integrate import compiled as ivp_compiled
from drillvib.integrate import reference as ivp_scipy
from drillvib.model.assembly import assemble
from drillvib.model.initial import initial_state

RTOL, ATOL, FS = 1e-6, 1e-9, 200.0


def _median(fn, repeats: int):
    walls, last = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        last = fn()
        walls.append(time.perf_counter() - t)
    return statistics.median(walls), last


def _case(n_modes: int, stations: int, inclination: str, duration: float):
    cfg = override(preset("land-12in"), {"model.kind": "coupled", "model.lateral_modes": n_modes,
                                         "contact.stations": stations, "hole.inclination": inclination})  # fmt: skip
    t = time.perf_counter()
    m = assemble(cfg)
    y0 = initial_state(m)
    setup = time.perf_counter() - t
    ivp_compiled.integrate(m, y0, 0.2, FS, rtol=RTOL, atol=ATOL)  # compile / load the cache outside the timing
    return m, y0, setup


def _row(m, y0, setup, duration, repeats) -> dict:
    wall, res = _median(lambda: ivp_compiled.integrate(m, y0, duration, FS, rtol=RTOL, atol=ATOL), repeats)
    return {
        "lateral_modes": m.layout.n_lateral,
        "stations": int(m.data.Zc.shape[0]),
        "wall_s": wall,
        "setup_s": setup,
        "nfev": int(res.nfev),
        "steps": int(res.n_accepted),
        "us_per_rhs": 1e6 * wall / max(int(res.nfev), 1),
        "impacts": int(len(res.impacts)) if hasattr(res, "impacts") else None,
        "status": int(res.status),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=100.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--modes", default="1,2,3,4,6,8")
    ap.add_argument("--stations", default="0,1,5,10,20")
    ap.add_argument("--inclination", default="0 deg")
    ap.add_argument("--skip-scipy", action="store_true")
    a = ap.parse_args()
    out: dict = {"case": "land-12in, coupled", "inclination": a.inclination, "duration_s": a.duration,
                 "rtol": RTOL, "atol": ATOL, "sample_rate_hz": FS, "repeats": a.repeats}  # fmt: skip
    out["by_modes"] = []
    for n in (int(x) for x in a.modes.split(",")):
        m, y0, setup = _case(n, 0, a.inclination, a.duration)
        out["by_modes"].append(_row(m, y0, setup, a.duration, a.repeats))
    out["by_stations"] = []
    for st in (int(x) for x in a.stations.split(",")):
        m, y0, setup = _case(6, st, a.inclination, a.duration)
        out["by_stations"].append({"stations_per_span": st, **_row(m, y0, setup, a.duration, a.repeats)})
    six = next((r for r in out["by_modes"] if r["lateral_modes"] == 6), None)
    if six is not None:
        out["target"] = {"wall_s": six["wall_s"], "limit_s": 1.0, "met": six["wall_s"] <= 1.0}
    if not a.skip_scipy:
        m, y0, _ = _case(6, 0, a.inclination, a.duration)
        wc, rc = _median(lambda: ivp_compiled.integrate(m, y0, a.duration, FS, rtol=RTOL, atol=ATOL), a.repeats)
        ws, rs = _median(lambda: ivp_scipy.integrate(m, y0, a.duration, FS, rtol=RTOL, atol=ATOL), 1)
        out["against_solve_ivp"] = {"compiled_s": wc, "scipy_s": ws, "ratio_scipy_over_compiled": ws / wc,
                                    "nfev_compiled": int(rc.nfev), "nfev_scipy": int(rs.nfev)}  # fmt: skip
    print(json.dumps(out))


if __name__ == "__main__":
    main()
