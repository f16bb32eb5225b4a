"""Sweeps: many trials over the values of a few parameters, run as tasks (serially, on a process pool or on Dask).

A controller-design or ship-design study is a sweep: subjects x standing
directions x headings x sea states x deck points, each combination one trial.

The definition.  A `Sweep` is a base case (`SweepCase`: who stands where, on
which ship motion, with which controller, for how long, with which random
seed; every field documented with its unit) and axes: name -> values, expanded
as a full factorial (the first axis varies slowest).  An axis named after a
field takes values of that field; any other name (``subject``, ``sea_state``)
takes tables, each setting several fields together, so that 8 subjects are 8
(height, mass, gains) cases and not 8 heights times 8 masses.  Angles are in
rad; an angle field may instead be given in degrees as ``heading_deg`` or
``direction_deg``.  A definition can be written as a small TOML file
(`Sweep.from_toml`, standard-library ``tomllib``)::

    [base]                      # fields of SweepCase; the rest keep their defaults
    duration = 360.0            # s
    error_reference = "acceleration_vector"

    [axes]                      # field or table axes, in this order
    heading_deg = [0, 90, 180]
    deck_point = [[0.0, 0.0, 2.0], [30.0, 0.0, 4.0]]

    [[axes.subject]]            # a table axis: each entry one value of the axis
    height = 1.62
    mass = 58.0

    [[axes.subject]]
    height = 1.85
    mass = 90.0

``diagrams/studies/data/example_sweep.toml`` is the issue's study (8 subjects
x 3 directions x 12 headings x 10 sea states x 5 deck points).  A bad
definition raises `SweepDefinitionError`, naming the file, the section and
the field.

One case.  `simulate_case` is the one function that runs a case (the runner
calls it in `_execute` and nowhere else: a faster engine is swapped in there).
A sweep case is an operability case (`SweepCase.operability_case`: deck
point, sea state, heading, speed, standing direction) with a person, a
controller and a run's length, and it is run with the operability study's own
functions: the ship motion at the case's deck point by
`diagrams.studies.operability.case_motion` from the sea state through the
response operators of the case's ``ship`` (`data_io.ships`: the generic small
ship by default, a hull's Capytaine RAOs, an RAO file; or a recorded ship
motion, moved to the deck point; phases from the case's seed: same seed, same
sea, whatever the heading; the realisation of
`data_io.sea_state.generate_ship_motion`), the person simulated
(`diagrams.sea_trial.simulate_trial`), and the model judged by
`diagrams.studies.operability.judge_model` (centre of force at the sole from
the ankle reaction against the base of support, here scaled to the subject's
stature; what `judge_trial` reports for the model, without Graham's
criteria).  It returns the case's outcome (`RESULT_COLUMNS`) and its time
series (`SERIES`); `run_case` returns the case's whole table row, its inputs
(`SweepCase.columns`) and its outcome.

The runner.  `run_sweep(sweep, folder)` runs every case not finished yet and
writes, each file completely or not at all (a temporary file beside it,
renamed when complete)::

    folder/cases/<id>.npz        the case's time series (SERIES), cases that ran without error
    folder/cases/<id>.json       the case's inputs and its row, or its error and traceback
    folder/results.parquet       one row per case of the sweep, in the sweep's order
    folder/results.csv           the same table

``<id>`` is 16 hex digits of a hash of the case's fields (`SweepCase.id`):
the same case has the same id on every machine and in every run, so
rerunning a sweep, or a larger sweep in the same folder, skips every case
whose ``.json`` exists (``rerun=True`` runs them again).  A case that raises
becomes a row with status ``"error"``, its message and traceback; the sweep
goes on.  A case lost with its worker (a killed process, the OOM killer:
``BrokenProcessPool``, Dask's ``KilledWorker``) becomes a row with status
``"lost"`` and the worker's error, and is run again on the next run, since
the case itself did not fail; the other cases go on
(`diagrams.studies.tasks`: on a process pool the case is first run again
alone, on Dask the scheduler reschedules it).  A case started again after
a worker died under it is counted as retried (``"retries"`` in its JSON).
The summary line counts the cases ok, failed, lost and retried; the command
exits 1 when any failed or was lost.
The files are written by the process that calls `run_sweep`: workers need
the package, not the folder.  It receives and stores every case's time
series (12 channels of float64 per sample), so the parent's disk, not the workers, bounds a sweep of
many short cases (``benchmarks/sweep.py``).

Backends: ``"serial"`` (this process), ``"processes"``
(`concurrent.futures.ProcessPoolExecutor`, spawned workers) and ``"dask"``
(`dask.distributed`: a `LocalCluster` of single-threaded worker processes by
default, or an existing scheduler by its address, or a cluster object such
as dask-jobqueue's ``SLURMCluster``).  All three give the same rows, bit for
bit, for the same cases: only ``wall_time`` differs.  While a sweep runs, a
progress bar (tqdm) and the Dask dashboard's address are printed to stderr.

Command line (``shipbalance sweep``, alias ``shipbalance-sweep``; the parsing is `sysid.cli`'s)::

    shipbalance sweep definition.toml output/ [--backend dask|processes|serial]
                      [--scheduler tcp://host:8786] [--workers N] [--rerun] [--no-progress]
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import itertools
import json
import math
import sys
import time
import tomllib
import traceback
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from data_io._files import atomic_write
from data_io.errors import DataFormatError, ParameterError
from data_io.sea_state import SeaState
from data_io.ships import check_ship, resolve_ship
from diagrams.parameters import human_like
from diagrams.sea_trial import simulate_trial
from diagrams.studies.kernels import compile_kernels
from diagrams.studies.mii_criteria import BaseOfSupportRectangle
# recorded_motion_at is re-exported: it was the sweep's before the operability study held it
from diagrams.studies.operability import OperabilityCase, case_motion, judge_model, recorded_motion_at  # noqa: F401
from diagrams.studies.tasks import TaskPool, dask_outcomes, serial_outcomes
from diagrams.systems.controllers import SensoryControllerParameters

__all__ = [
    "BACKENDS",
    "RESULT_COLUMNS",
    "RUN_COLUMNS",
    "SERIES",
    "Sweep",
    "SweepCase",
    "SweepDefinitionError",
    "SweepRun",
    "gather_results",
    "run_case",
    "run_sweep",
    "simulate_case",
]

BACKENDS = ("dask", "processes", "serial")
ANGLE_FIELDS = ("heading", "direction")
"""Fields in rad that a definition may give in degrees as ``<field>_deg``."""

REFERENCE_STATURE = 1.75
"""m, the stature that `BaseOfSupportRectangle`'s default toe and heel (Winter's foot, 0.152 H) are written
for (`diagrams.studies.operability`); `SweepCase.base_of_support` scales them to the case's stature."""


