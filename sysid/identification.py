"""Personal balance gains identified from recordings (thesis sections 5.2-5.4, corrected).

From processed recordings (:func:`data_io.trial_processing.process_trial`) and
the subject's model (:func:`sysid.personal.personal_parameters`),
:func:`trial_response` computes, on the motion capture's frames:

- the four links' angles, speeds and accelerations (section 5.2,
  :func:`sysid.inverse_kinematics.pendulum_kinematics`, Table 5.2 filters);
- the ship's motion at the ankles' midpoint A (rigid-ship kinematics from
  the AHRS);
- inverse dynamics (section 5.3, eq. 4.55): the joint moments and the deck's
  reaction on the person (force, and moment about A);
- the CoM and acceleration-vector angles (eqs. 5.15-5.16, 5.23) in the
  person's frame;
- the human-ship reaction moment of the thesis' section 5.4.2 about the
  whole-body CoM: the deck's normal force at the centre of force, ``(q - c) x
  F_n`` (:func:`data_io.analysis.base_of_support.human_ship_moment`), with the
  centre of force where the inverse-dynamics reaction puts it on the deck
  (what :func:`thesis_gains` regresses);
- the measured reaction (:func:`measured_reaction`): the load cell's and the
  calibrated right insole's normal forces at the insoles' centres of force,
  and their moment ``(q - A) x F_n`` about A (``measured_moment``, the
  pipeline's EXP). Model and experiment must be compared about one point;
  the thesis compared the human-ship moment (about the CoM) with the model's
  ankle moment (about the ankle), which differ by about m g h theta.

Two estimators of the roll and pitch gains k1, k2 of eq. 5.27:

:func:`thesis_gains` is the thesis' (Table 5.3): per trial, the slope of the
human-ship moment on the acceleration-vector angle, averaged with the
correlations as weights. It measures statics, not control: a person whose
CoM stays near the acceleration vector has the normal force's line of action
near the CoM, so ``(q - c) x F_n`` is about ``m |f| h tan(phi)`` for the
angle ``phi`` between body and acceleration vector, whatever the gains;
the slope is about m g h for every subject (tests/test_identification.py
shows it on a rigid, uncontrolled body).

:func:`identify_gains` is an equation-error estimator built on the
controller's own structure. Eq. 5.27 is linear in its gains: the ankle's
roll moment is ``k1 P1 + k1 rf D1`` and its pitch moment ``k2 P2 + k2 rf
D2``, where P (the error term) and D (the error-rate term) are the sensory
law's outputs for a unit gain, functions of the recorded state and ship
motion only. Inverse dynamics gives the moments the person actually produced,
so a fit of those moments on P and D recovers k and the rate factor when the
person is the model; the regression is on the controller's input (the error
from its reference), not on the acceleration angle. Why this and not an
output-error fit of simulated to recorded angles: it is linear (no optimiser,
no local minima, milliseconds), it needs no simulation of a marginal subject
during the fit, and its residual says at once whether the law fits.

Choices in it, each forced by something the data do:

- only the ankle's rows: the knee, hip and neck laws act on joint angles of a
  few milliradians, the size of the motion capture's error on them, so
  their rows are errors in variables (their moments predicted from measured
  angles scatter ten times their true size);
- instrumental variables with the ship's motion as instruments (the
  acceleration angles, ship angles, angular velocities and linear
  accelerations at A, at :data:`INSTRUMENT_LAGS`): the angles' measurement
  noise enters the inverse-dynamics moment with slope m g h (statics) and the
  regressor with slope 1, which pulls an ordinary least-squares slope towards
  m g h; motor noise moves the body and so correlates with the regressors
  too. The ship's motion is independent of both, but its own measurement is
  not: the AHRS's noise enters the acceleration angle (a regressor) and the
  inverse-dynamics moment (through the deck's acceleration) together, with
  the same statics slope. Hence two measures (what each is worth on a
  thesis-sized subject: benchmarks/RESULTS.md, identification):

  - the instruments are lagged by 1 s or more: the AHRS noise, low-passed at
    Table 3.1's 0.4-0.7 Hz, has lost its correlation by then, while the
    ship's narrow-band motion is still predictable from it;
  - the first stage is cross-fitted (split-sample instrumental variables):
    every trial is cut into :data:`FOLDS` consecutive stretches, and each
    stretch's regressors are predicted from the instruments by a fit to the
    other stretches, so that no frame's own noise enters its instrument.
    An in-sample first stage with 50 instruments fits part of the noise too
    and leans back towards least squares (the many-instruments bias);
- a pivot regressor, the deck's normal force F_z (undelayed), on both axes:
  the moments are taken about A, the ankles' midpoint, but a person's law
  acts about their own pivot, a few centimetres from it (the CoM of quiet
  standing is ahead of the ankles); the moment about A then carries
  ``r x F``, of which the heave-modulated part ``r_x F_z`` correlates with
  the ship's motion and biases the pitch gain even with the true ship
  motion and state. The coefficients are the pivot's offset from A
  (:attr:`GainIdentification.pivot_offset`), a nuisance parameter, exact on
  exact signals (``tests/test_identification.py``);
- per-trial demeaning (a habitual lean, the ankle placed at the ankles'
  midpoint rather than the person's pivot);
- a neural delay on the ankle loop: the regressors delayed by ``tau``,
  scanned over :data:`DELAYS`, the least misfit choosing, then refined
  (:func:`_refine_delay`); consistent, but scattered by the motion
  capture's jitter on the moment, and on the ship-vertical ridge: the
  delay by output error, with its interval and whether the recordings
  determine it, is :func:`sysid.delay.identify_delay`'s;
- the weighted vertical between the two references (``error_reference="weighted"``: e = theta - w phi,
  `diagrams.systems.controllers`): one more regressor per axis, the acceleration vector's part of the
  law, whose coefficient is k w, so w is estimated with the gains and has its bootstrap interval; where
  the ship drives the error above the noise it comes back within a few hundredths
  (``tests/test_weight_identification.py``), where the person stands near the deck's normal (w k near
  m g h) or follows the acceleration vector closely, w and k are one parameter and the interval says so.
  Freeing w opens the statics ridge the two fixed references cut: the ankle's moment also equals
  ``m g h (theta - phi) + J theta''``, and in the ship's narrow band ``theta''`` is nearly ``-w_s^2
  theta``, so ``k ~ m g h - J w_s^2, k w ~ m g h`` (w near 1) fits any person's moments too; where the
  band is narrow the fit can fall on it with an interval that does not hold the person's w (the
  bundled sample's ship-vertical subject01: the README's corrections), and only the choice by
  simulation, which such a law fails, keeps it out;
- the error reference chosen by simulation, not by misfit: statics makes
  the acceleration-vector law fit the moments of every subject, with k near
  m |f| h (the identity the thesis' method measures), so the misfit prefers
  it even for a subject who balances on the ship's vertical; simulated on the
  recorded ship motion, only the subject's own law reproduces their sway.

Identifiability: a subject whose error reference is the acceleration vector
and whose gain is well above m g h keeps the error e = theta_CoM - phi small,
about ``J phi'' / (k - m g h)``, and every moment the ankle makes is k times
that error; when the ship drives e less than the person's own motor noise
does, trials of a few minutes do not tell persons of different gains apart,
whatever the instruments (``benchmarks/identification.py`` prints what the
estimator returns for persons like each subject with 0.7, 1 and 1.4 times
their gains; its results and what they mean: benchmarks/RESULTS.md). For
such a subject :func:`refine_by_simulation` gives gains that predict a
held-out trial's sway better than Table 5.3's, but not the person's gains:
output error on an acceleration-vector person runs the pitch gain towards
its upper bound (a stiffer law tracks the acceleration vector more closely).

Confidence intervals are a block bootstrap over the frames of all
trials (blocks of :data:`BOOTSTRAP_BLOCK` s, longer than the residuals'
correlation time), the second stage refitted on the cross-fitted
instruments (the first stage's own sampling error is second order in an
instrumental-variables estimate).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.optimize import least_squares

from data_io.analysis.base_of_support import foot_heading, foot_to_ship, human_ship_moment
from data_io.analysis.body_com import IPI_JOINT_MAP
from data_io.analysis.insole_calibration import calibrate_insole
from data_io.analysis.subject_mass import com_specific_force, right_foot_force
from data_io.checks import check_count
from data_io.errors import ParameterError
from data_io.filtering import COM_CUTOFFS, LOAD_CELL_CUTOFFS, lowpass
from data_io.frames import centre_of_force, person_rotation, person_to_ship, ship_to_person
from data_io.ship_motion import (SHIP_ANGLES, SHIP_ANGULAR_ACCELERATION, SHIP_ANGULAR_VELOCITY, SHIP_TRANSLATIONAL,
                                 ShipMotion)
from data_io.trial_processing import EDGE, ProcessedTrial
from diagrams.parameters import PendulumParameters
from diagrams.sea_trial import TrialSpec, simulate_batch, simulate_trial
from diagrams.systems.controller_kernels import sensory_output_slices
from diagrams.systems.controllers import SensoryController, SensoryControllerParameters
from diagrams.systems.kane_plant import inverse_dynamics
from sysid.gains import GainEstimate, identify_gain
from sysid.inverse_kinematics import pendulum_kinematics
from sysid.personal import ankle_midpoint
from sysid.posture import PIVOT_LIMIT, com_angles_from_deck_point, pivot_in_ship, state_about_pivot

__all__ = ["at_response_frames", "AXIS_WEIGHT_FLOOR", "BOOTSTRAP_BLOCK", "DELAYS", "FALL_RMS", "MAX_DELAYS", "FOLDS", "GainIdentification", "INSTRUMENT_LAGS", "TrialResponse",
           "identify_gains", "identify_mean_posture", "measured_reaction", "posture_error", "predict_response", "prediction_error", "prediction_inputs", "refine_by_simulation", "response_from_simulation",
           "simulated_com_angles", "thesis_gains", "trial_response"]

#: consecutive stretches of every trial the first stage is cross-fitted over (module docstring)
FOLDS = 5
#: s, the block length of the block bootstrap
BOOTSTRAP_BLOCK = 5.0
#: s either side of the foot stomp left out (the lifted leg is not the model's, and the filters spread it)
STOMP_MARGIN = 3.0
_SLOTS = (0, 1)  # the ankle's roll and pitch moments among the twelve: the rows of the regression


@dataclass(frozen=True)
class TrialResponse:
    """A trial's per-frame quantities from recordings (module docstring), motion-capture frames."""

    name: str
    time: np.ndarray  # (F,) s, AHRS clock
    valid: np.ndarray  # (F,) bool: frames away from the ends and the stomp
    params: PendulumParameters  # the subject's, standing at the trial's direction
    deck_point: np.ndarray  # (3,) m, A from the AHRS, ship axes
    ship: np.ndarray  # (F, 12) the ship's motion at A, the plants' layout
    positions: np.ndarray  # (F, 7) rad
    velocities: np.ndarray  # (F, 7) rad/s
    accelerations: np.ndarray  # (F, 7) rad/s^2
    joint_moments: np.ndarray  # (F, 12) N m, inverse dynamics, child frames
    reaction_force: np.ndarray  # (F, 3) N, deck on person, ship axes
    ankle_moment: np.ndarray  # (F, 3) N m, deck on person about A, ship axes
    com_angles: np.ndarray  # (F, 2) rad, roll and pitch of the CoM from A in P (eq. 5.23)
    acceleration_angles: np.ndarray  # (F, 2) rad, eqs. 5.15-5.16 in P
    human_ship_moment: np.ndarray  # (F, 2) N m, roll and pitch about the CoM, person axes (section 5.4.2)
    # measured, not inverse dynamics: the load cell (left foot) and the calibrated right insole, each foot's
    # centre of force from its insole (measured_reaction); NaN where unmeasured
    measured_normal_force: np.ndarray | None = None  # (F,) N
    measured_cof: np.ndarray | None = None  # (F, 2) m, on the deck, ship axes from the AHRS
    measured_moment: np.ndarray | None = None  # (F, 2) N m, (q - A) x F_n, roll and pitch, person axes

    @property
    def state(self) -> np.ndarray:
        return np.concatenate((self.positions, self.velocities), axis=1)


