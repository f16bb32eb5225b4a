"""Segment, link and whole-body centres of mass (thesis eqs. 3.12-3.13, Tables 3.2, 3.3, 5.1)."""

from __future__ import annotations


import numpy as np
import pytest

from data_io.recordings import recordings_folder
from data_io.analysis.body_com import (
    BODY_SEGMENTS,
    CMU_JOINT_MAP,
    CMU_MOTIONBUILDER_JOINT_MAP,
    IPI_JOINT_MAP,
    MOCAPBANK_JOINT_MAP,
    ankle_positions,
    center_of_mass_kinematics,
    centers_of_mass,
)
from data_io.instruments.bvh import (
    CMU_LENGTH_UNIT,
    IPI_LENGTH_UNIT,
    MotionCapture,
    Skeleton,
    forward_kinematics,
    read_bvh,
    to_model_axes,
    write_bvh,
)
from data_io.errors import DataFormatError

DATA = recordings_folder()
CM = IPI_LENGTH_UNIT

# ---------------------------------------------------------------------------
# A synthetic iPi skeleton standing upright (BVH axes: X left, Y up, Z forward; cm).
# Every bone is vertical except the hips/shoulders (lateral) and the feet (forward),
# so the joint heights below are the whole geometry.

_HEIGHT_CM = {
    "Hip": 100.0, "LowerSpine": 110.0, "MiddleSpine": 125.0, "Chest": 140.0, "Neck": 160.0, "Head": 170.0,
    "Clavicle": 155.0, "Shoulder": 155.0, "Forearm": 125.0, "Hand": 100.0,
    "Thigh": 95.0, "Shin": 50.0, "Foot": 8.0, "Toe": 2.0,
}  # fmt: skip
_FOOT_FORWARD_CM = 15.0  # LToe is 15 cm in front of LFoot
_IPI_NODES = [  # name, parent, offset (cm)
    ("Hip", None, (0, 0, 0)),
    ("LowerSpine", "Hip", (0, 10, 0)),
    ("MiddleSpine", "LowerSpine", (0, 15, 0)),
    ("Chest", "MiddleSpine", (0, 15, 0)),
    ("Neck", "Chest", (0, 20, 0)),
    ("Head", "Neck", (0, 10, 0)),
    ("Head_End", "Head", (0, 15, 0)),
]
for _side, _sign in (("L", 1.0), ("R", -1.0)):
    _IPI_NODES += [
        (f"{_side}Clavicle", "Chest", (_sign * 3, 15, 0)),
        (f"{_side}Shoulder", f"{_side}Clavicle", (_sign * 15, 0, 0)),
        (f"{_side}Forearm", f"{_side}Shoulder", (0, -30, 0)),
        (f"{_side}Hand", f"{_side}Forearm", (0, -25, 0)),
        (f"{_side}Hand_End", f"{_side}Hand", (0, -18, 0)),
        (f"{_side}Thigh", "Hip", (_sign * 10, -5, 0)),
        (f"{_side}Shin", f"{_side}Thigh", (0, -45, 0)),
        (f"{_side}Foot", f"{_side}Shin", (0, -42, 0)),
        (f"{_side}Toe", f"{_side}Foot", (0, -6, _FOOT_FORWARD_CM)),
        (f"{_side}Toe_End", f"{_side}Toe", (0, 0, 5)),
    ]


def ipi_standing_capture(frames: int = 1, *, root_cm=(0.0, 100.0, 0.0), root_yaw_deg: float = 0.0) -> MotionCapture:
    """22 iPi joints, zero joint angles; root at ``root_cm`` turned by ``root_yaw_deg`` about BVH Y."""
    names = [n for n, _, _ in _IPI_NODES]
    parents = [-1 if p is None else names.index(p) for _, p, _ in _IPI_NODES]
    end = [n.endswith("_End") for n in names]
    channels = [
        ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation") if p is None
        else () if e else ("Zrotation", "Xrotation", "Yrotation")
        for (_, p, _), e in zip(_IPI_NODES, end)
    ]  # fmt: skip
    skeleton = Skeleton(
        names=tuple(names),
        parents=tuple(parents),
        offsets=np.array([o for _, _, o in _IPI_NODES], dtype=float) * CM,
        channels=tuple(channels),
        end_site=tuple(end),
    )
    motion = np.zeros((frames, skeleton.channel_count))
    motion[:, 0:3] = np.asarray(root_cm) * CM
    motion[:, 5] = np.radians(root_yaw_deg)  # root Yrotation
    return MotionCapture(skeleton=skeleton, frame_time=1 / 30, motion=motion)


