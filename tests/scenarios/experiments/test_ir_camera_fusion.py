"""ir-camera-fusion at reduced size: a short, small-image section 2.5 sequence rendered once, every tracker on
it, the scoring, the summary, the report, and ``depthfusion track`` on the same dataset."""

from __future__ import annotations

import json

import math

import numpy as np
import pytest

from scenarios.experiments import experiments
from scenarios.experiments import ir_camera_fusion as icf
from scenarios.experiments.ir_camera_fusion import scoring
from scenarios.experiments.ir_camera_fusion.data import load_sequence
from scenarios.experiments.ir_camera_fusion.run import summarise
from sensors.records import ImageTruth
from tests.conftest import run_cli

SCENARIO = """\
[scenario]
name = "tiny_occlusion"
duration_s = 3.0
seed = 5
[rig]
name = "sec2.5-small"
[rig.ir_model]
min_range_m = 1.0
max_range_m = 5.5
[[rig.ir_sensor]]
name = "ir_left"
position_m = [-0.18, 0.0, 0.7315]
[[rig.ir_sensor]]
name = "ir_center"
position_m = [0.0, 0.0, 0.7315]
[[rig.ir_sensor]]
name = "ir_right"
position_m = [0.18, 0.0, 0.7315]
[[rig.camera]]
name = "c920"
kind = "rgb"
position_m = [0.0, -0.5, 1.1515]
width = 160
height = 120
hfov_deg = 55.9
vfov_deg = 43.3
min_range_m = 0.3
max_range_m = 30.0
[rig.camera.params]
fps = 15.0
[room]
x_min_m = -1.5
x_max_m = 1.5
y_min_m = -1.5
y_max_m = 8.0
[[person]]
id = "target"
height_m = 1.75
shirt_color = [0.75, 0.15, 0.15]
pants_color = [0.15, 0.15, 0.35]
[person.trajectory]
kind = "straight"
start_m = [0.05, 2.6]
heading_deg = 90.0
speed_mps = 0.3
[[person]]
id = "passer"
height_m = 1.8
shirt_color = [0.2, 0.5, 0.25]
pants_color = [0.4, 0.35, 0.3]
[person.trajectory]
kind = "straight"
start_m = [-1.2, 1.8]
heading_deg = 0.0
speed_mps = 1.2
start_time_s = 0.8
"""


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    from scenarios.datasets.generate import generate

    root = tmp_path_factory.mktemp("icf")
    path = root / "tiny.toml"
    path.write_text(SCENARIO)
    return generate(path, root / "tiny", progress=False)


@pytest.fixture(scope="module")
def results(dataset):
    seq = load_sequence(dataset, "tiny")
    return seq, {t: icf.run_tracker(t, seq, None, 0) for t in icf.TRACKERS}


def test_registered_with_a_documented_config():
    mod = experiments()["ir-camera-fusion"]
    assert mod is icf and set(icf.TRACKERS) == {"fused", "camera_only", "ir_only", "opencv_mil"}
    assert icf.Config().tune is True


def test_every_tracker_runs_and_is_scored(results):
    seq, res = results
    for name, r in res.items():
        assert {"mean_track_error_px", "success", "restarts", "lost_while_visible", "precision_20px"} <= set(r)
        assert r["frames"] == len(seq.frames) - 1 - r["start_frame"]
        assert r["mean_track_error_px"] is None or r["mean_track_error_px"] >= 0
    json.dumps(res)
    # the fused tracker follows a person walking straight away with its box near them
    assert res["fused"]["mean_track_error_px"] < 15 and res["fused"]["precision_20px"] > 0.8


def test_deterministic_for_a_seed(results):
    seq, res = results
    assert icf.run_tracker("fused", seq, None, 0)["boxes"] == res["fused"]["boxes"]


