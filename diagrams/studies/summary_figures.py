"""The study's summary figures of the thesis' chapter 5, drawn from a pipeline output (matplotlib, Agg; PNG).

Two kinds, both from what :mod:`sysid.pipeline` writes (``trials/<key>.json`` rows, as in
``trials.csv``, and the arrays of :func:`diagrams.studies.appendix_c.page_series` in ``trials/<key>.npz``):

Study figures, one point per trial (section 5.8), the Pearson r of each trial against its standing
direction (0, 45, 90 deg from the bow); the points of one direction are spread evenly over
:data:`SPREAD_DEG` about it, "for visualization and interpretation purposes only" as the thesis' are,
with each direction's median marked; roll and pitch in the person's axes, one panel each:

- Figure 5.14: experiment (EXP) against inverse dynamics (ID), ankle moments about A (``moment_ID_EXP_*``);
- Figure 5.15: EXP against the simulation (4BAR) (``moment_4BAR_EXP_*``);
- Figure 5.16: the simulated CoM angle against the acceleration vector's, from the inertial vertical
  (Appendix C's frame, the thesis') and from the ship's vertical (eq. 5.23, the controller's), both drawn
  and labelled (``angle_4BAR_ACCEL_*``, ``angle_person_4BAR_ACCEL_*``), with the thesis' "over 0.5 for the
  majority" marked (Figure 5.17 likewise its 0.8);
- Figure 5.17: 4BAR against ID ankle moments (``moment_4BAR_ID_*``);
- Figure 5.18: ID's ankle moment against its knee, hip and neck moments (``joint_ID_ankle_<joint>_*``;
  the knee turns about pitch only);
- Figure 5.19 in the thesis' form: roll on x, pitch on y, the ship's, the correlation's and the subject's
  directions of each representative trial (section 5.8 as written), then every trial's two angle
  differences with the package's mean and SD beside the thesis' (:func:`~diagrams.studies.directions.
  direction_statistics`), outliers and trials without a correlation direction marked.

Time-series figures of one representative trial per kind of subject (one row each; the kind is the study
truth's ``model``, ``off_model``, ``independent``... or else the identified error reference,
:func:`subject_kind`), chosen by :func:`representative_trials`: among a kind's trials that did not fall
(all of them if every one fell), the one whose mean of the person-frame 4BAR-ACCEL correlations (roll and
pitch) is the median; of an even number, the lower of the two middle ones (ties by trial name):

- Figure 5.2: EXP against ID, ankle moments (means removed, as the thesis') and the deck's normal
  force (the load cell and the right insole against ID's reaction; :func:`~sysid.pipeline.
  compare_trial`); an output written before the forces were stored shows the moments only;
- Figure 5.8: ID's knee, hip and neck pitch moments against the ankle's, with their least-squares
  slopes beside the thesis' 30-50 %, 20-30 % and 1 % and the subject's rigid-body ratio;
- Figure 5.10: ACCEL against 4BAR CoM angles, from the inertial vertical and from the ship's (as Figure 5.16);
- Figure 5.11: EXP against 4BAR moments; Figure 5.12: ID against 4BAR moments (means removed), each
  title with the RMS magnitudes (the thesis' 4BAR > ID > EXP);
- Figure 5.13: the CoM angle and the greatest eigenvalue real parts along the trial, from the pipeline's
  stability run (``trials/<key>.npz``'s ``stability_*``; not drawn without them); and, in the thesis' form
  (a controller unstable on purpose, to show the analysis flags it before the fall), the same with eq. 5.22's
  printed h1 = 0 (``unstable_*``, ``sysid.pipeline.printed_controller``).

:func:`summary_figures` returns the Figure objects (for a notebook); :func:`write_summary_figures`
writes each as ``figures/<name>.png`` of an output folder, atomically
(``data_io._files.atomic_write``). No pyplot: each figure is a ``matplotlib.figure.Figure`` rendered
by its own Agg canvas, so nothing of matplotlib's global state changes.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from data_io._files import atomic_write
from diagrams.studies.appendix_c import break_at_gaps, read_page_series
from diagrams.studies.directions import READINGS, direction_inputs, direction_statistics, trial_directions
from diagrams.studies.stability import analysis_from_series
from diagrams.studies.thesis_values import CLAIMS, DIRECTION_STATISTICS, FIGURE_5_13, JOINT_MOMENT_RATIOS, \
    MAJORITY_THRESHOLDS

__all__ = ["FIGURE_NAMES", "SPREAD_DEG", "representative_trials", "study_figures", "subject_kind",
           "summary_figures", "trial_figures", "write_summary_figures"]

#: deg, the width over which the points of one standing direction are spread about it
SPREAD_DEG = 12.0
#: dots per inch of the PNGs
DPI = 110
#: figure name (the PNG's stem) -> the thesis figure it redraws
FIGURE_NAMES = {
    "figure_5_02_EXP_vs_ID_moments_forces": "Figure 5.2",
    "figure_5_08_ID_joint_vs_ankle_pitch_moments": "Figure 5.8",
    "figure_5_10_ACCEL_vs_4BAR_CoM_angles": "Figure 5.10",
    "figure_5_11_EXP_vs_4BAR_moments": "Figure 5.11",
    "figure_5_12_ID_vs_4BAR_moments": "Figure 5.12",
    "figure_5_13_stability_eigenvalues": "Figure 5.13",
    "figure_5_13_unstable_controller": "Figure 5.13",
    "figure_5_14_r_EXP_ID_moments": "Figure 5.14",
    "figure_5_15_r_EXP_4BAR_moments": "Figure 5.15",
    "figure_5_16_r_4BAR_CoM_ACCEL_angles": "Figure 5.16",
    "figure_5_17_r_4BAR_ID_moments": "Figure 5.17",
    "figure_5_18_r_ID_ankle_vs_joints": "Figure 5.18",
    "figure_5_19_directions": "Figure 5.19",
}
_AXES = ("roll", "pitch")
_RAD_TO_DEG = 180.0 / np.pi


# ---------------------------------------------------------------------------
# rows
# ---------------------------------------------------------------------------

def _value(row: Mapping, key: str) -> float:
    """``row[key]`` as a float (a JSON number or a CSV string), NaN when absent or empty."""
    value = row.get(key)
    if value is None or value == "":
        return float("nan")
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def _fell(row: Mapping) -> bool:
    value = row.get("fell", False)
    return value is True or str(value).strip().lower() == "true"


def _direction_of(row: Mapping) -> float:
    """deg, the trial's standing direction, to the degree."""
    return float(np.round(_value(row, "direction_deg")))