class SweepDefinitionError(DataFormatError):
    """A sweep definition that cannot be run; the message names the file, section and field.

    A :class:`~data_io.errors.DataFormatError` (so a :class:`ValueError`), the package's error for a file
    that does not read; the file is in the message (``"<path>: ..."``).
    """

    def __reduce__(self):
        return (SweepDefinitionError, (self.message,))


# ---------------------------------------------------------------------------
# The definition
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class SweepCase:
    """One trial of a sweep; every field may be an axis.

    Defaults are those of `diagrams.studies.operability.OperabilityCase` and
    `assess_case` (a human-like person with the acceleration-vector error
    reference, beam seas, Hs 2 m, Tp 8 s), with the issue's six-minute trial.
    Numbers are stored as float (int for the seed), -0.0 as 0.0, so that equal
    cases have equal ids.  Invalid values raise ValueError or TypeError naming
    the field; the sea state's and the controller's own checks
    (`data_io.sea_state.SeaState`, `SensoryControllerParameters`) apply.
    """

    height: float = 1.75  # m, stature (diagrams.parameters.human_like, Winter's segments)
    mass: float = 78.0  # kg, body mass
    roll_gain: float = 950.0  # N m/rad, k1 of the sensory controller (SensoryControllerParameters)
    pitch_gain: float = 950.0  # N m/rad, k2
    error_reference: str = "acceleration_vector"  # or "ship_vertical" (operability.DEFAULT_CONTROLLER)
    direction: float = 0.0  # rad, the person's standing direction from the centreline (pi/2 faces port)
    significant_wave_height: float = 2.0  # m, Hs
    peak_period: float = 8.0  # s, Tp
    peak_enhancement: float = 3.3  # JONSWAP gamma; 1 is the Pierson-Moskowitz spectrum (SeaState)
    heading: float = np.pi / 2  # rad, waves relative to the ship: 0 following, pi/2 from port, pi head seas
    speed: float = 0.0  # m/s, ship speed
    deck_point: tuple = (0.0, 0.0, 0.0)  # m, ship frame (X bow, Y port, Z up) from the RAO reference point
    duration: float = 360.0  # s, simulated; a whole number of samples at sample_rate
    sample_rate: float = 50.0  # Hz, of the generated ship motion and of the logged samples
    seed: int = 0  # random wave phases (data_io.sea_state.wave_components): same seed, same sea
    # what moves the deck (data_io.ships): "generic" (the generic small ship's RAOs), "hull:NAME" (a parametric
    # hull's Capytaine RAOs), "rao:FILE" (an RAO file) or "motion:FILE" (a recorded ship motion: the sea
    # state, heading, speed and seed do not apply; the deck point and the duration do)
    ship: str = "generic"

    def __post_init__(self):
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, _coerce(f.name, getattr(self, f.name), f.default))
        for name in ("height", "mass", "duration", "sample_rate"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}: must be positive, got {getattr(self, name)!r}")
        if self.seed < 0:
            raise ValueError(f"seed: must be >= 0, got {self.seed!r}")
        samples = self.duration * self.sample_rate
        if abs(samples - round(samples)) > 1e-9 * max(1.0, samples):
            raise ValueError(f"duration: {self.duration!r} s is not a whole number of samples at "
                             f"sample_rate {self.sample_rate!r} Hz")
        self.sea_state()
        self.controller()
        check_ship(self.ship)

    @property
    def id(self) -> str:
        """16 hex digits of the SHA-256 of the fields as canonical JSON: same fields, same id, anywhere
        (``ship`` left out when it is the generic ship, so cases defined before it had the field keep theirs)."""
        fields = self.to_dict()
        if fields["ship"] == "generic":
            del fields["ship"]
        text = json.dumps(fields, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def to_dict(self) -> dict:
        """The fields as JSON-ready values (the deck point as a list); `SweepCase(**d)` rebuilds the case."""
        out = dataclasses.asdict(self)
        out["deck_point"] = list(self.deck_point)
        return out

    def columns(self) -> dict:
        """The case as table columns: ``id``, then the fields, the deck point as ``deck_x, deck_y, deck_z``."""
        out = {"id": self.id}
        for name, value in dataclasses.asdict(self).items():
            if name == "deck_point":
                out.update(deck_x=value[0], deck_y=value[1], deck_z=value[2])
            else:
                out[name] = value
        return out

    def sea_state(self):
        """The `data_io.sea_state.SeaState` (JONSWAP with gamma = peak_enhancement)."""
        return SeaState(self.significant_wave_height, self.peak_period, self.peak_enhancement)

    def controller(self):
        """The `SensoryControllerParameters`: these gains and error reference, the rest their defaults."""
        return SensoryControllerParameters(roll_gain=self.roll_gain, pitch_gain=self.pitch_gain,
                                           error_reference=self.error_reference)

    def person(self):
        """The `PendulumParameters` of `diagrams.parameters.human_like` for this stature, mass and direction."""
        return human_like(self.height, self.mass, direction=self.direction)

    def base_of_support(self):
        """operability's `BaseOfSupportRectangle` for this stature (toe, heel and ankle height scaled)."""
        return BaseOfSupportRectangle.for_stature(self.height)

    def operability_case(self) -> OperabilityCase:
        """The situation this case assesses as the operability study takes it: every field of
        `diagrams.studies.operability.OperabilityCase` (deck point, sea state, heading, speed, standing
        direction) is a field of this case, carried over."""
        return OperabilityCase(**{f.name: getattr(self, f.name) for f in dataclasses.fields(OperabilityCase)})


FIELD_NAMES = tuple(f.name for f in dataclasses.fields(SweepCase))


def _coerce(name: str, value, default):
    """`value` as the kind of the field's default (float, int, str or a 3-point), or a TypeError naming it."""
    if isinstance(default, str):
        if not isinstance(value, str):
            raise TypeError(f"{name}: expected a string, got {value!r}")
        return value
    if isinstance(default, tuple):
        if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)) or len(value) != 3:
            raise TypeError(f"{name}: expected three numbers (x, y, z), got {value!r}")
        return tuple(_coerce(f"{name}[{i}]", v, 0.0) for i, v in enumerate(value))
    if isinstance(default, int):
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
            raise TypeError(f"{name}: expected an integer, got {value!r}")
        return int(value)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name}: expected a number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name}: must be finite, got {value!r}")
    return float(value) + 0.0  # -0.0 -> 0.0


