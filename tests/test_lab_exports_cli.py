"""`shipbalance simulate --osim --html`: one sample trial simulated and written as OpenSim's files and a
Meshcat page, and OpenSim's own tools run on what the command wrote."""

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from data_io.synthetic.sample import sample_trial_folder
from diagrams.opensim_export import COORDINATE_NAMES, read_motion
from sysid.cli import main

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """The sample's first trial alone (a one-trial study), simulated with --osim --html."""
    folder = tmp_path_factory.mktemp("lab")
    study = folder / "study"
    shutil.copytree(sample_trial_folder(), study, ignore=shutil.ignore_patterns("subject02", "truth"))
    lines = (study / "trials.csv").read_text().splitlines()
    (study / "trials.csv").write_text("\n".join([lines[0], *(l for l in lines[1:] if l.startswith("subject01,1,"))])
                                      + "\n")
    out = folder / "out"
    run = subprocess.run([sys.executable, "-m", "sysid.cli", "simulate", str(study), str(out), "--osim", "--html",
                          "--bootstrap", "0", "--calibrate", "0", "--draws", "0", "--delay-step", "0.05",
                          "--workers", "1", "--no-progress"],
                         capture_output=True, text=True, env={**__import__("os").environ, "PYTHONPATH": str(ROOT)})
    assert run.returncode == 0, run.stderr[-3000:]
    return out


def test_simulate_writes_opensim_files_and_a_meshcat_page(exported):
    key = "subject01_trial1"
    for suffix in (".osim", ".mot", ".trc", "_deck_reaction.mot", "_deck_reaction.xml"):
        assert (exported / "opensim" / f"{key}{suffix}").stat().st_size > 500, suffix
    page = (exported / "html" / f"{key}.html").read_text()
    assert page.lstrip().lower().startswith("<!doctype html") or "<html" in page[:500].lower()
    assert "meshcat" in page.lower()
    xml = (exported / "opensim" / f"{key}_deck_reaction.xml").read_text()
    assert f"<datafile>{key}_deck_reaction.mot</datafile>" in xml and "<applied_to_body>shank" in xml


def test_opensims_tools_run_on_what_the_command_wrote(exported, tmp_path):
    """InverseKinematicsTool on the exported .trc over 2 s gives back the exported coordinates (1e-5 rad, m);
    InverseDynamicsTool with the exported deck reaction leaves the ankle nothing to carry."""
    import opensim as osim
    key = "subject01_trial1"
    folder = exported / "opensim"
    time, labels, values = read_motion(folder / f"{key}.mot")
    start, end = float(time[100]), float(time[100]) + 2.0
    model = osim.Model(str(folder / f"{key}.osim"))
    model.initSystem()
    ik = osim.InverseKinematicsTool()
    ik.setModel(model)
    ik.setMarkerDataFileName(str(folder / f"{key}.trc"))
    ik.set_accuracy(1e-8)
    ik.setStartTime(start)
    ik.setEndTime(end)
    ik.setResultsDir(str(tmp_path))
    ik.setOutputMotionFileName(str(tmp_path / "ik.mot"))
    assert ik.run()
    t_ik, labels_ik, q_ik = read_motion(tmp_path / "ik.mot")
    assert labels_ik == COORDINATE_NAMES and len(t_ik) > 50
    rows = np.argmin(np.abs(time[None, :] - t_ik[:, None]), axis=1)  # IK writes its times with fewer digits
    assert np.max(np.abs(time[rows] - t_ik)) < 1e-6
    difference = q_ik - values[rows]
    rotational = np.array([not n.startswith("ship_t") for n in COORDINATE_NAMES])
    difference[:, rotational] = (difference[:, rotational] + np.pi) % (2 * np.pi) - np.pi  # a yaw of 2 pi apart
    assert np.max(np.abs(difference)) < 1e-5
    model = osim.Model(str(folder / f"{key}.osim"))
    model.initSystem()
    tool = osim.InverseDynamicsTool()
    tool.setModel(model)
    tool.setCoordinatesFileName(str(folder / f"{key}.mot"))
    tool.setExternalLoadsFileName(str(folder / f"{key}_deck_reaction.xml"))
    tool.setLowpassCutoffFrequency(-1.0)
    tool.setStartTime(start)
    tool.setEndTime(end)
    tool.setResultsDir(str(tmp_path))
    tool.setOutputGenForceFileName("id.sto")
    assert tool.run()
    table = osim.TimeSeriesTable(str(tmp_path / "id.sto"))
    names = list(table.getColumnLabels())
    forces = table.getMatrix().to_numpy()
    ankle = forces[:, [names.index(f"{n}_moment") for n in ("ankle_roll", "ankle_pitch")]]
    interior = slice(20, -20)
    assert np.max(np.abs(ankle[interior])) < 0.5  # N m, of ankle moments of tens of N m


def test_osim_is_an_option_of_the_simulating_stages_only(tmp_path, capsys):
    with pytest.raises(SystemExit) as stop:
        main(["process", "sample", str(tmp_path / "out"), "--osim"])
    assert stop.value.code == 2
    assert "unrecognized arguments: --osim" in capsys.readouterr().err
