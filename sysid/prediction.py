"""The pipeline judged by what it predicts: leave one trial out, predict it, and compare with two baselines.

A person who is not the model has no true gain of eq. 5.27 to recover, so the identification is
judged on trials it has not seen (:func:`leave_one_trial_out`): the subject is identified
(:func:`sysid.pipeline.identify_subject`, every check of :mod:`sysid.diagnostics`) from all their
trials but one, and the held-out trial is predicted from its first valid frame on its own recorded
ship motion by three models:

- ``identified``: the fitted law, its ankle at the identified pivot (the mean posture,
  :func:`sysid.identification.identify_mean_posture`);
- ``thesis``: the same model with Table 5.3's gains (:func:`sysid.identification.thesis_gains`, fitted
  on the same trials): what the identification's gains add over the thesis' method;
- ``graham``: Graham's rigid block (:mod:`diagrams.studies.mii_criteria`): a body that moves with the
  deck, so its CoM angle in the person's frame keeps the training trials' mean posture, its centre of
  force is the rigid body's ``-h (LoFE, LFE) / VFE`` from the point below that CoM, and its MIIs are
  Graham's tipping and sliding events (his published coefficients).

Each prediction is scored on the held-out trial's valid frames (:func:`score_prediction`):

- CoM-angle sway (person frame, seen from A, eq. 5.23): RMS of the difference with the means removed
  and Pearson r, per axis (a series that does not vary has r = 0: it predicts none of the sway);
- mean posture: the mean CoM angle's error;
- centre-of-force excursions: the RMS about its mean of the centre of force at the sole (person
  frame, from A), predicted against inverse dynamics' of the recording, and the RMS of their
  difference with the means removed;
- MII steps: the predicted events (the model's centre of force at the sole leaving the base of
  support measured from the motion capture, moved by the pivot, never by the held-out trial's own
  mean; Graham's events for the block) against the motion capture's MII-candidate steps, within
  :data:`diagrams.studies.mii_criteria.MII_WINDOW`: hits, misses, false alarms; both from
  :data:`sysid.pipeline.SETTLING` after the prediction's first frame, for every model (a simulation
  started from the recorded state, which is not on its law's trajectory, jolts its centre of force for
  a few frames, the stiffer the law the harder: a start transient, not a predicted interruption; the
  pipeline's comparisons skip the same settling).

:func:`person_scores` pools a person's held-out trials and says whether the identified model beats a
baseline: a smaller pooled sway RMS and no more MII errors (misses plus false alarms).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from data_io.frames import ship_to_person
from diagrams.studies.mii_criteria import (MII_REFRACTORY, MII_WINDOW, GrahamCriteria, capture_support,
                                           force_estimators, graham_events, match_events, observed_mii_steps,
                                           predicted_mii_events, sole_centre_of_force)
from sysid.identification import posture_error, predict_response, trial_response
from sysid.diagnostics import checked_response
from sysid.pipeline import SETTLING, identify_subject, run_tasks, subject_of_key
from sysid.posture import moment_about_deck_point

__all__ = ["MODELS", "Prediction", "leave_one_trial_out", "leave_one_trial_out_study", "person_scores", "rigid_block_prediction",
           "score_prediction"]

#: the predictions compared, the identified model first
MODELS = ("identified", "thesis", "graham")


@dataclass(frozen=True)
class Prediction:
    """One model's prediction of one held-out trial, scored (module docstring); angles rad, lengths m."""

    model: str
    trial: str
    fell: bool
    sway_rms: np.ndarray  # (2,) roll, pitch
    correlation: np.ndarray  # (2,)
    mean_error: np.ndarray  # (2,)
    recorded_sway: np.ndarray  # (2,) the recording's RMS about its mean
    dominant_axis: int  # 0 roll, 1 pitch: the axis the recording sways most on
    cof_excursion: np.ndarray  # (2,) x, y: predicted RMS about the mean
    recorded_cof_excursion: np.ndarray  # (2,)
    cof_error: np.ndarray  # (2,) RMS of predicted minus recorded, means removed
    hits: int
    misses: int
    false_alarms: int
    frames: int
    extra: dict = field(default_factory=dict)

    def row(self) -> dict:
        out = {"model": self.model, "trial": self.trial, "fell": self.fell, "frames": self.frames,
               "hits": self.hits, "misses": self.misses, "false_alarms": self.false_alarms}
        for name in ("sway_rms", "correlation", "mean_error", "recorded_sway"):
            scale = 1.0 if name == "correlation" else np.degrees(1.0)
            for k, axis in enumerate(("roll", "pitch")):
                out[f"{name}_{axis}" + ("" if name == "correlation" else "_deg")] = float(getattr(self, name)[k] * scale)
        for name in ("cof_excursion", "recorded_cof_excursion", "cof_error"):
            for k, axis in enumerate(("x", "y")):
                out[f"{name}_{axis}_m"] = float(getattr(self, name)[k])
        return out


