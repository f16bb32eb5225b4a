"""sysid.delay: the ankle loop's delay by output error, and where the recordings do not determine it.

Persons are drawn with seeds the benchmark (benchmarks/identification_coverage.py: crew seed 260, its
noise-free delayed subjects seed 261) does not use.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from data_io.errors import ParameterError
from data_io.synthetic.subjects import draw_subject
from diagrams.sea_trial import simulate_trial
from diagrams.studies.synthetic.subjects import pendulum_parameters
from diagrams.systems.controllers import SensoryControllerParameters
from sysid.coverage import CrewRanges, Person, crew_responses, draw_crew, measured_response, sea_ship_motion, simulate_person
from sysid.delay import DETERMINED_HALF_WIDTH, UPDATE_PERIOD, identify_delay, simulate_delayed
from sysid.identification import identify_gains

SEA = dict(significant_wave_height=2.4, peak_period=8.5, speed=3.0, heading=np.radians(110.0), seed=17,
           deck_point=(3.0, 1.5, 1.8))


def _person(seed: int, reference: str, factor: float, delay: float = 0.0, noise: float = 0.0,
            rate_factor: float = 0.2) -> Person:
    params = pendulum_parameters(draw_subject(np.random.default_rng(seed), "t").body, 0.0)
    mgh = params.total_mass * params.gravity * params.upright_com_height()
    law = SensoryControllerParameters(roll_gain=factor * mgh, pitch_gain=1.05 * factor * mgh, rate_factor=rate_factor,
                                      error_reference=reference)
    return Person(params=params, controller=law, neural_delay=delay, motor_noise=noise)


def _effective(delay: float) -> float:
    """The generator's delay as it acts: a whole number of its 10 ms updates, at least one (its hold adds one)."""
    return max(round(delay / UPDATE_PERIOD), 1) * UPDATE_PERIOD


def test_the_delayed_simulation_is_the_generators_delayed_person():
    """The compiled delayed loop against the synthetic generator's delayed person on the Drake engine (an
    independent integration: Drake's error-controlled RK3 with a discrete delay line and a first-order
    hold): the CoM angles agree within 1e-3 deg over 20 s of a 2-degree sway; the same run with a delay
    10 ms longer differs by far more (the comparison sees the delay), and with no delay the loop is the
    compiled engine's undelayed one within 1e-5 deg."""
    person = _person(41, "acceleration_vector", 2.5, delay=0.08)
    ship = sea_ship_motion(SEA, 22.0)
    reference = simulate_person(person, ship, duration=20.0)
    same = simulate_delayed(ship, person.params, person.controller, 0.08, duration=20.0)
    later = simulate_delayed(ship, person.params, person.controller, 0.09, duration=20.0)
    assert not (reference.fell or same.fell or later.fell)
    assert np.allclose(same.time, reference.time)
    error = np.degrees(np.abs(same.com_angles - reference.com_angles).max())
    assert error < 1e-3, error
    assert np.degrees(np.abs(later.com_angles - reference.com_angles).max()) > 30 * error
    undelayed = simulate_trial(ship, person.params, person.controller, duration=10.0, output_rate=100.0)
    zero = simulate_delayed(ship, person.params, person.controller, 0.0, duration=10.0)
    assert np.degrees(np.abs(zero.com_angles - undelayed.com_angles).max()) < 1e-5


def test_an_acceleration_vector_person_the_equation_error_scatters_is_recovered_by_output_error():
    """An 80 ms acceleration-vector person without motor noise, one 45-s trial through the noisy measurement
    chain: the equation error's delay and pitch gain are far off (the motion capture's jitter scatters its
    moment, and the lagged ship is a weak instrument for this person's small error); the output error brings
    the gains within 10 % and the rate factor within 15 %, its delay's 95 % interval holds the truth, and it
    calls the delay determined only where it is within 20 ms (here not: a 45-s trial compared below 0.3 Hz
    leaves +/-58 ms, and a warning says so; the slow test across the range has longer trials)."""
    person = _person(43, "acceleration_vector", 2.5, delay=0.08)
    ship = sea_ship_motion(SEA, 55.0)
    result = simulate_person(person, ship, duration=55.0)
    response = measured_response(result, rng=np.random.default_rng(4), start=10.0)
    fit = identify_gains([response], error_reference="acceleration_vector", bootstrap=0)
    c = person.controller
    assert abs(fit.pitch_gain / c.pitch_gain - 1) > 0.10 and abs(fit.delay - 0.08) > 0.04  # what is fixed
    found = identify_delay([response], fit, delays=(0.0, 0.05, 0.1, 0.15), max_evaluations=40)
    truth = _effective(person.neural_delay)
    assert found.interval[0] <= truth <= found.interval[1], (found.delay, found.interval)
    g = found.identification
    assert abs(g.roll_gain / c.roll_gain - 1) < 0.10 and abs(g.pitch_gain / c.pitch_gain - 1) < 0.10
    assert abs(g.rate_factor / c.rate_factor - 1) < 0.15
    assert g.delay_determined == found.determined and g.delay_interval == found.interval and g.delay == found.delay
    if found.determined:
        assert abs(found.delay - truth) < DETERMINED_HALF_WIDTH
    else:
        assert found.interval[1] - found.interval[0] > 2 * DETERMINED_HALF_WIDTH - 1e-9 or found.delay < 0.005
        assert any("not determined" in w for w in found.warnings)


