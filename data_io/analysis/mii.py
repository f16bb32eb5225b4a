"""Motion-induced interruptions (MIIs) and CoM kinematics against the base of support (thesis 3.6).

Section 3.6 plots, at each MII, the CoM's position and velocity relative to
the base of support: "the position is defined as the absolute distance
measured from the BoS centre, and the velocity is the rate of change of that
magnitude" (Figures 3.38-3.40). MIIs were found "by analyzing the foot
position data" and then confirmed by hand; :func:`detect_stepping_events`
gives the candidates, :func:`label_stepping_events` judges each by a rule
(an MII steps a foot away from its stance place, a repositioning brings it
back), :func:`stepping_frames` marks the frames a stepping leg spoils for a
model that keeps its feet in place, and the confirmed times go to
:func:`values_at_times`.

Deck coordinates in the ship frame S, m; time in s.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import matplotlib.pyplot as plt
import numpy as np

from data_io.analysis.base_of_support import BaseOfSupport
from data_io.checks import DECK_POINT_LIMIT, TIME_LIMIT, check_parameter
from data_io.errors import DataFormatError, ParameterError
from data_io.filtering import central_difference, lowpass, sample_interval

__all__ = [
    "STEP_MIN_DISPLACEMENT",
    "STEP_MARGIN",
    "STEP_MIN_DURATION",
    "STEP_SPEED_CUTOFF",
    "STEP_SPEED_THRESHOLD",
    "ComBosKinematics",
    "MiiValues",
    "SteppingEvent",
    "com_distance_from_centre",
    "detect_stepping_events",
    "label_stepping_events",
    "plot_mii",
    "stance_places",
    "stepping_events",
    "stepping_frames",
    "stepping_mask",
    "values_at_times",
]

STEP_SPEED_THRESHOLD = 0.10  # m/s, horizontal ankle speed in S above which a foot is moving
STEP_MIN_DISPLACEMENT = 0.03  # m, net horizontal displacement of a foot over a stepping event
STEP_MIN_DURATION = 0.10  # s, shortest motion counted (shorter runs are motion-capture jitter)
STEP_SPEED_CUTOFF = 3.0  # Hz, low-pass on ankle positions before differentiating (a step lasts ~0.3-0.6 s)
# s either side of a stepping event (and of a foot's time away from its stance place) that a model standing on
# its feet does not describe: the load moves between the feet ~0.1 s before lift-off and after landing, and the
# CoM's and the load cell's low-pass filters (Table 3.3, LOAD_CELL_CUTOFFS) spread the moved leg and load over a
# second or more; the stomp's margin (data_io.trial_processing.STOMP_MARGIN)
STEP_MARGIN = 1.5


@dataclass(frozen=True)
class ComBosKinematics:
    """CoM distance from the BoS centre and its rate (section 3.6).

    Attributes:
        time: (N,) s.
        distance: (N,) m, ``|com - centre|`` on the deck.
        rate: (N,) m/s, d(distance)/dt (O(h^4) differences).
    """

    time: np.ndarray
    distance: np.ndarray
    rate: np.ndarray


def com_distance_from_centre(bos: BaseOfSupport, *, cutoff: float | None = None) -> ComBosKinematics:
    """CoM distance from the BoS polygon's centroid and its rate of change, every instant.

    Args:
        bos: From :func:`data_io.analysis.base_of_support.base_of_support`.
        cutoff: Hz, low-pass the distance before differentiating (the
            inputs are already filtered in the thesis; default none).
    """
    distance = np.linalg.norm(bos.com - bos.centre(), axis=1)
    dt = sample_interval(bos.time)
    if cutoff is not None:
        distance = lowpass(distance, 1.0 / dt, cutoff)
    return ComBosKinematics(time=bos.time.copy(), distance=distance, rate=central_difference(distance, dt))


@dataclass(frozen=True)
class MiiValues:
    """Distance and rate at MII times (one point each of Figure 3.38)."""

    times: np.ndarray
    distance: np.ndarray
    rate: np.ndarray


def values_at_times(kinematics: ComBosKinematics, mii_times: np.ndarray) -> MiiValues:
    """Distance and rate linearly interpolated at ``mii_times`` (s, same clock).

    Raises:
        DataFormatError: an MII time outside the recording.
    """
    times = np.atleast_1d(np.asarray(mii_times, dtype=float))
    t = kinematics.time
    outside = np.flatnonzero((times < t[0]) | (times > t[-1]))
    if outside.size:
        k = int(outside[0])
        raise DataFormatError(f"MII time {times[k]:.3f} s is outside the recording {t[0]:.3f}..{t[-1]:.3f} s",
                              frame=k, field="mii_times", expected="times within the recording")
    return MiiValues(times=times, distance=np.interp(times, t, kinematics.distance),
                     rate=np.interp(times, t, kinematics.rate))


@dataclass(frozen=True)
class SteppingEvent:
    """One candidate MII: a foot moving across the deck.

    Attributes:
        foot: ``"left"`` or ``"right"``.
        start, stop: s, first and last instant above the speed threshold.
        time: s, the instant of peak speed (the candidate MII time stamp).
        displacement: m, horizontal distance from the foot's position at
            ``start`` to that at ``stop``.
        peak_speed: m/s.
        kind: ``"unlabelled"`` as detected; :func:`label_stepping_events` makes it ``"mii"`` (the foot
            moves away from its stance place) or ``"repositioning"`` (it moves back towards it).
    """

    foot: str
    start: float
    stop: float
    time: float
    displacement: float
    peak_speed: float
    kind: str = "unlabelled"


#: m/s, largest speed threshold of a stepping event: no foot moves across a deck at 100 m/s
SPEED_LIMIT = 100.0


def detect_stepping_events(
    time: np.ndarray,
    left_ankle: np.ndarray,
    right_ankle: np.ndarray,
    *,
    speed_threshold: float = STEP_SPEED_THRESHOLD,
    min_displacement: float = STEP_MIN_DISPLACEMENT,
    min_duration: float = STEP_MIN_DURATION,
    cutoff: float | None = STEP_SPEED_CUTOFF,
) -> list[SteppingEvent]:
    """Stepping events from foot positions: candidates for MII time stamps (section 3.6).

    Rule: each ankle's horizontal position in S is low-passed at ``cutoff``
    (none if None) and differentiated (O(h^4)); an event is a run of
    instants whose horizontal speed exceeds ``speed_threshold``, lasting at
    least ``min_duration``, over which the ankle moves at least
    ``min_displacement``. Whether an event is an MII, a recovery or a
    repositioning was judged by hand in the thesis; this gives the list to
    judge.

    Args:
        time: (N,) s, uniform.
        left_ankle, right_ankle: (N, 3) or (N, 2) ankle positions in S, m.
        cutoff: Hz, strictly between 0 and the Nyquist frequency of ``time``;
            None for no low-pass.

    Returns:
        Events of both feet, sorted by ``time``.

    Raises:
        ParameterError: ``cutoff`` at or above the Nyquist frequency (or not
            positive); it is not silently skipped. ``speed_threshold`` not a
            finite speed in (0, SPEED_LIMIT] m/s, ``min_displacement`` or
            ``min_duration`` not finite and >= 0 (a NaN threshold found no
            event, silently).
    """
    check_parameter(speed_threshold, "speed_threshold", 0.0, SPEED_LIMIT, "m/s", low_open=True)
    check_parameter(min_displacement, "min_displacement", 0.0, DECK_POINT_LIMIT, "m")
    check_parameter(min_duration, "min_duration", 0.0, TIME_LIMIT, "s")
    time = np.asarray(time, dtype=float)
    dt = sample_interval(time)
    if cutoff is not None and not 0 < cutoff < 0.5 / dt:
        raise ParameterError(f"{cutoff!r} Hz is not between 0 and the Nyquist frequency {0.5 / dt:g} Hz "
                             f"of the ankle positions sampled at {1 / dt:g} Hz", name="cutoff",
                             expected="a lower cutoff, or cutoff=None for no low-pass")
    events = []
    for foot, ankle in (("left", left_ankle), ("right", right_ankle)):
        xy = np.asarray(ankle, dtype=float)[:, :2]
        if xy.shape[0] != time.size:
            raise DataFormatError(f"{foot}_ankle has {xy.shape[0]} samples, time {time.size}",
                                  field=f"{foot}_ankle", expected=f"{time.size} samples")
        if cutoff is not None:
            xy = lowpass(xy, 1.0 / dt, cutoff)
        speed = np.linalg.norm(central_difference(xy, dt), axis=1)
        moving = np.concatenate([[False], speed > speed_threshold, [False]])
        edges = np.flatnonzero(np.diff(moving.astype(int)))
        for first, after in zip(edges[::2], edges[1::2]):
            last = after - 1
            if time[last] - time[first] < min_duration:
                continue
            displacement = float(np.linalg.norm(xy[last] - xy[first]))
            if displacement < min_displacement:
                continue
            peak = first + int(np.argmax(speed[first:after]))
            events.append(SteppingEvent(foot=foot, start=float(time[first]), stop=float(time[last]),
                                        time=float(time[peak]), displacement=displacement,
                                        peak_speed=float(speed[peak])))
    return sorted(events, key=lambda e: e.time)


def stance_places(left_ankle: np.ndarray, right_ankle: np.ndarray) -> np.ndarray:
    """(2, 2) m: each foot's stance place on the deck, the median of its horizontal ankle positions (S).

    A foot stands at its stance place for most of a trial and away from it
    only while stepping, so the median is the place it steps from and back to.
    """
    return np.stack([np.median(np.asarray(a, dtype=float)[:, :2], axis=0) for a in (left_ankle, right_ankle)])


def label_stepping_events(events, time: np.ndarray, left_ankle: np.ndarray,
                          right_ankle: np.ndarray) -> list[SteppingEvent]:
    """Each stepping event labelled an MII candidate or a repositioning (the thesis judged this by hand).

    Rule: with each foot's stance place (:func:`stance_places`), an event
    whose foot ends further from its stance place than it started
    (horizontal distances at ``stop`` and ``start``, the ankle positions
    low-passed at :data:`STEP_SPEED_CUTOFF` as detection does) steps away
    from it: ``kind="mii"``, an MII candidate. An event that ends nearer
    brings the foot back: ``kind="repositioning"``, the recovery the thesis
    did not count as an MII.

    Args:
        events: From :func:`detect_stepping_events` on the same ankles.
        time: (N,) s, uniform; left_ankle, right_ankle: (N, 3) or (N, 2) m in S.
    """
    time = np.asarray(time, dtype=float)
    rate = 1.0 / sample_interval(time)
    places = stance_places(left_ankle, right_ankle)
    feet = {}
    for k, (foot, ankle) in enumerate((("left", left_ankle), ("right", right_ankle))):
        xy = np.asarray(ankle, dtype=float)[:, :2]
        cutoff = STEP_SPEED_CUTOFF if STEP_SPEED_CUTOFF < 0.5 * rate else None
        feet[foot] = (lowpass(xy, rate, cutoff) if cutoff else xy, places[k])
    out = []
    for event in events:
        xy, place = feet[event.foot]
        away = [np.linalg.norm(np.array([np.interp(t, time, xy[:, 0]), np.interp(t, time, xy[:, 1])]) - place)
                for t in (event.start, event.stop)]
        out.append(replace(event, kind="mii" if away[1] > away[0] else "repositioning"))
    return out


def stepping_events(time: np.ndarray, left_ankle: np.ndarray, right_ankle: np.ndarray,
                    **detect_options) -> list[SteppingEvent]:
    """The stepping events of two ankle paths (:func:`detect_stepping_events`, ``detect_options`` passed
    on), labelled (:func:`label_stepping_events`)."""
    return label_stepping_events(detect_stepping_events(time, left_ankle, right_ankle, **detect_options), time,
                                 left_ankle, right_ankle)


def stepping_frames(time: np.ndarray, left_ankle: np.ndarray, right_ankle: np.ndarray, *,
                    margin: float = STEP_MARGIN, **detect_options) -> np.ndarray:
    """(N,) bool: the instants a stepping leg makes the person unlike a model standing on its feet:
    :func:`stepping_mask` of the ankles' :func:`stepping_events`."""
    time = np.asarray(time, dtype=float)
    return stepping_mask(time, stepping_events(time, left_ankle, right_ankle, **detect_options), margin=margin)


