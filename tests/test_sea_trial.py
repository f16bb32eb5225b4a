"""Closed-loop trials: the lean law, stability on the sample motion, falls."""

import contextlib
import subprocess
import sys

import numpy as np
import pytest
from pydrake.systems.primitives import ConstantVectorSource

from data_io.ship_motion import load_sample_ship_motion
from diagrams.systems.controllers import SensoryControllerParameters
from diagrams.parameters import human_like
from diagrams.sea_trial import IntegratorSettings, MakeSeaTrialDiagram, simulate_trial


@pytest.fixture(scope="module")
def sample_motion():
    return load_sample_ship_motion()


def static_lean(params, law, axis: int, tilt: float = 0.004):
    """A statically tilted deck (``tilt`` rad of ship roll, axis 0, or pitch, axis 1) for 40 s: the trial,
    the acceleration-vector angle phi (checked to be -tilt), the CoM angle e it settles at and m g h (the
    CoM's final distance from the ankle)."""
    ship = np.zeros(12)
    ship[axis] = tilt
    result = simulate_trial(ConstantVectorSource(ship), params, law, duration=40.0)
    assert result.fall is None
    phi = result.acceleration_angles[-1, axis]
    assert phi == pytest.approx(-tilt, rel=1e-9)
    h = np.linalg.norm(result.com_position[-1])
    return result, phi, result.com_angles[-1, axis], params.total_mass * params.gravity * h


@pytest.mark.parametrize("axis", [0, 1])
def test_quasi_static_lean_law(axis):
    """Published controller (ship-vertical reference): e = -m g h / (k - m g h) * phi."""
    k = 1100.0
    result, phi, e, mgh = static_lean(human_like(), SensoryControllerParameters(roll_gain=k, pitch_gain=k), axis)
    assert e == pytest.approx(-mgh / (k - mgh) * phi, rel=0.005)  # issue bar 5 %; measured 0.007 %
    # and it has settled: the last 5 s move by under 1 % of the lean
    late = result.com_angles[result.time > 35.0, axis]
    assert np.ptp(late) < 0.01 * abs(e)


def test_acceleration_vector_reference_aligns_the_com_with_the_apparent_vertical():
    params = human_like()
    gains = SensoryControllerParameters(error_reference="acceleration_vector")
    ship = np.zeros(12)
    ship[0] = 0.01
    result = simulate_trial(ConstantVectorSource(ship), params, gains, duration=40.0)
    assert result.com_angles[-1, 0] == pytest.approx(result.acceleration_angles[-1, 0], rel=0.02)


@pytest.mark.slow
def test_published_controller_stays_upright_on_the_sample_at_three_directions(sample_motion):
    for direction in (0.0, 45.0, 90.0):
        params = human_like(direction=np.radians(direction))
        result = simulate_trial(sample_motion, params, SensoryControllerParameters())
        assert result.fall is None, f"fell at {direction} deg: {result.fall}"
        assert result.time[-1] == pytest.approx(sample_motion.time[-1])
        # bounded: the lean stays well inside the fall limit
        assert np.degrees(np.abs(result.com_angles).max()) < 45.0
        if direction == 0.0:
            # the lean law makes the CoM anti-correlated with the acceleration angle (roll dominates at 0 deg)
            assert result.correlation("person")["roll"] < -0.5


def test_acceleration_reference_correlates_positively_on_the_sample(sample_motion):
    params = human_like()
    result = simulate_trial(sample_motion, params, SensoryControllerParameters(error_reference="acceleration_vector"),
                            duration=120.0)
    r = result.correlation("person")
    assert r["roll"] > 0.5 and r["pitch"] > 0.3
    assert set(result.correlation("inertial")) == {"roll", "pitch"}


def test_gains_below_m_g_h_fall_and_the_result_says_when(sample_motion):
    params = human_like()
    mgh = params.total_mass * params.gravity * params.upright_com_height()
    gains = SensoryControllerParameters(roll_gain=0.8 * mgh, pitch_gain=0.8 * mgh)
    result = simulate_trial(sample_motion, params, gains, duration=60.0)
    assert result.fall is not None
    assert result.fall.reason in ("com_angle", "integrator_failure")
    assert 0.0 < result.fall.time < 60.0
    assert result.time[-1] <= result.fall.time + 1e-9
    if result.fall.reason == "com_angle":
        assert result.fall.com_angle >= np.radians(60.0) - 1e-6


def test_trial_result_reports_reactions_consistent_with_weight(sample_motion):
    params = human_like()
    result = simulate_trial(sample_motion, params, SensoryControllerParameters(), duration=20.0)
    # mean vertical reaction: the weight, within the deck's heave-acceleration fluctuation
    assert np.mean(result.reaction_force[:, 2]) == pytest.approx(params.total_mass * params.gravity, rel=0.05)
    assert result.control_moments.shape == (result.time.size, 12)


def test_diagram_has_named_systems_and_ports(sample_motion):
    params = human_like()
    diagram = MakeSeaTrialDiagram(params, sample_motion, SensoryControllerParameters())
    for name in ("ship_motion", "plant", "controller"):
        assert diagram.HasSubsystemNamed(name)
    for port in ("state", "control_moments", "reaction_force", "ankle_moment", "com_position", "ship_motion"):
        assert diagram.HasOutputPort(port)
    assert diagram.ToAutoDiffXdMaybe() is not None


def test_bad_requests_are_named():
    params = human_like()
    with pytest.raises(ValueError, match="initial_state must have 14"):
        simulate_trial(ConstantVectorSource(np.zeros(12)), params, duration=1.0, initial_state=np.zeros(3))
    with pytest.raises(ValueError, match="plant must be one of"):
        simulate_trial(ConstantVectorSource(np.zeros(12)), params, duration=1.0, plant="matlab")


