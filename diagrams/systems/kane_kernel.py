"""Compiled matrix-Kane kernel of the ship-deck four-link pendulum.

This module holds the arithmetic of `diagrams.systems.kane_plant`; read the plant's
docstring for frames, coordinates, speeds and ports.  It is written once,
scalar-generic over the element type of its input array, and compiled by
numba for two element types:

- ``float64``: the plant's float evaluation;
- ``complex128``: complex-step forward derivatives (f(z + i h dz) has
  imaginary part h J dz to O(h^3), with no subtractive cancellation, so the
  derivative is exact to rounding).  The plant's AutoDiffXd instantiation
  uses them for the chain rule, which is why nothing here may be
  non-analytic (no abs, no comparisons on values, no pivoting: the mass
  matrix is symmetric positive definite and is factored by Cholesky without
  conjugation).

Every vector is expressed in the ship frame 1; velocities and positions of
points are relative to the deck point O (translational ship velocity drops
out of the dynamics: only O's acceleration enters).

The rotation kinematics (Bryant matrices, E and T of eq. 4.60, Edot, the
cross product) are `data_io.kinematics`'s, compiled in; this module adds the
kernel-side helpers `bryant_matrix`, `matmul3` and `joint_kinematics` that the
controllers' kernels share.

Layout of ``z``: ``[q (n), v (n), ship_motion (12), control_moments (12)]``.
Layout of the output, written once in `OUTPUT_LAYOUT` (`output_slices` and the
kernel's write offsets both come from it)::

    qdot (n) | vdot (n) | reaction force F (3) | ankle moment M_O (3)
    | CoM position in frame 2 (3) | joint constraint moments (12)
    | joint transmitted moments (12) | link angular accelerations (12)
    | energy (1) | linear momentum relative to O (3) | mass matrix A4 (n*n, row-major)
    | generalized active forces f (n) | generalized bias forces (n)

The last three split eq. 4.50's right side: ``A4 vdot = f + b`` with ``f`` the
gravity and control moments (eqs. 4.43, 4.45-4.47) and ``b`` everything else:
minus the velocity terms (eqs. 4.41-4.42) and minus the ship-acceleration
terms A3 ydot1.
"""

from __future__ import annotations

import numba
import numpy as np
from numba.extending import register_jitable

from data_io.kinematics import (bryant_entries, cross_entries, inverse_rate_matrix_entries, matrix_vector_entries,
                                rate_matrix_derivative_entries, rate_matrix_entries)

MODE_FREE = 0  # all three angles free: speeds are body-fixed relative angular velocity (thesis)
MODE_PARTIAL = 1  # one or two angles free: speeds are their Bryant rates
MODE_LOCKED = 2  # no free angle

TRANSLATIONAL_ACCELERATION = 0
TRANSLATIONAL_SPECIFIC_FORCE = 1

#: The kernel's outputs, in order: the one list of them.  Each size is
#: ``per_nn * n * n + per_n * n + fixed`` for n free DOF.
OUTPUT_LAYOUT = (
    # name, per_nn, per_n, fixed
    ("qdot", 0, 1, 0),
    ("vdot", 0, 1, 0),
    ("reaction_force", 0, 0, 3),
    ("ankle_moment", 0, 0, 3),
    ("com_position", 0, 0, 3),
    ("joint_constraint_moments", 0, 0, 12),
    ("joint_moments", 0, 0, 12),
    ("link_angular_accelerations", 0, 0, 12),
    ("energy", 0, 0, 1),
    ("momentum", 0, 0, 3),
    ("mass_matrix", 1, 0, 0),  # A4, row-major
    ("active_forces", 0, 1, 0),
    ("bias_forces", 0, 1, 0),
)


def _layout_starts():
    """Start of every output, and the total, as (per_nn, per_n, fixed) coefficients."""
    starts, at = {}, (0, 0, 0)
    for name, *size in OUTPUT_LAYOUT:
        starts[name] = at
        at = tuple(a + b for a, b in zip(at, size))
    return starts, at


