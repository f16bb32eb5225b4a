"""Compiled control laws and the kinematics they need (thesis chapters 4.5 and 5).

Scalar-generic numba kernels (float64 and complex128, see
`diagrams.systems.scalar_generic`), so nothing here may be non-analytic: angles are
``arctan(y / x)`` with x > 0 (the person upright, the deck's specific force
pointing up), never ``arctan2``.

Every kernel takes ``z = [q (n), v (n), ship_motion (12)]`` in the plants'
conventions (`diagrams.systems.kane_plant`) and writes ``out``.  The rotation
kinematics are the plant kernel's (`diagrams.systems.kane_kernel.bryant_matrix`,
`joint_kinematics`), whose formulas are `data_io.kinematics`'.
"""

from __future__ import annotations

import numba
import numpy as np

from diagrams.systems.kane_kernel import TRANSLATIONAL_SPECIFIC_FORCE, bryant_matrix, joint_kinematics, matmul3

# outputs of `sensory_control`
SENSORY_OUTPUTS = 12 + 2 + 2 + 2 + 2  # moments | com angles | accel angles | com angles inertial | accel inertial
#: The seven controlled DOF of chapter 5 as indices into the 12 joint-moment slots.
CONTROLLED_SLOTS = (0, 1, 4, 6, 7, 9, 10)


@numba.njit(cache=True)
def link_kinematics(z, n, free, mode, mass, com, qvec, R2k, w2, pc2, thetadot):
    """Link attitudes, angular velocities relative to the ship and CoM, all in frame 2.

    R2k (4,3,3): link frames to frame 2; w2 (4,3): each link's angular
    velocity relative to the ship, frame 2 (eq. 5.24's rows); pc2 (3):
    whole-body CoM from the ankle, frame 2; thetadot (12): Bryant rates of
    every joint angle (zero where locked).
    """
    dt = z.dtype
    q = z[0:n]
    v = z[n:2 * n]
    Rpk = np.empty((3, 3), dt)
    Rp = np.empty((3, 3), dt)
    for a in range(3):
        for b in range(3):
            Rp[a, b] = 1.0 if a == b else 0.0
    wp = np.zeros(3, dt)
    J = np.zeros(3, dt)
    mt = mass[0] + mass[1] + mass[2] + mass[3]
    for a in range(3):
        pc2[a] = 0.0
    off = 0
    theta = np.empty(3, dt)
    rates = np.empty(3, dt)
    for j in range(4):
        wr0, wr1, wr2, nj, _, _, _, _ = joint_kinematics(q, v, off, j, free, mode, theta, rates, Rpk)
        off += nj
        R = R2k[j]
        matmul3(Rp, Rpk, R)
        for a in range(3):
            thetadot[3 * j + a] = rates[a]
        for a in range(3):
            wp[a] = wp[a] + R[a, 0] * wr0 + R[a, 1] * wr1 + R[a, 2] * wr2
            w2[j, a] = wp[a]
        for a in range(3):
            rc = R[a, 0] * com[j, 0] + R[a, 1] * com[j, 1] + R[a, 2] * com[j, 2]
            pc2[a] += mass[j] * (J[a] + rc) / mt
        for a in range(3):
            J[a] = J[a] + R[a, 0] * qvec[j, 0] + R[a, 1] * qvec[j, 1] + R[a, 2] * qvec[j, 2]
        Rp[:, :] = R


@numba.njit(cache=True)
def _link_state(z, n, free, mode, mass, com, qvec):
    """`link_kinematics` into fresh arrays of z's element type: (R2k, w2, pc2, thetadot)."""
    dt = z.dtype
    R2k = np.empty((4, 3, 3), dt)
    w2 = np.empty((4, 3), dt)
    pc2 = np.empty(3, dt)
    thetadot = np.empty(12, dt)
    link_kinematics(z, n, free, mode, mass, com, qvec, R2k, w2, pc2, thetadot)
    return R2k, w2, pc2, thetadot


@numba.njit(cache=True)
def _specific_force_frame2(ship, gravity, R12, translational, f2, R02):
    """Deck specific force f = a_O - g in frame 2 (eqs. 5.15-5.16's a), and R_02."""
    dt = ship.dtype
    R01 = np.empty((3, 3), dt)
    bryant_matrix(ship[0], ship[1], ship[2], R01)
    f1 = np.empty(3, dt)
    for i in range(3):
        g1 = -gravity * R01[2, i]
        f1[i] = ship[9 + i] - (0.0 if translational == TRANSLATIONAL_SPECIFIC_FORCE else g1)
    for i in range(3):
        f2[i] = R12[0, i] * f1[0] + R12[1, i] * f1[1] + R12[2, i] * f1[2]
    matmul3(R01, R12, R02)


