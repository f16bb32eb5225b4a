"""Tests of data_io.instruments.load_cell: eq. 3.14-3.15 rotation, CSV format and units, Table 3.4 filtering, clocks."""

import numpy as np
import pytest

import data_io.instruments.load_cell as load_cell
from data_io.errors import DataFormatError
from data_io.filtering import LOAD_CELL_CUTOFFS
from data_io.instruments.load_cell import (
    LoadCellRecording,
    filter_load_cell,
    load_cell_rotation,
    overlapping_trials,
    read_load_cell_csv,
    resample_load_cell,
    to_model_frame,
    write_load_cell_csv,
)
from data_io.synthetic.load_cell import synthetic_load_cell_recording

HEADER = "time (s),Fx (N),Fy (N),Fz (N),Tx (N m),Ty (N m),Tz (N m)\n"


def _recording(n=1000, rate=100.0, start=0.0, seed=0):
    rng = np.random.default_rng(seed)
    t = start + np.arange(n) / rate
    force = np.column_stack([10 * np.sin(t), 5 * np.cos(2 * t), 400 + 30 * np.sin(0.5 * t)]) + rng.standard_normal((n, 3))
    moment = np.column_stack([2 * np.sin(t), np.cos(t), 0.1 * t]) + 0.1 * rng.standard_normal((n, 3))
    return LoadCellRecording(t, force, moment)


def test_rotation_is_135_degrees_about_z_eq_3_15():
    R = load_cell_rotation()
    assert R @ R.T == pytest.approx(np.eye(3), abs=1e-15)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-15)
    assert R @ [1.0, 0, 0] == pytest.approx([-np.sqrt(0.5), np.sqrt(0.5), 0.0], abs=1e-15)
    assert R @ [0, 0, 1.0] == pytest.approx([0, 0, 1.0])


def test_model_frame_force_round_trips_through_the_instrument_frame():
    t = np.arange(50) * 0.01
    force = np.tile([30.0, -12.0, 410.0], (50, 1))  # model frame: forward, starboard, up
    moment = np.tile([1.0, 2.0, -0.5], (50, 1))
    recorded = synthetic_load_cell_recording(t, force, moment)
    assert recorded.force[0] != pytest.approx(force[0])  # the instrument sees other axes
    model = to_model_frame(recorded)
    assert model.force == pytest.approx(force, abs=1e-12)
    assert model.moment == pytest.approx(moment, abs=1e-12)
    assert np.linalg.norm(recorded.force, axis=1) == pytest.approx(np.linalg.norm(force, axis=1))
    with pytest.raises(ValueError, match="already in the model frame"):
        to_model_frame(model)


def test_csv_round_trip_and_start_time(tmp_path):
    recording = _recording(start=12.5)
    path = tmp_path / "lc.csv"
    write_load_cell_csv(path, recording)
    back = read_load_cell_csv(path)
    assert back.time[0] == pytest.approx(12.5, abs=1e-12)
    assert np.abs(back.time - recording.time).max() < 1e-6
    assert np.abs(back.force - recording.force).max() <= 5e-7  # six decimals written
    assert np.abs(back.moment - recording.moment).max() <= 5e-7


def test_units_in_the_header_convert_to_si(tmp_path):
    path = tmp_path / "lbf.csv"
    path.write_text("time (ms),Fx (lbf),Fy (lbf),Fz (kN),Tx (N mm),Ty (lbf in),Tz (N m)\n"
                    "0,1,2,0.4,1000,1,3\n10,1,2,0.4,1000,1,3\n20,1,2,0.4,1000,1,3\n")
    recording = read_load_cell_csv(path)
    assert recording.time[1] == pytest.approx(0.01)
    assert recording.force[0] == pytest.approx([4.4482216152605, 8.896443230521, 400.0])
    assert recording.moment[0] == pytest.approx([1.0, 0.1129848290276167, 3.0])


