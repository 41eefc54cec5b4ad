"""Fixtures of the fuzz suite: one valid input of each kind, built once per session, and the run size.

``DEPTHFUSION_FUZZ_EXAMPLES=N`` sets the examples per target (default 25, deterministic: derandomized);
with it set, each run draws new random cases. ``DEPTHFUSION_FUZZ_REPORT=FILE`` writes the outcome
counts of the session (inputs tried, clean errors, successes, tracebacks, crashes, hangs, silent wrong
results) as JSON; the counts are also printed at the end of the run.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

from tests.conftest import REPO
from tests.fuzz.harness import TALLY

EXAMPLES = int(os.environ.get("DEPTHFUSION_FUZZ_EXAMPLES", "0") or 0)
settings.register_profile("default", max_examples=25, deadline=20_000, derandomize=True, database=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                                                 HealthCheck.data_too_large])
settings.register_profile("large", parent=settings.get_profile("default"), max_examples=max(EXAMPLES, 1),
                          derandomize=False)
settings.load_profile("large" if EXAMPLES else "default")

IR_RIG = REPO / "scenarios/rigs/sec2_3.toml"


def pytest_terminal_summary(terminalreporter):
    if TALLY["tried"]:
        terminalreporter.write_line("fuzz outcomes: " + ", ".join(f"{k} {v}" for k, v in sorted(TALLY.items())))
        report = os.environ.get("DEPTHFUSION_FUZZ_REPORT")
        if report:
            Path(report).write_text(json.dumps(dict(TALLY), indent=2) + "\n")


@contextmanager
def mutated_copy(base: Path, rel: str, mutation):
    """A fresh copy of the directory ``base`` with its file ``rel`` passed through ``mutation``."""
    with tempfile.TemporaryDirectory(prefix="fuzz-") as d:
        work = Path(d) / base.name
        shutil.copytree(base, work)
        f = work / rel
        f.write_bytes(mutation.apply(f.read_bytes()))
        yield work


def _ir_log_text() -> str:
    """A 10 s log of the section 2.3 rig: a person walking away at 0.2 m/s, then standing."""
    rows = ["t,sensor,voltage_v,range_m"]
    for i in range(100):
        r = 1.5 + 0.02 * min(i, 60)
        for k, s in enumerate(("ir_left", "ir_middle", "ir_right")):
            rows.append(f"{0.1 * i + 0.01 * k!r},{s},,{r + 0.01 * k:.3f}")
    return "\n".join(rows) + "\n"


@pytest.fixture(scope="session")
def fuzz_root(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz-base")


@pytest.fixture(scope="session")
def ir_log(fuzz_root) -> Path:
    d = fuzz_root / "irlog"
    d.mkdir()
    (d / "log.csv").write_text(_ir_log_text())
    return d


@pytest.fixture(scope="session")
def ptb_seq(fuzz_root) -> Path:
    """A 4-frame synthetic Princeton sequence with ground truth (the x-z scene, 512 x 424)."""
    from sensors.formats.ptb import write_ptb
    from sim.synthetic.xz_scene import occlusion_sequence

    frames, truth = occlusion_sequence(4, rng=np.random.default_rng(3))
    return write_ptb(fuzz_root / "seq", frames, [t[0].image.box_xyxy for t in truth])


@pytest.fixture(scope="session")
def rgbd_dataset(fuzz_root) -> Path:
    """A 4-frame 48 x 40 RGB-D dataset with a target's visible boxes in its ground truth."""
    from sensors.formats.dataset import DatasetContents, write_dataset_files
    from sensors.records import CameraIntrinsics, GroundTruth, ImageTruth, Pose, RGBDFrame
    from sensors.rig import CameraSpec, Rig

    k = CameraIntrinsics.from_fov(48, 40, 1.23, 1.05)
    rng = np.random.default_rng(0)
    frames, truth = [], []
    boxes = [(3.5, 4.5, 20.5, 30.5), (4.5, 4.5, 21.5, 31.5), None, (10.5, 2.5, 15.5, 9.5)]
    for i, box in enumerate(boxes):
        d = rng.uniform(0.5, 4.5, size=(40, 48)).astype(np.float32)
        c = rng.integers(0, 256, size=(40, 48, 3), dtype=np.uint8)
        frames.append(RGBDFrame(t=0.5 + i / 30, sensor="kinect", color=c, depth_m=d, intrinsics=k, extrinsics=Pose()))
        truth.append(GroundTruth(t=0.5 + i / 30, object_id="target", cls="person", position_m=(0.0, 3.0, 0.0),
                                 heading_rad=0.0, velocity_mps=(0.0, 0.0, 0.0), size_m=(0.3, 0.5, 1.8),
                                 image=ImageTruth(camera="kinect", visible_box_xyxy=box, box_xyxy=(0.5, 0.5, 30.5, 35.5),
                                                  occlusion="full" if box is None else "partial",
                                                  visible_fraction=0.0 if box is None else 0.7)))
    rig = Rig(name="r", camera=(CameraSpec(name="kinect", kind="rgbd", position_m=(0.0, 0.0, 1.0), width=48,
                                           height=40),))
    out = fuzz_root / "rgbd"
    out.mkdir()
    write_dataset_files(out, DatasetContents(rig=rig, seed=0, truth=truth, rgbd=frames))
    return out


@pytest.fixture(scope="session")
def highway_dataset(fuzz_root) -> Path:
    """A 2-frame highway dataset (camera with detections, radar) from the shipped radar_miss scenario."""
    from scenarios.datasets.generate import generate

    return generate(REPO / "scenarios/highway/radar_miss.toml", fuzz_root / "hw", seed=2, timestamp=False)


@pytest.fixture(scope="session")
def ir_camera_dataset(fuzz_root) -> Path:
    """A 1 s IR + colour-camera dataset (the shipped hallway_unobstructed scene, shortened); ~20 s to render,
    so only the large run (``DEPTHFUSION_FUZZ_EXAMPLES``) uses it."""
    from scenarios.datasets.generate import generate

    if not EXAMPLES:
        pytest.skip("the IR + camera target runs only in a large fuzz run (DEPTHFUSION_FUZZ_EXAMPLES)")
    text = (REPO / "scenarios/ir_camera/hallway_unobstructed.toml").read_text()
    text = text.replace("duration_s = 10.0", "duration_s = 1.0", 1).replace(
        '"../rigs/', f'"{REPO}/scenarios/rigs/')
    scenario = fuzz_root / "hallway_short.toml"
    scenario.write_text(text)
    return generate(scenario, fuzz_root / "icam", timestamp=False)
