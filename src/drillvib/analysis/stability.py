"""The linear stability summary of a configuration: Floquet intervals, critical speeds, torsion.

What ``drillvib stability`` prints, as a JSON-ready dict built from the
library's analyses.  For the paper's one-span description
(:func:`paper_summary`): the Floquet intervals of the span
(:mod:`~drillvib.analysis.floquet`), its critical-speed table
(:mod:`~drillvib.analysis.campbell`) and the torsional verdict
(:mod:`~drillvib.analysis.torsion`), on one assembled model.  For a component
list with stabilizers (:func:`bha_summary`): the critical speeds where the
gyroscopic whirl branches of the BHA finite-element model
(:func:`drillvib.analysis.bha_modes.whirl_speeds`) cross the excitation-order
lines (:func:`drillvib.analysis.critical_speeds.excitation_orders`), found by
root finding (:func:`campbell_crossings`), the axial and torsional critical
speeds of the string, the RPM bands to avoid, and the torsional verdict of the
two-inertia chain (no assembly).  The paper span's Floquet intervals do not
apply to it: the summary says so.
"""

from __future__ import annotations

import math
import time

import numpy as np

from drillvib.analysis import bha_modes
from drillvib.analysis.bha_summary import DEFAULT_LOW_RPM, bha_modes_summary, bit_order
from drillvib.analysis.campbell import critical_speed_table
from drillvib.analysis.critical_speeds import RPM, CriticalSpeed, bands_rpm, bands_to_avoid, excitation_orders
from drillvib.analysis.floquet import SPEED_RANGE, instability_intervals, lateral_system
from drillvib.analysis.torsion import critical_bit_slope, torsional_stability
from drillvib.config.schema import Config
from drillvib.model.assembly import assemble
from drillvib.model.beam_fe import BeamModel
from drillvib.model.bha import beam_model

__all__ = [
    "FLOQUET_PAPER_ONLY",
    "stability_inputs",
    "default_speed_range",
    "campbell_crossings",
    "stability_summary",
    "paper_summary",
    "bha_summary",
]

FLOQUET_PAPER_ONLY = (
    "Floquet intervals not computed: they are the paper span's (span.stabilizer_position in a uniform "
    "bottom collar, no stabilizer components); this BHA has stabilizers (its parametric resonances: "
    "the n_w/2 lines of the critical-speed table)"
)

#: grid of the bracketing scan of the Campbell crossings (per unit of the speed range); a branch that
#: meets an order line twice inside one cell (a tangency) is not found: the branches of a BHA are
#: smooth and nearly straight at this spacing (the split of forward and backward whirl is small)
CROSSING_GRID = 61


def default_speed_range(cfg: Config) -> tuple[float, float]:
    """The speeds searched by default [rad/s].

    The paper's description: ``floquet.SPEED_RANGE``; a BHA with stabilizers: the
    listing window of ``drillvib modes`` (20 rpm to 3 x the operating speed, at least 300 rpm).
    """
    if not cfg.has_stabilizers:
        return SPEED_RANGE
    return DEFAULT_LOW_RPM * RPM, max(3.0 * cfg.operation.rotary_speed, 300.0 * RPM)


def stability_inputs(cfg: Config, bit_factor: int | None = None, speed_range=None) -> tuple[int, tuple[float, float]]:
    """The bit factor (default ``cfg.wob.bit_factor``) and the speed range (default
    :func:`default_speed_range`), checked: ``ValueError`` if invalid."""
    n = cfg.wob.bit_factor if bit_factor is None else int(bit_factor)
    if n < 1:
        raise ValueError(f"bit factor {n}: must be an integer >= 1 (0 has no parametric excitation)")
    if speed_range is None:
        speed_range = default_speed_range(cfg)
    lo, hi = float(speed_range[0]), float(speed_range[1])
    if not (0.0 < lo < hi and math.isfinite(hi)):
        raise ValueError(f"speed range {lo:g} {hi:g}: must satisfy 0 < LOW < HIGH < inf [rad/s]")
    return n, (lo, hi)


def stability_summary(
    cfg: Config, bit_factor: int | None = None, speed_range=None, *, axial_response: bool = False, progress=None
) -> dict:
    """:func:`paper_summary` for the paper's one-span description, :func:`bha_summary` for a BHA with stabilizers."""
    if cfg.has_stabilizers:
        return bha_summary(cfg, bit_factor, speed_range)
    return paper_summary(cfg, bit_factor, speed_range, axial_response=axial_response, progress=progress)


