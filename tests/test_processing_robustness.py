"""A trial's processing on what a thesis-sized study throws at it (data_io.trial_processing, chapter 3).

The six-minute trials of the 48-trial study broke three things that the one-minute bundled sample did
not: a load cell whose stomp hid in the ship-swung load (data_io.sync, tests/test_sync.py), an AHRS
whose place in the NAV lay outside a +-120 s window and whose narrow-band motion correlated a wave
period off nearly as well (data_io.instruments.ship_imu, tests/test_ship_imu.py), and NAV logs stored
compressed. Here: every recording reads compressed as it reads plain, a trial processes from the
compressed bundle itself, and an AHRS whose place in the NAV is ambiguous is an error naming its file.
"""

from __future__ import annotations

import numpy as np
import pytest

from data_io.errors import DataFormatError
from data_io.instruments.ahrs_csv import read_ahrs_csv
from data_io.instruments.bvh import IPI_LENGTH_UNIT, read_bvh
from data_io.instruments.head_imu import read_head_imu_csv
from data_io.instruments.load_cell import read_load_cell_csv
from data_io.instruments.seapath import read_seapath
from data_io.instruments.tekscan import read_tekscan_ascii
from data_io.ship_motion import ShipMotion, fill_derivatives
from data_io.synthetic.sample import bundled_folder, sample_study
from data_io.synthetic.study import read_study
from data_io.trial_processing import nav_motion, process_trial


@pytest.fixture(scope="module")
def plain():
    return sample_study()


@pytest.fixture(scope="module")
def compressed():
    return read_study(bundled_folder())


READERS = {
    "ahrs": (read_ahrs_csv, ("time", "euler_zyx", "angular_velocity", "specific_force")),
    "head_imu": (read_head_imu_csv, ("time", "acceleration", "angular_velocity")),
    "load_cell": (read_load_cell_csv, ("time", "force", "moment")),
    "left_insole": (read_tekscan_ascii, ("time", "values", "valid")),
    "motion_capture": (lambda path: read_bvh(path, length_unit=IPI_LENGTH_UNIT), ("time", "motion")),
}


@pytest.mark.parametrize("stream", sorted(READERS))
def test_every_recording_reads_compressed_as_it_reads_plain(plain, compressed, stream):
    reader, fields = READERS[stream]
    packed_path, plain_path = compressed.trials[1].path(stream), plain.trials[1].path(stream)
    assert packed_path.suffix == ".xz" and plain_path.suffix != ".xz"
    packed, unpacked = reader(packed_path), reader(plain_path)
    for name in fields:
        np.testing.assert_array_equal(getattr(packed, name), getattr(unpacked, name), err_msg=f"{stream} {name}")


def test_nav_logs_read_compressed_as_they_read_plain(plain, compressed):
    logs = compressed.nav_logs("subject01")
    assert logs and all(path.name.endswith(".txt.xz") for path in logs)
    for packed, unpacked in zip(logs, plain.nav_logs("subject01")):
        np.testing.assert_array_equal(read_seapath(packed).time, read_seapath(unpacked).time)
    a, b = nav_motion(logs, compressed.platform["nav"]), nav_motion(plain.nav_logs("subject01"), plain.platform["nav"])
    np.testing.assert_array_equal(a.angles, b.angles)


@pytest.mark.slow
def test_a_trial_processes_from_the_compressed_bundle_as_from_its_plain_copy(plain, compressed):
    # subject01 trial 2: a faulty AHRS stretch the NAV stands in for, a NAV file boundary inside it
    results = []
    for study in (compressed, plain):
        trial = next(t for t in study.trials if (t.subject, t.trial) == ("subject01", 2))
        nav = nav_motion(study.nav_logs("subject01"), study.platform["nav"])
        results.append(process_trial(trial, study.platform, nav=nav))
    packed, unpacked = results
    assert packed.offsets == unpacked.offsets and packed.nav_offset == unpacked.nav_offset
    np.testing.assert_array_equal(packed.ship.acceleration, unpacked.ship.acceleration)


