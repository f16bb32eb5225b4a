"""Parameters of the four-link ship-deck pendulum (thesis chapter 4).

One frozen dataclass per link (`LinkParameters`) and one for the whole model
(`PendulumParameters`).  The same object builds the matrix-Kane plant
(`diagrams.systems.kane_plant.KanePlant`) and its MultibodyPlant twin
(`diagrams.systems.multibody_twin.MultibodyTwin`), so their numbers cannot drift apart.

Symbols: the one table of frames and points
-------------------------------------------
Every module of the package refers to this table instead of restating it.
Thesis numbers (Figure 4.1, section 4.3) first, then the monogram letter used
in code and docstrings (Drake's notation: ``R_WS`` is the orientation of S in
W, ``p_OG_S`` the position of G from O expressed in S, ``w_WS_S`` an angular
velocity):

=========  ======  ==========================================================
thesis     code    meaning
=========  ======  ==========================================================
0          W       inertial frame, Z up; gravity ``(0, 0, -gravity)``
1          S       ship frame, body-fixed, origin O; X to the bow, Y to port,
                   Z up; ``R_WS`` from the ship's Bryant angles theta^1
2          P       person frame, fixed to the ship, origin O, turned from S
                   by ``direction`` about +Z (0 faces the bow, pi/2 faces port)
3..6       L1..L4  link frames: shank, thigh, trunk with arms, head; origin at
                   the link's proximal joint, turned from the parent (P for
                   the shank) by the joint's Bryant angles
O          O       deck point where the person stands = the ankle joint (the
                   plants' reaction force acts at O, moments are about O)
--         J1..J4  joint points: ankle (= O), knee, hip, neck; J5 the top of
                   the head
r^k        com     link k's proximal joint to its CoM G_k, in L_k
q^k        joint_to_joint  link k's proximal to distal joint, in L_k
G          G       whole-body centre of mass (``com_position``: p_OG in P)
=========  ======  ==========================================================

Rotation matrices: ``R_JK = Rx(theta_1) @ Ry(theta_2) @ Rz(theta_3)`` (Bryant
angles about X, Y', Z'', eqs. 4.1-4.4) maps column vectors expressed in K to
J (``v_J = R_JK @ v_K``).  The thesis writes the same matrix as R^{JK} acting
on row vectors, ``v_K = v_J R^{JK}`` (eq. 4.5); the entries are identical.
The formulas (R, E(theta) with ``w_rel = E theta_dot``, T = E^-1 of eq. 4.60)
are written once, in `data_io.kinematics`.

Each link's vectors are in its own frame: ``com`` is r^k, ``joint_to_joint``
is q^k, ``inertia`` the principal moments about the CoM along the link axes.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from data_io.anthropometry import WINTER, AnthropometricTable  # the package's one Winter table
from data_io.checks import GRAVITY_LIMIT, MASS_RANGE, STATURE_RANGE, check_parameter
from data_io.errors import ParameterError
from data_io.frames import GRAVITY  # the thesis' g (eq. 4.45), the package's one value

#: Largest |coordinate| of a link's vectors (com, joint_to_joint), m: a link longer than a
#: person is a unit mistake (mm for m).
LINK_LENGTH_LIMIT = 10.0
#: Largest principal moment of a link, kg m^2: a 500 kg, 10 m rod about its end is 1.7e4.
LINK_INERTIA_LIMIT = 1e5
#: Largest |direction|, rad (a hundred turns): beyond it cos and sin lose digits.
DIRECTION_LIMIT = 200 * np.pi

JOINT_NAMES = ("ankle", "knee", "hip", "neck")
AXIS_NAMES = ("roll", "pitch", "yaw")
#: Names of the twelve pendulum DOF, in state order: joint-major, X-Y-Z minor.
DOF_NAMES = tuple(f"{j}_{a}" for j in JOINT_NAMES for a in AXIS_NAMES)


def _dof_mask(*names: str) -> tuple[bool, ...]:
    unknown = set(names) - set(DOF_NAMES)
    if unknown:
        raise ValueError(f"unknown DOF names {sorted(unknown)}; expected names from {DOF_NAMES}")
    return tuple(name in names for name in DOF_NAMES)


#: Locking patterns (section 4.4.8).  True marks a free DOF.
ALL_FREE = tuple([True] * 12)
#: The controlled model of chapter 5: ankle roll and pitch, knee pitch, hip
#: roll and pitch, neck roll and pitch.
CONTROLLED = _dof_mask("ankle_roll", "ankle_pitch", "knee_pitch", "hip_roll", "hip_pitch",
                       "neck_roll", "neck_pitch")
#: PSM3D: a single rigid link on a two-DOF ankle.
PSM3D = _dof_mask("ankle_roll", "ankle_pitch")
#: GRM3D: a rigid person, every joint locked; the plant has no state.
GRM3D = tuple([False] * 12)
#: Planar (sagittal) four-link pendulum: pitch at every joint.
PLANAR = _dof_mask("ankle_pitch", "knee_pitch", "hip_pitch", "neck_pitch")


@dataclass(frozen=True)
class LinkParameters:
    """Mass properties and geometry of one link, in the link's own frame."""

    name: str
    mass: float  # kg
    com: tuple[float, float, float]  # m, r^k: proximal joint to CoM, link frame
    joint_to_joint: tuple[float, float, float]  # m, q^k: proximal to distal joint, link frame
    inertia: tuple[float, float, float]  # kg m^2, principal (Ixx, Iyy, Izz) about the CoM, link axes

    def __post_init__(self):
        limits = {"com": LINK_LENGTH_LIMIT, "joint_to_joint": LINK_LENGTH_LIMIT, "inertia": LINK_INERTIA_LIMIT}
        for name, limit in limits.items():
            try:
                value = tuple(float(x) for x in getattr(self, name))
            except (TypeError, ValueError):
                value = ()
            if len(value) != 3 or not np.all(np.isfinite(value)) or max(abs(x) for x in value) > limit:
                raise ParameterError(f"link {self.name!r}: {name} is {getattr(self, name)!r}", name=name,
                                     expected=f"three finite numbers within +-{limit:g} (SI)")
            object.__setattr__(self, name, value)
        mass = float(self.mass) if isinstance(self.mass, (int, float, np.floating, np.integer)) else np.nan
        if not (np.isfinite(mass) and 0 < mass <= MASS_RANGE[1]):
            raise ParameterError(f"link {self.name!r}: mass must be positive (kg), got {self.mass!r}", name="mass",
                                 expected=f"a finite mass in (0, {MASS_RANGE[1]:g}] kg")
        object.__setattr__(self, "mass", mass)
        Ixx, Iyy, Izz = self.inertia
        slack = 1e-12 * (Ixx + Iyy + Izz)  # a slender-limb link sits on the edge (Ixx = Iyy + Izz) up to rounding
        if min(self.inertia) < 0 or Ixx + Iyy + slack < Izz or Iyy + Izz + slack < Ixx or Izz + Ixx + slack < Iyy:
            raise ValueError(f"link {self.name!r}: principal inertia {self.inertia} kg m^2 violates "
                             "the triangle inequality (not a physical rigid body)")


