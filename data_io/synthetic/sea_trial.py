"""Synthetic sea trials whose truth is known: virtual subjects on a generated sea, every recording of chapter 3.

The thesis' sea-trial recordings ("Prediction of Human Postural Response in
Shipboard Environments using Multibody Dynamics and Sensory-based Control",
chapters 2-3) are not public. This module makes sea trials of virtual
subjects (:mod:`data_io.synthetic.subjects`) that are physically consistent
end to end and writes them in the instruments' own file formats, with a truth
file per trial that processing never reads. :mod:`data_io.synthetic.study`
writes whole studies; :mod:`data_io.synthetic.cli` is the command.

One subject's session (:class:`SessionPlan`, :func:`plan_session`): a sea
state, a ship speed and heading, the computers' clocks, and the trials at
their times (thesis section 2.4: six 6-minute trials, two at each of 0, 45
and 90 deg to the centreline). The ship's motion is one realisation of the
sea for the whole session (:func:`data_io.sea_state.ship_motion_harmonics`,
the package's generic small ship), evaluated exactly wherever and whenever
an instrument samples it.

One trial (:func:`generate_trial`):

1. Simulate: the subject's four-link model (:func:`~data_io.synthetic.subjects.pendulum_parameters`)
   standing at the trial's direction with its ankle point O on the platform
   (the left foot on the load cell), driven by the ship's motion at O,
   balanced by its controller (:mod:`data_io.synthetic.balance`), by
   ``diagrams.sea_trial.simulate_trial`` at 100 Hz on the true clock, from
   ten seconds before the trial (the person starts upright at rest and
   settles; the recordings never see it). A fall raises :class:`SubjectFell`.
2. The body's motion (:mod:`data_io.synthetic.body_motion`) and the deck
   reaction split between the feet (:mod:`data_io.synthetic.deck_reaction`).
3. Every recording on its own clock (:mod:`data_io.synthetic.instruments`,
   :mod:`data_io.synthetic.motion_capture`), with the foot stomp at its start.

Clocks (thesis section 2.13.1). True time is seconds since the session's
UTC epoch. The IMU laptop (AHRS and head IMU, one program) counts seconds of
its day, ``laptop_offset`` off UTC; the load cell's desktop likewise with
``desktop_offset``; the insoles (Tekscan frames) and the motion capture (BVH
frames) count from their own first sample; the NAV logger writes UTC time
stamps ``nav_offset`` off. A recording's *offset to the AHRS clock* is what
:func:`data_io.sync.offsets_to_ahrs_clock` returns: a sample at time ``t``
on its clock happened at ``t + offset`` on the AHRS's. The NAV's offset is
:func:`data_io.instruments.ship_imu.align_to_reference`'s: a sample at AHRS
time ``t`` is at NAV time ``t + nav_offset - laptop_offset``. The truth file
holds every one.

Reproducibility: every random draw comes from ``numpy.random.SeedSequence``
``(seed, spawn_key=(subject, trial, stream))``, so a trial depends only on
the recipe and its indices, whatever order or process generates it.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from datetime import datetime, timedelta, timezone
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from data_io.instruments.ahrs_csv import write_ahrs_csv
from data_io.instruments.bvh import IPI_LENGTH_UNIT, write_bvh
from data_io.instruments.head_imu import write_head_imu_csv
from data_io.instruments.load_cell import write_load_cell_csv
from data_io.instruments.seapath import write_seapath_log
from data_io.instruments.tekscan import write_tekscan_ascii
from data_io.kinematics import bryant_rotation
from data_io.sea_state import HarmonicMotion, SeaState, SmallShipParticulars, ship_motion_harmonics
from data_io.synthetic.body_motion import body_motion, full_angles, person_rotation
from data_io.synthetic.deck_reaction import split_deck_reaction
from data_io.synthetic.instruments import (
    AhrsFault,
    InstrumentModels,
    Stomp,
    ahrs_reading,
    draw_insole_calibration,
    draw_stuck_sensels,
    head_imu_reading,
    insole_footprint,
    insole_reading,
    load_cell_reading,
    nav_reading,
)
from data_io.synthetic.motion_capture import MotionCaptureModel, motion_capture
from data_io.synthetic.subjects import SubjectSpread, VirtualSubject, draw_subject, link_properties

__all__ = [
    "BALANCE_VARIANTS",
    "FILES",
    "PlatformLayout",
    "SeaConditions",
    "SessionPlan",
    "StudyRecipe",
    "SubjectFell",
    "TrialData",
    "TrialPlan",
    "generate_trial",
    "plan_session",
    "subject_name",
    "trial_name",
    "write_nav_logs",
    "write_trial",
]

BALANCE_VARIANTS = ("model", "off_model", "mixed")
#: The recordings of one trial: stream -> file name.
FILES = {"ahrs": "ahrs.csv", "head_imu": "head_imu.csv", "load_cell": "load_cell.csv",
         "left_insole": "left_insole.asf", "right_insole": "right_insole.asf", "motion_capture": "motion_capture.bvh"}
_STREAMS = ("ahrs", "load_cell", "insoles", "motion_capture")  # each started by hand (the head IMU with the AHRS)
_TRUTH_RATE = 100.0  # Hz, the simulation's output on the true clock
_SIMULATION_TAIL = 1.0  # s simulated after the last recording ends
_WARM_UP = 10.0  # s simulated before the trial starts: the person, upright at rest at first, settles on the deck


@dataclass(frozen=True)
class PlatformLayout:
    """Where the instruments are, ship frame S (X bow, Y port, Z up; origin the RAO reference point), m.

    The experimenters' survey of the platform (thesis Figure 2.5): the
    processing may read it (:meth:`survey`); it is not truth to be recovered.
    """

    deck_height: float = 2.10  # m, the platform's top
    ahrs: tuple[float, float, float] = (-8.10, 2.40, 2.15)  # m, the AHRS400 in the platform's corner
    nav: tuple[float, float, float] = (-5.50, -3.20, 1.60)  # m, the NAV unit near a wall of the laboratory
    load_cell_plate: tuple[float, float] = (-8.45, 1.55)  # m, (x, y) of the plate's centre: the left foot on it
    motion_capture_origin: tuple[float, float] = (-8.90, 1.10)  # m, (x, y) of iPi's world origin on the deck
    load_cell_rotation: float = 135.0  # deg, the cell's frame from S about Z (eq. 3.15)

    def load_cell_origin(self, depth: float) -> np.ndarray:
        return np.array([*self.load_cell_plate, self.deck_height - depth])

    def motion_capture_point(self) -> np.ndarray:
        return np.array([*self.motion_capture_origin, self.deck_height])

    def survey(self, load_cell_depth: float) -> dict:
        """What a processing needs, relative to the AHRS (the origin of its processed ship motion), m."""
        a = np.array(self.ahrs)

        def metres(x):  # to the survey's millimetre
            return np.round(np.asarray(x, dtype=float), 6).tolist()

        return {
            "frame": "ship axes (X bow, Y port, Z up); positions in m relative to the AHRS",
            "deck_height": metres(self.deck_height - a[2]),
            "nav": metres(np.array(self.nav) - a),
            "load_cell_origin": metres(self.load_cell_origin(load_cell_depth) - a),
            "load_cell_rotation_deg": self.load_cell_rotation,
            "motion_capture_origin": metres(self.motion_capture_point() - a),
            "motion_capture_axes": "iPi: X left, Y up, Z forward (model = IPI_BVH_TO_MODEL @ BVH, eq. 3.11)",
        }


@dataclass(frozen=True)
class SeaConditions:
    """One session's sea and ship (the generator of :mod:`data_io.sea_state`)."""

    significant_wave_height: float  # m
    peak_period: float  # s
    speed: float  # m/s
    wave_heading: float  # rad, from the waves' direction of travel to the bow (pi: head seas)
    ship_heading: float  # rad, the mean true heading, clockwise from north
    seed: int  # the waves' random phases
    number_of_frequencies: int = 2048  # wave components: no repeat within an hour

    def harmonics(self, deck_point=(0.0, 0.0, 0.0)) -> HarmonicMotion:
        """The ship's motion, exact at any time and deck point (``ship_motion_harmonics``)."""
        sea = SeaState(significant_wave_height=self.significant_wave_height, peak_period=self.peak_period)
        return ship_motion_harmonics(sea, SmallShipParticulars(), speed=self.speed, heading=self.wave_heading,
                                     seed=self.seed, number_of_frequencies=self.number_of_frequencies,
                                     deck_point=np.asarray(deck_point, dtype=float))


