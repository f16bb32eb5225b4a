"""One sea trial's recordings on one clock, in the ship's axes (thesis chapter 3, end to end).

The instrument readers and analyses of :mod:`data_io` each turn one file into
SI quantities; this module is the glue a study needs between them, for the
folder layout of a study (``trials.csv``, ``platform.json``, one folder per
trial: AHRS, head IMU, load cell, two insoles, BVH; one ``nav`` folder per
subject), as the bundled sample sea trial has it
(:func:`data_io.synthetic.sample.sample_study`):

1. read every recording (:mod:`data_io.instruments`; a trial with a C3D file, markers and force plates,
   in place of the BVH, the load cell and the insoles: `read_c3d_trial`);
2. clocks: each recording's foot stomp (thesis section 2.13.1) against the
   head IMU's, which shares the AHRS's clock (:func:`data_io.sync.offsets_to_ahrs_clock`);
   the NAV by cross-correlation of the ship motion, roll, pitch and rates jointly, over every
   offset that puts the AHRS recording inside the subject's NAV logs (section 3.2.2,
   :func:`data_io.instruments.ship_imu.align_to_reference`);
3. the ship's motion from the AHRS (Table 3.1 filters), the accelerations of
   a faulty accelerometer stretch (Figure 3.8: frozen readings or spikes)
   replaced by the NAV's, carried to the AHRS's point by rigid-ship kinematics;
4. motion capture: joint positions in ship axes relative to the AHRS
   (eq. 3.11 and the platform survey), link and whole-body CoMs (eqs.
   3.12-3.13, Table 5.1), both ankles, and the CoM's filtered velocity and
   acceleration (Table 3.3);
5. the samples fit for the mass estimate and the insole calibration (inside
   every recording by :data:`EDGE`, away from the stomp and the subject's
   steps, the AHRS sound), on the AHRS's clock.

Everything is in SI units, ship axes (X bow, Y port, Z up), positions
relative to the AHRS (the survey's origin), times on the AHRS's clock.
Nothing here reads a study's truth.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from datetime import datetime
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from scipy.interpolate import CubicSpline

from data_io.analysis.body_com import IPI_JOINT_MAP, CenterOfMassKinematics, JointNameMap, center_of_mass_kinematics, \
    centers_of_mass
from data_io.analysis.insole_footprint import estimate_ankle_location, fill_convex_hull, insole_mask, insole_outline, \
    sensel_centres
from data_io.analysis.insole_force_centre import ForceCentre, force_centre, suppress_stuck_sensels
from data_io.analysis.mii import STEP_MARGIN, stepping_events, stepping_mask
from data_io.checks import TIME_LIMIT, check_parameter
from data_io.errors import DataFormatError
from data_io.filtering import COM_CUTOFFS, LOAD_CELL_CUTOFFS, lowpass
from data_io.instruments.ahrs_csv import read_ahrs_csv
from data_io.analysis.marker_set import MarkerSet, bundled_marker_set, marker_kinematics, read_marker_set
from data_io.instruments.bvh import IPI_LENGTH_UNIT, forward_kinematics, read_bvh, to_model_axes
from data_io.instruments.c3d import COP_MINIMUM_FORCE, read_c3d
from data_io.instruments.head_imu import read_head_imu_csv
from data_io.instruments.load_cell import LoadCellRecording, read_load_cell_csv, resample_load_cell, to_model_frame
from data_io.instruments.seapath import SeapathCutoffs, read_seapath, seapath_motion
from data_io.instruments.ship_imu import (
    G_TO_METRES_PER_SECOND_SQUARED,
    align_to_reference,
    concatenate_motions,
    mean_heading,
    process_ahrs,
)
from data_io.instruments.tekscan import read_tekscan_ascii
from data_io.ship_motion import ShipMotion
from data_io.sync import (
    FOOT_HEIGHT,
    HEAD_IMU_VERTICAL_ACCELERATION,
    INSOLE_TOTAL_FORCE,
    LOAD_CELL_VERTICAL_FORCE,
    detect_stomp,
    offsets_to_ahrs_clock,
)

__all__ = ["C3D_FILE", "EDGE", "MARKER_SET_FILE", "NAV_CUTOFFS", "STOMP_MARGIN", "MassSamples", "PlateReaction",
           "ProcessedTrial", "c3d_file", "faulty_samples", "nav_motion", "nav_motion_and_epoch", "process_trial",
           "read_c3d_trial"]

NAV_CUTOFFS = SeapathCutoffs(roll=0.5, pitch=0.7, yaw=0.6, angular_velocity=0.5, heave=0.7)  # Table 3.1 at 10 Hz
STOMP_MARGIN = 1.5  # s around the head IMU's stomp left out of the mass and calibration fits
EDGE = 3.0  # s at each end of a recording left out (the filters' ends)
STOMP_STEP_MARGIN = 0.5  # s around a step (a foot moving across the deck) where the BVH's stomp is not sought
FAULT_SPIKE = 1.8  # g: a specific force beyond this is an accelerometer spike, not the ship
FAULT_MARGIN = 1.0  # s either side of a faulty reading also distrusted


def faulty_samples(specific_force: np.ndarray, rate: float) -> np.ndarray:
    """Samples of a faulty accelerometer stretch (Figure 3.8): frozen readings or spikes, +-FAULT_MARGIN."""
    a = np.asarray(specific_force, float)
    bad = np.zeros(len(a), bool)
    bad[1:] = np.all(a[1:] == a[:-1], axis=1)
    bad |= np.linalg.norm(a, axis=1) > FAULT_SPIKE * G_TO_METRES_PER_SECOND_SQUARED
    width = 2 * int(round(FAULT_MARGIN * rate)) + 1
    return np.convolve(bad.astype(float), np.ones(width), "same") > 0


def nav_motion(paths: Sequence[str | Path], position: Sequence[float]) -> ShipMotion:
    """A subject's NAV files joined into one motion, at the NAV's ``position`` (m, ship axes, from the AHRS)."""
    return nav_motion_and_epoch(paths, position)[0]


def nav_motion_and_epoch(paths: Sequence[str | Path], position: Sequence[float]) -> tuple[ShipMotion, datetime]:
    """:func:`nav_motion` and the UTC instant its time 0 stands for (the first file's epoch,
    ``data_io.instruments.seapath.SeapathLog.epoch``): a NAV-clock time ``t`` is ``epoch + t`` seconds, so a
    trial's AHRS-clock time ``t_A`` is ``epoch + t_A + nav_offset`` (Appendix C's "starting date and time of
    the experimental trial")."""
    logs = [read_seapath(path) for path in paths]
    if not logs:
        raise DataFormatError("no NAV files", field="nav", expected="at least one NAV_*.txt file")
    reference = mean_heading(np.concatenate([log.heading for log in logs]))
    motions = [seapath_motion(log, cutoffs=NAV_CUTOFFS, heading_reference=reference) for log in logs]
    joined = concatenate_motions(_on_one_grid(motions))
    return ShipMotion(joined.time, joined.angles, joined.angular_velocity, joined.angular_acceleration,
                      joined.acceleration, deck_point=np.asarray(position, float)), logs[0].epoch


