"""The study's aggregate tables beside the thesis' numbers, and the README every output folder carries.

:func:`comparison_statistics` turns the trial summaries (``trials/<key>.json``, the rows of
``trials.csv``) into the rows of ``statistics.csv``: section 5.8's direction statistics under each
reading (:mod:`diagrams.studies.directions`), Figure 5.8's joint-to-ankle ratios, the majorities of
Figures 5.16-5.17, section 5.6's moment magnitudes (4BAR > ID > EXP) and Table 5.4's verdict, each row
with the package's ``value`` and the thesis' ``thesis_value`` (or ``thesis_low``-``thesis_high``) in
columns beside it, the thesis' source and a one-line ``note`` on the difference.
:func:`output_readme` writes the folder's ``README.md``: what 4BAR, ACCEL, ID, EXP and BVH are, every
column of the tables it is given with its unit (:func:`describe_column`), and the files.

Reads nothing but its arguments; the pipeline (:mod:`sysid.pipeline`) writes the files.
"""

from __future__ import annotations

import re
from typing import Mapping, Sequence

import numpy as np

from diagrams.studies.directions import CORRELATION_FLOOR, CORRELATION_TIE, READINGS, direction_statistics, row_value
from diagrams.studies.thesis_values import CLAIMS, JOINT_MOMENT_RATIOS, MAJORITY_THRESHOLDS

__all__ = ["LABELS", "comparison_statistics", "describe_column", "output_readme"]

#: what the series' labels mean (Appendix C's, with the package's points and frames, sysid.pipeline)
LABELS = {
    "4BAR": "the four-link inverted pendulum model simulated on the trial's recorded ship motion with the "
            "subject's identified model and controller (the thesis' '4BAR')",
    "ACCEL": "the total acceleration vector (gravity minus the deck's acceleration at A, eqs. 5.15-5.16): its "
             "roll and pitch angles",
    "ID": "inverse dynamics of the recorded (BVH) motion reduced to the four links: the deck's reaction moment "
          "about A and the joint moments",
    "EXP": "measured: the load cell (left foot) and the calibrated right insole, their normal force at the "
           "insoles' centre of force, as a moment about A ((q - A) x F_n); no shear or free moment",
    "BVH": "the recorded motion capture: the CoM (Winter's segments) seen from A",
    "A": "the ankles' midpoint, the model's ankle: every moment is about it",
    "person axes": "roll about the person's front axis, pitch about their left (frame P, the standing direction "
                   "turned about the deck's normal)",
    "inertial vertical": "angles from gravity's vertical (Appendix C's CoM angles; 'angle_*' columns)",
    "ship vertical": "angles from the deck's normal (eq. 5.23, the controller's; 'angle_person_*' columns)",
}

