"""Design rules checked on the source: no import cycles, modules and functions of bounded size,
column names of the trajectory built in one place only (hqp.scenarios.schema)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: Source folder → installed package (pyproject's package-dir).
PACKAGES = {"hqp": "hqp", "robots": "hqp.robots", "scenarios": "hqp.scenarios"}
PACKAGES["benchmarks"] = "hqp.bench"
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 60
#: Known excesses in other issues' files, each to be removed by its owner; the test fails when
#: an entry is no longer needed, so that the list only shrinks.
KNOWN_LONG = {
    # numba kernels (issue 9): nopython code takes arrays, not objects, so each compiled path
    # spells out its arguments and work arrays; split further, it would copy them per call
    "hqp/_kernel.py:solve",
    "hqp/_primal_set.py:_primal_active_set",
    "hqp/_linalg.py:pivoted_qr",
}
KNOWN_CYCLES: set[frozenset[str]] = set()


def _modules() -> dict[str, Path]:
    out = {}
    for folder, package in PACKAGES.items():
        for path in sorted((ROOT / folder).glob("*.py")):
            name = package if path.stem == "__init__" else f"{package}.{path.stem}"
            out[name] = path
    return out


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """Modules of the package that ``name`` imports (top level or inside functions; not the
    ``if TYPE_CHECKING:`` blocks, which only the type checker reads)."""
    package = name if path.stem == "__init__" else name.rpartition(".")[0]
    found = set()
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):  # drop the type checker's imports before walking
        if isinstance(node, ast.If) and ast.unparse(node.test).endswith("TYPE_CHECKING"):
            node.body = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([base] if base else []))
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        found |= {t for t in targets if t in known and t != name}
    return found


def _cycles(graph: dict[str, set[str]]) -> list[set[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[set[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(component)

    for v in graph:
        if v not in index:
            visit(v)
    return out


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    known = set(modules)
    # a package's __init__ re-exports its modules: importing it is not importing them all
    return {n: _imports(n, p, known) - {n.rpartition(".")[0]} for n, p in modules.items()}


def test_no_import_cycles():
    cycles = {frozenset(c) for c in _cycles(_graph())}
    assert cycles <= KNOWN_CYCLES, sorted(map(sorted, cycles - KNOWN_CYCLES))


def test_the_cycle_finder_finds_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(graph) == [{"a", "b", "c"}]


def _too_long() -> set[str]:
    out = set()
    for path in _modules().values():
        rel = str(path.relative_to(ROOT))
        text = path.read_text()
        if len(text.splitlines()) > MAX_MODULE_LINES:
            out.add(rel)
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                if node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES:
                    out.add(f"{rel}:{node.name}")
    return out


def test_modules_and_functions_stay_short():
    long = _too_long()
    assert long <= KNOWN_LONG, sorted(long - KNOWN_LONG)
    assert not KNOWN_LONG - long, f"fixed, remove from KNOWN_LONG: {sorted(KNOWN_LONG - long)}"


#: Patterns that re-derive trajectory column names instead of using hqp.scenarios.schema.
COLUMN_PATTERNS = [r"isdigit\(\)", r"qdot\\d", r'f"e_\{', r'f"a_\{', r'"qdot\{', r'f"q\{']


def test_trajectory_column_names_are_built_only_by_the_schema():
    offenders = []
    for folder in ("scenarios", "benchmarks"):
        for path in sorted((ROOT / folder).glob("*.py")):
            if path.name == "schema.py":
                continue
            for pattern in COLUMN_PATTERNS:
                if re.search(pattern, path.read_text()):
                    offenders.append(f"{folder}/{path.name}: {pattern}")
    assert not offenders, offenders
