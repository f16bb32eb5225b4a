"""The closed loop (ship motion, controller, matrix-Kane plant) integrated in compiled code.

`simulate_trial` runs a trial either through the Drake diagram and Simulator
(``engine="drake"``: the reference, any plant, source, controller and Drake
integrator) or through this module (``engine="compiled"``): the same three
kernels the Drake systems call (`kane_kernel.evaluate`, the controller
kernels of `controller_kernels`, the ship-motion source's not-a-knot cubic
spline), called from one numba loop instead of through three Python
LeafSystems, which is where a Drake trial spends most of its time.
Each derivative computes the state's rotations once for the controller and
the plant (`kane_kernel.state_kinematics`, then the kernels' ``*_into``
forms), into work arrays allocated once per run, and skips the plant's
reaction outputs (post-processing, `evaluate_samples`, computes them at the
logged samples).

Integration: the Bogacki-Shampine embedded Runge-Kutta 3(2) pair (FSAL: three
new evaluations per step), with error control of the same kind as Drake's
error-controlled integrators: the infinity norm of the embedded error
estimate of the state (angles in rad, speeds in rad/s, unweighted as in
Drake's default) against the target accuracy per step, step growth at most
5x and shrink at least 0.1x with a 0.9 safety factor, steps capped at
``max_step`` and landing on every output sample (as Drake's periodic logging
makes its steps land).  A step that cannot be made small enough
(``min_step``), a non-finite state, or more step attempts than the run's
budget (``max_steps``, `simulate_trial`'s count) ends the run as an integrator
failure, so no run hangs, and the same run ends the same way on any machine.
Fall detection: after each accepted step, the CoM angle from the ship's
vertical, as Drake's monitor does (`controller_kernels.com_tilt_cosine`),
here from the plant's CoM output of the step's last evaluation, which is at
the accepted state (FSAL).

`integrate_batch` integrates many independent trials in parallel threads
(numba ``prange``); each trial has its own ship-motion spline, person and
controller gains, and the same locking pattern and controller kind.
"""

from __future__ import annotations

import numba
import numpy as np

from diagrams.systems import controller_kernels as ck
from diagrams.systems import kane_kernel as kk

#: Controller kinds (the `controller` codes of the kernels below).
NO_CONTROLLER = 0
SENSORY = 1
PSM3D = 2
SPRING_DAMPER = 3
STATE_FEEDBACK = 4

#: Outcome codes.
FINISHED = 0
FELL = 1
INTEGRATOR_FAILURE = 2

_SENSORY_OUTPUTS = ck.SENSORY_OUTPUTS
_SAMPLE_BLOCK = 1024  # samples per block of `evaluate_samples`


@numba.njit(cache=True)
def spline_value(coefficients, knots, t, index, out, at):
    """The 12 ship-motion channels at t from piecewise-cubic coefficients (K-1, 12, 4), into out[at:at + 12].

    index: a one-element array holding the last interval used (the search
    starts there: integration moves forward).  Returns False outside the knots.
    """
    last = knots.shape[0] - 2
    if t < knots[0] or t > knots[last + 1]:
        # a sample time computed as t0 + k h may pass the last knot by rounding: that is the end
        slack = 1e-9 * max(1.0, abs(knots[last + 1]))
        if knots[last + 1] < t <= knots[last + 1] + slack:
            t = knots[last + 1]
        elif knots[0] - slack <= t < knots[0]:
            t = knots[0]
        else:
            return False
    i = index[0]
    if i > last:
        i = last
    while i < last and t >= knots[i + 1]:
        i += 1
    while i > 0 and t < knots[i]:
        i -= 1
    index[0] = i
    dt = t - knots[i]
    for c in range(12):
        out[at + c] = (((coefficients[i, c, 0] * dt + coefficients[i, c, 1]) * dt + coefficients[i, c, 2]) * dt
                       + coefficients[i, c, 3])
    return True


