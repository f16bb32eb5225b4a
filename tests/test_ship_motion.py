"""ShipMotion: checks on construction, kinematics, the CSV file, the bundled sample."""

from __future__ import annotations

import numpy as np
import pytest

from data_io.errors import DataFormatError
from data_io.filtering import SHIP_IMU_CUTOFFS, central_difference, lowpass
from data_io.frames import GRAVITY
from data_io.sea_state import HarmonicMotion, SeaState, SmallShipParticulars, generate_ship_motion
from data_io.ship_motion import (
    ANGULAR_VELOCITY_SIGN_CHECK_MIN_RMS,
    ShipMotion,
    bryant_rate_matrix,
    fill_derivatives,
    load_sample_ship_motion,
    rotation_ship_to_inertial,
)

# Three incommensurate components per DOF: large enough angles (up to ~0.3 rad)
# that the Bryant-rate relation is far from the small-angle identity.
HARMONIC = HarmonicMotion(
    amplitude=np.array(
        [[0.20, 0.05, 0.02], [0.08, 0.03, 0.01], [0.10, 0.02, 0.01],
         [0.50, 0.20, 0.10], [0.70, 0.20, 0.10], [1.50, 0.40, 0.20]]
    ),  # fmt: skip
    frequency=np.array([0.62, 0.91, 1.37]),
    phase=np.array(
        [[0.1, 1.2, 2.3], [0.4, 2.0, 5.0], [1.0, 3.0, 0.2],
         [2.0, 0.3, 1.1], [0.7, 4.0, 2.2], [3.1, 0.5, 1.9]]
    ),  # fmt: skip
)


def harmonic_motion(duration=60.0, rate=50.0, **kwargs) -> ShipMotion:
    return HARMONIC.evaluate(np.arange(int(duration * rate) + 1) / rate, **kwargs)


def inertial_position(time: np.ndarray, point: np.ndarray) -> np.ndarray:
    """p_0Q_0 = x_0(t) + R_0S(t) p_SQ_S for the harmonic motion, (N, 3)."""
    x = HARMONIC.dof_derivatives(time)[0]
    return x[:, 3:] + np.einsum("nij,j->ni", rotation_ship_to_inertial(x[:, :3]), point)


def test_csv_round_trip_is_exact(tmp_path):
    motion = harmonic_motion().at_point([-8.0, 1.5, 2.25])
    path = tmp_path / "motion.csv"
    motion.save_csv(path, comment="two\nlines of notes = with an equals sign")
    loaded = ShipMotion.load_csv(path)
    for name in ("time", "angles", "angular_velocity", "angular_acceleration", "acceleration",
                 "deck_point"):  # fmt: skip
        assert np.array_equal(getattr(loaded, name), getattr(motion, name)), name


def test_csv_with_gravity_round_trips_to_rounding(tmp_path):
    motion = harmonic_motion()
    path = tmp_path / "motion_g.csv"
    motion.save_csv(path, include_gravity=True)
    loaded = ShipMotion.load_csv(path)
    np.testing.assert_allclose(loaded.acceleration, motion.acceleration, rtol=0, atol=1e-14 * GRAVITY)
    np.testing.assert_array_equal(loaded.angles, motion.angles)


def test_specific_force_is_what_a_tilted_accelerometer_at_rest_reads():
    time = np.linspace(0.0, 1.0, 11)
    roll, pitch = 0.2, -0.1
    angles = np.tile([roll, pitch, 0.3], (11, 1))
    still = ShipMotion(time, angles, np.zeros((11, 3)), np.zeros((11, 3)), np.zeros((11, 3)))
    # R_0S^T (0, 0, g): gravity's reaction, in the ship frame (yaw does not matter)
    up = rotation_ship_to_inertial(angles[0]).T @ [0.0, 0.0, GRAVITY]
    np.testing.assert_allclose(still.specific_force, np.tile(up, (11, 1)), atol=1e-14)
    # a level ship reads +g along its Z axis
    level = ShipMotion(time, np.zeros((11, 3)), *np.zeros((3, 11, 3)))
    np.testing.assert_allclose(level.specific_force[0], [0.0, 0.0, GRAVITY], atol=0)


def test_from_specific_force_inverts_specific_force():
    motion = harmonic_motion()
    back = ShipMotion.from_specific_force(
        motion.time, motion.angles, motion.angular_velocity, motion.angular_acceleration,
        motion.specific_force,
    )  # fmt: skip
    np.testing.assert_allclose(back.acceleration, motion.acceleration, atol=1e-14)