def stepping_mask(time: np.ndarray, events, *, margin: float = STEP_MARGIN) -> np.ndarray:
    """(N,) bool at ``time``: each MII candidate of the labelled ``events`` (on ``time``'s clock) marks the
    time from its start to the stop of the same foot's next repositioning (the foot is off its stance place
    all that while; to the end of ``time`` if it never comes back), each event not so covered its own span;
    every span widened by ``margin`` s either side."""
    check_parameter(margin, "margin", 0.0, TIME_LIMIT, "s")
    time = np.asarray(time, dtype=float)
    events = list(events)
    out = np.zeros(time.size, bool)
    for k, event in enumerate(events):
        end = event.stop
        if event.kind == "mii":
            back = next((e for e in events[k + 1:] if e.foot == event.foot and e.kind == "repositioning"), None)
            end = time[-1] if back is None else back.stop
        out |= (time >= event.start - margin) & (time <= end + margin)
    return out


def plot_mii(values: MiiValues, *, ax=None, label: str | None = None, marker: str = "o"):
    """Figure 3.38: CoM distance from the BoS centre (x) against its rate (y) at each MII. Returns the axes."""
    if ax is None:

        _, ax = plt.subplots(figsize=(5, 4))
    ax.plot(values.distance, values.rate, marker, linestyle="none", label=label)
    ax.axhline(0.0, color="0.7", lw=0.8)
    ax.set_xlabel("CoM distance from BoS centre, m")
    ax.set_ylabel("rate of change, m/s")
    if label is not None:
        ax.legend(loc="best", fontsize="small")
    return ax
