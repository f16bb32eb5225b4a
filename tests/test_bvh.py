"""BVH reader and forward kinematics against the recorded facts of the bundled recordings'
READMEs (data_io/data/recordings/<source>/README.md).

Independent paths: the mocapbank facts (read off the file by the README's
authors), bvh-toolbox's own forward kinematics of walk01.bvh
(walk01_pos.csv), and two exports of the same CMU clip with different Euler
decompositions and length units.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from data_io.recordings import recordings_folder
from data_io.instruments.bvh import (
    CMU_LENGTH_UNIT,
    IPI_BVH_TO_MODEL,
    IPI_LENGTH_UNIT,
    METRE,
    MotionCapture,
    forward_kinematics,
    read_bvh,
    to_model_axes,
    validate_axis_map,
    write_bvh,
)
from data_io.errors import DataFormatError

DATA = recordings_folder()
MOCAPBANK = DATA / "mocapbank" / "test_mocapbank.bvh"
WALK01 = DATA / "bvhtoolbox" / "walk01.bvh"
WALK01_POS = DATA / "bvhtoolbox" / "walk01_pos.csv"
CMU131 = DATA / "cmu131" / "131_01.bvh"
CMU131_SCALED = DATA / "cmu131" / "scaled_131_01.bvh"
CMU12 = DATA / "cmu12" / "cmu_12_01_walk.bvh"
CM = IPI_LENGTH_UNIT  # m per cm


@pytest.fixture(scope="module")
def mocapbank():
    return read_bvh(MOCAPBANK, length_unit=CM)


@pytest.fixture(scope="module")
def cmu131_pair():
    a = forward_kinematics(read_bvh(CMU131, length_unit=CMU_LENGTH_UNIT))
    b = forward_kinematics(read_bvh(CMU131_SCALED, length_unit=METRE))
    return a, b


# ---------------------------------------------------------------------------
# mocapbank facts (README)


def test_mocapbank_counts_and_frame_time(mocapbank):
    skel = mocapbank.skeleton
    assert mocapbank.frame_count == 455
    assert mocapbank.frame_time == pytest.approx(0.033333, abs=1e-12)
    assert len(skel.joint_names) - 1 == 18  # joints besides the root
    assert len(skel.end_site_names) == 5
    assert skel.channel_count == 60


def test_mocapbank_right_elbow_offset_in_metres(mocapbank):
    offset = mocapbank.skeleton.offsets[mocapbank.skeleton.index("RightElbow")]
    np.testing.assert_allclose(offset, np.array([-2.6865, -25.0857, 1.2959]) * CM, rtol=0, atol=1e-12)


def test_mocapbank_left_elbow_channels(mocapbank):
    skel = mocapbank.skeleton
    assert skel.channels[skel.index("LeftElbow")] == ("Zrotation", "Xrotation", "Yrotation")


def test_mocapbank_frame_22_rotations_degrees(mocapbank):
    got = [
        mocapbank.channel("Hips", "Xrotation")[22],
        mocapbank.channel("Chest", "Xrotation")[22],
        mocapbank.channel("Neck", "Xrotation")[22],
        mocapbank.channel("Head", "Yrotation")[22],
    ]
    np.testing.assert_allclose(np.degrees(got), [-20.98, 17.65, -6.77, 8.47], rtol=0, atol=1e-9)


def test_mocapbank_frame_30_head_rotation_xyz_degrees(mocapbank):
    got = [mocapbank.channel("Head", axis + "rotation")[30] for axis in "XYZ"]
    np.testing.assert_allclose(np.degrees(got), [1.77, 13.94, -7.42], rtol=0, atol=1e-9)


def test_mocapbank_sum_of_hips_xposition_cm(mocapbank):
    # Position channels are stored in metres: the sum in the file's cm is 1/CM times it.
    assert mocapbank.channel("Hips", "Xposition").sum() / CM == pytest.approx(-19735.9027, abs=1e-6)


def test_mocapbank_children_of_hips(mocapbank):
    assert mocapbank.skeleton.children("Hips") == ("Chest", "LeftHip", "RightHip")


# ---------------------------------------------------------------------------
# Other files' headers


@pytest.mark.parametrize(
    "path, frames, frame_time, joints, channels",
    [
        (CMU131, 994, 1 / 120, 31, 96),
        (CMU131_SCALED, 995, 1 / 120, 31, 96),
        (CMU12, 524, 1 / 120, 31, 96),
        (WALK01, 101, 1 / 24, 19, 60),
    ],
)
def test_frame_count_rate_and_skeleton_size(path, frames, frame_time, joints, channels):
    capture = read_bvh(path, length_unit=CM)
    assert capture.frame_count == frames
    assert capture.frame_time == pytest.approx(frame_time, rel=1e-4)  # files print 5-7 digits
    assert len(capture.skeleton.joint_names) == joints
    assert capture.skeleton.channel_count == channels


# ---------------------------------------------------------------------------
# Forward kinematics


def test_walk01_forward_kinematics_matches_bvh_toolbox_all_points_all_frames():
    kin = forward_kinematics(read_bvh(WALK01, length_unit=CM))
    header = WALK01_POS.read_text().splitlines()[0].split(",")
    table = np.loadtxt(WALK01_POS, delimiter=",", skiprows=1)
    points = [label[: -len(".x")] for label in header[1::3]]
    assert sorted(points) == sorted(kin.names)  # every joint and End Site is in the CSV
    assert table.shape[0] == kin.frame_count == 101
    np.testing.assert_allclose(table[:, 0], np.arange(101) / 24, atol=1e-5)
    for j, name in enumerate(points):
        reference_cm = table[:, 1 + 3 * j : 4 + 3 * j]
        np.testing.assert_allclose(kin.position(name) / CM, reference_cm, rtol=0, atol=1e-4, err_msg=name)


def test_walk01_root_is_its_position_channels_not_offset_plus_channels():
    capture = read_bvh(WALK01, length_unit=CM)
    kin = forward_kinematics(capture)
    root_offset = capture.skeleton.offsets[0]
    assert root_offset[1] == pytest.approx(1.03511)  # the README's non-zero root OFFSET, m
    channels = np.stack([capture.channel("Hips", c) for c in ("Xposition", "Yposition", "Zposition")], axis=1)
    np.testing.assert_array_equal(kin.position("Hips"), channels)


def test_scaled_131_01_equals_cmu_units_131_01_in_metres(cmu131_pair):
    cmu_units, metres = cmu131_pair
    assert cmu_units.names == metres.names
    np.testing.assert_allclose(metres.positions[:994], cmu_units.positions, rtol=0, atol=1e-5)


def test_scaled_131_01_stores_different_angles_for_the_same_pose():
    a = read_bvh(CMU131, length_unit=CMU_LENGTH_UNIT)
    b = read_bvh(CMU131_SCALED, length_unit=METRE)
    # Both exports mix two rotation orders (legs and spine ZYX, arms ZXY) ...
    orders = {c for c in a.skeleton.channels if len(c) == 3}
    assert orders == {("Zrotation", "Yrotation", "Xrotation"), ("Zrotation", "Xrotation", "Yrotation")}
    assert a.skeleton.channels == b.skeleton.channels
    # ... and many angles differ by ~180 degrees, so the FK match above tests order handling.
    rotation = np.array([c.endswith("rotation") for c in a.skeleton.column_labels])
    difference = np.degrees(np.abs(a.motion[:, rotation] - b.motion[:994, rotation]))
    assert difference.max() > 170.0


def test_rotation_channels_multiply_in_listed_order_eq_3_6(tmp_path):
    # One child offset along each axis; XYZ channels must give R = Rx Ry Rz (eq. 3.6).
    text = _TEMPLATE.replace("Zrotation Xrotation Yrotation", "Xrotation Yrotation Zrotation")
    path = tmp_path / "xyz.bvh"
    path.write_text(text)
    capture = read_bvh(path, length_unit=CM)
    kin = forward_kinematics(capture)
    frame = 1
    tx, ty, tz = capture.motion[frame, 3:6]  # radians, columns Xrotation Yrotation Zrotation
    Rx = np.array([[1, 0, 0], [0, np.cos(tx), -np.sin(tx)], [0, np.sin(tx), np.cos(tx)]])
    Ry = np.array([[np.cos(ty), 0, np.sin(ty)], [0, 1, 0], [-np.sin(ty), 0, np.cos(ty)]])
    Rz = np.array([[np.cos(tz), -np.sin(tz), 0], [np.sin(tz), np.cos(tz), 0], [0, 0, 1]])
    np.testing.assert_allclose(kin.rotation("Hips")[frame], Rx @ Ry @ Rz, atol=1e-14)
    # eq. (3.8): child position = root position + R_root @ offset
    expected = capture.motion[frame, 0:3] + Rx @ Ry @ Rz @ capture.skeleton.offsets[1]
    np.testing.assert_allclose(kin.position("Spine")[frame], expected, atol=1e-14)


def test_rotations_are_proper_orthonormal(cmu131_pair):
    R = cmu131_pair[0].rotations
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)


# ---------------------------------------------------------------------------
# Axes (eq. 3.11)


def test_ipi_axis_map_sends_bvh_left_up_forward_to_model_port_up_forward():
    T = IPI_BVH_TO_MODEL
    np.testing.assert_array_equal(T @ [1, 0, 0], [0, 1, 0])  # BVH +X (left)  -> model +Y (port)
    np.testing.assert_array_equal(T @ [0, 1, 0], [0, 0, 1])  # BVH +Y (up)    -> model +Z (up)
    np.testing.assert_array_equal(T @ [0, 0, 1], [1, 0, 0])  # BVH +Z (front) -> model +X (forward)


def test_model_axes_standing_cmu_subject_has_head_above_ankles_and_left_foot_to_port(cmu131_pair):
    model = to_model_axes(cmu131_pair[0])
    assert model.axes == "model"
    standing = slice(int(6.8 * 120), int(7.9 * 120))  # README: standing from 6.8 s to 7.9 s
    head = model.position("Head")[standing]
    left, right = model.position("LeftAnkle")[standing], model.position("RightAnkle")[standing]
    assert np.all(head[:, 2] - np.maximum(left[:, 2], right[:, 2]) > 1.0)  # m, model Z is up
    assert np.all(left[:, 1] > right[:, 1])  # model Y points to port (the subject's left)


def test_model_axes_rotations_are_conjugated_and_lengths_preserved(cmu131_pair):
    bvh = cmu131_pair[0]
    model = to_model_axes(bvh)
    T = IPI_BVH_TO_MODEL
    np.testing.assert_allclose(model.rotations[100, 5], T @ bvh.rotations[100, 5] @ T.T, atol=1e-15)
    # Bone vectors keep their lengths (a proper rotation).
    i, p = 3, bvh.parents[3]
    np.testing.assert_allclose(
        np.linalg.norm(model.positions[:, i] - model.positions[:, p], axis=1),
        np.linalg.norm(bvh.positions[:, i] - bvh.positions[:, p], axis=1),
        rtol=1e-14,
    )


def test_axis_map_rejects_reflection_and_non_orthonormal():
    with pytest.raises(ValueError, match="proper rotation"):
        validate_axis_map(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="orthonormal"):
        validate_axis_map(np.diag([1.0, 2.0, 1.0]))
    validate_axis_map(np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]]))  # signed permutation, det +1


# ---------------------------------------------------------------------------
# Units, layout variants, round trip, inputs untouched

_TEMPLATE = """HIERARCHY
ROOT Hips
{
\tOFFSET 0.0 90.0 0.0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Spine
\t{
\t\tOFFSET 1.0 10.0 -2.0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0.0 20.0 0.0
\t\t}
\t}
\tJOINT LeftHip
\t{
\t\tOFFSET 9.0 -3.0 1.0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0.0 -40.0 0.0
\t\t}
\t}
}
MOTION
Frames:\t3
Frame Time:\t0.0333333
1.0\t91.0\t-2.0\t10.0\t-20.0\t30.0\t5.0\t6.0\t7.0\t-8.0\t9.0\t-10.0
1.5\t91.5\t-2.5\t15.0\t-25.0\t35.0\t5.5\t6.5\t7.5\t-8.5\t9.5\t-10.5
2.0\t92.0\t-3.0\t20.0\t-30.0\t40.0\t6.0\t7.0\t8.0\t-9.0\t10.0\t-11.0
"""


def test_tabs_spaces_crlf_and_brace_on_name_line_read_alike(tmp_path):
    reference = tmp_path / "tabs.bvh"
    reference.write_text(_TEMPLATE)
    variant = tmp_path / "spaces_crlf.bvh"
    spaced = _TEMPLATE.replace("\t", "  ").replace("JOINT Spine\n  {", "JOINT Spine {")
    variant.write_bytes(spaced.replace("\n", "\r\n").encode())
    a, b = (forward_kinematics(read_bvh(p, length_unit=CM)) for p in (reference, variant))
    assert a.names == b.names == ("Hips", "Spine", "Spine_End", "LeftHip", "LeftHip_End")
    np.testing.assert_array_equal(a.positions, b.positions)


def test_length_unit_scales_lengths_only(tmp_path):
    path = tmp_path / "t.bvh"
    path.write_text(_TEMPLATE)
    cm, raw = read_bvh(path, length_unit=CM), read_bvh(path, length_unit=METRE)
    np.testing.assert_allclose(cm.skeleton.offsets, raw.skeleton.offsets * CM, rtol=1e-15)
    np.testing.assert_allclose(forward_kinematics(cm).positions, forward_kinematics(raw).positions * CM, rtol=1e-12)
    np.testing.assert_array_equal(cm.channel("Spine", "Xrotation"), raw.channel("Spine", "Xrotation"))
    assert cm.channel("Hips", "Yposition")[0] == pytest.approx(0.91)  # 91 cm
    assert np.degrees(cm.channel("Hips", "Zrotation")[0]) == pytest.approx(10.0)


def test_write_then_read_reproduces_forward_kinematics(tmp_path):
    original = read_bvh(MOCAPBANK, length_unit=CM)
    copy = read_bvh(write_bvh(tmp_path / "copy.bvh", original, length_unit=CM), length_unit=CM)
    assert copy.skeleton.names == original.skeleton.names
    assert copy.skeleton.channels == original.skeleton.channels
    assert copy.frame_time == original.frame_time
    # 6 decimals in cm and degrees: positions agree to well under a micrometre.
    np.testing.assert_allclose(
        forward_kinematics(copy).positions, forward_kinematics(original).positions, rtol=0, atol=1e-7
    )


def test_failed_write_leaves_an_existing_file_intact_and_no_temporary(tmp_path, monkeypatch):
    import data_io._files

    path = tmp_path / "copy.bvh"
    path.write_text("previous\n")
    capture = read_bvh(MOCAPBANK, length_unit=CM)

    def fail(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(data_io._files.os, "replace", fail)
    with pytest.raises(OSError, match="disk full"):
        write_bvh(path, capture, length_unit=CM)
    assert path.read_text() == "previous\n"
    assert [p.name for p in tmp_path.iterdir()] == ["copy.bvh"]
    monkeypatch.undo()
    write_bvh(path, capture, length_unit=CM)
    assert read_bvh(path, length_unit=CM).frame_count == capture.frame_count
    assert [p.name for p in tmp_path.iterdir()] == ["copy.bvh"]


def test_reading_leaves_the_file_unchanged_and_results_are_frozen(tmp_path):
    path = tmp_path / "t.bvh"
    path.write_text(_TEMPLATE)
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    capture = read_bvh(path, length_unit=CM)
    kin = forward_kinematics(capture)
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before
    for array in (capture.motion, capture.skeleton.offsets, kin.positions, kin.rotations):
        with pytest.raises(ValueError):
            array[0] = 0.0
    with pytest.raises(AttributeError):
        capture.frame_time = 1.0


def test_motion_capture_rejects_wrong_shape():
    capture = read_bvh(MOCAPBANK, length_unit=CM)
    with pytest.raises(ValueError, match="shape"):
        MotionCapture(skeleton=capture.skeleton, frame_time=0.1, motion=np.zeros((3, 59)))


# ---------------------------------------------------------------------------
# Bad input: each a DataFormatError naming file, line (frame), field, expectation

_MOTION_LINE_1 = 28  # 1-based line of frame 0 in _TEMPLATE


def _bad(tmp_path, text: str) -> DataFormatError:
    path = tmp_path / "bad.bvh"
    path.write_text(text)
    with pytest.raises(DataFormatError) as info:
        read_bvh(path, length_unit=CM)
    error = info.value
    assert error.file == str(path)
    assert error.expected
    assert error.field
    return error


def _replace_line(text: str, line: int, new: str) -> str:
    lines = text.split("\n")
    lines[line - 1] = new
    return "\n".join(lines)


def test_template_line_numbers_are_as_assumed():
    assert _TEMPLATE.split("\n")[_MOTION_LINE_1 - 1].startswith("1.0\t91.0")


def test_truncated_motion_block(tmp_path):
    text = "\n".join(_TEMPLATE.split("\n")[: _MOTION_LINE_1 + 1])  # frames 0 and 1 of 3
    error = _bad(tmp_path, text)
    assert error.frame == 2 and error.line == _MOTION_LINE_1 + 2
    assert "truncated" in error.message and "3 frames" in error.expected


def test_file_cut_mid_line(tmp_path):
    error = _bad(tmp_path, _TEMPLATE[: _TEMPLATE.rindex("\t9.5")])
    assert error.frame == 1 and error.line == _MOTION_LINE_1 + 1
    assert error.field == "LeftHip.Xrotation"  # the first channel with no value
    assert "12 values" in error.expected


def test_truncated_hierarchy(tmp_path):
    error = _bad(tmp_path, _TEMPLATE[: _TEMPLATE.index("\tJOINT LeftHip")])
    assert "HIERARCHY" in error.message and error.line == 14
    assert "'}'" in error.expected


def test_frame_with_too_many_values(tmp_path):
    text = _replace_line(_TEMPLATE, _MOTION_LINE_1 + 1, "1 " * 13)
    error = _bad(tmp_path, text)
    assert error.frame == 1 and error.line == _MOTION_LINE_1 + 1
    assert "13 values" in error.message and "12 values" in error.expected


def test_unknown_channel_name(tmp_path):
    error = _bad(tmp_path, _TEMPLATE.replace("Zrotation Xrotation Yrotation\n\t\tEnd", "Zrotation Xrot Yrotation\n\t\tEnd", 1))
    assert error.line == 9 and error.field == "Spine.CHANNELS"
    assert "'Xrot'" in error.message and "Xrotation" in error.expected


def test_non_numeric_field(tmp_path):
    text = _replace_line(_TEMPLATE, _MOTION_LINE_1 + 2, "2.0\t92.0\t-3.0\t20.0\t-30.0\t40.0\t6.0\tabc\t8.0\t-9.0\t10.0\t-11.0")
    error = _bad(tmp_path, text)
    assert error.frame == 2 and error.line == _MOTION_LINE_1 + 2
    assert error.field == "Spine.Xrotation" and "'abc'" in error.message
    assert "number" in error.expected


def test_non_numeric_offset(tmp_path):
    error = _bad(tmp_path, _TEMPLATE.replace("OFFSET 9.0 -3.0 1.0", "OFFSET 9.0 - 1.0"))
    assert error.line == 17 and error.field == "LeftHip.OFFSET"


def test_nan_sample(tmp_path):
    text = _replace_line(_TEMPLATE, _MOTION_LINE_1, "1.0\t91.0\t-2.0\t10.0\tNaN\t30.0\t5.0\t6.0\t7.0\t-8.0\t9.0\t-10.0")
    error = _bad(tmp_path, text)
    assert error.frame == 0 and error.line == _MOTION_LINE_1
    assert error.field == "Hips.Xrotation" and "finite" in error.expected


def test_missing_sample_empty_field(tmp_path):
    # Two tabs in a row: a value left out.
    text = _replace_line(_TEMPLATE, _MOTION_LINE_1 + 1, "1.5\t91.5\t-2.5\t15.0\t\t35.0\t5.5\t6.5\t7.5\t-8.5\t9.5\t-10.5")
    error = _bad(tmp_path, text)
    assert error.frame == 1 and error.line == _MOTION_LINE_1 + 1 and "11 values" in error.message


def test_missing_frame_blank_line(tmp_path):
    text = _replace_line(_TEMPLATE, _MOTION_LINE_1 + 1, "")
    error = _bad(tmp_path, text)
    assert error.frame == 1 and error.line == _MOTION_LINE_1 + 1
    assert "0 values" in error.message and error.field == "Hips.Xposition"


@pytest.mark.parametrize("frame_time", ["0", "-0.0333", "nan", "fast"])
def test_non_positive_or_unreadable_frame_time(tmp_path, frame_time):
    error = _bad(tmp_path, _TEMPLATE.replace("Frame Time:\t0.0333333", f"Frame Time:\t{frame_time}"))
    assert error.line == _MOTION_LINE_1 - 1 and error.field == "Frame Time"
    assert "positive" in error.expected


def test_frames_line_not_a_count(tmp_path):
    error = _bad(tmp_path, _TEMPLATE.replace("Frames:\t3", "Frames:\tthree"))
    assert error.line == _MOTION_LINE_1 - 2 and error.field == "Frames"


def test_more_frame_lines_than_declared(tmp_path):
    error = _bad(tmp_path, _TEMPLATE.replace("Frames:\t3", "Frames:\t2"))
    assert error.frame == 2 and error.line == _MOTION_LINE_1 + 2 and "2 frames" in error.expected


def test_no_motion_section(tmp_path):
    error = _bad(tmp_path, _TEMPLATE[: _TEMPLATE.index("MOTION")])
    assert error.field == "MOTION"


def test_non_positive_length_unit_is_refused(tmp_path):
    path = tmp_path / "t.bvh"
    path.write_text(_TEMPLATE)
    with pytest.raises(ValueError, match="length_unit"):
        read_bvh(path, length_unit=0.0)