def paper_summary(
    cfg: Config, bit_factor: int | None = None, speed_range=None, *, axial_response: bool = False, progress=None
) -> dict:
    """Floquet intervals for one bit factor, the critical-speed table and the torsional verdict (SI, rad/s).

    ``axial_response``: include the dynamic axial strain of the forced axial modes in the
    parametric stiffness (the full linearisation of the simulated model), not only P(t) G_l.
    ``progress(done, total)`` is called during the Floquet scan.
    """
    t0 = time.perf_counter()
    n, (lo, hi) = stability_inputs(cfg, bit_factor, speed_range)
    m = assemble(cfg)  # once, for every analysis below
    ivs = instability_intervals(lateral_system(m, axial_response=axial_response), n, (lo, hi), progress=progress)
    tor = torsional_stability(m)
    return {
        "model": "paper span",
        "bit_factor": n,
        "speed_range_rad_s": [lo, hi],
        "fluctuation_n": cfg.wob.fluctuation,
        "floquet_note": None,
        "instability_intervals_rad_s": [[iv.low, iv.high] for iv in ivs],
        "max_multipliers": [iv.max_multiplier for iv in ivs],
        "intervals": [
            {
                "low_rad_s": iv.low,
                "high_rad_s": iv.high,
                "max_multiplier": iv.max_multiplier,
                "speed_at_max_rad_s": iv.speed_at_max,
                "at_range_edge": iv.at_range_edge,
            }
            for iv in ivs
        ],
        "critical_speeds": critical_speed_table(m),
        "torsional_stability": tor.as_dict() | {"critical_bit_slope_n_m_s_per_rad": critical_bit_slope(m)},
        "axial_response": axial_response,
        "notes": "lateral: axial-lateral linearisation about the straight span, "
        + ("P(t) G_l plus the forced axial modes' strain; " if axial_response else "P(t) G_l only; ")
        + "torsion: linearised about steady rotation at operation.rotary_speed under W = -P0",
        "elapsed_s": time.perf_counter() - t0,
    }


def _illinois(f, a: np.ndarray, b: np.ndarray, fa: np.ndarray, fb: np.ndarray, xtol: float, max_iter: int = 60):
    """Roots of the vectorised ``f`` in the brackets [a, b] (fa fb < 0), by the Illinois method.

    Regula falsi with the retained end's value halved when an end is kept twice
    (Dowell & Jarratt 1971): superlinear, and every iterate stays in its bracket.
    ``f(x)`` evaluates all the current iterates at once.
    """
    a, b, fa, fb = (np.array(v, dtype=float) for v in (a, b, fa, fb))
    x = b.copy()
    side = np.zeros(a.size, dtype=int)
    active = np.ones(a.size, dtype=bool)
    for _ in range(max_iter):
        if not active.any():
            break
        idx = np.flatnonzero(active)
        xn = (a[idx] * fb[idx] - b[idx] * fa[idx]) / (fb[idx] - fa[idx])
        fx = f(xn, idx)
        for j, i in enumerate(idx):
            step = abs(xn[j] - x[i])
            x[i] = xn[j]
            if fx[j] == 0.0:
                active[i] = False
                continue
            if fx[j] * fb[i] < 0.0:  # root in [x, b]: x replaces a
                a[i], fa[i] = b[i], fb[i]
                b[i], fb[i] = xn[j], fx[j]
                side[i] = 0
            else:  # root in [a, x]: x replaces b, a is kept
                b[i], fb[i] = xn[j], fx[j]
                if side[i] == -1:
                    fa[i] *= 0.5
                side[i] = -1
            if step < xtol or abs(b[i] - a[i]) < xtol:
                active[i] = False
    return x


