"""Simulated recordings with known truth, and gain intervals calibrated by simulation.

What the block bootstrap of :func:`sysid.identification.identify_gains`
misses. Its intervals measure the sampling spread of the equation-error fit
on the frames at hand; they say nothing of the estimator's *bias*, and the
bias is what the measurement chain puts there: the motion capture's link
centres of mass low-passed and differentiated at Table 5.2's cutoffs (thesis
"Prediction of Human Postural Response in Shipboard Environments using
Multibody Dynamics and Sensory-based Control", section 5.2), the AHRS's
motion low-passed at Table 3.1's (section 3.2.1), both noisy. The inverse
dynamics' moment and the law's regressors pass through different filters, so
a fit that is exact on exact signals is biased on measured ones, by a few per
cent on ship-vertical persons (whose ankle moment is large and whose
regressor is small) and more with a neural delay.

This module holds:

- :class:`MeasurementModel` and :func:`measured_response`: a simulated trial
  (``diagrams.sea_trial.TrialResult``) seen through the measurement chain of
  :func:`sysid.identification.trial_response`: link CoMs at the motion
  capture's rate with band-limited noise, :func:`sysid.inverse_kinematics.pendulum_kinematics`
  (Table 5.2), the ship's motion with the AHRS's noise low-passed at Table
  3.1, inverse dynamics (eq. 4.55) and the law's angles (eqs. 5.15-5.16,
  5.23). The same chain whatever simulated it: a virtual crew's trials (the
  truth) and the bootstrap's replicates (below) go through it alike.
- :class:`Person` and :func:`simulate_person`: a person (model, sensory law,
  neural delay, motor noise) simulated on a ship motion, by the package's
  runner (``simulate_trial``; a delayed or noisy person through
  ``diagrams.studies.synthetic.balance.OffModelController`` on the Drake
  engine, an undelayed quiet one on the compiled engine).
- :func:`calibrated_gains`: the identification with intervals that hold
  their coverage, by a **parametric bootstrap by simulation** (module
  section below).

Parametric bootstrap by simulation (why this and not a likelihood interval:
the estimator is a multi-stage instrumental-variables fit behind zero-phase
filters and inverse dynamics; its likelihood is not available in closed form,
but the process that made the data can be run again, and the batch of
simulations is cheap). Given the point estimate theta_hat (gains, rate
factor, delay, error reference) and the estimated motor noise (the fit's
ankle residual RMS):

1. ``replicates`` times: the identified person (theta_hat, its delay, motor
   noise of the fit's ankle residual RMS, a fresh noise draw) is simulated on
   each trial's recorded ship motion from the recorded initial state, the
   trial seen through :func:`measured_response` (fresh measurement noise), and
   identified again exactly as the data were (same delays scanned, same
   error reference): theta*_r. A replicate in which the identified person
   falls is drawn again (up to ``3 replicates`` draws in all), after every
   second fall with 0.6 times the delay (a stiff law whose delay came out too
   long oscillates and falls within seconds; the replicates then measure the
   bias of a person who stands, and the profile below reaches the delays
   between); fewer than two standing is an error: the identified law is not
   the person.
2. The bias at theta_hat is ``b = mean(theta*) - theta_hat``, itself
   uncertain by ``se = s* / sqrt(R)``. The corrected estimate is
   ``theta_hat - c b`` with the correction shrunk by its own signal to noise,
   ``c = b^2 / (b^2 + se^2)`` (:func:`shrunk_correction`; the bias assumed to
   change slowly with theta: it is mostly a filter's distortion, proportional
   to the gains). A full correction (``c = 1``) adds the bias estimate's
   whole variance to the point value, and where the data barely determine a
   gain ``se`` is large and the correction mostly noise (Efron, B. and
   Tibshirani, R. J. 1993, An Introduction to the Bootstrap, section 10.6:
   bias correction "can be dangerous in practice" for this reason); the
   shrunk one keeps a clear bias's correction whole and leaves a noisy one
   mostly out (``tests/test_coverage.py::test_the_shrunk_bias_correction_errs_less_than_the_full_one``).
   The interval stays centred on the full correction (step 3, whose
   coverage is the benchmark's): the shrunk point lies within ``se / 2`` of
   that centre, well inside it.
3. The half-width is ``sqrt((1.96 s)^2 + (t s* / sqrt(R))^2)``: ``s`` the
   larger of the replicates' spread ``s*`` and the data's own
   block-bootstrap spread (each estimates the same sampling spread, the
   larger errs on the safe side), the second term the bias estimate's own
   uncertainty, ``t`` Student's at ``R - 1`` degrees of freedom for ``R``
   replicates.
4. The delay's interval (clipped to the delays scanned) is profiled: the
   gains and rate factor are refitted at :data:`PROFILE_POINTS` delays across
   it, bias-corrected alike, and each interval is widened to hold every one
   of them. For a ship-vertical person the delay and the rate factor are
   nearly one parameter at the ship's frequencies (``k (P + rf D)(t - tau)``
   is ``k (P + (rf - tau) D)`` to first order, ``D`` the rate of ``P``), so
   the delay is barely determined there and the gains must be stated over
   the delays the data allow.

The residual the replicates' motor noise is taken from holds the moment's
measurement noise too, and the replicates add their own: the replicates'
spread errs wide. Intervals that reach zero gain are said in
:attr:`CalibratedGains.warnings`.

The coverage this reaches, measured on a virtual crew drawn across the
stated ranges (``benchmarks/identification_coverage.py``), is in
benchmarks/RESULTS.md; ``tests/test_coverage.py`` checks the parts.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy import stats

from data_io.analysis.base_of_support import human_ship_moment
from data_io.errors import ParameterError
from data_io.filtering import SHIP_IMU_CUTOFFS, lowpass
from data_io.frames import centre_of_force, person_to_ship, ship_to_person
from data_io.sea_state import SeaState, SmallShipParticulars, ship_motion_harmonics
from data_io.ship_motion import (SHIP_ANGLES, SHIP_ANGULAR_ACCELERATION, SHIP_ANGULAR_VELOCITY, SHIP_TRANSLATIONAL,
                                 ShipMotion)
from data_io.synthetic.noise import band_limited_noise
from data_io.synthetic.subjects import Balance, draw_subject
from diagrams.parameters import PendulumParameters
from diagrams.sea_trial import simulate_trial
from diagrams.studies.synthetic.balance import OffModelController, motor_noise
from diagrams.studies.synthetic.subjects import pendulum_parameters
from diagrams.systems.controller_kernels import sensory_output_slices
from diagrams.systems.controllers import SensoryController, SensoryControllerParameters
from diagrams.systems.kane_plant import inverse_dynamics
from diagrams.visualization import joint_angles, person_kinematics
from sysid.identification import DELAYS, GainIdentification, TrialResponse, identify_gains, recorded_ship
from sysid.inverse_kinematics import pendulum_kinematics


@dataclass(frozen=True, kw_only=True)
class MeasurementModel:
    """The measurement chain a simulated trial is seen through (:func:`measured_response`).

    Defaults are the synthetic generator's instruments (``data_io.synthetic``:
    iPi at 30 Hz with about 0.3 mm of smoothed jitter on a link's CoM, the
    AHRS400's white noise) and the package's processing filters.
    """

    capture_rate: float = 30.0  # Hz, the motion capture's frames (iPi's export, thesis section 3.3.1)
    com_noise: float = 0.0003  # m RMS on each link CoM coordinate (0.02 deg of jitter over about 1 m)
    com_noise_bandwidth: float = 2.0  # Hz, the jitter is white noise low-passed here
    angle_noise: float = np.radians(0.05)  # rad RMS, the AHRS's angles, white at 100 Hz
    rate_noise: float = np.radians(0.05)  # rad/s RMS, its rates
    acceleration_noise: float = 0.002 * 9.81  # m/s^2 RMS, its accelerations (2 mg)
    edge: float = 5.0  # s at either end left out (the zero-phase filters' transients)


#: the measurement chain switched off except the motion capture's frame rate (and the filters)
NOISELESS = MeasurementModel(com_noise=0.0, angle_noise=0.0, rate_noise=0.0, acceleration_noise=0.0)


def _measured_ship(time, ship, model: MeasurementModel, rng) -> np.ndarray:
    """(N, 12) the ship's motion as the processing returns it: noise added, low-passed at Table 3.1."""
    rate = 1.0 / float(np.median(np.diff(time)))
    out = np.array(ship, float)
    c = SHIP_IMU_CUTOFFS
    groups = ((SHIP_ANGLES, model.angle_noise, c.angles), (SHIP_ANGULAR_VELOCITY, model.rate_noise, c.angular_velocity),
              (SHIP_ANGULAR_ACCELERATION, 0.0, c.angular_acceleration),
              (SHIP_TRANSLATIONAL, model.acceleration_noise, c.acceleration))
    for columns, rms, cutoffs in groups:
        block = out[:, columns]
        if rms > 0 and rng is not None:
            block = block + rms * rng.standard_normal(block.shape)
        out[:, columns] = lowpass(block, rate, np.array(cutoffs))
    return out


