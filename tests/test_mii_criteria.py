"""Graham's criteria, Rice's rate and MII events (diagrams.studies.mii_criteria)."""

import numpy as np
import pytest
from pydrake.systems.primitives import ConstantVectorSource

from data_io.sea_state import SeaState, SmallShipParticulars, ship_motion_harmonics
from diagrams.parameters import GRM3D, human_like
from diagrams.sea_trial import simulate_trial
from diagrams.studies.mii_criteria import (DIRECTIONS, MII_CRITERION_PER_MINUTE, GrahamCriteria, detect_events,
                                           estimator_harmonics, force_estimators, graham_events, level_crossings,
                                           match_events, polygon_margin, rectangle_margin, rice_rate,
                                           spectral_mii_rate, stepping_comparison)
from diagrams.studies.operability import (BaseOfSupportRectangle, OperabilityCase, assess_case, count_interruptions,
                                          reaction_force_person_frame, sole_centre_of_force)

ANKLE = BaseOfSupportRectangle().ankle_height


def _rigid_body_inertia(params):
    """Roll and pitch inertia (kg m^2) of the upright rigid person about its CoM, and its CoM height above O."""
    z, heights = 0.0, []
    for link in params.links:
        heights.append(z + link.com[2])
        z += link.joint_to_joint[2]
    mass = params.total_mass
    z_G = sum(link.mass * h for link, h in zip(params.links, heights)) / mass
    parallel = sum(link.mass * (h - z_G) ** 2 for link, h in zip(params.links, heights))
    return (sum(link.inertia[0] for link in params.links) + parallel,
            sum(link.inertia[1] for link in params.links) + parallel, z_G)


@pytest.mark.parametrize("direction", [0.0, 0.7])
def test_graham_estimators_are_the_rigid_persons_centre_of_force_at_the_sole(direction):
    """With the body's own inertia and the deck-normal VFE, -h (LoFE, LFE) / VFE is the locked plant's CoF.

    The plant (all joints locked) knows nothing of Graham: agreement pins every sign of the estimators
    (roll, pitch, their accelerations, the deck's acceleration, the person's direction) to 1e-6 m, the size
    of the small-angle gravity of 2 mrad angles.
    """
    params = human_like(free=GRM3D, direction=direction)
    ship = np.zeros(12)
    ship[[0, 1, 6, 7, 9, 10, 11]] = (0.002, -0.001, 0.3, -0.2, 0.4, -0.5, 0.3)  # angles, alpha, a_O
    result = simulate_trial(ConstantVectorSource(ship), params, None, duration=0.1)
    cof = sole_centre_of_force(result.ankle_moment_person_frame, reaction_force_person_frame(result),
                               ankle_height=ANKLE)
    I_roll, I_pitch, z_G = _rigid_body_inertia(params)
    h = z_G + ANKLE
    for axis, inertia in ((1, I_roll), (0, I_pitch)):  # the body's P axes are its principal axes
        criteria = GrahamCriteria.for_person(params, ankle_height=ANKLE, vertical_force="deck_normal",
                                             inertia_factor=inertia / (params.total_mass * h**2))
        assert criteria.com_height == pytest.approx(h, rel=1e-15)
        rigid = force_estimators(result.ship_motion, criteria, direction=direction, time=result.time)
        np.testing.assert_allclose(rigid.rigid_centre_of_force[:, axis], cof[:, axis], atol=1e-6)
    assert abs(cof[0, 1]) > 0.01 and abs(cof[0, 0]) > 0.01  # both axes really tested


def test_a_deck_accelerating_to_port_tips_a_person_facing_the_bow_to_the_right():
    motion = np.zeros((3, 12))
    motion[:, 10] = 0.3 * 9.807  # a_Oy: the deck accelerates to port
    estimators = force_estimators(motion, GrahamCriteria(), time=np.array([0.0, 0.1, 0.2]))
    assert np.all(estimators.lateral > 0) and np.all(estimators.rigid_centre_of_force[:, 1] < 0)
    events = graham_events(estimators)
    assert [e.direction for e in events["tipping"]] == ["right"] and events["sliding"] == []
    facing_port = force_estimators(motion, GrahamCriteria(), direction=np.pi / 2, time=np.array([0.0, 0.1, 0.2]))
    assert [e.direction for e in graham_events(facing_port)["tipping"]] == ["backward"]


