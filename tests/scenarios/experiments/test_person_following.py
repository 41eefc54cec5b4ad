"""The person-following experiment: short closed-loop episodes, the summary, the report and the CLI flags."""

from __future__ import annotations

import contextlib

import pytest

from scenarios.experiments import person_following as pf
from scenarios.experiments.base import observe_heldout_stage
from scenarios.experiments.person_following.config import KINDS, OCCLUSION_KINDS
from scenarios.experiments.person_following.policy import Follower, scaled_params
from scenarios.experiments.person_following.run import SCENARIO_DIR
from tests.conftest import run_cli


def test_every_kind_has_its_scenario_file():
    assert sorted(p.stem for p in SCENARIO_DIR.glob("*.toml")) == sorted(KINDS)
    assert set(OCCLUSION_KINDS) < set(KINDS)


def test_short_run_summarises_and_reports(tmp_path):
    cfg = pf.Config(episodes=1, kinds=("stop_and_go", "crossing"), followers=("fused", "ir_only"), max_steps=12,
                    image_width=128, workers=1, select_episodes=1, select_kinds=("stop_and_go",))
    result = pf.run(cfg, progress=False)
    assert len(result["runs"]) == 4
    sel = result["selection"]
    assert sel["seed"] == cfg.seed + 8 and set(sel["scores"]) == {"fused", "ir_only"}
    assert set(sel["scores"]["fused"]) == {f"{m}, {ff}" for m in ("tracker", "carried", "ray")
                                           for ff in ("no feed-forward", "feed-forward 1 s")}
    assert len(sel["scores"]["ir_only"]) == 4
    assert all(v["episodes"] == 1 for row in sel["scores"].values() for v in row.values())
    for f, row in sel["scores"].items():        # the rule: most successes, the smaller error, the earlier
        best = min(enumerate(row.values()), key=lambda iv: (-iv[1]["successes"], iv[1]["mean_distance_error_m"],
                                                            iv[0]))[1]
        assert sel["chosen"][f] == {"ir_point": best["ir_point"], "feed_forward_s": best["feed_forward_s"]}
        assert result["ir_points"][f] == best["ir_point"] and result["feed_forward"][f] == best["feed_forward_s"]
    errors = {k: v["mean_distance_error_m"] for k, v in sel["scores"]["fused"].items()}
    assert errors["tracker, no feed-forward"] != errors["tracker, feed-forward 1 s"]
    cam = pf.run(pf.Config(episodes=1, kinds=("zigzag",), followers=("camera_only",), max_steps=3, image_width=128,
                           workers=1, select_episodes=1, select_kinds=("zigzag",)), progress=False)
    assert cam["ir_points"] == {"camera_only": None}                       # it has no IR point
    assert set(cam["selection"]["scores"]["camera_only"]) == {"no feed-forward", "feed-forward 1 s"}
    marked = []
    with observe_heldout_stage(lambda: contextlib.nullcontext(marked.append(1))):   # reproduce's held-out stage
        fixed = pf.run(pf.Config(episodes=1, kinds=("zigzag",), followers=("camera_only",), max_steps=3,
                                 image_width=128, workers=1, feed_forward_s=0.5), progress=False)
    assert marked == [1]                        # the whole run is one marked block
    assert fixed["selection"] is None and fixed["feed_forward"] == {"camera_only": 0.5}   # nothing left to select
    assert "Settings used: camera_only `feed-forward 0.5 s` (given on the command line" in pf.report(fixed, tmp_path)
    assert {(r["follower"], r["ir_point"], r["feed_forward_s"]) for r in result["runs"]} == {
        (f, c["ir_point"], c["feed_forward_s"]) for f, c in sel["chosen"].items()}
    fused = [r for r in result["runs"] if r["follower"] == "fused"]
    assert all(r["steps"] == 12 and r["success"] for r in fused)           # nothing happens in 1.2 s
    assert all(0 <= r["mean_distance_error_m"] < 1.0 for r in fused)
    table = result["summary"]["table"]
    assert table["stop_and_go"]["fused"]["episodes"] == 1
    assert "fused_success_unoccluded_>=90pct" in result["summary"]["targets"]
    text = pf.report(result, tmp_path)
    assert "| crossing (occlusion) |" in text and "**Selection.**" in text and "seed 8, 1 episodes" in text
    assert "crossing vs ir_only" in text and "mean distance error, paired by episode seed" in text
    law = "with the 1 s feed-forward" if result["feed_forward"]["fused"] else "plainly proportional"
    assert f"- Fused follower (section 2.5 tracker + our follower, {law}, IR point `{result['ir_points']['fused']}`)" \
        in text                                                            # the verdicts name what they judge
    d = result["summary"]["fused_minus_single_distance_error_m"]["crossing"]["ir_only"]
    run = {r["follower"]: r for r in result["runs"] if r["kind"] == "crossing"}      # one episode each
    assert d["difference"] == pytest.approx(run["fused"]["mean_distance_error_m"]
                                            - run["ir_only"]["mean_distance_error_m"], abs=1e-4)
    assert (tmp_path / "person_following_success.png").stat().st_size > 1000
    assert "person-following" in pf.summary(result)


def test_episodes_are_reproducible():
    a = pf.run_episode("zigzag", "fused", 5, 128, max_steps=8)
    b = pf.run_episode("zigzag", "fused", 5, 128, max_steps=8)
    assert a == b


def test_follower_rejects_unknown_kind_and_scales_pixels():
    with pytest.raises(ValueError, match="unknown follower"):
        Follower("lidar", None, "c920", (0, 1, 1), 1.5)
    assert scaled_params(320).search_std_px == pytest.approx(scaled_params(640).search_std_px / 2)


def test_cli_flags_come_from_the_config(capsys):
    status, out, _ = run_cli(["experiment", "person-following", "--help"], capsys)
    assert status == 0 and "--episodes" in out and "--image-width" in out
    status, _, err = run_cli(["experiment", "person-following", "--kinds", "moonwalk"], capsys)
    assert status == 2 and "kinds" in err
