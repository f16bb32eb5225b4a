"""The standing direction has one name: ``direction`` (rad) inside the package, ``direction_deg`` (deg) in the
files and options, converted where it crosses. Files written before the rename (a study index whose column is
``orientation_deg``, an output folder's trial summaries and tables) read as if written after: a documented alias.
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from data_io.errors import DataFormatError
from data_io.synthetic.sample import bundled_folder
from data_io.synthetic.study import TRIAL_COLUMN_ALIASES, TRIAL_COLUMNS, read_study
from sysid.cli import build_parser
from sysid.pipeline import _csv_rows, read_trial_summary

#: directions across the index's whole range (deg), round and not, both signs, the limits
DEGREES = [0.0, 45.0, 90.0, -360.0, 360.0, 12.345, -179.99, 271.5, 1e-3]


def _study(tmp_path, column: str, degrees) -> object:
    """A copy of the bundle's index (its platform survey beside) with ``degrees`` under ``column``."""
    shutil.copy(bundled_folder() / "platform.json", tmp_path / "platform.json")
    lines = [f"subject,trial,{column},folder"]
    lines += [f"subject01,{k + 1},{d!r},subject01/trial{k + 1:02d}" for k, d in enumerate(degrees)]
    (tmp_path / "trials.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return read_study(tmp_path)


def test_the_index_column_is_direction_deg_and_the_trial_holds_radians(tmp_path):
    assert "direction_deg" in TRIAL_COLUMNS and TRIAL_COLUMN_ALIASES == {"orientation_deg": "direction_deg"}
    assert (bundled_folder() / "trials.csv").read_text().splitlines()[0] == ",".join(TRIAL_COLUMNS)
    study = _study(tmp_path, "direction_deg", DEGREES)
    assert [t.direction for t in study.trials] == pytest.approx(np.radians(DEGREES), rel=1e-15, abs=0.0)
    assert [np.degrees(t.direction) for t in study.trials] == pytest.approx(DEGREES, rel=1e-14)


def test_an_index_with_the_earlier_column_orientation_deg_reads_the_same(tmp_path):
    old, new = tmp_path / "old", tmp_path / "new"
    old.mkdir(), new.mkdir()
    rng = np.random.default_rng(24)
    degrees = [*DEGREES, *rng.uniform(-360.0, 360.0, 20).tolist()]
    a, b = _study(old, "orientation_deg", degrees), _study(new, "direction_deg", degrees)
    assert [(t.subject, t.trial, t.direction) for t in a.trials] == [(t.subject, t.trial, t.direction)
                                                                     for t in b.trials]


@pytest.mark.parametrize("column", ["direction_deg", "orientation_deg"])
@pytest.mark.parametrize("value", ["361", "nan", "east", ""])
def test_a_bad_direction_names_the_file_line_and_the_column_as_the_file_spells_it(tmp_path, column, value):
    shutil.copy(bundled_folder() / "platform.json", tmp_path / "platform.json")
    (tmp_path / "trials.csv").write_text(f"subject,trial,{column},folder\nsubject01,1,0,a\nsubject01,2,{value},b\n")
    with pytest.raises(DataFormatError) as error:
        read_study(tmp_path)
    assert error.value.line == 3 and error.value.field == column and "trials.csv" in str(error.value)
    assert "degrees" in str(error.value)


def test_an_index_with_neither_column_names_the_one_it_wants(tmp_path):
    shutil.copy(bundled_folder() / "platform.json", tmp_path / "platform.json")
    (tmp_path / "trials.csv").write_text("subject,trial,heading_deg,folder\nsubject01,1,0,a\n")
    with pytest.raises(DataFormatError) as error:
        read_study(tmp_path)
    assert error.value.field == "direction_deg" and error.value.line == 1


def test_an_earlier_runs_summary_and_table_read_with_the_current_name(tmp_path):
    """A trial summary (``trials/<key>.json``) and ``processed.csv`` written before the rename."""
    from sysid.pipeline import _report_numbers

    summary = {"trial": "subject01_trial1", "fell": False, **{n: 0.5 for n in _report_numbers()}}
    summary["orientation_deg"] = summary.pop("direction_deg")
    (tmp_path / "s.json").write_text(json.dumps({**summary, "orientation_deg": 45.0}))
    row = read_trial_summary(tmp_path / "s.json")
    assert row["direction_deg"] == 45.0 and "orientation_deg" not in row
    (tmp_path / "bad.json").write_text(json.dumps({**summary, "orientation_deg": "45"}))
    with pytest.raises(DataFormatError) as error:  # checked under the current name, as a current file is
        read_trial_summary(tmp_path / "bad.json")
    assert error.value.field == "direction_deg"
    (tmp_path / "processed.csv").write_text("trial,orientation_deg,frames\nsubject01_trial1,90,1800\n")
    assert _csv_rows(tmp_path / "processed.csv") == [{"trial": "subject01_trial1", "direction_deg": "90",
                                                      "frames": "1800"}]


@pytest.mark.parametrize("option", ["--direction-deg", "--direction"])
def test_the_plan_commands_direction_is_in_degrees_under_its_name_and_its_earlier_one(option):
    args = build_parser().parse_args(["plan", option, "-37.5"])
    assert args.direction_deg == -37.5
    assert build_parser().parse_args(["plan"]).direction_deg == 0.0


@pytest.mark.parametrize("option", ["--heading-deg", "--heading"])
def test_the_plan_commands_heading_is_in_degrees_under_the_demos_name_and_its_earlier_one(option):
    """The wave heading in degrees is ``--heading-deg`` in ``demo`` and ``plan`` alike."""
    assert build_parser().parse_args(["plan", option, "150"]).heading_deg == 150.0
    assert build_parser().parse_args(["plan"]).heading_deg == 120.0
    assert build_parser().parse_args(["demo", "out", "--heading-deg", "150"]).heading_deg == 150.0
