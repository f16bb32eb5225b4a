"""Independent reference models for the validation of thesis section 4.5.

The thesis checked its four-link model (4BAR, here `diagrams.systems.kane_plant`)
against three published models written by others (GRM3D, PSM3D, CARTIP) and a
SimMechanics model (SIM3D, here `diagrams.systems.multibody_twin`).  Those codes are not
available, so this module writes each reference again from its own equations.
Nothing here imports the Kane plant, its kernel, the controllers or the
MultibodyPlant twin: rotations, kinematics, Newton-Euler balances and the
control law are written out below, so an error in the Kane derivation cannot
be repeated here.  Only the parameter constants (`diagrams.parameters`, Table
4.1 and Table 4.5's numbers) are shared, as the style guide asks: both sides
are built from the same numbers, so they cannot drift apart.

Models
------
- `RigidPersonModel` (GRM3D, section 4.5.4): a rigid person standing on the
  deck, no DOF relative to the ship.  Reaction force and moment at the deck
  point O by Newton-Euler, algebraic in the ship motion.
- `SpatialInvertedPendulumModel` (PSM3D, section 4.5.5): one rigid segment on a
  two-DOF ankle (Bryant roll about the person frame's X, then pitch about the
  rotated Y'), driven by the ship, with the ankle controller of eqs.
  4.69-4.71.  Newton-Euler about O with the ankle's constraint moment as an
  unknown; integrated with scipy's DOP853.
- `CartInvertedPendulumModel` (CARTIP, section 4.5.6): the linear cart and
  four-link pendulum of eqs. 4.72-4.75 with the joint springs and dampers of
  Table 4.5, no gravity, the cart's acceleration prescribed.

Frames and conventions (the same physics as `diagrams.parameters`, coded anew)
------------------------------------------------------------------------------
- W: inertial, Z up, gravity (0, 0, -g).  S: the ship, origin at the deck
  point O, X bow, Y port, Z up.  P: the person, S turned by ``direction``
  about +Z.  K: the segment (PSM3D) or the rigid person (GRM3D, K = P).
- ``bryant_rotation(a) = Rx(a1) Ry(a2) Rz(a3)`` maps column vectors expressed
  in the rotated frame to the reference frame (``v_W = R_WS v_S``); the thesis
  writes the same matrix for row vectors (eq. 4.5).
- Ship motion: the 12-vector [Bryant angles of S in W (3, rad); w_WS_S (3,
  rad/s); its derivative (3, rad/s^2), which is also the ship-frame components
  of the inertial angular acceleration; a_WO_S, the inertial acceleration of O
  in S, gravity excluded (3, m/s^2)].
- Control moments: components in K, acting +M on the segment and -M on the
  ship (the Kane plant's convention for the ankle, stated again here).
- Every vector below is expressed in S unless its name says otherwise.

PSM3D equations
---------------
With u1 = R_SP e_x (roll axis, fixed in the ship) and u2 = R_SP Rx(theta1) e_y
(pitch axis), the segment's angular velocity and acceleration are::

    w     = w_S + u1 theta1' + u2 theta2'
    alpha = alpha_S + w_S x (u1 theta1' + u2 theta2') + theta1' theta2' (u1 x u2)
            + u1 theta1'' + u2 theta2''

and with r = R_SK c (O to the CoM), a_G = a_O + alpha x r + w x (w x r),
g_S = R_WS^T (0, 0, -g), the Newton-Euler balances of the segment are::

    F   = m (a_G - g_S)                                   (force of the ship on the segment at O)
    M_O = I_S alpha + w x (I_S w) + m r x (a_G - g_S)     (moment about O, I_S = R_SK I_K R_SK^T)
    M_O = R_SK M_K + lambda n,   n = u1 x u2              (control plus the universal joint's constraint)

The constraint moment lambda n is orthogonal to both free axes (it does no work
on the ankle's motion).  The moment balance is three linear equations in
theta1'', theta2'' and lambda, solved at every evaluation.

Controller (eqs. 4.69-4.71): the segment's end point p_W = R_WS R_SK e
(eq. 4.70; e is the first link's joint-to-joint vector, only its direction
matters), theta_tot_x = -atan(p_y / p_z), theta_tot_y = atan(p_x / p_z), the
inertial rates are the W components of w, and M_K = -(k theta_tot + c
theta_tot'), roll and pitch, zero about the segment's own z axis.  The thesis
prints M = A_k theta + A_c theta' (its gains carry the sign); here k and c are
positive.

CARTIP equations (4.72-4.75)
----------------------------
Coordinates x = [cart position, phi_1..phi_4]: phi_i the absolute angle of
link i from the vertical, positive leaning towards -X (the sign that makes
the published A_12 = -7/2 m l; the Kane plant's pitch leans towards +X, so
phi_i = -(theta_1 + ... + theta_i) with theta_j the joint pitch angles).  l is
the full link length (the coefficients 7/2, 5/2, ... are sums of half and whole
link lengths), I the link's inertia about its CoM.  The thesis prints
A_11 = 5 m + m_c, but four links of mass m and a cart have 4 m + m_c (the
kinetic energy's xdot^2 coefficient); `CartInvertedPendulumModel` uses the
physics and keeps the printed value as an option to show the difference.
With the cart's acceleration prescribed, rows 2-5 give the pendulum's motion
and row 1 the force needed; the horizontal force of the cart on the pendulum
is row 1 minus m_c xddot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from diagrams.parameters import SINGLE_SEGMENT_INERTIA, SINGLE_SEGMENT_LENGTH, SINGLE_SEGMENT_MASS, PendulumParameters

__all__ = [
    "CartInvertedPendulumModel",
    "CartPendulumParameters",
    "RigidPersonModel",
    "RigidSegment",
    "ShipMotionSpline",
    "SpatialInvertedPendulumModel",
    "bryant_rotation",
    "rotation_x",
    "rotation_y",
    "rotation_z",
]

#: Integration tolerances of the reference models (DOP853).
REFERENCE_RTOL = 1e-11
REFERENCE_ATOL = 1e-13


# --------------------------------------------------------------------------
# Rotations, written from the elementary rotations.  The package writes its
# rotation kinematics once, in data_io.kinematics; these repeat them
# deliberately, another way, so that the validation shares no code with the
# plant and its kinematics.
# --------------------------------------------------------------------------

def rotation_x(a: float) -> np.ndarray:
    """Rotation by a about X: maps rotated-frame components to reference-frame components."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rotation_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def bryant_rotation(angles) -> np.ndarray:
    """R = Rx(a1) Ry(a2) Rz(a3): X, then the new Y', then Z'' (thesis eqs. 4.1-4.4)."""
    return rotation_x(angles[0]) @ rotation_y(angles[1]) @ rotation_z(angles[2])


