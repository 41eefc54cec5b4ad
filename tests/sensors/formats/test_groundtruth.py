"""groundtruth.csv: the typed truth (image, radar, scene facts) round-trips through the flat ``extra`` JSON."""

from __future__ import annotations

import json
import math

import pytest

from sensors.errors import InputError
from sensors.formats.groundtruth import extra_dict, format_groundtruth_csv, read_groundtruth_csv, typed_fields
from sensors.records import GroundTruth, ImageTruth, RadarTruth


def _truth(**kw):
    kw = {"t": 0.5, "object_id": "v1", **kw}
    return GroundTruth(cls="car", position_m=(1.0, 20.0, 0.0), heading_rad=0.0,
                       velocity_mps=(0.0, 25.0, 0.0), size_m=(4.5, 1.8, 1.5), **kw)


def test_every_typed_field_round_trips(tmp_path):
    g = _truth(image=ImageTruth(camera="front", box_xyxy=(1.0, 2.0, 30.5, 40.0), visible_box_xyxy=(1.0, 2.0, 20.0, 40.0),
                                visible_fraction=0.6, in_image_fraction=1.0, occlusion="partial", in_view=True,
                                visible_pixels=120, full_pixels=200, depth_m=19.5, xz_m=(1.0, 19.5),
                                camera_xyz_m=(1.0, 0.2, 19.5)),
               radar=RadarTruth(range_m=18.25, azimuth_rad=0.05, returns=False),
               ir_share={"ir0": 0.25}, lane=2, staged="hidden", distance_walked_m=3.5, target=True, frame=7,
               extra={"note": "a user's own key"})
    path = tmp_path / "groundtruth.csv"
    path.write_text(format_groundtruth_csv([g]))
    (back,) = read_groundtruth_csv(path)
    assert back == g and back.extra == {"note": "a user's own key"}
    flat = extra_dict(g)
    assert flat["radar_return"] is False and flat["box_xyxy"] == (1.0, 2.0, 30.5, 40.0) and flat["note"]


def test_absent_truth_stays_absent(tmp_path):
    path = tmp_path / "groundtruth.csv"
    path.write_text(format_groundtruth_csv([_truth()]))
    (back,) = read_groundtruth_csv(path)
    assert back.image is None and back.radar is None and back.lane is None and back.extra == {}
    assert path.read_text().splitlines()[1].endswith(",")  # an empty extra column


def test_nan_depth_survives(tmp_path):
    path = tmp_path / "groundtruth.csv"
    path.write_text(format_groundtruth_csv([_truth(image=ImageTruth(depth_m=math.nan, visible_fraction=0.0))]))
    (back,) = read_groundtruth_csv(path)
    assert math.isnan(back.image.depth_m) and back.image.visible() == 0.0


@pytest.mark.parametrize("extra, field", [
    ({"box_xyxy": [1, 2, 3]}, "extra.box_xyxy"),
    ({"visible_fraction": "high"}, "extra.visible_fraction"),
    ({"lane": 1.5}, "extra.lane"),
    ({"radar_return": 1}, "extra.radar_return"),
    ({"ir_share": [0.1]}, "extra.ir_share"),
])
def test_wrong_types_are_one_line_errors(extra, field):
    with pytest.raises(InputError, match=field):
        typed_fields(extra, "gt.csv: line 2")


def test_malformed_json_names_file_and_line(tmp_path):
    path = tmp_path / "groundtruth.csv"
    good = format_groundtruth_csv([_truth(lane=1)])
    header, row = good.splitlines()
    path.write_text(header + "\n" + row.replace('{""lane"":1}', '{lane: 1') + "\n")
    with pytest.raises(InputError) as exc:
        read_groundtruth_csv(path)
    assert str(path) in str(exc.value) and "line 2: extra" in str(exc.value) and "\n" not in str(exc.value)
    assert json.loads('{"lane":1}') == {"lane": 1}


def test_streamed_writer_writes_what_format_writes(tmp_path):
    from sensors.formats.groundtruth import GroundTruthCSVWriter

    recs = [_truth(t=0.1 * i, object_id=f"p{i % 3}",
                   image=ImageTruth(camera="cam", box_xyxy=(1.0, 2.0, 3.0, 4.0), visible_fraction=0.5))
            for i in range(7)]
    with GroundTruthCSVWriter(tmp_path / "g.csv") as w:
        w.write(recs[:3])
        w.write(recs[3:])
    assert w.count == 7
    assert (tmp_path / "g.csv").read_text(encoding="utf-8") == format_groundtruth_csv(recs)
