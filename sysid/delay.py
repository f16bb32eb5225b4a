"""The ankle loop's neural delay by output error: the person simulated with a delayed law on the recorded ship.

:func:`sysid.identification.identify_gains` estimates the delay from the
equation error (the regressors delayed, a misfit scan and an
instrumental-variables Gauss-Newton step). That estimate has two weaknesses,
each measured on a virtual crew (``benchmarks/identification_coverage.py``,
benchmarks/RESULTS.md):

- its information is the moment's: the ankle moment of inverse dynamics
  holds the link angles' second differences, so the motion capture's jitter,
  small on the angles, is large on the moment; for an acceleration-vector
  person, whose law acts on the small error ``e = theta - phi``, the
  instrumental-variables fit is consistent but scatters (a person with a
  50 ms delay came out at 0 ms, the gains 30 % low, on three minutes of
  trials with no motor noise);
- for a ship-vertical person, in the ship's narrow band, the delayed law
  ``k (P + rf D)(t - tau)`` is ``k (P + (rf - tau) D + (tau^2 / 2 - rf tau)
  D')`` to second order (``D`` the rate of ``P``): only ``rf - tau`` is
  determined to first order (the README's findings of issue 26), and the
  equation error's filters take out most of what is left.

Here the delay is fitted by output error instead: the subject's law
(gains, rate factor, error reference of the equation-error fit) with a
candidate delay ``tau`` on the ankle's moments is simulated on each trial's
recorded ship motion from its recorded state
(:func:`sysid.identification.prediction_inputs`), and the simulated CoM
angles, seen as the recording sees them (the simulated link CoMs through
Table 5.2's filters and the section 5.2 kinematics, as the motion capture's
went), are compared with the recorded ones frame by frame below
:data:`COMPARISON_CUTOFF` (the AHRS's processed ship motion, Table 3.1's
filters, is the ship's only there; the person answers the rest too), each
trial's mean removed, :data:`SETTLE` s at either end and about gaps left
out (the recorded state is not the history a delay line needs; the filters'
ends). The CoM angles are the motion
capture's positions themselves, not their second differences, so the
jitter that swamps the moment is a small part of them. The search:

1. a profile over :data:`PROFILE_DELAYS`: at each delay the equation-error
   gains and rate factor refitted at that delay (``identify_gains`` with one
   delay), simulated, the RMS CoM-angle error kept;
2. from each of its :data:`STARTS` best local minima (a delayed law's misfit
   has valleys with laws that fall between them), trust-region least
   squares over (log k1, log k2, rf, tau) together, the best end kept (scipy, forward differences, backward where a step
   falls; at most ``max_evaluations`` simulations: a count, not a time);
3. the covariance of the four from the Jacobian, with the residuals' own
   correlation by blocks of :data:`sysid.identification.BOOTSTRAP_BLOCK` s
   (a sandwich: ``(J'J)^-1 (sum_b J_b' r_b r_b' J_b) (J'J)^-1``, so that a
   residual that is the person's own motor-noise sway, correlated over seconds,
   counts as the few blocks it is); the delay's 95 % interval is ``tau +/- t se``, ``t`` Student's
   quantile on the blocks less four degrees of freedom (clipped to
   [0, max(PROFILE_DELAYS)]), and the delay is **determined** when that
   interval is narrower than +/- :data:`DETERMINED_HALF_WIDTH` and lies off
   the search's bounds. Where it is not (the ship-vertical ridge: tau and rf
   trade one for the other), :attr:`DelayFit.warnings` says so.

The delayed person is :func:`simulate_delayed`, the package's kernels
(``diagrams.systems.kane_kernel``, ``controller_kernels``, the ship motion's
spline of ``closed_loop_kernel``) in a compiled loop: the ankle's moments
of the sensory law (eq. 5.27) evaluated every ``update_period`` on the
sampled state and ship motion and applied ``tau`` later, linearly
interpolated between samples (a first-order hold, as the synthetic
generator's ``diagrams.studies.synthetic.balance.OffModelController``
applies its delay, which it reproduces for a delay that is a whole number of
periods: ``tests/test_delay.py``); the knee, hip and neck moments are
undelayed. Classical fourth-order Runge-Kutta with ``substeps`` steps per
period, so every step lies inside one hold's linear piece.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Sequence

import numba
import numpy as np
from scipy import stats
from scipy.optimize import least_squares

from data_io.errors import ParameterError
from data_io.filtering import SHIP_IMU_CUTOFFS, lowpass
from data_io.ship_motion import ShipMotion
from diagrams.parameters import PendulumParameters
from diagrams.sea_trial import make_ship_motion_source
from diagrams.systems import closed_loop_kernel as clk
from diagrams.systems import controller_kernels as ck
from diagrams.systems import kane_kernel as kk
from diagrams.systems.controllers import SensoryController, SensoryControllerParameters
from diagrams.systems.kane_plant import KaneModel
from diagrams.visualization import joint_angles, person_kinematics
from sysid.identification import (BOOTSTRAP_BLOCK, GainIdentification, TrialResponse, identify_gains,
                                  identify_mean_posture, prediction_inputs)
from sysid.inverse_kinematics import pendulum_kinematics
from sysid.posture import com_angles_from_deck_point

__all__ = ["DETERMINED_HALF_WIDTH", "DelayFit", "FLOOR", "PROFILE_DELAYS", "SETTLE", "UPDATE_PERIOD",
           "identify_delay", "simulate_delayed"]

#: s, the period the delayed law samples the state and ship motion at (the synthetic generator's 100 Hz)
UPDATE_PERIOD = 0.01
#: fewest integration steps per update period (classical RK4; more where the loop's stiffness needs them)
SUBSTEPS = 2
#: s, the delays of the output-error profile (step 1 of the module docstring)
PROFILE_DELAYS = np.round(np.arange(0.0, 0.2501, 0.025), 10)
#: the profile's local minima the least squares starts from, best first (step 2)
STARTS = 2
#: s, the 95 % half-width of the delay below which it is called determined (the issue's resolution, 20 ms)
DETERMINED_HALF_WIDTH = 0.02
#: s at either end of every trial, and about every invalid frame, left out of the residuals (the delay line
#: starts from the recorded state; the comparison's zero-phase filter spreads an end or a gap this far)
SETTLE = 5.0
#: Hz, the CoM angles are compared below it: three quarters of Table 3.1's lowest cutoff (0.4 Hz), where the
#: AHRS's processed ship motion is the ship's within 1 %; above, the person answers ship motion the processed
#: recording no longer holds (a head sea at speed: 0.11 deg of misfit at the true delay, a delay 45 ms long
#: fitting better, against 0.011 deg below it)
COMPARISON_CUTOFF = 0.75 * min(dataclasses.astuple(SHIP_IMU_CUTOFFS))
#: rad, the CoM-angle error RMS a law that fits is expected to leave (the motion capture's jitter seen on the
#: CoM angle, about 0.3 mm over 1 m, with the filters); a residual three times larger is said in the warnings
#: (the person sways by more than the law explains: motor noise, or a law that is not theirs)
FLOOR = 3e-4


@numba.njit(cache=True)
def _law(t, x, coefficients, knots, n, mass, com, qvec, gravity, R12, free, mode, translational, direction,
         cf, ci, work):
    """The sensory law's 12 moments at (t, x) into z[2n + 12:] of ``work``; False outside the ship motion."""
    z, index, kinematics, control_work, plant_work, buffer, vdot0, out = work
    m = 2 * n
    if not clk.spline_value(coefficients, knots, t, index, z, m):
        return False
    for i in range(m):
        z[i] = x[i]
    kk.state_kinematics(z, n, free, mode, kinematics)
    ck.sensory_control_into(z, n, mass, com, qvec, gravity, R12, direction, translational, cf[0:7], cf[7:14],
                            cf[14], cf[15], ci[1] == 1, False, kinematics, control_work, buffer)
    for i in range(12):
        z[m + 12 + i] = buffer[i]
    return True


