"""The report's figures: the size-law calibration (Figs. 27-28), the learned RCS priors, annotated example
scenes (Figs. 29-30) and range profiles with their CFAR threshold (Fig. 31), as PNG files.

:func:`plots` draws what the result holds; example scenes come with the result's artefacts (a result read
back from JSON has none, and gets the calibration figure only).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from algorithms.association.rcs_prior import RcsPrior
from algorithms.detection.cfar import CFARDetector
from scenarios.experiments.radar_vision.config import EXTENSION, METHODS, SCENE_TYPES
from sensors.atomic import atomic_write_bytes
from sim.highway.camera import ForwardCamera
from sim.highway.config import default_rig
from sim.highway.scenes import Scene
from sim.physics.radar import RadarModel, RadarParams

EXAMPLE_ORDER = ("same_size_cars", "occluded_vehicle", "mixed_cars_trucks", "radar_miss")
"""The order of the example scenes in the figures."""


def plots(result: dict, outdir: Path, artefacts: dict | None = None) -> list[tuple[str, str]]:
    """Draw the figures into ``outdir``; ``[(title, file name)]`` of those drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    artefacts = artefacts or {}
    figs = []

    def save(fig, name, title):
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
        plt.close(fig)
        atomic_write_bytes(outdir / name, buf.getvalue())
        figs.append((title, name))

    _calibration(result["calibration"], plt, save)
    _rcs_priors(result, artefacts.get("rcs_samples") or {}, plt, save)
    art = artefacts.get("truth")
    if not art or not art.get("examples"):
        return figs
    examples = art["examples"]
    hog = (artefacts.get("hog") or {}).get("examples") if result.get("hog") else None
    try:
        _scenes(examples, hog, plt, save)
    except Exception as exc:  # plots are illustrations; the metrics stand without them
        import warnings

        warnings.warn(f"radar-vision: scene figures not drawn ({type(exc).__name__}: {exc})")
    _range_profiles(result, examples, plt, save)
    return figs


def _calibration(cal: dict, plt, save) -> None:
    """Size against range and size x range^2 of the calibration target (Figs. 27-28)."""
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    r_, s_ = np.array(cal["ranges_m"]), np.array(cal["sizes_px2"])
    ax[0].plot(r_, s_, "o-")
    rr = np.linspace(r_.min(), r_.max(), 100)
    ax[0].plot(rr, cal["size_constant_px2_m2"] / rr**2, "--", label="const / range$^2$")
    ax[0].set_xlabel("range (m)")
    ax[0].set_ylabel("size (px$^2$)")
    ax[0].set_title("Size versus distance (cf. Fig. 27)")
    ax[0].legend()
    ax[1].plot(np.arange(len(r_)), s_ * r_**2, "o-")
    ax[1].axhline(cal["size_constant_px2_m2"], ls="--", color="k")
    ax[1].set_ylim(0, 1.3 * np.max(s_ * r_**2))
    ax[1].set_xlabel("observation number")
    ax[1].set_ylabel("size x range$^2$ (px$^2$ m$^2$)")
    ax[1].set_title("Size x distance$^2$ = constant (cf. Fig. 28)")
    save(fig, "radar_vision_calibration.png", "Size-law calibration")


