"""Experiment ir-direction at reduced size, fixed seed: the end-to-end (oracle-free) headline and the
oracle-window row reach the accuracy a measured reference predicts, truth is not used at test time,
the report names its methods and gives intervals, and ``--select`` re-derives the choices on other seeds.

Thresholds (not rubber stamps): at ``per_class=10`` (35 test instances) the experiment was run on seeds
1-4 (measured on this branch): end to end, k=5 got 31, 35, 30, 30 of 35 right (126/140 = 90.0 %,
Wilson 95 % [83.9, 93.9]); the oracle window 31, 35, 27, 32 (125/140). The test at seed 1 requires at
least the 2.5 % binomial quantile of 35 trials at that pooled rate -- a count a pipeline as good as the
measured one falls below once in 40 seeds -- i.e. 28 of 35 (80 %); chance is 5 of 35.
"""

from __future__ import annotations

import dataclasses
import json
from math import comb

import numpy as np
import pytest

from algorithms.classification.ir_direction import LABELS
from scenarios.experiments import experiments

PER_CLASS = 10
MEASURED_E2E = (126, 140)
"""End-to-end k=5 correct / test instances pooled over seeds 1-4 at ``per_class=10`` (see the docstring)."""
MEASURED_ORACLE = (125, 140)
"""The same for the oracle window."""


def _binomial_quantile(n: int, p: float, q: float = 0.025) -> int:
    """The smallest count c with P(X <= c) >= q for X ~ Binomial(n, p)."""
    acc = 0.0
    for c in range(n + 1):
        acc += comb(n, c) * p ** c * (1 - p) ** (n - c)
        if acc >= q:
            return c
    return n


@pytest.fixture(scope="module")
def small_result():
    mod = experiments()["ir-direction"]
    return mod, mod.run(mod.Config(per_class=PER_CLASS, seed=1), progress=False)


def test_end_to_end_accuracy_reaches_the_measured_rate(small_result):
    _, res = small_result
    e = res["end_to_end"]
    assert set(e["accuracy"]) == set(res["accuracy"]) == {"1", "3", "5"}
    n = e["n"]
    assert n == res["n_test"] == 7 * PER_CLASS // 2
    floor = _binomial_quantile(n, MEASURED_E2E[0] / MEASURED_E2E[1])
    assert floor >= 26                    # the threshold is far above chance (5 of 35)
    assert e["correct"]["5"] >= floor, (e["correct"], floor)
    # counts and intervals agree with the accuracies; missed recordings count as errors
    for k in ("1", "3", "5"):
        assert e["accuracy"][k] == pytest.approx(e["correct"][k] / n)
        lo, hi = e["interval"][k]
        assert 0 <= lo < e["accuracy"][k] <= hi <= 1
    assert sum(map(sum, e["confusion"]["k5"])) == n - e["missed"]
    # measured: every motion found, on the true motion window (139/140 over seeds 1-4)
    assert e["missed"] == 0 and e["localised"] >= n - 1


def test_oracle_window_row_reaches_the_measured_rate(small_result):
    _, res = small_result
    n = res["n_test"]
    correct = round(res["accuracy"]["5"] * n)
    assert correct >= _binomial_quantile(n, MEASURED_ORACLE[0] / MEASURED_ORACLE[1])
    lo, hi = res["accuracy_interval"]["5"]
    assert lo < res["accuracy"]["5"] <= hi
    assert res["confusion"]["labels"] == list(LABELS)
    assert sum(map(sum, res["confusion"]["k5"])) == n - res["n_missed"]
    assert all(v == 0 for v in res["opposite_confusions"].values())
    json.dumps(res)                       # JSON-able


def test_the_end_to_end_path_uses_no_truth_at_test_time():
    """Moving the known middle of every test motion changes the scoring's `localised`, never the answers."""
    from algorithms.classification.ir_direction import PipelineParams
    from scenarios.experiments.ir_direction.data import load_rig, make_dataset
    from scenarios.experiments.ir_direction.end_to_end import evaluate_end_to_end
    from scenarios.experiments.ir_direction.scoring import split

    rig, params = load_rig(), PipelineParams()
    X, y, specs, logs = make_dataset(3, seed=2, rig=rig, params=params, keep_logs=True)
    tr, te = split(y, 2)
    a = evaluate_end_to_end(X, logs, specs, y, tr, te, rig, params)
    moved = list(specs)
    for i in te:
        moved[i] = dataclasses.replace(specs[i], motion_mid_s=specs[i].motion_mid_s + 100.0)
    b = evaluate_end_to_end(X, logs, moved, y, tr, te, rig, params)
    assert a["correct"] == b["correct"] and a["features"] == b["features"]
    assert b["localised"] == 0 < a["localised"]


