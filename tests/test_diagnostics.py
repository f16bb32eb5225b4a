"""Data the model cannot explain is said (sysid.diagnostics): each check triggered by a constructed input
and quiet on one that should pass, then the pipeline's identification carrying a pulling foot to the
subject's summary and summary.txt's lines, with those frames out of the fit."""

from __future__ import annotations

import dataclasses
import json
from types import SimpleNamespace

import numpy as np
import pytest

from data_io.analysis.mii import SteppingEvent
from data_io.frames import person_rotation
from diagrams import human_like
from diagrams.studies.mii_criteria import BaseOfSupportRectangle
from sysid import diagnostics
from sysid.diagnostics import (cof_outside_mask, fit_warnings, foot_pull_mask, frame_warnings, mass_warnings,
                               step_warnings)
from sysid.pipeline import _subject_lines, identify_subject
from tests.sample_cache import subject_trials

RATE = 100.0
TIME = np.arange(0.0, 60.0, 1.0 / RATE)


def _steps(starts):
    """A left step at each start (0.4 s away, back 1.6 s later): an MII and its repositioning."""
    out = []
    for s in starts:
        out.append(SteppingEvent("left", s, s + 0.4, s + 0.2, 0.3, 1.0, "mii"))
        out.append(SteppingEvent("left", s + 1.6, s + 2.0, s + 1.8, 0.3, 1.0, "repositioning"))
    return tuple(out)


@pytest.mark.parametrize("starts, code, action", [
    ((20.0,), None, None),  # one step a minute: 5 s of 60, stated nowhere
    ((5.0, 15.0, 25.0, 35.0), "frequent_steps", "stated"),  # 4 steps: a third of the trial
    (tuple(np.arange(2.0, 58.0, 6.0)), "frequent_steps", "trial left out of the fit"),  # most of it
])
def test_frequent_steps_are_said_and_a_trial_mostly_stepping_is_left_out(starts, code, action):
    processed = SimpleNamespace(capture_time=TIME, steps=_steps(starts), name="s_trial1")
    mask, warnings = step_warnings(processed, "s")
    expected = min(1.0, len(starts) * (2.0 + 2 * 1.5) / 60.0)
    assert abs(mask.mean() - expected) < 0.02 or len(starts) > 4  # the spans merge when steps crowd
    assert [w.code for w in warnings] == ([code] if code else [])
    if code:
        assert warnings[0].action.startswith(action) and "steps" in warnings[0].message


def _pull_inputs(left, total, mass=70.0):
    params = human_like(mass=mass)
    cell = SimpleNamespace(time=TIME, force=np.column_stack((np.zeros_like(TIME), np.zeros_like(TIME), left)),
                           sample_rate=RATE)
    processed = SimpleNamespace(load_cell=cell, offsets={"load_cell": 0.0})
    response = SimpleNamespace(time=TIME, measured_normal_force=total, params=params)
    return processed, response


def test_a_foot_pulling_on_the_deck_is_found_on_either_foot_and_a_noisy_standing_foot_is_not():
    rng = np.random.default_rng(0)
    weight = 70.0 * 9.81
    left = 0.5 * weight + 0.3 * rng.standard_normal(TIME.size)  # the load cell's noise
    total = weight + 2.0 * rng.standard_normal(TIME.size)
    pulling, forces = foot_pull_mask(*_pull_inputs(left, total))
    assert not pulling[100:-100].any()
    np.testing.assert_allclose(forces[100:-100].sum(axis=1), total[100:-100], atol=1e-6)
    # the left foot reads -100 N from 20 s to 30 s (a tare gone wrong, a foot the split puts outside)
    pulled = left.copy()
    pulled[(TIME > 20) & (TIME < 30)] = -100.0
    pulling, _ = foot_pull_mask(*_pull_inputs(pulled, total))
    inside = (TIME > 20.5) & (TIME < 29.5)
    assert pulling[inside].all() and not pulling[(TIME < 19) | (TIME > 31)][100:-100].any()
    # the right foot: the total less the load cell below -2 % of the weight
    short = total.copy()
    short[(TIME > 40) & (TIME < 45)] = 0.5 * weight - 50.0
    pulling, _ = foot_pull_mask(*_pull_inputs(left, short))
    assert pulling[(TIME > 40.5) & (TIME < 44.5)].all()
    # just above the limit (-2 % of m g = -13.7 N) is not a pull (away from the filter's ringing at the jumps)
    light = left.copy()
    light[(TIME > 20) & (TIME < 30)] = -10.0
    assert not foot_pull_mask(*_pull_inputs(light, total))[0][(TIME > 21) & (TIME < 29)].any()


