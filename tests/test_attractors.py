"""Coexisting states: the classification of a run's tail, the start states, the basin shares, the CLI.

The classifier's thresholds are reasoned in drillvib.analysis.attractors (a settled state fills
95 % of the tail; rolling is within 1 % of -R theta'/D_c); here they are checked on hand-made
series whose answer is known by construction, and the state transfer on its invariants.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr

from drillvib.analysis.attractors import (
    BACKWARD,
    FAILED,
    FORWARD,
    MIXED,
    NO_CONTACT,
    ROLLING,
    basin_shares,
    classify,
    final_state,
    perturbed_states,
    sampled_starts,
    transfer_state,
)
from drillvib.paper.attractors import answer, attractor_study, format_study

pytestmark = pytest.mark.analytic

R, DC = 0.1, 0.05


def _series(whirl, spin, force, r=0.04, impacts=(), open_contact=False):
    """A result-like Dataset of 20 s at 200 Hz with the given whirl speed, spin, contact force, deflection;
    ``impacts``: located entries of 3 ms contacts; ``open_contact``: one entry at 0.1 s never left."""
    t = np.arange(0, 20.0 + 1e-9, 0.005)
    n = t.size

    def full(x):
        return np.broadcast_to(np.asarray(x, dtype=float), (n,)).copy() if np.ndim(x) == 0 else np.asarray(x, float)

    imp = np.asarray([0.1] if open_contact else impacts, dtype=float)
    end = np.full(imp.size, np.nan) if open_contact else imp + 0.003
    return xr.Dataset(
        {
            "radial_deflection": ("time", full(r)),
            "whirl_speed": ("time", full(whirl)),
            "bit_speed": ("time", full(spin)),
            "table_speed": ("time", full(spin)),
            "weight_on_bit": ("time", np.full(n, 1e5)),
            "contact_force": ("time", full(force)),
            "impact_start": ("impact", imp),
            "impact_end": ("impact", end),
            "impact_duration": ("impact", end - imp),
            "impact_peak_force": ("impact", np.full(imp.size, 1e5)),
            "impact_peak_time": ("impact", imp + 0.0015),
            "impact_station": ("impact", np.zeros(imp.size)),
            "impact_peak_penetration": ("impact", np.full(imp.size, 1e-4)),
        },
        coords={"time": t},
        attrs={"clearance": DC, "rotary_speed": 8.0, "locates_contacts": 1, "locates_sticks": 0},
    )


def test_classify_each_state():
    """One series per label, each built to be it: free forward whirl; forward whirl with impacts;
    rolling at exactly -R Omega / D_c in permanent contact; backward whirl at 0.6 of rolling with
    impacts; and a whirl that switches direction every 2 s."""
    assert classify(_series(8.0, 8.0, 0.0), radius=R)["label"] == NO_CONTACT
    hits = np.arange(10.5, 20.0, 0.5)
    f = np.zeros(4001)
    f[(hits / 0.005).astype(int)] = 1e5
    assert classify(_series(8.0, 8.0, f, impacts=hits), radius=R)["label"] == FORWARD
    roll = classify(_series(-R * 8.0 / DC, 8.0, 2e4, r=DC, open_contact=True), radius=R)
    assert roll["label"] == ROLLING and roll["rolling_ratio_median"] == pytest.approx(1.0)
    assert classify(_series(-0.6 * R * 8.0 / DC, 8.0, f, impacts=hits), radius=R)["label"] == BACKWARD
    t = np.arange(0, 20.0 + 1e-9, 0.005)
    switching = np.where(np.floor(t / 2) % 2 == 0, 8.0, -8.0)
    assert classify(_series(switching, 8.0, f, impacts=hits), radius=R)["label"] == MIXED


def test_rolling_needs_the_rolling_speed():
    """Permanent backward contact 2 % off pure rolling is not rolling (the 1 % tolerance), it is
    a backward whirl that slips."""
    assert classify(_series(-1.02 * R * 8.0 / DC, 8.0, 2e4, r=DC, open_contact=True), radius=R)["label"] == BACKWARD


def _coupled_names():
    return ["alpha_1", "beta_1", "gamma_1", "phi_T", "lambda"]


def test_transfer_coupled_to_axial_lateral_keeps_the_phase_to_the_unbalance():
    """theta = Omega t restarts at 0 in the axial-lateral model, so the lateral state is turned by
    -lambda: the span's angle relative to the collar (the unbalance) and its radius are kept."""
    lam = 123.4
    q = [1e-4, 0.03 * math.cos(lam + 0.7), 0.03 * math.sin(lam + 0.7), 100.0, lam]
    qd = [0.0, -0.3 * math.sin(lam + 0.7), 0.3 * math.cos(lam + 0.7), 8.0, 8.1]
    y = transfer_state(
        np.array(q + qd), _coupled_names(), ["alpha_1", "beta_1", "gamma_1"], time=15.0, rotary_speed=8.0
    )
    assert y.shape == (6,)
    assert math.atan2(y[2], y[1]) == pytest.approx(0.7)  # relative to theta = 0
    assert math.hypot(y[1], y[2]) == pytest.approx(0.03) and math.hypot(y[4], y[5]) == pytest.approx(0.3)
    assert y[0] == q[0]


