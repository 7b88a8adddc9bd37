"""The mechanisms behind the reproduction's verdicts, each against a closed form with a reasoned threshold.

* the quasi-static overspeed of the PI drive under the decaying bit torque of
  eq. 20 as printed (the literal reading), against
  :func:`drillvib.analysis.mechanisms.drive_overspeed` and the exact solution of
  the rigid torsional chain;
* pure rolling in the backward-whirl state: whirl speed -R Omega / D_c;
* the axial-lateral model's independence of every torsional option;
* the pure helpers (spectral amplitude, rolling ratio) on hand-made signals.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from drillvib.analysis.mechanisms import (
    ROLLING_TOLERANCE,
    bit_overspeed,
    drive_overspeed,
    mechanisms,
    pure_rolling_whirl_speed,
    rolling_ratio,
    spectral_amplitude,
)
from drillvib.config.schema import BitTorque, Config, Drive, Torsion
from drillvib.config.toml import override, preset
from drillvib.model.assembly import assemble
from drillvib.model.initial import initial_state
from drillvib.simulate import simulate

pytestmark = pytest.mark.analytic


# ---------------------------------------------------------------- pure helpers


def test_spectral_amplitude_of_lines():
    """A sinusoid's amplitude is recovered at its own frequency; a line 10 resolutions away
    leaks below 3 % (Hann sidelobes fall below -31 dB beyond the main lobe of width 4 pi / T)."""
    t = np.arange(0, 40, 0.005)
    x = 3.0 * np.cos(2.0 * t + 0.4) + 0.5
    assert spectral_amplitude(t, x, 2.0) == pytest.approx(3.0, rel=1e-3)  # 1e-3: the window's sum at 8000 samples
    assert spectral_amplitude(t, x, 2.0 + 10 * 2 * np.pi / 40) < 0.03 * 3.0
    z = 2.0 * np.exp(1j * 5.0 * t)  # a forward-rotating vector has its amplitude at +5 and nothing at -5
    assert spectral_amplitude(t, z, 5.0) == pytest.approx(2.0, rel=1e-3)
    assert spectral_amplitude(t, z, -5.0) < 1e-3


def test_rolling_ratio_signs():
    """Pure rolling is backward (R = 0.1 m, D_c = 0.05 m, spin 8: -16 rad/s); a forward whirl gives a
    negative ratio; a stuck bit has no rolling speed (NaN)."""
    assert pure_rolling_whirl_speed(8.0, 0.1, 0.05) == pytest.approx(-16.0)
    r = rolling_ratio(np.array([-16.0, 8.0, 1.0]), np.array([8.0, 8.0, 0.0]), 0.1, 0.05)
    assert r[0] == pytest.approx(1.0) and r[1] == pytest.approx(-0.5) and np.isnan(r[2])


# ---------------------------------------------------------------- the PI drive under a decaying torque


def _torsion_only(omega=4.8, duration=100.0):
    """The coupled model with the time-decay law, a constant weight W = -P0 and nothing lateral
    (e0 = 0, no initial deflection): the bit torque W (f0 + f_t e^(-gamma t)) does not depend on the
    speed, so the torsional chain is linear and its response has a closed form."""
    cfg = override(
        preset("paper"),
        {
            "model.kind": "coupled",
            "operation.rotary_speed": omega,
            "solver.duration": duration,
            "bit.law": "time-decay",
            "bit.weight": "static",
            "unbalance.eccentricity": 0.0,
            "initial.lateral_displacement": 0.0,
        },
    )
    return cfg, assemble(cfg), simulate(cfg)


@pytest.fixture(scope="module")
def torsion():
    return _torsion_only()


def _chain(cfg, model):
    """The chain's constants: W = -P0 [N], the drive gains, J = J_T + J_C (the model's, pipe shares included)."""
    return {
        "gamma": cfg.bit.time_decay,
        "weight": float(-model.data.p.wob_static),
        "ft": cfg.bit.ft,
        "f0": cfg.bit.f0,
        "kup": cfg.drive.stiffness,
        "cup": cfg.drive.damping,
        "inertia": model.table_inertia_total + model.bha_inertia,
    }


def _rigid_chain_overspeed(t, p):
    """The exact table overspeed of the rigid chain J s'' + C s' + K s = W f0 + W f_t e^(-gamma t),
    s = Omega t - phi_T, from the model's start (docs/model.md §6: s(0) = W (f0 + f_t) / K_up, the
    steady wind-up of the t = 0 torque; s'(0) = 0): forced part plus the two decaying modes."""
    g, W, ft, f0, K, C, J = (p[k] for k in ("gamma", "weight", "ft", "f0", "kup", "cup", "inertia"))
    D = K - g * C + g * g * J
    r1, r2 = sorted(np.roots([J, C, K]).real, key=abs)  # real, negative (overdamped drive); r1 the slow one
    s0 = W * (f0 + ft) / K - (W * f0 / K + W * ft / D)
    v0 = 0.0 - (-g * W * ft / D)
    a, b = np.linalg.solve([[1.0, 1.0], [r1, r2]], [s0, v0])
    sdot = -g * W * ft * np.exp(-g * t) / D + a * r1 * np.exp(r1 * t) + b * r2 * np.exp(r2 * t)
    return -sdot, (a * r1, r1)


