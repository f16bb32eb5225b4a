"""The compiled engine and the batch path against the Drake diagram and Simulator (the reference)."""

import numpy as np
import pytest

from data_io.ship_motion import load_sample_ship_motion
from diagrams.parameters import PSM3D, four_equal_links, human_like
from diagrams.sea_trial import IntegratorSettings, TrialSpec, simulate_batch, simulate_trial
from diagrams.systems.controllers import PSM3DController, SensoryControllerParameters

TIGHT = IntegratorSettings(accuracy=1e-11)


@pytest.fixture(scope="module")
def motion():
    return load_sample_ship_motion()


@pytest.fixture(scope="module")
def specs(motion):
    """Three persons: published gains, the acceleration reference at 90 degrees, and gains of
    0.8 m g h that fall (at about 7 s)."""
    mgh = 721.0
    cases = [(0.0, SensoryControllerParameters()),
             (np.pi / 2, SensoryControllerParameters(error_reference="acceleration_vector", roll_gain=1500.0,
                                                     pitch_gain=1200.0)),
             (np.pi / 4, SensoryControllerParameters(roll_gain=0.8 * mgh, pitch_gain=0.8 * mgh))]
    return [TrialSpec(motion, human_like(direction=d), g, duration=12.0, integrator=TIGHT) for d, g in cases]


@pytest.fixture(scope="module")
def batch(specs):
    return simulate_batch(specs)


def test_batch_is_the_single_compiled_trial_bitwise(specs, batch):
    for spec, b in zip(specs, batch):
        c = simulate_trial(spec.ship_motion, spec.params, spec.controller, duration=spec.duration,
                           integrator=spec.integrator, engine="compiled")
        assert np.array_equal(b.time, c.time) and np.array_equal(b.positions, c.positions)
        assert np.array_equal(b.ankle_moment, c.ankle_moment)
        assert b.fall == c.fall


@pytest.mark.slow
def test_compiled_engine_matches_drake_to_a_micro_degree_including_a_fall(specs, batch):
    """Issue bar: 1e-6 degree and 1e-6 N m against simulate_trial's Drake run, several trials, one falling."""
    falls = 0
    for spec, b in zip(specs, batch):
        d = simulate_trial(spec.ship_motion, spec.params, spec.controller, duration=spec.duration,
                           integrator=spec.integrator, engine="drake")
        assert (b.fall is None) == (d.fall is None)
        if d.fall is not None:
            falls += 1
            assert b.fall.reason == d.fall.reason == "com_angle"
            assert b.fall.time == pytest.approx(d.fall.time, abs=2e-3)
        N = min(b.time.size, d.time.size)
        assert abs(b.time.size - d.time.size) <= 1
        np.testing.assert_array_equal(b.time[:N], d.time[:N])
        assert np.degrees(np.abs(b.positions[:N] - d.positions[:N]).max()) < 1e-6
        assert np.abs(b.ankle_moment[:N] - d.ankle_moment[:N]).max() < 1e-6
        assert np.abs(b.reaction_force[:N] - d.reaction_force[:N]).max() < 1e-6
    assert falls == 1


def test_default_engine_is_compiled_and_close_to_drake_at_the_default_accuracy(motion):
    """At accuracy 1e-4 both engines are RK3 with error control: the angles agree to the
    integration error (a thousandth of the swing), and the compiled one is the default."""
    params = human_like(direction=np.radians(60.0))
    auto = simulate_trial(motion, params, duration=20.0)
    compiled = simulate_trial(motion, params, duration=20.0, engine="compiled")
    drake = simulate_trial(motion, params, duration=20.0, engine="drake")
    assert np.array_equal(auto.positions, compiled.positions)
    swing = np.ptp(drake.positions, axis=0).max()
    assert np.abs(compiled.positions - drake.positions).max() < 1e-3 * swing


