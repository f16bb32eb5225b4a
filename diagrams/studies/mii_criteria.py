"""Graham's rigid-body criteria for motion-induced interruptions (MIIs), their spectral rate, MII events.

A motion-induced interruption is an instant when a person on a moving deck
must stop a task to keep balance: step, or grab a hold (thesis section 1.3.4
of "Prediction of Human Postural Response in Shipboard Environments using
Multibody Dynamics and Sensory-based Control").  The established estimate is
Graham's: a rigid body with the mass properties of a person, standing on the
deck point and moving with the ship, tips when the deck would have to push
outside the stance and slides when it would need more friction than the
deck offers.  This module writes those criteria in the package's frames,
counts their events in a time series, and gives the spectral (Rice) rate
from the ship's motion spectrum.  `diagrams.studies.operability` counts the
same events from the four-link model's centre of force and compares them.

References
----------
- R. Graham (1990), "Motion-induced interruptions as ship operability
  criteria", Naval Engineers Journal 102(2), 65-71: the lateral and
  longitudinal force estimators, tipping and sliding.
- R. Graham, A. E. Baitis, W. G. Meyers (1992), "On the development of
  seakeeping criteria", Naval Engineers Journal 104(3), 259-275: the MII
  rate from Rice's up-crossing formula, criterion levels.
- NATO STANAG 4154, "Common procedures for seakeeping in the ship design
  process": the general operability criterion of 1 MII per minute.
- S. O. Rice (1945), "Mathematical analysis of random noise", Bell System
  Technical Journal 24, 46-156: the mean rate of up-crossings of a level.

Frames and signs
----------------
Frames and points are those of the symbol table in `diagrams.parameters`:
S the ship (X bow, Y port, Z up), P the person (turned from S by the
standing direction about Z: 0 faces the bow, pi/2 faces port), O the deck
point of the ship motion.  Roll ``phi`` is the first Bryant angle of the
ship (positive lifts port), pitch ``theta`` the second (positive lowers the
bow); ``alpha = d(w_0S_S)/dt`` the ship's angular acceleration, ``a_O`` the
inertial acceleration of O, both in S.  With small angles, as published,
gravity in S is ``g_S = R_0S^T (0, 0, -g) ~ (g theta, -g phi, -g)``.

Graham's person is a rigid upright body whose centre of mass G is ``h``
above the deck (the soles), with radius of gyration ``k`` about horizontal
axes through G; Graham takes ``k^2 = h^2 / 3`` (a uniform column of height
2h), which gives his ``h/3`` terms (`GrahamCriteria.inertia_factor`).  The
ship motion may be given at a point above the soles (the package's O is the
ankle): G is ``h - motion_point_height`` above it, and its acceleration is
the rigid-body ``a_G = a_O + alpha x r + w x (w x r)``, ``r = p_OG_S``.

The estimators, per unit mass, are what the deck must supply (the
reaction of the deck on the person), in S::

    f    = a_G - g_S                                    specific force at G
    LFE  = f_y - (k^2/h) alpha_x  = a_Gy + g phi   - (h/3) phi_ddot     lateral
    LoFE = f_x + (k^2/h) alpha_y  = a_Gx - g theta + (h/3) theta_ddot   longitudinal
    VFE  = g          (published; ``vertical_force="deck_normal"``: f_z)

and, for a standing direction other than 0, the same vector resolved in P
(lateral along P's Y, longitudinal along P's X).  The literature prints the
lateral estimator as "a_y - g phi - (h/3) phi_ddot" in its own axes and roll
sign; the gravity term's sign follows the roll convention, and here (roll
positive lifting port, the deck pushing the person towards port) it is
``+ g phi``.  `tests/test_mii_criteria.py` pins every sign against the
package's own dynamics of a rigid person (all joints locked).

Moment balance about G gives the rigid body's centre of force on the deck,
from the point below G, in P: ``c = -(h / VFE) (LoFE, LFE)``.  So Graham's
tipping test ``|LFE| / VFE > l/h`` is "the rigid body's centre of force
leaves a stance of half-width ``l``": the tipping ratio is ``|c| / h``.
Signs: ``LFE > 0`` moves the centre of force to the person's right (the
person tips to the right), ``LoFE > 0`` backwards.  Sliding: the shear per
normal force exceeds the friction coefficient, ``|f_x| / VFE > mu`` or
``|f_y| / VFE > mu``.  The literature tests sliding with the same
estimators as tipping; the inertia term belongs to the moment, not to the
force, so sliding here uses the shear alone (the difference is
``(h/3) alpha``, 0.3 % of g at 0.1 rad/s^2).

Defaults and their sources (`GrahamCriteria`)
---------------------------------------------
- Tipping coefficients ``l/h``: 0.25 lateral, 0.17 longitudinal (the
  person's sideways and fore-aft directions), the values Graham (1990)
  published and the operability literature uses with them (Graham, Baitis &
  Meyers 1992).  They are empirical: a standing person resists more than the
  geometric stance of a rigid block would.
- Friction coefficient 0.7: a dry non-skid deck, the value used with
  Graham's sliding criterion; wet or oily decks are lower.
- ``h``: the package's 1.75 m, 78 kg subject (`diagrams.parameters.human_like`):
  CoM 0.943 m above the ankle, ankle 0.039 H = 0.068 m above the sole
  (Winter; `BaseOfSupportRectangle`).
- Criterion level (`MII_CRITERION_PER_MINUTE`): 1 MII per minute, NATO
  STANAG 4154's general operability criterion for naval ships.

MII rate, time domain and spectral
----------------------------------
In a time series an MII starts where a criterion is first exceeded
(`detect_events`: a run of samples past the limit; runs starting less than
``min_separation`` after the previous run's start belong to one event, the
rule of `diagrams.studies.operability.count_interruptions`).  The rate is
events per minute of record.

Spectral estimate: each estimator is linear in the ship's motion, so for a
motion given as harmonics (`data_io.sea_state.ship_motion_harmonics`) its
complex amplitude per component follows from the DOFs' (`estimator_harmonics`),
with the small-angle kinematics ``a_G = x_ddot + theta_ddot x p_G`` of the
point G at ``p_G`` from the ship's reference point.  Its spectral moments are
``m_n = sum_k w_k^n |A_k|^2 / 2`` (w_k the encounter frequencies), and for a
zero-mean Gaussian process Rice's formula gives the mean rate of
up-crossings of a level ``a``::

    nu+(a) = (1 / 2 pi) sqrt(m2 / m0) exp(-a^2 / (2 m0))

A tipping MII happens to either side, so the rate per minute of one
estimator against the limit ``(l/h) g`` is ``60 * 2 nu+((l/h) g)``;
`spectral_mii_rate` adds the lateral and longitudinal rates, as the
literature does.  The time-domain count of `level_crossings` on a long
generated record agrees with it (`tests/test_mii_criteria.py`: within
10 % over an hour).  The per-event count of `detect_events` merges close
exits and both axes into one event, so on a rough sea it counts fewer.

Model against observation
-------------------------
`match_events` pairs predicted MII times with observed ones within a time
window: hits, misses and false alarms.  `stepping_comparison` takes the
observed ones from motion capture: the stepping events of the ankles
(`data_io.analysis.mii.detect_stepping_events`, the candidates of thesis
section 3.6), without the steps back that recover from them (the thesis
confirmed by hand which steps were MIIs and which "MII recoveries"; here
`data_io.analysis.mii.label_stepping_events`' rule: a step away from the
foot's stance place is an MII candidate, a step back a repositioning).

`trial_mii_comparison` does it for one trial of a study, as the pipeline
simulated it (`sysid.pipeline.simulate_trials`: the subject's
identified model on the trial's recorded ship motion):

- predicted: the exits of the model's centre of force at the sole
  (`sole_centre_of_force`, the sole
  ``ankle_height`` below the model's ankle A, the ankles' midpoint), moved
  by the person's measured mean stance (`recorded_cof_offset`: the model
  balances its CoM over A, a person some centimetres ahead of the ankles;
  without it the model's sway, too far back, leaves the heels where the
  person never stepped: ``benchmarks/mii_sample.py`` prints the counts with
  and without it), from the trial's base of support (`capture_support`: a rectangle about A measured
  from the motion capture), exits less than `MII_REFRACTORY` s after the
  previous exit merged (a person who has just stepped does not step again at
  once); each event's time is its ``start``, the first sample outside;
- observed: the motion capture's MII-candidate steps (their ``start``, the
  foot's first instant above the speed threshold) inside the simulated span;
- a hit is an observed step whose start lies within `MII_WINDOW` of a
  predicted exit: up to 1.0 s after it (a person's reaction latency, the
  unloading of the foot and the detector's threshold take some tenths of a
  second) or up to 0.25 s before it (the identified model's exit may come a
  little late).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from data_io.analysis.body_com import IPI_JOINT_MAP
from data_io.analysis.mii import stance_places, stepping_events
from data_io.errors import ParameterError
from data_io.frames import GRAVITY
from data_io.frames import centre_of_force as centre_of_force_on_plane
from data_io.frames import person_rotation, point_acceleration, ship_to_person
from data_io.kinematics import bryant_rotation
from data_io.ship_motion import SHIP_ANGLES, SHIP_ANGULAR_ACCELERATION, SHIP_ANGULAR_VELOCITY, SHIP_TRANSLATIONAL
from diagrams.parameters import WINTER, human_like

__all__ = [
    "BaseOfSupportPolygon",
    "BaseOfSupportRectangle",
    "DIRECTIONS",
    "MII_CRITERION_PER_MINUTE",
    "MII_REFRACTORY",
    "MII_WINDOW",
    "EventMatch",
    "ForceEstimators",
    "GrahamCriteria",
    "MiiEvent",
    "SpectralMiiRate",
    "TrialMiiComparison",
    "capture_support",
    "centre_of_force",
    "detect_events",
    "estimator_harmonics",
    "force_estimators",
    "graham_events",
    "observed_mii_steps",
    "predicted_mii_events",
    "recorded_cof_offset",
    "level_crossings",
    "match_events",
    "polygon_margin",
    "reaction_force_person_frame",
    "rectangle_margin",
    "rice_rate",
    "sole_centre_of_force",
    "spectral_mii_rate",
    "stepping_comparison",
    "trial_mii_comparison",
]

#: MIIs per minute: NATO STANAG 4154's general operability criterion for naval ships.
MII_CRITERION_PER_MINUTE = 1.0

#: s, (earliest, latest) of an observed step's start minus a predicted exit for a hit (module docstring).
MII_WINDOW = (-0.25, 1.0)
#: s: a predicted exit less than this after the previous one merges into it (module docstring).
MII_REFRACTORY = 1.5
#: The ball of the foot (iPi's Toe joint) from the heel, of the foot length (Winter's foot: the
#: metatarsal heads at about 0.73 of the foot's length), to place the heel from the BVH's toe joints.
_BALL_FROM_HEEL = 0.73
#: The foot's width per length: Winter's 0.055 H / 0.152 H.
_FOOT_WIDTH_PER_LENGTH = 0.055 / 0.152

#: Directions of an MII in the person's frame P (the way the person tips, slides or the CoF leaves).
DIRECTIONS = ("forward", "backward", "left", "right")

_ANKLE_HEIGHT = WINTER.ankle_height * 1.75  # m, Winter's ankle height 0.039 H of the 1.75 m default subject
_DEFAULT_COM_HEIGHT = human_like().upright_com_height() + _ANKLE_HEIGHT  # m, 1.012 m above the soles


@dataclass(frozen=True)
class GrahamCriteria:
    """Graham's rigid person and limits (module docstring: formulas, signs, sources)."""

    com_height: float = _DEFAULT_COM_HEIGHT  # m, h: CoM above the deck (the soles); 1.75 m subject
    motion_point_height: float = _ANKLE_HEIGHT  # m, the ship motion's point above the soles (O = the ankle)
    lateral_tipping: float = 0.25  # l/h sideways, Graham (1990)
    longitudinal_tipping: float = 0.17  # l/h fore-aft, Graham (1990)
    friction: float = 0.7  # mu, dry non-skid deck
    inertia_factor: float = 1.0 / 3.0  # k^2 / h^2: Graham's uniform column (the h/3 terms)
    vertical_force: str = "gravity"  # VFE: "gravity" (g, as published) or "deck_normal" (f_z)
    gravity: float = GRAVITY  # m/s^2

    def __post_init__(self):
        if not self.com_height > self.motion_point_height >= 0.0:
            raise ParameterError(f"com_height {self.com_height!r} m must exceed motion_point_height "
                                 f"{self.motion_point_height!r} m >= 0",
                                 name="com_height" if self.motion_point_height >= 0 else "motion_point_height",
                                 expected="com_height > motion_point_height >= 0 m")
        for name in ("lateral_tipping", "longitudinal_tipping", "friction", "gravity"):
            if not getattr(self, name) > 0:
                raise ParameterError(f"{name} must be positive, got {getattr(self, name)!r}", name=name,
                                     expected="a positive number")
        if not self.inertia_factor >= 0:
            raise ParameterError(f"inertia_factor must be >= 0, got {self.inertia_factor!r}", name="inertia_factor",
                                 expected="a number >= 0")
        if self.vertical_force not in ("gravity", "deck_normal"):
            raise ParameterError(f"vertical_force must be 'gravity' or 'deck_normal', got {self.vertical_force!r}",
                                 name="vertical_force", expected="'gravity' or 'deck_normal'")

    @classmethod
    def for_person(cls, params, *, ankle_height: float, **overrides) -> "GrahamCriteria":
        """h from a `PendulumParameters` standing upright on its ankle, ``ankle_height`` (m) above the soles."""
        return cls(com_height=params.upright_com_height() + ankle_height, motion_point_height=ankle_height,
                   gravity=params.gravity, **overrides)

    @property
    def stance_half_length(self) -> float:
        """m, Graham's fore-aft stance limit ``(l/h) h`` either way of the CoM."""
        return self.longitudinal_tipping * self.com_height

    @property
    def stance_half_width(self) -> float:
        """m, Graham's sideways stance limit ``(l/h) h``."""
        return self.lateral_tipping * self.com_height


