"""How much room a standing person needs at a workstation on a moving deck (thesis section 6.3).

Section 6.3 of "Prediction of Human Postural Response in Shipboard
Environments using Multibody Dynamics and Sensory-based Control" proposes
the model as "a tool to predict how much space would be required on board
a ship for a person to perform a simple record keeping task without coming
into contact with the walls of the ship".  This module measures it, from a
simulated trial or a recorded one.

Landmarks and frames
--------------------
Positions are ``p_OX_S``: from the standing point O (the ankle, the symbol
table of `diagrams.parameters`) to a landmark X, in the ship frame S (X bow,
Y port, Z up), m.  The landmarks (`LANDMARKS`) are the head (the head
link's CoM), the shoulders (the neck joint J4, at shoulder height, where
the trunk is widest), the trunk (the trunk-and-arms link's CoM) and the
whole-body CoM.  `landmarks_from_trial` takes them from a `TrialResult`'s
joint angles by the package's forward kinematics
(`diagrams.visualization.person_kinematics`); `landmarks_from_centers_of_mass`
from motion capture (`data_io.analysis.body_com.CentersOfMass`: links 4
and 3 and the whole body, thesis section 3.3.3) about a given origin.

Envelope (`LandmarkEnvelope`): each landmark's excursion from its upright
position (the model's upright pose; a recording's mean position), its
ranges in S, the convex hull of its path on the deck and its largest
horizontal excursion.

Clearance
---------
A wall whose normal is the horizontal unit vector ``u`` is touched when a
landmark's body surface reaches it.  The body around the landmarks is a
sphere at the head and an ellipse of the trunk's cross-section at the
shoulders and trunk (`BodyExtent`, aligned with the person's frame P: the
model's yaw joints are locked), so the reach along ``u`` is::

    d(u) = max over time and landmarks of  u . p_OX(t) + e_X(u)
    e_head = r_head,   e_trunk(u) = sqrt((a u_x)^2 + (b u_y)^2)  (u in P; a, b the semi-axes)

(the CoM is a point, e = 0).  `SpaceNeeded.clearance` gives ``d`` towards
the person's front, back, left and right (a workstation faces the person),
`SpaceNeeded.ship_clearance` towards bow, stern, port and starboard;
``static_clearance`` the same for the upright pose; ``extra`` what the
motion adds.  A trial that fell has no finite clearance (the person would
have stepped or fallen): it is flagged, and its numbers cover the record up
to the fall.

`space_needed_study` runs headings x sea states at one deck point in one
batch (`diagrams.sea_trial.simulate_batch`); `SpaceNeededStudy.table`
gives the numbers, `plot_clearance` the plot per heading and sea state,
`plot_space_needed` one trial's paths, hulls and clearance box.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, Ellipse, Polygon

from data_io.errors import ParameterError
from data_io.frames import person_rotation
from diagrams.parameters import WINTER, human_like
from diagrams.sea_trial import TrialSpec, simulate_batch
from diagrams.studies.operability import DEFAULT_CONTROLLER, OperabilityCase, case_motion
from diagrams.visualization import joint_angles, person_kinematics

__all__ = [
    "LANDMARKS",
    "BodyExtent",
    "LandmarkEnvelope",
    "SpaceNeeded",
    "SpaceNeededStudy",
    "landmarks_from_centers_of_mass",
    "landmarks_from_trial",
    "plot_clearance",
    "plot_space_needed",
    "space_needed",
    "space_needed_of_trial",
    "space_needed_study",
]

#: Landmarks, in drawing order.
LANDMARKS = ("head", "shoulders", "trunk", "com")
#: Sides of the person's frame P and of the ship frame S, with their unit vectors in the frame.
PERSON_SIDES = {"front": (1.0, 0.0), "back": (-1.0, 0.0), "left": (0.0, 1.0), "right": (0.0, -1.0)}
SHIP_SIDES = {"bow": (1.0, 0.0), "stern": (-1.0, 0.0), "port": (0.0, 1.0), "starboard": (0.0, -1.0)}


@dataclass(frozen=True)
class BodyExtent:
    """The body's horizontal extent about the landmarks (module docstring), m."""

    head_radius: float = 0.10  # half an adult head length (about 0.20 m, glabella to back of the head)
    trunk_half_depth: float = WINTER.trunk_half_depth * 1.75  # fore-aft semi-axis, 0.06 H (Winter-based table)
    trunk_half_width: float = 0.5 * WINTER.shoulder_width * 1.75  # sideways semi-axis, half of 0.259 H (Winter)

    @classmethod
    def for_stature(cls, height: float, table=WINTER) -> "BodyExtent":
        """Trunk semi-axes from a stature (m) and an `AnthropometricTable`; the head radius scaled from 1.75 m."""
        return cls(head_radius=cls.head_radius * height / 1.75, trunk_half_depth=table.trunk_half_depth * height,
                   trunk_half_width=0.5 * table.shoulder_width * height)

    def reach(self, landmark: str, u_person) -> np.ndarray:
        """The extent ``e_X(u)`` (m) of landmark X along horizontal unit vectors (..., 2) in P."""
        u = np.asarray(u_person, float)
        if landmark == "head":
            return np.full(u.shape[:-1], self.head_radius)
        if landmark in ("shoulders", "trunk"):
            return np.hypot(self.trunk_half_depth * u[..., 0], self.trunk_half_width * u[..., 1])
        if landmark == "com":
            return np.zeros(u.shape[:-1])
        raise ParameterError(f"unknown landmark {landmark!r}; expected one of {LANDMARKS}", name="landmark",
                             expected=f"one of {LANDMARKS}")