@numba.njit(cache=True)
def _derivatives(t, x, coefficients, knots, n, mass, com, qvec, inertia, gravity, R12, free, mode, translational,
                 direction, cf, ci, delay, period, ankle, latest, work, xdot):
    """xdot at (t, x) with the ankle's moments ``ankle`` (K, 3), sampled every ``period`` up to sample
    ``latest``, applied ``delay`` s later (linear between samples; past the latest sample, towards the
    law's undelayed value at (t, x)); False outside the ship motion."""
    if not _law(t, x, coefficients, knots, n, mass, com, qvec, gravity, R12, free, mode, translational, direction,
                cf, ci, work):
        return False
    z = work[0]
    m = 2 * n
    s = (t - delay) / period  # the sample time the ankle's moment is of, in periods
    t_latest = latest * period
    if s <= 0.0:
        for a in range(3):
            z[m + 12 + a] = ankle[0, a]
    elif s <= latest:
        i = min(int(np.floor(s)), latest - 1) if latest > 0 else 0
        f = s - i
        for a in range(3):
            z[m + 12 + a] = ankle[i, a] + f * (ankle[i + 1, a] - ankle[i, a]) if latest > 0 else ankle[0, a]
    else:  # a delay shorter than the time since the latest sample: between it and the undelayed value now
        span = t - t_latest
        f = (t - delay - t_latest) / span if span > 0 else 1.0
        for a in range(3):
            z[m + 12 + a] = ankle[latest, a] + f * (z[m + 12 + a] - ankle[latest, a])
    clk.plant_rates_into(z, n, mass, com, qvec, inertia, gravity, R12, free, mode, translational, work, xdot)
    return True


