"""Balance controllers for the ship-deck pendulum, as Drake TemplateSystems.

Each controller reads the plant's ``state`` and the ``ship_motion`` vector and
writes ``control_moments`` (12: three per joint, child-link frame, +tau on the
child), the plants' conventions (`diagrams.systems.kane_plant`; frames and
symbols: `diagrams.parameters`).

- `SensoryController`: the sensory-based controller of thesis section 5.5.
- `PSM3DController`: the single-link ankle controller of eqs. 4.69-4.71.
- `JointSpringDamperController`: springs and dampers on the joint angles
  (Table 4.5's gains for the CARTIP validation).

The sensory controller and its lean
-----------------------------------
Errors (eq. 5.23): the whole-body CoM's roll and pitch angles in the person's
frame 2 for the ankle, the joint angles for knee, hip and neck.  Error rates
(eqs. 5.24-5.25): each link's angular velocity relative to the ship, in
frame 2.  The thesis calls these absolute, but eq. 5.24 sums only relative
rates; ``error_rates="absolute"`` adds the ship's own angular velocity.
Moments: open loop (eq. 5.26) drives knee, hip and neck with the CoM errors,
closed loop (eq. 5.27) adds each joint's own error and rate, with the roll
gain k1, the pitch gain k2, the distribution h (eqs. 5.19-5.22) and the rate
factor 0.15; each output is scaled by ``a`` (Figure 5.9).

Eq. 5.22 prints h = [0, 0.88, 0.8, 0.1], but eqs. 5.19-5.21 divide each moment
by the ankle's, so the ankle's ratio is 1; with h1 = 0 the ankle has no
feedback and the upright closed loop has two positive eigenvalues (see
tests/test_controllers.py).  The default here is h = [1, 0.88, 0.8, 0.1].

Two error references (``error_reference``):

- ``"ship_vertical"`` (as published): e = CoM angle from the ship's vertical.
  A stiffness about the ship vertical leans the person downhill: quasi-static
  balance of k e = m g h (e - phi), with phi the acceleration-vector angle of
  eqs. 5.15-5.16 (the apparent vertical), gives
  ``e = -m g h / (k - m g h) * phi``: anti-correlated with phi, and large when
  k approaches m g h.
- ``"acceleration_vector"`` (the thesis' first version): e = CoM angle - phi,
  so quasi-static balance k (e - phi) = m g h (e - phi) holds at e = phi: the
  CoM aligns with the apparent vertical for any k > m g h.

A weighted vertical (``sensory_weight`` w, between the two): e = CoM angle - w phi.
A person who weighs the senses is neither reference.  Peterka's independent-channel
model (Peterka 2002, J Neurophysiol 88:1097; Mergner 2010 and Assländer & Peterka 2014
for a tilting support) orients the body to a sum of references with weights that add to
one, W_p + W_g (+ W_v) = 1: proprioception measures the body from the support surface
(here the deck's normal, phi's weight 0), graviception the gravito-inertial vertical
(the acceleration vector, weight 1), vision the visual scene (a cabin moves with the
deck, weight 0; the horizon is the true vertical, close to phi in the ship's band).
Healthy subjects on a support tilting by a few degrees give W_g of 0.3-0.7, rising with
the tilt's size.  The effective weight of phi is w = W_g (+ W_v for the horizon); it is
dimensionless, within [0, 1], and ``None`` keeps ``error_reference``'s (0 for
``"ship_vertical"``, 1 for ``"acceleration_vector"``).  Quasi-static balance
k (e - w phi) = m g h (e - phi) gives
``e = (w k - m g h) / (k - m g h) * phi``: w = 0 is the ship-vertical lean above, w = 1
the acceleration vector, and w = m g h / k holds the CoM on the deck's normal
(tests/test_sensory_weight.py::test_weighted_vertical_leans_as_the_statics_says).  The thesis'
two references are the ends of this continuum; the weight is linear in the moments
(k e = k theta - (k w) phi), so `sysid.identification.identify_gains` can fit it.

Angle signs: roll is about +X (positive lifts the left side, so a CoM to the
left is a negative roll angle, eq. 5.15's minus sign), pitch about +Y
(positive leans forward).  A static ship roll phi gives an acceleration roll
angle of -phi (the true vertical seen from the tilted deck).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

import diagrams.systems.closed_loop_kernel as clk
import diagrams.systems.controller_kernels as ck
import diagrams.systems.scalar_generic as scalar_generic
from diagrams.systems.scalar_generic import SCALAR_TYPES
from diagrams.systems.kane_plant import CONTROL_SIZE, SHIP_MOTION_SIZE, KaneModel
from data_io.checks import check_parameter
from data_io.errors import ParameterError
from diagrams.parameters import CONTROLLED, DOF_NAMES, PendulumParameters

#: Largest |k1|, |k2|, N m/rad: a hundred times the thesis' 950 and far above any person's
#: ankle stiffness (a few thousand); beyond it the closed loop is too stiff to integrate.
GAIN_LIMIT = 1e5
#: Largest |h| of the distribution and |a| of the output scaling (ratios, about 1 in the thesis).
RATIO_LIMIT = 100.0
#: Largest |rate factor|, s (the thesis' 0.15 s).
RATE_FACTOR_LIMIT = 10.0


@dataclass(frozen=True)
class SensoryControllerParameters:
    """Gains of the sensory-based controller (section 5.5).

    Construction checks every number: finite and within `GAIN_LIMIT`, `RATIO_LIMIT`,
    `RATE_FACTOR_LIMIT` (a `data_io.errors.ParameterError` otherwise), so that a NaN gain
    never reaches an integrator.
    """

    roll_gain: float = 950.0  # N m/rad, k1: a Table 5.3-style weighted slope (its sample: 952.76)
    pitch_gain: float = 950.0  # N m/rad, k2
    distribution: tuple = (1.0, 0.88, 0.8, 0.1)  # h: ankle, knee, hip, neck (eqs. 5.19-5.22, ankle = 1)
    rate_factor: float = 0.15  # s, error-rate gain relative to the angle gain (eq. 5.27)
    output_scaling: tuple = (1.0,) * 7  # a (Figure 5.9), one per controlled DOF
    error_reference: str = "ship_vertical"  # or "acceleration_vector"
    error_rates: str = "relative_to_ship"  # or "absolute" (adds the ship's angular velocity)
    #: dimensionless w in [0, 1], the acceleration vector's weight in the ankle's error e = theta - w phi
    #: (module docstring: Peterka 2002's graviceptive weight); None: error_reference's (0 or 1)
    sensory_weight: float | None = None

    def __post_init__(self):
        if self.error_reference not in ("ship_vertical", "acceleration_vector"):
            raise ParameterError(f"error_reference must be 'ship_vertical' or 'acceleration_vector', "
                                 f"got {self.error_reference!r}", name="error_reference",
                                 expected="'ship_vertical' or 'acceleration_vector'")
        if self.error_rates not in ("relative_to_ship", "absolute"):
            raise ParameterError(f"error_rates must be 'relative_to_ship' or 'absolute', got {self.error_rates!r}",
                                 name="error_rates", expected="'relative_to_ship' or 'absolute'")
        if len(self.distribution) != 4 or len(self.output_scaling) != 7:
            raise ParameterError("distribution needs 4 values (ankle, knee, hip, neck) and output_scaling 7",
                                 name="distribution" if len(self.distribution) != 4 else "output_scaling",
                                 expected="4 values in distribution, 7 in output_scaling")
        for name in ("roll_gain", "pitch_gain"):
            object.__setattr__(self, name, check_parameter(getattr(self, name), name, -GAIN_LIMIT, GAIN_LIMIT,
                                                           "N m/rad"))
        object.__setattr__(self, "rate_factor", check_parameter(self.rate_factor, "rate_factor",
                                                                -RATE_FACTOR_LIMIT, RATE_FACTOR_LIMIT, "s"))
        if self.sensory_weight is not None:
            object.__setattr__(self, "sensory_weight", check_parameter(self.sensory_weight, "sensory_weight",
                                                                       0.0, 1.0))
        for name in ("distribution", "output_scaling"):
            values = tuple(check_parameter(x, f"{name}[{k}]", -RATIO_LIMIT, RATIO_LIMIT)
                           for k, x in enumerate(getattr(self, name)))
            object.__setattr__(self, name, values)

    @property
    def weight(self) -> float:
        """w of e = theta - w phi: ``sensory_weight``, or error_reference's (0 ship vertical, 1 acceleration)."""
        if self.sensory_weight is not None:
            return float(self.sensory_weight)
        return 1.0 if self.error_reference == "acceleration_vector" else 0.0

    def per_output_gains(self) -> np.ndarray:
        """k1 h1, k2 h1, k2 h2, k1 h3, k2 h3, k1 h4, k2 h4 (eq. 5.27)."""
        k1, k2 = self.roll_gain, self.pitch_gain
        h1, h2, h3, h4 = self.distribution
        return np.array([k1 * h1, k2 * h1, k2 * h2, k1 * h3, k2 * h3, k1 * h4, k2 * h4])

    def replace(self, **changes) -> "SensoryControllerParameters":
        return dataclasses.replace(self, **changes)


