"""One trial's page of the thesis' Appendix C as one matplotlib figure (Agg; PNG and PDF).

Layout, as Appendix C describes its pages: the title names the subject, trial and standing direction;
top left the time-lapse of the feet, CoM and CoF on the deck (bow to the right); top right the
direction plot of Figure 5.19 (ship RMS motion, 4BAR correlation and subject sway directions, with
the angles between them); then, spanning the page, the reaction moments (4BAR, ID, EXP) roll and
pitch with their Pearson coefficients in a table, and the CoM angles from the inertial vertical
(4BAR, ACCEL, BVH) with theirs. The points and frames of every quantity are those of
:mod:`sysid.pipeline` (moments about the ankles' midpoint A, person axes).

The base of support is each insole's outline (heel to toe, ``ProcessedTrial.left_insole_outline``)
placed on the deck at the foot's mean pose over the trial and their convex hull ("only the average value
of their base of support outline", Appendix C); the ankles' and CoM's paths are drawn over it, and the CoF
is the insoles' (``TrialResponse.measured_cof``, the force-weighted centre of the two insoles' centres of
force), as the thesis' pages draw it: inverse dynamics' CoF, which carries the shear's moment, left the
outline. An output without the insoles' arrays falls back on the ankle-to-toe quadrilateral and inverse
dynamics' CoF, and says so in the legend.

The direction plot (Figure 5.19's, section 5.8 as written: :func:`page_directions`) draws its 4BAR-ACCEL
correlation arrow from the same inertial-frame r the CoM-angle tables print (``tests/test_appendix_c.py``
reads both from the figure); those tables print the ship-vertical r beside, labelled. Time series are
broken at the frames left out of the comparison (no line across them), and the stretches whose ship motion
is the NAV's (the AHRS faulty) are shaded.

``page_figure(series, scalars)`` takes the arrays of :func:`page_series` (also what
``trials/<key>.npz`` stores) and a trial's summary (``trials/<key>.json``).
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Mapping

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from scipy.spatial import ConvexHull

from data_io import _files
from data_io.errors import DataFormatError
from diagrams.studies.directions import direction_inputs, trial_directions

__all__ = ["PAGE_ARRAYS", "PAGE_DPI", "TABLE_FONT_SIZE", "break_at_gaps", "page_directions", "page_figure", "page_series",
           "read_page_series", "write_page"]

#: dots per inch of the page's PNG: an A4 page of 1240 x 1754 pixels, its tables' digits about 14 px high
PAGE_DPI = 150
#: pt, the tables' text (7 pt at 100 dpi was 5 px: unreadable)
TABLE_FONT_SIZE = 9

MOMENTS = ("4BAR", "ID", "EXP")
ANGLES = ("4BAR", "ACCEL", "BVH")
_MOMENT_PAIRS = (("4BAR", "ID"), ("4BAR", "EXP"), ("ID", "EXP"))
_ANGLE_PAIRS = (("4BAR", "ACCEL"), ("4BAR", "BVH"), ("BVH", "ACCEL"))
#: the arrays a page draws, each (K, 2) but ``time`` (K,): what :func:`read_page_series` requires of a file
PAGE_ARRAYS = ("time", *(f"moment_{n}" for n in MOMENTS), *(f"angle_{n}" for n in ANGLES),
               *(f"deck_{n}" for n in ("left_ankle", "left_toe", "right_ankle", "right_toe", "com", "cof")))


def page_series(comparison) -> dict:
    """The arrays a page and the study figures draw, from a ``pipeline.TrialComparison``: flat names for
    ``np.savez``.

    ``moment_<4BAR|ID|EXP>`` (K, 2) N m, ``angle_<4BAR|ACCEL|BVH>`` (K, 2) rad from the inertial vertical
    and ``angle_person_<...>`` from the ship's (eq. 5.23), ``deck_<path>`` (K, 2) m; for
    :mod:`diagrams.studies.summary_figures`: ``joint_ID_<ankle|knee|hip|neck>`` (K, 2) N m, inverse
    dynamics' joint moments in person axes (roll, pitch; the knee's roll is its locked axis' constraint
    moment), and ``force_<ID|EXP>`` (K,) N, the deck's normal force (NaN where unmeasured).
    """
    out = {"time": comparison.time}
    for name in MOMENTS:
        out[f"moment_{name}"] = comparison.moments[name]
    for name in ANGLES:
        out[f"angle_{name}"] = comparison.angles[name]
        out[f"angle_person_{name}"] = comparison.angles_person[name]
    for name, path in comparison.feet.items():
        out[f"deck_{name}"] = path
    for name, moment in comparison.joint_moments.items():
        out[f"joint_ID_{name}"] = moment
    for name, force in comparison.forces.items():
        out[f"force_{name}"] = force
    for side, outline in getattr(comparison, "outlines", {}).items():
        out[f"outline_{side}"] = np.asarray(outline, float)
    if getattr(comparison, "nav_splice", None) is not None:
        out["nav_splice"] = np.asarray(comparison.nav_splice, float)
    return out


def read_page_series(path: str | Path) -> dict:
    """The arrays of a ``trials/<key>.npz`` (:func:`page_series`), checked for what a page draws.

    Only arrays are read (``allow_pickle=False``); every one of :data:`PAGE_ARRAYS` must be there, of
    float type, ``time`` (K,) and the others (K, 2) with the same K; others (the joint moments, forces)
    are passed on as stored.

    Raises:
        DataFormatError: the file is not a NumPy ``.npz`` archive (corrupt, cut short, another format)
            or lacks one of those arrays or has it in another shape, naming the file and the array.
    """
    expected = "a trial's arrays written by shipbalance simulate, stability or study (numpy .npz)"
    try:
        loaded = np.load(path, allow_pickle=False)
        if not isinstance(loaded, np.lib.npyio.NpzFile):
            raise DataFormatError("a single array, not an archive of arrays", file=path, expected=expected)
        with loaded as arrays:
            size = sum(info.file_size for info in arrays.zip.infolist())
            if size > _files.FILE_SIZE_LIMIT:
                raise DataFormatError(f"arrays of {size} bytes, larger than any trial's", file=path,
                                      expected=f"at most {_files.FILE_SIZE_LIMIT} bytes "
                                               "(data_io._files.FILE_SIZE_LIMIT)")
            series = {k: arrays[k] for k in arrays.files}
    except DataFormatError:
        raise
    except FileNotFoundError:
        raise
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, KeyError, zipfile.LargeZipFile) as error:
        raise DataFormatError(f"cannot be read as arrays ({type(error).__name__}: {error})", file=path,
                              expected=expected) from None
    frames = None
    for name in PAGE_ARRAYS:
        if name not in series:
            raise DataFormatError("missing", file=path, field=name, expected=expected)
        array = series[name]
        shape = "(K,)" if name == "time" else "(K, 2)"
        if array.dtype.kind != "f" or array.ndim != (1 if name == "time" else 2) or (
                name != "time" and array.shape[1] != 2) or (frames is not None and len(array) != frames):
            raise DataFormatError(f"{array.dtype} array of shape {array.shape}", file=path, field=name,
                                  expected=f"a float array of shape {shape}, K = {frames} as 'time'")
        frames = len(array) if frames is None else frames
    return series


def break_at_gaps(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``t`` and ``y`` with a NaN row put into every gap (a step over 1.5 frame intervals: the frames left out
    of the comparison, the stomp and invalid stretches), so that a line is not drawn across it."""
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    if t.size < 3:
        return t, y
    gaps = np.flatnonzero(np.diff(t) > 1.5 * np.median(np.diff(t)))
    return np.insert(t, gaps + 1, np.nan), np.insert(y, gaps + 1, np.nan, axis=0)


