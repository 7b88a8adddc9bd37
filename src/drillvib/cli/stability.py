"""``drillvib stability``: parametric instability intervals, critical speeds, torsional stability.

The command is registered on the main group in :mod:`drillvib.cli.main`;
the output is :func:`drillvib.analysis.stability.stability_summary`.
"""

from __future__ import annotations

import json
from pathlib import Path

import click

from drillvib.analysis.floquet import SPEED_RANGE
from drillvib.analysis.stability import stability_inputs, stability_summary
from drillvib.cli.common import BadInput, base_config, source_options
from drillvib.config.schema import Config
from drillvib.model.assembly import assemble

__all__ = ["stability"]


def _summary(cfg: Config, bit_factor, speed_range, axial_response: bool) -> dict:
    """:func:`~drillvib.analysis.stability.stability_summary`, its input errors as one-line CLI errors."""
    try:
        n, rng = stability_inputs(cfg, bit_factor, speed_range)
    except ValueError as exc:
        raise BadInput(f"{exc} (--bit-factor N, --range LOW HIGH)") from None
    return stability_summary(cfg, n, rng, axial_response=axial_response)


@click.command("stability")
@source_options
@click.option(
    "--bit-factor",
    "-n",
    "bit_factor",
    type=int,
    default=None,
    help="bit factor n of P(t) = P0 + Pf sin(n Omega t) (default: the config's wob.bit_factor)",
)
@click.option(
    "--range",
    "speed_range",
    type=(float, float),
    default=SPEED_RANGE,
    show_default=True,
    metavar="LOW HIGH",
    help="rotary speeds searched for instability [rad/s]",
)
@click.option("--json", "as_json", is_flag=True, help="print JSON")
@click.option(
    "--plot",
    "plot_path",
    type=click.Path(path_type=Path),
    default=None,
    help="also write the Campbell diagram (PATH) and the (Omega, Pf) stability chart (PATH with -chart)",
)
@click.option(
    "--axial-response",
    is_flag=True,
    help="include the forced axial modes' strain in the parametric stiffness (full linearisation)",
)
def stability(config, preset, sets, bit_factor, speed_range, as_json, plot_path, axial_response):
    """Parametric instability intervals (Floquet), critical speeds and torsional stability."""
    cfg = base_config(config, preset, sets)
    if plot_path is not None and not (plot_path.parent if str(plot_path.parent) else Path(".")).is_dir():
        raise BadInput(f"--plot {plot_path}: folder {plot_path.parent} does not exist")
    out = _summary(cfg, bit_factor, speed_range, axial_response)
    if plot_path is not None:
        _plots(cfg, out["bit_factor"], speed_range, plot_path)
    if as_json:
        click.echo(json.dumps(out, indent=2))
        return
    n = out["bit_factor"]
    click.echo(
        f"parametric instability, bit factor {n}, Pf = {out['fluctuation_n']:g} N, "
        f"Omega in {out['speed_range_rad_s'][0]:g}..{out['speed_range_rad_s'][1]:g} rad/s:"
    )
    if not out["intervals"]:
        click.echo("  none")
    for iv in out["intervals"]:
        click.echo(
            f"  {iv['low_rad_s']:.5f} .. {iv['high_rad_s']:.5f} rad/s   |mu|max {iv['max_multiplier']:.5f} "
            f"at {iv['speed_at_max_rad_s']:.4f} rad/s"
        )
    click.echo("critical speeds [rad/s]:")
    for r in out["critical_speeds"]:
        click.echo(f"  {r['rotary_speed']:10.5f}  {r['kind']:10s} {r['condition']}")
    t = out["torsional_stability"]
    click.echo(
        f"torsion at {t['rotary_speed_rad_s']:g} rad/s: {t['verdict']} (growth rate {t['growth_rate_per_s']:.4g} 1/s, "
        f"bit slope {t['bit_slope_n_m_s_per_rad']:.4g} vs critical {t['critical_bit_slope_n_m_s_per_rad']:.4g} N m s/rad)"
    )


def _plots(cfg: Config, bit_factor: int, speed_range, path: Path) -> None:
    """Campbell diagram and (Omega, Pf) stability chart of ``cfg``."""
    import numpy as np

    from drillvib.analysis import campbell, floquet
    from drillvib.config.toml import override
    from drillvib.plotting import linear as plots

    lo, hi = speed_range
    cfg_n = override(cfg, {"wob.bit_factor": bit_factor})
    plots.plot_campbell(campbell.campbell(assemble(cfg_n), np.linspace(0.0, hi, 151)), path)
    # Pf axis up to twice the configured fluctuation; a config without one gets 0..100 kN, the
    # order of the paper's static WOB (P0 = -100 kN, docs/parameters.md)
    pf = abs(cfg.wob.fluctuation) or 5e4
    chart = floquet.stability_chart(cfg, bit_factor, np.linspace(lo, hi, 181), -np.linspace(0.0, 2.0 * pf, 41))
    plots.plot_stability_chart(chart, path.with_name(path.stem + "-chart" + path.suffix))