def test_at_point_matches_rigid_body_kinematics():
    """a_P = a_O + alpha x r + w x (w x r) against d^2/dt^2 of x_0 + R_0S r, rotated into S."""
    point = np.array([-12.0, 4.0, 3.0])
    motion = harmonic_motion(duration=20.0, rate=10.0)
    moved = motion.at_point(point)
    h = 1e-3  # 6th-order central second difference: error ~ h^6 f^(8), negligible
    t = motion.time
    stencil = {-3: 2.0, -2: -27.0, -1: 270.0, 0: -490.0, 1: 270.0, 2: -27.0, 3: 2.0}
    accel_0 = sum(c * inertial_position(t + k * h, point) for k, c in stencil.items()) / (180 * h * h)
    accel_S = np.einsum("nji,nj->ni", rotation_ship_to_inertial(motion.angles), accel_0)
    np.testing.assert_allclose(moved.acceleration, accel_S, rtol=0, atol=1e-6)
    assert np.abs(moved.acceleration - motion.acceleration).max() > 0.1  # the move matters
    np.testing.assert_array_equal(moved.deck_point, point)
    np.testing.assert_allclose(moved.at_point([0.0, 0.0, 0.0]).acceleration, motion.acceleration,
                               atol=1e-14)  # fmt: skip


def test_bryant_rate_matrix_matches_rotation_matrix_derivative():
    """[w]x = R^T dR/dt with w = E(theta) theta_dot (R = Rx Ry Rz, eq. 4.4)."""
    rng = np.random.default_rng(4)
    theta = rng.uniform(-1.0, 1.0, (50, 3))
    rate = rng.uniform(-1.0, 1.0, (50, 3))
    h = 1e-6
    R_dot = (rotation_ship_to_inertial(theta + h * rate) - rotation_ship_to_inertial(theta - h * rate)) / (2 * h)
    skew = np.einsum("nji,njk->nik", rotation_ship_to_inertial(theta), R_dot)
    omega = np.stack([skew[:, 2, 1], skew[:, 0, 2], skew[:, 1, 0]], axis=1)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", bryant_rate_matrix(theta), rate), omega, atol=1e-9)
    np.testing.assert_allclose(skew, -np.transpose(skew, (0, 2, 1)), atol=1e-9)


def test_bryant_rate_matrix_inverse_is_thesis_eq_4_60():
    rng = np.random.default_rng(5)
    for theta in rng.uniform(-1.2, 1.2, (20, 3)):
        c2, c3, s2, s3 = np.cos(theta[1]), np.cos(theta[2]), np.sin(theta[1]), np.sin(theta[2])
        T = np.array([[c3, -s3, 0.0], [s3 * c2, c3 * c2, 0.0], [-c3 * s2, s3 * s2, c2]]) / c2
        np.testing.assert_allclose(T @ bryant_rate_matrix(theta), np.eye(3), atol=1e-12)


def test_inputs_are_copied_and_stored_read_only():
    motion = harmonic_motion(duration=2.0)
    angles = np.array(motion.angles)
    copy = ShipMotion(motion.time, angles, motion.angular_velocity, motion.angular_acceleration,
                      motion.acceleration)  # fmt: skip
    angles[:] = 0.0
    assert np.abs(copy.angles).max() > 0.1
    with pytest.raises(ValueError):
        copy.angles[0, 0] = 1.0


def test_degrees_are_rejected_with_the_field_named():
    motion = harmonic_motion()
    with pytest.raises(DataFormatError, match="degrees") as error:
        ShipMotion(motion.time, np.degrees(motion.angles), motion.angular_velocity,
                   motion.angular_acceleration, motion.acceleration)  # fmt: skip
    assert error.value.field == "roll" and error.value.frame is not None


def test_small_angles_in_degrees_fail_the_rate_check():
    """1.5 deg of roll given as 1.5 'rad' passes the bound but not the Bryant-rate check."""
    motion = HarmonicMotion.per_dof(roll=([0.026], [0.7], [0.0])).evaluate(np.arange(0, 60, 0.05))
    with pytest.raises(DataFormatError, match="inconsistent") as error:
        ShipMotion(motion.time, np.degrees(motion.angles), motion.angular_velocity,
                   motion.angular_acceleration, motion.acceleration)  # fmt: skip
    assert error.value.field == "angular_velocity"