def _field_assignment(key: str, value) -> dict:
    """{field: value} for a key that is a field, or ``<angle field>_deg`` (converted to rad)."""
    if key in FIELD_NAMES:
        return {key: value}
    if key.endswith("_deg") and key[: -len("_deg")] in ANGLE_FIELDS:
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise TypeError(f"{key}: expected a number of degrees, got {value!r}")
        return {key[: -len("_deg")]: math.radians(value)}
    known = ", ".join(FIELD_NAMES + tuple(f"{a}_deg" for a in ANGLE_FIELDS))
    raise ValueError(f"{key}: not a field of SweepCase (fields: {known})")


def _table_assignment(table: Mapping, where: str) -> dict:
    """{field: value} for a table of keys (`_field_assignment` each), no field set twice."""
    out = {}
    for key, value in table.items():
        for name, item in _field_assignment(key, value).items():
            if name in out:
                raise ValueError(f"{where}sets {name} twice")
            out[name] = item
    return out


def _axis_assignment(axis: str, value) -> dict:
    """The fields one value of an axis sets: a field's value, or a table of fields."""
    if axis in FIELD_NAMES or axis.endswith("_deg"):
        return _field_assignment(axis, value)
    if not isinstance(value, Mapping):
        raise ValueError(f"{axis}: not a field of SweepCase, so its values must be tables of fields "
                         f"(e.g. {{height = 1.62, mass = 58.0}}), got {value!r}")
    if not value:
        raise ValueError(f"{axis}: an empty table sets nothing")
    return _table_assignment(value, "")


