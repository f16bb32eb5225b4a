"""Write a whole synthetic study: every subject's sessions, an index, a README and the truth apart.

:func:`write_study` writes a :class:`~data_io.synthetic.recipe.StudyRecipe`
to a folder, completely or not at all (into a temporary sibling folder,
renamed at the end), trials in parallel worker processes, with a progress
bar; the same recipe gives the same files whatever the number of workers
(a subject who falls in any trial is drawn again, all trials, with raised
gains: :func:`~data_io.synthetic.recipe.plan_session`). Each trial is
simulated by :func:`diagrams.studies.synthetic.sea_trial.generate_trial`;
its files, the folder's layout and its reading back are
:mod:`data_io.synthetic.study` (:func:`~data_io.synthetic.study.read_study`,
:func:`~data_io.synthetic.study.expand_study`).

With ``compress`` ``"xz"`` or ``"gz"`` every recording is stored compressed
(``ahrs.csv.xz``, :func:`data_io.synthetic.study.compress_file`).

A trial whose worker process dies (killed, out of memory) is run again alone
(:class:`diagrams.studies.tasks.TaskPool`); if it kills that worker too it is
lost: the other trials still run, the summary lists the lost ones and counts
the tasks (ok, failed, lost, retried), and no study is written (a study is
complete or absent).
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import json
import os
import shutil
import time
from pathlib import Path
from typing import Callable

import numpy as np
from tqdm import tqdm

from data_io.errors import ParameterError
from data_io.folders import write_folder
from data_io.frames import GRAVITY
from data_io.synthetic.recipe import StudyRecipe, plan_session, subject_name, trial_name
from data_io.synthetic.study import COMPRESSIONS, TRIAL_COLUMNS, compress_file, write_nav_logs, write_trial
from data_io.synthetic.subjects import link_properties
from diagrams.studies.synthetic.sea_trial import TRUTH_RATE, SubjectFell, generate_trial
from diagrams.studies.tasks import TaskCounts, TaskPool

__all__ = ["write_one_trial", "write_study"]

_SUFFIX = {"none": "", "gz": ".gz", "xz": ".xz"}


def write_one_trial(recipe: StudyRecipe, subject: int, attempt: int, trial: int, staging: str, compress: str) -> dict:
    """Generate one trial (``subject``, ``trial`` 1-based, gains of ``attempt``) and write it under ``staging``.

    The study's layout below ``staging`` (``subjectNN/trialNN/`` and
    ``truth/``), recordings compressed by ``compress``; what
    :func:`write_study` runs in its workers. Raises
    :class:`~diagrams.studies.synthetic.sea_trial.SubjectFell` when the subject falls.
    Returns the trial's row of the summary.
    """
    root = Path(staging)
    plan = plan_session(recipe, subject, attempt)
    spec = plan.trials[trial - 1]
    start = time.perf_counter()
    independent = plan.subject.balance.kind == "independent"
    if independent:
        # Drake where a trial is simulated: the process that writes a study's files never loads it
        from diagrams.studies.synthetic.independent.recordings import generate_independent_trial

        data = generate_independent_trial(plan, spec)  # raises SubjectFell
    else:
        data = generate_trial(plan, spec)  # raises SubjectFell
    name = subject_name(subject)
    paths = write_trial(data, root / name / trial_name(trial), root / "truth", f"{name}_{trial_name(trial)}",
                        bvh_decimals=recipe.motion_capture.decimals)
    for path in paths.values():
        compress_file(path, compress)
    return {"subject": name, "trial": trial, "direction_deg": float(np.degrees(spec.direction)),
            "folder": f"{name}/{trial_name(trial)}", "seconds": time.perf_counter() - start,
            "outside_stance": (sum(data.truth["samples_foot_unloaded"].values()) if independent
                               else data.truth["samples_outside_stance"]),
            "beyond_feet": data.truth["samples_xcom_outside"] if independent else data.truth["samples_beyond_feet"]}


def _finish_subject(recipe: StudyRecipe, subject: int, attempt: int, staging: Path, root: Path,
                    compress: str) -> None:
    """Move a subject's complete attempt into the study and add its NAV logs and subject truth."""
    name = subject_name(subject)
    plan = plan_session(recipe, subject, attempt)
    (root / "truth").mkdir(parents=True, exist_ok=True)
    shutil.move(str(staging / name), str(root / name))
    for path in (staging / "truth").glob(f"{name}_*"):
        shutil.move(str(path), str(root / "truth" / path.name))
    for path in write_nav_logs(plan, root / name / "nav"):
        compress_file(path, compress)
    if plan.subject.balance.kind == "independent":
        body = plan.subject.body
        subject_truth = {
            "subject": name, "attempt": attempt,
            "body": dataclasses.asdict(body), "balance": dataclasses.asdict(plan.subject.balance),
            "stature": body.stature, "mass": body.mass, "upright_com_height": body.upright_com_height,
            "mgh": body.mass * GRAVITY * body.upright_com_height,
            "segments": [dataclasses.asdict(seg) for seg in body.segments()],
            "session": {"epoch": plan.epoch.isoformat(), "sea": dataclasses.asdict(plan.sea),
                        "laptop_offset": plan.laptop_offset, "desktop_offset": plan.desktop_offset,
                        "nav_offset": plan.nav_offset, "insole_scales": list(plan.insole_scales),
                        "insole_stuck_sensels": [list(map(list, c.stuck))
                                                 for c in plan.trials[0].insole_calibrations]},
        }
        (root / "truth" / f"{name}.json").write_text(json.dumps(_plain(subject_truth), indent=1) + "\n",
                                                     encoding="utf-8")
        return
    props = link_properties(plan.subject.body)
    subject_truth = {
        "subject": name, "attempt": attempt,
        "body": dataclasses.asdict(plan.subject.body), "balance": dataclasses.asdict(plan.subject.balance),
        "stature": plan.subject.body.stature, "mass": props.total_mass,
        "upright_com_height": props.upright_com_height,
        "mgh": props.total_mass * GRAVITY * props.upright_com_height,
        "link_masses": props.masses.tolist(), "link_coms": props.coms.tolist(),
        "link_inertias_full": props.inertias.tolist(),
        "session": {"epoch": plan.epoch.isoformat(), "sea": dataclasses.asdict(plan.sea),
                    "laptop_offset": plan.laptop_offset, "desktop_offset": plan.desktop_offset,
                    "nav_offset": plan.nav_offset, "insole_scales": list(plan.insole_scales),
                    "insole_stuck_sensels": [list(map(list, c.stuck)) for c in plan.trials[0].insole_calibrations]},
    }
    (root / "truth" / f"{name}.json").write_text(json.dumps(subject_truth, indent=1) + "\n", encoding="utf-8")


