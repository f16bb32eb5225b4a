"""Body segment, link and whole-body centres of mass from motion capture (thesis 3.3.3).

Each body segment k runs from a proximal (inboard) joint ``r_1`` to a distal
(outboard) joint ``r_2``; its centre of mass (CoM) lies on that line at the
proximal fraction ``d^k`` of its length, eq. (3.12)::

    r_m^k = r_1^k + (r_2^k - r_1^k) d^k

and the whole-body CoM is the mass-fraction-weighted sum, eq. (3.13)::

    r_CoM = sum_k m_f^k r_m^k          (sum_k m_f^k = 1 for Table 3.2)

The same sum over a subset of segments, divided by the subset's mass
fraction, gives the CoM of one link of the four-link inverted pendulum
(Table 3.2's last column, Table 5.1): link 1 lower legs and feet, link 2 upper
legs, link 3 trunk and arms, link 4 head.

Segment table (:data:`BODY_SEGMENTS`)
-------------------------------------
Proximal fractions and mass fractions are Table 3.2's (from Winter, thesis
reference [51]); segment endpoints use the iPi joint names of Table 3.2. Two
choices the table leaves open:

* Forearm end. Table 3.2 ends the forearm at ``LFinger22``/``RFinger22``, a
  finger joint that iPi's 22-joint skeleton (and CMU/MotionBuilder files) do
  not have. When a :class:`JointNameMap` does not name ``LFinger22``
  (``RFinger22``), the forearm ends at the hand joint ``LHand`` (``RHand``),
  i.e. the wrist. That is the length over which Winter defines the "forearm
  and hand" fractions 0.682 / 0.022 (elbow axis to ulnar styloid), so the
  fallback keeps the published fractions' meaning.
* Head. Table 3.2 gives ``Head -> Head`` with proximal fraction 0: the head's
  CoM is the ``Head`` joint itself. This module keeps that for every skeleton,
  including those with a head End Site: the ``Head`` joint of iPi, CMU and
  MotionBuilder skeletons sits at the top of the neck, close to Winter's
  head-and-neck CoM (the ear canal), whereas the End Site is the crown, about
  10 cm higher. A caller who prefers another point builds a
  :class:`BodySegment` table of their own and passes it as ``segments``.

Joint-name maps
---------------
A :class:`JointNameMap` names, in one skeleton, the joints that Table 3.2
names (keys are Table 3.2 / iPi names; values are joint or End Site names of
the file, End Sites being ``<Parent>_End`` as in :mod:`data_io.instruments.bvh`). Maps for
the iPi skeleton, CMU (bvh11-style) names, CMU MotionBuilder names and the
mocapbank skeleton are provided; every name a map lists must exist in the
file, or :func:`centers_of_mass` raises :class:`~data_io.errors.DataFormatError`.

Frames
------
Results are expressed in the axes of the :class:`~data_io.instruments.bvh.SkeletonKinematics`
passed in (``kinematics.axes``): ``"model"`` (X forward, Y port, Z up, eq. 3.11)
after :func:`data_io.instruments.bvh.to_model_axes`. Positions in metres.
:func:`center_of_mass_kinematics` applies Table 3.3's per-axis cutoffs, which
are for model axes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

import numpy as np

from data_io.instruments.bvh import SkeletonKinematics
from data_io.errors import DataFormatError
from data_io.filtering import COM_CUTOFFS, CenterOfMassCutoffs, central_difference, lowpass

__all__ = [
    "BODY_SEGMENTS",
    "CMU_JOINT_MAP",
    "CMU_MOTIONBUILDER_JOINT_MAP",
    "IPI_JOINT_MAP",
    "LINK_NAMES",
    "MOCAPBANK_JOINT_MAP",
    "BodySegment",
    "CenterOfMassKinematics",
    "CentersOfMass",
    "JointNameMap",
    "ankle_positions",
    "center_of_mass_kinematics",
    "centers_of_mass",
]


@dataclass(frozen=True)
class BodySegment:
    """One row of thesis Table 3.2.

    Attributes:
        name: Segment name as printed (e.g. ``"Left forearm"``).
        start: Proximal joint, Table 3.2 (iPi) name; ``r_1`` of eq. (3.12).
        end: Distal joint, Table 3.2 (iPi) name; ``r_2`` of eq. (3.12).
        proximal_fraction: ``d^k``, CoM distance from ``start`` as a fraction
            of the segment length (dimensionless).
        mass_fraction: ``m_f^k``, segment mass / body mass (dimensionless).
        link: Inverted-pendulum link, 1 (lower legs, feet) to 4 (head).
    """

    name: str
    start: str
    end: str
    proximal_fraction: float
    mass_fraction: float
    link: int


# Thesis Table 3.2 (Winter [51]); link column = Table 5.1.
BODY_SEGMENTS: tuple[BodySegment, ...] = (
    BodySegment("Left forearm", "LForearm", "LFinger22", 0.682, 0.0220, 3),
    BodySegment("Right forearm", "RForearm", "RFinger22", 0.682, 0.0220, 3),
    BodySegment("Left upper arm", "LShoulder", "LForearm", 0.436, 0.0280, 3),
    BodySegment("Right upper arm", "RShoulder", "RForearm", 0.436, 0.0280, 3),
    BodySegment("Left foot", "LFoot", "LToe", 0.500, 0.0145, 1),
    BodySegment("Right foot", "RFoot", "RToe", 0.500, 0.0145, 1),
    BodySegment("Left lower leg", "LShin", "LFoot", 0.433, 0.0465, 1),
    BodySegment("Right lower leg", "RShin", "RFoot", 0.433, 0.0465, 1),
    BodySegment("Left upper leg", "LThigh", "LShin", 0.433, 0.1, 2),
    BodySegment("Right upper leg", "RThigh", "RShin", 0.433, 0.1, 2),
    BodySegment("Head", "Head", "Head", 0.0, 0.0810, 4),
    BodySegment("Trunk", "LowerSpine", "Neck", 0.500, 0.497, 3),
)

# Table 5.1 sections.
LINK_NAMES: Mapping[int, str] = MappingProxyType(
    {1: "lower legs and feet", 2: "upper legs", 3: "trunk and arms", 4: "head"}
)

# Where a map has no finger joint, the forearm ends at the hand (wrist) joint.
_END_FALLBACK = MappingProxyType({"LFinger22": "LHand", "RFinger22": "RHand"})


@dataclass(frozen=True)
class JointNameMap:
    """Names, in one skeleton, of the joints of Table 3.2.

    Attributes:
        skeleton: What skeleton this map is for (for messages).
        joints: Table 3.2 / iPi joint name -> joint or End Site name in the
            file. Every value must exist in the file.
    """

    skeleton: str
    joints: Mapping[str, str]

    def __post_init__(self) -> None:
        object.__setattr__(self, "joints", MappingProxyType(dict(self.joints)))

    def with_names(self, skeleton: str, **changes: str) -> JointNameMap:
        """A copy with some entries replaced or added (keys are Table 3.2 names)."""
        return JointNameMap(skeleton, {**self.joints, **changes})

    def resolve(self, table_name: str) -> str:
        """The file's name for Table 3.2 joint ``table_name`` (with the forearm fallback)."""
        if table_name in self.joints:
            return self.joints[table_name]
        if table_name in _END_FALLBACK and _END_FALLBACK[table_name] in self.joints:
            return self.joints[_END_FALLBACK[table_name]]
        raise KeyError(f"joint map {self.skeleton!r} does not name Table 3.2 joint {table_name!r}")

    def check(self, kinematics: SkeletonKinematics) -> None:
        """Raise DataFormatError if a name in this map is not in ``kinematics``."""
        have = set(kinematics.names)
        for table_name, file_name in self.joints.items():
            if file_name not in have:
                raise DataFormatError(
                    f"joint map {self.skeleton!r} maps {table_name!r} to {file_name!r}, "
                    "which the file does not have",
                    file=kinematics.source,
                    field=table_name,
                    expected=f"a joint or End Site named {file_name!r} (file has: {', '.join(kinematics.names)})",
                )


