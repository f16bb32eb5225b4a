"""The study, end to end: a folder of sea-trial recordings in, per-trial results and section 5.8's statistics out.

Stages (each a function, each used by a subcommand of ``shipbalance``, :mod:`sysid.cli`):

1. :func:`process_study`: every trial's recordings on the AHRS's clock, in ship axes
   (:func:`data_io.trial_processing.process_trial`, the subject's NAV for the clock and a faulty
   AHRS stretch);
2. :func:`identify_subject`: the subject's mass (eq. 3.32), four-link model (:mod:`sysid.personal`),
   inverse kinematics and dynamics of each trial and the gains of eq. 5.27
   (:func:`sysid.identification.identify_gains`; Table 5.3's estimate kept beside it), after the checks
   of :mod:`sysid.diagnostics` (frames and trials the model cannot explain left out of the fit, every
   finding a stated warning of :attr:`SubjectModel.warnings`; a subject whose gains the recordings do not
   carry is not identified and simulated with output-error gains, :attr:`SubjectModel.controller_source`),
   and the pivot its simulations stand on (the mean posture);
3. :func:`simulate_trials`: each trial simulated with its subject's model and controller on that
   trial's own recorded ship motion, from the recorded state at its first valid frame
   (:func:`sysid.identification.predict_response`), the model's ankle at the subject's identified pivot
   (:attr:`SubjectModel.pivot`, :func:`sysid.identification.identify_mean_posture`: where the law holds
   the person's recorded mean CoM angle; a model at A itself stood about 2.8 degrees more upright than
   either sample subject) and everything it gives seen from A again (:mod:`sysid.posture`); the trial
   summary reports the CoM angle's mean error beside its sway RMS (``mean_error_com_*_deg``,
   ``rms_com_*_deg`` with the means removed, ``rms_total_com_*_deg`` without);
4. :func:`judge_stability`: the closed loop linearized along each simulated trial
   (:func:`diagrams.studies.stability.stability_along_trial`, section 5.7);
5. :func:`compare_trial`: model against recording from :data:`SETTLING` s after the simulation's start,
   Pearson r (Appendix C's tables) and the direction quantities of Figure 5.19;
   :func:`direction_statistics` the section 5.8 statistics.

Error reference of the controller. The thesis' observations call for ``acceleration_vector`` (the reference
that makes the model's CoM follow the acceleration vector, positive r, as in Figures 5.10 and 5.16).
:func:`identify_gains` fits both references and keeps the one whose fitted law, simulated on the
recorded ship motion, reproduces the subject's recorded sway (statics makes the acceleration-vector law
fit everyone's moments, so the misfit cannot choose; its docstring). The pipeline therefore uses the
identified reference when identification can tell (``error_reference="identified"``, the default) and
``acceleration_vector`` when it cannot (both fitted laws fall on the recorded motion); either reference
can be forced (``error_reference="acceleration_vector"`` or ``"ship_vertical"``: the fit is then of that
law only). Beside the two ends the weighted vertical e = theta - w phi is fitted
(:func:`identify_gains` ``fit_weight=True``; ``error_reference="weighted"`` forces it) and kept when its
simulation reproduces the sway best; a subject whose gains the recordings do not carry is simulated with
an output-error law whose search includes w (:func:`sysid.identification.refine_by_simulation`
``fit_weight``). On the bundled sample, subject01 balances on the ship's vertical and is identified so;
forcing ``acceleration_vector`` on them gives k near m g h and a worse prediction.

Points and frames of the comparison (the thesis compared moments about different points; here
every moment is about one point):

- all moments are the deck's reaction on the person about A, the ankles' midpoint (the model's ankle),
  roll about the person's front axis, pitch about their left (person frame P, ``data_io.frames.person_rotation``);
- **4BAR**: the model's ankle moment (``TrialResult.ankle_moment``, about its ankle = A);
- **ID**: inverse dynamics of the recorded motion (``TrialResponse.ankle_moment``, about A);
- **EXP**: measured, ``(q - A) x F_n``, the deck's normal force (the load cell under the left foot and the
  calibrated right insole) at the centre of force of the two insoles (each foot's placed on the deck by the
  BVH's ankle and toe), ``TrialResponse.measured_moment`` (``sysid.identification.measured_reaction``):
  the human-ship moment of section 5.4.2 moved from the CoM to A, with nothing from the inverse dynamics
  but the right insole's calibration. It differs from ID by the shear force's moment (shear times A's
  height above the deck) and the free moment, which the insoles do not measure; NaN where a foot is
  unmeasured.
- **ID joints** (Figures 5.8, 5.18): inverse dynamics' knee, hip and neck moments (the parent link's on the
  distal links about the joint) turned from their link frames into P as the ankle's is; the keys
  ``joint_ID_ankle_<joint>_<axis>`` correlate each with the ankle's on the axes the joint turns about
  (the knee: pitch only);
- **forces** (Figure 5.2): the deck's normal force, ID's against the load cell's (left foot) plus the
  right insole calibrated on the trial by eq. 3.33 (``force_ID_EXP``);
- CoM angles (Appendix C: from the inertial vertical, person axes): **4BAR** the model's CoM from its
  ankle (``TrialResult.com_angles_inertial``), **ACCEL** the acceleration vector's
  (eqs. 5.15-5.16 from the inertial vertical, the recorded ship motion at A), **BVH** the recorded CoM
  from A (the same controller-kernel definition applied to the recorded state). The person-frame
  angles (eq. 5.23, from the ship's vertical) are compared too (``*_person`` keys).
- Pearson r over the valid frames (``TrialResponse.valid``) inside the simulated span (up to a fall).

Figure 5.19's directions (section 5.8): ``compare_trial`` stores the motions' statistics every reading of
the thesis' definition needs (``ship_*`` the ship's roll and pitch turned into person axes, ``sway_*`` the
BVH CoM angle from the inertial vertical, ``sway_person_*`` from the ship's: RMS of the angle itself, RMS
about its mean, range; deg) and the trial's ``direction_*_deg`` are the definition as written
(:mod:`diagrams.studies.directions`: each axis' RMS over its range, the signed inertial-frame 4BAR-ACCEL r
of the thesis' Figure 5.10), with ``direction_status`` saying whether the correlation point has a
direction (anti-phase, mixed, tied and undefined ones have none and are left out of the statistics).
The report (:func:`write_report`) writes the statistics of every reading beside the thesis' values
(:mod:`diagrams.studies.study_report`), Table 5.4 of every trial from the stability arrays each
``trials/<key>.npz`` keeps, and the folder's ``README.md``.

Parallel work: trials (processing, simulation, stability, comparison) and subjects (identification)
run as tasks of a process pool (``concurrent.futures``, spawned workers); every task is a pure
function of its inputs, so a run with any number of workers gives the same numbers as a serial run
(``tests/test_pipeline.py``). A task whose worker process dies (killed, out of memory) is run again
alone and, if it kills that one too, its trial (or subject's trials) is left out as lost (``failed.csv``),
the other tasks going on (:mod:`diagrams.studies.tasks`).

Output folder: a run writes into a temporary folder beside it, commits and moves its files in
(:func:`publish`); a run killed at any point (SIGKILL) leaves the output as it was or, once committed,
for the next run to complete (:func:`recover`, called first by every run), so that the rerun ends with the
files of an uninterrupted run (``tests/test_crash_safety.py``).
"""

from __future__ import annotations

import csv
import io
import json
import os
import sys
import zlib
from dataclasses import dataclass, field, replace
from datetime import timedelta
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np
from tqdm import tqdm

from data_io._files import atomic_write, read_json_object, read_text, write_table
from data_io._files import check_output_folder as check_writable_folder
from data_io.analysis.base_of_support import foot_heading, foot_to_ship
from data_io.analysis.body_com import IPI_JOINT_MAP
from data_io.checks import TIME_LIMIT, check_count, check_parameter
from data_io.errors import DataFormatError, ParameterError
from data_io.folders import crash_point, recover, write_folder
from data_io.frames import centre_of_force, person_rotation, ship_to_person
from data_io.kinematics import bryant_rotation
from data_io.ship_motion import SHIP_ANGLES
from data_io.synthetic.sample import sample_study
from data_io.synthetic.study import TRIAL_COLUMN_ALIASES, StudyIndex, read_study
from data_io.trial_processing import nav_motion_and_epoch, process_trial
from diagrams.opensim_export import write_opensim_trial
from diagrams.parameters import DOF_NAMES, JOINT_NAMES
from diagrams.studies.appendix_c import _ANGLE_PAIRS, _MOMENT_PAIRS, page_series, read_page_series, write_page
from diagrams.studies.directions import OUTLIER_FLOOR_DEG, OUTLIER_MADS, direction_statistics, trial_directions
from diagrams.studies.kernels import compile_kernels
from diagrams.studies.stability import MAX_OPERATING_POINTS, analysis_from_series, stability_along_trial, \
    stability_series, table_5_4
from diagrams.studies.study_report import comparison_statistics, output_readme
from diagrams.studies.summary_figures import representative_trials, write_summary_figures
from diagrams.studies.tasks import TaskCounts, TaskPool, serial_outcomes
from diagrams.systems.controller_kernels import sensory_output_slices
from diagrams.systems.controllers import SensoryController
from diagrams.visualization import export_trial_html
from sysid.diagnostics import DataWarning, checked_response, fit_warnings, mass_warnings
from sysid.identification import (DELAYS, FALL_RMS, identify_gains, identify_mean_posture, posture_error,
                                  predict_response, refine_by_simulation, thesis_gains, trial_response)
from sysid.coverage import calibrated_gains
from sysid.personal import personal_parameters, subject_mass
from sysid.posture import PIVOT_LIMIT, com_angles_from_deck_point, moment_about_deck_point
from sysid.uncertainty import DRAWS, gain_distribution, trial_band, upright_stability

__all__ = ["ERROR_REFERENCES", "OUTLIER_FLOOR_DEG", "OUTLIER_MADS", "STABILITY_INTERVAL", "SubjectModel",
           "TrialComparison", "TrialSimulation", "check_output_apart", "trial_record", "compare_trial", "direction_statistics",
           "identify_study",
           "identify_subject", "judge_stability", "open_study", "process_study", "simulate_trials", "subject_of_key", "trial_key",
           "run_tasks", "available_workers", "LostTask", "TrialFailure"]

