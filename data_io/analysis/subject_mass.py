"""Subject mass from the left-foot load cell, motion capture and ship motion (thesis 3.4.2-3.4.3).

Frames and symbols
------------------
Everything is in the ship frame S (X bow, Y port, Z up = deck normal; the
thesis' model frame), SI units. For each sample:

- ``c``: whole-body CoM position (eq. 3.13), m; ``v_rel``, ``a_rel`` its
  velocity and acceleration relative to the ship (Table 3.3), m/s, m/s^2.
- ``p_L``, ``p_R``: where the left and right deck reactions act, m; the
  thesis uses the feet under the BVH ankles. ``r_L = p_L - c``,
  ``r_R = p_R - c`` (Figure 3.21).
- ``f_L``: the left-foot deck reaction, the load cell in the model frame
  (:func:`data_io.instruments.load_cell.to_model_frame`), N.
- ``a_CoM``: the CoM's inertial acceleration *with gravity included* in the
  sense of eq. (3.30), i.e. the specific force ``a - g`` that the deck
  reactions must supply per kg (:func:`com_specific_force`), m/s^2.
- ``w``, ``w_dot``: the person's angular velocity and acceleration; the ship's
  (:class:`data_io.ship_motion.ShipMotion`) unless a relative body rotation
  is given (eq. 3.30).
- ``I = m I'`` with ``I' = diag(d, d, b)`` in the person's axes (front,
  left, up), eq. (3.23): :class:`InertiaRatios`. Because ``I'`` is the same
  about every horizontal axis it is the same matrix in S for any standing
  direction.

Equations
---------
Spatial estimate, eq. (3.32) (foot moments neglected)::

    m (I' w_dot + w x I' w - r_R x a_CoM) = (r_L - r_R) x f_L

gives one estimate per component, ``m_k = [(r_L - r_R) x f_L]_k /
[I' w_dot + w x I' w - r_R x a_CoM]_k`` (the thesis' m_x, m_y, m_z, here
the ship-frame components). The right side is perpendicular to
``s = r_L - r_R``: the component along the foot-separation vector is 0 / (a
number), identically degenerate. The estimate used is the component along
the person's front-back axis ``e = (s x n) / |s x n|`` (n the deck normal),
perpendicular to both ``s`` and ``n``: the moment balance about the front-back
axis that eq. (3.22) writes (the thesis' choice of "m_y at 0 deg, m_x at
90 deg" is this axis named in its figures' axes).

Planar estimate, eq. (3.27), in the person's axes (x front, y left, z up;
``x_L``, ``x_R`` the lateral distances from the CoM to the feet, ``h`` the
CoM height, ``A`` the specific force, ``Lambda``, ``Omega`` the ship rates)::

    m = N_L (x_L + x_R) / (d Lambda_x + (b - d) Omega_y Omega_z + A_z x_R - A_y h)

It is the x component of eq. (3.32) with pitch and yaw neglected.
Two differences from the printed equations:

- Euler's equation about x is ``I_xx w_dot_x + (I_zz - I_yy) w_y w_z``; the
  thesis prints ``- (I_zz - I_yy) w_z w_y`` in eq. (3.22), carried into
  eqs. (3.24)-(3.27) as ``- (b - d)``. Here ``+ (b - d)``.
- ``- A_y h`` has the sign for A_y positive to the person's left (model
  axes); the thesis' ``+ A_y h`` reads A_y positive to the right, as its
  Figure 3.18 draws the lateral force. The two are the same equation.

Inertia ratios. The thesis takes d = 0.2736 m^2 and b = 0.013 m^2 "from
78 kg and 47.2, 1.0 kg m^2", but 47.2 / 78 = 0.605 and 1.0 / 78 = 0.0128:
d does not follow from the numbers it cites. This module takes the ratios
as an argument; derive them from a body model's whole-body inertia about
its CoM with :func:`inertia_ratios_from_inertia` (for the package's
``human_like(1.75, 78)`` this gives d = 0.160 m^2, b = 0.0120 m^2; see
``tests/test_subject_mass.py``). :data:`THESIS_PRINTED_INERTIA_RATIOS`
keeps the printed pair for comparison. The estimate is insensitive to d:
``d Lambda_x`` is a few per cent of ``A_z x_R``.

Degenerate samples (:data:`DENOMINATOR_FRACTION`, :data:`MIN_FOOT_SEPARATION`)
------------------------------------------------------------------------------
A sample is accepted when the feet are at least ``MIN_FOOT_SEPARATION``
apart across the deck, the front-axis denominator is at least
``DENOMINATOR_FRACTION * g * |s_h|`` in magnitude (``|s_h|`` the horizontal
foot separation; for a person standing still the denominator is ``g x_R``,
so this rejects samples where the left foot carries less than about 10 % of
the weight and both sides of the equation tend to zero), and the estimate is
positive. The rule is applied sample by sample; :func:`robust_mass` then
takes the median of the accepted samples of all trials, and raises
:class:`DegenerateMassEstimateError` when too few are accepted.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from data_io.checks import FORCE_LIMIT, MASS_RANGE, check_finite_in_range, check_parameter
from data_io.errors import DataFormatError, ParameterError
from data_io.frames import GRAVITY, point_acceleration
from data_io.ship_motion import ShipMotion

__all__ = [
    "DENOMINATOR_FRACTION",
    "MIN_ACCEPTED_FRACTION",
    "MIN_FOOT_SEPARATION",
    "SINGLE_SEGMENT_INERTIA_RATIOS",
    "THESIS_PRINTED_INERTIA_RATIOS",
    "DegenerateMassEstimateError",
    "InertiaRatios",
    "MassEstimate",
    "MassSummary",
    "PlanarMassEstimate",
    "com_specific_force",
    "inertia_ratios_from_inertia",
    "planar_mass_estimate",
    "planar_mass_estimate_from_motion",
    "right_foot_force",
    "robust_mass",
    "spatial_mass_estimate",
    "whole_body_inertia",
]

DENOMINATOR_FRACTION = 0.1  # of g |s_h|; see the module docstring
MIN_FOOT_SEPARATION = 0.05  # m, horizontal distance between the feet below which the estimate collapses
MIN_ACCEPTED_FRACTION = 0.2  # robust_mass needs at least this share of samples accepted
INERTIA_RATIO_LIMIT = 100.0  # m^2, largest d or b: a body 10 m long has below 10 m^2 per kg
PART_POSITION_LIMIT = 100.0  # m, largest |coordinate| of a body part's CoM
PART_INERTIA_LIMIT = 1e5  # kg m^2, largest |entry| of a body part's inertia


class DegenerateMassEstimateError(DataFormatError):
    """The mass estimate is degenerate: too few samples pass the acceptance rule."""


@dataclass(frozen=True)
class InertiaRatios:
    """Eq. (3.23): ``I_xx = I_yy = m d``, ``I_zz = m b`` about the CoM, person axes.

    Attributes:
        d: m^2, horizontal-axis inertia per kg.
        b: m^2, vertical-axis inertia per kg.
    """

    d: float
    b: float

    def __post_init__(self) -> None:
        for name in ("d", "b"):
            object.__setattr__(self, name, check_parameter(getattr(self, name), f"inertia_ratios.{name}",
                                                           0.0, INERTIA_RATIO_LIMIT, "m^2"))

    def matrix(self) -> np.ndarray:
        """``I' = diag(d, d, b)``, m^2."""
        return np.diag([self.d, self.d, self.b])