@dataclass(frozen=True)
class ForceEstimators:
    """Graham's estimators along a record, per unit mass, in the person's frame P.

    Attributes:
        time: (N,) s.
        longitudinal, lateral: (N,) m/s^2, LoFE and LFE (with the inertia terms).
        shear: (N, 2) m/s^2, the horizontal reaction per mass (x, y) without them.
        vertical: (N,) m/s^2, VFE.
        criteria: the person and limits used.
    """

    time: np.ndarray
    longitudinal: np.ndarray
    lateral: np.ndarray
    shear: np.ndarray
    vertical: np.ndarray
    criteria: GrahamCriteria = field(repr=False)

    @property
    def tipping_ratio(self) -> np.ndarray:
        """(N, 2) (LoFE, LFE) / VFE, to compare with the tipping coefficients."""
        return np.column_stack((self.longitudinal, self.lateral)) / self.vertical[:, None]

    @property
    def rigid_centre_of_force(self) -> np.ndarray:
        """(N, 2) m, the rigid body's centre of force from the point below its CoM, P: ``-h (LoFE, LFE) / VFE``."""
        return -self.criteria.com_height * self.tipping_ratio

    @property
    def friction_demand(self) -> np.ndarray:
        """(N, 2) shear / VFE along P's x and y, to compare with the friction coefficient."""
        return self.shear / self.vertical[:, None]


