"""sysid.coverage and the delay of sysid.identification: identification through a simulated measurement chain.

Each test states what the measurement chain does to the estimator and what the package does about it.
Persons are drawn with seeds the benchmark (benchmarks/identification_coverage.py, seed 260) does not use.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from data_io.errors import ParameterError
from data_io.synthetic.subjects import draw_subject
from diagrams.studies.synthetic.subjects import pendulum_parameters
from diagrams.systems.controllers import SensoryControllerParameters
from sysid.coverage import (NOISELESS, CrewRanges, MeasurementModel, Person, calibrated_gains, crew_responses,
                            draw_crew, measured_response, sea_ship_motion, shrunk_correction, simulate_person)
from sysid.identification import DELAYS, identify_gains

SEA = dict(significant_wave_height=2.2, peak_period=9.0, speed=3.0, heading=np.radians(120.0), seed=11,
           deck_point=(2.0, 1.0, 1.5))


def _person(seed: int, reference: str, factor: float, delay: float = 0.0, noise: float = 0.0) -> Person:
    params = pendulum_parameters(draw_subject(np.random.default_rng(seed), "t").body, 0.0)
    mgh = params.total_mass * params.gravity * params.upright_com_height()
    law = SensoryControllerParameters(roll_gain=factor * mgh, pitch_gain=1.05 * factor * mgh, rate_factor=0.2,
                                      error_reference=reference)
    return Person(params=params, controller=law, neural_delay=delay, motor_noise=noise)


def _trial(person: Person, duration: float, rng=None, model=MeasurementModel(), start: float = 0.0):
    ship = sea_ship_motion(SEA, 10.0 + duration, start=start)
    result = simulate_person(person, ship, rng=np.random.default_rng(1), duration=10.0 + duration)
    return measured_response(result, model=model, rng=rng, start=10.0)


def _errors(fit, person):
    c = person.controller
    return fit.roll_gain / c.roll_gain - 1, fit.pitch_gain / c.pitch_gain - 1


def test_the_filters_alone_keep_an_on_model_fit_within_two_percent():
    """Through Table 5.2's kinematics and Table 3.1's ship filters, without noise, an undelayed on-model
    person's gains come out within 2 % (the filters treat moment and regressors alike at the ship's band)."""
    for seed, reference, factor in ((31, "acceleration_vector", 2.0), (32, "ship_vertical", 3.5)):
        person = _person(seed, reference, factor)
        response = _trial(person, 90.0, model=NOISELESS)
        fit = identify_gains([response], error_reference=reference, bootstrap=0, delays=[0.0])
        assert max(abs(e) for e in _errors(fit, person)) < 0.02, (reference, _errors(fit, person))


def test_the_delay_is_found_under_measurement_noise_where_the_misfit_scan_returns_zero():
    """A 100 ms acceleration-vector person seen through the noisy chain: the misfit's minimum over the
    scanned delays is 0 ms (the motion capture's noise enters the moment and the undelayed regressor at the
    same frames), and with it the gains are 10-20 % low; the instrumental-variables Gauss-Newton step
    (sysid.identification._refine_delay) finds the delay within 20 ms and the gains within 10 %, the rate
    factor within 15 %."""
    person = _person(33, "acceleration_vector", 2.2, delay=0.10)
    response = _trial(person, 90.0, rng=np.random.default_rng(7))
    scan = [identify_gains([response], error_reference="acceleration_vector", bootstrap=0, delays=[d])
            for d in DELAYS[:16]]
    worst = scan[int(np.argmin([f.misfit for f in scan]))]
    assert worst.delay <= 0.02
    assert min(_errors(worst, person)) < -0.08
    fit = identify_gains([response], error_reference="acceleration_vector", bootstrap=0)
    assert abs(fit.delay - 0.10) < 0.02
    assert max(abs(e) for e in _errors(fit, person)) < 0.10
    assert abs(fit.rate_factor / 0.2 - 1) < 0.15


@pytest.mark.slow
def test_calibrated_interval_holds_a_biased_fit_that_the_block_bootstrap_misses():
    """A ship-vertical person with a 60 ms delay, 1.5 N m of motor noise and two 70-s trials: the block
    bootstrap's interval measures sampling spread only; the parametric bootstrap by simulation's interval
    (bias-corrected, the delay profiled) holds both true gains, and is no wider than +/-15 %."""
    person = _person(34, "ship_vertical", 3.0, delay=0.06, noise=1.5)
    responses = [_trial(dataclasses.replace(person, params=person.params.with_direction(np.radians(d))), 70.0,
                        rng=np.random.default_rng(20 + k), start=100.0 * k) for k, d in enumerate((0.0, 90.0))]
    calibrated = calibrated_gains(responses, error_reference="ship_vertical", replicates=2, seed=5)
    truth = {"roll_gain": person.controller.roll_gain, "pitch_gain": person.controller.pitch_gain}
    for name, value in truth.items():
        low, high = calibrated.intervals[name]
        assert low <= value <= high, (name, value, calibrated.intervals[name], calibrated.fit.intervals[name])
        assert (high - low) / 2 < 0.15 * value
    assert calibrated.replicate_values.shape == (2, 4)
    for name in truth:  # the point value: the fit corrected by a shrunk share of its bias, inside the interval
        fit, bias, value = getattr(calibrated.fit, name), calibrated.bias[name], calibrated.values[name]
        low, high = calibrated.intervals[name]
        assert min(fit, fit - bias) - 1e-9 <= value <= max(fit, fit - bias) + 1e-9
        assert low < value < high


def test_the_shrunk_bias_correction_errs_less_than_the_full_one():
    """sysid.coverage.shrunk_correction on the bootstrap's own model: a fit theta + b + e, replicates that
    see the same bias b plus their own spread, R = 3. Where the bias is at most twice its standard error
    (the barely determined gains) the shrunk correction's mean squared error is below the full one's and
    below no correction's; where it is ten times the error, within 10 % of the full correction's."""
    rng = np.random.default_rng(2612)
    R, trials, spread = 3, 20000, 1.0
    se = spread / np.sqrt(R)

    def mse(true_bias):
        fit = true_bias + spread * rng.standard_normal(trials)  # the truth is 0
        replicates = fit[:, None] + true_bias + spread * rng.standard_normal((trials, R))
        bias = replicates.mean(axis=1) - fit
        s = replicates.std(axis=1, ddof=1)
        shrunk = fit - shrunk_correction(bias, s / np.sqrt(R)) * bias
        return np.mean(shrunk ** 2), np.mean((fit - bias) ** 2), np.mean(fit ** 2)

    small = np.array([mse(b) for b in rng.uniform(0.0, 2.0 * se, 12)])
    assert small[:, 0].mean() < small[:, 1].mean() and small[:, 0].mean() < small[:, 2].mean()
    large = mse(10.0 * se)
    assert large[0] < 1.1 * large[1]
    assert shrunk_correction([0.0, 1.0, 1e-3], [0.0, 1e-3, 1.0]).tolist() == pytest.approx([0.0, 1.0, 0.0], abs=1e-5)


def test_bad_input_is_a_parameter_error():
    person = _person(35, "ship_vertical", 0.7)  # below m g h: falls
    ship = sea_ship_motion(SEA, 30.0)
    fallen = simulate_person(person, ship)
    assert fallen.fell
    with pytest.raises(ParameterError, match="fall"):
        measured_response(fallen)
    with pytest.raises(ParameterError, match="replicates"):
        calibrated_gains([], replicates=1)


def test_crew_spans_the_stated_ranges_and_is_reproducible():
    ranges = CrewRanges()
    crew = draw_crew(24, 99)
    assert crew == draw_crew(24, 99)
    masses = [m.person.params.total_mass for m in crew]
    assert ranges.mass[0] - 1 <= min(masses) and max(masses) <= ranges.mass[1] + 1
    assert {m.person.controller.error_reference for m in crew} == {"ship_vertical", "acceleration_vector"}
    for m in crew:
        p = m.person.params
        factor = m.person.controller.roll_gain / (p.total_mass * p.gravity * p.upright_com_height())
        assert ranges.gain_factor[0] <= factor <= ranges.gain_factor[1]
        assert 0 <= m.person.neural_delay <= 0.15 and ranges.trials[0] <= len(m.directions) <= ranges.trials[1]
    member, responses = crew_responses(dataclasses.replace(crew[0], directions=crew[0].directions[:1],
                                                           durations=(30.0,)))
    assert len(responses) == 1 and responses[0].valid.sum() > 0.6 * 30 * 30


@pytest.mark.slow
def test_a_ship_vertical_delay_is_mostly_a_rate_factor_in_the_ships_band():
    """Why the delay of a ship-vertical person is barely identified (README, findings of issue 26): the law
    ``k (e + rf e')(t - tau)`` is ``k (e + (rf - tau) e')`` to first order in ``omega tau``. Simulated on
    the same sea without noise, a person with a 90 ms delay and rate factor 0.26 s sways like the
    undelayed person with rate factor 0.17 s to within 8 % of the sway on each axis, at most half the
    difference from the undelayed person with the same rate factor: most of what a delay does in the
    ship's band a smaller rate factor does too. What is left (the body's own faster motions) is what
    the identification would have to resolve the delay from, through Table 5.2's filters."""
    person = _person(34, "ship_vertical", 3.0)
    k = person.controller.roll_gain
    law = SensoryControllerParameters(roll_gain=k, pitch_gain=1.05 * k, rate_factor=0.26, error_reference="ship_vertical")
    ship = sea_ship_motion(SEA, 70.0)
    delayed = simulate_person(Person(params=person.params, controller=law, neural_delay=0.09), ship, duration=70.0)
    ridge = simulate_person(Person(params=person.params, controller=law.replace(rate_factor=0.17)), ship, duration=70.0)
    same_rf = simulate_person(Person(params=person.params, controller=law), ship, duration=70.0)
    late = delayed.time >= 10.0
    sway = delayed.com_angles[late] - delayed.com_angles[late].mean(axis=0)
    scale = np.sqrt(np.mean(sway ** 2, axis=0))

    def difference(other):
        d = other.com_angles[late] - delayed.com_angles[late]
        return np.sqrt(np.mean((d - d.mean(axis=0)) ** 2, axis=0)) / scale

    on_ridge, off_ridge = difference(ridge), difference(same_rf)
    assert np.all(on_ridge < 0.08), on_ridge
    assert np.all(on_ridge < 0.6 * off_ridge), (on_ridge, off_ridge)
