"""Figures of a result Dataset (matplotlib; one style, labelled axes with units).

:func:`plot` is the one entry point, ``plot(ds, kind, path)``, with the kinds
of :data:`KINDS`; each kind is also a function ``plot_<kind>(ds, path=None)``
that returns the figure when ``path`` is None and writes it (and closes it)
otherwise.  Lengths are shown in mm, forces in kN, speeds in rad/s.
"""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")  # files only; no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from drillvib.analysis.metrics import _clearance, summary  # noqa: E402

STYLE = {
    "figure.dpi": 110,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.titleweight": "bold",
    "legend.fontsize": 8,
}
C_WALL = "#c0392b"
C_MAIN = "#1f4e79"
C_ALT = "#e67e22"
C_GREY = "#7f8c8d"


# ---------------------------------------------------------------- shared pieces


def _finish(fig, path):
    if path is None:
        return fig
    fig.savefig(path)
    plt.close(fig)
    return None


def _title(ds: xr.Dataset, what: str) -> str:
    om = ds.attrs.get("rotary_speed", np.nan)
    return f"{what}: {ds.attrs.get('model_kind', '')} model, Omega = {om:.4g} rad/s"


def _wall_circle(ax, dc: float) -> None:
    if np.isfinite(dc):
        th = np.linspace(0, 2 * np.pi, 361)
        ax.plot(dc * 1e3 * np.cos(th), dc * 1e3 * np.sin(th), color=C_WALL, lw=1.5, label="borehole wall")


def _draw_orbit(ax, ds: xr.Dataset, *, last_revolutions: float = 2.0) -> None:
    x, y, t = ds["x"].values * 1e3, ds["y"].values * 1e3, ds["time"].values
    ax.plot(x, y, lw=0.5, color=C_MAIN, label="orbit")
    om = float(ds.attrs.get("rotary_speed", 0.0) or 0.0)
    if om > 0 and last_revolutions > 0:
        tail = t >= t[-1] - last_revolutions * 2 * np.pi / om
        ax.plot(x[tail], y[tail], lw=1.2, color=C_ALT, label=f"last {last_revolutions:g} rev")
    _wall_circle(ax, _clearance(ds))
    ax.set_aspect("equal")
    ax.set_xlabel("X deflection [mm]")
    ax.set_ylabel("Y deflection [mm]")
    ax.legend(loc="upper right")
    ax.set_title("Orbit at mid-span")


def _draw_deflection(ax, ds: xr.Dataset) -> None:
    ax.plot(ds["time"].values, ds["radial_deflection"].values * 1e3, lw=0.6, color=C_MAIN)
    dc = _clearance(ds)
    if np.isfinite(dc):
        ax.axhline(dc * 1e3, color=C_WALL, lw=1, ls="--", label="clearance")
        ax.legend(loc="lower right")
    ax.set_ylabel("radial deflection [mm]")
    ax.set_title("Radial deflection")


def _draw_speeds(ax, ds: xr.Dataset) -> None:
    t, ws, bs = ds["time"].values, ds["whirl_speed"].values, ds["bit_speed"].values
    ax.plot(t, ws, lw=0.5, color=C_MAIN, label="whirl speed")
    ax.plot(t, bs, lw=1.0, color=C_ALT, label="bit speed")
    ax.axhline(0, color="k", lw=0.5)
    lim = max(np.nanpercentile(np.abs(ws), 99.5), float(np.nanmax(np.abs(bs)))) * 1.1 if ws.size else 1.0
    ax.set_ylim(-lim, lim)  # whirl speed spikes where r -> 0; clip them
    ax.set_ylabel("speed [rad/s]")
    ax.legend(loc="lower right", ncol=2)
    ax.set_title("Whirl speed (> 0 forward) and bit speed")


def _draw_contact(ax, ds: xr.Dataset) -> None:
    ax.plot(ds["time"].values, ds["contact_force"].values / 1e3, lw=0.6, color=C_WALL)
    if int(ds.sizes.get("impact", 0)):
        ax.plot(
            ds["impact_peak_time"].values,
            ds["impact_peak_force"].values / 1e3,
            ".",
            ms=3,
            color="k",
            label="located peaks",
        )
        ax.legend(loc="upper right")
    ax.set_ylabel("contact force [kN]")
    ax.set_title("Wall contact normal force")


# ---------------------------------------------------------------- the kinds


