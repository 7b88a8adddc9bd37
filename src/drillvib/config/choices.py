"""The named choices of the configuration, as integer enums.

Each enum lists the values a string field of the schema accepts; ``label`` is
the configuration's spelling and the integer is the code that the kernel
record (:class:`drillvib.model.record.KernelParams`) and the force laws
(:mod:`drillvib.physics.forces`) take, so that no string reaches the compiled
code and no float stands for a string.  The codes are part of the compiled
kernels (Numba freezes them as constants): do not renumber them.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["ModelKind", "BitLaw", "BitWeight", "StickModel", "SupportKind"]


class _Named(IntEnum):
    """An integer code with the configuration's spelling as ``label``."""

    @classmethod
    def of(cls, value: str | int) -> _Named:
        """The member spelt ``value`` in the configuration, or of code ``value``."""
        if isinstance(value, str):
            for m in cls:
                if m.label == value:
                    return m
            raise ValueError(f"{value!r} is not one of {', '.join(m.label for m in cls)}")
        return cls(value)

    @classmethod
    def labels(cls) -> tuple[str, ...]:
        """The configuration's spellings, in code order."""
        return tuple(m.label for m in cls)

    @property
    def label(self) -> str:
        return self.name.lower().replace("_", "-")


class ModelKind(_Named):
    """``model.kind``: which equations (docs/model.md §4)."""

    COUPLED = 0
    AXIAL_LATERAL = 1


class BitLaw(_Named):
    """``bit.law``: the bit-torque law of eq. 20 (docs/model.md §3)."""

    VELOCITY_WEAKENING = 0
    TIME_DECAY = 1


class BitWeight(_Named):
    """``bit.weight``: the weight W in the bit torque, -P(t) (dynamic) or -P0 (static)."""

    STATIC = 0
    DYNAMIC = 1


class StickModel(_Named):
    """``bit.stick_model``: regularised sign or Karnopp's stick band (docs/solver.md)."""

    REGULARISED = 0
    KARNOPP = 1


class SupportKind(_Named):
    """``string.sections[i].support``: how the lateral BHA model holds a stabilizer (docs/parameters.md, Components).

    The one vocabulary of a stabilizer's support, from the config through the
    finite-element model (:class:`drillvib.model.beam_fe.Support`) to the
    summaries and plots: code asks a kind what it does (:attr:`pins`,
    :attr:`contacts`, :meth:`clearance`), never compares its spelling.
    """

    PINNED = 0  # a pinned support at the hole centre, as linear critical-speed programs take it
    CONTACT = 1  # a free node with a contact station at the stabilizer's own blade clearance

    @property
    def pins(self) -> bool:
        """Whether it holds its node at the hole centre (u = 0): a constraint of the modal analyses,
        an end of a free span, a reaction of the statics."""
        return self is SupportKind.PINNED

    @property
    def contacts(self) -> bool:
        """Whether it is a contact station against the wall with its own clearance (its node is free)."""
        return self is SupportKind.CONTACT

    def clearance(self, hole: float, blade: float) -> float:
        """Its radial gap to the wall [m]: ``(hole - blade) / 2`` for a contact station, 0 for a pin
        (``hole``, ``blade``: the hole's and the blades' diameters [m])."""
        return 0.5 * (hole - blade) if self.contacts else 0.0
