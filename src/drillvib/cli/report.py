"""``drillvib report``: one self-contained HTML page of a run or a sweep (docs/report.md).

Parses, checks the output path before any work, then calls
:func:`drillvib.report.write_report` (written atomically).  Registered on the
main group in :mod:`drillvib.cli.main`.  Bad input is
:class:`drillvib.cli.common.BadInput` (one line, exit status 2).
"""

from __future__ import annotations

from pathlib import Path

import click

from drillvib.cli.common import BadInput, check_output

__all__ = ["report"]

#: extensions of the page
HTML_SUFFIXES = (".html", ".htm")


@click.command("report")
@click.argument("source", type=click.Path(path_type=Path))
@click.option(
    "--output",
    "-o",
    type=click.Path(path_type=Path),
    required=True,
    help="the HTML file to write (.html added if bare)",
)
@click.option("--units", type=click.Choice(["si", "field"]), default="si", show_default=True,
              help="units of the tables and figures: SI (rad/s with rpm beside it) or field (rpm, klbf, kft lbf, g, in)")  # fmt: skip
@click.option(
    "--sensor",
    "sensor_specs",
    multiple=True,
    metavar="DISTANCE,RADIUS[,ANGLE[,NAME]]",
    help="a virtual sensor of a run, as in drillvib export, e.g. '45 ft,3 in,0,mwd'; repeat for more "
    "(default: one at the MWD, or at mid-span)",
)
def report(source, output, units, sensor_specs):
    """Write an HTML report of SOURCE: a result file RUN.nc or a sweep folder (docs/report.md)."""
    from drillvib.config.fields import ConfigError
    from drillvib.model.sensors import parse_sensor
    from drillvib.report import read_source, write_report

    out = check_output(Path(output), "--output", HTML_SUFFIXES, ".html")
    try:
        sensors = [parse_sensor(spec, i) for i, spec in enumerate(sensor_specs)]
    except ConfigError as exc:
        raise BadInput(str(exc)) from None
    try:
        src = read_source(source)
    except ValueError as exc:
        raise BadInput(str(exc).splitlines()[0]) from None
    if src.kind == "sweep" and sensors:
        raise BadInput(f"--sensor: {source} is a sweep, whose report has no time series (give a run's result file)")
    try:
        write_report(src, out, units=units, sensors=sensors)  # a full disk: drillvib.files.NoSpace, one line
    except ValueError as exc:  # a sensor outside the lateral model or its component
        if not sensors:
            raise
        raise BadInput(f"{source}: {str(exc).splitlines()[0]}") from None
    click.echo(str(out))
