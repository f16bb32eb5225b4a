"""Tests of data_io.analysis.insole_force_centre: centres of force and the stuck-sensel smoothing."""

import numpy as np
import pytest

from data_io.analysis.insole_footprint import AnkleLocation, estimate_ankle_location, sensel_centres
from data_io.analysis.insole_force_centre import force_centre, suppress_stuck_sensels
from data_io.instruments.tekscan import F_SCAN_SPACING
from data_io.synthetic.insoles import synthetic_footprint, synthetic_insole_recording


def test_force_centre_of_a_single_loaded_sensel_is_that_sensels_centre():
    ankle = AnkleLocation(row=40.3, col=9.7)
    centres = sensel_centres((60, 21), ankle, F_SCAN_SPACING, 4.9e-3)
    values = np.zeros((3, 60, 21))
    values[0, 12, 4] = 37.0
    values[1, 55, 20] = 0.01
    values[2, 12, 4] = values[2, 14, 4] = 5.0  # two equal sensels: their midpoint
    result = force_centre(values, centres)
    assert result.position[0] == pytest.approx([(40.3 - 12) * F_SCAN_SPACING, (9.7 - 4) * 4.9e-3], abs=1e-15)
    assert result.position[1] == pytest.approx(centres[55, 20], abs=1e-15)
    assert result.position[2] == pytest.approx(centres[13, 4], abs=1e-15)
    assert result.total[2] == 10.0


def test_unloaded_frame_is_flagged_not_silently_nan():
    centres = sensel_centres((4, 3), AnkleLocation(1, 1), 5e-3, 5e-3)
    result = force_centre(np.zeros((2, 4, 3)) + np.array([0.0, 1.0])[:, None, None], centres)
    assert result.loaded.tolist() == [False, True]
    assert np.isnan(result.position[0]).all() and np.isfinite(result.position[1]).all()


def test_stuck_sensel_smoothing_restores_the_force_centre():
    _, footprint = synthetic_footprint(arch_gap=False)
    ankle = estimate_ankle_location(footprint)
    centre = np.array([[0.06, 0.0]])
    recording = synthetic_insole_recording(np.array([500.0]), centre, footprint, ankle)
    values = recording.values.copy()
    values[0, 8, 10] = 200 * values.max()  # a sensel in the toes stuck at a huge value
    centres = sensel_centres(recording.shape, ankle, F_SCAN_SPACING, F_SCAN_SPACING)
    stuck = force_centre(values, centres).position[0]
    smoothed = force_centre(suppress_stuck_sensels(values, recording.valid), centres).position[0]
    assert np.linalg.norm(stuck - centre[0]) > 0.03  # 4 cm off towards the toes
    assert np.linalg.norm(smoothed - centre[0]) < 1e-3  # the smoothing itself moves it 0.4 mm
    uniform = np.full((2, 5, 4), 3.0)
    assert np.array_equal(suppress_stuck_sensels(uniform), uniform)  # the mean of equal neighbours


def test_stuck_sensel_smoothing_adds_no_force_where_nothing_was_measured():
    values = np.array([[0.0, 0.0, 0.0, 0.0],  # an unloaded row beside loaded ones
                       [8.0, 40.0, 8.0, 0.0],
                       [6.0, 30.0, 6.0, 0.0],
                       [0.0, 0.0, 0.0, 0.0]])
    smoothed = suppress_stuck_sensels(values)
    assert (smoothed[[0, 3]] == 0.0).all()
    assert (smoothed <= values).all()  # a stuck-high sensel is lowered; nothing is raised
    assert smoothed.sum() < values.sum()  # the peaks of rows 1 and 2 exceed their neighbours' mean
    assert np.array_equal(suppress_stuck_sensels(np.zeros((2, 3, 4))), np.zeros((2, 3, 4)))


def test_a_row_maximum_below_its_neighbours_mean_is_not_stuck():
    values = np.array([[50.0, 50.0, 50.0],
                       [1.0, 2.0, 1.0],  # row maximum 2, neighbours' mean (50 + 60 + 1 + 1) / 4
                       [60.0, 60.0, 60.0]])
    smoothed = suppress_stuck_sensels(values)
    assert smoothed[1].tolist() == [1.0, 2.0, 1.0]
