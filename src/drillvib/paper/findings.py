"""The paper's findings as data: what it reports, how ours is measured, when they agree and why.

:data:`FINDINGS` holds one :class:`Finding` per reported number or claim of
Ahmadian, Nazari & Jalali §4.  Each record says what the paper reports, how our
value is measured from the run (a small function of the reproduction's
evidence, the dict that becomes ``comparison.json``), the agreement rule and why
that tolerance.  :func:`evaluate` computes every verdict from the run; nothing
here states a result.  Why the results are what they are is explained in
docs/reproduction.md, beside the tables that ``drillvib reproduce`` regenerates.

Evidence keys read here: ``linear`` (:func:`drillvib.analysis.modal.modes_summary`
per model), ``runs`` and ``parametric`` (:func:`drillvib.paper.measures.run_metrics`
per configuration and case), ``sweep`` (speed sweeps with their contact
``window``), ``sweep_step``, ``initial_deflection_m`` and, in a full run,
``lyapunov``, and ``mechanisms`` (:mod:`drillvib.paper.diagnostics`).
Configurations: the readings of :data:`drillvib.paper.cases.CONFIGS`
(``preset``, ``variant``, ``literal``); each gets its own verdict.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from drillvib.paper.cases import CONFIGS, CRITICAL_SPEED, MODELS, PAPER, PARAMETRIC_SPEED
from drillvib.paper.diagnostics import mechanism_text, window_mechanism_text

__all__ = ["Finding", "FINDINGS", "evaluate", "verdict"]

AL, CO = MODELS
CS = CRITICAL_SPEED

Measure = Callable[[dict, str], Any]
Rule = Callable[[dict, str], bool]


@dataclass(frozen=True)
class Finding:
    """One finding of the paper and how we test it.

    ``ours(R, config)`` is our value as shown (a number or a short text built
    from the run), ``agree(R, config)`` the verdict; ``config`` is a reading
    of :data:`~drillvib.paper.cases.CONFIGS`.  ``variant=False``: judged on the
    preset only (linear anchors, which no reading changes).  ``needs``: a key
    of the evidence without which the finding is not evaluated (Lyapunov
    exponents, full run only).  ``case``: the run whose mechanism diagnostics
    are shown beside the verdict (``"4.8"``, ``"5.725"``, ``"8"``,
    ``"parametric"``, ``"window"``; ``None``: a linear anchor).
    """

    id: str
    statement: str
    paper: Any
    how: str
    rule: str
    why: str
    ours: Measure
    agree: Rule
    variant: bool = True
    needs: str | None = None
    case: str | None = None

    @property
    def reason(self) -> str:
        """How ours is measured, the agreement rule and why that tolerance, in one line."""
        return f"{self.how}. Agree if {self.rule}: {self.why}"


def verdict(ok: bool | None) -> str:
    """``agree`` / ``disagree``; ``n/a`` where the finding was not judged."""
    return "n/a" if ok is None else ("agree" if ok else "disagree")


def _mechanism(f: Finding, R: dict, c: str) -> str | None:
    if f.case is None:
        return None
    return window_mechanism_text(R, c) if f.case == "window" else mechanism_text(R, c, f.case)


def evaluate(R: dict) -> list[dict]:
    """The comparison rows of the run ``R``.

    Keys: ``id``, ``finding``, ``paper``, ``reason``; ``ours`` and ``agree`` (the
    preset); for every other reading c of :data:`CONFIGS` present in the run,
    ``ours_<c>`` and ``agree_<c>`` (``n/a`` where the finding is judged on the
    preset only); ``mechanism``: reading -> the diagnostics' line (or None).
    """
    readings = [c for c in CONFIGS if c in R.get("runs", {})]
    rows = []
    for f in FINDINGS:
        if f.needs is not None and not R.get(f.needs):
            continue
        row = {
            "id": f.id,
            "finding": f.statement,
            "paper": f.paper,
            "ours": f.ours(R, "preset"),
            "agree": verdict(bool(f.agree(R, "preset"))),
        }
        for c in readings[1:]:
            judged = f.variant and (f.needs is None or c in R[f.needs])
            row[f"ours_{c}"] = f.ours(R, c) if judged else None
            row[f"agree_{c}"] = verdict(bool(f.agree(R, c)) if judged else None)
        row["mechanism"] = {c: _mechanism(f, R, c) for c in readings}
        row["reason"] = f.reason
        rows.append(row)
    return rows


# ------------------------------------------------------------- readers of the evidence


def _run(R: dict, c: str, k: str, om: float) -> dict:
    return R["runs"][c][f"{k}@{om:g}"]


def _lin(R: dict, k: str, key: str) -> float:
    return R["linear"][k][key]


def _window(R: dict, c: str, k: str) -> dict:
    return R["sweep"][c][k]["window"]


def _wtxt(R: dict, c: str, k: str) -> str:
    w = _window(R, c, k)
    return "no contact" if not w["intervals"] else " u ".join(f"[{a:g}, {b:g}]" for a, b in w["intervals"])


def _mm(x: float) -> str:
    return f"{1e3 * x:.3g}"


def _pair(R: dict, c: str, get: Callable[[str], float], fmt: str = ".0f", unit: str = "") -> str:
    return f"{AL} {get(AL):{fmt}}{unit}, {CO} {get(CO):{fmt}}{unit}"


def _within(x: float, ref: float, rel: float) -> bool:
    return abs(x - ref) < rel * ref


# ------------------------------------------------------------- measures and rules


def _critical(R, c):
    return _lin(R, CO, "critical_whirl_speed_rad_s")


def _shared_txt(R, c):
    cs = {k: _lin(R, k, "critical_whirl_speed_rad_s") for k in MODELS}
    return f"{AL} {cs[AL]:.6f}, {CO} {cs[CO]:.6f} rad/s"


def _shared(R, c):
    def same(key):
        a, b = _lin(R, AL, key), _lin(R, CO, key)
        return abs(b - a) <= 1e-9 * b

    return same("critical_whirl_speed_rad_s") and same("lateral_natural_frequency_rad_s")


def _parametric_speed(R, c):
    return R["linear"][CO]["parametric_resonance_speed_rad_s"].get("3", float("nan"))


def _par(R, c, k):
    return R["parametric"][c][k]


def _growth_txt(R, c):
    desc = ", ".join(
        f"{k}: max r {_mm(_par(R, c, k)['max_radial_deflection_m'])} mm, "
        f"end {_mm(_par(R, c, k)['tail_max_radial_deflection_m'])} mm"
        for k in MODELS
    )
    return f"initial {_mm(R['initial_deflection_m'])} mm; {desc}" if c == "preset" else desc


def _grows(R, c):
    return all(_par(R, c, k)["max_radial_deflection_m"] > 5 * R["initial_deflection_m"] for k in MODELS)


def _contact_only_coupled(om):
    def txt(R, c):
        return _pair(R, c, lambda k: _run(R, c, k, om)["impacts"], unit="") + " impacts"

    def ok(R, c):
        return _run(R, c, AL, om)["impacts"] == 0 and _run(R, c, CO, om)["impacts"] > 0

    return txt, ok


def _window_top(R, c):
    return _window(R, c, AL)["high"]


def _window_top_ok(R, c):
    hi = _window_top(R, c)
    return bool(
        np.isfinite(hi) and abs(hi - PAPER["axial_lateral_highest_contact_speed_rad_s"]) <= R["sweep_step"] / 2 + 1e-9
    )


def _windows_txt(R, c):
    return f"{AL} {_wtxt(R, c, AL)}; {CO} {_wtxt(R, c, CO)}"


def _wider(R, c):
    a, b = _window(R, c, AL), _window(R, c, CO)
    if not (a["intervals"] and b["intervals"]):
        return False
    return b["low"] < a["low"] and b["high"] > a["high"]


def _force_txt(R, c):
    return _pair(R, c, lambda k: _run(R, c, k, CS)["peak_force_n"] / 1e3, ".4g", " kN")


def _force_match(R, c):
    return all(_within(_run(R, c, k, CS)["peak_force_n"] / 1e3, PAPER["peak_force_kn"][k], 0.1) for k in MODELS)


def _lower(key):
    def ok(R, c):
        a, b = _run(R, c, AL, CS)[key], _run(R, c, CO, CS)[key]
        return bool(a > 0 and b < a)

    return ok


def _counts_txt(R, c):
    out = []
    for k in MODELS:
        cn = _run(R, c, k, CS)["counts"]
        out.append(
            f"{k}: {cn['located_entries']:.0f} located (samples in contact {cn['sampled_contact_samples']:.0f}, "
            f"sampled entries {cn['sampled_entries']:.0f}, force maxima {cn['contact_force_local_maxima']:.0f})"
        )
    return "; ".join(out)


def _impacts_match(R, c):
    return all(_within(_run(R, c, k, CS)["impacts"], PAPER["impacts_100s"][k], 0.1) for k in MODELS)


def _impacts_txt(R, c):
    return _pair(R, c, lambda k: _run(R, c, k, CS)["impacts"])


def _par_impacts_txt(R, c):
    return _pair(R, c, lambda k: _par(R, c, k)["impacts"])


def _par_fewer(R, c):
    return _par(R, c, CO)["impacts"] < _par(R, c, AL)["impacts"]


def _switches_txt(R, c):
    n = {k: _run(R, c, k, CS)["whirl_direction_switches"] for k in MODELS}
    return (
        f"direction switches in 100 s: {AL} {n[AL]:.0f}, {CO} {n[CO]:.0f}; backward-whirl share "
        f"{100 * _run(R, c, AL, CS)['backward_whirl_fraction']:.2g} %, {100 * _run(R, c, CO, CS)['backward_whirl_fraction']:.2g} %"
    )


def _switching(R, c):
    return all(_run(R, c, k, CS)["whirl_direction_switches"] >= 5 for k in MODELS)


def _amp_txt(R, c):
    return ", ".join(
        f"{k}: {_mm(_run(R, c, k, 4.8)['max_radial_deflection_m'])} -> {_mm(_run(R, c, k, CS)['max_radial_deflection_m'])} mm"
        for k in MODELS
    )


def _larger(R, c):
    return all(
        _run(R, c, k, CS)["max_radial_deflection_m"] > _run(R, c, k, 4.8)["max_radial_deflection_m"] for k in MODELS
    )


def _lyap_txt(R, c):
    ex = R["lyapunov"][c]
    return "largest Lyapunov exponent " + ", ".join(
        f"{k}: {ex[k]['exponent']:+.3f} +- {ex[k]['stderr']:.3f} 1/s" for k in MODELS
    )


def _chaotic(R, c):
    return all(R["lyapunov"][c][k]["exponent"] - 2 * R["lyapunov"][c][k]["stderr"] > 0 for k in MODELS)


_contact_48, _contact_48_ok = _contact_only_coupled(4.8)
_contact_8, _contact_8_ok = _contact_only_coupled(8.0)
_IMPACT = "impacts = located entries into contact in 100 s (docs/metrics.md §2)"
_CALIBRATED = (
    "0.1 %, the accuracy to which the preset's collar bore is calibrated to the paper's 5.725 rad/s "
    "(docs/parameters.md); an anchor, not a prediction"
)
_PRINTED = (
    "10 %, a quantitative match; looser than the 0.1 % of the calibrated anchors because the value "
    "depends on inputs the paper does not print (C_D, structural damping, collar geometry)"
)

#: every finding of the paper that the reproduction judges, in the order of comparison.md.
FINDINGS: tuple[Finding, ...] = (
    Finding(
        "critical_speed",
        "critical whirl speed for n = 1 [rad/s]",
        PAPER["critical_speed_rad_s"],
        "linear whirl analysis of the coupled model (modes_summary)",
        "|ours - 5.725| < 0.1 % of 5.725",
        _CALIBRATED,
        _critical,
        lambda R, c: _within(_critical(R, c), PAPER["critical_speed_rad_s"], 1e-3),
        variant=False,
    ),
    Finding(
        "shared_critical_speed",
        "both models share the critical speed",
        "same",
        "critical whirl speed and lateral natural frequency of both models (modes_summary)",
        "both differ by at most 1e-9 relative",
        "linearised about steady rotation the torsional DOFs do not enter the lateral stiffness, mass or "
        "gyroscopic matrices, so any difference is floating-point rounding of the eigen-solve",
        _shared_txt,
        _shared,
        variant=False,
    ),
    Finding(
        "parametric_speed",
        "principal parametric resonance for n = 3 (n Omega = 2 omega) [rad/s]",
        PAPER["parametric_speed_n3_rad_s"],
        "2 omega / 3 from the lateral natural frequency of the coupled model (modes_summary)",
        "|ours - 3.817| < 0.1 % of 3.817",
        "it follows from the calibrated lateral frequency, so it inherits the anchor's 0.1 %",
        _parametric_speed,
        lambda R, c: _within(_parametric_speed(R, c), PAPER["parametric_speed_n3_rad_s"], 1e-3),
        variant=False,
    ),
    Finding(
        "parametric_growth",
        "Omega = 3.817, n = 3, e0 = 0: the amplitude grows in both models (Figs 14-15)",
        "both grow",
        f"largest radial deflection over 100 s at Omega = {PARAMETRIC_SPEED}, n = 3, e0 = 0 from the 1 mm initial "
        "perturbation ('end': largest over the last 20 s)",
        "both models exceed 5x the initial perturbation",
        "with e0 = 0 a stable damped span can only decay from its initial perturbation, so 5x is far beyond any "
        "transient: only a parametric instability gets there",
        _growth_txt,
        _grows,
        case="parametric",
    ),
    Finding(
        "parametric_fewer_impacts",
        "Omega = 3.817, n = 3: the coupled model has fewer impacts",
        "coupled fewer",
        f"{_IMPACT}, parametric cases",
        "coupled < axial-lateral",
        "counts are integers from located events, so the comparison is exact",
        _par_impacts_txt,
        _par_fewer,
        case="parametric",
    ),
    Finding(
        "contact_4.8",
        "Omega = 4.8 rad/s: contact only in the coupled model (Figs 4-5)",
        "axial-lateral: none; coupled: contact",
        f"{_IMPACT} at 4.8 rad/s",
        "axial-lateral 0 and coupled > 0",
        "one located entry is contact; located events do not miss a touch between samples",
        _contact_48,
        _contact_48_ok,
        case="4.8",
    ),
    Finding(
        "contact_8",
        "Omega = 8 rad/s: contact only in the coupled model (Figs 10-11)",
        "axial-lateral: none; coupled: contact",
        f"{_IMPACT} at 8 rad/s",
        "axial-lateral 0 and coupled > 0",
        "one located entry is contact; located events do not miss a touch between samples",
        _contact_8,
        _contact_8_ok,
        case="8",
    ),
    Finding(
        "axial_lateral_window_top",
        "highest speed with contact, axial-lateral model [rad/s]",
        PAPER["axial_lateral_highest_contact_speed_rad_s"],
        "highest speed of the sweep grid with at least one located impact in 100 s",
        "|ours - 6.8| <= half the sweep step",
        "the grid resolves the top of the window to one step, so half a step is its rounding",
        _window_top,
        _window_top_ok,
        case="window",
    ),
    Finding(
        "coupled_window_wider",
        "the coupled contact window starts lower and ends higher",
        "starts lower, ends higher",
        "contact windows of the speed sweep (speeds with at least one located impact)",
        "coupled lowest speed < axial-lateral lowest and coupled highest > axial-lateral highest",
        "compared on grid speeds, so ties (same grid point) are not 'lower'",
        _windows_txt,
        _wider,
        case="window",
    ),
    Finding(
        "peak_force",
        "peak contact force at 5.725 rad/s over 100 s (Figs 12-13)",
        "axial-lateral 1412 kN, coupled 544 kN",
        "largest located peak contact force in 100 s (impact_peak_force_max_n)",
        "both models within 10 % of the paper's value",
        _PRINTED,
        _force_txt,
        _force_match,
        case="5.725",
    ),
    Finding(
        "peak_force_order",
        "the coupled model has the smaller peak contact force at 5.725 rad/s",
        "coupled lower (544 < 1412 kN)",
        "largest located peak contact force in 100 s (impact_peak_force_max_n)",
        "axial-lateral > 0 and coupled < axial-lateral",
        "an ordering needs contact in the reference model; located peaks are exact event values, so no margin",
        _force_txt,
        _lower("peak_force_n"),
        case="5.725",
    ),
    Finding(
        "impacts",
        "impacts in 100 s at 5.725 rad/s",
        "axial-lateral 20169, coupled 13903",
        f"{_IMPACT}; beside it the sampled counts a reader might have meant (measures.impact_counts)",
        "both located counts within 10 % of the paper's",
        "10 %, a quantitative match; the paper does not define an impact, so no count of ours is tuned to its numbers",
        _counts_txt,
        _impacts_match,
        case="5.725",
    ),
    Finding(
        "impacts_order",
        "the coupled model has fewer impacts at 5.725 rad/s",
        "coupled fewer (13903 < 20169)",
        _IMPACT,
        "axial-lateral > 0 and coupled < axial-lateral",
        "an ordering needs contact in the reference model; counts are exact integers",
        _impacts_txt,
        _lower("impacts"),
        case="5.725",
    ),
    Finding(
        "whirl_switching",
        "at 5.725 rad/s the whirl direction keeps switching between forward and backward (Figs 8-9)",
        "switches continually, both models",
        "whirl direction switches in 100 s, runs shorter than 0.05 s dropped (docs/metrics.md §4); "
        "beside them the share of time in backward whirl",
        "both models switch at least 5 times",
        "the paper does not quantify 'keeps switching'; one or two switches can be a transient, 5 in 100 s "
        "(about 91 revolutions) is the least that 'keeps' can mean",
        _switches_txt,
        _switching,
        case="5.725",
    ),
    Finding(
        "larger_at_critical",
        "the whirl amplitude at 5.725 rad/s is larger than at 4.8 rad/s (Figs 6-7 vs 4-5)",
        "larger",
        "largest radial deflection in 100 s at 4.8 and at 5.725 rad/s",
        "larger at 5.725 in both models",
        "the paper states an ordering, not an amount, so any increase agrees",
        _amp_txt,
        _larger,
        case="5.725",
    ),
    Finding(
        "chaos",
        "the response is non-periodic, suggesting chaos (5.725 rad/s)",
        "non-periodic / chaotic",
        "largest Lyapunov exponent over 100 s after a 20 s transient, with its standard error (docs/metrics.md §10)",
        "both exponents above zero by 2 standard errors",
        "2 standard errors is about 98 % one-sided confidence that the exponent is positive",
        _lyap_txt,
        _chaotic,
        needs="lyapunov",
        case="5.725",
    ),
)


def closest_count(at: dict) -> str:
    """The alternative impact count whose log-distance to the paper's two numbers is smallest.

    ``at``: ``{model: run_metrics}`` at 5.725 rad/s.  Reported beside the counts,
    never used to choose a definition.
    """
    keys = ("located_entries", "sampled_contact_samples", "sampled_entries", "contact_force_local_maxima")
    best, name = math.inf, keys[0]
    for key in keys:
        d = sum(abs(math.log(max(at[k]["counts"][key], 1.0) / PAPER["impacts_100s"][k])) for k in MODELS)
        if d < best:
            best, name = d, key
    return name
