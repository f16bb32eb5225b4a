"""Tests of data_io.filtering: the thesis' filter, derivative and cutoff choice (section 3.2.1)."""

from dataclasses import FrozenInstanceError, replace

import numpy as np
import pytest
from scipy import signal

from data_io.errors import DataFormatError
from data_io.filtering import (
    COM_CUTOFFS,
    LOAD_CELL_CUTOFFS,
    PENDULUM_LINK_CUTOFFS,
    SHIP_IMU_CUTOFFS,
    central_difference,
    lowpass,
    minimum_lowpass_length,
    residual_analysis,
    sample_interval,
)

SAMPLE_RATE = 100.0  # Hz, the AHRS rate


def _amplitude(t, y, frequency):
    """Least-squares amplitude of the `frequency` component of y(t)."""
    basis = np.column_stack([np.sin(2 * np.pi * frequency * t), np.cos(2 * np.pi * frequency * t)])
    coefficients, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return float(np.hypot(*coefficients))


# --- lowpass ---------------------------------------------------------------


def test_transfer_function_form_of_the_thesis_filter_is_unstable():
    # 9th order, 0.4 Hz at 100 Hz: the (b, a) polynomial has a root outside the unit circle.
    _, a = signal.butter(9, 0.4, fs=SAMPLE_RATE)
    largest_pole = np.abs(np.roots(a)).max()
    assert largest_pole > 1.0
    assert largest_pole == pytest.approx(1.0145, abs=2e-3)


def test_transfer_function_form_diverges_at_0_4_hz_and_is_inaccurate_at_0_7_hz():
    t = np.arange(0.0, 100.0, 1.0 / SAMPLE_RATE)
    b, a = signal.butter(9, 0.4, fs=SAMPLE_RATE)
    with np.errstate(all="ignore"):
        diverged = signal.filtfilt(b, a, np.sin(2 * np.pi * 0.1 * t))  # a unit pass-band sine
    assert not np.max(np.abs(diverged)) < 1e10  # grows as 1.0145^n (or overflows to inf/nan)
    assert np.max(np.abs(lowpass(np.sin(2 * np.pi * 0.1 * t), SAMPLE_RATE, 0.4))) < 1.01
    # at 0.7 Hz the poles are just inside (|z| = 0.9937), but the rounded polynomial's
    # response is off by 0.3 % in the pass band, where the sos form is exact to 1e-5
    b, a = signal.butter(9, 0.7, fs=SAMPLE_RATE)
    assert np.abs(np.roots(a)).max() == pytest.approx(0.9937, abs=1e-3)
    sos = signal.butter(9, 0.7, fs=SAMPLE_RATE, output="sos")
    _, h_ba = signal.freqz(b, a, worN=[0.35], fs=SAMPLE_RATE)
    _, h_sos = signal.sosfreqz(sos, worN=[0.35], fs=SAMPLE_RATE)
    assert abs(abs(h_ba[0]) - 1.0) > 2e-3
    assert abs(abs(h_sos[0]) - 1.0) < 1e-5


@pytest.mark.parametrize("cutoff", [0.4, 0.7])
def test_sos_form_is_stable(cutoff):
    sos = signal.butter(9, cutoff, fs=SAMPLE_RATE, output="sos")
    poles = np.concatenate([np.roots(section[3:]) for section in sos])
    assert np.abs(poles).max() < 1.0


@pytest.mark.parametrize("cutoff", [0.4, 0.7])
def test_forward_backward_gain_is_squared_butterworth_magnitude(cutoff):
    # |H|^2 = 1 / (1 + (f/fc)^18) for the design order 9, run forwards and backwards.
    t = np.arange(0.0, 400.0, 1.0 / SAMPLE_RATE)
    middle = (t > 100.0) & (t < 300.0)  # away from the end transients
    for ratio, rel in [(1.0, 1e-3), (1.25, 1e-2), (2.0, 2e-2)]:
        frequency = ratio * cutoff
        # bilinear design: the analogue prototype sees pre-warped frequencies
        warped = np.tan(np.pi * frequency / SAMPLE_RATE) / np.tan(np.pi * cutoff / SAMPLE_RATE)
        expected_gain = 1.0 / (1.0 + warped**18)
        y = lowpass(np.sin(2 * np.pi * frequency * t), SAMPLE_RATE, cutoff)
        gain = _amplitude(t[middle], y[middle], frequency)
        assert gain == pytest.approx(expected_gain, rel=rel), ratio
    # at the design cutoff, the zero-phase filter passes half the amplitude (-6 dB)
    y = lowpass(np.sin(2 * np.pi * cutoff * t), SAMPLE_RATE, cutoff)
    assert _amplitude(t[middle], y[middle], cutoff) == pytest.approx(0.5, abs=1e-3)


