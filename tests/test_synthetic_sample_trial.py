"""The bundled synthetic sea trial through the package's processing (thesis chapter 3), judged by its truth.

The processing reads only the recordings, the platform survey and the
protocol sheet (``platform.json``, ``trials.csv``), as a real study would;
the truth files are read only to judge it: clock offsets recovered to one
sample, subject mass within 3 %, insole calibration within 2 %, the motion
capture's CoM within 1 mm of the simulated one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from data_io.analysis.body_com import IPI_JOINT_MAP, center_of_mass_kinematics, centers_of_mass
from data_io.analysis.insole_calibration import calibrate_insole
from data_io.analysis.subject_mass import (
    com_specific_force,
    inertia_ratios_from_inertia,
    right_foot_force,
    robust_mass,
    spatial_mass_estimate,
    whole_body_inertia,
)
from data_io.filtering import COM_CUTOFFS, LOAD_CELL_CUTOFFS, lowpass
from data_io.instruments.ahrs_csv import read_ahrs_csv
from data_io.instruments.bvh import IPI_LENGTH_UNIT, forward_kinematics, read_bvh, to_model_axes
from data_io.instruments.head_imu import read_head_imu_csv
from data_io.instruments.load_cell import read_load_cell_csv, resample_load_cell, to_model_frame
from data_io.instruments.seapath import SeapathCutoffs, read_seapath, seapath_motion
from data_io.instruments.ship_imu import (
    G_TO_METRES_PER_SECOND_SQUARED,
    align_to_reference,
    concatenate_motions,
    mean_heading,
    nav_substitute,
    process_ahrs,
)
from data_io.instruments.tekscan import read_tekscan_ascii
from data_io.ship_motion import ShipMotion
from data_io.sync import (
    FOOT_HEIGHT,
    HEAD_IMU_VERTICAL_ACCELERATION,
    INSOLE_TOTAL_FORCE,
    LOAD_CELL_VERTICAL_FORCE,
    detect_stomp,
    offsets_to_ahrs_clock,
)
from data_io.synthetic.body_motion import person_rotation
from data_io.synthetic.sample import SAMPLE_RECIPE, bundled_folder, sample_study

NAV_CUTOFFS = SeapathCutoffs(roll=0.5, pitch=0.7, yaw=0.6, angular_velocity=0.5, heave=0.7)  # Table 3.1 at 10 Hz
NAV_MAX_LAG = 120.0  # s: the sample's clocks were set by hand to within a minute of the NAV's
STOMP_MARGIN = 1.5  # s around the head IMU's stomp left out of the mass and calibration fits
EDGE = 3.0  # s at each end of a recording left out (the filters' ends)


@pytest.fixture(scope="module")
def study():
    return sample_study()


def _inertia_ratios():
    """d, b of eq. 3.23 from the package's human-like body (the processing does not know the subject's)."""
    from diagrams.parameters import human_like

    z, masses, coms, inertias = 0.0, [], [], []
    for link in human_like(1.75, 78.0).links:
        masses.append(link.mass)
        coms.append(np.array(link.com) + [0.0, 0.0, z])
        inertias.append(link.inertia)
        z += link.joint_to_joint[2]
    mass, _, inertia = whole_body_inertia(masses, coms, inertias)
    return inertia_ratios_from_inertia(inertia, mass)


def _faulty(ahrs) -> np.ndarray:
    """Samples of a faulty accelerometer stretch (Figure 3.8): frozen readings or full-scale spikes, +-1 s."""
    a = ahrs.specific_force
    bad = np.zeros(len(a), bool)
    bad[1:] = np.all(a[1:] == a[:-1], axis=1)
    bad |= np.linalg.norm(a, axis=1) > 1.8 * G_TO_METRES_PER_SECOND_SQUARED
    return np.convolve(bad.astype(float), np.ones(201), "same") > 0


@dataclass
class Processed:
    """What the processing found in one trial, with the trial's truth beside it for judging."""

    name: str
    truth: dict
    series: dict
    offsets: dict
    nav_offset: float
    ship: ShipMotion  # the AHRS's motion, its clock, at the samples kept for the mass estimate
    com: np.ndarray
    com_velocity: np.ndarray
    com_acceleration: np.ndarray
    left_force: np.ndarray  # load cell, model frame, at the kept samples
    left_insole: np.ndarray  # summed counts at the kept samples (load-cell band)
    right_insole: np.ndarray
    left_load: np.ndarray  # the load cell's Fz in the same band
    bvh_com: np.ndarray  # (frames, 3) relative to the AHRS, ship axes
    bvh_true_time: np.ndarray
    left_foot: np.ndarray
    right_foot: np.ndarray
    fault: np.ndarray


