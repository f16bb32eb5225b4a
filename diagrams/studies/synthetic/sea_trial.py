"""Synthetic sea trials whose truth is known: the model simulated, every recording of chapter 3 made from it.

The thesis' sea-trial recordings ("Prediction of Human Postural Response in
Shipboard Environments using Multibody Dynamics and Sensory-based Control",
chapters 2-3) are not public. This module simulates the trials of a
synthetic study's plan (:mod:`data_io.synthetic.recipe`: the recipe, the
subjects, the sea, the clocks, the schedule) and makes every recording of
them, with a truth file per trial that processing never reads;
:mod:`diagrams.studies.synthetic.study` writes whole studies and
``shipbalance synth`` (``sysid.cli``) is the command. The instruments'
models and the files are ``data_io`` (:mod:`data_io.synthetic.instruments`,
:mod:`data_io.synthetic.motion_capture`, :mod:`data_io.synthetic.study`).

One trial (:func:`generate_trial`):

1. Simulate: the subject's four-link model (:func:`~diagrams.studies.synthetic.subjects.pendulum_parameters`)
   standing at the trial's direction with its ankle point O on the platform
   (the left foot on the load cell), driven by the ship's motion at O,
   balanced by its controller (:mod:`diagrams.studies.synthetic.balance`), by
   ``diagrams.sea_trial.simulate_trial`` at 100 Hz on the true clock, from
   ten seconds before the trial (the person starts upright at rest and
   settles; the recordings never see it). A fall raises :class:`SubjectFell`.
2. The body's motion (:mod:`data_io.synthetic.body_motion`) and the deck
   reaction split between the feet (:mod:`data_io.synthetic.deck_reaction`).
3. The subject's steps (:func:`data_io.synthetic.stepping.plan_steps`): where
   the model's centre of force at the sole leaves the feet's rectangle, a
   person steps. The steps are an overlay on the recordings, as the stomp
   is: the simulation of step 1 is unchanged and does not see them.
4. Every recording on its own clock (:mod:`data_io.synthetic.instruments`,
   :mod:`data_io.synthetic.motion_capture`), with the foot stomp at its start
   and the steps: the stepping leg in the motion capture, the swing foot's
   load carried by the other foot in the insoles and the load cell (under the
   left foot), whose centre moves with a displaced left foot.

The truth's time series (:data:`TRUTH_SERIES`) are float32 on the true
clock at :data:`TRUTH_RATE`, over the recordings' span, each on a grid of
a power of two (:data:`TRUTH_RESOLUTION`) that is far below what any
processing recovers, so that they are stored small.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.interpolate import CubicSpline

from data_io.frames import person_rotation
from data_io.kinematics import bryant_rotation
from data_io.synthetic.body_motion import body_motion
from data_io.synthetic.c3d_trial import FOOT_PLATE_RATIO, foot_plate_loads
from data_io.synthetic.deck_reaction import split_deck_reaction
from data_io.synthetic.instruments import (
    AhrsFault,
    ahrs_reading,
    head_imu_reading,
    insole_footprint,
    insole_reading,
    load_cell_reading,
)
from data_io.synthetic.motion_capture import motion_capture
from data_io.synthetic.recipe import SessionPlan, TrialPlan, stream_rng, trial_name
from data_io.synthetic.stepping import foot_displacement, foot_unloaded, plan_steps
from data_io.synthetic.study import TrialData, jsonable
from data_io.synthetic.subjects import link_properties
from diagrams.parameters import DOF_NAMES
from diagrams.studies.synthetic.fall import SubjectFell

__all__ = ["TRUTH_RATE", "TRUTH_RESOLUTION", "TRUTH_SERIES", "SubjectFell", "full_angles", "generate_trial"]

_SIMULATION_RATE = 100.0  # Hz, the simulation's output on the true clock (the off-model controller's update rate)
_SIMULATION_TAIL = 1.0  # s simulated after the last recording ends
_WARM_UP = 10.0  # s simulated before the trial starts: the person, upright at rest at first, settles on the deck
#: Hz, the truth's time series: every fourth sample of the simulation (the bodies sway below 3 Hz).
TRUTH_RATE = 25.0
#: The truth's time series (``truth/<subject>_<trial>.npz``): name -> meaning (N samples at TRUTH_RATE).
TRUTH_SERIES = {
    "time": "(N,) s, true clock (float64)",
    "position_names": "(n,) the free joint angles' names (diagrams.parameters.DOF_NAMES)",
    "positions": "(N, n) rad, the model's joint angles (Bryant, child from parent)",
    "velocities": "(N, n) rad/s, their rates",
    "joint_moments": "(N, 12) N m, three per joint (ankle, knee, hip, neck), child frames (inverse dynamics)",
    "com_position": "(N, 3) m, the whole-body CoM from O in the person frame P",
    "reaction_force": "(N, 3) N, the deck's reaction on the person at O, ship frame S",
    "left_insole_gains": "(rows, cols) the left insole's sensel sensitivities",
    "right_insole_gains": "(rows, cols) the right insole's",
}
#: The grid (a power of two, so exact in float32) each series is rounded to.
TRUTH_RESOLUTION = {"positions": 2.0**-16,  # rad: 1.5e-5 (0.001 deg)
                    "velocities": 2.0**-13,  # rad/s: 1.2e-4
                    "joint_moments": 2.0**-8,  # N m: 0.004
                    "com_position": 2.0**-16,  # m: 0.015 mm
                    "reaction_force": 2.0**-5}  # N: 0.03


def full_angles(positions: np.ndarray, position_names) -> np.ndarray:
    """(N, 12) rad: the free angles ``positions`` (N, n) named ``position_names``, in the order of
    ``diagrams.parameters.DOF_NAMES`` (locked angles are zero): what :func:`data_io.synthetic.body_motion.body_motion`
    takes."""
    positions = np.atleast_2d(np.asarray(positions, dtype=float))
    out = np.zeros((positions.shape[0], 12))
    for column, name in enumerate(position_names):
        out[:, DOF_NAMES.index(name)] = positions[:, column]
    return out


def _simulate(plan: SessionPlan, trial: TrialPlan):
    """The model's trial (``simulate_trial``) and its inputs; raises :class:`SubjectFell`."""
    # Drake is imported where a trial is simulated: the process that writes a study's files (its pool's
    # parent) never simulates, and never loads Drake (tests/test_synthetic_generator.py)
    from diagrams.sea_trial import simulate_trial
    from diagrams.studies.synthetic.balance import OffModelController, controller_for, motor_noise
    from diagrams.studies.synthetic.subjects import pendulum_parameters

    recipe, person = plan.recipe, plan.subject
    direction = trial.direction
    O = plan.stand_point(direction)
    first = trial.start - _WARM_UP
    span = trial.last_start + recipe.duration + _SIMULATION_TAIL - first
    count = int(np.ceil(span * _SIMULATION_RATE)) + 1
    # the ship motion reaches a second beyond the simulated span (an integrator may look past its end)
    ship = plan.sea.harmonics(O).evaluate(first + np.arange(count + int(_SIMULATION_RATE)) / _SIMULATION_RATE)
    params = pendulum_parameters(person.body, direction)
    if person.balance.kind == "off_model":
        noise = motor_noise(person.balance, count + 1, _SIMULATION_RATE,
                            stream_rng(recipe.seed, plan.subject_index, trial.index, "simulation"))
        initial = np.concatenate([np.zeros(2 * params.num_free), ship.as_vector_array()[0]])
        controller = OffModelController(params, person.balance, noise, initial,
                                        update_period=1.0 / _SIMULATION_RATE)
    else:
        controller = controller_for(person.balance)
    result = simulate_trial(ship, params, controller, duration=(count - 1) / _SIMULATION_RATE,
                            output_rate=_SIMULATION_RATE)
    if result.fell:
        raise SubjectFell(f"{plan.name} {trial_name(trial.index)} (attempt {plan.attempt}): {result.fall}")
    return result, params, O, direction


