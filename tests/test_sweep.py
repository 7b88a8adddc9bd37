"""Sweeps: range parsing, the grid, executors (local processes, Dask), resume after SIGKILL,
failing cases, changed configs, the summary Dataset and its netCDF round trip, the CLI.

Short runs (0.5 to 2 s simulated, a few dozen cases at most).  Every comparison of results
is exact: a case is deterministic (same config, same compiled code, same machine), so
whichever executor ran it and however often it was resumed, its arrays must be equal to
the bit.  The one thing left out is ``wall_time_s``, a timing.
"""

from __future__ import annotations

import collections
import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from decimal import Decimal

import numpy as np
import pytest
import xarray as xr

import drillvib.sweep as S
from drillvib.config.schema import ConfigError
from drillvib.config.toml import dumps, override, preset
from drillvib.plotting.sweep import plot_all
from drillvib.results.dataset import read_netcdf
from drillvib.sweep import case as sweep_case
from drillvib.sweep import provenance


def _base(**extra):
    return override(preset("paper"), {"solver.duration": 0.5, "solver.sample_rate": 100.0, **extra})


def _no_timing(ds: xr.Dataset) -> xr.Dataset:
    ds = ds.copy()
    ds.attrs.pop("wall_time_s", None)
    return ds.drop_vars(["wall_time_s"], errors="ignore")


def _assert_same_results(a, b) -> None:
    """Two sweep folders hold the same cases, to the bit (timings aside); no case files for
    cases that kept their metrics only (both folders then have none)."""
    fa, fb = sorted(os.listdir(a / "cases")), sorted(os.listdir(b / "cases"))
    assert fa == fb and all(f.endswith(".nc") for f in fa)
    for f in fa:
        xr.testing.assert_identical(_no_timing(read_netcdf(a / "cases" / f)), _no_timing(read_netcdf(b / "cases" / f)))
    xr.testing.assert_identical(_no_timing(read_netcdf(a / "summary.nc")), _no_timing(read_netcdf(b / "summary.nc")))


def _index_lines(folder) -> list[dict]:
    return [json.loads(line) for line in (folder / "index.jsonl").read_text().splitlines()]


def _case_files(folder) -> list[str]:
    return sorted(f for f in os.listdir(folder / "cases") if f.endswith(".nc"))


#: what a case keeps: every guarantee (identical results whatever ran them, resume after
#: SIGKILL, failure isolation) is tested for both
KEEPS = pytest.mark.parametrize("keep", ["dataset", "metrics"])


# --------------------------------------------------------------------------- values and grid


def test_range_start_included_stop_included_when_on_the_grid():
    v = S.parse_values("3:9:0.05")
    assert len(v) == 121 and v[0] == 3.0 and v[-1] == 9.0
    # each value is the double nearest to its decimal, not an accumulated sum
    assert v == [float(Decimal(3) + i * Decimal("0.05")) for i in range(121)]
    assert v[1] == 3.05 and v[3] == 3.15  # 3 + 3*0.05 in binary would be 3.1500000000000004
    assert S.parse_values("3:9:0.5") == [3.0 + 0.5 * i for i in range(13)]
    assert S.parse_values("3:9:0.7")[-1] == 8.6  # 9 is not on the grid: the last point below it
    assert S.parse_values("9:3:-3") == [9.0, 6.0, 3.0]
    assert S.parse_values("5:5:1") == [5.0]
    assert S.parse_values("30:90:30 rpm") == ["30 rpm", "60 rpm", "90 rpm"]
    assert S.parse_values("-2e5:-1e5:5e4") == [-2e5, -1.5e5, -1e5]


def test_lists_and_single_values():
    assert S.parse_values("4.8, 5.725, 8") == [4.8, 5.725, 8]
    assert S.parse_values("coupled,axial-lateral") == ["coupled", "axial-lateral"]
    assert S.parse_values("8 in, 9 in") == ["8 in", "9 in"]
    assert S.parse_values("true") == [True]
    assert S.parse_values("5") == [5]


@pytest.mark.parametrize("bad", ["3:9:0", "3:9:-1", "9:3:1", "", "  ", "3:9", "1,,2", "0:1e9:1e-3"])
def test_bad_ranges_are_config_errors(bad):
    with pytest.raises(ConfigError):
        S.parse_values(bad)


