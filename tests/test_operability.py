"""Motion-induced interruptions from the ankle reaction (diagrams.studies.operability)."""

import numpy as np
import pytest
from pydrake.systems.primitives import ConstantVectorSource

from diagrams.studies.operability import (BaseOfSupportRectangle, OperabilityCase, assess_case, centre_of_force,
                                  count_interruptions, operability_map)
from diagrams.parameters import GRM3D, human_like
from diagrams.sea_trial import simulate_trial


def test_centre_of_force_of_a_rigid_person_on_an_accelerating_deck():
    """Statics of a rigid body: a forward deck acceleration a moves the CoF back by h a / g."""
    params = human_like(free=GRM3D)
    ship = np.zeros(12)
    ship[9] = 1.2  # m/s^2 forward
    result = simulate_trial(ConstantVectorSource(ship), params, None, duration=0.1)
    cof = centre_of_force(result.ankle_moment_person_frame, result.reaction_force[:, 2])
    h = params.upright_com_height()
    np.testing.assert_allclose(cof[:, 0], -h * 1.2 / params.gravity, rtol=1e-12)
    np.testing.assert_allclose(cof[:, 1], 0.0, atol=1e-12)


def test_centre_of_force_needs_the_feet_on_the_deck():
    with pytest.raises(ValueError, match="sample 1: the deck-normal reaction"):
        centre_of_force(np.zeros((3, 3)), np.array([700.0, -1.0, 700.0]))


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
