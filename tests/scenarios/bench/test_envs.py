"""The environment benchmarks report their fields (tiny runs)."""

from scenarios.bench.envs import BENCHMARKS


def test_person_following_step_reports_both_rates():
    out = BENCHMARKS["env_person_following_step"](ir_steps=20, camera_steps=2)
    assert out["value"] > 0 and out["camera_steps_per_s"] > 0 and out["unit"] == "steps/s"
    assert out["ratio"] == out["camera_steps_per_s"] / out["value"]


def test_highway_radar_overhead_is_a_paired_ratio():
    out = BENCHMARKS["env_highway_radar_overhead"](episodes=1, steps=2)
    assert out["ratio"] > 0 and abs(out["value"] - 100 * (out["ratio"] - 1)) < 1e-9
    assert "step pairs" in out["note"]
