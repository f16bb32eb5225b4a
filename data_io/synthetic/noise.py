"""Band-limited noise for the synthetic recordings and the off-model persons' motor noise.

White Gaussian noise low-passed by the package's zero-phase filter
(:func:`data_io.filtering.lowpass`), generated over five periods of the
bandwidth more at each end than it is kept, so that what is kept has no end
transients, then scaled to the wanted RMS per column.
"""

from __future__ import annotations

import numpy as np

from data_io.filtering import lowpass

__all__ = ["band_limited_noise"]


def band_limited_noise(rng: np.random.Generator, shape: tuple[int, ...], rate: float, bandwidth: float,
                       rms: float) -> np.ndarray:
    """(samples, ...) noise at ``rate`` Hz, low-passed at ``bandwidth`` Hz, ``rms`` per column (0: zeros)."""
    if rms <= 0 or shape[0] == 0:
        return np.zeros(shape)
    pad = int(np.ceil(5.0 * rate / bandwidth))
    band = lowpass(rng.standard_normal((shape[0] + 2 * pad,) + tuple(shape[1:])), rate, min(bandwidth, 0.45 * rate))
    band = band[pad:pad + shape[0]]
    return rms * band / np.sqrt(np.mean(band**2, axis=0))
