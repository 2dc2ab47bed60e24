"""A real Dask cluster on localhost: a ``dask scheduler`` and two ``dask worker`` processes,
started as a user would start them on many machines, with ``collect --scheduler`` and
``reproduce --scheduler`` pointed at it; the results equal the local run's.

The cluster (tests/support/cluster.py) is torn down in a ``finally`` even on failure,
and its processes exit when this test process dies: nothing is orphaned.
"""

from __future__ import annotations

import contextlib
import io
import json
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from haptic_drake.cli import main
from haptic_drake.data import collect, load
from haptic_drake.data.sweep import GRASPS_DIR, SweepError, parts_dir
from tests.support.cluster import START_TIMEOUT_S, STOP_TIMEOUT_S, Cluster, real_cluster
from tests.support.synthetic import synthetic_grasp

pytestmark = pytest.mark.slow

SYNTHETIC = "tests.support.synthetic:synthetic_grasp"


@pytest.fixture(scope="module")
def cluster(tmp_path_factory) -> Iterator[Cluster]:
    with real_cluster(tmp_path_factory.mktemp("cluster")) as c:
        yield c


def _collect_cli(out: Path, *extra: str) -> int:
    return main(["collect", "--objects", "mug,tuna_can,bowl", "--poses", "ring:12",
                 "--grasp-fn", SYNTHETIC, "--chunk-size", "5", "--no-progress",
                 "--out", str(out), *extra])


def test_collect_on_a_real_cluster_equals_the_local_run(cluster, tmp_path):
    assert _collect_cli(tmp_path / "local.npz") == 0
    assert _collect_cli(tmp_path / "remote.npz", "--scheduler", cluster.address) == 0
    local, remote = load(tmp_path / "local.npz"), load(tmp_path / "remote.npz")
    assert remote.equals(local)  # every field, entry by entry
    assert len(remote.status) == 36


def test_physics_grasps_on_a_real_cluster_equal_the_local_run(cluster, tmp_path):
    """A real Drake grasp on each worker; bit-identical rows on one machine."""
    local = collect(["061_foam_brick"], "ring:2", tmp_path / "local.npz", chunk_size=1,
                    progress=False, actions=["spread0"])
    assert main(["collect", "--objects", "061_foam_brick", "--poses", "ring:2", "--actions",
                 "spread0", "--chunk-size", "1", "--no-progress", "--out", str(tmp_path / "remote.npz"),
                 "--scheduler", cluster.address]) == 0
    remote = load(tmp_path / "remote.npz")
    assert list(remote.status) == ["ok"] * 2
    assert remote.equals(local)


def test_reproduce_on_a_real_cluster_equals_the_local_run(cluster, tmp_path):
    train = tmp_path / "train.npz"
    assert main(["collect", "--objects", "mug,tuna_can,bowl,foam_brick", "--poses", "ring:24",
                 "--grasp-fn", SYNTHETIC, "--no-progress", "--out", str(train)]) == 0
    argv = ["reproduce", "--train", str(train), "--test", str(train), "--methods", "P",
            "--likelihoods", "votes", "--explorations", "passive", "active", "--trials", "3",
            "--no-figures", "--no-progress"]
    with contextlib.redirect_stdout(io.StringIO()):
        assert main([*argv, "--out", str(tmp_path / "local")]) == 0
        assert main([*argv, "--out", str(tmp_path / "remote"), "--scheduler",
                     cluster.address]) == 0
    local = json.loads((tmp_path / "local" / "summary.json").read_text())
    remote = json.loads((tmp_path / "remote" / "summary.json").read_text())
    assert remote == local
    assert len(local["cells"]) == 2