def _readme(recipe: StudyRecipe, compress: str, summaries: list[dict], command: str | None) -> str:
    suffix = _SUFFIX[compress]
    trials = sum(len(s["trials"]) for s in summaries)
    lines = [
        "# A synthetic sea trial (generated, not recorded)",
        "",
        "Virtual subjects standing on a generated ship motion, balanced by the package's four-link model and",
        "sensory controller (or, for `off_model` subjects, by a delayed, noisy law unlike it; `independent`",
        "subjects are persons of their own: an eleven-body Drake MultibodyPlant whose feet touch the deck, balanced",
        "by Peterka's independent-channel controller, `diagrams.studies.synthetic.independent`), recorded by every",
        "instrument of the thesis' chapter 3 in the instruments' own file formats. Made by",
        "`diagrams.studies.synthetic` (`diagrams.studies.synthetic.study.write_study`); nothing here was measured.",
        "",
        f"- {recipe.subjects} subjects x {recipe.trials_per_subject} trials x {recipe.duration:g} s "
        f"({trials} trials), standing directions "
        f"{', '.join(f'{np.degrees(d):g}' for d in recipe.directions)} deg, cycled;",
        f"- balance: `{recipe.balance}`; independent subjects: "
        f"{', '.join(map(str, recipe.independent_subjects)) or 'none'}; seed {recipe.seed}; AHRS faults (subject, "
        f"trial): {', '.join(map(str, recipe.ahrs_faults)) or 'none'};",
        f"- recordings stored {'compressed (' + compress + ')' if compress != 'none' else 'plain'}; "
        "`data_io.synthetic.study.expand_study` writes a plain copy.",
        "",
        "Regenerate (the same recipe gives the same files):",
        "",
        "```",
        command or f"shipbalance-synth OUTPUT --seed {recipe.seed} --subjects {recipe.subjects} "
                   f"--trials {recipe.trials_per_subject} --duration {recipe.duration:g} --balance {recipe.balance}",
        "```",
        "",
        "The full recipe is `truth/recipe.json`.",
        "",
        "## Files",
        "",
        "| file | instrument | format | clock |",
        "|---|---|---|---|",
        f"| `subjectNN/trialNN/ahrs.csv{suffix}` | platform AHRS (Crossbow AHRS400), 100 Hz | CSV, units in the header "
        "(`data_io.instruments.ahrs_csv`): ZYX Euler angles (deg; yaw the magnetic heading), gyros (deg/s), specific "
        "force (g, gravity included), axes X forward, Y starboard, Z down; 0.01 deg, 0.01 deg/s, 0.1 mg (its 16-bit "
        "words) | the IMU laptop's seconds of day |",
        f"| `head_imu.csv{suffix}` | helmet IMU (Xsens), 100 Hz | CSV (`data_io.instruments.head_imu`): specific force "
        "(m/s^2), angular velocity (rad/s), sensor axes X forward, Y left, Z up, 0.01 m/s^2 and 0.001 rad/s; the "
        "stomp is a peak of Z | the AHRS's |",
        f"| `load_cell.csv{suffix}` | ATI six-axis under the left foot, 100 Hz | CSV (`data_io.instruments.load_cell`): "
        "deck reaction on the foot (N) and moment about the cell's origin (N m), instrument frame (135 deg about Z "
        "from the ship's, eq. 3.15), 0.01 N and 0.001 N m | the load-cell computer's seconds of day (`start_time_s`) |",
        f"| `left_insole.asf{suffix}`, `right_insole.asf{suffix}` | Tekscan F-Scan, 60 x 21, 100 Hz | Tekscan ASCII "
        "(`data_io.instruments.tekscan`), `UNITS Raw`: uncalibrated whole counts, a few stuck sensels | frames from the "
        "recording's start (both insoles one clock) |",
        f"| `motion_capture.bvh{suffix}` | iPi Studio (two Kinects), 30 Hz | BVH (`data_io.instruments.bvh`), cm and deg "
        "to 0.01, iPi's joint names (Table 3.2) and axes (X left, Y up, Z forward, Figure 3.13) | frames from the start |",
        f"| `subjectNN/nav/NAV_*.txt{suffix}` | the NAV unit, 10 Hz, logged continuously from "
        f"{recipe.instruments.nav.logged_margin / 60:g} minutes before the session to as long after it, in files "
        f"split at {recipe.instruments.nav.file_duration / 60:g}-minute windows of its clock | NMEA `$PSXN,23` (0.01 deg, "
        "0.01 m) with UTC time stamps (`data_io.instruments.seapath`) | the NAV logger's UTC |",
        "| `platform.json` | the experimenters' survey | positions (m, ship axes) relative to the AHRS | |",
        "| `trials.csv` | the protocol sheet | subject, trial, direction_deg (standing direction, deg from the bow, "
        "90 faces port), folder | |",
        "",
        "Each trial starts with a stomp of the left foot (thesis section 2.13.1) within its first 30 s: a peak in the",
        "head IMU's Z, the load cell's Fz, the left insole's sum and the left ankle's height. The AHRS's accelerometers",
        "are faulty for a stretch of the trials listed above (Figure 3.8); its angles are good there.",
        "",
        "## Truth (`truth/`; processing must not read it)",
        "",
        "`recipe.json`; per subject `subjectNN.json` (body, balance: gains k1, k2, rate factor, error reference,",
        "delay, noise and intrinsic damping of off-model subjects; m g h; link masses, CoMs, inertias; the session's",
        "sea, clocks, insole scales and stuck sensels); per trial `subjectNN_trialNN.json` (mass, gains, the model's",
        "links as simulated, O and the feet on the deck, every clock offset, the stomp's time on every clock, insole",
        "calibrations, the AHRS fault, the samples where the model's centre of pressure left the feet) and",
        f"`subjectNN_trialNN.npz{suffix}` (float32 on the true clock at {TRUTH_RATE:g} Hz over the recordings, each on a "
        "grid of a power of two far below what processing recovers (`diagrams.studies.synthetic.sea_trial.TRUTH_SERIES`",
        "and `TRUTH_RESOLUTION`): `time`, the model's joint angles `positions` (`position_names`) and their rates",
        "`velocities`, `joint_moments` (12: three per joint, child frames), the CoM `com_position` from O in the",
        "person's frame, the deck's `reaction_force` at O in the ship's frame). The link CoMs follow from the angles and",
        "the links (`data_io.synthetic.body_motion`), the ship's motion at O from the session's sea",
        "(`data_io.synthetic.recipe.SeaConditions`), each foot's load by statics from the reaction and the ankle's",
        "moment (`data_io.synthetic.deck_reaction`); `diagrams.studies.synthetic.sea_trial.generate_trial` makes it",
        "all again.",
        "",
        "An independent subject's truth is its own (`diagrams.studies.synthetic.independent.recordings`): per subject",
        "its body (de Leva's segments scaled to its stature and mass) and balance (`kind` `independent`: sensory",
        "weights, delay, PID gains, intrinsic stiffness and damping, motor noise, lean); per trial the samples",
        "where a foot was unloaded or Hof's extrapolated CoM left the base of support, and the series",
        "`INDEPENDENT_TRUTH_SERIES` (joint angles, CoM from the deck point D, each foot's contact force and",
        "centre of pressure, at 25 Hz). Such a person has no gains of eq. 5.27 to recover: it is judged by",
        "prediction.",
        "",
    ]
    return "\n".join(lines)


