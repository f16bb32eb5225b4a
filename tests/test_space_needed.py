"""The space a person needs on a moving deck (diagrams.studies.space_needed, thesis section 6.3)."""

import numpy as np
import pytest
from pydrake.systems.primitives import ConstantVectorSource

from diagrams.parameters import WINTER, human_like
from diagrams.sea_trial import simulate_trial
from diagrams.studies.space_needed import (BodyExtent, landmarks_from_centers_of_mass, landmarks_from_trial,
                                           plot_clearance, plot_space_needed, space_needed, space_needed_of_trial,
                                           space_needed_study)


def test_an_upright_person_needs_the_trunks_half_depth_and_half_width():
    """At rest (a still deck) the body's own extent: the trunk's semi-axes (0.06 H, 0.259 H / 2), wider than
    the head; nothing added by motion."""
    result = simulate_trial(ConstantVectorSource(np.zeros(12)), human_like(), None, duration=1.0)
    space = space_needed_of_trial(result)
    assert space.static_clearance == pytest.approx({"front": 0.06 * 1.75, "back": 0.06 * 1.75,
                                                    "left": 0.259 * 1.75 / 2, "right": 0.259 * 1.75 / 2}, abs=1e-12)
    assert space.clearance == pytest.approx(space.static_clearance, abs=1e-12)
    assert max(abs(v) for v in space.extra.values()) < 1e-12 and not space.fell
    assert space.footprint == pytest.approx((0.21, 0.45325), abs=1e-12)


def test_landmarks_are_the_plants_own_centre_of_mass_in_the_ship_frame():
    """Two independent paths: the package's forward kinematics of the logged angles (visualization) and the
    compiled kernel's CoM output; facing port, the person's front is the ship's port side."""
    from data_io.ship_motion import load_sample_ship_motion
    from diagrams.studies.operability import DEFAULT_CONTROLLER

    params = human_like(direction=np.pi / 2)
    result = simulate_trial(load_sample_ship_motion(), params, DEFAULT_CONTROLLER, duration=20.0)
    landmarks, upright = landmarks_from_trial(result)
    R_PS = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(landmarks["com"] @ R_PS.T, result.com_position, atol=1e-12)
    assert upright["head"][2] > upright["shoulders"][2] > upright["trunk"][2] > 0
    space = space_needed_of_trial(result)
    assert space.ship_clearance["port"] == pytest.approx(space.clearance["front"], abs=1e-12)
    assert space.ship_clearance["bow"] == pytest.approx(space.clearance["right"], abs=1e-12)


def test_clearance_adds_the_excursion_to_the_body_extent():
    """A head swaying 0.3 m to the person's left (facing port) and a still trunk: the left clearance is
    the head's 0.3 m plus its radius, or the trunk's half-width, whichever reaches further."""
    time = np.linspace(0.0, 10.0, 1001)
    sway = 0.3 * np.clip(np.sin(2 * np.pi * time / 10.0), 0, None)
    head = np.column_stack((-sway, np.zeros_like(time), np.full_like(time, 1.6)))  # person's left = ship's -X
    trunk = np.tile([0.0, 0.0, 1.2], (time.size, 1))
    extent = BodyExtent()
    space = space_needed(time, {"head": head, "trunk": trunk}, direction=np.pi / 2,
                         upright={"head": np.array([0.0, 0.0, 1.6]), "trunk": np.array([0.0, 0.0, 1.2])},
                         extent=extent)
    assert space.clearance["left"] == pytest.approx(max(0.3 + extent.head_radius, extent.trunk_half_width),
                                                    abs=1e-6)
    assert space.clearance["right"] == pytest.approx(extent.trunk_half_width, abs=1e-12)
    assert space.ship_clearance["stern"] == pytest.approx(space.clearance["left"], abs=1e-12)
    envelope = space.envelope["head"]
    assert envelope.largest == pytest.approx(0.3, abs=1e-6) and envelope.minimum[0] == pytest.approx(-0.3, abs=1e-6)
    hull = envelope.hull
    assert hull[:, 0].min() == pytest.approx(-0.3, abs=1e-6) and np.ptp(hull[:, 1]) == 0
    assert "left" in space.table()
    with pytest.raises(ValueError, match="unknown landmarks"):
        space_needed(time, {"knee": trunk}, direction=0.0)


def test_body_extent_scales_with_stature():
    extent = BodyExtent.for_stature(1.6)
    assert extent.trunk_half_width == pytest.approx(0.5 * WINTER.shoulder_width * 1.6)
    assert extent.head_radius == pytest.approx(0.10 * 1.6 / 1.75)
    assert extent.reach("trunk", np.array([np.sqrt(0.5), np.sqrt(0.5)])) == pytest.approx(
        np.hypot(extent.trunk_half_depth, extent.trunk_half_width) * np.sqrt(0.5))


def test_a_recording_gives_landmarks_about_its_standing_point():
    from data_io.analysis.body_com import CentersOfMass

    frames = 5
    links = np.tile([[0.0, 0.0, 0.5], [0.0, 0.0, 0.9], [0.1, 0.0, 1.3], [0.1, 0.0, 1.65]], (frames, 1, 1))
    centers = CentersOfMass(segments=(), segment_positions=np.zeros((frames, 0, 3)), link_positions=links,
                            link_mass_fractions=np.full(4, 0.25), whole_body=links.mean(axis=1), frame_time=0.01,
                            axes="model")
    landmarks = landmarks_from_centers_of_mass(centers, origin=[0.1, 0.0, 0.0])
    assert set(landmarks) == {"head", "trunk", "com"}
    np.testing.assert_allclose(landmarks["head"][0], [0.0, 0.0, 1.65])
    with pytest.raises(ValueError, match="model axes"):
        landmarks_from_centers_of_mass(CentersOfMass((), np.zeros((1, 0, 3)), links[:1], np.ones(4), links[0, :1],
                                                     0.01, "BVH"), origin=np.zeros(3))


def test_beam_seas_need_more_room_sideways_than_head_seas():
    """A person facing the bow on the bridge wing: rolling beam seas widen the space needed to the sides,
    head seas hardly at all."""
    import matplotlib
    matplotlib.use("Agg")
    study = space_needed_study(np.radians([90.0, 180.0]), [(3.0, 8.0)], deck_point=(0.0, 4.5, 8.0), duration=30.0)
    beam, head = study.results[:, 0]
    assert beam.footprint[1] > beam.static_clearance["left"] * 2 + 0.2
    assert head.footprint[1] - 2 * head.static_clearance["left"] < 0.05
    assert beam.envelope["head"].largest > 3 * head.envelope["head"].largest
    assert len(study.table().splitlines()) == 2 + 2 + 1
    assert len(plot_clearance(study)) == 4
    plot_space_needed(beam)
