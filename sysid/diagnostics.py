"""Data the model cannot explain, said: the checks a subject's recordings pass before their gains are believed.

The identified model is a person standing on both feet, the deck pushing on their soles, balanced by
the law of eq. 5.27 (:mod:`sysid.identification`). Each check below finds recordings that contradict
that picture, and returns :class:`DataWarning` records that reach the subject's summary
(``subjects/<subject>.json``), ``summary.txt`` and the trials' rows; each says what was done:

- ``frequent_steps`` (:func:`step_warnings`): the motion capture's steps (a foot off its stance
  place, :func:`data_io.analysis.mii.stepping_mask` with the processing's margin) take more than
  :data:`STEP_FRACTION` of the trial. Those frames are already out of the fit (a stepping leg is not
  the model's); what is left is a person recovering from steps. Above :data:`DROP_FRACTION` the trial
  is left out of the fit.
- ``foot_pulling`` (:func:`foot_pull_mask`): a foot's measured normal force (the load cell under the
  left foot; the right insole calibrated by eq. 3.33) below ``-PULL_FRACTION m g``. A foot cannot pull
  on the deck (nothing holds it down), and the load cell's noise is 0.3 N RMS: such a reading is a
  foot the instruments or the processing got wrong (a lifted foot's tare, a stance the model's
  deck-reaction split puts outside the feet). Those frames are left out of the fit.
- ``cof_outside_feet`` (:func:`cof_outside_mask`): the inverse dynamics' centre of force on the deck
  (the reaction's centre of pressure, the pipeline's Figure-5.2 CoF) further than :data:`COF_MARGIN`
  outside the base of support measured from the motion capture
  (:func:`diagrams.studies.mii_criteria.capture_support`). The deck can push only where the feet
  touch it; the four-link model with fixed feet puts the centre elsewhere only when it does not
  describe the motion. Those frames are left out of the fit.
- ``mass_scatter`` (:func:`mass_warnings`): the per-trial medians of eq. 3.32's mass scatter by more
  than :data:`MASS_SCATTER` of their median (a person's mass does not change between trials; the
  bundled subjects' agree to 1-2 %). Above :data:`MASS_SCATTER_LIMIT` the subject is not identified:
  the mass scales m g h and every inertia, so the gains would mean nothing.
- ``implausible_mass`` (:func:`mass_warnings`): the mass and the BVH's stature give a body-mass index
  outside :data:`BODY_MASS_INDEX` (a mass wrong on every trial alike). The subject is not identified.
- ``large_residual`` (:func:`fit_warnings`): the fit leaves more than :data:`MISFIT_LIMIT` of the
  ship-explained ankle moment unexplained (``GainIdentification.misfit``, roll plus pitch): the law is
  not this person's. The subject is not identified.
- ``gains_undetermined`` (:func:`fit_warnings`): a gain, or its 95 % bootstrap interval, below m g h
  (no person stands with it; an interval may span zero): the recordings do not carry the gains. The
  subject is not identified.

A subject not identified is still simulated for the pages and figures, and everything written of them
says so (``identified: false`` in their summary and rows, the warnings and what was done in
``summary.txt``, the page's title). When the fit is what failed (``large_residual``,
``gains_undetermined``) the simulations use gains fitted by output error instead
(:func:`sysid.identification.refine_by_simulation`: the law that reproduces the fitted trials' sway;
``controller_source: output_error``): they predict the sway, and they are not the person's gains. When
the mass is what failed, the point estimate is simulated, for display only.

Every check is a small function of processed trials, responses or fits, so it can be tested on
constructed inputs (``tests/test_diagnostics.py``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import asdict, dataclass

import numpy as np

from data_io.analysis.mii import stepping_mask
from data_io.filtering import LOAD_CELL_CUTOFFS, lowpass
from data_io.frames import centre_of_force, person_rotation
from data_io.trial_processing import STEP_MARGIN
from diagrams.studies.mii_criteria import capture_support
from sysid.posture import PIVOT_LIMIT

__all__ = ["BODY_MASS_INDEX", "COF_MARGIN", "DROP_FRACTION", "DataWarning", "MASS_SCATTER", "MASS_SCATTER_LIMIT", "MISFIT_LIMIT",
           "PULL_FRACTION", "STEP_FRACTION", "WARN_FRACTION", "checked_response", "cof_outside_mask", "fit_warnings", "foot_pull_mask",
           "frame_warnings", "mass_warnings", "step_warnings"]

#: of the trial's frames inside a step (a foot off its stance place) above which steps are "frequent"
STEP_FRACTION = 0.15
#: of a trial's frames left out (steps, pulling feet, a centre of force outside the feet) above which the
#: trial is left out of the fit: less than half of it is the standing person the model is
DROP_FRACTION = 0.5
#: of the frames a check flags above which it is stated (fewer are left out without a word: a filter's edge)
WARN_FRACTION = 0.01
#: of the body weight m g a foot's normal force may read below zero before it counts as pulling
#: (the load cell's noise is 0.3 N RMS, the insole's calibration about 1 % of the weight)
PULL_FRACTION = 0.02
#: m outside the measured base of support the inverse dynamics' centre of force may lie (the base's own
#: uncertainty: the foot length from the BVH's toe joints, the width from Winter's ratio)
COF_MARGIN = 0.02
#: of the median mass the per-trial mass medians may spread (max - min) before it is stated
MASS_SCATTER = 0.10
#: ... and beyond which the subject is not identified
MASS_SCATTER_LIMIT = 0.25
#: kg/m^2, the body-mass indices a mass may give with the BVH's stature: beyond the extremes of adult
#: anthropometry (the WHO's severe thinness begins below 16, its obesity class III at 40)
BODY_MASS_INDEX = (13.0, 60.0)
#: of the ship-explained ankle moment the fit may leave unexplained (roll plus pitch) before the subject is
#: not identified
MISFIT_LIMIT = 0.5


@dataclass(frozen=True)
class DataWarning:
    """One finding the model cannot explain, where, how large, against what, and what was done."""

    code: str  # frequent_steps | foot_pulling | cof_outside_feet | mass_scatter | large_residual | gains_undetermined
    #           | pivot_outside_feet | calibrated_gains_undetermined | calibration_failed | fitted_laws_fall (sysid.pipeline)
    subject: str
    trial: str  # the trial's key, or "" for the subject's
    value: float  # the measured fraction (or ratio)
    threshold: float  # the limit it passed
    action: str  # "stated" | "frames left out of the fit" | "trial left out of the fit" | "subject not identified"
    message: str

    def as_dict(self) -> dict:
        return asdict(self)

    def line(self) -> str:
        where = f"{self.subject} {self.trial}".strip()
        return f"WARNING {self.code} ({where}): {self.message}; {self.action}"


def step_warnings(processed, subject: str) -> tuple[np.ndarray, list[DataWarning]]:
    """(F,) bool, the capture frames inside a step (with the processing's margin), and the warning when
    they are more than :data:`STEP_FRACTION` of the trial's frames."""
    mask = stepping_mask(processed.capture_time, processed.steps, margin=STEP_MARGIN)
    fraction = float(mask.mean()) if mask.size else 0.0
    steps = sum(1 for e in processed.steps if e.kind == "mii")
    minutes = (processed.capture_time[-1] - processed.capture_time[0]) / 60.0 if mask.size > 1 else 0.0
    out = []
    if fraction > STEP_FRACTION:
        action = "trial left out of the fit" if fraction > DROP_FRACTION else "stated (the steps' frames are out of the fit)"
        out.append(DataWarning("frequent_steps", subject, processed.name, fraction, STEP_FRACTION, action,
                               f"{steps} steps in {minutes:.1f} min take {fraction:.0%} of the trial (a foot off its "
                               f"stance place; the model stands on both feet)"))
    return mask, out


def foot_pull_mask(processed, response) -> tuple[np.ndarray, np.ndarray]:
    """((F,) bool, (F, 2) N): the response's frames where a foot's measured normal force is below
    ``-PULL_FRACTION m g``, and the two feet's forces (left: the load cell, low-passed at Table 3.4's
    cutoff; right: the measured total less it; NaN where unmeasured)."""
    cell = processed.load_cell
    left = np.interp(response.time, cell.time + processed.offsets["load_cell"],
                     lowpass(cell.force[:, 2], cell.sample_rate, LOAD_CELL_CUTOFFS.force_z), left=np.nan, right=np.nan)
    total = response.measured_normal_force
    right = (total - left) if total is not None else np.full(len(left), np.nan)
    forces = np.column_stack((left, right))
    limit = -PULL_FRACTION * response.params.total_mass * response.params.gravity
    with np.errstate(invalid="ignore"):
        return np.any(forces < limit, axis=1), forces


def cof_outside_mask(response, support) -> tuple[np.ndarray, np.ndarray]:
    """((F,) bool, (F, 2) m): the response's frames whose inverse-dynamics centre of force on the deck lies
    more than :data:`COF_MARGIN` outside ``support`` (a ``BaseOfSupportRectangle`` about A, person frame),
    and that centre from A in the person frame (the reaction ``F``, ``M`` about A, A ``support.ankle_height``
    above the deck, :func:`data_io.frames.centre_of_force`)."""
    cof_S = centre_of_force(response.reaction_force, response.ankle_moment, plane_height=-support.ankle_height)
    cof = cof_S[:, :2] @ person_rotation(response.params.direction)[:2, :2]
    x, y = cof[:, 0], cof[:, 1]
    m = COF_MARGIN
    with np.errstate(invalid="ignore"):
        outside = (x > support.toe + m) | (x < -support.heel - m) | (np.abs(y) > support.half_width + m)
    return outside | ~np.isfinite(cof).all(axis=1), cof


def frame_warnings(subject: str, trial: str, valid: np.ndarray, pulling: np.ndarray, outside: np.ndarray,
                   stepping_fraction: float = 0.0) -> tuple[np.ndarray, list[DataWarning], bool]:
    """(valid (F,) with the flagged frames left out, the warnings, whether the trial is left out of the fit).

    ``valid``: the response's frames the fit would use; ``pulling``, ``outside``: :func:`foot_pull_mask`'s
    and :func:`cof_outside_mask`'s flags; ``stepping_fraction``: of the trial in steps (already out of
    ``valid``). The trial is left out when what is flagged or stepping exceeds :data:`DROP_FRACTION`.
    """
    valid = np.asarray(valid, bool)
    n = max(int(valid.sum()), 1)
    out = []
    for code, flags, what in (("foot_pulling", pulling, "a foot's normal force below "
                               f"-{PULL_FRACTION:.0%} of the weight (a foot cannot pull on the deck)"),
                              ("cof_outside_feet", outside, f"the centre of force more than {100 * COF_MARGIN:.0f} cm "
                               "outside the measured base of support")):
        fraction = float(np.sum(flags & valid) / n)
        if fraction > WARN_FRACTION:
            out.append(DataWarning(code, subject, trial, fraction, WARN_FRACTION, "frames left out of the fit",
                                   f"{fraction:.0%} of the standing frames have {what}"))
    kept = valid & ~pulling & ~outside
    lost = 1.0 - kept.sum() / n
    dropped = (stepping_fraction + (1.0 - stepping_fraction) * lost) > DROP_FRACTION or not kept.any()
    if dropped:
        out = [DataWarning(w.code, w.subject, w.trial, w.value, w.threshold, "trial left out of the fit", w.message)
               for w in out]
    return kept, out, dropped


def mass_warnings(summary, subject: str, *, stature: float | None = None) -> list[DataWarning]:
    """The warnings of a ``MassSummary``: per-trial mass medians (``trial_medians``) spread by more than
    :data:`MASS_SCATTER` of the mass (``subject not identified`` above :data:`MASS_SCATTER_LIMIT`), and,
    with the ``stature`` (m, from the BVH), a body-mass index outside :data:`BODY_MASS_INDEX` (a mass
    eq. 3.32 got wrong on every trial alike, which no scatter shows; the subject is not identified)."""
    out = []
    if stature is not None and stature > 0:
        index = float(summary.mass / stature ** 2)
        low, high = BODY_MASS_INDEX
        if not low <= index <= high:
            out.append(DataWarning("implausible_mass", subject, "", index, low if index < low else high,
                                   "subject not identified",
                                   f"{summary.mass:.1f} kg at {stature:.2f} m is a body-mass index of {index:.1f} "
                                   f"kg/m^2, outside {low:g}-{high:g} (no adult of that stature)"))
    medians = np.asarray(summary.trial_medians, float)
    medians = medians[np.isfinite(medians)]
    if medians.size < 2:
        return out
    spread = float((medians.max() - medians.min()) / summary.mass)
    if spread <= MASS_SCATTER:
        return out
    action = "subject not identified" if spread > MASS_SCATTER_LIMIT else "stated"
    return out + [DataWarning("mass_scatter", subject, "", spread, MASS_SCATTER, action,
                              f"the trials' masses {', '.join(f'{m:.1f}' for m in medians)} kg spread by {spread:.0%} "
                              f"of the {summary.mass:.1f} kg used")]


def fit_warnings(fit, subject: str, mgh: float) -> list[DataWarning]:
    """The warnings of a ``GainIdentification``: a misfit above :data:`MISFIT_LIMIT`, a gain interval that
    reaches below ``mgh`` (N m/rad, m g h: no person stands on less) or spans zero, a pivot regressor's
    offset outside any foot (:data:`sysid.posture.PIVOT_LIMIT`)."""
    out = []
    if not np.isfinite(fit.misfit) or fit.misfit > MISFIT_LIMIT:
        out.append(DataWarning("large_residual", subject, "", float(fit.misfit), MISFIT_LIMIT,
                               "subject not identified",
                               f"the fitted law leaves {fit.misfit:.0%} of the ship-explained ankle moment unexplained"))
    for name in ("roll_gain", "pitch_gain"):
        low, high = fit.intervals.get(name, (np.nan, np.nan))
        if getattr(fit, name, mgh) < mgh:
            out.append(DataWarning("gains_undetermined", subject, "", float(getattr(fit, name)), float(mgh),
                                   "subject not identified",
                                   f"{name.replace('_', ' ')} {getattr(fit, name):.0f} N m/rad is below m g h "
                                   f"{mgh:.0f}: no person stands on it"))
        elif np.isfinite(low) and low < mgh:
            spans = low <= 0.0 <= high
            out.append(DataWarning("gains_undetermined", subject, "", float(low), float(mgh), "subject not identified",
                                   f"{name.replace('_', ' ')} {getattr(fit, name):.0f} N m/rad, 95 % interval "
                                   f"{low:.0f}..{high:.0f} {'spans zero' if spans else 'reaches below'} (m g h "
                                   f"{mgh:.0f}): the recordings do not carry the gain"))
    d = np.asarray(getattr(fit, "pivot_offset", (0.0, 0.0)), float)
    if not np.all(np.isfinite(d)) or np.any(np.abs(d) > PIVOT_LIMIT):
        out.append(DataWarning("pivot_outside_feet", subject, "", float(np.max(np.abs(d))), PIVOT_LIMIT,
                               "subject not identified",
                               f"the fitted pivot ({100 * d[0]:.0f}, {100 * d[1]:.0f}) cm (forward, left) from the "
                               f"ankles' midpoint is outside any foot (limit {100 * PIVOT_LIMIT:.0f} cm): the law "
                               "does not stand this person; simulated from a pivot inside the feet"))
    return out


def checked_response(processed, response, subject: str, key: str):
    """(``response`` with the frames the model cannot explain out of ``valid``, the warnings, whether the trial
    is left out of the fit): the checks of this module on one trial (``processed``, its ``ProcessedTrial``;
    ``response``, its ``TrialResponse``): steps, a foot pulling, a centre of force outside the measured
    base of support (no such check for a skeleton without toe joints)."""
    stepping, warnings = step_warnings(processed, subject)
    pulling, _ = foot_pull_mask(processed, response)
    try:
        outside, _ = cof_outside_mask(response, capture_support(processed))
    except (ValueError, KeyError):  # a skeleton without toe joints: no measured base of support, no check
        outside = np.zeros(len(response.time), bool)
    fraction = float(stepping.mean()) if stepping.size else 0.0
    kept, found, dropped = frame_warnings(subject, key, response.valid, pulling, outside, fraction)
    dropped = dropped or fraction > DROP_FRACTION
    if kept.any() and not np.array_equal(kept, response.valid):
        response = dataclasses.replace(response, valid=kept)
    return response, warnings + found, dropped
