"""The repository stands alone, and the package's public names resolve."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: a path out of the repository to the workplace's shared folder, in any of the spellings code uses
OUTSIDE = re.compile(r"\.\./" + "shared" + r"|[\"']" + "shared" + r"[\"']\s*[/,)]|parents\[\d\]\s*\.parent\b")
TEXT = {".py", ".ipynb", ".md", ".toml", ".txt", ".cfg", ".yaml", ".yml", ""}


def _tracked_files():
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
        files = [ROOT / line for line in out.splitlines()]
    except (OSError, subprocess.CalledProcessError):  # not a git checkout (an unpacked archive)
        files = [p for p in ROOT.rglob("*") if ".git" not in p.parts]
    return [p for p in files if p.is_file() and p.suffix in TEXT and "recordings" not in p.parts]


def test_nothing_refers_to_files_outside_the_repository():
    offenders = []
    for path in _tracked_files():
        for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            if OUTSIDE.search(line):
                offenders.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()[:100]}")
    assert not offenders, "references out of the repository:\n" + "\n".join(offenders)


def test_bundled_recordings_are_there_with_licence_and_provenance():
    from data_io.recordings import SOURCES, recording_path, recordings_folder
    for source in SOURCES:
        folder = recordings_folder() / source
        names = {p.name for p in folder.iterdir()}
        assert any(n.startswith("LICENSE") for n in names), f"{source}: no licence file"
        assert "README.md" in names, f"{source}: no provenance README"
    assert recording_path("nbp1406", "NBP1406_s330-2014-08-01.txt").stat().st_size > 300_000
    with pytest.raises(FileNotFoundError, match="cmu131 has"):
        recording_path("cmu131", "missing.bvh")


def test_public_names_resolve_and_parameters_import_without_drake():
    import diagrams
    for name in diagrams.__all__:
        assert getattr(diagrams, name) is not None, name
    code = "import sys, diagrams.parameters, data_io.kinematics; print('pydrake' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_data_io_never_imports_diagrams():
    """STYLE.md: ``data_io`` needs neither Drake nor the rest; ``diagrams`` and ``sysid`` may use it."""
    statement = re.compile(r"^\s*(?:from\s+(?:diagrams|sysid|pydrake)\b|import\s+(?:diagrams|sysid|pydrake)\b)")
    offenders = []
    for path in sorted((ROOT / "data_io").rglob("*.py")):
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if statement.match(line) or re.search(r"import_module\(\s*[\"'](?:diagrams|sysid|pydrake)", line):
                offenders.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not offenders, "data_io imports diagrams, sysid or Drake:\n" + "\n".join(offenders)
