"""Shipped trained models (data: JSON/npz, never pickle) and how to load them.

* ``ir_direction_knn.json`` -- the section 2.3 motion-direction kNN, trained
  by ``depthfusion ir train --seed 0`` (:func:`train_ir_direction_model`);
  read by ``depthfusion ir classify`` and the benchmarks.
* ``radar_vision_hog_detector.npz`` -- the section 4 HOG + linear SVM vehicle
  detector the radar-vision experiment's HOG run trains with seed 0; read by
  ``depthfusion associate --hog`` (path: ``scenarios.experiments.radar_vision.config.HOG_MODEL``).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

MODELS_DIR = Path(__file__).resolve().parent
IR_DIRECTION_MODEL = MODELS_DIR / "ir_direction_knn.json"
"""The shipped motion-direction model."""


def cache_dir() -> Path:
    """Where models trained on first use are kept (``$XDG_CACHE_HOME/depthfusion``)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "depthfusion"


def train_ir_direction_model(seed: int = 0, per_class: int = 40, k: int = 5, progress: bool = False,
                             workers: int = 1):
    """Simulate ``7 * per_class`` section 2.3 instances, featurise them and fit a kNN (``k`` neighbours)."""
    import numpy as np

    from algorithms.classification.ir_direction import MotionDirectionClassifier, PipelineParams
    from scenarios.experiments.ir_direction.data import make_dataset

    params = PipelineParams()
    X, y, _ = make_dataset(per_class, seed=seed, params=params, progress=progress, workers=workers)
    ok = np.all(np.isfinite(X), axis=1)
    meta = {"pipeline": params.to_dict(), "seed": seed, "per_class": per_class,
            "n_missed": int((~ok).sum()), "trained_by": "depthfusion ir train"}
    return MotionDirectionClassifier(k=k, meta=meta).fit(X[ok], y[ok])


def _ir_direction_code_key() -> str:
    """Changes whenever the classifier or the data it is trained on could change."""
    from sensors.provenance import code_fingerprint

    return code_fingerprint("algorithms.classification.ir_direction", "scenarios.experiments.ir_direction.data")[:12]


def load_ir_direction_model(progress: bool = False):
    """The shipped model; without it, one trained on first use and cached under :func:`cache_dir`."""
    from algorithms.classification.ir_direction import MotionDirectionClassifier

    if IR_DIRECTION_MODEL.is_file():
        return MotionDirectionClassifier.load(IR_DIRECTION_MODEL)
    cached = cache_dir() / f"ir_direction_knn-{_ir_direction_code_key()}.json"
    if cached.is_file():
        return MotionDirectionClassifier.load(cached)
    print(f"depthfusion: no shipped model; training one from synthetic data (cached in {cached}) ...", file=sys.stderr)
    clf = train_ir_direction_model(seed=0, per_class=40, progress=progress)
    clf.save(cached)
    return clf
