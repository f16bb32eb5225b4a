"""The Appendix C page against itself, section 5.8 as written, and the labels of the two CoM-angle frames.

No pipeline run: each page is drawn from arrays and a summary made here with correlations drawn at random
over [-1, 1] (every quadrant, anti-phase included), so the checks hold for any trial, not the sample's six.
"""

import csv
import json

import numpy as np
import pytest

from diagrams.studies import appendix_c, directions, study_report, summary_figures
from diagrams.studies.appendix_c import PAGE_ARRAYS, page_figure, page_series
from diagrams.studies.stability import StabilityAnalysis, stability_series, table_5_4
from diagrams.studies.thesis_values import TABLE_5_4
from sysid import pipeline

PAIRS = [f"{g}_{a}_{b}_{axis}" for g, pairs in (("moment", appendix_c._MOMENT_PAIRS),
                                                 ("angle", appendix_c._ANGLE_PAIRS),
                                                 ("angle_person", appendix_c._ANGLE_PAIRS))
         for a, b in pairs for axis in ("roll", "pitch")]


def _scalars(rng, trial="s_trial1", direction_deg=0.0):
    """A trial summary with every field a page and the report draw, values drawn at random."""
    row = {"trial": trial, "subject": trial.split("_")[0], "direction_deg": direction_deg, "fell": False,
           "fall_time_s": float("nan"), "stable_throughout": True, "stability_margin_max": -0.5}
    row.update({k: float(rng.uniform(-1, 1)) for k in PAIRS})
    for what in ("ship", "sway", "sway_person"):
        for axis in ("roll", "pitch"):
            sd = float(rng.uniform(0.05, 3.0))
            mean = float(rng.uniform(-2, 2))
            row[f"{what}_sd_{axis}_deg"] = sd
            row[f"{what}_rms_abs_{axis}_deg"] = float(np.hypot(sd, mean))
            row[f"{what}_range_{axis}_deg"] = float(sd * rng.uniform(2.5, 4.0))
    written = directions.trial_directions(row, "as_written")
    row.update({f"direction_{k}_deg": written[k] for k in ("ship", "correlation", "sway", "ship_vs_correlation",
                                                           "ship_vs_sway")})
    row["direction_status"] = written["status"]
    return row


def _series(rng, frames=400, gap=(150, 180)):
    t = np.arange(frames) / 30.0
    keep = np.ones(frames, bool)
    keep[gap[0]:gap[1]] = False  # frames left out of the comparison
    out = {"time": t[keep]}
    for name in PAGE_ARRAYS[1:]:
        out[name] = rng.normal(size=(keep.sum(), 2)) * 0.01
    out["nav_splice"] = (np.arange(keep.sum()) > 300).astype(float)
    return out


def _table_cells(fig, gid):
    table = next(a for ax in fig.axes for a in ax.tables if a.get_gid() == gid)
    cells = table.get_celld()
    rows = 1 + max(r for r, _ in cells)
    cols = 1 + max(c for _, c in cells)
    return [[cells[r, c].get_text().get_text() for c in range(cols)] for r in range(rows)]


def _arrow_angle(fig, name):
    arrow = next(a for ax in fig.axes for a in ax.texts if a.get_gid() == f"direction_{name}")
    x, y = arrow.xy
    return np.degrees(np.arctan2(y, x))


@pytest.mark.parametrize("seed", range(8))
def test_the_correlation_arrow_is_the_direction_of_the_r_the_page_prints(seed):
    """The issue's subject01_trial3: an arrow at 44 deg from person-frame |r| beside a table whose r give 13 deg.
    Here the arrow is read back from the figure and compared with atan2 of the printed 4BAR-ACCEL r (inertial
    column), to the rounding of three printed decimals."""
    rng = np.random.default_rng(seed)
    scalars = _scalars(rng)
    # the earlier pages' arrow: person-frame |r|, a direction the page's tables do not print
    scalars["direction_correlation_deg"] = float(np.degrees(np.arctan2(abs(scalars["angle_person_4BAR_ACCEL_pitch"]),
                                                                       abs(scalars["angle_person_4BAR_ACCEL_roll"]))))
    fig = page_figure(_series(rng), scalars)
    printed = {}
    for axis in ("roll", "pitch"):
        cells = _table_cells(fig, f"table_angle_{axis}")
        header, rows = cells[0], {row[0]: row for row in cells[1:]}
        printed[axis] = float(rows["4BAR-ACCEL"][header.index("r inert.")])
    expected = np.degrees(np.arctan2(printed["pitch"], printed["roll"]))
    # three decimals move the angle by at most 0.0005 sqrt(2) / |r| rad
    tolerance = np.degrees(0.0005 * np.sqrt(2) / np.hypot(printed["roll"], printed["pitch"])) + 1e-9
    assert abs(directions.angle_between(_arrow_angle(fig, "correlation"), expected)) <= tolerance
    # the ship and sway arrows are section 5.8's as-written directions of the same summary
    written = directions.trial_directions(scalars, "as_written")
    for name in ("ship", "sway"):
        assert directions.angle_between(_arrow_angle(fig, name), written[name]) < 1e-9


