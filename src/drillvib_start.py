"""The ``drillvib`` console script: stop signals are handled from its first line.

Importing :mod:`drillvib` (NumPy, SciPy, xarray, Numba, the compiled kernels)
takes a second or two; a Ctrl-C in that time would show Python's own
KeyboardInterrupt traceback from somewhere inside an import.  This module, a
top-level module so that starting it imports nothing of the package, installs
a handler for SIGINT, SIGTERM and SIGHUP first: a signal before the command
has started prints one line and exits with the conventional code (128 + the
signal), nothing having been run.  Then it imports the command line, whose
own handlers (:func:`drillvib.cli.common.handle_signals`) take over and keep
whatever a run computes.  ``python -m drillvib`` imports the package before
its ``__main__``, so it is covered from there on only.
"""

from __future__ import annotations

import os
import signal
import sys

__all__ = ["main"]

_STOP = ("SIGINT", "SIGTERM", "SIGHUP")


def _during_start_up(signum, frame) -> None:
    try:
        name = signal.Signals(signum).name
        os.write(2, f"drillvib: interrupted by {name} during start-up; nothing was run\n".encode())
    finally:
        os._exit(128 + signum)  # no traceback, no half-imported module's clean-up


def main() -> int:
    """Install the start-up handlers, then run :func:`drillvib.cli.main`."""
    for name in _STOP:
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), _during_start_up)
    from drillvib.cli.main import main as cli_main

    # started: Python's own handlers again, which the command replaces with its own and restores at its
    # end (a signal after that, at shutdown, is not one "during start-up", and must not drop buffered output)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    for name in _STOP[1:]:
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_DFL)
    return cli_main()


if __name__ == "__main__":
    sys.exit(main())
