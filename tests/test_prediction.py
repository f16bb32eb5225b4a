"""The pipeline judged by prediction (sysid.prediction): the scores on exact signals, Graham's rigid block,
the pooling and its verdict, and (slow) the sample's off-model subject predicted trial by trial."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from data_io.sea_state import SeaState, SmallShipParticulars, generate_ship_motion
from data_io.ship_motion import load_sample_ship_motion
from diagrams import SensoryControllerParameters, human_like, simulate_trial
from diagrams.studies.mii_criteria import BaseOfSupportRectangle, predicted_mii_events
from sysid.identification import (AXIS_WEIGHT_FLOOR, WEIGHTED, GainIdentification, _axis_weights, predict_response,
                                  refine_by_simulation, response_from_simulation, trial_response)
from sysid.personal import personal_parameters, subject_mass
from sysid.pipeline import SETTLING
from sysid.prediction import Prediction, leave_one_trial_out, person_scores, rigid_block_prediction, score_prediction
from tests.sample_cache import subject_trials

SUPPORT = BaseOfSupportRectangle(toe=0.20, heel=0.06, half_width=0.19, ankle_height=0.07)


@pytest.fixture(scope="module")
def exact():
    params = human_like(direction=np.radians(60.0))
    result = simulate_trial(load_sample_ship_motion(), params,
                            SensoryControllerParameters(error_reference="acceleration_vector"), duration=20.0)
    return result, response_from_simulation(result, "exact")


def test_a_model_scored_against_its_own_motion_predicts_it_exactly(exact):
    result, response = exact
    processed = SimpleNamespace(steps=())  # no observed step
    p = score_prediction("self", processed, response, result, support=SUPPORT)
    assert np.all(np.degrees(p.sway_rms) < 1e-9) and np.all(np.abs(p.mean_error) < 1e-12)
    assert np.all(p.correlation > 1 - 1e-9)
    # the centre of force at the sole: the simulation's against the inverse dynamics of its own motion
    assert np.all(p.cof_error < 2e-4) and np.all(p.recorded_cof_excursion > 1e-3)
    assert (p.hits, p.misses) == (0, 0) and not p.fell


def test_a_start_off_the_law_s_trajectory_jolts_the_centre_of_force_and_is_no_predicted_interruption(exact):
    """A stiff law (6 m g h) started from a state off its trajectory (the ankle 1 deg back, as a recorded
    person's state is off the fitted law's): its centre of force at the sole leaves the base of support
    in the first frames, within the pipeline's settling time (sysid.pipeline.SETTLING); the MII scoring
    starts after it, so the jolt is no false alarm."""
    _, response = exact
    params = response.params
    mgh = params.total_mass * params.gravity * params.upright_com_height()
    stiff = SensoryControllerParameters(roll_gain=6 * mgh, pitch_gain=6 * mgh, error_reference="acceleration_vector")
    positions = response.positions.copy()
    positions[0, 1] -= np.radians(1.0)  # the ankle's pitch at the first frame
    kicked = dataclasses.replace(response, positions=positions)
    result, _ = predict_response(kicked, stiff)
    events = predicted_mii_events(result, SUPPORT, start=float(kicked.time[0]))
    assert events and all(e.start - kicked.time[0] < SETTLING for e in events)
    p = score_prediction("stiff", SimpleNamespace(steps=()), kicked, result, support=SUPPORT)
    assert p.false_alarms == 0 and not p.fell


def test_graham_s_block_predicts_none_of_the_sway_and_only_its_mean():
    trials = subject_trials("subject02")
    key, trial = next(iter(trials.items()))
    params = personal_parameters(list(trials.values()), float(subject_mass(list(trials.values())).mass))
    response = trial_response(trial, params)
    recorded = response.com_angles[response.valid]
    block = rigid_block_prediction(trial, response, np.radians([0.5, 2.0]), support=SUPPORT)
    np.testing.assert_allclose(block.sway_rms, recorded.std(axis=0), rtol=1e-12)
    np.testing.assert_allclose(block.mean_error, np.radians([0.5, 2.0]) - recorded.mean(axis=0), atol=1e-15)
    assert np.all(block.correlation == 0.0) and block.model == "graham"
    # a calm sea: the rigid body's centre of force stays within a centimetre, far inside Graham's stance
    assert np.all(block.cof_excursion < 0.02) and block.false_alarms == 0


def _prediction(model, sway, hits=0, misses=0, false_alarms=0, r=0.9, mean=0.001):
    return Prediction(model=model, trial="t", fell=False, sway_rms=np.full(2, sway), correlation=np.full(2, r),
                      mean_error=np.full(2, mean), recorded_sway=np.array([0.01, 0.02]), dominant_axis=1,
                      cof_excursion=np.full(2, 0.01), recorded_cof_excursion=np.full(2, 0.01),
                      cof_error=np.full(2, 0.002), hits=hits, misses=misses, false_alarms=false_alarms, frames=100)


def test_the_identified_model_beats_a_baseline_only_on_both_sway_and_miis():
    def held(ours, thesis, graham):
        return [{"trial": "t", "predictions": {"identified": ours, "thesis": thesis, "graham": graham}}]

    better = held(_prediction("identified", 0.001, hits=1), _prediction("thesis", 0.002, hits=1, false_alarms=2),
                  _prediction("graham", 0.01, misses=1, r=0.0))
    scores = person_scores(better)
    assert scores["beats_thesis"] and scores["beats_graham"]
    assert scores["identified"]["hit_rate"] == 1.0 and scores["graham"]["hit_rate"] == 0.0
    # smaller sway error but a missed step the block catches: not better than the block
    worse = held(_prediction("identified", 0.001, misses=1), _prediction("thesis", 0.002, misses=1),
                 _prediction("graham", 0.01, hits=1))
    scores = person_scores(worse)
    assert scores["beats_thesis"] and not scores["beats_graham"]
    quiet = person_scores(held(_prediction("identified", 0.001), _prediction("thesis", 0.001),
                               _prediction("graham", 0.01)))
    assert np.isnan(quiet["identified"]["hit_rate"]) and not quiet["beats_thesis"]  # a tie on sway is no win
    assert quiet["identified"]["posture_error_deg"] == pytest.approx(np.degrees(0.001))


def test_each_trial_and_axis_of_the_output_error_counts_by_its_relative_sway_error():
    """refine_by_simulation's weights (sysid.identification._axis_weights): the pooled recorded sway RMS over
    each trial and axis' own, so a weighted residual equal to the recorded sway counts the same on every
    axis; an axis swaying less than AXIS_WEIGHT_FLOOR of the pooled RMS (mostly noise) weighs at most one
    over it; each series' mean and the frames outside ``valid`` do not count."""
    rng = np.random.default_rng(3)
    sways = np.radians([[0.05, 0.4], [0.3, 0.3], [0.0001, 0.2]])
    responses = []
    for sway in sways:
        angles = rng.standard_normal((4000, 2))
        angles = (angles - angles.mean(axis=0)) / angles.std(axis=0) * sway + np.radians([2.0, -1.0])
        valid = np.ones(4001, bool)
        valid[-1] = False
        responses.append(SimpleNamespace(com_angles=np.vstack((angles, [[1.0, 1.0]])), valid=valid))
    weights = _axis_weights(responses)
    pooled = np.sqrt(np.mean(sways ** 2))
    above = sways > AXIS_WEIGHT_FLOOR * pooled
    np.testing.assert_allclose((weights * sways)[above], pooled, rtol=1e-9)
    np.testing.assert_allclose(weights[~above], 1.0 / AXIS_WEIGHT_FLOOR, rtol=1e-9)
    assert np.count_nonzero(~above) == 1