def test_cartesian_grid_with_both_models_and_units():
    sw = S.define(_base(), {"model.kind": "both", "operation.rotary_speed": "30:60:30 rpm", "wob.static": [-1e5, -8e4]})
    assert sw.dims == ("model.kind", "operation.rotary_speed", "wob.static")
    assert sw.shape == (2, 2, 2) and sw.size == 8
    ax = sw.axes[1]
    # 30 rpm = pi rad/s; pint multiplies by its own 2 pi / 60, so allow a few ulps (rel 1e-15 ~ 4.5 ulp)
    assert ax.unit == "rad/s" and ax.coords == pytest.approx((np.pi, 2 * np.pi), rel=1e-15)
    assert len({c.key for c in sw.cases}) == 8
    c = sw.cases[3]  # C order: the last axis varies fastest
    assert c.index == (0, 1, 1)
    assert c.config.model.kind == sw.axes[0].coords[0]
    assert c.config.operation.rotary_speed == ax.coords[1] and c.config.wob.static == -8e4
    assert c.key == S.case_key(c.toml, sw.version)


def test_bad_axes_are_named():
    with pytest.raises(ConfigError, match="did you mean 'wob.static'"):
        S.define(_base(), {"wob.statik": "1,2"})
    with pytest.raises(ConfigError, match=r"wob.static = -1000000000.0:.*buckling"):
        S.define(_base(), {"wob.static": [-1e5, -1e9]})
    with pytest.raises(ConfigError, match="appears twice"):
        S.define(_base(), {"operation.rotary_speed": "5, 5.0"})
    with pytest.raises(ConfigError, match="model.kind"):
        S.define(_base(), {"model.kind": "coupled,neither"})


# --------------------------------------------------------------------------- executors


@KEEPS
def test_local_processes_and_dask_localcluster_give_identical_results(tmp_path, keep):
    from distributed import Client, LocalCluster

    # contact from the start (x0 beyond the clearance) and free whirl, both models
    sw = S.define(
        _base(),
        {"model.kind": "both", "operation.rotary_speed": "4.8, 6.5", "initial.lateral_displacement": [1e-3, 0.06]},
    )
    local = S.run(sw, tmp_path / "local", workers=2, progress=False, keep=keep)
    assert local.executor == "local processes (2)" and local.n_run == 8 and not local.failures
    assert np.nanmax(local.summary["impacts"].values) > 0  # impact tables are compared too
    assert len(_case_files(tmp_path / "local")) == (8 if keep == "dataset" else 0)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            # driver-side writing: the Datasets (metrics only: the metrics) travel back through Dask
            dask = S.run(sw, tmp_path / "dask", scheduler=client, write_on="driver", progress=False, keep=keep)
    assert dask.executor.startswith("dask") and dask.n_run == 8
    _assert_same_results(tmp_path / "local", tmp_path / "dask")
    serial = S.run(sw, tmp_path / "serial", workers=0, progress=False, keep=keep)
    assert serial.executor == "in-process (serial)"
    _assert_same_results(tmp_path / "local", tmp_path / "serial")
    # local processes shared by two runs: started once, the same results
    psutil = pytest.importorskip("psutil")
    with S.LocalPool(2) as pool:
        first = S.run(sw, tmp_path / "shared", scheduler=pool, progress=False, keep=keep)
        workers = {p.pid for p in psutil.Process().children()}
        second = S.run(sw, tmp_path / "shared2", scheduler=pool, progress=False, keep=keep)
        assert {p.pid for p in psutil.Process().children()} == workers and len(workers) >= 2
        with pytest.raises(S.SweepError, match="LocalPool has its own workers"):
            S.run(sw, tmp_path / "x", scheduler=pool, workers=2)
    assert first.executor == second.executor == "local processes (2, shared)" and second.n_run == 8
    _assert_same_results(tmp_path / "local", tmp_path / "shared")
    _assert_same_results(tmp_path / "local", tmp_path / "shared2")
    if keep == "metrics":  # the summary of the metrics is the summary of the datasets, to the bit
        S.run(sw, tmp_path / "full", workers=0, progress=False, keep="dataset")
        xr.testing.assert_identical(
            _no_timing(read_netcdf(tmp_path / "full" / "summary.nc")),
            _no_timing(read_netcdf(tmp_path / "local" / "summary.nc")),
        )
        recs = _index_lines(tmp_path / "local")
        assert {r["kept"] for r in recs} == {"metrics"} and {r["file"] for r in recs} == {None}