def _on_one_grid(motions: Sequence[ShipMotion]) -> list[ShipMotion]:
    """Consecutive files' motions on one uniform grid: each file after the first resampled (cubic spline)
    at the first file's sample times carried on. A logger stamps each file's samples on its own clock
    reading, a few milliseconds either side of the grid (the NAV's jitter), which
    :func:`~data_io.instruments.ship_imu.concatenate_motions` rightly refuses to join as they are."""
    out = [motions[0]]
    for motion in motions[1:]:
        previous = out[-1]
        h = float(np.mean(np.diff(previous.time)))
        start = previous.time[-1] + h
        if abs(motion.time[0] - start) > 0.5 * h:  # a real gap or overlap: let concatenate_motions name it
            out.append(motion)
            continue
        count = int(np.floor((motion.time[-1] - start) / h + 0.5)) + 1  # to within half a sample of its end
        grid = start + h * np.arange(count)
        fields = [CubicSpline(motion.time, getattr(motion, name), axis=0, extrapolate=True)(grid)
                  for name in ("angles", "angular_velocity", "angular_acceleration", "acceleration")]
        out.append(ShipMotion(grid, *fields, deck_point=motion.deck_point))
    return out


@dataclass(frozen=True)
class MassSamples:
    """The samples fit for the mass estimate (eq. 3.32) and the insole calibration (section 3.4.3).

    All on the AHRS's samples ``ship.time`` (kept ones only).
    """

    ship: ShipMotion  # at the AHRS
    com: np.ndarray  # (N, 3) m
    com_velocity: np.ndarray
    com_acceleration: np.ndarray
    left_force: np.ndarray  # (N, 3) N, the load cell's, model frame
    left_foot: np.ndarray  # (N, 3) m, the left ankle's position, its z set to the deck
    right_foot: np.ndarray
    left_insole: np.ndarray  # (N,) summed raw counts, in the load cell's Fz band
    right_insole: np.ndarray
    left_load: np.ndarray  # (N,) N, the load cell's Fz in the same band


