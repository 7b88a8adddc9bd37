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

__all__ = ["ModelKind", "BitLaw", "BitWeight", "StickModel"]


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
