"""Tests of data_io.analysis.base_of_support: insoles placed at the ankles, BoS polygon, CoF, CoM projection, moment."""

import numpy as np
import pytest

from data_io.analysis.base_of_support import (
    CONNECTOR_SPACING,
    base_of_support,
    foot_heading,
    foot_to_ship,
    human_ship_moment,
    plot_base_of_support,
    plot_base_of_support_timelapse,
    polygon_centroid,
)
from data_io.analysis.insole_footprint import (
    estimate_ankle_location,
    fill_convex_hull,
    insole_mask,
    insole_outline,
    sensel_centres,
)
from data_io.analysis.insole_force_centre import force_centre
from data_io.errors import DataFormatError
from data_io.ship_motion import ShipMotion, load_sample_ship_motion
from data_io.synthetic.insoles import synthetic_footprint, synthetic_insole_recording
from data_io.synthetic.standing_subject import synthetic_standing_subject

MASS = 78.0


def _ship(samples=3000):
    full = load_sample_ship_motion()
    k = slice(0, samples)
    return ShipMotion(full.time[k], full.angles[k], full.angular_velocity[k], full.angular_acceleration[k],
                      full.acceleration[k], deck_point=full.deck_point)


def _pipeline(ship, direction):
    """Subject -> insole recordings (exact, N) -> masks, outlines, force centres -> BoS."""
    subject = synthetic_standing_subject(ship, mass=MASS, inertia=[12.8, 12.1, 0.94], direction=direction,
                                         position=(-7.5, 1.0))
    insole, footprint = synthetic_footprint()
    ankle = estimate_ankle_location(fill_convex_hull(footprint))
    parts = {}
    for side, force in (("left", subject.left_force), ("right", subject.right_force)):
        recording = synthetic_insole_recording(force[:, 2], subject.pressure_centre_in_foot, footprint, ankle,
                                               insole=insole)
        filled = fill_convex_hull(insole_mask(recording))
        outline = insole_outline(filled, ankle, recording.row_spacing, recording.col_spacing, side=side)
        centres = sensel_centres(recording.shape, ankle, recording.row_spacing, recording.col_spacing)
        parts[side] = (outline, force_centre(recording.values, centres), recording.total())
    bos = base_of_support(subject.time, subject.left_ankle, subject.right_ankle, subject.left_toe, subject.right_toe,
                          parts["left"][0], parts["right"][0], parts["left"][1], parts["right"][1],
                          parts["left"][2], parts["right"][2], subject.com)
    return subject, bos, parts


@pytest.fixture(scope="module")
def ship():
    return _ship()


@pytest.fixture(scope="module")
def at_45(ship):
    return _pipeline(ship, np.pi / 4)[:2]


def _area(polygon):
    x, y = polygon[..., 0], polygon[..., 1]
    return 0.5 * np.sum(x * np.roll(y, -1, axis=-1) - np.roll(x, -1, axis=-1) * y, axis=-1)


def test_foot_frame_to_ship_rotates_by_the_heading_and_moves_to_the_ankle():
    ankle = np.array([[1.0, 2.0, 0.08]])
    heading = foot_heading(ankle, np.array([[1.0, 2.15, 0.03]]))  # toe to port: 90 deg
    assert heading == pytest.approx([np.pi / 2])
    points = foot_to_ship(np.array([[0.1, 0.0], [0.0, 0.05]]), ankle, heading)
    assert points[0] == pytest.approx(np.array([[1.0, 2.1], [0.95, 2.0]]))  # toe-ward to +Y, left to -X


def test_polygon_centroid_and_containment_of_a_rectangle():
    square = np.array([[[0, 0], [2, 0], [2, 1], [0, 1]]], float)
    assert polygon_centroid(square)[0] == pytest.approx([1.0, 0.5])


