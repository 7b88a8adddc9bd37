"""Ctrl-C that is not lost: a SIGINT handler that remembers, so a run can stop at the next case.

Python turns SIGINT into a :class:`KeyboardInterrupt` raised wherever the main
thread happens to be.  If that is a finalizer (a weakref callback, a
``__del__``, as during the garbage collection of a result), CPython prints
"Exception ignored in ..." and the exception is gone: a sweep, or the
reproduction driving many sweeps, would go on as if nothing had been asked.
:func:`interrupt_guard` installs a handler that first records the request and
then calls the handler it replaced (by default the one that raises), so the
caller can check :attr:`Interrupt.requested` at its own safe points and raise
there.  Guards nest: each records, then passes the signal on.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

__all__ = ["Interrupt", "interrupt_guard"]


class Interrupt:
    """Whether a SIGINT arrived while the guard was installed."""

    def __init__(self) -> None:
        self.requested = False

    def check(self) -> None:
        """Raise :class:`KeyboardInterrupt` if a SIGINT arrived (even one whose exception was lost)."""
        if self.requested:
            raise KeyboardInterrupt


@contextlib.contextmanager
def interrupt_guard() -> Iterator[Interrupt]:
    """Record every SIGINT while the block runs, then pass it to the previous handler.

    Outside the main thread (where signal handlers cannot be set), or where
    SIGINT is ignored (a sweep's worker process), the guard records nothing and
    the behaviour is unchanged.
    """
    flag = Interrupt()
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return
    previous = signal.getsignal(signal.SIGINT)
    if previous == signal.SIG_IGN:
        yield flag
        return

    def handler(signum, frame):
        flag.requested = True
        if callable(previous):
            previous(signum, frame)
        else:  # SIG_DFL, or a handler not installed from Python: Python's own behaviour
            signal.default_int_handler(signum, frame)

    signal.signal(signal.SIGINT, handler)
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, previous if previous is not None else signal.SIG_DFL)
