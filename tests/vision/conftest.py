from __future__ import annotations

import pytest

from allibot_cli.vision.calibration_fit import BoardView, fit_board
from allibot_cli.vision.chessboard import find_corners
from tests.vision import scenes


@pytest.fixture(scope="session")
def cam():
    return scenes.camera()


def _views(cam, boards, tag):
    out = []
    for i, board in enumerate(boards):
        corners = find_corners(cam.render(board=board), *scenes.GRID)
        assert corners is not None, f"{tag} view {i}: board not found"
        out.append(BoardView(f"{tag}{i}", corners))
    return out


@pytest.fixture(scope="session")
def floor_views(cam):
    return _views(cam, scenes.floor_boards(), "floor")


@pytest.fixture(scope="session")
def tilted_views(cam):
    return _views(cam, scenes.tilted_boards(), "tilted")


@pytest.fixture(scope="session")
def calibration(cam, floor_views, tilted_views):
    """The full model: intrinsics from tilted and floor views, floor pose from the floor views."""
    return fit_board(
        floor_views + tilted_views,
        (scenes.WIDTH, scenes.HEIGHT),
        *scenes.GRID,
        scenes.SQUARE_M,
        marker_height_m=scenes.MARKER_HEIGHT_M,
    )