# --------------------------------------------------------------------------- resume after SIGKILL

KILL_BASE = {"solver.duration": 2.0, "solver.sample_rate": 100.0, "model.kind": "axial-lateral"}
KILL_AXES = {"operation.rotary_speed": "3:9:0.2"}  # 31 cases
CHILD = f"""
import sys
from drillvib.config.toml import dumps, override, preset
from drillvib.sweep import define, run
sw = define(override(preset("paper"), {KILL_BASE!r}), {KILL_AXES!r})
run(sw, sys.argv[1], workers=1, progress=False, keep=sys.argv[2])
"""


def _kill_sweep():
    return S.define(override(preset("paper"), KILL_BASE), KILL_AXES)


@KEEPS
def test_resume_after_sigkill_loses_duplicates_and_corrupts_nothing(tmp_path, keep):
    psutil = pytest.importorskip("psutil")  # comes with distributed

    folder = tmp_path / "killed"
    sw = _kill_sweep()
    n = sw.size
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(folder), keep], start_new_session=True)
    index = folder / "index.jsonl"
    try:
        deadline = time.monotonic() + 60
        children: list = []
        while time.monotonic() < deadline and proc.poll() is None:
            with contextlib.suppress(psutil.Error):
                children = psutil.Process(proc.pid).children(recursive=True) or children
            if index.exists() and index.read_bytes().count(b"\n") >= 3:
                break
            time.sleep(0.01)
        proc.send_signal(signal.SIGKILL)
        assert proc.wait(10) == -signal.SIGKILL  # killed, not finished
        lines_at_kill = index.read_bytes().count(b"\n")
        assert 3 <= lines_at_kill < n
        assert children  # the worker process that is left orphaned
        # the orphaned worker notices its driver is gone and exits (watchdog: 0.5 s + its case)
        _, alive = psutil.wait_procs(children, timeout=20)
        assert not alive
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # the group this test started; nothing if all gone

    # what SIGKILL can leave, made certain: the last index line missing (killed between the
    # file and its line; with metrics only, killed before the line), a torn line, and a
    # temporary file of an unfinished atomic write
    raw = index.read_bytes().splitlines(keepends=True)
    lost = json.loads(raw[-1])
    index.write_bytes(b"".join(raw[:-1]) + b'{"key":"0123abc","outc')
    (folder / "cases" / "0123abc.nc.x1y2.tmp").write_bytes(b"\x89HDF partial")
    if keep == "dataset":
        lost_mtime = (folder / "cases" / f"{lost['key']}.nc").stat().st_mtime_ns
        finished = {f[:-3] for f in _case_files(folder)}
    else:  # no files: the index lines are the truth
        assert _case_files(folder) == []
        finished = {json.loads(line)["key"] for line in raw[:-1]}

    ran = []
    res = S.run(sw, folder, workers=0, progress=False, on_case=ran.append, keep=keep)
    assert res.n_skipped == len(finished) and res.n_run == n - len(finished) == len(ran)
    assert not {r["key"] for r in ran} & finished  # finished cases were not run again

    recs = _index_lines(folder)  # every line parses: the torn one was cut
    counts = collections.Counter(r["key"] for r in recs)
    assert set(counts) == {c.key for c in sw.cases} and set(counts.values()) == {1}  # none lost, none twice
    rec = next(r for r in recs if r["key"] == lost["key"])
    if keep == "dataset":
        assert rec["recovered"] and rec["metrics"] == lost["metrics"]  # rebuilt from its file, not rerun
        assert (folder / "cases" / f"{lost['key']}.nc").stat().st_mtime_ns == lost_mtime
        assert _case_files(folder) == sorted(f"{c.key}.nc" for c in sw.cases)
    else:  # no file: run again, the same metrics (its integration's wall_time_s aside, a timing)
        assert lost["key"] in {r["key"] for r in ran} and "recovered" not in rec
        lost["metrics"].pop("wall_time_s")
        assert {k: v for k, v in rec["metrics"].items() if k != "wall_time_s"} == lost["metrics"]
    assert all(f.endswith(".nc") for f in os.listdir(folder / "cases"))  # no .tmp left

    clean = S.run(sw, tmp_path / "clean", workers=0, progress=False, keep=keep)
    assert clean.n_run == n
    _assert_same_results(folder, tmp_path / "clean")  # every file opens and equals a clean run


