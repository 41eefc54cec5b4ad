"""Experiment ``ir-feedback-pf``: a small run end to end, option validation, independent random streams."""

import json

import numpy as np
import pytest

from scenarios.experiments import experiments, ir_feedback_pf


def test_registered_with_its_interface():
    assert experiments()["ir-feedback-pf"] is ir_feedback_pf
    assert {"NAME", "HELP", "ORDER", "Config", "run", "report", "summary"} <= set(dir(ir_feedback_pf))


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


def test_feedback_error_does_not_depend_on_the_other_coefficients_swept():
    def run(coefficients, particles=500):
        config = ir_feedback_pf.Config(seed=0, coefficients=coefficients, runs=3, walks=0, source="geometric",
                                       particles=particles, velocity_std=0.3)
        return ir_feedback_pf.run(config, progress=False)

    a, b = run((0.6,)), run((0.2, 0.6, 1.0))
    assert a["feedback_error_m"] == b["feedback_error_m"]
    assert a["fixed_model_error_m"] == b["fixed_model_error_m"]
    assert run((0.6,), particles=50)["feedback_error_m"] != a["feedback_error_m"]


def test_array_walks_on_the_geometric_simulator():
    r = ir_feedback_pf.run(ir_feedback_pf.Config(seed=0, coefficients=(0.6,), runs=1, walks=6, source="geometric"),
                           progress=False)
    pb = r["pybullet"]
    assert pb["source"] == "geometric" and pb["walks_simulated"] == 6
    assert pb["runs"] + pb["walks_skipped"] == 3                      # the test half
    assert r["config"]["filter"]["velocity_std_mps"] == ir_feedback_pf.Config().velocity_std