@pytest.mark.parametrize("corrupt", ["sign", "swap", "deg_per_s"])
def test_inconsistent_angular_velocity_is_rejected(corrupt):
    motion = harmonic_motion()
    w = motion.angular_velocity
    bad = {"sign": -w, "swap": w[:, [1, 0, 2]], "deg_per_s": np.degrees(w)}[corrupt]
    with pytest.raises(DataFormatError, match="Bryant-rate") as error:
        ShipMotion(motion.time, motion.angles, bad, motion.angular_acceleration, motion.acceleration)
    assert error.value.field == "angular_velocity"


CALM = HarmonicMotion.per_dof(
    roll=([np.radians(0.3)], [2 * np.pi * 0.1], [0.0]),
    pitch=([np.radians(0.3)], [2 * np.pi * 0.13], [1.0]),
    yaw=([np.radians(0.1)], [2 * np.pi * 0.07], [2.0]),
)  # calm sea: 0.3 deg of roll and pitch at 0.1-0.13 Hz (frequencies in rad/s)


def test_sign_flip_in_calm_seas_is_rejected_naming_the_axis():
    """At 0.3 deg the residual of a sign flip, 2 RMS(w) = 4.6e-3 rad/s, is below the absolute
    tolerance; the correlation of w with E(theta) d(theta)/dt (r = -1) is not."""
    motion = CALM.evaluate(np.arange(0.0, 120.0, 0.1))
    rms = np.sqrt(np.mean(motion.angular_velocity**2, axis=0))
    assert rms[0] > 2 * ANGULAR_VELOCITY_SIGN_CHECK_MIN_RMS  # roll well above the floor
    with pytest.raises(DataFormatError, match=r"axis x.*anti-correlated") as error:
        ShipMotion(motion.time, motion.angles, -motion.angular_velocity,
                   -motion.angular_acceleration, motion.acceleration)  # fmt: skip
    assert error.value.field == "angular_velocity_x"
    flipped_y = np.array(motion.angular_velocity) * [1.0, -1.0, 1.0]
    alpha_y = np.array(motion.angular_acceleration) * [1.0, -1.0, 1.0]
    with pytest.raises(DataFormatError) as error:
        ShipMotion(motion.time, motion.angles, flipped_y, alpha_y, motion.acceleration)
    assert error.value.field == "angular_velocity_y"
    with pytest.raises(DataFormatError) as error:
        ShipMotion(motion.time, motion.angles, motion.angular_velocity,
                   -motion.angular_acceleration, motion.acceleration)  # fmt: skip
    assert error.value.field == "angular_acceleration_x"


def test_a_ship_at_rest_with_sensor_noise_passes_the_sign_check():
    """Filtered gyro and angle noise alone (r near 0, RMS below the floor) is not a sign error."""
    time = np.arange(0.0, 20.0, 0.01)
    rng = np.random.default_rng(1)
    angles = lowpass(np.radians(0.05) * rng.standard_normal((time.size, 3)), 100.0,
                     SHIP_IMU_CUTOFFS.angles)  # fmt: skip
    gyro = lowpass(2e-3 * rng.standard_normal((time.size, 3)), 100.0,
                   SHIP_IMU_CUTOFFS.angular_velocity)  # fmt: skip
    still = fill_derivatives(time, angles, np.zeros((time.size, 3)), angular_velocity=-gyro,
                             angle_cutoffs=None)  # fmt: skip
    assert len(still) == time.size


def test_inconsistent_angular_acceleration_is_rejected():
    motion = harmonic_motion()
    with pytest.raises(DataFormatError) as error:
        ShipMotion(motion.time, motion.angles, motion.angular_velocity,
                   -motion.angular_acceleration, motion.acceleration)  # fmt: skip
    assert error.value.field == "angular_acceleration"


def test_noisy_data_filtered_as_in_the_thesis_is_accepted():
    """Angles and gyro rates with sensor noise and a gyro bias, each filtered with its
    Table 3.1 cutoffs (different for angles and rates), pass the consistency check."""
    motion = generate_ship_motion(SeaState(3.0, 9.5), SmallShipParticulars(), 300.0, 100.0,
                                  speed=4.0, heading=np.radians(120), seed=7)  # fmt: skip
    rng = np.random.default_rng(0)
    angles = lowpass(motion.angles + np.radians(0.05) * rng.standard_normal(motion.angles.shape),
                     100.0, SHIP_IMU_CUTOFFS.angles)  # fmt: skip
    gyro = motion.angular_velocity + 1e-3 + 2e-3 * rng.standard_normal(motion.angles.shape)
    gyro = lowpass(gyro, 100.0, SHIP_IMU_CUTOFFS.angular_velocity)
    accepted = fill_derivatives(motion.time, angles, motion.acceleration, angular_velocity=gyro,
                                angle_cutoffs=None)  # fmt: skip
    assert len(accepted) == len(motion)


