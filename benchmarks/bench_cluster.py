"""Throughput on a real Dask cluster on localhost (issue 18, section 4): 1 and 2 workers.

Starts ``dask scheduler`` + N single-thread ``dask worker`` processes on 127.0.0.1 (the
tests' tests/support/cluster.py) and measures, against the same work in this process:

- the scheduler's overhead per task: a sweep of ``--tasks`` synthetic grasps (microseconds
  of work each; one grasp is one task), wall time / tasks;
- physics sweep throughput: ``--grasps`` real grasps of the mug (after a warm-up sweep
  that builds each worker's diagram, so the build is counted apart);
- ``reproduce``: the evaluation protocol on a synthetic 4-object ring (one task per
  training group).

    python -m benchmarks.bench_cluster
    python -m benchmarks.bench_cluster --workers 1,2 --tasks 400 --grasps 16

Run from the repository root. Prints a Markdown table (docs/scaling.md).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import platform
import tempfile
import time
from pathlib import Path


from haptic_drake.cli import main as cli
from haptic_drake.data import collect
from tests.support.cluster import real_cluster
from tests.support.synthetic import synthetic_grasp

SYNTHETIC = "tests.support.synthetic:synthetic_grasp"


def _sweep(out: Path, objects: str, poses: str, executor, grasp_fn=None) -> float:
    start = time.perf_counter()
    kwargs = {"grasp_fn": grasp_fn} if grasp_fn else {}
    collect(objects, poses, out, executor=executor, progress=False, force=True, **kwargs)
    return time.perf_counter() - start


def _reproduce(tmp: Path, train: Path, scheduler: str | None, tag: str) -> float:
    argv = ["reproduce", "--train", str(train), "--test", str(train), "--methods", "P", "PN",
            "--likelihoods", "votes", "--trials", "10", "--no-figures", "--no-progress",
            "--out", str(tmp / f"rep-{tag}")]
    if scheduler:
        argv += ["--scheduler", scheduler]
    start = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        assert cli(argv) == 0
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--workers", default="1,2")
    parser.add_argument("--tasks", type=int, default=400)
    parser.add_argument("--grasps", type=int, default=16)
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} CPUs, python "
          f"{platform.python_version()}; load average {os.getloadavg()[0]:.2f} at start\n")
    objects_syn = "mug,tuna_can,bowl,foam_brick"
    with tempfile.TemporaryDirectory() as name:
        tmp = Path(name)
        train = tmp / "train.npz"
        collect(objects_syn, "ring:36", train, grasp_fn=synthetic_grasp, progress=False)
        rows = []
        local_syn = _sweep(tmp / "l.npz", "mug", f"ring:{args.tasks}", None, synthetic_grasp)
        local_phys = _sweep(tmp / "lp.npz", "mug", f"ring:{args.grasps}", None)
        local_rep = _reproduce(tmp, train, None, "local")
        rows.append(("in-process", local_syn, local_phys, None, local_rep))
        for n in (int(w) for w in args.workers.split(",")):
            from distributed import Client

            (tmp / f"c{n}").mkdir()
            start = time.perf_counter()
            with real_cluster(tmp / f"c{n}", workers=n) as cluster:
                up = time.perf_counter() - start
                with Client(cluster.address, timeout=60) as client:
                    ex = client.get_executor()
                    syn = _sweep(tmp / f"s{n}.npz", "mug", f"ring:{args.tasks}", ex, synthetic_grasp)
                    warm = _sweep(tmp / f"w{n}.npz", "mug", f"ring:{2 * n}", ex)
                    phys = _sweep(tmp / f"p{n}.npz", "mug", f"ring:{args.grasps}", ex)
                rep = _reproduce(tmp, train, cluster.address, f"c{n}")
            rows.append((f"{n} worker(s) (cluster up in {up:.1f} s; warm-up {warm:.1f} s)",
                         syn, phys, n, rep))
    print(f"| run | synthetic sweep: ms / task ({args.tasks} tasks) | physics: s / grasp "
          f"({args.grasps} mug grasps) | grasps / s | reproduce (2 methods x 3 "
          "explorations x 4 objects x 10 trials) s |")
    print("|---|---|---|---|---|")
    for label, syn, phys, _, rep in rows:
        print(f"| {label} | {1e3 * syn / args.tasks:.2f} | {phys / args.grasps:.3f} | "
              f"{args.grasps / phys:.2f} | {rep:.1f} |")
    print(f"\nload average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
