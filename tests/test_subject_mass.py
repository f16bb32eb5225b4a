"""Tests of data_io.analysis.subject_mass: eqs. 3.23, 3.27, 3.30, 3.32, 3.33 on subjects of known mass."""

import numpy as np
import pytest

from data_io.errors import DataFormatError
from data_io.frames import GRAVITY
from data_io.ship_motion import (
    ShipMotion,
    bryant_rate_matrix,
    bryant_rate_matrix_derivative,
    load_sample_ship_motion,
)
from data_io.analysis.subject_mass import (
    THESIS_PRINTED_INERTIA_RATIOS,
    DegenerateMassEstimateError,
    InertiaRatios,
    com_specific_force,
    inertia_ratios_from_inertia,
    planar_mass_estimate,
    planar_mass_estimate_from_motion,
    right_foot_force,
    robust_mass,
    spatial_mass_estimate,
    whole_body_inertia,
)
from data_io.synthetic.standing_subject import synthetic_standing_subject
from diagrams.parameters import human_like

MASS = 78.0  # kg


def _body_inertia():
    """human_like(1.75 m, 78 kg): whole-body inertia about its CoM (person axes) and CoM height."""
    params = human_like(1.75, MASS)
    z, masses, coms, inertias = 0.0, [], [], []
    for link in params.links:
        masses.append(link.mass)
        coms.append(np.array(link.com) + [0.0, 0.0, z])
        inertias.append(link.inertia)
        z += link.joint_to_joint[2]
    mass, com, inertia = whole_body_inertia(masses, coms, inertias)
    return mass, com, inertia


@pytest.fixture(scope="module")
def ship():
    """The first 60 s of the bundled sample (roll up to ~10 deg)."""
    full = load_sample_ship_motion()
    k = slice(0, 6000)
    return ShipMotion(full.time[k], full.angles[k], full.angular_velocity[k], full.angular_acceleration[k],
                      full.acceleration[k], deck_point=full.deck_point)


def _harmonic_ship(duration=60.0, rate=100.0):
    """Roll, pitch and yaw oscillations with exact rates (no gravity-free acceleration)."""
    t = np.arange(0, duration, 1 / rate)
    amplitude = np.array([0.15, 0.08, 0.10])
    omega = 2 * np.pi * np.array([0.12, 0.17, 0.09])
    angles = amplitude * np.sin(omega * t[:, None])
    rates = amplitude * omega * np.cos(omega * t[:, None])
    accelerations = -amplitude * omega**2 * np.sin(omega * t[:, None])
    E = bryant_rate_matrix(angles)
    w = np.einsum("nij,nj->ni", E, rates)
    alpha = np.einsum("nij,nj->ni", E, accelerations) + np.einsum(
        "nij,nj->ni", bryant_rate_matrix_derivative(angles, rates), rates)
    return ShipMotion(t, angles, w, alpha, np.zeros_like(angles))


def test_body_model_inertia_gives_the_ratios_used_and_the_thesis_d_is_not_47_2_over_78():
    mass, com, inertia = _body_inertia()
    assert mass == pytest.approx(MASS)
    ratios = inertia_ratios_from_inertia(inertia, mass)
    assert ratios.d == pytest.approx(0.160, abs=0.001)  # m^2, stated in the module docstring
    assert ratios.b == pytest.approx(0.0120, abs=0.0001)
    # the thesis' cited whole-body 47.2 (horizontal) and 1.0 (vertical) kg m^2 of a 78 kg person give
    # b as printed but not d
    cited = inertia_ratios_from_inertia([47.2, 47.2, 1.0], MASS)
    assert cited.d == pytest.approx(0.605, abs=1e-3) and cited.b == pytest.approx(0.0128, abs=1e-4)
    assert cited.b == pytest.approx(THESIS_PRINTED_INERTIA_RATIOS.b, rel=0.02)
    assert cited.d > 2 * THESIS_PRINTED_INERTIA_RATIOS.d