#: the pipeline's error-reference choices (module docstring)
ERROR_REFERENCES = ("identified", "acceleration_vector", "ship_vertical", "weighted")
#: s between the operating points of the stability study (the thesis' half second, section 5.7)
STABILITY_INTERVAL = 0.5
#: s from a simulation's start left out of the comparison: started from the recorded state, whose knee, hip and
#: neck angles are not the model's equilibrium, the stiff inter-segment loops settle in about 0.2 s (an ankle
#: moment of -130 N m at the first sample of the sample's subject01 trial 1)
SETTLING = 0.5


# ---------------------------------------------------------------------------
# the study and its tasks
# ---------------------------------------------------------------------------

def open_study(folder_or_index):
    """A study's index (``data_io.synthetic.study.StudyIndex``) from its folder, or the index itself.

    ``"sample"`` names the bundled sample sea trial.

    Raises:
        ParameterError: the folder is not a study (no ``trials.csv`` or ``platform.json``).
        DataFormatError: its index cannot be read.
    """
    if isinstance(folder_or_index, StudyIndex):
        return folder_or_index
    if str(folder_or_index) == "sample":
        return sample_study()
    folder = Path(folder_or_index)
    for name in ("trials.csv", "platform.json"):
        if not (folder / name).is_file():
            raise ParameterError(f"{str(folder)!r} is not a study folder: it has no {name}", name="STUDY",
                                 expected="a folder laid out as the bundled sample (trials.csv, platform.json, "
                                          "one folder per trial), or 'sample'")
    try:
        study = read_study(folder)
    except (KeyError, ValueError) as error:
        if isinstance(error, (DataFormatError, ParameterError)):
            raise
        raise DataFormatError(f"its index cannot be read ({type(error).__name__}: {error})",
                              file=folder / "trials.csv", expected="columns subject, trial, direction_deg, "
                                                                    "folder") from None
    if not study.trials:
        raise ParameterError(f"{str(folder)!r} lists no trials", name="STUDY", expected="at least one trial")
    return study


def trial_key(trial) -> str:
    """The trial's name in every output: ``<subject>_trial<k>``."""
    return f"{trial.subject}_trial{trial.trial}"


def subject_of_key(key: str) -> str:
    """The subject of a :func:`trial_key` (``<subject>_trial<k>`` -> ``<subject>``)."""
    return key.rsplit("_trial", 1)[0]


@dataclass(frozen=True)
class LostTask:
    """A task whose worker process died running it, alone as well (killed, out of memory): its label and the
    pool's error (:mod:`diagrams.studies.tasks`)."""

    label: str
    message: str


@dataclass(frozen=True)
class FailedTask:
    """A task that raised, when :func:`run_tasks` records errors instead of raising them: its label and the
    error's one line (``"Type: message"``)."""

    label: str
    message: str


def run_tasks(function: Callable, tasks: Sequence[tuple], *, workers: int = 2,
              progress: Callable[[str], None] | None = None, labels: Sequence[str] | None = None,
              counts: TaskCounts | None = None, errors: str = "raise") -> list:
    """``[function(*task) for task in tasks]``, on a pool of ``workers`` spawned processes (1: in this one).

    Results come back in the order of ``tasks`` whatever the order they finish in; ``progress(label)``
    is called as each finishes. A task whose worker dies is run again alone (``diagrams.studies.tasks.TaskPool``;
    the others go on on a fresh pool): if it kills that worker too, its result is a :class:`LostTask`. A
    task that raises raises here, as it would serially (``errors="raise"``), or its result is a
    :class:`FailedTask` and the other tasks go on (``errors="record"``). ``counts`` (a ``TaskCounts``) adds
    every task's end.
    """
    if errors not in ("raise", "record"):
        raise ValueError(f"errors must be 'raise' or 'record', got {errors!r}")
    labels = list(labels) if labels is not None else [str(k) for k in range(len(tasks))]
    counts = counts if counts is not None else TaskCounts()
    out = [None] * len(tasks)
    if workers <= 1 or len(tasks) <= 1:
        for k, (task, label) in enumerate(zip(tasks, labels)):
            outcome = counts.add(next(serial_outcomes(function, [(k, task)])))
            if not outcome.ok and errors == "raise":
                raise outcome.exception  # its own traceback, as the pool's branch below raises it
            out[k] = outcome.value if outcome.ok else FailedTask(label, outcome.error)
            crash_point(f"task {label}")
            if progress:
                progress(label)
        return out
    with TaskPool(function, min(workers, len(tasks))) as pool:
        for k, task in enumerate(tasks):
            pool.submit(k, *task)
        for outcome in pool.outcomes():
            counts.add(outcome)
            k = outcome.key
            if outcome.status == "error" and errors == "raise":
                raise outcome.exception
            out[k] = (outcome.value if outcome.ok else LostTask(labels[k], outcome.error) if outcome.status == "lost"
                      else FailedTask(labels[k], outcome.error))
            crash_point(f"task {labels[k]}")
            if progress:
                progress(labels[k])
    return out


def compile_stage_kernels(stage: str, workers: int) -> None:
    """The numba kernels the tasks of the stages up to ``stage`` call, compiled once before their pools start.

    On a fresh clone every worker of a pool would compile the same kernels at the same time (half a minute
    of CPU each); here they are compiled (or loaded from numba's cache, which the workers then load from) by
    `diagrams.studies.kernels.compile_kernels`: the stability study's complex-step kernels on one worker
    while the other compiles the readers' and the closed loop's, each kernel once; in this process when
    ``workers`` is 1. A compilation lost with its worker is left to the tasks (they compile what they call).
    """
    parts = ["processing"] + ["simulation"] * (STAGES.index(stage) >= 1) + ["stability"] * (STAGES.index(stage) >= 3)
    groups = [tuple(parts)]
    if workers > 1 and "stability" in parts:
        groups = [tuple(p for p in parts if p != "stability"), ("stability",)]
    run_tasks(compile_kernels, [(group,) for group in groups], workers=workers,
              labels=[f"compile {' '.join(group)}" for group in groups])


# ---------------------------------------------------------------------------
# 1. processing
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class TrialFailure:
    """A trial whose recordings could not be processed, and why (the error's one line)."""

    key: str
    message: str
    lost: bool = False  # its worker died (diagrams.studies.tasks): not the recordings' fault, run again by a rerun


def _failure_or_raise(failure: TrialFailure, failures: list | None) -> None:
    """Record ``failure`` in ``failures``, or raise it when there is no list."""
    if failures is None:
        raise (RuntimeError if failure.lost else DataFormatError)(f"{failure.key}: {failure.message}")
    failures.append(failure)


def _process_one(folder, subject: str, number: int):
    study = open_study(folder)
    trial = next(t for t in study.trials if t.subject == subject and t.trial == number)
    logs = study.nav_logs(subject)
    try:
        nav, epoch = nav_motion_and_epoch(logs, study.platform["nav"]) if logs else (None, None)
        processed = process_trial(trial, study.platform, nav=nav, name=trial_key(trial))
    except ValueError as error:  # DataFormatError and the readers' own: bad recordings, not a bug
        return TrialFailure(trial_key(trial), str(error))
    if epoch is not None and np.isfinite(processed.nav_offset):  # Appendix C's date and time of the trial
        start = epoch + timedelta(seconds=float(processed.capture_time[0] + processed.nav_offset))
        processed = replace(processed, start_utc=start.strftime("%Y-%m-%d %H:%M:%S"))
    return processed


def process_study(folder_or_index, *, subjects: Sequence[str] | None = None, workers: int = 2,
                  progress=None, failures: list | None = None, counts: TaskCounts | None = None) -> dict:
    """``{trial key: ProcessedTrial}`` of every trial (of ``subjects``, default all), in the study's order.

    A trial whose recordings cannot be processed, or whose worker died processing it (:func:`run_tasks`),
    raises its error, or, when ``failures`` is a list, is left out and recorded there as a
    :class:`TrialFailure` (a study of dozens of trials goes on). ``counts``: as :func:`run_tasks`.
    """
    study = open_study(folder_or_index)
    trials = [t for t in study.trials if subjects is None or t.subject in subjects]
    tasks = [(str(study.folder), t.subject, t.trial) for t in trials]
    keys = [trial_key(t) for t in trials]
    results = run_tasks(_process_one, tasks, workers=workers, progress=progress, labels=keys, counts=counts,
                        errors="raise" if failures is None else "record")
    out = {}
    for key, result in zip(keys, results):
        if isinstance(result, LostTask):
            result = TrialFailure(key, f"its worker died: {result.message}", lost=True)
        elif isinstance(result, FailedTask):
            result = TrialFailure(key, f"processing failed: {result.message}")
        if isinstance(result, TrialFailure):
            _failure_or_raise(result, failures)
        else:
            out[key] = result
    return out


