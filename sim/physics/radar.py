"""A single-element, range-only 76.5 GHz pulse-compression radar (section 4.4).

The dissertation simulates "76.5 GHz carrier, 1 GHz bandwidth, 0.2 us pulse
width, and SNR 13.2 dB" and shows the range profiles in Fig. 31. This module
turns that into a vectorised range-profile model that imports numpy/scipy only
(no simulator): the caller passes the ranges and radar cross sections of the
targets, e.g. every vehicle highway-env placed in the beam -- including
vehicles the camera cannot see, since a radar return does not need a line of
sight to the whole vehicle.

Physics and choices (all SI units)
----------------------------------
* **Waveform.** A pulse of ``pulse_s`` = 0.2 us swept over ``bandwidth_hz`` =
  1 GHz (time-bandwidth product 200). After matched filtering (pulse
  compression) a point target at range ``R`` gives the inverse Fourier
  transform of the window over the band, centred on ``R``: the range
  resolution is ``c / (2 B)`` = 0.15 m. We build the compressed profile exactly
  in that way: the de-ramped spectrum ``sum_k a_k exp(-j 4 pi f R_k / c)`` is
  sampled at ``N_f`` frequencies across the band, thermal noise (complex white
  Gaussian) is added to those samples, the spectrum is weighted by the range
  sidelobe window and inverse-FFT'ed with ``oversample``-times zero padding.
  Noise therefore passes the same matched filter as the echoes and is
  correlated over the window's main lobe, as in a real receiver (the CFAR's
  ``stride`` skips correlated training cells; see :mod:`algorithms.detection.cfar`).
* **Bins.** ``range_bins_m`` start at 0 and are spaced ``c / (2 B) /
  oversample`` (0.075 m with the default ``oversample=2``), up to
  ``max_range_m``. The unambiguous window of the FFT is ``range_window_factor``
  (1.25) times ``max_range_m`` so sidelobes do not wrap into near bins.
* **Window.** Default ``"taylor"`` (nbar 6, 40 dB peak sidelobe level): it
  still resolves two equal targets 0.3 m (two resolution cells) apart whatever
  their relative phase (the in-phase dip is 0.79 of the peak), whereas a Hann
  window merges them when they are in phase (dip 0.98). The price is the
  Taylor pedestal's far sidelobes (about -64 dB 100 cells away, falling
  6 dB/octave): a truck at 12 m (67 dB) lifts the floor far down-range a
  little; Hann's fall 18 dB/octave. ``"hann"``,
  ``"hamming"``, ``"blackman"`` and ``"rect"`` (no taper, -13 dB sidelobes)
  are offered.
* **Amplitude: the radar equation.** Received power is proportional to
  ``sigma / R^4`` (the carrier, antenna gains and losses cancel in the
  ratio with the reference), so the post-compression peak SNR of a target is
  ``SNR_ref * (sigma / sigma_ref) * (R_ref / R)^4``. We read the
  dissertation's "SNR 13.2 dB" as that peak SNR for the weakest target of
  interest -- a ``reference_rcs_m2`` = 10 m^2 car at ``reference_range_m`` =
  150 m, the edge of coverage -- so every vehicle in range is at least as
  strong (a truck at 20 m is 58 dB above the noise). The profile is
  normalised so the noise power per bin is 1 (``E|n|^2 = 1``): a magnitude of
  ``sqrt(SNR)`` is a target at that SNR.
* **Fluctuation.** Each target gets a uniformly random phase per scan.
  ``swerling=0`` (default) keeps the amplitude constant; ``swerling=1`` draws
  a Rayleigh amplitude per scan (exponential power, mean as above).
* **Antennas / eclipsing.** We assume separate transmit and receive antennas
  (a bistatic pair on one bumper, as automotive radars use), so the receiver
  listens while transmitting and there is *no eclipsing*. With
  ``eclipsing=True`` the model is a monostatic radar whose receiver is blanked
  for the pulse length: targets nearer than ``c * pulse_s / 2`` = 30 m give no
  echo (a hard cut; partial eclipsing just beyond 30 m is not modelled). Noise
  is still present in every bin.
* **Beam.** One element, so range only. Optional ``azimuth_rad`` per target
  (0 = boresight) drops targets outside ``+-azimuth_fov_deg / 2``; targets
  beyond ``max_range_m`` give no return.

``RCS_M2`` lists the class radar cross sections used by the highway scenes.
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np
import pydantic
import scipy.fft

from sensors.errors import InputError
from sensors.records import RadarDetection, RadarScan
from sensors.validation import StrictModel, validate

C_MPS = 299_792_458.0
"""Speed of light (m/s)."""

RCS_M2: dict[str, float] = {
    "car": 10.0,
    "van": 20.0,
    "truck": 100.0,
    "bus": 100.0,
    "motorcycle": 3.0,
}
"""Mean radar cross section (m^2) per vehicle class, seen from behind at 76.5 GHz.

