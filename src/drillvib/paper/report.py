"""The written results of a reproduction: ``comparison.md``, strict JSON, and the generated docs section.

Every table here is built from the run (the dict that becomes
``comparison.json``) and from the finding records of
:mod:`drillvib.paper.findings`; nothing states a result by hand.
:func:`update_docs` rewrites only the part of a Markdown file between
:data:`BEGIN` and :data:`END`, so the hand-written explanation around it stays.
"""

from __future__ import annotations

import datetime
import os
from pathlib import Path

from drillvib.files import atomic_write
from drillvib.paper.cases import CONFIGS, CRITICAL_SPEED, MODELS, PAPER, READING_NAMES
from drillvib.paper.diagnostics import number, percent
from drillvib.paper.findings import FINDINGS, closest_count
from drillvib.paper.generated import markers, replace_section

__all__ = ["BEGIN", "END", "comparison_md", "docs_section", "update_docs", "readings_of"]

#: the markers of the generated section in docs/reproduction.md (the syntax of every generated
#: section of docs/: :mod:`drillvib.paper.generated`)
COMMAND = "drillvib reproduce --docs"
BEGIN, END = markers(COMMAND)


def _cell(c) -> str:
    return number(c, 5) if isinstance(c, float) else ("" if c is None else str(c)).replace("|", "/")


def _row(cells) -> str:
    return "| " + " | ".join(_cell(c) for c in cells) + " |"


def _run_line(R: dict) -> str:
    return f"drillvib {R['version']}, {'quick' if R['quick'] else 'full'} run, {R['wall_time_s']:.1f} s"


def readings_of(R: dict) -> list[str]:
    """The readings of :data:`~drillvib.paper.cases.CONFIGS` that the run ``R`` holds, preset first."""
    return [c for c in CONFIGS if c in R.get("runs", {})]


def _ours(f: dict, c: str):
    return f["ours"] if c == "preset" else f.get(f"ours_{c}")


def _agree(f: dict, c: str) -> str:
    return f["agree"] if c == "preset" else f.get(f"agree_{c}", "n/a")


def findings_table(R: dict, *, reasons: bool = True) -> list[str]:
    """The findings as Markdown table lines: ours and the verdict under every reading (with the reason column or without)."""
    rs = readings_of(R)
    head = (
        ["finding", "paper"]
        + [x for c in rs for x in (f"ours ({c})", f"agree ({c})")]
        + (["reason"] if reasons else [])
    )
    L = [_row(head), "|" + "---|" * len(head)]
    for f in R["findings"]:
        cells = [f["finding"], f["paper"]] + [x for c in rs for x in (_ours(f, c), _agree(f, c))]
        L.append(_row(cells + ([f["reason"]] if reasons else [])))
    return L


def verdict_table(R: dict) -> list[str]:
    """One line per finding, one verdict column per reading: the verdict table at a glance."""
    rs = readings_of(R)
    case = {f.id: f.case for f in FINDINGS}
    L = ["| finding | case | " + " | ".join(rs) + " |", "|---|---|" + "---|" * len(rs)]
    for f in R["findings"]:
        L.append(_row([f["id"], case.get(f["id"]) or "linear"] + [_agree(f, c) for c in rs]))
    return L


#: the mechanisms table's shares: three significant figures (the forcing ratios are small)
_SHARE = ".3g"


_CASES = (
    ("4.8", "4.8 rad/s"),
    ("5.725", "5.725 rad/s"),
    ("8", "8 rad/s"),
    ("parametric", "3.817 rad/s, n = 3, e0 = 0"),
)


