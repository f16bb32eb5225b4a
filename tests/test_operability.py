"""Motion-induced interruptions from the deck reaction, and Graham's beside them (diagrams.studies.operability)."""

import numpy as np
import pytest
from pydrake.systems.primitives import ConstantVectorSource

from diagrams.studies.operability import (BaseOfSupportPolygon, BaseOfSupportRectangle, OperabilityCase,
                                          assess_case, assess_cases, centre_of_force, count_interruptions,
                                          criteria_comparison, operability_map, operability_polar,
                                          plot_operability_polar, reaction_force_person_frame,
                                          sole_centre_of_force)
from diagrams.parameters import GRM3D, human_like
from diagrams.sea_trial import simulate_trial


@pytest.mark.parametrize("direction", [0.0, np.pi / 2])
def test_centre_of_force_of_a_rigid_person_on_an_accelerating_deck(direction):
    """Statics of a rigid body: a forward deck acceleration a moves the CoF at the sole back by
    (h + h_a) a / g, h the CoM above the ankle and h_a the ankle above the sole; the plane through the
    ankle (centre_of_force) sees only h a / g."""
    params = human_like(free=GRM3D, direction=direction)
    ship = np.zeros(12)
    ship[9] = 1.2  # m/s^2 towards the bow
    result = simulate_trial(ConstantVectorSource(ship), params, None, duration=0.1)
    h, h_a = params.upright_com_height(), BaseOfSupportRectangle().ankle_height
    front = np.array([np.cos(direction), -np.sin(direction)])  # the bow in the person's (x, y)
    ankle_plane = centre_of_force(result.ankle_moment_person_frame, result.reaction_force[:, 2])
    np.testing.assert_allclose(ankle_plane, np.broadcast_to(-h * 1.2 / params.gravity * front, ankle_plane.shape),
                               atol=1e-12)
    sole = sole_centre_of_force(result.ankle_moment_person_frame, reaction_force_person_frame(result),
                                ankle_height=h_a)
    np.testing.assert_allclose(sole, np.broadcast_to(-(h + h_a) * 1.2 / params.gravity * front, sole.shape),
                               atol=1e-12)
    in_ship_frame = sole_centre_of_force(result.ankle_moment, result.reaction_force, ankle_height=h_a)
    np.testing.assert_allclose(in_ship_frame[:, 0], -(h + h_a) * 1.2 / params.gravity, rtol=1e-12)


def test_centre_of_force_needs_the_feet_on_the_deck():
    with pytest.raises(ValueError, match="sample 1: the deck-normal reaction"):
        centre_of_force(np.zeros((3, 3)), np.array([700.0, -1.0, 700.0]))
    with pytest.raises(ValueError, match="sample 1: the deck-normal reaction"):
        sole_centre_of_force(np.zeros((3, 3)), [[0, 0, 700.0], [0, 0, -1.0], [0, 0, 700.0]], ankle_height=0.07)
    with pytest.raises(ValueError, match="must both be"):
        sole_centre_of_force(np.zeros((3, 3)), np.full(3, 700.0), ankle_height=0.07)


def test_interruptions_are_counted_once_per_exit():
    t = np.arange(0, 10, 0.1)
    inside = np.ones_like(t, bool)
    inside[10:13] = False  # one exit
    inside[14:15] = False  # re-exit 0.4 s later: the same interruption
    inside[60:62] = False  # another
    assert count_interruptions(t, inside) == 2
    assert count_interruptions(t, inside, min_separation=0.1) == 3
    assert BaseOfSupportRectangle().contains(0.0, 0.0) and not BaseOfSupportRectangle().contains(0.0, 0.3)


def test_interruptions_grow_with_wave_height_in_beam_seas():
    outcomes = operability_map([(0.0, 0.0, 0.0)], [0.5, 3.0], base_case=OperabilityCase(heading=np.pi / 2),
                               duration=90.0)
    calm, rough = outcomes[0]
    assert calm.mii_count == 0 and calm.operable
    assert rough.mii_per_minute > 1.0 and not rough.operable
    assert np.abs(rough.cof[:, 1]).max() > 0.15 > np.abs(calm.cof[:, 1]).max()
    assert not calm.fell and not rough.fell


def test_model_events_are_the_counted_exits_with_side_and_margin():
    """Beam seas, a person facing the bow: every MII leaves the stance sideways, past the BoS edge."""
    outcome = assess_case(OperabilityCase(significant_wave_height=3.0, heading=np.pi / 2), duration=60.0)
    support = BaseOfSupportRectangle()
    assert len(outcome.events) == outcome.mii_count == count_interruptions(
        outcome.time, support.contains(outcome.cof[:, 0], outcome.cof[:, 1])) >= 3
    for event in outcome.events:
        assert event.direction in ("left", "right") and event.criterion == "model"
        k = np.searchsorted(outcome.time, event.time)
        assert event.margin == pytest.approx(abs(outcome.cof[k, 1]) - support.half_width, abs=1e-12)
        assert event.start <= event.time <= event.end
    assert outcome.graham_events and all(e.criterion in ("tipping", "sliding") for e in outcome.graham_events)
    assert outcome.graham_spectral_mii_per_minute > 0 and np.isfinite(outcome.graham_mii_per_minute)


