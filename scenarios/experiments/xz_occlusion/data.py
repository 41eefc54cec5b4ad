"""The experiment's data: the shipped scenarios, their rendered datasets (cached) and the sequences read back.

Every scenario of ``scenarios/xz/`` is rendered once per seed into
``<root>/<name>-seed<N>/`` (``...-f<frames>`` for only the first frames) and
reused while its manifest still matches: same scenario text, seed and
simulator source.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from scenarios.experiments.xz_occlusion.config import DEFAULT_ROOT, START_VISIBLE_FRACTION, TARGET_ID
from sensors.errors import InputError


def scenario_paths(wanted=None) -> list[Path]:
    """The shipped scenario files, or those in ``wanted`` (in that order): each a shipped name or a path to a
    scenario file; anything else is an ``InputError``. Two scenarios of one name (file stem) are an
    ``InputError`` too: the results and the dataset cache are keyed by it."""
    from scenarios.datasets.rgbd import shipped_xz_scenarios
    from sensors.validation import check_regular_file

    paths = shipped_xz_scenarios()
    if not wanted:
        return paths
    names = {p.stem: p for p in paths}
    out = []
    for w in wanted:
        if w in names:
            out.append(names[w])
        elif Path(w).suffix == ".toml" or Path(w).exists():
            check_regular_file(Path(w), "scenario file")
            out.append(Path(w))
        else:
            raise InputError("--scenarios", w, f"neither a scenario file nor a shipped name; have: "
                             f"{', '.join(sorted(names))}")
    stems = [p.stem for p in out]
    dup = next((s for s in stems if stems.count(s) > 1), None)
    if dup:
        raise InputError("--scenarios", dup, "two scenarios of this name (results are keyed by the file stem)")
    return out


def manifest_matches(ds_dir: Path, text: str, seed: int) -> bool:
    """Whether the cached dataset in ``ds_dir`` is this scenario text's at ``seed``, by this simulator."""
    from scenarios.datasets.loader import cached_dataset_matches

    return cached_dataset_matches(ds_dir, text, seed, "rgbd")


def dataset_for(path: Path, seed: int, root: Path = DEFAULT_ROOT, workers: int = 2, progress: bool = False,
                frames: int | None = None) -> Path:
    """The cached dataset of scenario file ``path`` at ``seed`` (``<root>/<name>-seed<N>``, or
    ``...-f<frames>`` for only the first ``frames`` frames), rendered if missing or stale."""
    from scenarios.datasets.rgbd import generate_xz_dataset, load_xz_scenario

    _, _, text, _ = load_xz_scenario(path)
    out = Path(root) / (f"{Path(path).stem}-seed{seed}" + (f"-f{frames}" if frames else ""))
    if out.exists() and manifest_matches(out, text, seed):
        return out
    generate_xz_dataset(path, out, seed=seed, progress=progress, workers=workers, overwrite=True, frames=frames)
    return out


def load_sequence(ds_dir: Path, frames: int | None = None):
    """``(frames, per-frame {object_id: ImageTruth})`` of a cached dataset (the first ``frames`` frames)."""
    from sensors.formats.dataset import Dataset

    ds = Dataset(ds_dir)
    fr = []
    for f in ds.rgbd_frames():
        fr.append(f)
        if frames is not None and len(fr) >= frames:
            break
    by_t: dict[float, dict] = {}
    for g in ds.ground_truth():
        by_t.setdefault(round(g.t, 6), {})[g.object_id] = g.image
    truth = [by_t.get(round(f.t, 6), {}) for f in fr]
    return fr, truth


def start_frame(truth, target: str = TARGET_ID) -> int:
    """First frame where the target is fully in view (visible fraction >= ``START_VISIBLE_FRACTION``; else the
    most visible one)."""
    vf = np.array([t[target].visible(0.0) if t.get(target) is not None else 0.0 for t in truth])
    full = np.nonzero(vf >= START_VISIBLE_FRACTION)[0]
    return int(full[0]) if full.size else int(np.argmax(vf))


def occluder_boxes(truth, target: str = TARGET_ID) -> list[list]:
    """Per frame, the full boxes (px) of everything but the target (the possible occluders)."""
    return [[e.box_xyxy for oid, e in t.items() if oid != target and e is not None and e.box_xyxy is not None]
            for t in truth]
