"""The figures of the reproduction: one PNG per figure pair of the paper, and the contact window.

Each figure is a :class:`matplotlib.figure.Figure` drawn and saved here, never
shown: no backend is chosen and no global state of matplotlib is changed.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib import rc_context
from matplotlib.figure import Figure

from drillvib.analysis.metrics import clearance_of
from drillvib.files import write_with
from drillvib.paper.cases import MODELS
from drillvib.plotting.style import C_ALT, C_GREY, C_MAIN, C_WALL, STYLE

__all__ = ["figures"]


def figures(out: Path, D: Mapping[str, xr.Dataset], sweep: Mapping[str, dict], dpi: int = 90) -> list[str]:
    """Write the PNG of every figure pair of the paper into ``out``; their file names.

    Parameters
    ----------
    out : folder of the PNG files.
    D : the results of the figure cases: ``"d{Omega:g}:{model}"`` (preset),
        ``"var:d5.725:{model}"`` (contact variant) and ``"par:{model}"``
        (parametric case, preset).
    sweep : the contact-window sweeps, ``{config: {model: {"speeds_rad_s", "impacts"}}}``.
    dpi : resolution [dots per inch].
    """
    files = []

    def subplots(*args, **kw):
        fig = Figure(figsize=kw.pop("figsize"), layout=kw.pop("layout"))
        return fig, fig.subplots(*args, **kw)

    def save(fig, name):
        write_with(out / name, lambda tmp: fig.savefig(tmp, dpi=dpi))
        files.append(name)

    def deflection(key, om, figs, what="Deflection", extra=""):
        with rc_context(STYLE):
            fig, axs = subplots(2, 2, figsize=(10, 6.4), layout="constrained", gridspec_kw={"width_ratios": [1, 2]})
            for row, (k, fno) in enumerate(zip(MODELS, figs)):
                ds = D[f"{key}{k}"]
                dc = clearance_of(ds)
                x, y, t = ds["x"].values * 1e3, ds["y"].values * 1e3, ds["time"].values
                ax = axs[row, 0]
                ax.plot(x, y, lw=0.3, color=C_MAIN)
                th = np.linspace(0, 2 * np.pi, 200)
                ax.plot(dc * 1e3 * np.cos(th), dc * 1e3 * np.sin(th), color=C_WALL, lw=1.2)
                ax.set_aspect("equal")
                ax.set_xlabel("X [mm]")
                ax.set_ylabel("Y [mm]")
                ax.set_title(f"Fig. {fno} ({k}): orbit")
                ax = axs[row, 1]
                ax.plot(t, ds["radial_deflection"].values * 1e3, lw=0.4, color=C_MAIN)
                ax.axhline(dc * 1e3, color=C_WALL, ls="--", lw=1, label="clearance")
                n = int(ds.sizes.get("impact", 0))
                ax.set_title(f"Fig. {fno} ({k}): radial deflection, {n} impacts")
                ax.set_xlabel("time [s]")
                ax.set_ylabel("r [mm]")
                ax.legend(loc="lower right")
            fig.suptitle(
                f"Figs {figs[0]}-{figs[1]} of the paper, ours: {what} at Omega = {om:g} rad/s{extra} (preset)",
                fontsize=11,
            )
            save(fig, f"fig{figs[0]:02d}_{figs[1]:02d}_{what.split()[0].lower()}_{om:g}.png")

    deflection("d4.8:", 4.8, (4, 5))
    deflection("d5.725:", 5.725, (6, 7))
    deflection("d8:", 8.0, (10, 11))
    deflection("par:", 3.817, (14, 15), "Radial deflection", ", n = 3, e0 = 0")

    with rc_context(STYLE):  # Figs 8-9: whirl speed
        fig, axs = subplots(2, 1, figsize=(10, 6), layout="constrained", sharex=True)
        for ax, k, fno in zip(axs, MODELS, (8, 9)):
            ds = D[f"d5.725:{k}"]
            ws, bs = ds["whirl_speed"].values, ds["bit_speed"].values
            ax.plot(ds["time"].values, ws, lw=0.4, color=C_MAIN, label="whirl speed")
            ax.plot(ds["time"].values, bs, lw=0.8, color=C_ALT, label="bit speed")
            lim = 1.1 * max(np.nanpercentile(np.abs(ws), 99.5), np.nanmax(np.abs(bs)))
            ax.set_ylim(-lim, lim)
            ax.axhline(0, color="k", lw=0.5)
            ax.set_ylabel("[rad/s]")
            ax.set_title(f"Fig. {fno} ({k}): whirl speed (> 0 forward)")
            ax.legend(loc="upper right", ncol=2)
        axs[-1].set_xlabel("time [s]")
        fig.suptitle("Figs 8-9 of the paper, ours: whirl speed at Omega = 5.725 rad/s (preset)", fontsize=11)
        save(fig, "fig08_09_whirl_5.725.png")

    with rc_context(STYLE):  # Figs 12-13: contact force, preset and contact variant
        fig, axs = subplots(2, 2, figsize=(10, 6), layout="constrained", sharex=True)
        for col, (k, fno) in enumerate(zip(MODELS, (12, 13))):
            for row, (c, label) in enumerate((("", "preset"), ("var:", "variant"))):
                ds = D[f"{c}d5.725:{k}"]
                ax = axs[row, col]
                ax.plot(ds["time"].values, ds["contact_force"].values / 1e3, lw=0.5, color=C_WALL)
                n = int(ds.sizes.get("impact", 0))
                if n:
                    ax.plot(ds["impact_peak_time"].values, ds["impact_peak_force"].values / 1e3, ".", ms=2, color="k")
                    fmax = float(np.nanmax(ds["impact_peak_force"].values)) / 1e3
                    ax.set_title(f"Fig. {fno} ({k}, {label}): {n} impacts, max {fmax:.0f} kN")
                else:
                    ax.text(0.5, 0.5, "no contact in 100 s", transform=ax.transAxes, ha="center", color=C_GREY)
                    ax.set_title(f"Fig. {fno} ({k}, {label}): no impacts")
                ax.set_ylabel("contact force [kN]")
                if row == 1:
                    ax.set_xlabel("time [s]")
        fig.suptitle(
            "Figs 12-13 of the paper, ours: contact force at Omega = 5.725 rad/s (paper: peaks 1412 / 544 kN)\n"
            "line: sampled at 200 Hz; dots: located peak of each impact; variant = static WOB, no cubic stiffening",
            fontsize=11,
        )
        save(fig, "fig12_13_contact_force_5.725.png")

    with rc_context(STYLE):  # contact window (the 6.8 rad/s claim of §4)
        fig, axs = subplots(2, 1, figsize=(10, 5.6), layout="constrained", sharex=True)
        for ax, (c, label) in zip(axs, (("preset", "preset"), ("variant", "static WOB, no cubic stiffening"))):
            for k, col, mk in zip(MODELS, (C_MAIN, C_ALT), ("o", "s")):
                s = sweep[c][k]
                ax.plot(s["speeds_rad_s"], s["impacts"], mk + "-", ms=3, lw=0.8, color=col, label=k)
            ax.axvline(6.8, color=C_GREY, ls="--", lw=1, label="paper: 6.8 rad/s")
            ax.axvline(5.725, color=C_WALL, ls=":", lw=1, label="critical speed")
            ax.set_ylabel("impacts in 100 s")
            ax.set_title(f"Contact window ({label})")
            ax.legend(loc="upper left", ncol=4)
        axs[-1].set_xlabel("rotary speed Omega [rad/s]")
        fig.suptitle("Paper §4 (no figure): speeds with contact, both models", fontsize=11)
        save(fig, "sweep_contact_window.png")
    return files
