"""Parameter factories: Table 4.1's mass equivalence and the human-like model."""

import numpy as np
import pytest

from diagrams.parameters import (ALL_FREE, CONTROLLED, DOF_NAMES, LinkParameters, PendulumParameters,
                                 equal_link_inertia, four_equal_links, human_like, single_segment)


def test_four_equal_links_reproduce_table_4_1():
    params = four_equal_links()
    for link in params.links:
        assert link.mass == pytest.approx(19.5)
        assert link.joint_to_joint[2] == pytest.approx(0.435)
        assert link.inertia[0] == pytest.approx(7.19, abs=0.005)  # Table 4.1 prints 7.19 kg m^2
        assert link.inertia[2] == pytest.approx(0.250)


def test_mass_equivalence_gives_the_single_segment_inertia_back():
    """Eqs. 4.65-4.67: four stacked links about the whole CoM have I_G = 47.2 kg m^2."""
    params = four_equal_links()
    z = np.cumsum([0.0] + [l.joint_to_joint[2] for l in params.links[:-1]])
    coms = z + np.array([l.com[2] for l in params.links])
    m = np.array([l.mass for l in params.links])
    c = (m * coms).sum() / m.sum()
    I_G = sum(l.inertia[0] + l.mass * (zc - c) ** 2 for l, zc in zip(params.links, coms))
    assert I_G == pytest.approx(47.2, rel=1e-12)
    assert equal_link_inertia(47.2, 19.5, 0.435) == pytest.approx(47.2 / 4 - 5 * 19.5 * 0.2175**2)


def test_human_like_model_has_the_body_mass_and_a_plausible_com():
    params = human_like(1.75, 78.0)
    assert params.total_mass == pytest.approx(78.0, rel=1e-12)
    assert params.upright_com_height() == pytest.approx(0.94, abs=0.01)  # about 54 % of stature above the ankle
    heights = [l.joint_to_joint[2] for l in params.links]
    assert sum(heights) == pytest.approx(1.75 * (1 - 0.039), rel=1e-12)  # ankle to the top of the head
    scaled = human_like(1.75 * 1.1, 78.0)
    assert scaled.upright_com_height() == pytest.approx(1.1 * params.upright_com_height(), rel=1e-12)


def test_patterns_and_validation():
    assert sum(CONTROLLED) == 7 and sum(ALL_FREE) == 12
    assert human_like().free_dof_names == ("ankle_roll", "ankle_pitch", "knee_pitch", "hip_roll", "hip_pitch",
                                           "neck_roll", "neck_pitch")
    assert len(DOF_NAMES) == 12
    with pytest.raises(ValueError, match="triangle inequality"):
        LinkParameters("bad", 1.0, (0, 0, 0.1), (0, 0, 0.2), (1.0, 0.1, 0.1))
    with pytest.raises(ValueError, match="mass must be positive"):
        LinkParameters("bad", -1.0, (0, 0, 0.1), (0, 0, 0.2), (0.1, 0.1, 0.1))
    with pytest.raises(ValueError, match="12 entries"):
        PendulumParameters(links=four_equal_links().links, free=(True,) * 5)
    with pytest.raises(ValueError, match="only the ankle"):
        single_segment(free=ALL_FREE)


def test_the_stature_is_the_height_a_model_was_made_from():
    """PendulumParameters.stature: ankle to head top over 1 - Winter's ankle height, across the stated range."""
    rng = np.random.default_rng(20261224)
    for height, mass in zip(rng.uniform(1.45, 2.05, 8), rng.uniform(45.0, 120.0, 8)):
        params = human_like(height, mass)
        assert params.stature() == pytest.approx(height, rel=1e-12)
        assert sum(link.joint_to_joint[2] for link in params.links) < 0.97 * height  # the links alone are short
