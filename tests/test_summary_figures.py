"""The study figures of chapter 5 (diagrams.studies.summary_figures) and the inverse-dynamics joint quantities
compare_trial adds for them.

A small study: subject01 of the bundled sample (three trials, at 0, 45 and 90 deg), identified quickly
(no bootstrap, two ankle delays) and simulated without the stability study, once through ``run_pipeline``
(the figures it writes) and once stage by stage (the quantities behind them).
"""

import csv
import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from diagrams.parameters import DOF_NAMES, JOINT_NAMES
from diagrams.studies import summary_figures
from diagrams.studies.appendix_c import page_series
from sysid import pipeline
from tests.sample_cache import quickly_identified, subject_trials

SUBJECT = "subject01"


@pytest.fixture(scope="module")
def pipeline_output(tmp_path_factory):
    sample = pipeline.open_study("sample")
    study = dataclasses.replace(sample, trials=tuple(t for t in sample.trials if t.subject == SUBJECT))
    out = tmp_path_factory.mktemp("pipeline") / "results"
    # no calibration and no draws: the figures draw the trials, not the bands of the gains' uncertainty
    pipeline.run_pipeline(study, out, stage="simulate", workers=2, bootstrap=0, delays=[0.0, 0.1], calibrate=0,
                          draws=0)
    return out


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    # the sample as processed and the subject identified once for the run (tests/sample_cache.py)
    processed, models = subject_trials(SUBJECT), quickly_identified(SUBJECT)
    sims = pipeline.simulate_trials(models, processed, stability_interval=None, workers=2)
    out = tmp_path_factory.mktemp("summary") / "results"
    for key, sim in sims.items():  # the trial files of run_pipeline's simulate stage
        (out / "trials").mkdir(parents=True, exist_ok=True)
        np.savez_compressed(out / "trials" / f"{key}.npz", **page_series(sim.comparison))
        pipeline._write_json(out / "trials" / f"{key}.json", {**sim.summary(), "stage": "simulate"})
    return processed, models, sims, out


def _compared_frames(response, result):
    """compare_trial's frames: valid ones inside the simulated span, after its settling."""
    frames = np.flatnonzero(response.valid)
    t0 = response.time[frames[0]]
    since = response.time[frames] - t0
    return frames[(since >= pipeline.SETTLING) & (since <= result.time[-1] + 1e-9)]