@dataclass(frozen=True)
class LandmarkEnvelope:
    """One landmark's excursions from its upright position, ship frame S (m).

    Attributes:
        minimum, maximum: (3,) the excursion's smallest and largest x, y, z.
        hull: (K, 2) convex hull of its path on the deck (counter-clockwise), excursion coordinates.
        largest: largest horizontal excursion.
        rms: RMS horizontal excursion.
    """

    minimum: np.ndarray
    maximum: np.ndarray
    hull: np.ndarray
    largest: float
    rms: float


def _convex_hull(points) -> np.ndarray:
    """Counter-clockwise convex hull of points (N, 2) (Andrew's monotone chain)."""
    p = np.unique(np.asarray(points, float), axis=0)
    if len(p) < 3:
        return p

    def turns_left(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]) > 0

    def half(sequence):
        chain = []
        for q in sequence:
            while len(chain) >= 2 and not turns_left(chain[-2], chain[-1], q):
                chain.pop()
            chain.append(q)
        return chain

    lower, upper = half(p), half(p[::-1])
    return np.array(lower[:-1] + upper[:-1])


@dataclass(frozen=True)
class SpaceNeeded:
    """The space one trial needs (module docstring).

    Attributes:
        time: (N,) s.
        landmarks: name -> (N, 3) ``p_OX_S``, m.
        upright: name -> (3,) the upright ``p_OX_S``, m.
        direction: rad, the person's standing direction (frame P from S).
        envelope: name -> `LandmarkEnvelope`.
        clearance, static_clearance: side of P -> m (`PERSON_SIDES`).
        ship_clearance, static_ship_clearance: side of S -> m (`SHIP_SIDES`).
        fell: the trial ended in a fall.
    """

    time: np.ndarray = field(repr=False)
    landmarks: dict = field(repr=False)
    upright: dict = field(repr=False)
    direction: float
    envelope: dict = field(repr=False)
    clearance: dict
    static_clearance: dict
    ship_clearance: dict
    static_ship_clearance: dict
    fell: bool = False
    extent: BodyExtent = field(default=BodyExtent(), repr=False)

    @property
    def extra(self) -> dict:
        """side of P -> m the motion adds to the upright clearance."""
        return {side: self.clearance[side] - self.static_clearance[side] for side in self.clearance}

    @property
    def footprint(self) -> tuple[float, float]:
        """(depth, width), m: the box aligned with the person that the body never leaves."""
        c = self.clearance
        return c["front"] + c["back"], c["left"] + c["right"]

    def table(self) -> str:
        """Clearances (upright, needed, added) per side, and each landmark's largest excursion."""
        lines = [f"{'side':<10} {'upright m':>9} {'needed m':>9} {'added m':>8}"]
        for side in PERSON_SIDES:
            lines.append(f"{side:<10} {self.static_clearance[side]:9.3f} {self.clearance[side]:9.3f} "
                         f"{self.extra[side]:8.3f}")
        for side in SHIP_SIDES:
            lines.append(f"{side:<10} {self.static_ship_clearance[side]:9.3f} {self.ship_clearance[side]:9.3f} "
                         f"{self.ship_clearance[side] - self.static_ship_clearance[side]:8.3f}")
        lines.append("largest horizontal excursion, m: " + ", ".join(
            f"{name} {env.largest:.3f}" for name, env in self.envelope.items()))
        if self.fell:
            lines.append("the trial ended in a fall: these numbers cover the record up to it")
        return "\n".join(lines)


