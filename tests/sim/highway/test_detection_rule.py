"""The highway camera's detection rule: slivers, hidden and tiny vehicles are not detections."""

from __future__ import annotations

from sensors.records import GroundTruth, ImageTruth
from sim.highway import detection_rule as rule
from sim.highway.camera import detections_from_truth
from sim.highway.truth_detector import TruthBoxDetector


def _truth(oid, box, visible=1.0, in_image=1.0):
    return GroundTruth(t=0.0, object_id=oid, cls="car", position_m=(0.0, 0.0, 0.0), heading_rad=0.0,
                       velocity_mps=(0.0, 0.0, 0.0), size_m=(4.5, 1.8, 1.5),
                       image=ImageTruth(box_xyxy=box, visible_fraction=visible, in_image_fraction=in_image))


def test_rule_names_why_a_vehicle_is_not_a_detection():
    assert rule.rejection(None) == "out_of_view"
    assert rule.rejection(ImageTruth(box_xyxy=(0, 100, 40, 140), visible_fraction=0.3, in_image_fraction=1)) == "hidden"
    assert rule.rejection(ImageTruth(box_xyxy=(0, 100, 9, 180), visible_fraction=1, in_image_fraction=0.03)) == "cut_by_border"
    assert rule.rejection(ImageTruth(box_xyxy=(300, 200, 310, 210), visible_fraction=1, in_image_fraction=1)) == "too_small"
    assert rule.rejection(ImageTruth(box_xyxy=(300, 200, 340, 230), visible_fraction=1, in_image_fraction=1)) is None


def test_dataset_detections_drop_the_slivers_alongside_the_ego():
    truths = [_truth("whole", (300, 200, 360, 250)), _truth("sliver", (0, 150, 12, 300), in_image=0.02),
              _truth("hidden", (320, 210, 350, 240), visible=0.2), _truth("far", (400, 230, 408, 236))]
    dets = detections_from_truth(truths)
    assert [d.box_xyxy for d in dets] == [(300, 200, 360, 250)]


def test_simulated_detector_applies_the_same_rule_by_default():
    truths = [_truth("whole", (300, 200, 360, 250)), _truth("sliver", (0, 150, 12, 300), in_image=0.02)]
    det = TruthBoxDetector(box_noise_px=0.0)
    _, srcs = det.detect_with_sources(truths, (640, 480))
    assert srcs == ["whole"]
    assert (det.min_visible_fraction, det.min_in_image_fraction, det.min_box_px) == (
        rule.MIN_VISIBLE_FRACTION, rule.MIN_IN_IMAGE_FRACTION, rule.MIN_BOX_PX)
