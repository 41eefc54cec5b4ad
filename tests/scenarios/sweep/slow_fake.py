"""``python -m tests.scenarios.sweep.slow_fake SWEEP.toml OUT PID_DIR``: ``depthfusion sweep`` on a fake
experiment whose tasks take 0.3 s and leave their worker's pid in PID_DIR -- for the kill tests."""

from __future__ import annotations

import os
import sys
import time
import types
from pathlib import Path

from scenarios.experiments.base import ExperimentConfig


class SlowConfig(ExperimentConfig):
    gain: float = 1.0


def _run(config, progress=True):
    import numpy as np

    (Path(os.environ["SLOW_FAKE_PIDS"]) / str(os.getpid())).touch()
    time.sleep(0.3)
    return {"value": config.gain * float(np.random.default_rng(config.seed).normal())}


SLOW = types.SimpleNamespace(NAME="slow", HELP="a slow fake experiment", ORDER=1, Config=SlowConfig, run=_run,
                             report=lambda result, outdir: "")

SWEEP = """\
[sweep]
experiment = "slow"
seeds = {start = 0, count = 6}
metrics = ["value"]
[grid]
gain = [1.0, 2.0, 3.0]
"""


def main(argv: list[str]) -> int:
    import scenarios.experiments as registry
    from scenarios import cli

    import multiprocessing

    import scenarios.parallel

    real = registry.experiments
    registry.experiments = lambda: {**real(), "slow": SLOW}
    # the fake experiment exists only in this process, so its workers must fork from it
    scenarios.parallel.mp_context = lambda: multiprocessing.get_context("fork")
    sweep_file, out, pids = argv
    os.environ["SLOW_FAKE_PIDS"] = pids
    return cli.main(["sweep", sweep_file, "--out", out, "--workers", "2", "--quiet"])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
