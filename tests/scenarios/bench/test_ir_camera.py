"""The section 2.5 tracker benchmark reports its fields on its synthetic 640x480 inputs."""

import pytest


def test_ir_camera_tracker_frame_reports_its_fields():
    from scenarios.bench.ir_camera import BENCHMARKS

    out = BENCHMARKS["ir_camera_tracker_frame"](n_frames=12, repeats=1)
    assert {"value", "unit", "target", "meets_target", "ratio"} <= set(out)
    assert out["value"] > 0 and out["ratio"] == pytest.approx(out["value"] / 30.0)


def test_synthetic_inputs_are_640x480_with_five_ir_sensors():
    from scenarios.bench.ir_camera import synthetic_inputs

    rig, frames, readings, box, point = synthetic_inputs(n_frames=9)
    assert frames[0].image.shape == (480, 640, 3) and len(rig.ir_sensor) == 5
    assert len(readings) == 8 and sum(len(r) for r in readings) == 10          # 10 Hz: frames 3 and 6
    assert 0 <= box[0] < box[2] <= 640 and point[1] > 2.0