def test_trackers_stepped_together_share_frames_and_give_each_ones_own_outputs(results, monkeypatch):
    """run_trackers steps its trackers frame by frame with shared integral images: each output is the one the
    tracker gives alone, while far fewer stacks are computed than patch-feature requests are made."""
    from algorithms.tracking.ir_camera import features

    seq, res = results
    alone_seed1 = icf.run_tracker("fused", seq, None, 1)
    computed, asked = [], []
    real_stacks, real_features = features.frame_stacks, features.patch_features

    def count_stacks(*a):
        computed.append(1)
        return real_stacks(*a)

    monkeypatch.setattr(features, "frame_stacks", count_stacks)
    from scenarios.experiments.ir_camera_fusion.run import run_trackers

    specs = [("fused", None, 0), ("camera_only", None, 0), ("ir_only", None, 0), ("fused", None, 1)]
    together = run_trackers(seq, specs)
    assert together[0] == res["fused"] and together[1] == res["camera_only"] and together[2] == res["ir_only"]
    assert together[3] == alone_seed1 and together[3]["boxes"] != together[0]["boxes"]
    frames = len(seq.frames) - 1 - res["fused"]["start_frame"]
    # three camera trackers a frame ask for features; one stack a frame (plus a few misses) serves them
    assert frames <= len(computed) < 1.5 * frames


def test_eq20_and_precision_against_hand_computed_values():
    full = [(0.0, 0.0, 10.0, 20.0)] * 6
    images = [ImageTruth(box_xyxy=b, visible_box_xyxy=b, visible_fraction=1.0) for b in full]
    images[3] = ImageTruth(box_xyxy=full[3], visible_box_xyxy=None, visible_fraction=0.0)   # hidden
    pred = [(3.0, 4.0, 13.0, 24.0), None, (0.0, 0.0, 10.0, 20.0), None, (30.0, 0.0, 40.0, 20.0), None]
    out = scoring.score(pred, ["tracking"] * 6, images, np.arange(6) / 3.0, fps=3.0)
    # visible frames 0, 1, 2, 4, 5; frame 1 keeps frame 0's centre (error 5), frame 5 frame 4's (error 30)
    assert out["mean_track_error_px"] == pytest.approx((5 + 5 + 0 + 30 + 30) / 5)
    assert out["precision_20px"] == pytest.approx(3 / 5)
    assert out["lost_while_visible"] == 2 and out["tracked_while_hidden"] == 0
    assert out["recovery_s"] == [None]          # back at frame 4 with a box 20 px off: no overlap


def test_summary_targets_follow_the_figures():
    seqs = {"a": {"fused": {"mean_track_error_px": 2.0, "success": 1.0, "restarts": [], "lost_while_visible": 0,
                            "recovery_s": [0.5]},
                  "camera_only": {"mean_track_error_px": 10.0, "success": 0.5, "restarts": [], "lost_while_visible": 0,
                                  "recovery_s": [], "off_target_spells_s": []},
                  "ir_only": {"mean_track_error_px": 8.0, "success": 0.2, "restarts": [], "lost_while_visible": 0,
                              "recovery_s": []}}}
    s = summarise(seqs)
    assert s["fused_better_than_both_share"] == 1.0 and s["fused_over_camera_only_ratio"] == 0.2
    assert all(s["targets"].values())
    seqs["a"]["fused"]["recovery_s"] = [1.5]
    assert not summarise(seqs)["targets"]["fused_back_within_1s_after_every_occlusion"]
    # camera-only drifting off the target is a failure the fused tracker must have declared
    seqs["a"]["camera_only"]["off_target_spells_s"] = [[2.0, 3.0]]
    seqs["a"]["fused"]["failures"] = []
    s = summarise(seqs)
    assert s["camera_only_failed"] == ["a"] and not s["targets"]["camera_only_failures_detected"]
    seqs["a"]["fused"]["failures"] = [57]
    assert summarise(seqs)["targets"]["camera_only_failures_detected"]


def test_report_section_and_figures(results, dataset, tmp_path):
    seq, res = results
    per = {t: {k: res[t][k] for k in ("boxes", "modes", "status", "ir_point_px", "error_curve", "start_frame")}
           for t in res}
    per["truth"] = {"box_xyxy": [None if g is None else list(g.box_xyxy) for g in seq.images],
                    "visible_fraction": [None if g is None else g.visible_fraction for g in seq.images],
                    "fps": seq.fps, "dataset": str(dataset)}
    scores = {t: {k: v for k, v in r.items() if k not in per[t]} for t, r in res.items()}
    result = {"seed": 0, "trackers": list(res), "tuning": None, "sequences": {"tiny": scores},
              "per_frame": {"tiny": per}, "summary": summarise({"tiny": scores})}
    md = icf.report(result, tmp_path)
    assert md.startswith("## ir-camera-fusion") and "**Targets and the dissertation's claims**" in md
    assert (tmp_path / "ir_camera_error_curves.png").stat().st_size > 1000
    assert (tmp_path / "ir_camera_strip_tiny.png").stat().st_size > 1000
    assert "ir-camera-fusion: 1 sequences" in icf.summary(result)


