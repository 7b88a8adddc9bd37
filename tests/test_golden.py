"""Golden master: 2 s of each model, pinned before the restructuring of issue 9.

``tests/data/golden_*.npz`` holds, for each case below, the assembled modal
arrays, the initial state, and of one run the sampled state, the located impact
rows, the stick rows and the evaluation counts.  Regenerate only when a change
of results is intended, and say so in the commit::

    .venv/bin/python tests/test_golden.py --regenerate

Two checks per case:

* **Assembly**: the modal arrays agree with the pinned ones to 1e-12 of each
  array's largest entry.  They come from quadrature sums, ``inv`` and ``eigh``,
  whose last bits depend on the BLAS kernel of the CPU (about 1e-15); 1e-12
  leaves that room and catches any change of a coefficient.
* **Trajectory**: the pinned arrays and initial state are integrated by the
  current kernels and integrators, so the platform's BLAS does not enter.  These
  runs amplify tiny changes: a relative change of 4e-16 in the start state
  moves the sampled states by up to 6e-8 (paper, coupled) and 1e-2 (multi-mode
  contact) of their scale and changes the evaluation counts, because a located
  stick or contact event then falls in another step (measured with
  ``simulate(..., y0=y0 * (1 + 4e-16))``; a change of 1e-16 changed nothing).  So
  the comparison is at 1e-9 of each column's scale with exact counts: it holds
  exactly when the refactored code performs the same floating-point operations,
  which is what a refactor promises, and fails when it does not.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from drillvib.config.toml import override, preset

DATA = Path(__file__).parent / "data"
ASSEMBLY_RTOL = 1e-12  # see the module docstring
STATE_RTOL = 1e-9  # see the module docstring

_CONTACT = {"contact.clearance": 0.002, "operation.rotary_speed": 8.0}
#: name -> (overrides of the paper preset, integration path)
CASES = {
    "paper-axial-lateral": ({"model.kind": "axial-lateral"}, "compiled"),
    "paper-coupled": ({"model.kind": "coupled"}, "compiled"),
    "contact-axial-lateral": ({"model.kind": "axial-lateral", **_CONTACT}, "compiled"),
    "contact-coupled": ({"model.kind": "coupled", **_CONTACT}, "compiled"),
    "multimode-coupled": (
        {"model.kind": "coupled", "model.lateral_modes": 3, "model.axial_modes": 2, **_CONTACT},
        "compiled",
    ),
    "paper-axial-lateral-scipy": ({"model.kind": "axial-lateral"}, "scipy"),
    "contact-coupled-dop853": ({"model.kind": "coupled", "solver.method": "DOP853", **_CONTACT}, "compiled"),
}
DURATION = 2.0  # [s]
#: the modal arrays of the kernel data (the scalars come straight from the config)
ARRAYS = (
    "Ma_inv",
    "Ka",
    "Ca",
    "bphi",
    "Ml_inv",
    "Kl",
    "Gl",
    "Gr",
    "Cl",
    "eR",
    "Zq",
    "Zsq",
    "Fsq",
    "wEA",
    "wdrag",
    "Zc",
)


def _config(name: str):
    return override(preset("paper"), {**CASES[name][0], "solver.duration": DURATION})


def assembled(name: str) -> dict[str, np.ndarray]:
    """The modal arrays and the default initial state of one case."""
    from drillvib.model.assembly import assemble
    from drillvib.model.initial import initial_state

    model = assemble(_config(name))
    out = {f"data_{k}": np.asarray(getattr(model.data, k)) for k in ARRAYS}
    out["y0"] = initial_state(model)
    return out


def trajectory(name: str, pinned) -> dict[str, np.ndarray]:
    """Integrate the case from the pinned arrays and initial state."""
    import dataclasses

    from drillvib.integrate import compiled as ivp_compiled
    from drillvib.integrate import reference as ivp_scipy
    from drillvib.model.assembly import assemble

    cfg = _config(name)
    model = assemble(cfg)
    data = model.data._replace(**{k: np.array(pinned[f"data_{k}"]) for k in ARRAYS})
    model = dataclasses.replace(model, data=data)
    s = cfg.solver
    opts = dict(method=s.method, rtol=s.rtol, atol=s.atol, max_step=s.max_step)
    if CASES[name][1] == "compiled":
        integ = ivp_compiled.integrate(model, np.array(pinned["y0"]), s.duration, s.sample_rate, **opts)
    else:
        integ = ivp_scipy.integrate(model, np.array(pinned["y0"]), s.duration, s.sample_rate, count_steps=False, **opts)
    return {
        "t": integ.t,
        "y": integ.y,
        "impacts": integ.impacts.reshape(-1, 5),
        "sticks": integ.sticks.reshape(-1, 2),
        "counts": np.array([integ.nfev, integ.n_steps, integ.n_rejected], dtype=float),
        "status": np.array([integ.status]),
    }


def _close(got: np.ndarray, want: np.ndarray, what: str) -> None:
    assert got.shape == want.shape, f"{what}: shape {got.shape} != {want.shape}"
    if want.size == 0:
        return
    scale = np.nanmax(np.abs(want), axis=0, keepdims=True)
    scale = np.where(scale > 0, scale, 1.0)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want), err_msg=f"{what}: NaN pattern")
    err = np.nanmax(np.abs(np.nan_to_num(got) - np.nan_to_num(want)) / scale)
    assert err <= STATE_RTOL, f"{what}: largest scaled difference {err:.3g} > {STATE_RTOL}"


@pytest.mark.golden
@pytest.mark.parametrize("name", list(CASES))
def test_assembly_matches_golden(name):
    want = np.load(DATA / f"golden_{name}.npz")
    got = assembled(name)
    for key, value in got.items():
        scale = max(float(np.max(np.abs(want[key]))), 1e-300)
        err = float(np.max(np.abs(value - want[key]))) / scale if value.size else 0.0
        assert value.shape == want[key].shape and err <= ASSEMBLY_RTOL, f"{key}: scaled difference {err:.3g}"


@pytest.mark.golden
@pytest.mark.parametrize("name", list(CASES))
def test_trajectory_matches_golden(name):
    want = np.load(DATA / f"golden_{name}.npz")
    got = trajectory(name, want)
    np.testing.assert_array_equal(got["t"], want["t"])
    np.testing.assert_array_equal(got["status"], want["status"])
    np.testing.assert_array_equal(got["counts"], want["counts"], err_msg="nfev, accepted and rejected steps")
    for key in ("y", "impacts", "sticks"):
        _close(got[key], want[key], key)


if __name__ == "__main__":
    if sys.argv[1:] != ["--regenerate"]:
        sys.exit("usage: python tests/test_golden.py --regenerate")
    DATA.mkdir(exist_ok=True)
    for case in CASES:
        pinned = assembled(case)
        np.savez_compressed(DATA / f"golden_{case}.npz", **pinned, **trajectory(case, pinned))
        print("wrote", DATA / f"golden_{case}.npz")
