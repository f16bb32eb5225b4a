"""Physics checks of the matrix-Kane plant on its own (the twin comparison is separate)."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
from scipy.integrate import solve_ivp

from diagrams.systems.kane_plant import KaneModel, KanePlant, KanePlant_, inverse_dynamics
from diagrams.parameters import (ALL_FREE, CONTROLLED, GRM3D, PLANAR, PSM3D, four_equal_links, human_like,
                                 single_segment)
from tests.kinematics_reference import HarmonicShip, bryant, rate_matrix, rot_z

G = np.array([0.0, 0.0, -9.807])


def still_ship():
    return np.zeros(12)


def test_upright_on_still_ship_is_an_equilibrium_with_weight_on_the_deck():
    params = human_like(free=ALL_FREE)
    model = KaneModel(params)
    out = model.evaluate_dict(np.zeros(12), np.zeros(12), still_ship(), np.zeros(12))
    np.testing.assert_allclose(out["vdot"], 0.0, atol=1e-12)
    np.testing.assert_allclose(out["reaction_force"], [0, 0, params.total_mass * params.gravity], rtol=1e-14)
    np.testing.assert_allclose(out["ankle_moment"], 0.0, atol=1e-12)
    np.testing.assert_allclose(out["com_position"], [0, 0, params.upright_com_height()], rtol=1e-14)


def test_single_link_tips_with_gravity_torque_over_inertia_about_the_ankle():
    params = single_segment(free=PSM3D)
    model = KaneModel(params)
    link = params.links[0]
    h = link.com[2]
    I_ankle = link.inertia[1] + link.mass * h**2 + sum(l.mass * 0 for l in params.links[1:])
    pitch = 1e-3
    out = model.evaluate_dict([0.0, pitch], [0.0, 0.0], still_ship(), np.zeros(12))
    expected = link.mass * params.gravity * h * np.sin(pitch) / I_ankle
    assert out["vdot"][1] == pytest.approx(expected, rel=1e-6)
    assert abs(out["vdot"][0]) < 1e-12


@pytest.mark.parametrize("direction", [0.0, 0.7, np.pi / 2])
def test_rigid_person_reaction_follows_newton_and_euler(direction):
    """GRM3D: all joints locked, the plant has no state and reports eq. 4.54's reactions."""
    params = human_like(free=GRM3D, direction=direction)
    model = KaneModel(params)
    assert model.n == 0
    rng = np.random.default_rng(4)
    R12 = rot_z(direction)
    # composite rigid body, computed here from the link table
    z = 0.0
    masses, coms, inertias = [], [], []
    for link in params.links:
        masses.append(link.mass)
        coms.append(R12 @ (np.array(link.com) + [0, 0, z]))
        inertias.append(R12 @ np.diag(link.inertia) @ R12.T)
        z += link.joint_to_joint[2]
    m = sum(masses)
    c = sum(mi * ci for mi, ci in zip(masses, coms)) / m
    for _ in range(20):
        angles = rng.uniform(-0.3, 0.3, 3)
        omega, alpha, accel = rng.normal(0, 0.5, 3), rng.normal(0, 1.0, 3), rng.normal(0, 2.0, 3)
        ship = np.concatenate((angles, omega, alpha, accel))
        out = model.evaluate_dict([], [], ship, np.zeros(12))
        g1 = bryant(angles).T @ G
        a_c = accel + np.cross(alpha, c) + np.cross(omega, np.cross(omega, c))
        np.testing.assert_allclose(out["reaction_force"], m * (a_c - g1), rtol=1e-12, atol=1e-9)
        # Euler about the CoM plus the moment of the CoM's force about O
        Ic = sum(Ii + mi * ((ci - c) @ (ci - c) * np.eye(3) - np.outer(ci - c, ci - c))
                 for mi, ci, Ii in zip(masses, coms, inertias))
        M_expected = Ic @ alpha + np.cross(omega, Ic @ omega) + np.cross(c, m * (a_c - g1))
        np.testing.assert_allclose(out["ankle_moment"], M_expected, rtol=1e-11, atol=1e-9)


def test_specific_force_input_is_the_same_physics_as_acceleration():
    params = human_like()
    rng = np.random.default_rng(1)
    a, f = KaneModel(params, "acceleration"), KaneModel(params, "specific_force")
    q, v = rng.normal(0, 0.2, 7), rng.normal(0, 0.5, 7)
    ship = np.concatenate((rng.normal(0, 0.1, 9), rng.normal(0, 1, 3)))
    ship_f = ship.copy()
    ship_f[9:] = ship[9:] - bryant(ship[:3]).T @ G
    np.testing.assert_allclose(a.evaluate(q, v, ship, np.zeros(12)), f.evaluate(q, v, ship_f, np.zeros(12)),
                               rtol=1e-12, atol=1e-10)