def test_whole_body_inertia_of_two_point_masses_is_the_parallel_axis_sum():
    mass, com, inertia = whole_body_inertia([2.0, 2.0], [[0, 0, 0.0], [0, 0, 1.0]], np.zeros((2, 3)))
    assert com == pytest.approx([0, 0, 0.5])
    assert np.diag(inertia) == pytest.approx([4 * 0.25, 4 * 0.25, 0.0])  # m (L/2)^2 each


def test_specific_force_of_a_still_ship_is_gravity_up():
    t = np.arange(100) * 0.01
    still = ShipMotion(t, np.zeros((100, 3)), np.zeros((100, 3)), np.zeros((100, 3)), np.zeros((100, 3)))
    a = com_specific_force(still, np.tile([1.0, 2.0, 0.9], (100, 1)))
    assert a == pytest.approx(np.tile([0, 0, GRAVITY], (100, 1)), abs=1e-12)


def test_specific_force_at_a_fixed_com_is_the_rigid_ship_transport(ship):
    point = np.array([-7.0, 1.2, 0.94])
    a = com_specific_force(ship, np.tile(point, (len(ship), 1)))
    assert a == pytest.approx(ship.at_point(point).specific_force, abs=1e-12)


@pytest.mark.parametrize("direction_deg", [0.0, 45.0, 90.0])
def test_spatial_estimate_recovers_a_known_mass_within_3_percent(ship, direction_deg):
    mass, com, inertia = _body_inertia()
    ratios = inertia_ratios_from_inertia(inertia, mass)
    subject = synthetic_standing_subject(ship, mass=MASS, inertia=inertia, direction=np.deg2rad(direction_deg),
                                         position=(-7.5, 1.0), com_height=com[2])
    rng = np.random.default_rng(int(direction_deg))
    measured_force = subject.left_force + 3.0 * rng.standard_normal(subject.left_force.shape)  # load-cell noise, N
    measured_com = subject.com + 0.002 * rng.standard_normal(subject.com.shape)  # motion capture, m
    estimate = spatial_mass_estimate(ship, measured_com, subject.left_foot, subject.right_foot, measured_force,
                                     ratios, com_velocity=subject.com_velocity,
                                     com_acceleration=subject.com_acceleration)
    summary = robust_mass(estimate)
    assert summary.mass == pytest.approx(MASS, rel=0.03)
    assert estimate.accepted_fraction > 0.9
    # the separation-vector component is identically degenerate: its numerator is zero
    separation = subject.left_foot[0] - subject.right_foot[0]
    separation /= np.linalg.norm(separation)
    along = np.abs(np.einsum("ij,j->i", np.cross(subject.left_foot - subject.right_foot, measured_force), separation))
    assert along.max() < 1e-9
    # the front axis is the person's facing direction
    facing = [np.cos(np.deg2rad(direction_deg)), np.sin(np.deg2rad(direction_deg)), 0.0]
    assert estimate.front_axis == pytest.approx(np.tile(facing, (len(ship), 1)), abs=1e-12)


def test_estimate_is_exact_without_noise_and_the_thesis_components_collapse(ship):
    mass, com, inertia = _body_inertia()
    ratios = inertia_ratios_from_inertia(inertia, mass)
    subject = synthetic_standing_subject(ship, mass=MASS, inertia=np.diag([12.0, 12.0, 0.94]), direction=0.0,
                                         com_height=com[2])
    inputs = [subject.com, subject.left_foot, subject.right_foot, subject.left_force]
    copies = [a.copy() for a in inputs]
    estimate = spatial_mass_estimate(ship, subject.com, subject.left_foot, subject.right_foot, subject.left_force,
                                     InertiaRatios(12.0 / MASS, 0.94 / MASS), com_velocity=subject.com_velocity,
                                     com_acceleration=subject.com_acceleration)
    assert np.abs(estimate.front - MASS).max() < 1e-9 * MASS
    assert all(np.array_equal(a, b) for a, b in zip(inputs, copies))  # inputs untouched
    # facing the bow, the feet are apart along Y: the Y component is 0 / (a number), never the mass
    assert np.abs(estimate.components[:, 1]).max() < 1e-9
    assert ratios.d != pytest.approx(12.0 / MASS)  # a different d than the body model's ...
    rough = spatial_mass_estimate(ship, subject.com, subject.left_foot, subject.right_foot, subject.left_force,
                                  ratios, com_velocity=subject.com_velocity, com_acceleration=subject.com_acceleration)
    assert robust_mass(rough).mass == pytest.approx(MASS, rel=1e-3)  # ... changes the mass below 0.1 %