def test_fill_derivatives_recovers_exact_rates_away_from_the_ends():
    # below the Table 3.1 cutoffs, including the products the Bryant-rate relation makes
    slow = HarmonicMotion(HARMONIC.amplitude, np.array([0.45, 0.6, 0.8]), HARMONIC.phase)
    motion = slow.evaluate(np.arange(0.0, 120.0, 0.01))
    filled = fill_derivatives(motion.time, motion.angles, motion.acceleration)
    inner = slice(30 * 100, -30 * 100)  # the zero-phase filter's end transients last ~20 s
    scale_w = np.abs(motion.angular_velocity).max()
    scale_a = np.abs(motion.angular_acceleration).max()
    assert np.abs(filled.angular_velocity - motion.angular_velocity)[inner].max() < 1e-3 * scale_w
    assert np.abs(filled.angular_acceleration - motion.angular_acceleration)[inner].max() < 1e-3 * scale_a


def test_fill_derivatives_filters_the_angular_acceleration_after_differentiation():
    """The rule of process_ahrs: alpha = lowpass(O(h^4) derivative of w), w's cutoffs."""
    motion = generate_ship_motion(SeaState(3.0, 9.5), SmallShipParticulars(), 120.0, 100.0,
                                  speed=4.0, heading=np.radians(120), seed=7)  # fmt: skip
    rng = np.random.default_rng(2)
    gyro = lowpass(motion.angular_velocity + 2e-3 * rng.standard_normal(motion.angles.shape),
                   100.0, SHIP_IMU_CUTOFFS.angular_velocity)  # fmt: skip
    filled = fill_derivatives(motion.time, motion.angles, motion.acceleration,
                              angular_velocity=gyro, angle_cutoffs=None)  # fmt: skip
    expected = lowpass(central_difference(gyro, 0.01), 100.0, SHIP_IMU_CUTOFFS.angular_velocity)
    np.testing.assert_allclose(filled.angular_acceleration, expected, rtol=0, atol=1e-12)
    unfiltered = fill_derivatives(motion.time, motion.angles, motion.acceleration,
                                  angular_velocity=gyro, angle_cutoffs=None,
                                  angular_velocity_cutoffs=None)  # fmt: skip
    np.testing.assert_allclose(unfiltered.angular_acceleration, central_difference(gyro, 0.01),
                               rtol=0, atol=1e-12)  # fmt: skip


def test_time_must_increase():
    motion = harmonic_motion(duration=2.0)
    time = np.array(motion.time)
    time[10] = time[9]
    with pytest.raises(DataFormatError) as error:
        ShipMotion(time, motion.angles, motion.angular_velocity, motion.angular_acceleration,
                   motion.acceleration)  # fmt: skip
    assert (error.value.field, error.value.frame) == ("time", 10)


def test_non_finite_and_mismatched_lengths_are_located():
    motion = harmonic_motion(duration=2.0)
    acceleration = np.array(motion.acceleration)
    acceleration[7, 2] = np.nan
    with pytest.raises(DataFormatError) as error:
        ShipMotion(motion.time, motion.angles, motion.angular_velocity, motion.angular_acceleration,
                   acceleration)  # fmt: skip
    assert (error.value.field, error.value.frame) == ("acceleration", 7)
    with pytest.raises(DataFormatError) as error:
        ShipMotion(motion.time, motion.angles[:-1], motion.angular_velocity,
                   motion.angular_acceleration, motion.acceleration)  # fmt: skip
    assert error.value.field == "angles"


def test_wrapped_heading_is_rejected():
    time = np.arange(0.0, 10.0, 0.1)
    yaw = np.mod(1.0 * time, 2 * np.pi)  # turning at 1 rad/s, wrapped at 2 pi
    angles = np.stack([0 * time, 0 * time, yaw], axis=1)
    omega = np.tile([0.0, 0.0, 1.0], (time.size, 1))
    with pytest.raises(DataFormatError, match="jumps") as error:
        ShipMotion(time, angles, omega, np.zeros((time.size, 3)), np.zeros((time.size, 3)))
    assert error.value.field == "yaw"


def test_bad_number_in_file_names_file_line_and_field(tmp_path):
    path = tmp_path / "bad.csv"
    harmonic_motion(duration=2.0).save_csv(path)
    lines = path.read_text().splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("time_s"))
    fields = lines[header + 5].split(",")
    fields[2] = "x.1"
    lines[header + 5] = ",".join(fields)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataFormatError) as error:
        ShipMotion.load_csv(path)
    e = error.value
    assert (e.file, e.line, e.field) == (str(path), header + 6, "pitch_rad")


