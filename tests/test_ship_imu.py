"""Tests of data_io.instruments.ship_imu: AHRS processing (thesis section 3.2.1) and NAV substitution (3.2.2)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from data_io.errors import DataFormatError, ParameterError
from data_io.filtering import UNIFORM_TIME_RTOL, sample_interval
from data_io.frames import GRAVITY
from data_io.instruments.ship_imu import (
    ALIGNMENT_CHANNELS,
    G_TO_METRES_PER_SECOND_SQUARED,
    JOIN_YAW_STEP_TOLERANCE,
    STANDARD_GRAVITY,
    T_AHRS,
    AhrsRecording,
    ahrs_rotation_matrix,
    align_recordings,
    align_to_reference,
    concatenate_motions,
    nav_substitute,
    process_ahrs,
    slice_motion,
    subtract_gravity,
    zyx_euler_to_bryant,
)
from data_io.ship_motion import (
    ShipMotion,
    bryant_rate_matrix,
    bryant_rate_matrix_derivative,
    fill_derivatives,
    rotation_ship_to_inertial,
)

RNG = np.random.default_rng(7)
HEADING = np.radians(218.0)  # NBP1406's heading, README


def _random_euler(n):
    """Random ZYX Euler angles (phi, theta, psi), |theta| < 80 deg."""
    return np.column_stack(
        [RNG.uniform(-np.pi, np.pi, n), RNG.uniform(-1.4, 1.4, n), RNG.uniform(-np.pi, np.pi, n)]
    )


def _known_motion(time, heading):
    """A ship motion known in closed form and what the AHRS would record of it.

    Model side: Bryant angles (5, 2, 1 deg sinusoids about ``heading``), their
    exact rates through E(theta), deck acceleration given in the inertial frame.
    Sensor side: built with scipy's rotations (an independent path): R_NA =
    Rz(heading) T R_0S T, ZYX Euler angles from it, w_A = T w_S, f_A = T f_S.
    """
    omega = 2 * np.pi * np.array([0.10, 0.15, 0.05])
    amplitude = np.radians([5.0, 2.0, 1.0])
    phase = np.array([0.0, 1.0, 2.0])
    arg = omega * time[:, None] + phase
    angles = amplitude * np.sin(arg)
    rates = amplitude * omega * np.cos(arg)
    second = -amplitude * omega**2 * np.sin(arg)
    E = bryant_rate_matrix(angles)
    angular_velocity = np.einsum("nij,nj->ni", E, rates)
    angular_acceleration = np.einsum("nij,nj->ni", E, second) + np.einsum(
        "nij,nj->ni", bryant_rate_matrix_derivative(angles, rates), rates
    )
    a_0 = np.column_stack(
        [
            0.3 * np.sin(2 * np.pi * 0.12 * time),
            0.2 * np.cos(2 * np.pi * 0.08 * time),
            1.0 * np.sin(2 * np.pi * 0.10 * time),
        ]
    )
    R = rotation_ship_to_inertial(angles)
    a_S = np.einsum("nji,nj->ni", R, a_0)
    f_S = a_S + GRAVITY * R[:, 2, :]
    R_NA = Rotation.from_euler("z", heading).as_matrix() @ (T_AHRS @ R @ T_AHRS)
    psi_theta_phi = Rotation.from_matrix(R_NA).as_euler("ZYX")
    sensor = AhrsRecording.from_sensor_units(
        time,
        np.degrees(psi_theta_phi[:, ::-1]),
        np.degrees(angular_velocity @ T_AHRS),
        (f_S @ T_AHRS) / STANDARD_GRAVITY,
        source="synthetic.ahrs",
    )
    model = ShipMotion(time, angles, angular_velocity, angular_acceleration, a_S)
    return model, sensor


# --- eq. 3.1 and gravity ------------------------------------------------------


def test_eq_3_1_is_the_transpose_of_the_zyx_rotation():
    euler = _random_euler(50)
    R_NA = Rotation.from_euler("ZYX", euler[:, ::-1]).as_matrix()  # Rz Ry Rx
    assert np.allclose(ahrs_rotation_matrix(euler), np.swapaxes(R_NA, 1, 2), atol=1e-14)


@pytest.mark.parametrize("heading_degrees", [0.0, 90.0, 218.0, 359.0])
def test_level_still_record_has_no_acceleration_after_gravity_subtraction(heading_degrees):
    n = 20
    euler = np.column_stack([np.zeros(n), np.zeros(n), np.full(n, np.radians(heading_degrees))])
    reading_g = np.tile([0.0, 0.0, -1.0], (n, 1))  # Z-down sensor at rest reads -1 G
    assert np.abs(subtract_gravity(reading_g, euler)).max() < 1e-15  # in G
    # in m/s^2 with the thesis' g: only the difference 9.807 - 9.80665 is left, on Z
    reading = reading_g * G_TO_METRES_PER_SECOND_SQUARED
    left = subtract_gravity(reading, euler, gravity=GRAVITY)
    assert np.allclose(left, [0.0, 0.0, GRAVITY - STANDARD_GRAVITY], atol=1e-12)
    assert abs(left[0, 2]) == pytest.approx(3.5e-4, rel=1e-6)


def test_tilted_still_record_has_no_acceleration_after_gravity_subtraction():
    euler = _random_euler(30)
    R_NA = Rotation.from_euler("ZYX", euler[:, ::-1]).as_matrix()
    # specific force of a sensor at rest: -g expressed in A = R_NA^T (0, 0, -1) G
    reading = np.einsum("nji,j->ni", R_NA, [0.0, 0.0, -1.0])
    assert np.abs(subtract_gravity(reading, euler)).max() < 1e-14


def test_conversion_constants():
    assert G_TO_METRES_PER_SECOND_SQUARED == 9.80665  # standard gravity, the unit G
    assert GRAVITY == 9.807  # thesis list of symbols
    record = AhrsRecording.from_sensor_units(
        np.arange(5) * 0.01, np.zeros((5, 3)), np.full((5, 3), 180.0), np.ones((5, 3))
    )
    assert record.specific_force[0, 0] == pytest.approx(9.80665, rel=1e-15)
    assert record.angular_velocity[0, 0] == pytest.approx(np.pi, rel=1e-15)


# --- eqs. 3.3-3.5 --------------------------------------------------------------


def test_bryant_angles_describe_the_same_attitude_as_the_zyx_angles():
    euler = _random_euler(200)
    angles = zyx_euler_to_bryant(euler, unwrap=False)
    R_NA = Rotation.from_euler("ZYX", euler[:, ::-1]).as_matrix()
    # a vector fixed in the ship, in model axes: (T v_A), mapped to (north, west, up)
    assert np.allclose(rotation_ship_to_inertial(angles), T_AHRS @ R_NA @ T_AHRS, atol=1e-12)
    expected = Rotation.from_matrix(T_AHRS @ R_NA @ T_AHRS).as_euler("XYZ")  # intrinsic Rx Ry Rz
    assert np.allclose(angles, expected, atol=1e-10)


def test_heading_218_degrees_keeps_its_quadrant_unlike_printed_eq_3_5():
    euler = np.radians([[1.0, 2.0, 218.0]])
    angles = zyx_euler_to_bryant(euler, heading_reference=0.0)
    # yaw is anticlockwise: -218 deg = 142 deg
    assert np.degrees(angles[0, 2]) == pytest.approx(142.0, abs=0.1)
    R = rotation_ship_to_inertial(angles)[0]
    assert np.allclose(R, T_AHRS @ ahrs_rotation_matrix(euler)[0].T @ T_AHRS, atol=1e-14)
    # eq. (3.5) as printed: theta_z = asin(-a12 / cos(theta_y)) folds 142 deg to 38 deg
    printed_yaw = np.degrees(np.arcsin(-R[0, 1] / np.cos(np.arcsin(R[0, 2]))))
    assert printed_yaw == pytest.approx(38.0, abs=0.1)


def test_small_angles_map_to_roll_minus_pitch_minus_relative_heading():
    # to first order; the second-order terms (products of two angles) are ~0.035 deg here
    euler = np.radians([[1.0, -2.0, 219.0]])
    angles = np.degrees(zyx_euler_to_bryant(euler, heading_reference=HEADING)[0])
    assert angles == pytest.approx([1.0, 2.0, -1.0], abs=0.05)


def test_yaw_is_unwrapped_through_north():
    heading = np.radians(np.linspace(350.0, 370.0, 21)) % (2 * np.pi)
    euler = np.column_stack([np.zeros(21), np.zeros(21), heading])
    yaw = zyx_euler_to_bryant(euler, heading_reference=0.0)[:, 2]
    assert np.allclose(np.diff(yaw), -np.radians(1.0), atol=1e-12)


# --- the processing chain -------------------------------------------------------


@pytest.mark.parametrize("gravity_mode", ["subtract", "keep"])
def test_process_ahrs_recovers_a_known_motion(gravity_mode):
    time = np.arange(0.0, 120.0, 0.01)
    model, sensor = _known_motion(time, HEADING)
    motion = process_ahrs(sensor, gravity_mode=gravity_mode, heading_reference=HEADING)
    interior = slice(2000, -2000)  # 20 s from the ends (filter end effects)
    assert np.abs(motion.angles[interior] - model.angles[interior]).max() < 1e-5  # rad
    assert np.abs(motion.angular_velocity[interior] - model.angular_velocity[interior]).max() < 1e-5
    assert (
        np.abs(motion.angular_acceleration[interior] - model.angular_acceleration[interior]).max()
        < 1e-4
    )  # rad/s^2
    assert np.abs(motion.acceleration[interior] - model.acceleration[interior]).max() < 1e-5  # m/s^2
    assert np.allclose(motion.specific_force[interior], model.specific_force[interior], atol=1e-5)


def test_process_ahrs_filters_noise_and_leaves_input_unchanged():
    time = np.arange(0.0, 120.0, 0.01)
    model, sensor = _known_motion(time, HEADING)
    noisy = AhrsRecording(
        sensor.time,
        sensor.euler_zyx + np.radians(0.2) * RNG.standard_normal(sensor.euler_zyx.shape),
        sensor.angular_velocity + 0.01 * RNG.standard_normal((time.size, 3)),
        sensor.specific_force + 0.2 * RNG.standard_normal((time.size, 3)),
    )
    copy = noisy.specific_force.copy()
    motion = process_ahrs(noisy, heading_reference="mean")
    assert np.array_equal(noisy.specific_force, copy)
    interior = slice(1000, -1000)
    raw_error = np.std(noisy.specific_force @ T_AHRS.T - model.specific_force)
    error = np.std(motion.acceleration[interior] - model.acceleration[interior])
    # 0.7 Hz of the 50 Hz noise band is left: RMS falls by about sqrt(0.7 / 50) = 0.12
    assert error < 0.2 * raw_error
    # the mean heading is the inertial X axis: yaw averages to about zero
    assert abs(np.mean(motion.angles[:, 2])) < np.radians(0.1)


def test_process_ahrs_and_fill_derivatives_filter_the_angular_acceleration_alike():
    """One rule: the O(h^4) derivative of the angular velocity, low-passed with its cutoffs."""
    time = np.arange(0.0, 120.0, 0.01)
    _, sensor = _known_motion(time, HEADING)
    noisy = AhrsRecording(sensor.time, sensor.euler_zyx,
                          sensor.angular_velocity + 0.01 * RNG.standard_normal((time.size, 3)),
                          sensor.specific_force)  # fmt: skip
    motion = process_ahrs(noisy, heading_reference=HEADING)
    filled = fill_derivatives(motion.time, motion.angles, motion.acceleration,
                              angular_velocity=motion.angular_velocity,
                              angle_cutoffs=None)  # fmt: skip
    np.testing.assert_allclose(filled.angular_acceleration, motion.angular_acceleration,
                               rtol=0, atol=1e-12)  # fmt: skip


def test_ahrs_recording_rejects_bad_input_naming_source_frame_and_field():
    time = np.arange(10) * 0.01
    good = np.zeros((10, 3))
    bad = good.copy()
    bad[4, 1] = np.nan
    with pytest.raises(DataFormatError, match=r"run7\.ahrs, frame 4, field 'angular_velocity'"):
        AhrsRecording(time, good, bad, good, source="run7.ahrs")
    back = time.copy()
    back[6] = back[5]
    with pytest.raises(DataFormatError, match=r"frame 6, field 'time'.*increas"):
        AhrsRecording(back, good, good, good, source="run7.ahrs")
    irregular = time.copy()
    irregular[3] += 0.004
    with pytest.raises(DataFormatError, match=r"frame 3, field 'time'.*uniform"):
        AhrsRecording(irregular, good, good, good, source="run7.ahrs")
    with pytest.raises(DataFormatError, match=r"field 'euler_zyx'.*not numeric"):
        AhrsRecording(time, [["a", "b", "c"]] * 10, good, good, source="run7.ahrs")
    with pytest.raises(DataFormatError, match=r"field 'specific_force'.*9 samples"):
        AhrsRecording(time, good, good, good[:9], source="run7.ahrs")


def test_process_ahrs_errors_name_the_recording_source():
    """A ShipMotion check failing inside process_ahrs names the recording's file."""
    time = np.arange(0.0, 60.0, 0.01)
    _, sensor = _known_motion(time, HEADING)
    flipped = AhrsRecording(sensor.time, sensor.euler_zyx, -sensor.angular_velocity,
                            sensor.specific_force, source="run7.ahrs")  # fmt: skip
    with pytest.raises(DataFormatError, match=r"^run7\.ahrs, frame \d+, field 'angular_velocity'"
                       ) as error:  # fmt: skip
        process_ahrs(flipped, heading_reference=HEADING)
    assert error.value.file == "run7.ahrs"


