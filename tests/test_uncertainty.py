"""sysid.uncertainty: a subject's gain uncertainty carried into the predictions (draws, bands, falls, stability).

Persons, seas and gains are drawn with seeds no other test uses, across the crew's stated ranges
(sysid.coverage.CrewRanges: gains 1.2-6 m g h, rate factors 0.1-0.3 s, both error references).
"""

from __future__ import annotations

import numpy as np
import pytest

from data_io.errors import ParameterError
from data_io.synthetic.subjects import draw_subject
from diagrams.studies.stability import linearize_closed_loop
from diagrams.studies.synthetic.subjects import pendulum_parameters
from diagrams.systems.controllers import SensoryControllerParameters
from sysid.coverage import Person, sea_ship_motion, simulate_person
from sysid.identification import (GainIdentification, posture_error, predict_response, response_from_simulation,
                                 simulated_com_angles)
from sysid.uncertainty import (GainDistribution, gain_distribution, gain_matrices, trial_band,
                               upright_stability)

SEA = dict(significant_wave_height=1.6, peak_period=8.5, speed=2.0, heading=np.radians(100.0), seed=71,
           deck_point=(-3.0, 1.5, 2.0))


def _params(seed: int):
    return pendulum_parameters(draw_subject(np.random.default_rng(seed), "u").body, 0.0)


def _mgh(params) -> float:
    return params.total_mass * params.gravity * params.upright_com_height()


def _fit(k1, k2, rf, half=(0.05, 0.05, 0.02), reference="ship_vertical") -> GainIdentification:
    """An identification with block-bootstrap intervals of the given half-widths (fractions of k; s)."""
    intervals = {"roll_gain": (k1 * (1 - half[0]), k1 * (1 + half[0])),
                 "pitch_gain": (k2 * (1 - half[1]), k2 * (1 + half[1])),
                 "roll_rate_factor": (rf - half[2], rf + half[2]), "pitch_rate_factor": (rf - half[2], rf + half[2])}
    return GainIdentification(roll_gain=k1, pitch_gain=k2, roll_rate_factor=rf, pitch_rate_factor=rf, delay=0.0,
                              error_reference=reference, intervals=intervals, residual_rms=np.zeros(2), misfit=0.0,
                              samples=1, misfits={}, predictions={})


def _law(fit: GainIdentification) -> SensoryControllerParameters:
    return fit.controller()


def test_the_closed_loop_is_linear_in_the_gains_so_five_linearizations_give_every_draw():
    """The upright closed loop's state matrix of any draw, combined from the five of gain_matrices, equals
    Drake's linearization of that draw's own diagram to rounding (relative 1e-9), for persons, gains, rate
    factors and both references drawn across the crew's ranges."""
    rng = np.random.default_rng(2612)
    for seed in (61, 62, 63):
        params = _params(seed)
        n = params.num_free
        for reference in ("ship_vertical", "acceleration_vector"):
            base = SensoryControllerParameters(roll_gain=1.0, pitch_gain=1.0, error_reference=reference)
            parts = gain_matrices(params, base)
            k1, k2 = rng.uniform(1.2, 6.0, 2) * _mgh(params)
            rf = rng.uniform(0.1, 0.3)
            direct = linearize_closed_loop(params, base.replace(roll_gain=k1, pitch_gain=k2, rate_factor=rf),
                                           np.zeros(2 * n), np.zeros(12))
            combined = parts[0] + k1 * parts[1] + k2 * parts[2] + k1 * rf * parts[3] + k2 * rf * parts[4]
            assert np.abs(combined - direct).max() < 1e-9 * np.abs(direct).max(), (seed, reference)


def test_draws_have_the_intervals_spread_and_say_when_a_gain_is_not_determined():
    """The draws' mean and standard deviation are the interval's centre and half-width / 1.96 (within
    their sampling error over 4000 draws); an interval reaching zero marks the subject not determined; a
    fit without intervals is refused (a point estimate is not a distribution)."""
    fit = _fit(2400.0, 2600.0, 0.2, half=(0.1, 0.2, 0.05))
    d = gain_distribution(fit, _law(fit), count=4000, seed=5)
    assert d.source == "block_bootstrap" and d.determined
    expected_sd = np.array([240.0, 520.0, 0.05]) / 1.96
    assert np.all(np.abs(d.values.mean(axis=0) - [2400.0, 2600.0, 0.2]) < 4 * expected_sd / np.sqrt(4000))
    assert np.allclose(d.values.std(axis=0), expected_sd, rtol=0.05)
    wide = _fit(2400.0, 2600.0, 0.2, half=(1.2, 0.2, 0.05))
    assert not gain_distribution(wide, _law(wide), count=10).determined
    bare = GainIdentification(**{**fit.__dict__, "intervals": {}})
    with pytest.raises(ParameterError, match="no intervals"):
        gain_distribution(bare, _law(bare))
    with pytest.raises(ParameterError, match="at least 2"):
        gain_distribution(fit, _law(fit), count=1)


