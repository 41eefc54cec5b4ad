"""`depthfusion reproduce` assembles REPORT.md from every experiment, and says so when one fails."""

import types
from pathlib import Path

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
    # the wall-time table: one row per section and their total; nothing held out, so no stage subtotals
    rows = _time_rows(report)
    assert list(rows) == [("alpha", "core"), ("beta", "core"), ("total", "")]
    assert rows["total", ""][0] == pytest.approx(rows["alpha", "core"][0] + rows["beta", "core"][0], abs=0.11)
    assert "no verdict on the 180 s target: a partial run" in report


def _time_rows(report: str) -> dict:
    """``{(section, stage): [wall, cpu, cores]}`` of the report's time table."""
    lines = report.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("| section | stage |"))
    rows = {}
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip(" *") for c in line.split("|")[1:-1]]
        rows[cells[0], cells[1]] = [float(c) if c else float("nan") for c in cells[2:]]
    return rows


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
    assert "| section | stage | wall time (s) | CPU time (s) | cores busy |" in report
    rows = {k: v for (k, _), v in _time_rows(report).items()}
    wall, cpu, cores = rows["busy"]
    assert cpu >= 0.35 and 0.7 <= cores <= 1.3 and cores == pytest.approx(cpu / wall, rel=0.3)   # one core, spinning
    wall, cpu, cores = rows["idle"]
    assert wall >= 0.35 and cpu < 0.2 and cores < 0.5
    assert rows["pooled"][1] >= 0.75          # both workers' CPU, though neither was this process's own child
    assert rows["total"][1] == pytest.approx(sum(rows[k][1] for k in ("busy", "idle", "pooled")), abs=0.16)


def test_heldout_blocks_are_their_own_stage_and_the_core_is_judged_against_the_target(tmp_path, capsys, monkeypatch):
    import scenarios.experiments as reg
    from scenarios.experiments.base import heldout_stage

    def mixed():
        _spin(0.3)
        with heldout_stage():
            _spin(0.5)

    def only_heldout():
        with heldout_stage():
            _spin(0.3)

    mods = {"mixed": _fake("mixed", 1, work=mixed), "plain": _fake("plain", 2, work=lambda: _spin(0.2)),
            "evaluation": _fake("evaluation", 3, work=only_heldout)}
    monkeypatch.setattr(reg, "experiments", lambda: mods)
    monkeypatch.chdir(tmp_path)                     # the fakes have no dataset caches; nothing else is looked at
    status, _, _ = run_cli(["reproduce", "--out", tmp_path / "r", "--no-datasets", "--no-bench"], capsys)
    assert status == 0
    rows = _time_rows((tmp_path / "r" / "REPORT.md").read_text())
    assert list(rows) == [("mixed", "core"), ("plain", "core"), ("evaluation", "core"), ("core stage", ""),
                          ("mixed", "held-out"), ("evaluation", "held-out"), ("held-out stage", ""), ("total", "")]
    assert 0.25 <= rows["mixed", "core"][1] < 0.45 and 0.45 <= rows["mixed", "held-out"][1] < 0.65
    assert rows["evaluation", "core"][1] < 0.1 and rows["evaluation", "held-out"][1] >= 0.25
    core = sum(rows[k, "core"][0] for k in ("mixed", "plain", "evaluation"))
    assert rows["core stage", ""][0] == pytest.approx(core, abs=0.16)
    assert rows["total", ""][0] == pytest.approx(core + rows["held-out stage", ""][0], abs=0.16)


def test_heldout_stage_outside_reproduce_only_runs_its_block():
    from scenarios.experiments.base import heldout_stage

    ran = []
    with heldout_stage():
        ran.append(1)
    assert ran == [1]


@pytest.mark.parametrize("core_s, complete, cached, expect", [
    (150.0, True, [], "150 s, **met**"),
    (400.0, True, [], "400 s, **missed** (2.2 times the target)"),
    (150.0, True, ["results/datasets/xz"], "no verdict on the 180 s target: dataset caches were not empty"),
    (150.0, False, [], "no verdict on the 180 s target: a partial run"),
])
def test_target_line_judges_only_a_complete_run_from_empty_caches(core_s, complete, cached, expect):
    from scenarios.cli.reproduce import _Clock, _target_line

    clock = _Clock()
    clock.rows = {"a": (core_s - 50.0, 1.0), "b": (50.0, 1.0)}
    clock.heldout = {"a": (1000.0, 1.0)}            # never counted
    assert expect in _target_line(clock, complete, cached)


def test_cached_datasets_names_the_non_empty_default_caches(tmp_path, monkeypatch):
    import types

    import pydantic

    from scenarios.cli.reproduce import _cached_datasets

    class WithCache(ExperimentConfig):
        datasets: Path = pydantic.Field(Path("cache"))

    mods = {"a": types.SimpleNamespace(Config=WithCache), "b": types.SimpleNamespace(Config=ExperimentConfig)}
    monkeypatch.chdir(tmp_path)
    assert _cached_datasets(mods) == []
    (tmp_path / "cache").mkdir()
    assert _cached_datasets(mods) == []
    (tmp_path / "cache" / "x-seed0").mkdir()
    assert _cached_datasets(mods) == ["cache"]


def test_no_heldout_runs_the_core_alone(tmp_path, capsys, monkeypatch):
    import scenarios.experiments as reg

    class WithHeldout(ExperimentConfig):
        heldout: int = 50

    part = types.SimpleNamespace(NAME="part", HELP="part", ORDER=1, Config=WithHeldout, HELDOUT_OFF={"heldout": 0},
                                 run=lambda config, progress=True: {"heldout": config.heldout},
                                 report=lambda result, outdir: f"## part\n\nheld-out scenarios {result['heldout']}\n")
    whole = _fake("whole", 2, work=lambda: pytest.fail("an all-held-out experiment ran under --no-heldout"))
    whole.HELDOUT_OFF = "all"
    mods = {"part": part, "whole": whole, "plain": _fake("plain", 3)}
    monkeypatch.setattr(reg, "experiments", lambda: mods)
    status, _, _ = run_cli(["reproduce", "--out", tmp_path, "--no-datasets", "--no-bench", "--no-heldout"], capsys)
    report = (tmp_path / "REPORT.md").read_text()
    assert status == 0 and "held-out scenarios 0" in report and "measured size 3" in report
    assert "## whole\n\nNot run: `--no-heldout`" in report and not (tmp_path / "whole.json").exists()
    assert "no verdict on the 180 s target: a partial run" in report
    status, _, _ = run_cli(["reproduce", "--out", tmp_path, "--no-datasets", "--no-bench", "--only", "part"], capsys)
    assert "held-out scenarios 50" in (tmp_path / "REPORT.md").read_text()     # by default it runs


def test_the_experiments_heldout_options_switch_their_heldout_evaluations_off():
    from scenarios.experiments import experiments

    mods = experiments()
    assert mods["person-following"].HELDOUT_OFF == "all"
    xz = mods["xz-occlusion"].Config(seed=0, **mods["xz-occlusion"].HELDOUT_OFF)
    assert xz.heldout == 0 and mods["xz-occlusion"].Config(seed=0).heldout > 0
    rv = mods["radar-vision"].Config(seed=0, **mods["radar-vision"].HELDOUT_OFF)
    assert rv.heldout_scenes == 0 and mods["radar-vision"].Config(seed=0).heldout_scenes > 0