def _cof_recorded(response, frames, ankle_height):
    d = response.params.direction
    return sole_centre_of_force(ship_to_person(response.ankle_moment[frames], d),
                                ship_to_person(response.reaction_force[frames], d), ankle_height=ankle_height)


def _excursions(predicted, recorded):
    p, r = predicted - predicted.mean(axis=0), recorded - recorded.mean(axis=0)
    return p.std(axis=0), r.std(axis=0), np.sqrt(np.mean((p - r) ** 2, axis=0))


def _mii_counts(predicted_starts, processed, span, window):
    observed = observed_mii_steps(processed, span=span)
    match = match_events(list(predicted_starts), [s.start for s in observed], window=window)
    return len(match.hits), len(match.misses), len(match.false_alarms)


def score_prediction(model: str, processed, response, result, pivot=(0.0, 0.0), *, support=None,
                     window: tuple = MII_WINDOW) -> Prediction:
    """A simulation of the held-out trial (``result`` of :func:`sysid.identification.predict_response` with
    ``pivot``) scored against its recording (module docstring). ``support``: the base of support, default
    :func:`diagrams.studies.mii_criteria.capture_support` of ``processed``."""
    support = capture_support(processed) if support is None else support
    posture = posture_error(response, result, pivot)
    frames = np.flatnonzero(response.valid)
    t0 = float(response.time[frames[0]])
    inside = frames[response.time[frames] - t0 <= result.time[-1]]
    # the model's centre of force at the sole, from A: its moment about A and its reaction, person frame
    M_A = moment_about_deck_point(result, pivot)
    F_P = ship_to_person(result.reaction_force, result.params.direction)
    pushing = bool(np.all(F_P[:, 2] > 0))  # a simulation that fell may have left the deck: no centre of force
    model_cof = (sole_centre_of_force(M_A, F_P, ankle_height=support.ankle_height) if pushing
                 else np.full((len(F_P), 2), np.nan))
    t = response.time[inside] - t0
    predicted = np.column_stack([np.interp(t, result.time, model_cof[:, k]) for k in (0, 1)])
    recorded = _cof_recorded(response, inside, support.ankle_height)
    excursion, recorded_excursion, cof_error = _excursions(predicted, recorded)
    events = predicted_mii_events(result, support, start=t0, offset=np.asarray(pivot, float)) if pushing else []
    settled = t0 + SETTLING  # the start transient left out (module docstring)
    hits, misses, false_alarms = _mii_counts([e.start for e in events if e.start >= settled], processed,
                                             (settled, t0 + float(result.time[-1])), window)
    rec_sway = posture["recorded_sway"]
    return Prediction(model=model, trial=response.name, fell=bool(result.fell), sway_rms=posture["sway_rms"],
                      correlation=np.nan_to_num(posture["correlation"], nan=0.0), mean_error=posture["mean_error"],
                      recorded_sway=rec_sway, dominant_axis=int(np.argmax(rec_sway)), cof_excursion=excursion,
                      recorded_cof_excursion=recorded_excursion, cof_error=cof_error, hits=hits, misses=misses,
                      false_alarms=false_alarms, frames=posture["frames"])


