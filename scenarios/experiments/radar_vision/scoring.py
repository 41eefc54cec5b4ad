"""Scoring one scene: the three methods' associations against the truth, and the tallies that add up to the
run's metrics.

Per detected vehicle (false-alarm detections are scored separately): each radar return is owned by the
vehicle whose true radar range is within ``RETURN_TOL_M`` of it, one-to-one, or by nobody
(:func:`algorithms.metrics.association.return_owners`); a detection is **correct** when it is assigned its
vehicle's own return or -- when its vehicle gave no return -- when it is left unassigned.
``false_return_rejection``: of the returns owned by no detected vehicle, the share left unassigned;
``position_error_m``: median distance between the 3-D position from the assigned range and the vehicle's
true rear-face centre (m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from algorithms.association.ground_plane import ground_plane_depth, ground_plane_range, ground_plane_sigma
from algorithms.association.hungarian import associate_hungarian
from algorithms.association.positions import positions_3d
from algorithms.association.rank_constrained import associate_rank_constrained
from algorithms.association.rcs_prior import RcsPrior
from algorithms.metrics.association import return_owners
from scenarios.experiments.radar_vision.config import EXTENSION, GP_DEFAULTS, GP_FIXED, METHODS
from scenarios.experiments.radar_vision.harness import scene_returns
from scenarios.experiments.radar_vision.tally import Tally
from sensors.records import GroundTruth, Pose
from sim.highway.scenes import Scene


def rear_centre_rig(g: GroundTruth, ego: Pose) -> np.ndarray:
    """Rig-frame centre of the rear face's bottom edge (m, on the road): the truth for a detection's
    3-D position (``positions_3d`` back-projects the box's bottom-centre pixel)."""
    L = g.size_m[0]
    c, s = math.cos(g.heading_rad), math.sin(g.heading_rad)
    p = np.array(g.position_m) + np.array([-c * L / 2, -s * L / 2, 0.0])
    return ego.inverse().apply(p)


def ground_plane_depths(boxes: np.ndarray, size_const: float, intrinsics, extrinsics, radar_position_m=None,
                        cue: str = "depth"):
    """Depth (m, from the radar) of each box for the extension. ``cue="depth"``: where its bottom-centre ray
    meets the road (z = 0 in the rig frame; ``ground_plane_depth``); ``cue="range"``: the predicted radar
    range, horizontal distance to the nearest point of the road segment under the box's bottom edge
    (``ground_plane_range``, needs ``radar_position_m``). A box whose bottom is at or above the horizon
    falls back to the size-law depth ``sqrt(const / area)`` (``size_const`` px^2 m^2)."""
    b = np.asarray(boxes, dtype=float).reshape(-1, 4)
    if not len(b):
        return np.zeros(0)
    if cue == "range":
        d = np.asarray(ground_plane_range(b, intrinsics, extrinsics, radar_position_m=radar_position_m), dtype=float)
    else:
        d = np.asarray(ground_plane_depth(b, intrinsics, extrinsics, radar_position_m=radar_position_m), dtype=float)
    v = np.sqrt(size_const / ((b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])))
    d = np.where(np.isfinite(d), d, v)
    return np.maximum(d, 0.1)


def extension_kwargs(par: dict, depth: np.ndarray, boxes: np.ndarray, returns, intrinsics, extrinsics,
                     rcs_prior=None, memo: dict | None = None) -> dict:
    """Keyword arguments of ``associate_rank_constrained`` for extension parameters ``par`` (a ``GP_GRID``
    entry) given the cue's depths ``depth`` (m) and the ``returns`` (``(ranges_m, amplitudes)``); the
    amplitude cue (``amp_weight`` > 0) needs ``rcs_prior`` (an ``RcsPrior`` or its ``to_dict()``), learned on
    calibration scenes. ``memo``: a dict kept by a caller that scores many candidates on one scene (the same
    boxes, returns and prior): the depth st. devs and the amplitude cue's pair costs, which depend on a few of
    a candidate's parameters only, are then computed once per scene."""
    memo = {} if memo is None else memo
    kw = {"depth_m": depth, "rank_by": par["rank_by"], "cost": par["cost"], "skip_cost": par["skip_cost"]}
    if par["cost"] == "normalized":
        key = ("sigma_m", par["cue"], par["sigma_px"], par["sigma_0_m"])
        if key not in memo:
            memo[key] = ground_plane_sigma(depth, intrinsics, float(extrinsics.position_m[2]),
                                           sigma_px=par["sigma_px"], sigma_0_m=par["sigma_0_m"])
        kw["sigma_m"] = memo[key]
    w = par.get("amp_weight") or 0.0
    if w > 0:
        if rcs_prior is None:
            raise ValueError("the amplitude cue (amp_weight > 0) needs a fitted RcsPrior")
        ranges, amps = returns
        if not (len(boxes) and len(ranges)):
            kw["pair_cost"] = np.zeros((len(boxes), len(ranges)))
        else:
            if "pair_cost" not in memo:
                prior = rcs_prior if isinstance(rcs_prior, RcsPrior) else RcsPrior.from_dict(rcs_prior)
                memo["pair_cost"] = prior.pair_cost(boxes, ranges, amps, intrinsics.fy)
            kw["pair_cost"] = w * memo["pair_cost"]
    return kw


