"""The reproduction of the paper (``drillvib reproduce``) and the findings our model reproduces.

* the quick reproduction end to end in a temporary folder: every figure written, the JSON
  valid, every finding with its paper value, ours, a verdict and a reason; the CLI resuming
  from the same case sweeps (no case run again) and rewriting only the generated section of
  a docs file;
* the findings table as data (every record says how ours is measured, the rule and why);
* the pure helpers (contact window, impact counts) on hand-made data;
* the paper's qualitative findings that our model reproduces, each with a threshold reasoned
  from the physics (not read off the output).  Findings it does not reproduce (the coupled
  window starting lower, chaos, whirl-direction switching, the printed numbers) are
  documented in docs/reproduction.md and comparison.md, not tested here.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr

from drillvib.analysis.floquet import instability_intervals, lateral_system
from drillvib.analysis.modal import modes_summary
from drillvib.config.toml import override, preset
from drillvib.paper.findings import FINDINGS as RECORDS
from drillvib.paper.report import BEGIN, END
from drillvib.paper.reproduce import MODELS, contact_window, impact_counts, reproduce
from drillvib.simulate import simulate

FINDINGS = {
    "critical_speed",
    "shared_critical_speed",
    "parametric_speed",
    "parametric_growth",
    "parametric_fewer_impacts",
    "contact_4.8",
    "contact_8",
    "axial_lateral_window_top",
    "coupled_window_wider",
    "peak_force",
    "peak_force_order",
    "impacts",
    "impacts_order",
    "whirl_switching",
    "larger_at_critical",
}


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    return out, reproduce(out, quick=True)


def _no_nan(text):
    raise ValueError(f"non-JSON constant {text} in comparison.json")


def test_quick_reproduction_writes_everything(quick):
    out, R = quick
    for name in R["figures"]:
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n", name
    # one figure per figure pair of the paper (4-5, 6-7, 8-9, 10-11, 12-13, 14-15) and the sweep
    for fig in ("fig04_05", "fig06_07", "fig08_09", "fig10_11", "fig12_13", "fig14_15", "sweep"):
        assert any(n.startswith(fig) for n in R["figures"]), fig
    J = json.loads((out / "comparison.json").read_text(), parse_constant=_no_nan)
    assert {f["id"] for f in J["findings"]} >= FINDINGS
    for f in J["findings"]:
        for key in ("finding", "paper", "ours", "agree", "reason"):
            assert key in f and f[key] not in (None, ""), (f["id"], key)
        assert f["agree"] in ("agree", "disagree"), f["id"]
        assert f["agree_variant"] in ("agree", "disagree", "n/a"), f["id"]
        assert f["agree_literal"] in ("agree", "disagree", "n/a"), f["id"]
        assert set(f["mechanism"]) == {"preset", "variant", "literal"}, f["id"]
    md = (out / "comparison.md").read_text()
    for f in J["findings"]:
        assert f["finding"] in md
    assert "solver steps in contact" in md  # the count we cannot give is named, not dropped
    # every reading's mechanisms at every figure case and the parametric case, both models
    for c in ("preset", "variant", "literal"):
        assert set(J["mechanisms"][c]) == {f"{k}@{om}" for k in MODELS for om in ("4.8", "5.725", "8", "parametric")}
    assert "## Mechanisms beside the verdicts" in md


def _index_lines(cases):
    return {p.parent.name: len(p.read_text().splitlines()) for p in cases.glob("*/index.jsonl")}


def test_cli_reproduce(quick, tmp_path):
    """The CLI on the fixture's case sweeps: it resumes (no index line added, so no case run
    again), gives the same verdicts, and rewrites only the generated section of --docs."""
    from drillvib.cli.main import main

    out, R = quick
    before = _index_lines(out / "cases")
    assert len(before) == 6  # preset, variant, literal and their parametric cases
    doc = tmp_path / "reproduction.md"
    doc.write_text(f"# by hand\n\nabove\n\n{BEGIN}\nstale\n{END}\n\nbelow\n")
    args = ["reproduce", "--output", str(tmp_path / "r"), "--quick", "--quiet", "--cases", str(out / "cases")]
    assert main([*args, "--docs", str(doc)]) == 0
    assert _index_lines(out / "cases") == before
    J = json.loads((tmp_path / "r" / "comparison.json").read_text())
    assert [(f["id"], f["agree"], f["agree_variant"], f["agree_literal"]) for f in J["findings"]] == [
        (f["id"], f["agree"], f["agree_variant"], f["agree_literal"]) for f in R["findings"]
    ]
    text = doc.read_text()
    assert text.startswith("# by hand\n\nabove\n\n" + BEGIN) and text.endswith(END + "\n\nbelow\n")
    assert "stale" not in text and text.count(BEGIN) == 1
    for f in J["findings"]:
        assert f["finding"] in text
    bad = tmp_path / "file"
    bad.write_text("x")
    assert main(["reproduce", "--output", str(bad), "--quick"]) == 2


def test_ctrl_c_stops_the_reproduction(tmp_path, monkeypatch):
    """A Ctrl-C whose KeyboardInterrupt Python lost (swallowed, as in a finalizer) stops the
    reproduction at the next stage instead of going on to the next sweep; the CLI exits 130.
    (An interrupted sweep raises KeyboardInterrupt itself: tests/test_sweep.py.)"""
    import os
    import signal
    import time

    import drillvib.paper.reproduce as rp
    from drillvib.cli.main import main

    real = rp.modes_summary

    def ctrl_c_lost(cfg):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)  # the handler runs here
        except KeyboardInterrupt:
            pass
        return real(cfg)

    monkeypatch.setattr(rp, "modes_summary", ctrl_c_lost)
    said = []
    with pytest.raises(KeyboardInterrupt):
        reproduce(tmp_path / "r", quick=True, progress=said.append)
    assert said == ["linear analysis"]  # stopped before the first sweep
    assert not (tmp_path / "r" / "cases").exists() or not any((tmp_path / "r" / "cases").iterdir())
    assert main(["reproduce", "--output", str(tmp_path / "c"), "--quick", "--quiet"]) == 130
    assert not (tmp_path / "c" / "comparison.json").exists()


def test_findings_are_records():
    """Every finding says what the paper reports, how ours is measured, the rule and why."""
    ids = [f.id for f in RECORDS]
    assert len(ids) == len(set(ids)) and set(ids) >= FINDINGS
    for f in RECORDS:
        for field in ("statement", "how", "rule", "why"):
            assert getattr(f, field).strip(), (f.id, field)
        assert f.paper not in (None, ""), f.id


def test_contact_window_intervals():
    s = [3.0, 3.5, 4.0, 4.5, 5.0, 5.5]
    w = contact_window(s, [0, 2, 3, 0, 1, 0])
    assert w["low"] == 3.5 and w["high"] == 5.0
    assert w["intervals"] == [[3.5, 4.0], [5.0, 5.0]]
    none = contact_window(s, [0] * 6)
    assert math.isnan(none["low"]) and none["intervals"] == []


def test_impact_counts_on_a_sampled_series():
    # two contacts in the samples (one lasting 3 samples with one interior maximum), no located rows
    t = np.arange(10) * 0.005
    f = np.array([0, 0, 1, 3, 2, 0, 0, 5, 0, 0], dtype=float)
    ds = xr.Dataset(
        {
            "contact_force": ("time", f),
            "radial_deflection": ("time", np.full(10, 0.01)),
            "whirl_speed": ("time", np.ones(10)),
            "bit_speed": ("time", np.ones(10)),
            "weight_on_bit": ("time", np.full(10, 1e5)),
        },
        coords={"time": t},
        attrs={"clearance": 0.05},
    )
    c = impact_counts(ds)
    assert c["located_entries"] == 0
    assert c["sampled_contact_samples"] == 4
    assert c["sampled_entries"] == 2
    assert c["contact_force_local_maxima"] == 2
    assert math.isnan(c["solver_steps_in_contact"])


# ---------------------------------------------------------------- findings our model reproduces


def test_both_models_share_the_critical_speed():
    """Linearised about steady rotation, the torsional DOFs do not enter the lateral mass,
    stiffness or gyroscopic matrices, so the two models have the same lateral frequency and
    critical whirl speed to rounding; the preset calibrates it to the paper's 5.725 rad/s (0.1 %)."""
    m = {k: modes_summary(override(preset("paper"), {"model.kind": k})) for k in MODELS}
    for key in ("lateral_natural_frequency_rad_s", "critical_whirl_speed_rad_s"):
        a, b = m["axial-lateral"][key], m["coupled"][key]
        assert a == pytest.approx(b, rel=1e-12)
    assert m["coupled"]["critical_whirl_speed_rad_s"] == pytest.approx(5.725, rel=1e-3)


