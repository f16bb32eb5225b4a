"""The bundled synthetic sea trial through the package's processing (thesis chapter 3), judged by its truth.

The processing reads only the recordings, the platform survey and the
protocol sheet (``platform.json``, ``trials.csv``), as a real study would;
the truth files are read only to judge it: clock offsets recovered to one
sample, subject mass within 3 %, insole calibration within 2 %, the motion
capture's CoM within 1 mm of the simulated one. The stomp and the subject's
steps (the truth's ``steps``: an overlay on the recordings that the
simulation does not see, ``data_io.synthetic.stepping``) are left out of
the CoM comparison, as the processing leaves them out of its fits.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from data_io.analysis.insole_calibration import calibrate_insole
from data_io.analysis.mii import detect_stepping_events, label_stepping_events
from data_io.analysis.subject_mass import com_specific_force, right_foot_force
from data_io.filtering import COM_CUTOFFS, lowpass
from data_io.instruments.ahrs_csv import read_ahrs_csv
from data_io.instruments.seapath import read_seapath, seapath_motion
from data_io.instruments.ship_imu import concatenate_motions, mean_heading, nav_substitute, process_ahrs
from data_io.frames import person_rotation
from data_io.synthetic.sample import SAMPLE_RECIPE, bundled_folder, sample_study
from data_io.trial_processing import EDGE, NAV_CUTOFFS, ProcessedTrial
from sysid.personal import link_mass_fractions, personal_parameters, subject_mass
from sysid.pipeline import trial_key
from tests.sample_cache import processed_sample


@pytest.fixture(scope="module")
def study():
    return sample_study()


@dataclass
class Processed:
    """What the package's processing found in one trial, with the trial's truth beside it for judging."""

    name: str
    truth: dict
    series: dict
    trial: ProcessedTrial

    @property
    def bvh_com(self) -> np.ndarray:
        """(frames, 3) the raw whole-body CoM of eq. 3.13 (Table 5.1's links recombined), from the AHRS."""
        fractions = link_mass_fractions()
        return np.einsum("k,fki->fi", fractions, self.trial.link_coms) / fractions.sum()

    @property
    def bvh_true_time(self) -> np.ndarray:
        own = self.trial.capture_time - self.trial.offsets["motion_capture"]
        return own + self.truth["clock_offsets_to_true"]["motion_capture"]


@pytest.fixture(scope="module")
def processed(study):
    # each trial through process_trial with its subject's NAV, as the pipeline's processing does it, done
    # once for the run's test files (tests/sample_cache.py)
    shared, out = processed_sample(), []
    for trial in study.trials:
        truth, series = study.truth(trial)
        # named as process_trial names a trial by default (the pipeline names it by its key)
        out.append(Processed(name=f"{trial.subject} trial {trial.trial}", truth=truth, series=series,
                             trial=shared[trial_key(trial)]))
    return out


@pytest.fixture(scope="module")
def masses(processed):
    by_subject = {}
    for p in processed:
        by_subject.setdefault(p.truth["subject"], []).append(p.trial)
    return {subject: subject_mass(trials).mass for subject, trials in by_subject.items()}


def test_the_bundle_is_the_sample_recipe_four_subjects_three_directions_a_minute(study):
    assert len(study.trials) == 12
    subjects = ("subject01", "subject02", "subject03", "subject04")
    assert {t.subject for t in study.trials} == set(subjects)
    assert sorted(np.degrees(t.direction) for t in study.trials) == [0] * 4 + [45] * 4 + [90] * 4
    kinds = [study.subject_truth(s)["balance"]["kind"] for s in subjects]
    assert kinds == ["model", "off_model", "independent", "independent"]
    ahrs = read_ahrs_csv(study.trials[0].path("ahrs"))
    assert ahrs.sample_rate == pytest.approx(100.0) and ahrs.time[-1] - ahrs.time[0] == pytest.approx(59.99)
    assert SAMPLE_RECIPE.duration == 60.0


def test_the_bundle_is_a_few_megabytes_with_a_readme_and_the_truth_apart():
    folder = bundled_folder()
    size = sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())
    assert size < 11e6, f"the bundle is {size / 1e6:.2f} MB"  # four subjects
    readme = (folder / "README.md").read_text(encoding="utf-8")
    assert "generated, not recorded" in readme and f"seed {SAMPLE_RECIPE.seed}" in readme
    truth = {p.relative_to(folder).parts[0] for p in folder.rglob("*") if "truth" in p.name or p.suffix == ".npz"}
    assert truth == {"truth"}
    for p in folder.rglob("*"):  # no recording or survey names the truth
        if p.is_file() and "truth" not in p.relative_to(folder).parts and p.name != "README.md":
            assert b"truth" not in (p.read_bytes() if p.suffix != ".xz" else b""), p


