"""privreal: privileged-action curriculum for Franka skills, and their distillation into
trajectories a real Franka executes."""

import os

# Offscreen rendering (play --video) on machines without a display: MuJoCo picks its GL
# platform when it first creates a context, from this variable; EGL runs on Mesa's CPU
# rasterizer. A user's own MUJOCO_GL wins.
os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