@pytest.mark.slow
def test_the_pipeline_writes_every_figure_as_a_png_and_names_them_in_the_summary(pipeline_output):
    out = pipeline_output
    written = sorted(p.name for p in (out / "figures").iterdir())
    # every figure but 5.13, which needs the stability stage; no temporary file left
    assert written == sorted(f"{name}.png" for name in summary_figures.FIGURE_NAMES
                             if not name.startswith("figure_5_13"))
    for name in written:
        data = (out / "figures" / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000, name
    first = (out / "summary.txt").read_text().splitlines()[0]
    assert f"{len(summary_figures.FIGURE_NAMES) - 2} study figures" in first and "figures/" in first
    assert not list(out.parent.glob(".*partial"))
    # trials.csv holds the new correlations, and its string rows choose the trials the JSON rows do
    rows = list(csv.DictReader(open(out / "trials.csv", encoding="utf-8")))
    assert all(-1.0 <= float(r["joint_ID_ankle_knee_pitch"]) <= 1.0 for r in rows)
    assert all(-1.0 <= float(r["force_ID_EXP"]) <= 1.0 for r in rows)
    picked = summary_figures.representative_trials(rows)
    assert picked == summary_figures.representative_trials(pipeline.read_trials(out))
    assert picked == {"model": f"{SUBJECT}_trial2"}  # one kind of subject (the sample's truth), its median trial
    by_direction = summary_figures.representative_trials(rows, by="direction")
    assert by_direction == {0.0: f"{SUBJECT}_trial1", 45.0: f"{SUBJECT}_trial2", 90.0: f"{SUBJECT}_trial3"}


@pytest.mark.slow
def test_figures_name_their_thesis_figure_and_label_their_axes_with_units(study):
    _, _, _, out = study
    rows = pipeline.read_trials(out)
    figures = summary_figures.summary_figures(rows, summary_figures._npz_reader([out]))
    assert list(figures) == [n for n in summary_figures.FIGURE_NAMES if not n.startswith("figure_5_13")]
    for name, fig in figures.items():
        assert fig.get_suptitle().split(":")[0].split(" over")[0] == summary_figures.FIGURE_NAMES[name], name
        for ax in fig.axes:
            labels = [ax.get_ylabel()] + [ax.get_xlabel()] * ax.get_subplotspec().is_last_row()
            for label in labels:
                assert "(" in label and label.endswith(")"), (name, label)  # a unit in brackets


@pytest.mark.slow
def test_id_joint_correlations_are_pearson_r_of_the_joint_moments_in_person_axes(study):
    """The knee, hip and neck moments of inverse dynamics (child link frames) turned into P by an independent
    rotation (scipy's intrinsic XYZ = Rx Ry Rz); the ankle's equals ID's ankle moment about A."""
    _, models, sims, _ = study
    for key, sim in sims.items():
        response = models[SUBJECT].responses[key]
        frames = _compared_frames(response, sim.result)
        angles = np.zeros((len(frames), 12))
        angles[:, np.asarray(response.params.free)] = response.positions[frames]
        R_PL = Rotation.identity(len(frames))
        person = {}
        for k, joint in enumerate(JOINT_NAMES):
            R_PL = R_PL * Rotation.from_euler("XYZ", angles[:, 3 * k:3 * k + 3])
            person[joint] = R_PL.apply(response.joint_moments[frames, 3 * k:3 * k + 3])[:, :2]
        comparison = sim.comparison
        np.testing.assert_allclose(comparison.joint_moments["ankle"], comparison.moments["ID"], atol=1e-9)
        free = dict(zip(DOF_NAMES, response.params.free))
        expected = {f"joint_ID_ankle_{joint}_{axis}": np.corrcoef(person["ankle"][:, j], person[joint][:, j])[0, 1]
                    for joint in ("knee", "hip", "neck") for j, axis in enumerate(("roll", "pitch"))
                    if free[f"{joint}_{axis}"]}
        assert set(expected) == {k for k in comparison.correlations if k.startswith("joint_ID_")}
        assert "joint_ID_ankle_knee_roll" not in expected  # the knee does not roll in the controlled model
        for name, r in expected.items():
            assert comparison.correlations[name] == pytest.approx(r, abs=1e-12), (key, name)
        for joint in ("knee", "hip", "neck"):
            np.testing.assert_allclose(comparison.joint_moments[joint], person[joint], atol=1e-9)


@pytest.mark.slow
def test_joints_higher_up_carry_a_smaller_share_of_the_ankle_pitch_moment(study):
    """Figure 5.8's slopes: each joint's pitch moment supports the links above it, fewer the higher it is."""
    _, _, sims, _ = study
    for key, sim in sims.items():
        m = sim.comparison.joint_moments
        slopes = [np.polyfit(m["ankle"][:, 1], m[joint][:, 1], 1)[0] for joint in ("knee", "hip", "neck")]
        assert 1.0 > slopes[0] > slopes[1] > slopes[2] > 0.0, (key, slopes)


@pytest.mark.slow
def test_normal_forces_of_inverse_dynamics_and_instruments_carry_the_subjects_weight(study):
    """Figure 5.2's forces: the mean deck normal force is m g (the ship's heave averages out), both ways."""
    _, models, sims, _ = study
    mass = sum(link.mass for link in models[SUBJECT].params.links)
    weight = mass * models[SUBJECT].params.gravity
    for key, sim in sims.items():
        forces = sim.comparison.forces
        measured = np.isfinite(forces["EXP"])
        assert measured.mean() > 0.5, key
        assert np.mean(forces["ID"]) == pytest.approx(weight, rel=0.01), key
        assert np.mean(forces["EXP"][measured]) == pytest.approx(np.mean(forces["ID"][measured]), rel=0.01), key
        assert sim.comparison.correlations["force_ID_EXP"] > 0.9, key


def _row(trial, direction, roll, pitch, fell=False):
    return {"trial": trial, "direction_deg": direction, "fell": fell,
            "angle_person_4BAR_ACCEL_roll": roll, "angle_person_4BAR_ACCEL_pitch": pitch}


def test_representative_trial_is_the_median_of_its_direction_among_those_standing():
    rows = [_row("a", 0.0, 0.9, 0.7),  # score 0.8
            _row("b", 0.0, 0.1, 0.3),  # 0.2
            _row("c", 0.0, 0.5, 0.5),  # 0.5: the median of a, b, c, e
            _row("d", 0.0, 0.6, 0.6, fell=True),  # 0.6, fell: not a candidate
            _row("e", 0.0, 0.2, 0.6),  # 0.4: the lower middle of four
            _row("f", 0.0, float("nan"), 0.9),  # no score
            _row("g", 45.0, 0.3, 0.3, fell=True),  # everyone at 45 fell: chosen among them
            _row("h", 45.0, 0.1, 0.1, fell="True"),  # a CSV row's string
            _row("i", 90.0, "0.7", "0.5")]  # a CSV row's strings
    assert summary_figures.representative_trials(rows, by="direction") == {0.0: "e", 45.0: "h", 90.0: "i"}
    rows.append(_row("j", 0.0, 0.45, 0.45))  # five candidates: 0.2 0.4 0.45 0.5 0.8
    assert summary_figures.representative_trials(rows, by="direction")[0.0] == "j"


@pytest.mark.slow
def test_an_output_without_the_joint_series_draws_what_it_can(study):
    _, _, _, out = study
    rows = pipeline.read_trials(out)
    full = summary_figures._npz_reader([out])

    def old(key):
        series = full(key)
        return {k: v for k, v in series.items() if not k.startswith(("joint_ID_", "force_", "angle_person_"))}

    figures = summary_figures.trial_figures(rows, old)
    assert set(figures) == {"figure_5_02_EXP_vs_ID_moments_forces", "figure_5_10_ACCEL_vs_4BAR_CoM_angles",
                            "figure_5_11_EXP_vs_4BAR_moments", "figure_5_12_ID_vs_4BAR_moments"}
    assert "no forces" in figures["figure_5_02_EXP_vs_ID_moments_forces"].get_suptitle()
    assert len(figures["figure_5_02_EXP_vs_ID_moments_forces"].axes) == 2 * 1  # moments only, one kind of subject
    assert len(figures["figure_5_10_ACCEL_vs_4BAR_CoM_angles"].axes) == 2  # the inertial frame only
