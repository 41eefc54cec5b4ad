"""Fuzzing the dataset readers through ``export ptb`` (RGB-D stream) and ``associate`` (camera + radar):
mutated manifest, index, ground truth, detections, PNG and npy files."""

from __future__ import annotations

import csv
import io
import json
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from tests.fuzz.conftest import mutated_copy
from tests.fuzz.harness import check, run_bounded
from tests.fuzz.mutate import csv_mutation, json_mutation, npy_mutation, png_mutation

RGBD_FILES = ["manifest.json", "groundtruth.csv", "rgbd/kinect/index.csv", "rgbd/kinect/color/000001.png",
              "rgbd/kinect/depth/000002.png"]
HW_FILES = ["manifest.json", "groundtruth.csv", "camera/front/index.csv", "camera/front/detections.csv",
            "radar/radar/index.csv", "radar/radar/detections.csv", "radar/radar/profiles.npy",
            "radar/radar/range_bins_m.npy", "camera/front/color/000001.png"]


def _mutation(data, base: Path, rel: str):
    f = base / rel
    if rel.endswith(".json"):
        return data.draw(json_mutation(json.loads(f.read_text())))
    if rel.endswith(".csv"):
        return data.draw(csv_mutation(list(csv.reader(io.StringIO(f.read_text())))))
    if rel.endswith(".npy"):
        return data.draw(npy_mutation(np.load(f)))
    depth = "/depth/" in rel
    shape = (40, 48) if depth else ((40, 48, 3) if "rgbd" in rel else (480, 640, 3))
    return data.draw(png_mutation(shape, "uint16" if depth else "uint8"))


@given(rel=st.sampled_from(RGBD_FILES), data=st.data())
def test_export_ptb_on_mutated_datasets(rgbd_dataset, capsys, rel, data):
    m = _mutation(data, rgbd_dataset, rel)
    with mutated_copy(rgbd_dataset, rel, m) as d, tempfile.TemporaryDirectory() as o:
        out = run_bounded(["export", "ptb", d, "--out", Path(o) / "seq"], capsys)
        check(out, f"{rel}: {m.label}", m.invalid)
        if out.kind == "error":
            assert not (Path(o) / "seq").exists(), "a failed export left its output behind"


@given(rel=st.sampled_from(HW_FILES), data=st.data())
def test_associate_on_mutated_datasets(highway_dataset, capsys, rel, data):
    m = _mutation(data, highway_dataset, rel)
    with mutated_copy(highway_dataset, rel, m) as d:
        out = run_bounded(["associate", d, "--json"], capsys)
        check(out, f"{rel}: {m.label}", m.invalid and rel != "camera/front/color/000001.png")


ICAM_FILES = ["manifest.json", "ir.csv", "groundtruth.csv", "camera/c920/index.csv", "camera/c920/color/000002.png"]


@given(rel=st.sampled_from(ICAM_FILES), data=st.data())
def test_track_on_mutated_ir_camera_datasets(ir_camera_dataset, capsys, rel, data):
    m = _mutation(data, ir_camera_dataset, rel)
    with mutated_copy(ir_camera_dataset, rel, m) as d:
        out = run_bounded(["track", d, "--max-frames", "4", "--json"], capsys)
        check(out, f"{rel}: {m.label}", m.invalid and rel != "groundtruth.csv")


@given(rel=st.sampled_from(RGBD_FILES), data=st.data())
def test_track_on_mutated_rgbd_datasets(rgbd_dataset, capsys, rel, data):
    """``track`` reads an RGB-D dataset directly (no export): the same files, the same contract."""
    m = _mutation(data, rgbd_dataset, rel)
    with mutated_copy(rgbd_dataset, rel, m) as d:
        out = run_bounded(["track", d, "--json"], capsys)
        check(out, f"{rel}: {m.label}", m.invalid)
