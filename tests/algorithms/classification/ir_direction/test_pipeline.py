"""Steps 1-6 over a log: windows, clusters, the streaming path, parameters from a model."""

from __future__ import annotations

import numpy as np
import pytest

from algorithms.classification.ir_direction import DirectionPipeline, MotionDirectionClassifier, PipelineParams
from sensors.errors import InputError
from sensors.formats.irlog import IRLog

from tests.algorithms.classification.ir_direction.helpers import ideal_log, rig, toy_training


def test_pipeline_windows_cover_the_log_and_drop_the_wall():
    log = ideal_log("left_to_right")
    pipe = DirectionPipeline(rig(), PipelineParams(window_s=1.0, hop_s=0.5))
    starts = pipe.window_starts(log)
    assert starts[0] == 0.0 and starts[-1] + 1.0 >= log.t.max()
    cs = pipe.clusters(log)
    assert cs and all(c.mean_range_m < 3.6576 for c in cs)
    assert all(4.0 <= c.t_start and c.t_end <= 6.0 for c in cs)


def test_streaming_window_matches_the_batch_path():
    clf = MotionDirectionClassifier(k=3).fit(*toy_training(np.random.default_rng(0)))
    log = ideal_log("towards")
    pipe = DirectionPipeline(rig(), classifier=clf)
    t, x, y, r, s = pipe.window_arrays(log)
    m = (t >= 4.5 - 1e-9) & (t < 5.5 - 1e-9)
    streamed = pipe.classify_window(t[m], x[m], y[m], r[m], s[m], 4.5)
    batch = pipe.clusters_between(log, 4.5, 5.5)
    assert [c.to_dict() for c in streamed][0]["label"] is not None
    assert [len(c) for c in streamed] == [len(c) for c in batch]
    assert all(np.array_equal(a.features, b.features) for a, b in zip(streamed, batch))
    assert all(c.label is not None for c in pipe.classify(log))
    with pytest.raises(RuntimeError, match="classifier"):
        DirectionPipeline(rig()).classify(log)


def test_params_from_a_model_with_overrides():
    meta = {"pipeline": {**PipelineParams(hop_s=0.25).to_dict(), "not_a_field": 1}}
    clf = MotionDirectionClassifier(k=1, meta=meta).fit(*toy_training(np.random.default_rng(1), n=2))
    pipe = DirectionPipeline.from_classifier(rig(), clf, window_s=2.0, hop_s=None)
    assert pipe.params == PipelineParams(window_s=2.0, hop_s=0.25)
    assert pipe.classifier is clf
    assert PipelineParams.from_dict(None) == PipelineParams()


def test_bad_windows_and_unknown_sensors():
    with pytest.raises(ValueError, match="window_s"):
        DirectionPipeline(rig(), PipelineParams(hop_s=0.0))
    log = IRLog(np.array([0.0]), np.array(["ir_elsewhere"], dtype=object), np.array([2.0]), np.full(1, np.nan))
    with pytest.raises(InputError, match="ir_elsewhere"):
        DirectionPipeline(rig()).clusters(log)
    assert DirectionPipeline(rig()).window_starts(log.select(np.zeros(1, bool))).size == 0