def _kill_worker_mid_sweep(c: Cluster, out: Path, config: str, **kwargs):
    """Run a 24-grasp sweep on ``c``, SIGKILLing worker 0 once 4 grasps are saved; returns
    the sweep's database (or raises its error) and the workers the scheduler still has."""
    from distributed import Client

    parts = parts_dir(out)
    killed = threading.Event()

    def finished() -> int:
        """Grasps saved so far: whole chunks (5 each) and single grasps' files."""
        with contextlib.suppress(FileNotFoundError):  # files come and go meanwhile
            return 5 * len(list(parts.glob("*.npz"))) + len(list((parts / GRASPS_DIR).iterdir()))
        return 0

    def kill_when_started() -> None:
        deadline = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < deadline:
            if finished() >= 4:
                c.kill_worker(0)
                killed.set()
                return
            time.sleep(0.01)

    killer = threading.Thread(target=kill_when_started, daemon=True)
    killer.start()
    try:
        with Client(c.address, timeout=START_TIMEOUT_S) as client:
            return collect("mug,tuna_can", "ring:12", out, executor=client.get_executor(),
                           grasp_fn=synthetic_grasp, config=config, chunk_size=5,
                           progress=False, **kwargs)
    finally:
        killer.join(STOP_TIMEOUT_S)
        assert killed.is_set(), "the sweep ended before a worker could be killed"
        assert c.workers[0].poll() is not None


def _survivors(address: str) -> int:
    """Workers the scheduler knows, once it has dropped the dead one (bounded wait)."""
    from distributed import Client

    with Client(address, timeout=START_TIMEOUT_S) as client:
        deadline = time.monotonic() + STOP_TIMEOUT_S
        while len(client.scheduler_info()["workers"]) > 1 and time.monotonic() < deadline:
            time.sleep(0.05)
        return len(client.scheduler_info()["workers"])


SLOW = "synthetic_delay_s: 0.03\nsynthetic_no_contact_fraction: 0.25\n"


@pytest.fixture(scope="module")
def slow_local(tmp_path_factory):
    """The kill tests' sweep, run here (the reference)."""
    return collect("mug,tuna_can", "ring:12", tmp_path_factory.mktemp("local") / "local.npz",
                   grasp_fn=synthetic_grasp, config=SLOW, chunk_size=5, progress=False)


def test_a_worker_killed_mid_sweep_leaves_the_sweep_to_the_other(tmp_path, slow_local):
    """SIGKILL one of two workers while grasps run: the scheduler gives its grasps to the
    survivor and the sweep finishes, equal to the local run (docs/scaling.md)."""
    out = tmp_path / "remote.npz"
    with real_cluster(tmp_path) as c:
        remote = _kill_worker_mid_sweep(c, out, SLOW)
        assert _survivors(c.address) == 1
    assert remote.equals(slow_local)
    assert load(out).equals(slow_local) and not parts_dir(out).exists()
    np.testing.assert_array_equal(np.bincount(remote.object_index), [12, 12])


def test_a_sweep_dask_gives_up_on_stops_clearly_and_resume_finishes_it(tmp_path, slow_local):
    """With ``allowed-failures`` 0 (Dask's default is 3), the grasp that was on the killed
    worker fails as KilledWorker: the sweep stops with the message that says what is
    saved and to resume, and ``resume`` on the surviving worker finishes it whole."""
    out = tmp_path / "remote.npz"
    env = {"DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "0"}
    with real_cluster(tmp_path, env=env) as c:
        with pytest.raises(SweepError, match=r"KilledWorker.* grasps are saved in .*resume=True"):
            _kill_worker_mid_sweep(c, out, SLOW)
        assert parts_dir(out).exists() and not out.exists()
        from distributed import Client

        with Client(c.address, timeout=START_TIMEOUT_S) as client:
            resumed = collect("mug,tuna_can", "ring:12", out, executor=client.get_executor(),
                              grasp_fn=synthetic_grasp, config=SLOW, chunk_size=5,
                              progress=False, resume=True)
    assert resumed.equals(slow_local)
    assert load(out).equals(slow_local) and not parts_dir(out).exists()
