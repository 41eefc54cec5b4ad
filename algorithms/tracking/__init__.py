"""Trackers -- the particle-filter core plus a motion model and a likelihood: :mod:`.base` (the ``TrackState``
record and the ``Tracker`` protocol of the image trackers), :mod:`.ir_array` (section 2.4, feedback-corrected and
fixed-model filters along an IR array), :mod:`.xz` (section 3, the x-z RGB-D tracker through occlusion) and
:mod:`.rgb` (the x-y colour-histogram PF and OpenCV MIL baselines)."""
