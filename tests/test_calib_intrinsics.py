"""Intrinsics from rendered ChArUco views of a known camera (distortion, blur, noise)."""

import numpy as np
import pytest

from privreal.calib import synthetic
from privreal.calib.board import BoardSpec, detect_board, load_board
from privreal.calib.intrinsics import calibrate_intrinsics
from privreal.errors import BadInput
from privreal.paths import CALIBRATION_DIR

SPEC = BoardSpec((7, 5), 0.035, 0.026, "DICT_5X5_100")


@pytest.fixture(scope="module")
def views():
    camera = synthetic.example_camera()
    renderer = synthetic.Renderer(camera)
    rng = np.random.default_rng(7)
    images = {
        f"view_{i:02d}.png": renderer.render(
            [synthetic.board_plane(SPEC, synthetic.random_board_view(SPEC, rng))], rng
        )
        for i in range(12)
    }
    return camera, images


def test_focal_length_within_0p2_percent(views):
    camera, images = views
    result = calibrate_intrinsics(images, SPEC)
    K = result.camera.K
    assert abs(K[0, 0] / camera.K[0, 0] - 1) < 0.002
    assert abs(K[1, 1] / camera.K[1, 1] - 1) < 0.002
    assert np.allclose(K[:2, 2], camera.K[:2, 2], atol=2.0)  # principal point, px
    assert abs(result.camera.dist[0] - camera.dist[0]) < 0.02  # k1
    assert result.rms_px < 0.2
    assert len(result.used) == 12 and not result.rejected


def test_views_without_board_are_listed_not_used(views):
    _, images = views
    blank = dict(images, **{"blank.png": np.full((480, 640), 90, np.uint8)})
    result = calibrate_intrinsics(blank, SPEC)
    assert result.rejected == {"blank.png": "board not found"}
    assert "blank.png" not in result.used


def test_too_few_views_is_bad_input(views):
    _, images = views
    few = dict(list(images.items())[:3])
    with pytest.raises(BadInput, match="need 4"):
        calibrate_intrinsics(few, SPEC)


def test_legacy_pattern_mismatch_finds_nothing():
    """With an even row count, a board printed in the other pattern convention gives 0 corners
    (hence the legacy_pattern flag)."""
    even = BoardSpec((6, 4), 0.035, 0.026, "DICT_5X5_100")
    legacy = BoardSpec((6, 4), 0.035, 0.026, "DICT_5X5_100", legacy_pattern=True)
    camera = synthetic.example_camera()
    rng = np.random.default_rng(1)
    image = synthetic.Renderer(camera).render(
        [synthetic.board_plane(even, synthetic.random_board_view(even, rng))], rng
    )
    assert detect_board(image, even) is not None
    assert detect_board(image, legacy) is None


def test_shipped_board_file_loads():
    spec = load_board(CALIBRATION_DIR / "charuco_7x5.yaml")
    assert spec == SPEC


@pytest.mark.parametrize(
    "text, message",
    [
        ("squares: [7, 5]\nsquare_m: 35\nmarker_m: 26\ndictionary: DICT_5X5_100\n", "metres"),
        ("squares: [7]\nsquare_m: 0.035\nmarker_m: 0.026\ndictionary: DICT_5X5_100\n", "two"),
        ("squares: [7, 5]\nsquare_m: 0.035\nmarker_m: 0.026\ndictionary: DICT_9X9\n", "unknown"),
        ("squares: [7, 5]\nsquare_m: 0.035\n", "marker_m"),
        ("squares: [7, 5\n", "not valid YAML"),
    ],
)
def test_bad_board_files(tmp_path, text, message):
    path = tmp_path / "board.yaml"
    path.write_text(text)
    with pytest.raises(BadInput, match=message):
        load_board(path)