@dataclass(frozen=True)
class PlateReaction:
    """A C3D trial's force plates summed: the deck's normal force on the person and its centre of pressure.

    ``time`` (K,) s on the C3D's own clock; ``normal_force`` (K,) N; ``centre`` (K, 2) m on the deck, ship
    axes from the AHRS (NaN where the plates carry less than ``data_io.instruments.c3d.COP_MINIMUM_FORCE``).
    """

    time: np.ndarray
    normal_force: np.ndarray
    centre: np.ndarray


@dataclass(frozen=True)
class _PlateTotals:
    """A force plate standing in for an insole in `process_trial`: its normal force (N) and clock."""

    time: np.ndarray
    sample_rate: float
    normal: np.ndarray

    def total(self) -> np.ndarray:
        return self.normal


C3D_FILE = "motion_capture.c3d"
"""A trial folder's C3D (markers and force plates), plain, ``.xz`` or ``.gz``: read instead of the BVH, the
load cell and the insoles when present (`read_c3d_trial`)."""
MARKER_SET_FILE = "marker_set.json"
"""A trial folder's marker set (`data_io.analysis.marker_set`); without one, the bundled Plug-in-Gait set."""


def c3d_file(folder: Path) -> Path | None:
    """The trial folder's `C3D_FILE` (plain or compressed), or None."""
    for suffix in ("", ".xz", ".gz"):
        path = Path(folder) / f"{C3D_FILE}{suffix}"
        if path.is_file():
            return path
    return None


def read_c3d_trial(path: Path, origin, *, marker_set: MarkerSet | None = None, label: str = ""):
    """A trial's C3D as the pieces `process_trial` takes from a BVH, a load cell and two insoles.

    Markers (lab = ship axes from ``origin``, m, the survey's ``motion_capture_origin``) give the joints
    of ``marker_set`` (default: the folder's `MARKER_SET_FILE`, else the bundled ``plug_in_gait_medial``);
    the plate nearest the left ankle stands in for the load cell (its reaction, ship axes already: no
    rotation) and the insoles' totals are the two plates' normal forces. Returns ``(time, rate, kinematics,
    load_cell, left, right, plates)``; a file with fewer than two plates is a `DataFormatError` naming it.
    """
    recording = read_c3d(path, plates_required=True)
    if len(recording.plates) < 2:
        raise DataFormatError(f"{label}: {len(recording.plates)} force plate; a foot on each of two plates is "
                              "needed", file=path, field="FORCE_PLATFORM:USED", expected="2 force plates")
    if marker_set is None:
        own = Path(path).parent / MARKER_SET_FILE
        marker_set = read_marker_set(own) if own.is_file() else bundled_marker_set()
    kinematics = marker_kinematics(recording, marker_set)
    for joint in ("LFoot", "RFoot"):
        if joint not in marker_set.joints:
            raise DataFormatError(f"marker set {marker_set.name!r} does not define {joint!r}", file=marker_set.source,
                                  field="joints", expected="the ankles LFoot and RFoot among its joints")
    ankle = np.median(kinematics.position("LFoot"), axis=0)
    order = sorted(range(len(recording.plates)),
                   key=lambda k: np.linalg.norm((recording.plates[k].centre - ankle)[:2]))
    left_plate = recording.plates[order[0]]
    right_plate = min((recording.plates[k] for k in order[1:]),
                      key=lambda q: np.linalg.norm((q.centre - np.median(kinematics.position("RFoot"), axis=0))[:2]))
    t = recording.analog_time
    cell = LoadCellRecording(time=t - t[0], force=left_plate.force, moment=left_plate.moment,
                             source=str(path))  # about the plate centre; ship axes already (rotation 0)
    left = _PlateTotals(time=t - t[0], sample_rate=recording.analog_rate, normal=left_plate.normal_force)
    right = _PlateTotals(time=t - t[0], sample_rate=recording.analog_rate, normal=right_plate.normal_force)
    total = left.normal + right.normal
    with np.errstate(invalid="ignore", divide="ignore"):
        centre = (np.nan_to_num(left_plate.centre_of_pressure) * left.normal[:, None]
                  + np.nan_to_num(right_plate.centre_of_pressure) * right.normal[:, None]) / total[:, None]
    centre[total < COP_MINIMUM_FORCE] = np.nan
    plates = PlateReaction(time=t - t[0], normal_force=total, centre=centre[:, :2] + np.asarray(origin, float)[:2])
    time = recording.time - recording.time[0]
    return time, recording.point_rate, kinematics, cell, left, right, plates, marker_set.joint_map


