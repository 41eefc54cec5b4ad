"""The radar-amplitude cue (ours, an extension of section 4.3): how strong a vehicle's echo should be.

* :func:`apparent_rcs_db` -- each return's radar cross section by the radar equation, dB relative to an
  unknown constant of the radar;
* :class:`RcsPrior` -- the apparent RCS expected of a vehicle of a given physical height, learned from
  labelled returns, and the (detections x returns) ``pair_cost`` it gives the association;
* :func:`integrate_amplitudes` -- non-coherent integration of each return's power over consecutive scans,
  which narrows a fluctuating (Swerling-1) target's spread.
"""

from __future__ import annotations

import numpy as np

from algorithms.association import validation as check
from sensors.errors import InputError


def apparent_rcs_db(amplitudes, ranges_m) -> np.ndarray:
    """Each return's radar cross section by the radar equation, ``10 log10(amplitude^2 R^4)`` (dB).

    Received power falls as ``sigma / R^4``, so ``amplitude^2 R^4`` is the
    target's RCS times a constant of the radar (transmit power, gains,
    losses, receiver scaling) that is not needed here: the result is in dB
    relative to that unknown constant, and a :class:`RcsPrior` fitted on
    returns of the same radar absorbs it. ``amplitudes`` in the radar's
    linear amplitude unit (> 0), ``ranges_m`` in m (>= 0; clipped at 0.5 m).
    """
    where = "apparent_rcs_db"
    a = check.as_1d(amplitudes, where, "amplitudes", "amplitudes")
    r = check.ranges(ranges_m, where, "ranges_m")
    if a.shape != r.shape:
        raise InputError(where, "amplitudes", f"expected one amplitude per range ({r.size}), got {a.size}")
    if not np.isfinite(a).all() or (a <= 0).any():
        raise InputError(where, "amplitudes", "expected finite amplitudes > 0")
    return 20.0 * np.log10(a) + 40.0 * np.log10(np.maximum(r, 0.5))


class RcsPrior:
    """How strong a vehicle's echo should be, learned from labelled returns: apparent RCS (dB) against the
    vehicle's physical height (m).

    A box ``h`` px tall whose vehicle is at range ``R`` m is ``h R / f_y`` m
    tall (pinhole camera), and taller vehicles (vans, trucks, buses) have
    bigger flat rears and so bigger radar cross sections. :meth:`fit` learns
    that relation from pairs of (box, its own radar return) -- e.g. a
    calibration drive with ground truth -- as a non-decreasing step function
    (isotonic regression of :func:`apparent_rcs_db` on height), and the
    spread of the residuals as ``sigma_db_`` (1.4826 x their median absolute
    deviation, at least ``sigma_floor_db``). Nothing about the radar or the
    vehicle classes is assumed beyond "taller is not weaker".

    :meth:`pair_cost` is the (detections x returns) cue for
    :func:`associate_rank_constrained`'s ``pair_cost``: for box ``i`` placed
    at return ``j``'s range, ``min(((dB_j - predicted_ij) / sigma_db_)^2,
    cap)`` -- small when the return is as strong as a vehicle of that size at
    that range should be; capped so one fluctuating echo cannot veto a pair.
    """

    def __init__(self, sigma_floor_db: float = 1.0, cap: float = 9.0):
        self.sigma_floor_db = sigma_floor_db
        self.cap = cap

    def fit(self, heights_m, rcs_db) -> "RcsPrior":
        """``heights_m`` (n,) vehicle heights (m, > 0) and ``rcs_db`` (n,) their returns' apparent RCS (dB)."""
        from sklearn.isotonic import IsotonicRegression

        where = "RcsPrior.fit"
        h = check.as_1d(heights_m, where, "heights_m", "heights (m)")
        d = check.as_1d(rcs_db, where, "rcs_db", "apparent RCS values (dB)")
        if h.shape != d.shape:
            raise InputError(where, "rcs_db", f"expected one value per height ({h.size}), got {d.size}")
        if h.size < 2:
            raise InputError(where, "heights_m", f"expected at least 2 labelled returns, got {h.size}")
        if not (np.all(np.isfinite(h)) and np.all(h > 0)):
            raise InputError(where, "heights_m", "expected finite heights > 0 m")
        if not np.all(np.isfinite(d)):
            raise InputError(where, "rcs_db", "expected finite values (dB), got NaN or infinity")
        if not (np.isfinite(self.sigma_floor_db) and self.sigma_floor_db > 0 and np.isfinite(self.cap)
                and self.cap > 0):
            raise InputError(where, "sigma_floor_db", "expected sigma_floor_db > 0 dB and cap > 0")
        iso = IsotonicRegression(increasing=True, out_of_bounds="clip").fit(h, d)
        res = d - iso.predict(h)
        mad = float(np.median(np.abs(res - np.median(res))))
        self.heights_m_ = np.asarray(iso.X_thresholds_, dtype=float)
        self.rcs_db_ = np.asarray(iso.y_thresholds_, dtype=float)
        self.sigma_db_ = max(1.4826 * mad, float(self.sigma_floor_db))
        self.n_samples_ = int(h.size)
        return self

    def _check_fitted(self, where: str) -> None:
        if not hasattr(self, "sigma_db_"):
            raise InputError(where, "RcsPrior", "not fitted: call fit() (or from_dict()) first")

    def predict(self, heights_m) -> np.ndarray:
        """Expected apparent RCS (dB) of vehicles ``heights_m`` (m) tall; any array shape."""
        self._check_fitted("RcsPrior.predict")
        h = np.asarray(heights_m, dtype=float)
        return np.interp(h, self.heights_m_, self.rcs_db_)

    def pair_cost(self, boxes_xyxy, ranges_m, amplitudes, fy: float) -> np.ndarray:
        """(n, m) cost of box ``i`` taking return ``j`` (see the class docstring); ``fy`` in px."""
        where = "RcsPrior.pair_cost"
        self._check_fitted(where)
        b = check.boxes(boxes_xyxy, where)
        app = apparent_rcs_db(amplitudes, ranges_m)
        if not (np.isfinite(fy) and fy > 0):
            raise InputError(where, "fy", f"expected a focal length > 0 px, got {fy!r}")
        r = np.maximum(np.asarray(ranges_m, dtype=float).reshape(-1), 0.5)
        height = (b[:, 3] - b[:, 1])[:, None] * r[None, :] / float(fy)
        return np.minimum(((app[None, :] - self.predict(height)) / self.sigma_db_) ** 2, float(self.cap))

    def to_dict(self) -> dict:
        """The fitted prior as plain numbers (JSON): knots, ``sigma_db``, ``cap``, ``n_samples``."""
        self._check_fitted("RcsPrior.to_dict")
        return {"heights_m": self.heights_m_.tolist(), "rcs_db": self.rcs_db_.tolist(), "sigma_db": self.sigma_db_,
                "sigma_floor_db": self.sigma_floor_db, "cap": self.cap, "n_samples": self.n_samples_}

    @classmethod
    def from_dict(cls, data: dict) -> "RcsPrior":
        """Inverse of :meth:`to_dict`."""
        where = "RcsPrior.from_dict"
        try:
            p = cls(float(data.get("sigma_floor_db", 1.0)), float(data["cap"]))
            p.heights_m_ = np.asarray(data["heights_m"], dtype=float).reshape(-1)
            p.rcs_db_ = np.asarray(data["rcs_db"], dtype=float).reshape(-1)
            p.sigma_db_ = float(data["sigma_db"])
            p.n_samples_ = int(data.get("n_samples", p.heights_m_.size))
        except (KeyError, TypeError, ValueError, OverflowError, AttributeError) as e:
            raise InputError(where, "data", f"expected the keys of RcsPrior.to_dict(), got {e}") from None
        if p.heights_m_.size == 0 or p.heights_m_.shape != p.rcs_db_.shape or not 0 < p.sigma_db_ < np.inf \
                or not (np.all(np.isfinite(p.heights_m_)) and np.all(np.isfinite(p.rcs_db_))) \
                or np.any(np.diff(p.heights_m_) < 0) or not (0 < p.sigma_floor_db < np.inf and 0 < p.cap < np.inf):
            raise InputError(where, "data", "expected matching non-empty finite knots (heights increasing) and finite "
                                            "sigma_db, sigma_floor_db and cap > 0")
        return p


