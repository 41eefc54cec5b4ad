"""The section 2.4 walks: parameters, the walk set, bursts of wrong readings, beam events and peak labels."""

from types import SimpleNamespace

import numpy as np
import pytest

from sim.indoor import walks
from sim.indoor.walks import WalkParams, WalkRun


def _hand_run():
    tt = np.arange(0, 10, 0.1)
    cx = -1.0 + 0.2 * tt                         # centre crosses x = 0 at t = 5 s
    ext = np.column_stack([cx - 0.2, cx + 0.2])  # in the beam at x = 0 from t = 4 to 6 s
    n = len(tt)
    return WalkRun(np.repeat(tt, 2), np.tile([0, 1], n), np.full(2 * n, 9.0), tt,
                   np.column_stack([cx, np.full(n, 2.2)]), np.full(n, 2.0), ext, "hand")


class _Peaks(SimpleNamespace):
    """The two per-peak arrays :func:`label_peaks` reads."""

    def __len__(self):
        return len(self.t)


def test_beam_events_and_labels_on_a_hand_made_walk():
    run = _hand_run()
    ev = walks.beam_events(run, [0.0, 5.0])
    assert len(ev[1]) == 0                        # never reaches x = 5 m
    np.testing.assert_allclose(ev[0], [4.0, 6.0], atol=0.051)
    pk = _Peaks(t=np.array([4.2, 5.0, 6.3, 4.1]), sensor=np.array([0, 0, 0, 1]))
    assert walks.label_peaks(pk, run, [0.0, 5.0], tolerance_s=0.5).tolist() == [1, 0, 1, 0]
    assert walks.label_peaks(pk, run, [0.0, 5.0], tolerance_s=0.25).tolist() == [1, 0, 0, 0]
    assert walks.LABEL_TOLERANCE_S == 0.5


def test_inject_bursts_is_seeded_and_in_range():
    inject_bursts = walks.inject_bursts
    run = _hand_run()
    a = inject_bursts(run, np.random.default_rng(0), rate_hz=0.5)
    b = inject_bursts(run, np.random.default_rng(0), rate_hz=0.5)
    np.testing.assert_array_equal(a.range_m, b.range_m)
    changed = a.range_m != run.range_m
    assert changed.sum() >= 2
    assert np.all((a.range_m[changed] > 0.9) & (a.range_m[changed] < 5.6))
    np.testing.assert_array_equal(run.range_m, 9.0)  # the input run is untouched




def test_waypoints_and_durations():
    p = WalkParams(x_start_m=-2.0, x_end_m=2.0, y_start_m=2.0, y_end_m=2.4, speed_mps=0.5, wobble_m=0.05)
    pts = walks.waypoints(p)
    assert pts.shape == (5, 2)
    np.testing.assert_allclose(pts[[0, -1]], [[-2.0, 2.0], [2.0, 2.4]])
    np.testing.assert_allclose(pts[1:-1, 1] - np.linspace(2.0, 2.4, 5)[1:-1], [0.05, -0.05, 0.05])
    length = np.sum(np.hypot(*np.diff(pts, axis=0).T))
    assert walks.walk_duration_s(p) == pytest.approx(length / 0.5 + 1.0)
    assert walks.scenario_duration_s(p) == pytest.approx(walks.walk_duration_s(p) + walks.START_DELAY_S)
    back = walks.waypoints(WalkParams(**{**p.__dict__, "to_and_fro": True}))
    assert back.shape == (9, 2) and back[-1, 0] == pytest.approx(-2.0) and back[-1, 1] == pytest.approx(2.3)


def test_walk_set_alternates_walls_and_is_seeded():
    from scenarios import load_rig

    rig = load_rig("sec2_4")
    a = walks.simulate_walk_set(4, rig, seed=3, source="geometric")
    b = walks.simulate_walk_set(2, rig, seed=3, source="geometric")
    assert [r.params.wall_m is not None for r in a] == [False, True, False, True]
    assert all(walks.WALL_RANGE_M[0] <= r.params.wall_m <= walks.WALL_RANGE_M[1] for r in a[1::2])
    assert all(r.extra["bursts"] and r.source == "geometric" for r in a)
    for x, y in zip(a, b):                          # walk k does not depend on how many follow it
        np.testing.assert_array_equal(x.range_m, y.range_m)
    np.testing.assert_allclose(walks.lateral_positions(rig), np.linspace(-0.9, 0.9, 10))
    with pytest.raises(ValueError, match="source"):
        walks.simulate_walk(a[0].params, rig, seed=0, source="nope")
