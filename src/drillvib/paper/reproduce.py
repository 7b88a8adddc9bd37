"""Reproduce the paper: every case of its Figs 4-15, its numbers and findings, beside ours.

:func:`reproduce` runs the cases of the paper (Ahmadian, Nazari & Jalali, §4) for
both models, a speed sweep that locates each model's contact window, the linear
anchors and (full run only) a sensitivity study over the modelling choices the
paper leaves open; it writes one PNG per figure pair of the paper and
``comparison.md`` / ``comparison.json``: for each reported number or finding
(model-notes §5, issue 6) the paper's value, ours, agree or disagree, and why.

Every run is evaluated twice: with the ``paper`` preset as it is, and with the
*contact variant* ``bit.weight = "static"``, ``model.cubic_stiffening = false``
(docs/reproduction.md says why this pair of choices matters).  Agreement is
judged on the preset; the variant's verdict is reported beside it.

Impacts are the located entries into contact (results.py, docs/metrics.md §2);
:func:`impact_counts` adds the other counts a reader might have meant.  No
definition is tuned to hit a printed number.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import xarray as xr

from drillvib.config.toml import override, preset
from drillvib.analysis.modal import modes_summary
from drillvib.analysis.metrics import response_metrics
from drillvib.config.schema import Config
from drillvib.simulate import simulate

__all__ = [
    "PAPER",
    "CONTACT_VARIANT",
    "SENSITIVITY",
    "impact_counts",
    "contact_window",
    "run_metrics",
    "reproduce",
]

MODELS = ("axial-lateral", "coupled")
#: the paper's printed numbers (its §4 text and captions).
PAPER = {
    "critical_speed_rad_s": 5.725,
    "parametric_speed_n3_rad_s": 3.817,
    "axial_lateral_highest_contact_speed_rad_s": 6.8,
    "peak_force_kn": {"axial-lateral": 1412.0, "coupled": 544.0},
    "impacts_100s": {"axial-lateral": 20169, "coupled": 13903},
}
#: the two choices that decide whether the span reaches the wall at the critical speed.
CONTACT_VARIANT = {"bit.weight": "static", "model.cubic_stiffening": False}
CONFIGS = {"preset": {}, "variant": CONTACT_VARIANT}
#: simulated time of every case [s] (the paper's 100 s).
DURATION = 100.0
#: sensitivity study: name -> (changes, why this value).  Ranges in docs/reproduction.md.
SENSITIVITY: dict[str, tuple[dict, str]] = {
    "preset": ({}, "the paper preset as it is"),
    "static WOB in T_bit": ({"bit.weight": "static"}, "W = -P0 in eq. 20 instead of -P(t)"),
    "no cubic stiffening": ({"model.cubic_stiffening": False}, "drop the 1/8 EA (v_s^2+w_s^2)^2 term, as Appendix A"),
    "static WOB + no cubic": (CONTACT_VARIANT, "both of the above (the contact variant)"),
    "regularised stick": ({"bit.stick_model": "regularised"}, "tanh(w / 0.05 rad/s) instead of Karnopp's band"),
    "3 axial modes": ({"model.axial_modes": 3}, "paper: 1; more modes of the 1000 m string"),
    "J_T = 200 kg m^2": ({"drive.table_inertia": 200.0}, "light top drive"),
    "J_T = 2000 kg m^2": ({"drive.table_inertia": 2000.0}, "heavy rotary table"),
    "c_dp = 100 N m s/rad": ({"torsion.pipe_damping": 100.0}, "critical bit slope 124 < 136: self-excited torsion"),
    "c_dp = 400 N m s/rad": ({"torsion.pipe_damping": 400.0}, "twice the preset"),
    "C_D = 0.7": ({"mud.drag_coefficient": 0.7}, "supercritical cylinder drag"),
    "C_D = 2.0": ({"mud.drag_coefficient": 2.0}, "confined annulus, drag raised by the wall"),
    "f0 = 0": ({"bit.f0": 0.0}, "only the velocity-weakening part of eq. 20"),
    "f0 = 0.0508 m": ({"bit.f0": 0.0508}, "twice the preset: very aggressive bit"),
}


# ---------------------------------------------------------------- pure evaluations


def impact_counts(ds: xr.Dataset, *, discard: float = 0.0) -> dict[str, float]:
    """The impact counts a reader of the paper might have meant, over ``t >= discard`` [s].

    * ``located_entries`` (ours): entries into contact located as events;
    * ``sampled_contact_samples``: output samples (at ``solver.sample_rate``) with
      a nonzero contact force: time in contact times the sample rate;
    * ``sampled_entries``: rising edges of "force > 0" in the sampled series
      (contacts shorter than a sample interval are missed);
    * ``contact_force_local_maxima``: samples with force > 0 that are local maxima
      of the sampled force (several per impact if the force ripples).

    Solver steps spent in contact are not recorded by the integrator, so that
    count is not available.
    """
    m = response_metrics(ds, discard=discard)
    t = ds["time"].values
    f = ds["contact_force"].values[t >= discard]
    on = f > 0.0
    rising = int(np.count_nonzero(on[1:] & ~on[:-1])) + int(on[0]) if f.size else 0
    inner = f[1:-1]
    maxima = int(np.count_nonzero((inner > 0) & (inner >= f[:-2]) & (inner > f[2:]))) if f.size > 2 else 0
    return {
        "located_entries": float(m["impact_count"]),
        "sampled_contact_samples": float(np.count_nonzero(on)),
        "sampled_entries": float(rising),
        "contact_force_local_maxima": float(maxima),
        "solver_steps_in_contact": float("nan"),
    }


def run_metrics(ds: xr.Dataset) -> dict:
    """Headline numbers of one run (JSON-ready floats)."""
    m = response_metrics(ds)
    r, t = ds["radial_deflection"].values, ds["time"].values
    tail = t >= t[-1] - 0.2 * (t[-1] - t[0])
    return {
        "impacts": m["impact_count"],
        "peak_force_n": m["impact_peak_force_max_n"],
        "max_radial_deflection_m": m["max_radial_deflection_m"],
        "tail_max_radial_deflection_m": float(np.max(r[tail])),
        "clearance_ratio": m["max_deflection_clearance_ratio"],
        "whirl_direction_switches": m["whirl_direction_switches"],
        "backward_whirl_fraction": m["backward_whirl_fraction"],
        "stick_time_fraction": m["stick_time_fraction"],
        "bit_speed_min_rad_s": m["bit_speed_min_rad_s"],
        "bit_speed_max_rad_s": m["bit_speed_max_rad_s"],
        "counts": impact_counts(ds),
        "status": int(ds.attrs.get("status", 0)),
    }


def contact_window(speeds: Sequence[float], impacts: Sequence[float]) -> dict:
    """Contact window of a sweep: the speeds with impacts > 0.

    Returns ``low`` and ``high`` (smallest and largest such speed [rad/s], NaN
    if none), ``intervals`` (contiguous runs of grid points with contact) and
    ``speeds`` (all of them).
    """
    s = np.asarray(speeds, dtype=float)
    hit = np.asarray(impacts, dtype=float) > 0
    if not hit.any():
        return {"low": float("nan"), "high": float("nan"), "intervals": [], "speeds": []}
    idx = np.flatnonzero(hit)
    runs, start = [], idx[0]
    for a, b in zip(idx[:-1], idx[1:]):
        if b != a + 1:
            runs.append([float(s[start]), float(s[a])])
            start = b
    runs.append([float(s[start]), float(s[idx[-1]])])
    return {"low": float(s[idx[0]]), "high": float(s[idx[-1]]), "intervals": runs, "speeds": [float(x) for x in s[hit]]}


# ---------------------------------------------------------------- running cases


def _cfg(base: Config, kind: str, omega: float, changes: Mapping, duration: float) -> Config:
    return override(
        base,
        {"model.kind": kind, "operation.rotary_speed": float(omega), "solver.duration": float(duration), **changes},
    )


def _job(args) -> dict:
    """One case for a worker process: (base, kind, omega, changes, duration) -> run_metrics."""
    base, kind, omega, changes, duration = args
    return run_metrics(simulate(_cfg(base, kind, omega, changes, duration)))


def _map(jobs: list, workers: int) -> list[dict]:
    if workers <= 1 or len(jobs) < 8:
        return [_job(j) for j in jobs]
    import multiprocessing as mp

    ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as ex:
        return list(ex.map(_job, jobs, chunksize=4))


def _sweep(base: Config, speeds: np.ndarray, changes: Mapping, duration: float, workers: int) -> dict:
    jobs = [(base, k, float(om), dict(changes), duration) for k in MODELS for om in speeds]
    res = _map(jobs, workers)
    out = {}
    for i, k in enumerate(MODELS):
        rows = res[i * len(speeds) : (i + 1) * len(speeds)]
        imp = [r["impacts"] for r in rows]
        out[k] = {
            "speeds_rad_s": [float(x) for x in speeds],
            "impacts": imp,
            "peak_force_n": [r["peak_force_n"] for r in rows],
            "max_radial_deflection_m": [r["max_radial_deflection_m"] for r in rows],
            "window": contact_window(speeds, imp),
        }
    return out


# ---------------------------------------------------------------- findings


def _f(x: float, nd: int = 3) -> str:
    return "NaN" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{nd}g}"


def _verdict(ok: bool | None) -> str:
    return "n/a" if ok is None else ("agree" if ok else "disagree")


def _findings(R: dict) -> list[dict]:
    """The comparison rows: paper, ours (preset), ours (contact variant), agree, reason."""
    lin, runs, sw, par, lyap = R["linear"], R["runs"], R["sweep"], R["parametric"], R.get("lyapunov", {})
    rows: list[dict] = []

    def add(key, finding, paper, ours, ok, reason, ours_variant=None, ok_variant=None):
        rows.append(
            {
                "id": key,
                "finding": finding,
                "paper": paper,
                "ours": ours,
                "agree": _verdict(ok),
                "ours_variant": ours_variant,
                "agree_variant": _verdict(ok_variant),
                "reason": reason,
            }
        )

    # linear anchors
    cs = {k: lin[k]["critical_whirl_speed_rad_s"] for k in MODELS}
    add(
        "critical_speed",
        "critical whirl speed for n = 1 [rad/s]",
        PAPER["critical_speed_rad_s"],
        cs["coupled"],
        abs(cs["coupled"] - 5.725) < 5.725e-3,
        "the collar bore of the preset is calibrated to the paper's 5.725 rad/s (docs/parameters.md); an anchor, not a prediction",
    )
    wl = {k: lin[k]["lateral_natural_frequency_rad_s"] for k in MODELS}
    same = (
        abs(cs["coupled"] - cs["axial-lateral"]) <= 1e-9 * cs["coupled"]
        and abs(wl["coupled"] - wl["axial-lateral"]) <= 1e-9 * wl["coupled"]
    )
    add(
        "shared_critical_speed",
        "both models share the critical speed",
        "same",
        f"axial-lateral {cs['axial-lateral']:.6f}, coupled {cs['coupled']:.6f} rad/s",
        same,
        "linearised about steady rotation the torsional DOFs do not enter the lateral stiffness, mass or gyroscopic matrices",
    )
    ps = lin["coupled"]["parametric_resonance_speed_rad_s"].get("3", float("nan"))
    add(
        "parametric_speed",
        "principal parametric resonance for n = 3 (n Omega = 2 omega) [rad/s]",
        PAPER["parametric_speed_n3_rad_s"],
        ps,
        abs(ps - 3.817) < 3.817e-3,
        "follows from the calibrated lateral frequency: 2 * 5.725 / 3",
    )

    # parametric growth at 3.817, n = 3, e0 = 0
    r0 = R["initial_deflection_m"]

    def grows(cfgname, k):
        return par[cfgname][k]["max_radial_deflection_m"] > 5 * r0

    g = {c: {k: grows(c, k) for k in MODELS} for c in CONFIGS}
    desc = {
        c: ", ".join(
            f"{k}: max r {1e3 * par[c][k]['max_radial_deflection_m']:.3g} mm, end {1e3 * par[c][k]['tail_max_radial_deflection_m']:.3g} mm"
            for k in MODELS
        )
        for c in CONFIGS
    }
    add(
        "parametric_growth",
        "Omega = 3.817, n = 3, e0 = 0: the amplitude grows in both models (Figs 14-15)",
        "both grow",
        f"initial {1e3 * r0:.3g} mm; {desc['preset']}",
        all(g["preset"].values()),
        "growth = max r above 5x the initial perturbation. The axial-lateral span is inside the Floquet tongue and grows; "
        "in the preset's coupled model the dynamic-WOB stick-slip makes the bit angle, and so the phase of P(t) = P0 + Pf sin(n lambda), "
        "wander: the parametric pumping loses coherence and the perturbation decays"
        if not g["preset"]["coupled"]
        else "both spans are inside the Floquet tongue of n Omega = 2 omega",
        desc["variant"],
        all(g["variant"].values()),
    )
    pi = {c: {k: par[c][k]["impacts"] for k in MODELS} for c in CONFIGS}
    add(
        "parametric_fewer_impacts",
        "Omega = 3.817, n = 3: the coupled model has fewer impacts",
        "coupled fewer",
        f"axial-lateral {pi['preset']['axial-lateral']:.0f}, coupled {pi['preset']['coupled']:.0f}",
        pi["preset"]["coupled"] < pi["preset"]["axial-lateral"],
        (
            "in the preset the axial-lateral growth saturates below the clearance (cubic stiffening) and the coupled one decays, so there are no impacts; "
            if pi["preset"]["axial-lateral"] == 0
            else ""
        )
        + "in the variant both spans reach the wall; impacts counted as located entries",
        f"axial-lateral {pi['variant']['axial-lateral']:.0f}, coupled {pi['variant']['coupled']:.0f}",
        pi["variant"]["coupled"] < pi["variant"]["axial-lateral"],
    )

    def contact_case(om):
        return {c: {k: runs[c][f"{k}@{om:g}"]["impacts"] for k in MODELS} for c in CONFIGS}

    for om, fig, paper_txt in (
        (4.8, "Figs 4-5", "axial-lateral: none; coupled: contact"),
        (8.0, "Figs 10-11", "axial-lateral: none; coupled: contact"),
    ):
        n = contact_case(om)
        ok = {c: n[c]["axial-lateral"] == 0 and n[c]["coupled"] > 0 for c in CONFIGS}
        txt = {c: f"axial-lateral {n[c]['axial-lateral']:.0f}, coupled {n[c]['coupled']:.0f} impacts" for c in CONFIGS}
        pr = runs["preset"]
        why = (
            f"max r: axial-lateral {1e3 * pr[f'axial-lateral@{om:g}']['max_radial_deflection_m']:.3g} mm, "
            f"coupled {1e3 * pr[f'coupled@{om:g}']['max_radial_deflection_m']:.3g} mm (clearance 50 mm); "
            f"the preset's coupled bit speed swings over {pr[f'coupled@{om:g}']['bit_speed_min_rad_s']:.2g}-"
            f"{pr[f'coupled@{om:g}']['bit_speed_max_rad_s']:.3g} rad/s (forced stick-slip, stuck "
            f"{100 * pr[f'coupled@{om:g}']['stick_time_fraction']:.0f} % of the time), so its span is excited over a band of spin speeds"
        )
        if om == 4.8 and not ok["preset"]:
            why += "; at 4.8 rad/s (16 % below the critical speed) that is not enough to reach the wall in 100 s"
        add(
            f"contact_{om:g}",
            f"Omega = {om:g} rad/s: contact only in the coupled model ({fig})",
            paper_txt,
            txt["preset"],
            ok["preset"],
            why,
            txt["variant"],
            ok["variant"],
        )

    # contact windows
    w = {c: {k: sw[c][k]["window"] for k in MODELS} for c in CONFIGS}
    step = R["sweep_step"]
    hi = {c: w[c]["axial-lateral"]["high"] for c in CONFIGS}

    def wtxt(c, k):
        ww = w[c][k]
        return "no contact" if not ww["intervals"] else " u ".join(f"[{a:g}, {b:g}]" for a, b in ww["intervals"])

    add(
        "axial_lateral_window_top",
        "highest speed with contact, axial-lateral model [rad/s]",
        PAPER["axial_lateral_highest_contact_speed_rad_s"],
        hi["preset"],
        bool(np.isfinite(hi["preset"]) and abs(hi["preset"] - 6.8) <= step / 2 + 1e-9),
        f"sweep step {step:g} rad/s, 100 s per speed, contact = at least one located impact; preset window {wtxt('preset', 'axial-lateral')}. "
        "With the cubic stiffening the axial-lateral span saturates just below the clearance at the critical speed and its "
        "hardening resonance carries the contact to speeds above it; without it (variant) the window is centred on the critical speed",
        hi["variant"],
        bool(np.isfinite(hi["variant"]) and abs(hi["variant"] - 6.8) <= step / 2 + 1e-9),
    )

    def wider(c):
        a, b = w[c]["axial-lateral"], w[c]["coupled"]
        if not (a["intervals"] and b["intervals"]):
            return False
        return b["low"] < a["low"] and b["high"] > a["high"]

    add(
        "coupled_window_wider",
        "the coupled contact window starts lower and ends higher",
        "starts lower, ends higher",
        f"axial-lateral {wtxt('preset', 'axial-lateral')}; coupled {wtxt('preset', 'coupled')}",
        wider("preset"),
        "starts lower / ends higher compared on the lowest and highest sweep speeds with contact (ties are not 'lower'). "
        "In the preset the coupled model's contact is set by its stick-slip cycle, not by the resonance of the span; "
        "with the variant the coupled spin stays within a few % of Omega and the two windows nearly coincide",
        f"axial-lateral {wtxt('variant', 'axial-lateral')}; coupled {wtxt('variant', 'coupled')}",
        wider("variant"),
    )

    # contact forces and impacts at 5.725
    at = {c: {k: runs[c][f"{k}@5.725"] for k in MODELS} for c in CONFIGS}

    def ftxt(c):
        return f"axial-lateral {at[c]['axial-lateral']['peak_force_n'] / 1e3:.4g} kN, coupled {at[c]['coupled']['peak_force_n'] / 1e3:.4g} kN"

    def lower(c, key):
        a, b = at[c]["axial-lateral"][key], at[c]["coupled"][key]
        return bool(a > 0 and b < a)

    nocontact = at["preset"]["axial-lateral"]["impacts"] == 0 and at["preset"]["coupled"]["impacts"] == 0
    add(
        "peak_force",
        "peak contact force at 5.725 rad/s over 100 s (Figs 12-13)",
        "axial-lateral 1412 kN, coupled 544 kN",
        ftxt("preset"),
        False,
        (
            "neither preset span touches the wall at 5.725 rad/s (cubic stiffening saturates the axial-lateral span just below the clearance; "
            "the coupled span is detuned by the forced stick-slip). "
            if nocontact
            else ""
        )
        + "The values depend on the impact speed, set by parameters the paper leaves out (C_D, damping); not matched",
        ftxt("variant"),
        False,
    )
    add(
        "peak_force_order",
        "the coupled model has the smaller peak contact force at 5.725 rad/s",
        "coupled lower (544 < 1412 kN)",
        ftxt("preset"),
        lower("preset", "peak_force_n"),
        "no contact in the preset" if nocontact else "compared on the located peak forces",
        ftxt("variant"),
        lower("variant", "peak_force_n"),
    )

    def ntxt(c):
        out = []
        for k in MODELS:
            cn = at[c][k]["counts"]
            out.append(
                f"{k}: {cn['located_entries']:.0f} located (samples in contact {cn['sampled_contact_samples']:.0f}, "
                f"sampled entries {cn['sampled_entries']:.0f}, force maxima {cn['contact_force_local_maxima']:.0f})"
            )
        return "; ".join(out)

    closest = _closest_count(at["variant"])
    add(
        "impacts",
        "impacts in 100 s at 5.725 rad/s",
        "axial-lateral 20169, coupled 13903",
        ntxt("preset"),
        False,
        "the paper does not define an impact. 20169 in 100 s is 202 per second, about 220 per revolution at 5.725 rad/s, "
        f"against {at['variant']['axial-lateral']['impacts'] / (DURATION * 5.725 / (2 * math.pi)):.2g} located entries per revolution "
        "in our variant; a Hertz impact lasts a few ms, so even the output samples spent in contact (200 Hz) are fewer than our entries. "
        f"Of the alternative counts, the closest to the paper's (log distance, reported not tuned) is '{closest}'. "
        "Solver steps spent in contact are not recorded by our integrator; such a count would scale with the step size, not the physics",
        ntxt("variant"),
        False,
    )
    add(
        "impacts_order",
        "the coupled model has fewer impacts at 5.725 rad/s",
        "coupled fewer (13903 < 20169)",
        f"axial-lateral {at['preset']['axial-lateral']['impacts']:.0f}, coupled {at['preset']['coupled']['impacts']:.0f}",
        lower("preset", "impacts"),
        "no contact in the preset" if nocontact else "located entries",
        f"axial-lateral {at['variant']['axial-lateral']['impacts']:.0f}, coupled {at['variant']['coupled']['impacts']:.0f}",
        lower("variant", "impacts"),
    )

    # whirl at 5.725
    sws = {c: {k: at[c][k]["whirl_direction_switches"] for k in MODELS} for c in CONFIGS}
    both = {c: all(v >= 5 for v in sws[c].values()) for c in CONFIGS}
    add(
        "whirl_switching",
        "at 5.725 rad/s the whirl direction keeps switching between forward and backward (Figs 8-9)",
        "switches continually, both models",
        f"direction switches in 100 s: axial-lateral {sws['preset']['axial-lateral']:.0f}, coupled {sws['preset']['coupled']:.0f}",
        both["preset"],
        "'keeps switching' taken as >= 5 switches in 100 s (runs shorter than 0.05 s dropped, docs/metrics.md §4). "
        f"Backward-whirl share (preset): axial-lateral {100 * at['preset']['axial-lateral']['backward_whirl_fraction']:.1f} %, "
        f"coupled {100 * at['preset']['coupled']['backward_whirl_fraction']:.1f} %; (variant): "
        f"{100 * at['variant']['axial-lateral']['backward_whirl_fraction']:.1f} %, {100 * at['variant']['coupled']['backward_whirl_fraction']:.2g} %. "
        "Our spans whirl forward, synchronously with the unbalance; the coupled preset's switches come from the stick-slip "
        "(the spin itself nearly stops), not from backward rolling on the wall: our short Hertz impacts with mu = 0.1 do not start backward whirl",
        f"axial-lateral {sws['variant']['axial-lateral']:.0f}, coupled {sws['variant']['coupled']:.0f}",
        both["variant"],
    )
    amp = {
        c: {
            k: (runs[c][f"{k}@4.8"]["max_radial_deflection_m"], runs[c][f"{k}@5.725"]["max_radial_deflection_m"])
            for k in MODELS
        }
        for c in CONFIGS
    }
    add(
        "larger_at_critical",
        "the whirl amplitude at 5.725 rad/s is larger than at 4.8 rad/s (Figs 6-7 vs 4-5)",
        "larger",
        ", ".join(f"{k}: {1e3 * a:.3g} -> {1e3 * b:.3g} mm" for k, (a, b) in amp["preset"].items()),
        all(b > a for a, b in amp["preset"].values()),
        "resonance of the unbalance response at the critical speed",
        ", ".join(f"{k}: {1e3 * a:.3g} -> {1e3 * b:.3g} mm" for k, (a, b) in amp["variant"].items()),
        all(b > a for a, b in amp["variant"].values()),
    )
    if lyap:
        ex = {c: {k: lyap[c][k] for k in MODELS} for c in lyap}
        pos = {c: all(v["exponent"] - 2 * v["stderr"] > 0 for v in ex[c].values()) for c in ex}

        def ltxt(c):
            return ", ".join(f"{k}: {v['exponent']:+.3f} +- {v['stderr']:.3f} 1/s" for k, v in ex[c].items())

        add(
            "chaos",
            "the response is non-periodic, suggesting chaos (5.725 rad/s)",
            "non-periodic / chaotic",
            "largest Lyapunov exponent " + ltxt("preset"),
            pos["preset"],
            "chaos = largest Lyapunov exponent above zero by 2 standard errors (docs/metrics.md §10), 100 s with 20 s transient. "
            "Preset: negative exponents, a stable forced response (the coupled stick-slip cycle is a forced limit cycle, no wall contact). "
            + (
                "Variant (wall contact): positive beyond 2 standard errors for "
                + (
                    ", ".join(k for k, v in ex["variant"].items() if v["exponent"] - 2 * v["stderr"] > 0)
                    or "neither model"
                )
                + ": chaos in our model needs the impacts"
                if "variant" in ex
                else ""
            ),
            ltxt("variant") if "variant" in ex else None,
            pos.get("variant"),
        )
    return rows


def _closest_count(at: dict) -> str:
    """The alternative count whose log-distance to the paper's two numbers is smallest (reported, never used to tune)."""
    keys = ("located_entries", "sampled_contact_samples", "sampled_entries", "contact_force_local_maxima")
    best, name = math.inf, keys[0]
    for key in keys:
        d = 0.0
        for k in MODELS:
            v = at[k]["counts"][key]
            d += abs(math.log(max(v, 1.0) / PAPER["impacts_100s"][k]))
        if d < best:
            best, name = d, key
    return name