def measured_response(result, *, model: MeasurementModel = MeasurementModel(), rng=None,
                      name: str = "measured", start: float = 0.0) -> TrialResponse:
    """A simulated trial (``TrialResult``) seen through the measurement chain (module docstring).

    The link CoMs (``diagrams.visualization.person_kinematics``, person frame
    from the ankle point O) at ``model.capture_rate`` with band-limited noise,
    the section 5.2 kinematics of :func:`sysid.inverse_kinematics.pendulum_kinematics`,
    the ship's motion at O with the AHRS's noise, low-passed at Table 3.1's
    cutoffs, then what :func:`sysid.identification.trial_response` computes
    from them. ``rng`` None: no noise (the filters still act). The result's
    output rate must be at least ``capture_rate``. Frames before ``start``
    (s of the result's clock: a warm-up) and within ``model.edge`` of the ends
    are not valid.
    """
    if result.fell:
        raise ParameterError(f"{name}: the trial ended in a fall ({result.fall})", name="result",
                             expected="a trial that ran to its end")
    params: PendulumParameters = result.params
    rate = 1.0 / float(np.median(np.diff(result.time)))
    if rate < model.capture_rate * (1 - 1e-9):
        raise ParameterError(f"{name}: output rate {rate:.3g} Hz", name="result.time",
                             expected=f"at least the capture rate {model.capture_rate} Hz")
    ship = _measured_ship(result.time, result.ship_motion, model, rng)
    t = np.arange(result.time[0], result.time[-1] + 1e-9, 1.0 / model.capture_rate)
    angles = np.column_stack([np.interp(t, result.time, q) for q in result.positions.T])
    coms = person_kinematics(params, joint_angles(params, angles)).link_com_positions  # (F, 4, 3), P from O
    if model.com_noise > 0 and rng is not None:
        coms = coms + band_limited_noise(rng, coms.shape, model.capture_rate, model.com_noise_bandwidth,
                                         model.com_noise)
    kin = pendulum_kinematics(t, coms, params)
    ship_t = np.column_stack([np.interp(t, result.time, s) for s in ship.T])
    joint = inverse_dynamics(params, ship_t, kin.positions, kin.velocities, kin.accelerations)
    state = np.concatenate((kin.positions, kin.velocities), axis=1)
    law = SensoryController(params).evaluate_batch(state, ship_t)
    columns = sensory_output_slices()
    F, M = joint["reaction_force"], joint["ankle_moment"]
    cof = centre_of_force(F, M)
    com = person_kinematics(params, joint_angles(params, kin.positions)).com_position
    moment = human_ship_moment(cof, person_to_ship(com, params.direction), F[:, 2], direction=params.direction)
    valid = (t > max(t[0], start) + model.edge) & (t < t[-1] - model.edge)
    return TrialResponse(
        name=name, time=t, valid=valid, params=params, deck_point=np.zeros(3), ship=ship_t,
        positions=kin.positions, velocities=kin.velocities, accelerations=kin.accelerations,
        joint_moments=joint["joint_moments"], reaction_force=F, ankle_moment=M,
        com_angles=law[:, columns["com_angles"]], acceleration_angles=law[:, columns["acceleration_angles"]],
        human_ship_moment=np.column_stack((moment.roll, moment.pitch)), measured_normal_force=F[:, 2].copy(),
        measured_cof=cof, measured_moment=ship_to_person(M, params.direction)[:, :2])