_SIDES = ("L", "R")


def _sided(pairs: Mapping[str, str], left: str, right: str) -> dict[str, str]:
    """Expand ``{"Thigh": "{side}UpLeg"}`` into L and R entries."""
    out = {}
    for stem, pattern in pairs.items():
        out["L" + stem] = pattern.format(side=left)
        out["R" + stem] = pattern.format(side=right)
    return out


# iPi Studio's 22-joint skeleton, the names of Table 3.2 (no LFinger22: the
# forearm ends at LHand, see the module docstring).
IPI_JOINT_MAP = JointNameMap(
    "iPi Studio",
    {
        **{n: n for n in ("Hip", "LowerSpine", "MiddleSpine", "Chest", "Neck", "Head")},
        **{s + n: s + n for s in _SIDES for n in ("Clavicle", "Shoulder", "Forearm", "Hand", "Thigh", "Shin", "Foot", "Toe")},
    },
)

# CMU database names as exported by the CMU ASF->BVH converters used in
# bvh11 (cmu131/131_01.bvh): LeftHip is the hip joint (thigh start),
# lowerback sits on the root and Chest is the first spine joint above it
# (~0.11 m, iPi's LowerSpine); Neck (upper neck bone start) is at shoulder height.
CMU_JOINT_MAP = JointNameMap(
    "CMU (bvh11 names)",
    {
        "Hip": "Hips",
        "LowerSpine": "Chest",
        "Chest": "Chest2",
        "Neck": "Neck",
        "Head": "Head",
        **_sided(
            {
                "Clavicle": "{side}Collar",
                "Shoulder": "{side}Shoulder",
                "Forearm": "{side}Elbow",
                "Hand": "{side}Wrist",
                "Thigh": "{side}Hip",
                "Shin": "{side}Knee",
                "Foot": "{side}Ankle",
                "Toe": "{side}Toe",
            },
            "Left",
            "Right",
        ),
    },
)