def trial_response(trial: ProcessedTrial, params: PendulumParameters, *, edge: float = EDGE,
                   stomp_margin: float = STOMP_MARGIN) -> TrialResponse:
    """Inverse kinematics and dynamics of one processed trial with the subject's model (module docstring)."""
    params = params.with_direction(trial.direction)
    t = trial.capture_time
    span = (t >= trial.ship.time[0]) & (t <= trial.ship.time[-1])  # the frames the AHRS recorded the ship for
    inside = trial.capture_inside(edge, stomp_margin)
    valid = inside[span]
    A = ankle_midpoint(trial, inside)
    R_SP = person_rotation(trial.direction)
    t = t[span]
    kin = pendulum_kinematics(t, (trial.link_coms[span] - A) @ R_SP, params)
    ship = trial.ship_at(A, t)
    joint = inverse_dynamics(params, ship, kin.positions, kin.velocities, kin.accelerations)
    law = SensoryController(params).evaluate_batch(np.concatenate((kin.positions, kin.velocities), axis=1), ship)
    columns = sensory_output_slices()
    # the centre of force on the deck from the reaction about A (A is h above the deck)
    F, M = joint["reaction_force"], joint["ankle_moment"]
    h = A[2] - trial.deck_height
    cof = A[:2] + centre_of_force(F, M, plane_height=-h)
    moment = human_ship_moment(cof, trial.body_com.position[span], F[:, 2], direction=trial.direction,
                               deck_height=trial.deck_height)
    force, measured_cof = measured_reaction(trial, params.total_mass, t, span)
    d = measured_cof - A[:2]
    measured = np.column_stack((d[:, 1] * force, -d[:, 0] * force, np.zeros(len(t)))) @ R_SP[:, :2]
    return TrialResponse(
        name=trial.name, time=t, valid=valid, params=params, deck_point=A, ship=ship, positions=kin.positions,
        velocities=kin.velocities, accelerations=kin.accelerations, joint_moments=joint["joint_moments"],
        reaction_force=F, ankle_moment=M, com_angles=law[:, columns["com_angles"]],
        acceleration_angles=law[:, columns["acceleration_angles"]],
        human_ship_moment=np.column_stack((moment.roll, moment.pitch)), measured_normal_force=force,
        measured_cof=measured_cof, measured_moment=measured)


