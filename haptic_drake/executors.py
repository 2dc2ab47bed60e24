"""Local worker pools for the parallel jobs (the grasp sweep, the evaluation protocol).

Both run on any ``concurrent.futures.Executor``; when none is given they make one here:
spawned processes (forking a process that already runs Drake's threads can hang) that
ignore Ctrl-C, so the parent alone handles an interrupt and stops them with
:func:`stop_local_pool`, and that exit when the parent dies (``kill -9`` of the main
process gives it no chance to stop them; an orphaned worker would otherwise go on with
its queued work, then sleep forever holding its memory).
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import contextmanager

PARENT_POLL_SECONDS = 0.5
"""How often a worker checks that its parent still lives (where the kernel cannot tell it)."""
_PR_SET_PDEATHSIG = 1  # from <linux/prctl.h>


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _exit_if_orphaned(parent_pid: int) -> None:
    """Poll the parent pid; when the parent dies the worker is re-parented: exit at once."""
    while True:
        if os.getppid() != parent_pid:
            os._exit(1)  # no cleanup: nobody is left to take the results
        time.sleep(PARENT_POLL_SECONDS)


def exit_with_parent(parent_pid: int) -> None:
    """Make this process exit when ``parent_pid`` (its parent) dies, however it dies.

    On Linux the kernel sends SIGTERM at the parent's death (``PR_SET_PDEATHSIG``); a
    daemon thread polling ``os.getppid()`` covers other systems, and the moment between
    the parent's death and this call.
    """
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
        except (OSError, AttributeError):  # no prctl: the thread below still works
            pass
    if os.getppid() != parent_pid:
        os._exit(1)
    threading.Thread(
        target=_exit_if_orphaned, args=(parent_pid,), name="exit-with-parent", daemon=True
    ).start()


def _init_worker(parent_pid: int) -> None:
    """Worker initializer: Ctrl-C is the parent's to handle; the parent's death ends us."""
    _ignore_sigint()
    exit_with_parent(parent_pid)


def local_process_pool(workers: int) -> ProcessPoolExecutor:
    """``workers`` spawned processes that leave Ctrl-C to the parent and die with it."""
    return ProcessPoolExecutor(
        workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_init_worker,
        initargs=(os.getpid(),),
    )


def stop_local_pool(executor: Executor) -> None:
    """Terminate a local pool's workers at once, rather than let them finish the work
    queued to them (``terminate_workers`` is public only from Python 3.14)."""
    terminate = getattr(executor, "terminate_workers", None)
    if terminate is not None:
        terminate()
    else:
        for process in list((getattr(executor, "_processes", None) or {}).values()):
            if process.is_alive():
                process.terminate()
    executor.shutdown(wait=False, cancel_futures=True)


@contextmanager
def executor_for(executor: Executor | None, workers: int) -> Iterator[tuple[Executor, list[Future]]]:
    """The given executor, or a local pool of ``workers`` that this context owns; yields
    it with a list for the submitted futures.

    On leaving: a caller's executor keeps running, but our futures are cancelled; an
    owned pool is shut down after success, and its workers are stopped at once after an
    error or Ctrl-C (rather than left to finish the work queued to them).
    """
    own = executor is None
    pool = local_process_pool(workers) if own else executor
    futures: list[Future] = []
    try:
        yield pool, futures
    except BaseException:
        if own:
            stop_local_pool(pool)  # (cancelling our futures first trips CPython's pool manager)
        else:
            for future in futures:
                future.cancel()
        raise
    if own:
        pool.shutdown(wait=True)
    else:
        for future in futures:
            future.cancel()