def write_study(folder: str | os.PathLike, recipe: StudyRecipe = StudyRecipe(), *, jobs: int = 1,
                compress: str = "none", progress: bool = True, overwrite: bool = False,
                command: str | None = None, trial_writer: Callable | None = None) -> dict:
    """Write the study of ``recipe`` into ``folder``, completely or not at all (module docstring).

    Args:
        folder: The study's folder (must not exist unless ``overwrite``).
        recipe: What to make.
        jobs: Worker processes (one trial each at a time); 1 runs here.
        compress: ``"none"``, ``"gz"`` or ``"xz"`` for the recordings.
        progress: Show a progress bar of trials (tqdm).
        overwrite: Replace an existing folder (only once the new one is complete).
        command: The command line to print in the README.
        trial_writer: A stand-in for :func:`write_one_trial` (same arguments; module-level, so that
            workers import it), for tests; None: :func:`write_one_trial`, looked up when called.

    Returns:
        A summary: seconds, per subject the trials written and the attempts it took; ``written`` (False
        when a trial was lost: nothing is written), ``lost`` (subject, trial, attempt and error of each
        trial whose worker died) and ``tasks`` (a :class:`~diagrams.studies.tasks.TaskCounts`).
    """
    if compress not in COMPRESSIONS:
        raise ParameterError(f"{compress!r}", name="compress", expected=" or ".join(COMPRESSIONS))
    folder = Path(folder)
    if folder.is_symlink():
        raise ParameterError(f"{str(folder)!r} is a symbolic link; the study is not written through links",
                             name="folder", expected="a new folder's name, or an existing folder with overwrite")
    if folder.exists() and not overwrite:
        raise FileExistsError(f"{folder} exists; choose another folder or overwrite it")
    start = time.perf_counter()
    outcome = {}

    def build(tree: Path) -> bool:
        scheduler = _run(recipe, tree, compress, max(1, int(jobs)), progress,
                         write_one_trial if trial_writer is None else trial_writer)
        outcome["summaries"] = sorted(scheduler.summaries, key=lambda s: s["subject"])
        outcome["scheduler"] = scheduler
        if scheduler.lost:  # the study would be incomplete: none is written
            return False
        _write_index(tree, recipe, compress, outcome["summaries"], command)
        return True

    written = write_folder(folder, build, mode="replace", signature="shipbalance write_study")
    summaries, scheduler = outcome["summaries"], outcome["scheduler"]
    return {"seconds": time.perf_counter() - start, "subjects": summaries, "written": written,
            "trials": sum(len(s["trials"]) for s in summaries), "lost": scheduler.lost,
            "tasks": scheduler.counts}