# ---------------------------------------------------------------------------
# 2. identification
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class SubjectModel:
    """A subject's model and controller identified from their processed trials."""

    subject: str
    mass: float  # kg, eq. 3.32 (the median over trials)
    params: object  # PendulumParameters (direction 0; each trial turns it)
    identification: object  # sysid.identification.GainIdentification
    controller: object  # SensoryControllerParameters used by the simulations
    thesis_gains: tuple  # (k1, k2) N m/rad, Table 5.3's method, for comparison only
    responses: dict  # trial key -> TrialResponse (inverse kinematics and dynamics)
    reference_note: str  # how the error reference was chosen
    #: m, (forward, left) of the model's ankle from A, person axes: where the identified law holds the person's
    #: recorded mean CoM angle (sysid.identification.identify_mean_posture; every simulation stands there)
    pivot: tuple = (0.0, 0.0)
    #: sysid.diagnostics.DataWarning: what in the recordings the model cannot explain, and what was done
    warnings: tuple = ()
    #: trial keys left out of the fit (sysid.diagnostics; still simulated, their rows say so)
    left_out: tuple = ()
    #: where ``controller``'s gains come from: "equation_error" (``identification``'s), or "output_error" when
    #: the recordings do not carry them (sysid.diagnostics.fit_warnings): refine_by_simulation's gains, which
    #: reproduce the fitted trials' sway and are not the person's gains
    controller_source: str = "equation_error"
    #: sysid.coverage.CalibratedGains of the fit (the parametric bootstrap by simulation), None without
    #: calibration (``calibrate=0``) or when it failed (a warning says why)
    calibration: object = None
    #: sysid.uncertainty.GainDistribution the simulations draw from; None for a subject not identified (no band)
    draws: object = None
    #: sysid.uncertainty.UprightStability of the draws
    upright: object = None

    @property
    def identified(self) -> bool:
        """False when a warning marks the subject not identified (sysid.diagnostics: simulated with the
        point estimate for display only, and said so)."""
        return not any(w.action == "subject not identified" for w in self.warnings)

    def trial_warnings(self, key: str) -> list:
        """The warnings of trial ``key`` and the subject's own."""
        return [w for w in self.warnings if w.trial in ("", key)]

    def summary(self) -> dict:
        fit = self.identification
        c = self.controller
        return {"subject": self.subject, "mass_kg": self.mass,
                "stature_m": self.params.stature(),
                "error_reference": c.error_reference, "roll_gain": c.roll_gain, "pitch_gain": c.pitch_gain,
                "rate_factor": c.rate_factor, "sensory_weight": c.weight,
                "sensory_weight_low": fit.intervals.get("sensory_weight", (np.nan, np.nan))[0],
                "sensory_weight_high": fit.intervals.get("sensory_weight", (np.nan, np.nan))[1],
                "delay_s": fit.delay, "misfit": fit.misfit,
                "identified_reference": fit.error_reference,
                "roll_gain_low": fit.intervals.get("roll_gain", (np.nan, np.nan))[0],
                "roll_gain_high": fit.intervals.get("roll_gain", (np.nan, np.nan))[1],
                "pitch_gain_low": fit.intervals.get("pitch_gain", (np.nan, np.nan))[0],
                "pitch_gain_high": fit.intervals.get("pitch_gain", (np.nan, np.nan))[1],
                "thesis_roll_gain": self.thesis_gains[0], "thesis_pitch_gain": self.thesis_gains[1],
                "pivot_forward_m": fit.pivot_offset[0], "pivot_left_m": fit.pivot_offset[1],
                "posture_pivot_forward_m": self.pivot[0], "posture_pivot_left_m": self.pivot[1],
                "reference_note": self.reference_note, "identified": self.identified,
                "trials_left_out": list(self.left_out), "controller_source": self.controller_source,
                **self._uncertainty(), "warnings": [w.as_dict() for w in self.warnings]}

    def _uncertainty(self) -> dict:
        """The calibrated intervals and the draws' source (sysid.uncertainty), NaN/none without them."""
        out = {}
        c = self.calibration
        for q in ("roll_gain", "pitch_gain", "rate_factor", "delay"):
            unit = "_s" if q == "delay" else ""
            value = c.values[q] if c is not None else np.nan
            low, high = c.intervals[q] if c is not None else (np.nan, np.nan)
            out.update({f"calibrated_{q}{unit}": value, f"calibrated_{q}{unit}_low": low,
                        f"calibrated_{q}{unit}_high": high})
        d = self.draws
        out["draws_source"] = d.source if d is not None else "none: subject not identified"
        out["draws"] = len(d.values) if d is not None else 0
        out["gains_determined"] = bool(d.determined) if d is not None else False
        out.update(self.upright.scalars() if self.upright is not None else
                   {"draws_stable_fraction": np.nan, "band_largest_real_low": np.nan,
                    "band_largest_real_median": np.nan, "band_largest_real_high": np.nan})
        return out


def identify_subject(processed: Mapping, subject: str | None = None, *, error_reference: str = "identified",
                     bootstrap: int = 200, delays=None, calibrate: int = 0, draws: int = DRAWS) -> SubjectModel:
    """The subject's model and gains from their processed trials ``{key: ProcessedTrial}`` (module docstring).

    ``bootstrap``: resamples of the gains' 95 % intervals; ``delays``: the ankle delays scanned (s; default
    ``sysid.identification.DELAYS``, 0 to 250 ms by 10 ms). ``calibrate``: resimulations of
    :func:`sysid.coverage.calibrated_gains` (0: none; the draws then come from the block bootstrap, which
    under-covers, and the summary says so); ``draws``: draws of the gains the simulations are repeated with
    (:mod:`sysid.uncertainty`; 0: none, and ``bootstrap`` 0 makes none either).
    """
    if error_reference not in ERROR_REFERENCES:
        raise ParameterError(f"error reference {error_reference!r}", name="error_reference",
                             expected=" or ".join(ERROR_REFERENCES))
    if not processed:
        raise ParameterError("no processed trials", name="processed", expected="a subject's trials")
    subject = subject or subject_of_key(next(iter(processed)))
    trials = list(processed.values())
    masses = subject_mass(trials)
    mass = float(masses.mass)
    params = personal_parameters(trials, mass)
    warnings = mass_warnings(masses, subject, stature=params.stature())
    responses, left_out = {}, []
    for key, p in processed.items():
        response, found, dropped = checked_response(p, trial_response(p, params), subject, key)
        responses[key] = response
        warnings += found
        if dropped:
            left_out.append(key)
    listed = [r for k, r in responses.items() if k not in left_out]
    if not listed:
        warnings.append(DataWarning("no_trial_fits", subject, "", float(len(left_out)), 0.0, "subject not identified",
                                    "every trial is left out of the fit: fitted on all of them for display"))
        listed = list(responses.values())
    forced = None if error_reference == "identified" else error_reference
    falls = []
    delays = DELAYS if delays is None else np.asarray(delays, float)
    # the weighted vertical (e = theta - w phi) is a third candidate, kept when its simulation reproduces the
    # recorded sway best (identify_gains' choice)
    fit = identify_gains(listed, error_reference=forced, fit_weight=True, bootstrap=bootstrap, delays=delays)
    if forced:
        note = f"forced: {forced}"
    elif fit.predictions and all(v >= FALL_RMS for v in fit.predictions.values()):  # every trial fell, every law
        # the equation-error gains are not these recordings' (statics: module docstring): output error below
        falls.append(DataWarning("fitted_laws_fall", subject, "", float(len(fit.predictions)), 0.0,
                                 "subject not identified", "every fitted law falls on the recorded ship motion: "
                                 "its trials are simulated with the law fitted by output error"))
        note = "every fitted law falls on the recorded motion: output error"
    else:
        weighted = (f", w = {fit.sensory_weight:.3f} (95 % {fit.intervals['sensory_weight'][0]:.3f} to "
                    f"{fit.intervals['sensory_weight'][1]:.3f})" if fit.error_reference == "weighted" and
                    "sensory_weight" in fit.intervals else "")
        note = (f"identified by simulation: {fit.error_reference}{weighted} (RMS CoM error "
                + ", ".join(f"{k} {np.degrees(v):.3f} deg" for k, v in fit.predictions.items()) + ")")
    roll, pitch = thesis_gains(listed)
    controller = fit.controller()
    mgh = params.total_mass * params.gravity * params.upright_com_height()
    unfit = fit_warnings(fit, subject, mgh) + falls
    warnings += unfit
    source = "equation_error"
    # a pivot outside the feet (a law that does not stand this person: pivot_outside_feet above) is not
    # simulated; its nearest point inside them is the start
    start = tuple(np.clip(np.nan_to_num(np.asarray(fit.pivot_offset, float)), -0.9 * PIVOT_LIMIT, 0.9 * PIVOT_LIMIT))
    if unfit:  # the gains are not in these recordings: simulate with the law that reproduces their sway
        # unless a reference is forced, from the weighted vertical's equation-error fit, its weight searched too
        # (what leans the sway towards the acceleration vector or the deck's normal)
        weighted = forced is None or forced == "weighted"
        begin = fit if not weighted or fit.error_reference == "weighted" else identify_gains(
            listed, error_reference="weighted", bootstrap=0, delays=delays)
        controller = refine_by_simulation(listed, begin, pivot=start, max_evaluations=FALLBACK_EVALUATIONS,
                                          tolerance=FALLBACK_TOLERANCE, max_gain=FALLBACK_GAIN_LIMIT * mgh,
                                          fit_weight=weighted)
        source = "output_error"
    pivot = identify_mean_posture(listed, controller, start=start)
    calibration, distribution, upright = None, None, None
    not_identified = any(w.action == "subject not identified" for w in warnings)
    if calibrate and not not_identified:
        try:
            calibration = calibrated_gains(listed, fit=fit, replicates=calibrate, delays=delays,
                                           seed=_subject_seed(subject))
        except ParameterError as error:  # its resimulations fell: the block bootstrap's intervals, said so
            warnings.append(DataWarning("calibration_failed", subject, "", float(calibrate), 0.0,
                                        "block-bootstrap intervals", f"the calibration failed: {error}"))
    if draws and not not_identified and (calibration is not None or fit.intervals):
        distribution = gain_distribution(fit, controller, calibrated=calibration, count=draws,
                                         seed=_subject_seed(subject), floor=mgh)
        upright = upright_stability(params, distribution)
        if not distribution.determined:
            intervals = calibration.intervals if calibration is not None else fit.intervals
            low = min(intervals[q][0] for q in ("roll_gain", "pitch_gain"))
            warnings.append(DataWarning("calibrated_gains_undetermined", subject, "", float(low / mgh), 1.0,
                                        "stated: the bands carry it",
                                        "a gain's calibrated 95 % interval reaches below m g h (no person stands "
                                        "with it): the recordings do not determine it"))
    return SubjectModel(subject=subject, mass=mass, params=params, identification=fit, controller=controller,
                        thesis_gains=(float(roll.gain), float(pitch.gain)), responses=responses, reference_note=note,
                        pivot=pivot, warnings=tuple(warnings), left_out=tuple(left_out), controller_source=source,
                        calibration=calibration, draws=distribution, upright=upright)


def _subject_seed(subject: str) -> int:
    """A seed of the subject's name (its draws and resimulations do not change with the study's order)."""
    return zlib.crc32(subject.encode("utf-8"))