class EpisodeLabels:
    """Cluster labels for the bootstrap: frames of one traffic episode (0.3 s apart, the same vehicles) are
    one cluster. A scene starts a new episode of its type when its time does not follow the type's last."""

    def __init__(self):
        self.last_t: dict[str, float] = {}
        self.count: dict[str, int] = {}

    def label(self, scene: Scene) -> tuple[str, int]:
        st = scene.scene_type
        if st not in self.last_t or scene.t <= self.last_t[st]:
            self.count[st] = self.count.get(st, -1) + 1
        self.last_t[st] = scene.t
        return (st, self.count[st])


@dataclass
class _Truth:
    """What one scene's truth says about its returns and detections."""

    ranges: np.ndarray                  # the scan's return ranges (m)
    owners: list                        # owner vehicle id of each return, or None
    owner_of: dict                      # vehicle id -> index of its return
    truth_by_id: dict
    true_range: dict                    # vehicle id -> true radar range (m), vehicles that return
    detected_ids: set
    extra: list = field(default_factory=list)  # returns of no detected vehicle

    @classmethod
    def of(cls, scene: Scene, sources) -> "_Truth":
        ranges = np.array([d.range_m for d in scene.scan.detections], dtype=float)
        owners = return_owners(ranges, scene.radar_true_ranges_m, scene.radar_ids)
        detected = {s for s in sources if s is not None}
        return cls(ranges, owners, {o: k for k, o in enumerate(owners) if o is not None},
                   {g.object_id: g for g in scene.truths},
                   {i: float(r) for i, r in zip(scene.radar_ids, scene.radar_true_ranges_m)}, detected,
                   [k for k, o in enumerate(owners) if o is None or o not in detected])


