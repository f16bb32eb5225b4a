"""Controllers: sign conventions, the published gains' stability, and the other two laws."""

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Linearize

from diagrams.systems import controller_kernels as ck
from diagrams.systems.controllers import (JointSpringDamperController, PSM3DController, SensoryController,
                                  SensoryControllerParameters, distribution_from_inertia, table_4_5_gains)
from diagrams.systems.kane_plant import KaneModel, KanePlant
from diagrams.parameters import PLANAR, PSM3D, four_equal_links, human_like, single_segment

G = 9.807


def _angles(params, ship, x=None):
    model = KaneModel(params)
    n = model.n
    x = np.zeros(2 * n) if x is None else x
    out = np.empty(8)
    ck.person_angles(np.concatenate((x, ship)), n, model.free, model.mode, model.mass, model.com, model.qvec,
                     params.gravity, model.R12, params.direction, model.translational, out)
    return out


def test_acceleration_angles_sign_conventions():
    params = human_like()
    ship = np.zeros(12)
    np.testing.assert_allclose(_angles(params, ship)[2:4], 0.0, atol=1e-15)
    phi = 0.07
    ship_roll = ship.copy()
    ship_roll[0] = phi
    assert _angles(params, ship_roll)[2] == pytest.approx(-phi, rel=1e-12)
    ship_pitch = ship.copy()
    ship_pitch[1] = phi
    assert _angles(params, ship_pitch)[3] == pytest.approx(-phi, rel=1e-12)
    ay = 1.3
    ship_lat = ship.copy()
    ship_lat[10] = ay
    assert _angles(params, ship_lat)[2] == pytest.approx(-np.arctan(ay / G), rel=1e-12)
    # from the inertial vertical, a tilted but still deck shows no acceleration angle
    np.testing.assert_allclose(_angles(params, ship_roll)[6:8], 0.0, atol=1e-12)


def test_person_facing_port_sees_ship_roll_as_pitch():
    params = human_like(direction=np.pi / 2)
    ship = np.zeros(12)
    ship[0] = 0.05  # port up
    roll, pitch = _angles(params, ship)[2:4]
    assert abs(roll) < 1e-12
    assert pitch == pytest.approx(0.05, rel=1e-9)  # the apparent vertical tips towards the person's front


def test_distribution_from_inertia_follows_eqs_5_19_to_5_21():
    params = human_like()
    I = np.array([l.inertia[1] for l in params.links])
    h = distribution_from_inertia(params)
    np.testing.assert_allclose(h, [1.0, I[1:].sum() / I.sum(), I[2:].sum() / I.sum(), I[3] / I.sum()])
    # the thesis found about 90 % (knee), 80 % (hip) and 4 % (neck)
    assert 0.85 < h[1] < 0.92 and 0.65 < h[2] < 0.85 and 0.02 < h[3] < 0.06


def _closed_loop(params, gains, ship=np.zeros(12)):
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", KanePlant(params))
    ctrl = b.AddNamedSystem("controller", SensoryController(params, gains))
    src = b.AddNamedSystem("ship_motion", ConstantVectorSource(ship))
    b.Connect(src.get_output_port(), plant.GetInputPort("ship_motion"))
    b.Connect(src.get_output_port(), ctrl.GetInputPort("ship_motion"))
    b.Connect(plant.GetOutputPort("state"), ctrl.GetInputPort("state"))
    b.Connect(ctrl.GetOutputPort("control_moments"), plant.GetInputPort("control_moments"))
    return b.Build()


def test_published_controller_is_stable_upright_and_printed_h1_zero_is_not():
    params = human_like()
    for h1, stable in ((1.0, True), (0.0, False)):
        diagram = _closed_loop(params, SensoryControllerParameters(distribution=(h1, 0.88, 0.8, 0.1)))
        eig = np.linalg.eigvals(Linearize(diagram, diagram.CreateDefaultContext()).A())
        if stable:
            assert eig.real.max() < -0.5
            assert eig.real.min() < -300  # the fast mode that limits explicit step sizes
        else:
            assert np.sum(eig.real > 0) == 2  # eq. 5.22 as printed: two unstable modes


