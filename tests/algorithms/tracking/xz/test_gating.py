import pytest


def _at(cands, z):
    return [c for c in cands if abs(c.z - z) < 0.1][0]


def test_the_target_passes_and_a_differently_dressed_person_does_not(started):
    tr, D, C = started
    cands = tr.extractor.extract(D, 0.4, 4.6, 0.25)
    (t,) = tr.gate.score(D, C, [_at(cands, 2.5)], -0.9, 2.5, False, 0.6)
    assert t.ll_app == pytest.approx(0.0, abs=0.05) and not t.partial
    assert tr.gate.score(D, C, [_at(cands, 1.6)], 0.7, 1.6, False, 5.0) == []   # colours differ
    assert tr.gate.score(D, C, [_at(cands, 2.5)], 0.5, 2.5, False, 0.6) == []   # outside the x-z gate


def test_a_partly_hidden_target_is_matched_by_its_parts(sequence, started):
    tr, _, _ = started
    frames, truth = sequence
    k = 28                                                      # about a third of the target is visible
    assert 0.2 < truth[k][0].image.visible_fraction < 0.5
    D, C = tr.prepare(frames[k])
    x, z = truth[k][0].image.xz_m
    cands = [c for c in tr.extractor.extract(D, z, z, 0.25) if abs(c.z - z) < 0.2]
    assert tr.gate.hidden_side(D, cands[0]) == "right"         # the occluder walks in from the right
    (c,) = tr.gate.score(D, C, cands, x, z, True, 0.6)
    assert c.partial and c.x == pytest.approx(x, abs=0.15)    # the full person's position, not the part's


def test_amodal_hypotheses_align_to_either_edge(started):
    tr, D, _ = started
    c = _at(tr.extractor.extract(D, 2.5, 2.5, 0.25), 2.5)
    left, right = tr.gate.amodal_half(c, ("left", "right"))
    assert left[0] == c.box[0] and right[2] == pytest.approx(c.box[2])
    assert left[2] - left[0] == pytest.approx(right[2] - right[0])