def score_scene(scene: Scene, boxes: np.ndarray, sources: list[str | None], size_const: float, intrinsics,
                extrinsics, radar_position_m=None, skip_cost=None, extension: dict | None = None,
                cluster=None) -> tuple[Tally, dict]:
    """Associate with the three methods (``METHODS``) and score one scene; also returns the associations.

    ``boxes`` (n, 4) px with their ``sources`` (vehicle id, ``None`` = false alarm); ``size_const`` px^2 m^2;
    ``skip_cost`` applies to the two Eq. 29 methods; ``extension`` (a ``GP_GRID`` entry, default ``GP_FIXED``,
    with ``rcs_prior`` for the amplitude cue) parametrises ``EXTENSION``. ``cluster``: the label of the
    scene's cluster for the bootstrap intervals (scenes of one episode or one scenario file share a label;
    ``None``: the scene is its own cluster).
    """
    ext = {**GP_FIXED, **GP_DEFAULTS, **(extension or {})}
    boxes = np.asarray(boxes, dtype=float).reshape(-1, 4)
    cues = {c: ground_plane_depths(boxes, size_const, intrinsics, extrinsics, radar_position_m, c)
            for c in ("depth", "range")}
    runs = (("rank_constrained", associate_rank_constrained, {"skip_cost": skip_cost}),
            ("hungarian", associate_hungarian, {"skip_cost": skip_cost}),
            (EXTENSION, associate_rank_constrained, extension_kwargs(ext, cues[ext["cue"]], boxes, scene_returns(scene),
                                                                     intrinsics, extrinsics, ext.get("rcs_prior"))))
    tally = Tally(scenes=1)
    tr = _Truth.of(scene, sources)
    tally.detected = sum(s is not None for s in sources)
    tally.false_alarm_dets = sum(s is None for s in sources)
    tally.extra_returns = len(tr.extra)
    staged = [i for i, s in enumerate(sources) if s is not None and tr.truth_by_id[s].staged in
              ("near_car", "far_big")]
    tally.staged_total = len(staged)
    assocs = {}
    for m, fn, kw in runs:
        a = fn(tr.ranges, boxes, size_const, **kw)
        assocs[m] = a
        d2r = np.asarray(a.detection_to_return, dtype=int).reshape(-1)
        assigned = set(int(k) for k in d2r if k >= 0)
        tally.rejected[m] = sum(k not in assigned for k in tr.extra)
        ok_det = _score_detections(tally, m, d2r, sources, tr, cues)
        tally.staged_correct[m] = sum(int(d2r[i] == tr.owner_of.get(sources[i], -1)) for i in staged)
        if m == "rank_constrained" and not all(ok_det):
            _classify_rank_errors(tally, a, ok_det, sources, tr)
        sel = [i for i, s in enumerate(sources) if s is not None and d2r[i] >= 0]
        if sel:
            pts = np.asarray(positions_3d(boxes[sel], tr.ranges[d2r[sel]], intrinsics, extrinsics,
                                          radar_position_m=radar_position_m), dtype=float)
            for j, i in enumerate(sel):
                truth = rear_centre_rig(tr.truth_by_id[sources[i]], scene.ego_pose)
                tally.pos_err[m].append(float(np.linalg.norm(pts[j] - truth)))
    tally.clusters.append((cluster, tally.detected, [tally.correct[m] for m in METHODS]))
    return tally, {"ranges": tr.ranges, "owners": tr.owners, "assoc": assocs}


def _score_detections(tally: Tally, m: str, d2r: np.ndarray, sources, tr: _Truth, cues: dict) -> list[bool]:
    """Count method ``m``'s correct detections and false alarms given a range; for the extension also its
    cues' errors and the kind of each wrong association. Returns correct-or-not of each vehicle detection."""
    ok_det = []
    for i, s in enumerate(sources):
        if s is None:
            tally.false_alarm_assigned[m] += int(d2r[i] >= 0)
            continue
        ok = d2r[i] == tr.owner_of.get(s, -1)
        ok_det.append(ok)
        tally.correct[m] += int(ok)
        if m == EXTENSION and s in tr.true_range:
            tally.cue_err.append((tr.true_range[s], float(cues["depth"][i]) - tr.true_range[s],
                                  float(cues["range"][i]) - tr.true_range[s]))
            if not ok:
                tally.ext_wrong_range.append(tr.true_range[s])
        if m == EXTENSION and not ok:
            got = int(d2r[i])
            kind = ("silent_vehicle_took_a_return" if s not in tr.owner_of else
                    "left_unassigned_despite_own_return" if got < 0 else
                    "took_unowned_return" if tr.owners[got] is None else
                    "took_another_detected_vehicles_return" if tr.owners[got] in tr.detected_ids else
                    "took_undetected_vehicles_return")
            tally.ext_errors[kind] += 1
    return ok_det


def _classify_rank_errors(tally: Tally, a, ok_det: list[bool], sources, tr: _Truth) -> None:
    """Count each wrong rank-constrained association under the first cause (``config.ERROR_KINDS``) that applies."""
    order = [i for i in np.asarray(a.order, dtype=int) if sources[i] in tr.owner_of]
    true_r = np.array([tr.ranges[tr.owner_of[sources[i]]] for i in order])
    contradicts = bool(np.any(np.diff(true_r) < 0))
    det_r = [tr.ranges[tr.owner_of[s]] for s in sources if s in tr.owner_of]
    nearer = bool(det_r) and any(r < min(det_r) and (o is None or o not in tr.detected_ids)
                                 for r, o in zip(tr.ranges, tr.owners))
    for ok, s in zip(ok_det, [s for s in sources if s is not None]):
        if ok:
            continue
        kind = ("vehicle_gave_no_return" if s not in tr.owner_of else "box_order_contradicts_ranges"
                if contradicts else "undetected_return_nearer" if nearer else "other")
        tally.errors[kind] += 1

