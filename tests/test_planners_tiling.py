import numpy as np
import pytest
import torch

from brushbot.core.brush import Brush
from brushbot.planners.base import Plan
from brushbot.planners.tiling import Tile, crop, plan_tiled, tile_grid


def test_grid_covers_the_canvas_with_overlap_and_keeps_tiles_square():
    for aspect in (1.0, 1.5, 0.6):
        grid = tile_grid(4, aspect)
        side = grid[0].side
        assert all(t.side == side for t in grid)
        assert all(0 <= t.x and t.x + t.side <= 1 + 1e-9 for t in grid)
        assert all(0 <= t.y and t.y + t.side <= aspect + 1e-9 for t in grid)
        xs = np.linspace(0, 1, 50)
        ys = np.linspace(0, aspect, 50)
        for x in xs:
            for y in ys:
                assert any(t.x <= x <= t.x + t.side and t.y <= y <= t.y + t.side for t in grid)
        assert side > 1 / 4  # enlarged, so neighbours overlap


def test_tile_coordinates_map_to_the_canvas():
    t = Tile(0.25, 0.5, 0.5)
    ctrl = np.array([[[0, 0], [0.5, 0.5], [1, 1]]], dtype=float)
    np.testing.assert_allclose(t.to_canvas(ctrl)[0], [[0.25, 0.5], [0.5, 0.75], [0.75, 1.0]])


def test_crop_samples_the_tile_region():
    img = np.zeros((100, 200, 3), np.float32)
    img[:, 100:] = 1.0  # right half white
    out = crop(img, Tile(0.5, 0.0, 0.25), 32)
    assert out.shape == (32, 32, 3) and out.min() > 0.99
    out = crop(img, Tile(0.0, 0.0, 0.25), 32)
    assert out.max() < 0.01


class MarkCentre:
    """A planner that paints one stroke through the middle of each target (to test mapping)."""

    name = "mark"

    def plan(self, targets, strokes, brush, *, masks=None, canvas=None, progress=None):
        b = targets.shape[0]
        line = torch.tensor([[0.4, 0.5], [0.5, 0.5], [0.6, 0.5]])
        ctrl = line.expand(b, strokes, 3, 2).clone()
        rgb = targets[:, :, targets.shape[2] // 2, targets.shape[3] // 2][:, None].expand(b, strokes, 3)
        return Plan(ctrl, rgb.clone(), targets)


def test_tiled_plan_maps_every_tile_stroke_to_its_tile_and_uses_a_finer_brush():
    img = np.random.default_rng(0).random((90, 120, 3)).astype(np.float32)
    brush = Brush()
    s = plan_tiled(MarkCentre(), img, brush, whole_strokes=2, tile_strokes=1, tiles=3)
    grid = tile_grid(3, 90 / 120)
    assert len(s.ctrl) == 2 + len(grid)
    np.testing.assert_allclose(s.widths[:2], brush.width)
    np.testing.assert_allclose(s.widths[2:], brush.width * grid[0].side)
    for stroke, tile in zip(s.ctrl[2:], grid, strict=True):
        centre = stroke[1]
        assert centre[0] == pytest.approx(tile.x + tile.side / 2)
        assert centre[1] == pytest.approx(tile.y + tile.side / 2)


class RecordsPaints(MarkCentre):
    """MarkCentre that notes, per pass, whether it was handed paints to plan in."""

    def __init__(self) -> None:
        self.given: list[bool] = []

    def plan(self, targets, strokes, brush, *, masks=None, canvas=None, progress=None, palette=None):
        self.given.append(palette is not None)
        return super().plan(targets, strokes, brush, masks=masks, canvas=canvas, progress=progress)


def test_the_whole_pass_is_planned_in_the_paints_and_the_tiles_in_continuous_colour():
    img = np.random.default_rng(0).random((64, 64, 3)).astype(np.float32)
    planner = RecordsPaints()
    plan_tiled(planner, img, Brush(), whole_strokes=2, tile_strokes=1, tiles=2, palette=np.eye(3))
    assert planner.given == [True, False]
