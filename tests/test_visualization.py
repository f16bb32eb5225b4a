"""The Meshcat scene of a trial: its kinematics, its animation, the live visualizer, and a real browser.

The browser tests start Meshcat on localhost, publish a short animation and load
the live page and the exported standalone HTML in headless Chromium (Selenium
with the Debian packages ``chromium`` and ``chromium-driver``), then check from
screenshots at two animation times that the person drew and moved.  Where no
Chromium can be had they are skipped with the reason; under CI (``CI`` set),
where ``.ci/run`` installs Chromium, a missing browser fails instead.
"""

import base64
import importlib.util
import io
import os
import re
import shutil
import time

import numpy as np
import pytest
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from data_io.frames import GRAVITY
from data_io.instruments.bvh import METRE, read_bvh
from data_io.kinematics import bryant_rotation
from data_io.recordings import recording_path
from data_io.sea_state import HarmonicMotion
from data_io.ship_motion import load_sample_ship_motion
from diagrams import parameters as P
from diagrams.sea_trial import MakeSeaTrialDiagram, simulate_trial
from diagrams.systems.controllers import SensoryControllerParameters
from diagrams.systems.multibody_twin import MakeMultibodyTwinPlant
from diagrams.visualization import (ROOT, AddPersonVisualizer, centre_of_force, export_trial_html,
                                    joint_angles, person_kinematics, publish_trial, specific_force_person_frame)

G = GRAVITY


@pytest.fixture(scope="module")
def rolling_trial():
    """Two seconds on a deck rolling +-0.25 rad with a 4 s period: roll +0.25 at t = 0, -0.25 at t = 2 s."""
    amplitude = np.zeros((6, 1))
    amplitude[0, 0], amplitude[1, 0] = 0.25, 0.05
    motion = HarmonicMotion(amplitude=amplitude, frequency=np.array([2 * np.pi / 4.0]), phase=np.zeros((6, 1)))
    return simulate_trial(motion, P.human_like(direction=0.3),
                          SensoryControllerParameters(error_reference="acceleration_vector"), duration=2.0,
                          output_rate=50.0)


@pytest.fixture(scope="module")
def clip():
    return read_bvh(recording_path("cmu131", "scaled_131_01.bvh"), length_unit=METRE)


class RecordingMeshcat:
    """Stands in for a Meshcat: keeps what it is told (objects, live transforms, animation frames)."""

    def __init__(self):
        self.objects, self.live, self.frames = {}, {}, {}
        self.frames_per_second, self.autoplay, self.published = None, None, False

    def SetObject(self, path, shape, rgba=None):
        self.objects[path] = shape

    def SetLine(self, path, vertices, line_width=1.0, rgba=None):
        self.objects[path] = vertices

    def SetTransform(self, path, X, time_in_recording=None):
        self.live.setdefault(path, []).append((time_in_recording, X))

    def Delete(self, path=""):
        self.objects = {p: o for p, o in self.objects.items() if not p.startswith(path)}

    def SetCameraPose(self, camera_in_world, target_in_world):
        pass

    def DeleteRecording(self):
        self.frames = {}

    def StartRecording(self, frames_per_second=64.0, set_visualizations_while_recording=True):
        self.frames_per_second = frames_per_second

    def StopRecording(self):
        pass

    def PublishRecording(self):
        self.published = True

    def get_mutable_recording(self):
        return _RecordedAnimation(self)


class _RecordedAnimation:
    """The MeshcatAnimation part of `RecordingMeshcat`."""

    def __init__(self, owner):
        self.owner = owner

    def SetTransform(self, frame, path, X):
        self.owner.frames[frame, path] = X

    def set_autoplay(self, value):
        self.owner.autoplay = value


# ---- the package's kinematics of the drawing

