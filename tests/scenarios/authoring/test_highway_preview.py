"""The highway preview: every vehicle's fate under the detection rule, the plan's content."""

from __future__ import annotations

import cv2
import numpy as np

from scenarios.authoring.highway_plan import CLASS_COLORS
from scenarios.authoring.preview import preview
from sim.highway import detection_rule as rule
from tests.conftest import REPO


def test_highway_preview_lists_vehicles_and_draws_them(tmp_path):
    res = preview(REPO / "scenarios" / "highway" / "mixed_cars_trucks.toml", tmp_path / "hw.png")
    assert res.kind == "highway" and res.out.is_file()
    frames = res.summary["frames"]
    assert len(frames) == 2
    reasons = {r["not_detected_because"] for f in frames for r in f["vehicles"]}
    assert reasons <= {None, "out_of_view", "hidden", "cut_by_border", "too_small"}
    dets = [r for f in frames for r in f["vehicles"] if r["not_detected_because"] is None]
    assert dets and all(r["in_image_fraction"] >= rule.MIN_IN_IMAGE_FRACTION
                        and r["visible_fraction"] >= rule.MIN_VISIBLE_FRACTION for r in dets)
    assert frames[0]["detections"] == sum(r["not_detected_because"] is None for r in frames[0]["vehicles"])
    img = cv2.imread(str(res.out))[:, :, ::-1].astype(int)
    for r in frames[0]["vehicles"]:
        col, row = res.plan_px(r["x_m"] - 1.2, r["y_m"])  # behind the centre (its radar dot), inside the footprint
        want = np.array([int(CLASS_COLORS[r["class"]][i:i + 2], 16) for i in (1, 3, 5)])
        assert np.abs(img[row, col] - want).max() <= 12, r["id"]