@dataclass(frozen=True)
class Sweep:
    """A base case and the axes that vary it: a full factorial of the axes' values.

    axes: name -> values, in order (the first axis varies slowest).  A field's
    name (or ``heading_deg``, ``direction_deg``) takes values of that field;
    any other name takes tables (mappings) of fields set together.  No field
    may be set by two axes and no axis may repeat a value, so every case is
    distinct.  Each value is checked against the base case on construction;
    errors name the axis and the value.
    """

    base: SweepCase = field(default_factory=SweepCase)
    axes: Mapping = field(default_factory=dict)

    def __post_init__(self):
        if not isinstance(self.base, SweepCase):
            raise TypeError(f"base must be a SweepCase, got {type(self.base).__name__}")
        axes, owner = {}, {}
        for name, values in dict(self.axes).items():
            if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, (Sequence, np.ndarray)):
                raise TypeError(f"{name}: expected a list of values, got {values!r}")
            if len(values) == 0:
                raise ValueError(f"{name}: the axis has no values")
            seen = {}
            for index, value in enumerate(values):
                label = f"{name}: value {index + 1} ({value!r})"
                try:
                    changes = _axis_assignment(name, value)
                    case_id = dataclasses.replace(self.base, **changes).id
                except (TypeError, ValueError) as err:
                    message = str(err)
                    raise type(err)(message if message.startswith(f"{name}:") else f"{label}: {message}") from None
                if case_id in seen:
                    raise ValueError(f"{label}: repeats value {seen[case_id]}")
                seen[case_id] = index + 1
                for changed in changes:
                    if owner.setdefault(changed, name) != name:
                        raise ValueError(f"{name}: sets {changed}, which axis {owner[changed]} sets already")
            axes[name] = tuple(values)
        object.__setattr__(self, "axes", axes)

    def __len__(self) -> int:
        return math.prod(len(values) for values in self.axes.values())

    def cases(self) -> list[SweepCase]:
        """Every combination of the axes' values applied to the base case, the first axis slowest."""
        names = list(self.axes)
        out = []
        for combination in itertools.product(*self.axes.values()):
            changes = {}
            for name, value in zip(names, combination):
                changes.update(_axis_assignment(name, value))
            try:
                out.append(dataclasses.replace(self.base, **changes))
            except (TypeError, ValueError) as err:
                raise ValueError(f"the combination {changes}: {err}") from None
        return out

    @classmethod
    def from_toml(cls, path) -> "Sweep":
        """A sweep from a TOML file with a ``[base]`` table of fields and an ``[axes]`` table (module docstring).

        Raises `SweepDefinitionError` naming the file, the section and the field.
        """
        path = Path(path)
        try:
            with open(path, "rb") as file:
                document = tomllib.load(file)
        except OSError as err:
            raise SweepDefinitionError(f"{path}: cannot read the definition: {err.strerror or err}") from None
        except tomllib.TOMLDecodeError as err:
            raise SweepDefinitionError(f"{path}: not valid TOML: {err}") from None
        except UnicodeDecodeError as err:  # TOML is UTF-8 text; a binary file is not a definition
            raise SweepDefinitionError(f"{path}: not valid TOML: not UTF-8 text ({err.reason} at byte "
                                       f"{err.start})") from None
        except RecursionError:
            raise SweepDefinitionError(f"{path}: not valid TOML: nested too deeply") from None
        unknown = sorted(set(document) - {"base", "axes"})
        if unknown:
            raise SweepDefinitionError(f"{path}: unknown section(s) {', '.join(unknown)}: a definition has "
                                       "[base] (fields of SweepCase) and [axes] (name -> list of values)")
        base_table, axes = document.get("base", {}), document.get("axes", {})
        for section, table in (("base", base_table), ("axes", axes)):
            if not isinstance(table, dict):
                raise SweepDefinitionError(f"{path}: {section} must be a table ([{section}]), got {table!r}")
        try:
            base = SweepCase(**_table_assignment(base_table, ""))
        except (TypeError, ValueError) as err:
            raise SweepDefinitionError(f"{path}: [base] {err}") from None
        try:
            sweep = cls(base, axes)
            sweep.cases()
        except (TypeError, ValueError) as err:
            raise SweepDefinitionError(f"{path}: [axes] {err}") from None
        return sweep


