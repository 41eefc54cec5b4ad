"""The radar-vision experiment: a small truth-detector run, its JSON keys, the report section."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scenarios.experiments import experiments
from scenarios.experiments import radar_vision as rv
from sensors.errors import InputError


def _args(**kw):
    return rv.Config.from_options({"seed": 0, **kw}, where="radar-vision")


@pytest.fixture(scope="module")
def small_run():
    return rv.run(_args(scenes=40, detector="truth", gp_calibration_scenes=40), progress=False)


ALL_METHODS = ("rank_constrained", "hungarian", "rank_constrained_ground_plane")


def _fractions(block):
    for key in ("accuracy", "false_return_rejection", "staged_accuracy", "false_alarm_assigned"):
        assert set(block[key]) == set(ALL_METHODS)
        for m in ALL_METHODS:
            v = block[key][m]
            assert v is None or 0.0 <= v <= 1.0
    assert set(block["position_error_m"]) == set(ALL_METHODS)
    for m in ALL_METHODS:
        assert block["position_error_m"][m] is None or block["position_error_m"][m] >= 0.0


def test_registered():
    assert experiments()["radar-vision"] is rv and rv.ORDER == 40


def test_small_truth_run_keys_and_ranges(small_run):
    r = small_run
    for key in ("scenes", "accuracy", "by_scene_type", "false_return_rejection", "position_error_m"):
        assert key in r
    assert r["scenes"] == 40 and "hog" not in r
    assert set(r["by_scene_type"]) == set(rv.SCENE_TYPES)
    _fractions(r)
    for block in r["by_scene_type"].values():
        _fractions(block)
        assert block["scenes"] == 10
    assert r["position_error_m"]["rank_constrained"] >= 0
    json.dumps(r)  # JSON-able
    cal = r["calibration"]
    assert cal["size_x_range2_cv"] < 0.1  # size * range^2 is nearly constant (Fig. 28)


def test_rank_constraint_beats_hungarian_on_mixed_traffic(small_run):
    mixed = small_run["by_scene_type"]["mixed_cars_trucks"]["accuracy"]
    assert mixed["rank_constrained"] >= mixed["hungarian"]
    assert mixed["rank_constrained"] > 0.7


def test_deterministic(small_run):
    again = rv.run(_args(scenes=40, detector="truth", gp_calibration_scenes=40), progress=False)

    def strip(r):
        out = {k: v for k, v in r.items() if k != "seconds"}
        out["extension"] = {k: v for k, v in r["extension"].items() if k != "seconds"}
        return out

    assert strip(again) == strip(small_run)


@pytest.fixture(scope="module")
def small_report(small_run, tmp_path_factory):
    out = tmp_path_factory.mktemp("rv_report")
    return rv.report(small_run, out), out


def test_report_writes_figures(small_report):
    md, tmp_path = small_report
    assert md.startswith("## radar-vision")
    assert "dissertation" in md
    for name in ("radar_vision_calibration.png", "radar_vision_range_profiles.png", "radar_vision_scenes.png",
                 "radar_vision_rcs_prior.png"):
        assert (tmp_path / name).stat().st_size > 1000
        assert f"]({name})" in md
    # the targets come first, each with a measured figure and a verdict
    targets = md[md.index("**Targets**"):md.index("**Discussion.**")]
    assert targets.count("**met**") + targets.count("**not met**") >= 3


def test_ground_plane_extension_beats_eq29_where_eq29_falls_short(small_run):
    by = small_run["by_scene_type"]
    for st in ("mixed_cars_trucks", "radar_miss"):
        acc = by[st]["accuracy"]
        assert acc["rank_constrained_ground_plane"] >= acc["rank_constrained"], st
    # the gate lets a silent vehicle's detection stay unassigned: a clear gain on radar_miss
    miss = by["radar_miss"]["accuracy"]
    assert miss["rank_constrained_ground_plane"] > miss["rank_constrained"] + 0.1
    assert small_run["accuracy"]["rank_constrained_ground_plane"] > small_run["accuracy"]["rank_constrained"]


def test_extension_parameters_selected_on_separate_scenes(small_run):
    ext = small_run["extension"]
    assert ext["method"] == rv.EXTENSION and ext["calibration_scenes"] == 40
    assert {k: ext[k] for k in rv.GP_KEYS} in rv.GP_GRID
    assert len(ext["grid"]) == len(rv.GP_GRID)
    # the first version's candidates and the predicted-range ones (both rank orders) compete
    assert {(g["cue"], g["rank_by"]) for g in ext["grid"]} == {("depth", "bottom"), ("range", "bottom"),
                                                                ("range", "depth")}
    accs = [g["accuracy"] for g in ext["grid"]]
    assert all(0.0 <= a <= 1.0 for a in accs)
    chosen = [g for g in ext["grid"] if all(g[k] == ext[k] for k in rv.GP_KEYS)]
    assert len(chosen) == 1 and chosen[0]["accuracy"] == max(accs)
    assert ext["grid"].index(chosen[0]) == accs.index(max(accs))  # ties: the first in GP_GRID
    assert "[seed, 40, 3]" in ext["selected_on"]
    fixed = rv.select_extension(0, 0)
    assert {k: fixed[k] for k in rv.GP_KEYS} == rv.GP_FIXED
    assert fixed["grid"] == []


def test_report_shows_three_methods(small_run, small_report):
    md, tmp_path = small_report
    assert (tmp_path / "radar_vision_mixed_vs_hungarian.png").stat().st_size > 1000
    assert "our extension" in md and "ground-plane" in md
    header = next(line for line in md.splitlines() if line.startswith("| | dissertation"))
    assert header.count("|") == 6  # label, dissertation and three methods
    row = next(line for line in md.splitlines() if line.startswith("| mixed_cars_trucks"))
    ext = small_run["by_scene_type"]["mixed_cars_trucks"]["accuracy"]["rank_constrained_ground_plane"]
    assert f"{100 * ext:.1f} %" in row
    assert "98 % target" in md
    summ = rv.summary(small_run)
    assert summ.count("ground-plane") >= 1


def test_return_owners_one_to_one():
    owners = rv.return_owners(np.array([10.0, 10.1, 30.0, 55.0]), np.array([10.05, 30.2]), ["a", "b"])
    assert owners.count("a") == 1 and owners[2] == "b" and owners[3] is None


def test_bad_options():
    for field, value in (("scenes", 0), ("gp_calibration_scenes", -1), ("box_noise_px", -1.0), ("radar_scans", 0),
                         ("fluctuation_integration_scans", 99), ("detector", "sift")):
        with pytest.raises(InputError, match=f"radar-vision: {field}: "):
            _args(**{field: value})


def test_bad_flags_name_the_flag(capsys):
    from tests.conftest import run_cli

    status, _, err = run_cli(["experiment", "radar-vision", "--radar-scans", "0"], capsys)
    assert status == 2 and "--radar-scans" in err and "greater than or equal to 1" in err


def test_extension_cue_diagnostics(small_run, small_report):
    d = small_run["extension_diagnostics"]
    bands = d["cue_error_by_range"]
    assert sum(b["vehicles"] for b in bands.values()) > 50
    near, far = bands["below_20m"], bands["40m_and_beyond"]
    for c in ("depth", "range"):
        # one pixel of box bottom is z^2 / (f h) metres: far vehicles' cues err much more than near ones'
        assert far[c]["median_abs_error_m"] > 3 * near[c]["median_abs_error_m"]
        assert near[c]["median_abs_error_m"] < 0.5
    assert 0 <= d["wrong_at_40m_and_beyond"] <= d["wrong_with_return"]
    # every wrong extension association has exactly one kind
    assert set(d["errors"]) == set(rv.EXT_ERROR_KINDS)
    wrong = round(small_run["detected_vehicles"] * (1 - small_run["accuracy"]["rank_constrained_ground_plane"]))
    assert sum(d["errors"].values()) == wrong
    md, _ = small_report
    assert "| cue | rank order | cost | gate | calibration accuracy |" in md
    assert md.count("(selected)") == 1
    assert "Predicted radar range" in md


def test_range_dependent_and_amplitude_candidates_compete(small_run):
    ext = small_run["extension"]
    costs = {g["cost"] for g in ext["grid"]}
    assert costs == {"log", "squared", "normalized"}
    assert any(g["amp_weight"] > 0 for g in ext["grid"])
    # the first versions' candidates are still there, first in the grid (a tie keeps them)
    assert ext["grid"][0]["cost"] == "log" and ext["grid"][0]["amp_weight"] == 0.0


def test_rcs_prior_is_learned_on_calibration_scenes_and_recovers_the_class_table(small_run):
    """The amplitude cue's prior comes from the calibration scenes, not from ``sim.physics.radar.RCS_M2``; learned
    there it recovers the simulator's class RCS: a truck-high vehicle ~10 dB above a car-high one."""
    from algorithms.association.radar_vision import RcsPrior
    from sim.physics.radar import RCS_M2

    prior = small_run["extension"]["rcs_prior"]
    assert prior is not None and prior["n_samples"] >= 50
    p = RcsPrior.from_dict(prior)
    car, truck = p.predict([1.5, 3.5])
    assert truck - car == pytest.approx(10.0 * np.log10(RCS_M2["truck"] / RCS_M2["car"]), abs=1.5)
    assert p.sigma_db_ < 3.0  # Swerling 0: class-mean RCS, only the height estimate is noisy
    # with fluctuating (Swerling-1) returns the learned spread is several dB
    fl = small_run["fluctuation_check"]["extension"]["rcs_prior"]
    assert fl["sigma_db"] > 3.0


