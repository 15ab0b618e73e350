"""privreal: privileged-action curriculum for Franka skills, and their distillation into
trajectories a real Franka executes."""

__version__ = "0.1.0"
