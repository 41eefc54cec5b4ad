"""The experiment's figures: an image strip per scenario like Figs. 19-25, and the per-frame errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def strip(ds_dir: str, per: dict, sc: str, outdir: Path, n: int = 6) -> str | None:
    """An image strip like Figs. 19-25 of ``n`` frames: the x-z tracker's target box bold, its occluder
    tracks light; the file name, or None without an x-z run."""
    from matplotlib.patches import Rectangle

    from sensors.formats.dataset import Dataset

    plt = _pyplot()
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


def error_plot(per: dict, sc: str, outdir: Path, trackers) -> str:
    """Princeton overlap and centre error (px) per frame of every tracker, with the target's visible
    fraction; the file name."""
    plt = _pyplot()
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