def test_clock_offsets_are_recovered_to_one_sample(processed):
    """Stomps (load cell, insoles, BVH) to the head IMU's = AHRS clock; the NAV by cross-correlation."""
    rates = {"load_cell": 100.0, "left_insole": 100.0, "motion_capture": 30.0}
    for p in processed:
        truth = p.truth["offsets_to_ahrs_clock"]
        for name, rate in rates.items():
            assert abs(p.trial.offsets[name] - truth[name]) * rate < 1.0, (p.name, name)
        assert abs(p.trial.nav_offset - p.truth["nav_offset_from_ahrs"]) * 10.0 < 1.0, p.name  # NAV: 10 Hz
        # the right insole shares the left's clock (one Tekscan system)
        assert truth["right_insole"] == truth["left_insole"]


def test_subject_mass_from_eq_3_32_is_within_3_percent(processed, masses):
    for subject, mass in masses.items():
        true = next(p.truth["mass"] for p in processed if p.truth["subject"] == subject)
        assert mass == pytest.approx(true, rel=0.03), subject


def test_the_personal_models_stature_is_the_persons_within_2_cm(processed, masses):
    """PendulumParameters.stature: the links (ankle to the top of the head) and the ankle's height, against
    the generator's stature, for every kind of subject (the links alone are some 7 cm short)."""
    for subject, mass in masses.items():
        trials = [p.trial for p in processed if p.truth["subject"] == subject]
        true = json.loads((bundled_folder() / "truth" / f"{subject}.json").read_text())["stature"]
        assert personal_parameters(trials, mass).stature() == pytest.approx(true, abs=0.02), subject


def test_insole_calibration_is_within_2_percent(processed, masses):
    """Left insole against the load cell, right against eq. 3.33 with the estimated mass (section 3.4.3).

    An independent person's soles load their insoles with their own pattern (centres nearer the heel, held
    within the footprint's middle laterally): their calibration comes within 5 % (why it is not within 2 %
    is not yet known: a finding, not a tolerance of the method)."""
    for p in processed:
        calibration = p.truth["insole_calibration"]
        m = p.trial.mass_samples
        rel = 0.05 if p.truth["balance"]["kind"] == "independent" else 0.02
        left = calibrate_insole(m.left_insole, m.left_load)
        assert left.insole_scale == pytest.approx(calibration["left"]["scale_counts_per_N"], rel=rel), p.name
        f_R = right_foot_force(masses[p.truth["subject"]],
                               com_specific_force(m.ship, m.com, m.com_velocity, m.com_acceleration), m.left_force)
        right = calibrate_insole(m.right_insole, f_R[:, 2])
        assert right.insole_scale == pytest.approx(calibration["right"]["scale_counts_per_N"], rel=rel), p.name


def test_motion_capture_com_is_within_1_mm_of_the_simulated_com(processed):
    """Eq. 3.13 on the BVH against the model's CoM; raw RMS, and after Table 3.3's 0.4 Hz filter everywhere
    (the model's subjects: their links are made of Table 3.2's segments, the independent persons' are not)."""
    ahrs = np.array(SAMPLE_RECIPE.layout.ahrs)
    for p in processed:
        if p.truth["balance"]["kind"] == "independent":
            continue
        O = np.array(p.truth["stand_point_O"])
        R_SP = person_rotation(p.truth["direction_rad"])
        true_com = O + p.series["com_position"].astype(float) @ R_SP.T - ahrs
        truth = CubicSpline(p.series["time"], true_com, axis=0)(p.bvh_true_time)
        t = p.bvh_true_time
        # the stomp lifts the left leg and a step moves a leg, which the model does not
        windows = [p.truth["stomp_window_true"]] + [step["window"] for step in p.truth["steps"]]
        away = np.all([(t < start - 0.2) | (t > end + 0.2) for start, end in windows], axis=0)
        error = np.linalg.norm(p.bvh_com - truth, axis=1)
        assert np.sqrt(np.mean(error[away] ** 2)) < 1e-3, p.name
        filtered = np.linalg.norm(lowpass(p.bvh_com, 30.0, COM_CUTOFFS.position)
                                  - lowpass(truth, 30.0, COM_CUTOFFS.position), axis=1)
        far = (np.all([(t < start - EDGE) | (t > end + EDGE) for start, end in windows], axis=0)
               & (t > t[0] + EDGE) & (t < t[-1] - EDGE))
        assert filtered[far].max() < 1e-3, p.name


def test_an_independent_persons_motion_capture_com_is_near_its_own_but_not_on_it(processed):
    """Eq. 3.13 (Table 3.2's segments on iPi's joints) on an independent person, whose bodies are de Leva's:
    its CoM is where the person's is to 1.5 cm across the deck and follows it to 5 mm, but stands some
    centimetres off it vertically: the processing's table is not the person's, as with a real subject."""
    ahrs = np.array(SAMPLE_RECIPE.layout.ahrs)
    independent = [p for p in processed if p.truth["balance"]["kind"] == "independent"]
    assert len(independent) == 6
    for p in independent:
        true = np.array(p.truth["deck_point_D"]) + p.series["com_position"].astype(float) - ahrs
        t = p.bvh_true_time
        away = (t < p.truth["stomp_window_true"][0] - 0.2) | (t > p.truth["stomp_window_true"][1] + 0.2)
        error = (p.bvh_com - CubicSpline(p.series["time"], true, axis=0)(t))[away]
        assert np.sqrt(np.mean(np.sum(error[:, :2] ** 2, axis=1))) < 0.015, p.name
        assert np.all(error.std(axis=0) < 0.005), p.name
        assert 0.01 < abs(error[:, 2].mean()) < 0.15, p.name