@numba.njit(cache=True, error_model="numpy")
def _level_angles(vec, R02, yaw, out, at):
    """Roll and pitch of `vec` (frame 2) from the inertial vertical, in the level
    frame turned by `yaw` (ship yaw plus standing direction) about Z."""
    x0 = R02[0, 0] * vec[0] + R02[0, 1] * vec[1] + R02[0, 2] * vec[2]
    x1 = R02[1, 0] * vec[0] + R02[1, 1] * vec[1] + R02[1, 2] * vec[2]
    x2 = R02[2, 0] * vec[0] + R02[2, 1] * vec[1] + R02[2, 2] * vec[2]
    c, s = np.cos(yaw), np.sin(yaw)
    u = c * x0 + s * x1
    w = -s * x0 + c * x1
    out[at] = -np.arctan(w / x2)
    out[at + 1] = np.arctan(u / x2)


@numba.njit(cache=True, error_model="numpy")
def _angles_and_link_rates(z, n, free, mode, mass, com, qvec, gravity, R12, direction, translational, angles):
    """Fills `angles` (8, see `person_angles`) and returns the links' angular
    velocities relative to the ship in frame 2 (4, 3)."""
    dt = z.dtype
    ship = z[2 * n:2 * n + 12]
    R2k, w2, pc2, thetadot = _link_state(z, n, free, mode, mass, com, qvec)
    f2 = np.empty(3, dt)
    R02 = np.empty((3, 3), dt)
    _specific_force_frame2(ship, gravity, R12, translational, f2, R02)
    angles[0] = -np.arctan(pc2[1] / pc2[2])  # eq. 5.23, e1
    angles[1] = np.arctan(pc2[0] / pc2[2])  # e2
    angles[2] = -np.arctan(f2[1] / f2[2])  # eq. 5.15
    angles[3] = np.arctan(f2[0] / f2[2])  # eq. 5.16
    yaw = ship[2] + direction
    _level_angles(pc2, R02, yaw, angles, 4)
    _level_angles(f2, R02, yaw, angles, 6)
    return w2


@numba.njit(cache=True, error_model="numpy")
def person_angles(z, n, free, mode, mass, com, qvec, gravity, R12, direction, translational, out):
    """CoM and acceleration-vector angles, in frame 2 and from the inertial vertical.

    Compiled with numpy's error model: a vanishing vertical component gives
    the limiting angle (+-pi/2) and a vanishing specific force (no apparent
    vertical, e.g. a gravity-free validation model at rest) gives NaN for the
    acceleration angles, rather than an exception.

    out (8): CoM roll, pitch in frame 2 (eq. 5.23's e1, e2); acceleration-vector
    roll, pitch in frame 2 (eqs. 5.15-5.16); the same two pairs from the
    inertial vertical, in the level frame turned by the ship's yaw plus the
    standing direction (Appendix C).
    """
    _angles_and_link_rates(z, n, free, mode, mass, com, qvec, gravity, R12, direction, translational, out)
    return out


@numba.njit(cache=True)
def person_angles_batch(Z, n, free, mode, mass, com, qvec, gravity, R12, direction, translational, OUT):
    for i in range(Z.shape[0]):
        person_angles(Z[i], n, free, mode, mass, com, qvec, gravity, R12, direction, translational, OUT[i])
    return OUT


@numba.njit(cache=True)
def sensory_control(z, n, free, mode, mass, com, qvec, gravity, R12, direction, translational,
                    gains, a, rate_factor, accel_reference, absolute_rates, out):
    """The sensory-based controller of section 5.5 (eqs. 5.15-5.27).

    gains (7): k1 h1, k2 h1, k2 h2, k1 h3, k2 h3, k1 h4, k2 h4 (the
    per-output products of eq. 5.27).  out: 12 joint moments (child frames),
    then CoM angles (roll, pitch) in frame 2, acceleration-vector angles in
    frame 2 (eqs. 5.15-5.16), and both again from the inertial vertical.
    """
    dt = z.dtype
    ship = z[2 * n:2 * n + 12]
    angles = out[12:20]
    w2 = _angles_and_link_rates(z, n, free, mode, mass, com, qvec, gravity, R12, direction, translational, angles)
    com_roll, com_pitch, acc_roll, acc_pitch = angles[0], angles[1], angles[2], angles[3]
    # state angles of eq. 5.23 (all joint angles of the controlled pattern are in q)
    q = z[0:n]
    e = np.empty(7, dt)
    e[0] = com_roll - (acc_roll if accel_reference else 0.0)
    e[1] = com_pitch - (acc_pitch if accel_reference else 0.0)
    for i in range(5):
        e[2 + i] = q[2 + i]
    # error rates, eqs. 5.24-5.25: links' angular velocity relative to the ship (frame 2)
    d = np.empty(7, dt)
    d[0], d[1], d[2] = w2[0, 0], w2[0, 1], w2[1, 1]
    d[3], d[4], d[5], d[6] = w2[2, 0], w2[2, 1], w2[3, 0], w2[3, 1]
    if absolute_rates:
        for i in range(7):
            axis = 0 if (i == 0 or i == 3 or i == 5) else 1
            d[i] += R12[0, axis] * ship[3] + R12[1, axis] * ship[4] + R12[2, axis] * ship[5]
    # open loop (eq. 5.26) on the CoM errors, closed loop (eq. 5.27)
    m_ol = np.zeros(7, dt)
    m_ol[2] = -gains[2] * e[1]
    m_ol[3] = -gains[3] * e[0]
    m_ol[4] = -gains[4] * e[1]
    m_ol[5] = -gains[5] * e[0]
    m_ol[6] = -gains[6] * e[1]
    for i in range(12):
        out[i] = 0.0
    slots = (0, 1, 4, 6, 7, 9, 10)
    for i in range(7):
        out[slots[i]] = a[i] * (m_ol[i] - gains[i] * e[i] - rate_factor * gains[i] * d[i])
    return out