def test_synthetic_skeleton_is_the_22_joint_ipi_skeleton():
    capture = ipi_standing_capture()
    assert set(capture.skeleton.joint_names) == set(IPI_JOINT_MAP.joints.values())
    assert len(capture.skeleton.joint_names) == 22
    kin = forward_kinematics(capture)
    for name, height in _HEIGHT_CM.items():
        for joint in (name,) if name in IPI_JOINT_MAP.joints else ("L" + name, "R" + name):
            assert kin.position(joint)[0, 1] == pytest.approx(height * CM, abs=1e-12), joint


# ---------------------------------------------------------------------------
# Table 3.2


def test_table_3_2_mass_fractions_sum_to_one():
    assert sum(s.mass_fraction for s in BODY_SEGMENTS) == pytest.approx(1.0, abs=1e-12)


def test_table_5_1_link_masses():
    com = centers_of_mass(forward_kinematics(ipi_standing_capture()), IPI_JOINT_MAP)
    # link 1: 2 feet + 2 shanks; 2: 2 thighs; 3: trunk + 2 upper arms + 2 forearms; 4: head
    np.testing.assert_allclose(com.link_mass_fractions, [0.122, 0.2, 0.597, 0.081], atol=1e-12)
    assert {s.name: s.link for s in BODY_SEGMENTS}["Head"] == 4


# ---------------------------------------------------------------------------
# Standing synthetic skeleton: the CoM where the table puts it


def _expected_standing_com_cm() -> np.ndarray:
    """Whole-body CoM of the synthetic skeleton from Table 3.2 by hand, model axes (X fwd, Y port, Z up)."""
    h = _HEIGHT_CM
    rows = [  # (start height, end height, proximal fraction, mass fraction, count)
        (h["Forearm"], h["Hand"], 0.682, 0.0220, 2),  # forearm ends at the hand (no LFinger22)
        (h["Shoulder"], h["Forearm"], 0.436, 0.0280, 2),
        (h["Foot"], h["Toe"], 0.500, 0.0145, 2),
        (h["Shin"], h["Foot"], 0.433, 0.0465, 2),
        (h["Thigh"], h["Shin"], 0.433, 0.1, 2),
        (h["Head"], h["Head"], 0.0, 0.0810, 1),
        (h["LowerSpine"], h["Neck"], 0.500, 0.497, 1),
    ]
    up = sum(n * m * (z1 + d * (z2 - z1)) for z1, z2, d, m, n in rows)
    forward = 2 * 0.0145 * 0.5 * _FOOT_FORWARD_CM  # only the feet reach forward
    return np.array([forward, 0.0, up])  # symmetric: nothing to port or starboard


def test_standing_whole_body_com_is_where_table_3_2_puts_it():
    kin = to_model_axes(forward_kinematics(ipi_standing_capture()))
    com = centers_of_mass(kin, IPI_JOINT_MAP)
    expected = _expected_standing_com_cm()
    np.testing.assert_allclose(com.whole_body[0] / CM, expected, rtol=0, atol=1e-10)


def test_link_coms_recombine_to_the_whole_body_com():
    capture = read_bvh(DATA / "cmu131" / "131_01.bvh", length_unit=CMU_LENGTH_UNIT)
    com = centers_of_mass(to_model_axes(forward_kinematics(capture)), CMU_JOINT_MAP)
    recombined = np.einsum("j,fji->fi", com.link_mass_fractions, com.link_positions)
    np.testing.assert_allclose(recombined, com.whole_body, rtol=0, atol=1e-12)