def campbell_crossings(
    model: BeamModel,
    orders: list[tuple[float, str, str]],
    speed_range: tuple[float, float],
    *,
    branches: dict[float, int],
    margin: float = 0.15,
    xtol: float = 1e-9,
) -> tuple[list[tuple[CriticalSpeed, str]], tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Critical speeds where the whirl branches cross the order lines: w_k(Omega) = order x Omega.

    Each forward and backward branch k of :func:`~drillvib.analysis.bha_modes.whirl_speeds`
    (up to ``branches[order]`` per direction) minus ``order x Omega`` is scanned on a
    grid of ``CROSSING_GRID`` speeds over ``speed_range``; every sign change is refined
    by the Illinois method on that function (each iterate an exact eigenvalue
    solution of the whirl problem) to ``xtol`` [rad/s].  Orders of a motor's speed
    (``speed_of = "motor"``) are not on this diagram and are skipped.

    Returns
    -------
    rows : list of (CriticalSpeed, whirl direction "forward" | "backward"), ascending in speed
    grid : (speeds, forward, backward) of the bracketing scan [rad/s], for the diagram
    """
    lo, hi = speed_range
    need = max(branches.values())
    grid = np.linspace(lo, hi, CROSSING_GRID)
    fw, bw = bha_modes.whirl_speeds(model, grid, need)
    need = fw.shape[1]
    brackets = []  # (order, source, direction, branch, a, b, fa, fb)
    for order, source, speed_of in orders:
        if speed_of != "string":
            continue
        for direction, arr in (("forward", fw), ("backward", bw)):
            for k in range(min(branches.get(order, need), need)):
                g = arr[:, k] - order * grid
                for j in np.flatnonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0):
                    brackets.append((order, source, direction, k, grid[j], grid[j + 1], g[j], g[j + 1]))
    if not brackets:
        return [], (grid, fw, bw)

    def f(x, idx):
        kmax = max(brackets[i][3] for i in idx) + 1
        f_, b_ = bha_modes.whirl_speeds(model, x, kmax)
        out = np.empty(len(idx))
        for j, i in enumerate(idx):
            order, _, direction, k = brackets[i][:4]
            out[j] = (f_ if direction == "forward" else b_)[j, k] - order * x[j]
        return out

    col = list(zip(*brackets))
    roots = _illinois(f, col[4], col[5], col[6], col[7], xtol)
    rows = []
    for (order, source, direction, k, *_), om in zip(brackets, roots):
        rows.append((
            CriticalSpeed("lateral", k + 1, float(order * om), float(order), source, float(om),
                          float(om * (1.0 - margin)), float(om * (1.0 + margin))),
            direction,
        ))  # fmt: skip
    rows.sort(key=lambda r: r[0].speed)
    return rows, (grid, fw, bw)


def bha_summary(cfg: Config, bit_factor: int | None = None, speed_range=None, *, n_modes: int = 6) -> dict:
    """Critical speeds from the BHA's Campbell diagram, the RPM bands to avoid and the torsional verdict.

    Lateral: every forward and backward branch at the 1x order (the synchronous whirl of any
    BHA mode in the window matters), the first ``n_modes`` branches at the other orders (the
    convention of :func:`drillvib.analysis.bha_summary.bha_modes_summary`).  Axial and
    torsional: the first ``n_modes`` modes of the whole string at their orders (they do
    not depend on the rotary speed).  Speeds in rad/s and rpm.
    """
    t0 = time.perf_counter()
    n, (lo, hi) = stability_inputs(cfg, bit_factor, speed_range)
    model = beam_model(cfg)
    omega = cfg.operation.rotary_speed
    margin = cfg.bha.band_margin
    wob_order = n if cfg.wob.fluctuation != 0.0 else 0
    lobes = cfg.bha.motor_lobes if any(s.kind == "motor" for s in cfg.string.sections) else 0
    orders = excitation_orders(bit_order(cfg), wob_order, lobes)
    # the branches that can reach the 1x line below hi: the non-rotating modes up to 1.5 hi
    # (the gyroscopic split of a BHA's branches is a few per cent), at least n_modes
    w0 = bha_modes.lateral_modes(model, 60).frequencies
    n_sync = int(np.clip(np.sum(w0 <= 1.5 * hi), n_modes, 60))
    branches = {o: (n_sync if o == 1.0 else n_modes) for o, _, _ in orders["lateral"]}
    lateral, (grid, fw, bw) = campbell_crossings(model, orders["lateral"], (lo, hi), branches=branches, margin=margin)
    # axial, torsional and the motor's lateral orders: from the natural frequencies
    modes = bha_modes_summary(cfg, n_modes, max_speed=hi, min_speed=lo)
    others = [c for c in _rows_of(modes) if c.direction != "lateral" or c.speed_of != "string"]
    crit = [c for c, _ in lateral] + others
    crit.sort(key=lambda c: (c.speed_of != "string", c.speed))
    whirl = {id(c): d for c, d in lateral}
    bands = bands_to_avoid(crit)
    tor = torsional_stability(cfg)
    return {
        "model": "bha",
        "bit_factor": n,
        "speed_range_rad_s": [lo, hi],
        "speed_range_rpm": [lo / RPM, hi / RPM],
        "fluctuation_n": cfg.wob.fluctuation,
        "floquet_note": FLOQUET_PAPER_ONLY,
        "operating_speed_rad_s": omega,
        "operating_speed_rpm": omega / RPM,
        "band_margin": margin,
        "supports": modes["supports"],
        "model_top_m": modes["model_top_m"],
        "natural_frequencies": {d: modes[d][:n_modes] for d in ("lateral", "axial", "torsional")},
        "critical_speeds": [c.as_dict(omega) | {"whirl": whirl.get(id(c))} for c in crit],
        "bands_to_avoid_rpm": bands_rpm(bands, omega),
        "campbell": {
            "orders": sorted({c.order for c in crit if c.direction == "lateral"} | {1.0}),
            "speeds_rad_s": grid.tolist(),
            "forward_rad_s": fw.tolist(),
            "backward_rad_s": bw.tolist(),
        },  # fmt: skip
        "torsional_stability": tor.as_dict() | {"critical_bit_slope_n_m_s_per_rad": critical_bit_slope(cfg)},
        "notes": "lateral: crossings of the gyroscopic whirl branches of the BHA finite-element model (pinned "
        "stabilizers, under the axial load) with the order lines, by root finding; axial and torsional: the "
        "string's natural frequencies at the bit order; torsion: the two-inertia chain linearised about steady "
        "rotation at operation.rotary_speed under W = -P0",
        "elapsed_s": time.perf_counter() - t0,
    }


def _rows_of(modes: dict) -> list[CriticalSpeed]:
    """The CriticalSpeed rows of a ``bha_modes_summary`` record (its JSON form back to the dataclass)."""
    keys = ("direction", "mode", "frequency", "order", "source", "speed", "band_low", "band_high", "speed_of")
    return [CriticalSpeed(**{k: c[k] for k in keys}) for c in modes["critical_speeds"]]