def test_bad_header_and_bad_values_name_the_line(tmp_path):
    path = tmp_path / "bad_header.csv"
    harmonic_motion(duration=2.0).save_csv(path)
    text = path.read_text()
    path.write_text(text.replace("pitch_rad", "pitch_deg"))
    with pytest.raises(DataFormatError) as error:
        ShipMotion.load_csv(path)
    assert (error.value.field, error.value.expected) == ("pitch_deg", "pitch_rad")
    # a time stamp that goes back is reported at its file line
    lines = text.splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("time_s"))
    fields = lines[header + 4].split(",")
    fields[0] = "0"
    lines[header + 4] = ",".join(fields)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataFormatError) as error:
        ShipMotion.load_csv(path)
    assert (error.value.line, error.value.field) == (header + 5, "time")
    path.write_text("time,roll\n0,1\n")
    with pytest.raises(DataFormatError) as error:
        ShipMotion.load_csv(path)
    assert error.value.line == 1


def test_trailing_and_inner_blank_lines_are_skipped(tmp_path):
    """A valid file with an extra newline at the end used to fail with "1 fields"."""
    path = tmp_path / "blank.csv"
    motion = harmonic_motion(duration=2.0)
    motion.save_csv(path)
    text = path.read_text()
    path.write_text(text + "\n\n")
    loaded = ShipMotion.load_csv(path)
    assert np.array_equal(loaded.angles, motion.angles)
    # a blank line inside the data: skipped, and later errors still name their file line
    lines = text.splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("time_s"))
    lines.insert(header + 3, "")
    fields = lines[header + 8].split(",")
    fields[0] = "0"  # time goes back on file line header + 9
    lines[header + 8] = ",".join(fields)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataFormatError) as error:
        ShipMotion.load_csv(path)
    assert (error.value.line, error.value.field) == (header + 9, "time")


def test_file_with_another_gravity_is_refused(tmp_path):
    """ShipMotion keeps no gravity: a file's 9.81 would read back as a specific force with
    9.807 (z 9.7580 instead of the file's 9.7610), so such a file is refused."""
    motion = harmonic_motion(duration=2.0)
    path = tmp_path / "g981.csv"
    motion.save_csv(path, include_gravity=True)
    written = path.read_bytes()
    with pytest.raises(ValueError, match="gravity"):  # the writer refuses what the reader would
        motion.save_csv(path, include_gravity=True, gravity=9.81)
    assert path.read_bytes() == written
    path.write_text(written.decode().replace(f"# gravity_m_s2 = {GRAVITY!r}", "# gravity_m_s2 = 9.81"))
    with pytest.raises(DataFormatError, match="gravity") as error:
        ShipMotion.load_csv(path)
    e = error.value
    assert (e.file, e.field) == (str(path), "gravity_m_s2")
    assert "9.807" in e.expected
    assert e.line == next(i + 1 for i, line in enumerate(path.read_text().splitlines())
                          if line.startswith("# gravity_m_s2"))  # fmt: skip
    motion.save_csv(path, include_gravity=True)  # GRAVITY: read back, specific force as written
    np.testing.assert_allclose(ShipMotion.load_csv(path).specific_force, motion.specific_force,
                               rtol=0, atol=1e-13)  # fmt: skip


def test_bundled_sample_is_six_minutes_at_100_hz_with_sea_trial_roll():
    sample = load_sample_ship_motion()
    assert len(sample) == 36001
    np.testing.assert_allclose(np.diff(sample.time), 0.01, atol=1e-9)
    assert sample.time[-1] == pytest.approx(360.0)
    max_roll = np.degrees(np.abs(sample.angles[:, 0]).max())
    assert 8.0 < max_roll < 12.0
    np.testing.assert_array_equal(sample.deck_point, [-8.0, 1.5, 2.0])


def test_bundled_sample_is_what_its_header_recipe_generates():
    sample = load_sample_ship_motion()
    regenerated = generate_ship_motion(
        SeaState(significant_wave_height=3.0, peak_period=9.5, peak_enhancement=3.3),
        SmallShipParticulars(), duration=360.0, sample_rate=100.0, speed=4.0,
        heading=np.radians(135.0), seed=3, deck_point=(-8.0, 1.5, 2.0),
    )  # fmt: skip
    # printed with 9 significant digits
    np.testing.assert_allclose(sample.as_vector_array(), regenerated.as_vector_array(),
                               rtol=1e-8, atol=1e-11)  # fmt: skip
