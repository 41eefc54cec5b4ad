"""`depthfusion reproduce` assembles REPORT.md from every experiment, and says so when one fails."""

import types

import pytest

from tests.conftest import run_cli
from scenarios.experiments.base import ExperimentConfig


def _fake(name, order, result=None, fail=False, work=None):
    class Config(ExperimentConfig):
        size: int = 3

    mod = types.SimpleNamespace(NAME=name, HELP=name, ORDER=order, Config=Config)

    def run(config, progress=True):
        if work:
            work()
        if fail:
            raise RuntimeError("boom")
        return {"size": config.size, "seed": config.seed, **(result or {})}

    mod.run = run
    mod.report = lambda result, outdir: f"## {name}\n\nmeasured size {result['size']} seed {result['seed']}\n"
    return mod


@pytest.fixture
def fake_experiments(monkeypatch):
    import scenarios.experiments as reg

    mods = {"alpha": _fake("alpha", 1), "beta": _fake("beta", 2, fail=True)}
    monkeypatch.setattr(reg, "experiments", lambda: mods)
    return mods


def test_report_has_every_section_and_marks_failures(tmp_path, capsys, fake_experiments):
    status, _, _ = run_cli(["reproduce", "--out", tmp_path, "--no-datasets", "--no-bench", "--seed", 4], capsys)
    report = (tmp_path / "REPORT.md").read_text()
    assert status == 1  # beta failed
    assert "## alpha" in report and "measured size 3 seed 4" in report
    assert "## beta" in report and "This experiment failed" in report and "boom" in report
    assert "**Failed experiments:** beta" in report
    assert (tmp_path / "alpha.json").exists() and not (tmp_path / "beta.json").exists()
    # the wall-time table: one row per section and their total
    rows = [line.split("|")[1:3] for line in report.splitlines() if line.startswith("| ") and "wall time" not in line
            and "---" not in line]
    times = {k.strip(" *"): float(v.strip(" *")) for k, v in rows[:3]}
    assert list(times) == ["alpha", "beta", "total"]
    assert times["total"] == pytest.approx(times["alpha"] + times["beta"], abs=0.11)


def test_only_selects_and_unknown_names_exit_2(tmp_path, capsys, fake_experiments):
    status, _, _ = run_cli(["reproduce", "--out", tmp_path, "--no-datasets", "--only", "alpha"], capsys)
    assert status == 0 and "## beta" not in (tmp_path / "REPORT.md").read_text()
    status, _, err = run_cli(["reproduce", "--out", tmp_path, "--only", "gamma"], capsys)
    assert status == 2 and "unknown experiment 'gamma'" in err


def _spin(seconds):
    import time

    end = time.process_time() + seconds
    while time.process_time() < end:
        pass


def test_time_table_gives_each_sections_cpu_time_and_cores_busy(tmp_path, capsys, monkeypatch):
    import time

    import scenarios.experiments as reg

    def pooled():   # workers forked from a forkserver (cv2 is loaded), as the experiments' pools are
        import cv2  # noqa: F401

        from scenarios.parallel import parallel_map

        parallel_map(_spin, [(0.4,), (0.4,)], workers=2)

    mods = {"busy": _fake("busy", 1, work=lambda: _spin(0.4)), "idle": _fake("idle", 2, work=lambda: time.sleep(0.4)),
            "pooled": _fake("pooled", 3, work=pooled)}
    monkeypatch.setattr(reg, "experiments", lambda: mods)
    status, _, _ = run_cli(["reproduce", "--out", tmp_path, "--no-datasets", "--no-bench"], capsys)
    assert status == 0
    report = (tmp_path / "REPORT.md").read_text()
    assert "| section | wall time (s) | CPU time (s) | cores busy |" in report
    rows = {}
    for line in report.splitlines():
        cells = [c.strip(" *") for c in line.split("|")[1:-1]]
        if len(cells) == 4 and cells[0] in ("busy", "idle", "pooled", "total"):
            rows[cells[0]] = [float(c) for c in cells[1:]]
    wall, cpu, cores = rows["busy"]
    assert cpu >= 0.35 and 0.7 <= cores <= 1.3 and cores == pytest.approx(cpu / wall, rel=0.3)   # one core, spinning
    wall, cpu, cores = rows["idle"]
    assert wall >= 0.35 and cpu < 0.2 and cores < 0.5
    assert rows["pooled"][1] >= 0.75          # both workers' CPU, though neither was this process's own child
    assert rows["total"][1] == pytest.approx(sum(rows[k][1] for k in ("busy", "idle", "pooled")), abs=0.16)