def test_track_command_on_the_dataset(dataset, capsys):
    status, out, _ = run_cli(["track", dataset, "--tracker", "ir_camera", "--json"], capsys)
    assert status == 0
    res = json.loads(out)
    assert res["tracker"] == "ir_camera" and res["score"]["mean_track_error_px"] is not None
    # the shared metric set too (algorithms.metrics.tracking.evaluate), on the same frames
    seq = load_sequence(dataset, "tiny")
    k0, m = res["init_frame"], res["metrics"]
    hidden = sum(g is None or g.visible(0.0) < scoring.VISIBLE_FRACTION or g.box_xyxy is None
                 for g in seq.images[k0 + 1:])
    assert m["hidden_frames"] == hidden and 0 <= m["hidden_frames_correct"] <= hidden
    assert m["switches"] is not None and m["rmse_m"] is None and 0.0 <= m["auc"] <= 1.0
    status, out, _ = run_cli(["track", dataset, "--tracker", "camera_only", "--init-frame", "3", "--max-frames",
                              "10", "--json"], capsys)
    res = json.loads(out)
    assert status == 0 and res["init_frame"] == 3 and res["init_box"] == list(seq.images[3].box_xyxy)
    assert len(res["boxes"]) == 6
    status, _, err = run_cli(["track", dataset, "--init-frame", "9", "--max-frames", "10"], capsys)
    assert status == 2 and "--init-frame: expected a frame 0..8" in err
    status, out, _ = run_cli(["track", dataset, "--tracker", "camera_only", "--init-box", "60,30,90,100",
                              "--init-point", "0.05,2.6", "--max-frames", "10"], capsys)
    assert status == 0 and out.strip().splitlines()[0].split()[0] == "1"


@pytest.mark.parametrize("argv, message", [
    (["--init-box", "1,2,3"], "--init-box: expected 4 comma-separated numbers"),
    (["--init-box", "10,10,5,20", "--init-point", "0,2"], "--init-box: expected x0,y0,x1,y1"),
    (["--init-box", "10,10,50,60", "--init-point", "nan,2"], "--init-point: expected x,y"),
    (["--init-box", "10,10,900,60", "--init-point", "0,2"], "outside the 160x120 image"),
    (["--tracker", "xz"], "runs on RGB-D data, and this dataset has no RGB-D stream"),
])
def test_track_bad_input_is_one_line(dataset, capsys, argv, message):
    status, _, err = run_cli(["track", dataset, *argv], capsys)
    assert status == 2 and message in err and len(err.strip().splitlines()) == 1


def test_track_without_truth_needs_an_initial_box(dataset, tmp_path, capsys):
    import shutil

    copy = tmp_path / "no_truth"
    shutil.copytree(dataset, copy)
    (copy / "groundtruth.csv").write_text((dataset / "groundtruth.csv").read_text().splitlines()[0] + "\n")
    manifest = json.loads((copy / "manifest.json").read_text())
    manifest["counts"]["groundtruth"] = 0  # the manifest's counts must match the files
    (copy / "manifest.json").write_text(json.dumps(manifest))
    status, _, err = run_cli(["track", copy], capsys)
    assert status == 2 and "give --init-box and --init-point" in err


def test_unknown_scenario_is_an_input_error():
    from scenarios.experiments.ir_camera_fusion.data import scenario_paths
    from sensors.errors import InputError

    with pytest.raises(InputError, match="unknown scenario"):
        scenario_paths(["nope"])


