"""Imports point down, and no module imports itself round a circle.

The package's layers, bottom to top (README, the plan of the house):

- ``data_io``: recordings in, SI quantities out; imports neither of the others, nor Drake;
- ``diagrams``: the Drake systems and what uses them; within it ``diagrams.parameters`` and
  ``diagrams.systems`` at the bottom (they never import the runner, the studies or the commands),
  then ``diagrams.sea_trial`` and the drawing and export modules, then ``diagrams.studies``;
- ``sysid``: identification, and what needs both identification and the model (the study pipeline,
  the command).

Every import counts, at the top of a module or inside a function: the graph is read from each module's
syntax tree, so an import written inside a function cannot hide an arrow pointing up.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("data_io", "diagrams", "sysid")
#: module prefix -> the prefixes it may not import (its own layer's higher parts and every higher layer)
FORBIDDEN = {
    "data_io": ("diagrams", "sysid", "pydrake"),
    "diagrams": ("sysid",),
    "diagrams.parameters": ("diagrams.systems", "diagrams.sea_trial", "diagrams.studies", "diagrams.visualization",
                            "diagrams.opensim_export", "diagrams.main", "pydrake"),
    "diagrams.systems": ("diagrams.sea_trial", "diagrams.studies", "diagrams.visualization",
                         "diagrams.opensim_export", "diagrams.main"),
    "diagrams.sea_trial": ("diagrams.studies", "diagrams.main"),
}


def _modules() -> dict[str, Path]:
    out = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def _imports(name: str, path: Path) -> set[str]:
    """Every module named in an import statement of ``path`` (absolute, relative imports resolved)."""
    found = set()
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parent + ([base] if base else []))
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)
    return found


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    graph = {}
    for name, path in modules.items():
        targets = set()
        for target in _imports(name, path):
            while target and target not in modules and not target.startswith("pydrake"):
                target = target.rpartition(".")[0]
            if target and target != name:
                targets.add(target.split(".")[0] if target.startswith("pydrake") else target)
        graph[name] = targets
    return graph


def _under(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def test_every_import_points_down():
    offenders = []
    for name, targets in sorted(_graph().items()):
        for layer, forbidden in FORBIDDEN.items():
            if _under(name, layer):
                offenders += [f"{name} imports {t}" for t in sorted(targets) if any(_under(t, f) for f in forbidden)]
    assert not offenders, "imports pointing up:\n" + "\n".join(offenders)


def test_no_module_imports_itself_round_a_circle():
    graph = {k: {t for t in v if t in _modules()} for k, v in _graph().items()}
    index, low, stack, on_stack, circles, counter = {}, {}, [], set(), [], [0]

    def visit(v):  # Tarjan's strongly connected components
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert not circles, "modules importing each other: " + "; ".join(" <-> ".join(c) for c in circles)


def test_the_graph_sees_an_import_inside_a_function(tmp_path):
    """The reader is not fooled by an import written inside a function (the way arrows used to hide)."""
    path = tmp_path / "m.py"
    path.write_text("def f():\n    from sysid.identification import identify_gains\n    from . import sibling\n")
    assert _imports("diagrams.studies.m", path) >= {"sysid.identification", "diagrams.studies.sibling"}
