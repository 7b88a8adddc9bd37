"""Which attractors exist at a speed, and how large their basins are: runs from many start states.

:func:`attractor_study` starts each model at each speed from a family of
states and classifies where each run settles
(:func:`drillvib.analysis.attractors.classify`):

* from another run's final state (``source``: a result Dataset, e.g. a
  ``drillvib run -o RUN.nc`` file; or ``source_model``: that model is run here
  first from its default start, at each speed), transferred to each model
  (:func:`~drillvib.analysis.attractors.transfer_state`) and perturbed around
  it (:func:`~drillvib.analysis.attractors.perturbed_states`);
* or, without a source, from the model's default start (member 0: what the
  reproduction runs) and starts spread over the lateral plane inside the
  clearance with whirl speeds from pure backward rolling to synchronous forward
  whirl (:func:`~drillvib.analysis.attractors.sampled_starts`).

The members run on local processes (:class:`concurrent.futures.ProcessPoolExecutor`,
spawned): the sweep machinery of :mod:`drillvib.sweep` runs cases defined by
their configuration, and a start state is not a field of the configuration, so
these runs cannot be sweep cases.  Nothing is written to disk; a member's
result is its classification only.  A member whose integration does not finish
is ``failed``: it is counted, and left out of the basin shares; a source run
that does not finish is an error (its final state is not where the run settles).

:func:`answer` reads the study: per speed, the attractors each model has, the
one its default start (or the source's transfer) selects, and whether the
models differ in their attractors or only in which one the start selects.
"""

from __future__ import annotations

import math
import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import xarray as xr

from drillvib.analysis.attractors import (
    ATTRACTORS,
    FAILED,
    MIXED,
    TAIL,
    basin_shares,
    classify,
    final_state,
    perturbed_states,
    sampled_starts,
    transfer_state,
)
from drillvib.config.schema import Config
from drillvib.config.toml import override

__all__ = ["attractor_study", "answer", "format_study"]


def _source_text(source: xr.Dataset | None, source_model: str | None) -> str | None:
    if source_model is not None:
        return f"final state of the {source_model} model's run from its default start, at each speed"
    if source is None:
        return None
    return f"final state of a {source.attrs.get('model_kind', '?')} run at {source.attrs.get('rotary_speed')} rad/s"


def _member(args: tuple) -> dict:
    """One member: simulate from its start, classify the tail (a top-level function: it runs in a worker).

    The classification carries the run's ``status``; a run that did not finish is ``failed``."""
    from drillvib.simulate import simulate

    cfg, y0, radius, tail = args
    return classify(simulate(cfg, y0=y0), radius=radius, tail=tail)


def _check_source(ds: xr.Dataset, what: str) -> None:
    """Refuse a source run that did not finish: its last state is where the solver stopped."""
    status = int(ds.attrs.get("status", 0))
    if status != 0:
        msg = str(ds.attrs.get("message", "")).split(". ")[0] or f"status {status}"
        raise ValueError(f"{what} did not finish ({msg}): it has no final state to start from")


def _layout(cfg: Config) -> tuple[list[str], np.ndarray, float, float]:
    """dof names, the default start, collar radius R and clearance D_c of ``cfg``'s model."""
    from drillvib.model.assembly import assemble
    from drillvib.model.initial import initial_state

    m = assemble(cfg)
    return m.layout.names(), initial_state(m), float(m.collar_radius), float(m.data.p.clearance)