# --- NAV substitution ----------------------------------------------------------


def _broadband_motion(time, seed):
    """A ShipMotion with irregular (band-limited random) angles, NAV-like."""
    rng = np.random.default_rng(seed)
    frequencies = rng.uniform(0.04, 0.3, (3, 15))
    phases = rng.uniform(0, 2 * np.pi, (3, 15))
    amplitude = np.radians([[3.0], [1.5], [0.5]]) / np.sqrt(15)
    angles = np.stack(
        [
            (amplitude[k] * np.sin(2 * np.pi * frequencies[k] * time[:, None] + phases[k])).sum(1)
            for k in range(3)
        ],
        axis=1,
    )
    return fill_derivatives(time, angles, np.zeros((time.size, 3)), angle_cutoffs=None,
                            angular_velocity_cutoffs=None)  # fmt: skip


def test_concatenate_joins_consecutive_recordings_and_refuses_gaps():
    time = np.arange(0.0, 600.0, 0.1)
    whole = _broadband_motion(time, 1)
    parts = [slice_motion(whole, 0.0, 199.95), slice_motion(whole, 200.0, 399.95),
             slice_motion(whole, 400.0, 600.0)]  # fmt: skip
    joined = concatenate_motions(parts)
    assert np.array_equal(joined.time, whole.time)
    assert np.allclose(joined.angles, whole.angles, atol=1e-15)
    with pytest.raises(DataFormatError, match=r"frame 1.*leaves a gap"):
        concatenate_motions([parts[0], parts[2]])
    with pytest.raises(DataFormatError, match=r"frame 1.*overlaps"):
        concatenate_motions([parts[0], slice_motion(whole, 150.0, 300.0)])