def plot_run(ds: xr.Dataset, path: str | os.PathLike | None = None, *, title: str | None = None):
    """Four-panel overview: orbit with the borehole, radial deflection, speeds, contact force."""
    s = summary(ds)
    dc = s["clearance_m"]
    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(11, 7.5), layout="constrained")
        gs = fig.add_gridspec(3, 2, width_ratios=[1, 1.6])
        ax_orb = fig.add_subplot(gs[:2, 0])
        ax_r = fig.add_subplot(gs[0, 1])
        ax_w = fig.add_subplot(gs[1, 1], sharex=ax_r)
        ax_f = fig.add_subplot(gs[2, 1], sharex=ax_r)
        ax_txt = fig.add_subplot(gs[2, 0])
        _draw_orbit(ax_orb, ds, last_revolutions=0)
        _draw_deflection(ax_r, ds)
        _draw_speeds(ax_w, ds)
        _draw_contact(ax_f, ds)
        ax_f.set_xlabel("time [s]")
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
        ax_txt.text(
            0.0, 1.0, "\n".join(lines), va="top", ha="left", family="monospace", fontsize=8, transform=ax_txt.transAxes
        )
        fig.suptitle(title or f"drillvib {ds.attrs.get('drillvib_version', '')}: {s['model']} model", fontsize=12)
        return _finish(fig, path)


def plot_timeseries(ds: xr.Dataset, path: str | os.PathLike | None = None):
    """Stacked time histories: radial deflection, speeds, weight on bit, bit torque, contact force."""
    t = ds["time"].values
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(5, 1, figsize=(10, 9), sharex=True, layout="constrained")
        _draw_deflection(ax[0], ds)
        ax[1].plot(t, ds["bit_speed"].values, lw=0.8, color=C_ALT, label="bit")
        ax[1].plot(t, ds["table_speed"].values, lw=0.8, color=C_MAIN, label="rotary table")
        ax[1].set_ylabel("speed [rad/s]")
        ax[1].legend(loc="upper right", ncol=2)
        ax[1].set_title("Bit and rotary-table speeds")
        ax[2].plot(t, ds["weight_on_bit"].values / 1e3, lw=0.6, color=C_MAIN)
        ax[2].axhline(0, color=C_WALL, lw=0.8, ls="--")
        ax[2].set_ylabel("weight on bit [kN]")
        ax[2].set_title("Weight on bit (compression > 0)")
        ax[3].plot(t, ds["bit_torque"].values / 1e3, lw=0.6, color=C_MAIN)
        ax[3].set_ylabel("bit torque [kN m]")
        ax[3].set_title("Bit-rock torque")
        _draw_contact(ax[4], ds)
        ax[4].set_xlabel("time [s]")
        fig.suptitle(_title(ds, "Time histories"), fontsize=11)
        return _finish(fig, path)


def plot_orbit(ds: xr.Dataset, path: str | os.PathLike | None = None):
    """Orbit of the span at the monitor station inside the borehole circle."""
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6, 6), layout="constrained")
        _draw_orbit(ax, ds)
        fig.suptitle(_title(ds, "Orbit"), fontsize=11)
        return _finish(fig, path)


def plot_deflection(ds: xr.Dataset, path: str | os.PathLike | None = None):
    """Radial deflection against time, with the clearance and the located impacts."""
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(10, 4), layout="constrained")
        _draw_deflection(ax, ds)
        dc = _clearance(ds)
        if int(ds.sizes.get("impact", 0)) and np.isfinite(dc):
            pen = ds["impact_peak_penetration"].values
            ax.plot(
                ds["impact_peak_time"].values,
                (dc + pen) * 1e3,
                "v",
                ms=3,
                color=C_WALL,
                label="impacts (deepest point)",
            )
            ax.legend(loc="lower right")
        ax.set_xlabel("time [s]")
        fig.suptitle(_title(ds, "Radial deflection"), fontsize=11)
        return _finish(fig, path)