def force_estimators(ship_motion, criteria: GrahamCriteria = GrahamCriteria(), *, direction: float = 0.0,
                     time=None, translational_input: str = "acceleration") -> ForceEstimators:
    """Graham's estimators along a ship motion (module docstring), resolved in the person's frame P.

    ship_motion: a `data_io.ship_motion.ShipMotion` at the standing point,
    or an (N, 12) array in the plants' layout (`TrialResult.ship_motion`:
    angles, angular velocity, angular acceleration, a_O, all S) with
    ``time`` (N,).  translational_input: what the array's last three columns
    hold, ``"acceleration"`` (a_O) or ``"specific_force"`` (a_O - g_S,
    exact in the angles).  direction: rad, the person's standing direction.
    """
    if hasattr(ship_motion, "as_vector_array"):
        time = ship_motion.time if time is None else time
        ship = ship_motion.as_vector_array()
    else:
        ship = np.atleast_2d(np.asarray(ship_motion, float))
    if time is None:
        raise ParameterError("time is required with a ship-motion array", name="time",
                             expected="(N,) s with an (N, 12) ship-motion array")
    time = np.asarray(time, float)
    if ship.shape != (time.size, 12):
        raise ParameterError(f"ship motion must be ({time.size}, 12) for {time.size} times, got {ship.shape}",
                             name="ship_motion", expected=f"shape ({time.size}, 12)")
    angles, omega, alpha = ship[:, SHIP_ANGLES], ship[:, SHIP_ANGULAR_VELOCITY], ship[:, SHIP_ANGULAR_ACCELERATION]
    translational = ship[:, SHIP_TRANSLATIONAL]
    g = criteria.gravity
    if translational_input == "acceleration":
        a_O = translational
    elif translational_input == "specific_force":
        a_O = translational + np.einsum("nji,j->ni", bryant_rotation(angles), np.array([0.0, 0.0, -g]))
    else:
        raise ParameterError(f"translational_input must be 'acceleration' or 'specific_force', "
                             f"got {translational_input!r}", name="translational_input",
                             expected="'acceleration' or 'specific_force'")
    r = np.array([0.0, 0.0, criteria.com_height - criteria.motion_point_height])  # p_OG_S
    a_G = point_acceleration(a_O, alpha, omega, r)
    phi, theta = angles[:, 0], angles[:, 1]
    # specific force at G with the small-angle gravity (g theta, -g phi, -g)
    f = a_G - np.column_stack((g * theta, -g * phi, np.full_like(phi, -g)))
    kappa = criteria.inertia_factor * criteria.com_height  # k^2 / h
    tipping_S = np.column_stack((f[:, 0] + kappa * alpha[:, 1], f[:, 1] - kappa * alpha[:, 0]))
    R_SP = person_rotation(direction)[:2, :2]  # rows: v_P = R_PS v_S
    tipping = tipping_S @ R_SP
    shear = f[:, :2] @ R_SP
    vertical = np.full_like(phi, g) if criteria.vertical_force == "gravity" else f[:, 2]
    return ForceEstimators(time=time, longitudinal=tipping[:, 0], lateral=tipping[:, 1], shear=shear,
                           vertical=vertical, criteria=criteria)


