"""Tests of data_io.instruments.tekscan: Tekscan ASCII format, units, bad input, round trip."""

import numpy as np
import pytest

import data_io.instruments.tekscan as tekscan
from data_io.analysis.insole_footprint import estimate_ankle_location, fill_convex_hull
from data_io.errors import DataFormatError
from data_io.instruments.tekscan import REQUIRED_HEADER_KEYS, InsoleRecording, read_tekscan_ascii, write_tekscan_ascii
from data_io.synthetic.insoles import synthetic_footprint, synthetic_insole_recording

SENSEL_AREA = 0.258064e-4  # m^2, 0.508 cm x 0.508 cm


def _header(rows=3, cols=4, units="KPa", start=1, end=2, **changes):
    keys = {
        "ROWS": str(rows), "COLS": str(cols), "ROW_SPACING": "0.508 cm", "COL_SPACING": "0.508 cm",
        "SENSEL_AREA": "0.258064 cm2", "SECONDS_PER_FRAME": "0.01", "UNITS": units,
        "START_FRAME": str(start), "END_FRAME": str(end),
    }  # fmt: skip
    keys.update(changes)
    return "".join(f"{k} {v}\n" for k, v in keys.items() if v is not None) + "ASCII_DATA @@\n\n"


def _frames(frames):
    text = ""
    for k, frame in enumerate(frames, start=1):
        text += f"Frame {k}\n" + "".join(",".join(str(v) for v in row) + "\n" for row in frame) + "\n"
    return text


def _write(tmp_path, text, name="insole.asf"):
    path = tmp_path / name
    path.write_text(text)
    return path


FRAME = [[0, 10, 20, 0], [5, "B", 15, 0], [0, 0, 100, 0]]


def test_units_convert_to_newtons_per_sensel_at_the_boundary(tmp_path):
    path = _write(tmp_path, _header() + _frames([FRAME, FRAME]))
    recording = read_tekscan_ascii(path)
    assert recording.unit == "N"
    # 100 kPa on 0.258064 cm^2 is 2.58064 N
    assert recording.values[0, 2, 2] == pytest.approx(100e3 * SENSEL_AREA, rel=1e-12)
    assert recording.row_spacing == pytest.approx(5.08e-3, rel=1e-12)  # cm -> m
    assert recording.pressure()[1, 0, 1] == pytest.approx(10e3, rel=1e-12)  # back to Pa
    assert not recording.valid[1, 1] and recording.values[:, 1, 1].max() == 0.0  # 'B' is blank
    assert recording.time[1] == pytest.approx(0.01)
    tabs = read_tekscan_ascii(_write(tmp_path, _header().replace(" ", "\t", 1) + _frames([FRAME, FRAME]), "t.asf"))
    assert tabs.values[0, 2, 2] == recording.values[0, 2, 2]  # KEY<tab>value is read too
    psi = read_tekscan_ascii(_write(tmp_path, _header(units="PSI") + _frames([FRAME, FRAME]), "psi.asf"))
    assert psi.values[0, 2, 2] == pytest.approx(100 * 6894.757293168361 * SENSEL_AREA, rel=1e-12)
    newtons = read_tekscan_ascii(_write(tmp_path, _header(units="N") + _frames([FRAME, FRAME]), "n.asf"))
    assert newtons.values[0, 2, 2] == 100.0
    raw = read_tekscan_ascii(_write(tmp_path, _header(units="Raw") + _frames([FRAME, FRAME]), "raw.asf"))
    assert raw.unit == "raw" and raw.values[0, 2, 2] == 100.0
    with pytest.raises(ValueError, match="raw counts have no pressure"):
        raw.pressure()


def test_write_read_round_trip_within_the_written_rounding(tmp_path):
    insole, footprint = synthetic_footprint()
    ankle = estimate_ankle_location(fill_convex_hull(footprint))
    t = np.arange(200) * 0.01
    centre = np.column_stack([0.05 + 0.03 * np.sin(t), 0.005 * np.cos(3 * t)])
    recording = synthetic_insole_recording(400 + 100 * np.sin(2 * t), centre, footprint, ankle, insole=insole,
                                           start_frame=7)
    before = recording.values.copy()
    for crlf in (True, False):
        path = tmp_path / f"round_{crlf}.asf"
        write_tekscan_ascii(path, recording, units="KPa", decimals=2, crlf=crlf)
        back = read_tekscan_ascii(path)
        half_step = 0.5 * 0.01e3 * recording.sensel_area  # N: half of the last written kPa digit
        assert np.abs(back.values - recording.values).max() <= half_step * (1 + 1e-9)
        assert np.array_equal(back.valid, insole)
        assert np.array_equal(back.frame_numbers, 7 + np.arange(200))
        assert back.sensel_area == pytest.approx(recording.sensel_area, rel=1e-6)
    assert np.array_equal(recording.values, before)  # input untouched


def test_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    path = _write(tmp_path, "old contents\n")
    recording = InsoleRecording(np.ones((2, 3, 4)), np.ones((3, 4), bool), [1, 2], 0.01, 5e-3, 5e-3, 25e-6)

    def fail(*args):
        raise RuntimeError("disk full")

    monkeypatch.setattr(tekscan, "_format_frames", fail)
    with pytest.raises(RuntimeError):
        write_tekscan_ascii(path, recording)
    assert path.read_text() == "old contents\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["insole.asf"]