# --------------------------------------------------------------------------- failures


@KEEPS
@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # the 1e150 m case, on purpose
def test_failing_cases_are_recorded_and_the_sweep_goes_on(tmp_path, monkeypatch, keep):
    real = sweep_case.simulate

    def flaky(cfg, **kw):
        if cfg.operation.rotary_speed == 7.0:
            raise RuntimeError("disk on fire")
        return real(cfg, **kw)

    monkeypatch.setattr(sweep_case, "simulate", flaky)  # workers=0: the cases run in this process
    sw = S.define(
        _base(),
        {
            "operation.rotary_speed": "5, 7",
            "solver.method": "RK45, Radau",  # Radau: simulate raises (the compiled path has none)
            "initial.lateral_displacement": [1e-3, 1e150],  # 1e150 m: the solver fails at t = 0
        },
    )
    res = S.run(sw, tmp_path / "f", workers=0, progress=False, keep=keep)
    out = res.summary["outcome"]
    assert len(_case_files(tmp_path / "f")) == (2 if keep == "dataset" else 0)  # finished and failed
    assert res.n_run == 8 and res.n_failed == 1 and res.n_errors == 6
    pick = {"operation.rotary_speed": 5.0, "solver.method": "RK45"}
    assert out.sel({**pick, "initial.lateral_displacement": 1e-3}).item() == "finished"
    failed = res.summary.sel({**pick, "initial.lateral_displacement": 1e150})
    assert failed["outcome"].item() == "failed" and failed["status"].item() == -1
    assert failed["message"].item().startswith("solver failed at t = 0")
    radau = res.summary.sel({"operation.rotary_speed": 5.0, "solver.method": "Radau"})
    assert set(radau["outcome"].values) == {"error"} and "compiled path" in radau["message"].values[0]
    assert set(res.summary.sel({"operation.rotary_speed": 7.0})["message"].values.ravel()) == {
        "RuntimeError: disk on fire"
    }
    assert np.isnan(radau["impacts"].values).all()  # no result: NaN, not 0
    err = next(r for r in _index_lines(tmp_path / "f") if r["outcome"] == "error")
    assert "Traceback" in err["traceback"] and S.case_key(err["config_toml"], sw.version) == err["key"]

    # resume: the 6 errors are tried again, the solver failure (deterministic) is not
    monkeypatch.setattr(sweep_case, "simulate", real)
    again = S.run(sw, tmp_path / "f", workers=0, progress=False, keep=keep)
    assert again.n_run == 6 and again.n_skipped == 2  # the 6 errors again, not the 2 that ended
    assert again.n_errors == 4 and again.n_failed == 2  # 7 rad/s with RK45 now runs (and 1e150 fails)


# --------------------------------------------------------------------------- what a case keeps


