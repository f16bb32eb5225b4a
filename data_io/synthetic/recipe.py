"""A synthetic study's recipe and plans: who stands where, when, on which sea, with which clocks (chapters 2-3).

The thesis' sea-trial recordings ("Prediction of Human Postural Response in
Shipboard Environments using Multibody Dynamics and Sensory-based Control",
chapters 2-3) are not public; the package makes sea trials of virtual
subjects whose truth is known. This module holds what such a study is made
from, without the model: the :class:`StudyRecipe` and, drawn from it, each
subject's session. The model's simulation of a trial and the writing of a
whole study are ``diagrams.studies.synthetic`` (``sea_trial``, ``study``;
the ``shipbalance synth`` command runs them); a study's files and their reading are
:mod:`data_io.synthetic.study`.

One subject's session (:class:`SessionPlan`, :func:`plan_session`): a
subject (:mod:`data_io.synthetic.subjects`), a sea state, a ship speed and
heading, the computers' clocks, and the trials at their times (thesis
section 2.4: six 6-minute trials, two at each of 0, 45 and 90 deg to the
centreline). The ship's motion is one realisation of the sea for the whole
session (:func:`data_io.sea_state.ship_motion_harmonics`, the package's
generic small ship), evaluated exactly wherever and whenever an instrument
samples it.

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
``(seed, spawn_key=(subject, trial, stream))`` (:func:`stream_rng`), so a
trial depends only on the recipe and its indices, whatever order or process
generates it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from datetime import datetime, timedelta, timezone

import numpy as np

from data_io.checks import check_parameter
from data_io.errors import ParameterError
from data_io.frames import GRAVITY, person_rotation
from data_io.sea_state import HarmonicMotion, SeaState, SmallShipParticulars, ship_motion_harmonics
from data_io.synthetic.independent_body import draw_independent_person
from data_io.synthetic.instruments import (
    InstrumentModels,
    Stomp,
    draw_insole_calibration,
    draw_stuck_sensels,
    insole_footprint,
)
from data_io.synthetic.motion_capture import MotionCaptureModel
from data_io.synthetic.stepping import SteppingModel
from data_io.synthetic.subjects import SubjectSpread, VirtualSubject, draw_subject

__all__ = [
    "BALANCE_VARIANTS",
    "MAX_DURATION",
    "MAX_SEED",
    "MAX_SUBJECTS",
    "MAX_TRIALS_PER_SUBJECT",
    "STREAMS",
    "PlatformLayout",
    "SeaConditions",
    "SessionPlan",
    "StudyRecipe",
    "TrialPlan",
    "plan_session",
    "stream_rng",
    "subject_name",
    "trial_name",
]

BALANCE_VARIANTS = ("model", "off_model", "mixed")
# the recordings each started by hand (the head IMU with the AHRS)
_STARTED_BY_HAND = ("ahrs", "load_cell", "insoles", "motion_capture")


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


#: s, longest recording of a synthetic trial: 20 minutes, over three times the thesis' 6-minute trials; its two
#: insoles alone are 60 x 21 sensels at 100 Hz, 2.4 GB of float64 over 20 minutes (``--duration 1e9`` asked for
#: petabytes)
MAX_DURATION = 1200.0
#: most subjects of a synthetic study (their folders are named with two digits, subject01 to subject99)
MAX_SUBJECTS = 99
#: most trials per subject (named with two digits, trial01 to trial99)
MAX_TRIALS_PER_SUBJECT = 99
#: largest seed: NumPy's SeedSequence takes any non-negative integer; 2**63 - 1 keeps it an int64
MAX_SEED = 2**63 - 1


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
    # rad, the standing directions about the deck normal from the bow (pi/2 faces port), cycled over the trials
    directions: tuple[float, ...] = (0.0, float(np.radians(45.0)), float(np.radians(90.0)))
    balance: str = "model"  # "model", "off_model", or "mixed" (odd subjects model, even off-model)
    # subjects (1-based) who are independent virtual persons instead (data_io.synthetic.independent_body: their
    # own bodies, contact and controller, simulated by diagrams.studies.synthetic.independent)
    independent_subjects: tuple[int, ...] = ()
    # whether the independent persons step by their own rule (diagrams.studies.synthetic.independent.stepping:
    # Hof's XcoM outside the feet for a dwell, a step in the dynamics, the other foot's closing step); False:
    # they never step. Not for the sample yet: the persons do not recover after a step (the stepping module's
    # status), so a session that asks for a step ends in a fall and the person is drawn again
    independent_stepping: bool = False
    # m, uniform: the significant wave height of an independent person's session. A person who does not step
    # falls within seconds in near-beam seas of 1.2-2.2 m (ship roll 2-4 deg RMS, 9 deg peaks), as a person who
    # could not step would
    independent_wave_height: tuple[float, float] = (0.5, 0.9)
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
    stepping: SteppingModel = field(default_factory=SteppingModel)  # the stepping overlay (data_io.synthetic.stepping)
    spread: SubjectSpread = field(default_factory=SubjectSpread)
    layout: PlatformLayout = field(default_factory=PlatformLayout)

    def __post_init__(self):
        if self.balance not in BALANCE_VARIANTS:
            raise ParameterError(f"{self.balance!r}", name="balance", expected=" or ".join(BALANCE_VARIANTS))
        for name, limit in (("subjects", MAX_SUBJECTS), ("trials_per_subject", MAX_TRIALS_PER_SUBJECT),
                            ("seed", MAX_SEED)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not (
                    (0 if name == "seed" else 1) <= value <= limit):
                raise ParameterError(f"{value!r}", name=name,
                                     expected=f"a whole number from {0 if name == 'seed' else 1} to {limit}")
        check_parameter(self.duration, "duration", 0.0, MAX_DURATION, "s", low_open=True)
        if not isinstance(self.independent_stepping, (bool, np.bool_)):
            raise ParameterError(f"{self.independent_stepping!r}", name="independent_stepping", expected="True or False")
        for index in self.independent_subjects:
            if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or not 1 <= index <= self.subjects:
                raise ParameterError(f"{index!r}", name="independent_subjects",
                                     expected=f"subject numbers from 1 to {self.subjects}")

    def balance_kind(self, subject: int) -> str:
        """``"model"``, ``"off_model"`` or ``"independent"`` for subject ``subject`` (1-based)."""
        if subject in self.independent_subjects:
            return "independent"
        if self.balance == "mixed":
            return "model" if subject % 2 == 1 else "off_model"
        return self.balance


def subject_name(subject: int) -> str:
    return f"subject{subject:02d}"


def trial_name(trial: int) -> str:
    return f"trial{trial:02d}"


#: The random streams of a study, in the order of their spawn keys (subject, trial, stream); trial 0 is the session.
STREAMS = ("subject", "session", "plan", "simulation", "ahrs", "head_imu", "load_cell", "insoles", "motion_capture",
           "nav", "stepping")


def stream_rng(seed: int, subject: int, trial: int, stream: str) -> np.random.Generator:
    """The generator of ``stream`` (one of :data:`STREAMS`) for ``subject`` and ``trial`` (0: the session)."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(subject, trial, STREAMS.index(stream))))


