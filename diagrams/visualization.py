"""See the person on the deck in Meshcat: a trial as an animation, or live during a simulation.

- `publish_trial(result, meshcat)`: a `diagrams.sea_trial.TrialResult` as a
  Meshcat animation (Drake's Meshcat recording) the user can scrub and replay
  in the viewer's "Animations" controls; beside the model, optionally, the
  recorded BVH skeleton of the same trial.
- `export_trial_html(result, path)`: the same scene as one standalone HTML
  file (``Meshcat.StaticHtml``: scene, animation and viewer in one page) that
  any browser opens without Python or a server.
- `AddPersonVisualizer(builder, trial, meshcat, params)`: a `PersonVisualizer`
  wired to a sea-trial diagram's ``state`` and ``ship_motion`` outputs, drawing
  the same scene live while the simulator runs (and into Meshcat's recording
  when one is started, as Drake's `MeshcatVisualizer` does).
- `start_meshcat()`: a Meshcat server, its URL printed.

What is drawn (frames and symbols: `diagrams.parameters`)
----------------------------------------------------------
Meshcat's world is W, Z up.  Under ``/shipbalance``:

- ``ship``: the frame S, posed by ``R_WS`` (the ship's Bryant angles of the
  ship-motion vector) at O's position in W.  A trial does not carry O's
  position (the plants read O's acceleration only, and the pendulum does not
  depend on where O is), so O stays at W's origin unless ``deck_position`` is
  given.  Its child ``deck`` is a patch of deck whose top is the plane z = 0
  of S through O.
- ``ship/person``: the frame P, ``R_SP = Rz(direction)``, with the four links
  as capsules from joint to joint (their lengths are ``joint_to_joint``, their
  radii those of a cylinder of the link's mass and length at body density,
  `SceneStyle`), a sphere at each joint, the whole-body CoM G as a marker, the
  acceleration vector as an arrow from O (the direction of the deck's specific
  force f = a_O - g, whose angles are the acceleration angles of eqs.
  5.15-5.16: the CoM lies on the arrow when the CoM angles equal them; the
  arrow reaches above the head, `SceneStyle.arrow_length_fraction`), and the
  base of support on the deck (two feet and the outline around them, or a
  polygon the caller gives).
- ``ship/centre_of_force``: the centre of force (CoF) on the deck, where the
  line of action of the ship's reaction on the person meets the deck plane:
  ``x = -M_y / F_z``, ``y = M_x / F_z`` in S from the ankle moment ``M_O`` and
  the reaction force ``F`` (ship frame, `TrialResult`), a disc on the deck.  The
  model's feet are one point O, so nothing keeps the CoF inside the drawn base
  of support: where it leaves it, a real person's feet would tip.
- ``ship/bvh``: the recorded skeleton (BVH motion capture, thesis section 3.3,
  `data_io.instruments.bvh`) in the model axes (X forward, Y port, Z up) of the
  ship-fixed cameras, joints as spheres and bones as cylinders, its clip's mean
  root position moved to ``SceneStyle.bvh_place`` (beside O) and its lowest
  point onto the deck.

Animation time 0 is the trial's first sample; frames are the trial's samples
at no more than ``SceneStyle.max_frame_rate`` per second (every k-th sample).
The BVH frame shown at trial time t is the one nearest ``t - bvh_start_time``
from the clip's first frame.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from os import PathLike
from pathlib import Path

import numpy as np
from pydrake.geometry import Box, Capsule, Cylinder, Meshcat, MeshcatCone, Rgba, Sphere, StartMeshcat
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from data_io._files import atomic_write, check_destination
from data_io.checks import check_finite_argument
from data_io.frames import centre_of_force as _centre_of_force_on_plane
from data_io.frames import person_rotation, ship_to_person
from data_io.instruments.bvh import MotionCapture, forward_kinematics, to_model_axes
from data_io.kinematics import bryant_rotation
from data_io.ship_motion import SHIP_ANGLES, SHIP_TRANSLATIONAL
from diagrams.parameters import PendulumParameters
from diagrams.systems.scalar_generic import SCALAR_TYPES

__all__ = [
    "AddPersonVisualizer",
    "PersonKinematics",
    "PersonVisualizer",
    "PersonVisualizer_",
    "ROOT",
    "SceneStyle",
    "centre_of_force",
    "export_trial_html",
    "joint_angles",
    "person_kinematics",
    "publish_trial",
    "specific_force_person_frame",
    "start_meshcat",
]

#: Root of everything this module draws in Meshcat's scene tree.
ROOT = "/shipbalance"


@dataclass(frozen=True)
class SceneStyle:
    """How the scene is drawn (sizes in m, colours RGBA in 0..1); nothing here enters the physics."""

    body_density: float = 1000.0  # kg/m^3: link capsule radius r from m = density * pi r^2 L (water-like body)
    max_radius_fraction: float = 0.45  # the largest capsule radius, as a fraction of its link's length
    joint_radius: float = 0.035  # m, sphere at each joint
    com_radius: float = 0.05  # m, the whole-body CoM marker
    arrow_length_fraction: float = 1.2  # the acceleration arrow's length, a fraction of the upright height
    arrow_radius: float = 0.012  # m, shaft of the acceleration arrow
    arrow_head_length: float = 0.10  # m
    arrow_head_radius: float = 0.035  # m
    centre_of_force_radius: float = 0.04  # m, disc on the deck
    deck_half_size: tuple = (1.2, 1.8, 0.02)  # m, half extents of the deck patch (X, Y, thickness)
    deck_centre: tuple = (0.0, -0.5, 0.0)  # m, patch centre in S (shifted to starboard, under the BVH skeleton too)
    # default base of support: two feet (Winter's foot length ~0.15 H and width ~0.055 H at 1.75 m)
    foot_length: float = 0.26  # m, heel to toe
    foot_width: float = 0.10  # m
    heel_behind_ankle: float = 0.06  # m, from the ankle joint back to the heel
    stance_width: float = 0.22  # m, between the feet's centre lines
    # the recorded skeleton
    bvh_place: tuple = (0.0, -1.0)  # m, (x, y) in S where the clip's mean root position is put
    bvh_joint_radius: float = 0.025  # m
    bvh_bone_radius: float = 0.012  # m
    max_frame_rate: float = 30.0  # Hz, animation frames per second at most
    camera_position: tuple = (2.7, 1.2, 1.6)  # m, in W: ahead of the bow, to port, above the deck
    camera_target: tuple = (0.0, -0.45, 0.8)  # m, in W: between the model and the skeleton
    person: tuple = (0.95, 0.45, 0.10, 0.8)  # the links: orange, slightly see-through (CoM and joints show)
    joint: tuple = (0.25, 0.25, 0.25, 1.0)
    com: tuple = (0.10, 0.10, 0.10, 1.0)
    acceleration: tuple = (0.10, 0.65, 0.25, 1.0)  # green
    centre_of_force: tuple = (0.85, 0.10, 0.75, 1.0)  # magenta
    base_of_support: tuple = (0.15, 0.15, 0.15, 1.0)
    foot: tuple = (0.35, 0.35, 0.40, 1.0)
    deck: tuple = (0.55, 0.62, 0.70, 1.0)
    bvh: tuple = (0.20, 0.40, 0.90, 1.0)  # blue


# --------------------------------------------------------------------------
# The person's kinematics (the package's own: data_io.kinematics)
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class PersonKinematics:
    """Link poses and points of the four-link person, N samples, in the person frame P about O.

    ``link_rotations`` (N, 4, 3, 3): ``R_PLk``; ``joint_positions`` (N, 5, 3):
    ``p_OJ_P`` of the ankle (= O), knee, hip, neck and the top of the head
    (J1..J5); ``link_com_positions`` (N, 4, 3): ``p_OGk_P``; ``com_position``
    (N, 3): ``p_OG_P``, the whole-body CoM.
    """

    link_rotations: np.ndarray
    joint_positions: np.ndarray
    link_com_positions: np.ndarray
    com_position: np.ndarray


def joint_angles(params: PendulumParameters, positions) -> np.ndarray:
    """All twelve Bryant angles (N, 12, `DOF_NAMES` order, rad) from the free ones (N, n); locked ones are 0."""
    positions = np.atleast_2d(np.asarray(positions, float))
    theta = np.zeros((positions.shape[0], 12))
    theta[:, np.array(params.free)] = positions
    return theta


def person_kinematics(params: PendulumParameters, angles) -> PersonKinematics:
    """The person's link frames and points from the twelve joint angles (N, 12), rad.

    ``R_PL1 = R(theta_ankle)``, ``R_PLk = R_PL(k-1) R(theta_k)`` (eqs. 4.1-4.4),
    ``p_OJ(k+1) = p_OJk + R_PLk q^k``, ``p_OGk = p_OJk + R_PLk r^k``.
    """
    angles = np.atleast_2d(np.asarray(angles, float))
    N = angles.shape[0]
    rotations = np.empty((N, 4, 3, 3))
    joints = np.zeros((N, 5, 3))
    coms = np.empty((N, 4, 3))
    R = np.broadcast_to(np.eye(3), (N, 3, 3))
    for k, link in enumerate(params.links):
        R = R @ bryant_rotation(angles[:, 3 * k:3 * k + 3])
        rotations[:, k] = R
        coms[:, k] = joints[:, k] + R @ np.array(link.com)
        joints[:, k + 1] = joints[:, k] + R @ np.array(link.joint_to_joint)
    masses = np.array([link.mass for link in params.links])
    com = np.einsum("k,nki->ni", masses, coms) / masses.sum()
    return PersonKinematics(rotations, joints, coms, com)


def specific_force_person_frame(params: PendulumParameters, ship_motion,
                                translational_input: str = "acceleration") -> np.ndarray:
    """(N, 3) the deck's specific force f = a_O - g in the person frame P (eqs. 5.15-5.16's vector), m/s^2."""
    ship = np.atleast_2d(np.asarray(ship_motion, float))
    if translational_input == "acceleration":
        R_WS = bryant_rotation(ship[:, SHIP_ANGLES])
        g_S = np.einsum("nji,j->ni", R_WS, np.array([0.0, 0.0, -params.gravity]))  # R_WS^T g_W
        f_S = ship[:, SHIP_TRANSLATIONAL] - g_S
    elif translational_input == "specific_force":
        f_S = ship[:, SHIP_TRANSLATIONAL]
    else:
        raise ValueError(f"translational_input must be 'acceleration' or 'specific_force', got {translational_input!r}")
    return ship_to_person(f_S, params.direction)  # rows: R_SP^T f_S


def centre_of_force(reaction_force, ankle_moment) -> np.ndarray:
    """(N, 3) the centre of force on the deck plane through O, ship frame S, m.

    Where the reaction's line of action meets z = 0 of S: ``x = -M_y / F_z``,
    ``y = M_x / F_z`` (``M_O = p x F`` about O plus a free moment about Z;
    `data_io.frames.centre_of_force` on the plane through O).  NaN where the
    deck does not push up (``F_z <= 0``).
    """
    F = np.array(np.atleast_2d(np.asarray(reaction_force, float)))
    M = np.atleast_2d(np.asarray(ankle_moment, float))
    F[:, 2] = np.where(F[:, 2] > 0.0, F[:, 2], np.nan)
    return np.column_stack([_centre_of_force_on_plane(F, M), np.zeros(len(F))])


# --------------------------------------------------------------------------
# The scene
# --------------------------------------------------------------------------

def _rgba(values) -> Rgba:
    return Rgba(*values)


def _transform(R, p) -> RigidTransform:
    return RigidTransform(RotationMatrix(np.asarray(R, float)), np.asarray(p, float))


def _along(vector) -> RotationMatrix:
    """A rotation whose Z axis is the direction of `vector` (identity for a zero vector)."""
    vector = np.asarray(vector, float)
    norm = np.linalg.norm(vector)
    if not np.isfinite(norm) or norm < 1e-12:
        return RotationMatrix()
    return RotationMatrix.MakeFromOneVector(vector / norm, 2)


def _default_base_of_support(params: PendulumParameters, style: SceneStyle):
    """Two feet (centre (x, y) in P and half sizes) and the outline around them, deck coordinates in S."""
    x_centre = style.foot_length / 2 - style.heel_behind_ankle
    feet = [(x_centre, side * style.stance_width / 2) for side in (1.0, -1.0)]
    x0, x1 = -style.heel_behind_ankle, style.foot_length - style.heel_behind_ankle
    y = (style.stance_width + style.foot_width) / 2
    outline_P = np.array([[x0, -y], [x1, -y], [x1, y], [x0, y]])
    R_SP = person_rotation(params.direction)[:2, :2]
    return feet, outline_P @ R_SP.T


def _safe_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)


class _BvhTrack:
    """A recorded skeleton placed beside O: node positions per frame in S, and its bones."""

    def __init__(self, bvh, style: SceneStyle):
        kinematics = forward_kinematics(bvh) if isinstance(bvh, MotionCapture) else bvh
        if kinematics.axes == "BVH":
            kinematics = to_model_axes(kinematics)
        positions = np.asarray(kinematics.positions, float)
        root = int(np.flatnonzero(np.array(kinematics.parents) < 0)[0])
        shift = np.zeros(3)
        shift[:2] = np.asarray(style.bvh_place, float) - positions[:, root, :2].mean(axis=0)
        shift[2] = -positions[:, :, 2].min()
        self.positions = positions + shift
        self.frame_time = float(kinematics.frame_time)
        self.names = [_safe_name(n) for n in kinematics.names]
        self.bones = [(parent, child) for child, parent in enumerate(kinematics.parents) if parent >= 0]
        lengths = np.linalg.norm(self.positions[:, [c for _, c in self.bones]]
                                 - self.positions[:, [p for p, _ in self.bones]], axis=2)
        self.bone_lengths = lengths.mean(axis=0)

    def frame_at(self, t: float) -> int:
        return int(np.clip(np.rint(t / self.frame_time), 0, len(self.positions) - 1))


class _Scene:
    """Everything drawn under `ROOT` for one person: objects once (`draw`), poses per sample (`poses`)."""

    def __init__(self, meshcat: Meshcat, params: PendulumParameters, style: SceneStyle = SceneStyle(), *,
                 base_of_support=None, bvh=None):
        self.meshcat, self.params, self.style = meshcat, params, style
        self.base_of_support = base_of_support
        self.bvh = None if bvh is None else _BvhTrack(bvh, style)
        self.link_names = [_safe_name(link.name) for link in params.links]
        upright = person_kinematics(params, np.zeros((1, 12)))
        self.arrow_length = style.arrow_length_fraction * float(upright.joint_positions[0, 4, 2])

    # ---- objects, once
    def draw(self):
        m, s, params = self.meshcat, self.style, self.params
        m.Delete(ROOT)
        # the deck patch: its top is the plane z = 0 of S through O
        hx, hy, hz = s.deck_half_size
        m.SetObject(f"{ROOT}/ship/deck", Box(2 * hx, 2 * hy, 2 * hz), _rgba(s.deck))
        m.SetTransform(f"{ROOT}/ship/deck", RigidTransform(np.array(s.deck_centre) + [0.0, 0.0, -hz]))
        # the base of support, on the deck
        if self.base_of_support is None:
            feet, outline = _default_base_of_support(params, s)
            for name, (x, y) in zip(("left_foot", "right_foot"), feet):
                path = f"{ROOT}/ship/person/{name}"
                m.SetObject(path, Box(s.foot_length, s.foot_width, 0.004), _rgba(s.foot))
                m.SetTransform(path, RigidTransform([x, y, 0.002]))
        else:
            outline = np.asarray(self.base_of_support, float).reshape(-1, 2)
        closed = np.vstack([outline, outline[:1]])
        vertices = np.column_stack([closed, np.full(len(closed), 0.005)]).T
        m.SetLine(f"{ROOT}/ship/base_of_support", vertices, 2.0, _rgba(s.base_of_support))
        m.SetTransform(f"{ROOT}/ship/person", RigidTransform(RotationMatrix.MakeZRotation(params.direction)))
        # the links: capsules from joint to joint, a sphere at each proximal joint
        for name, link in zip(self.link_names, params.links):
            q = np.array(link.joint_to_joint)
            length = float(np.linalg.norm(q))
            if length < 1e-6:  # massless fillers of `single_segment`
                continue
            radius = min(np.sqrt(link.mass / (s.body_density * np.pi * length)), s.max_radius_fraction * length)
            path = f"{ROOT}/ship/person/{name}"
            m.SetObject(f"{path}/capsule", Capsule(radius, length - 2 * radius), _rgba(s.person))
            m.SetTransform(f"{path}/capsule", RigidTransform(_along(q), q / 2))
            m.SetObject(f"{path}/joint", Sphere(s.joint_radius), _rgba(s.joint))
        m.SetObject(f"{ROOT}/ship/person/com", Sphere(s.com_radius), _rgba(s.com))
        # the acceleration vector: an arrow along +Z of its frame, from O
        shaft = self.arrow_length - s.arrow_head_length
        arrow = f"{ROOT}/ship/person/acceleration"
        m.SetObject(f"{arrow}/shaft", Cylinder(s.arrow_radius, shaft), _rgba(s.acceleration))
        m.SetTransform(f"{arrow}/shaft", RigidTransform([0.0, 0.0, shaft / 2]))
        m.SetObject(f"{arrow}/head", MeshcatCone(s.arrow_head_length, s.arrow_head_radius, s.arrow_head_radius),
                    _rgba(s.acceleration))
        # MeshcatCone: apex at its origin, opening along +Z; turned over, apex at the arrow's tip
        m.SetTransform(f"{arrow}/head", RigidTransform(RotationMatrix.MakeXRotation(np.pi),
                                                       [0.0, 0.0, self.arrow_length]))
        m.SetObject(f"{ROOT}/ship/centre_of_force/disc", Cylinder(s.centre_of_force_radius, 0.006),
                    _rgba(s.centre_of_force))
        m.SetTransform(f"{ROOT}/ship/centre_of_force/disc", RigidTransform([0.0, 0.0, 0.006]))
        if self.bvh is not None:
            b = self.bvh
            for name in b.names:
                m.SetObject(f"{ROOT}/ship/bvh/joints/{name}", Sphere(s.bvh_joint_radius), _rgba(s.bvh))
            for (parent, child), length in zip(b.bones, b.bone_lengths):
                if length < 1e-6:
                    continue
                bone = f"{ROOT}/ship/bvh/bones/{b.names[child]}"
                m.SetObject(f"{bone}/cylinder", Cylinder(s.bvh_bone_radius, length), _rgba(s.bvh))
                m.SetTransform(f"{bone}/cylinder", RigidTransform([0.0, 0.0, length / 2]))
        m.SetCameraPose(np.array(s.camera_position, float), np.array(s.camera_target, float))

    # ---- poses, per sample
    def poses(self, *, ship_angles, deck_position, angles, specific_force_P, centre_of_force_S=None,
              bvh_time=None):
        """[(path, RigidTransform)] of one sample (arrays of one sample; see `_Scene.draw`)."""
        out = [(f"{ROOT}/ship", _transform(bryant_rotation(ship_angles), deck_position))]
        kin = person_kinematics(self.params, angles[None, :])
        for k, name in enumerate(self.link_names):
            out.append((f"{ROOT}/ship/person/{name}",
                        _transform(kin.link_rotations[0, k], kin.joint_positions[0, k])))
        out.append((f"{ROOT}/ship/person/com", RigidTransform(kin.com_position[0])))
        out.append((f"{ROOT}/ship/person/acceleration", RigidTransform(_along(specific_force_P), np.zeros(3))))
        if centre_of_force_S is not None and np.all(np.isfinite(centre_of_force_S)):
            out.append((f"{ROOT}/ship/centre_of_force", RigidTransform(centre_of_force_S)))
        if self.bvh is not None and bvh_time is not None:
            b = self.bvh
            p = b.positions[b.frame_at(bvh_time)]
            for i, name in enumerate(b.names):
                out.append((f"{ROOT}/ship/bvh/joints/{name}", RigidTransform(p[i])))
            for (parent, child), length in zip(b.bones, b.bone_lengths):
                if length >= 1e-6:
                    out.append((f"{ROOT}/ship/bvh/bones/{b.names[child]}",
                                RigidTransform(_along(p[child] - p[parent]), p[parent])))
        return out


# --------------------------------------------------------------------------
# A trial as an animation
# --------------------------------------------------------------------------

def start_meshcat() -> Meshcat:
    """A Meshcat server (Drake's `StartMeshcat`: localhost, or the notebook host's proxy); prints its URL."""
    meshcat = StartMeshcat()
    print(f"shipbalance: Meshcat is at {meshcat.web_url()}", flush=True)
    return meshcat


def _frame_samples(time, max_rate: float):
    """Sample indices and their animation frame rate: every k-th sample, at most `max_rate` per second."""
    time = np.asarray(time, float)
    if time.size < 2:
        return np.arange(time.size), max_rate
    rate = 1.0 / float(np.median(np.diff(time)))
    stride = max(1, int(np.ceil(rate / max_rate - 1e-9)))
    return np.arange(0, time.size, stride), rate / stride


def publish_trial(result, meshcat: Meshcat | None = None, *, bvh=None, bvh_start_time: float | None = None,
                  base_of_support=None, deck_position=None, style: SceneStyle = SceneStyle(),
                  autoplay: bool = True) -> Meshcat:
    """Draw a `TrialResult` in Meshcat and publish it as an animation to scrub and replay; returns the Meshcat.

    meshcat: a Meshcat, or None (`start_meshcat`: a new server, its URL
    printed).  bvh: the recorded skeleton of the same trial, a
    `data_io.instruments.bvh.MotionCapture` or `SkeletonKinematics` (model or
    BVH axes), or None; bvh_start_time: the trial time (s) of its first frame
    (default: the trial's first time).  base_of_support: (P, 2) polygon of deck
    coordinates in S about O (m), e.g. from `data_io.analysis.base_of_support`,
    or None (two feet from `style`).  deck_position: (N, 3) O's position in W
    (m), or None (O stays at W's origin).  The scene's parts: module docstring.
    """
    if meshcat is None:
        meshcat = start_meshcat()
    params = result.params
    scene = _Scene(meshcat, params, style, base_of_support=base_of_support, bvh=bvh)
    scene.draw()
    samples, fps = _frame_samples(result.time, style.max_frame_rate)
    t0 = float(result.time[0]) if len(result.time) else 0.0
    bvh_t0 = t0 if bvh_start_time is None else float(bvh_start_time)
    angles = joint_angles(params, result.positions)
    f_P = specific_force_person_frame(params, result.ship_motion, result.translational_input)
    cof = centre_of_force(result.reaction_force, result.ankle_moment)
    p_WO = np.zeros((len(result.time), 3)) if deck_position is None else np.asarray(deck_position, float)
    meshcat.DeleteRecording()
    meshcat.StartRecording(fps, False)
    animation = meshcat.get_mutable_recording()
    for frame, i in enumerate(samples):
        poses = scene.poses(ship_angles=result.ship_motion[i, 0:3], deck_position=p_WO[i], angles=angles[i],
                            specific_force_P=f_P[i], centre_of_force_S=cof[i],
                            bvh_time=float(result.time[i]) - bvh_t0)
        for path, X in poses:
            animation.SetTransform(frame, path, X)
            if frame == 0:  # the scene as it stands before the animation plays
                meshcat.SetTransform(path, X)
    meshcat.StopRecording()
    animation.set_autoplay(autoplay)
    meshcat.PublishRecording()
    return meshcat


def export_trial_html(result, path: str | PathLike, *, meshcat: Meshcat | None = None, **options) -> Path:
    """Write a trial's animation as one standalone HTML file (opens in a browser, no Python); returns the path.

    meshcat: the Meshcat to draw in (None: a new one, closed again when this
    returns).  options: those of `publish_trial`.  The page holds the scene, the
    animation and the viewer (``Meshcat.StaticHtml``); the "Animations" folder
    of its controls plays, pauses and scrubs.
    """
    path = check_destination(path)  # not through a link, not over a folder: refused before drawing
    for field in ("time", "positions", "ship_motion", "reaction_force", "ankle_moment"):
        check_finite_argument(getattr(result, field), f"result.{field}", frame_name="sample",
                              columns=getattr(result, "position_names", None) if field == "positions" else None)
    if options.get("deck_position") is not None:
        check_finite_argument(options["deck_position"], "deck_position", frame_name="sample")
    own = meshcat is None
    if own:
        meshcat = Meshcat()
    publish_trial(result, meshcat, **options)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, [meshcat.StaticHtml().encode("utf-8")])  # complete or not at all
    return path


# --------------------------------------------------------------------------
# Live, during a simulation
# --------------------------------------------------------------------------

@TemplateSystem.define("PersonVisualizer_", T_list=SCALAR_TYPES)
def PersonVisualizer_(T):
    class Impl(LeafSystem_[T]):
        """Draws the person on the deck in Meshcat while a simulation runs (the scene of `publish_trial`).

        .. pydrake_system::

            name: PersonVisualizer
            input_ports:
            - state
            - ship_motion
            - reaction_force (optional: no centre of force when unconnected)
            - ankle_moment (optional)

        ``state`` (q, v) and ``ship_motion`` (12) in the plants' layouts
        (`diagrams.systems.kane_plant`), ``reaction_force`` and
        ``ankle_moment`` in the ship frame.  A periodic publish event every
        ``publish_period`` seconds of simulated time (and one at
        initialization, and on ``ForcedPublish``) sets the poses, with ``time_in_recording`` the
        context's time, so a recording started on the Meshcat
        (``meshcat.StartRecording()``) collects them, as Drake's
        `MeshcatVisualizer` does.  No state; for AutoDiffXd it draws the values.
        """

        def _construct(self, meshcat: Meshcat, params: PendulumParameters, *,
                       translational_input: str = "acceleration", publish_period: float = 1.0 / 30.0,
                       style: SceneStyle = SceneStyle(), base_of_support=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            if translational_input not in ("acceleration", "specific_force"):
                raise ValueError(f"translational_input must be 'acceleration' or 'specific_force', "
                                 f"got {translational_input!r}")
            self._args = dict(translational_input=translational_input, publish_period=publish_period,
                              style=style, base_of_support=base_of_support)
            self._meshcat, self._params = meshcat, params
            self._n = params.num_free
            self._state = self.DeclareVectorInputPort("state", 2 * self._n)
            self._ship = self.DeclareVectorInputPort("ship_motion", 12)
            self._force = self.DeclareVectorInputPort("reaction_force", 3)
            self._moment = self.DeclareVectorInputPort("ankle_moment", 3)
            self._scene = _Scene(meshcat, params, style, base_of_support=base_of_support)
            self._drawn = False
            self.DeclarePeriodicPublishEvent(publish_period, 0.0, self._publish)
            self.DeclareInitializationPublishEvent(self._publish)
            self.DeclareForcedPublishEvent(self._publish)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._meshcat, other._params, **other._args, converter=converter)

        def _values(self, port, context):
            x = port.Eval(context)
            return np.array([xi.value() for xi in x]) if x.dtype == object else np.asarray(x, float)

        def _publish(self, context):
            if not self._drawn:
                self._scene.draw()
                self._drawn = True
            params = self._params
            x = self._values(self._state, context) if self._n else np.zeros(0)
            ship = self._values(self._ship, context)
            cof = None
            if self._force.HasValue(context) and self._moment.HasValue(context):
                cof = centre_of_force(self._values(self._force, context), self._values(self._moment, context))[0]
            f_P = specific_force_person_frame(params, ship, self._args["translational_input"])[0]
            time = float(context.get_time()) if T == float else float(context.get_time().value())
            for path, X in self._scene.poses(ship_angles=ship[SHIP_ANGLES], deck_position=np.zeros(3),
                                             angles=joint_angles(params, x[:self._n])[0],
                                             specific_force_P=f_P, centre_of_force_S=cof):
                self._meshcat.SetTransform(path, X, time)

    return Impl


PersonVisualizer = PersonVisualizer_[None]


def AddPersonVisualizer(builder, trial, meshcat: Meshcat, params: PendulumParameters, **options):
    """Add a `PersonVisualizer` to `builder`, wired to the `trial` system's outputs; returns it.

    trial: a system in `builder` with output ports ``state`` and ``ship_motion``
    (and, if it has them, ``reaction_force`` and ``ankle_moment``): the
    diagram of `diagrams.sea_trial.MakeSeaTrialDiagram`.  options: those of
    `PersonVisualizer` (``translational_input`` must be the trial's,
    ``publish_period`` s, ``style``, ``base_of_support``).
    """
    visualizer = builder.AddNamedSystem("person_visualizer", PersonVisualizer(meshcat, params, **options))
    if params.num_free:
        builder.Connect(trial.GetOutputPort("state"), visualizer.GetInputPort("state"))
    builder.Connect(trial.GetOutputPort("ship_motion"), visualizer.GetInputPort("ship_motion"))
    for name in ("reaction_force", "ankle_moment"):
        if trial.HasOutputPort(name):
            builder.Connect(trial.GetOutputPort(name), visualizer.GetInputPort(name))
    return visualizer
