"""Hostile inputs, one by one: each is refused with the package's own error, located.

The catalogue (`catalogue`) is the issue's list made concrete: for each reader, hostile
values in every kind of field (NaN, infinities, 1e400, huge numbers, ``1_0``, Arabic-Indic
digits, hex, empty and malformed numbers), physically impossible values, truncations,
encodings, repeated header lines, deep hierarchies and resource requests; for the writers,
links, folders and values their readers would refuse; for the public functions and the
command line, NaN, infinite, negative and oversized options. Every case must raise a
`DataFormatError` or `ParameterError` (a file reader's naming the file), in bounded time;
``python3 -m tests.test_bad_input_catalogue`` prints the counts per target.
"""

from __future__ import annotations

import dataclasses
import io
import signal
import sys
import time
from contextlib import redirect_stderr, redirect_stdout
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pytest

from data_io.errors import DataFormatError, ParameterError

#: Number-field values no reader may accept.
HOSTILE_NUMBERS = ("nan", "inf", "-inf", "1e400", "1e300", "-1e300", "9.2e17", "1_0", "\u0661\u0660", "0x10",
                   "", "1e", "1.2.3", "--1", "+-1", "1,5")
PACKAGE_ERRORS = (DataFormatError, ParameterError)


@dataclasses.dataclass(frozen=True)
class Case:
    target: str  # the reader, writer or entry point
    name: str
    run: object  # callable raising the package's error
    file: Path | None = None  # a reader's input: the error must name it and it must not change


# ---------------------------------------------------------------------------
# Valid inputs built with the package's own writers
# ---------------------------------------------------------------------------


def ship_motion(duration=12.0, rate=20.0):
    from data_io.sea_state import HarmonicMotion
    harmonic = HarmonicMotion.per_dof(roll=([0.08], [0.7], [0.0]), pitch=([0.03], [0.9], [1.0]),
                                      heave=([0.5], [0.6], [0.3]))
    return harmonic.evaluate(np.arange(int(duration * rate) + 1) / rate)


def capture(frames=12):
    from data_io.instruments.bvh import MotionCapture, Skeleton
    skeleton = Skeleton(names=("Hips", "Spine", "Head", "Head_End"), parents=(-1, 0, 1, 2),
                        offsets=np.array([[0, 0, 0], [0, 0.1, 0], [0, 0.4, 0], [0, 0.2, 0]]),
                        channels=(("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"),
                                  ("Zrotation", "Xrotation", "Yrotation"), ("Zrotation", "Xrotation", "Yrotation"),
                                  ()), end_site=(False, False, False, True))
    t = np.arange(frames)[:, None] / 30.0
    motion = np.hstack([0.01 * np.sin(t), 1.0 + 0.0 * t, 0.02 * t, 0.1 * np.sin(t + np.arange(9) * 0.3)])
    return MotionCapture(skeleton, 1 / 30.0, motion)


def insole(frames=3):
    from data_io.instruments.tekscan import InsoleRecording
    rng = np.random.default_rng(0)
    values = rng.uniform(0.0, 2.0, (frames, 4, 3))
    valid = np.ones((4, 3), bool)
    valid[0, 0] = False
    return InsoleRecording(values=values, valid=valid, frame_numbers=1 + np.arange(frames), seconds_per_frame=0.01,
                           row_spacing=5.08e-3, col_spacing=5.08e-3, sensel_area=5.08e-3**2)


def load_cell(n=120):
    from data_io.instruments.load_cell import LoadCellRecording
    t = np.arange(n) / 100.0
    force = np.column_stack([10 * np.sin(t), 5 * np.cos(t), 400 + 30 * np.sin(3 * t)])
    moment = np.column_stack([2 * np.sin(t), np.cos(t), 0.1 * t])
    return LoadCellRecording(t, force, moment)


SEAPATH_EPOCH = datetime(2014, 8, 1, tzinfo=timezone.utc)


def seapath_arrays(n=30):
    t = 10.0 + np.arange(n) * 1.0
    return (t, np.radians(2 * np.sin(0.3 * t)), np.radians(1.0 * np.cos(0.4 * t)),
            np.radians(218 + 0.5 * np.sin(0.1 * t)), 0.5 * np.sin(0.2 * t))


def write_valid_files(folder: Path) -> dict[str, Path]:
    from data_io.instruments.bvh import write_bvh
    from data_io.instruments.load_cell import write_load_cell_csv
    from data_io.instruments.seapath import write_seapath_log
    from data_io.instruments.tekscan import write_tekscan_ascii
    folder.mkdir(parents=True, exist_ok=True)
    files = {"ship_motion": folder / "motion.csv", "bvh": folder / "clip.bvh", "tekscan": folder / "insole.asf",
             "seapath": folder / "seapath.txt", "load_cell": folder / "load_cell.csv"}
    ship_motion().save_csv(files["ship_motion"], float_format="%.9g")
    write_bvh(files["bvh"], capture(), length_unit=0.01)
    write_tekscan_ascii(files["tekscan"], insole())
    write_seapath_log(files["seapath"], SEAPATH_EPOCH, *seapath_arrays())
    write_load_cell_csv(files["load_cell"], load_cell())
    return files


# ---------------------------------------------------------------------------
# Edits of a valid file
# ---------------------------------------------------------------------------


def _lines(path: Path) -> list[str]:
    return path.read_text(encoding="latin-1").splitlines(keepends=True)


def replace_field(text_lines, line_index, field_index, token, separator):
    """The lines with field ``field_index`` of line ``line_index`` replaced by ``token``."""
    lines = list(text_lines)
    ending = lines[line_index][len(lines[line_index].rstrip("\r\n")):]
    body = lines[line_index].rstrip("\r\n")
    fields = body.split(separator) if separator else body.split()
    fields[field_index] = token
    lines[line_index] = (separator if separator else " ").join(fields) + ending
    return lines


def _nmea_fix(line: str) -> str:
    """Recompute an edited NMEA line's checksum, so that only its value is hostile."""
    from data_io.instruments.seapath import nmea_checksum
    stamp, _, sentence = line.rstrip("\r\n").partition(" ")
    body = sentence[1:].rpartition("*")[0]
    return f"{stamp} ${body}*{nmea_checksum(body):02X}\r\n"


