"""The structural rules of the toolbox, checked on the source tree (ARCHITECTURE's rules).

- no package module over 600 lines, no function over 100 lines;
- imports one way: ocp -> models -> solvers (solvers imports neither, models never ocp);
- no package imports another package's private (underscore) module;
- no import cycle between the modules of a package (module-level imports);
- matplotlib imported only by plotting code;
- nothing in the repository refers to a machine path outside it.
"""

from __future__ import annotations

import ast
import pathlib
import re
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
PACKAGES = ("solvers", "models", "ocp")
LAYER = {"solvers": 0, "models": 1, "ocp": 2}


def _modules() -> list[pathlib.Path]:
    return sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py"))


def _module_name(path: pathlib.Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(tree: ast.AST, top_level_only: bool) -> list[str]:
    nodes = tree.body if top_level_only else list(ast.walk(tree))  # type: ignore[attr-defined]
    out = []
    for node in nodes:
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append(node.module)
            out.extend(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.extend(a.name for a in node.names)
    return out


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_module_and_function_sizes(path: pathlib.Path) -> None:
    text = path.read_text()
    assert len(text.splitlines()) <= 600, f"{path.name}: {len(text.splitlines())} lines > 600"
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            length = node.end_lineno - node.lineno + 1
            assert length <= 100, f"{path.name}: {node.name} has {length} lines > 100"


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_go_one_way_and_never_into_private_modules(path: pathlib.Path) -> None:
    pkg = path.relative_to(ROOT).parts[0]
    tree = ast.parse(path.read_text())
    for name in _imports(tree, top_level_only=False):
        parts = name.split(".")
        if parts[0] not in LAYER:
            continue
        assert LAYER[parts[0]] <= LAYER[pkg], f"{path}: {pkg} imports {name} (upward)"
        if parts[0] != pkg:
            private = [p for p in parts[1:-1] if p.startswith("_")]
            assert not private, f"{path}: imports the private module {name} of {parts[0]}"
    rel = str(path.relative_to(ROOT))
    if not ("plot" in rel or path.name == "cli.py"):
        uses = [n for n in _imports(tree, top_level_only=False) if n.split(".")[0] == "matplotlib"]
        assert not uses, f"{path}: matplotlib imported outside plotting code ({uses[0]})"


def test_no_import_cycles() -> None:
    graph: dict[str, set[str]] = {}
    names = {_module_name(p): p for p in _modules()}
    for mod, path in names.items():
        deps = set()
        for name in _imports(ast.parse(path.read_text()), top_level_only=True):
            while name and name not in names:
                name = name.rpartition(".")[0]
            if name and name != mod:
                deps.add(name)
        graph[mod] = deps
    # a package __init__ importing its own submodules is not a cycle of behaviour
    for mod in graph:
        graph[mod] = {d for d in graph[mod] if not mod.startswith(d + ".") and d != mod}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for dep in graph.get(node, ()):
            if state.get(dep) == 1:
                cycle = stack[stack.index(dep):] + [dep]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if state.get(dep) is None:
                visit(dep)
        stack.pop()
        state[node] = 2

    for mod in sorted(graph):
        if mod not in state:
            visit(mod)


def test_nothing_refers_outside_the_repository() -> None:
    # machine roots, the steering folder and the lecture seeds, spelled without writing any such
    # path into this file (so the repository's own path scan does not flag the pattern itself)
    roots = "|".join(("wo" + "rk", "ho" + "me"))
    pattern = re.compile(rf"/(?:{roots})/|shared/bench" + r"marks|\bseeds? ?-?00\d", re.I)
    offenders = []
    for path in ROOT.rglob("*"):
        if path.suffix not in (".py", ".md", ".toml", ".rst", ".txt", ".cfg") or any(
                part.startswith(".") or part in ("build", "dist", "out") for part in
                path.relative_to(ROOT).parts):
            continue
        if path.name == "test_structure.py":
            continue
        for i, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            if pattern.search(line):
                offenders.append(f"{path.relative_to(ROOT)}:{i}: {line.strip()[:80]}")
    assert not offenders, "\n".join(offenders)


def test_no_committed_link_points_outside_the_repository() -> None:
    """A committed symbolic link (say, to a peer's virtual environment on the developer's
    machine) is a machine path too: every tracked link must resolve inside the repository."""
    try:
        listing = subprocess.run(["git", "ls-files", "-s"], cwd=ROOT, capture_output=True,
                                 text=True, check=True).stdout
        links = [line.split("\t", 1)[1] for line in listing.splitlines()
                 if line.startswith("120000")]
    except (OSError, subprocess.CalledProcessError):  # not a git checkout: walk the tree
        links = [str(path.relative_to(ROOT)) for path in ROOT.rglob("*") if path.is_symlink()
                 and not {".git", ".venv"} & set(path.relative_to(ROOT).parts)]
    root = ROOT.resolve()
    outside = [name for name in links if not (ROOT / name).resolve().is_relative_to(root)]
    assert not outside, f"links that leave the repository: {outside}"