def test_fluctuation_check_reported(small_run, small_report):
    fc = small_run["fluctuation_check"]
    assert fc["swerling"] == 1 and fc["scenes"] == 40
    assert {k: fc["extension"][k] for k in rv.GP_KEYS} in rv.GP_GRID
    for st in ("mixed_cars_trucks", "radar_miss"):
        assert fc["by_scene_type"][st][rv.EXTENSION] >= fc["by_scene_type"][st]["rank_constrained"], st
    md, _ = small_report
    assert "Swerling 1" in md
    fi = small_run["fluctuation_check_integrated"]
    assert fi["radar_scans"] == 4 and fi["scenes"] == 40
    # four scans' powers integrated: the learned prior's spread narrows against single fluctuating scans
    assert fi["extension"]["rcs_prior"]["sigma_db"] < 0.7 * fc["extension"]["rcs_prior"]["sigma_db"]
    assert "integrated over 4 consecutive scans" in md


def test_earlier_scans_move_the_vehicles_by_their_relative_velocity():
    sim = rv._Simulator(np.random.default_rng(5), radar_scans=3)
    try:
        scene = sim.next_scene("same_size_cars")
    finally:
        sim.close()
    assert len(scene.earlier_scans) == 2
    assert [s.t for s in scene.earlier_scans] == pytest.approx([scene.t - 0.1, scene.t - 0.05])
    r, a = scene.returns()
    assert r.tolist() == [d.range_m for d in scene.scan.detections]
    # every vehicle return of the latest scan is found again 50 ms earlier within the gate
    prev = np.array([d.range_m for d in scene.earlier_scans[-1].detections])
    for true_r in scene.radar_true_ranges_m:
        assert np.min(np.abs(prev - true_r)) < 0.5