@pytest.mark.slow
def test_psm3d_and_a_locking_pattern_of_its_own(motion):
    """Another controller kind and pattern: the single rigid link on the ankle (PSM3D)."""
    params = four_equal_links(free=PSM3D)
    controller = PSM3DController(params, stiffness=(9000.0, 9000.0), damping=(800.0, 800.0))
    compiled = simulate_trial(motion, params, controller, duration=10.0, integrator=TIGHT, engine="compiled")
    drake = simulate_trial(motion, params, controller, duration=10.0, integrator=TIGHT, engine="drake")
    assert compiled.fall is None and drake.fall is None
    assert np.degrees(np.abs(compiled.positions - drake.positions).max()) < 1e-6
    scale = np.abs(drake.control_moments).max()  # about 180 N m
    np.testing.assert_allclose(compiled.control_moments, drake.control_moments, rtol=0, atol=1e-8 * scale)


def test_compiled_engine_refuses_what_it_cannot_run_by_name(motion):
    from pydrake.systems.primitives import ConstantVectorSource
    params = human_like()
    with pytest.raises(ValueError, match="plant 'multibody'"):
        simulate_trial(motion, params, duration=1.0, plant="multibody", engine="compiled")
    with pytest.raises(ValueError, match="not a recorded ShipMotion"):
        simulate_trial(ConstantVectorSource(np.zeros(12)), params, duration=1.0, engine="compiled")
    with pytest.raises(ValueError, match="stop_condition"):
        simulate_trial(motion, params, duration=1.0, engine="compiled", stop_condition=lambda x: False)
    with pytest.raises(ValueError, match="engine must be one of"):
        simulate_trial(motion, params, duration=1.0, engine="fast")
    with pytest.raises(TypeError, match="trial 0: expected a TrialSpec"):
        simulate_batch([(motion, params)])


@pytest.mark.parametrize("case", ["sensory", "sensory_absolute_rates", "psm3d"])
def test_closed_loop_derivative_is_the_kernels_composed_bitwise(motion, case):
    """The compiled loop computes a state's rotations once for controller and plant and skips the
    plant's reaction outputs; its derivative is the public kernels' composition, bit for bit."""
    from diagrams.sea_trial import make_ship_motion_source
    from diagrams.systems import closed_loop_kernel as clk
    from diagrams.systems import controller_kernels as ck
    from diagrams.systems.controllers import SensoryController
    from diagrams.systems.kane_plant import KaneModel

    if case == "psm3d":
        params = four_equal_links(free=PSM3D)
        controller = PSM3DController(params, stiffness=(9000.0, 9000.0), damping=(800.0, 800.0))
    else:
        params = human_like(direction=0.3)
        rates = "absolute" if case == "sensory_absolute_rates" else "relative_to_ship"
        controller = SensoryController(params, SensoryControllerParameters(error_rates=rates))
    model = KaneModel(params)
    n = model.n
    kind, cf, ci = controller.closed_loop_parameters()
    knots, coefficients = make_ship_motion_source(motion, params).spline_coefficients()
    work = clk._workspace(n)
    rng = np.random.default_rng(3)
    for t in (1.0, 7.3, 40.0):
        x = rng.normal(scale=0.05, size=2 * n)
        xdot = np.empty(2 * n)
        assert clk._derivatives(t, x, coefficients, knots, n, model.mass, model.com, model.qvec, model.inertia,
                                params.gravity, model.R12, model.free, model.mode, model.translational,
                                params.direction, kind, cf, ci, work, xdot)
        ship = np.empty(12)
        clk.spline_value(coefficients, knots, t, np.zeros(1, np.int64), ship, 0)
        z = np.concatenate((x, ship))
        if kind == clk.SENSORY:
            tau = ck.sensory_control(z, n, model.free, model.mode, model.mass, model.com, model.qvec,
                                     params.gravity, model.R12, params.direction, model.translational, cf[0:7],
                                     cf[7:14], cf[14], cf[15], ci[1] == 1, np.empty(ck.SENSORY_OUTPUTS))[:12]
        else:
            tau = ck.psm3d_control(z, n, model.free, model.mode, model.mass, model.com, model.qvec, model.R12,
                                   cf[0:4], np.empty(12))
        expected = model.evaluate(x[:n], x[n:], ship, tau)
        np.testing.assert_array_equal(xdot, expected[:2 * n])
        at = model.slices["com_position"]
        np.testing.assert_array_equal(work[7][at], expected[at])