#: the output-error fallback of a subject whose equation-error gains the recordings do not carry
#: (:func:`identify_subject`): evaluations of :func:`sysid.identification.refine_by_simulation`'s least squares
#: after its starting grid (a count: each simulates every fitted trial, each Jacobian the laws beside it), its
#: tolerance, and its upper gain bound as a multiple of m g h (a person's ankle stiffness is of the order of
#: m g h; a stiffer law only tracks its reference more closely, and its stiff simulations cost more steps)
FALLBACK_EVALUATIONS = 6
#: resimulations of each subject's calibrated intervals the study makes by default (sysid.coverage.calibrated_gains;
#: a count: each simulates every trial of the subject once with the identified person's delay and noise)
CALIBRATION_REPLICATES = 3
FALLBACK_TOLERANCE = 1e-2
FALLBACK_GAIN_LIMIT = 10.0


def identify_study(processed: Mapping, *, error_reference: str = "identified", bootstrap: int = 200,
                   delays=None, workers: int = 2, progress=None, failures: list | None = None,
                   counts: TaskCounts | None = None, calibrate: int = 0, draws: int = DRAWS) -> dict:
    """``{subject: SubjectModel}``, one pool task per subject.

    A subject whose identification raised or whose worker died identifying them (:func:`run_tasks`) raises,
    or, when ``failures`` is a list, is left out and each of their trials recorded there as a
    :class:`TrialFailure` (the other subjects go on).
    """
    subjects = sorted({subject_of_key(key) for key in processed})
    tasks = [({k: p for k, p in processed.items() if subject_of_key(k) == s}, s, error_reference, bootstrap,
              delays, calibrate, draws) for s in subjects]
    models = run_tasks(_identify_one, tasks, workers=workers, progress=progress, labels=subjects, counts=counts,
                       errors="raise" if failures is None else "record")
    out = {}
    for subject, model in zip(subjects, models):
        if isinstance(model, (LostTask, FailedTask)):
            lost = isinstance(model, LostTask)
            for key in processed:
                if subject_of_key(key) == subject:
                    _failure_or_raise(TrialFailure(key, f"its subject's identification "
                                                        f"{'lost its worker' if lost else 'failed'}: {model.message}",
                                                   lost=lost), failures)
        else:
            out[subject] = model
    return out


def _identify_one(processed, subject, error_reference, bootstrap, delays, calibrate, draws):
    return identify_subject(processed, subject, error_reference=error_reference, bootstrap=bootstrap, delays=delays,
                            calibrate=calibrate, draws=draws)


# ---------------------------------------------------------------------------
# 3.-5. simulation, stability, comparison
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class TrialComparison:
    """Model against recording for one trial (module docstring for every point and frame)."""

    time: np.ndarray  # (K,) s from the simulation's start, the compared frames
    moments: dict  # "4BAR" | "ID" | "EXP" -> (K, 2) N m about A, person axes (roll, pitch)
    angles: dict  # "4BAR" | "ACCEL" | "BVH" -> (K, 2) rad from the inertial vertical, person axes
    angles_person: dict  # the same from the ship's vertical, person frame (eq. 5.23, eqs. 5.15-5.16)
    correlations: dict  # name -> r, e.g. "moment_4BAR_ID_roll", "angle_4BAR_ACCEL_pitch", "joint_ID_ankle_knee_pitch"
    directions: dict  # "ship", "correlation", "sway" (deg), "ship_vs_correlation", "ship_vs_sway" (deg)
    feet: dict  # deck (x, y) m paths from the AHRS, ship axes: left/right ankle and toe, CoM, CoF
    #: "ankle" | "knee" | "hip" | "neck" -> (K, 2) N m, inverse dynamics: the moment the parent exerts on the
    #: distal links about the joint, person axes (roll, pitch); the ankle's is ``moments["ID"]``
    joint_moments: dict = field(default_factory=dict)
    #: "ID" | "EXP" -> (K,) N, the deck's normal (ship z) force on the person (Figure 5.2); NaN where unmeasured
    forces: dict = field(default_factory=dict)
    #: the section 5.8 readings' motion statistics (deg), section 5.6's RMS moments (N m) and Figure 5.8's
    #: slopes (fields named as in the README the report writes)
    motions: dict = field(default_factory=dict)
    #: the as-written correlation point's status (``diagrams.studies.directions.correlation_status``)
    direction_status: str = "tracking"
    #: (K,) bool, the frames whose ship motion is the NAV's, standing in for a faulty AHRS stretch
    nav_splice: np.ndarray | None = None
    #: "left" | "right" -> (P, 2) m, each insole's outline at the foot's mean deck pose, ship axes from the AHRS
    outlines: dict = field(default_factory=dict)
    #: the trial's first motion-capture frame, UTC ("YYYY-MM-DD HH:MM:SS"; empty without a NAV clock)
    start_utc: str = ""

    def scalars(self) -> dict:
        return {**self.correlations, **{f"direction_{k}_deg": v for k, v in self.directions.items()},
                "direction_status": self.direction_status, **self.motions, "trial_start_utc": self.start_utc}


@dataclass(frozen=True)
class TrialSimulation:
    """One trial simulated, judged and compared."""

    key: str
    subject: str
    direction: float  # rad, the standing direction about the deck normal from the bow (pi/2 faces port)
    result: object  # TrialResult
    rms: np.ndarray  # (2,) rad, sway RMS: simulated minus recorded CoM angle, each mean removed (predict_response)
    stability: object  # StabilityAnalysis or None
    comparison: TrialComparison
    #: StabilityAnalysis of the same trial with eq. 5.22's printed h1 = 0 (:func:`printed_controller`), Figure
    #: 5.13's unstable controller; None without the stability stage
    unstable: object = None
    #: sysid.identification.posture_error of the simulation: the mean posture's error beside the sway's
    posture: dict = field(default_factory=dict)
    #: sysid.uncertainty.TrialBand: the trial simulated with each draw of the subject's gains (None: no draws)
    band: object = None

    def summary(self) -> dict:
        out = {"trial": self.key, "subject": self.subject, "direction_deg": float(np.degrees(self.direction)),
               "fell": self.result.fell, "fall_time_s": self.result.fall.time if self.result.fell else np.nan,
               "simulated_s": float(self.result.time[-1] - self.result.time[0]),
               "rms_com_roll_deg": float(np.degrees(self.rms[0])), "rms_com_pitch_deg": float(np.degrees(self.rms[1]))}
        for name in ("mean_error", "rms", "recorded_mean", "simulated_mean") if self.posture else ():
            for k, axis in enumerate(("roll", "pitch")):
                label = {"rms": "rms_total"}.get(name, name)
                out[f"{label}_com_{axis}_deg"] = float(np.degrees(self.posture[name][k]))
        if self.stability is not None:
            s = self.stability
            k = int(np.argmax(s.margin))
            out.update(stable_throughout=s.stable_throughout, stability_margin_max=float(s.margin.max()),
                       stability_margin_time_s=float(s.time[k]), stability_points=len(s.time))
        out.update(self.comparison.scalars())
        out.update(self.band.scalars() if self.band is not None else {"draws": 0})
        return out


