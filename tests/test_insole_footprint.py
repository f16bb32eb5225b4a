"""Tests of data_io.analysis.insole_footprint: masks, hull fill, summed map, ankle location, outlines, Figure 3.30."""

import numpy as np
import pytest

from data_io.analysis.insole_footprint import (
    estimate_ankle_location,
    fill_convex_hull,
    insole_mask,
    insole_outline,
    plot_mask_hull,
    summed_pressure_map,
)
from data_io.instruments.tekscan import F_SCAN_SPACING, InsoleRecording
from data_io.synthetic.insoles import synthetic_footprint


def test_mask_is_the_or_over_frames_and_trials():
    a = np.zeros((3, 4, 5))
    b = np.zeros((2, 4, 5))
    a[1, 0, 0] = 1.0
    b[0, 3, 4] = 2.0
    recordings = [InsoleRecording(x, np.ones((4, 5), bool), np.arange(len(x)), 0.01, 5e-3, 5e-3, 25e-6) for x in (a, b)]
    mask = insole_mask(recordings)
    assert mask.sum() == 2 and mask[0, 0] and mask[3, 4]
    assert summed_pressure_map(recordings)[3, 4] == 2.0


def test_hull_fill_fills_holes_and_nothing_outside():
    ring = np.zeros((10, 8), bool)
    ring[2:8, 1:6] = True
    ring[3:7, 2:5] = False  # a hollow rectangle
    filled = fill_convex_hull(ring)
    expected = np.zeros_like(ring)
    expected[2:8, 1:6] = True
    assert np.array_equal(filled, expected)
    corner = np.zeros((6, 6), bool)
    corner[0, :] = corner[:, 0] = True  # an L: its hull is the triangle below the anti-diagonal
    rows, cols = np.indices(corner.shape)
    assert np.array_equal(fill_convex_hull(corner), rows + cols <= 5)
    line = np.zeros((5, 5), bool)
    line[0, 0] = line[4, 4] = True  # collinear: the segment between
    assert np.array_equal(fill_convex_hull(line), np.eye(5, dtype=bool))
    _, footprint = synthetic_footprint()
    filled = fill_convex_hull(footprint)
    assert filled.sum() > footprint.sum() and np.array_equal(fill_convex_hull(filled), filled)


def test_outline_of_a_rectangular_mask_and_its_lateral_side():
    mask = np.zeros((60, 21), bool)
    mask[5:55, 3:18] = True  # 50 rows x 15 columns
    ankle = estimate_ankle_location(mask)
    assert ankle.row == pytest.approx(54.5 - 0.2 * 50) and ankle.col == 10.0
    h = F_SCAN_SPACING
    left = insole_outline(mask, ankle, h, h, side="left")
    toe, heel = (ankle.row - 4.5) * h, (ankle.row - 54.5) * h
    y_left, y_right = (ankle.col - 2.5) * h, (ankle.col - 17.5) * h
    x, y = left.polygon.T
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert area == pytest.approx(50 * 15 * h * h, rel=1e-12)  # counter-clockwise, sensel edges
    assert left.lateral == pytest.approx(np.array([[toe, y_right], [toe, y_left], [heel, y_left], [heel, y_right]]))
    right = insole_outline(mask, ankle, h, h, side="right")
    assert right.lateral == pytest.approx(np.array([[toe, y_left], [toe, y_right], [heel, y_right], [heel, y_left]]))
    limited = insole_outline(mask, ankle, h, h, side="left", row_limits=(10, 40))
    assert limited.polygon[:, 0].max() == pytest.approx((ankle.row - 9.5) * h)


def test_mask_hull_figure_shows_both_masks():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    _, footprint = synthetic_footprint()
    filled = fill_convex_hull(footprint)
    axes = plot_mask_hull(footprint, filled)
    assert np.array_equal(axes[0].images[0].get_array(), footprint.astype(float))
    assert np.array_equal(axes[1].images[0].get_array(), filled.astype(float))
    plt.close("all")