@pytest.mark.parametrize("direction, roll_sign, pitch_sign", [(0.0, +1, 0), (np.pi / 2, 0, -1)])
def test_direction_convention_ninety_degrees_faces_port(direction, roll_sign, pitch_sign):
    """A static port-up ship roll tips a bow-facing person to starboard (+roll) and a
    port-facing person backwards (-pitch)."""
    model = KaneModel(single_segment(free=PSM3D, direction=direction))
    ship = np.zeros(12)
    ship[0] = 0.05
    vdot = model.evaluate_dict([0.0, 0.0], [0.0, 0.0], ship, np.zeros(12))["vdot"]
    for value, sign in zip(vdot, (roll_sign, pitch_sign)):
        if sign == 0:
            assert abs(value) < 1e-9 * np.max(np.abs(vdot))
        else:
            assert np.sign(value) == sign


def test_thesis_locking_by_zero_body_rate_would_move_the_locked_bryant_angle():
    """Section 4.4.8 zeroes omega_3 to lock yaw; by eq. 4.60 yaw still moves. Our
    partly locked joints keep it at zero: the constraint moment is orthogonal to
    the free motion E[:, free] and there is no yaw coordinate to drift."""
    theta = np.array([0.2, 0.3, 0.0])
    omega = np.array([0.5, -0.4, 0.0])  # thesis lock: omega_3 = 0
    E = rate_matrix(theta)
    thetadot = np.linalg.solve(E, omega)
    assert abs(thetadot[2]) > 0.05  # the 'locked' yaw angle changes at 0.05 rad/s or more
    # ours: constraint moment of a roll-pitch joint has no component along its free axes
    params = human_like()
    model = KaneModel(params)
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, v = rng.normal(0, 0.3, 7), rng.normal(0, 0.5, 7)
        ship = np.concatenate((rng.normal(0, 0.1, 9), rng.normal(0, 1, 3)))
        out = model.evaluate_dict(q, v, ship, rng.normal(0, 20, 12))
        ankle = out["joint_constraint_moments"][:3]
        Eq = rate_matrix([q[0], q[1], 0.0])
        np.testing.assert_allclose(Eq[:, :2].T @ ankle, 0.0, atol=1e-9 * np.abs(ankle).max())


def _simulate(model, t_end, ship_fn, tau_fn, x0, rtol=1e-12, atol=1e-12, dense=False):
    n = model.n

    def rhs(t, x):
        out = model.evaluate(x[:n], x[n:2 * n], ship_fn(t), tau_fn(t))
        return out[:2 * n]

    return solve_ivp(rhs, (0, t_end), x0, method="DOP853", rtol=rtol, atol=atol, dense_output=dense)


def test_energy_is_conserved_with_the_ship_still():
    params = four_equal_links(free=ALL_FREE)
    model = KaneModel(params)
    x0 = np.zeros(24)
    x0[0:3] = [np.pi - 0.4, 0.2, 0.1]  # hanging below the deck, away from the pitch singularity
    x0[3:12] = [0.3, -0.2, 0.1, 0.2, 0.1, -0.3, 0.1, 0.2, 0.05]
    x0[12:24] = np.linspace(-0.5, 0.5, 12)
    sol = _simulate(model, 10.0, lambda t: still_ship(), lambda t: np.zeros(12), x0)
    assert sol.success
    E = [model.evaluate_dict(x[:12], x[12:], still_ship(), np.zeros(12))["energy"][0] for x in sol.y.T]
    scale = max(abs(E[0]), params.total_mass * params.gravity * 1.0)
    assert np.max(np.abs(np.array(E) - E[0])) / scale < 1e-8