@dataclass(frozen=True)
class ProcessedTrial:
    """One trial's recordings on the AHRS's clock, ship axes, positions from the AHRS (module docstring)."""

    name: str
    direction: float  # rad, the person's standing direction about the deck normal from the bow (pi/2: port)
    deck_height: float  # m
    offsets: Mapping[str, float]  # s: own clock + offset = AHRS clock
    nav_offset: float  # s: AHRS clock + nav_offset = NAV clock
    stomp_time: float  # s, AHRS clock: the head IMU's foot stomp (the left leg is lifted around it)
    ship: ShipMotion  # at the AHRS, its clock, faulty stretch replaced by the NAV's
    fault: np.ndarray  # (N,) bool on ship.time: the AHRS accelerometers' faulty samples
    capture_time: np.ndarray  # (F,) s, the BVH frames on the AHRS's clock
    capture_rate: float  # Hz
    joints: Mapping[str, np.ndarray]  # name -> (F, 3) m, the BVH's joint positions
    link_coms: np.ndarray  # (F, 4, 3) m, links 1..4 (Table 5.1), unfiltered
    body_com: CenterOfMassKinematics  # whole body, Table 3.3 filtered
    ankles: np.ndarray  # (F, 2, 3) m, left and right ankle joints (eqs. 3.9-3.10), unfiltered
    steps: tuple  # the BVH ankles' labelled stepping events, AHRS clock (data_io.analysis.mii.stepping_events)
    load_cell: LoadCellRecording  # model frame, its own clock
    left_insole_total: np.ndarray  # (frames,) raw summed counts, the insoles' own clock
    right_insole_total: np.ndarray
    insole_time: np.ndarray  # s, the insoles' own clock
    mass_samples: MassSamples
    # each insole's centre of force in its foot frame (x to the toe, y left, from the ankle; section 3.4.6),
    # the insoles' own clock
    left_insole_centre: ForceCentre | None = None
    right_insole_centre: ForceCentre | None = None
    # a C3D trial's force plates (instead of the load cell and insoles): the feet's summed normal force and
    # its centre of pressure, on the C3D's own clock (that of ``load_cell`` and the markers)
    plates: PlateReaction | None = None
    #: the UTC date and time of the first motion-capture frame (ISO 8601, seconds), from the NAV's clock; empty
    #: without a NAV (set by the study pipeline, ``sysid.pipeline``)
    start_utc: str = ""
    # each insole's outline (P, 2) m in its foot frame, the same footprint (section 3.4.4; Appendix C's pages)
    left_insole_outline: np.ndarray | None = None
    right_insole_outline: np.ndarray | None = None

    def ship_at(self, point: np.ndarray, time: np.ndarray) -> np.ndarray:
        """(N, 12) the ship's motion at deck ``point`` (m, from the AHRS) at AHRS-clock ``time``: plant layout."""
        motion = self.ship.at_point(np.asarray(point, float)).as_vector_array()
        t = np.asarray(time, float)
        if t.min() < self.ship.time[0] or t.max() > self.ship.time[-1]:
            raise DataFormatError(f"{self.name}: times {t.min():.2f}..{t.max():.2f} s reach outside the AHRS's "
                                  f"{self.ship.time[0]:.2f}..{self.ship.time[-1]:.2f} s", field="time",
                                  expected="times within the AHRS recording")
        return CubicSpline(self.ship.time, motion, axis=0)(t)

    def capture_inside(self, edge: float = EDGE, stomp_margin: float = STOMP_MARGIN,
                       step_margin: float = STEP_MARGIN) -> np.ndarray:
        """(F,) bool: BVH frames ``edge`` s inside the BVH and AHRS recordings (away from the filters'
        ends), ``stomp_margin`` s away from the stomp (whose lifted leg the four links do not model) and
        ``step_margin`` s away from the subject's steps, from a foot's lift-off to its return to its
        stance place (:func:`data_io.analysis.mii.stepping_mask` of :attr:`steps`: a stepping leg is
        not the model's either)."""
        t = self.capture_time
        stepping = stepping_mask(t, self.steps, margin=step_margin)
        return ((t > t[0] + edge) & (t < t[-1] - edge) & (t > self.ship.time[0] + edge)
                & (t < self.ship.time[-1] - edge) & (np.abs(t - self.stomp_time) > stomp_margin) & ~stepping)