def landmarks_from_trial(result) -> tuple[dict, dict]:
    """``(landmarks, upright)`` of a `TrialResult`: name -> (N, 3) and (3,) ``p_OX_S`` (module docstring)."""
    params = result.params
    R_SP = person_rotation(params.direction)
    moving = person_kinematics(params, joint_angles(params, result.positions))
    still = person_kinematics(params, np.zeros((1, 12)))

    def points(k):
        return {"head": k.link_com_positions[:, 3], "shoulders": k.joint_positions[:, 3],
                "trunk": k.link_com_positions[:, 2], "com": k.com_position}

    landmarks = {name: p @ R_SP.T for name, p in points(moving).items()}
    upright = {name: (p @ R_SP.T)[0] for name, p in points(still).items()}
    return landmarks, upright


def landmarks_from_centers_of_mass(centers, origin) -> dict:
    """Landmarks of a recording (`data_io.analysis.body_com.CentersOfMass`, model axes = S) from ``origin``.

    head: link 4's CoM, trunk: link 3's, com: the whole body's; origin: (3,)
    or (frames, 3) m, the standing point (e.g. the midpoint of the ankles).
    """
    if centers.axes != "model":
        raise ParameterError(f"centres of mass must be in model axes (the ship frame), got {centers.axes!r}",
                             name="centers", expected="centres of mass in model axes (data_io.instruments.bvh."
                                                      "to_model_axes)")
    o = np.asarray(origin, float)
    return {"head": centers.link(4) - o, "trunk": centers.link(3) - o, "com": centers.whole_body - o}


def space_needed(time, landmarks: dict, *, direction: float, upright: dict | None = None,
                 extent: BodyExtent = BodyExtent(), fell: bool = False) -> SpaceNeeded:
    """The envelope and clearances of landmark paths (module docstring).

    time: (N,) s; landmarks: name (of `LANDMARKS`) -> (N, 3) ``p_OX_S``, m;
    direction: rad, the person's standing direction; upright: name -> (3,)
    (default: each path's mean, for a recording).
    """
    time = np.asarray(time, float)
    unknown = set(landmarks) - set(LANDMARKS)
    if unknown:
        raise ParameterError(f"unknown landmarks {sorted(unknown)}; expected names from {LANDMARKS}",
                             name="landmarks", expected=f"names from {LANDMARKS}")
    paths = {name: np.asarray(p, float) for name, p in landmarks.items()}
    for name, p in paths.items():
        if p.shape != (time.size, 3):
            raise ParameterError(f"landmark {name!r} has shape {p.shape}, expected ({time.size}, 3)",
                                 name=f"landmarks[{name!r}]", expected=f"shape ({time.size}, 3): one point per time")
    upright = {name: (np.asarray(upright[name], float) if upright is not None else p.mean(axis=0))
               for name, p in paths.items()}
    envelope = {}
    for name, p in paths.items():
        excursion = p - upright[name]
        horizontal = np.hypot(excursion[:, 0], excursion[:, 1])
        envelope[name] = LandmarkEnvelope(minimum=excursion.min(axis=0), maximum=excursion.max(axis=0),
                                          hull=_convex_hull(excursion[:, :2]), largest=float(horizontal.max()),
                                          rms=float(np.sqrt(np.mean(horizontal**2))))
    R_SP = person_rotation(direction)[:2, :2]

    def reach(sides, in_person: bool, positions):
        out = {}
        for side, u in sides.items():
            u = np.asarray(u, float)
            u_S, u_P = (R_SP @ u, u) if in_person else (u, R_SP.T @ u)
            out[side] = float(max(np.max(p[..., :2] @ u_S) + float(extent.reach(name, u_P))
                                  for name, p in positions.items()))
        return out

    still = {name: p[None] for name, p in upright.items()}
    return SpaceNeeded(time=time, landmarks=paths, upright=upright, direction=float(direction), envelope=envelope,
                       clearance=reach(PERSON_SIDES, True, paths),
                       static_clearance=reach(PERSON_SIDES, True, still),
                       ship_clearance=reach(SHIP_SIDES, False, paths),
                       static_ship_clearance=reach(SHIP_SIDES, False, still), fell=bool(fell), extent=extent)


