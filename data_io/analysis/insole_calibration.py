"""Calibration of an insole's summed reading against a reference normal force (thesis 3.4.3).

The sea-trial insoles gave uncalibrated raw counts
(:class:`~data_io.instruments.tekscan.InsoleRecording` with ``unit == "raw"``).
Each insole's summed reading is fitted, trial by trial, with a straight line
to a reference normal force: for the left foot the load cell's
(:mod:`data_io.instruments.load_cell`), for the right foot the normal
component of eq. (3.33), ``f_R = m a_CoM - f_L``
(:func:`data_io.analysis.subject_mass.right_foot_force`). The calibration is
``force = gain * sum + offset``: ``gain`` in N per unit of the summed reading
(N per count for raw data), ``offset`` in N. It applies to the foot's total
normal force only; the centre of force
(:mod:`data_io.analysis.insole_force_centre`) needs none.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from data_io.errors import DataFormatError
from data_io.instruments.tekscan import InsoleRecording

__all__ = [
    "InsoleCalibration",
    "apply_calibration",
    "calibrate_insole",
    "calibrate_trials",
]


@dataclass(frozen=True)
class InsoleCalibration:
    """Linear calibration of an insole's summed reading, ``force = gain * sum + offset``.

    Attributes:
        gain: N per unit of the summed reading (N per count for raw data).
        offset: N.
        correlation: Pearson r between the summed reading and the reference.
        residual_rms: RMS of reference - calibrated sum, N.
        samples: Samples used.
    """

    gain: float
    offset: float
    correlation: float
    residual_rms: float
    samples: int

    @property
    def insole_scale(self) -> float:
        """The insole's own sensitivity, reading per N: ``1 / gain``."""
        return 1.0 / self.gain

    @property
    def insole_offset(self) -> float:
        """The insole's own zero offset, in reading units: ``-offset / gain``."""
        return -self.offset / self.gain


def calibrate_insole(summed_reading: np.ndarray, reference_force: np.ndarray) -> InsoleCalibration:
    """Best-fit line from an insole's summed reading to a reference normal force (thesis 3.4.3).

    Left insole: the reference is the load cell's normal force (model-frame
    z, :func:`data_io.instruments.load_cell.to_model_frame`). Right insole: the normal
    component of eq. (3.33), :func:`data_io.analysis.subject_mass.right_foot_force`.
    Least squares of the reference on the reading, so a reading that is
    ``a * F + b`` gives ``gain = 1 / a``, ``offset = -b / a``. Both series
    must be on one clock and of equal length (one trial; the thesis fits each
    trial separately, see :func:`calibrate_trials`).

    Raises:
        DataFormatError: lengths differ, NaN/inf, fewer than 3 samples, or a
            reading that does not vary (no line can be fitted).
    """
    x = np.asarray(summed_reading, dtype=float)
    y = np.asarray(reference_force, dtype=float)
    if x.ndim != 1 or x.shape != y.shape:
        raise DataFormatError(f"summed reading {x.shape} and reference {y.shape} differ",
                              field="reference_force", expected="two (N,) arrays on one clock")
    for name, array in (("summed_reading", x), ("reference_force", y)):
        bad = np.flatnonzero(~np.isfinite(array))
        if bad.size:
            raise DataFormatError(f"{name} holds NaN or infinity", frame=int(bad[0]), field=name,
                                  expected="finite values")
    if x.size < 3:
        raise DataFormatError(f"{x.size} samples", field="summed_reading", expected="at least 3")
    dx = x - x.mean()
    sxx = float(dx @ dx)
    if sxx <= (1e-12 * max(1.0, float(np.abs(x).max()))) ** 2 * x.size:
        raise DataFormatError("the summed insole reading does not vary: no calibration line",
                              field="summed_reading", expected="a reading that follows the load")
    dy = y - y.mean()
    gain = float(dx @ dy) / sxx
    offset = float(y.mean() - gain * x.mean())
    residual = y - (gain * x + offset)
    syy = float(dy @ dy)
    r = float(dx @ dy) / np.sqrt(sxx * syy) if syy > 0 else 0.0
    return InsoleCalibration(gain, offset, r, float(np.sqrt(np.mean(residual**2))), int(x.size))


def calibrate_trials(
    trials: Sequence[tuple[np.ndarray, np.ndarray]],
) -> list[InsoleCalibration]:
    """:func:`calibrate_insole` for each ``(summed_reading, reference_force)`` trial."""
    return [calibrate_insole(reading, reference) for reading, reference in trials]


def apply_calibration(recording: InsoleRecording, calibration: InsoleCalibration) -> np.ndarray:
    """(frames,) calibrated normal force of the foot, N: ``gain * total + offset``.

    The offset belongs to the sum, not to single sensels, so sensel values
    are not rescaled; force centres
    (:func:`data_io.analysis.insole_force_centre.force_centre`) depend only on
    the sensels' relative values and need no calibration.
    """
    return calibration.gain * recording.total() + calibration.offset
