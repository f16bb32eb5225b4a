"""An independent person's own stepping rule and the step's leg motion (Hof 2005; Maki & McIlroy 1997).

The rule (:func:`step_wanted`, evaluated by the neural controller at every
update, :mod:`~diagrams.studies.synthetic.independent.controller`): Hof's
extrapolated centre of mass (Hof, Gazendam & Sinke 2005, "The condition for
dynamic stability", J. Biomech. 38:1-8, eq. 5)

    XcoM = x + v / w0,    w0 = sqrt(g / l),

``x`` the CoM's place on the deck's plane, ``v`` its velocity relative to
the deck, ``l`` its height above the ankles, must lie inside the base of
support: the convex hull of the soles of the feet standing on the deck (a
foot stands when a contact point of its sole is within
:data:`STANCE_HEIGHT` of the deck; a foot's whole sole, its six contact
points, not only those loaded at the instant: Hof's BoS is the feet). When
the XcoM has stayed outside for ``dwell`` s (the reaction time of a
compensatory step), and no step is under way, the person steps.

Which foot (the rule of Maki & McIlroy 1997, "The role of limb movements in
maintaining upright stance: the 'change-in-support' strategy", Phys. Ther.
77:488-507, as :mod:`data_io.synthetic.stepping` uses it for the other
families): an exit to the side (the XcoM past the hull further sideways than
fore-aft in the person frame) is stepped by the foot on that side (a side
step); an exit forward or backward by the less-loaded foot, the one farther
from the CoM's projection across the person.

Where to (Hof 2005, section 4): the XcoM beyond the hull's nearest edge by
``e0`` diverges from a centre of pressure held at that edge as
``e(t) = e0 exp(w0 t)``; the foot is moved along the exit's direction ``n``
(the unit vector from the hull's nearest point to the XcoM, in the deck's
plane) so that its ankle lands ``b`` (Hof's margin) beyond where the XcoM
will be, ``nearest + (XcoM - nearest) exp(w0 (T + T_l))`` (``T`` the swing
time, ``T_l`` the landing's lag until the placed foot carries load), the
step's length held within ``[min_length, max_length]``: a person whose step
would have to be longer may fall (recorded as a fall by the simulation).

How (:func:`swing_target`, :func:`swing_leg_angles`): over ``swing_time``
the foot's ankle follows, in the deck frame D, a half-cosine from its place
to the new one, lifted along the deck's normal by
``clearance * sin^2(pi u)`` (``u`` the swing's fraction), the sole kept
parallel to the deck; the swing leg's five joints (hip pitch and roll, knee,
ankle pitch and roll) follow it by inverse kinematics from the pelvis where
it is (Gauss-Newton on the leg's Jacobian), as the targets of their PD
actuators plus the swing's own motor command (a PD on the same targets
with the leg's own inertias about its joints at ``swing_frequency``, at the
plant's rate: :class:`~diagrams.studies.synthetic.independent.controller.SwingServo`;
the intrinsic PD alone is too soft to move a leg in a swing's time). The contact
loads the placed foot by itself.

After a step (the choice of this module): the person stands on the new
stance for ``stand_time`` s, both legs' set-points held at their angles at
the landing (the habitual posture recomputed for the new placement), the
balance errors measured from the new stance with their value at the landing
fading out over ``controller.TRANSFER_TIME`` (the CoM brought over the new
stance, not thrown at it); then a closing step of the other foot, of the
same profile, places it where it stood relative to the stepped foot (its
place moved by the step's displacement), after which the legs' set-points
relax to the habitual posture with the ankles' set-point time constant. The
person has moved by the step; it does not walk back. The rule is not
evaluated during a step, the stand or the closing step, nor for
``refractory`` s after the closing step's landing.

After a step, ``stance="capture"`` (opt-in; the choice of this module, the step stance's own balance): from
the landing (the swing's end, as above) the person stands on the step stance, its feet apart fore-aft,
with no closing step and no further step (the rule is not evaluated again), the hips' and knees'
set-points held at their angles at the landing (the ankles' following their angles as standing). On that
stance the combined centre of pressure (between the feet) is placed at

    p = XcoM + k (XcoM - c),

``c`` the ankles' midpoint moved by the habitual lean, ``k`` the rule's ``capture_gain``: the CoP placed
relative to the XcoM (Hof 2008, "The 'extrapolated center of mass' concept suggests a simple control of
balance in walking", Hum. Mov. Sci. 27:112-125), which turns the inverted pendulum's divergence
``dXcoM/dt = w0 (XcoM - p)`` into the return ``dXcoM/dt = -k w0 (XcoM - c)`` while ``p`` lies within the
soles. The CoP is realised by the feet's shares of the weight and each foot's own centre within its sole
(``controller.distribute_centre_of_pressure``: each foot carrying at least ``min_load``), the legs' joint
torques those of the statics for those reactions (``controller.stance_torques``): the legs' loading and
unloading of the feet, which is how a tandem or step stance is balanced fore-aft (Winter et al. 1996,
"Unified theory regarding A/P and M/L balance in quiet stance", J. Neurophysiol. 75:2334-2343). The
ankles' Peterka law and its integral and the frontal channel wait; the trunk's hip channel acts as
standing. The law acts on the XcoM of the plant's state, undelayed, as the rule's trigger does: the
person is taken to predict its XcoM over its neural delay (an internal model, van der Kooij et al. 1999,
"A multisensory integration model of human stance control", Biol. Cybern. 80:299-308); with the sensed
XcoM, 0.1-0.2 s old, the law does not hold the step stance (the README's findings on independent persons).

``stance="recover"`` (opt-in; the choice of this module, a whole recovery on a moving deck): the capture
stance's CoP law above, with the XcoM of the pendulum on an accelerating, tilted deck, a closing step back to
the habitual stance, the standing controller's resumption and the rule armed again:

- the XcoM (trigger, placement, law) is the gravito-inertial one,
  ``XcoM = x - l u_xy / u_z + v / w0``, ``u`` the gravito-inertial vertical at the deck in D (the specific
  force's direction, as the otoliths sense it): on a deck that accelerates or is tilted the inverted
  pendulum's equilibrium CoP lies where the gravito-inertial vertical through the CoM meets the deck, not
  below the CoM along the deck's normal (the pendulum in the deck's frame, with the effective gravity of an
  accelerated frame; Hof 2008's XcoM on a moving support); the CoM's projection along it says which foot
  carries the body;
- a brace: the XcoM within ``brace_margin`` of the base of support's edge (inside) turns on the CoP law on
  the feet in place (a fixed-support response: Maki & McIlroy 1997), until the XcoM has stayed farther in
  for ``settle_time`` and at least ``stand_time`` has passed, when the standing controller resumes; the XcoM
  outside the hull for ``dwell`` (from standing or a brace) starts a step;
- the step: the foot and the place as above (the foot lifted at once: compensatory steps' APAs are mostly
  absent, McIlroy & Maki 1999, "The control of lateral stability during rapid stepping reactions evoked by
  antero-posterior perturbation: does anticipatory control play a role?", Gait Posture 9:190-198); its
  landing is the foot's touchdown after 80 % of the swing (a foot still above the deck at the swing's end is
  lowered for up to 0.2 s, the swing's command kept at a quarter until then);
- on the step stance the CoP law, no further step; when the XcoM has stayed inside the base of support for
  ``settle_time`` and ``stand_time`` has passed since the landing, the weight shift (an APA, ``apa_time``
  at least and until the XcoM lies within the stepped foot's reach, at most 1 s): the CoP law with ``c``
  the sole's middle of the foot that stays, which brings the body over it with the CoP on the other foot; then,
  ``closing="return"`` (the default), the stepped foot's return step to the place it stood on before the
  step (the weight shifted onto the unmoved foot: the person back on its original stance, as the thesis'
  sea trials assume of an MII, a step away and back), or ``closing="beside"``, the other foot's closing step
  to its place beside the stepped one as the feet stood before the step (the weight shifted onto the stepped
  foot: the person relocated); the XcoM not over the foot that stays after 1 s: no closing step, the person
  stays on its step stance under the CoP law and tries again when it has settled again (a loaded foot is
  not lifted);
- on the closed stance the CoP law again until settled (as the brace), then the standing controller resumes:
  the legs' set-points relax to the habitual posture as after a closing step, the balance errors measured with
  their value at the resumption fading out (:data:`controller.TRANSFER_TIME`), the ankles' integral set to the
  pitch torque the legs held (no jump in the ankles' torque); the rule may fire again after ``refractory`` s.

While a foot swings, the standing foot's ankle holds its own load (the
tonic torque of the configuration with the whole weight on that foot, its
centre of pressure held within the sole) and the ankles' balance law and its
integral wait (the step, not the ankles, balances), and the hips' frontal
channel (the loading and unloading of two feet) is off. On the new stance
the ankles' balance torques and the legs' tonic torques are shared between
the feet by where the CoM stands between the ankles (the lever rule), the
hips' frontal channel half each.

Status: opt-in (``simulate_person(..., stepping=SteppingRule())``; the
study's generator does not pass it, so the bundled trials are unchanged);
``stance="closing"`` is the default (the rule as it was), ``"capture"`` the step stance's law above,
``"recover"`` the recovery above (what it achieves on moving decks, and what not: the README's findings on
independent persons).
What is shown (``tests/test_independent_person.py``): a trial in which the
rule never fires records bit for bit what it records without the rule; a
push forward or backward makes the person lift a foot, swing it, place it
along the push by a step's length, its contact force going to nothing and
back, and close with the other foot, the run's truth recording both; with
``stance="capture"``, a push forward or backward that makes the person step
ends with the person standing on its step stance, both feet loaded. What is
not achieved: with the closing step the person does not recover after its
steps; the capture stance does not step back to the original stance; a
side step of the foot that carries the weight would need an anticipatory
weight shift, which is not modelled (the README's findings on independent
persons say how it fails). The thresholds (dwell, swing time, clearance,
margin, lengths) are the published orders named at their fields, not
fitted.

Frames: W the inertial (Drake's world), D the deck frame below the ankles'
midpoint (axes of the ship frame S), P the person's; SI units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from scipy.spatial import ConvexHull, QhullError

from data_io.checks import check_parameter
from data_io.errors import ParameterError
from data_io.frames import GRAVITY

__all__ = ["LEG_JOINTS", "LEG_RANGE", "LEG_TARGET_STEP", "STANCE_HEIGHT", "SteppingRule", "base_of_support",
           "extrapolated_com", "plan_step", "step_wanted", "swing_leg_angles", "swing_target"]

#: m: a foot stands on the deck when a contact point of its sole is within this of the deck's top (1 mm
#: above the compliant contact's few tenths of a millimetre of penetration).
STANCE_HEIGHT = 1e-3
#: The swing leg's joints, hip to foot (``person.JOINTS``' names less the side).
LEG_JOINTS = ("hip_pitch", "hip_roll", "knee", "ankle_pitch", "ankle_roll")
#: rad, the swing's joint targets held within a leg's range of motion (hip flexion is a negative pitch; the
#: roll's sign is the side's: a left hip's abduction is a positive roll); the right leg's rolls mirrored.
LEG_RANGE = {"hip_pitch": (-1.2, 0.5), "hip_roll": (-0.35, 0.6), "knee": (0.0, 1.8), "ankle_pitch": (-0.6, 0.6),
             "ankle_roll": (-0.4, 0.4)}
#: rad per update, the largest change of a swing target from one update to the next (10 ms: 8 rad/s).
LEG_TARGET_STEP = 0.08


@dataclass(frozen=True, kw_only=True)
class SteppingRule:
    """How an independent person steps (module docstring); ``enabled=False`` never steps."""

    enabled: bool = True
    dwell: float = 0.10  # s, the XcoM outside the BoS this long before a step starts (a reaction time)
    swing_time: float = 0.30  # s, lift-off to landing (compensatory steps: 0.3-0.6 s, Maki & McIlroy 1997)
    clearance: float = 0.04  # m, the ankle's highest lift above its place (a few cm)
    margin: float = 0.05  # m, Hof's b: the XcoM this far inside the new BoS at landing
    min_length: float = 0.05  # m, the shortest step
    max_length: float = 0.50  # m, the longest (compensatory steps of young adults reach 0.5-0.6 m)
    stand_time: float = 0.5  # s, landing to the closing step's lift-off
    refractory: float = 0.5  # s after the closing step's landing before the rule may fire again
    landing_lag: float = 0.15  # s, the foot's load taken this long after the swing's end (the XcoM's growth then)
    swing_frequency: float = 4.0  # Hz, the swing's motor command: a PD of this natural frequency on the leg
    swing_damping_ratio: float = 0.7
    stance: str = "closing"  # after the step: "closing", "capture" or "recover" (module docstring)
    capture_gain: float = 0.5  # k of the step stance's CoP law, CoP = XcoM + k (XcoM - the stance's centre)
    min_load: float = 0.1  # of the weight, the least each foot carries in the step stance's law
    # "recover" only (module docstring): the unloading of a foot before its lift-off (an APA), the XcoM inside
    # the base of support this long before the closing step and before the standing controller resumes
    apa_time: float = 0.15  # s (APAs of compensatory steps: 0.1-0.2 s, McIlroy & Maki 1993; Rogers et al. 2001)
    settle_time: float = 0.5  # s
    brace_margin: float = 0.03  # m ("recover"): the XcoM this near the BoS's edge: the CoP law, feet in place
    # "recover": after the step stance, the stepped foot back to its place ("return") or the other foot's
    # closing step beside the stepped one ("beside")
    closing: str = "return"

    def __post_init__(self):
        check_parameter(self.dwell, "dwell", 0.0, 2.0, "s")
        check_parameter(self.swing_time, "swing_time", 0.1, 2.0, "s")
        check_parameter(self.clearance, "clearance", 0.0, 0.3, "m")
        check_parameter(self.margin, "margin", 0.0, 0.3, "m")
        check_parameter(self.min_length, "min_length", 0.0, 1.0, "m")
        check_parameter(self.max_length, "max_length", self.min_length, 1.0, "m")
        check_parameter(self.stand_time, "stand_time", 0.0, 60.0, "s")
        check_parameter(self.refractory, "refractory", 0.0, 60.0, "s")
        check_parameter(self.swing_frequency, "swing_frequency", 0.1, 20.0, "Hz")
        check_parameter(self.swing_damping_ratio, "swing_damping_ratio", 0.0, 5.0, "")
        if self.stance not in ("closing", "capture", "recover"):
            raise ParameterError(f"{self.stance!r}", name="stance", expected="'closing', 'capture' or 'recover'")
        check_parameter(self.capture_gain, "capture_gain", 0.0, 5.0, "")
        check_parameter(self.min_load, "min_load", 0.0, 0.5, "of the weight")
        check_parameter(self.apa_time, "apa_time", 0.0, 1.0, "s")
        check_parameter(self.settle_time, "settle_time", 0.0, 10.0, "s")
        check_parameter(self.brace_margin, "brace_margin", 0.0, 0.2, "m")
        if self.closing not in ("return", "beside"):
            raise ParameterError(f"{self.closing!r}", name="closing", expected="'return' or 'beside'")


def _sole_in_deck(model, context, side, X_DW):
    """(6, 3) m: the foot's contact points in D."""
    X_WF = model.plant.EvalBodyPoseInWorld(context, model.bodies[f"{side}_foot"])
    return (X_DW @ X_WF).multiply(model.contact_points[side].T).T


