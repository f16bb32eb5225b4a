"""What each sea-trial instrument records of a simulated person on a moving ship (thesis chapter 3).

Each function takes the truth (ship motion from its harmonics, the model's
body motion and deck reaction) at the instrument's own sample instants on the
true clock and returns the instrument's recording in SI, in the instrument's
axes, with its own noise; the files are written by the instruments' modules
(:mod:`data_io.instruments`), which convert units at the file boundary. The
models are frozen dataclasses, one per instrument, every number with its
unit and source; :class:`InstrumentModels` holds them all.

- Ship AHRS (thesis section 3.2.1, :func:`ahrs_reading`): Crossbow AHRS400 at
  the platform corner, 100 Hz; ZYX Euler angles of its axes A (X forward,
  Y starboard, Z down) in north-east-down, yaw the magnetic heading (true
  heading minus the declination); gyros ``w_NA_A``; accelerometers the
  specific force (gravity included). The attitude in the seakeeping frame 0
  (X along the mean heading psi_0, Y left, Z up) is ``R_0S`` of the ship's
  Bryant angles; ``R_NA = Rz(psi_0) T R_0S T`` with ``T = diag(1, -1, -1)``
  (eqs. 3.3-3.4 inverted); ZYX angles from it by :func:`zyx_euler`. Noise:
  white, plus a constant bias per recording on gyros and accelerometers. A
  faulty stretch (Figure 3.8, :class:`AhrsFault`) freezes the accelerometers
  and adds full-scale spikes; angles and gyros stay good (the thesis
  cross-correlated their angles with the NAV's).
- NAV unit (section 3.2.2, :func:`nav_reading`): a Seapath-like attitude
  and heave sensor elsewhere in the laboratory, 10 Hz, logged in NMEA
  ``$PSXN,23`` (:func:`data_io.instruments.seapath.write_seapath_log`) on its
  own clock, logged continuously over the session (and a few minutes either
  side) in files split at 20-minute windows; true heading; heave positive down.
- Head IMU (section 3.2.3, :func:`head_imu_reading`): Xsens on the helmet
  (a point and a mounting orientation fixed in the head link, both unknown
  to the processing), 100 Hz on the AHRS's clock; specific force and
  angular velocity of the helmet in its own axes; the stomp's impact as a
  pulse on its Z axis (Figure 3.11).
- Load cell (section 3.4.1, :func:`load_cell_reading`): ATI six-axis under
  the left foot, 100 Hz, its frame turned 135 deg about Z from the ship's
  (eqs. 3.14-3.15); the left foot's deck reaction and its moment about the
  cell's origin; noise and a small zero offset per recording.
- Insoles (sections 3.4.3-3.4.6, :func:`insole_reading`): Tekscan F-Scan,
  60 x 21 sensels, 100 Hz, uncalibrated raw counts (``scale`` counts per N of
  the summed reading and an ``offset``, per insole and trial), optionally
  each sensel's own sensitivity (a fixed pattern of the insole), a few stuck
  sensels that always read high (the thesis' smoothing of section 3.4.6,
  :func:`data_io.analysis.insole_force_centre.suppress_stuck_sensels`,
  handles them), whole counts and 8-bit saturation.
- The foot stomp (section 2.13.1, :class:`Stomp`): the left foot unloads,
  lifts (the motion capture sees it), and lands at the stomp instant with an
  impact; the load cell and the left insole see the impact force, the right
  insole the load the left foot gave up, the head IMU a pulse. All peak at
  the stomp instant, so that each recording's stomp time is the one event.

Frames: the ship frame S (X bow, Y port, Z up; ``diagrams.parameters``),
the person frame P and the link frames as in
:mod:`data_io.synthetic.body_motion`; SI units throughout.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np
from scipy.interpolate import CubicSpline

from data_io.analysis.insole_footprint import AnkleLocation, sensel_centres
from data_io.filtering import central_difference
from data_io.frames import point_acceleration, rotation_about_z
from data_io.instruments.head_imu import HeadImuRecording
from data_io.instruments.load_cell import LoadCellRecording
from data_io.instruments.ship_imu import T_AHRS, AhrsRecording, G_TO_METRES_PER_SECOND_SQUARED
from data_io.instruments.tekscan import F_SCAN_SPACING, InsoleRecording
from data_io.kinematics import bryant_rotation
from data_io.ship_motion import ShipMotion
from data_io.synthetic.insoles import synthetic_footprint, synthetic_insole_recording
from data_io.synthetic.load_cell import synthetic_load_cell_recording
from data_io.synthetic.stepping import load_transfer

__all__ = [
    "CENTRE_MARGIN",
    "AhrsFault",
    "AhrsModel",
    "HeadImuModel",
    "InsoleCalibration",
    "InsoleModel",
    "InstrumentModels",
    "LoadCellModel",
    "NavModel",
    "Stomp",
    "StompModel",
    "ahrs_reading",
    "angular_velocity_in_body",
    "draw_insole_calibration",
    "draw_stuck_sensels",
    "head_imu_reading",
    "insole_footprint",
    "insole_reading",
    "load_cell_reading",
    "nav_reading",
    "zyx_euler",
]

_G = G_TO_METRES_PER_SECOND_SQUARED  # m/s^2 per g
CENTRE_MARGIN = 0.25  # of the footprint's length (width) kept between an insole's centre of force and its edges


# ---------------------------------------------------------------------------
# Models
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class AhrsModel:
    """Crossbow AHRS400 on the platform (thesis section 3.2.1)."""

    sample_rate: float = 100.0  # Hz, the sea trial's logging rate
    angle_noise: float = np.radians(0.05)  # rad RMS, white (AHRS400 resolution < 0.1 deg)
    rate_noise: float = np.radians(0.05)  # rad/s RMS, white
    rate_bias: float = np.radians(0.05)  # rad/s, SD of the constant gyro bias of a recording
    acceleration_noise: float = 0.002 * _G  # m/s^2 RMS, white (2 mg)
    acceleration_bias: float = 0.002 * _G  # m/s^2, SD of the constant accelerometer bias (2 mg)
    declination: float = np.radians(-17.9)  # rad, east positive: off Halifax in 2012, about 17.9 deg W
    fault_spike: float = 2.0 * _G  # m/s^2, the full-scale spikes of a faulty stretch
    fault_spike_rate: float = 3.0  # spikes per second in a faulty stretch


@dataclass(frozen=True)
class NavModel:
    """The NAV unit (thesis section 3.2.2): attitude and heave in NMEA $PSXN,23 on its own clock."""

    sample_rate: float = 10.0  # Hz
    angle_noise: float = np.radians(0.01)  # rad RMS
    heave_noise: float = 0.005  # m RMS
    stamp_jitter: float = 0.002  # s RMS, the logger's time stamps
    file_duration: float = 1200.0  # s: continuous 20-minute files (thesis section 3.2.2)
    logged_margin: float = 180.0  # s logged before a session's start and after its end


@dataclass(frozen=True)
class HeadImuModel:
    """Xsens on the helmet (thesis section 3.2.3)."""

    sample_rate: float = 100.0  # Hz, recorded with the AHRS by one program
    acceleration_noise: float = 0.03  # m/s^2 RMS, white
    rate_noise: float = 0.005  # rad/s RMS, white
    acceleration_bias: float = 0.05  # m/s^2, SD of a constant bias per recording
    rate_bias: float = 0.005  # rad/s, SD of a constant bias per recording
    mount_tilt: float = np.radians(8.0)  # rad, SD of the helmet's roll and pitch on the head
    mount_yaw: float = np.radians(10.0)  # rad, SD of its yaw
    mount_above_head: float = 0.04  # m, the sensor above the top of the head


@dataclass(frozen=True)
class LoadCellModel:
    """ATI six-axis load cell under the left foot (thesis section 3.4.1)."""

    sample_rate: float = 100.0  # Hz (1000 Hz averaged to 100 Hz)
    force_noise: float = 0.3  # N RMS per axis
    moment_noise: float = 0.02  # N m RMS per axis
    force_bias: float = 0.5  # N, SD of a zero offset per axis and recording
    depth: float = 0.012  # m, the cell's origin below the plate's top (the deck)


@dataclass(frozen=True)
class InsoleModel:
    """Tekscan F-Scan insoles, uncalibrated (thesis sections 3.4.3-3.4.6)."""

    sample_rate: float = 100.0  # Hz
    # counts per N of the summed reading, uniform per insole: low enough that a heel's peak stays below
    # saturation standing (the stomp's impact saturates), high enough that whole counts keep the summed reading
    # linear in the load to 0.5 %
    scale: tuple[float, float] = (12.0, 20.0)
    trial_drift: float = 0.03  # relative SD of the scale from trial to trial
    offset: tuple[float, float] = (100.0, 600.0)  # counts of the summed reading, uniform per trial: whole counts
    # of baseline on sensels of the footprint (a sub-count offset on every sensel would bend the line when rounded)
    # relative SD of each sensel's sensitivity, a fixed pattern per insole; 0 by default: Tekscan's equilibration
    # removes most of it, and what is left, moving with the centre of force, bends the calibration line (2 % in
    # a 90-deg trial, whose left-foot load varies by 10 %, already moves its slope by 3 %)
    sensel_gain_spread: float = 0.0
    noise: float = 0.0  # counts RMS per loaded sensel and frame, white (a steady load reads steady counts)
    stuck_sensels: tuple[int, int] = (2, 4)  # how many sensels always read high, per insole
    stuck_value: tuple[float, float] = (180.0, 250.0)  # counts
    saturation: float = 255.0  # counts: 8-bit sensels


@dataclass(frozen=True)
class StompModel:
    """The foot stomp at the start of each trial (thesis section 2.13.1)."""

    delay: tuple[float, float] = (2.0, 5.0)  # s after the last recording has started, uniform
    lift_height: tuple[float, float] = (0.04, 0.08)  # m, the left ankle's highest lift
    rise: float = 0.35  # s, lifting
    fall: float = 0.15  # s, driving the foot down (constant downward acceleration)
    unload: float = 0.10  # s, the left foot's load moving to the right foot before the lift
    reload: float = 0.10  # s, and back after the landing
    impact_peak: tuple[float, float] = (3.0, 4.0)  # x body weight, the impact's extra force (a stamp: 2-4 bw)
    impact_duration: float = 0.05  # s, a half sine centred on the stomp instant
    head_peak: tuple[float, float] = (6.0, 12.0)  # m/s^2, the helmet's vertical pulse
    head_width: float = 0.02  # s, SD of that Gaussian pulse


@dataclass(frozen=True)
class InstrumentModels:
    """Every instrument's model (the defaults are the sea trial's instruments)."""

    ahrs: AhrsModel = field(default_factory=AhrsModel)
    nav: NavModel = field(default_factory=NavModel)
    head_imu: HeadImuModel = field(default_factory=HeadImuModel)
    load_cell: LoadCellModel = field(default_factory=LoadCellModel)
    insole: InsoleModel = field(default_factory=InsoleModel)
    stomp: StompModel = field(default_factory=StompModel)


# ---------------------------------------------------------------------------
# Kinematics helpers
# ---------------------------------------------------------------------------


def zyx_euler(R: np.ndarray) -> np.ndarray:
    """(..., 3) rad ``(phi, theta, psi)`` with ``R = Rz(psi) Ry(theta) Rx(phi)``: the AHRS's angles of ``R_NA``.

    The inverse of ``data_io.instruments.ship_imu.ahrs_rotation_matrix`` (which
    is ``R_NA^T``): ``theta = -asin(R[2, 0])``, ``phi = atan2(R[2, 1], R[2, 2])``,
    ``psi = atan2(R[1, 0], R[0, 0])``.
    """
    R = np.asarray(R, dtype=float)
    theta = -np.arcsin(np.clip(R[..., 2, 0], -1.0, 1.0))
    phi = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    psi = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    return np.stack([phi, theta, psi], axis=-1)


def _sensor_attitude(angles: np.ndarray, heading: float) -> np.ndarray:
    """(N, 3) ZYX angles of the AHRS/NAV axes in NED for ship Bryant ``angles`` about mean ``heading``."""
    R_NA = rotation_about_z(heading) @ T_AHRS @ bryant_rotation(angles) @ T_AHRS
    euler = zyx_euler(R_NA)
    euler[:, 2] = np.mod(euler[:, 2], 2 * np.pi)
    return euler


def angular_velocity_in_body(R: np.ndarray, h: float) -> np.ndarray:
    """(N, 3) rad/s, ``w`` with ``[w]x = R^T dR/dt`` for rotations R (N, 3, 3) at interval h (O(h^4) differences)."""
    dR = central_difference(np.asarray(R).reshape(len(R), 9), h).reshape(-1, 3, 3)
    W = np.swapaxes(R, 1, 2) @ dR
    return 0.5 * np.stack([W[:, 2, 1] - W[:, 1, 2], W[:, 0, 2] - W[:, 2, 0], W[:, 1, 0] - W[:, 0, 1]], axis=1)


def _white(rng, shape, rms):
    return rms * rng.standard_normal(shape) if rms > 0 else np.zeros(shape)


# ---------------------------------------------------------------------------
# Ship sensors
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class AhrsFault:
    """A stretch of faulty accelerometer data (Figure 3.8), on the AHRS's own clock.

    Attributes:
        start: s, first faulty sample's time (own clock).
        duration: s.
    """

    start: float
    duration: float

    def mask(self, time: np.ndarray) -> np.ndarray:
        return (time >= self.start) & (time < self.start + self.duration)


def ahrs_reading(ship: ShipMotion, own_time: np.ndarray, heading: float, model: AhrsModel,
                 rng: np.random.Generator, *, fault: AhrsFault | None = None) -> AhrsRecording:
    """The AHRS's recording of ``ship`` (the motion at its location, at its sample instants).

    Args:
        ship: Ship motion at the AHRS, one sample per recording sample (true clock).
        own_time: (N,) s, the same instants on the AHRS's clock.
        heading: rad, the ship's mean true heading (the seakeeping frame's X).
        model: Noise and declination.
        rng: Random generator.
        fault: A faulty stretch of the accelerometers, or None.
    """
    n = len(ship)
    euler = _sensor_attitude(ship.angles, heading)
    euler[:, 2] = np.mod(euler[:, 2] - model.declination, 2 * np.pi)  # magnetic heading
    euler = euler + _white(rng, (n, 3), model.angle_noise)
    euler[:, 2] = np.mod(euler[:, 2], 2 * np.pi)
    rate = ship.angular_velocity @ T_AHRS.T + _white(rng, 3, model.rate_bias) + _white(rng, (n, 3), model.rate_noise)
    force = (ship.specific_force @ T_AHRS.T + _white(rng, 3, model.acceleration_bias)
             + _white(rng, (n, 3), model.acceleration_noise))
    if fault is not None:
        bad = np.flatnonzero(fault.mask(np.asarray(own_time)))
        if bad.size:
            force[bad] = force[bad[0]]
            spikes = bad[rng.uniform(size=bad.size) < model.fault_spike_rate / model.sample_rate]
            force[spikes, rng.integers(0, 3, spikes.size)] = model.fault_spike * rng.choice([-1.0, 1.0], spikes.size)
    return AhrsRecording(own_time, euler, rate, force)


def nav_reading(angles: np.ndarray, point_height: np.ndarray, heading: float, model: NavModel,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(roll, pitch, heading, heave) the NAV logs: rad, rad, rad true, m positive down.

    Args:
        angles: (N, 3) rad, the ship's Bryant angles at the NAV's samples.
        point_height: (N,) m, the NAV location's height in the seakeeping frame.
        heading: rad, the ship's mean true heading.
    """
    n = len(angles)
    euler = _sensor_attitude(angles, heading) + _white(rng, (n, 3), model.angle_noise)
    heave = -(point_height - point_height.mean()) + _white(rng, n, model.heave_noise)
    return euler[:, 0], euler[:, 1], np.mod(euler[:, 2], 2 * np.pi), heave