def estimator_harmonics(harmonic, criteria: GrahamCriteria = GrahamCriteria(), *, direction: float = 0.0):
    """Complex amplitudes of the estimators per harmonic of a `data_io.sea_state.HarmonicMotion`.

    Small-angle kinematics (module docstring): the point G is
    ``deck_point + (0, 0, h - motion_point_height)`` from the ship's
    reference point.  Returns ``(frequency (M,) rad/s, tipping (M, 2),
    shear (M, 2))``, the (longitudinal, lateral) amplitudes in P, m/s^2:
    ``estimator(t) = Re sum_k A_k exp(i w_k t)``.
    """
    w, c = harmonic.complex_columns  # c: (M, 6) in roll, pitch, yaw, surge, sway, heave
    p_G = np.asarray(harmonic.deck_point, float) + np.array([0.0, 0.0, criteria.com_height
                                                             - criteria.motion_point_height])
    rotation, translation = c[:, 0:3], c[:, 3:6]
    displacement = translation + np.cross(rotation, p_G)
    a_G = -(w**2)[:, None] * displacement
    alpha = -(w**2)[:, None] * rotation
    g = criteria.gravity
    f = a_G[:, :2] - g * np.column_stack((rotation[:, 1], -rotation[:, 0]))
    kappa = criteria.inertia_factor * criteria.com_height
    tipping_S = np.column_stack((f[:, 0] + kappa * alpha[:, 1], f[:, 1] - kappa * alpha[:, 0]))
    R_SP = person_rotation(direction)[:2, :2]  # rows: v_P = R_PS v_S
    return w, tipping_S @ R_SP, f @ R_SP


def rice_rate(m0, m2, level) -> np.ndarray:
    """Rice's mean rate of up-crossings of ``level`` by a zero-mean Gaussian process, per second.

    ``nu+ = sqrt(m2 / m0) / (2 pi) exp(-level^2 / (2 m0))``; 0 where m0 = 0.
    """
    m0, m2, level = (np.asarray(x, float) for x in (m0, m2, level))
    safe = np.where(m0 > 0, m0, 1.0)
    return np.where(m0 > 0, np.sqrt(m2 / safe) / (2 * np.pi) * np.exp(-level**2 / (2 * safe)), 0.0)


@dataclass(frozen=True)
class SpectralMiiRate:
    """Rice's tipping and sliding MII rates of one motion spectrum, per minute (module docstring).

    Attributes:
        longitudinal, lateral: tipping MIIs per minute (both sides of each axis).
        sliding: sliding MIIs per minute (both axes, both sides).
        m0, m2: (2,) spectral moments of (LoFE, LFE), (m/s^2)^2 and (m/s^2 / s)^2.
    """

    longitudinal: float
    lateral: float
    sliding: float
    m0: np.ndarray
    m2: np.ndarray

    @property
    def tipping(self) -> float:
        """Tipping MIIs per minute, both axes added."""
        return self.longitudinal + self.lateral

    @property
    def total(self) -> float:
        """Tipping and sliding MIIs per minute, added."""
        return self.tipping + self.sliding


def spectral_mii_rate(harmonic, criteria: GrahamCriteria = GrahamCriteria(), *,
                      direction: float = 0.0) -> SpectralMiiRate:
    """Graham's MII rates from a harmonic ship motion by Rice's formula (module docstring)."""
    w, tipping, shear = estimator_harmonics(harmonic, criteria, direction=direction)

    def moments(amplitude):
        power = np.abs(amplitude) ** 2 / 2.0
        return power.sum(axis=0), ((w**2)[:, None] * power).sum(axis=0)

    m0, m2 = moments(tipping)
    s0, s2 = moments(shear)
    g = criteria.gravity  # levels are in VFE = g: the spectral estimate is the published linear one
    limits = g * np.array([criteria.longitudinal_tipping, criteria.lateral_tipping])
    per_minute = 60.0 * 2.0 * rice_rate(m0, m2, limits)
    sliding = 60.0 * 2.0 * rice_rate(s0, s2, g * criteria.friction)
    return SpectralMiiRate(longitudinal=float(per_minute[0]), lateral=float(per_minute[1]),
                           sliding=float(sliding.sum()), m0=m0, m2=m2)


def level_crossings(signal, level: float) -> int:
    """Up-crossings of ``+level`` plus down-crossings of ``-level`` (Rice's two-sided count)."""
    x = np.asarray(signal, float)
    up = np.count_nonzero((x[:-1] <= level) & (x[1:] > level))
    down = np.count_nonzero((x[:-1] >= -level) & (x[1:] < -level))
    return int(up + down)


