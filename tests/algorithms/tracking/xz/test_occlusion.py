import numpy as np
import pytest

from algorithms.tracking.xz.occlusion import fitted_velocity, occlusion_check


def _predicted(tr, truth, k):
    x, z = truth[k][0].image.xz_m
    full = tr.size.box_from_xz(x, z)
    return x, z, full, tr.grid.clip_half(full)


def test_eq21_fires_behind_the_occluder_and_not_in_plain_view(sequence, started):
    tr, _, _ = started
    frames, truth = sequence
    p = tr.params
    for k, hidden in ((5, False), (30, True)):
        D, _ = tr.prepare(frames[k])
        x, z, full, half = _predicted(tr, truth, k)
        ratio, vis = occlusion_check(D, half, full, z, p, tr.grid.s, tr.model.fill)
        assert (ratio > p.thresh_occ) == hidden
        assert (vis < p.full_visible_fraction) == hidden
    assert occlusion_check(D, None, full, z, p, tr.grid.s, tr.model.fill) == (0.0, 0.0)


def test_an_occluder_track_starts_follows_and_owns_its_blob(sequence, started):
    tr, _, _ = started
    frames, truth = sequence
    D, _ = tr.prepare(frames[28])
    x, z, full, half = _predicted(tr, truth, 28)
    tr.occluders.start(D, half, z)
    assert len(tr.occluders) == 1
    ox, oz = tr.occluders.tracks[0].xz
    assert oz == pytest.approx(truth[28][1].image.xz_m[1], abs=0.1)
    tr.occluders.start(D, half, z)                              # the same depth: no second track
    assert len(tr.occluders) == 1
    D, _ = tr.prepare(frames[29])
    tr.occluders.update(D, 1 / 30, half)
    assert tr.occluders.tracks[0].missed == 0
    occ = [c for c in tr.extractor.extract(D, oz, oz, 0.25) if abs(c.z - oz) < 0.1]
    assert tr.occluders.owns(occ[0])
    tgt = [c for c in tr.extractor.extract(D, z, z, 0.25) if abs(c.z - z) < 0.2]
    assert not tr.occluders.owns(tgt[0])


def test_the_hidden_target_prior_favours_the_space_behind_the_occluder(sequence, started):
    tr, _, _ = started
    frames, truth = sequence
    D, _ = tr.prepare(frames[30])
    x, z, full, half = _predicted(tr, truth, 30)
    tr.occluders.start(D, half, z)
    ox, oz = tr.occluders.tracks[0].xz
    particles = np.array([[ox, 0, oz + 1.0, 0], [ox, 0, oz - 0.5, 0], [ox + 2.0, 0, oz + 1.0, 0]], float)
    prior = tr.occluders.log_prior(particles, z)
    assert prior.tolist() == [0.0, tr.params.occluder_prior_outside, tr.params.occluder_prior_outside]


def test_visible_part_is_the_visible_box(sequence, started):
    tr, _, _ = started
    frames, truth = sequence
    k = 27
    D, _ = tr.prepare(frames[k])
    x, z = truth[k][0].image.xz_m
    box = tr.visible.box(D, x, z, z)
    vis = truth[k][0].image.visible_box_xyxy
    assert box is not None and np.allclose(box, vis, atol=6)
    assert tr.visible.box(D, 1.8, z, z) is None                # nothing at the target's depth there


def test_fitted_velocity():
    t = np.arange(10) / 30
    hist = [(ti, 0.5 + 0.9 * ti, 2.5 - 0.3 * ti) for ti in t]
    vx, vz = fitted_velocity(hist, 15, 5)
    assert vx == pytest.approx(0.9) and vz == pytest.approx(-0.3)
    assert fitted_velocity(hist[:3], 15, 5) is None
    assert fitted_velocity([(0.0, 1.0, 2.0)] * 6, 15, 5) is None   # no time span
