"""Closed-loop sea-trial diagrams and their simulation (thesis chapter 5.6).

`MakeSeaTrialDiagram` wires a ship-motion source, a plant (the matrix-Kane
plant or its MultibodyPlant twin) and a controller into a Drake Diagram with
named systems (``ship_motion``, ``plant``, ``controller``) and exported ports
(``state``, ``control_moments``, ``reaction_force``, ``ankle_moment``,
``com_position``, ``ship_motion``).  `simulate_trial` runs it and returns a
`TrialResult`.

A fall (the CoM angle from the ship's vertical passing ``fall_angle``, 60
degrees by default, or the integrator failing) ends the run: the result holds
everything up to that time and a `Fall` record; nothing is raised.

Reaction quantities (ankle moment, reaction force, CoM angles) are computed
after the run from the logged states, by the compiled kernels vectorised over
samples for the Kane plant (far cheaper than evaluating output ports at every
sample) and by the twin itself for the MultibodyPlant twin.  States are
logged at the output rate from the first time of the ship motion.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import LogVectorOutput

import diagrams.systems.controller_kernels as ck
import diagrams.systems.kane_kernel as kk
from diagrams.systems.controllers import SensoryController, SensoryControllerParameters
from diagrams.systems.kane_plant import KaneModel, KanePlant
from diagrams.parameters import PendulumParameters

PLANT_KINDS = ("kane", "multibody")


def _make_plant(params: PendulumParameters, plant: str, translational_input: str):
    if plant == "kane":
        return KanePlant(params, translational_input)
    if plant == "multibody":
        from diagrams.systems.multibody_twin import MultibodyTwin
        return MultibodyTwin(params, translational_input=translational_input)
    raise ValueError(f"plant must be one of {PLANT_KINDS}, got {plant!r}")


def _make_source(ship_motion):
    from diagrams.systems.ship_motion_source import ShipMotionSource
    if hasattr(ship_motion, "get_output_port"):
        return ship_motion
    return ShipMotionSource(ship_motion)


def _local_time(ship_motion):
    """A ShipMotion moved to start at t = 0 (so that logging at the output rate starts
    with the record), and the offset to add back; other sources unchanged."""
    from data_io.ship_motion import ShipMotion
    if isinstance(ship_motion, ShipMotion) and ship_motion.time[0] != 0.0:
        start = float(ship_motion.time[0])
        return dataclasses.replace(ship_motion, time=ship_motion.time - start), start
    return ship_motion, 0.0


def MakeSeaTrialDiagram(params: PendulumParameters, ship_motion, controller=None, *, plant: str = "kane",
                        translational_input: str = "acceleration"):
    """Ship-motion source + plant + controller, as a Diagram.

    ship_motion: a `data_io.ship_motion.ShipMotion`, a harmonic motion, or a
    ready source system with a 12-vector output.  controller: a
    `SensoryControllerParameters` (builds a `SensoryController`), a
    controller system with ``state`` and ``ship_motion`` inputs and a
    ``control_moments`` output, or None (no control).
    """
    builder = DiagramBuilder()
    source = builder.AddNamedSystem("ship_motion", _make_source(ship_motion))
    plant_system = builder.AddNamedSystem("plant", _make_plant(params, plant, translational_input))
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
    reason: str  # "com_angle" or "integrator_failure"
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
    ship_motion: np.ndarray  # (N, 12) the plant's input
    fall: Fall | None
    plant: str
    params: PendulumParameters = field(repr=False)
    wall_time: float = 0.0  # s spent in the simulator
    num_steps: int = 0

    @property
    def fell(self) -> bool:
        return self.fall is not None

    @property
    def ankle_moment_person_frame(self) -> np.ndarray:
        """(N, 3) ankle moment in the person's frame 2 (roll about its X, pitch about its Y)."""
        c, s = np.cos(self.params.direction), np.sin(self.params.direction)
        R21 = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
        return self.ankle_moment @ R21.T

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
            raise ValueError(f"frame must be 'person' or 'inertial', got {frame!r}")
        out = {}
        for i, name in enumerate(("roll", "pitch")):
            x, y = a[:, i], b[:, i]
            out[name] = float(np.corrcoef(x, y)[0, 1]) if x.size > 2 and np.std(x) > 0 and np.std(y) > 0 \
                else float("nan")
        return out


def _evaluate_samples(params, plant_kind, controller, translational_input, times, states, ships):
    """Post-process logged states: controller outputs and plant reactions per sample."""
    model = KaneModel(params, translational_input)
    n = model.n
    N = len(times)
    if controller is not None:
        if hasattr(controller, "evaluate_batch"):
            ctrl_out = controller.evaluate_batch(states, ships)
        else:
            raise TypeError("controller needs an evaluate_batch(states, ships) method for post-processing")
    else:
        ctrl_out = np.zeros((N, 12))
    tau = ctrl_out[:, :12]
    Z = np.concatenate((states, ships, tau), axis=1)
    OUT = np.empty((N, model.num_outputs))
    kk.evaluate_batch(Z, *model._args(), 0, np.zeros((N, max(n, 1))), OUT)
    s = model.slices
    reactions = {name: OUT[:, s[name]] for name in ("ankle_moment", "reaction_force", "com_position")}
    if plant_kind == "multibody":  # the twin's own reactions, not the Kane kernel's
        reactions = _twin_reactions(params, translational_input, states, ships, tau)
    angles = np.empty((N, 8))
    ck.person_angles_batch(np.concatenate((states, ships), axis=1), n, model.free, model.mode, model.mass,
                           model.com, model.qvec, params.gravity, model.R12, params.direction,
                           model.translational, angles)
    return dict(control_moments=tau, **reactions, com_angles=angles[:, 0:2], acceleration_angles=angles[:, 2:4],
                com_angles_inertial=angles[:, 4:6], acceleration_angles_inertial=angles[:, 6:8])


