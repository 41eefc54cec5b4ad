"""The held-out randomised scenes (scenarios/experiments/radar_vision/heldout.py) at reduced size: selection on
the tuning split only, intervals and per-seed spread, the measured relation between the methods, and the
``--select-only`` command behind the selected parameters."""

from __future__ import annotations

import pytest

from scenarios.authoring.generate_highway import generate_split
from scenarios.experiments import radar_vision as rv
from scenarios.experiments.radar_vision.heldout import GATES_M2, HELDOUT_METHODS
from tests.scenarios.experiments.radar_vision.conftest import SMALL_HELDOUT, small_config


def test_selected_on_the_tuning_split_only(small_run):
    ho = small_run["heldout"]
    assert ho["scenarios"] == SMALL_HELDOUT["heldout_scenes"] and ho["seeds"] == 5
    tuning = {d["scenario"]["name"] for d in generate_split(0, "tuning", SMALL_HELDOUT["tuning_scenes"])}
    held = {r["name"] for r in ho["scenes"]}
    assert len(held) == ho["scenarios"] and not held & tuning
    assert all(r["name"].startswith("gen_heldout_s0_b") for r in ho["scenes"])
    assert {r["seed_block"] for r in ho["scenes"]} == set(range(5))
    assert ho["splits"]["shared_scenario_seeds"] == 0
    assert "tuning split" in ho["extension"]["selected_on"]
    assert {k: ho["extension"][k] for k in rv.GP_KEYS} in rv.GP_GRID
    for g in ho["gates"].values():
        assert g["skip_cost_m2"] in GATES_M2
        # the rule: the first maximum of tuning accuracy
        accs = [c["accuracy"] for c in g["candidates"]]
        assert g["tuning_accuracy"] == max(accs) and GATES_M2[accs.index(max(accs))] == g["skip_cost_m2"]
    # the held-out scenarios really are randomised: camera heights and pitches differ
    assert len({r["camera_height_m"] for r in ho["scenes"]}) == ho["scenarios"]
    assert len({r["camera_pitch_deg"] for r in ho["scenes"]}) == ho["scenarios"]


def test_intervals_and_per_seed_spread(small_run):
    ho = small_run["heldout"]
    tot = ho["detected_vehicles"]
    assert tot == sum(r["detected"] for r in ho["scenes"]) > 50
    for m in HELDOUT_METHODS:
        x = ho["accuracy"][m]
        assert x == sum(r["correct"][m] for r in ho["scenes"]) / tot
        for kind in ("wilson", "cluster_bootstrap"):
            lo, hi = ho["accuracy_interval"][m][kind]
            assert lo <= x <= hi and hi - lo > 0.0, (m, kind)
        seeds = ho["per_seed_accuracy"][m]
        assert len(seeds) == 5 and ho["per_seed_spread"][m]["n"] == 5
        assert ho["per_seed_spread"][m]["min"] <= x <= ho["per_seed_spread"][m]["max"]
        ps = ho["per_scenario"][m]
        assert ps["min"] <= ps["p10"] <= ps["mean"] <= 1.0
    for m, d in ho["difference_vs_eq29"].items():
        lo, hi = d["cluster_bootstrap"]
        assert lo <= d["value"] <= hi, m


def test_extension_beats_eq29_as_written_on_held_out_scenes(small_run):
    """Measured at this size (seed 0, 10 held-out scenarios x 4 frames, 6 tuning scenarios): our extension
    +18.9 points over Eq. 29 as written, cluster-bootstrap 95 % interval [+11.8, +26.0]; seeds 1 and 2 gave
    +27.5 and +23.6. The margin asserted, +10 points, lies below that interval's lower bound; a lower bound
    above 0 is asserted too, as the report's verdict reads it."""
    ho = small_run["heldout"]
    d = ho["difference_vs_eq29"][rv.EXTENSION]
    assert d["value"] > 0.10
    assert d["cluster_bootstrap"][0] > 0.0
    acc = ho["accuracy"]
    # Eq. 29's rank constraint still helps against the unconstrained Hungarian baseline (measured -6.7 points
    # for Hungarian): asserted only as "not better by more than 5 points", the interval includes 0
    assert acc["hungarian"] <= acc["rank_constrained"] + 0.05
    assert acc[rv.EXTENSION] > max(acc[m] for m in HELDOUT_METHODS if m != rv.EXTENSION) + 0.10


def test_report_and_summary_show_the_held_out_block(small_run, small_report):
    md, _ = small_report
    sec = md[md.index("**Held-out randomised scenes**"):]
    assert "| method | accuracy [95 % cluster bootstrap over scenarios]" in sec
    for name in ("dissertation's Eq. 29 as written", "Hungarian baseline",
                 "our extension (rank_constrained_ground_plane)"):
        assert f"| {name} |" in sec
    assert "never used for tuning" in md
    assert "held-out randomised scenes" in rv.summary(small_run)


def test_select_only_rederives_the_selections(tmp_path):
    cfg = small_config(select_only=True, gp_calibration_scenes=8, tuning_scenes=3, frames_per_scene=2)
    r = rv.run(cfg, progress=False)
    assert r["mode"] == "select_only" and r["command"] == rv.config.REFERENCE_COMMAND
    assert r["extension"] in rv.GP_GRID
    assert isinstance(r["matches_gp_reference"], bool)
    assert r["matches_gp_reference"] == (r["extension"] == rv.config.GP_REFERENCE)
    assert set(r["heldout_tuning"]["gates"]) == {"rank_constrained_gated", "hungarian_gated"}
    text = rv.summary(r)
    assert "matches GP_REFERENCE" in text and "tuning split" in text
    assert rv.report(r, tmp_path).startswith("## radar-vision (--select-only)")


@pytest.mark.slow
def test_reference_command_rederives_gp_reference():
    """``REFERENCE_COMMAND`` (seed 0, 300 calibration scenes) selects exactly the shipped ``GP_REFERENCE`` that
    ``depthfusion associate`` uses (measured: it does; about 15 s on an idle core)."""
    from scenarios.experiments.radar_vision.selection import select_extension

    ext = select_extension(rv.Config().gp_calibration_scenes, 0)
    assert {k: ext[k] for k in rv.GP_KEYS} == rv.config.GP_REFERENCE
