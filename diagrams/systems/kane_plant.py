"""The matrix-Kane four-link pendulum on a moving ship deck (thesis section 4.4).

Frames, points and coordinates
------------------------------
Frames and points are those of the symbol table in `diagrams.parameters`
(W/0 inertial, S/1 the ship with origin at the deck point O, P/2 the person,
L1..L4/3..6 the links); rotation matrices ``R_JK = Rx Ry Rz`` of the Bryant
angles map K-expressed column vectors to J.

The thesis' 18 generalized speeds (eq. 4.10) are the ship's body-fixed angular
velocity (3), the ship's translational speeds (3) and three relative angular
velocity components per joint (12).  The ship's six are prescribed, so only
the pendulum partition is solved (eq. 4.50): A4 vdot = d2 - A3 ydot1.

State (``DeclareContinuousState(n, n, 0)``, n = number of free DOF):

- q: the free Bryant angles of each joint (child relative to parent), in
  `parameters.DOF_NAMES` order.  Locked angles are not in the state: they are
  exactly zero.
- v: per joint, if all three of its angles are free, the thesis' speeds: the
  body-fixed relative angular velocity of the child w.r.t. its parent,
  expressed in the child frame, with qdot = T(theta) v (eq. 4.60).  If only
  one or two are free, their Bryant rates.

Why joint-specific speeds for partly locked joints.  The thesis locks a DOF by
zeroing a body-fixed relative angular velocity component (section 4.4.8).
That does not keep the Bryant angle at zero: from eq. 4.60, theta3_dot =
omega3 - tan(theta2) (cos(theta3) omega1 - sin(theta3) omega2), which is not
zero with omega3 = 0 once roll and pitch are non-zero.  Here a partly locked
joint's speeds are the rates of its free angles, and its partial angular
velocities are the matching columns of E(theta) (omega_rel = E theta_dot, the
inverse of eq. 4.60), with their time derivative in the velocity terms.  A
locked angle is then identically zero and the constraint moment is exactly
orthogonal to the joint's free motion.

Inputs
------
- ``ship_motion`` (12): [Bryant angles of the ship (3, rad), ship angular
  velocity in the ship frame (3, rad/s), ship angular acceleration in the ship
  frame (3, rad/s^2), translational input (3, m/s^2)].  With
  ``translational_input="acceleration"`` (default) the last three are the
  inertial acceleration a_O of the deck point expressed in the ship frame
  (gravity excluded); with ``"specific_force"`` they are what an accelerometer
  at O reads, f = a_O - g, expressed in the ship frame.
- ``control_moments`` (12): three per joint, expressed in the child link's
  frame, acting +tau on the child and -tau on the parent (the ship, for the
  ankle).  Zero if unconnected.

The thesis' translational speeds x-dot^{1s} are the ship-frame components of
O's velocity, so its x-double-dot^{1s} is their time derivative, which is not
O's acceleration: a_O (ship frame) = x-double-dot^{1s} + omega x x-dot^{1s}.
With a recorded a_O the thesis' form needs the ship velocity as well.  The
pendulum's dynamics depend on a_O only, not on O's velocity (the ship-velocity
terms of B and C cancel against omega x x-dot^{1s}), so this plant takes a_O,
is invariant to any ship translational velocity, and never needs it.

Outputs
-------
- ``state``: (q, v).
- ``reaction_force`` (3): force of the ship on the person at O, ship frame
  (eq. 4.53, f^{1s}).
- ``ankle_moment`` (3): moment of the ship on the person about O, ship frame:
  the ankle control moment plus constraint moments about locked ankle axes.
- ``com_position`` (3): whole-body CoM relative to O, in frame 2.
- ``joint_constraint_moments`` (12): per joint, the moment the parent exerts on
  the distal links about the joint point minus the control moment, child
  frame (eq. 4.54's reaction moments).  It has no component along the joint's
  free axes (the columns of E(theta) for its free angles); for a fully free
  joint it is zero.
- ``energy`` (1): kinetic plus potential energy in the non-rotating frame
  translating with O (O's velocity taken as zero, height measured from O).
  `CalcInertialEnergy` adds O's velocity and height.

Equation form: A(q) vdot = f(q, u) - B(q) v - C(q, v) v, where (eq. 4.44 prints
C x for the C x-dot it means) A is eq. 4.40, B v + C v the velocity terms of
eqs. 4.41-4.42 (plus the ship-acceleration terms A3 ydot1 of eq. 4.50), f the
gravity and control moments of eqs. 4.43-4.47.  The arithmetic lives in
`diagrams.systems.kane_kernel`, compiled; the AutoDiffXd instantiation differentiates
it by complex step (exact to rounding) and applies the chain rule.
"""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import InitializeAutoDiff
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import ContinuousStateIndex, LeafSystem_, ValueProducer
from pydrake.systems.scalar_conversion import TemplateSystem