def _rcs_priors(result: dict, samples: dict, plt, save) -> None:
    """Apparent RCS against physical height on the calibration scenes (``samples``: (swerling, scans) ->
    (heights_m, rcs_db)), with the learned prior, per radar model."""
    panels = [("Swerling 0 (class-mean RCS), one scan", result.get("extension"), 0, result.get("radar_scans", 1))]
    for key in ("fluctuation_check", "fluctuation_check_integrated"):
        fc = result.get(key)
        if fc:
            k = fc.get("radar_scans", 1)
            panels.append((f"Swerling 1, {'one scan' if k <= 1 else f'{k} scans integrated'}", fc.get("extension"),
                           1, k))
    panels = [(t, e["rcs_prior"], samples[(sw, k)]) for t, e, sw, k in panels
              if e and e.get("rcs_prior") and (sw, k) in samples]
    if not panels:
        return
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.6), sharey=True, squeeze=False)
    hh = np.linspace(1.0, 4.2, 200)
    for ax, (title, prior, (h, d)) in zip(axes[0], panels):
        p = RcsPrior.from_dict(prior)
        ref = float(p.predict(1.5))
        ax.plot(h, d - ref, ".", ms=3, alpha=0.4, label="labelled returns")
        ax.plot(hh, p.predict(hh) - ref, "k-", lw=2, label="learned prior (isotonic)")
        ax.fill_between(hh, p.predict(hh) - ref - p.sigma_db_, p.predict(hh) - ref + p.sigma_db_, color="k",
                        alpha=0.12, label=f"+-1 sigma ({p.sigma_db_:.1f} dB)")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("physical height from box and range (m)")
        ax.set_ylim(-20, 25)
        ax.legend(fontsize=7, loc="upper left")
    axes[0][0].set_ylabel("apparent RCS, dB re a 1.5 m tall vehicle")
    save(fig, "radar_vision_rcs_prior.png", "Amplitude cue: apparent RCS against height, learned priors")


def _scenes(examples: dict, hog: dict | None, plt, save) -> None:
    """Annotated example scenes: truth detector, the three methods side by side, the HOG detector."""
    cam = ForwardCamera(default_rig().camera[0])
    try:
        order = [st for st in EXAMPLE_ORDER if st in examples]
        fig, axes = plt.subplots(2, 2, figsize=(13, 10))
        for ax, st in zip(axes.ravel(), order):
            scene, boxes, srcs, info = examples[st]
            img = scene.image if scene.image is not None else cam.render(scene.truths, scene.ego_pose, scene.t,
                                                                         scene.lanes).image
            _annotate(ax, img, scene, boxes, srcs, info, "rank_constrained")
            ax.set_title(st.replace("_", " "))
        for ax in axes.ravel()[len(order):]:
            ax.axis("off")
        fig.suptitle("Truth-box detections with their rank-constrained radar distances (cf. Figs. 29-30); "
                     "magenta: vehicles not detected", fontsize=10)
        save(fig, "radar_vision_scenes.png", "Annotated scenes, truth detector")
        _methods_side_by_side(examples, cam, plt, save)
        if hog:
            _hog_scenes(hog, plt, save)
    finally:
        cam.close()


def _methods_side_by_side(examples: dict, cam: ForwardCamera, plt, save) -> None:
    """The mixed-traffic and radar-miss examples associated by each of the three methods."""
    rows = [st for st in ("mixed_cars_trucks", "radar_miss") if st in examples]
    if not rows:
        return
    titles = {"rank_constrained": "rank-constrained (Eq. 29)", "hungarian": "Hungarian",
              EXTENSION: "ground-plane (our extension)"}
    fig, axes = plt.subplots(len(rows), len(METHODS), figsize=(6.5 * len(METHODS), 5 * len(rows)), squeeze=False)
    for row, st in zip(axes, rows):
        scene, boxes, srcs, info = examples[st]
        img = cam.render(scene.truths, scene.ego_pose, scene.t, scene.lanes).image
        for ax, m in zip(row, METHODS):
            if m in info["assoc"]:
                _annotate(ax, img, scene, boxes, srcs, info, m)
            else:
                ax.axis("off")
            ax.set_title(f"{st.replace('_', ' ')}: {titles[m]}")
    fig.suptitle("Rank-constrained (Eq. 29) versus plain Hungarian versus the ground-plane extension "
                 "(green = right range, red = wrong)", fontsize=10)
    save(fig, "radar_vision_mixed_vs_hungarian.png", "Rank-constrained versus Hungarian versus the ground-plane extension")


