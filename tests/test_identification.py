"""Personal gains from recordings (sysid.identification): the thesis' method against one that identifies.

On exact signals (simulated trials) the equation-error estimator returns the
gains the simulation used and the thesis' Table 5.3 method returns m g h
whatever they were; on the bundled sample sea trial, processed from its
recordings only, the estimator finds the model subject's gains to a few per
cent while the thesis' method finds m g h again.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from data_io.frames import GRAVITY, person_rotation
from data_io.ship_motion import load_sample_ship_motion
from data_io.synthetic.sample import sample_study
from diagrams.parameters import human_like
from diagrams.sea_trial import simulate_trial
from diagrams.systems.controllers import JointSpringDamperController, SensoryControllerParameters
from sysid.identification import (
    identify_gains,
    predict_response,
    refine_by_simulation,
    response_from_simulation,
    thesis_gains,
    trial_response,
)
from sysid.personal import personal_parameters, subject_mass
from sysid.pipeline import trial_key
from tests.sample_cache import processed_sample

DURATION = 90.0  # s of the sample ship motion per simulated trial


def _mgh(params) -> float:
    return params.total_mass * params.gravity * params.upright_com_height()


@pytest.fixture(scope="module")
def person():
    return human_like(1.75, 78.0, direction=np.pi / 2)


def _simulated(params, controller):
    result = simulate_trial(load_sample_ship_motion(), params, controller, duration=DURATION, output_rate=30.0)
    assert not result.fell
    return response_from_simulation(result)


@pytest.mark.slow
def test_the_thesis_method_measures_statics_a_rigid_body_gives_m_f_h(person):
    """A body held rigid (joint springs of 1e5 N m/rad) has no balance control at all, yet Table 5.3's slope
    is m |f| h, |f| the mean specific force (about g), to within the rigid body's rotational inertia (the
    ship's roll accelerates it too: +6 % here): the method measures the body, not the person."""
    stiffness, damping = np.zeros(12), np.zeros(12)
    for slot in (0, 1, 4, 6, 7, 9, 10):
        stiffness[slot], damping[slot] = 1e5, 2e3
    rigid = _simulated(person, JointSpringDamperController(person, stiffness, damping))
    roll, pitch = thesis_gains([rigid])
    f = np.linalg.norm(rigid.ship[:, 9:12] - [0.0, 0.0, -GRAVITY], axis=1).mean()
    mfh = _mgh(person) * f / person.gravity
    assert roll.gain == pytest.approx(mfh, rel=0.10) and pitch.gain == pytest.approx(mfh, rel=0.10)
    assert min(roll.trials[0].correlation, pitch.trials[0].correlation) > 0.95  # and it looks convincing


@pytest.mark.slow
@pytest.mark.parametrize("reference", ["acceleration_vector", "ship_vertical"])
def test_exact_signals_give_back_the_gains_the_thesis_method_does_not(person, reference):
    """Gains 1000 and 4000 N m/rad (m g h = 722): the estimator returns them to 1 %, rate factor to 3 %;
    the thesis' slopes of both persons sit within 15 % of m g h, nowhere near 4000."""
    mgh = _mgh(person)
    for gain in (1000.0, 4000.0):
        law = SensoryControllerParameters(roll_gain=gain, pitch_gain=gain, rate_factor=0.3, error_reference=reference)
        response = _simulated(person, law)
        fit = identify_gains([response], error_reference=reference, bootstrap=0)
        assert fit.delay <= 0.01  # the law has none
        assert fit.roll_gain == pytest.approx(gain, rel=0.01) and fit.pitch_gain == pytest.approx(gain, rel=0.01)
        assert fit.rate_factor == pytest.approx(0.3, rel=0.03)
        for estimate in thesis_gains([response]):
            assert estimate.gain == pytest.approx(mgh, rel=0.15)


