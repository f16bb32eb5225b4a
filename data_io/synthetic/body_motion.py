"""Where a virtual subject's links and joints are, sample by sample, from the model's joint angles.

The model's state (``diagrams.sea_trial.TrialResult.positions``) holds the
free Bryant angles of the four joints (ankle, knee, hip, neck; the symbol
table of ``diagrams.parameters``). Link k's frame is turned from its parent's
(the person frame P for the shank) by its joint's Bryant angles,
``R_P1 = R(ankle)``, ``R_P2 = R_P1 R(knee)``, ..., and its origin is the
joint J_k: ``J_1 = O``, ``J_{k+1} = J_k + R_Pk q^k`` (eqs. 4.1-4.4 and the
link geometry of section 4.3; rotation matrices from `data_io.kinematics`).
The person frame is the ship frame S turned by the standing direction about
+Z, and O is a point fixed in S, so every body point follows in S:
``p_S = O_S + R_SP (J_k + R_Pk r)`` for a point at ``r`` in link k's frame.

:class:`BodyMotion` holds the link frames in S at the samples;
:func:`body_motion` builds it from the twelve angles in the order of
``diagrams.parameters.DOF_NAMES`` (the generator's
``diagrams.studies.synthetic.sea_trial.full_angles`` puts a result's free
angles there, locked angles zero).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from data_io.frames import person_rotation
from data_io.kinematics import bryant_rotation

__all__ = ["BodyMotion", "body_motion"]


@dataclass(frozen=True)
class BodyMotion:
    """The four link frames in the ship frame S at N samples.

    Attributes:
        time: (N,) s.
        rotations: (N, 4, 3, 3) ``R_S,Lk``: maps link-k coordinates to S.
        origins: (N, 4, 3) m, the joints J_1 = O .. J_4 in S.
    """

    time: np.ndarray
    rotations: np.ndarray
    origins: np.ndarray

    def point(self, link: int, local: np.ndarray) -> np.ndarray:
        """(N, 3) m in S of the point at ``local`` (3,) in link ``link`` (1..4)'s frame."""
        k = link - 1
        return self.origins[:, k] + self.rotations[:, k] @ np.asarray(local, dtype=float)


def body_motion(time: np.ndarray, angles: np.ndarray, joint_to_joint: np.ndarray, direction: float,
                origin: np.ndarray) -> BodyMotion:
    """Link frames in S from the twelve joint angles (module docstring).

    Args:
        time: (N,) s.
        angles: (N, 12) rad, ``diagrams.parameters.DOF_NAMES`` order (ankle, knee, hip, neck; X, Y, Z each).
        joint_to_joint: (4, 3) m, q^k of each link in its own frame.
        direction: rad, the person frame from S about +Z.
        origin: (3,) m, O in S.
    """
    angles = np.asarray(angles, dtype=float).reshape(-1, 4, 3)
    joint_rotations = bryant_rotation(angles)  # (N, 4, 3, 3): child from parent
    R_SP = person_rotation(direction)
    n = angles.shape[0]
    rotations = np.empty((n, 4, 3, 3))
    origins = np.empty((n, 4, 3))
    R = np.broadcast_to(R_SP, (n, 3, 3))
    p = np.broadcast_to(np.asarray(origin, dtype=float), (n, 3))
    q = np.asarray(joint_to_joint, dtype=float)
    for k in range(4):
        R = R @ joint_rotations[:, k]
        rotations[:, k] = R
        origins[:, k] = p
        p = p + R @ q[k]
    return BodyMotion(time=np.asarray(time, dtype=float), rotations=rotations, origins=origins)