from data_io.ship_motion import SHIP_MOTION_VECTOR_NAMES
from data_io.errors import ParameterError
from data_io.frames import person_rotation

import diagrams.systems.kane_kernel as kk
from diagrams.parameters import DOF_NAMES, PendulumParameters
from diagrams.systems.scalar_generic import COMPLEX_STEP, SCALAR_TYPES, values_and_gradients

#: Ship-motion port layout, shared by every plant and source (the ship-motion
#: type's vector, `data_io.ship_motion.ShipMotion.as_vector_array`).
SHIP_MOTION_NAMES = SHIP_MOTION_VECTOR_NAMES
SHIP_MOTION_SIZE = len(SHIP_MOTION_NAMES)
CONTROL_SIZE = 12

_OUTPUT_SIZES = {"reaction_force": 3, "ankle_moment": 3, "com_position": 3,
                 "joint_constraint_moments": 12, "energy": 1}


class KaneModel:
    """The compiled kernel's packed parameters for one `PendulumParameters`.

    Plain float arrays; shared by the plant, inverse dynamics and tests.
    """

    def __init__(self, params: PendulumParameters, translational_input: str = "acceleration"):
        if translational_input not in ("acceleration", "specific_force"):
            raise ParameterError(f"translational_input must be 'acceleration' or 'specific_force', "
                                 f"got {translational_input!r}", name="translational_input",
                                 expected="'acceleration' or 'specific_force'")
        self.params = params
        self.translational_input = translational_input
        links = params.links
        self.mass = np.array([l.mass for l in links], float)
        self.com = np.array([l.com for l in links], float)
        self.qvec = np.array([l.joint_to_joint for l in links], float)
        self.inertia = np.array([l.inertia for l in links], float)
        self.R12 = person_rotation(params.direction)  # R_SP, thesis R^{12}
        self.free = np.array(params.free, np.int64)
        counts = self.free.reshape(4, 3).sum(axis=1)
        self.mode = np.array([kk.MODE_FREE if c == 3 else kk.MODE_LOCKED if c == 0 else kk.MODE_PARTIAL
                              for c in counts], np.int64)
        self.n = int(counts.sum())
        self.translational = (kk.TRANSLATIONAL_ACCELERATION if translational_input == "acceleration"
                              else kk.TRANSLATIONAL_SPECIFIC_FORCE)
        self.slices = kk.output_slices(self.n)
        self.num_outputs = kk.num_outputs(self.n)
        self._vdot0 = np.zeros(max(self.n, 1))
        # names of q and v
        self.position_names = tuple(n for n, f in zip(DOF_NAMES, params.free) if f)
        names = []
        for j in range(4):
            joint = DOF_NAMES[3 * j].split("_")[0]
            if self.mode[j] == kk.MODE_FREE:
                names += [f"{joint}_w{a}" for a in "xyz"]
            else:
                names += [f"{n}_rate" for n, f in zip(DOF_NAMES[3 * j:3 * j + 3], params.free[3 * j:3 * j + 3]) if f]
        self.velocity_names = tuple(names)

    def kernel_args(self) -> tuple:
        """The packed model arguments of every `diagrams.systems.kane_kernel` entry point."""
        return (self.n, self.mass, self.com, self.qvec, self.inertia, self.params.gravity, self.R12,
                self.free, self.mode, self.translational)

    def evaluate(self, q, v, ship, tau, vdot=None) -> np.ndarray:
        """All kernel outputs (float) for one state; `vdot` given means inverse dynamics."""
        z = np.concatenate((np.asarray(q, float).ravel(), np.asarray(v, float).ravel(),
                            np.asarray(ship, float).ravel(), np.asarray(tau, float).ravel()))
        if z.size != 2 * self.n + 24:
            raise ParameterError(f"expected {self.n} angles, {self.n} speeds, 12 ship-motion and 12 control values; "
                                 f"got {z.size} numbers in all", name="q, v, ship, tau",
                                 expected=f"{2 * self.n + 24} numbers in all")
        out = np.empty(self.num_outputs)
        if vdot is None:
            return kk.evaluate(z, *self.kernel_args(), 0, self._vdot0, out)
        vd = np.zeros(max(self.n, 1))
        vd[:self.n] = vdot
        return kk.evaluate(z, *self.kernel_args(), 1, vd, out)

    def evaluate_batch(self, states, ships, taus, vdot=None) -> dict[str, np.ndarray]:
        """Every kernel output, by name, for N samples at once (float, compiled loop).

        states: (N, 2n) = (q, v); ships: (N, 12); taus: (N, 12).  With `vdot`
        (N, n) the accelerations are prescribed (inverse dynamics, eq. 4.55);
        otherwise they are solved (eq. 4.50).
        """
        states = np.asarray(states, float).reshape(len(ships), 2 * self.n)
        Z = np.concatenate((states, np.asarray(ships, float), np.asarray(taus, float)), axis=1)
        N = Z.shape[0]
        VD = np.zeros((N, max(self.n, 1)))
        if vdot is not None:
            VD[:, :self.n] = vdot
        OUT = np.empty((N, self.num_outputs))
        kk.evaluate_batch(Z, *self.kernel_args(), 0 if vdot is None else 1, VD, OUT)
        return {name: OUT[:, sl] for name, sl in self.slices.items()}

    def evaluate_dict(self, q, v, ship, tau, vdot=None) -> dict[str, np.ndarray]:
        out = self.evaluate(q, v, ship, tau, vdot)
        return {name: out[s] for name, s in self.slices.items()}

    def bryant_rates(self, q, v) -> np.ndarray:
        """Time derivatives of the free Bryant angles (eq. 4.58's T v)."""
        return self.evaluate(q, v, np.zeros(12), np.zeros(12))[self.slices["qdot"]]