# ---------------------------------------------------------------------------
# Margins and events
# ---------------------------------------------------------------------------


def rectangle_margin(points, *, forward: float, backward: float, half_width: float):
    """Signed distance of points (N, 2) in P outside a rectangle ``-backward <= x <= forward``, ``|y| <= half_width``.

    Returns ``(margin (N,) m, direction (N,) int)``: margin is the distance
    to the rectangle outside it and minus the distance to its nearest edge
    inside; direction indexes `DIRECTIONS`, the side most exceeded (inside:
    the nearest edge).
    """
    p = np.atleast_2d(np.asarray(points, float))
    excess = np.column_stack((p[:, 0] - forward, -backward - p[:, 0], p[:, 1] - half_width, -half_width - p[:, 1]))
    direction = np.argmax(excess, axis=1)
    outside_x = np.maximum(np.maximum(excess[:, 0], excess[:, 1]), 0.0)
    outside_y = np.maximum(np.maximum(excess[:, 2], excess[:, 3]), 0.0)
    distance = np.hypot(outside_x, outside_y)
    margin = np.where(distance > 0, distance, excess.max(axis=1))
    return margin, direction


def _direction_of(vectors) -> np.ndarray:
    """`DIRECTIONS` index of the sector (45-degree splits) each vector (N, 2) points into."""
    angle = np.arctan2(vectors[:, 1], vectors[:, 0])
    return np.select([np.abs(angle) <= np.pi / 4, np.abs(angle) >= 3 * np.pi / 4, angle > 0], [0, 1, 2], 3)


def polygon_margin(points, polygon):
    """Signed distance of points (N, 2) outside a closed polygon (P, 2), and the direction of leaving.

    Positive outside (even-odd rule), negative inside; direction: the
    `DIRECTIONS` sector of the vector from the nearest boundary point to the
    point (inside: of its opposite).
    """
    p = np.atleast_2d(np.asarray(points, float))
    a = np.asarray(polygon, float)
    b = np.roll(a, -1, axis=0)
    edge = b - a
    s = np.clip(np.einsum("npk,pk->np", p[:, None, :] - a[None], edge) / np.einsum("pk,pk->p", edge, edge), 0, 1)
    nearest = a[None] + s[..., None] * edge[None]
    gap = p[:, None, :] - nearest
    distance = np.linalg.norm(gap, axis=2)
    k = np.argmin(distance, axis=1)
    rows = np.arange(p.shape[0])
    x, y = a[:, 0], a[:, 1]
    xn, yn = b[:, 0], b[:, 1]
    crosses = (y[None] > p[:, 1:2]) != (yn[None] > p[:, 1:2])
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = x[None] + (p[:, 1:2] - y[None]) * (xn - x)[None] / (yn - y)[None]
    inside = (np.count_nonzero(crosses & (p[:, 0:1] < x_at), axis=1) % 2) == 1
    sign = np.where(inside, -1.0, 1.0)
    return sign * distance[rows, k], _direction_of(sign[:, None] * gap[rows, k])


# -- the model's base of support about the ankle and its centre of force at the sole ------------------

@dataclass(frozen=True)
class BaseOfSupportRectangle:
    """The base of support about the ankle point, in the person's frame 2, m."""

    toe: float = 0.152 * 1.75 * 0.75  # forward reach of the toes (Winter foot length, 3/4 ahead of the ankle)
    heel: float = 0.152 * 1.75 * 0.25  # rearward reach of the heels
    half_width: float = 0.15  # lateral half-width of a comfortable stance (outer foot edges)
    ankle_height: float = WINTER.ankle_height * 1.75  # ankle joint above the sole (Winter, 0.039 H)

    @classmethod
    def for_stature(cls, height: float) -> "BaseOfSupportRectangle":
        """Toe, heel and ankle height scaled from the 1.75 m defaults to ``height`` (m); half-width kept."""
        default, scale = cls(), float(height) / 1.75
        return cls(toe=default.toe * scale, heel=default.heel * scale, half_width=default.half_width,
                   ankle_height=default.ankle_height * scale)

    def contains(self, x, y) -> np.ndarray:
        x, y = np.asarray(x), np.asarray(y)
        return (x <= self.toe) & (x >= -self.heel) & (np.abs(y) <= self.half_width)

    def margin(self, points):
        """(margin (N,) m, direction (N,)): `rectangle_margin` of CoF points (N, 2)."""
        return rectangle_margin(points, forward=self.toe, backward=self.heel, half_width=self.half_width)


@dataclass(frozen=True)
class BaseOfSupportPolygon:
    """A fixed base of support polygon about the ankle point O, in the person's frame P, m.

    outline: (K, 2) closed polygon (first point not repeated).
    ankle_height: m, the ankle above the sole.
    """

    outline: np.ndarray
    ankle_height: float = BaseOfSupportRectangle.ankle_height  # m (Winter, 0.039 H)

    @classmethod
    def from_measured(cls, bos, *, ankle_height: float = BaseOfSupportRectangle.ankle_height) -> "BaseOfSupportPolygon":
        """The mean outline of a measured `data_io.analysis.base_of_support.BaseOfSupport` (thesis 3.5).

        Moved to the midpoint of the two ankles (the model's O) and turned
        into the person's frame by the mean facing direction, both averaged
        over the record.
        """
        origin = 0.5 * (bos.left_ankle + bos.right_ankle).mean(axis=0)
        direction = float(np.angle(np.exp(1j * bos.direction).mean()))
        R_SP = person_rotation(direction)[:2, :2]
        outline = (bos.outline.mean(axis=0) - origin) @ R_SP  # rows: R_PS (p - origin)
        return cls(outline=outline, ankle_height=ankle_height)

    def contains(self, x, y) -> np.ndarray:
        return self.margin(np.column_stack((np.ravel(x), np.ravel(y))))[0] <= 0

    def margin(self, points):
        """(margin (N,) m, direction (N,)): `polygon_margin`."""
        return polygon_margin(points, self.outline)