def distribution_from_inertia(params: PendulumParameters, axis: int = 1) -> tuple[float, float, float, float]:
    """h from the links' inertias about their CoMs (eqs. 5.19-5.21), about `axis` (1 = pitch).

    The ankle's ratio is 1 by construction (eq. 5.22 prints 0).  The thesis then
    raised the neck's ratio to 0.1 by hand.
    """
    I = [link.inertia[axis] for link in params.links]
    total = sum(I)
    return (1.0, sum(I[1:]) / total, sum(I[2:]) / total, I[3] / total)


class _Kinematics:
    """Packed arrays the controller kernels need, from one PendulumParameters."""

    def __init__(self, params: PendulumParameters, translational_input: str):
        m = KaneModel(params, translational_input)
        self.model = m
        self.n = m.n
        self.base = (m.n, m.free, m.mode, m.mass, m.com, m.qvec)


class _KernelController:
    """Evaluation shared by the controllers: a compiled kernel ``kernel(z, *args, out)`` on
    ``z = [state, ship_motion]`` whose first 12 outputs are the joint moments."""

    _num_outputs = CONTROL_SIZE

    def evaluate(self, context):
        parts = (self._state.Eval(context), self._ship.Eval(context))
        return scalar_generic.evaluate(self._kernel, parts, self._args, self._num_outputs, self._is_float)

    def evaluate_batch(self, states, ships) -> np.ndarray:
        """All kernel outputs for arrays of states (N, 2n) and ship vectors (N, 12), float."""
        out = np.empty((len(states), self._num_outputs))
        for i, (x, s) in enumerate(zip(states, ships)):
            self._kernel(np.concatenate((x, s)), *self._args, out[i])
        return out

    def moments(self, z) -> np.ndarray:
        """The 12 joint moments for z = [state, ship_motion], float or complex (complex step)."""
        return self._kernel(z, *self._args, np.empty(self._num_outputs, z.dtype))[:CONTROL_SIZE]

    def _calc_moments(self, context, output):
        output.SetFromVector(self.evaluate(context)[:CONTROL_SIZE])