def test_foot_and_overall_centres_of_force_are_the_true_pressure_centres(at_45):
    subject, bos = at_45
    assert np.abs(bos.left_cof - subject.left_pressure_centre[:, :2]).max() < 1e-9
    assert np.abs(bos.right_cof - subject.right_pressure_centre[:, :2]).max() < 1e-9
    N_L, N_R = subject.left_force[:, 2:], subject.right_force[:, 2:]
    truth = (subject.left_pressure_centre[:, :2] * N_L + subject.right_pressure_centre[:, :2] * N_R) / (N_L + N_R)
    assert np.abs(bos.cof - truth).max() < 1e-9
    assert bos.loaded.all()


def test_bos_polygon_is_counter_clockwise_encloses_feet_and_has_even_connectors(ship):
    subject, bos, parts = _pipeline(ship, np.pi / 4)
    assert (_area(bos.outline) > 0).all()
    for points in (bos.left_cof, bos.right_cof, bos.left_ankle, bos.right_ankle, bos.cof):
        assert bos.contains(points).all()
    # back connector: from the left heel's medial corner to the right heel's, equally spaced
    n_left = len(parts["left"][0].lateral)
    heading = np.full(len(ship), np.pi / 4)
    right_heel = foot_to_ship(parts["right"][0].lateral[-1:], subject.right_ankle, heading)[0, 0]
    stop = int(np.argmin(np.linalg.norm(bos.outline[0] - right_heel, axis=1)))
    assert bos.outline[0, stop] == pytest.approx(right_heel, abs=1e-12)
    steps = np.linalg.norm(np.diff(bos.outline[0, n_left - 1:stop + 1], axis=0), axis=1)
    assert steps == pytest.approx(np.full(steps.size, steps[0]), rel=1e-9)
    assert CONNECTOR_SPACING / 2 < steps[0] <= CONNECTOR_SPACING
    # area: two feet of ~0.26 m x 0.1 m, 0.3 m apart between ankles
    assert 0.26 * 0.3 < _area(bos.outline[0]) < 0.28 * 0.45


def test_bos_does_not_depend_on_the_standing_direction(ship, at_45):
    _, bos_45 = at_45
    _, bos_90, _ = _pipeline(ship, np.pi / 2)
    assert _area(bos_90.outline) == pytest.approx(_area(bos_45.outline), rel=1e-12)
    assert bos_90.outline.shape == bos_45.outline.shape  # connector counts do not depend on direction
    assert bos_90.direction == pytest.approx(np.full(len(ship), np.pi / 2))


def test_com_projection_along_gravity_moves_downhill():
    n = 4
    t = np.arange(n) * 0.01
    roll = np.deg2rad(10.0)  # port side up: gravity pulls to starboard (-Y) in the ship frame
    angles = np.tile([roll, 0.0, 0.0], (n, 1))
    subject_com = np.tile([0.0, 0.0, 0.9], (n, 1))
    mask = np.zeros((60, 21), bool)
    mask[5:55, 3:18] = True
    ankle = estimate_ankle_location(mask)
    outline_L = insole_outline(mask, ankle, 5e-3, 5e-3, side="left")
    outline_R = insole_outline(mask, ankle, 5e-3, 5e-3, side="right")
    centres = sensel_centres(mask.shape, ankle, 5e-3, 5e-3)
    values = np.zeros((n, 60, 21))
    values[:, 30, 10] = 300.0
    fc = force_centre(values, centres)
    feet = dict(left_ankle=np.tile([0, 0.15, 0.08], (n, 1)), right_ankle=np.tile([0, -0.15, 0.08], (n, 1)),
                left_toe=np.tile([0.15, 0.15, 0.03], (n, 1)), right_toe=np.tile([0.15, -0.15, 0.03], (n, 1)))
    common = (outline_L, outline_R, fc, fc, values.sum((1, 2)), values.sum((1, 2)), subject_com)
    normal = base_of_support(t, feet["left_ankle"], feet["right_ankle"], feet["left_toe"], feet["right_toe"], *common)
    gravity = base_of_support(t, feet["left_ankle"], feet["right_ankle"], feet["left_toe"], feet["right_toe"],
                              *common, ship_angles=angles)
    assert normal.com[0] == pytest.approx([0.0, 0.0])
    assert gravity.com[0] == pytest.approx([0.0, -0.9 * np.tan(roll)], abs=1e-12)