@pytest.mark.parametrize("key", REQUIRED_HEADER_KEYS)
def test_missing_header_key_is_named(tmp_path, key):
    path = _write(tmp_path, _header(**{key: None}) + _frames([FRAME, FRAME]))
    with pytest.raises(DataFormatError) as error:
        read_tekscan_ascii(path)
    assert error.value.field == key


def test_cols_contradicting_the_lines_is_reported_with_line_and_frame(tmp_path):
    path = _write(tmp_path, _header(cols=5) + _frames([FRAME, FRAME]))
    with pytest.raises(DataFormatError, match="row 0 has 4 values; header says COLS 5") as error:
        read_tekscan_ascii(path)
    assert error.value.field == "COLS" and error.value.frame == 0
    assert error.value.line == 13  # 9 header keys, ASCII_DATA, a blank line, "Frame 1" (line 12), then the row


def test_rows_contradicting_the_lines_is_reported(tmp_path):
    with pytest.raises(DataFormatError) as error:  # frames hold 3 rows, header says 2
        read_tekscan_ascii(_write(tmp_path, _header(rows=2) + _frames([FRAME, FRAME])))
    assert error.value.field == "ROWS"
    with pytest.raises(DataFormatError, match="cut short") as error:  # header says 4
        read_tekscan_ascii(_write(tmp_path, _header(rows=4) + _frames([FRAME, FRAME]), "b.asf"))
    assert error.value.field == "ROWS"


def test_frame_cut_short_names_the_frame(tmp_path):
    text = _header() + _frames([FRAME, FRAME])
    text = text[: text.rindex("0,0,100,0")]  # the last row of frame 2 is missing
    with pytest.raises(DataFormatError, match="frame cut short: 2 of 3 rows") as error:
        read_tekscan_ascii(_write(tmp_path, text))
    assert error.value.frame == 1


def test_frame_count_contradicting_end_frame(tmp_path):
    with pytest.raises(DataFormatError, match="file ends after 2 frames") as error:
        read_tekscan_ascii(_write(tmp_path, _header(end=3) + _frames([FRAME, FRAME])))
    assert error.value.field == "END_FRAME"
    with pytest.raises(DataFormatError, match="more frames"):
        read_tekscan_ascii(_write(tmp_path, _header(end=1) + _frames([FRAME, FRAME]), "b.asf"))
    with pytest.raises(DataFormatError, match="before START_FRAME"):
        read_tekscan_ascii(_write(tmp_path, _header(start=5, end=2) + _frames([FRAME, FRAME]), "c.asf"))


def test_a_key_given_twice_with_different_values_is_contradictory(tmp_path):
    text = _header().replace("COLS 4\n", "COLS 4\nFRAME_RATE 100\nROWS 2\n") + _frames([FRAME, FRAME])
    with pytest.raises(DataFormatError, match="ROWS is given twice") as error:
        read_tekscan_ascii(_write(tmp_path, text))
    assert error.value.line == 4


def test_sensel_area_contradicting_the_spacing(tmp_path):
    path = _write(tmp_path, _header(SENSEL_AREA="0.5 cm2") + _frames([FRAME, FRAME]))
    with pytest.raises(DataFormatError, match="contradicts") as error:
        read_tekscan_ascii(path)
    assert error.value.field == "SENSEL_AREA"


def test_negative_pressure_is_an_error_naming_frame_row_and_line(tmp_path):
    bad = [row[:] for row in FRAME]
    bad[2][1] = -3
    with pytest.raises(DataFormatError, match="negative pressure -3.0 KPa at row 2, column 1") as error:
        read_tekscan_ascii(_write(tmp_path, _header() + _frames([FRAME, bad])))
    assert error.value.frame == 1 and error.value.line == 20  # row 2 of "Frame 2" (line 17)


def test_unparseable_value_and_unknown_units(tmp_path):
    bad = [row[:] for row in FRAME]
    bad[0][3] = "x"
    with pytest.raises(DataFormatError, match="could not parse the value at row 0, column 3"):
        read_tekscan_ascii(_write(tmp_path, _header() + _frames([bad, FRAME])))
    with pytest.raises(DataFormatError) as error:
        read_tekscan_ascii(_write(tmp_path, _header(units="furlongs") + _frames([FRAME, FRAME]), "u.asf"))
    assert error.value.field == "UNITS"


ASYMMETRIC = [[0, 0, 90, 0], [0, 40, 20, 0], [10, 0, 0, 0]]  # toe to the right, heel to the left


@pytest.mark.parametrize("key", ["MIRROR_ROW", "MIRROR_COL"])
def test_mirror_keys_set_to_1_are_refused(tmp_path, key):
    text = _header(**{key: "1"}) + _frames([ASYMMETRIC, ASYMMETRIC])
    path = _write(tmp_path, text)
    with pytest.raises(DataFormatError, match=key) as error:
        read_tekscan_ascii(path)
    assert error.value.field == key and error.value.file == str(path)
    assert error.value.line == text.splitlines().index(f"{key} 1") + 1


def test_mirror_keys_set_to_0_read_the_grid_as_listed(tmp_path):
    text = _header(MIRROR_ROW="0", MIRROR_COL="0", UNITS="N") + _frames([ASYMMETRIC, ASYMMETRIC])
    recording = read_tekscan_ascii(_write(tmp_path, text))
    assert recording.values[1].tolist() == ASYMMETRIC  # row 0 the toe end, columns to the right
    assert recording.header["MIRROR_ROW"] == "0"
    with pytest.raises(DataFormatError, match="MIRROR_COL"):
        read_tekscan_ascii(_write(tmp_path, _header(MIRROR_COL="yes") + _frames([ASYMMETRIC] * 2)))