class _KernelEvaluation:
    """The value of `KanePlant`'s cache entry: every kernel output for one context."""

    __slots__ = ("out",)

    def __init__(self):
        self.out = None


@TemplateSystem.define("KanePlant_", T_list=SCALAR_TYPES)
def KanePlant_(T):

    class Impl(LeafSystem_[T]):
        """Matrix-Kane plant of the four-link pendulum on a moving deck (thesis section 4.4).

        .. pydrake_system::

            name: KanePlant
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

        See the module docstring for the ports' contents, the state and the
        equations.  The kernel runs once per context for all outputs: one
        cache entry (its prerequisites the state and both inputs) holds every
        kernel output, and every output port and `CalcMassMatrix`,
        `CalcActiveForces`, `CalcBiasForces` and `EvalAll` read it.  The float
        time derivatives call the kernel directly (the simulation's hot path;
        the cache's bookkeeping would add a fifth to it).
        """

        def _construct(self, params: PendulumParameters, translational_input: str = "acceleration",
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.params = params
            self.translational_input = translational_input
            self.model = KaneModel(params, translational_input)
            n = self.model.n
            self._n = n
            self._is_float = T == float
            self._ship = self.DeclareVectorInputPort("ship_motion", SHIP_MOTION_SIZE)
            self._tau = self.DeclareVectorInputPort("control_moments", CONTROL_SIZE)
            if n > 0:
                self.DeclareContinuousState(n, n, 0)
                self.DeclareStateOutputPort("state", ContinuousStateIndex(0))
            self._evaluation = self.DeclareCacheEntry(
                "kernel evaluation",
                ValueProducer(allocate=lambda: AbstractValue.Make(_KernelEvaluation()), calc=self._calc_evaluation),
                prerequisites_of_calc={self.xc_ticket(), self.input_port_ticket(self._ship.get_index()),
                                       self.input_port_ticket(self._tau.get_index())})
            outputs = {self._evaluation.ticket()}
            for name, size in _OUTPUT_SIZES.items():
                self.DeclareVectorOutputPort(name, size, self._make_output_calc(self.model.slices[name]),
                                             prerequisites_of_calc=outputs)
            self._zeros_tau = np.zeros(CONTROL_SIZE)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.translational_input, converter=converter)

        # ---- evaluation
        def _z(self, context):
            parts = []
            if self._n > 0:
                parts.append(context.get_continuous_state_vector().CopyToVector())
            parts.append(self._ship.Eval(context))
            parts.append(self._tau.Eval(context) if self._tau.HasValue(context) else self._zeros_tau)
            return parts

        def _kernel_outputs(self, context):
            """Every kernel output for this context, as an array of T (computed, not cached)."""
            m = self.model
            parts = self._z(context)
            if self._is_float:
                return kk.evaluate(np.concatenate(parts), *m.kernel_args(), 0, m._vdot0, np.empty(m.num_outputs))
            z, dz = values_and_gradients(parts)
            value = np.empty(m.num_outputs)
            dout = np.empty((m.num_outputs, dz.shape[1]))
            kk.evaluate_directional(z, dz, COMPLEX_STEP, *m.kernel_args(), 0, m._vdot0,
                                    np.zeros((m._vdot0.size, dz.shape[1])), value, dout)
            return InitializeAutoDiff(value, dout).reshape(-1)

        def _calc_evaluation(self, context, abstract_value):
            """The cache entry's calc."""
            abstract_value.get_mutable_value().out = self._kernel_outputs(context)

        def _evaluate(self, context):
            return self._evaluation.Eval(context).out

        def DoCalcTimeDerivatives(self, context, derivatives):
            # The simulation's hot path calls the kernel directly: reading the cache entry costs
            # about 2.3 of 11 us per float evaluation (two more Python-C++ crossings), and during a
            # simulation nothing else evaluates this context.  Outputs and the Calc methods share
            # the cache entry.
            out = self._kernel_outputs(context) if self._is_float else self._evaluate(context)
            derivatives.get_mutable_vector().SetFromVector(out[:2 * self._n])

        def _make_output_calc(self, sl):
            def calc(context, output):
                output.SetFromVector(self._evaluate(context)[sl])
            return calc

        # ---- the pieces of the equations, A4 vdot = f + b (eq. 4.50), for float or AutoDiffXd contexts
        def CalcMassMatrix(self, context) -> np.ndarray:
            """A4 (eq. 4.40's pendulum block), (n, n): symmetric positive definite."""
            return self._evaluate(context)[self.model.slices["mass_matrix"]].reshape(self._n, self._n)

        def CalcActiveForces(self, context) -> np.ndarray:
            """f (n): the generalized active forces of gravity and the control moments (eqs. 4.43-4.47)."""
            return self._evaluate(context)[self.model.slices["active_forces"]]

        def CalcBiasForces(self, context) -> np.ndarray:
            """b (n): minus the velocity terms (eqs. 4.41-4.42) and minus the ship-acceleration terms
            A3 ydot1 (eq. 4.50), so that A4 vdot = f + b."""
            return self._evaluate(context)[self.model.slices["bias_forces"]]

        # ---- conveniences for scripts and tests
        def get_ship_motion_input_port(self):
            return self._ship

        def get_control_input_port(self):
            return self._tau

        def EvalAll(self, context) -> dict:
            """Every kernel output for this context, by name (`kane_kernel.output_slices`)."""
            out = self._evaluate(context)
            return {name: out[s] for name, s in self.model.slices.items()}

        def CalcInertialEnergy(self, context, deck_velocity, deck_height):
            """Kinetic plus potential energy in the inertial frame, J.

            deck_velocity: O's inertial velocity expressed in the ship frame
            (m/s); deck_height: O's inertial height (m).
            """
            out = self.EvalAll(context)
            vO = np.asarray(deck_velocity)
            mt = self.params.total_mass
            return (out["energy"][0] + vO @ out["momentum"] + 0.5 * mt * (vO @ vO)
                    + mt * self.params.gravity * deck_height)

        @property
        def num_free(self) -> int:
            return self._n

    return Impl


