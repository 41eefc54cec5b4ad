"""Atomic files and directories: a replace leaves a whole directory under the name, and what dead
processes left behind is finished or removed by the next write."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from sensors import atomic
from sensors.atomic import atomic_dir, recover


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def _make(path, text):
    path.mkdir(parents=True)
    (path / "data.txt").write_text(text)


def test_replace_swaps_in_the_new_directory_and_leaves_nothing_beside_it(tmp_path):
    final = tmp_path / "ds"
    with atomic_dir(final) as tmp:
        (tmp / "data.txt").write_text("old")
    with atomic_dir(final, overwrite=True) as tmp:
        (tmp / "data.txt").write_text("new")
        assert tmp.name.startswith(f".ds.partial-{os.getpid()}-")
        assert (final / "data.txt").read_text() == "old"          # untouched until the new one is whole
    assert (final / "data.txt").read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["ds"]


def test_the_two_rename_fallback_also_ends_with_one_whole_directory(tmp_path, monkeypatch):
    monkeypatch.setattr(atomic, "_exchange", lambda a, b: False)
    final = tmp_path / "ds"
    _make(final, "old")
    with atomic_dir(final, overwrite=True) as tmp:
        (tmp / "data.txt").write_text("new")
    assert (final / "data.txt").read_text() == "new" and len(list(tmp_path.iterdir())) == 1


def test_a_failure_keeps_the_old_directory(tmp_path):
    final = tmp_path / "ds"
    _make(final, "old")
    with pytest.raises(RuntimeError):
        with atomic_dir(final, overwrite=True) as tmp:
            (tmp / "data.txt").write_text("half")
            raise RuntimeError("boom")
    assert (final / "data.txt").read_text() == "old" and len(list(tmp_path.iterdir())) == 1


def test_leftovers_of_dead_processes_are_removed_and_live_ones_kept(tmp_path):
    dead = _dead_pid()
    _make(tmp_path / f".ds.partial-{dead}-abc", "half")
    _make(tmp_path / f".ds.partial-{os.getpid()}-xyz", "mine, still being written")
    _make(tmp_path / f".other.partial-{dead}-abc", "another dataset's")
    with atomic_dir(tmp_path / "ds") as tmp:
        (tmp / "data.txt").write_text("new")
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == sorted(["ds", f".ds.partial-{os.getpid()}-xyz", f".other.partial-{dead}-abc"])


@pytest.mark.parametrize("stage", ["before_swap", "mid_swap"])
def test_a_replace_killed_between_renames_is_finished_by_the_next_run(tmp_path, stage):
    dead = _dead_pid()
    final = tmp_path / "ds"
    _make(tmp_path / f".ds.ready-{dead}", "new")
    if stage == "before_swap":
        _make(final, "old")                                        # the old one still has the name
        recover(final)
        assert (final / "data.txt").read_text() == "old"
    else:
        _make(tmp_path / f".ds.old-{dead}", "old")                 # the name pointed at nothing
        recover(final)
        assert (final / "data.txt").read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["ds"]


def test_an_old_copy_alone_is_restored(tmp_path):
    dead = _dead_pid()
    _make(tmp_path / f".ds.old-{dead}", "old")
    recover(tmp_path / "ds")
    assert (tmp_path / "ds" / "data.txt").read_text() == "old"