@pytest.mark.parametrize("direction_deg", [0.0, 90.0, 215.0])
def test_a_centre_of_force_outside_the_feet_is_found_in_the_persons_frame(direction_deg):
    support = BaseOfSupportRectangle(toe=0.20, heel=0.05, half_width=0.18, ankle_height=0.07)
    params = human_like(direction=np.radians(direction_deg))
    R_SP = person_rotation(np.radians(direction_deg))
    # centres in P: inside, 5 cm beyond the toes, 1 cm beyond them (within the margin), beside the feet
    centres_P = np.array([[0.05, 0.0], [0.25, 0.0], [0.21, 0.0], [0.0, -0.23], [-0.08, 0.05]])
    F_S = np.tile([15.0, -8.0, 700.0], (len(centres_P), 1))
    q_P = np.column_stack((centres_P, np.full(len(centres_P), -support.ankle_height)))
    q_S = q_P @ R_SP.T
    M_S = np.cross(q_S, F_S)  # the deck's push at q, about A
    response = SimpleNamespace(reaction_force=F_S, ankle_moment=M_S, params=params)
    outside, cof = cof_outside_mask(response, support)
    np.testing.assert_allclose(cof, centres_P, atol=1e-12)
    assert outside.tolist() == [False, True, False, True, True]


def test_flagged_frames_leave_the_fit_and_a_trial_mostly_flagged_is_left_out():
    valid = np.ones(1000, bool)
    valid[:50] = False
    pulling = np.zeros(1000, bool)
    outside = np.zeros(1000, bool)
    kept, warnings, dropped = frame_warnings("s", "s_trial1", valid, pulling, outside)
    assert warnings == [] and not dropped and np.array_equal(kept, valid)
    pulling[100:300] = True
    outside[250:400] = True
    kept, warnings, dropped = frame_warnings("s", "s_trial1", valid, pulling, outside)
    assert {w.code for w in warnings} == {"foot_pulling", "cof_outside_feet"} and not dropped
    assert not kept[100:400].any() and kept[400:].all()
    assert all(w.action == "frames left out of the fit" for w in warnings)
    pulling[300:900] = True
    kept, warnings, dropped = frame_warnings("s", "s_trial1", valid, pulling, outside)
    assert dropped and all(w.action == "trial left out of the fit" for w in warnings)
    # steps and flags together: 40 % stepping and 20 % of the rest flagged is more than half out
    _, _, dropped = frame_warnings("s", "s_trial1", valid, np.arange(1000) < 250, outside & False, 0.4)
    assert dropped


@pytest.mark.parametrize("medians, action", [((70.2, 71.0, 69.5), None), ((70.0, 78.0, 70.5), "stated"),
                                             ((70.0, 35.0, 72.0), "subject not identified")])
def test_a_mass_whose_trials_disagree_is_said(medians, action):
    summary = SimpleNamespace(mass=float(np.median(medians)), trial_medians=np.array(medians))
    warnings = mass_warnings(summary, "s")
    assert [w.action for w in warnings] == ([action] if action else [])


@pytest.mark.parametrize("mass, stature, flagged", [(70.0, 1.75, False), (35.0, 1.75, True), (48.0, 1.55, False),
                                                    (190.0, 1.70, True), (120.0, 1.80, False)])
def test_a_mass_no_person_of_that_stature_has_is_not_believed(mass, stature, flagged):
    """Body-mass index outside 13-60 kg/m^2 (beyond the extremes of adult anthropometry)."""
    summary = SimpleNamespace(mass=mass, trial_medians=np.array([mass, mass]))
    warnings = mass_warnings(summary, "s", stature=stature)
    assert [w.code for w in warnings] == (["implausible_mass"] if flagged else [])
    assert all(w.action == "subject not identified" for w in warnings)


def _fit(misfit=0.05, roll=(1500.0, 1800.0), pitch=(1600.0, 1900.0)):
    return SimpleNamespace(misfit=misfit, roll_gain=1650.0, pitch_gain=1750.0,
                           intervals={"roll_gain": roll, "pitch_gain": pitch})


