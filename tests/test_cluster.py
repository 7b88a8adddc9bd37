"""A real Dask cluster: a scheduler and two workers as separate processes on 127.0.0.1 over TCP.

The sweep runs through ``drillvib sweep --scheduler tcp://127.0.0.1:PORT`` (a subprocess,
as a user would run it), and its results are compared to the bit with the local
executor's (timings aside: ``wall_time_s``).  Then the scheduler is killed (SIGKILL) in
the middle of a sweep: the driver says so in one line (exit 2), keeps every case stored
before, and the same command resumes on a new cluster, each case exactly once.

Every process this module starts is killed in a ``finally`` (its process group), and
every wait has a bound.
"""

from __future__ import annotations

import collections
import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr

import drillvib.sweep as S
from drillvib.config.toml import override, preset
from drillvib.results.dataset import read_netcdf

pytestmark = [pytest.mark.system, pytest.mark.slow]

PY = sys.executable
BASE = {"solver.duration": 2.0, "solver.sample_rate": 100.0}
OMEGA = "3:9:0.25"  # 25 speeds x 2 models = 50 cases
KILLED_DURATION = "60"  # [s] of each case of the sweep whose scheduler is killed


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(args: list[str], log: Path) -> subprocess.Popen:
    with open(log, "wb") as f:
        return subprocess.Popen([PY, "-m", *args], stdout=f, stderr=subprocess.STDOUT, start_new_session=True)


def _kill(p: subprocess.Popen) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(p.pid, signal.SIGKILL)  # its group: a worker's nanny and its child too
    with contextlib.suppress(subprocess.TimeoutExpired):
        p.wait(10)


@contextlib.contextmanager
def cluster(tmp_path: Path, n_workers: int = 2):
    """``(address, scheduler process)`` of a scheduler and ``n_workers`` single-threaded workers."""
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    procs = []
    try:
        sched = _start(["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", str(port),
                        "--no-dashboard"], tmp_path / f"scheduler-{port}.log")  # fmt: skip
        procs.append(sched)
        for i in range(n_workers):
            procs.append(_start(["distributed.cli.dask_worker", addr, "--nthreads", "1", "--nworkers", "1",
                                 "--no-dashboard", "--name", f"w{i}", "--death-timeout", "20"],
                                tmp_path / f"worker-{port}-{i}.log"))  # fmt: skip
        from distributed import Client

        with Client(addr, timeout=60) as c:
            c.wait_for_workers(n_workers, timeout=120)
        yield addr, sched
    finally:
        for p in procs:
            _kill(p)


def _sweep_cmd(folder: Path, *extra: str) -> list[str]:
    return [PY, "-m", "drillvib", "sweep", "--preset", "paper", "--omega", OMEGA, "--model", "both",
            "--duration", str(BASE["solver.duration"]), "--sample-rate", str(BASE["solver.sample_rate"]),
            "--no-plots", "-q", "--json", "-o", str(folder), *extra]  # fmt: skip


def _no_timing(ds: xr.Dataset) -> xr.Dataset:
    return ds.drop_vars(["wall_time_s"], errors="ignore")


@pytest.fixture(scope="module")
def local(tmp_path_factory) -> Path:
    """The same sweep on the local executor (the reference)."""
    folder = tmp_path_factory.mktemp("local") / "s"
    sw = S.define(override(preset("paper"), {**BASE, "model.kind": "coupled"}), {"model.kind": "both",
                  "operation.rotary_speed": OMEGA})  # fmt: skip
    S.run(sw, folder, workers=2, progress=False, keep="metrics")
    return folder


def test_a_sweep_on_a_tcp_cluster_equals_the_local_executor(tmp_path, local):
    with cluster(tmp_path) as (addr, _):
        p = subprocess.run(_sweep_cmd(tmp_path / "c", "--scheduler", addr), capture_output=True, text=True,
                           timeout=300)  # fmt: skip
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["executor"] == f"dask {addr}" and d["n_run"] == 50 and not d["failures"]
    xr.testing.assert_identical(
        _no_timing(read_netcdf(tmp_path / "c" / "summary.nc")), _no_timing(read_netcdf(local / "summary.nc"))
    )


def test_the_scheduler_killed_mid_sweep_then_resumed(tmp_path, local):
    folder = tmp_path / "k"
    index = folder / "index.jsonl"
    with cluster(tmp_path) as (addr, sched):
        # a slower sweep (60 s cases, about 20 ms each) so that the scheduler dies while cases are in flight
        driver = subprocess.Popen(_sweep_cmd(folder, "--scheduler", addr, "--duration", KILLED_DURATION),
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                  start_new_session=True)  # fmt: skip
        try:
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline and driver.poll() is None:
                if index.exists() and index.read_bytes().count(b"\n") >= 2:
                    break
                time.sleep(0.05)
            assert driver.poll() is None, driver.communicate()
            sched.send_signal(signal.SIGKILL)
            out, err = driver.communicate(timeout=180)  # bounded: the client gives up on a dead scheduler
        finally:
            _kill(driver)
    lines = err.strip().splitlines()
    assert driver.returncode == 2 and len(lines) == 1 and "lost the Dask scheduler" in lines[0], err
    kept = index.read_bytes().count(b"\n")
    assert 2 <= kept < 50
    with cluster(tmp_path) as (addr, _):
        p = subprocess.run(_sweep_cmd(folder, "--scheduler", addr, "--duration", KILLED_DURATION), capture_output=True,
                           text=True, timeout=600)  # fmt: skip
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["n_skipped"] == kept and d["n_run"] == 50 - kept and d["n_damaged"] == 0
    recs = [json.loads(line) for line in index.read_text().splitlines()]
    assert set(collections.Counter(r["key"] for r in recs).values()) == {1}  # none twice, none lost
    # the same cases run locally give the same summary, to the bit
    ref = S.run(S.define(override(preset("paper"), {**BASE, "solver.duration": float(KILLED_DURATION)}),
                         {"model.kind": "both", "operation.rotary_speed": OMEGA}),
                tmp_path / "ref", workers=2, progress=False, keep="metrics")  # fmt: skip
    xr.testing.assert_identical(_no_timing(read_netcdf(folder / "summary.nc")), _no_timing(ref.summary))
