"""The procedural occlusion-scenario generator: deterministic, valid files, the promised variety, disjoint splits."""

import collections

import numpy as np
import pytest

from scenarios.authoring import generate_xz as g


def test_same_seed_same_text_other_seed_other_text():
    a = g.scenario_text(200_000)
    assert a == g.scenario_text(200_000)
    assert a != g.scenario_text(200_001)
    assert g.draw(5, 0) == g.draw(5, 0) and g.draw(5, 0) != g.draw(5, 1)


def test_written_files_load_validate_and_preview_without_warnings(tmp_path):
    from scenarios.authoring.preview import preview
    from scenarios.datasets.loader import load_scenario
    from scenarios.datasets.rgbd import load_xz_scenario

    paths = g.write_split("tune", 3, tmp_path)
    assert [p.name for p in paths] == ["tune_100000.toml", "tune_100001.toml", "tune_100002.toml"]
    mtimes = [p.stat().st_mtime_ns for p in paths]
    assert g.write_split("tune", 3, tmp_path) == paths                 # unchanged files are not rewritten
    assert [p.stat().st_mtime_ns for p in paths] == mtimes
    for p in paths:
        ls = load_scenario(p)
        assert ls.scenario.person[0].id == "target" and ls.scenario.scenario.duration_s == g.DURATION_S
        load_xz_scenario(p)                                            # the RGB-D checks of the experiment
    pv = preview(paths[0], tmp_path / "p.png")                         # the project's own preview
    assert pv.warnings == []


def test_description_states_the_measured_occlusion():
    drawn, _, full_s, partial_s = g.accepted_draw(200_000)
    text = g.scenario_text(200_000)
    desc = [line for line in text.splitlines() if line.startswith("description")][0]
    if full_s > 0:
        assert f"fully hidden for {full_s:.2f} s" in desc
    else:
        assert ("partially occluded" in desc) == (partial_s > 0)


def test_draws_cover_every_layout_same_shirts_lighting_and_stay_in_view():
    draws = [g.draw(s) for s in g.split_seeds("heldout", 80)]
    layouts = collections.Counter(d["layout"] for d in draws)
    assert set(layouts) == set(g.LAYOUTS)
    same = sum(any(p["shirt"] == d["people"][0]["shirt"] and p["pants"] == d["people"][0]["pants"]
                   for p in d["people"][1:]) for d in draws)
    assert 5 <= same <= 40
    assert 10 <= sum(d["lighting"] is not None for d in draws) <= 40
    heights = [d["people"][0]["height_m"] for d in draws]
    assert min(heights) < 1.65 and max(heights) > 1.85
    for d in draws:                                # the target's start and end are inside the camera's view
        t = d["people"][0]
        x0, y = t["start"]
        x1 = x0 + (1 if t["heading"] == 0.0 else -1) * t["speed"] * g.DURATION_S
        half = y * np.tan(np.radians(g.HFOV_DEG / 2))
        assert abs(x0) + 0.2 < half and abs(x1) < half + 0.4


def test_splits_are_disjoint_and_bounded():
    tune, held = set(g.split_seeds("tune", 1000)), set(g.split_seeds("heldout", 1000))
    assert not tune & held
    with pytest.raises(ValueError):
        g.split_seeds("test", 1)
    with pytest.raises(ValueError):
        g.split_seeds("tune", 100_001)