def base_of_support(model, context, X_WD) -> tuple[np.ndarray, dict]:
    """(M, 2) m, the standing feet's contact points on D's plane, and {side: whether it stands}."""
    X_DW = X_WD.inverse()
    points, standing = [], {}
    for side in ("left", "right"):
        sole = _sole_in_deck(model, context, side, X_DW)
        standing[side] = bool(sole[:, 2].min() <= STANCE_HEIGHT)
        if standing[side]:
            points.append(sole[:, :2])
    return (np.concatenate(points) if points else np.zeros((0, 2))), standing


def extrapolated_com(model, context, X_WD, V_WD, up_W=None) -> tuple[np.ndarray, np.ndarray, float]:
    """Hof's XcoM (2,) m and the CoM (3,) m in D, and ``w0`` rad/s (module docstring); ``V_WD`` the deck's
    spatial velocity in W (the CoM's velocity is taken relative to the deck). ``up_W`` (3,) in W, the
    gravito-inertial vertical at the deck (``-f/|f|``, f the specific force; the module docstring's moving
    deck): the XcoM of the pendulum in the deck's frame, ``x - l u_xy / u_z + v / w0`` (u = ``up_W`` in D);
    None: the deck's normal, ``x + v / w0``."""
    plant = model.plant
    com_W = plant.CalcCenterOfMassPositionInWorld(context, [model.person])
    v_W = plant.CalcCenterOfMassTranslationalVelocityInWorld(context, [model.person])
    r = com_W - X_WD.translation()
    v_rel = v_W - (V_WD.translational() + np.cross(V_WD.rotational(), r))
    R_DW = X_WD.rotation().inverse().matrix()
    com_D = X_WD.inverse() @ com_W
    v_D = R_DW @ v_rel
    l = com_D[2] - model.body.ankle_height
    w0 = float(np.sqrt(GRAVITY / max(l, 0.1)))
    xcom = com_D[:2] + v_D[:2] / w0
    if up_W is not None:
        u = R_DW @ np.asarray(up_W, dtype=float)
        xcom = xcom - l * u[:2] / u[2]
    return xcom, com_D, w0


