"""Compiled control laws and the kinematics they need (thesis chapters 4.5 and 5).

Scalar-generic numba kernels (float64 and complex128, see
`diagrams.systems.scalar_generic`), so nothing here may be non-analytic: angles are
``arctan(y / x)`` with x > 0 (the person upright, the deck's specific force
pointing up), never ``arctan2``.

Every kernel takes ``z = [q (n), v (n), ship_motion (12)]`` in the plants'
conventions (`diagrams.systems.kane_plant`) and writes ``out``.  The rotation
kinematics are the plant kernel's (`diagrams.systems.kane_kernel.state_kinematics`),
whose formulas are `data_io.kinematics`'.  Each law comes in two forms: the
kernel the controller systems call (``sensory_control``, ...), which computes
the state's rotations and allocates its work arrays, and the law itself
(``sensory_control_into``, ...), which reads the rotations the closed loop computed
once for the plant and the controller (`diagrams.systems.closed_loop_kernel`)
and writes into work arrays allocated once per run (`workspace`).
"""

from __future__ import annotations

import numba
import numpy as np

from data_io.kinematics import matrix_transpose_vector_entries, matrix_vector_entries
from diagrams.systems.kane_kernel import (TRANSLATIONAL_SPECIFIC_FORCE, entries, entries_at, kinematics_workspace,
                                          matmul3, product_entries, state_kinematics, store_entries_at)

#: The outputs of `sensory_control`, in order, with their sizes: the one list of them.  `person_angles`
#: writes the last four alone (`PERSON_ANGLES_LAYOUT`, from its output's start); the law writes them after
#: the moments.  Read the outputs by name: `sensory_output_slices`, `person_angle_slices`.
SENSORY_OUTPUT_LAYOUT = (
    ("control_moments", 12),  # N m, three per joint, child-link frames
    ("com_angles", 2),  # rad, CoM roll and pitch in frame 2 (eq. 5.23's e1, e2)
    ("acceleration_angles", 2),  # rad, the acceleration vector's roll and pitch in frame 2 (eqs. 5.15-5.16)
    ("com_angles_inertial", 2),  # rad, the CoM's from the inertial vertical, in the level frame (Appendix C)
    ("acceleration_angles_inertial", 2),  # rad, the acceleration vector's, likewise
)
#: The outputs of `person_angles` (8), in order: the sensory law's angles.
PERSON_ANGLES_LAYOUT = SENSORY_OUTPUT_LAYOUT[1:]


def _layout_slices(layout) -> dict[str, slice]:
    slices, at = {}, 0
    for name, size in layout:
        slices[name] = slice(at, at + size)
        at += size
    return slices


def sensory_output_slices() -> dict[str, slice]:
    """Where each quantity sits in `sensory_control`'s output (`SENSORY_OUTPUT_LAYOUT`)."""
    return _layout_slices(SENSORY_OUTPUT_LAYOUT)


def person_angle_slices() -> dict[str, slice]:
    """Where each angle pair sits in `person_angles`' output (`PERSON_ANGLES_LAYOUT`)."""
    return _layout_slices(PERSON_ANGLES_LAYOUT)


SENSORY_OUTPUTS = sum(size for _, size in SENSORY_OUTPUT_LAYOUT)  # 20
# Module-level ints: numba compiles them in as constants.  Where the law writes `person_angles`' outputs.
_ANGLES_AT = sensory_output_slices()["com_angles"].start  # 12
#: The seven controlled DOF of chapter 5 as indices into the 12 joint-moment slots.
CONTROLLED_SLOTS = (0, 1, 4, 6, 7, 9, 10)


@numba.njit(cache=True)
def workspace(z):
    """The laws' work arrays, of z's element type: R2k, w2, pc2 (`link_kinematics`),
    the deck's specific force f2 (3) and R02 (3, 3).

    Allocated once per run and passed to every evaluation: an allocation costs
    about 25 ns, as much as a law's arithmetic.
    """
    dt = z.dtype
    return np.empty((4, 3, 3), dt), np.empty((4, 3), dt), np.empty(3, dt), np.empty(3, dt), np.empty((3, 3), dt)