_STARTS, _TOTAL = _layout_starts()
# Module-level tuples of ints: numba compiles them in as constants.
_QDOT = _STARTS["qdot"]
_VDOT = _STARTS["vdot"]
_REACTION_FORCE = _STARTS["reaction_force"]
_ANKLE_MOMENT = _STARTS["ankle_moment"]
_COM_POSITION = _STARTS["com_position"]
_JOINT_CONSTRAINT_MOMENTS = _STARTS["joint_constraint_moments"]
_JOINT_MOMENTS = _STARTS["joint_moments"]
_LINK_ANGULAR_ACCELERATIONS = _STARTS["link_angular_accelerations"]
_ENERGY = _STARTS["energy"]
_MOMENTUM = _STARTS["momentum"]
_MASS_MATRIX = _STARTS["mass_matrix"]
_ACTIVE_FORCES = _STARTS["active_forces"]
_BIAS_FORCES = _STARTS["bias_forces"]


@register_jitable(inline="always")
def _start(start, n):
    """Index of an output's first entry from its (per_nn, per_n, fixed) start."""
    return start[0] * n * n + start[1] * n + start[2]


@register_jitable
def num_outputs(n):
    """Length of the kernel's output for n free DOF (also callable from compiled code)."""
    return _start(_TOTAL, n)


def output_slices(n: int) -> dict[str, slice]:
    """Where each quantity sits in the kernel's output for n free DOF (`OUTPUT_LAYOUT`)."""
    slices = {}
    for name, per_nn, per_n, fixed in OUTPUT_LAYOUT:
        start = _start(_STARTS[name], n)
        slices[name] = slice(start, start + per_nn * n * n + per_n * n + fixed)
    return slices


@numba.njit(cache=True)
def bryant_matrix(t1, t2, t3, R):
    """Fills R = Rx(t1) Ry(t2) Rz(t3) (eqs. 4.1-4.4, column-vector form; `data_io.kinematics`)."""
    (R[0, 0], R[0, 1], R[0, 2], R[1, 0], R[1, 1], R[1, 2], R[2, 0], R[2, 1], R[2, 2]) = bryant_entries(
        np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2), np.cos(t3), np.sin(t3))


@numba.njit(cache=True)
def matmul3(A, B, C):
    """Fills C = A B for 3x3 arrays."""
    for i in range(3):
        for j in range(3):
            C[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]


@numba.njit(cache=True)
def joint_kinematics(q, v, off, j, free, mode, theta, thetadot, Rpk):
    """One joint's angles and rates from the state (eqs. 4.58-4.60).

    Fills theta (its three Bryant angles, zero where locked), thetadot (their
    rates) and Rpk (child to parent, eqs. 4.1-4.4).  Returns the relative
    angular velocity in the child frame, the joint's number of speeds, and
    cos/sin of its pitch and yaw: (wr0, wr1, wr2, nj, c2, s2, c3, s3).
    """
    nj = 0
    for a in range(3):
        if free[3 * j + a]:
            theta[a] = q[off + nj]
            nj += 1
        else:
            theta[a] = 0.0
    c1, s1 = np.cos(theta[0]), np.sin(theta[0])
    c2, s2 = np.cos(theta[1]), np.sin(theta[1])
    c3, s3 = np.cos(theta[2]), np.sin(theta[2])
    (Rpk[0, 0], Rpk[0, 1], Rpk[0, 2], Rpk[1, 0], Rpk[1, 1], Rpk[1, 2],
     Rpk[2, 0], Rpk[2, 1], Rpk[2, 2]) = bryant_entries(c1, s1, c2, s2, c3, s3)
    if mode[j] == MODE_FREE:
        # the thesis' speeds; eq. 4.60: Bryant rates from body-fixed relative angular velocity
        wr0, wr1, wr2 = v[off], v[off + 1], v[off + 2]
        thetadot[0], thetadot[1], thetadot[2] = matrix_vector_entries(
            inverse_rate_matrix_entries(c2, s2, c3, s3), wr0, wr1, wr2)
    else:
        # the free angles' rates; omega_rel = E(theta) theta_dot (inverse of eq. 4.60)
        k = 0
        for a in range(3):
            if free[3 * j + a]:
                thetadot[a] = v[off + k]
                k += 1
            else:
                thetadot[a] = 0.0
        wr0, wr1, wr2 = matrix_vector_entries(rate_matrix_entries(c2, s2, c3, s3),
                                              thetadot[0], thetadot[1], thetadot[2])
    return wr0, wr1, wr2, nj, c2, s2, c3, s3