def _cross(a, b) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


# --------------------------------------------------------------------------
# The rigid segment and the ship motion both sides see
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class RigidSegment:
    """Mass properties of one rigid body standing on the ankle O, in its own frame K.

    Table 4.1's single segment by default (`table_4_1`), or the rigid body made
    of four links with every joint locked (`from_locked_links`, eqs. 4.65-4.67).
    """

    mass: float  # kg
    com: np.ndarray  # (3,) m, O to the CoM, frame K
    inertia: np.ndarray  # (3, 3) kg m^2, about the CoM, frame K axes
    end: np.ndarray  # (3,) m, O to the point eq. 4.70 takes the angles from (the first link's distal joint), K

    def __post_init__(self):
        for name, shape in (("com", (3,)), ("inertia", (3, 3)), ("end", (3,))):
            value = np.array(getattr(self, name), float)
            if value.shape != shape:
                raise ValueError(f"RigidSegment.{name} must have shape {shape}, got {value.shape}")
            value.flags.writeable = False
            object.__setattr__(self, name, value)

    @classmethod
    def table_4_1(cls) -> "RigidSegment":
        """The PSM3D/GRM3D single segment of Table 4.1: 78 kg, 1.74 m, CoM at mid-length."""
        L = SINGLE_SEGMENT_LENGTH
        return cls(SINGLE_SEGMENT_MASS, (0.0, 0.0, L / 2), np.diag(SINGLE_SEGMENT_INERTIA), (0.0, 0.0, L))

    @classmethod
    def from_locked_links(cls, params: PendulumParameters) -> "RigidSegment":
        """The four links of `params` welded upright (all joint angles zero) into one body.

        Composite mass, CoM and inertia about the composite CoM by the
        parallel-axis theorem (the general form of eqs. 4.65-4.66).
        """
        masses, centres, inertias = [], [], []
        base = np.zeros(3)
        for link in params.links:
            masses.append(link.mass)
            centres.append(base + np.array(link.com))
            inertias.append(np.diag(link.inertia))
            base = base + np.array(link.joint_to_joint)
        m = float(sum(masses))
        com = sum(mi * ci for mi, ci in zip(masses, centres)) / m
        inertia = np.zeros((3, 3))
        for mi, ci, Ii in zip(masses, centres, inertias):
            d = ci - com
            inertia += Ii + mi * (d @ d * np.eye(3) - np.outer(d, d))
        return cls(m, com, inertia, np.array(params.links[0].joint_to_joint))


