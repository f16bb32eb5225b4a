"""How a virtual person balances: the package's sensory controller, or a person unlike the model.

For the thesis' controller ("Prediction of Human Postural Response in
Shipboard Environments using Multibody Dynamics and Sensory-based Control",
section 5.5) :func:`controller_for` returns the subject's
``diagrams.systems.controllers.SensoryControllerParameters``: roll and pitch
gains k1, k2, the rate factor and the error reference of eq. 5.27, the
distribution h of eq. 5.22 (as corrected, ankle 1).

A person whose balance the model does not describe (``Balance.kind ==
"off_model"``) is :func:`OffModelController`, three departures from eq. 5.27
that physiology suggests, so that identification and prediction can be
tested away from their own assumptions:

- a neural delay ``tau`` on the balance loop: the ankle's moments (the
  CoM feedback of eq. 5.27) act on the state and ship motion of ``tau``
  earlier, sampled every ``update_period`` and interpolated linearly between
  samples (a first-order hold, continuous, so that the error-controlled
  integrator is not stopped by a jump every update); the knee, hip and neck
  moments stay undelayed (their stiff inter-segment loops, at 15-25 rad/s,
  stand no delay of 100 ms: the person would fold within a second);
- motor noise: white noise low-passed at ``motor_noise_bandwidth`` (the
  package's zero-phase filter), ``motor_noise`` N m RMS at the ankle and
  ``h_j`` times that at the knee, hip and neck, sampled and held like the
  ankle's moments;
- a different damping law: an undelayed intrinsic (muscle) damping
  ``-c_j w_rel,j`` on each joint's angular velocity relative to its parent,
  in the child frame (``c_ankle = intrinsic_damping``, ``c_j = h_j c_ankle``),
  besides the rate feedback of the sensory law.

So the moments at a logged sample ``t_i = i h`` (from the trial's start) are::

    tau_i = A K(x_{i-d}, s_{i-d}) + (I - A) K(x_i, s_i) + n_{i-1} - C w_rel(x_i),     d = round(tau / h)

with ``K`` the subject's sensory law, ``A`` the selection of the ankle's
moments, ``x``, ``s`` the state and ship motion (``x_{i-d}`` the first
sample while ``i < d``), ``n`` the noise (the update before the sample: the
hold's value there) and ``C`` the intrinsic damping.
:meth:`evaluate_batch` gives the same from logged samples, which is how
``diagrams.sea_trial.simulate_trial`` post-processes a trial (its output
rate must be ``1 / update_period``).

Drake (``diagrams.systems``) is imported when a controller is first built,
so that importing this module stays light; the generator
(:mod:`diagrams.studies.synthetic.sea_trial`) calls it. The subject's
:class:`~data_io.synthetic.subjects.Balance` is data, in ``data_io``.
"""

from __future__ import annotations

import functools

import numba
import numpy as np

from data_io.kinematics import matrix_vector_entries, rate_matrix_entries
from data_io.synthetic.noise import band_limited_noise
from data_io.synthetic.subjects import Balance

__all__ = ["DISTRIBUTION", "OffModelController", "controller_for", "motor_noise"]

DISTRIBUTION = (1.0, 0.88, 0.8, 0.1)  # h of eq. 5.22 as corrected (ankle 1): SensoryControllerParameters' default
_CONTROLLED_SLOTS = (0, 1, 4, 6, 7, 9, 10)  # ankle roll, pitch; knee pitch; hip roll, pitch; neck roll, pitch
_ANKLE = np.array([1.0, 1.0, 1.0] + [0.0] * 9)  # A: the ankle's three moments (child frame of the shank)


def controller_for(balance: Balance):
    """The subject's ``SensoryControllerParameters`` (the law K of both kinds)."""
    from diagrams.systems.controllers import SensoryControllerParameters  # Drake only where it simulates

    return SensoryControllerParameters(roll_gain=balance.roll_gain, pitch_gain=balance.pitch_gain,
                                       distribution=DISTRIBUTION, rate_factor=balance.rate_factor,
                                       error_reference=balance.error_reference)