def _splice_nav(ship: ShipMotion, fault: np.ndarray, nav: ShipMotion | None, nav_offset: float) -> ShipMotion:
    """The AHRS's motion with its faulty accelerations replaced by the NAV's (at the AHRS's point, AHRS clock)."""
    if not fault.any():
        return ship
    if nav is None:
        raise DataFormatError("the AHRS's accelerometers are faulty for "
                              f"{np.count_nonzero(fault) / len(fault):.0%} of the trial and no NAV motion was given",
                              field="nav", expected="the subject's NAV files (section 3.2.2)")
    moved = nav.at_point(ship.deck_point)
    t = ship.time[fault] + nav_offset
    if t.min() < moved.time[0] or t.max() > moved.time[-1]:
        raise DataFormatError("the NAV does not cover the AHRS's faulty stretch", field="nav",
                              expected="NAV files spanning the trial")
    # only the accelerations: the AHRS's angles and rates stay good through an accelerometer fault (Figure
    # 3.8), and the NAV's yaw is measured from its own heading reference (splicing it made a yaw step)
    acceleration = np.array(ship.acceleration)
    acceleration[fault] = CubicSpline(moved.time, moved.acceleration, axis=0)(t)
    return ShipMotion(ship.time, ship.angles, ship.angular_velocity, ship.angular_acceleration, acceleration,
                      deck_point=ship.deck_point)


def _cause(error: ValueError) -> str:
    """The words of an error raised on arrays, to be repeated in one that names their file and field: a
    DataFormatError located by its field alone gives its message (the caller names the field in the file);
    any other its whole text (a frame, a line)."""
    if isinstance(error, DataFormatError) and error.file is None and error.line is None and error.frame is None:
        return error.message
    return str(error)


