"""The weighted vertical of the sensory law, e = theta_CoM - w phi (diagrams.systems.controllers):
its two ends are the thesis' two references on every engine, and between them the statics holds."""

import numpy as np
import pytest

from data_io.errors import ParameterError
from data_io.ship_motion import load_sample_ship_motion
from diagrams.parameters import human_like
from diagrams.sea_trial import simulate_trial
from diagrams.studies.stability import linearize_closed_loop
from diagrams.systems import closed_loop_kernel as clk
from diagrams.systems.controllers import SensoryController, SensoryControllerParameters
from diagrams.systems.kane_plant import KaneModel
from diagrams.sea_trial import make_ship_motion_source
from tests.test_sea_trial import static_lean

REFERENCES = {0.0: "ship_vertical", 1.0: "acceleration_vector"}


def _random_case(rng, n, size):
    states = rng.normal(scale=0.05, size=(size, 2 * n))
    ships = rng.normal(scale=0.05, size=(size, 12))
    ships[:, 9:12] = rng.normal(scale=1.0, size=(size, 3))  # the deck's acceleration, m/s^2
    return states, ships


@pytest.mark.parametrize("weight", [0.0, 1.0])
def test_the_ends_of_the_weight_are_the_two_references_exactly(weight):
    """Every output of the law (kernel through the TemplateSystem, and the closed loop's parameters) with
    w = 0 / 1 equals the ship-vertical / acceleration-vector law's, on random persons, states, ship motions."""
    rng = np.random.default_rng(int(weight) + 11)
    for _ in range(3):
        params = human_like(height=rng.uniform(1.5, 1.95), mass=rng.uniform(50, 110),
                            direction=rng.uniform(-np.pi, np.pi))
        gains = dict(roll_gain=rng.uniform(700, 3000), pitch_gain=rng.uniform(700, 3000),
                     rate_factor=rng.uniform(0.05, 0.5),
                     error_rates=("relative_to_ship", "absolute")[int(rng.integers(2))])
        reference = SensoryControllerParameters(error_reference=REFERENCES[weight], **gains)
        # the label disagrees on purpose: the weight decides
        weighted = SensoryControllerParameters(error_reference=REFERENCES[1.0 - weight], sensory_weight=weight,
                                               **gains)
        assert weighted.weight == reference.weight == weight
        states, ships = _random_case(rng, params.num_free, 50)
        a = SensoryController(params, reference).evaluate_batch(states, ships)
        b = SensoryController(params, weighted).evaluate_batch(states, ships)
        np.testing.assert_array_equal(a, b)
        ka, fa, ia = SensoryController(params, reference).closed_loop_parameters()
        kb, fb, ib = SensoryController(params, weighted).closed_loop_parameters()
        assert ka == kb and fa[15] == fb[15] == weight
        np.testing.assert_array_equal(fa, fb)


def test_an_intermediate_weight_is_linear_between_the_ends_on_every_path():
    """The ankle's moments are linear in w (k e = k theta - k w phi): the kernel's, the compiled closed
    loop's derivative and Drake's linearization at w are the ends' mixed (1 - w, w)."""
    rng = np.random.default_rng(5)
    params = human_like(direction=0.7)
    gains = SensoryControllerParameters(roll_gain=1500.0, pitch_gain=1800.0)
    n = params.num_free
    w = float(rng.uniform(0.2, 0.8))
    laws = [gains.replace(sensory_weight=v) for v in (0.0, 1.0, w)]
    states, ships = _random_case(rng, n, 30)
    m0, m1, mw = (SensoryController(params, law).evaluate_batch(states, ships)[:, :12] for law in laws)
    np.testing.assert_allclose(mw, (1 - w) * m0 + w * m1, rtol=0, atol=1e-9 * np.abs(m0).max())
    # the compiled closed loop: its derivative honours the weight
    motion = load_sample_ship_motion()
    knots, coefficients = make_ship_motion_source(motion, params).spline_coefficients()
    model = KaneModel(params)
    work = clk._workspace(n)
    x = states[0]
    xdots = []
    for law in laws:
        kind, cf, ci = SensoryController(params, law).closed_loop_parameters()
        xdot = np.empty(2 * n)
        assert clk._derivatives(12.3, x, coefficients, knots, n, model.mass, model.com, model.qvec, model.inertia,
                                params.gravity, model.R12, model.free, model.mode, model.translational,
                                params.direction, kind, cf, ci, work, xdot)
        xdots.append(xdot)
    # accelerations are linear in the moments, so in w
    np.testing.assert_allclose(xdots[2], (1 - w) * xdots[0] + w * xdots[1], rtol=0,
                               atol=1e-9 * np.abs(xdots[0]).max())
    assert np.abs(xdots[1] - xdots[0]).max() > 1e-3  # and the weight matters there
    # Drake's linearization (AutoDiffXd through the TemplateSystem): A is linear in w too
    ship = ships[0]
    A = [linearize_closed_loop(params, law, x, ship) for law in laws]
    np.testing.assert_allclose(A[2], (1 - w) * A[0] + w * A[1], rtol=0, atol=1e-7 * np.abs(A[0]).max())
    assert np.abs(A[1] - A[0]).max() > 1.0


@pytest.mark.parametrize("axis, weight, gain", [(0, 0.35, 1300.0), (1, 0.7, 1000.0), (0, 0.55, 2200.0)])
def test_weighted_vertical_leans_as_the_statics_says(axis, weight, gain):
    """A statically tilted deck: k (e - w phi) = m g h (e - phi) gives e = (w k - m g h) / (k - m g h) phi."""
    law = SensoryControllerParameters(roll_gain=gain, pitch_gain=gain, sensory_weight=weight)
    _, phi, e, mgh = static_lean(human_like(), law, axis)
    expected = (weight * gain - mgh) / (gain - mgh) * phi
    assert e == pytest.approx(expected, rel=0.01)
    # and neither end's lean: the weight moves it by more than the tolerance
    assert abs(expected - phi) > 0.1 * abs(phi) and abs(expected + mgh / (gain - mgh) * phi) > 0.1 * abs(phi)


def test_the_compiled_and_drake_engines_agree_at_an_intermediate_weight():
    params = human_like(direction=np.radians(45.0))
    law = SensoryControllerParameters(roll_gain=1400.0, pitch_gain=1600.0, sensory_weight=0.6)
    motion = load_sample_ship_motion()
    a = simulate_trial(motion, params, law, duration=8.0, engine="compiled")
    b = simulate_trial(motion, params, law, duration=8.0, engine="drake")
    assert a.fall is None and b.fall is None
    scale = np.abs(a.com_angles).max()
    np.testing.assert_allclose(np.interp(b.time, a.time, a.com_angles[:, 0]), b.com_angles[:, 0], atol=0.02 * scale)
    np.testing.assert_allclose(np.interp(b.time, a.time, a.com_angles[:, 1]), b.com_angles[:, 1], atol=0.02 * scale)


@pytest.mark.parametrize("bad", [-0.1, 1.2, float("nan")])
def test_a_weight_outside_zero_to_one_is_refused(bad):
    with pytest.raises(ParameterError, match="sensory_weight"):
        SensoryControllerParameters(sensory_weight=bad)
