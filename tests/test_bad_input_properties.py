"""Property-based tests of the boundaries (hypothesis): readers, writers, public functions, the CLI.

For every reader, one field of a valid file (written by the package's own writer) is replaced
by a drawn value (any float's repr, a hostile token, a short random text); for every writer,
drawn values are written over an existing file; for `simulate_trial`, `estimate_time_offset`
and the command line, drawn options. The properties, as the issue states them:

- only the package's own errors escape (`DataFormatError`, `ParameterError`), a reader's
  naming the file;
- no NaN reaches a result unflagged (a trial's arrays are finite; a fall is a `Fall`);
- no input file changes;
- a failed write leaves the destination as it was, and no temporary file behind.

Kept fast: few examples each, no Drake simulation, compiled trials of at most 0.3 s.
"""

from __future__ import annotations

import dataclasses
import io
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from data_io.errors import DataFormatError, ParameterError  # noqa: E402
from tests.test_bad_input_catalogue import (  # noqa: E402
    HOSTILE_NUMBERS,
    SEAPATH_EPOCH,
    _nmea_fix,
    capture,
    insole,
    load_cell,
    seapath_arrays,
    ship_motion,
    write_valid_files,
)

PACKAGE_ERRORS = (DataFormatError, ParameterError)
FAST = settings(max_examples=80, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

#: A value for a number field: any float as Python writes it, a hostile token, or short text.
FIELD_VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(HOSTILE_NUMBERS),
    st.integers(min_value=-10**20, max_value=10**20).map(str),
    st.text(alphabet="0123456789.eE+-_ ,xnaif\u0660\u0661", max_size=8),
)


@pytest.fixture(scope="module")
def valid(tmp_path_factory):
    return write_valid_files(tmp_path_factory.mktemp("valid"))


def _finite(value) -> bool:
    """Every float array reachable from a result (dataclass fields, one level) is finite."""
    arrays = [getattr(value, f.name) for f in dataclasses.fields(value)] if dataclasses.is_dataclass(value) else []
    return all(np.isfinite(a).all() for a in arrays
               if isinstance(a, np.ndarray) and a.dtype.kind == "f" and a.size)


def _read_edited(reader, original: Path, folder: Path, edit) -> None:
    """Write ``edit(original's lines)`` to a new file, read it, and check the reader's properties."""
    lines = original.read_text(encoding="latin-1").splitlines(keepends=True)
    path = folder / f"edited{original.suffix}"
    path.write_bytes("".join(edit(lines)).encode("utf-8"))
    before = path.read_bytes()
    try:
        result = reader(path)
    except PACKAGE_ERRORS as error:
        assert error.file is not None or isinstance(error, ParameterError), error
    else:
        assert _finite(result), "a reader returned NaN or infinity"
    assert path.read_bytes() == before, "the reader changed its input"


def _edit_field(line_index, field_index, value, separator):
    def edit(lines):
        lines = list(lines)
        k = line_index % len(lines)
        ending = lines[k][len(lines[k].rstrip("\r\n")):]
        fields = lines[k].rstrip("\r\n").split(separator)
        fields[field_index % len(fields)] = value
        lines[k] = separator.join(fields) + ending
        return lines
    return edit


@FAST
@given(line=st.integers(0, 10**4), field=st.integers(0, 12), value=FIELD_VALUES)
def test_ship_motion_reader(valid, tmp_path, line, field, value):
    from data_io.ship_motion import ShipMotion
    _read_edited(ShipMotion.load_csv, valid["ship_motion"], tmp_path, _edit_field(line, field, value, ","))


@FAST
@given(line=st.integers(0, 10**4), field=st.integers(0, 12), value=FIELD_VALUES)
def test_bvh_reader(valid, tmp_path, line, field, value):
    from data_io.instruments.bvh import read_bvh
    _read_edited(lambda p: read_bvh(p, length_unit=0.01), valid["bvh"], tmp_path,
                 _edit_field(line, field, value, " "))