def process_trial(trial, platform: Mapping, *, nav: ShipMotion | None = None,
                  joint_map: JointNameMap = IPI_JOINT_MAP, name: str | None = None,
                  nav_max_lag: float | None = None) -> ProcessedTrial:
    """Read and process one trial's recordings (module docstring).

    Args:
        trial: one row of a study's protocol sheet with its files: ``trial.path(stream)`` gives the file of
            ``"ahrs"``, ``"head_imu"``, ``"load_cell"``, ``"left_insole"``, ``"right_insole"``,
            ``"motion_capture"``; ``trial.direction`` the person's standing direction (rad from the bow)
            (:class:`data_io.synthetic.study.StudyTrial`). A trial folder (``trial.folder``) holding
            `C3D_FILE` is read from it instead of the BVH, the load cell and the insoles
            (`read_c3d_trial`: markers and two force plates on one clock, the plates' stomp for it; no
            insole centres, `ProcessedTrial.plates` instead).
        platform: the survey (``platform.json``): ``deck_height``, ``motion_capture_origin``, ``nav`` (m, ship
            axes, from the AHRS), ``load_cell_rotation_deg``.
        nav: the subject's NAV motion (:func:`nav_motion`), for the clock and a faulty AHRS stretch.
        joint_map: the BVH skeleton's joint names (iPi's by default).
        nav_max_lag: s, a prior on the NAV offset: search only offsets within +-nav_max_lag of 0 (None,
            the default: every offset that puts the AHRS recording inside the NAV logs, as the thesis did).

    Raises:
        DataFormatError: naming the file and field: a recording that does not read, a stomp that is not
            there, an AHRS recording whose place in the NAV is ambiguous or outside it, too little overlap.
    """
    label = name or f"{getattr(trial, 'subject', '?')} trial {getattr(trial, 'trial', '?')}"
    if nav_max_lag is not None:
        check_parameter(nav_max_lag, "nav_max_lag", 0.0, TIME_LIMIT, "s")
    try:
        origin = np.array(platform["motion_capture_origin"], float)
        deck = float(platform["deck_height"])
        cell_rotation = float(platform.get("load_cell_rotation_deg", 135.0))
    except (KeyError, TypeError, ValueError) as error:
        raise DataFormatError(f"{label}: the platform survey lacks {error}", field="platform",
                              expected="deck_height, motion_capture_origin (m, from the AHRS)") from None
    ahrs = read_ahrs_csv(trial.path("ahrs"))
    fault = faulty_samples(ahrs.specific_force, ahrs.sample_rate)
    ship = process_ahrs(ahrs, heading_reference="mean")
    head = read_head_imu_csv(trial.path("head_imu"))
    lab = c3d_file(trial.folder) if hasattr(trial, "folder") else None
    plates = None
    if lab is None:
        cell_raw = read_load_cell_csv(trial.path("load_cell"))
        left = read_tekscan_ascii(trial.path("left_insole"))
        right = read_tekscan_ascii(trial.path("right_insole"))
        capture = read_bvh(trial.path("motion_capture"), length_unit=IPI_LENGTH_UNIT)
        kinematics = to_model_axes(forward_kinematics(capture))
        capture_own_time, capture_rate = capture.time, capture.sample_rate
    else:  # markers and force plates on one clock, the lab's axes the ship's (read_c3d_trial)
        capture_own_time, capture_rate, kinematics, cell_raw, left, right, plates, joint_map = read_c3d_trial(
            lab, origin, label=label)
        cell_rotation = 0.0
    left_total, right_total = left.total(), right.total()
    paths = {"motion_capture": lab, "load_cell": lab, "left_insole": lab, "right_insole": lab} if lab else {}

    def path_of(stream):
        return paths.get(stream) or trial.path(stream)
    # clocks: foot stomps (section 2.13.1), NAV by cross-correlation (section 3.2.2)
    def stomp(stream, values, time, kind, exclude=None):
        try:
            return detect_stomp(values, time, kind=kind, exclude=exclude)
        except ValueError as error:  # name the file: a study has dozens
            raise DataFormatError(f"{label}: {_cause(error)}", file=path_of(stream), field="stomp",
                                  expected="the foot stomp that opens every trial (thesis section 2.13.1)") from None

    # a step's landing is as sharp as the stomp's in the BVH: the stomp is not where a foot moves across the deck
    own_feet = [kinematics.position(joint_map.resolve(name)) for name in ("LFoot", "RFoot")]
    own_steps = stepping_events(capture_own_time, own_feet[0], own_feet[1])  # the BVH's clock
    stomps = {"load_cell": stomp("load_cell", cell_raw.force[:, 2], cell_raw.time, LOAD_CELL_VERTICAL_FORCE),
              "left_insole": stomp("left_insole", left_total, left.time, INSOLE_TOTAL_FORCE),
              "motion_capture": stomp("motion_capture", own_feet[0][:, 2], capture_own_time, FOOT_HEIGHT,
                                      exclude=stepping_mask(capture_own_time, own_steps, margin=STOMP_STEP_MARGIN))}
    head_stomp = stomp("head_imu", head.vertical_acceleration, head.time, HEAD_IMU_VERTICAL_ACCELERATION)
    offsets = dict(offsets_to_ahrs_clock(head_stomp, stomps))
    offsets["right_insole"] = offsets["left_insole"]  # one Tekscan system, one clock
    if lab is not None:  # one C3D, one clock: the plates' stomp (the sharpest) for the markers too
        offsets = {**offsets, "motion_capture": offsets["load_cell"], "left_insole": offsets["load_cell"],
                   "right_insole": offsets["load_cell"]}
    nav_offset = float("nan")
    if nav is not None:  # the faulty stretch cut out: a gap, which the correlation leaves out
        good = ShipMotion(ship.time[~fault], ship.angles[~fault], ship.angular_velocity[~fault],
                          ship.angular_acceleration[~fault], ship.acceleration[~fault])
        try:
            nav_offset = align_to_reference(good, nav, max_lag=nav_max_lag).offset
        except ValueError as error:  # ambiguous, or outside the NAV: name the file whose clock it is
            raise DataFormatError(f"{label}: its clock cannot be placed on the NAV's: {_cause(error)}",
                                  file=trial.path("ahrs"), field="time",
                                  expected="one clear match of its roll, pitch and rates in the subject's NAV "
                                           "logs (thesis section 3.2.2)") from None
    ship = _splice_nav(ship, fault, nav, nav_offset)
    # motion capture in ship axes from the AHRS (eqs. 3.11-3.13, Table 5.1)
    coms = centers_of_mass(kinematics, joint_map)
    joints = {joint: kinematics.position(joint) + origin for joint in kinematics.names}
    link_coms = np.asarray(coms.link_positions) + origin
    whole = np.asarray(coms.whole_body) + origin
    body_com = center_of_mass_kinematics(whole, capture_rate)
    ankles = np.stack([joints[joint_map.resolve("LFoot")], joints[joint_map.resolve("RFoot")]], axis=1)
    shift = offsets["motion_capture"]
    capture_time = capture_own_time + shift
    steps = tuple(replace(e, start=e.start + shift, stop=e.stop + shift, time=e.time + shift) for e in own_steps)
    # the samples fit for the mass estimate and the insole calibration, on the AHRS's samples
    cell = to_model_frame(cell_raw, degrees=cell_rotation)
    t = ship.time
    own_bvh, own_cell = t - offsets["motion_capture"], t - offsets["load_cell"]
    inside = ((own_bvh > capture_own_time[0] + EDGE) & (own_bvh < capture_own_time[-1] - EDGE)
              & (own_cell > cell.time[0] + EDGE) & (own_cell < cell.time[-1] - EDGE))
    keep = inside & (np.abs(t - head_stomp.time) > STOMP_MARGIN) & ~fault
    # and away from the steps (ProcessedTrial.capture_inside): a swinging foot's load is on the other foot
    stepping = stepping_mask(capture_time, steps, margin=STEP_MARGIN)
    near_step = np.interp(t, capture_time, stepping.astype(float)) != 0.0  # at the AHRS's samples
    keep &= ~near_step
    if np.count_nonzero(keep) < 10 * ahrs.sample_rate:
        rate = ahrs.sample_rate
        stepped = np.count_nonzero(inside & near_step)
        raise DataFormatError(
            f"{label}: only {np.count_nonzero(keep) / rate:.1f} s of the AHRS's samples have every recording, "
            f"the person standing on both feet, away from the stomp and the ends ({np.count_nonzero(inside) / rate:.1f} "
            f"s overlap; of those, {np.count_nonzero(inside & fault) / rate:.1f} s are the AHRS's faulty stretch "
            f"and {stepped / rate:.1f} s within {STEP_MARGIN} s of the {len(steps)} steps in the motion capture): "
            "too little to estimate the mass and calibrate the insoles", field="time",
            expected="at least 10 s of standing on both feet with every recording running")

    def at(series, times=own_bvh[keep]):
        return CubicSpline(capture_own_time, series, axis=0)(times)

    feet = [lowpass(ankles[:, k], capture_rate, COM_CUTOFFS.position) for k in range(2)]
    foot = [at(f) for f in feet]
    for f in foot:
        f[:, 2] = deck
    band = LOAD_CELL_CUTOFFS.force_z
    insole_time = t[keep] - offsets["left_insole"]
    mass_samples = MassSamples(
        ship=ShipMotion(t[keep], ship.angles[keep], ship.angular_velocity[keep], ship.angular_acceleration[keep],
                        ship.acceleration[keep]),
        com=at(body_com.position), com_velocity=at(body_com.velocity), com_acceleration=at(body_com.acceleration),
        left_force=resample_load_cell(cell, t[inside], offset=offsets["load_cell"]).force[keep[inside]],
        left_foot=foot[0], right_foot=foot[1],
        left_insole=np.interp(insole_time, left.time, lowpass(left_total, left.sample_rate, band)),
        right_insole=np.interp(insole_time, right.time, lowpass(right_total, right.sample_rate, band)),
        left_load=np.interp(t[keep], cell.time + offsets["load_cell"], lowpass(cell.force[:, 2], cell.sample_rate,
                                                                               band)))
    centres = {"left_insole": None, "right_insole": None}  # a C3D's plates have no insole centres
    outlines = {"left_insole": None, "right_insole": None}
    for stream, recording in (("left_insole", left), ("right_insole", right)) if lab is None else ():
        try:
            centres[stream], outlines[stream] = _insole_centre_and_outline(recording, stream.split("_")[0])
        except DataFormatError as error:  # an insole that never read a load: name its file
            raise DataFormatError(f"{label}: {error}", file=trial.path(stream), field="values",
                                  expected="an insole loaded in some frame (thesis section 3.4.4)") from None
    return ProcessedTrial(
        name=label, direction=float(trial.direction), deck_height=deck, offsets=offsets,
        nav_offset=nav_offset, stomp_time=float(head_stomp.time), ship=ship, fault=fault, capture_time=capture_time,
        capture_rate=capture_rate,
        joints=joints, link_coms=link_coms, body_com=body_com, ankles=ankles, steps=steps, load_cell=cell,
        left_insole_total=left_total, right_insole_total=right_total, insole_time=left.time,
        mass_samples=mass_samples, left_insole_centre=centres["left_insole"], right_insole_centre=centres["right_insole"],
        plates=plates,
        left_insole_outline=outlines["left_insole"], right_insole_outline=outlines["right_insole"])