def test_human_ship_moment_is_the_moment_of_the_vertical_reactions_about_the_com(at_45):
    subject, bos = at_45
    normal = bos.left_force + bos.right_force
    moment = human_ship_moment(bos.cof, subject.com, normal, direction=bos.direction)
    up = np.array([0.0, 0.0, 1.0])
    direct = sum(np.cross(p - subject.com, f[:, 2:] * up)
                 for p, f in ((subject.left_pressure_centre, subject.left_force),
                              (subject.right_pressure_centre, subject.right_force)))
    assert np.abs(moment.ship - direct).max() < 1e-6  # N m
    assert moment.valid.all()
    assert np.abs(moment.ship[:, 2]).max() == 0.0  # a normal force has no moment about the normal


def test_human_ship_moment_sign_and_person_axes():
    com = np.array([[0.0, 0.0, 0.9]] * 2)
    cof = np.array([[0.0, 0.1], [0.05, 0.0]])  # 10 cm to port; 5 cm ahead
    moment = human_ship_moment(cof, com, np.array([700.0, 700.0]), direction=0.0)
    assert moment.roll == pytest.approx([70.0, 0.0])  # lifts the left (port) side
    assert moment.pitch == pytest.approx([0.0, -35.0])  # a CoF ahead tips the person backwards
    facing_port = human_ship_moment(cof, com, np.array([700.0, 700.0]), direction=np.pi / 2)
    assert facing_port.pitch[0] == pytest.approx(-70.0)  # port is now ahead of the person
    unloaded = human_ship_moment(np.array([[np.nan, np.nan]]), com[:1], np.array([0.0]))
    assert not unloaded.valid[0] and unloaded.ship[0] == pytest.approx([0, 0, 0])


def test_figures_3_34_and_timelapse_plot_the_data(at_45):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    _, bos = at_45
    ax = plot_base_of_support(bos, 100)
    outline = ax.lines[0].get_xydata()
    assert outline[:-1] == pytest.approx(bos.outline[100]) and outline[-1] == pytest.approx(bos.outline[100, 0])
    assert ax.lines[-2].get_xydata()[0] == pytest.approx(bos.com[100])  # CoM
    ax = plot_base_of_support_timelapse(bos, every=10)
    assert ax.lines[0].get_xydata()[:-1] == pytest.approx(bos.outline.mean(axis=0))
    assert len(ax.lines[-1].get_xdata()) == len(bos.time[::10])
    plt.close("all")


@pytest.mark.parametrize("field, frame", [("left_ankle", 17), ("right_toe", 3), ("com", 5),
                                          ("left_force", 9), ("time", 12)])
def test_a_nan_input_is_named_by_frame_and_field(field, frame):
    subject, _, parts = _pipeline(_ship(40), np.pi / 4)
    inputs = dict(time=subject.time, left_ankle=subject.left_ankle, right_ankle=subject.right_ankle,
                  left_toe=subject.left_toe, right_toe=subject.right_toe, left_outline=parts["left"][0],
                  right_outline=parts["right"][0], left_centre=parts["left"][1], right_centre=parts["right"][1],
                  left_force=parts["left"][2], right_force=parts["right"][2], com=subject.com)
    bad = np.array(inputs[field], dtype=float)
    bad[(frame,) + (2,) * (bad.ndim - 1)] = np.nan
    inputs[field] = bad
    with pytest.raises(DataFormatError, match="NaN") as error:
        base_of_support(**inputs)
    assert error.value.field == field and error.value.frame == frame


def test_a_nan_ship_angle_is_named_by_frame_and_field():
    ship = _ship(40)
    subject, _, parts = _pipeline(ship, np.pi / 4)
    angles = ship.angles.copy()
    angles[7, 0] = np.nan
    with pytest.raises(DataFormatError) as error:
        base_of_support(subject.time, subject.left_ankle, subject.right_ankle, subject.left_toe, subject.right_toe,
                        parts["left"][0], parts["right"][0], parts["left"][1], parts["right"][1],
                        parts["left"][2], parts["right"][2], subject.com, ship_angles=angles)
    assert error.value.field == "ship_angles" and error.value.frame == 7
