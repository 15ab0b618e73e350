"""ChArUco board definitions (YAML), detection and printing.

Board YAML (see calibration/charuco_7x5.yaml):
    squares: [7, 5]        # squares along x (columns) and y (rows)
    square_m: 0.030        # chessboard square side, m
    marker_m: 0.022        # ArUco marker side, m
    dictionary: DICT_5X5_100
    legacy_pattern: false  # true for boards made by OpenCV < 4.6 or calib.io with even rows
"""

import dataclasses
from pathlib import Path

import cv2
import numpy as np

from privreal.calib.files import read_yaml_mapping, require
from privreal.errors import BadInput

MIN_CORNERS = 6  # fewer ChArUco corners than this make a pose or a calibration view unreliable


@dataclasses.dataclass(frozen=True)
class BoardSpec:
    """A ChArUco board: squares (x, y), square and marker sides in m, ArUco dictionary name."""

    squares: tuple[int, int]
    square_m: float
    marker_m: float
    dictionary: str = "DICT_5X5_100"
    legacy_pattern: bool = False

    def cv_board(self) -> cv2.aruco.CharucoBoard:
        board = cv2.aruco.CharucoBoard(
            self.squares, self.square_m, self.marker_m, aruco_dictionary(self.dictionary)
        )
        board.setLegacyPattern(self.legacy_pattern)
        return board

    @property
    def size_m(self) -> tuple[float, float]:
        """Board width and height, m."""
        return self.squares[0] * self.square_m, self.squares[1] * self.square_m

    def to_dict(self) -> dict:
        return {
            "squares": list(self.squares),
            "square_m": self.square_m,
            "marker_m": self.marker_m,
            "dictionary": self.dictionary,
            "legacy_pattern": self.legacy_pattern,
        }


def aruco_dictionary(name: str) -> cv2.aruco.Dictionary:
    """The predefined ArUco dictionary called `name` (e.g. 'DICT_5X5_100')."""
    code = getattr(cv2.aruco, name, None) if name.startswith("DICT_") else None
    if not isinstance(code, int):
        raise BadInput(f"unknown ArUco dictionary {name!r}; use a name like DICT_5X5_100")
    return cv2.aruco.getPredefinedDictionary(code)


def load_board(path: Path) -> BoardSpec:
    """Read and check a board YAML file."""
    what = f"board file {path}"
    data = read_yaml_mapping(path, "board file")
    squares = require(data, "squares", list, what)
    if len(squares) != 2 or not all(isinstance(n, int) and n >= 2 for n in squares):
        raise BadInput(f"{what}: 'squares' must be two integers >= 2, got {squares!r}")
    square_m = float(require(data, "square_m", (int, float), what))
    marker_m = float(require(data, "marker_m", (int, float), what))
    if not 0 < marker_m < square_m < 1:
        raise BadInput(f"{what}: need 0 < marker_m < square_m < 1 m (metres, not mm)")
    dictionary = require(data, "dictionary", str, what)
    legacy = data.get("legacy_pattern", False)
    if not isinstance(legacy, bool):
        raise BadInput(f"{what}: 'legacy_pattern' must be true or false")
    spec = BoardSpec(tuple(squares), square_m, marker_m, dictionary, legacy)
    n_markers = squares[0] * squares[1] // 2
    if aruco_dictionary(dictionary).bytesList.shape[0] < n_markers:
        raise BadInput(f"{what}: {dictionary} has fewer than the {n_markers} markers needed")
    return spec


def detector(spec: BoardSpec) -> cv2.aruco.CharucoDetector:
    """A ChArUco detector with sub-pixel marker corner refinement."""
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    return cv2.aruco.CharucoDetector(spec.cv_board(), cv2.aruco.CharucoParameters(), params)


def detect_board(
    image: np.ndarray, spec: BoardSpec, charuco: cv2.aruco.CharucoDetector | None = None
) -> tuple[np.ndarray, np.ndarray] | None:
    """Board corners seen in `image` (H, W) uint8.

    Returns (object points (N, 3) in the board frame, m; image points (N, 2), px), or None when
    fewer than MIN_CORNERS corners are found or they are collinear.
    """
    charuco = charuco or detector(spec)
    corners, ids, _, _ = charuco.detectBoard(image)
    if ids is None or len(ids) < MIN_CORNERS:
        return None
    board = charuco.getBoard()
    if board.checkCharucoCornersCollinear(ids):
        return None
    obj, img = board.matchImagePoints(corners, ids)
    return obj.reshape(-1, 3).astype(np.float64), img.reshape(-1, 2).astype(np.float64)


def render_board(spec: BoardSpec, square_px: int, margin_px: int = 0) -> np.ndarray:
    """The board as an image, (H, W) uint8, with `square_px` pixels per square and a white margin.

    The board origin (its top-left corner) is at continuous pixel coordinate (margin_px,
    margin_px); one pixel is square_m / square_px metres.
    """
    size = (spec.squares[0] * square_px, spec.squares[1] * square_px)
    board = spec.cv_board()
    try:
        image = board.generateImage(size, marginSize=0)
    except cv2.error:  # OpenCV 5.1 asserts at some sizes (60 px squares, 26/35 mm markers)
        double = board.generateImage((2 * size[0], 2 * size[1]), marginSize=0)
        image = cv2.resize(double, size, interpolation=cv2.INTER_AREA)
    m = margin_px
    return cv2.copyMakeBorder(image, m, m, m, m, cv2.BORDER_CONSTANT, value=255)