def test_an_ambiguous_place_in_the_nav_names_the_ahrs_file_and_its_time(plain):
    # A NAV whose every channel repeats every 50 s (roll 12.5 s, pitch 10 s, yaw 25 s): each 50 s of offset
    # matches exactly as well as the next, and the error says so rather than pick one.
    trial = plain.trials[0]
    ahrs = read_ahrs_csv(trial.path("ahrs"))
    time = np.arange(ahrs.time[0] - 600.0, ahrs.time[-1] + 600.0, 0.1)
    angles = np.radians([3.0, 2.0, 0.5]) * np.sin(2 * np.pi * np.array([0.08, 0.1, 0.04]) * time[:, None])
    periodic = fill_derivatives(time, angles, np.zeros((time.size, 3)), angle_cutoffs=None,
                                angular_velocity_cutoffs=None)  # fmt: skip
    nav = ShipMotion(periodic.time, periodic.angles, periodic.angular_velocity, periodic.angular_acceleration,
                     periodic.acceleration, deck_point=np.asarray(plain.platform["nav"], float))
    with pytest.raises(DataFormatError, match=r"ahrs\.csv, field 'time': .*clock cannot be placed on the NAV's: "
                                              r"the joint cross-correlation of roll, pitch, .* is ambiguous: "
                                              r"offsets .* s \(r = .*\) and .* s") as error:
        process_trial(trial, plain.platform, nav=nav)
    assert error.value.file == str(trial.path("ahrs")) and error.value.field == "time"


def test_an_insole_that_never_read_a_load_names_its_file(plain, monkeypatch):
    # The right insole's sensels all zero (unplugged): no footprint, so no ankle in it and no centre of force;
    # the error names that insole's file, not an empty mask somewhere in the insole analysis.
    import dataclasses

    import data_io.trial_processing as processing

    trial = plain.trials[0]
    nav = nav_motion(plain.nav_logs(trial.subject), plain.platform["nav"])
    blank_path = str(trial.path("right_insole"))

    def reader(path):
        recording = read_tekscan_ascii(path)
        return dataclasses.replace(recording, values=np.zeros_like(recording.values)) if str(path) == blank_path \
            else recording

    monkeypatch.setattr(processing, "read_tekscan_ascii", reader)
    with pytest.raises(DataFormatError, match=r"empty insole mask.*an insole loaded in some frame") as error:
        process_trial(trial, plain.platform, nav=nav)
    assert error.value.file == blank_path and error.value.field == "values"


def test_a_trial_with_too_little_standing_says_what_took_the_time(plain, monkeypatch):
    """A trial whose steps leave under 10 s of standing on both feet (a seed's rough sea: 16 steps in a minute
    on top of the AHRS's 15-s faulty stretch) cannot give the mass or the insoles' calibration; the error says
    how much the faulty stretch and the steps took, not only that too little was left. Here the bundled trial
    with the AHRS fault and a step, its steps' margin widened to 40 s so that the steps take the rest of the trial."""
    import data_io.trial_processing as processing

    trial = next(t for t in plain.trials if t.subject == "subject01" and t.trial == 2)
    nav = nav_motion(plain.nav_logs(trial.subject), plain.platform["nav"])
    monkeypatch.setattr(processing, "STEP_MARGIN", 40.0)
    with pytest.raises(DataFormatError, match=r"faulty stretch and [\d.]+ s within 40.0 s of the \d+ steps") as error:
        process_trial(trial, plain.platform, nav=nav)
    assert error.value.field == "time" and "at least 10 s of standing on both feet" in str(error.value)
    faulty = float(str(error.value).split("of those, ")[1].split(" s")[0])
    assert 12.0 < faulty < 16.0  # the truth's faulty stretch, 13.5 s of its own clock
