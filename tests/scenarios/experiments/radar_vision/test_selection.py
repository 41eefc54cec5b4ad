"""Calibration and selection (scenarios/experiments/radar_vision/selection.py): the extension's parameters
chosen on separate scenes, the candidates that compete, the learned RCS prior."""

from __future__ import annotations

import numpy as np
import pytest

from algorithms.association.rcs_prior import RcsPrior
from scenarios.experiments import radar_vision as rv
from scenarios.experiments.radar_vision.selection import select_extension
from sim.physics.radar import RCS_M2


def test_extension_parameters_selected_on_separate_scenes(small_run):
    ext = small_run["extension"]
    assert ext["method"] == rv.EXTENSION and ext["calibration_scenes"] == 40
    assert {k: ext[k] for k in rv.GP_KEYS} in rv.GP_GRID
    assert len(ext["grid"]) == len(rv.GP_GRID)
    # the bottom-centre cue and the predicted-range ones (both rank orders) compete
    assert {(g["cue"], g["rank_by"]) for g in ext["grid"]} == {("depth", "bottom"), ("range", "bottom"),
                                                                ("range", "depth")}
    accs = [g["accuracy"] for g in ext["grid"]]
    assert all(0.0 <= a <= 1.0 for a in accs)
    chosen = [g for g in ext["grid"] if all(g[k] == ext[k] for k in rv.GP_KEYS)]
    assert len(chosen) == 1 and chosen[0]["accuracy"] == max(accs)
    assert ext["grid"].index(chosen[0]) == accs.index(max(accs))  # ties: the first in GP_GRID
    assert "[seed, 40, 3]" in ext["selected_on"]
    fixed = select_extension(0, 0)
    assert {k: fixed[k] for k in rv.GP_KEYS} == rv.GP_FIXED
    assert fixed["grid"] == []


def test_range_dependent_and_amplitude_candidates_compete(small_run):
    ext = small_run["extension"]
    costs = {g["cost"] for g in ext["grid"]}
    assert costs == {"log", "squared", "normalized"}
    assert any(g["amp_weight"] > 0 for g in ext["grid"])
    # the simplest candidates come first in the grid (a tie keeps them)
    assert ext["grid"][0]["cost"] == "log" and ext["grid"][0]["amp_weight"] == 0.0


def test_rcs_prior_is_learned_on_calibration_scenes_and_recovers_the_class_table(small_run):
    """The amplitude cue's prior comes from the calibration scenes, not from ``sim.physics.radar.RCS_M2``; learned
    there it recovers the simulator's class RCS: a truck-high vehicle ~10 dB above a car-high one."""
    prior = small_run["extension"]["rcs_prior"]
    assert prior is not None and prior["n_samples"] >= 50
    p = RcsPrior.from_dict(prior)
    car, truck = p.predict([1.5, 3.5])
    assert truck - car == pytest.approx(10.0 * np.log10(RCS_M2["truck"] / RCS_M2["car"]), abs=1.5)
    assert p.sigma_db_ < 3.0  # Swerling 0: class-mean RCS, only the height estimate is noisy
    # with fluctuating (Swerling-1) returns the learned spread is several dB
    fl = small_run["fluctuation_check"]["extension"]["rcs_prior"]
    assert fl["sigma_db"] > 3.0
    # the labelled returns it was learned on travel with the result, per radar model
    assert {(0, 1), (1, 1), (1, 4)} <= set(small_run.artefacts["rcs_samples"])


def test_a_scene_memo_gives_every_candidate_the_arguments_it_gets_alone():
    """GridScore scores every GP_GRID candidate on a scene with one memo of the st. devs and amplitude pair
    costs: each candidate's keyword arguments must equal those computed afresh."""
    from sim.highway.config import default_rig
    from sim.highway.camera import ForwardCamera
    from scenarios.experiments.radar_vision.config import GP_DEFAULTS
    from scenarios.experiments.radar_vision.scoring import extension_kwargs

    rng = np.random.default_rng(2)
    prior = RcsPrior().fit(rng.uniform(1.0, 3.5, 60), rng.normal(10.0, 3.0, 60))
    cam = ForwardCamera(default_rig().camera[0])
    x0, y0 = rng.uniform(100, 500, 4), rng.uniform(250, 300, 4)
    boxes = np.column_stack([x0, y0, x0 + rng.uniform(20, 90, 4), y0 + rng.uniform(20, 70, 4)])
    returns = (np.sort(rng.uniform(8.0, 90.0, 5)), rng.uniform(0.5, 3.0, 5))
    depths = {"depth": rng.uniform(8.0, 90.0, 4), "range": rng.uniform(8.0, 90.0, 4)}
    memo: dict = {}
    for par in rv.GP_GRID:
        par = {**GP_DEFAULTS, **par}
        args = (par, depths[par["cue"]], boxes, returns, cam.intrinsics, cam.extrinsics, prior)
        shared, alone = extension_kwargs(*args, memo), extension_kwargs(*args)
        assert shared.keys() == alone.keys()
        for k in alone:
            assert np.array_equal(shared[k], alone[k]) if isinstance(alone[k], np.ndarray) else shared[k] == alone[k]
    assert any(k[0] == "sigma_m" for k in memo if isinstance(k, tuple)) and "pair_cost" in memo
    cam.close()