def _nearest_on_hull(point, points):
    """The hull of ``points`` (M, 2): (inside, the nearest point of its boundary to ``point``)."""
    try:
        hull = ConvexHull(points)
    except (QhullError, ValueError):
        return False, points.mean(axis=0) if len(points) else np.asarray(point, float)
    inside = bool(np.all(hull.equations[:, :2] @ point + hull.equations[:, 2] <= 1e-12))
    best, best_d = None, np.inf
    vertices = points[hull.vertices]
    for a, b in zip(vertices, np.roll(vertices, -1, axis=0)):
        ab = b - a
        s = np.clip((point - a) @ ab / max(ab @ ab, 1e-18), 0.0, 1.0)
        q = a + s * ab
        d = float(np.linalg.norm(point - q))
        if d < best_d:
            best, best_d = q, d
    return inside, best


def step_wanted(model, context, X_WD, V_WD, up_W=None) -> tuple[bool, np.ndarray, np.ndarray, np.ndarray, float]:
    """Whether the XcoM is outside the base of support now: (outside, XcoM (2,), the hull's nearest point
    (2,), the CoM (3,) in D, w0); ``up_W`` as :func:`extrapolated_com`'s."""
    points, _ = base_of_support(model, context, X_WD)
    xcom, com, w0 = extrapolated_com(model, context, X_WD, V_WD, up_W)
    if len(points) < 3:
        return True, xcom, xcom.copy(), com, w0
    inside, nearest = _nearest_on_hull(xcom, points)
    return (not inside), xcom, nearest, com, w0


