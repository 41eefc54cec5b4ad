"""Conversions between ROS messages (as ``rosbags`` builds them) and depthfusion's records and arrays.

Times: a ROS stamp is integer nanoseconds; a record's ``t`` is seconds on the dataset clock,
``t = (stamp_ns - origin_ns) / 1e9`` (:func:`ns_to_t`), so a time survives a round trip within 1 ns.

Images: colour arrays are (H, W, 3) uint8 RGB; depth is kept as the dataset stores it, (H, W) uint16
millimetres with 0 = invalid (``16UC1``/``mono16`` are millimetres already, ``32FC1`` metres are rounded to
the nearest mm, NaN/inf/<= 0 become 0).

Frames: a ROS range sensor (``sensor_msgs/msg/Range``) and a radar look along +x of their frame
(REP 103); depthfusion's IR sensors and radars look along +y of theirs (:mod:`sensors`), so
:data:`BEAM_X_TO_Y` turns one into the other. Camera optical frames are the same in both (x right, y down,
z forward).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from sensors.errors import InputError
from sensors.records import CameraIntrinsics, Pose

COLOR_ENCODINGS = ("rgb8", "bgr8", "mono8", "rgba8", "bgra8")
DEPTH_ENCODINGS = ("16UC1", "mono16", "32FC1")
NS_PER_S = 1_000_000_000

REP103_TO_RIG = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
"""Rotation taking REP 103 body axes (x forward, y left, z up) to depthfusion's rig axes (x right, y forward,
z up): ``p_rig = REP103_TO_RIG @ p_body``."""

BEAM_X_TO_Y = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
"""Rotation from a ROS beam frame (beam along +x) to a depthfusion sensor frame (beam along +y):
columns are the ROS frame's axes in the depthfusion sensor frame (a 90 deg turn about +z)."""


# --- time --------------------------------------------------------------------------------------------
def t_to_ns(t: float, where: str = "dataset") -> int:
    """Seconds (dataset clock, >= 0) -> the nearest integer nanosecond.

    Exact arithmetic: ``t * 1e9`` in floating point is off by up to 128 ns for Unix-epoch times.
    """
    if not math.isfinite(t) or t < 0:
        raise InputError(where, "t", f"a ROS bag needs times >= 0 s, got {t!r}")
    return round(Fraction(float(t)) * NS_PER_S)


def ns_to_t(ns: int, origin_ns: int = 0) -> float:
    """Integer nanoseconds -> seconds after ``origin_ns`` (Python's int division rounds correctly, so
    ``ns_to_t(t_to_ns(t)) == t`` for every float ``t`` whose spacing exceeds 1 ns)."""
    return (int(ns) - int(origin_ns)) / NS_PER_S


def stamp_ns(header) -> int:
    """A ``std_msgs/Header``'s stamp as integer nanoseconds."""
    return int(header.stamp.sec) * NS_PER_S + int(header.stamp.nanosec)