def test_the_page_labels_each_frame_and_prints_each_frames_own_r():
    rng = np.random.default_rng(11)
    scalars = _scalars(rng)
    fig = page_figure(_series(rng), scalars)
    for axis in ("roll", "pitch"):
        cells = _table_cells(fig, f"table_angle_{axis}")
        assert cells[0] == ["pair", "r inert.", "r ship v."]
        for row in cells[1:]:
            a, b = row[0].split("-")
            assert float(row[1]) == pytest.approx(scalars[f"angle_{a}_{b}_{axis}"], abs=5e-4)
            assert float(row[2]) == pytest.approx(scalars[f"angle_person_{a}_{b}_{axis}"], abs=5e-4)
    titles = [ax.get_title() for ax in fig.axes]
    assert sum("CoM angle from the inertial vertical" in t for t in titles) == 2


def test_lines_break_at_the_frames_left_out_and_the_nav_stretch_is_shaded():
    rng = np.random.default_rng(3)
    series = _series(rng)
    fig = page_figure(series, _scalars(rng))
    moment = next(ax for ax in fig.axes if ax.get_title().startswith("reaction moment about A, roll"))
    x = moment.lines[0].get_xdata()
    assert np.isnan(x).sum() == 1  # one gap, one break
    k = int(np.flatnonzero(np.isnan(x))[0])
    assert x[k + 1] - x[k - 1] > 29 / 30.0 - 1e-9  # across the 30 frames left out
    assert "NAV" in moment.get_title() and moment.patches  # the spliced stretch shaded


@pytest.mark.parametrize("r_roll, r_pitch, status", [
    (0.9, 0.3, "tracking"), (-0.7, -0.4, "anti_phase"), (-0.66, 0.18, "mixed"), (0.82, 0.80, "degenerate"),
    (0.05, -0.04, "undefined"), (0.6, -0.05, "tracking")])
def test_correlation_status_names_the_points_without_a_direction(r_roll, r_pitch, status):
    assert directions.correlation_status(r_roll, r_pitch) == status


def test_as_written_scales_each_axis_by_its_range_and_keeps_the_sign_of_r():
    row = {"ship_rms_abs_roll_deg": 2.0, "ship_range_roll_deg": 4.0, "ship_rms_abs_pitch_deg": 1.0,
           "ship_range_pitch_deg": 1.0, "sway_rms_abs_roll_deg": 1.0, "sway_range_roll_deg": 1.0,
           "sway_rms_abs_pitch_deg": 3.0, "sway_range_pitch_deg": 3.0,
           "angle_4BAR_ACCEL_roll": -0.5, "angle_4BAR_ACCEL_pitch": -0.5}
    d = directions.trial_directions(row, "as_written")
    assert d["ship"] == pytest.approx(np.degrees(np.arctan2(1.0, 0.5)))  # (2/4, 1/1)
    assert d["sway"] == pytest.approx(45.0)
    assert d["correlation"] == pytest.approx(-135.0) and d["status"] == "anti_phase"
    assert d["ship_vs_correlation"] == pytest.approx(180.0 - (np.degrees(np.arctan2(1.0, 0.5)) - 45.0))
    unscaled = directions.trial_directions(row, "as_written_unscaled")
    assert unscaled["ship"] == pytest.approx(np.degrees(np.arctan2(1.0, 2.0)))


def test_anti_phase_trials_are_left_out_of_the_statistic_and_named():
    rng = np.random.default_rng(5)
    rows = [_scalars(rng, f"s{k}_trial1") for k in range(30)]
    for row in rows[:5]:
        row["angle_4BAR_ACCEL_roll"], row["angle_4BAR_ACCEL_pitch"] = -0.8, -0.6
    stats = {(s["quantity"], s["reading"]): s for s in directions.direction_statistics(rows)}
    s = stats["ship_vs_correlation", "as_written"]
    named = s["anti_phase_trials"].split()
    assert {r["trial"] for r in rows[:5]} <= set(named)
    kept = [directions.trial_directions(r)["ship_vs_correlation"] for r in rows
            if directions.trial_directions(r)["status"] == "tracking" and r["trial"] not in s["outlier_trials"].split()]
    assert s["used"] == len(kept) and s["mean_deg"] == pytest.approx(np.mean(kept))
    assert s["thesis_mean_deg"] == 8.85 and s["thesis_sd_deg"] == 6.03
    # |r| hides them: the earlier reading has no anti-phase trial
    assert not stats["ship_vs_correlation", "about_mean_person"]["anti_phase_trials"]


