"""Physics of the MultibodyPlant twin on its own (Kane-vs-twin comparisons live elsewhere).

Each test states one fact of rigid-body mechanics; the expected numbers are
worked out here by hand (Newton-Euler, the pendulum formula, finite
differences of hand kinematics), not with Drake or the Kane plant.
"""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Linearize

from data_io.frames import GRAVITY
from diagrams import parameters as P
from diagrams.systems.multibody_twin import MultibodyTwin, MultibodyTwin_, bryant_rate_matrix, bryant_rotation

G = GRAVITY
MIXED = (True, False, True, False, True, True, True, True, True, False, False, False)


def _context(system, x=None, ship=None, tau=None):
    context = system.CreateDefaultContext()
    if x is not None:
        context.SetContinuousState(x)
    system.get_ship_motion_input_port().FixValue(context, np.zeros(12) if ship is None else ship)
    if tau is not None:
        system.get_control_moments_input_port().FixValue(context, tau)
    return context


def _outputs(system, context):
    return {name: system.GetOutputPort(name).Eval(context)
            for name in ("reaction_force", "ankle_moment", "com_position", "joint_constraint_moments", "energy")}


def _link_poses(params, theta):
    """R_PK and p_OJ_P (proximal joint) of links 1..4 for Bryant angles theta (12,), by hand."""
    R, p, poses = np.eye(3), np.zeros(3), []
    for k, link in enumerate(params.links):
        R = R @ bryant_rotation(theta[3 * k:3 * k + 3])
        poses.append((R, p))
        p = p + R @ np.array(link.joint_to_joint)
    return poses


@pytest.mark.parametrize("params", [P.human_like(free=P.CONTROLLED, direction=0.4),
                                    P.four_equal_links(free=P.ALL_FREE, direction=-2.0),
                                    P.human_like(free=MIXED)],
                         ids=["human_like-CONTROLLED", "four_equal_links-ALL_FREE", "human_like-mixed"])
def test_upright_at_rest_on_still_level_deck_is_an_equilibrium(params):
    """The deck pushes up with the whole weight, no moment, no acceleration, no constraint moments."""
    twin = MultibodyTwin(params)
    context = _context(twin)
    out = _outputs(twin, context)
    np.testing.assert_allclose(out["reaction_force"], [0, 0, params.total_mass * G], rtol=1e-14, atol=1e-10)
    np.testing.assert_allclose(out["ankle_moment"], 0, atol=1e-10)
    np.testing.assert_allclose(out["joint_constraint_moments"], 0, atol=1e-10)
    np.testing.assert_allclose(twin.EvalTimeDerivatives(context).CopyToVector(), 0, atol=1e-12)
    np.testing.assert_allclose(out["com_position"], [0, 0, params.upright_com_height()], rtol=1e-14)
    np.testing.assert_allclose(out["energy"], params.total_mass * G * params.upright_com_height(), rtol=1e-14)