def _directions(rows: Sequence[Mapping]) -> list[float]:
    return sorted({_direction_of(r) for r in rows if np.isfinite(_value(r, "direction_deg"))})


def _representative_score(row: Mapping) -> float:
    return float(np.mean([_value(row, f"angle_person_4BAR_ACCEL_{axis}") for axis in _AXES]))


def subject_kind(row: Mapping) -> str:
    """The kind of the trial's subject: ``subject_kind`` as the pipeline wrote it (the study's truth where it
    has one: ``model``, ``off_model``, ``independent``...; else ``identified <reference>``), or, in an
    output written before, the identified error reference; ``subject`` when neither is there."""
    kind = str(row.get("subject_kind") or "").strip()
    if kind:
        return kind
    reference = str(row.get("subject_error_reference") or "").strip()
    return f"identified {reference}" if reference else "subject"


def representative_trials(rows: Sequence[Mapping], by: str = "kind") -> dict:
    """``{group: trial key}``, the representative trial of each kind of subject (``by="kind"``, the default:
    :func:`subject_kind`, so a new kind gets its own row) or of each standing direction (``by="direction"``,
    deg), by the rule of the module docstring.

    ``rows``: trial summaries (``trials/<key>.json`` or the rows of ``trials.csv``). A group none
    of whose trials has finite correlations has none.
    """
    if by not in ("kind", "direction"):
        raise ValueError(f"by must be 'kind' or 'direction', got {by!r}")
    key = subject_kind if by == "kind" else _direction_of
    groups = sorted({key(r) for r in rows}, key=str) if by == "kind" else _directions(rows)
    out = {}
    for direction in groups:
        group = [r for r in rows if key(r) == direction and np.isfinite(_representative_score(r))]
        standing = [r for r in group if not _fell(r)]
        group = standing or group
        if not group:
            continue
        group.sort(key=lambda r: (_representative_score(r), str(r["trial"])))
        out[direction] = str(group[(len(group) - 1) // 2]["trial"])
    return out


# ---------------------------------------------------------------------------
# drawing helpers
# ---------------------------------------------------------------------------

def _figure(width: float, height: float):
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _spread(count: int, width: float) -> np.ndarray:
    """Offsets of ``count`` points spread evenly over ``width`` about 0."""
    if count <= 1:
        return np.zeros(count)
    return np.linspace(-width / 2, width / 2, count)


def _correlation_panel(ax, rows, directions, series, title):
    """One axis' panel: ``series`` = [(key, label)], each a band of SPREAD_DEG / len(series) within a direction."""
    band = SPREAD_DEG / len(series)
    for j, (key, label) in enumerate(series):
        centre = (j - (len(series) - 1) / 2) * band
        xs, ys = [], []
        for direction in directions:
            values = np.array([_value(r, key) for r in rows if _direction_of(r) == direction])
            x = direction + centre + _spread(len(values), 0.8 * band)
            xs.append(x)
            ys.append(values)
            finite = values[np.isfinite(values)]
            if finite.size:
                median = float(np.median(finite))
                ax.plot([direction + centre - band / 2, direction + centre + band / 2], [median, median], "-",
                        color=f"C{j}", lw=2.0, alpha=0.6)
        x, y = np.concatenate(xs) if xs else [], np.concatenate(ys) if ys else []
        ax.plot(x, y, "o", ms=4, color=f"C{j}", label=f"{label} (bar: median)")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_ylim(-1.05, 1.05)
    ax.set_xticks(directions)
    if directions:
        ax.set_xlim(min(directions) - 2 * SPREAD_DEG, max(directions) + 2 * SPREAD_DEG)
    ax.set_xlabel("standing direction from the bow (deg)")
    ax.set_ylabel("Pearson r (-)")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best", framealpha=0.7)


def _correlation_figure(rows, name, title, panels):
    """A study figure of Pearson r against standing direction: ``panels`` = [(axis, [(key, label)])]."""
    directions = _directions(rows)
    fig = _figure(5.0 * len(panels), 4.2)
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (axis, series) in zip(axes, panels):
        _correlation_panel(ax, rows, directions, series, f"{axis} (person axes)")
    fig.suptitle(f"{FIGURE_NAMES[name]}: {title} ({len(rows)} trials)", fontsize=11)
    return fig


_DIRECTION_MARKERS = (("ship", "ship RMS motion", "s", "C0"), ("correlation", "4BAR-ACCEL correlation", "o", "C3"),
                      ("sway", "subject sway", "^", "C2"))


def _direction_plane(ax, row, reading="as_written"):
    """The thesis' form of Figure 5.19 for one trial: the three points of ``reading`` on roll (x) and pitch (y)
    axes, each drawn as a unit arrow of its direction (the points' scales differ: RMS over range, r)."""
    d = trial_directions(row, reading)
    for name, label, marker, color in _DIRECTION_MARKERS:
        angle = np.radians(d[name])
        if not np.isfinite(angle):
            continue
        ax.annotate("", xy=(np.cos(angle), np.sin(angle)), xytext=(0, 0),
                    arrowprops=dict(arrowstyle="->", color=color, lw=1.5))
        x, y = d[f"{name}_point"]
        ax.plot([], [], marker, color=color, label=f"{label} {d[name]:.1f} deg ({x:.2f}, {y:.2f})")
    ax.axhline(0, color="0.6", lw=0.6)
    ax.axvline(0, color="0.6", lw=0.6)
    ax.set_xlim(-1.1, 1.1)
    ax.set_ylim(-1.1, 1.1)
    ax.set_aspect("equal")
    ax.set_xlabel("roll (unit direction, -)", fontsize=8)
    ax.set_ylabel("pitch (unit direction, -)", fontsize=8)
    ax.legend(fontsize=6, loc="lower left")
    return d


def _direction_figure(rows):
    """Figure 5.19: the thesis' roll-pitch planes of the representative trials, then every trial's two angle
    differences with section 5.8's statistics, the package's beside the thesis' (as written)."""
    order = sorted(range(len(rows)), key=lambda k: (_direction_of(rows[k]), k))
    ordered = [rows[k] for k in order]
    x = np.arange(len(ordered))
    labels = [f"{r['trial']} ({_direction_of(r):.0f})" for r in ordered]
    picked = representative_trials(ordered)
    fig = _figure(max(9.0, 0.32 * len(ordered) + 4.0, 3.2 * len(picked)), 8.5)
    grid = fig.add_gridspec(2, max(1, len(picked)), height_ratios=[1.0, 1.1])
    by_key = {str(r["trial"]): r for r in ordered}
    for j, (kind, key) in enumerate(picked.items()):
        ax = fig.add_subplot(grid[0, j])
        d = _direction_plane(ax, by_key[key])
        ax.set_title(f"{key} ({kind}, {_direction_of(by_key[key]):.0f} deg)\nship vs 4BAR "
                     f"{d['ship_vs_correlation']:.1f} deg, ship vs sway {d['ship_vs_sway']:.1f} deg; "
                     f"correlation: {d['status']}", fontsize=7)
    bottom = fig.add_subplot(grid[1, :])
    readings = [r for r in READINGS if all(k in row for row in ordered for k in direction_inputs(r))][:1]
    statistics = {s["quantity"]: s for s in direction_statistics(ordered, readings or None)}
    for j, (quantity, label) in enumerate((("ship_vs_correlation", "ship vs 4BAR correlation"),
                                           ("ship_vs_sway", "ship vs subject sway"))):
        s = statistics[quantity]
        if s["reading"] == "stored":
            values = np.array([_value(r, f"direction_{quantity}_deg") for r in ordered])
            usable = np.isfinite(values)
        else:
            per = [trial_directions(r, s["reading"]) for r in ordered]
            values = np.array([d[quantity] for d in per])
            usable = np.array([quantity == "ship_vs_sway" or d["status"] == "tracking" for d in per])
        outliers = set(str(s["outlier_trials"]).split())
        dropped = np.array([str(r["trial"]) in outliers for r in ordered], bool)
        offset = (j - 0.5) * 0.2
        color = f"C{4 + j}"
        used = usable & ~dropped
        bottom.plot(x[used] + offset, values[used], "o", color=color, ms=5,
                    label=f"{label}: mean {s['mean_deg']:.2f}, SD {s['sd_deg']:.2f} deg ({s['used']} trials); "
                          f"thesis {s['thesis_mean_deg']:.2f} +/- {s['thesis_sd_deg']:.2f} deg")
        if dropped.any():
            bottom.plot(x[dropped] + offset, values[dropped], "x", color=color, ms=8, mew=2,
                        label=f"{label}: outliers ({int(dropped.sum())})")
        if (~usable).any():
            bottom.plot(x[~usable] + offset, values[~usable], "D", mfc="none", color=color, ms=6,
                        label=f"{label}: left out, no direction (anti-phase, mixed, tie) ({int((~usable).sum())})")
        if np.isfinite(s["mean_deg"]):
            bottom.axhline(s["mean_deg"], color=color, lw=1.2)
            if np.isfinite(s["sd_deg"]):
                bottom.axhspan(s["mean_deg"] - s["sd_deg"], s["mean_deg"] + s["sd_deg"], color=color, alpha=0.12)
        thesis = DIRECTION_STATISTICS[quantity]
        bottom.axhline(thesis.mean, color=color, lw=1.0, ls="--")
    bottom.set_ylabel("angle between directions (deg)")
    bottom.set_title(f"angle differences ({statistics['ship_vs_sway']['reading']} reading of section 5.8): the "
                     "package's mean (line) and SD (band), the thesis' mean (dashed)\noutliers: "
                     f"{statistics['ship_vs_sway']['rule']}", fontsize=8)
    bottom.legend(fontsize=6, loc="best")
    bottom.grid(alpha=0.3)
    bottom.set_xticks(x)
    bottom.set_xticklabels(labels, rotation=90, fontsize=7)
    bottom.set_xlabel("trial (standing direction, deg)")
    fig.suptitle(f"{FIGURE_NAMES['figure_5_19_directions']}: simulation correlations against ship and subject "
                 "angular motion (roll on x, pitch on y)", fontsize=11)
    return fig


def _stability_angle_drawer(prefix="stability_"):
    """Figure 5.13's upper graph: the simulated CoM angle from the ship's vertical at the operating points."""

    def draw(ax, series, row):
        analysis = analysis_from_series(series, prefix)
        ax.plot(analysis.time, np.degrees(analysis.com_angle), lw=0.8, color="0.3")
        ax.set_xlabel("time from the simulation's start (s)", fontsize=8)
        ax.set_ylabel("CoM angle from the ship's vertical (deg)", fontsize=8)
        if prefix != "stability_":
            return f"the run ends at its fall, {analysis.time[-1]:.1f} s (thesis: shortly after {FIGURE_5_13.mean:.0f} s)"
        fall = _value(row, "fall_time_s")
        return f"fell at {fall:.1f} s" if np.isfinite(fall) else "did not fall"

    return draw


def _stability_drawer(prefix="stability_", shown=4):
    """Figure 5.13's lower graph: the real parts of the ``shown`` branches whose largest real part is greatest
    (the thesis drew "only eigenvalues contributing to the instability")."""

    def draw(ax, series, row):
        analysis = analysis_from_series(series, prefix)
        re = analysis.eigenvalues.real
        top = np.argsort(re.max(axis=0))[::-1][:shown]
        for j in top:
            ax.plot(analysis.time, re[:, j], lw=0.8, label=f"branch {j}: max Re {re[:, j].max():.2f} 1/s")
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xlabel("time from the simulation's start (s)", fontsize=8)
        ax.set_ylabel("Re(lambda) (1/s)", fontsize=8)
        ax.legend(fontsize=6, loc="lower right")
        margin = re.max()
        positive = int((re.max(axis=0) > 0).sum())
        verdict = ("stable throughout" if margin < 0 else
                   f"unstable: {positive} branch(es) above 0, Re up to {margin:.2f} 1/s")
        if prefix == "stability_":
            return (f"{verdict}; the identified controller on the recorded motion\n(the thesis' Figure 5.13 is "
                    "an unstable controller: figure_5_13_unstable_controller)")
        return f"{verdict};\neq. 5.22's printed h1 = 0, the identified gains otherwise"

    return draw


# ---------------------------------------------------------------------------
# the figures
# ---------------------------------------------------------------------------

def study_figures(rows: Sequence[Mapping]) -> dict:
    """``{name: Figure}``: Figures 5.14-5.19 over the trials ``rows`` (module docstring)."""
    rows = list(rows)
    if not rows:
        return {}

    def pair(group, a, b):
        return [(axis, [(f"{group}_{a}_{b}_{axis}", f"{a}-{b} {axis}")]) for axis in _AXES]

    knee_has_no_roll = [(axis, [(f"joint_ID_ankle_{joint}_{axis}", f"ankle-{joint}")
                                for joint in ("knee", "hip", "neck") if axis == "pitch" or joint != "knee"])
                        for axis in _AXES]
    correlations = (
        ("figure_5_14_r_EXP_ID_moments", "correlations of experimental (EXP) and inverse-dynamics (ID) ankle "
         "moments about A", pair("moment", "ID", "EXP")),
        ("figure_5_15_r_EXP_4BAR_moments", "correlations of experimental (EXP) and simulated (4BAR) ankle "
         "moments about A", pair("moment", "4BAR", "EXP")),
        ("figure_5_16_r_4BAR_CoM_ACCEL_angles", "correlations of simulated CoM angles (4BAR) and acceleration "
         "angles (ACCEL), from the inertial vertical (Appendix C's, the thesis' frame) and from the ship's "
         "vertical (eq. 5.23)",
         [(axis, [(f"angle_4BAR_ACCEL_{axis}", f"{axis}, inertial vertical"),
                  (f"angle_person_4BAR_ACCEL_{axis}", f"{axis}, ship vertical")]) for axis in _AXES]),
        ("figure_5_17_r_4BAR_ID_moments", "correlations of simulated (4BAR) and inverse-dynamics (ID) ankle "
         "moments", pair("moment", "4BAR", "ID")),
        ("figure_5_18_r_ID_ankle_vs_joints", "correlations of the inverse-dynamics ankle moment with the other "
         "joints'", knee_has_no_roll),
    )
    out = {name: _correlation_figure(rows, name, title, panels) for name, title, panels in correlations}
    for name, claim in (("figure_5_16_r_4BAR_CoM_ACCEL_angles", "figure_5_16"),
                        ("figure_5_17_r_4BAR_ID_moments", "figure_5_17")):
        threshold = MAJORITY_THRESHOLDS[claim]
        for ax in out[name].axes:
            ax.axhline(threshold, color="k", ls=":", lw=1.0, label=f"thesis: the majority above {threshold:g}")
            ax.legend(fontsize=7, loc="best", framealpha=0.7)
        out[name].text(0.5, 0.005, "thesis, " + CLAIMS[claim], ha="center", va="bottom", fontsize=6, wrap=True)
    out["figure_5_19_directions"] = _direction_figure(rows)
    return out


def _time_series_figure(name, title, picked, rows_by_key, series_by_key, columns, *, across=False):
    """One row per representative trial (``across``: one column each); ``columns`` = [(heading, draw(ax,
    series, row))]."""
    if across:
        fig = _figure(max(4.6 * len(picked), 7.0), 4.4 * len(columns) + 0.4)
        axes = fig.subplots(len(columns), len(picked), squeeze=False).T
    else:
        fig = _figure(4.6 * len(columns), 2.7 * len(picked) + 0.8)
        axes = fig.subplots(len(picked), len(columns), squeeze=False)
    for (kind, key), row_axes in zip(picked.items(), axes):
        series, row = series_by_key[key], rows_by_key[key]
        for ax, (heading, draw) in zip(row_axes, columns):
            subtitle = draw(ax, series, row)
            ax.set_title(f"{key} ({kind}, {_direction_of(row):.0f} deg): {heading}"
                         + (f"\n{subtitle}" if subtitle else ""), fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
    fig.suptitle(f"{FIGURE_NAMES[name]}: {title}", fontsize=11)
    return fig


def _pair_drawer(group, a, b, j, *, scale=1.0, unit="N m", centred=True):
    """Draw ``<group>_<a>`` and ``<group>_<b>`` column ``j`` against time; r from the row's scalars."""
    axis = _AXES[j]

    def draw(ax, series, row):
        t = series["time"]
        for name in (a, b):
            y = np.asarray(series[f"{group}_{name}"], float)[:, j] * scale
            ax.plot(*break_at_gaps(t, y - np.nanmean(y) if centred else y), lw=0.7, label=name)
        ax.set_xlabel("time from the simulation's start (s)", fontsize=8)
        ax.set_ylabel(f"{axis}" + (", mean removed" if centred else "") + f" ({unit})", fontsize=8)
        ax.legend(fontsize=7, loc="upper right", ncol=2)
        names = sorted((a, b), key=lambda n: ("4BAR", "ID", "BVH", "EXP", "ACCEL").index(n))
        r = _value(row, f"{group}_{names[0]}_{names[1]}_{axis}")
        if group == "moment":
            rms = ", ".join(f"{n} {_value(row, f'moment_rms_{n}_{axis}_Nm'):.1f}" for n in (a, b))
            return f"Pearson r {r:.3f}; RMS (N m) {rms}"
        return f"Pearson r {r:.3f}"

    return draw


def _force_drawer(ax, series, row):
    t = series["time"]
    for name in ("EXP", "ID"):
        ax.plot(*break_at_gaps(t, np.asarray(series[f"force_{name}"], float)), lw=0.7, label=name)
    ax.set_xlabel("time from the simulation's start (s)", fontsize=8)
    ax.set_ylabel("deck normal force (N)", fontsize=8)
    ax.legend(fontsize=7, loc="upper right", ncol=2)
    return f"Pearson r {_value(row, 'force_ID_EXP'):.3f} (EXP: load cell + right insole)"


def _joint_scatter(ax, series, row):
    ankle = np.asarray(series["joint_ID_ankle"], float)[:, 1]
    every = max(1, len(ankle) // 1500)
    slopes = []
    for k, joint in enumerate(("knee", "hip", "neck")):
        y = np.asarray(series[f"joint_ID_{joint}"], float)[:, 1]
        slope, intercept = np.polyfit(ankle, y, 1)
        slopes.append(f"{joint} {slope:.2f}")
        ax.plot(ankle[::every], y[::every], ".", ms=1.5, color=f"C{k}",
                label=f"{joint}: slope {slope:.3f}, r {_value(row, f'joint_ID_ankle_{joint}_pitch'):.3f}")
        line = np.array([ankle.min(), ankle.max()])
        ax.plot(line, slope * line + intercept, "-", lw=0.8, color=f"C{k}")
    ax.set_xlabel("ankle pitch moment (N m)", fontsize=8)
    ax.set_ylabel("joint pitch moment (N m)", fontsize=8)
    ax.legend(fontsize=7, loc="best", markerscale=5)
    thesis = ", ".join(f"{j} {v.low:.0%}" + (f"-{v.high:.0%}" if v.high != v.low else "")
                       for j, v in JOINT_MOMENT_RATIOS.items())
    rigid = ", ".join(f"{j} {_value(row, f'joint_rigid_ratio_{j}_pitch'):.2f}" for j in JOINT_MOMENT_RATIOS)
    return (f"slopes (joint per ankle): {', '.join(slopes)}\nthesis (section 5.4): {thesis}\none rigid body's "
            f"statics: {rigid}")


def trial_figures(rows: Sequence[Mapping], series: Callable[[str], Mapping | None] | Mapping) -> dict:
    """``{name: Figure}``: Figures 5.2, 5.8, 5.10-5.12 of each direction's representative trial.

    ``series``: the trial key's arrays (:func:`diagrams.studies.appendix_c.page_series`, a
    ``trials/<key>.npz``), a mapping or a function returning None for a trial it lacks. A direction
    whose representative trial has no arrays is left out; Figure 5.8 needs the joint moments and is
    not drawn from an output that lacks them, and Figure 5.2 then shows the moments only.
    """
    rows = list(rows)
    lookup = series.get if isinstance(series, Mapping) else series
    rows_by_key = {str(r["trial"]): r for r in rows}
    picked, arrays = {}, {}
    for direction, key in representative_trials(rows).items():
        found = lookup(key)
        if found is not None:
            picked[direction], arrays[key] = key, found
    if not picked:
        return {}

    def have(*names):
        return all(n in arrays[k] for k in picked.values() for n in names)

    out = {}
    columns = [(f"ankle moment, {axis}", _pair_drawer("moment", "EXP", "ID", j)) for j, axis in enumerate(_AXES)]
    forces = have("force_ID", "force_EXP")
    if forces:
        columns.append(("deck normal force", _force_drawer))
    out["figure_5_02_EXP_vs_ID_moments_forces"] = _time_series_figure(
        "figure_5_02_EXP_vs_ID_moments_forces", "reaction moments about A" + (" and forces" if forces else
                                                                              " (no forces in this output)")
        + ", experiment (EXP) and inverse dynamics (ID)", picked, rows_by_key, arrays, columns)
    if have("joint_ID_ankle", "joint_ID_knee", "joint_ID_hip", "joint_ID_neck"):
        out["figure_5_08_ID_joint_vs_ankle_pitch_moments"] = _time_series_figure(
            "figure_5_08_ID_joint_vs_ankle_pitch_moments", "knee, hip and neck pitch moments against the ankle "
            "pitch moment, inverse dynamics (person axes)", picked, rows_by_key, arrays,
            [("joint moments against ankle moment", _joint_scatter)], across=True)
    columns = [(f"from the inertial vertical (Appendix C), {axis}",
                _pair_drawer("angle", "ACCEL", "4BAR", j, scale=_RAD_TO_DEG, unit="deg", centred=False))
               for j, axis in enumerate(_AXES)]
    if have("angle_person_4BAR", "angle_person_ACCEL"):
        columns += [(f"from the ship's vertical (eq. 5.23), {axis}",
                     _pair_drawer("angle_person", "ACCEL", "4BAR", j, scale=_RAD_TO_DEG, unit="deg", centred=False))
                    for j, axis in enumerate(_AXES)]
    out["figure_5_10_ACCEL_vs_4BAR_CoM_angles"] = _time_series_figure(
        "figure_5_10_ACCEL_vs_4BAR_CoM_angles", "acceleration angles (ACCEL) and simulated CoM angles (4BAR), person "
        "axes; the thesis' frame is the inertial vertical (Appendix C), the ship-vertical frame is the controller's",
        picked, rows_by_key, arrays, columns)
    out["figure_5_11_EXP_vs_4BAR_moments"] = _time_series_figure(
        "figure_5_11_EXP_vs_4BAR_moments", "ankle moments about A, experiment (EXP) and simulation (4BAR)"
        "; thesis: 4BAR > ID > EXP in magnitude (RMS in each title)",
        picked, rows_by_key, arrays,
        [(f"ankle moment, {axis}", _pair_drawer("moment", "EXP", "4BAR", j)) for j, axis in enumerate(_AXES)])
    for name, prefix, title in (
            ("figure_5_13_stability_eigenvalues", "stability_", "CoM angle and the eigenvalues' greatest real "
             "parts along\neach representative trial (the pipeline's stability run)"),
            ("figure_5_13_unstable_controller", "unstable_", "sample simulation results with an unstable "
             "controller\n(eq. 5.22's printed h1 = 0 on each representative trial's recorded motion)")):
        with_stability = {k: key for k, key in picked.items() if analysis_from_series(arrays[key], prefix) is not None}
        if with_stability:
            out[name] = _time_series_figure(
                name, title, with_stability, rows_by_key, arrays,
                [("CoM angle", _stability_angle_drawer(prefix)), ("closed-loop eigenvalues",
                                                                 _stability_drawer(prefix))], across=True)
    out["figure_5_12_ID_vs_4BAR_moments"] = _time_series_figure(
        "figure_5_12_ID_vs_4BAR_moments", "ankle moments about A, inverse dynamics (ID) and simulation (4BAR)",
        picked, rows_by_key, arrays,
        [(f"ankle moment, {axis}", _pair_drawer("moment", "ID", "4BAR", j)) for j, axis in enumerate(_AXES)])
    return out


def summary_figures(rows: Sequence[Mapping], series: Callable[[str], Mapping | None] | Mapping) -> dict:
    """``{name: Figure}`` of every summary figure (:func:`trial_figures`, :func:`study_figures`), by name."""
    figures = {**trial_figures(rows, series), **study_figures(rows)}
    return {name: figures[name] for name in FIGURE_NAMES if name in figures}


def _npz_reader(folders: Sequence[Path]) -> Callable[[str], dict | None]:
    def read(key: str):
        for folder in folders:
            path = Path(folder) / "trials" / f"{key}.npz"
            if path.is_file():
                return read_page_series(path)
        return None

    return read


def write_summary_figures(output_folder, rows: Sequence[Mapping], *,
                          trial_folders: Sequence | None = None) -> list[Path]:
    """Write every summary figure as ``<output_folder>/figures/<name>.png``, each atomically; returns the paths.

    ``rows``: the trials' summaries (``pipeline.read_trials(output_folder)`` or ``trials.csv``'s rows);
    ``trial_folders``: output folders whose ``trials/<key>.npz`` hold the representative trials' arrays,
    searched in order (default ``output_folder``).
    """
    output_folder = Path(output_folder)
    folders = [Path(f) for f in (trial_folders if trial_folders is not None else [output_folder]) if f is not None]
    figures = summary_figures(rows, _npz_reader(folders))
    target = output_folder / "figures"
    target.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in figures.items():
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=DPI)
        path = target / f"{name}.png"
        atomic_write(path, [buffer.getvalue()])
        paths.append(path)
    return paths
