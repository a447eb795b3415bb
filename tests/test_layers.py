"""The package's layers: the import-linter contracts of pyproject.toml hold, and each one breaks when an import
that it forbids is added to the graph; no import cycle between packages, counted independently with grimp.

Imports inside functions count (grimp reads every import statement); imports under ``if TYPE_CHECKING:`` do not
(``exclude_type_checking_imports``), since they never run.
"""

from __future__ import annotations

import ast
import copy
import re
import tomllib
from pathlib import Path
from typing import Any

import pytest

grimp = pytest.importorskip("grimp")
importlinter_api = pytest.importorskip("importlinter.api")  # configures import-linter's adapters

from importlinter.application import use_cases  # noqa: E402
from importlinter.application.app_config import settings  # noqa: E402

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"
PACKAGE = PYPROJECT.parent / "src" / "mvreach"


@pytest.fixture(scope="module")
def graph() -> Any:
    """The import graph of mvreach as lint-imports builds it (no cache)."""
    return grimp.build_graph("mvreach", exclude_type_checking_imports=True, cache_dir=None)


@pytest.fixture(scope="module")
def options() -> Any:
    """The [tool.importlinter] options of pyproject.toml."""
    return use_cases.read_user_options(str(PYPROJECT))


class _Builder:
    """A graph builder handing import-linter a graph made here (the real one, or one with an added import)."""

    def __init__(self, graph: Any) -> None:
        self.graph = graph

    def build(self, **kwargs: Any) -> Any:
        return copy.deepcopy(self.graph)


CONTRACTS = ("layers", "core", "acyclic")


def broken_contracts(graph: Any, monkeypatch: pytest.MonkeyPatch) -> set[str]:
    """The ids of the contracts of pyproject.toml that ``graph`` breaks (``lint-imports`` run on it)."""
    with monkeypatch.context() as patch:
        patch.setitem(settings._config, "GRAPH_BUILDER", _Builder(graph))
        return {
            contract
            for contract in CONTRACTS
            if not use_cases.lint_imports(str(PYPROJECT), limit_to_contracts=(contract,), cache_dir=None, no_logo=True)
        }


def test_contracts_are_the_three_of_the_issue(options: Any) -> None:
    """Layers, the core's imports and acyclicity, with TYPE_CHECKING imports excluded."""
    assert options.session_options["exclude_type_checking_imports"] in (True, "true", "True")
    types = {c["id"]: c["type"] for c in options.contracts_options}
    assert types == {"layers": "layers", "core": "forbidden", "acyclic": "acyclic_siblings"}
    assert tuple(types) == CONTRACTS


def test_contracts_hold(graph: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    """mvreach keeps every contract (run `lint-imports` to see where one is broken)."""
    assert broken_contracts(graph, monkeypatch) == set()


@pytest.mark.parametrize(
    ("importer", "imported", "contract"),
    [
        ("mvreach.planning.reach", "mvreach.export", "layers"),  # the library imports I/O
        ("mvreach.sigma.lookup", "mvreach.viewer.api", "layers"),  # the library imports an application
        ("mvreach.dataset.spec", "mvreach.sim.track", "layers"),  # I/O imports an application
        ("mvreach.core.gains", "mvreach.metrics", "core"),  # same layer, but core imports only core
        ("mvreach.core.rollout", "mvreach._extras", "core"),  # a private helper other than _checks, _recent, _warn
        ("mvreach.arms.base", "mvreach.planning.reach", "acyclic"),  # planning imports arms: a cycle
        ("mvreach.dataset.spec", "mvreach.dataset.run", "acyclic"),  # run imports spec: a cycle in dataset
        ("mvreach.viewer.tracks", "mvreach.viewer.api", "acyclic"),  # api imports tracks: a cycle in viewer
    ],
)
def test_a_forbidden_import_breaks_its_contract(
    graph: Any, monkeypatch: pytest.MonkeyPatch, importer: str, imported: str, contract: str
) -> None:
    """One added import breaks the contract that forbids it, and no other one."""
    assert importer in graph.modules and imported in graph.modules
    assert not graph.direct_import_exists(importer=importer, imported=imported)
    before = set(broken_contracts(graph, monkeypatch))
    mutated = copy.deepcopy(graph)
    mutated.add_import(importer=importer, imported=imported, line_number=1, line_contents=f"import {imported}")
    after = set(broken_contracts(mutated, monkeypatch))
    assert after - before == {contract}
    assert contract not in before, f"the contract {contract!r} is broken already: run lint-imports"


def _package(module: str) -> str:
    """The subpackage (or top-level module) of mvreach that holds ``module``."""
    return ".".join(module.split(".")[:2])


def test_no_cycle_between_packages(graph: Any) -> None:
    """The graph of packages (every import of a module counted for its package) has no cycle; grimp only."""
    edges: dict[str, set[str]] = {}
    for module in graph.modules:
        for imported in graph.find_modules_directly_imported_by(module):
            if _package(module) != _package(imported) and module != "mvreach":
                edges.setdefault(_package(module), set()).add(_package(imported))
    cycles = []
    for start in sorted(edges):
        # a path back to start through other packages is a cycle
        stack, seen = [(start, (start,))], set()
        while stack:
            node, path = stack.pop()
            for nxt in sorted(edges.get(node, ())):
                if nxt == start:
                    cycles.append(" -> ".join((*path, start)))
                elif nxt not in seen:
                    seen.add(nxt)
                    stack.append((nxt, (*path, nxt)))
    assert cycles == []


def test_no_layer_imports_the_facade(graph: Any) -> None:
    """Nothing inside the package imports ``mvreach`` itself (the facade of lazy names): it imports the module
    that owns the name."""
    importers = sorted(m for m in graph.find_modules_that_directly_import("mvreach") if m != "mvreach")
    details = [
        f"{d['importer']}:{d['line_number']} {d['line_contents']}"
        for m in importers
        for d in graph.get_import_details(importer=m, imported="mvreach")
    ]
    assert details == []


def _function_imports(node: ast.AST, in_function: bool = False) -> list[ast.Import | ast.ImportFrom]:
    """The import statements inside functions below ``node``, those under ``if TYPE_CHECKING:`` left out."""
    found = []
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
            continue
        if in_function and isinstance(child, ast.Import | ast.ImportFrom):
            found.append(child)
        inside = in_function or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda)
        found += _function_imports(child, inside)
    return found


def imports_inside_functions(package: Path = PACKAGE) -> list[tuple[str, int, str, str]]:
    """(file, line, import statement, its comment) of every import inside a function of ``package``."""
    rows = []
    for path in sorted(package.rglob("*.py")):
        text = path.read_text()
        lines = text.splitlines()
        for node in _function_imports(ast.parse(text)):
            line = lines[node.lineno - 1]
            comment = line.split("#", 1)[1].strip() if "#" in line else ""
            rows.append((str(path.relative_to(package.parent)), node.lineno, ast.unparse(node), comment))
    return rows


def test_imports_inside_functions_are_optional_extras_named_in_a_comment() -> None:
    """An import inside a function is one of an optional extra, and says which: ``# optional: the plot extra``
    (any words after), naming an extra of pyproject.toml."""
    extras = set(tomllib.loads(PYPROJECT.read_text())["project"]["optional-dependencies"])
    unnamed = [
        f"{file}:{line}: {statement}  # {comment}"
        for file, line, statement, comment in imports_inside_functions()
        if not ((found := re.search(r"optional: the (\w+) extra", comment)) and found.group(1) in extras)
    ]
    assert unnamed == []