@dataclass(frozen=True, kw_only=True)
class Person:
    """A simulated person: the model and how they balance (sensory law, delay, motor noise)."""

    params: PendulumParameters
    controller: SensoryControllerParameters  # the law K of eq. 5.27
    neural_delay: float = 0.0  # s on the ankle loop (diagrams.studies.synthetic.balance)
    motor_noise: float = 0.0  # N m RMS at the ankle, white low-passed at 2 Hz, h_j times that elsewhere


#: Hz, the rate a person is simulated and logged at (the delayed controller's update rate)
SIMULATION_RATE = 100.0


def simulate_person(person: Person, ship: ShipMotion, *, rng=None, initial_state=None,
                    duration: float | None = None):
    """``person`` on ``ship`` (``TrialResult`` at :data:`SIMULATION_RATE`): the package's runner.

    duration: s (default: the motion's span but its last sample).
    A delayed or noisy person is ``diagrams.studies.synthetic.balance.OffModelController``
    (noise drawn from ``rng``) on the Drake engine; a quiet undelayed one the
    sensory controller on the compiled engine.
    """
    # default: the motion's span but its last sample (an integrator's last step may probe just past the end)
    duration = float(ship.time[-2] - ship.time[0]) if duration is None else float(duration)
    params = person.params
    if person.neural_delay <= 0 and person.motor_noise <= 0:
        return simulate_trial(ship, params, person.controller, duration=duration, output_rate=SIMULATION_RATE,
                              initial_state=initial_state)
    c = person.controller
    balance = Balance(roll_gain=c.roll_gain, pitch_gain=c.pitch_gain, rate_factor=c.rate_factor,
                      error_reference=c.error_reference, kind="off_model", neural_delay=person.neural_delay,
                      motor_noise=person.motor_noise)
    count = int(np.ceil(duration * SIMULATION_RATE)) + 2
    noise = motor_noise(balance, count, SIMULATION_RATE, rng if rng is not None else np.random.default_rng(0))
    x0 = np.zeros(2 * params.num_free) if initial_state is None else np.asarray(initial_state, float)
    initial = np.concatenate([x0, ship.as_vector_array()[0]])
    controller = OffModelController(params, balance, noise, initial, update_period=1.0 / SIMULATION_RATE, law=c)
    return simulate_trial(ship, params, controller, duration=duration, output_rate=SIMULATION_RATE,
                          initial_state=initial_state)