def rigid_block_prediction(processed, response, mean_posture, *, support=None, window: tuple = MII_WINDOW,
                           criteria: GrahamCriteria | None = None) -> Prediction:
    """Graham's rigid block's prediction of a held-out trial (module docstring).

    ``mean_posture``: (roll, pitch) rad, the CoM angle it keeps in the person's frame (the training
    trials' mean, seen from A); ``criteria``: default
    :meth:`~diagrams.studies.mii_criteria.GrahamCriteria.for_person` of the response's model with the
    base of support's ankle height. Its centre of force is the rigid body's from the point below its CoM,
    moved there from A by ``h tan(mean_posture)``.
    """
    support = capture_support(processed) if support is None else support
    params = response.params
    criteria = GrahamCriteria.for_person(params, ankle_height=support.ankle_height) if criteria is None else criteria
    frames = np.flatnonzero(response.valid)
    rec = response.com_angles[frames]
    mean_posture = np.asarray(mean_posture, float)
    sway = rec - rec.mean(axis=0)
    h = params.upright_com_height()
    below_com = np.array([h * np.tan(mean_posture[1]), -h * np.tan(mean_posture[0])])
    time = response.time[frames]
    estimators = force_estimators(response.ship[frames], criteria, direction=params.direction, time=time)
    predicted = estimators.rigid_centre_of_force + below_com
    recorded = _cof_recorded(response, frames, support.ankle_height)
    excursion, recorded_excursion, cof_error = _excursions(predicted, recorded)
    events = graham_events(estimators, min_separation=MII_REFRACTORY)
    settled = float(time[0]) + SETTLING  # as the models' (score_prediction)
    starts = sorted(e.start for kind in ("tipping", "sliding") for e in events[kind] if e.start >= settled)
    hits, misses, false_alarms = _mii_counts(starts, processed, (settled, float(time[-1])), window)
    rec_sway = rec.std(axis=0)
    return Prediction(model="graham", trial=response.name, fell=False, sway_rms=np.sqrt(np.mean(sway ** 2, axis=0)),
                      correlation=np.zeros(2), mean_error=mean_posture - rec.mean(axis=0), recorded_sway=rec_sway,
                      dominant_axis=int(np.argmax(rec_sway)), cof_excursion=excursion,
                      recorded_cof_excursion=recorded_excursion, cof_error=cof_error, hits=hits, misses=misses,
                      false_alarms=false_alarms, frames=int(len(frames)))


def _training_mean_posture(model) -> np.ndarray:
    """(2,) rad, the frame-weighted mean recorded CoM angle of the subject's fitted trials."""
    responses = [r for k, r in model.responses.items() if k not in model.left_out] or list(model.responses.values())
    angles = np.concatenate([r.com_angles[r.valid] for r in responses])
    return angles.mean(axis=0)


def _held_out_fold(trials: Mapping, subject: str, held: str, bootstrap: int, delays) -> dict:
    """One fold of :func:`leave_one_trial_out`: ``subject`` identified on ``trials`` less ``held``, and
    ``held`` predicted by the three models (module docstring)."""
    training = {k: p for k, p in trials.items() if k != held}
    model = identify_subject(training, subject, bootstrap=bootstrap, delays=delays, draws=0)  # no bands here
    p = trials[held]
    response, _, _ = checked_response(p, trial_response(p, model.params), subject, held)
    support = capture_support(p)
    predictions = {}
    result, _ = predict_response(response, model.controller, pivot=model.pivot)
    predictions["identified"] = score_prediction("identified", p, response, result, model.pivot, support=support)
    thesis = model.controller.replace(roll_gain=model.thesis_gains[0], pitch_gain=model.thesis_gains[1])
    result, _ = predict_response(response, thesis, pivot=model.pivot)
    predictions["thesis"] = score_prediction("thesis", p, response, result, model.pivot, support=support)
    predictions["graham"] = rigid_block_prediction(p, response, _training_mean_posture(model), support=support)
    return {"trial": held, "model": model, "predictions": predictions}


