"""data_io.kinematics: the one source of the rotation kinematics, against the tests' own reference.

The reference (`tests/kinematics_reference.py`) builds every matrix from the
elementary rotations; here each formula is checked against it on random
angles, in float and by complex step, the compiled forms against the Python
ones, the vectorised wrappers against the scalar formulas, and the relations
between R and E that define E and its derivative.
"""

from __future__ import annotations

import ast
import inspect
import subprocess
import sys

import numba
import numpy as np
import pytest

import data_io.kinematics as K
from tests.kinematics_reference import bryant, rate_matrix, skew

RNG = np.random.default_rng(20240611)
#: Random Bryant angles: roll and yaw anywhere, pitch away from gimbal lock (|c2| >= 0.17).
ANGLES = np.column_stack([RNG.uniform(-np.pi, np.pi, 200), RNG.uniform(-1.4, 1.4, 200),
                          RNG.uniform(-np.pi, np.pi, 200)])
RATES = RNG.normal(0.0, 1.0, (200, 3))
#: Complex step: the imaginary part is h times the derivative to O(h^2) relative, no cancellation.
STEP = 1e-30
#: Entries are products of at most three unit-bounded factors: a few roundings of 1.1e-16 each.
ROUNDING = 1e-15


def _trig(theta):
    c, s = np.cos(theta), np.sin(theta)
    return c[0], s[0], c[1], s[1], c[2], s[2]


def _matrix(entries):
    return np.array(entries).reshape(3, 3)


def _E(theta):
    _, _, c2, s2, c3, s3 = _trig(theta)
    return _matrix(K.rate_matrix_entries(c2, s2, c3, s3))


# --------------------------------------------------------------------------
# The formulas against the elementary rotations
# --------------------------------------------------------------------------

def test_bryant_entries_are_rx_ry_rz():
    worst = max(np.abs(_matrix(K.bryant_entries(*_trig(t))) - bryant(t)).max() for t in ANGLES)
    assert worst <= ROUNDING


def test_bryant_entries_by_complex_step_match_the_reference_derivative():
    """The same function on complex angles: d/dt R(theta + t theta_dot) equals the reference's, to rounding."""
    worst = 0.0
    for theta, rate in zip(ANGLES, RATES):
        z = theta + 1j * STEP * rate
        ours = _matrix(K.bryant_entries(*_trig(z))).imag / STEP
        reference = bryant(z).imag / STEP
        worst = max(worst, np.abs(ours - reference).max() / (1.0 + np.abs(rate).max()))
    assert worst <= 4 * ROUNDING


def test_rate_matrix_entries_are_the_reference_e():
    worst = max(np.abs(_E(t) - rate_matrix(t)).max() for t in ANGLES)
    assert worst <= ROUNDING


def test_inverse_rate_matrix_entries_invert_e_eq_4_60():
    """T E = E T = I; the error grows like 1 / cos(pitch), at most 6 for these angles."""
    for theta in ANGLES:
        _, _, c2, s2, c3, s3 = _trig(theta)
        T = _matrix(K.inverse_rate_matrix_entries(c2, s2, c3, s3))
        E = rate_matrix(theta)
        np.testing.assert_allclose(T @ E, np.eye(3), rtol=0, atol=10 * ROUNDING / abs(c2))
        np.testing.assert_allclose(E @ T, np.eye(3), rtol=0, atol=10 * ROUNDING / abs(c2))


def test_rate_matrix_derivative_entries_are_de_dt_along_the_motion():
    """Edot(theta, theta_dot) = d/dt E(theta + t theta_dot), by complex step of the reference E."""
    worst = 0.0
    for theta, rate in zip(ANGLES, RATES):
        _, _, c2, s2, c3, s3 = _trig(theta)
        Edot = _matrix(K.rate_matrix_derivative_entries(c2, s2, c3, s3, rate[1], rate[2]))
        reference = rate_matrix(theta + 1j * STEP * rate).imag / STEP
        worst = max(worst, np.abs(Edot - reference).max() / (1.0 + np.abs(rate).max()))
    assert worst <= 4 * ROUNDING


