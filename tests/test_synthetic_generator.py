"""The synthetic sea-trial generator's physics and files, piece by piece.

(``data_io.synthetic``, ``diagrams.studies.synthetic``)
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pytest

from data_io.analysis.body_com import BODY_SEGMENTS, IPI_JOINT_MAP, centers_of_mass
from data_io.analysis.insole_footprint import sensel_centres
from data_io.analysis.insole_force_centre import force_centre
from data_io.errors import DataFormatError
from data_io.instruments.ahrs_csv import read_ahrs_csv, write_ahrs_csv
from data_io.instruments.bvh import IPI_LENGTH_UNIT, forward_kinematics, read_bvh, to_model_axes, write_bvh
from data_io.instruments.head_imu import HeadImuRecording, read_head_imu_csv, write_head_imu_csv
from data_io.instruments.seapath import read_seapath, write_seapath_log
from data_io.instruments.ship_imu import AhrsRecording, T_AHRS, zyx_euler_to_bryant
from data_io.instruments.tekscan import F_SCAN_SPACING
from data_io.kinematics import bryant_rotation
from data_io.frames import GRAVITY
from data_io.ship_motion import ShipMotion
from data_io.synthetic.body_motion import body_motion
from data_io.synthetic.deck_reaction import split_deck_reaction
from data_io.synthetic.instruments import (
    AhrsModel,
    HeadImuModel,
    InsoleCalibration,
    InsoleModel,
    StompModel,
    Stomp,
    ahrs_reading,
    draw_stuck_sensels,
    head_imu_reading,
    insole_footprint,
    insole_reading,
    zyx_euler,
)
from data_io.synthetic.motion_capture import ipi_skeleton, motion_capture, yxz_angles
from data_io.synthetic.subjects import body_points, draw_subject, link_properties
from data_io.synthetic.recipe import StudyRecipe, plan_session

RNG = np.random.default_rng(12)
ROOT = Path(__file__).resolve().parents[1]


def _subject(seed=3, kind="model"):
    return draw_subject(np.random.default_rng(seed), "s", kind=kind)


def _random_motion(body, frames=40, direction=0.7, scale=0.08):
    """Link frames for random joint angles of the controlled pattern (ankle, hip, neck roll and pitch; knee pitch)."""
    angles = np.zeros((frames, 12))
    for column in (0, 1, 4, 6, 7, 9, 10):
        angles[:, column] = scale * RNG.standard_normal(frames)
    props = link_properties(body)
    return body_motion(np.arange(frames) / 30.0, angles, props.joint_to_joint, direction,
                       np.array([-8.0, 1.5, 2.2])), props


# --- subjects -------------------------------------------------------------------------------------------


def test_a_subject_is_drawn_the_same_from_the_same_generator_state():
    assert _subject(5) == _subject(5)
    assert _subject(5) != _subject(6)


def test_links_have_table_3_2_mass_fractions_and_heights_add_to_the_stature():
    body = _subject().body
    props = link_properties(body)
    fractions = [sum(s.mass_fraction for s in BODY_SEGMENTS if s.link == k) for k in (1, 2, 3, 4)]
    assert props.masses / body.mass == pytest.approx(fractions, abs=1e-12)
    assert props.total_mass == pytest.approx(body.mass, rel=1e-12)
    assert body.stature == pytest.approx(body.ankle_height + props.joint_to_joint[:, 2].sum(), abs=1e-12)
    assert 0.5 * body.stature < props.upright_com_height + body.ankle_height < 0.6 * body.stature


def test_gains_span_near_to_well_above_m_g_h_and_reference_follows_the_gain():
    factors, references = [], []
    for seed in range(60):
        s = _subject(seed)
        props = link_properties(s.body)
        mgh = props.total_mass * GRAVITY * props.upright_com_height
        factors.append(s.balance.roll_gain / mgh)
        references.append(s.balance.error_reference)
        if s.balance.error_reference == "ship_vertical":
            assert s.balance.roll_gain / mgh >= 1.8  # a ship-vertical subject this close to m g h would lean over
    assert min(factors) < 1.3 and max(factors) > 2.5
    assert set(references) == {"ship_vertical", "acceleration_vector"}


def test_off_model_subjects_have_a_neural_delay_of_100_to_150_ms_noise_and_intrinsic_damping():
    b = _subject(4, kind="off_model").balance
    assert b.kind == "off_model" and 0.10 <= b.neural_delay <= 0.15
    assert b.motor_noise > 0 and b.intrinsic_damping > 0
    assert _subject(4).balance.neural_delay == 0.0


# --- motion capture -----------------------------------------------------------------------------------


def test_bvh_segment_coms_recombine_to_the_model_links_at_any_pose(tmp_path):
    """Eqs. 3.12-3.13 on the written BVH give the model's link and whole-body CoMs, to the file's rounding."""
    body = _subject().body
    direction = 0.7
    motion, props = _random_motion(body, direction=direction)
    origin = np.array([-8.9, 1.1, 2.1])
    path = write_bvh(tmp_path / "s.bvh", motion_capture(body, motion, direction, origin), length_unit=IPI_LENGTH_UNIT,
                     decimals=5, delimiter="\t")
    kinematics = to_model_axes(forward_kinematics(read_bvh(path, length_unit=IPI_LENGTH_UNIT)))
    assert set(kinematics.names) >= set(IPI_JOINT_MAP.joints.values())  # iPi's 22 joints, Table 3.2 names
    coms = centers_of_mass(kinematics, IPI_JOINT_MAP)
    links = np.stack([motion.point(k + 1, props.coms[k]) for k in range(4)], axis=1) - origin
    assert np.abs(coms.link_positions - links).max() < 2e-6
    whole = np.einsum("k,fki->fi", props.masses, links) / props.total_mass
    assert np.abs(coms.whole_body - whole).max() < 2e-6


def test_every_bvh_joint_is_its_link_point_and_bones_keep_their_length():
    body = _subject().body
    motion, _ = _random_motion(body, direction=-1.2)
    kinematics = to_model_axes(forward_kinematics(motion_capture(body, motion, -1.2, np.zeros(3))))
    points = body_points(body)
    for k, link in enumerate(points):
        for name, local in link.items():
            assert np.abs(kinematics.position(name) - motion.point(k + 1, local)).max() < 1e-12, name


def test_the_root_lists_yaw_first_so_facing_90_degrees_is_no_gimbal_lock():
    R = bryant_rotation(np.array([0.1, 0.2, 0.3]))  # any rotation
    a, b, c = yxz_angles(R)
    Ry = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    Rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    Rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    assert Ry @ Rx @ Rz == pytest.approx(R, abs=1e-14)
    skeleton = ipi_skeleton(_subject().body)
    assert skeleton.channels[0][3:] == ("Yrotation", "Xrotation", "Zrotation")
    assert all(c == ("Xrotation", "Yrotation", "Zrotation") for c in skeleton.channels[1:] if c)


# --- the deck reaction --------------------------------------------------------------------------------


def test_the_split_between_the_feet_reproduces_the_wrench_exactly():
    n = 50
    force = np.column_stack([RNG.normal(0, 40, n), RNG.normal(0, 40, n), RNG.normal(780, 50, n)])
    moment = RNG.normal(0, 30, (n, 3))
    O = np.array([-8.0, 1.5, 2.18])
    a_L, a_R = np.array([-8.05, 1.66, 0.0]), np.array([-8.03, 1.36, 0.0])
    loads = split_deck_reaction(force, moment, O, a_L, a_R, deck_height=2.1)
    assert loads.left_force + loads.right_force == pytest.approx(force, abs=1e-9)
    total = (np.cross(loads.left_centre - O, loads.left_force) + np.cross(loads.right_centre - O, loads.right_force))
    total[:, 2] += loads.left_free_moment + loads.right_free_moment
    assert total == pytest.approx(moment, abs=1e-9)
    assert loads.left_centre[:, 2] == pytest.approx(2.1) and loads.right_centre[:, 2] == pytest.approx(2.1)
    carried = loads.within_stance()
    assert np.all((carried.left_share >= 0) & (carried.left_share <= 1))


# --- instruments ----------------------------------------------------------------------------------------


def test_ahrs_angles_go_back_to_the_ship_bryant_angles_through_eqs_3_4_and_3_5():
    angles = RNG.uniform(-0.2, 0.2, (30, 3))
    heading = np.radians(218.0)
    c, s = np.cos(heading), np.sin(heading)
    R_NA = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ T_AHRS @ bryant_rotation(angles) @ T_AHRS
    euler = zyx_euler(R_NA)
    assert zyx_euler_to_bryant(euler, heading_reference=heading, unwrap=False) == pytest.approx(angles, abs=1e-12)


def test_a_level_ship_at_rest_reads_minus_one_g_down_and_its_heading_magnetic():
    n = 200
    t = np.arange(n) / 100.0
    ship = ShipMotion(t, np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)))
    model = dataclasses.replace(AhrsModel(), angle_noise=0, rate_noise=0, rate_bias=0, acceleration_noise=0,
                                acceleration_bias=0)
    record = ahrs_reading(ship, t + 40000.0, np.radians(100.0), model, RNG)
    assert record.specific_force / 9.80665 == pytest.approx(np.tile([0, 0, -GRAVITY / 9.80665], (n, 1)), abs=1e-12)
    assert np.degrees(record.euler_zyx[0, 2]) == pytest.approx(100.0 + 17.9, abs=1e-9)  # 17.9 deg west


def test_head_imu_standing_still_on_a_still_ship_reads_gravity_up_and_the_stomp_peak():
    grid = np.arange(300) / 100.0
    position = np.tile([1.0, 2.0, 3.5], (300, 1))
    rotation = np.tile(np.eye(3), (300, 1, 1))
    still = ShipMotion(grid, np.zeros((300, 3)), np.zeros((300, 3)), np.zeros((300, 3)), np.zeros((300, 3)))
    model = dataclasses.replace(HeadImuModel(), acceleration_noise=0, rate_noise=0, acceleration_bias=0,
                                rate_bias=0)
    stomp = Stomp(time=1.5, lift_height=0.05, impact_peak=2000.0, head_peak=8.0)
    record = head_imu_reading(grid, position, rotation, np.zeros(3), still, grid, model, RNG, stomp=stomp)
    quiet = np.abs(grid - 1.5) > 0.2
    assert record.acceleration[quiet] == pytest.approx(np.tile([0, 0, GRAVITY], (quiet.sum(), 1)), abs=1e-9)
    assert grid[np.argmax(record.vertical_acceleration)] == pytest.approx(1.5)
    assert record.angular_velocity == pytest.approx(np.zeros((300, 3)), abs=1e-9)


def test_the_stomp_peaks_at_its_instant_in_every_signal():
    stomp = Stomp(time=10.0, lift_height=0.06, impact_peak=2500.0, head_peak=9.0, model=StompModel())
    t = np.arange(0, 20, 0.001)
    assert t[np.argmax(stomp.impact(t))] == pytest.approx(10.0, abs=1e-3)
    assert t[np.argmax(stomp.head_pulse(t))] == pytest.approx(10.0, abs=1e-3)
    lift = stomp.lift(t)
    assert lift.max() == pytest.approx(0.06, rel=1e-4) and lift[t >= 10.0].max() == 0.0
    assert stomp.unloaded(t)[(t > 9.6) & (t < 9.9)] == pytest.approx(1.0)
    assert stomp.window[0] <= 10.0 - 0.6 and stomp.window[1] > 10.0 + 0.1


def test_insole_sum_is_scale_times_load_plus_offset_and_its_centre_is_the_requested_one():
    insole, footprint, ankle = insole_footprint(0.26, 0.095, 0.2)
    n = 50
    force = RNG.uniform(100, 600, n)
    centre = np.column_stack([RNG.uniform(0.02, 0.10, n), RNG.uniform(-0.01, 0.01, n)])  # inside CENTRE_MARGIN
    stuck = draw_stuck_sensels(insole, footprint, InsoleModel(), RNG)
    assert not any(footprint[r, c] for r, c, _ in stuck)  # stuck where the sole does not press
    calibration = InsoleCalibration(scale=15.0, offset=321.0, stuck=stuck)
    record = insole_reading(force, centre, insole, footprint, ankle, calibration, InsoleModel(), RNG)
    stuck_counts = sum(v for _, _, v in stuck)
    assert record.total() == pytest.approx(15.0 * force + 321.0 + stuck_counts, rel=1e-9)
    assert record.unit == "raw" and record.values.max() <= 255.0
    plain = insole_reading(force, centre, insole, footprint, ankle, InsoleCalibration(15.0, 0.0, ()), InsoleModel(),
                           RNG)
    centres = sensel_centres(footprint.shape, ankle, F_SCAN_SPACING, F_SCAN_SPACING)
    assert force_centre(plain.values, centres).position == pytest.approx(centre, abs=1e-8)


# --- files ---------------------------------------------------------------------------------------------


def test_ahrs_csv_round_trip_in_sensor_units(tmp_path):
    n = 300
    t = 47000.0 + np.arange(n) / 100.0
    record = AhrsRecording(t, RNG.uniform(-0.1, 0.1, (n, 3)) + [0, 0, 3.0], RNG.normal(0, 0.05, (n, 3)),
                           RNG.normal(0, 1, (n, 3)) + [0, 0, -9.8])
    write_ahrs_csv(tmp_path / "a.csv", record)
    back = read_ahrs_csv(tmp_path / "a.csv")
    assert back.time == pytest.approx(record.time, abs=1e-6)
    assert back.euler_zyx == pytest.approx(record.euler_zyx, abs=1e-6)
    assert back.specific_force == pytest.approx(record.specific_force, abs=1e-4)
    header = next(line for line in (tmp_path / "a.csv").read_text().splitlines() if line.startswith("time"))
    assert header.endswith("accel_x (g),accel_y (g),accel_z (g)") and "roll (deg)" in header


def test_ahrs_csv_errors_name_the_file_the_line_and_the_field(tmp_path):
    n = 20
    record = AhrsRecording(np.arange(n) / 100.0, np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)))
    path = tmp_path / "a.csv"
    write_ahrs_csv(path, record)
    lines = path.read_text().splitlines()
    header = next(k for k, line in enumerate(lines) if line.startswith("time"))
    fields = lines[header + 3].split(",")
    fields[8] = "x.1"
    lines[header + 3] = ",".join(fields)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataFormatError, match=rf"a.csv, line {header + 4}, field 'accel_y': could not parse"):
        read_ahrs_csv(path)
    lines[header] = lines[header].replace("accel_z (g)", "accel_z (furlong)")
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataFormatError, match="field 'accel_z': unit 'furlong' not known"):
        read_ahrs_csv(path)


def test_head_imu_csv_round_trip_and_a_non_uniform_time_names_its_line(tmp_path):
    n = 100
    t = 1000.0 + np.arange(n) / 100.0
    record = HeadImuRecording(t, RNG.normal(0, 1, (n, 3)), RNG.normal(0, 0.1, (n, 3)))
    write_head_imu_csv(tmp_path / "h.csv", record)
    back = read_head_imu_csv(tmp_path / "h.csv")
    assert back.acceleration == pytest.approx(record.acceleration, abs=1e-4)
    text = (tmp_path / "h.csv").read_text().splitlines()
    header = next(k for k, line in enumerate(text) if line.startswith("time"))
    text[header + 51] = "1000.520000" + text[header + 51][len("1000.500000"):]
    (tmp_path / "h.csv").write_text("\n".join(text) + "\n")
    with pytest.raises(DataFormatError, match=rf"h.csv, line {header + 53}, field 'time': time does not increase"):
        read_head_imu_csv(tmp_path / "h.csv")


def test_nav_log_is_nmea_the_seapath_reader_reads(tmp_path):
    t = 3600.0 + np.arange(100) / 10.0
    epoch = datetime(2012, 11, 24, tzinfo=timezone.utc)
    roll, pitch, heading, heave = 0.05 * np.sin(t), 0.02 * np.cos(t), np.full(100, 3.5), 0.3 * np.sin(t)
    write_seapath_log(tmp_path / "n.txt", epoch, t, roll, pitch, heading, heave, angle_decimals=4)
    log = read_seapath(tmp_path / "n.txt")
    assert log.time == pytest.approx(t, abs=1e-9)
    assert log.roll == pytest.approx(roll, abs=1e-6) and log.heave == pytest.approx(heave, abs=0.006)
    first = (tmp_path / "n.txt").read_text().splitlines()[0]
    assert first.startswith("2012-11-24T01:00:00.000000Z $PSXN,23,")


# --- plans and imports ----------------------------------------------------------------------------------


def test_a_session_plan_depends_only_on_the_recipe_and_its_indices():
    recipe = StudyRecipe(subjects=3, trials_per_subject=2, duration=30.0)
    a, b = plan_session(recipe, 2), plan_session(recipe, 2)
    assert a.subject == b.subject and a.sea == b.sea and a.trials[1].stomp == b.trials[1].stomp
    assert plan_session(recipe, 3).subject != a.subject
    assert [np.degrees(t.direction) for t in plan_session(StudyRecipe(), 1).trials] == [0, 45, 90, 0, 45, 90]
    raised = plan_session(recipe, 2, attempt=1)
    assert raised.subject.balance.roll_gain == pytest.approx(1.25 * a.subject.balance.roll_gain)
    assert raised.subject.body == a.subject.body


def test_reading_a_study_imports_neither_drake_nor_diagrams_and_the_generator_imports_drake_only_to_simulate():
    code = ("import sys, data_io.synthetic.study, data_io.synthetic.recipe, data_io.synthetic.sample; "
            "print('pydrake' in sys.modules, 'diagrams' in sys.modules); "
            "import diagrams.studies.synthetic.study; print('pydrake' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False", "False"]


def test_the_command_has_help_for_every_option():
    out = subprocess.run([sys.executable, "-m", "sysid.cli", "synth", "--help"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    for option in ("--sample", "--subjects", "--trials", "--duration", "--seed", "--balance", "--jobs", "--compress",
                   "--no-progress", "--overwrite"):
        assert option in out


def test_nav_stamp_jitter_is_bounded_inside_what_the_reader_accepts():
    """The NAV writer's jitter is clipped, so no study of any length draws a stamp the reader refuses
    (an unbounded Gaussian drew a 5-sigma, 10.3 ms stamp in an eight-subject study)."""
    from data_io.instruments.seapath import JITTER_TOLERANCE
    from data_io.synthetic.instruments import NavModel
    from data_io.synthetic.study import STAMP_JITTER_BOUND

    model = NavModel()
    assert STAMP_JITTER_BOUND * model.stamp_jitter < 0.6 * JITTER_TOLERANCE / model.sample_rate