def test_lowpass_has_zero_phase_and_unit_dc_gain():
    t = np.arange(0.0, 200.0, 1.0 / SAMPLE_RATE)
    x = 3.0 + np.sin(2 * np.pi * 0.1 * t)  # well inside the pass band of 0.5 Hz
    y = lowpass(x, SAMPLE_RATE, 0.5)
    middle = (t > 50) & (t < 150)
    assert np.max(np.abs(y[middle] - x[middle])) < 1e-6


def test_lowpass_per_column_cutoffs_and_does_not_modify_input():
    rng = np.random.default_rng(1)
    x = rng.standard_normal((3000, 3))
    copy = x.copy()
    y = lowpass(x, SAMPLE_RATE, SHIP_IMU_CUTOFFS.angles)
    assert np.array_equal(x, copy)
    for column, cutoff in enumerate(SHIP_IMU_CUTOFFS.angles):
        assert np.allclose(y[:, column], lowpass(x[:, column], SAMPLE_RATE, cutoff), atol=1e-14)
    # the same along axis 1
    assert np.allclose(lowpass(x.T, SAMPLE_RATE, SHIP_IMU_CUTOFFS.angles, axis=1), y.T, atol=1e-14)


def test_lowpass_rejects_cutoff_at_or_above_nyquist():
    x = np.zeros(500)
    with pytest.raises(ValueError, match="Nyquist"):
        lowpass(x, SAMPLE_RATE, 50.0)
    with pytest.raises(ValueError, match="positive"):
        lowpass(x, SAMPLE_RATE, 0.0)


def test_lowpass_rejects_nan_naming_the_frame():
    x = np.zeros(500)
    x[123] = np.nan
    with pytest.raises(DataFormatError, match="frame 123"):
        lowpass(x, SAMPLE_RATE, 0.5)


def test_lowpass_rejects_too_short_signal():
    n = minimum_lowpass_length()
    lowpass(np.ones(n), SAMPLE_RATE, 0.5)  # the shortest accepted length works
    with pytest.raises(DataFormatError, match="too short"):
        lowpass(np.ones(n - 1), SAMPLE_RATE, 0.5)


# --- central_difference ---------------------------------------------------


def _max_derivative_error(step, formula):
    t = np.arange(0.0, 2.0 + step / 2, step)
    return np.max(np.abs(formula(np.sin(3.0 * t), step) - 3.0 * np.cos(3.0 * t)))


def _printed_eq_3_2(f, h):
    """Eq. 3.2 exactly as printed in the thesis, interior points."""
    d = np.full_like(f, np.nan)
    d[2:-2] = (-f[4:] + 8 * f[3:-1] - f[1:-3] + f[:-4]) / (12 * h)
    return d


def test_central_difference_is_fourth_order_everywhere():
    coarse = _max_derivative_error(0.02, central_difference)
    fine = _max_derivative_error(0.01, central_difference)
    assert coarse / fine == pytest.approx(16.0, rel=0.1)
    assert fine < 1e-6


def test_central_difference_interior_error_matches_h4_over_30():
    # truncation error of the 5-point central formula: h^4 f^(5) / 30
    h = 0.01
    t = np.arange(0.0, 2.0, h)
    d = central_difference(np.sin(3.0 * t), h)
    expected_error = h**4 * 3.0**5 * np.cos(3.0 * t) / 30.0  # f' - D = h^4 f^(5)/30, f^(5)=3^5 cos
    assert np.allclose(3.0 * np.cos(3.0 * t[2:-2]) - d[2:-2], expected_error[2:-2], atol=1e-11)