def _pearson(a, b) -> float:
    """Pearson r of the frames where both are finite (a measured series is NaN where unmeasured)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    both = np.isfinite(a) & np.isfinite(b)
    a, b = a[both], b[both]
    if a.size < 3 or np.std(a) == 0 or np.std(b) == 0:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


def _rigid_ratios(params) -> dict:
    """Figure 5.8's ratios for a person leaning as one rigid body, quasi-statically (small angle theta, upright
    heights z from the ankle): a joint at z_j carries ``g theta sum_{i above j} m_i (z_i - z_j)`` and the ankle
    ``g theta sum_i m_i z_i``; their ratio (``joint_rigid_ratio_<joint>_pitch``) is what the inverse dynamics'
    slopes tend to when the person sways about the ankle alone."""
    heights = np.cumsum([0.0] + [link.joint_to_joint[2] for link in params.links])  # joints, from the ankle
    masses = np.array([link.mass for link in params.links])
    coms = heights[:-1] + np.array([link.com[2] for link in params.links])
    ankle = float(masses @ coms)
    return {f"joint_rigid_ratio_{joint}_pitch": float(masses[k:] @ (coms[k:] - heights[k])) / ankle
            for k, joint in enumerate(JOINT_NAMES) if k > 0}


def _mean_insole_outlines(processed, frames, span) -> dict:
    """``{"left" | "right": (P, 2) m}``: each insole's outline (its foot frame,
    ``ProcessedTrial.left_insole_outline``) placed on the deck at the foot's mean pose over ``frames``, ankle and
    ankle-to-toe heading from the BVH as ``sysid.identification.measured_reaction`` places the insoles' centres
    of force (Appendix C draws "only the average value of their base of support outline"); none without them."""
    out = {}
    for k, side in enumerate(("left", "right")):
        outline = getattr(processed, f"{side}_insole_outline", None)
        toe = processed.joints.get(IPI_JOINT_MAP.resolve(f"{side[0].upper()}Toe"))
        if outline is None or toe is None:
            continue
        ankle = processed.ankles[span][frames][:, k].mean(axis=0)[None, :]
        tip = toe[span][frames].mean(axis=0)[None, :]
        try:
            out[side] = foot_to_ship(outline, ankle, foot_heading(ankle, tip))[0]
        except DataFormatError:  # toe over the ankle in plan view: no heading, no outline drawn
            continue
    return out


def _joint_moments_person(response, frames) -> dict:
    """``{joint: (K, 2) N m}``: inverse dynamics' joint moments of ``frames`` in person axes (roll, pitch).

    ``TrialResponse.joint_moments`` holds each joint's moment in its child link's frame L_k; ``R_PL_k``
    is the product of the Bryant rotations (``data_io.kinematics.bryant_rotation``) of the joints from
    the ankle up, so ``R_PL_k m_k`` is the moment in P, the rotation that puts the ankle's moment in P
    (``R_SP^T ankle_moment = R_PL_1 m_1``).
    """
    angles = np.zeros((len(frames), 12))
    angles[:, np.asarray(response.params.free, bool)] = response.positions[frames]
    angles = angles.reshape(len(frames), len(JOINT_NAMES), 3)
    R_PL = np.broadcast_to(np.eye(3), (len(frames), 3, 3))
    out = {}
    for k, joint in enumerate(JOINT_NAMES):
        R_PL = R_PL @ bryant_rotation(angles[:, k])
        m_P = np.einsum("nij,nj->ni", R_PL, response.joint_moments[frames, 3 * k:3 * k + 3])
        out[joint] = m_P[:, :2]
    return out


def compare_trial(processed, response, result, pivot=(0.0, 0.0)) -> TrialComparison:
    """Model (``result``, from :func:`sysid.identification.predict_response`, its ankle at ``pivot`` m (forward,
    left) from A, person axes) against the recording; the model's moments and CoM angles are seen from A
    (:mod:`sysid.posture`)."""
    frames = np.flatnonzero(response.valid)
    t0 = response.time[frames[0]]
    since = response.time[frames] - t0
    frames = frames[(since >= SETTLING) & (since <= result.time[-1] + 1e-9)]
    if frames.size < 2:  # the model fell within the settling time: nothing of the recording to compare with
        raise ParameterError(f"the simulated person fell {float(result.time[-1] - result.time[0]):.2f} s into "
                             f"{response.name}", name="controller",
                             expected=f"a law that stands past the first {SETTLING} s (the compared frames)")
    t = response.time[frames] - t0

    def sim(series):
        return np.column_stack([np.interp(t, result.time, series[:, k]) for k in range(series.shape[1])])

    R_SP = person_rotation(response.params.direction)
    front, left = R_SP[:, 0], R_SP[:, 1]
    # recorded angles, inertial and person frame, with the controller kernel's own definitions
    recorded = SensoryController(response.params).evaluate_batch(response.state[frames], response.ship[frames])
    # moments about A, person axes
    span = (processed.capture_time >= processed.ship.time[0]) & (processed.capture_time <= processed.ship.time[-1])
    com = processed.body_com.position[span][frames]  # m, ship axes from the AHRS
    model_person, model_inertial = com_angles_from_deck_point(result, pivot)
    moments = {"4BAR": sim(moment_about_deck_point(result, pivot)[:, :2]),
               "ID": ship_to_person(response.ankle_moment[frames], response.params.direction)[:, :2],
               "EXP": response.measured_moment[frames]}
    columns = sensory_output_slices()
    angles = {"4BAR": sim(model_inertial), "ACCEL": recorded[:, columns["acceleration_angles_inertial"]],
              "BVH": recorded[:, columns["com_angles_inertial"]]}
    person = {"4BAR": sim(model_person), "ACCEL": recorded[:, columns["acceleration_angles"]],
              "BVH": recorded[:, columns["com_angles"]]}
    correlations = {}
    for group, series, pairs in (("moment", moments, (("4BAR", "ID"), ("4BAR", "EXP"), ("ID", "EXP"))),
                                 ("angle", angles, (("4BAR", "ACCEL"), ("4BAR", "BVH"), ("BVH", "ACCEL"))),
                                 ("angle_person", person, (("4BAR", "ACCEL"), ("4BAR", "BVH"), ("BVH", "ACCEL")))):
        for a, b in pairs:
            for k, axis in enumerate(("roll", "pitch")):
                correlations[f"{group}_{a}_{b}_{axis}"] = _pearson(series[a][:, k], series[b][:, k])
    # Figures 5.8 and 5.18: inverse dynamics' knee, hip and neck moments against the ankle's, person axes
    joint_moments = _joint_moments_person(response, frames)
    free = dict(zip(DOF_NAMES, response.params.free))
    for joint in ("knee", "hip", "neck"):
        for k, axis in enumerate(("roll", "pitch")):
            if free[f"{joint}_{axis}"] and free[f"ankle_{axis}"]:
                correlations[f"joint_ID_ankle_{joint}_{axis}"] = _pearson(joint_moments["ankle"][:, k],
                                                                          joint_moments[joint][:, k])
    # Figure 5.2's normal forces: inverse dynamics and the load cell with the right insole
    forces = {"ID": response.reaction_force[frames, 2], "EXP": response.measured_normal_force[frames]}
    correlations["force_ID_EXP"] = _pearson(forces["ID"], forces["EXP"])
    # Figure 5.19's directions (section 5.8): the motions' statistics of every reading, then the as-written one
    ship = response.ship[frames][:, SHIP_ANGLES][:, :2]  # roll, pitch
    ship_person = np.column_stack((ship @ front[:2], ship @ left[:2]))
    motions = {}
    for what, angle in (("ship", ship_person), ("sway", angles["BVH"]), ("sway_person", person["BVH"])):
        for k, axis in enumerate(("roll", "pitch")):
            motions[f"{what}_rms_abs_{axis}_deg"] = float(np.degrees(np.sqrt(np.mean(angle[:, k] ** 2))))
            motions[f"{what}_sd_{axis}_deg"] = float(np.degrees(np.std(angle[:, k])))
            motions[f"{what}_range_{axis}_deg"] = float(np.degrees(np.ptp(angle[:, k])))
    written = trial_directions({**correlations, **motions}, "as_written")
    directions = {k: written[k] for k in ("ship", "correlation", "sway", "ship_vs_correlation", "ship_vs_sway")}
    # section 5.6's magnitudes (4BAR > ID > EXP): RMS about the mean of each moment; Figure 5.8's slopes
    for name, moment in moments.items():
        for k, axis in enumerate(("roll", "pitch")):
            y = moment[:, k][np.isfinite(moment[:, k])]
            motions[f"moment_rms_{name}_{axis}_Nm"] = float(np.std(y)) if y.size > 2 else float("nan")
    motions.update(_rigid_ratios(response.params))
    for joint in ("knee", "hip", "neck"):
        x, y = joint_moments["ankle"][:, 1], joint_moments[joint][:, 1]
        motions[f"joint_ID_slope_{joint}_pitch"] = (float(np.polyfit(x, y, 1)[0]) if free[f"{joint}_pitch"]
                                                    and np.std(x) > 0 else float("nan"))
    # the feet, CoM and CoF on the deck (ship axes, from the AHRS)
    name = IPI_JOINT_MAP.resolve
    joints = {k: v[span][frames][:, :2] for k, v in processed.joints.items()}
    M, F = response.ankle_moment[frames], response.reaction_force[frames]
    A = response.deck_point
    h = A[2] - processed.deck_height
    cof = A[:2] + centre_of_force(F, M, plane_height=-h)
    feet = {"left_ankle": joints[name("LFoot")], "right_ankle": joints[name("RFoot")],
            "left_toe": joints[name("LToe")], "right_toe": joints[name("RToe")], "com": com[:, :2], "cof": cof}
    if response.measured_cof is not None:
        feet["cof_EXP"] = response.measured_cof[frames]
    nav = processed.fault.astype(float)
    spliced = np.interp(response.time[frames], processed.ship.time, nav) > 0.0  # the NAV stands in (section 3.2)
    return TrialComparison(time=t, moments=moments, angles=angles, angles_person=person, correlations=correlations,
                           directions=directions, feet=feet, joint_moments=joint_moments, forces=forces,
                           motions=motions, direction_status=written["status"], nav_splice=spliced,
                           outlines=_mean_insole_outlines(processed, frames, span),
                           start_utc=getattr(processed, "start_utc", ""))


def subject_kind(study, subject: str, model: SubjectModel | None = None) -> str:
    """What kind of subject this is, for choosing a representative trial of each kind (the study figures):
    the ``kind`` of the balance block of the study's truth (``truth/<subject>.json``: ``model``,
    ``off_model``, ``independent``...) where the study has one, read for labelling only; else
    ``identified <error reference>`` from the identification; ``subject`` without either."""
    try:
        kind = study.subject_truth(subject)["balance"]["kind"]
        if isinstance(kind, str) and kind.strip():
            return kind.strip()
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        pass
    return f"identified {model.controller.error_reference}" if model is not None else "subject"


def judge_stability(result, controller, *, interval: float = STABILITY_INTERVAL):
    """The closed loop linearized every ``interval`` s along a simulated trial (section 5.7)."""
    return stability_along_trial(result, controller, interval=interval)


#: operating points along the printed-eq.-5.22 run of Figure 5.13 (it falls within seconds)
UNSTABLE_POINTS = 40


def printed_controller(controller):
    """The identified controller with eq. 5.22's h1 = 0 as printed (no ankle feedback): the unstable controller
    of Figure 5.13's check that the stability analysis flags instability before a fall (the README's
    corrections: with h1 = 0 the upright closed loop has two positive eigenvalues)."""
    return replace(controller, distribution=(0.0, *tuple(controller.distribution)[1:]))


def _simulate_one(key, subject, direction, processed, response, controller, stability_interval,
                  pivot=(0.0, 0.0), draws=None):
    result, rms = predict_response(response, controller, pivot=pivot)
    band = trial_band(response, processed, draws, pivot=pivot, threads=1) if draws is not None else None
    stability = unstable = None
    if stability_interval is not None:
        stability = judge_stability(result, controller, interval=stability_interval)
        bad = printed_controller(controller)
        run, _ = predict_response(response, bad, pivot=pivot)
        span = float(run.time[-1] - run.time[0])
        unstable = judge_stability(run, bad, interval=max(span / UNSTABLE_POINTS, 1e-3)) if span > 0 else None
    return TrialSimulation(key=key, subject=subject, direction=direction, result=result, rms=rms,
                           stability=stability, comparison=compare_trial(processed, response, result, pivot),
                           posture=posture_error(response, result, pivot), unstable=unstable, band=band)


def simulate_trials(models: Mapping, processed: Mapping, *, keys: Sequence[str] | None = None,
                    stability_interval: float | None = STABILITY_INTERVAL, workers: int = 2, progress=None,
                    failures: list | None = None, counts: TaskCounts | None = None) -> dict:
    """``{trial key: TrialSimulation}``: each trial (of ``keys``, default all) simulated with its subject's
    model and controller on its own recorded ship motion, judged (``stability_interval`` None: not) and
    compared with its recording. A trial whose task raised or whose worker died (:func:`run_tasks`) raises, or,
    when ``failures`` is a list, is left out and recorded there as a :class:`TrialFailure`."""
    keys = list(processed) if keys is None else list(keys)
    tasks = []
    for key in keys:
        subject = subject_of_key(key)
        model = models[subject]
        p = processed[key]
        tasks.append((key, subject, p.direction, p, model.responses[key], model.controller,
                      stability_interval, model.pivot, model.draws))
    out = {}
    for key, result in zip(keys, run_tasks(_simulate_one, tasks, workers=workers, progress=progress, labels=keys,
                                           counts=counts, errors="raise" if failures is None else "record")):
        if isinstance(result, LostTask):
            _failure_or_raise(TrialFailure(key, f"its worker died: {result.message}", lost=True), failures)
        elif isinstance(result, FailedTask):
            _failure_or_raise(TrialFailure(key, f"simulation failed: {result.message}"), failures)
        else:
            out[key] = result
    return out


def trial_record(sim: TrialSimulation, model: SubjectModel, stage: str) -> dict:
    """A trial's summary file (``trials/<key>.json``): the simulation's numbers, its subject's (``subject_*``,
    their warnings' codes in ``subject_warnings``), and the warnings that concern the trial (its own and
    its subject's, one line each, ``warnings``) with ``left_out_of_fit`` (:mod:`sysid.diagnostics`)."""
    subject = {f"subject_{k}": v for k, v in model.summary().items()
               if k not in ("subject", "warnings", "trials_left_out")}
    mine = model.trial_warnings(sim.key)
    return {**sim.summary(), "stage": stage, **subject,
            "subject_warnings": ";".join(sorted({w.code for w in model.warnings})),
            "warnings": " | ".join(w.line() for w in mine), "left_out_of_fit": sim.key in model.left_out}


