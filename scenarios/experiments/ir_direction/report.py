"""The ``ir-direction`` report: Tables 2-3 beside the testbed's, the feature space (Fig. 6) and confusion plots."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from scenarios.experiments.ir_direction.config import KS, PAPER_ACCURACY, PAPER_CONFUSION_K5


def summary(result: dict) -> str:
    """The console text: accuracy by k beside the dissertation's, the k=5 confusion matrix, the misses
    (or the ``--select`` text)."""
    if "select" in result:
        from scenarios.experiments.ir_direction.select import select_summary

        return select_summary(result["select"]) + f"\n({result['elapsed_s']} s)"
    labels = result["confusion"]["labels"]
    lines = [
        f"ir-direction: {result['n_train']} training / {result['n_test']} test instances "
        f"({result['per_class']} per class, seed {result['seed']}, {result['elapsed_s']} s)",
    ]
    e = result.get("end_to_end")
    if e:
        lines.append(f"end-to-end (no truth at test time; motion found in {e['n'] - e['missed']}/{e['n']} test "
                     f"recordings, {e['localised']} on the true motion window):")
        for k in KS:
            lines.append(f"  k={k}: {_fmt(e['accuracy'][str(k)], e['interval'][str(k)])}  "
                         f"(raw slopes {_fmt(e['unscaled']['accuracy'][str(k)], e['unscaled']['interval'][str(k)])}, "
                         f"oracle-trained kNN {100 * e['oracle_trained']['accuracy'][str(k)]:.1f} %)")
    lines.append("oracle window (truth-centred 1 s; 5-fold CV on the training half):")
    for k in KS:
        lines.append(f"  k={k}: {_fmt(result['accuracy'][str(k)], result['accuracy_interval'][str(k)])}  (CV {100 * result['cv_accuracy'][str(k)]:.1f} %, "
                     f"unscaled slopes {100 * result['accuracy_unscaled'][str(k)]:.1f} %)"
                     f"   [paper {100 * PAPER_ACCURACY[str(k)]:.1f} %]")
    lines.append("confusion matrix, oracle window, k=5 (rows actual, columns predicted):")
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
    ax.set_title("ir-direction: feature space, oracle windows (cf. dissertation Fig. 6)", fontsize=10)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    f1 = "ir_direction_features.png"
    fig.savefig(outdir / f1, dpi=110)
    plt.close(fig)

    e2e = result.get("end_to_end")
    cm = np.array(e2e["confusion"]["k5"] if e2e else result["confusion"]["k5"])
    acc5 = e2e["accuracy"]["5"] if e2e else result["accuracy"]["5"]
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
    ax.set_title(f"ir-direction: confusion, kNN k=5, {'end-to-end' if e2e else 'oracle window'} "
                 f"({100 * acc5:.1f} %)", fontsize=10)
    fig.tight_layout()
    f2 = "ir_direction_confusion.png"
    fig.savefig(outdir / f2, dpi=110)
    plt.close(fig)
    return f1, f2


TARGET_ACCURACY_K5 = 0.95
"""The testbed's target accuracy (fraction) at k=5; the dissertation reached 0.936."""

E2E_NAME = "end-to-end (ours, no truth)"
ORACLE_NAME = "oracle window (truth-centred, as the dissertation's hand-picked second)"
STD_NAME = "standardised slopes (ours)"
RAW_NAME = "raw slopes (dissertation's features)"

TRUTH_TEXT = (
    "**Where truth is used.** End-to-end rows: not at all on a test recording -- its whole 10 s go through "
    "`depthfusion ir classify --events` (per-window clusters grouped into events, cut where the per-window "
    "label changes, refitted on their readings), the motion is the moving event with the most readings (the "
    "biggest event if none moves), and its refitted slopes are classified; a recording without any event is "
    "*missed* and counts as an error. Truth enters training only: the class labels of the training half, and "
    "its truth-centred motion windows, on which the segmenter (the kNN, k=5, whose per-window labels cut the "
    "events) is fitted -- the way `ir train` fits the shipped model. The final kNN is fitted on the training "
    "half's *end-to-end* features, so train and test go through the same pipeline (the row \"oracle-trained "
    "kNN\" instead classifies the end-to-end test features with the kNN of the motion windows). Oracle-window "
    "rows: each instance's features come from the 1 s window centred on the simulator's known middle of the "
    "motion, in training *and* test -- an oracle, kept as the secondary row it is (the dissertation picked that "
    "second by hand). Intervals: Wilson 95 % over the test instances."
)


def _fmt(acc, interval) -> str:
    from algorithms.metrics.intervals import fmt_interval

    return fmt_interval(acc, interval or (None, None))


