"""ShipMotionSource: interpolation, analytic harmonics, span errors, AutoDiffXd and Linearize, specific force."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Integrator, Linearize, LinearSystem, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from data_io.frames import GRAVITY
from data_io.sea_state import HarmonicMotion, SeaState, SmallShipParticulars, generate_ship_motion
from data_io.ship_motion import ShipMotion, load_sample_ship_motion
from diagrams.parameters import PendulumParameters
from diagrams.systems.ship_motion_source import (
    OutsideTimeSpanError,
    ShipMotionSource,
    ShipMotionSource_,
    ShipMotionVector,
)
from tests.kinematics_reference import bryant

HARMONIC = HarmonicMotion(
    amplitude=np.array([[0.15, 0.03], [0.05, 0.02], [0.03, 0.01], [0.4, 0.1], [0.6, 0.2], [1.2, 0.3]]),
    frequency=np.array([0.66, 1.1]),
    phase=np.array([[0.1, 2.0], [0.5, 1.0], [1.5, 0.2], [2.5, 0.7], [0.3, 3.0], [1.0, 2.2]]),
    deck_point=np.array([-6.0, 2.0, 1.5]),
)


@pytest.fixture(scope="module")
def recorded():
    """A minute of the bundled sample."""
    sample = load_sample_ship_motion()
    keep = sample.time <= 60.0
    return ShipMotion(
        sample.time[keep], sample.angles[keep], sample.angular_velocity[keep],
        sample.angular_acceleration[keep], sample.acceleration[keep], deck_point=sample.deck_point,
    )  # fmt: skip


def evaluate(system, t):
    context = system.CreateDefaultContext()
    context.SetTime(t)
    return system.get_output_port().Eval(context)


def test_output_port_is_named_and_sized():
    source = ShipMotionSource(HARMONIC)
    assert source.num_output_ports() == 1 and source.num_input_ports() == 0
    port = source.GetOutputPort("ship_motion")
    assert port.size() == 12
    view = ShipMotionVector(evaluate(source, 1.0))
    assert view.roll == evaluate(source, 1.0)[0] and view.accel_z == evaluate(source, 1.0)[11]


def test_spline_source_passes_through_every_sample(recorded):
    source = ShipMotionSource(recorded)
    context = source.CreateDefaultContext()
    port = source.get_output_port()
    samples = recorded.as_vector_array()
    worst = 0.0
    for t, y in zip(recorded.time, samples):
        context.SetTime(t)
        worst = max(worst, np.abs(port.Eval(context) - y).max())
    assert worst <= 1e-12


def test_spline_matches_drakes_not_a_knot_cubic(recorded):
    """Independent implementation: PiecewisePolynomial.CubicWithContinuousSecondDerivatives."""
    source = ShipMotionSource(recorded)
    reference = TrajectorySource(PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        recorded.time, recorded.as_vector_array().T, False))  # fmt: skip
    c1, c2 = source.CreateDefaultContext(), reference.CreateDefaultContext()
    for t in np.random.default_rng(1).uniform(recorded.time[0], recorded.time[-1], 300):
        c1.SetTime(t)
        c2.SetTime(t)
        np.testing.assert_allclose(source.get_output_port().Eval(c1),
                                   reference.get_output_port().Eval(c2), rtol=0, atol=1e-12)  # fmt: skip


def test_spline_between_samples_is_fourth_order_accurate():
    """Cubic interpolation of 10 Hz samples of a smooth motion: error ~ h^4 x^(4) / 384."""
    time = np.arange(0.0, 60.0 + 1e-9, 0.1)
    source = ShipMotionSource(HARMONIC.evaluate(time))
    between = np.arange(5.0, 55.0, 0.1) + 0.037
    exact = HARMONIC.evaluate(between).as_vector_array()
    got = np.array([evaluate(source, t) for t in between])
    scale = np.abs(exact).max(axis=0)
    assert (np.abs(got - exact).max(axis=0) / scale).max() < 1e-5


def test_harmonic_source_is_exact(recorded):
    source = ShipMotionSource(HARMONIC)
    times = np.array([0.0, 1.234, 17.5, 1234.5])
    exact = HARMONIC.evaluate(times).as_vector_array()
    for t, y in zip(times, exact):
        np.testing.assert_allclose(evaluate(source, t), y, rtol=0, atol=1e-13)
    assert source.time_span == (-np.inf, np.inf)


@pytest.mark.parametrize("t", [-0.5, 60.01, 1e6])
def test_outside_the_span_is_an_error_naming_time_and_span(recorded, t):
    source = ShipMotionSource(recorded)
    with pytest.raises(OutsideTimeSpanError) as error:
        evaluate(source, t)
    message = str(error.value)
    assert repr(t) in message and "[0.0, 60.0]" in message


def test_a_time_a_round_off_past_the_span_is_its_end_and_further_is_an_error(recorded):
    """A time summed to the span's end that lands 5e-13 s past the last sample is the span's end; a microsecond
    past it is extrapolation and still refused, by the calc and by the vectorised sample alike."""
    source = ShipMotionSource(recorded)
    summed = 60.0 + 5e-13
    np.testing.assert_array_equal(evaluate(source, summed), evaluate(source, 60.0))
    np.testing.assert_array_equal(evaluate(source, -5e-13), evaluate(source, 0.0))
    np.testing.assert_array_equal(source.sample(np.array([summed, 60.0])), source.sample(np.array([60.0, 60.0])))
    for t in (60.0 + 1e-6, -1e-6):
        with pytest.raises(OutsideTimeSpanError, match="outside the recorded span"):
            evaluate(source, t)
        with pytest.raises(OutsideTimeSpanError, match="outside the recorded span"):
            source.sample(np.array([30.0, t]))


def test_simulating_past_the_span_raises(recorded):
    builder = DiagramBuilder()
    source = builder.AddNamedSystem("ship_motion", ShipMotionSource(recorded))
    integrator = builder.AddNamedSystem("integrator", Integrator(12))
    builder.Connect(source.get_output_port(), integrator.get_input_port())
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(60.0)  # the whole span is fine, up to its last sample
    with pytest.raises(Exception, match="outside the recorded span"):
        simulator.AdvanceTo(61.0)


def _simulate(source_system, plant, scheme, accuracy, end_time):
    builder = DiagramBuilder()
    source = builder.AddSystem(source_system)
    plant = builder.AddSystem(plant)
    builder.Connect(source.get_output_port(), plant.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    integrator = ResetIntegratorFromFlags(simulator, scheme, 1.0)
    integrator.set_target_accuracy(accuracy)
    simulator.AdvanceTo(end_time)
    state = plant.GetMyContextFromRoot(simulator.get_context()).get_continuous_state_vector()
    return state.CopyToVector(), integrator


def test_integrating_the_spline_recovers_the_exact_motion():
    """Integrating the interpolated angular acceleration (RK3, accuracy 1e-9) over 30 s gives
    the exact change of angular velocity of the sampled harmonic motion."""
    time = np.arange(0.0, 30.0 + 1e-9, 0.05)
    motion = HARMONIC.evaluate(time)
    state, _ = _simulate(ShipMotionSource(motion), Integrator(12), "runge_kutta3", 1e-9, 30.0)
    change = motion.angular_velocity[-1] - motion.angular_velocity[0]
    np.testing.assert_allclose(state[6:9], change, atol=1e-6 * np.abs(change).max())


def test_error_control_is_not_defeated_by_kinks():
    """A 1 Hz oscillator driven by the ship motion (RK5, accuracy 1e-8): the cubic spline
    (C2) costs few step rejections; piecewise-linear interpolation of the same samples has a
    kink at every sample and makes the error control reject steps an order of magnitude
    more often and double the derivative evaluations."""
    time = np.arange(0.0, 30.0 + 1e-9, 0.05)
    motion = HARMONIC.evaluate(time)
    wn = 2 * np.pi
    B = np.zeros((2, 12))
    B[1, 0], B[1, 11] = 10.0, 1.0  # driven by roll and vertical acceleration
    oscillator = LinearSystem(np.array([[0.0, 1.0], [-wn**2, -0.2 * wn]]), B, np.eye(2), np.zeros((2, 12)))
    linear = TrajectorySource(PiecewisePolynomial.FirstOrderHold(time, motion.as_vector_array().T))
    _, cubic_run = _simulate(ShipMotionSource(motion), oscillator, "runge_kutta5", 1e-8, 30.0)
    _, linear_run = _simulate(linear, LinearSystem(oscillator.A(), B, np.eye(2), np.zeros((2, 12))),
                              "runge_kutta5", 1e-8, 30.0)  # fmt: skip
    cubic_rejections = cubic_run.get_num_step_shrinkages_from_error_control()
    linear_rejections = linear_run.get_num_step_shrinkages_from_error_control()
    assert linear_rejections > 5 * cubic_rejections, (linear_rejections, cubic_rejections)
    assert linear_run.get_num_derivative_evaluations() > 1.5 * cubic_run.get_num_derivative_evaluations()


def test_scalar_types_and_autodiff_time_gradient(recorded):
    assert ShipMotionSource_[float] is ShipMotionSource
    source = ShipMotionSource(recorded)
    autodiff = source.ToAutoDiffXd()
    assert isinstance(autodiff, ShipMotionSource_[AutoDiffXd])
    context = autodiff.CreateDefaultContext()
    t = 23.456
    context.SetTime(AutoDiffXd(t, np.array([1.0])))
    output = autodiff.get_output_port().Eval(context)
    values = np.array([y.value() for y in output])
    rates = np.array([y.derivatives()[0] for y in output])
    np.testing.assert_allclose(values, evaluate(source, t), atol=1e-15)
    h = 1e-5
    finite = (evaluate(source, t + h) - evaluate(source, t - h)) / (2 * h)
    np.testing.assert_allclose(rates, finite, rtol=1e-6, atol=1e-8)
    # harmonic: AutoDiffXd arithmetic through the analytic sum
    harmonic = ShipMotionSource(HARMONIC).ToAutoDiffXd()
    hc = harmonic.CreateDefaultContext()
    hc.SetTime(AutoDiffXd(t, np.array([1.0])))
    out = harmonic.get_output_port().Eval(hc)
    exact = HARMONIC.evaluate(np.array([t])).as_vector_array()[0]
    np.testing.assert_allclose([y.value() for y in out], exact, atol=1e-13)
    # d(roll)/dt = roll rate, d(omega)/dt = alpha for a body-fixed angular velocity
    np.testing.assert_allclose([y.derivatives()[0] for y in out[3:6]], exact[6:9], atol=1e-12)


def test_closed_loop_style_diagram_converts_and_linearizes(recorded):
    """ToAutoDiffXd on a diagram with the source driving the Kane plant; Linearize of that
    diagram equals Linearize of the plant with its ship input fixed to the source's value."""
    from diagrams.systems.kane_plant import KanePlant
    from diagrams.parameters import single_segment

    params = single_segment()
    builder = DiagramBuilder()
    source = builder.AddNamedSystem("ship_motion", ShipMotionSource(recorded))
    plant = builder.AddNamedSystem("plant", KanePlant(params))
    builder.Connect(source.get_output_port(), plant.get_ship_motion_input_port())
    builder.ExportInput(plant.get_control_input_port(), "control_moments")
    builder.ExportOutput(plant.GetOutputPort("state"), "state")
    diagram = builder.Build()
    assert diagram.ToAutoDiffXd() is not None

    t = 31.7
    context = diagram.CreateDefaultContext()
    context.SetTime(t)
    diagram.get_input_port(0).FixValue(context, np.zeros(12))
    linear = Linearize(diagram, context, equilibrium_check_tolerance=np.inf)

    alone = KanePlant(params)
    alone_context = alone.CreateDefaultContext()
    alone.get_ship_motion_input_port().FixValue(alone_context, evaluate(ShipMotionSource(recorded), t))
    alone.get_control_input_port().FixValue(alone_context, np.zeros(12))
    reference = Linearize(alone, alone_context,
                          input_port_index=alone.get_control_input_port().get_index(),
                          output_port_index=alone.GetOutputPort("state").get_index(),
                          equilibrium_check_tolerance=np.inf)  # fmt: skip
    np.testing.assert_allclose(linear.A(), reference.A(), atol=1e-12)
    np.testing.assert_allclose(linear.B(), reference.B(), atol=1e-12)