def available_workers() -> int:
    """2, or fewer on a machine with one core."""
    return max(1, min(2, os.cpu_count() or 1))


# ---------------------------------------------------------------------------
# the output folder: written completely or not at all, reruns skip finished trials
# ---------------------------------------------------------------------------

#: the stages a run may stop after, in order (``report`` redraws from an output folder)
STAGES = ("process", "identify", "simulate", "stability", "study")


def _json_default(value):
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, (np.floating,)):
        return float(value)
    raise TypeError(f"{type(value).__name__} is not JSON")


def _write_json(path: Path, data) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1, default=_json_default) + "\n", encoding="utf-8")


#: significant digits of the run's own tables (processed.csv, failed.csv): clock offsets of 1e4-1e5 s keep
#: 0.1 us (six digits lost 0.05 s of them)
RUN_TABLE_DIGITS = 12
#: significant digits of the report's tables (trials.csv, statistics.csv): correlations and angles
REPORT_TABLE_DIGITS = 6


#: the optional exports of a simulated trial: ``opensim`` (OpenSim's files, `write_opensim_trial`) and
#: ``html`` (its Meshcat animation as one standalone page, `export_trial_html`)
EXPORTS = ("opensim", "html")


def trial_files(output: Path, key: str, stage: str, exports: Sequence[str] = ()) -> list[Path]:
    """The files a finished trial has in ``output`` after ``stage`` (with the `EXPORTS` asked for)."""
    files = [output / "trials" / f"{key}.json", output / "trials" / f"{key}.npz"]
    if stage == "study":
        files += [output / "pages" / f"{key}.png", output / "pages" / f"{key}.pdf"]
    if "opensim" in exports:
        files += [output / "opensim" / f"{key}{suffix}" for suffix in (".osim", ".mot", ".trc")]
    if "html" in exports:
        files += [output / "html" / f"{key}.html"]
    return files


def write_exports(tree: Path, key: str, result, exports: Sequence[str]) -> dict:
    """Write one simulated trial's `EXPORTS` into ``tree`` (``opensim/<key>.*``, ``html/<key>.html``); returns
    what `write_opensim_trial` says (``note``: why the external loads are missing, if they are)."""
    out = {}
    if "opensim" in exports:
        out = write_opensim_trial(result, tree / "opensim", key)
    if "html" in exports:
        out["html"] = export_trial_html(result, tree / "html" / f"{key}.html")
    return out


def _csv_rows(path: Path) -> list[dict]:
    """The rows of a CSV the pipeline wrote (none if there is no such file).

    Raises:
        DataFormatError: the file is not UTF-8 text, not CSV, or has no ``trial`` column, naming the file
            (and the line or the field): an earlier run's file that something else overwrote.
    """
    if not path.is_file():
        return []
    expected = "a CSV written by an earlier shipbalance run into this folder (remove it to start afresh)"
    reader = csv.DictReader(io.StringIO(read_text(path, expected), newline=""))
    try:
        rows = list(reader)
    except csv.Error as error:
        raise DataFormatError(f"not CSV ({error})", file=path, line=reader.line_num, expected=expected) from None
    if rows and "trial" not in (reader.fieldnames or ()):
        raise DataFormatError("no such column", file=path, line=1, field="trial", expected=expected)
    return [_current_names(row) for row in rows]


def _current_names(row: dict) -> dict:
    """``row`` (a trial's summary or table row from an earlier run's output) with the fields it names by an
    earlier name (``orientation_deg``: :data:`data_io.synthetic.study.TRIAL_COLUMN_ALIASES`) under their
    name now (``direction_deg``), so that a folder written before the rename reports and reruns as one written
    after."""
    if not any(old in row for old in TRIAL_COLUMN_ALIASES):
        return row
    return {TRIAL_COLUMN_ALIASES.get(k, k) if TRIAL_COLUMN_ALIASES.get(k, k) not in row else k: v
            for k, v in row.items()}


def _finished(output: Path, key: str, stage: str, processed: set, exports: Sequence[str] = ()) -> bool:
    """Whether ``output`` holds ``key``'s results of ``stage``: its row in ``processed.csv`` (``processed``, the
    trials that file lists; and its subject's ``subjects/<subject>.json`` for ``identify``), or its trial files
    from ``stage`` or a later one."""
    if stage in ("process", "identify") and key in processed and (
            stage == "process" or (output / "subjects" / f"{key.rsplit('_trial', 1)[0]}.json").is_file()):
        return True
    files = trial_files(output, key, stage, exports)
    if not all(f.is_file() for f in files):
        return False
    try:
        summary = json.loads(files[0].read_text(encoding="utf-8"))
    except (ValueError, RecursionError):  # not JSON, or not UTF-8: not finished (it is run again)
        return False
    done = summary.get("stage") if isinstance(summary, dict) else None
    return STAGES.index(done) >= STAGES.index(stage) if done in STAGES else False


def _merged_rows(earlier: Path, rerun, keys: Sequence[str], rows: Sequence[Mapping]) -> list[dict]:
    """``rows`` with the rows of an earlier run's CSV ``earlier`` for the trials not in ``rerun``, in ``keys``'
    order (a rerun that skips finished trials keeps their rows)."""
    kept = [row for row in _csv_rows(earlier) if row.get("trial") not in rerun]
    order = {k: i for i, k in enumerate(keys)}
    return sorted([*kept, *rows], key=lambda row: order.get(row["trial"], len(order)))


def _processed_row(key, p) -> dict:
    return {"trial": key, "direction_deg": float(np.degrees(p.direction)), "frames": len(p.capture_time),
            "capture_rate_hz": p.capture_rate, "ahrs_samples": len(p.ship.time),
            "ahrs_faulty_fraction": float(np.mean(p.fault)), "nav_offset_s": p.nav_offset, "stomp_time_s": p.stomp_time,
            **{f"offset_{k}_s": v for k, v in p.offsets.items()}}


#: the files a run writes at the top of its output folder (none of them may be a folder there)
OUTPUT_FILES = ("processed.csv", "failed.csv", "trials.csv", "statistics.csv", "table_5_4.csv", "summary.txt",
                "README.md")


def check_output_folder(output: Path) -> None:
    """Refuse an output folder that cannot be written (`data_io._files.check_output_folder` with the
    pipeline's own files, :data:`OUTPUT_FILES`)."""
    check_writable_folder(output, files=OUTPUT_FILES)


def check_output_apart(output: Path, study) -> None:
    """Refuse an output folder that is, is inside or contains the study's folder or one of its trial folders.

    Nothing may overwrite an input: a run writes ``trials.csv``, ``processed.csv`` and folders by the
    names a study uses. Paths are compared with their symbolic links resolved, so a link to the study
    folder is the study folder.

    Raises:
        ParameterError: naming ``OUTPUT_DIR`` and the input folder it overlaps.
    """
    out = Path(output).resolve()
    for folder in dict.fromkeys([Path(study.folder), *(Path(t.folder) for t in study.trials)]):
        source = folder.resolve()
        relation = ("is" if out == source else "is inside" if source in out.parents
                    else "contains" if out in source.parents else None)
        if relation:
            raise ParameterError(f"{str(output)!r} {relation} the input folder {str(folder)!r}, whose files it "
                                 "would overwrite", name="OUTPUT_DIR",
                                 expected="a folder apart from the study folder: neither it, inside it nor "
                                          "containing it")


