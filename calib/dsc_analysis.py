"""Transformation temperatures and enthalpy from one DSC scan (ASTM F2004 tangent construction).

Pure numerics on arrays of one heating or cooling scan, in the order recorded: time [s],
specimen temperature [degC] and specific heat flow [W/kg] (any sign convention: the direction
of the transformation peaks is taken from the data).

1. The start of the scan, where the instrument settles onto its rate, is dropped
   (`START_TRANSIENT_S`).
2. Baseline: a straight line fitted by least squares to the flat parts of the scan within
   `BASELINE_WINDOW_K` below and above the transformation (ASTM F2004 / ISO 11357-1: a linear
   baseline between the peak's start and end). The transformation is where the smoothed
   signal departs from that line by more than `NOISE_MULTIPLE` times the noise (or
   `THRESHOLD_FRACTION` of the largest peak), extended outward to where it first meets the line
   again; line and limits are refined together until they stop moving.
3. Peaks: every local maximum of the departure with a prominence of `PEAK_PROMINENCE_FRACTION`
   of the largest (a staged transformation, e.g. an R-phase, gives several). Each peak reaches
   from the valley (or transformation limit) before it to the one after it.
4. Tangents: on each flank of a peak, the tangent at the inflection point (the steepest point of
   the smoothed flank) is intersected with the baseline: the low-temperature flank gives As
   (heating) or Mf (cooling), the high-temperature flank Af or Ms.
5. Enthalpy: the area between the heat flow and the baseline over the transformation,
   integrated over time, i.e. the area over temperature divided by the rate: J/kg.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import find_peaks, savgol_filter

from calib.errors import CalibError

START_TRANSIENT_S = 60.0  # Pyris reaches its rate within ~20 s and a flat signal within ~40 s
BASELINE_WINDOW_K = 10.0  # flat scan beside the transformation that the baseline is fitted to
MARGIN_K = 2.0  # between the transformation's limits and the baseline windows
MIN_WINDOW_K = 3.0  # less flat scan than this on either side cannot place a baseline
SMOOTHING_K = 1.5  # Savitzky-Golay window (in kelvin of scan) for the slopes and the limits
SMOOTHING_ORDER = 3
NOISE_MULTIPLE = 4.0  # the transformation departs from the baseline by more than this x noise
THRESHOLD_FRACTION = (
    0.02  # ... or by 2 % of the largest peak (the baseline is not straight to less)
)
MIN_PEAK_SNR = 10.0  # a transformation peak stands 10 x the noise above the baseline
PEAK_PROMINENCE_FRACTION = 0.002  # a separate peak rises 0.2 % of the main peak above its valleys
# (and NOISE_MULTIPLE x the noise): the R-phase peak of the SMA-REACT cooling scans rises ~1 %
REGION_FRACTION = 0.05  # a stretch above the threshold counts when it holds 5 % of the peak
MAX_ITERATIONS = 30


@dataclass(frozen=True, kw_only=True)
class Tangent:
    """The tangent at a flank's inflection point and where it meets the baseline."""

    temperature_c: float  # intersection with the baseline [degC]
    inflection_c: float  # temperature of the inflection point [degC]
    heat_flow: float  # heat flow at the inflection point [W/kg, the data's sign]
    slope: float  # d(heat flow)/dT of the tangent [W/(kg*K)]


@dataclass(frozen=True, kw_only=True)
class DscPeak:
    """One peak: its temperature, height above the baseline, flank tangents and its share of
    the area (between the valleys beside it), positive for the direction of the peaks."""

    temperature_c: float
    height: float  # [W/kg] above (away from) the baseline
    low: Tangent | None  # tangent on the low-temperature flank (None: no rising flank)
    high: Tangent | None
    limits_c: tuple[float, float]  # the valleys or transformation limits beside it
    area_j_per_kg: float


@dataclass(frozen=True, kw_only=True)
class ScanAnalysis:
    """The analysis of one scan; ``main`` indexes the largest peak in ``peaks`` (low to high T)."""

    direction: str  # "heating" | "cooling"
    peak_sign: int  # +1: the peaks point up in the data, -1: down
    baseline: tuple[float, float]  # (slope [W/(kg*K)], value at 0 degC [W/kg])
    baseline_windows_c: tuple[tuple[float, float], tuple[float, float]]
    limits_c: tuple[float, float]  # the transformation, low to high temperature
    peaks: tuple[DscPeak, ...]
    main: int
    area_j_per_kg: float  # positive; its sign in the enthalpy follows the direction
    noise: float  # 1-sigma of the heat flow about the baseline in the windows [W/kg]
    rate_k_per_s: float  # measured: median dT/dt of the analysed part (negative on cooling)
    used: slice  # the samples analysed (after the start transient), in recorded order

    @property
    def main_peak(self) -> DscPeak:
        return self.peaks[self.main]

    @property
    def enthalpy_j_per_kg(self) -> float:
        """Transformation enthalpy: positive when absorbed (heating, endothermic), negative
        when released (cooling, exothermic)."""
        return self.area_j_per_kg if self.direction == "heating" else -self.area_j_per_kg