@FAST
@given(line=st.integers(0, 10**4), field=st.integers(0, 3), value=FIELD_VALUES)
def test_tekscan_reader(valid, tmp_path, line, field, value):
    from data_io.instruments.tekscan import read_tekscan_ascii
    separator = "," if line % 40 > 12 else " "  # the header is KEY value, the frames comma-separated
    _read_edited(read_tekscan_ascii, valid["tekscan"], tmp_path, _edit_field(line, field, value, separator))


@FAST
@given(line=st.integers(0, 10**4), field=st.integers(2, 5), value=FIELD_VALUES)
def test_seapath_reader_with_valid_checksums(valid, tmp_path, line, field, value):
    from data_io.instruments.seapath import read_seapath

    def edit(lines):
        lines = list(lines)
        k = line % len(lines)
        stamp, _, sentence = lines[k].partition(" ")
        body = sentence[1:].rpartition("*")[0].split(",")
        body[field] = value
        lines[k] = _nmea_fix(f"{stamp} $" + ",".join(body) + "*00")
        return lines

    _read_edited(read_seapath, valid["seapath"], tmp_path, edit)


@FAST
@given(line=st.integers(0, 10**4), field=st.integers(0, 6), value=FIELD_VALUES)
def test_load_cell_reader(valid, tmp_path, line, field, value):
    from data_io.instruments.load_cell import read_load_cell_csv
    _read_edited(read_load_cell_csv, valid["load_cell"], tmp_path, _edit_field(line, field, value, ","))


# ---------------------------------------------------------------------------
# Writers: refuse what the reader would, atomically
# ---------------------------------------------------------------------------

HOSTILE_FLOATS = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                           st.sampled_from([0.0, 1e-300, 1e17, 9.2e17, -1e300]))


def _write_over(tmp_path, write):
    """``write(path)`` over an existing file: success, or a package error leaving the file as it was."""
    path = tmp_path / "destination"
    path.write_bytes(b"existing content")
    try:
        write(path)
    except PACKAGE_ERRORS:
        assert path.read_bytes() == b"existing content"
    else:
        assert path.read_bytes() != b"existing content"
    assert not list(tmp_path.glob("*.tmp")), "a temporary file was left behind"


def _construct(make):
    """The object ``make()`` builds, or None when its constructor refuses the values (as it must)."""
    try:
        return make()
    except PACKAGE_ERRORS:
        return None


@FAST
@given(index=st.integers(0, 10**6), value=HOSTILE_FLOATS, column=st.integers(0, 3), fmt=st.sampled_from(
    ["%.17g", "%.9g", "%.3g", "%.1f", "%g", "%e"]))
def test_ship_motion_writer(tmp_path, index, value, column, fmt):
    from data_io.ship_motion import ShipMotion
    motion = ship_motion()
    name = ("angles", "angular_velocity", "angular_acceleration", "acceleration")[column]
    array = getattr(motion, name).copy()
    array.reshape(-1)[index % array.size] = value
    built = _construct(lambda: dataclasses.replace(motion, **{name: array}))
    if built is not None:
        _write_over(tmp_path, lambda p: built.save_csv(p, float_format=fmt))
        _write_over(tmp_path, lambda p: ShipMotion.load_csv(built.save_csv(p) or p))


@FAST
@given(index=st.integers(0, 10**6), value=HOSTILE_FLOATS, decimals=st.integers(0, 12))
def test_bvh_writer(tmp_path, index, value, decimals):
    from data_io.instruments.bvh import MotionCapture, write_bvh
    clip = capture()
    motion = clip.motion.copy()
    motion.reshape(-1)[index % motion.size] = value
    built = _construct(lambda: MotionCapture(clip.skeleton, clip.frame_time, motion))
    if built is not None:
        _write_over(tmp_path, lambda p: write_bvh(p, built, length_unit=0.01, decimals=decimals))


@FAST
@given(index=st.integers(0, 10**6), value=HOSTILE_FLOATS, units=st.sampled_from(["KPa", "Pa", "mmHg", "N", "lbf"]),
       decimals=st.integers(0, 6), note=st.text(max_size=6))