def measured_reaction(trial: ProcessedTrial, mass: float, time: np.ndarray,
                      span: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The deck's normal force on the person (K,) N and its centre on the deck (K, 2) m, ship axes from
    the AHRS, measured at AHRS-clock ``time`` (the motion capture's frames ``span`` of the trial, all by
    default); NaN where unmeasured.

    Forces (section 3.4.3): the load cell under the left foot, and the right insole's summed reading
    calibrated on the trial against eq. 3.33 with the subject's ``mass``
    (:func:`data_io.analysis.insole_calibration.calibrate_insole`), both low-passed at Table 3.4's
    vertical-force cutoff. The calibration ties the right foot's force to the motion capture's CoM
    acceleration by two constants per trial, so the total is not wholly independent of the inverse
    dynamics (the thesis' check of its calculations, section 5.3, was the same). Centres (sections
    3.4.5-3.5): each insole's centre of force in its foot frame
    (:attr:`~data_io.trial_processing.ProcessedTrial.left_insole_centre`), placed on the deck at the
    BVH's ankle and turned to its ankle-to-toe heading (iPi's toe joints; NaN without them), the two
    weighted by their forces. So the moment
    ``(q - A) x F_n`` these give owes nothing to the inverse dynamics' moments.

    A C3D trial (``trial.plates``): the force plates' summed normal force, low-passed at the same cutoff,
    and their combined centre of pressure, measured, with no calibration against the motion capture.
    """
    t = np.asarray(time, float)
    span = np.ones(len(trial.capture_time), bool) if span is None else span
    nan = np.full(len(t), np.nan)
    if trial.plates is not None:  # a C3D trial: the plates measure both, on the load cell's (the C3D's) clock
        band = LOAD_CELL_CUTOFFS.force_z
        plates = trial.plates
        own = t - trial.offsets["load_cell"]
        rate = 1.0 / np.median(np.diff(plates.time))
        force = np.interp(own, plates.time, lowpass(plates.normal_force, rate, band), left=np.nan, right=np.nan)
        cof = np.column_stack([np.interp(own, plates.time, plates.centre[:, k], left=np.nan, right=np.nan)
                               for k in (0, 1)])
        bad = ~(np.isfinite(cof).all(axis=1) & np.isfinite(force) & (force > 0))
        force[bad] = np.nan
        cof[bad] = np.nan
        return force, cof
    if trial.left_insole_centre is None or trial.right_insole_centre is None:
        return nan, np.column_stack((nan, nan))
    band = LOAD_CELL_CUTOFFS.force_z
    cell = trial.load_cell
    left = np.interp(t, cell.time + trial.offsets["load_cell"], lowpass(cell.force[:, 2], cell.sample_rate, band),
                     left=np.nan, right=np.nan)
    m = trial.mass_samples
    try:
        a = com_specific_force(m.ship, m.com, m.com_velocity, m.com_acceleration)
        calibration = calibrate_insole(m.right_insole, right_foot_force(mass, a, m.left_force)[:, 2])
    except ValueError:  # DataFormatError: a reading that does not vary, too few samples
        return nan, np.column_stack((nan, nan))
    insole_rate = 1.0 / np.median(np.diff(trial.insole_time))
    insole_clock = t - trial.offsets["right_insole"]
    right = calibration.gain * np.interp(insole_clock, trial.insole_time,
                                         lowpass(trial.right_insole_total, insole_rate, band),
                                         left=np.nan, right=np.nan) + calibration.offset
    toes = [trial.joints.get(IPI_JOINT_MAP.resolve(f"{side}Toe")) for side in "LR"]
    if any(toe is None for toe in toes):  # a skeleton without iPi's toe joints: no foot heading
        return nan, np.column_stack((nan, nan))
    centres = []
    for k, centre in enumerate((trial.left_insole_centre, trial.right_insole_centre)):
        ankle = lowpass(trial.ankles[span][:, k], trial.capture_rate, COM_CUTOFFS.position)
        toe = lowpass(toes[k][span], trial.capture_rate, COM_CUTOFFS.position)
        loaded = centre.loaded
        foot = np.column_stack([np.interp(insole_clock, trial.insole_time[loaded], centre.position[loaded, k],
                                          left=np.nan, right=np.nan) for k in (0, 1)])
        # an unloaded frame of the insole's own: no centre there
        nearest = np.clip(np.searchsorted(trial.insole_time, insole_clock), 0, len(loaded) - 1)
        foot[~loaded[nearest]] = np.nan
        centres.append(foot_to_ship(foot[:, None, :], ankle, foot_heading(ankle, toe))[:, 0, :])
    total = left + right
    with np.errstate(invalid="ignore", divide="ignore"):
        cof = (left[:, None] * centres[0] + right[:, None] * centres[1]) / total[:, None]
    bad = ~(np.isfinite(cof).all(axis=1) & np.isfinite(total) & (total > 0))
    total[bad] = np.nan
    cof[bad] = np.nan
    return total, cof


def response_from_simulation(result, name: str = "simulated") -> TrialResponse:
    """A :class:`TrialResponse` from a simulated trial (``diagrams.sea_trial.TrialResult``): exact signals.

    The same inverse dynamics and angles as :func:`trial_response`, on the
    simulation's own state and ship motion, with the ankle on the deck (the
    centre of force at the ankle's height): the estimators' behaviour without
    any measurement error.
    """
    params = result.params
    joint = inverse_dynamics(params, result.ship_motion, result.positions, result.velocities, result.accelerations)
    F, M = joint["reaction_force"], joint["ankle_moment"]
    cof = centre_of_force(F, M)
    moment = human_ship_moment(cof, person_to_ship(result.com_position, params.direction), F[:, 2],
                               direction=params.direction)
    return TrialResponse(
        name=name, time=result.time, valid=np.ones(len(result.time), bool), params=params,
        deck_point=np.zeros(3), ship=result.ship_motion, positions=result.positions, velocities=result.velocities,
        accelerations=result.accelerations, joint_moments=joint["joint_moments"], reaction_force=F,
        ankle_moment=M, com_angles=result.com_angles, acceleration_angles=result.acceleration_angles,
        human_ship_moment=np.column_stack((moment.roll, moment.pitch)), measured_normal_force=F[:, 2].copy(),
        measured_cof=cof, measured_moment=ship_to_person(M, params.direction)[:, :2])


def thesis_gains(responses: Sequence[TrialResponse]) -> tuple[GainEstimate, GainEstimate]:
    """Table 5.3's (k1, k2): the correlation-weighted slopes of the human-ship moment on the acceleration angle.

    Kept as the thesis has it, for comparison (module docstring: it returns
    about m |f| h for anyone). With the package's signs (roll about the
    person's front, pitch about their left, the moment the deck's normal
    force exerts about the CoM) the slopes come out positive, as Table 5.3's.
    """
    return tuple(identify_gain([(r.acceleration_angles[r.valid, axis], r.human_ship_moment[r.valid, axis])
                                for r in responses]) for axis in (0, 1))


@dataclass(frozen=True)
class GainIdentification:
    """:func:`identify_gains`' result; gains in N m/rad, rate factors in s."""

    roll_gain: float
    pitch_gain: float
    roll_rate_factor: float
    pitch_rate_factor: float
    delay: float  # s, the ankle loop's neural delay (eq. 5.27 has none; the delayed law fitted best)
    error_reference: str
    intervals: dict  # name -> (low, high), the 95 % bootstrap interval
    residual_rms: np.ndarray  # (2,) N m, ankle roll and pitch
    misfit: float  # the ship-explained ankle moment the fit leaves unexplained, roll plus pitch (fractions)
    samples: int  # frames used
    misfits: dict  # error reference -> its misfit
    predictions: dict  # error reference -> RMS CoM-angle error (rad) of its fitted law simulated (the choice)
    pivot_offset: tuple = (0.0, 0.0)  # m, (forward, left) of the law's pivot from A, person axes (module docstring)
    #: the acceleration vector's weight w in e = theta - w phi per axis (roll, pitch), dimensionless, when the
    #: error reference is ``"weighted"`` (NaN otherwise: the reference's own 0 or 1)
    axis_weights: tuple = (np.nan, np.nan)
    #: s, the delay's 95 % interval where it was assessed (``sysid.delay.identify_delay``, by output error);
    #: (NaN, NaN) where not: the equation error's delay alone, which the data may not determine
    delay_interval: tuple = (np.nan, np.nan)
    #: whether the recordings determine the delay (``sysid.delay.identify_delay``: its interval within +/- 20 ms
    #: and off the search's bounds); None where not assessed
    delay_determined: bool | None = None

    @property
    def rate_factor(self) -> float:
        """One rate factor for both axes (eq. 5.27 has one): the gain-weighted mean."""
        k = self.roll_gain + self.pitch_gain
        return (self.roll_gain * self.roll_rate_factor + self.pitch_gain * self.pitch_rate_factor) / k

    @property
    def sensory_weight(self) -> float:
        """w of e = theta - w phi, one for both axes: the gain-weighted mean of :attr:`axis_weights` for the
        ``"weighted"`` reference (unclipped: a value outside [0, 1] says the data pull past an end), else the
        reference's own (0 ship vertical, 1 acceleration vector)."""
        if self.error_reference != WEIGHTED:
            return 1.0 if self.error_reference == "acceleration_vector" else 0.0
        k = self.roll_gain + self.pitch_gain
        return float((self.roll_gain * self.axis_weights[0] + self.pitch_gain * self.axis_weights[1]) / k)

    def controller(self, distribution=(1.0, 0.88, 0.8, 0.1)) -> SensoryControllerParameters:
        """The identified sensory controller (eq. 5.27; the weighted law's w clipped into [0, 1], its label
        the nearer end's)."""
        weight, reference = None, self.error_reference
        if reference == WEIGHTED:
            weight = float(np.clip(self.sensory_weight, 0.0, 1.0))
            reference = "acceleration_vector" if weight >= 0.5 else "ship_vertical"
        return SensoryControllerParameters(roll_gain=self.roll_gain, pitch_gain=self.pitch_gain,
                                           distribution=tuple(distribution), rate_factor=self.rate_factor,
                                           error_reference=reference, sensory_weight=weight)


