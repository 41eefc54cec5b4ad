"""Fuzzing ``ir classify``: mutated IR logs and hostile flag values."""

from __future__ import annotations

import csv
import io

from hypothesis import given
from hypothesis import strategies as st

from tests.fuzz.conftest import IR_RIG, _ir_log_text, mutated_copy
from tests.fuzz.harness import check, run_bounded
from tests.fuzz.mutate import BAD_NUMBERS, csv_mutation

ROWS = list(csv.reader(io.StringIO(_ir_log_text())))


@given(m=csv_mutation(ROWS, strict_columns=("t", "range_m")))
def test_ir_classify_on_mutated_logs(ir_log, capsys, m):
    with mutated_copy(ir_log, "log.csv", m) as d:
        out = run_bounded(["ir", "classify", d / "log.csv", "--rig", IR_RIG, "--json", "--events"], capsys)
        check(out, f"ir log: {m.label}", m.invalid)


@given(flag=st.sampled_from(["--window", "--hop", "--learn-background"]), value=st.sampled_from(BAD_NUMBERS))
def test_ir_classify_flags(ir_log, capsys, flag, value):
    out = run_bounded(["ir", "classify", ir_log / "log.csv", "--rig", IR_RIG, "--json", f"{flag}={value}"], capsys)
    check(out, f"{flag} {value[:12]}")