def _stretches(t: np.ndarray, flag: np.ndarray) -> list[tuple[float, float]]:
    """(start, end) times of the runs of True in ``flag``."""
    flag = np.asarray(flag, float) > 0.5
    edges = np.flatnonzero(np.diff(np.concatenate(([0], flag.astype(int), [0]))))
    return [(float(t[a]), float(t[b - 1])) for a, b in zip(edges[::2], edges[1::2])]


def page_directions(scalars: Mapping) -> dict:
    """The direction plot's three directions (deg) and the correlation point (r roll, r pitch) it draws:
    section 5.8 as written (:func:`diagrams.studies.directions.trial_directions`) from the same inertial-frame
    4BAR-ACCEL r the page's CoM-angle table prints; an output written before the readings' fields falls back
    on its stored ``direction_*_deg``."""
    if all(k in scalars for k in direction_inputs("as_written")):
        d = trial_directions(scalars, "as_written")
        return {"ship": d["ship"], "correlation": d["correlation"], "sway": d["sway"],
                "ship_vs_correlation": d["ship_vs_correlation"], "ship_vs_sway": d["ship_vs_sway"],
                "status": d["status"], "correlation_point": tuple(d["correlation_point"]), "reading": "as_written"}
    return {**{k: float(scalars[f"direction_{k}_deg"]) for k in ("ship", "correlation", "sway", "ship_vs_correlation",
                                                               "ship_vs_sway")},
            "status": "stored", "correlation_point": (np.nan, np.nan), "reading": "stored"}


