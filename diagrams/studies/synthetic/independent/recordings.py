"""An independent person's sea trial: simulated, then recorded by every instrument of chapter 3 in its own files.

:func:`generate_independent_trial` is the independent family's
counterpart of :func:`diagrams.studies.synthetic.sea_trial.generate_trial`:
the same session plan (:mod:`data_io.synthetic.recipe`: sea, clocks,
schedule, stomp, insole calibrations, helmet mount) and the same
instruments' models (:mod:`data_io.synthetic.instruments`), but the person
is the ``MultibodyPlant`` of :mod:`diagrams.studies.synthetic.independent`
and every recording is made from what its simulation gives:

- the AHRS and NAV from the ship's motion (as for every subject);
- the head IMU from the head body's motion (its point and mounting in the
  head body's frame);
- the load cell from the left foot's contact (force, centre of pressure,
  free moment about the deck's normal) and the insoles from each foot's
  normal force and centre of pressure in the foot's frame, from Drake's
  contact results (a foot lifting off reads nothing; an insole's lateral
  centre held within :data:`INSOLE_LATERAL_LIMIT` of its middle, where its
  pressure model reaches);
- the motion capture: iPi's 22 joints, each a point of one of the eleven
  bodies (:data:`NODE_BODY`), each joint's frame turning with its body, in
  iPi's axes (:mod:`data_io.synthetic.motion_capture` for the format).

The foot stomp at each trial's start is an overlay, as for the other
families (the left foot's load moved to the right and its impact in the
load cell and the insoles, its lift by two-bone inverse kinematics in the
motion capture, the helmet's pulse). The person's simulation starts
:data:`WARM_UP` s before the trial on a level deck at rest, the ship's
motion growing over :data:`RAMP` s; the recordings see none of it. A fall
raises :class:`~diagrams.studies.synthetic.sea_trial.SubjectFell`.

The truth (``truth/<subject>_<trial>.json`` and ``.npz``) keeps the
person's own parameters (``balance.kind == "independent"``), the samples
where a foot was unloaded or Hof's extrapolated CoM left the base of
support, the person's steps over the recordings (``PersonTrial.steps``;
empty unless ``StudyRecipe.independent_stepping`` lets the person step by
its own rule, :data:`STUDY_STEPPING`), and the time series of :data:`INDEPENDENT_TRUTH_SERIES`.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.interpolate import CubicSpline

from data_io.analysis.insole_footprint import sensel_centres
from data_io.instruments.bvh import IPI_BVH_TO_MODEL, IPI_NODES, MotionCapture, Skeleton
from data_io.instruments.ship_imu import bryant_from_rotation
from data_io.instruments.tekscan import F_SCAN_SPACING
from data_io.kinematics import bryant_rotation
from data_io.synthetic.independent_body import IndependentPerson
from data_io.synthetic.instruments import (
    AhrsFault,
    ahrs_reading,
    head_imu_reading,
    insole_footprint,
    insole_reading,
    load_cell_reading,
)
from data_io.synthetic.noise import band_limited_noise
from data_io.synthetic.recipe import SessionPlan, TrialPlan, stream_rng, trial_name
from data_io.synthetic.study import TrialData, jsonable
from diagrams.studies.synthetic.independent.person import sole_points
from diagrams.studies.synthetic.independent.simulation import PersonTrial, simulate_person
from diagrams.studies.synthetic.independent.stepping import SteppingRule
from diagrams.studies.synthetic.fall import SubjectFell

__all__ = ["INDEPENDENT_TRUTH_SERIES", "IPI_NODES", "NODE_BODY", "RAMP", "STUDY_STEPPING", "WARM_UP",
           "generate_independent_trial", "ipi_nodes"]

#: The stepping rule a study's independent persons step by when its recipe lets them: the recovery that
#: ends with the stepped foot back on its place (the stepping module's ``stance="recover"``, ``closing="return"``;
#: the sea trials' processing assumes a person who steps away comes back to its stance places).
STUDY_STEPPING = SteppingRule(stance="recover", closing="return")
WARM_UP = 10.0  # s simulated before the trial
RAMP = 8.0  # s over which the ship's motion grows from rest at the warm-up's start
_RATE = 100.0  # Hz, the simulation's output
_TAIL = 1.0  # s simulated after the last recording ends
_TRUTH_EVERY = 4  # the truth's series every fourth sample: 25 Hz
#: The truth's time series of an independent trial (N samples at 25 Hz on the true clock).
INDEPENDENT_TRUTH_SERIES = {
    "time": "(N,) s, true clock",
    "joint_names": "(16,) the person's joints (diagrams.studies.synthetic.independent.person.JOINTS)",
    "joint_angles": "(N, 16) rad",
    "com_position": "(N, 3) m, the whole body's CoM from the deck point D below the ankles' midpoint, ship frame S",
    "reaction_force": "(N, 3) N, the deck's total force on the person, S",
    "left_force": "(N, 3) N, on the left sole, S",
    "left_centre": "(N, 3) m, its centre of pressure from D, S (NaN unloaded)",
    "right_force": "(N, 3) N, on the right sole, S", "right_centre": "(N, 3) m, likewise",
    "xcom_outside": "(N,) bool, Hof's extrapolated CoM outside the base of support",
}
#: iPi's nodes -> (the body whose frame the node's frame follows, where the node is); End Sites follow their
#: parent's body. Points named by landmark (module docstring of ``ipi_nodes``).
NODE_BODY = {
    "Hip": "pelvis", "LowerSpine": "trunk", "MiddleSpine": "trunk", "Chest": "trunk", "Neck": "head",
    "Head": "head", "LClavicle": "trunk", "LShoulder": "left_arm", "LForearm": "left_arm", "LHand": "left_arm",
    "RClavicle": "trunk", "RShoulder": "right_arm", "RForearm": "right_arm", "RHand": "right_arm",
    "LThigh": "left_thigh", "LShin": "left_shank", "LFoot": "left_foot", "LToe": "left_foot",
    "RThigh": "right_thigh", "RShin": "right_shank", "RFoot": "right_foot", "RToe": "right_foot",
}
_T = IPI_BVH_TO_MODEL
def _yxz_angles(R: np.ndarray) -> np.ndarray:
    """(..., 3) rad ``(a, b, c)`` with ``R = Ry(a) Rx(b) Rz(c)``: the root's channels (Yrotation first)."""
    b = np.arcsin(np.clip(-R[..., 1, 2], -1.0, 1.0))
    return np.stack([np.arctan2(R[..., 0, 2], R[..., 2, 2]), b, np.arctan2(R[..., 1, 0], R[..., 1, 1])], axis=-1)