class _Scheduler:
    """Trials as tasks; a subject whose trial falls is run again, all its trials, with raised gains.

    Each attempt writes into a staging folder of its own, so that a late
    trial of an abandoned attempt can never mix with the next one; a
    subject's attempt moves into the study when all its trials are done.
    """

    def __init__(self, recipe: StudyRecipe, root: Path, compress: str, bar):
        self.recipe, self.root, self.compress, self.bar = recipe, root, compress, bar
        self.attempt = {s: 0 for s in range(1, recipe.subjects + 1)}
        self.done: dict[int, list] = {s: [] for s in self.attempt}
        self.summaries: list[dict] = []
        self.failures: dict[int, str] = {}
        self.lost: list[dict] = []  # trials whose worker died, alone too
        self.counts = TaskCounts()  # tasks by how they ended (a fall, which redraws the subject, is none)

    def staging(self, subject: int) -> Path:
        return self.root / ".staging" / f"{subject_name(subject)}-attempt{self.attempt[subject]}"

    def tasks(self, subject: int):
        return [(self.recipe, subject, self.attempt[subject], k, str(self.staging(subject)), self.compress)
                for k in range(1, self.recipe.trials_per_subject + 1)]

    def all_tasks(self):
        return [task for s in self.attempt for task in self.tasks(s)]

    def lost_trial(self, task, outcome) -> None:
        """Record a trial whose worker died (its subject's attempt cannot complete)."""
        _, subject, attempt, trial, _, _ = task
        self.counts.add(outcome)
        if attempt == self.attempt[subject]:
            self.lost.append({"subject": subject_name(subject), "trial": trial, "attempt": attempt,
                              "error": outcome.error})

    def finished(self, task, result=None, error=None):
        """Record a task's end; returns the tasks to submit next (a retry), or []."""
        _, subject, attempt, _, _, _ = task
        if attempt != self.attempt[subject]:
            return []  # an abandoned attempt's trial
        if error is not None:
            if not isinstance(error, SubjectFell):
                raise error
            self.failures[subject] = str(error)
            self.bar.update(-len(self.done[subject]))
            self.done[subject] = []
            self.attempt[subject] += 1
            if self.attempt[subject] >= self.recipe.max_attempts:
                raise SubjectFell(f"{subject_name(subject)} fell in all {self.recipe.max_attempts} attempts: {error}")
            return self.tasks(subject)
        self.done[subject].append(result)
        self.bar.update(1)
        if len(self.done[subject]) == self.recipe.trials_per_subject:
            _finish_subject(self.recipe, subject, attempt, self.staging(subject), self.root, self.compress)
            self.summaries.append({"subject": subject_name(subject), "attempt": attempt,
                                   "trials": sorted(self.done[subject], key=lambda t: t["trial"]),
                                   "failure_before": self.failures.get(subject)})
        return []