def test_tekscan_writer(tmp_path, index, value, units, decimals, note):
    from data_io.instruments.tekscan import write_tekscan_ascii
    recording = insole()
    values = recording.values.copy()
    values.reshape(-1)[index % values.size] = value
    built = _construct(lambda: dataclasses.replace(recording, values=values))
    if built is not None:
        _write_over(tmp_path, lambda p: write_tekscan_ascii(p, built, units=units, decimals=decimals,
                                                            extra_header={"NOTE": note}))


@FAST
@given(index=st.integers(0, 10**6), value=HOSTILE_FLOATS, fmt=st.sampled_from(["%.6f", "%.2f", "%.3g", "%g"]))
def test_load_cell_writer(tmp_path, index, value, fmt):
    from data_io.instruments.load_cell import write_load_cell_csv
    recording = load_cell()
    force = recording.force.copy()
    force.reshape(-1)[index % force.size] = value
    built = _construct(lambda: dataclasses.replace(recording, force=force))
    if built is not None:
        _write_over(tmp_path, lambda p: write_load_cell_csv(p, built, float_format=fmt))


@FAST
@given(column=st.integers(0, 4), index=st.integers(0, 10**6), value=HOSTILE_FLOATS)
def test_seapath_writer(tmp_path, column, index, value):
    from data_io.instruments.seapath import write_seapath_log
    arrays = [a.copy() for a in seapath_arrays()]
    arrays[column][index % arrays[column].size] = value
    _write_over(tmp_path, lambda p: write_seapath_log(p, SEAPATH_EPOCH, *arrays))


def test_writers_refuse_a_symbolic_link_and_keep_its_target(tmp_path):
    from data_io.instruments.bvh import write_bvh
    from data_io.instruments.load_cell import write_load_cell_csv
    from data_io.instruments.seapath import write_seapath_log
    from data_io.instruments.tekscan import write_tekscan_ascii
    target = tmp_path / "elsewhere.txt"
    target.write_text("not yours")
    link = tmp_path / "link"
    link.symlink_to(target)
    for write in (lambda p: ship_motion().save_csv(p), lambda p: write_bvh(p, capture(), length_unit=0.01),
                  lambda p: write_tekscan_ascii(p, insole()), lambda p: write_load_cell_csv(p, load_cell()),
                  lambda p: write_seapath_log(p, SEAPATH_EPOCH, *seapath_arrays())):
        with pytest.raises(ParameterError, match="symbolic link"):
            write(link)
        assert target.read_text() == "not yours" and link.is_symlink()


# ---------------------------------------------------------------------------
# Public functions and the command line
# ---------------------------------------------------------------------------

OPTION_FLOATS = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=32),
                          st.sampled_from([0.0, -1.0, 1e-9, 1e9, np.nan, np.inf]))


@pytest.fixture(scope="module")
def short_motion():
    return ship_motion(duration=1.0, rate=50.0)


def _or_hostile(*typical):
    """Mostly a typical value (so that trials run), sometimes any float."""
    return st.one_of(st.sampled_from(typical), st.sampled_from(typical), OPTION_FLOATS)