def test_person_kinematics_are_the_multibody_twins_body_poses():
    """Link frames and joint points vs Drake's MultibodyPlant of the same parameters (ship level, at W's origin)."""
    params = P.human_like(free=P.ALL_FREE, direction=0.7)
    plant, indices = MakeMultibodyTwinPlant(params)
    context = plant.CreateDefaultContext()
    theta = np.random.default_rng(5).uniform(-0.6, 0.6, (8, 12))
    kinematics = person_kinematics(params, theta)
    R_SP = bryant_rotation(np.array([0.0, 0.0, params.direction]))
    for i in range(len(theta)):
        q = plant.GetPositions(context)
        q[indices.ship_q] = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        q[indices.dof_q] = theta[i]
        plant.SetPositions(context, q)
        for k, body in enumerate(indices.link_bodies):
            X_WL = plant.EvalBodyPoseInWorld(context, plant.get_body(body))
            np.testing.assert_allclose(R_SP @ kinematics.link_rotations[i, k], X_WL.rotation().matrix(), atol=1e-14)
            np.testing.assert_allclose(R_SP @ kinematics.joint_positions[i, k], X_WL.translation(), atol=1e-14)
        p_WG = plant.CalcCenterOfMassPositionInWorld(context)
        np.testing.assert_allclose(R_SP @ kinematics.com_position[i], p_WG, atol=1e-14)


def test_drawn_com_is_the_plants_com_position(rolling_trial):
    r = rolling_trial
    kinematics = person_kinematics(r.params, joint_angles(r.params, r.positions))
    np.testing.assert_allclose(kinematics.com_position, r.com_position, rtol=0, atol=1e-13)
    # the top of the head is a full stature above the ankle when upright
    upright = person_kinematics(r.params, np.zeros((1, 12)))
    assert upright.joint_positions[0, 4, 2] == pytest.approx(sum(l.joint_to_joint[2] for l in r.params.links))


def test_centre_of_force_is_where_the_reaction_acts():
    """A force F through the deck point c, plus a free moment about the deck normal: c comes back."""
    rng = np.random.default_rng(2)
    c = np.column_stack([rng.uniform(-0.1, 0.2, 5), rng.uniform(-0.1, 0.1, 5), np.zeros(5)])
    F = np.column_stack([rng.normal(size=(5, 2)) * 30.0, rng.uniform(500.0, 900.0, 5)])
    M = np.cross(c, F) + np.column_stack([np.zeros((5, 2)), rng.normal(size=5)])
    np.testing.assert_allclose(centre_of_force(F, M), c, atol=1e-15)
    assert np.all(np.isnan(centre_of_force([[0.0, 0.0, -1.0]], [[1.0, 2.0, 3.0]])[0, :2]))


def test_acceleration_arrow_gives_the_trials_acceleration_angles(rolling_trial):
    """The arrow's direction, the specific force in P, has the angles of eqs. 5.15-5.16 that the trial logged."""
    r = rolling_trial
    f = specific_force_person_frame(r.params, r.ship_motion, r.translational_input)
    np.testing.assert_allclose(-np.arctan(f[:, 1] / f[:, 2]), r.acceleration_angles[:, 0], atol=1e-13)
    np.testing.assert_allclose(np.arctan(f[:, 0] / f[:, 2]), r.acceleration_angles[:, 1], atol=1e-13)
    level = specific_force_person_frame(r.params, np.zeros((1, 12)))
    np.testing.assert_allclose(level, [[0.0, 0.0, G]], atol=1e-15)
    # the same vector whether the input carries a_O or the accelerometer's reading
    ship = r.ship_motion.copy()
    ship[:, 9:12] = f @ bryant_rotation(np.array([0.0, 0.0, r.params.direction])).T
    np.testing.assert_allclose(specific_force_person_frame(r.params, ship, "specific_force"), f, atol=1e-12)


# ---- the animation and the live visualizer