def _twin_reactions(params, translational_input, states, ships, taus):
    from diagrams.systems.multibody_twin import MultibodyTwin
    twin = MultibodyTwin(params, translational_input=translational_input)
    context = twin.CreateDefaultContext()
    names = ("ankle_moment", "reaction_force", "com_position")
    out = {name: np.empty((len(ships), 3)) for name in names}
    for i in range(len(ships)):
        twin.get_input_port(0).FixValue(context, ships[i])
        twin.get_input_port(1).FixValue(context, taus[i])
        if params.num_free:
            context.SetContinuousState(states[i])
        values = twin.EvalAll(context)
        for name in names:
            out[name][i] = values[name]
    return out


def simulate_trial(ship_motion, params: PendulumParameters, controller=SensoryControllerParameters(), *,
                   duration: float | None = None, plant: str = "kane",
                   integrator: IntegratorSettings = IntegratorSettings(), output_rate: float = 100.0,
                   fall_angle: float = np.radians(60.0), initial_state=None,
                   translational_input: str = "acceleration") -> TrialResult:
    """Simulate a person on the deck and return a `TrialResult` (never raises on a fall).

    ship_motion: see `MakeSeaTrialDiagram`.  duration: s from the start of
    the motion (default: all of it).  initial_state: (2n,) or None (upright,
    at rest).
    """
    import time as _time

    if output_rate <= 0:
        raise ValueError(f"output_rate must be positive (Hz), got {output_rate!r}")
    if isinstance(controller, SensoryControllerParameters):
        controller = SensoryController(params, controller, translational_input)
    ship_motion, time_offset = _local_time(ship_motion)
    diagram = MakeSeaTrialDiagram(params, ship_motion, controller, plant=plant,
                                  translational_input=translational_input)
    source = diagram.GetSubsystemByName("ship_motion")
    plant_system = diagram.GetSubsystemByName("plant")
    t0, t1 = getattr(source, "time_span", (0.0, np.inf))
    t0 = t0 if np.isfinite(t0) else 0.0
    if duration is None:
        if not np.isfinite(t1):
            raise ValueError("duration is required for a ship motion without an end")
        duration = t1 - t0
    if duration <= 0 or t0 + duration > t1 + 1e-9:
        raise ValueError(f"duration {duration!r} s does not fit the ship motion's span [{t0}, {t1}] s")
    n = params.num_free
    model = KaneModel(params, translational_input)
    # log the state at the output rate
    from pydrake.systems.framework import DiagramBuilder as _DB
    builder = _DB()
    trial = builder.AddNamedSystem("trial", diagram)
    logger = LogVectorOutput(trial.GetOutputPort("state"), builder, 1.0 / output_rate) if n else None
    root = builder.Build()
    simulator = Simulator(root)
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
    cos_limit = np.cos(fall_angle)
    fall = None
    args = (n, model.free, model.mode, model.mass, model.com, model.qvec)

    if n:
        state_vector = plant_context.get_continuous_state_vector()

        def monitor(root_context):
            x = state_vector.CopyToVector()
            if ck.com_tilt_cosine(x, *args) < cos_limit:
                return EventStatus.ReachedTermination(root, "fall: CoM angle passed the limit")
            return EventStatus.Succeeded()

        simulator.set_monitor(monitor)
    simulator.Initialize()
    start = _time.perf_counter()
    message = ""
    failed = False
    try:
        status = simulator.AdvanceTo(t0 + duration)
        if n and status.reason() == status.ReturnReason.kReachedTerminationCondition:
            x = state_vector.CopyToVector()
            fall = Fall(time=context.get_time(), reason="com_angle",
                        com_angle=float(np.arccos(np.clip(ck.com_tilt_cosine(x, *args), -1, 1))))
    except RuntimeError as err:  # the integrator could not go on: a fall too
        failed = True
        message = str(err)
    wall = _time.perf_counter() - start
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
    # keep only finite samples (a failing integrator may have logged garbage)
    good = np.all(np.isfinite(states), axis=1)
    if not np.all(good):
        first_bad = int(np.argmin(good))
        times, states = times[:first_bad], states[:first_bad]
    ships = _sample_source(source, times)
    post = _evaluate_samples(params, plant, controller, translational_input, times, states, ships)
    if fall is not None and time_offset:
        fall = dataclasses.replace(fall, time=fall.time + time_offset)
    return TrialResult(time=times + time_offset, positions=states[:, :n], velocities=states[:, n:], position_names=model.position_names,
                       velocity_names=model.velocity_names, ship_motion=ships, fall=fall, plant=plant,
                       params=params, wall_time=wall, num_steps=num_steps, **post)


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