Car 10 m^2 (10 dBsm) and truck 100 m^2 (20 dBsm) are the issue's figures and
the usual order of magnitude for 77 GHz rear views; a van, with a taller flat
rear, is put between them at 20 m^2 (13 dBsm); a bus, with a flat rear like a
truck's, equals a truck; a motorcycle ~3 m^2 (5 dBsm). These are class means;
real RCS varies by +-10 dB with aspect, which ``swerling=1`` imitates.
"""


class RadarParams(StrictModel):
    """Waveform and receiver parameters (SI units); defaults are section 4.4's radar.

    Build one from a scenario file's ``params`` table with
    :meth:`from_dict`, which turns a bad value into a one-line ``InputError``.
    """

    carrier_hz: float = pydantic.Field(76.5e9, gt=0)
    bandwidth_hz: float = pydantic.Field(1.0e9, gt=0)
    pulse_s: float = pydantic.Field(0.2e-6, gt=0)
    reference_snr_db: float = 13.2
    reference_range_m: float = pydantic.Field(150.0, gt=0)
    reference_rcs_m2: float = pydantic.Field(10.0, gt=0)
    max_range_m: float = pydantic.Field(150.0, gt=0, le=2000.0)
    window: Literal["taylor", "hann", "hamming", "blackman", "rect"] = "taylor"
    taylor_nbar: int = pydantic.Field(6, ge=1, le=20)
    taylor_sll_db: float = pydantic.Field(40.0, gt=0, le=120)
    oversample: int = pydantic.Field(2, ge=1, le=16)
    range_window_factor: float = pydantic.Field(1.25, ge=1.0, le=4.0)
    eclipsing: bool = False
    swerling: Literal[0, 1] = 0
    azimuth_fov_deg: float = pydantic.Field(60.0, gt=0, le=360)
    scan_rate_hz: float = pydantic.Field(20.0, gt=0)

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None, where: str = "radar.params") -> "RadarParams":
        """Validate a mapping (e.g. ``RadarSpec.params``); bad values raise ``InputError``."""
        return validate(cls, dict(data or {}), where)

    # --- derived quantities ------------------------------------------------
    @property
    def wavelength_m(self) -> float:
        """Carrier wavelength (m): 3.9 mm at 76.5 GHz."""
        return C_MPS / self.carrier_hz

    @property
    def range_resolution_m(self) -> float:
        """Nominal range resolution ``c / (2 B)`` (m): 0.15 m at 1 GHz."""
        return C_MPS / (2.0 * self.bandwidth_hz)

    @property
    def bin_spacing_m(self) -> float:
        """Spacing of the profile bins (m): resolution / oversample."""
        return self.range_resolution_m / self.oversample

    @property
    def eclipse_range_m(self) -> float:
        """``c * pulse / 2`` (m): 30 m for 0.2 us; blind zone when ``eclipsing``."""
        return C_MPS * self.pulse_s / 2.0

    @property
    def time_bandwidth(self) -> float:
        """Pulse-compression ratio ``B * tau`` (dimensionless): 200."""
        return self.bandwidth_hz * self.pulse_s


def _window(params: RadarParams, n: int) -> np.ndarray:
    if params.window == "rect":
        return np.ones(n)
    # imported here, once per model: scipy.signal takes ~0.6 s to import, which commands that never build a
    # profile (e.g. the highway preview) should not pay
    import scipy.signal

    if params.window == "taylor":
        return scipy.signal.windows.taylor(n, nbar=params.taylor_nbar, sll=params.taylor_sll_db, sym=True)
    return scipy.signal.get_window(params.window, n, fftbins=False)


def _as_vector(values, name: str, where: str, n: int | None = None) -> np.ndarray:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError(where, name, f"expected a sequence of numbers, got {type(values).__name__}") from None
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise InputError(where, name, f"expected a 1-D sequence, got an array of shape {arr.shape}")
    if n is not None and arr.shape[0] != n:
        raise InputError(where, name, f"expected {n} values (one per target), got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise InputError(where, name, "expected finite numbers, got NaN or infinity")
    return arr


class RadarModel:
    """The range-profile simulator; see the module docstring for the physics.

    Attributes
    ----------
    params : RadarParams
    range_bins_m : ndarray (n_bins,)
        Bin centre ranges (m), from 0 to ``max_range_m`` in steps of
        ``params.bin_spacing_m``.
    decorrelation_bins : int
        The CFAR ``stride`` suited to this radar: 1.5 resolution cells
        (3 bins at ``oversample=2``), where the compressed noise is only
        weakly correlated; an odd number of half cells so that training cells
        do not all fall on the nulls (or all on the peaks) of a strong
        target's periodic sidelobes.
    """

    def __init__(self, params: RadarParams | None = None):
        self.params = params = params if params is not None else RadarParams()
        res = params.range_resolution_m
        need = int(math.ceil(params.range_window_factor * params.max_range_m / res))
        # N_f = n_hi * n_lo so that exp(-j 2 pi n d) = exp(-j 2 pi n_hi' n_lo d) * exp(-j 2 pi n_lo' d) factorises:
        # the spectrum of K targets is then one (n_hi x K) @ (K x n_lo) complex matrix product.
        n_lo = int(math.ceil(math.sqrt(need)))
        n_hi = int(math.ceil(need / n_lo))
        n_f = n_hi * n_lo
        self._n_lo, self._n_hi = n_lo, n_hi
        self._n_freq = n_f
        self._n_fft = n_f * params.oversample
        # de-ramped baseband frequencies 0 .. B (Hz); the common carrier phase is absorbed in the random phase
        dphi = -4.0 * math.pi * (params.bandwidth_hz / n_f) / C_MPS  # rad per metre per frequency step
        self._phase_lo = dphi * np.arange(n_lo)  # rad/m
        self._phase_hi = dphi * n_lo * np.arange(n_hi)  # rad/m
        w = _window(params, n_f)
        self._window = w
        # output scaling so that noise power per bin is 1 and a target of SNR s has peak |x|^2 = s
        self._out_scale = self._n_fft / math.sqrt(float(np.sum(w * w)))
        self._scaled_window = w * self._out_scale  # window and output normalisation in one multiply
        self._amp_per_sqrt_snr = math.sqrt(float(np.sum(w * w))) / float(np.sum(w))
        self._n_bins = int(math.floor(params.max_range_m / params.bin_spacing_m + 1e-9)) + 1
        self.range_bins_m = np.arange(self._n_bins) * params.bin_spacing_m
        self.range_bins_m.flags.writeable = False  # shared by every scan's record
        self.decorrelation_bins = max(1, int(round(1.5 * params.oversample)))
        self._ref_snr = 10.0 ** (params.reference_snr_db / 10.0)

    # --- physics -----------------------------------------------------------
    def snr(self, ranges_m, rcs_m2) -> np.ndarray:
        """Mean post-compression peak SNR (linear power ratio) of each target from the radar equation."""
        r = np.asarray(ranges_m, dtype=float)
        s = np.asarray(rcs_m2, dtype=float)
        p = self.params
        return self._ref_snr * (s / p.reference_rcs_m2) * (p.reference_range_m / r) ** 4

    def _check(self, ranges_m, rcs_m2, azimuth_rad, where):
        r = _as_vector(ranges_m, "ranges_m", where)
        s = _as_vector(rcs_m2, "rcs_m2", where, r.shape[0])
        if np.any(r <= 0):
            raise InputError(where, "ranges_m", f"expected ranges > 0 m, got {float(r[r <= 0][0])!r}")
        if np.any(s < 0):
            raise InputError(where, "rcs_m2", f"expected radar cross sections >= 0 m^2, got {float(s[s < 0][0])!r}")
        keep = r <= self.params.max_range_m
        if azimuth_rad is not None:
            az = _as_vector(azimuth_rad, "azimuth_rad", where, r.shape[0])
            keep &= np.abs(az) <= math.radians(self.params.azimuth_fov_deg) / 2.0
        if self.params.eclipsing:
            keep &= r >= self.params.eclipse_range_m
        return r[keep], s[keep]

    def profile(self, ranges_m, rcs_m2, rng: np.random.Generator, *, azimuth_rad=None) -> np.ndarray:
        """Pulse-compressed range profile: linear magnitude per bin of ``range_bins_m``.

        ``ranges_m`` (m, > 0) and ``rcs_m2`` (m^2, >= 0) have one entry per
        target; targets beyond ``max_range_m``, outside the beam (when
        ``azimuth_rad`` is given, rad from boresight) or eclipsed give no echo.
        Noise is normalised to unit power per bin. All randomness (phases,
        Swerling amplitudes, noise) comes from ``rng``.
        """
        r, s = self._check(ranges_m, rcs_m2, azimuth_rad, "RadarModel.profile")
        if not isinstance(rng, np.random.Generator):
            raise InputError("RadarModel.profile", "rng", f"expected a numpy.random.Generator, got {type(rng).__name__}")
        return np.abs(self._complex_profile(r, s, rng))

    def _complex_profile(self, r: np.ndarray, s: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        n_f = self._n_freq
        spec = rng.standard_normal(2 * n_f).view(np.complex128)  # E|n|^2 = 2 per frequency sample
        spec *= math.sqrt(0.5)  # -> 1
        if r.size:
            amp = np.sqrt(self.snr(r, s)) * self._amp_per_sqrt_snr
            if self.params.swerling == 1:
                amp = amp * np.sqrt(rng.exponential(1.0, r.size))
            phase = rng.uniform(0.0, 2.0 * math.pi, r.size)
            # sum_k a_k exp(j (phi_k - 4 pi f_n R_k / c)), f_n = n B / N_f, n = n_hi' n_lo + n_lo'
            hi = np.exp(1j * (np.multiply.outer(r, self._phase_hi) + phase[:, None])) * amp[:, None]  # (K, n_hi)
            lo = np.exp(1j * np.multiply.outer(r, self._phase_lo))  # (K, n_lo)
            spec += (hi.T @ lo).reshape(-1)
        buf = np.zeros(self._n_fft, dtype=np.complex128)
        np.multiply(spec, self._scaled_window, out=buf[:n_f])
        return scipy.fft.ifft(buf, overwrite_x=True)[: self._n_bins]

    def scan(self, ranges_m, rcs_m2, rng: np.random.Generator, *, t: float = 0.0, sensor: str = "radar",
             detector=None, azimuth_rad=None) -> RadarScan:
        """One scan: the range profile and the detector's returns, as a :class:`sensors.RadarScan`.

        ``detector`` is anything with ``detect(range_bins_m, profile) ->
        tuple[RadarDetection, ...]``, e.g. ``algorithms.detection.cfar.CFARDetector(**
        model.cfar_params())``. ``sim`` never imports ``algorithms``, so with
        ``detector=None`` the scan carries the profile only (no detections);
        the caller (``scenarios``) supplies the detector.
        """
        prof = self.profile(ranges_m, rcs_m2, rng, azimuth_rad=azimuth_rad)
        dets = () if detector is None else tuple(detector.detect(self.range_bins_m, prof))
        return RadarScan(t=float(t), sensor=str(sensor), range_bins_m=self.range_bins_m, profile=prof, detections=dets)

    def cfar_params(self) -> dict:
        """CFAR settings matched to this radar's bins (keyword arguments of ``CFARDetector``).

        Guard cells cover three resolution cells each side (the window's main
        lobe); training cells, 16 per side, are taken every
        ``decorrelation_bins`` bins so the CFAR's design false-alarm
        probability holds on this radar's correlated noise; peaks more than
        the window's peak sidelobe level minus 3 dB below a stronger peak
        within 10 resolution cells are taken for its sidelobes and dropped.
        """
        psl = {"taylor": self.params.taylor_sll_db, "hann": 31.5, "hamming": 42.7, "blackman": 58.1, "rect": 13.3}
        return {"guard": 3 * self.params.oversample, "train": 16, "stride": self.decorrelation_bins,
                "min_range_m": 0.5, "sidelobe_db": psl[self.params.window] - 3.0,
                "sidelobe_extent_m": 10.0 * self.params.range_resolution_m}


def detections_as_arrays(detections: tuple[RadarDetection, ...]) -> tuple[np.ndarray, np.ndarray]:
    """``(ranges_m, amplitudes)`` arrays from a scan's detections."""
    if not detections:
        return np.zeros(0), np.zeros(0)
    return (np.array([d.range_m for d in detections]), np.array([d.amplitude for d in detections]))