def ipi_nodes(person: IndependentPerson) -> dict[str, tuple[str, np.ndarray]]:
    """node -> (body, its place in that body's frame, m): iPi's joints on the person's bodies.

    The hip (root) at the hip joint centres' midpoint; LowerSpine at the lumbar joint; MiddleSpine and
    Chest a third and two thirds up the trunk; Neck at CERV; Head a third up the head; clavicles at the
    shoulders' height 3 cm either side of the midline; shoulders, elbows, wrists and the hand's end along
    the hanging arm by de Leva's lengths; thighs at the hip joint centres, shins at the knees, feet at the
    ankles, toes at the metatarsal heads and their ends at the toe tips.
    """
    body = person.body
    h = body.joint_heights
    trunk = h["neck"] - h["lumbar"]
    head = h["vertex"] - h["neck"]
    points = sole_points(body)
    shoulder_z = trunk - body.shoulder_drop
    upper, fore, hand = (length / 1741.0 * body.stature for length in (281.7, 268.9, 86.2))
    out = {"Hip": ("pelvis", np.zeros(3)), "LowerSpine": ("trunk", np.zeros(3)),
           "MiddleSpine": ("trunk", np.array([0.0, 0.0, trunk / 3])),
           "Chest": ("trunk", np.array([0.0, 0.0, 2 * trunk / 3])),
           "Neck": ("head", np.zeros(3)), "Head": ("head", np.array([0.0, 0.0, head / 3])),
           "Head_End": ("head", np.array([0.0, 0.0, head]))}
    for side, sign, prefix in (("left", 1.0, "L"), ("right", -1.0, "R")):
        arm = f"{side}_arm"
        out[f"{prefix}Clavicle"] = ("trunk", np.array([0.0, sign * 0.03, shoulder_z]))
        out[f"{prefix}Shoulder"] = (arm, np.zeros(3))
        out[f"{prefix}Forearm"] = (arm, np.array([0.0, 0.0, -upper]))
        out[f"{prefix}Hand"] = (arm, np.array([0.0, 0.0, -upper - fore]))
        out[f"{prefix}Hand_End"] = (arm, np.array([0.0, 0.0, -upper - fore - hand]))
        out[f"{prefix}Thigh"] = (f"{side}_thigh", np.zeros(3))
        out[f"{prefix}Shin"] = (f"{side}_shank", np.zeros(3))
        out[f"{prefix}Foot"] = (f"{side}_foot", np.zeros(3))
        out[f"{prefix}Toe"] = (f"{side}_foot", np.array([points[2, 0], 0.0, points[2, 2]]))
        out[f"{prefix}Toe_End"] = (f"{side}_foot", np.array([points[4, 0] + 0.01, 0.0, points[4, 2]]))
    return out