def nrmse_percent(reference, validated):
    """Eq. 4.68: RMS difference over the validated set's range, in percent."""
    return 100.0 * np.sqrt(np.mean((reference - validated) ** 2)) / (validated.max() - validated.min())


@pytest.mark.slow
def test_kane_and_multibody_diagrams_give_the_same_trajectories(sample_motion):
    params = human_like(direction=np.radians(45.0))
    settings = IntegratorSettings(scheme="runge_kutta3", fixed_step=True, max_step=1e-3)
    results = [simulate_trial(sample_motion, params, SensoryControllerParameters(), duration=8.0, plant=plant,
                              integrator=settings) for plant in ("kane", "multibody")]
    kane, mbp = results
    assert kane.fall is None and mbp.fall is None
    np.testing.assert_allclose(kane.time, mbp.time)
    for i, name in enumerate(kane.position_names):
        assert nrmse_percent(mbp.positions[:, i], kane.positions[:, i]) < 1e-4, name


@pytest.mark.slow
@pytest.mark.parametrize("plant, engine", [("kane", "drake"), ("multibody", "drake"), ("kane", "compiled")])
def test_specific_force_and_acceleration_conventions_give_the_same_trial(sample_motion, plant, engine):
    """The source produces what the plant reads: a specific-force plant fed by simulate_trial
    sees f = a_O - g, so the person moves as with the acceleration convention (to the
    integration error: the two sums round differently and the steps adapt to them)."""
    params = human_like(direction=np.radians(30.0))
    gains = SensoryControllerParameters(error_reference="acceleration_vector")
    tight = IntegratorSettings(accuracy=1e-10)
    runs = {convention: simulate_trial(sample_motion, params, gains, duration=8.0, plant=plant, engine=engine,
                                       integrator=tight, translational_input=convention)
            for convention in ("acceleration", "specific_force")}
    a, f = runs["acceleration"], runs["specific_force"]
    assert a.fall is None and f.fall is None
    assert f.translational_input == "specific_force"
    # the inputs differ by gravity in the ship frame: f - a_O = -g_S = g R_SW e_z, |g| long
    difference = f.ship_motion[:, 9:] - a.ship_motion[:, 9:]
    np.testing.assert_allclose(np.linalg.norm(difference, axis=1), params.gravity, rtol=1e-12)
    assert np.all(difference[:, 2] > 0.99 * params.gravity)  # mostly up: the deck tilts a few degrees
    # the trials agree to integration round-off (the angles swing by about a degree)
    assert np.ptp(a.positions[:, 0]) > 1e-3
    np.testing.assert_allclose(f.positions, a.positions, rtol=0, atol=1e-8)
    np.testing.assert_allclose(f.ankle_moment, a.ankle_moment, rtol=0, atol=1e-6 * np.abs(a.ankle_moment).max())
    np.testing.assert_allclose(f.com_angles, a.com_angles, rtol=0, atol=1e-8)
    np.testing.assert_allclose(f.acceleration_angles, a.acceleration_angles, rtol=0, atol=1e-8)


@contextlib.contextmanager
def cpu_hogs(count=2):
    """``count`` processes that each spin on a core while the block runs (a loaded laptop); yields them."""
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(count)]
    try:
        yield hogs
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()


@pytest.mark.parametrize("engine", ["compiled", "drake"])
def test_a_trial_under_cpu_hogs_is_bit_identical(sample_motion, engine):
    """No result depends on the clock: a trial run beside two CPU hogs gives the same samples, steps and
    outcome, to the bit, as the same trial run before them on a quieter machine; the hogs are checked to
    be running throughout, and a fall (gains below m g h) ends at the same instant."""
    params = human_like(direction=0.4)
    mgh = params.total_mass * params.gravity * params.upright_com_height()
    duration = 20.0 if engine == "compiled" else 4.0
    cases = [SensoryControllerParameters(error_reference="acceleration_vector"),
             SensoryControllerParameters(roll_gain=0.8 * mgh, pitch_gain=0.8 * mgh)]
    for gains in cases:
        quiet = simulate_trial(sample_motion, params, gains, duration=duration, engine=engine)
        with cpu_hogs() as hogs:
            loaded = simulate_trial(sample_motion, params, gains, duration=duration, engine=engine)
            assert all(hog.poll() is None for hog in hogs), "a CPU hog stopped before the loaded run ended"
        assert loaded.num_steps == quiet.num_steps and loaded.complete and quiet.complete
        assert np.array_equal(loaded.time, quiet.time) and np.array_equal(loaded.positions, quiet.positions)
        assert np.array_equal(loaded.velocities, quiet.velocities)
        assert loaded.fall == quiet.fall
    assert quiet.fall is not None or engine == "drake"  # the 20-s compiled run of the weak gains falls


def test_a_wall_time_limit_cuts_a_run_short_and_says_so_without_a_fall(sample_motion):
    """``max_wall_time`` is read only when given; its expiry is an interruption, never a `Fall`, and the
    compiled engine, which cannot be stopped midway, refuses it (``auto`` takes the Drake engine)."""
    result = simulate_trial(sample_motion, human_like(), SensoryControllerParameters(), duration=30.0,
                            max_wall_time=1e-3)
    assert result.fall is None and not result.fell and not result.complete
    assert "max_wall_time" in result.interruption
    # on a loaded machine the millisecond may pass before the first step: cut short, at 0 s or later
    assert 0.0 <= result.time[-1] < 30.0 and np.isfinite(result.positions).all()
    with pytest.raises(ValueError, match="max_wall_time"):
        simulate_trial(sample_motion, human_like(), SensoryControllerParameters(), duration=1.0,
                       max_wall_time=10.0, engine="compiled")