@pytest.mark.slow
def test_overspeed_quasi_static_closed_form(torsion):
    """Late in the run the table runs ahead of the set-point by the quasi-static overspeed
    gamma W f_t e^(-gamma t) / (K_up - gamma C_up + gamma^2 J) (derived in drive_overspeed's
    docstring; the issue's gamma W f_t e^(-gamma t) / K_up is its leading order, 30 % low here).
    What separates the run from it is the drive's slow free mode, started by the wind-up
    mismatch at t = 0: its speed amplitude |a r1| e^(r1 t) (r1 the slow root of
    J r^2 + C_up r + K_up) is the tolerance, with 10 % for the neglected pipe compliance
    (its mode decays as e^(-c_dp t / 2 J_C), gone by t = 60 s) and 1e-4 rad/s for rtol 1e-6."""
    cfg, model, ds = torsion
    p = _chain(cfg, model)
    t = ds["time"].values
    sel = t >= 60.0
    meas = ds["table_speed"].values[sel] - cfg.operation.rotary_speed
    qs = drive_overspeed(t[sel], **{k: p[k] for k in ("gamma", "weight", "ft", "kup", "cup", "inertia")})
    _, (amp, r1) = _rigid_chain_overspeed(t, p)
    tol = 1.1 * abs(amp) * np.exp(r1 * t[sel]) + 1e-4
    assert np.all(np.abs(meas - qs) <= tol)
    assert qs[-1] > 0.3  # still an overspeed of 0.3 rad/s (6 % of 4.8) after 100 s
    lead = p["gamma"] * p["weight"] * p["ft"] * np.exp(-p["gamma"] * t[sel]) / p["kup"]
    assert np.all(meas > 1.3 * lead)  # the leading order misses the proportional gain's share (1 / 0.70)


@pytest.mark.slow
def test_overspeed_rigid_chain_exact(torsion):
    """From t = 10 s the table's overspeed is the rigid chain's exact solution (forced part and both
    free modes) to 2e-3 rad/s: the pipe's own mode (about 4 rad/s, damped by c_dp at
    c_dp / 2 J_C = 1.8 1/s) has decayed by e^(-18), and the inertia of the twist's rate,
    J_C gamma^2 W f_t / K_dp = 0.17 N m, shifts the speed by gamma 0.17 / (K_up - gamma C_up) = 5e-5 rad/s.
    The bit adds the pipe's unwinding, gamma W f_t e^(-gamma t) / K_dp (bit_overspeed)."""
    cfg, model, ds = torsion
    p = _chain(cfg, model)
    t = ds["time"].values
    sel = t >= 10.0
    exact, _ = _rigid_chain_overspeed(t[sel], p)
    table = ds["table_speed"].values[sel] - cfg.operation.rotary_speed
    assert np.max(np.abs(table - exact)) < 2e-3
    bit = ds["bit_speed"].values[sel] - cfg.operation.rotary_speed
    pipe = bit_overspeed(t[sel], pipe_stiffness=model.pipe_stiffness, pipe_damping=cfg.torsion.pipe_damping,
                         bha_inertia=model.bha_inertia, **{k: p[k] for k in ("gamma", "weight", "ft", "kup", "cup", "inertia")}) \
        - drive_overspeed(t[sel], **{k: p[k] for k in ("gamma", "weight", "ft", "kup", "cup", "inertia")})  # fmt: skip
    assert np.max(np.abs(bit - table - pipe)) < 2e-3


@pytest.mark.slow
def test_mechanisms_report_the_overspeed(torsion):
    """mechanisms() over the second half reads the same overspeed: mean table speed - Omega equals the
    mean of the closed form over [50, 100] s within the slow mode's size there (|a r1| e^(50 r1), 10 %
    margin as above)."""
    cfg, model, ds = torsion
    p = _chain(cfg, model)
    m = mechanisms(ds, radius=model.collar_radius, critical_speed=5.725, lateral_frequency=5.7, eccentricity=0.0,
                   discard=50.0)  # fmt: skip
    t = ds["time"].values[ds["time"].values >= 50.0]
    qs = drive_overspeed(t, **{k: p[k] for k in ("gamma", "weight", "ft", "kup", "cup", "inertia")})
    _, (amp, r1) = _rigid_chain_overspeed(t, p)
    assert abs(m["table_speed_mean_rad_s"] - cfg.operation.rotary_speed - qs.mean()) <= 1.1 * abs(amp) * np.exp(r1 * 50)
    assert m["bit_overspeed"] > 0 and m["stick_time_fraction"] == 0.0 and m["contact_time_fraction"] == 0.0


# ---------------------------------------------------------------- pure rolling