@dataclass(frozen=True)
class PendulumParameters:
    """The whole model: four links, gravity, standing direction, free DOF."""

    links: tuple[LinkParameters, LinkParameters, LinkParameters, LinkParameters]
    gravity: float = GRAVITY  # m/s^2, magnitude, acting along inertial -Z (eq. 4.45)
    direction: float = 0.0  # rad, `dir`: frame 2 from the ship frame about +Z (pi/2 faces port)
    free: tuple[bool, ...] = CONTROLLED  # which of DOF_NAMES are free (section 4.4.8)

    def __post_init__(self):
        if len(self.links) != 4 or not all(isinstance(link, LinkParameters) for link in self.links):
            raise ParameterError(f"{len(self.links)} links", name="links",
                                 expected="four LinkParameters (shank, thigh, trunk, head)")
        # gravity 0 is the gravity-free validation models' (Table 4.6); negative never (-Z is down)
        object.__setattr__(self, "gravity", check_parameter(self.gravity, "gravity", 0.0, GRAVITY_LIMIT, "m/s^2"))
        object.__setattr__(self, "direction", check_parameter(self.direction, "direction", -DIRECTION_LIMIT,
                                                              DIRECTION_LIMIT, "rad"))
        free = tuple(bool(f) for f in self.free)
        if len(free) != 12:
            raise ValueError(f"`free` must have 12 entries (DOF_NAMES), got {len(free)}")
        object.__setattr__(self, "free", free)
        object.__setattr__(self, "links", tuple(self.links))

    @property
    def total_mass(self) -> float:
        return float(sum(link.mass for link in self.links))

    @property
    def free_dof_names(self) -> tuple[str, ...]:
        return tuple(n for n, f in zip(DOF_NAMES, self.free) if f)

    @property
    def num_free(self) -> int:
        return int(sum(self.free))

    def with_free(self, free) -> "PendulumParameters":
        return dataclasses.replace(self, free=tuple(free))

    def with_direction(self, direction: float) -> "PendulumParameters":
        return dataclasses.replace(self, direction=float(direction))

    def stature(self, table: AnthropometricTable = WINTER) -> float:
        """The person's stature (m), sole to the top of the head, standing upright.

        The links' lengths give the top of the head above the ankle; the ankle
        stands ``table.ankle_height`` of the stature above the sole (Winter's
        segment table, as :func:`human_like` builds the shank), so the stature
        is their sum over ``1 - table.ankle_height``: exactly the ``height`` a
        :func:`human_like` model was made from
        (``tests/test_parameters.py::test_the_stature_is_the_height_a_model_was_made_from``).
        """
        return sum(link.joint_to_joint[2] for link in self.links) / (1.0 - table.ankle_height)

    def upright_com_height(self) -> float:
        """Height of the whole-body CoM above the ankle when upright, m."""
        z = 0.0
        total = 0.0
        for link in self.links:
            total += link.mass * (z + link.com[2])
            z += link.joint_to_joint[2]
        return total / self.total_mass


