"""Virtual subjects of a synthetic sea trial: a body, the way it balances, and the four-link model built from it.

The thesis ("Prediction of Human Postural Response in Shipboard Environments
using Multibody Dynamics and Sensory-based Control") reduces each subject to a
four-link inverted pendulum (Table 5.1: lower legs and feet, upper legs,
trunk and arms, head) whose links are sums of the body segments of Table 3.2.
A :class:`VirtualSubject` goes the other way: its :class:`Body` is a set of
iPi skeleton joints (the names of Table 3.2) placed in the four link frames,
and the model's links are computed from those joints with Table 3.2's
proximal fractions and mass fractions (eqs. 3.12-3.13, the table
:data:`data_io.analysis.body_com.BODY_SEGMENTS` that the processing uses).
So a motion-capture file written from the links' motion
(:mod:`data_io.synthetic.motion_capture`) gives back, through
:func:`data_io.analysis.body_com.centers_of_mass`, exactly the model's link
and whole-body centres of mass.

Frames (the symbol table of ``diagrams.parameters``): the person frame P
(X forward, Y left, Z up), the link frames L1..L4 with origins at the model's
joints J1 = O (the model's ankle: at the height of the ankle-joint centres,
midway between them and ``ankle_set_back`` in front of them, below the
upright CoM, as quiet standing has it), J2 (midway between the knees), J3
(midway between the hip-joint centres) and J4 (the neck joint, at shoulder
height: iPi's ``Neck``). Upright, every link frame is
P translated. Positions of joints in a link frame are in m.

Where the body departs from a real one, on purpose:

- Mass fractions are Table 3.2's for everyone: the processing assumes them,
  so a spread in them would be an error of the processing's assumption, not
  of the instruments. Person-to-person spread is in the lengths, widths,
  posture (arms held forward for the clipboard task of thesis section 2.4),
  foot geometry and radii of gyration.
- The feet are part of link 1, as in the model: they turn with the shank
  about O. A real foot stays on the deck; here a 3 deg ankle roll lifts one
  ankle by about 8 mm. The deck reaction is still split between two feet on
  the deck (:mod:`data_io.synthetic.deck_reaction`).
- iPi's ``LowerSpine`` sits at the root ``Hip``, at J3: the one point that
  both the thighs (link 2) and the spine (link 3) keep under the model's hip
  roll and pitch, so that every bone of the skeleton keeps its length.
- The plants take principal inertias along the link axes, so the model's
  links keep the diagonal of each link's inertia: the x-z products of the
  feet (ahead of and below the ankles, link 1) and of the forearms held
  forward (link 3) are dropped. They are 10-20 % of the smallest diagonal
  moment (:attr:`LinkProperties.largest_product_ratio`); no instrument sees
  an inertia, and the truth files hold the model's (diagonal) links.

Balance (:class:`Balance`): the sensory controller's roll and pitch gains k1,
k2 (eq. 5.27), its rate factor (the damping, s) and error reference, and, for
the persons who balance unlike the model (``kind="off_model"``), a neural
delay, motor noise and an intrinsic joint damping
(``diagrams.studies.synthetic.balance``).

:func:`draw_subject` draws a subject from :class:`SubjectSpread`; the model's
parameters (``diagrams.parameters.PendulumParameters``) are built from
:func:`link_properties` by the generator, ``diagrams.studies.synthetic.subjects.pendulum_parameters``
(``data_io`` never imports ``diagrams``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from data_io.analysis.body_com import BODY_SEGMENTS, IPI_JOINT_MAP
from data_io.anthropometry import WINTER
from data_io.errors import ParameterError
from data_io.frames import GRAVITY

__all__ = [
    "BALANCE_KINDS",
    "ERROR_REFERENCES",
    "FOOT_GYRATION",
    "LIMB_LONGITUDINAL_GYRATION",
    "LINK_NAMES",
    "Balance",
    "Body",
    "LinkProperties",
    "SubjectSpread",
    "VirtualSubject",
    "body_points",
    "draw_subject",
    "link_properties",
    "segment_inertia",
]

LINK_NAMES = ("shank", "thigh", "trunk", "head")  # links 1..4, Table 5.1
BALANCE_KINDS = ("model", "off_model")
ERROR_REFERENCES = ("ship_vertical", "acceleration_vector")

FOOT_GYRATION = 0.475  # of the segment length, foot about its CoM: Winter, Biomechanics and Motor Control, Table 4.1
LIMB_LONGITUDINAL_GYRATION = 0.12  # of the segment length, about a limb's own axis: assumed (Winter lists none)


@dataclass(frozen=True)
class Body:
    """The geometry and mass of one subject, standing upright; lengths in m, angles in rad, mass in kg.

    Heights are along the person's Z from the deck; lateral widths are
    between the left and right joint centres.
    """

    mass: float  # kg
    ankle_height: float  # m, ankle-joint centres (iPi LFoot/RFoot) above the deck; J1 = O is at this height
    shank_length: float  # m, J1 to J2 (ankle to knee height)
    thigh_length: float  # m, J2 to J3 (knee to hip-joint centre)
    trunk_length: float  # m, J3 to J4 (hip-joint centre to the neck joint at shoulder height)
    head_joint_height: float  # m, J4 to iPi's Head joint (ear canal: Winter's head-and-neck CoM, Table 3.2)
    head_height: float  # m, J4 to the top of the head (J5)
    hip_width: float  # m, between the hip-joint centres (iPi LThigh, RThigh)
    stance_width: float  # m, between the ankle-joint centres
    shoulder_width: float  # m, between the shoulder joints (iPi LShoulder, RShoulder)
    upper_arm_length: float  # m, shoulder to elbow
    forearm_length: float  # m, elbow to wrist
    hand_length: float  # m, wrist to fingertip
    arm_forward_angle: float  # rad, upper arm from the vertical, forward
    elbow_flexion: float  # rad, forearm from the upper arm's line, forward (clipboard held)
    trunk_half_width: float  # m, lateral semi-axis of the elliptic-cylinder trunk
    trunk_half_depth: float  # m, fore-aft semi-axis
    foot_length: float  # m, heel to toe tip
    foot_width: float  # m
    ankle_from_heel: float  # fraction of the foot length from the heel to the ankle (its place in the insole)
    toe_out: float  # rad, each foot's axis turned outward from the person's forward
    ankle_set_back: float  # m, the ankle-joint centres behind O (O is below the upright CoM, mid-foot)
    ball_height: float  # m, iPi's Toe joint (the ball of the foot) above the deck
    gyration_scale: float  # multiplies every radius of gyration (person-to-person spread)

    @property
    def stature(self) -> float:
        """m, deck to the top of the head."""
        return self.ankle_height + self.shank_length + self.thigh_length + self.trunk_length + self.head_height

    @property
    def knee_width(self) -> float:
        """m between the knees: the straight line from ankle to hip-joint centre at knee height."""
        s = self.shank_length / (self.shank_length + self.thigh_length)
        return self.stance_width + s * (self.hip_width - self.stance_width)

    def foot_axis(self, side: str) -> np.ndarray:
        """(3,) unit vector from the heel to the toe of the ``"left"`` or ``"right"`` foot, person frame."""
        sign = {"left": 1.0, "right": -1.0}[side]
        return np.array([np.cos(self.toe_out), sign * np.sin(self.toe_out), 0.0])


@dataclass(frozen=True)
class Balance:
    """How a subject balances: the sensory controller's gains (thesis section 5.5) and, off-model, more.

    ``kind="model"``: the package's sensory controller with these gains.
    ``kind="off_model"``: the same law seen through a neural delay, plus motor
    noise and an undelayed intrinsic joint damping
    (``diagrams.studies.synthetic.balance``).
    """

    roll_gain: float  # N m/rad, k1 (eq. 5.27)
    pitch_gain: float  # N m/rad, k2
    rate_factor: float  # s, the error-rate gain relative to the angle gain (eq. 5.27): the damping
    error_reference: str  # "ship_vertical" or "acceleration_vector" (diagrams.systems.controllers)
    kind: str = "model"
    neural_delay: float = 0.0  # s, off-model: the delay of the sensory law
    motor_noise: float = 0.0  # N m, off-model: RMS of the ankle's motor noise (other joints scaled by h)
    motor_noise_bandwidth: float = 2.0  # Hz, off-model: the motor noise is white noise low-passed here
    intrinsic_damping: float = 0.0  # N m s/rad, off-model: undelayed ankle damping (other joints scaled by h)

    def __post_init__(self):
        if self.kind not in BALANCE_KINDS:
            raise ParameterError(f"balance kind must be one of {BALANCE_KINDS}, got {self.kind!r}", name="kind",
                                 expected=" or ".join(map(repr, BALANCE_KINDS)))
        if self.error_reference not in ERROR_REFERENCES:
            raise ParameterError(f"error_reference must be one of {ERROR_REFERENCES}, got {self.error_reference!r}",
                                 name="error_reference", expected=" or ".join(map(repr, ERROR_REFERENCES)))
        if self.kind == "model" and (self.neural_delay or self.motor_noise or self.intrinsic_damping):
            given = next(name for name in ("neural_delay", "motor_noise", "intrinsic_damping") if getattr(self, name))
            raise ParameterError("a kind='model' balance has no delay, motor noise or intrinsic damping", name=given,
                                 expected="0 for kind='model' (or kind='off_model')")


@dataclass(frozen=True)
class VirtualSubject:
    """One virtual person: a name, a :class:`Body` and a :class:`Balance`."""

    name: str
    body: Body
    balance: Balance


@dataclass(frozen=True)
class SubjectSpread:
    """The person-to-person spread :func:`draw_subject` draws from (normal unless stated; m, kg, rad).

    Means of the proportions are Winter's (:data:`data_io.anthropometry.WINTER`:
    joint heights of Drillis and Contini, radii of gyration); the spreads are
    assumptions of the size anthropometric tables report (coefficients of
    variation of 3-5 % for segment lengths).
    """

    stature: tuple[float, float] = (1.74, 0.08)  # m, mean and SD (adults, men and women)
    body_mass_index: tuple[float, float] = (25.0, 3.0)  # kg/m^2
    length_cv: float = 0.03  # relative SD of each segment length about Winter's fraction of stature
    width_cv: float = 0.05  # relative SD of the hip and shoulder widths and trunk semi-axes
    gyration_cv: float = 0.05  # relative SD of the radii of gyration (one factor per subject)
    stance_width: tuple[float, float] = (0.30, 0.04)  # m between the ankles (sea legs: wider than on land)
    arm_forward_angle: tuple[float, float] = (0.25, 0.08)  # rad
    elbow_flexion: tuple[float, float] = (1.1, 0.2)  # rad (forearms near horizontal, holding a clipboard)
    foot_length_fraction: tuple[float, float] = (0.152, 0.006)  # of stature (Winter, Fig. 4.1)
    foot_width_fraction: float = 0.37  # of the foot length
    ankle_from_heel: tuple[float, float] = (0.16, 0.26)  # uniform, fraction of the foot length
    toe_out: tuple[float, float] = (0.03, 0.20)  # rad, uniform
    ankle_set_back: tuple[float, float] = (0.05, 0.01)  # m: quiet standing puts the CoM about 5 cm ahead of the ankles
    ball_height: float = 0.015  # m
    gain_factor: tuple[float, float] = (1.15, 3.0)  # k / (m g h), log-uniform: near m g h to well above it
    # a "ship_vertical" subject's factor starts here: closer to m g h it leans over (e = -mgh / (k - mgh) phi)
    ship_vertical_min_factor: float = 1.8
    pitch_to_roll_gain: tuple[float, float] = (0.85, 1.15)  # k2 / k1, uniform
    rate_factor: tuple[float, float] = (0.10, 0.30)  # s, uniform
    # off-model persons
    neural_delay: tuple[float, float] = (0.10, 0.15)  # s, uniform
    off_model_gain_factor: tuple[float, float] = (1.6, 2.6)  # k / (m g h), log-uniform: a delayed loop needs more
    motor_noise: tuple[float, float] = (1.5, 4.0)  # N m RMS at the ankle, uniform
    intrinsic_damping_factor: tuple[float, float] = (0.03, 0.06)  # s: intrinsic ankle damping / k1, uniform


def draw_subject(rng: np.random.Generator, name: str, *, kind: str = "model", error_reference: str | None = None,
                 spread: SubjectSpread = SubjectSpread()) -> VirtualSubject:
    """A virtual subject drawn from ``spread`` with ``rng`` (same generator state, same subject).

    The gains are a factor times the model's own ``m g h`` (total mass,
    gravity, upright CoM height above the ankle, :func:`link_properties`),
    log-uniform over ``spread.gain_factor``: from near m g h to well above
    it. ``error_reference`` ``"acceleration_vector"`` aligns the CoM with the
    apparent vertical for any gain above m g h; ``"ship_vertical"`` leans the
    person downhill by ``m g h / (k - m g h)`` of the apparent vertical's
    angle (``diagrams.systems.controllers``), so its factors start at
    ``spread.ship_vertical_min_factor``. None: the reference is drawn, the
    ship's vertical with odds one half when the factor allows it.
    Off-model persons (``kind="off_model"``) reference the acceleration vector.
    """
    if kind not in BALANCE_KINDS:
        raise ParameterError(f"kind must be one of {BALANCE_KINDS}, got {kind!r}", name="kind",
                             expected=" or ".join(map(repr, BALANCE_KINDS)))
    if error_reference is not None and error_reference not in ERROR_REFERENCES:
        raise ParameterError(f"error_reference must be one of {ERROR_REFERENCES} or None, got {error_reference!r}",
                             name="error_reference", expected=" or ".join(map(repr, ERROR_REFERENCES)) + " or None")
    w = WINTER
    s = spread
    stature = float(np.clip(rng.normal(*s.stature), 1.50, 2.00))
    mass = float(np.clip(rng.normal(*s.body_mass_index), 18.0, 35.0) * stature**2)

    def length(fraction):
        return float(fraction * stature * (1.0 + s.length_cv * rng.standard_normal()))

    def width(fraction):
        return float(fraction * stature * (1.0 + s.width_cv * rng.standard_normal()))

    foot_length = float(np.clip(stature * rng.normal(*s.foot_length_fraction), 0.20, 0.29))  # the insole: 0.30 m
    body = Body(
        mass=mass,
        ankle_height=length(w.ankle_height),
        shank_length=length(w.knee_height - w.ankle_height),
        thigh_length=length(w.hip_height - w.knee_height),
        trunk_length=length(w.shoulder_height - w.hip_height),
        head_joint_height=length(w.ear_canal_height - w.shoulder_height),
        head_height=0.0,  # set below: the head's top stays above its joint
        hip_width=width(0.5 * w.hip_width),
        stance_width=float(np.clip(rng.normal(*s.stance_width), 0.18, 0.45)),
        shoulder_width=width(w.shoulder_width),
        upper_arm_length=length(w.upper_arm_length),
        forearm_length=length(w.forearm_length),
        hand_length=length(0.108),  # Winter, Fig. 4.1: wrist to fingertip
        arm_forward_angle=float(np.clip(rng.normal(*s.arm_forward_angle), 0.0, 0.6)),
        elbow_flexion=float(np.clip(rng.normal(*s.elbow_flexion), 0.5, 1.6)),
        trunk_half_width=width(w.trunk_half_width),
        trunk_half_depth=width(w.trunk_half_depth),
        foot_length=foot_length,
        foot_width=s.foot_width_fraction * foot_length,
        ankle_from_heel=float(rng.uniform(*s.ankle_from_heel)),
        toe_out=float(rng.uniform(*s.toe_out)),
        ankle_set_back=float(np.clip(rng.normal(*s.ankle_set_back), 0.02, 0.08)),
        ball_height=s.ball_height,
        gyration_scale=float(1.0 + s.gyration_cv * rng.standard_normal()),
    )
    head_joint = body.head_joint_height
    body = _replace(body, head_height=max(length(1.0 - w.shoulder_height), 1.3 * head_joint))
    props = link_properties(body)
    mgh = props.total_mass * GRAVITY * props.upright_com_height
    low, high = s.gain_factor if kind == "model" else s.off_model_gain_factor
    if kind == "off_model":
        error_reference = "acceleration_vector"
    if error_reference == "ship_vertical":
        low = max(low, s.ship_vertical_min_factor)
    factor = float(np.exp(rng.uniform(np.log(low), np.log(high))))
    chance = float(rng.uniform())
    if error_reference is not None:
        reference = error_reference
    elif kind == "model" and factor >= s.ship_vertical_min_factor and chance < 0.5:
        reference = "ship_vertical"
    else:
        reference = "acceleration_vector"
    roll_gain = factor * mgh
    pitch_gain = roll_gain * float(rng.uniform(*s.pitch_to_roll_gain))
    rate_factor = float(rng.uniform(*s.rate_factor))
    extra = {}
    if kind == "off_model":
        extra = dict(neural_delay=float(rng.uniform(*s.neural_delay)), motor_noise=float(rng.uniform(*s.motor_noise)),
                     intrinsic_damping=float(rng.uniform(*s.intrinsic_damping_factor)) * roll_gain)
    balance = Balance(roll_gain=roll_gain, pitch_gain=pitch_gain, rate_factor=rate_factor,
                      error_reference=reference, kind=kind, **extra)
    return VirtualSubject(name=name, body=body, balance=balance)


def _replace(body: Body, **changes) -> Body:
    return dataclasses.replace(body, **changes)


# ---------------------------------------------------------------------------
# The skeleton in the link frames
# ---------------------------------------------------------------------------


def body_points(body: Body) -> tuple[dict[str, np.ndarray], ...]:
    """The iPi joints (and End Sites) of each link, in that link's frame: four dicts name -> (3,) m.

    Link k's frame has its origin at the model joint J_k and is the person
    frame P when upright. Joints shared by two links (the knees, in links 1
    and 2; the root ``Hip`` and ``LowerSpine`` at J3; the ``Neck`` at J4)
    appear in both, at the same point when upright; the model's knee pitch
    and hip and neck roll and pitch keep them so. End Sites are named
    ``<Parent>_End`` as :mod:`data_io.instruments.bvh` names them.
    """
    b = body
    L1, L2, L3 = b.shank_length, b.thigh_length, b.trunk_length
    link1, link2, link3, link4 = {}, {}, {}, {}
    for side, sign in (("L", 1.0), ("R", -1.0)):
        axis = b.foot_axis("left" if side == "L" else "right")
        ankle = np.array([-b.ankle_set_back, 0.5 * sign * b.stance_width, 0.0])
        to_ball = (0.73 - b.ankle_from_heel) * b.foot_length  # the ball at 73 % of the foot length from the heel
        to_tip = (1.0 - b.ankle_from_heel) * b.foot_length
        link1[f"{side}Foot"] = ankle
        link1[f"{side}Toe"] = ankle + to_ball * axis + np.array([0.0, 0.0, b.ball_height - b.ankle_height])
        link1[f"{side}Toe_End"] = ankle + to_tip * axis + np.array([0.0, 0.0, 0.5 * b.ball_height - b.ankle_height])
        knee = np.array([0.0, 0.5 * sign * b.knee_width, 0.0])
        link1[f"{side}Shin"] = knee + np.array([0.0, 0.0, L1])
        link2[f"{side}Shin"] = knee
        link2[f"{side}Thigh"] = np.array([0.0, 0.5 * sign * b.hip_width, L2])
        shoulder = np.array([0.0, 0.5 * sign * b.shoulder_width, L3])
        upper = np.array([np.sin(b.arm_forward_angle), 0.0, -np.cos(b.arm_forward_angle)])
        fore_angle = b.arm_forward_angle + b.elbow_flexion
        fore = np.array([np.sin(fore_angle), 0.0, -np.cos(fore_angle)])
        elbow = shoulder + b.upper_arm_length * upper
        wrist = elbow + b.forearm_length * fore
        link3[f"{side}Clavicle"] = np.array([0.0, 0.04 * sign * b.shoulder_width, 0.93 * L3])
        link3[f"{side}Shoulder"] = shoulder
        link3[f"{side}Forearm"] = elbow
        link3[f"{side}Hand"] = wrist
        link3[f"{side}Hand_End"] = wrist + b.hand_length * fore
    link2["Hip"] = np.array([0.0, 0.0, L2])
    link3["Hip"] = np.zeros(3)
    link3["LowerSpine"] = np.zeros(3)
    link3["MiddleSpine"] = np.array([0.0, 0.0, 0.35 * L3])
    link3["Chest"] = np.array([0.0, 0.0, 0.70 * L3])
    link3["Neck"] = np.array([0.0, 0.0, L3])
    link4["Neck"] = np.zeros(3)
    link4["Head"] = np.array([0.0, 0.0, b.head_joint_height])
    link4["Head_End"] = np.array([0.0, 0.0, b.head_height])
    return link1, link2, link3, link4


def segment_inertia(mass: float, start: np.ndarray, end: np.ndarray, transverse: float,
                    longitudinal: float) -> np.ndarray:
    """(3, 3) kg m^2 about its CoM of a slender segment from ``start`` to ``end`` (m).

    Radii of gyration as fractions of the segment length: ``transverse``
    about every axis across it, ``longitudinal`` about its own axis.
    """
    d = np.asarray(end, float) - np.asarray(start, float)
    length = float(np.linalg.norm(d))
    u = d / length if length > 0 else np.array([0.0, 0.0, 1.0])
    kt, kl = transverse * length, longitudinal * length
    return mass * (kt**2 * (np.eye(3) - np.outer(u, u)) + kl**2 * np.outer(u, u))


@dataclass(frozen=True)
class LinkProperties:
    """The model's four links computed from a :class:`Body` (per link, in its own frame; SI).

    Attributes:
        masses: (4,) kg.
        coms: (4, 3) m, r^k: the link's proximal joint to its CoM.
        joint_to_joint: (4, 3) m, q^k: proximal to distal joint (to the head's top for link 4).
        inertias: (4, 3, 3) kg m^2 about each link's CoM, full (products included).
        segment_coms: name -> (link, (3,) m): each Table 3.2 segment's CoM (eq. 3.12) in its link's frame.
    """

    masses: np.ndarray
    coms: np.ndarray
    joint_to_joint: np.ndarray
    inertias: np.ndarray
    segment_coms: dict = field(repr=False)

    @property
    def total_mass(self) -> float:
        return float(self.masses.sum())

    @property
    def upright_com_height(self) -> float:
        """m, the whole-body CoM above O when upright."""
        z = np.concatenate([[0.0], np.cumsum(self.joint_to_joint[:3, 2])])
        return float((self.masses * (z + self.coms[:, 2])).sum() / self.total_mass)

    @property
    def largest_product_ratio(self) -> float:
        """Largest |off-diagonal| / smallest diagonal inertia over the links: what the model drops."""
        ratios = []
        for I in self.inertias:
            off = I - np.diag(np.diag(I))
            ratios.append(np.abs(off).max() / np.diag(I).min())
        return float(max(ratios))


def _segment_radii(body: Body, name: str) -> tuple[float, float]:
    """(transverse, longitudinal) radii of gyration of a Table 3.2 segment, fractions of its length."""
    w = WINTER
    table = {"forearm": w.forearm_hand_gyration, "upper arm": w.upper_arm_gyration, "foot": FOOT_GYRATION,
             "lower leg": w.shank_gyration, "upper leg": w.thigh_gyration}
    for key, value in table.items():
        if name.lower().endswith(key):
            return value * body.gyration_scale, LIMB_LONGITUDINAL_GYRATION * body.gyration_scale
    raise KeyError(name)


def link_properties(body: Body) -> LinkProperties:
    """Masses, CoMs and inertias of the four links from the body's joints (Table 3.2, eqs. 3.12-3.13).

    Each segment of :data:`data_io.analysis.body_com.BODY_SEGMENTS` (the
    forearm ending at the hand joint, as the iPi joint map resolves it) has
    its mass fraction times the body mass at ``start + d (end - start)`` in
    its link's frame; limbs have Winter's radii of gyration, the trunk is an
    elliptic cylinder of the body's semi-axes (as ``diagrams.parameters.human_like``),
    the head Winter's head-and-neck radius about every axis.
    """
    w = WINTER
    points = body_points(body)
    masses = np.zeros(4)
    first = np.zeros((4, 3))
    parts: list[list[tuple[float, np.ndarray, np.ndarray]]] = [[], [], [], []]
    segment_coms = {}
    for seg in BODY_SEGMENTS:
        k = seg.link - 1
        start = points[k][IPI_JOINT_MAP.resolve(seg.start)]
        end = points[k][IPI_JOINT_MAP.resolve(seg.end)]
        m = seg.mass_fraction * body.mass
        com = start + seg.proximal_fraction * (end - start)  # eq. (3.12)
        if seg.name == "Trunk":
            L, a, b = float(np.linalg.norm(end - start)), body.trunk_half_width, body.trunk_half_depth
            k2 = np.array([L**2 / 12 + a**2 / 4, L**2 / 12 + b**2 / 4, (a**2 + b**2) / 4]) * body.gyration_scale**2
            inertia = m * np.diag(k2)
        elif seg.name == "Head":
            radius = w.head_gyration * body.head_joint_height * body.gyration_scale
            inertia = m * radius**2 * np.eye(3)
        else:
            inertia = segment_inertia(m, start, end, *_segment_radii(body, seg.name))
        masses[k] += m
        first[k] += m * com
        parts[k].append((m, com, inertia))
        segment_coms[seg.name] = (seg.link, com)
    coms = first / masses[:, None]
    inertias = np.zeros((4, 3, 3))
    for k in range(4):
        for m, p, inertia in parts[k]:
            d = p - coms[k]
            inertias[k] += inertia + m * (d @ d * np.eye(3) - np.outer(d, d))
    q = np.array([[0.0, 0.0, body.shank_length], [0.0, 0.0, body.thigh_length], [0.0, 0.0, body.trunk_length],
                  [0.0, 0.0, body.head_height]])
    return LinkProperties(masses=masses, coms=coms, joint_to_joint=q, inertias=inertias, segment_coms=segment_coms)
