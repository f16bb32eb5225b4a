"""The study pipeline end to end on the bundled sample (sysid.pipeline, the shipbalance command).

Short mode: all the sample's trials of 60 s as bundled, the ankle delays scanned every 50 ms, 20 bootstrap
resamples, two resimulations for the calibrated intervals, eight draws of the gains per trial, a
linearization every 2 s.
"""

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sysid import pipeline
from tests.sample_cache import quickly_identified, subject_trials

SHORT = ["--bootstrap", "20", "--delay-step", "0.05", "--calibrate", "2", "--draws", "8", "--stability-interval", "2",
         "--no-progress"]
ROOT = Path(__file__).resolve().parents[1]
#: the bundled sample's trials, in the study's order (its index, trials.csv)
SAMPLE_KEYS = [pipeline.trial_key(t) for t in pipeline.open_study("sample").trials]
SAMPLE_TRIALS = len(SAMPLE_KEYS)
#: no module-level random draws here: the tests go to both xdist workers, those of one module fixture
#: together (tests/conftest.py)
SPREAD_OVER_WORKERS = True


def _shipbalance(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "sysid.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env={**__import__("os").environ, "PYTHONPATH": str(ROOT)})


@pytest.fixture(scope="module")
def study_output(tmp_path_factory):
    out = tmp_path_factory.mktemp("study") / "results"
    run = _shipbalance("study", "sample", out, *SHORT)
    assert run.returncode == 0, run.stderr[-2000:]
    return out, run


@pytest.mark.slow
def test_study_writes_every_output_completely(study_output):
    out, run = study_output
    assert f"{SAMPLE_TRIALS} trials run, 0 skipped" in run.stdout  # a new output: every trial run
    keys = [f"subject0{s}_trial{t}" for s in (1, 2, 3, 4) for t in (1, 2, 3)]
    for key in keys:
        for path in pipeline.trial_files(out, key, "study"):
            assert path.is_file() and path.stat().st_size > 1000, path
        assert (out / "pages" / f"{key}.png").read_bytes()[:4] == b"\x89PNG"
        assert (out / "pages" / f"{key}.pdf").read_bytes()[:4] == b"%PDF"
    rows = list(csv.DictReader(open(out / "trials.csv")))
    assert [r["trial"] for r in rows] == keys
    stats = {(r["quantity"], r["reading"]): r for r in csv.DictReader(open(out / "statistics.csv"))}
    written = {q: stats[q, "as_written"] for q in ("ship_vs_correlation", "ship_vs_sway")}
    assert all(0.0 <= float(s["mean_deg"]) <= 180.0 for s in written.values())
    assert [float(written[q]["thesis_mean_deg"]) for q in written] == [8.85, 10.65]
    for name in ("README.md", "table_5_4.csv", "figures/figure_5_13_stability_eigenvalues.png",
                 "figures/figure_5_13_unstable_controller.png"):
        assert (out / name).is_file(), name
    assert not list(out.parent.glob(".*partial"))  # no temporary folder left behind


@pytest.mark.slow
def test_model_subject_is_predicted_and_stable(study_output):
    out, _ = study_output
    subject = json.loads((out / "subjects" / "subject01.json").read_text())
    # subject01 balances like the model on the ship's vertical: identification says so by simulation
    assert subject["error_reference"] == "ship_vertical"
    trial = json.loads((out / "trials" / "subject01_trial3.json").read_text())
    # at 90 deg the ship's roll is the person's pitch: the dominant axis of the sway is pitch
    assert trial["direction_sway_deg"] > 60.0
    # the model subject's simulated CoM follows the recorded one on that axis (frame of eq. 5.23)
    assert trial["angle_person_4BAR_BVH_pitch"] > 0.9
    assert trial["rms_com_pitch_deg"] < 0.5
    # the same model's moment about A matches inverse dynamics of the recording
    assert trial["moment_4BAR_ID_pitch"] > 0.9
    for key in ("subject01_trial1", "subject01_trial2", "subject01_trial3"):
        t = json.loads((out / "trials" / f"{key}.json").read_text())
        assert not t["fell"] and t["stable_throughout"] and t["stability_margin_max"] < 0.0
        # Figure 5.13's check of the analysis: eq. 5.22's printed h1 = 0 is unstable from the first point on
        # (two positive eigenvalues, the ankle without feedback), and that run falls
        with np.load(out / "trials" / f"{key}.npz") as arrays:
            first = arrays["unstable_eigen_real"][0]
            assert np.sum(first > 0) == 2, (key, first.max())
            assert arrays["unstable_time"][-1] < 10.0  # fell long before the trial's end


@pytest.mark.slow
def test_the_gains_uncertainty_reaches_every_prediction_and_a_subject_not_identified_gets_no_band(study_output):
    """subject01 (made of the model, its true gains in the sample's truth): the calibrated 95 % intervals hold
    its true gains (sysid.coverage; the block bootstrap's, written beside, are narrower than the bias the
    measurement chain puts in the fit); each of its trials is simulated with the 8 draws, none of which loses
    its balance, every one with a finite sway and an ordered envelope. subject02 (off-model,
    not identified) gets no draws and says so."""
    out, run = study_output
    truth = json.loads((ROOT / "data_io" / "data" / "sample_trial" / "truth" / "subject01.json").read_text())
    subject = json.loads((out / "subjects" / "subject01.json").read_text())
    assert subject["draws"] == 8 and subject["draws_source"] == "calibrated" and subject["gains_determined"]
    for q in ("roll_gain", "pitch_gain"):
        assert subject[f"calibrated_{q}_low"] <= truth["balance"][q] <= subject[f"calibrated_{q}_high"], q
        assert subject[f"calibrated_{q}_high"] - subject[f"calibrated_{q}_low"] > subject[f"{q}_high"] - subject[f"{q}_low"]
    assert subject["draws_stable_fraction"] == 1.0 and subject["band_largest_real_high"] < 0.0
    for key in ("subject01_trial1", "subject01_trial2", "subject01_trial3"):
        trial = json.loads((out / "trials" / f"{key}.json").read_text())
        assert trial["draws"] == 8 and trial["draws_lost_balance_fraction"] == 0.0
        with np.load(out / "trials" / f"{key}.npz") as arrays:
            sway = np.degrees(arrays["band_sway"])
            assert sway.shape == (8, 2) and np.all(np.isfinite(sway))
            assert np.all(arrays["band_low"] <= arrays["band_high"])
    other = json.loads((out / "subjects" / "subject02.json").read_text())
    assert other["identified"] is False and other["draws"] == 0 and other["draws_source"].startswith("none")
    assert json.loads((out / "trials" / "subject02_trial1.json").read_text())["draws"] == 0
    summary = (out / "summary.txt").read_text()
    assert "calibrated 95 % (parametric bootstrap by simulation)" in summary and "no draws" in summary


@pytest.mark.slow
def test_rerun_skips_finished_trials(study_output):
    out, _ = study_output
    before = (out / "pages" / "subject01_trial1.png").stat().st_mtime_ns
    run = _shipbalance("study", "sample", out, *SHORT)
    assert run.returncode == 0, run.stderr
    assert f"0 trials run, {SAMPLE_TRIALS} skipped" in run.stdout
    assert (out / "pages" / "subject01_trial1.png").stat().st_mtime_ns == before


@pytest.mark.slow
def test_process_and_identify_reruns_skip_finished_work_and_keep_every_row(study_output, tmp_path):
    """A rerun of ``process`` or ``identify`` skips the trials (and subjects) done and keeps their rows.

    On a copy of the whole sample's study output (``study_output``, whose first run ran every trial: its
    ``processed.csv`` and ``subjects/*.json`` are what these two stages finish): the skipping is per trial and
    subject, for the subject the recordings identify (subject01) and for those they do not (output-error
    gains), and ``process --force`` runs every trial again. A copy, so that its own study run (a second
    identification of two subjects, most of this test's former cost) is not needed."""
    import shutil

    out = tmp_path / "results"
    shutil.copytree(study_output[0], out)
    identify = SHORT[:8] + ["--no-progress"]  # the study's own identification options
    identified = (out / "subjects" / "subject01.json").stat().st_mtime_ns
    for command in ("process", "identify"):
        run = _shipbalance(command, "sample", out, *(identify if command == "identify" else ["--no-progress"]))
        assert run.returncode == 0, run.stderr[-2000:]
        assert f"0 trials run, {SAMPLE_TRIALS} skipped" in run.stdout, (command, run.stdout)
        with open(out / "processed.csv", newline="") as stream:
            assert [row["trial"] for row in csv.DictReader(stream)] == SAMPLE_KEYS
    assert (out / "subjects" / "subject01.json").stat().st_mtime_ns == identified
    assert json.loads((out / "subjects" / "subject01.json").read_text())["identified"]
    assert not json.loads((out / "subjects" / "subject02.json").read_text())["identified"]
    again = _shipbalance("process", "sample", out, "--force", "--no-progress")
    assert again.returncode == 0 and f"{SAMPLE_TRIALS} trials run, 0 skipped" in again.stdout, again.stdout
    with open(out / "processed.csv", newline="") as stream:
        assert [row["trial"] for row in csv.DictReader(stream)] == SAMPLE_KEYS


def test_bad_folder_is_one_line_error(tmp_path):
    run = _shipbalance("study", tmp_path / "no_such_study", tmp_path / "out")
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("shipbalance: error: ") and "not a study folder" in lines[0]
    assert not (tmp_path / "out").exists()


def test_every_subcommand_has_help(capsys):
    """Each subcommand's help, through the command's main (a subprocess apiece cost 17 s); the module entry
    a user runs, ``python3 -m sysid.cli``, once."""
    from sysid.cli import main

    for command in ("process", "identify", "simulate", "stability", "study", "report", "demo", "sweep", "synth",
                    "validate"):
        with pytest.raises(SystemExit) as status:
            main([command, "--help"])
        assert status.value.code == 0 and "--debug" in capsys.readouterr().out, command
    run = _shipbalance("--help")
    assert run.returncode == 0 and all(command in run.stdout for command in ("study", "sweep", "validate"))


@pytest.mark.slow
def test_parallel_run_equals_serial_run():
    # the sample as processed and subject01 identified once for the run (tests/sample_cache.py)
    processed, models = subject_trials("subject01"), quickly_identified("subject01")
    parallel = pipeline.simulate_trials(models, processed, stability_interval=10.0, workers=2)
    serial = pipeline.simulate_trials(models, processed, stability_interval=10.0, workers=1)
    for k in processed:
        a, b = parallel[k], serial[k]
        assert np.array_equal(a.result.positions, b.result.positions)
        assert np.array_equal(a.stability.eigenvalues, b.stability.eigenvalues)
        sa, sb = a.summary(), b.summary()
        assert sa.keys() == sb.keys()
        for name in sa:  # bit for bit, NaN where both are NaN
            assert sa[name] == sb[name] or (sa[name] != sa[name] and sb[name] != sb[name]), name


@pytest.mark.slow
def test_a_trial_whose_recordings_cannot_be_read_is_left_out_with_its_file_named(tmp_path):
    """One trial's load-cell file replaced by the AHRS's: the study goes on without that trial, and the
    failure names the trial and says what is wrong; without a failure list the error is raised."""
    import shutil

    from data_io.errors import DataFormatError
    from data_io.synthetic.sample import sample_trial_folder

    folder = tmp_path / "study"
    shutil.copytree(sample_trial_folder(), folder)  # the plain copy
    trial = folder / "subject02" / "trial03"
    shutil.copy(trial / "ahrs.csv", trial / "load_cell.csv")
    failures = []
    processed = pipeline.process_study(folder, subjects=["subject02"], workers=1, failures=failures)
    assert len(processed) == 2 and [f.key for f in failures] == ["subject02_trial3"]
    assert "load_cell" in failures[0].message or "load cell" in failures[0].message.lower()
    with pytest.raises(DataFormatError):
        pipeline.process_study(folder, subjects=["subject02"], workers=1)