def test_backward_rolling_whirls_at_minus_R_omega_over_Dc():
    """A collar put on the wall at the rolling speed (axial-lateral model, 8 rad/s) stays in the
    backward-rolling state: permanent contact, no new impact, and a whirl at -R Omega / D_c.
    Thresholds: the slip V_pc = r phi' + R Omega stays inside the friction's regularisation band
    v_eps (median below it: friction not saturated, so the collar rolls instead of sliding), and the
    whirl differs from -R Omega / D_c only by the centre's penetration (F_N / K_h)^(2/3) / D_c and
    the slip v_eps / (R Omega): their sum, taken at the run's largest contact force, bounds it."""
    om = 8.0
    cfg = override(
        preset("paper"), {"model.kind": "axial-lateral", "operation.rotary_speed": om, "solver.duration": 10.0}
    )
    model = assemble(cfg)
    lay, R, dc = model.layout, model.collar_radius, model.data.p.clearance
    y = initial_state(model)
    y[lay.beta.start] = dc
    y[lay.nq + lay.gamma.start] = dc * pure_rolling_whirl_speed(om, R, dc)
    ds = simulate(cfg, y0=y)
    late = ds["time"].values >= 5.0
    r, w = ds["radial_deflection"].values[late], ds["whirl_speed"].values[late]
    f = ds["contact_force"].values[late]
    assert np.all(f > 0)  # permanent contact
    assert ds.sizes["impact"] <= 1  # the one entry at the start, no bouncing
    v_eps = cfg.contact.slip_regularisation
    assert np.median(np.abs(r * w + R * om)) < v_eps
    bound = (f.max() / cfg.contact.hertz_stiffness) ** (2 / 3) / dc + v_eps / (R * om)
    assert abs(np.median(w / pure_rolling_whirl_speed(om, R, dc)) - 1.0) < bound
    assert bound < ROLLING_TOLERANCE  # the classifier's 1 % covers this state


# ---------------------------------------------------------------- axial-lateral: no torsion


#: the groups whose every field only the torsional DOFs read (drillvib.config.schema: the bit
#: torque of eq. 20, the surface drive of eq. 18, the pipe torsion of eqs. 18-19)
TORSIONAL_GROUPS = (BitTorque, Drive, Torsion)
#: fields of those groups that the axial-lateral model legitimately reads: none (it
#: prescribes theta = Omega t; only the bit_torque diagnostic uses the bit group)
READ_BY_AXIAL_LATERAL: frozenset[str] = frozenset()


def _perturbed(value, meta):
    """A value of the field's type other than ``value``: the next choice, the other truth value,
    twice the number (1 where it is 0), inside the field's range."""
    if meta.get("choices"):
        return next(c for c in meta["choices"] if c != value)
    if isinstance(value, bool):
        return not value
    if isinstance(value, int):
        return value + 1
    if isinstance(value, float):
        x = 2.0 * value if value else 1.0
        top = meta.get("lt") if meta.get("lt") is not None else meta.get("le")
        return x if top is None or x < top else 0.5 * (value + top)
    raise TypeError(f"no perturbation for a {type(value).__name__} field")


def _torsional_options() -> dict:
    """Every field of the torsional groups, plus the start's pipe twist, each with a value perturbed
    from the paper preset's: a field added to a group is covered without editing this test."""
    cfg = preset("paper")
    out = {}
    for top in dataclasses.fields(Config):
        if top.default_factory not in TORSIONAL_GROUPS:
            continue
        group = getattr(cfg, top.name)
        for f in dataclasses.fields(group):
            path = f"{top.name}.{f.name}"
            if path not in READ_BY_AXIAL_LATERAL:
                out[path] = _perturbed(getattr(group, f.name), f.metadata)
    out["initial.steady_twist"] = not cfg.initial.steady_twist
    return out


TORSIONAL_OPTIONS = _torsional_options()


def test_torsional_options_cover_every_field():
    """The list holds the fields the reviewer found missing, and each value differs from the default."""
    assert {"bit.time_decay", "bit.regularisation_speed", "bit.stick_band", "initial.steady_twist"} <= set(
        TORSIONAL_OPTIONS
    )
    assert {p.split(".")[0] for p in TORSIONAL_OPTIONS} == {"bit", "drive", "torsion", "initial"}
    cfg = preset("paper")
    for path, value in TORSIONAL_OPTIONS.items():
        group, name = path.split(".")
        assert getattr(getattr(cfg, group), name) != value, path
        override(cfg, {path: value})  # inside the field's range


@pytest.mark.parametrize("path", list(TORSIONAL_OPTIONS))
def test_axial_lateral_ignores_torsional_options(path):
    """The axial-lateral model prescribes theta = Omega t and has no torsional DOF, so no torsional
    parameter enters its arithmetic: the run is bit-identical (not merely within the integration
    tolerance), every state and force series.  The one exception is ``bit_torque``, a diagnostic
    of the torque the bit would take at the prescribed spin, which feeds back into nothing."""
    base = override(
        preset("paper"), {"model.kind": "axial-lateral", "operation.rotary_speed": 5.725, "solver.duration": 1.0}
    )
    ref = simulate(base)
    ds = simulate(override(base, {path: TORSIONAL_OPTIONS[path]}))
    for name in ref.data_vars:
        if name == "bit_torque" or ref[name].dtype.kind != "f":
            continue
        assert np.array_equal(ds[name].values, ref[name].values, equal_nan=True), (path, name)
