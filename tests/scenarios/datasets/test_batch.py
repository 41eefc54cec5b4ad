"""``depthfusion generate --batch``: the batch file, the same datasets on every executor, resuming, bad input."""

import json
import shutil
from pathlib import Path

import pytest

from scenarios import DATA_DIR
from scenarios.cli import main
from scenarios.datasets.batch import load_batch, run_batch
from sensors.errors import InputError

IR = DATA_DIR / "ir"


def _batch(tmp_path: Path, body: str) -> Path:
    """``tmp_path/batch.toml`` holding ``body``, beside copies of three shipped IR scenarios in ``scen/``."""
    (tmp_path / "scen").mkdir(exist_ok=True)
    if not (tmp_path / "rigs").exists():
        shutil.copytree(DATA_DIR / "rigs", tmp_path / "rigs")         # the scenarios name '../rigs/...'
    for name in ("away", "towards", "stationary"):
        shutil.copy(IR / f"{name}.toml", tmp_path / "scen" / f"{name}.toml")
    p = tmp_path / "batch.toml"
    p.write_text(body)
    return p


BODY = """
[batch]
[[batch.scenarios]]
paths = ["scen/*.toml"]
seeds = {start = 4, count = 2}
[[batch.scenarios]]
paths = ["scen/away.toml"]
seeds = [9]
"""


def _files(ds: Path) -> dict:
    """Every file of a dataset by relative path; the manifest without its creation time."""
    out = {}
    for f in sorted(ds.rglob("*")):
        if f.is_file():
            data = f.read_bytes()
            if f.name == "manifest.json":
                m = json.loads(data)
                m.pop("created_utc", None)
                data = json.dumps(m, sort_keys=True).encode()
            out[str(f.relative_to(ds))] = data
    return out


def test_batch_file_expands_globs_relative_to_itself_in_order(tmp_path):
    tasks = load_batch(_batch(tmp_path, BODY))
    assert [t.name for t in tasks] == ["away-seed4", "away-seed5", "stationary-seed4", "stationary-seed5",
                                       "towards-seed4", "towards-seed5", "away-seed9"]
    assert all(t.scenario.parent == tmp_path / "scen" for t in tasks)


@pytest.mark.parametrize("body, field, message", [
    ("[batch]\n[[batch.scenarios]]\npaths = ['nope/*.toml']\nseeds = [1]\n", "batch.scenarios[0].paths[0]",
     "no scenario file matches"),
    ("[batch]\n[[batch.scenarios]]\npaths = ['missing.toml']\nseeds = [1]\n", "batch.scenarios[0].paths[0]",
     "no such scenario file"),
    ("[batch]\nname = 'fixed'\n[[batch.scenarios]]\npaths = ['scen/away.toml']\nseeds = [1]\n", "batch.name",
     "containing {seed}"),
    ("[batch]\nname = 'x-{seed}'\n[[batch.scenarios]]\npaths = ['scen/away.toml', 'scen/towards.toml']\nseeds = [1]\n",
     "batch.scenarios[0].paths[1]", "two datasets would be called 'x-1'"),
    ("[batch]\n[[batch.scenarios]]\npaths = ['scen/away.toml']\nseeds = [1, 1]\n", "batch.scenarios[0].seeds",
     "distinct"),
])
def test_bad_batch_files_are_one_line_errors(tmp_path, body, field, message):
    with pytest.raises(InputError) as err:
        load_batch(_batch(tmp_path, body))
    assert err.value.field == field and message in err.value.message


def test_same_datasets_in_process_in_a_pool_and_on_a_dask_local_cluster(tmp_path):
    body = "[batch]\n[[batch.scenarios]]\npaths = ['scen/away.toml', 'scen/towards.toml']\nseeds = [2, 3]\n"
    tasks = load_batch(_batch(tmp_path, body))
    serial = run_batch(tasks, tmp_path / "serial", workers=1, progress=False)
    pool = run_batch(tasks, tmp_path / "pool", workers=2, progress=False)
    dask = run_batch(tasks, tmp_path / "dask", workers=2, scheduler="local", progress=False)
    assert serial["executor"]["kind"] == "in-process" and pool["executor"]["kind"] == "process-pool"
    assert dask["executor"] == {"kind": "dask", "scheduler": "local", "workers": 2}
    for t in tasks:
        ref = _files(tmp_path / "serial" / t.name)
        assert "ir.csv" in ref
        assert _files(tmp_path / "pool" / t.name) == ref
        assert _files(tmp_path / "dask" / t.name) == ref
    assert json.loads((tmp_path / "dask" / "batch.json").read_text())["datasets"][0]["status"] == "made"


def test_a_rerun_keeps_what_is_done_and_makes_what_is_missing(tmp_path):
    body = "[batch]\n[[batch.scenarios]]\npaths = ['scen/away.toml', 'scen/stationary.toml']\nseeds = [0]\n"
    tasks = load_batch(_batch(tmp_path, body))
    run_batch(tasks, tmp_path / "out", progress=False)
    before = _files(tmp_path / "out" / "away-seed0")
    shutil.rmtree(tmp_path / "out" / "stationary-seed0")
    again = run_batch(tasks, tmp_path / "out", progress=False)
    assert [d["status"] for d in again["datasets"]] == ["kept", "made"]
    assert _files(tmp_path / "out" / "away-seed0") == before
    # a directory in the way that is not this dataset is refused, and nothing is run
    away = tmp_path / "scen" / "away.toml"
    away.write_text(away.read_text().replace("duration_s = 10.0", "duration_s = 9.0"))
    with pytest.raises(InputError, match="is not this scenario's dataset"):
        run_batch(tasks, tmp_path / "out", progress=False)


def test_a_failing_dataset_stops_the_batch_and_leaves_nothing_half_written(tmp_path):
    body = "[batch]\n[[batch.scenarios]]\npaths = ['scen/away.toml']\nseeds = [0, 1]\n"
    tasks = load_batch(_batch(tmp_path, body))
    with pytest.raises(InputError, match="batch dataset away-seed0"):
        run_batch(tasks, tmp_path / "out", progress=False, max_gib=1e-9)
    assert [p.name for p in (tmp_path / "out").iterdir()] == []


def test_cli_batch_and_its_bad_arguments(tmp_path, capsys):
    p = _batch(tmp_path, "[batch]\n[[batch.scenarios]]\npaths = ['scen/towards.toml']\nseeds = [1]\n")
    assert main(["generate", "--batch", str(p), "--out", str(tmp_path / "o"), "--quiet", "--workers", "1"]) == 0
    assert "1 datasets made" in capsys.readouterr().out
    assert (tmp_path / "o" / "towards-seed1" / "manifest.json").exists()
    for argv, msg in ((["generate", "--out", str(tmp_path / "x")], "either a SCENARIO.toml or --batch"),
                      (["generate", "--batch", str(p), "--out", str(tmp_path / "x"), "--seed", "3"], "--seed"),
                      (["generate", str(IR / "away.toml"), "--out", str(tmp_path / "y"), "--scheduler", "local"],
                       "only with --batch")):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert msg in err and len(err.splitlines()) == 1