def plot_whirl(ds: xr.Dataset, path: str | os.PathLike | None = None):
    """Whirl speed and bit speed against time (backward whirl shaded), and the whirl-speed histogram."""
    from drillvib.analysis.metrics import whirl_direction

    t, ws, bs = ds["time"].values, ds["whirl_speed"].values, ds["bit_speed"].values
    back = whirl_direction(ws, bs) < 0
    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(11, 5.5), layout="constrained")
        gs = fig.add_gridspec(1, 2, width_ratios=[2.6, 1])
        ax = fig.add_subplot(gs[0, 0])
        _draw_speeds(ax, ds)
        lo, hi = ax.get_ylim()
        ax.fill_between(t, lo, hi, where=back, color=C_WALL, alpha=0.15, lw=0, label="backward whirl")
        ax.set_ylim(lo, hi)
        ax.legend(loc="lower right", ncol=3)
        ax.set_xlabel("time [s]")
        axh = fig.add_subplot(gs[0, 1], sharey=ax)
        bins = np.linspace(lo, hi, 61)
        axh.hist(ws[~back], bins=bins, orientation="horizontal", color=C_MAIN, alpha=0.8, label="forward")
        axh.hist(ws[back], bins=bins, orientation="horizontal", color=C_WALL, alpha=0.8, label="backward")
        axh.set_xlabel("samples [1]")
        axh.set_title("Whirl-speed histogram")
        axh.legend(loc="lower right")
        fig.suptitle(_title(ds, "Whirl"), fontsize=11)
        return _finish(fig, path)


def plot_contact(ds: xr.Dataset, path: str | os.PathLike | None = None, *, bins: int = 30):
    """Contact-force history with the located peaks; histograms of peak force and contact duration."""
    n = int(ds.sizes.get("impact", 0))
    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(11, 6.5), layout="constrained")
        gs = fig.add_gridspec(2, 2)
        ax = fig.add_subplot(gs[0, :])
        _draw_contact(ax, ds)
        ax.set_xlabel("time [s]")
        axf = fig.add_subplot(gs[1, 0])
        axd = fig.add_subplot(gs[1, 1])
        f = ds["impact_peak_force"].values / 1e3 if n else np.zeros(0)
        d = ds["impact_duration"].values * 1e3 if n else np.zeros(0)
        f, d = f[np.isfinite(f)], d[np.isfinite(d)]
        axf.hist(f, bins=bins, color=C_WALL)
        axf.set_xlabel("peak contact force per impact [kN]")
        axf.set_ylabel("impacts [1]")
        axf.set_title(f"Peak-force distribution ({n} impacts)")
        axd.hist(d, bins=bins, color=C_MAIN)
        axd.set_xlabel("contact duration [ms]")
        axd.set_ylabel("impacts [1]")
        axd.set_title("Contact durations")
        for a, v in ((axf, f), (axd, d)):
            if not v.size:
                a.text(0.5, 0.5, "no impacts", ha="center", va="center", transform=a.transAxes, color=C_GREY)
        fig.suptitle(_title(ds, "Wall contact"), fontsize=11)
        return _finish(fig, path)


def _harmonic_marks(ax, ds: xr.Dataset, fmax: float) -> None:
    om = float(ds.attrs.get("rotary_speed", 0.0) or 0.0)
    if om <= 0:
        return
    for k in range(1, int(fmax / om) + 1):
        ax.axvline(k * om, color=C_GREY, lw=0.6, ls=":", label="multiples of Omega" if k == 1 else None)


def plot_spectrum(
    ds: xr.Dataset, path: str | os.PathLike | None = None, *, discard: float = 0.0, fmax: float | None = None
):
    """Welch PSDs of radial deflection and bit speed against angular frequency."""
    from drillvib.analysis.diagnostics import power_spectrum

    with plt.rc_context(STYLE):
        fig, axs = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True, layout="constrained")
        om = float(ds.attrs.get("rotary_speed", 0.0) or 0.0)
        top = fmax or (10 * om if om > 0 else None)
        for ax, var, label, c in (
            (axs[0], "radial_deflection", "PSD of radial deflection [m^2/Hz]", C_MAIN),
            (axs[1], "bit_speed", "PSD of bit speed [(rad/s)^2/Hz]", C_ALT),
        ):
            p = power_spectrum(ds, var, discard=discard)
            w, v = p["angular_frequency"].values, p.values
            ax.plot(w, v, lw=0.9, color=c)
            if np.any(v > 0):
                ax.set_yscale("log")
            else:
                ax.text(0.5, 0.5, "constant signal", ha="center", va="center", transform=ax.transAxes, color=C_GREY)
            ax.set_ylabel(label)
            ax.set_title(f"Spectrum of {var.replace('_', ' ')}")
            _harmonic_marks(ax, ds, top or float(w[-1]))
            ax.legend(loc="upper right")
        axs[1].set_xlabel("angular frequency [rad/s]")
        if top:
            axs[1].set_xlim(0, top)
        fig.suptitle(_title(ds, "Spectra"), fontsize=11)
        return _finish(fig, path)


