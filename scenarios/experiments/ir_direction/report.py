"""The ``ir-direction`` report: Tables 2-3 beside the testbed's, the feature space (Fig. 6) and confusion plots."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from scenarios.experiments.ir_direction.config import KS, PAPER_ACCURACY, PAPER_CONFUSION_K5


def summary(result: dict) -> str:
    """The console text: accuracy by k beside the dissertation's, the k=5 confusion matrix, the misses."""
    labels = result["confusion"]["labels"]
    lines = [
        f"ir-direction: {result['n_train']} training / {result['n_test']} test instances "
        f"({result['per_class']} per class, seed {result['seed']}, {result['elapsed_s']} s)",
        "kNN accuracy on the test half (5-fold CV on the training half):",
    ]
    for k in KS:
        lines.append(f"  k={k}: {100 * result['accuracy'][str(k)]:.1f} %  (CV {100 * result['cv_accuracy'][str(k)]:.1f} %, "
                     f"unscaled slopes {100 * result['accuracy_unscaled'][str(k)]:.1f} %)"
                     f"   [paper {100 * PAPER_ACCURACY[str(k)]:.1f} %]")
    lines.append("confusion matrix, k=5 (rows actual, columns predicted):")
    short = [_short(lab) for lab in labels]
    lines.append("  " + " " * 8 + " ".join(f"{s:>5s}" for s in short))
    for s, row in zip(short, result["confusion"]["k5"]):
        lines.append(f"  {s:>8s}" + " ".join(f"{v:5d}" for v in row))
    lines.append("opposite-direction confusions: " + ", ".join(f"{k} {v}" for k, v in result["opposite_confusions"].items()))
    if result.get("n_missed"):
        lines.append(f"missed test instances (no cluster in the motion window): {result['n_missed']}")
    return "\n".join(lines)


_SHORT = {"away": "away", "towards": "twd", "left_to_right": "L>R", "right_to_left": "R>L",
          "diagonal_left_to_right": "dL>R", "diagonal_right_to_left": "dR>L", "stationary": "stat"}


def _short(label: str) -> str:
    return _SHORT.get(label, label)


