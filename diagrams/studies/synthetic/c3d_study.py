"""A synthetic study whose trials are C3D files (markers and force plates), with its truth.

`write_c3d_study` writes the folder layout of `diagrams.studies.synthetic.study.write_study`
(``trials.csv``, ``platform.json``, ``subjectNN/trialNN/``, ``subjectNN/nav/``, ``truth/``) with, in each
trial folder, the AHRS and head IMU files and ``motion_capture.c3d``
(`data_io.synthetic.c3d_trial.write_c3d_trial`) in place of the BVH, the load cell and the insoles: the
same generated trials (`generate_trial`, the recipe's seeds), written as a lab using C3D would record
them, so that the C3D path through `data_io.trial_processing.process_trial` and the identification can be
checked against the truth and against the same trials' BVH path.
"""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path
from typing import Sequence

import numpy as np

from data_io.synthetic.c3d_trial import write_c3d_trial
from data_io.synthetic.recipe import StudyRecipe, plan_session, subject_name, trial_name
from data_io.synthetic.study import write_nav_logs, write_trial
from data_io.synthetic.subjects import link_properties
from diagrams.studies.synthetic.sea_trial import generate_trial

__all__ = ["write_c3d_study"]


def write_c3d_study(recipe: StudyRecipe, folder: str | Path, *, subjects: Sequence[int] | None = None,
                    trials: Sequence[int] | None = None, attempt: int = 0) -> Path:
    """Write ``recipe``'s ``subjects`` (1-based, default all) and ``trials`` (1-based, default all) as C3D
    trials into ``folder`` (module docstring); the subjects' gains of ``attempt``. Returns the folder."""
    root = Path(folder)
    root.mkdir(parents=True, exist_ok=True)
    rows = []
    for subject in subjects or range(1, recipe.subjects + 1):
        plan = plan_session(recipe, subject, attempt)
        name = subject_name(subject)
        for k in trials or range(1, len(plan.trials) + 1):
            spec = plan.trials[k - 1]
            data = generate_trial(plan, spec)
            trial_folder = root / name / trial_name(k)
            paths = write_trial(data, trial_folder, root / "truth", f"{name}_{trial_name(k)}",
                                bvh_decimals=recipe.motion_capture.decimals)
            write_c3d_trial(trial_folder, data.recordings["motion_capture"], data.recordings["force_plates"],
                            recipe.layout.motion_capture_point())
            for stream in ("motion_capture", "load_cell", "left_insole", "right_insole"):
                paths[stream].unlink()  # the C3D holds them
            rows.append({"subject": name, "trial": k, "direction_deg": float(np.degrees(spec.direction)),
                         "folder": f"{name}/{trial_name(k)}"})
        write_nav_logs(plan, root / name / "nav")
        props = link_properties(plan.subject.body)  # the subject's truth: what identification should find
        (root / "truth" / f"{name}.json").write_text(json.dumps(
            {"subject": name, "attempt": attempt, "balance": dataclasses.asdict(plan.subject.balance),
             "stature": plan.subject.body.stature, "mass": props.total_mass}, indent=1) + "\n", encoding="utf-8")
    survey = recipe.layout.survey(recipe.instruments.load_cell.depth)
    (root / "platform.json").write_text(json.dumps(survey, indent=1) + "\n", encoding="utf-8")
    with open(root / "trials.csv", "w", newline="", encoding="utf-8") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return root