def mechanisms_table(R: dict) -> list[str]:
    """The mechanism diagnostics of every reading, model and case (drillvib.paper.diagnostics)."""
    mech = R.get("mechanisms")
    if not mech:
        return []
    L = [
        "## Mechanisms beside the verdicts",
        "",
        "Each finding's verdict is explained by the runs of its case (column `case` of the verdict table; the "
        "window findings by the window rows below). Over the second half of each 100 s run (t >= 50 s): mean bit "
        "and table speed against the set-point Omega (overspeed); time stuck (|bit speed| < 0.1 rad/s); forward / "
        "backward whirl shares; the share of time in contact and, in contact, the median whirl speed over pure "
        "rolling -R theta'/D_c (R the collar radius, theta' the bit speed, D_c the radial clearance; 1 is rolling "
        "without slip, negative is forward whirl) with the share of time rolling (within 1 % of it); the forcing at "
        "the resonance: the amplitude of the unbalance forcing e0 theta'^2 e^(i theta) at the critical whirl speed "
        "over e0 Omega^2 (1: a steady spin at the critical speed; 0: a steady spin elsewhere), and in the parametric "
        "cases (e0 = 0) the weight-on-bit amplitude at twice the lateral natural frequency (the principal "
        "parametric resonance).",
        "",
        "| case | reading | model | bit / table / Omega [rad/s] | stuck | whirl fwd / bwd | in contact | "
        "whirl / rolling | rolling | forcing at resonance |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for key, name in _CASES:
        for c in readings_of(R):
            for k in MODELS:
                m = mech.get(c, {}).get(f"{k}@{key}")
                if m is None:
                    continue
                if key == "parametric":
                    force = f"W at 2 omega_l: {number(m['wob_at_twice_lateral_n'] / 1e3)} kN"
                else:
                    force = f"unbalance at omega_c: {percent(m['unbalance_at_critical_ratio'], _SHARE)}"
                L.append(
                    _row(
                        [
                            name, c, k,
                            f"{m['bit_speed_mean_rad_s']:.3g} / {m['table_speed_mean_rad_s']:.3g} / {m['set_point_rad_s']:.4g}",
                            percent(m["stick_time_fraction"], _SHARE),
                            f"{percent(m['forward_whirl_fraction'], _SHARE)} / {percent(m['backward_whirl_fraction'], _SHARE)}",
                            percent(m["contact_time_fraction"], _SHARE),
                            number(m["rolling_ratio_median"]),
                            percent(m["rolling_time_fraction"], _SHARE),
                            force,
                        ]
                    )
                )  # fmt: skip
    L += ["", "Contact windows: mean bit speed (whole run) and backward-whirl share at each window's edges.", ""]
    L += ["| reading | window edges |", "|---|---|"]
    for f in R["findings"]:
        if f["id"] == "coupled_window_wider":
            for c in readings_of(R):
                L.append(_row([c, (f.get("mechanism") or {}).get(c)]))
    return L + [""]


def counts_table(R: dict) -> list[str]:
    """The impact counts at 5.725 rad/s, every definition a reader might have meant."""
    L = [
        f"## Impact counts at {CRITICAL_SPEED:g} rad/s (100 s)",
        "",
        "| config | model | located entries | samples in contact | sampled entries | force local maxima | solver steps in contact |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in CONFIGS:
        for k in MODELS:
            cn = R["runs"][c][f"{k}@{CRITICAL_SPEED:g}"]["counts"]
            L.append(
                f"| {c} | {k} | {cn['located_entries']:.0f} | {cn['sampled_contact_samples']:.0f} | {cn['sampled_entries']:.0f} | "
                f"{cn['contact_force_local_maxima']:.0f} | not recorded |"
            )
    paper = ", ".join(f"{PAPER['impacts_100s'][k]} ({k})" for k in MODELS)
    L += ["", f"Paper: {paper}. Sample rate {R['sample_rate_hz']:g} Hz."]
    for c in CONFIGS:
        at = {k: R["runs"][c][f"{k}@{CRITICAL_SPEED:g}"] for k in MODELS}
        L.append(f"Closest to the paper's counts (log distance, {c}; reported, never tuned): `{closest_count(at)}`.")
    return L + [""]


def _win(w: dict) -> str:
    return "none" if not w["intervals"] else " u ".join(f"[{a:g}, {b:g}]" for a, b in w["intervals"])


def sensitivity_table(R: dict) -> list[str]:
    """The sensitivity study (full run only; empty otherwise)."""
    if not R.get("sensitivity"):
        return []
    L = [f"## Sensitivity (100 s per run; window from a sweep step of {R['sensitivity_step']:g} rad/s)", ""]
    L += [
        "| variant | impacts @4.8 (al / c) | impacts @8 (al / c) | impacts @5.725 (al / c) | "
        "peak force @5.725 [kN] (al / c) | window axial-lateral | window coupled |",
        "|---|---|---|---|---|---|---|",
    ]

    def pair(d: dict | None) -> str:
        return "-" if d is None else f"{d['axial-lateral']:.0f} / {d['coupled']:.0f}"

    for s in R["sensitivity"]:
        i, p = s["impacts_5.725"], s["peak_force_5.725_n"]
        L.append(
            f"| {s['variant']} | {pair(s.get('impacts_4.8'))} | {pair(s.get('impacts_8'))} | "
            f"{i['axial-lateral']:.0f} / {i['coupled']:.0f} | "
            f"{p['axial-lateral'] / 1e3:.0f} / {p['coupled'] / 1e3:.0f} | "
            f"{_win(s['window']['axial-lateral'])} | {_win(s['window']['coupled'])} |"
        )
    return L + [""]


def comparison_md(R: dict) -> str:
    """The text of ``comparison.md``."""
    L = [
        "# Reproduction of Ahmadian, Nazari & Jalali: paper vs drillvib",
        "",
        f"{_run_line(R)}. Readings: "
        + "; ".join(f"'{c}': {READING_NAMES[c]}" for c in readings_of(R))
        + ". Impacts: located entries into contact (docs/metrics.md §2).",
        "",
        *verdict_table(R),
        "",
        *findings_table(R),
        "",
        *mechanisms_table(R),
        *counts_table(R),
        *sensitivity_table(R),
        "Figures: " + ", ".join(f"`{f}`" for f in R["figures"]),
        "",
    ]
    return "\n".join(L)


def docs_section(R: dict, *, date: datetime.date | None = None) -> str:
    """The generated section of docs/reproduction.md, markers included."""
    date = date or datetime.date.today()
    rs = readings_of(R)
    count = []
    for c in rs:
        judged = sum(_agree(f, c) != "n/a" for f in R["findings"])
        count.append(f"{sum(_agree(f, c) == 'agree' for f in R['findings'])} of {judged} under the {c} reading")
    L = [
        BEGIN,
        "",
        f"Regenerated on {date.isoformat()} by `drillvib reproduce --docs`: {_run_line(R)}. "
        f"Findings that agree: {', '.join(count)}. Readings: "
        + "; ".join(f"**{c}**: {READING_NAMES[c]}" for c in rs)
        + ".",
        "",
        *verdict_table(R),
        "",
        *findings_table(R, reasons=False),
        "",
        *mechanisms_table(R),
        "How each finding is judged (the records of `drillvib.paper.findings`):",
        "",
    ]
    shown = {f["id"] for f in R["findings"]}
    for f in FINDINGS:
        if f.id in shown:
            L.append(f"* `{f.id}`: {f.how}. Agree if {f.rule}: {f.why}.")
    L += ["", *counts_table(R), *sensitivity_table(R), END]
    return "\n".join(L)


def update_docs(path: str | os.PathLike, R: dict, *, date: datetime.date | None = None) -> Path:
    """Replace the generated section of the Markdown file ``path`` (between :data:`BEGIN` and
    :data:`END`) with :func:`docs_section` of ``R``; append it if the file has no markers."""
    path = Path(path)
    text = path.read_text(encoding="utf-8") if path.exists() else ""
    new = docs_section(R, date=date)
    text = replace_section(text, COMMAND, new.removeprefix(BEGIN).removesuffix(END), where=path)
    return atomic_write(path, text)
