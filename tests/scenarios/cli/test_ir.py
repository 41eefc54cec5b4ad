"""`depthfusion ir classify` / `ir train` on simulated logs, and bad logs."""

from __future__ import annotations

import json

import pytest

from algorithms.classification.ir_direction import LABELS
from scenarios import DATA_DIR
from scenarios.cli import main
from scenarios.experiments.ir_direction.data import ARRAY_CENTRE_X_M, RIG_PATH, WALL_Y_M, load_rig
from sensors.formats.irlog import format_ir_csv

RIG = str(RIG_PATH)


@pytest.fixture(scope="module")
def walk_log(tmp_path_factory):
    """A simulated left-to-right walk at 2 m, crossing the array at t = 4 s."""
    from sim.indoor.config import IndoorScenario, Person, Room, ScenarioMeta, Straight
    from sim.indoor.simulation import run_scenario

    speed = 1.0
    scenario = IndoorScenario(
        scenario=ScenarioMeta(name="l2r", duration_s=8.0, label="left_to_right"),
        room=Room(x_min_m=-3.0, x_max_m=3.6, y_min_m=-1.0, y_max_m=WALL_Y_M),
        person=[Person(id="p1", trajectory=Straight(kind="straight", start_m=(ARRAY_CENTRE_X_M - 1.2, 2.0),
                                                    heading_deg=0.0, speed_mps=speed, distance_m=2.4,
                                                    start_time_s=4.0 - 1.2 / speed))],
    )
    readings, _ = run_scenario(scenario, load_rig(), seed=3)
    path = tmp_path_factory.mktemp("log") / "walk.csv"
    path.write_text(format_ir_csv(readings))
    return path