def test_tuning_stages_inherit_earlier_choices_and_pick_the_lowest_error(dataset, monkeypatch):
    import importlib

    run_mod = importlib.import_module("scenarios.experiments.ir_camera_fusion.run")

    seq = load_sequence(dataset, "tiny")
    monkeypatch.setattr(run_mod, "scenario_paths", lambda names: [dataset])
    monkeypatch.setattr(run_mod, "dataset_for", lambda path, seed, root, workers: path)
    monkeypatch.setattr(run_mod, "load_sequence", lambda ds, name: seq)
    monkeypatch.setattr(run_mod, "TUNING_STAGES", (
        ("ir_only", {"ir_max_speed_mps": (0.45, 1.5)}),
        ("fused", {"sigma_ir_px": (25.0, 50.0)}),
    ))
    seen = []
    real = run_mod.run_trackers

    def spy(s, specs, init=None):
        seen.extend((name, params.ir_max_speed_mps, params.sigma_ir_px) for name, params, _ in specs)
        return real(s, specs, init)

    monkeypatch.setattr(run_mod, "run_trackers", spy)
    tun = run_mod.tune(0, dataset.parent, 1)
    ir_stage, fused_stage = tun["stages"]
    assert [r["ir_max_speed_mps"] for r in ir_stage["grid"]] == [0.45, 1.5]
    best = min(ir_stage["grid"], key=lambda r: r["mean_track_error_px"])
    assert ir_stage["selected"] == {"ir_max_speed_mps": best["ir_max_speed_mps"]}
    # the fused stage runs with the IR stage's choice in place, and the final settings hold both stages'
    assert {v for n, v, _ in seen if n == "fused"} == {best["ir_max_speed_mps"]}
    assert [n for n, *_ in seen] == ["ir_only", "ir_only", "fused", "fused"]
    assert set(tun["selected"]) == {"ir_max_speed_mps", "sigma_ir_px"}
    assert tun["seed"] == run_mod.TUNING_SEED_OFFSET


def _two_stage_tuning(run_mod, dataset, monkeypatch):
    monkeypatch.setattr(run_mod, "scenario_paths", lambda names: [dataset, dataset.parent / "other"])
    monkeypatch.setattr(run_mod, "dataset_for", lambda path, seed, root, workers: path)
    monkeypatch.setattr(run_mod, "TUNING_STAGES", (
        ("camera_only", {"position_noise_px": (20.0, 40.0), "velocity_noise_pxps": (75.0, 150.0)}),
        ("fused", {"sigma_ir_px": (25.0, 50.0, 75.0)}),
    ))


def test_tuning_tasks_cover_every_setting_and_sequence_once_whatever_the_worker_count(dataset, monkeypatch):
    import importlib

    import scenarios.parallel

    run_mod = importlib.import_module("scenarios.experiments.ir_camera_fusion.run")
    _two_stage_tuning(run_mod, dataset, monkeypatch)
    calls = []

    def fake_errors(ds_dir, name, tracker, params, seed):       # a made-up error per setting and sequence
        calls.extend((name, tracker, p) for p in params)
        k = 1.0 if name == "tiny" else 3.0
        return [k * abs(p.position_noise_px - 40.0) + abs(p.velocity_noise_pxps - 75.0) / 10 + abs(p.sigma_ir_px - 50.0)
                for p in params]

    monkeypatch.setattr(run_mod, "_tuning_errors", fake_errors)
    real_map = scenarios.parallel.parallel_map
    monkeypatch.setattr(scenarios.parallel, "parallel_map", lambda fn, items, **kw: real_map(fn, items))
    results = []
    for workers in (1, 2, 3, 7):
        calls.clear()
        results.append(run_mod.tune(0, dataset.parent, workers))
        assert len(calls) == len(set(calls)) == 2 * (4 + 3)
    assert all(r == results[0] for r in results)
    cam, fused = results[0]["stages"]
    assert cam["selected"] == {"position_noise_px": 40.0, "velocity_noise_pxps": 75.0}
    # the mean over the two sequences of the made-up errors, in grid order (sigma_ir_px at its default, 25)
    assert [r["mean_track_error_px"] for r in cam["grid"]] == [65.0, 72.5, 25.0, 32.5]
    assert fused["selected"] == {"sigma_ir_px": 50.0}


def test_tuning_in_two_processes_chooses_as_in_one(dataset, monkeypatch):
    import importlib

    run_mod = importlib.import_module("scenarios.experiments.ir_camera_fusion.run")
    _two_stage_tuning(run_mod, dataset, monkeypatch)
    monkeypatch.setattr(run_mod, "scenario_paths", lambda names: [dataset])
    assert run_mod.tune(0, dataset.parent, 1) == run_mod.tune(0, dataset.parent, 2)


