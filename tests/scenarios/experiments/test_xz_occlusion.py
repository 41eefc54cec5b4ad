import json

import pytest

from scenarios.experiments import experiments


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    mod = experiments()["xz-occlusion"]
    root = tmp_path_factory.mktemp("xzdata")
    args = mod.Config(seed=0, scenarios=["fig21_short_full"], trackers=["xz", "xy_color_pf", "opencv_mil"],
                      datasets=root, workers=1, frames=12, tracker_seeds=[0], heldout=0)
    return mod, args, mod.run(args, progress=False), root


def test_registered():
    mod = experiments()["xz-occlusion"]
    assert mod.NAME == "xz-occlusion" and mod.ORDER == 50


def test_json_layout(result):
    mod, args, res, root = result
    json.dumps(res)                                       # JSON-able
    sc = res["scenarios"]["fig21_short_full"]
    assert set(sc) == {"xz", "xy_color_pf", "opencv_mil"}
    for r in sc.values():
        assert {"success", "precision", "rmse_m", "switches"} <= set(r)
        assert 0.0 <= r["success"] <= 1.0 and r["frames"] == 11
    assert sc["xz"]["success"] >= 0.9                     # the first frames are easy: the target is in plain view


def test_dataset_cached_and_reused(result):
    mod, args, res, root = result
    ds = root / "fig21_short_full-seed0-f12"
    assert (ds / "manifest.json").exists()
    before = (ds / "manifest.json").stat().st_mtime_ns
    from scenarios.datasets.rgbd import shipped_xz_scenarios

    path = [p for p in shipped_xz_scenarios() if p.stem == "fig21_short_full"][0]
    assert mod.dataset_for(path, 0, root, 1, frames=12) == ds
    assert (ds / "manifest.json").stat().st_mtime_ns == before


def test_report(result, tmp_path):
    mod, args, res, root = result
    md = mod.report(res, tmp_path)
    assert md.startswith("## xz-occlusion")
    assert "fig21_short_full" in md and "Fig. 21" in md
    assert (tmp_path / "xz_strip_fig21_short_full.png").exists()
    assert (tmp_path / "xz_errors_fig21_short_full.png").exists()
    assert "fig21_short_full" in mod.summary(res)


def test_unknown_scenario_is_input_error(tmp_path):
    from sensors.errors import InputError

    mod = experiments()["xz-occlusion"]
    args = mod.Config(seed=0, scenarios=["nope"], trackers=["xz"], datasets=tmp_path, workers=1, frames=5,
                      heldout=0)
    with pytest.raises(InputError):
        mod.run(args, progress=False)


def test_track_ptb_roundtrip(tmp_path):
    """The x-z tracker runs on a sequence in the Princeton layout (written by sensors.formats.ptb)."""
    import numpy as np

    from sim.synthetic.xz_scene import occlusion_sequence
    from sensors.formats.ptb import write_ptb

    mod = experiments()["xz-occlusion"]
    frames, truth = occlusion_sequence(20, rng=np.random.default_rng(0))
    boxes = [t[0].image.box_xyxy if t[0].image.visible_fraction >= 0.1 else None for t in truth]
    seq = write_ptb(tmp_path / "synth", frames, boxes)
    res = mod.track_ptb(seq, "xz")
    assert res["frames"] == 19 and len(res["boxes"]) == 19
    assert res["success"] >= 0.9


def test_track_command_on_a_ptb_sequence(tmp_path, capsys):
    """`depthfusion track SEQ` runs the x-z tracker on a Princeton-layout sequence; bad input exits 2."""
    import json

    import numpy as np

    from sim.synthetic.xz_scene import occlusion_sequence
    from tests.conftest import run_cli
    from sensors.formats.ptb import write_ptb

    frames, truth = occlusion_sequence(12, rng=np.random.default_rng(1))
    boxes = [t[0].image.box_xyxy if t[0].image.visible_fraction >= 0.1 else None for t in truth]
    seq = write_ptb(tmp_path / "synth", frames, boxes)
    status, out, _ = run_cli(["track", seq, "--json"], capsys)
    res = json.loads(out)
    assert status == 0 and res["frames"] == 11 and res["success"] >= 0.9
    assert res["init_frame"] == 0 and res["init_box"] == pytest.approx(boxes[0], abs=0.5)
    assert res["init_visible_fraction"] is None  # a Princeton sequence does not say
    status, out, _ = run_cli(["track", seq], capsys)
    assert status == 0 and "success" in out.splitlines()[-1]
    status, _, err = run_cli(["track", tmp_path / "missing"], capsys)
    assert status == 2 and "missing" in err and "Traceback" not in err
