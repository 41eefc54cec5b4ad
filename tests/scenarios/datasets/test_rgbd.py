"""The section 3 occlusion scenarios: files, ground truth, datasets, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from sensors.formats.dataset import Dataset
from sensors.errors import InputError
from sensors.records import RGBDFrame
from sim.indoor.rgbd import TARGET_ID, frame_times
from scenarios.datasets.rgbd import (
    generate_xz_dataset,
    iter_xz_scenario,
    load_xz_scenario,
    run_xz_scenario,
    shipped_xz_scenarios,
    target_truth,
)


def test_every_shipped_scenario_loads():
    paths = shipped_xz_scenarios()
    names = {p.stem for p in paths}
    assert len(paths) >= 9
    assert {"fig19_linear_walk", "fig20_crossing_partial", "fig21_short_full", "fig22_long_partial",
            "fig23_person_passes", "fig24_static_occluder", "fig25_nested", "similar_clothes",
            "lighting_change"} <= names
    for path in paths:
        sc, rig, text, _ = load_xz_scenario(path)
        cam = [c for c in rig.camera if c.kind == "rgbd"][0]
        assert (cam.width, cam.height) == (512, 424) and cam.max_range_m == 4.5
        assert TARGET_ID in {p.id for p in sc.person}
        assert 4.0 <= sc.scenario.duration_s <= 8.0 and text


def test_similar_clothes_and_lighting_are_what_they_say():
    sc, _, _, _ = load_xz_scenario("similar_clothes")
    t, o = sc.person
    assert (t.shirt_color, t.pants_color) == (o.shirt_color, o.pants_color)
    _, rig, _, _ = load_xz_scenario("lighting_change")
    assert rig.camera[0].params["lighting"][0]["gain"] < 0.5


def test_scenario_without_target_is_an_input_error(tmp_path):
    text = (shipped_xz_scenarios()[0]).read_text().replace('id = "target"', 'id = "someone"')
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    with pytest.raises(InputError, match="target"):
        load_xz_scenario(bad)


def test_bad_camera_params_are_input_errors_at_load(tmp_path):
    text = (shipped_xz_scenarios()[0]).read_text().replace("fps = 30.0", "fps = 30.0\nnoise_level = 3")
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    with pytest.raises(InputError, match=r"bad\.toml: rig\.camera\[0\]\.params\.noise_level: unknown parameter"):
        load_xz_scenario(bad)
    text = (shipped_xz_scenarios()[0]).read_text().replace(
        "fps = 30.0", "fps = 30.0\n[[rig.camera.params.lighting]]\nt_s = 1.0\ngain = -2.0")
    bad.write_text(text)
    with pytest.raises(InputError, match=r"bad\.toml: rig\.camera\[0\]\.lighting\[0\]\.gain"):
        load_xz_scenario(bad)


def test_frame_times():
    assert frame_times(0.1, 30.0).tolist() == pytest.approx([0.0, 1 / 30, 2 / 30])
    assert len(frame_times(5.0, 30.0)) == 150


def _inside(box, u, v):
    x0, y0, x1, y1 = box
    return x0 <= u <= x1 and y0 <= v <= y1


def test_ground_truth_boxes_contain_the_projected_target():
    frames, truth = run_xz_scenario("fig20_crossing_partial", frames=[0, 66])
    assert [f.t for f in frames] == pytest.approx([0.0, 66 / 30])
    assert all(isinstance(f, RGBDFrame) and f.depth_m.shape == (424, 512) for f in frames)
    tt = target_truth(truth)
    assert len(tt) == 2 and all(g.target for g in tt)
    assert {g.object_id for g in truth} == {"target", "occluder"}
    for f, g in zip(frames, tt):
        assert g.t == f.t
        e = g.image
        x, y, z = e.camera_xyz_m
        assert e.xz_m == (x, z) and 2.5 < z < 3.5
        k = f.intrinsics
        u, v = k.fx * x / z + k.cx, k.fy * y / z + k.cy
        assert _inside(e.box_xyxy, u, v)
        vb = e.visible_box_xyxy
        assert e.box_xyxy[0] <= vb[0] and vb[2] <= e.box_xyxy[2] + 1e-9
        # the ground-contact point projects near the bottom of the full box
        vbot = k.fy * (y + 0.5 * g.size_m[2]) / z + k.cy
        assert abs(vbot - e.box_xyxy[3]) < 15
        if g.image.occlusion == "none":  # depth pixels inside the box are the target's
            x0, y0, x1, y1 = (int(round(c + 0.5)) for c in vb)
            d = f.depth_m[y0:y1, x0:x1]
            assert abs(float(np.median(d[d > 0])) - z) < 0.3
    assert tt[0].image.visible_fraction == pytest.approx(1.0)
    assert 0.2 < tt[1].image.visible_fraction < 0.9  # the crossing: partial occlusion
    assert tt[1].image.occlusion == "partial"


def test_static_occluder_hides_the_target_completely():
    _, truth = run_xz_scenario("fig24_static_occluder", frames=[72], noise=False)
    g = target_truth(truth)[0]
    assert g.image.visible_fraction == 0.0 and g.image.visible_box_xyxy is None
    assert g.image.box_xyxy is not None and g.image.occlusion == "full"
    cab = [t for t in truth if t.object_id == "cabinet"][0]
    assert cab.cls == "occluder" and cab.image.visible_fraction == pytest.approx(1.0)


def test_same_seed_same_frames_whatever_the_workers():
    a, ta = run_xz_scenario("fig19_linear_walk", frames=[3, 4], seed=5)
    b, tb = run_xz_scenario("fig19_linear_walk", frames=[3, 4], seed=5, workers=2)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.depth_m, y.depth_m)
        np.testing.assert_array_equal(x.color, y.color)
    assert [g.image.box_xyxy for g in ta] == [g.image.box_xyxy for g in tb]
    c, _ = run_xz_scenario("fig19_linear_walk", frames=[3], seed=6)
    assert not np.array_equal(a[0].depth_m, c[0].depth_m)
    (f, tr), = list(iter_xz_scenario("fig19_linear_walk", frames=[4], seed=5))
    np.testing.assert_array_equal(f.depth_m, a[1].depth_m)
    assert tr[0].image.box_xyxy == ta[1].image.box_xyxy


def test_generate_dataset(tmp_path):
    out = generate_xz_dataset("fig21_short_full", tmp_path / "ds", frames=3, progress=False)
    ds = Dataset(out)
    assert ds.rgbd_sensors() == ["kinect"] and ds.rgbd_count() == 3
    frames = list(ds.rgbd_frames())
    assert [f.t for f in frames] == pytest.approx([0.0, 1 / 30, 2 / 30])
    assert frames[0].intrinsics.width == 512 and frames[0].extrinsics.position_m == pytest.approx((0.0, 0.0, 1.0))
    tt = target_truth(ds.ground_truth())
    assert len(tt) == 3 and tt[0].image.visible_fraction == pytest.approx(1.0)
    assert ds.manifest["scenario"]["scenario"]["name"] == "fig21_short_full"
    with pytest.raises(FileExistsError):
        generate_xz_dataset("fig21_short_full", out, frames=1, progress=False)


def test_generate_dataset_with_ir_sensors_on_the_rig(tmp_path, repo):
    """A rig with IR sensors *and* an RGB-D camera: the dataset holds both streams."""
    from sim.indoor.simulation import run_scenario
    from scenarios.datasets.rgbd import load_xz_scenario

    text = (repo / "scenarios/xz/fig21_short_full.toml").read_text()
    text = text.replace("[[rig.camera]]", '[[rig.ir_sensor]]\nname = "ir_c"\nposition_m = [0.0, 0.0, 0.7]\n'
                                          'yaw_deg = 0.0\n\n[[rig.camera]]', 1)
    scn = tmp_path / "both.toml"
    scn.write_text(text)
    out = generate_xz_dataset(scn, tmp_path / "ds", frames=4, progress=False)
    ds = Dataset(out)
    assert ds.rgbd_count() == 4
    ir = ds.ir_readings()
    assert ir and {r.sensor for r in ir} == {"ir_c"} and max(r.t for r in ir) <= 3 / 30 + 1e-9
    sc, rig, _, _ = load_xz_scenario(scn)
    assert ir == [r for r in run_scenario(sc, rig, sc.scenario.seed)[0] if r.t <= 3 / 30 + 1e-9]


def test_ptb_truth_boxes_mark_hidden_frames_like_the_benchmark():
    from scenarios.datasets.rgbd import ptb_truth_boxes
    from sensors.records import GroundTruth, ImageTruth

    box = (1.0, 2.0, 30.0, 60.0)

    def g(t, **image):
        return GroundTruth(t=t, object_id="target", cls="person", position_m=(0, 0, 0), heading_rad=0.0,
                           velocity_mps=(0, 0, 0), size_m=(0.5, 0.5, 1.7),
                           image=ImageTruth(camera="kinect", **image))

    truth = [g(0.0, visible_box_xyxy=box, occlusion="partial", visible_fraction=0.5),
             g(0.1, visible_box_xyxy=box, occlusion="full", visible_fraction=0.05),
             g(0.2, visible_box_xyxy=None, occlusion="none"),
             g(0.3, visible_box_xyxy=box, visible_fraction=0.0),     # no occlusion label: nothing visible
             g(0.4, visible_box_xyxy=box, visible_fraction=0.05)]
    assert ptb_truth_boxes(truth, [0.0, 0.1, 0.2, 0.3, 0.4], "target", "kinect", "ds") == [box, None, None, None, box]
    with pytest.raises(InputError):
        ptb_truth_boxes(truth, [0.5], "target", "kinect", "ds")          # no truth at that frame time
    with pytest.raises(InputError):
        ptb_truth_boxes(truth, [0.0], "target", "other_camera", "ds")


def test_chunk_sink_writes_in_chunk_order_and_lets_results_go(tmp_path):
    """Chunks finishing out of order still give index rows and truth in frame order; a chunk's rows are emptied
    once written (parallel_map keeps the result, so its records would otherwise live to the end)."""
    from scenarios.datasets.rgbd import ChunkSink
    from sensors.formats.groundtruth import format_groundtruth_csv
    from sensors.records import GroundTruth

    class Index:
        def __init__(self):
            self.rows = []

        def add(self, i, t, intr, extr):
            self.rows.append(i)

    def truth(i):
        return [GroundTruth(t=i / 30, object_id=o, cls="person", position_m=(i, 0.0, 0.0), heading_rad=0.0,
                            velocity_mps=(0.0, 0.0, 0.0), size_m=(0.3, 0.5, 1.7)) for o in ("b", "a")]

    results = [([(i, i / 30, truth(i)) for i in range(3 * k, 3 * k + 3)], None, None) for k in range(3)]
    index = Index()
    sink = ChunkSink(index, tmp_path)
    for k in (2, 0, 1):
        sink(k, results[k])
        if k == 2:
            assert index.rows == []  # chunk 2 waits for chunks 0 and 1
    sink.close()
    assert index.rows == list(range(9))
    assert all(r[0] == [] for r in results)
    expect = sorted((g for i in range(9) for g in truth(i)), key=lambda g: (g.t, g.object_id))
    assert (tmp_path / "groundtruth.csv").read_text(encoding="utf-8") == format_groundtruth_csv(expect)
    assert sink.truth.count == 18
