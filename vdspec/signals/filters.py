"""Zero-phase low-pass filtering, one processing chain for measurement and simulation.

Seed 4.3.3: "definition of the maximum point is strongly dependent on the filtering process;
in order to guarantee high comparability between the simulation and the experimental results,
the same process chain should be employed." The filter is a Butterworth low-pass applied
forwards and backwards (scipy.signal.sosfiltfilt): no phase lag, so times are not shifted, and
the magnitude response is squared (-6 dB at the cutoff).
"""

from __future__ import annotations

import numpy as np

from vdspec.errors import AnalysisError


def lowpass(y: np.ndarray, dt: float, cutoff: float, order: int = 2) -> np.ndarray:
    """Zero-phase Butterworth low-pass of `order` with `cutoff` in Hz on samples `dt` apart."""
    nyquist = 0.5 / dt
    if not 0.0 < cutoff < nyquist:
        raise AnalysisError(f"filter cutoff {cutoff:g} Hz must lie between 0 and the Nyquist "
                            f"frequency {nyquist:g} Hz of the {dt:g} s grid",
                            hint="lower analysis.lowpass.cutoff or the options.sample_time")
    from scipy import signal

    sos = signal.butter(int(order), cutoff / nyquist, output="sos")
    y = np.asarray(y, dtype=float)
    padlen = min(3 * (2 * len(sos) + 1) * 2, y.size - 1)
    return signal.sosfiltfilt(sos, y, padlen=padlen)