def _own_times(start: float, rate: float, duration: float, offset: float) -> tuple[np.ndarray, np.ndarray]:
    """(true, own) sample times of a recording starting at true ``start``."""
    true = start + np.arange(int(round(duration * rate))) / rate
    return true, true - offset


def generate_trial(plan: SessionPlan, trial: TrialPlan) -> TrialData:
    """Simulate one trial and make every recording of it (module docstring). Raises :class:`SubjectFell`."""
    recipe, body = plan.recipe, plan.subject.body
    m = recipe.instruments
    seed, s, k = recipe.seed, plan.subject_index, trial.index
    result, params, O, direction = _simulate(plan, trial)
    props = link_properties(body)
    grid = result.time
    angles = full_angles(result.positions, result.position_names)
    motion = body_motion(grid, angles, props.joint_to_joint, direction, O)
    R_SP = person_rotation(direction)
    front, left, up = R_SP[:, 0], R_SP[:, 1], np.array([0.0, 0.0, 1.0])
    deck = recipe.layout.deck_height
    anchor_L = O + 0.5 * body.stance_width * left - body.ankle_set_back * front  # the ankles on the deck
    anchor_R = O - 0.5 * body.stance_width * left - body.ankle_set_back * front
    anchor_L[2] = anchor_R[2] = deck
    loads = split_deck_reaction(result.reaction_force, result.ankle_moment, O, anchor_L, anchor_R, deck_height=deck)
    carried = loads.within_stance()
    load_series = {"left_force": carried.left_force, "right_force": carried.right_force,
                   "left_centre": carried.left_centre, "right_centre": carried.right_centre,
                   "left_free_moment": carried.left_free_moment, "right_free_moment": carried.right_free_moment}
    splines = {name: CubicSpline(grid, value, axis=0) for name, value in load_series.items()}
    stomp = trial.stomp
    # the steps, an overlay: the CoF at the sole (the reaction's centre of pressure on the deck) from O, in P
    centre_P = (loads.centre - O) @ R_SP
    steps = plan_steps(grid, centre_P[:, :2], loads.left_share, body, recipe.stepping,
                       stream_rng(seed, s, k, "stepping"), earliest=stomp.window[1],
                       latest=trial.last_start + recipe.duration)
    recordings = {}
    offsets = {}

    # ship AHRS and head IMU: one program, one clock
    c_A = plan.clock_offset("ahrs", trial)
    t_A, own_A = _own_times(trial.recording_starts["ahrs"], m.ahrs.sample_rate, recipe.duration, c_A)
    fault = None if trial.fault is None else AhrsFault(start=trial.fault[0] - c_A, duration=trial.fault[1])
    ship_A = plan.sea.harmonics().evaluate(t_A)  # at the ship's origin; a rigid ship moves it anywhere exactly
    recordings["ahrs"] = ahrs_reading(ship_A.at_point(np.array(recipe.layout.ahrs)), own_A, plan.sea.ship_heading,
                                      m.ahrs, stream_rng(seed, s, k, "ahrs"), fault=fault)
    mount_point = np.array([0.02, 0.0, body.head_height + m.head_imu.mount_above_head])
    R_4H = bryant_rotation(np.array(trial.head_mount))
    recordings["head_imu"] = head_imu_reading(
        grid, motion.point(4, mount_point), motion.rotations[:, 3] @ R_4H, O, ship_A.at_point(O), own_A,
        m.head_imu, stream_rng(seed, s, k, "head_imu"), stomp=stomp)
    offsets["ahrs"] = offsets["head_imu"] = c_A

    # load cell under the left foot
    c_L = plan.clock_offset("load_cell", trial)
    t_L, own_L = _own_times(trial.recording_starts["load_cell"], m.load_cell.sample_rate, recipe.duration, c_L)
    # the steps: a swinging left foot's load on the right foot, a swinging right foot's on the left; the left
    # foot's centre moves with it while it stands displaced
    gone_L, gone_R = foot_unloaded(steps, "left", t_L), foot_unloaded(steps, "right", t_L)
    force_L = ((1.0 - gone_L)[:, None] * splines["left_force"](t_L)
               + gone_R[:, None] * splines["right_force"](t_L))
    free_L = (1.0 - gone_L) * splines["left_free_moment"](t_L) + gone_R * splines["right_free_moment"](t_L)
    centre_L = splines["left_centre"](t_L) + foot_displacement(steps, "left", t_L) * [1.0, 1.0, 0.0] @ R_SP.T
    recordings["load_cell"] = load_cell_reading(
        t_L, own_L, force_L, centre_L, free_L,
        recipe.layout.load_cell_origin(m.load_cell.depth), m.load_cell, stream_rng(seed, s, k, "load_cell"),
        rotation_degrees=recipe.layout.load_cell_rotation, stomp=stomp)
    offsets["load_cell"] = c_L

    # insoles: one Tekscan system, one clock
    c_I = plan.clock_offset("insoles", trial)
    t_I, _ = _own_times(trial.recording_starts["insoles"], m.insole.sample_rate, recipe.duration, c_I)
    insole, footprint, ankle = insole_footprint(body.foot_length, body.foot_width, body.ankle_from_heel)
    normal = {side: splines[f"{side}_force"](t_I) @ up for side in ("left", "right")}
    gone = stomp.unloaded(t_I) * normal["left"]
    normal["left"] = normal["left"] - gone + stomp.impact(t_I)
    normal["right"] = normal["right"] + gone
    for side, other in (("left", "right"), ("right", "left")):  # a swinging foot's load on the other foot
        gone = foot_unloaded(steps, side, t_I) * normal[side]
        normal[side] = normal[side] - gone
        normal[other] = normal[other] + gone
    rng_insoles = stream_rng(seed, s, k, "insoles")
    beyond = np.zeros(grid.size, bool)  # the model's centre of pressure off a foot's sole, fore or aft
    for side, anchor, calibration, gains in (("left", anchor_L, trial.insole_calibrations[0], plan.insole_gains[0]),
                                             ("right", anchor_R, trial.insole_calibrations[1], plan.insole_gains[1])):
        x_F = R_SP @ body.foot_axis(side)
        y_F = np.cross(up, x_F)
        rel = splines[f"{side}_centre"](t_I) - anchor
        centre_F = np.column_stack([rel @ x_F, rel @ y_F])
        along = (load_series[f"{side}_centre"] - anchor) @ x_F
        beyond |= (along < -body.ankle_from_heel * body.foot_length) | (along > (1 - body.ankle_from_heel)
                                                                         * body.foot_length)
        recordings[f"{side}_insole"] = insole_reading(normal[side], centre_F, insole, footprint, ankle, calibration,
                                                      m.insole, rng_insoles, sensel_gains=gains)
        offsets[f"{side}_insole"] = c_I

    # motion capture
    c_B = plan.clock_offset("motion_capture", trial)
    t_B, _ = _own_times(trial.recording_starts["motion_capture"], recipe.motion_capture.sample_rate, recipe.duration,
                        c_B)
    angles_B = CubicSpline(grid, angles, axis=0)(t_B)
    motion_B = body_motion(t_B, angles_B, props.joint_to_joint, direction, O)
    recordings["motion_capture"] = motion_capture(body, motion_B, direction, recipe.layout.motion_capture_point(),
                                                  model=recipe.motion_capture, lift=stomp.lift(t_B),
                                                  foot_displacement={side: foot_displacement(steps, side, t_B)
                                                                     for side in ("left", "right")},
                                                  rng=stream_rng(seed, s, k, "motion_capture"))
    offsets["motion_capture"] = c_B
    # force plates under both feet on the motion capture's clock, for a trial written as C3D
    # (data_io.synthetic.c3d_trial; write_trial leaves them out): no random draws, the other recordings unchanged
    t_P = t_B[0] + np.arange(t_B.size * FOOT_PLATE_RATIO) / (recipe.motion_capture.sample_rate * FOOT_PLATE_RATIO)
    recordings["force_plates"] = foot_plate_loads(t_P, t_P - t_B[0], splines, steps, stomp, R_SP)

    truth, series = _trial_truth(plan, trial, result, params, props, loads, O, direction, offsets, anchor_L,
                                 anchor_R, ankle, mount_point)
    truth["samples_beyond_feet"] = int(np.count_nonzero(beyond))
    # true clock (data_io.synthetic.stepping.Step), each with the window where it changes the recordings
    truth["steps"] = [{**dataclasses.asdict(step), "window": list(step.window)} for step in steps]
    return TrialData(recordings=recordings, truth=truth, series=series)