def _shifted(motion, *, dt=0.0, dyaw=0.0):
    angles = np.array(motion.angles)
    angles[:, 2] += dyaw
    return ShipMotion(motion.time + dt, angles, motion.angular_velocity,
                      motion.angular_acceleration, motion.acceleration)  # fmt: skip


def test_concatenate_accepts_only_joins_the_uniform_time_checks_accept():
    """A 0.04 s late start at 10 Hz used to be joined, and fill_derivatives then refused the
    series as "time is not uniform"; a start late by less than UNIFORM_TIME_RTOL is joined
    and the joined series passes those checks."""
    time = np.arange(0.0, 120.0, 0.1)
    whole = _broadband_motion(time, 1)
    first, second = slice_motion(whole, 0.0, 59.95), slice_motion(whole, 60.0, 120.0)
    with pytest.raises(DataFormatError, match=r"frame 1.*leaves a gap.*starts 0\.14 s after"
                       ) as error:  # fmt: skip
        concatenate_motions([first, _shifted(second, dt=0.04)])
    assert "np.float64" not in str(error.value)
    late = 0.5 * UNIFORM_TIME_RTOL * 0.1  # s
    joined = concatenate_motions([first, _shifted(second, dt=late)])
    assert sample_interval(joined.time) == pytest.approx(0.1, rel=UNIFORM_TIME_RTOL)
    fill_derivatives(joined.time, joined.angles, joined.acceleration)
    with pytest.raises(ValueError, match="gap_tolerance"):
        concatenate_motions([first, second], gap_tolerance=0.5)