def space_needed_of_trial(result, *, extent: BodyExtent = BodyExtent()) -> SpaceNeeded:
    """`space_needed` of a `TrialResult`, about its upright pose."""
    landmarks, upright = landmarks_from_trial(result)
    return space_needed(result.time, landmarks, direction=result.params.direction, upright=upright, extent=extent,
                        fell=result.fell)


@dataclass(frozen=True)
class SpaceNeededStudy:
    """Space needed over headings x sea states at one deck point (`space_needed_study`).

    headings: (H,) rad; sea_states: S tuples (Hs m, Tp s); results: (H, S) `SpaceNeeded`.
    """

    headings: np.ndarray
    sea_states: tuple
    results: np.ndarray = field(repr=False)

    def clearance(self, side: str) -> np.ndarray:
        """(H, S) m, the clearance towards one side of the person (`PERSON_SIDES`)."""
        return np.array([[r.clearance[side] for r in row] for row in self.results])

    def table(self) -> str:
        """One line per heading and sea state: clearance front, back, left, right, the footprint, falls."""
        lines = [f"{'heading':>7} {'Hs':>4} {'Tp':>4}  {'front':>6} {'back':>6} {'left':>6} {'right':>6}  "
                 f"{'depth':>6} {'width':>6}  {'head':>6}",
                 f"{'deg':>7} {'m':>4} {'s':>4}  {'m':>6} {'m':>6} {'m':>6} {'m':>6}  {'m':>6} {'m':>6}  "
                 f"{'exc. m':>6}"]
        for i, heading in enumerate(self.headings):
            for j, (hs, tp) in enumerate(self.sea_states):
                r = self.results[i, j]
                c = r.clearance
                depth, width = r.footprint
                head = r.envelope["head"].largest if "head" in r.envelope else float("nan")
                lines.append(f"{np.degrees(heading):7.0f} {hs:4g} {tp:4g}  {c['front']:6.3f} {c['back']:6.3f} "
                             f"{c['left']:6.3f} {c['right']:6.3f}  {depth:6.3f} {width:6.3f}  {head:6.3f}"
                             + ("  FELL" if r.fell else ""))
        r = self.results.flat[0]
        s = r.static_clearance
        lines.append(f"upright: front {s['front']:.3f}, back {s['back']:.3f}, left {s['left']:.3f}, "
                     f"right {s['right']:.3f} m")
        return "\n".join(lines)