@numba.njit(cache=True)
def link_kinematics(kinematics, mass, com, qvec, R2k, w2, pc2):
    """Link attitudes, angular velocities relative to the ship and CoM, all in frame 2,
    from the state's rotations (`kane_kernel.state_kinematics`).

    R2k (4,3,3): link frames to frame 2; w2 (4,3): each link's angular
    velocity relative to the ship, frame 2 (eq. 5.24's rows); pc2 (3):
    whole-body CoM from the ankle, frame 2.  Indexed in full, without views
    (see `kane_kernel.entries_at`).
    """
    Rpk, joint_rates = kinematics[1], kinematics[3]
    mt = mass[0] + mass[1] + mass[2] + mass[3]
    J0 = J1 = J2 = 0.0  # joint j from the ankle
    p0 = p1 = p2 = 0.0
    w0 = w1 = w2_ = 0.0
    R = entries_at(Rpk, 0)
    for j in range(4):
        if j > 0:
            R = product_entries(R, entries_at(Rpk, j))
        store_entries_at(R, R2k, j)
        d0, d1, d2 = matrix_vector_entries(R, joint_rates[j, 0], joint_rates[j, 1], joint_rates[j, 2])
        w0, w1, w2_ = w0 + d0, w1 + d1, w2_ + d2
        w2[j, 0], w2[j, 1], w2[j, 2] = w0, w1, w2_
        r0, r1, r2 = matrix_vector_entries(R, com[j, 0], com[j, 1], com[j, 2])
        p0 += mass[j] * (J0 + r0) / mt
        p1 += mass[j] * (J1 + r1) / mt
        p2 += mass[j] * (J2 + r2) / mt
        r0, r1, r2 = matrix_vector_entries(R, qvec[j, 0], qvec[j, 1], qvec[j, 2])
        J0, J1, J2 = J0 + r0, J1 + r1, J2 + r2
    pc2[0], pc2[1], pc2[2] = p0, p1, p2


@numba.njit(cache=True, error_model="numpy")
def _level_angles(vec, R02, yaw, out, at):
    """Roll and pitch of `vec` (frame 2) from the inertial vertical, in the level
    frame turned by `yaw` (ship yaw plus standing direction) about Z."""
    x0, x1, x2 = matrix_vector_entries(entries(R02), vec[0], vec[1], vec[2])
    c, s = np.cos(yaw), np.sin(yaw)
    u = c * x0 + s * x1
    w = -s * x0 + c * x1
    out[at] = -np.arctan(w / x2)
    out[at + 1] = np.arctan(u / x2)


@numba.njit(cache=True, error_model="numpy")
def person_angles_into(z, n, mass, com, qvec, gravity, R12, direction, translational, inertial, kinematics, work,
                       out, at):
    """`person_angles` into out[at:at + 8] from the state's rotations (`kane_kernel.state_kinematics`),
    the first four only unless `inertial`; fills work's link arrays (`link_kinematics`, `workspace`)."""
    R2k, w2, pc2, f2, R02 = work
    R01 = kinematics[0]
    link_kinematics(kinematics, mass, com, qvec, R2k, w2, pc2)
    # deck specific force f = a_O - g in frame 2 (eqs. 5.15-5.16's a); g1 = R_10 (0, 0, -g)
    specific = translational == TRANSLATIONAL_SPECIFIC_FORCE
    f1_0 = z[2 * n + 9] - (0.0 if specific else -gravity * R01[2, 0])
    f1_1 = z[2 * n + 10] - (0.0 if specific else -gravity * R01[2, 1])
    f1_2 = z[2 * n + 11] - (0.0 if specific else -gravity * R01[2, 2])
    f2[0], f2[1], f2[2] = matrix_transpose_vector_entries(entries(R12), f1_0, f1_1, f1_2)
    out[at] = -np.arctan(pc2[1] / pc2[2])  # eq. 5.23, e1
    out[at + 1] = np.arctan(pc2[0] / pc2[2])  # e2
    out[at + 2] = -np.arctan(f2[1] / f2[2])  # eq. 5.15
    out[at + 3] = np.arctan(f2[0] / f2[2])  # eq. 5.16
    if inertial:
        matmul3(R01, R12, R02)
        yaw = z[2 * n + 2] + direction
        _level_angles(pc2, R02, yaw, out, at + 4)
        _level_angles(f2, R02, yaw, out, at + 6)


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
    kinematics = kinematics_workspace(z)
    state_kinematics(z, n, free, mode, kinematics)
    person_angles_into(z, n, mass, com, qvec, gravity, R12, direction, translational, True, kinematics,
                       workspace(z), out, 0)
    return out