def test_cross_and_matrix_products_are_numpys():
    a, b, M = RNG.normal(size=(50, 3)), RNG.normal(size=(50, 3)), RNG.normal(size=(50, 3, 3))
    for ai, bi, Mi in zip(a, b, M):
        np.testing.assert_allclose(K.cross_entries(*ai, *bi), np.cross(ai, bi), rtol=0, atol=8 * ROUNDING)
        entries = tuple(Mi.reshape(9))
        np.testing.assert_allclose(K.matrix_vector_entries(entries, *bi), Mi @ bi, rtol=0, atol=8 * ROUNDING)
        np.testing.assert_allclose(K.matrix_transpose_vector_entries(entries, *bi), Mi.T @ bi, rtol=0,
                                   atol=8 * ROUNDING)


# --------------------------------------------------------------------------
# What defines E and Edot: R^T dR/dt = skew(E theta_dot), and its time derivative
# --------------------------------------------------------------------------

def test_rotation_rate_is_skew_of_e_theta_dot():
    """R^T dR/dt = skew(w_JK_K) with w_JK_K = E theta_dot: dR/dt by complex step, exact to rounding."""
    worst = 0.0
    for theta, rate in zip(ANGLES, RATES):
        R = _matrix(K.bryant_entries(*_trig(theta)))
        R_dot = _matrix(K.bryant_entries(*_trig(theta + 1j * STEP * rate))).imag / STEP
        w = K.matrix_vector_entries(K.rate_matrix_entries(*_trig(theta)[2:]), *rate)
        worst = max(worst, np.abs(R.T @ R_dot - skew(w)).max() / (1.0 + np.abs(rate).max()))
    assert worst <= 8 * ROUNDING


def test_angular_acceleration_is_e_theta_ddot_plus_edot_theta_dot():
    """d/dt (E theta_dot) along theta(t) = theta + t theta_dot + t^2/2 theta_ddot, by complex step in t."""
    worst = 0.0
    for theta, rate, accel in zip(ANGLES, RATES, RATES[::-1]):
        t = 1j * STEP
        th, thd = theta + t * rate + 0.5 * t * t * accel, rate + t * accel
        derivative = np.array(K.matrix_vector_entries(K.rate_matrix_entries(*_trig(th)[2:]), *thd)).imag / STEP
        _, _, c2, s2, c3, s3 = _trig(theta)
        Edot = K.rate_matrix_derivative_entries(c2, s2, c3, s3, rate[1], rate[2])
        exact = _E(theta) @ accel + np.array(K.matrix_vector_entries(Edot, *rate))
        worst = max(worst, np.abs(exact - derivative).max() / (1.0 + np.abs(rate).max() ** 2 + np.abs(accel).max()))
    assert worst <= 8 * ROUNDING


# --------------------------------------------------------------------------
# The compiled forms and the vectorised wrappers
# --------------------------------------------------------------------------

FORMULAS = {
    K.bryant_entries: 6,
    K.rate_matrix_entries: 4,
    K.inverse_rate_matrix_entries: 4,
    K.rate_matrix_derivative_entries: 6,
    K.cross_entries: 6,
}


@pytest.mark.parametrize("formula", list(FORMULAS), ids=lambda f: f.__name__)
def test_compiled_formula_equals_the_python_one(formula):
    """numba compiles the very same function; float64 and complex128 results agree to rounding (a few units
    in the last place of each value: relative and absolute 1e-15, as entries reach about 8)."""
    compiled = numba.njit(formula)
    for args in RNG.uniform(-1.0, 1.0, (20, FORMULAS[formula])):
        np.testing.assert_allclose(compiled(*args), formula(*args), rtol=ROUNDING, atol=ROUNDING)
        z = tuple(args + 1j * STEP * RNG.normal(size=args.size))
        ours, python = np.array(compiled(*z), complex), np.array(formula(*z), complex)
        np.testing.assert_allclose(ours.real, python.real, rtol=ROUNDING, atol=ROUNDING)
        np.testing.assert_allclose(ours.imag / STEP, python.imag / STEP, rtol=4 * ROUNDING,
                                   atol=4 * ROUNDING)  # derivatives


