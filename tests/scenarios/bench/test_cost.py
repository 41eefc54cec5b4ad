"""The generation-cost benchmark's scenes are valid scenarios and its measurement counts what it generated."""

from __future__ import annotations

import pytest

from scenarios.bench import cost


@pytest.mark.parametrize("people", [1, 10])
def test_scenes_load_and_pass_the_preview_checks(tmp_path, people):
    from scenarios.authoring.bodies import person_track
    from scenarios.authoring.checks import indoor_warnings
    from scenarios.authoring.preview import TRACK_HZ
    from scenarios.datasets.loader import load_scenario
    from sim.indoor.frames import frame_times

    path = tmp_path / "s.toml"
    path.write_text(cost.scenario_text(people, 256, 212, 60.0, 5.0), encoding="utf-8")
    sc = load_scenario(path).scenario
    assert len(sc.person) == people and sc.scenario.duration_s == 60.0
    tracks = [person_track(p, frame_times(60.0, TRACK_HZ), with_parts=False) for p in sc.person]
    # walkers in their own patches never meet a wall or each other
    assert indoor_warnings(sc, tracks, []) == []


def test_people_out_of_range_is_an_error():
    with pytest.raises(ValueError, match="people"):
        cost.scenario_text(11, 256, 212, 10.0, 5.0)


def test_measure_and_plot(tmp_path):
    point = {"people": 2, "width": 64, "height": 53, "duration_s": 1.0, "fps": 5.0}
    m = cost.measure(**point)
    assert m["frames"] == 5
    assert m["ms_per_frame"] > 0 and m["peak_mib"] > 10
    pts = [{**point, **m}] * 2
    name = cost.plot({"curves": {"people": pts, "image_size": pts, "duration": pts}}, tmp_path)
    assert (tmp_path / name).stat().st_size > 1000
    assert cost.plot({"value": float("nan")}, tmp_path) is None  # a failed benchmark draws nothing
