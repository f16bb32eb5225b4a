"""An insole's centre of force, frame by frame, after suppressing stuck sensels (thesis 3.4.6).

The foot's normal force is the sum of its sensels; its centre of force is
the value-weighted mean of the sensel centres (:func:`force_centre`). Some
sea-trial insoles had sensels that always read very large values; the
thesis' smoothing replaces the largest value of each row, then of each
column, by the mean of its four neighbours (:func:`suppress_stuck_sensels`).

Positions are in the frame of the sensel centres passed in: the foot frame F
of :func:`data_io.analysis.insole_footprint.sensel_centres` (origin at the
ankle, x_F to the toe, y_F to the person's left), m. Sensel values are N
(or raw counts before calibration: the centre depends only on their relative
values, so it needs no calibration, :mod:`data_io.analysis.insole_calibration`).
:mod:`data_io.analysis.base_of_support` carries the centres to the deck.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "ForceCentre",
    "force_centre",
    "suppress_stuck_sensels",
]


def suppress_stuck_sensels(values: np.ndarray, valid: np.ndarray | None = None) -> np.ndarray:
    """Thesis 3.4.6 smoothing against sensels that always read very large values.

    In each frame, the largest value of each row (longitudinal position) is
    replaced by the mean of its four neighbours (up, down, left, right;
    fewer at edges and corners; blank sensels excluded); then the same is
    done for the largest value of each column (lateral position), on the
    result of the first pass. A maximum is replaced only where it is stuck
    high, i.e. above its neighbours' mean: a row or column that is all zero
    (nothing measured) or whose maximum is below its neighbours' mean is
    left as it is, so the smoothing lowers values and never adds force.

    Args:
        values: (frames, rows, cols) or (rows, cols). Not modified.
        valid: (rows, cols) bool, False for blank sensels; default all valid.

    Returns:
        A new array of the shape of ``values``.
    """
    x = np.array(values, dtype=float, copy=True)
    single = x.ndim == 2
    if single:
        x = x[None]
    frames, rows, cols = x.shape
    valid = np.ones((rows, cols), dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
    weight = np.pad(valid.astype(float), 1)

    def neighbour_mean(a):
        padded = np.pad(a * valid, ((0, 0), (1, 1), (1, 1)))
        total = padded[:, :-2, 1:-1] + padded[:, 2:, 1:-1] + padded[:, 1:-1, :-2] + padded[:, 1:-1, 2:]
        count = weight[:-2, 1:-1] + weight[2:, 1:-1] + weight[1:-1, :-2] + weight[1:-1, 2:]
        return np.divide(total, count, out=np.zeros_like(total), where=count > 0)

    f = np.arange(frames)[:, None]
    # pass 1: largest of each row
    mean = neighbour_mean(x)
    r = np.arange(rows)[None, :]
    c = np.argmax(np.where(valid, x, -np.inf), axis=2)
    peak = x[f, r, c]
    x[f, r, c] = np.where(valid[r, c] & (peak > 0) & (peak > mean[f, r, c]), mean[f, r, c], peak)
    # pass 2: largest of each column
    mean = neighbour_mean(x)
    c = np.arange(cols)[None, :]
    r = np.argmax(np.where(valid, x, -np.inf), axis=1)
    peak = x[f, r, c]
    x[f, r, c] = np.where(valid[r, c] & (peak > 0) & (peak > mean[f, r, c]), mean[f, r, c], peak)
    return x[0] if single else x


@dataclass(frozen=True)
class ForceCentre:
    """Per-frame centre of force of one insole (thesis 3.4.6).

    Attributes:
        total: (frames,) summed sensel values (N, or counts before calibration).
        position: (frames, 2) centre of force in the frame of the ``centres``
            passed (foot frame F: x to the toe, y left), m. NaN where not
            ``loaded``; check the flag.
        loaded: (frames,) bool, total above ``min_total``.
    """

    total: np.ndarray
    position: np.ndarray
    loaded: np.ndarray


def force_centre(
    values: np.ndarray,
    centres: np.ndarray,
    *,
    min_total: float = 0.0,
) -> ForceCentre:
    """Value-weighted mean sensel centre of each frame: the foot's centre of force (thesis 3.4.6).

    Args:
        values: (frames, rows, cols) sensel values, >= 0 (optionally after
            :func:`suppress_stuck_sensels`). Not modified.
        centres: (rows, cols, 2) sensel centres, m (:func:`data_io.analysis.insole_footprint.sensel_centres`).
        min_total: Frames whose sum is not above this are flagged unloaded
            (``loaded`` False, position NaN): an unloaded foot has no centre.
    """
    values = np.asarray(values, dtype=float)
    centres = np.asarray(centres, dtype=float)
    if values.ndim != 3 or centres.shape != values.shape[1:] + (2,):
        raise ValueError(f"values {values.shape} and centres {centres.shape} do not match")
    total = values.sum(axis=(1, 2))
    moment = np.einsum("frc,rck->fk", values, centres)
    loaded = total > min_total
    position = np.full((values.shape[0], 2), np.nan)
    position[loaded] = moment[loaded] / total[loaded, None]
    return ForceCentre(total=total, position=position, loaded=loaded)