def _declare_common_inputs(system, n):
    system._state = system.DeclareVectorInputPort("state", 2 * n)
    system._ship = system.DeclareVectorInputPort("ship_motion", SHIP_MOTION_SIZE)


@TemplateSystem.define("SensoryController_", T_list=SCALAR_TYPES)
def SensoryController_(T):

    class Impl(_KernelController, LeafSystem_[T]):
        """Sensory-based controller (section 5.5); see the module docstring.

        .. pydrake_system::

            name: SensoryController
            input_ports:
            - state
            - ship_motion
            output_ports:
            - control_moments
            - com_angles
            - acceleration_angles
            - com_angles_inertial
            - acceleration_angles_inertial

        ``control_moments`` (12) as the plants read them; ``com_angles`` (2,
        rad) roll and pitch of the CoM in frame P (eq. 5.23),
        ``acceleration_angles`` (2) those of the acceleration vector (eqs.
        5.15-5.16), and the same two from the inertial vertical.
        """

        _kernel = staticmethod(ck.sensory_control)
        _num_outputs = ck.SENSORY_OUTPUTS

        def _construct(self, plant_params: PendulumParameters,
                       gains: SensoryControllerParameters = SensoryControllerParameters(),
                       translational_input: str = "acceleration", converter=None):
            LeafSystem_[T].__init__(self, converter)
            if tuple(plant_params.free) != CONTROLLED:
                raise ParameterError("SensoryController needs the controlled pattern of chapter 5 "
                                     f"(free: {[n for n, f in zip(DOF_NAMES, CONTROLLED) if f]}); got free "
                                     f"{list(plant_params.free_dof_names)}", name="plant_params.free",
                                     expected="CONTROLLED (diagrams.parameters)")
            self.plant_params, self.gains, self.translational_input = plant_params, gains, translational_input
            kin = _Kinematics(plant_params, translational_input)
            m = kin.model
            self._args = kin.base + (plant_params.gravity, m.R12, plant_params.direction, m.translational,
                                     gains.per_output_gains(), np.array(gains.output_scaling), gains.rate_factor,
                                     gains.weight, gains.error_rates == "absolute")
            self._is_float = T == float
            _declare_common_inputs(self, kin.n)
            self._buffer = np.empty(ck.SENSORY_OUTPUTS)
            self._z = np.empty(2 * kin.n + SHIP_MOTION_SIZE)
            self._split = 2 * kin.n
            for name, sl in ck.sensory_output_slices().items():
                calc = self._calc_moments_float if (self._is_float and sl.start == 0) else self._calc(sl)
                self.DeclareVectorOutputPort(name, sl.stop - sl.start, calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.plant_params, other.gains, other.translational_input, converter=converter)

        def copy(self):
            """A new, identical controller (a System belongs to one Diagram only)."""
            return Impl(self.plant_params, self.gains, self.translational_input)

        def closed_loop_parameters(self):
            """(kind, float parameters, integer flags) for `closed_loop_kernel` (the compiled engine)."""
            g = self.gains
            floats = np.concatenate((g.per_output_gains(), np.array(g.output_scaling), [g.rate_factor, g.weight]))
            flags = np.array([g.error_reference == "acceleration_vector", g.error_rates == "absolute"], np.int64)
            return clk.SENSORY, floats, flags

        def _calc(self, sl):
            def calc(context, output):
                output.SetFromVector(self.evaluate(context)[sl])
            return calc

        def _calc_moments_float(self, context, output):
            # the hot path of every simulation step: no temporaries beyond the port reads
            z = self._z
            z[:self._split] = self._state.Eval(context)
            z[self._split:] = self._ship.Eval(context)
            ck.sensory_control(z, *self._args, self._buffer)
            output.SetFromVector(self._buffer[:CONTROL_SIZE])

    return Impl