def plot_spectrogram(ds: xr.Dataset, path: str | os.PathLike | None = None, *, variable: str = "radial_deflection"):
    """Spectrogram (short-time PSD, log colour) of one time series."""
    from drillvib.analysis.diagnostics import spectrogram

    s = spectrogram(ds, variable)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(10, 4.5), layout="constrained")
        v = s.values
        floor = np.nanmax(v) * 1e-8 if np.nanmax(v) > 0 else 1.0
        m = ax.pcolormesh(
            s["time"].values,
            2 * np.pi * s["frequency"].values,
            np.log10(np.maximum(v, floor)),
            shading="auto",
            cmap="viridis",
        )
        fig.colorbar(m, ax=ax, label=f"log10 PSD [{s.attrs['units']}]")
        om = float(ds.attrs.get("rotary_speed", 0.0) or 0.0)
        if om > 0:
            ax.set_ylim(0, 10 * om)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("angular frequency [rad/s]")
        ax.set_title(f"Spectrogram of {variable.replace('_', ' ')}")
        fig.suptitle(_title(ds, "Spectrogram"), fontsize=11)
        return _finish(fig, path)


def plot_poincare(
    ds: xr.Dataset, path: str | os.PathLike | None = None, *, discard: float | None = None, per_revolution: int = 1
):
    """Stroboscopic Poincare section: lateral (X, Y) and (radial deflection, bit speed)."""
    from drillvib.analysis.diagnostics import poincare_section

    t = ds["time"].values
    disc = 0.5 * (t[-1] - t[0]) + t[0] if discard is None else discard
    sec = poincare_section(ds, per_revolution=per_revolution, discard=disc)
    tk = sec["section_time"].values
    with plt.rc_context(STYLE):
        fig, axs = plt.subplots(1, 2, figsize=(11, 5), layout="constrained")
        sc = axs[0].scatter(sec["x"].values * 1e3, sec["y"].values * 1e3, c=tk, s=8, cmap="viridis")
        _wall_circle(axs[0], _clearance(ds))
        axs[0].set_aspect("equal")
        axs[0].set_xlabel("X deflection [mm]")
        axs[0].set_ylabel("Y deflection [mm]")
        axs[0].set_title("Lateral section")
        axs[0].legend(loc="upper right")
        axs[1].scatter(sec["radial_deflection"].values * 1e3, sec["bit_speed"].values, c=tk, s=8, cmap="viridis")
        axs[1].set_xlabel("radial deflection [mm]")
        axs[1].set_ylabel("bit speed [rad/s]")
        axs[1].set_title("Deflection / bit-speed section")
        fig.colorbar(sc, ax=axs, label="section time [s]")
        fig.suptitle(
            _title(ds, f"Poincare section every {sec.attrs['period_s']:.4g} s ({tk.size} points after {disc:.3g} s)"),
            fontsize=11,
        )
        return _finish(fig, path)


def plot_bifurcation(bd: xr.Dataset, path: str | os.PathLike | None = None):
    """Bifurcation diagram of :func:`drillvib.diagnostics.bifurcation_diagram`: section points against Omega."""
    if "rotary_speed" not in bd.dims:
        raise ValueError("kind 'bifurcation' needs the Dataset of drillvib.diagnostics.bifurcation_diagram")
    om = bd["rotary_speed"].values
    panels = [v for v in ("radial_deflection", "bit_speed") if v in bd]
    with plt.rc_context(STYLE):
        fig, axs = plt.subplots(
            len(panels), 1, figsize=(10, 3.5 * len(panels)), sharex=True, layout="constrained", squeeze=False
        )
        for ax, var in zip(axs[:, 0], panels):
            v = bd[var].values
            scale, unit = (1e3, "mm") if var == "radial_deflection" else (1.0, "rad/s")
            xs = np.broadcast_to(om[:, None], v.shape)
            marker, ms = ("o", 0.8) if v.size > 5000 else ("o", 2.0)  # many points: smaller dots
            ax.plot(xs.ravel(), v.ravel() * scale, marker, ms=ms, ls="none", color=C_MAIN)
            ax.set_ylabel(f"{var.replace('_', ' ')} [{unit}]")
            ax.set_title(f"Poincare points of {var.replace('_', ' ')}")
            if var == "radial_deflection" and "clearance" in bd.attrs:
                ax.axhline(bd.attrs["clearance"] * 1e3, color=C_WALL, ls="--", lw=1, label="clearance")
                ax.legend(loc="upper left")
        axs[-1, 0].set_xlabel("rotary speed Omega [rad/s]")
        fig.suptitle(f"Bifurcation diagram: {bd.attrs.get('model_kind', '')} model", fontsize=11)
        return _finish(fig, path)