def test_sliding_needs_the_friction_coefficient():
    motion = np.zeros((2, 12))
    motion[:, 9] = 0.75 * 9.807  # forward: more than mu g
    criteria = GrahamCriteria()
    events = graham_events(force_estimators(motion, criteria, time=np.array([0.0, 0.1])))
    assert [(e.criterion, e.direction) for e in events["sliding"]] == [("sliding", "backward")]
    assert events["sliding"][0].margin == pytest.approx(0.05, abs=1e-12)
    assert not graham_events(force_estimators(motion, GrahamCriteria(friction=0.8), time=np.array([0.0, 0.1])))[
        "sliding"]


def test_published_defaults():
    criteria = GrahamCriteria()
    assert (criteria.lateral_tipping, criteria.longitudinal_tipping, criteria.friction) == (0.25, 0.17, 0.7)
    assert criteria.inertia_factor == pytest.approx(1 / 3) and criteria.vertical_force == "gravity"
    assert criteria.com_height == pytest.approx(human_like().upright_com_height() + 0.039 * 1.75, rel=1e-15)
    assert criteria.stance_half_width == pytest.approx(0.2529, abs=1e-4)
    assert MII_CRITERION_PER_MINUTE == 1.0
    with pytest.raises(ValueError, match="vertical_force"):
        GrahamCriteria(vertical_force="normal")


def _harmonic(hs, *, frequencies=256, heading=np.pi / 2, speed=0.0, seed=3):
    return ship_motion_harmonics(SeaState(hs, 8.0), SmallShipParticulars(), speed=speed, heading=heading, seed=seed,
                                 number_of_frequencies=frequencies, deck_point=np.array([-20.0, 3.0, 4.0]))


def test_estimator_harmonics_are_the_linearised_time_domain_estimators():
    """The spectral path and the time-domain path differ by second-order kinematics only: halving the sea
    halves their relative difference, and at Hs = 0.1 m it is under 3 % of the estimator's RMS."""
    t = np.arange(0.0, 200.0, 0.1)
    errors = []
    for hs in (0.1, 0.2):
        harmonic = _harmonic(hs)
        estimators = force_estimators(harmonic.evaluate(t), direction=0.3)
        w, tipping, _ = estimator_harmonics(harmonic, direction=0.3)
        linear = (np.exp(1j * np.outer(t, w)) @ tipping).real
        exact = np.column_stack((estimators.longitudinal, estimators.lateral))
        errors.append(np.abs(linear - exact).max(axis=0) / exact.std(axis=0))
    assert np.all(errors[0] < 0.03)
    np.testing.assert_allclose(errors[1] / errors[0], 2.0, rtol=0.05)


def test_rice_rate_of_a_known_spectrum():
    """Zero level: the mean zero up-crossing rate sqrt(m2/m0) / 2 pi; a level of 2 sigma: times exp(-2)."""
    assert rice_rate(4.0, 1.0, 0.0) == pytest.approx(0.5 / (2 * np.pi), rel=1e-15)
    assert rice_rate(4.0, 1.0, 4.0) == pytest.approx(0.5 / (2 * np.pi) * np.exp(-2.0), rel=1e-15)
    assert rice_rate(0.0, 0.0, 1.0) == 0.0
    assert level_crossings([0.0, 2.0, 0.0, -2.0, 0.0, 2.0], 1.0) == 3


def test_rice_rate_agrees_with_the_time_domain_count_over_an_hour():
    """One hour of beam seas (2560 wave components, no repeat within the hour): crossings of 1, 1.5 and
    2 standard deviations, and Graham's tipping MIIs, agree with Rice's formula within 10 %."""
    harmonic = _harmonic(3.0, frequencies=2560)
    motion = harmonic.evaluate(np.arange(0.0, 3600.0, 0.1))
    criteria = GrahamCriteria()
    estimators = force_estimators(motion, criteria, direction=0.3)
    w, tipping, _ = estimator_harmonics(harmonic, criteria, direction=0.3)
    power = np.abs(tipping) ** 2 / 2
    m0, m2 = power.sum(axis=0), ((w**2)[:, None] * power).sum(axis=0)
    np.testing.assert_allclose(np.var(np.column_stack((estimators.longitudinal, estimators.lateral)), axis=0), m0,
                               rtol=0.03)
    for k in (1.0, 1.5, 2.0):
        count = level_crossings(estimators.lateral, k * np.sqrt(m0[1]))
        assert count == pytest.approx(3600 * 2 * rice_rate(m0[1], m2[1], k * np.sqrt(m0[1])), rel=0.10)
    spectral = spectral_mii_rate(harmonic, criteria, direction=0.3)
    ratio = estimators.tipping_ratio
    lateral_per_minute = level_crossings(ratio[:, 1], criteria.lateral_tipping) / 60.0
    assert 3.0 < spectral.lateral and lateral_per_minute == pytest.approx(spectral.lateral, rel=0.10)
    assert spectral.total == pytest.approx(spectral.lateral + spectral.longitudinal + spectral.sliding)