def _ridge_start(mgh):
    """An equation-error fit on the statics ridge (k near m g h, w near 1: what fits anyone's moments in the
    ship's narrow band, ``sysid.identification``'s docstring), as the pipeline's fallback starts from."""
    return GainIdentification(roll_gain=1.1 * mgh, pitch_gain=1.1 * mgh, roll_rate_factor=0.03,
                              pitch_rate_factor=0.03, delay=0.0, error_reference=WEIGHTED, intervals={},
                              residual_rms=np.zeros(2), misfit=0.0, samples=0, misfits={}, predictions={},
                              axis_weights=(0.95, 0.95))


@pytest.mark.parametrize("stiffness, weight, rate_factor, sea", [
    (3.0, 0.45, 0.12, (0.9, 7.5, 11)),  # a stiff person leaning part way to the acceleration vector
    pytest.param(6.0, 0.25, 0.25, (2.0, 9.0, 12), marks=pytest.mark.slow),  # stiffer, nearer the deck's normal
])
def test_output_error_from_the_statics_ridge_finds_a_stiff_person_and_predicts_better_than_the_block(
        stiffness, weight, rate_factor, sea):
    """A stiff person (k of 3 to 6 m g h, e = theta - w phi with w k a little above m g h: the quasi-static
    sway about the deck, phi (k w - m g h) / (k - m g h), a fifth to a third of the acceleration vector's, as
    the sample's independent subject03 sways), recorded with coloured sway of their own that the ship does
    not drive (30 % of the driven sway's RMS) on two standing directions, refined from a start on the statics
    ridge (k = 1.1 m g h, w = 0.95, where the sway is a folded function of the law). The fit must find the
    stiff law: the held-out third direction, which it has not seen, predicted with a sway error below a
    quarter of its recorded sway (Graham's rigid block, which moves with the deck, errs by all of it), and
    the quasi-static sway ratio of each axis within 0.05 of the person's."""
    height, period, seed = sea
    ship = generate_ship_motion(SeaState(significant_wave_height=height, peak_period=period, peak_enhancement=3.3),
                                SmallShipParticulars(), 30.0, 20.0, speed=3.0, heading=np.radians(100.0), seed=seed)
    params = human_like()
    mgh = params.total_mass * params.gravity * params.upright_com_height()
    person = SensoryControllerParameters(roll_gain=stiffness * mgh, pitch_gain=1.1 * stiffness * mgh,
                                         rate_factor=rate_factor, error_reference="acceleration_vector",
                                         sensory_weight=weight)
    rng = np.random.default_rng(seed)
    responses = []
    for direction in np.radians([0.0, 60.0, 30.0]):
        result = simulate_trial(ship, params.with_direction(direction), person, duration=29.0,
                                output_rate=16.0)  # 1/16 s: exact in binary, so no resimulation overshoots the span
        response = response_from_simulation(result, f"direction {np.degrees(direction):.0f}")
        assert not result.fell and np.all(np.degrees(response.com_angles.std(axis=0)) > 0.02)
        responses.append(response)
    fitted = []
    for r in responses[:2]:  # the person's own sway (motor noise, drift): smoothed noise, 30 % of the driven sway
        noise = np.cumsum(rng.standard_normal(r.com_angles.shape), axis=0)
        noise = np.apply_along_axis(lambda x: np.convolve(x - x.mean(), np.ones(15) / 15, mode="same"), 0, noise)
        noise *= 0.3 * r.com_angles.std(axis=0) / noise.std(axis=0)
        fitted.append(dataclasses.replace(r, com_angles=r.com_angles + noise))
    law = refine_by_simulation(fitted, _ridge_start(mgh), max_evaluations=6, tolerance=1e-2,
                               max_gain=10.0 * mgh, fit_weight=True)
    result, error = predict_response(responses[2], law)
    recorded = responses[2].com_angles.std(axis=0)
    assert not result.fell and np.all(error < 0.25 * recorded), (np.degrees(error), np.degrees(recorded))
    for k_fit, k_true in ((law.roll_gain, person.roll_gain), (law.pitch_gain, person.pitch_gain)):
        ratio = lambda k, w: (k * w - mgh) / (k - mgh)  # noqa: E731 the quasi-static sway per phi
        assert abs(ratio(k_fit, law.weight) - ratio(k_true, weight)) < 0.05


