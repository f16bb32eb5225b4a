"""Bryant-angle rotation kinematics, written once (thesis eqs. 4.1-4.4 and 4.60).

This is the one place the package writes the rotation matrix of three Bryant
angles, the matrix E that maps their rates to angular velocity, its inverse T,
the time derivative of E and the cross product.  The plant's compiled kernel
(`diagrams.systems.kane_kernel`), the controllers' kernels, the MultibodyPlant
twin, the ship-motion source and the ship-motion data (`data_io.ship_motion`)
all import them from here.  The validation references
(`diagrams.studies.reference_models`, `tests/kinematics_reference.py`) write
them again on purpose, from the elementary rotations, so that the checks share
no code with what they check.  The person's frame (``R_SP``), the acceleration
of a point of the ship, the deck reaction's centre of force and gravity are in
`data_io.frames`, built on these.

Conventions
-----------
Frames as in `diagrams.parameters` (thesis section 4.3): 0 inertial (Z up),
1 = S the ship (X bow, Y port, Z up), 2 = P the person, 3..6 the links.  A
frame K is turned from its parent J by the Bryant angles
theta = (theta_1, theta_2, theta_3), about X, then the new Y', then Z''.

- ``R_JK = Rx(theta_1) Ry(theta_2) Rz(theta_3)`` (eqs. 4.1-4.4) maps column
  vectors expressed in K to J: ``v_J = R_JK v_K``.  The thesis writes the same
  matrix for row vectors, ``v_K = v_J R^{JK}`` (eq. 4.5); the entries are
  identical.  For the ship, ``R_0S`` (thesis R^{10}).
- ``w_JK_K = E(theta) theta_dot``: the angular velocity of K relative to J,
  expressed in K, from the Bryant rates, with::

      E = [[ c2 c3, s3, 0],
           [-c2 s3, c3, 0],
           [ s2,     0, 1]]      (c2 = cos(theta_2), s3 = sin(theta_3), ...)

  and ``theta_dot = T(theta) w_JK_K`` with ``T = E^-1``, the thesis' eq. 4.60
  (singular at ``theta_2 = +-pi/2``, gimbal lock).  E depends on the pitch and
  yaw only.
- ``d/dt w_JK_K = E theta_ddot + Edot theta_dot``, ``Edot = dE/dt`` along the
  motion (it needs the pitch and yaw rates only).  For the ship this is also
  the inertial angular acceleration in S (the two differ by ``w x w = 0``).

Three forms of the same functions
---------------------------------
- The formulas, ``*_entries``: plain Python functions of scalars that return
  tuples (a 3x3 matrix as 9 entries, row-major; a vector as 3).  Arithmetic
  only, no branches and nothing non-analytic, so one source serves floats,
  complex numbers (complex-step derivatives), numpy arrays (elementwise: every
  argument an array of one shape; a structural 0 or 1 of the matrix is a
  Python float that broadcasts) and pydrake ``AutoDiffXd`` scalars.
- The compiled form: each ``*_entries`` function is also registered with numba
  (``register_jitable``, inlined where it is called), so compiled kernels call
  the very same function object; it compiles for float64 and complex128.
  numba's on-disk cache of a kernel is keyed on the kernel's own file only:
  after editing this module (or a kernel that another kernel inlines),
  remove the numba cache files (``__pycache__/*.nbi``, ``*.nbc``) of the
  kernel modules so that they recompile.
- The vectorised numpy wrappers (`bryant_rotation`, `bryant_rate_matrix`,
  `bryant_rate_matrix_derivative`, `cross`): arrays of shape (..., 3) to
  (..., 3, 3) (or (..., 3) for the cross product), any leading shape, float,
  complex or object (AutoDiffXd) entries, built from the same functions.
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

__all__ = [
    "bryant_entries",
    "bryant_rate_matrix",
    "bryant_rate_matrix_derivative",
    "bryant_rotation",
    "cross",
    "cross_entries",
    "inverse_rate_matrix_entries",
    "matrix_transpose_vector_entries",
    "matrix_vector_entries",
    "rate_matrix_derivative_entries",
    "rate_matrix_entries",
]

_compiled_too = register_jitable(inline="always")


# ---------------------------------------------------------------------------
# The formulas, on scalars (or elementwise on arrays)
# ---------------------------------------------------------------------------


@_compiled_too
def bryant_entries(c1, s1, c2, s2, c3, s3):
    """``R_JK = Rx(theta_1) Ry(theta_2) Rz(theta_3)`` (eqs. 4.1-4.4), 9 entries row-major.

    From the cosines and sines of the three angles; maps K-expressed column
    vectors to J.
    """
    return (c2 * c3, -c2 * s3, s2,
            c1 * s3 + s1 * s2 * c3, c1 * c3 - s1 * s2 * s3, -s1 * c2,
            s1 * s3 - c1 * s2 * c3, s1 * c3 + c1 * s2 * s3, c1 * c2)  # fmt: skip


@_compiled_too
def rate_matrix_entries(c2, s2, c3, s3):
    """``E(theta)``, ``w_JK_K = E theta_dot`` (the inverse of eq. 4.60), 9 entries row-major.

    Its columns are the axes, in K, about which the three Bryant rates turn K.
    """
    return (c2 * c3, s3, 0.0,
            -c2 * s3, c3, 0.0,
            s2, 0.0, 1.0)  # fmt: skip


@_compiled_too
def inverse_rate_matrix_entries(c2, s2, c3, s3):
    """``T(theta) = E^-1``, ``theta_dot = T w_JK_K`` (eq. 4.60), 9 entries row-major."""
    return (c3 / c2, -s3 / c2, 0.0,
            s3, c3, 0.0,
            -s2 * c3 / c2, s2 * s3 / c2, 1.0)  # fmt: skip


@_compiled_too
def rate_matrix_derivative_entries(c2, s2, c3, s3, pitch_rate, yaw_rate):
    """``Edot = dE/dt`` for the rates of theta_2 and theta_3, 9 entries row-major.

    ``d/dt w_JK_K = E theta_ddot + Edot theta_dot``.
    """
    d2, d3 = pitch_rate, yaw_rate
    return (-s2 * c3 * d2 - c2 * s3 * d3, c3 * d3, 0.0,
            s2 * s3 * d2 - c2 * c3 * d3, -s3 * d3, 0.0,
            c2 * d2, 0.0, 0.0)  # fmt: skip


@_compiled_too
def cross_entries(a0, a1, a2, b0, b1, b2):
    """``a x b``, 3 entries."""
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@_compiled_too
def matrix_vector_entries(m, x0, x1, x2):
    """``M x`` for a 3x3 matrix given as 9 entries row-major, 3 entries."""
    return (m[0] * x0 + m[1] * x1 + m[2] * x2,
            m[3] * x0 + m[4] * x1 + m[5] * x2,
            m[6] * x0 + m[7] * x1 + m[8] * x2)  # fmt: skip


@_compiled_too
def matrix_transpose_vector_entries(m, x0, x1, x2):
    """``M^T x`` for a 3x3 matrix given as 9 entries row-major, 3 entries."""
    return (m[0] * x0 + m[3] * x1 + m[6] * x2,
            m[1] * x0 + m[4] * x1 + m[7] * x2,
            m[2] * x0 + m[5] * x1 + m[8] * x2)  # fmt: skip


# ---------------------------------------------------------------------------
# Vectorised numpy wrappers, (..., 3) -> (..., 3, 3)
# ---------------------------------------------------------------------------


def _as_angles(angles) -> np.ndarray:
    angles = np.asarray(angles)
    if angles.shape[-1:] != (3,):
        raise ValueError(f"Bryant angles need a last axis of 3, got shape {angles.shape}")
    return angles.astype(np.result_type(angles.dtype, float), copy=False)


def _matrices(entries, leading_shape, dtype) -> np.ndarray:
    """(..., 3, 3) from 9 entries (arrays of the leading shape, or numbers)."""
    out = np.empty(leading_shape + (9,), dtype)
    for k, entry in enumerate(entries):
        out[..., k] = entry
    return out.reshape(leading_shape + (3, 3))


def bryant_rotation(angles) -> np.ndarray:
    """``R_JK = Rx Ry Rz`` (eqs. 4.1-4.4) of Bryant angles (..., 3), rad: shape (..., 3, 3).

    ``R_JK @ v_K`` is v expressed in J (for the ship: ``R_0S``).
    """
    angles = _as_angles(angles)
    c, s = np.cos(angles), np.sin(angles)
    entries = bryant_entries(c[..., 0], s[..., 0], c[..., 1], s[..., 1], c[..., 2], s[..., 2])
    return _matrices(entries, angles.shape[:-1], angles.dtype)


def bryant_rate_matrix(angles) -> np.ndarray:
    """``E(theta)`` with ``w_JK_K = E theta_dot``, shape (..., 3, 3); its inverse is T of eq. (4.60)."""
    angles = _as_angles(angles)
    c, s = np.cos(angles[..., 1:]), np.sin(angles[..., 1:])
    entries = rate_matrix_entries(c[..., 0], s[..., 0], c[..., 1], s[..., 1])
    return _matrices(entries, angles.shape[:-1], angles.dtype)


def bryant_rate_matrix_derivative(angles, angle_rates) -> np.ndarray:
    """``dE/dt`` for angles and their rates (..., 3), so ``alpha = E theta_ddot + Edot theta_dot``."""
    angles = _as_angles(angles)
    rates = np.asarray(angle_rates)
    c, s = np.cos(angles[..., 1:]), np.sin(angles[..., 1:])
    entries = rate_matrix_derivative_entries(c[..., 0], s[..., 0], c[..., 1], s[..., 1],
                                             rates[..., 1], rates[..., 2])
    shape = np.broadcast_shapes(angles.shape, rates.shape)[:-1]
    return _matrices(entries, shape, np.result_type(angles.dtype, rates.dtype))


def cross(a, b) -> np.ndarray:
    """``a x b`` over the last axis (3) of broadcastable arrays (float, complex or AutoDiffXd)."""
    a, b = np.asarray(a), np.asarray(b)
    entries = cross_entries(a[..., 0], a[..., 1], a[..., 2], b[..., 0], b[..., 1], b[..., 2])
    return np.stack(np.broadcast_arrays(*entries), axis=-1)