class ShipMotionSpline:
    """The 12-vector ship motion at any time: each channel of a `ShipMotion` by a
    not-a-knot cubic spline through its samples.

    The same interpolant as `diagrams.systems.ship_motion_source.ShipMotionSource` (the
    Drake side), built here from the samples with scipy, so that both sides of a
    comparison see the same input to rounding.
    """

    def __init__(self, motion):
        self.motion = motion
        self.time = np.asarray(motion.time, float)
        self._spline = CubicSpline(self.time, motion.as_vector_array(), axis=0, bc_type="not-a-knot")

    def __call__(self, t):
        return self._spline(t)

    @property
    def time_span(self) -> tuple[float, float]:
        return float(self.time[0]), float(self.time[-1])


def _ship_kinematics(ship, gravity):
    """R_WS, w_S, alpha_S, a_O and gravity in S from one ship-motion 12-vector."""
    R_WS = bryant_rotation(ship[0:3])
    g_S = R_WS.T @ np.array([0.0, 0.0, -gravity])
    return R_WS, ship[3:6], ship[6:9], ship[9:12], g_S


# --------------------------------------------------------------------------
# GRM3D: the rigid person
# --------------------------------------------------------------------------

class RigidPersonModel:
    """GRM3D: a rigid body fixed to the deck at O; reactions by Newton-Euler.

    ``reactions(ship)`` for ship-motion samples (N, 12) returns the force of
    the ship on the person at O and its moment about O, both in S::

        a_G = a_O + alpha_S x r + w_S x (w_S x r)
        F   = m (a_G - g_S)
        M_O = I_S alpha_S + w_S x (I_S w_S) + m r x (a_G - g_S)
    """

    def __init__(self, segment: RigidSegment, *, gravity: float, direction: float = 0.0):
        self.segment, self.gravity, self.direction = segment, float(gravity), float(direction)
        R_SP = rotation_z(direction)
        self.r = R_SP @ segment.com
        self.inertia = R_SP @ segment.inertia @ R_SP.T

    def reactions(self, ship) -> dict[str, np.ndarray]:
        ship = np.atleast_2d(np.asarray(ship, float))
        N = ship.shape[0]
        F, M = np.empty((N, 3)), np.empty((N, 3))
        m, r, I = self.segment.mass, self.r, self.inertia
        for i in range(N):
            _, w, alpha, a_O, g_S = _ship_kinematics(ship[i], self.gravity)
            a_G = a_O + _cross(alpha, r) + _cross(w, _cross(w, r))
            F[i] = m * (a_G - g_S)
            M[i] = I @ alpha + _cross(w, I @ w) + m * _cross(r, a_G - g_S)
        return {"reaction_force": F, "ankle_moment": M}


# --------------------------------------------------------------------------
# PSM3D: the single-link spatial inverted pendulum
# --------------------------------------------------------------------------