def _upright(person: IndependentPerson) -> dict[str, np.ndarray]:
    """Every body frame's origin in P when upright (the joint heights; legs and arms at their sides)."""
    body = person.body
    h = body.joint_heights
    half_ankle, half_hip = 0.5 * body.stance_width, 0.5 * body.hip_spacing
    half_shoulder = 0.5 * body.shoulder_spacing_fraction * body.stature
    out = {"pelvis": np.array([0.0, 0.0, h["hip"]]), "trunk": np.array([0.0, 0.0, h["lumbar"]]),
           "head": np.array([0.0, 0.0, h["neck"]])}
    for side, sign in (("left", 1.0), ("right", -1.0)):
        out[f"{side}_thigh"] = np.array([0.0, sign * half_hip, h["hip"]])
        out[f"{side}_shank"] = np.array([0.0, sign * 0.5 * (half_hip + half_ankle), h["knee"]])
        out[f"{side}_foot"] = np.array([0.0, sign * half_ankle, h["ankle"]])
        out[f"{side}_arm"] = np.array([0.0, sign * half_shoulder, h["neck"] - body.shoulder_drop])
    return out


def _skeleton(person: IndependentPerson) -> Skeleton:
    nodes = ipi_nodes(person)
    origin = _upright(person)
    up = {name: origin[b] + p for name, (b, p) in nodes.items()}
    names = [n for n, _ in IPI_NODES]
    parents = [-1 if p is None else names.index(p) for _, p in IPI_NODES]
    offsets = np.array([np.zeros(3) if p is None else _T.T @ (up[n] - up[p]) for n, p in IPI_NODES])
    end = [n.endswith("_End") for n in names]
    channels = [("Xposition", "Yposition", "Zposition", "Yrotation", "Xrotation", "Zrotation") if p is None
                else () if e else ("Xrotation", "Yrotation", "Zrotation") for (_, p), e in zip(IPI_NODES, end)]
    return Skeleton(names=tuple(names), parents=tuple(parents), offsets=offsets, channels=tuple(channels),
                    end_site=tuple(end))


