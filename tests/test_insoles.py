"""Tests of data_io.instruments.insoles: Tekscan ASCII format, units, bad input, calibration, masks, outlines, force centres."""

import numpy as np
import pytest

import data_io.instruments.insoles as insoles
from data_io.errors import DataFormatError
from data_io.instruments.insoles import (
    F_SCAN_SPACING,
    REQUIRED_HEADER_KEYS,
    AnkleLocation,
    InsoleRecording,
    apply_calibration,
    calibrate_insole,
    calibrate_trials,
    estimate_ankle_location,
    fill_convex_hull,
    force_centre,
    insole_mask,
    insole_outline,
    plot_mask_hull,
    read_tekscan_ascii,
    sensel_centres,
    summed_pressure_map,
    suppress_stuck_sensels,
    synthetic_footprint,
    synthetic_insole_recording,
    write_tekscan_ascii,
)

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

    monkeypatch.setattr(insoles, "_format_frames", fail)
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


def test_calibration_recovers_the_insoles_scale_and_offset():
    rng = np.random.default_rng(3)
    force = 350 + 120 * np.sin(np.linspace(0, 40, 3000)) + 20 * rng.standard_normal(3000)  # N
    reading = 0.37 * force + 12.0  # the insole: reading = scale * F + offset
    calibration = calibrate_insole(reading + 0.2 * rng.standard_normal(3000), force)
    assert calibration.insole_scale == pytest.approx(0.37, rel=2e-3)
    assert calibration.insole_offset == pytest.approx(12.0, abs=0.5)
    assert calibration.correlation > 0.999
    trials = calibrate_trials([(reading, force), (2 * reading, force)])  # per trial
    assert trials[1].gain == pytest.approx(trials[0].gain / 2, rel=1e-9)


def test_calibration_of_a_synthetic_raw_insole_and_its_applied_force():
    _, footprint = synthetic_footprint()
    ankle = estimate_ankle_location(fill_convex_hull(footprint))
    force = 300 + 100 * np.sin(np.linspace(0, 20, 400))
    centre = np.column_stack([np.full(400, 0.05), np.zeros(400)])
    recording = synthetic_insole_recording(force, centre, footprint, ankle, scale=150.0, offset=2000.0, raw=True)
    calibration = calibrate_insole(recording.total(), force)
    assert calibration.gain == pytest.approx(1 / 150.0, rel=1e-9)
    assert calibration.offset == pytest.approx(-2000.0 / 150.0, rel=1e-9)
    assert np.abs(apply_calibration(recording, calibration) - force).max() < 1e-8


def test_calibration_rejects_a_flat_reading_and_mismatched_lengths():
    with pytest.raises(DataFormatError, match="does not vary"):
        calibrate_insole(np.full(100, 5.0), np.linspace(0, 1, 100))
    with pytest.raises(DataFormatError, match="differ"):
        calibrate_insole(np.ones(10), np.ones(11))


def test_force_centre_of_a_single_loaded_sensel_is_that_sensels_centre():
    ankle = AnkleLocation(row=40.3, col=9.7)
    centres = sensel_centres((60, 21), ankle, F_SCAN_SPACING, 4.9e-3)
    values = np.zeros((3, 60, 21))
    values[0, 12, 4] = 37.0
    values[1, 55, 20] = 0.01
    values[2, 12, 4] = values[2, 14, 4] = 5.0  # two equal sensels: their midpoint
    result = force_centre(values, centres)
    assert result.position[0] == pytest.approx([(40.3 - 12) * F_SCAN_SPACING, (9.7 - 4) * 4.9e-3], abs=1e-15)
    assert result.position[1] == pytest.approx(centres[55, 20], abs=1e-15)
    assert result.position[2] == pytest.approx(centres[13, 4], abs=1e-15)
    assert result.total[2] == 10.0


def test_unloaded_frame_is_flagged_not_silently_nan():
    centres = sensel_centres((4, 3), AnkleLocation(1, 1), 5e-3, 5e-3)
    result = force_centre(np.zeros((2, 4, 3)) + np.array([0.0, 1.0])[:, None, None], centres)
    assert result.loaded.tolist() == [False, True]
    assert np.isnan(result.position[0]).all() and np.isfinite(result.position[1]).all()


def test_stuck_sensel_smoothing_restores_the_force_centre():
    _, footprint = synthetic_footprint(arch_gap=False)
    ankle = estimate_ankle_location(footprint)
    centre = np.array([[0.06, 0.0]])
    recording = synthetic_insole_recording(np.array([500.0]), centre, footprint, ankle)
    values = recording.values.copy()
    values[0, 8, 10] = 200 * values.max()  # a sensel in the toes stuck at a huge value
    centres = sensel_centres(recording.shape, ankle, F_SCAN_SPACING, F_SCAN_SPACING)
    stuck = force_centre(values, centres).position[0]
    smoothed = force_centre(suppress_stuck_sensels(values, recording.valid), centres).position[0]
    assert np.linalg.norm(stuck - centre[0]) > 0.03  # 4 cm off towards the toes
    assert np.linalg.norm(smoothed - centre[0]) < 1e-3  # the smoothing itself moves it 0.4 mm
    uniform = np.full((2, 5, 4), 3.0)
    assert np.array_equal(suppress_stuck_sensels(uniform), uniform)  # the mean of equal neighbours


