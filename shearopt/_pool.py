"""Local worker pools whose processes never outlive their parent.

Each worker (spawned, so no state is inherited from a threaded parent) asks the
Linux kernel to kill it when its parent dies (``prctl(PR_SET_PDEATHSIG,
SIGKILL)``) and also runs a watchdog thread that exits when its parent process id
changes (other POSIX systems). A killed sweep therefore leaves no workers behind:
they would otherwise hold the dead command's stdout and stderr and keep a
``| tee`` or a CI log open. The CLI turns SIGTERM into a normal exit, so the pool
is shut down on the way out.

A script without ``if __name__ == "__main__":`` re-runs itself in every spawned
worker; the pool then breaks, and :func:`explain_broken_pool` turns the
``BrokenProcessPool`` into a message that says what to do.
"""

from __future__ import annotations

import concurrent.futures as cf
import ctypes
import multiprocessing as mp
import os
import signal
import threading
import time

__all__ = ["process_pool", "shutdown_pool", "explain_broken_pool"]

_PR_SET_PDEATHSIG = 1


def _watchdog(parent: int) -> None:
    while True:
        if os.getppid() != parent:
            os._exit(1)
        time.sleep(0.25)


def _worker_init(parent: int, blas_threads: int | None = None) -> None:
    if blas_threads is not None:
        # the workers share the cores: one BLAS thread each (OpenBLAS's default, one
        # thread per core in every worker, oversubscribes them and made the report's
        # sections 1.5-2x slower in parallel than alone, measured)
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=blas_threads)
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass
    if os.getppid() != parent:  # the parent died before we got here
        os._exit(1)
    threading.Thread(target=_watchdog, args=(parent,), daemon=True).start()
    # a worker ignores Ctrl-C: the parent decides (and shuts the pool down)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def process_pool(
    max_workers: int | None = None, sharing: int | None = None
) -> cf.ProcessPoolExecutor:
    """A spawn-context process pool whose workers die with this process; each worker's
    BLAS uses its share of the cores: cpu_count // ``sharing`` (the processes computing
    at once; default the workers), at least 1."""
    n = max_workers or os.cpu_count() or 1
    share = max(n, sharing or n)
    return cf.ProcessPoolExecutor(
        max_workers=n,
        mp_context=mp.get_context("spawn"),
        initializer=_worker_init,
        initargs=(os.getpid(), max(1, (os.cpu_count() or 1) // share)),
    )


def shutdown_pool(pool: cf.ProcessPoolExecutor) -> None:
    """Cancel pending work and stop the workers now (do not wait for running chunks)."""
    procs = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    deadline = time.monotonic() + 3.0
    for p in procs:
        p.join(max(0.0, deadline - time.monotonic()))
        if p.is_alive():
            p.kill()


def explain_broken_pool(exc: BaseException) -> RuntimeError:
    return RuntimeError(
        "the worker processes of the default pool died before finishing "
        f"({exc.__class__.__name__}). If this runs from a script, put the call under "
        "`if __name__ == '__main__':` (worker processes are spawned and re-import the "
        "script), or pass executor='serial'."
    )


def is_broken(exc: BaseException) -> bool:
    from concurrent.futures.process import BrokenProcessPool

    return isinstance(exc, BrokenProcessPool)
