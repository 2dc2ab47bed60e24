"""A real Dask cluster on localhost for tests and benchmarks: ``real_cluster`` starts a
``dask scheduler`` and single-thread ``dask worker`` processes on 127.0.0.1 (free ports),
as a user starts them on many machines, and tears them down in a ``finally``.

Every process is started in its own session and killed by its group; a preload
(tests/support/cluster_preload.py) makes each exit when the process that started them
dies, and the workers exit when the scheduler goes (``--death-timeout``): nothing is
orphaned.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
START_TIMEOUT_S = 60.0
"""Bound on starting the cluster (a scheduler and its workers come up in 2-5 s)."""
STOP_TIMEOUT_S = 10.0


@dataclass
class Cluster:
    address: str
    scheduler: subprocess.Popen
    workers: list[subprocess.Popen]

    def kill_worker(self, k: int) -> None:
        """SIGKILL worker k (no goodbye to the scheduler: a machine that dies)."""
        _kill_group(self.workers[k], signal.SIGKILL)
        self.workers[k].wait(STOP_TIMEOUT_S)


def _kill_group(process: subprocess.Popen, sig: int) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, sig)  # its own session: its group is it and its children


def _stop(process: subprocess.Popen) -> None:
    if process.poll() is None:
        _kill_group(process, signal.SIGTERM)
        try:
            process.wait(STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            _kill_group(process, signal.SIGKILL)
            process.wait(STOP_TIMEOUT_S)
    _kill_group(process, signal.SIGKILL)  # any child left in its group


@contextlib.contextmanager
def real_cluster(tmp: Path, workers: int = 2,
                 env: dict[str, str] | None = None) -> Iterator[Cluster]:
    """A scheduler on a free port of 127.0.0.1 and ``workers`` single-thread workers;
    ``env`` adds variables to theirs (Dask reads its config from ``DASK_*`` ones)."""
    extra = env or {}
    from distributed import Client

    env = {**os.environ, **extra, "HAPTIC_TEST_PARENT_PID": str(os.getpid()),
           "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    common = dict(cwd=ROOT, env=env, start_new_session=True, stdin=subprocess.DEVNULL)
    preload = ["--preload", "tests.support.cluster_preload"]
    scheduler_file = tmp / "scheduler.json"
    log = (tmp / "cluster.log").open("w")
    processes: list[subprocess.Popen] = []
    try:
        scheduler = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
             "--port", "0", "--no-dashboard", "--scheduler-file", str(scheduler_file),
             *preload], stdout=log, stderr=subprocess.STDOUT, **common)
        processes.append(scheduler)
        deadline = time.monotonic() + START_TIMEOUT_S
        while not scheduler_file.exists():
            assert scheduler.poll() is None, f"dask scheduler exited: {_log(tmp)}"
            assert time.monotonic() < deadline, f"no scheduler after {START_TIMEOUT_S} s"
            time.sleep(0.05)
        time.sleep(0.1)  # the file is written whole (json.dump), but let it be closed
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        started = []
        for k in range(workers):
            started.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", address,
                 "--nthreads", "1", "--nworkers", "1", "--no-nanny", "--host", "127.0.0.1",
                 "--no-dashboard", "--name", f"w{k}", "--death-timeout", "20", *preload],
                stdout=log, stderr=subprocess.STDOUT, **common))
            processes.append(started[-1])
        with Client(address, timeout=START_TIMEOUT_S) as client:
            client.wait_for_workers(workers, timeout=START_TIMEOUT_S)
        yield Cluster(address, scheduler, started)
    finally:
        for process in reversed(processes):  # workers first, then the scheduler
            _stop(process)
        log.close()


def _log(tmp: Path) -> str:
    return (tmp / "cluster.log").read_text()[-2000:]
