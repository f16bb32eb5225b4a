"""Inverse kinematics and gain identification (thesis sections 5.2 and 5.4.2)."""

import numpy as np
import pytest

from diagrams.systems.kane_plant import inverse_dynamics
from diagrams.parameters import human_like
from sysid.gains import identify_gain, weighted_gain
from sysid.inverse_kinematics import link_angles_from_coms, pendulum_kinematics, solve_roll_pitch
from tests.kinematics_reference import rate_matrix, rot_x, rot_y


def _link_coms(params, angles):
    """Forward kinematics of link CoMs in frame 2 from (N, 4, 2) roll/pitch angles."""
    N = angles.shape[0]
    out = np.empty((N, 4, 3))
    for i in range(N):
        R, J = np.eye(3), np.zeros(3)
        for k, link in enumerate(params.links):
            R = R @ rot_x(angles[i, k, 0]) @ rot_y(angles[i, k, 1])
            out[i, k] = J + R @ np.array(link.com)
            J = J + R @ np.array(link.joint_to_joint)
    return out


def test_table_5_3_weighted_slope():
    slopes = [1042.33, 898.20, 866.26, 1011.80, 1001.82, 928.92]
    r = [0.95, 0.94, 0.96, 0.93, 0.35, 0.94]
    # the thesis prints 952.76 from unrounded r; with the printed two-digit r it is 952.84
    assert weighted_gain(slopes, r) == pytest.approx(952.76, rel=2e-4)


def test_negative_correlations_are_refused_by_name():
    with pytest.raises(ValueError, match="trial 1: correlation -0.3"):
        weighted_gain([1000.0, -500.0], [0.9, -0.3])


def test_locked_knee_roll_keeps_the_chain_of_the_model():
    """The controlled model has no knee roll: hip and neck angles must rebuild the CoMs in the
    model's own chain even when the measured knee is rolled."""
    params = human_like()
    rng = np.random.default_rng(8)
    angles = rng.uniform(-0.2, 0.2, (20, 4, 2))
    angles[:, 1, 0] = 0.05  # a measured knee roll the model cannot have
    coms = _link_coms(params, angles)
    recovered = link_angles_from_coms(coms, params)
    np.testing.assert_array_equal(recovered[:, 1, 0], 0.0)
    rebuilt = _link_coms(params, recovered)
    # the model's chain puts the shank exactly and the other links within the knee-roll error
    np.testing.assert_allclose(rebuilt[:, 0], coms[:, 0], atol=1e-12)
    assert np.abs(rebuilt[:, 2:] - coms[:, 2:]).max() < 0.015  # was 3-6 cm with the roll carried on


def test_gain_identification_recovers_a_known_gain():
    rng = np.random.default_rng(5)
    trials = []
    for _ in range(6):
        phi = 0.05 * np.sin(np.linspace(0, 40, 3000) + rng.uniform(0, 6))
        trials.append((phi, 950.0 * phi + 5.0 + rng.normal(0, 8.0, phi.size)))
    estimate = identify_gain(trials)
    assert estimate.gain == pytest.approx(950.0, rel=0.02)
    assert estimate.weighted_slopes.sum() == pytest.approx(estimate.gain)


def test_roll_pitch_solution_inverts_the_rotation():
    rng = np.random.default_rng(2)
    tx, ty = rng.uniform(-0.8, 0.8, 200), rng.uniform(-0.8, 0.8, 200)
    b = np.array([0.02, -0.01, 0.3])
    a = np.stack([rot_x(x) @ rot_y(y) @ b for x, y in zip(tx, ty)])
    sx, sy = solve_roll_pitch(a, b)
    np.testing.assert_allclose(sx, tx, atol=1e-12)
    np.testing.assert_allclose(sy, ty, atol=1e-12)


def test_link_angles_from_coms_recover_the_chain():
    params = human_like()
    rng = np.random.default_rng(3)
    angles = rng.uniform(-0.3, 0.3, (50, 4, 2))
    angles[:, 1, 0] = 0.0  # the controlled model's knee has no roll
    recovered = link_angles_from_coms(_link_coms(params, angles), params)
    np.testing.assert_allclose(recovered, angles, atol=1e-10)


def test_two_rotation_rates_are_not_body_fixed_angular_velocity():
    """Section 5.2 claims Bryant rates equal body-fixed rates for two rotations: false."""
    theta, rates = np.array([0.2, 0.4, 0.0]), np.array([0.5, 0.3, 0.0])
    omega = rate_matrix(theta) @ rates
    assert abs(omega[2]) > 0.15 and abs(omega[0] - rates[0]) > 0.02


def test_pendulum_kinematics_then_inverse_dynamics_end_to_end():
    """Sway recorded at 30 Hz -> angles, rates, accelerations -> joint moments."""
    params = human_like()
    t = np.arange(0, 60, 1 / 30)
    w = 2 * np.pi * 0.15
    angles = np.zeros((t.size, 4, 2))
    angles[:, 0, 1] = 0.03 * np.sin(w * t)  # ankle pitch sway
    angles[:, 0, 0] = 0.02 * np.sin(w * t + 1)
    kin = pendulum_kinematics(t, _link_coms(params, angles), params)
    inner = slice(300, -300)  # away from the filter's ends
    np.testing.assert_allclose(kin.positions[inner, 1], angles[inner, 0, 1], atol=2e-4)
    np.testing.assert_allclose(kin.velocities[inner, 1], 0.03 * w * np.cos(w * t[inner]), atol=2e-4)
    ship = np.zeros((t.size, 12))
    moments = inverse_dynamics(params, ship, kin.positions, kin.velocities, kin.accelerations)["joint_moments"]
    # a rigid harmonic sway theta = A sin(w t) about the ankle needs M = I_O theta'' - m g h theta
    # = -(I_O w^2 + m g h) theta
    mgh = params.total_mass * params.gravity * params.upright_com_height()
    z, I_O = 0.0, 0.0
    for link in params.links:
        I_O += link.inertia[1] + link.mass * (z + link.com[2]) ** 2
        z += link.joint_to_joint[2]
    ratio = moments[inner, 1] / angles[inner, 0, 1]
    big = np.abs(angles[inner, 0, 1]) > 0.02
    assert np.median(ratio[big]) == pytest.approx(-(I_O * w**2 + mgh), rel=0.03)
