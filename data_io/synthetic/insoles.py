"""Synthetic insole data with known truth: a footprint and recordings of a given force and centre of force.

For tests, benchmarks and notebooks, in place of the sea-trial insoles
(thesis 3.4.3-3.4.6). :func:`synthetic_footprint` draws a plausible adult
footprint on the F-Scan grid (:mod:`data_io.instruments.tekscan`), with an
arch gap and toe gaps for the convex-hull fill of Figure 3.30 to close.
:func:`synthetic_insole_recording` fills it, frame by frame, with sensel
values whose sum is the given normal force (N, optionally miscalibrated as
``scale * force + offset``, as raw counts) and whose centre of force is the
given point in the foot frame F of
:func:`data_io.analysis.insole_footprint.sensel_centres` (m, origin at the
ankle, x_F to the toe, y_F to the person's left), so that calibration
(:mod:`data_io.analysis.insole_calibration`) and the centre of force
(:mod:`data_io.analysis.insole_force_centre`) can be checked against the
truth.
"""

from __future__ import annotations

import numpy as np

from data_io.analysis.insole_footprint import AnkleLocation, sensel_centres
from data_io.errors import ParameterError
from data_io.instruments.tekscan import F_SCAN_COLS, F_SCAN_ROWS, F_SCAN_SPACING, InsoleRecording

__all__ = [
    "synthetic_footprint",
    "synthetic_insole_recording",
]

_TILT_ITERATIONS = 6  # Newton steps of synthetic_insole_recording's tilt


