"""The independent virtual person: written apart from the model, and physically a standing person.

The person of ``diagrams.studies.synthetic.independent`` (an eleven-body MultibodyPlant on a moving deck,
balanced by Peterka's independent-channel controller) must share nothing with what the pipeline fits, or
the sample's verdicts on it would again be the model checking itself; and it must stand as a person stands:
its weight on its soles, its centre of pressure inside them, its sway of quiet stance a few tenths of a
degree, Newton's law for the whole body on a moving deck.
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from data_io.frames import GRAVITY
from data_io.sea_state import HarmonicMotion
from data_io.synthetic.independent_body import (
    IndependentBalance,
    IndependentBody,
    IndependentPerson,
    draw_independent_person,
)

ROOT = Path(__file__).resolve().parents[1]
#: The person's physics: nothing of the model may be reached from these, directly or through other modules.
PHYSICS = ("data_io/synthetic/independent_body.py", "diagrams/studies/synthetic/independent/person.py",
           "diagrams/studies/synthetic/independent/controller.py",
           "diagrams/studies/synthetic/independent/simulation.py",
           "diagrams/studies/synthetic/independent/stepping.py")
#: Its recorder: shares the session plan and the instruments with the other families, not their persons.
RECORDER = ("diagrams/studies/synthetic/independent/recordings.py",)
#: The fitted model: the Kane kernel and plant, the sensory controller and the distribution h, the parameters
#: and the runner, Winter's table and the package's anthropometry, Table 3.2 (data_io.analysis.body_com), and
#: the other families' persons.
FORBIDDEN = ("diagrams.systems", "diagrams.parameters", "diagrams.sea_trial", "diagrams.studies.synthetic.balance",
             "diagrams.studies.synthetic.subjects", "diagrams.studies.synthetic.sea_trial", "data_io.anthropometry",
             "data_io.synthetic.subjects", "data_io.synthetic.body_motion", "data_io.synthetic.deck_reaction",
             "data_io.synthetic.motion_capture", "data_io.analysis.body_com")


def _module_path(name: str) -> Path | None:
    parts = name.split(".")
    for candidate in (ROOT.joinpath(*parts).with_suffix(".py"), ROOT.joinpath(*parts, "__init__.py")):
        if candidate.is_file():
            return candidate
    return None


def _imports(path: Path) -> set[str]:
    """The package modules named by the import statements of ``path`` (anywhere in it)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module)
            found.update(f"{node.module}.{alias.name}" for alias in node.names)
    return {name for name in found if name.split(".")[0] in ("data_io", "diagrams", "sysid")}


def _closure(path: Path) -> set[str]:
    """Every package module reached from ``path`` through import statements (package ``__init__`` files, which
    Python runs but whose names these modules do not use, left out)."""
    seen, todo = set(), [path]
    while todo:
        for name in _imports(todo.pop()):
            module = _module_path(name)
            if module is None or module.name == "__init__.py" or name in seen:
                continue
            seen.add(name)
            todo.append(module)
    return seen


def _forbidden(names: set[str]) -> list[str]:
    return sorted(n for n in names if any(n == f or n.startswith(f + ".") for f in FORBIDDEN))


@pytest.mark.parametrize("relative", PHYSICS)
def test_the_persons_physics_reaches_nothing_of_the_model(relative):
    reached = _closure(ROOT / relative)
    assert reached, "the import reader found no package import at all"
    assert _forbidden(reached) == [], f"{relative} reaches the fitted model through {_forbidden(reached)}"


@pytest.mark.parametrize("relative", RECORDER)
def test_the_persons_recorder_imports_nothing_of_the_model(relative):
    direct = _imports(ROOT / relative)
    assert _forbidden(direct) == []


def test_the_import_reader_sees_a_forbidden_import():
    """The reader would catch it: the model's own generator imports the Kane runner and Winter's bodies."""
    assert _forbidden(_closure(ROOT / "diagrams/studies/synthetic/sea_trial.py"))