def _hog_scenes(hog: dict, plt, save) -> None:
    """The HOG run's example scenes with their rank-constrained ranges."""
    order = [st for st in SCENE_TYPES if st in hog]
    fig, axes = plt.subplots(2, 2, figsize=(13, 10))
    for ax, st in zip(axes.ravel(), order):
        scene, boxes, srcs, info = hog[st]
        _annotate(ax, scene.image, scene, boxes, srcs, info, "rank_constrained")
        ax.set_title(f"HOG: {st.replace('_', ' ')}")
    for ax in axes.ravel()[len(order):]:
        ax.axis("off")
    save(fig, "radar_vision_hog_scenes.png", "Annotated scenes, HOG detector")


def _range_profiles(result: dict, examples: dict, plt, save) -> None:
    """Each example scene's range profile with its CFAR threshold and detections (Fig. 31)."""
    order = [st for st in EXAMPLE_ORDER if st in examples]
    model = RadarModel(RadarParams.from_dict(default_rig().radar[0].params))
    cfar = CFARDetector(method=result.get("cfar", "ca"), **model.cfar_params())
    fig, axes = plt.subplots(len(order), 1, figsize=(10, 2.6 * len(order)), squeeze=False)
    for ax, st in zip(axes[:, 0], order):
        scene = examples[st][0]
        sc = scene.scan
        db = 20 * np.log10(np.maximum(sc.profile, 1e-3))
        ax.plot(sc.range_bins_m, db, lw=0.6, label="range profile")
        ax.plot(sc.range_bins_m, 20 * np.log10(np.maximum(cfar.threshold(sc.profile), 1e-3)), lw=0.8,
                label=f"{cfar.method.upper()}-CFAR threshold")
        dr = np.array([d.range_m for d in sc.detections])
        da = np.array([d.amplitude for d in sc.detections])
        if dr.size:
            ax.plot(dr, 20 * np.log10(da), "v", color="r", label="detections")
        for r0 in scene.radar_true_ranges_m:
            ax.axvline(r0, color="0.6", lw=0.5, ls=":")
        ax.set_xlim(0, min(120, sc.range_bins_m[-1]))
        ax.set_ylabel("magnitude (dB)")
        ax.set_title(st.replace("_", " ") + " (dotted: true vehicle ranges)", fontsize=9)
    axes[-1, 0].set_xlabel("range (m)")
    axes[0, 0].legend(fontsize=8, loc="upper right")
    save(fig, "radar_vision_range_profiles.png", "Radar range profiles with CFAR (cf. Fig. 31)")


def _annotate(ax, img, scene: Scene, boxes, srcs, info, method: str) -> None:
    """``img`` with each detection box in green (its own return) or red and its assigned range (m); vehicles
    that returned but were not detected dashed in magenta."""
    import matplotlib.patches as mpatches

    ax.imshow(img)
    ax.axis("off")
    assoc = info["assoc"][method]
    d2r = np.asarray(assoc.detection_to_return, dtype=int).reshape(-1)
    owners = info["owners"]
    owner_of = {o: k for k, o in enumerate(owners) if o is not None}
    for i, b in enumerate(boxes):
        ok = srcs[i] is not None and d2r[i] == owner_of.get(srcs[i], -1)
        col = "lime" if ok else "red"
        ax.add_patch(mpatches.Rectangle((b[0], b[1]), b[2] - b[0], b[3] - b[1], fill=False, ec=col, lw=1.2))
        txt = f"{info['ranges'][d2r[i]]:.1f} m" if d2r[i] >= 0 else "unassigned"
        ax.text(b[0], b[1] - 2, txt, color=col, fontsize=7, va="bottom",
                bbox=dict(facecolor="black", alpha=0.5, pad=0.5, lw=0))
    detected = {s for s in srcs if s is not None}
    for g in scene.truths:
        b = g.image.box_xyxy
        if b is None or g.object_id in detected or g.image.depth_m > 150:
            continue
        if g.object_id in scene.radar_ids:
            ax.add_patch(mpatches.Rectangle((b[0], b[1]), b[2] - b[0], b[3] - b[1], fill=False, ec="magenta",
                                            lw=0.8, ls="--"))
