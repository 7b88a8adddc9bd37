"""Critical rotary speeds of a BHA and the RPM bands to avoid (docs/bha.md §4).

A natural frequency omega is excited when an excitation at ``order`` times the
rotary speed Omega reaches it: the critical speed is ``Omega_c = omega / order``.
The sources and their orders, as linear critical-speed programs list them:

==========  ======================  ==================================================
direction   order                   source
==========  ======================  ==================================================
lateral     1                       mass unbalance, bent collar: synchronous whirl
lateral     n                       the bit: n blades (PDC) or cones (roller cone)
lateral     n / 2                   parametric resonance of the WOB fluctuation at
                                    n x (the paper's mechanism: n Omega = 2 omega)
axial       n                       the bit's n-lobed bottom-hole pattern / blades
torsional   n                       the bit's n x torque fluctuation
==========  ======================  ==================================================

with n the bit's blade or cone count (``bha.bit_blades``, else
``wob.bit_factor``).  A mud motor's rotor excites the lateral modes at
``lobes`` times the *motor's* speed (the rotor's nutation); those critical
motor speeds are listed with ``speed_of = "motor"``.

Each critical speed gets a band ``[Omega_c (1 - m), Omega_c (1 + m)]`` with the
margin m (``bha.band_margin``; 15 % by default, the "avoid ±15 %" rule of
thumb that drilling handbooks give with their critical-rotary-speed tables,
e.g. HOMCO's; a parameter, chosen).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from drillvib.config.units import RPM

__all__ = ["RPM", "CriticalSpeed", "excitation_orders", "critical_speeds", "bands_to_avoid", "bands_rpm"]


@dataclass(frozen=True)
class CriticalSpeed:
    """One critical speed: a natural frequency met by one excitation order [SI]."""

    direction: str  # "lateral" | "axial" | "torsional"
    mode: int  # 1-based mode number in that direction
    frequency: float  # natural frequency omega [rad/s]
    order: float  # excitation frequency / rotary speed [1]
    source: str  # what excites it
    speed: float  # critical speed omega / order [rad/s]
    band_low: float  # [rad/s]
    band_high: float  # [rad/s]
    speed_of: str = "string"  # "string" (rotary speed) or "motor" (a mud motor's rotor speed)

    def as_dict(self, operating_speed: float | None = None) -> dict:
        """JSON-ready, with the speeds also in rpm and the frequency in Hz."""
        d = asdict(self)
        d["frequency_hz"] = self.frequency / (2.0 * math.pi)
        for k in ("speed", "band_low", "band_high"):
            d[f"{k}_rpm"] = getattr(self, k) / RPM
        if operating_speed is not None:
            d["contains_operating_speed"] = bool(
                self.speed_of == "string" and self.band_low <= operating_speed <= self.band_high
            )
        return d


def excitation_orders(
    bit_blades: int, wob_order: int = 0, motor_lobes: int = 0
) -> dict[str, list[tuple[float, str, str]]]:
    """The (order, source, speed_of) of each direction.

    Parameters
    ----------
    bit_blades : int
        The bit's blade (PDC) or cone (roller cone) count n: the n x orders.
    wob_order : int
        The order of a fluctuating WOB P0 + Pf sin(n_w Omega t) (``wob.bit_factor``;
        0: no fluctuation): its parametric resonance n_w Omega = 2 omega, order n_w / 2.
    motor_lobes : int
        A mud motor's rotor lobes (0: no motor).

    Orders that coincide are listed once (a one-bladed bit's n x is the 1 x).
    """
    n = int(bit_blades)
    if n < 1:
        raise ValueError(f"bit blade/cone count = {n}: must be >= 1")
    what = f"bit, {n} blades or cones" if n > 1 else "bit, once per revolution"
    lateral = [(1.0, "1x: mass unbalance / bent collar (synchronous whirl)", "string")]
    if n > 1:
        lateral.append((float(n), f"{n}x: {what}", "string"))
    if wob_order > 0:
        lateral.append((wob_order / 2.0, f"{wob_order}x WOB fluctuation, parametric (n Omega = 2 omega)", "string"))
    if motor_lobes > 0:
        lateral.append((float(motor_lobes), f"{motor_lobes}x motor speed: rotor lobes", "motor"))
    return {
        "lateral": lateral,
        "axial": [(float(n), f"{n}x: {what}", "string")],
        "torsional": [(float(n), f"{n}x: {what}", "string")],
    }


def critical_speeds(
    frequencies: dict[str, np.ndarray],
    orders: dict[str, list[tuple[float, str, str]]],
    *,
    margin: float = 0.15,
    max_speed: float = math.inf,
) -> list[CriticalSpeed]:
    """Every (mode, order) critical speed up to ``max_speed`` [rad/s], sorted by speed.

    Parameters
    ----------
    frequencies : dict
        direction -> natural frequencies [rad/s], ascending (zero ones, rigid-body
        rotation, are skipped).
    orders : dict
        direction -> (order, source, speed_of), e.g. :func:`excitation_orders`.
    margin : float
        Half-width of each band as a fraction of the critical speed [1].
    max_speed : float
        Largest critical speed listed [rad/s].
    """
    if not 0.0 <= margin < 1.0:
        raise ValueError(f"band margin = {margin:g}: must be >= 0 and < 1")
    out = []
    for direction, freqs in frequencies.items():
        for k, w in enumerate(np.asarray(freqs, dtype=float)):
            if not w > 1e-9:
                continue
            for order, source, speed_of in orders.get(direction, []):
                c = w / order
                if c > max_speed:
                    continue
                out.append(
                    CriticalSpeed(direction, k + 1, float(w), float(order), source, float(c),
                                  float(c * (1.0 - margin)), float(c * (1.0 + margin)), speed_of)
                )  # fmt: skip
    return sorted(out, key=lambda r: (r.speed_of != "string", r.speed))


def bands_to_avoid(criticals: list[CriticalSpeed], speed_of: str = "string") -> list[tuple[float, float, list[str]]]:
    """The union of the bands of ``criticals`` as (low, high, sources) [rad/s], ascending.

    Overlapping bands merge into one band that names every source inside it.
    """
    rows = sorted((c for c in criticals if c.speed_of == speed_of), key=lambda c: c.band_low)
    out: list[tuple[float, float, list[str]]] = []
    for c in rows:
        label = f"{c.direction} {c.mode} {c.order:g}x"
        if out and c.band_low <= out[-1][1]:
            lo, hi, names = out[-1]
            out[-1] = (lo, max(hi, c.band_high), names + [label])
        else:
            out.append((c.band_low, c.band_high, [label]))
    return out


def bands_rpm(bands: list[tuple[float, float, list[str]]], omega: float) -> list[dict]:
    """:func:`bands_to_avoid` as the rows of a summary: ``low_rpm``, ``high_rpm``, ``sources`` and
    ``contains_operating_speed`` (the operating speed ``omega`` [rad/s] inside the band)."""
    return [
        {
            "low_rpm": lo / RPM,
            "high_rpm": hi / RPM,
            "sources": names,
            "contains_operating_speed": bool(lo <= omega <= hi),
        }
        for lo, hi, names in bands
    ]