# ---------------------------------------------------------------------------
# The body
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_de_levas_segments_make_a_whole_body(seed):
    """Masses sum to the body's; the CoM stands at 0.54-0.58 of stature (adults); the chain is the stature."""
    person = draw_independent_person(np.random.default_rng(seed), "x")
    body = person.body
    segments = body.segments()
    assert len(segments) == 11
    assert sum(s.mass for s in segments) == pytest.approx(body.mass, rel=1e-12)
    assert 0.54 < body.upright_com_height / body.stature < 0.58
    assert body.joint_heights["vertex"] == pytest.approx(body.stature, rel=1e-12)
    for s in segments:  # a rigid body's principal moments obey the triangle inequality
        a, b, c = s.inertia
        assert a + b >= c and b + c >= a and a + c >= b


def test_sensory_weights_must_sum_to_one():
    from data_io.errors import ParameterError

    with pytest.raises(ParameterError, match="proprioceptive_weight"):
        IndependentBalance(proprioceptive_weight=0.5, graviceptive_weight=0.6, visual_weight=0.1)


# ---------------------------------------------------------------------------
# The person standing
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def simulate():
    pytest.importorskip("pydrake")
    from diagrams.studies.synthetic.independent.simulation import simulate_person

    return simulate_person


_STILL = HarmonicMotion.per_dof(roll=([0.0], [0.5], [0.0]))
_DECK = np.array([-8.45, 1.55, 2.10])


def _hull_contains(points: np.ndarray, p: np.ndarray) -> bool:
    from scipy.spatial import ConvexHull

    hull = ConvexHull(points)
    return bool(np.all(hull.equations[:, :2] @ p + hull.equations[:, 2] <= 1e-9))


@pytest.mark.parametrize("seed, direction", [(11, 0.0), (12, 2.1)])
def test_quiet_stance_on_a_still_deck(simulate, seed, direction):
    """A drawn person on a still deck: weight on the soles (to 1 %), each centre of pressure inside its sole,
    the CoM over the feet, and quiet stance's sway: the CoM's angle 0.02-1 deg RMS (quiet stance's is a few
    tenths of a degree: Peterka 2002, Prieto et al. 1996's CoP excursions of millimetres)."""
    person = draw_independent_person(np.random.default_rng(seed), "x")
    run = simulate(person, _STILL, direction=direction, deck_point=_DECK, start=0.0, duration=8.0,
                   output_rate=50.0, rng=np.random.default_rng(seed))
    assert run.fall is None
    settled = run.time > 2.0
    total = run.foot_force["left"] + run.foot_force["right"]
    assert np.mean(total[settled, 2]) == pytest.approx(run.mass * GRAVITY, rel=0.01)
    assert np.all(np.abs(total[settled, :2]) < 0.02 * run.mass * GRAVITY)
    from diagrams.studies.synthetic.independent.person import sole_points

    sole = sole_points(person.body)[:, :2]
    for side in ("left", "right"):
        foot = run.body_names.index(f"{side}_foot")
        for k in np.flatnonzero(settled)[::10]:
            R, o = run.body_rotations[k, foot], run.body_origins[k, foot]
            local = R.T @ (run.foot_centre[side][k] - o)
            assert _hull_contains(sole, local[:2]), f"{side} CoP outside its sole at {run.time[k]} s"
    forward = np.array([np.cos(direction), np.sin(direction), 0.0])
    ankles = 0.5 * (run.body_origins[:, run.body_names.index("left_foot")]
                    + run.body_origins[:, run.body_names.index("right_foot")])
    r = run.com - ankles
    angle = np.degrees(np.arctan2(r @ forward, r[:, 2]))[settled]
    assert 0.02 < angle.std() < 1.0
    assert 0.0 < angle.mean() < 6.0  # leaning forward, as is its habit
    assert run.deck_tracking_error < 1e-5
    assert not run.xcom_outside[settled].any()