@settings(max_examples=30, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(gain=_or_hostile(950.0, 3000.0, -500.0), gravity=_or_hostile(9.807, 0.0, 25.0),
       direction=_or_hostile(0.0, 1.2, -40.0), duration=_or_hostile(0.3, 0.05),
       output_rate=_or_hostile(100.0, 7.0), fall_angle=_or_hostile(1.0, 0.2), speed=_or_hostile(0.0, 3.0, -90.0))
def test_simulate_trial_refuses_or_returns_finite_results(short_motion, gain, gravity, direction, duration,
                                                           output_rate, fall_angle, speed):
    from diagrams.parameters import human_like
    from diagrams.sea_trial import simulate_trial
    from diagrams.systems.controllers import SensoryControllerParameters
    try:
        params = dataclasses.replace(human_like(), gravity=gravity, direction=direction)
        controller = SensoryControllerParameters(roll_gain=gain, pitch_gain=gain)
        initial = np.r_[np.zeros(7), np.full(7, speed)]
        result = simulate_trial(short_motion, params, controller, duration=duration, output_rate=output_rate,
                                fall_angle=fall_angle, initial_state=initial, engine="compiled")
    except PACKAGE_ERRORS:
        return
    assert result.time.size >= 1
    for name in ("positions", "velocities", "accelerations", "ankle_moment", "reaction_force", "com_angles"):
        assert np.isfinite(getattr(result, name)).all(), f"NaN in {name} (fall: {result.fall})"


@FAST
@given(step=st.one_of(st.none(), OPTION_FLOATS), max_lag=st.one_of(st.none(), OPTION_FLOATS),
       min_overlap=OPTION_FLOATS)
def test_estimate_time_offset_refuses_or_answers(step, max_lag, min_overlap):
    from data_io.sync import estimate_time_offset
    t = np.arange(0.0, 40.0, 0.1)
    x = np.sin(0.7 * t) + 0.4 * np.sin(2.3 * t)
    try:
        result = estimate_time_offset(t, x, t + 1.5, x, step=step, max_lag=max_lag, min_overlap=min_overlap)
    except PACKAGE_ERRORS + (ValueError,) as error:
        assert isinstance(error, PACKAGE_ERRORS) or "overlap" in str(error) or "edge" in str(error) \
            or "constant" in str(error), repr(error)
        return
    assert np.isfinite(result.offset) and np.isfinite(result.correlation)


@settings(max_examples=30, deadline=None, derandomize=True)
@given(option=st.sampled_from(["--duration", "--height", "--mass", "--gain"]),
       value=st.one_of(st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1e400", "x", "", "1_0"]),
                       st.floats(allow_nan=False).filter(lambda v: abs(v) > 1e5 or v < 0).map(repr)))
@pytest.mark.parametrize("prog", ["shipbalance-run", "shipbalance"])
def test_command_line_bad_options_are_one_line_and_exit_2(tmp_path_factory, prog, option, value):
    """The demonstration's options, through the alias shipbalance-run and through shipbalance demo."""
    from data_io.checks import parse_decimal
    from sysid.cli import main, shipbalance_run
    run = shipbalance_run if prog == "shipbalance-run" else (lambda argv: main(["demo", *argv]))
    number = parse_decimal(value)
    if option == "--gain" and number is not None and abs(number) <= 1e5:
        return  # in range: it would run the whole job
    err = io.StringIO()
    with redirect_stderr(err), redirect_stdout(io.StringIO()), pytest.raises(SystemExit) as exit_:
        run([str(tmp_path_factory.mktemp("cli") / "out"), option, value])
    lines = err.getvalue().splitlines()
    assert exit_.value.code == 2 and len(lines) == 1 and lines[0].startswith(f"{prog}: error: ")


@pytest.mark.parametrize("engine", ["compiled", "drake"])
def test_a_stalling_run_ends_as_an_integrator_failure_within_its_step_budget(short_motion, engine):
    """A closed loop this stiff (finite, in-range gains) needs millions of steps per second: either
    engine ends it as an integrator failure once its budget of step attempts is spent, a count, so
    it ends at the same time on any machine at any load."""
    from diagrams.parameters import human_like
    from diagrams.sea_trial import simulate_trial
    from diagrams.systems.controllers import SensoryControllerParameters
    stiff = SensoryControllerParameters(roll_gain=-1e5, pitch_gain=-1e5, rate_factor=-10.0)
    runs = [simulate_trial(short_motion, human_like(), stiff, duration=1.0, engine=engine, fall_angle=None,
                           max_steps=3000) for _ in range(2)]
    for result in runs:
        assert result.fall is not None and result.fall.reason == "integrator_failure", result.fall
        assert "step attempts" in result.fall.message and result.complete
        assert result.time[-1] < 1.0 and np.isfinite(result.positions).all()
    assert runs[0].fall.time == runs[1].fall.time and np.array_equal(runs[0].positions, runs[1].positions)
