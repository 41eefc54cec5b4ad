"""``depthfusion associate`` (scenarios/cli/associate.py): method names as in the experiment's JSON, the experiment's
extension parameters and scoring, the shipped HOG model, bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from algorithms.association.rank_constrained import associate_rank_constrained
from scenarios.experiments.radar_vision.config import EXTENSION, GP_REFERENCE, METHODS
from scenarios.experiments.radar_vision.scoring import extension_kwargs, ground_plane_depths
from sensors.formats.dataset import Dataset
from tests.conftest import REPO, run_cli


@pytest.fixture(scope="module")
def highway_dataset(tmp_path_factory):
    from scenarios.datasets.generate import generate

    return generate(REPO / "scenarios/highway/radar_miss.toml", tmp_path_factory.mktemp("hw") / "a", seed=2,
                    timestamp=False)


def test_methods_are_the_experiments(highway_dataset, capsys):
    for m in METHODS:
        status, out, _ = run_cli(["associate", highway_dataset, "--method", m, "--json"], capsys)
        assert status == 0 and json.loads(out)["summary"]["method"] == m
    status, _, err = run_cli(["associate", highway_dataset, "--method", "eq29"], capsys)
    assert status == 2 and "invalid choice" in err


def test_extension_runs_with_the_experiments_parameters(highway_dataset, capsys):
    """The command's extension is the experiment's: ``GP_REFERENCE`` through the experiment's own cue and cost."""
    status, out, _ = run_cli(["associate", highway_dataset, "--method", EXTENSION, "--json"], capsys)
    assert status == 0
    res = json.loads(out)
    ds = Dataset(highway_dataset)
    frames = list(ds.camera_frames(ds.camera_sensors()[0]))
    scans = ds.radar_scans()
    radar_pos = ds.rig.radar[0].position_m
    par = {**GP_REFERENCE, "amp_weight": 0.0}  # no --rcs-prior: no amplitude cue
    for f, fr in zip(frames, res["frames"]):
        scan = min(scans, key=lambda s: abs(s.t - f.t))
        boxes = np.array([d.box_xyxy for d in f.detections], dtype=float).reshape(-1, 4)
        ranges = np.array([d.range_m for d in scan.detections])
        const = f.intrinsics.fx * f.intrinsics.fy * 1.8 * 1.5
        depth = ground_plane_depths(boxes, const, f.intrinsics, f.extrinsics, radar_pos, par["cue"])
        a = associate_rank_constrained(ranges, boxes, None, **extension_kwargs(
            par, depth, boxes, (ranges, None), f.intrinsics, f.extrinsics))
        got = [d["range_m"] for d in fr["detections"]]
        want = [float(ranges[k]) if k >= 0 else None for k in a.detection_to_return]
        assert got == want
    s = res["summary"]
    assert s["scored_vehicles"] >= 3 and s["accuracy"] is not None


def test_text_output_and_amplitude_cue(highway_dataset, capsys):
    status, out, _ = run_cli(["associate", highway_dataset, "--method", EXTENSION, "--rcs-prior",
                              REPO / "results" / "radar-vision.json"], capsys)
    assert status == 0 and "ground truth:" in out and "correct" in out.splitlines()[0]
    assert out.splitlines()[-1].startswith(f"# {EXTENSION}:")


def test_hog_uses_the_shipped_model(highway_dataset, capsys):
    status, out, _ = run_cli(["associate", highway_dataset, "--hog", "--json"], capsys)
    assert status == 0
    labels = {d["label"] for fr in json.loads(out)["frames"] for d in fr["detections"]}
    assert labels <= {"vehicle"}


def test_bad_input_exit_2(highway_dataset, tmp_path, capsys):
    status, _, err = run_cli(["associate", tmp_path / "nope"], capsys)
    assert status == 2 and "not a dataset directory" in err
    status, _, err = run_cli(["associate", highway_dataset, "--size-const", "-1"], capsys)
    assert status == 2 and "--size-const" in err
    bad = tmp_path / "prior.json"
    bad.write_text("{not json")
    status, _, err = run_cli(["associate", highway_dataset, "--method", EXTENSION, "--rcs-prior", bad], capsys)
    assert status == 2 and "not valid JSON" in err and len(err.strip().splitlines()) == 1
    bad.write_text(json.dumps({"extension": {"rcs_prior": None}}))
    status, _, err = run_cli(["associate", highway_dataset, "--method", EXTENSION, "--rcs-prior", bad], capsys)
    assert status == 2 and "no RCS prior" in err
    status, _, err = run_cli(["associate", highway_dataset, "--hog-model", tmp_path / "none.npz"], capsys)
    assert status == 2 and "HOG model file not found" in err
    status, _, err = run_cli(["associate", highway_dataset, "--method", "hungarian", "--rcs-prior",
                              REPO / "results" / "radar-vision.json"], capsys)
    assert status == 2 and "--rcs-prior" in err