@numba.njit(cache=True)
def evaluate(z, n, mass, com, qvec, inertia, gravity, R12, free, mode, translational,
             prescribed, vdot_given, out):
    """Evaluate the pendulum for one state; see the module docstring for layouts.

    `prescribed` = 1 skips the solve and uses `vdot_given` (inverse dynamics,
    eq. 4.55); otherwise vdot solves A4 vdot = d2 - A3 ydot1 (eq. 4.50).
    """
    dt = z.dtype
    q = z[0:n]
    v = z[n:2 * n]
    ship = z[2 * n:2 * n + 12]
    tau = z[2 * n + 12:2 * n + 24]
    # where each output starts (OUTPUT_LAYOUT)
    qdot_at, vdot_at = _start(_QDOT, n), _start(_VDOT, n)
    reaction_force_at, ankle_moment_at = _start(_REACTION_FORCE, n), _start(_ANKLE_MOMENT, n)
    com_position_at = _start(_COM_POSITION, n)
    constraint_moments_at, joint_moments_at = _start(_JOINT_CONSTRAINT_MOMENTS, n), _start(_JOINT_MOMENTS, n)
    link_accelerations_at = _start(_LINK_ANGULAR_ACCELERATIONS, n)
    energy_at, momentum_at = _start(_ENERGY, n), _start(_MOMENTUM, n)
    mass_matrix_at, active_forces_at, bias_forces_at = (_start(_MASS_MATRIX, n), _start(_ACTIVE_FORCES, n),
                                                        _start(_BIAS_FORCES, n))

    # ---- ship: attitude, gravity and O's acceleration in frame 1
    R01 = np.empty((3, 3), dt)
    bryant_matrix(ship[0], ship[1], ship[2], R01)
    g1 = np.empty(3, dt)
    for i in range(3):
        g1[i] = -gravity * R01[2, i]  # R_10 (0, 0, -g)
    aO = np.empty(3, dt)
    for i in range(3):
        aO[i] = ship[9 + i] + (g1[i] if translational == TRANSLATIONAL_SPECIFIC_FORCE else 0.0)

    # ---- per-link kinematics (frame 1), recursively from the ship
    R1k = np.empty((4, 3, 3), dt)
    omega = np.empty((4, 3), dt)  # absolute angular velocity
    alpha_b = np.empty((4, 3), dt)  # angular acceleration at vdot = 0 (ship terms included)
    G = np.empty((4, 3), dt)  # CoM positions from O
    J = np.empty((5, 3), dt)  # joint points from O (J[4]: top of the head)
    vG = np.empty((4, 3), dt)
    aGb = np.empty((4, 3), dt)  # CoM acceleration at vdot = 0
    Wcol = np.empty((max(n, 1), 3), dt)  # partial angular velocity of each speed (eq. 4.33 columns)
    joint_of = np.empty(max(n, 1), np.int64)
    Rpk = np.empty((3, 3), dt)
    Rp = np.empty((3, 3), dt)
    H = np.empty((3, 3), dt)
    theta = np.empty(3, dt)
    thetadot = np.empty(3, dt)
    hdot = np.empty(3, dt)
    Rp[:, :] = R12
    wp0, wp1, wp2 = ship[3], ship[4], ship[5]
    ap0, ap1, ap2 = ship[6], ship[7], ship[8]
    vJ = np.zeros(3, dt)
    aJ = np.empty(3, dt)
    aJ[:] = aO
    for i in range(3):
        J[0, i] = 0.0
    off = 0
    for j in range(4):
        # Bryant angles of joint j, zero where locked (locking is exact), and its rates
        wr0, wr1, wr2, nj, c2, s2, c3, s3 = joint_kinematics(q, v, off, j, free, mode, theta, thetadot, Rpk)
        R = R1k[j]
        matmul3(Rp, Rpk, R)
        k = 0
        for a in range(3):
            if free[3 * j + a]:
                out[qdot_at + off + k] = thetadot[a]
                k += 1
        # partial angular velocities H (child frame) and hdot = Hdot u
        if mode[j] == MODE_FREE:
            for a in range(3):
                for b in range(3):
                    H[a, b] = 1.0 if a == b else 0.0
                hdot[a] = 0.0
        else:
            # the columns of E(theta) of the free angles: joint-specific partial angular velocities
            E = rate_matrix_entries(c2, s2, c3, s3)
            k = 0
            for a in range(3):
                if free[3 * j + a]:
                    if a == 0:
                        H[0, k], H[1, k], H[2, k] = E[0], E[3], E[6]
                    elif a == 1:
                        H[0, k], H[1, k], H[2, k] = E[1], E[4], E[7]
                    else:
                        H[0, k], H[1, k], H[2, k] = E[2], E[5], E[8]
                    k += 1
            td1, td2, td3 = thetadot[0], thetadot[1], thetadot[2]
            hdot[0], hdot[1], hdot[2] = matrix_vector_entries(
                rate_matrix_derivative_entries(c2, s2, c3, s3, td2, td3), td1, td2, td3)  # Edot theta_dot
        # to frame 1
        w0 = R[0, 0] * wr0 + R[0, 1] * wr1 + R[0, 2] * wr2
        w1 = R[1, 0] * wr0 + R[1, 1] * wr1 + R[1, 2] * wr2
        w2 = R[2, 0] * wr0 + R[2, 1] * wr1 + R[2, 2] * wr2
        for k in range(nj if mode[j] != MODE_FREE else 3):
            for a in range(3):
                Wcol[off + k, a] = R[a, 0] * H[0, k] + R[a, 1] * H[1, k] + R[a, 2] * H[2, k]
            joint_of[off + k] = j
        om0, om1, om2 = wp0 + w0, wp1 + w1, wp2 + w2
        cx0, cx1, cx2 = cross_entries(om0, om1, om2, w0, w1, w2)
        al0 = ap0 + cx0 + R[0, 0] * hdot[0] + R[0, 1] * hdot[1] + R[0, 2] * hdot[2]
        al1 = ap1 + cx1 + R[1, 0] * hdot[0] + R[1, 1] * hdot[1] + R[1, 2] * hdot[2]
        al2 = ap2 + cx2 + R[2, 0] * hdot[0] + R[2, 1] * hdot[1] + R[2, 2] * hdot[2]
        omega[j, 0], omega[j, 1], omega[j, 2] = om0, om1, om2
        alpha_b[j, 0], alpha_b[j, 1], alpha_b[j, 2] = al0, al1, al2
        # points: CoM (r^k) and next joint (q^k), eqs. 4.13-4.26 in recursive form
        for which in range(2):
            vec = com[j] if which == 0 else qvec[j]
            r0 = R[0, 0] * vec[0] + R[0, 1] * vec[1] + R[0, 2] * vec[2]
            r1 = R[1, 0] * vec[0] + R[1, 1] * vec[1] + R[1, 2] * vec[2]
            r2 = R[2, 0] * vec[0] + R[2, 1] * vec[1] + R[2, 2] * vec[2]
            x0, x1, x2 = cross_entries(om0, om1, om2, r0, r1, r2)
            y0, y1, y2 = cross_entries(al0, al1, al2, r0, r1, r2)
            c0, c1_, c2_ = cross_entries(om0, om1, om2, x0, x1, x2)
            if which == 0:
                G[j, 0], G[j, 1], G[j, 2] = J[j, 0] + r0, J[j, 1] + r1, J[j, 2] + r2
                vG[j, 0], vG[j, 1], vG[j, 2] = vJ[0] + x0, vJ[1] + x1, vJ[2] + x2
                aGb[j, 0], aGb[j, 1], aGb[j, 2] = aJ[0] + y0 + c0, aJ[1] + y1 + c1_, aJ[2] + y2 + c2_
            else:
                J[j + 1, 0], J[j + 1, 1], J[j + 1, 2] = J[j, 0] + r0, J[j, 1] + r1, J[j, 2] + r2
                vJ[0], vJ[1], vJ[2] = vJ[0] + x0, vJ[1] + x1, vJ[2] + x2
                aJ[0], aJ[1], aJ[2] = aJ[0] + y0 + c0, aJ[1] + y1 + c1_, aJ[2] + y2 + c2_
        Rp[:, :] = R
        wp0, wp1, wp2 = om0, om1, om2
        ap0, ap1, ap2 = al0, al1, al2
        off += nj if mode[j] != MODE_FREE else 3

    # ---- inertia in frame 1 (eq. 4.38) and applied moments (eqs. 4.46-4.47)
    I1 = np.empty((4, 3, 3), dt)
    Mnet = np.empty((4, 3), dt)
    tau1 = np.empty((4, 3), dt)
    for k in range(4):
        R = R1k[k]
        for a in range(3):
            tau1[k, a] = R[a, 0] * tau[3 * k] + R[a, 1] * tau[3 * k + 1] + R[a, 2] * tau[3 * k + 2]
            for b in range(3):
                I1[k, a, b] = (R[a, 0] * inertia[k, 0] * R[b, 0] + R[a, 1] * inertia[k, 1] * R[b, 1]
                               + R[a, 2] * inertia[k, 2] * R[b, 2])
    for k in range(4):
        for a in range(3):
            Mnet[k, a] = tau1[k, a] - (tau1[k + 1, a] if k < 3 else 0.0)

    # ---- partial velocities (eq. 4.20 columns) of every CoM w.r.t. every speed
    Jv = np.zeros((4, max(n, 1), 3), dt)
    for k in range(4):
        for s in range(n):
            m = joint_of[s]
            if m <= k:
                d0, d1, d2 = G[k, 0] - J[m, 0], G[k, 1] - J[m, 1], G[k, 2] - J[m, 2]
                Jv[k, s, 0], Jv[k, s, 1], Jv[k, s, 2] = cross_entries(Wcol[s, 0], Wcol[s, 1], Wcol[s, 2], d0, d1, d2)

    # ---- generalized inertia forces and active forces
    vdot = np.empty(max(n, 1), dt)
    if n > 0:
        A = np.zeros((n, n), dt)  # A4 of eq. 4.49 (the pendulum block of eq. 4.40)
        fa = np.zeros(n, dt)  # active forces f: gravity and control moments
        fb = np.zeros(n, dt)  # bias forces b: velocity terms and ship-acceleration terms, negated
        for k in range(4):
            mk = mass[k]
            # bias inertia torque and force, and active force/moment (gravity eq. 4.45, controls eq. 4.46)
            Ia = np.empty(3, dt)
            Iw = np.empty(3, dt)
            for a in range(3):
                Ia[a] = I1[k, a, 0] * alpha_b[k, 0] + I1[k, a, 1] * alpha_b[k, 1] + I1[k, a, 2] * alpha_b[k, 2]
                Iw[a] = I1[k, a, 0] * omega[k, 0] + I1[k, a, 1] * omega[k, 1] + I1[k, a, 2] * omega[k, 2]
            gy0, gy1, gy2 = cross_entries(omega[k, 0], omega[k, 1], omega[k, 2], Iw[0], Iw[1], Iw[2])  # eq. 4.42
            bm0, bm1, bm2 = -Ia[0] - gy0, -Ia[1] - gy1, -Ia[2] - gy2
            bf0, bf1, bf2 = -mk * aGb[k, 0], -mk * aGb[k, 1], -mk * aGb[k, 2]
            for s in range(n):
                if joint_of[s] > k:
                    continue
                fa[s] += (Jv[k, s, 0] * mk * g1[0] + Jv[k, s, 1] * mk * g1[1] + Jv[k, s, 2] * mk * g1[2]
                          + Wcol[s, 0] * Mnet[k, 0] + Wcol[s, 1] * Mnet[k, 1] + Wcol[s, 2] * Mnet[k, 2])
                fb[s] += (Jv[k, s, 0] * bf0 + Jv[k, s, 1] * bf1 + Jv[k, s, 2] * bf2
                          + Wcol[s, 0] * bm0 + Wcol[s, 1] * bm1 + Wcol[s, 2] * bm2)
                IW0 = I1[k, 0, 0] * Wcol[s, 0] + I1[k, 0, 1] * Wcol[s, 1] + I1[k, 0, 2] * Wcol[s, 2]
                IW1 = I1[k, 1, 0] * Wcol[s, 0] + I1[k, 1, 1] * Wcol[s, 1] + I1[k, 1, 2] * Wcol[s, 2]
                IW2 = I1[k, 2, 0] * Wcol[s, 0] + I1[k, 2, 1] * Wcol[s, 1] + I1[k, 2, 2] * Wcol[s, 2]
                for t in range(s + 1):
                    if joint_of[t] > k:
                        continue
                    A[s, t] += (mk * (Jv[k, s, 0] * Jv[k, t, 0] + Jv[k, s, 1] * Jv[k, t, 1] + Jv[k, s, 2] * Jv[k, t, 2])
                                + IW0 * Wcol[t, 0] + IW1 * Wcol[t, 1] + IW2 * Wcol[t, 2])
        for i in range(n):
            for jj in range(i + 1):
                out[mass_matrix_at + i * n + jj] = A[i, jj]
                out[mass_matrix_at + jj * n + i] = A[i, jj]
            out[active_forces_at + i] = fa[i]
            out[bias_forces_at + i] = fb[i]
        d = np.empty(n, dt)  # d2 - A3 ydot1 of eq. 4.50
        for i in range(n):
            d[i] = fa[i] + fb[i]
    if prescribed == 1:
        for s in range(n):
            vdot[s] = vdot_given[s]
    elif n > 0:
        # Cholesky A = L L^T (no pivoting, no conjugation: analytic for complex step)
        for i in range(n):
            for jj in range(i + 1):
                acc = A[i, jj]
                for kk in range(jj):
                    acc -= A[i, kk] * A[jj, kk]
                if i == jj:
                    A[i, i] = np.sqrt(acc)
                else:
                    A[i, jj] = acc / A[jj, jj]
        for i in range(n):
            acc = d[i]
            for kk in range(i):
                acc -= A[i, kk] * vdot[kk]
            vdot[i] = acc / A[i, i]
        for i in range(n - 1, -1, -1):
            acc = vdot[i]
            for kk in range(i + 1, n):
                acc -= A[kk, i] * vdot[kk]
            vdot[i] = acc / A[i, i]
    for s in range(n):
        out[vdot_at + s] = vdot[s]

    # ---- reactions by Newton-Euler on the solved accelerations
    Fk = np.empty((4, 3), dt)
    Nk = np.empty((4, 3), dt)
    alpha = np.empty((4, 3), dt)
    for k in range(4):
        a0, a1, a2 = alpha_b[k, 0], alpha_b[k, 1], alpha_b[k, 2]
        l0, l1, l2 = aGb[k, 0], aGb[k, 1], aGb[k, 2]
        for s in range(n):
            if joint_of[s] <= k:
                a0 += Wcol[s, 0] * vdot[s]
                a1 += Wcol[s, 1] * vdot[s]
                a2 += Wcol[s, 2] * vdot[s]
                l0 += Jv[k, s, 0] * vdot[s]
                l1 += Jv[k, s, 1] * vdot[s]
                l2 += Jv[k, s, 2] * vdot[s]
        alpha[k, 0], alpha[k, 1], alpha[k, 2] = a0, a1, a2
        mk = mass[k]
        Fk[k, 0], Fk[k, 1], Fk[k, 2] = mk * (l0 - g1[0]), mk * (l1 - g1[1]), mk * (l2 - g1[2])
        Iw0 = I1[k, 0, 0] * omega[k, 0] + I1[k, 0, 1] * omega[k, 1] + I1[k, 0, 2] * omega[k, 2]
        Iw1 = I1[k, 1, 0] * omega[k, 0] + I1[k, 1, 1] * omega[k, 1] + I1[k, 1, 2] * omega[k, 2]
        Iw2 = I1[k, 2, 0] * omega[k, 0] + I1[k, 2, 1] * omega[k, 1] + I1[k, 2, 2] * omega[k, 2]
        gy0, gy1, gy2 = cross_entries(omega[k, 0], omega[k, 1], omega[k, 2], Iw0, Iw1, Iw2)
        for a in range(3):
            Nk[k, a] = I1[k, a, 0] * a0 + I1[k, a, 1] * a1 + I1[k, a, 2] * a2
        Nk[k, 0] += gy0
        Nk[k, 1] += gy1
        Nk[k, 2] += gy2
        for a in range(3):
            out[link_accelerations_at + 3 * k + a] = alpha[k, a]
    for a in range(3):
        out[reaction_force_at + a] = Fk[0, a] + Fk[1, a] + Fk[2, a] + Fk[3, a]  # eq. 4.53: f^{1s}
    # moment the parent exerts on links j..3 about joint j (eq. 4.54), frame 1
    for j in range(4):
        M0 = Nk[j, 0] * 0.0
        M1 = M0
        M2 = M0
        for k in range(j, 4):
            d0, d1, d2 = G[k, 0] - J[j, 0], G[k, 1] - J[j, 1], G[k, 2] - J[j, 2]
            c0, c1_, c2_ = cross_entries(d0, d1, d2, Fk[k, 0], Fk[k, 1], Fk[k, 2])
            M0 += Nk[k, 0] + c0
            M1 += Nk[k, 1] + c1_
            M2 += Nk[k, 2] + c2_
        if j == 0:
            out[ankle_moment_at], out[ankle_moment_at + 1], out[ankle_moment_at + 2] = M0, M1, M2
        R = R1k[j]
        for a in range(3):
            mj = R[0, a] * M0 + R[1, a] * M1 + R[2, a] * M2  # child frame
            out[joint_moments_at + 3 * j + a] = mj
            out[constraint_moments_at + 3 * j + a] = mj - tau[3 * j + a]
    # CoM in frame 2 and energy relative to O (non-rotating frame translating with O)
    mt = mass[0] + mass[1] + mass[2] + mass[3]
    energy = mt * 0.0
    pc = np.zeros(3, dt)
    for a in range(3):
        out[momentum_at + a] = 0.0
    for k in range(4):
        for a in range(3):
            pc[a] += mass[k] * G[k, a] / mt
        Iw0 = I1[k, 0, 0] * omega[k, 0] + I1[k, 0, 1] * omega[k, 1] + I1[k, 0, 2] * omega[k, 2]
        Iw1 = I1[k, 1, 0] * omega[k, 0] + I1[k, 1, 1] * omega[k, 1] + I1[k, 1, 2] * omega[k, 2]
        Iw2 = I1[k, 2, 0] * omega[k, 0] + I1[k, 2, 1] * omega[k, 1] + I1[k, 2, 2] * omega[k, 2]
        energy += 0.5 * mass[k] * (vG[k, 0] ** 2 + vG[k, 1] ** 2 + vG[k, 2] ** 2)
        energy += 0.5 * (omega[k, 0] * Iw0 + omega[k, 1] * Iw1 + omega[k, 2] * Iw2)
        energy -= mass[k] * (g1[0] * G[k, 0] + g1[1] * G[k, 1] + g1[2] * G[k, 2])
        for a in range(3):
            out[momentum_at + a] += mass[k] * vG[k, a]
    for a in range(3):
        out[com_position_at + a] = R12[0, a] * pc[0] + R12[1, a] * pc[1] + R12[2, a] * pc[2]
    out[energy_at] = energy
    return out