@dataclass(frozen=True)
class StudyRecipe:
    """Everything a synthetic study is made from; the same recipe gives the same files.

    The defaults are the thesis' study (section 2.4: 6-minute trials, six per
    subject at 0, 45, 90, 0, 45, 90 deg; eight subjects analysed, section 3.7).
    """

    seed: int = 2012
    subjects: int = 8
    trials_per_subject: int = 6
    duration: float = 360.0  # s of every recording
    orientations: tuple[float, ...] = (0.0, 45.0, 90.0)  # deg to the centreline, cycled over the trials
    balance: str = "model"  # "model", "off_model", or "mixed" (odd subjects model, even off-model)
    # cycled over on-model subjects. A "ship_vertical" person needs a centre of pressure at least h tan(roll) off
    # centre (10 cm at 6 deg): in these seas it leaves the feet in 10-20 % of samples (the truth counts them; the
    # instruments see what two feet can carry), where an "acceleration_vector" person leaves them in under 1 %
    error_references: tuple[str, ...] = ("ship_vertical", "acceleration_vector")
    first_session: str = "2012-11-21T09:00:00+00:00"  # UTC start of subject 1's session (the Q-348 trial)
    session_interval: float = 86400.0 / 2  # s between the starts of successive subjects' sessions
    lead: float = 60.0  # s from the session's start to the first trial
    gap: tuple[float, float] = (60.0, 240.0)  # s between trials (turning, checking the recordings), uniform
    recording_start_spread: float = 4.0  # s: each recording starts within this after the trial's start
    ahrs_faults: tuple[tuple[int, int], ...] = ((1, 1), (1, 2))  # (subject, trial), 1-based: faulty AHRS data
    fault_duration: tuple[float, float] = (20.0, 60.0)  # s of faulty accelerations, uniform
    significant_wave_height: tuple[float, float] = (1.5, 2.5)  # m, uniform per session (roll up to 5-8 deg)
    peak_period: tuple[float, float] = (8.0, 11.0)  # s
    speed: tuple[float, float] = (2.0, 5.0)  # m/s
    # rad, uniform: beam, bow and quartering seas; near-following seas (within 45 deg) squeeze the encounter
    # spectrum into a nearly periodic motion whose cross-correlations with the NAV are ambiguous (section 3.2.2)
    wave_heading: tuple[float, float] = (np.radians(45.0), np.radians(315.0))
    laptop_offset: tuple[float, float] = (-400.0, 400.0)  # s, the IMU laptop's clock from UTC, uniform
    desktop_offset: tuple[float, float] = (-400.0, 400.0)  # s, the load cell's computer
    nav_offset: tuple[float, float] = (-1.0, 1.0)  # s, the NAV logger (GPS-disciplined)
    max_attempts: int = 4  # a subject who falls is drawn again with gains raised 25 % per attempt
    instruments: InstrumentModels = field(default_factory=InstrumentModels)
    motion_capture: MotionCaptureModel = field(default_factory=MotionCaptureModel)
    spread: SubjectSpread = field(default_factory=SubjectSpread)
    layout: PlatformLayout = field(default_factory=PlatformLayout)

    def __post_init__(self):
        if self.balance not in BALANCE_VARIANTS:
            raise ValueError(f"balance must be one of {BALANCE_VARIANTS}, got {self.balance!r}")
        if self.subjects < 1 or self.trials_per_subject < 1 or not self.duration > 0:
            raise ValueError("a study needs at least one subject and trial and a positive duration")

    def balance_kind(self, subject: int) -> str:
        """``"model"`` or ``"off_model"`` for subject ``subject`` (1-based)."""
        if self.balance == "mixed":
            return "model" if subject % 2 == 1 else "off_model"
        return self.balance