def test_small_hog_run_refines_boxes_and_reports_both(tmp_path):
    r = rv.run_hog(8, 0, train_episodes=4, keep_examples=True)
    v = r["vision"]
    assert v["box_regression"] and v["matched_detections"] > 0
    err = v["median_bottom_error_px"]
    assert err["refined"] < err["window"]
    uw = r["unrefined_windows"]
    assert set(uw["accuracy"]) == set(rv.METHODS)
    assert uw["size_constant_px2_m2"] != r["calibration"]["size_constant_px2_m2"]
    md = rv.report({**rv.run(_args(scenes=8, detector="truth", gp_calibration_scenes=8,
                                   fluctuation_check_scenes=0), progress=False), "hog": r}, tmp_path)
    assert "without box regression" in md and "bounding-box regression" in md
    # the trained detector is saved beside the report and runs on a dataset's images via `associate`
    from tests.conftest import REPO
    from scenarios.cli.associate import associate_dataset
    from scenarios.datasets.generate import generate

    model = tmp_path / rv.HOG_MODEL_FILE
    assert model.stat().st_size > 1000 and rv.HOG_MODEL_FILE in md
    ds = generate(REPO / "scenarios/highway/same_size_cars.toml", tmp_path / "hw", seed=1, timestamp=False)
    from algorithms.detection.hog import HOGVehicleDetector

    res = associate_dataset(ds, "ground-plane", detector=HOGVehicleDetector.load(model))
    labels = {d["label"] for fr in res["frames"] for d in fr["detections"]}
    assert res["summary"]["frames"] >= 2 and labels <= {"vehicle"}