def test_transfer_coupled_to_coupled_keeps_twist_and_phase():
    """Both angles shift by the same whole number of turns: twist, unbalance phase and sin(n lambda)
    unchanged, the lateral state untouched, and the drive's integral error is at most K_up pi."""
    q = [0.0, 0.01, 0.02, 119.0, 120.5]
    y = transfer_state(np.array(q + [0.0, 0.0, 0.0, 8.0, 8.0]), _coupled_names(), _coupled_names(), time=15.0,
                       rotary_speed=8.0)  # fmt: skip
    assert y[4] - y[3] == pytest.approx(1.5)
    assert math.sin(y[4]) == pytest.approx(math.sin(120.5)) and math.cos(y[4]) == pytest.approx(math.cos(120.5))
    assert list(y[1:3]) == q[1:3]
    assert abs(8.0 * 15.0 - (q[3] - y[3])) <= math.pi + 1e-9


def _wrap(a):
    """An angle in (-pi, pi] [rad]."""
    return math.atan2(math.sin(a), math.cos(a))


def test_transfer_axial_lateral_to_coupled_starts_steady():
    """The coupled model gets the start angles given (the steady wind-up and twist of its default
    start) and both speeds at Omega, and the span keeps its angle to the unbalance.

    Derivation (docs/model.md §1: the unbalance points along theta, theta = Omega t in the a-l
    model, theta = lambda in the coupled one).  The source span lies along X (angle 0) and moves
    along +Y, at t = pi/8 s and Omega = 2 rad/s: the unbalance is at theta = pi/4, so the span sits
    -pi/4 from it.  The coupled target starts with the unbalance at lambda0 = 12.5 rad, so the span
    must start at 12.5 - pi/4 (mod 2 pi) = -0.8518 rad, its velocity turned with it (a quarter
    turn ahead of the position: the whirl direction kept), radius and speed unchanged."""
    src = np.array([0.0, 0.02, 0.0, 0.0, 0.0, 0.2])
    y = transfer_state(src, ["alpha_1", "beta_1", "gamma_1"], _coupled_names(), time=0.25 * math.pi / 2, rotary_speed=2.0,
                       start_angles=(10.0, 12.5))  # fmt: skip
    assert list(y[3:5]) == [10.0, 12.5] and list(y[8:]) == [2.0, 2.0]
    # 1e-12 rad: a few rounding errors of the rotation and of fmod(pi/4, 2 pi)
    assert _wrap(math.atan2(y[2], y[1]) - (12.5 - math.pi / 4)) == pytest.approx(0.0, abs=1e-12)
    assert _wrap(math.atan2(y[2], y[1]) - y[4]) == pytest.approx(
        -math.pi / 4, abs=1e-12
    )  # the same, as phase to lambda0
    assert _wrap(math.atan2(y[7], y[6]) - math.atan2(y[2], y[1])) == pytest.approx(math.pi / 2, abs=1e-12)
    assert math.hypot(y[1], y[2]) == pytest.approx(0.02, rel=1e-15) and math.hypot(y[6], y[7]) == pytest.approx(
        0.2, rel=1e-15
    )