@pytest.mark.parametrize("alpha", [np.zeros(3), np.array([0.3, -0.5, 0.2])], ids=["constant_rate", "accelerating"])
@pytest.mark.parametrize("translational_input", ["acceleration", "specific_force"])
def test_rigid_person_obeys_newton_euler_about_the_deck_point(alpha, translational_input):
    """GRM3D: F = m (a_G - g) and M_O = I_G alpha + w x I_G w + p_OG x m (a_G - g), all in S."""
    params = P.human_like(free=P.GRM3D, direction=0.8)
    rng = np.random.default_rng(7)
    attitude, omega, a_O = np.array([0.2, -0.15, 1.0]), np.array([0.4, -0.3, 0.6]), np.array([1.5, -0.8, 2.0])
    R_WS = bryant_rotation(attitude)
    g_S = R_WS.T @ [0, 0, -G]
    translational = a_O if translational_input == "acceleration" else a_O - g_S
    twin = MultibodyTwin(params, translational_input)
    tau = rng.normal(0, 30, 12)  # on locked joints control moments are only transmitted, never move anything
    context = _context(twin, ship=np.concatenate([attitude, omega, alpha, translational]), tau=tau)
    out = _outputs(twin, context)

    # the rigid person in S: CoM and central inertia from the link data, by hand
    R_SP = bryant_rotation([0, 0, params.direction])
    m = params.total_mass
    centres = [R_SP @ (p + R @ link.com) for link, (R, p) in zip(params.links, _link_poses(params, np.zeros(12)))]
    p_OG = sum(link.mass * c for link, c in zip(params.links, centres)) / m
    I_G = sum(R_SP @ np.diag(link.inertia) @ R_SP.T
              + link.mass * ((c - p_OG) @ (c - p_OG) * np.eye(3) - np.outer(c - p_OG, c - p_OG))
              for link, c in zip(params.links, centres))
    a_G = a_O + np.cross(alpha, p_OG) + np.cross(omega, np.cross(omega, p_OG))
    force = m * (a_G - g_S)
    moment = I_G @ alpha + np.cross(omega, I_G @ omega) + np.cross(p_OG, force)

    np.testing.assert_allclose(out["reaction_force"], force, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(out["ankle_moment"], moment, rtol=1e-12, atol=1e-9)
    # the ankle's moment on the distal chain (constraint + control, shank = P frame) is the ankle moment
    ankle = out["joint_constraint_moments"][0:3] + tau[0:3]
    np.testing.assert_allclose(R_SP @ ankle, moment, rtol=1e-12, atol=1e-9)
    # every link turns with the ship
    np.testing.assert_allclose(twin.CalcLinkAngularAccelerations(context), np.tile(alpha, (4, 1)), atol=1e-12)
    np.testing.assert_allclose(twin.CalcLinkAngularAccelerations(context, relative_to_ship=True), 0, atol=1e-12)


@pytest.mark.parametrize("axis", [0, 1], ids=["roll", "pitch"])
def test_single_link_falls_as_a_pendulum_about_the_ankle(axis):
    """PSM3D at a small tilt from rest: theta_ddot = m g h sin(theta) / (I_G + m h^2)."""
    params = P.single_segment(free=P.PSM3D, direction=0.5)
    link = params.links[0]
    h, tilt = link.com[2], 0.02
    x = np.zeros(4)
    x[axis] = tilt
    twin = MultibodyTwin(params)
    context = _context(twin, x=x)
    theta_ddot = twin.EvalTimeDerivatives(context).CopyToVector()[2:]
    expected = link.mass * G * h * np.sin(tilt) / (link.inertia[axis] + link.mass * h**2)
    np.testing.assert_allclose(theta_ddot[axis], expected, rtol=1e-7)  # the massless filler links: 1e-9
    assert abs(theta_ddot[1 - axis]) < 1e-12 * expected


@pytest.mark.parametrize("params, x0", [
    (P.human_like(free=P.CONTROLLED), np.array([0.1, np.pi - 0.2, 0.3, -0.2, 0.4, 0.1, -0.3,
                                                0.5, -0.4, 0.3, 0.2, -0.6, 0.4, 0.5])),
    (P.four_equal_links(free=P.ALL_FREE), np.concatenate([[np.pi - 0.25, 0.1, 0.2], np.full(9, 0.1),
                                                          np.linspace(-0.5, 0.5, 12)])),
], ids=["human_like-CONTROLLED", "four_equal_links-ALL_FREE"])
def test_energy_is_conserved_with_the_ship_still(params, x0):
    """Hanging below the deck, swinging and twisting freely: drift below 1e-6 J over 0.5 s."""
    twin = MultibodyTwin(params)
    simulator = Simulator(twin)
    context = simulator.get_mutable_context()
    context.SetContinuousState(x0)
    twin.get_ship_motion_input_port().FixValue(context, np.zeros(12))
    integrator = ResetIntegratorFromFlags(simulator, "runge_kutta5", 0.01)
    integrator.set_target_accuracy(1e-12)  # error-controlled fifth order: a few thousand evaluations
    energy_port = twin.get_energy_output_port()
    e0 = energy_port.Eval(context)[0]
    simulator.AdvanceTo(0.5)
    moved = np.max(np.abs(context.get_continuous_state_vector().CopyToVector()[:len(x0) // 2] - x0[:len(x0) // 2]))
    assert moved > 0.05  # it did swing
    assert abs(energy_port.Eval(context)[0] - e0) < 1e-6


def test_speeds_are_the_relative_angular_velocity_in_the_child_frame():
    """Fully free joints: E(theta) theta_dot is R_PK^T dR_PK/dt (skew); partly free: the rates."""
    params = P.human_like(free=MIXED)
    twin = MultibodyTwin(params)
    rng = np.random.default_rng(3)
    q, rates = rng.normal(0, 0.5, twin.nq), rng.normal(0, 1.0, twin.nq)
    v = twin.generalized_speeds(q, rates)
    np.testing.assert_allclose(twin.bryant_rates(q, v), rates, rtol=1e-13)
    theta, theta_dot = np.zeros(12), np.zeros(12)
    theta[list(params.free)], theta_dot[list(params.free)] = q, rates
    h = 1e-6
    hip = slice(6, 9)  # the one fully free joint of MIXED
    R_dot = (bryant_rotation(theta[hip] + h * theta_dot[hip]) - bryant_rotation(theta[hip] - h * theta_dot[hip])) / (2 * h)
    W = bryant_rotation(theta[hip]).T @ R_dot
    np.testing.assert_allclose(v[4:7], [W[2, 1], W[0, 2], W[1, 0]], rtol=1e-8)
    np.testing.assert_allclose(bryant_rate_matrix(theta[hip]) @ theta_dot[hip], v[4:7], rtol=1e-13)
    context = _context(twin, x=np.concatenate([q, v]))
    np.testing.assert_allclose(twin.EvalTimeDerivatives(context).CopyToVector()[:twin.nq], rates, rtol=1e-13)


def test_constraint_moments_do_no_work_on_the_free_axes():
    """For random states and inputs, E_j[:, free]^T (m_j - tau_j) = 0, and the ankle rows agree."""
    params = P.human_like(free=P.CONTROLLED, direction=1.2)
    twin = MultibodyTwin(params)
    rng = np.random.default_rng(11)
    free = np.array(params.free).reshape(4, 3)
    for _ in range(5):
        x, ship, tau = rng.normal(0, 0.4, 2 * twin.nq), rng.normal(0, 0.5, 12), rng.normal(0, 20, 12)
        context = _context(twin, x=x, ship=ship, tau=tau)
        out = _outputs(twin, context)
        theta = np.zeros(12)
        theta[list(params.free)] = x[:twin.nq]
        constraint = out["joint_constraint_moments"].reshape(4, 3)
        for j in range(4):
            E = bryant_rate_matrix(theta[3 * j:3 * j + 3])
            np.testing.assert_allclose(E[:, free[j]].T @ constraint[j], 0, atol=1e-9)
        R_PK1 = _link_poses(params, theta)[0][0]
        R_SP = bryant_rotation([0, 0, params.direction])
        np.testing.assert_allclose(R_SP @ R_PK1 @ (constraint[0] + tau[0:3]), out["ankle_moment"], rtol=1e-10, atol=1e-9)


def test_autodiff_instantiation_matches_float_and_finite_differences():
    """ToAutoDiffXd evaluates the same numbers, and its gradient of xdot is the finite-difference one."""
    params = P.human_like(free=P.CONTROLLED)
    twin = MultibodyTwin(params)
    twin_ad = twin.ToAutoDiffXd()
    assert isinstance(twin_ad, MultibodyTwin_[AutoDiffXd])
    rng = np.random.default_rng(5)
    x, ship, tau = rng.normal(0, 0.3, 2 * twin.nq), rng.normal(0, 0.5, 12), rng.normal(0, 10, 12)
    context = _context(twin, x=x, ship=ship, tau=tau)
    context_ad = twin_ad.CreateDefaultContext()
    context_ad.SetContinuousState(InitializeAutoDiff(x).reshape(-1))
    twin_ad.get_ship_motion_input_port().FixValue(context_ad, np.array([AutoDiffXd(s) for s in ship]))
    twin_ad.get_control_moments_input_port().FixValue(context_ad, np.array([AutoDiffXd(t) for t in tau]))
    xdot_ad = twin_ad.EvalTimeDerivatives(context_ad).CopyToVector()
    np.testing.assert_allclose(ExtractValue(xdot_ad).ravel(), twin.EvalTimeDerivatives(context).CopyToVector(),
                               rtol=1e-13, atol=1e-12)
    for name, value in _outputs(twin, context).items():
        np.testing.assert_allclose(ExtractValue(twin_ad.GetOutputPort(name).Eval(context_ad)).ravel(), value,
                                   rtol=1e-13, atol=1e-10)
    h = 1e-6
    J = np.zeros((x.size, x.size))
    for i in range(x.size):
        step = np.zeros(x.size)
        step[i] = h
        J[:, i] = (twin.EvalTimeDerivatives(_context(twin, x + step, ship, tau)).CopyToVector()
                   - twin.EvalTimeDerivatives(_context(twin, x - step, ship, tau)).CopyToVector()) / (2 * h)
    np.testing.assert_allclose(ExtractGradient(xdot_ad), J, rtol=1e-6, atol=1e-5)


def test_linearize_upright_single_link_gives_the_pendulum_eigenvalue():
    """Linearize (AutoDiffXd underneath): unstable pole sqrt(m g h / I_O) for pitch."""
    params = P.single_segment(free=P.PSM3D)
    twin = MultibodyTwin(params)
    context = _context(twin, x=np.zeros(4), tau=np.zeros(12))
    linear = Linearize(twin, context, input_port_index=twin.get_control_moments_input_port().get_index())
    link = params.links[0]
    h = link.com[2]
    assert link.inertia[0] == link.inertia[1]  # roll and pitch alike: a double pole
    rate = np.sqrt(link.mass * G * h / (link.inertia[1] + link.mass * h**2))
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(linear.A()).real), [-rate, -rate, rate, rate], rtol=1e-7)
    # control moment about the ankle pitch axis: B = 1 / I_O on the pitch speed
    np.testing.assert_allclose(linear.B()[3, 1], 1.0 / (link.inertia[1] + link.mass * h**2), rtol=1e-7)


def test_link_angular_accelerations_are_the_derivative_of_the_link_angular_velocities():
    """alpha_SK_S = d/dt w_SK_S along the motion; alpha_WK = alpha_WS + alpha_SK + w_WS x w_SK."""
    params = P.human_like(free=MIXED, direction=0.6)
    twin = MultibodyTwin(params)
    rng = np.random.default_rng(13)
    x, ship, tau = rng.normal(0, 0.4, 2 * twin.nq), rng.normal(0, 0.5, 12), rng.normal(0, 10, 12)
    R_SP = bryant_rotation([0, 0, params.direction])

    def w_SK_S(x):
        """Link angular velocities relative to the ship, by hand from the Bryant angles and rates."""
        q, v = x[:twin.nq], x[twin.nq:]
        theta, theta_dot = np.zeros(12), np.zeros(12)
        theta[list(params.free)], theta_dot[list(params.free)] = q, twin.bryant_rates(q, v)
        w, out = np.zeros(3), []
        for k, (R_PK, _) in enumerate(_link_poses(params, theta)):
            w = w + R_SP @ R_PK @ bryant_rate_matrix(theta[3 * k:3 * k + 3]) @ theta_dot[3 * k:3 * k + 3]
            out.append(w)
        return np.array(out)

    context = _context(twin, x=x, ship=ship, tau=tau)
    xdot = twin.EvalTimeDerivatives(context).CopyToVector()
    h = 1e-6
    expected = (w_SK_S(x + h * xdot) - w_SK_S(x - h * xdot)) / (2 * h)
    relative = twin.CalcLinkAngularAccelerations(context, relative_to_ship=True)
    np.testing.assert_allclose(relative, expected, rtol=1e-7, atol=1e-7)
    omega, alpha = ship[3:6], ship[6:9]
    inertial = alpha + relative + np.cross(omega, w_SK_S(x))
    np.testing.assert_allclose(twin.CalcLinkAngularAccelerations(context), inertial, rtol=1e-12, atol=1e-12)


def test_state_and_com_outputs_have_no_direct_feedthrough_and_a_diagram_converts():
    """A controller may close the loop on `state`; the diagram converts to AutoDiffXd."""
    twin = MultibodyTwin(P.human_like())
    for output in ("state", "com_position"):
        for port in (twin.get_ship_motion_input_port(), twin.get_control_moments_input_port()):
            assert not twin.HasDirectFeedthrough(port.get_index(), twin.GetOutputPort(output).get_index())
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("twin", twin)
    sea = builder.AddNamedSystem("ship", ConstantVectorSource(np.r_[0.05, -0.02, 0, np.zeros(6), 0.1, 0, 0]))
    builder.Connect(sea.get_output_port(), plant.get_ship_motion_input_port())
    builder.ExportOutput(plant.get_reaction_force_output_port(), "reaction_force")
    diagram = builder.Build()
    diagram_ad = diagram.ToAutoDiffXd()
    context_ad = diagram_ad.CreateDefaultContext()
    force = ExtractValue(diagram_ad.GetOutputPort("reaction_force").Eval(context_ad)).ravel()
    force_float = diagram.GetOutputPort("reaction_force").Eval(diagram.CreateDefaultContext())
    np.testing.assert_allclose(force, force_float, rtol=1e-13, atol=1e-10)


def test_eval_all_repeats_the_ports_and_the_state_derivative():
    """EvalAll (the Kane plant's keys) carries the same numbers as the ports; joint moments = control + constraint."""
    twin = MultibodyTwin(P.four_equal_links(free=MIXED, direction=0.3))
    rng = np.random.default_rng(17)
    tau = rng.normal(0, 10, 12)
    context = _context(twin, x=rng.normal(0, 0.4, 2 * twin.nq), ship=rng.normal(0, 0.5, 12), tau=tau)
    everything = twin.EvalAll(context)
    for name, value in _outputs(twin, context).items():
        np.testing.assert_array_equal(everything[name], value)
    np.testing.assert_array_equal(np.concatenate([everything["qdot"], everything["vdot"]]),
                                  twin.EvalTimeDerivatives(context).CopyToVector())
    np.testing.assert_allclose(everything["joint_moments"] - tau, everything["joint_constraint_moments"], atol=1e-12)
    np.testing.assert_array_equal(everything["link_angular_accelerations"],
                                  twin.CalcLinkAngularAccelerations(context).reshape(12))
