"""Sources are as small as gymnasium's Env: reset(seed=...), step(), close(), and ``with``."""

from __future__ import annotations

from sensors import Dataset, Source
from sensors.atomic import atomic_dir
from sensors.formats.dataset import DatasetContents, write_dataset_files
from sensors.records import GroundTruth, IRReading
from sensors.rig import IRSensorSpec, Rig
from sensors.source import SourceBase, iter_records


class _Counter(SourceBase):
    def __init__(self):
        self.closed = 0
        self.k = 0

    def reset(self, *, seed=None):
        self.k = 0
        return Rig(name="r")

    def step(self):
        self.k += 1
        return None if self.k > 3 else [IRReading(0.1 * self.k, "ir0", 2.0)]

    def close(self):
        self.closed += 1


def test_source_base_gives_context_manager_use():
    src = _Counter()
    assert isinstance(src, Source)
    with src as s:
        assert len(list(iter_records(s))) == 3
    assert src.closed == 1


def test_dataset_is_a_closable_source(tmp_path):
    rig = Rig(name="r", ir_sensor=(IRSensorSpec(name="ir0", position_m=(0.0, 0.0, 0.7)),))
    truth = [GroundTruth(0.0, "p", "person", (0.0, 2.0, 0.0), 0.0, (0.0, 0.0, 0.0), (0.3, 0.5, 1.8))]
    with atomic_dir(tmp_path / "ds") as d:
        write_dataset_files(d, DatasetContents(rig=rig, seed=1, ir=[IRReading(0.0, "ir0", 2.0)], truth=truth))
    with Dataset(tmp_path / "ds") as ds:
        assert isinstance(ds, Source)
        ds.reset()
        assert len(ds.step()) == 2
    ds.close()  # closing twice is harmless
    assert len(list(iter_records(ds))) == 2  # and a closed dataset can be replayed again
