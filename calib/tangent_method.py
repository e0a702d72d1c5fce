"""Transformation temperatures from a strain-temperature loop by the tangent method (ASTM E3097).

On each branch (heating, cooling) three straight lines are fitted: the martensite line (the
high-strain plateau), the austenite line (the low-strain plateau) and the transformation line
(the steep middle). Where the transformation line crosses the plateau lines are the start and
finish temperatures: As and Af on heating, Ms and Mf on cooling. They are measured at the test's
stress, so a stress-free value needs the stress-influence coefficient: As(0) = As(sigma) - sigma/CA.

Pure numerics on arrays: temperature [degC] and strain (or any signal proportional to it,
e.g. the contraction of a wire) in the order they were recorded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from calib.errors import TangentError

PLATEAU_FRACTION = 0.1  # a plateau is the outer 10 % of the branch's strain range
RAMP_WINDOW = (0.3, 0.7)  # the transformation line is fitted where 30-70 % has transformed
MIN_POINTS = 3  # per fitted line
SMOOTHING_SAMPLES = 9  # moving average of temperature before splitting heating from cooling
CYCLE_HYSTERESIS = 0.2  # a temperature reversal counts when it is 20 % of the record's range


@dataclass(frozen=True, kw_only=True)
class Tangents:
    """Start and finish temperatures [degC] of both branches, at the loop's stress."""

    As: float
    Af: float
    Ms: float
    Mf: float


def _line(x: np.ndarray, y: np.ndarray, what: str) -> tuple[float, float]:
    if x.size < MIN_POINTS or np.ptp(x) == 0:
        raise TangentError(f"tangent method: too few distinct points on the {what} ({x.size})")
    slope, intercept = np.polyfit(x, y, 1)
    return float(slope), float(intercept)


def _crossing(a: tuple[float, float], b: tuple[float, float], what: str) -> float:
    if a[0] == b[0]:
        raise TangentError(f"tangent method: the {what} lines are parallel")
    return (b[1] - a[1]) / (a[0] - b[0])


def branch_tangents(temperature: np.ndarray, strain: np.ndarray, what: str) -> tuple[float, float]:
    """Where the ramp of one branch meets (the high-strain line, the low-strain line) [degC].

    The high-strain plateau is the martensite side of a shape-memory loop, the low-strain
    plateau the austenite side; each plateau is taken on its own side of the ramp.
    """
    T, e = np.asarray(temperature, float), np.asarray(strain, float)
    lo, hi = np.min(e), np.max(e)
    if not hi > lo:
        raise TangentError(f"tangent method: the strain does not change on the {what}")
    s = (e - lo) / (hi - lo)
    t_high, t_low = np.mean(T[s > 0.5]), np.mean(T[s <= 0.5])
    middle = 0.5 * (t_high + t_low)
    on_high_side = T < middle if t_high < t_low else T > middle
    ramp = (s > RAMP_WINDOW[0]) & (s < RAMP_WINDOW[1])
    ramp_line = _line(T[ramp], e[ramp], f"{what} transformation")
    # a plateau is what lies beyond the point where the ramp line reaches that plateau's level,
    # so that no point of the ramp's rounded ends pulls the plateau line
    t_reach_high = (hi - ramp_line[1]) / ramp_line[0]
    t_reach_low = (lo - ramp_line[1]) / ramp_line[0]
    beyond_high = (T < t_reach_high) if t_high < t_low else (T > t_reach_high)
    beyond_low = (T > t_reach_low) if t_high < t_low else (T < t_reach_low)
    high = (s > 1 - PLATEAU_FRACTION) & on_high_side
    low = (s < PLATEAU_FRACTION) & ~on_high_side
    # a gradual ramp (a wire against a bias spring) may leave nothing beyond: keep the outer part
    high = high & beyond_high if np.sum(high & beyond_high) >= MIN_POINTS else high
    low = low & beyond_low if np.sum(low & beyond_low) >= MIN_POINTS else low
    at_high = _crossing(ramp_line, _line(T[high], e[high], f"{what} martensite plateau"), what)
    at_low = _crossing(ramp_line, _line(T[low], e[low], f"{what} austenite plateau"), what)
    return at_high, at_low