def test_off_target_spells_are_runs_of_visible_frames_with_the_centre_outside_the_box():
    full = np.tile([100.0, 100.0, 140.0, 200.0], (12, 1))
    pred = np.tile([110.0, 120.0, 130.0, 180.0], (12, 1))      # centre (120, 150): inside
    pred[3:9] += 100.0                                          # centre outside from frame 3 to 8
    pred[5] = np.nan                                            # no box: the last centre is held
    visible = np.ones(12, dtype=bool)
    visible[6] = False                                          # hidden frames do not break a run
    times = np.arange(12) * 0.25
    assert scoring.off_target_spells(pred, full, visible, times) == [[0.75, 1.25]]
    assert scoring.off_target_spells(pred[:6], full[:6], visible[:6], times[:6]) == []   # 0.5 s < 1 s


def test_track_reports_its_start_and_view_draws_its_boxes(dataset, tmp_path, capsys):
    import cv2

    status, out, err = run_cli(["track", dataset, "--tracker", "camera_only", "--max-frames", "12", "--json"], capsys)
    assert status == 0 and err == ""
    res = json.loads(out)
    seq = load_sequence(dataset, "tiny")
    k0 = res["init_frame"]
    assert k0 == res["start_frame"] and res["init_box"] == list(seq.images[k0].box_xyxy)
    assert res["init_visible_fraction"] >= icf.config.START_VISIBLE_FRACTION and res["warnings"] == []
    tracks = tmp_path / "track.json"
    tracks.write_text(out)
    status, out, _ = run_cli(["view", dataset, "--out", tmp_path / "v.mp4", "--tracks", tracks, "--max-frames", "12",
                              "--quiet", "--json"], capsys)
    assert status == 0 and json.loads(out)["trackers"] == ["camera_only"]
    cap = cv2.VideoCapture(str(tmp_path / "v.mp4"))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 12
    cap.release()
    sheet = cv2.imread(str(tmp_path / "v.png"))
    yellow = np.all(np.abs(sheet.astype(int) - [0, 220, 255]) <= 40, axis=-1)   # the tracker's box colour (BGR)
    assert yellow.sum() > 50


def test_a_partial_start_is_warned_about():
    from scenarios.experiments.ir_camera_fusion.track import _init_warnings

    (w,) = _init_warnings(4, 0.49, True)
    assert "frame 4" in w and "49%" in w
    assert _init_warnings(0, 1.0, True) == []


def test_summary_intervals_bracket_the_means():
    seqs = {}
    for k, (f, c, i) in enumerate([(2.0, 10.0, 8.0), (4.0, 3.0, 9.0), (6.0, 12.0, 5.0)]):
        seqs[f"s{k}"] = {n: {"mean_track_error_px": e, "success": 1.0 / (1 + e), "restarts": [],
                             "lost_while_visible": 0, "recovery_s": [], "off_target_spells_s": [], "failures": []}
                         for n, e in (("fused", f), ("camera_only", c), ("ir_only", i))}
    s = summarise(seqs)
    lo, hi = s["mean_track_error_px_interval"]["fused"]
    assert lo <= s["mean_track_error_px"]["fused"] == 4.0 <= hi and lo >= 2.0 and hi <= 6.0
    assert s["fused_better_than_both_count"] == [1, 3]          # only s0: fused below both
    wlo, whi = s["fused_better_than_both_interval"]
    assert wlo < 1 / 3 < whi


def test_extra_tracker_seeds_reuse_the_first_and_differ_after(dataset, results):
    seq, res = results
    from scenarios.experiments.ir_camera_fusion.run import over_tracker_seeds, seed_scores

    first = {"tiny": {t: {k: res[t][k] for k in ("mean_track_error_px", "success")} for t in ("fused", "camera_only")}}
    extra = {"tiny": seed_scores(seq, ("fused", "camera_only"), None, (1,))}
    o = over_tracker_seeds(("fused", "camera_only"), [0, 1], first, extra)
    row0, row1 = o["per_seed"]
    assert row0["fused_mean_track_error_px"] == pytest.approx(res["fused"]["mean_track_error_px"], abs=1e-3)
    again = icf.run_tracker("fused", seq, None, 1)["mean_track_error_px"]
    assert row1["fused_mean_track_error_px"] == pytest.approx(again, abs=1e-3)
    assert o["spread"]["fused_mean_track_error_px"]["n"] == 2
