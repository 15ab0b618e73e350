"""Turn a dense, noisy joint path into few smooth waypoints before retiming.

toppra on thousands of noisy points is slow and its result long: filter, then reduce.
"""

import numpy as np
from scipy.signal import butter, filtfilt

FILTER_ORDER = 2  # Butterworth order; filtfilt doubles it (zero phase)


def _low_pass(q: np.ndarray, dt: float, cutoff_hz: float) -> np.ndarray:
    """Zero-phase low-pass of q (T, 7); the first and last rows stay exactly as given."""
    nyquist = 0.5 / dt
    if cutoff_hz >= nyquist or len(q) <= 3 * (FILTER_ORDER + 1):
        return q.copy()
    b, a = butter(FILTER_ORDER, cutoff_hz / nyquist)
    y = filtfilt(b, a, q, axis=0, padtype="odd")
    u = np.linspace(0.0, 1.0, len(q))[:, None]
    y += (q[0] - y[0]) * (1 - u) + (q[-1] - y[-1]) * u
    y[[0, -1]] = q[[0, -1]]  # exact, not merely to rounding
    return y


def _douglas_peucker(q: np.ndarray, tolerance: float, fixed: np.ndarray) -> np.ndarray:
    """Indices of q (T, 7) to keep so that every dropped row lies within `tolerance` (max-norm,
    rad) of the joint-space chord between its kept neighbours; the rows `fixed` (and the ends)
    are always kept."""
    keep = np.zeros(len(q), dtype=bool)
    bounds = np.unique(np.r_[0, np.asarray(fixed, dtype=int), len(q) - 1])
    keep[bounds] = True
    stack = list(zip(bounds[:-1].tolist(), bounds[1:].tolist(), strict=True))
    while stack:
        i, k = stack.pop()
        if k - i < 2:
            continue
        a, chord = q[i], q[k] - q[i]
        inner = q[i + 1 : k] - a
        denom = float(chord @ chord)
        t = np.clip(inner @ chord / denom, 0.0, 1.0) if denom > 0 else np.zeros(k - i - 1)
        dist = np.max(np.abs(inner - t[:, None] * chord), axis=1)
        j = int(np.argmax(dist))
        if dist[j] > tolerance:
            keep[i + 1 + j] = True
            stack += [(i, i + 1 + j), (i + 1 + j, k)]
    return np.flatnonzero(keep)


def smooth_and_reduce(
    q_dense: np.ndarray,
    dt: float,
    cutoff_hz: float = 4.0,
    tolerance_rad: float = 2e-3,
    keep_rows: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Waypoints (N, 7) rad from a dense path q_dense (T, 7) rad sampled every dt s, and the
    times (N,) s the dense path passed them (from its first row).

    Zero-phase Butterworth low-pass at cutoff_hz (scipy filtfilt; the end rows are kept
    exactly), then Douglas-Peucker reduction: every filtered sample lies within tolerance_rad
    (max over joints) of the polyline through the returned waypoints. keep_rows: indices of
    q_dense that stay waypoints (their times are then exact multiples of dt).
    """
    q_dense = np.asarray(q_dense, dtype=float)
    smooth = _low_pass(q_dense, dt, cutoff_hz)
    kept = _douglas_peucker(smooth, tolerance_rad, np.array([] if keep_rows is None else keep_rows))
    return smooth[kept], kept * dt