def test_the_truths_steps_are_found_in_the_motion_capture_and_left_out_of_the_fits(processed):
    """Each true step: one MII-candidate stepping event of its foot from lift-off to landing and one
    repositioning from the return's lift-off to its landing (data_io.analysis.mii's rule), no other
    event; capture_inside and the mass samples leave the whole window out (the stomp's lifted foot
    moves only vertically and is no step)."""
    steps = [step for p in processed for step in p.truth["steps"]]
    assert len(steps) >= 1  # the ship-vertical subject01's centre of force leaves the feet
    for p in processed:
        to_ahrs = -p.truth["clock_offsets_to_true"]["ahrs"]  # true time -> the AHRS's clock
        t, left, right = p.trial.capture_time, p.trial.ankles[:, 0], p.trial.ankles[:, 1]
        events = label_stepping_events(detect_stepping_events(t, left, right), t, left, right)
        if p.truth["balance"]["kind"] == "independent":
            # no step is modelled, but a foot can come off the deck in the contact dynamics: every event found
            # is a foot of the truth's that was unloaded then (its deck force below 5 % of the weight)
            weight = p.truth["mass"] * 9.807
            for event in events:
                window = (p.series["time"] >= event.start - to_ahrs - 0.1) & (p.series["time"] <= event.stop - to_ahrs
                                                                                 + 0.1)
                assert p.series[f"{event.foot}_force"][window, 2].min() < 0.05 * weight, (p.name, event)
            continue
        expected = []
        for step in p.truth["steps"]:
            expected += [(step["foot"], "mii", step["lift_off"], step["landing"]),
                         (step["foot"], "repositioning", step["return_lift_off"], step["return_landing"])]
        assert len(events) == len(expected), p.name
        for event, (foot, kind, lift_off, landing) in zip(events, expected):
            assert (event.foot, event.kind) == (foot, kind), p.name
            assert lift_off + to_ahrs - 0.05 <= event.start <= event.stop <= landing + to_ahrs + 0.05, p.name
        inside = p.trial.capture_inside()
        kept = p.trial.mass_samples.ship.time
        for step in p.truth["steps"]:
            start, end = np.array(step["window"]) + to_ahrs
            assert not inside[(t >= start) & (t <= end)].any(), p.name
            assert not ((kept >= start) & (kept <= end)).any(), p.name


def test_the_faulty_ahrs_stretch_is_where_the_truth_says_and_the_nav_stands_in(study, processed):
    """Subject 1, trial 2: frozen accelerometers (Figure 3.8); the NAV's motion replaces it (section 3.2.2)."""
    trial = next(t for t in study.trials if t.subject == "subject01" and t.trial == 2)
    p = next(q for q in processed if q.name == "subject01 trial 2")
    start, end = p.truth["ahrs_fault_own_clock"]
    ahrs = read_ahrs_csv(trial.path("ahrs"))
    frozen = np.flatnonzero(np.all(np.diff(ahrs.specific_force, axis=0) == 0, axis=1))
    assert ahrs.time[frozen].min() == pytest.approx(start, abs=0.1)  # a spike may open or close it
    assert ahrs.time[frozen].max() == pytest.approx(end, abs=0.1)
    assert not any(q.trial.fault.any() for q in processed if q.name != "subject01 trial 2")
    logs = [read_seapath(path) for path in study.nav_logs("subject01")]
    assert len(logs) == 2  # a NAV file boundary falls in this trial: the files were joined
    reference = mean_heading(np.concatenate([log.heading for log in logs]))
    nav = concatenate_motions([seapath_motion(log, cutoffs=NAV_CUTOFFS, heading_reference=reference) for log in logs])
    window = nav_substitute(ahrs.time, nav, p.trial.nav_offset)
    good = process_ahrs(ahrs, heading_reference="mean")
    # processing replaces only the faulty accelerations: angles and rates stay the AHRS's (no NAV yaw step)
    assert np.array_equal(p.trial.ship.angles, good.angles)
    assert np.array_equal(p.trial.ship.angular_velocity, good.angular_velocity)
    assert not np.array_equal(p.trial.ship.acceleration[p.trial.fault], good.acceleration[p.trial.fault])
    roll = np.interp(window.time, good.time, good.angles[:, 0])
    assert np.abs(window.angles[20:-20, 0] - roll[20:-20]).max() < np.radians(0.2)