def _rows(result: dict) -> list[tuple[str, dict, dict, str]]:
    """``(method, accuracy by k, interval by k, note)`` of every scored row, the headline first."""
    e = result.get("end_to_end") or {}
    rows = []
    if e:
        rows.append((f"{E2E_NAME}, {STD_NAME}", e["accuracy"], e["interval"], "headline"))
        if e.get("unscaled"):
            rows.append((f"{E2E_NAME}, {RAW_NAME}", e["unscaled"]["accuracy"], e["unscaled"]["interval"], ""))
        rows.append((f"{E2E_NAME} test features, oracle-trained kNN, {STD_NAME}", e["oracle_trained"]["accuracy"],
                     e["oracle_trained"]["interval"], "variant"))
    rows.append((f"{ORACLE_NAME}, {STD_NAME}", result["accuracy"], result.get("accuracy_interval", {}), "secondary"))
    if result.get("accuracy_unscaled"):
        rows.append((f"{ORACLE_NAME}, {RAW_NAME}", result["accuracy_unscaled"],
                     result.get("accuracy_unscaled_interval", {}), "secondary"))
    return rows


def _intro_and_table2(result: dict) -> list[str]:
    """The section's opening paragraph, where truth is used, and Table 2 (accuracy by k, with intervals)."""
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
        TRUTH_TEXT,
        "",
        "**Table 2 -- classification accuracy on the test half** (95 % Wilson intervals; the dissertation's "
        "figure is its Table 2, which its text calls the results \"on the training data\" after 5-fold "
        "cross-validation)",
        "",
        "| method | " + " | ".join(f"kNN, k={k}" for k in KS) + " |",
        "| --- |" + " --- |" * len(KS),
        "| dissertation (Table 2) | " + " | ".join(f"{100 * PAPER_ACCURACY[str(k)]:.1f} %" for k in KS) + " |",
    ]
    for name, acc, ci, note in _rows(result):
        label = f"**{name}**" if note == "headline" else name
        lines.append(f"| {label} | " + " | ".join(_fmt(acc[str(k)], ci.get(str(k))) for k in KS) + " |")
    lines.append(f"| {ORACLE_NAME}, {STD_NAME}: 5-fold CV on the training half (mean over folds) | "
                 + " | ".join(f"{100 * result['cv_accuracy'][str(k)]:.1f} %" for k in KS) + " |")
    e = result.get("end_to_end")
    if e:
        lines += ["", f"End-to-end counts: {e['n']} test recordings, motion found in {e['n'] - e['missed']} "
                      f"(missed {e['missed']}); the chosen event overlaps the true motion window in {e['localised']} "
                      f"(scored against truth, not used by the method); k=5 correct {e['correct']['5']}."]
    return lines


def _table3(result: dict) -> list[str]:
    """Table 3: the k=5 confusion matrix -- the dissertation's / end-to-end / oracle window."""
    labels = result["confusion"]["labels"]
    e2e = (result.get("end_to_end") or {}).get("confusion", {}).get("k5")
    what = "the dissertation's count / end-to-end / oracle window" if e2e else "the dissertation's count / oracle window"
    lines = [
        "",
        f"**Table 3 -- confusion matrix, kNN k=5, {STD_NAME}** (rows actual, columns predicted; {what}; classes "
        "1-7 = " + ", ".join(f"{i + 1} `{lab}`" for i, lab in enumerate(labels)) + ")",
        "",
        "| actual \\ predicted | " + " | ".join(str(i + 1) for i in range(len(labels))) + " |",
        "| --- |" + " --- |" * len(labels),
    ]
    for i, lab in enumerate(labels):
        cells = [" / ".join(str(v) for v in ([PAPER_CONFUSION_K5[i][j]] + ([e2e[i][j]] if e2e else [])
                                             + [result["confusion"]["k5"][i][j]])) for j in range(len(labels))]
        lines.append(f"| {i + 1} `{lab}` | " + " | ".join(cells) + " |")
    return lines


def _verdict(name: str, acc: float, ci) -> str:
    """One named verdict at k=5 against the target and the dissertation."""
    lo = ci[0] if ci and ci[0] is not None else float("nan")
    hi = ci[1] if ci and ci[1] is not None else float("nan")
    met = acc >= TARGET_ACCURACY_K5
    if lo >= TARGET_ACCURACY_K5:
        sure = "the whole interval is above it"
    elif hi < TARGET_ACCURACY_K5:
        sure = "the whole interval is below it"
    else:
        sure = f"the interval contains {100 * TARGET_ACCURACY_K5:.0f} %, so the test set cannot tell"
    vs = ("above" if lo > PAPER_ACCURACY["5"] else "below" if hi < PAPER_ACCURACY["5"] else "consistent with")
    return (f"- {name}, k=5: {_fmt(acc, ci)} -- target >= {100 * TARGET_ACCURACY_K5:.0f} % "
            f"**{'met' if met else 'missed'}** ({sure}); {vs} the dissertation's {100 * PAPER_ACCURACY['5']:.1f} %.")


