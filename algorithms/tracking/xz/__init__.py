"""Section 3: the x-z particle-filter tracker on RGB-D frames, through occlusion.

* :mod:`~algorithms.tracking.xz.tracker` -- :class:`XZTracker`, the frame loop;
* :mod:`~algorithms.tracking.xz.params` -- :class:`XZTrackerParams`, every parameter with its unit;
* :mod:`~algorithms.tracking.xz.preprocess` -- floor removal, downsampling, colour bins;
* :mod:`~algorithms.tracking.xz.geometry` -- the downsampled grid and its projections;
* :mod:`~algorithms.tracking.xz.size` -- the target's size by depth and its updates;
* :mod:`~algorithms.tracking.xz.candidates` -- candidates from depth slices;
* :mod:`~algorithms.tracking.xz.gating` -- two-step gating, the reference appearance model;
* :mod:`~algorithms.tracking.xz.occlusion` -- Eq. 21, occluder tracks, the visible part, coasting;
* :mod:`~algorithms.tracking.xz.appearance` -- size-by-depth table, histograms, part model.
"""

from algorithms.tracking.xz.params import XZTrackerParams
from algorithms.tracking.xz.tracker import XZTracker

__all__ = ["XZTracker", "XZTrackerParams"]