@numba.njit(cache=True)
def evaluate_directional(z, dz, h, n, mass, com, qvec, inertia, gravity, R12, free, mode, translational,
                         prescribed, vdot_given, dvdot_given, out, dout):
    """Value and directional derivatives by complex step.

    dz: (len(z), k) directions; dout: (len(out), k) receives J @ dz.
    """
    nout = out.shape[0]
    zc = np.empty(z.shape[0], np.complex128)
    vc = np.empty(vdot_given.shape[0], np.complex128)
    oc = np.empty(nout, np.complex128)
    for c in range(dz.shape[1]):
        for i in range(z.shape[0]):
            zc[i] = z[i] + 1j * h * dz[i, c]
        for i in range(vdot_given.shape[0]):
            vc[i] = vdot_given[i] + 1j * h * dvdot_given[i, c]
        evaluate(zc, n, mass, com, qvec, inertia, gravity, R12, free, mode, translational, prescribed, vc, oc)
        for i in range(nout):
            dout[i, c] = oc[i].imag / h
            if c == 0:
                out[i] = oc[i].real
    if dz.shape[1] == 0:
        evaluate(z, n, mass, com, qvec, inertia, gravity, R12, free, mode, translational, prescribed,
                 vdot_given, out)
    return out


@numba.njit(cache=True)
def evaluate_batch(Z, n, mass, com, qvec, inertia, gravity, R12, free, mode, translational,
                   prescribed, VDOT, OUT):
    """`evaluate` over rows of Z (and VDOT), for vectorised inverse dynamics."""
    for i in range(Z.shape[0]):
        evaluate(Z[i], n, mass, com, qvec, inertia, gravity, R12, free, mode, translational,
                 prescribed, VDOT[i], OUT[i])
    return OUT