def test_work_energy_theorem_on_a_moving_ship():
    """dE/dt = F . v_O + M . omega_S for the inertial energy, no control."""
    params = human_like(free=CONTROLLED, direction=0.4)
    model = KaneModel(params)
    ship = HarmonicShip()
    n = model.n

    def rhs(t, x):
        ship_vec = ship.port_vector(t)
        out = model.evaluate_dict(x[:n], x[n:2 * n], ship_vec, np.zeros(12))
        R = bryant(ship_vec[:3])
        _, vO, _ = ship.deck(t)
        power = out["reaction_force"] @ (R.T @ vO) + out["ankle_moment"] @ ship_vec[3:6]
        return np.concatenate((out["qdot"], out["vdot"], [power]))

    x0 = np.zeros(2 * n + 1)
    x0[:n] = [np.pi - 0.3, 0.1, 0.2, 0.1, -0.1, 0.05, 0.1]  # hanging, so it swings without falling
    sol = solve_ivp(rhs, (0, 6.0), x0, method="DOP853", rtol=1e-11, atol=1e-11)
    assert sol.success

    def inertial_energy(t, x):
        ship_vec = ship.port_vector(t)
        out = model.evaluate_dict(x[:n], x[n:2 * n], ship_vec, np.zeros(12))
        pO, vO, _ = ship.deck(t)
        vO1 = bryant(ship_vec[:3]).T @ vO
        m = params.total_mass
        return out["energy"][0] + vO1 @ out["momentum"] + 0.5 * m * vO1 @ vO1 + m * params.gravity * pO[2]

    E0 = inertial_energy(0.0, sol.y[:, 0])
    work = sol.y[-1]
    E = np.array([inertial_energy(t, x) for t, x in zip(sol.t, sol.y.T)])
    scale = params.total_mass * (params.gravity * 1.0 + 25.0)  # m (g h + v^2), J
    assert np.max(np.abs(work)) > 100.0  # the deck does real work
    assert np.max(np.abs(E - E0 - work)) / scale < 1e-8


def test_inverse_dynamics_recovers_the_applied_moments():
    params = four_equal_links(free=ALL_FREE)
    model = KaneModel(params)
    ship = HarmonicShip()
    n = model.n

    def tau_fn(t):
        k = np.arange(12)
        return 30.0 * np.sin(0.7 * t + k) + 5.0 * np.cos(1.9 * t * (1 + 0.1 * k))

    x0 = np.zeros(2 * n)
    x0[:n] = np.pi + np.linspace(-0.1, 0.1, n)  # hanging
    x0[0] = np.pi - 0.1
    # realistic states from a simulation; the recovered moments come from the
    # Newton-Euler recursion, the forward accelerations from the Kane equations
    sol = _simulate(model, 2.0, ship.port_vector, tau_fn, x0, rtol=1e-7, atol=1e-7, dense=True)
    t = np.linspace(0, 2.0, 201)
    X = sol.sol(t).T
    ships = np.array([ship.port_vector(ti) for ti in t])
    taus = np.array([tau_fn(ti) for ti in t])
    vdot = np.array([model.evaluate(x[:n], x[n:], s, u)[n:2 * n] for x, s, u in zip(X, ships, taus)])
    result = inverse_dynamics(params, ships, X[:, :n], X[:, n:], vdot)
    np.testing.assert_allclose(result["joint_moments"], taus, rtol=0, atol=1e-6 * np.abs(taus).max())


def test_inverse_dynamics_rejects_wrong_shapes_and_nan():
    params = human_like()
    with pytest.raises(ValueError, match="q must have shape"):
        inverse_dynamics(params, np.zeros((5, 12)), np.zeros((5, 6)), np.zeros((5, 7)), np.zeros((5, 7)))
    v = np.zeros((5, 7))
    v[3, 2] = np.nan
    with pytest.raises(ValueError, match="v is not finite at sample 3"):
        inverse_dynamics(params, np.zeros((5, 12)), np.zeros((5, 7)), v, np.zeros((5, 7)))


@pytest.mark.parametrize("free", [ALL_FREE, CONTROLLED, PSM3D, PLANAR])
def test_autodiff_derivatives_match_finite_differences(free):
    params = human_like(free=free, direction=0.3)
    plant = KanePlant(params)
    ad_plant = plant.ToAutoDiffXd()
    assert isinstance(KanePlant_[AutoDiffXd], type)
    n = plant.num_free
    rng = np.random.default_rng(7)
    x = np.concatenate((rng.normal(0, 0.2, n), rng.normal(0, 0.4, n)))
    ship = np.concatenate((rng.normal(0, 0.1, 9), rng.normal(0, 1, 3)))
    tau = rng.normal(0, 10, 12)
    ctx = ad_plant.CreateDefaultContext()
    ad_plant.get_input_port(0).FixValue(ctx, InitializeAutoDiff(ship, np.zeros((12, 2 * n))).reshape(-1))
    ad_plant.get_input_port(1).FixValue(ctx, np.array([AutoDiffXd(t) for t in tau]))
    ctx.SetContinuousState(InitializeAutoDiff(x).reshape(-1))
    xdot = ad_plant.EvalTimeDerivatives(ctx).CopyToVector()
    J = ExtractGradient(xdot)
    model = KaneModel(params)

    def f(xx):
        return model.evaluate(xx[:n], xx[n:], ship, tau)[:2 * n]

    h = 1e-6
    J_fd = np.column_stack([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(2 * n)])
    np.testing.assert_allclose(ExtractValue(xdot).ravel(), f(x), rtol=1e-14, atol=1e-12)
    np.testing.assert_allclose(J, J_fd, rtol=1e-6, atol=1e-6 * np.abs(J_fd).max())