def test_concatenate_refuses_recordings_with_different_heading_references():
    """Each recording converted with heading_reference="mean" (process_ahrs' and
    seapath_motion's default) has its own yaw zero: the join shows a yaw step, named with
    its index; one numeric reference joins cleanly."""
    time = np.arange(0.0, 240.0, 0.01)
    _, sensor = _known_motion(time, HEADING)
    euler = np.array(sensor.euler_zyx)
    euler[:, 2] += np.radians(4.0) * time / time[-1]  # a slow turn: half means 2 deg apart
    halves = (slice(0, time.size // 2), slice(time.size // 2, None))

    def converted(heading_reference):
        # eqs. (3.4)-(3.5) as process_ahrs does them, unfiltered so that the ends are exact
        return [
            fill_derivatives(time[part],
                             zyx_euler_to_bryant(euler[part], heading_reference=heading_reference),
                             np.zeros((time[part].size, 3)), angle_cutoffs=None,
                             angular_velocity_cutoffs=None)
            for part in halves
        ]  # fmt: skip

    with pytest.raises(DataFormatError, match=r"frame 1, field 'yaw'.*heading_reference"):
        concatenate_motions(converted("mean"))
    joined = concatenate_motions(converted(HEADING))
    assert len(joined) == time.size
    # a step just beyond the stated threshold is caught whatever made it
    parts = [slice_motion(joined, 0.0, 119.995), slice_motion(joined, 120.0, 240.0)]
    concatenate_motions([parts[0], _shifted(parts[1], dyaw=0.9 * JOIN_YAW_STEP_TOLERANCE)])
    with pytest.raises(DataFormatError, match="yaw steps"):
        concatenate_motions([parts[0], _shifted(parts[1], dyaw=1.1 * JOIN_YAW_STEP_TOLERANCE)])


def test_align_to_reference_finds_the_offset_in_every_channel_at_once():
    nav_time = np.arange(0.0, 2400.0, 0.1)
    nav = _broadband_motion(nav_time, 2)
    true_offset = 1234.56  # s: AHRS time t is NAV time t + offset
    ahrs_time = np.arange(0.0, 360.0, 0.1) + 3.0
    window = slice_motion(nav, ahrs_time[0] + true_offset - 1, ahrs_time[-1] + true_offset + 1)
    spline_angles = np.stack(
        [np.interp(ahrs_time + true_offset, window.time, window.angles[:, k]) for k in range(3)], 1
    )
    ahrs = fill_derivatives(ahrs_time, spline_angles, np.zeros((ahrs_time.size, 3)),
                            angle_cutoffs=None, angular_velocity_cutoffs=None)  # fmt: skip
    alignment = align_to_reference(ahrs, nav)
    assert alignment.channels == ALIGNMENT_CHANNELS
    assert alignment.offset == pytest.approx(true_offset, abs=0.01)  # a tenth of a sample
    assert alignment.correlation > 0.999
    assert min(alignment.joint.channel_correlation) > 0.99  # every channel matches there
    substitute = nav_substitute(ahrs.time, nav, alignment.offset)
    assert substitute.time[0] >= ahrs.time[0] - 0.1 and substitute.time[-1] <= ahrs.time[-1] + 0.1
    assert np.interp(100.0, substitute.time, substitute.angles[:, 1]) == pytest.approx(
        np.interp(100.0, ahrs.time, ahrs.angles[:, 1]), abs=np.radians(0.01)
    )


def _with_angles(time, angles):
    return fill_derivatives(time, angles, np.zeros((time.size, 3)), angle_cutoffs=None,
                            angular_velocity_cutoffs=None)  # fmt: skip


def test_a_periodic_pitch_is_outvoted_by_the_other_channels():
    # Pitch a pure 10 s oscillation (every period correlates equally), roll and yaw irregular.
    nav_time = np.arange(0.0, 1800.0, 0.1)
    angles = _broadband_motion(nav_time, 3).angles.copy()
    angles[:, 1] = np.radians(2.0) * np.sin(2 * np.pi * 0.1 * nav_time)
    nav = _with_angles(nav_time, angles)
    true_offset = 700.0
    ahrs = slice_motion(nav, 700.0, 1060.0)
    ahrs = ShipMotion(ahrs.time - true_offset, ahrs.angles, ahrs.angular_velocity,
                      ahrs.angular_acceleration, ahrs.acceleration)  # fmt: skip
    with pytest.raises(ValueError, match="ambiguous"):  # pitch alone: every period
        align_to_reference(ahrs, nav, channels=("pitch",))
    alignment = align_to_reference(ahrs, nav)
    assert alignment.offset == pytest.approx(true_offset, abs=0.01)
    assert not alignment.joint.ambiguous and alignment.joint.second_peak_ratio < 0.8


def test_ambiguous_alignment_is_an_error_giving_both_offsets():
    # Every channel periodic (roll 12.5 s, pitch 10 s, yaw 25 s): one 50-s cycle off matches as well.
    nav_time = np.arange(0.0, 1800.0, 0.1)
    angles = np.radians([3.0, 2.0, 0.5]) * np.sin(2 * np.pi * np.array([0.08, 0.1, 0.04]) * nav_time[:, None])
    nav = _with_angles(nav_time, angles)
    window = slice_motion(nav, 700.0, 1060.0)
    with pytest.raises(ValueError, match=r"roll, pitch, roll_rate, pitch_rate, yaw_rate is ambiguous: "
                                         r"offsets -?\d+\.\d+ s \(r = 1\.000\) and -?\d+\.\d+ s"):
        align_to_reference(window, nav)


def _narrow_band_angles(time, seed):
    """(N, 3) rad: roll, pitch, yaw each within 3 % of one frequency (0.10, 0.14, 0.12 Hz), a following sea's."""
    rng = np.random.default_rng(seed)
    out = []
    for centre, amplitude in zip((0.10, 0.14, 0.12), np.radians([5.0, 2.0, 0.5])):
        frequencies, phases = rng.uniform(0.97 * centre, 1.03 * centre, 20), rng.uniform(0, 2 * np.pi, 20)
        out.append(amplitude / np.sqrt(20) * np.sin(2 * np.pi * frequencies * time[:, None] + phases).sum(1))
    return np.stack(out, 1)


def test_narrow_band_motion_aligns_over_the_whole_nav_with_the_channels_jointly():
    # The thesis-sized study's failure: the IMU laptop's clock 357 s off the NAV's, a nearly periodic sea.
    # Each angle alone has second peaks at 0.997 of the first; jointly the channels leave 0.79. A +-120 s
    # window that misses the true offset leaves only wrong peaks, a wave period apart, and one is taken.
    nav_time = np.arange(0.0, 3600.0, 0.1)
    nav = _with_angles(nav_time, _narrow_band_angles(nav_time, 1))
    true_offset = -357.49
    time = np.arange(1500.0, 1860.0, 0.01)  # 6 minutes at 100 Hz, 0.01 deg of sensor noise
    angles = _narrow_band_angles(time + true_offset, 1) + np.radians(0.01) * np.random.default_rng(2).standard_normal(
        (time.size, 3))
    ahrs = fill_derivatives(time, angles, np.zeros((time.size, 3)), angle_cutoffs=(2.0,) * 3,
                            angular_velocity_cutoffs=(2.0,) * 3)  # fmt: skip
    for channel in ("roll", "pitch"):
        with pytest.raises(ValueError, match="ambiguous"):
            align_to_reference(ahrs, nav, channels=(channel,))
    alignment = align_to_reference(ahrs, nav)
    assert alignment.offset == pytest.approx(true_offset, abs=0.005)  # 1/20 of a NAV sample
    assert alignment.joint.second_peak_ratio < 0.85
    assert min(alignment.joint.channel_correlation) > 0.99
    windowed = align_to_reference(ahrs, nav, max_lag=120.0, ambiguity_ratio=1.0)
    assert abs(windowed.offset - true_offset) > 100.0


def test_alignment_channels_are_checked():
    motion = _broadband_motion(np.arange(0.0, 100.0, 0.1), 5)
    with pytest.raises(ParameterError, match="channels"):
        align_to_reference(motion, motion, channels=("heave",))


def test_session_recordings_align_chronologically():
    # Three 6-minute AHRS recordings at irregular intervals; the AHRS clock is 523.4 s behind NAV.
    nav_time = np.arange(0.0, 3600.0, 0.1)
    nav = _broadband_motion(nav_time, 4)
    clock = 523.4
    recordings = []
    for start in (100.0, 700.0, 1900.0):  # AHRS times
        window = slice_motion(nav, start + clock, start + clock + 360.0)
        recordings.append(ShipMotion(window.time - clock, window.angles, window.angular_velocity,
                                     window.angular_acceleration, window.acceleration))  # fmt: skip
    alignments = align_recordings(recordings, nav)
    assert [a.offset for a in alignments] == pytest.approx([clock] * 3, abs=0.01)
    with pytest.raises(ValueError, match="recording 1 aligns.*not chronological"):
        align_recordings([recordings[1], recordings[0]], nav)
