"""The common sensor interface: rig files, IR logs, the voltage law, datasets."""

import json
import math

import numpy as np
import pytest

from sensors import GroundTruth, ImageTruth, InputError, IRReading, Pose, Rig
from sensors.atomic import atomic_dir
from sensors.formats.dataset import Dataset, DatasetContents, write_dataset_files
from sensors.formats.irlog import format_ir_csv, read_ir_csv
from sensors.sharp import range_to_voltage_v, voltage_to_range_m
from sensors.source import Source, iter_records


def test_voltage_law_round_trip():
    r = np.linspace(1.0, 5.5, 50)
    v = range_to_voltage_v(r)
    np.testing.assert_allclose(voltage_to_range_m(v), r, rtol=1e-12)
    # the datasheet's anchor points: about 2.5 V at 1 m and 1.4 V at 5.5 m
    assert 2.4 < range_to_voltage_v(1.0) < 2.7
    assert 1.3 < range_to_voltage_v(5.5) < 1.45
    assert np.all(np.diff(v) < 0), "voltage falls with distance"
    assert voltage_to_range_m(1.0) == math.inf


def test_eq1_in_centimetres():
    # Eq. (1) as printed: distance = (24.41 v + 81.24) / (v - 1.155), cm
    v = 2.0
    assert voltage_to_range_m(v) == pytest.approx((24.41 * v + 81.24) / (v - 1.155) / 100)


def test_pose_round_trip():
    p = Pose.from_yaw((1.0, 2.0, 0.5), math.radians(30))
    pts = np.array([[0.0, 1.0, 0.0], [2.0, -1.0, 3.0]])
    np.testing.assert_allclose(p.inverse().apply(p.apply(pts)), pts, atol=1e-12)
    assert p.yaw_rad == pytest.approx(math.radians(30))


def test_shipped_rigs_load(repo):
    rig = Rig.load(repo / "scenarios/rigs/sec2_3.toml")
    assert rig.ir_names == ("ir_left", "ir_middle", "ir_right")
    xs = [s.position_m[0] for s in rig.ir_sensor]
    np.testing.assert_allclose(np.diff(xs), 0.1524)  # 0.5 ft apart
    assert rig.ir_sensor[0].position_m[2] == pytest.approx(2.42 * 0.3048, abs=1e-3)
    rig4 = Rig.load(repo / "scenarios/rigs/sec2_4.toml")
    assert len(rig4.ir_sensor) == 10
    assert np.min(np.diff([s.position_m[0] for s in rig4.ir_sensor])) > 0.15
    rig5 = Rig.load(repo / "scenarios/rigs/sec2_5.toml")
    yaws = sorted(s.yaw_deg for s in rig5.ir_sensor)
    assert yaws == [-70.0, 0.0, 0.0, 0.0, 70.0]
    assert rig5.camera[0].position_m[2] - rig5.ir_sensor[0].position_m[2] == pytest.approx(0.42)


def test_sensor_direction_convention():
    rig = Rig.from_dict({"ir_sensor": [{"name": "a", "position_m": [0, 0, 0], "yaw_deg": 90}]})
    # yaw 90 turns the beam from +y counter-clockwise, i.e. to -x (the left)
    np.testing.assert_allclose(rig.ir("a").direction, (-1.0, 0.0, 0.0), atol=1e-12)


@pytest.mark.parametrize(
    "text, field, expected",
    [
        ('[[ir_sensor]]\nname = "a"\nposition_m = [0, 0]\n', "ir_sensor[0].position_m", "too few items"),
        ('[[ir_sensor]]\nname = "a"\nposition_m = [0, 0, 0]\ncolour = 1\n', "ir_sensor[0].colour", "unknown key"),
        ('[ir_model]\nmin_range_m = 6.0\n[[ir_sensor]]\nname = "a"\nposition_m = [0, 0, 0]\n', "ir_model", "must be below"),
        ('[[ir_sensor]]\nname = "a"\nposition_m = [0, 0, 0]\n[[ir_sensor]]\nname = "a"\nposition_m = [1, 0, 0]\n', "(top level)", "used twice"),
        ('[[ir_sensor]]\nname = "a"\nposition_m = [0, 0, 0]\nyaw_deg = "left"\n', "ir_sensor[0].yaw_deg", "number"),
        ('name = "x"\n', None, "no sensor"),
        ('[[ir_sensor]\n', None, "not valid TOML"),
    ],
)
def test_bad_rig_files(tmp_path, text, field, expected):
    path = tmp_path / "rig.toml"
    path.write_text(text)
    with pytest.raises(InputError) as err:
        Rig.load(path)
    msg = str(err.value)
    assert "\n" not in msg and str(path) in msg and expected in msg
    if field:
        assert field in msg


@pytest.fixture
def rig3():
    return Rig.from_dict({"ir_sensor": [{"name": n, "position_m": [i * 0.15, 0, 0.7]} for i, n in enumerate("abc")]})


