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


def test_points_run_two_at_a_time_dearest_first_and_come_back_on_their_curves(monkeypatch):
    import threading
    import time

    started, running, peak = [], [0], [0]
    lock = threading.Lock()

    def fake(point):
        with lock:
            started.append(point)
            running[0] += 1
            peak[0] = max(peak[0], running[0])
        time.sleep(0.05)
        with lock:
            running[0] -= 1
        mib = 100.0 + point["duration_s"] / 60      # memory grows a little with duration
        return {**point, "ms_per_frame": point["width"] / 100 + point["people"], "peak_mib": mib, "frames": 1}

    monkeypatch.setattr(cost, "_fresh", fake)
    r = cost.generation_cost(parallel=2)
    assert peak[0] == 2 and len(started) == 9
    assert started[0]["duration_s"] == max(cost.DURATIONS_S)                  # 3,000 frames: the dearest
    assert [p["people"] for p in r["curves"]["people"]] == list(cost.PEOPLE)
    assert [(p["width"], p["height"]) for p in r["curves"]["image_size"]] == list(cost.SIZES)
    assert [p["duration_s"] for p in r["curves"]["duration"]] == list(cost.DURATIONS_S)
    assert r["value"] == pytest.approx(110.0 / (100.0 + 10 / 60), abs=1e-3) and r["meets_target"]
