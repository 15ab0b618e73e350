"""The result of one check: {"ok", "worst", "limit", "at"} (see `result`)."""

import numpy as np


def result(
    worst: float, limit, segment: int, sample: int | None, joint: int | None, **extra
) -> dict:
    """One check's verdict.

    worst: fraction of the limit used at the worst sample (0.93 = 93 %); ok iff worst <= 1.
    limit: the limit in SI units (per-joint list or float). at: where the worst sample is:
    segment index, sample (row) index, joint index (None where not per joint). extra: more
    keys (e.g. min_z_m).
    """
    limit = limit.tolist() if isinstance(limit, np.ndarray) else limit
    at = {"segment": segment, "sample": sample, "joint": joint}
    return {"ok": bool(worst <= 1.0), "worst": float(worst), "limit": limit, "at": at, **extra}


def worst_of(ratio: np.ndarray, limit, segment: int, **extra) -> dict:
    """Result for the largest entry of ratio (T, 7) (or (T,)): used fraction of the limit."""
    if ratio.size == 0:
        return result(0.0, limit, segment, None, None, **extra)
    k = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    joint = int(k[1]) if ratio.ndim == 2 else None
    return result(float(ratio[k]), limit, segment, int(k[0]), joint, **extra)
