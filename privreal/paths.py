"""Where the project's data lives: the checkout's robots/, calibration/, policies/."""

from importlib import metadata
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
ROBOTS_DIR = REPO_ROOT / "robots"
CALIBRATION_DIR = REPO_ROOT / "calibration"
POLICIES_DIR = REPO_ROOT / "policies"  # the shipped policies (docs/RESULTS.md)


def example_robot_data_dir() -> Path:
    """The `robots/` folder that the example-robot-data wheel installs (URDF, SRDF, meshes)."""
    dist = metadata.distribution("example-robot-data")
    path = Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))
    if not path.is_dir():
        raise FileNotFoundError(f"example-robot-data robots not found at {path}; reinstall it")
    return path


def panda_description_dir() -> Path:
    """panda_description/ with urdf/panda.urdf, srdf/panda.srdf and meshes/."""
    return example_robot_data_dir() / "panda_description"