def test_one_representative_trial_per_kind_whatever_the_kinds():
    rows = []
    for kind, subjects in (("model", "ab"), ("off_model", "c"), ("independent", "de")):
        for s in subjects:
            for k, direction in enumerate((0.0, 45.0, 90.0)):
                rows.append({"trial": f"{s}_trial{k}", "direction_deg": direction, "fell": False,
                             "subject_kind": kind, "angle_person_4BAR_ACCEL_roll": 0.1 * k + 0.01 * ord(s),
                             "angle_person_4BAR_ACCEL_pitch": 0.5})
    picked = summary_figures.representative_trials(rows)
    assert set(picked) == {"model", "off_model", "independent"}
    assert picked["off_model"] == "c_trial1"  # the median of its three
    for kind, key in picked.items():
        assert next(r for r in rows if r["trial"] == key)["subject_kind"] == kind
    # an output without kinds falls back on the identified reference
    for r in rows:
        del r["subject_kind"]
        r["subject_error_reference"] = "ship_vertical" if r["trial"][0] in "ab" else "acceleration_vector"
    assert set(summary_figures.representative_trials(rows)) == {"identified ship_vertical",
                                                                "identified acceleration_vector"}


def _analysis(rng, points=20, branches=14):
    ev = rng.normal(-5, 2, size=(points, branches)) + 0j
    ev[:, -2:] += 1j * np.array([2.0, -2.0])
    return StabilityAnalysis(time=np.arange(points) * 0.5, state_matrices=np.zeros((points, 0, 0)), eigenvalues=ev,
                             partners=np.arange(branches), com_angle=np.zeros(points), state_names=())


def test_table_5_4_ranks_the_branches_and_puts_the_thesis_row_of_the_same_rank_beside():
    rows = table_5_4(_analysis(np.random.default_rng(2)))
    assert [r["rank"] for r in rows] == list(range(14))
    assert all(a["mean_re"] <= b["mean_re"] for a, b in zip(rows, rows[1:]))
    thesis = sorted(r[0] for r in TABLE_5_4)
    assert [r["thesis_mean_re"] for r in rows] == thesis
    assert all(r["stable"] == (r["max_re"] < 0) for r in rows)


def test_the_report_writes_the_bar_and_a_readme_that_describes_every_column(tmp_path):
    """write_report on a folder of made-up trial files: statistics.csv with the thesis' values beside,
    table_5_4.csv, Figure 5.13, README.md naming every column written; summary.txt labels both frames."""
    rng = np.random.default_rng(7)
    rows = []
    kinds = ("model", "off_model")
    for s, kind in zip(("subject01", "subject02"), kinds):
        for k, direction in enumerate((0.0, 45.0, 90.0)):
            row = _scalars(rng, f"{s}_trial{k + 1}", direction)
            row.update(subject_kind=kind, stage="study",
                       **{f"moment_rms_{n}_{a}_Nm": float(rng.uniform(5, 50)) for n in ("4BAR", "ID", "EXP")
                          for a in ("roll", "pitch")},
                       **{f"joint_ID_slope_{j}_pitch": float(rng.uniform(0, 0.6)) for j in ("knee", "hip", "neck")},
                       **{f"joint_rigid_ratio_{j}_pitch": 0.3 for j in ("knee", "hip", "neck")})
            rows.append(row)
            (tmp_path / "trials").mkdir(exist_ok=True)
            (tmp_path / "trials" / f"{row['trial']}.json").write_text(json.dumps(row))
            series = {**_series(rng), **stability_series(_analysis(rng))}
            np.savez_compressed(tmp_path / "trials" / f"{row['trial']}.npz", **series)
    pipeline.write_report(tmp_path, pages=False)
    stats = list(csv.DictReader(open(tmp_path / "statistics.csv", encoding="utf-8")))
    by = {(s["quantity"], s["reading"]): s for s in stats}
    assert float(by["ship_vs_correlation", "as_written"]["thesis_value"]) == 8.85
    assert float(by["ship_vs_sway", "as_written"]["thesis_sd_deg"]) == 7.69
    assert all(s["note"] for s in stats)
    assert all(s["thesis_value"] or s["thesis_low"] for s in stats)  # a thesis value beside every row
    table = list(csv.DictReader(open(tmp_path / "table_5_4.csv", encoding="utf-8")))
    assert len(table) == 6 * 14 and all(r["thesis_mean_re"] for r in table)
    assert (tmp_path / "figures" / "figure_5_13_stability_eigenvalues.png").read_bytes()[:4] == b"\x89PNG"
    readme = (tmp_path / "README.md").read_text(encoding="utf-8")
    for name in ("trials.csv", "statistics.csv", "table_5_4.csv"):
        header = next(csv.reader(open(tmp_path / name, encoding="utf-8")))
        for column in header:
            assert study_report.describe_column(column), (name, column)
            assert f"| `{column}` |" in readme
    for label in ("4BAR", "ACCEL", "ID", "EXP", "BVH"):
        assert f"**{label}**" in readme
    assert "not described" not in readme
    # summary.txt: each frame's r under its own label
    lines = (tmp_path / "summary.txt").read_text().splitlines()
    header = next(k for k, line in enumerate(lines) if line.startswith("trial "))
    assert "4BAR-ACCEL inertial" in lines[header] and "4BAR-ACCEL ship-vert" in lines[header]
    for row in rows:
        line = next(line for line in lines if line.startswith(row["trial"]))
        numbers = [float(v) for v in line.replace(",", " ").split()[3:11]]
        assert numbers[2:4] == pytest.approx([row["angle_4BAR_ACCEL_roll"], row["angle_4BAR_ACCEL_pitch"]], abs=5e-4)
        assert numbers[4:6] == pytest.approx([row["angle_person_4BAR_ACCEL_roll"],
                                              row["angle_person_4BAR_ACCEL_pitch"]], abs=5e-4)


