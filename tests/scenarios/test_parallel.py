"""The one process pool: results in item order, the same in one process or several, failures propagate."""

from __future__ import annotations

import os
import types

import pytest

from scenarios.parallel import mp_context, parallel_map
from sensors.errors import InputError


def _square_and_pid(x, offset=0):
    return x * x + offset, os.getpid()


def _fail_on(x, bad):
    if x == bad:
        raise InputError("task", None, f"bad item {x}")
    return x


def test_in_process_and_pool_give_the_same_results_in_order():
    items = [(k, 1) for k in range(7)]
    here = parallel_map(_square_and_pid, items, workers=1)
    pooled = parallel_map(_square_and_pid, items, workers=2)
    assert [r[0] for r in here] == [r[0] for r in pooled] == [k * k + 1 for k in range(7)]
    assert {r[1] for r in here} == {os.getpid()}
    assert os.getpid() not in {r[1] for r in pooled}  # the pool really ran them elsewhere


def test_on_result_sees_every_item_and_can_stop_the_run():
    seen = []
    parallel_map(_fail_on, [(k, -1) for k in range(5)], workers=1, on_result=lambda k, r: seen.append((k, r)))
    assert sorted(seen) == [(k, k) for k in range(5)]

    def stop(k, r):
        raise RuntimeError(f"stop at {k}")

    with pytest.raises(RuntimeError, match="stop at 0"):
        parallel_map(_fail_on, [(k, -1) for k in range(5)], workers=1, on_result=stop)


@pytest.mark.parametrize("workers", [1, 2])
def test_a_failing_task_raises_its_own_error(workers):
    with pytest.raises(InputError, match="bad item 3"):
        parallel_map(_fail_on, [(k, 3) for k in range(6)], workers=workers)


def test_weights_must_match_the_items():
    with pytest.raises(ValueError, match="3 weights for 2 items"):
        parallel_map(_fail_on, [(1, 0), (2, 0)], weights=[1, 1, 1])


def test_one_policy_fork_unless_other_threads_run(monkeypatch):
    import scenarios.parallel as par

    import sys

    monkeypatch.setattr(par.threading, "active_count", lambda: 1)
    monkeypatch.delitem(sys.modules, "cv2", raising=False)
    assert mp_context().get_start_method() == "fork"
    monkeypatch.setitem(sys.modules, "cv2", types.ModuleType("cv2"))    # OpenCV's pool is not fork-safe
    assert mp_context().get_start_method() == "forkserver"
    monkeypatch.delitem(sys.modules, "cv2")
    monkeypatch.setattr(par.threading, "active_count", lambda: 3)
    assert mp_context().get_start_method() == "forkserver"
    assert [r[0] for r in parallel_map(_square_and_pid, [(2,), (3,)], workers=2)] == [4, 9]


def test_progress_bars_start_no_thread():
    import threading

    from tqdm import tqdm

    before = threading.active_count()
    with tqdm(total=3) as bar:
        bar.update()
        assert threading.active_count() == before


def _die_once(k, marker_dir):
    """Task ``k``; task 2 kills its own worker process the first time it runs."""
    import os
    import signal
    from pathlib import Path

    marker = Path(marker_dir) / f"ran-{k}"
    if k == 2 and not marker.exists():
        marker.touch()
        os.kill(os.getpid(), signal.SIGKILL)
    marker.touch()
    return k * k


def test_a_dead_worker_has_its_unfinished_tasks_run_again(tmp_path, capsys):
    import concurrent.futures as cf

    seen = []
    out = parallel_map(_die_once, [(k, str(tmp_path)) for k in range(6)], workers=2, retries=1,
                       on_result=lambda k, r: seen.append(k))
    assert out == [k * k for k in range(6)]
    assert sorted(seen) == list(range(6))                  # every result reported exactly once
    assert "a worker process died" in capsys.readouterr().err
    for p in tmp_path.iterdir():
        p.unlink()
    with pytest.raises(cf.process.BrokenProcessPool):      # without retries the broken pool propagates
        parallel_map(_die_once, [(k, str(tmp_path)) for k in range(6)], workers=2)


_CALLS = {"n": 0}
"""Hidden state a task leaves behind in its process (what OpenCV's MIL tracker does)."""


def _count_calls(x):
    _CALLS["n"] += 1
    return x, os.getpid(), _CALLS["n"]


@pytest.mark.parametrize("workers", [1, 2])
def test_fresh_gives_every_item_a_process_of_its_own(workers):
    _CALLS["n"] = 0
    out = parallel_map(_count_calls, [(k,) for k in range(4)], workers=workers, fresh=True)
    assert [x for x, _, _ in out] == [0, 1, 2, 3]
    assert len({pid for _, pid, _ in out} | {os.getpid()}) == 5      # four new processes, none of them this one
    assert [n for _, _, n in out] == [1, 1, 1, 1]                     # no task sees another's state
    assert _CALLS["n"] == 0
    shared = parallel_map(_count_calls, [(k,) for k in range(3)], workers=1)
    assert [n for _, _, n in shared] == [1, 2, 3]                     # in one process the state carries over


def _worker_malloc_setting():
    import os

    return os.environ.get("MALLOC_TRIM_THRESHOLD_")


def test_local_cluster_leaves_this_process_environment_and_its_workers_malloc_alone(monkeypatch):
    """Dask's nannies write MALLOC_TRIM_THRESHOLD_ (and thread limits) into the starting process's environment,
    which slowed every later subprocess's frame generation 2.5x; the project's cluster puts it back, and its
    workers run without the setting."""
    import os

    from dask.distributed import Client

    from scenarios.parallel import local_cluster

    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    monkeypatch.setenv("DF_TEST_MARKER", "kept")
    before = dict(os.environ)
    with local_cluster(1) as cluster:
        assert dict(os.environ) == before
        with Client(cluster) as client:
            assert list(client.run(_worker_malloc_setting).values()) == [None]
            # no stack sampler (its profiles go only to the dashboard, which is not started), a slow latency probe
            assert list(client.run(_worker_bookkeeping).values()) == [(False, False, 1.0)]
    assert dict(os.environ) == before


def _worker_bookkeeping(dask_worker):
    import dask

    return (dask.config.get("distributed.worker.profile.enabled"), "profile" in dask_worker.periodic_callbacks,
            dask_worker._tick_interval)
