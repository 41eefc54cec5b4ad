"""Fuzzing the model readers: the kNN motion-direction model (``ir classify --model``), the RCS prior
(``associate --rcs-prior``) and the HOG detector (``associate --hog-model``)."""

from __future__ import annotations

import io
import json
import tempfile
import zipfile
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from scenarios.models import IR_DIRECTION_MODEL
from scenarios.experiments.radar_vision.config import HOG_MODEL
from tests.fuzz.conftest import EXAMPLES, IR_RIG
from tests.fuzz.harness import check, run_bounded
from tests.fuzz.mutate import Mutation, encoding_mutation, json_mutation, npy_mutation

RCS_PRIOR = {"heights_m": [1.4, 1.5, 3.0, 3.2], "rcs_db": [10.0, 11.0, 20.0, 21.0], "sigma_db": 1.0,
             "sigma_floor_db": 1.0, "cap": 9.0, "n_samples": 4}


def _write(m: Mutation, data: bytes, d: str, name: str) -> Path:
    path = Path(d) / name
    path.write_bytes(m.apply(data))
    return path


@given(data=st.data())
def test_ir_model(ir_log, capsys, data):
    doc = json.loads(IR_DIRECTION_MODEL.read_text())
    m = data.draw(json_mutation(doc))
    with tempfile.TemporaryDirectory() as d:
        path = _write(m, json.dumps(doc).encode(), d, "model.json")
        out = run_bounded(["ir", "classify", ir_log / "log.csv", "--rig", IR_RIG, "--model", path, "--json"], capsys)
        check(out, f"ir model: {m.label}", m.invalid)


@given(data=st.data())
def test_rcs_prior(highway_dataset, capsys, data):
    m = data.draw(json_mutation(RCS_PRIOR))
    with tempfile.TemporaryDirectory() as d:
        path = _write(m, json.dumps(RCS_PRIOR).encode(), d, "prior.json")
        out = run_bounded(["associate", highway_dataset, "--method", "rank_constrained_ground_plane", "--rcs-prior",
                           path, "--json"], capsys)
        check(out, f"rcs prior: {m.label}", m.invalid)


@st.composite
def npz_mutation(draw, path: Path) -> Mutation:
    """One array of an ``.npz`` replaced by a mutated one, an array dropped, or the archive's bytes damaged."""
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    kind = draw(st.sampled_from(["array", "array", "drop", "bytes"]))
    if kind == "bytes":
        return draw(encoding_mutation(path.stat().st_size))
    key = draw(st.sampled_from(sorted(arrays)))
    if kind == "drop":
        new = {k: v for k, v in arrays.items() if k != key}
        label = f"npz without {key}"
    else:
        m = draw(npy_mutation(arrays[key]))
        label = f"npz {key}: {m.label}"
        new = dict(arrays)

    def apply(b):
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w") as zf:
            for k, v in new.items():
                with zf.open(f"{k}.npy", "w") as fh:
                    if kind == "array" and k == key:
                        fh.write(m.apply(b""))
                    else:
                        np.save(fh, v, allow_pickle=False)
        return buf.getvalue()
    return Mutation(label, apply)


@settings(max_examples=max(8, EXAMPLES // 5))
@given(data=st.data())
def test_hog_model(highway_dataset, capsys, data):
    m = data.draw(npz_mutation(HOG_MODEL))
    with tempfile.TemporaryDirectory() as d:
        path = _write(m, HOG_MODEL.read_bytes(), d, "hog.npz")
        out = run_bounded(["associate", highway_dataset, "--hog-model", path, "--json"], capsys)
        check(out, f"hog model: {m.label}", m.invalid)
