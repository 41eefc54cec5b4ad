import dataclasses

import pytest

from algorithms.tracking.xz import XZTrackerParams


def test_params_are_frozen_and_replaceable():
    p = XZTrackerParams()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.thresh_occ = 0.5
    q = dataclasses.replace(p, thresh_occ=0.5)
    assert q.thresh_occ == 0.5 and p.thresh_occ == 0.1


def test_every_threshold_is_a_named_parameter_and_documented():
    names = XZTrackerParams.names()
    for name in ("slice_min_m", "slice_max_m", "gate_xz_m", "color_gate", "depth_gate", "part_match_thresh",
                 "sigma_color", "sigma_depth", "sigma_xz_m", "occ_margin_m", "model_update_rate",
                 "occluder_particles", "occluder_sigma_v_mps", "occluder_prior_outside", "occluder_gate_m"):
        assert name in names
    doc = XZTrackerParams.__doc__
    assert all(f"``{n}``" in doc for n in names), [n for n in names if f"``{n}``" not in doc]


@pytest.mark.parametrize("bad", [{"n_particles": 0}, {"slice_step_m": 0.0}, {"min_depth_m": 5.0},
                                 {"model_update_rate": 1.5}, {"downsample": 0}])
def test_bad_values_are_rejected(bad):
    with pytest.raises(ValueError):
        XZTrackerParams(**bad)