def run_pipeline(study, output, *, stage: str = "study", workers: int = 2, force: bool = False,
                 error_reference: str = "identified", bootstrap: int = 200, delays=None,
                 stability_interval: float = STABILITY_INTERVAL, progress: bool = False,
                 exports: Sequence[str] = (), calibrate: int = CALIBRATION_REPLICATES, draws: int = DRAWS) -> dict:
    """Run the stages up to ``stage`` on ``study`` and write their outputs into ``output`` (module docstring).

    Everything is written into a temporary folder beside ``output`` and moved in when complete
    (:func:`publish`: a run killed at any point leaves ``output`` as it was or, once the move has begun,
    as the next run completes it; a new ``output`` is one rename). Trials whose files of this stage are in
    ``output`` already are skipped (their subjects not processed again) unless ``force``. Returns
    ``{"trials": [keys run], "skipped": [keys], "output": path, "failed": [TrialFailure], "tasks":
    TaskCounts}``: ``failed`` lists the trials left out (bad recordings, and those whose worker died,
    ``lost``), also in ``failed.csv``; ``tasks`` counts the pool's tasks (ok, failed, lost, retried).
    ``exports``: any of `EXPORTS` for each simulated trial (stages simulate and later; a finished trial
    without them is simulated again). ``calibrate``: resimulations of each subject's calibrated intervals
    (:func:`sysid.coverage.calibrated_gains`; 0: the block bootstrap's, which under-cover); ``draws``: draws of
    each subject's gains every trial is simulated with (:mod:`sysid.uncertainty`; 0: no bands).
    """
    if stage not in STAGES:
        raise ParameterError(f"stage {stage!r}", name="stage", expected=" or ".join(STAGES))
    exports = tuple(exports)
    if any(e not in EXPORTS for e in exports) or (exports and STAGES.index(stage) < 2):
        raise ParameterError(f"exports {exports!r} with stage {stage!r}", name="exports",
                             expected=f"any of {EXPORTS}, with a stage that simulates (simulate and later)")
    if STAGES.index(stage) >= 3:
        check_parameter(stability_interval, "stability_interval", 0.0, TIME_LIMIT, "s", low_open=True)
    output = Path(output)
    check_output_folder(output)
    study = open_study(study)
    check_output_apart(output, study)
    recover(output)  # an earlier run killed while moving its results in is completed first
    keys = [trial_key(t) for t in study.trials]
    processed_before = {row.get("trial") for row in _csv_rows(output / "processed.csv")}
    skipped = [] if force else [k for k in keys if _finished(output, k, stage, processed_before, exports)]
    todo = [k for k in keys if k not in skipped]
    subjects = sorted({t.subject for t in study.trials if trial_key(t) in todo})
    failures, counts = [], TaskCounts()
    if todo:
        compile_stage_kernels(stage, workers)

    def build(tree: Path) -> None:
        nonlocal todo
        bar = _progress_bar(progress, total=len(todo) * (1 + (STAGES.index(stage) >= 2)) + len(subjects)
                            * (STAGES.index(stage) >= 1))
        tick = (lambda label: bar.update(1)) if bar is not None else None
        processed = process_study(study, subjects=subjects, workers=workers, progress=tick, failures=failures,
                                  counts=counts) if todo else {}
        if STAGES.index(stage) >= 3:  # the linearizations' grid, bounded before identification starts
            for key, trial in processed.items():
                span = trial.ship.time[-1] - trial.ship.time[0]
                check_count(span / stability_interval + 1, "stability_interval", MAX_OPERATING_POINTS,
                            what=f"operating points along {key}",
                            limit_name="diagrams.studies.stability.MAX_OPERATING_POINTS")
        models = {}
        if STAGES.index(stage) >= 1 and processed:
            models = identify_study(processed, error_reference=error_reference, bootstrap=bootstrap,
                                    delays=delays, workers=workers, progress=tick, failures=failures,
                                    counts=counts, calibrate=calibrate, draws=draws)
            for subject, model in models.items():
                _write_json(tree / "subjects" / f"{subject}.json", model.summary())
                crash_point(f"wrote subjects/{subject}.json")
        if STAGES.index(stage) >= 2 and models:
            interval = stability_interval if STAGES.index(stage) >= 3 else None
            sims = simulate_trials(models, {k: processed[k] for k in todo if k in processed and
                                            subject_of_key(k) in models},
                                   stability_interval=interval, workers=workers, progress=tick, failures=failures,
                                   counts=counts)
            for key, sim in sims.items():
                (tree / "trials").mkdir(parents=True, exist_ok=True)
                np.savez_compressed(tree / "trials" / f"{key}.npz", **page_series(sim.comparison),
                                    **stability_series(sim.stability),
                                    **stability_series(sim.unstable, prefix="unstable_"),
                                    **(sim.band.series() if sim.band is not None else {}))
                _write_json(tree / "trials" / f"{key}.json",
                            {**trial_record(sim, models[sim.subject], stage),
                             "subject_kind": subject_kind(study, sim.subject, models[sim.subject])})
                if exports:
                    note = write_exports(tree, key, sim.result, exports).get("note")
                    if note:
                        sys.stderr.write(f"shipbalance: {key}: {note}\n")
                crash_point(f"wrote trials/{key}")
        failed_keys = {f.key for f in failures}
        todo = [k for k in todo if k in processed and k not in failed_keys]
        rerun = set(todo) | failed_keys  # an earlier run's rows of these are replaced
        write_table(tree / "processed.csv", _merged_rows(output / "processed.csv", rerun, keys,
                                                         [_processed_row(k, p) for k, p in processed.items()]),
                    digits=RUN_TABLE_DIGITS)
        failed = _merged_rows(output / "failed.csv", rerun, keys,
                              [{"trial": f.key, "error": f.message} for f in failures])
        if failed:
            write_table(tree / "failed.csv", failed, digits=RUN_TABLE_DIGITS)
        elif (output / "failed.csv").exists():
            (tree / "failed.csv").write_text("trial,error\n", encoding="utf-8")  # none fail any more
        crash_point("wrote processed.csv")
        if STAGES.index(stage) >= 2:  # the aggregates, over this run's trials and the earlier ones in output
            write_report(tree, also=output, keys=keys, pages=stage == "study")
            crash_point("wrote the report")
        if bar is not None:
            bar.close()

    publish(output, build)
    return {"trials": todo, "skipped": skipped, "output": output, "failed": failures, "tasks": counts}


def _progress_bar(enabled: bool, total: int):
    if not enabled:
        return None
    return tqdm(total=total, unit="task", desc="shipbalance", file=sys.stderr)


def publish(output, build: Callable[[Path], None]) -> None:
    """``build(tree)`` writes a run's outputs into a temporary folder ``tree``; they are then merged into
    ``output`` (:func:`data_io.folders.write_folder`, mode ``"merge"``: committed, moved file by file, each
    trial's files before the aggregates that summarise them). Killed before the commit, ``output`` is as it
    was; after, :func:`recover` (which every run calls first) completes the move."""
    write_folder(output, build, mode="merge", order=_commit_order, signature=_SIGNATURE)


#: the pipeline's lock files begin so (data_io.folders)
_SIGNATURE = "shipbalance run_pipeline"


def _commit_order(files: Sequence[str]) -> list[str]:
    """The output's files, relative: each trial's first, the aggregates that summarise them last."""
    per_trial = ("trials/", "pages/")
    return [f for f in files if f.startswith(per_trial)] + [f for f in files if not f.startswith(per_trial)]


def rewrite_report(output) -> None:
    """``shipbalance report``: the pages and aggregates of an output folder drawn again from its trial files,
    written as a run's are (:func:`publish`)."""
    output = Path(output)
    recover(output)
    publish(output, lambda tree: write_report(output, into=tree))


def _report_numbers() -> tuple[str, ...]:
    """The number fields of a trial summary that the report's pages and ``summary.txt`` draw."""
    pairs = [f"{group}_{a}_{b}_{axis}" for group, table in (("moment", _MOMENT_PAIRS), ("angle", _ANGLE_PAIRS))
             for a, b in table for axis in ("roll", "pitch")]
    directions = [f"direction_{k}_deg" for k in ("ship", "correlation", "sway", "ship_vs_correlation",
                                                 "ship_vs_sway")]
    return ("direction_deg", "fall_time_s", *pairs, *directions)


def read_trial_summary(path: Path) -> dict:
    """A trial summary (``trials/<key>.json``), checked for the fields the report draws.

    Raises:
        DataFormatError: the file is not UTF-8 JSON (line named), not a JSON object, or lacks one of
            the report's fields (``trial``, ``fell`` and the numbers of :func:`_report_numbers`) or has
            it of another type, naming the file and the field.
    """
    expected = "a trial summary (a JSON object) written by shipbalance simulate, stability or study"
    row = _current_names(read_json_object(path, expected))
    checks = [("trial", str, "a text"), ("fell", bool, "true or false")]
    checks += [(name, (int, float), "a number") for name in _report_numbers()]
    for name, kind, what in checks:
        value = row.get(name)
        if name not in row or not isinstance(value, kind) or (kind != bool and isinstance(value, bool)):
            raise DataFormatError("missing" if name not in row else f"{value!r} is not {what}", file=path,
                                  field=name, expected=f"{what} ({expected})")
    return row


def read_trials(output: Path, keys: Sequence[str] | None = None) -> list[dict]:
    """The trial summaries (``trials/<key>.json``) of an output folder, in ``keys``' order (default: by name),
    each checked by :func:`read_trial_summary`."""
    folder = Path(output) / "trials"
    paths = sorted(folder.glob("*.json")) if keys is None else [folder / f"{k}.json" for k in keys]
    return [read_trial_summary(p) for p in paths if p.is_file()]


def _value_text(row: Mapping, key: str) -> str:
    """``row[key]`` to three decimals, ``-`` when absent (an output written before the field)."""
    value = row.get(key)
    return f"{value:.3f}" if isinstance(value, (int, float)) and not isinstance(value, bool) else "-"


def _table_5_4_rows(rows: Sequence[Mapping], folders: Sequence[Path | None]) -> list[dict]:
    """``table_5_4.csv``: each trial's Table 5.4 (``diagrams.studies.stability.table_5_4``) from the stability
    arrays of its ``trials/<key>.npz`` (the first of ``folders`` that has it), the trial's name first; none for
    a trial run without the stability stage."""
    out = []
    for row in rows:
        key = str(row["trial"])
        for folder in folders:
            path = Path(folder) / "trials" / f"{key}.npz" if folder is not None else None
            if path is not None and path.is_file():
                analysis = analysis_from_series(read_page_series(path))
                if analysis is not None:
                    out += [{"trial": key, "direction_deg": row.get("direction_deg"), **entry}
                            for entry in table_5_4(analysis)]
                break
    return out