class SpatialInvertedPendulumModel:
    """PSM3D: one segment on a two-DOF (roll, pitch) ankle; see the module docstring.

    State x = (theta1, theta2, theta1', theta2'): Bryant roll and pitch of the
    segment relative to the person frame P and their rates.  stiffness and
    damping: (k_x, k_y) N m/rad and (c_x, c_y) N m s/rad of eq. 4.69.
    """

    def __init__(self, segment: RigidSegment, *, gravity: float, stiffness, damping, direction: float = 0.0):
        self.segment, self.gravity, self.direction = segment, float(gravity), float(direction)
        self.stiffness = np.array(stiffness, float)
        self.damping = np.array(damping, float)
        if self.stiffness.shape != (2,) or self.damping.shape != (2,):
            raise ValueError("stiffness and damping need two values each (roll, pitch)")
        self.R_SP = rotation_z(direction)

    # ---- kinematics
    def _kinematics(self, x, ship):
        t1, t2, d1, d2 = x
        R_WS, w_S, alpha_S, a_O, g_S = _ship_kinematics(ship, self.gravity)
        R_SK = self.R_SP @ rotation_x(t1) @ rotation_y(t2)
        u1 = self.R_SP[:, 0]
        u2 = self.R_SP @ rotation_x(t1)[:, 1]
        n = _cross(u1, u2)
        w_rel = u1 * d1 + u2 * d2
        w = w_S + w_rel
        alpha0 = alpha_S + _cross(w_S, w_rel) + d1 * d2 * n  # alpha at zero joint accelerations
        return R_WS, R_SK, u1, u2, n, w, alpha0, a_O, g_S

    def _control(self, R_WS, R_SK, w) -> np.ndarray:
        """Eqs. 4.69-4.71 from the attitudes and the segment's angular velocity (S)."""
        p_W = R_WS @ (R_SK @ self.segment.end)  # eq. 4.70
        theta_tot = np.array([-math.atan(p_W[1] / p_W[2]), math.atan(p_W[0] / p_W[2])])
        rate_tot = (R_WS @ w)[:2]  # eq. 4.71
        return -(self.stiffness * theta_tot + self.damping * rate_tot)  # eq. 4.69

    def control_moments(self, x, ship) -> np.ndarray:
        """Eqs. 4.69-4.71: (M_x, M_y) in the segment frame, from the inertial angles and rates."""
        R_WS, R_SK, _, _, _, w, _, _, _ = self._kinematics(x, ship)
        return self._control(R_WS, R_SK, w)

    def evaluate(self, x, ship) -> dict:
        """Accelerations, reaction force and moment (S), control moments (K), constraint moment (S)."""
        R_WS, R_SK, u1, u2, n, w, alpha0, a_O, g_S = self._kinematics(x, ship)
        m = self.segment.mass
        r = R_SK @ self.segment.com
        I_S = R_SK @ self.segment.inertia @ R_SK.T
        control = self._control(R_WS, R_SK, w)
        M_control = R_SK @ np.array([control[0], control[1], 0.0])

        def effective(axis):  # moment about O per unit angular acceleration about `axis`
            return I_S @ axis + m * _cross(r, _cross(axis, r))

        a_G0 = a_O + _cross(alpha0, r) + _cross(w, _cross(w, r))
        rest = I_S @ alpha0 + _cross(w, I_S @ w) + m * _cross(r, a_G0 - g_S)
        matrix = np.column_stack([effective(u1), effective(u2), -n])
        dd1, dd2, lam = np.linalg.solve(matrix, M_control - rest)
        alpha = alpha0 + u1 * dd1 + u2 * dd2
        a_G = a_O + _cross(alpha, r) + _cross(w, _cross(w, r))
        return {"accelerations": np.array([dd1, dd2]), "reaction_force": m * (a_G - g_S),
                "ankle_moment": M_control + lam * n, "control_moments": control,
                "constraint_moment": lam * n}

    def derivatives(self, x, ship) -> np.ndarray:
        acc = self.evaluate(x, ship)["accelerations"]
        return np.array([x[2], x[3], acc[0], acc[1]])

    def simulate(self, ship: ShipMotionSpline, times, x0=(0.0, 0.0, 0.0, 0.0), *, start_time: float | None = None,
                 rtol: float = REFERENCE_RTOL, atol: float = REFERENCE_ATOL, max_step: float = np.inf) -> dict:
        """Integrate with DOP853 from `x0` at start_time (default times[0]); outputs sampled at `times`."""
        times = np.asarray(times, float)
        t0 = times[0] if start_time is None else float(start_time)
        sol = solve_ivp(lambda t, x: self.derivatives(x, ship(t)), (t0, times[-1]), np.asarray(x0, float),
                        method="DOP853", t_eval=times, rtol=rtol, atol=atol, max_step=max_step)
        if not sol.success:
            raise RuntimeError(f"PSM3D reference integration failed: {sol.message}")
        states = sol.y.T
        ships = ship(times)
        outs = [self.evaluate(x, s) for x, s in zip(states, ships)]
        result = {"time": times, "angles": states[:, :2], "rates": states[:, 2:],
                  "num_evaluations": sol.nfev}
        for key in ("accelerations", "reaction_force", "ankle_moment", "control_moments", "constraint_moment"):
            result[key] = np.array([o[key] for o in outs])
        return result