def motor_noise(balance: Balance, samples: int, rate: float, rng: np.random.Generator) -> np.ndarray:
    """(samples, 12) N m: the off-model motor noise at ``rate`` Hz (module docstring), zero on locked axes."""
    noise = np.zeros((samples, 12))
    if balance.motor_noise <= 0:
        return noise
    band = band_limited_noise(rng, (samples, len(_CONTROLLED_SLOTS)), rate, balance.motor_noise_bandwidth, 1.0)
    joint = (0, 0, 1, 2, 2, 3, 3)
    for column, slot in enumerate(_CONTROLLED_SLOTS):
        noise[:, slot] = balance.motor_noise * DISTRIBUTION[joint[column]] * band[:, column]
    return noise


@numba.njit(cache=True)
def _intrinsic_kernel(x, n, free_index, damping, out):
    """``-c_j w_rel,j`` (12, child frames) for one state x (2n) of a pattern whose joints are partly locked.

    Every joint of the controlled pattern is partly locked, so its speeds are
    the Bryant rates of its free angles (``diagrams.systems.kane_plant``) and
    ``w_rel = E(theta) theta_dot`` (`data_io.kinematics`).
    """
    angles = np.zeros(12)
    rates = np.zeros(12)
    for i in range(n):
        angles[free_index[i]] = x[i]
        rates[free_index[i]] = x[n + i]
    for j in range(4):
        E = rate_matrix_entries(np.cos(angles[3 * j + 1]), np.sin(angles[3 * j + 1]),
                                np.cos(angles[3 * j + 2]), np.sin(angles[3 * j + 2]))
        w = matrix_vector_entries(E, rates[3 * j], rates[3 * j + 1], rates[3 * j + 2])
        for a in range(3):
            out[3 * j + a] = -damping[j] * w[a]
    return out


def _intrinsic_moments(states: np.ndarray, n: int, free_index: np.ndarray, damping: np.ndarray) -> np.ndarray:
    """(N, 12) the intrinsic damping moments of states (N, 2n) (:func:`_intrinsic_kernel`)."""
    states = np.atleast_2d(np.asarray(states, dtype=float))
    out = np.empty((states.shape[0], 12))
    for i in range(states.shape[0]):
        _intrinsic_kernel(states[i], n, free_index, damping, out[i])
    return out