def space_needed_study(headings, sea_states, *, deck_point=(0.0, 0.0, 0.0), direction: float = 0.0,
                       speed: float = 0.0, peak_enhancement: float = 3.3, duration: float = 300.0,
                       sample_rate: float = 50.0, seed: int = 0, params=None, controller=None, rao=None,
                       extent: BodyExtent = BodyExtent(), threads: int | None = None) -> SpaceNeededStudy:
    """Simulate every heading (rad) in every sea state ((Hs m, Tp s) pairs) at one deck point, in one batch.

    The person (default `diagrams.parameters.human_like`) stands at
    ``direction``; the controller defaults to
    `diagrams.studies.operability.DEFAULT_CONTROLLER`; the ship motion is
    `diagrams.studies.operability.case_motion`'s.
    """
    headings = np.asarray(headings, float).ravel()
    sea_states = tuple((float(hs), float(tp)) for hs, tp in sea_states)
    person = (params if params is not None else human_like()).with_direction(direction)
    controller = controller if controller is not None else DEFAULT_CONTROLLER
    specs = []
    for heading in headings:
        for hs, tp in sea_states:
            case = OperabilityCase(deck_point=tuple(deck_point), significant_wave_height=hs, peak_period=tp,
                                   peak_enhancement=peak_enhancement, heading=float(heading), speed=speed,
                                   direction=direction)
            motion, _ = case_motion(case, duration=duration, sample_rate=sample_rate, seed=seed, rao=rao)
            specs.append(TrialSpec(ship_motion=motion, params=person, controller=controller, duration=duration,
                                   output_rate=sample_rate))
    results = np.empty((headings.size, len(sea_states)), dtype=object)
    for k, result in enumerate(simulate_batch(specs, threads=threads)):
        results[divmod(k, len(sea_states))] = space_needed_of_trial(result, extent=extent)
    return SpaceNeededStudy(headings=headings, sea_states=sea_states, results=results)


def plot_space_needed(space: SpaceNeeded, ax=None):
    """One trial from above, ship frame about O: landmark paths and hulls, the upright body, the clearance box."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 6))
    for k, name in enumerate(space.landmarks):
        path = space.landmarks[name]
        ax.plot(path[:, 0], path[:, 1], lw=0.5, color=f"C{k}", alpha=0.6)
        hull = space.envelope[name].hull + space.upright[name][:2]
        if len(hull) >= 3:
            ax.add_patch(Polygon(hull, closed=True, fill=False, ec=f"C{k}", lw=1.2, label=f"{name} envelope"))
    up = space.upright
    angle = np.degrees(space.direction)
    if "head" in up:
        ax.add_patch(Circle(up["head"][:2], space.extent.head_radius, fill=False, ls="--", ec="0.4"))
    for name in ("shoulders", "trunk"):
        if name in up:
            ax.add_patch(Ellipse(up[name][:2], 2 * space.extent.trunk_half_depth, 2 * space.extent.trunk_half_width,
                                 angle=angle, fill=False, ls="--", ec="0.4"))
    c = space.clearance
    R = person_rotation(space.direction)[:2, :2]
    box = np.array([[c["front"], c["left"]], [-c["back"], c["left"]], [-c["back"], -c["right"]],
                    [c["front"], -c["right"]]]) @ R.T
    ax.add_patch(Polygon(box, closed=True, fill=False, ec="black", lw=1.5, label="clearance needed"))
    ax.plot(0, 0, "k+", ms=10)
    half = 1.1 * np.abs(box).max()
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal")
    ax.set_xlabel("X (bow) from the standing point, m")
    ax.set_ylabel("Y (port), m")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small")
    return ax


def plot_clearance(study: SpaceNeededStudy, axes=None):
    """Clearance towards the person's front, back, left and right against heading, one line per sea state."""
    if axes is None:
        _, axes = plt.subplots(1, 4, figsize=(13, 3.2), sharey=True)
    degrees = np.degrees(study.headings)
    static = study.results.flat[0].static_clearance
    for ax, side in zip(axes, PERSON_SIDES):
        values = study.clearance(side)
        for j, (hs, tp) in enumerate(study.sea_states):
            ax.plot(degrees, values[:, j], "-o", ms=3, color=f"C{j}", label=f"Hs {hs:g} m, Tp {tp:g} s")
            fell = np.array([r.fell for r in study.results[:, j]])
            if fell.any():
                ax.plot(degrees[fell], values[fell, j], "x", color="black", ms=8, mew=2)
        ax.axhline(static[side], color="0.5", ls="--", lw=0.8, label="upright")
        ax.set_title(side)
        ax.set_xlabel("heading (deg, 0 following)")
    axes[0].set_ylabel("clearance from the standing point, m")
    axes[-1].legend(fontsize="x-small")
    return axes