@pytest.mark.slow
def test_a_neural_delay_is_found_by_the_scan_and_the_gains_with_it(person):
    """A 109 ms delayed law (the sample's off-model subject, without its noise and damping), sampled and held
    at 30 Hz: the scan finds the delay to one step and the gains to 1 %; the undelayed fit would not."""
    from data_io.synthetic.subjects import Balance
    from diagrams.studies.synthetic.balance import OffModelController

    balance = Balance(roll_gain=1662.0, pitch_gain=1742.0, rate_factor=0.274, error_reference="acceleration_vector",
                      kind="off_model", neural_delay=0.109)
    ship = load_sample_ship_motion()
    initial = np.concatenate([np.zeros(2 * person.num_free), ship.as_vector_array()[0]])
    controller = OffModelController(person, balance, np.zeros((int(DURATION * 30) + 2, 12)), initial,
                                    update_period=1.0 / 30.0)
    result = simulate_trial(ship, person, controller, duration=DURATION, output_rate=30.0)
    response = response_from_simulation(result)
    fit = identify_gains([response], error_reference="acceleration_vector", bootstrap=0)
    assert fit.delay == pytest.approx(0.109, abs=0.011)
    assert fit.roll_gain == pytest.approx(1662.0, rel=0.01) and fit.pitch_gain == pytest.approx(1742.0, rel=0.01)
    undelayed = identify_gains([response], error_reference="acceleration_vector", delays=(0.0,), bootstrap=0)
    assert abs(undelayed.roll_gain / 1662.0 - 1) > 0.05


@pytest.mark.slow
def test_lagged_cross_fitted_instruments_resist_the_ship_sensors_noise():
    """The AHRS's noise enters the acceleration angle (a regressor) and the inverse-dynamics moment (through
    the deck's acceleration) together. On an acceleration-vector person facing the bow (pitch, the axis the
    ship hardly moves them about, is the weak one), with five times the synthetic AHRS's noise on the ship
    motion (0.1 m/s^2 white at 30 Hz on the accelerations, 0.25 deg on the angles, low-passed at Table 3.1's
    cutoffs): an in-sample first stage on unlagged instruments loses 16 % of the pitch gain; lagged (1 s and
    more) and cross-fitted instruments, the default, less than half of that."""
    from data_io.filtering import lowpass
    from diagrams.systems.controllers import SensoryController
    from diagrams.systems.kane_plant import inverse_dynamics

    person = human_like(1.75, 78.0, direction=0.0)
    law = SensoryControllerParameters(roll_gain=1500.0, pitch_gain=1600.0, rate_factor=0.2,
                                      error_reference="acceleration_vector")
    result = simulate_trial(load_sample_ship_motion(), person, law, duration=120.0, output_rate=30.0)
    exact = response_from_simulation(result)
    rng = np.random.default_rng(1)
    ship = exact.ship.copy()
    ship[:, 9:12] += lowpass(rng.normal(0.0, 0.1, (len(ship), 3)), 30.0, 0.7)
    ship[:, 0:3] += lowpass(rng.normal(0.0, np.radians(0.25), (len(ship), 3)), 30.0, 0.5)
    joint = inverse_dynamics(person, ship, exact.positions, exact.velocities, exact.accelerations)
    angles = SensoryController(person).evaluate_batch(exact.state, ship)[:, 12:16]
    noisy = dataclasses.replace(exact, ship=ship, joint_moments=joint["joint_moments"],
                                reaction_force=joint["reaction_force"], acceleration_angles=angles[:, 2:])
    kwargs = dict(error_reference="acceleration_vector", bootstrap=0)
    assert identify_gains([exact], **kwargs).pitch_gain == pytest.approx(1600.0, rel=0.005)
    naive = identify_gains([noisy], instrument_lags=(0.0, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0), folds=1, **kwargs)
    default = identify_gains([noisy], **kwargs)
    naive_error, default_error = abs(naive.pitch_gain / 1600.0 - 1), abs(default.pitch_gain / 1600.0 - 1)
    assert naive_error > 0.10
    assert default_error < 0.5 * naive_error and default_error < 0.08
    assert default.roll_gain == pytest.approx(1500.0, rel=0.05)


def test_moments_about_a_point_off_the_pivot_are_fitted_with_the_pivot_regressor():
    """The moments are taken about A, the ankles' midpoint; a person's law acts about their own pivot, here
    5 cm ahead of A (quiet standing's CoM is ahead of the ankles). The moment about A carries -r_x F_z in
    pitch, heave-modulated and so correlated with the ship's motion; the normal force's coefficient takes
    it up: the gains to 1 % and the offset to a millimetre."""
    person = human_like(1.75, 78.0, direction=0.0)
    law = SensoryControllerParameters(roll_gain=1500.0, pitch_gain=1600.0, rate_factor=0.2,
                                      error_reference="acceleration_vector")
    result = simulate_trial(load_sample_ship_motion(), person, law, duration=DURATION, output_rate=30.0)
    exact = response_from_simulation(result)
    moments = exact.joint_moments.copy()
    moments[:, 1] -= 0.05 * exact.reaction_force[:, 2]
    fit = identify_gains([dataclasses.replace(exact, joint_moments=moments)], error_reference="acceleration_vector",
                         bootstrap=0)
    assert fit.roll_gain == pytest.approx(1500.0, rel=0.01) and fit.pitch_gain == pytest.approx(1600.0, rel=0.01)
    assert fit.pivot_offset == pytest.approx((0.05, 0.0), abs=0.001)


