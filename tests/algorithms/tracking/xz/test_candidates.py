import numpy as np
import pytest

from sim.synthetic.xz_scene import SynthPerson, render_scene


def test_slices_find_the_target_and_the_occluder_at_their_depths(started):
    tr, D, _ = started
    cands = tr.extractor.extract(D, tr.params.min_depth_m, tr.params.max_depth_m, tr.params.slice_step_m)
    target = [c for c in cands if abs(c.z - 2.5) < 0.1]
    occluder = [c for c in cands if abs(c.z - 1.6) < 0.1]
    assert len(target) == 1 and len(occluder) == 1             # one candidate each, however many slices saw it
    assert target[0].x == pytest.approx(-0.9, abs=0.05) and occluder[0].x == pytest.approx(0.7, abs=0.05)
    assert all(c.box.dtype.kind == "i" and c.box[2] > c.box[0] and c.box[3] > c.box[1] for c in cands)


def test_a_column_range_limits_the_search(started):
    tr, D, _ = started
    roi = tr.grid.roi(-0.9, 2.0, 3.0, 0.4)
    cands = tr.extractor.extract(D, 2.5, 2.5, 0.25, roi)
    assert [round(c.z, 1) for c in cands] == [2.5]
    assert roi[0] <= cands[0].box[0] and cands[0].box[2] <= roi[1]


def test_a_blob_of_two_people_side_by_side_is_split(started):
    tr, _, _ = started
    people = [SynthPerson("a", x0=-0.25, z0=2.5), SynthPerson("b", x0=0.2, z0=2.5, shirt=(40, 160, 60))]
    frames, _ = render_scene(people, 1, rng=np.random.default_rng(0))
    D, _ = tr.prepare(frames[0])
    (blob,) = tr.extractor.extract(D, 2.5, 2.5, 0.25)
    parts = tr.extractor.split(D, blob)
    assert len(parts) >= 2
    xs = [h.x for h in parts]
    assert min(abs(x + 0.25) for x in xs) < 0.05 and min(abs(x - 0.2) for x in xs) < 0.05


def test_plausible_rejects_far_blobs(started):
    tr, D, _ = started
    cands = tr.extractor.extract(D, 2.5, 2.5, 0.25)
    target = [c for c in cands if abs(c.z - 2.5) < 0.1][0]
    assert tr.extractor.plausible(target, -0.9, 2.5, 0.6)
    assert not tr.extractor.plausible(target, -0.9, 3.5, 0.6)  # too far in depth
    assert not tr.extractor.plausible(target, 1.0, 2.5, 0.6)   # too far to the side
