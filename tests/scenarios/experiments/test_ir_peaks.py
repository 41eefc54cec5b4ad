"""Experiment ``ir-peaks``: registered, a small run end to end, deterministic."""

import json
import math

import pytest

from scenarios.experiments import experiments, ir_peaks


def test_registered_with_its_interface():
    assert experiments()["ir-peaks"] is ir_peaks
    assert {"NAME", "HELP", "ORDER", "Config", "run", "report", "summary"} <= set(dir(ir_peaks))
    assert ir_peaks.ORDER < experiments()["ir-feedback-pf"].ORDER


@pytest.fixture(scope="module")
def peaks_result():
    return ir_peaks.run(ir_peaks.Config(seed=3, runs=8, seeds=1), progress=False)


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
    again = ir_peaks.run(ir_peaks.Config(seed=3, runs=8, seeds=1), progress=False)
    assert again["confusion"] == peaks_result["confusion"] and again["n_peaks"] == peaks_result["n_peaks"]


def test_ir_peaks_on_the_geometric_walks(tmp_path):
    r = ir_peaks.run(ir_peaks.Config(seed=2, runs=8, seeds=2, source="geometric"), progress=False)
    assert r["source"] == "geometric" and r["n_test_peaks"] > 0
    assert r["tpr"] >= 0.8
    assert r["selection"]["max_cv_fpr"] == ir_peaks.Config().max_cv_fpr
    assert "## ir-peaks" in ir_peaks.report(r, tmp_path) and "geometric" in ir_peaks.summary(r)


def test_intervals_bracket_the_rates_and_seeds_are_their_own_runs(peaks_result, tmp_path):
    r = peaks_result
    lo, hi = r["intervals"]["tpr_wilson"]
    assert lo <= r["tpr"] <= hi and hi - lo > 0
    blo, bhi = r["intervals"]["tpr_walk_bootstrap"]
    assert blo <= r["tpr"] <= bhi
    tp_fn = sum(c[0] + c[1] for c in r["walk_counts"])
    (tn, fp), (fn, tp) = r["confusion"]
    assert tp_fn == tp + fn                                   # the per-walk counts add up to the confusion
    assert r["over_seeds"]["tpr"]["n"] == 1 and r["over_seeds"]["per_seed"][0]["seed"] == 3


def test_further_seeds_are_different_walks():
    r = ir_peaks.run(ir_peaks.Config(seed=2, runs=6, seeds=2, source="geometric"), progress=False)
    a, b = r["over_seeds"]["per_seed"]
    assert (a["seed"], b["seed"]) == (2, 3)
    one = ir_peaks.run(ir_peaks.Config(seed=3, runs=6, seeds=1, source="geometric"), progress=False)
    assert one["tpr"] == b["tpr"] and one["fpr"] == b["fpr"]  # seed 3 as the second seed = seed 3 alone
    assert r["over_seeds"]["tpr"]["n"] == 2
    # the further seeds ran in worker processes (Config().workers = 2); in this one they give the same
    serial = ir_peaks.run(ir_peaks.Config(seed=2, runs=6, seeds=2, source="geometric", workers=1), progress=False)
    assert ir_peaks.Config().workers == 2 and serial["over_seeds"] == r["over_seeds"]