@numba.njit(cache=True)
def _integrate(coefficients, knots, n, mass, com, qvec, inertia, gravity, R12, free, mode, translational,
               direction, cf, ci, x0, delay, period, substeps, num_samples, cos_fall, states):
    """RK4 of the delayed closed loop from t = 0; states (num_samples, 2n) at k ``period``. Returns the
    number of samples written (fewer than num_samples: a fall, a non-finite state or the motion's end)."""
    m = 2 * n
    ankle = np.empty((num_samples, 3))
    work = clk._workspace(n)
    x = x0.copy()
    slopes = np.empty((4, m))
    y = np.empty(m)
    h = period / substeps
    stage_time = (0.0, 0.5, 0.5, 1.0)
    stage_from = (0.0, 0.5, 0.5, 1.0)  # y = x + h stage_from[s] slopes[s - 1]
    for i in range(m):
        states[0, i] = x[i]
    if not _law(0.0, x, coefficients, knots, n, mass, com, qvec, gravity, R12, free, mode, translational,
                direction, cf, ci, work):
        return 0
    for a in range(3):
        ankle[0, a] = work[0][m + 12 + a]
    at = kk.com_position_at(n)
    for k in range(1, num_samples):
        for j in range(substeps):
            t = (k - 1) * period + j * h
            for stage in range(4):
                for i in range(m):
                    y[i] = x[i] + (h * stage_from[stage] * slopes[stage - 1, i] if stage > 0 else 0.0)
                if not _derivatives(t + stage_time[stage] * h, y, coefficients, knots, n, mass, com, qvec, inertia,
                                    gravity, R12, free, mode, translational, direction, cf, ci, delay, period, ankle,
                                    k - 1, work, slopes[stage]):
                    return k
            for i in range(m):
                x[i] += h / 6.0 * (slopes[0, i] + 2.0 * slopes[1, i] + 2.0 * slopes[2, i] + slopes[3, i])
                if not (abs(x[i]) < np.inf):
                    return k
        out = work[7]
        # the CoM's tilt from the ship's vertical at the last evaluation (k4's state, near x): the fall check
        norm = np.sqrt(out[at] ** 2 + out[at + 1] ** 2 + out[at + 2] ** 2)
        for i in range(m):
            states[k, i] = x[i]
        if not _law(k * period, x, coefficients, knots, n, mass, com, qvec, gravity, R12, free, mode,
                    translational, direction, cf, ci, work):
            return k + 1
        for a in range(3):
            ankle[k, a] = work[0][m + 12 + a]
        if cos_fall > -1.0 and out[at + 2] / norm < cos_fall:
            return k + 1
    return num_samples


