"""The mechanism beside every verdict: diagnostics of the reproduction's runs, and their text.

For every reading (:data:`drillvib.paper.cases.CONFIGS`), model and figure
speed (and the parametric case) the reproduction keeps the run's time series
and records :func:`drillvib.analysis.mechanisms.mechanisms` over its second
half (:data:`DISCARD`, the settled part of a 100 s run): mean bit and table
speed against the set-point, stick share, whirl shares, the whirl speed against
pure rolling -R theta'/D_c, the forcing at the span's resonances.  For the
contact-window findings the sweep's own metrics give the mean bit speed and
the backward-whirl share at each window's edges.  :func:`mechanism_text` turns
them into the one line shown beside a verdict.  :data:`SHORT`, :func:`percent`
and :func:`number` are the text formats of every reproduction table
(:mod:`drillvib.paper.report` too).
"""

from __future__ import annotations

import math

import xarray as xr

from drillvib.analysis.mechanisms import mechanisms
from drillvib.paper.cases import DURATION, MODELS

__all__ = ["DISCARD", "SHORT", "percent", "number", "run_mechanisms", "mechanism_text", "window_mechanism_text"]

#: start of the window the diagnostics are taken over [s]: the second half of the run.
DISCARD = DURATION / 2

#: the models' short names in the reproduction's text.
SHORT = {"axial-lateral": "a-l", "coupled": "c"}


def run_mechanisms(ds: xr.Dataset, linear: dict, *, radius: float, eccentricity: float) -> dict:
    """:func:`~drillvib.analysis.mechanisms.mechanisms` of one run over t >= :data:`DISCARD`.

    ``linear``: the model's :func:`~drillvib.analysis.modal.modes_summary`
    (critical whirl speed and lateral natural frequency).
    """
    return mechanisms(
        ds,
        radius=radius,
        critical_speed=linear["critical_whirl_speed_rad_s"],
        lateral_frequency=linear["lateral_natural_frequency_rad_s"],
        eccentricity=eccentricity,
        discard=min(DISCARD, float(ds["time"].values[-1]) / 2),
    )


def percent(x: float | None, spec: str = ".0f") -> str:
    """A share [1] as a percentage in the format ``spec`` ("12 %"); "-" where there is none (None, NaN, inf)."""
    return "-" if x is None or not math.isfinite(x) else f"{100 * x:{spec}} %"


def number(x: float | None, nd: int = 3) -> str:
    """A number to ``nd`` significant figures; "-" where there is none (None or NaN)."""
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{nd}g}"


def _one(m: dict, model: str) -> str:
    parts = [
        f"bit {number(m['bit_speed_mean_rad_s'])}"
        + (f", table {number(m['table_speed_mean_rad_s'])}" if model == "coupled" else "")
        + f" vs {number(m['set_point_rad_s'])} rad/s"
    ]
    if model == "coupled":
        parts.append(f"stuck {percent(m['stick_time_fraction'])}")
    parts.append(f"whirl fwd {percent(m['forward_whirl_fraction'])} / bwd {percent(m['backward_whirl_fraction'])}")
    if m["contact_time_fraction"] and m["contact_time_fraction"] > 0:
        parts.append(
            f"in contact {percent(m['contact_time_fraction'])}, whirl/rolling {number(m['rolling_ratio_median'], 2)} "
            f"(-R theta'/D_c = {number(m['pure_rolling_whirl_speed_rad_s'])} rad/s), rolling {percent(m['rolling_time_fraction'])}"
        )
    else:
        parts.append("no contact")
    u = m.get("unbalance_at_critical_ratio")
    if u is not None and math.isfinite(u):
        parts.append(f"unbalance forcing at omega_c {percent(u)} of e0 Omega^2")
    else:
        parts.append(f"W at 2 omega {number(m['wob_at_twice_lateral_n'] / 1e3)} kN")
    return f"{SHORT[model]}: " + ", ".join(parts)


def mechanism_text(R: dict, config: str, case: str) -> str | None:
    """The diagnostics of both models at ``case`` (``"4.8"``, ``"5.725"``, ``"8"``, ``"parametric"``) under
    ``config``, in one line; ``None`` where the run recorded none."""
    mech = R.get("mechanisms", {}).get(config, {})
    rows = [_one(mech[f"{k}@{case}"], k) for k in MODELS if f"{k}@{case}" in mech]
    return "; ".join(rows) if rows else None


def window_mechanism_text(R: dict, config: str) -> str | None:
    """Mean bit speed and backward-whirl share at each model's contact-window edges (the sweep's metrics)."""
    sw = R.get("sweep", {}).get(config)
    if not sw:
        return None
    out = []
    for k in MODELS:
        line = sw[k]
        w = line["window"]
        if not w["intervals"] or "bit_speed_mean_rad_s" not in line:
            out.append(f"{SHORT[k]}: no contact")
            continue
        sp = line["speeds_rad_s"]
        edge = []
        for name, om in (("lowest", w["low"]), ("highest", w["high"])):
            i = min(range(len(sp)), key=lambda j: abs(sp[j] - om))
            edge.append(
                f"{name} {om:g} rad/s: bit {number(line['bit_speed_mean_rad_s'][i])} rad/s, "
                f"bwd {percent(line['backward_whirl_fraction'][i])}"
            )
        out.append(f"{SHORT[k]}: " + "; ".join(edge))
    return " | ".join(out)