def test_page_series_keeps_the_insoles_outlines_cof_and_nav_stretch():
    class Comparison:
        time = np.arange(5.0)
        moments = {n: np.zeros((5, 2)) for n in appendix_c.MOMENTS}
        angles = {n: np.zeros((5, 2)) for n in appendix_c.ANGLES}
        angles_person = angles
        feet = {"left_ankle": np.zeros((5, 2)), "cof_EXP": np.ones((5, 2))}
        joint_moments, forces = {}, {}
        outlines = {"left": np.ones((7, 2))}
        nav_splice = np.array([0, 0, 1, 1, 0], bool)

    out = page_series(Comparison())
    assert out["deck_cof_EXP"].shape == (5, 2) and out["outline_left"].shape == (7, 2)
    assert out["nav_splice"].tolist() == [0, 0, 1, 1, 0]


def test_the_trials_start_is_its_first_capture_frame_on_the_navs_utc_clock():
    """Appendix C's pages name the trial's start date and time: the first BVH frame, placed on the NAV's UTC
    clock by the processing's offsets. Against the sample's truth: the session's UTC start plus the motion
    capture's own-clock offset to the true clock, to the NAV clock's own offset from true time (the recipe's
    bound) and a frame."""
    from datetime import datetime, timedelta

    study = pipeline.open_study("sample")
    recipe = json.loads((study.folder / "truth" / "recipe.json").read_text())
    for subject, number in (("subject01", 1), ("subject02", 3)):
        trial = next(t for t in study.trials if t.subject == subject and t.trial == number)
        truth, _ = study.truth(trial)
        processed = pipeline._process_one("sample", subject, number)
        started = datetime.fromisoformat(processed.start_utc + "+00:00")
        epoch = datetime.fromisoformat(recipe["first_session"]) + timedelta(
            seconds=(int(subject[-2:]) - 1) * recipe["session_interval"])
        first_frame = float(processed.capture_time[0] - truth["offsets_to_ahrs_clock"]["motion_capture"])
        expected = epoch + timedelta(seconds=first_frame + truth["clock_offsets_to_true"]["motion_capture"])
        bound = max(abs(v) for v in recipe["nav_offset"]) + 1.0
        assert abs((started - expected).total_seconds()) <= bound, (subject, started, expected)


def test_the_printed_controller_drops_only_the_ankles_feedback():
    from diagrams.systems.controllers import SensoryControllerParameters

    rng = np.random.default_rng(13)
    for _ in range(5):
        c = SensoryControllerParameters(roll_gain=float(rng.uniform(500, 4000)), pitch_gain=float(rng.uniform(500, 4000)),
                                        distribution=(1.0, *rng.uniform(0.05, 1.0, 3)))
        printed = pipeline.printed_controller(c)
        assert printed.distribution[0] == 0.0 and tuple(printed.distribution[1:]) == tuple(c.distribution[1:])
        assert (printed.roll_gain, printed.pitch_gain, printed.error_reference) == (c.roll_gain, c.pitch_gain,
                                                                                    c.error_reference)