@pytest.mark.slow
def test_a_person_whose_axes_answer_differently_has_its_small_axis_predicted_at_a_new_direction():
    """A person whose two planes answer the ship differently, as the independent persons' (frontal balance by
    the legs' loading, sagittal by the ankles): roll by e = theta - w phi (k 3 m g h, w 0.4: quasi-static
    sway a tenth of the acceleration vector's), pitch an echo of the acceleration vector's pitch 2 s late
    and of opposite sign, with sway of its own. Fitted on two directions whose roll sways a tenth to a
    third of their pitch (sysid.identification._axis_weights gives that small axis its say), the held-out
    direction, which rolls the most, is predicted: its roll error under a quarter of its recorded roll
    sway, the fitted law's quasi-static roll ratio within 0.02 of the person's."""
    ship = generate_ship_motion(SeaState(significant_wave_height=1.5, peak_period=8.5, peak_enhancement=3.3),
                                SmallShipParticulars(), 30.0, 20.0, speed=3.0, heading=np.radians(100.0), seed=21)
    params = human_like()
    mgh = params.total_mass * params.gravity * params.upright_com_height()
    person = SensoryControllerParameters(roll_gain=3.0 * mgh, pitch_gain=3.0 * mgh, rate_factor=0.12,
                                         error_reference="acceleration_vector", sensory_weight=0.4)
    rng = np.random.default_rng(21)
    responses = [response_from_simulation(simulate_trial(ship, params.with_direction(d), person, duration=29.0,
                                                         output_rate=16.0), f"direction {np.degrees(d):.0f}")
                 for d in np.radians([70.0, 90.0, 0.0])]
    fitted = []
    for r in responses[:2]:
        noise = np.convolve(np.cumsum(rng.standard_normal(len(r.time))), np.ones(15) / 15, mode="same")
        noise = (noise - noise.mean()) / noise.std() * np.radians(0.06)
        echo = np.interp(r.time - 2.0, r.time, r.acceleration_angles[:, 1])
        com = r.com_angles.copy()
        com[:, 1] = com[:, 1].mean() - 0.1 * (echo - echo.mean()) + noise
        sway = com.std(axis=0)
        assert 0.05 < sway[0] / sway[1] < 0.4
        fitted.append(dataclasses.replace(r, com_angles=com))
    law = refine_by_simulation(fitted, _ridge_start(mgh), max_evaluations=6, tolerance=1e-2,
                               max_gain=10.0 * mgh, fit_weight=True)
    result, error = predict_response(responses[2], law)
    recorded = responses[2].com_angles.std(axis=0)
    assert not result.fell and error[0] < 0.25 * recorded[0], (np.degrees(error), np.degrees(recorded))
    ratio = lambda k, w: (k * w - mgh) / (k - mgh)  # noqa: E731 the quasi-static sway per phi
    assert abs(ratio(law.roll_gain, law.weight) - ratio(person.roll_gain, 0.4)) < 0.02


@pytest.mark.slow
def test_the_off_model_subject_is_predicted_on_held_out_trials_better_than_both_baselines():
    held_out = leave_one_trial_out(subject_trials("subject02"), "subject02", bootstrap=30,
                                   delays=np.arange(0.0, 0.2501, 0.05))
    scores = person_scores(held_out)
    assert scores["beats_thesis"] and scores["beats_graham"]
    assert scores["identified"]["sway_r"] > 0.9 and scores["identified"]["posture_error_deg"] < 0.5
    assert scores["identified"]["falls"] == 0
    for h in held_out:
        assert not h["model"].identified and h["model"].controller_source == "output_error"