# ---------------------------------------------------------------------------
# The bundled sample sea trial, from its recordings
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def sample():
    study = sample_study()
    # each trial through process_trial with its NAV, as the pipeline's processing does it, done once for the
    # run's test files (tests/sample_cache.py)
    shared = processed_sample()
    processed = {}
    for trial in study.trials:
        processed.setdefault(trial.subject, []).append((trial, shared[trial_key(trial)]))
    return study, processed


@pytest.fixture(scope="module")
def subject01(sample):
    """The model subject (the package's controller, ship-vertical reference): params, responses, fit."""
    study, processed = sample
    trials = [p for _, p in processed["subject01"]]
    params = personal_parameters(trials, subject_mass(trials).mass)
    responses = [trial_response(p, params) for p in trials]
    return study, processed["subject01"], params, responses, identify_gains(responses, bootstrap=100)


def test_inverse_dynamics_of_the_recordings_is_the_simulated_ankle_moment(subject01):
    """Section 5.3 on the BVH: the ankle moment within 13 % (RMS of its variation) of the simulation's,
    and its mean shifted by the normal force times the ankle's set-back, the model's pivot being in front
    of the ankles' midpoint where the processing puts the ankle. (12 % before the subjects stepped: the
    frames of a step, left out, are the trial's largest sway, so subject01's 45-degree trial has less
    variation to measure its unchanged 3.3 N m error against: 12.1 %.)"""
    study, trials, params, responses, _ = subject01
    for (trial, processed), response in zip(trials, responses):
        truth, series = study.truth(trial)
        t = response.time + truth["clock_offsets_to_true"]["ahrs"]
        true = CubicSpline(series["time"], series["joint_moments"].astype(float), axis=0)(t)[response.valid]
        measured = response.joint_moments[response.valid]
        for axis in (0, 1):
            a, b = measured[:, axis], true[:, axis]
            if b.std() < 10.0:  # the axis the ship hardly moves the person about
                continue
            assert np.std(a - b) < 0.13 * np.std(b), (processed.name, axis)
        R_SP = person_rotation(processed.direction)
        O = np.array(truth["stand_point_O"]) - _ahrs_position()
        set_back = (O - response.deck_point) @ R_SP[:, 0]
        expected = -response.reaction_force[response.valid, 2].mean() * set_back
        assert np.mean(measured[:, 1] - true[:, 1]) == pytest.approx(expected, rel=0.15), processed.name


def _ahrs_position():
    from data_io.synthetic.sample import SAMPLE_RECIPE

    return np.array(SAMPLE_RECIPE.layout.ahrs)


def test_the_model_subjects_gains_are_identified_within_10_percent(subject01):
    study, _, _, _, fit = subject01
    truth = study.subject_truth("subject01")["balance"]
    assert fit.error_reference == truth["error_reference"]
    assert fit.roll_gain == pytest.approx(truth["roll_gain"], rel=0.10)
    assert fit.pitch_gain == pytest.approx(truth["pitch_gain"], rel=0.10)
    assert fit.rate_factor == pytest.approx(truth["rate_factor"], rel=0.15)
    for name in ("roll_gain", "pitch_gain"):
        # the bootstrap's 95 % interval is sampling only: the truth may sit just outside it, by the mass and
        # geometry the processing estimated (0.2 % here), but the estimate is that tight
        low, high = fit.intervals[name]
        assert low < getattr(fit, name) < high and high - low < 0.05 * truth[name], name
        assert min(abs(truth[name] - low), abs(truth[name] - high)) < 0.02 * truth[name] or low < truth[name] < high


