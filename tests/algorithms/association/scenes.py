"""Hand-made highway geometry for the association tests: a camera, vehicle sizes, projected boxes."""

from sensors import CameraIntrinsics, Pose

K = CameraIntrinsics(width=1280, height=720, fx=900.0, fy=900.0, cx=640.0, cy=360.0)
CAM_HEIGHT_M = 1.3
CAR = (1.8, 1.5)  # width, height (m) of the average car the size constant is calibrated on
TRUCK = (2.5, 3.8)


def project_vehicle(z, x=0.0, size=CAR):
    """Box (px) of a vehicle's rear face (width, height) at depth z (m), lateral x (m), on a flat road."""
    w, h = size
    x0 = K.cx + K.fx * (x - w / 2) / z
    x1 = K.cx + K.fx * (x + w / 2) / z
    y1 = K.cy + K.fy * CAM_HEIGHT_M / z  # road contact (below the camera)
    y0 = K.cy + K.fy * (CAM_HEIGHT_M - h) / z
    return [x0, y0, x1, y1]


CAR_CONST = K.fx * K.fy * CAR[0] * CAR[1]  # Eq. 28 with no skew: alpha beta l h (px^2 m^2)
RIG_CAM = Pose((0.0, 1.5, CAM_HEIGHT_M), ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0)))
"""Camera optical -> rig (rig x right, y forward, z up): CAM_HEIGHT_M above the road, looking along rig y."""