_AXIS = r"(roll|pitch)"
_NAME = r"(4BAR|ID|EXP|ACCEL|BVH)"
#: (regular expression of a column, its description with unit); the first that matches describes it
_COLUMNS = [
    (r"trial", "the trial's name, <subject>_trial<k>"),
    (r"subject", "the subject's name"),
    (r"trial_start_utc", "the trial's first motion-capture frame, UTC date and time from the NAV's clock "
                         "(Appendix C's page heading; empty without a NAV)"),
    (r"subject_kind", "the kind of subject (the study truth's balance kind: model, off_model, independent...; "
                      "else 'identified <error reference>'): the representative trials are one per kind"),
    (r"direction_deg", "standing direction from the bow about the deck's normal (deg; 90 faces port)"),
    (r"fell", "whether the simulation fell (true/false)"),
    (r"fall_time_s", "time of the fall from the simulation's start (s; empty/NaN if none)"),
    (r"simulated_s", "simulated span (s)"),
    (r"rms_com_(roll|pitch)_deg", "RMS of simulated minus recorded CoM angle, ship vertical, person axes (deg)"),
    (r"stable_throughout", "every eigenvalue's real part negative at every operating point (true/false)"),
    (r"stability_margin_max", "largest real part of any eigenvalue along the trial (1/s; negative: stable)"),
    (r"stability_margin_time_s", "when that largest real part occurred (s from the start)"),
    (r"stability_points", "operating points linearized (count; every 0.5 s by default)"),
    (rf"moment_{_NAME}_{_NAME}_{_AXIS}", "Pearson r of the two reaction moments about A, person axes (-)"),
    (rf"angle_{_NAME}_{_NAME}_{_AXIS}", "Pearson r of the two CoM/acceleration angles FROM THE INERTIAL VERTICAL, "
                                        "person axes (Appendix C's tables, the thesis' Figure 5.10) (-)"),
    (rf"angle_person_{_NAME}_{_NAME}_{_AXIS}", "Pearson r of the two angles FROM THE SHIP'S VERTICAL (eq. 5.23), "
                                               "person axes (-)"),
    (r"joint_ID_ankle_(knee|hip|neck)_" + _AXIS, "Pearson r of inverse dynamics' ankle moment and that joint's, "
                                                 "person axes (Figure 5.18) (-)"),
    (r"joint_ID_slope_(knee|hip|neck)_pitch", "least-squares slope of that joint's pitch moment on the ankle's, "
                                              "inverse dynamics (Figure 5.8) (-)"),
    (r"joint_rigid_ratio_(knee|hip|neck)_pitch", "the same ratio for the subject's model leaning as one rigid "
                                                 "body, quasi-statically (-)"),
    (r"force_ID_EXP", "Pearson r of inverse dynamics' and the instruments' deck normal force (Figure 5.2) (-)"),
    (rf"moment_rms_{_NAME}_{_AXIS}_Nm", "RMS about the mean of that reaction moment about A, person axes (N m; "
                                        "section 5.6's magnitudes)"),
    (r"direction_(ship|correlation|sway)_deg", "section 5.8 as written: that point's direction atan2(pitch, roll) "
                                               "(deg; 0 all roll, 90 all pitch)"),
    (r"direction_ship_vs_(correlation|sway)_deg", "section 5.8 as written: angle between the two directions (deg)"),
    (r"direction_status", "the as-written correlation point: tracking, degenerate (roll and pitch r within "
                          f"{CORRELATION_TIE:g}), anti_phase (both r < 0), mixed (one r < -{CORRELATION_FLOOR:g}), "
                          f"undefined (|r| < {CORRELATION_FLOOR:g})"),
    (r"(ship|sway|sway_person)_rms_abs_" + _AXIS + "_deg",
     "RMS of the angle itself, mean included ('RMS absolute'), person axes (deg): ship = the ship's roll and "
     "pitch turned into person axes; sway = BVH CoM angle from the inertial vertical; sway_person = from the "
     "ship's vertical"),
    (r"(ship|sway|sway_person)_sd_" + _AXIS + "_deg", "the same angle's RMS about its mean (deg)"),
    (r"(ship|sway|sway_person)_range_" + _AXIS + "_deg", "the same angle's range, max - min, over the trial (deg)"),
    (r"stage", "the last pipeline stage that wrote the trial"),
    (r"subject_(.+)", "the subject's identification (subjects/<subject>.json, same field without 'subject_'; "
                      "gains N m/rad with 95 % intervals _low/_high, thesis_* = Table 5.3's method)"),
    # statistics.csv
    (r"quantity", "what the row compares (statistics.csv)"),
    (r"reading", "which reading of the thesis' definition (section 5.8: as_written, as_written_unscaled, "
                 "about_mean_person) or the package's statistic the row is"),
    (r"unit", "the unit of value, thesis_value, mean_deg..."),
    (r"trials", "trials the row is over (count)"),
    (r"used", "trials used after those without a direction and the outliers are left out (count)"),
    (r"outliers", "trials dropped by the outlier rule (count)"),
    (r"value", "the package's value (unit column)"),
    (r"thesis_value", "the thesis' value (unit column; empty where it gives a range)"),
    (r"thesis_low|thesis_high", "the thesis' range (unit column)"),
    (r"(mean|sd|median)_deg", "the package's mean, SD (ddof 1), median over the trials used (deg)"),
    (r"thesis_(mean|sd)_deg", "the thesis' mean and SD (deg)"),
    (r"thesis_trials|thesis_outliers", "the thesis' trial count and outliers removed (count)"),
    (r"thesis_source", "where in the thesis the value is printed"),
    (r"note", "one line on how the package's value stands to the thesis' and why"),
    (r"rule", "the outlier rule"),
    (r"(outlier|degenerate|anti_phase|mixed|undefined)_trials", "the trials of that kind, left out (names)"),
    # table_5_4.csv
    (r"rank", "the branch's rank by mean real part (table_5_4.csv)"),
    (r"branch", "the tracked eigenvalue branch (index)"),
    (r"pair", "its complex-conjugate branch (itself if real)"),
    (r"(mean|min|max)_(re|im)", "mean, min, max of the branch's real or imaginary part along the trial (1/s)"),
    (r"rms_im", "RMS of the imaginary part, signed by its mean (Table 5.4's second column) (1/s)"),
    (r"thesis_(mean_re|rms_im|min_re|min_im|max_re|max_im)", "Table 5.4's row of the same rank by mean real part "
                                                            "(1/s; a 0 deg case of the thesis' own subject)"),
    (r"stable", "the branch's real part negative throughout (true/false)"),
]


def describe_column(name: str) -> str | None:
    """The README's description of a table column (with its unit), None for a column it does not know."""
    for pattern, text in _COLUMNS:
        if re.fullmatch(pattern, name):
            return text
    return None


