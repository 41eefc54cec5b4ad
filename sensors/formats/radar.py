"""Range-only radar scans on disk.

A dataset's radar stream of radar ``<sensor>`` lives in ``radar/<sensor>/``::

    index.csv          scan, t                      (one row per scan, time in s)
    range_bins_m.npy   (n_bins,) float64            centre range of each profile bin (m)
    profiles.npy       (n_scans, n_bins) float32    pulse-compressed magnitude per bin (linear)
    detections.csv     scan, t, range_m, amplitude  the detector's (e.g. CFAR's) returns

and the manifest's ``streams.radar.<sensor>`` names the four files and holds the
scan and bin counts. ``.npy`` files are read with ``allow_pickle=False``. Readers
check shapes, times and values (NaN, negative ranges, unknown scan numbers) and
raise :class:`sensors.InputError` naming the file (and line).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Iterator

import numpy as np

from sensors.errors import InputError
from sensors.records import RadarDetection, RadarScan
from sensors.validation import csv_rows, csv_table, dataset_path

INDEX_COLUMNS = ("scan", "t")
DETECTION_COLUMNS = ("scan", "t", "range_m", "amplitude")


def write_radar_stream(dataset_dir: str | Path, sensor: str, scans) -> dict:
    """Write ``scans`` (:class:`RadarScan`, one radar, time order, one set of range bins); returns the
    manifest entry."""
    root = Path(dataset_dir)
    rel = Path("radar") / sensor
    scans = list(scans)
    bins = np.asarray(scans[0].range_bins_m, dtype=np.float64) if scans else np.zeros(0)
    profiles = np.zeros((len(scans), bins.size), dtype=np.float32)
    index, iw = csv_table(INDEX_COLUMNS)
    dets, dw = csv_table(DETECTION_COLUMNS)
    for i, s in enumerate(scans):
        if np.asarray(s.range_bins_m).shape != bins.shape or not np.allclose(s.range_bins_m, bins):
            raise ValueError(f"scan {i} of radar {sensor!r} has other range bins than the stream")
        profiles[i] = np.asarray(s.profile, dtype=np.float32)
        iw.writerow([i, repr(float(s.t))])
        for d in s.detections:
            dw.writerow([i, repr(float(s.t)), repr(float(d.range_m)), repr(float(d.amplitude))])
    (root / rel).mkdir(parents=True, exist_ok=True)
    np.save(root / rel / "range_bins_m.npy", bins, allow_pickle=False)
    np.save(root / rel / "profiles.npy", profiles, allow_pickle=False)
    (root / rel / "index.csv").write_text(index.getvalue(), encoding="utf-8")
    (root / rel / "detections.csv").write_text(dets.getvalue(), encoding="utf-8")
    return {"index": str(rel / "index.csv"), "range_bins": str(rel / "range_bins_m.npy"),
            "profiles": str(rel / "profiles.npy"), "detections": str(rel / "detections.csv"),
            "count": len(scans), "bins": int(bins.size)}


def _load(path: Path, what: str) -> np.ndarray:
    if not path.is_file():
        raise InputError(str(path), None, f"{what} file not found")
    try:
        arr = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise InputError(str(path), None, f"cannot read the {what} as a .npy array ({exc})") from None
    if not isinstance(arr, np.ndarray) or not (np.issubdtype(arr.dtype, np.integer) or
                                               np.issubdtype(arr.dtype, np.floating)):
        raise InputError(str(path), None, f"expected an array of real numbers, got dtype {getattr(arr, 'dtype', '?')}")
    return arr.astype(np.float64, copy=False)


def read_radar_stream(dataset_dir: str | Path, sensor: str, entry: dict) -> list[RadarScan]:
    """All scans of a radar stream, validated."""
    root = Path(dataset_dir)
    where = f"{root / 'manifest.json'}: streams.radar.{sensor}"
    for key in ("index", "range_bins", "profiles", "detections"):
        if not isinstance(entry, dict) or key not in entry:
            raise InputError(where, key, "required key is missing")
    ipath = dataset_path(root, entry["index"], where, "index")
    times: list[float] = []
    for line, row in csv_rows(ipath, INDEX_COLUMNS, "radar index"):
        try:
            scan, t = int(row["scan"]), float(row["t"])
        except (TypeError, ValueError):
            raise InputError(str(ipath), f"line {line}", "scan must be an integer and t a number") from None
        if scan != len(times):
            raise InputError(str(ipath), f"line {line}: scan", f"expected scan {len(times)} (scans in order), got {scan}")
        if not math.isfinite(t):
            raise InputError(str(ipath), f"line {line}: t", "expected a finite time (s)")
        times.append(t)
    bpath, ppath = (dataset_path(root, entry[k], where, k) for k in ("range_bins", "profiles"))
    bins = _load(bpath, "range bins")
    profiles = _load(ppath, "range profiles")
    if bins.ndim != 1 or not np.all(np.isfinite(bins)) or (bins.size > 1 and np.any(np.diff(bins) <= 0)):
        raise InputError(str(bpath), None, "expected a 1-D array of finite, increasing ranges (m)")
    if profiles.shape != (len(times), bins.size):
        raise InputError(str(ppath), None, f"expected shape ({len(times)}, {bins.size}) (scans x bins), "
                                           f"got {profiles.shape}")
    if not np.all(np.isfinite(profiles)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(profiles), axis=1))[0])
        raise InputError(str(ppath), f"scan {bad}", "profile has NaN or infinite values")
    dpath = dataset_path(root, entry["detections"], where, "detections")
    dets: list[list[RadarDetection]] = [[] for _ in times]
    for line, row in csv_rows(dpath, DETECTION_COLUMNS, "radar detections"):
        try:
            scan, r, a = int(row["scan"]), float(row["range_m"]), float(row["amplitude"])
        except (TypeError, ValueError):
            raise InputError(str(dpath), f"line {line}", "scan must be an integer, range_m and amplitude numbers") \
                from None
        if not (0 <= scan < len(times)):
            raise InputError(str(dpath), f"line {line}: scan", f"scan {scan} is not in the radar index")
        if not (math.isfinite(r) and r >= 0):
            raise InputError(str(dpath), f"line {line}: range_m", f"expected a finite range >= 0 m, got {row['range_m']!r}")
        if not (math.isfinite(a) and a > 0):
            raise InputError(str(dpath), f"line {line}: amplitude", f"expected a finite amplitude > 0, got {row['amplitude']!r}")
        dets[scan].append(RadarDetection(r, a))
    return [RadarScan(t=t, sensor=sensor, range_bins_m=bins, profile=profiles[i].astype(np.float64),
                      detections=tuple(dets[i])) for i, t in enumerate(times)]


def iter_radar_stream(dataset_dir: str | Path, sensor: str, entry: dict) -> Iterator[RadarScan]:
    return iter(read_radar_stream(dataset_dir, sensor, entry))