def subject_name(subject: int) -> str:
    return f"subject{subject:02d}"


def trial_name(trial: int) -> str:
    return f"trial{trial:02d}"


def _rng(seed: int, *key: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=tuple(key)))


# stream numbers of the spawn keys (subject, trial, stream); trial 0 is the session
_SUBJECT, _SESSION, _PLAN, _SIMULATION, _AHRS, _HEAD, _LOAD_CELL, _INSOLES, _MOTION_CAPTURE, _NAV = range(10)


class SubjectFell(RuntimeError):
    """A trial's simulation ended in a fall (the generator then raises the subject's gains)."""


@dataclass(frozen=True)
class TrialPlan:
    """One trial's schedule and draws (true clock: s since the session's epoch)."""

    index: int  # 1-based
    orientation: float  # deg
    start: float  # s, the trial's start (the simulation's)
    recording_starts: dict  # stream -> s, each recording's first sample (true clock)
    stomp: Stomp
    fault: tuple[float, float] | None  # (start, duration) s of faulty AHRS data, true clock, or None
    insole_calibrations: tuple  # (left, right) InsoleCalibration
    head_mount: tuple[float, float, float]  # rad, the helmet's Bryant angles on the head

    @property
    def last_start(self) -> float:
        """s, true clock: when the last of the trial's recordings started."""
        return max(self.recording_starts.values())


