"""Every plot kind draws without error (a short real run and synthetic data), and the
``metrics`` and ``plot`` commands end to end."""

from __future__ import annotations

import json

import matplotlib.pyplot as plt
import numpy as np
import pytest

from drillvib.plotting import figures as plots
from drillvib.cli.main import main
from drillvib.results.dataset import write_netcdf
from test_metrics import IMPACTS, circular_orbit, synthetic_run

RUN_KINDS = [k for k in plots.KINDS if k != "bifurcation"]
MIN_PNG = 10_000  # bytes: a blank 1000x500 figure is ~5 kB; drawn panels make it larger


@pytest.fixture(scope="module")
def real_run():
    from drillvib.simulate import simulate
    from helpers import cfg

    return simulate(cfg(**{"solver.duration": 2.0}))


@pytest.fixture(scope="module")
def synthetic():
    t = np.arange(0.0, 10.0, 1 / 200)
    return synthetic_run(t, **circular_orbit(t, 0.048, 5.0), bit_speed=5.0 + np.sin(t), impacts=IMPACTS)


@pytest.fixture(scope="module")
def run_file(tmp_path_factory, real_run):
    p = tmp_path_factory.mktemp("post") / "run.nc"
    write_netcdf(real_run, p)
    return p


@pytest.mark.parametrize("kind", RUN_KINDS)
def test_each_kind_of_a_real_run(tmp_path, real_run, kind):
    out = tmp_path / f"{kind}.png"
    assert plots.plot(real_run, kind, out) is None
    assert out.stat().st_size > MIN_PNG


@pytest.mark.parametrize("kind", RUN_KINDS)
def test_each_kind_of_synthetic_data_returns_a_figure(synthetic, kind):
    fig = plots.plot(synthetic, kind)
    assert len(fig.axes) >= 1
    # readable at a glance: every data panel is labelled (shared time axes label the bottom panel only)
    # and every label carries its unit in [brackets]
    assert all("[" in (ax.get_ylabel() or ax.get_xlabel()) for ax in fig.axes if ax.has_data())
    assert any("[" in ax.get_xlabel() for ax in fig.axes)
    plt.close(fig)


def test_bifurcation_plot_and_kind_errors(tmp_path, real_run):
    from drillvib.config.toml import override, preset
    from drillvib.analysis.diagnostics import bifurcation_diagram

    cfg = override(preset("paper"), {"model.kind": "axial-lateral"})
    bd = bifurcation_diagram(cfg, [4.0, 5.0], duration=6.0, discard=2.0)
    out = tmp_path / "bif.png"
    plots.plot(bd, "bifurcation", out)
    assert out.stat().st_size > MIN_PNG
    with pytest.raises(ValueError, match="unknown"):
        plots.plot(real_run, "campbell")
    with pytest.raises(ValueError, match="bifurcation"):
        plots.plot(real_run, "bifurcation")
    with pytest.raises(ValueError, match="over time"):
        plots.plot(bd, "orbit")


def test_plot_run_keeps_working(tmp_path, real_run):
    out = tmp_path / "overview.png"
    plots.plot_run(real_run, out, title="custom")
    assert out.stat().st_size > MIN_PNG


# ---------------------------------------------------------------- CLI end to end


def run(capsys, *args):
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return rc, out, err


def test_cli_metrics_json_and_table(capsys, run_file):
    rc, out, _ = run(capsys, "metrics", run_file, "--json")
    assert rc == 0
    m = json.loads(out)  # NaN printed as null, so strict JSON
    assert m["window_duration_s"] == pytest.approx(2.0)
    assert m["impact_peak_force_mean_n"] is None or m["impact_count"] > 0
    rc, out, _ = run(capsys, "metrics", run_file, "--discard", "1", "--stick-threshold", "0.5")
    assert rc == 0 and "max_radial_deflection_m" in out and "rad/s" in out


def test_cli_plot_writes_the_figure(capsys, run_file, tmp_path):
    out = tmp_path / "orbit.png"
    rc, text, _ = run(capsys, "plot", run_file, "--kind", "orbit", "--output", out)
    assert rc == 0 and out.stat().st_size > MIN_PNG and str(out) in text
    rc, text, _ = run(capsys, "plot", run_file, "--kind", "spectrum")  # default name beside the input
    assert rc == 0 and run_file.with_suffix(".spectrum.png").exists()


@pytest.mark.parametrize(
    "args,needle",
    [
        (["metrics", "missing.nc"], "no such file"),
        (["plot", "missing.nc", "--kind", "orbit"], "no such file"),
        (["plot", "{run}", "--kind", "campbell"], "unknown"),
        (["plot", "{run}", "--kind", "bifurcation"], "bifurcation"),
        (["plot", "{run}", "--kind", "orbit", "--output", "/no/such/folder/x.png"], "does not exist"),
        (["metrics", "{text}"], "not a netCDF"),
        (["metrics", "{run}", "--discard", "99"], "discard"),
    ],
)
def test_cli_bad_input_is_one_line_and_status_2(capsys, run_file, tmp_path, args, needle):
    text = tmp_path / "notes.nc"
    text.write_text("not a netCDF file\n")
    args = [a.format(run=run_file, text=text) for a in args]
    rc, _, err = run(capsys, *args)
    assert rc == 2
    assert err.count("\n") == 1 and needle in err


def test_cli_rejects_a_foreign_netcdf(capsys, tmp_path):
    import xarray as xr

    p = tmp_path / "foreign.nc"
    xr.Dataset({"a": ("t", np.arange(3.0))}, attrs={"title": "someone else's"}).to_netcdf(p, engine="h5netcdf")
    rc, _, err = run(capsys, "metrics", p)
    assert rc == 2 and "not a drillvib result" in err


def test_campbell_and_stability_chart_plots(tmp_path, capsys):
    # produced without error from the linear analysis, and through the CLI's --plot
    from drillvib.cli.main import main

    p = tmp_path / "campbell.png"
    rc = main(["stability", "--bit-factor", "3", "--range", "3", "5", "--plot", str(p), "--json"])
    capsys.readouterr()
    assert rc == 0
    assert p.stat().st_size > 10_000
    assert (tmp_path / "campbell-chart.png").stat().st_size > 10_000
    rc = main(["stability", "--plot", str(tmp_path / "no" / "such.png")])
    _, err = capsys.readouterr()
    assert rc == 2 and err.count("\n") == 1