def test_the_model_leans_into_the_apparent_vertical_and_needs_less_of_its_stance_than_a_rigid_body():
    """Same motion, both bodies, both limits: the four-link model's lateral CoF moves less than Graham's
    rigid body's (it keeps its CoM along the apparent vertical), so against one set of limits it counts
    fewer MIIs; Graham's wider limits (0.25 h sideways against the 0.15 m stance) count fewer than the
    stance for either body."""
    outcome = assess_case(OperabilityCase(significant_wave_height=3.0, heading=np.pi / 2), duration=120.0)
    comparison = criteria_comparison(outcome)
    n = comparison.counts
    assert n["four-link", "stance"] == outcome.mii_count
    assert n["rigid", "graham"] == sum(e.criterion == "tipping" for e in outcome.graham_events)
    assert comparison.rms_cof["four-link"][1] < 0.8 * comparison.rms_cof["rigid"][1]
    assert n["four-link", "stance"] <= n["rigid", "stance"] and n["four-link", "graham"] <= n["rigid", "graham"]
    assert n["four-link", "graham"] < n["four-link", "stance"] and n["rigid", "graham"] < n["rigid", "stance"]
    a = comparison.agreement
    assert len(a.hits) + len(a.false_alarms) == n["four-link", "stance"]
    assert len(a.hits) + len(a.misses) == n["rigid", "graham"]
    assert "four-link model CoF" in comparison.table()


def test_a_batch_of_cases_equals_the_cases_one_by_one():
    cases = [OperabilityCase(significant_wave_height=3.0, heading=h, deck_point=(0.0, 4.5, 8.0))
             for h in (np.pi / 2, np.pi)]
    batch = assess_cases(cases, duration=20.0)
    for case, outcome in zip(cases, batch):
        alone = assess_case(case, duration=20.0)
        assert np.array_equal(outcome.cof, alone.cof) and outcome.events == alone.events
        assert outcome.graham_events == alone.graham_events
        assert outcome.graham_spectral_mii_per_minute == alone.graham_spectral_mii_per_minute


def test_operability_polar_table_and_plot():
    import matplotlib
    matplotlib.use("Agg")
    headings = np.radians([0.0, 90.0, 180.0, 270.0])
    polar = operability_polar(headings, [(0.0, 0.0, 0.0), (0.0, 4.5, 8.0)],
                              base_case=OperabilityCase(significant_wave_height=3.0), duration=20.0)
    assert polar.outcomes.shape == (4, 2) and polar.rates("model").shape == (4, 2)
    rice = polar.rates("graham_spectral")
    # beam seas move a person more than head or following seas, by either criterion
    assert rice[1, 1] > max(rice[0, 1], rice[2, 1]) and rice[3, 1] > max(rice[0, 1], rice[2, 1])
    table = polar.table(["midship", "bridge wing"])
    assert len(table.splitlines()) == 2 + 8 and "bridge wing" in table and "Rice" in table
    axes = plot_operability_polar(polar, ["midship", "bridge wing"])
    assert len(axes) == 2 and axes[0].get_title().startswith("four-link")
    with pytest.raises(ValueError, match="criterion must be one of"):
        polar.rates("rice")


def test_a_measured_base_of_support_becomes_a_polygon_about_the_ankles_in_the_person_frame():
    """A rectangular measured outline, for a person facing port with the ankles' midpoint at (1, 2):
    about O and turned into P it is the rectangle again, with the rectangle's margins."""
    from data_io.analysis.base_of_support import BaseOfSupport

    n = 4
    local = np.array([[0.2, -0.15], [0.2, 0.15], [-0.07, 0.15], [-0.07, -0.15]])  # toe, heel, half-width in P
    R_SP = np.array([[0.0, -1.0], [1.0, 0.0]])  # facing port
    outline = np.broadcast_to(local @ R_SP.T + [1.0, 2.0], (n, 4, 2))
    nan = np.full((n, 2), np.nan)
    bos = BaseOfSupport(time=np.arange(n) * 0.1, outline=outline, left_ankle=np.tile([0.9, 2.0], (n, 1)),
                        right_ankle=np.tile([1.1, 2.0], (n, 1)), left_cof=nan, right_cof=nan,
                        left_force=np.zeros(n), right_force=np.zeros(n), left_loaded=np.zeros(n, bool),
                        right_loaded=np.zeros(n, bool), cof=nan, loaded=np.zeros(n, bool), com=np.zeros((n, 2)),
                        direction=np.full(n, np.pi / 2))
    polygon = BaseOfSupportPolygon.from_measured(bos)
    np.testing.assert_allclose(polygon.outline, local, atol=1e-15)
    points = np.array([[0.0, 0.0], [0.25, 0.1], [-0.1, -0.2]])
    rectangle = BaseOfSupportRectangle(toe=0.2, heel=0.07, half_width=0.15)
    np.testing.assert_allclose(polygon.margin(points)[0], rectangle.margin(points)[0], atol=1e-15)
    assert list(polygon.contains(points[:, 0], points[:, 1])) == [True, False, False]


def test_base_of_support_for_a_stature_scales_the_foot():
    tall = BaseOfSupportRectangle.for_stature(1.925)
    default = BaseOfSupportRectangle()
    assert tall.toe == pytest.approx(1.1 * default.toe) and tall.ankle_height == pytest.approx(0.039 * 1.925)
    assert tall.half_width == default.half_width