def test_newton_for_the_whole_body_on_a_moving_deck(simulate):
    """On a rolling, heaving, swaying deck the deck's total force on the person equals m (dv/dt - g), the CoM's
    inertial acceleration from its velocity over 0.25 s windows, to 1 % of the weight: the contact, not a
    formula, carries the person."""
    person = IndependentPerson("x", IndependentBody(stature=1.8, mass=80.0), IndependentBalance())
    sea = HarmonicMotion.per_dof(roll=([0.03], [0.7], [0.3]), heave=([0.4], [0.9], [1.0]),
                                 sway=([0.2], [0.6], [2.0]))
    run = simulate(person, sea, direction=0.7, deck_point=_DECK, start=5.0, duration=3.0, output_rate=1000.0,
                   ramp_duration=1.5, rng=np.random.default_rng(3))
    assert run.fall is None
    dt, n = 1e-3, 250
    g = np.array([0.0, 0.0, -GRAVITY])
    errors = []
    for a in range(750, len(run.time) - n, n):
        lhs = run.mass * (run.com_velocity_world[a + n] - run.com_velocity_world[a]) / (n * dt)
        rhs = run.contact_force_world[a + 1:a + n + 1].mean(axis=0) + run.mass * g
        errors.append(np.abs(lhs - rhs).max())
    accelerations = np.abs(np.diff(run.com_velocity_world[::n], axis=0) / (n * dt)).max()
    assert accelerations > 0.2  # the deck really moved the person
    assert max(errors) < 0.01 * run.mass * GRAVITY


def test_the_same_seed_makes_the_same_person_and_another_does_not(simulate):
    person = draw_independent_person(np.random.default_rng(5), "x")
    runs = [simulate(person, _STILL, direction=0.0, deck_point=_DECK, start=0.0, duration=1.5, output_rate=50.0,
                     rng=np.random.default_rng(seed)) for seed in (1, 1, 2)]
    np.testing.assert_array_equal(runs[0].joint_angles, runs[1].joint_angles)
    np.testing.assert_array_equal(runs[0].foot_force["left"], runs[1].foot_force["left"])
    assert np.abs(runs[0].joint_angles - runs[2].joint_angles).max() > 1e-7
    again = draw_independent_person(np.random.default_rng(5), "x")
    assert again == person


def test_a_large_sideways_sea_asks_for_a_step_and_a_fall_is_recorded(simulate):
    """A deck swinging sideways at 1.6 m/s^2 (a sixth of g, beyond the tipping ratio of a 0.3 m stance):
    Hof's extrapolated CoM leaves the base of support, a foot lifts, and the fall ends the run as a record."""
    person = IndependentPerson("x", IndependentBody(stature=1.75, mass=75.0), IndependentBalance())
    sea = HarmonicMotion.per_dof(sway=([1.6], [1.0], [0.0]))
    run = simulate(person, sea, direction=0.0, deck_point=_DECK, start=0.0, duration=8.0, output_rate=50.0,
                   ramp_duration=1.0, rng=np.random.default_rng(4))
    assert run.fall is not None and run.fall["reason"] in ("lean", "pelvis_low")
    assert run.time[-1] == pytest.approx(run.fall["time"])
    before = run.time < run.fall["time"]
    assert run.xcom_outside[before].any()
    lifted = (run.foot_force["left"][before, 2] < 1.0) | (run.foot_force["right"][before, 2] < 1.0)
    assert lifted.any()


# ---------------------------------------------------------------------------
# Stepping (the person's own rule, diagrams.studies.synthetic.independent.stepping)
# ---------------------------------------------------------------------------


#: The capture stance's cases: (seed, None for the reference body; facing, rad; push, N per kg of the body,
#: positive forward). Seeds 46 and 47 were not used in the law's development; of the six cases planned for
#: it, two fall (marked: not achieved, the README's findings on independent persons say how).
_FALLS = pytest.mark.xfail(strict=True, reason="falls on the step stance (README: the step stance's own law)")
STANCE_CASES = [(None, 0.0, 1.333), (None, 2.1, -1.067),
                pytest.param(46, 0.0, 1.333, marks=_FALLS), (46, 2.1, -1.067),
                pytest.param(47, 2.1, 1.333, marks=_FALLS), (47, 0.0, -1.067)]


