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

**Platforms.** The comparison holds exactly only where the kernels call the same
libm as the platform that pinned the trajectory (``tests/_golden_platform.py``:
glibc picks an FMA or an SSE2 variant of ``exp``, ``sin``... by the CPU, and they
differ in the last bit).  The four paper and axial-lateral cases give the same
counts with either variant; the three coupled contact cases do not.  So a
trajectory pinned on another libm is kept beside the original as
``golden_<case>@<fingerprint>.npz`` (the trajectory keys only), generated from
the same code as the original, and the test compares with the one of this
platform's libm (:func:`~_golden_platform.libm_fingerprint`) where there is
one.  ``tests/data/golden_platforms.json`` records each variant's commit and
platform.  Add a variant for a new platform only from code whose results are the
pinned ones (a commit before the change under test)::

    .venv/bin/python tests/test_golden.py --platform-variant
"""

from __future__ import annotations

import json
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from _golden_platform import libm_fingerprint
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
#: the keys of a pinned trajectory (what a platform variant holds)
TRAJECTORY = ("t", "y", "impacts", "sticks", "counts", "status")
PLATFORMS = DATA / "golden_platforms.json"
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
        # -1 where a path does not count (the pinned files' convention)
        "counts": np.nan_to_num(np.array([integ.nfev, integ.n_accepted, integ.n_rejected_steps]), nan=-1.0),
        "status": np.array([integ.status]),
    }


def pinned_trajectory(name: str) -> tuple[dict[str, np.ndarray], str]:
    """The pinned trajectory of ``name`` for this platform's libm, and where it comes from."""
    fp = libm_fingerprint()
    variant = DATA / f"golden_{name}@{fp}.npz"
    if variant.exists():
        return dict(np.load(variant)), f"{variant.name} (libm {fp})"
    return dict(np.load(DATA / f"golden_{name}.npz")), (
        f"golden_{name}.npz (the original platform; this platform's libm {fp} has no variant: see the module "
        "docstring, 'Platforms')"
    )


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
    got = trajectory(name, np.load(DATA / f"golden_{name}.npz"))
    want, source = pinned_trajectory(name)
    _compare(got, want, source)


def _compare(got, want, source: str) -> None:
    np.testing.assert_array_equal(got["t"], want["t"], err_msg=source)
    np.testing.assert_array_equal(got["status"], want["status"], err_msg=source)
    np.testing.assert_array_equal(got["counts"], want["counts"], err_msg=f"nfev, accepted, rejected steps; {source}")
    for key in ("y", "impacts", "sticks"):
        _close(got[key], want[key], f"{key}; {source}")


def _write_variants() -> None:
    """Pin this platform's trajectories where they differ from the original's (module docstring)."""
    fp = libm_fingerprint()
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=DATA).stdout.strip()
    record = json.loads(PLATFORMS.read_text()) if PLATFORMS.exists() else {}
    for case in CASES:
        original = np.load(DATA / f"golden_{case}.npz")
        got = trajectory(case, original)
        try:
            _compare(got, original, "original")
            same = True
        except AssertionError:
            same = False
        target = DATA / f"golden_{case}@{fp}.npz"
        if same:
            print(f"{case}: this platform reproduces the original (the test's comparison); no variant")
            continue
        np.savez_compressed(target, **{k: got[k] for k in TRAJECTORY})
        record[target.name] = {"commit": commit, "libm": fp, "machine": platform.machine(),
                               "processor": platform.processor() or platform.platform()}  # fmt: skip
        print("wrote", target)
    PLATFORMS.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")


if __name__ == "__main__":
    if sys.argv[1:] == ["--platform-variant"]:
        _write_variants()
        sys.exit(0)
    if sys.argv[1:] != ["--regenerate"]:
        sys.exit("usage: python tests/test_golden.py --regenerate | --platform-variant")
    DATA.mkdir(exist_ok=True)
    for case in CASES:
        pinned = assembled(case)
        np.savez_compressed(DATA / f"golden_{case}.npz", **pinned, **trajectory(case, pinned))
        print("wrote", DATA / f"golden_{case}.npz")