def test_com_moves_rigidly_with_the_body():
    # Turning the whole standing body 90 deg about the vertical and moving it must
    # turn and move its CoM the same way (BVH Y-rotation = model Z-rotation).
    still = to_model_axes(forward_kinematics(ipi_standing_capture()))
    moved = to_model_axes(forward_kinematics(ipi_standing_capture(root_cm=(20.0, 100.0, -30.0), root_yaw_deg=90.0)))
    c0 = centers_of_mass(still, IPI_JOINT_MAP).whole_body[0]
    c1 = centers_of_mass(moved, IPI_JOINT_MAP).whole_body[0]
    hip0, hip1 = still.position("Hip")[0], moved.position("Hip")[0]
    yaw = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # +90 deg about model Z
    np.testing.assert_allclose(c1 - hip1, yaw @ (c0 - hip0), atol=1e-12)
    np.testing.assert_allclose(hip1, [-0.30, 0.20, 1.00], atol=1e-12)  # BVH (x, y, z) = (20, 100, -30) cm


def test_forearm_ends_at_the_hand_without_lfinger22_and_at_lfinger22_when_mapped():
    kin = forward_kinematics(ipi_standing_capture())
    com = centers_of_mass(kin, IPI_JOINT_MAP)
    elbow, wrist, fingertip = kin.position("LForearm"), kin.position("LHand"), kin.position("LHand_End")
    np.testing.assert_allclose(com.segment("Left forearm"), elbow + 0.682 * (wrist - elbow), atol=1e-14)
    assert "Left forearm ends at LHand: the map names no LFinger22" in com.notes
    with_finger = IPI_JOINT_MAP.with_names("iPi with fingertip", LFinger22="LHand_End", RFinger22="RHand_End")
    com2 = centers_of_mass(kin, with_finger)
    np.testing.assert_allclose(com2.segment("Left forearm"), elbow + 0.682 * (fingertip - elbow), atol=1e-14)
    assert com2.notes == ()


def test_head_com_is_the_head_joint():
    kin = forward_kinematics(ipi_standing_capture())
    np.testing.assert_array_equal(centers_of_mass(kin, IPI_JOINT_MAP).segment("Head"), kin.position("Head"))


def test_map_naming_a_joint_the_file_lacks(tmp_path):
    path = write_bvh(tmp_path / "ipi.bvh", ipi_standing_capture(3), length_unit=CM)
    kin = forward_kinematics(read_bvh(path, length_unit=CM))
    with pytest.raises(DataFormatError) as info:
        centers_of_mass(kin, CMU_JOINT_MAP)
    error = info.value
    assert error.file == str(path)
    assert error.field == "Hip" and "'Hips'" in error.message and "'Hips'" in error.expected


# ---------------------------------------------------------------------------
# Real recordings


def _inside_feet(com_xy: np.ndarray, points: list[np.ndarray], margin: float) -> bool:
    xy = np.stack([p[:, :2] for p in points], axis=0)
    low, high = xy.min(axis=0) - margin, xy.max(axis=0) + margin
    return bool(np.all((com_xy >= low) & (com_xy <= high)))