def integrate_amplitudes(scans, gate_m: float = 0.5) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Non-coherent integration of each return's power over consecutive scans, for the amplitude cue.

    ``scans``: :class:`sensors.RadarScan` objects, oldest first; the result
    describes the returns of the **last** one: ``(ranges_m, amplitudes,
    n_scans)`` -- its ranges (m), the root-mean-square amplitude of each return
    over the scans where it was found, and in how many scans that was. A return
    is followed back scan by scan to the nearest return within ``gate_m`` (m) of
    where it was last found (vehicles drift by their range rate times the scan
    interval, a few cm to tens of cm at 20 Hz), so a target missed in one scan
    simply contributes fewer scans. With scan-to-scan independent fluctuation
    (Swerling 1) the mean of ``K`` powers has ``1/sqrt(K)`` of one power's
    relative spread; a target whose RCS decorrelates more slowly gains less.
    """
    where = "integrate_amplitudes"
    scans = list(scans)
    if not scans:
        raise InputError(where, "scans", "expected at least one radar scan")
    if not (np.isfinite(gate_m) and gate_m > 0):
        raise InputError(where, "gate_m", f"expected a gate > 0 m, got {gate_m!r}")

    def arrays(scan, k):
        try:
            dets = scan.detections
        except AttributeError:
            raise InputError(where, f"scans[{k}]", f"expected a RadarScan, got {type(scan).__name__}") from None
        r = np.array([d.range_m for d in dets], dtype=float)
        a = np.array([d.amplitude for d in dets], dtype=float)
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(a))):
            raise InputError(where, f"scans[{k}]", "expected finite ranges and amplitudes, got NaN or infinity")
        return r, a

    ranges, amps = arrays(scans[-1], len(scans) - 1)
    power = amps**2
    count = np.ones(ranges.size, dtype=int)
    track = ranges.copy()
    for k in range(len(scans) - 2, -1, -1):
        r, a = arrays(scans[k], k)
        if not (r.size and track.size):
            continue
        gap = np.abs(track[:, None] - r[None, :])
        j = np.argmin(gap, axis=1)
        hit = gap[np.arange(track.size), j] <= gate_m
        power[hit] += a[j[hit]] ** 2
        count[hit] += 1
        track[hit] = r[j[hit]]
    return ranges, np.sqrt(power / count), count