def _insole_centre_and_outline(recording, side: str) -> tuple[ForceCentre, np.ndarray]:
    """:func:`insole_centre` and the insole's outline polygon (P, 2) m in its foot frame (x to the toe, y left,
    from the ankle; :func:`data_io.analysis.insole_footprint.insole_outline`), from the one footprint."""
    filled = fill_convex_hull(insole_mask(recording))
    ankle = estimate_ankle_location(filled)
    centres = sensel_centres(recording.shape, ankle, recording.row_spacing, recording.col_spacing)
    outline = insole_outline(filled, ankle, recording.row_spacing, recording.col_spacing, side=side).polygon
    return force_centre(suppress_stuck_sensels(recording.values), centres), outline


def insole_centre(recording) -> ForceCentre:
    """One insole's centre of force in its foot frame, every frame (thesis sections 3.4.4-3.4.6).

    The trial's own footprint (the OR of its active sensels, hull filled), the
    ankle placed in it by :func:`data_io.analysis.insole_footprint.estimate_ankle_location`,
    stuck sensels smoothed, then the value-weighted mean sensel centre;
    unloaded frames are flagged (``loaded``) and NaN.
    """
    filled = fill_convex_hull(insole_mask(recording))
    ankle = estimate_ankle_location(filled)
    centres = sensel_centres(recording.shape, ankle, recording.row_spacing, recording.col_spacing)
    return force_centre(suppress_stuck_sensels(recording.values), centres)
