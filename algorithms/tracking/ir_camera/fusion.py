""":class:`IRCameraTracker`: the section 2.5 algorithm box -- IR-guided camera tracking with failure detection
and restart.

Every frame: the IR tracker (step 2) runs on the readings since the previous frame and its estimate is
projected into the image. Then, while the camera tracker is on (step 3):

* predict the particles (Eqs. 14-15) and compute every patch's distances to the reference;
* ``ir_camera_overlap`` (Eq. 16) = the fraction of particles whose patch contains the projected IR point
  (0 when the IR estimate is stale: no point passed its gate for ``ir_stale_s``),
  ``patch_matches`` (Eq. 17) = the fraction whose patch matches the reference (``d_ref < thresh_match_ref``).
  Eqs. 16-17 are images missing from the text; this is our reading of the prose around them;
* ``patch_matches > thresh_patch_matches`` and ``ir_camera_overlap > thresh_ir_camera_overlap``: weights by
  Eq. 18 (colour x HOG x IR proximity); ``patch_matches`` above but the overlap not: Eq. 19 (colour x HOG,
  the IR ignored because the sensors disagree); then resample and output the weighted mean;
* otherwise the object is lost (a failure is counted) and the search begins in the same frame.

The search (the algorithm box's do-while): each frame, the IR estimate is the object's location (the box is
placed there, status ``"occluded"``; a stale IR estimate does not "belong to an object", and the camera
tracker's last estimate takes its place), ``n_search_patches`` patches are drawn around it, and if the best one's
``d_ref <= thresh_restart`` the camera tracker restarts on it (mode ``"restarted"``). After
``max_iterations`` frames without such a match the object is reported lost (status ``"lost"``, no box).
"Quit" is read as a report, not an end: the tracker goes on searching (and can still restart) unless
``quit_when_lost`` is set, in which case it stops searching for good and reports lost from then on.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from algorithms.tracking.ir_camera.camera_tracker import CameraPF
from algorithms.tracking.ir_camera.common import IRCameraTrackerBase, IRView
from algorithms.tracking.ir_camera.features import Reference, match_distance
from algorithms.tracking.ir_camera.state import IRCameraState
from sensors.records import CameraFrame, IRReading


class IRCameraTracker(IRCameraTrackerBase):
    """The fused IR-camera tracker of section 2.5.

    ``IRCameraTracker(rig, camera="c920", params=IRCameraParams(), rng=... | seed=...)``; ``init(frame,
    box_xyxy, point_rig_m=(x_right_m, y_forward_m))``; ``update(frame, ir) -> IRCameraState`` with ``ir`` the
    readings of the frame interval (previous frame's t, this frame's t].
    """

    def _start(self, frame: CameraFrame, box) -> None:
        self.reference = Reference.of_box(frame.image, box, self.layout)
        centre = np.array([0.5 * (box[0] + box[2]), 0.5 * (box[1] + box[3])])
        self.cam = CameraPF(self.layout, self.reference, self.params, self.rng).start(centre)
        self.last_centre = centre
        self.searching, self.quit = False, False
        self.search_frames = self.failures = self.restarts = 0

    def update(self, frame: CameraFrame, ir: Sequence[IRReading] = ()) -> IRCameraState:
        dt, view = self._begin(frame, ir)
        if self.searching:
            return self._search(frame.image, view, math.nan, math.nan)
        return self._track(frame.image, view, dt)

    def _counts(self) -> dict:
        return {"failures": self.failures, "restarts": self.restarts}

    def _track(self, image: np.ndarray, view: IRView, dt: float) -> IRCameraState:
        p = self.params
        self.cam.predict(dt)
        d_ref = self.cam.measure(image)
        matches = float(np.mean(d_ref < p.thresh_match_ref))
        overlap = 0.0
        if view.guide_px is not None:
            overlap = float(np.mean(self.layout.contains(self.cam.centres, view.guide_px)))
        if not matches > p.thresh_patch_matches:
            self.failures += 1
            self.searching, self.search_frames = True, 0
            return self._search(image, view, overlap, matches)
        eq18 = overlap > p.thresh_ir_camera_overlap
        self.cam.weigh(view.guide_px if eq18 else None)
        self.last_centre = self.cam.resample_estimate()
        return self._state(self.layout.box(self.last_centre), "tracking", "eq18" if eq18 else "eq19", view,
                           ir_camera_overlap=overlap, patch_matches=matches, **self._counts())

    def _search(self, image: np.ndarray, view: IRView, overlap: float, matches: float) -> IRCameraState:
        """One frame of the lost state: place the box at the IR estimate, search patches around it."""
        p = self.params
        centre = self._in_image(view.guide_px if view.guide_px is not None else self.last_centre)
        if self.quit:
            return self._state(None, "lost", "lost", view, ir_camera_overlap=overlap, patch_matches=matches,
                               search_frames=self.search_frames, **self._counts())
        cands = centre + p.search_std_px * self.rng.standard_normal((p.n_search_patches + 1, 2))
        cands[0] = centre
        d = match_distance(*self.reference.distances(image, cands, self.layout))
        best = int(np.argmin(d))
        search = {"search_distance": float(d[best]), "ir_camera_overlap": overlap,
                  "patch_matches": float(np.mean(d < p.thresh_match_ref)) if math.isnan(matches) else matches}
        if d[best] <= p.thresh_restart:
            self.cam.start(cands[best])
            self.searching, self.last_centre = False, cands[best]
            self.restarts += 1
            frames, self.search_frames = self.search_frames, 0
            return self._state(self.layout.box(cands[best]), "tracking", "restarted", view, search_frames=frames,
                               **search, **self._counts())
        self.search_frames += 1
        if self.search_frames < p.max_iterations:
            return self._state(self.layout.box(centre), "occluded", "lost", view, search_frames=self.search_frames,
                               **search, **self._counts())
        self.quit = p.quit_when_lost
        return self._state(None, "lost", "lost", view, search_frames=self.search_frames, **search, **self._counts())
