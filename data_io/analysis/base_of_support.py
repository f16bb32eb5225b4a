"""Base of support, centre of force and CoM in the ship frame at each instant (thesis 3.5).

Frames
------
- Ship frame S: X bow, Y port, Z up (deck normal); the deck is the plane
  ``z = deck_height``. Results are deck coordinates ``(x, y)`` in S, m.
- Foot frame F of each foot (:mod:`data_io.analysis.insole_footprint`): origin at the ankle,
  x_F to the toe, y_F to the person's left.

Steps (section 3.5, for the outline points and the force centres alike)
------------------------------------------------------------------------
1. Insole coordinates are taken about the ankle, x_F towards the toe
   (:func:`data_io.analysis.insole_footprint.sensel_centres`,
   :func:`data_io.analysis.insole_footprint.insole_outline`).
2. They are rotated by the foot's heading, the direction of the horizontal
   ankle-to-toe vector from motion capture (:func:`foot_heading`), and
3. translated to the ankle's deck position (:func:`foot_to_ship`).
4. The outer outlines of the two insoles are joined front and back by
   straight connectors of equally spaced points (``connector_spacing``, the
   same whatever the subject's orientation), giving one closed polygon,
   counter-clockwise seen from above.
5. The overall centre of force is the force-weighted mean of the two feet's
   centres of force.

The CoM is projected on the deck along the deck normal (default), or along
gravity when the ship's angles are given.

:func:`human_ship_moment` gives the moment about the CoM that the deck's
normal reaction produces, acting at the centre of force: the experimental
human-ship moment of chapter 5 ("the reaction force from the insoles
multiplied by the distance between the centre of force and centre of mass",
Appendix C), which section 5.4.2 correlates with the acceleration angles.
"""

from __future__ import annotations

from dataclasses import dataclass

import matplotlib.pyplot as plt
import numpy as np

from data_io.analysis.insole_footprint import InsoleOutline
from data_io.analysis.insole_force_centre import ForceCentre
from data_io.checks import DECK_POINT_LIMIT, FORCE_LIMIT, check_count, check_parameter
from data_io.errors import DataFormatError, ParameterError
from data_io.frames import person_rotation, rotation_about_z
from data_io.ship_motion import rotation_ship_to_inertial

__all__ = [
    "CONNECTOR_SPACING",
    "BaseOfSupport",
    "HumanShipMoment",
    "base_of_support",
    "foot_heading",
    "foot_to_ship",
    "human_ship_moment",
    "plot_base_of_support",
    "plot_base_of_support_timelapse",
    "polygon_centroid",
]

CONNECTOR_SPACING = 0.01  # m, spacing of the points joining the two insole outlines (step 4)
CONNECTOR_SPACING_RANGE = (1e-4, 1.0)
"""m, ``connector_spacing``: from a fiftieth of a sensel pitch to beyond a stance's width; the
outline's points (all instants) are bounded by :data:`data_io.checks.MAX_SAMPLES` too."""


def foot_heading(ankle: np.ndarray, toe: np.ndarray) -> np.ndarray:
    """(N,) rad: direction of the horizontal ankle-to-toe vector in S, from +X towards +Y."""
    ankle = np.asarray(ankle, dtype=float)
    toe = np.asarray(toe, dtype=float)
    if ankle.shape != toe.shape or ankle.ndim < 1 or ankle.shape[-1] not in (2, 3):
        raise DataFormatError(f"ankle {ankle.shape} and toe {toe.shape} differ", field="toe",
                              expected="two (N, 3) or (N, 2) arrays of the same instants")
    _check_finite("ankle", ankle)
    _check_finite("toe", toe)
    d = toe[..., :2] - ankle[..., :2]
    length = np.hypot(d[..., 0], d[..., 1])
    if np.any(length < 1e-6):
        k = int(np.argmax(length < 1e-6))
        raise DataFormatError("toe and ankle coincide in plan view: no foot direction", frame=k,
                              field="toe", expected="a toe ahead of the ankle")
    return np.arctan2(d[..., 1], d[..., 0])