def _finite(values) -> np.ndarray:
    values = np.asarray(values, float)
    return values[np.isfinite(values)]


def comparison_statistics(rows: Sequence[Mapping]) -> list[dict]:
    """The rows of ``statistics.csv`` (module docstring), section 5.8's first, ``as_written`` first."""
    rows = list(rows)
    out = []
    for s in direction_statistics(rows):
        out.append({**s, "value": s["mean_deg"], "thesis_value": s["thesis_mean_deg"]})
    # Figure 5.8: the joints' share of the ankle's pitch moment
    for joint, thesis in JOINT_MOMENT_RATIOS.items():
        slopes = _finite([row_value(r, f"joint_ID_slope_{joint}_pitch") for r in rows])
        rigid = _finite([row_value(r, f"joint_rigid_ratio_{joint}_pitch") for r in rows])
        if not slopes.size:
            continue
        value = float(np.median(slopes))
        inside = thesis.low - 1e-12 <= value <= thesis.high + 1e-12
        note = (f"{'inside' if inside else 'outside'} the thesis' range; one rigid body's statics gives "
                f"{np.median(rigid):.2f} for these subjects' models (the slope a person swaying about the ankle "
                "alone tends to): the ratio is set by the mass above the joint and its height, so people of "
                "other proportions, or swaying at the hip, differ") if rigid.size else \
            f"{'inside' if inside else 'outside'} the thesis' range"
        out.append({"quantity": f"figure_5_8_{joint}_to_ankle_pitch", "reading": "median over trials", "unit": "-",
                    "trials": int(slopes.size), "used": int(slopes.size), "value": value,
                    "thesis_low": thesis.low, "thesis_high": thesis.high, "thesis_source": thesis.source,
                    "note": note})
    # Figures 5.16-5.17: the majorities the thesis names
    for quantity, claim, keys in (
            ("figure_5_16_fraction_r_above", "figure_5_16",
             {"inertial vertical": "angle_4BAR_ACCEL", "ship vertical": "angle_person_4BAR_ACCEL"}),
            ("figure_5_17_fraction_r_above", "figure_5_17", {"ankle moments about A": "moment_4BAR_ID"})):
        threshold = MAJORITY_THRESHOLDS[claim]
        for reading, prefix in keys.items():
            for axis in ("roll", "pitch"):
                r = _finite([row_value(row, f"{prefix}_{axis}") for row in rows])
                if not r.size:
                    continue
                fraction = float(np.mean(r > threshold))
                out.append({"quantity": f"{quantity}_{threshold:g}_{axis}", "reading": reading, "unit": "fraction",
                            "trials": int(r.size), "used": int(r.size), "value": fraction, "thesis_low": 0.5,
                            "thesis_high": 1.0, "thesis_source": CLAIMS[claim].split(":")[0],
                            "note": f"the thesis: 'the majority' above {threshold:g}; here "
                                    f"{int(np.sum(r > threshold))} of {r.size}" + (
                                        "; anti-phase trials (r < 0) count against" if np.any(r < 0) else "")})
    # section 5.6: 4BAR > ID > EXP in magnitude
    for axis in ("roll", "pitch"):
        rms = {n: np.array([row_value(r, f"moment_rms_{n}_{axis}_Nm") for r in rows]) for n in ("4BAR", "ID", "EXP")}
        finite = np.isfinite(rms["4BAR"]) & np.isfinite(rms["ID"]) & np.isfinite(rms["EXP"])
        if not finite.any():
            continue
        ordered = (rms["4BAR"] > rms["ID"]) & (rms["ID"] > rms["EXP"])
        ratio_sim = float(np.median(rms["4BAR"][finite] / rms["ID"][finite]))
        ratio_exp = float(np.median(rms["ID"][finite] / rms["EXP"][finite]))
        out.append({"quantity": f"moment_magnitudes_4BAR_gt_ID_gt_EXP_{axis}", "reading": "RMS about the mean",
                    "unit": "fraction", "trials": int(finite.sum()), "used": int(finite.sum()),
                    "value": float(np.mean(ordered[finite])), "thesis_low": 0.9, "thesis_high": 1.0,
                    "thesis_source": CLAIMS["moment_magnitudes"].split(":")[0],
                    "note": f"median RMS ratios 4BAR/ID {ratio_sim:.2f}, ID/EXP {ratio_exp:.2f} (the thesis' "
                            "'almost every case' read as 0.9-1); ID and EXP differ by the shear's moment (shear "
                            "times A's height) and the free moment, which the insoles do not measure, and 4BAR "
                            "and ID by the identified gains' misfit: an identified controller that reproduces "
                            "the person needs no larger moments than inverse dynamics"})
    # Table 5.4: stable along every trial
    stable = [r.get("stable_throughout") for r in rows if r.get("stable_throughout") not in (None, "")]
    if stable:
        flags = np.array([s is True or str(s).strip().lower() == "true" for s in stable])
        margins = _finite([row_value(r, "stability_margin_max") for r in rows])
        out.append({"quantity": "table_5_4_stable_throughout", "reading": "eigenvalues every 0.5 s",
                    "unit": "fraction", "trials": int(flags.size), "used": int(flags.size),
                    "value": float(flags.mean()), "thesis_value": 1.0,
                    "thesis_source": CLAIMS["table_5_4"].split(":")[0],
                    "note": f"largest real part over all trials {margins.max():.3g} 1/s (table_5_4.csv per "
                            "trial, beside the thesis' table)" if margins.size else "table_5_4.csv per trial"})
    return out