def test_events_merge_close_exits_and_count_as_count_interruptions():
    t = np.arange(0, 10, 0.1)
    margin = -np.ones_like(t)
    margin[10:13] = [0.01, 0.03, 0.02]  # one exit, peak at 1.1 s
    margin[14:15] = 0.05  # re-exit 0.4 s after the first one started: the same event, now its peak
    margin[60:62] = 0.02
    direction = np.full(t.size, 2)
    direction[14] = 3
    events = detect_events(t, margin, direction, criterion="model")
    assert len(events) == 2 == count_interruptions(t, margin <= 0)
    first = events[0]
    assert (first.start, first.end, first.time, first.direction, first.margin) == (
        pytest.approx(1.0), pytest.approx(1.4), pytest.approx(1.4), "right", 0.05)
    assert len(detect_events(t, margin, direction, criterion="model", min_separation=0.1)) == 3


def test_a_square_polygon_has_the_rectangles_margins():
    square = np.array([[0.2, -0.15], [0.2, 0.15], [-0.1, 0.15], [-0.1, -0.15]])
    points = np.array([[0.0, 0.0], [0.25, 0.0], [0.0, -0.2], [0.3, 0.2], [-0.05, 0.1], [-0.2, 0.0]])
    rect, rect_side = rectangle_margin(points, forward=0.2, backward=0.1, half_width=0.15)
    poly, poly_side = polygon_margin(points, square)
    np.testing.assert_allclose(poly, rect, atol=1e-15)
    np.testing.assert_allclose(rect, [-0.1, 0.05, 0.05, np.hypot(0.1, 0.05), -0.05, 0.1], atol=1e-15)
    outside = rect > 0
    assert [DIRECTIONS[k] for k in rect_side[outside]] == ["forward", "right", "forward", "backward"]
    assert np.array_equal(rect_side[outside][[0, 1, 3]], poly_side[outside][[0, 1, 3]])


def test_matching_is_one_to_one_within_the_window():
    match = match_events([10.0, 20.0, 21.0, 40.0], [10.8, 21.5, 30.0], window=(-0.5, 2.0))
    assert match.hits == ((10.0, 10.8), (20.0, 21.5)) and match.misses == (30.0,)
    assert match.false_alarms == (21.0, 40.0)
    assert match.hit_rate == pytest.approx(2 / 3) and match.precision == pytest.approx(0.5)
    with pytest.raises(ValueError, match="earliest <= latest"):
        match_events([], [], window=(1.0, 0.0))


def _step(time, at, *, shift, duration=0.4):
    """A smooth step of one foot starting at ``at`` s: (N, 3) displacement reaching ``shift`` (3,) m."""
    s = np.clip((time - at) / duration, 0.0, 1.0)
    return (3 * s**2 - 2 * s**3)[:, None] * np.asarray(shift, float)


def test_predicted_miis_against_synthetic_stepping_hits_misses_and_false_alarms():
    """A trial whose truth is known: the model's MIIs in a rough beam sea, and a motion capture whose
    person steps 0.6 s after three of them (then steps back), once when the model predicts nothing, and
    not at the others."""
    outcome = assess_case(OperabilityCase(significant_wave_height=4.0, heading=np.pi / 2), duration=60.0)
    predicted = [e.start for e in outcome.events]
    apart = [t for t in predicted if min([abs(t - p) for p in predicted if p != t] + [np.inf]) > 3.0]
    stepped = apart[:3]
    assert len(stepped) == 3 and len(predicted) > 3
    quiet = next(t for t in np.arange(5.0, 55.0, 0.5) if min(abs(t - p) for p in predicted) > 4.0)
    time = np.arange(0.0, 60.0, 0.01)
    left = np.tile([0.0, 0.1, 0.07], (time.size, 1))
    right = np.tile([0.0, -0.1, 0.07], (time.size, 1))
    for t in stepped:
        left += _step(time, t + 0.6, shift=(0.0, 0.15, 0.0)) - _step(time, t + 1.6, shift=(0.0, 0.15, 0.0))
    right += _step(time, quiet, shift=(0.1, -0.1, 0.0)) - _step(time, quiet + 1.0, shift=(0.1, -0.1, 0.0))
    match, steps = stepping_comparison(outcome.events, time, left, right)
    assert len(steps) == 4  # the steps back are recoveries, not MIIs
    assert [h[0] for h in match.hits] == stepped
    assert len(match.misses) == 1 and abs(match.misses[0] - quiet) < 0.5
    assert list(match.false_alarms) == [t for t in predicted if t not in stepped]