def test_mask_is_the_or_over_frames_and_trials():
    a = np.zeros((3, 4, 5))
    b = np.zeros((2, 4, 5))
    a[1, 0, 0] = 1.0
    b[0, 3, 4] = 2.0
    recordings = [InsoleRecording(x, np.ones((4, 5), bool), np.arange(len(x)), 0.01, 5e-3, 5e-3, 25e-6) for x in (a, b)]
    mask = insole_mask(recordings)
    assert mask.sum() == 2 and mask[0, 0] and mask[3, 4]
    assert summed_pressure_map(recordings)[3, 4] == 2.0


def test_hull_fill_fills_holes_and_nothing_outside():
    ring = np.zeros((10, 8), bool)
    ring[2:8, 1:6] = True
    ring[3:7, 2:5] = False  # a hollow rectangle
    filled = fill_convex_hull(ring)
    expected = np.zeros_like(ring)
    expected[2:8, 1:6] = True
    assert np.array_equal(filled, expected)
    corner = np.zeros((6, 6), bool)
    corner[0, :] = corner[:, 0] = True  # an L: its hull is the triangle below the anti-diagonal
    rows, cols = np.indices(corner.shape)
    assert np.array_equal(fill_convex_hull(corner), rows + cols <= 5)
    line = np.zeros((5, 5), bool)
    line[0, 0] = line[4, 4] = True  # collinear: the segment between
    assert np.array_equal(fill_convex_hull(line), np.eye(5, dtype=bool))
    _, footprint = synthetic_footprint()
    filled = fill_convex_hull(footprint)
    assert filled.sum() > footprint.sum() and np.array_equal(fill_convex_hull(filled), filled)


def test_outline_of_a_rectangular_mask_and_its_lateral_side():
    mask = np.zeros((60, 21), bool)
    mask[5:55, 3:18] = True  # 50 rows x 15 columns
    ankle = estimate_ankle_location(mask)
    assert ankle.row == pytest.approx(54.5 - 0.2 * 50) and ankle.col == 10.0
    h = F_SCAN_SPACING
    left = insole_outline(mask, ankle, h, h, side="left")
    toe, heel = (ankle.row - 4.5) * h, (ankle.row - 54.5) * h
    y_left, y_right = (ankle.col - 2.5) * h, (ankle.col - 17.5) * h
    x, y = left.polygon.T
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert area == pytest.approx(50 * 15 * h * h, rel=1e-12)  # counter-clockwise, sensel edges
    assert left.lateral == pytest.approx(np.array([[toe, y_right], [toe, y_left], [heel, y_left], [heel, y_right]]))
    right = insole_outline(mask, ankle, h, h, side="right")
    assert right.lateral == pytest.approx(np.array([[toe, y_left], [toe, y_right], [heel, y_right], [heel, y_left]]))
    limited = insole_outline(mask, ankle, h, h, side="left", row_limits=(10, 40))
    assert limited.polygon[:, 0].max() == pytest.approx((ankle.row - 9.5) * h)


def test_mask_hull_figure_shows_both_masks():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    _, footprint = synthetic_footprint()
    filled = fill_convex_hull(footprint)
    axes = plot_mask_hull(footprint, filled)
    assert np.array_equal(axes[0].images[0].get_array(), footprint.astype(float))
    assert np.array_equal(axes[1].images[0].get_array(), filled.astype(float))
    plt.close("all")


def test_stuck_sensel_smoothing_adds_no_force_where_nothing_was_measured():
    values = np.array([[0.0, 0.0, 0.0, 0.0],  # an unloaded row beside loaded ones
                       [8.0, 40.0, 8.0, 0.0],
                       [6.0, 30.0, 6.0, 0.0],
                       [0.0, 0.0, 0.0, 0.0]])
    smoothed = suppress_stuck_sensels(values)
    assert (smoothed[[0, 3]] == 0.0).all()
    assert (smoothed <= values).all()  # a stuck-high sensel is lowered; nothing is raised
    assert smoothed.sum() < values.sum()  # the peaks of rows 1 and 2 exceed their neighbours' mean
    assert np.array_equal(suppress_stuck_sensels(np.zeros((2, 3, 4))), np.zeros((2, 3, 4)))


def test_a_row_maximum_below_its_neighbours_mean_is_not_stuck():
    values = np.array([[50.0, 50.0, 50.0],
                       [1.0, 2.0, 1.0],  # row maximum 2, neighbours' mean (50 + 60 + 1 + 1) / 4
                       [60.0, 60.0, 60.0]])
    smoothed = suppress_stuck_sensels(values)
    assert smoothed[1].tolist() == [1.0, 2.0, 1.0]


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