# ---------------------------------------------------------------------------
# One case
# ---------------------------------------------------------------------------

#: The outcome columns of a row (`simulate_case`): name -> (type, unit and meaning).  Angles in rad; CoM
#: and acceleration-vector angles in the person's frame 2 (eqs. 5.15-5.16, 5.23) unless "inertial".
RESULT_COLUMNS = {
    "fell": ("bool", "the trial ended early with a diagrams.sea_trial.Fall"),
    "fall_time": ("float", "s, when it ended early; nan without a fall"),
    "fall_reason": ("str", "com_angle, stop_condition or integrator_failure; empty without a fall"),
    "simulated_time": ("float", "s, from the first logged sample to the last"),
    "mii_count": ("int", "motion-induced interruptions: exits of the centre of force from the base of support"),
    "mii_per_minute": ("float", "1/min, mii_count per simulated minute"),
    "rms_com_roll": ("float", "rad, RMS of the CoM roll angle"),
    "rms_com_pitch": ("float", "rad, RMS of the CoM pitch angle"),
    "max_com_roll": ("float", "rad, largest |CoM roll angle|"),
    "max_com_pitch": ("float", "rad, largest |CoM pitch angle|"),
    "max_com_tilt": ("float", "rad, largest CoM angle from the ship's vertical (operability's max_com_angle)"),
    "correlation_roll": ("float", "Pearson r of CoM and acceleration-vector roll angles"),
    "correlation_pitch": ("float", "Pearson r of CoM and acceleration-vector pitch angles"),
    "correlation_inertial_roll": ("float", "the same from the inertial vertical (Appendix C)"),
    "correlation_inertial_pitch": ("float", "the same from the inertial vertical (Appendix C)"),
    "rms_ankle_moment_roll": ("float", "N m, RMS about its mean of the ankle moment about the person's X"),
    "rms_ankle_moment_pitch": ("float", "N m, RMS about its mean of the ankle moment about the person's Y"),
    "num_steps": ("int", "integrator steps taken"),
}

#: The runner's columns beside the case's and the outcome's: name -> (type, meaning).
RUN_COLUMNS = {
    "status": ("str", "ok, error (the case raised) or lost (its worker died; run again by the next run); the "
                      "outcome columns are empty unless ok"),
    "error": ("str", "the exception, type: message; empty when ok"),
    "wall_time": ("float", "s spent on the case by its worker: the one column that differs between runs"),
}

#: The per-case time series (``cases/<id>.npz``): name -> meaning, N samples at the case's sample rate.
SERIES = {
    "time": "(N,) s",
    "com_angles": "(N, 2) rad, CoM roll and pitch in frame 2 (eq. 5.23)",
    "acceleration_angles": "(N, 2) rad, acceleration-vector roll and pitch in frame 2 (eqs. 5.15-5.16)",
    "com_angles_inertial": "(N, 2) rad, from the inertial vertical (Appendix C)",
    "acceleration_angles_inertial": "(N, 2) rad",
    "ankle_moment": "(N, 3) N m, ship on person about the ankle, person frame 2",
    "reaction_force": "(N, 3) N, ship on person, ship frame",
    "centre_of_force": "(N, 2) m, at the sole, from below the ankle in frame 2 (operability.sole_centre_of_force)",
}