@numba.njit(cache=True)
def psm3d_control(z, n, free, mode, mass, com, qvec, R12, gains, out):
    """PSM3D ankle controller, eqs. 4.69-4.71: M = -(k theta_tot + c theta_tot_dot).

    theta_tot from the end point of the first link in the inertial frame
    (eq. 4.70), rates from its inertial angular velocity (eq. 4.71).
    gains: (k_x, k_y, c_x, c_y).  out: 12 joint moments.
    """
    dt = z.dtype
    ship = z[2 * n:2 * n + 12]
    R2k, w2, pc2, thetadot = _link_state(z, n, free, mode, mass, com, qvec)
    R01 = np.empty((3, 3), dt)
    bryant_matrix(ship[0], ship[1], ship[2], R01)
    R02 = np.empty((3, 3), dt)
    matmul3(R01, R12, R02)
    p2 = np.empty(3, dt)
    w_abs2 = np.empty(3, dt)
    for a in range(3):
        p2[a] = R2k[0, a, 0] * qvec[0, 0] + R2k[0, a, 1] * qvec[0, 1] + R2k[0, a, 2] * qvec[0, 2]
        # ship angular velocity in frame 2 plus the link's relative one
        w_abs2[a] = R12[0, a] * ship[3] + R12[1, a] * ship[4] + R12[2, a] * ship[5] + w2[0, a]
    p0 = np.empty(3, dt)
    w0 = np.empty(3, dt)
    for a in range(3):
        p0[a] = R02[a, 0] * p2[0] + R02[a, 1] * p2[1] + R02[a, 2] * p2[2]
        w0[a] = R02[a, 0] * w_abs2[0] + R02[a, 1] * w_abs2[1] + R02[a, 2] * w_abs2[2]
    theta_x = -np.arctan(p0[1] / p0[2])
    theta_y = np.arctan(p0[0] / p0[2])
    for i in range(12):
        out[i] = 0.0
    out[0] = -(gains[0] * theta_x + gains[2] * w0[0])
    out[1] = -(gains[1] * theta_y + gains[3] * w0[1])
    return out


@numba.njit(cache=True)
def spring_damper_control(z, n, free, mode, mass, com, qvec, stiffness, damping, out):
    """Joint springs and dampers on the Bryant angles: tau_a = -k_a theta_a - c_a theta_a_dot,
    about the child-frame axis a of each free angle (Table 4.5 for the planar case)."""
    R2k, w2, pc2, thetadot = _link_state(z, n, free, mode, mass, com, qvec)
    k = 0
    for i in range(12):
        if free[i]:
            out[i] = -stiffness[i] * z[k] - damping[i] * thetadot[i]
            k += 1
        else:
            out[i] = 0.0
    return out


@numba.njit(cache=True)
def com_tilt_cosine(x, n, free, mode, mass, com, qvec):
    """cos of the CoM angle from the ship vertical (float, for fall monitoring)."""
    z = np.zeros(2 * n + 12)
    z[:2 * n] = x[:2 * n]
    R2k = np.empty((4, 3, 3))
    w2 = np.empty((4, 3))
    pc2 = np.empty(3)
    thetadot = np.empty(12)
    link_kinematics(z, n, free, mode, mass, com, qvec, R2k, w2, pc2, thetadot)
    return pc2[2] / np.sqrt(pc2[0] ** 2 + pc2[1] ** 2 + pc2[2] ** 2)