def _response(params, law, duration=40.0):
    ship = sea_ship_motion(SEA, duration)
    result = simulate_person(Person(params=params, controller=law), ship)
    assert not result.fell
    return response_from_simulation(result, name="u")


def test_a_band_of_identical_draws_is_the_point_prediction():
    """Draws with no spread give the point estimate's own simulation (predict_response): every draw's CoM
    angle and the band's envelope equal it to rounding, and none falls."""
    params = _params(64)
    k = 2.5 * _mgh(params)
    fit = _fit(k, 1.1 * k, 0.2, half=(0.0, 0.0, 0.0))
    law = _law(fit)
    response = _response(params, law)
    band = trial_band(response, None, gain_distribution(fit, law, count=3, seed=1))
    point, _ = predict_response(response, law)
    e = posture_error(response, point)
    assert band.fell_fraction == 0.0
    assert np.allclose(band.sway[:, 0], band.sway[0, 0]) and np.allclose(band.sway[:, 1], band.sway[0, 1])
    assert np.abs(band.high - band.low).max() < 1e-12
    _, angles = simulated_com_angles(response, point)
    assert np.allclose(band.sway[0], angles.std(axis=0), rtol=1e-9, atol=1e-15)
    assert np.allclose(band.median.mean(axis=0), e["simulated_mean"], rtol=0, atol=1e-12)


def test_draws_below_statics_lose_balance_and_the_eigenvalues_say_so_without_simulating():
    """Gains drawn across m g h on a ship-vertical law. The upright linearization (Drake's eigenvalues, no
    simulation) is unstable exactly when the smaller gain is below about m g h (a stiffness about the
    deck's normal softer than gravity's toppling moment). In the batch simulation a draw well below it
    (0.7 m g h) loses its balance: it falls, or its CoM leaves the feet on the way to the leaning
    equilibrium k e = m g h sin(e) of a pinned ankle (40 deg at 0.92 m g h, short of the 60-deg fall
    angle: why beyond_feet is reported beside fell); a draw above 1.15 m g h does not fall (on this sea a
    ship-vertical law that soft may still lean its CoM past the heels: e = -m g h / (k - m g h) phi)."""
    params = _params(65)
    mgh = _mgh(params)
    fit = _fit(1.4 * mgh, 1.4 * mgh, 0.2, half=(0.6, 0.6, 0.0))
    law = _law(fit)
    response = _response(params, law.replace(roll_gain=2.0 * mgh, pitch_gain=2.0 * mgh), duration=30.0)
    d = gain_distribution(fit, law, count=30, seed=9)
    band = trial_band(response, None, d)
    stability = upright_stability(params, d)
    smaller = d.values[:, :2].min(axis=1) / mgh
    clear_low, clear_high = smaller < 0.7, smaller > 1.15
    assert clear_low.sum() >= 3 and clear_high.sum() >= 3, smaller
    lost = band.fell | band.beyond_feet
    assert np.all(lost[clear_low]) and not np.any(band.fell[clear_high]), (smaller, band.fell, band.beyond_feet)
    margin = np.abs(smaller - 1.0) > 0.05
    assert np.all((stability.largest_real > 0)[margin] == (smaller < 1.0)[margin])
    assert 0.0 < band.lost_balance_fraction < 1.0 and band.fell_fraction <= band.lost_balance_fraction
    assert np.isclose(stability.stable_fraction, np.mean(stability.largest_real < 0))


def test_the_band_widens_with_the_gains_uncertainty_and_holds_a_person_drawn_from_it():
    """The sway band's width grows with the intervals' width; and a person whose gains are drawn from the
    distribution (not its centre) sways within the 95 % band of that distribution's draws."""
    params = _params(66)
    k = 2.0 * _mgh(params)
    widths = []
    for half in (0.05, 0.25):
        fit = _fit(k, 1.05 * k, 0.2, half=(half, half, 0.03))
        band = trial_band(_response(params, _law(fit), duration=25.0), None, gain_distribution(fit, _law(fit), count=12, seed=3))
        s = band.scalars()
        widths.append(s["band_sway_roll_deg_high"] - s["band_sway_roll_deg_low"])
    assert widths[1] > 2.5 * widths[0], widths
    fit = _fit(k, 1.05 * k, 0.2, half=(0.25, 0.25, 0.03))
    truth = _law(fit).replace(roll_gain=1.1 * k, pitch_gain=0.95 * 1.05 * k, rate_factor=0.21)
    band = trial_band(_response(params, truth, duration=25.0), None, gain_distribution(fit, _law(fit), count=24, seed=4))
    s = band.scalars()
    for axis in ("roll", "pitch"):
        assert s[f"band_sway_{axis}_deg_low"] <= s[f"recorded_sway_{axis}_deg"] <= s[f"band_sway_{axis}_deg_high"]
