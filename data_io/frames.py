"""The frames of a person on a deck, the deck's reaction and gravity: each formula written once.

Every module that turns a vector into the person's frame, moves an
acceleration to another point of the ship, finds where the deck's reaction
acts or needs the thesis' gravity imports it from here.  This is the lowest
layer (numpy and numba only; `data_io.kinematics` for the cross product), so
`data_io`, `diagrams` and `sysid` may all use it.  The validation references
(`diagrams.studies.reference_models`, `tests/kinematics_reference.py`) write
the same formulas again on purpose, so that the checks share no code with
what they check.

Frames (the symbol table is `diagrams.parameters`', thesis section 4.3)
-----------------------------------------------------------------------
- W (thesis 0): inertial, Z up; gravity is ``g_W = (0, 0, -GRAVITY)``.
- S (thesis 1): the ship, body-fixed, origin at the deck point O; X to the
  bow, Y to port, Z up (the deck normal).
- P (thesis 2): the person, fixed to the ship, origin O, turned from S by the
  standing ``direction`` about +Z (0 faces the bow, pi/2 faces port).

``R_SP = Rz(direction)`` maps column vectors expressed in P to S,
``v_S = R_SP v_P`` (the thesis' R^{12} for row vectors, eq. 4.5; its
transpose ``R_PS``, thesis R^{21}, maps back).  Arrays of N vectors are rows,
so ``v_P = v_S @ R_SP`` and ``v_S = v_P @ R_SP.T``: `ship_to_person`,
`person_to_ship`.

The formulas
------------
- `GRAVITY`: g = 9.807 m/s^2, the thesis' list of symbols and eq. (4.45).
- `rotation_about_z`, `person_rotation`: ``Rz(angle)``, ``R_SP``.
- `point_acceleration`: the inertial acceleration of a point Q of (or moving
  on) a rigid body from that of its point O (Kane's "two points fixed on a
  rigid body" and "one point moving on a rigid body")::

      a_WQ = a_WO + alpha x r + w x (w x r) [+ 2 w x v_rel + a_rel]

  with ``r = p_OQ``, ``w = w_WS``, ``alpha = d/dt w_WS`` and, for a moving
  point, its velocity and acceleration relative to the body.  All vectors in
  one frame; in S, as the ship motion is given (``w_WS_S``, ``alpha`` the
  derivative of ``w_WS_S``, equal to the inertial one expressed in S, see
  `data_io.ship_motion`).  The same relation holds for the specific force
  ``a - g`` (gravity is uniform), so it moves an accelerometer's reading too.
- `centre_of_force`: where the line of action of the deck's reaction meets
  a plane of the deck (the centre of force, CoF; the centre of pressure when
  only the deck pushes).  For the force F of the deck on the person and its
  moment M about a point A, both in a frame whose Z is the deck normal (S or
  P), the reaction acting at ``p = (x, y, d)`` from A with a free moment m_z
  about the normal gives ``M = p x F + m_z e_z``, so::

      x = -(M_y - d F_x) / F_z        y = (M_x + d F_y) / F_z

  ``d`` (``plane_height``) is the plane's height above A along Z: 0 for the
  plane through the ankle joint, ``-h_a`` for the sole ``h_a`` below the
  ankle (eqs. of `diagrams.studies.operability`), ``deck_height - A_z`` for a
  deck at a known height.  Positive F_z is the deck pushing up; where
  ``F_z <= 0`` the feet have left the deck and there is no CoF (the formula
  then returns inf or a point on the wrong side; callers refuse or mask it).
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

from data_io.kinematics import cross_entries

__all__ = [
    "GRAVITY",
    "centre_of_force",
    "person_rotation",
    "person_to_ship",
    "point_acceleration",
    "point_acceleration_entries",
    "rotation_about_z",
    "ship_to_person",
]

#: g, m/s^2: the thesis' gravity (list of symbols, eq. 4.45), acting along inertial -Z.  The one
#: value of the package: the plants, the ship-motion data, the instruments and the studies import it.
GRAVITY = 9.807


# ---------------------------------------------------------------------------
# The person's frame P
# ---------------------------------------------------------------------------


def rotation_about_z(angle) -> np.ndarray:
    """``Rz(angle)`` (..., 3, 3) for angles (...) in rad: turns column vectors by ``angle`` about +Z.

    ``[[c, -s, 0], [s, c, 0], [0, 0, 1]]`` with ``c = cos(angle)``, ``s = sin(angle)``: for a frame K
    turned from J by ``angle`` about their common Z, ``R_JK = Rz(angle)`` maps K-expressed vectors to J.
    """
    angle = np.asarray(angle, dtype=float)
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros(angle.shape + (3, 3))
    out[..., 0, 0], out[..., 0, 1] = c, -s
    out[..., 1, 0], out[..., 1, 1] = s, c
    out[..., 2, 2] = 1.0
    return out


def person_rotation(direction) -> np.ndarray:
    """``R_SP`` (3, 3), or (..., 3, 3) for an array of directions: the person frame P in the ship frame S.

    P is turned from S by the standing ``direction`` (rad) about +Z, so ``v_S = R_SP v_P``; its columns
    are the person's front, left and up in S.  The transpose ``R_PS`` is the thesis' R^{21}.
    """
    return rotation_about_z(direction)


def ship_to_person(vectors_S, direction) -> np.ndarray:
    """Vectors (..., 3) expressed in S, as rows, re-expressed in P: ``v_P = R_PS v_S`` (``v_S @ R_SP``)."""
    return np.asarray(vectors_S, dtype=float) @ person_rotation(direction)


def person_to_ship(vectors_P, direction) -> np.ndarray:
    """Vectors (..., 3) expressed in P, as rows, re-expressed in S: ``v_S = R_SP v_P`` (``v_P @ R_SP.T``)."""
    return np.asarray(vectors_P, dtype=float) @ person_rotation(direction).T


# ---------------------------------------------------------------------------
# Points of the ship
# ---------------------------------------------------------------------------


@register_jitable(inline="always")
def point_acceleration_entries(a0, a1, a2, alpha0, alpha1, alpha2, w0, w1, w2, r0, r1, r2):
    """``a_WQ = a_WO + alpha x r + w x (w x r)`` (module docstring) on scalars, 3 entries.

    Arithmetic only, like `data_io.kinematics`' ``*_entries``: floats, complex numbers, numpy arrays
    (elementwise) and AutoDiffXd; registered with numba, so compiled kernels may call it too.
    """
    t0, t1, t2 = cross_entries(alpha0, alpha1, alpha2, r0, r1, r2)
    n0, n1, n2 = cross_entries(w0, w1, w2, *cross_entries(w0, w1, w2, r0, r1, r2))
    return a0 + t0 + n0, a1 + t1 + n1, a2 + t2 + n2


def point_acceleration(acceleration, angular_acceleration, angular_velocity, offset, *,
                       relative_velocity=None, relative_acceleration=None) -> np.ndarray:
    """The acceleration of a point Q from that of a point O of a rigid body, (..., 3) (module docstring).

    ``a_WQ = a_WO + alpha x r + w x (w x r) + 2 w x v_rel + a_rel``, every argument (..., 3) and
    broadcastable, all in one frame (the ship's S for ship motion): ``acceleration`` a_WO, m/s^2 (or the
    specific force at O: the result is then Q's); ``angular_acceleration`` alpha, rad/s^2;
    ``angular_velocity`` w, rad/s; ``offset`` r = p_OQ, m.  For a point moving on the body,
    ``relative_velocity`` (m/s) and ``relative_acceleration`` (m/s^2) are its motion relative to the
    body (Coriolis and relative terms); default: Q fixed on the body.
    """
    a, alpha = np.asarray(acceleration), np.asarray(angular_acceleration)
    w, r = np.asarray(angular_velocity), np.asarray(offset)
    out = a + np.cross(alpha, r) + np.cross(w, np.cross(w, r))
    if relative_velocity is not None:
        out = out + 2.0 * np.cross(w, np.asarray(relative_velocity))
    if relative_acceleration is not None:
        out = out + np.asarray(relative_acceleration)
    return out


# ---------------------------------------------------------------------------
# The deck's reaction
# ---------------------------------------------------------------------------


def centre_of_force(force, moment, *, plane_height=0.0) -> np.ndarray:
    """(..., 2) m: the centre of force (x, y) of the deck's reaction on a plane, from the moment's point A.

    ``x = -(M_y - d F_x) / F_z``, ``y = (M_x + d F_y) / F_z`` (module docstring), with ``force`` F (N)
    of the deck on the person and ``moment`` M (N m) about A, (..., 3) each, in one frame whose Z is the
    deck normal (S or P; the result is in that frame's X, Y), and ``plane_height`` d (m, scalar or
    broadcastable to (...)) the plane's height above A along Z (``-ankle_height`` for the sole below the
    ankle).  No check of ``F_z > 0``: callers refuse or mask samples where the feet have left the deck.
    """
    F = np.asarray(force, dtype=float)
    M = np.asarray(moment, dtype=float)
    d = np.asarray(plane_height, dtype=float)
    x = -(M[..., 1] - d * F[..., 0]) / F[..., 2]
    y = (M[..., 0] + d * F[..., 1]) / F[..., 2]
    return np.stack((x, y), axis=-1)