# CMU database in MotionBuilder names (cgspeed conversion, cmu12/cmu_12_01_walk.bvh).
# Its "Neck" has a zero offset from Spine1 (0.04 m below the shoulder joints);
# "Neck1" is at the neck base, where CMU's and iPi's "Neck" are, so the trunk
# ends there. For a MotionBuilder skeleton without Neck1 use
# ``CMU_MOTIONBUILDER_JOINT_MAP.with_names("...", Neck="Neck")``.
CMU_MOTIONBUILDER_JOINT_MAP = JointNameMap(
    "CMU (MotionBuilder names)",
    {
        "Hip": "Hips",
        "LowerSpine": "Spine",
        "Chest": "Spine1",
        "Neck": "Neck1",
        "Head": "Head",
        **_sided(
            {
                "Clavicle": "{side}Shoulder",
                "Shoulder": "{side}Arm",
                "Forearm": "{side}ForeArm",
                "Hand": "{side}Hand",
                "Thigh": "{side}UpLeg",
                "Shin": "{side}Leg",
                "Foot": "{side}Foot",
                "Toe": "{side}ToeBase",
            },
            "Left",
            "Right",
        ),
    },
)

# mocapbank skeleton (mocapbank/test_mocapbank.bvh): no toe joint, so the foot
# ends at the ankle's End Site (the toe tip); Chest is the first spine joint
# above the root (~0.10 m).
MOCAPBANK_JOINT_MAP = JointNameMap(
    "mocapbank",
    {
        "Hip": "Hips",
        "LowerSpine": "Chest",
        "Chest": "Chest2",
        "Neck": "Neck",
        "Head": "Head",
        **_sided(
            {
                "Clavicle": "{side}Collar",
                "Shoulder": "{side}Shoulder",
                "Forearm": "{side}Elbow",
                "Hand": "{side}Wrist",
                "Thigh": "{side}Hip",
                "Shin": "{side}Knee",
                "Foot": "{side}Ankle",
                "Toe": "{side}Ankle_End",
            },
            "Left",
            "Right",
        ),
    },
)


