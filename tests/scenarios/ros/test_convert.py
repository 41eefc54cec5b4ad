"""Message <-> array conversions: times, image rows and byte order, camera info."""

from __future__ import annotations

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from scenarios.ros import convert as cv
from sensors.errors import InputError
from sensors.records import CameraIntrinsics

T = get_typestore(Stores.ROS2_HUMBLE).types


@pytest.mark.parametrize("t", [0.0, 1 / 30, 0.1, 123.456789, 1_700_000_000.123456789, 1_700_000_000 + 1 / 3])
def test_times_survive_nanoseconds(t):
    ns = cv.t_to_ns(t)
    assert cv.ns_to_t(ns) == t or abs(cv.ns_to_t(ns) - t) <= 1e-9
    assert abs(ns - t * 1e9) <= max(1.0, t * 1e9 * 2**-52)


def test_negative_time_is_an_input_error():
    with pytest.raises(InputError, match="times >= 0"):
        cv.t_to_ns(-0.5, "ds")


def test_big_endian_depth_and_padded_mono():
    mm = np.array([[0, 1000, 65535], [1, 2, 3]], dtype=">u2")
    msg = T["sensor_msgs/msg/Image"](header=cv.header(T, 0, "d"), height=2, width=3, encoding="16UC1", is_bigendian=1,
                                     step=8, data=np.concatenate([mm.view(np.uint8), np.zeros((2, 2), np.uint8)], 1).ravel())
    assert np.array_equal(cv.image_to_depth_mm(msg, "x"), mm.astype(np.uint16))
    mono = np.arange(6, dtype=np.uint8).reshape(2, 3)
    msg = T["sensor_msgs/msg/Image"](header=cv.header(T, 0, "c"), height=2, width=3, encoding="mono8", is_bigendian=0,
                                     step=3, data=mono.ravel())
    assert np.array_equal(cv.image_to_rgb(msg, "x"), np.repeat(mono[:, :, None], 3, axis=2))
    short = T["sensor_msgs/msg/Image"](header=cv.header(T, 0, "c"), height=2, width=3, encoding="rgb8", is_bigendian=0,
                                       step=9, data=np.zeros(10, np.uint8))
    with pytest.raises(InputError, match="expected step >= 9 and 18 bytes"):
        cv.image_to_rgb(short, "bag: topic /c")


def test_camera_info_round_trip():
    k = CameraIntrinsics(640, 480, 603.1, 604.6, 319.5, 239.5)
    assert cv.camera_info_to_intrinsics(cv.camera_info_msg(T, k, 5, "c"), "x") == k
