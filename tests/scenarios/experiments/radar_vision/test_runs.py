"""The radar-vision runs (scenarios/experiments/radar_vision/runs.py): a small truth-detector run, its JSON
keys and ranges, determinism, the Swerling-1 check, the options."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest

from scenarios.experiments import experiments
from scenarios.experiments import radar_vision as rv
from sensors.errors import InputError
from tests.scenarios.experiments.radar_vision.conftest import ALL_METHODS, small_config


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
    assert rv.METHODS == ALL_METHODS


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
    cal = r["calibration"]
    assert cal["size_x_range2_cv"] < 0.1  # size * range^2 is nearly constant (Fig. 28)


def test_result_is_the_json_metrics_with_the_artefacts_beside_them(small_run):
    back = json.loads(json.dumps(small_run))
    assert back == json.loads(json.dumps(dict(small_run)))
    assert set(small_run.artefacts) >= {"truth", "rcs_samples"}
    assert "artefacts" not in back
    plain = pickle.loads(pickle.dumps(small_run))
    assert type(plain) is dict and plain == dict(small_run)


def test_rank_constraint_beats_hungarian_on_mixed_traffic(small_run):
    mixed = small_run["by_scene_type"]["mixed_cars_trucks"]["accuracy"]
    assert mixed["rank_constrained"] >= mixed["hungarian"]
    assert mixed["rank_constrained"] > 0.7


def test_deterministic_and_the_same_in_one_process_as_in_two(small_run):
    assert small_run.artefacts and rv.Config().workers == 2      # small_run's blocks ran in two processes
    again = rv.run(small_config(scenes=40, detector="truth", gp_calibration_scenes=40, workers=1), progress=False)

    def strip(r):  # timings (any key ending in "seconds") are the only thing that may differ
        if isinstance(r, dict):
            return {k: strip(v) for k, v in r.items() if not k.endswith("seconds")}
        return [strip(v) for v in r] if isinstance(r, list) else r

    assert strip(again) == strip(small_run)
    assert {"fluctuation_check", "fluctuation_check_integrated", "heldout"} <= set(again)
    assert again.artefacts.keys() == small_run.artefacts.keys()
    # every block's share, merged as the serial run's
    assert again.artefacts["fingerprints"] == small_run.artefacts["fingerprints"]
    samples, ref = again.artefacts["rcs_samples"], small_run.artefacts["rcs_samples"]
    assert samples.keys() == ref.keys() and len(samples) == 3
    for k in samples:
        assert len(samples[k]) == len(ref[k]) == 2 and all(np.array_equal(a, b) for a, b in zip(samples[k], ref[k]))


def test_ground_plane_extension_beats_eq29_where_eq29_falls_short(small_run):
    by = small_run["by_scene_type"]
    for st in ("mixed_cars_trucks", "radar_miss"):
        acc = by[st]["accuracy"]
        assert acc["rank_constrained_ground_plane"] >= acc["rank_constrained"], st
    # the gate lets a silent vehicle's detection stay unassigned: a clear gain on radar_miss
    miss = by["radar_miss"]["accuracy"]
    assert miss["rank_constrained_ground_plane"] > miss["rank_constrained"] + 0.1
    assert small_run["accuracy"]["rank_constrained_ground_plane"] > small_run["accuracy"]["rank_constrained"]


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


def test_extension_cue_diagnostics(small_run):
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


def test_bad_options():
    for field, value in (("scenes", 0), ("gp_calibration_scenes", -1), ("box_noise_px", -1.0), ("radar_scans", 0),
                         ("fluctuation_integration_scans", 99), ("detector", "sift"), ("heldout_seeds", 0),
                         ("frames_per_scene", 0), ("tuning_scenes", 0), ("heldout_scenes", -1)):
        with pytest.raises(InputError, match=f"radar-vision: {field}: "):
            small_config(**{field: value})


def test_every_held_out_seed_needs_a_scenario():
    with pytest.raises(InputError, match="heldout_scenes \\(3\\) must be 0 or at least heldout_seeds"):
        small_config(heldout_scenes=3, heldout_seeds=5)
    assert small_config(heldout_scenes=0, heldout_seeds=5).heldout_scenes == 0


def test_bad_flags_name_the_flag(capsys):
    from tests.conftest import run_cli

    status, _, err = run_cli(["experiment", "radar-vision", "--radar-scans", "0"], capsys)
    assert status == 2 and "--radar-scans" in err and "greater than or equal to 1" in err