def simulate_case(case: SweepCase) -> tuple[dict, dict]:
    """Simulate one case: its outcome row (`RESULT_COLUMNS`) and its time series (`SERIES`), with the
    operability study's motion (`case_motion`) and judgement of the model (`judge_model`) (module docstring).

    Raises whatever the ship-motion generator, the runner or the centre of
    force raise (the sweep records it).
    """
    motion, _ = case_motion(case.operability_case(), duration=case.duration, sample_rate=case.sample_rate,
                            seed=case.seed, rao=case.ship, harmonics=False)
    result = simulate_trial(motion, case.person(), case.controller(), duration=case.duration,
                            output_rate=case.sample_rate)
    ankle = result.ankle_moment_person_frame
    judged = judge_model(result, support=case.base_of_support())
    simulated = float(result.time[-1] - result.time[0])
    com = result.com_angles
    rms_com = np.sqrt(np.mean(com**2, axis=0))
    rms_ankle = np.sqrt(np.mean((ankle[:, :2] - ankle[:, :2].mean(axis=0)) ** 2, axis=0))
    person, inertial = result.correlation("person"), result.correlation("inertial")
    row = {
        "fell": bool(result.fell),
        "fall_time": float(result.fall.time) if result.fell else math.nan,
        "fall_reason": result.fall.reason if result.fell else "",
        "simulated_time": simulated,
        "mii_count": judged.mii_count,
        "mii_per_minute": judged.mii_per_minute,
        "rms_com_roll": float(rms_com[0]),
        "rms_com_pitch": float(rms_com[1]),
        "max_com_roll": float(np.abs(com[:, 0]).max()),
        "max_com_pitch": float(np.abs(com[:, 1]).max()),
        "max_com_tilt": judged.max_com_angle,
        "correlation_roll": person["roll"],
        "correlation_pitch": person["pitch"],
        "correlation_inertial_roll": inertial["roll"],
        "correlation_inertial_pitch": inertial["pitch"],
        "rms_ankle_moment_roll": float(rms_ankle[0]),
        "rms_ankle_moment_pitch": float(rms_ankle[1]),
        "num_steps": int(result.num_steps),
    }
    series = {
        "time": result.time,
        "com_angles": result.com_angles,
        "acceleration_angles": result.acceleration_angles,
        "com_angles_inertial": result.com_angles_inertial,
        "acceleration_angles_inertial": result.acceleration_angles_inertial,
        "ankle_moment": ankle,
        "reaction_force": result.reaction_force,
        "centre_of_force": judged.cof,
    }
    return row, series


def run_case(case: SweepCase) -> dict:
    """One case's table row: its columns (`SweepCase.columns`) and its outcome (`RESULT_COLUMNS`)."""
    return {**case.columns(), **simulate_case(case)[0]}


def _execute(case: SweepCase, engine=None) -> dict:
    """The task every backend runs: `simulate_case` (or `engine`), with a raised exception returned as an
    error record."""
    start = time.perf_counter()
    try:
        row, series = (engine or simulate_case)(case)  # the engine: the one call to change for another
    except Exception as err:  # recorded, and the sweep goes on
        return {"status": "error", "kind": "case", "error": f"{type(err).__name__}: {err}",
                "traceback": traceback.format_exc(), "wall_time": time.perf_counter() - start}
    return {"status": "ok", "row": row, "series": series, "wall_time": time.perf_counter() - start}


def _record(outcome) -> dict:
    """The case's record from its task's `diagrams.studies.tasks.TaskOutcome`: `_execute`'s, or, for a task
    whose worker died (or that did not run), a record of kind ``"worker"`` (run again by the next run)."""
    if outcome.ok:
        return {**outcome.value, "retries": outcome.retries}
    return {"status": "lost" if outcome.status == "lost" else "error", "kind": "worker", "error": outcome.error,
            "traceback": outcome.traceback, "wall_time": math.nan, "retries": outcome.retries}


# ---------------------------------------------------------------------------
# Files
# ---------------------------------------------------------------------------


def _write_atomic(path: Path, write) -> None:
    """Write `path` completely or not at all: `write(file)` fills a buffer, which
    :func:`data_io._files.atomic_write` puts in place (temporary file, fsync, rename)."""
    buffer = io.BytesIO()
    write(buffer)
    atomic_write(path, [buffer.getvalue()])


def _store(cases_folder: Path, case: SweepCase, record: dict) -> None:
    """The case's files: time series first, then the JSON that marks it finished."""
    series_path, record_path = cases_folder / f"{case.id}.npz", cases_folder / f"{case.id}.json"
    document = {"id": case.id, "case": case.to_dict(), "status": record["status"],
                "wall_time": record["wall_time"], "retries": record.get("retries", 0)}
    if record["status"] == "ok":
        # uncompressed: zlib shrinks these float series by 7 % at 13 times the cost, on the one writing process
        _write_atomic(series_path, lambda file: np.savez(file, **record["series"]))
        document["row"] = record["row"]
    else:
        series_path.unlink(missing_ok=True)
        document.update(kind=record["kind"], error=record["error"], traceback=record["traceback"])
    text = json.dumps(document, indent=1)
    _write_atomic(record_path, lambda file: file.write(text.encode()))