def test_compiled_kernels_call_the_same_formulas():
    """A compiled caller (the plant kernel's bryant_matrix and a composition) gives the Python results."""
    from diagrams.systems.kane_kernel import bryant_matrix

    @numba.njit
    def angular_velocity(c2, s2, c3, s3, d1, d2, d3):
        return K.matrix_vector_entries(K.rate_matrix_entries(c2, s2, c3, s3), d1, d2, d3)

    R = np.empty((3, 3))
    for theta, rate in zip(ANGLES[:20], RATES[:20]):
        bryant_matrix(theta[0], theta[1], theta[2], R)
        np.testing.assert_allclose(R, _matrix(K.bryant_entries(*_trig(theta))), rtol=0, atol=ROUNDING)
        trig = _trig(theta)[2:]
        np.testing.assert_allclose(angular_velocity(*trig, *rate), K.matrix_vector_entries(
            K.rate_matrix_entries(*trig), *rate), rtol=0, atol=ROUNDING)


def test_vectorised_wrappers_equal_the_formulas_sample_by_sample():
    R, E, Edot = K.bryant_rotation(ANGLES), K.bryant_rate_matrix(ANGLES), K.bryant_rate_matrix_derivative(ANGLES, RATES)
    assert R.shape == E.shape == Edot.shape == (200, 3, 3)
    for k, (theta, rate) in enumerate(zip(ANGLES, RATES)):
        c1, s1, c2, s2, c3, s3 = _trig(theta)
        np.testing.assert_array_equal(R[k], _matrix(K.bryant_entries(c1, s1, c2, s2, c3, s3)))
        np.testing.assert_array_equal(E[k], _matrix(K.rate_matrix_entries(c2, s2, c3, s3)))
        np.testing.assert_array_equal(Edot[k], _matrix(K.rate_matrix_derivative_entries(c2, s2, c3, s3, *rate[1:])))
    # any leading shape, and one 3-vector
    np.testing.assert_array_equal(K.bryant_rotation(ANGLES.reshape(20, 10, 3))[3, 4], R[34])
    np.testing.assert_array_equal(K.bryant_rotation(ANGLES[7]), R[7])
    a, b = RNG.normal(size=(4, 3)), RNG.normal(size=3)
    np.testing.assert_allclose(K.cross(b, a), np.cross(b, a), rtol=0, atol=8 * ROUNDING)


def test_vectorised_rotation_on_autodiff_gives_the_complex_step_derivative():
    from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue

    theta, rate = ANGLES[3], RATES[3]
    angles = np.array([AutoDiffXd(t, [r]) for t, r in zip(theta, rate)])
    R = K.bryant_rotation(angles)
    np.testing.assert_array_equal(np.asarray(ExtractValue(R), float).reshape(3, 3), K.bryant_rotation(theta))
    complex_step = K.bryant_rotation(theta + 1j * STEP * rate).imag / STEP
    np.testing.assert_allclose(np.asarray(ExtractGradient(R.reshape(-1)), float).reshape(3, 3), complex_step,
                               rtol=0, atol=4 * ROUNDING)


# --------------------------------------------------------------------------
# One source: everyone else imports it; the validation references do not
# --------------------------------------------------------------------------

def test_the_package_uses_these_functions():
    import data_io.ship_motion as ship_motion
    import diagrams.systems.multibody_twin as twin

    assert ship_motion.rotation_ship_to_inertial is K.bryant_rotation
    assert ship_motion.bryant_rate_matrix is K.bryant_rate_matrix
    assert ship_motion.bryant_rate_matrix_derivative is K.bryant_rate_matrix_derivative
    assert twin.bryant_rotation is K.bryant_rotation and twin.bryant_rate_matrix is K.bryant_rate_matrix


def test_the_validation_references_share_no_kinematics_code():
    import diagrams.studies.reference_models as reference_models
    import tests.kinematics_reference as kinematics_reference

    for module in (reference_models, kinematics_reference):
        imported = set()
        for node in ast.walk(ast.parse(inspect.getsource(module))):
            if isinstance(node, ast.ImportFrom):
                imported.add(node.module or "")
            elif isinstance(node, ast.Import):
                imported.update(alias.name for alias in node.names)
        assert "data_io.kinematics" not in imported, module.__name__


def test_the_module_does_not_import_pydrake():
    code = "import sys, data_io.kinematics; print(any(m.startswith('pydrake') for m in sys.modules))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "False"