# ---------------------------------------------------------------- figures


def _figures(out: Path, D: dict, sweep: dict, dpi: int) -> list[str]:
    import matplotlib.pyplot as plt

    from drillvib.analysis.metrics import _clearance
    from drillvib.plotting.figures import C_ALT, C_GREY, C_MAIN, C_WALL, STYLE

    files = []

    def save(fig, name):
        fig.savefig(out / name, dpi=dpi)
        plt.close(fig)
        files.append(name)

    def deflection(key, om, figs, what="Deflection", extra=""):
        with plt.rc_context(STYLE):
            fig, axs = plt.subplots(2, 2, figsize=(10, 6.4), layout="constrained", gridspec_kw={"width_ratios": [1, 2]})
            for row, (k, fno) in enumerate(zip(MODELS, figs)):
                ds = D[f"{key}{k}"]
                dc = _clearance(ds)
                x, y, t = ds["x"].values * 1e3, ds["y"].values * 1e3, ds["time"].values
                ax = axs[row, 0]
                ax.plot(x, y, lw=0.3, color=C_MAIN)
                th = np.linspace(0, 2 * np.pi, 200)
                ax.plot(dc * 1e3 * np.cos(th), dc * 1e3 * np.sin(th), color=C_WALL, lw=1.2)
                ax.set_aspect("equal")
                ax.set_xlabel("X [mm]")
                ax.set_ylabel("Y [mm]")
                ax.set_title(f"Fig. {fno} ({k}): orbit")
                ax = axs[row, 1]
                ax.plot(t, ds["radial_deflection"].values * 1e3, lw=0.4, color=C_MAIN)
                ax.axhline(dc * 1e3, color=C_WALL, ls="--", lw=1, label="clearance")
                n = int(ds.sizes.get("impact", 0))
                ax.set_title(f"Fig. {fno} ({k}): radial deflection, {n} impacts")
                ax.set_xlabel("time [s]")
                ax.set_ylabel("r [mm]")
                ax.legend(loc="lower right")
            fig.suptitle(
                f"Figs {figs[0]}-{figs[1]} of the paper, ours: {what} at Omega = {om:g} rad/s{extra} (preset)",
                fontsize=11,
            )
            save(fig, f"fig{figs[0]:02d}_{figs[1]:02d}_{what.split()[0].lower()}_{om:g}.png")

    deflection("d4.8:", 4.8, (4, 5))
    deflection("d5.725:", 5.725, (6, 7))
    deflection("d8:", 8.0, (10, 11))
    deflection("par:", 3.817, (14, 15), "Radial deflection", ", n = 3, e0 = 0")

    with plt.rc_context(STYLE):  # Figs 8-9: whirl speed
        fig, axs = plt.subplots(2, 1, figsize=(10, 6), layout="constrained", sharex=True)
        for ax, k, fno in zip(axs, MODELS, (8, 9)):
            ds = D[f"d5.725:{k}"]
            ws, bs = ds["whirl_speed"].values, ds["bit_speed"].values
            ax.plot(ds["time"].values, ws, lw=0.4, color=C_MAIN, label="whirl speed")
            ax.plot(ds["time"].values, bs, lw=0.8, color=C_ALT, label="bit speed")
            lim = 1.1 * max(np.nanpercentile(np.abs(ws), 99.5), np.nanmax(np.abs(bs)))
            ax.set_ylim(-lim, lim)
            ax.axhline(0, color="k", lw=0.5)
            ax.set_ylabel("[rad/s]")
            ax.set_title(f"Fig. {fno} ({k}): whirl speed (> 0 forward)")
            ax.legend(loc="upper right", ncol=2)
        axs[-1].set_xlabel("time [s]")
        fig.suptitle("Figs 8-9 of the paper, ours: whirl speed at Omega = 5.725 rad/s (preset)", fontsize=11)
        save(fig, "fig08_09_whirl_5.725.png")

    with plt.rc_context(STYLE):  # Figs 12-13: contact force, preset and contact variant
        fig, axs = plt.subplots(2, 2, figsize=(10, 6), layout="constrained", sharex=True)
        for col, (k, fno) in enumerate(zip(MODELS, (12, 13))):
            for row, (c, label) in enumerate((("", "preset"), ("var:", "variant"))):
                ds = D[f"{c}d5.725:{k}"]
                ax = axs[row, col]
                ax.plot(ds["time"].values, ds["contact_force"].values / 1e3, lw=0.5, color=C_WALL)
                n = int(ds.sizes.get("impact", 0))
                if n:
                    ax.plot(ds["impact_peak_time"].values, ds["impact_peak_force"].values / 1e3, ".", ms=2, color="k")
                    fmax = float(np.nanmax(ds["impact_peak_force"].values)) / 1e3
                    ax.set_title(f"Fig. {fno} ({k}, {label}): {n} impacts, max {fmax:.0f} kN")
                else:
                    ax.text(0.5, 0.5, "no contact in 100 s", transform=ax.transAxes, ha="center", color=C_GREY)
                    ax.set_title(f"Fig. {fno} ({k}, {label}): no impacts")
                ax.set_ylabel("contact force [kN]")
                if row == 1:
                    ax.set_xlabel("time [s]")
        fig.suptitle(
            "Figs 12-13 of the paper, ours: contact force at Omega = 5.725 rad/s (paper: peaks 1412 / 544 kN)\n"
            "line: sampled at 200 Hz; dots: located peak of each impact; variant = static WOB, no cubic stiffening",
            fontsize=11,
        )
        save(fig, "fig12_13_contact_force_5.725.png")

    with plt.rc_context(STYLE):  # contact window (the 6.8 rad/s claim of §4)
        fig, axs = plt.subplots(2, 1, figsize=(10, 5.6), layout="constrained", sharex=True)
        for ax, (c, label) in zip(axs, (("preset", "preset"), ("variant", "static WOB, no cubic stiffening"))):
            for k, col, mk in zip(MODELS, (C_MAIN, C_ALT), ("o", "s")):
                s = sweep[c][k]
                ax.plot(s["speeds_rad_s"], s["impacts"], mk + "-", ms=3, lw=0.8, color=col, label=k)
            ax.axvline(6.8, color=C_GREY, ls="--", lw=1, label="paper: 6.8 rad/s")
            ax.axvline(5.725, color=C_WALL, ls=":", lw=1, label="critical speed")
            ax.set_ylabel("impacts in 100 s")
            ax.set_title(f"Contact window ({label})")
            ax.legend(loc="upper left", ncol=4)
        axs[-1].set_xlabel("rotary speed Omega [rad/s]")
        fig.suptitle("Paper §4 (no figure): speeds with contact, both models", fontsize=11)
        save(fig, "sweep_contact_window.png")
    return files


