"""An independent person simulated on a prescribed ship motion: the diagram, the run, what it records.

:func:`simulate_person` wires the deck and person
(:mod:`~diagrams.studies.synthetic.independent.person`), the sensory
channels, Drake's ``DiscreteTimeDelay`` and the neural controller
(:mod:`~diagrams.studies.synthetic.independent.controller`), drives the
deck along the ship's motion (a ``HarmonicMotion`` of
:mod:`data_io.sea_state`: the ship frame S's origin and Bryant angles in the
inertial frame 0, which is Drake's world W) and records, at ``output_rate``,
every body's pose in S, the person's joint angles, its CoM, and each foot's
contact: the deck's total force on the sole (S), its centre of pressure on
the deck (S) and its free moment about the deck's normal, from Drake's
contact results. A fall (the CoM's angle to the deck normal beyond
:data:`FALL_ANGLE`, or the pelvis lower than :data:`FALL_HEIGHT` of its
standing height) ends the run and is recorded as such
(:attr:`PersonTrial.fall`), never an exception.

Stepping (Hof, A. L. et al. 2005, J. Biomech. 38:1-8): the extrapolated
centre of mass ``XcoM = x + v / w0`` (``w0 = sqrt(g / l)``, l the CoM's
height above the ankles) is computed at every sample and the samples
where it lies outside the loaded contact points' convex hull are recorded
(:attr:`PersonTrial.xcom_outside`: the centre of pressure cannot reach it
at that instant). The person's own rule (its neural controller, the rule of
:mod:`~diagrams.studies.synthetic.independent.stepping`) judges the XcoM
against its standing feet's whole soles and, when it stays outside for a
short dwell, steps in the dynamics: the foot lifted, moved and placed by
the swing leg's joints, the contact loading it again; the other foot's
closing step later.
Each step is recorded (:attr:`PersonTrial.steps`). A person whose XcoM
leaves faster than its steps recover falls, recorded as any fall.
``stepping=None`` (the default) or ``SteppingRule(enabled=False)`` never
steps; a run in which the rule never fires gives the same records either
way. Stepping is opt-in while the person does not yet recover after its
step (the stepping module's status).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Adder, DiscreteTimeDelay, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial
from scipy.spatial import ConvexHull, QhullError

from data_io.checks import check_parameter
from data_io.errors import ParameterError
from data_io.frames import GRAVITY
from data_io.kinematics import bryant_rate_matrix, bryant_rate_matrix_derivative, bryant_rotation
from data_io.sea_state import HarmonicMotion
from data_io.synthetic.independent_body import IndependentPerson
from diagrams.studies.synthetic.independent.controller import (
    UPDATE_PERIOD,
    NeuralController,
    SensoryChannels,
    SwingServo,
    sway_angles,
    tonic_torques,
)
from diagrams.studies.synthetic.independent.person import (
    DECK,
    JOINTS,
    add_person_on_deck,
    place_person,
    tilted_posture,
)
from diagrams.studies.synthetic.independent.stepping import SteppingRule

__all__ = ["FALL_ANGLE", "FALL_HEIGHT", "PersonTrial", "deck_motion", "simulate_person"]

FALL_ANGLE = np.radians(20.0)  # rad, the CoM's angle to the deck normal beyond which the person has fallen
FALL_HEIGHT = 0.75  # of the pelvis' standing height above the deck
_KNOT = 0.02  # s, the deck trajectory's knots (cubic Hermite with exact rates)


@dataclass(frozen=True)
class PersonTrial:
    """What :func:`simulate_person` records, N samples on its time grid (s, the ship motion's clock).

    Attributes:
        time: (N,) s.
        joint_names: the 16 joints (``person.JOINTS``); ``joint_angles`` (N, 16) rad.
        body_names: the eleven bodies; ``body_rotations`` (N, 11, 3, 3) ``R_S,B``; ``body_origins``
            (N, 11, 3) m, each body frame's origin (its proximal joint) in S.
        com: (N, 3) m, the whole body's CoM in S; ``com_velocity`` (N, 3) m/s its velocity relative to S, in S.
        foot_force: {"left", "right"} (N, 3) N, the deck's force on the sole, S.
        foot_centre: {"left", "right"} (N, 3) m, its centre of pressure on the deck, S (NaN when unloaded).
        foot_free_moment: {"left", "right"} (N,) N m, about the deck normal at that centre.
        contact_loaded: {"left", "right"} (N, 6) bool, each contact sphere touching.
        xcom_outside: (N,) bool, Hof's extrapolated CoM outside the base of support.
        actuation: (N, 16) N m, the controller's feed-forward efforts.
        contact_force_world: (N, 3) N, the deck's total force on the person, world W (inertial);
            ``com_velocity_world`` (N, 3) m/s the CoM's velocity in W (Newton's law for the whole body:
            ``m dv/dt = F + m g``).
        fall: None, or {"time": s, "reason": str}.
        deck_tracking_error: m, the largest distance between the deck point's prescribed and simulated
            positions.
        mass: kg; ``direction`` rad; ``deck_point`` (3,) m, D in S (the deck below the ankles' midpoint).
        steps: the person's steps, in order, each a dict: ``foot`` ("left"/"right"), ``exit_time`` s (the
            XcoM's exit that the rule answered), ``start`` and ``end`` s (lift-off and landing),
            ``displacement`` (3,) m (the ankle's, landing less lift-off, in S), ``closing_foot`` (the other; the
            stepped foot itself when it returned to its place), ``closing_start`` and ``closing_end`` s (its closing step's lift-off and landing; None if the run
            ended before), ``closing_displacement`` (3,) m (None likewise).
    """

    time: np.ndarray
    joint_names: tuple
    joint_angles: np.ndarray
    body_names: tuple
    body_rotations: np.ndarray
    body_origins: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    foot_force: dict
    foot_centre: dict
    foot_free_moment: dict
    contact_loaded: dict
    xcom_outside: np.ndarray
    actuation: np.ndarray
    contact_force_world: np.ndarray
    com_velocity_world: np.ndarray
    fall: dict | None
    deck_tracking_error: float
    mass: float
    direction: float
    deck_point: np.ndarray
    steps: tuple = ()

    @property
    def fell(self) -> bool:
        return self.fall is not None


def _ramp(time, start, duration):
    """(r, r', r'') of the quintic smooth step from 0 at ``start`` to 1 at ``start + duration`` (1 without one)."""
    if duration <= 0:
        one = np.ones_like(time)
        return one, 0.0 * one, 0.0 * one
    u = np.clip((time - start) / duration, 0.0, 1.0)
    inside = (u > 0) & (u < 1)
    r = u**3 * (10 - 15 * u + 6 * u**2)
    rd = np.where(inside, 30 * u**2 * (1 - u) ** 2 / duration, 0.0)
    rdd = np.where(inside, 60 * u * (1 - u) * (1 - 2 * u) / duration**2, 0.0)
    return r, rd, rdd


def deck_motion(harmonics: HarmonicMotion, deck_point: np.ndarray, time: np.ndarray, *,
                ramp: tuple[float, float] = (0.0, 0.0)):
    """The deck point D's prescribed motion at ``time``: (q, v, a) (N, 6) of the deck joints (D's position in
    W and the ship's Bryant angles; their rates and accelerations), the gravito-inertial up (N, 3) in W, the
    angular acceleration ``alpha`` (N, 3) in S and ``E`` (N, 3, 3) (``w_0S_S = E theta_dot``).

    ``ramp`` = (start, duration): the ship's six DOFs times a quintic smooth step from 0 to 1 over that
    span (the deck at rest and level before it, the ship's own motion after it: a trial's warm-up).
    """
    time = np.asarray(time, dtype=float)
    x, xd, xdd = harmonics.dof_derivatives(time)
    r_, rd, rdd = (np.asarray(v)[:, None] for v in _ramp(time, *ramp))
    x, xd, xdd = r_ * x, r_ * xd + rd * x, r_ * xdd + 2 * rd * xd + rdd * x
    angles, rates, rates_dot = x[:, :3], xd[:, :3], xdd[:, :3]
    R = bryant_rotation(angles)  # R_0S
    E = bryant_rate_matrix(angles)
    w = np.einsum("nij,nj->ni", E, rates)  # w_0S_S
    alpha = (np.einsum("nij,nj->ni", E, rates_dot)
             + np.einsum("nij,nj->ni", bryant_rate_matrix_derivative(angles, rates), rates))
    r = np.asarray(deck_point, dtype=float)
    p = x[:, 3:] + R @ r
    v = xd[:, 3:] + np.einsum("nij,nj->ni", R, np.cross(w, r))
    a = xdd[:, 3:] + np.einsum("nij,nj->ni", R, np.cross(alpha, r) + np.cross(w, np.cross(w, r)))
    q = np.column_stack([p, angles])
    qd = np.column_stack([v, rates])
    qdd = np.column_stack([a, rates_dot])
    f = a + np.array([0.0, 0.0, GRAVITY])
    up = f / np.linalg.norm(f, axis=1, keepdims=True)
    return q, qd, qdd, up, alpha, E


def _deck_sources(builder, harmonics, deck_point, start, end, ramp):
    time = np.arange(start, end + 2 * _KNOT, _KNOT)
    q, qd, qdd, _, alpha, E = deck_motion(harmonics, deck_point, time, ramp=ramp)
    state = PiecewisePolynomial.CubicHermite(time, np.vstack([q.T, qd.T]), np.vstack([qd.T, qdd.T]))
    # feed-forward: the plate's inertia times its acceleration (isotropic inertia about D: E^T I alpha),
    # gravity on the vertical drive
    ff = np.column_stack([DECK.mass * (qdd[:, :3] + [0.0, 0.0, GRAVITY]),
                          DECK.inertia * np.einsum("nji,nj->ni", E, alpha)])
    feed = PiecewisePolynomial.FirstOrderHold(time, ff.T)
    return (builder.AddSystem(TrajectorySource(state)), builder.AddSystem(TrajectorySource(feed)), q)


def simulate_person(person: IndependentPerson, harmonics: HarmonicMotion, *, direction: float,
                    deck_point: np.ndarray, start: float, duration: float, output_rate: float = 100.0,
                    ramp_duration: float = 0.0, rng: np.random.Generator,
                    stepping: SteppingRule | None = None,
                    push: tuple[float, float, np.ndarray] | None = None) -> PersonTrial:
    """Simulate ``person`` standing at ``deck_point`` (D in S, m) facing ``direction`` (rad) from ``start``
    for ``duration`` s of the ship's clock (module docstring); ``rng`` draws the motor noise and drift.

    ``ramp_duration`` > 0: the ship's motion grows smoothly from rest over that first span
    (:func:`deck_motion`'s ``ramp``), so that the person, placed on a level deck at rest, is in its
    controller's equilibrium at the start; what follows is the ship's own motion.

    ``stepping``: the person's stepping rule (module docstring); None or ``enabled=False``: it never steps.
    ``push``: (start s, duration s, force (3,) N in S), a constant force on the trunk at its CoM over that span
    (a push, as in perturbation experiments of stepping); None: none.
    """
    ramp = (float(start), float(ramp_duration))
    body, balance = person.body, person.balance
    builder = DiagramBuilder()
    model = add_person_on_deck(builder, body, balance)
    plant = model.plant
    deck_state, deck_feed, q_deck = _deck_sources(builder, harmonics, deck_point, start, start + duration, ramp)
    builder.Connect(deck_state.get_output_port(), plant.get_desired_state_input_port(model.deck))
    builder.Connect(deck_feed.get_output_port(), plant.get_actuation_input_port(model.deck))
    if push is not None:
        push_start, push_duration, push_force = push
        check_parameter(push_start, "push start", -1e9, 1e9, "s")
        check_parameter(push_duration, "push duration", 0.0, 60.0, "s")
        push_force = np.asarray(push_force, dtype=float)
        if push_force.shape != (3,) or not np.all(np.isfinite(push_force)):
            raise ParameterError(f"push force {push_force!r} is not a finite (3,) vector", name="push",
                                 expected="(start s, duration s, force (3,) N in S)")
        pusher = builder.AddSystem(_Push(model, push_start, push_duration, push_force))
        builder.Connect(pusher.get_output_port(), plant.get_applied_spatial_force_input_port())
        builder.Connect(plant.get_state_output_port(), pusher.get_input_port())

    # the habitual posture on the deck at the start: references, tonic torques
    steps = int(np.ceil(duration / UPDATE_PERIOD)) + 2
    grid = start + UPDATE_PERIOD * np.arange(steps)
    _, _, _, up, _, _ = deck_motion(harmonics, deck_point, grid, ramp=ramp)
    scratch = plant.CreateDefaultContext()
    _set_deck(model, scratch, harmonics, deck_point, start, ramp)
    X_WD = plant.EvalBodyPoseInWorld(scratch, model.deck_body)
    place_person(model, scratch, X_WD, direction)
    references = sway_angles(model, scratch, direction, X_WD.rotation().matrix()[:, 2], balance.visual_reference)
    references[[1, 2, 4, 5]] = references[[0, 0, 3, 3]]  # the habit: the same lean to each channel's vertical
    # at the start the person stands in its controller's equilibrium: along the sensory weights' mean vertical,
    # leaning as is its habit
    R_WP = X_WD.rotation().matrix() @ RotationMatrix.MakeZRotation(direction).matrix()
    normal = X_WD.rotation().matrix()[:, 2]
    visual = normal if balance.visual_reference == "cabin" else np.array([0.0, 0.0, 1.0])
    mean_up = (balance.proprioceptive_weight * normal + balance.graviceptive_weight * up[0]
               + balance.visual_weight * visual)
    start_posture = tilted_posture(model.posture, R_WP.T @ (mean_up / np.linalg.norm(mean_up)))
    place_person(model, scratch, X_WD, direction, start_posture)
    sensed = sway_angles(model, scratch, direction, up[0], balance.visual_reference)
    tonic = tonic_torques(model, scratch)
    mass = plant.CalcTotalMass(scratch, [model.person])
    com0 = plant.CalcCenterOfMassPositionInWorld(scratch, [model.person])
    height = float((X_WD.inverse() @ com0)[2])
    mgh = mass * GRAVITY * (height - body.ankle_height)
    hip0 = plant.EvalBodyPoseInWorld(scratch, model.bodies["pelvis"]).translation()
    trunk_mgh = GRAVITY * sum(model.bodies[n].default_mass() * float(
        (plant.EvalBodyPoseInWorld(scratch, model.bodies[n]).multiply(model.bodies[n].default_com()) - hip0)
        @ X_WD.rotation().matrix()[:, 2]) for n in ("trunk", "head", "left_arm", "right_arm"))

    # the controller: channels (relative to the ship's clock, so the grid is shifted), delay, neural law
    sensors = builder.AddSystem(SensoryChannels(model, direction, up, balance.visual_reference, start))
    delay_steps = max(1, int(round(balance.neural_delay / UPDATE_PERIOD)))
    delay = builder.AddSystem(DiscreteTimeDelay(UPDATE_PERIOD, delay_steps, len(references)))
    neural = builder.AddSystem(NeuralController(model, balance, references, tonic, mgh, trunk_mgh,
                                                rng.standard_normal((steps, 2)), start,
                                                set_points=np.array([start_posture[n] for n in JOINTS]),
                                                stepping=stepping, direction=direction, gravitoinertial_up=up))
    builder.Connect(plant.get_state_output_port(), sensors.get_plant_state_input_port())
    builder.Connect(sensors.get_output_port(), delay.get_input_port())
    builder.Connect(delay.get_output_port(), neural.get_delayed_channels_input_port())
    builder.Connect(plant.get_state_output_port(), neural.get_plant_state_input_port())
    if stepping is not None and stepping.enabled:  # the swing's motor command at the plant's rate, added
        servo = builder.AddSystem(SwingServo(model))
        adder = builder.AddSystem(Adder(2, len(JOINTS)))
        builder.Connect(plant.get_state_output_port(), servo.get_input_port(0))
        builder.Connect(neural.GetOutputPort("person_desired_state"), servo.get_input_port(1))
        builder.Connect(neural.GetOutputPort("swing_gains"), servo.get_input_port(2))
        builder.Connect(neural.GetOutputPort("person_actuation"), adder.get_input_port(0))
        builder.Connect(servo.get_output_port(), adder.get_input_port(1))
        builder.Connect(adder.get_output_port(), plant.get_actuation_input_port(model.person))
    else:
        builder.Connect(neural.GetOutputPort("person_actuation"), plant.get_actuation_input_port(model.person))
    builder.Connect(neural.GetOutputPort("person_desired_state"), plant.get_desired_state_input_port(model.person))
    diagram = builder.Build()

    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    context.SetTime(start)
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositionsAndVelocities(plant_context, plant.GetPositionsAndVelocities(scratch))
    _set_deck(model, plant_context, harmonics, deck_point, start, ramp, velocities=True)
    # the person moves with the deck at first (every body at rest relative to it)
    V_WD = plant.EvalBodySpatialVelocityInWorld(plant_context, model.deck_body)
    p_DP_W = (plant.EvalBodyPoseInWorld(plant_context, model.bodies["pelvis"]).translation()
              - plant.EvalBodyPoseInWorld(plant_context, model.deck_body).translation())
    plant.SetFreeBodySpatialVelocity(plant_context, model.bodies["pelvis"], V_WD.Shift(p_DP_W))
    # the delay line starts full of the channels sensed at the start (the person has stood so for a while)
    delay_context = delay.GetMyMutableContextFromRoot(context)
    delay_context.get_mutable_discrete_state(0).SetFromVector(np.tile(sensed, delay_steps + 1))
    simulator.Initialize()
    return _record(model, simulator, diagram, neural, harmonics, deck_point, direction, start, duration,
                   output_rate, mass, hip0, X_WD, ramp)


class _Push(LeafSystem):
    """A constant force (N, given in S) on the trunk's CoM from ``start`` for ``duration`` s, else none."""

    def __init__(self, model, start, duration, force_S):
        super().__init__()
        self._model, self._span = model, (float(start), float(start) + float(duration))
        self._force = np.asarray(force_S, dtype=float)
        self._context = model.plant.CreateDefaultContext()
        self.DeclareVectorInputPort("plant_state", model.plant.num_multibody_states())
        self.DeclareAbstractOutputPort("push", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
                                       self._calc)

    def _calc(self, context, output):
        trunk = self._model.bodies["trunk"]
        t = context.get_time()
        force = np.zeros(3)
        if self._span[0] <= t < self._span[1]:
            plant = self._model.plant
            plant.SetPositionsAndVelocities(self._context, self.get_input_port().Eval(context))
            R_WD = plant.EvalBodyPoseInWorld(self._context, self._model.deck_body).rotation().matrix()
            force = R_WD @ self._force  # S and D share their axes
        push = ExternallyAppliedSpatialForce()
        push.body_index = trunk.index()
        push.p_BoBq_B = trunk.default_com()
        push.F_Bq_W = SpatialForce(np.zeros(3), force)
        output.set_value([push])


def _set_deck(model, context, harmonics, deck_point, t, ramp, velocities=False):
    q, qd, _, _, _, _ = deck_motion(harmonics, deck_point, np.array([t]), ramp=ramp)
    for joint, value, rate in zip(model.deck_joints, q[0], qd[0]):
        if hasattr(joint, "set_translation"):
            joint.set_translation(context, value)
            if velocities:
                joint.set_translation_rate(context, rate)
        else:
            joint.set_angle(context, value)
            if velocities:
                joint.set_angular_rate(context, rate)


def _foot_contacts(model, plant_context, X_SW):
    """Per foot: force (3,) S, centre (3,) S, free moment about the deck normal, loaded spheres (6,)."""
    plant = model.plant
    results = plant.get_contact_results_output_port().Eval(plant_context)
    out = {side: [np.zeros(3), np.zeros(3), [], np.zeros(6, bool)] for side in ("left", "right")}
    feet = {plant.GetBodyByName(f"{side}_foot", model.person).index(): side for side in ("left", "right")}
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        a, b = info.bodyA_index(), info.bodyB_index()
        force = np.asarray(info.contact_force())  # on B, W
        if b in feet:
            side, f = feet[b], force
        elif a in feet:
            side, f = feet[a], -force
        else:
            continue
        p = np.asarray(info.contact_point())
        entry = out[side]
        entry[0] = entry[0] + f
        entry[2].append((p, f))
    rows = {}
    R_SW = X_SW.rotation().matrix()
    for side, (force, _, pairs, loaded) in out.items():
        f_S = R_SW @ force
        if pairs and f_S[2] > 1e-6:
            ps = np.array([X_SW @ p for p, _ in pairs])
            fs = np.array([R_SW @ f for _, f in pairs])
            weights = fs[:, 2] / fs[:, 2].sum()
            centre = weights @ ps
            r = ps - centre
            free = float(np.sum(r[:, 0] * fs[:, 1] - r[:, 1] * fs[:, 0]))
        else:
            centre, free = np.full(3, np.nan), 0.0
        rows[side] = (f_S, centre, free, len(pairs))
    return rows


def _record(model, simulator, diagram, neural, harmonics, deck_point, direction, start, duration, output_rate,
            mass, hip0, X_WD0, ramp):
    plant = model.plant
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    neural_context = neural.GetMyContextFromRoot(context)
    names = tuple(n for n in (s.name for s in model.body.segments()))
    n = int(round(duration * output_rate)) + 1
    time = start + np.arange(n) / output_rate
    q_prescribed, _, _, _, _, _ = deck_motion(harmonics, deck_point, time, ramp=ramp)
    rec = {key: [] for key in ("angles", "R", "p", "com", "vcom", "u", "outside", "F_W", "v_W")}
    feet = {side: {"force": [], "centre": [], "free": [], "loaded": []} for side in ("left", "right")}
    fall, tracking = None, 0.0
    pelvis_height0 = float((X_WD0.inverse() @ hip0)[2])
    points = model.contact_points["left"]
    steps = {}  # count at the lift-off -> the stepping state's last view of that step
    for k, t in enumerate(time):
        simulator.AdvanceTo(t)
        state = neural.step_state(neural_context)
        if state["phase"] not in (0, 6) or state["count"] > 0:
            # a step under way (its count at the landing) or done (not a brace without a step: phase 6)
            # (before its landing: its swing, or the unloading before its lift-off)
            before = state["phase"] == 1 or (state["phase"] == 4 and state["next"] == 0)
            steps[int(state["count"]) - (0 if before else 1)] = state
        X_WD = plant.EvalBodyPoseInWorld(plant_context, model.deck_body)
        tracking = max(tracking, float(np.linalg.norm(X_WD.translation() - q_prescribed[k, :3])))
        # S from D: same axes, D at deck_point in S
        X_SD = RigidTransform(np.asarray(deck_point, dtype=float))
        X_SW = X_SD @ X_WD.inverse()
        R_SW = X_SW.rotation().matrix()
        rec["angles"].append([j.get_angle(plant_context) for j in model.joints.values()])
        poses = [X_SW @ plant.EvalBodyPoseInWorld(plant_context, model.bodies[b]) for b in names]
        rec["R"].append([X.rotation().matrix() for X in poses])
        rec["p"].append([X.translation() for X in poses])
        com_W = plant.CalcCenterOfMassPositionInWorld(plant_context, [model.person])
        v_W = plant.CalcCenterOfMassTranslationalVelocityInWorld(plant_context, [model.person])
        com_S = X_SW @ com_W
        # velocity relative to S: v_W minus the deck's velocity at the CoM, in S
        V_deck = plant.EvalBodySpatialVelocityInWorld(plant_context, model.deck_body)
        r = com_W - X_WD.translation()
        v_rel = R_SW @ (v_W - (V_deck.translational() + np.cross(V_deck.rotational(), r)))
        rec["v_W"].append(v_W)
        rec["com"].append(com_S)
        rec["vcom"].append(v_rel)
        rec["u"].append(neural.GetOutputPort("person_actuation").Eval(neural_context))
        contacts = _foot_contacts(model, plant_context, X_SW)
        loaded_points = []
        rec["F_W"].append(X_SW.rotation().inverse() @ (contacts["left"][0] + contacts["right"][0]))
        for side in ("left", "right"):
            f_S, centre, free, count = contacts[side]
            feet[side]["force"].append(f_S)
            feet[side]["centre"].append(centre)
            feet[side]["free"].append(free)
            X_SF = poses[names.index(f"{side}_foot")]
            sole = np.array([X_SF @ p for p in points])
            touching = (sole[:, 2] - deck_point[2]) <= 1e-4  # the sphere's lowest point in the deck
            feet[side]["loaded"].append(touching)
            loaded_points.extend(sole[touching, :2])
        # Hof's extrapolated CoM against the loaded soles' convex hull
        l = com_S[2] - deck_point[2] - model.body.ankle_height
        w0 = np.sqrt(GRAVITY / max(l, 0.1))
        xcom = com_S[:2] + v_rel[:2] / w0
        rec["outside"].append(not _inside_hull(xcom, np.array(loaded_points)))
        # a fall
        up = X_SW.rotation().matrix() @ X_WD.rotation().matrix()[:, 2]  # the deck normal in S: (0, 0, 1)
        # from the standing feet's ankles (both, unless one is off the deck: a step's swing)
        standing = [side for side in ("left", "right") if feet[side]["loaded"][-1].any()] or ["left", "right"]
        mid = np.mean([poses[names.index(f"{side}_foot")].translation() for side in standing], axis=0)
        lean = np.arccos(np.clip((com_S - mid) @ up / np.linalg.norm(com_S - mid), -1, 1))
        pelvis = poses[names.index("pelvis")].translation()[2] - deck_point[2]
        if lean > FALL_ANGLE or pelvis < FALL_HEIGHT * pelvis_height0:
            fall = {"time": float(t), "reason": "lean" if lean > FALL_ANGLE else "pelvis_low"}
            time = time[: k + 1]
            break
    as_array = {key: np.array(value) for key, value in rec.items()}
    step_records = _step_records(steps, time, as_array["p"], names)
    return PersonTrial(
        time=time, joint_names=tuple(JOINTS), joint_angles=as_array["angles"], body_names=names,
        body_rotations=as_array["R"], body_origins=as_array["p"], com=as_array["com"],
        com_velocity=as_array["vcom"],
        foot_force={s: np.array(feet[s]["force"]) for s in feet},
        foot_centre={s: np.array(feet[s]["centre"]) for s in feet},
        foot_free_moment={s: np.array(feet[s]["free"]) for s in feet},
        contact_loaded={s: np.array(feet[s]["loaded"]) for s in feet},
        xcom_outside=as_array["outside"].astype(bool), actuation=as_array["u"],
        contact_force_world=as_array["F_W"], com_velocity_world=as_array["v_W"], fall=fall,
        deck_tracking_error=tracking, mass=float(mass), direction=float(direction),
        deck_point=np.asarray(deck_point, dtype=float), steps=step_records)


def _step_records(states, time, origins, names) -> tuple:
    """:attr:`PersonTrial.steps` from the stepping state's last view of each step and the recorded ankles."""
    out = []

    def at(t, side):
        i = names.index(f"{side}_foot")
        return np.array([np.interp(t, time, origins[:, i, j]) for j in range(3)])

    def known(t):
        return t is not None and np.isfinite(t) and t <= time[-1]

    for key in sorted(states):
        s = states[key]
        foot = ("left", "right")[int(s["foot"])]
        other = "right" if foot == "left" else "left"
        if s["closing_side"] > 0:  # the recover stance's closing foot (the stepped foot itself when it returned)
            other = ("left", "right")[int(s["closing_side"]) - 1]
        landed, closed = known(s["landing"]), known(s["return_landing"])
        out.append({"foot": foot, "exit_time": s["exit_time"], "start": s["lift_off"],
                    "end": s["landing"] if landed else None,
                    "displacement": (at(s["landing"], foot) - at(s["lift_off"], foot)) if landed else None,
                    "closing_foot": other,
                    "closing_start": s["return_lift_off"] if known(s["return_lift_off"]) else None,
                    "closing_end": s["return_landing"] if closed else None,
                    "closing_displacement": ((at(s["return_landing"], other) - at(s["return_lift_off"], other))
                                             if closed else None)})
    return tuple(out)


def _inside_hull(point, points) -> bool:
    """Whether ``point`` (2,) lies in the convex hull of ``points`` (M, 2) (False for fewer than 3)."""
    if len(points) < 3:
        return False
    try:
        hull = ConvexHull(points)
    except QhullError:  # the loaded points on a line: no area to stand on
        return False
    return bool(np.all(hull.equations[:, :2] @ point + hull.equations[:, 2] <= 1e-12))