@numba.njit(cache=True, inline="always")
def _controller(kind, z, n, mass, com, qvec, gravity, R12, free, direction, translational, cf, ci, inertial,
                kinematics, control_work, buffer, tau_at):
    """The joint moments of the controller `kind` for z = [x, ship, ...] into z[tau_at:tau_at + 12] and
    buffer[0:12], from the state's rotations (`kane_kernel.state_kinematics`); the sensory law's angles
    in buffer[12:20] (those from the inertial vertical only if `inertial`).  Inlined into its callers,
    as the sensory law is into it (the calls' argument passing cost a tenth of a derivative)."""
    if kind == SENSORY:
        ck.sensory_control_into(z, n, mass, com, qvec, gravity, R12, direction, translational, cf[0:7], cf[7:14],
                                cf[14], cf[15], ci[1] == 1, inertial, kinematics, control_work, buffer)
    elif kind == PSM3D:
        ck.psm3d_control_into(z, n, mass, com, qvec, R12, cf[0:4], kinematics, control_work, buffer)
    elif kind == SPRING_DAMPER:
        ck.spring_damper_control_into(z, free, cf[0:12], cf[12:24], kinematics, buffer)
    elif kind == STATE_FEEDBACK:
        # tau = u0 - K (x - x0); cf = [u0 (12), x0 (2n), K (12 x 2n, row-major)]
        m = 2 * n
        for i in range(12):
            acc = cf[i]
            for j in range(m):
                acc -= cf[12 + m + i * m + j] * (z[j] - cf[12 + j])
            buffer[i] = acc
    else:
        for i in range(12):
            buffer[i] = 0.0
    for i in range(12):
        z[tau_at + i] = buffer[i]


@numba.njit(cache=True)
def _workspace(n):
    """The work arrays of one run, allocated once (`_derivatives` reads them):
    z = [x, ship, tau] as the plant reads it, the spline's last interval, the
    state's rotations, the controller's and the plant's work arrays, the
    sensory law's outputs, the plant's prescribed-vdot placeholder and outputs."""
    z = np.empty(2 * n + 24)
    return (z, np.zeros(1, np.int64), kk.kinematics_workspace(z), ck.workspace(z), kk.workspace(z, n),
            np.empty(_SENSORY_OUTPUTS), np.zeros(max(n, 1)), np.empty(kk.num_outputs(n)))


@numba.njit(cache=True)
def _derivatives(t, x, coefficients, knots, n, mass, com, qvec, inertia, gravity, R12, free, mode, translational,
                 direction, kind, cf, ci, work, xdot):
    """xdot of the closed loop at (t, x); False when t is outside the ship motion.

    The plant's outputs stay in work (`_workspace`): the fall monitor reads
    the CoM of the last evaluation.  The state's rotations are computed once
    for the controller and the plant.
    """
    z, index, kinematics, control_work, plant_work, buffer, vdot0, out = work
    m = 2 * n
    if not spline_value(coefficients, knots, t, index, z, m):
        return False
    for i in range(m):
        z[i] = x[i]
    kk.state_kinematics(z, n, free, mode, kinematics)
    _controller(kind, z, n, mass, com, qvec, gravity, R12, free, direction, translational, cf, ci, False,
                kinematics, control_work, buffer, m + 12)
    plant_rates_into(z, n, mass, com, qvec, inertia, gravity, R12, free, mode, translational, work, xdot)
    return True


@numba.njit(cache=True)
def plant_rates_into(z, n, mass, com, qvec, inertia, gravity, R12, free, mode, translational, work, xdot):
    """The plant's state derivative (2n) at ``z`` into ``xdot``; ``z`` = [x, ship, moments] as the plant
    reads it, the state's rotations already in ``work`` (`_workspace`), where the plant's outputs stay (the
    fall monitor reads the CoM of the last evaluation). Shared by the delayed loop of `sysid.delay`."""
    kinematics, plant_work, vdot0, out = work[2], work[4], work[6], work[7]
    kk.evaluate_into(z, n, mass, com, qvec, inertia, gravity, R12, free, mode, translational, 0, vdot0, kinematics,
                     plant_work, False, out)
    for i in range(2 * n):
        xdot[i] = out[i]


@numba.njit(cache=True)
def _com_tilt_cosine(work, n):
    """`controller_kernels.com_tilt_cosine` of the state of the last `_derivatives` call, from the
    plant's CoM output (the same quantity, frame 2, to rounding)."""
    out = work[7]
    at = kk.com_position_at(n)
    return out[at + 2] / np.sqrt(out[at] ** 2 + out[at + 1] ** 2 + out[at + 2] ** 2)


