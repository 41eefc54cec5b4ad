"""The experiment's figure: per scenario kind, each follower's success rate and mean distance error."""

from __future__ import annotations

from pathlib import Path

import numpy as np

COLOURS = {"fused": "tab:red", "ir_only": "tab:green", "camera_only": "tab:blue"}


def success_bars(result: dict, outdir: Path) -> str:
    """Two panels of grouped bars (success %, mean |distance - 1.5 m| in m) by kind; the PNG's file name."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = result["summary"]["table"]
    kinds, followers = list(table), result["followers"]
    x = np.arange(len(kinds))
    width = 0.8 / len(followers)
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.2))
    for i, f in enumerate(followers):
        succ = [100 * (table[k][f]["success"] or 0.0) for k in kinds]
        err = [table[k][f]["mean_distance_error_m"] or np.nan for k in kinds]
        for ax, vals in zip(axes, (succ, err)):
            ax.bar(x + (i - (len(followers) - 1) / 2) * width, vals, width, color=COLOURS.get(f), label=f)
    for ax, label in zip(axes, ("success (%)", "mean distance error (m)")):
        ax.set_xticks(x, kinds, rotation=20, fontsize=8)
        ax.set_ylabel(label)
    axes[0].set_ylim(0, 105)
    axes[0].legend(fontsize=7, loc="lower left", framealpha=0.9)
    fig.suptitle(f"PersonFollowing-v0: {result['episodes']} episodes per kind", fontsize=9)
    fig.tight_layout()
    out = "person_following_success.png"
    fig.savefig(Path(outdir) / out, dpi=80)
    plt.close(fig)
    return out