#: the error reference whose acceleration-vector weight is fitted with the gains (e = theta - w phi)
WEIGHTED = "weighted"
#: the error references :func:`identify_gains` knows: the thesis' two and the weighted vertical between them
REFERENCES = ("ship_vertical", "acceleration_vector", WEIGHTED)


def _regressors(response: TrialResponse, error_reference: str, distribution) -> np.ndarray:
    """(4, F, 2): the ankle's moments for unit k1, unit k2 (rate factor 0) and their rate parts; for
    ``"weighted"`` (6, F, 2): those of the ship-vertical law and, fifth and sixth, the acceleration
    vector's part (the acceleration-vector law's unit moments minus the ship-vertical law's: the moment
    per unit k w)."""
    x, s = response.state, response.ship
    out = []
    ends = ("ship_vertical", "acceleration_vector") if error_reference == WEIGHTED else (error_reference,)
    for reference in ends:
        for k1, k2, rf in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (1.0, 0.0, 1.0), (0.0, 1.0, 1.0))[:4 if not out else 2]:
            law = SensoryControllerParameters(roll_gain=k1, pitch_gain=k2, rate_factor=rf, distribution=distribution,
                                              error_reference=reference)
            out.append(SensoryController(response.params, law).evaluate_batch(x, s)[:, _SLOTS])
    out[2] = out[2] - out[0]
    out[3] = out[3] - out[1]
    if error_reference == WEIGHTED:
        out[4] = out[4] - out[0]
        out[5] = out[5] - out[1]
    return np.stack(out)


def _columns(error_reference: str) -> tuple:
    """Per axis, the regressors' rows (`_regressors`) of its columns: gain, (weight,) rate."""
    return ((0, 4, 2), (1, 5, 3)) if error_reference == WEIGHTED else ((0, 2), (1, 3))


def _delayed(series: np.ndarray, time: np.ndarray, delay: float) -> tuple[np.ndarray, np.ndarray]:
    """``series(t - delay)`` (any trailing shape) by linear interpolation on the frames, and where it is defined."""
    if delay == 0.0:
        return series, np.ones(len(time), bool)
    flat = np.ascontiguousarray(series).reshape(len(time), -1)
    out = np.column_stack([np.interp(time - delay, time, column) for column in flat.T])
    return out.reshape(series.shape), time - delay >= time[0]


#: s, the neural delays of the ankle loop scanned by :func:`identify_gains` (0 to 250 ms)
DELAYS = np.round(np.arange(0.0, 0.2501, 0.01), 10)
#: most delays :func:`identify_gains` scans, checked before the scan: a delay every 0.25 ms from 0 to 250 ms,
#: finer than any recording's frame (10 ms); each delay is a fit of both axes
MAX_DELAYS = 1001
#: s, the lags of the ship-motion instruments (the body answers the ship through dynamics of a few seconds)
INSTRUMENT_LAGS = (1.0, 1.5, 2.0, 3.0, 4.0)


def _instruments(response: TrialResponse, lags=INSTRUMENT_LAGS) -> tuple[np.ndarray, np.ndarray]:
    """(F, m) exogenous signals (the ship's motion at A only) at ``lags`` s and where every lag is defined."""
    s = response.ship
    base = np.column_stack((response.acceleration_angles, s[:, SHIP_ANGLES][:, :2], s[:, SHIP_ANGULAR_VELOCITY][:, :2],
                            s[:, SHIP_TRANSLATIONAL]))  # roll, pitch, their rates, the deck's acceleration
    columns, ok = [], np.ones(len(response.time), bool)
    for lag in lags:
        shifted, defined = _delayed(base, response.time, lag)
        columns.append(shifted)
        ok &= defined
    return np.concatenate(columns, axis=1), ok