def test_closed_loop_diagram_converts_to_autodiff():
    diagram = _closed_loop(human_like(), SensoryControllerParameters())
    assert diagram.ToAutoDiffXdMaybe() is not None


def test_sensory_controller_rejects_other_patterns():
    with pytest.raises(ValueError, match="controlled pattern"):
        SensoryController(human_like(free=PSM3D))


def test_sensory_controller_moments_by_hand_for_a_lean():
    """A pure ankle pitch lean theta on a still level deck: the CoM pitch error and
    the open-loop terms, computed by hand from eqs. 5.23-5.27."""
    params = human_like()
    gains = SensoryControllerParameters(roll_gain=900.0, pitch_gain=1000.0)
    ctrl = SensoryController(params, gains)
    ctx = ctrl.CreateDefaultContext()
    theta, rate = 0.03, 0.2
    x = np.zeros(14)
    x[1], x[8] = theta, rate  # ankle pitch and its rate
    ctrl.GetInputPort("state").FixValue(ctx, x)
    ctrl.GetInputPort("ship_motion").FixValue(ctx, np.zeros(12))
    tau = ctrl.GetOutputPort("control_moments").Eval(ctx)
    e2 = theta  # the whole body rotates rigidly about the ankle: CoM pitch = theta
    k2 = 1000.0
    h = gains.distribution
    assert tau[1] == pytest.approx(-k2 * h[0] * (e2 + 0.15 * rate), rel=1e-12)
    assert tau[4] == pytest.approx(-k2 * h[1] * e2 - 0.15 * k2 * h[1] * rate, rel=1e-12)  # knee: OL + rate of link 2
    assert tau[7] == pytest.approx(-k2 * h[2] * e2 - 0.15 * k2 * h[2] * rate, rel=1e-12)
    assert tau[10] == pytest.approx(-k2 * h[3] * e2 - 0.15 * k2 * h[3] * rate, rel=1e-12)
    assert tau[0] == pytest.approx(0.0, abs=1e-12)


def test_psm3d_controller_uses_inertial_angles_and_rates():
    params = single_segment(free=PSM3D)
    ctrl = PSM3DController(params, stiffness=(800.0, 900.0), damping=(50.0, 60.0))
    ctx = ctrl.CreateDefaultContext()
    ship = np.zeros(12)
    ship[0], ship[3] = 0.02, 0.1  # ship roll and roll rate
    x = np.array([0.03, 0.0, 0.05, 0.0])  # link roll 0.03 rad relative to the deck, rolling at 0.05 rad/s
    ctrl.GetInputPort("state").FixValue(ctx, x)
    ctrl.GetInputPort("ship_motion").FixValue(ctx, ship)
    tau = ctrl.GetOutputPort("control_moments").Eval(ctx)
    assert tau[0] == pytest.approx(-(800.0 * 0.05 + 50.0 * 0.15), rel=1e-9)
    assert abs(tau[1]) < 1e-9


def test_spring_damper_is_exact_on_planar_angles():
    params = four_equal_links(free=PLANAR)
    k, c = table_4_5_gains()
    ctrl = JointSpringDamperController(params, k, c)
    ctx = ctrl.CreateDefaultContext()
    q, v = np.array([0.1, -0.2, 0.05, 0.3]), np.array([1.0, 0.5, -0.2, 0.1])
    ctrl.GetInputPort("state").FixValue(ctx, np.concatenate((q, v)))
    ctrl.GetInputPort("ship_motion").FixValue(ctx, np.zeros(12))
    tau = ctrl.GetOutputPort("control_moments").Eval(ctx)
    np.testing.assert_allclose(tau[1::3], -np.array([512, 256, 128, 32]) * q - np.array([128, 32, 16, 4]) * v)
    np.testing.assert_allclose(tau[0::3], 0.0)