def _stored_record(cases_folder: Path, case: SweepCase) -> dict | None:
    """The case's JSON record, finished or lost with its worker (None: not run, or cut short)."""
    try:
        document = json.loads((cases_folder / f"{case.id}.json").read_text())
    except (OSError, ValueError):
        return None
    if document.get("id") != case.id:
        return None
    if document.get("status") == "ok" and not (cases_folder / f"{case.id}.npz").exists():
        return None
    return document


def _finished_record(cases_folder: Path, case: SweepCase) -> dict | None:
    """The case's JSON record if the case is finished: it ran, or it failed by itself (not its worker)."""
    document = _stored_record(cases_folder, case)
    return None if document is None or document.get("kind") == "worker" else document


def _schema():
    import pyarrow as pa
    types = {"float": pa.float64(), "int": pa.int64(), "bool": pa.bool_(), "str": pa.string()}
    case_columns = SweepCase().columns()
    fields = [pa.field(name, pa.string() if name == "id" or isinstance(value, str) else
                       pa.int64() if isinstance(value, int) else pa.float64())
              for name, value in case_columns.items()]
    fields.append(pa.field("status", types["str"]))
    fields += [pa.field(name, types[kind]) for name, (kind, _) in RESULT_COLUMNS.items()]
    fields += [pa.field(name, types[RUN_COLUMNS[name][0]]) for name in ("error", "wall_time")]
    return pa.schema(fields)


def gather_results(cases, folder) -> list[dict]:
    """The table of the cases among `cases` (a `Sweep` or SweepCases) that ran, in their order: finished
    (``ok``, ``error``) or lost with their worker (``lost``, the worker's error).

    Reads ``folder/cases/<id>.json`` and writes ``folder/results.parquet`` and
    ``folder/results.csv`` (atomically); returns the rows.
    """
    import pyarrow.csv
    import pyarrow.parquet

    folder = Path(folder)
    cases = cases.cases() if isinstance(cases, Sweep) else list(cases)
    rows = []
    for case in cases:
        document = _stored_record(folder / "cases", case)
        if document is None:
            continue
        outcome = document.get("row") or dict.fromkeys(RESULT_COLUMNS)
        rows.append({**case.columns(), "status": document["status"], **outcome,
                     "error": document.get("error", ""), "wall_time": document["wall_time"]})
    table = pyarrow.Table.from_pylist(rows, schema=_schema())
    _write_atomic(folder / "results.parquet", lambda file: pyarrow.parquet.write_table(table, file))
    _write_atomic(folder / "results.csv", lambda file: pyarrow.csv.write_csv(table, file))
    return rows


# ---------------------------------------------------------------------------
# The runner
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class SweepRun:
    """What `run_sweep` did."""

    folder: Path
    rows: tuple = field(repr=False)  # the table (`gather_results`), one dict per finished case, sweep order
    ran: int = 0  # cases run by this call
    skipped: int = 0  # cases finished by an earlier run, not run again
    failed: int = 0  # rows with status "error": the case raised
    wall_time: float = 0.0  # s, from the first case submitted to the last result stored
    lost: int = 0  # rows with status "lost": the worker died running the case (run again by the next run)
    retried: int = 0  # cases of this call started again after a worker died under them

    @property
    def ok(self) -> int:
        return len(self.rows) - self.failed - self.lost

    def summary(self) -> str:
        """``"22 cases: 20 ok, 1 failed, 1 lost, 3 retried"``."""
        return f"{len(self.rows)} cases: {self.ok} ok, {self.failed} failed, {self.lost} lost, {self.retried} retried"

    @property
    def tasks_per_second(self) -> float:
        return self.ran / self.wall_time if self.wall_time > 0 else math.nan


def _say(message: str) -> None:
    """A line on stderr, above the progress bar if one is showing."""
    tqdm.write(message, file=sys.stderr)


def _run_serial(cases, workers, scheduler, say, engine):
    by_id = {case.id: case for case in cases}
    for outcome in serial_outcomes(_execute, [(case.id, (case, engine)) for case in cases]):
        yield by_id[outcome.key], _record(outcome)


def _run_processes(cases, workers, scheduler, say, engine):
    by_id = {case.id: case for case in cases}
    with TaskPool(_execute, workers) as pool:
        for case in cases:
            pool.submit(case.id, case, engine)
        say(f"sweep: a pool of {workers} worker processes")
        for outcome in pool.outcomes():
            if not outcome.ok:
                say(f"sweep: case {outcome.key} {outcome.status}: {outcome.error}")
            yield by_id[outcome.key], _record(outcome)