def write_report(source: Path, *, keys: Sequence[str] | None = None, also: Path | None = None, pages: bool = True,
                 into: Path | None = None, figures: bool = True) -> None:
    """Pages, ``trials.csv``, ``statistics.csv`` (the thesis' values beside, ``diagrams.studies.study_report``),
    ``table_5_4.csv``, ``summary.txt``, ``README.md`` (labels, columns, units) and the study figures from an
    output folder's trial files.

    Trial files are read from ``source`` and, for trials it lacks, from ``also`` (a rerun's earlier
    output); pages are drawn for the trials found in ``source`` (``pages`` False: none) into ``into``'s
    ``pages/``. Aggregates are
    written into ``into`` (default ``source``), each file atomically: the CSVs, the summary and the
    figures of :mod:`diagrams.studies.summary_figures` (``figures/``, over all the trials found; ``figures``
    False: not drawn).
    """
    source = Path(source)
    into = Path(into) if into is not None else source
    names = keys if keys is not None else sorted({p.stem for folder in (source, also) if folder is not None
                                                  for p in (Path(folder) / "trials").glob("*.json")})
    rows = []
    for key in names:
        for folder in (source, also):
            if folder is not None and (Path(folder) / "trials" / f"{key}.json").is_file():
                row = read_trials(folder, [key])[0]
                rows.append(row)
                if pages and folder == source:
                    (into / "pages").mkdir(parents=True, exist_ok=True)
                    write_page(read_page_series(source / "trials" / f"{key}.npz"), row, into / "pages" / key)
                break
    if not rows:
        return

    statistics = comparison_statistics(rows)
    write_table(into / "trials.csv", rows, digits=REPORT_TABLE_DIGITS)
    write_table(into / "statistics.csv", statistics, digits=REPORT_TABLE_DIGITS)
    table = _table_5_4_rows(rows, [source, also])
    write_table(into / "table_5_4.csv", table, digits=REPORT_TABLE_DIGITS)
    drawn = write_summary_figures(into, rows, trial_folders=[source, also]) if figures else []
    columns = {"trials.csv": list(dict.fromkeys(k for r in rows for k in r)),
               "statistics.csv": list(dict.fromkeys(k for r in statistics for k in r)),
               "table_5_4.csv": list(dict.fromkeys(k for r in table for k in r))}
    atomic_write(into / "README.md", [output_readme({k: v for k, v in columns.items() if v},
                                                    figures=[p.name for p in drawn],
                                                    representative=representative_trials(rows)).encode() + b"\n"])
    directions = [s for s in statistics if s["quantity"] in ("ship_vs_correlation", "ship_vs_sway")]
    lines = [f"{len(rows)} trials; Pearson r and directions per trial in trials.csv, Appendix C pages in pages/, "
             f"{len(drawn)} study figures of chapter 5 (Figures 5.2, 5.8, 5.10-5.19) in figures/; labels, columns "
             "and units in README.md; the thesis' values beside the package's in statistics.csv and table_5_4.csv",
             "section 5.8 (Figure 5.19), outliers removed by: " + directions[0]["rule"]]
    for s in directions:
        lines.append(f"  {s['quantity']} ({s['reading']}): mean {s['mean_deg']:.2f} deg, SD {s['sd_deg']:.2f} deg "
                     f"over {s['used']} of {s['trials']} trials ({s['outliers']} outliers {s['outlier_trials']}); "
                     f"thesis {s['thesis_mean_deg']:.2f} +/- {s['thesis_sd_deg']:.2f} deg over "
                     f"{s['thesis_trials']}")
    lines += _subject_lines([source, also], sorted({r.get("subject", subject_of_key(r["trial"])) for r in rows}))
    lines.append("Pearson r per trial; CoM angles (4BAR-ACCEL, 4BAR-BVH) from the INERTIAL vertical (Appendix C, "
                 "thesis Figure 5.10) and from the SHIP vertical (eq. 5.23, the package's Figure 5.16 beside)")
    lines.append(f"{'trial':<20} {'dir':>4} {'fell':>5} {'4BAR-BVH inertial':>18} {'4BAR-ACCEL inertial':>20} "
                 f"{'4BAR-ACCEL ship-vert':>21} {'4BAR-ID moment':>15} {'stable':>6} {'CoM mean err deg':>17} "
                 f"{'CoM sway RMS deg':>17}")
    lines.append(f"{'':<20} {'':>4} {'':>5} {'roll, pitch':>18} {'roll, pitch':>20} {'roll, pitch':>21} "
                 f"{'roll, pitch':>15}")
    for r in rows:
        mark = "*" if r.get("subject_identified") is False else " "
        lines.append(f"{r['trial'] + mark:<20} {r['direction_deg']:>4.0f} {str(r['fell']):>5} "
                     f"{r['angle_4BAR_BVH_roll']:>11.3f},{r['angle_4BAR_BVH_pitch']:>6.3f} "
                     f"{r['angle_4BAR_ACCEL_roll']:>13.3f},{r['angle_4BAR_ACCEL_pitch']:>6.3f} "
                     f"{_value_text(r, 'angle_person_4BAR_ACCEL_roll'):>14},"
                     f"{_value_text(r, 'angle_person_4BAR_ACCEL_pitch'):>6} "
                     f"{r['moment_4BAR_ID_roll']:>8.3f},{r['moment_4BAR_ID_pitch']:>6.3f} "
                     f"{str(r.get('stable_throughout', '-')):>6} "
                     f"{_number(r, 'mean_error_com_roll_deg'):>8},{_number(r, 'mean_error_com_pitch_deg'):>7} "
                     f"{_number(r, 'rms_com_roll_deg'):>9},{_number(r, 'rms_com_pitch_deg'):>7}")
    if any(r.get("subject_identified") is False for r in rows):
        lines.append("* its subject is not identified: what its trials are simulated with is said above")
    banded = [r for r in rows if isinstance(r.get("draws"), int) and r["draws"] > 0]
    if banded:
        lines.append("the gains' uncertainty carried forward (sysid.uncertainty): each trial simulated with draws of "
                     "its subject's gains; 95 % ranges over the draws of the simulated CoM sway (RMS about the mean, "
                     "ship vertical) beside the recorded, and of the predicted MIIs; the draws that fell or whose CoM "
                     "left the feet")
        lines.append(f"{'trial':<20} {'draws':>5} {'lost':>5} {'sway roll deg':>22} {'sway pitch deg':>22} "
                     f"{'MII/min':>12}")
        for r in banded:
            sway = [f"{_number(r, f'band_sway_{a}_deg_low')}-{_number(r, f'band_sway_{a}_deg_high')} "
                    f"({_number(r, f'recorded_sway_{a}_deg')})" for a in ("roll", "pitch")]
            lines.append(f"{r['trial']:<20} {r['draws']:>5} {_number(r, 'draws_lost_balance_fraction'):>5} "
                         f"{sway[0]:>22} {sway[1]:>22} "
                         f"{_number(r, 'band_mii_per_min_low') + '-' + _number(r, 'band_mii_per_min_high'):>12}")
    atomic_write(into / "summary.txt", ["\n".join(lines).encode() + b"\n"])


def _number(row: Mapping, name: str) -> str:
    value = row.get(name)
    return f"{value:.3f}" if isinstance(value, (int, float)) and not isinstance(value, bool) else "-"


def _interval_lines(row: Mapping) -> list[str]:
    """A subject summary's gains with their 95 % intervals, calibrated where they were (sysid.coverage), and
    what the draws of the bands came from."""
    calibrated = all(isinstance(row.get(f"calibrated_{q}"), (int, float)) and np.isfinite(row[f"calibrated_{q}"])
                     for q in ("roll_gain", "pitch_gain"))
    if calibrated:
        parts = [f"{q.split('_')[0]} gain {row[f'calibrated_{q}']:.0f} N m/rad [{row[f'calibrated_{q}_low']:.0f}, "
                 f"{row[f'calibrated_{q}_high']:.0f}]" for q in ("roll_gain", "pitch_gain")]
        text = "calibrated 95 % (parametric bootstrap by simulation): " + ", ".join(parts)
    elif row.get("controller_source") == "output_error":  # the intervals are the equation-error fit's, not theirs
        parts = [f"{q.split('_')[0]} gain [{row.get(f'{q}_low', np.nan):.0f}, {row.get(f'{q}_high', np.nan):.0f}]"
                 for q in ("roll_gain", "pitch_gain")]
        text = ("the equation-error fit's block-bootstrap 95 % intervals: " + ", ".join(parts)
                + " N m/rad; the simulated output-error gains have none")
    else:
        parts = [f"{q.split('_')[0]} gain {row.get(q, np.nan):.0f} N m/rad [{row.get(f'{q}_low', np.nan):.0f}, "
                 f"{row.get(f'{q}_high', np.nan):.0f}]" for q in ("roll_gain", "pitch_gain")]
        text = "block-bootstrap 95 % (sampling spread only; under-covers): " + ", ".join(parts)
    stable = row.get("draws_stable_fraction")
    draws = (f"; {row.get('draws', 0)} draws ({row.get('draws_source')}), upright closed loop stable in "
             f"{100 * stable:.0f} % of them" if isinstance(stable, (int, float)) and np.isfinite(stable)
             else f"; no draws ({row.get('draws_source', 'none')})")
    return [f"  {text}{draws}"]


def _subject_lines(folders, subjects) -> list[str]:
    """``summary.txt``'s lines on each subject: identified or not, and every warning (sysid.diagnostics), from
    ``subjects/<subject>.json`` in the first of ``folders`` that has it."""
    lines = []
    for subject in subjects:
        path = next((Path(f) / "subjects" / f"{subject}.json" for f in folders
                     if f is not None and (Path(f) / "subjects" / f"{subject}.json").is_file()), None)
        if path is None:
            continue
        row = read_json_object(path, "a subject summary written by shipbalance identify or study")
        warnings = row.get("warnings") if isinstance(row.get("warnings"), list) else []
        identified = row.get("identified", True) is not False
        if identified:
            state = "identified"
        elif row.get("controller_source") == "output_error":
            state = (f"NOT IDENTIFIED: its trials are simulated with gains fitted by output error to their sway "
                     f"(k1 {row.get('roll_gain', float('nan')):.0f}, k2 {row.get('pitch_gain', float('nan')):.0f} "
                     "N m/rad), which reproduce it and are not the person's gains")
        else:
            state = ("NOT IDENTIFIED: its trials are simulated with the point estimate for display only, not as a "
                     "prediction of the person")
        lines.append(f"{subject}: {state}; {len(warnings)} warning(s)")
        lines += _interval_lines(row)
        for w in warnings:
            if isinstance(w, dict):
                where = f"{w.get('subject', subject)} {w.get('trial', '')}".strip()
                lines.append(f"  WARNING {w.get('code')} ({where}): {w.get('message')}; {w.get('action')}")
    return lines
