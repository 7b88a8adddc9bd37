"""Figures of a result Dataset (matplotlib; one style, labelled axes with units)."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")  # files only; no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from .metrics import summary  # noqa: E402

STYLE = {
    "figure.dpi": 110,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.titleweight": "bold",
}
C_WALL = "#c0392b"
C_MAIN = "#1f4e79"
C_ALT = "#e67e22"


def plot_run(ds: xr.Dataset, path: str | os.PathLike | None = None, *, title: str | None = None):
    """Four-panel overview: orbit with the borehole, radial deflection, speeds, contact force."""
    s = summary(ds)
    dc = s["clearance_m"]
    t = ds["time"].values
    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(11, 7.5), layout="constrained")
        gs = fig.add_gridspec(3, 2, width_ratios=[1, 1.6])
        ax_orb = fig.add_subplot(gs[:2, 0])
        ax_r = fig.add_subplot(gs[0, 1])
        ax_w = fig.add_subplot(gs[1, 1], sharex=ax_r)
        ax_f = fig.add_subplot(gs[2, 1], sharex=ax_r)
        ax_txt = fig.add_subplot(gs[2, 0])

        x, y = ds["x"].values * 1e3, ds["y"].values * 1e3
        ax_orb.plot(x, y, lw=0.5, color=C_MAIN)
        if np.isfinite(dc):
            th = np.linspace(0, 2 * np.pi, 361)
            ax_orb.plot(dc * 1e3 * np.cos(th), dc * 1e3 * np.sin(th), color=C_WALL, lw=1.5, label="borehole wall")
            ax_orb.legend(loc="upper right", fontsize=8)
        ax_orb.set_aspect("equal")
        ax_orb.set_xlabel("X deflection [mm]")
        ax_orb.set_ylabel("Y deflection [mm]")
        ax_orb.set_title("Orbit at mid-span")

        ax_r.plot(t, ds["radial_deflection"].values * 1e3, lw=0.6, color=C_MAIN)
        if np.isfinite(dc):
            ax_r.axhline(dc * 1e3, color=C_WALL, lw=1, ls="--", label="clearance")
            ax_r.legend(loc="lower right", fontsize=8)
        ax_r.set_ylabel("radial deflection [mm]")
        ax_r.set_title("Radial deflection")

        ax_w.plot(t, ds["whirl_speed"].values, lw=0.5, color=C_MAIN, label="whirl speed")
        ax_w.plot(t, ds["bit_speed"].values, lw=1.0, color=C_ALT, label="bit speed")
        ax_w.axhline(0, color="k", lw=0.5)
        ws = ds["whirl_speed"].values
        lim = np.nanpercentile(np.abs(ws), 99.5) if ws.size else 1.0
        lim = max(lim, float(np.nanmax(np.abs(ds["bit_speed"].values))) if ws.size else 1.0) * 1.1
        ax_w.set_ylim(-lim, lim)
        ax_w.set_ylabel("speed [rad/s]")
        ax_w.legend(loc="lower right", fontsize=8, ncol=2)
        ax_w.set_title("Whirl speed (> 0 forward) and bit speed")

        ax_f.plot(t, ds["contact_force"].values / 1e3, lw=0.6, color=C_WALL)
        n = int(ds.sizes.get("impact", 0))
        if n:
            ax_f.plot(ds["impact_peak_time"].values, ds["impact_peak_force"].values / 1e3, ".", ms=3, color="k", label="located peaks")
            ax_f.legend(loc="upper right", fontsize=8)
        ax_f.set_ylabel("contact force [kN]")
        ax_f.set_xlabel("time [s]")
        ax_f.set_title("Wall contact normal force")

        ax_txt.axis("off")
        lines = [
            f"model: {s['model']}    Omega = {s['rotary_speed_rad_s']:.4g} rad/s",
            f"max radial deflection: {s['max_radial_deflection_m'] * 1e3:.2f} mm (clearance {dc * 1e3:.1f} mm)",
            f"impacts: {s['impacts']}  ({s['impact_rate_per_s']:.3g} /s)",
            f"peak contact force: {s['peak_contact_force_n'] / 1e3:.4g} kN",
            f"bit speed: mean {s['mean_bit_speed_rad_s']:.3f}, range {s['min_bit_speed_rad_s']:.3f} .. {s['max_bit_speed_rad_s']:.3f} rad/s",
            f"forward whirl: {100 * s['forward_whirl_fraction']:.0f} % of the time",
            f"status: {s['message']}",
        ]
        ax_txt.text(0.0, 1.0, "\n".join(lines), va="top", ha="left", family="monospace", fontsize=8, transform=ax_txt.transAxes)
        fig.suptitle(title or f"drillvib {ds.attrs.get('drillvib_version', '')}: {s['model']} model", fontsize=12)
        if path is not None:
            fig.savefig(path)
            plt.close(fig)
            return None
        return fig
