"""Reading the user's files (YAML, JSON, images) with one-line BadInput errors."""

import json
from pathlib import Path

import cv2
import numpy as np
import yaml

from privreal.errors import BadInput
from privreal.io.atomic import write_text_atomic


def read_yaml_mapping(path: Path, what: str) -> dict:
    """Parse a YAML file that must hold a mapping; `what` names it in error messages."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except OSError as exc:
        raise BadInput(f"cannot read {what} {path}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise BadInput(f"{what} {path} is not a text file (not UTF-8)") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise BadInput(f"{what} {path} is not valid YAML{where}") from None
    if not isinstance(data, dict):
        raise BadInput(f"{what} {path} must be a YAML mapping of keys to values")
    return data


def read_json_mapping(path: Path, what: str) -> dict:
    """Parse a JSON file that must hold an object."""
    try:
        data = json.loads(Path(path).read_text())
    except OSError as exc:
        raise BadInput(f"cannot read {what} {path}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise BadInput(f"{what} {path} is not a text file (not UTF-8)") from None
    except json.JSONDecodeError as exc:
        raise BadInput(f"{what} {path} is not valid JSON (line {exc.lineno}: {exc.msg})") from None
    if not isinstance(data, dict):
        raise BadInput(f"{what} {path} must be a JSON object")
    return data


def write_yaml(path: Path, data: dict) -> None:
    """Write `data` as block-style YAML, atomically."""
    write_text_atomic(Path(path), yaml.safe_dump(data, sort_keys=False, default_flow_style=None))


def read_gray(path: Path) -> np.ndarray:
    """Load an image as 8-bit grayscale, shape (H, W)."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise BadInput(f"cannot read image {path}: {exc.strerror}") from None
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_GRAYSCALE) if data else None
    if image is None:
        raise BadInput(f"cannot read image {path}: not an image file OpenCV can decode")
    return image


def require(data: dict, key: str, kind: type | tuple[type, ...], what: str):
    """data[key] checked against `kind` (bools are not numbers here), or BadInput."""
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if key not in data:
        raise BadInput(f"{what} lacks the key {key!r}")
    value = data[key]
    if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
        names = " or ".join(k.__name__ for k in kinds)
        raise BadInput(f"{what}: {key!r} must be {names}, got {value!r}")
    return value


IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


def expand_images(items: list[Path]) -> list[Path]:
    """Image paths from files, folders (their images, sorted) and quoted glob patterns."""
    paths: list[Path] = []
    for item in items:
        item = Path(item)
        if item.is_dir():
            found = sorted(p for p in item.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        elif any(ch in str(item) for ch in "*?["):
            found = sorted(Path(item.anchor or ".").glob(str(item.relative_to(item.anchor))))
        else:
            found = [item]
        if not found:
            raise BadInput(f"no images in {item}")
        paths.extend(found)
    return paths


def read_images(paths: list[Path]) -> dict[str, np.ndarray]:
    """Image file name -> (H, W) uint8 grey image; names must be unique (they key poses)."""
    images: dict[str, np.ndarray] = {}
    for path in paths:
        if path.name in images:
            raise BadInput(f"two images are named {path.name}; names pair images with poses")
        images[path.name] = read_gray(path)
    return images
