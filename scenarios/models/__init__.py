"""Shipped trained models (data: JSON/npz, never pickle) and how to train, save and load them.

* ``ir_direction_knn.json`` -- the section 2.3 motion-direction kNN, trained
  by ``depthfusion ir train --out scenarios/models`` with the defaults below
  (:func:`train_ir_direction_model`); read by ``depthfusion ir classify``
  and the benchmarks (:func:`load_ir_direction_model`).
* ``radar_vision_hog_detector.npz`` -- the section 4 HOG + linear SVM vehicle
  detector the radar-vision experiment's HOG run trains with seed 0; read by
  ``depthfusion associate --hog`` (path: ``scenarios.experiments.radar_vision.config.HOG_MODEL``).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from sensors.errors import InputError
from sensors.validation import check_regular_file

MODELS_DIR = Path(__file__).resolve().parent

IR_DIRECTION_NAME = "ir_direction_knn"
"""File name (without suffix) of a motion-direction model in a directory."""

IR_DIRECTION_MODEL = MODELS_DIR / f"{IR_DIRECTION_NAME}.json"
"""The shipped motion-direction model."""

IR_DIRECTION_SEED = 0
"""Seed of the synthetic data the shipped model is trained on."""

IR_DIRECTION_PER_CLASS = 40
"""Simulated instances per motion class the shipped model is trained on."""

MODEL_FORMATS = ("json", "npz")
"""The file formats a model can be saved in; the first is the default."""


def cache_dir() -> Path:
    """Where models trained on first use are kept (``$XDG_CACHE_HOME/depthfusion``)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "depthfusion"


def train_ir_direction_model(seed: int = IR_DIRECTION_SEED, per_class: int = IR_DIRECTION_PER_CLASS,
                             k: int | None = None, progress: bool = False, workers: int = 1):
    """Simulate ``7 * per_class`` section 2.3 instances (data seed ``seed``), featurise them and fit a
    kNN of ``k`` neighbours (default the classifier's); the fitted ``MotionDirectionClassifier``, its
    ``meta`` recording the pipeline parameters, the seed, ``per_class`` and the instances missed."""
    import numpy as np

    from algorithms.classification.ir_direction import DEFAULT_K, MotionDirectionClassifier, PipelineParams
    from scenarios.experiments.ir_direction.data import make_dataset

    params = PipelineParams()
    X, y, _ = make_dataset(per_class, seed=seed, params=params, progress=progress, workers=workers)
    ok = np.all(np.isfinite(X), axis=1)
    k = DEFAULT_K if k is None else int(k)
    if ok.sum() < k:
        raise InputError("training data", None, f"only {int(ok.sum())} of {len(X)} simulated instances gave a "
                         f"feature vector, fewer than k={k}: simulate more instances per class")
    meta = {"pipeline": params.to_dict(), "seed": seed, "per_class": per_class,
            "n_missed": int((~ok).sum()), "trained_by": "depthfusion ir train"}
    return MotionDirectionClassifier(k=k, meta=meta).fit(X[ok], y[ok])


def save_ir_direction_model(clf, out_dir, fmt: str = MODEL_FORMATS[0]) -> Path:
    """Write ``clf`` atomically as ``out_dir/ir_direction_knn.<fmt>`` (the directory is created; a model
    of that name already there is replaced); the file's path."""
    if fmt not in MODEL_FORMATS:
        raise InputError("--format", None, f"expected one of {', '.join(MODEL_FORMATS)}, got {fmt!r}")
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(str(out_dir), None, "expected a directory for the model, found a file")
    out_dir.mkdir(parents=True, exist_ok=True)
    return clf.save(out_dir / f"{IR_DIRECTION_NAME}.{fmt}")


def _ir_direction_code_key() -> str:
    """Changes whenever the classifier or the data it is trained on could change."""
    from sensors.provenance import code_fingerprint

    return code_fingerprint("algorithms.classification.ir_direction", "scenarios.experiments.ir_direction.data")[:12]


_MAX_PARAM = 1e6
"""Largest accepted pipeline parameter (m, s, m/s or a reading count): anything larger is a corrupt model."""
_CHOICES = {"merge_rule": ("nearest", "junction"), "robust_line": ("theil_sen", "consensus")}


def _checked(clf, path):
    """``clf`` once the pipeline parameters in its ``meta["pipeline"]`` are valid: lengths, times and speeds
    in (0, 1e6], ``min_readings`` a whole number in 1..1e6, the named choices known; else an ``InputError``."""
    import dataclasses

    from algorithms.classification.ir_direction import PipelineParams

    pipe = clf.meta.get("pipeline") if isinstance(clf.meta, dict) else None
    if pipe is None:
        return clf
    if not isinstance(pipe, dict):
        raise InputError(str(path), "meta.pipeline", f"expected an object, got {type(pipe).__name__}")
    defaults = {f.name: f.default for f in dataclasses.fields(PipelineParams)}
    for key, v in pipe.items():
        if key not in defaults:
            continue
        where = f"meta.pipeline.{key}"
        d = defaults[key]
        if key in _CHOICES:
            ok = v in _CHOICES[key]
        elif isinstance(d, bool):
            ok = isinstance(v, bool)
        elif isinstance(d, int):
            ok = isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= _MAX_PARAM
        else:
            # a float parameter (outlier_tol_m may be None: no pruning)
            ok = (v is None and key == "outlier_tol_m") or (
                isinstance(v, (int, float)) and not isinstance(v, bool) and 0 < v <= _MAX_PARAM)
        if not ok:
            raise InputError(str(path), where, f"unexpected value {v!r}")
    return clf


def load_ir_direction_model(path: str | Path | None = None, progress: bool = False):
    """The model file ``path`` (.json or .npz); by default the shipped model, and without it one
    trained on first use and cached under :func:`cache_dir`. A bad file (also one that is not a regular file, or
    is above :data:`sensors.validation.MAX_INPUT_BYTES`) is an ``InputError``."""
    from algorithms.classification.ir_direction import MotionDirectionClassifier

    if path is not None:
        return _checked(MotionDirectionClassifier.load(check_regular_file(path, "model file")), path)
    if IR_DIRECTION_MODEL.is_file():
        return _checked(MotionDirectionClassifier.load(IR_DIRECTION_MODEL), IR_DIRECTION_MODEL)
    cached = cache_dir() / f"{IR_DIRECTION_NAME}-{_ir_direction_code_key()}.json"
    if cached.is_file():
        return MotionDirectionClassifier.load(cached)
    print(f"depthfusion: no shipped model; training one from synthetic data (cached in {cached}) ...", file=sys.stderr)
    clf = train_ir_direction_model(progress=progress)
    clf.save(cached)
    return clf
