"""Declarative ablations: one experiment over a grid of its options and several seeds, here or on Dask.

* :mod:`scenarios.sweep.spec` -- the sweep file and its validation against the experiment's ``Config``;
* :mod:`scenarios.sweep.execute` -- the tasks and where they run;
* :mod:`scenarios.sweep.outputs` -- ``results.csv``, ``summary.csv``, ``sweep.json`` and plots;
* :mod:`scenarios.sweep.journal` -- finished tasks saved as they finish, so an interrupted sweep resumes.
"""

from scenarios.sweep.execute import CONNECT_TIMEOUT, SweepResult, extract, run_sweep, run_task
from scenarios.sweep.journal import Journal, journal_dir
from scenarios.sweep.outputs import (
    plot_metric,
    plot_name,
    results_csv,
    summarise,
    summary_csv,
    summary_text,
    write_outputs,
)
from scenarios.sweep.spec import Sweep, load_sweep, make_config, resolved_options

__all__ = ["CONNECT_TIMEOUT", "Journal", "Sweep", "SweepResult", "extract", "journal_dir", "load_sweep", "make_config", "plot_metric",
           "plot_name", "resolved_options", "results_csv", "run_sweep", "run_task", "summarise", "summary_csv",
           "summary_text", "write_outputs"]