def _smoothing_samples(rate_k_per_sample: float, n: int) -> int:
    window = int(round(SMOOTHING_K / max(abs(rate_k_per_sample), 1e-12)))
    window = max(window | 1, SMOOTHING_ORDER + 2 | 1)
    return min(window, n - 1 if n % 2 == 0 else n)


def _regions(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) index ranges where ``mask`` holds."""
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(np.int8), 0]))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True))


def _tangent(
    temp: np.ndarray, d: np.ndarray, slope: np.ndarray, i: int, *, sign: int, fit: np.ndarray
) -> Tangent:
    # in departure terms the tangent d[i] + slope[i] (T - T[i]) meets the baseline (d = 0) at
    # T[i] - d[i] / slope[i]; reported in the data's terms (baseline and sign put back)
    return Tangent(
        temperature_c=float(temp[i] - d[i] / slope[i]),
        inflection_c=float(temp[i]),
        heat_flow=float(np.polyval(fit, temp[i]) + sign * d[i]),
        slope=float(sign * slope[i] + fit[0]),
    )


def analyse_scan(
    time_s: np.ndarray, temperature_c: np.ndarray, heat_flow: np.ndarray, *, what: str = "scan"
) -> ScanAnalysis:
    """Baseline, peaks, tangent temperatures and area of one heating or cooling scan.

    Raises
    ------
    CalibError
        Naming ``what``: too short, not a temperature ramp, no flat baseline beside the
        transformation, or no peak above the noise.
    """
    time_s, temperature_c, heat_flow = (
        np.asarray(a, dtype=np.float64) for a in (time_s, temperature_c, heat_flow)
    )
    start = int(np.searchsorted(time_s - time_s[0], START_TRANSIENT_S))
    used = slice(start, len(time_s))
    t_s, temp, q = time_s[used], temperature_c[used], heat_flow[used]
    if len(t_s) < 20:
        raise CalibError(f"{what}: {len(t_s)} samples after the start transient; expected a scan")
    dt = float(np.median(np.diff(t_s)))
    rate = float(np.median(np.gradient(temp, t_s)))
    span = float(np.ptp(temp))
    if span < 2 * (MIN_WINDOW_K + SMOOTHING_K) or rate == 0.0:
        raise CalibError(f"{what}: temperature spans {span:.1f} K; expected a heating/cooling scan")
    direction = "heating" if rate > 0 else "cooling"
    order = np.arange(len(t_s)) if rate > 0 else np.arange(len(t_s))[::-1]
    tt, tq, tts = temp[order], q[order], t_s[order]  # ascending temperature from here on
    window = _smoothing_samples(rate * dt, len(t_s))
    temp_s = savgol_filter(tt, window, SMOOTHING_ORDER)
    dtemp = savgol_filter(tt, window, SMOOTHING_ORDER, deriv=1)  # per sample, > 0

    fit = np.polyfit(tt, tq, 1)  # first guess: one line through the whole scan
    limits: tuple[int, int] | None = None
    noise = float("nan")
    for _ in range(MAX_ITERATIONS):
        departure = tq - np.polyval(fit, tt)
        smooth = savgol_filter(departure, window, SMOOTHING_ORDER)
        sign = 1 if smooth.max() >= -smooth.min() else -1
        d = sign * smooth
        if not np.isfinite(noise):  # the sample-to-sample scatter (robust to the peaks)
            noise = 1.4826 * float(np.median(np.abs(np.diff(departure)))) / np.sqrt(2)
        height = float(d.max())
        threshold = max(NOISE_MULTIPLE * noise, THRESHOLD_FRACTION * height)
        if height < MIN_PEAK_SNR * noise:
            raise CalibError(
                f"{what}: no transformation peak: the largest departure from the baseline is "
                f"{height:.3g} W/kg; expected a peak above {MIN_PEAK_SNR:g} x the noise "
                f"({noise:.3g} W/kg)"
            )
        regions = [
            (a, b) for a, b in _regions(d > threshold) if d[a:b].max() >= REGION_FRACTION * height
        ]
        lo, hi = regions[0][0], regions[-1][1] - 1
        if limits is not None:  # the limits only widen: a fit on the peak's flanks cannot win
            lo, hi = min(lo, limits[0]), max(hi, limits[1])
        # the baseline is fitted beside the transformation, MARGIN_K away from its limits
        left = (tt >= tt[lo] - MARGIN_K - BASELINE_WINDOW_K) & (tt < tt[lo] - MARGIN_K)
        right = (tt > tt[hi] + MARGIN_K) & (tt <= tt[hi] + MARGIN_K + BASELINE_WINDOW_K)
        for side in (left, right):
            if np.count_nonzero(side) < 2 or np.ptp(tt[side]) < MIN_WINDOW_K:
                raise CalibError(
                    f"{what}: the heat flow does not settle onto a straight baseline beside the "
                    f"transformation (found from {tt[lo]:.1f} to {tt[hi]:.1f} degC in a scan from "
                    f"{tt[0]:.1f} to {tt[-1]:.1f} degC); expected at least {MIN_WINDOW_K:g} K of "
                    "flat scan below and above it"
                )
        windows = left | right
        fit = np.polyfit(tt[windows], tq[windows], 1)
        if limits == (lo, hi):
            break
        limits = (lo, hi)
    lo, hi = limits  # type: ignore[misc]
    # the area reaches out to where the signal meets the baseline, at most MARGIN_K further
    lo_end, hi_end = tt[lo] - MARGIN_K, tt[hi] + MARGIN_K
    while lo > 0 and d[lo - 1] > 0 and tt[lo - 1] > lo_end:
        lo -= 1
    while hi < len(d) - 1 and d[hi + 1] > 0 and tt[hi + 1] < hi_end:
        hi += 1
    # d(departure)/dT: both derivatives per sample, so their ratio is per kelvin
    slope = savgol_filter(sign * departure, window, SMOOTHING_ORDER, deriv=1) / dtemp
    found, _ = find_peaks(
        np.r_[0.0, d[lo : hi + 1], 0.0],
        prominence=max(PEAK_PROMINENCE_FRACTION * height, NOISE_MULTIPLE * noise),
    )
    tops = [int(p) - 1 + lo for p in found]
    valleys = (
        [lo]
        + [a + int(np.argmin(d[a : b + 1])) for a, b in zip(tops, tops[1:], strict=False)]
        + [hi]
    )
    base = np.polyval(fit, tt)
    peaks = []
    for k, top in enumerate(tops):
        a, b = valleys[k], valleys[k + 1]
        rise = a + int(np.argmax(slope[a : top + 1]))
        fall = top + int(np.argmin(slope[top : b + 1]))
        low = _tangent(temp_s, d, slope, rise, sign=sign, fit=fit) if slope[rise] > 0 else None
        high = _tangent(temp_s, d, slope, fall, sign=sign, fit=fit) if slope[fall] < 0 else None
        sub = slice(a, b + 1)
        peaks.append(
            DscPeak(
                temperature_c=float(temp_s[top]),
                height=float(d[top]),
                low=_inside(low, tt[lo] - MARGIN_K, tt[hi] + MARGIN_K),
                high=_inside(high, tt[lo] - MARGIN_K, tt[hi] + MARGIN_K),
                limits_c=(float(tt[a]), float(tt[b])),
                area_j_per_kg=abs(float(np.trapezoid(tq[sub] - base[sub], tts[sub]))),
            )
        )
    whole = slice(lo, hi + 1)
    return ScanAnalysis(
        direction=direction,
        peak_sign=sign,
        baseline=(float(fit[0]), float(fit[1])),
        baseline_windows_c=(
            (float(tt[left].min()), float(tt[left].max())),
            (float(tt[right].min()), float(tt[right].max())),
        ),
        limits_c=(float(tt[lo]), float(tt[hi])),
        peaks=tuple(peaks),
        main=int(np.argmax([p.height for p in peaks])),
        area_j_per_kg=abs(float(np.trapezoid(tq[whole] - base[whole], tts[whole]))),
        noise=noise,
        rate_k_per_s=rate,
        used=used,
    )


def _inside(tangent: Tangent | None, lower: float, upper: float) -> Tangent | None:
    """The tangent if it meets the baseline within the transformation: the flank of a peak
    that rises from another's shoulder, not from the baseline, gives none."""
    if tangent is None or not lower <= tangent.temperature_c <= upper:
        return None
    return tangent
