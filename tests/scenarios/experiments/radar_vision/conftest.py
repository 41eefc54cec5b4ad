"""A small truth-detector run of the radar-vision experiment and its report, shared by this package's tests."""

from __future__ import annotations

import pytest

from scenarios.experiments import radar_vision as rv

ALL_METHODS = ("rank_constrained", "hungarian", "rank_constrained_ground_plane")


SMALL_HELDOUT = {"heldout_scenes": 10, "tuning_scenes": 6, "frames_per_scene": 4}
"""A reduced held-out run (10 held-out scenarios in 5 seeds, 6 tuning scenarios, 4 frames each)."""


def small_config(**kw):
    return rv.Config.from_options({"seed": 0, **SMALL_HELDOUT, **kw}, where="radar-vision")


@pytest.fixture(scope="package")
def small_run():
    return rv.run(small_config(scenes=40, detector="truth", gp_calibration_scenes=40), progress=False)


@pytest.fixture(scope="package")
def small_report(small_run, tmp_path_factory):
    out = tmp_path_factory.mktemp("rv_report")
    return rv.report(small_run, out), out