@pytest.mark.parametrize(
    "text, field, line",
    [
        ("time (s),Fy (N),Fx (N),Fz (N),Tx (N m),Ty (N m),Tz (N m)\n0,1,2,3,4,5,6\n", "Fx", 1),  # order
        ("time (s),Fx (N),Fy (N),Fz (N),Tx (N m),Ty (N m),Tz (psi)\n0,1,2,3,4,5,6\n", "Tz", 1),  # unit
        (HEADER + "0,1,2,3,4,5,6\n0.01,1,2,x,4,5,6\n", "Fz", 3),  # number
        (HEADER + "0,1,2,3,4,5,6\n0.01,1,2,3,4,5\n", None, 3),  # short row
        (HEADER + "0,1,2,3,4,5,6\n0.01,1,2,nan,4,5,6\n", "Fz", 3),  # NaN, named by its column
        (HEADER + "0,1,2,3,4,5,6\n0.00,1,2,3,4,5,6\n", "time", 3),  # clock stops
        # comment and blank lines inside the data block count as lines of the file
        ("# start_time_s = 0\n" + HEADER + "0,1,2,3,4,5,6\n# note\n\n0.01,1,2,3,4,5,6\n"
         "0.02,1,2,3,4,5,6\n0.03,1,2,nan,4,5,6\n", "Fz", 8),
        (HEADER + "0,1,2,3,4,5,6\n\n# note\n0.01,1,2,3,4,5,6\n  \n0.005,1,2,3,4,5,6\n", "time", 7),
        (HEADER + "0,1,2,3,4,5,6\n# note\n0.01,1,2,3,4,inf,6\n", "Ty", 4),
    ],
)
def test_bad_files_name_the_field_and_line(tmp_path, text, field, line):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(DataFormatError) as error:
        read_load_cell_csv(path)
    assert error.value.field == field and error.value.line == line


def test_failed_write_leaves_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "lc.csv"
    path.write_text("previous\n")

    def fail(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(load_cell.os, "replace", fail)
    with pytest.raises(OSError):
        write_load_cell_csv(path, _recording())
    assert path.read_text() == "previous\n"
    assert [p.name for p in tmp_path.iterdir()] == ["lc.csv"]


def test_table_3_4_filter_keeps_body_sway_and_removes_fast_noise():
    t = np.arange(6000) * 0.01
    slow = 40 * np.sin(2 * np.pi * 0.3 * t)  # N, ship-motion band
    fast = 5 * np.sin(2 * np.pi * 15 * t)  # N, well above 2-3 Hz
    force = np.column_stack([slow + fast, slow + fast, 400 + slow + fast])
    recording = LoadCellRecording(t, force, np.column_stack([slow + fast] * 3) / 100)
    filtered = filter_load_cell(recording, LOAD_CELL_CUTOFFS)
    inner = slice(500, -500)
    assert np.abs(filtered.force[inner, 2] - 400 - slow[inner]).max() < 0.01 * 40  # 1 % of the sway
    assert np.abs(filtered.moment[inner, 0] - slow[inner] / 100).max() < 0.01 * 0.4
    with pytest.raises(ValueError, match="filter before"):
        filter_load_cell(to_model_frame(recording))
    assert np.array_equal(recording.force, force)  # input untouched


def test_a_clock_that_overlaps_no_trial_is_an_error():
    recording = _recording(start=100.0)  # 100..109.99 s on its own clock
    trials = [(0.0, 60.0), (200.0, 260.0)]
    assert overlapping_trials(recording, trials, offset=150.0) == [1]
    with pytest.raises(DataFormatError, match="overlaps no trial"):
        overlapping_trials(recording, trials)  # offset 0: 100..110 s, between the trials
    with pytest.raises(DataFormatError, match="covers"):
        resample_load_cell(recording, np.linspace(95.0, 105.0, 11))


def test_resampling_onto_another_clock_is_linear_interpolation():
    recording = _recording()
    t = np.linspace(2.0, 5.0, 301) + 0.003
    resampled = resample_load_cell(recording, t + 1.0, offset=1.0)  # reference clock = own + 1 s
    assert resampled.force[:, 1] == pytest.approx(np.interp(t, recording.time, recording.force[:, 1]))


def test_a_negative_vertical_force_names_the_file_and_field_and_suggests_force_sign(tmp_path):
    # ATI's convention: the file holds the foot's action on the cell, Fz down (negative) when standing.
    path = tmp_path / "ati.csv"
    path.write_text(HEADER + "".join(f"{k / 100},3,-4,{-400 - k},1,-2,0.5\n" for k in range(5)))
    with pytest.raises(DataFormatError, match="vertical force is negative") as error:
        read_load_cell_csv(path)
    assert error.value.file == str(path) and error.value.field == "Fz"
    assert "force_sign=-1" in str(error.value)
    reaction = read_load_cell_csv(path, force_sign=-1)
    assert reaction.force[:, 2] == pytest.approx(400.0 + np.arange(5))  # deck on foot: up
    assert reaction.force[0] == pytest.approx([-3.0, 4.0, 400.0])
    assert reaction.moment[0] == pytest.approx([-1.0, 2.0, -0.5])  # the reaction's moment, too
    with pytest.raises(ValueError, match="force_sign"):
        read_load_cell_csv(path, force_sign=2)


def test_force_sign_default_keeps_the_recorded_reaction(tmp_path):
    path = tmp_path / "lc.csv"
    recording = _recording()
    write_load_cell_csv(path, recording)
    assert read_load_cell_csv(path).force[:, 2] == pytest.approx(recording.force[:, 2], abs=5e-7)
