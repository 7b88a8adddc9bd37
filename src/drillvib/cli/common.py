"""What the commands share: the input-error type, the config source options, progress.

Every command module imports from here, and :mod:`drillvib.cli.main` imports
the command modules: the imports run one way.
"""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

import click

from drillvib.config import toml as cfgmod

__all__ = ["BadInput", "base_config", "check_writable", "parse_value", "source_options", "with_progress"]


class BadInput(Exception):
    """An error of the user's input: reported in one line, exit status 2."""


def source_options(f):
    f = click.option("--set", "sets", multiple=True, metavar="FIELD=VALUE",
                     help="Override any field, e.g. --set contact.friction_coefficient=0.2 (units allowed: '8 in').")(f)
    f = click.option("--preset", "-p", default=None, help="Built-in preset (default: paper).")(f)
    f = click.option("--config", "-c", "config", type=click.Path(path_type=Path, dir_okay=False), default=None,
                     help="TOML configuration file.")(f)
    return f


def parse_value(text: str):
    """A --set value: a TOML scalar if it parses as one, else the raw string (e.g. '8 in')."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def base_config(config: Path | None, preset: str | None, sets, **named):
    if config is not None and preset is not None:
        raise BadInput("give either --config or --preset, not both")
    cfg = cfgmod.load(config) if config is not None else cfgmod.preset(preset or "paper")
    changes = {k: v for k, v in named.items() if v is not None}
    for item in sets or []:
        if "=" not in item:
            raise BadInput(f"--set {item!r}: must be FIELD=VALUE, e.g. operation.rotary_speed=8")
        k, v = item.split("=", 1)
        changes[k.strip()] = parse_value(v.strip())
    return cfgmod.override(cfg, changes) if changes else cfg


def check_writable(path: Path, opt: str) -> None:
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.exists():
        raise BadInput(f"{opt} {path}: folder {parent} does not exist")
    if path.exists() and path.is_dir():
        raise BadInput(f"{opt} {path}: is a folder, not a file")


def with_progress(fn, total: float, quiet: bool):
    if quiet or not sys.stderr.isatty():
        return fn(None)
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    with Progress(
        TextColumn("simulating"),
        BarColumn(),
        TextColumn("{task.completed:.1f}/{task.total:.1f} s"),
        TimeRemainingColumn(),
        transient=True,
    ) as prog:
        task = prog.add_task("run", total=total)
        return fn(lambda t: prog.update(task, completed=t))
