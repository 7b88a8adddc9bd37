"""The one integration driver (``integrate/driver.py``) on a path of its own: the protocol is all it needs.

A toy path integrates y' = -y exactly (y = exp(-t)) in chunks of a fixed length,
so what the driver does (the chunk loop, progress, interruption, failures and
their messages, the event table) is seen apart from any integrator.  Both real
paths are checked through the same driver by tests/test_contract.py.
"""

from __future__ import annotations

import math
import os
import signal

import numpy as np
import pytest

from drillvib.integrate.driver import DONE, Chunk, Finish, drive, event_table
from drillvib.integrate.status import Status

pytestmark = pytest.mark.unit


class Toy:
    """y' = -y, exact, one sample per chunk end; fails or raises SIGINT in a chosen chunk."""

    locates_contacts = False
    locates_sticks = False
    rtol = atol = math.nan

    def __init__(self, length=0.25, fail_in=None, sigint_in=None, fail_at_start=False):
        self.length, self.fail_in, self.sigint_in, self.fail_at_start = length, fail_in, sigint_in, fail_at_start
        self.t, self.k = 0.0, 0
        self.ts, self.ys = [0.0], [1.0]

    def begin(self, interrupt):
        self.interrupt = interrupt
        return Chunk(Status.NONFINITE_STATE) if self.fail_at_start else DONE

    def chunk_end(self, duration):
        return min(duration, self.t + self.length)

    def advance(self, t_end):
        self.k += 1
        if self.k == self.fail_in:
            return Chunk(Status.STEP_BUDGET_SPENT, "12")
        if self.k == self.sigint_in:
            os.kill(os.getpid(), signal.SIGINT)  # deferred by the driver: this chunk still finishes
        self.t = t_end
        self.ts.append(t_end)
        self.ys.append(math.exp(-t_end))
        return DONE

    def finish(self, result):
        t, y = np.array(self.ts), np.array(self.ys)[:, None]
        rows = np.array([[0, 0.5, 0.6, 0.55, 1e-6], [1, 0.1, np.nan, 0.2, np.nan]])  # out of order, one open
        return Finish(
            t=t, y=y, impacts=rows, n_entries=2, sticks=np.zeros((0, 2)), t_reached=self.t, y_reached=y[-1],
            t_failed=self.t, nfev=float(self.k), n_accepted=float(self.k), n_rejected_steps=0.0,
            max_step=math.inf, max_steps=100.0, method="toy",
        )  # fmt: skip


def test_the_chunk_loop_runs_to_the_end_and_reports_progress():
    seen = []
    integ = drive(Toy(), 1.0, seen.append)
    assert integ.result is Status.SUCCESS and integ.message == "finished"
    assert seen == [0.0, 0.25, 0.5, 0.75, 1.0]  # once at t = 0, then after each chunk
    np.testing.assert_allclose(integ.y[:, 0], np.exp(-integ.t), rtol=0, atol=0)  # the path's own samples
    assert integ.wall_time > 0 and integ.method == "toy" and math.isnan(integ.t_failed)


def test_a_failing_chunk_ends_the_run_with_its_status_and_message():
    integ = drive(Toy(fail_in=3), 1.0)
    assert integ.result is Status.STEP_BUDGET_SPENT and integ.status == -1
    assert integ.message == f"solver failed at t = 0.5 s: {Status.STEP_BUDGET_SPENT.message('12')}"
    assert integ.t_failed == 0.5 and integ.t[-1] == 0.5  # the two finished chunks are kept


def test_a_failure_at_the_start_calls_no_progress():
    seen = []
    integ = drive(Toy(fail_at_start=True), 1.0, seen.append)
    assert integ.result is Status.NONFINITE_STATE and seen == []
    assert integ.message.startswith("solver failed at t = 0 s: ")


def test_keyboard_interrupt_in_progress_keeps_the_finished_chunks():
    def progress(t):
        if t >= 0.5:
            raise KeyboardInterrupt

    integ = drive(Toy(), 1.0, progress)
    assert integ.result is Status.INTERRUPTED and integ.status == -2
    assert integ.message == "interrupted at t = 0.5 s; the finished part is kept"
    assert integ.t[-1] == 0.5


def test_sigint_is_deferred_to_the_end_of_the_chunk():
    if signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        pytest.skip("the driver defers SIGINT only under Python's own handler")
    integ = drive(Toy(sigint_in=2), 1.0)
    assert integ.result is Status.INTERRUPTED
    assert integ.t[-1] == 0.5  # the chunk in which the signal came was finished and kept
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the handler is given back


def test_the_event_table_is_in_the_order_of_start_with_unlocated_peaks_nan():
    rows = event_table(np.array([[0, 0.5, 0.6, 0.55, 1e-6], [1, 0.1, np.nan, 0.2, np.nan]]))
    np.testing.assert_array_equal(rows[:, 1], [0.1, 0.5])
    assert math.isnan(rows[0, 3]) and rows[1, 3] == 0.55  # no penetration located: no peak time either
    assert event_table(np.zeros((0, 5))).shape == (0, 5)
