"""The experiment's figures: the track error at 3 Hz per sequence (like Fig. 17) and image strips (like Fig. 16)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

COLOURS = {"fused": "tab:red", "camera_only": "tab:blue", "ir_only": "tab:green", "opencv_mil": "tab:gray"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def error_curves(result: dict, outdir: Path) -> str:
    """One panel per sequence: each tracker's Eq. 20 error (px) at 3 Hz against time; the file name."""
    plt = _pyplot()
    names = list(result["per_frame"])
    cols = 3
    rows = max(1, math.ceil(len(names) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.1 * rows), squeeze=False)
    for ax, name in zip(axes.ravel(), names):
        per = result["per_frame"][name]
        fps = per["truth"]["fps"]
        for t in result["trackers"]:
            curve = per[t]["error_curve"]
            k0 = per[t]["start_frame"]
            step = max(1, int(round(fps / 3.0)))
            x = (k0 + 1 + np.arange(len(curve)) * step) / fps
            ax.plot(x, [np.nan if v is None else v for v in curve], lw=1, color=COLOURS.get(t), label=t)
        ax.set_title(name, fontsize=7)
        ax.set_ylim(bottom=0)
        ax.tick_params(labelsize=6)
    for ax in axes.ravel()[len(names):]:
        ax.axis("off")
    axes[0, 0].legend(fontsize=6)
    fig.supxlabel("time (s)", fontsize=8)
    fig.supylabel("track error (px, Eq. 20 at 3 Hz)", fontsize=8)
    fig.tight_layout()
    out = "ir_camera_error_curves.png"
    fig.savefig(outdir / out, dpi=80)
    plt.close(fig)
    return out


def strip(result: dict, name: str, outdir: Path, n: int = 5) -> str | None:
    """``n`` frames of sequence ``name`` with the truth box (white), the fused tracker's box (red), the
    camera-only one (blue) and the projected IR estimate (green cross); the file name."""
    from matplotlib.patches import Rectangle

    from sensors.formats.dataset import Dataset

    per = result["per_frame"][name]
    if "fused" not in per:
        return None
    plt = _pyplot()
    fused = per["fused"]
    k0 = fused["start_frame"]
    picks = np.linspace(0, len(fused["boxes"]) - 1, n).astype(int)
    want = {k0 + 1 + int(i): int(i) for i in picks}
    imgs = {}
    for k, f in enumerate(Dataset(per["truth"]["dataset"]).camera_frames()):
        if k in want:
            imgs[k] = f.image
        if len(imgs) == len(want):
            break
    fig, axes = plt.subplots(1, n, figsize=(2.6 * n, 2.1))
    for ax, (k, i) in zip(np.atleast_1d(axes), want.items()):
        ax.axis("off")
        if k not in imgs:
            continue
        ax.imshow(imgs[k])
        for box, colour, lw in ((per["truth"]["box_xyxy"][k], "white", 1.0), (fused["boxes"][i], "red", 2.0),
                                (per.get("camera_only", {}).get("boxes", [None] * (i + 1))[i], "tab:blue", 1.2)):
            if box is not None:
                ax.add_patch(Rectangle((box[0], box[1]), box[2] - box[0], box[3] - box[1], fill=False, lw=lw,
                                       ec=colour))
        p = fused["ir_point_px"][i]
        if p is not None:
            ax.plot([p[0]], [p[1]], "+", color="lime", ms=8, mew=2)
        ax.set_title(f"frame {k}: {fused['modes'][i]}", fontsize=7)
    fig.suptitle(f"{name}: truth (white), fused (red), camera only (blue), IR estimate (green +)", fontsize=8)
    fig.tight_layout()
    out = f"ir_camera_strip_{name}.png"
    fig.savefig(outdir / out, dpi=70)
    plt.close(fig)
    return out
