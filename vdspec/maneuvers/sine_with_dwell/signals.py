"""FMVSS 126 sine with dwell: the regulation's data processing (49 CFR 571.126 S7.11).

Arrays are plain, uniformly sampled, SI (s, rad, rad/s, m/s^2). One chain serves measurement and
simulation (seed 4.3.3): the zeroing range and the events (BOS, reversal, COS) come from the
steering-wheel angle, which is the same for both (the model is driven by the measured steering),
and the simulated outputs are filtered and zeroed exactly as the measured ones.

* S7.11.1-S7.11.3 ``phaseless``: "12-pole phaseless Butterworth" = a Butterworth low-pass of
  ``order`` (6) with -3 dB at the cutoff *per pass*, run forwards and backwards
  (``scipy.signal.sosfiltfilt`` with odd padding); SWA at 10 Hz, yaw rate and lateral
  acceleration at 6 Hz. The regulation does not say whether the cutoff is that of one pass or of
  the combined filter (-6 dB at the cutoff here); this is the per-pass reading. The padding is a
  duration, ``PAD_GRID`` times scipy's default count ``3 (2 sections + 1)`` (0.21 s for 6 poles:
  scipy's own padding at 100 Hz), so that the ends of the record are filtered alike at every rate
  (issue 12, item 9: scipy's count in samples is 21 ms at 1 kHz).
* S7.11.4 ``steering_rate``: central difference of the filtered SWA (``numpy.gradient``), then a
  centred running average over ``round(window / dt) + 1`` samples (11 at 0.1 s and 100 Hz); when
  that count is even (6 at 50 Hz) one more sample with both end weights halved, so that the
  average stays centred (an even box is half a sample off, 10 ms at 50 Hz).
* S7.11.5 ``zeroing_range``: the first instant |rate| exceeds 75 deg/s and stays above it for at
  least 200 ms (else the next exceedance, iteratively, S7.11.5.1); the zeroing range is the 1.0 s
  before it (S7.11.5.2): the round(1.0 s / dt) samples before that instant. Every channel is zeroed
  by its mean over that range.
* S7.11.6 ``find_events``: BOS, the first time the filtered, zeroed SWA reaches +5 deg (clockwise
  first) or -5 deg (counter-clockwise first) after the end of the zeroing range, interpolated;
  the direction is the sign of the first sample after the zeroing range with |SWA| >= 5 deg.
* the reversal: the SWA's zero crossing between its first and second peak (S5.2.1 "after the
  steering wheel angle changes sign"), interpolated;
* the dwell (S7.9.1): the second peak is held; the dwell level (the run's steering amplitude) is
  the median of the SWA over the samples within 5 % of the second peak, which must last at least
  ``DWELL_MIN`` (a plain sine stays within 5 % of its peak for 0.14 s at 0.7 Hz, the 0.5 s dwell
  for 0.64 s);
* S7.11.7 COS: the first return of the SWA to zero after the dwell, interpolated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vdspec.errors import AnalysisError

DWELL_MIN = 0.25  # s: least time within DWELL_BAND of the second peak (half the regulation's 0.5 s)
PAD_GRID = 0.01  # s per sample of scipy's default filtfilt padding count (the seed's grid)
DWELL_BAND = 0.05  # the dwell's samples: within 5 % of the second peak


@dataclass(frozen=True)
class Processing:
    """The S7.11 settings in SI (``Processing.of(analysis)``)."""

    steering_cutoff: float = 10.0         # Hz, S7.11.1
    response_cutoff: float = 6.0          # Hz, S7.11.2, S7.11.3
    order: int = 6                        # per pass (12 poles forwards and backwards)
    rate_window: float = 0.1              # s, S7.11.4
    zero_rate: float = math.radians(75.0)  # rad/s, S7.11.5.1
    zero_hold: float = 0.2                # s, S7.11.5.1 (0: the check dropped)
    zero_length: float = 1.0              # s, S7.11.5.2
    bos_threshold: float = math.radians(5.0)  # rad, S7.11.6

    @classmethod
    def of(cls, a) -> Processing:
        f, z = a["filter"], a["zeroing"]
        return cls(float(f["steering_cutoff"]), float(f["response_cutoff"]), int(f["order"]),
                   float(a["rate_average"]), float(z["rate"]), float(z["hold"]), float(z["length"]),
                   float(a["bos_threshold"]))


@dataclass(frozen=True)
class Zeroing:
    """The zeroing range of one run (S7.11.5), times on the run's time axis (s)."""

    start: float
    end: float                  # the accepted instant |rate| > threshold
    first_exceedance: float     # the first instant |rate| > threshold (= end unless rejected)
    rejected: int               # earlier exceedances rejected by the hold check
    steering_span: float        # peak-to-peak of the filtered SWA inside the range, rad
    samples: tuple[int, int] = (0, 0)  # the range's sample indices [first, end): round(length / dt) samples