# ---------------------------------------------------------------------------
# The stomp
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Stomp:
    """One stomp (module docstring): its instant on the true clock and its sizes.

    Attributes:
        time: s, the landing (every recording's stomp peak).
        lift_height: m.
        impact_peak: N, the impact's extra force at its peak.
        head_peak: m/s^2.
        model: The profile's durations.
    """

    time: float
    lift_height: float
    impact_peak: float
    head_peak: float
    model: StompModel = field(default_factory=StompModel)

    @property
    def window(self) -> tuple[float, float]:
        """(start, end) s, true clock: where the stomp changes any recording."""
        m = self.model
        return (self.time - m.fall - m.rise - m.unload, self.time + 0.5 * m.impact_duration + m.reload + 0.05)

    def lift(self, t: np.ndarray) -> np.ndarray:
        """(N,) m: the left ankle's lift; smooth rise, then a constant-acceleration drive down to 0 at ``time``."""
        t = np.asarray(t, dtype=float)
        m = self.model
        up_start, down_start = self.time - m.fall - m.rise, self.time - m.fall
        out = np.zeros(t.shape)
        rising = (t >= up_start) & (t < down_start)
        out[rising] = 0.5 * self.lift_height * (1.0 - np.cos(np.pi * (t[rising] - up_start) / m.rise))
        falling = (t >= down_start) & (t < self.time)
        out[falling] = self.lift_height * (1.0 - ((t[falling] - down_start) / m.fall) ** 2)
        return out

    def unloaded(self, t: np.ndarray) -> np.ndarray:
        """(N,) 0..1: the share of the left foot's load carried by the right foot."""
        m = self.model
        return load_transfer(t, self.time - m.fall - m.rise, self.time - 0.5 * m.impact_duration, m.unload, m.reload)

    def impact(self, t: np.ndarray) -> np.ndarray:
        """(N,) N: the landing's extra normal force on the left foot, a half sine peaking at ``time``."""
        t = np.asarray(t, dtype=float)
        d = self.model.impact_duration
        u = (t - self.time) / d + 0.5
        return np.where((u > 0) & (u < 1), self.impact_peak * np.sin(np.pi * np.clip(u, 0, 1)), 0.0)

    def head_pulse(self, t: np.ndarray) -> np.ndarray:
        """(N,) m/s^2: the helmet's vertical pulse, a Gaussian peaking at ``time``."""
        t = np.asarray(t, dtype=float)
        return self.head_peak * np.exp(-0.5 * ((t - self.time) / self.model.head_width) ** 2)