def test_generated_realisation_drives_the_source_over_its_whole_span():
    motion = generate_ship_motion(SeaState(2.0, 8.0), SmallShipParticulars(), 30.0, 20.0,
                                  speed=3.0, heading=2.0, seed=2)  # fmt: skip
    source = ShipMotionSource(motion)
    assert source.time_span == (0.0, 30.0)
    np.testing.assert_allclose(evaluate(source, 30.0), motion.as_vector_array()[-1], atol=1e-12)


# --------------------------------------------------------------------------
# Specific-force output (what a plant with translational_input="specific_force" reads)
# --------------------------------------------------------------------------

def _gravity_in_ship_frame(angles, gravity):
    """g1 = R_S0 (0, 0, -g), with the tests' own Bryant matrix."""
    return bryant(angles).T @ np.array([0.0, 0.0, -gravity])


@pytest.mark.parametrize("kind", ["spline", "harmonic"])
def test_specific_force_output_is_acceleration_minus_gravity(recorded, kind):
    """f = a_O - g1 at several times, float and AutoDiffXd ports and the vectorised sample."""
    motion = recorded if kind == "spline" else HARMONIC
    default = ShipMotionSource(motion)
    source = ShipMotionSource(motion, translational_output="specific_force")
    assert source.gravity == GRAVITY == PendulumParameters.__dataclass_fields__["gravity"].default
    times = np.array([0.0, 3.21, 17.5, 42.0, 60.0])
    sampled = source.sample(times)
    for t, row in zip(times, sampled):
        a = evaluate(default, t)
        f = evaluate(source, t)
        np.testing.assert_array_equal(f[:9], a[:9])
        np.testing.assert_allclose(f[9:], a[9:] - _gravity_in_ship_frame(a[:3], GRAVITY),
                                   rtol=0, atol=1e-14 * GRAVITY)
        np.testing.assert_allclose(row, f, rtol=0, atol=1e-13)
    autodiff = source.ToAutoDiffXd()
    context = autodiff.CreateDefaultContext()
    t = 23.456
    context.SetTime(AutoDiffXd(t, np.array([1.0])))
    output = autodiff.get_output_port().Eval(context)
    np.testing.assert_allclose([y.value() for y in output], evaluate(source, t), rtol=0, atol=1e-13)
    h = 1e-5
    finite = (evaluate(source, t + h) - evaluate(source, t - h)) / (2 * h)
    np.testing.assert_allclose([y.derivatives()[0] for y in output], finite, rtol=1e-6, atol=1e-7)


