"""Executors: where the cases run.

Local processes (:class:`concurrent.futures.ProcessPoolExecutor`, spawn, one per
core) by default, started for the run; a :class:`LocalPool` given as ``scheduler``
is the same processes shared by several runs (one start-up for all of them);
``workers=0`` runs in this process, one case after another;
``scheduler="local-cluster"`` a :class:`distributed.LocalCluster`;
``scheduler="tcp://HOST:PORT"`` (or a :class:`distributed.Client`) an existing
Dask cluster, through ``Client.submit`` and ``distributed.as_completed``.  Every
case is deterministic, so the results are the same to the bit whichever ran them
(``wall_time_s`` aside: it is a timing).  Each executor yields ``(case, result)``
pairs of :func:`~drillvib.sweep.case.run_case` as the cases end.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import sys
import threading
import time
from collections.abc import Iterator
from typing import Any

from drillvib.sweep.axes import Case
from drillvib.sweep.case import error_result, run_case
from drillvib.sweep.errors import SweepError

#: a case, where its worker writes its file (None: the driver writes it) and what it keeps
Task = tuple[Case, str | None, str]


def _cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(0.5)
        if os.getppid() != parent:  # the driver died (SIGKILL too): stop working for nobody
            os._exit(0)


def _worker_init(parent: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the driver's: it stops the sweep
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


@contextlib.contextmanager
def _main_not_reimported() -> Iterator[None]:
    """Start spawn workers without re-running the caller's ``__main__``.

    A spawned child imports the parent's main script unless it is guarded by
    ``if __name__ == "__main__"``; an unguarded script would start the sweep again
    in every worker.  The workers here only ever run
    :func:`~drillvib.sweep.case.run_case`, so they do not need ``__main__``: it is
    hidden while they start.
    """
    main = sys.modules.get("__main__")
    if main is None:
        yield
        return
    saved = {k: main.__dict__[k] for k in ("__spec__", "__file__") if k in main.__dict__}
    main.__spec__ = None
    main.__dict__.pop("__file__", None)
    try:
        yield
    finally:
        main.__dict__.pop("__spec__", None)
        main.__dict__.update(saved)


def _serial(tasks: list[Task]) -> Iterator[tuple[Case, dict[str, Any]]]:
    for case, out, keep in tasks:
        yield case, run_case(case.toml, case.key, out, keep)


class LocalPool:
    """Local worker processes (spawn) that several runs share: pass it as ``scheduler=``.

    Each run of :func:`~drillvib.sweep.runner.run` otherwise starts its own
    workers (an interpreter, the imports, the compiled kernels loaded from
    Numba's cache: seconds per worker); many short sweeps in a row (the paper
    reproduction) share one start-up this way.  The processes start with the
    first run and end with :meth:`close` (or the ``with`` block); a pool broken
    by a dead worker is replaced for the rest.

    Examples
    --------
    >>> from drillvib.sweep import LocalPool
    >>> with LocalPool(2) as pool:  # doctest: +SKIP
    ...     a = run(sweep_a, "a/", scheduler=pool)
    ...     b = run(sweep_b, "b/", scheduler=pool)
    """

    def __init__(self, workers: int | None = None):
        n = _cpu_count() if workers is None else workers
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise SweepError(f"LocalPool({workers!r}): the number of workers must be an integer >= 1")
        self.workers = n
        self._pool: Any = None

    def pool(self) -> Any:
        """The :class:`~concurrent.futures.ProcessPoolExecutor`, started if needed."""
        if self._pool is None:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            self._pool = ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=multiprocessing.get_context("spawn"),
                initializer=_worker_init,
                initargs=(os.getpid(),),
            )
        return self._pool

    def close(self) -> None:
        """End the worker processes (after their running cases); a later run starts new ones."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __enter__(self) -> LocalPool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _processes(tasks: list[Task], workers: LocalPool, own: bool) -> Iterator[tuple[Case, dict[str, Any]]]:
    """Local worker processes; a pool broken by a dead worker is restarted twice for the rest.

    ``own``: the pool is this run's and ends with it; else the caller's, left running
    (the cases of this run that have not started are cancelled if it stops early).
    """
    from concurrent.futures import as_completed
    from concurrent.futures.process import BrokenProcessPool

    pending = list(tasks)
    for _attempt in range(3):
        broken: list[Task] = []
        futures: dict[Any, Task] = {}
        try:
            pool = workers.pool()
            with _main_not_reimported():  # the workers start on submit
                futures = {pool.submit(run_case, c.toml, c.key, out, keep): (c, out, keep) for c, out, keep in pending}
            for fut in as_completed(futures):
                task = futures.pop(fut)
                case = task[0]
                try:
                    yield case, fut.result()
                except BrokenProcessPool:
                    broken.append(task)
                except Exception as exc:  # pickling and the like: the case's failure, not the sweep's
                    yield case, error_result(case.key, exc)
        finally:
            if own or broken:
                workers.close()
            else:
                for fut in futures:
                    fut.cancel()
        if not broken:
            return
        pending = broken
    for case, _, _ in pending:
        yield (
            case,
            error_result(case.key, RuntimeError("a worker process died three times running the remaining cases")),
        )