def test_the_measured_moment_from_the_insoles_is_the_inverse_dynamics_normal_force_moment(subject01):
    """EXP, measured: the load cell's and the calibrated right insole's normal forces at the two insoles'
    centres of force, ``(q - A) x F_n`` about A, against the same part of the inverse-dynamics reaction
    about A (its moment plus h e_z x F: the shear's moment taken out). On every axis the ship moves the
    person about (ID's variation above 10 N m): r above 0.95 and the RMS difference below 0.4 of ID's
    variation (the insoles' own sensel gains and the automatic ankle placement); the forces within 1.1 N RMS
    of ID's."""
    study, trials, params, responses, _ = subject01
    for (_, processed), r in zip(trials, responses):
        ok = r.valid & np.isfinite(r.measured_normal_force)
        assert ok.mean() > 0.6, processed.name
        R_SP = person_rotation(processed.direction)
        h = r.deck_point[2] - processed.deck_height
        F = r.reaction_force
        normal_part = ((r.ankle_moment + h * np.column_stack((-F[:, 1], F[:, 0], np.zeros(len(F))))) @ R_SP)[:, :2]
        assert np.std(r.measured_normal_force[ok] - F[ok, 2]) < 1.1, processed.name
        for axis in (0, 1):
            a, b = r.measured_moment[ok, axis], normal_part[ok, axis]
            if np.std(b) < 10.0:
                continue
            assert np.corrcoef(a, b)[0, 1] > 0.95, (processed.name, axis)
            assert np.std(a - b) < 0.4 * np.std(b), (processed.name, axis)


def test_the_thesis_method_gives_the_model_subject_m_g_h_not_their_gains(subject01):
    study, _, params, responses, _ = subject01
    truth = study.subject_truth("subject01")
    for estimate, gain in zip(thesis_gains(responses), (truth["balance"]["roll_gain"], truth["balance"]["pitch_gain"])):
        assert estimate.gain == pytest.approx(truth["mgh"], rel=0.2)
        assert estimate.gain < 0.5 * gain


@pytest.mark.slow
def test_identified_gains_predict_a_held_out_trial_better_than_the_thesis_gains(sample):
    """Off-model subject (delay, motor noise, intrinsic damping; acceleration-vector reference): fitted on
    two trials (equation error, then output error), simulated on the third's recorded ship motion; the RMS
    CoM-angle error against the recording is below the thesis gains' by a third at least. The output-error search
    gets six evaluations, the count of the pipeline's own fallback (``sysid.pipeline.FALLBACK_EVALUATIONS``):
    more move the held-out error no further (the ratios measured are in the README, the suite's time)."""
    study, processed = sample
    trials = [p for _, p in processed["subject02"]]
    params = personal_parameters(trials, subject_mass(trials).mass)
    responses = [trial_response(p, params) for p in trials]
    fit = identify_gains(responses[:2], bootstrap=0)
    assert fit.error_reference == study.subject_truth("subject02")["balance"]["error_reference"]
    refined = refine_by_simulation(responses[:2], fit, max_evaluations=6)
    roll, pitch = thesis_gains(responses[:2])
    thesis = fit.controller().replace(roll_gain=roll.gain, pitch_gain=pitch.gain)
    result, ours = predict_response(responses[2], refined)
    thesis_result, theirs = predict_response(responses[2], thesis)
    assert not result.fell
    assert thesis_result.fell or np.sqrt(np.mean(ours ** 2)) < 0.67 * np.sqrt(np.mean(theirs ** 2))


def test_nav_files_with_jittered_stamps_join_on_one_grid():
    """A logger's next file starts 1.6 ms early (clock jitter): the join resamples it onto the first file's
    grid, exact to the spline (a 0.1 Hz roll to 1e-6 rad), and a real one-sample gap is still refused."""
    from data_io.errors import DataFormatError
    from data_io.instruments.ship_imu import concatenate_motions
    from data_io.ship_motion import ShipMotion
    from data_io.trial_processing import _on_one_grid

    def motion(t):
        w = 2 * np.pi * 0.1
        zeros = np.zeros((len(t), 3))
        angles = np.column_stack((0.05 * np.sin(w * t), 0.0 * t, 0.0 * t))
        return ShipMotion(t, angles, np.column_stack((0.05 * w * np.cos(w * t), 0.0 * t, 0.0 * t)),
                          np.column_stack((-0.05 * w * w * np.sin(w * t), 0.0 * t, 0.0 * t)), zeros)

    first = motion(np.arange(0.0, 60.0, 0.1))
    second = motion(first.time[-1] + 0.1 - 0.0016 + np.arange(0.0, 60.0, 0.1))
    with pytest.raises(DataFormatError):
        concatenate_motions([first, second])
    joined = concatenate_motions(_on_one_grid([first, second]))
    assert np.allclose(np.diff(joined.time), 0.1, rtol=0, atol=1e-9)
    assert np.abs(joined.angles[:, 0] - 0.05 * np.sin(2 * np.pi * 0.1 * joined.time)).max() < 1e-6
    gap = motion(first.time[-1] + 0.2 + np.arange(0.0, 60.0, 0.1))
    with pytest.raises(DataFormatError, match="gap"):
        concatenate_motions(_on_one_grid([first, gap]))
