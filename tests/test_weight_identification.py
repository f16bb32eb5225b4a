"""identify_gains fits the acceleration vector's weight w of e = theta - w phi with the gains
(sysid.identification, error reference "weighted"): on-model persons with w drawn in [0, 1], random
bodies, gains and seas, seen through the measurement chain (sysid.coverage)."""

from __future__ import annotations

import numpy as np
import pytest

from data_io.synthetic.subjects import draw_subject
from diagrams.studies.synthetic.subjects import pendulum_parameters
from diagrams.systems.controllers import SensoryControllerParameters
from sysid.coverage import Person, measured_response, sea_ship_motion, simulate_person
from sysid.identification import identify_gains


def _draw(rng, *, weight=None, reference="ship_vertical", delay=0.0, noise=0.0):
    params = pendulum_parameters(draw_subject(np.random.default_rng(int(rng.integers(10_000))), "w").body, 0.0)
    mgh = params.total_mass * params.gravity * params.upright_com_height()
    factor = float(rng.uniform(1.8, 3.5))
    law = SensoryControllerParameters(roll_gain=factor * mgh, pitch_gain=factor * float(rng.uniform(0.9, 1.2)) * mgh,
                                      rate_factor=float(rng.uniform(0.1, 0.3)), error_reference=reference,
                                      sensory_weight=weight)
    sea = dict(significant_wave_height=float(rng.uniform(1.5, 3.0)), peak_period=float(rng.uniform(7.0, 11.0)),
               speed=float(rng.uniform(0.0, 5.0)), heading=float(rng.uniform(0.4, 2.7)),
               seed=int(rng.integers(1000)), deck_point=(float(rng.uniform(-5, 5)), float(rng.uniform(-2, 2)), 1.5))
    return Person(params=params, controller=law, neural_delay=delay, motor_noise=noise), sea, mgh


def _responses(person, sea, duration, seed):
    out = []
    for k, direction in enumerate((0.0, 90.0)):
        trial = Person(params=person.params.with_direction(np.radians(direction)), controller=person.controller,
                       neural_delay=person.neural_delay, motor_noise=person.motor_noise)
        ship = sea_ship_motion(sea, 10.0 + duration, start=150.0 * k)
        result = simulate_person(trial, ship, rng=np.random.default_rng(seed + k), duration=10.0 + duration)
        assert not result.fell
        out.append(measured_response(result, rng=np.random.default_rng(seed + 10 + k), start=10.0))
    return out


def test_the_weight_comes_back_with_the_gains_through_the_measurement_chain():
    """Undelayed persons, w drawn in [0, 1], two 60-s trials each (0 and 90 degrees) through the motion
    capture's and the AHRS's noise: the 95 % interval of w holds it (to 0.02), and where that interval is
    narrower than 0.2 (the sea drives e = theta - w phi above the chain's noise) w is within 0.05 and the
    gains within 12 %. Where it is wide the estimate is not the person's and the interval says so (a person
    whose w and k are one parameter, as for the sample's subject02: sysid.identification's docstring)."""
    rng = np.random.default_rng(2507)
    narrow = 0
    for i in range(3):
        weight = float(rng.uniform(0.0, 1.0))
        person, sea, _ = _draw(rng, weight=weight)
        fit = identify_gains(_responses(person, sea, 60.0, 40 + i), error_reference="weighted", delays=[0.0],
                             bootstrap=60)
        c = person.controller
        low, high = fit.intervals["sensory_weight"]
        assert low - 0.02 <= weight <= high + 0.02, (weight, fit.sensory_weight, fit.intervals["sensory_weight"])
        if high - low < 0.2:
            narrow += 1
            assert abs(fit.sensory_weight - weight) < 0.05, (weight, fit.sensory_weight, fit.axis_weights)
            assert abs(fit.roll_gain / c.roll_gain - 1) < 0.12 and abs(fit.pitch_gain / c.pitch_gain - 1) < 0.12
        law = fit.controller()
        assert law.sensory_weight == pytest.approx(np.clip(fit.sensory_weight, 0, 1))
        assert law.error_reference == ("acceleration_vector" if law.sensory_weight >= 0.5 else "ship_vertical")
    assert narrow >= 2


@pytest.mark.slow
def test_delayed_noisy_persons_of_any_weight_come_back_and_the_two_ends_stay_ends():
    """Persons with w drawn in [0, 1], an 80 ms delay and 1 N m of motor noise, two 90-s trials: the
    weighted fit's w within 0.08 wherever the data carry it (its interval narrower than 0.3; where the
    person stands near the deck's normal, w k ~ m g h, w and k are one parameter and the interval says
    so), and persons of the thesis' two references fitted with ``fit_weight`` keep w at their end (0.08)."""
    rng = np.random.default_rng(2502)
    carried = 0
    for i in range(4):
        weight = float(rng.uniform(0.0, 1.0))
        person, sea, mgh = _draw(rng, weight=weight, delay=0.08, noise=1.0)
        fit = identify_gains(_responses(person, sea, 90.0, 60 + i), error_reference="weighted", bootstrap=60)
        low, high = fit.intervals["sensory_weight"]
        if high - low < 0.3:
            carried += 1
            assert abs(fit.sensory_weight - weight) < 0.08, (weight, fit.sensory_weight, fit.intervals)
        else:  # the person stands near the deck normal: the lean factor (w k - m g h) / (k - m g h) near 0
            k = person.controller.roll_gain
            assert abs((weight * k - mgh) / (k - mgh)) < 0.3
    assert carried >= 3
    for reference, end in (("ship_vertical", 0.0), ("acceleration_vector", 1.0)):
        person, sea, _ = _draw(rng, reference=reference, delay=0.08, noise=1.0)
        fit = identify_gains(_responses(person, sea, 90.0, 80), fit_weight=True, bootstrap=0)
        assert set(fit.predictions) == {"ship_vertical", "acceleration_vector", "weighted"}
        assert abs(fit.controller().weight - end) < 0.08, (reference, fit.error_reference, fit.sensory_weight)

