"""Tests of data_io.analysis.insole_calibration: the line from an insole's summed reading to a reference force."""

import numpy as np
import pytest

from data_io.analysis.insole_calibration import apply_calibration, calibrate_insole, calibrate_trials
from data_io.analysis.insole_footprint import estimate_ankle_location, fill_convex_hull
from data_io.errors import DataFormatError
from data_io.synthetic.insoles import synthetic_footprint, synthetic_insole_recording


def test_calibration_recovers_the_insoles_scale_and_offset():
    rng = np.random.default_rng(3)
    force = 350 + 120 * np.sin(np.linspace(0, 40, 3000)) + 20 * rng.standard_normal(3000)  # N
    reading = 0.37 * force + 12.0  # the insole: reading = scale * F + offset
    calibration = calibrate_insole(reading + 0.2 * rng.standard_normal(3000), force)
    assert calibration.insole_scale == pytest.approx(0.37, rel=2e-3)
    assert calibration.insole_offset == pytest.approx(12.0, abs=0.5)
    assert calibration.correlation > 0.999
    trials = calibrate_trials([(reading, force), (2 * reading, force)])  # per trial
    assert trials[1].gain == pytest.approx(trials[0].gain / 2, rel=1e-9)


def test_calibration_of_a_synthetic_raw_insole_and_its_applied_force():
    _, footprint = synthetic_footprint()
    ankle = estimate_ankle_location(fill_convex_hull(footprint))
    force = 300 + 100 * np.sin(np.linspace(0, 20, 400))
    centre = np.column_stack([np.full(400, 0.05), np.zeros(400)])
    recording = synthetic_insole_recording(force, centre, footprint, ankle, scale=150.0, offset=2000.0, raw=True)
    calibration = calibrate_insole(recording.total(), force)
    assert calibration.gain == pytest.approx(1 / 150.0, rel=1e-9)
    assert calibration.offset == pytest.approx(-2000.0 / 150.0, rel=1e-9)
    assert np.abs(apply_calibration(recording, calibration) - force).max() < 1e-8


def test_calibration_rejects_a_flat_reading_and_mismatched_lengths():
    with pytest.raises(DataFormatError, match="does not vary"):
        calibrate_insole(np.full(100, 5.0), np.linspace(0, 1, 100))
    with pytest.raises(DataFormatError, match="differ"):
        calibrate_insole(np.ones(10), np.ones(11))