class _Design:
    """Per trial: regressors (4, F, 2), ankle moments (F, 2), instruments, normal force, for one error
    reference."""

    def __init__(self, responses, error_reference, distribution, lags=INSTRUMENT_LAGS, folds: int = FOLDS):
        self.folds = folds
        self.columns = _columns(error_reference)
        self.trials = [(r, _regressors(r, error_reference, distribution), r.joint_moments[:, _SLOTS],
                        *_instruments(r, lags)) for r in responses]

    def arrays(self, delay: float = 0.0, slope: float | None = None):
        """X (N, 2, 3), y (N, 2), Z (N, m), folds (N,): every trial's valid frames, demeaned per trial.

        ``X[:, a]`` are axis a's regressors: its gain's error term (for the
        weighted reference, then the acceleration vector's part) and rate
        term ``delay`` s earlier (the ankle's roll moment depends on k1 only,
        its pitch moment on k2), and the deck's normal force on the person
        (undelayed: the pivot regressor, module docstring). ``folds``: each
        frame's cross-fitting fold, :data:`FOLDS` consecutive stretches of
        every trial (all 0 for one fold).

        slope: a step (s) for the derivative of the delayed terms with
        respect to the delay, by central difference over ``delay +/- slope``
        (the frames those define): returned fifth, ``dX`` (N, 2, 2), the
        delayed terms' derivatives (:func:`_refine_delay`).
        """
        Xs, ys, Zs, fs, ds = [], [], [], [], []
        for r, X, y, Z, z_ok in self.trials:
            shifted, ok = _delayed(np.moveaxis(X, 0, -1), r.time, delay)  # (F, 2, 4)
            if slope is not None:
                late, ok = _delayed(np.moveaxis(X, 0, -1), r.time, delay + slope)
                early, _ = _delayed(np.moveaxis(X, 0, -1), r.time, max(delay - slope, 0.0))
                step = delay + slope - max(delay - slope, 0.0)
            keep = r.valid & z_ok & ok
            Xa = shifted[keep]
            normal = r.reaction_force[keep, 2]
            c0, c1 = (list(c) for c in self.columns)
            Xk = np.stack((np.column_stack((Xa[:, 0, c0], normal)),
                           np.column_stack((Xa[:, 1, c1], normal))), axis=1)  # (N, axis, (gain, (w,) rate, F_z))
            pairs = [(Xk, Xs), (y[keep], ys), (Z[keep], Zs)]
            if slope is not None:
                d = (late[keep] - early[keep]) / step
                pairs.append((np.stack((d[:, 0, c0], d[:, 1, c1]), axis=1), ds))
            for arr, out in pairs:
                out.append(arr - arr.mean(axis=0))
            fs.append(np.arange(len(Xk)) * self.folds // max(len(Xk), 1))
        out = (np.concatenate(Xs), np.concatenate(ys), np.concatenate(Zs), np.concatenate(fs))
        return out + (np.concatenate(ds),) if slope is not None else out


class _CrossFit:
    """The first stage fitted out of fold: each fold's frames predicted from the instruments by a fit
    to the other folds (``predict``), so that a frame's own measurement noise never enters its
    prediction; with one fold, in sample (ordinary two-stage least squares). Per-fold Gram matrices
    are formed once for the instruments Z (N, m)."""

    def __init__(self, Z: np.ndarray, folds: np.ndarray):
        self.Z, self.folds = Z, folds
        self.masks = [folds == f for f in range(int(folds.max()) + 1)]
        self.grams = [Z[m].T @ Z[m] for m in self.masks]
        self.total = sum(self.grams)

    def matches(self, Z: np.ndarray, folds: np.ndarray) -> bool:
        return self.Z.shape == Z.shape and np.array_equal(self.Z, Z) and np.array_equal(self.folds, folds)

    def predict(self, X: np.ndarray) -> np.ndarray:
        """(N, ...) out-of-fold least-squares predictions of X (N, ...) from Z."""
        flat = X.reshape(len(X), -1)
        cross = [self.Z[m].T @ flat[m] for m in self.masks]
        whole = sum(cross)
        out = np.empty_like(flat)
        in_sample = len(self.masks) == 1
        for m, gram, c in zip(self.masks, self.grams, cross):
            coef = np.linalg.lstsq(gram if in_sample else self.total - gram, c if in_sample else whole - c,
                                   rcond=None)[0]
            out[m] = self.Z[m] @ coef
        return out.reshape(X.shape)


def _two_stage(X, y, first: _CrossFit):
    """Instrumental variables of y (N,) on X (N, p), the instruments X's out-of-fold first-stage
    predictions (``first``): beta, and the fraction of the ship-explained moment (y's out-of-fold
    prediction) the fit leaves unexplained (the model's misfit)."""
    predicted = first.predict(np.column_stack((X, y)))
    Xh, yh = predicted[:, :-1], predicted[:, -1]
    beta = np.linalg.solve(Xh.T @ X, Xh.T @ y)
    misfit = float(np.sum((yh - Xh @ beta) ** 2) / np.sum(yh ** 2))
    return beta, misfit, Xh


def _fit_at(design: _Design, delay: float, first: _CrossFit | None = None):
    """(beta (2, 3), misfit, X, Xh, y, delay) of both axes at one delay, and the first stage used."""
    X, y, Z, folds = design.arrays(float(delay))
    if first is None or not first.matches(Z, folds):
        first = _CrossFit(Z, folds)  # the instruments' frames rarely change with the delay: once
    fits = [_two_stage(X[:, a], y[:, a], first) for a in (0, 1)]
    misfit = fits[0][1] + fits[1][1]
    return (np.array([f[0] for f in fits]), misfit, X, np.stack([f[2] for f in fits], axis=1), y, float(delay)), first


#: s, the step of the delay's derivative and the change at which :func:`_refine_delay` stops
DELAY_STEP = 0.005
DELAY_TOLERANCE = 0.0005
#: most Gauss-Newton steps of the delay
DELAY_ITERATIONS = 12


def _refine_delay(design: _Design, fit, low: float, high: float):
    """The delay by instrumental-variables Gauss-Newton from ``fit``'s, within [low, high] s.

    The delayed law ``k (P + rf D)(t - tau - d)`` is ``k (P + rf D)(t - tau)
    + k d g(t)`` to first order in ``d``, ``g = d(P + rf D)/d tau``; ``k g``
    (both axes, the current gains and rate factors) is one more regressor,
    shared by the two axes, and its instrumental-variables coefficient is the
    step ``d``. The instruments are the same lagged ship motion, independent
    of the measurement noise, so each step is consistent where the misfit
    scan's minimum is not: the noise of the motion capture enters the moment
    and the undelayed regressors at the same frames and draws the misfit's
    minimum to zero delay (a 60-120 ms delay was scanned as 0 with the
    synthetic generator's noise, ``tests/test_coverage.py``).
    """
    tau = fit[5]
    first = None
    for _ in range(DELAY_ITERATIONS):
        beta = fit[0]
        X, y, Z, folds, dX = design.arrays(tau, slope=DELAY_STEP)
        if first is None or not first.matches(Z, folds):
            first = _CrossFit(Z, folds)
        n, p = len(y), X.shape[2]  # p columns per axis, the last (F_z) undelayed
        q = p - 1
        # k g = the delayed columns' derivatives weighted by their coefficients (k, (k w,) k rf)
        shared = np.concatenate([dX[:, a] @ beta[a, :q] for a in (0, 1)])
        stacked = np.zeros((2 * n, 2 * p + 1))
        stacked[:n, 0:p], stacked[n:, p:2 * p], stacked[:, 2 * p] = X[:, 0], X[:, 1], shared
        predicted = first.predict(np.column_stack((X[:, 0], X[:, 1], dX.reshape(n, 2 * q))))
        # the shared regressor's instrument: its own parts' predictions combined as it is
        sh = np.concatenate([predicted[:, 2 * p + q * a:2 * p + q * (a + 1)] @ beta[a, :q] for a in (0, 1)])
        H = np.zeros((2 * n, 2 * p + 1))
        H[:n, 0:p], H[n:, p:2 * p], H[:, 2 * p] = predicted[:, 0:p], predicted[:, p:2 * p], sh
        coef = np.linalg.solve(H.T @ stacked, H.T @ np.concatenate((y[:, 0], y[:, 1])))
        step = float(coef[2 * p])
        new = float(np.clip(tau + step, low, high))
        fit, first = _fit_at(design, new, first)
        if abs(new - tau) < DELAY_TOLERANCE:
            break
        tau = new
    return fit


def _fit(design: _Design, delays):
    """(beta (2, 3), misfit, X, Xh, y, delay): both axes' fits at the delay of least misfit (Xh: the
    out-of-fold instruments, (N, 2, 3)), that delay then refined by :func:`_refine_delay` when more
    than one is scanned."""
    best, first = None, None
    for d in delays:
        fit, first = _fit_at(design, float(d), first)
        if best is None or fit[1] < best[1]:
            best = fit
    if len(delays) > 1:
        best = _refine_delay(design, best, float(np.min(delays)), float(np.max(delays)))
    return best


def _block_bootstrap(X, Xh, y, block: int, count: int, seed: int) -> np.ndarray:
    """(count, 4) k1, k2, rf1, rf2 of the instrumental-variable fits (instruments Xh) to resampled
    blocks of ``block`` consecutive frames; with the weighted reference's four columns per axis (gain,
    k w, rate, F_z), (count, 7): those and w1, w2 and the gain-weighted w (:attr:`GainIdentification.sensory_weight`).

    Each block's cross products (Xh'X, Xh'y) are formed once; a resample
    sums those of the blocks drawn, so a draw costs two small solves.
    """
    n = len(y) // block * block
    if n == 0:
        raise ValueError(f"too few frames ({len(y)}) for bootstrap blocks of {block}")
    p = X.shape[2]
    HX = [np.einsum("bri,brj->bij", Xh[:n, a].reshape(-1, block, p), X[:n, a].reshape(-1, block, p))
          for a in (0, 1)]
    Hy = [np.einsum("bri,br->bi", Xh[:n, a].reshape(-1, block, p), y[:n, a].reshape(-1, block)) for a in (0, 1)]
    rng = np.random.default_rng(seed)
    weighted = p == 4
    rate = 2 if weighted else 1
    draws = np.empty((count, 7 if weighted else 4))
    for i in range(count):
        picks = rng.integers(0, n // block, n // block)
        for a in (0, 1):
            beta = np.linalg.solve(HX[a][picks].sum(axis=0), Hy[a][picks].sum(axis=0))
            draws[i, a], draws[i, 2 + a] = beta[0], beta[rate] / beta[0]
            if weighted:
                draws[i, 4 + a] = beta[1] / beta[0]
        if weighted:
            draws[i, 6] = (draws[i, 0] * draws[i, 4] + draws[i, 1] * draws[i, 5]) / (draws[i, 0] + draws[i, 1])
    return draws


def identify_gains(responses: Sequence[TrialResponse], *, error_reference: str | None = None,
                   fit_weight: bool = False, distribution=(1.0, 0.88, 0.8, 0.1), delays=DELAYS,
                   instrument_lags=INSTRUMENT_LAGS, folds: int = FOLDS, bootstrap: int = 200,
                   seed: int = 0) -> GainIdentification:
    """k1, k2, rate factors and error reference of one subject from their trials (module docstring).

    error_reference: ``"ship_vertical"``, ``"acceleration_vector"``, ``"weighted"`` (the acceleration
    vector's weight w of e = theta - w phi fitted with the gains: one more regressor per axis, the
    acceleration vector's part of the law, whose coefficient is k w; `diagrams.systems.controllers`)
    or None (the two ends fitted, and the weighted law too when ``fit_weight``; kept is the one whose
    fitted law, simulated on the recorded ship motion, reproduces the recorded CoM angles best). bootstrap:
    resamples for the 95 % intervals (0: none). instrument_lags (s) and
    folds (1: an in-sample first stage, two-stage least squares): the
    instruments (module docstring).
    """
    if not responses:
        raise ParameterError("no trials", name="responses", expected="at least one trial")
    check_count(np.size(delays), "delays", MAX_DELAYS, what="ankle delays",
                limit_name="sysid.identification.MAX_DELAYS")
    delays = np.asarray(delays, float).reshape(-1)
    if delays.size == 0 or not np.all(np.isfinite(delays)) or np.any(delays < 0) or np.any(delays > 1.0):
        raise ParameterError(f"{delays!r}", name="delays", expected="one or more finite delays within [0, 1] s")
    if error_reference is not None and error_reference not in REFERENCES:
        raise ParameterError(f"error reference {error_reference!r}", name="error_reference",
                             expected=" or ".join(map(repr, REFERENCES)) + " or None")
    references = ((error_reference,) if error_reference else
                  ("ship_vertical", "acceleration_vector") + ((WEIGHTED,) if fit_weight else ()))
    if folds < 1 or not instrument_lags:
        raise ParameterError(f"identify_gains needs folds >= 1 and instrument lags, got {folds} and "
                             f"{instrument_lags!r}", name="folds")
    fits = {ref: _fit(_Design(responses, ref, distribution, instrument_lags, folds), delays) for ref in references}
    predictions = {}
    if len(fits) > 1:
        # not by misfit: statics makes the acceleration-vector law fit every subject with k near m g h
        # (module docstring); the law that, simulated, reproduces the recorded sway is the subject's
        for r_, fit in fits.items():
            try:
                law = _result(r_, fit, responses).controller(distribution)
                predictions[r_] = prediction_error(responses, law)
            except ValueError:  # a fitted gain or rate factor no controller can have
                predictions[r_] = np.inf
        ref = min(predictions, key=predictions.get)
    else:
        ref = references[0]
    beta, misfit, X, Xh, y, delay = fits[ref]
    intervals = {}
    if bootstrap:
        rate = 1.0 / np.median(np.diff(responses[0].time))
        draws = _block_bootstrap(X, Xh, y, max(1, int(round(BOOTSTRAP_BLOCK * rate))), bootstrap, seed)
        lo, hi = np.percentile(draws, [2.5, 97.5], axis=0)
        for k, name in enumerate(("roll_gain", "pitch_gain", "roll_rate_factor", "pitch_rate_factor", "roll_weight",
                                  "pitch_weight", "sensory_weight")[:draws.shape[1]]):
            intervals[name] = (float(lo[k]), float(hi[k]))
    return _result(ref, fits[ref], responses, intervals=intervals, misfits={r: float(f[1]) for r, f in fits.items()},
                   predictions=predictions)


def _result(reference, fit, responses, *, intervals=None, misfits=None, predictions=None) -> GainIdentification:
    """The :class:`GainIdentification` of one reference's fit ``(beta, misfit, X, Xh, y, delay)``."""
    beta, misfit, X, Xh, y, delay = fit
    residual = np.column_stack([y[:, a] - X[:, a] @ beta[a] for a in (0, 1)])
    k1, k2 = beta[:, 0]
    c1, c2 = beta[:, -2]
    roll_arm, pitch_arm = beta[:, -1]
    weights = (float(beta[0, 1] / k1), float(beta[1, 1] / k2)) if reference == WEIGHTED else (np.nan, np.nan)
    return GainIdentification(roll_gain=float(k1), pitch_gain=float(k2), roll_rate_factor=float(c1 / k1),
                              pitch_rate_factor=float(c2 / k2), delay=delay, error_reference=reference,
                              intervals={} if intervals is None else intervals,
                              residual_rms=np.sqrt(residual.var(axis=0)), misfit=float(misfit), samples=len(y),
                              misfits={reference: float(misfit)} if misfits is None else misfits,
                              predictions={} if predictions is None else predictions,
                              pivot_offset=(float(-pitch_arm), float(roll_arm)), axis_weights=weights)


def recorded_ship(response: TrialResponse) -> tuple[ShipMotion, np.ndarray]:
    """The trial's recorded ship motion over its valid frames (from 0 s) and the recorded state at its start."""
    frames = np.flatnonzero(response.valid)
    first, last = frames[0], frames[-1]
    s = response.ship[first:last + 1]
    t = response.time[first:last + 1]
    ship = ShipMotion(t - t[0], s[:, SHIP_ANGLES], s[:, SHIP_ANGULAR_VELOCITY], s[:, SHIP_ANGULAR_ACCELERATION],
                      s[:, SHIP_TRANSLATIONAL], deck_point=response.deck_point)
    return ship, response.state[first]


def predict_response(response: TrialResponse, controller: SensoryControllerParameters, *,
                     params: PendulumParameters | None = None, pivot=(0.0, 0.0)):
    """Simulate the trial with ``controller`` on its recorded ship motion, from its recorded state.

    The motion is the response's (the AHRS's, at A, on the motion capture's
    frames) from its first valid frame to its last, the initial state the
    recorded one there. ``pivot``: m, (forward, left) in the person's frame,
    where the model's ankle stands from A (the person's mean posture,
    :func:`identify_mean_posture`; :mod:`sysid.posture`): the motion is moved
    there and the initial state re-solved about it. Returns ``(result, rms)``:
    the ``TrialResult`` (rooted at the pivot) and the sway RMS (rad; roll,
    pitch) of the simulated minus the recorded CoM angles, both seen from A,
    over the valid frames, each series' mean removed (the mean error is
    :func:`posture_error`'s, reported beside it). A fall ends the simulation:
    the RMS is then over the frames before it (``result.fall`` says so), and a
    fall counts as :data:`FALL_RMS` when predictions are compared.
    """
    ship, params, initial, rate = prediction_inputs(response, pivot=pivot, params=params)
    result = simulate_trial(ship, params, controller, initial_state=initial, output_rate=rate)
    error = posture_error(response, result, pivot)
    return result, error["sway_rms"]


def prediction_inputs(response: TrialResponse, *, pivot=(0.0, 0.0), params: PendulumParameters | None = None):
    """``(ship, params, initial_state, output_rate)`` of :func:`predict_response`'s simulation of ``response``
    (its recorded ship motion from the first valid frame, moved to the ankle at ``pivot``; the recorded state
    there, re-solved about the pivot; the recording's frame rate, Hz): the arguments of
    ``diagrams.sea_trial.simulate_trial`` or a ``TrialSpec`` of ``simulate_batch``."""
    params = response.params if params is None else params.with_direction(response.params.direction)
    ship, initial = recorded_ship(response)
    step = float(np.median(np.diff(ship.time)))  # the recording's frame interval
    if np.any(np.asarray(pivot, float) != 0.0):
        ship = ship.at_point(response.deck_point + pivot_in_ship(pivot, params.direction))
        initial = state_about_pivot(initial, params, pivot)
    return ship, params, initial, 1.0 / step


def simulated_com_angles(response: TrialResponse, result, pivot=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """(frames (K,), angles (K, 2) rad): the simulated CoM's roll and pitch seen from A in the person frame
    (eq. 5.23; :func:`sysid.posture.com_angles_from_deck_point`) at the response's valid frames inside
    the simulated span (the simulation of :func:`predict_response`, starting at the first valid frame)."""
    person, _ = com_angles_from_deck_point(result, pivot)
    return at_response_frames(response, result, person)


def at_response_frames(response: TrialResponse, result, series: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(frames (K,), values (K, m)): a simulated ``series`` (N, m) on ``result``'s times, interpolated to the
    response's valid frames inside the simulated span (the simulation starting at the first valid frame,
    as :func:`predict_response`'s does)."""
    frames = np.flatnonzero(response.valid)
    t0 = response.time[frames[0]]
    inside = frames[response.time[frames] - t0 <= result.time[-1]]
    return inside, np.column_stack([np.interp(response.time[inside] - t0, result.time, series[:, k])
                                    for k in range(series.shape[1])])


def posture_error(response: TrialResponse, result, pivot=(0.0, 0.0)) -> dict:
    """Simulated against recorded CoM angles (person frame, seen from A; rad; roll, pitch) over the
    response's valid frames inside the simulated span, the mean and the sway apart:

    ``recorded_mean``, ``simulated_mean``; ``mean_error`` (simulated minus recorded means: the posture);
    ``sway_rms`` (RMS of the difference with each series' mean removed), ``rms`` (without removing them:
    ``rms**2 = mean_error**2 + sway_rms**2``), ``recorded_sway`` (the recording's RMS about its mean),
    ``correlation`` (Pearson r; NaN for a series that does not vary); ``frames`` compared.
    """
    inside, sim = simulated_com_angles(response, result, pivot)
    rec = response.com_angles[inside]
    mean_error = sim.mean(axis=0) - rec.mean(axis=0)
    sway = (sim - sim.mean(axis=0)) - (rec - rec.mean(axis=0))
    sway_rms = np.sqrt(np.mean(sway ** 2, axis=0))
    correlation = np.array([np.corrcoef(sim[:, k], rec[:, k])[0, 1] if np.std(sim[:, k]) > 0 and
                            np.std(rec[:, k]) > 0 else np.nan for k in (0, 1)])
    return {"recorded_mean": rec.mean(axis=0), "simulated_mean": sim.mean(axis=0), "mean_error": mean_error,
            "sway_rms": sway_rms, "rms": np.sqrt(mean_error ** 2 + sway_rms ** 2), "recorded_sway": rec.std(axis=0),
            "correlation": correlation, "frames": int(len(inside))}


#: corrections of the pivot :func:`identify_mean_posture` makes, each from one simulation of every trial (a
#: count, not a tolerance: the simulated mean posture moves by 1/h rad per metre of pivot, so two Newton steps
#: from the pivot regressor's estimate leave well under 0.01 degree on the sample)
POSTURE_ITERATIONS = 2


def identify_mean_posture(responses: Sequence[TrialResponse], controller: SensoryControllerParameters, *,
                          start=(0.0, 0.0), iterations: int = POSTURE_ITERATIONS) -> tuple[float, float]:
    """(forward, left) m: the pivot from A at which ``controller``'s simulations of ``responses`` hold the
    person's recorded mean CoM angle (person frame, seen from A, pooled over the trials' valid frames).

    A pivot set back from the ankles and a habitual lean give the same mean posture and the law of
    eq. 5.27 has no lean of its own: the model's ankle is placed where its law's equilibrium reproduces
    the posture (:mod:`sysid.posture`). ``start``: the first guess (the identification's pivot regressor,
    :attr:`GainIdentification.pivot_offset`); each of ``iterations`` steps simulates every trial and moves
    the pivot by ``h (tan(recorded) - tan(simulated))`` (pitch forward, roll to the right), h the model's
    upright CoM height. A fall leaves the pivot where it was.
    """
    pivot = np.asarray(start, float).copy()
    h = min(r.params.upright_com_height() for r in responses)
    for _ in range(int(iterations)):
        sums, weights, fell = np.zeros((2, 2)), 0, False
        for r in responses:
            result, _ = predict_response(r, controller, pivot=tuple(pivot))
            if result.fell:
                fell = True
                break
            e = posture_error(r, result, tuple(pivot))
            sums += e["frames"] * np.stack((e["recorded_mean"], e["simulated_mean"]))
            weights += e["frames"]
        if fell or weights == 0:
            break
        recorded, simulated = sums / weights
        step = h * (np.tan(recorded) - np.tan(simulated))
        pivot = np.clip(pivot + np.array([step[1], -step[0]]), -0.9 * PIVOT_LIMIT, 0.9 * PIVOT_LIMIT)
    return float(pivot[0]), float(pivot[1])


#: rad, the prediction error a fall counts as (a fall is worse than any sway)
FALL_RMS = np.radians(90.0)


def prediction_error(responses: Sequence[TrialResponse], controller: SensoryControllerParameters) -> float:
    """RMS CoM-angle error (rad, roll and pitch pooled) of ``controller``'s simulations of ``responses``."""
    errors = []
    for r in responses:
        result, rms = predict_response(r, controller)
        errors.append(FALL_RMS if result.fell else float(np.sqrt(np.mean(rms ** 2))))
    return float(np.sqrt(np.mean(np.square(errors))))


#: (low, high) N m/rad of the gains :func:`refine_by_simulation` searches, as multiples of m g h and absolute
REFINE_GAIN_RANGE = (1.05, 30000.0)
#: (low, high) s of its rate factor
REFINE_RATE_FACTOR_RANGE = (0.0, 2.0)
#: the gains of :func:`refine_by_simulation`'s starting grid, multiples of m g h (those above its upper bound
#: left out): from near the statics ridge to the rigid block's limit
REFINE_START_GAINS = (1.5, 2.5, 4.5, 8.0)
#: the acceleration vector's weights w of its starting grid (``fit_weight``; otherwise the start's own w)
REFINE_START_WEIGHTS = (0.0, 0.3, 0.6, 1.0)
#: s, the rate factors of its starting grid (the equation-error start's, on the statics ridge, says nothing of
#: the damping the sway needs)
REFINE_START_RATE_FACTORS = (0.1, 0.3)
#: the forward-difference steps of its Jacobian: log-gains, rate factor (s), weight
REFINE_STEPS = (0.01, 0.01, 0.01)
#: valid frames at a trial's end that a simulation of it may stop short of without having stopped early (its last
#: output time falls a rounding short of the last frame's)
LAST_FRAMES = 2


#: the smallest recorded sway RMS a trial and axis is weighed by in :func:`refine_by_simulation`, as a fraction
#: of the pooled sway RMS (:func:`_axis_weights`: an axis swaying less weighs at most one over this)
AXIS_WEIGHT_FLOOR = 0.1


def _axis_weights(responses) -> np.ndarray:
    """(trials, 2) the weight of each trial's roll and pitch sway residual in :func:`refine_by_simulation`: the
    RMS over every trial and axis of the recorded sway (valid frames, each series' mean removed) over this
    trial and axis' own, that own RMS floored at :data:`AXIS_WEIGHT_FLOOR` of the pooled one (an axis that
    hardly sways is mostly noise).

    Why: a person's law must hold at every standing direction, and a trial's small axis still says how that
    axis answers the ship (its response ratio, its sign); weighed by degrees, the trials' dominant axis sets
    the shared sensory weight and rate factor alone, and a held-out trial at another direction, whose
    large axis the fit saw only small, is predicted with the wrong sign (``tests/test_prediction.py``)."""
    own = np.array([np.std(r.com_angles[r.valid], axis=0) for r in responses], float)
    pooled = float(np.sqrt(np.mean(own ** 2)))
    if not pooled > 0.0:
        return np.ones_like(own)
    return pooled / np.maximum(own, AXIS_WEIGHT_FLOOR * pooled)


def _sway_residuals(responses, pivot):
    """The per-frame sway residual of laws simulated on ``responses``: a function of a list of
    ``SensoryControllerParameters`` returning, per law, the concatenation over trials of each trial's
    simulated minus recorded CoM angles (person frame, from A; each series' mean removed; roll frames then
    pitch frames) divided by the square root of the frames compared and multiplied by that trial and axis'
    weight, so that its sum of squares over one trial and axis is that trial's sway RMS squared times the
    weight squared (:func:`predict_response`; the last valid frame or so, past the simulation's last output
    time by rounding, padded with zeros: :data:`LAST_FRAMES`). The weight (:func:`_axis_weights`) is the
    pooled recorded sway RMS over that trial and axis' own: each trial and axis counts by its relative
    error. A fall, or a simulation that stops short of that, gives :data:`FALL_RMS` / sqrt(frames) on every
    frame. All the laws' simulations of all the trials run in one ``diagrams.sea_trial.simulate_batch``."""
    inputs = [prediction_inputs(r, pivot=pivot) for r in responses]
    counts = [int(np.count_nonzero(r.valid)) for r in responses]
    weights = _axis_weights(responses)

    def evaluate(laws):
        specs = [TrialSpec(ship_motion=ship, params=params, controller=law, initial_state=initial, output_rate=rate)
                 for law in laws for ship, params, initial, rate in inputs]
        results = simulate_batch(specs)
        out = []
        for i in range(len(laws)):
            parts = []
            for j, (r, n) in enumerate(zip(responses, counts)):
                result = results[i * len(responses) + j]
                inside, sim = simulated_com_angles(r, result, pivot)
                if result.fell or len(inside) < n - LAST_FRAMES:
                    parts.append(np.full(2 * n, FALL_RMS / np.sqrt(n)))
                    continue
                rec = r.com_angles[inside]
                sway = weights[j] * ((sim - sim.mean(axis=0)) - (rec - rec.mean(axis=0))) / np.sqrt(len(inside))
                parts.append(np.vstack((sway, np.zeros((n - len(inside), 2)))).T.ravel())
            out.append(np.concatenate(parts))
        return out

    return evaluate, counts


def refine_by_simulation(responses: Sequence[TrialResponse], start: GainIdentification, *,
                         max_evaluations: int = 40, pivot=(0.0, 0.0),
                         tolerance: float = 1e-8, max_gain: float = REFINE_GAIN_RANGE[1],
                         fit_weight: bool = False) -> SensoryControllerParameters:
    """Output error: the gains and rate factor whose simulations best reproduce the recorded CoM-angle sway.

    Minimises the sum over ``responses`` and axes of the sway RMS squared of :func:`predict_response`
    (simulated minus recorded CoM angles, means removed), each trial and axis weighed by the pooled recorded
    sway over its own (:func:`_axis_weights`: its relative error), over the roll and pitch gains, the rate factor
    and, with ``fit_weight``, the acceleration vector's weight w of e = theta - w phi (within [0, 1]):
    what leans the person's sway towards the acceleration vector or the deck's normal.

    Where this is needed the equation-error fit ``start`` lies on the statics ridge (a law with k w near
    m g h and k near m g h fits anyone's moments: module docstring), and the sway is a steep, folded
    function of the law there: linearized, the quasi-static sway about the deck is
    ``theta = phi (k w - m g h) / (k - m g h)``, so near k = m g h a small change of k or w swings the
    predicted sway through zero to many times the recorded. The search therefore starts from the best of
    ``start`` and a grid of laws from near m g h to stiff ones near the rigid block's limit
    (:data:`REFINE_START_GAINS` x :data:`REFINE_START_WEIGHTS` x :data:`REFINE_START_RATE_FACTORS`, each
    axis' gain taken from the grid at each weight and rate factor: the axes' sways hardly couple), all simulated in one batch, and refines it by scipy's
    trust-region least squares on the per-frame residuals (each trial's sway difference frame by frame,
    weighted by one over the square root of its frames, :func:`_sway_residuals`: the same objective as the
    trials' RMS, but a Jacobian of thousands of rows where the RMS gave two per trial), its Jacobian by
    forward differences (:data:`REFINE_STEPS`), also one batch per evaluation. Sway the ship does not
    drive (motor noise, drift) is not correlated with any law's simulation; it adds to the objective
    without moving its minimum, so the law found is the deterministic prediction of least expected error,
    not the person's gains. ``tests/test_identification.py`` recovers a stiff person from a ridge start.

    Gains are searched between ``REFINE_GAIN_RANGE[0]`` m g h (below it no gain holds a person up) and
    ``max_gain`` (N m/rad, default ``REFINE_GAIN_RANGE[1]``); the rate factor within
    :data:`REFINE_RATE_FACTOR_RANGE`. ``pivot``: the model's ankle from A (:func:`predict_response`);
    ``tolerance``: scipy's ``ftol`` and ``xtol``; ``max_evaluations``: a bound on the least squares'
    evaluations of the residual (a count, not a time; each simulates every trial, and each Jacobian the
    three or four laws beside it), after the grid's one batch. Returns the law of the least objective
    found (the start's own when nothing beat it).
    """
    mgh = min(r.params.total_mass * r.params.gravity * r.params.upright_com_height() for r in responses)
    low, high = REFINE_GAIN_RANGE[0] * mgh, min(REFINE_GAIN_RANGE[1], max_gain)
    if not high > low * 1.02:
        raise ParameterError(f"refine_by_simulation's gain bounds {low:.0f} to {high:.0f} N m/rad leave nothing to "
                             f"search", name="max_gain", expected=f"above {1.02 * low:.0f} N m/rad")
    base = start.controller()
    evaluate, counts = _sway_residuals(responses, pivot)

    def law(x):
        weight = {"sensory_weight": float(np.clip(x[3], 0.0, 1.0))} if fit_weight else {}
        return base.replace(roll_gain=float(np.exp(x[0])), pitch_gain=float(np.exp(x[1])), rate_factor=float(x[2]),
                            **weight)

    lower = [np.log(low), np.log(low), REFINE_RATE_FACTOR_RANGE[0]] + [0.0] * fit_weight
    upper = [np.log(high), np.log(high), REFINE_RATE_FACTOR_RANGE[1]] + [1.0] * fit_weight
    inner_low, inner_high = np.log(low * 1.01), np.log(high * 0.99)
    rate = float(np.clip(start.rate_factor, *REFINE_RATE_FACTOR_RANGE))
    x_start = np.array([np.clip(np.log(start.roll_gain), inner_low, inner_high) if start.roll_gain > 0 else inner_low,
                        np.clip(np.log(start.pitch_gain), inner_low, inner_high) if start.pitch_gain > 0 else inner_low,
                        rate] + ([float(np.clip(base.weight, 0.01, 0.99))] if fit_weight else []))
    # the starting grid: every gain at every weight and rate factor, the same gain on both axes; each axis then
    # takes its best gain at each weight and rate factor
    gains = [np.log(g * mgh) for g in REFINE_START_GAINS if low * 1.01 <= g * mgh <= high * 0.99] or [x_start[0]]
    weights = REFINE_START_WEIGHTS if fit_weight else (None,)
    rates = REFINE_START_RATE_FACTORS
    grid = [np.array([g, g, c] + ([w] if fit_weight else [])) for w in weights for c in rates for g in gains]
    residuals = evaluate([law(x) for x in [x_start] + grid])

    def per_axis(r):  # (trials, axes) of squared sway RMS
        return np.array([[np.sum(r[o + a * n:o + (a + 1) * n] ** 2) for a in (0, 1)]
                         for o, n in zip(np.cumsum([0] + [2 * n for n in counts[:-1]]), counts)])

    best_x, best_cost = x_start, float(np.sum(residuals[0] ** 2))
    squares = np.array([per_axis(r).sum(axis=0) for r in residuals[1:]]).reshape(len(weights), len(rates),
                                                                                  len(gains), 2)
    for i, w in enumerate(weights):
        for j, c in enumerate(rates):
            pick = np.argmin(squares[i, j], axis=0)  # each axis' best gain at this weight and rate factor
            cost = float(squares[i, j, pick[0], 0] + squares[i, j, pick[1], 1])
            if cost < best_cost:
                best_cost = cost
                best_x = np.array([gains[pick[0]], gains[pick[1]], c] + ([w] if fit_weight else []))
    memo = {}

    def residual(x):
        key = tuple(np.round(x, 12))
        if key not in memo:
            memo.clear()
            memo[key] = evaluate([law(x)])[0]
        return memo[key]

    steps = np.array([REFINE_STEPS[0]] * 2 + [REFINE_STEPS[1]] + [REFINE_STEPS[2]] * fit_weight)

    def jacobian(x):
        f = residual(x)
        shifted, signs = [], []
        for k in range(len(x)):
            sign = 1.0 if x[k] + steps[k] <= upper[k] else -1.0
            y = x.copy()
            y[k] += sign * steps[k]
            shifted.append(y)
            signs.append(sign)
        columns = evaluate([law(y) for y in shifted])
        return np.column_stack([(c - f) / (s * h) for c, s, h in zip(columns, signs, steps)])

    scale = [0.1, 0.1, 0.05] + [0.05] * fit_weight
    x0 = np.clip(best_x, lower, upper)
    solution = least_squares(residual, x0, jac=jacobian, bounds=(lower, upper), x_scale=scale,
                             max_nfev=max(1, int(max_evaluations)), ftol=tolerance, xtol=tolerance)
    if 2.0 * float(solution.cost) <= best_cost:
        return law(solution.x)
    return law(best_x)