@dataclass(frozen=True)
class TrialPlan:
    """One trial's schedule and draws (true clock: s since the session's epoch)."""

    index: int  # 1-based
    direction: float  # rad, the standing direction about the deck normal from the bow (pi/2 faces port)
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
        """(start, end) s, true clock: the session, from its start to ``lead`` after its last recording."""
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
    if kind == "independent":
        person = draw_independent_person(stream_rng(seed, subject, 0, "subject"), subject_name(subject))
        if attempt:  # a person who fell is drawn again, quicker: the delay 15 % shorter per attempt, the
            # frontal channel 10 % stronger
            balance = dataclasses.replace(person.balance,
                                          neural_delay=max(0.1, person.balance.neural_delay * 0.85**attempt),
                                          frontal_gain=person.balance.frontal_gain * 1.1**attempt)
            person = dataclasses.replace(person, balance=balance)
    else:
        person = draw_subject(stream_rng(seed, subject, 0, "subject"), subject_name(subject), kind=kind,
                              error_reference=reference, spread=recipe.spread)
    if attempt and kind != "independent":
        factor = 1.25**attempt
        balance = dataclasses.replace(person.balance, roll_gain=person.balance.roll_gain * factor,
                                      pitch_gain=person.balance.pitch_gain * factor,
                                      intrinsic_damping=person.balance.intrinsic_damping * factor)
        person = dataclasses.replace(person, balance=balance)
    rng = stream_rng(seed, subject, 0, "session")
    heights = recipe.independent_wave_height if kind == "independent" else recipe.significant_wave_height
    sea = SeaConditions(significant_wave_height=float(rng.uniform(*heights)),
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
        r = stream_rng(seed, subject, k, "plan")
        starts = {s: start + float(r.uniform(0.0, recipe.recording_start_spread)) for s in _STARTED_BY_HAND}
        stomp = Stomp(time=max(starts.values()) + float(r.uniform(*m.stomp.delay)),
                      lift_height=float(r.uniform(*m.stomp.lift_height)),
                      impact_peak=float(r.uniform(*m.stomp.impact_peak)) * person.body.mass * GRAVITY,
                      head_peak=float(r.uniform(*m.stomp.head_peak)), model=m.stomp)
        fault = None
        if (subject, k) in recipe.ahrs_faults:
            length = min(float(r.uniform(*recipe.fault_duration)), 0.5 * recipe.duration)
            begin = starts["ahrs"] + float(r.uniform(0.2, 0.8)) * (recipe.duration - length)
            fault = (begin, length)
        calibrations = tuple(draw_insole_calibration(scale, cells, m.insole, r) for scale, cells in zip(scales, stuck))
        mount = (float(r.normal(0, m.head_imu.mount_tilt)), float(r.normal(0, m.head_imu.mount_tilt)),
                 float(r.normal(0, m.head_imu.mount_yaw)))
        direction = recipe.directions[(k - 1) % len(recipe.directions)]
        trials.append(TrialPlan(index=k, direction=float(direction), start=start, recording_starts=starts,
                                stomp=stomp, fault=fault, insole_calibrations=calibrations, head_mount=mount))
        start = max(starts.values()) + recipe.duration + float(r.uniform(*recipe.gap))
    plan = SessionPlan(recipe=recipe, subject_index=subject, subject=person, attempt=attempt, sea=sea, epoch=epoch,
                       laptop_offset=laptop, desktop_offset=desktop, nav_offset=nav, insole_scales=scales,
                       insole_gains=gains, trials=tuple(trials))
    # the computers count seconds of their day: a session across midnight would wrap their clocks
    margin = recipe.instruments.nav.logged_margin
    first = plan.seconds_of_day + plan.span[0] - margin + min(laptop, desktop, nav)
    last = plan.seconds_of_day + plan.span[1] + margin + max(laptop, desktop, nav)
    if first < 0 or last >= 86400.0:
        raise ParameterError(f"{subject_name(subject)}'s session ({epoch:%Y-%m-%d %H:%M} UTC, {plan.span[1]:.0f} s) "
                             "reaches over midnight on some computer's clock: start it earlier (first_session, "
                             "session_interval)", name="first_session",
                             expected="session starts that keep every session within one day on every clock")
    return plan