def _run(recipe, root: Path, compress, jobs, progress, trial_writer) -> _Scheduler:
    total = recipe.subjects * recipe.trials_per_subject
    bar = tqdm(total=total, unit="trial", desc="sea trials", disable=not progress)
    scheduler = _Scheduler(recipe, root, compress, bar)
    try:
        if jobs == 1:
            queue = scheduler.all_tasks()
            while queue:
                task = queue.pop(0)
                try:
                    result = trial_writer(*task)
                except SubjectFell as error:
                    abandoned = (task[1], task[2])
                    queue = [t for t in queue if (t[1], t[2]) != abandoned]
                    queue += scheduler.finished(task, error=error)
                    continue
                scheduler.counts.ok += 1
                queue += scheduler.finished(task, result=result)
        else:
            with TaskPool(trial_writer, jobs) as pool:
                tasks, keys = {}, itertools.count()  # a key per submission (finished ones leave ``tasks``)

                def submit(task):
                    key = next(keys)
                    tasks[key] = task
                    pool.submit(key, *task)

                for task in scheduler.all_tasks():
                    submit(task)
                for outcome in pool.outcomes():
                    task = tasks.pop(outcome.key)
                    if outcome.status == "lost":
                        scheduler.lost_trial(task, outcome)
                        continue
                    if not isinstance(outcome.exception, SubjectFell):
                        scheduler.counts.add(outcome)
                    for retry in scheduler.finished(task, result=outcome.value, error=outcome.exception):
                        submit(retry)
    finally:
        bar.close()
    shutil.rmtree(root / ".staging", ignore_errors=True)
    return scheduler


def _write_index(root: Path, recipe: StudyRecipe, compress: str, summaries: list[dict], command) -> None:
    (root / "README.md").write_text(_readme(recipe, compress, summaries, command), encoding="utf-8")
    survey = recipe.layout.survey(recipe.instruments.load_cell.depth)
    survey["compression"] = compress
    (root / "platform.json").write_text(json.dumps(survey, indent=1) + "\n", encoding="utf-8")
    with open(root / "trials.csv", "w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(list(TRIAL_COLUMNS))
        for summary in summaries:
            for t in summary["trials"]:
                writer.writerow([t["subject"], t["trial"], f"{t['direction_deg']:g}", t["folder"]])
    truth = root / "truth"
    truth.mkdir(exist_ok=True)
    (truth / "recipe.json").write_text(json.dumps(_plain(dataclasses.asdict(recipe)), indent=1) + "\n",
                                       encoding="utf-8")


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return value