@pytest.mark.parametrize("seed", [21, 22])
def test_a_person_whose_xcom_stays_inside_never_steps_and_records_as_without_the_rule(simulate, seed):
    """Quiet stance on a still deck: the rule is evaluated at every update but never fires, and every record is
    bit for bit the one made without the rule (the bundled trials that never step keep their files)."""
    from diagrams.studies.synthetic.independent.stepping import SteppingRule

    person = draw_independent_person(np.random.default_rng(seed), "x")
    runs = [simulate(person, _STILL, direction=0.4, deck_point=_DECK, start=0.0, duration=1.5, output_rate=50.0,
                     rng=np.random.default_rng(seed), stepping=rule)
            for rule in (None, SteppingRule(), SteppingRule(stance="recover"))]
    assert all(run.steps == () for run in runs)
    for run in runs[1:]:
        for name in ("joint_angles", "body_rotations", "body_origins", "com", "com_velocity", "xcom_outside",
                     "actuation", "contact_force_world"):
            np.testing.assert_array_equal(getattr(runs[0], name), getattr(run, name), err_msg=name)
        for side in ("left", "right"):
            np.testing.assert_array_equal(runs[0].foot_force[side], run.foot_force[side])


@pytest.mark.parametrize("seed, direction, force", [(None, 0.0, 100.0), (12, 1.0, 100.0), (None, 0.0, -70.0),
                                                    (11, 0.0, -80.0)])
def test_a_push_makes_the_person_lift_move_and_place_a_foot_and_close_with_the_other(simulate, seed, direction,
                                                                                    force):
    """A push on the trunk for 0.2 s, forward (100 N: 20 N s) or backward (70-80 N): Hof's XcoM leaves the soles,
    the rule fires after its dwell, and the step is in the dynamics: a foot's deck force falls to nothing during
    the swing and comes back after the landing, the foot lands along the push by a step's length and back on
    the deck, the other foot's closing step follows it, and the run's truth records both (foot, lift-off,
    landing, displacement in S). Three persons (the reference body and two drawn), facing two ways on the ship.

    Not asserted, because not achieved yet: that the person then stands (the stepping module's status)."""
    from diagrams.studies.synthetic.independent.stepping import SteppingRule

    rule = SteppingRule()
    person = (IndependentPerson("x", IndependentBody(stature=1.75, mass=75.0), IndependentBalance()) if seed is None
              else draw_independent_person(np.random.default_rng(seed), "x"))
    forward = np.array([np.cos(direction), np.sin(direction)])
    run = simulate(person, _STILL, direction=direction, deck_point=_DECK, start=0.0, duration=2.7,
                   output_rate=100.0, rng=np.random.default_rng(4), stepping=rule,
                   push=(1.0, 0.2, np.array([*(force * forward), 0.0])))
    assert len(run.steps) == 1
    step = run.steps[0]
    assert 1.0 < step["exit_time"] < step["start"] < 1.5
    assert step["start"] - step["exit_time"] == pytest.approx(rule.dwell, abs=0.011)
    assert step["end"] - step["start"] == pytest.approx(rule.swing_time, abs=0.011)
    force_z = run.foot_force[step["foot"]][:, 2]
    swing = (run.time > step["start"] + 0.1) & (run.time < step["end"] - 0.1)
    assert force_z[swing].max() < 1.0  # the foot is off the deck
    after = (run.time > step["end"]) & (run.time < step["end"] + 0.2)
    assert force_z[after].max() > 0.3 * run.mass * GRAVITY  # placed, the contact loads it again
    along = np.sign(force) * forward
    d = np.asarray(step["displacement"])
    assert 0.1 < d[:2] @ along < rule.max_length + 0.02
    assert abs(d[:2] @ np.array([-along[1], along[0]])) < 0.05
    assert abs(d[2]) < 0.01  # back on the deck
    # the closing step: the other foot follows by about as much
    assert step["closing_foot"] != step["foot"]
    assert step["closing_start"] == pytest.approx(step["end"] + rule.stand_time, abs=0.011)
    assert step["closing_end"] - step["closing_start"] == pytest.approx(rule.swing_time, abs=0.011)
    closing = np.asarray(step["closing_displacement"])
    assert abs(closing[:2] @ along - d[:2] @ along) < 0.5 * (d[:2] @ along)