# ---------------------------------------------------------------------------
# Body sensors
# ---------------------------------------------------------------------------


def _spline(time: np.ndarray, values: np.ndarray):
    return CubicSpline(time, values, axis=0)


def head_imu_reading(
    grid_time: np.ndarray,
    position: np.ndarray,
    rotation: np.ndarray,
    origin: np.ndarray,
    ship_at_origin: ShipMotion,
    own_time: np.ndarray,
    model: HeadImuModel,
    rng: np.random.Generator,
    *,
    stomp: Stomp | None = None,
) -> HeadImuRecording:
    """The helmet IMU's recording (module docstring).

    Args:
        grid_time: (M,) s, uniform true-clock grid of the body motion (the simulation's output).
        position: (M, 3) m, the sensor point in S on that grid.
        rotation: (M, 3, 3) ``R_S,H`` of the sensor's axes on that grid.
        origin: (3,) m, the point of S where ``ship_at_origin`` is given (O).
        ship_at_origin: Ship motion at ``origin`` at the IMU's samples (true clock).
        own_time: (N,) s, the IMU's samples on its (the AHRS's) clock.
        stomp: The stomp, or None.
    """
    h = float(grid_time[1] - grid_time[0])
    velocity = central_difference(position, h)
    acceleration = central_difference(velocity, h)
    omega_rel = angular_velocity_in_body(rotation, h)  # of H relative to S, in H
    t = ship_at_origin.time
    p, v, a = (_spline(grid_time, x)(t) for x in (position, velocity, acceleration))
    R = _spline(grid_time, rotation.reshape(-1, 9))(t).reshape(-1, 3, 3)
    w_rel = _spline(grid_time, omega_rel)(t)
    w, alpha = ship_at_origin.angular_velocity, ship_at_origin.angular_acceleration
    r = p - np.asarray(origin, dtype=float)
    # specific force at the point, S: a_O + alpha x r + w x (w x r) + 2 w x v_rel + a_rel - g
    f_S = point_acceleration(ship_at_origin.specific_force, alpha, w, r, relative_velocity=v, relative_acceleration=a)
    f_H = np.einsum("nji,nj->ni", R, f_S)
    w_H = np.einsum("nji,nj->ni", R, w) + w_rel
    n = len(t)
    f_H = f_H + _white(rng, 3, model.acceleration_bias) + _white(rng, (n, 3), model.acceleration_noise)
    w_H = w_H + _white(rng, 3, model.rate_bias) + _white(rng, (n, 3), model.rate_noise)
    if stomp is not None:
        f_H[:, 2] += stomp.head_pulse(t)
    return HeadImuRecording(own_time, f_H, w_H)