def foot_to_ship(points: np.ndarray, ankle: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Foot-frame points to deck coordinates in S (steps 2-3): ``p_S = ankle_xy + R(heading) p_F``.

    Args:
        points: (P, 2) or (N, P, 2) in the foot frame, m.
        ankle: (N, 3) or (N, 2) ankle positions in S, m.
        heading: (N,) rad, :func:`foot_heading`.

    Returns:
        (N, P, 2) m.
    """
    points = np.asarray(points, dtype=float)
    ankle = np.asarray(ankle, dtype=float)
    heading = np.asarray(heading, dtype=float)
    n = ankle.shape[0] if ankle.ndim == 2 else -1
    if ankle.ndim != 2 or ankle.shape[1] not in (2, 3) or heading.shape != (n,) or points.shape[-1:] != (2,) \
            or points.ndim not in (2, 3) or (points.ndim == 3 and points.shape[0] != n):
        raise DataFormatError(f"points {points.shape}, ankle {ankle.shape} and heading {heading.shape} do not match",
                              field="points", expected="(P, 2) or (N, P, 2) points, (N, 3) ankles, (N,) headings")
    ankle = ankle[:, :2]
    R_SF = rotation_about_z(heading)[:, :2, :2]  # the foot frame F in S, (N, 2, 2)
    if points.ndim == 2:
        points = np.broadcast_to(points, (ankle.shape[0],) + points.shape)
    return np.einsum("nij,npj->npi", R_SF, points) + ankle[:, None, :]


def polygon_centroid(polygon: np.ndarray) -> np.ndarray:
    """Area centroid of closed polygons (..., P, 2) (shoelace formula), m; the BoS centre.

    Raises:
        ParameterError: fewer than 3 points, a coordinate that is not finite, or a polygon without area
            (its points on one line), whose centroid is 0 / 0: named by its index, not returned as NaN.
    """
    polygon = np.asarray(polygon, dtype=float)
    if polygon.ndim < 2 or polygon.shape[-1] != 2 or polygon.shape[-2] < 3:
        raise ParameterError(f"shape {polygon.shape}", name="polygon",
                             expected="(..., P, 2) points of polygons with P >= 3")
    x, y = polygon[..., 0], polygon[..., 1]
    xn, yn = np.roll(x, -1, axis=-1), np.roll(y, -1, axis=-1)
    cross = x * yn - xn * y
    area = 0.5 * cross.sum(axis=-1)
    extent = np.ptp(polygon, axis=-2).max(axis=-1)
    degenerate = ~(np.abs(area) > 1e-12 * extent**2)  # NaN and infinite coordinates too
    if np.any(degenerate):
        index = tuple(int(k) for k in np.argwhere(np.atleast_1d(degenerate))[0]) if polygon.ndim > 2 else ()
        what = "has a coordinate that is not finite" if not np.isfinite(polygon[index]).all() else "has no area"
        raise ParameterError(f"polygon{list(index) if index else ''} {what}", name="polygon",
                             expected="finite points enclosing an area (not all on one line)")
    cx = ((x + xn) * cross).sum(axis=-1) / (6.0 * area)
    cy = ((y + yn) * cross).sum(axis=-1) / (6.0 * area)
    return np.stack([cx, cy], axis=-1)


@dataclass(frozen=True)
class BaseOfSupport:
    """Base of support and the points of Figure 3.34 at each instant, deck coordinates in S (m).

    Attributes:
        time: (N,) s.
        outline: (N, P, 2) closed BoS polygon (first point not repeated),
            counter-clockwise seen from above.
        left_ankle, right_ankle: (N, 2) ankles on the deck.
        left_cof, right_cof: (N, 2) each foot's centre of force; NaN where
            that foot is unloaded (``left_loaded``/``right_loaded`` False).
        left_force, right_force: (N,) normal forces, N.
        left_loaded, right_loaded: (N,) bool.
        cof: (N, 2) overall centre of force (force-weighted mean); NaN where
            neither foot is loaded (``loaded`` False).
        loaded: (N,) bool, either foot loaded.
        com: (N, 2) CoM projected on the deck.
        direction: (N,) rad, the person's facing direction (mean of the two
            feet's headings).
    """

    time: np.ndarray
    outline: np.ndarray
    left_ankle: np.ndarray
    right_ankle: np.ndarray
    left_cof: np.ndarray
    right_cof: np.ndarray
    left_force: np.ndarray
    right_force: np.ndarray
    left_loaded: np.ndarray
    right_loaded: np.ndarray
    cof: np.ndarray
    loaded: np.ndarray
    com: np.ndarray
    direction: np.ndarray

    def centre(self) -> np.ndarray:
        """(N, 2) area centroid of the BoS polygon, m: the "BoS centre" of section 3.6."""
        return polygon_centroid(self.outline)

    def contains(self, points: np.ndarray) -> np.ndarray:
        """(N,) bool: each instant's point (N, 2) lies inside that instant's polygon (even-odd rule)."""
        points = np.asarray(points, dtype=float)
        x, y = self.outline[..., 0], self.outline[..., 1]
        xn, yn = np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)
        px, py = points[:, 0:1], points[:, 1:2]
        crosses = (y > py) != (yn > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_at = x + (py - y) * (xn - x) / (yn - y)
        return (np.count_nonzero(crosses & (px < x_at), axis=1) % 2) == 1


def _connector(start: np.ndarray, stop: np.ndarray, count: int) -> np.ndarray:
    """(N, count, 2) points strictly between start and stop (N, 2), equally spaced."""
    s = np.arange(1, count + 1) / (count + 1)
    return start[:, None, :] + s[None, :, None] * (stop - start)[:, None, :]


def _check_finite(name: str, array: np.ndarray) -> None:
    """Raise naming ``name`` and the frame (first axis) of its first NaN or infinite value."""
    bad = ~np.isfinite(array)
    if bad.any():
        index = tuple(int(k) for k in np.argwhere(bad)[0])
        where = f" (component {index[1]})" if len(index) > 1 else ""
        raise DataFormatError(f"{name} holds NaN or infinity{where}", frame=index[0], field=name,
                              expected="finite values at every instant")


def base_of_support(
    time: np.ndarray,
    left_ankle: np.ndarray,
    right_ankle: np.ndarray,
    left_toe: np.ndarray,
    right_toe: np.ndarray,
    left_outline: InsoleOutline,
    right_outline: InsoleOutline,
    left_centre: ForceCentre,
    right_centre: ForceCentre,
    left_force: np.ndarray,
    right_force: np.ndarray,
    com: np.ndarray,
    *,
    connector_spacing: float = CONNECTOR_SPACING,
    ship_angles: np.ndarray | None = None,
    deck_height: float = 0.0,
) -> BaseOfSupport:
    """Assemble the base of support of every instant (thesis 3.5; steps in the module docstring).

    Args:
        time: (N,) s, the common clock of all inputs.
        left_ankle, right_ankle, left_toe, right_toe: (N, 3) joint positions in S
            (:func:`data_io.analysis.body_com.ankle_positions` and the toe joints), m.
        left_outline, right_outline: Insole outlines in their foot frames
            (:func:`data_io.analysis.insole_footprint.insole_outline`, ``side`` left and right).
        left_centre, right_centre: Force centres in the foot frames
            (:func:`data_io.analysis.insole_force_centre.force_centre`), one per instant.
        left_force, right_force: (N,) calibrated normal forces, N
            (:func:`data_io.analysis.insole_calibration.apply_calibration`); a foot counts as
            loaded where its force centre is loaded and its force is > 0.
        com: (N, 3) CoM in S, m.
        connector_spacing: m, spacing of the front and back connector points.
        ship_angles: (N, 3) Bryant angles of the ship; when given, the CoM is
            projected along gravity instead of the deck normal.
        deck_height: m, z of the deck in S.

    Raises:
        DataFormatError: an input of the wrong shape, or a NaN or infinite
            value in ``time``, a joint, a force, ``com`` or ``ship_angles``,
            naming the field and the frame. (Force-centre positions are NaN
            where a foot is unloaded; their ``loaded`` flag says so.)
    """
    connector_spacing = check_parameter(connector_spacing, "connector_spacing", *CONNECTOR_SPACING_RANGE, "m")
    deck_height = check_parameter(deck_height, "deck_height", -DECK_POINT_LIMIT, DECK_POINT_LIMIT, "m")
    time = np.asarray(time, dtype=float)
    if time.ndim != 1:
        raise DataFormatError(f"time has shape {time.shape}", field="time", expected="(N,)")
    n = time.size
    _check_finite("time", time)
    arrays = {"left_ankle": left_ankle, "right_ankle": right_ankle, "left_toe": left_toe,
              "right_toe": right_toe, "com": com}
    arrays = {k: np.asarray(v, dtype=float) for k, v in arrays.items()}
    for name, array in arrays.items():
        if array.shape != (n, 3):
            raise DataFormatError(f"{name} has shape {array.shape}", field=name, expected=f"({n}, 3)")
        _check_finite(name, array)
    forces = {}
    for name, array, centre in (("left_force", left_force, left_centre), ("right_force", right_force, right_centre)):
        array = np.asarray(array, dtype=float)
        if array.shape != (n,) or centre.position.shape != (n, 2):
            raise DataFormatError(f"{name} {array.shape} / force centre {centre.position.shape}", field=name,
                                  expected=f"({n},) forces and ({n}, 2) centres: one per instant")
        _check_finite(name, array)
        forces[name] = array
    if ship_angles is not None:
        ship_angles = np.asarray(ship_angles, dtype=float)
        if ship_angles.shape != (n, 3):
            raise DataFormatError(f"ship_angles has shape {ship_angles.shape}", field="ship_angles",
                                  expected=f"({n}, 3)")
        _check_finite("ship_angles", ship_angles)
    if left_outline.side != "left" or right_outline.side != "right":
        raise ValueError("left_outline must be a left-foot outline and right_outline a right-foot one")
    heading_L = foot_heading(arrays["left_ankle"], arrays["left_toe"])
    heading_R = foot_heading(arrays["right_ankle"], arrays["right_toe"])
    lateral_L = foot_to_ship(left_outline.lateral, arrays["left_ankle"], heading_L)
    lateral_R = foot_to_ship(right_outline.lateral, arrays["right_ankle"], heading_R)
    # step 4: left lateral (toe -> heel), back connector, right lateral reversed (heel -> toe), front connector
    back_length = np.linalg.norm(lateral_R[:, -1] - lateral_L[:, -1], axis=1).mean()
    front_length = np.linalg.norm(lateral_L[:, 0] - lateral_R[:, 0], axis=1).mean()
    counts = [max(int(np.ceil(length / connector_spacing)) - 1, 0) for length in (back_length, front_length)]
    check_count(n * (sum(counts) + lateral_L.shape[1] + lateral_R.shape[1]), "connector_spacing",
                what=f"outline points ({n} instants at {connector_spacing:g} m)")
    back = _connector(lateral_L[:, -1], lateral_R[:, -1], counts[0])
    front = _connector(lateral_R[:, 0], lateral_L[:, 0], counts[1])
    outline = np.concatenate([lateral_L, back, lateral_R[:, ::-1], front], axis=1)
    # step 5: force centres to S, overall CoF
    cof = {}
    loaded = {}
    for side, centre, ankle, heading, force in (
        ("left", left_centre, arrays["left_ankle"], heading_L, forces["left_force"]),
        ("right", right_centre, arrays["right_ankle"], heading_R, forces["right_force"]),
    ):
        ok = centre.loaded & (force > 0)
        position = np.where(ok[:, None], centre.position, 0.0)
        cof[side] = np.where(ok[:, None], foot_to_ship(position[:, None, :], ankle, heading)[:, 0], np.nan)
        loaded[side] = ok
    w_L = np.where(loaded["left"], forces["left_force"], 0.0)
    w_R = np.where(loaded["right"], forces["right_force"], 0.0)
    total = w_L + w_R
    any_loaded = total > 0
    safe = np.where(any_loaded, total, 1.0)
    overall = (np.nan_to_num(cof["left"]) * w_L[:, None] + np.nan_to_num(cof["right"]) * w_R[:, None]) / safe[:, None]
    overall[~any_loaded] = np.nan
    # CoM on the deck
    c = arrays["com"]
    if ship_angles is None:
        com_deck = c[:, :2].copy()
    else:
        up = rotation_ship_to_inertial(ship_angles)[:, 2, :]  # inertial +Z in S
        s = (c[:, 2] - deck_height) / up[:, 2]
        com_deck = c[:, :2] - s[:, None] * up[:, :2]
    direction = np.angle(np.exp(1j * heading_L) + np.exp(1j * heading_R))
    for array in (outline, cof["left"], cof["right"], overall, com_deck):
        array.setflags(write=False)
    return BaseOfSupport(
        time=time.copy(), outline=outline,
        left_ankle=arrays["left_ankle"][:, :2].copy(), right_ankle=arrays["right_ankle"][:, :2].copy(),
        left_cof=cof["left"], right_cof=cof["right"],
        left_force=forces["left_force"].copy(), right_force=forces["right_force"].copy(),
        left_loaded=loaded["left"], right_loaded=loaded["right"],
        cof=overall, loaded=any_loaded, com=com_deck, direction=direction,
    )


@dataclass(frozen=True)
class HumanShipMoment:
    """Moment about the CoM of the deck's normal reaction acting at the centre of force, N m.

    Attributes:
        ship: (N, 3) in S.
        roll: (N,) about the person's front axis (positive lifts their left side).
        pitch: (N,) about the person's left axis.
        valid: (N,) bool, False where there is no centre of force (unloaded).
    """

    ship: np.ndarray
    roll: np.ndarray
    pitch: np.ndarray
    valid: np.ndarray


def human_ship_moment(
    cof: np.ndarray,
    com: np.ndarray,
    normal_force: np.ndarray,
    *,
    direction: np.ndarray | float = 0.0,
    deck_height: float = 0.0,
) -> HumanShipMoment:
    """``M = (q - c) x (F n)``: the human-ship reaction moment about the CoM (thesis 3.7, chapter 5).

    ``q`` is the centre of force on the deck, ``c`` the CoM (3-D; only its
    offset across the deck matters, the normal force being along n), ``F``
    the total normal force. Components in the person's axes: ``roll`` about
    the front axis, ``pitch`` about the left axis, right-handed (a positive
    roll moment lifts the person's left side, tipping them to their right;
    a positive pitch moment tips them forward).

    Args:
        cof: (N, 2) or (N, 3) centre of force, S, m (:attr:`BaseOfSupport.cof`).
        com: (N, 3) CoM, S, m.
        normal_force: (N,) total normal force, N.
        direction: rad, the person's facing direction in S (scalar or (N,),
            e.g. :attr:`BaseOfSupport.direction`).
        deck_height: m, z of the deck.

    NaN rows of ``cof`` (no foot loaded) give ``valid`` False and zero moment.
    """
    cof = np.asarray(cof, dtype=float)
    com = np.asarray(com, dtype=float)
    force = np.asarray(normal_force, dtype=float)
    n = com.shape[0] if com.ndim == 2 else -1
    if com.shape != (n, 3) or cof.ndim != 2 or cof.shape[0] != n or cof.shape[1] not in (2, 3) \
            or force.shape != (n,):
        raise DataFormatError(f"cof {cof.shape}, com {com.shape} and normal_force {force.shape} do not match",
                              field="normal_force", expected="(N, 2) centres, (N, 3) CoMs and (N,) forces")
    _check_finite("com", com)  # NaN marks an unloaded foot in cof only: a NaN CoM is bad data
    bad = np.flatnonzero(~(np.abs(force) <= FORCE_LIMIT) & np.isfinite(cof[:, :2]).all(axis=1))
    if bad.size:
        raise DataFormatError(f"normal_force is {float(force[bad[0]])!r} N where a centre of force is given",
                              frame=int(bad[0]), field="normal_force",
                              expected=f"a finite force within +-{FORCE_LIMIT:g} N (data_io.checks.FORCE_LIMIT)")
    deck_height = check_parameter(deck_height, "deck_height", -DECK_POINT_LIMIT, DECK_POINT_LIMIT, "m")
    direction = np.asarray(direction, dtype=float)
    if direction.shape not in ((), (n,)) or not np.all(np.isfinite(direction)):
        raise DataFormatError(f"direction has shape {direction.shape} or is not finite", field="direction",
                              expected=f"a finite angle, or ({n},) of them")
    q = np.zeros((n, 3))
    q[:, :2] = cof[:, :2]
    q[:, 2] = deck_height
    valid = np.isfinite(q).all(axis=1) & np.isfinite(force)
    arm = np.where(valid[:, None], q - com, 0.0)
    moment = np.cross(arm, np.where(valid, force, 0.0)[:, None] * np.array([0.0, 0.0, 1.0]))
    direction = np.broadcast_to(np.asarray(direction, dtype=float), (n,))
    R_SP = person_rotation(direction)  # (N, 3, 3), columns: the person's front, left, up in S
    front, left = R_SP[:, :, 0], R_SP[:, :, 1]
    return HumanShipMoment(ship=moment, roll=np.einsum("ij,ij->i", moment, front),
                           pitch=np.einsum("ij,ij->i", moment, left), valid=valid)


# ---------------------------------------------------------------------------
# Plots (Figures 3.34-3.37)
# ---------------------------------------------------------------------------


def _axes(ax):
    if ax is None:

        _, ax = plt.subplots(figsize=(5, 5))
    return ax


def plot_base_of_support(bos: BaseOfSupport, index: int, *, ax=None):
    """Figure 3.34 at instant ``index``: BoS outline, ankles (small circles), foot CoFs (large
    circles), CoM (black, larger, filled) and overall CoF (gray, smaller, filled). Returns the axes."""
    ax = _axes(ax)
    polygon = np.vstack([bos.outline[index], bos.outline[index, :1]])
    ax.plot(polygon[:, 0], polygon[:, 1], "-", color="C0", lw=1.2, label="BoS")
    for ankle, cof in ((bos.left_ankle, bos.left_cof), (bos.right_ankle, bos.right_cof)):
        ax.plot(*ankle[index], "o", ms=5, mfc="none", mec="C1")
        ax.plot(*cof[index], "o", ms=11, mfc="none", mec="C2")
    ax.plot(*bos.com[index], "o", ms=11, color="black", label="CoM")
    ax.plot(*bos.cof[index], "o", ms=7, color="0.5", label="CoF")
    ax.set_aspect("equal")
    ax.set_xlabel("X (bow), m")
    ax.set_ylabel("Y (port), m")
    ax.set_title(f"t = {bos.time[index]:.2f} s")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_base_of_support_timelapse(bos: BaseOfSupport, *, ax=None, every: int = 1):
    """Figures 3.35-3.37: the mean BoS outline and the paths of the ankles, foot CoFs, CoM and CoF.

    ``every`` thins the plotted instants. Returns the axes.
    """
    ax = _axes(ax)
    mean = bos.outline.mean(axis=0)
    polygon = np.vstack([mean, mean[:1]])
    ax.plot(polygon[:, 0], polygon[:, 1], "-", color="C0", lw=1.2, label="mean BoS")
    k = slice(None, None, every)
    for name, points, style in (
        ("left ankle", bos.left_ankle, dict(color="C1", ms=2)),
        ("right ankle", bos.right_ankle, dict(color="C1", ms=2)),
        ("left CoF", bos.left_cof, dict(color="C2", ms=2)),
        ("right CoF", bos.right_cof, dict(color="C2", ms=2)),
        ("CoM", bos.com, dict(color="black", ms=2)),
        ("CoF", bos.cof, dict(color="0.5", ms=2)),
    ):
        ax.plot(points[k, 0], points[k, 1], ".", label=name, **style)
    ax.set_aspect("equal")
    ax.set_xlabel("X (bow), m")
    ax.set_ylabel("Y (port), m")
    ax.legend(loc="best", fontsize="x-small")
    return ax