def test_keep_per_case_and_asking_more_later(tmp_path):
    """A function of the case picks what it keeps; a later run that asks a dataset a case did
    not keep runs that case again (and only it); one that asks less runs nothing."""
    sw = S.define(_base(), {"model.kind": "both", "operation.rotary_speed": "5, 6"})
    folder = tmp_path / "k"
    res = S.run(
        sw, folder, workers=0, progress=False, keep=lambda c: "dataset" if c.coords[S.SPEED] == 5.0 else "metrics"
    )
    assert res.n_run == 4 and len(_case_files(folder)) == 2
    ds = res.dataset({S.MODEL: "coupled", S.SPEED: 5.0})
    assert ds.attrs["rotary_speed"] == 5.0 and ds.attrs["model_kind"] == "coupled"
    with pytest.raises(S.SweepError, match="kept its metrics only"):
        res.dataset({S.MODEL: "coupled", S.SPEED: 6.0})
    with pytest.raises(S.SweepError, match="missing: operation.rotary_speed"):
        res.dataset({S.MODEL: "coupled"})
    with pytest.raises(S.SweepError, match="recompute needs the case files"):
        S.summarize(folder, recompute=True)
    assert S.run(sw, folder, workers=0, progress=False, keep="metrics").n_run == 0  # less: nothing to run
    more = S.run(sw, folder, workers=0, progress=False, keep="dataset")
    assert more.n_run == 2 and more.n_skipped == 2 and len(_case_files(folder)) == 4
    xr.testing.assert_identical(_no_timing(more.summary), _no_timing(res.summary))  # same numbers, every file now
    assert more.dataset({S.MODEL: "axial-lateral", S.SPEED: 6.0}).attrs["rotary_speed"] == 6.0
    with pytest.raises(S.SweepError, match="keep = 'everything'"):
        S.run(sw, folder, workers=0, keep="everything")
    with pytest.raises(S.SweepError, match="keep"):
        S.run(S.define(_base(), {"operation.rotary_speed": "7"}), tmp_path / "k2", workers=0, keep=lambda c: "all")


def test_a_ctrl_c_that_python_lost_still_stops_the_sweep(tmp_path):
    """A SIGINT whose KeyboardInterrupt is swallowed (as in a finalizer: CPython prints
    "Exception ignored" and goes on) stops the sweep after the case it arrived in; the
    finished case is kept and the next run resumes from it."""
    sw = S.define(_base(), {"operation.rotary_speed": "5, 6, 7"})
    swallowed = []

    def ctrl_c_lost(rec):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)  # the handler runs here
        except KeyboardInterrupt:
            swallowed.append(rec["key"])

    with pytest.raises(KeyboardInterrupt):
        S.run(sw, tmp_path / "i", workers=0, progress=False, keep="metrics", on_case=ctrl_c_lost)
    assert len(swallowed) == 1 and [r["key"] for r in _index_lines(tmp_path / "i")] == swallowed
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the handler is put back
    res = S.run(sw, tmp_path / "i", workers=0, progress=False, keep="metrics")
    assert res.n_skipped == 1 and res.n_run == 2


# --------------------------------------------------------------------------- changes


def test_a_changed_config_or_version_is_detected_not_mixed(tmp_path, monkeypatch):
    folder = tmp_path / "s"
    axes = {"operation.rotary_speed": "5, 6"}
    S.run(S.define(_base(), axes), folder, workers=0, progress=False)
    with pytest.raises(S.SweepChanged, match=r"contact.friction_coefficient: 0.1 -> 0.2"):
        S.run(S.define(_base(**{"contact.friction_coefficient": 0.2}), axes), folder, workers=0)
    with pytest.raises(S.SweepChanged, match=r"axis operation.rotary_speed: 2 values 5.0..6.0 -> 3 values"):
        S.run(S.define(_base(), {"operation.rotary_speed": "5, 6, 7"}), folder, workers=0)
    with pytest.raises(S.SweepChanged, match=r"axes \['operation.rotary_speed'\] -> \['model.kind'"):
        S.run(S.define(_base(), {"model.kind": "both", **axes}), folder, workers=0)
    installed = provenance.package_version()
    monkeypatch.setattr(provenance, "package_version", lambda: "9.9")
    with pytest.raises(S.SweepChanged, match=rf"package version {re.escape(installed)} -> 9\.9"):
        S.run(S.define(_base(), axes), folder, workers=0)
    monkeypatch.undo()
    # asked for: a new folder next to it, which the same command then resumes
    changed = S.define(_base(**{"contact.friction_coefficient": 0.2}), axes)
    first = S.run(changed, folder, workers=0, if_changed="new", progress=False)
    assert first.folder == tmp_path / "s.2" and first.n_run == 2
    second = S.run(changed, folder, workers=0, if_changed="new", progress=False)
    assert second.folder == tmp_path / "s.2" and second.n_run == 0 and second.n_skipped == 2
    # same version, edited source: allowed (the key is config + version) but said
    man = json.loads((folder / "sweep.json").read_text())
    (folder / "sweep.json").write_text(json.dumps({**man, "source_fingerprint": "edited"}))
    with pytest.warns(S.SourceChangedWarning, match="source files changed"):
        assert S.run(S.define(_base(), axes), folder, workers=0, progress=False).n_run == 0
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="not a drillvib sweep folder"):
        S.run(changed, tmp_path / "other", workers=0)