def _run_dask(cases, workers, scheduler, say, engine):
    import dask
    from dask.distributed import Client, LocalCluster

    cluster = None
    if scheduler is None:
        # one case at a time on a worker, none queued behind it: a case that kills its worker takes no
        # other case down with it (Dask would count those as suspicious too, and give up on them)
        with dask.config.set({"distributed.scheduler.worker-saturation": 1.0}):
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True)
        client = Client(cluster)
        say(f"sweep: a local Dask cluster of {workers} single-threaded worker processes")
    else:
        client = Client(scheduler)
        count = len(client.scheduler_info().get("workers", {}))
        say(f"sweep: the Dask scheduler at {client.scheduler.address} (workers connected: {count})")
    by_id = {case.id: case for case in cases}
    try:
        say(f"sweep: Dask dashboard at {client.dashboard_link}")
        for outcome in dask_outcomes(client, _execute, [(case.id, (case, engine)) for case in cases],
                                     prefix="sweep-case"):
            if not outcome.ok:
                say(f"sweep: case {outcome.key} {outcome.status}: {outcome.error}")
            yield by_id[outcome.key], _record(outcome)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_sweep(sweep, folder, *, backend: str = "dask", scheduler=None, workers: int = 2, progress: bool = True,
              rerun: bool = False, engine=None) -> SweepRun:
    """Run every case of `sweep` not finished in `folder`, store each, and gather the table (module docstring).

    sweep: a `Sweep` or a sequence of `SweepCase`.  folder: where the files
    go (created).  backend: ``"dask"``, ``"processes"`` or ``"serial"``.
    scheduler: for ``"dask"``, the address of an existing scheduler
    (``"tcp://host:8786"``) or a cluster object (dask-jobqueue's); None
    starts a `LocalCluster` of `workers` single-threaded processes.
    workers: processes of the local cluster or the pool (ignored with a
    scheduler and serially).  progress: print a progress bar and what runs
    where to stderr.  rerun: run finished cases again.  engine: a stand-in for
    `simulate_case` (same signature; a module-level function, so that workers
    can import it), for tests and faster engines.  The returned `SweepRun`
    counts the rows ok, failed and lost and the cases retried (module docstring).
    """
    if backend not in BACKENDS:
        raise ParameterError(f"backend must be one of {BACKENDS}, got {backend!r}", name="backend")
    if scheduler is not None and backend != "dask":
        raise ParameterError(f"a scheduler is for the dask backend, not {backend!r}", name="scheduler")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"workers must be a positive integer, got {workers!r}", name="workers")
    cases = sweep.cases() if isinstance(sweep, Sweep) else list(sweep)
    if not all(isinstance(case, SweepCase) for case in cases):
        raise TypeError("sweep must be a Sweep or a sequence of SweepCase")
    if len({case.id for case in cases}) != len(cases):
        raise ValueError("the sweep lists a case twice")
    folder = Path(folder)
    cases_folder = folder / "cases"
    cases_folder.mkdir(parents=True, exist_ok=True)
    todo = [case for case in cases if rerun or _finished_record(cases_folder, case) is None]
    if engine in (None, simulate_case):
        for spec in dict.fromkeys(case.ship for case in todo):  # a bad file fails here, not in every case;
            resolve_ship(spec, progress=progress)  # a hull is solved once, here, into the cache workers read
    say = _say if progress else (lambda message: None)
    say(f"sweep: {len(cases)} cases, {len(cases) - len(todo)} finished earlier, {len(todo)} to run "
        f"({backend}) into {folder}")
    start = time.perf_counter()
    retried = 0
    if todo:

        runner = {"serial": _run_serial, "processes": _run_processes, "dask": _run_dask}[backend]
        if engine in (None, simulate_case) and scheduler is None:
            compile_kernels(("simulation",))  # once here, which the local workers load, not once per worker
        failures = 0
        with tqdm(total=len(todo), unit="case", desc="sweep", disable=not progress, file=sys.stderr) as bar:
            for case, record in runner(todo, workers, scheduler, say, engine):
                _store(cases_folder, case, record)
                failures += record["status"] != "ok"
                retried += record.get("retries", 0) > 0
                bar.update(1)
                bar.set_postfix(failed=failures, refresh=False)
    wall = time.perf_counter() - start
    rows = gather_results(cases, folder)
    run = SweepRun(folder=folder, rows=tuple(rows), ran=len(todo), skipped=len(cases) - len(todo),
                   failed=sum(row["status"] == "error" for row in rows), wall_time=wall,
                   lost=sum(row["status"] == "lost" for row in rows), retried=retried)
    if todo:
        say(f"sweep: ran {run.ran} cases in {wall:.1f} s ({run.tasks_per_second:.3g} cases/s): {run.summary()}")
    return run