@dataclass(frozen=True)
class CentersOfMass:
    """Segment, link and whole-body CoMs for every frame.

    Attributes:
        segments: The segment table used (Table 3.2 by default).
        segment_positions: (frames, segments, 3) ``r_m^k``, eq. (3.12), m.
        link_positions: (frames, 4, 3) CoM of links 1..4 (index 0..3), m.
        link_mass_fractions: (4,) mass fraction of each link (sum of its
            segments' ``m_f^k``).
        whole_body: (frames, 3) ``r_CoM``, eq. (3.13), m.
        frame_time: s between frames.
        axes: Axes of all positions (as the kinematics: ``"model"`` or ``"BVH"``).
        notes: Substitutions made for joints the map does not name, e.g.
            ``"Left forearm ends at LHand: the map names no LFinger22"``.
    """

    segments: tuple[BodySegment, ...]
    segment_positions: np.ndarray
    link_positions: np.ndarray
    link_mass_fractions: np.ndarray
    whole_body: np.ndarray
    frame_time: float
    axes: str
    notes: tuple[str, ...] = ()

    def segment(self, name: str) -> np.ndarray:
        """(frames, 3) CoM of the segment called ``name`` (e.g. ``"Trunk"``)."""
        for k, seg in enumerate(self.segments):
            if seg.name == name:
                return self.segment_positions[:, k]
        raise KeyError(f"no segment {name!r}; have {', '.join(s.name for s in self.segments)}")

    def link(self, number: int) -> np.ndarray:
        """(frames, 3) CoM of pendulum link ``number`` (1..4, Table 5.1)."""
        return self.link_positions[:, number - 1]


def centers_of_mass(
    kinematics: SkeletonKinematics,
    joint_map: JointNameMap,
    *,
    segments: tuple[BodySegment, ...] = BODY_SEGMENTS,
) -> CentersOfMass:
    """Segment (eq. 3.12), link (Table 5.1) and whole-body (eq. 3.13) CoMs.

    Args:
        kinematics: Joint positions from :func:`data_io.instruments.bvh.forward_kinematics`
            (usually after :func:`data_io.instruments.bvh.to_model_axes`).
        joint_map: The skeleton's names for the Table 3.2 joints.
        segments: Segment table; Table 3.2 by default.

    Raises:
        DataFormatError: ``joint_map`` names a joint the file lacks.
        KeyError: a segment endpoint that ``joint_map`` does not name.
        ValueError: ``segments`` leaves a link (1..4) with no segments, or
            with a total mass fraction that is not positive (the error names
            the link).
    """
    joint_map.check(kinematics)
    notes = tuple(
        f"{seg.name} ends at {_END_FALLBACK[seg.end]}: the map names no {seg.end}"
        for seg in segments
        if seg.end in _END_FALLBACK and seg.end not in joint_map.joints
    )
    r_start = np.stack([kinematics.position(joint_map.resolve(s.start)) for s in segments], axis=1)
    r_end = np.stack([kinematics.position(joint_map.resolve(s.end)) for s in segments], axis=1)
    d = np.array([s.proximal_fraction for s in segments])[None, :, None]
    m = np.array([s.mass_fraction for s in segments])
    # eq. (3.12): r_m = r_1 + (r_2 - r_1) d
    r_m = r_start + (r_end - r_start) * d
    # eq. (3.13), normalised by the total fraction (1 for Table 3.2).
    whole_body = np.einsum("k,fki->fi", m, r_m) / m.sum()
    links = np.array([s.link for s in segments])
    link_fractions = np.array([m[links == j].sum() for j in (1, 2, 3, 4)])
    for j in (1, 2, 3, 4):
        if not (links == j).any():
            raise ValueError(f"the segment table leaves link {j} ({LINK_NAMES[j]}) with no segments: "
                             f"its CoM is undefined; give it at least one segment of positive mass")
        if not link_fractions[j - 1] > 0:
            raise ValueError(f"the segments of link {j} ({LINK_NAMES[j]}) have total mass fraction "
                             f"{link_fractions[j - 1]!r}: its CoM is undefined; expected a positive total")
    link_positions = np.stack(
        [np.einsum("k,fki->fi", m[links == j], r_m[:, links == j]) / link_fractions[j - 1] for j in (1, 2, 3, 4)],
        axis=1,
    )
    for array in (r_m, link_positions, whole_body, link_fractions):
        array.setflags(write=False)
    return CentersOfMass(
        segments=tuple(segments),
        segment_positions=r_m,
        link_positions=link_positions,
        link_mass_fractions=link_fractions,
        whole_body=whole_body,
        frame_time=kinematics.frame_time,
        axes=kinematics.axes,
        notes=notes,
    )


