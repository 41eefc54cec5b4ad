"""Experiment ``ir-feedback-pf``: the reported claims at reduced size with fixed seeds.

* no truth is read to start a filter (the synthetic noise flags, the tracked walks' labels);
* both models are tuned by the same rule on tuning runs, and ``--select``'s command re-derives it;
* on separate test runs the tuned fixed model beats the untuned one by a wide margin, and the
  dissertation's feedback PF is *worse* than the tuned fixed model (the measured relation at this size:
  ratio 1.84, paired difference interval above 0), so the 50 % target is reported as not met.
"""

import json
import shlex
import types

import numpy as np
import pytest

from scenarios.experiments import experiments, ir_feedback_pf
from scenarios.experiments.ir_feedback_pf import scoring
from sensors.validation import dumps_strict

SMALL = dict(tuning_runs=20, runs=20, filter_seeds=1, coefficients=(0.2, 0.6), velocity_stds=(0.3, 1.0, 2.0),
             walks=0, data_seeds=1)


@pytest.fixture(scope="module")
def small():
    """Seed 0 at reduced size: 20 tuning runs (seed 1000), 20 test runs, one filter seed."""
    return ir_feedback_pf.run(ir_feedback_pf.Config(seed=0, **SMALL), progress=False)


def test_registered_with_its_interface():
    assert experiments()["ir-feedback-pf"] is ir_feedback_pf
    assert {"NAME", "HELP", "ORDER", "Config", "run", "report", "summary"} <= set(dir(ir_feedback_pf))


def test_rejects_bad_options():
    from sensors.errors import InputError

    for bad in (["0.1", "abc"], ["-1"], []):
        with pytest.raises(InputError, match="coefficients"):
            ir_feedback_pf.Config.from_options({"coefficients": bad, "runs": 2, "walks": 0})
    with pytest.raises(InputError, match="velocity_stds"):
        ir_feedback_pf.Config.from_options({"velocity_stds": ["-0.5"]})
    with pytest.raises(InputError, match="walks"):
        ir_feedback_pf.Config.from_options({"walks": 1})
    with pytest.raises(InputError, match="tuning seed"):
        ir_feedback_pf.Config.from_options({"seed": 4, "tuning_seed": 4})
    with pytest.raises(InputError, match="tuning seed"):                  # tuning 1, 2 vs test 0, 1
        ir_feedback_pf.Config.from_options({"seed": 0, "tuning_seed": 1, "data_seeds": 2})


def test_synthetic_start_reads_no_noise_flag(monkeypatch):
    """The runs handed over without their noise flags (and without ``init_indices``) give the same tracks."""
    real = scoring.synthetic_tracks(6, 3, scoring.LineRunConfig())
    original = scoring.synthetic_line_run

    def flagless(rng, cfg):
        r = original(rng, cfg)
        return types.SimpleNamespace(t=r.t, obs=r.obs, truth=r.truth)      # any truth flag read raises

    monkeypatch.setattr(scoring, "synthetic_line_run", flagless)
    blind = scoring.synthetic_tracks(6, 3, scoring.LineRunConfig())
    assert len(real) == 6 and [tr[3] for tr in blind] == [tr[3] for tr in real]
    for a, b in zip(real, blind):
        np.testing.assert_array_equal(scoring.run_filter(a, 0, "fixed", 1.0, scoring.IRArrayParams(), 0, 1),
                                      scoring.run_filter(b, 0, "fixed", 1.0, scoring.IRArrayParams(), 0, 1))


def test_array_start_reads_no_label_of_a_tracked_walk(monkeypatch):
    """Labels are computed only for the SVM's training half; poisoning any other label changes nothing."""
    from sim.indoor import walks

    base, _, _ = scoring.array_tracks(6, 0, "geometric")
    calls = []
    original = walks.label_peaks

    def recording(pk, run, lat, **kw):
        calls.append(run)
        y = original(pk, run, lat, **kw)
        return y if len(calls) <= 3 else np.random.default_rng(len(calls)).integers(0, 2, len(y))

    monkeypatch.setattr(walks, "label_peaks", recording)
    poisoned, _, _ = scoring.array_tracks(6, 0, "geometric")
    assert len(calls) == 3                                               # the training half only
    assert len(base) == len(poisoned) >= 1
    for a, b in zip(base, poisoned):
        assert a[3] == b[3]
        np.testing.assert_array_equal(a[1], b[1])


def test_both_models_are_tuned_by_the_same_rule_on_the_tuning_runs(small):
    sel = small["selection"]
    assert sel["tuning_seed"] == 1000 and sel["tuning_runs"] == 20
    for key, grid in (("coefficient", SMALL["coefficients"]), ("velocity_std_mps", SMALL["velocity_stds"])):
        g = sel[key]
        assert g["grid"] == list(grid)
        assert g["selected"] == g["grid"][int(np.argmin(g["mean_error_m"]))]
    # the test figures are the selected filters' and not the tuning runs' errors
    assert small["coefficient"] == sel["coefficient"]["selected"]
    assert small["velocity_std_mps"] == sel["velocity_std_mps"]["selected"]
    assert small["fixed_model_error_m"] != sel["velocity_std_mps"]["selected_mean_error_m"]