def test_the_step_stances_centre_of_pressure_is_shared_between_the_feet_as_the_target_asks():
    """The step stance's CoP law (``controller.distribute_centre_of_pressure``): two soles 0.3 m apart fore-aft
    and 0.17 m across; a target between them is met to 2 mm by the feet's shares and their centres (the
    centres' offsets from their soles' middles carry a hundredth of the miss's cost), each
    centre inside its sole's reach, each share within [min_load, 1 - min_load]; a target near one foot puts
    most of the weight on it; a target beyond the soles is met at the nearest reachable point, not beyond (a foot
    carrying less than ``LOADED_SHARE`` reaching proportionally less far from its sole's middle)."""
    pytest.importorskip("pydrake")
    from diagrams.studies.synthetic.independent.controller import (
        COP_REACH,
        LOADED_SHARE,
        distribute_centre_of_pressure,
    )

    sole = np.array([[-0.05, -0.045], [-0.05, 0.045], [0.08, -0.05], [0.08, 0.05], [0.17, -0.04], [0.17, 0.04]])
    feet = {"left": (np.array([0.15, 0.085]), np.eye(2), sole), "right": (np.array([-0.15, -0.085]), np.eye(2), sole)}
    middle = 0.5 * (sole.min(axis=0) + sole.max(axis=0))
    half = COP_REACH * 0.5 * (sole.max(axis=0) - sole.min(axis=0))
    for target in (np.array([0.06, 0.0]), np.array([0.0, 0.03]), np.array([0.2, 0.07])):
        shares, cops = distribute_centre_of_pressure(target, feet, 0.1)
        combined = shares["left"] * cops["left"] + shares["right"] * cops["right"]
        assert np.linalg.norm(combined - target) < 2e-3, target
        assert shares["left"] + shares["right"] == pytest.approx(1.0)
        for side in ("left", "right"):
            assert 0.1 - 1e-12 <= shares[side] <= 0.9 + 1e-12
            local = cops[side] - feet[side][0] - middle
            assert np.all(np.abs(local) <= half + 1e-9), side
    shares, _ = distribute_centre_of_pressure(np.array([0.2, 0.07]), feet, 0.1)
    assert shares["left"] > 0.8
    far = np.array([0.8, 0.0])
    shares, cops = distribute_centre_of_pressure(far, feet, 0.1)
    combined = shares["left"] * cops["left"] + shares["right"] * cops["right"]
    assert shares["left"] == pytest.approx(0.9)
    # both centres at their toes' reach, the lightly loaded foot's reach scaled by its load
    assert combined[0] == pytest.approx(0.9 * (0.15 + middle[0] + half[0])
                                        + 0.1 * (-0.15 + middle[0] + half[0] * 0.1 / LOADED_SHARE), abs=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("seed, direction, force", STANCE_CASES)
def test_after_a_step_the_capture_stance_stands(simulate, seed, direction, force):
    """``SteppingRule(stance="capture")``: a push on the trunk for 0.2 s, forward (1.33 N/kg: 20 N s on 75 kg)
    or backward (1.07 N/kg), makes the person step, and at the end of the 10 s trial it stands on its step
    stance: no fall recorded, each foot carrying at least 10 % of the weight at every sample of the last
    second, and the CoM's angle to the deck normal from the ankles' midpoint within quiet stance's band over
    the last 2 s: below 6 deg (the habitual lean and the step stance's), its pitch and roll each varying by
    less than 1 deg (quiet stance's sway: a few tenths of a degree). Three persons (the reference body and
    two drawn), forward and backward, facing two ways on the ship; not every case stands (``STANCE_CASES``).
    """
    from diagrams.studies.synthetic.independent.stepping import SteppingRule

    person = (IndependentPerson("x", IndependentBody(stature=1.75, mass=75.0), IndependentBalance()) if seed is None
              else draw_independent_person(np.random.default_rng(seed), "x"))
    forward = np.array([np.cos(direction), np.sin(direction), 0.0])
    left = np.array([-forward[1], forward[0], 0.0])
    run = simulate(person, _STILL, direction=direction, deck_point=_DECK, start=0.0, duration=10.0,
                   output_rate=100.0, rng=np.random.default_rng(4), stepping=SteppingRule(stance="capture"),
                   push=(1.0, 0.2, force * person.body.mass * forward))
    assert run.fall is None
    assert len(run.steps) >= 1 and run.steps[0]["end"] is not None
    assert np.asarray(run.steps[0]["displacement"])[:2] @ (np.sign(force) * forward[:2]) > 0.1  # along the push
    last = run.time > run.time[-1] - 1.0
    for side in ("left", "right"):
        assert run.foot_force[side][last, 2].min() > 0.1 * run.mass * GRAVITY, side
    settled = run.time > run.time[-1] - 2.0
    r = run.com - 0.5 * (run.body_origins[:, run.body_names.index("left_foot")]
                         + run.body_origins[:, run.body_names.index("right_foot")])
    lean = np.degrees(np.arccos(r[:, 2] / np.linalg.norm(r, axis=1)))[settled]
    pitch = np.degrees(np.arctan2(r @ forward, r[:, 2]))[settled]
    roll = np.degrees(np.arctan2(-(r @ left), r[:, 2]))[settled]
    assert lean.max() < 6.0
    assert np.ptp(pitch) < 1.0 and np.ptp(roll) < 1.0


@pytest.mark.slow
def test_the_recover_stance_steps_on_a_moving_deck_and_stands(simulate):
    """``SteppingRule(stance="recover", closing="beside")`` on a moving deck (not a push): a person drawn as the
    study draws its independent subjects (``plan_session`` of the sample's recipe with seed 102, subject 3:
    1.68 m, 63 kg),
    its own sea with a significant wave height of 1.0 m (above the sample's 0.5-0.9 m), facing 0.79 rad, the
    trial's clock from its warm-up: the XcoM leaves its soles, it steps once (a foot's contact force falls to
    nothing and comes back), and 15 s after the step it stands: no fall recorded, each foot carrying at least
    10 % of the weight over the last second, the CoM within 6 deg of the deck's normal over the ankles'
    midpoint (a fall is 20 deg). Without the rule the same person falls in this sea (asserted too), so the
    step is the recovery. A case of the law's development (most moving-deck cases still fall, and with the
    study's ``closing="return"`` this one falls 4.7 s after its step: the README's findings on independent
    persons)."""
    import dataclasses

    from data_io.synthetic.recipe import plan_session, stream_rng
    from data_io.synthetic.sample import SAMPLE_RECIPE
    from diagrams.studies.synthetic.independent import recordings
    from diagrams.studies.synthetic.independent.stepping import SteppingRule

    recipe = dataclasses.replace(SAMPLE_RECIPE, seed=102)
    plan = plan_session(recipe, 3)
    trial = plan.trials[1]
    sea = dataclasses.replace(plan.sea, significant_wave_height=1.0)
    stand = plan.stand_point(trial.direction)
    first = trial.start - recordings.WARM_UP
    runs = {}
    for name, rule in (("recover", SteppingRule(stance="recover", closing="beside")), ("none", None)):
        runs[name] = simulate(plan.subject, sea.harmonics(), direction=trial.direction,
                              deck_point=np.array([stand[0], stand[1], recipe.layout.deck_height]), start=first,
                              duration=40.0, output_rate=100.0, ramp_duration=recordings.RAMP,
                              rng=stream_rng(recipe.seed, 3, trial.index, "simulation"), stepping=rule)
    assert runs["none"].fall is not None
    run = runs["recover"]
    assert run.fall is None
    assert len(run.steps) == 1 and run.steps[0]["end"] is not None
    step = run.steps[0]
    assert step["start"] < run.time[-1] - 15.0
    force_z = run.foot_force[step["foot"]][:, 2]
    assert force_z[(run.time > step["start"] + 0.1) & (run.time < step["end"] - 0.05)].max() < 1.0
    last = run.time > run.time[-1] - 1.0
    for side in ("left", "right"):
        assert run.foot_force[side][last, 2].min() > 0.1 * run.mass * GRAVITY, side
    r = run.com - 0.5 * (run.body_origins[:, run.body_names.index("left_foot")]
                         + run.body_origins[:, run.body_names.index("right_foot")])
    lean = np.degrees(np.arccos(r[:, 2] / np.linalg.norm(r, axis=1)))
    assert lean[last].max() < 6.0


def test_the_gravito_inertial_xcom_lies_where_the_tilted_vertical_through_the_com_meets_the_deck():
    """``extrapolated_com(..., up_W)`` (the "recover" stance's XcoM on a moving deck): a person at rest on a level
    deck, the gravito-inertial vertical tilted by 5 deg towards the deck's +Y (a lateral acceleration of
    g tan 5 deg towards -Y, or the deck rolled): the XcoM moves from the CoM's place by -l tan(5 deg) along Y, l the
    CoM's height above the ankles (7-10 cm for an adult; the CoP that holds the CoM still is there), to 1e-9 m,
    and not along X; with the deck's normal as the vertical it is the CoM's place (the body at rest)."""
    pytest.importorskip("pydrake")
    from pydrake.systems.framework import DiagramBuilder

    from diagrams.studies.synthetic.independent.person import add_person_on_deck, place_person
    from diagrams.studies.synthetic.independent.stepping import extrapolated_com

    person = draw_independent_person(np.random.default_rng(5), "x")
    model = add_person_on_deck(DiagramBuilder(), person.body, person.balance)
    context = model.plant.CreateDefaultContext()
    X_WD = model.plant.EvalBodyPoseInWorld(context, model.deck_body)
    place_person(model, context, X_WD, 0.3)
    V_WD = model.plant.EvalBodySpatialVelocityInWorld(context, model.deck_body)
    tilt = np.radians(5.0)
    level, com, _ = extrapolated_com(model, context, X_WD, V_WD)
    tilted, _, _ = extrapolated_com(model, context, X_WD, V_WD, np.array([0.0, np.sin(tilt), np.cos(tilt)]))
    l = com[2] - person.body.ankle_height
    np.testing.assert_allclose(level, com[:2], atol=1e-9)
    np.testing.assert_allclose(tilted - level, [0.0, -l * np.tan(tilt)], atol=1e-9)
    assert 0.07 < l * np.tan(tilt) < 0.1


def test_a_stepping_rule_or_a_push_out_of_range_is_refused():
    pytest.importorskip("pydrake")
    from data_io.errors import ParameterError
    from diagrams.studies.synthetic.independent.simulation import simulate_person
    from diagrams.studies.synthetic.independent.stepping import SteppingRule

    with pytest.raises(ParameterError, match="swing_time"):
        SteppingRule(swing_time=5.0)
    with pytest.raises(ParameterError, match="max_length"):
        SteppingRule(min_length=0.4, max_length=0.3)
    with pytest.raises(ParameterError, match="stance"):
        SteppingRule(stance="walk")
    with pytest.raises(ParameterError, match="brace_margin"):
        SteppingRule(stance="recover", brace_margin=-0.01)
    person = IndependentPerson("x", IndependentBody(stature=1.75, mass=75.0), IndependentBalance())
    with pytest.raises(ParameterError, match="push"):
        simulate_person(person, _STILL, direction=0.0, deck_point=_DECK, start=0.0, duration=0.1,
                        rng=np.random.default_rng(0), push=(0.0, 0.1, [np.nan, 0.0, 0.0]))


def test_a_study_lets_its_independent_persons_step_only_when_its_recipe_says_so(monkeypatch):
    """``StudyRecipe.independent_stepping``: the generator passes the person's own stepping rule (the recovery
    that returns the stepped foot to its place) to the simulation when the recipe asks for it and none otherwise (the sample's persons, whose recipe does not, keep their
    files); anything but True or False is refused, naming the field."""
    pytest.importorskip("pydrake")
    import dataclasses

    from data_io.errors import ParameterError
    from data_io.synthetic.recipe import StudyRecipe, plan_session
    from data_io.synthetic.sample import SAMPLE_RECIPE
    from diagrams.studies.synthetic.independent import recordings
    from diagrams.studies.synthetic.independent.stepping import SteppingRule

    with pytest.raises(ParameterError, match="independent_stepping"):
        StudyRecipe(independent_stepping="yes")
    assert SAMPLE_RECIPE.independent_stepping is False

    class Stop(Exception):
        pass

    passed = []

    def simulate(*args, stepping=None, **kwargs):
        passed.append(stepping)
        raise Stop

    monkeypatch.setattr(recordings, "simulate_person", simulate)
    for flag in (False, True):
        plan = plan_session(dataclasses.replace(SAMPLE_RECIPE, independent_stepping=flag), 3)
        with pytest.raises(Stop):
            recordings.generate_independent_trial(plan, plan.trials[0])
    assert passed[0] is None and passed[1] == SteppingRule(stance="recover", closing="return")
