"""The highway scene as a Source (sim/highway/source.py): truth, camera frame and radar scan per frame."""

from __future__ import annotations

import numpy as np


def test_highway_source_emits_truth_camera_frame_and_radar_scan(repo):
    from sensors.records import CameraFrame, GroundTruth, RadarScan
    from sensors.source import Source
    from sim.highway.config import load_scenario
    from sim.highway.source import HighwaySource

    src = HighwaySource(load_scenario(repo / "scenarios" / "highway" / "occluded_vehicle.toml"))
    assert isinstance(src, Source)
    src.reset(seed=1)
    recs = src.step()
    src.close()
    frames = [r for r in recs if isinstance(r, CameraFrame)]
    scans = [r for r in recs if isinstance(r, RadarScan)]
    truths = [r for r in recs if isinstance(r, GroundTruth)]
    assert len(frames) == 1 and len(scans) == 1 and truths
    assert frames[0].image.shape == (480, 640, 3) and frames[0].detections
    hidden = next(g for g in truths if g.staged == "hidden")
    assert hidden.image.visible_fraction < 0.05 and hidden.radar.returns
    # the hidden car's echo is in the range profile: a peak near its range
    i = int(np.argmin(np.abs(scans[0].range_bins_m - hidden.radar.range_m)))
    assert scans[0].profile[i - 2:i + 3].max() > 10 * np.median(scans[0].profile)
