"""The secondary IR tracker: the omnidirectional model follows sudden turns; gating; invalid readings."""

import numpy as np
import pytest

from algorithms.filters.likelihoods import GaussianPositionLikelihood
from algorithms.filters.motion import ConstantVelocity
from algorithms.filters.particle_filter import ParticleFilter
from algorithms.tracking.ir_camera.inputs import IRSensors
from algorithms.tracking.ir_camera.ir_tracker import IRTracker
from algorithms.tracking.ir_camera.params import IRCameraParams
from sensors.errors import InputError
from sensors.records import IRReading
from tests.algorithms.tracking.ir_camera.scene import Walker, ir_readings, make_rig

# walks away at 0.4 m/s for 3 s, then turns on the spot and comes back
TURN = Walker("target", ((0.0, 0.0, 1.6), (3.0, 0.05, 2.8), (5.0, 0.0, 2.0)))


def _batches(readings):
    times = sorted({r.t for r in readings})
    return [(t, [r for r in readings if r.t == t]) for t in times]


def _cv_track(sensors, readings, start, velocity, params, accel_std=0.1):
    """The same gating and likelihood with a constant-velocity model instead (state [fwd, v_fwd, lat, v_lat]),
    ``accel_std`` (m/s^2) small: the smooth-motion assumption the text argues against."""
    pf = ParticleFilter(ConstantVelocity(accel_std), GaussianPositionLikelihood((0, 2), params.ir_sigma_m),
                        n_particles=params.ir_n_particles, resampler="residual", ess_threshold=1.0,
                        rng=np.random.default_rng(0))
    pf.initialize_gaussian([start[1], velocity[1], start[0], velocity[0]], [0.05, 0.05, 0.05, 0.05])
    est, prev, out = pf.estimate(), 0.0, []
    for t, batch in _batches(readings):
        pf.predict(t - prev)
        prev = t
        _, pts = sensors.points(batch)
        pts = pts[:, ::-1]
        near = pts[np.hypot(*(pts - est[[0, 2]]).T) <= params.ir_gate_m] if len(pts) else pts
        if len(near):
            pf.update(near.mean(axis=0))
            pf.resample()
        est = pf.estimate()
        out.append((t, est[2], est[0]))
    return np.array(out)


def test_ir_tracker_follows_a_sudden_turn_that_constant_velocity_overshoots():
    rig, params = make_rig(), IRCameraParams()
    sensors = IRSensors.of(rig)
    readings = ir_readings(rig, [TURN], 5.0, np.random.default_rng(0))
    tr = IRTracker(sensors, params, np.random.default_rng(1)).init(TURN.position(0), 0.0)
    omni = np.array([(t, *tr.update(batch)) for t, batch in _batches(readings)])
    cv = _cv_track(sensors, readings, TURN.position(0), (0.0, 0.4), params)
    truth_y = np.array([TURN.position(t)[1] - 0.19 for t in omni[:, 0]])   # the beams see the front, ~0.19 m
    after = (omni[:, 0] > 3.0) & (omni[:, 0] <= 4.5)
    err_omni = np.abs(omni[after, 2] - truth_y[after])
    err_cv = np.abs(cv[after, 2] - truth_y[after])
    assert cv[:, 2].max() > truth_y.max() + 0.15                  # constant velocity carries on away
    assert omni[:, 2].max() < truth_y.max() + 0.05                # the omnidirectional model does not
    assert err_omni.mean() < 0.15 and err_omni.max() < 0.25
    assert err_cv.mean() > 2 * err_omni.mean()
    assert np.abs(omni[:, 1]).max() < 0.2


def test_gating_keeps_the_estimate_when_a_nearer_person_passes():
    rig, params = make_rig(), IRCameraParams()
    target = Walker("target", ((0.0, 0.0, 3.0),))
    occluder = Walker("occluder", ((0.0, -1.5, 1.8), (3.0, 1.5, 1.8)))
    readings = ir_readings(rig, [target, occluder], 3.0, np.random.default_rng(2))
    tr = IRTracker(IRSensors.of(rig), params, np.random.default_rng(3)).init(target.position(0), 0.0)
    for _, batch in _batches(readings):
        x, y = tr.update(batch)
        assert abs(y - (3.0 - target.radius_m)) < 0.25 and abs(x) < 0.25


def test_readings_outside_the_valid_range_are_ignored():
    rig, params = make_rig(), IRCameraParams()
    tr = IRTracker(IRSensors.of(rig), params, np.random.default_rng(4)).init((0.0, 2.0), 0.0)
    for k in range(1, 20):
        t = 0.1 * k
        tr.update([IRReading(t, "ir_center", 0.4), IRReading(t, "ir_left", 6.2), IRReading(t, "ir_right", np.inf)])
    x, y = tr.estimate_rig_m
    assert abs(x) < 0.08 and abs(y - 2.0) < 0.08 and tr.gated_points == 0


def test_points_are_the_valid_readings_on_their_beams():
    sensors = IRSensors.of(make_rig())
    t, pts = sensors.points([IRReading(0.2, "ir_center", 2.0), IRReading(0.1, "ir_left70", 1.5),
                             IRReading(0.1, "ir_right", 0.9), IRReading(0.1, "ir_left", 5.6)])
    np.testing.assert_allclose(t, [0.1, 0.2])
    np.testing.assert_allclose(pts[1], [0.0, 2.0])
    assert pts[0][0] < -1.5                                  # +70 deg: far to the left
    assert sensors.plane_z_m == pytest.approx(0.7315)


def test_readings_of_sensors_not_in_the_rig_raise_one_line():
    sensors = IRSensors.of(make_rig())
    with pytest.raises(InputError, match="ir_back") as err:
        sensors.points([IRReading(0.1, "ir_back", 2.0)])
    assert "\n" not in str(err.value)


def test_multiplexed_readings_are_averaged_per_round_even_across_calls():
    rig, params = make_rig(), IRCameraParams()
    target = Walker("target", ((0.0, 0.0, 2.5),))
    sync = ir_readings(rig, [target], 0.1, np.random.default_rng(5), dropout=0.0)
    staggered = [IRReading(r.t + 0.001 * k, r.sensor, r.range_m) for k, r in enumerate(sync)]
    tr = IRTracker(IRSensors.of(rig), params, np.random.default_rng(6)).init(target.position(0), 0.0)
    tr.update(staggered[:2])                                     # the round is still open
    assert tr.gated_points == 0 and tr.pf.estimate()[0] == pytest.approx(2.5, abs=0.02)
    tr.update(staggered[2:])                                     # the fifth sensor closes it
    assert tr.gated_points == 3                                  # the three forward beams, averaged
    tr.update([IRReading(0.2, "ir_center", 2.3), IRReading(0.201, "ir_center", 2.3)])   # a repeat closes too
    assert tr.gated_points == 1


def test_an_estimate_without_gated_points_goes_stale():
    rig, params = make_rig(), IRCameraParams(ir_stale_s=1.0)
    tr = IRTracker(IRSensors.of(rig), params, np.random.default_rng(7)).init((0.0, 2.5), 0.0)
    for k in range(1, 16):
        tr.update([IRReading(0.1 * k, n, 6.5) for n in rig.ir_names])
    assert tr.fresh(1.0) and not tr.fresh(1.5)
    assert tr.gate_radius_m(1.5) == pytest.approx(0.5 + 0.45 * 1.5) and tr.gate_radius_m(9.0) == params.ir_gate_max_m
    tr.update([IRReading(1.6, n, 2.3 if n == "ir_center" else 6.5) for n in rig.ir_names])
    assert tr.fresh(1.6)