def load_cell_reading(
    true_time: np.ndarray,
    own_time: np.ndarray,
    force: np.ndarray,
    centre: np.ndarray,
    free_moment: np.ndarray,
    cell_origin: np.ndarray,
    model: LoadCellModel,
    rng: np.random.Generator,
    *,
    rotation_degrees: float,
    stomp: Stomp | None = None,
) -> LoadCellRecording:
    """The load cell's instrument-frame recording of the left foot's deck reaction.

    Args:
        true_time, own_time: (N,) s, the samples on the true and the cell's clock.
        force: (N, 3) N, left foot's reaction at the samples, S.
        centre: (N, 3) m, its centre of pressure on the deck, S.
        free_moment: (N,) N m, about the deck normal.
        cell_origin: (3,) m, the cell's origin in S.
        rotation_degrees: the instrument frame from S about Z (135, eq. 3.15).
        stomp: The stomp, or None.
    """
    force = np.array(force, dtype=float)
    if stomp is not None:
        keep = 1.0 - stomp.unloaded(true_time)
        force *= keep[:, None]
        free_moment = free_moment * keep
        force[:, 2] += stomp.impact(true_time)
    moment = np.cross(centre - np.asarray(cell_origin, dtype=float), force)
    moment[:, 2] += free_moment
    bias = _white(rng, 3, model.force_bias)
    recording = synthetic_load_cell_recording(own_time, force + bias, moment, force_noise=model.force_noise,
                                              moment_noise=model.moment_noise, rng=rng, degrees=rotation_degrees)
    return recording