def test_printed_eq_3_2_is_not_a_derivative():
    # The slip: the printed formula's error grows as h shrinks (no order of accuracy at all).
    def printed(f, h):
        return _printed_eq_3_2(f, h)[2:-2]

    t_coarse = np.arange(0.0, 2.0, 0.02)
    t_fine = np.arange(0.0, 2.0, 0.01)
    error_coarse = np.max(np.abs(printed(np.sin(3 * t_coarse), 0.02) - 3 * np.cos(3 * t_coarse[2:-2])))
    error_fine = np.max(np.abs(printed(np.sin(3 * t_fine), 0.01) - 3 * np.cos(3 * t_fine[2:-2])))
    assert error_fine > error_coarse > 1.0  # worse with a finer step, and O(1) wrong
    # even a constant signal gets a non-zero "derivative": 7 c / (12 h)
    assert _printed_eq_3_2(np.ones(10), 0.1)[5] == pytest.approx(7 / 1.2)
    assert np.allclose(central_difference(np.ones(10), 0.1), 0.0, atol=1e-12)


def test_central_difference_exact_for_quartic_and_accepts_time_array():
    t = np.linspace(-1.0, 1.0, 41)
    x = 2 - t + 3 * t**2 - 0.5 * t**3 + 0.25 * t**4
    exact = -1 + 6 * t - 1.5 * t**2 + t**3
    assert np.allclose(central_difference(x, t), exact, atol=1e-11)
    two_columns = central_difference(np.column_stack([x, 2 * x]), t)
    assert np.allclose(two_columns[:, 1], 2 * exact, atol=1e-11)
    assert np.allclose(central_difference(np.vstack([x, x]), t[1] - t[0], axis=1)[0], exact, atol=1e-11)


def test_central_difference_rejects_irregular_time_naming_the_frame():
    t = np.arange(20) * 0.01
    t[7] += 0.002  # 20 % of a step
    with pytest.raises(DataFormatError, match="frame 7.*not uniform"):
        central_difference(np.zeros(20), t)
    # jitter within the stated tolerance (1e-3 of a step) is accepted
    t = np.arange(20) * 0.01
    t[7] += 0.5e-3 * 0.01
    assert sample_interval(t) == pytest.approx(0.01, rel=1e-9)


def test_time_errors_print_plain_numbers():
    """numpy 2 scalars printed with !r read "np.float64(0.012...)"; the message gives 0.012."""
    t = np.arange(20) * 0.01
    t[7] += 0.002
    with pytest.raises(DataFormatError) as error:
        sample_interval(t)
    assert "step 0.012 s before this sample, mean step 0.01 s" in str(error.value)
    t[7] = t[6]
    with pytest.raises(DataFormatError) as error:
        sample_interval(t)
    assert "t[7] = 0.06 after t[6] = 0.06" in str(error.value)
    assert "np." not in str(error.value)


def test_central_difference_rejects_non_increasing_time():
    t = np.arange(20) * 0.01
    t[9] = t[8]
    with pytest.raises(DataFormatError, match="frame 9.*does not increase"):
        central_difference(np.zeros(20), t)


def test_central_difference_rejects_too_few_samples_and_nan():
    with pytest.raises(DataFormatError, match="at least 5"):
        central_difference(np.zeros(4), 0.1)
    x = np.zeros(10)
    x[3] = np.nan
    with pytest.raises(DataFormatError, match="frame 3"):
        central_difference(x, 0.1)


# --- residual analysis -----------------------------------------------------