#: resimulations of the identified person :func:`calibrated_gains` makes by default
REPLICATES = 4
#: delays across the delay's interval the gains are refitted at (the profile of :func:`calibrated_gains`)
PROFILE_POINTS = 5
#: the quantities a calibrated interval is given for
QUANTITIES = ("roll_gain", "pitch_gain", "rate_factor", "delay")


@dataclass(frozen=True)
class CalibratedGains:
    """:func:`calibrated_gains`' result: the fit, the bias-corrected values and their 95 % intervals."""

    fit: GainIdentification  # the equation-error fit of the data (its intervals: the block bootstrap's)
    values: dict  # quantity -> bias-corrected value (QUANTITIES; N m/rad, s)
    intervals: dict  # quantity -> (low, high), 95 %
    bias: dict  # quantity -> estimated bias of the fit at its own values (replicates' mean minus fit)
    replicate_values: np.ndarray  # (R, 4) the replicates' fits, QUANTITIES order
    motor_noise: float  # N m RMS the replicates were simulated with (the fit's ankle residual)
    warnings: tuple = ()

    def controller(self) -> SensoryControllerParameters:
        """The bias-corrected sensory law (eq. 5.27)."""
        return self.fit.controller().replace(roll_gain=self.values["roll_gain"], pitch_gain=self.values["pitch_gain"],
                                             rate_factor=max(self.values["rate_factor"], 0.0))


def _values(fit: GainIdentification) -> np.ndarray:
    return np.array([fit.roll_gain, fit.pitch_gain, fit.rate_factor, fit.delay])


def shrunk_correction(bias, standard_error):
    """The fraction ``c = b^2 / (b^2 + se^2)`` of an estimated bias ``b`` (standard error ``se``) to correct.

    Elementwise over arrays; 0 where both are 0. The minimum-mean-square
    multiple of a noisy estimate ``b`` of a bias when the bias's own size is
    estimated by ``b`` itself (empirical Bayes; module docstring, step 2):
    near 1 for a bias well above its noise, near 0 for one buried in it.
    """
    b2, v = np.square(np.asarray(bias, float)), np.square(np.asarray(standard_error, float))
    total = b2 + v
    return np.divide(b2, total, out=np.zeros_like(total), where=total > 0)