@dataclass(frozen=True)
class SessionPlan:
    """One subject's session: the subject, the sea, the clocks and the trials."""

    recipe: StudyRecipe
    subject_index: int  # 1-based
    subject: VirtualSubject
    attempt: int
    sea: SeaConditions
    epoch: datetime  # UTC, true time 0
    laptop_offset: float  # s
    desktop_offset: float  # s
    nav_offset: float  # s
    insole_scales: tuple[float, float]  # counts per N, (left, right) nominal
    insole_gains: tuple[np.ndarray, np.ndarray]  # (rows, cols) each sensel's sensitivity, (left, right) insole
    trials: tuple[TrialPlan, ...]

    @property
    def name(self) -> str:
        return subject_name(self.subject_index)

    @property
    def seconds_of_day(self) -> float:
        """s, the epoch's time of day (UTC)."""
        midnight = self.epoch.replace(hour=0, minute=0, second=0, microsecond=0)
        return (self.epoch - midnight).total_seconds()

    @property
    def span(self) -> tuple[float, float]:
        """(start, end) s of the session's NAV logs, true clock."""
        last = self.trials[-1]
        return (0.0, last.last_start + self.recipe.duration + self.recipe.lead)

    def stand_point(self, direction: float) -> np.ndarray:
        """O in S for a person standing at ``direction`` (rad) with the left foot centred on the load cell plate."""
        layout, body = self.recipe.layout, self.subject.body
        left = person_rotation(direction)[:, 1]
        xy = np.array(layout.load_cell_plate) - 0.5 * body.stance_width * left[:2]
        return np.array([xy[0], xy[1], layout.deck_height + body.ankle_height])

    def clock_offset(self, stream: str, trial: TrialPlan) -> float:
        """c with true time = own time + c, for a stream of a trial."""
        if stream in ("ahrs", "head_imu"):
            return -(self.seconds_of_day + self.laptop_offset)
        if stream == "load_cell":
            return -(self.seconds_of_day + self.desktop_offset)
        if stream in ("left_insole", "right_insole", "insoles"):
            return trial.recording_starts["insoles"]
        if stream == "motion_capture":
            return trial.recording_starts["motion_capture"]
        raise KeyError(stream)