@pytest.mark.parametrize(
    "path, unit, joint_map, toes, standing_s",
    [
        # README: 131_01 standing from 6.8 s to 7.9 s.
        ("cmu131/131_01.bvh", CMU_LENGTH_UNIT, CMU_JOINT_MAP, ("LeftToe_End", "RightToe_End"), (6.8, 7.9)),
        # mocapbank stands still for the first 2 s (it kneels from ~5 s to ~10.8 s).
        ("mocapbank/test_mocapbank.bvh", CM, MOCAPBANK_JOINT_MAP, ("LeftAnkle_End", "RightAnkle_End"), (0.0, 2.0)),
    ],
)  # fmt: skip
def test_standing_com_is_over_the_feet_and_links_are_stacked(path, unit, joint_map, toes, standing_s):
    capture = read_bvh(DATA / path, length_unit=unit)
    kin = to_model_axes(forward_kinematics(capture))
    com = centers_of_mass(kin, joint_map)
    frames = (capture.time >= standing_s[0]) & (capture.time <= standing_s[1])
    left, right = ankle_positions(kin, joint_map)
    feet = [left[frames], right[frames], kin.position(toes[0])[frames], kin.position(toes[1])[frames]]
    # Horizontal CoM inside the box spanned by ankles and toe tips (5 cm for the heels).
    assert _inside_feet(com.whole_body[frames, :2], feet, margin=0.05)
    # Upright: link CoMs rise from shanks to head, the whole body between thighs and trunk.
    z = com.link_positions[frames, :, 2]
    assert np.all(np.diff(z, axis=1) > 0.05)
    assert np.all((com.whole_body[frames, 2] > z[:, 1]) & (com.whole_body[frames, 2] < z[:, 2]))


def test_walking_cmu_motionbuilder_skeleton_stays_upright():
    capture = read_bvh(DATA / "cmu12" / "cmu_12_01_walk.bvh", length_unit=CMU_LENGTH_UNIT)
    kin = to_model_axes(forward_kinematics(capture))
    com = centers_of_mass(kin, CMU_MOTIONBUILDER_JOINT_MAP)
    z = com.link_positions[:, :, 2]
    assert np.all(np.diff(z, axis=1) > 0.05)  # shanks < thighs < trunk < head, every frame
    left, right = ankle_positions(kin, CMU_MOTIONBUILDER_JOINT_MAP)
    lateral = np.stack([left[:, 1], right[:, 1]])
    # Walking straight along model X: the CoM stays between the ankles sideways (5 cm slack).
    assert np.all((com.whole_body[:, 1] > lateral.min(axis=0) - 0.05) & (com.whole_body[:, 1] < lateral.max(axis=0) + 0.05))
    assert np.ptp(com.whole_body[:, 0]) > 2.0  # m travelled forward in 4.4 s


def _euler_zxy(capture, joint):
    """R = Rz Rx Ry from the joint's channels (walk01 uses Zrotation Xrotation Yrotation)."""
    z, x, y = (capture.channel(joint, c) for c in ("Zrotation", "Xrotation", "Yrotation"))
    one, zero = np.ones_like(x), np.zeros_like(x)
    Rz = np.array([[np.cos(z), -np.sin(z), zero], [np.sin(z), np.cos(z), zero], [zero, zero, one]])
    Rx = np.array([[one, zero, zero], [zero, np.cos(x), -np.sin(x)], [zero, np.sin(x), np.cos(x)]])
    Ry = np.array([[np.cos(y), zero, np.sin(y)], [zero, one, zero], [-np.sin(y), zero, np.cos(y)]])
    return np.einsum("ijf,jkf,klf->fil", Rz, Rx, Ry)