def calibrated_gains(responses: Sequence[TrialResponse], *, error_reference: str | None = None,
                     replicates: int = REPLICATES, model: MeasurementModel = MeasurementModel(),
                     delays=DELAYS, bootstrap: int = 200, seed: int = 0,
                     fit: GainIdentification | None = None) -> CalibratedGains:
    """Gains, rate factor and delay with intervals calibrated by a parametric bootstrap by simulation.

    The procedure and why are the module docstring's. ``responses``: the
    subject's trials (:func:`sysid.identification.trial_response` or
    :func:`measured_response`); ``model``: the measurement chain the
    replicates are seen through; ``fit``: the data's own fit when already
    made (else :func:`sysid.identification.identify_gains` with
    ``error_reference``, ``delays``, ``bootstrap``, ``seed``). The replicates
    keep the fit's error reference.
    """
    if replicates < 2:
        raise ParameterError(f"{replicates!r}", name="replicates", expected="at least 2 resimulations")
    if fit is None:
        fit = identify_gains(responses, error_reference=error_reference, delays=delays, bootstrap=bootstrap,
                             seed=seed)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(26,)))
    noise = float(np.sqrt(np.mean(np.square(fit.residual_rms))))
    person = Person(params=responses[0].params, controller=fit.controller(), neural_delay=fit.delay,
                    motor_noise=noise)
    draws, warnings, falls = [], [], 0
    for r in range(3 * replicates):  # a replicate that falls is drawn again, up to as many times
        if len(draws) == replicates:
            break
        replies = []
        for k, response in enumerate(responses):
            ship, x0 = recorded_ship(response)
            trial_person = dataclasses.replace(person, params=response.params)
            result = simulate_person(trial_person, ship, rng=rng, initial_state=x0)
            if result.fell:
                break
            replies.append(measured_response(result, model=model, rng=rng, name=f"{response.name} replicate {r}"))
        if len(replies) < len(responses):
            warnings.append(f"replicate {r}: the identified person (delay {1e3 * person.neural_delay:.0f} ms) fell "
                            "on the recorded ship motion")
            falls += 1
            if falls % 2 == 0 and person.neural_delay > 0:  # a stiff law with too long a delay oscillates and falls
                person = dataclasses.replace(person, neural_delay=0.6 * person.neural_delay)
                warnings.append(f"resimulated with {1e3 * person.neural_delay:.0f} ms of delay")
            continue
        draws.append(_values(identify_gains(replies, error_reference=fit.error_reference, delays=delays,
                                            bootstrap=0)))
    if len(draws) < 2:
        raise ParameterError(f"fewer than two of {3 * replicates} resimulations of the identified person stood",
                             name="fit",
                             expected="an identified law that balances on the recorded ship motion")
    draws = np.array(draws)
    point = _values(fit)
    bias = draws.mean(axis=0) - point
    spread = draws.std(axis=0, ddof=1)
    centre = point - bias  # the intervals' centre (module docstring, step 3)
    corrected = point - shrunk_correction(bias, spread / np.sqrt(len(draws))) * bias
    block = np.zeros(4)
    names = ("roll_gain", "pitch_gain")
    for k, name in enumerate(names):
        if name in fit.intervals:
            low, high = fit.intervals[name]
            block[k] = (high - low) / (2 * 1.96)
    sampling = np.maximum(spread, block)
    t = stats.t.ppf(0.975, len(draws) - 1)
    half = np.sqrt((1.96 * sampling) ** 2 + (t * spread / np.sqrt(len(draws))) ** 2)
    values = {q: float(corrected[k]) for k, q in enumerate(QUANTITIES)}
    scanned = np.asarray(delays, float).reshape(-1)
    values["delay"] = float(np.clip(values["delay"], scanned.min(), scanned.max()))
    intervals = {q: (float(centre[k] - half[k]), float(centre[k] + half[k])) for k, q in enumerate(QUANTITIES)}
    # the delay's interval profiled: gains and rate factor refitted at delays across it, the union taken
    low_d, high_d = (float(np.clip(x, scanned.min(), scanned.max())) for x in intervals["delay"])
    intervals["delay"] = (low_d, high_d)
    if scanned.size > 1 and high_d > low_d:
        profile = np.array([_values(identify_gains(responses, error_reference=fit.error_reference, delays=[d],
                                                   bootstrap=0))[:3] - bias[:3]
                            for d in np.linspace(low_d, high_d, PROFILE_POINTS)])
        for k, q in enumerate(QUANTITIES[:3]):
            low, high = intervals[q]
            intervals[q] = (float(min(low, profile[:, k].min() - half[k])), float(max(high, profile[:, k].max() + half[k])))
    for q in ("roll_gain", "pitch_gain"):
        low, high = intervals[q]
        if low <= 0:
            warnings.append(f"the {q.replace('_', ' ')}'s 95 % interval reaches {low:.0f} N m/rad: these trials do "
                            "not determine it")
    return CalibratedGains(fit=fit, values=values, intervals=intervals, bias={q: float(bias[k]) for k, q in
                                                                          enumerate(QUANTITIES)},
                           replicate_values=draws, motor_noise=noise, warnings=tuple(warnings))