def centre_of_force(ankle_moment_person, vertical_force) -> np.ndarray:
    """(N, 2) CoF (x, y) in the plane through the ankle joint, frame 2: x = -M_y / F_z, y = M_x / F_z.

    The deck pushes at the sole, below that plane: `sole_centre_of_force` is the CoF there.  Both are
    `data_io.frames.centre_of_force`, with the package's refusal of a deck that does not push up.
    """
    M = np.asarray(ankle_moment_person, float)
    Fz = np.asarray(vertical_force, float)
    if np.any(Fz <= 0):
        bad = int(np.argmax(Fz <= 0))
        raise ParameterError(f"sample {bad}: the deck-normal reaction is {Fz[bad]:.3g} N; the feet have left "
                             "the deck and there is no centre of force", name=f"vertical_force[sample {bad}]",
                             expected="a positive deck-normal reaction (N) in every sample")
    force = np.zeros(Fz.shape + (3,))
    force[..., 2] = Fz
    return centre_of_force_on_plane(force, M)


def sole_centre_of_force(ankle_moment, reaction_force, *, ankle_height: float) -> np.ndarray:
    """(N, 2) CoF at the sole, ``ankle_height`` (m) below the ankle O, from O (module docstring).

    ``x = -(M_y + h_a F_x) / F_z``, ``y = (M_x - h_a F_y) / F_z``, with the
    ankle moment M (N, 3) and the reaction F (N, 3) of the ship on the
    person in one frame whose Z is the deck normal (S or P; the result is in
    that frame's X, Y).
    """
    M = np.atleast_2d(np.asarray(ankle_moment, float))
    F = np.atleast_2d(np.asarray(reaction_force, float))
    if M.shape != F.shape or F.shape[1:] != (3,):
        raise ParameterError(f"ankle_moment {M.shape} and reaction_force {F.shape} must both be (N, 3)",
                             name="reaction_force" if F.shape[1:] != (3,) else "ankle_moment",
                             expected="(N, 3) arrays of one length")
    if not ankle_height >= 0:
        raise ParameterError(f"ankle_height must be >= 0 m, got {ankle_height!r}", name="ankle_height",
                             expected="a finite height >= 0 m")
    Fz = F[:, 2]
    if np.any(~(Fz > 0)):
        bad = int(np.argmax(~(Fz > 0)))
        raise ParameterError(f"sample {bad}: the deck-normal reaction is {Fz[bad]:.3g} N; the feet have left "
                             "the deck and there is no centre of force", name=f"reaction_force[sample {bad}, 'z']",
                             expected="a positive deck-normal reaction (N) in every sample")
    return centre_of_force_on_plane(F, M, plane_height=-ankle_height)


def reaction_force_person_frame(result) -> np.ndarray:
    """(N, 3) a `TrialResult`'s reaction force (ship on person) in the person's frame 2."""
    return ship_to_person(result.reaction_force, result.params.direction)


@dataclass(frozen=True)
class MiiEvent:
    """One motion-induced interruption.

    Attributes:
        start, end: s, first and last sample past the limit (of all the runs merged into it).
        time: s, the sample of the largest margin.
        direction: one of `DIRECTIONS`, in the person's frame, at ``time``.
        margin: how far past the limit at ``time``: m for the centre-of-force
            criteria (the model's, Graham's tipping), the friction ratio past
            the coefficient for sliding.
        criterion: "model", "tipping" or "sliding" (or the caller's label).
    """

    start: float
    end: float
    time: float
    direction: str
    margin: float
    criterion: str


def detect_events(time, margin, direction, *, criterion: str, min_separation: float = 1.0) -> list[MiiEvent]:
    """Events of a signed margin (positive past the limit): runs of samples past it, merged.

    A run that starts less than ``min_separation`` s after the previous run's
    start joins that run's event (so the count is
    `diagrams.studies.operability.count_interruptions` of ``margin <= 0``).
    direction: (N,) `DIRECTIONS` indices.
    """
    t = np.asarray(time, float)
    m = np.asarray(margin, float)
    d = np.asarray(direction)
    outside = m > 0
    edges = np.flatnonzero(np.diff(np.concatenate(([0], outside.astype(np.int8), [0]))))
    runs = list(zip(edges[::2], edges[1::2]))  # [first, after)
    groups, last = [], -np.inf
    for first, after in runs:
        if t[first] - last >= min_separation or not groups:
            groups.append([first, after])
        else:
            groups[-1][1] = after
        last = t[first]
    events = []
    for first, after in groups:
        peak = first + int(np.argmax(m[first:after]))
        events.append(MiiEvent(start=float(t[first]), end=float(t[after - 1]), time=float(t[peak]),
                                direction=DIRECTIONS[int(d[peak])], margin=float(m[peak]), criterion=criterion))
    return events


