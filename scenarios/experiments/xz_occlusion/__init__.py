"""§3 experiment: the x-z occlusion-handling tracker against two RGB baselines on every occlusion scenario.

Every scenario of ``scenarios/xz/`` is rendered once per seed (cached as a
dataset under ``results/datasets/xz/<name>-seed<N>/`` and reused while its
manifest still matches: same scenario text, seed and camera parameters), and
every tracker runs on the same frames:

* ``xz`` -- :class:`algorithms.tracking.xz.tracker.XZTracker` (RGB-D, §3),
* ``xy_color_pf`` -- :class:`algorithms.tracking.rgb.ColorHistogramPF` (RGB),
* ``opencv_mil`` -- :class:`algorithms.tracking.rgb.OpenCVTracker` ("MIL", RGB).

Each tracker starts on the target's ground-truth box in the first frame where
the target is fully in view and is scored on the frames after it
(:mod:`algorithms.metrics.tracking`: OTB success at IoU 0.5 with the Princeton
rule for fully occluded frames, precision at 20 px, x-z RMSE in m, identity
switches to an occluder).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Literal

import pydantic

import numpy as np

from sensors.records import ImageTruth
from scenarios.experiments.base import ExperimentConfig

NAME = "xz-occlusion"
HELP = "§3 x-z occlusion tracker vs x-y colour PF and OpenCV MIL on the Figs. 19-25 scenarios"
ORDER = 50

TRACKERS = ("xz", "xy_color_pf", "opencv_mil")
DEFAULT_ROOT = Path("results/datasets/xz")
FULL_OCCLUSION_FRACTION = 0.1   # a target with less than 10 % of its silhouette visible counts as fully occluded

CLAIMS = {
    "fig19_linear_walk": "Fig. 19: a simple linear walk is tracked throughout",
    "fig20_crossing_partial": "Fig. 20: two people cross at similar depth; the target is kept, no drift to the other",
    "fig21_short_full": "Fig. 21: short full occlusion; picked up again on reappearance without drifting to the occluder",
    "fig22_long_partial": "Fig. 22: long partial occlusion ending heavily occluded; tracked to the end",
    "fig23_person_passes": "Fig. 23: partial -> full -> reappearance (a person passes in front)",
    "fig24_static_occluder": "Fig. 24: partial -> full -> reappearance (the target walks behind a static occluder)",
    "fig25_nested": "Fig. 25: the target's occluder is itself occluded; a suitable target location is output",
    "lighting_change": "§3.1/§3.5: depth-based tracking is not affected by illumination changes",
    "similar_clothes": "§3.1: an occluder similar in appearance does not capture the tracker",
}


class Config(ExperimentConfig):
    """Options of ``depthfusion experiment xz-occlusion``."""

    scenarios: tuple[str, ...] | None = pydantic.Field(
        None, description="names of scenarios/xz scenarios to run", json_schema_extra={"default_text": "all",
                                                                                   "metavar": "NAME"})
    trackers: tuple[Literal["xz", "xy_color_pf", "opencv_mil"], ...] = pydantic.Field(
        TRACKERS, min_length=1, description="trackers to run", json_schema_extra={"metavar": "TRACKER"})
    datasets: Path = pydantic.Field(DEFAULT_ROOT, description="where rendered datasets are cached")
    workers: int = pydantic.Field(2, ge=1, description="render processes for datasets not cached yet")
    frames: int | None = pydantic.Field(None, ge=2, description="use only the first N frames of every scenario",
                                        json_schema_extra={"default_text": "all"})


def make_tracker(name: str, seed: int):
    from algorithms.tracking.rgb import ColorHistogramPF, OpenCVTracker
    from algorithms.tracking.xz.tracker import XZTracker

    if name == "xz":
        return XZTracker(seed=seed)
    if name == "xy_color_pf":
        return ColorHistogramPF(seed=seed)
    if name == "opencv_mil":
        return OpenCVTracker("MIL", seed=seed)
    raise ValueError(name)


# --- datasets ----------------------------------------------------------------------------------
def _manifest_matches(ds_dir: Path, text: str, seed: int) -> bool:
    try:
        m = json.loads((ds_dir / "manifest.json").read_text())
    except (OSError, json.JSONDecodeError):
        return False
    from sim import source_fingerprint

    return (m.get("scenario_text") == text and m.get("seed") == seed and bool(m.get("streams", {}).get("rgbd"))
            and m.get("generator", {}).get("sim_source_sha256") == source_fingerprint())


def dataset_for(path: Path, seed: int, root: Path = DEFAULT_ROOT, workers: int = 2, progress: bool = False,
                frames: int | None = None) -> Path:
    """The cached dataset of scenario file ``path`` at ``seed`` (``<root>/<name>-seed<N>``, or
    ``...-f<frames>`` for only the first ``frames`` frames), rendered if missing or stale."""
    from scenarios.datasets.rgbd import generate_xz_dataset, load_xz_scenario

    _, _, text, _ = load_xz_scenario(path)
    out = Path(root) / (f"{Path(path).stem}-seed{seed}" + (f"-f{frames}" if frames else ""))
    if out.exists() and _manifest_matches(out, text, seed):
        return out
    generate_xz_dataset(path, out, seed=seed, progress=progress, workers=workers, overwrite=True, frames=frames)
    return out


def load_sequence(ds_dir: Path, frames: int | None = None):
    """``(frames, per-frame {object_id: ImageTruth})`` of a cached dataset."""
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


def start_frame(truth, target: str = "target") -> int:
    """First frame where the target is fully in view (visible fraction >= 0.95; else the most visible)."""
    vf = np.array([t[target].visible(0.0) if t.get(target) is not None else 0.0 for t in truth])
    full = np.nonzero(vf >= 0.95)[0]
    return int(full[0]) if full.size else int(np.argmax(vf))


def run_tracker(name: str, frames, truth, seed: int, target: str = "target") -> dict:
    """Run one tracker on one sequence; returns its per-frame outputs and metrics."""
    from algorithms.metrics.tracking import evaluate

    k0 = start_frame(truth, target)
    tr = make_tracker(name, seed)
    tr.init(frames[k0], truth[k0][target].box_xyxy)
    outs = []
    t0 = time.perf_counter()
    for f in frames[k0 + 1:]:
        outs.append(tr.update(f))
    elapsed = time.perf_counter() - t0
    images = [t.get(target) for t in truth[k0 + 1:]]
    occ = [[e.box_xyxy for oid, e in t.items() if oid != target and e is not None and e.box_xyxy is not None]
           for t in truth[k0 + 1:]]
    ev = evaluate([o.box_xyxy for o in outs], [o.xz_m for o in outs], images, occ,
                  full_occlusion_fraction=FULL_OCCLUSION_FRACTION)
    rnd = lambda v, d: None if v is None else round(float(v), d)
    ev["overlap"] = [rnd(v, 4) for v in ev["overlap"]]
    ev["centre_error_px"] = [rnd(v, 2) for v in ev["centre_error_px"]]
    ev["xz_error_m"] = [rnd(v, 4) for v in ev["xz_error_m"]]
    ev["start_frame"] = k0
    ev["boxes"] = [None if o.box_xyxy is None else [round(v, 2) for v in o.box_xyxy] for o in outs]
    ev["status"] = [o.status for o in outs]
    ev["occluder_boxes"] = [[[round(v, 1) for v in b] for b in o.occluder_boxes] for o in outs]
    ev["_fps"] = len(outs) / elapsed if elapsed > 0 else float("nan")
    return ev


def track_ptb(seq_dir, tracker: str = "xz", seed: int = 0, max_frames: int | None = None) -> dict:
    """Run a tracker on a Princeton RGB-D benchmark sequence (``sensors.formats.ptb`` layout: ours exported with
    ``depthfusion export ptb`` or a real one). Starts on ``init.txt``; returns the per-frame ``boxes`` (px,
    ``[x0, y0, x1, y1]`` or None) and ``status``, and, when the sequence has ground truth, its Princeton
    ``success`` (overlap > 0.5, hidden-target frames need no box), ``auc`` and ``precision`` (20 px)."""
    from algorithms.metrics import tracking as tm
    from sensors.formats.ptb import read_ptb

    frames, init_box, gt = read_ptb(seq_dir, max_frames=max_frames)
    tr = make_tracker(tracker, seed)
    tr.init(frames[0], init_box)
    outs = [tr.update(f) for f in frames[1:]]
    res = {"frames": len(outs), "boxes": [o.box_xyxy for o in outs], "status": [o.status for o in outs]}
    if gt is not None:
        r = tm.ptb_overlap(tm.as_boxes(res["boxes"]), tm.as_boxes(gt[1:len(outs) + 1]))
        res.update(success=tm.success_rate(r), auc=tm.success_auc(r),
                   precision=tm.precision(res["boxes"], gt[1:len(outs) + 1]))
    return res


def run(config: Config, progress: bool = True) -> dict:
    from tqdm import tqdm

    from scenarios.datasets.rgbd import shipped_xz_scenarios

    paths = shipped_xz_scenarios()
    wanted = config.scenarios
    if wanted:
        names = {p.stem: p for p in paths}
        unknown = [w for w in wanted if w not in names]
        if unknown:
            from sensors.errors import InputError

            raise InputError("--scenarios", unknown[0], f"unknown scenario; have: {', '.join(sorted(names))}")
        paths = [names[w] for w in wanted]
    trackers = list(config.trackers)
    seed = config.seed
    root = Path(config.datasets)
    out = {"seed": seed, "trackers": trackers, "full_occlusion_fraction": FULL_OCCLUSION_FRACTION,
           "scenarios": {}, "per_frame": {}, "speed_fps": {}}
    bar = tqdm(total=len(paths) * len(trackers), desc=NAME, unit="run", disable=not progress)
    try:
        for p in paths:
            bar.set_postfix_str(f"{p.stem}: dataset")
            ds = dataset_for(p, seed, root, config.workers, progress=False, frames=config.frames)
            frames, truth = load_sequence(ds, config.frames)
            res, per = {}, {}
            for name in trackers:
                bar.set_postfix_str(f"{p.stem}: {name}")
                ev = run_tracker(name, frames, truth, seed)
                out["speed_fps"].setdefault(name, []).append(ev.pop("_fps"))
                res[name] = {k: ev[k] for k in ("success", "precision", "rmse_m", "switches", "auc", "rmse_px",
                                                "frames", "hidden_frames", "hidden_frames_correct",
                                                "frames_on_occluder")}
                per[name] = {k: ev[k] for k in ("overlap", "centre_error_px", "xz_error_m", "boxes", "status",
                                                "occluder_boxes", "start_frame")}
                bar.update(1)
            tgt = [t.get("target") or ImageTruth() for t in truth]
            per["truth"] = {"box_xyxy": [e.box_xyxy for e in tgt],
                            "visible_fraction": [e.visible_fraction for e in tgt],
                            "occluders": [[e.box_xyxy for oid, e in t.items() if oid != "target"
                                           and e is not None and e.box_xyxy is not None] for t in truth],
                            "dataset": str(ds)}
            out["scenarios"][p.stem] = res
            out["per_frame"][p.stem] = per
            del frames
    finally:
        bar.close()
    # speed is machine-dependent: it stays out of the (deterministic) result; see the xz_tracker_frame benchmark
    out.pop("speed_fps")
    out["targets_met"] = {
        "xz_success_ge_0.9_everywhere": all(r["xz"]["success"] >= 0.9 for r in out["scenarios"].values()
                                            if "xz" in r),
        "xz_zero_switches_everywhere": all(r["xz"]["switches"] == 0 for r in out["scenarios"].values() if "xz" in r),
    }
    return out


def summary(result: dict) -> str:
    lines = [f"{NAME} (seed {result['seed']}): success / precision@20px / x-z RMSE (m) / switches to an occluder"]
    trs = result["trackers"]
    lines.append(f"{'scenario':26s} " + " ".join(f"{t:>26s}" for t in trs))
    for sc, res in result["scenarios"].items():
        cells = []
        for t in trs:
            r = res[t]
            cells.append(f"{r['success']:.2f} / {r['precision']:.2f} / {r['rmse_m']:.2f} / {r['switches']:d}".rjust(26))
        lines.append(f"{sc:26s} " + " ".join(cells))
    lines.append(f"targets: {result['targets_met']}")
    return "\n".join(lines)


# --- report ---------------------------------------------------------------------------------------
def _strip(ds_dir: str, per: dict, sc: str, outdir: Path, n: int = 6) -> str | None:
    """An image strip like Figs. 19-25: target box bold (x-z tracker), its occluder tracks light."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    from sensors.formats.dataset import Dataset

    xz = per.get("xz")
    if xz is None:
        return None
    k0 = xz["start_frame"]
    total = len(xz["boxes"])
    picks = np.linspace(0, total - 1, n).astype(int)
    want = {k0 + 1 + int(i) for i in picks}
    imgs = {}
    for k, f in enumerate(Dataset(ds_dir).rgbd_frames()):
        if k in want:
            imgs[k] = f.color
        if len(imgs) == len(want):
            break
    fig, axes = plt.subplots(1, n, figsize=(2.6 * n, 2.4))
    for ax, i in zip(np.atleast_1d(axes), picks):
        k = k0 + 1 + int(i)
        if k not in imgs:
            ax.axis("off")
            continue
        ax.imshow(imgs[k])
        b = xz["boxes"][i]
        if b is not None:
            ax.add_patch(Rectangle((b[0], b[1]), b[2] - b[0], b[3] - b[1], fill=False, lw=2.5, ec="black"))
        for ob in xz["occluder_boxes"][i]:
            ax.add_patch(Rectangle((ob[0], ob[1]), ob[2] - ob[0], ob[3] - ob[1], fill=False, lw=1.0, ec="0.6"))
        ax.set_title(f"frame {k}: {xz['status'][i]}", fontsize=7)
        ax.axis("off")
    fig.suptitle(f"{sc}: x-z tracker (bold = target, light = occluder tracks)", fontsize=8)
    fig.tight_layout()
    name = f"xz_strip_{sc}.png"
    fig.savefig(outdir / name, dpi=80)
    plt.close(fig)
    return name


