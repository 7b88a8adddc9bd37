"""``drillvib reproduce``: run every case of the paper, write figures and the comparison table.

Registered on the main group in :mod:`drillvib.cli`.  The work is
:func:`drillvib.reproduce.reproduce`; this module only parses and reports.
"""

from __future__ import annotations

from pathlib import Path

import click

from drillvib.cli.common import BadInput

__all__ = ["reproduce"]


@click.command("reproduce")
@click.option(
    "--output",
    "-o",
    "output",
    type=click.Path(path_type=Path, file_okay=False),
    required=True,
    help="folder for the PNG figures, comparison.md and comparison.json (created if missing)",
)
@click.option("--quick", is_flag=True, help="coarse sweep (1 rad/s), no sensitivity study, no Lyapunov exponents")
@click.option("--workers", type=int, default=None, help="processes for the sweeps (default: up to 2; 1 with --quick)")
@click.option("--quiet", "-q", is_flag=True, help="no progress messages")
def reproduce(output: Path, quick: bool, workers: int | None, quiet: bool) -> None:
    """Reproduce the paper's Figs 4-15 and numbers, side by side with ours."""
    from drillvib.paper.reproduce import reproduce as run_reproduction

    if output.exists() and not output.is_dir():
        raise BadInput(f"--output {output}: exists and is not a folder")
    if workers is not None and workers < 1:
        raise BadInput(f"--workers {workers}: must be >= 1")

    def say(msg: str) -> None:
        if not quiet:
            click.echo(f"reproduce: {msg}", err=True)

    R = run_reproduction(output, progress=say, quick=quick, workers=workers)
    agree = sum(f["agree"] == "agree" for f in R["findings"])
    click.echo(
        f"{len(R['figures'])} figures, {agree}/{len(R['findings'])} findings agree (preset); "
        f"{R['wall_time_s']:.1f} s; see {output / 'comparison.md'}"
    )
