"""The independent person's balance: Peterka's independent-channel model on a ship, with hip and frontal channels.

Not the thesis' eq. 5.27 and not the package's sensory controller: a
controller from the posture-control literature (sources and ranges at
:class:`data_io.synthetic.independent_body.IndependentBalance`), acting on
the ``MultibodyPlant`` person of :mod:`diagrams.studies.synthetic.independent.person`.

.. pydrake_system::

    name: SensoryChannels
    input_ports:
    - plant_state
    output_ports:
    - channels

.. pydrake_system::

    name: NeuralController
    input_ports:
    - delayed_channels
    output_ports:
    - person_actuation

Sensing (:class:`SensoryChannels`, evaluated when the delay line samples
it). The body's sway is the angle of the line from the ankles' midpoint to
the whole body's CoM, measured against three verticals that differ on a
ship: the deck's normal (proprioception: the CoM's angle to the feet),
the gravito-inertial vertical at the deck point (graviception: the
otoliths' specific force ``f = a - g``, ``v = f/|f|``), and the visual
vertical (``"cabin"``: the deck's normal, walls and floor of an enclosed
space; ``"horizon"``: the true vertical). Each angle is split into a pitch
in the plane of the person's forward axis (positive leaning forward) and a
roll in the plane of its left axis (positive leaning right); the trunk's
pitch to the gravito-inertial vertical is the hip channel's signal.

Delay: every channel passes a discrete delay line of ``round(tau / h)``
samples (Drake's ``DiscreteTimeDelay``, h = :data:`UPDATE_PERIOD`).

Control (:class:`NeuralController`, a zero-order hold at ``h``; Peterka 2002
eqs. 1-3):

- sagittal: ``e = W_P a_P + W_G a_G + W_V a_V - (lean + d(t))`` with the
  habitual lean and a slow drift ``d`` (an Ornstein-Uhlenbeck process);
  the ankles' plantarflexion torque (both together) is
  ``T = m g h (K_P e + K_D de/dt + K_I int e) + n(t)``, ``n`` coloured
  motor noise (white noise through a first-order low-pass); the integral
  starts at the value that holds the starting posture against gravity
  (and follows a slope of the deck from there);
- hip strategy: the hips pull the trunk back to its habitual angle to the
  gravito-inertial vertical, ``T_h = m_t g h_t (K_h e_t + D_h de_t/dt)``
  (Horak & Nashner 1986);
- frontal: the roll error (the same weights) drives the hips' and ankles'
  roll, :data:`HIP_SHARE` at the hips (Winter et al. 1996, loading and unloading), turning the
  legs back as a parallelogram (a CoM to the right: the shanks turned left
  on the feet, the thighs left under the pelvis);
- every joint also has its undelayed intrinsic stiffness and damping (the
  plant's PD, :mod:`~diagrams.studies.synthetic.independent.person`) and,
  but for the ankles' pitch, its constant tonic torque (what holds the
  starting posture against gravity, :func:`tonic_torques`); the set-points of the ankles', hips' roll and lumbar roll
  follow their angles with the time constant :data:`SET_POINT_TIME` (the
  controller's second output, the plant's desired state).

Stepping (:mod:`~diagrams.studies.synthetic.independent.stepping`, opt-in): the
neural controller carries the person's stepping rule and its state machine
(:data:`STEP_STATE`); :class:`SwingServo` applies the swing's motor command at the
plant's rate. On the step stance of the rule's ``stance="capture"`` the legs' torques
are the step stance's CoP law's (:func:`distribute_centre_of_pressure`,
:func:`stance_torques`; the stepping module's docstring) in place of the ankles' law,
the legs' tonic torques and the frontal channel; with ``stance="recover"`` that law also acts in a brace
(the feet in place), during the weight shift before a closing step and on the closed stance, until the standing
controller resumes (the stepping module's docstring; the XcoM there the gravito-inertial one, from the
``gravitoinertial_up`` the controller is given).

Not a ``TemplateSystem``: the person's plant is discrete with contact and is
never linearized; these systems exist only to be simulated.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem
from scipy.optimize import lsq_linear

from data_io.frames import GRAVITY
from data_io.synthetic.independent_body import IndependentBalance
from diagrams.studies.synthetic.independent.person import JOINTS, PersonModel
from diagrams.studies.synthetic.independent.stepping import (
    LEG_JOINTS,
    base_of_support,
    SteppingRule,
    extrapolated_com,
    plan_step,
    step_wanted,
    swing_leg_angles,
    swing_target,
)

__all__ = ["CHANNELS", "STEP_PHASES", "STEP_STATE", "UPDATE_PERIOD", "NeuralController", "SensoryChannels",
           "SwingServo", "distribute_centre_of_pressure", "stance_torques", "sway_angles", "tonic_torques"]

UPDATE_PERIOD = 0.01  # s, the controller's sample period h (and the delay line's)
#: s, the time constant with which the intrinsic set-points of the ankles
#: follow the joints' angles: muscles stiff about the posture held over the last seconds (on a slope, a
#: person's ankles are stiff about the slope's angle, not about the level's)
SET_POINT_TIME = 2.0
#: The hips' share of the frontal channel's torque (the rest at the ankles): frontal balance is the hips'
#: loading and unloading of the feet (Winter et al. 1996); a foot's own roll torque is limited to its half
#: width times its load, which an ankle share of a half would exceed and roll the foot onto its edge.
HIP_SHARE = 0.9
#: The joints whose intrinsic set-points adapt (the others hold the habitual posture: knees, hips' pitch, neck).
ADAPTING = ("ankle_pitch", "ankle_roll")
#: Of a sole's half length and half width from its middle: how far the step stance's law moves a foot's
#: centre of pressure (short of the edges, where the foot would roll over).
COP_REACH = 0.8
#: Of the weight: a foot carrying less has its centre of pressure's reach in the step stance's law scaled down
#: in proportion (an unloaded foot's ankle torque would turn the foot on the deck instead of loading it).
LOADED_SHARE = 0.3
#: The sensed channels, in order (rad).
CHANNELS = ("pitch_deck", "pitch_gravitoinertial", "pitch_visual", "roll_deck", "roll_gravitoinertial",
            "roll_visual", "trunk_pitch_gravitoinertial")


def _angles(r, forward, left, vertical):
    """(pitch, roll) rad of the vector ``r`` to ``vertical`` in the planes of ``forward`` and ``left``."""
    f = forward - (forward @ vertical) * vertical
    f /= np.linalg.norm(f)
    l = left - (left @ vertical) * vertical
    l /= np.linalg.norm(l)
    up = r @ vertical
    return np.arctan2(r @ f, up), np.arctan2(-(r @ l), up)


def sway_angles(model: PersonModel, context, direction: float, gravitoinertial_up: np.ndarray,
                visual_reference: str) -> np.ndarray:
    """The :data:`CHANNELS` at the plant ``context`` (module docstring); ``gravitoinertial_up`` (3,) in W."""
    plant = model.plant
    com = plant.CalcCenterOfMassPositionInWorld(context, [model.person])
    ankles = 0.5 * (plant.EvalBodyPoseInWorld(context, model.bodies["left_foot"]).translation()
                    + plant.EvalBodyPoseInWorld(context, model.bodies["right_foot"]).translation())
    R_WD = plant.EvalBodyPoseInWorld(context, model.deck_body).rotation().matrix()
    c, s = np.cos(direction), np.sin(direction)
    forward, left = R_WD @ np.array([c, s, 0.0]), R_WD @ np.array([-s, c, 0.0])
    normal = R_WD[:, 2]
    r = com - ankles
    vertical_visual = normal if visual_reference == "cabin" else np.array([0.0, 0.0, 1.0])
    p_d, r_d = _angles(r, forward, left, normal)
    p_g, r_g = _angles(r, forward, left, gravitoinertial_up)
    p_v, r_v = _angles(r, forward, left, vertical_visual)
    trunk_axis = plant.EvalBodyPoseInWorld(context, model.bodies["trunk"]).rotation().matrix()[:, 2]
    t_g, _ = _angles(trunk_axis, forward, left, gravitoinertial_up)
    return np.array([p_d, p_g, p_v, r_d, r_g, r_v, t_g])


def _leg_weight_moment(model: PersonModel, context, side: str, part: str, joint):
    """(pose of the leg joint's child frame in W, its axis in W, the moment (3,) N m about it in W of the
    weights of the leg's segments below it): what a leg joint holds besides its foot's reaction."""
    plant = model.plant
    below = {"hip": ("thigh", "shank", "foot"), "knee": ("shank", "foot"), "ankle": ("foot",)}[part]
    X_WJ = joint.frame_on_child().CalcPoseInWorld(context)
    axis = X_WJ.rotation().matrix() @ joint.revolute_axis()
    moment = np.zeros(3)
    for segment in below:
        b = model.bodies[f"{side}_{segment}"]
        p = plant.EvalBodyPoseInWorld(context, b).multiply(b.default_com())
        moment += np.cross(p - X_WJ.translation(), [0.0, 0.0, -b.default_mass() * GRAVITY])
    return X_WJ, axis, moment


def tonic_torques(model: PersonModel, context, shares: dict | None = None) -> np.ndarray:
    """N m, the actuators' efforts that hold the configuration in ``context`` still against gravity (JOINTS'
    order; ``person``'s module docstring for signs), each foot's reaction its share of the weight (``shares``
    {side: fraction}, default half each; a swinging foot's 0), upward, on the sole's plane where the vertical
    through the whole body's CoM meets it, moved sideways below its own ankle.

    Upper-body joints (the tree's outboard bodies above them) hold their outboard bodies' weight
    (``-CalcGravityGeneralizedForces``); a leg's joint holds what is below it, its segments' weight and
    the foot's reaction.
    """
    plant = model.plant
    shares = {"left": 0.5, "right": 0.5} if shares is None else shares
    gravity = plant.CalcGravityGeneralizedForces(context)
    mass = plant.CalcTotalMass(context, [model.person])
    com = plant.CalcCenterOfMassPositionInWorld(context, [model.person])
    u = np.zeros(len(JOINTS))
    for i, (name, joint) in enumerate(model.joints.items()):
        if name.startswith(("left_", "right_")) and not name.endswith("shoulder"):
            side, part = name.split("_")[:2]
            X_WJ, axis, moment = _leg_weight_moment(model, context, side, part, joint)
            X_WF = plant.EvalBodyPoseInWorld(context, model.bodies[f"{side}_foot"])
            forward, normal = X_WF.rotation().matrix()[:, 0], X_WF.rotation().matrix()[:, 2]
            ankle = X_WF.translation()
            sole = model.contact_points[side][0, 2]
            # below the CoM along gravity on the sole's plane, sideways at the ankle
            plane = ankle + sole * normal
            foot_of_com = com + ((plane - com) @ normal) / normal[2] * np.array([0.0, 0.0, 1.0])
            side_axis = np.cross(normal, forward)
            if shares[side] == 1.0:  # the only foot on the deck: under the CoM as far as its sole reaches
                across = (foot_of_com - ankle) @ side_axis
                reach = np.abs(model.contact_points[side][:, 1]).max()
                centre = foot_of_com + (min(max(across, -reach), reach) - across) * side_axis
            else:
                centre = foot_of_com - ((foot_of_com - ankle) @ side_axis) * side_axis
            along = (centre - ankle) @ forward  # held within the sole (the CoM beyond it: a foot rolling over)
            heel, toe = model.contact_points[side][:, 0].min(), model.contact_points[side][:, 0].max()
            if not heel <= along <= toe:
                centre = centre + (min(max(along, heel), toe) - along) * forward
            moment += np.cross(centre - X_WJ.translation(), [0.0, 0.0, shares[side] * mass * GRAVITY])
            u[i] = -(moment @ axis)
        else:
            u[i] = -gravity[joint.velocity_start()]
    return u


def stance_torques(model: PersonModel, context, reactions: dict) -> np.ndarray:
    """N m, the legs' efforts (JOINTS' order, zero for the other joints) that hold the configuration in
    ``context`` against gravity with each foot's reaction ``reactions[side]`` = (point (3,) m, force (3,) N),
    both in W: the statics of the legs' chains, every leg joint holding what is below it (its segments' weight
    and the foot's reaction), as :func:`tonic_torques` does for a vertical reaction; the joint torques that
    make the deck push on each sole with that force at that point when the body moves slowly (the
    contact-force distribution of a balance controller, Hyon, Hale & Cheng 2007, "Full-body compliant
    human-humanoid interaction: balancing in the presence of unknown external forces", IEEE Trans. Robotics
    23:884-898: ``tau = -J^T f``)."""
    u = np.zeros(len(JOINTS))
    for i, (name, joint) in enumerate(model.joints.items()):
        if not name.startswith(("left_", "right_")) or name.endswith("shoulder"):
            continue
        side, part = name.split("_")[:2]
        X_WJ, axis, moment = _leg_weight_moment(model, context, side, part, joint)
        point, force = reactions[side]
        moment += np.cross(np.asarray(point) - X_WJ.translation(), np.asarray(force))
        u[i] = -(moment @ axis)
    return u


def distribute_centre_of_pressure(target: np.ndarray, feet: dict, min_load: float,
                                  alphas: int = 21) -> tuple[dict, dict]:
    """The feet's shares of the weight and their centres of pressure (2,) m whose weighted mean is nearest to
    ``target`` (2,) m, all on the deck's plane: ``feet[side]`` = (ankle (2,), R (2, 2) the foot's axes, sole
    (6, 2) its contact points in the foot's frame); each foot's centre within :data:`COP_REACH` of its sole's
    rectangle, its share within ``[min_load, 1 - min_load]``. For each left share on a grid of ``alphas`` the
    centres are a bounded least squares (the centres' offsets from their soles' middles a hundredth as
    costly); the share of least residual is kept, the lever rule's (the target's projection on the line
    between the soles' middles) among equals."""
    middles, boxes, axes = {}, {}, {}
    for side in _SIDES:
        ankle, R, sole = feet[side]
        low, high = sole.min(axis=0), sole.max(axis=0)
        mid = 0.5 * (low + high)
        middles[side], axes[side] = np.asarray(ankle) + R @ mid, R
        boxes[side] = COP_REACH * 0.5 * (high - low)
    span = middles["left"] - middles["right"]
    lever = float(np.clip((target - middles["right"]) @ span / max(span @ span, 1e-12), min_load, 1.0 - min_load))
    best = None
    for a in np.unique(np.append(np.linspace(min_load, 1.0 - min_load, alphas), lever)):
        # a lightly loaded foot's centre kept near its sole's middle (its ankle's torque within what its load holds)
        lower = -np.concatenate([boxes["left"] * min(1.0, a / LOADED_SHARE),
                                 boxes["right"] * min(1.0, (1.0 - a) / LOADED_SHARE)])
        rhs = target - a * middles["left"] - (1.0 - a) * middles["right"]
        A = np.vstack([np.hstack([a * axes["left"], (1.0 - a) * axes["right"]]), 0.1 * np.eye(4)])
        b = np.concatenate([rhs, np.zeros(4)])
        d = lsq_linear(A, b, bounds=(lower, -lower)).x
        miss = float(np.linalg.norm(A[:2] @ d - rhs))
        cost = (round(miss, 4), abs(a - lever))  # to 0.1 mm, then the lever rule's share
        if best is None or cost < best[0]:
            best = (cost, a, d)
    _, a, d = best
    shares = {"left": float(a), "right": float(1.0 - a)}
    cops = {"left": middles["left"] + axes["left"] @ d[:2], "right": middles["right"] + axes["right"] @ d[2:]}
    return shares, cops


class SensoryChannels(LeafSystem):
    """The sensed sway angles (:data:`CHANNELS`) from the plant's state; the gravito-inertial vertical from the
    prescribed deck motion, sampled on the controller's grid (``gravitoinertial_up``: (K, 3) in W at
    ``start + k h``)."""

    def __init__(self, model: PersonModel, direction: float, gravitoinertial_up: np.ndarray,
                 visual_reference: str, start: float = 0.0):
        super().__init__()
        self._start = float(start)
        self._model, self._direction, self._visual = model, float(direction), visual_reference
        self._up = np.asarray(gravitoinertial_up, dtype=float)
        self._context = model.plant.CreateDefaultContext()
        self._state = self.DeclareVectorInputPort("plant_state", model.plant.num_multibody_states())
        self.DeclareVectorOutputPort("channels", len(CHANNELS), self._calc)

    def get_plant_state_input_port(self):
        return self._state

    def _calc(self, context, output):
        k = min(max(int(round((context.get_time() - self._start) / UPDATE_PERIOD)), 0), len(self._up) - 1)
        self._model.plant.SetPositionsAndVelocities(self._context, self._state.Eval(context))
        output.SetFromVector(sway_angles(self._model, self._context, self._direction, self._up[k], self._visual))


#: The stepping state's phases (:class:`NeuralController`, :mod:`~diagrams.studies.synthetic.independent.stepping`).
STEP_PHASES = ("standing", "swing", "placed", "closing", "shift", "settle", "brace")
_STANDING, _SWING, _PLACED, _RETURN, _SHIFT, _SETTLE, _BRACE = range(7)
#: The stepping state's fields -> their slice (times s on the ship's clock, places m in D, angles rad).
STEP_STATE = {"phase": slice(0, 1), "outside_time": slice(1, 2), "phase_start": slice(2, 3), "foot": slice(3, 4),
              "p_from": slice(4, 7), "p_to": slice(7, 10), "p_home": slice(10, 13), "exit_time": slice(13, 14),
              "count": slice(14, 15), "lift_off": slice(15, 16), "landing": slice(16, 17),
              "return_lift_off": slice(17, 18), "return_landing": slice(18, 19), "q_target": slice(19, 24),
              "q_hold": slice(24, 29), "inertia": slice(29, 34), "ready": slice(34, 35),
              "error_offset": slice(35, 37), "offset_start": slice(37, 38), "swing": slice(38, 39),
              "p_home_other": slice(39, 42), "inside_time": slice(42, 43), "offset_lr": slice(43, 46),
              "next": slice(46, 47), "stance_since": slice(47, 48), "closing_side": slice(48, 49)}
_STEP_SIZE = 49
#: s, the time constant over which the balance errors' offset at a landing fades (the CoM moved over the new
#: stance in about a second).
TRANSFER_TIME = 0.5
_SIDES = ("left", "right")
#: s and m/s (``stance="recover"``): a swing foot still above the deck at the swing's end is lowered at this
#: rate for at most this long before its landing is declared.
_REACH_DOWN = 0.2
_LOWERING = 0.3
#: s (``stance="recover"``): the longest weight shift before a closing step (not over the stepped foot by then:
#: back on the step stance, the closing step tried again when it has settled again).
_SHIFT_LIMIT = 1.0
#: Of the swing time (``stance="recover"``): a foot touching the deck after this much of its swing has landed.
_TOUCHDOWN = 0.8


def _other(side: str) -> str:
    return "right" if side == "left" else "left"


class NeuralController(LeafSystem):
    """The delayed channels to the person's actuation (module docstring); the output is a state (held).

    Args:
        model: The person.
        balance: Its parameters.
        references: (7,) rad, the channels in the habitual posture (what the errors are measured from).
        tonic: (16,) N m, :func:`tonic_torques` of the habitual posture.
        mgh: N m, ``m g h`` of the whole body; ``trunk_mgh`` the trunk's (head, arms, pelvis) about the hips.
        noise: (K, 2) standard normal draws, one row per update (motor noise, lean drift).
        start: s, the time of the first row (the ship's clock).
        set_points: (16,) rad, the intrinsic set-points at the start (default the habitual posture).
        stepping: the person's stepping rule (:mod:`~diagrams.studies.synthetic.independent.stepping`); None or
            ``enabled=False``: never steps (the rule is not evaluated).
        direction: rad, the standing direction (the person frame's forward axis from S's X about Z).
        gravitoinertial_up: (K, 3) the gravito-inertial vertical at the deck in W at ``start + k h`` (as
            :class:`SensoryChannels`'); the stepping rule's ``stance="recover"`` judges its XcoM by it (the
            stepping module's docstring); None: the deck's normal.

    Stepping: while the rule's step, stand or return is under way (the discrete state ``step``,
    :data:`STEP_STATE`), the swinging leg's joints follow the step's inverse kinematics (their PD set-points
    and the swing's motor command), the standing foot takes the ankles' and hips' whole balance torques, and
    the legs' tonic torques are those of the configuration with the feet's loads shared as they stand
    (:func:`tonic_torques`); without a step everything is as without the rule.
    """

    def __init__(self, model: PersonModel, balance: IndependentBalance, references: np.ndarray, tonic: np.ndarray,
                 mgh: float, trunk_mgh: float, noise: np.ndarray, start: float = 0.0,
                 set_points: np.ndarray | None = None, *, stepping: SteppingRule | None = None,
                 direction: float = 0.0, gravitoinertial_up: np.ndarray | None = None):
        super().__init__()
        self._up = None if gravitoinertial_up is None else np.asarray(gravitoinertial_up, dtype=float)
        self._start = float(start)
        self._model = model
        posture = np.array([model.posture[name] for name in JOINTS])
        self._adapting = np.array([name.endswith(ADAPTING) for name in JOINTS])
        initial = posture if set_points is None else np.asarray(set_points, dtype=float)
        self._home = np.array(initial, dtype=float)
        self._b, self._ref, self._tonic = balance, np.asarray(references, float), np.asarray(tonic, float)
        self._mgh, self._tmgh = float(mgh), float(trunk_mgh)
        self._noise = np.asarray(noise, dtype=float)
        self._index = {name: i for i, name in enumerate(JOINTS)}
        self._input = self.DeclareVectorInputPort("delayed_channels", len(CHANNELS))
        self._state = self.DeclareVectorInputPort("plant_state", model.plant.num_multibody_states())
        self._u = self.DeclareDiscreteState(BasicVector(self._tonic.copy()))
        self._desired = self.DeclareDiscreteState(BasicVector(np.concatenate([initial, np.zeros(len(JOINTS))])))
        # memory: previous errors (pitch, roll, trunk), the integral of the pitch and roll errors, the noise
        # filter's state, the drift's state, whether the first sample has been seen
        # the ankles' tonic torque is held by the integrator (so that it follows a slope): its initial state
        ankles = [self._index[f"{side}_ankle_pitch"] for side in ("left", "right")]
        memory = np.zeros(8)
        memory[3] = self._tonic[ankles].sum() / (self._mgh * balance.integral_gain)
        self._tonic[ankles] = 0.0
        self._memory = self.DeclareDiscreteState(BasicVector(memory))
        self._rule = stepping if stepping is not None and stepping.enabled else None
        self._direction = float(direction)
        self._step = self.DeclareDiscreteState(BasicVector(np.zeros(_STEP_SIZE)))
        self._swing_gains = self.DeclareDiscreteState(BasicVector(np.zeros(2 * len(JOINTS))))
        self._scratch = model.plant.CreateDefaultContext()
        self.DeclarePeriodicDiscreteUpdateEvent(UPDATE_PERIOD, 0.0, self._update)
        self.DeclareStateOutputPort("person_actuation", self._u)
        self.DeclareStateOutputPort("person_desired_state", self._desired)
        self.DeclareStateOutputPort("swing_gains", self._swing_gains)
        self._positions = [model.joints[name].position_start() for name in JOINTS]
        self._velocities = [model.joints[name].velocity_start() for name in JOINTS]
        self._legs = {side: [self._index[f"{side}_{name}"] for name in LEG_JOINTS] for side in _SIDES}
        # each leg's joints whose set-points a step holds (the adapting ones follow their own law), and both legs'
        self._held = {side: [i for i in self._legs[side] if not self._adapting[i]] for side in _SIDES}
        self._held_both = self._held["left"] + self._held["right"]

    def get_delayed_channels_input_port(self):
        return self._input

    def get_plant_state_input_port(self):
        return self._state

    def step_state(self, context) -> dict:
        """The stepping state in this system's ``context`` (:data:`STEP_STATE`: field -> value or array)."""
        x = context.get_discrete_state(self._step).get_value()
        return {name: (float(x[s][0]) if s.stop - s.start == 1 else np.array(x[s])) for name, s in STEP_STATE.items()}

    def _update(self, context, discrete_state):
        b, h = self._b, UPDATE_PERIOD
        y = self._input.Eval(context)
        memory = context.get_discrete_state(self._memory).get_value().copy()
        k = min(max(int(round((context.get_time() - self._start) / h)), 0), len(self._noise) - 1)
        # coloured motor noise and the lean's slow drift (exact discretizations of OU processes)
        a_n = np.exp(-h / b.motor_noise_time)
        memory[5] = a_n * memory[5] + np.sqrt(1 - a_n**2) * b.motor_noise * self._noise[k, 0]
        a_d = np.exp(-h / b.lean_drift_time)
        memory[6] = a_d * memory[6] + np.sqrt(1 - a_d**2) * b.lean_drift * self._noise[k, 1]
        w = np.array([b.proprioceptive_weight, b.graviceptive_weight, b.visual_weight])
        e_pitch = w @ (y[0:3] - self._ref[0:3]) - memory[6]
        e_roll = w @ (y[3:6] - self._ref[3:6])
        e_trunk = y[6] - self._ref[6]
        desired = context.get_discrete_state(self._desired).get_value().copy()
        x = self._state.Eval(context)
        step = None
        handover = False
        if self._rule is not None:
            step = context.get_discrete_state(self._step).get_value().copy()
            if self._rule.stance == "recover":
                handover = self._advance_recover(context.get_time(), x, step, desired, (e_pitch, e_roll))
            else:
                self._advance_step(context.get_time(), x, step, desired, (e_pitch, e_roll))
            # after a landing the errors are measured from the new stance, what they were at the landing
            # fading out over TRANSFER_TIME (the CoM brought over the new stance, not thrown at it)
            since = context.get_time() - step[STEP_STATE["offset_start"]][0]
            if since >= 0.0 and np.any(step[STEP_STATE["error_offset"]] != 0.0):
                fade = np.exp(-since / TRANSFER_TIME)
                e_pitch = e_pitch - fade * step[STEP_STATE["error_offset"]][0]
                e_roll = e_roll - fade * step[STEP_STATE["error_offset"]][1]
                if since < 0.5 * h:  # the landing: the rates start from the offset errors, not a kick
                    memory[0:2] = (e_pitch, e_roll)
        errors = np.array([e_pitch, e_roll, e_trunk])
        if memory[7] == 0.0:  # the first sample: no rate yet
            memory[0:3] = errors
            memory[7] = 1.0
        rates = (errors - memory[0:3]) / h
        memory[0:3] = errors
        memory[3] += h * e_pitch
        memory[4] += h * e_roll
        phase = _STANDING if step is None else int(step[0])
        recover = step is not None and self._rule.stance == "recover"
        if handover:  # the standing controller resumes: its integral takes over the ankles' pitch torque held now
            previous = context.get_discrete_state(self._u).get_value()
            ankles = [self._index[f"{side}_ankle_pitch"] for side in _SIDES]
            memory[3] = previous[ankles].sum() / (self._mgh * b.integral_gain)
        if phase == _STANDING and step is not None and step[STEP_STATE["count"]][0] > 0 and not recover:
            phase = _PLACED  # standing after a step: the feet's loads as they are, not the habitual halves
        u = self._tonic.copy()
        shares = {"left": 0.5, "right": 0.5}
        if phase != _STANDING and (not recover or phase in (_SWING, _RETURN)):
            u = self._stepping_tonic(x, step, phase)
            if phase in (_SWING, _RETURN):
                swing = _SIDES[int(step[38])]
                shares = {swing: 0.0, _other(swing): 1.0}
            else:  # on the new stance: each foot's share of the balance torques by where the CoM stands
                shares = self._load_shares(x)
        ankle = self._mgh * (b.active_stiffness * e_pitch + b.active_damping * rates[0]
                             + b.integral_gain * memory[3] + memory[5])
        if phase in (_SWING, _RETURN):  # a swing: the step, not the ankles, balances; the integral waits
            memory[3] -= h * e_pitch
            memory[4] -= h * e_roll
            ankle = 0.0
        hip = self._tmgh * (b.hip_gain * e_trunk + b.hip_damping * rates[2])
        frontal = self._mgh * (b.frontal_gain * e_roll + b.frontal_damping * rates[1])
        capture = step is not None and ((int(step[0]) == _PLACED and self._rule.stance == "capture")
                                        or (recover and phase not in (_STANDING, _SWING, _RETURN)))
        if capture:  # the step stance's CoP law: the legs' loads and the soles' centres of pressure
            centre = None
            if phase == _SHIFT:  # the weight shifted onto the foot that stays before the other's lift-off
                centre = _other(_SIDES[int(step[STEP_STATE["swing"]][0])])
            u = self._capture_torques(x, context.get_time(), centre=centre)
            memory[3] -= h * e_pitch  # the ankles' law and its integral wait
            memory[4] -= h * e_roll
            for side in ("left", "right"):
                u[self._index[f"{side}_hip_pitch"]] += 0.5 * hip
        for side in (() if capture else ("left", "right")):
            share = shares[side]
            u[self._index[f"{side}_ankle_pitch"]] += share * ankle
            u[self._index[f"{side}_hip_pitch"]] += (0.5 if phase == _STANDING else share) * hip
            # the legs turned back as a parallelogram: the shank on the foot one way, the thigh on the pelvis
            # the other
            # (the hips' loading and unloading needs both feet: half each on a stance, none in a swing)
            hip_share = share if phase == _STANDING else (0.5 if phase == _PLACED else 0.0)
            u[self._index[f"{side}_hip_roll"]] -= hip_share * HIP_SHARE * frontal
            u[self._index[f"{side}_ankle_roll"]] += share * (1.0 - HIP_SHARE) * frontal
        if step is not None:
            discrete_state.get_mutable_vector(self._swing_gains).SetFromVector(
                self._swing_command_gains(step, phase, context.get_time()))
        discrete_state.get_mutable_vector(self._u).SetFromVector(u)
        # the intrinsic set-points of the adapting joints follow their angles (undelayed: the muscles' own)
        q = x[self._positions]
        rate = h / SET_POINT_TIME
        adapting = self._adapting
        if phase in (_SWING, _RETURN):  # the swinging leg's set-points are the step's
            adapting = adapting.copy()
            adapting[self._legs[_SIDES[int(step[38])]]] = False
        desired[:len(JOINTS)] += np.where(adapting, rate * (q - desired[:len(JOINTS)]), 0.0)
        discrete_state.get_mutable_vector(self._desired).SetFromVector(desired)
        discrete_state.get_mutable_vector(self._memory).SetFromVector(memory)
        if step is not None:
            discrete_state.get_mutable_vector(self._step).SetFromVector(step)

    # -- stepping ------------------------------------------------------------------------------------------

    def _deck(self, x):
        plant, model = self._model.plant, self._model
        plant.SetPositionsAndVelocities(self._scratch, x)
        return (plant.EvalBodyPoseInWorld(self._scratch, model.deck_body),
                plant.EvalBodySpatialVelocityInWorld(self._scratch, model.deck_body))

    def _ankle_in_deck(self, X_WD, side):
        X_WF = self._model.plant.EvalBodyPoseInWorld(self._scratch, self._model.bodies[f"{side}_foot"])
        return (X_WD.inverse() @ X_WF).translation()

    def _advance_step(self, t, x, step, desired, errors):
        """The stepping state machine at time ``t`` (s) on the plant state ``x``: ``step`` and ``desired`` (the
        PD set-points) updated in place; ``errors`` (pitch, roll) rad, the balance errors now (kept as the
        offset at a landing)."""
        rule, S = self._rule, STEP_STATE
        phase = int(step[0])
        if phase == _STANDING and step[S["count"]][0] > 0:  # after a step: the legs' set-points relax home
            fixed = self._held_both
            desired[fixed] += (UPDATE_PERIOD / SET_POINT_TIME) * (self._home[fixed] - desired[fixed])
        if phase == _STANDING and t + 1e-9 < step[S["ready"]][0]:
            return
        X_WD, V_WD = self._deck(x)
        if phase == _STANDING:
            outside, xcom, nearest, com, w0 = step_wanted(self._model, self._scratch, X_WD, V_WD)
            step[1] = step[1] + UPDATE_PERIOD if outside else 0.0
            if step[1] < rule.dwell - 1e-9:
                return
            foot, displacement = plan_step(rule, self._model, self._scratch, X_WD, xcom, nearest, com, w0,
                                           self._direction)
            side = _SIDES.index(foot)
            p_home = self._ankle_in_deck(X_WD, foot)
            step[0], step[2], step[3], step[S["swing"]] = _SWING, t, side, side
            step[S["p_from"]], step[S["p_to"]], step[S["p_home"]] = p_home, p_home + displacement, p_home
            step[S["p_home_other"]] = self._ankle_in_deck(X_WD, _other(foot))
            step[S["exit_time"]], step[S["lift_off"]] = t - step[1], t
            step[S["landing"]] = step[S["return_lift_off"]] = step[S["return_landing"]] = np.nan
            step[S["q_target"]] = x[self._positions][self._legs[foot]]
            M = self._model.plant.CalcMassMatrix(self._scratch)
            columns = np.array(self._velocities)[self._legs[foot]]
            step[S["inertia"]] = np.diag(M)[columns]  # each joint's outboard bodies about its axis
            return
        side = _SIDES[int(step[S["swing"]][0])]  # the leg swinging now, or the last to have swung
        legs = self._legs[side]
        if phase == _SWING and t >= step[2] + rule.swing_time - 1e-9:
            step[0], step[S["landing"]] = _PLACED, t
            step[S["error_offset"]], step[S["offset_start"]] = errors, t
            step[S["count"]] += 1
            step[S["q_hold"]] = step[S["q_target"]]
            desired[legs] = step[S["q_target"]]
            desired[[len(JOINTS) + i for i in legs]] = 0.0
            # the other leg's habitual posture for the new placement: its angles at the landing
            other = self._held[_other(side)]
            desired[other] = x[self._positions][other]
        elif phase == _PLACED and rule.stance == "closing" and t >= step[S["landing"]][0] + rule.stand_time - 1e-9:
            # the closing step: the other foot follows by the step's displacement
            side = _other(side)
            legs = self._legs[side]
            step[0], step[2], step[S["return_lift_off"]], step[S["swing"]] = _RETURN, t, t, _SIDES.index(side)
            moved = self._ankle_in_deck(X_WD, _other(side)) - step[S["p_home"]]
            step[S["p_from"]] = self._ankle_in_deck(X_WD, side)
            step[S["p_to"]] = step[S["p_home_other"]] + np.array([moved[0], moved[1], 0.0])
            step[S["q_target"]] = x[self._positions][legs]
            M = self._model.plant.CalcMassMatrix(self._scratch)
            step[S["inertia"]] = np.diag(M)[np.array(self._velocities)[legs]]
        elif phase == _RETURN and t >= step[2] + rule.swing_time - 1e-9:
            step[0], step[S["return_landing"]], step[1] = _STANDING, t, 0.0
            step[S["error_offset"]], step[S["offset_start"]] = errors, t
            step[S["ready"]] = t + rule.refractory
            # the legs held as they landed, relaxing to the habitual posture (_relax) while the balance brings
            # the body over the new stance
            desired[legs] = step[S["q_target"]]
            other = self._held[_other(side)]
            desired[other] = x[self._positions][other]
            desired[[len(JOINTS) + i for i in legs]] = 0.0
            return
        if int(step[0]) in (_SWING, _RETURN):  # the swing's next set-points
            u = (t + UPDATE_PERIOD - step[2]) / rule.swing_time
            target = swing_target(step[S["p_from"]], step[S["p_to"]], u, rule.clearance)
            R_WD = X_WD.rotation().matrix()
            q_new = swing_leg_angles(self._model, self._scratch, side, X_WD @ target, R_WD[:, 2], step[S["q_target"]])
            if not np.all(np.isfinite(q_new)):  # out of reach: the leg keeps its last targets
                q_new = step[S["q_target"]]
            self._model.plant.SetPositionsAndVelocities(self._scratch, x)  # the IK moved the scratch leg
            desired[legs] = q_new
            desired[[len(JOINTS) + i for i in legs]] = (q_new - step[S["q_target"]]) / UPDATE_PERIOD
            step[S["q_target"]] = q_new
        elif int(step[0]) == _PLACED:
            desired[[i for i in legs if not self._adapting[i]]] = step[S["q_hold"]][
                [k for k, i in enumerate(legs) if not self._adapting[i]]]

    def _advance_recover(self, t, x, step, desired, errors) -> bool:
        """The stepping state machine of ``stance="recover"`` (the stepping module's docstring) at time ``t`` (s)
        on the plant state ``x``: ``step`` and ``desired`` updated in place; ``errors`` (pitch, roll) rad, the
        balance errors now. True at the update where the standing controller resumes."""
        rule, S, h = self._rule, STEP_STATE, UPDATE_PERIOD
        model = self._model
        phase = int(step[0])
        if phase == _STANDING and step[S["count"]][0] > 0:  # after a recovery: the legs' set-points relax home
            fixed = self._held_both
            desired[fixed] += (h / SET_POINT_TIME) * (self._home[fixed] - desired[fixed])
        if phase == _STANDING and t + 1e-9 < step[S["ready"]][0]:
            return False
        X_WD, V_WD = self._deck(x)
        up = self._gravitoinertial_up(t)
        if phase in (_STANDING, _PLACED, _SETTLE, _BRACE):
            outside, xcom, nearest, com, w0 = step_wanted(model, self._scratch, X_WD, V_WD, up)
            margin = -1.0 if outside else float(np.linalg.norm(np.asarray(xcom) - nearest))
            since = {_STANDING: np.inf, _PLACED: t - step[S["stance_since"]][0],
                     _SETTLE: t - step[S["return_landing"]][0], _BRACE: np.inf}[phase]
            # a step from standing (or a brace); on a step's stances the CoP law, not a further step, recovers
            step[1] = step[1] + h if (outside and phase in (_STANDING, _BRACE)) else 0.0
            steady = margin >= (rule.brace_margin if phase in (_STANDING, _BRACE) else 0.0)
            step[S["inside_time"]] = step[S["inside_time"]] + h if steady else 0.0
            if phase == _STANDING and rule.brace_margin > 0 and 0.0 <= margin < rule.brace_margin:
                # the XcoM near the edge: the feet-in-place response, the CoP law on the stance as it is
                step[0], step[2], step[S["inside_time"]] = _BRACE, t, 0.0
                step[S["error_offset"]] = 0.0
                return False
            if step[1] >= rule.dwell - 1e-9:  # a (further) step
                if step[S["count"]][0] == 0:  # the habitual placement of the feet, left less right
                    step[S["offset_lr"]] = self._ankle_in_deck(X_WD, "left") - self._ankle_in_deck(X_WD, "right")
                self._begin_recovery_step(t, x, step, X_WD, up, xcom, nearest, com, w0)
                return False
            if phase == _PLACED:
                if since >= rule.stand_time - 1e-9 and step[S["inside_time"]][0] >= rule.settle_time - 1e-9:
                    # settled on the step stance: the closing step, the stepped foot back to its place (closing
                    # "return") or the other foot placed beside the stepped one as they stood before the steps
                    # ("beside"); first the weight shift onto the foot that stays (its APA)
                    stepped = _SIDES[int(step[3])]
                    if rule.closing == "return":
                        closing, target = stepped, np.array(step[S["p_home"]])
                    else:
                        closing = _other(stepped)
                        sign = 1.0 if closing == "left" else -1.0
                        target = self._ankle_in_deck(X_WD, stepped) + sign * step[S["offset_lr"]]
                    step[0], step[2], step[S["swing"]], step[S["next"]] = _SHIFT, t, _SIDES.index(closing), 1
                    step[S["closing_side"]] = _SIDES.index(closing) + 1  # (0: none)
                    step[S["p_from"]] = self._ankle_in_deck(X_WD, closing)
                    step[S["p_to"]] = np.array([target[0], target[1], step[S["p_from"]][2]])
                    step[S["inside_time"]] = 0.0
                    return False
            elif phase in (_SETTLE, _BRACE):
                if (min(since, t - step[2]) >= rule.stand_time - 1e-9
                        and step[S["inside_time"]][0] >= rule.settle_time - 1e-9):
                    step[0], step[1] = _STANDING, 0.0
                    step[S["ready"]] = t + rule.refractory
                    step[S["error_offset"]], step[S["offset_start"]] = errors, t
                    fixed = self._held_both
                    desired[fixed] = x[self._positions][fixed]
                    return True
            return False  # on a stance: the legs' set-points held as they landed
        side = _SIDES[int(step[S["swing"]][0])]
        legs = self._legs[side]
        if phase == _SHIFT and int(step[S["next"]][0]) == 1 and (
                t < step[2] + rule.apa_time - 1e-9 or not self._over_foot(x, X_WD, _other(side), t)):
            if t >= step[2] + _SHIFT_LIMIT - 1e-9:  # not over the stepped foot: no closing step yet (on the step
                # stance again, its settling counted anew)
                step[0], step[S["swing"]] = _PLACED, step[3]
                step[1], step[S["inside_time"]] = 0.0, 0.0
                step[S["stance_since"]] = t - rule.stand_time  # (the next attempt when settled again)
            return False  # the weight shift goes on until the XcoM is over the stepped foot
        if phase == _SHIFT and t >= step[2] + rule.apa_time - 1e-9:  # unloaded: the lift-off
            closing = int(step[S["next"]][0]) == 1
            step[0], step[2] = (_RETURN if closing else _SWING), t
            step[S["return_lift_off"] if closing else S["lift_off"]] = t
            step[S["q_target"]] = x[self._positions][legs]
            M = model.plant.CalcMassMatrix(self._scratch)
            step[S["inertia"]] = np.diag(M)[np.array(self._velocities)[legs]]
            phase = int(step[0])
        elif phase in (_SWING, _RETURN) and t >= step[2] + _TOUCHDOWN * rule.swing_time - 1e-9 and (
                base_of_support(model, self._scratch, X_WD)[1][side]
                or t >= step[2] + rule.swing_time + _REACH_DOWN - 1e-9):
            # the landing: the foot's touchdown after _TOUCHDOWN of the swing (at the latest _REACH_DOWN after the
            # swing's end: a foot still above the deck at the swing's end is lowered until it touches)
            if phase == _SWING:
                step[0], step[S["landing"]], step[S["stance_since"]] = _PLACED, t, t
                step[S["count"]] += 1
            else:
                step[0], step[S["return_landing"]] = _SETTLE, t
            step[1], step[S["inside_time"]] = 0.0, 0.0
            step[S["q_hold"]] = step[S["q_target"]]
            desired[legs] = step[S["q_target"]]
            desired[[len(JOINTS) + i for i in legs]] = 0.0
            other = self._held[_other(side)]
            desired[other] = x[self._positions][other]
            return False
        if phase in (_SWING, _RETURN):  # the swing's next set-points
            u = (t + h - step[2]) / rule.swing_time
            target = swing_target(step[S["p_from"]], step[S["p_to"]], u, rule.clearance)
            target[2] -= _LOWERING * max(t + h - step[2] - rule.swing_time, 0.0)
            R_WD = X_WD.rotation().matrix()
            q_new = swing_leg_angles(model, self._scratch, side, X_WD @ target, R_WD[:, 2], step[S["q_target"]])
            if not np.all(np.isfinite(q_new)):
                q_new = step[S["q_target"]]
            model.plant.SetPositionsAndVelocities(self._scratch, x)
            desired[legs] = q_new
            desired[[len(JOINTS) + i for i in legs]] = (q_new - step[S["q_target"]]) / h
            step[S["q_target"]] = q_new
        return False

    def _over_foot(self, x, X_WD, side, t) -> bool:
        """Whether the (gravito-inertial) XcoM lies within the ``side`` foot's centre-of-pressure reach
        (:data:`COP_REACH` of its sole)."""
        model = self._model
        _, V_WD = self._deck(x)
        xcom, _, _ = extrapolated_com(model, self._scratch, X_WD, V_WD, self._gravitoinertial_up(t))
        X_DF = X_WD.inverse() @ model.plant.EvalBodyPoseInWorld(self._scratch, model.bodies[f"{side}_foot"])
        sole = model.contact_points[side][:, :2]
        low, high = sole.min(axis=0), sole.max(axis=0)
        local = X_DF.rotation().matrix()[:2, :2].T @ (xcom - X_DF.translation()[:2]) - 0.5 * (low + high)
        return bool(np.all(np.abs(local) <= COP_REACH * 0.5 * (high - low)))

    def _begin_recovery_step(self, t, x, step, X_WD, up, xcom, nearest, com, w0):
        """A step of ``stance="recover"``: which foot and where (:func:`plan_step`, the gravito-inertial XcoM and
        the CoM's gravito-inertial projection saying which foot is the less loaded), the foot lifted at the next
        update (through a shift phase of no duration: no APA)."""
        rule, S = self._rule, STEP_STATE
        model = self._model
        support = np.asarray(com[:2], float)
        if up is not None:
            u = X_WD.rotation().inverse().matrix() @ up
            support = support - (com[2] - model.body.ankle_height) * u[:2] / u[2]
        foot, displacement = plan_step(rule, model, self._scratch, X_WD, xcom, nearest, support, w0, self._direction)
        side = _SIDES.index(foot)
        p_home = self._ankle_in_deck(X_WD, foot)
        # the foot lifted at the next update (no APA), through the shift phase of no duration
        step[0], step[2], step[3], step[S["swing"]], step[S["next"]] = _SHIFT, t - rule.apa_time, side, side, 0
        step[S["p_from"]], step[S["p_to"]], step[S["p_home"]] = p_home, p_home + displacement, p_home
        step[S["p_home_other"]] = self._ankle_in_deck(X_WD, _other(foot))
        step[S["exit_time"]] = t - step[1]
        step[S["lift_off"]] = step[S["landing"]] = step[S["return_lift_off"]] = step[S["return_landing"]] = np.nan
        step[S["error_offset"]] = 0.0
        step[1], step[S["inside_time"]] = 0.0, 0.0

    def _capture_torques(self, x, t: float | None = None, centre: str | None = None) -> np.ndarray:
        """(16,) N m on the step stance of the "capture" law (the stepping module's docstring): the upper body's
        tonic torques and the legs' :func:`stance_torques` for the feet's reactions that put the combined centre
        of pressure at ``XcoM + k (XcoM - c)`` (Hof's XcoM of the plant state ``x``, as the stepping rule judges
        it; ``c`` the ankles' midpoint moved by the habitual lean; ``k`` the rule's ``capture_gain``), as near as
        the soles allow (:func:`distribute_centre_of_pressure`), each foot's reaction along the line from its
        centre of pressure to the CoM (the inverted pendulum's: no moment about the CoM).

        ``stance="recover"``: the XcoM is the gravito-inertial one at time ``t`` (s); ``centre`` a side: ``c`` that
        foot's sole's middle moved by the habitual lean (the weight shift onto it before the other's lift-off)."""
        model, plant, rule = self._model, self._model.plant, self._rule
        X_WD, V_WD = self._deck(x)
        X_DW = X_WD.inverse()
        up = self._gravitoinertial_up(t) if rule.stance == "recover" else None
        xcom, _, _ = extrapolated_com(model, self._scratch, X_WD, V_WD, up)
        mass = plant.CalcTotalMass(self._scratch, [model.person])
        poses = {side: X_DW @ plant.EvalBodyPoseInWorld(self._scratch, model.bodies[f"{side}_foot"]) for side in _SIDES}
        if centre is None:
            c = 0.5 * (poses["left"].translation()[:2] + poses["right"].translation()[:2])
        else:
            sole = model.contact_points[centre][:, :2]
            c = poses[centre].multiply(np.append(0.5 * (sole.min(axis=0) + sole.max(axis=0)), 0.0))[:2]
        target = xcom + rule.capture_gain * (xcom - (c + self._lean_offset(mass)))
        shares, cops = distribute_centre_of_pressure(
            target, {side: (poses[side].translation()[:2], poses[side].rotation().matrix()[:2, :2],
                            model.contact_points[side][:, :2]) for side in _SIDES}, rule.min_load)
        com_W = plant.CalcCenterOfMassPositionInWorld(self._scratch, [model.person])
        reactions = {}
        for side in _SIDES:
            sole = poses[side].multiply(model.contact_points[side].T).T
            cop_W = X_WD @ np.append(cops[side], sole[:, 2].min())
            r = com_W - cop_W
            reactions[side] = (cop_W, shares[side] * mass * GRAVITY * r / r[2])
        legs = stance_torques(model, self._scratch, reactions)
        u = self._tonic.copy()
        for side in _SIDES:
            u[self._legs[side]] = legs[self._legs[side]]
        return u

    def _gravitoinertial_up(self, t) -> np.ndarray | None:
        """(3,) the gravito-inertial vertical in W at time ``t`` (s; the nearest update's), or None (not given)."""
        if self._up is None or t is None:
            return None
        k = min(max(int(round((t - self._start) / UPDATE_PERIOD)), 0), len(self._up) - 1)
        return self._up[k]

    def _lean_offset(self, mass) -> np.ndarray:
        """(2,) m in D: the CoM's place ahead of and beside the ankles' midpoint in the habitual lean (the
        references' pitch and roll to the deck's normal at the CoM's height above the ankles)."""
        c, s = np.cos(self._direction), np.sin(self._direction)
        l = self._mgh / (mass * GRAVITY)
        return l * np.sin(self._ref[0]) * np.array([c, s]) - l * np.sin(self._ref[3]) * np.array([-s, c])

    def _load_shares(self, x) -> dict:
        """{side: fraction}: the CoM's projection between the ankles (the lever rule; 1/2 each when centred)."""
        plant, model = self._model.plant, self._model
        plant.SetPositionsAndVelocities(self._scratch, x)
        com = plant.CalcCenterOfMassPositionInWorld(self._scratch, [model.person])
        a = {side: plant.EvalBodyPoseInWorld(self._scratch, model.bodies[f"{side}_foot"]).translation()[:2]
             for side in _SIDES}
        span = a["left"] - a["right"]
        left = float(np.clip((com[:2] - a["right"]) @ span / max(span @ span, 1e-9), 0.0, 1.0))
        return {"left": left, "right": 1.0 - left}

    def _stepping_tonic(self, x, step, phase):
        """The tonic torques while a step is under way: the upper body's as standing, the legs' from the
        configuration with the feet's loads as they stand (the ankles' pitch in the integrator, as standing)."""
        self._model.plant.SetPositionsAndVelocities(self._scratch, x)
        if phase in (_SWING, _RETURN):
            swing = _SIDES[int(step[38])]
            shares = {swing: 0.0, _other(swing): 1.0}
        else:
            shares = self._load_shares(x)
            self._model.plant.SetPositionsAndVelocities(self._scratch, x)
        legs = tonic_torques(self._model, self._scratch, shares)
        u = self._tonic.copy()
        for side in _SIDES:
            for i in self._legs[side]:
                # the ankles' pitch: in the integrator, but for the stance ankle's own hold during a swing
                if not list(JOINTS)[i].endswith("ankle_pitch") or phase in (_SWING, _RETURN):
                    u[i] = legs[i]
        return u

    def _swing_command_gains(self, step, phase, t) -> np.ndarray:
        """(32,) the swing's motor command (:class:`SwingServo`): stiffnesses N m/rad then dampings N m s/rad of
        the swinging leg's joints, a PD of the leg's own inertias about its joints at ``swing_frequency``,
        faded out over the swing's last fifth (the landing is the intrinsic PD's and the contact's); zero
        otherwise."""
        out = np.zeros(2 * len(JOINTS))
        if phase not in (_SWING, _RETURN):
            return out
        rule = self._rule
        legs = self._legs[_SIDES[int(step[38])]]
        wn = 2 * np.pi * rule.swing_frequency
        inertia = step[STEP_STATE["inertia"]]
        # ("recover": a quarter kept until the touchdown, which lowers a foot still above the deck)
        fade = np.clip(5.0 * (1.0 - (t - step[2]) / rule.swing_time), 0.25 if rule.stance == "recover" else 0.0, 1.0)
        out[legs] = fade * inertia * wn**2
        out[[len(JOINTS) + i for i in legs]] = fade * 2 * rule.swing_damping_ratio * wn * inertia
        return out


class SwingServo(LeafSystem):
    """The swing's motor command at the plant's rate: ``u = K (q_d - q) + D (v_d - v)`` on the person's joints,
    the gains and the targets from the :class:`NeuralController` (its ``swing_gains`` and
    ``person_desired_state``), zero but while a foot swings. Direct feed-through of the plant's (discrete)
    state, so evaluated at every plant step: stiff enough to move a leg along its swing, where the neural
    controller's 10 ms hold would not be stable at that stiffness."""

    def __init__(self, model: PersonModel):
        super().__init__()
        n = len(JOINTS)
        self._positions = [model.joints[name].position_start() for name in JOINTS]
        self._velocities = [model.plant.num_positions() + model.joints[name].velocity_start() for name in JOINTS]
        self._state = self.DeclareVectorInputPort("plant_state", model.plant.num_multibody_states())
        self._desired = self.DeclareVectorInputPort("person_desired_state", 2 * n)
        self._gains = self.DeclareVectorInputPort("swing_gains", 2 * n)
        self.DeclareVectorOutputPort("swing_actuation", n, self._calc)

    def _calc(self, context, output):
        n = len(JOINTS)
        gains = self._gains.Eval(context)
        if not np.any(gains):
            output.SetFromVector(np.zeros(n))
            return
        x, d = self._state.Eval(context), self._desired.Eval(context)
        output.SetFromVector(gains[:n] * (d[:n] - x[self._positions]) + gains[n:] * (d[n:] - x[self._velocities]))
