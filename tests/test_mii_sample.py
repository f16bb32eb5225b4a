"""Predicted MIIs against the motion capture's steps on the bundled sample's 90-degree trials (thesis 3.6).

The pipeline's path (sysid.pipeline): subject01 (ship-vertical,
whose centre of force leaves the feet at 90 deg, and who steps there) processed
and identified from their recordings, the 90-degree trial simulated with the
identified model on its recorded ship motion, and its predicted exits matched
with the steps found in the BVH (diagrams.studies.mii_criteria.trial_mii_comparison).
The truth (read only to judge) holds the step the generator made.
"""

from __future__ import annotations

import pytest

from diagrams.studies.mii_criteria import trial_mii_comparison
from sysid.pipeline import identify_subject, open_study
from sysid.identification import predict_response
from tests.sample_cache import subject_trials

KEY = "subject01_trial3"  # 90 deg


@pytest.fixture(scope="module")
def comparison():
    processed = subject_trials("subject01")  # the sample as processed once for the run (tests/sample_cache.py)
    model = identify_subject(processed, "subject01", bootstrap=0)
    response = model.responses[KEY]
    result, _ = predict_response(response, model.controller)
    study = open_study("sample")
    truth, _ = study.truth(next(t for t in study.trials if t.subject == "subject01" and t.trial == 3))
    return (trial_mii_comparison(processed[KEY], response, result),
            trial_mii_comparison(processed[KEY], response, result, stance_offset=False), truth)


@pytest.mark.slow
def test_the_90_degree_step_is_predicted_a_hit_with_no_false_alarm(comparison):
    matched, _, truth = comparison
    assert len(truth["steps"]) == 1
    to_ahrs = -truth["clock_offsets_to_true"]["ahrs"]
    assert len(matched.observed) == 1 and matched.observed[0].foot == truth["steps"][0]["foot"]
    assert (len(matched.match.hits), len(matched.match.misses), len(matched.match.false_alarms)) == (1, 0, 0)
    # the model's exit within a quarter second of the generator's; the step starts after the reaction latency
    assert abs(matched.predicted[0].start - (truth["steps"][0]["exit_time"] + to_ahrs)) < 0.25
    assert 0.2 < matched.time_errors[0] < 0.8


@pytest.mark.slow
def test_without_the_stance_offset_the_model_sways_behind_the_person(comparison):
    """The identified model balances its CoM over the ankles, the person 4-5 cm ahead of them."""
    matched, raw, _ = comparison
    assert 0.03 < matched.offset[0] < 0.07
    assert len(raw.match.false_alarms) > len(matched.match.false_alarms)