def test_residual_analysis_finds_the_signal_bandwidth():
    # Three tones up to 2 Hz plus white noise: the cutoff lands just above the top tone,
    # and the intercept estimates the noise RMS.
    rng = np.random.default_rng(0)
    t = np.arange(0.0, 120.0, 1.0 / SAMPLE_RATE)
    noise_rms = 0.05
    clean = (
        np.sin(2 * np.pi * 0.3 * t)
        + 0.5 * np.sin(2 * np.pi * 1.0 * t + 1.0)
        + 0.3 * np.sin(2 * np.pi * 2.0 * t)
    )
    x = clean + noise_rms * rng.standard_normal(t.size)
    result = residual_analysis(x, SAMPLE_RATE, np.linspace(0.05, 10.0, 200))
    assert 2.0 < result.cutoff < 3.0
    assert result.intercept == pytest.approx(noise_rms, rel=0.05)
    assert result.slope < 0
    # point B lies on the residual curve at the intercept's height
    assert np.interp(result.cutoff, result.cutoffs, result.residual_rms) == pytest.approx(
        result.intercept, rel=1e-2
    )
    # the default grid (up to 0.8 Nyquist): intercept above the noise RMS, cutoff leans low
    default = residual_analysis(x, SAMPLE_RATE)
    assert noise_rms < default.intercept < 1.2 * noise_rms
    assert 1.8 < default.cutoff < result.cutoff


def test_residual_analysis_fit_range_is_honoured():
    rng = np.random.default_rng(2)
    t = np.arange(0.0, 60.0, 1.0 / SAMPLE_RATE)
    x = np.sin(2 * np.pi * 0.5 * t) + 0.1 * rng.standard_normal(t.size)
    result = residual_analysis(x, SAMPLE_RATE, np.linspace(0.1, 8.0, 80), fit_range=(4.0, 8.0))
    assert result.fit_range == (4.0, 8.0)
    in_range = (result.cutoffs >= 4.0) & (result.cutoffs <= 8.0)
    slope, intercept = np.polyfit(result.cutoffs[in_range], result.residual_rms[in_range], 1)
    assert (result.slope, result.intercept) == pytest.approx((slope, intercept), rel=1e-12)
    assert result.intercept == pytest.approx(0.1, rel=0.05)  # the noise RMS
    # the chosen cutoff keeps the 0.5 Hz tone (|H|^2 > 0.99) without reaching far into the noise
    keeps_tone = 0.5 / (0.01 / 0.99) ** (1 / 18)  # |H(0.5 Hz)|^2 = 0.99 for the 9th-order double pass
    assert keeps_tone < result.cutoff < 2.5
    with pytest.raises(ValueError, match="fewer than 2"):
        residual_analysis(x, SAMPLE_RATE, np.linspace(0.1, 8.0, 80), fit_range=(9.0, 10.0))


# --- cutoff tables -----------------------------------------------------------


def test_cutoff_tables_hold_the_thesis_values_and_are_overridable():
    assert SHIP_IMU_CUTOFFS.angles == (0.5, 0.7, 0.6)  # Table 3.1
    assert SHIP_IMU_CUTOFFS.angular_velocity == (0.5, 0.4, 0.4)
    assert SHIP_IMU_CUTOFFS.acceleration == (0.7, 0.7, 0.7)
    assert COM_CUTOFFS.velocity == (0.5, 0.9, 0.5)  # Table 3.3
    assert COM_CUTOFFS.acceleration == (0.6, 2.0, 0.5)
    assert LOAD_CELL_CUTOFFS.moment == (2.6, 2.7, 3.0)  # Table 3.4
    assert PENDULUM_LINK_CUTOFFS[4].angular_acceleration == (1.7, 2.3)  # Table 5.2
    assert PENDULUM_LINK_CUTOFFS.sample_rate == 30.0
    with pytest.raises(FrozenInstanceError):
        SHIP_IMU_CUTOFFS.roll = 1.0
    custom = replace(SHIP_IMU_CUTOFFS, roll=0.3)
    assert custom.angles == (0.3, 0.7, 0.6) and SHIP_IMU_CUTOFFS.roll == 0.5


def test_lowpass_ends_carry_no_transient():
    """A slow sine well inside the pass band comes out unchanged up to the last sample."""
    from data_io.filtering import lowpass
    fs = 100.0
    t = np.arange(0, 60, 1 / fs)
    x = np.sin(2 * np.pi * 0.1 * t + 0.7)
    y = lowpass(x, fs, 0.5)
    assert abs(y[-1] - x[-1]) < 1e-3 and abs(y[0] - x[0]) < 1e-2  # scipy's default pad: 0.91 at the end