def plan_session(recipe: StudyRecipe, subject: int, attempt: int = 0) -> SessionPlan:
    """The session of subject ``subject`` (1-based): deterministic in the recipe and the indices.

    ``attempt`` > 0 draws the same subject with gains raised by ``1.25 ** attempt``
    (after a fall in an earlier attempt).
    """
    seed = recipe.seed
    kind = recipe.balance_kind(subject)
    reference = recipe.error_references[(subject - 1) % len(recipe.error_references)] if kind == "model" else None
    person = draw_subject(_rng(seed, subject, 0, _SUBJECT), subject_name(subject), kind=kind,
                          error_reference=reference, spread=recipe.spread)
    if attempt:
        factor = 1.25**attempt
        balance = dataclasses.replace(person.balance, roll_gain=person.balance.roll_gain * factor,
                                      pitch_gain=person.balance.pitch_gain * factor,
                                      intrinsic_damping=person.balance.intrinsic_damping * factor)
        person = dataclasses.replace(person, balance=balance)
    rng = _rng(seed, subject, 0, _SESSION)
    sea = SeaConditions(significant_wave_height=float(rng.uniform(*recipe.significant_wave_height)),
                        peak_period=float(rng.uniform(*recipe.peak_period)), speed=float(rng.uniform(*recipe.speed)),
                        wave_heading=float(rng.uniform(*recipe.wave_heading)),
                        ship_heading=float(rng.uniform(0.0, 2 * np.pi)),
                        seed=int(rng.integers(0, 2**31 - 1)))
    epoch = datetime.fromisoformat(recipe.first_session).astimezone(timezone.utc) + timedelta(
        seconds=(subject - 1) * recipe.session_interval)
    laptop, desktop, nav = (float(rng.uniform(*r)) for r in (recipe.laptop_offset, recipe.desktop_offset,
                                                             recipe.nav_offset))
    scales = tuple(float(rng.uniform(*recipe.instruments.insole.scale)) for _ in range(2))
    insole, footprint, _ = insole_footprint(person.body.foot_length, person.body.foot_width,
                                            person.body.ankle_from_heel)
    gains = tuple(1.0 + recipe.instruments.insole.sensel_gain_spread * rng.standard_normal(footprint.shape)
                  for _ in range(2))
    stuck = tuple(draw_stuck_sensels(insole, footprint, recipe.instruments.insole, rng) for _ in range(2))
    trials, start = [], recipe.lead
    m = recipe.instruments
    for k in range(1, recipe.trials_per_subject + 1):
        r = _rng(seed, subject, k, _PLAN)
        starts = {s: start + float(r.uniform(0.0, recipe.recording_start_spread)) for s in _STREAMS}
        stomp = Stomp(time=max(starts.values()) + float(r.uniform(*m.stomp.delay)),
                      lift_height=float(r.uniform(*m.stomp.lift_height)),
                      impact_peak=float(r.uniform(*m.stomp.impact_peak)) * person.body.mass * 9.807,
                      head_peak=float(r.uniform(*m.stomp.head_peak)), model=m.stomp)
        fault = None
        if (subject, k) in recipe.ahrs_faults:
            length = min(float(r.uniform(*recipe.fault_duration)), 0.5 * recipe.duration)
            begin = starts["ahrs"] + float(r.uniform(0.2, 0.8)) * (recipe.duration - length)
            fault = (begin, length)
        calibrations = tuple(draw_insole_calibration(scale, cells, m.insole, r) for scale, cells in zip(scales, stuck))
        mount = (float(r.normal(0, m.head_imu.mount_tilt)), float(r.normal(0, m.head_imu.mount_tilt)),
                 float(r.normal(0, m.head_imu.mount_yaw)))
        orientation = recipe.orientations[(k - 1) % len(recipe.orientations)]
        trials.append(TrialPlan(index=k, orientation=float(orientation), start=start, recording_starts=starts,
                                stomp=stomp, fault=fault, insole_calibrations=calibrations, head_mount=mount))
        start = max(starts.values()) + recipe.duration + float(r.uniform(*recipe.gap))
    plan = SessionPlan(recipe=recipe, subject_index=subject, subject=person, attempt=attempt, sea=sea, epoch=epoch,
                       laptop_offset=laptop, desktop_offset=desktop, nav_offset=nav, insole_scales=scales,
                       insole_gains=gains, trials=tuple(trials))
    # the computers count seconds of their day: a session across midnight would wrap their clocks
    first, last = plan.seconds_of_day + min(laptop, desktop, nav), plan.seconds_of_day + plan.span[1] + max(
        laptop, desktop, nav) + recipe.instruments.nav.file_duration
    if first < 0 or last >= 86400.0:
        raise ValueError(f"{subject_name(subject)}'s session ({epoch:%Y-%m-%d %H:%M} UTC, {plan.span[1]:.0f} s) "
                         "reaches over midnight on some computer's clock: start it earlier (first_session, "
                         "session_interval)")
    return plan