# --------------------------------------------------------------------------
# CARTIP: the linear cart and four-link pendulum (eqs. 4.72-4.75)
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class CartPendulumParameters:
    """Parameters of eqs. 4.72-4.75 (four equal links on a cart)."""

    link_mass: float  # kg, m
    link_length: float  # m, l: the full link length
    link_inertia: float  # kg m^2, I: about the link's CoM, about the pitch axis
    stiffness: tuple  # (4,) N m/rad, k_i of Table 4.5: joint i between link i-1 (the cart) and link i
    damping: tuple  # (4,) N m s/rad, c_i of Table 4.5
    cart_mass: float = 0.0  # kg, m_c: enters only the cart force (the cart's motion is prescribed)
    printed_mass_term: bool = False  # True: A_11 = 5 m + m_c as printed in eq. 4.73 (not the physics)

    @classmethod
    def from_pendulum(cls, params: PendulumParameters, stiffness, damping, **options) -> "CartPendulumParameters":
        """From four equal links of a `PendulumParameters` (pitch inertia, CoM at mid-length)."""
        link = params.links[0]
        def props(k):
            return (k.mass, k.com, k.joint_to_joint, k.inertia)
        if any(props(other) != props(link) for other in params.links):
            raise ValueError("CARTIP needs four equal links")
        length = link.joint_to_joint[2]
        if abs(link.com[2] - length / 2) > 1e-12 * length:
            raise ValueError("CARTIP needs each link's CoM at mid-length")
        return cls(link.mass, length, link.inertia[1], tuple(stiffness), tuple(damping), **options)


class CartInvertedPendulumModel:
    """CARTIP: A x'' + C x' + K x = 0 (eq. 4.72) with the cart's acceleration prescribed."""

    def __init__(self, p: CartPendulumParameters):
        self.p = p
        m, l, I = p.link_mass, p.link_length, p.link_inertia
        a11 = (5.0 if p.printed_mass_term else 4.0) * m + p.cart_mass
        ml, ml2 = m * l, m * l * l
        self.A = np.array([  # eq. 4.73 with A_11 = 4 m + m_c
            [a11, -3.5 * ml, -2.5 * ml, -1.5 * ml, -0.5 * ml],
            [-3.5 * ml, 13 / 4 * ml2 + I, 2.5 * ml2, 1.5 * ml2, 0.5 * ml2],
            [-2.5 * ml, 2.5 * ml2, 9 / 4 * ml2 + I, 1.5 * ml2, 0.5 * ml2],
            [-1.5 * ml, 1.5 * ml2, 1.5 * ml2, 5 / 4 * ml2 + I, 0.5 * ml2],
            [-0.5 * ml, 0.5 * ml2, 0.5 * ml2, 0.5 * ml2, 1 / 4 * ml2 + I]])
        self.C = self._chain(p.damping)  # eq. 4.74
        self.K = self._chain(p.stiffness)  # eq. 4.75
        self._A22_inv = np.linalg.inv(self.A[1:, 1:])

    @staticmethod
    def _chain(values) -> np.ndarray:
        """The tridiagonal matrix of springs (or dampers) between consecutive absolute angles."""
        v = np.asarray(values, float)
        M = np.zeros((5, 5))
        for i in range(4):
            M[1 + i, 1 + i] += v[i]
            if i + 1 < 4:
                M[1 + i, 1 + i] += v[i + 1]
                M[1 + i, 2 + i] -= v[i + 1]
                M[2 + i, 1 + i] -= v[i + 1]
        return M

    def angle_accelerations(self, phi, phi_dot, cart_acceleration) -> np.ndarray:
        """Rows 2-5 of eq. 4.72 solved for the links' angular accelerations."""
        rhs = -self.A[1:, 0] * cart_acceleration - self.C[1:, 1:] @ phi_dot - self.K[1:, 1:] @ phi
        return self._A22_inv @ rhs

    def simulate(self, cart_acceleration, times, *, start_time: float | None = None, rtol: float = REFERENCE_RTOL,
                 atol: float = REFERENCE_ATOL) -> dict:
        """From rest at start_time (default times[0]); outputs at `times`.

        cart_acceleration: callable t -> m/s^2 along the deck's X.
        """
        times = np.asarray(times, float)
        t0 = times[0] if start_time is None else float(start_time)

        def rhs(t, y):
            return np.concatenate((y[4:], self.angle_accelerations(y[:4], y[4:], cart_acceleration(t))))

        sol = solve_ivp(rhs, (t0, times[-1]), np.zeros(8), method="DOP853", t_eval=times,
                        rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(f"CARTIP integration failed: {sol.message}")
        y = sol.y.T
        a = np.asarray(cart_acceleration(times), float)
        phi_dd = np.array([self.angle_accelerations(yi[:4], yi[4:], ai) for yi, ai in zip(y, a)])
        cart_force = self.A[0, 0] * a + phi_dd @ self.A[0, 1:]
        return {"time": times, "angles": y[:, :4], "rates": y[:, 4:], "accelerations": phi_dd,
                "cart_force": cart_force, "pendulum_force": cart_force - self.p.cart_mass * a}