def insole_footprint(foot_length: float, foot_width: float, ankle_from_heel: float,
                     ) -> tuple[np.ndarray, np.ndarray, AnkleLocation]:
    """(insole, footprint, ankle): the trimmed insole and loaded footprint masks
    (:func:`data_io.synthetic.insoles.synthetic_footprint`) and the ankle's grid location.

    The footprint starts two rows from the toe end of the grid; the ankle is
    ``ankle_from_heel`` of the foot length in front of the heel, on the middle column.
    """
    insole, footprint = synthetic_footprint(foot_length=foot_length, foot_width=foot_width)
    row = 2.0 + (1.0 - ankle_from_heel) * foot_length / F_SCAN_SPACING
    col = 0.5 * (footprint.shape[1] - 1)
    return insole, footprint, AnkleLocation(row=float(row), col=float(col))


@dataclass(frozen=True)
class InsoleCalibration:
    """One insole's truth in one trial: ``summed reading = scale * normal force + offset + stuck``."""

    scale: float  # counts per N
    offset: float  # counts: whole counts of baseline on sensels of the footprint
    stuck: tuple[tuple[int, int, float], ...]  # (row, col, counts) of the stuck sensels


@numba.njit(cache=True)
def _tilted_frames(base, points, force, target, out):
    """Sensel weights ``base * exp(a . p)`` normalised, times ``force``, with ``a`` solved per frame.

    The exponential tilt of :func:`data_io.synthetic.insoles.synthetic_insole_recording`
    (its mean moves monotonically with ``a``; Newton on ``a`` with the tilted
    covariance as the Jacobian), compiled and warm-started from the previous
    frame, so a 6-minute recording takes a second.

    base: (S,) > 0; points: (S, 2) m; force: (F,) N; target: (F, 2) m; out: (F, S).
    """
    S = base.shape[0]
    a0, a1 = 0.0, 0.0
    weights = np.empty(S)
    for f in range(force.shape[0]):
        for _ in range(25):
            top = -1e300
            for i in range(S):
                e = a0 * points[i, 0] + a1 * points[i, 1]
                weights[i] = e
                if e > top:
                    top = e
            total, m0, m1, s00, s01, s11 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
            for i in range(S):
                w = base[i] * np.exp(weights[i] - top)
                weights[i] = w
                total += w
                m0 += w * points[i, 0]
                m1 += w * points[i, 1]
                s00 += w * points[i, 0] * points[i, 0]
                s01 += w * points[i, 0] * points[i, 1]
                s11 += w * points[i, 1] * points[i, 1]
            m0, m1 = m0 / total, m1 / total
            c00, c01, c11 = s00 / total - m0 * m0, s01 / total - m0 * m1, s11 / total - m1 * m1
            g0, g1 = target[f, 0] - m0, target[f, 1] - m1
            if abs(g0) < 1e-9 and abs(g1) < 1e-9:
                break
            det = c00 * c11 - c01 * c01
            a0 += (c11 * g0 - c01 * g1) / det
            a1 += (c00 * g1 - c01 * g0) / det
        for i in range(S):
            out[f, i] = force[f] * weights[i] / total
    return out