@pytest.fixture(scope="module")
def processed(study):
    platform = study.platform
    navs = {}
    out = []
    for trial in study.trials:
        truth, series = study.truth(trial)
        ahrs = read_ahrs_csv(trial.path("ahrs"))
        fault = _faulty(ahrs)
        ship = process_ahrs(ahrs, heading_reference="mean")
        head = read_head_imu_csv(trial.path("head_imu"))
        load_cell = read_load_cell_csv(trial.path("load_cell"))
        left = read_tekscan_ascii(trial.path("left_insole"))
        right = read_tekscan_ascii(trial.path("right_insole"))
        capture = read_bvh(trial.path("motion_capture"), length_unit=IPI_LENGTH_UNIT)
        kinematics = to_model_axes(forward_kinematics(capture))
        # clocks: foot stomps (section 2.13.1), NAV by cross-correlation (section 3.2.2)
        stomps = {"load_cell": detect_stomp(load_cell.force[:, 2], load_cell.time, kind=LOAD_CELL_VERTICAL_FORCE),
                  "left_insole": detect_stomp(left.total(), left.time, kind=INSOLE_TOTAL_FORCE),
                  "motion_capture": detect_stomp(kinematics.position("LFoot")[:, 2], capture.time, kind=FOOT_HEIGHT)}
        head_stomp = detect_stomp(head.vertical_acceleration, head.time, kind=HEAD_IMU_VERTICAL_ACCELERATION)
        offsets = offsets_to_ahrs_clock(head_stomp, stomps)
        if trial.subject not in navs:
            logs = [read_seapath(path) for path in study.nav_logs(trial.subject)]
            reference = mean_heading(np.concatenate([log.heading for log in logs]))
            navs[trial.subject] = concatenate_motions(
                [seapath_motion(log, cutoffs=NAV_CUTOFFS, heading_reference=reference) for log in logs])
        nav_offset = align_to_reference(ship, navs[trial.subject], max_lag=NAV_MAX_LAG).offset
        # the CoM from motion capture (eqs. 3.12-3.13), ship axes, relative to the AHRS
        origin = np.array(platform["motion_capture_origin"])
        bvh_com = centers_of_mass(kinematics, IPI_JOINT_MAP).whole_body + origin
        com = center_of_mass_kinematics(bvh_com, capture.sample_rate)
        deck = platform["deck_height"]
        feet = [lowpass(kinematics.position(f"{side}Foot") + origin, capture.sample_rate, COM_CUTOFFS.position)
                for side in "LR"]
        # everything on the AHRS's samples
        t = ship.time
        own_bvh, own_cell = t - offsets["motion_capture"], t - offsets["load_cell"]
        inside = ((own_bvh > capture.time[0] + EDGE) & (own_bvh < capture.time[-1] - EDGE)
                  & (own_cell > load_cell.time[0] + EDGE) & (own_cell < load_cell.time[-1] - EDGE))
        keep = inside & (np.abs(t - head_stomp.time) > STOMP_MARGIN) & ~fault

        def at(series_, times=own_bvh[keep], base=capture.time):
            return CubicSpline(base, series_, axis=0)(times)

        cell = to_model_frame(load_cell)
        left_force = resample_load_cell(cell, t[inside], offset=offsets["load_cell"]).force[keep[inside]]
        band = LOAD_CELL_CUTOFFS.force_z
        insole_time = t[keep] - offsets["left_insole"]  # both insoles: one Tekscan clock
        foot = [at(f) for f in feet]
        for f in foot:
            f[:, 2] = deck
        out.append(Processed(
            name=f"{trial.subject} trial {trial.trial}", truth=truth, series=series, offsets=offsets,
            nav_offset=nav_offset,
            ship=ShipMotion(t[keep], ship.angles[keep], ship.angular_velocity[keep], ship.angular_acceleration[keep],
                            ship.acceleration[keep]),
            com=at(com.position), com_velocity=at(com.velocity), com_acceleration=at(com.acceleration),
            left_force=left_force,
            left_insole=np.interp(insole_time, left.time, lowpass(left.total(), left.sample_rate, band)),
            right_insole=np.interp(insole_time, right.time, lowpass(right.total(), right.sample_rate, band)),
            left_load=np.interp(t[keep], cell.time + offsets["load_cell"],
                                lowpass(cell.force[:, 2], cell.sample_rate, band)),
            bvh_com=bvh_com, bvh_true_time=capture.time + truth["clock_offsets_to_true"]["motion_capture"],
            left_foot=foot[0], right_foot=foot[1], fault=fault))
    return out


@pytest.fixture(scope="module")
def masses(processed):
    ratios = _inertia_ratios()
    by_subject = {}
    for p in processed:
        estimate = spatial_mass_estimate(p.ship, p.com, p.left_foot, p.right_foot, p.left_force, ratios,
                                         com_velocity=p.com_velocity, com_acceleration=p.com_acceleration)
        by_subject.setdefault(p.truth["subject"], []).append(estimate)
    return {subject: robust_mass(estimates).mass for subject, estimates in by_subject.items()}


