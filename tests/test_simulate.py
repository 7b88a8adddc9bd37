"""simulate(): the result Dataset, located impacts, netCDF round trip, failures."""

import numpy as np
import pytest

from _support import cfg
from _support import into_the_wall as _into_the_wall
from drillvib.config.schema import ConfigError
from drillvib.integrate import Scipy, dopri5
from drillvib.integrate import reference as ivp_scipy
from drillvib.model.assembly import assemble
from drillvib.model.initial import initial_state
from drillvib.results.dataset import config_of, read_netcdf, write_netcdf
from drillvib.simulate import simulate

REQUIRED = [
    "q", "qdot", "x", "y", "radial_deflection", "whirl_angle", "whirl_speed", "contact_force",
    "friction_force", "contact_torque", "bit_speed", "table_speed", "bit_torque", "weight_on_bit",
    "bit_axial_displacement", "impact_start", "impact_end", "impact_peak_force",
]  # fmt: skip


@pytest.fixture(scope="module")
def contact_run():
    c = cfg(**{"solver.duration": 1.0, "solver.sample_rate": 2000.0})
    m = assemble(c)
    return c, simulate(c, y0=_into_the_wall(m, initial_state(m)))


def test_dataset_contents(contact_run):
    c, ds = contact_run
    for v in REQUIRED:
        assert v in ds, v
        if v not in ("q", "qdot"):
            assert ds[v].attrs["units"], v
    np.testing.assert_array_equal(ds.time.values, np.arange(2001) / 2000.0)
    assert list(ds.dof.values) == ["alpha_1", "beta_1", "gamma_1", "phi_T", "lambda"]
    assert ds.attrs["status"] == 0 and ds.attrs["drillvib_version"]
    assert config_of(ds) == c
    assert ds.attrs["n_impacts"] == ds.sizes["impact"] >= 3


def test_located_impacts_agree_with_samples(contact_run):
    c, ds = contact_run
    t = ds.time.values
    f = ds.contact_force.values
    start, end = ds.impact_start.values, np.nan_to_num(ds.impact_end.values, nan=t[-1])
    inside = np.zeros_like(t, dtype=bool)
    for a, b, peak in zip(start, end, ds.impact_peak_force.values, strict=True):
        sel = (t >= a) & (t <= b)
        inside |= sel
        if sel.any():
            # the located peak is the maximum of the interpolant: no sample exceeds it
            # (samples and events come from the same dense output; rel 1e-6 ~ rtol)
            assert f[sel].max() <= peak * (1 + 1e-6)
    # no contact force outside the located intervals (samples exactly on an edge may be ~0)
    assert np.all(f[~inside] == 0.0)
    assert np.all(ds.impact_duration.values > 0)


def test_netcdf_round_trip(contact_run, tmp_path):
    _, ds = contact_run
    p = write_netcdf(ds, tmp_path / "run.nc")
    back = read_netcdf(p)
    for v in REQUIRED:
        np.testing.assert_array_equal(back[v].values, ds[v].values)
        assert back[v].attrs == ds[v].attrs
    assert back.attrs == ds.attrs
    assert config_of(back) == config_of(ds)
    assert [p.name for p in tmp_path.iterdir()] == ["run.nc"]  # atomic write leaves no temporary file


def test_same_inputs_same_outputs():
    c = cfg(**{"solver.duration": 0.5})
    a, b = simulate(c), simulate(c)
    for v in REQUIRED:
        np.testing.assert_array_equal(a[v].values, b[v].values)


def test_failure_keeps_what_was_computed(monkeypatch):
    real = ivp_scipy.rhs_python

    def poisoned(t, y, d):
        out = real(t, y, d)
        return out * np.nan if t > 1.3 else out

    monkeypatch.setattr(ivp_scipy, "rhs_python", poisoned)
    ds = simulate(cfg(**{"solver.duration": 3.0, "solver.sample_rate": 50.0}), solver=Scipy(compiled_rhs=False))
    assert ds.attrs["status"] == -1 and ds.attrs["result"] == "nonfinite_state"
    assert "t = 1.3" in ds.attrs["message"]
    assert ds.time.values[-1] == pytest.approx(1.3, abs=0.02 + 1e-9)  # last sample before the failure
    assert np.all(np.isfinite(ds.q.values))