# ---------------------------------------------------------------------------
# One trial
# ---------------------------------------------------------------------------


def _simulate(plan: SessionPlan, trial: TrialPlan):
    """The model's trial (``simulate_trial``) and its inputs; raises :class:`SubjectFell`."""
    from diagrams.sea_trial import simulate_trial
    from data_io.synthetic.balance import OffModelController, controller_for, motor_noise
    from data_io.synthetic.subjects import pendulum_parameters

    recipe, person = plan.recipe, plan.subject
    direction = np.radians(trial.orientation)
    O = plan.stand_point(direction)
    first = trial.start - _WARM_UP
    span = trial.last_start + recipe.duration + _SIMULATION_TAIL - first
    count = int(np.ceil(span * _TRUTH_RATE)) + 1
    # the ship motion reaches a second beyond the simulated span (an integrator may look past its end)
    ship = plan.sea.harmonics(O).evaluate(first + np.arange(count + int(_TRUTH_RATE)) / _TRUTH_RATE)
    params = pendulum_parameters(person.body, direction)
    if person.balance.kind == "off_model":
        noise = motor_noise(person.balance, count + 1, _TRUTH_RATE, _rng(recipe.seed, plan.subject_index,
                                                                        trial.index, _SIMULATION))
        initial = np.concatenate([np.zeros(2 * params.num_free), ship.as_vector_array()[0]])
        controller = OffModelController(params, person.balance, noise, initial, update_period=1.0 / _TRUTH_RATE)
    else:
        controller = controller_for(person.balance)
    result = simulate_trial(ship, params, controller, duration=(count - 1) / _TRUTH_RATE, output_rate=_TRUTH_RATE)
    if result.fell:
        raise SubjectFell(f"{plan.name} {trial_name(trial.index)} (attempt {plan.attempt}): {result.fall}")
    return result, params, O, direction


def _own_times(start: float, rate: float, duration: float, offset: float) -> tuple[np.ndarray, np.ndarray]:
    """(true, own) sample times of a recording starting at true ``start``."""
    true = start + np.arange(int(round(duration * rate))) / rate
    return true, true - offset