@numba.njit(cache=True)
def integrate(coefficients, knots, n, mass, com, qvec, inertia, gravity, R12, free, mode, translational,
              direction, kind, cf, ci, x0, t0, sample_interval, num_samples, accuracy, max_step, min_step,
              max_steps, cos_fall, states, x_end):
    """Integrate one trial from t0; states (num_samples, 2n) receives x at t0 + k sample_interval,
    x_end (2n) the state where the run ended.

    A run that would need more than ``max_steps`` step attempts (accepted or
    rejected: the wall-time budget), or a step shorter than ``min_step``
    that still misses the accuracy, ends as ``INTEGRATOR_FAILURE``.

    Returns (outcome, end time, number of samples written, steps taken).
    """
    m = 2 * n
    dt_ = np.float64
    x = x_end
    for i in range(m):
        x[i] = x0[i]
    k1 = np.empty(m, dt_)
    k2 = np.empty(m, dt_)
    k3 = np.empty(m, dt_)
    k4 = np.empty(m, dt_)
    y = np.empty(m, dt_)
    work = _workspace(n)
    for i in range(m):
        states[0, i] = x[i]
    written = 1
    steps = 0
    t = t0
    if not _derivatives(t, x, coefficients, knots, n, mass, com, qvec, inertia, gravity, R12, free, mode,
                        translational, direction, kind, cf, ci, work, k1):
        return INTEGRATOR_FAILURE, t, written, steps
    h = min(max_step, sample_interval)
    attempts = 0
    for s in range(1, num_samples):
        target = t0 + s * sample_interval
        while t < target:
            attempts += 1
            if attempts > max_steps:
                return INTEGRATOR_FAILURE, t, written, steps
            last = False
            if t + h >= target - 1e-12 * max(1.0, abs(target)):
                h_try = target - t
                last = True
            else:
                h_try = h
            for i in range(m):
                y[i] = x[i] + 0.5 * h_try * k1[i]
            ok = _derivatives(t + 0.5 * h_try, y, coefficients, knots, n, mass, com, qvec, inertia, gravity, R12,
                              free, mode, translational, direction, kind, cf, ci, work, k2)
            for i in range(m):
                y[i] = x[i] + 0.75 * h_try * k2[i]
            ok = ok and _derivatives(t + 0.75 * h_try, y, coefficients, knots, n, mass, com, qvec, inertia,
                                     gravity, R12, free, mode, translational, direction, kind, cf, ci, work, k3)
            for i in range(m):
                y[i] = x[i] + h_try * (2.0 / 9.0 * k1[i] + 1.0 / 3.0 * k2[i] + 4.0 / 9.0 * k3[i])
            t_new = target if last else t + h_try
            ok = ok and _derivatives(t_new, y, coefficients, knots, n, mass, com, qvec, inertia, gravity, R12,
                                     free, mode, translational, direction, kind, cf, ci, work, k4)
            err = 0.0
            finite = ok
            for i in range(m):
                e = abs(h_try * (-5.0 / 72.0 * k1[i] + 1.0 / 12.0 * k2[i] + 1.0 / 9.0 * k3[i] - 0.125 * k4[i]))
                if not (e < np.inf) or not (abs(y[i]) < np.inf):
                    finite = False
                elif e > err:
                    err = e
            if not finite:
                if h_try <= min_step:
                    return INTEGRATOR_FAILURE, t, written, steps
                h = max(min_step, 0.1 * h_try)
                continue
            if err > accuracy:
                if h_try <= min_step:  # cannot be made accurate: a stall, not a silent loss of accuracy
                    return INTEGRATOR_FAILURE, t, written, steps
                h = max(min_step, h_try * max(0.1, 0.9 * (accuracy / err) ** (1.0 / 3.0)))
                continue
            # accept
            steps += 1
            t = t_new
            for i in range(m):
                x[i] = y[i]
                k1[i] = k4[i]
            grow = 5.0 if err == 0.0 else min(5.0, max(0.1, 0.9 * (accuracy / err) ** (1.0 / 3.0)))
            if not last or grow < 1.0:
                h = min(max_step, h_try * grow)
            if cos_fall > -1.0 and _com_tilt_cosine(work, n) < cos_fall:  # x is k4's state
                if last:
                    for i in range(m):
                        states[written, i] = x[i]
                    written += 1
                return FELL, t, written, steps
        for i in range(m):
            states[written, i] = x[i]
        written += 1
    return FINISHED, t, written, steps


