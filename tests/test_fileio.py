"""``folder_written_whole``: the folder is the new one whole or the old one untouched, and a
Ctrl-C during the swap neither stops it halfway nor gets lost."""

from __future__ import annotations

import os
import signal

import pytest

import haptic_drake.fileio as fileio
from haptic_drake.fileio import InterruptedAfterWrite, folder_written_whole


def _earlier(tmp_path):
    out = tmp_path / "X"
    out.mkdir()
    (out / "summary.json").write_text("old")
    return out


def test_a_ctrl_c_between_the_two_renames_waits_and_says_the_run_is_written(tmp_path,
                                                                            monkeypatch):
    out = _earlier(tmp_path)
    real_rename, calls = os.rename, []

    def rename_then_ctrl_c(src, dst):
        calls.append(dst)
        real_rename(src, dst)
        if len(calls) == 1:  # X moved aside, the new folder not in yet
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(fileio.os, "rename", rename_then_ctrl_c)
    with pytest.raises(InterruptedAfterWrite) as caught:
        with folder_written_whole(out) as stage:
            (stage / "summary.json").write_text("new")
    assert caught.value.path == out
    assert (out / "summary.json").read_text() == "new"
    assert sorted(os.listdir(tmp_path)) == ["X"]


def test_a_failed_swap_puts_the_earlier_folder_back(tmp_path, monkeypatch):
    out = _earlier(tmp_path)
    real_rename, calls = os.rename, []

    def second_rename_fails(src, dst):
        calls.append(dst)
        if len(calls) == 2:
            raise OSError(5, "Input/output error")
        real_rename(src, dst)

    monkeypatch.setattr(fileio.os, "rename", second_rename_fails)
    with pytest.raises(OSError, match="Input/output"):
        with folder_written_whole(out) as stage:
            (stage / "summary.json").write_text("new")
    assert (out / "summary.json").read_text() == "old"
    assert sorted(os.listdir(tmp_path)) == ["X"]


def test_a_symlinked_folder_is_replaced_where_it_points(tmp_path):
    real = _earlier(tmp_path)
    link = tmp_path / "link"
    link.symlink_to(real)
    with folder_written_whole(link) as stage:
        (stage / "summary.json").write_text("new")
    assert link.is_symlink() and (link / "summary.json").read_text() == "new"
    assert sorted(os.listdir(tmp_path)) == ["X", "link"]