def test_specific_force_of_a_ship_at_rest_is_plus_g_on_the_vertical():
    rest = HarmonicMotion(amplitude=np.zeros((6, 1)), frequency=np.array([1.0]), phase=np.zeros((6, 1)))
    source = ShipMotionSource(rest, translational_output="specific_force", gravity=9.81)
    np.testing.assert_array_equal(evaluate(source, 2.0)[9:], [0.0, 0.0, 9.81])


def test_translational_output_is_checked_and_carried_by_copies():
    with pytest.raises(ValueError, match="translational_output must be one of"):
        ShipMotionSource(HARMONIC, translational_output="specific force")
    source = ShipMotionSource(HARMONIC, translational_output="specific_force", gravity=9.5)
    for other in (source.ToAutoDiffXd(), source.ToAutoDiffXd().ToScalarType[float]()):
        assert (other.translational_output, other.gravity) == ("specific_force", 9.5)
    autodiff = source.ToAutoDiffXd()
    autodiff_context = autodiff.CreateDefaultContext()
    autodiff_context.SetTime(AutoDiffXd(4.0))
    values = [y.value() for y in autodiff.get_output_port().Eval(autodiff_context)]
    np.testing.assert_allclose(values, evaluate(source, 4.0), rtol=0, atol=1e-13)
    assert ShipMotionSource(HARMONIC).translational_output == "acceleration"