def page_figure(series: Mapping, scalars: Mapping):
    """The Appendix C page (a matplotlib Figure; close it after saving)."""
    matplotlib.use("Agg")

    fig = Figure(figsize=(8.27, 11.69))  # A4 portrait
    grid = fig.add_gridspec(6, 4, height_ratios=[3.2, 0.45, 1.6, 1.6, 1.6, 1.6], width_ratios=[1.0, 1.0, 0.75, 1.45],
                            hspace=0.62, wspace=0.45, left=0.1, right=0.97)
    started = str(scalars.get("trial_start_utc") or "")
    title = (f"{scalars['trial']}" + (f", started {started} UTC" if started else "")
             + f": standing at {scalars['direction_deg']:.0f} deg"
             + (f", {scalars['subject_kind']} subject" if scalars.get("subject_kind") else "")
             + ("  (FELL at %.1f s)" % scalars["fall_time_s"] if scalars.get("fell") else ""))
    if scalars.get("subject_identified") is False:
        title += "\nsubject NOT IDENTIFIED: the point estimate's simulation, not a prediction of the person"
    fig.suptitle(title, fontsize=12)
    if scalars.get("warnings"):  # what the model cannot explain in the recordings (sysid.diagnostics)
        fig.text(0.02, 0.005, "\n".join(str(scalars["warnings"]).split(" | ")), fontsize=5, va="bottom",
                 wrap=True)
    # time-lapse of the feet, CoM and CoF (bow to the right)
    ax = fig.add_subplot(grid[0, :2])
    every = max(1, len(series["time"]) // 600)
    k = slice(None, None, every)
    la, lt, ra, rt = (series[f"deck_{n}"] for n in ("left_ankle", "left_toe", "right_ankle", "right_toe"))
    outlines = [np.asarray(series[f"outline_{side}"], float) for side in ("left", "right")
                if f"outline_{side}" in series]
    if len(outlines) == 2:
        for outline, color in zip(outlines, ("C1", "C4")):
            closed = np.vstack((outline, outline[:1]))
            ax.plot(closed[:, 0], closed[:, 1], "-", color=color, lw=0.9)
        both = np.vstack(outlines)
        hull = both[ConvexHull(both).vertices]
        hull = np.vstack((hull, hull[:1]))
        ax.plot(hull[:, 0], hull[:, 1], "-", color="C0", lw=1.2, label="mean base of support (insoles, heel to toe)")
    else:
        outline = np.array([la.mean(0), lt.mean(0), rt.mean(0), ra.mean(0), la.mean(0)])
        ax.plot(outline[:, 0], outline[:, 1], "-", color="C0", lw=1.0, label="mean feet (ankle-toe; no insole outline)")
    ax.plot(la[k, 0], la[k, 1], ".", ms=1.5, color="C1", label="left ankle")
    ax.plot(ra[k, 0], ra[k, 1], ".", ms=1.5, color="C4", label="right ankle")
    ax.plot(series["deck_com"][k, 0], series["deck_com"][k, 1], ".", ms=1.5, color="black", label="CoM")
    if "deck_cof_EXP" in series and np.isfinite(series["deck_cof_EXP"]).any():
        cof = series["deck_cof_EXP"]
        ax.plot(cof[k, 0], cof[k, 1], ".", ms=1.5, color="C3", label="CoF (insoles)")
    else:
        ax.plot(series["deck_cof"][k, 0], series["deck_cof"][k, 1], ".", ms=1.5, color="0.55",
                label="CoF (inverse dynamics; no insole CoF)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("X (bow), m")
    ax.set_ylabel("Y (port), m")
    ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, markerscale=4)
    ax.set_title("feet, CoM and CoF on the deck", fontsize=9)
    # Figure 5.19's directions, from the table below (inertial 4BAR-ACCEL r)
    ax = fig.add_subplot(grid[0, 2:])
    d = page_directions(scalars)
    for name, label, color in (("ship", "ship RMS motion", "C0"), ("correlation", "4BAR-ACCEL r", "C3"),
                               ("sway", "subject sway", "C2")):
        angle = np.radians(d[name])
        ax.annotate("", xy=(np.cos(angle), np.sin(angle)), xytext=(0, 0),
                    arrowprops=dict(arrowstyle="->", color=color, lw=1.5), gid=f"direction_{name}")
        ax.plot([], [], color=color, label=f"{label} {d[name]:.1f} deg")
    ax.axhline(0, color="0.6", lw=0.6)
    ax.axvline(0, color="0.6", lw=0.6)
    ax.set_xlim(-1.1, 1.1)
    ax.set_ylim(-1.1, 1.1)
    ax.set_aspect("equal")
    ax.set_xlabel("roll")
    ax.set_ylabel("pitch")
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title(f"section 5.8 ({d['reading']}): ship vs 4BAR {d['ship_vs_correlation']:.1f} deg, ship vs sway "
                 f"{d['ship_vs_sway']:.1f} deg\n4BAR-ACCEL r from the table below (inertial vertical); "
                 f"{d['status']}", fontsize=7)
    t = series["time"]
    spliced = _stretches(t, series["nav_splice"]) if "nav_splice" in series else []
    rows = ((2, "moment", MOMENTS, _MOMENT_PAIRS, 1.0, "N m", "reaction moment about A"),
            (4, "angle", ANGLES, _ANGLE_PAIRS, 180.0 / np.pi, "deg", "CoM angle from the inertial vertical"))
    for first, group, names, pairs, scale, unit, what in rows:
        for j, axis in enumerate(("roll", "pitch")):
            ax = fig.add_subplot(grid[first + j, :3])
            for name in names:
                y = series[f"{group}_{name}"][:, j] * scale
                ax.plot(*break_at_gaps(t, y - np.nanmean(y) if group == "moment" else y), lw=0.6, label=name)
            if group == "angle" and len(series.get("band_time", ())):  # sysid.uncertainty's 95 % envelope
                ax.fill_between(series["band_time"], series["band_low_inertial"][:, j] * scale,
                                series["band_high_inertial"][:, j] * scale, color="C0", alpha=0.25, lw=0,
                                label=f"4BAR 95 % ({scalars.get('draws', 0)} draws)")
            for a, b in spliced:
                ax.axvspan(a, b, color="0.85", lw=0, zorder=0)
            ax.set_ylabel(f"{axis} ({unit})", fontsize=8)
            ax.set_title(f"{what}, {axis}" + (" (means removed)" if group == "moment" else "")
                         + ("; grey: NAV stands in for the AHRS" if spliced else ""), fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
            if j == 0:
                ax.legend(fontsize=6, loc="upper right", ncol=3)
            else:
                ax.set_xlabel("time (s)", fontsize=8)
            table = fig.add_subplot(grid[first + j, 3])
            table.axis("off")
            if group == "angle":
                labels = ["pair", "r inert.", "r ship v."]
                cells = [[f"{a}-{b}", f"{scalars[f'angle_{a}_{b}_{axis}']:.3f}",
                          _cell(scalars.get(f"angle_person_{a}_{b}_{axis}"))] for a, b in pairs]
            else:
                labels = ["pair", "Pearson r"]
                cells = [[f"{a}-{b}", f"{scalars[f'{group}_{a}_{b}_{axis}']:.3f}"] for a, b in pairs]
            widths = [0.44, 0.28, 0.28] if group == "angle" else [0.5, 0.5]
            drawn = table.table(cellText=cells, colLabels=labels, loc="center", colWidths=widths,
                                gid=f"table_{group}_{axis}")
            drawn.auto_set_font_size(False)
            drawn.set_fontsize(TABLE_FONT_SIZE)
            drawn.scale(1.0, 1.5)
    return fig


def _cell(value) -> str:
    return f"{value:.3f}" if isinstance(value, (int, float)) and not isinstance(value, bool) else "-"


def write_page(series: Mapping, scalars: Mapping, stem: Path) -> list[Path]:
    """``stem.png`` and ``stem.pdf`` of the page; returns their paths."""
    fig = page_figure(series, scalars)
    paths = [Path(f"{stem}.png"), Path(f"{stem}.pdf")]
    fig.savefig(paths[0], dpi=PAGE_DPI)
    fig.savefig(paths[1])
    return paths