def insole_reading(
    normal_force: np.ndarray,
    centre_in_foot: np.ndarray,
    insole: np.ndarray,
    footprint: np.ndarray,
    ankle: AnkleLocation,
    calibration: InsoleCalibration,
    model: InsoleModel,
    rng: np.random.Generator,
    *,
    sensel_gains: np.ndarray | None = None,
) -> InsoleRecording:
    """An insole's raw recording of a foot's normal force and centre of force (foot frame F, m).

    The pressure model of :func:`data_io.synthetic.insoles.synthetic_insole_recording`
    (its smooth heel-and-forefoot pattern over the footprint, tilted
    exponentially so that the value-weighted centre is the requested one, to
    1e-9 m) times the calibration's ``scale``, each sensel's own sensitivity
    (``sensel_gains``, rows x cols, multiplying its load) and the model's
    per-sensel noise, clipped at zero; the calibration's ``offset`` as whole
    counts of baseline on sensels of the footprint (drawn with ``rng``); then
    the stuck sensels and the 8-bit saturation. Counts are rounded to
    whole numbers when written (``write_tekscan_ascii(..., units="Raw", decimals=0)``).
    A centre beyond :data:`CENTRE_MARGIN` of the footprint's extent from its
    edges is limited to it, axis by axis: the sole cannot push beyond itself,
    and a centre at its very edge would put the whole load on a few sensels
    (the model has no feet: where its centre of pressure leaves them, a
    person would step; the truth counts those samples).
    """
    force = np.clip(np.asarray(normal_force, dtype=float), 0.0, None)
    centre = np.array(centre_in_foot, dtype=float)
    points = sensel_centres(footprint.shape, ankle, F_SCAN_SPACING, F_SCAN_SPACING)[footprint]
    for axis in (0, 1):
        low, high = points[:, axis].min(), points[:, axis].max()
        margin = CENTRE_MARGIN * (high - low)
        np.clip(centre[:, axis], low + margin, high - margin, out=centre[:, axis])
    # the base pattern: the package's synthetic insole at the footprint's middle, one frame of 1 N
    middle = points.mean(axis=0)
    base = synthetic_insole_recording(np.ones(1), middle[None, :], footprint, ankle).values[0][footprint]
    loaded = np.empty((force.size, points.shape[0]))
    _tilted_frames(base, points, force, centre, loaded)
    values = np.zeros((force.size,) + footprint.shape)
    if sensel_gains is not None:
        loaded *= np.asarray(sensel_gains, dtype=float)[footprint]
    reading = calibration.scale * loaded
    if model.noise > 0:
        reading += model.noise * rng.standard_normal(reading.shape)
    np.clip(reading, 0.0, None, out=reading)
    baseline = np.zeros(points.shape[0])
    np.add.at(baseline, rng.integers(0, points.shape[0], int(round(calibration.offset))), 1.0)
    values[:, footprint] = reading + baseline
    for row, col, counts in calibration.stuck:
        values[:, row, col] = counts
    np.clip(values, 0.0, model.saturation, out=values)
    return InsoleRecording(values=values, valid=insole, frame_numbers=1 + np.arange(force.size),
                           seconds_per_frame=1.0 / model.sample_rate, row_spacing=F_SCAN_SPACING,
                           col_spacing=F_SCAN_SPACING, sensel_area=F_SCAN_SPACING**2, unit="raw")