def test_transfer_axial_lateral_to_axial_lateral_restarts_the_unbalance_at_zero():
    """Into the a-l model theta restarts at 0: the span at angle 0.3 rad at Omega time = 7.5 rad
    (0.3 - 7.5 from the unbalance) starts at 0.3 - 7.5 (mod 2 pi)."""
    names = ["alpha_1", "beta_1", "gamma_1"]
    src = np.array([0.0, 0.02 * math.cos(0.3), 0.02 * math.sin(0.3), 0.0, 0.0, 0.0])
    y = transfer_state(src, names, names, time=2.5, rotary_speed=3.0)
    # 1e-12 rad: rounding of the rotation and of fmod(7.5, 2 pi)
    assert _wrap(math.atan2(y[2], y[1]) - (0.3 - 7.5)) == pytest.approx(0.0, abs=1e-12)


def test_perturbed_and_sampled_starts():
    """Member 0 is the state itself; perturbed members keep the radius within the spread and the
    axial and torsional coordinates; sampled starts lie inside the clearance, with whirl speeds
    between pure rolling and synchronous forward whirl."""
    names = _coupled_names()
    y = np.array([1e-4, 0.03, 0.0, 1.0, 2.0, 0.0, 0.0, 0.24, 8.0, 8.0])
    fam = perturbed_states(y, names, 6, spread=0.2, seed=3)
    assert np.array_equal(fam[0], y) and len(fam) == 6
    for s in fam[1:]:
        assert 0.8 * 0.03 <= math.hypot(s[1], s[2]) <= 1.2 * 0.03
        assert s[0] == y[0] and list(s[3:5]) == [1.0, 2.0] and list(s[8:]) == [8.0, 8.0]
    st = sampled_starts(y, names, 50, clearance=DC, spin=8.0, radius=R, seed=1)
    for s in st[1:]:
        r = math.hypot(s[1], s[2])
        assert r <= DC
        w = (s[1] * s[7] - s[2] * s[6]) / (r * r)
        assert -R * 8.0 / DC - 1e-9 <= w <= 8.0 + 1e-9


def test_basin_shares_and_answer():
    """Shares sum to 1 over every label; the answer tells a start that selects among shared
    attractors from an attractor one model never reaches."""
    sh = basin_shares([ROLLING, ROLLING, NO_CONTACT, MIXED])
    assert sh[ROLLING] == 0.5 and sh[NO_CONTACT] == 0.25 and sum(sh.values()) == pytest.approx(1.0)

    def case(model, labels):
        return {"model": model, "speed_rad_s": 8.0, "members": [{"label": x} for x in labels], "selected": labels[0]}

    shared = answer({"cases": [case("axial-lateral", [NO_CONTACT, ROLLING]), case("coupled", [ROLLING, NO_CONTACT])]})
    assert shared[0]["verdict"] == "shared attractors; the start selects"
    apart = answer(
        {"cases": [case("axial-lateral", [NO_CONTACT, NO_CONTACT]), case("coupled", [BACKWARD, NO_CONTACT])]}
    )
    assert apart[0]["verdict"] == "different attractors" and apart[0]["missing"] == {"axial-lateral": [BACKWARD]}


def test_a_run_that_did_not_finish_is_failed():
    """A run whose solver stopped (status -1) is failed whatever its last samples look like (here a
    clean no-contact series): it never counts in a basin share, and a member 0 that failed
    selects nothing."""
    ds = _series(8.0, 8.0, 0.0)
    ds.attrs["status"] = -1
    assert classify(ds, radius=R)["label"] == FAILED and classify(ds, radius=R)["status"] == -1
    sh = basin_shares([FAILED, ROLLING, NO_CONTACT, FAILED])
    assert sh[ROLLING] == 0.5 and sh[NO_CONTACT] == 0.5 and FAILED not in sh
    assert all(math.isnan(v) for v in basin_shares([FAILED]).values())

    def case(model, labels):
        return {"model": model, "speed_rad_s": 8.0, "members": [{"label": x} for x in labels], "selected": labels[0]}

    a = answer({"cases": [case("axial-lateral", [FAILED, ROLLING]), case("coupled", [ROLLING, FAILED])]})[0]
    assert a["verdict"] == "member 0 failed" and a["attractors"] == {"axial-lateral": [ROLLING], "coupled": [ROLLING]}
    assert a["missing"] == {}
    none_ran = answer({"cases": [case("axial-lateral", [NO_CONTACT]), case("coupled", [FAILED, FAILED])]})[0]
    assert none_ran["verdict"] == "member 0 failed" and none_ran["missing"] == {}  # no finished run misses a state


