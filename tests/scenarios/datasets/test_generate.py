"""`depthfusion generate`: determinism, round trip, and nothing half-written."""

import json

import pytest

from tests.conftest import run_cli
from scenarios.datasets.loader import load_scenario
from sensors.formats.dataset import Dataset


def _manifest_without_stamp(path):
    m = json.loads((path / "manifest.json").read_text())
    assert m.pop("created_utc")
    return m


def test_same_seed_gives_identical_files(tmp_path, repo, capsys):
    scn = repo / "scenarios/ir/diagonal_left_to_right.toml"
    for name in ("a", "b"):
        status, out, _ = run_cli(["generate", scn, "--out", tmp_path / name, "--seed", 5, "--quiet"], capsys)
        assert status == 0 and "wrote" in out
    for f in ("ir.csv", "groundtruth.csv"):
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes()
    assert _manifest_without_stamp(tmp_path / "a") == _manifest_without_stamp(tmp_path / "b")
    run_cli(["generate", scn, "--out", tmp_path / "c", "--seed", 6, "--quiet"], capsys)
    assert (tmp_path / "a" / "ir.csv").read_bytes() != (tmp_path / "c" / "ir.csv").read_bytes()


def test_dataset_replays_the_simulation(tmp_path, repo, capsys):
    from sim.indoor.simulation import run_scenario

    scn = repo / "scenarios/ir/towards.toml"
    run_cli(["generate", scn, "--out", tmp_path / "ds", "--seed", 2, "--quiet"], capsys)
    ds = Dataset(tmp_path / "ds")
    loaded = load_scenario(scn)
    ir, truth = run_scenario(loaded.scenario, loaded.rig, 2)
    assert ds.ir_readings() == ir
    assert [(g.t, g.object_id, g.position_m) for g in ds.ground_truth()] == [(g.t, g.object_id, g.position_m) for g in truth]
    assert ds.manifest["seed"] == 2 and ds.manifest["scenario_text"] == loaded.text
    assert ds.rig == loaded.rig
    # ten seconds of 10 Hz readings from three sensors
    assert len(ir) == 3 * 100


def test_existing_output_is_not_clobbered(tmp_path, repo, capsys):
    scn = repo / "scenarios/ir/stationary.toml"
    out = tmp_path / "ds"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    status, _, err = run_cli(["generate", scn, "--out", out, "--quiet"], capsys)
    assert status == 2 and "already exists" in err
    assert (out / "keep.txt").read_text() == "mine"


def test_interrupted_run_leaves_nothing(tmp_path, repo, monkeypatch):
    import scenarios.datasets.generate as gen
    import sensors.formats.dataset as dataset

    def broken(directory, contents):
        (directory / "ir.csv").write_text("partial")
        raise KeyboardInterrupt

    monkeypatch.setattr(gen, "write_dataset_files", broken)
    with pytest.raises(KeyboardInterrupt):
        gen.generate(repo / "scenarios/ir/stationary.toml", tmp_path / "ds")
    assert list(tmp_path.iterdir()) == []
    assert dataset.write_dataset_files is not broken


def test_manifest_records_the_simulator_source_and_caches_check_it(tmp_path, repo, capsys):
    from scenarios.experiments.xz_occlusion.data import manifest_matches as _manifest_matches
    from sim import source_fingerprint

    run_cli(["generate", repo / "scenarios/ir/stationary.toml", "--out", tmp_path / "ds", "--quiet"], capsys)
    m = json.loads((tmp_path / "ds" / "manifest.json").read_text())
    assert m["generator"]["sim_source_sha256"] == source_fingerprint()
    # a cached RGB-D dataset is reused only if made by the same simulator code
    fake = tmp_path / "cached"
    fake.mkdir()
    good = {"scenario_text": "x", "seed": 1, "streams": {"rgbd": {"kinect": {}}}, "generator": {"sim_source_sha256": source_fingerprint()}}
    (fake / "manifest.json").write_text(json.dumps(good))
    assert _manifest_matches(fake, "x", 1)
    (fake / "manifest.json").write_text(json.dumps({**good, "generator": {"sim_source_sha256": "0" * 64}}))
    assert not _manifest_matches(fake, "x", 1)


def test_an_indoor_rgb_camera_is_rendered_with_the_ir(tmp_path, repo, capsys):
    scn = tmp_path / "s25.toml"
    scn.write_text('[scenario]\nname = "s25"\nduration_s = 0.2\nrig = "%s"\n[room]\nx_min_m = -3.0\n'
                   'x_max_m = 3.0\ny_max_m = 5.0\n' % (repo / "scenarios/rigs/sec2_5.toml").as_posix())
    status, out, err = run_cli(["generate", scn, "--out", tmp_path / "ds", "--quiet"], capsys)
    assert status == 0 and "warning" not in err
    ds = Dataset(tmp_path / "ds")
    assert ds.ir_readings() and ds.camera_sensors() == ["c920"]
    assert [f.image.shape for f in ds.camera_frames("c920")] == [(480, 640, 3)] * 6


@pytest.mark.parametrize("sig", ["SIGKILL", "SIGTERM"])
def test_a_killed_generate_leaves_nothing_visible_and_the_next_run_cleans_up(tmp_path, sig):
    """Killed in the middle of rendering: no dataset appears; SIGTERM cleans up at once like Ctrl-C
    (exit 130), and after SIGKILL the next run of the same output removes the dead run's partial
    directory and writes a whole dataset."""
    import signal
    import subprocess
    import sys
    import time

    from tests.conftest import REPO
    from tests.scenarios.experiments.test_ir_camera_fusion import SCENARIO

    scen = tmp_path / "tiny.toml"
    scen.write_text(SCENARIO.replace("duration_s = 3.0", "duration_s = 6.0"))
    out = tmp_path / "ds"
    cmd = [sys.executable, "-c", "import sys; from scenarios.cli import main; sys.exit(main(sys.argv[1:]))",
           "generate", str(scen), "--out", str(out), "--quiet", "--workers", "1"]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    partial = []
    while proc.poll() is None and time.monotonic() < deadline:
        partial = [p for p in tmp_path.glob(".ds.partial-*") if any(p.rglob("*.png"))]
        if partial:
            break
        time.sleep(0.02)
    assert proc.poll() is None, "generate finished before it could be killed"
    proc.send_signal(getattr(signal, sig))
    proc.wait()
    assert not out.exists() and partial
    if sig == "SIGTERM":
        assert proc.returncode == 130 and not partial[0].exists()
        return
    assert partial[0].exists()
    again = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=120)
    assert again.returncode == 0, again.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ds", "tiny.toml"]
    assert (out / "manifest.json").is_file()
