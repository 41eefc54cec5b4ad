"""``depthfusion sweep``: sweep-file validation, executors (in-process, process pool, Dask) and outputs."""

from __future__ import annotations

import csv
import json
import textwrap
import types
from typing import Literal

import pytest

from scenarios import DATA_DIR, cli
from scenarios import sweep as sw
from scenarios.experiments.base import ExperimentConfig
from sensors.errors import InputError

PF = "ir-feedback-pf"


def _write(tmp_path, text: str, name: str = "s.toml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text), encoding="utf-8")
    return p


# ---------------------------------------------------------------------------
# a fake, instant experiment (tasks run in-process: --workers 1)


class FakeConfig(ExperimentConfig):
    gain: float = 1.0
    count: int = 3
    mode: Literal["a", "b"] = "a"
    double: bool = False
    items: tuple[int, ...] = ()


def _fake_run(args, progress=True):
    import numpy as np

    if args.count < 0:
        raise InputError("fake", "--count", f"expected >= 0, got {args.count}")
    rng = np.random.default_rng([args.seed, args.count])
    v = args.gain * float(rng.normal()) * (2 if args.double else 1) + sum(args.items)
    return {"value": v, "nested": {"curve": [{"x": args.count * 1.0}]}, "label": args.mode, "maybe": None}


FAKE = types.SimpleNamespace(NAME="fake", HELP="a fake experiment", ORDER=1, Config=FakeConfig,
                             run=_fake_run, report=lambda result, outdir: "")


@pytest.fixture
def fake(monkeypatch):
    import scenarios.experiments as registry

    real = registry.experiments
    monkeypatch.setattr(registry, "experiments", lambda: {**real(), "fake": FAKE})
    return FAKE


FAKE_SWEEP = """\
    [sweep]
    experiment = "fake"
    seeds = {start = 3, count = 4}
    metrics = ["value", "nested.curve.0.x"]
    [fixed]
    mode = "b"
    [grid]
    gain = [0.5, "2"]
    count = [1, 2, 5]
"""


# ---------------------------------------------------------------------------
# validation


@pytest.mark.parametrize("body, message", [
    ('[sweep]\nexperiment = "nope"\nseeds = [0]\nmetrics = ["a"]\n',
     "sweep.experiment: unknown experiment 'nope'; known: "),
    ('[sweep]\nexperiment = "fake"\nseeds = [0]\nmetrics = ["value"]\n[fixed]\ngian = 1.0\n',
     "fixed.gian: experiment 'fake' has no option 'gian' (did you mean 'gain'?)"),
    ('[sweep]\nexperiment = "fake"\nseeds = [0]\nmetrics = ["value"]\n[grid]\nbox-count = [1]\n',
     "grid.box-count: experiment 'fake' has no option 'box-count'"),
    ('[sweep]\nexperiment = "fake"\nseeds = [0]\nmetrics = ["value"]\n[fixed]\nseed = 3\n',
     "fixed.seed: 'seed' cannot be swept here: set the seeds in [sweep].seeds"),
    ('[sweep]\nexperiment = "fake"\nseeds = [0]\nmetrics = ["value"]\n[grid]\ncount = [1, 2.5]\n',
     "grid.count[1]: Input should be a valid integer, got a number with a fractional part, got 2.5"),
    ('[sweep]\nexperiment = "fake"\nseeds = [0]\nmetrics = ["value"]\n[fixed]\ngain = "high"\n',
     "fixed.gain: Input should be a valid number, unable to parse string as a number, got 'high'"),
    ('[sweep]\nexperiment = "fake"\nseeds = [0]\nmetrics = ["value"]\n[fixed]\nmode = "c"\n',
     "fixed.mode: Input should be 'a' or 'b', got 'c'"),
    ('[sweep]\nexperiment = "fake"\nseeds = [0]\nmetrics = ["value"]\n[fixed]\ndouble = "maybe"\n',
     "fixed.double: Input should be a valid boolean"),
    ('[sweep]\nexperiment = "fake"\nseeds = [0]\nmetrics = ["value"]\n[fixed]\nitems = [1, "x"]\n',
     "fixed.items[1]: Input should be a valid integer"),
    ('[sweep]\nexperiment = "fake"\nseeds = [0]\nmetrics = ["value"]\n[fixed]\ncount = 1\n[grid]\ncount = [2]\n',
     "grid.count: is also in [fixed]"),
    ('[sweep]\nexperiment = "fake"\nseeds = [0]\nmetrics = ["value"]\n[grid]\ncount = []\n',
     "grid.count: expected a non-empty list of values"),
    ('[sweep]\nexperiment = "fake"\nseeds = {start = 0}\nmetrics = ["value"]\n',
     "sweep.seeds: expected a list of integer seeds or {start = S, count = N}"),
    ('[sweep]\nexperiment = "fake"\nseeds = [1, 1]\nmetrics = ["value"]\n', "sweep.seeds: expected distinct seeds"),
    ('[sweep]\nexperiment = "fake"\nseeds = [0]\nmetrics = []\n', "sweep.metrics: "),
    ('[sweep]\nexperiment = "fake"\nseeds = [0]\nmetrics = ["a..b"]\n', "sweep.metrics: expected non-empty dotted paths"),
    ('[sweep]\nexperiment = "fake"\nseeds = [0]\nmetrics = ["value"]\nworkers = 3\n', "sweep.workers: unknown key"),
    ('[sweep]\nexperiment = "fake"\nseeds = [0]\n', "sweep.metrics: required key is missing"),
    ('[grid]\ncount = [1]\n', "sweep: required key is missing"),
    ('[sweep\n', "not valid TOML"),
])
def test_validation_errors(tmp_path, fake, body, message):
    path = _write(tmp_path, body)
    with pytest.raises(InputError) as exc:
        sw.load_sweep(path)
    text = str(exc.value)
    assert text.startswith(str(path) + ": ")
    assert message in text
    assert "\n" not in text


def test_cli_exit_2_one_line(tmp_path, fake, capsys):
    path = _write(tmp_path, '[sweep]\nexperiment = "fake"\nseeds = [0]\nmetrics = ["value"]\n[fixed]\ncount = "x"\n')
    assert cli.main(["sweep", str(path), "--workers", "1", "--quiet", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"depthfusion: error: {path}: fixed.count: Input should be a valid integer, unable to parse "
                   "string as an integer, got 'x'"]
    assert not (tmp_path / "o").exists()
    assert cli.main(["sweep", str(tmp_path / "missing.toml")]) == 2
    assert "missing.toml: file not found" in capsys.readouterr().err


def test_missing_metric_fails_on_first_result(tmp_path, fake, monkeypatch, capsys):
    calls = []
    from scenarios.sweep import execute

    real = execute.run_task
    monkeypatch.setattr(execute, "run_task", lambda *a: calls.append(a) or real(*a))
    body = '[sweep]\nexperiment = "fake"\nseeds = [0, 1, 2]\nmetrics = ["value", "nested.curve.1.x"]\n'
    spec = sw.load_sweep(_write(tmp_path, body))
    with pytest.raises(InputError, match=r"sweep\.metrics\[1\]: 'nested\.curve\.1\.x' is not a number in the fake "
                                         r"result: no item '1' at nested\.curve \(a list of 1\)"):
        sw.run_sweep(spec, workers=1, progress=False)
    assert len(calls) == 1  # fail fast: the other two seeds never ran
    for metric, why in (("nested", "is a table, not a number"), ("label", "is str, not a number"),
                        ("value.x", "value is a value, not a table"), ("nope", "no key 'nope' at the top level")):
        spec = sw.load_sweep(_write(tmp_path, body.replace("nested.curve.1.x", metric)))
        with pytest.raises(InputError, match=why):
            sw.run_sweep(spec, workers=1, progress=False)


def test_experiment_input_error_is_one_line(tmp_path, fake):
    spec = sw.load_sweep(_write(tmp_path, '[sweep]\nexperiment = "fake"\nseeds = [0]\nmetrics = ["value"]\n'
                                          '[grid]\ncount = [-1]\n'))
    with pytest.raises(InputError, match=r"task \(count=-1; seed 0\) rejected its input: fake: --count: expected >= 0"):
        sw.run_sweep(spec, workers=1, progress=False)


# ---------------------------------------------------------------------------
# running and writing


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.reader(fh))


def test_fake_sweep_outputs(tmp_path, fake, capsys):
    path = _write(tmp_path, FAKE_SWEEP)
    out = tmp_path / "out"
    assert cli.main(["sweep", str(path), "--workers", "1", "--quiet", "--out", str(out)]) == 0
    assert "24 tasks in" in capsys.readouterr().out
    rows = _rows(out / "results.csv")
    assert rows[0] == ["gain", "count", "seed", "value", "nested.curve.0.x"]
    assert len(rows) == 1 + 2 * 3 * 4
    assert [r[2] for r in rows[1:5]] == ["3", "4", "5", "6"]
    assert {(r[0], r[1]) for r in rows[1:]} == {(g, c) for g in ("0.5", "2") for c in ("1", "2", "5")}
    # each row is what the experiment itself returns for that point and seed
    spec = sw.load_sweep(path)
    for r in rows[1:]:
        config = sw.make_config("fake", {"mode": "b", "gain": float(r[0]), "count": int(r[1])}, int(r[2]))
        assert float(r[3]) == FAKE.run(config)["value"]
        assert float(r[4]) == float(r[1])
    summ = _rows(out / "summary.csv")
    assert summ[0][:3] == ["gain", "count", "n_seeds"] and len(summ) == 1 + 6
    import numpy as np

    vals = np.array([float(r[3]) for r in rows[1:5]])
    mean, std, lo, hi = map(float, summ[1][3:7])
    assert (mean, lo, hi) == pytest.approx((vals.mean(), vals.min(), vals.max()))
    assert std == pytest.approx(vals.std(ddof=1))
    meta = json.loads((out / "sweep.json").read_text())
    assert meta["sweep_text"] == path.read_text()
    assert meta["experiment"] == "fake" and meta["seeds"] == [3, 4, 5, 6] and meta["tasks"] == 24
    assert meta["options"][0] == {"gain": 0.5, "count": 1, "mode": "b", "double": False, "items": []}
    assert meta["package_version"]
    for m in spec.metrics:
        assert (out / sw.plot_name(m)).stat().st_size > 1000
    # an existing directory is never clobbered without --overwrite
    assert cli.main(["sweep", str(path), "--workers", "1", "--quiet", "--out", str(out)]) == 2
    assert "already exists" in capsys.readouterr().err


def test_failed_write_leaves_no_directory(tmp_path, fake, monkeypatch):
    spec = sw.load_sweep(_write(tmp_path, FAKE_SWEEP))
    result = sw.run_sweep(spec, workers=1, progress=False)

    def boom(*a, **k):
        raise RuntimeError("plot failed")

    from scenarios.sweep import outputs

    monkeypatch.setattr(outputs, "plot_metric", boom)
    with pytest.raises(RuntimeError):
        sw.write_outputs(spec, result, tmp_path / "out")
    assert list(tmp_path.iterdir()) == [tmp_path / "s.toml"]


def test_flags_and_lists_reach_the_experiment(tmp_path, fake):
    body = ('[sweep]\nexperiment = "fake"\nseeds = [0]\nmetrics = ["value"]\n[fixed]\ngain = 0.0\n'
            '[grid]\ndouble = [false, true]\nitems = [[1, 2], [10]]\n')
    spec = sw.load_sweep(_write(tmp_path, body))
    res = sw.run_sweep(spec, workers=1, progress=False)
    assert [v["value"] for v in res.values] == [3.0, 10.0, 3.0, 10.0]
    assert "1 2" in sw.results_csv(spec, res)


PF_SWEEP = """\
    [sweep]
    experiment = "ir-feedback-pf"
    seeds = [0, 1]
    metrics = ["error_vs_coefficient.0.error_m", "fixed_model_error_m"]
    [fixed]
    runs = 2
    tuning_runs = 2
    filter_seeds = 1
    data_seeds = 1
    velocity_stds = [0.3, 1.0]
    walks = 0
    [grid]
    coefficients = ["0.3", 0.9]
"""


@pytest.fixture(scope="module")
def pf_serial(tmp_path_factory):
    path = _write(tmp_path_factory.mktemp("pf"), PF_SWEEP)
    spec = sw.load_sweep(path)
    return spec, sw.run_sweep(spec, workers=1, progress=False)


def test_real_experiment_serial_is_deterministic(pf_serial):
    spec, first = pf_serial
    assert len(first.tasks) == 4 and first.executor["kind"] == "in-process"
    again = sw.run_sweep(spec, workers=1, progress=False)
    assert again.values == first.values
    # the fixed-model baseline does not depend on the coefficient; the feedback filter does
    fixed = [v["fixed_model_error_m"] for v in first.values]
    assert fixed[0] == fixed[2] and fixed[1] == fixed[3] and fixed[0] != fixed[1]
    fb = [v["error_vs_coefficient.0.error_m"] for v in first.values]
    assert fb[0] != fb[2]


def test_process_pool_matches_serial(pf_serial):
    spec, serial = pf_serial
    pooled = sw.run_sweep(spec, workers=2, progress=False)
    assert pooled.executor["kind"] == "process-pool" and pooled.executor["workers"] == 2
    assert pooled.values == serial.values
    assert sw.results_csv(spec, pooled) == sw.results_csv(spec, serial)


def test_dask_local_cluster_matches_serial_and_resumes_from_a_journal(pf_serial, tmp_path):
    pytest.importorskip("dask.distributed")
    spec, serial = pf_serial
    journal = sw.Journal(spec, tmp_path / "out")
    journal.open()
    for k in (0, 3):                                   # two tasks an interrupted run had finished
        journal.record(serial.tasks[k], {"values": serial.values[k], "missing": {}, "seconds": 0.0})
    res = sw.run_sweep(spec, workers=2, scheduler="local", progress=False, journal=sw.Journal(spec, tmp_path / "out"))
    assert res.executor == {"kind": "dask", "scheduler": "local", "workers": 2}
    assert res.skipped == 2 and res.values == serial.values
    assert len(list(journal.path.glob("task-*.json"))) == 4      # the Dask results were journalled too


def test_bad_scheduler_address_is_input_error(pf_serial, monkeypatch):
    spec, _ = pf_serial
    import scenarios.parallel

    monkeypatch.setattr(scenarios.parallel, "DASK_CONNECT_TIMEOUT", "1s")
    with pytest.raises(InputError, match=r"--scheduler: cannot connect to a Dask scheduler at 'tcp://127\.0\.0\.1:9'"):
        sw.run_sweep(spec, scheduler="tcp://127.0.0.1:9", progress=False)


def test_shipped_sweep_files_validate():

    files = sorted((DATA_DIR / "sweeps").glob("*.toml"))
    assert len(files) >= 3
    for f in files:
        spec = sw.load_sweep(f)
        assert spec.points and spec.seeds and spec.metrics


@pytest.mark.parametrize("grid", ["", '[grid]\nmode = ["a", "b"]\ncount = [1, 2]\n'])
def test_no_grid_and_categorical_axis_plots(tmp_path, fake, grid):
    body = '[sweep]\nexperiment = "fake"\nseeds = [0]\nmetrics = ["value", "maybe"]\n' + grid
    spec = sw.load_sweep(_write(tmp_path, body))
    res = sw.run_sweep(spec, workers=1, progress=False)
    files = sw.write_outputs(spec, res, tmp_path / "out")
    assert all(f.exists() for f in files) and len(files) == 5
    rows = _rows(tmp_path / "out" / "results.csv")
    assert len(rows) == 1 + len(spec.points) and rows[1][-1] == "nan"  # None -> NaN
    assert "nan" in _rows(tmp_path / "out" / "summary.csv")[1]  # std of one seed


# ---------------------------------------------------------------------------
# interrupted sweeps resume; dead workers are retried; a killed sweep leaves no orphans


def test_an_interrupted_sweep_resumes_with_the_same_rows(tmp_path, fake, monkeypatch, capsys):
    spec_file = _write(tmp_path, FAKE_SWEEP)
    assert cli.main(["sweep", str(spec_file), "--out", str(tmp_path / "clean"), "--workers", "1", "--quiet"]) == 0
    clean = (tmp_path / "clean" / "results.csv").read_text()
    capsys.readouterr()
    calls = {"n": 0}
    real_run = FAKE.run

    def interrupted(args, progress=True):
        calls["n"] += 1
        if calls["n"] == 10:
            raise KeyboardInterrupt
        return real_run(args, progress)

    monkeypatch.setattr(FAKE, "run", interrupted)
    out = tmp_path / "out"
    assert cli.main(["sweep", str(spec_file), "--out", str(out), "--workers", "1", "--quiet"]) == 130
    assert not out.exists()
    journal = sw.journal_dir(out)
    assert len(list(journal.glob("task-*.json"))) == 9              # the finished tasks are kept
    monkeypatch.setattr(FAKE, "run", real_run)
    assert cli.main(["sweep", str(spec_file), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "resumed: 9 of 24 task(s) were done already" in printed
    assert (out / "results.csv").read_text() == clean               # the rows of an uninterrupted run
    assert not journal.exists()


def test_a_journal_of_another_sweep_is_not_used(tmp_path, fake, capsys):
    out = tmp_path / "out"
    spec = sw.load_sweep(_write(tmp_path, FAKE_SWEEP))
    j = sw.Journal(spec, out)
    j.open()
    j.record((0, 3), {"values": {"value": 123.0, "nested.curve.0.x": 1.0}, "missing": {}, "seconds": 0.0})
    other = sw.load_sweep(_write(tmp_path, FAKE_SWEEP.replace('mode = "b"', 'mode = "a"'), "other.toml"))
    j2 = sw.Journal(other, out)
    assert j2.open() == {} and j2.discarded == 1
    # a journalled task of this very sweep is taken as done, and its values are used as they are
    j = sw.Journal(spec, out)
    j.open()
    j.record((0, 3), {"values": {"value": 123.0, "nested.curve.0.x": 1.0}, "missing": {}, "seconds": 0.0})
    (j.path / "task-9-9.json").write_text("{not json")               # unreadable: ignored and removed
    res = sw.run_sweep(spec, workers=1, progress=False, journal=sw.Journal(spec, out))
    assert res.skipped == 1 and res.values[0]["value"] == 123.0
    assert not (j.path / "task-9-9.json").exists()


def _kill_once(args, progress=True):
    import os
    import signal
    from pathlib import Path

    marker = Path(os.environ["FAKE_KILL_MARKER"])
    if args.count == 2 and args.seed == 4 and not marker.exists():
        marker.touch()
        os.kill(os.getpid(), signal.SIGKILL)
    return _fake_run(args, progress)


def test_a_dead_local_worker_is_retried_not_the_sweep_lost(tmp_path, fake, monkeypatch, capsys):
    spec = sw.load_sweep(_write(tmp_path, FAKE_SWEEP))
    serial = sw.run_sweep(spec, workers=1, progress=False)
    monkeypatch.setenv("FAKE_KILL_MARKER", str(tmp_path / "killed"))
    monkeypatch.setattr(FAKE, "run", _kill_once)
    import multiprocessing
    import scenarios.parallel

    # the fake experiment exists only in this process: its workers must fork from it (a Dask test may
    # have left threads here, which would make the pool use forkserver)
    monkeypatch.setattr(scenarios.parallel, "mp_context", lambda: multiprocessing.get_context("fork"))
    pooled = sw.run_sweep(spec, workers=2, progress=False)
    assert (tmp_path / "killed").exists()
    assert pooled.values == serial.values
    assert "a worker process died" in capsys.readouterr().err


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/status") as fh:
            return "\nState:\tZ" not in fh.read()
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not __import__("os").path.isdir("/proc"), reason="needs /proc to see the workers")
def test_sigkilled_sweep_leaves_no_orphans_and_resumes(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    from tests.conftest import REPO
    from tests.scenarios.sweep import slow_fake

    spec_file = _write(tmp_path, slow_fake.SWEEP)
    out, pids = tmp_path / "out", tmp_path / "pids"
    pids.mkdir()
    cmd = [sys.executable, "-m", "tests.scenarios.sweep.slow_fake", str(spec_file), str(out), str(pids)]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    journal = sw.journal_dir(out)
    deadline = time.monotonic() + 60
    while len(list(journal.glob("task-*.json"))) < 4 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    workers = [int(p.name) for p in pids.iterdir()]
    deadline = time.monotonic() + 10
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(w) for w in workers), "worker processes outlived the killed sweep"
    finished = len(list(journal.glob("task-*.json")))
    assert 4 <= finished < 18 and not out.exists()
    again = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=120)
    assert again.returncode == 0, again.stderr
    assert f"resumed: {finished} of 18 task(s)" in again.stdout
    clean = subprocess.run([*cmd[:-2], str(tmp_path / "clean"), str(pids)], cwd=REPO, capture_output=True,
                           text=True, timeout=120)
    assert clean.returncode == 0, clean.stderr
    assert (out / "results.csv").read_text() == (tmp_path / "clean" / "results.csv").read_text()