def test_ankle_positions_are_eqs_3_9_and_3_10_in_the_ship_frame():
    # walk01 has MotionBuilder names without Neck1 or toes.
    walk_map = CMU_MOTIONBUILDER_JOINT_MAP.with_names(
        "bvh-toolbox walk01", Neck="Neck", LToe="LeftFoot_End", RToe="RightFoot_End"
    )
    capture = read_bvh(DATA / "bvhtoolbox" / "walk01.bvh", length_unit=CM)
    bvh = forward_kinematics(capture)
    left, right = ankle_positions(to_model_axes(bvh), walk_map)
    T = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]])  # eq. (3.11), written out again
    skel = capture.skeleton
    for side, got in (("Right", right), ("Left", left)):
        chain = ["Hips", f"{side}UpLeg", f"{side}Leg", f"{side}Foot"]
        R = [_euler_zxy(capture, n) for n in chain[:3]]  # local rotations, from the channels
        r = [skel.offsets[skel.index(n)] for n in chain]
        assert capture.skeleton.channels[skel.index(chain[1])] == ("Zrotation", "Xrotation", "Yrotation")
        hip = np.stack([capture.channel("Hips", c) for c in ("Xposition", "Yposition", "Zposition")], axis=1)
        # eq. (3.9): r_Hip + R_Hip (r_Thigh + R_Thigh (r_Shin + R_Shin r_Foot))
        inner = r[2] + np.einsum("fij,j->fi", R[2], r[3])
        inner = r[1] + np.einsum("fij,fj->fi", R[1], inner)
        ankle_bvh = hip + np.einsum("fij,fj->fi", R[0], inner)
        np.testing.assert_allclose(got, ankle_bvh @ T.T, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------
# Table 3.3: filter, differentiate, filter again


def test_com_velocity_and_acceleration_of_a_slow_sway():
    rate, f, amplitude = 30.0, 0.1, 0.05  # Hz, Hz, m: a 10 s sway, well inside every cutoff
    t = np.arange(0, 120, 1 / rate)
    w = 2 * np.pi * f
    position = np.stack([amplitude * np.sin(w * t), 0.5 * amplitude * np.cos(w * t), 1.0 + 0 * t], axis=1)
    untouched = position.copy()
    kin = center_of_mass_kinematics(position, rate)
    np.testing.assert_array_equal(position, untouched)  # input not modified
    middle = slice(len(t) // 4, 3 * len(t) // 4)  # away from the filter's end effects
    velocity = np.stack([amplitude * w * np.cos(w * t), -0.5 * amplitude * w * np.sin(w * t), 0 * t], axis=1)
    acceleration = -(w**2) * position * [1, 1, 0]
    np.testing.assert_allclose(kin.velocity[middle], velocity[middle], rtol=0, atol=0.01 * amplitude * w)
    np.testing.assert_allclose(kin.acceleration[middle], acceleration[middle], rtol=0, atol=0.02 * amplitude * w**2)


def test_com_kinematics_removes_noise_above_the_cutoffs():
    rate = 30.0
    t = np.arange(0, 60, 1 / rate)
    noise = 0.002 * np.random.default_rng(1).standard_normal((t.size, 3))  # 2 mm tracking jitter
    kin = center_of_mass_kinematics(np.array([0.0, 0.0, 1.0]) + noise, rate)
    raw_speed = np.abs(np.diff(noise, axis=0) * rate).std()  # ~0.085 m/s of apparent speed
    assert kin.velocity.std() < 0.05 * raw_speed


def test_cmu_walking_speed_from_com_velocity():
    capture = read_bvh(DATA / "cmu131" / "131_01.bvh", length_unit=CMU_LENGTH_UNIT)
    com = centers_of_mass(to_model_axes(forward_kinematics(capture)), CMU_JOINT_MAP)
    kin = center_of_mass_kinematics(com.whole_body, capture.sample_rate)
    walk = (capture.time >= 4.5) & (capture.time <= 6.0)
    i0, i1 = np.flatnonzero(walk)[[0, -1]]
    # The mean velocity is the displacement over the time taken (filtered position).
    mean_velocity = kin.velocity[walk].mean(axis=0)
    displacement_rate = (kin.position[i1] - kin.position[i0]) / (capture.time[i1] - capture.time[i0])
    np.testing.assert_allclose(mean_velocity, displacement_rate, rtol=0, atol=0.02)
    assert 0.8 < mean_velocity[0] < 1.6  # m/s, forward walking speed of an adult
    standing = (capture.time >= 6.8) & (capture.time <= 7.9)
    assert np.all(np.linalg.norm(kin.velocity[standing], axis=1) < 0.5 * mean_velocity[0])


def test_a_segment_table_leaving_a_link_empty_is_an_error_naming_the_link():
    kin = forward_kinematics(ipi_standing_capture())
    without_head = tuple(s for s in BODY_SEGMENTS if s.link != 4)
    with pytest.raises(ValueError, match="link 4 \\(head\\)") as error:
        centers_of_mass(kin, IPI_JOINT_MAP, segments=without_head)
    assert "no segments" in str(error.value)
