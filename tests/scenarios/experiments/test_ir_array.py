import json
import math

import numpy as np
import pytest

from scenarios.experiments import experiments, ir_feedback_pf, ir_peaks


def test_experiments_are_registered():
    found = experiments()
    assert found["ir-peaks"] is ir_peaks and found["ir-feedback-pf"] is ir_feedback_pf
    assert ir_peaks.ORDER < ir_feedback_pf.ORDER


@pytest.fixture(scope="module")
def peaks_result():
    return ir_peaks.run(ir_peaks.Config(seed=3, runs=8), progress=False)


def test_ir_peaks_small_run(peaks_result, tmp_path):
    r = peaks_result
    assert {"tpr", "fpr", "confusion", "n_peaks"} <= set(r)
    (tn, fp), (fn, tp) = r["confusion"]
    assert tn + fp + fn + tp == r["n_test_peaks"] > 0
    assert r["n_peaks"] >= r["n_test_peaks"]
    assert r["tpr"] == pytest.approx(tp / (tp + fn))
    # a sane classifier on the walks: most true-motion peaks are kept
    assert r["tpr"] >= 0.8
    assert 0.0 <= r["fpr"] <= 1.0 or math.isnan(r["fpr"])
    json.dumps(r)                                             # JSON-able
    md = ir_peaks.report(r, tmp_path)
    assert md.startswith("## ir-peaks")
    assert (tmp_path / "ir_peaks_fig10.png").stat().st_size > 1000


def test_ir_peaks_is_deterministic(peaks_result):
    again = ir_peaks.run(ir_peaks.Config(seed=3, runs=8), progress=False)
    assert again["confusion"] == peaks_result["confusion"] and again["n_peaks"] == peaks_result["n_peaks"]


def test_ir_feedback_pf_small_run(tmp_path):
    r = ir_feedback_pf.run(ir_feedback_pf.Config(seed=1, coefficients=(0.2, 0.6, 1.0), runs=4, walks=4),
                           progress=False)
    assert {"fixed_model_error_m", "feedback_error_m", "error_vs_coefficient", "runs", "pybullet"} <= set(r)
    assert r["runs"] == 4
    assert [d["coefficient"] for d in r["error_vs_coefficient"]] == [0.2, 0.6, 1.0]
    for d in r["error_vs_coefficient"]:
        assert set(d) == {"coefficient", "error_m"} and 0 < d["error_m"] < 20
    assert 0 < r["feedback_error_m"] < 20 and 0 < r["fixed_model_error_m"] < 100
    assert r["feedback_error_m"] == pytest.approx(r["error_vs_coefficient"][1]["error_m"])
    assert r["fixed_model_error_ft"] == pytest.approx(r["fixed_model_error_m"] / 0.3048)
    pb = r["pybullet"]
    assert {"fixed_model_error_m", "feedback_error_m", "error_vs_coefficient", "runs"} <= set(pb)
    if pb["runs"]:
        assert np.isfinite(pb["feedback_error_m"]) and pb["feedback_error_m"] < 5
    json.dumps(r)
    md = ir_feedback_pf.report(r, tmp_path)
    assert md.startswith("## ir-feedback-pf")
    assert (tmp_path / "ir_feedback_pf_coefficient.png").exists()


def test_ir_feedback_pf_rejects_bad_coefficients():
    from sensors.errors import InputError

    for bad in (["0.1", "abc"], ["-1"], []):
        with pytest.raises(InputError, match="coefficients"):
            ir_feedback_pf.Config.from_options({"coefficients": bad, "runs": 2, "walks": 0})
    with pytest.raises(InputError, match="walks"):
        ir_feedback_pf.Config.from_options({"walks": 1})


def test_benchmark_reports_its_fields():
    from scenarios.bench.ir_pf import BENCHMARKS

    out = BENCHMARKS["ir_feedback_pf_step"](n_steps=50, repeats=1)
    assert {"value", "unit", "target", "meets_target", "ratio"} <= set(out)
    assert out["value"] > 0 and out["ratio"] == pytest.approx(out["value"] / 10.0)


def _hand_run():
    from sim.indoor.walks import WalkRun

    tt = np.arange(0, 10, 0.1)
    cx = -1.0 + 0.2 * tt                         # centre crosses x = 0 at t = 5 s
    ext = np.column_stack([cx - 0.2, cx + 0.2])  # in the beam at x = 0 from t = 4 to 6 s
    n = len(tt)
    return WalkRun(np.repeat(tt, 2), np.tile([0, 1], n), np.full(2 * n, 9.0), tt,
                   np.column_stack([cx, np.full(n, 2.2)]), np.full(n, 2.0), ext, "hand")


def test_beam_events_and_labels_on_a_hand_made_walk():
    from algorithms.detection.ir_peaks import Peaks
    from sim.indoor.walks import beam_events, label_peaks

    run = _hand_run()
    ev = beam_events(run, [0.0, 5.0])
    assert len(ev[1]) == 0                        # never reaches x = 5 m
    np.testing.assert_allclose(ev[0], [4.0, 6.0], atol=0.051)
    pk = Peaks(np.array([4.2, 5.0, 6.3, 4.1]), np.array([0, 0, 0, 1]), np.array([0.0, 0.0, 0.0, 5.0]),
               np.full(4, 2.0), np.array([-5.0, 5.0, 5.0, -5.0]))
    assert label_peaks(pk, run, [0.0, 5.0], tolerance_s=0.5).tolist() == [1, 0, 1, 0]


def test_inject_bursts_is_seeded_and_in_range():
    from sim.indoor.walks import inject_bursts

    run = _hand_run()
    a = inject_bursts(run, np.random.default_rng(0), rate_hz=0.5)
    b = inject_bursts(run, np.random.default_rng(0), rate_hz=0.5)
    np.testing.assert_array_equal(a.range_m, b.range_m)
    changed = a.range_m != run.range_m
    assert changed.sum() >= 2
    assert np.all((a.range_m[changed] > 0.9) & (a.range_m[changed] < 5.6))
    np.testing.assert_array_equal(run.range_m, 9.0)  # the input run is untouched


def test_feedback_error_does_not_depend_on_the_other_coefficients_swept():
    from scenarios.experiments import ir_feedback_pf

    def run(coefficients, particles=500):
        config = ir_feedback_pf.Config(seed=0, coefficients=coefficients, runs=3, walks=0, source="geometric",
                                       particles=particles, velocity_std=0.3)
        return ir_feedback_pf.run(config, progress=False)

    a, b = run((0.6,)), run((0.2, 0.6, 1.0))
    assert a["feedback_error_m"] == b["feedback_error_m"]
    assert a["fixed_model_error_m"] == b["fixed_model_error_m"]
    assert run((0.6,), particles=50)["feedback_error_m"] != a["feedback_error_m"]