def test_animation_frames_are_the_trials_samples(rolling_trial, clip):
    """50 Hz samples at no more than 30 frames/s: every 2nd sample, 25 frames/s, each pose the sample's."""
    r = rolling_trial
    meshcat = RecordingMeshcat()
    publish_trial(r, meshcat, bvh=clip, autoplay=False)
    assert meshcat.frames_per_second == pytest.approx(25.0) and meshcat.published and meshcat.autoplay is False
    frames = sorted({f for f, _ in meshcat.frames})
    assert frames == list(range(0, (r.time.size + 1) // 2))
    kinematics = person_kinematics(r.params, joint_angles(r.params, r.positions))
    for frame in (0, 10, frames[-1]):
        i = 2 * frame
        X = meshcat.frames[frame, f"{ROOT}/ship/person/trunk"]
        np.testing.assert_allclose(X.rotation().matrix(), kinematics.link_rotations[i, 2], atol=1e-15)
        np.testing.assert_allclose(X.translation(), kinematics.joint_positions[i, 2], atol=1e-15)
        X_WS = meshcat.frames[frame, f"{ROOT}/ship"]
        np.testing.assert_allclose(X_WS.rotation().matrix(), bryant_rotation(r.ship_motion[i, 0:3]), atol=1e-15)
    for name in ("shank", "thigh", "trunk", "head"):
        assert f"{ROOT}/ship/person/{name}/capsule" in meshcat.objects
    # the recorded skeleton stands on the deck beside the model
    heights = [meshcat.frames[f, p].translation()[2] for f, p in meshcat.frames if "/bvh/joints/" in p]
    assert min(heights) >= -1e-12 and max(heights) > 1.0


def test_live_visualizer_draws_the_simulated_state():
    """In a sea-trial diagram, each publish draws the state the simulator is at (logged at the same times)."""
    params = P.human_like(direction=0.5)
    meshcat = RecordingMeshcat()
    period = 1.0 / 30.0
    builder = DiagramBuilder()
    trial = builder.AddNamedSystem("trial", MakeSeaTrialDiagram(params, load_sample_ship_motion(),
                                                                SensoryControllerParameters()))
    AddPersonVisualizer(builder, trial, meshcat, params, publish_period=period)
    logger = LogVectorOutput(trial.GetOutputPort("state"), builder, period)
    ship_logger = LogVectorOutput(trial.GetOutputPort("ship_motion"), builder, period)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.5)
    log = logger.FindLog(simulator.get_context())
    ships = ship_logger.FindLog(simulator.get_context()).data().T
    times, states = log.sample_times(), log.data().T
    drawn = dict(meshcat.live[f"{ROOT}/ship/person/head"])
    drawn_ship = dict(meshcat.live[f"{ROOT}/ship"])
    kinematics = person_kinematics(params, joint_angles(params, states[:, :params.num_free]))
    assert len(times) >= 15
    for i, t in enumerate(times):
        np.testing.assert_allclose(drawn[t].translation(), kinematics.joint_positions[i, 3], atol=1e-15)
        np.testing.assert_allclose(drawn_ship[t].rotation().matrix(), bryant_rotation(ships[i, 0:3]), atol=1e-15)
    assert np.ptp(kinematics.joint_positions[:, 3, 0]) > 1e-4  # the person moved while drawn
    assert f"{ROOT}/ship/centre_of_force" in meshcat.live  # the plant's reaction reached the drawing


def test_live_visualizer_converts_to_autodiff_and_draws_the_same():
    params = P.human_like(direction=0.5)
    meshcat = RecordingMeshcat()
    builder = DiagramBuilder()
    trial = builder.AddNamedSystem("trial", MakeSeaTrialDiagram(params, load_sample_ship_motion(),
                                                                SensoryControllerParameters()))
    AddPersonVisualizer(builder, trial, meshcat, params)
    diagram = builder.Build()
    x = np.random.default_rng(4).uniform(-0.1, 0.1, 2 * params.num_free)
    for system in (diagram, diagram.ToAutoDiffXd()):
        context = system.CreateDefaultContext()
        context.SetTime(1.5)
        context.SetContinuousState(x)
        system.ForcedPublish(context)
    (t_float, X_float), (t_autodiff, X_autodiff) = meshcat.live[f"{ROOT}/ship/person/head"]
    assert t_float == t_autodiff == 1.5
    np.testing.assert_allclose(X_autodiff.GetAsMatrix4(), X_float.GetAsMatrix4(), atol=1e-15)


def test_exported_html_is_standalone_and_carries_the_animation(rolling_trial, tmp_path):
    path = export_trial_html(rolling_trial, tmp_path / "trial.html")
    html = path.read_text()
    assert "CONNECTION BLOCK" not in html and 'src="meshcat.js"' not in html  # no server; the viewer inlined
    commands = [base64.b64decode(c) for c in re.findall(r'fetch\("data:application/octet-binary;base64,([^"]+)"', html)]
    assert sum(b"set_animation" in c for c in commands) == 1  # the scene's commands and one animation
    assert any(f"{ROOT}/ship/person/trunk".encode() in c for c in commands)


# ---- a real browser

def _browser_or_skip():
    """(chromium, chromedriver) paths and the selenium module, or a skip (a failure under CI) saying why."""
    missing = []
    browser = next((p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None)
    driver = shutil.which("chromedriver")
    if browser is None:
        missing.append("no Chromium browser (Debian package 'chromium')")
    if driver is None:
        missing.append("no chromedriver (Debian package 'chromium-driver')")
    if importlib.util.find_spec("selenium") is None:
        missing.append("no selenium (pip package 'selenium')")
    if missing:
        reason = "headless Chromium cannot be had: " + "; ".join(missing)
        if os.environ.get("CI"):
            pytest.fail(reason + " (CI must install them: see .ci/run)")
        pytest.skip(reason)
    return browser, driver


@pytest.fixture(scope="module")
def live_meshcat():
    """One Meshcat server on localhost for the browser tests (it outlives the browser: a server that a
    browser's HTTP connections still hold takes seconds to close)."""
    return Meshcat()


@pytest.fixture(scope="module")
def browser(live_meshcat):
    chromium, chromedriver = _browser_or_skip()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for argument in ("--headless=new", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
                     "--disable-dev-shm-usage", "--window-size=900,700"):
        options.add_argument(argument)
    driver = webdriver.Chrome(options=options, service=Service(chromedriver))
    yield driver
    driver.quit()


def _screenshots_at(driver, url, times, *, timeout=300.0):
    """Load the page, wait for its animation, and take a screenshot (RGB array) at each animation time.

    ``timeout`` is a watchdog (s) for a page that never animates, generous enough for a loaded machine."""
    from PIL import Image

    driver.get(url)
    deadline = time.monotonic() + timeout
    duration = None
    while time.monotonic() < deadline:
        duration = driver.execute_script(
            "return (typeof viewer !== 'undefined' && viewer.animator) ? viewer.animator.duration : 0;")
        if duration:
            break
        time.sleep(0.1)
    assert duration, f"no animation arrived in {url} within {timeout} s"
    shots = []
    for t in times:
        driver.execute_async_script(
            "const done = arguments[arguments.length - 1], a = viewer.animator;"
            "a.play(); a.pause(); a.seek(arguments[0]); viewer.render();"
            "requestAnimationFrame(() => requestAnimationFrame(done));", float(t))
        shots.append(np.asarray(Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("RGB"), int))
    return duration, shots


def _person_pixels(image):
    """Pixels of the links' orange (`SceneStyle.person`), under any shading: red over green over blue."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return (r > 120) & (r - g > 50) & (g - b > 25)


def _skeleton_pixels(image):
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return (b > 120) & (b - r > 60) & (b - g > 30)


def _check_drew_and_moved(shots):
    masks = [_person_pixels(s) for s in shots]
    counts = [int(m.sum()) for m in masks]
    assert min(counts) > 1000, f"the person drew too few pixels: {counts}"
    centres = [np.array(np.nonzero(m)).mean(axis=1) for m in masks]
    moved = float(np.linalg.norm(centres[1] - centres[0]))
    overlap = (masks[0] & masks[1]).sum() / (masks[0] | masks[1]).sum()
    assert moved > 15.0 and overlap < 0.8, f"the person did not move: {moved:.1f} px, overlap {overlap:.2f}"
    assert min(int(_skeleton_pixels(s).sum()) for s in shots) > 100, "the BVH skeleton did not draw"
    return masks


@pytest.mark.slow
def test_browser_shows_the_person_move_on_the_live_page(browser, live_meshcat, rolling_trial, clip):
    publish_trial(rolling_trial, live_meshcat, bvh=clip, autoplay=False)
    duration, shots = _screenshots_at(browser, live_meshcat.web_url(), (0.0, 2.0))
    assert duration == pytest.approx(2.0, abs=0.05)
    _check_drew_and_moved(shots)


@pytest.mark.slow
def test_browser_shows_the_person_move_in_the_exported_html(browser, live_meshcat, rolling_trial, clip, tmp_path):
    """The standalone file, by file:// with no server running, draws what the live page draws."""
    path = export_trial_html(rolling_trial, tmp_path / "trial.html", bvh=clip, autoplay=False)
    duration, shots = _screenshots_at(browser, path.as_uri(), (0.0, 2.0))
    assert duration == pytest.approx(2.0, abs=0.05)
    masks = _check_drew_and_moved(shots)
    publish_trial(rolling_trial, live_meshcat, bvh=clip, autoplay=False)
    _, live = _screenshots_at(browser, live_meshcat.web_url(), (2.0,))
    live_mask = _person_pixels(live[0])
    assert (masks[1] & live_mask).sum() / (masks[1] | live_mask).sum() > 0.95