def _param_run(kind, omega, changes=None, duration=100.0):
    cfg = override(
        preset("paper"),
        {
            "model.kind": kind,
            "operation.rotary_speed": omega,
            "wob.bit_factor": 3,
            "unbalance.eccentricity": 0.0,
            "solver.duration": duration,
            **(changes or {}),
        },
    )
    return cfg, simulate(cfg)


def test_parametric_growth_axial_lateral():
    """e0 = 0 removes the unbalance forcing: the only lateral excitation left is P(t) through
    the parametric stiffness.  3.817 rad/s lies in the Floquet tongue of n Omega = 2 omega
    (n = 3), so the 1 mm initial perturbation must grow (bounded only by the nonlinearity);
    5x the perturbation is far beyond any transient of a stable damped span, which can only
    decay from it.  Outside the tongue (3.2 rad/s) the perturbation decays below its start."""
    cfg, ds = _param_run("axial-lateral", 3.817)
    r0 = cfg.initial.lateral_displacement
    tongue = instability_intervals(lateral_system(cfg), 3, (3.0, 4.5))
    assert any(iv.low < 3.817 < iv.high for iv in tongue)
    assert not any(iv.low < 3.2 < iv.high for iv in tongue)
    assert float(ds["radial_deflection"].max()) > 5 * r0
    _, ctrl = _param_run("axial-lateral", 3.2, duration=60.0)
    tail = ctrl["radial_deflection"].values[ctrl["time"].values > 30.0]
    assert tail.max() < r0


def test_parametric_growth_both_models_static_wob():
    """With the bit-torque weight W = -P0 the coupled bit turns steadily (no forced
    stick-slip), so lambda ~ Omega t and the parametric forcing keeps its phase: both spans,
    in the same Floquet tongue, must grow beyond 5x the initial perturbation.  (With the
    preset's dynamic W the coupled perturbation decays instead: documented, not tested.)"""
    for kind in MODELS:
        cfg, ds = _param_run(kind, 3.817, {"bit.weight": "static"})
        assert float(ds["radial_deflection"].max()) > 5 * cfg.initial.lateral_displacement, kind
