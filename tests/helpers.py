"""Shared builders for the tests."""

from __future__ import annotations

import dataclasses

from drillvib.config import toml as C
from drillvib.config.schema import Config


def cfg(**dotted) -> Config:
    """The paper preset with dotted-path overrides: cfg(**{"model.kind": "axial-lateral"})."""
    return C.override(Config(), dotted) if dotted else Config()


def conservative(**extra) -> Config:
    """Coupled model with every dissipative and driving term off (Pf = 0 too)."""
    base = {
        "drive.stiffness": 0.0,
        "drive.damping": 0.0,
        "torsion.pipe_damping": 0.0,
        "contact.friction_coefficient": 0.0,
        "mud.drag_coefficient": 0.0,
        "bit.f0": 0.0,
        "bit.ft": 0.0,
        "damping.axial_ratio": 0.0,
        "damping.lateral_ratio": 0.0,
        "wob.fluctuation": 0.0,
        "initial.steady_twist": False,
    }
    base.update(extra)
    return cfg(**base)


replace = dataclasses.replace
