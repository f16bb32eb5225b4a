"""The one command (sysid.cli): every job a subcommand with its help, --version, the old names as aliases, one
error line for bad input."""

import importlib.metadata
import io
import re
import subprocess
import sys
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest

from sysid.cli import ALIASES, main, shipbalance_run, shipbalance_sweep, shipbalance_synth

ROOT = Path(__file__).resolve().parents[1]
SUBCOMMANDS = ("process", "identify", "simulate", "stability", "study", "report", "demo", "sweep", "synth",
               "validate", "atlas", "plan")
#: reStructuredText that a docstring may hold and a terminal should not show
MARKUP = ("`", ":func:", ":mod:", ":class:", ":data:", ":meth:")


def _run(command, argv):
    """(exit status, stdout, stderr) of ``command(argv)`` in this process."""
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            status = command(argv)
        except SystemExit as stop:
            status = stop.code
    return status, out.getvalue(), err.getvalue()


@pytest.mark.parametrize("name", SUBCOMMANDS)
def test_every_subcommand_has_help_without_markup(name):
    status, out, _ = _run(main, [name, "--help"])
    assert status == 0 and out.startswith(f"usage: shipbalance {name} ") and "--debug" in out
    assert not [m for m in MARKUP if m in out], out


def test_the_top_level_help_lists_every_subcommand_and_the_aliases():
    status, out, _ = _run(main, ["--help"])
    assert status == 0 and all(f"    {name} " in out or f"    {name}\n" in out for name in SUBCOMMANDS)
    assert all(alias in out for alias in ALIASES) and not [m for m in MARKUP if m in out]


def test_version_is_the_installed_package_version():
    status, out, _ = _run(main, ["--version"])
    assert status == 0 and out == f"shipbalance {importlib.metadata.version('shipbalance')}\n"
    run = subprocess.run([sys.executable, "-m", "sysid.cli", "--version"], cwd=ROOT, capture_output=True, text=True)
    assert run.returncode == 0 and run.stdout == out


@pytest.mark.parametrize("alias, name", [(shipbalance_run, "shipbalance-run"), (shipbalance_sweep, "shipbalance-sweep"),
                                         (shipbalance_synth, "shipbalance-synth")])
def test_an_alias_is_its_subcommand_under_its_own_name(alias, name):
    status, out, _ = _run(alias, ["--help"])
    _, subcommand_help, _ = _run(main, [ALIASES[name], "--help"])
    assert status == 0 and out.startswith(f"usage: {name} ")
    assert out.replace(name, "shipbalance " + ALIASES[name]).split("\n\n")[1:] == subcommand_help.split("\n\n")[1:]


@pytest.mark.parametrize("argv", [[], ["nonsense"], ["--debugg"], ["validate", "--table", "9.9"],
                                  ["demo"], ["sweep", "only_a_definition.toml"], ["synth", "out", "--seed", "-5"],
                                  ["process", "sample", "out", "--workers", "0"],
                                  ["atlas", "out", "--deck-point", "1,2"], ["atlas", "out", "--criterion", "0"],
                                  ["atlas", "out", "--scatter", "missing.csv"], ["atlas", "out", "--crew", "nowhere"]])
def test_bad_input_is_one_line_and_exit_2(argv, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, out, err = _run(main, argv)
    assert status == 2 and out == "" and len(err.splitlines()) == 1 and err.startswith("shipbalance: error: "), err


@pytest.mark.parametrize("alias, name, argv", [(shipbalance_run, "shipbalance-run", ["out", "--mass", "0"]),
                                               (shipbalance_sweep, "shipbalance-sweep", ["missing.toml", "out"]),
                                               (shipbalance_synth, "shipbalance-synth", ["out", "--jobs", "0"])])
def test_an_alias_error_names_the_program_typed(alias, name, argv, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, _, err = _run(alias, argv)
    assert status == 2 and len(err.splitlines()) == 1 and err.startswith(f"{name}: error: "), err
    assert f"see {name} --help" in err or "missing.toml" in err


def test_debug_shows_the_traceback_instead(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(Exception, match="missing.toml"):
        main(["sweep", "missing.toml", "out", "--debug"])


def test_no_diagrams_module_imports_the_command():
    """STYLE.md's layers: data_io <- diagrams <- sysid; the command sits in sysid, so no diagrams module uses it,
    and the old command modules are gone."""
    statement = re.compile(r"^\s*(?:from\s+sysid\.cli\b|import\s+sysid\.cli\b|from\s+sysid\s+import\s+cli\b)")
    offenders = [f"{path.relative_to(ROOT)}:{number}" for path in sorted((ROOT / "diagrams").rglob("*.py"))
                 for number, line in enumerate(path.read_text().splitlines(), 1) if statement.match(line)]
    assert not offenders
    assert not (ROOT / "diagrams" / "cli.py").exists()
    assert not (ROOT / "diagrams" / "studies" / "synthetic" / "cli.py").exists()


def test_synth_whose_subject_falls_in_every_attempt_says_so_and_exits_1(tmp_path, monkeypatch):
    """A seed whose person cannot stand in its sea (``write_study`` gives up after the recipe's attempts, as
    ``--sample --seed 9202`` did): one line naming the subject and the fall, nothing written, exit 1 (not
    "unexpected")."""
    from diagrams.studies.synthetic.fall import SubjectFell

    def falls(*args, **kwargs):
        raise SubjectFell("subject03 fell in all 4 attempts: subject03 trial01 (attempt 3): independent person fell "
                          "at 57.85 s (lean)")

    monkeypatch.setattr("sysid.cli.write_study", falls)
    status, out, err = _run(main, ["synth", str(tmp_path / "out"), "--sample", "--no-progress"])
    assert status == 1 and out == "" and len(err.splitlines()) == 1, err
    assert "subject03 fell in all 4 attempts" in err and "nothing written" in err and "unexpected" not in err
    assert not (tmp_path / "out").exists()