def output_readme(tables: Mapping[str, Sequence[str]], *, figures: Sequence[str] = (),
                  representative: Mapping[str, str] | None = None) -> str:
    """The text of an output folder's ``README.md``: the labels, each table's columns (``tables``: file name ->
    its columns, as written) with their units, the figures and the other files."""
    lines = ["# shipbalance study output", "",
             "Written by `shipbalance study` (or `report`) from the sea-trial recordings; the thesis is \"Prediction "
             "of Human Postural Response in Shipboard Environments using Multibody Dynamics and Sensory-based "
             "Control\" (chapter 5, Appendix C). SI units throughout unless a column's name or entry says "
             "otherwise (deg where the name ends in _deg).", "", "## Labels", ""]
    lines += [f"- **{k}**: {v}" for k, v in LABELS.items()]
    lines += ["", "Two kinds of CoM-angle correlation are kept apart by name: `angle_<A>_<B>_<axis>` is from the "
              "inertial vertical (Appendix C's pages and tables, the thesis' Figure 5.10 and section 5.8), "
              "`angle_person_<A>_<B>_<axis>` from the ship's vertical (the controller's frame, eq. 5.23). "
              "summary.txt prints both, labelled; Figures 5.10 and 5.16 draw both.", "",
              "## Files", "",
              "- `summary.txt`: the study in words: section 5.8's statistics beside the thesis', the per-trial "
              "correlations (both frames, labelled).",
              "- `trials.csv`: one row per trial (columns below); `trials/<key>.json` the same row, "
              "`trials/<key>.npz` the time series the pages and figures draw (moment_* N m about A, angle_* rad, "
              "deck_* and outline_* m on the deck in ship axes from the AHRS, force_* N, joint_ID_* N m, "
              "stability_* eigenvalues 1/s along the trial, unstable_* the same with eq. 5.22's printed h1 = 0 (Figure "
              "5.13's unstable controller), nav_splice 1 where the NAV stands in for the AHRS).",
              "- `statistics.csv`: the package's aggregates with the thesis' values in columns beside "
              "(value | thesis_value or thesis_low-thesis_high) and a note on each difference.",
              "- `table_5_4.csv`: Table 5.4 per trial (eigenvalue branches' real and imaginary parts along the "
              "trial), the thesis' table beside by rank.",
              "- `subjects/<subject>.json`: mass (kg), gains (N m/rad) with 95 % intervals, Table 5.3's gains.",
              "- `processed.csv`: the processing's clock offsets (s), rates (Hz), AHRS faulty fraction.",
              "- `pages/<key>.png|pdf`: Appendix C's page of each trial.",
              "- `figures/`: the study figures of chapter 5, each named after its thesis figure."]
    if representative:
        lines += ["", "Figures 5.2, 5.8, 5.10-5.13 and 5.19's planes draw one representative trial per kind of "
                  "subject (the median CoM-angle correlation among the kind's standing trials): "
                  + ", ".join(f"{kind}: {key}" for kind, key in representative.items()) + "."]
    if figures:
        lines += ["", "Figures written: " + ", ".join(f"`{f}`" for f in figures) + "."]
    for name, columns in tables.items():
        lines += ["", f"## Columns of `{name}`", "", "| column | meaning (unit) |", "|---|---|"]
        for column in columns:
            lines.append(f"| `{column}` | {describe_column(column) or 'not described'} |")
    lines += ["", "## Section 5.8's readings", "",
              "The thesis: \"The angular ship and subject motions were evaluated by calculating RMS absolute roll "
              "and pitch angles over each experimental trial, and then scaled by their ranges. The correlation "
              "results were the roll and pitch correlations shown in Figure 5.10.\" statistics.csv gives "
              + ", ".join(f"`{r}`" for r in READINGS) + " (diagrams/studies/directions.py says what each is); "
              "`as_written` is the definition as printed. A trial whose correlation point has no direction "
              "(both r negative: anti-phase, which is not tracking; one negative; both equal; both near zero) "
              "is left out of the ship-against-correlation statistic and named.", ""]
    return "\n".join(lines)
