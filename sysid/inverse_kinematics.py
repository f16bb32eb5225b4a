"""Four-link pendulum kinematics from measured link centres of mass (thesis section 5.2).

Given the CoM of each link relative to the ankle in the person's frame 2
(for example `data_io.analysis.body_com` link CoMs, rotated into frame 2), find the
roll and pitch Bryant angles of every joint (eqs. 5.1-5.14), then their rates
and accelerations by the package's zero-phase filter and O(h^4) differences
with Table 5.2's cutoffs.

Solving ``a = R(theta_x, theta_y, 0) b`` (eq. 5.8, column form).  The thesis
uses ``A sin + B cos = C`` identities with sign checks (eqs. 5.9-5.14); here
the same two equations are solved with atan2, which needs no sign checks:
the first row gives theta_y from the x components (``a1 = c b1 + s b3``), and
theta_x is the angle from the (y, z) part of ``Ry b`` to that of ``a``.  The
measured ``a`` is scaled to ``|b|`` first (a real link's CoM is not exactly at
the model's distance).

Speeds: the controlled model's partly locked joints use the Bryant rates of
their free angles as generalized speeds (`diagrams.systems.kane_plant`), so no
conversion is needed.  The thesis' remark that "for only two rotations these
values are actually equivalent" to body-fixed angular velocity components is
false: for (theta_x, theta_y, 0) the body-fixed angular velocity is
(cos(theta_y) theta_x_dot, theta_y_dot, sin(theta_y) theta_x_dot); see
tests/test_sysid.py.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from data_io.errors import ParameterError
from data_io.filtering import PENDULUM_LINK_CUTOFFS, central_difference, lowpass
from diagrams.parameters import CONTROLLED, PendulumParameters


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    R = np.zeros(a.shape + (3, 3))
    R[..., 0, 0] = 1
    R[..., 1, 1], R[..., 1, 2], R[..., 2, 1], R[..., 2, 2] = c, -s, s, c
    return R


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    R = np.zeros(a.shape + (3, 3))
    R[..., 1, 1] = 1
    R[..., 0, 0], R[..., 0, 2], R[..., 2, 0], R[..., 2, 2] = c, s, -s, c
    return R


def solve_roll_pitch(a, b):
    """theta_x, theta_y with a = Rx(theta_x) Ry(theta_y) b, vectorised over leading axes (eqs. 5.8-5.14)."""
    a = np.asarray(a, float)
    b = np.broadcast_to(np.asarray(b, float), a.shape)
    a = a * (np.linalg.norm(b, axis=-1) / np.linalg.norm(a, axis=-1))[..., None]
    rho = np.hypot(b[..., 0], b[..., 2])
    ratio = a[..., 0] / rho
    if np.any(np.abs(ratio) > 1 + 1e-9):
        bad = int(np.argmax(np.abs(ratio).reshape(-1) > 1 + 1e-9))
        raise ParameterError(f"sample {bad}: no pitch angle maps the link's CoM direction onto the measured one "
                             f"(|a_x| = {abs(a.reshape(-1, 3)[bad, 0]):.4g} m exceeds the reachable "
                             f"{rho.reshape(-1)[bad]:.4g} m)", name=f"a[sample {bad}]",
                             expected="a direction the link's CoM b reaches by a roll and a pitch")
    # eq. 5.11 with atan2: c b1 + s b3 = a1
    theta_y = np.arcsin(np.clip(ratio, -1, 1)) - np.arctan2(b[..., 0], b[..., 2])
    c = np.einsum("...ij,...j->...i", _ry(theta_y), b)
    theta_x = np.arctan2(a[..., 2], a[..., 1]) - np.arctan2(c[..., 2], c[..., 1])
    theta_x = (theta_x + np.pi) % (2 * np.pi) - np.pi
    return theta_x, theta_y


def solve_pitch(a, b):
    """theta_y with a = Ry(theta_y) b in the x-z plane (a joint whose roll is locked)."""
    a, b = np.asarray(a, float), np.broadcast_to(np.asarray(b, float), np.shape(a))
    theta = np.arctan2(a[..., 0], a[..., 2]) - np.arctan2(b[..., 0], b[..., 2])
    return (theta + np.pi) % (2 * np.pi) - np.pi


def link_angles_from_coms(link_coms, params: PendulumParameters) -> np.ndarray:
    """Roll and pitch of each joint from link CoMs (N, 4, 3) in frame 2 (eqs. 5.1-5.6).

    Returns (N, 4, 2): (roll, pitch) of ankle, knee, hip and neck (child
    relative to parent; yaw taken as zero).  A joint whose roll is locked in
    `params` (the controlled model's knee) gets roll 0 and the pitch that
    best matches the CoM direction in its x-z plane, so that the chain
    carried on to the next links is the model's own (the next joint's roll
    absorbs the rest).
    """
    P = np.asarray(link_coms, float)
    if P.ndim != 3 or P.shape[1:] != (4, 3):
        raise ParameterError(f"link_coms must have shape (N, 4, 3), got {P.shape}", name="link_coms",
                             expected="shape (N, 4, 3): four link CoMs per sample")
    if not np.all(np.isfinite(P)):
        bad = int(np.argwhere(~np.isfinite(P))[0, 0])
        raise ParameterError(f"link_coms is not finite at sample {bad}", name=f"link_coms[sample {bad}]",
                             expected="finite values in every sample")
    N = P.shape[0]
    angles = np.empty((N, 4, 2))
    R = np.broadcast_to(np.eye(3), (N, 3, 3)).copy()  # R_2,parent
    J = np.zeros((N, 3))  # proximal joint of the current link, frame 2
    for k, link in enumerate(params.links):
        a = np.einsum("nji,nj->ni", R, P[:, k] - J)  # eq. 5.4: into the parent frame
        if params.free[3 * k]:
            tx, ty = solve_roll_pitch(a, np.array(link.com))
        else:
            tx, ty = np.zeros(N), solve_pitch(a, np.array(link.com))
        angles[:, k] = np.stack((tx, ty), axis=1)
        R = R @ _rx(tx) @ _ry(ty)
        J = J + np.einsum("nij,j->ni", R, np.array(link.joint_to_joint))
    return angles


@dataclass(frozen=True)
class PendulumKinematics:
    """Angles, speeds and accelerations of the controlled model from a recording."""

    time: np.ndarray  # (N,) s
    positions: np.ndarray  # (N, 7) free Bryant angles of the controlled pattern, rad
    velocities: np.ndarray  # (N, 7) their rates (the plant's speeds), rad/s
    accelerations: np.ndarray  # (N, 7) rad/s^2


def pendulum_kinematics(time, link_coms, params: PendulumParameters, *, cutoffs=PENDULUM_LINK_CUTOFFS,
                        filter_order: int = 9) -> PendulumKinematics:
    """Section 5.2 end to end: filter link CoMs (Table 5.2), solve angles, differentiate and filter.

    `params` must have the controlled pattern (knee roll not free: its
    measured roll is dropped, as the thesis' model does).
    """
    if tuple(params.free) != CONTROLLED:
        raise ParameterError("pendulum_kinematics builds the controlled 7-DOF model's state; pass params with "
                             "free=CONTROLLED", name="params.free", expected="CONTROLLED (the 7-DOF pattern)")
    t = np.asarray(time, float)
    P = np.array(link_coms, float)
    fs = 1.0 / np.mean(np.diff(t))
    for k in range(4):
        P[:, k] = lowpass(P[:, k], fs, np.array(cutoffs[k + 1].position), order=filter_order)
    angles = link_angles_from_coms(P, params)
    q = angles.reshape(len(t), 8)[:, [0, 1, 3, 4, 5, 6, 7]]
    rate_cut = np.array([cutoffs[k + 1].angular_velocity for k in range(4)]).reshape(8)
    acc_cut = np.array([cutoffs[k + 1].angular_acceleration for k in range(4)]).reshape(8)
    sel = [0, 1, 3, 4, 5, 6, 7]
    v = lowpass(central_difference(q, t), fs, rate_cut[sel], order=filter_order)
    vdot = lowpass(central_difference(v, t), fs, acc_cut[sel], order=filter_order)
    return PendulumKinematics(time=t, positions=q, velocities=v, accelerations=vdot)