# --------------------------------------------------------------------------- summary


def test_summary_dataset_round_trips_through_netcdf(tmp_path):
    sw = S.define(
        _base(**{"initial.lateral_displacement": 0.06}), {"model.kind": "both", "operation.rotary_speed": "5:6:1"}
    )
    res = S.run(sw, tmp_path / "r", workers=0, progress=False)
    on_disk = read_netcdf(tmp_path / "r" / "summary.nc")
    xr.testing.assert_identical(on_disk, res.summary)
    xr.testing.assert_identical(on_disk, S.summarize(tmp_path / "r"))
    # the index holds the same metrics as the files (recompute reads every case file)
    xr.testing.assert_identical(S.summarize(tmp_path / "r", recompute=True), on_disk)
    assert on_disk["outcome"].values.tolist() == [["finished"] * 2] * 2  # strings (object or <U: xarray's choice)
    assert on_disk["model.kind"].values.tolist() == ["coupled", "axial-lateral"]
    assert on_disk["operation.rotary_speed"].attrs["units"] == "rad/s"
    assert on_disk["impacts"].dims == ("model.kind", "operation.rotary_speed")
    # the metrics are those of metrics.summary for each case file
    one = on_disk.isel({"model.kind": 1, "operation.rotary_speed": 0})
    from drillvib.analysis.metrics import summary

    direct = summary(read_netcdf(tmp_path / "r" / "cases" / f"{one['case'].item()}.nc"))
    assert one["impacts"].item() == direct["impacts"] > 0
    assert one["peak_contact_force_n"].item() == direct["peak_contact_force_n"]
    figs = plot_all(on_disk, tmp_path / "plots")
    assert [p.name for p in figs] == ["metrics_vs_speed.png"] and figs[0].stat().st_size > 10_000
    # bifurcation diagrams: the Poincare points of each case file, one row per speed
    from drillvib.analysis.poincare import poincare_section

    bd = S.bifurcation(tmp_path / "r", on_disk)
    assert set(bd) == {"coupled", "axial-lateral"}
    sec = poincare_section(read_netcdf(tmp_path / "r" / "cases" / f"{one['case'].item()}.nc"))
    row = bd["axial-lateral"]["radial_deflection"].sel(rotary_speed=one["operation.rotary_speed"].item()).values
    np.testing.assert_array_equal(row[: sec.sizes["section"]], sec["radial_deflection"].values)


def test_contact_windows_are_runs_of_speeds_with_impacts():
    speeds = np.arange(6) * 0.5 + 4.0  # 4.0 ... 6.5
    imp = np.array([[0, 3, 5, 0, 2, 2], [0, 0, 1, np.nan, 0, 0]], dtype=float)
    ds = xr.Dataset(
        {"impacts": (("model.kind", "operation.rotary_speed"), imp)},
        coords={"model.kind": ["coupled", "axial-lateral"], "operation.rotary_speed": speeds},
    )
    assert S.contact_windows(ds) == {"coupled": [(4.5, 5.0), (6.0, 6.5)], "axial-lateral": [(5.0, 5.0)]}
    assert S.format_windows(S.contact_windows(ds)) == "coupled: 4.5-5, 6-6.5 rad/s; axial-lateral: 5 rad/s"
    grid = ds.expand_dims({"wob.static": [-1e5, -8e4]})
    with pytest.raises(ValueError, match="wob.static"):
        S.contact_windows(grid)
    assert S.contact_windows(grid.sel({"wob.static": -1e5})) == S.contact_windows(ds)