def test_ir_log_round_trip_and_voltage_only(tmp_path, rig3):
    rs = [IRReading(0.1 * k, "abc"[k % 3], 1.5 + 0.01 * k, range_to_voltage_v(1.5 + 0.01 * k)) for k in range(30)]
    p = tmp_path / "log.csv"
    p.write_text(format_ir_csv(rs))
    log = read_ir_csv(p, rig3)
    assert list(log.readings()) == rs
    # a voltage-only log is converted with Eq. (1)
    p2 = tmp_path / "volts.csv"
    p2.write_text("t,sensor,voltage_v\n0.0,a,2.0\n0.1,b,1.6\n")
    log2 = read_ir_csv(p2, rig3)
    np.testing.assert_allclose(log2.range_m, voltage_to_range_m(np.array([2.0, 1.6])))


@pytest.mark.parametrize(
    "text, expected",
    [
        ("t,sensor\n0,a\n", "needs a 'range_m' or a 'voltage_v' column"),
        ("sensor,range_m\na,1.0\n", "missing column 't'"),
        ("t,sensor,range_m\n0,a,1.0\n0.1,zz,1.0\n", "line 3: sensor: unknown sensor 'zz'"),
        ("t,sensor,range_m\n0,a,nan\n", "line 2: range_m: expected a finite number"),
        ("t,sensor,range_m\n0,a,-1.0\n", "line 2: range_m: expected a range >= 0"),
        ("t,sensor,range_m\n0.2,a,1.0\n1e300,b,1.0\n", "line 3: t: expected a time of at most 1e+11 s"),
        ("t,sensor,range_m\n0,a,far\n", "line 2: range_m: expected a number"),
        ("", "empty file"),
    ],
)
def test_bad_ir_logs(tmp_path, rig3, text, expected):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(InputError) as err:
        read_ir_csv(p, rig3)
    assert expected in str(err.value) and str(p) in str(err.value)


def _contents(rig):
    ir = [IRReading(0.1 * k, "abc"[k % 3], 2.0 + 0.001 * k, 1.8) for k in range(9)]
    truth = [
        GroundTruth(0.1 * k, "p1", "person", (0.1 * k, 2.0, 0.0), 0.0, (1.0, 0.0, 0.0), (0.26, 0.46, 1.75),
                    position_rig_m=(0.1 * k, 2.0, 0.0), bbox_min_m=(0, 1.8, 0), bbox_max_m=(0.5, 2.2, 1.75),
                    image=ImageTruth(visible_fraction=0.5) if k == 2 else None,
                    extra={"note": "user key"} if k == 1 else {})
        for k in range(3)
    ]
    return DatasetContents(rig=rig, seed=7, scenario_text="x = 1\n", scenario={"x": 1}, ir=ir, truth=truth)


def test_dataset_round_trip_and_source(tmp_path, rig3):
    contents = _contents(rig3)
    with atomic_dir(tmp_path / "ds") as d:
        write_dataset_files(d, contents)
    ds = Dataset(tmp_path / "ds")
    assert isinstance(ds, Source)
    assert ds.rig == rig3 and ds.seed == 7
    assert ds.ir_readings() == contents.ir
    assert ds.ground_truth() == contents.truth
    assert ds.ground_truth()[2].image == ImageTruth(visible_fraction=0.5) and ds.ground_truth()[2].extra == {}
    assert ds.ground_truth()[1].extra == {"note": "user key"} and ds.ground_truth()[1].image is None
    recs = list(iter_records(ds))
    assert len(recs) == len(contents.ir) + len(contents.truth)
    assert [r.t for r in recs] == sorted(r.t for r in recs)
    manifest = json.loads((tmp_path / "ds" / "manifest.json").read_text())
    assert manifest["rig"]["ir_sensor"][0]["name"] == "a" and manifest["counts"]["ir"] == 9


def test_failed_write_leaves_nothing(tmp_path, rig3):
    target = tmp_path / "ds"
    with pytest.raises(RuntimeError):
        with atomic_dir(target) as d:
            write_dataset_files(d, _contents(rig3))
            raise RuntimeError("interrupted")
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []


def test_overwrite_keeps_old_until_complete(tmp_path, rig3):
    target = tmp_path / "ds"
    with atomic_dir(target) as d:
        write_dataset_files(d, _contents(rig3))
    before = (target / "ir.csv").read_bytes()
    with pytest.raises(FileExistsError):
        with atomic_dir(target):
            pass
    with pytest.raises(RuntimeError):
        with atomic_dir(target, overwrite=True) as d:
            (d / "ir.csv").write_text("half")
            raise RuntimeError
    assert (target / "ir.csv").read_bytes() == before


def test_incomplete_dataset_is_refused(tmp_path):
    (tmp_path / "half").mkdir()
    (tmp_path / "half" / "ir.csv").write_text("t,sensor,range_m\n")
    with pytest.raises(InputError, match="manifest.json is missing"):
        Dataset(tmp_path / "half")


def test_atomic_outputs_get_ordinary_permissions(tmp_path):
    import os
    import stat

    from sensors.atomic import atomic_write_text

    mask = os.umask(0o022)
    try:
        atomic_write_text(tmp_path / "a.json", "{}")
        with atomic_dir(tmp_path / "d") as d:
            (d / "x").write_text("1")
    finally:
        os.umask(mask)
    assert stat.S_IMODE((tmp_path / "a.json").stat().st_mode) == 0o644
    assert stat.S_IMODE((tmp_path / "d").stat().st_mode) == 0o755
