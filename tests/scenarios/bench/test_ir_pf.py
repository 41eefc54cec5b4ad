"""The section 2.4 tracker benchmark reports its fields."""

import pytest


def test_ir_feedback_pf_step_reports_its_fields():
    from scenarios.bench.ir_pf import BENCHMARKS

    out = BENCHMARKS["ir_feedback_pf_step"](n_steps=50, repeats=1)
    assert {"value", "unit", "target", "meets_target", "ratio"} <= set(out)
    assert out["value"] > 0 and out["ratio"] == pytest.approx(out["value"] / 10.0)