@dataclass(frozen=True, kw_only=True)
class CrewRanges:
    """The ranges a virtual crew is drawn from (uniform unless stated), the issue's test of coverage."""

    mass: tuple[float, float] = (50.0, 110.0)  # kg
    gain_factor: tuple[float, float] = (1.2, 6.0)  # k1 / (m g h), log-uniform
    ship_vertical_min_factor: float = 1.8  # below it a ship-vertical person leans over (data_io.synthetic.subjects)
    pitch_to_roll_gain: tuple[float, float] = (0.85, 1.15)
    rate_factor: tuple[float, float] = (0.10, 0.30)  # s
    neural_delay: tuple[float, float] = (0.0, 0.15)  # s
    motor_noise: tuple[float, float] = (0.0, 4.0)  # N m RMS at the ankle
    trials: tuple[int, int] = (2, 6)  # per subject, inclusive
    duration: tuple[float, float] = (60.0, 120.0)  # s per trial
    significant_wave_height: tuple[float, float] = (1.0, 3.0)  # m
    peak_period: tuple[float, float] = (7.0, 12.0)  # s
    wave_heading: tuple[float, float] = (np.radians(45.0), np.radians(315.0))  # rad (not near-following)
    deck_point: tuple[tuple[float, float], ...] = ((-10.0, 10.0), (-3.0, 3.0), (1.0, 3.0))  # m, x, y, z in S


@dataclass(frozen=True, kw_only=True)
class CrewMember:
    """One virtual subject of a crew and their trials' seas (truth kept here; the identification never reads it)."""

    name: str
    person: Person  # standing at 0 deg; each trial turns them to its direction
    directions: tuple  # rad, one per trial
    durations: tuple  # s, one per trial
    sea: dict  # keyword arguments of data_io.sea_state.ship_motion_harmonics (a SeaState given as its two numbers)
    seed: int


#: s simulated before a crew member's trial is recorded (the person, upright at rest at first, settles)
WARM_UP = 10.0


def draw_crew(count: int, seed: int, ranges: CrewRanges = CrewRanges()) -> list[CrewMember]:
    """``count`` crew members drawn from ``ranges``, both error references alternating; reproducible from ``seed``."""
    crew = []
    for i in range(count):
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,)))
        reference = ("ship_vertical", "acceleration_vector")[i % 2]
        body = draw_subject(rng, f"crew{i + 1:02d}").body
        body = dataclasses.replace(body, mass=float(rng.uniform(*ranges.mass)))
        params = pendulum_parameters(body, 0.0)
        mgh = params.total_mass * params.gravity * params.upright_com_height()
        low = ranges.gain_factor[0] if reference == "acceleration_vector" else max(ranges.gain_factor[0],
                                                                                    ranges.ship_vertical_min_factor)
        factor = float(np.exp(rng.uniform(np.log(low), np.log(ranges.gain_factor[1]))))
        k1 = factor * mgh
        law = SensoryControllerParameters(roll_gain=k1, pitch_gain=k1 * float(rng.uniform(*ranges.pitch_to_roll_gain)),
                                          rate_factor=float(rng.uniform(*ranges.rate_factor)),
                                          error_reference=reference)
        person = Person(params=params, controller=law, neural_delay=float(rng.uniform(*ranges.neural_delay)),
                        motor_noise=float(rng.uniform(*ranges.motor_noise)))
        trials = int(rng.integers(ranges.trials[0], ranges.trials[1] + 1))
        directions = tuple(float(np.radians(rng.choice([0.0, 45.0, 90.0, 135.0, 180.0]))) for _ in range(trials))
        durations = tuple(float(rng.uniform(*ranges.duration)) for _ in range(trials))
        sea = dict(significant_wave_height=float(rng.uniform(*ranges.significant_wave_height)),
                   peak_period=float(rng.uniform(*ranges.peak_period)), speed=float(rng.uniform(2.0, 5.0)),
                   heading=float(rng.uniform(*ranges.wave_heading)), seed=int(rng.integers(0, 2**31 - 1)),
                   deck_point=tuple(float(rng.uniform(*r)) for r in ranges.deck_point))
        crew.append(CrewMember(name=f"crew{i + 1:02d}", person=person, directions=directions, durations=durations,
                               sea=sea, seed=int(rng.integers(0, 2**31 - 1))))
    return crew


