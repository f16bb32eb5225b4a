"""Sweeps of sea trials as tasks (diagrams.studies.sweep): definitions, files, reruns and the three backends."""

import json
import math
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import diagrams.studies.sweep as sweep_module
from diagrams.studies.sweep import (RESULT_COLUMNS, Sweep, SweepCase, SweepDefinitionError, _write_atomic, run_case,
                                    run_sweep)
from sysid.cli import main as shipbalance, shipbalance_sweep

EXAMPLE = Path(sweep_module.__file__).parent / "data" / "example_sweep.toml"


def _fake_engine(calls):
    """A stand-in for simulate_case that counts its calls: the runner's behaviour without the physics."""
    def simulate(case):
        calls.append(case.id)
        row = {name: {"bool": False, "int": 0, "str": "", "float": case.seed + 0.5}[kind]
               for name, (kind, _) in RESULT_COLUMNS.items()}
        return row, {"time": np.arange(3.0) * case.seed}
    return simulate


def _exact(rows):
    """The rows with every value as its repr (unique to a float's bits), run-dependent wall_time left out."""
    return [{key: repr(value) for key, value in row.items() if key != "wall_time"} for row in rows]


def _read_records(folder):
    return {p.stem: json.loads(p.read_text()) for p in sorted((folder / "cases").glob("*.json"))}


# ---------------------------------------------------------------------------
# Definitions
# ---------------------------------------------------------------------------


def test_axes_expand_as_a_full_factorial_with_the_first_axis_slowest():
    subjects = [{"height": 1.62, "mass": 58.0}, {"height": 1.85, "mass": 90.0, "roll_gain": 1200.0}]
    sweep = Sweep(SweepCase(duration=30.0), {"heading_deg": [0, 90], "subject": subjects, "seed": [0, 1, 2]})
    cases = sweep.cases()
    assert len(sweep) == len(cases) == 12
    assert [c.heading for c in cases[:6]] == [0.0] * 6 and cases[6].heading == math.radians(90)
    assert [(c.height, c.mass, c.roll_gain) for c in cases[:6:3]] == [(1.62, 58.0, 950.0), (1.85, 90.0, 1200.0)]
    assert [c.seed for c in cases[:3]] == [0, 1, 2]
    assert len({c.id for c in cases}) == 12 and all(c.duration == 30.0 for c in cases)


def test_ids_come_from_the_fields_alone():
    assert SweepCase(height=2, seed=3).id == SweepCase(height=2.0, seed=np.int64(3)).id
    assert SweepCase(direction=-0.0).id == SweepCase(direction=0.0).id
    assert SweepCase(deck_point=np.array([1, 2, 3])).id == SweepCase(deck_point=(1.0, 2.0, 3.0)).id
    assert SweepCase(speed=5.0).id != SweepCase().id
    # pinned: a change of the hashing or of the fields renames every case, and old folders are run again
    assert SweepCase().id == "768f48c730e69d6a"
    assert SweepCase(**SweepCase(heading=1.0).to_dict()) == SweepCase(heading=1.0)


def test_the_example_definition_is_the_issue_sweep():
    sweep = Sweep.from_toml(EXAMPLE)
    assert len(sweep) == 14_400
    assert {name: len(values) for name, values in sweep.axes.items()} == {
        "direction_deg": 3, "heading_deg": 12, "deck_point": 5, "subject": 8, "sea_state": 10}
    assert sweep.base.duration == 360.0


@pytest.mark.parametrize("text, expected", [
    ("[base]\nhieght = 1.8\n", r"\[base\] hieght: not a field of SweepCase"),
    ("[base]\nheight = \"tall\"\n", r"\[base\] height: expected a number, got 'tall'"),
    ("[base]\nsignificant_wave_height = -1.0\n", r"\[base\] significant_wave_height must be >= 0"),
    ("[base]\nduration = 10.01\n", r"\[base\] duration: 10.01 s is not a whole number of samples"),
    ("[axes]\nheading_deg = [0, \"north\"]\n", r"\[axes\] heading_deg: expected a number of degrees"),
    ("[axes]\nheight = [1.7, -1.0]\n", r"\[axes\] height: must be positive, got -1.0"),
    ("[axes]\nseed = [0, 1, 0]\n", r"\[axes\] seed: value 3 \(0\): repeats value 1"),
    ("[axes]\nerror_reference = [\"ship_vertical\", \"sideways\"]\n", r"\[axes\] .*error_reference must be"),
    ("[axes]\nsubject = [1.7, 1.8]\n", r"\[axes\] subject: not a field of SweepCase, so its values must be tables"),
    ("[axes]\nmass = [70.0]\n[[axes.subject]]\nmass = 80.0\n", r"\[axes\] subject: sets mass, which axis mass"),
    ("[axes]\nseed = 3\n", r"\[axes\] seed: expected a list of values"),
    ("[axis]\nseed = [1]\n", r"unknown section\(s\) axis"),
    ("[base\nseed = 1\n", r"not valid TOML"),
])
def test_a_bad_definition_is_an_error_naming_the_file_and_field(tmp_path, text, expected):
    path = tmp_path / "bad_sweep.toml"
    path.write_text(text)
    with pytest.raises(SweepDefinitionError, match=rf"^{path}: {expected}"):
        Sweep.from_toml(path)