KanePlant = KanePlant_[None]


def inverse_dynamics(params: PendulumParameters, ship_motion_vectors, q, v, vdot, *,
                     translational_input: str = "acceleration") -> dict[str, np.ndarray]:
    """Joint moments and reaction force that produce a prescribed motion (eq. 4.55).

    ship_motion_vectors: (N, 12) ship-motion vectors in the plant's port layout
    (`data_io.ship_motion.SHIP_MOTION_VECTOR_NAMES`); q, v, vdot: (N, n) angles,
    speeds and their derivatives of the free DOF (the plant's conventions).
    Returns ``joint_moments`` (N, 12): for each joint, the moment the parent
    exerts on the distal links about the joint point, child frame (the
    control moment needed about free axes; control plus constraint about
    locked ones); ``reaction_force`` (N, 3) and ``ankle_moment`` (N, 3) in the
    ship frame; ``link_angular_accelerations`` (N, 12) in the ship frame.
    """
    model = KaneModel(params, translational_input)
    n = model.n
    ship = np.atleast_2d(np.asarray(ship_motion_vectors, float))
    N = ship.shape[0]
    arrays = {}
    for name, arr, width in (("q", q, n), ("v", v, n), ("vdot", vdot, n)):
        a = np.asarray(arr, float).reshape(N, -1) if np.size(arr) else np.zeros((N, 0))
        if a.shape != (N, width):
            raise ParameterError(f"inverse_dynamics: {name} must have shape ({N}, {width}) for the free DOF "
                                 f"{model.position_names}, got {np.shape(arr)}", name=name,
                                 expected=f"shape ({N}, {width}): one row per ship-motion sample")
        if not np.all(np.isfinite(a)):
            bad = int(np.argwhere(~np.isfinite(a))[0, 0])
            raise ParameterError(f"inverse_dynamics: {name} is not finite at sample {bad}",
                                 name=f"{name}[sample {bad}]", expected="finite values in every sample")
        arrays[name] = a
    if ship.shape[1] != 12 or not np.all(np.isfinite(ship)):
        raise ParameterError(f"inverse_dynamics: ship_motion_vectors must be finite with shape ({N}, 12), "
                             f"got {ship.shape}", name="ship_motion_vectors",
                             expected=f"finite values of shape ({N}, 12)")
    out = model.evaluate_batch(np.concatenate((arrays["q"], arrays["v"]), axis=1), ship, np.zeros((N, 12)),
                               vdot=arrays["vdot"])
    return {name: out[name] for name in ("joint_moments", "reaction_force", "ankle_moment",
                                         "link_angular_accelerations")}
