"""The HOG detection benchmark runs at reduced size and reports what it measured."""

import numpy as np


def test_hog_detect_frame_reports_seconds_and_the_reference_ratio():
    from scenarios.bench import benchmarks
    from scenarios.bench.hog import BENCHMARKS, TARGET_S

    assert "hog_detect_frame" in benchmarks()
    r = BENCHMARKS["hog_detect_frame"](n_frames=2, rounds=1, reference_rounds=1)
    assert r["unit"] == "s per frame" and r["value"] > 0 and r["noise_frame_s"] > 0
    assert r["meets_target"] == (r["value"] <= TARGET_S)
    assert np.isclose(r["ratio"], r["reference_s_per_frame"] / r["value"])
    assert r["detections_agree"] is True