def draw_stuck_sensels(insole: np.ndarray, footprint: np.ndarray, model: InsoleModel,
                       rng: np.random.Generator) -> tuple[tuple[int, int, float], ...]:
    """An insole's stuck sensels: (row, col, counts), on the trimmed insole where the sole does not press.

    Damage at the trimmed edges, in the thesis' words sensels that "always read
    very large erroneous values" (section 3.4.6): a stuck sensel where the
    foot presses would also hide a part of the load that moves with the
    centre of force and bend the calibration line.
    """
    count = int(rng.integers(model.stuck_sensels[0], model.stuck_sensels[1] + 1))
    cells = np.argwhere(np.asarray(insole, bool) & ~np.asarray(footprint, bool))
    if len(cells) < count:
        cells = np.argwhere(insole)
    chosen = cells[rng.choice(len(cells), size=count, replace=False)]
    return tuple((int(r), int(c), float(np.round(rng.uniform(*model.stuck_value)))) for r, c in chosen)


def draw_insole_calibration(scale: float, stuck: tuple, model: InsoleModel,
                            rng: np.random.Generator) -> InsoleCalibration:
    """One trial's calibration of an insole of nominal ``scale`` (counts per N) and stuck sensels ``stuck``."""
    return InsoleCalibration(scale=float(scale * (1.0 + model.trial_drift * rng.standard_normal())),
                             offset=float(rng.uniform(*model.offset)), stuck=tuple(stuck))