# ---------------------------------------------------------------- the whole reproduction


def _sensitivity(base: Config, speeds: np.ndarray, workers: int) -> list[dict]:
    rows = []
    for name, (changes, why) in SENSITIVITY.items():
        at = _map([(base, k, 5.725, dict(changes), DURATION) for k in MODELS], 1)
        sw = _sweep(base, speeds, changes, DURATION, workers)
        rows.append(
            {
                "variant": name,
                "changes": {k: v for k, v in changes.items()},
                "why": why,
                "impacts_5.725": {k: at[i]["impacts"] for i, k in enumerate(MODELS)},
                "peak_force_5.725_n": {k: at[i]["peak_force_n"] for i, k in enumerate(MODELS)},
                "max_r_5.725_m": {k: at[i]["max_radial_deflection_m"] for i, k in enumerate(MODELS)},
                "window": {k: sw[k]["window"] for k in MODELS},
            }
        )
    return rows


def _md(R: dict) -> str:
    L = [
        "# Reproduction of Ahmadian, Nazari & Jalali: paper vs drillvib",
        "",
        f"drillvib {R['version']}, {'quick' if R['quick'] else 'full'} run, {R['wall_time_s']:.1f} s. "
        "'ours' is the `paper` preset; 'variant' is the preset with `bit.weight = \"static\"` and "
        "`model.cubic_stiffening = false`. Impacts: located entries into contact (docs/metrics.md §2).",
        "",
        "| finding | paper | ours (preset) | agree | variant | agree (variant) | reason |",
        "|---|---|---|---|---|---|---|",
    ]
    for f in R["findings"]:
        cells = [f["finding"], f["paper"], f["ours"], f["agree"], f["ours_variant"], f["agree_variant"], f["reason"]]
        L.append(
            "| "
            + " | ".join(
                _f(c, 5) if isinstance(c, float) else ("" if c is None else str(c)).replace("|", "/") for c in cells
            )
            + " |"
        )
    L += [
        "",
        "## Impact counts at 5.725 rad/s (100 s)",
        "",
        "| config | model | located entries | samples in contact | sampled entries | force local maxima | solver steps in contact |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in CONFIGS:
        for k in MODELS:
            cn = R["runs"][c][f"{k}@5.725"]["counts"]
            L.append(
                f"| {c} | {k} | {cn['located_entries']:.0f} | {cn['sampled_contact_samples']:.0f} | {cn['sampled_entries']:.0f} | "
                f"{cn['contact_force_local_maxima']:.0f} | not recorded |"
            )
    L += ["", f"Paper: 20169 (axial-lateral), 13903 (coupled). Sample rate {R['sample_rate_hz']:g} Hz.", ""]
    if R.get("sensitivity"):
        L += ["## Sensitivity (100 s per run; window from a sweep step of " + f"{R['sensitivity_step']:g} rad/s)", ""]
        L += [
            "| variant | impacts @5.725 (al / c) | peak force @5.725 [kN] (al / c) | window axial-lateral | window coupled |",
            "|---|---|---|---|---|",
        ]
        for s in R["sensitivity"]:

            def win(w):
                return "none" if not w["intervals"] else " u ".join(f"[{a:g}, {b:g}]" for a, b in w["intervals"])

            i, p = s["impacts_5.725"], s["peak_force_5.725_n"]
            L.append(
                f"| {s['variant']} | {i['axial-lateral']:.0f} / {i['coupled']:.0f} | {p['axial-lateral'] / 1e3:.0f} / {p['coupled'] / 1e3:.0f} | "
                f"{win(s['window']['axial-lateral'])} | {win(s['window']['coupled'])} |"
            )
    L += ["", "Figures: " + ", ".join(f"`{f}`" for f in R["figures"]), ""]
    return "\n".join(L)


def _json_safe(x):
    if isinstance(x, dict):
        return {str(k): _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return None if not math.isfinite(float(x)) else float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    return x


def reproduce(
    output_dir: str | os.PathLike,
    *,
    progress: Callable[[str], None] | None = None,
    quick: bool = False,
    workers: int | None = None,
    dpi: int = 90,
) -> dict:
    """Run every case of the paper and write figures, ``comparison.md`` and ``comparison.json``.

    Parameters
    ----------
    output_dir : folder for the files (created if missing).
    progress : called with a short message before each stage.
    quick : a coarse sweep (1 rad/s steps), no sensitivity study and no
        Lyapunov exponents; the cases of the figures stay 100 s long.
    workers : processes for the sweeps (default: up to 2 cores; 1 in quick mode).
    dpi : resolution of the PNG files.

    Returns
    -------
    dict
        The content of ``comparison.json``: ``findings`` (rows with ``paper``,
        ``ours``, ``agree``, ``ours_variant``, ``agree_variant``, ``reason``),
        ``runs``, ``sweep``, ``linear``, ``parametric``, ``sensitivity``,
        ``figures``, ``wall_time_s``.
    """
    from drillvib._version import __version__

    t_start = time.perf_counter()
    out = Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda msg: None)
    workers = (1 if quick else min(2, os.cpu_count() or 1)) if workers is None else int(workers)
    base = preset("paper")
    R: dict = {"version": __version__, "quick": bool(quick), "sample_rate_hz": float(base.solver.sample_rate)}
    R["initial_deflection_m"] = float(base.initial.lateral_displacement)

    say("linear analysis")
    R["linear"] = {k: modes_summary(override(base, {"model.kind": k})) for k in MODELS}

    say("figure cases")
    D: dict[str, xr.Dataset] = {}
    R["runs"] = {c: {} for c in CONFIGS}
    for c, changes in CONFIGS.items():
        pre = "" if c == "preset" else "var:"
        for om in (4.8, 5.725, 8.0):
            for k in MODELS:
                ds = simulate(_cfg(base, k, om, changes, DURATION))
                D[f"{pre}d{om:g}:{k}"] = ds
                R["runs"][c][f"{k}@{om:g}"] = run_metrics(ds)
    say("parametric resonance, n = 3, e0 = 0")
    R["parametric"] = {}
    for c, changes in CONFIGS.items():
        R["parametric"][c] = {}
        for k in MODELS:
            ds = simulate(
                _cfg(base, k, 3.817, {**changes, "wob.bit_factor": 3, "unbalance.eccentricity": 0.0}, DURATION)
            )
            if c == "preset":
                D[f"par:{k}"] = ds
            R["parametric"][c][k] = run_metrics(ds)

    step = 1.0 if quick else 0.1
    speeds = np.round(np.arange(3.0, 9.0 + 1e-9, step), 6)
    R["sweep_step"] = step
    R["sweep"] = {}
    for c, changes in CONFIGS.items():
        say(f"contact-window sweep ({c}, {speeds.size} speeds x 2 models)")
        R["sweep"][c] = _sweep(base, speeds, changes, DURATION, workers)

    if not quick:
        from drillvib.analysis.diagnostics import model_lyapunov

        say("Lyapunov exponents at 5.725 rad/s")
        R["lyapunov"] = {
            c: {k: model_lyapunov(_cfg(base, k, 5.725, changes, DURATION), transient=20.0).as_dict() for k in MODELS}
            for c, changes in CONFIGS.items()
        }
        sstep = 0.1
        say(f"sensitivity study ({len(SENSITIVITY)} variants, sweep step {sstep:g} rad/s)")
        R["sensitivity_step"] = sstep
        R["sensitivity"] = _sensitivity(base, np.round(np.arange(3.0, 9.0 + 1e-9, sstep), 6), workers)

    say("figures")
    R["figures"] = _figures(out, D, R["sweep"], dpi)
    R["findings"] = _findings(R)
    R["wall_time_s"] = time.perf_counter() - t_start
    R = _json_safe(R)
    (out / "comparison.json").write_text(json.dumps(R, indent=1))
    (out / "comparison.md").write_text(_md(R))
    return R