def attractor_study(
    base: Config,
    models: Sequence[str],
    speeds: Sequence[float],
    members: int,
    duration: float,
    *,
    source: xr.Dataset | None = None,
    source_model: str | None = None,
    spread: float = 0.2,
    seed: int = 0,
    tail: float = TAIL,
    workers: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Run ``members`` starts of every model in ``models`` at every speed [rad/s] for ``duration`` [s].

    Parameters
    ----------
    base : the configuration (model kind, speed and duration are set here).
    models, speeds : the models (``axial-lateral``, ``coupled``) and rotary speeds [rad/s].
    members : starts per model and speed (member 0: the default start, or the
        source's final state transferred unperturbed).
    duration : simulated time of each member [s]; the last ``tail`` s are classified.
    source : a result Dataset whose final state every member starts around (one speed:
        the same state at every speed asked).
    source_model : instead of ``source``, run this model from its default start for
        ``duration`` at each speed and start around its final state.
    spread : relative scaling of the perturbed lateral state (around a source).
    seed : seed of the random starts.
    workers : processes (default: up to 2 cores; 0 or 1: this process).
    progress : called with a short message per model and speed.

    Raises
    ------
    ValueError
        For inconsistent arguments, or a source run (``source``, or the run of
        ``source_model``) whose integration did not finish (status != 0).

    Returns
    -------
    dict
        ``cases``: one record per model and speed (``model``, ``speed_rad_s``,
        ``start``, ``members`` (each :func:`classify`'s dict, with ``status``),
        ``shares`` (:func:`basin_shares`, over the finished members), ``failed``:
        the number of members whose integration did not finish, ``selected``:
        member 0's label);
        ``answer``: :func:`answer`; the study's parameters.
    """
    if source is not None and source_model is not None:
        raise ValueError("attractor_study: give source or source_model, not both")
    if members < 1 or duration <= tail:
        raise ValueError(
            f"members = {members}, duration = {duration:g} s: need members >= 1 and duration > tail {tail:g} s"
        )
    if source is not None:
        _check_source(source, "the source run")
    say = progress or (lambda msg: None)
    workers = min(2, os.cpu_count() or 1) if workers is None else int(workers)
    jobs, where = [], []
    for om in speeds:
        om = float(om)
        src = source
        if source_model is not None:
            from drillvib.simulate import simulate

            say(f"{source_model} at {om:g} rad/s from its default start ({duration:g} s): the source state")
            src = simulate(override(base, {"model.kind": source_model, "operation.rotary_speed": om,
                                           "solver.duration": float(duration)}))  # fmt: skip
            _check_source(src, f"the source run of the {source_model} model at {om:g} rad/s")
        for k in models:
            cfg = override(base, {"model.kind": k, "operation.rotary_speed": om, "solver.duration": float(duration)})
            names, y0, radius, dc = _layout(cfg)
            if src is None:
                starts = sampled_starts(y0, names, members, clearance=dc, spin=om, radius=radius, seed=seed)
                how = "default start and starts spread over the clearance"
            else:
                om_src = float(src.attrs["rotary_speed"])
                angles = (
                    (float(y0[names.index("phi_T")]), float(y0[names.index("lambda")]))
                    if "lambda" in names
                    else (0.0, 0.0)
                )
                y = transfer_state(final_state(src), list(src["dof"].values), names, time=float(src["time"].values[-1]),
                                   rotary_speed=om_src, start_angles=angles)  # fmt: skip
                starts = perturbed_states(y, names, members, spread=spread, seed=seed)
                how = f"final state of the {src.attrs.get('model_kind', '?')} run at {om_src:g} rad/s, perturbed"
            where.append((k, om, how, len(starts)))
            jobs += [(cfg, s, radius, float(tail)) for s in starts]
    say(f"{len(jobs)} runs of {duration:g} s on {max(workers, 1)} process(es)")
    if workers > 1:
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            results = list(pool.map(_member, jobs))
    else:
        results = [_member(j) for j in jobs]
    cases, i = [], 0
    for k, om, how, n in where:
        mem = results[i : i + n]
        i += n
        cases.append(
            {
                "model": k,
                "speed_rad_s": om,
                "start": how,
                "members": mem,
                "shares": basin_shares(m["label"] for m in mem),
                "failed": sum(m["label"] == FAILED for m in mem),
                "selected": mem[0]["label"],
            }
        )
    study = {
        "cases": cases,
        "members": int(members),
        "duration_s": float(duration),
        "tail_s": float(tail),
        "spread": float(spread),
        "seed": int(seed),
        "source": _source_text(source, source_model),
    }
    study["answer"] = answer(study)
    return study


def answer(study: dict) -> list[dict]:
    """Per speed: each model's attractors (the labels some member ends in, ``mixed`` and
    ``failed`` left out), the label its member 0 (the default start, or the source's
    unperturbed transfer) ends in, and the verdict:

    * ``member 0 failed`` -- a model's member 0 did not finish: nothing is selected;
    * ``same selection`` -- member 0 of both models ends in the same state;
    * ``shared attractors; the start selects`` -- member 0 ends in different
      states, but each model also reaches the state the other's member 0 ends
      in: the models differ only in which attractor the start selects;
    * ``different attractors`` -- the state one model's member 0 ends in is
      never reached by the other model's members (``missing`` names it; with
      N members a basin smaller than about 1/N may be missed; a model none of
      whose members finished misses nothing).
    """
    out = []
    for om in sorted({c["speed_rad_s"] for c in study["cases"]}):
        at = {c["model"]: c for c in study["cases"] if c["speed_rad_s"] == om}
        found = {k: sorted({m["label"] for m in c["members"]} - {MIXED, FAILED}, key=ATTRACTORS.index)
                 for k, c in at.items()}  # fmt: skip
        sel = {k: c["selected"] for k, c in at.items()}
        # only a model with a finished member can miss a state
        ran = [k for k, c in at.items() if any(m["label"] != FAILED for m in c["members"])]
        named = {k: [s for j, s in sel.items() if j != k and s not in (MIXED, FAILED)] for k in ran}
        missing = {k: [s for s in v if s not in found[k]] for k, v in named.items()}
        if FAILED in sel.values():
            verdict = "member 0 failed"
        elif len(at) < 2:
            verdict = "one model only"
        elif len(set(sel.values())) == 1:
            verdict = "same selection"
        elif not any(missing.values()):
            verdict = "shared attractors; the start selects"
        else:
            verdict = "different attractors"
        shared = sorted(set.intersection(*(set(v) for v in found.values())), key=ATTRACTORS.index) if found else []
        out.append({"speed_rad_s": om, "attractors": found, "shared": shared, "selected": sel,
                    "missing": {k: v for k, v in missing.items() if v}, "verdict": verdict})  # fmt: skip
    return out


def _pct(x: float) -> str:
    return "-" if not math.isfinite(x) or x == 0 else f"{100 * x:.0f} %"


def format_study(study: dict) -> str:
    """The study as text: one line per model and speed with the basin shares of the finished
    starts and the number that failed, then the answer."""
    head = f"{'model':14s} {'Omega':>6s}  " + "  ".join(f"{a:>17s}" for a in ATTRACTORS) + f"  {FAILED:>6s}  member 0"
    L = [
        f"{study['members']} start(s) per model and speed, {study['duration_s']:g} s each, "
        f"classified over the last {study['tail_s']:g} s; shares of the starts that finished",
        head,
    ]
    for c in study["cases"]:
        shares = "  ".join(f"{_pct(c['shares'][a]):>17s}" for a in ATTRACTORS)
        n_failed = c.get("failed", 0)
        L.append(f"{c['model']:14s} {c['speed_rad_s']:6.3g}  {shares}  {n_failed or '-':>6}  {c['selected']}")
    failed = sum(c.get("failed", 0) for c in study["cases"])
    if failed:
        total = sum(len(c["members"]) for c in study["cases"])
        L.append(f"{failed} of {total} start(s) failed (the integration did not finish): left out of the shares")
    L.append("")
    for a in study["answer"]:
        found = "; ".join(f"{k}: {', '.join(v) or 'none'}" for k, v in a["attractors"].items())
        sel = "; ".join(f"{k}: {v}" for k, v in a["selected"].items())
        L.append(f"{a['speed_rad_s']:g} rad/s: {a['verdict']}. Reached: {found}. Member 0: {sel}.")
        for k, v in a["missing"].items():
            L.append(f"  {k} never reached: {', '.join(v)}")
    return "\n".join(L)