@dataclass(frozen=True)
class Events:
    """The events of one sine with dwell (or of an averaged one), times in s."""

    direction: int              # +1: clockwise first (positive SWA), -1: counter-clockwise
    search_from: float          # BOS is searched from here (the end of the zeroing range)
    bos: float                  # S7.11.6
    reversal: float             # SWA sign change between the first and second peak
    dwell: tuple[float, float]  # first and last sample within 5 % of the second peak
    cos: float                  # S7.11.7
    amplitude: float            # the dwell level |SWA|, rad (the run's steering amplitude)

    def as_dict(self) -> dict:
        return {"direction": "cw" if self.direction > 0 else "ccw", "bos": self.bos,
                "reversal": self.reversal, "dwell": list(self.dwell), "cos": self.cos,
                "amplitude": self.amplitude}


def phaseless(x: np.ndarray, dt: float, cutoff: float, order: int = 6) -> np.ndarray:
    """S7.11.1-S7.11.3: Butterworth low-pass (``order`` per pass, -3 dB at ``cutoff`` Hz per pass)
    run forwards and backwards."""
    from scipy.signal import butter, sosfiltfilt

    nyquist = 0.5 / dt
    if not 0.0 < cutoff < nyquist:
        raise AnalysisError(f"filter cutoff {cutoff:g} Hz must lie between 0 and the Nyquist frequency "
                            f"{nyquist:g} Hz of the {dt:g} s grid",
                            hint="lower analysis.filter cutoffs or options.sample_time")
    sos = butter(int(order), cutoff, btype="low", fs=1.0 / dt, output="sos")
    x = np.asarray(x, dtype=float)
    pad = int(round(3 * (2 * len(sos) + 1) * PAD_GRID / dt))  # a duration (module doc)
    return sosfiltfilt(sos, x, padlen=max(0, min(pad, x.size - 1)))


def steering_rate(swa: np.ndarray, dt: float, window: float = 0.1) -> np.ndarray:
    """S7.11.4: central difference of the filtered SWA, centred running average over ``window``."""
    rate = np.gradient(np.asarray(swa, dtype=float), dt)
    n = int(round(window / dt)) + 1
    if n <= 1:
        return rate
    kernel = np.ones(n + 1 if n % 2 == 0 else n)
    if n % 2 == 0:  # centred: n + 1 samples, the two ends at half weight (module doc)
        kernel[0] = kernel[-1] = 0.5
    return np.convolve(rate, kernel / n, mode="same")


def zeroing_range(t: np.ndarray, swa: np.ndarray, rate: np.ndarray, p: Processing) -> Zeroing:
    """S7.11.5 on the filtered SWA ``swa`` and its rate; ``AnalysisError`` (run-neutral text: the
    caller names the run) when no instant qualifies or the range starts before the record."""
    dt = float(t[1] - t[0])
    above = np.abs(rate) > p.zero_rate
    starts = np.flatnonzero(above[1:] & ~above[:-1]) + 1
    hold = int(round(p.zero_hold / dt))
    k75 = None
    for k in starts:
        if hold == 0 or (k + hold < t.size and above[k:k + hold + 1].all()):
            k75 = int(k)
            break
    if k75 is None:
        if not starts.size:
            raise AnalysisError(
                f"the steering rate never exceeds {math.degrees(p.zero_rate):g} deg/s after the start of the "
                "record: no zeroing range (S7.11.5.1); is this a sine with dwell?",
                hint="the record must start with straight driving before the steer")
        raise AnalysisError(
            f"the steering rate never stays above {math.degrees(p.zero_rate):g} deg/s for "
            f"{p.zero_hold * 1000:g} ms: no zeroing range (S7.11.5.1)",
            hint="at small amplitudes (below about 27 deg) the opening rate stays above 75 deg/s for less "
                 "than 200 ms: analysis.zeroing.hold: 0 s ends the zeroing range at the first exceedance "
                 "(not the regulation's literal procedure)")
    end = float(t[k75])
    start = end - p.zero_length
    n = int(round(p.zero_length / dt))
    if k75 - n < 0:
        raise AnalysisError(
            f"the zeroing range would start at {start:.3f} s, before the record ({t[0]:g} s): the steer "
            f"starts {end - t[0]:.2f} s into the record, the zeroing range needs {p.zero_length:g} s of "
            "straight driving before it (S7.11.5.2)",
            hint="record at least 1 s (plus a margin for the filter) of straight driving before the steer")
    i0 = k75 - n
    return Zeroing(float(t[i0]), end, float(t[starts[0]]), int(np.sum(starts < k75)),
                   float(np.ptp(swa[i0:k75])) if n else 0.0, (i0, k75))