def test_planar_estimate_is_the_front_component_and_euler_sign_matters():
    ship = _harmonic_ship()
    inertia = np.array([13.0, 13.0, 0.9])
    ratios = InertiaRatios(13.0 / MASS, 0.9 / MASS)
    subject = synthetic_standing_subject(ship, mass=MASS, inertia=inertia, direction=0.0, lean_gain=0.5)
    a = subject.com_specific_force
    r_L, r_R = subject.left_foot - subject.com, subject.right_foot - subject.com
    w, w_dot = ship.angular_velocity, ship.angular_acceleration
    args = (subject.left_force[:, 2], r_L[:, 1], -r_R[:, 1], -r_R[:, 2], a[:, 1], a[:, 2], w_dot[:, 0], w[:, 1], w[:, 2])
    planar = planar_mass_estimate(*args, ratios)
    spatial = spatial_mass_estimate(ship, subject.com, subject.left_foot, subject.right_foot, subject.left_force,
                                    ratios, com_velocity=subject.com_velocity, com_acceleration=subject.com_acceleration)
    assert planar.mass == pytest.approx(spatial.front, rel=1e-12)
    assert np.abs(planar.mass - MASS).max() < 1e-9 * MASS
    # the printed eq. 3.27, "- (b - d) Omega_z Omega_y", is the same formula with b - d negated
    printed = planar_mass_estimate(*args, InertiaRatios(ratios.d, 2 * ratios.d - ratios.b))
    assert np.abs(printed.mass - MASS).max() > 1e-4 * MASS


def test_degenerate_samples_are_rejected_by_rule_and_a_degenerate_trial_raises(ship):
    subject = synthetic_standing_subject(ship, mass=MASS, inertia=[12.0, 12.0, 0.9], direction=0.0,
                                         com_offset=(0.0, -0.13), sway_amplitude=(0.0, 0.0), lean_gain=1.0)
    ratios = InertiaRatios(12.0 / MASS, 0.9 / MASS)
    over_right_foot = spatial_mass_estimate(ship, subject.com, subject.left_foot, subject.right_foot,
                                            subject.left_force, ratios)
    assert over_right_foot.accepted_fraction < 0.2
    # the stated rule, for feet 0.30 m apart: |denominator| < 0.1 g 0.30 m or a non-positive mass
    rule = (np.abs(over_right_foot.front_denominator) < 0.1 * GRAVITY * 0.30) | (over_right_foot.front <= 0)
    assert np.array_equal(~over_right_foot.accepted, rule)
    with pytest.raises(DegenerateMassEstimateError, match="degenerate mass estimate"):
        robust_mass(over_right_foot)
    feet_together = spatial_mass_estimate(ship, subject.com, subject.left_foot, subject.left_foot,
                                          subject.left_force, ratios)
    assert not feet_together.accepted.any()
    assert not np.isnan(feet_together.front).any()  # no front axis: 0/0 is flagged (inf, not accepted), not NaN
    with pytest.raises(DataFormatError):
        robust_mass([feet_together])


def test_median_over_trials_ignores_wild_accepted_outliers(ship):
    subject = synthetic_standing_subject(ship, mass=MASS, inertia=[12.0, 12.0, 0.9])
    ratios = InertiaRatios(12.0 / MASS, 0.9 / MASS)
    args = (ship, subject.com, subject.left_foot, subject.right_foot)
    good = spatial_mass_estimate(*args, subject.left_force, ratios, com_velocity=subject.com_velocity,
                                 com_acceleration=subject.com_acceleration)
    spiky_force = subject.left_force.copy()
    spiky_force[::50, 2] *= 40.0  # 2 % of samples wildly wrong
    spiky = spatial_mass_estimate(*args, spiky_force, ratios, com_velocity=subject.com_velocity,
                                  com_acceleration=subject.com_acceleration)
    summary = robust_mass([good, spiky])
    assert summary.mass == pytest.approx(MASS, rel=1e-3)
    assert summary.trial_accepted.tolist() == [6000, 6000]