def test_report_names_the_methods_and_gives_intervals(small_result, tmp_path):
    from algorithms.metrics.intervals import fmt_interval

    mod, res = small_result
    md = mod.report(res, tmp_path)
    assert md.startswith("## ir-direction")
    e = res["end_to_end"]
    verdicts = [line for line in md.splitlines() if line.startswith("- ") and "target >=" in line]
    assert verdicts[0].startswith("- end-to-end (ours, no truth), standardised slopes (ours), k=5: "
                                  + fmt_interval(e["accuracy"]["5"], e["interval"]["5"]))
    names = " ".join(verdicts)
    for name in ("raw slopes (dissertation's features)",
                 "oracle window (truth-centred, as the dissertation's hand-picked second)"):
        assert name in names
    assert fmt_interval(res["accuracy"]["5"], res["accuracy_interval"]["5"]) in md
    assert "Where truth is used" in md and "depthfusion experiment ir-direction --select" in md
    assert "93.6" in md
    assert (tmp_path / "ir_direction_features.png").stat().st_size > 1000
    assert (tmp_path / "ir_direction_confusion.png").stat().st_size > 1000


def test_select_re_derives_the_choices_on_other_seeds():
    from scenarios.experiments.ir_direction import Config
    from scenarios.experiments.ir_direction.config import TOLERANCES_M
    from scenarios.experiments.ir_direction.select import select

    sel = select(Config(per_class=4, seed=0, select=True, tuning_seeds=[2, 3]))
    assert sel["tuning_seeds"] == [2, 3]
    tol = sel["tolerance"]
    assert [c["outlier_tol_m"] for c in tol["candidates"]] == list(TOLERANCES_M)
    best = max(c["cv_accuracy"] for c in tol["candidates"])
    assert tol["chosen"] == next(c["outlier_tol_m"] for c in tol["candidates"] if c["cv_accuracy"] == best)
    assert all(0 <= c["cv_accuracy"] <= 1 and 0 <= c["end_to_end_accuracy"] <= 1 for c in tol["candidates"])
    st = sel["standardise"]
    assert st["outlier_tol_m"] == tol["chosen"] and {c["scale"] for c in st["candidates"]} == {False, True}
    assert all(set(c["cv_accuracy"]) == {"2", "3"} for c in st["candidates"])
    ev = sel["event_label"]
    assert [c["event_label"] for c in ev["candidates"]] == ["refit", "vote"] and ev["chosen"] in ("refit", "vote")
    assert sel["defaults_reproduced"] == (tol["chosen"] == 0.5 and st["chosen"] is True and ev["chosen"] == "refit")
    json.dumps(sel)


def test_select_refuses_the_reported_seed(capsys):
    from scenarios.cli import main

    assert main(["experiment", "ir-direction", "--select", "--seed", "7", "--per-class", "4"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--tuning-seeds" in err and "7" in err


def test_the_data_set_does_not_depend_on_the_workers():
    from scenarios.experiments.ir_direction.data import make_dataset

    X1, y1, _, logs1 = make_dataset(1, seed=5, workers=1, keep_logs=True)
    X2, y2, _, logs2 = make_dataset(1, seed=5, workers=2, keep_logs=True)
    assert np.array_equal(X1, X2, equal_nan=True) and np.array_equal(y1, y2)
    # the whole recordings the end-to-end path reads are identical too
    assert all(np.array_equal(a.t, b.t) and np.array_equal(a.range_m, b.range_m) and list(a.sensor) == list(b.sensor)
               for a, b in zip(logs1, logs2))
    assert np.array_equal(make_dataset(1, seed=5)[0], X1, equal_nan=True)     # keep_logs changes nothing else


def test_the_segmentation_does_not_depend_on_the_workers():
    """In one process or shared between two (14 recordings in 8 interleaved shares), in the same order."""
    from algorithms.classification.ir_direction import MotionDirectionClassifier, PipelineParams
    from scenarios.experiments.ir_direction.data import load_rig, make_dataset
    from scenarios.experiments.ir_direction.end_to_end import motion_events

    X, y, _, logs = make_dataset(2, seed=5, workers=2, keep_logs=True)
    ok = np.all(np.isfinite(X), axis=1)
    seg = MotionDirectionClassifier(k=1).fit(X[ok], y[ok])
    rig, params = load_rig(), PipelineParams()
    one, two = (motion_events(logs, rig, params, seg, workers=w) for w in (1, 2))
    assert len(one) == len(two) == len(logs) == 14 and sum(e is not None for e in one) >= 7
    assert [None if e is None else (e.t_start, e.t_end, tuple(e.features)) for e in one] == \
        [None if e is None else (e.t_start, e.t_end, tuple(e.features)) for e in two]
