"""An insole's footprint: mask, convex hull, pressure sum, ankle location, sensel centres, outline (thesis 3.4.4-3.4.5).

The recordings come from :mod:`data_io.instruments.tekscan` (its module
docstring gives the insole grid: row 0 the toe end, columns towards the
person's right, for both feet). From all of a subject's trials of one foot:

1. the mask, the sensels active in any frame of any trial (a binary OR,
   :func:`insole_mask`), and its convex-hull fill that closes the gaps of
   the arch and toes (:func:`fill_convex_hull`, Figure 3.30; drawn by
   :func:`plot_mask_hull`);
2. the summed pressure map, the contour data on which the thesis placed
   the ankle by hand (:func:`summed_pressure_map`, Figure 3.33), and the
   automatic stand-in for that placement (:func:`estimate_ankle_location`,
   section 3.4.5);
3. the sensel centres in the foot frame (:func:`sensel_centres`) and the
   insole's outline within the chosen sensel limits (:func:`insole_outline`,
   Figure 3.31), which :mod:`data_io.analysis.base_of_support` places on
   the deck.

Foot frame F
------------
The *foot frame* F (section 3.5) has its origin at the ankle, x_F towards
the toe, y_F to the person's left, z_F along the deck normal. With the ankle
at fractional grid position ``(row_a, col_a)`` (:class:`AnkleLocation`), the
centre of sensel ``(r, c)`` is at::

    x_F = (row_a - r) * row_spacing        y_F = (col_a - c) * col_spacing

:func:`sensel_centres` returns these for the whole grid. Positions in F are
in m; spacings in m; grid locations in fractional sensel indices.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import matplotlib.pyplot as plt
import numpy as np
from scipy.spatial import ConvexHull, QhullError

from data_io.errors import DataFormatError, ParameterError
from data_io.instruments.tekscan import InsoleRecording

__all__ = [
    "ANKLE_FROM_HEEL_FRACTION",
    "AnkleLocation",
    "InsoleOutline",
    "estimate_ankle_location",
    "fill_convex_hull",
    "insole_mask",
    "insole_outline",
    "plot_mask_hull",
    "sensel_centres",
    "summed_pressure_map",
]

ANKLE_FROM_HEEL_FRACTION = 0.20
"""Default ankle position along the foot, as a fraction of the footprint's length from the heel.