def plan_step(rule: SteppingRule, model, context, X_WD, xcom, nearest, com, w0, direction,
              extra_time: float = 0.0) -> tuple[str, np.ndarray]:
    """The stepping foot and its displacement (3,) m in D (module docstring: which foot, where to);
    ``extra_time`` s before the lift-off (an APA) added to the XcoM's divergence until the landing; ``com``
    (2 or 3,) m in D, the point whose distance across the person from each ankle says which foot is the
    less loaded."""
    X_DW = X_WD.inverse()
    excess = np.asarray(xcom, float) - np.asarray(nearest, float)
    e0 = float(np.linalg.norm(excess))
    c, s = np.cos(direction), np.sin(direction)
    forward, left = np.array([c, s]), np.array([-s, c])
    n = excess / e0 if e0 > 1e-9 else forward
    ankles = {side: (X_DW @ model.plant.EvalBodyPoseInWorld(context, model.bodies[f"{side}_foot"])).translation()
              for side in ("left", "right")}
    if abs(n @ left) > abs(n @ forward):  # a side step of the foot on the exit's side
        foot = "left" if n @ left > 0 else "right"
    else:  # fore-aft: the less-loaded foot, the one farther from the CoM across the person
        across = {side: abs((ankles[side][:2] - com[:2]) @ left) for side in ("left", "right")}
        foot = max(across, key=across.get)
    # the XcoM at the landing, diverging from the hull's edge; the foot's ankle placed b beyond it along n
    landing = np.asarray(nearest, float) + excess * np.exp(w0 * (rule.swing_time + rule.landing_lag + extra_time))
    length = float(np.clip((landing - ankles[foot][:2]) @ n + rule.margin, rule.min_length, rule.max_length))
    return foot, np.array([n[0] * length, n[1] * length, 0.0])