def time_msg(types, ns: int):
    """A ``builtin_interfaces/msg/Time`` of ``ns`` nanoseconds."""
    return types["builtin_interfaces/msg/Time"](sec=int(ns // NS_PER_S), nanosec=int(ns % NS_PER_S))


def header(types, ns: int, frame_id: str):
    return types["std_msgs/msg/Header"](stamp=time_msg(types, ns), frame_id=frame_id)


# --- images -------------------------------------------------------------------------------------------
def _rows(msg, channels: int, itemsize: int, where: str) -> np.ndarray:
    """The (H, W * channels * itemsize) bytes of a ``sensor_msgs/Image``, honouring ``step``."""
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    row = w * channels * itemsize
    data = np.asarray(msg.data, dtype=np.uint8)
    if h == 0 or w == 0 or step < row or data.size < h * step:
        raise InputError(where, None, f"image of {w}x{h} ({msg.encoding}) has step {step} and {data.size} bytes; "
                                      f"expected step >= {row} and {h * row} bytes or more")
    return data[: h * step].reshape(h, step)[:, :row]


def image_to_rgb(msg, where: str) -> np.ndarray:
    """A colour ``sensor_msgs/Image`` (rgb8, bgr8, mono8, rgba8, bgra8) as (H, W, 3) uint8 RGB."""
    enc = str(msg.encoding)
    if enc not in COLOR_ENCODINGS:
        raise InputError(where, None, f"colour image encoding {enc!r} is not supported "
                                      f"(supported: {', '.join(COLOR_ENCODINGS)})")
    ch = {"mono8": 1, "rgb8": 3, "bgr8": 3}.get(enc, 4)
    px = _rows(msg, ch, 1, where).reshape(int(msg.height), int(msg.width), ch)
    if ch == 1:
        return np.repeat(px, 3, axis=2)
    px = px[:, :, :3]
    return np.ascontiguousarray(px[:, :, ::-1] if enc.startswith("bgr") else px)


def image_to_depth_mm(msg, where: str) -> np.ndarray:
    """A depth ``sensor_msgs/Image`` (16UC1/mono16 in mm, 32FC1 in m) as (H, W) uint16 mm, 0 = invalid."""
    from sensors.formats.rgbd import depth_to_mm

    enc = str(msg.encoding)
    if enc not in DEPTH_ENCODINGS:
        raise InputError(where, None, f"depth image encoding {enc!r} is not supported "
                                      f"(supported: {', '.join(DEPTH_ENCODINGS)})")
    size = 4 if enc == "32FC1" else 2
    order = ">" if int(msg.is_bigendian) else "<"
    raw = np.ascontiguousarray(_rows(msg, 1, size, where))
    px = raw.view(f"{order}{'f4' if size == 4 else 'u2'}").reshape(int(msg.height), int(msg.width))
    if size == 2:
        return px.astype(np.uint16)
    d = px.astype(np.float64)
    d[~(d > 0)] = 0.0
    return depth_to_mm(d)


def compressed_to_rgb(msg, where: str) -> np.ndarray:
    """A colour ``sensor_msgs/CompressedImage`` (JPEG or PNG) as (H, W, 3) uint8 RGB."""
    img = _decode(msg, where)
    if img.dtype != np.uint8:
        raise InputError(where, None, f"compressed colour image is {img.dtype}, expected 8-bit (format {msg.format!r})")
    if img.ndim == 2:
        return np.repeat(img[:, :, None], 3, axis=2)
    return np.ascontiguousarray(img[:, :, 2::-1])


def compressed_to_depth_mm(msg, where: str) -> np.ndarray:
    """A depth ``sensor_msgs/CompressedImage``: a 16-bit PNG of mm, or ``compressedDepth`` (16UC1, PNG)."""
    fmt = str(msg.format)
    data = np.asarray(msg.data, dtype=np.uint8)
    if "compresseddepth" in fmt.lower():
        if "16UC1" not in fmt and "mono16" not in fmt:
            raise InputError(where, None, f"compressed depth format {fmt!r} is not supported (16UC1 compressedDepth only)")
        data = data[12:]  # compressed_depth_image_transport's ConfigHeader: format + 2 float32 quantisation terms
    img = _decode(msg, where, data)
    if img.dtype != np.uint16 or img.ndim != 2:
        raise InputError(where, None, f"compressed depth image must decode to 16-bit single-channel mm, got "
                                      f"{img.dtype} with shape {img.shape} (format {fmt!r})")
    return img


def _decode(msg, where: str, data=None) -> np.ndarray:
    import cv2

    buf = np.asarray(msg.data if data is None else data, dtype=np.uint8)
    img = cv2.imdecode(buf, cv2.IMREAD_UNCHANGED) if buf.size else None
    if img is None:
        raise InputError(where, None, f"cannot decode the compressed image (format {msg.format!r}, {buf.size} bytes)")
    return img


def rgb_image_msg(types, rgb: np.ndarray, ns: int, frame_id: str):
    """(H, W, 3) uint8 RGB -> ``sensor_msgs/msg/Image`` rgb8."""
    h, w = rgb.shape[:2]
    return types["sensor_msgs/msg/Image"](header=header(types, ns, frame_id), height=h, width=w, encoding="rgb8",
                                          is_bigendian=0, step=3 * w,
                                          data=np.ascontiguousarray(rgb, dtype=np.uint8).reshape(-1))


def depth_image_msg(types, mm: np.ndarray, ns: int, frame_id: str):
    """(H, W) uint16 mm -> ``sensor_msgs/msg/Image`` 16UC1 (little-endian)."""
    h, w = mm.shape
    data = np.ascontiguousarray(mm, dtype="<u2").view(np.uint8).reshape(-1)
    return types["sensor_msgs/msg/Image"](header=header(types, ns, frame_id), height=h, width=w, encoding="16UC1",
                                          is_bigendian=0, step=2 * w, data=data)


# --- camera info ------------------------------------------------------------------------------------
def _field(msg, name: str):
    """A field of a ROS 2 (lower case) or ROS 1 (upper case: ``K``, ``D``, ``P``) CameraInfo."""
    return getattr(msg, name) if hasattr(msg, name) else getattr(msg, name.upper())


def camera_info_to_intrinsics(msg, where: str) -> CameraIntrinsics:
    """``sensor_msgs/CameraInfo`` -> pinhole intrinsics (px) from ``K`` (distortion is not applied)."""
    k = np.asarray(_field(msg, "k"), dtype=float)
    w, h = int(msg.width), int(msg.height)
    if k.size != 9 or not (k[0] > 0 and k[4] > 0) or w <= 0 or h <= 0:
        raise InputError(where, None, f"camera info needs width, height > 0 and K with fx, fy > 0, got "
                                      f"{w}x{h}, K = {k.tolist()}")
    return CameraIntrinsics(w, h, float(k[0]), float(k[4]), float(k[2]), float(k[5]))


def camera_info_msg(types, k: CameraIntrinsics, ns: int, frame_id: str):
    """Pinhole intrinsics -> ``sensor_msgs/msg/CameraInfo`` (plumb_bob, zero distortion)."""
    kmat = np.array([k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0])
    p = np.array([k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0])
    roi = types["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
    return types["sensor_msgs/msg/CameraInfo"](header=header(types, ns, frame_id), height=k.height, width=k.width,
                                               distortion_model="plumb_bob", d=np.zeros(5), k=kmat, r=np.eye(3).ravel(),
                                               p=p, binning_x=0, binning_y=0, roi=roi)


# --- transforms ---------------------------------------------------------------------------------------
def transform_to_pose(tf) -> Pose:
    """``geometry_msgs/Transform`` (child -> parent) -> :class:`Pose`."""
    from scipy.spatial.transform import Rotation

    q = tf.rotation
    quat = np.array([q.x, q.y, q.z, q.w], dtype=float)
    if not np.all(np.isfinite(quat)) or np.linalg.norm(quat) < 1e-9:
        raise ValueError(f"not a rotation quaternion: {quat.tolist()}")
    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat(quat / np.linalg.norm(quat)).as_matrix()
    m[:3, 3] = (tf.translation.x, tf.translation.y, tf.translation.z)
    return Pose.from_matrix(m)


def pose_msg_parts(types, pose: Pose):
    """A :class:`Pose` as (``geometry_msgs/Vector3`` translation, ``geometry_msgs/Quaternion``)."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(np.asarray(pose.rotation)).as_quat()
    v = types["geometry_msgs/msg/Vector3"](x=float(pose.position_m[0]), y=float(pose.position_m[1]),
                                           z=float(pose.position_m[2]))
    return v, types["geometry_msgs/msg/Quaternion"](x=float(x), y=float(y), z=float(z), w=float(w))


def transform_stamped(types, pose: Pose, ns: int, parent: str, child: str):
    """``geometry_msgs/msg/TransformStamped`` of ``child -> parent``."""
    v, q = pose_msg_parts(types, pose)
    return types["geometry_msgs/msg/TransformStamped"](
        header=header(types, ns, parent), child_frame_id=child,
        transform=types["geometry_msgs/msg/Transform"](translation=v, rotation=q))


def rotate(rotation: np.ndarray, pose: Pose, right: np.ndarray | None = None) -> Pose:
    """``rotation @ pose @ right``: re-express a pose in other parent (and child) axes."""
    m = np.eye(4)
    m[:3, :3] = rotation
    out = m @ pose.matrix
    if right is not None:
        r = np.eye(4)
        r[:3, :3] = right
        out = out @ r
    return Pose.from_matrix(out)


# --- std_msgs layouts (depthfusion's; documented in scenarios.ros) ---------------------------------------
def multiarray(types, data: np.ndarray, dims: list[tuple[str, int]]):
    """``std_msgs/msg/Float64MultiArray`` of row-major ``data`` with labelled dimensions."""
    strides = np.cumprod([d[1] for d in dims][::-1])[::-1].tolist() if dims else []
    dim = [types["std_msgs/msg/MultiArrayDimension"](label=label, size=int(size), stride=int(stride))
           for (label, size), stride in zip(dims, strides)]
    return types["std_msgs/msg/Float64MultiArray"](
        layout=types["std_msgs/msg/MultiArrayLayout"](dim=dim, data_offset=0),
        data=np.ascontiguousarray(data, dtype=np.float64).reshape(-1))


def multiarray_rows(msg, labels: tuple[str, ...], where: str) -> np.ndarray:
    """The data of a Float64MultiArray laid out as ``labels`` (2-D: (size0, size1); 1-D: (size0,))."""
    dims = list(msg.layout.dim)
    got = tuple(str(d.label) for d in dims)
    data = np.asarray(msg.data, dtype=np.float64)[int(msg.layout.data_offset):]
    shape = tuple(int(d.size) for d in dims)
    if got != labels or data.size < int(np.prod(shape)):
        raise InputError(where, None, f"expected a Float64MultiArray with dimensions {list(labels)}, got "
                                      f"{list(got)} of sizes {list(shape)} with {data.size} values")
    return data[: int(np.prod(shape))].reshape(shape)