@dataclass(frozen=True)
class TrialData:
    """One trial's recordings (SI objects of :mod:`data_io.instruments`) and its truth."""

    recordings: dict
    truth: dict  # JSON-able scalars and small arrays
    series: dict  # name -> array, the truth's time series (true clock)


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
    recordings = {}
    offsets = {}

    # ship AHRS and head IMU: one program, one clock
    c_A = plan.clock_offset("ahrs", trial)
    t_A, own_A = _own_times(trial.recording_starts["ahrs"], m.ahrs.sample_rate, recipe.duration, c_A)
    fault = None if trial.fault is None else AhrsFault(start=trial.fault[0] - c_A, duration=trial.fault[1])
    ship_A = plan.sea.harmonics().evaluate(t_A)  # at the ship's origin; a rigid ship moves it anywhere exactly
    recordings["ahrs"] = ahrs_reading(ship_A.at_point(np.array(recipe.layout.ahrs)), own_A, plan.sea.ship_heading,
                                      m.ahrs, _rng(seed, s, k, _AHRS), fault=fault)
    mount_point = np.array([0.02, 0.0, body.head_height + m.head_imu.mount_above_head])
    R_4H = bryant_rotation(np.array(trial.head_mount))
    recordings["head_imu"] = head_imu_reading(
        grid, motion.point(4, mount_point), motion.rotations[:, 3] @ R_4H, O, ship_A.at_point(O), own_A,
        m.head_imu, _rng(seed, s, k, _HEAD), stomp=stomp)
    offsets["ahrs"] = offsets["head_imu"] = c_A

    # load cell under the left foot
    c_L = plan.clock_offset("load_cell", trial)
    t_L, own_L = _own_times(trial.recording_starts["load_cell"], m.load_cell.sample_rate, recipe.duration, c_L)
    recordings["load_cell"] = load_cell_reading(
        t_L, own_L, splines["left_force"](t_L), splines["left_centre"](t_L), splines["left_free_moment"](t_L),
        recipe.layout.load_cell_origin(m.load_cell.depth), m.load_cell, _rng(seed, s, k, _LOAD_CELL),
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
    rng_insoles = _rng(seed, s, k, _INSOLES)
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
                                                  rng=_rng(seed, s, k, _MOTION_CAPTURE))
    offsets["motion_capture"] = c_B

    truth, series = _trial_truth(plan, trial, result, params, props, loads, O, direction, offsets, anchor_L,
                                 anchor_R, ankle, mount_point)
    truth["samples_beyond_feet"] = int(np.count_nonzero(beyond))
    return TrialData(recordings=recordings, truth=truth, series=series)