def graham_events(estimators: ForceEstimators, *, min_separation: float = 1.0) -> dict[str, list[MiiEvent]]:
    """Graham's tipping and sliding events of a record: ``{"tipping": [...], "sliding": [...]}``.

    Tipping: the rigid body's centre of force (module docstring) against
    Graham's stance, ``+-(l/h) h`` fore-aft and sideways about the point
    below the CoM (margin in m).  Sliding: the larger of the two friction
    demands past the coefficient (margin in friction ratio); its direction
    is the way the person would slide, against the shear the deck cannot
    give.  The two are counted separately (their rates are added, as the
    literature adds them).
    """
    c = estimators.criteria
    margin, direction = rectangle_margin(estimators.rigid_centre_of_force, forward=c.stance_half_length,
                                         backward=c.stance_half_length, half_width=c.stance_half_width)
    tipping = detect_events(estimators.time, margin, direction, criterion="tipping", min_separation=min_separation)
    demand = estimators.friction_demand
    axis = np.argmax(np.abs(demand), axis=1)
    largest = demand[np.arange(demand.shape[0]), axis]
    # the deck pushing forward (+x) and failing: the person slides backward; left (+y): slides right
    slide_direction = np.where(axis == 0, np.where(largest > 0, 1, 0), np.where(largest > 0, 3, 2))
    sliding = detect_events(estimators.time, np.abs(largest) - c.friction, slide_direction, criterion="sliding",
                            min_separation=min_separation)
    return {"tipping": tipping, "sliding": sliding}


# ---------------------------------------------------------------------------
# Predicted against observed
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class EventMatch:
    """Predicted MII times against observed ones (`match_events`).

    Attributes:
        hits: ((predicted, observed), ...) s, pairs within the window.
        misses: observed times with no prediction.
        false_alarms: predicted times with no observation.
        window: (earliest, latest) s of ``observed - predicted`` for a hit.
    """

    hits: tuple
    misses: tuple
    false_alarms: tuple
    window: tuple

    @property
    def hit_rate(self) -> float:
        """Hits per observed event (nan with none observed)."""
        observed = len(self.hits) + len(self.misses)
        return len(self.hits) / observed if observed else float("nan")

    @property
    def precision(self) -> float:
        """Hits per predicted event (nan with none predicted)."""
        predicted = len(self.hits) + len(self.false_alarms)
        return len(self.hits) / predicted if predicted else float("nan")


def match_events(predicted, observed, *, window: tuple = (-0.5, 2.0)) -> EventMatch:
    """Pair predicted and observed MII times one to one: a hit when ``observed - predicted`` lies in ``window`` (s).

    The default window lets a step follow the predicted loss of balance by
    up to 2 s (a step's peak foot speed comes some tenths of a second after
    its start, and people step late) and precede it by 0.5 s (the model's
    exit is a threshold crossing of a smooth signal, the person may react
    to its rise).  Matching runs through the observed events in time order
    and takes the earliest unmatched prediction in the window, which gives
    the largest number of hits for a window that is an interval.
    """
    predicted = np.sort(np.asarray(predicted, float).ravel())
    observed = np.sort(np.asarray(observed, float).ravel())
    early, late = window
    if not early <= late:
        raise ParameterError(f"window must be (earliest, latest) with earliest <= latest, got {window!r}",
                             name="window", expected="(earliest, latest) s with earliest <= latest")
    used = np.zeros(predicted.size, bool)
    hits, misses = [], []
    for t in observed:
        candidates = np.flatnonzero(~used & (t - predicted >= early) & (t - predicted <= late))
        if candidates.size:
            k = candidates[0]
            used[k] = True
            hits.append((float(predicted[k]), float(t)))
        else:
            misses.append(float(t))
    return EventMatch(hits=tuple(hits), misses=tuple(misses),
                      false_alarms=tuple(float(x) for x in predicted[~used]), window=(float(early), float(late)))


def stepping_comparison(predicted, time, left_ankle, right_ankle, *, window: tuple = (-0.5, 2.0),
                        **detect_options):
    """Predicted MII times (s, or `MiiEvent`s) against the stepping events of a motion capture.

    time (N,) s, left_ankle and right_ankle (N, 3) m in S on the same clock
    as ``predicted``; ``detect_options`` go to
    `data_io.analysis.mii.detect_stepping_events`.  Only the MII candidates
    count (`data_io.analysis.mii.label_stepping_events`: a step away from the
    foot's stance place; a step back towards it is a repositioning), each at
    its peak speed.  Returns ``(EventMatch, the stepping events counted as MIIs)``.
    """
    times = [e.start if isinstance(e, MiiEvent) else float(e) for e in predicted]
    steps = stepping_events(time, left_ankle, right_ankle, **detect_options)
    counted = [step for step in steps if step.kind == "mii"]
    return match_events(times, [step.time for step in counted], window=window), counted


def capture_support(processed, *, ankle_height: float | None = None):
    """A trial's base of support about the ankles' midpoint A, person frame P, measured from its motion capture.

    A `diagrams.studies.operability.BaseOfSupportRectangle`: each foot's
    stance place (`data_io.analysis.mii.stance_places`), A their midpoint;
    over the frames `ProcessedTrial.capture_inside` keeps, the medians in P of
    the toe tips' (iPi ``LToe_End``, ``RToe_End``) and the balls' (``LToe``,
    ``RToe``) forward distances from A give the foot length ``(tip - ball) /
    (1 - 0.73)`` (the ball at 0.73 of the foot's length from the heel) and so
    the heel; the half-width is half the ankles' distance plus half a foot's
    width (Winter's 0.055 H / 0.152 H of its length).  ``ankle_height``: A
    above the deck (default: the ankles' median height above ``deck_height``).
    """
    frames = processed.capture_inside()
    places = stance_places(processed.ankles[:, 0], processed.ankles[:, 1])
    A = places.mean(axis=0)
    R = person_rotation(processed.direction)[:2, :2]  # columns: P's x and y in S

    def forward(name):
        joint = processed.joints[IPI_JOINT_MAP.resolve(name) if name in IPI_JOINT_MAP.joints else name]
        return float(np.median((joint[frames, :2] - A) @ R[:, 0]))

    tips = np.mean([forward("LToe_End"), forward("RToe_End")])
    balls = np.mean([forward("LToe"), forward("RToe")])
    length = (tips - balls) / (1.0 - _BALL_FROM_HEEL)
    lateral = abs(float((places[0] - places[1]) @ R[:, 1]))
    if ankle_height is None:
        ankle_height = float(np.median(processed.ankles[frames, :, 2]) - processed.deck_height)
    return BaseOfSupportRectangle(toe=float(tips), heel=float(length - tips),
                                  half_width=0.5 * lateral + 0.5 * _FOOT_WIDTH_PER_LENGTH * length,
                                  ankle_height=ankle_height)