def simulate_delayed(ship: ShipMotion, params: PendulumParameters, controller: SensoryControllerParameters,
                     delay: float, *, initial_state=None, duration: float | None = None,
                     update_period: float = UPDATE_PERIOD, substeps: int = SUBSTEPS,
                     fall_angle: float = np.radians(60.0)):
    """The person with ``controller``'s law, its ankle moments ``delay`` s late, on ``ship`` (module docstring).

    ship: a recorded ``ShipMotion`` starting at 0 s (the deck acceleration at the ankle, ship axes);
    delay: s, >= 0; initial_state: (2n,) (default upright at rest), the history before 0 s held at it;
    duration: s (default the motion's span but its last sample); update_period: s, the law's sampling
    and the output's; fall_angle: rad of the CoM from the ship's vertical that ends the run.

    Returns a result with ``time`` (K,) s, ``positions``, ``velocities`` (K, n), ``ship_motion`` (K, 12),
    ``com_position`` (K, 3, from the ankle in frame 2), ``com_angles`` (K, 2, eq. 5.23), ``params`` and
    ``fell`` (the run ended before ``duration``): what ``sysid.posture`` and
    ``sysid.identification.at_response_frames`` read of a ``TrialResult``.
    """
    if not isinstance(ship, ShipMotion) or ship.time[0] != 0.0:
        raise ParameterError("a recorded ShipMotion starting at 0 s", name="ship", expected="ShipMotion from t = 0")
    if not (np.isfinite(delay) and 0.0 <= delay <= 1.0):
        raise ParameterError(f"{delay!r}", name="delay", expected="a delay within [0, 1] s")
    if not (np.isfinite(update_period) and update_period > 0) or int(substeps) < 1:
        raise ParameterError(f"update_period {update_period!r}, substeps {substeps!r}", name="update_period",
                             expected="update_period > 0 s and substeps >= 1")
    duration = float(ship.time[-2]) if duration is None else float(duration)
    if not (0.0 < duration <= ship.time[-1]):
        raise ParameterError(f"{duration!r} s", name="duration", expected=f"within (0, {ship.time[-1]:g}] s")
    model = KaneModel(params, "acceleration")
    n = model.n
    x0 = np.zeros(2 * n) if initial_state is None else np.array(initial_state, float)
    if x0.shape != (2 * n,) or not np.all(np.isfinite(x0)):
        raise ParameterError(f"shape {x0.shape}", name="initial_state", expected=f"{2 * n} finite values")
    kind, cf, ci = SensoryController(params, controller).closed_loop_parameters()
    source = make_ship_motion_source(ship, params, "acceleration")
    knots, coefficients = source.spline_coefficients()
    args = (np.ascontiguousarray(coefficients, float), np.ascontiguousarray(knots, float), n, model.mass, model.com,
            model.qvec, model.inertia, params.gravity, model.R12, model.free, model.mode, model.translational,
            params.direction, np.asarray(cf, float), np.asarray(ci, np.int64))
    substeps = max(int(substeps), _stable_substeps(args, x0, update_period))
    num = int(np.floor(duration / update_period + 1e-9)) + 1
    states = np.full((num, 2 * n), np.nan)
    written = _integrate(*args, x0, float(delay), float(update_period), substeps, num, float(np.cos(fall_angle)),
                         states)
    states = states[:written]
    time = np.arange(written) * update_period
    ships = np.asarray(source.sample(time), float)
    tau, out, angles = np.empty((written, 12)), np.empty((written, model.num_outputs)), np.empty((written, 8))
    clk.evaluate_samples(np.ascontiguousarray(states), np.ascontiguousarray(ships), n, model.mass, model.com,
                         model.qvec, model.inertia, params.gravity, model.R12, model.free, model.mode,
                         model.translational, params.direction, kind, np.asarray(cf, float), np.asarray(ci, np.int64),
                         tau, out, angles)
    s = model.slices
    return SimpleNamespace(time=time, positions=states[:, :n], velocities=states[:, n:], ship_motion=ships,
                           com_position=out[:, s["com_position"]],
                           com_angles=angles[:, ck.person_angle_slices()["com_angles"]], params=params,
                           fell=written < num, substeps=substeps)