def _trial_truth(plan, trial, result, params, props, loads, O, direction, offsets, anchor_L, anchor_R, ankle,
                 mount_point):
    """The truth file's contents: scalars (JSON) and time series (NPZ)."""
    from diagrams.systems.kane_plant import inverse_dynamics

    recipe, c_A = plan.recipe, offsets["ahrs"]
    joint = inverse_dynamics(params, result.ship_motion, result.positions, result.velocities, result.accelerations)
    stomp = trial.stomp
    truth = {
        "subject": plan.name, "trial": trial.index, "orientation_deg": trial.orientation,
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
    # the recordings' span (and a second either side), float32 but time: the simulation's warm-up is no truth
    single = np.float32
    span = (result.time >= min(trial.recording_starts.values()) - 1.0) & (
        result.time <= trial.last_start + recipe.duration + 1.0)
    series = {
        "time": result.time[span], "position_names": np.array(result.position_names),
        "positions": result.positions[span].astype(single),
        "joint_moments": joint["joint_moments"][span].astype(single),
        "com_position": result.com_position[span].astype(single),
        "left_insole_gains": plan.insole_gains[0].astype(single),
        "right_insole_gains": plan.insole_gains[1].astype(single),
    }
    return _jsonable(truth), series


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    return value


def write_trial(data: TrialData, folder: Path, truth_folder: Path, name: str) -> dict[str, Path]:
    """Write a trial's recordings into ``folder`` and its truth as ``truth_folder/<name>.json`` and ``.npz``."""
    folder.mkdir(parents=True, exist_ok=True)
    truth_folder.mkdir(parents=True, exist_ok=True)
    r = data.recordings
    paths = {stream: folder / file for stream, file in FILES.items()}
    # the instruments' resolutions: AHRS400 16-bit words (0.0055 deg, 0.006 deg/s, 0.06 mg), Xsens floats,
    # ATI counts of about 1/100 N
    write_ahrs_csv(paths["ahrs"], r["ahrs"], metadata={"sensor": "Crossbow AHRS400", "sample_rate_hz": "100"},
                   angle_decimals=3, rate_decimals=3, acceleration_decimals=5)
    write_head_imu_csv(paths["head_imu"], r["head_imu"], metadata={"sensor": "Xsens (helmet)"},
                       acceleration_decimals=3, rate_decimals=4)
    write_load_cell_csv(paths["load_cell"], r["load_cell"], float_format="%.3f")
    for side in ("left", "right"):
        write_tekscan_ascii(paths[f"{side}_insole"], r[f"{side}_insole"], units="Raw", decimals=0,
                            extra_header={"SENSOR_ID": f"{side.upper()}-FSCAN-3000"})
    write_bvh(paths["motion_capture"], r["motion_capture"], length_unit=IPI_LENGTH_UNIT, decimals=3,
              delimiter="\t")  # 10 um and 1e-3 deg: far below the Kinects' resolution, 0.03 mm at the head
    (truth_folder / f"{name}.json").write_text(json.dumps(data.truth, indent=1) + "\n", encoding="utf-8")
    paths["truth"] = truth_folder / f"{name}.npz"
    np.savez(paths["truth"], **data.series)  # compressed with the recordings (write_study's compress)
    return paths


def write_nav_logs(plan: SessionPlan, folder: Path) -> list[Path]:
    """The session's NAV logs: continuous files of ``NavModel.file_duration`` s (thesis section 3.2.2).

    The NAV samples uniformly on its own clock (UTC + ``nav_offset``) at its
    rate, logging all the time: the files are the whole windows of
    ``file_duration`` s of its day that overlap the session, each named by
    its window's start on the NAV's clock.
    """
    model = plan.recipe.instruments.nav
    rng = _rng(plan.recipe.seed, plan.subject_index, 0, _NAV)
    start, end = plan.span
    # own clock: seconds of day + nav_offset, sampled uniformly; whole files over the session
    first = np.floor((plan.seconds_of_day + start + plan.nav_offset) / model.file_duration) * model.file_duration
    last = np.ceil((plan.seconds_of_day + end + plan.nav_offset) / model.file_duration) * model.file_duration
    own = np.arange(round(first * model.sample_rate), round(last * model.sample_rate)) / model.sample_rate
    true = own - plan.seconds_of_day - plan.nav_offset
    harmonic = plan.sea.harmonics()
    dof = harmonic.dof_derivatives(true)[0]
    point = np.asarray(plan.recipe.layout.nav, dtype=float)
    height = dof[:, 5] + (bryant_rotation(dof[:, :3]) @ point)[:, 2]
    roll, pitch, heading, heave = nav_reading(dof[:, :3], height, plan.sea.ship_heading, model, rng)
    stamps = own + model.stamp_jitter * rng.standard_normal(own.size)
    midnight = plan.epoch.replace(hour=0, minute=0, second=0, microsecond=0)
    window = np.floor(own / model.file_duration)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for w in np.unique(window):
        keep = window == w
        begin = midnight + timedelta(seconds=float(w * model.file_duration))
        path = folder / f"NAV_{begin:%Y%m%dT%H%M%S}Z.txt"
        write_seapath_log(path, midnight, stamps[keep], roll[keep], pitch[keep], heading[keep], heave[keep])
        paths.append(path)
    return paths
