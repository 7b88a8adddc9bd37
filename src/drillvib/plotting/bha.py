"""Figures of the BHA's linear analyses: mode shapes, RPM bands, Campbell diagram in rpm, statics.

Each takes the JSON-ready records of :mod:`drillvib.analysis.bha_summary`
(or the arrays named in its docstring), draws into new axes or the caller's,
writes the figure only when ``path`` is given, and returns the Figure.
Speeds are in rpm, positions in m above the bit (the figures say so).
"""

from __future__ import annotations

import os

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from drillvib.config.choices import SupportKind
from drillvib.config.units import RPM
from drillvib.plotting.panels import finish, new_axes
from drillvib.plotting.scales import scale
from drillvib.plotting.style import C_ALT, C_GREY, C_MAIN, C_WALL, STYLE
from drillvib.results.units import unit_in

__all__ = ["plot_mode_shapes", "plot_bands", "plot_bha_campbell", "plot_statics"]

_PATH = str | os.PathLike | None


def _mark_supports(ax: Axes, supports: list[dict], top: float, top_boundary: str) -> None:
    ax.axvline(0.0, color=C_GREY, lw=1)
    ax.annotate("bit", (0.0, 0.0), xytext=(2, 4), textcoords="offset points", fontsize=7, color=C_GREY)
    for s in supports:
        style = "-" if SupportKind.of(s["kind"]).pins else ":"  # a pin solid, a contact station dotted
        ax.axvline(s["position_m"], color=C_WALL, lw=1, ls=style)
        ax.annotate(s["name"].split(" (")[0], (s["position_m"], 0.0), xytext=(2, -10), textcoords="offset points",
                    fontsize=7, color=C_WALL, rotation=90, va="top")  # fmt: skip
    ax.axvline(top, color=C_GREY, lw=1, ls="--")
    ax.annotate(f"top ({top_boundary})", (top, 0.0), xytext=(-2, 4), textcoords="offset points", fontsize=7,
                color=C_GREY, ha="right")  # fmt: skip


def plot_mode_shapes(summary: dict, path: _PATH = None, *, ax: Axes | None = None, n: int = 4) -> Figure:
    """The first ``n`` lateral mode shapes along the BHA, stabilizers marked.

    ``summary`` is :func:`drillvib.analysis.bha_summary.bha_modes_summary`.
    """
    nodes = np.asarray(summary["mode_shapes"]["nodes_m"])
    shapes = np.asarray(summary["mode_shapes"]["lateral"])[:n]
    with plt.rc_context(STYLE):
        fig, ax, owned = new_axes(ax, (9, 4.8))
        colors = plt.get_cmap("viridis")(np.linspace(0.0, 0.85, max(len(shapes), 1)))
        for k, (u, c) in enumerate(zip(shapes, colors, strict=False)):
            row = summary["lateral"][k]
            ax.plot(nodes, u, color=c, lw=1.6, label=f"mode {k + 1}: {row['rpm']:.0f} rpm ({row['hz']:.2f} Hz)")
        _mark_supports(ax, summary["supports"], summary["model_top_m"], summary["top_boundary"])
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xlabel("distance above the bit [m]")
        ax.set_ylabel("lateral mode shape (largest = 1) [-]")
        ax.set_title("Lateral modes of the BHA under its axial load (red: stabilizers)")
        ax.legend(loc="lower right", fontsize=7)
        return finish(fig, path, owned=owned)


def plot_bands(summary: dict, path: _PATH = None, *, ax: Axes | None = None) -> Figure:
    """Critical speeds and the RPM bands to avoid, with the operating speed.

    ``summary`` is :func:`drillvib.analysis.bha_summary.bha_modes_summary`.
    """
    rows = [c for c in summary["critical_speeds"] if c["speed_of"] == "string"]
    color = {"lateral": C_MAIN, "axial": C_ALT, "torsional": C_GREY}
    with plt.rc_context(STYLE):
        fig, ax, owned = new_axes(ax, (9, 0.8 + 0.28 * max(len(rows), 3)))
        for i, c in enumerate(rows):
            ax.barh(i, c["band_high_rpm"] - c["band_low_rpm"], left=c["band_low_rpm"], color=color[c["direction"]],
                    alpha=0.45, height=0.7)  # fmt: skip
            ax.plot([c["speed_rpm"]], [i], "|", color="k", ms=8)
        ax.set_yticks(range(len(rows)), [f"{c['direction']} {c['mode']}, {c['order']:g}x" for c in rows], fontsize=7)
        ax.axvline(summary["operating_speed_rpm"], color=C_WALL, lw=1.5, label="operating speed")
        ax.set_xlabel("rotary speed [rpm]")
        ax.set_title(f"Critical speeds and bands to avoid (±{100 * summary['band_margin']:.0f} %)")
        ax.invert_yaxis()
        ax.legend(loc="lower right")
        return finish(fig, path, owned=owned)


