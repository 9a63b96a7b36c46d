"""The shape the code keeps: layers without circles, public interfaces between modules, folders that show the
layers, a README that guides, and the run format spelled in one place. (Function complexity: ruff's C901 and
PLR0915, in ``pyproject.toml``.)"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("distributors", "benchmarks", "report", "run_format")


def sources():
    return [path for package in PACKAGES for path in sorted((ROOT / package).rglob("*.py"))]


MODULES_PER_FOLDER = 12
"""About a dozen modules at most in one package folder (issue 33): more hide the layers they belong to."""

LONG_MODULE = 600
"""A module over this many lines needs a reason (issue 33); none has one now."""

README_LINES = 300
"""The README is a guide; reference material lives in docs/."""


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def project_imports(path: Path) -> list[tuple[str, str | None, bool]]:
    """(imported module, imported name or None, whether at module level) for every import of a project module,
    imports under ``if TYPE_CHECKING`` left out."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    checking = {id(node) for branch in ast.walk(tree) if isinstance(branch, ast.If) and "TYPE_CHECKING" in ast.unparse(branch.test)
                for node in ast.walk(branch)}  # fmt: skip
    top = {id(node) for node in tree.body}
    found = []
    for node in ast.walk(tree):
        if id(node) in checking:
            continue
        if isinstance(node, ast.Import):
            found += [(alias.name, None, id(node) in top) for alias in node.names if alias.name.split(".")[0] in PACKAGES]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0 and node.module.split(".")[0] in PACKAGES:
            found += [(node.module, alias.name, id(node) in top) for alias in node.names]
    return found


def import_graph() -> dict[str, set[str]]:
    """Module → the project modules it imports, at any level of its code (a function-level import is an edge too),
    with the packages that importing a submodule initialises first (but the top-level packages, always first)."""
    modules = {module_name(path): path for path in sources()}
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for name, path in modules.items():
        for module, imported, _ in project_imports(path):
            target = f"{module}.{imported}" if imported and f"{module}.{imported}" in modules else module
            while target not in modules and "." in target:
                target = target.rsplit(".", 1)[0]
            parts = target.split(".")
            for depth in range(2, len(parts) + 1):  # a.b.c initialises a.b first
                package = ".".join(parts[:depth])
                if package in modules and package != name and not name.startswith(package + "."):
                    graph[name].add(package)
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        for successor in graph[node]:
            if successor not in index:
                visit(successor)
                low[node] = min(low[node], low[successor])
            elif successor in stack:
                low[node] = min(low[node], index[successor])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in graph:
        if node not in index:
            visit(node)
    return found


def test_no_import_circle():
    """No two modules import each other, directly or around a circle, even from inside a function."""
    assert circles(import_graph()) == []


def test_the_circle_finder_finds_a_circle():
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert circles({"a": {"b"}, "b": set()}) == []


def test_no_private_name_crosses_a_module_boundary():
    """What another module needs is public, with a docstring: no ``from x import _name`` between project modules."""
    offenders = [
        f"{module_name(path)} imports {imported} from {module}"
        for path in sources()
        for module, imported, _ in project_imports(path)
        if imported and imported.startswith("_") and not imported.startswith("__")
    ]
    assert offenders == []


def test_package_folders_show_their_layers():
    """No package folder holds more than about a dozen modules at its top level."""
    crowded = {}
    for folder in sorted({path.parent for path in sources()}):
        count = len([path for path in folder.glob("*.py") if path.name != "__init__.py"])
        if count > MODULES_PER_FOLDER:
            crowded[folder.relative_to(ROOT).as_posix()] = count
    assert crowded == {}


def test_no_module_needs_a_reason_for_its_length():
    long = {path.relative_to(ROOT).as_posix(): lines for path in sources() if (lines := path.read_text().count("\n")) > LONG_MODULE}
    assert long == {}


def test_the_readme_is_a_guide_and_the_reference_lives_in_docs():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert readme.count("\n") <= README_LINES
    for link in re.findall(r"\]\(((?:docs/)?[\w./-]+\.md)(?:#[\w-]*)?\)", readme):
        assert (ROOT / link).is_file(), f"the README links to {link}, which is not there"
    assert (ROOT / "CHANGELOG.md").is_file()


def string_constants(path: Path) -> list[str]:
    return [
        node.value
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
        if isinstance(node, ast.Constant) and isinstance(node.value, str)
    ]


def test_run_folder_paths_are_built_only_in_run_format():
    """No ``folder / "points"``-style path and no ``.csv.gz`` name outside run_format."""
    folders = {"points", "analysis", "cases", "tasks"}
    for path in sources():
        if path.parent.name == "run_format":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div):
                parts = [side.value for side in (node.left, node.right) if isinstance(side, ast.Constant)]
                assert not set(parts) & folders, f"{path.relative_to(ROOT)}:{node.lineno} builds a run-folder path by hand"
        for value in string_constants(path):
            assert not value.endswith(".csv.gz"), f"{path.relative_to(ROOT)} names a run file ({value!r}); use run_format.RunPaths"


def test_no_distributor_name_decides_what_runs_or_is_drawn():
    """Skips, perf groups, lower bounds and figure members come from capabilities, never from a list of names."""
    names = {"min-max", "min-norm", "qp-osqp", "qp-clarabel", "qp-cvxpy", "smooth-qp", "qp-quadprog"}
    modules = (
        "benchmarks/run/skips.py",
        "benchmarks/run/runner.py",
        "benchmarks/analysis/summary.py",
        "benchmarks/perf/targets.py",
        "benchmarks/perf/latency.py",
        "report/render.py",
    )
    for module in modules:
        found = {value for value in string_constants(ROOT / module) if value in names}
        assert not found, f"{module} names {sorted(found)}"