# --------------------------------------------------------------------------
# Factories
# --------------------------------------------------------------------------

#: Table 4.1, single segment (PSM3D / GRM3D).
SINGLE_SEGMENT_MASS = 78.0  # kg
SINGLE_SEGMENT_LENGTH = 1.74  # m
SINGLE_SEGMENT_INERTIA = (47.2, 47.2, 1.00)  # kg m^2 about the CoM


def equal_link_inertia(single_inertia: float, link_mass: float, link_length: float) -> float:
    """Roll/pitch inertia of each of four equal links equivalent to one segment.

    Eqs. 4.65-4.67: four links of mass m and length L stacked, CoMs at L/2,
    3L/2, ... give I_G = 4 I + 20 m l^2 about the whole CoM with l = L/2, so
    I = I_G / 4 - 5 m l^2.
    """
    half = link_length / 2.0
    return single_inertia / 4.0 - 5.0 * link_mass * half**2


def four_equal_links(*, free=ALL_FREE, direction: float = 0.0,
                     gravity: float = GRAVITY) -> PendulumParameters:
    """The 4BAR model of Table 4.1: four equal links equivalent to the single segment."""
    m = SINGLE_SEGMENT_MASS / 4.0
    length = SINGLE_SEGMENT_LENGTH / 4.0
    Ixx, Iyy, Izz = SINGLE_SEGMENT_INERTIA
    inertia = (equal_link_inertia(Ixx, m, length), equal_link_inertia(Iyy, m, length), Izz / 4.0)
    links = tuple(LinkParameters(name, m, (0.0, 0.0, length / 2), (0.0, 0.0, length), inertia)
                  for name in ("shank", "thigh", "trunk", "head"))
    return PendulumParameters(links=links, gravity=gravity, direction=direction, free=free)


def single_segment(*, free=PSM3D, direction: float = 0.0,
                   gravity: float = GRAVITY) -> PendulumParameters:
    """PSM3D / GRM3D: the single segment of Table 4.1 as link 1.

    Links 2-4 are locked in every pattern this factory accepts and carry a
    negligible mass (1e-9 of the person) so that the four-link machinery holds.
    """
    if any(free[3:]):
        raise ValueError("single_segment: only the ankle DOF may be free")
    L = SINGLE_SEGMENT_LENGTH
    shank = LinkParameters("segment", SINGLE_SEGMENT_MASS, (0.0, 0.0, L / 2), (0.0, 0.0, L), SINGLE_SEGMENT_INERTIA)
    tiny = 1e-9 * SINGLE_SEGMENT_MASS
    filler = tuple(LinkParameters(f"massless_{i}", tiny, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (tiny, tiny, tiny))
                   for i in range(3))
    return PendulumParameters(links=(shank,) + filler, gravity=gravity, direction=direction, free=free)


