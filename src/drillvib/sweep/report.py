"""The end-of-run table of a sweep (rich): counts, timing, contact windows, the first failures."""

from __future__ import annotations

import math

from drillvib._version import __version__
from drillvib.sweep.axes import MODEL, SPEED
from drillvib.sweep.runner import SweepResult
from drillvib.sweep.store import SUMMARY
from drillvib.sweep.windows import contact_windows, format_windows


def summary_table(result: SweepResult, units: str = "si"):
    """A rich Table of a run: counts, timing, the contact windows (rad/s, or rpm with ``units="field"``)
    and the first failures."""
    from rich.table import Table

    tab = Table(title=f"drillvib {__version__} sweep: {result.folder}", show_header=False)
    tab.add_row("cases", f"{result.n_cases} ({result.n_run} run now, {result.n_skipped} done before)")
    tab.add_row("solver failures", str(result.n_failed))
    tab.add_row("errors", str(result.n_errors))
    if result.n_damaged:
        tab.add_row("damaged", f"{result.n_damaged} (stored content did not match its checksum: run again)")
    tab.add_row("executor", result.executor)
    rate = f", {result.cases_per_minute:.4g} cases/min" if result.n_run else ""
    tab.add_row("wall time", f"{result.wall_time_s:.3g} s{rate}")
    s = result.summary
    if SPEED in s.dims and "impacts" in s and all(d in (SPEED, MODEL) for d in s.dims):
        windows = contact_windows(s)
        if units == "field":
            per_rpm = 60.0 / (2.0 * math.pi)
            windows = {g: [(round(a * per_rpm, 1), round(b * per_rpm, 1)) for a, b in ws] for g, ws in windows.items()}
        tab.add_row("contact windows", format_windows(windows, "rpm" if units == "field" else "rad/s"))
    for f in result.failures[:5]:
        where = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in f["coords"].items())
        tab.add_row(f"{f['outcome']}", f"{where}: {f['message']}")
    if len(result.failures) > 5:
        tab.add_row("", f"... and {len(result.failures) - 5} more (index.jsonl)")
    tab.add_row("summary", str(result.folder / SUMMARY))
    return tab