def test_interrupt_keeps_finished_chunks_scipy(monkeypatch):
    real = ivp_scipy.rhs_numba

    def interrupted(t, y, d):
        if t > 2.5:
            raise KeyboardInterrupt
        return real(t, y, d)

    monkeypatch.setattr(ivp_scipy, "rhs_numba", interrupted)
    ds = simulate(cfg(**{"solver.duration": 5.0, "solver.sample_rate": 10.0}), solver="scipy")
    assert ds.attrs["status"] == -2
    assert ds.time.values[-1] == pytest.approx(2.0)  # chunks of 1 s: [0, 2] finished


def test_interrupt_keeps_finished_chunks_compiled(monkeypatch):
    real = dopri5.run_chunk_rk45
    calls = []

    def interrupted(*args):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*args)

    monkeypatch.setitem(dopri5.RUNNERS, dopri5.RK45, interrupted)
    ds = simulate(cfg(**{"solver.duration": 5.0, "solver.sample_rate": 10.0}))
    assert ds.attrs["status"] == -2
    assert ds.time.values[-1] == pytest.approx(2.0)


def test_compiled_failure_reports_and_keeps_finite_samples():
    # a lateral speed of 1e200 m/s: the quadratic drag overflows to inf at once
    c = cfg(**{"solver.duration": 2.0, "solver.sample_rate": 100.0})
    m = assemble(c)
    y0 = initial_state(m)
    y0[m.layout.nq + m.layout.beta.start] = 1e200
    ds = simulate(c, y0=y0)
    assert ds.attrs["status"] == -1 and ds.attrs["result"] == "nonfinite_state"
    assert ds.attrs["message"].startswith("solver failed at t = ")
    assert ds.sizes["time"] >= 1 and np.all(np.isfinite(ds.q.values))


def test_mode_count_convergence_smoke():
    # unbalance forcing, no contact, 3 s: mode 3 is excited by 1/3 of the force at ~1/81 of
    # the dynamic flexibility, so it changes the mid-span deflection by well under 1 %;
    # 2 % allows for the transient
    out = []
    for n in (1, 3):
        ds = simulate(cfg(**{"model.lateral_modes": n, "solver.duration": 3.0, "model.kind": "axial-lateral"}))
        out.append(ds.radial_deflection.values.max())
    assert out[1] == pytest.approx(out[0], rel=0.02)


def test_bad_initial_state():
    with pytest.raises(ValueError, match="shape"):
        simulate(cfg(), y0=np.zeros(3))


def test_invalid_solver():
    with pytest.raises(ValueError, match="solver"):
        simulate(cfg(), solver="nope")
    with pytest.raises(TypeError):
        simulate(cfg(), solver=42)


def test_the_deprecated_aliases_are_gone():
    """``path=`` and ``compiled=`` were removed (issue 21): a TypeError names the keyword."""
    for kw in ({"path": "compiled"}, {"compiled": True}):
        with pytest.raises(TypeError, match=next(iter(kw))):
            simulate(cfg(), **kw)


def test_config_error_is_valueerror():
    with pytest.raises(ConfigError):
        cfg(**{"contact.clearance": -1.0})


def test_step_budget_stops_a_runaway_case():
    # the budget is max(1000, rate * duration) steps: 1000 cannot cover 20 s of the preset,
    # which takes 974 accepted + 356 rejected steps: the run must stop with status -1 and
    # say why, keeping its samples
    ds = simulate(cfg(**{"solver.duration": 20.0, "solver.max_steps_per_second": 1.0}))
    assert ds.attrs["status"] == -1 and ds.attrs["result"] == "step_budget_spent"
    assert "step budget of 1e+03 steps" in ds.attrs["message"]
    assert np.all(np.isfinite(ds.q.values))


def test_result_file_is_readable_by_others(tmp_path):
    import os
    import stat

    p = write_netcdf(simulate(cfg(**{"solver.duration": 0.1})), tmp_path / "r.nc")
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(os.stat(p).st_mode) == 0o666 & ~umask