def swing_target(p_from: np.ndarray, p_to: np.ndarray, u: float, clearance: float) -> np.ndarray:
    """(3,) m in D: the ankle's place at the swing's fraction ``u`` (0..1) from ``p_from`` to ``p_to``."""
    u = min(max(float(u), 0.0), 1.0)
    s = 0.5 * (1.0 - np.cos(np.pi * u))
    out = np.asarray(p_from, float) + s * (np.asarray(p_to, float) - np.asarray(p_from, float))
    out[2] = p_from[2] + s * (p_to[2] - p_from[2]) + clearance * np.sin(np.pi * u) ** 2
    return out


def swing_leg_angles(model, context, side: str, p_WA: np.ndarray, z_W: np.ndarray, q_guess: np.ndarray, *,
                     iterations: int = 4) -> np.ndarray:
    """(5,) rad, the :data:`LEG_JOINTS` of ``side`` that put its ankle (the foot frame's origin) at ``p_WA``
    with the sole's normal along ``z_W`` (W), the rest of the body as in ``context`` (which this changes: a
    scratch context); Gauss-Newton from ``q_guess``, damped, each angle within :data:`LEG_TARGET_STEP` of its
    guess and within :data:`LEG_RANGE` (a target out of reach is approached, not jumped to)."""
    plant = model.plant
    joints = [model.joints[f"{side}_{name}"] for name in LEG_JOINTS]
    columns = [j.velocity_start() for j in joints]
    foot = model.bodies[f"{side}_foot"].body_frame()
    q = np.array(q_guess, dtype=float)
    sign = 1.0 if side == "left" else -1.0
    ranges = [LEG_RANGE[name] if not name.endswith("roll") else tuple(sorted((sign * LEG_RANGE[name][0],
                                                                               sign * LEG_RANGE[name][1])))
              for name in LEG_JOINTS]
    low, high = np.array([r[0] for r in ranges]), np.array([r[1] for r in ranges])
    for _ in range(iterations):
        for joint, angle in zip(joints, q):
            joint.set_angle(context, angle)
        X_WF = foot.CalcPoseInWorld(context)
        R = X_WF.rotation().matrix()
        tilt = np.cross(R[:, 2], z_W)  # the rotation that turns the sole's normal onto z_W
        error = np.concatenate([p_WA - X_WF.translation(), [R[:, 0] @ tilt, R[:, 1] @ tilt]])
        J = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, foot, np.zeros(3),
                                              plant.world_frame(), plant.world_frame())[:, columns]
        A = np.vstack([J[3:], R[:, 0] @ J[:3], R[:, 1] @ J[:3]])
        q = q + np.linalg.solve(A.T @ A + 1e-4 * np.eye(5), A.T @ error)
        q = np.clip(q, q_guess - LEG_TARGET_STEP, q_guess + LEG_TARGET_STEP)
        q = np.clip(q, low, high)
    for joint, angle in zip(joints, q):
        joint.set_angle(context, angle)
    return q