#: most simulations of all trials the output error's least squares makes (step 2 of the module docstring)
MAX_SIMULATIONS = 80
#: steps of the output error's Jacobian: log k1, log k2 (0.5 %), rate factor (s), delay (s)
JACOBIAN_STEPS = (0.005, 0.005, 0.002, 0.001)
#: RK4's reach on the negative real axis is 2.785 / h; the step is kept to this fraction of it
STABILITY_MARGIN = 0.5


def _stable_substeps(args, x0, period) -> int:
    """Steps per period that keep RK4 stable on the stiffest mode of the undelayed loop at ``x0``.

    The knee, hip and neck loops are stiff (the neck's rate feedback on the head's small inertia: eigenvalues
    of -10^3 s^-1 and more, growing with the gains); the ankle's delayed moments do not enter a step's
    stability. The Jacobian of the derivative at ``x0`` with the ankle's moments held, by central differences.
    """
    m = 2 * args[2]
    ankle = np.zeros((1, 3))
    work = clk._workspace(args[2])
    J = np.empty((m, m))
    plus, minus = np.empty(m), np.empty(m)
    for j in range(m):
        e = np.zeros(m)
        e[j] = 1e-6
        _derivatives(0.0, x0 + e, *args, 1e9, period, ankle, 0, work, plus)
        _derivatives(0.0, x0 - e, *args, 1e9, period, ankle, 0, work, minus)
        J[:, j] = (plus - minus) / 2e-6
    radius = float(np.max(np.abs(np.linalg.eigvals(J)))) if np.all(np.isfinite(J)) else np.inf
    if not np.isfinite(radius):
        raise ParameterError("the closed loop's Jacobian at the initial state is not finite", name="initial_state",
                             expected="a state the law and the plant can evaluate")
    return int(np.ceil(period * radius / (STABILITY_MARGIN * 2.785)))


class _Spent(Exception):
    """The output error's budget of simulations is spent (:func:`identify_delay`)."""


@dataclass(frozen=True)
class DelayFit:
    """:func:`identify_delay`'s result: the delay by output error, its interval and the law with it."""

    identification: GainIdentification  # the fit with the output error's gains, rate factor and delay
    delay: float  # s
    interval: tuple  # (low, high) s, 95 %
    determined: bool  # the interval narrower than +/- DETERMINED_HALF_WIDTH and off the search's bounds
    standard_errors: dict  # roll_gain, pitch_gain (N m/rad), rate_factor, delay (s)
    rms: float  # rad, the CoM-angle error RMS at the fit (each trial's mean removed)
    profile: tuple  # ((delay s, RMS rad), ...) of step 1 (inf: the law fell)
    simulations: int  # simulations run
    warnings: tuple = ()


def _inputs(responses, pivot):
    out = []
    for r in responses:
        ship, params, initial, rate = prediction_inputs(r, pivot=pivot)
        out.append((r, ship, params, initial))
    return out


def _seen(response: TrialResponse, result, pivot) -> tuple[np.ndarray, np.ndarray]:
    """(frames (K,), CoM angles (K, 2) rad): the simulated person as the recording sees them, at the response's
    frames from its first valid one to the simulation's end: the link CoMs of the simulated angles through
    Table 5.2's filters and the section 5.2 kinematics (:func:`sysid.inverse_kinematics.pendulum_kinematics`,
    what the motion capture's CoMs went through), then the CoM's roll and pitch seen from A
    (:func:`sysid.posture.com_angles_from_deck_point`)."""
    params = result.params
    first = int(np.flatnonzero(response.valid)[0])
    t = response.time[first:] - response.time[first]
    frames = first + np.flatnonzero(t <= result.time[-1] + 1e-9)
    t = response.time[frames] - response.time[first]
    q = np.column_stack([np.interp(t, result.time, column) for column in result.positions.T])
    coms = person_kinematics(params, joint_angles(params, q)).link_com_positions  # (K, 4, 3) P, from the ankle
    filtered = pendulum_kinematics(t, coms, params).positions
    ships = np.column_stack([np.interp(t, result.time, column) for column in result.ship_motion.T])
    com = person_kinematics(params, joint_angles(params, filtered)).com_position
    angles, _ = com_angles_from_deck_point(SimpleNamespace(com_position=com, params=params, ship_motion=ships), pivot)
    return frames, angles


