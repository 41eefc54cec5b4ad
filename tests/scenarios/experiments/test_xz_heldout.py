"""xz-occlusion on generated scenarios: held-out success, the distribution summary, tracker seeds, paths, --select."""

import json

import numpy as np
import pytest

from scenarios.experiments import experiments


def test_xz_tracker_beats_colour_pf_on_first_heldout_draws():
    """The first two held-out draws (a person passing in front; two nested passers), rendered by the numpy scene
    for speed, 2.5 s each, with the selected parameters. Measured: x-z tracker success 0.973 and 0.986 (no
    switch), colour PF 0.878 and 0.662; the thresholds leave a small margin below those."""
    from scenarios.authoring.generate_xz import accepted_draw, split_seeds, synthetic_scene
    from scenarios.experiments.xz_occlusion.config import SELECTED
    from scenarios.experiments.xz_occlusion.select import run_with

    xz, pf = [], []
    for s in split_seeds("heldout", 2):
        frames, truth = synthetic_scene(accepted_draw(s)[0], 75, np.random.default_rng(0))
        xz.append(run_with("xz", SELECTED["xz"], frames, truth, 0))
        pf.append(run_with("xy_color_pf", SELECTED["xy_color_pf"], frames, truth, 0))
    xz_succ, pf_succ = np.mean([r[0] for r in xz]), np.mean([r[0] for r in pf])
    assert xz_succ >= 0.93, xz
    assert xz_succ >= pf_succ + 0.15, (xz, pf)
    assert sum(r[1] for r in xz) == 0


def test_distribution_summary():
    from scenarios.experiments.xz_occlusion.heldout import distribution

    per = {f"s{i}": {"layout": "walk", "xz": {"success": v, "switches": int(v < 0.5), "hidden_frames": 2,
                                               "hidden_frames_correct": 1}}
           for i, v in enumerate([1.0, 0.9, 0.8, 0.3, 1.0])}
    d = distribution(per, "xz")
    assert d["n"] == 5 and d["mean"] == pytest.approx(0.8) and d["worst"] == 0.3 and d["worst_scenario"] == "s3"
    assert d["p10"] == pytest.approx(np.quantile([1.0, 0.9, 0.8, 0.3, 1.0], 0.1))
    assert d["mean_ci95"][0] < 0.8 < d["mean_ci95"][1]
    assert d["switches"] == 1 and d["scenarios_with_switch"] == 1 and d["hidden_frames_correct"] == 5
    assert d["start_failures"] == []


def test_a_tracker_that_cannot_start_fails_its_scene_and_is_named(monkeypatch):
    from scenarios.experiments.xz_occlusion import heldout
    from sensors.errors import InputError

    def refuse(name, frames, truth, seed):
        if name == "xz":
            raise InputError("init box", None, "holds too few valid depth pixels")
        return {k: 1.0 for k in heldout.HELDOUT_KEYS}

    monkeypatch.setattr(heldout, "dataset_for", lambda *a, **k: "ds")
    monkeypatch.setattr(heldout, "load_sequence", lambda ds, frames: ([None] * 5, [{}] * 5))
    monkeypatch.setattr(heldout, "run_tracker", refuse)
    monkeypatch.setattr(heldout, "layout_of", lambda path: "static")
    row = heldout.heldout_task("x/heldout_1.toml", 0, 0, "root", None, ["xz", "opencv_mil"])
    assert row["xz"]["success"] == 0.0 and "too few valid depth" in row["xz"]["start_failed"]
    assert row["opencv_mil"]["success"] == 1.0
    d = heldout.distribution({"heldout_1": row}, "xz")
    assert d["start_failures"] == ["heldout_1"] and d["mean"] == 0.0


def test_choose_prefers_success_then_fewer_switches_then_current():
    from scenarios.experiments.xz_occlusion.select import candidates, choose

    rows = [{"params": {"a": 1}, "mean_success": 0.9, "switches": 2},
            {"params": {"a": 2}, "mean_success": 0.9, "switches": 1},
            {"params": {"a": 3}, "mean_success": 0.9, "switches": 1},
            {"params": {"a": 4}, "mean_success": 0.8, "switches": 0}]
    assert choose(rows, {"a": 3})["params"] == {"a": 3}
    assert choose(rows, {"a": 9})["params"] == {"a": 2}
    assert len(candidates("xz")) == 9 and {"gate_xz_m": 0.6, "thresh_occ": 0.1} in candidates("xz")