def test_right_foot_force_eq_3_33_error_is_the_mass_error_times_the_specific_force(ship):
    subject = synthetic_standing_subject(ship, mass=MASS, inertia=[12.0, 12.0, 0.9], direction=np.pi / 2)
    estimated_mass = MASS * 1.01  # a 1 % mass error
    f_R = right_foot_force(estimated_mass, subject.com_specific_force, subject.left_force)
    error = f_R - subject.right_force
    assert np.abs(error).max() < 0.01 * MASS * np.abs(subject.com_specific_force).max() * 1.0001


@pytest.mark.parametrize("direction_deg", [0.0, 90.0, 210.0])
def test_right_foot_force_eq_3_33_of_a_subject_at_rest_is_the_lever_rule(direction_deg):
    # A still, level deck: the feet carry m g between them, and the moments of their normal loads
    # about the CoM balance across the stance (statics written out here from mass, CoM and feet).
    t = np.arange(200) * 0.01
    still = ShipMotion(t, np.zeros((200, 3)), np.zeros((200, 3)), np.zeros((200, 3)), np.zeros((200, 3)))
    direction = np.deg2rad(direction_deg)
    subject = synthetic_standing_subject(still, mass=MASS, inertia=[12.0, 12.0, 0.9], direction=direction,
                                         position=(-3.0, 1.5), com_offset=(0.04, 0.06),
                                         sway_amplitude=(0.0, 0.0))
    left_axis = np.array([-np.sin(direction), np.cos(direction), 0.0])  # the person's left, in S
    y_com, y_left, y_right = subject.com @ left_axis, subject.left_foot @ left_axis, subject.right_foot @ left_axis
    assert y_com - (y_left + y_right) / 2 == pytest.approx(np.full(200, 0.06), abs=1e-12)  # 6 cm to the left
    weight = MASS * GRAVITY
    # N_L + N_R = m g and N_L (y_L - y_c) + N_R (y_R - y_c) = 0
    normal_right = weight * (y_left - y_com) / (y_left - y_right)
    expected = np.column_stack([np.zeros(200), np.zeros(200), normal_right])
    assert normal_right == pytest.approx(np.full(200, weight * 0.09 / 0.30), rel=1e-12)
    f_R = right_foot_force(MASS, subject.com_specific_force, subject.left_force)
    assert f_R == pytest.approx(expected, abs=1e-9 * weight)


@pytest.mark.parametrize("direction_deg", [0.0, 90.0])
def test_planar_estimate_from_recordings_at_the_com_is_the_spatial_front_component(ship, direction_deg):
    subject = synthetic_standing_subject(ship, mass=MASS, inertia=[12.0, 12.0, 0.9],
                                         direction=np.deg2rad(direction_deg))
    ratios = InertiaRatios(12.0 / MASS, 0.9 / MASS)
    kinematics = dict(com_velocity=subject.com_velocity, com_acceleration=subject.com_acceleration)
    args = (ship, subject.com, subject.left_foot, subject.right_foot, subject.left_force, ratios)
    spatial = spatial_mass_estimate(*args, **kinematics)
    at_com = planar_mass_estimate_from_motion(*args, at_com=True, **kinematics)
    assert at_com.mass == pytest.approx(spatial.front, rel=1e-10)
    # the thesis' version, with the IMU's reading (8 m away, 2 m up), is biased but close
    at_imu = planar_mass_estimate_from_motion(*args)
    assert robust_mass(at_imu).mass == pytest.approx(MASS, rel=0.05)
    assert robust_mass(at_imu).mass != pytest.approx(MASS, rel=1e-3)