def ankle_positions(kinematics: SkeletonKinematics, joint_map: JointNameMap) -> tuple[np.ndarray, np.ndarray]:
    """Left and right ankle positions, eqs. (3.9)-(3.10), (frames, 3) each, m.

    The ankle is the ``LFoot``/``RFoot`` joint; its position is the chain
    ``r_Hip + R_Hip (r_Thigh + R_Thigh (r_Shin + R_Shin r_Foot))`` that
    :func:`data_io.instruments.bvh.forward_kinematics` evaluates. In the ship (model)
    frame when ``kinematics.axes == "model"``. The thesis low-pass filters
    them at ``COM_CUTOFFS.position`` (0.4 Hz) before use.
    """
    joint_map.check(kinematics)
    return (
        kinematics.position(joint_map.resolve("LFoot")).copy(),
        kinematics.position(joint_map.resolve("RFoot")).copy(),
    )


@dataclass(frozen=True)
class CenterOfMassKinematics:
    """Filtered CoM position, velocity and acceleration (thesis 3.3.3, Table 3.3).

    Attributes:
        position: (frames, 3) m, low-pass filtered at ``cutoffs.position``.
        velocity: (frames, 3) m/s, derivative of ``position`` filtered per axis.
        acceleration: (frames, 3) m/s^2, derivative of ``velocity`` filtered per axis.
        sample_rate: Hz.
        cutoffs: The cutoffs used.
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    sample_rate: float
    cutoffs: CenterOfMassCutoffs = field(default=COM_CUTOFFS)


def center_of_mass_kinematics(
    position: np.ndarray,
    sample_rate: float,
    *,
    cutoffs: CenterOfMassCutoffs = COM_CUTOFFS,
) -> CenterOfMassKinematics:
    """Filter, differentiate, filter again: CoM velocity and acceleration.

    Thesis 3.3.3: positions are low-pass filtered (9th-order zero-phase
    Butterworth, 0.4 Hz), differentiated with the O(h^4) central difference
    (eq. 3.2), filtered again with the velocity cutoffs of Table 3.3, then
    differentiated and filtered with the acceleration cutoffs.

    Args:
        position: (frames, 3) CoM in model axes (X forward, Y port, Z up), m;
            Table 3.3's per-axis cutoffs refer to these axes. Not modified.
        sample_rate: Frames per second, Hz.
        cutoffs: Table 3.3 cutoffs (:data:`data_io.filtering.COM_CUTOFFS`).
    """
    position = np.asarray(position, dtype=float)
    if position.ndim != 2 or position.shape[1] != 3:
        raise ValueError(f"position must have shape (frames, 3), got {position.shape}")
    dt = 1.0 / sample_rate
    filtered_position = lowpass(position, sample_rate, cutoffs.position)
    velocity = lowpass(central_difference(filtered_position, dt), sample_rate, cutoffs.velocity)
    acceleration = lowpass(central_difference(velocity, dt), sample_rate, cutoffs.acceleration)
    for array in (filtered_position, velocity, acceleration):
        array.setflags(write=False)
    return CenterOfMassKinematics(
        position=filtered_position,
        velocity=velocity,
        acceleration=acceleration,
        sample_rate=float(sample_rate),
        cutoffs=cutoffs,
    )