def _dask(tasks: list[Task], client: Any) -> Iterator[tuple[Case, dict[str, Any]]]:
    from distributed import as_completed

    futures = {
        client.submit(run_case, c.toml, c.key, out, keep, key=f"drillvib-case-{c.key}", pure=False, retries=0): c
        for c, out, keep in tasks
    }
    try:
        for fut in as_completed(list(futures)):
            case = futures.pop(fut)
            try:
                res = fut.result()
            except Exception as exc:  # KilledWorker, a lost connection...: recorded, the sweep goes on
                res = error_result(case.key, exc)
            fut.release()
            yield case, res
    finally:
        for fut in futures:
            fut.cancel()


def check_executor(workers: int | None, scheduler: Any, write_on: str) -> None:
    """Refuse bad executor arguments before the folder is touched."""
    if write_on not in ("auto", "worker", "driver"):
        raise SweepError(f"write_on = {write_on!r}: must be 'auto', 'worker' or 'driver'")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 0):
        raise SweepError(f"workers = {workers!r}: must be an integer >= 0 (0: in this process)")
    if isinstance(scheduler, LocalPool) and workers is not None:
        raise SweepError("workers: a LocalPool has its own workers; do not give workers with it")
    if scheduler is None or scheduler == "local" or not isinstance(scheduler, str):
        return
    if scheduler == "local-cluster":
        if workers == 0:
            raise SweepError("scheduler 'local-cluster': workers must be >= 1")
    elif not re.fullmatch(r"(\w+://)?(\[[0-9a-fA-F:.]+\]|[^\s:/\[\]]+):\d+/?", scheduler):
        raise SweepError(
            f"scheduler = {scheduler!r}: must be None (local processes), 'local-cluster', "
            "an address such as 'tcp://host:8786', or a distributed.Client"
        )
    elif workers is not None:
        raise SweepError("workers: a Dask scheduler's cluster has its own workers; do not give workers with an address")


@contextlib.contextmanager
def executor(workers: int | None, scheduler: Any, write_on: str):
    """(name, run(tasks) -> iterator, whether workers write the files)."""
    check_executor(workers, scheduler, write_on)
    if scheduler is None or scheduler == "local":
        n = _cpu_count() if workers is None else workers
        on_worker = write_on != "driver"
        if n == 0:
            yield "in-process (serial)", _serial, on_worker
        else:
            yield f"local processes ({n})", lambda t: _processes(t, LocalPool(n), own=True), on_worker
        return
    if isinstance(scheduler, LocalPool):
        yield (
            f"local processes ({scheduler.workers}, shared)",
            lambda t: _processes(t, scheduler, own=False),
            (write_on != "driver"),
        )
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise SweepError("a Dask scheduler needs the 'distributed' package (pip install 'dask[distributed]')") from None
    with contextlib.ExitStack() as stack:
        if isinstance(scheduler, Client):
            client, name, local = scheduler, f"dask {getattr(scheduler.scheduler, 'address', 'client')}", True
        elif hasattr(scheduler, "scheduler_address"):  # a Cluster object
            client = stack.enter_context(Client(scheduler))
            name, local = f"dask {scheduler.scheduler_address}", True
        elif scheduler == "local-cluster":
            n = _cpu_count() if workers is None else workers
            with _main_not_reimported():
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
            stack.enter_context(cluster)
            client = stack.enter_context(Client(cluster))
            name, local = f"dask LocalCluster ({n} workers)", True
        elif isinstance(scheduler, str):
            try:
                client = stack.enter_context(Client(scheduler, timeout=30))
            except (OSError, TimeoutError) as exc:
                raise SweepError(f"scheduler {scheduler}: cannot connect ({type(exc).__name__}: {exc})") from None
            name, local = f"dask {scheduler}", False
        else:
            raise SweepError(
                f"scheduler = {scheduler!r}: must be None (local processes), 'local-cluster', "
                "an address such as 'tcp://host:8786', or a distributed.Client"
            )
        # remote workers may not see this folder: by default they send results back
        on_worker = write_on == "worker" or (write_on == "auto" and local)
        yield name, lambda t: _dask(t, client), on_worker