def test_a_fit_with_a_large_residual_or_gains_the_data_do_not_carry_is_not_identified():
    assert fit_warnings(_fit(), "s", 700.0) == []
    assert [w.code for w in fit_warnings(_fit(misfit=0.8), "s", 700.0)] == ["large_residual"]
    undetermined = fit_warnings(_fit(roll=(-5400.0, 4800.0)), "s", 700.0)
    assert [w.code for w in undetermined] == ["gains_undetermined"] and "spans zero" in undetermined[0].message
    assert [w.code for w in fit_warnings(_fit(pitch=(500.0, 2000.0)), "s", 700.0)] == ["gains_undetermined"]
    assert all(w.action == "subject not identified" for w in undetermined)
    assert fit_warnings(SimpleNamespace(misfit=0.05, intervals={}), "s", 700.0) == []  # no bootstrap: nothing
    below = fit_warnings(SimpleNamespace(misfit=0.05, intervals={}, roll_gain=650.0, pitch_gain=900.0), "s", 700.0)
    assert [w.code for w in below] == ["gains_undetermined"] and "no person stands on it" in below[0].message
    # a pivot regressor that puts the person's pivot outside any foot (an independent person's 0.68 m): said
    rng = np.random.default_rng(25)
    inside = rng.uniform(-0.2, 0.2, 2)
    assert fit_warnings(SimpleNamespace(misfit=0.05, intervals={}, pivot_offset=tuple(inside)), "s", 700.0) == []
    far = (float(rng.uniform(0.3, 0.9)), float(rng.uniform(-0.05, 0.05)))
    outside = fit_warnings(SimpleNamespace(misfit=0.05, intervals={}, pivot_offset=far), "s", 700.0)
    assert [w.code for w in outside] == ["pivot_outside_feet"] and outside[0].action == "subject not identified"


@pytest.fixture(scope="module")
def subject01():
    return subject_trials("subject01")


def test_a_pulling_foot_reaches_the_summary_and_its_frames_leave_the_fit(subject01, tmp_path):
    delays = np.arange(0.0, 0.2501, 0.05)
    clean = identify_subject(subject01, "subject01", bootstrap=0, delays=delays)
    assert clean.warnings == () and clean.identified
    key = "subject01_trial1"
    trial = subject01[key]
    cell = trial.load_cell
    t = cell.time + trial.offsets["load_cell"]
    middle = 0.5 * (clean.responses[key].time[0] + clean.responses[key].time[-1])
    stretch = (t > middle - 8.0) & (t < middle + 8.0)
    force = cell.force.copy()
    force[stretch, 2] = -120.0
    bad = {**subject01, key: dataclasses.replace(trial, load_cell=dataclasses.replace(cell, force=force))}
    model = identify_subject(bad, "subject01", bootstrap=0, delays=delays)
    codes = {(w.code, w.trial, w.action) for w in model.warnings}
    assert ("foot_pulling", key, "frames left out of the fit") in codes
    response = model.responses[key]
    assert not response.valid[(response.time > middle - 7.5) & (response.time < middle + 7.5)].any()
    assert model.identified  # the rest of the trial and the other two carry the gains
    for name in ("roll_gain", "pitch_gain"):
        assert abs(getattr(model.controller, name) / getattr(clean.controller, name) - 1.0) < 0.05
    (tmp_path / "subjects").mkdir()
    (tmp_path / "subjects" / "subject01.json").write_text(json.dumps(model.summary(), default=float))
    lines = _subject_lines([tmp_path], ["subject01"])
    assert lines[0].startswith("subject01: identified") and any("WARNING foot_pulling" in x for x in lines)
    assert diagnostics.PULL_FRACTION * model.mass * 9.81 < 120.0


def test_when_every_candidate_law_falls_the_subject_is_not_identified_and_simulated_by_output_error(
        subject01, monkeypatch):
    """identify_subject: a fitted law that falls on every recorded trial scores FALL_RMS (a law no controller
    can have, inf); when all candidates do, the equation-error gains are not the recordings': the subject is
    not identified, said, and its trials are simulated with the output-error law, which stands."""
    from sysid import pipeline
    from sysid.identification import FALL_RMS
    real = pipeline.identify_gains

    def every_law_falls(responses, **options):
        fit = real(responses, **options)
        if options.get("error_reference") is None:  # the choice between the candidates
            fit = dataclasses.replace(fit, predictions={r: (FALL_RMS if k else np.inf)
                                                        for k, r in enumerate(fit.predictions)})
        return fit

    monkeypatch.setattr(pipeline, "identify_gains", every_law_falls)
    model = identify_subject(subject01, "subject01", bootstrap=0, delays=np.arange(0.0, 0.2501, 0.05))
    assert model.reference_note.startswith("every fitted law falls")
    assert "fitted_laws_fall" in {w.code for w in model.warnings} and not model.identified
    assert model.controller_source == "output_error"
    assert min(model.controller.roll_gain, model.controller.pitch_gain) > model.params.total_mass * 9.0 * \
        model.params.upright_com_height()  # above m g h: a law that holds a person up