def sea_ship_motion(sea: dict, duration: float, *, start: float = 0.0, rate: float = SIMULATION_RATE,
                    number_of_frequencies: int = 512) -> ShipMotion:
    """The ship's motion of a crew member's sea (:attr:`CrewMember.sea`) from ``start`` for ``duration`` s."""
    harmonics = ship_motion_harmonics(SeaState(significant_wave_height=sea["significant_wave_height"],
                                               peak_period=sea["peak_period"]), SmallShipParticulars(),
                                      speed=sea["speed"], heading=sea["heading"], seed=sea["seed"],
                                      number_of_frequencies=number_of_frequencies,
                                      deck_point=np.asarray(sea["deck_point"], float))
    t = start + np.arange(int(np.ceil(duration * rate)) + int(rate)) / rate
    motion = harmonics.evaluate(t)
    return dataclasses.replace(motion, time=motion.time - start)


#: most attempts :func:`crew_responses` makes after falls
ATTEMPTS = 4
#: k1 / (m g h) below which a fall raises the gains by a quarter (as the generator does); above it the delay is cut
RAISE_BELOW = 3.0


def crew_responses(member: CrewMember, *, model: MeasurementModel = MeasurementModel()
                   ) -> tuple[CrewMember, list[TrialResponse]]:
    """Every trial of ``member`` simulated (warm-up first) and seen through ``model``: (member, responses).

    Successive trials are on successive stretches of the member's sea (a gap of
    a minute between them). A person who falls in a trial is drawn again, up
    to :data:`ATTEMPTS` times: a soft one (k1 below :data:`RAISE_BELOW` m g h)
    with gains raised 25 % (``diagrams.studies.synthetic`` does the same), a
    stiff one with 0.6 times the delay; the member returned is the one who
    stood (the truth). Raises ``ParameterError`` when none did.
    """
    for attempt in range(ATTEMPTS):
        rng = np.random.default_rng(np.random.SeedSequence(member.seed, spawn_key=(attempt,)))
        out, start = [], 0.0
        for k, (direction, duration) in enumerate(zip(member.directions, member.durations)):
            ship = sea_ship_motion(member.sea, WARM_UP + duration, start=start)
            person = dataclasses.replace(member.person, params=member.person.params.with_direction(direction))
            result = simulate_person(person, ship, rng=rng, duration=WARM_UP + duration)
            if result.fell:
                break
            out.append(measured_response(result, model=model, rng=rng, name=f"{member.name} trial{k + 1:02d}",
                                         start=WARM_UP))
            start += WARM_UP + duration + 60.0
        if len(out) == len(member.directions):
            return member, out
        c, p = member.person.controller, member.person.params
        if c.roll_gain < RAISE_BELOW * p.total_mass * p.gravity * p.upright_com_height():
            person = dataclasses.replace(member.person, controller=c.replace(roll_gain=1.25 * c.roll_gain,
                                                                             pitch_gain=1.25 * c.pitch_gain))
        else:  # a stiff delayed loop falls by oscillation: more gain would not help, less delay does
            person = dataclasses.replace(member.person, neural_delay=0.6 * member.person.neural_delay)
        member = dataclasses.replace(member, person=person)
    raise ParameterError(f"{member.name} fell in every one of {ATTEMPTS} attempts", name="member",
                         expected="a person who stands on their sea")
