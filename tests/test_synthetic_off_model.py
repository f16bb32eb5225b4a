"""Persons who balance unlike the model (diagrams.studies.synthetic.balance): they run, and they differ as stated."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from data_io.filtering import central_difference
from data_io.ship_motion import load_sample_ship_motion
from data_io.synthetic.subjects import draw_subject
from diagrams.studies.synthetic.balance import OffModelController, controller_for, motor_noise
from diagrams.studies.synthetic.subjects import pendulum_parameters

DURATION = 20.0  # s
RATE = 100.0  # Hz: the controller's update rate is the output rate


@pytest.fixture(scope="module")
def trials():
    from diagrams.sea_trial import simulate_trial

    person = draw_subject(np.random.default_rng(7), "off", kind="off_model")
    params = pendulum_parameters(person.body, np.pi / 2)
    ship = load_sample_ship_motion()
    ship_vector = ship.as_vector_array()
    noise = motor_noise(person.balance, int(DURATION * RATE) + 2, RATE, np.random.default_rng(1))
    initial = np.concatenate([np.zeros(2 * params.num_free), ship_vector[0]])
    controller = OffModelController(params, person.balance, noise, initial, update_period=1.0 / RATE)
    off = simulate_trial(ship, params, controller, duration=DURATION, output_rate=RATE)
    on = simulate_trial(ship, params, controller_for(person.balance), duration=DURATION, output_rate=RATE)
    return person, params, controller, noise, off, on


def test_the_off_model_person_stands_through_the_trial(trials):
    person, _, _, _, off, _ = trials
    assert person.balance.kind == "off_model" and 0.10 <= person.balance.neural_delay <= 0.15
    assert not off.fell and off.time[-1] == pytest.approx(DURATION)
    assert np.abs(off.com_angles).max() < np.radians(15.0)


def test_its_logged_moments_are_what_it_applied(trials):
    """The plant's accelerations from the logged moments match the logged speeds' derivative (first-order hold)."""
    _, _, _, _, off, _ = trials
    derivative = central_difference(off.velocities, 1.0 / RATE)
    steady = slice(int(2 * RATE), -5)  # after the start's transient from upright at rest
    error = np.abs(derivative - off.accelerations)[steady]
    assert np.median(error) < 0.05 * np.sqrt(np.mean(off.accelerations[steady] ** 2))


def test_the_ankle_acts_on_the_state_of_a_neural_delay_ago_plus_noise_and_intrinsic_damping(trials):
    """tau_i = A K(x_{i-d}) + (I - A) K(x_i) + n_{i-1} - C w_rel(x_i), with d = round(tau / h)."""
    person, params, controller, noise, off, _ = trials
    from diagrams.systems.controllers import SensoryController

    law = SensoryController(params, controller_for(person.balance))
    d = int(round(person.balance.neural_delay * RATE))
    states = np.concatenate([off.positions, off.velocities], axis=1)
    late = law.evaluate_batch(states[:-d], off.ship_motion[:-d])[:, :12]
    now = law.evaluate_batch(states, off.ship_motion)[:, :12]
    applied = off.control_moments
    ankle = slice(0, 2)
    assert np.abs(applied - controller.evaluate_batch(states, off.ship_motion)).max() < 1e-9  # what was logged
    rest = applied[d:, ankle] - late[:, ankle] - noise[d - 1:len(applied) - 1, ankle]
    damping = -person.balance.intrinsic_damping * off.velocities[d:, :2] * np.array([[1.0, 1.0]])
    assert np.abs(rest - damping).max() < 0.05 * np.abs(late[:, ankle]).max()  # the ankle's E(theta) is ~ I
    undelayed_rest = applied[:, 4] - now[:, 4] - noise[np.clip(np.arange(len(applied)) - 1, 0, None), 4]
    assert np.abs(undelayed_rest - (-0.88 * person.balance.intrinsic_damping * off.velocities[:, 2])).max() < 1e-6


def test_it_differs_from_the_model_with_the_same_gains(trials):
    """Same body, gains, ship: the delayed, noisy person sways otherwise; its ankle moment lags the model's law."""
    person, params, _, _, off, on = trials
    difference = np.sqrt(np.mean((off.com_angles - on.com_angles) ** 2, axis=0))
    assert np.all(difference > 0.1 * np.sqrt(np.mean(on.com_angles**2, axis=0)))
    from diagrams.systems.controllers import SensoryController

    law = SensoryController(params, controller_for(person.balance))
    states = np.concatenate([off.positions, off.velocities], axis=1)
    K = law.evaluate_batch(states, off.ship_motion)[:, 1]  # the model's ankle pitch moment, now
    applied = off.control_moments[:, 1] + person.balance.intrinsic_damping * off.velocities[:, 1]
    lags = np.arange(0, 30)
    r = [np.corrcoef(applied[lag:], K[:len(K) - lag])[0, 1] for lag in lags]
    best = lags[int(np.argmax(r))]
    assert abs(best - person.balance.neural_delay * RATE) <= 3  # the delay, give or take the noise's colour


def test_without_delay_noise_and_damping_the_off_model_controller_is_the_model_sampled():
    from diagrams.sea_trial import simulate_trial

    person = draw_subject(np.random.default_rng(7), "off", kind="off_model")
    plain = dataclasses.replace(person.balance, neural_delay=0.0, motor_noise=0.0, intrinsic_damping=0.0)
    params = pendulum_parameters(person.body, 0.0)
    ship = load_sample_ship_motion()
    initial = np.concatenate([np.zeros(2 * params.num_free), ship.as_vector_array()[0]])
    sampled = simulate_trial(ship, params, OffModelController(params, plain, np.zeros((600, 12)), initial),
                             duration=5.0, output_rate=RATE)
    model = simulate_trial(ship, params, controller_for(plain), duration=5.0, output_rate=RATE)
    # the hold adds one update period (10 ms) to the ankle's loop: the motion is all but the model's
    assert np.sqrt(np.mean((sampled.positions - model.positions) ** 2)) < 0.05 * np.sqrt(np.mean(model.positions**2))