def synthetic_footprint(
    shape: tuple[int, int] = (F_SCAN_ROWS, F_SCAN_COLS),
    *,
    spacing: float = F_SCAN_SPACING,
    foot_length: float = 0.26,
    foot_width: float = 0.095,
    arch_gap: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """A plausible adult footprint on an insole grid: (insole, footprint) bool masks (rows, cols).

    ``insole`` is the trimmed insole (False sensels are written as ``B``):
    a rounded outline ``foot_length`` x ``foot_width`` (m) starting two rows
    from the top. ``footprint`` is the part that touches the shoe: heel and
    forefoot pads joined along the lateral side, with a medial arch gap and
    a few toe gaps, so that the convex-hull fill (Figure 3.30) has holes to
    fill. The grid is symmetric in the columns, so it serves either foot.
    """
    rows, cols = shape
    r, c = np.indices(shape, dtype=float)
    x = (r - 2.0) * spacing  # from the toe end, m
    y = (c - (cols - 1) / 2.0) * spacing  # across, m
    u = x / foot_length  # 0 at the toe, 1 at the heel
    half = 0.5 * foot_width * np.where(u < 0.75, 1.0 - 0.5 * (u - 0.35) ** 2, 0.85 - 1.8 * (u - 0.75) ** 2)
    half = np.where(u < 0.1, half * np.sqrt(np.clip(u / 0.1, 0, 1)), half)
    insole = (u >= 0) & (u <= 1) & (np.abs(y) <= half)
    footprint = insole & (np.abs(y) <= half - 0.5 * spacing)
    if arch_gap:
        arch = (u > 0.4) & (u < 0.7) & (y < 0.0)
        toes = (u < 0.1) & (np.abs(np.sin(np.pi * (c - 1) / 4.0)) < 0.3)
        footprint &= ~arch & ~toes
    return insole, footprint


def synthetic_insole_recording(
    normal_force: np.ndarray,
    centre_of_force: np.ndarray,
    footprint: np.ndarray,
    ankle: AnkleLocation,
    *,
    insole: np.ndarray | None = None,
    spacing: float = F_SCAN_SPACING,
    seconds_per_frame: float = 0.01,
    scale: float = 1.0,
    offset: float = 0.0,
    raw: bool = False,
    noise: float = 0.0,
    rng: np.random.Generator | None = None,
    start_frame: int = 1,
) -> InsoleRecording:
    """Frames whose sum is ``scale * normal_force + offset`` and whose centre of force is ``centre_of_force``.

    The pressure over ``footprint`` is a smooth base pattern (heel and
    forefoot pads) times an exponential tilt ``exp(a . p)`` whose ``a`` is
    solved (Newton) so that the value-weighted centre is the requested one,
    to about 1e-6 m for centres inside the footprint (before ``offset``
    and ``noise``, which move it). ``offset``
    is spread evenly over the footprint; ``noise`` (reading units) is
    Gaussian per sensel and clipped at zero.

    Args:
        normal_force: (frames,) N, the foot's normal force (>= 0).
        centre_of_force: (frames, 2) m, in the foot frame F.
        footprint: (rows, cols) bool, loaded sensels.
        ankle: Ankle grid location (defines the foot frame).
        insole: (rows, cols) bool, the trimmed insole (others blank); default all valid.
        spacing: m, sensel pitch.
        seconds_per_frame: s.
        scale, offset: The insole's miscalibration: reading = scale * force + offset.
        raw: Store as raw counts (``unit="raw"``) rather than N.
        noise: Per-sensel noise standard deviation, reading units.
        rng: Random generator for the noise.
        start_frame: First Tekscan frame number.
    """
    force = np.asarray(normal_force, dtype=float)
    target = np.asarray(centre_of_force, dtype=float)
    footprint = np.asarray(footprint, dtype=bool)
    if target.shape != force.shape + (2,):
        raise ParameterError(f"centre_of_force {target.shape} does not match normal_force {force.shape}",
                             name="centre_of_force", expected=f"shape {force.shape + (2,)}: (x, y) per sample")
    centres = sensel_centres(footprint.shape, ankle, spacing, spacing)
    x = centres[..., 0]
    span = x[footprint].max() - x[footprint].min()
    heel_x, fore_x = x[footprint].min() + 0.12 * span, x[footprint].min() + 0.72 * span
    base = (np.exp(-0.5 * ((x - heel_x) / (0.12 * span)) ** 2)
            + 0.8 * np.exp(-0.5 * ((x - fore_x) / (0.15 * span)) ** 2) + 0.15) * footprint
    p = centres[footprint]  # (S, 2)
    w0 = base[footprint] / base[footprint].sum()
    p0 = p - w0 @ p
    # exponential tilt w ~ w0 exp(a . p): positive, and its mean moves monotonically with a;
    # Newton on a (the Jacobian of the mean is the tilted covariance)
    tilt = np.zeros(target.shape)
    goal = target - w0 @ p
    products = np.column_stack([p0[:, 0] ** 2, p0[:, 0] * p0[:, 1], p0[:, 1] ** 2])  # (S, 3)
    for _ in range(_TILT_ITERATIONS):
        exponent = tilt @ p0.T
        weights = w0 * np.exp(exponent - exponent.max(axis=1, keepdims=True))
        weights /= weights.sum(axis=1, keepdims=True)
        mean = weights @ p0
        second = weights @ products
        covariance = np.empty(target.shape + (2,))
        covariance[:, 0, 0] = second[:, 0] - mean[:, 0] ** 2
        covariance[:, 0, 1] = covariance[:, 1, 0] = second[:, 1] - mean[:, 0] * mean[:, 1]
        covariance[:, 1, 1] = second[:, 2] - mean[:, 1] ** 2
        tilt = tilt + np.linalg.solve(covariance, (goal - mean)[..., None])[..., 0]
    exponent = tilt @ p0.T
    weights = w0 * np.exp(exponent - exponent.max(axis=1, keepdims=True))
    weights /= weights.sum(axis=1, keepdims=True)
    values = np.zeros(force.shape + footprint.shape)
    reading = scale * force[:, None] * weights + offset / footprint.sum()
    values[:, footprint] = reading
    if noise > 0:
        rng = np.random.default_rng() if rng is None else rng
        values[:, footprint] += noise * rng.standard_normal((force.size, int(footprint.sum())))
    values = np.clip(values, 0.0, None)
    valid = np.ones(footprint.shape, dtype=bool) if insole is None else np.asarray(insole, dtype=bool)
    return InsoleRecording(values=values, valid=valid,
                           frame_numbers=start_frame + np.arange(force.size),
                           seconds_per_frame=seconds_per_frame, row_spacing=spacing,
                           col_spacing=spacing, sensel_area=spacing * spacing,
                           unit="raw" if raw else "N")