def _plots(result: dict, outdir: Path) -> tuple[str, str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = result["confusion"]["labels"]
    fig, ax = plt.subplots(figsize=(7, 5.5))
    markers = "o^s*DPX"
    for i, lab in enumerate(labels):
        pts = [(s["x_slope_mps"], s["y_slope_mps"]) for s in result["samples"]
               if s["label"] == lab and s["x_slope_mps"] is not None]
        if pts:
            a = np.array(pts)
            ax.scatter(a[:, 0], a[:, 1], s=18, marker=markers[i % len(markers)], label=f"{i + 1}. {lab}", alpha=0.8)
    ax.axhline(0, color="0.7", lw=0.8)
    ax.axvline(0, color="0.7", lw=0.8)
    ax.set_xlabel("x-t slope (m/s)")
    ax.set_ylabel("y-t slope (m/s)")
    ax.set_title("ir-direction: feature space (cf. dissertation Fig. 6)")
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    f1 = "ir_direction_features.png"
    fig.savefig(outdir / f1, dpi=110)
    plt.close(fig)

    cm = np.array(result["confusion"]["k5"])
    fig, ax = plt.subplots(figsize=(6.2, 5.2))
    ax.imshow(cm, cmap="Blues")
    for i in range(cm.shape[0]):
        for j in range(cm.shape[1]):
            ax.text(j, i, str(cm[i, j]), ha="center", va="center",
                    color="white" if cm[i, j] > cm.max() / 2 else "black", fontsize=9)
    short = [_short(lab) for lab in labels]
    ax.set_xticks(range(len(labels)), short, rotation=45)
    ax.set_yticks(range(len(labels)), short)
    ax.set_xlabel("predicted")
    ax.set_ylabel("actual")
    ax.set_title(f"ir-direction: confusion matrix, kNN k=5 (accuracy {100 * result['accuracy']['5']:.1f} %)")
    fig.tight_layout()
    f2 = "ir_direction_confusion.png"
    fig.savefig(outdir / f2, dpi=110)
    plt.close(fig)
    return f1, f2


TARGET_ACCURACY_K5 = 0.95
"""The testbed's target accuracy (fraction) at k=5; the dissertation reached 0.936."""


def _intro_and_table2(result: dict) -> list[str]:
    """The section's opening paragraph and Table 2 (accuracy by k)."""
    lines = [
        "## ir-direction",
        "",
        "Section 2.3: motion direction of one person from three IR range sensors (0.5 ft apart, 2.42 ft up, "
        "wall at 12.5 ft), by histogram-seeded iterative range clustering (Eq. 2, 2 ft separation), "
        "time-domain merging (Eq. 3, read as 0.8 ft per 100 ms tick = 2.44 m/s), the x-t and y-t "
        "line-fit slopes of the motion's cluster as features, and kNN. "
        f"{result['per_class']} simulated 10 s instances per class (PyBullet walkers of varied height, girth, "
        f"speed 0.5-1.8 m/s and path), split 50/50 ({result['n_train']} train / {result['n_test']} test), "
        f"seed {result['seed']}.",
        "",
        "**Table 2 -- classification accuracy** (testbed: the test half; 5-fold cross-validation on the training "
        "half; and the test half with the dissertation's unscaled slopes. The dissertation's text calls its "
        "Table 2 the results \"on the training data\" after 5-fold cross-validation.)",
        "",
        "| classifier | dissertation | testbed | testbed 5-fold CV | testbed, unscaled slopes |",
        "| --- | --- | --- | --- | --- |",
    ]
    for k in KS:
        unscaled = result.get("accuracy_unscaled", {}).get(str(k))
        lines.append(f"| kNN, k={k} | {100 * PAPER_ACCURACY[str(k)]:.1f} % | {100 * result['accuracy'][str(k)]:.1f} % "
                     f"| {100 * result['cv_accuracy'][str(k)]:.1f} % | "
                     + ("-" if unscaled is None else f"{100 * unscaled:.1f} %") + " |")
    return lines


def _table3(result: dict) -> list[str]:
    """Table 3: the k=5 confusion matrix, the dissertation's count beside the testbed's."""
    labels = result["confusion"]["labels"]
    lines = [
        "",
        "**Table 3 -- confusion matrix, kNN k=5** (rows actual, columns predicted; the dissertation's count / the "
        "testbed's count; classes 1-7 = " + ", ".join(f"{i + 1} `{lab}`" for i, lab in enumerate(labels)) + ")",
        "",
        "| actual \\ predicted | " + " | ".join(str(i + 1) for i in range(len(labels))) + " |",
        "| --- |" + " --- |" * len(labels),
    ]
    for i, lab in enumerate(labels):
        cells = [f"{PAPER_CONFUSION_K5[i][j]} / {result['confusion']['k5'][i][j]}" for j in range(len(labels))]
        lines.append(f"| {i + 1} `{lab}` | " + " | ".join(cells) + " |")
    return lines


def _figures_and_target(result: dict, f1: str, f2: str) -> list[str]:
    """The two plots, the target line, the opposite-direction confusions and the errors at k=5."""
    acc5 = result["accuracy"]["5"]
    opp_total = sum(result["opposite_confusions"].values())
    lines = [
        "",
        "| feature space (cf. Fig. 6) | confusion matrix, k=5 (cf. Table 3) |",
        "| --- | --- |",
        f"| ![feature space]({f1}) | ![confusion matrix]({f2}) |",
        "",
        f"Target: accuracy at k=5 >= {100 * TARGET_ACCURACY_K5:.0f} % [dissertation {100 * PAPER_ACCURACY['5']:.1f} %] "
        f"-- **{'met' if acc5 >= TARGET_ACCURACY_K5 else 'missed'}** ({100 * acc5:.1f} %). Opposite directions confused: "
        + ", ".join(f"{k.replace('<->', ' / ')} {v}" for k, v in result["opposite_confusions"].items())
        + (" -- never, as in Table 3." if opp_total == 0 else " -- **the dissertation never confused these**."),
    ]
    if result.get("n_missed"):
        lines.append(f"{result['n_missed']} test instance(s) produced no cluster in the motion window and count as errors.")
    labels = result["confusion"]["labels"]
    cm = result["confusion"]["k5"]
    off = sorted(((cm[i][j], labels[i], labels[j]) for i in range(len(labels)) for j in range(len(labels))
                  if i != j and cm[i][j] > 0), reverse=True)
    off_text = ", ".join(f"`{a}` as `{b}` {n}" for n, a, b in off) if off else "none"
    return lines + ["", f"Errors at k=5 (actual as predicted): {off_text}."]


def _comment(result: dict) -> list[str]:
    """The closing comment: the documented choices and why some classes are easy here."""
    unscaled = result.get("accuracy_unscaled", {}).get("5")
    return [
        "",
        "Comment: the method is the dissertation's, with three documented choices: Eq. 3 is read as 0.8 ft per "
        "100 ms tick (a 2.44 m/s walker) applied to the nearest pair of readings of two range clusters; each "
        "cluster is pruned of readings more than 0.5 m off its robust (Theil-Sen) y-t line -- the simulated "
        "3.5 deg beam returns in-between ranges where it straddles a body edge and the wall, and these tilt the "
        "least-squares slopes of a crossing that lasts only a few 100 ms samples; and the two slopes are "
        "standardised before the kNN"
        + (f" (on the raw slopes, as in the dissertation, k=5 gives {100 * unscaled:.1f} %)" if unscaled is not None else "")
        + ". The synthetic people walk perfectly straight at constant speed, and the instance's cluster comes "
        "from the 1 s window centred on the known middle of the motion (the dissertation picked the second of "
        "the motion by hand), so `away`, `towards` and `stationary` are nearly trivial here. As in Table 3 the "
        "remaining errors are between a straight and a diagonal crossing in the same lateral direction, and "
        "between a slow diagonal (whose 45 deg body covers several beams at once, flattening its x-t slope) "
        "and walking straight away/towards. The 0.5 m pruning tolerance (10-fold cross-validation on the data set "
        "of seed 7) and the standardisation (seeds 7 and 11) were chosen on data sets of other seeds, not on "
        "this one.",
        "",
    ]


def report(result: dict, outdir) -> str:
    """Write the two plots into ``outdir``; the Markdown section ``## ir-direction``."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    f1, f2 = _plots(result, outdir)
    return "\n".join(_intro_and_table2(result) + _table3(result) + _figures_and_target(result, f1, f2)
                     + _comment(result))