def plot_campbell(cd: xr.Dataset, path: str | os.PathLike | None = None):
    """Campbell diagram of :func:`drillvib.campbell.campbell`: whirl branches and excitation lines."""
    if "direction" not in cd.dims or "frequency" not in cd:
        raise ValueError("plot_campbell needs the Dataset of drillvib.campbell.campbell")
    om = cd["rotary_speed"].values
    n = int(cd.attrs.get("bit_factor", 1))
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(8, 5.5), layout="constrained")
        for d, color in (("forward", C_MAIN), ("backward", C_ALT)):
            for k, mode in enumerate(cd["mode"].values):
                ax.plot(om, cd["frequency"].sel(direction=d, mode=mode).values, color=color, lw=1.6,
                        label=f"{d} whirl" if k == 0 else None)  # fmt: skip
        ax.plot(om, om, color="k", lw=1, ls="--", label="1x (unbalance)")
        if n != 1:
            ax.plot(om, n * om, color="k", lw=1, ls=":", label=f"{n}x (bit)")
        ax.plot(om, n * om / 2.0, color=C_WALL, lw=1, ls="-.", label=f"{n}x/2 (parametric)")
        top = float(np.nanmax(cd["frequency"].values)) * 1.3
        ax.set_ylim(0, top)
        ax.set_xlim(om[0], om[-1])
        ax.set_xlabel("rotary speed Omega [rad/s]")
        ax.set_ylabel("whirl frequency [rad/s]")
        ax.set_title("Campbell diagram of the lateral span (crossings with the lines: critical speeds)")
        ax.legend(loc="upper left", fontsize=8)
        return _finish(fig, path)


def plot_stability_chart(sc: xr.Dataset, path: str | os.PathLike | None = None):
    """Floquet stability chart of :func:`drillvib.floquet.stability_chart` over (Omega, Pf)."""
    if "max_multiplier" not in sc:
        raise ValueError("plot_stability_chart needs the Dataset of drillvib.floquet.stability_chart")
    om = sc["rotary_speed"].values
    pf = np.abs(sc["fluctuation"].values) / 1e3
    mu = sc["max_multiplier"].values
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(8, 5), layout="constrained")
        mesh = ax.pcolormesh(om, pf, mu, shading="auto", cmap="viridis")
        ax.contour(om, pf, mu, levels=[1.0], colors=C_WALL, linewidths=1.5)
        fig.colorbar(mesh, ax=ax, label="largest Floquet multiplier |mu| [-]")
        ax.set_xlabel("rotary speed Omega [rad/s]")
        ax.set_ylabel("WOB fluctuation |Pf| [kN]")
        ax.set_title(f"Parametric stability, bit factor n = {sc.attrs.get('bit_factor', '?')} (red: |mu| = 1)")
        return _finish(fig, path)


#: kind -> plotting function; every function takes (ds, path=None).
KINDS = {
    "overview": plot_run,
    "timeseries": plot_timeseries,
    "orbit": plot_orbit,
    "deflection": plot_deflection,
    "whirl": plot_whirl,
    "contact": plot_contact,
    "spectrum": plot_spectrum,
    "spectrogram": plot_spectrogram,
    "poincare": plot_poincare,
    "bifurcation": plot_bifurcation,
}


def plot(ds: xr.Dataset, kind: str = "overview", path: str | os.PathLike | None = None, **options):
    """Draw figure ``kind`` (one of :data:`KINDS`) of ``ds``; write it to ``path`` if given.

    Returns the figure when ``path`` is None.  ``options`` go to the kind's
    function (e.g. ``discard`` for "spectrum" and "poincare").
    """
    if kind not in KINDS:
        raise ValueError(f"kind {kind!r}: unknown (known: {', '.join(KINDS)})")
    if kind != "bifurcation" and "time" not in ds.dims:
        raise ValueError(f"kind {kind!r} needs a simulation result (a Dataset over time)")
    return KINDS[kind](ds, path, **options)