# the paper preset's coupled model at 8 rad/s needs more than 1000 steps in its first 11 s, so
# solver.max_steps_per_second = 1 (a budget of max(1000, 1 x duration) steps) stops a 12 s run early
_STARVED = {"solver.max_steps_per_second": 1.0}


def test_failed_members_are_counted_and_left_out_of_the_shares():
    """Two starts of the coupled model whose integration runs out of steps: both failed, the
    shares undefined (no start finished), the count reported in the text."""
    from drillvib.config.toml import override, preset

    study = attractor_study(override(preset("paper"), _STARVED), ["coupled"], [8.0], 2, 12.0, tail=2.0, workers=0)
    c = study["cases"][0]
    assert [m["status"] for m in c["members"]] == [-1, -1] and [m["label"] for m in c["members"]] == [FAILED] * 2
    assert c["failed"] == 2 and all(math.isnan(v) for v in c["shares"].values())
    assert "2 of 2 start(s) failed" in format_study(study)


def test_a_source_run_that_did_not_finish_is_refused(capsys):
    """--from-model: the source run stopped early, so there is no final state to start from: an
    error (ValueError in the library, one line and exit 2 in the CLI), before any member runs."""
    from drillvib.cli.main import main
    from drillvib.config.toml import override, preset

    with pytest.raises(ValueError, match="did not finish"):
        attractor_study(override(preset("paper"), _STARVED), ["coupled"], [8.0], 1, 12.0, tail=2.0,
                        source_model="coupled", workers=0)  # fmt: skip
    args = ["attractors", "--preset", "paper", "--set", "solver.max_steps_per_second=1", "--model", "coupled",
            "--omega", "8", "--members", "1", "--duration", "12", "--tail", "2", "--from-model", "coupled",
            "--workers", "0", "--quiet"]  # fmt: skip
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "did not finish" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_final_state_is_the_last_sample():
    ds = xr.Dataset(
        {
            "q": (("time", "dof"), np.arange(6.0).reshape(2, 3)),
            "qdot": (("time", "dof"), -np.arange(6.0).reshape(2, 3)),
        },
        coords={"time": [0.0, 1.0], "dof": ["alpha_1", "beta_1", "gamma_1"]},
    )
    assert list(final_state(ds)) == [3.0, 4.0, 5.0, -3.0, -4.0, -5.0]


@pytest.mark.slow
def test_cli_attractors(tmp_path, capsys):
    """The command end to end in this process (one start per model, 12 s): JSON with a case per
    model and speed and an answer per speed; bad input is one line and exit 2."""
    from drillvib.cli.main import main

    args = ["attractors", "--preset", "paper", "--model", "both", "--omega", "8", "--members", "1",
            "--duration", "12", "--tail", "2", "--workers", "0", "--json", "--quiet"]  # fmt: skip
    assert main(args) == 0
    J = json.loads(capsys.readouterr().out)
    assert {(c["model"], c["speed_rad_s"]) for c in J["cases"]} == {("axial-lateral", 8.0), ("coupled", 8.0)}
    assert J["answer"][0]["speed_rad_s"] == 8.0
    assert main(["attractors", "--omega", "x", "--members", "1"]) == 2
    assert main(["attractors", "--from-run", str(tmp_path / "none.nc")]) == 2
    err = capsys.readouterr().err
    assert "--omega 'x'" in err and "none.nc: no such file" in err and "Traceback" not in err