def _figures_and_target(result: dict, f1: str, f2: str) -> list[str]:
    """The two plots, the named verdicts, the opposite-direction confusions and the errors at k=5."""
    opp_total = sum(result["opposite_confusions"].values())
    e = result.get("end_to_end")
    cm_name = "end-to-end" if e else "oracle window"
    lines = [
        "",
        f"| feature space, oracle windows (cf. Fig. 6) | confusion matrix, k=5, {cm_name} (cf. Table 3) |",
        "| --- | --- |",
        f"| ![feature space]({f1}) | ![confusion matrix]({f2}) |",
        "",
        "Verdicts (the first judges the headline pipeline):",
        "",
    ]
    for name, acc, ci, note in _rows(result):
        if note != "variant":
            lines.append(_verdict(name, acc["5"], ci.get("5")))
    lines += ["", "Opposite directions confused (oracle window, k=5): "
              + ", ".join(f"{k.replace('<->', ' / ')} {v}" for k, v in result["opposite_confusions"].items())
              + (" -- never, as in Table 3." if opp_total == 0 else " -- **the dissertation never confused these**.")]
    if result.get("n_missed"):
        lines.append(f"{result['n_missed']} test instance(s) produced no cluster in the oracle motion window and "
                     "count as errors.")
    labels = result["confusion"]["labels"]
    cm = e["confusion"]["k5"] if e else result["confusion"]["k5"]
    off = sorted(((cm[i][j], labels[i], labels[j]) for i in range(len(labels)) for j in range(len(labels))
                  if i != j and cm[i][j] > 0), reverse=True)
    off_text = ", ".join(f"`{a}` as `{b}` {n}" for n, a, b in off) if off else "none"
    return lines + ["", f"Errors at k=5, {cm_name} (actual as predicted): {off_text}."]


def _comment(result: dict) -> list[str]:
    """The closing comment: the documented choices, the command that re-derives them, why some classes are easy."""
    from scenarios.experiments.ir_direction.config import SELECT_COMMAND, Config

    tuning = Config.model_fields["tuning_seeds"].default
    held_out = (f"The reported seed {result['seed']} is never used for a choice" if result["seed"] not in tuning
                else f"**The reported seed {result['seed']} is one of the tuning seeds: these figures are not held out**")
    return [
        "",
        "Comment: the method is the dissertation's, with three documented choices: Eq. 3 is read as 0.8 ft per "
        "100 ms tick (a 2.44 m/s walker) applied to the nearest pair of readings of two range clusters; each "
        "cluster is pruned of readings more than 0.5 m off its robust (Theil-Sen) y-t line -- the simulated "
        "3.5 deg beam returns in-between ranges where it straddles a body edge and the wall, and these tilt the "
        "least-squares slopes of a crossing that lasts only a few 100 ms samples; and the two slopes are "
        "standardised before the kNN (the raw-slope rows above are the dissertation's plain kNN). "
        "Both choices are re-derived by the committed command "
        f"`{SELECT_COMMAND}` (default `--tuning-seeds 7,11`; it refuses the reported seed): the tolerance by "
        "10-fold cross-validation at k=5 on the data set of seed 7 among none / 0.25 / 0.5 / 0.75 / 1.0 m, the "
        "standardisation by the same on seeds 7 and 11, each candidate's end-to-end accuracy on those seeds "
        "beside. When this section was written it confirmed the standardisation (on both criteria) but picked "
        "0.75 m rather than the 0.5 m used here, by two instances in 280 of cross-validation, with every "
        "tolerance from 0.25 to 1.0 m tied end to end; the 0.5 m default (which predates the command) was kept "
        "-- its output, not this sentence, is the record. "
        f"{held_out}. The synthetic people walk perfectly straight "
        "at constant speed, so `away`, `towards` and `stationary` are nearly trivial with the oracle window. As in "
        "Table 3 the remaining errors are between a straight and a diagonal crossing in the same lateral "
        "direction, and between a slow diagonal (whose 45 deg body covers several beams at once, flattening its "
        "x-t slope) and walking straight away/towards. End to end, a spurious single sample (the simulated "
        "sensor's 1 % spurious readings) just before a crossing can join the motion's event when it is within "
        "Eq. 3's reach and the 0.5 m tolerance, and tilt its slopes: `scenarios/ir/left_to_right.toml` generated "
        "with `--seed 3` is classified `away` by `ir classify --events` for that reason (a 1.40 m reading of "
        "`ir_right` 0.3 s before the body reaches the beams).",
        "",
    ]


def report(result: dict, outdir) -> str:
    """Write the two plots into ``outdir``; the Markdown section ``## ir-direction``."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    if "select" in result:               # a --select run: its choices as text, no plots
        return "## ir-direction --select\n\n```\n" + summary(result) + "\n```\n"
    f1, f2 = _plots(result, outdir)
    return "\n".join(_intro_and_table2(result) + _table3(result) + _figures_and_target(result, f1, f2)
                     + _comment(result))
