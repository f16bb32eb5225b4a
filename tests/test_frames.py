"""Tests of data_io.frames: each formula against a computation that shares no code with it."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from data_io.frames import (GRAVITY, centre_of_force, person_rotation, person_to_ship, point_acceleration,
                            point_acceleration_entries, rotation_about_z, ship_to_person)
from data_io.sea_state import HarmonicMotion

RNG = np.random.default_rng(24)


def test_gravity_is_the_thesis_value():
    assert GRAVITY == 9.807  # m/s^2, thesis list of symbols and eq. (4.45)


def test_person_rotation_is_scipys_turn_about_z():
    directions = RNG.uniform(-4.0, 4.0, 50)
    np.testing.assert_allclose(person_rotation(directions), Rotation.from_euler("z", directions[:, None]).as_matrix(),
                               rtol=0, atol=1e-15)
    assert person_rotation(0.3).shape == (3, 3)


def test_person_rotation_columns_are_front_and_left():
    """direction pi/2 faces port: the person's front is the ship's +Y, their left the ship's -X."""
    R_SP = person_rotation(np.pi / 2)
    np.testing.assert_allclose(R_SP[:, 0], [0.0, 1.0, 0.0], atol=1e-16)
    np.testing.assert_allclose(R_SP[:, 1], [-1.0, 0.0, 0.0], atol=1e-16)


def test_ship_to_person_and_back():
    v_S = RNG.normal(size=(20, 3))
    direction = 0.7
    v_P = ship_to_person(v_S, direction)
    expected = Rotation.from_euler("z", direction).inv().apply(v_S)  # R_PS v_S
    np.testing.assert_allclose(v_P, expected, rtol=0, atol=1e-15)
    np.testing.assert_allclose(person_to_ship(v_P, direction), v_S, rtol=0, atol=1e-15)


def test_rotation_about_z_of_an_array_is_one_matrix_per_angle():
    angles = RNG.uniform(-3.0, 3.0, (4, 5))
    R = rotation_about_z(angles)
    assert R.shape == (4, 5, 3, 3)
    np.testing.assert_allclose(R[2, 3], Rotation.from_euler("z", angles[2, 3]).as_matrix(), atol=1e-15)


def _spinning_point(t, w0, alpha, r_body, p_O, a_O):
    """Inertial position of a point fixed at r_body on a body turning about a fixed axis with
    angle w0 t + alpha t^2 / 2, its origin at p_O + a_O t^2 / 2."""
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    angle = w0 * t + 0.5 * alpha * t**2
    return p_O + 0.5 * a_O * t**2 + Rotation.from_rotvec(angle * axis).apply(r_body), axis


def test_point_acceleration_equals_the_second_difference_of_the_position():
    """a_Q = a_O + alpha x r + w x (w x r) against a central second difference of the position (inertial
    frame), on a body whose angular velocity has a constant direction and a growing magnitude."""
    w0, alpha, r_body = 0.8, 0.35, np.array([0.4, -1.2, 0.9])
    p_O, a_O = np.array([1.0, 2.0, 3.0]), np.array([0.2, -0.1, 0.5])
    t, h = 0.6, 1e-4
    p = [_spinning_point(t + k * h, w0, alpha, r_body, p_O, a_O)[0] for k in (-1, 0, 1)]
    numeric = (p[0] - 2.0 * p[1] + p[2]) / h**2
    _, axis = _spinning_point(t, w0, alpha, r_body, p_O, a_O)
    r = p[1] - (p_O + 0.5 * a_O * t**2)
    w, alpha_vector = (w0 + alpha * t) * axis, alpha * axis
    # the second difference is O(h^2) exact and loses about eps |p| / h^2 = 4e-8 m/s^2 to rounding
    np.testing.assert_allclose(point_acceleration(a_O, alpha_vector, w, r), numeric, rtol=0, atol=1e-6)