def test_the_bundle_is_the_sample_recipe_two_subjects_three_orientations_a_minute(study):
    assert len(study.trials) == 6
    assert {t.subject for t in study.trials} == {"subject01", "subject02"}
    assert sorted(t.orientation_deg for t in study.trials) == [0, 0, 45, 45, 90, 90]
    kinds = {study.subject_truth(s)["balance"]["kind"] for s in ("subject01", "subject02")}
    assert kinds == {"model", "off_model"}
    ahrs = read_ahrs_csv(study.trials[0].path("ahrs"))
    assert ahrs.sample_rate == pytest.approx(100.0) and ahrs.time[-1] - ahrs.time[0] == pytest.approx(59.99)
    assert SAMPLE_RECIPE.duration == 60.0


def test_the_bundle_is_a_few_megabytes_with_a_readme_and_the_truth_apart():
    folder = bundled_folder()
    size = sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())
    assert size < 4.5e6, f"the bundle is {size / 1e6:.2f} MB"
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
            assert abs(p.offsets[name] - truth[name]) * rate < 1.0, (p.name, name)
        assert abs(p.nav_offset - p.truth["nav_offset_from_ahrs"]) * 10.0 < 1.0, p.name  # NAV: 10 Hz
        # the right insole shares the left's clock (one Tekscan system)
        assert truth["right_insole"] == truth["left_insole"]


def test_subject_mass_from_eq_3_32_is_within_3_percent(processed, masses):
    for subject, mass in masses.items():
        true = next(p.truth["mass"] for p in processed if p.truth["subject"] == subject)
        assert mass == pytest.approx(true, rel=0.03), subject


def test_insole_calibration_is_within_2_percent(processed, masses):
    """Left insole against the load cell, right against eq. 3.33 with the estimated mass (section 3.4.3)."""
    for p in processed:
        calibration = p.truth["insole_calibration"]
        left = calibrate_insole(p.left_insole, p.left_load)
        assert left.insole_scale == pytest.approx(calibration["left"]["scale_counts_per_N"], rel=0.02), p.name
        f_R = right_foot_force(masses[p.truth["subject"]],
                               com_specific_force(p.ship, p.com, p.com_velocity, p.com_acceleration), p.left_force)
        right = calibrate_insole(p.right_insole, f_R[:, 2])
        assert right.insole_scale == pytest.approx(calibration["right"]["scale_counts_per_N"], rel=0.02), p.name


def test_motion_capture_com_is_within_1_mm_of_the_simulated_com(processed):
    """Eq. 3.13 on the BVH against the model's CoM; raw RMS, and after Table 3.3's 0.4 Hz filter everywhere."""
    ahrs = np.array(SAMPLE_RECIPE.layout.ahrs)
    for p in processed:
        O = np.array(p.truth["stand_point_O"])
        R_SP = person_rotation(p.truth["direction_rad"])
        true_com = O + p.series["com_position"].astype(float) @ R_SP.T - ahrs
        truth = CubicSpline(p.series["time"], true_com, axis=0)(p.bvh_true_time)
        start, end = p.truth["stomp_window_true"]
        t = p.bvh_true_time
        away = (t < start - 0.2) | (t > end + 0.2)  # the stomp lifts the left leg, which the model does not
        error = np.linalg.norm(p.bvh_com - truth, axis=1)
        assert np.sqrt(np.mean(error[away] ** 2)) < 1e-3, p.name
        filtered = np.linalg.norm(lowpass(p.bvh_com, 30.0, COM_CUTOFFS.position)
                                  - lowpass(truth, 30.0, COM_CUTOFFS.position), axis=1)
        far = ((t < start - EDGE) | (t > end + EDGE)) & (t > t[0] + EDGE) & (t < t[-1] - EDGE)
        assert filtered[far].max() < 1e-3, p.name


def test_the_faulty_ahrs_stretch_is_where_the_truth_says_and_the_nav_stands_in(study, processed):
    """Subject 1, trial 2: frozen accelerometers (Figure 3.8); the NAV's motion replaces it (section 3.2.2)."""
    trial = next(t for t in study.trials if t.subject == "subject01" and t.trial == 2)
    p = next(q for q in processed if q.name == "subject01 trial 2")
    start, end = p.truth["ahrs_fault_own_clock"]
    ahrs = read_ahrs_csv(trial.path("ahrs"))
    frozen = np.flatnonzero(np.all(np.diff(ahrs.specific_force, axis=0) == 0, axis=1))
    assert ahrs.time[frozen].min() == pytest.approx(start, abs=0.1)  # a spike may open or close it
    assert ahrs.time[frozen].max() == pytest.approx(end, abs=0.1)
    assert not any(q.fault.any() for q in processed if q.name != "subject01 trial 2")
    logs = [read_seapath(path) for path in study.nav_logs("subject01")]
    assert len(logs) == 2  # a NAV file boundary falls in this trial: the files were joined
    reference = mean_heading(np.concatenate([log.heading for log in logs]))
    nav = concatenate_motions([seapath_motion(log, cutoffs=NAV_CUTOFFS, heading_reference=reference) for log in logs])
    window = nav_substitute(ahrs.time, nav, p.nav_offset)
    good = process_ahrs(ahrs, heading_reference="mean")
    roll = np.interp(window.time, good.time, good.angles[:, 0])
    assert np.abs(window.angles[20:-20, 0] - roll[20:-20]).max() < np.radians(0.2)