@numba.njit(cache=True)
def person_angles_batch(Z, n, free, mode, mass, com, qvec, gravity, R12, direction, translational, OUT):
    kinematics, work = kinematics_workspace(Z), workspace(Z)
    for i in range(Z.shape[0]):
        state_kinematics(Z[i], n, free, mode, kinematics)
        person_angles_into(Z[i], n, mass, com, qvec, gravity, R12, direction, translational, True, kinematics,
                           work, OUT[i], 0)
    return OUT


@numba.njit(cache=True)
def sensory_control(z, n, free, mode, mass, com, qvec, gravity, R12, direction, translational,
                    gains, a, rate_factor, sensory_weight, absolute_rates, out):
    """The sensory-based controller of section 5.5 (eqs. 5.15-5.27).

    gains (7): k1 h1, k2 h1, k2 h2, k1 h3, k2 h3, k1 h4, k2 h4 (the
    per-output products of eq. 5.27).  sensory_weight: w of the ankle's error
    ``e = theta_CoM - w phi`` (a float; 0 the ship's vertical, 1 the acceleration
    vector: `diagrams.systems.controllers`).  out: 12 joint moments (child frames),
    then CoM angles (roll, pitch) in frame 2, acceleration-vector angles in
    frame 2 (eqs. 5.15-5.16), and both again from the inertial vertical.
    """
    kinematics = kinematics_workspace(z)
    state_kinematics(z, n, free, mode, kinematics)
    return sensory_control_into(z, n, mass, com, qvec, gravity, R12, direction, translational, gains, a,
                                rate_factor, sensory_weight, absolute_rates, True, kinematics, workspace(z), out)


@numba.njit(cache=True, inline="always")
def sensory_control_into(z, n, mass, com, qvec, gravity, R12, direction, translational, gains, a, rate_factor,
                         sensory_weight, absolute_rates, inertial, kinematics, work, out):
    """`sensory_control` from the state's rotations (`kane_kernel.state_kinematics`) into work arrays
    (`workspace`); ``inertial = False`` leaves the angles from the inertial vertical unwritten
    (the law does not read them).  Inlined where it is called: the closed loop's calls through
    `closed_loop_kernel._controller` cost a tenth of a derivative otherwise."""
    person_angles_into(z, n, mass, com, qvec, gravity, R12, direction, translational, inertial, kinematics, work,
                       out, _ANGLES_AT)
    w2 = work[1]
    com_roll, com_pitch = out[_ANGLES_AT], out[_ANGLES_AT + 1]  # com_angles
    acc_roll, acc_pitch = out[_ANGLES_AT + 2], out[_ANGLES_AT + 3]  # acceleration_angles
    # state angles of eq. 5.23 (all joint angles of the controlled pattern are in q), the CoM's from the
    # weighted vertical w phi (w = 1: phi exactly); w = 0 reads no acceleration angle, which is NaN without gravity
    if sensory_weight == 0.0:
        ref_roll, ref_pitch = 0.0 * com_roll, 0.0 * com_pitch
    else:
        ref_roll, ref_pitch = sensory_weight * acc_roll, sensory_weight * acc_pitch
    e = (com_roll - ref_roll, com_pitch - ref_pitch, z[2], z[3], z[4], z[5], z[6])
    # error rates, eqs. 5.24-5.25: links' angular velocity relative to the ship (frame 2), plus the ship's own
    # with absolute rates
    d = (w2[0, 0], w2[0, 1], w2[1, 1], w2[2, 0], w2[2, 1], w2[3, 0], w2[3, 1])
    if absolute_rates:
        ship_w0, ship_w1, _ = matrix_transpose_vector_entries(entries(R12), z[2 * n + 3], z[2 * n + 4],
                                                              z[2 * n + 5])
        d = (d[0] + ship_w0, d[1] + ship_w1, d[2] + ship_w1, d[3] + ship_w0, d[4] + ship_w1, d[5] + ship_w0,
             d[6] + ship_w1)
    for i in range(12):
        out[i] = 0.0
    for i in range(7):
        # open loop (eq. 5.26) on the CoM errors above the ankle (pitch for 2, 4, 6; roll for 3, 5),
        # closed loop (eq. 5.27)
        m_ol = 0.0 if i < 2 else -gains[i] * (e[1] if i % 2 == 0 else e[0])
        out[CONTROLLED_SLOTS[i]] = a[i] * (m_ol - gains[i] * e[i] - rate_factor * gains[i] * d[i])
    return out