def test_point_acceleration_with_relative_motion_is_the_moving_point_formula():
    """A point moving on the body: the relative terms are 2 w x v_rel + a_rel (hand-worked case).

    Body turning at w = 2 rad/s about Z, no angular acceleration; the point at r = (1, 0, 0) moving
    along the body's x at 3 m/s, accelerating at 0.5 m/s^2 along it:
    w x (w x r) = (-4, 0, 0), 2 w x v = (0, 12, 0), a_rel = (0.5, 0, 0)."""
    a = point_acceleration(np.zeros(3), np.zeros(3), [0.0, 0.0, 2.0], [1.0, 0.0, 0.0],
                           relative_velocity=[3.0, 0.0, 0.0], relative_acceleration=[0.5, 0.0, 0.0])
    np.testing.assert_array_equal(a, [-3.5, 12.0, 0.0])


def test_point_acceleration_entries_equal_the_vectorised_form():
    a, alpha, w, r = (RNG.normal(size=(30, 3)) for _ in range(4))
    entries = np.column_stack(point_acceleration_entries(*a.T, *alpha.T, *w.T, *r.T))
    np.testing.assert_allclose(entries, point_acceleration(a, alpha, w, r), rtol=1e-15, atol=1e-15)


def test_ship_motion_sources_deck_point_equals_moving_the_ship_motion():
    """The ship-motion source's channels at a deck point (`point_acceleration_entries`, the form that also
    runs on AutoDiffXd) equal `ShipMotion.at_point` (the vectorised form) on the same harmonic motion."""
    pytest.importorskip("pydrake")
    from diagrams.systems.ship_motion_source import _AnalyticHarmonicMotion

    rng = np.random.default_rng(3)
    k = 6
    harmonic = HarmonicMotion(amplitude=rng.uniform(0.01, 0.05, (6, k)), frequency=rng.uniform(0.3, 1.2, k),
                              phase=rng.uniform(0, 2 * np.pi, (6, k)))
    point = np.array([12.0, -3.0, 2.5])
    at_point = HarmonicMotion(amplitude=harmonic.amplitude, frequency=harmonic.frequency, phase=harmonic.phase,
                              deck_point=point)
    time = np.linspace(0.0, 20.0, 201)
    moved = harmonic.evaluate(time).at_point(point)
    channels = _AnalyticHarmonicMotion(at_point).sample(time)
    np.testing.assert_allclose(channels[:, 9:12], moved.acceleration, rtol=0, atol=1e-12)


def test_centre_of_force_of_a_force_at_a_known_point():
    """A force F through p = (x, y, d) from A, plus a free moment about Z: the CoF on the plane d is (x, y)."""
    F = np.column_stack((RNG.normal(0, 80, 40), RNG.normal(0, 80, 40), RNG.uniform(300, 900, 40)))
    p = np.column_stack((RNG.uniform(-0.2, 0.2, 40), RNG.uniform(-0.2, 0.2, 40), np.full(40, -0.08)))
    M = np.cross(p, F) + np.outer(RNG.normal(0, 5, 40), [0.0, 0.0, 1.0])
    np.testing.assert_allclose(centre_of_force(F, M, plane_height=-0.08), p[:, :2], rtol=0, atol=1e-15)


def test_centre_of_force_on_the_plane_through_A_is_minus_My_and_Mx_over_Fz():
    """The hand-worked case: 700 N straight up, 35 N m of roll moment and -14 N m of pitch moment:
    5 cm to the left and 2 cm ahead of A."""
    cof = centre_of_force([0.0, 0.0, 700.0], [35.0, -14.0, 0.0])
    np.testing.assert_allclose(cof, [0.02, 0.05], rtol=1e-15)


def test_centre_of_force_moves_with_the_plane_by_the_shear():
    """The line of action: lowering the plane by dh moves the CoF by -dh (F_x, F_y) / F_z."""
    F, M = np.array([50.0, -30.0, 650.0]), np.array([12.0, 7.0, 1.0])
    upper, lower = centre_of_force(F, M), centre_of_force(F, M, plane_height=-0.1)
    np.testing.assert_allclose(lower - upper, -0.1 * F[:2] / F[2], rtol=1e-12)


def test_the_kane_plants_person_rotation_is_the_shared_one():
    pytest.importorskip("pydrake")
    from diagrams.parameters import human_like
    from diagrams.systems.kane_plant import KaneModel

    params = human_like().with_direction(1.1)
    np.testing.assert_array_equal(KaneModel(params, "acceleration").R12, person_rotation(1.1))