def test_select_command_re_derives_the_selection(small, capsys):
    from scenarios.cli import main

    words = shlex.split(small["selection"]["command"])
    assert words[:4] == ["depthfusion", "experiment", "ir-feedback-pf", "--select"]
    assert "--coefficients 0.2,0.6" in small["selection"]["command"]     # a non-default grid is in the command
    assert main(words[1:]) in (0, None)
    again = json.loads(capsys.readouterr().out)
    assert set(again) == {"selection", "truth_use"}
    assert again["selection"]["coefficient"] == small["selection"]["coefficient"]
    assert again["selection"]["velocity_std_mps"] == small["selection"]["velocity_std_mps"]


def test_tuned_fixed_model_beats_the_untuned_one_on_test_runs(small):
    """Measured at this size: 0.146 m (2.0 m/s) vs 2.557 m (0.3 m/s, which loses runs)."""
    assert small["velocity_std_mps"] != small["untuned_velocity_std_mps"]
    assert small["fixed_model_error_m"] < 0.2 * small["untuned_fixed_model_error_m"]
    assert small["fixed_model_lost_runs"] < small["untuned_fixed_model_lost_runs"]


def test_feedback_is_worse_than_the_tuned_fixed_model_and_the_report_says_so(small, tmp_path):
    """Measured at this size: feedback 0.267 m vs tuned fixed 0.146 m, paired difference [0.017, 0.248] m."""
    assert small["feedback_error_m"] > small["fixed_model_error_m"]
    assert small["difference_ci_m"][0] > 0
    assert small["targets"]["feedback_le_half_fixed"] is False
    assert small["targets"]["feedback_le_half_untuned_fixed"] is True       # only against the untuned baseline
    lo, hi = small["fixed_model_error_ci_m"]
    assert lo <= small["fixed_model_error_m"] <= hi
    md = ir_feedback_pf.report(json.loads(dumps_strict(small)), tmp_path)
    assert md.startswith("## ir-feedback-pf")
    assert "is **not met** against the tuned baseline" in md and "feedback is worse than the tuned fixed model" in md
    assert "dissertation's feedback PF (Eqs. 5-7" in md and "fixed linear model, tuned" in md
    assert small["selection"]["command"] in md
    assert (tmp_path / "ir_feedback_pf_coefficient.png").exists()


def test_filter_seeds_spread_and_stream_independence():
    def run(**kw):
        cfg = dict(seed=2, tuning_runs=3, runs=3, filter_seeds=2, velocity_stds=(1.0,), walks=0, data_seeds=1) | kw
        return ir_feedback_pf.run(ir_feedback_pf.Config(**cfg), progress=False)

    a, b = run(coefficients=(0.6,)), run(coefficients=(0.2, 0.6, 1.0))
    assert a["selection"]["coefficient"]["mean_error_m"][0] == b["selection"]["coefficient"]["mean_error_m"][1]
    assert a["fixed_model_error_m"] == b["fixed_model_error_m"]
    sp = a["fixed_model_seed_spread_m"]
    assert sp["n"] == 2 and sp["min"] < sp["max"]                          # the filter seeds differ
    assert sp["mean"] == pytest.approx(a["fixed_model_error_m"])
    assert run(coefficients=(0.6,), particles=50)["feedback_error_m"] != a["feedback_error_m"]


def test_array_walks_on_the_geometric_simulator():
    r = ir_feedback_pf.run(ir_feedback_pf.Config(seed=0, coefficients=(0.6,), velocity_stds=(1.0,), runs=1,
                                                 tuning_runs=1, filter_seeds=1, walks=6, source="geometric",
                                                 data_seeds=1),
                           progress=False)
    pb = r["pybullet"]
    assert pb["source"] == "geometric" and pb["walks_simulated"] == 6
    assert pb["runs"] + pb["walks_skipped"] == 3                      # the test half
    assert pb["coefficient"] == 0.6 and pb["velocity_std_mps"] == 1.0   # the values selected on synthetic runs
    json.loads(dumps_strict(r))


def test_data_seeds_repeat_tuning_and_test_on_independent_sets(tmp_path):
    cfg = dict(seed=5, tuning_runs=4, runs=4, filter_seeds=2, coefficients=(0.2, 0.6), velocity_stds=(0.5, 2.0),
               walks=0, data_seeds=1)
    one = ir_feedback_pf.run(ir_feedback_pf.Config(**cfg), progress=False)
    r = ir_feedback_pf.run(ir_feedback_pf.Config(**(cfg | {"data_seeds": 3})), progress=False)
    block = r["data_seeds"]
    assert block["seeds"] == [5, 6, 7] and [d["tuning_seed"] for d in block["per_seed"]] == [1005, 1006, 1007]
    first = block["per_seed"][0]
    assert first["fixed_model_error_m"] == one["fixed_model_error_m"] == r["fixed_model_error_m"]
    assert first["feedback_error_m"] == one["feedback_error_m"]
    assert len({d["fixed_model_error_m"] for d in block["per_seed"]}) == 3          # independent data sets
    met = [d["feedback_le_half_fixed"] for d in block["per_seed"]]
    assert block["target_met_seeds"] == sum(met)
    assert block["ratio_feedback_to_fixed_spread"]["n"] == 3
    assert "--seed 6 --tuning-seed 1006" in block["per_seed"][1]["select_command"]
    md = ir_feedback_pf.report(json.loads(dumps_strict(r)), tmp_path)
    assert "**Over 3 data seeds**" in md