def _classify_json(capsys, *argv):
    assert main(["ir", "classify", *argv, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    return doc["events" if "--events" in argv else "clusters"]


def test_classify_labels_the_walk(walk_log, capsys):
    rows = _classify_json(capsys, str(walk_log), "--rig", RIG)
    assert rows, "no cluster found"
    for r in rows:
        assert {"t_start", "t_end", "range_m", "lateral_m", "label"} <= set(r)
    crossing = [r for r in rows if r["t_start"] <= 4.3 and r["t_end"] >= 3.7]
    assert crossing
    labels = [r["label"] for r in crossing]
    assert max(set(labels), key=labels.count) == "left_to_right"
    assert all(1.7 < r["range_m"] < 2.1 for r in crossing)
    assert all(0.1 < r["lateral_m"] < 0.5 for r in crossing)


def test_classify_table_and_hop(walk_log, capsys):
    assert main(["ir", "classify", str(walk_log), "--rig", RIG, "--hop", "0.25"]) == 0
    out = capsys.readouterr().out
    assert "left_to_right" in out and "t_start" in out


def test_classify_with_a_learned_background(walk_log, capsys):
    # the first 2 s show only the wall: learn it, then the crossing is still found and labelled
    rows = _classify_json(capsys, str(walk_log), "--rig", RIG, "--learn-background", "2")
    crossing = [r for r in rows if r["t_start"] <= 4.3 and r["t_end"] >= 3.7]
    assert crossing and all(r["range_m"] < 3.0 for r in rows)
    labels = [r["label"] for r in crossing]
    assert max(set(labels), key=labels.count) == "left_to_right"


@pytest.fixture(scope="module")
def r2l_dataset(tmp_path_factory):
    """scenarios/ir/right_to_left.toml simulated at its own seed, as `depthfusion generate` writes it."""
    from scenarios.datasets.generate import generate

    return generate(DATA_DIR / "ir" / "right_to_left.toml", tmp_path_factory.mktemp("r2l") / "r2l", progress=False)


def test_classify_events_gives_one_answer_for_the_crossing(r2l_dataset, capsys):
    log = str(r2l_dataset / "ir.csv")
    windows = _classify_json(capsys, log, "--rig", RIG)
    assert len(windows) >= 2                       # several windows see the crossing
    for method in ("refit", "vote"):
        events = _classify_json(capsys, log, "--rig", RIG, "--events", "--event-label", method)
        assert len(events) == 1, events
        e = events[0]
        assert {"t_start", "t_end", "range_m", "lateral_m", "label", "n_readings"} <= set(e)
        assert e["label"] == "right_to_left"
        assert 1.8 < e["range_m"] < 2.4 and 0.15 < e["lateral_m"] < 0.46
        # it spans the windows' clusters and counts every reading once
        assert e["t_start"] == min(r["t_start"] for r in windows) and e["t_end"] == max(r["t_end"] for r in windows)
        assert e["n_readings"] < sum(r["n_readings"] for r in windows)
    assert main(["ir", "classify", log, "--rig", RIG, "--events"]) == 0
    out = capsys.readouterr().out
    assert "1 event " in out and "right_to_left" in out and "t_start" in out


def test_classify_events_on_the_walk_log(walk_log, capsys):
    # one event for the crossing. Measured: the window vote says left_to_right, the refit says away -- a
    # spurious 1.40 m reading of ir_right at 3.50 s, 0.3 s before the body reaches the beams, joins the
    # event and tilts its refitted slopes (0.07, 0.65 m/s); the per-window pipeline pruned it in the
    # middle window but kept it in the first one.
    for method in ("refit", "vote"):
        events = _classify_json(capsys, str(walk_log), "--rig", RIG, "--events", "--event-label", method)
        crossing = [e for e in events if e["t_start"] <= 4.3 and e["t_end"] >= 3.7]
        assert len(crossing) == 1, crossing
        assert 1.7 < crossing[0]["range_m"] < 2.1
        if method == "vote":
            assert crossing[0]["label"] == "left_to_right"


@pytest.fixture(scope="module")
def trained_dir(tmp_path_factory):
    """``ir train --out DIR`` with a tiny data set (3 instances per class); (DIR, its JSON output)."""
    out = tmp_path_factory.mktemp("train") / "models"
    status, stdout = _run_main("ir", "train", "--out", str(out), "--per-class", "3", "--seed", "2", "--k", "3",
                               "--json")
    assert status == 0
    return out, json.loads(stdout)


def _run_main(*argv):
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        status = main(list(argv))
    return status, buf.getvalue()


def test_train_writes_the_model_into_the_directory(trained_dir):
    out, info = trained_dir
    model = out / "ir_direction_knn.json"
    assert model.is_file() and sorted(p.name for p in out.iterdir()) == ["ir_direction_knn.json"]
    assert info["model"] == str(model) and info["k"] == 3 and info["n_instances"] + info["n_missed"] == 21
    assert 0.0 <= info["training_accuracy"] <= 1.0
    d = json.loads(model.read_text())
    assert d["k"] == 3 and d["meta"]["seed"] == 2 and d["meta"]["per_class"] == 3


def test_train_then_classify_with_the_model(r2l_dataset, trained_dir, capsys):
    # the tiny model (3 walks per class, seed 2) still names the shipped right-to-left crossing, and its
    # stored pipeline parameters are the ones classify runs with
    model = trained_dir[0] / "ir_direction_knn.json"
    events = _classify_json(capsys, str(r2l_dataset / "ir.csv"), "--rig", RIG, "--model", str(model), "--events",
                            "--motion")
    assert len(events) == 1 and events[0]["label"] == "right_to_left"
    assert json.loads(model.read_text())["meta"]["pipeline"]["outlier_tol_m"] == 0.5


SHIPPED_SEEDS = (0, 1)
"""Noise seeds of the shipped-scenario test: the scenarios' own seed and the next one, fixed before looking.
Measured over seeds 0-9 with the shipped model: 69 of the 70 (scenario, seed) pairs right by
``--events --motion``; the one miss, left_to_right at seed 3, is the test below."""


@pytest.mark.parametrize("label", LABELS)
def test_classify_names_each_clean_shipped_scenario(label, tmp_path, capsys):
    from scenarios.datasets.generate import generate

    for seed in SHIPPED_SEEDS:
        out = generate(DATA_DIR / "ir" / f"{label}.toml", tmp_path / f"s{seed}", seed=seed, progress=False)
        events = _classify_json(capsys, str(out / "ir.csv"), "--rig", RIG, "--events", "--motion")
        assert len(events) == 1, (seed, events)
        assert events[0]["label"] == label, (seed, events)


def test_left_to_right_at_seed_3_is_tilted_by_one_spurious_reading(tmp_path, capsys):
    """The shipped left-to-right walk at noise seed 3 is classified `away`. Not a pipeline bug: the
    simulated sensor's spurious readings (1 %, by design) put a 1.40 m reading on ir_right at 3.502 s,
    0.3 s before the body reaches any beam (ground truth: its right edge is at x <= 0.004 m then, the
    right beam at x = 0.457 m). Eq. 3 lets a 2.44 m/s walker cover that range change in 0.4 s and the
    reading is 0.46 m off the event's robust y-t line -- inside the 0.5 m pruning tolerance -- so it
    joins the crossing and tilts its slopes to (0.07, 0.65) m/s. Without that one row the crossing is
    `left_to_right`."""
    from scenarios.datasets.generate import generate

    out = generate(DATA_DIR / "ir" / "left_to_right.toml", tmp_path / "s3", seed=3, progress=False)
    log = out / "ir.csv"
    rows = log.read_text().splitlines()
    spurious = [r for r in rows if r.startswith("3.502,ir_right,")]
    assert len(spurious) == 1 and abs(float(spurious[0].split(",")[3]) - 1.40) < 0.01
    with_it = _classify_json(capsys, str(log), "--rig", RIG, "--events", "--motion")
    assert len(with_it) == 1 and with_it[0]["t_start"] == pytest.approx(3.502)      # the event starts there
    clean = tmp_path / "without.csv"
    clean.write_text("\n".join(r for r in rows if r != spurious[0]) + "\n")
    without = _classify_json(capsys, str(clean), "--rig", RIG, "--events", "--motion")
    assert len(without) == 1 and without[0]["label"] == "left_to_right" and without[0]["t_start"] >= 3.8


def test_motion_needs_events(r2l_dataset, capsys):
    assert main(["ir", "classify", str(r2l_dataset / "ir.csv"), "--rig", RIG, "--motion"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--motion" in err


def test_train_npz_format_and_text_output(tmp_path, capsys):
    assert main(["ir", "train", "--out", str(tmp_path), "--format", "npz", "--per-class", "1", "--k", "1",
                 "--quiet"]) == 0
    out = capsys.readouterr().out
    assert (tmp_path / "ir_direction_knn.npz").is_file()
    assert out.startswith(f"wrote {tmp_path / 'ir_direction_knn.npz'}: kNN k=1")


def test_train_bad_arguments_exit_2(tmp_path, capsys):
    afile = tmp_path / "model.json"
    afile.write_text("{}")
    assert main(["ir", "train", "--out", str(afile), "--per-class", "1", "--k", "1"]) == 2
    assert "directory" in capsys.readouterr().err
    assert main(["ir", "train", "--out", str(tmp_path), "--per-class", "0"]) == 2
    assert "--per-class" in capsys.readouterr().err
    assert main(["ir", "train", "--out", str(tmp_path), "--per-class", "1", "--workers", "0"]) == 2
    assert "--workers" in capsys.readouterr().err
    assert afile.read_text() == "{}"


def test_train_help_shows_the_defaults(capsys):
    with pytest.raises(SystemExit):
        main(["ir", "train", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--out DIR" in text and "(default: 0)" in text and "(default: 40)" in text and "(default: json)" in text


def test_bad_model_file(walk_log, tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("[]")
    assert main(["ir", "classify", str(walk_log), "--rig", RIG, "--model", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "bad.json" in err and len(err.splitlines()) == 1


GOOD_HEADER = "t,sensor,voltage_v,range_m\n"
BAD_LOGS = {
    "missing_column": ("t,voltage_v,range_m\n0.0,,2.0\n", "sensor"),
    "unknown_sensor": (GOOD_HEADER + "0.0,ir_left,,2.0\n0.1,ir_nowhere,,2.0\n", "line 3"),
    "nan_range": (GOOD_HEADER + "0.0,ir_left,,2.0\n0.1,ir_left,,nan\n", "line 3"),
    "negative_range": (GOOD_HEADER + "0.0,ir_left,,-1.5\n", "line 2"),
    "huge_time": (GOOD_HEADER + "0.0,ir_left,,2.0\n1e300,ir_left,,2.0\n", "line 3: t"),
    "infinite_range": (GOOD_HEADER + "0.0,ir_left,,inf\n", "line 2: range_m"),
    "not_utf8": (GOOD_HEADER + "0.0,ir_left,,2.0\n0.1,ir_l\xe9ft,,2.0\n", "line 3, column 9"),
}


@pytest.mark.parametrize("case", sorted(BAD_LOGS))
def test_bad_logs_exit_2_with_one_line(case, tmp_path, capsys):
    text, where = BAD_LOGS[case]
    path = tmp_path / f"{case}.csv"
    path.write_bytes(text.encode("latin-1"))
    assert main(["ir", "classify", str(path), "--rig", RIG]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert str(path) in err and where in err


@pytest.mark.parametrize("flag,value", [("--window", "inf"), ("--hop", "nan"), ("--hop", "1e-9"),
                                        ("--learn-background", "inf")])
def test_unbounded_flags_exit_2_with_one_line(walk_log, capsys, flag, value):
    assert main(["ir", "classify", str(walk_log), "--rig", RIG, f"{flag}={value}"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and flag in err


def test_bad_window_and_rig(walk_log, tmp_path, capsys):
    assert main(["ir", "classify", str(walk_log), "--rig", RIG, "--window", "0"]) == 2
    assert "--window" in capsys.readouterr().err
    assert main(["ir", "classify", str(walk_log), "--rig", str(tmp_path / "none.toml")]) == 2
    assert "none.toml" in capsys.readouterr().err