def test_a_missing_definition_file_is_named(tmp_path):
    with pytest.raises(SweepDefinitionError, match="missing.toml: cannot read"):
        Sweep.from_toml(tmp_path / "missing.toml")


# ---------------------------------------------------------------------------
# Files, failures and reruns
# ---------------------------------------------------------------------------


def test_a_file_is_written_completely_or_not_at_all(tmp_path):
    path = tmp_path / "results.csv"

    def interrupted(file):
        file.write(b"half a table")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _write_atomic(path, interrupted)
    assert list(tmp_path.iterdir()) == []
    _write_atomic(path, lambda file: file.write(b"old"))
    with pytest.raises(KeyboardInterrupt):
        _write_atomic(path, interrupted)
    assert path.read_bytes() == b"old" and list(tmp_path.iterdir()) == [path]


def test_a_failing_case_is_recorded_and_the_others_finish(tmp_path):
    # Tp = 1 s puts nearly all the wave energy above the small ship's RAO table: generate_ship_motion raises
    sweep = Sweep(SweepCase(duration=5.0), {"peak_period": [8.0, 1.0], "seed": [0, 1]})
    run = run_sweep(sweep, tmp_path, backend="serial", progress=False)
    assert (run.ran, run.failed) == (4, 2)
    assert [row["status"] for row in run.rows] == ["ok", "ok", "error", "error"]
    failed = run.rows[2]
    # the package's own error, naming the argument at fault
    assert failed["error"].startswith("ParameterError: rao: the RAO table") and failed["mii_count"] is None
    records = _read_records(tmp_path)
    assert "generate_ship_motion" in records[failed["id"]]["traceback"]
    assert sorted(p.stem for p in (tmp_path / "cases").glob("*.npz")) == sorted(r["id"] for r in run.rows[:2])
    table = pq.read_table(tmp_path / "results.parquet")
    assert table.num_rows == 4 and table.column("status").to_pylist() == ["ok", "ok", "error", "error"]
    assert (tmp_path / "results.csv").read_text().count("\n") == 5
    assert not list(tmp_path.rglob("*.tmp"))


