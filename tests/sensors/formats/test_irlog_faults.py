"""IR log timing faults: out-of-order rows, repeated rows (exact and conflicting) and gaps are repaired
deterministically and reported, by the reader and by ``ir classify`` (warnings on stderr, ``faults`` in JSON)."""

from __future__ import annotations

import json

import numpy as np

from scenarios.cli import main
from scenarios.experiments.ir_direction.data import RIG_PATH
from sensors.formats.irlog import read_ir_csv_checked

HEADER = "t,sensor,voltage_v,range_m\n"


def _log(rows) -> str:
    return HEADER + "".join(f"{t!r},{s},,{r}\n" for t, s, r in rows)


def _steady(t0, t1, r=2.0):
    return [(round(0.1 * i, 3), s, r) for i in range(int(t0 * 10), int(t1 * 10)) for s in ("ir_left", "ir_right")]


def test_out_of_order_rows_are_sorted_and_reported(tmp_path):
    rows = _steady(0, 2)
    rows[10], rows[14] = rows[14], rows[10]
    (tmp_path / "a.csv").write_text(_log(rows))
    log, faults = read_ir_csv_checked(tmp_path / "a.csv")
    assert np.all(np.diff(log.t) >= 0) and len(log) == len(rows)
    # the rows found earlier than a row above them (the 0.7 s row moved up): 0.5 (right), 0.6, 0.6, 0.5 (left)
    assert faults.out_of_order == [0.5, 0.6, 0.6, 0.5] and not faults.conflicts and not faults.gaps


def test_repeated_rows_keep_the_first_and_conflicts_are_told_apart(tmp_path):
    rows = _steady(0, 2)
    rows.insert(6, rows[5])                          # exact repeat
    rows.insert(9, (rows[8][0], rows[8][1], 3.5))    # same time and sensor, another range
    (tmp_path / "a.csv").write_text(_log(rows))
    log, faults = read_ir_csv_checked(tmp_path / "a.csv")
    assert len(log) == len(rows) - 2
    assert faults.duplicates == [rows[5][:2]] and faults.conflicts == [rows[8][:2]]
    assert 3.5 not in log.range_m.tolist()          # the first row wins, deterministically


def test_gaps_are_found_per_sensor_and_merged(tmp_path):
    rows = _steady(0, 3) + _steady(5, 8)
    (tmp_path / "a.csv").write_text(_log(rows))
    _, faults = read_ir_csv_checked(tmp_path / "a.csv")
    assert faults.gaps == [(2.9, 5.0, ("ir_left", "ir_right"))]


def test_classify_warns_and_reports_faults_in_json(tmp_path, capsys):
    rows = _steady(0, 3) + _steady(5, 8)
    rows.insert(3, (rows[2][0], rows[2][1], 4.0))
    rows[20], rows[24] = rows[24], rows[20]
    path = tmp_path / "a.csv"
    path.write_text(_log(rows))
    assert main(["ir", "classify", str(path), "--rig", str(RIG_PATH), "--json"]) == 0
    cap = capsys.readouterr()
    doc = json.loads(cap.out)
    f = doc["faults"]
    assert f["gaps"]["count"] == 1 and f["gaps"]["spans"][0]["t_start"] == 2.9
    assert f["conflicts"]["count"] == 1 and f["out_of_order"]["count"] == 3
    warnings = cap.err.strip().splitlines()
    assert len(warnings) == 3 and all(w.startswith(f"depthfusion: warning: {path}: ") for w in warnings)
    assert "2.9-5 s" in cap.err and "out of time order" in cap.err
    # a clean log: no warnings, zero counts
    path.write_text(_log(_steady(0, 3)))
    assert main(["ir", "classify", str(path), "--rig", str(RIG_PATH), "--json"]) == 0
    cap = capsys.readouterr()
    assert cap.err == "" and all(v["count"] == 0 for v in json.loads(cap.out)["faults"].values())
