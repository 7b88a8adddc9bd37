"""The geometry groups of the configuration: the string's sections and the lateral span.

A :class:`Section` is one uniform tubular section (its area, moments and
shear modulus are derived properties); :class:`StringGeometry` lists them from
the bit up; :class:`Span` places the first stabilizer.  Re-exported by
:mod:`drillvib.config.schema`, which gathers every group into ``Config``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from drillvib.config.fields import ConfigError, Group, param

__all__ = ["Section", "StringGeometry", "Span"]


@dataclass(frozen=True)
class Section(Group):
    """One uniform tubular section of the string (listed from the bit up)."""

    name: str = field(
        default="collar",
        metadata={
            "unit": "",
            "doc": "label of the section (a name containing 'pipe' marks drill pipe for the torsion model)",
            "source": "preset",
            "kind": "str",
        },
    )
    outer_diameter: float = field(
        default=0.2,
        metadata=param("m", "outer diameter", "preset, docs/parameters.md", gt=0.0),
    )
    inner_diameter: float = field(
        default=0.049725,
        metadata=param("m", "inner (bore) diameter", "preset, docs/parameters.md", ge=0.0),
    )
    length: float = field(
        default=20.0, metadata=param("m", "length along the axis", "preset (Table 1: l1, l)", gt=0.0)
    )
    density: float = field(
        default=7800.0, metadata=param("kg/m^3", "material density", "Table 1 (rho)", gt=0.0)
    )
    youngs_modulus: float = field(
        default=210e9, metadata=param("Pa", "Young's modulus", "Table 1 (E)", gt=0.0)
    )
    poissons_ratio: float = field(
        default=0.29,
        metadata=param("1", "Poisson's ratio (gives the shear modulus)", "chosen (steel), docs/parameters.md", ge=0.0, lt=0.5),
    )

    _path = "string.sections[?]"

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.inner_diameter < self.outer_diameter:
            raise ConfigError(
                f"{self._path}.inner_diameter = {self.inner_diameter:g} m: must be < "
                f"outer_diameter = {self.outer_diameter:g} m"
            )

    # Derived section properties [SI]
    @property
    def area(self) -> float:
        """Cross-section area A [m^2]."""
        return math.pi / 4.0 * (self.outer_diameter**2 - self.inner_diameter**2)

    @property
    def second_moment(self) -> float:
        """Area moment of inertia I about a diameter [m^4]."""
        return math.pi / 64.0 * (self.outer_diameter**4 - self.inner_diameter**4)

    @property
    def polar_moment(self) -> float:
        """Polar area moment J = 2 I [m^4]."""
        return 2.0 * self.second_moment

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)) [Pa]."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poissons_ratio))

    @property
    def outer_radius(self) -> float:
        """R [m]."""
        return 0.5 * self.outer_diameter


def _paper_sections() -> tuple[Section, ...]:
    return (
        Section(name="collar", outer_diameter=0.2, inner_diameter=0.049725, length=20.0),
        Section(name="drill pipe", outer_diameter=0.127, inner_diameter=0.1086, length=980.0),
    )


@dataclass(frozen=True)
class StringGeometry(Group):
    """The string as an ordered list of sections from the bit up to the hook."""

    sections: tuple[Section, ...] = field(default_factory=_paper_sections)

    _path = "string"

    def __post_init__(self) -> None:
        if len(self.sections) == 0:
            raise ConfigError("string.sections = []: must list at least one section")
        object.__setattr__(self, "sections", tuple(self.sections))

    @property
    def length(self) -> float:
        """Total length l from the bit to the hook [m]."""
        return float(sum(s.length for s in self.sections))

    def section_at(self, s: float) -> Section:
        """The section at distance ``s`` [m] above the bit."""
        top = 0.0
        for sec in self.sections:
            top += sec.length
            if s <= top + 1e-12:
                return sec
        return self.sections[-1]

    def bounds(self) -> list[tuple[float, float, Section]]:
        """(bottom, top, section) in distance above the bit [m]."""
        out, b = [], 0.0
        for sec in self.sections:
            out.append((b, b + sec.length, sec))
            b += sec.length
        return out


@dataclass(frozen=True)
class Span(Group):
    """The lateral span: a simply supported Rayleigh beam from the bit to a stabilizer."""

    stabilizer_position: float = field(
        default=20.0,
        metadata=param("m", "distance from the bit to the first stabilizer, l1", "Table 1 (l1)", gt=0.0),
    )
    _path = "span"
