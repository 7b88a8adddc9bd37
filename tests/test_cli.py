"""The command line end to end (short durations)."""

import json
import subprocess
import sys

import pytest

from drillvib.cli.main import main
from drillvib.results.dataset import read_netcdf


def run(capsys, *args):
    rc = main(list(args))
    out, err = capsys.readouterr()
    return rc, out, err


def test_modes_json_has_the_anchors(capsys):
    rc, out, _ = run(capsys, "modes", "--preset", "paper", "--json")
    assert rc == 0
    d = json.loads(out)
    for k in (
        "lateral_natural_frequency_rad_s",
        "axial_natural_frequency_rad_s",
        "torsional_natural_frequency_rad_s",
        "buckling_load_n",
        "critical_whirl_speed_rad_s",
        "parametric_resonance_speed_rad_s",
    ):
        assert k in d
    assert set(d["parametric_resonance_speed_rad_s"]) == {"1", "2", "3"}
    # issue 2 done-when: within 0.1 % of the paper's 5.725 and 3.817 rad/s
    assert abs(d["lateral_natural_frequency_rad_s"] / 5.725 - 1) < 1e-3
    assert abs(d["parametric_resonance_speed_rad_s"]["3"] / 3.817 - 1) < 1e-3


@pytest.mark.parametrize("model", ["coupled", "axial-lateral"])
@pytest.mark.parametrize("omega", ["4.8", "5.725", "8"])
def test_run_both_models_at_the_paper_speeds(capsys, tmp_path, model, omega):
    nc, png = tmp_path / "run.nc", tmp_path / "run.png"
    rc, out, _ = run(
        capsys, "run", "--preset", "paper", "--model", model, "--omega", omega, "--duration", "1",
        "--output", str(nc), "--plot", str(png), "--json",
    )  # fmt: skip
    assert rc == 0
    s = json.loads(out)
    assert s["status"] == 0 and s["model"] == model
    ds = read_netcdf(nc)
    assert ds.attrs["model_kind"] == model
    assert ds.attrs["rotary_speed"] == pytest.approx(float(omega))
    assert png.stat().st_size > 10_000


def test_run_with_units_and_set(capsys):
    rc, out, _ = run(
        capsys, "run", "--omega", "55 rpm", "--duration", "0.5", "--set", "contact.friction_coefficient=0.2", "--json"
    )
    assert rc == 0
    assert json.loads(out)["rotary_speed_rad_s"] == pytest.approx(55 * 2 * 3.141592653589793 / 60, rel=1e-12)


def test_config_show_and_validate(capsys, tmp_path):
    rc, out, _ = run(capsys, "config", "show", "--preset", "paper")
    assert rc == 0 and "[contact]" in out and "# [m]" in out
    p = tmp_path / "c.toml"
    p.write_text(out)
    rc, out, _ = run(capsys, "config", "validate", str(p))
    assert rc == 0 and "valid" in out


@pytest.mark.parametrize(
    "args,needle",
    [
        (["run", "--omega", "abc"], "operation.rotary_speed"),
        (["run", "--model", "both"], "model.kind"),
        (["run", "--set", "contact.clearence=0.1"], "contact.clearence"),
        (["run", "--set", "contact.clearance=-1"], "contact.clearance"),
        (["run", "--set", "wob.static=-1e6"], "buckling"),
        (["run", "--set", "string.sections.0.inner_diameter=0.3"], "inner_diameter"),
        (["run", "--duration", "5 kg"], "solver.duration"),
        (["run", "--preset", "nope"], "nope"),
        (["run", "--config", "/no/such.toml"], "such.toml"),
        (["run", "--output", "/no/such/dir/x.nc"], "/no/such/dir"),
        (["config", "validate", "/no/such.toml"], "such.toml"),
        (["bogus"], "bogus"),
        (["run", "--bogus"], "bogus"),
    ],
)
def test_bad_input_one_line_exit_2(capsys, args, needle):
    rc, out, err = run(capsys, *args)
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith("drillvib: error:")
    assert needle in err
    assert "Traceback" not in err


def test_bad_config_file(capsys, tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('[contact]\nclearance = "8 kg"\n')
    rc, _, err = run(capsys, "config", "validate", str(p))
    assert rc == 2 and "contact.clearance" in err and err.count("\n") == 1
    p.write_text("[contact\n")
    rc, _, err = run(capsys, "config", "validate", str(p))
    assert rc == 2 and err.count("\n") == 1


def test_console_script_exit_status():
    # the installed entry point, as a user runs it
    r = subprocess.run([sys.executable, "-m", "drillvib", "run", "--omega", "nan"], capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr


def test_the_cli_draws_with_agg_unless_told_otherwise():
    # figures go to files: the CLI picks Agg before pyplot is imported; the library never does
    import os

    code = "from drillvib.cli import main; main(['config', 'show']); import matplotlib; print(matplotlib.get_backend())"
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert r.stdout.strip().splitlines()[-1].lower() == "agg"  # (a user's MPLBACKEND is kept: setdefault)


@pytest.mark.parametrize("flag", ["--solver"])
def test_run_on_the_scipy_reference(capsys, flag):
    rc, out, _ = run(capsys, "run", "--duration", "0.2", flag, "scipy", "--json")
    assert rc == 0 and json.loads(out)["status"] == 0


def test_a_method_the_compiled_path_lacks_names_the_option(capsys):
    rc, _, err = run(capsys, "run", "--duration", "0.2", "--set", "solver.method=LSODA")
    assert rc == 2 and "--solver scipy" in err and err.count("\n") == 1
    rc, out, _ = run(capsys, "run", "--duration", "0.2", "--set", "solver.method=LSODA", "--solver", "scipy", "--json")
    assert rc == 0 and json.loads(out)["status"] == 0
