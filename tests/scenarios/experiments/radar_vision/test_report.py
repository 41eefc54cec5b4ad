"""The report section and console summary (scenarios/experiments/radar_vision/report.py, plots.py)."""

from __future__ import annotations

import json

from scenarios.experiments import radar_vision as rv


def test_report_writes_figures(small_report):
    md, tmp_path = small_report
    assert md.startswith("## radar-vision")
    assert "dissertation" in md
    for name in ("radar_vision_calibration.png", "radar_vision_range_profiles.png", "radar_vision_scenes.png",
                 "radar_vision_rcs_prior.png"):
        assert (tmp_path / name).stat().st_size > 1000
        assert f"]({name})" in md
    # the targets come first, each with a measured figure and a verdict naming the method it judges
    targets = md[md.index("**Targets**"):md.index("**Discussion.**")]
    assert targets.count("**met by ") + targets.count("**not met by ") >= 3
    assert not list(tmp_path.glob("*.npz"))  # models are shipped data, never written beside the report


def test_report_shows_three_methods(small_run, small_report):
    md, tmp_path = small_report
    assert (tmp_path / "radar_vision_mixed_vs_hungarian.png").stat().st_size > 1000
    assert "our extension" in md and "ground-plane" in md
    header = next(line for line in md.splitlines() if line.startswith("| | dissertation"))
    assert header.count("|") == 6  # label, dissertation and three methods
    row = next(line for line in md.splitlines() if line.startswith("| mixed_cars_trucks"))
    ext = small_run["by_scene_type"]["mixed_cars_trucks"]["accuracy"]["rank_constrained_ground_plane"]
    assert f"{100 * ext:.1f} %" in row
    assert "98 % target" in md
    summ = rv.summary(small_run)
    assert summ.count("ground-plane") >= 1


def test_report_shows_the_extension_table_and_diagnostics(small_report):
    md, _ = small_report
    assert "| cue | rank order | cost | gate | calibration accuracy |" in md
    assert md.count("(selected)") == 1
    assert "Predicted radar range" in md


def test_report_of_a_result_read_back_from_json(small_run, small_report, tmp_path):
    """Without the run's artefacts the text is the same; only the example-scene figures are missing."""
    md, _ = small_report
    again = rv.report(json.loads(json.dumps(small_run)), tmp_path)
    assert (tmp_path / "radar_vision_calibration.png").is_file() and not (tmp_path / "radar_vision_scenes.png").exists()
    def text(m):
        return [line for line in m.splitlines() if line and not line.startswith("![")]

    assert text(again) == text(md)