def test_a_rerun_skips_finished_cases_and_runs_lost_or_unfinished_ones(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(sweep_module, "simulate_case", _fake_engine(calls))
    sweep = Sweep(SweepCase(duration=5.0), {"seed": [1, 2, 3, 4]})
    ids = [case.id for case in sweep.cases()]
    assert run_sweep(sweep, tmp_path, backend="serial", progress=False).ran == 4
    run = run_sweep(sweep, tmp_path, backend="serial", progress=False)
    assert (run.ran, run.skipped, len(run.rows), len(calls)) == (0, 4, 4, 4)
    # a case lost with its worker, and one interrupted between its two files, are run again
    record = tmp_path / "cases" / f"{ids[0]}.json"
    record.write_text(json.dumps({**json.loads(record.read_text()), "status": "error", "kind": "worker"}))
    (tmp_path / "cases" / f"{ids[1]}.json").unlink()
    calls.clear()
    assert run_sweep(sweep, tmp_path, backend="serial", progress=False).ran == 2 and calls == ids[:2]
    # a larger sweep in the same folder runs only its new cases; rerun=True runs everything
    calls.clear()
    larger = Sweep(SweepCase(duration=5.0), {"seed": [1, 2, 3, 4, 5]})
    assert run_sweep(larger, tmp_path, backend="serial", progress=False).ran == 1 and len(calls) == 1
    assert run_sweep(sweep, tmp_path, backend="serial", progress=False, rerun=True).ran == 4


@pytest.mark.parametrize("main, prog", [(lambda argv: shipbalance(["sweep", *argv]), "shipbalance"),
                                        (shipbalance_sweep, "shipbalance-sweep")], ids=["sweep", "alias"])
def test_the_command_runs_a_definition_and_reports_bad_input_on_one_line(tmp_path, capsys, monkeypatch, main, prog):
    calls = []
    monkeypatch.setattr(sweep_module, "simulate_case", _fake_engine(calls))
    definition = tmp_path / "sweep.toml"
    definition.write_text("[base]\nduration = 5.0\n[axes]\nseed = [1, 2]\n")
    assert main([str(definition), str(tmp_path / "out"), "--backend", "serial", "--no-progress"]) == 0
    assert "2 cases: 2 ok, 0 failed" in capsys.readouterr().out and len(calls) == 2
    for argv in ([str(tmp_path / "missing.toml"), str(tmp_path / "out")],
                 [str(definition), str(tmp_path / "out"), "--workers", "0"],
                 [str(definition), str(tmp_path / "out"), "--backend", "serial", "--scheduler", "tcp://h:8786"],
                 [str(definition), str(definition)]):
        with pytest.raises(SystemExit) as stop:
            main(argv)
        err = capsys.readouterr().err
        assert stop.value.code == 2 and err.startswith(f"{prog}: error: ") and err.count("\n") == 1
    with pytest.raises(SystemExit):
        main(["--help"])
    help_text = capsys.readouterr().out
    assert all(option in help_text for option in ("--backend", "--scheduler", "--workers", "--rerun",
                                                  "--no-progress", "definition", "output_dir"))


# ---------------------------------------------------------------------------
# One case, three backends
# ---------------------------------------------------------------------------


def test_a_case_row_agrees_with_the_operability_study_for_the_same_case():
    """For the default 1.75 m subject the sweep's MII count and CoM tilt are assess_case's, exactly."""
    from diagrams.studies.operability import OperabilityCase, assess_case

    case = SweepCase(duration=20.0, significant_wave_height=3.0, deck_point=(0.0, 4.5, 2.0), seed=4)
    row = run_case(case)
    outcome = assess_case(OperabilityCase(deck_point=(0.0, 4.5, 2.0), significant_wave_height=3.0),
                          duration=20.0, seed=4, sample_rate=50.0)
    assert row["id"] == case.id and row["significant_wave_height"] == 3.0 and row["deck_y"] == 4.5
    assert set(RESULT_COLUMNS) <= set(row) and row["simulated_time"] == 20.0
    assert (row["mii_count"], row["mii_per_minute"], row["fell"]) == (outcome.mii_count, outcome.mii_per_minute,
                                                                      outcome.fell)
    assert row["mii_count"] >= 1 and row["max_com_tilt"] == outcome.max_com_angle and math.isnan(row["fall_time"])


def _drawn_cases(seed, count, duration):
    """Sweep cases drawn across the sweep's range: statures, masses, gains, both error references, standing
    directions, seas, headings, speeds, deck points and seeds."""
    rng = np.random.default_rng(seed)
    return [SweepCase(height=float(rng.uniform(1.55, 1.95)), mass=float(rng.uniform(50.0, 100.0)),
                      roll_gain=float(rng.uniform(600.0, 1400.0)), pitch_gain=float(rng.uniform(600.0, 1400.0)),
                      error_reference=("acceleration_vector", "ship_vertical")[k % 2],
                      direction=float(rng.uniform(-np.pi, np.pi)), significant_wave_height=float(rng.uniform(0.5, 4.5)),
                      peak_period=float(rng.uniform(6.0, 12.0)), peak_enhancement=float(rng.uniform(1.0, 5.0)),
                      heading=float(rng.uniform(0.0, 2 * np.pi)), speed=float(rng.uniform(0.0, 8.0)),
                      deck_point=tuple(float(v) for v in rng.uniform(-1.0, 1.0, 3) * (30.0, 5.0, 8.0)),
                      duration=duration, sample_rate=50.0, seed=int(rng.integers(0, 10**6))) for k in range(count)]


def test_a_sweep_case_is_an_operability_case_and_its_motion_is_the_generators():
    """The sweep runs a case through the operability study's functions: its situation is an OperabilityCase
    field for field, and `case_motion` samples the realisation `generate_ship_motion` makes (the sweep's
    generator before it was the operability study's), bit for bit."""
    import dataclasses

    from data_io.sea_state import SmallShipParticulars, generate_ship_motion
    from diagrams.studies.operability import OperabilityCase, case_motion

    for case in _drawn_cases(11, 4, 30.0):
        situation = case.operability_case()
        assert isinstance(situation, OperabilityCase)
        assert all(getattr(situation, f.name) == getattr(case, f.name) for f in dataclasses.fields(OperabilityCase))
        motion, harmonic = case_motion(situation, duration=case.duration, sample_rate=case.sample_rate,
                                       seed=case.seed, rao=case.ship)
        generated = generate_ship_motion(case.sea_state(), SmallShipParticulars(), case.duration, case.sample_rate,
                                         speed=case.speed, heading=case.heading, seed=case.seed,
                                         deck_point=np.asarray(case.deck_point, float))
        assert harmonic is not None and np.array_equal(motion.time, generated.time)
        assert all(np.array_equal(getattr(motion, name), getattr(generated, name))
                   for name in ("angles", "angular_velocity", "angular_acceleration", "acceleration", "deck_point"))


def test_a_sweep_rows_mii_count_is_the_exits_of_the_cof_from_the_base_of_support():
    """For drawn persons and seas the row counts what `count_interruptions` counts of the CoF at the sole
    (its own series) outside the subject's base of support, and its tilt and rate are the series'."""
    from diagrams.studies.operability import count_interruptions

    for case in _drawn_cases(24, 3, 15.0):
        row, series = sweep_module.simulate_case(case)
        cof, time = series["centre_of_force"], series["time"]
        inside = case.base_of_support().contains(cof[:, 0], cof[:, 1])
        assert row["mii_count"] == count_interruptions(time, inside)
        assert row["mii_per_minute"] == pytest.approx(60.0 * row["mii_count"] / (time[-1] - time[0]), rel=1e-12)
        assert 0.0 <= row["max_com_tilt"] < np.pi / 2


@pytest.mark.slow
def test_serial_processes_and_dask_give_bitwise_identical_results(tmp_path):
    base = SweepCase(duration=15.0, sample_rate=50.0)
    cases = [base,
             SweepCase(duration=15.0, heading=np.pi, speed=5.0, deck_point=(30.0, 0.0, 4.0), seed=7),
             SweepCase(duration=15.0, direction=np.pi / 2, peak_enhancement=1.0, significant_wave_height=3.0,
                       seed=2),
             SweepCase(duration=15.0, error_reference="ship_vertical", height=1.6, mass=60.0, seed=3),
             SweepCase(duration=15.0, peak_period=1.0)]  # fails, the same way everywhere
    runs = {backend: run_sweep(cases, tmp_path / backend, backend=backend, workers=2, progress=False)
            for backend in ("serial", "processes", "dask")}

    assert [row["status"] for row in runs["serial"].rows] == ["ok"] * 4 + ["error"]
    assert _exact(runs["processes"].rows) == _exact(runs["serial"].rows) == _exact(runs["dask"].rows)
    for case in cases[:4]:
        series = {backend: np.load(tmp_path / backend / "cases" / f"{case.id}.npz") for backend in runs}
        for name in series["serial"].files:
            for backend in ("processes", "dask"):
                assert series[backend][name].tobytes() == series["serial"][name].tobytes(), (backend, name)
    tables = [_exact(pq.read_table(tmp_path / backend / "results.parquet").to_pylist()) for backend in runs]
    assert tables[0] == tables[1] == tables[2] == _exact(runs["serial"].rows)


@pytest.mark.slow
def test_dask_runs_on_an_existing_scheduler_and_a_rerun_there_skips_everything(tmp_path, capsys):
    from dask.distributed import LocalCluster

    cases = [SweepCase(duration=5.0, seed=seed) for seed in (1, 2)]
    serial = run_sweep(cases, tmp_path / "serial", backend="serial", progress=False)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        run = run_sweep(cases, tmp_path / "dask", scheduler=cluster.scheduler_address)
        again = run_sweep(cases, tmp_path / "dask", scheduler=cluster.scheduler_address)
    err = capsys.readouterr().err
    assert f"the Dask scheduler at {cluster.scheduler_address} (workers connected: 1)" in err
    assert "Dask dashboard at http" in err
    assert (run.ran, again.ran, again.skipped) == (2, 0, 2) and _exact(run.rows) == _exact(serial.rows)
