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

The members run as a sweep (:func:`drillvib.sweep.studies.attractor_members`):
each member is a case with its start state, classified in its worker, so the
study resumes after an interruption (with ``folder``) and runs on local
processes or Dask like every sweep.  A member whose integration does not
finish is ``failed``: it is counted, and left out of the basin shares; a source
run that does not finish is an error (its final state is not where the run
settles).

:func:`answer` reads the study: per speed, the attractors each model has, the
one its default start (or the source's transfer) selects, and whether the
models differ in their attractors or only in which one the start selects.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from typing import Any

import xarray as xr

from drillvib.analysis.attractors import ATTRACTORS, FAILED, MIXED, TAIL
from drillvib.config.schema import Config
from drillvib.sweep.studies import attractor_members

__all__ = ["attractor_study", "answer", "format_study"]


def _source_text(source: xr.Dataset | None, source_model: str | None) -> str | None:
    if source_model is not None:
        return f"final state of the {source_model} model's run from its default start, at each speed"
    if source is None:
        return None
    return f"final state of a {source.attrs.get('model_kind', '?')} run at {source.attrs.get('rotary_speed')} rad/s"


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
    folder: str | os.PathLike | None = None,
    workers: int | None = None,
    scheduler: Any = None,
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
    folder : the study's sweep folders (resumable); default a temporary folder.
    workers, scheduler : as for :func:`drillvib.sweep.run` (default one process
        per core; ``workers=0``: this process).
    progress : called with a short message per stage.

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
    study = attractor_members(base, models, speeds, members, duration, source=source, source_model=source_model,
                              spread=spread, seed=seed, tail=tail, folder=folder, workers=workers,
                              scheduler=scheduler, progress=progress)  # fmt: skip
    study["source"] = _source_text(source, source_model)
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
