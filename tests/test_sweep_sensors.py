"""Sensors in the configuration (``sensors.positions``): every run records them, a sweep stores what each saw.

The per-case record (:func:`drillvib.analysis.tool_logs.tool_metrics`) is checked
by hand on a synthetic signal, and on a sweep against the logs of the same run
made on its own (the same configuration gives the same numbers to the bit).
"""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

import drillvib as dv
import drillvib.sweep as sw
from drillvib.analysis.tool_logs import tool_metrics
from drillvib.config.fields import ConfigError

pytestmark = pytest.mark.system


def test_tool_metrics_by_hand():
    t = np.arange(0.0, 10.0, 0.01)
    a = np.zeros_like(t)
    a[100:103] = [12.0, 30.0, 12.0]  # one shock peaking at 30 g: level 2 (25 <= 30 < 50)
    a[500] = 60.0  # one shock of level 3
    a[800] = 11.0  # one of level 1
    ds = xr.Dataset(
        {"sensor_acc_lateral_g": (("time", "sensor"), a[:, None]),
         "sensor_rotation_speed": (("time", "sensor"), np.full((t.size, 1), 5.0))},
        coords={"time": t, "sensor": ["mwd"]},
    )  # fmt: skip
    m = tool_metrics(ds)
    assert m["sensor_mwd_lateral_peak_g"] == 60.0 and m["sensor_mwd_severity_level"] == 3.0
    # levels at 10, 25, 50 g: shocks reaching level >= 1: 3; >= 2: 2; >= 3: 1
    assert [m[f"sensor_mwd_shocks_level_{k}"] for k in (1, 2, 3)] == [3.0, 2.0, 1.0]
    assert m["sensor_mwd_lateral_rms_g"] == pytest.approx(np.sqrt(np.mean(a**2)), rel=1e-15)
    later = tool_metrics(ds, discard=6.0)  # only the 11 g shock at 8 s is left
    assert later["sensor_mwd_lateral_peak_g"] == 11.0 and later["sensor_mwd_shocks_level_1"] == 1.0
    assert tool_metrics(ds.drop_vars("sensor_acc_lateral_g")) == {}


def test_configured_sensors_are_recorded_and_swept(tmp_path):
    cfg = dv.override(dv.preset("paper"), {"solver.duration": 3.0, "sensors.positions": "10 m,2 in,0,mid; 15 m,2 in"})
    ds = dv.simulate(dv.override(cfg, {"operation.rotary_speed": 8.0}))
    assert list(ds["sensor"].values) == ["mid", "s2"] and ds["sensor_acc_lateral_g"].attrs["units"] == "g"
    sweep = sw.define(cfg, {"operation.rotary_speed": [5.0, 8.0]})
    sw.run(sweep, tmp_path / "sw", workers=0)
    summary = sw.summarize(tmp_path / "sw")
    own = tool_metrics(ds)
    for name, value in own.items():  # the case at 8 rad/s: the same run, so the same numbers to the bit
        assert summary[name].sel({"operation.rotary_speed": 8.0}).item() == value, name
    with pytest.raises(ConfigError, match="two sensors named"):
        dv.override(cfg, {"sensors.positions": "10 m,2 in,0,a; 12 m,2 in,0,a"})
    with pytest.raises(ConfigError, match="DISTANCE,RADIUS"):
        dv.override(cfg, {"sensors.positions": "10 m"})


@pytest.mark.parametrize(
    "spec, words", [("500 m,2 in", "outside the lateral model"), ("10 m,0.5 m", "outside its component")]
)
def test_a_sensor_the_model_cannot_carry_is_refused_before_the_run(spec, words, capsys):
    from drillvib.cli.main import main

    assert main(["run", "-T", "1", "-q", "--set", f"sensors.positions={spec}"]) == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1 and "internal error" not in err