def _model_cof(result, ankle_height: float) -> np.ndarray:
    return sole_centre_of_force(result.ankle_moment_person_frame, reaction_force_person_frame(result),
                                ankle_height=ankle_height)


def predicted_mii_events(result, support, *, start: float = 0.0, offset=(0.0, 0.0),
                         min_separation: float = MII_REFRACTORY) -> list[MiiEvent]:
    """The model's MIIs of a simulated trial: its centre of force at the sole leaving ``support``.

    result: a `TrialResult`; support: a `BaseOfSupportRectangle` or
    `BaseOfSupportPolygon` about the model's ankle (its ``ankle_height``
    places the sole); ``start``: s added to the result's times (the clock of
    the comparison); ``offset``: (x, y) m added to the centre of force, P
    (`trial_mii_comparison`'s stance offset).  Exits less than
    ``min_separation`` s apart merge (`detect_events`).
    """
    cof = _model_cof(result, support.ankle_height) + np.asarray(offset, float)
    margin, side = support.margin(cof)
    return detect_events(np.asarray(result.time, float) + start, margin, side, criterion="model",
                         min_separation=min_separation)


def observed_mii_steps(processed, *, span: tuple | None = None) -> list:
    """The MII-candidate steps of a processed trial's motion capture (AHRS clock), within ``span`` (s) if given.

    ``processed.steps`` (`data_io.analysis.mii.stepping_events` on the BVH
    ankles, found once by the processing); the repositioning steps are left
    out.
    """
    return [s for s in processed.steps if s.kind == "mii" and (span is None or span[0] <= s.start <= span[1])]


@dataclass(frozen=True)
class TrialMiiComparison:
    """One trial's predicted MIIs against its observed steps (`trial_mii_comparison`), AHRS clock.

    Attributes:
        predicted: the model's `MiiEvent`s.
        observed: the MII-candidate `data_io.analysis.mii.SteppingEvent`s.
        match: the `EventMatch` of their start times.
        support: the base of support the model was judged against.
        span: (start, end) s, the simulated span.
        offset: (x, y) m, P, added to the model's centre of force (`recorded_cof_offset`, or 0).
    """

    predicted: tuple
    observed: tuple
    match: EventMatch
    support: object
    span: tuple
    offset: tuple = (0.0, 0.0)

    @property
    def time_errors(self) -> np.ndarray:
        """(hits,) s, observed step start minus predicted exit of each hit."""
        return np.array([o - p for p, o in self.match.hits], float)

    def summary(self) -> dict:
        errors = self.time_errors
        return {"predicted": len(self.predicted), "observed": len(self.observed), "hits": len(self.match.hits),
                "misses": len(self.match.misses), "false_alarms": len(self.match.false_alarms),
                "mean_delay_s": float(errors.mean()) if errors.size else float("nan")}


def recorded_cof_offset(response, result, ankle_height: float) -> np.ndarray:
    """(2,) m, P: the recorded mean centre of force at the sole minus the model's, over the compared frames.

    The recorded one is inverse dynamics' (``TrialResponse.ankle_moment`` and
    ``reaction_force`` of the recorded motion, about A), at the response's
    valid frames inside the simulated span; the model's is interpolated at
    the same instants.  The identified model balances its CoM over its ankle
    A (its controller's error is the CoM's angle over A), while a person
    stands with the CoM a few centimetres ahead of the ankles (quiet stance;
    the synthetic subjects by ``ankle_set_back``, 5 cm): the model's centre of
    force sways about a place that is not the person's.
    """
    frames = np.flatnonzero(response.valid)
    t0 = response.time[frames[0]]
    frames = frames[response.time[frames] - t0 <= result.time[-1] + 1e-9]
    direction = response.params.direction
    recorded = sole_centre_of_force(ship_to_person(response.ankle_moment[frames], direction),
                                    ship_to_person(response.reaction_force[frames], direction),
                                    ankle_height=ankle_height)
    model = _model_cof(result, ankle_height)
    t = response.time[frames] - t0
    at = np.column_stack([np.interp(t, result.time, model[:, k]) for k in range(2)])
    return recorded.mean(axis=0) - at.mean(axis=0)


def trial_mii_comparison(processed, response, result, *, support=None, window: tuple = MII_WINDOW,
                         stance_offset: bool = True) -> TrialMiiComparison:
    """A trial's predicted MII times against the steps found in its motion capture (module docstring).

    processed: the `ProcessedTrial`; response, result: its `TrialResponse`
    and the `TrialResult` simulated from it
    (`sysid.identification.predict_response`, as
    `sysid.pipeline.simulate_trials` does); the simulation starts
    at the response's first valid frame.  support: default
    `capture_support` of the trial.  window: s, `match_events`'.
    stance_offset: move the model's centre of force by `recorded_cof_offset`
    (the person's mean stance, measured; the model's sway about it predicts)
    before judging it; False: the model's own.
    """
    frames = np.flatnonzero(response.valid)
    t0 = float(response.time[frames[0]])
    span = (t0, t0 + float(result.time[-1]))
    support = capture_support(processed) if support is None else support
    offset = recorded_cof_offset(response, result, support.ankle_height) if stance_offset else np.zeros(2)
    predicted = predicted_mii_events(result, support, start=t0, offset=offset)
    observed = observed_mii_steps(processed, span=span)
    match = match_events([e.start for e in predicted], [s.start for s in observed], window=window)
    return TrialMiiComparison(predicted=tuple(predicted), observed=tuple(observed), match=match, support=support,
                              span=span, offset=tuple(float(x) for x in offset))