def _rotation_between(a, b):
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = b / np.linalg.norm(b, axis=1, keepdims=True)
    k = np.cross(a, b)
    c = np.einsum("ni,ni->n", a, b)
    K = np.zeros((len(a), 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = k[:, 2], -k[:, 1], k[:, 0]
    return np.eye(3) + K + (K @ K) / (1.0 + c)[:, None, None]


def _motion_capture(person: IndependentPerson, run: PersonTrial, times: np.ndarray, origin: np.ndarray,
                    lift: np.ndarray, model, rng) -> MotionCapture:
    """The BVH of the person at ``times`` (true clock): iPi's skeleton on the bodies (module docstring), the
    left ankle lifted by ``lift`` (m, along the deck's normal) by two-bone inverse kinematics."""
    skeleton = _skeleton(person)
    nodes = ipi_nodes(person)
    index = {name: i for i, name in enumerate(run.body_names)}
    R = CubicSpline(run.time, run.body_rotations.reshape(len(run.time), -1), axis=0)(times)
    R = R.reshape(len(times), len(run.body_names), 3, 3)
    U, _, Vt = np.linalg.svd(R)  # re-orthonormalised after interpolation
    R = U @ Vt
    p = CubicSpline(run.time, run.body_origins, axis=0)(times)
    if np.any(lift > 0):  # the stomp: hip joint fixed, bones kept, the knee forward
        thigh, shank, foot = index["left_thigh"], index["left_shank"], index["left_foot"]
        moving = np.flatnonzero(lift > 0)
        hip, knee, ankle = p[moving, thigh], p[moving, shank], p[moving, foot]
        v, w = knee - hip, ankle - knee
        l1, l2 = np.linalg.norm(v, axis=1), np.linalg.norm(w, axis=1)
        reach = ankle + lift[moving, None] * np.array([0.0, 0.0, 1.0]) - hip
        d = np.linalg.norm(reach, axis=1)
        u = reach / d[:, None]
        forward = R[moving, foot][:, :, 0]
        f = forward - np.einsum("ni,ni->n", forward, u)[:, None] * u
        f /= np.linalg.norm(f, axis=1, keepdims=True)
        along = np.clip((l1**2 - l2**2 + d**2) / (2 * d), -l1, l1)
        new_knee = along[:, None] * u + np.sqrt(np.clip(l1**2 - along**2, 0.0, None))[:, None] * f
        R[moving, thigh] = _rotation_between(v, new_knee) @ R[moving, thigh]
        R[moving, shank] = _rotation_between(w, reach - new_knee) @ R[moving, shank]
    world = {name: _T.T @ R[:, index[body]] @ _T for name, (body, _) in nodes.items() if not name.endswith("_End")}
    columns = []
    for (name, parent), chans in zip(IPI_NODES, skeleton.channels):
        if not chans:
            continue
        if parent is None:
            position = (p[:, index["pelvis"]] - np.asarray(origin, dtype=float)) @ _T
            columns.append(np.column_stack([position, _yxz_angles(world[name])]))
        else:
            columns.append(bryant_from_rotation(np.swapaxes(world[parent], 1, 2) @ world[name]))
    values = np.concatenate(columns, axis=1)
    n = len(times)
    is_position = np.array([c.endswith("position") for chans in skeleton.channels for c in chans])
    values[:, is_position] += band_limited_noise(rng, (n, int(is_position.sum())), model.sample_rate,
                                                 model.noise_bandwidth, model.position_noise)
    rotation = np.flatnonzero(~is_position)
    values[:, rotation] += band_limited_noise(rng, (n, rotation.size), model.sample_rate, model.noise_bandwidth,
                                              model.rotation_noise)
    return MotionCapture(skeleton=skeleton, frame_time=1.0 / model.sample_rate, motion=values)


def _own_times(start, rate, duration, offset):
    true = start + np.arange(int(round(duration * rate))) / rate
    return true, true - offset


#: N: a foot's centre of pressure is drawn towards its ankle's point on the deck as its load falls through this
#: (``(F c + F_0 a) / (F + F_0)``), so that it moves continuously to the ankle when the foot lifts off instead of
#: jumping there (0.5 % of a half body weight: a fraction of a millimetre standing)
CENTRE_BLEND_FORCE = 2.0


def _filled(centre: np.ndarray, force: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """``centre`` (N, 3) of a foot with normal ``force`` (N,), drawn to ``fallback`` (N, 3) as the force falls
    (:data:`CENTRE_BLEND_FORCE`); ``fallback`` where the foot is unloaded (NaN centre)."""
    f = np.clip(np.asarray(force, dtype=float), 0.0, None)
    c = np.where(np.isfinite(centre), centre, fallback)
    return (f[:, None] * c + CENTRE_BLEND_FORCE * fallback) / (f + CENTRE_BLEND_FORCE)[:, None]


#: The insole's pressure model (an exponential tilt of a heel-and-forefoot pattern) reaches a centre only inside
#: the footprint's outline, which is narrower at the heel than its bounding box: the lateral centre is held to
#: this fraction of the footprint's width either side of its middle column (the load cell keeps the left foot's
#: exact centre).
INSOLE_LATERAL_LIMIT = 0.15


def _insole(force, centre_F, insole, footprint, ankle, calibration, model, rng, gains):
    """``insole_reading`` of a foot's centre held where the pressure model reaches (:data:`INSOLE_LATERAL_LIMIT`);
    should its solver still fail on a frame, the centre is drawn halfway to the middle and tried again."""
    points = sensel_centres(footprint.shape, ankle, F_SCAN_SPACING, F_SCAN_SPACING)[footprint]
    middle = points.mean(axis=0)
    half = INSOLE_LATERAL_LIMIT * (points[:, 1].max() - points[:, 1].min())
    centre = np.array(centre_F, dtype=float)
    centre[:, 1] = np.clip(centre[:, 1], middle[1] - half, middle[1] + half)
    state = rng.bit_generator.state
    for _ in range(4):
        try:
            return insole_reading(force, centre, insole, footprint, ankle, calibration, model, rng,
                                  sensel_gains=gains)
        except ZeroDivisionError:
            rng.bit_generator.state = state  # the same draws for the retry
            centre = middle + 0.5 * (centre - middle)
    raise RuntimeError("the insole's pressure model found no pattern for this foot's centres")


def generate_independent_trial(plan: SessionPlan, trial: TrialPlan) -> TrialData:
    """Simulate one trial of an independent person and make every recording of it (module docstring).

    Raises :class:`~diagrams.studies.synthetic.sea_trial.SubjectFell` when the person falls.
    """
    recipe, person = plan.recipe, plan.subject
    m = recipe.instruments
    seed, s, k = recipe.seed, plan.subject_index, trial.index
    direction = trial.direction
    O = plan.stand_point(direction)  # the ankles' midpoint, ankle height above the deck
    D = np.array([O[0], O[1], recipe.layout.deck_height])
    first = trial.start - WARM_UP
    span = trial.last_start + recipe.duration + _TAIL - first
    run = simulate_person(person, plan.sea.harmonics(), direction=direction, deck_point=D, start=first,
                          duration=span, output_rate=_RATE, ramp_duration=RAMP,
                          rng=stream_rng(seed, s, k, "simulation"),
                          stepping=STUDY_STEPPING if recipe.independent_stepping else None)
    if run.fell:
        raise SubjectFell(f"{plan.name} {trial_name(k)} (attempt {plan.attempt}): independent person fell at "
                          f"{run.fall['time']:.2f} s ({run.fall['reason']})")
    grid = run.time
    names = run.body_names
    index = {name: i for i, name in enumerate(names)}
    up = np.array([0.0, 0.0, 1.0])
    stomp = trial.stomp
    recordings, offsets = {}, {}
    ankle_on_deck = {side: run.body_origins[:, index[f"{side}_foot"]] * [1.0, 1.0, 0.0] + [0.0, 0.0, D[2]]
                     for side in ("left", "right")}
    centres = {side: _filled(run.foot_centre[side], run.foot_force[side][:, 2], ankle_on_deck[side])
               for side in ("left", "right")}
    splines = {}
    for side in ("left", "right"):
        splines[f"{side}_force"] = CubicSpline(grid, run.foot_force[side], axis=0)
        splines[f"{side}_centre"] = CubicSpline(grid, centres[side], axis=0)
        splines[f"{side}_free"] = CubicSpline(grid, run.foot_free_moment[side])

    # ship AHRS and head IMU
    c_A = plan.clock_offset("ahrs", trial)
    t_A, own_A = _own_times(trial.recording_starts["ahrs"], m.ahrs.sample_rate, recipe.duration, c_A)
    fault = None if trial.fault is None else AhrsFault(start=trial.fault[0] - c_A, duration=trial.fault[1])
    ship_A = plan.sea.harmonics().evaluate(t_A)
    recordings["ahrs"] = ahrs_reading(ship_A.at_point(np.array(recipe.layout.ahrs)), own_A, plan.sea.ship_heading,
                                      m.ahrs, stream_rng(seed, s, k, "ahrs"), fault=fault)
    h = person.body.joint_heights
    mount = np.array([0.02, 0.0, h["vertex"] - h["neck"] + m.head_imu.mount_above_head])
    R_head = run.body_rotations[:, index["head"]]
    head_point = run.body_origins[:, index["head"]] + R_head @ mount
    R_4H = bryant_rotation(np.array(trial.head_mount))
    recordings["head_imu"] = head_imu_reading(grid, head_point, R_head @ R_4H, D, ship_A.at_point(D), own_A,
                                              m.head_imu, stream_rng(seed, s, k, "head_imu"), stomp=stomp)
    offsets["ahrs"] = offsets["head_imu"] = c_A

    # load cell under the left foot
    c_L = plan.clock_offset("load_cell", trial)
    t_L, own_L = _own_times(trial.recording_starts["load_cell"], m.load_cell.sample_rate, recipe.duration, c_L)
    recordings["load_cell"] = load_cell_reading(
        t_L, own_L, splines["left_force"](t_L), splines["left_centre"](t_L), splines["left_free"](t_L),
        recipe.layout.load_cell_origin(m.load_cell.depth), m.load_cell, stream_rng(seed, s, k, "load_cell"),
        rotation_degrees=recipe.layout.load_cell_rotation, stomp=stomp)
    offsets["load_cell"] = c_L

    # insoles
    c_I = plan.clock_offset("insoles", trial)
    t_I, _ = _own_times(trial.recording_starts["insoles"], m.insole.sample_rate, recipe.duration, c_I)
    body = person.body
    insole, footprint, ankle = insole_footprint(body.foot_length, body.foot_width, body.ankle_from_heel)
    normal = {side: np.clip(splines[f"{side}_force"](t_I) @ up, 0.0, None) for side in ("left", "right")}
    gone = stomp.unloaded(t_I) * normal["left"]
    normal["left"] = normal["left"] - gone + stomp.impact(t_I)
    normal["right"] = normal["right"] + gone
    rng_insoles = stream_rng(seed, s, k, "insoles")
    for side, calibration, gains in (("left", trial.insole_calibrations[0], plan.insole_gains[0]),
                                     ("right", trial.insole_calibrations[1], plan.insole_gains[1])):
        R_F = CubicSpline(grid, run.body_rotations[:, index[f"{side}_foot"]].reshape(len(grid), 9), axis=0)(t_I)
        x_F, y_F = R_F[:, [0, 3, 6]], R_F[:, [1, 4, 7]]
        anchor = CubicSpline(grid, ankle_on_deck[side], axis=0)(t_I)
        rel = splines[f"{side}_centre"](t_I) - anchor
        centre_F = np.column_stack([np.einsum("ni,ni->n", rel, x_F), np.einsum("ni,ni->n", rel, y_F)])
        recordings[f"{side}_insole"] = _insole(normal[side], centre_F, insole, footprint, ankle, calibration,
                                               m.insole, rng_insoles, gains)
        offsets[f"{side}_insole"] = c_I

    # motion capture
    c_B = plan.clock_offset("motion_capture", trial)
    t_B, _ = _own_times(trial.recording_starts["motion_capture"], recipe.motion_capture.sample_rate,
                        recipe.duration, c_B)
    recordings["motion_capture"] = _motion_capture(person, run, t_B, recipe.layout.motion_capture_point(),
                                                   stomp.lift(t_B), recipe.motion_capture,
                                                   stream_rng(seed, s, k, "motion_capture"))
    offsets["motion_capture"] = c_B
    truth, series = _truth(plan, trial, run, D, direction, offsets, ankle, mount)
    return TrialData(recordings=recordings, truth=truth, series=series)


def _truth(plan, trial, run, D, direction, offsets, ankle, mount):
    recipe, person, c_A = plan.recipe, plan.subject, offsets["ahrs"]
    stomp = trial.stomp
    inside = np.flatnonzero((run.time >= min(trial.recording_starts.values()))
                            & (run.time <= trial.last_start + recipe.duration))
    unloaded = {side: int(np.count_nonzero(run.foot_force[side][inside, 2] < 1.0)) for side in ("left", "right")}
    truth = {
        "subject": plan.name, "trial": trial.index, "direction_deg": float(np.degrees(trial.direction)),
        "balance": dataclasses.asdict(person.balance), "body": dataclasses.asdict(person.body),
        "attempt": plan.attempt, "mass": run.mass,
        "segments": [dataclasses.asdict(seg) for seg in person.body.segments()],
        "deck_point_D": D, "stand_point_O": plan.stand_point(direction), "direction_rad": direction,
        "clock_offsets_to_true": offsets,
        "offsets_to_ahrs_clock": {name: value - c_A for name, value in offsets.items()},
        "nav_offset_from_ahrs": plan.nav_offset - plan.laptop_offset,
        "stomp_time": {"true": stomp.time, **{name: stomp.time - value for name, value in offsets.items()}},
        "stomp_window_true": list(stomp.window),
        "ahrs_fault_own_clock": None if trial.fault is None else [trial.fault[0] - c_A, trial.fault[0] - c_A
                                                                  + trial.fault[1]],
        "insole_calibration": {side: {"scale_counts_per_N": cal.scale, "offset_counts": cal.offset,
                                      "stuck_sensels": [list(x) for x in cal.stuck],
                                      "stuck_counts": float(sum(x[2] for x in cal.stuck))}
                               for side, cal in zip(("left", "right"), trial.insole_calibrations)},
        "insole_ankle_location": {"row": ankle.row, "col": ankle.col},
        "head_imu_mount": {"point_in_head_body": mount, "bryant_angles": list(trial.head_mount)},
        # over the recordings: a foot off the deck, and where the person's own rule (Hof) asks for a step
        "samples_foot_unloaded": unloaded, "samples_recorded": int(inside.size),
        "samples_xcom_outside": int(np.count_nonzero(run.xcom_outside[inside])),
        # the person's own steps in the dynamics (PersonTrial.steps, true clock, displacements in S); none
        # unless the recipe lets the person step (StudyRecipe.independent_stepping)
        "steps": [dict(step) for step in run.steps
                  if min(trial.recording_starts.values()) <= step["start"] <= trial.last_start + recipe.duration],
        "fall": run.fall,
        "simulation": {"deck_tracking_error_m": run.deck_tracking_error, "warm_up_s": WARM_UP, "ramp_s": RAMP},
    }
    span = np.flatnonzero((run.time >= min(trial.recording_starts.values()) - 1.0)
                          & (run.time <= trial.last_start + recipe.duration + 1.0))[::_TRUTH_EVERY]
    series = {"time": run.time[span], "joint_names": np.array(run.joint_names),
              "joint_angles": run.joint_angles[span].astype(np.float32),
              "com_position": (run.com[span] - D).astype(np.float32),
              "reaction_force": (run.foot_force["left"] + run.foot_force["right"])[span].astype(np.float32)}
    for side in ("left", "right"):
        series[f"{side}_force"] = run.foot_force[side][span].astype(np.float32)
        series[f"{side}_centre"] = (run.foot_centre[side][span] - D).astype(np.float32)
    series["xcom_outside"] = run.xcom_outside[span]
    assert list(series) == list(INDEPENDENT_TRUTH_SERIES)
    return jsonable(truth), series
