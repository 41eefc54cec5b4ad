"""The malformed inputs issue 12 lists for ``track``, ``export ptb`` and ``associate``: each a one-line error
naming the file, exit 2 (the IR-log and flag cases are in tests/scenarios/cli/test_ir.py)."""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

import cv2
import numpy as np
import pytest

from tests.conftest import run_cli


def _json_edit(rel, fn):
    def edit(d: Path):
        f = d / rel
        doc = json.loads(f.read_text())
        fn(doc)
        f.write_text(json.dumps(doc))
    return edit


def _text(rel, text):
    return lambda d: (d / rel).write_bytes(text if isinstance(text, bytes) else text.encode())


def _zero_depth(d: Path):
    f = d / "depth/d-0-1.png"
    cv2.imwrite(str(f), np.zeros_like(cv2.imread(str(f), cv2.IMREAD_UNCHANGED)))


def _drop_last_line(rel):
    return lambda d: (d / rel).write_text("".join((d / rel).read_text().splitlines(True)[:-1]))


def _set(path, value):
    def fn(doc):
        obj = doc
        for k in path[:-1]:
            obj = obj[k]
        obj[path[-1]] = value
    return fn


TRACK_CASES = {
    "init NaN": (_text("init.txt", "NaN,NaN,NaN,NaN\n"), "init.txt"),
    "init zero size": (_text("init.txt", "124,80,0,0\n"), "init.txt: line 1: expected a width and height > 0"),
    "init outside the image": (_text("init.txt", "5000,5000,20,20\n"), "init.txt: the box"),
    "init negative": (_text("init.txt", "124,80,-66,-244\n"), "init.txt: line 1"),
    "init inf width": (_text("init.txt", "124,80,inf,244\n"), "init.txt: line 1: expected finite numbers"),
    "init not UTF-8": (_text("init.txt", b"124,80,\xff6,244\n"), "init.txt: line 1, column 8: not UTF-8"),
    "K fx = 0": (_json_edit("frames.json", _set(["K", 0, 0], 0.0)), "frames.json: K: expected focal lengths fx, fy in (0, 1e+06] px, got 0"),
    "K NaN": (lambda d: (d / "frames.json").write_text((d / "frames.json").read_text().replace("361.", "NaN, 0.", 1)),
              "frames.json"),
    "all-zero depth": (_zero_depth, "d-0-1.png: the first frame's depth is zero everywhere"),
    "frames.json not UTF-8": (lambda d: (d / "frames.json").write_bytes(b"\xff" + (d / "frames.json").read_bytes()),
                              "frames.json: line 1, column 1: not UTF-8"),
    "frames.json a list": (lambda d: (d / "frames.json").write_text("[1, 2]"), "frames.json: (top level)"),
    "non-integer timestamp": (_json_edit("frames.json", _set(["imageTimestamp", 1], 33333.5)),
                              "frames.json: imageTimestamp[1]: expected an integer"),
    "fewer boxes than frames": (_drop_last_line("seq.txt"), "seq.txt: 3 boxes for the sequence's 4 frames"),
    "mismatched ID lists": (_json_edit("frames.json", lambda doc: doc["depthFrameID"].pop()),
                            "frames.json: the frame lists differ in length"),
    "length disagrees": (_json_edit("frames.json", _set(["length"], 9)), "frames.json: length: expected 4"),
}

EXPORT_CASES = {
    "manifest a list": (lambda d: (d / "manifest.json").write_text("[]"), "manifest.json: (top level): expected a JSON object"),
    "manifest not UTF-8": (lambda d: (d / "manifest.json").write_bytes((d / "manifest.json").read_bytes()[:40] + b"\xe9"),
                           "manifest.json: line 4, column 3: not UTF-8"),
    "manifest -Infinity": (lambda d: (d / "manifest.json").write_text((d / "manifest.json").read_text().replace(
        '"seed": 0', '"seed": -Infinity')), "manifest.json: not valid JSON: -Infinity"),
    "counts disagree": (_json_edit("manifest.json", _set(["counts", "rgbd", "kinect"], 5)),
                        "manifest.json: counts.rgbd.kinect: says 5 records"),
    "ground-truth counts disagree": (_json_edit("manifest.json", _set(["counts", "groundtruth"], 3)),
                                     "counts.groundtruth: says 3 records"),
    "truncated groundtruth.csv": (lambda d: (d / "groundtruth.csv").write_bytes((d / "groundtruth.csv").read_bytes()[:-60]),
                                  "groundtruth.csv: line"),
    "index path outside": (lambda d: (d / "rgbd/kinect/index.csv").write_text(
        (d / "rgbd/kinect/index.csv").read_text().replace("rgbd/kinect/color/000001.png", "../../etc/passwd")),
        "index.csv: line 3: color: expected a file name inside the dataset"),
    "depth PNG 8-bit": (lambda d: cv2.imwrite(str(d / "rgbd/kinect/depth/000001.png"), np.zeros((40, 48), np.uint8)),
                        "000001.png: depth image must be 16-bit"),
}


def _run(base: Path, edit, argv, capsys):
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp) / base.name
        shutil.copytree(base, d)
        edit(d)
        status, out, err = run_cli([a if a != "DIR" else d for a in argv] + [], capsys)
        return status, err, Path(tmp)


@pytest.mark.parametrize("case", sorted(TRACK_CASES))
def test_track_on_malformed_sequences(ptb_seq, capsys, case):
    edit, want = TRACK_CASES[case]
    status, err, _ = _run(ptb_seq, edit, ["track", "DIR", "--tracker", "xz"], capsys)
    assert status == 2 and len(err.strip().splitlines()) == 1, err
    assert err.startswith("depthfusion: error: ") and want in err


@pytest.mark.parametrize("case", sorted(EXPORT_CASES))
def test_export_ptb_on_malformed_datasets(rgbd_dataset, capsys, case, tmp_path):
    edit, want = EXPORT_CASES[case]
    status, err, _ = _run(rgbd_dataset, edit, ["export", "ptb", "DIR", "--out", tmp_path / "seq"], capsys)
    assert status == 2 and len(err.strip().splitlines()) == 1, err
    assert err.startswith("depthfusion: error: ") and want in err
    assert not (tmp_path / "seq").exists()


def test_associate_counts_and_npy(highway_dataset, capsys):
    status, err, _ = _run(highway_dataset, _json_edit("manifest.json", _set(["counts", "radar", "radar"], 7)),
                          ["associate", "DIR"], capsys)
    assert status == 2 and "counts.radar.radar: says 7 records" in err and len(err.strip().splitlines()) == 1
    pickled = lambda d: np.save(d / "radar/radar/profiles.npy", np.array([{}], dtype=object), allow_pickle=True)
    status, err, _ = _run(highway_dataset, pickled, ["associate", "DIR"], capsys)
    assert status == 2 and "profiles.npy: cannot read" in err and len(err.strip().splitlines()) == 1