Thesis section 3.4.5 puts the ankle "approximately just in front of the heel" and
read it manually off contour plots; this default (the ankle joint centre is about
a fifth of the foot length in front of the heel in adult anthropometry) is an
assumption for when no manual location is given."""


# ---------------------------------------------------------------------------
# Masks, hull and outline (section 3.4.4)
# ---------------------------------------------------------------------------


def insole_mask(recordings: Sequence[InsoleRecording] | InsoleRecording, *, threshold: float = 0.0) -> np.ndarray:
    """Sensels that read above ``threshold`` in any frame of any trial: the binary OR (thesis 3.4.4).

    Args:
        recordings: One foot's recordings of one subject (all trials).
        threshold: Reading above which a sensel counts as active (N, or counts).

    Returns:
        (rows, cols) bool.
    """
    if isinstance(recordings, InsoleRecording):
        recordings = [recordings]
    if not recordings:
        raise ParameterError("no recordings", name="recordings")
    shape = recordings[0].shape
    mask = np.zeros(shape, dtype=bool)
    for k, recording in enumerate(recordings):
        if recording.shape != shape:
            raise DataFormatError(f"recording {k} is {recording.shape}, the first {shape}",
                                  file=recording.source, field="ROWS",
                                  expected="one insole grid for all of a foot's trials")
        mask |= (recording.values > threshold).any(axis=0)
    return mask


def _grid_points(shape: tuple[int, int]) -> np.ndarray:
    rows, cols = np.indices(shape)
    return np.column_stack([rows.ravel(), cols.ravel()]).astype(float)


def fill_convex_hull(mask: np.ndarray) -> np.ndarray:
    """The mask with every sensel whose centre lies in the active sensels' convex hull set (thesis 3.4.4).

    The hull is scipy's (Qhull, :class:`scipy.spatial.ConvexHull`) of the
    active sensel centres in (row, column) index space; a sensel is inside
    when its centre satisfies every hull facet inequality to 1e-9 sensel,
    so sensels on the hull's edges count. One or two active sensels, or
    collinear ones, fill the segment between the extremes. Replaces the
    thesis' three-pass scan with the same result: the filled footprint of
    Figure 3.30.
    """
    mask = np.asarray(mask, dtype=bool)
    points = np.argwhere(mask).astype(float)
    if points.shape[0] == 0:
        return mask.copy()
    grid = _grid_points(mask.shape)
    try:
        hull = ConvexHull(points)
    except (QhullError, ValueError):
        # degenerate: all active sensels on one line (or one sensel)
        centre = points.mean(axis=0)
        _, _, vt = np.linalg.svd(points - centre)
        direction = vt[0]
        t = (points - centre) @ direction
        rel = grid - centre
        along = rel @ direction
        across = np.linalg.norm(rel - np.outer(along, direction), axis=1)
        inside = (across < 1e-9) & (along >= t.min() - 1e-9) & (along <= t.max() + 1e-9)
        return inside.reshape(mask.shape) | mask
    inside = (grid @ hull.equations[:, :2].T + hull.equations[:, 2]) <= 1e-9
    return inside.all(axis=1).reshape(mask.shape) | mask


def summed_pressure_map(recordings: Sequence[InsoleRecording] | InsoleRecording) -> np.ndarray:
    """(rows, cols) sum of every frame of every trial: the contour data of Figure 3.33 (N s / s, or counts)."""
    if isinstance(recordings, InsoleRecording):
        recordings = [recordings]
    return sum(recording.values.sum(axis=0) for recording in recordings)


@dataclass(frozen=True)
class AnkleLocation:
    """Ankle position within the insole grid, in fractional (row, column) sensel indices (thesis 3.4.5)."""

    row: float
    col: float


def estimate_ankle_location(
    filled_mask: np.ndarray,
    *,
    from_heel_fraction: float = ANKLE_FROM_HEEL_FRACTION,
) -> AnkleLocation:
    """Ankle within the footprint: ``from_heel_fraction`` of its length in front of the heel, mid-width there.

    The thesis located ankles manually on Figure 3.33's contour plots,
    "just in front of the heel" (section 3.4.5); this is the automatic
    stand-in (see :data:`ANKLE_FROM_HEEL_FRACTION`). The footprint's length
    runs from its first to its last active row (sensel edges); the column is
    the middle of the active sensels of the row at that level.
    """
    mask = np.asarray(filled_mask, dtype=bool)
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        raise DataFormatError("empty insole mask: no ankle location", field="mask",
                              expected="at least one active sensel")
    toe_edge, heel_edge = rows[0] - 0.5, rows[-1] + 0.5
    row = heel_edge - from_heel_fraction * (heel_edge - toe_edge)
    nearest = int(rows[np.argmin(np.abs(rows - row))])  # the closest row with active sensels
    cols = np.flatnonzero(mask[nearest])
    return AnkleLocation(row=float(row), col=float(0.5 * (cols[0] + cols[-1])))


def sensel_centres(
    shape: tuple[int, int], ankle: AnkleLocation, row_spacing: float, col_spacing: float
) -> np.ndarray:
    """(rows, cols, 2) centre of each sensel in the foot frame F (x_F to the toe, y_F left), m."""
    rows, cols = np.indices(shape, dtype=float)
    return np.stack([(ankle.row - rows) * row_spacing, (ankle.col - cols) * col_spacing], axis=-1)


@dataclass(frozen=True)
class InsoleOutline:
    """Outline of one insole in the foot frame F, m (thesis 3.4.4, Figure 3.31).

    Attributes:
        polygon: (P, 2) convex outline, counter-clockwise seen from above,
            on the outer sensel edges of the filled mask within the limits.
        lateral: (Q, 2) the part of ``polygon`` from the toe end round the
            outside of the foot to the heel end, starting and ending at the
            medial corners of the toe and heel edges: the piece the base of
            support uses (the inside edge is not needed, section 3.4.4).
        side: ``"left"`` or ``"right"``.
    """

    polygon: np.ndarray
    lateral: np.ndarray
    side: str


def insole_outline(
    filled_mask: np.ndarray,
    ankle: AnkleLocation,
    row_spacing: float,
    col_spacing: float,
    *,
    side: str,
    row_limits: tuple[int, int] | None = None,
    col_limits: tuple[int, int] | None = None,
) -> InsoleOutline:
    """Outline of the filled mask within sensel limits, in the foot frame (thesis 3.4.4-3.5).

    Args:
        filled_mask: (rows, cols) bool, from :func:`fill_convex_hull`.
        ankle: The ankle's grid location (:func:`estimate_ankle_location`).
        row_spacing, col_spacing: m.
        side: ``"left"`` or ``"right"`` foot (which side is lateral).
        row_limits, col_limits: Inclusive (first, last) sensel indices to
            keep, the thesis' manually chosen limits that drop outlier
            sensels; default the whole grid.

    Returns:
        An :class:`InsoleOutline`; its polygon runs along the outer edges
        (not centres) of the sensels, so it encloses their area.
    """
    if side not in ("left", "right"):
        raise ParameterError(f"side must be 'left' or 'right', got {side!r}", name="side")
    mask = np.asarray(filled_mask, dtype=bool).copy()
    rows, cols = mask.shape
    r0, r1 = row_limits if row_limits is not None else (0, rows - 1)
    c0, c1 = col_limits if col_limits is not None else (0, cols - 1)
    limited = np.zeros_like(mask)
    limited[r0:r1 + 1, c0:c1 + 1] = mask[r0:r1 + 1, c0:c1 + 1]
    active = np.argwhere(limited).astype(float)
    if active.shape[0] == 0:
        raise DataFormatError("no active sensel within the limits: no outline", field="mask",
                              expected="an active sensel within row_limits and col_limits")
    corners = (active[:, None, :] + np.array([[-0.5, -0.5], [-0.5, 0.5], [0.5, -0.5], [0.5, 0.5]])).reshape(-1, 2)
    foot = np.column_stack([(ankle.row - corners[:, 0]) * row_spacing, (ankle.col - corners[:, 1]) * col_spacing])
    hull = ConvexHull(foot)
    polygon = foot[hull.vertices]  # counter-clockwise (scipy, 2-D)
    x, y = polygon[:, 0], polygon[:, 1]
    tol = 1e-9
    toe = np.flatnonzero(x >= x.max() - tol)
    heel = np.flatnonzero(x <= x.min() + tol)
    # medial side: -y for the left foot, +y for the right foot
    medial = (lambda idx: idx[np.argmin(y[idx])]) if side == "left" else (lambda idx: idx[np.argmax(y[idx])])
    start, stop = int(medial(toe)), int(medial(heel))
    n = len(polygon)
    # counter-clockwise from the toe goes round +y (left) first: the left foot's lateral side
    step = 1 if side == "left" else -1
    chain = [start]
    k = start
    while k != stop:
        k = (k + step) % n
        chain.append(k)
    return InsoleOutline(polygon=polygon, lateral=polygon[chain], side=side)

# ---------------------------------------------------------------------------
# Plot (Figure 3.30)
# ---------------------------------------------------------------------------


def plot_mask_hull(mask: np.ndarray, filled: np.ndarray, *, axes=None):
    """Figure 3.30: the insole mask before and after the convex-hull fill, side by side.

    Returns the two matplotlib axes (made in a new figure unless ``axes``,
    a pair of axes, is given). Images are drawn toe up, as the thesis plots.
    """
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(5, 6), sharey=True)
    for ax, image, title in zip(axes, (mask, filled), ("mask", "convex hull")):
        ax.imshow(np.asarray(image, dtype=float), cmap="Greys", vmin=0, vmax=1, origin="upper",
                  interpolation="nearest")
        ax.set_title(title)
        ax.set_xlabel("column")
    axes[0].set_ylabel("row (toe at the top)")
    return axes