def test_default_sample_equals_the_port(recorded):
    times = np.random.default_rng(5).uniform(0.0, 60.0, 50)
    for motion in (recorded, HARMONIC):
        source = ShipMotionSource(motion)
        expected = np.array([evaluate(source, t) for t in times])
        np.testing.assert_allclose(source.sample(times), expected, rtol=0, atol=1e-13)
    with pytest.raises(OutsideTimeSpanError, match="outside the recorded span"):
        ShipMotionSource(recorded).sample(np.array([1.0, 61.0]))


@pytest.mark.parametrize("kind", ["spline", "harmonic"])
def test_specific_force_plant_fed_by_specific_force_source_equals_acceleration_plant(recorded, kind):
    """KanePlant("specific_force") + specific-force source gives the derivatives of
    KanePlant("acceleration") + the default source, to 1e-12 relative."""
    from diagrams.parameters import human_like, CONTROLLED
    from diagrams.systems.kane_plant import KanePlant

    motion = recorded if kind == "spline" else HARMONIC
    params = human_like(free=CONTROLLED)
    pairs = [(KanePlant(params), ShipMotionSource(motion)),
             (KanePlant(params, "specific_force"), ShipMotionSource(motion, translational_output="specific_force",
                                                                    gravity=params.gravity))]
    rng = np.random.default_rng(11)
    for t in (1.5, 12.25, 33.0, 58.9):
        x = rng.normal(0.0, 0.2, 2 * params.num_free)
        tau = rng.normal(0.0, 20.0, 12)
        derivatives = []
        for plant, source in pairs:
            context = plant.CreateDefaultContext()
            context.SetContinuousState(x)
            plant.get_ship_motion_input_port().FixValue(context, evaluate(source, t))
            plant.get_control_input_port().FixValue(context, tau)
            derivatives.append(plant.EvalTimeDerivatives(context).CopyToVector())
        reference, specific = derivatives
        np.testing.assert_allclose(specific, reference, rtol=1e-12, atol=1e-12 * np.abs(reference).max())