def _smoothed(temperature: np.ndarray) -> np.ndarray:
    """Moving average of the temperature (edges padded), against sensor noise."""
    T = np.asarray(temperature, float)
    if T.size < 2 * SMOOTHING_SAMPLES:
        raise TangentError(
            f"tangent method: needs at least {2 * SMOOTHING_SAMPLES} samples, found {T.size}"
        )
    kernel = np.ones(SMOOTHING_SAMPLES) / SMOOTHING_SAMPLES
    return np.convolve(np.pad(T, SMOOTHING_SAMPLES // 2, mode="edge"), kernel, mode="valid")


def split_branches(temperature: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Boolean masks of the heating and cooling samples: the rising and falling stretches
    between the smoothed temperature's turning points (reversals under 20 % of the range are
    noise, e.g. a latent-heat plateau, and do not split a branch)."""
    smooth = _smoothed(temperature)
    points = turning_points(smooth, CYCLE_HYSTERESIS * np.ptp(smooth))
    heating = np.zeros(smooth.size, dtype=bool)
    cooling = np.zeros(smooth.size, dtype=bool)
    for a, b in zip(points[:-1], points[1:], strict=True):
        (heating if smooth[b] > smooth[a] else cooling)[a : b + 1] = True
    both = heating & cooling  # a turning point ends one branch and starts the next
    heating[both], cooling[both] = False, False
    return heating, cooling


def tangent_temperatures(temperature: np.ndarray, strain: np.ndarray) -> Tangents:
    """As, Af, Ms, Mf [degC] of a loop that is heated through the transformation and cooled back."""
    heating, cooling = split_branches(temperature)
    T, e = np.asarray(temperature, float), np.asarray(strain, float)
    if heating.sum() < 4 * MIN_POINTS or cooling.sum() < 4 * MIN_POINTS:
        raise TangentError("tangent method: the record needs both a heating and a cooling branch")
    # heating starts on the martensite (high-strain) side; cooling starts on the austenite side
    As, Af = branch_tangents(T[heating], e[heating], "heating branch")
    Mf, Ms = branch_tangents(T[cooling], e[cooling], "cooling branch")
    return Tangents(As=As, Af=Af, Ms=Ms, Mf=Mf)


def turning_points(temperature: np.ndarray, hysteresis: float) -> list[int]:
    """Indices of the temperature's extremes, ignoring reversals smaller than ``hysteresis``.

    The classic zig-zag: a maximum is confirmed once the temperature has fallen ``hysteresis``
    below it (and a minimum once it has risen as much), so sensor noise on a plateau makes no
    turning point. The first and last samples are included.
    """
    T = np.asarray(temperature, float)
    points, direction, low, high, extreme = [0], 0, 0, 0, 0
    for i in range(1, T.size):
        if direction == 0:  # not yet known whether the record starts by rising or falling
            low = i if T[i] < T[low] else low
            high = i if T[i] > T[high] else high
            if T[i] - T[low] >= hysteresis:
                points += [high, low] if 0 < high < low else [low]
                direction, extreme = 1, i
            elif T[high] - T[i] >= hysteresis:
                points += [low, high] if 0 < low < high else [high]
                direction, extreme = -1, i
        elif direction * (T[i] - T[extreme]) > 0:
            extreme = i
        elif direction * (T[extreme] - T[i]) >= hysteresis:
            points.append(extreme)
            direction, extreme = -direction, i
    points.append(T.size - 1)
    return sorted(set(points))


def largest_cycle(temperature: np.ndarray, strain: np.ndarray) -> slice:
    """The heating-then-cooling cycle of a record with the largest strain range.

    A record with several cycles (a full one and a minor loop, say) would mix their branches
    in the tangent method; this picks one: from a temperature minimum over the next maximum to
    the minimum after it (or the record's end).
    """
    T, e = np.asarray(temperature, float), np.asarray(strain, float)
    smooth = _smoothed(T)
    points = turning_points(smooth, CYCLE_HYSTERESIS * np.ptp(smooth))
    cycles = [
        slice(points[i], points[i + 2] + 1)
        for i in range(len(points) - 2)
        if smooth[points[i + 1]] > smooth[points[i]]
    ]
    if not cycles:
        return slice(0, T.size)
    return max(cycles, key=lambda c: np.ptp(e[c]))


@dataclass(frozen=True, kw_only=True)
class StressFree:
    """Zero-stress transformation temperatures [degC] and stress-influence coefficients [Pa/degC]."""

    As: float
    Af: float
    Ms: float
    Mf: float
    CA: float
    CM: float


def clausius_clapeyron(stresses: np.ndarray, tangents: list[Tangents]) -> StressFree:
    """Straight lines T(sigma) = T0 + sigma / C through the tangent temperatures of several loops.

    One C for the austenite pair (As, Af) and one for the martensite pair (Ms, Mf), each fitted
    jointly with its two intercepts (least squares). ``stresses`` in Pa.
    """
    sigma = np.asarray(stresses, float)
    if sigma.size < 2 or np.ptp(sigma) == 0:
        raise TangentError("Clausius-Clapeyron: needs loops at two or more stress levels")

    def pair(start: np.ndarray, finish: np.ndarray) -> tuple[float, float, float]:
        # unknowns [T_start0, T_finish0, 1/C]: T = T0 + sigma (1/C)
        n = sigma.size
        a = np.zeros((2 * n, 3))
        a[:n, 0], a[n:, 1], a[:, 2] = 1.0, 1.0, np.concatenate([sigma, sigma])
        (t_start, t_finish, inverse), *_ = np.linalg.lstsq(
            a, np.concatenate([start, finish]), rcond=None
        )
        if not inverse > 0:
            raise TangentError("Clausius-Clapeyron: the temperatures do not rise with stress")
        return float(t_start), float(t_finish), float(1.0 / inverse)

    As, Af, CA = pair(np.array([t.As for t in tangents]), np.array([t.Af for t in tangents]))
    Ms, Mf, CM = pair(np.array([t.Ms for t in tangents]), np.array([t.Mf for t in tangents]))
    return StressFree(As=As, Af=Af, Ms=Ms, Mf=Mf, CA=CA, CM=CM)