def test_bad_input_is_a_parameter_error():
    person = _person(44, "ship_vertical", 3.0)
    ship = sea_ship_motion(SEA, 5.0)
    with pytest.raises(ParameterError, match="delay"):
        simulate_delayed(ship, person.params, person.controller, -0.01)
    with pytest.raises(ParameterError, match="duration"):
        simulate_delayed(ship, person.params, person.controller, 0.05, duration=50.0)
    with pytest.raises(ParameterError, match="initial_state"):
        simulate_delayed(ship, person.params, person.controller, 0.05, initial_state=np.zeros(3))
    moved = dataclasses.replace(ship, time=ship.time + 1.0)
    with pytest.raises(ParameterError, match="ship"):
        simulate_delayed(moved, person.params, person.controller, 0.05)
    with pytest.raises(ParameterError, match="trial"):
        identify_delay([], None)


@pytest.mark.slow
def test_the_delay_is_found_across_the_range_where_it_is_determined():
    """Noise-free delayed persons drawn across the range (40-150 ms, both references, masses, gains, rate
    factors and seas of sysid.coverage.CrewRanges; one or two trials of 60-80 s through the noisy
    measurement chain): every delay the output error calls determined is within 20 ms of the truth, with
    gains within 10 % and the rate factor within 15 %, and every interval, determined or not, holds the
    truth; at least one is determined. Two persons, one of each reference (draw_crew alternates them), keep
    the suite's time; the benchmark's six subjects, with 3-6 trials of 60-120 s, are the figure
    (benchmarks/RESULTS.md)."""
    ranges = CrewRanges(neural_delay=(0.04, 0.15), motor_noise=(0.0, 0.0), trials=(1, 2), duration=(60.0, 80.0))
    crew = draw_crew(2, 263, ranges)
    determined = 0
    for member in crew:
        member, responses = crew_responses(member)
        fit = identify_gains(responses, bootstrap=0)
        found = identify_delay(responses, fit)
        c, truth = member.person.controller, _effective(member.person.neural_delay)
        assert found.interval[0] - 0.005 <= truth <= found.interval[1] + 0.005, (member.name, found.interval, truth)
        if not found.determined:
            continue
        determined += 1
        g = found.identification
        assert abs(found.delay - truth) < 0.02, (member.name, found.delay, truth)
        assert abs(g.roll_gain / c.roll_gain - 1) < 0.10 and abs(g.pitch_gain / c.pitch_gain - 1) < 0.10, member.name
        assert abs(g.rate_factor / c.rate_factor - 1) < 0.15, member.name
    assert determined >= 1


@pytest.mark.slow
def test_the_delay_is_not_determined_on_the_ridge():
    """A ship-vertical person with motor noise: the delay and the rate factor trade one for the other in the
    ship's band (``k (P + rf D)(t - tau) ~ k (P + (rf - tau) D)``), and the sway the motor noise drives is
    larger than what the difference leaves: the output error's interval is wider than +/- 20 ms, the delay
    is flagged not determined (on the fit and in its warnings), and the interval still holds the truth."""
    person = _person(36, "ship_vertical", 3.0, delay=0.08, noise=2.5)
    ship = sea_ship_motion(SEA, 70.0)
    result = simulate_person(person, ship, rng=np.random.default_rng(1), duration=70.0)
    response = measured_response(result, rng=np.random.default_rng(3), start=10.0)
    fit = identify_gains([response], error_reference="ship_vertical", bootstrap=0)
    found = identify_delay([response], fit)
    assert not found.determined and found.identification.delay_determined is False
    assert found.interval[1] - found.interval[0] > 2 * DETERMINED_HALF_WIDTH
    assert any("not determined" in w for w in found.warnings)
    assert found.interval[0] <= _effective(person.neural_delay) <= found.interval[1]