def _residuals(inputs, law: SensoryControllerParameters, delay: float, pivot):
    """Simulated (as the recording sees them, :func:`_seen`) minus recorded CoM angles (rad; roll, pitch), both
    low-passed at :data:`COMPARISON_CUTOFF` (module docstring), each trial's mean removed, at every trial's valid
    frames more than SETTLE s from an invalid frame and from its simulated span's ends; concatenated (K, 2), with
    each frame's time (K,, s; trials 10^6 s apart); None when a simulation fell."""
    parts, times = [], []
    for response, ship, params, initial in inputs:
        result = simulate_delayed(ship, params, law, delay, initial_state=initial)
        if result.fell:
            return None
        frames, sim = _seen(response, result, pivot)
        t = response.time[frames] - response.time[frames[0]]
        rate = 1.0 / float(np.median(np.diff(t)))
        cut = np.full(2, COMPARISON_CUTOFF)
        d = lowpass(sim, rate, cut) - lowpass(response.com_angles[frames], rate, cut)
        margin = int(np.ceil(SETTLE * rate))
        invalid = np.convolve((~response.valid[frames]).astype(float), np.ones(2 * margin + 1), mode="same") > 0
        keep = ~invalid & (t >= SETTLE) & (t <= t[-1] - SETTLE)
        if not keep.any():
            raise ParameterError(f"{response.name}: no valid frame {SETTLE:g} s from the trial's ends and gaps",
                                 name="responses", expected=f"a trial of more than {2 * SETTLE:g} s of valid frames")
        parts.append(d[keep] - d[keep].mean(axis=0))
        times.append(t[keep] + 1e6 * len(times))
    return np.concatenate(parts), np.concatenate(times)


