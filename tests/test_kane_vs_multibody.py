"""The matrix-Kane plant against its MultibodyPlant twin, built from the same parameters.

As Drake's examples/acrobot/test/multibody_dynamics_test.cc does for the
hand-derived acrobot: many random states, ship motions and moments, every
locking pattern, several standing directions; physical results agree to 1e-8.
"""

import numpy as np
import pytest

from diagrams.systems.kane_plant import KanePlant
from diagrams.systems.multibody_twin import MultibodyTwin
from diagrams.parameters import ALL_FREE, CONTROLLED, GRM3D, PLANAR, PSM3D, four_equal_links, human_like

PATTERNS = {"all_free": ALL_FREE, "controlled": CONTROLLED, "psm3d": PSM3D, "grm3d": GRM3D, "planar": PLANAR}
QUANTITIES = ("vdot", "qdot", "reaction_force", "ankle_moment", "joint_constraint_moments",
              "link_angular_accelerations", "com_position", "energy")


def _pair(params, translational_input):
    kane, twin = KanePlant(params, translational_input), MultibodyTwin(params, translational_input=translational_input)
    return (kane, kane.CreateDefaultContext()), (twin, twin.CreateDefaultContext())


@pytest.mark.parametrize("pattern", list(PATTERNS))
@pytest.mark.parametrize("direction", [0.0, np.pi / 4, np.pi / 2])
def test_kane_and_multibody_agree_on_random_states(pattern, direction):
    factory = human_like if pattern in ("controlled", "psm3d", "grm3d") else four_equal_links
    params = factory(free=PATTERNS[pattern], direction=direction)
    rng = np.random.default_rng(hash((pattern, round(direction, 3))) % 2**32)
    systems = _pair(params, "acceleration" if direction != np.pi / 4 else "specific_force")
    n = params.num_free
    worst = {}
    for _ in range(100):
        q = rng.uniform(-0.6, 0.6, n)
        v = rng.normal(0.0, 1.0, n)
        ship = np.concatenate((rng.uniform(-0.3, 0.3, 3), rng.normal(0, 0.5, 3), rng.normal(0, 1.0, 3),
                               rng.normal(0, 2.0, 3) + (np.array([0, 0, 9.8]) if direction == np.pi / 4 else 0)))
        tau = rng.normal(0, 30.0, 12)
        results = []
        for system, ctx in systems:
            if n:
                ctx.SetContinuousState(np.concatenate((q, v)))
            system.get_input_port(0).FixValue(ctx, ship)
            system.get_input_port(1).FixValue(ctx, tau)
            results.append(system.EvalAll(ctx))
        kane, twin = results
        for name in QUANTITIES:
            a, b = np.atleast_1d(kane[name]), np.atleast_1d(twin[name])
            if a.size == 0:
                continue
            scale = max(np.abs(b).max(), 1.0)
            worst[name] = max(worst.get(name, 0.0), np.abs(a - b).max() / scale)
    for name, err in worst.items():
        assert err < 1e-8, f"{name}: relative difference {err:.2e}"
