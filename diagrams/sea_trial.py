"""Closed-loop sea-trial diagrams and their simulation (thesis chapter 5.6).

The wiring and the runner, written once:

- `make_plant`, `make_ship_motion_source`: the plant (matrix-Kane or its
  MultibodyPlant twin) and a ship-motion source producing what that plant
  reads (deck acceleration a_O or specific force).
- `MakeSeaTrialDiagram`: source + plant + controller as a Drake Diagram with
  named systems (``ship_motion``, ``plant``, ``controller``) and exported
  ports; the stability studies linearize the same diagram with a constant
  ship-motion source.
- `simulate_trial`: runs it and returns a `TrialResult`; the main job, the
  studies and the validation tables all use it.
- `evaluate_plant_outputs`: the plant's own accelerations and reactions at
  logged samples, for either plant.

A fall (the CoM angle from the ship's vertical passing ``fall_angle``, 60
degrees by default, a user's ``stop_condition``, or the integrator failing)
ends the run: the result holds everything up to that time and a `Fall`
record; nothing is raised.

Reaction quantities (accelerations, ankle moment, reaction force, CoM angles)
are computed after the run from the logged states, by the compiled kernels
vectorised over samples for the Kane plant (far cheaper than evaluating output
ports at every sample) and by the twin itself for the MultibodyPlant twin.
States are logged at the output rate from the first time of the ship motion.
Frames and symbols: `diagrams.parameters`.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numba
import numpy as np
from numba.typed import List
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import LogVectorOutput

import diagrams.systems.controller_kernels as ck
from data_io.checks import SAMPLE_RATE_LIMIT, TIME_LIMIT, check_count, check_parameter
from data_io.errors import ParameterError
from data_io.frames import ship_to_person
from data_io.ship_motion import ShipMotion
from diagrams.parameters import PendulumParameters
from diagrams.systems import closed_loop_kernel as clk
from diagrams.systems.controllers import SensoryController, SensoryControllerParameters
from diagrams.systems.kane_plant import CONTROL_SIZE, KaneModel, KanePlant
from diagrams.systems.multibody_twin import MultibodyTwin
from diagrams.systems.ship_motion_source import ShipMotionSource
from diagrams.visualization import AddPersonVisualizer

PLANT_KINDS = ("kane", "multibody")
TRANSLATIONAL_INPUTS = ("acceleration", "specific_force")

#: Smallest step of either engine, s: a step that must shrink below it ends the run as an
#: ``integrator_failure`` `Fall` (the compiled engine's ``min_step``, Drake's requested minimum).
MIN_STEP = 1e-10
#: Step-attempt budget of a run (`simulate_trial`'s ``max_steps`` default): this many attempts
#: (accepted or rejected steps) per simulated second, at least `STEP_FLOOR`, and at least twice the
#: steps the largest step needs. A person on the deck takes about 175 accepted steps per simulated
#: second at the default accuracy; a closed loop that needs a hundred times more is too stiff for an
#: explicit scheme and ends as an ``integrator_failure`` `Fall`, on every machine at every load.
STEPS_PER_SIMULATED_SECOND = 20_000
STEP_FLOOR = 100_000
#: Largest ``max_steps`` a user may give: a count, not an allocation, but a run of 1e12 attempts is years.
MAX_STEPS_LIMIT = 1e12
#: Largest |initial angle|, rad, and |initial speed|, rad/s: two turns, and a limb spinning at 16 turns/s.
INITIAL_ANGLE_LIMIT = 4 * np.pi
INITIAL_SPEED_LIMIT = 100.0
#: Error-controlled accuracy range: tighter than 1e-12 stalls at rounding; looser than 1 is no control.
ACCURACY_RANGE = (1e-12, 1.0)
MAX_STEP_LIMIT = 10.0  # s, largest integrator step (ship motion has periods of seconds)



def make_plant(params: PendulumParameters, plant: str = "kane", translational_input: str = "acceleration"):
    """The pendulum plant: ``"kane"`` (`KanePlant`) or ``"multibody"`` (`MultibodyTwin`), same ports."""
    if translational_input not in TRANSLATIONAL_INPUTS:
        raise ParameterError(f"translational_input must be one of {TRANSLATIONAL_INPUTS}, got {translational_input!r}",
                             name="translational_input", expected=" or ".join(map(repr, TRANSLATIONAL_INPUTS)))
    if plant == "kane":
        return KanePlant(params, translational_input)
    if plant == "multibody":
        return MultibodyTwin(params, translational_input=translational_input)
    raise ParameterError(f"plant must be one of {PLANT_KINDS}, got {plant!r}", name="plant",
                         expected=" or ".join(map(repr, PLANT_KINDS)))


def make_ship_motion_source(ship_motion, params: PendulumParameters, translational_input: str = "acceleration"):
    """A ship-motion source whose output is what a plant with `translational_input` reads.

    ship_motion: a `data_io.ship_motion.ShipMotion` or harmonic motion (a
    `ShipMotionSource` is built, producing the deck acceleration a_O or the
    specific force f = a_O - g in the ship frame, with ``params.gravity``), or
    a ready system with a 12-vector output (used as is: it must already
    produce what the plant reads).
    """
    if hasattr(ship_motion, "get_output_port"):
        return ship_motion
    return ShipMotionSource(ship_motion, translational_output=translational_input, gravity=params.gravity)


def _local_time(ship_motion):
    """A ShipMotion moved to start at t = 0 (so that logging at the output rate starts
    with the record), and the offset to add back; other sources unchanged."""
    if isinstance(ship_motion, ShipMotion) and ship_motion.time[0] != 0.0:
        start = float(ship_motion.time[0])
        return dataclasses.replace(ship_motion, time=ship_motion.time - start), start
    return ship_motion, 0.0


def MakeSeaTrialDiagram(params: PendulumParameters, ship_motion, controller=None, *, plant: str = "kane",
                        translational_input: str = "acceleration"):
    """Ship-motion source + plant + controller, as a Diagram: the one place they are wired.

    .. pydrake_system::

        name: sea_trial
        input_ports:
        - control_moments (only without a controller)
        output_ports:
        - state (when any DOF is free)
        - control_moments (only with a controller)
        - reaction_force
        - ankle_moment
        - com_position
        - ship_motion

    Subsystems are named ``ship_motion``, ``plant`` and ``controller``.
    ship_motion: see `make_ship_motion_source` (a `ConstantVectorSource`
    gives the fixed-input closed loop that the stability studies linearize).
    controller: a `SensoryControllerParameters` (builds a
    `SensoryController`), a controller system with ``state`` and
    ``ship_motion`` inputs and a ``control_moments`` output, or None (no
    controller: the plant's ``control_moments`` input is exported, unconnected
    it is zero).  plant: ``"kane"`` or ``"multibody"`` (`make_plant`).
    """
    builder = DiagramBuilder()
    source = builder.AddNamedSystem("ship_motion", make_ship_motion_source(ship_motion, params, translational_input))
    plant_system = builder.AddNamedSystem("plant", make_plant(params, plant, translational_input))
    ship_port = source.get_output_port(0)
    builder.Connect(ship_port, plant_system.GetInputPort("ship_motion"))
    if isinstance(controller, SensoryControllerParameters):
        controller = SensoryController(params, controller, translational_input)
    if controller is not None:
        # a copy, so that one controller object can serve many diagrams
        ctrl = builder.AddNamedSystem("controller", controller.copy() if hasattr(controller, "copy") else controller)
        builder.Connect(ship_port, ctrl.GetInputPort("ship_motion"))
        builder.Connect(ctrl.GetOutputPort("control_moments"), plant_system.GetInputPort("control_moments"))
        builder.ExportOutput(ctrl.GetOutputPort("control_moments"), "control_moments")
        if params.num_free:
            builder.Connect(plant_system.GetOutputPort("state"), ctrl.GetInputPort("state"))
    else:
        builder.ExportInput(plant_system.GetInputPort("control_moments"), "control_moments")
    if params.num_free:
        builder.ExportOutput(plant_system.GetOutputPort("state"), "state")
    for name in ("reaction_force", "ankle_moment", "com_position"):
        builder.ExportOutput(plant_system.GetOutputPort(name), name)
    builder.ExportOutput(ship_port, "ship_motion")
    diagram = builder.Build()
    diagram.set_name("sea_trial")
    return diagram


@dataclass(frozen=True)
class IntegratorSettings:
    """How the trial is integrated."""

    scheme: str = "runge_kutta3"  # any name ResetIntegratorFromFlags accepts
    accuracy: float = 1e-4  # target accuracy of an error-controlled scheme
    max_step: float = 0.05  # s, the largest step (the step itself for fixed_step)
    fixed_step: bool = False


@dataclass(frozen=True)
class Fall:
    """Why and when a trial ended early."""

    time: float  # s
    reason: str  # "com_angle", "stop_condition" or "integrator_failure" (the step budget or a stall)
    com_angle: float  # rad, CoM angle from the ship's vertical at that time (nan if unknown)
    message: str = ""


@dataclass(frozen=True)
class TrialResult:
    """Everything a study needs from one simulated trial, sampled at the output rate.

    Angles in rad, moments in N m (ship frame unless stated), forces in N.
    """

    time: np.ndarray  # (N,) s
    positions: np.ndarray  # (N, n) free Bryant angles
    velocities: np.ndarray  # (N, n) generalized speeds (see diagrams.systems.kane_plant)
    accelerations: np.ndarray  # (N, n) their time derivatives, from the plant's own equations
    position_names: tuple
    velocity_names: tuple
    control_moments: np.ndarray  # (N, 12) child-link frames
    ankle_moment: np.ndarray  # (N, 3) ship on person about the ankle, ship frame
    reaction_force: np.ndarray  # (N, 3) ship on person, ship frame
    com_position: np.ndarray  # (N, 3) from the ankle, person frame 2
    com_angles: np.ndarray  # (N, 2) roll, pitch of the CoM in frame 2 (eq. 5.23)
    acceleration_angles: np.ndarray  # (N, 2) eqs. 5.15-5.16, frame 2
    com_angles_inertial: np.ndarray  # (N, 2) from the inertial vertical (Appendix C)
    acceleration_angles_inertial: np.ndarray  # (N, 2)
    ship_motion: np.ndarray  # (N, 12) the plant's input (last three: a_O or specific force, as it reads)
    fall: Fall | None
    plant: str
    translational_input: str
    params: PendulumParameters = field(repr=False)
    wall_time: float = 0.0  # s spent in the simulator (a reading of the clock: never part of a result)
    num_steps: int = 0
    #: why the run stopped short of its end without a `Fall`: a user's ``max_wall_time`` expired (the
    #: message says when); empty when it ran to its end or fell
    interruption: str = ""

    @property
    def fell(self) -> bool:
        return self.fall is not None

    @property
    def complete(self) -> bool:
        """Whether the run reached its end or its `Fall` (False: cut short by a user's ``max_wall_time``)."""
        return not self.interruption

    @property
    def ankle_moment_person_frame(self) -> np.ndarray:
        """(N, 3) ankle moment in the person's frame 2 (roll about its X, pitch about its Y)."""
        return ship_to_person(self.ankle_moment, self.params.direction)  # rows: R_21 M = R_PS M

    def correlation(self, frame: str = "person") -> dict[str, float]:
        """Pearson r between CoM and acceleration-vector angles, roll and pitch.

        frame: "person" (the ship-fixed person frame 2, eqs. 5.15-5.16) or
        "inertial" (both angles from the inertial vertical, Appendix C).
        """
        if frame == "person":
            a, b = self.com_angles, self.acceleration_angles
        elif frame == "inertial":
            a, b = self.com_angles_inertial, self.acceleration_angles_inertial
        else:
            raise ParameterError(f"frame must be 'person' or 'inertial', got {frame!r}", name="frame",
                                 expected="'person' or 'inertial'")
        out = {}
        for i, name in enumerate(("roll", "pitch")):
            x, y = a[:, i], b[:, i]
            out[name] = float(np.corrcoef(x, y)[0, 1]) if x.size > 2 and np.std(x) > 0 and np.std(y) > 0 \
                else float("nan")
        return out


def evaluate_plant_outputs(params: PendulumParameters, states, ships, taus, *, plant: str = "kane",
                           translational_input: str = "acceleration") -> dict[str, np.ndarray]:
    """The plant's own accelerations and reactions at N samples (float), the one post-processing of both plants.

    states (N, 2n), ships (N, 12), taus (N, 12) in the plants' port layouts.
    Returns ``vdot`` (N, n), ``reaction_force``, ``ankle_moment`` (N, 3, ship
    frame) and ``com_position`` (N, 3, frame 2): from the compiled Kane kernel
    in one vectorised call for ``"kane"``, from the MultibodyPlant twin's own
    equations (`MultibodyTwin.EvalAll`, sample by sample) for ``"multibody"``.
    """
    names = ("vdot", "reaction_force", "ankle_moment", "com_position")
    states, ships, taus = (np.asarray(a, float) for a in (states, ships, taus))
    if plant == "kane":
        out = KaneModel(params, translational_input).evaluate_batch(states, ships, taus)
        return {name: out[name] for name in names}
    twin = make_plant(params, plant, translational_input)
    context = twin.CreateDefaultContext()
    ship_port, control_port = twin.get_ship_motion_input_port(), twin.get_control_input_port()
    out = {name: np.empty((len(ships), params.num_free if name == "vdot" else 3)) for name in names}
    for i in range(len(ships)):
        ship_port.FixValue(context, ships[i])
        control_port.FixValue(context, taus[i])
        if params.num_free:
            context.SetContinuousState(states[i])
        values = twin.EvalAll(context)
        for name in names:
            out[name][i] = values[name]
    return out


def _evaluate_samples(params, plant_kind, controller, translational_input, states, ships):
    """Post-process logged states: controller outputs, plant reactions and angles per sample."""
    model = KaneModel(params, translational_input)
    n = model.n
    N = len(ships)
    if plant_kind == "kane" and (controller is None or hasattr(controller, "closed_loop_parameters")):
        return _evaluate_samples_compiled(params, model, controller, states, ships)
    if controller is not None:
        if not hasattr(controller, "evaluate_batch"):
            raise TypeError("controller needs an evaluate_batch(states, ships) method for post-processing")
        tau = controller.evaluate_batch(states, ships)[:, :CONTROL_SIZE]
    else:
        tau = np.zeros((N, 12))
    plant_out = evaluate_plant_outputs(params, states, ships, tau, plant=plant_kind,
                                       translational_input=translational_input)
    angles = np.empty((N, 8))
    ck.person_angles_batch(np.concatenate((states, ships), axis=1), n, model.free, model.mode, model.mass,
                           model.com, model.qvec, params.gravity, model.R12, params.direction,
                           model.translational, angles)
    return dict(control_moments=tau, accelerations=plant_out.pop("vdot"), **plant_out,
                **{name: angles[:, sl] for name, sl in ck.person_angle_slices().items()})


def _evaluate_samples_compiled(params, model, controller, states, ships):
    """`_evaluate_samples` for the Kane plant and a compiled-kernel controller, in parallel threads."""
    N = len(ships)
    kind, cf, ci = (clk.NO_CONTROLLER, np.zeros(1), np.zeros(1, np.int64)) if controller is None \
        else controller.closed_loop_parameters()
    tau, out, angles = np.empty((N, 12)), np.empty((N, model.num_outputs)), np.empty((N, 8))
    clk.evaluate_samples(np.ascontiguousarray(states, float), np.ascontiguousarray(ships, float), model.n,
                         model.mass, model.com, model.qvec, model.inertia, params.gravity, model.R12, model.free,
                         model.mode, model.translational, params.direction, kind, np.asarray(cf, float),
                         np.asarray(ci, np.int64), tau, out, angles)
    s = model.slices
    return dict(control_moments=tau, accelerations=out[:, s["vdot"]], reaction_force=out[:, s["reaction_force"]],
                ankle_moment=out[:, s["ankle_moment"]], com_position=out[:, s["com_position"]],
                **{name: angles[:, sl] for name, sl in ck.person_angle_slices().items()})


def simulate_trial(ship_motion, params: PendulumParameters, controller=SensoryControllerParameters(), *,
                   duration: float | None = None, plant: str = "kane",
                   integrator: IntegratorSettings = IntegratorSettings(), output_rate: float = 100.0,
                   fall_angle: float | None = np.radians(60.0), stop_condition=None, initial_state=None,
                   translational_input: str = "acceleration", engine: str = "auto", meshcat=None,
                   max_steps: int | None = None, max_wall_time: float | None = None) -> TrialResult:
    """Simulate a person on the deck and return a `TrialResult` (never raises on a fall).

    The one runner of the package: the main job, the studies and the
    validation tables all simulate through it.

    ship_motion, controller, plant, translational_input: see
    `MakeSeaTrialDiagram`.  duration: s from the start of the motion
    (default: all of it).  output_rate: Hz of the logged samples, from the
    motion's first time.  fall_angle: rad, the run ends with a ``com_angle``
    `Fall` when the CoM angle from the ship's vertical passes it (None: no
    such check).  stop_condition: None or a callable of the state vector
    (q, v) that returns True to end the run (a ``stop_condition`` `Fall`).
    initial_state: (2n,) or None (upright, at rest).

    engine: ``"drake"`` runs the diagram in Drake's `Simulator` with the
    integrator of `integrator` (the reference; any plant, source, controller
    and scheme); ``"compiled"`` integrates the same kernels in one compiled
    loop (`diagrams.systems.closed_loop_kernel`: an error-controlled RK3(2)
    with the same accuracy, maximum step and sample landing; the Kane plant, a
    recorded `ShipMotion`, the package's controllers, no `stop_condition`);
    ``"auto"`` (default) takes the compiled engine whenever it applies and
    the integrator is the default error-controlled ``runge_kutta3``.

    meshcat: a `pydrake.geometry.Meshcat` to draw the person in while the
    trial runs, at real time, on the Drake engine
    (`diagrams.visualization.AddPersonVisualizer`; `publish_trial` replays a
    finished trial instead).

    max_steps: the run's budget of step attempts, accepted or rejected
    (default `default_step_budget`: `STEPS_PER_SIMULATED_SECOND` per simulated
    second, at least `STEP_FLOOR`). A run that would need more, or whose step
    would have to be shorter than `MIN_STEP`, or whose state stops being finite,
    ends as an ``integrator_failure`` `Fall`. The budget is a count, so the same
    trial gives the same result, fall or not, on any machine at any load
    (`tests/test_sea_trial.py::test_a_trial_under_cpu_hogs_is_bit_identical`);
    and no run hangs.

    max_wall_time: None (default: no clock is read), or s of wall time after
    which a Drake run is cut short where it is: the result holds the samples
    up to then, ``fall`` None and `TrialResult.interruption` saying so (it is
    not a fall, and it depends on the machine: a result to be compared or
    stored should not have one). The compiled engine cannot be stopped midway,
    so ``engine="auto"`` takes the Drake engine when it is given.

    Every input is checked before anything runs (`check_trial_inputs`): a NaN
    or infinite parameter, gain, gravity, direction, duration, output rate,
    fall angle or initial state, or a request for more than
    `data_io.checks.MAX_SAMPLES` samples or steps, raises a
    `data_io.errors.ParameterError` naming it.
    """
    trial = _prepare(ship_motion, params, controller, duration, output_rate, translational_input,
                     integrator=integrator, fall_angle=fall_angle, initial_state=initial_state,
                     max_steps=max_steps, max_wall_time=max_wall_time)
    controller, source, t0, duration, time_offset = (trial.controller, trial.source, trial.t0, trial.duration,
                                                     trial.time_offset)
    n = params.num_free
    model = KaneModel(params, translational_input)
    if meshcat is not None:
        if engine == "compiled":
            raise ParameterError("live Meshcat display needs engine='drake' (or 'auto')", name="engine",
                                 expected="'drake' or 'auto' with a meshcat")
        engine = "drake"
    engine = _choose_engine(engine, trial.ship_motion, plant, controller, integrator, stop_condition, n,
                            wall_clock=max_wall_time is not None)
    if engine == "compiled":
        spec = TrialSpec(ship_motion, params, controller, duration, output_rate, integrator, fall_angle,
                         initial_state, translational_input, max_steps)
        return _simulate_compiled([spec], [trial])[0]
    diagram = MakeSeaTrialDiagram(params, source, controller, plant=plant, translational_input=translational_input)
    plant_system = diagram.GetSubsystemByName("plant")
    # log the state at the output rate
    builder = DiagramBuilder()
    trial_system = builder.AddNamedSystem("trial", diagram)
    logger = LogVectorOutput(trial_system.GetOutputPort("state"), builder, 1.0 / output_rate) if n else None
    if meshcat is not None:
        AddPersonVisualizer(builder, trial_system, meshcat, params, translational_input=translational_input)
    root = builder.Build()
    simulator = Simulator(root)
    if meshcat is not None:
        simulator.set_target_realtime_rate(1.0)
    context = simulator.get_mutable_context()
    context.SetTime(t0)
    plant_context = plant_system.GetMyMutableContextFromRoot(context)
    if n:
        x0 = np.zeros(2 * n) if initial_state is None else np.asarray(initial_state, float)
        if x0.shape != (2 * n,):
            raise ValueError(f"initial_state must have {2 * n} entries (q, v of {model.position_names}), "
                             f"got shape {x0.shape}")
        plant_context.SetContinuousState(x0)
    ResetIntegratorFromFlags(simulator, integrator.scheme, integrator.max_step)
    integ = simulator.get_mutable_integrator()
    if integrator.fixed_step:
        integ.set_fixed_step_mode(True)
    else:
        integ.set_target_accuracy(integrator.accuracy)
        integ.set_requested_minimum_step_size(MIN_STEP)  # shorter would be a stall: Drake throws
        integ.set_throw_on_minimum_step_size_violation(True)
    cos_limit = -np.inf if fall_angle is None else np.cos(fall_angle)
    fall = None
    args = (n, model.free, model.mode, model.mass, model.com, model.qvec)
    stopped_by = []
    budget, clock_limit = trial.max_steps, max_wall_time
    start = time.perf_counter()

    if n:
        state_vector = plant_context.get_continuous_state_vector()

        def monitor(root_context):
            attempts = (integ.get_num_steps_taken() + integ.get_num_step_shrinkages_from_error_control()
                        + integ.get_num_step_shrinkages_from_substep_failures())
            if attempts > budget:
                stopped_by.append("integrator_failure")
                return EventStatus.ReachedTermination(
                    root, f"the run needed more than {budget} step attempts (max_steps; a closed loop this stiff "
                          f"needs lower gains)")
            if clock_limit is not None and time.perf_counter() - start > clock_limit:
                stopped_by.append("max_wall_time")
                return EventStatus.ReachedTermination(root, f"max_wall_time: cut short after {clock_limit:g} s "
                                                            f"of wall time, at t = {root_context.get_time():g} s")
            if fall_angle is None and stop_condition is None:
                return EventStatus.Succeeded()
            x = state_vector.CopyToVector()
            if fall_angle is not None and ck.com_tilt_cosine(x, *args) < cos_limit:
                stopped_by.append("com_angle")
                return EventStatus.ReachedTermination(root, "fall: CoM angle passed the limit")
            if stop_condition is not None and stop_condition(x):
                stopped_by.append("stop_condition")
                return EventStatus.ReachedTermination(root, "the stop condition holds")
            return EventStatus.Succeeded()

        simulator.set_monitor(monitor)
    simulator.Initialize()
    start = time.perf_counter()
    message = ""
    failed = False
    interruption = ""
    try:
        status = simulator.AdvanceTo(t0 + duration)
        if n and status.reason() == status.ReturnReason.kReachedTerminationCondition \
                and stopped_by[-1] == "max_wall_time":
            interruption = status.message()
        elif n and status.reason() == status.ReturnReason.kReachedTerminationCondition:
            x = plant_context.get_continuous_state_vector().CopyToVector()
            cosv = ck.com_tilt_cosine(x, *args)
            fall = Fall(time=context.get_time(), reason=stopped_by[-1],
                        com_angle=float(np.arccos(np.clip(cosv, -1, 1))) if np.isfinite(cosv) else np.nan,
                        message=status.message() if stopped_by[-1] == "integrator_failure" else "")
    except RuntimeError as err:  # the integrator could not go on: a fall too
        failed = True
        message = str(err)
    wall = time.perf_counter() - start
    num_steps = integ.get_num_steps_taken()
    if n:
        log = logger.FindLog(context)
        times = np.array(log.sample_times())
        states = np.array(log.data()).T
    else:
        times = np.arange(t0, t0 + duration + 0.5 / output_rate, 1.0 / output_rate)
        states = np.zeros((times.size, 0))
    if failed:
        last = float(times[-1]) if times.size else t0
        cosv = ck.com_tilt_cosine(states[-1], *args) if n and times.size else np.nan
        fall = Fall(time=last, reason="integrator_failure", com_angle=float(np.arccos(np.clip(cosv, -1, 1))),
                    message=message)
    return dataclasses.replace(_result(params, model, plant, translational_input, controller, source, times,
                                       states, fall, wall, num_steps, time_offset), interruption=interruption)


def default_step_budget(duration: float, max_step: float) -> int:
    """`simulate_trial`'s default ``max_steps`` for a run of ``duration`` s whose steps are at most
    ``max_step`` s: `STEPS_PER_SIMULATED_SECOND` per simulated second, at least `STEP_FLOOR`, and at least
    twice the steps ``max_step`` needs (a fixed-step run)."""
    return int(max(STEP_FLOOR, np.ceil(STEPS_PER_SIMULATED_SECOND * duration), np.ceil(2.0 * duration / max_step)))


@dataclass(frozen=True)
class _PreparedTrial:
    ship_motion: object  # moved to start at t = 0 when a ShipMotion
    controller: object  # a controller system or None
    source: object  # the ship-motion source system
    t0: float
    duration: float
    time_offset: float  # s, added back to the result's times
    max_steps: int = STEP_FLOOR  # the run's budget of step attempts


def check_trial_inputs(params, controller, *, duration, output_rate, integrator, fall_angle, initial_state,
                       max_steps=None, max_wall_time=None) -> None:
    """Refuse, before anything runs, every input that would make a trial hang, fail obscurely or lie.

    The one check of `simulate_trial` and `simulate_batch` (through `_prepare`):
    ``params`` a `PendulumParameters` (which checks its gravity, direction and
    links on construction), a `SensoryControllerParameters` controller likewise
    (finite gains), ``duration`` None or a finite number of seconds > 0,
    ``output_rate`` finite in (0, `data_io.checks.SAMPLE_RATE_LIMIT`] Hz,
    ``fall_angle`` None or finite in (0, pi] rad, ``initial_state`` None or
    (2n,) finite, within `INITIAL_ANGLE_LIMIT` and `INITIAL_SPEED_LIMIT`,
    ``integrator`` an `IntegratorSettings` with its accuracy in `ACCURACY_RANGE`
    and its step in (0, `MAX_STEP_LIMIT`] s, ``max_steps`` None or a whole number in
    [1, `MAX_STEPS_LIMIT`], ``max_wall_time`` None or finite > 0.

    Raises:
        ParameterError: naming the input and its range.
    """
    if not isinstance(params, PendulumParameters):
        raise ParameterError(f"got {type(params).__name__}", name="params", expected="a PendulumParameters")
    if duration is not None:
        check_parameter(duration, "duration", 0.0, TIME_LIMIT, "s", low_open=True)
    check_parameter(output_rate, "output_rate", 0.0, SAMPLE_RATE_LIMIT, "Hz", low_open=True)
    if fall_angle is not None:
        check_parameter(fall_angle, "fall_angle", 0.0, np.pi, "rad", low_open=True)
    if max_wall_time is not None:
        check_parameter(max_wall_time, "max_wall_time", 0.0, np.inf, "s", low_open=True, high_open=True)
    if max_steps is not None:
        if isinstance(max_steps, bool) or not isinstance(max_steps, (int, np.integer)):
            raise ParameterError(f"got {max_steps!r}", name="max_steps", expected="a whole number of step attempts")
        check_parameter(float(max_steps), "max_steps", 1.0, MAX_STEPS_LIMIT, "step attempts")
    if not isinstance(integrator, IntegratorSettings):
        raise ParameterError(f"got {type(integrator).__name__}", name="integrator",
                             expected="an IntegratorSettings")
    check_parameter(integrator.accuracy, "integrator.accuracy", *ACCURACY_RANGE)
    check_parameter(integrator.max_step, "integrator.max_step", 0.0, MAX_STEP_LIMIT, "s", low_open=True)
    if initial_state is not None:
        n = params.num_free
        try:
            x0 = np.asarray(initial_state, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError("is not numeric", name="initial_state", expected=f"{2 * n} numbers") from None
        if x0.shape != (2 * n,):
            raise ParameterError(f"initial_state must have {2 * n} entries (q, v of the {n} free DOF), got "
                                 f"shape {x0.shape}", name="initial_state",
                                 expected=f"{2 * n} numbers: q, v of {params.free_dof_names}")
        limits = np.r_[np.full(n, INITIAL_ANGLE_LIMIT), np.full(n, INITIAL_SPEED_LIMIT)]
        bad = np.flatnonzero(~(np.abs(x0) <= limits))
        if bad.size:
            k = int(bad[0])
            raise ParameterError(f"entry {k} is {float(x0[k])!r}", name="initial_state",
                                 expected=f"finite angles within +-{INITIAL_ANGLE_LIMIT:.4g} rad and speeds "
                                          f"within +-{INITIAL_SPEED_LIMIT:g} rad/s")


def _prepare(ship_motion, params, controller, duration, output_rate, translational_input, *,
             integrator=IntegratorSettings(), fall_angle=None, initial_state=None,
             max_steps=None, max_wall_time=None) -> _PreparedTrial:
    """What both engines need: the inputs checked, the controller system, the source, the time span."""
    check_trial_inputs(params, controller, duration=duration, output_rate=output_rate, integrator=integrator,
                       fall_angle=fall_angle, initial_state=initial_state, max_steps=max_steps,
                       max_wall_time=max_wall_time)
    if isinstance(controller, SensoryControllerParameters):
        controller = SensoryController(params, controller, translational_input)
    ship_motion, time_offset = _local_time(ship_motion)
    source = make_ship_motion_source(ship_motion, params, translational_input)
    t0, t1 = getattr(source, "time_span", (0.0, np.inf))
    t0 = t0 if np.isfinite(t0) else 0.0
    if duration is None:
        if not np.isfinite(t1):
            raise ParameterError("is required for a ship motion without an end", name="duration",
                                 expected="a finite number of seconds > 0")
        duration = t1 - t0
    if duration <= 0 or t0 + duration > t1 + 1e-9:
        raise ParameterError(f"{duration!r} s does not fit the ship motion's span [{t0}, {t1}] s",
                             name="duration", expected=f"a duration in (0, {t1 - t0:g}] s")
    # bounded before allocating: logged samples, and the fewest steps the largest step allows
    check_count(duration * output_rate + 1, "duration * output_rate", what="output samples")
    check_count(duration / integrator.max_step, "duration / integrator.max_step", what="integration steps")
    if max_steps is None:
        max_steps = default_step_budget(duration, integrator.max_step)
    return _PreparedTrial(ship_motion, controller, source, float(t0), float(duration), time_offset, int(max_steps))


def _result(params, model, plant, translational_input, controller, source, times, states, fall, wall, num_steps,
            time_offset) -> TrialResult:
    """The `TrialResult` of logged states (either engine)."""
    n = model.n
    # keep only finite samples (a failing integrator may have logged garbage)
    good = np.all(np.isfinite(states), axis=1)
    if not np.all(good):
        first_bad = int(np.argmin(good))
        times, states = times[:first_bad], states[:first_bad]
    ships = _sample_source(source, times)
    post = _evaluate_samples(params, plant, controller, translational_input, states, ships)
    if fall is not None and time_offset:
        fall = dataclasses.replace(fall, time=fall.time + time_offset)
    return TrialResult(time=times + time_offset, positions=states[:, :n], velocities=states[:, n:],
                       position_names=model.position_names, velocity_names=model.velocity_names,
                       ship_motion=ships, fall=fall, plant=plant, translational_input=translational_input,
                       params=params, wall_time=wall, num_steps=num_steps, **post)


ENGINES = ("auto", "compiled", "drake")


def _choose_engine(engine, ship_motion, plant, controller, integrator, stop_condition, n, *,
                   wall_clock: bool = False) -> str:
    """"compiled" or "drake" for this trial; a clear error when "compiled" cannot serve it."""
    if engine not in ENGINES:
        raise ParameterError(f"engine must be one of {ENGINES}, got {engine!r}", name="engine",
                             expected=" or ".join(map(repr, ENGINES)))
    if engine == "drake":
        return engine
    reasons = []
    if plant != "kane":
        reasons.append(f"plant {plant!r} (the compiled engine integrates the Kane kernel)")
    if not isinstance(ship_motion, ShipMotion):
        reasons.append("a ship motion that is not a recorded ShipMotion")
    if controller is not None and not hasattr(controller, "closed_loop_parameters"):
        reasons.append(f"controller {type(controller).__name__} (no compiled kernel)")
    if stop_condition is not None:
        reasons.append("a Python stop_condition")
    if n == 0:
        reasons.append("no free DOF")
    if wall_clock:
        reasons.append("a max_wall_time (the compiled engine cannot be stopped midway; max_steps bounds its runs)")
    if engine == "compiled":
        if reasons:
            raise ParameterError("engine='compiled' cannot run this trial: " + "; ".join(reasons), name="engine",
                                 expected="'drake' or 'auto' for this trial")
        if integrator.fixed_step:
            raise ParameterError("engine='compiled' is error-controlled; use engine='drake' for fixed steps",
                                 name="engine", expected="'drake' or 'auto' with a fixed-step integrator")
        return engine
    default_scheme = integrator.scheme == IntegratorSettings.scheme and not integrator.fixed_step
    return "compiled" if not reasons and default_scheme else "drake"


def _sample_source(source, times) -> np.ndarray:
    """The source's 12-vector at each time (float)."""
    if hasattr(source, "sample"):
        return np.asarray(source.sample(times), float)
    ctx = source.CreateDefaultContext()
    port = source.get_output_port(0)
    out = np.empty((len(times), 12))
    for i, t in enumerate(times):
        ctx.SetTime(float(t))
        out[i] = port.Eval(ctx)
    return out


@dataclass(frozen=True)
class TrialSpec:
    """One trial of a batch: the arguments of `simulate_trial` that may differ between trials."""

    ship_motion: object  # a data_io.ship_motion.ShipMotion
    params: PendulumParameters
    controller: object = SensoryControllerParameters()
    duration: float | None = None  # s, default: all of the motion
    output_rate: float = 100.0  # Hz
    integrator: IntegratorSettings = IntegratorSettings()
    fall_angle: float | None = np.radians(60.0)
    initial_state: object = None
    translational_input: str = "acceleration"
    max_steps: int | None = None  # step attempts, default as simulate_trial's


def simulate_batch(trials, *, threads: int | None = None) -> list[TrialResult]:
    """Simulate many independent trials in compiled code, in parallel threads.

    trials: a sequence of `TrialSpec`.  Each trial gives the same
    `TrialResult` as ``simulate_trial(..., engine="compiled")`` with the same
    arguments (the same compiled integration, bitwise); trials are grouped
    by locking pattern and controller kind and each group is integrated by
    `closed_loop_kernel.integrate_batch` over ``threads`` threads (default:
    numba's, one per core).  Falls end their trial only.
    """
    trials = list(trials)
    prepared = []
    for k, spec in enumerate(trials):
        if not isinstance(spec, TrialSpec):
            raise TypeError(f"trial {k}: expected a TrialSpec, got {type(spec).__name__}")
        trial = _prepare(spec.ship_motion, spec.params, spec.controller, spec.duration, spec.output_rate,
                         spec.translational_input, integrator=spec.integrator, fall_angle=spec.fall_angle,
                         initial_state=spec.initial_state, max_steps=spec.max_steps)
        _choose_engine("compiled", trial.ship_motion, "kane", trial.controller, spec.integrator, None,
                       spec.params.num_free)
        prepared.append(trial)
    previous_threads = numba.get_num_threads()
    if threads is not None:
        numba.set_num_threads(int(threads))
    try:
        return _simulate_compiled(trials, prepared)
    finally:
        numba.set_num_threads(previous_threads)


def _simulate_compiled(trials, prepared) -> list[TrialResult]:
    """The compiled engine for prepared trials, grouped by locking pattern and controller kind."""
    models = [KaneModel(spec.params, "acceleration") for spec in trials]  # the spline holds a_O
    controls = [(clk.NO_CONTROLLER, np.zeros(1), np.zeros(1, np.int64)) if trial.controller is None
                else trial.controller.closed_loop_parameters() for trial in prepared]
    groups: dict = {}
    for k, (model, control) in enumerate(zip(models, controls)):
        groups.setdefault((tuple(model.free), control[0]), []).append(k)
    raw = [None] * len(trials)
    for (_, kind), members in groups.items():
        raw_group = _integrate_group(clk, [trials[k] for k in members], [prepared[k] for k in members],
                                     [models[k] for k in members], [controls[k] for k in members], kind, time)
        for k, r in zip(members, raw_group):
            raw[k] = r
    results = []
    for spec, trial, (times, states, fall, wall, steps) in zip(trials, prepared, raw):
        model = KaneModel(spec.params, spec.translational_input)
        results.append(_result(spec.params, model, "kane", spec.translational_input, trial.controller, trial.source,
                               times, states, fall, wall, steps, trial.time_offset))
    return results


def _integrate_group(clk, specs, prepared, models, controls, kind, timer):
    """`integrate_batch` over trials of one locking pattern and controller kind."""
    T = len(specs)
    n = models[0].n
    # each trial's spline as it is, in typed lists: padded to one (T, K-1, 12, 4) array, 49 six-minute
    # motions would be copied into 0.7 GB
    knots, coefficients = List(), List()
    for trial in prepared:
        kn, co = trial.source.spline_coefficients()
        knots.append(np.ascontiguousarray(kn, float))
        coefficients.append(np.ascontiguousarray(co, float))
    width_f = max(c[1].size for c in controls)
    width_i = max(c[2].size for c in controls)
    cf = np.zeros((T, width_f))
    ci = np.zeros((T, width_i), np.int64)
    for j, (_, floats, flags) in enumerate(controls):
        cf[j, :floats.size] = floats
        ci[j, :flags.size] = flags
    x0 = np.zeros((T, 2 * n))
    for j, spec in enumerate(specs):
        if spec.initial_state is not None:
            x = np.asarray(spec.initial_state, float)
            if x.shape != (2 * n,):
                raise ValueError(f"trial {j}: initial_state must have {2 * n} entries, got shape {x.shape}")
            x0[j] = x
    num_samples = np.array([int(np.floor(t.duration * s.output_rate + 1e-9)) + 1 for t, s in zip(prepared, specs)],
                           np.int64)
    states = np.full((T, num_samples.max(), 2 * n), np.nan)
    x_end = np.empty((T, 2 * n))
    outcome, end_time = np.empty(T, np.int64), np.empty(T)
    written, steps = np.empty(T, np.int64), np.empty(T, np.int64)
    m0 = models[0]

    def per_trial(f):
        return np.array([f(m, s) for m, s in zip(models, specs)])

    mass, com, qvec = per_trial(lambda m, s: m.mass), per_trial(lambda m, s: m.com), per_trial(lambda m, s: m.qvec)
    inertia, gravity = per_trial(lambda m, s: m.inertia), per_trial(lambda m, s: s.params.gravity)
    R12, direction = per_trial(lambda m, s: m.R12), per_trial(lambda m, s: s.params.direction)
    t0 = np.array([t.t0 for t in prepared])
    # the budget of step attempts: a closed loop too stiff for the explicit RK3(2) ends as an integrator
    # failure instead of running for hours
    max_steps = np.array([t.max_steps for t in prepared], np.int64)
    start = timer.perf_counter()
    previous_chunksize = numba.set_parallel_chunksize(1)  # threads take one trial at a time
    try:
        clk.integrate_batch(coefficients, knots, n, mass, com, qvec, inertia, gravity, R12, m0.free, m0.mode,
                            m0.translational, direction, kind, cf, ci, x0, t0,
                            per_trial(lambda m, s: 1.0 / s.output_rate),
                            num_samples, per_trial(lambda m, s: s.integrator.accuracy),
                            per_trial(lambda m, s: s.integrator.max_step), np.full(T, MIN_STEP), max_steps,
                            per_trial(lambda m, s: -2.0 if s.fall_angle is None else np.cos(s.fall_angle)),
                            states, x_end, outcome, end_time, written, steps)
    finally:
        numba.set_parallel_chunksize(previous_chunksize)
    wall = (timer.perf_counter() - start) / T
    out = []
    for j, (model, trial, spec) in enumerate(zip(models, prepared, specs)):
        times = trial.t0 + np.arange(written[j]) * (1.0 / spec.output_rate)
        fall = None
        if outcome[j] != clk.FINISHED:
            cosv = ck.com_tilt_cosine(x_end[j], n, model.free, model.mode, model.mass, model.com, model.qvec)
            message = "" if outcome[j] == clk.FELL else (
                f"the compiled integrator could not go on at t = {end_time[j]:g} s: a non-finite state, a step "
                f"below {MIN_STEP:g} s, or more than {max_steps[j]} step attempts (max_steps; a closed loop this "
                f"stiff needs lower gains)")
            fall = Fall(time=float(end_time[j]), reason="com_angle" if outcome[j] == clk.FELL else "integrator_failure",
                        com_angle=float(np.arccos(np.clip(cosv, -1, 1))) if np.isfinite(cosv) else np.nan,
                        message=message)
        out.append((times, states[j, :written[j]], fall, wall, int(steps[j])))
    return out
