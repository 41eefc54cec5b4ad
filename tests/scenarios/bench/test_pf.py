"""The particle-filter benchmarks run at reduced size and report what they measured."""

import numpy as np


def test_core_vs_numpy_and_batched_report_ratios_and_sane_errors():
    from scenarios.bench.pf import BENCHMARKS

    core = BENCHMARKS["pf_core_vs_numpy"](n_steps=60, repeats=1)
    assert core["ratio"] == core["value"] > 0
    assert np.isclose(core["ratio"], core["core_steps_per_s"] / core["numpy_steps_per_s"])
    # the same problem: both filters track to within the 5 cm measurement noise
    assert core["core_error_m"] < 0.05 and core["numpy_error_m"] < 0.05
    assert core["draws_share_of_core"] > 0
    batch = BENCHMARKS["pf_batched_speedup"](n_steps=30, n_filters=4, repeats=1)
    assert batch["value"] > 0 and batch["meets_target"] == (batch["value"] >= 10)
    assert batch["batched_error_m"] < 0.05 and batch["sequential_error_m"] < 0.05
    # the draws' bound and share come from the same timings as the speed-up (bound / speed-up = 1 / share)
    assert batch["draws_share_of_batched"] > 0
    assert np.isclose(batch["speedup_bound_from_draws"] / batch["value"], 1 / batch["draws_share_of_batched"])