def leave_one_trial_out(processed: Mapping, subject: str, *, bootstrap: int = 50, delays=None,
                        workers: int = 1) -> list[dict]:
    """Per held-out trial of ``subject`` (``processed``: their ``{key: ProcessedTrial}``, two or more):
    ``{"trial", "model" (the SubjectModel fitted on the others), "predictions": {name: Prediction}}``; the
    folds on ``workers`` processes (:func:`sysid.pipeline.run_tasks`; the same results in any number)."""
    return leave_one_trial_out_study(processed, [subject], bootstrap=bootstrap, delays=delays,
                                     workers=workers)[subject]


def leave_one_trial_out_study(processed: Mapping, subjects, *, bootstrap: int = 50, delays=None,
                              workers: int = 1) -> dict:
    """``{subject: leave_one_trial_out(...)}`` for each of ``subjects`` with two or more trials in
    ``processed``, every subject's folds one pool of ``workers`` processes (the folds are independent: a
    subject identified on its other trials)."""
    tasks, owners = [], []
    for subject in subjects:
        trials = {k: p for k, p in processed.items() if subject_of_key(k) == subject}
        for held in trials if len(trials) >= 2 else ():
            tasks.append((trials, subject, held, bootstrap, delays))
            owners.append(subject)
    folds = run_tasks(_held_out_fold, tasks, workers=workers, labels=[t[2] for t in tasks])
    out = {subject: [] for subject in subjects}
    for subject, fold in zip(owners, folds):
        out[subject].append(fold)
    return out


def person_scores(held_out: list[dict]) -> dict:
    """A person's held-out trials pooled, per model: ``sway_rms_deg`` (RMS over trials and axes),
    ``sway_r`` (the median over trials of r on each trial's dominant axis), ``posture_error_deg`` (largest
    |mean error|), ``cof_error_m`` (RMS), MII ``hits``, ``misses``, ``false_alarms``, ``hit_rate`` (NaN
    without observed steps), ``falls``; and ``beats_thesis``, ``beats_graham``: the identified model's sway
    RMS smaller and its MII errors (misses + false alarms) no more than the baseline's."""
    scores = {}
    for name in MODELS:
        rows = [h["predictions"][name] for h in held_out]
        sway = np.concatenate([r.sway_rms for r in rows])
        hits, misses = sum(r.hits for r in rows), sum(r.misses for r in rows)
        scores[name] = {
            "sway_rms_deg": float(np.degrees(np.sqrt(np.mean(sway ** 2)))),
            "sway_r": float(np.median([r.correlation[r.dominant_axis] for r in rows])),
            "posture_error_deg": float(np.degrees(max(np.max(np.abs(r.mean_error)) for r in rows))),
            "cof_error_m": float(np.sqrt(np.mean(np.concatenate([r.cof_error for r in rows]) ** 2))),
            "cof_excursion_m": float(np.sqrt(np.mean(np.concatenate([r.cof_excursion for r in rows]) ** 2))),
            "recorded_cof_excursion_m": float(np.sqrt(np.mean(np.concatenate([r.recorded_cof_excursion
                                                                              for r in rows]) ** 2))),
            "hits": hits, "misses": misses, "false_alarms": sum(r.false_alarms for r in rows),
            "hit_rate": hits / (hits + misses) if hits + misses else float("nan"),
            "falls": sum(r.fell for r in rows)}
    ours = scores["identified"]
    errors = {name: s["misses"] + s["false_alarms"] for name, s in scores.items()}
    for name in ("thesis", "graham"):
        scores[f"beats_{name}"] = bool(ours["sway_rms_deg"] < scores[name]["sway_rms_deg"]
                                       and errors["identified"] <= errors[name])
    return scores