@functools.cache
def _controller_class():
    """The LeafSystem class (built on first use: Drake is imported here)."""
    from pydrake.systems.framework import BasicVector, LeafSystem

    from diagrams.systems.controllers import SensoryController
    from diagrams.systems.kane_plant import CONTROL_SIZE, SHIP_MOTION_SIZE

    class OffModelControllerSystem(LeafSystem):
        """Delayed sensory law + motor noise + intrinsic damping (module docstring).

        .. pydrake_system::

            name: OffModelController
            input_ports:
            - state
            - ship_motion
            output_ports:
            - control_moments

        A plain ``LeafSystem`` (not a TemplateSystem): a delayed, noisy
        person is simulated, never linearized. Discrete state: the time of
        the last update, the last two updates' moments ``y`` (12 each: the
        delayed ankle moments plus the noise) and the delay line, the last
        ``d`` samples of ``[state, ship_motion]``.
        """

        def __init__(self, params, balance: Balance, noise: np.ndarray, initial_input: np.ndarray,
                     update_period: float, law=None):
            super().__init__()
            self.params, self.balance, self.noise = params, balance, np.asarray(noise, float)
            self.initial_input = np.asarray(initial_input, float)
            self.update_period = float(update_period)
            self.law_parameters = controller_for(balance) if law is None else law
            self.law = SensoryController(params, self.law_parameters)
            self.n = params.num_free
            self.free_index = np.flatnonzero(params.free).astype(np.int64)
            # the hold adds one period: the delay line holds d = tau / h - 1 samples
            self.delay_samples = max(int(round(balance.neural_delay / self.update_period)) - 1, 0)
            self.damping = balance.intrinsic_damping * np.array(DISTRIBUTION)
            self._intrinsic = np.empty(CONTROL_SIZE)
            self._z = np.empty(2 * self.n + SHIP_MOTION_SIZE)
            width = 2 * self.n + SHIP_MOTION_SIZE
            if self.initial_input.shape != (width,):
                raise ValueError(f"initial_input must be [state, ship_motion] of {width} values")
            self._width = width
            first = _ANKLE * self.law.moments(self.initial_input) + self.noise[0]
            buffer = np.tile(self.initial_input, max(self.delay_samples, 1))
            self._state_port = self.DeclareVectorInputPort("state", 2 * self.n)
            self._ship_port = self.DeclareVectorInputPort("ship_motion", SHIP_MOTION_SIZE)
            # discrete state: [time of the last update, previous y, current y, delay line]
            self.DeclareDiscreteState(BasicVector(np.concatenate([[0.0], first, first, buffer])))
            self.DeclarePeriodicDiscreteUpdateEvent(self.update_period, 0.0, self._update)
            self.DeclareVectorOutputPort("control_moments", CONTROL_SIZE, self._output)

        def copy(self):
            """A new, identical controller (a System belongs to one Diagram only)."""
            return type(self)(self.params, self.balance, self.noise, self.initial_input, self.update_period,
                              self.law_parameters)

        def _update(self, context, discrete_state):
            z = np.concatenate([self._state_port.Eval(context), self._ship_port.Eval(context)])
            old = context.get_discrete_state_vector().CopyToVector()
            current = old[1 + CONTROL_SIZE:1 + 2 * CONTROL_SIZE]
            buffer = old[1 + 2 * CONTROL_SIZE:].reshape(-1, self._width)
            t = context.get_time()
            k = int(round(t / self.update_period))
            if self.delay_samples == 0:
                delayed = z
            else:
                delayed = buffer[0]
                buffer = np.vstack([buffer[1:], z])
            new = _ANKLE * self.law.moments(delayed) + self.noise[min(k, len(self.noise) - 1)]
            discrete_state.get_mutable_vector().SetFromVector(np.concatenate([[t], current, new, buffer.ravel()]))

        def _output(self, context, output):
            held = context.get_discrete_state_vector().CopyToVector()
            fraction = (context.get_time() - held[0]) / self.update_period
            previous, current = held[1:1 + CONTROL_SIZE], held[1 + CONTROL_SIZE:1 + 2 * CONTROL_SIZE]
            z = self._z
            z[:2 * self.n] = self._state_port.Eval(context)
            z[2 * self.n:] = self._ship_port.Eval(context)
            undelayed = (1.0 - _ANKLE) * self.law.moments(z)
            _intrinsic_kernel(z, self.n, self.free_index, self.damping, self._intrinsic)
            output.SetFromVector(previous + fraction * (current - previous) + undelayed + self._intrinsic)

        def evaluate_batch(self, states, ships) -> np.ndarray:
            """(N, 12) the moments at logged samples ``i h`` from the start (module docstring)."""
            states, ships = np.asarray(states, float), np.asarray(ships, float)
            Z = np.concatenate([states, ships], axis=1)
            lag = self.delay_samples + 1  # at a sample the hold gives the previous update's value
            delayed = np.concatenate([np.tile(self.initial_input, (lag, 1)), Z])[:len(Z)]
            late = self.law.evaluate_batch(delayed[:, :2 * self.n], delayed[:, 2 * self.n:])[:, :CONTROL_SIZE]
            now = self.law.evaluate_batch(states, ships)[:, :CONTROL_SIZE]
            k = np.clip(np.arange(len(Z)) - 1, 0, len(self.noise) - 1)
            return (_ANKLE * late + (1.0 - _ANKLE) * now + self.noise[k]
                    + _intrinsic_moments(states, self.n, self.free_index, self.damping))

    return OffModelControllerSystem


def OffModelController(params, balance: Balance, noise: np.ndarray, initial_input: np.ndarray, *,
                       update_period: float = 0.01, law=None):
    """The off-model person's controller system (module docstring), for ``simulate_trial``.

    Args:
        params: The subject's ``PendulumParameters`` (controlled pattern).
        balance: Its :class:`~data_io.synthetic.subjects.Balance` (any kind:
            with no delay, noise or intrinsic damping this is the sensory law
            sampled and held every ``update_period``).
        noise: (K, 12) N m, :func:`motor_noise` at ``1 / update_period``, one
            row per update from the trial's start (the last row is reused beyond).
        initial_input: ``[state, ship_motion]`` at the start: what the delay
            line holds before the first ``tau``.
        update_period: s; the trial's output rate must be its inverse.
        law: the ``SensoryControllerParameters`` delayed (default :func:`controller_for` ``balance``:
            its gains and error reference; a law of its own carries what a Balance has not, such as a
            sensory weight).
    """
    return _controller_class()(params, balance, noise, initial_input, update_period, law)
