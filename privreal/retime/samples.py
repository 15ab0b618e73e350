"""Seeded random smooth joint paths inside the Panda's range, for tests and benchmarks."""

import numpy as np

HOME_Q = np.array([0.0, 0.0, 0.0, -1.5708, 0.0, 1.5708, -0.7853])  # rad, robots/panda.toml [sim]


def random_smooth_path(
    seed: int, n_waypoints: int = 50, amplitude_rad: float = 0.3, n_harmonics: int = 3
) -> np.ndarray:
    """Waypoints (n_waypoints, 7) rad: HOME_Q plus a sum of random sinusoids per joint.

    Each harmonic k = 1 .. n_harmonics has amplitude U(-amplitude_rad, amplitude_rad) / k and a
    random phase; joint excursions stay within 2 * (1 + 1/2 + ... + 1/n_harmonics) *
    amplitude_rad of HOME_Q (1.1 rad for the defaults).
    """
    rng = np.random.default_rng(seed)
    u = np.linspace(0.0, 1.0, n_waypoints)[:, None]
    path = np.repeat(HOME_Q[None], n_waypoints, axis=0)
    for k in range(1, n_harmonics + 1):
        amp = rng.uniform(-amplitude_rad, amplitude_rad, 7) / k
        freq = k * rng.uniform(0.5, 1.5, 7)
        phase = rng.uniform(0.0, 2 * np.pi, 7)
        path += amp * (np.sin(2 * np.pi * freq * u + phase) - np.sin(phase))
    return path