SensoryController = SensoryController_[None]


@TemplateSystem.define("PSM3DController_", T_list=SCALAR_TYPES)
def PSM3DController_(T):

    class Impl(_KernelController, LeafSystem_[T]):
        """Ankle roll and pitch moments from the first link's inertial angles and rates
        (eqs. 4.69-4.71): M_x = -(k_x theta_tot_x + c_x theta_tot_x_dot), likewise y.

        .. pydrake_system::

            name: PSM3DController
            input_ports:
            - state
            - ship_motion
            output_ports:
            - control_moments
        """

        _kernel = staticmethod(ck.psm3d_control)

        def _construct(self, plant_params: PendulumParameters, stiffness=(1.0, 1.0), damping=(0.0, 0.0),
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            if not (plant_params.free[0] and plant_params.free[1]):
                raise ParameterError("PSM3DController needs the ankle roll and pitch free", name="plant_params.free",
                                     expected="the ankle roll and pitch free")
            self.plant_params, self.stiffness, self.damping = plant_params, tuple(stiffness), tuple(damping)
            kin = _Kinematics(plant_params, "acceleration")
            m = kin.model
            self._args = kin.base + (m.R12, np.array(tuple(stiffness) + tuple(damping), float))
            self._is_float = T == float
            _declare_common_inputs(self, kin.n)
            self.DeclareVectorOutputPort("control_moments", CONTROL_SIZE, self._calc_moments)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.plant_params, other.stiffness, other.damping, converter=converter)

        def copy(self):
            return Impl(self.plant_params, self.stiffness, self.damping)

        def closed_loop_parameters(self):
            """(kind, float parameters, integer flags) for `closed_loop_kernel` (the compiled engine)."""
            return clk.PSM3D, np.array(tuple(self.stiffness) + tuple(self.damping), float), np.zeros(1, np.int64)

    return Impl


PSM3DController = PSM3DController_[None]

#: Table 4.5: CARTIP validation stiffness (N m/rad) and damping (N m s/rad) per link.
TABLE_4_5_STIFFNESS = (512.0, 256.0, 128.0, 32.0)
TABLE_4_5_DAMPING = (128.0, 32.0, 16.0, 4.0)


