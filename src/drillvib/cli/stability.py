"""``drillvib stability``: parametric instability intervals, critical speeds, torsional stability.

The command is registered on the main group in :mod:`drillvib.cli.main`;
the output is :func:`drillvib.analysis.stability.stability_summary`: the paper
span's Floquet intervals and critical speeds for the paper's one-span
description, the BHA finite-element model's Campbell crossings and RPM bands
for a component list with stabilizers, and the torsional verdict for both.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import click

from drillvib.analysis.floquet import SPEED_RANGE
from drillvib.analysis.stability import stability_inputs, stability_summary
from drillvib.cli.common import BadInput, base_config, check_output, figure_suffixes, source_options
from drillvib.config.schema import Config
from drillvib.files import json_safe

#: grid of the (Omega, Pf) chart of --chart: speeds x fluctuations (the monodromies it costs)
CHART_GRID = (61, 11)
#: step of the chart's monodromies [rad of the fastest motion]: 3 x the interval search's, |mu| within
#: 1.2e-10 of it (tests/test_stability_speed.py), invisible on the chart
CHART_STEP = 0.3

__all__ = ["stability"]


def _progress():
    """A progress display on stderr for a terminal (nothing when stderr is not one), after 2 s."""
    if not sys.stderr.isatty():
        return None
    t0 = time.perf_counter()

    def show(done: int, total: int) -> None:
        if time.perf_counter() - t0 > 2.0 and (done % 50 == 0 or done == total):
            end = "\n" if done == total else "\r"
            click.echo(f"drillvib: stability: Floquet scan {done}/{total} speeds", err=True, nl=False)
            click.echo(end, err=True, nl=False)

    return show


def _summary(cfg: Config, bit_factor, speed_range, axial_response: bool) -> dict:
    """:func:`~drillvib.analysis.stability.stability_summary`, its input errors as one-line CLI errors."""
    try:
        n, rng = stability_inputs(cfg, bit_factor, speed_range)
    except ValueError as exc:
        raise BadInput(f"{exc} (--bit-factor N, --range LOW HIGH)") from None
    try:
        return stability_summary(cfg, n, rng, axial_response=axial_response, progress=_progress())
    except ValueError as exc:  # e.g. a system no fixed-step monodromy can resolve
        raise BadInput(str(exc)) from None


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
    default=None,
    metavar="LOW HIGH",
    help=f"rotary speeds searched [rad/s] (default: {SPEED_RANGE[0]:g} {SPEED_RANGE[1]:g} for the paper's span; "
    "20 rpm to 3x the operating speed, at least 300 rpm, for a BHA with stabilizers). The Floquet scan "
    "costs about 1/LOW: below 1 rad/s the monodromies are long",
)
@click.option("--json", "as_json", is_flag=True, help="print JSON")
@click.option(
    "--plot",
    "plot_path",
    type=click.Path(path_type=Path),
    default=None,
    help="also write the Campbell diagram (PATH; in rpm with the order lines for a BHA with stabilizers)",
)
@click.option(
    "--chart",
    is_flag=True,
    help=f"with --plot, also write the (Omega, Pf) stability chart (PATH with -chart) of the paper span: "
    f"{CHART_GRID[0]} x {CHART_GRID[1]} monodromies, about 3 s more for 3 lateral modes over 0.5-40 rad/s "
    "on 2 shared cores (docs/analysis-linear.md §7)",
)
@click.option(
    "--axial-response",
    is_flag=True,
    help="include the forced axial modes' strain in the parametric stiffness (full linearisation)",
)
def stability(config, preset, sets, bit_factor, speed_range, as_json, plot_path, chart, axial_response):
    """Parametric instability intervals (Floquet), critical speeds and torsional stability.

    For a BHA with stabilizer components: the critical speeds where the whirl branches of
    its finite-element model cross the excitation orders, the RPM bands to avoid and the
    torsional verdict (the paper span's Floquet intervals do not apply).
    """
    cfg = base_config(config, preset, sets)
    if plot_path is not None:  # a link, a device, a folder... refused before any work
        plot_path = check_output(plot_path, "--plot", figure_suffixes(), ".png")
        if chart:
            check_output(_chart_path(plot_path), "--plot", figure_suffixes(), ".png")
    if chart and plot_path is None:
        raise BadInput("--chart writes PATH with -chart: give --plot PATH")
    if chart and cfg.has_stabilizers:
        raise BadInput("--chart: the (Omega, Pf) chart is the paper span's; this BHA has stabilizers")
    out = _summary(cfg, bit_factor, speed_range, axial_response)
    if plot_path is not None:
        _plots(cfg, out, plot_path, chart)
    if as_json:
        click.echo(json.dumps(json_safe(out), indent=2, allow_nan=False))
        return
    if out["model"] == "bha":
        for line in bha_text(out):
            click.echo(line)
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


def bha_text(out: dict) -> list[str]:
    """The lines ``drillvib stability`` prints for a BHA with stabilizers (``bha_summary``)."""
    lo, hi = out["speed_range_rpm"]
    lines = [
        f"BHA with stabilizers: {out['floquet_note']}",
        f"critical speeds {lo:.4g}-{hi:.4g} rpm (band ±{100 * out['band_margin']:.0f} %), operating speed "
        f"{out['operating_speed_rpm']:.1f} rpm; lateral: Campbell crossings of the whirl branches",
        f"  {'rpm':>8s}  {'band [rpm]':>15s}  {'mode':14s} {'whirl':8s} {'order':>6s}  source",
    ]
    for c in out["critical_speeds"]:
        flag = "  <-- operating speed in band" if c.get("contains_operating_speed") else ""
        unit = "" if c["speed_of"] == "string" else " (motor rpm)"
        lines.append(
            f"  {c['speed_rpm']:8.2f}  {c['band_low_rpm']:7.1f}-{c['band_high_rpm']:<7.1f}  "
            f"{c['direction'] + ' ' + str(c['mode']):14s} {c['whirl'] or '':8s} {c['order']:6g}  {c['source']}{unit}{flag}"
        )
    lines.append("RPM bands to avoid:")
    if not out["bands_to_avoid_rpm"]:
        lines.append("  none in the speeds searched")
    for b in out["bands_to_avoid_rpm"]:
        flag = "  <-- contains the operating speed" if b["contains_operating_speed"] else ""
        lines.append(f"  {b['low_rpm']:7.1f} - {b['high_rpm']:<7.1f} rpm: {len(b['sources'])} critical speeds{flag}")
    t = out["torsional_stability"]
    lines.append(
        f"torsion at {t['rotary_speed_rad_s']:g} rad/s ({out['operating_speed_rpm']:.1f} rpm): {t['verdict']} "
        f"(growth rate {t['growth_rate_per_s']:.4g} 1/s, bit slope {t['bit_slope_n_m_s_per_rad']:.4g} vs critical "
        f"{t['critical_bit_slope_n_m_s_per_rad']:.4g} N m s/rad)"
    )
    lines.append(f"(linear analyses in {out['elapsed_s']:.2f} s)")
    return lines


def _plots(cfg: Config, out: dict, path: Path, chart: bool) -> None:
    """Campbell diagram of ``cfg`` (the BHA's in rpm, or the paper span's), and the (Omega, Pf) chart on request."""
    import numpy as np

    lo, hi = out["speed_range_rad_s"]
    if out["model"] == "bha":
        from drillvib.plotting.bha import plot_bha_campbell

        cd = out["campbell"]
        plot_bha_campbell(np.array(cd["speeds_rad_s"]), np.array(cd["forward_rad_s"]), np.array(cd["backward_rad_s"]),
                          cd["orders"], path, operating=cfg.operation.rotary_speed)  # fmt: skip
        return
    from drillvib.analysis import campbell, floquet
    from drillvib.config.toml import override
    from drillvib.model.assembly import assemble
    from drillvib.plotting import linear as plots

    bit_factor = out["bit_factor"]
    cfg_n = override(cfg, {"wob.bit_factor": bit_factor})
    plots.plot_campbell(campbell.campbell(assemble(cfg_n), np.linspace(0.0, hi, 151)), path)
    if not chart:
        return
    # Pf axis up to twice the configured fluctuation; a config without one gets 0..100 kN, the
    # order of the paper's static WOB (P0 = -100 kN, docs/parameters.md)
    pf = abs(cfg.wob.fluctuation) or 5e4
    ns, nf = CHART_GRID
    sc = floquet.stability_chart(cfg, bit_factor, np.linspace(lo, hi, ns), -np.linspace(0.0, 2.0 * pf, nf),
                                 step_radians=CHART_STEP)  # fmt: skip
    plots.plot_stability_chart(sc, _chart_path(path))


def _chart_path(path: Path) -> Path:
    """Where ``--chart`` writes: PATH with ``-chart`` before its extension."""
    return path.with_name(path.stem + "-chart" + path.suffix)