def zero(y: np.ndarray, t: np.ndarray, z: Zeroing) -> np.ndarray:
    """``y`` minus its mean over the zeroing range (S7.11.1-S7.11.3, "zeroed ... utilizing static
    pretest data")."""
    y = np.asarray(y, dtype=float)
    i0, i1 = z.samples
    return y - float(np.mean(y[i0:i1])) if i1 > i0 else y


def _crossing(t: np.ndarray, y: np.ndarray, level: float, k: int) -> float:
    """Time where ``y`` reaches ``level`` between samples k-1 and k (linear interpolation)."""
    if k <= 0:
        return float(t[0])
    y0, y1 = float(y[k - 1]), float(y[k])
    if y1 == y0:
        return float(t[k])
    return float(t[k - 1] + (level - y0) / (y1 - y0) * (t[k] - t[k - 1]))


def find_events(t: np.ndarray, swa: np.ndarray, search_from: float, p: Processing,
                direction: int | None = None) -> Events:
    """BOS, the reversal, the dwell and COS (S7.11.6, S7.11.7) on the filtered, zeroed SWA,
    searched from ``search_from`` (the end of the zeroing range). ``AnalysisError`` (run-neutral
    text) when the steering is not a sine with dwell."""
    t = np.asarray(t, dtype=float)
    swa = np.asarray(swa, dtype=float)
    th = p.bos_threshold
    k0 = int(np.searchsorted(t, search_from - 1e-12))
    big = np.flatnonzero(np.abs(swa[k0:]) >= th)
    if not big.size:
        raise AnalysisError(f"the steering-wheel angle never reaches {math.degrees(th):g} deg after the end "
                            f"of the zeroing range ({search_from:.3f} s): no beginning of steer (S7.11.6)",
                            hint="is this a sine-with-dwell run? The steering channel and its unit?")
    s = direction if direction is not None else (1 if swa[k0 + big[0]] > 0 else -1)
    u = s * swa
    k_bos = k0 + int(np.argmax(u[k0:] >= th)) if np.any(u[k0:] >= th) else None
    if k_bos is None:
        raise AnalysisError(f"the steering-wheel angle never reaches {s * math.degrees(th):+g} deg after "
                            f"{search_from:.3f} s: no beginning of steer (S7.11.6)")
    bos = _crossing(t, u, th, k_bos) if k_bos > k0 else float(t[k_bos])
    neg = np.flatnonzero(u[k_bos:] < 0.0)
    if not neg.size:
        raise AnalysisError(f"the steering-wheel angle never changes sign after the beginning of steer at "
                            f"{bos:.3f} s: no reversal, no second peak (S7.9.1)",
                            hint="a sine-with-dwell run steers one way and then the other")
    k_rev = k_bos + int(neg[0])
    reversal = _crossing(t, u, 0.0, k_rev)
    # the second half-cycle: from the reversal until the SWA is back at the initial side
    back = np.flatnonzero(u[k_rev:] >= 0.0)
    k_end = k_rev + int(back[0]) if back.size else t.size
    second = -u[k_rev:k_end]
    peak = float(np.max(second))
    near = np.flatnonzero(second >= (1.0 - DWELL_BAND) * peak)
    d0, d1 = float(t[k_rev + near[0]]), float(t[k_rev + near[-1]])
    if d1 - d0 < DWELL_MIN:
        raise AnalysisError(
            f"no dwell at the second steering peak: the steering stays within {DWELL_BAND:.0%} of its second "
            f"peak ({math.degrees(peak):.1f} deg) for {d1 - d0:.2f} s; a sine with dwell holds it 0.5 s "
            "(S7.9.1)", hint="is this a sine-with-dwell run, and not a sine or a lane change?")
    amplitude = float(np.median(second[near]))
    if not back.size:
        raise AnalysisError(
            f"the steering-wheel angle does not return to zero after the dwell ({d1:.3f} s): no completion "
            "of steer (S7.11.7)", hint="record past the end of the steer")
    cos = _crossing(t, u, 0.0, k_end)
    return Events(int(s), float(search_from), bos, reversal, (d0, d1), cos, amplitude)