def table_4_5_gains(axis: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Per-DOF stiffness and damping (12 each) with Table 4.5's values on `axis` (1 = pitch)."""
    k, c = np.zeros(12), np.zeros(12)
    for j in range(4):
        k[3 * j + axis] = TABLE_4_5_STIFFNESS[j]
        c[3 * j + axis] = TABLE_4_5_DAMPING[j]
    return k, c


@TemplateSystem.define("JointSpringDamperController_", T_list=SCALAR_TYPES)
def JointSpringDamperController_(T):

    class Impl(_KernelController, LeafSystem_[T]):
        """tau_a = -k_a theta_a - c_a theta_a_dot about each free angle's child-frame axis.

        For a planar (pitch-only) model this is an exact torsional spring and
        damper at each joint; spatially it acts on each Bryant angle's axis.

        .. pydrake_system::

            name: JointSpringDamperController
            input_ports:
            - state
            - ship_motion
            output_ports:
            - control_moments
        """

        _kernel = staticmethod(ck.spring_damper_control)

        def _construct(self, plant_params: PendulumParameters, stiffness, damping, converter=None):
            LeafSystem_[T].__init__(self, converter)
            stiffness, damping = np.asarray(stiffness, float), np.asarray(damping, float)
            if stiffness.shape != (12,) or damping.shape != (12,):
                raise ParameterError("stiffness and damping need 12 values each, one per DOF in DOF_NAMES order",
                                     name="stiffness" if stiffness.shape != (12,) else "damping",
                                     expected="12 values, one per DOF in DOF_NAMES order")
            self.plant_params, self.stiffness, self.damping = plant_params, stiffness, damping
            kin = _Kinematics(plant_params, "acceleration")
            self._args = kin.base + (stiffness, damping)
            self._is_float = T == float
            _declare_common_inputs(self, kin.n)
            self.DeclareVectorOutputPort("control_moments", CONTROL_SIZE, self._calc_moments)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.plant_params, other.stiffness, other.damping, converter=converter)

        def copy(self):
            return Impl(self.plant_params, self.stiffness, self.damping)

        def closed_loop_parameters(self):
            """(kind, float parameters, integer flags) for `closed_loop_kernel` (the compiled engine)."""
            return clk.SPRING_DAMPER, np.concatenate((self.stiffness, self.damping)), np.zeros(1, np.int64)

    return Impl


JointSpringDamperController = JointSpringDamperController_[None]


@TemplateSystem.define("LinearStateFeedbackController_", T_list=SCALAR_TYPES)
def LinearStateFeedbackController_(T):

    class Impl(LeafSystem_[T]):
        """tau = u0 - K (x - x0): a linear state feedback (e.g. an LQR design), 12 moments.

        K is (12, 2n) in the plant's state coordinates; the ship-motion input is
        accepted for wiring compatibility and not used.

        .. pydrake_system::

            name: LinearStateFeedbackController
            input_ports:
            - state
            - ship_motion
            output_ports:
            - control_moments
        """

        def _construct(self, plant_params: PendulumParameters, gain, nominal_state=None, nominal_moments=None,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            n = plant_params.num_free
            gain = np.asarray(gain, float)
            if gain.shape != (CONTROL_SIZE, 2 * n):
                raise ParameterError(f"gain must be ({CONTROL_SIZE}, {2 * n}), got {gain.shape}", name="gain",
                                     expected=f"shape ({CONTROL_SIZE}, {2 * n}): a moment per row, a state per column")
            self.plant_params, self.gain = plant_params, gain
            self.nominal_state = np.zeros(2 * n) if nominal_state is None else np.asarray(nominal_state, float)
            self.nominal_moments = np.zeros(12) if nominal_moments is None else np.asarray(nominal_moments, float)
            self._n = n
            _declare_common_inputs(self, n)
            self.DeclareVectorOutputPort("control_moments", CONTROL_SIZE, self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.plant_params, other.gain, other.nominal_state, other.nominal_moments,
                            converter=converter)

        def copy(self):
            return Impl(self.plant_params, self.gain, self.nominal_state, self.nominal_moments)

        def closed_loop_parameters(self):
            """(kind, float parameters, integer flags) for `closed_loop_kernel` (the compiled engine)."""
            floats = np.concatenate((self.nominal_moments, self.nominal_state, self.gain.ravel()))
            return clk.STATE_FEEDBACK, floats, np.zeros(1, np.int64)

        def moments(self, z):
            x = z[:2 * self._n]
            return self.nominal_moments - self.gain @ (x - self.nominal_state)

        def evaluate_batch(self, states, ships) -> np.ndarray:
            return self.nominal_moments[None, :] - (np.asarray(states) - self.nominal_state) @ self.gain.T

        def _calc(self, context, output):
            x = self._state.Eval(context)
            output.SetFromVector(self.nominal_moments - self.gain @ (x - self.nominal_state))

    return Impl


LinearStateFeedbackController = LinearStateFeedbackController_[None]