def _trial_truth(plan, trial, result, params, props, loads, O, direction, offsets, anchor_L, anchor_R, ankle,
                 mount_point):
    """The truth file's contents: scalars (JSON) and time series (NPZ)."""
    from diagrams.systems.kane_plant import inverse_dynamics  # Drake where it simulates, as in _simulate

    recipe, c_A = plan.recipe, offsets["ahrs"]
    joint = inverse_dynamics(params, result.ship_motion, result.positions, result.velocities, result.accelerations)
    stomp = trial.stomp
    truth = {
        "subject": plan.name, "trial": trial.index, "direction_deg": float(np.degrees(trial.direction)),
        "balance": dataclasses.asdict(plan.subject.balance), "attempt": plan.attempt,
        "mass": float(props.total_mass),
        "link_parameters": [dataclasses.asdict(link) for link in params.links],
        "stand_point_O": O, "direction_rad": direction,
        "foot_anchors": {"left": anchor_L, "right": anchor_R},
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
        "head_imu_mount": {"point_in_head_link": mount_point, "bryant_angles": list(trial.head_mount)},
        "samples_outside_stance": int(np.count_nonzero(loads.outside_stance)),  # a foot would pull (lateral)
        "simulation": {"steps": result.num_steps, "plant": result.plant},  # no wall time: the file is reproducible
    }
    # the recordings' span (and a second either side) at TRUTH_RATE: the simulation's warm-up is no truth
    every = int(round(_SIMULATION_RATE / TRUTH_RATE))
    span = np.flatnonzero((result.time >= min(trial.recording_starts.values()) - 1.0)
                          & (result.time <= trial.last_start + recipe.duration + 1.0))[::every]
    values = {"positions": result.positions, "velocities": result.velocities,
              "joint_moments": joint["joint_moments"], "com_position": result.com_position,
              "reaction_force": result.reaction_force}
    series = {"time": result.time[span], "position_names": np.array(result.position_names)}
    for name, value in values.items():
        step = TRUTH_RESOLUTION[name]
        series[name] = (np.round(np.asarray(value)[span] / step) * step).astype(np.float32)
    series["left_insole_gains"] = plan.insole_gains[0].astype(np.float32)
    series["right_insole_gains"] = plan.insole_gains[1].astype(np.float32)
    assert list(series) == list(TRUTH_SERIES)
    return jsonable(truth), series