def identify_delay(responses: Sequence[TrialResponse], fit: GainIdentification, *, pivot=None,
                   delays=PROFILE_DELAYS, max_evaluations: int = MAX_SIMULATIONS) -> DelayFit:
    """The ankle loop's delay, with the gains and rate factor, by output error (module docstring).

    fit: the equation-error fit of ``responses`` (``identify_gains``; its error reference and distribution
    are kept); pivot: m, (forward, left) of the model's ankle from A (``sysid.identification.predict_response``),
    by default where the fit's law holds the recorded mean posture
    (``sysid.identification.identify_mean_posture`` from ``fit.pivot_offset``: the pivot regressor's own
    estimate scatters by centimetres under the motion capture's jitter, and a pivot 6 cm off moved a
    120 ms delay to 150 ms); delays: s, the profile's (step 1); max_evaluations: the least
    squares' most simulations of all trials (step 2, its Jacobians' included; a count, not a time: the best
    point simulated is kept when they are spent, and said so), the standard errors' Jacobian after them.
    """
    if not responses:
        raise ParameterError("no trials", name="responses", expected="at least one trial")
    delays = np.asarray(delays, float).reshape(-1)
    if delays.size == 0 or not np.all(np.isfinite(delays)) or np.any(delays < 0) or np.any(delays > 1.0):
        raise ParameterError(f"{delays!r}", name="delays", expected="one or more finite delays within [0, 1] s")
    base = fit.controller()
    if pivot is None:  # the posture's pivot: the statics of the law, which a delay does not change
        pivot = identify_mean_posture(responses, base, start=fit.pivot_offset)
    pivot = tuple(float(p) for p in pivot)
    inputs = _inputs(responses, pivot)
    distribution = base.distribution
    reference = fit.error_reference
    simulations = 0
    profile, starts = [], []
    for d in delays:
        at = identify_gains(responses, error_reference=reference, distribution=distribution, delays=[float(d)],
                            bootstrap=0)
        try:
            law = at.controller(distribution)
        except ValueError:  # ParameterError: a gain or rate factor no controller can have, at this delay
            law, out = None, None
        else:
            out = _residuals(inputs, law, float(d), pivot) if min(law.roll_gain, law.pitch_gain) > 0 else None
            simulations += 1
        rms = np.inf if out is None else float(np.sqrt(np.mean(out[0] ** 2)))
        profile.append((float(d), rms))
        starts.append(law)
    costs = np.array([p[1] for p in profile])
    if not np.any(np.isfinite(costs)):
        raise ParameterError("the fitted law fell in every simulation of the delay's profile", name="fit",
                             expected="a law that balances on the recorded ship motion at some delay")
    # the starts: the profile's local minima, best first (a delayed law's misfit has more than one valley, with
    # laws that fall between them)
    minima = [i for i in range(len(costs)) if np.isfinite(costs[i]) and
              (i == 0 or costs[i] <= costs[i - 1]) and (i == len(costs) - 1 or costs[i] <= costs[i + 1])]
    minima = sorted(minima, key=lambda i: costs[i])[:STARTS]
    low_d, high_d = float(delays.min()), float(delays.max())
    lower = np.array([-np.inf, -np.inf, 0.0, low_d])
    upper = np.array([np.inf, np.inf, 2.0, max(high_d, low_d + 1e-3)])
    cache = {}
    best_point = {"cost": np.inf, "x": None}
    budget = {"left": 0}

    def simulated(x):
        """The residuals (or None: a fall) at x = (log k1, log k2, rf, tau), each point simulated once; the
        least squares' budget of simulations spent, :class:`_Spent`."""
        nonlocal simulations
        key = tuple(np.round(x, 12))
        if key not in cache:
            if budget["left"] <= 0:
                raise _Spent
            budget["left"] -= 1
            simulations += 1
            if len(cache) > 16:
                cache.clear()
            law = base.replace(roll_gain=float(np.exp(x[0])), pitch_gain=float(np.exp(x[1])), rate_factor=float(x[2]))
            cache[key] = _residuals(inputs, law, float(x[3]), pivot)
            if cache[key] is not None:
                cost = float(np.sum(cache[key][0] ** 2))
                if cost < best_point["cost"]:
                    best_point.update(cost=cost, x=np.array(x, float))
        return cache[key]

    penalty = {"value": None}

    def residual(x):
        out = simulated(x)
        return penalty["value"] if out is None else out[0].ravel()

    def jacobian(x):
        """Forward differences, backward where the forward step falls or leaves the bounds (a law near its
        stability edge: a delayed stiff law a few per cent stiffer oscillates and falls); a column whose both
        steps fall is zero (that parameter is then not determined: its standard error is infinite)."""
        here = residual(x)
        J = np.zeros((here.size, 4))
        for i, h in enumerate(JACOBIAN_STEPS):
            for step in (h, -h):
                y = x.copy()
                y[i] += step
                if not (lower[i] <= y[i] <= upper[i]):
                    continue
                out = simulated(y)
                if out is not None:
                    J[:, i] = (out[0].ravel() - here) / step
                    break
        return J

    warnings_ = []
    for i in minima:
        start = starts[i]
        x0 = np.array([np.log(start.roll_gain), np.log(start.pitch_gain), max(start.rate_factor, 0.0), delays[i]])
        x0 = np.clip(x0, lower + 1e-4, upper - 1e-4)
        budget["left"] = int(max_evaluations) // len(minima)
        try:
            first = simulated(x0)
            if first is None:  # the profile's law, its delay nudged into the bounds, falls: no start here
                continue
            penalty["value"] = np.full(first[0].size, 10.0 * max(costs[i], FLOOR))
            least_squares(residual, x0, jac=jacobian, bounds=(lower, upper), x_scale=[0.05, 0.05, 0.02, 0.01],
                          max_nfev=max_evaluations)
        except _Spent:
            warnings_.append(f"the output error from {1e3 * delays[i]:.0f} ms spent its budget of simulations: the "
                             "best point simulated is kept")
    if best_point["x"] is None:
        raise ParameterError("the fitted law falls at every start of the output error", name="fit",
                             expected="a law that balances on the recorded ship motion")
    x = best_point["x"]
    law = base.replace(roll_gain=float(np.exp(x[0])), pitch_gain=float(np.exp(x[1])), rate_factor=float(x[2]))
    budget["left"] = 4 * len(JACOBIAN_STEPS)  # the standard errors' Jacobian at the point kept
    out = simulated(x)
    warnings = warnings_
    r, t = out
    rms = float(np.sqrt(np.mean(r ** 2)))
    J = jacobian(x).reshape(r.shape[0], 2, 4)  # residual (K, 2) per parameter
    # the sandwich with blocks of BOOTSTRAP_BLOCK s: the residuals are correlated over a wave period
    block = np.floor((t - t.min()) / BOOTSTRAP_BLOCK).astype(np.int64)
    Jf = J.reshape(-1, 4)
    held = np.all(Jf != 0.0, axis=0)  # a zero column: both its steps fell
    se = np.full(4, np.inf)
    if held.any():
        bread = np.linalg.pinv(Jf[:, held].T @ Jf[:, held])
        meat = np.zeros((held.sum(), held.sum()))
        for b in np.unique(block):
            m = block == b
            g = np.einsum("kai,ka->i", J[m][:, :, held], r[m])
            meat += np.outer(g, g)
        se[held] = np.sqrt(np.maximum(np.diag(bread @ meat @ bread), 0.0))
    tau = float(x[3])
    # Student's quantile on the blocks' degrees of freedom (a trial of a minute is a dozen blocks)
    half = stats.t.ppf(0.975, max(len(np.unique(block)) - 4, 1)) * se[3]
    interval = (float(max(tau - half, low_d)), float(min(tau + half, high_d)))
    on_bound = tau <= low_d + 0.005 or tau >= high_d - 0.005
    determined = bool(half <= DETERMINED_HALF_WIDTH and not on_bound)
    if not determined:
        why = (f"its 95 % interval is +/-{1e3 * half:.0f} ms" if half > DETERMINED_HALF_WIDTH else
               f"it lies on the search's bound ({1e3 * tau:.0f} ms)")
        ridge = (" (a ship-vertical law's delay and rate factor trade one for the other in the ship's band: "
                 "k (P + rf D)(t - tau) ~ k (P + (rf - tau) D))" if reference == "ship_vertical" else "")
        warnings.append(f"the delay is not determined by these trials: {why}{ridge}")
    if not held.all():
        warnings.append("a law a step stiffer or softer than the fit falls either way: the fit is at its stability "
                        "edge and the parameters whose steps fell are not determined")
    if rms > 3 * FLOOR:
        warnings.append(f"the delayed law leaves {np.degrees(rms):.3f} deg RMS of the CoM angles unexplained, "
                        f"{rms / FLOOR:.1f} times the motion capture's noise on them (motor noise, or a law that "
                        "is not the person's)")
    k1, k2, rf = law.roll_gain, law.pitch_gain, law.rate_factor
    identification = dataclasses.replace(fit, roll_gain=k1, pitch_gain=k2, roll_rate_factor=rf, pitch_rate_factor=rf,
                                         delay=tau, intervals={}, delay_interval=interval, delay_determined=determined)
    return DelayFit(identification=identification, delay=tau, interval=interval, determined=determined,
                    standard_errors={"roll_gain": float(k1 * se[0]), "pitch_gain": float(k2 * se[1]),
                                     "rate_factor": float(se[2]), "delay": float(se[3])},
                    rms=rms, profile=tuple(profile), simulations=simulations, warnings=tuple(warnings))