THESIS_PRINTED_INERTIA_RATIOS = InertiaRatios(d=0.2736, b=0.013)  # m^2, thesis section 3.4.2 as printed
SINGLE_SEGMENT_INERTIA_RATIOS = InertiaRatios(d=47.2 / 78.0, b=1.0 / 78.0)  # m^2, the cited 47.2, 1.0 kg m^2 over 78 kg


def whole_body_inertia(
    masses: np.ndarray, com_positions: np.ndarray, inertias: np.ndarray
) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, CoM and inertia about the CoM of rigid parts (parallel-axis theorem).

    Args:
        masses: (K,) kg.
        com_positions: (K, 3) m, each part's CoM, one frame.
        inertias: (K, 3) principal moments along that frame's axes, or
            (K, 3, 3), about each part's own CoM, kg m^2.

    Returns:
        (mass kg, CoM (3,) m, inertia (3, 3) kg m^2 about the whole CoM).
    """
    masses = np.asarray(masses, dtype=float)
    positions = np.asarray(com_positions, dtype=float)
    inertias = np.asarray(inertias, dtype=float)
    k = masses.shape[0] if masses.ndim == 1 else -1
    if positions.shape != (k, 3) or inertias.shape not in ((k, 3), (k, 3, 3)) or k < 1:
        raise DataFormatError(f"masses {masses.shape}, com_positions {positions.shape} and inertias "
                              f"{inertias.shape} do not match", field="masses",
                              expected="(K,) masses, (K, 3) positions, (K, 3) or (K, 3, 3) inertias, K >= 1")
    check_finite_in_range(masses, "masses", 0.0, MASS_RANGE[1], "kg")
    check_finite_in_range(positions, "com_positions", -PART_POSITION_LIMIT, PART_POSITION_LIMIT, "m")
    check_finite_in_range(inertias, "inertias", -PART_INERTIA_LIMIT, PART_INERTIA_LIMIT, "kg m^2")
    if not masses.sum() > 0:
        raise DataFormatError("the parts have no mass", field="masses", expected="a positive total mass")
    if inertias.ndim == 2:
        inertias = np.stack([np.diag(i) for i in inertias])
    total = float(masses.sum())
    com = masses @ positions / total
    inertia = inertias.sum(axis=0)
    for m, p in zip(masses, positions - com):
        inertia = inertia + m * (p @ p * np.eye(3) - np.outer(p, p))
    return total, com, inertia


def inertia_ratios_from_inertia(inertia: np.ndarray, mass: float) -> InertiaRatios:
    """``d = (I_xx + I_yy) / (2 m)``, ``b = I_zz / m`` from an inertia about the CoM in person axes (eq. 3.23).

    ``inertia`` is (3,) principal moments or a (3, 3) matrix, kg m^2.
    Averaging ``I_xx`` and ``I_yy`` is the closest ``diag(d, d, b)`` (in the
    Frobenius norm) to a body whose two horizontal moments differ.
    """
    inertia = np.asarray(inertia, dtype=float)
    if inertia.shape not in ((3,), (3, 3)):
        raise DataFormatError(f"inertia has shape {inertia.shape}", field="inertia", expected="(3,) or (3, 3)")
    mass = check_parameter(mass, "mass", *MASS_RANGE, "kg")
    moments = np.diag(inertia) if inertia.ndim == 2 else inertia
    return InertiaRatios(d=float(0.5 * (moments[0] + moments[1]) / mass), b=float(moments[2] / mass))


def _unit_normal(deck_normal) -> np.ndarray:
    """``deck_normal`` scaled to unit length; refused when it is not a finite, non-zero 3-vector."""
    n = np.asarray(deck_normal, dtype=float)
    norm = float(np.linalg.norm(n)) if n.shape == (3,) else np.nan
    if not (np.isfinite(norm) and norm > 0):
        raise ParameterError(f"{deck_normal!r}", name="deck_normal", expected="a finite, non-zero 3-vector")
    return n / norm


def _ship_series(ship: ShipMotion, name: str, array, n_tail=(3,)) -> np.ndarray:
    array = np.asarray(array, dtype=float)
    if array.shape != (len(ship),) + n_tail:
        raise DataFormatError(f"{name} has shape {array.shape}", field=name,
                              expected=f"{(len(ship),) + n_tail}: one row per ship-motion sample")
    bad = np.flatnonzero(~np.isfinite(array.reshape(array.shape[0], -1)).all(axis=1))
    if bad.size:
        raise DataFormatError(f"{name} holds NaN or infinity", frame=int(bad[0]), field=name,
                              expected="finite values")
    return array


def com_specific_force(
    ship: ShipMotion,
    com: np.ndarray,
    com_velocity: np.ndarray | None = None,
    com_acceleration: np.ndarray | None = None,
) -> np.ndarray:
    """(N, 3) ``a_CoM`` of eq. (3.30) with gravity included: the specific force at the CoM, m/s^2, in S.

    ``a_0P_S + w_dot x r + w x (w x r) + a_rel + 2 w x v_rel - g_S`` with
    ``r = c - deck_point`` (rigid ship moved to the CoM, as
    :meth:`ShipMotion.at_point`, sample by sample), the CoM's motion relative
    to the ship (eq. 3.30's CoM/SHIP term, plus the Coriolis term that
    eq. 3.30 leaves out and is below 1e-3 m/s^2 for sea-trial sway) and
    ``g_S`` gravity in S (so a ship at rest gives ``(0, 0, +g)``).

    Args:
        ship: Ship motion, one sample per row of ``com``.
        com: (N, 3) CoM position in S, m.
        com_velocity, com_acceleration: (N, 3) relative to the ship, m/s and
            m/s^2 (e.g. :func:`data_io.analysis.body_com.center_of_mass_kinematics`);
            default zero.
    """
    com = _ship_series(ship, "com", com)
    v = np.zeros_like(com) if com_velocity is None else _ship_series(ship, "com_velocity", com_velocity)
    a = np.zeros_like(com) if com_acceleration is None else _ship_series(ship, "com_acceleration", com_acceleration)
    gravity_term = ship.specific_force - ship.acceleration  # -g_S = GRAVITY * up_S
    return point_acceleration(ship.acceleration, ship.angular_acceleration, ship.angular_velocity,
                              com - ship.deck_point, relative_velocity=v, relative_acceleration=a) + gravity_term


@dataclass(frozen=True)
class MassEstimate:
    """Per-sample spatial mass estimates of one trial (eq. 3.32).

    Attributes:
        time: (N,) s.
        components: (N, 3) kg, m_x, m_y, m_z: eq. (3.32) solved per ship-frame
            component (the thesis' Figures 3.22-3.24). May hold huge values or
            inf where a denominator vanishes; not used for the mass.
        front: (N,) kg, the estimate about the person's front-back axis (used);
            inf where its denominator is 0 (e.g. feet together: no axis).
        front_denominator: (N,) m^2/s^2, its denominator.
        front_axis: (N, 3) unit vector ``e`` of each sample, S (zero when
            the feet coincide in plan view).
        accepted: (N,) bool, the acceptance rule (module docstring).
        rule: The rule in words, with its numbers.
    """

    time: np.ndarray
    components: np.ndarray
    front: np.ndarray
    front_denominator: np.ndarray
    front_axis: np.ndarray
    accepted: np.ndarray
    rule: str

    @property
    def accepted_fraction(self) -> float:
        return float(np.mean(self.accepted))


def _divide(numerator, denominator):
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(denominator != 0, numerator / np.where(denominator != 0, denominator, 1.0), np.inf)


def spatial_mass_estimate(
    ship: ShipMotion,
    com: np.ndarray,
    left_foot: np.ndarray,
    right_foot: np.ndarray,
    left_force: np.ndarray,
    inertia_ratios: InertiaRatios,
    *,
    com_velocity: np.ndarray | None = None,
    com_acceleration: np.ndarray | None = None,
    body_angular_velocity: np.ndarray | None = None,
    body_angular_acceleration: np.ndarray | None = None,
    deck_normal: np.ndarray = (0.0, 0.0, 1.0),
    denominator_fraction: float = DENOMINATOR_FRACTION,
    min_separation: float = MIN_FOOT_SEPARATION,
) -> MassEstimate:
    """Spatial mass estimate, eq. (3.32), per sample, with the acceptance rule (module docstring).

    Args:
        ship: Ship motion at the samples (its deck point anywhere: the
            acceleration is moved to the CoM).
        com: (N, 3) CoM in S, m.
        left_foot, right_foot: (N, 3) points where the deck reactions act, m
            (feet under the BVH ankles, :func:`data_io.analysis.body_com.ankle_positions`
            with z set to the deck).
        left_force: (N, 3) left-foot reaction, model frame, N.
        inertia_ratios: ``I' = diag(d, d, b)`` (eq. 3.23).
        com_velocity, com_acceleration: CoM motion relative to the ship
            (eq. 3.30); default zero.
        body_angular_velocity, body_angular_acceleration: (N, 3) rotation of
            the body relative to the ship, S (eq. 3.30); default zero.
        deck_normal: n, S.
        denominator_fraction, min_separation: The acceptance rule's numbers.

    Returns:
        A :class:`MassEstimate`; combine trials with :func:`robust_mass`.
    """
    c = _ship_series(ship, "com", com)
    p_L = _ship_series(ship, "left_foot", left_foot)
    p_R = _ship_series(ship, "right_foot", right_foot)
    f_L = _ship_series(ship, "left_force", left_force)
    a_com = com_specific_force(ship, c, com_velocity, com_acceleration)
    w = ship.angular_velocity.copy()
    w_dot = ship.angular_acceleration.copy()
    if body_angular_velocity is not None:
        w = w + _ship_series(ship, "body_angular_velocity", body_angular_velocity)
    if body_angular_acceleration is not None:
        w_dot = w_dot + _ship_series(ship, "body_angular_acceleration", body_angular_acceleration)
    inertia = inertia_ratios.matrix()
    r_L, r_R = p_L - c, p_R - c
    # eq. (3.32): m (I' w_dot + w x I' w - r_R x a_CoM) = (r_L - r_R) x f_L
    denominator = w_dot @ inertia.T + np.cross(w, w @ inertia.T) - np.cross(r_R, a_com)
    separation = r_L - r_R
    numerator = np.cross(separation, f_L)
    components = _divide(numerator, denominator)
    n = _unit_normal(deck_normal)
    horizontal = separation - np.outer(separation @ n, n)
    width = np.linalg.norm(horizontal, axis=1)
    axis = np.cross(separation, n)
    axis_norm = np.linalg.norm(axis, axis=1)
    front_axis = axis / np.where(axis_norm > 0, axis_norm, 1.0)[:, None]
    front_denominator = np.einsum("ij,ij->i", denominator, front_axis)
    front = _divide(np.einsum("ij,ij->i", numerator, front_axis), front_denominator)
    accepted = ((width >= min_separation)
                & (np.abs(front_denominator) >= denominator_fraction * GRAVITY * width)
                & np.isfinite(front) & (front > 0))
    rule = (f"accept when the horizontal foot separation >= {min_separation:g} m, "
            f"|front denominator| >= {denominator_fraction:g} g |s_h| and the estimate > 0")
    return MassEstimate(time=ship.time.copy(), components=components, front=front,
                        front_denominator=front_denominator, front_axis=front_axis, accepted=accepted,
                        rule=rule)


@dataclass(frozen=True)
class PlanarMassEstimate:
    """Per-sample planar estimate, eq. (3.27) (corrected; module docstring).

    Attributes:
        mass: (N,) kg.
        denominator: (N,) m^2/s^2.
        accepted: (N,) bool: ``x_L + x_R >= MIN_FOOT_SEPARATION``,
            ``|denominator| >= DENOMINATOR_FRACTION g (x_L + x_R)``, mass > 0.
    """

    mass: np.ndarray
    denominator: np.ndarray
    accepted: np.ndarray


def planar_mass_estimate(
    left_normal_force: np.ndarray,
    left_distance: np.ndarray,
    right_distance: np.ndarray,
    com_height: np.ndarray,
    specific_force_lateral: np.ndarray,
    specific_force_normal: np.ndarray,
    angular_acceleration_front: np.ndarray,
    angular_velocity_lateral: np.ndarray,
    angular_velocity_normal: np.ndarray,
    inertia_ratios: InertiaRatios,
    *,
    denominator_fraction: float = DENOMINATOR_FRACTION,
    min_separation: float = MIN_FOOT_SEPARATION,
) -> PlanarMassEstimate:
    """Eq. (3.27), corrected: ``N_L (x_L + x_R) / (d Lambda_x + (b - d) Omega_y Omega_z + A_z x_R - A_y h)``.

    Person axes (x front, y left, z up). Args, all (N,) or scalars:
    ``left_normal_force`` N_L (N), ``left_distance`` x_L and
    ``right_distance`` x_R (m, CoM to each foot across the person, positive
    when the CoM is between the feet), ``com_height`` h (m),
    ``specific_force_lateral`` A_y (to the left) and
    ``specific_force_normal`` A_z (m/s^2, accelerometer reading, gravity
    included), ``angular_acceleration_front`` Lambda_x (rad/s^2),
    ``angular_velocity_lateral`` Omega_y and ``angular_velocity_normal``
    Omega_z (rad/s).
    """
    names = ("left_normal_force", "left_distance", "right_distance", "com_height", "specific_force_lateral",
             "specific_force_normal", "angular_acceleration_front", "angular_velocity_lateral",
             "angular_velocity_normal")
    arrays = [np.asarray(v, dtype=float) for v in (
        left_normal_force, left_distance, right_distance, com_height, specific_force_lateral,
        specific_force_normal, angular_acceleration_front, angular_velocity_lateral, angular_velocity_normal)]
    lengths = {a.shape for a in arrays if a.ndim}
    if len(lengths) > 1 or any(a.ndim > 1 for a in arrays):
        first = next(a.shape for a in arrays if a.ndim)
        k = next(i for i, a in enumerate(arrays) if a.ndim and a.shape != first or a.ndim > 1)
        raise DataFormatError(f"{names[k]} has shape {arrays[k].shape}, others {first}", field=names[k],
                              expected="(N,) arrays of one length, or scalars")
    for name, array in zip(names, arrays):
        check_finite_in_range(np.atleast_1d(array), name, -FORCE_LIMIT, FORCE_LIMIT, "SI")
    N_L, x_L, x_R, h, A_y, A_z, L_x, W_y, W_z = np.broadcast_arrays(*(
        np.asarray(v, dtype=float) for v in (
            left_normal_force, left_distance, right_distance, com_height, specific_force_lateral,
            specific_force_normal, angular_acceleration_front, angular_velocity_lateral,
            angular_velocity_normal)))
    d, b = inertia_ratios.d, inertia_ratios.b
    # eq. (3.27) with Euler's + (b - d) (the thesis prints -), A_y to the left
    denominator = d * L_x + (b - d) * W_y * W_z + A_z * x_R - A_y * h
    width = x_L + x_R
    mass = _divide(N_L * width, denominator)
    accepted = ((width >= min_separation) & (np.abs(denominator) >= denominator_fraction * GRAVITY * width)
                & np.isfinite(mass) & (mass > 0))
    return PlanarMassEstimate(mass=mass, denominator=denominator, accepted=accepted)


def planar_mass_estimate_from_motion(
    ship: ShipMotion,
    com: np.ndarray,
    left_foot: np.ndarray,
    right_foot: np.ndarray,
    left_force: np.ndarray,
    inertia_ratios: InertiaRatios,
    *,
    at_com: bool = False,
    com_velocity: np.ndarray | None = None,
    com_acceleration: np.ndarray | None = None,
    deck_normal: np.ndarray = (0.0, 0.0, 1.0),
    denominator_fraction: float = DENOMINATOR_FRACTION,
    min_separation: float = MIN_FOOT_SEPARATION,
) -> PlanarMassEstimate:
    """Eq. (3.27) from the recordings, in each sample's person axes (front e, left l, normal n).

    The person's axes are those of :func:`spatial_mass_estimate` (e from the
    feet and the deck normal, ``l = n x e``). ``x_L = (p_L - c) . l``,
    ``x_R = -(p_R - c) . l``, ``h = -(p_R - c) . n``, ``N_L = f_L . n``;
    ``A`` is the accelerometer reading of the ship's IMU (``ship.specific_force``
    at its deck point), as the thesis takes it ("equivalent to accelerations
    measured by the inertial sensor", neglecting the CoM's offset and motion),
    or, with ``at_com``, the specific force at the CoM (:func:`com_specific_force`),
    when the estimate equals :func:`spatial_mass_estimate`'s front component
    for feet at one height.
    """
    c = _ship_series(ship, "com", com)
    p_L = _ship_series(ship, "left_foot", left_foot)
    p_R = _ship_series(ship, "right_foot", right_foot)
    f_L = _ship_series(ship, "left_force", left_force)
    n = _unit_normal(deck_normal)
    axis = np.cross(p_L - p_R, n)
    norm = np.linalg.norm(axis, axis=1)
    e = axis / np.where(norm > 0, norm, 1.0)[:, None]
    lateral = np.cross(n, e)
    A = com_specific_force(ship, c, com_velocity, com_acceleration) if at_com else ship.specific_force
    r_L, r_R = p_L - c, p_R - c
    dot = lambda a, b: np.einsum("ij,ij->i", a, b)  # noqa: E731
    return planar_mass_estimate(
        f_L @ n, dot(r_L, lateral), -dot(r_R, lateral), -(r_R @ n), dot(A, lateral), A @ n,
        dot(ship.angular_acceleration, e), dot(ship.angular_velocity, lateral), ship.angular_velocity @ n,
        inertia_ratios, denominator_fraction=denominator_fraction, min_separation=min_separation)


@dataclass(frozen=True)
class MassSummary:
    """A subject's mass from several trials (:func:`robust_mass`).

    Attributes:
        mass: kg, median of all accepted samples of all trials.
        spread: kg, 1.4826 x the median absolute deviation of those samples
            (the standard deviation for normal scatter).
        trial_medians: (T,) kg, each trial's median of accepted samples
            (NaN for a trial with none; see ``trial_accepted``).
        trial_accepted: (T,) accepted samples per trial.
        samples: Accepted samples in all.
    """

    mass: float
    spread: float
    trial_medians: np.ndarray
    trial_accepted: np.ndarray
    samples: int


def robust_mass(
    estimates: Sequence[MassEstimate | PlanarMassEstimate] | MassEstimate | PlanarMassEstimate,
    *,
    min_accepted_fraction: float = MIN_ACCEPTED_FRACTION,
) -> MassSummary:
    """Median over time and trials of the accepted per-sample estimates (thesis: averaged over recordings).

    The median, not the mean: rejected-but-near-degenerate samples are
    "many orders of magnitude larger than their mean values" (thesis 3.4.2),
    and a median ignores the few that pass the rule.

    Raises:
        DegenerateMassEstimateError: fewer than ``min_accepted_fraction`` of
            all samples are accepted.
    """
    if isinstance(estimates, (MassEstimate, PlanarMassEstimate)):
        estimates = [estimates]
    values, medians, counts, total = [], [], [], 0
    for estimate in estimates:
        mass = estimate.front if isinstance(estimate, MassEstimate) else estimate.mass
        good = mass[estimate.accepted]
        values.append(good)
        medians.append(float(np.median(good)) if good.size else np.nan)
        counts.append(int(good.size))
        total += mass.size
    pooled = np.concatenate(values) if values else np.array([])
    if total == 0 or pooled.size < min_accepted_fraction * total:
        raise DegenerateMassEstimateError(
            f"degenerate mass estimate: {pooled.size} of {total} samples pass the acceptance rule "
            "(denominator near zero: feet together, or the left foot unloaded)",
            field="mass", expected=f"at least {min_accepted_fraction:.0%} of samples accepted")
    mass = float(np.median(pooled))
    spread = float(1.4826 * np.median(np.abs(pooled - mass)))
    return MassSummary(mass=mass, spread=spread, trial_medians=np.array(medians),
                       trial_accepted=np.array(counts), samples=int(pooled.size))


def right_foot_force(mass: float, com_specific_force_: np.ndarray, left_force: np.ndarray) -> np.ndarray:
    """Eq. (3.33): ``f_R = m a_CoM - f_L``, (N, 3) N, model frame.

    ``com_specific_force_`` is :func:`com_specific_force`'s ``a_CoM``
    (gravity included), ``left_force`` the load cell in the model frame.
    """
    mass = check_parameter(mass, "mass", *MASS_RANGE, "kg")
    a = np.asarray(com_specific_force_, dtype=float)
    f_L = np.asarray(left_force, dtype=float)
    if a.shape != f_L.shape:
        raise DataFormatError(f"a_CoM {a.shape} and f_L {f_L.shape} differ", field="left_force",
                              expected="the same (N, 3) samples")
    return mass * a - f_L