def _error_plot(per: dict, sc: str, outdir: Path, trackers) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 3.6), sharex=True)
    vf = per["truth"]["visible_fraction"]
    for t in trackers:
        k0 = per[t]["start_frame"]
        x = np.arange(k0 + 1, k0 + 1 + len(per[t]["overlap"]))
        a1.plot(x, per[t]["overlap"], lw=1, label=t)
        ce = [np.nan if v is None else v for v in per[t]["centre_error_px"]]
        a2.plot(x, ce, lw=1, label=t)
    a1.plot(np.arange(len(vf)), [np.nan if v is None else v for v in vf], "k:", lw=1, label="visible fraction")
    a1.set_ylabel("PTB overlap")
    a1.set_ylim(-1.05, 1.05)
    a2.set_ylabel("centre error (px)")
    a2.set_xlabel("frame")
    a1.legend(fontsize=6, ncol=4)
    a1.set_title(sc, fontsize=8)
    fig.tight_layout()
    name = f"xz_errors_{sc}.png"
    fig.savefig(outdir / name, dpi=80)
    plt.close(fig)
    return name


def report(result: dict, outdir) -> str:
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    trs = result["trackers"]
    lines = ["## xz-occlusion", "",
             "§3 (Figs. 19-25): the x-z particle-filter tracker with occlusion handling on RGB-D frames, beside an "
             "x-y colour-histogram particle filter and OpenCV's MIL tracker on the same frames "
             f"(seed {result['seed']}). Success = share of frames with Princeton overlap > 0.5 (a fully occluded "
             f"target, < {int(100 * result['full_occlusion_fraction'])} % visible, must get *no* box), precision = "
             "centre error <= 20 px (same rule), RMSE in the camera x-z plane (m), switches = times the tracker's "
             "box moved onto an occluder.", "",
             "| scenario | dissertation | " + " | ".join(f"{t} success / prec. / RMSE m / switches" for t in trs) + " |",
             "|---|---|" + "---|" * len(trs)]
    for sc, res in result["scenarios"].items():
        cells = [f"{res[t]['success']:.2f} / {res[t]['precision']:.2f} / {res[t]['rmse_m']:.2f} / {res[t]['switches']}"
                 for t in trs]
        lines.append(f"| {sc} | {CLAIMS.get(sc, '')} | " + " | ".join(cells) + " |")
    lines.append("")
    tm = result["targets_met"]
    bad = [sc for sc, r in result["scenarios"].items() if "xz" in r and (r["xz"]["success"] < 0.9 or r["xz"]["switches"])]
    lines.append(f"Targets (x-z tracker success >= 0.9 and no switch in every scenario): "
                 f"{'met' if all(tm.values()) else 'NOT met in ' + ', '.join(bad)}. "
                 "Speed: see the `xz_tracker_frame` benchmark (`depthfusion bench xz_tracker_frame`).")
    lines.append("")
    if "xz" in trs and len(trs) > 1:
        mean = {t: float(np.mean([r[t]["success"] for r in result["scenarios"].values()])) for t in trs}
        hidden = {t: (sum(r[t]["hidden_frames_correct"] for r in result["scenarios"].values()),
                      sum(r[t]["hidden_frames"] for r in result["scenarios"].values())) for t in trs}
        lines.append("Comment: mean success " + ", ".join(f"{t} {v:.2f}" for t, v in mean.items()) +
                     ". Fully occluded frames answered with no box: " +
                     ", ".join(f"{t} {a}/{b}" for t, (a, b) in hidden.items()) +
                     ". The RGB baselines have no notion of occlusion, so every fully hidden frame counts against "
                     "them, and their box slides onto an occluder that passes in front; the x-z tracker extracts "
                     "the target in its own depth slice, so an occluder at another depth never becomes a candidate. "
                     "The dissertation reports these sequences qualitatively (image strips, no table); the numbers "
                     "here are the testbed's, on simulated PyBullet scenes, not on its Kinect recordings. Caveats: "
                     "the x-z tracker's thresholds were tuned by hand on these scenarios (seeds 0 and 1; a seed "
                     "changes the sensor noise, not the trajectories), so these are not held-out figures; a tracker "
                     "box counts against the better of the target's full and visible boxes; the baselines run with "
                     "their textbook settings and no tuning.")
        lines.append("")
    for sc in result["scenarios"]:
        per = result.get("per_frame", {}).get(sc)
        if not per:
            continue
        try:
            s = _strip(per["truth"]["dataset"], per, sc, outdir)
        except Exception as e:  # the cached dataset may have gone; the table still stands
            s = None
            lines.append(f"(strip for {sc} not drawn: {e})")
        e = _error_plot(per, sc, outdir, trs)
        if s:
            lines.append(f"![{sc} strip]({s})")
        lines.append(f"![{sc} errors]({e})")
        lines.append("")
    return "\n".join(lines) + "\n"
