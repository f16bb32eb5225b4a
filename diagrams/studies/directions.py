"""Section 5.8's statistics over a study's trials: the angles between directions, outliers removed.

Each trial's summary (``trials/<key>.json``, written by the study pipeline's comparison) holds
``direction_ship_vs_correlation_deg`` (the angle between the ship's motion direction and the model's
CoM-angle correlation direction) and ``direction_ship_vs_sway_deg`` (between the ship's and the recorded
sway's directions), each direction the angle ``atan2(pitch, roll)`` of a (roll, pitch) pair of
non-negative magnitudes in person axes. :func:`direction_statistics` gives their mean and SD over the
study, the thesis' 8.85 +/- 6.03 deg and 10.65 +/- 7.69 deg. Outliers (section 5.8 removed two "an order
of magnitude greater" than the rest) are here the angle differences further than :data:`OUTLIER_MADS`
scaled median absolute deviations (floor :data:`OUTLIER_FLOOR_DEG`) from the median of all trials.

Used by the pipeline's report and by Figure 5.19 (:mod:`diagrams.studies.summary_figures`); it reads
nothing but the rows it is given.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

__all__ = ["OUTLIER_FLOOR_DEG", "OUTLIER_MADS", "direction_statistics"]

#: an angle difference further than this many scaled MADs from the median is an outlier (section 5.8)
OUTLIER_MADS = 3.0
#: deg, the least MAD used by the outlier rule (a handful of nearly equal trials would otherwise flag all)
OUTLIER_FLOOR_DEG = 1.0
#: the consistency constant of the MAD for normal data
_MAD_SCALE = 1.4826


def _outliers(values: np.ndarray) -> np.ndarray:
    """bool: further than OUTLIER_MADS scaled MADs (at least OUTLIER_FLOOR_DEG) from the median."""
    finite = np.isfinite(values)
    if not finite.any():
        return ~finite
    median = np.median(values[finite])
    mad = max(_MAD_SCALE * np.median(np.abs(values[finite] - median)), OUTLIER_FLOOR_DEG)
    return ~finite | (np.abs(values - median) > OUTLIER_MADS * mad)


def direction_statistics(rows: Sequence[Mapping]) -> list[dict]:
    """Section 5.8: mean and SD (deg) over trials of the angle between ship-motion and simulation-correlation
    directions, and between ship-motion and subject-sway directions, outliers removed (module docstring).

    rows: the trials' summaries, each with the two ``direction_*_deg`` fields and ``trial``."""
    out = []
    for quantity in ("ship_vs_correlation", "ship_vs_sway"):
        values = np.array([float(r[f"direction_{quantity}_deg"]) for r in rows], float)
        drop = _outliers(values)
        kept = values[~drop]
        out.append({"quantity": quantity, "trials": len(values), "outliers": int(drop.sum()),
                    "mean_deg": float(kept.mean()) if kept.size else np.nan,
                    "sd_deg": float(kept.std(ddof=1)) if kept.size > 1 else np.nan,
                    "median_deg": float(np.median(kept)) if kept.size else np.nan,
                    "rule": f"|x - median| > {OUTLIER_MADS:g} x max({_MAD_SCALE} MAD, {OUTLIER_FLOOR_DEG:g} deg)",
                    "outlier_trials": " ".join(str(r["trial"]) for r, d in zip(rows, drop) if d)})
    return out