@numba.njit(cache=True, parallel=True)
def integrate_batch(coefficients, knots, n, mass, com, qvec, inertia, gravity, R12, free, mode, translational,
                    direction, kind, cf, ci, x0, t0, sample_interval, num_samples, accuracy, max_step, min_step,
                    max_steps, cos_fall, states, x_end, outcome, end_time, written, steps):
    """`integrate` for T trials in parallel threads.

    coefficients and knots are typed lists of each trial's spline (K-1, 12,
    4) and (K,) (no padded copies of the motions); the other per-trial arrays
    have a leading axis T: mass (T, 4), com, qvec (T, 4, 3), inertia (T, 4,
    3), gravity, direction, t0, sample_interval, accuracy, max_step, min_step,
    max_steps, cos_fall (T,), R12 (T, 3, 3), cf (T, :), ci (T, :), x0 (T, 2n),
    num_samples (T,), states (T, S, 2n), x_end (T, 2n).  n, free, mode,
    translational and kind are shared.

    Call it with numba's parallel chunk size 1 (`simulate_batch` does) so
    that threads take one trial at a time: a fall ends a trial early, so
    trials differ in length.
    """
    for j in numba.prange(x0.shape[0]):
        trial = np.int64(j)  # prange's index is unsigned; the typed lists take a signed one
        result = integrate(coefficients[trial], knots[trial], n, mass[j], com[j], qvec[j], inertia[j], gravity[j],
                           R12[j], free, mode, translational, direction[j], kind, cf[j], ci[j], x0[j], t0[j],
                           sample_interval[j], num_samples[j], accuracy[j], max_step[j], min_step[j], max_steps[j],
                           cos_fall[j], states[j], x_end[j])
        outcome[j] = result[0]
        end_time[j] = result[1]
        written[j] = result[2]
        steps[j] = result[3]


@numba.njit(cache=True, parallel=True)
def evaluate_samples(states, ships, n, mass, com, qvec, inertia, gravity, R12, free, mode, translational,
                     direction, kind, cf, ci, TAU, OUT, ANGLES):
    """Post-processing of N logged samples in parallel threads: the controller's moments TAU (N, 12),
    every plant kernel output OUT (N, num_outputs) and the person's angles ANGLES (N, 8,
    `controller_kernels.person_angles`).  states (N, 2n), ships (N, 12) as the plant reads them.

    The samples go in blocks of `_SAMPLE_BLOCK`, each with its own work arrays.
    """
    m = 2 * n
    N = states.shape[0]
    for block in numba.prange((N + _SAMPLE_BLOCK - 1) // _SAMPLE_BLOCK):
        work = _workspace(n)
        z, _, kinematics, control_work, plant_work, buffer, vdot0, _ = work
        for i in range(block * _SAMPLE_BLOCK, min(N, (block + 1) * _SAMPLE_BLOCK)):
            for k in range(m):
                z[k] = states[i, k]
            for k in range(12):
                z[m + k] = ships[i, k]
            kk.state_kinematics(z, n, free, mode, kinematics)
            _controller(kind, z, n, mass, com, qvec, gravity, R12, free, direction, translational, cf, ci, True,
                        kinematics, control_work, buffer, m + 12)
            if kind != SENSORY:  # the sensory law has written them
                ck.person_angles_into(z, n, mass, com, qvec, gravity, R12, direction, translational, True,
                                      kinematics, control_work, buffer, 12)
            for k in range(12):
                TAU[i, k] = buffer[k]
            for k in range(8):
                ANGLES[i, k] = buffer[12 + k]
            kk.evaluate_into(z, n, mass, com, qvec, inertia, gravity, R12, free, mode, translational, 0, vdot0,
                             kinematics, plant_work, True, OUT[i])