def _point_inertia(mass, position, gyration_xyz):
    """Inertia about the origin of a segment at `position` with radii of gyration (kx, ky, kz)."""
    p = np.asarray(position, float)
    I_cm = mass * np.diag(np.square(gyration_xyz))
    return I_cm + mass * (p @ p * np.eye(3) - np.outer(p, p))


def human_like(height: float = 1.75, mass: float = 78.0, *, free=CONTROLLED, direction: float = 0.0,
               gravity: float = GRAVITY, table: AnthropometricTable = WINTER) -> PendulumParameters:
    """A human-like four-link model from stature (m) and body mass (kg).

    Segments are grouped into links as in Table 5.1.  Limbs are slender
    (transverse radius of gyration from Winter, none about their own axis),
    left and right limbs sit symmetrically about the link axis, the feet's
    mass sits at the ankle (they rest on the deck), the trunk is an elliptic
    cylinder of the stated semi-axes, the head-and-neck is treated as a
    sphere-like body with Winter's radius of gyration about all axes.  For
    1.75 m and 78 kg the whole-body CoM is 0.94 m above the ankle.
    """
    height = check_parameter(height, "height", *STATURE_RANGE, "m")
    mass = check_parameter(mass, "mass", *MASS_RANGE, "kg")
    H, M, t = float(height), float(mass), table
    half_hip = 0.25 * t.hip_width * H
    half_shoulder = 0.5 * t.shoulder_width * H

    def link(name, segments, length):
        """segments: (mass fraction, position from proximal joint (3,), radii of gyration (3,))."""
        masses = np.array([s[0] * M for s in segments])
        positions = np.array([s[1] for s in segments], float)
        m = masses.sum()
        com = (masses[:, None] * positions).sum(0) / m
        inertia = sum(_point_inertia(mi, p - com, k) for mi, (_, p, k) in zip(masses, segments))
        off = inertia - np.diag(np.diag(inertia))
        assert np.max(np.abs(off)) < 1e-12 * np.max(np.abs(inertia)), "link inertia is not principal along the link axes"
        return LinkParameters(name, float(m), tuple(com), (0.0, 0.0, length), tuple(np.diag(inertia)))

    L1 = (t.knee_height - t.ankle_height) * H
    L2 = (t.hip_height - t.knee_height) * H
    L3 = (t.shoulder_height - t.hip_height) * H
    L4 = (1.0 - t.shoulder_height) * H
    shank_z = (1.0 - t.shank_com) * L1  # Table 3.2 measures from the knee (proximal)
    thigh_z = (1.0 - t.thigh_com) * L2
    ks, kt = t.shank_gyration * L1, t.thigh_gyration * L2
    shank = link("shank", [(t.shank_mass, (0, y, shank_z), (ks, ks, 0.0)) for y in (half_hip, -half_hip)]
                 + [(t.foot_mass, (0, y, 0.0), (0.0, 0.0, 0.0)) for y in (half_hip, -half_hip)], L1)
    thigh = link("thigh", [(t.thigh_mass, (0, y, thigh_z), (kt, kt, 0.0)) for y in (half_hip, -half_hip)], L2)
    a, b = t.trunk_half_width * H, t.trunk_half_depth * H
    trunk_k = (np.sqrt(L3**2 / 12 + a**2 / 4), np.sqrt(L3**2 / 12 + b**2 / 4), np.sqrt((a**2 + b**2) / 4))
    ua_len, fa_len = t.upper_arm_length * H, t.forearm_length * H
    ua_z = L3 - t.upper_arm_com * ua_len
    fa_z = L3 - ua_len - t.forearm_hand_com * fa_len
    kua, kfa = t.upper_arm_gyration * ua_len, t.forearm_hand_gyration * fa_len
    trunk = link("trunk", [(t.trunk_mass, (0, 0, t.trunk_com * L3), trunk_k)]
                 + [(t.upper_arm_mass, (0, y, ua_z), (kua, kua, 0.0)) for y in (half_shoulder, -half_shoulder)]
                 + [(t.forearm_hand_mass, (0, y, fa_z), (kfa, kfa, 0.0)) for y in (half_shoulder, -half_shoulder)], L3)
    kh = t.head_gyration * (t.ear_canal_height - t.shoulder_height) * H
    head = link("head", [(t.head_mass, (0, 0, (t.ear_canal_height - t.shoulder_height) * H), (kh, kh, kh))], L4)
    return PendulumParameters(links=(shank, thigh, trunk, head), gravity=gravity, direction=direction, free=free)