@pytest.fixture(scope="module")
def heldout_run(tmp_path_factory):
    """One generated scenario given by path (10 frames) plus the same one as held-out scenario 0, 2 tracker seeds."""
    from scenarios.authoring.generate_xz import write_split

    root = tmp_path_factory.mktemp("xzgen")
    path = write_split("heldout", 1, root / "files")[0]
    mod = experiments()["xz-occlusion"]
    cfg = mod.Config(seed=0, scenarios=[str(path)], tracker_seeds=[0, 1], heldout=1, datasets=root / "ds",
                     workers=1, frames=10)
    return mod, mod.run(cfg, progress=False), path


def test_heldout_json_and_report(heldout_run, tmp_path):
    from sensors.validation import dumps_strict

    mod, res, path = heldout_run
    res = json.loads(dumps_strict(res))                # the report is written from the strict JSON (no NaN) too
    h = res["heldout"]
    assert h["n"] == 1 and h["generator_seeds"] == [200_000] and set(h["per_scenario"]) == {"heldout_200000"}
    for t in ("xz", "xy_color_pf", "opencv_mil"):
        assert {"mean", "p10", "worst", "mean_ci95", "switches"} <= set(h[t])
        assert h[t]["mean"] == h["per_scenario"]["heldout_200000"][t]["success"]
    # the file given by path ran too, at both tracker seeds, on the same frames as the held-out copy
    sc = res["scenarios"][path.stem]
    assert len(sc["xz"]["by_seed"]["success"]) == 2
    assert sc["xz"]["by_seed"]["success"][0] == h["per_scenario"]["heldout_200000"]["xz"]["success"]
    assert res["over_seeds"]["xz"]["mean_success"]["n"] == 2
    md = mod.report(res, tmp_path)
    assert "Held-out generated scenarios (1)" in md and "section 3 x-z tracker" in md
    assert "first frame where at least 95 %" in md
    assert "held-out (1 generated scenarios)" in mod.summary(res)


def test_scenarios_paths_and_names(tmp_path):
    from scenarios.experiments.xz_occlusion.data import scenario_paths
    from sensors.errors import InputError

    (tmp_path / "a").mkdir()
    p = tmp_path / "a" / "fig21_short_full.toml"
    p.write_text("x")
    assert [q.stem for q in scenario_paths(["fig19_linear_walk"])] == ["fig19_linear_walk"]
    with pytest.raises(InputError, match="two scenarios of this name"):
        scenario_paths(["fig21_short_full", str(p)])
    with pytest.raises(InputError, match="not found"):
        scenario_paths([str(tmp_path / "missing.toml")])
    with pytest.raises(InputError, match="neither a scenario file nor a shipped name"):
        scenario_paths(["nope"])


def test_select_on_a_tiny_tuning_split(tmp_path):
    """--select on one tuning scenario (8 frames), colour PF only: 9 candidates, the chosen one has the best score."""
    mod = experiments()["xz-occlusion"]
    cfg = mod.Config(seed=0, select=True, select_scenarios=1, trackers=["xy_color_pf"], datasets=tmp_path,
                     workers=1, frames=8)
    res = mod.run(cfg, progress=False)
    sel = res["select"]
    assert sel["split"] == "tune" and sel["generator_seeds"] == [100_000]
    r = sel["trackers"]["xy_color_pf"]
    assert len(r["candidates"]) == 9
    best = max(c["mean_success"] for c in r["candidates"])
    assert [c for c in r["candidates"] if c["params"] == r["chosen"]][0]["mean_success"] == best
    assert "chosen" in mod.summary(res) and mod.report(res, tmp_path).startswith("## xz-occlusion")


def test_the_heldout_scenarios_run_as_one_marked_stage(monkeypatch, tmp_path):
    """reproduce times the held-out scenarios apart from the shipped ones: ``run`` marks exactly that block."""
    import contextlib

    import scenarios.experiments.xz_occlusion.heldout as heldout
    from scenarios.experiments.base import observe_heldout_stage

    events = []

    @contextlib.contextmanager
    def observer():
        events.append("start")
        yield
        events.append("end")

    monkeypatch.setattr(heldout, "run_heldout", lambda config, progress: events.append("heldout") or {"n": 1})
    mod = experiments()["xz-occlusion"]
    with observe_heldout_stage(observer):
        res = mod.run(mod.Config(seed=0, shipped=False, heldout=1, datasets=tmp_path, workers=1), progress=False)
    assert events == ["start", "heldout", "end"] and res["heldout"] == {"n": 1}