def plot_bha_campbell(speeds: np.ndarray, forward: np.ndarray, backward: np.ndarray, orders: list[float],
                      path: _PATH = None, *, ax: Axes | None = None, operating: float | None = None) -> Figure:  # fmt: skip
    """Campbell diagram in rpm: whirl frequencies [cpm] against rotary speed [rpm], with order lines.

    ``speeds`` (n,) [rad/s]; ``forward``, ``backward`` (n, modes) [rad/s], from
    :func:`drillvib.analysis.bha_modes.whirl_speeds`; ``orders`` the excitation
    orders drawn as lines f = order x speed; ``operating`` [rad/s] is marked.
    """
    to_rpm = 1.0 / RPM
    x = np.asarray(speeds) * to_rpm
    with plt.rc_context(STYLE):
        fig, ax, owned = new_axes(ax, (8, 5.5))
        for arr, c, ls, name in ((backward, C_ALT, "-", "backward whirl"), (forward, C_MAIN, "--", "forward whirl")):
            arr = np.asarray(arr) * to_rpm
            for k in range(arr.shape[1]):
                ax.plot(x, arr[:, k], color=c, lw=1.5, ls=ls, label=name if k == 0 else None)
        # up to the highest order line at the top speed, or the highest branch drawn if lower
        top = min(max(orders) * x[-1], float(np.nanmax(np.asarray(forward))) * to_rpm) * 1.05
        for order in sorted(set(orders)):
            ax.plot(x, order * x, color="k", lw=0.8, ls="--")
            xe = min(x[-1], top / order)
            ax.annotate(f"{order:g}x", (xe, order * xe), fontsize=7, ha="right", va="bottom")
        if operating is not None:
            ax.axvline(operating * to_rpm, color=C_WALL, lw=1.2, label="operating speed")
        ax.set_xlim(x[0], x[-1])
        ax.set_ylim(0.0, top)
        ax.set_xlabel("rotary speed [rpm]")
        ax.set_ylabel("whirl frequency [cycles/min]")
        ax.set_title("Campbell diagram of the BHA (crossings with the order lines: critical speeds)")
        ax.legend(loc="upper left", fontsize=8)
        return finish(fig, path, owned=owned)


def plot_statics(static: dict, path: _PATH = None, *, units: str = "si") -> Figure:
    """Deflected shape with the hole wall, and the bending moment, of the BHA in its hole.

    ``static`` is :func:`drillvib.analysis.bha_summary.bha_statics_summary`.
    ``units="field"``: deflection in [in], forces in [klbf], moment in [kft lbf],
    distance in [ft] (SI: mm, kN, kN m, m).
    """
    kd, ud = scale("deflection", units)
    kf, uf = scale("force", units)
    km, um = scale("torque", units)
    ul, kl = unit_in("m", units, "distance")
    s = np.asarray(static["nodes_m"]) * kl
    with plt.rc_context(STYLE):
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True, layout="constrained")
        a1.plot(s, kd * np.asarray(static["deflection_m"]), color=C_MAIN, lw=1.6, label="deflection (+: low side)")
        if any(c is not None for c in static.get("clearance_m", [])):
            c = kd * np.array([np.nan if c is None else c for c in static["clearance_m"]])
            a1.plot(s, c, color=C_WALL, lw=1, ls="--", label="wall")
            a1.plot(s, -c, color=C_WALL, lw=1, ls="--")
        for i, f in enumerate(static.get("supports", [])):
            a1.annotate(f"{f['force_n'] * kf:.1f} {uf}", (f["position_m"] * kl, 0.0), xytext=(0, 8 + 10 * (i % 2)),
                        textcoords="offset points", fontsize=7, ha="center", color=C_WALL)  # fmt: skip
            a1.plot([f["position_m"] * kl], [0.0], "^", color=C_WALL)
        a1.set_ylabel(f"deflection [{ud}]")
        a1.legend(loc="lower right")
        a1.set_title(f"BHA in the hole: inclination {static.get('inclination_deg', 0.0):.1f} deg, "
                     f"bit tilt {static.get('bit_tilt_deg', 0.0):.3f} deg")  # fmt: skip
        a2.plot(s, km * np.asarray(static["bending_moment_n_m"]), color=C_MAIN, lw=1.4)
        a2.set_ylabel(f"bending moment [{um}]")
        a2.set_xlabel(f"distance above the bit [{ul}]")
        return finish(fig, path, owned=True)
