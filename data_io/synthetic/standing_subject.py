"""A rigid person of known mass standing on a moving deck: forces by rigid-body dynamics (thesis 3.4.2-3.5).

For tests, benchmarks and notebooks of the subject-mass estimate
(:mod:`data_io.analysis.subject_mass`, eq. 3.32), the insole calibration and
the base of support: a body of known mass and inertia that keeps the ship's
attitude while its CoM sways, whose deck reaction ``m a_CoM`` (eq. 3.28) and
Euler moment about the CoM are carried by two feet on the deck, split by
statics (:func:`data_io.synthetic.deck_reaction.split_deck_reaction`). The
four-link model's own sea trials are ``diagrams.studies.synthetic.sea_trial``.
Frames: the ship frame S (X bow, Y port, Z up; ``diagrams.parameters``), SI units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from data_io.analysis.subject_mass import com_specific_force
from data_io.errors import DataFormatError
from data_io.filtering import central_difference, sample_interval
from data_io.frames import person_rotation
from data_io.ship_motion import ShipMotion
from data_io.synthetic.deck_reaction import split_deck_reaction

__all__ = ["StandingSubject", "synthetic_standing_subject"]


@dataclass(frozen=True)
class StandingSubject:
    """A rigid person of known mass standing on a moving deck, forces by rigid-body dynamics.

    Everything in the ship frame S, at the ship motion's samples. The body
    keeps the ship's attitude (its angular velocity is the ship's) while its
    CoM sways; the deck's reaction ``m a_CoM`` and the moment
    ``m (I' w_dot + w x I' w)``-type Euler moment about the CoM are produced
    by the two feet: the whole reaction splits between the feet in
    proportion to their normal loads, the overall centre of pressure is
    where the moment about the front and lateral axes balances, the lateral
    load split and a common fore-aft shift of both feet's centres of
    pressure put it there, and the yaw moment is a free moment under the
    feet.

    Attributes:
        time: (N,) s.
        mass: kg.
        inertia: (3, 3) kg m^2 about the CoM, S.
        direction: rad, the person faces ``(cos, sin, 0)`` in S.
        com, com_velocity, com_acceleration: (N, 3) CoM and its motion
            relative to the ship, m, m/s, m/s^2.
        com_specific_force: (N, 3) ``a_CoM`` (eq. 3.30, gravity included), m/s^2.
        left_ankle, right_ankle, left_toe, right_toe: (N, 3) joint positions, m
            (what motion capture gives).
        left_foot, right_foot: (N, 3) ankle points on the deck (z = 0), m.
        left_pressure_centre, right_pressure_centre: (N, 3) where each foot's
            reaction acts, on the deck, m.
        left_force, right_force: (N, 3) deck reactions on the feet, N.
        yaw_moment: (N,) N m, the free moment about the deck normal (both feet).
        pressure_centre_in_foot: (N, 2) each foot's centre of pressure in its
            foot frame (x to the toe, y left), m; the same for both feet.
    """

    time: np.ndarray
    mass: float
    inertia: np.ndarray
    direction: float
    com: np.ndarray
    com_velocity: np.ndarray
    com_acceleration: np.ndarray
    com_specific_force: np.ndarray
    left_ankle: np.ndarray
    right_ankle: np.ndarray
    left_toe: np.ndarray
    right_toe: np.ndarray
    left_foot: np.ndarray
    right_foot: np.ndarray
    left_pressure_centre: np.ndarray
    right_pressure_centre: np.ndarray
    left_force: np.ndarray
    right_force: np.ndarray
    yaw_moment: np.ndarray
    pressure_centre_in_foot: np.ndarray


def synthetic_standing_subject(
    ship: ShipMotion,
    *,
    mass: float,
    inertia: np.ndarray,
    direction: float = 0.0,
    position: tuple[float, float] = (0.0, 0.0),
    stance_width: float = 0.30,
    com_height: float = 0.94,
    com_offset: tuple[float, float] = (0.0, 0.0),
    sway_amplitude: tuple[float, float] = (0.010, 0.015),
    sway_frequency: tuple[float, float] = (0.11, 0.17),
    ankle_height: float = 0.08,
    ankle_to_toe: float = 0.15,
    pressure_centre_from_ankle: float = 0.05,
    lean_gain: float = 0.8,
) -> StandingSubject:
    """A :class:`StandingSubject` on ``ship`` (e.g. :func:`data_io.ship_motion.load_sample_ship_motion`).

    Args:
        ship: Ship motion; the subject is given at its samples.
        mass: kg.
        inertia: (3,) principal moments or (3, 3), about the CoM, person
            axes (front, left, up), kg m^2.
        direction: rad from the bow, counter-clockwise seen from above (0
            faces the bow, pi/2 faces port: the thesis' 90 deg).
        position: (x, y) in S of the point midway between the ankles, m.
        stance_width: m between the ankles.
        com_height: m, mean CoM height above the deck.
        com_offset: (front, left) m, mean CoM offset from the mid-ankle point.
        sway_amplitude, sway_frequency: (front, left) CoM sway, m and Hz
            (sinusoids, so velocity and acceleration are exact).
        ankle_height: m above the deck.
        ankle_to_toe: m, horizontal ankle-to-toe distance.
        pressure_centre_from_ankle: m, each foot's mean centre of pressure
            in front of its ankle.
        lean_gain: 0..1, how far the CoM leans towards the line of the
            specific force through the mid-ankle point (people align with
            the total acceleration, thesis 5.4); its velocity and
            acceleration are O(h^4) differences of the lean.

    Raises:
        DataFormatError: a foot would have to pull on the deck (normal load
            below zero): the CoM sways outside the stance.
    """
    t = ship.time
    n = t.size
    inertia = np.asarray(inertia, dtype=float)
    I_person = np.diag(inertia) if inertia.ndim == 1 else inertia
    R = person_rotation(direction)  # R_SP: person -> ship
    I_ship = R @ I_person @ R.T
    front, left = R[:, 0], R[:, 1]
    mid = np.array([position[0], position[1], 0.0])
    # CoM: offset + sinusoidal sway in the person's front and left directions
    sway = np.zeros((n, 3, 3))  # position, velocity, acceleration in person axes
    for k in range(2):
        a, f = sway_amplitude[k], sway_frequency[k]
        w = 2 * np.pi * f
        phase = 0.7 * k
        sway[:, 0, k] = com_offset[k] + a * np.sin(w * t + phase)
        sway[:, 1, k] = a * w * np.cos(w * t + phase)
        sway[:, 2, k] = -a * w * w * np.sin(w * t + phase)
    com = mid + sway[:, 0] @ R.T + np.array([0.0, 0.0, com_height])
    com_velocity = sway[:, 1] @ R.T
    com_acceleration = sway[:, 2] @ R.T
    if lean_gain:
        # lean into the total acceleration: the CoM moves lean_gain of the way to where the
        # specific force at the CoM's mean height points through the mid-ankle point
        point = ship.at_point(mid + np.array([0.0, 0.0, com_height]))
        specific = point.specific_force
        lean = lean_gain * com_height * specific[:, :2] / specific[:, 2:3]
        lean = np.column_stack([lean, np.zeros(n)])
        dt = sample_interval(t)
        lean_velocity = central_difference(lean, dt)
        com = com + lean
        com_velocity = com_velocity + lean_velocity
        com_acceleration = com_acceleration + central_difference(lean_velocity, dt)
    a_com = com_specific_force(ship, com, com_velocity, com_acceleration)
    force = mass * a_com  # total deck reaction
    w, w_dot = ship.angular_velocity, ship.angular_acceleration
    moment = w_dot @ I_ship.T + np.cross(w, w @ I_ship.T)  # about the CoM, Euler (rigid in S)
    if np.any(force[:, 2] <= 0):
        raise DataFormatError("the deck does not push up on the subject", frame=int(np.argmax(force[:, 2] <= 0)),
                              field="com_specific_force", expected="a positive normal specific force")
    # the wrench about the CoM split between the feet on the deck (z = 0), about their
    # neutral pressure centres a_L, a_R (data_io.synthetic.deck_reaction)
    ankle_L = mid + 0.5 * stance_width * left
    ankle_R = mid - 0.5 * stance_width * left
    loads = split_deck_reaction(force, moment, com, ankle_L + pressure_centre_from_ankle * front,
                                ankle_R + pressure_centre_from_ankle * front, deck_height=0.0)
    lam = loads.left_share
    if np.any(loads.outside_stance):
        k = int(np.argmax(loads.outside_stance))
        raise DataFormatError(f"left-foot load share {lam[k]:.3f} outside 0..1: a foot would pull on the deck",
                              frame=k, field="com", expected="a CoM over the stance")
    delta = (loads.centre - (ankle_R + pressure_centre_from_ankle * front)) @ front
    up = np.array([0.0, 0.0, ankle_height])
    toe = ankle_to_toe * front + np.array([0.0, 0.0, 0.03 - ankle_height])
    ones = np.ones((n, 1))
    return StandingSubject(
        time=t.copy(), mass=float(mass), inertia=I_ship, direction=float(direction),
        com=com, com_velocity=com_velocity, com_acceleration=com_acceleration, com_specific_force=a_com,
        left_ankle=ones * (ankle_L + up), right_ankle=ones * (ankle_R + up),
        left_toe=ones * (ankle_L + up + toe), right_toe=ones * (ankle_R + up + toe),
        left_foot=ones * ankle_L, right_foot=ones * ankle_R,
        left_pressure_centre=loads.left_centre, right_pressure_centre=loads.right_centre,
        left_force=loads.left_force, right_force=loads.right_force,
        yaw_moment=loads.left_free_moment + loads.right_free_moment,
        pressure_centre_in_foot=np.column_stack([pressure_centre_from_ankle + delta, np.zeros(n)]),
    )
