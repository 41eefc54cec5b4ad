import numpy as np
import pytest

from algorithms.tracking.xz import XZTracker
from sim.synthetic.xz_scene import occlusion_sequence


@pytest.fixture(scope="package")
def sequence():
    """The synthetic occlusion sequence: the target at 2.5 m walks behind an occluder at 1.6 m."""
    return occlusion_sequence(60, rng=np.random.default_rng(1))


@pytest.fixture
def started(sequence):
    """A tracker started on the target in the first frame, and that frame's prepared images."""
    frames, truth = sequence
    tr = XZTracker(seed=0).init(frames[0], truth[0][0].image.box_xyxy)
    D, C = tr.prepare(frames[0])
    return tr, D, C
