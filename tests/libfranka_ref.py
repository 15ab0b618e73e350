"""libfranka's own joint-position `limitRate`, from the libfranka.so that pylibfranka bundles.

pylibfranka has no Python binding for limitRate, and the C++ overload returns std::array by
value, so a tiny C++ shim (compiled here with g++ on first use, declaring the one overload
without libfranka's headers) runs it over a whole stream and is called through ctypes.
"""

import ctypes
import hashlib
import os
import subprocess
import tempfile
from functools import cache
from pathlib import Path

import numpy as np
import pylibfranka

SHIM = r"""
#include <array>
namespace franka {
std::array<double, 7> limitRate(const std::array<double, 7>& upper_limits_velocity,
                                const std::array<double, 7>& lower_limits_velocity,
                                const std::array<double, 7>& max_acceleration,
                                const std::array<double, 7>& max_jerk,
                                const std::array<double, 7>& commanded_positions,
                                const std::array<double, 7>& last_commanded_positions,
                                const std::array<double, 7>& last_commanded_velocities,
                                const std::array<double, 7>& last_commanded_accelerations);
}
using A = std::array<double, 7>;
static A row(const double* p) { A a; for (int i = 0; i < 7; ++i) a[i] = p[i]; return a; }
// Rate-limit q (n x 7) as libfranka's control loop does: the last command's velocity and
// acceleration are backward differences of the limited commands, from rest at q[0].
extern "C" void limit_stream(const double* q, int n, const double* upper, const double* lower,
                             const double* amax, const double* jmax, double* out) {
  A last_q = row(q), last_dq{}, last_ddq{};
  for (int i = 0; i < 7; ++i) out[i] = q[i];
  for (int k = 1; k < n; ++k) {
    A r = franka::limitRate(row(upper + 7 * k), row(lower + 7 * k), row(amax), row(jmax),
                            row(q + 7 * k), last_q, last_dq, last_ddq);
    for (int i = 0; i < 7; ++i) {
      double dq = (r[i] - last_q[i]) / 1e-3;
      last_ddq[i] = (dq - last_dq[i]) / 1e-3;
      last_dq[i] = dq;
      last_q[i] = r[i];
      out[7 * k + i] = r[i];
    }
  }
}
"""


@cache
def _shim() -> ctypes.CDLL:
    libdir = Path(pylibfranka.__file__).parent
    lib = next(p for p in sorted(libdir.glob("libfranka.so*")) if p.is_file())
    tag = hashlib.sha256((SHIM + str(lib)).encode()).hexdigest()[:16]
    out = Path(tempfile.gettempdir()) / f"privreal_limitrate_{tag}.so"
    if not out.exists():
        # Per-process names: pytest-xdist workers may build it at the same time on first use.
        src = out.with_suffix(f".{os.getpid()}.cpp")
        src.write_text(SHIM)
        tmp = out.with_suffix(f".{os.getpid()}.tmp.so")
        subprocess.run(
            [
                "g++",
                "-O2",
                "-shared",
                "-fPIC",
                str(src),
                str(lib),
                f"-Wl,-rpath,{libdir}",
                "-o",
                str(tmp),
            ],
            check=True,
        )
        tmp.replace(out)
        src.unlink()
    dll = ctypes.CDLL(str(out))
    dll.limit_stream.restype = None
    return dll


def limit_rate_stream(
    q: np.ndarray, upper: np.ndarray, lower: np.ndarray, a_max: np.ndarray, j_max: np.ndarray
) -> np.ndarray:
    """q (T, 7) rad after libfranka's limitRate at every tick.

    upper, lower: velocity limits per row (T, 7) rad/s, for row k evaluated at the previous
    command (exact for a stream that comes out unchanged); a_max, j_max (7,) rad/s^2, rad/s^3.
    """
    f64 = lambda x: np.ascontiguousarray(x, dtype=np.float64)  # noqa: E731
    q, upper, lower, a_max, j_max = map(f64, (q, upper, lower, a_max, j_max))
    out = np.empty_like(q)
    ptr = lambda x: x.ctypes.data_as(ctypes.POINTER(ctypes.c_double))  # noqa: E731
    _shim().limit_stream(
        ptr(q), ctypes.c_int(len(q)), ptr(upper), ptr(lower), ptr(a_max), ptr(j_max), ptr(out)
    )
    return out


def limit_with(q: np.ndarray, limits) -> np.ndarray:
    """limit_rate_stream with a RobotLimits' effective limits (FR3: position dependent)."""
    prev = np.vstack([q[:1], q[:-1]])
    lower, upper = limits.velocity_bounds(prev)
    return limit_rate_stream(q, upper, lower, limits.ddq_max_effective, limits.dddq_max_effective)