def test_heat_maps_for_two_axes(tmp_path):
    speeds, wob = [4.0, 5.0, 6.0], [-1.2e5, -1e5]
    ds = xr.Dataset(
        {
            m: (("model.kind", "operation.rotary_speed", "wob.static"), np.random.default_rng(0).random((2, 3, 2)))
            for m in ("impact_rate_per_s", "stick_slip_severity", "max_radial_deflection_m")
        },
        coords={"model.kind": ["coupled", "axial-lateral"], "operation.rotary_speed": speeds, "wob.static": wob},
    )
    figs = plot_all(ds, tmp_path / "maps")
    assert sorted(p.name for p in figs) == [
        "heatmap_impact_rate_per_s.png",
        "heatmap_max_radial_deflection_m.png",
        "heatmap_stick_slip_severity.png",
    ]


# --------------------------------------------------------------------------- CLI


@pytest.fixture
def cli(capsys):
    from drillvib.cli.main import main

    def call(*args):
        rc = main(list(args))
        out, err = capsys.readouterr()
        return rc, out, err

    return call


def test_cli_sweep_runs_resumes_and_plots(cli, tmp_path):
    args = ["sweep", "--preset", "paper", "--omega", "5:6:0.5", "--model", "both", "--duration", "0.5"]
    args += ["--set", "solver.sample_rate=100", "--output", str(tmp_path / "m"), "--workers", "0", "--json"]
    rc, out, _ = cli(*args)
    assert rc == 0
    d = json.loads(out)
    assert d["n_cases"] == 6 and d["n_run"] == 6 and set(d["contact_windows"]) == {"coupled", "axial-lateral"}
    assert (tmp_path / "m" / "plots" / "metrics_vs_speed.png").exists()
    for model in ("coupled", "axial-lateral"):
        assert (tmp_path / "m" / "plots" / f"bifurcation_{model}.png").stat().st_size > 10_000
    rc, out, _ = cli(*args)
    assert rc == 0 and json.loads(out)["n_skipped"] == 6
    # metrics only: the same summary, no case files, no bifurcation diagrams
    args[args.index(str(tmp_path / "m"))] = str(tmp_path / "k")
    rc, out, _ = cli(*args, "--keep", "metrics")
    assert rc == 0 and [os.path.basename(p) for p in json.loads(out)["figures"]] == ["metrics_vs_speed.png"]
    assert _case_files(tmp_path / "k") == []
    xr.testing.assert_identical(
        _no_timing(read_netcdf(tmp_path / "k" / "summary.nc")), _no_timing(read_netcdf(tmp_path / "m" / "summary.nc"))
    )


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--omega", "5:6:0"], "STEP must not be 0"),
        (["--axis", "wob.statik=1,2"], "did you mean 'wob.static'"),
        (["--axis", "wob.static"], "FIELD=VALUES"),
        (["--omega", "5", "--axis", "operation.rotary_speed=5,6"], "already an axis"),
        (["--scheduler", "nonsense"], "scheduler"),
        (["--model", "both", "--axis", "model.kind=coupled"], "already an axis"),
    ],
)
def test_cli_bad_input_is_one_line_and_exit_2(cli, tmp_path, extra, message):
    rc, _, err = cli("sweep", "--duration", "0.5", "--output", str(tmp_path / "x"), "--workers", "0", *extra)
    assert rc == 2 and message in err and len(err.strip().splitlines()) == 1


def test_a_start_killed_before_its_manifest_does_not_block_the_folder(tmp_path):
    folder = tmp_path / "half"
    (folder / "cases").mkdir(parents=True)
    (folder / "sweep.lock").write_text("12345")
    (folder / "base.toml").write_text("# torn")
    res = S.run(S.define(_base(), {"operation.rotary_speed": "5"}), folder, workers=0, progress=False)
    assert res.n_run == 1 and (folder / "sweep.json").exists()


def test_one_speed_figure_per_value_of_a_text_axis(tmp_path):
    ds = xr.Dataset(
        {"impacts": (("solver.method", "operation.rotary_speed"), [[0.0, 1.0], [np.nan, np.nan]])},
        coords={"solver.method": ["RK45", "Radau"], "operation.rotary_speed": [5.0, 6.0]},
        attrs={"base_config_toml": dumps(_base())},
    )
    ds["impact_rate_per_s"] = ds["impacts"] / 0.5
    figs = plot_all(ds, tmp_path)
    assert [p.name for p in figs] == ["metrics_vs_speed_method=RK45.png"]  # Radau: no result, no figure
