"""``reproduce --out X`` is written whole or not at all: a Ctrl-C, a SIGKILL or a full disk
while the run is written leaves X as it was (an earlier run, unmixed), and what the
command says about it is true. Runs are tiny (one object, one passive cell, a trial or
two on the committed ring) so that each test takes about a second."""

from __future__ import annotations

import errno
import os
import shutil
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from haptic_drake.cli import main

ROOT = Path(__file__).resolve().parents[2]
RING = str(ROOT / "data" / "grasps_ring360.npz")
TINY = ["reproduce", "--train", RING, "--test", "ring", "--methods", "P", "--likelihoods",
        "votes", "--explorations", "passive", "--objects", "mug", "--no-progress"]


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.fixture(scope="module")
def earlier_run(tmp_path_factory):
    """A complete run (one trial, with figures), made once."""
    out = tmp_path_factory.mktemp("earlier") / "X"
    assert main([*TINY, "--trials", "1", "--out", str(out)]) == 0
    return out


@pytest.fixture
def earlier(earlier_run, tmp_path):
    """X, alone in its folder, holding a copy of the earlier run; and its bytes."""
    out = tmp_path / "X"
    shutil.copytree(earlier_run, out)
    return out, snapshot(out)


def _leftovers(out: Path) -> list[str]:
    return sorted(p.name for p in out.parent.iterdir() if p.name != out.name)


def test_ctrl_c_while_writing_leaves_the_earlier_run_intact_and_says_so(
        earlier, monkeypatch, capsys):
    """The interrupt comes after summary.json and the CSVs of the new run are written."""
    import haptic_drake.evaluation.report as report

    out, before = earlier
    real = report.write_tables

    def tables_then_ctrl_c(summary, folder):
        real(summary, folder)
        raise KeyboardInterrupt

    monkeypatch.setattr(report, "write_tables", tables_then_ctrl_c)
    assert main([*TINY, "--trials", "2", "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert err == f"haptic-drake: interrupted; nothing was written ({out} is as it was)\n"
    assert snapshot(out) == before  # not one file of the new run, none of the old lost
    assert _leftovers(out) == []


def test_ctrl_c_while_a_sweep_writes_leaves_the_folder_as_it_was(earlier, monkeypatch, capsys):
    import haptic_drake.evaluation.sweep_report as sweep_report

    out, before = earlier

    def ctrl_c(rows, kind):
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep_report, "sweep_figure", ctrl_c)  # after its .json and .csv
    assert main([*TINY, "--trials", "1", "--sweep", "noise", "--out", str(out)]) == 130
    assert "nothing was written" in capsys.readouterr().err
    assert snapshot(out) == before and _leftovers(out) == []


def test_a_full_disk_while_writing_is_one_line_and_leaves_the_earlier_run(
        earlier, monkeypatch, capsys):
    import haptic_drake.fileio as fileio

    out, before = earlier

    def disk_fills(self, f):
        f.write(self.data[: len(self.data) // 2])
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(fileio._Bytes, "__call__", disk_fills)
    assert main([*TINY, "--trials", "2", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"haptic-drake: error: cannot write {out / 'summary.json'}: "
                          "the disk is full (")
    assert " free; the file needs " in err
    assert snapshot(out) == before and _leftovers(out) == []


def test_a_finished_run_replaces_the_earlier_one_whole(earlier, capsys):
    """No figure of the earlier run stays beside the tables of a --no-figures run."""
    out, before = earlier
    assert main([*TINY, "--trials", "2", "--no-figures", "--out", str(out)]) == 0
    after = snapshot(out)
    assert not any(name.endswith(".png") for name in after)
    assert after["summary.json"] != before["summary.json"]
    assert _leftovers(out) == []


def test_a_folder_holding_other_files_is_refused_before_any_work(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    assert main([*TINY, "--trials", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("haptic-drake: error: --out ") and "notes.txt" in err
    assert snapshot(out) == {"notes.txt": b"keep me"}


def test_sigkill_while_writing_leaves_the_earlier_run_and_a_named_partial_folder(earlier):
    """A killed run cannot clean up; what it leaves says what it is and whose."""
    out, before = earlier
    script = textwrap.dedent(f"""
        import os, signal, sys
        import haptic_drake.evaluation.report as report
        from haptic_drake.cli import main
        real = report.write_tables
        def tables_then_kill(summary, folder):
            real(summary, folder)
            os.kill(os.getpid(), signal.SIGKILL)
        report.write_tables = tables_then_kill
        sys.exit(main({[*TINY, "--trials", "2", "--out", str(out)]!r}))
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], cwd=ROOT, stderr=subprocess.PIPE,
                            stdout=subprocess.DEVNULL,
                            env={**os.environ, "DRAKE_ALLOW_NETWORK": "package_map"})
    stderr = proc.communicate()[1]
    assert proc.returncode == -signal.SIGKILL, stderr.decode()
    assert snapshot(out) == before
    assert _leftovers(out) == [f".X.partial-{proc.pid}"]
    partial = out.parent / f".X.partial-{proc.pid}"
    assert "summary.json" in snapshot(partial)


@pytest.mark.parametrize("extra, words", [
    (["--trials", "100000000000"], ["100,000,000,000", "at most 1,000,000"]),
    (["--budget", "100000000000"], ["100000000000", "100,000 grasps"]),
    (["--trials", "100000", "--sweep", "noise"], ["sweep points", "at most 1,000,000"]),
])
def test_counts_a_run_could_never_finish_are_refused_with_the_limit(
        tmp_path, capsys, extra, words):
    out = tmp_path / "never"
    assert main([*TINY, "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith("haptic-drake: error: ") and err.count("\n") == 1, err
    for word in words:
        assert word in err, (word, err)
    assert not out.exists()