def _reader_cases(files: dict[str, Path], folder: Path) -> list[Case]:
    from data_io.instruments.bvh import read_bvh
    from data_io.instruments.load_cell import read_load_cell_csv
    from data_io.instruments.seapath import read_seapath
    from data_io.instruments.tekscan import read_tekscan_ascii
    from data_io.ship_motion import ShipMotion

    readers = {"ship_motion": ("ShipMotion.load_csv", ShipMotion.load_csv),
               "bvh": ("read_bvh", lambda p: read_bvh(p, length_unit=0.01)),
               "tekscan": ("read_tekscan_ascii", read_tekscan_ascii),
               "seapath": ("read_seapath", read_seapath),
               "load_cell": ("read_load_cell_csv", read_load_cell_csv)}
    cases: list[Case] = []
    counter = iter(range(10**6))

    def add(kind, name, lines_or_bytes):
        target, reader = readers[kind]
        path = folder / f"{kind}_{next(counter)}{files[kind].suffix}"
        data = lines_or_bytes if isinstance(lines_or_bytes, bytes) else "".join(lines_or_bytes).encode("utf-8")
        path.write_bytes(data)
        cases.append(Case(target, name, lambda: reader(path), path))

    # number fields: (kind, line, field, separator, label)
    motion = _lines(files["ship_motion"])
    header = next(i for i, line in enumerate(motion) if not line.startswith("#"))
    fields = [(header + 1, c) for c in range(13)] + [(header + 100, c) for c in (0, 1, 2, 11, 12)]
    for (line, column) in fields:
        for token in HOSTILE_NUMBERS:
            add("ship_motion", f"row {line} column {column} = {token!r}", replace_field(motion, line, column, token, ","))
    bvh = _lines(files["bvh"])
    offset_line = next(i for i, line in enumerate(bvh) if "OFFSET" in line)
    frames_line = next(i for i, line in enumerate(bvh) if line.startswith("Frames:"))
    for token in HOSTILE_NUMBERS:
        if token:
            add("bvh", f"OFFSET = {token!r}", replace_field(bvh, offset_line, 2, token, None))
        add("bvh", f"first frame value = {token!r}", replace_field(bvh, frames_line + 2, 0, token, " "))
        add("bvh", f"rotation value = {token!r}", replace_field(bvh, frames_line + 4, 5, token, " "))
        add("bvh", f"Frame Time = {token!r}", bvh[:frames_line + 1] + [f"Frame Time:\t{token}\n"] + bvh[frames_line + 2:])
        add("bvh", f"Frames = {token!r}", bvh[:frames_line] + [f"Frames:\t{token}\n"] + bvh[frames_line + 1:])
    tek = _lines(files["tekscan"])
    first_frame = next(i for i, line in enumerate(tek) if line.startswith("Frame "))
    for token in HOSTILE_NUMBERS:
        if token.strip():
            add("tekscan", f"sensel = {token!r}", replace_field(tek, first_frame + 2, 1, token, ","))
        for key in ("ROWS", "END_FRAME", "SECONDS_PER_FRAME", "ROW_SPACING"):
            k = next(i for i, line in enumerate(tek) if line.startswith(key + " "))
            unit = " cm" if key == "ROW_SPACING" else ""
            add("tekscan", f"{key} = {token!r}", tek[:k] + [f"{key} {token}{unit}\r\n"] + tek[k + 1:])
    sea = _lines(files["seapath"])
    for token in HOSTILE_NUMBERS + ("500", "-95", "1e6", "400", "-1"):
        for column, name in ((2, "roll"), (3, "pitch"), (4, "heading"), (5, "heave")):
            if token in ("400", "-1") and name != "heading" or token == "" and name == "heave":
                continue
            stamp, _, sentence = sea[3].partition(" ")
            body = sentence[1:].rpartition("*")[0].split(",")
            body[column] = token
            edited = list(sea)
            edited[3] = _nmea_fix(f"{stamp} $" + ",".join(body) + "*00")
            add("seapath", f"{name} = {token!r} (valid checksum)", edited)
    cell = _lines(files["load_cell"])
    first_row = next(i for i, line in enumerate(cell) if line[0].isdigit())
    for token in HOSTILE_NUMBERS:
        for column in range(7):
            add("load_cell", f"column {column} = {token!r}", replace_field(cell, first_row + 5, column, token, ","))
        if token:
            start = next(i for i, line in enumerate(cell) if "start_time_s" in line)
            add("load_cell", f"start_time_s = {token!r}", cell[:start] + [f"# start_time_s = {token}\n"] + cell[start + 1:])

    # truncations, encodings, empty files
    for kind, path in files.items():
        data = path.read_bytes()
        for fraction in (0.0, 0.1, 0.5, 0.93):
            cut = int(fraction * len(data))
            if kind in ("ship_motion", "load_cell", "seapath") and fraction > 0.3:
                continue  # cut at a line end these formats read as a shorter file; mid-line cuts below
            add(kind, f"truncated to {cut} bytes", data[:cut])
        line_cut = data.rfind(b"\n", 0, len(data) // 2)
        add(kind, "cut in the middle of a line", data[:line_cut + 6])
        add(kind, "UTF-16 encoded", data.decode("latin-1").encode("utf-16"))
        add(kind, "binary noise", bytes(range(256)) * 4)
    # repeated header lines, duplicated hierarchy entries
    deck = next(i for i, line in enumerate(motion) if line.startswith("# deck_point_m"))
    add("ship_motion", "repeated deck_point_m", motion[:deck + 1] + ["# deck_point_m = 5.0, 0.0, 0.0\n"] + motion[deck + 1:])
    start = next(i for i, line in enumerate(cell) if "start_time_s" in line)
    add("load_cell", "repeated start_time_s", cell[:start + 1] + ["# start_time_s = 3.0\n"] + cell[start + 1:])
    add("bvh", "second OFFSET in a joint", bvh[:offset_line + 1] + ["\tOFFSET 1 2 3\n"] + bvh[offset_line + 1:])
    channels = next(i for i, line in enumerate(bvh) if "CHANNELS" in line)
    add("bvh", "second CHANNELS in a joint", bvh[:channels + 1] + ["\tCHANNELS 1 Xrotation\n"] + bvh[channels + 1:])
    add("bvh", "CHANNELS count in Arabic-Indic digits",
        bvh[:channels] + [bvh[channels].replace("CHANNELS 6", "CHANNELS \u0666")] + bvh[channels + 1:])
    deep = "HIERARCHY\n" + "".join(f"{'ROOT' if k == 0 else 'JOINT'} J{k}\n{{\nOFFSET 0 1 0\nCHANNELS 1 Xrotation\n"
                                   for k in range(1000)) + "}\n" * 1000 + "MOTION\nFrames: 1\nFrame Time: 0.01\n" + \
        " ".join(["0"] * 1000) + "\n"
    add("bvh", "nested 1,000 deep", deep.encode())
    for key, value in (("END_FRAME", "1000000000"), ("ROWS", "100000"), ("START_FRAME", "-1"),
                       ("MIRROR_ROW", "1"), ("UNITS", "furlongs")):
        k = next((i for i, line in enumerate(tek) if line.startswith(key + " ")), 1)
        add("tekscan", f"{key} {value}", tek[:k] + [f"{key} {value}\r\n"] + tek[k + (1 if tek[k].startswith(key) else 0):])
    # units: acceleration columns holding specific force
    specific = folder / "specific.csv"
    ship_motion().save_csv(specific, include_gravity=True)
    text = specific.read_text().replace("specific_force_", "acceleration_")
    text = "\n".join(line for line in text.splitlines() if not line.startswith("# gravity_m_s2")) + "\n"
    add("ship_motion", "acceleration columns hold specific force (mean a_z = 9.8)", text.encode())
    return cases


def _writer_cases(folder: Path) -> list[Case]:
    from data_io.instruments.bvh import MotionCapture, write_bvh
    from data_io.instruments.load_cell import LoadCellRecording, write_load_cell_csv
    from data_io.instruments.seapath import write_seapath_log
    from data_io.instruments.tekscan import write_tekscan_ascii

    cases = []
    target_file = folder / "existing.txt"
    link = folder / "link.csv"
    if not link.is_symlink():
        link.symlink_to(target_file)
    motion, rec, cell = ship_motion(), insole(), load_cell()
    writers = {
        "ShipMotion.save_csv": lambda path, **kw: motion.save_csv(path, **kw),
        "write_bvh": lambda path, **kw: write_bvh(path, capture(), length_unit=0.01, **kw),
        "write_tekscan_ascii": lambda path, **kw: write_tekscan_ascii(path, rec, **kw),
        "write_load_cell_csv": lambda path, **kw: write_load_cell_csv(path, cell, **kw),
        "write_seapath_log": lambda path, **kw: write_seapath_log(path, SEAPATH_EPOCH, *seapath_arrays(), **kw),
    }
    for name, write in writers.items():
        cases.append(Case(name, "destination is a symbolic link", lambda write=write: write(link)))
        cases.append(Case(name, "destination is a folder", lambda write=write: write(folder)))
    for joint in ("Sp\nine", "Sp ine ", "Sp{ine", "", " Spine", "Sp\tine", "Sp  ine"):
        skeleton = dataclasses.replace(capture().skeleton, names=("Hips", joint, "Head", "Head_End"))
        cases.append(Case("write_bvh", f"joint name {joint!r}", lambda s=skeleton: write_bvh(
            folder / "w.bvh", MotionCapture(s, 1 / 30.0, capture().motion), length_unit=0.01)))
    cases.append(Case("write_bvh", "delimiter ','", lambda: writers["write_bvh"](folder / "w.bvh", delimiter=",")))
    cases.append(Case("write_bvh", "decimals 2.5", lambda: writers["write_bvh"](folder / "w.bvh", decimals=2.5)))
    for header in ({"NOTE": "a\r\nb"}, {"NOTE": "caf\u00e9"}, {"Frame": "7"}, {"MIRROR_COL": "1"}, {"rows:": "4"},
                   {"A B": "1"}, {"NOTE": "\x00"}):
        cases.append(Case("write_tekscan_ascii", f"extra_header {header!r}",
                          lambda h=header: write_tekscan_ascii(folder / "w.asf", rec, extra_header=h)))
    for value in (9.2e17, 1e300, np.inf, -1.0):  # N per sensel: refused before any writer sees it
        cases.append(Case("write_tekscan_ascii", f"a recording with a sensel of {value:g} N",
                          lambda v=value: write_tekscan_ascii(folder / "w.asf", dataclasses.replace(
                              rec, values=np.where(rec.values > 1.5, v, rec.values)), units="Pa", decimals=6)))
    for kw in ({"start_frame": -1}, {"decimals": 7}, {"units": "furlong"}):
        cases.append(Case("write_tekscan_ascii", f"option {kw}", lambda kw=kw: writers["write_tekscan_ascii"](
            folder / "w.asf", **kw)))
    for fmt in ("%.1f", "%.2g", "%d"):
        cases.append(Case("ShipMotion.save_csv", f"float_format {fmt!r} (time collapses)",
                          lambda fmt=fmt: motion.save_csv(folder / "w.csv", float_format=fmt)))
        cases.append(Case("write_load_cell_csv", f"float_format {fmt!r}",
                          lambda fmt=fmt: write_load_cell_csv(folder / "w.csv", cell, float_format=fmt)))
    cases.append(Case("ShipMotion.save_csv", "gravity 9.81 with include_gravity",
                      lambda: motion.save_csv(folder / "w.csv", include_gravity=True, gravity=9.81)))
    cases.append(Case("ShipMotion.save_csv", "a comment with a lone surrogate",
                      lambda: motion.save_csv(folder / "w.csv", comment="\udc80")))
    downward = LoadCellRecording(cell.time, -cell.force, cell.moment)
    cases.append(Case("write_load_cell_csv", "median Fz < 0 (the reader refuses it)",
                      lambda: write_load_cell_csv(folder / "w.csv", downward)))
    t, roll, pitch, heading, heave = seapath_arrays()
    for name, arrays in (("roll 500 deg", (t, np.full(t.size, np.radians(500)), pitch, heading, heave)),
                         ("pitch -95 deg", (t, roll, np.full(t.size, np.radians(-95)), heading, heave)),
                         ("heave 1e6 m", (t, roll, pitch, heading, np.full(t.size, 1e6))),
                         ("time stamps 0.1 us apart", (10 + np.arange(t.size) * 1e-7, roll, pitch, heading, heave)),
                         ("4 records", tuple(a[:4] for a in (t, roll, pitch, heading, heave))),
                         ("NaN roll", (t, np.where(t > 20, np.nan, roll), pitch, heading, heave))):
        cases.append(Case("write_seapath_log", name,
                          lambda a=arrays: write_seapath_log(folder / "w.txt", SEAPATH_EPOCH, *a)))
    return cases


def _entry_point_cases(folder: Path) -> list[Case]:
    from data_io.analysis.base_of_support import foot_to_ship, human_ship_moment
    from data_io.analysis.subject_mass import InertiaRatios, planar_mass_estimate
    from data_io.instruments.ship_imu import AhrsRecording, nav_substitute
    from data_io.frames import GRAVITY
    from data_io.ship_motion import ShipMotion, fill_derivatives
    from data_io.sync import detect_stomp, estimate_time_offset
    from diagrams.parameters import human_like
    from diagrams.sea_trial import IntegratorSettings, simulate_trial
    from diagrams.systems.controllers import SensoryControllerParameters

    motion = ship_motion(duration=3.0, rate=50.0)
    person = human_like()
    cases = []

    def trial(**kw):
        return lambda: simulate_trial(motion, kw.pop("params", person), kw.pop("controller", SensoryControllerParameters()),
                                      **{"duration": 0.2, "engine": "compiled", **kw})

    for value in (np.nan, np.inf, -np.inf, 1e300):
        cases.append(Case("simulate_trial", f"gain {value}", lambda v=value: SensoryControllerParameters(roll_gain=v)))
        cases.append(Case("simulate_trial", f"rate factor {value}", lambda v=value: SensoryControllerParameters(rate_factor=v)))
        cases.append(Case("simulate_trial", f"gravity {value}", lambda v=value: dataclasses.replace(person, gravity=v)))
        cases.append(Case("simulate_trial", f"direction {value}", lambda v=value: dataclasses.replace(person, direction=v)))
        cases.append(Case("simulate_trial", f"initial state {value}", trial(initial_state=np.full(14, value))))
        cases.append(Case("simulate_trial", f"output_rate {value}", trial(output_rate=value)))
        cases.append(Case("simulate_trial", f"duration {value}", trial(duration=value)))
        cases.append(Case("simulate_trial", f"duration {value} (drake)", trial(duration=value, engine="drake")))
        cases.append(Case("simulate_trial", f"fall_angle {value}", trial(fall_angle=value)))
        cases.append(Case("simulate_trial", f"max_wall_time {value}", trial(max_wall_time=-abs(value))))
        cases.append(Case("simulate_trial", f"max_steps {value}", trial(max_steps=-abs(value))))
    for value in (-1, 0, 1.5, 10 ** 13, True):
        cases.append(Case("simulate_trial", f"max_steps {value!r}", trial(max_steps=value)))
    for value in (-1.0, 0.0, 1e7):
        cases.append(Case("simulate_trial", f"output_rate {value}", trial(output_rate=value)))
        cases.append(Case("simulate_trial", f"duration {value}", trial(duration=value)))
    for kw in ({"fall_angle": -0.1}, {"fall_angle": 4.0}, {"initial_state": np.zeros(3)},
               {"integrator": IntegratorSettings(accuracy=0.0)}, {"integrator": IntegratorSettings(max_step=0.0)},
               {"integrator": IntegratorSettings(max_step=1e-12)}, {"integrator": IntegratorSettings(accuracy=np.nan)}):
        cases.append(Case("simulate_trial", f"option {kw}", trial(**kw)))
    cases.append(Case("simulate_trial", "gravity -9.807", lambda: dataclasses.replace(person, gravity=-9.807)))
    cases.append(Case("simulate_trial", "human_like mass 0", lambda: human_like(1.75, 0.0)))
    cases.append(Case("simulate_trial", "human_like height -1", lambda: human_like(-1.0, 78.0)))

    t = np.arange(0.0, 60.0, 0.1)
    x = np.sin(0.7 * t) + 0.3 * np.sin(1.9 * t)
    for step in (0.0, -0.01, 1e-6, np.nan, np.inf, 1e9):
        cases.append(Case("estimate_time_offset", f"step {step}", lambda s=step: estimate_time_offset(t, x, t, x, step=s)))
    for kw in ({"min_overlap": np.nan}, {"min_overlap": 0.0}, {"max_lag": -1.0}, {"ambiguity_ratio": 2.0},
               {"interpolation": "cubic"}):
        cases.append(Case("estimate_time_offset", f"option {kw}", lambda kw=kw: estimate_time_offset(t, x, t, x, **kw)))
    cases.append(Case("detect_stomp", "min_snr nan", lambda: detect_stomp(x, t, min_snr=np.nan)))
    cases.append(Case("nav_substitute", "empty recording time", lambda: nav_substitute(np.array([]), motion, 0.0)))
    cases.append(Case("nav_substitute", "NaN offset", lambda: nav_substitute(motion.time[:10], motion, np.nan)))
    big = 1e300 * np.ones_like(motion.acceleration)
    cases.append(Case("ShipMotion", "accelerations of 1e300", lambda: dataclasses.replace(motion, acceleration=big)))
    lifted = motion.acceleration + GRAVITY * np.array([0.0, 0.0, 1.0])
    cases.append(Case("ShipMotion", "specific force given as acceleration (mean a_z = 9.8)",
                      lambda: dataclasses.replace(motion, acceleration=lifted)))
    cases.append(Case("ShipMotion", "fill_derivatives given specific force",
                      lambda: fill_derivatives(motion.time, motion.angles, lifted, angle_cutoffs=None,
                                               angular_velocity_cutoffs=None)))
    cases.append(Case("ShipMotion", "gravity removed twice", lambda: ShipMotion.from_specific_force(
        motion.time, motion.angles, motion.angular_velocity, motion.angular_acceleration, motion.acceleration)))
    cases.append(Case("ShipMotion", "deck point 1e6 m", lambda: motion.at_point([1e6, 0.0, 0.0])))
    n = 200
    still = np.tile([0.0, 0.0, -9.80665], (n, 1))
    cases.append(Case("AhrsRecording", "accelerations in m/s^2 where G is expected (mean |a| = 9.8)",
                      lambda: AhrsRecording.from_sensor_units(np.arange(n) * 0.01, np.zeros((n, 3)), np.zeros((n, 3)),
                                                              still)))
    cases.append(Case("AhrsRecording", "accelerations in G where m/s^2 is expected (mean |a| = 1)",
                      lambda: AhrsRecording(np.arange(n) * 0.01, np.zeros((n, 3)), np.zeros((n, 3)), still / 9.80665)))
    cases.append(Case("AhrsRecording", "roll 3 rad", lambda: AhrsRecording(
        np.arange(n) * 0.01, np.tile([3.0, 0, 0], (n, 1)), np.zeros((n, 3)), still)))
    cases.append(Case("base_of_support", "connector_spacing 1e-7", lambda: _bos(connector_spacing=1e-7)))
    cases.append(Case("base_of_support", "connector_spacing nan", lambda: _bos(connector_spacing=np.nan)))
    cases.append(Case("base_of_support", "foot_to_ship of mismatched lengths",
                      lambda: foot_to_ship(np.zeros((4, 2)), np.zeros((10, 3)), np.zeros(7))))
    com = np.tile([0.0, 0.0, 0.9], (5, 1))
    com[2, 1] = np.nan
    cases.append(Case("human_ship_moment", "NaN CoM", lambda: human_ship_moment(np.zeros((5, 2)), com, np.full(5, 700.0))))
    cases.append(Case("human_ship_moment", "mismatched lengths",
                      lambda: human_ship_moment(np.zeros((5, 2)), np.zeros((6, 3)), np.full(4, 700.0))))
    cases.append(Case("subject_mass", "planar estimate of mismatched lengths", lambda: planar_mass_estimate(
        np.ones(10), np.ones(10), np.ones(9), 1.0, 0.0, 9.8, 0.0, 0.0, 0.0, InertiaRatios(0.16, 0.012))))
    cases.append(Case("subject_mass", "inertia ratio nan", lambda: InertiaRatios(np.nan, 0.01)))
    return cases


def _bos(**options):
    from data_io.analysis.base_of_support import base_of_support
    from data_io.analysis.insole_footprint import InsoleOutline
    from data_io.analysis.insole_force_centre import ForceCentre
    n = 50
    square = np.array([[0.15, 0.04], [0.15, -0.04], [-0.05, -0.04], [-0.05, 0.04]])
    left = InsoleOutline(square, square[[0, 3, 2]], "left")
    right = InsoleOutline(square, square[[1, 0, 3, 2][:3]], "right")
    centre = ForceCentre(np.full(n, 10.0), np.zeros((n, 2)), np.ones(n, bool))
    ankle_l, ankle_r = np.tile([0.0, 0.1, 0.08], (n, 1)), np.tile([0.0, -0.1, 0.08], (n, 1))
    toe_l, toe_r = ankle_l + [0.2, 0, 0], ankle_r + [0.2, 0, 0]
    return base_of_support(np.arange(n) * 0.01, ankle_l, ankle_r, toe_l, toe_r, left, right, centre, centre,
                           np.full(n, 300.0), np.full(n, 300.0), np.tile([0.0, 0.0, 0.9], (n, 1)), **options)


def _cli_cases(files: dict[str, Path], folder: Path) -> list[Case]:
    from sysid.cli import shipbalance_run
    a_file = folder / "a_file"
    a_file.write_text("x")
    broken = {name: folder / f"cli_{name}.csv" for name in ("empty", "truncated", "nan", "utf16")}
    text = files["ship_motion"].read_text()
    broken["empty"].write_text("")
    broken["truncated"].write_text(text[: len(text) // 2 + 3])
    header = text.splitlines()
    k = next(i for i, line in enumerate(header) if not line.startswith("#")) + 3
    header[k] = ",".join(["nan"] * 13)
    broken["nan"].write_text("\n".join(header) + "\n")
    broken["utf16"].write_bytes(text.encode("utf-16"))
    out = str(folder / "cli_out")
    argvs = [[out, "--duration", v] for v in ("-1", "0", "inf", "nan", "1e9", "x")]
    argvs += [[out, "--height", v] for v in ("-1", "nan", "inf", "0")]
    argvs += [[out, "--mass", v] for v in ("0", "-78", "nan", "1e4")]
    argvs += [[out, "--gain", v] for v in ("nan", "inf", "1e300")]
    argvs += [[str(a_file), "--duration", "1"], [str(a_file / "sub"), "--duration", "1"]]
    argvs += [[out, "--ship-motion", str(p), "--duration", "1"] for p in broken.values()]
    argvs += [[out, "--ship-motion", str(folder / "missing.csv")], [out, "--ship-motion", str(folder)]]
    return [Case("shipbalance-run", " ".join(argv[1:]) or argv[0], lambda argv=argv: _cli(shipbalance_run, argv)) for argv in argvs]


def _cli(main, argv, prog="shipbalance-run", naming=""):
    """Run the command; refuse (as a ParameterError) anything but one error line (containing ``naming``)
    and exit 2."""
    err, out = io.StringIO(), io.StringIO()
    with redirect_stderr(err), redirect_stdout(out):
        try:
            status = main(argv)
        except SystemExit as exit_:
            status = exit_.code
    lines = err.getvalue().splitlines()
    if status == 2 and len(lines) == 1 and lines[0].startswith(f"{prog}: error: ") and naming in lines[0] \
            and "Traceback" not in err.getvalue():
        raise ParameterError(lines[0])
    raise AssertionError(f"exit {status}, stderr {err.getvalue()!r}")


def small_study(folder: Path) -> Path:
    """A study folder's index (``trials.csv``, the bundled sample's ``platform.json``) for one trial whose
    recordings are not there: enough for the checks made before anything is read."""
    import shutil

    from data_io.synthetic.sample import bundled_folder
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "trials.csv").write_text("subject,trial,direction_deg,folder\nsubject01,1,0,subject01/trial01\n")
    shutil.copyfile(bundled_folder() / "platform.json", folder / "platform.json")
    return folder


def _unchanged(files: list[Path], run):
    """``run``, and an AssertionError (a crash, not a clean refusal) if any of ``files`` changed."""
    def call():
        before = [f.read_bytes() for f in files]
        try:
            run()
        finally:
            assert [f.read_bytes() for f in files] == before, "an input of the study was overwritten"
    return call


def _output_cases(folder: Path) -> list[Case]:
    """``shipbalance SUBCOMMAND STUDY OUTPUT_DIR`` with OUTPUT_DIR the study folder, inside it, containing it
    or a symbolic link to it (issue 31: ``simulate S S`` overwrote the study's trials.csv)."""
    from sysid.cli import main
    from sysid.pipeline import run_pipeline

    study = small_study(folder / "outputs" / "study")
    link = folder / "outputs" / "link_to_study"
    if not link.is_symlink():
        link.symlink_to(study, target_is_directory=True)
    inputs = [study / "trials.csv", study / "platform.json"]
    cases = []
    for command in ("process", "identify", "simulate", "stability", "study"):
        for relation, output in (("the study folder", study), ("inside it", study / "results"),
                                 ("its parent", study.parent), ("a link to it", link),
                                 ("its trial folder", study / "subject01" / "trial01"),
                                 ("the study folder, spelt with ..", study / ".." / study.name)):
            argv = [command, str(study), str(output), "--workers", "1", "--no-progress"]
            cases.append(Case("shipbalance", f"{command}: OUTPUT_DIR is {relation}",
                              _unchanged(inputs, lambda argv=argv: _cli(main, argv, prog="shipbalance",
                                                                         naming="OUTPUT_DIR"))))
    for name, output in (("the study folder", study), ("a link to the study folder", link)):
        cases.append(Case("run_pipeline", f"output is {name}", _unchanged(inputs, lambda output=output: _naming(
            "OUTPUT_DIR", lambda: run_pipeline(study, output, stage="simulate", workers=1)))))
    return cases


def trial_summary(key="subject01_trial1") -> dict:
    """A trial summary with every field the report draws (``trials/<key>.json``)."""
    from sysid.pipeline import _report_numbers
    return {"trial": key, "fell": False, **{name: 0.5 for name in _report_numbers()}, "stage": "simulate"}


def _study_file_cases(folder: Path) -> list[Case]:
    """Corrupt files of a study or of an earlier run's output (issue 31): a trial summary or its arrays that
    ``report`` reads, ``{}`` as ``platform.json``, a binary ``processed.csv``; each a DataFormatError naming
    the file (and the field), through the command line and through the function."""
    import json

    from data_io.synthetic.study import read_study
    from sysid.cli import main
    from sysid.pipeline import run_pipeline, write_report

    cases = []
    base = folder / "study_files"
    summaries = {"not UTF-8": b"\xff\xfe{\x00}", "not JSON": b'{"trial": ', "a JSON list": b"[1, 2]",
                 "empty": b"", "nested 100,000 deep": b"[" * 100_000,
                 "no fell": json.dumps({k: v for k, v in trial_summary().items() if k != "fell"}).encode(),
                 "trial a number": json.dumps({**trial_summary(), "trial": 3}).encode(),
                 "direction_deg a text": json.dumps({**trial_summary(), "direction_deg": "0"}).encode(),
                 "a correlation null": json.dumps({**trial_summary(), "angle_4BAR_BVH_roll": None}).encode()}
    arrays = {"not a zip": b"PK\x03\x04 cut", "empty": b"", "one .npy array": None, "no moments": None,
              "time of another length": None}
    good = {"time": np.arange(5) * 0.1, **{f"moment_{n}": np.zeros((5, 2)) for n in ("4BAR", "ID", "EXP")},
            **{f"angle_{n}": np.zeros((5, 2)) for n in ("4BAR", "ACCEL", "BVH")},
            **{f"deck_{n}": np.zeros((5, 2)) for n in ("left_ankle", "left_toe", "right_ankle", "right_toe", "com",
                                                      "cof")}}
    for k, (kind, label, data) in enumerate([*(("json", n, d) for n, d in summaries.items()),
                                             *(("npz", n, d) for n, d in arrays.items())]):
        output = base / f"report_{k}"
        (output / "trials").mkdir(parents=True, exist_ok=True)
        bad = output / "trials" / f"subject01_trial1.{kind}"
        (output / "trials" / "subject01_trial1.json").write_text(json.dumps(trial_summary()))
        np.savez(output / "trials" / "subject01_trial1.npz", **good)
        if label == "one .npy array":
            np.save(output / "one.npy", np.zeros(3))
            bad.write_bytes((output / "one.npy").read_bytes())
        elif label == "no moments":
            np.savez(bad, **{k: v for k, v in good.items() if not k.startswith("moment")})
        elif label == "time of another length":
            np.savez(bad, **{**good, "time": np.arange(7) * 0.1})
        else:
            bad.write_bytes(data)
        cases.append(Case("shipbalance report", f"trial {kind}: {label}", _unchanged([bad], lambda output=output, bad=bad: _cli(
            main, ["report", str(output)], prog="shipbalance", naming=bad.name))))
        cases.append(Case("write_report", f"trial {kind}: {label}", lambda output=output: write_report(output), bad))
    for name, data in (("{}", b"{}"), ("a list", b"[]"), ("not UTF-8", b"\xff{}"), ("deck_height NaN", json.dumps(
            {"deck_height": float("nan"), "motion_capture_origin": [0, 0, 0], "nav": [0, 0, 0]}).encode()),
            ("nav of two numbers", b'{"deck_height": 0, "motion_capture_origin": [0, 0, 0], "nav": [0, 0]}')):
        study = small_study(base / f"platform_{len(cases)}")
        (study / "platform.json").write_bytes(data)
        argv = ["process", str(study), str(base / f"out_{len(cases)}"), "--workers", "1", "--no-progress"]
        cases.append(Case("shipbalance process", f"platform.json {name}", _unchanged(
            [study / "platform.json"], lambda argv=argv: _cli(main, argv, prog="shipbalance", naming="platform.json"))))
        cases.append(Case("read_study", f"platform.json {name}", lambda study=study: read_study(study),
                          study / "platform.json"))
    for name, data in (("not UTF-8", bytes(range(256))), ("no trial column", b"a,b\n1,2\n")):
        study = small_study(base / f"processed_{len(cases)}")
        output = base / f"processed_out_{len(cases)}"
        output.mkdir(parents=True, exist_ok=True)
        (output / "processed.csv").write_bytes(data)
        argv = ["process", str(study), str(output), "--workers", "1", "--no-progress"]
        cases.append(Case("shipbalance process", f"an earlier processed.csv {name}", _unchanged(
            [output / "processed.csv"], lambda argv=argv: _cli(main, argv, prog="shipbalance", naming="processed.csv"))))
        cases.append(Case("run_pipeline", f"an earlier processed.csv {name}", lambda study=study, output=output:
                          run_pipeline(study, output, stage="process", workers=1), output / "processed.csv"))
    return cases


def one_trial_study(folder: Path) -> Path:
    """A study of the bundled sample's first trial (its recordings and its subject's NAV logs, plain)."""
    import shutil

    from data_io.synthetic.sample import sample_trial_folder
    source = sample_trial_folder()
    if not (folder / "trials.csv").exists():
        for part in ("trial01", "nav"):
            shutil.copytree(source / "subject01" / part, folder / "subject01" / part)
        shutil.copyfile(source / "platform.json", folder / "platform.json")
        (folder / "trials.csv").write_text("subject,trial,direction_deg,folder\nsubject01,1,0,subject01/trial01\n")
    return folder


def _grid_cases(folder: Path) -> list[Case]:
    """Grids that would ask for gigabytes to terabytes (issue 31): the ankle delays identification scans, the
    operating points of the stability study; refused by count before anything is allocated, naming the option."""
    import types

    from sysid.cli import main
    from diagrams.studies.stability import compare_with_thesis_method, stability_along_trial
    from sysid.identification import identify_gains

    study = small_study(folder / "grids" / "study")
    cases = []
    for step in ("1e-9", "1e-6", "1e-300"):
        argv = ["identify", str(study), str(folder / "grids" / "out"), "--delay-step", step, "--no-progress"]
        cases.append(Case("shipbalance identify", f"--delay-step {step}",
                          lambda argv=argv: _cli(main, argv, prog="shipbalance", naming="--delay-step")))
    for delays in (np.arange(0.0, 0.25, 1e-6), [np.nan], [], [-0.01], [1e9]):
        cases.append(Case("identify_gains", f"{np.size(delays)} delays {np.asarray(delays)[:1]}",
                          lambda d=delays: _naming("delays", lambda: identify_gains([object()], delays=d))))
    trial = types.SimpleNamespace(params=None, time=np.arange(0.0, 60.0, 0.01))  # checked before it is used
    for interval in (1e-12, 1e-4, 0.0, -0.5, np.nan, np.inf):
        for name, function in (("stability_along_trial", stability_along_trial),
                               ("compare_with_thesis_method", compare_with_thesis_method)):
            cases.append(Case(name, f"interval {interval}", lambda f=function, i=interval: _naming(
                "interval", lambda: f(trial, None, interval=i))))
    argv = ["stability", str(one_trial_study(folder / "grids" / "one_trial")), str(folder / "grids" / "out_stability"),
            "--stability-interval", "1e-9", "--workers", "1", "--no-progress"]
    cases.append(Case("shipbalance stability", "--stability-interval 1e-9 (refused once the trial's span is known)",
                      lambda: _cli(main, argv, prog="shipbalance", naming="--stability-interval")))
    return cases


def _synthetic_cases(folder: Path) -> list[Case]:
    """``shipbalance-synth`` with options outside their ranges and output folders it cannot or must not write,
    and a sweep definition that is not TOML text (issue 31): one line ``...: error: ...``, exit 2."""
    from diagrams.studies.sweep import Sweep, SweepDefinitionError
    from sysid.cli import shipbalance_sweep as sweep_main
    from sysid.cli import shipbalance_synth as synth_main

    base = folder / "synthetic"
    base.mkdir(parents=True, exist_ok=True)
    (base / "a_file").write_text("x")
    (base / "existing").mkdir(exist_ok=True)
    for name, target in (("link", base / "existing"), ("dangling", base / "nowhere")):
        if not (base / name).is_symlink():
            (base / name).symlink_to(target)
    out = str(base / "new_study")
    argvs = [[out, "--duration", v] for v in ("1e9", "nan", "inf", "-1", "0", "x")]
    argvs += [[out, "--seed", v] for v in ("-5", "1.5", "1e3", "99999999999999999999999", "\u0661")]
    argvs += [[out, "--subjects", v] for v in ("0", "-1", "1000000")] + [[out, "--trials", "0"], [out, "--jobs", "0"]]
    argvs += [[str(base / "a_file" / "sub")], [str(base / "link")], [str(base / "link"), "--overwrite"],
              [str(base / "dangling")], [str(base / "existing")], [str(base / "a_file")]]
    cases = [Case("shipbalance-synth", " ".join(a[1:] if a[0] == out else [f"OUTPUT {Path(a[0]).name}", *a[1:]]),
                  lambda a=a: _cli(synth_main, a, prog="shipbalance-synth")) for a in argvs]
    from data_io.synthetic.recipe import StudyRecipe
    for field, value in (("seed", -5), ("seed", 1.5), ("duration", 1e9), ("duration", np.nan), ("subjects", 0),
                         ("subjects", True), ("trials_per_subject", 10**6), ("balance", "wobbly")):
        cases.append(Case("StudyRecipe", f"{field} {value!r}", lambda f=field, v=value: _naming(
            f, lambda: StudyRecipe(**{f: v}))))
    for name, data in (("binary", bytes(range(256))), ("UTF-16", "[base]\nduration = 1.0\n".encode("utf-16")),
                       ("nested 100,000 deep", b"a = " + b"[" * 100_000)):
        path = base / f"sweep_{len(cases)}.toml"
        path.write_bytes(data)

        def read(path=path):
            try:
                Sweep.from_toml(path)
            except SweepDefinitionError as error:
                assert str(error).startswith(f"{path}: "), error
                raise
        cases.append(Case("Sweep.from_toml", f"definition {name}", read))
        cases.append(Case("shipbalance-sweep", f"definition {name}", lambda path=path: _cli(
            sweep_main, [str(path), str(base / "sweep_out")], prog="shipbalance-sweep", naming=str(path))))
    return cases


def _export_cases(folder: Path) -> list[Case]:
    """The OpenSim and HTML writers (issue 31): a destination that is a symbolic link or a folder, and a trial
    holding NaN or infinity (refused naming the field and sample, before anything is drawn or written)."""
    import types

    from diagrams.opensim_export import OpenSimCoordinates, write_coordinates, write_motion, write_osim_model
    from diagrams.parameters import human_like
    from diagrams.visualization import export_trial_html

    base = folder / "exports"
    base.mkdir(parents=True, exist_ok=True)
    target = base / "elsewhere.txt"
    target.write_text("not yours")
    link = base / "link"
    if not link.is_symlink():
        link.symlink_to(target)
    n = 6
    finite = dict(time=np.arange(n) * 0.01, positions=np.zeros((n, 7)), velocities=np.zeros((n, 7)),
                  accelerations=np.zeros((n, 7)), ship_motion=np.zeros((n, 18)), reaction_force=np.ones((n, 3)),
                  ankle_moment=np.zeros((n, 3)), position_names=tuple(f"q{k}" for k in range(7)),
                  velocity_names=tuple(f"v{k}" for k in range(7)), params=None)
    writers = {"write_motion": lambda result, path, **kw: write_motion(result, path, **kw),
               "export_trial_html": lambda result, path, **kw: export_trial_html(result, path, **kw)}
    cases = []
    for name, write in writers.items():
        for where, path in (("a symbolic link", link), ("a folder", base)):
            cases.append(Case(name, f"destination is {where}", _unchanged([target], lambda w=write, p=path: _naming(
                "path", lambda: w(types.SimpleNamespace(**finite), p)))))
        for field in ("time", "positions", "ship_motion") + (("velocities",) if name == "write_motion" else
                                                             ("reaction_force", "ankle_moment")):
            for value in (np.nan, np.inf):
                array = finite[field].copy()
                array.reshape(n, -1)[3, -1] = value
                result = types.SimpleNamespace(**{**finite, field: array})
                cases.append(Case(name, f"{field} {value} at sample 3", lambda w=write, r=result, f=field: _prefixed(
                    f"result.{f}[sample 3", lambda: w(r, base / "out.file"))))
        deck = np.zeros((n, 3))
        deck[2, 1] = np.nan
        cases.append(Case(name, "deck_position NaN at sample 2", lambda w=write: _prefixed(
            "deck_position[sample 2", lambda: w(types.SimpleNamespace(**finite), base / "out.file", deck_position=deck))))
    names = tuple(f"c{k}" for k in range(18))
    values = np.zeros((n, 18))
    values[4, 5] = np.nan
    cases.append(Case("write_coordinates", "a coordinate NaN at sample 4", lambda: _prefixed(
        "coordinates.values[sample 4, 'c5'", lambda: write_coordinates(
            OpenSimCoordinates(finite["time"], values, values, values, names), base / "out.mot"))))
    cases.append(Case("write_osim_model", "destination is a symbolic link", _unchanged(
        [target], lambda: _naming("path", lambda: write_osim_model(human_like(), link)))))
    cases.append(Case("write_osim_model", "destination is a folder", lambda: _naming(
        "path", lambda: write_osim_model(human_like(), base))))
    return cases


def _prefixed(prefix: str, run):
    """``run``; a ParameterError it raises must name an argument starting with ``prefix``."""
    try:
        run()
    except ParameterError as error:
        assert (error.name or "").startswith(prefix), f"{error} names {error.name!r}, not {prefix!r}..."
        raise


def _parser_cases(files: dict[str, Path], folder: Path) -> list[Case]:
    """Values read wrongly rather than refused (issue 31): a Tekscan exponent of twenty digits (it wrapped to
    50.0), a literal -1 in every frame of a sensel (read as blank), a Latin-1 joint name in a BVH (read as
    U+FFFD); and functions that returned NaN for NaN: stomp offsets, a polygon's centroid, stepping thresholds."""
    from data_io.analysis.base_of_support import polygon_centroid
    from data_io.analysis.mii import detect_stepping_events, stepping_mask
    from data_io.instruments.bvh import read_bvh
    from data_io.instruments.tekscan import read_tekscan_ascii
    from data_io.sync import offsets_to_ahrs_clock

    cases = []
    tek = _lines(files["tekscan"])
    frames = [i for i, line in enumerate(tek) if line.startswith("Frame ")]
    for token in ("5e99999999999999999999", "5e18446744073709551617", "1e9223372036854775808", "-1", "-1.0", "-0.5"):
        edited = list(tek)
        for first in frames:  # the same sensel (row 1, column 1) in every frame
            edited = replace_field(edited, first + 2, 1, token, ",")
        path = folder / f"parser_tekscan_{len(cases)}.asf"
        path.write_bytes("".join(edited).encode())
        cases.append(Case("read_tekscan_ascii", f"sensel {token!r} in every frame", lambda p=path: read_tekscan_ascii(p),
                          path))
    bvh = files["bvh"].read_bytes()
    for name, edited in (("Latin-1 joint name", bvh.replace(b"Spine", b"Sp\xefne")),
                         ("cp1252 joint name", bvh.replace(b"Head", b"H\x93ead\x94")),
                         ("Latin-1 byte in a frame", bvh.replace(b"Frame Time:", b"Frame\xa0Time:"))):
        path = folder / f"parser_bvh_{len(cases)}.bvh"
        path.write_bytes(edited)
        cases.append(Case("read_bvh", name, lambda p=path: read_bvh(p, length_unit=0.01), path))
    for value in (np.nan, np.inf, -np.inf, 1e300, "x", None):
        cases.append(Case("offsets_to_ahrs_clock", f"head IMU stomp {value!r}", lambda v=value: _naming(
            "head_imu_stomp", lambda: offsets_to_ahrs_clock(v, {"load_cell": 12.0}))))
        cases.append(Case("offsets_to_ahrs_clock", f"load-cell stomp {value!r}", lambda v=value: _naming(
            "stomps['load_cell']", lambda: offsets_to_ahrs_clock(12.0, {"load_cell": v}))))
    square = np.array([[0.0, 0.0], [0.2, 0.0], [0.2, 0.1], [0.0, 0.1]])
    line = np.array([[0.0, 0.0], [0.1, 0.05], [0.2, 0.1]])
    for name, polygon in (("a single point", square[:1]), ("two points", square[:2]), ("three points on a line", line),
                          ("no points", np.zeros((0, 2))), ("a NaN corner", np.where(square == 0.2, np.nan, square)),
                          ("one instant of three without area", np.stack([square[:3], line, square[1:]])),
                          ("points of three coordinates", np.zeros((4, 3)))):
        cases.append(Case("polygon_centroid", name, lambda p=polygon: _naming("polygon", lambda: polygon_centroid(p))))
    t = np.arange(200) * 0.01
    ankle = np.column_stack([np.where(t > 1.0, 0.3, 0.0), np.zeros(t.size)])
    for option, value in (("speed_threshold", np.nan), ("speed_threshold", 0.0), ("speed_threshold", -1.0),
                          ("min_displacement", np.nan), ("min_duration", np.nan), ("min_duration", -0.1),
                          ("cutoff", 1e4), ("cutoff", np.nan)):
        cases.append(Case("detect_stepping_events", f"{option} {value}", lambda o=option, v=value: _naming(
            o, lambda: detect_stepping_events(t, ankle, np.zeros_like(ankle), **{o: v}))))
    cases.append(Case("stepping_mask", "margin nan", lambda: _naming("margin", lambda: stepping_mask(t, [],
                                                                                                    margin=np.nan))))
    return cases


def _argument_cases(files: dict[str, Path], folder: Path) -> list[Case]:
    """Arguments refused with a bare ValueError before issue 31 (finding 8): now a ParameterError naming them."""
    from data_io.filtering import lowpass
    from data_io.instruments.load_cell import read_load_cell_csv
    from data_io.synthetic.study import compress_file
    from diagrams.studies.sweep import run_sweep
    from sysid.identification import identify_gains

    x = np.sin(np.arange(200) * 0.05)
    calls = [("lowpass", "cutoff", lambda: lowpass(x, 100.0, -1.0)),
             ("lowpass", "sample_rate", lambda: lowpass(x, np.nan, 5.0)),
             ("lowpass", "order", lambda: lowpass(x, 100.0, 5.0, order=2.5)),
             ("read_load_cell_csv", "force_sign", lambda: read_load_cell_csv(files["load_cell"], force_sign=2)),
             ("compress_file", "kind", lambda: compress_file(folder / "existing.txt", "zip")),
             ("run_sweep", "backend", lambda: run_sweep([], folder / "sweep_out", backend="cloud")),
             ("run_sweep", "workers", lambda: run_sweep([], folder / "sweep_out", backend="serial", workers=0)),
             ("identify_gains", "folds", lambda: identify_gains([object()], folds=0))]
    return [Case(target, f"{name} out of range", lambda name=name, call=call: _naming(name, call))
            for target, name, call in calls] + _data_io_argument_cases()


def _data_io_argument_cases() -> list[Case]:
    """The rest of finding 8 in ``data_io``: arguments refused with a bare ValueError, now a ParameterError
    naming them; and refusals caused by the data given (a correlation without a clear peak, no stomp), now
    a DataFormatError naming the field."""
    from data_io.filtering import lowpass, residual_analysis
    from data_io.instruments.ship_imu import align_recordings, align_to_reference, concatenate_motions, slice_motion
    from data_io.sea_state import (HarmonicMotion, ResponseAmplitudeOperator, SeaState, SmallShipParticulars,
                                   ship_motion_harmonics)
    from data_io.sync import detect_stomp, estimate_time_offset

    x = np.sin(np.arange(200) * 0.05)
    sea = SeaState(1.0, 8.0)
    w = np.linspace(0.0, 5.0, 50)
    rao = ResponseAmplitudeOperator(w, np.ones((50, 6)), np.zeros((50, 6)))
    table = dict(frequency=w, amplitude=np.ones((50, 6)), phase=np.zeros((50, 6)))
    harmonic = dict(amplitude=np.ones((6, 2)), frequency=np.array([0.5, 0.7]), phase=np.zeros((6, 2)))
    motion = ship_motion(duration=12.0, rate=20.0)
    t = np.arange(0.0, 60.0, 0.1)
    signal = np.sin(0.7 * t) + 0.3 * np.sin(1.9 * t)
    named = [
        ("lowpass", "cutoff", lambda: lowpass(x, 100.0, 60.0)),  # above Nyquist
        ("lowpass", "axis", lambda: lowpass(x, 100.0, 5.0, axis=3)),
        ("lowpass", "cutoff", lambda: lowpass(x, 100.0, [5.0, 6.0])),  # per column, 1-D signal
        ("lowpass", "cutoff", lambda: lowpass(np.column_stack([x, x]), 100.0, [5.0, 6.0, 7.0])),
        ("residual_analysis", "x", lambda: residual_analysis(np.column_stack([x, x]), 100.0)),
        ("residual_analysis", "cutoffs", lambda: residual_analysis(x, 100.0, [1.0, 2.0])),
        ("residual_analysis", "fit_range", lambda: residual_analysis(x, 100.0, fit_range=(1e3, 2e3))),
        ("SeaState", "significant_wave_height", lambda: SeaState(-1.0, 8.0)),
        ("SeaState", "significant_wave_height", lambda: SeaState(np.nan, 8.0)),
        ("SeaState", "peak_period", lambda: SeaState(1.0, 0.0)),
        ("SeaState", "peak_enhancement", lambda: SeaState(1.0, 8.0, 0.5)),
        ("ResponseAmplitudeOperator", "frequency", lambda: ResponseAmplitudeOperator([0.5], np.ones((1, 6)),
                                                                                     np.zeros((1, 6)))),
        ("ResponseAmplitudeOperator", "amplitude", lambda: ResponseAmplitudeOperator(
            **{**table, "amplitude": np.full((50, 6), np.nan)})),
        ("ResponseAmplitudeOperator", "frequency", lambda: ResponseAmplitudeOperator(
            **{**table, "frequency": w[::-1]})),
        ("ResponseAmplitudeOperator", "amplitude", lambda: ResponseAmplitudeOperator(
            **{**table, "amplitude": -np.ones((50, 6))})),
        ("ResponseAmplitudeOperator.from_table", "frequency_unit", lambda: ResponseAmplitudeOperator.from_table(
            **table, frequency_unit="rpm")),
        ("ResponseAmplitudeOperator.from_table", "frequency_kind", lambda: ResponseAmplitudeOperator.from_table(
            **table, frequency_kind="absolute")),
        ("ResponseAmplitudeOperator.from_table", "speed", lambda: ResponseAmplitudeOperator.from_table(
            **table, frequency_kind="encounter")),
        ("ResponseAmplitudeOperator.from_table", "heading", lambda: ResponseAmplitudeOperator.from_table(
            **table, frequency_kind="encounter", speed=5.0, heading=0.0)),  # following seas
        ("ResponseAmplitudeOperator.from_table", "angle_unit", lambda: ResponseAmplitudeOperator.from_table(
            **table, angle_unit="grad")),
        ("HarmonicMotion", "amplitude", lambda: HarmonicMotion(**{**harmonic, "amplitude": np.ones((5, 2))})),
        ("HarmonicMotion", "frequency", lambda: HarmonicMotion(**{**harmonic, "frequency": np.ones(3)})),
        ("HarmonicMotion", "phase", lambda: HarmonicMotion(**{**harmonic, "phase": np.full((6, 2), np.inf)})),
        ("HarmonicMotion", "deck_point", lambda: HarmonicMotion(**harmonic, deck_point=np.zeros(2))),
        ("HarmonicMotion", "frequency", lambda: HarmonicMotion(**{**harmonic, "frequency": -harmonic["frequency"]})),
        ("HarmonicMotion.per_dof", "wobble", lambda: HarmonicMotion.per_dof(wobble=([0.1], [0.7], [0.0]))),
        ("ship_motion_harmonics", "deck_point", lambda: ship_motion_harmonics(
            sea, SmallShipParticulars(), speed=0.0, heading=np.pi, seed=0, deck_point=(1e6, 0.0, 0.0))),
        ("ship_motion_harmonics", "speed", lambda: ship_motion_harmonics(
            sea, ResponseAmplitudeOperator(**table, speed=3.0), speed=0.0, heading=np.pi, seed=0)),
        ("ship_motion_harmonics", "rao", lambda: ship_motion_harmonics(  # 1-2 rad/s: most of the energy outside
            sea, ResponseAmplitudeOperator([1.0, 2.0], np.ones((2, 6)), np.zeros((2, 6))), speed=0.0,
            heading=np.pi, seed=0)),
        ("slice_motion", "start, stop", lambda: slice_motion(motion, 100.0, 200.0)),
        ("concatenate_motions", "motions", lambda: concatenate_motions([])),
        ("concatenate_motions", "gap_tolerance", lambda: concatenate_motions([motion], gap_tolerance=1.0)),
        ("detect_stomp", "search_window", lambda: detect_stomp(signal, t, search_window=(1.0, 1.2))),
    ]
    cases = [Case(target, f"{name}: {k}", lambda name=name, call=call: _naming(name, call))
             for k, (target, name, call) in enumerate(named)]
    # refusals caused by the data: a DataFormatError naming the field
    pure = HarmonicMotion.per_dof(roll=([0.08], [0.7], [0.0]), pitch=([0.03], [0.7], [1.0]))  # one period
    reference = pure.evaluate(np.arange(0.0, 200.0, 0.05))
    recording = slice_motion(reference, 50.0, 90.0)
    sea_harmonics = ship_motion_harmonics(sea, SmallShipParticulars(), speed=0.0, heading=np.pi / 2, seed=0)
    nav = sea_harmonics.evaluate(np.arange(0.0, 300.0, 0.1))
    noise = np.random.default_rng(0).normal(size=2000)
    located = [
        ("align_to_reference", "time", "every wave period matches", lambda: align_to_reference(recording, reference)),
        ("align_recordings", "time", "recordings given out of order", lambda: align_recordings(
            [slice_motion(nav, 180.0, 240.0), slice_motion(nav, 100.0, 160.0)], nav)),
        ("estimate_time_offset", "values", "a constant reference", lambda: estimate_time_offset(
            t, np.zeros_like(t), t, signal)),
        ("estimate_time_offset", "time", "no overlap within max_lag", lambda: estimate_time_offset(
            t, signal, t + 1e4, signal, max_lag=1.0)),
        ("estimate_time_offset", "time", "the peak beyond max_lag", lambda: estimate_time_offset(
            t, signal, t - 5.0, signal, max_lag=0.5)),
        ("detect_stomp", "values", "noise without a stomp", lambda: detect_stomp(noise, np.arange(2000) * 0.01)),
    ]
    return cases + [Case(target, what, lambda field=field, call=call: _locating(field, call))
                    for target, field, what, call in located] + _constructor_cases() + _model_argument_cases()


def _constructor_cases() -> list[Case]:
    """Dataclass constructors and functions of ``data_io.instruments.bvh`` and ``data_io.synthetic`` that
    raised a bare ValueError (issue 31, finding 8): a ParameterError naming the field or argument."""
    from data_io.analysis.insole_footprint import AnkleLocation
    from data_io.instruments.bvh import MotionCapture, Skeleton, forward_kinematics, to_model_axes, validate_axis_map
    from data_io.synthetic.deck_reaction import split_deck_reaction
    from data_io.synthetic.insoles import synthetic_footprint, synthetic_insole_recording
    from data_io.synthetic.recipe import StudyRecipe, plan_session
    from data_io.synthetic.subjects import Balance, draw_subject

    good = capture()
    skeleton = dataclasses.asdict(good.skeleton)
    skeleton.pop("_index", None)
    balance = dict(roll_gain=900.0, pitch_gain=900.0, rate_factor=0.2, error_reference="acceleration_vector")
    insole, footprint = synthetic_footprint()
    force = np.tile([0.0, 0.0, 700.0], (4, 1))
    calls = [
        ("Skeleton", "offsets", lambda: Skeleton(**{**skeleton, "offsets": np.zeros((3, 3))})),
        ("Skeleton", "parents", lambda: Skeleton(**{**skeleton, "parents": (-1, 0, 1)})),
        ("Skeleton", "parents[2]", lambda: Skeleton(**{**skeleton, "parents": (-1, 0, 3, 2)})),
        ("Skeleton", "names", lambda: Skeleton(**{**skeleton, "names": ("Hips", "Spine", "Spine", "Head_End")})),
        ("MotionCapture", "motion", lambda: MotionCapture(good.skeleton, 1 / 30.0, good.motion[:, :5])),
        ("MotionCapture", "frame_time", lambda: MotionCapture(good.skeleton, np.nan, good.motion)),
        ("MotionCapture", "frame_time", lambda: MotionCapture(good.skeleton, -0.01, good.motion)),
        ("validate_axis_map", "axis_map", lambda: validate_axis_map(np.eye(2))),
        ("validate_axis_map", "axis_map", lambda: validate_axis_map(2 * np.eye(3))),
        ("validate_axis_map", "axis_map", lambda: validate_axis_map(np.diag([1.0, 1.0, -1.0]))),
        ("to_model_axes", "kinematics", lambda: to_model_axes(to_model_axes(forward_kinematics(good)))),
        ("Balance", "kind", lambda: Balance(**balance, kind="wobbly")),
        ("Balance", "error_reference", lambda: Balance(**{**balance, "error_reference": "horizon"})),
        ("Balance", "neural_delay", lambda: Balance(**balance, neural_delay=0.1)),
        ("draw_subject", "kind", lambda: draw_subject(np.random.default_rng(0), "s", kind="robot")),
        ("draw_subject", "error_reference", lambda: draw_subject(np.random.default_rng(0), "s",
                                                                 error_reference="horizon")),
        ("StudyRecipe", "error_reference", lambda: plan_session(StudyRecipe(error_references=("horizon",)), 1)),
        ("plan_session", "first_session", lambda: plan_session(StudyRecipe(
            first_session="2012-11-21T23:30:00+00:00"), 1)),
        ("synthetic_insole_recording", "centre_of_force", lambda: synthetic_insole_recording(
            np.full(4, 300.0), np.zeros((3, 2)), footprint, AnkleLocation(20.0, 10.0), insole=insole)),
        ("split_deck_reaction", "moment", lambda: split_deck_reaction(force, np.zeros((3, 3)), np.zeros(3),
                                                                      [0, 0.1, 0], [0, -0.1, 0], deck_height=0.0)),
        ("split_deck_reaction", "force[sample 2, 'z']", lambda: split_deck_reaction(
            np.where(np.arange(4)[:, None] == 2, -force, force), np.zeros((4, 3)), np.zeros(3), [0, 0.1, 0],
            [0, -0.1, 0], deck_height=0.0)),
    ]
    return [Case(target, f"{name} ({k})", lambda name=name, call=call: _naming(name, call))
            for k, (target, name, call) in enumerate(calls)]


def _model_argument_cases() -> list[Case]:
    """The rest of finding 8 in ``diagrams`` and ``sysid``: arguments of the studies, of the model's systems and
    of identification that raised a bare ValueError, now a ParameterError naming them (or, for a recording's
    skeleton without the top of the head, a DataFormatError naming the field)."""
    import types

    from data_io.analysis.body_com import IPI_JOINT_MAP
    from diagrams.parameters import GRM3D, PLANAR, human_like, single_segment
    from diagrams.sea_trial import IntegratorSettings, make_plant, simulate_trial
    from diagrams.studies.mii_criteria import GrahamCriteria, force_estimators, match_events
    from diagrams.studies.operability import (OperabilityCase, OperabilityPolar, case_motion, centre_of_force,
                                              sole_centre_of_force)
    from diagrams.studies.space_needed import BodyExtent, landmarks_from_centers_of_mass, space_needed
    from diagrams.studies.validation import nrmse, run_all
    from diagrams.systems.controllers import (JointSpringDamperController, LinearStateFeedbackController,
                                              PSM3DController, SensoryController, SensoryControllerParameters)
    from diagrams.systems.kane_plant import KaneModel, inverse_dynamics
    from diagrams.systems.multibody_twin import MultibodyTwin
    from diagrams.systems.ship_motion_source import ShipMotionSource
    from sysid.gains import fit_trial, weighted_gain
    from sysid.inverse_kinematics import link_angles_from_coms, pendulum_kinematics, solve_roll_pitch
    from sysid.personal import _chain, personal_parameters

    person = human_like()
    motion = ship_motion(duration=3.0, rate=50.0)
    n = person.num_free
    force, moment = np.tile([0.0, 0.0, 700.0], (4, 1)), np.zeros((4, 3))
    upright = np.where(np.arange(4)[:, None] == 1, -force, force)  # sample 1 pulls the feet off the deck
    angle = np.linspace(0.0, 0.1, 10)
    coms = np.tile([0.0, 0.0, 0.5], (5, 4, 1))

    def trial(**kw):
        return lambda: simulate_trial(motion, person, **{"duration": 0.2, "engine": "compiled", **kw})

    calls = [
        ("make_plant", "plant", lambda: make_plant(person, plant="opensim")),
        ("make_plant", "translational_input", lambda: make_plant(person, translational_input="jerk")),
        ("simulate_trial", "engine", trial(engine="rk4")),
        ("simulate_trial", "engine", trial(engine="compiled", stop_condition=lambda context: False)),
        ("simulate_trial", "engine", trial(integrator=IntegratorSettings(fixed_step=True))),
        ("simulate_trial", "engine", trial(meshcat=object())),
        ("simulate_trial", "initial_state", trial(initial_state=np.zeros(3))),
        ("simulate_trial", "plant", trial(plant="opensim", engine="drake")),
        ("TrialResult.correlation", "frame", lambda: trial(duration=0.1)().correlation(frame="ship")),
        ("SensoryControllerParameters", "error_reference", lambda: SensoryControllerParameters(error_reference="up")),
        ("SensoryControllerParameters", "error_rates", lambda: SensoryControllerParameters(error_rates="relative")),
        ("SensoryControllerParameters", "distribution", lambda: SensoryControllerParameters(distribution=(1.0,))),
        ("SensoryControllerParameters", "output_scaling", lambda: SensoryControllerParameters(output_scaling=(1.0,))),
        ("SensoryController", "plant_params.free", lambda: SensoryController(single_segment())),
        ("PSM3DController", "plant_params.free", lambda: PSM3DController(single_segment(free=GRM3D))),
        ("JointSpringDamperController", "stiffness", lambda: JointSpringDamperController(person, np.ones(7),
                                                                                         np.ones(12))),
        ("LinearStateFeedbackController", "gain", lambda: LinearStateFeedbackController(person, np.zeros((12, 3)))),
        ("KaneModel", "translational_input", lambda: KaneModel(person, "jerk")),
        ("KaneModel.evaluate", "q, v, ship, tau", lambda: KaneModel(person).evaluate(np.zeros(n), np.zeros(n),
                                                                                     np.zeros(12), np.zeros(3))),
        ("inverse_dynamics", "q", lambda: inverse_dynamics(person, np.zeros((4, 12)), np.zeros((4, 2)),
                                                           np.zeros((4, n)), np.zeros((4, n)))),
        ("inverse_dynamics", "v[sample 2]", lambda: inverse_dynamics(
            person, np.zeros((4, 12)), np.zeros((4, n)), np.where(np.arange(4)[:, None] == 2, np.nan, 0.0)
            * np.ones((4, n)), np.zeros((4, n)))),
        ("inverse_dynamics", "ship_motion_vectors", lambda: inverse_dynamics(person, np.full((4, 12), np.inf),
                                                                     np.zeros((4, n)), np.zeros((4, n)),
                                                                     np.zeros((4, n)))),
        ("MultibodyTwin", "translational_input", lambda: MultibodyTwin(person, translational_input="jerk")),
        ("ShipMotionSource", "translational_output", lambda: ShipMotionSource(motion, "jerk")),
        ("ShipMotionSource", "motion", lambda: ShipMotionSource(dataclasses.replace(
            motion, time=motion.time[:1], angles=motion.angles[:1], angular_velocity=motion.angular_velocity[:1],
            angular_acceleration=motion.angular_acceleration[:1], acceleration=motion.acceleration[:1]))),
        ("centre_of_force", "vertical_force[sample 1]", lambda: centre_of_force(moment, upright[:, 2])),
        ("sole_centre_of_force", "reaction_force[sample 1, 'z']", lambda: sole_centre_of_force(
            moment, upright, ankle_height=0.07)),
        ("sole_centre_of_force", "reaction_force", lambda: sole_centre_of_force(moment, force[:, :2],
                                                                                ankle_height=0.07)),
        ("sole_centre_of_force", "ankle_height", lambda: sole_centre_of_force(moment, force, ankle_height=np.nan)),
        ("case_motion", "duration", lambda: case_motion(OperabilityCase(), duration=-1.0, sample_rate=20.0)),
        ("case_motion", "sample_rate", lambda: case_motion(OperabilityCase(), duration=10.0, sample_rate=0.0)),
        ("OperabilityPolar.rates", "criterion", lambda: OperabilityPolar(
            np.zeros(1), ((0.0, 0.0, 0.0),), np.empty((1, 1), object)).rates("rice")),
        ("GrahamCriteria", "com_height", lambda: GrahamCriteria(com_height=0.01)),
        ("GrahamCriteria", "friction", lambda: GrahamCriteria(friction=0.0)),
        ("GrahamCriteria", "inertia_factor", lambda: GrahamCriteria(inertia_factor=-1.0)),
        ("GrahamCriteria", "vertical_force", lambda: GrahamCriteria(vertical_force="normal")),
        ("force_estimators", "time", lambda: force_estimators(np.zeros((4, 12)))),
        ("force_estimators", "ship_motion", lambda: force_estimators(np.zeros((4, 9)), time=np.arange(4.0))),
        ("force_estimators", "translational_input", lambda: force_estimators(motion, translational_input="jerk")),
        ("match_events", "window", lambda: match_events([1.0], [1.5], window=(2.0, -0.5))),
        ("BodyExtent.reach", "landmark", lambda: BodyExtent().reach("knee", np.array([1.0, 0.0]))),
        ("landmarks_from_centers_of_mass", "centers", lambda: landmarks_from_centers_of_mass(
            types.SimpleNamespace(axes="BVH"), np.zeros(3))),
        ("space_needed", "landmarks", lambda: space_needed(np.arange(4.0), {"knee": np.zeros((4, 3))},
                                                           direction=0.0)),
        ("space_needed", "landmarks['head']", lambda: space_needed(np.arange(4.0), {"head": np.zeros((3, 3))},
                                                                   direction=0.0)),
        ("nrmse", "validated", lambda: nrmse(np.zeros((4, 2)), np.zeros((5, 2)))),
        ("run_all", "tables", lambda: run_all(tables=("9.9",))),
        ("fit_trial", "moment", lambda: fit_trial(angle, angle[:5])),
        ("fit_trial", "moment[sample 4]", lambda: fit_trial(angle, np.where(np.arange(10) == 4, np.nan, angle))),
        ("fit_trial", "moment", lambda: fit_trial(angle, np.ones(10))),
        ("weighted_gain", "slopes", lambda: weighted_gain([], [])),
        ("weighted_gain", "correlations[1]", lambda: weighted_gain([900.0, 950.0], [0.8, -0.2])),
        ("solve_roll_pitch", "a[sample 0]", lambda: solve_roll_pitch(np.array([[1.0, 0.0, 0.0]]),
                                                                     np.array([0.0, 0.8, 0.6]))),
        ("link_angles_from_coms", "link_coms", lambda: link_angles_from_coms(np.zeros((5, 3, 3)), person)),
        ("link_angles_from_coms", "link_coms[sample 3]", lambda: link_angles_from_coms(
            np.where(np.arange(5)[:, None, None] == 3, np.nan, coms), person)),
        ("pendulum_kinematics", "params.free", lambda: pendulum_kinematics(np.arange(5) * 0.01, coms,
                                                                           human_like(free=PLANAR))),
        ("personal_parameters", "trials", lambda: personal_parameters([], 78.0)),
    ]
    cases = [Case(target, f"{name} ({k})", lambda name=name, call=call: _naming(name, call))
             for k, (target, name, call) in enumerate(calls)]
    headless = types.SimpleNamespace(name="subject01_trial1", joints={"Hips": np.zeros((3, 3))})
    cases.append(Case("personal_parameters", "a skeleton without the top of the head", lambda: _locating(
        "joints", lambda: _chain(headless, IPI_JOINT_MAP))))
    return cases


def _locating(field: str, run):
    """``run``; a DataFormatError it raises must name ``field`` (else an AssertionError, a crash)."""
    try:
        run()
    except DataFormatError as error:
        assert error.field == field, f"{error} names field {error.field!r}, not {field!r}"
        raise


def _naming(name: str, run):
    """``run``; a ParameterError it raises must name ``name`` (else an AssertionError, a crash)."""
    try:
        run()
    except ParameterError as error:
        assert error.name == name, f"{error} names {error.name!r}, not {name!r}"
        raise


def _limited(limit: int, run):
    """``run`` with :data:`data_io._files.FILE_SIZE_LIMIT` at ``limit`` bytes, so that a bomb is small."""
    def call():
        import data_io._files as files
        saved = files.FILE_SIZE_LIMIT
        files.FILE_SIZE_LIMIT = limit
        try:
            run()
        finally:
            files.FILE_SIZE_LIMIT = saved
    return call


def _bomb_cases(files: dict[str, Path], folder: Path) -> list[Case]:
    """Decompression bombs (issue 31): a valid recording padded with 8 MiB of blanks and compressed (a few kB),
    read with the limit at 4 MiB; the reader refuses it naming the file and the limit, not a MemoryError."""
    import gzip
    import lzma

    from data_io.instruments.bvh import read_bvh
    from data_io.instruments.load_cell import read_load_cell_csv
    from data_io.instruments.seapath import read_seapath
    from data_io.instruments.tekscan import read_tekscan_ascii
    from data_io.synthetic.study import expand_study

    readers = {"bvh": ("read_bvh", lambda p: read_bvh(p, length_unit=0.01)),
               "load_cell": ("read_load_cell_csv", read_load_cell_csv),
               "tekscan": ("read_tekscan_ascii", read_tekscan_ascii), "seapath": ("read_seapath", read_seapath)}
    limit, padding = 4 << 20, b" " * (8 << 20)
    cases = []
    for kind, (target, reader) in readers.items():
        for suffix, compress in ((".xz", lambda b: lzma.compress(b, format=lzma.FORMAT_XZ)),
                                 (".gz", lambda b: gzip.compress(b, mtime=0))):
            path = folder / f"bomb_{kind}{files[kind].suffix}{suffix}"
            path.write_bytes(compress(files[kind].read_bytes() + padding))
            cases.append(Case(target, f"{suffix} bomb ({path.stat().st_size} bytes, 8 MiB expanded; limit 4 MiB)",
                              _limited(limit, lambda p=path, r=reader: r(p)), path))
        plain = folder / f"big_{kind}{files[kind].suffix}"
        plain.write_bytes(files[kind].read_bytes() + padding)
        cases.append(Case(target, "plain file larger than the limit", _limited(limit, lambda p=plain, r=reader: r(p)),
                          plain))
    study = folder / "bomb_study"
    (study / "trial01").mkdir(parents=True, exist_ok=True)
    bomb = study / "trial01" / "load_cell.csv.xz"
    bomb.write_bytes(lzma.compress(files["load_cell"].read_bytes() + padding, format=lzma.FORMAT_XZ))

    def expand():
        expand_study(study, folder / "bomb_study_expanded")
        raise AssertionError("expand_study accepted a bomb")

    cases.append(Case("expand_study", "an xz bomb in the study", _limited(limit, expand), bomb))
    return cases


def catalogue(folder: Path) -> list[Case]:
    files = write_valid_files(folder / "valid")
    (folder / "existing.txt").write_text("keep me")
    return (_reader_cases(files, folder) + _writer_cases(folder) + _entry_point_cases(folder)
            + _cli_cases(files, folder) + _bomb_cases(files, folder) + _output_cases(folder)
            + _study_file_cases(folder) + _grid_cases(folder) + _synthetic_cases(folder)
            + _export_cases(folder) + _parser_cases(files, folder) + _argument_cases(files, folder))


# ---------------------------------------------------------------------------
# The test, and the counts
# ---------------------------------------------------------------------------

#: s, a watchdog, not a measurement: a case still running after this long is a hang. The slowest case takes
#: about a second on a quiet machine; the limit is that many times over so that a busy machine (two CPU
#: hogs beside the suite) never turns a slow refusal into a "hang", while a real hang, which never ends,
#: is still caught.
CASE_TIME_LIMIT = 300.0


def outcome(case: Case) -> tuple[str, str]:
    """("clean", message) for a located package error; otherwise "silent", "crash" or "hang"."""
    before = case.file.read_bytes() if case.file is not None else None

    def timeout(signum, frame):
        raise TimeoutError

    previous = signal.signal(signal.SIGALRM, timeout)
    signal.setitimer(signal.ITIMER_REAL, CASE_TIME_LIMIT)
    try:
        case.run()
        result = ("silent", "accepted")
    except TimeoutError:
        result = ("hang", f"over {CASE_TIME_LIMIT} s")
    except PACKAGE_ERRORS as error:
        located = case.file is None or getattr(error, "file", None) is not None
        result = ("clean", str(error)) if located else ("crash", f"no file named: {error}")
    except (Exception, RecursionError) as error:  # noqa: BLE001 - what the catalogue counts
        result = ("crash", f"{type(error).__name__}: {error}")
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    if before is not None and case.file.read_bytes() != before:
        result = ("crash", "the input file changed")
    return result


@pytest.fixture(scope="module")
def cases(tmp_path_factory):
    return catalogue(tmp_path_factory.mktemp("catalogue"))


def test_every_hostile_input_is_refused_with_a_located_package_error(cases):
    failures = [f"{c.target}: {c.name}: {kind}: {message}" for c in cases
                for kind, message in [outcome(c)] if kind != "clean"]
    assert not failures, f"{len(failures)} of {len(cases)} cases:\n" + "\n".join(failures[:40])
    assert len(cases) > 400


def test_writer_failures_leave_the_destination_and_the_link_target_as_they_were(cases, tmp_path_factory):
    folder = Path(next(c.file for c in cases if c.file is not None)).parent
    assert (folder / "existing.txt").read_text() == "keep me"  # the symbolic link was never written through
    assert not list(folder.glob("*.tmp"))  # no temporary file left behind


def table(cases) -> str:
    counts: dict[str, dict[str, int]] = {}
    started = time.perf_counter()
    for case in cases:
        kind, _ = outcome(case)
        row = counts.setdefault(case.target, {"clean": 0, "silent": 0, "crash": 0, "hang": 0})
        row[kind] += 1
    lines = ["| target | inputs | clean errors | silent wrong data | obscure crashes | hangs |",
             "| --- | ---: | ---: | ---: | ---: | ---: |"]
    for target, row in counts.items():
        lines.append(f"| {target} | {sum(row.values())} | {row['clean']} | {row['silent']} | {row['crash']} | "
                     f"{row['hang']} |")
    total = {k: sum(r[k] for r in counts.values()) for k in ("clean", "silent", "crash", "hang")}
    lines.append(f"| all | {sum(total.values())} | {total['clean']} | {total['silent']} | {total['crash']} | "
                 f"{total['hang']} |")
    return "\n".join(lines) + f"\n({time.perf_counter() - started:.1f} s)\n"


if __name__ == "__main__":
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        sys.stdout.write(table(catalogue(Path(tmp))))
