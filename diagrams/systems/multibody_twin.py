"""MultibodyPlant twin of the four-link ship-deck pendulum (thesis sections 4.3-4.4).

`MultibodyTwin` has the same ports, state and state meaning as the matrix-Kane
plant (`diagrams.systems.kane_plant.KanePlant`) and is built from the same
`diagrams.parameters.PendulumParameters`, but its dynamics come from Drake's
MultibodyPlant instead of the thesis' partial-velocity matrices.  It exists to
check the Kane plant (as Drake's `examples/acrobot/test/multibody_dynamics_test.cc`
checks the hand-derived acrobot) and to serve as a drop-in reference plant.

Frames and points: the symbol table of `diagrams.parameters` (monogram letters,
thesis numbers in brackets): W [0] inertial, Z up, gravity ``g_W = (0, 0,
-params.gravity)``; S [1] the ship with origin at the deck point O (the ankle),
``R_WS`` from the ship's Bryant angles; P [2] the person frame,
``R_SP = Rz(params.direction)``; L1..L4 [3..6] the links, ``R_PL1``,
``R_L1L2``, ... Bryant rotations ``Rx Ry Rz`` (eqs. 4.1-4.4), each link frame's
origin at its proximal joint, the distal joint at ``joint_to_joint`` (q^k) and
the CoM at ``com`` (r^k) in the link frame, ``inertia`` principal about the CoM
along the link axes.

.. pydrake_system::

    name: MultibodyTwin
    input_ports:
    - ship_motion
    - control_moments (optional: zero when unconnected)
    output_ports:
    - state (when any DOF is free)
    - reaction_force
    - ankle_moment
    - com_position
    - joint_constraint_moments
    - energy

State
-----
- q: the free Bryant angles (``params.free``) in `DOF_NAMES` order; a locked
  angle is exactly zero.
- v, joint by joint: a joint with all three angles free has the thesis speeds
  ``w_rel`` (3), the angular velocity of the child relative to its parent
  expressed in the child frame, ``w_rel = E(theta) theta_dot`` with
  ``E = [[c2 c3, s3, 0], [-c2 s3, c3, 0], [s2, 0, 1]]`` and
  ``theta_dot = T(theta) w_rel``, ``T = E^-1`` (eq. 4.60; `data_io.kinematics`).  A joint with one or
  two free angles has the Bryant rates of its free angles; a fully locked joint
  has none.  ``DeclareContinuousState(nq, nv, 0)``; nothing at all for GRM3D.

Ports
-----
- input ``ship_motion`` (12): theta^1 (3), ``w_WS_S`` (3), ``alpha_WS_S`` (3),
  and ``a_WO_S`` (3, gravity excluded); with ``translational_input="specific_force"``
  the last three are the accelerometer reading ``f_S = a_WO_S - R_SW g_W``.
- input ``control_moments`` (12): per joint, the moment ``tau_j`` expressed in the
  child link frame, acting +tau_j on the child and -tau_j on the parent (the
  ship for the ankle).  Zero when not connected.
- output ``state`` (nq + nv; absent for GRM3D, as in the Kane plant), ``reaction_force`` (3, force of the ship on the
  person, S), ``ankle_moment`` (3, moment of the ship on the person about O,
  control plus constraint, S), ``com_position`` (3, ``p_OCm_P``),
  ``joint_constraint_moments`` (12, per joint the moment the parent exerts on the
  distal sub-chain about the joint point minus tau_j, child frame), ``energy``
  (1, kinetic plus potential energy in the non-rotating frame translating with
  O: velocities relative to ``v_WO``, potential ``m g z`` with z measured from O).

Why a prescribed-motion MultibodyPlant, and how it is solved
------------------------------------------------------------
The ship's motion is an input, not a state: its six DOF are *prescribed*.
Drake has no prescribed-motion joint for continuous-time plants:
RobotLocomotion/drake#2623 asked for prescribed-motion constraints (a
maintainer there points out that prescribed motion is best done as localized
inverse dynamics, a mixed forward-inverse solve, rather than as a constraint
that turns the ODE into a DAE) and #19234, a prescribed-motion joint, is
still open.  Joint locking only holds a joint still, and a heavy ship driven by
stiff PD forces would add artificial dynamics and stiffness.  So the
MultibodyPlant is used as a *model* (mass matrix, bias term, gravity, inverse
dynamics), never simulated itself: a massless ship body on a
`QuaternionFloatingJoint` to the world, whose generalized accelerations are
exactly ``alpha_WS_W`` and ``a_WO_W``, carries the pendulum, and this system
does the mixed forward-inverse solve.  It partitions
``M(q) vdot + C(q, v) = tau_g(q) + tau`` into ship (1) and free pendulum (2)
rows, as the thesis does with A and d (eqs. 4.49-4.50):

    M22 vdot2 = tau2 - C2 + tau_g2 - M21 vdot1,

and then evaluates the inverse dynamics ``M vdot + C - tau_g`` with the full
``vdot`` (section 4.4.9).  Its ship rows are the spatial force the world must
apply to the massless ship, which is the force and the moment about O that the
ship exerts on the person (section 4.4.7), control moment included.

Each pendulum joint is a chain of three `RevoluteJoint`s about X, Y', Z''
through two massless intermediate bodies, so Drake's generalized speeds there
are the Bryant rates.  Unlike the simplest design (omit the revolute of a
locked angle), locked angles keep their revolute in the tree with q, v and
vdot held at zero: kinematically that is a weld, so the free dynamics are the
same, and the inverse dynamics then also returns the generalized force each
locked revolute must carry.  Because a joint's three revolutes meet at the
joint point and the intermediate bodies are massless, joint j's three
generalized forces are ``g_j = E_j^T m_j``, where ``m_j`` is the moment the
parent exerts on the distal sub-chain about the joint point (child frame); so
``m_j = T_j^T g_j`` gives the constraint moments of section 4.4.8 from Drake's
own inverse dynamics, with no hand-written Newton-Euler recursion needing its
own checking.  The constraint part ``m_j - tau_j`` is orthogonal to the joint's
free axes (``E_j[:, free]^T (m_j - tau_j) = 0``): all of ``m_j - tau_j`` for a
locked joint, zero for a fully free one, and for a partly free joint (a
universal joint, say) the reaction moment perpendicular to its free axes,
whose child-frame components need not vanish one by one.  Like eq. (4.60),
this recovery is singular at ``theta_2 = +-pi/2`` (gimbal lock), which the
model's range excludes.

The float MultibodyPlant is built once (`MakeMultibodyTwinPlant`); the
AutoDiffXd instantiation uses ``plant.ToAutoDiffXd()``.  Each instance keeps
one plant context, set from the system context before every use (so one
instance must not be evaluated from several threads at once).  One cache
entry, depending on the state and both inputs, holds everything an evaluation
produces; ``state`` and ``com_position`` do not depend on the inputs.

Public API
----------
``MultibodyTwin(params, translational_input="acceleration")`` (and
``MultibodyTwin_[AutoDiffXd]``); port accessors ``get_*_port()`` (also the Kane
plant's ``get_control_input_port``); ``CalcLinkAngularAccelerations(context,
relative_to_ship=False)`` (4, 3) in S; ``bryant_rates(q, v)`` and its inverse
``generalized_speeds(q, bryant_rates)``; ``get_multibody_plant()`` and
``plant_indices``; ``MakeMultibodyTwinPlant(params)``; ``bryant_rotation``,
``bryant_rate_matrix`` (`data_io.kinematics`', where the rotation kinematics
are written, re-exported).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.math import inv as drake_inv
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (FixedOffsetFrame, QuaternionFloatingJoint, RevoluteJoint,
                                    RotationalInertia, SpatialInertia)
from pydrake.systems.framework import ContinuousStateIndex, LeafSystem_, ValueProducer
from pydrake.systems.scalar_conversion import TemplateSystem
from scipy.linalg.lapack import dposv

from data_io.errors import ParameterError
from data_io.frames import person_rotation
from data_io.kinematics import (bryant_entries, bryant_rate_matrix, bryant_rotation, cross,
                                inverse_rate_matrix_entries, matrix_transpose_vector_entries, matrix_vector_entries,
                                rate_matrix_derivative_entries, rate_matrix_entries)
from data_io.ship_motion import SHIP_ANGLES, SHIP_ANGULAR_ACCELERATION, SHIP_ANGULAR_VELOCITY, SHIP_TRANSLATIONAL
from diagrams.parameters import DOF_NAMES, JOINT_NAMES, PendulumParameters

__all__ = ["MultibodyTwin", "MultibodyTwin_", "MakeMultibodyTwinPlant", "MultibodyTwinPlantIndices",
           "bryant_rotation", "bryant_rate_matrix"]

TRANSLATIONAL_INPUTS = ("acceleration", "specific_force")
_AXES = (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]))


# --------------------------------------------------------------------------
# Bryant-angle kinematics: data_io.kinematics' formulas on Python scalars
# (float or AutoDiffXd; `.tolist()` first: float arithmetic beats numpy-scalar arithmetic)
# --------------------------------------------------------------------------

def _rotation_from_trig(c, s):
    """``R_JK = Rx Ry Rz`` (eqs. 4.1-4.4) from the cosines and sines (3,) of the three Bryant angles."""
    c1, c2, c3 = c.tolist()
    s1, s2, s3 = s.tolist()
    return np.array(bryant_entries(c1, s1, c2, s2, c3, s3)).reshape(3, 3)


def _pitch_yaw_trig(c, s):
    """``[(c2, s2, c3, s3)]`` of each joint, Python scalars, from cos/sin arrays (n, 3)."""
    return [(c2, s2, c3, s3) for (_, c2, c3), (_, s2, s3) in zip(c.tolist(), s.tolist())]


def _rate_matrix_times(trig, x):
    """``E x`` of one joint (``w_rel = E theta_dot``); ``trig``: its (c2, s2, c3, s3)."""
    return matrix_vector_entries(rate_matrix_entries(*trig), *x.tolist())


def _inverse_rate_matrix_times(trig, x):
    """``T x = E^-1 x`` of one joint (eq. 4.60: ``theta_dot = T w_rel``)."""
    return matrix_vector_entries(inverse_rate_matrix_entries(*trig), *x.tolist())


def _rate_matrix_transpose_times(c, s, tau):
    """``E_j^T tau_j`` for each joint j (rows of c, s, tau, shape (n, 3)): generalized forces of a moment."""
    return np.array([matrix_transpose_vector_entries(rate_matrix_entries(*trig), *t)
                     for trig, t in zip(_pitch_yaw_trig(c, s), tau.tolist())])


def _inverse_rate_matrix_transpose_times(c, s, g):
    """``T_j^T g_j = E_j^-T g_j`` for each joint j: the moment whose generalized forces are g_j."""
    return np.array([matrix_transpose_vector_entries(inverse_rate_matrix_entries(*trig), *gj)
                     for trig, gj in zip(_pitch_yaw_trig(c, s), g.tolist())])


def _quaternion_from_half_trig(c, s):
    """Unit quaternion (w, x, y, z) of ``Rx Ry Rz`` from cos/sin of the half angles."""
    cx, cy, cz = c.tolist()
    sx, sy, sz = s.tolist()
    return np.array([cx * cy * cz - sx * sy * sz, sx * cy * cz + cx * sy * sz,
                     cx * sy * cz - sx * cy * sz, sx * sy * cz + cx * cy * sz])


# --------------------------------------------------------------------------
# The MultibodyPlant
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class MultibodyTwinPlantIndices:
    """Where the twin's quantities sit in the MultibodyPlant's q and v vectors."""

    ship_q: np.ndarray  # (7,) quaternion (w, x, y, z) then p_WO_W
    ship_v: np.ndarray  # (6,) w_WS_W then v_WO_W; the dual generalized forces are (moment about O, force), W
    dof_q: np.ndarray  # (12,) the revolute of each DOF_NAMES angle
    dof_v: np.ndarray  # (12,)
    link_bodies: tuple  # BodyIndex of links 1..4


def MakeMultibodyTwinPlant(params: PendulumParameters):
    """A finalized continuous float MultibodyPlant of the massless ship and the pendulum.

    All twelve revolutes are present whatever ``params.free`` says; the twin
    holds the locked ones at zero.  Returns ``(plant, MultibodyTwinPlantIndices)``.
    """
    plant = MultibodyPlant(time_step=0.0)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -params.gravity])
    ship = plant.AddRigidBody("ship", SpatialInertia.Zero())
    ship_joint = plant.AddJoint(QuaternionFloatingJoint("ship_motion", plant.world_frame(), ship.body_frame()))
    parent = plant.AddFrame(FixedOffsetFrame("person_frame", ship.body_frame(),
                                             RigidTransform(RotationMatrix.MakeZRotation(params.direction))))
    revolutes, links = [], []
    for joint_name, link in zip(JOINT_NAMES, params.links):
        inertia = SpatialInertia.MakeFromCentralInertia(link.mass, np.array(link.com),
                                                        RotationalInertia(*link.inertia))
        body = plant.AddRigidBody(link.name, inertia)
        chain = [plant.AddRigidBody(f"{joint_name}_gimbal_{k}", SpatialInertia.Zero()) for k in (1, 2)] + [body]
        frame = parent
        for axis_name, axis, child in zip(("roll", "pitch", "yaw"), _AXES, chain):
            revolutes.append(plant.AddJoint(RevoluteJoint(f"{joint_name}_{axis_name}", frame,
                                                          child.body_frame(), axis)))
            frame = child.body_frame()
        links.append(body)
        parent = plant.AddFrame(FixedOffsetFrame(f"{link.name}_distal_joint", body.body_frame(),
                                                 RigidTransform(np.array(link.joint_to_joint))))
    plant.Finalize()
    assert tuple(j.name() for j in revolutes) == DOF_NAMES
    indices = MultibodyTwinPlantIndices(
        ship_q=np.arange(ship_joint.position_start(), ship_joint.position_start() + 7),
        ship_v=np.arange(ship_joint.velocity_start(), ship_joint.velocity_start() + 6),
        dof_q=np.array([j.position_start() for j in revolutes]),
        dof_v=np.array([j.velocity_start() for j in revolutes]),
        link_bodies=tuple(b.index() for b in links))
    return plant, indices


def _solve_positive_definite(A, b):
    """x = A^-1 b for the symmetric positive definite pendulum block M22 (LAPACK dposv)."""
    _, x, info = dposv(A, b)
    if info != 0:
        raise RuntimeError(f"MultibodyTwin: pendulum mass matrix not positive definite (dposv info {info})")
    return x


class _Evaluation:
    """Everything one evaluation of the dynamics produces (the cache entry's value)."""

    __slots__ = ("qdot", "vdot", "vdot_plant", "R_WS", "reaction_force", "ankle_moment", "joint_moments",
                 "constraint_moments")


# --------------------------------------------------------------------------
# The system
# --------------------------------------------------------------------------

@TemplateSystem.define("MultibodyTwin_", T_list=[float, AutoDiffXd])
def MultibodyTwin_(T):

    class Impl(LeafSystem_[T]):
        """Prescribed-ship-motion MultibodyPlant twin of the four-link pendulum (see module docstring).

        Equation form: ``M(q) vdot + C(q, v) = tau_g(q) + J^T tau`` of the
        ship-plus-pendulum MultibodyPlant, solved for the free pendulum rows with
        the ship rows' accelerations prescribed by ``ship_motion``.
        """

        def _construct(self, params: PendulumParameters, translational_input: str = "acceleration",
                       float_plant=None, converter=None):
            """``float_plant``: ``MakeMultibodyTwinPlant(params)``'s result to reuse (scalar conversion)."""
            LeafSystem_[T].__init__(self, converter)
            if translational_input not in TRANSLATIONAL_INPUTS:
                raise ParameterError(f"translational_input must be one of {TRANSLATIONAL_INPUTS}, "
                                     f"got {translational_input!r}", name="translational_input",
                                     expected=" or ".join(map(repr, TRANSLATIONAL_INPUTS)))
            self.params = params
            self.translational_input = translational_input
            self._float_plant = MakeMultibodyTwinPlant(params) if float_plant is None else float_plant
            plant, ix = self._float_plant
            self._plant = plant if T == float else plant.ToAutoDiffXd()
            self._plant_context = self._plant.CreateDefaultContext()
            self._indices = ix
            if T == float:
                self._zeros = np.zeros
                self._solve = _solve_positive_definite
            else:
                self._zeros = lambda n: np.full(n, AutoDiffXd(0.0), dtype=object)
                self._solve = lambda A, b: drake_inv(A) @ b
            self._specific_force = translational_input == "specific_force"
            self._R_SP = person_rotation(params.direction)

            # which DOF are free, and where they sit in the plant's v
            self._free = np.array(params.free)
            self._fully_free_joints = tuple(int(j) for j in np.flatnonzero(self._free.reshape(4, 3).all(axis=1)))
            self.nq = int(self._free.sum())
            self._plant_num_q, self._plant_num_v = self._plant.num_positions(), self._plant.num_velocities()
            self._num_plant_states = self._plant_num_q + self._plant_num_v
            self._free_v = ix.dof_v[self._free]
            self._ship_and_free_v = np.concatenate([ix.ship_v, self._free_v])
            self._index_21 = np.ix_(self._free_v, ix.ship_v)
            self._index_22 = np.ix_(self._free_v, self._free_v)
            self._plant_state_scatter = np.concatenate([ix.ship_q[:4], ix.dof_q, self._plant_num_q + ix.ship_v[:3],
                                                        self._plant_num_q + ix.dof_v])

            # state, ports and the one cache entry every dynamics output reads
            self._ship_motion_port = self.DeclareVectorInputPort("ship_motion", 12)
            self._control_moments_port = self.DeclareVectorInputPort("control_moments", 12)
            self._state_port = None
            if self.nq:
                self.DeclareContinuousState(self.nq, self.nq, 0)
                self._state_port = self.DeclareStateOutputPort("state", ContinuousStateIndex(0))
            ship_ticket = self.input_port_ticket(self._ship_motion_port.get_index())
            control_ticket = self.input_port_ticket(self._control_moments_port.get_index())
            self._evaluation = self.DeclareCacheEntry(
                "dynamics evaluation", ValueProducer(allocate=lambda: AbstractValue.Make(_Evaluation()),
                                                     calc=self._CalcEvaluation),
                prerequisites_of_calc={self.xc_ticket(), ship_ticket, control_ticket})
            dynamics = {self._evaluation.ticket()}
            self._reaction_force_port = self.DeclareVectorOutputPort(
                "reaction_force", 3, self._CalcReactionForce, prerequisites_of_calc=dynamics)
            self._ankle_moment_port = self.DeclareVectorOutputPort(
                "ankle_moment", 3, self._CalcAnkleMoment, prerequisites_of_calc=dynamics)
            self._com_position_port = self.DeclareVectorOutputPort(
                "com_position", 3, self._CalcComPosition, prerequisites_of_calc={self.xc_ticket()})
            self._joint_constraint_moments_port = self.DeclareVectorOutputPort(
                "joint_constraint_moments", 12, self._CalcJointConstraintMoments, prerequisites_of_calc=dynamics)
            self._energy_port = self.DeclareVectorOutputPort(
                "energy", 1, self._CalcEnergy, prerequisites_of_calc={self.xc_ticket(), ship_ticket})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.translational_input, float_plant=other._float_plant,
                            converter=converter)

        # ---- port accessors -------------------------------------------------
        def get_ship_motion_input_port(self):
            return self._ship_motion_port

        def get_control_moments_input_port(self):
            return self._control_moments_port

        get_control_input_port = get_control_moments_input_port  # the Kane plant's name

        def get_state_output_port(self):
            """The ``state`` port; GRM3D (no free DOF) has none, as the Kane plant."""
            if self._state_port is None:
                raise RuntimeError("MultibodyTwin: no free DOF, so no state and no `state` port")
            return self._state_port

        def get_reaction_force_output_port(self):
            return self._reaction_force_port

        def get_ankle_moment_output_port(self):
            return self._ankle_moment_port

        def get_com_position_output_port(self):
            return self._com_position_port

        def get_joint_constraint_moments_output_port(self):
            return self._joint_constraint_moments_port

        def get_energy_output_port(self):
            return self._energy_port

        def get_multibody_plant(self):
            """The internal MultibodyPlant (of this instance's scalar type); positions per `plant_indices`."""
            return self._plant

        @property
        def plant_indices(self) -> MultibodyTwinPlantIndices:
            return self._indices

        # ---- state conversions ----------------------------------------------
        def _joint_kinematics(self, q, v, extra_angles):
            """Bryant angles and rates (4, 3) of all joints (locked ones zero), their cos and sin.

            ``extra_angles`` get their cos and sin from the same trigonometric
            pass (the ship's Bryant angles and half angles).  Returns
            ``theta, rates, c, s, extra_c, extra_s``.
            """
            theta = self._zeros(12)
            theta[self._free] = q
            angles = np.concatenate([theta, extra_angles])
            c_all, s_all = np.cos(angles), np.sin(angles)
            c, s = c_all[:12].reshape(4, 3), s_all[:12].reshape(4, 3)
            rates = self._zeros(12)
            rates[self._free] = v  # the Bryant rates, for partly free joints
            rates = rates.reshape(4, 3)
            if self._fully_free_joints:
                trig = _pitch_yaw_trig(c, s)
                for j in self._fully_free_joints:
                    rates[j] = _inverse_rate_matrix_times(trig[j], rates[j])  # eq. (4.60): theta_dot = T w_rel
            return theta.reshape(4, 3), rates, c, s, c_all[12:], s_all[12:]

        def bryant_rates(self, q, v):
            """The free Bryant-angle rates (nq,) for state (q, v): ``qdot`` of this system."""
            return self._joint_kinematics(np.asarray(q), np.asarray(v), self._zeros(0))[1].reshape(12)[self._free]

        def generalized_speeds(self, q, bryant_rates):
            """Inverse of `bryant_rates`: v (nq,) from the free angles and their rates."""
            c, s = self._joint_kinematics(np.asarray(q), np.asarray(bryant_rates), self._zeros(0))[2:4]
            rates = self._zeros(12)
            rates[self._free] = bryant_rates
            rates = rates.reshape(4, 3)
            trig = _pitch_yaw_trig(c, s) if self._fully_free_joints else ()
            for j in self._fully_free_joints:
                rates[j] = _rate_matrix_times(trig[j], rates[j])  # w_rel = E theta_dot
            return rates.reshape(12)[self._free]

        # ---- the one evaluation ---------------------------------------------
        def _state(self, context):
            if not self.nq:
                return self._zeros(0), self._zeros(0)
            x = context.get_continuous_state_vector().CopyToVector()
            return x[:self.nq], x[self.nq:]

        def _set_plant_state(self, context, with_ship=True):
            """Set the plant context from the system context.

            Plant q: ship quaternion (R_WS), ship position zero, the twelve
            angles; plant v: w_WS_W, v_WO = 0 (Galilean invariance: the
            pendulum feels only O's acceleration), the twelve Bryant rates.
            With ``with_ship=False`` the ship is level and still (world = S).
            Returns ``(ship, R_WS, theta, rates, c, s)``.
            """
            q, v = self._state(context)
            ship = self._ship_motion_port.Eval(context) if with_ship else self._zeros(12)
            theta, rates, c, s, c_ship, s_ship = self._joint_kinematics(
                q, v, np.concatenate([ship[SHIP_ANGLES], 0.5 * ship[SHIP_ANGLES]]))
            R_WS = _rotation_from_trig(c_ship[0:3], s_ship[0:3])
            x_plant = self._zeros(self._num_plant_states)
            x_plant[self._plant_state_scatter] = np.concatenate([
                _quaternion_from_half_trig(c_ship[3:6], s_ship[3:6]), theta.reshape(12),
                R_WS @ ship[SHIP_ANGULAR_VELOCITY], rates.reshape(12)])
            self._plant.SetPositionsAndVelocities(self._plant_context, x_plant)
            return ship, R_WS, theta, rates, c, s

        def _CalcEvaluation(self, context, abstract_value):
            ix, plant, pc = self._indices, self._plant, self._plant_context
            ship, R_WS, theta, rates, c, s = self._set_plant_state(context)
            if self._control_moments_port.HasValue(context):
                tau = self._control_moments_port.Eval(context).reshape(4, 3)
            else:
                tau = np.zeros((4, 3))

            # prescribed ship accelerations vdot1 = (alpha_WS_W, a_WO_W)
            a_WO_S = ship[SHIP_TRANSLATIONAL]
            if self._specific_force:
                a_WO_S = a_WO_S - self.params.gravity * R_WS[2, :]  # a_WO = f + R_SW g_W
            vdot1 = np.concatenate([R_WS @ ship[SHIP_ANGULAR_ACCELERATION], R_WS @ a_WO_S])

            # mass matrix, and velocity terms minus gravity, of the ship-plus-pendulum plant
            M = plant.CalcMassMatrix(pc)
            bias = plant.CalcBiasTerm(pc) - plant.CalcGravityGeneralizedForces(pc)  # C(q, v) - tau_g(q)

            vdot_plant = self._zeros(self._plant_num_v)
            vdot_plant[ix.ship_v] = vdot1
            if self.nq:
                # control moments as generalized forces: E_j^T tau_j on joint j's revolutes
                tau_generalized = _rate_matrix_transpose_times(c, s, tau).reshape(12)[self._free]
                # eq. (4.50): M22 vdot2 = tau2 - C2 + tau_g2 - M21 vdot1
                rhs = tau_generalized - bias[self._free_v] - M[self._index_21] @ vdot1
                vdot_plant[self._free_v] = self._solve(M[self._index_22], rhs)

            # inverse dynamics, M vdot + C - tau_g, with the full vdot and no applied forces
            # (sections 4.4.7-4.4.9): ship rows = spatial force of the ship on the person at O
            # (moment, force; W); joint rows = E_j^T m_j, m_j the moment on the distal links
            used = self._ship_and_free_v
            generalized = M[:, used] @ vdot_plant[used] + bias
            wrench_W = generalized[ix.ship_v]
            m_joint = _inverse_rate_matrix_transpose_times(c, s, generalized[ix.dof_v].reshape(4, 3))

            result = _Evaluation()
            result.qdot = result.vdot = self._zeros(0)
            result.R_WS = R_WS
            result.vdot_plant = vdot_plant
            result.reaction_force = R_WS.T @ wrench_W[3:6]
            result.ankle_moment = R_WS.T @ wrench_W[0:3]
            result.joint_moments = m_joint.reshape(12)
            result.constraint_moments = (m_joint - tau).reshape(12)
            if self.nq:
                speeds_dot = vdot_plant[ix.dof_v].reshape(4, 3)  # Bryant accelerations
                trig = _pitch_yaw_trig(c, s) if self._fully_free_joints else ()
                for j in self._fully_free_joints:
                    # d/dt (E theta_dot) = E theta_ddot + Edot theta_dot
                    d1, d2, d3 = rates[j].tolist()
                    Edot_rates = matrix_vector_entries(rate_matrix_derivative_entries(*trig[j], d2, d3), d1, d2, d3)
                    speeds_dot[j] = np.add(_rate_matrix_times(trig[j], speeds_dot[j]), Edot_rates)
                result.qdot = rates.reshape(12)[self._free]
                result.vdot = speeds_dot.reshape(12)[self._free]  # DoCalcTimeDerivatives: (qdot, vdot)
            abstract_value.set_value(result)

        def _Evaluate(self, context) -> _Evaluation:
            return self._evaluation.Eval(context)

        # ---- dynamics and outputs ------------------------------------------
        def DoCalcTimeDerivatives(self, context, derivatives):
            result = self._Evaluate(context)
            derivatives.get_mutable_vector().SetFromVector(np.concatenate([result.qdot, result.vdot]))

        def _CalcReactionForce(self, context, output):
            output.SetFromVector(self._Evaluate(context).reaction_force)

        def _CalcAnkleMoment(self, context, output):
            output.SetFromVector(self._Evaluate(context).ankle_moment)

        def _CalcJointConstraintMoments(self, context, output):
            output.SetFromVector(self._Evaluate(context).constraint_moments)

        def _CalcComPosition(self, context, output):
            """p_OCm_P, from the plant's CoM with the ship level and still (world = S)."""
            self._set_plant_state(context, with_ship=False)
            p_OCm_S = self._plant.CalcCenterOfMassPositionInWorld(self._plant_context)
            output.SetFromVector(self._R_SP.T @ p_OCm_S)

        def _CalcEnergy(self, context, output):
            """Kinetic + potential energy of the plant, whose v_WO and p_WO are zero."""
            self._set_plant_state(context)
            pc = self._plant_context
            output.SetFromVector([self._plant.CalcKineticEnergy(pc) + self._plant.CalcPotentialEnergy(pc)])

        # ---- for the Kane comparison -----------------------------------------
        def EvalAll(self, context) -> dict:
            """Every quantity by name, with the Kane plant's `EvalAll` keys and layouts.

            ``qdot``, ``vdot`` (nq each), ``reaction_force``, ``ankle_moment``,
            ``com_position`` (3 each), ``joint_constraint_moments``, ``joint_moments``
            (12 each: the moment the parent exerts on the distal links about each
            joint, control plus constraint, child frame),
            ``link_angular_accelerations`` (12: ``alpha_WK_S`` link by link),
            ``energy`` (1).
            """
            result = self._Evaluate(context)
            return {"qdot": result.qdot, "vdot": result.vdot, "reaction_force": result.reaction_force,
                    "ankle_moment": result.ankle_moment,
                    "com_position": self._com_position_port.Eval(context),
                    "joint_constraint_moments": result.constraint_moments, "joint_moments": result.joint_moments,
                    "link_angular_accelerations": self.CalcLinkAngularAccelerations(context).reshape(12),
                    "energy": self._energy_port.Eval(context)}

        def CalcLinkAngularAccelerations(self, context, *, relative_to_ship: bool = False):
            """Angular accelerations of links 1..4 expressed in the ship frame S, array (4, 3).

            Default: inertial, ``alpha_WK_S``.  With ``relative_to_ship=True``:
            ``alpha_SK_S``, the S-frame time derivative of the links' angular
            velocity relative to the ship, ``w_SK``.
            """
            result = self._Evaluate(context)
            ship, R_WS = self._set_plant_state(context)[:2]
            plant, pc = self._plant, self._plant_context
            A = plant.CalcSpatialAccelerationsFromVdot(pc, result.vdot_plant)
            alpha_WK_W = np.array([A[int(b)].rotational() for b in self._indices.link_bodies])
            alpha_WK_S = alpha_WK_W @ R_WS  # row-wise R_SW alpha
            if not relative_to_ship:
                return alpha_WK_S
            w_WS_S, alpha_WS_S = ship[SHIP_ANGULAR_VELOCITY], ship[SHIP_ANGULAR_ACCELERATION]
            w_WK_S = np.array([plant.EvalBodySpatialVelocityInWorld(pc, plant.get_body(b)).rotational()
                               for b in self._indices.link_bodies]) @ R_WS
            w_SK_S = w_WK_S - w_WS_S
            # alpha_WK = alpha_WS + d^S/dt w_SK + w_WS x w_SK (all in S)
            return alpha_WK_S - alpha_WS_S - cross(w_WS_S, w_SK_S)

    return Impl


MultibodyTwin = MultibodyTwin_[None]
