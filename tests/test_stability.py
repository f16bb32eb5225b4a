"""Stability analysis along trials (thesis section 5.7)."""

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from data_io.ship_motion import load_sample_ship_motion
from diagrams.systems.controllers import PSM3DController, SensoryController, SensoryControllerParameters
from diagrams.parameters import PSM3D, human_like, single_segment
from diagrams.sea_trial import simulate_trial
from diagrams.studies.stability import (ClosedLoopLinearizer, compare_with_thesis_method, design_lqr, linearization_terms,
                                linearize_closed_loop, stability_along_trial, thesis_linearization,
                                track_eigenvalues)


@pytest.fixture(scope="module")
def sample_motion():
    return load_sample_ship_motion()


def _matched_relative_difference(a, b):
    rows, cols = linear_sum_assignment(np.abs(a[:, None] - b[None, :]))
    return np.max(np.abs(a[rows] - b[cols]) / np.abs(b[cols]))


def test_thesis_method_matches_drake_at_the_upright_equilibrium():
    params = human_like()
    controller = SensoryController(params)
    x, ship = np.zeros(14), np.zeros(12)
    exact = np.linalg.eigvals(linearize_closed_loop(params, controller, x, ship))
    thesis = np.linalg.eigvals(thesis_linearization(params, controller, x, ship))
    assert _matched_relative_difference(thesis, exact) < 1e-6


def test_kane_and_multibody_linearizations_agree(sample_motion):
    params = human_like(direction=0.5)
    controller = SensoryController(params)
    result = simulate_trial(sample_motion, params, SensoryControllerParameters(), duration=10.0)
    x = np.concatenate((result.positions[-1], result.velocities[-1]))
    kane = linearize_closed_loop(params, controller, x, result.ship_motion[-1], plant="kane")
    mbp = linearize_closed_loop(params, controller, x, result.ship_motion[-1], plant="multibody")
    np.testing.assert_allclose(kane, mbp, rtol=0, atol=1e-8 * np.abs(mbp).max())


def test_dropped_terms_account_exactly_for_the_difference_along_a_trajectory(sample_motion):
    params = human_like()
    controller = SensoryController(params)
    result = simulate_trial(sample_motion, params, SensoryControllerParameters(), duration=20.0)
    for k in (500, 1200, 1999):
        x = np.concatenate((result.positions[k], result.velocities[k]))
        terms = linearization_terms(params, controller, x, result.ship_motion[k])
        drake = linearize_closed_loop(params, controller, x, result.ship_motion[k])
        np.testing.assert_allclose(terms["full"], drake, rtol=0, atol=1e-10 * np.abs(drake).max())
        # the thesis' matrix really differs there, and mostly through the bias terms
        assert np.linalg.norm(terms["bias"]) > 1e-3 * np.linalg.norm(drake)
    comparison = compare_with_thesis_method(result, controller, interval=5.0)
    assert np.max(comparison["thesis_vs_exact"]) > 1e-5
    assert np.all(comparison["with_bias"] <= comparison["thesis_vs_exact"] + 1e-12)


def test_single_link_psm3d_linearization_matches_the_hand_derived_roots():
    """Roots of I s^2 + c s + (k - m g h) = 0 per axis for the PSM3D controller."""
    params = single_segment(free=PSM3D)
    k, c = (1200.0, 1500.0), (300.0, 350.0)
    controller = PSM3DController(params, stiffness=k, damping=c)
    A = linearize_closed_loop(params, controller, np.zeros(4), np.zeros(12))
    eig = np.linalg.eigvals(A)
    # inertia about the ankle and gravity stiffness, from the parameter object
    z, I_axes, mgh = 0.0, np.zeros(2), 0.0
    for link in params.links:
        zc = z + link.com[2]
        I_axes += np.array(link.inertia[:2]) + link.mass * zc**2
        mgh += link.mass * params.gravity * zc
        z += link.joint_to_joint[2]
    expected = np.concatenate([np.roots([I_axes[a], c[a], k[a] - mgh]) for a in range(2)])
    assert _matched_relative_difference(eig, expected) < 1e-9


def test_published_controller_is_stable_along_the_sample_trial(sample_motion):
    params = human_like()
    controller = SensoryController(params)
    result = simulate_trial(sample_motion, params, SensoryControllerParameters(), duration=120.0)
    analysis = stability_along_trial(result, controller)
    assert analysis.time.size == 241
    assert analysis.stable_throughout
    rows = analysis.summary()
    assert len(rows) == 14
    # conjugate pairing is explicit and symmetric
    partners = analysis.partners
    assert np.all(partners[partners] == np.arange(14))
    mode = analysis.least_damped_mode()
    assert mode["eigenvalue"].real == pytest.approx(analysis.margin.max())
    assert max(mode["participation"].values()) == pytest.approx(1.0)


def test_reduced_gains_go_unstable_before_the_fall(sample_motion):
    params = human_like()
    mgh = params.total_mass * params.gravity * params.upright_com_height()
    gains = SensoryControllerParameters(roll_gain=0.9 * mgh, pitch_gain=0.9 * mgh)
    result = simulate_trial(sample_motion, params, gains, duration=60.0)
    assert result.fall is not None
    analysis = stability_along_trial(result, SensoryController(params, gains))
    before = analysis.time < result.fall.time - 1.0
    assert np.any(analysis.margin[before] > 0)


def test_eigenvalue_tracking_follows_branches_through_a_crossing():
    t = np.linspace(0, 1, 50)
    a, b = -1 - 2 * t, -3 + 2 * t  # cross at t = 0.5
    ev = np.stack([np.where(a < b, a, b), np.where(a < b, b, a)], axis=1)  # sorted: branches swap
    tracked = track_eigenvalues(ev)
    d = np.abs(np.diff(tracked, axis=0)).max()
    assert d < 0.1  # smooth: the swap of the sorted order is undone
    np.testing.assert_allclose(tracked[0].real, [b[0], a[0]])  # starts in sort order
    np.testing.assert_allclose(tracked[-1].real, [b[-1], a[-1]])  # ends on the same branches


def test_open_loop_plant_is_controllable_and_lqr_balances_it(sample_motion):
    params = human_like()
    design = design_lqr(params)
    assert design.controllability_rank == 14
    assert design.closed_loop_eigenvalues.real.max() < 0
    result = simulate_trial(sample_motion, params, design.controller, duration=20.0)
    assert result.fall is None
    assert np.degrees(np.abs(result.com_angles).max()) < 5.0


def test_linearizer_reuses_one_diagram_for_many_points():
    params = human_like()
    lin = ClosedLoopLinearizer(params, SensoryController(params))
    A0 = lin(np.zeros(14), np.zeros(12))
    ship = np.zeros(12)
    ship[0] = 0.05
    A1 = lin(np.zeros(14), ship)
    assert not np.allclose(A0, A1)
    np.testing.assert_allclose(lin(np.zeros(14), np.zeros(12)), A0)