@pytest.mark.parametrize("free", [ALL_FREE, CONTROLLED, PLANAR])
def test_mass_matrix_active_and_bias_forces_are_the_pieces_of_the_equations(free):
    """A4 vdot = f + b (eq. 4.50) with A4 symmetric positive definite, and on a still ship the
    kinetic energy is v^T A4 v / 2: the pieces the stability study reads are the plant's own."""
    params = human_like(free=free)
    plant = KanePlant(params)
    context = plant.CreateDefaultContext()
    n = plant.num_free
    rng = np.random.default_rng(11)
    ship = np.concatenate((0.1 * rng.standard_normal(3), 0.2 * rng.standard_normal(3),
                           0.3 * rng.standard_normal(3), rng.standard_normal(3)))
    plant.get_ship_motion_input_port().FixValue(context, ship)
    plant.get_control_input_port().FixValue(context, 20.0 * rng.standard_normal(12))
    x = np.concatenate((0.2 * rng.standard_normal(n), 0.5 * rng.standard_normal(n)))
    context.SetContinuousState(x)
    A = plant.CalcMassMatrix(context)
    f, b = plant.CalcActiveForces(context), plant.CalcBiasForces(context)
    vdot = plant.EvalTimeDerivatives(context).CopyToVector()[n:]
    np.testing.assert_allclose(A, A.T, rtol=0, atol=1e-14 * np.abs(A).max())
    assert np.linalg.eigvalsh(A).min() > 0
    np.testing.assert_allclose(A @ vdot, f + b, rtol=0, atol=1e-11 * np.abs(f + b).max())
    # kinetic energy on a still ship, from the energy output (potential energy depends on q only)
    plant.get_ship_motion_input_port().FixValue(context, np.zeros(12))
    energy = plant.GetOutputPort("energy").Eval(context)[0]
    context.SetContinuousState(np.concatenate((x[:n], np.zeros(n))))
    potential = plant.GetOutputPort("energy").Eval(context)[0]
    context.SetContinuousState(x)
    v = x[n:]
    A_still = plant.CalcMassMatrix(context)
    np.testing.assert_allclose(A_still, A, rtol=1e-14)  # A4 depends on the angles only
    assert energy - potential == pytest.approx(0.5 * v @ A @ v, rel=1e-12)


def test_the_kernel_runs_once_per_context_for_every_output(monkeypatch):
    """One cache entry: every output port and the Calc methods share one kernel call (the float
    derivatives, the simulation's hot path, call the kernel directly)."""
    import diagrams.systems.kane_plant as kp

    calls = []
    real = kp.kk.evaluate

    class CountingKernel:
        def __getattr__(self, name):
            return getattr(kp.kk_real, name)

        def evaluate(self, *args):
            calls.append(1)
            return real(*args)

    monkeypatch.setattr(kp, "kk_real", kp.kk, raising=False)
    monkeypatch.setattr(kp, "kk", CountingKernel())
    plant = KanePlant(human_like())
    context = plant.CreateDefaultContext()
    plant.get_ship_motion_input_port().FixValue(context, np.zeros(12))
    context.SetContinuousState(np.full(14, 0.01))
    for k in range(plant.num_output_ports()):
        plant.get_output_port(k).Eval(context)
    plant.CalcMassMatrix(context), plant.CalcActiveForces(context), plant.CalcBiasForces(context)
    plant.EvalAll(context)
    assert len(calls) == 1
    context.SetContinuousState(np.full(14, 0.02))  # a new state: one more evaluation, then cached again
    plant.GetOutputPort("ankle_moment").Eval(context)
    plant.CalcMassMatrix(context)
    assert len(calls) == 2
    derivatives = plant.EvalTimeDerivatives(context).CopyToVector()
    assert len(calls) == 3
    np.testing.assert_array_equal(derivatives, np.concatenate(
        [plant.EvalAll(context)["qdot"], plant.EvalAll(context)["vdot"]]))
