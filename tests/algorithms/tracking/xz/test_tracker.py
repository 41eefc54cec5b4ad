import dataclasses

import numpy as np
import pytest

from algorithms.filters.particle_filter import ParticleFilter
from algorithms.metrics import tracking as tm
from algorithms.tracking.base import Tracker, TrackState
from algorithms.tracking.xz import XZTracker, XZTrackerParams
from sensors.errors import InputError
from sim.synthetic.xz_scene import SynthPerson, occlusion_sequence, render_scene


def _run(frames, truth, params=None):
    tr = XZTracker(params, seed=0).init(frames[0], truth[0][0].image.box_xyxy)
    return [tr.update(f) for f in frames[1:]]


def test_tracker_keeps_target_through_full_occlusion(sequence):
    frames, truth = sequence
    out = _run(frames, truth)
    assert all(isinstance(o, TrackState) for o in out)
    vis = np.array([t[0].image.visible_fraction for t in truth[1:]])
    assert (vis == 0).any() and (vis[-10:] > 0.99).all()         # the sequence has a full occlusion
    boxes = [o.box_xyxy for o in out]
    gt = [t[0].image.box_xyxy for t in truth[1:]]
    for i in np.nonzero(vis >= 0.3)[0]:                        # visible frames: on the target
        best = max(tm.iou(np.array([boxes[i]]), np.array([gt[i]]))[0],
                   tm.iou(np.array([boxes[i]]), np.array([truth[i + 1][0].image.visible_box_xyxy]))[0])
        assert best > 0.5, (i, boxes[i], gt[i])
    for i in np.nonzero(vis == 0)[0]:                          # fully hidden: says so, no box
        assert boxes[i] is None and out[i].status in ("occluded", "lost")
    assert any(o.occluder_boxes for o in out)                  # an occluder track was started
    occ = [[t[1].image.box_xyxy] for t in truth[1:]]
    tboxes = [None if v == 0 else g for v, g in zip(vis, gt)]
    assert tm.occluder_switches(boxes, tboxes, occ)[0] == 0
    assert out[-1].status == "tracking"
    xz = np.array(out[-1].xz_m)
    assert np.hypot(*(xz - np.array(truth[-1][0].image.xz_m) - [0, 0.1])) < 0.15


def test_tracker_no_switch_to_occluder_dressed_alike():
    frames, truth = occlusion_sequence(60, rng=np.random.default_rng(2), same_colour=True)
    out = _run(frames, truth)
    vis = [t[0].image.visible_fraction for t in truth[1:]]
    tboxes = [None if v < 0.1 else t[0].image.box_xyxy for v, t in zip(vis, truth[1:])]
    occ = [[t[1].image.box_xyxy] for t in truth[1:]]
    ev = tm.evaluate([o.box_xyxy for o in out], [o.xz_m for o in out], [t[0].image for t in truth[1:]], occ)
    assert ev["switches"] == 0 and ev["success"] >= 0.9
    assert tm.occluder_switches([o.box_xyxy for o in out], tboxes, occ)[0] == 0


def test_tracker_reports_lost_when_target_leaves():
    # the target stops being rendered after frame 10 (it "vanishes"); nothing occludes it
    p = SynthPerson("target", x0=0.0, z0=2.5, vx=0.3, t_stop=1e9)
    frames, truth = render_scene([p], 20, rng=np.random.default_rng(0))
    empty, _ = render_scene([], 20, rng=np.random.default_rng(0))
    seq = frames[:10] + empty[10:]
    out = _run(seq, truth, XZTrackerParams(max_missed=3))
    assert all(o.status == "tracking" and o.box_xyxy is not None for o in out[:8])
    assert out[-1].status == "lost" and out[-1].box_xyxy is None and out[-1].xz_m is None


def test_a_lost_target_is_searched_for_everywhere_and_found_again(sequence):
    frames, truth = sequence
    out = _run(frames, truth, XZTrackerParams(frame_thresh=2))
    status = [o.status for o in out]
    assert "lost" in status and status[-1] == "tracking"       # lost behind the occluder, re-found after it
    assert tm.iou(np.array([out[-1].box_xyxy]), np.array([truth[-1][0].image.box_xyxy]))[0] > 0.5


def test_same_seed_same_track_and_the_rng_is_the_runs(sequence):
    frames, truth = sequence
    a = _run(frames[:20], truth)
    b = _run(frames[:20], truth)
    assert a == b
    rng = np.random.default_rng(3)
    tr = XZTracker(rng=rng).init(frames[0], truth[0][0].image.box_xyxy)
    assert tr.rng is rng


def test_it_is_a_tracker_driving_the_filter_through_its_public_api(sequence, monkeypatch):
    """The tracker never writes the filter's state: the particles and weights it can see are read-only
    views, and a full occlusion exercises the prior, the velocity reset and sensor resetting."""
    frames, truth = sequence
    calls = []
    for name in ("add_log_prior", "set_column"):
        orig = getattr(ParticleFilter, name)

        def spy(self, *a, _orig=orig, _name=name, **kw):
            calls.append(_name)
            return _orig(self, *a, **kw)

        monkeypatch.setattr(ParticleFilter, name, spy)
    tr = XZTracker(seed=0)
    assert isinstance(tr, Tracker)
    tr.init(frames[0], truth[0][0].image.box_xyxy)
    seen = []
    orig_particles = ParticleFilter.particles
    monkeypatch.setattr(ParticleFilter, "particles",
                        property(lambda self: seen.append(orig_particles.fget(self)) or seen[-1]))
    for f in frames[1:]:
        tr.update(f)
    assert seen and not any(v.flags.writeable for v in seen)
    assert {"add_log_prior", "set_column"} <= set(calls)
    with pytest.raises(AttributeError):
        tr.pf.particles = np.zeros((tr.params.n_particles, 4))
    with pytest.raises(AttributeError):
        tr.pf.log_weights = np.zeros(tr.params.n_particles)


def test_params_reach_the_tracker_and_bad_input_is_reported(sequence):
    frames, truth = sequence
    p = XZTrackerParams(thresh_occ=0.2, frame_thresh=7)
    tr = XZTracker(p)
    assert tr.params.thresh_occ == 0.2 and tr.params.frame_thresh == 7
    with pytest.raises(RuntimeError):
        XZTracker().update(frames[0])
    with pytest.raises(InputError):
        XZTracker().init(frames[0], (2000.0, 2000.0, 2100.0, 2100.0))    # outside the image
    blank = dataclasses.replace(frames[0], depth_m=np.zeros_like(frames[0].depth_m))
    with pytest.raises(InputError):
        XZTracker().init(blank, truth[0][0].image.box_xyxy)              # no depth in the box
