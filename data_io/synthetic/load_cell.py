"""Synthetic load-cell recordings with known truth: what the ATI cell under the left foot records.

The instrument, its frame and its file are :mod:`data_io.instruments.load_cell`
(thesis section 3.4.1): the model frame is the cell's frame turned by 135 deg
about Z, ``f_MODEL = R_z f_LC`` (eqs. 3.14-3.15). :func:`synthetic_load_cell_recording`
goes the other way, from a model-frame force and moment to the instrument
frame, with noise.
"""

from __future__ import annotations

import numpy as np

from data_io.instruments.load_cell import LOAD_CELL_ROTATION_DEG, LoadCellRecording, load_cell_rotation

__all__ = ["synthetic_load_cell_recording"]


def synthetic_load_cell_recording(
    time: np.ndarray,
    force_model: np.ndarray,
    moment_model: np.ndarray | None = None,
    *,
    force_noise: float = 0.0,
    moment_noise: float = 0.0,
    rng: np.random.Generator | None = None,
    degrees: float = LOAD_CELL_ROTATION_DEG,
) -> LoadCellRecording:
    """An instrument-frame recording of a model-frame foot force (the inverse of eq. 3.14).

    Args:
        time: (N,) s, uniform.
        force_model: (N, 3) N, left-foot deck reaction in the model (ship) frame,
            e.g. :attr:`data_io.synthetic.standing_subject.StandingSubject.left_force`.
        moment_model: (N, 3) N m about the load cell's origin; default zero.
        force_noise, moment_noise: Gaussian noise per axis, N and N m.
        rng: Random generator for the noise.
        degrees: The instrument frame from the model frame about Z (eq. 3.15).
    """
    force_model = np.asarray(force_model, dtype=float)
    moment_model = np.zeros_like(force_model) if moment_model is None else np.asarray(moment_model, dtype=float)
    R = load_cell_rotation(degrees)
    force = force_model @ R  # R^T f, row-wise
    moment = moment_model @ R
    if force_noise or moment_noise:
        rng = np.random.default_rng() if rng is None else rng
        force = force + force_noise * rng.standard_normal(force.shape)
        moment = moment + moment_noise * rng.standard_normal(moment.shape)
    return LoadCellRecording(time, force, moment, frame="instrument")
