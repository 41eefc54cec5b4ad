"""The scenario preview: the plan's content, the timeline against the rendered truth, the warnings, the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from scenarios.authoring.preview import preview
from scenarios.authoring.visibility import FULL_OCCLUSION_BELOW, PARTIAL_OCCLUSION_BELOW, runs
from tests.conftest import REPO, run_cli

SMALL = Path(__file__).with_name("small_occlusion.toml")


def _variant(tmp_path, old: str, new: str, name: str = "variant.toml") -> Path:
    text = SMALL.read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new))
    return path


def test_thresholds_are_the_rendered_truths():
    from sim.indoor import camera_base

    assert (FULL_OCCLUSION_BELOW, PARTIAL_OCCLUSION_BELOW) == (camera_base.FULL_OCCLUSION_BELOW,
                                                               camera_base.PARTIAL_OCCLUSION_BELOW)


def test_plan_shows_the_occluder_in_its_colour_where_it_stands(tmp_path):
    res = preview(SMALL, tmp_path / "p.png")
    img = cv2.imread(str(res.out))[:, :, ::-1]
    col, row = res.plan_px(0.0, 1.6)  # the cabinet's centre, drawn in its colour (0.1, 0.6, 0.2)
    assert np.abs(img[row, col].astype(int) - [26, 153, 51]).max() <= 3
    col2, row2 = res.plan_px(0.0, 0.8)  # in front of it: the camera's field of view, not the cabinet
    assert np.abs(img[row2, col2].astype(int) - [26, 153, 51]).max() > 40
    green = np.all(np.abs(img.astype(int) - [26, 153, 51]) <= 3, axis=-1)
    ys, xs = np.nonzero(green)
    # the cabinet is 0.7 m wide: its pixels span about that much of the plan
    span = (res.plan_px(0.35, 1.6)[0] - res.plan_px(-0.35, 1.6)[0])
    assert abs((xs.max() - xs.min() + 1) - span) <= 3


def test_full_occlusion_interval_matches_the_render_within_a_tenth_of_a_second(tmp_path):
    from scenarios.datasets.rgbd import run_xz_scenario

    res = preview(SMALL, tmp_path / "p.png")
    (a, b), = res.summary["cameras"]["kinect"]["target"]["full_s"]
    _, truth = run_xz_scenario(SMALL)
    rows = sorted((g.t, g.image.visible_fraction) for g in truth if g.object_id == "target" and g.image is not None)
    t = np.array([r[0] for r in rows])
    f = np.array([r[1] for r in rows])
    (ta, tb), = runs(t, f < FULL_OCCLUSION_BELOW)
    assert abs(a - ta) <= 0.1 and abs(b - tb) <= 0.1, ((a, b), (ta, tb))
    assert res.warnings == []


def test_warns_when_the_promised_full_occlusion_does_not_happen(tmp_path):
    path = _variant(tmp_path, "position_m = [0.0, 1.6]", "position_m = [1.5, 1.6]")
    res = preview(path, tmp_path / "p.png")
    assert any("never fully occluded" in w for w in res.warnings)
    assert res.summary["cameras"]["kinect"]["target"]["full_s"] == []


def test_warns_about_a_person_leaving_the_room_and_a_partial_first_frame(tmp_path):
    path = _variant(tmp_path, "start_m = [-1.5, 3.0]", "start_m = [0.0, 3.0]")
    text = path.read_text().replace("x_max_m = 3.0", "x_max_m = 1.5")
    path.write_text(text)
    res = preview(path, tmp_path / "p.png")
    assert any("leaves the room through the x_max_m wall" in w for w in res.warnings)
    assert any("first frame" in w and "partial box" in w for w in res.warnings)


def test_cli_writes_the_png_and_json(tmp_path, capsys):
    out = tmp_path / "pic.png"
    status, stdout, err = run_cli(["preview", SMALL, "--out", out, "--json"], capsys)
    assert status == 0 and out.is_file() and err == ""
    summary = json.loads(stdout)
    assert summary["target"] == "target" and summary["cameras"]["kinect"]["target"]["full_s"]
    status, _, err = run_cli(["preview", SMALL, "--out", tmp_path / "pic.jpg"], capsys)
    assert status == 2 and "PNG" in err


@pytest.mark.parametrize("name", ["xz/fig24_static_occluder.toml", "ir_camera/hallway_platform_follow.toml",
                                  "ir/left_to_right.toml"])
def test_shipped_indoor_scenarios_preview_without_warnings(tmp_path, name):
    res = preview(REPO / "scenarios" / name, tmp_path / "p.png")
    assert res.out.is_file() and res.warnings == []