@numba.njit(cache=True)
def psm3d_control(z, n, free, mode, mass, com, qvec, R12, gains, out):
    """PSM3D ankle controller, eqs. 4.69-4.71: M = -(k theta_tot + c theta_tot_dot).

    theta_tot from the end point of the first link in the inertial frame
    (eq. 4.70), rates from its inertial angular velocity (eq. 4.71).
    gains: (k_x, k_y, c_x, c_y).  out: 12 joint moments.
    """
    kinematics = kinematics_workspace(z)
    state_kinematics(z, n, free, mode, kinematics)
    return psm3d_control_into(z, n, mass, com, qvec, R12, gains, kinematics, workspace(z), out)


@numba.njit(cache=True)
def psm3d_control_into(z, n, mass, com, qvec, R12, gains, kinematics, work, out):
    """`psm3d_control` from the state's rotations (`kane_kernel.state_kinematics`) into work arrays
    (`workspace`)."""
    R2k, w2, pc2 = work[0], work[1], work[2]
    link_kinematics(kinematics, mass, com, qvec, R2k, w2, pc2)
    R02 = product_entries(entries(kinematics[0]), entries(R12))
    # the first link's end point, and its inertial angular velocity: the ship's in frame 2 plus its own
    p2 = matrix_vector_entries(entries_at(R2k, 0), qvec[0, 0], qvec[0, 1], qvec[0, 2])
    ws0, ws1, ws2 = matrix_transpose_vector_entries(entries(R12), z[2 * n + 3], z[2 * n + 4], z[2 * n + 5])
    p0 = matrix_vector_entries(R02, p2[0], p2[1], p2[2])
    w0 = matrix_vector_entries(R02, ws0 + w2[0, 0], ws1 + w2[0, 1], ws2 + w2[0, 2])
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
    kinematics = kinematics_workspace(z)
    state_kinematics(z, n, free, mode, kinematics)
    return spring_damper_control_into(z, free, stiffness, damping, kinematics, out)


@numba.njit(cache=True)
def spring_damper_control_into(z, free, stiffness, damping, kinematics, out):
    """`spring_damper_control` from the state's Bryant rates (`kane_kernel.state_kinematics`)."""
    thetadot = kinematics[2]
    k = 0
    for i in range(12):
        if free[i]:
            out[i] = -stiffness[i] * z[k] - damping[i] * thetadot[i // 3, i % 3]
            k += 1
        else:
            out[i] = 0.0
    return out


@numba.njit(cache=True)
def com_tilt_cosine(x, n, free, mode, mass, com, qvec):
    """cos of the CoM angle from the ship vertical (float, for fall monitoring)."""
    z = np.zeros(2 * n + 12)
    z[:2 * n] = x[:2 * n]
    kinematics = kinematics_workspace(z)
    state_kinematics(z, n, free, mode, kinematics)
    R2k, w2, pc2 = np.empty((4, 3, 3)), np.empty((4, 3)), np.empty(3)
    link_kinematics(kinematics, mass, com, qvec, R2k, w2, pc2)
    return pc2[2] / np.sqrt(pc2[0] ** 2 + pc2[1] ** 2 + pc2[2] ** 2)
