"""The house's size limits: no module over 400 lines, no node over 150, no function over 60.

An AST check over ``src/seahelm``. A class is a node when it derives, directly or through other
classes of the package, from :class:`seahelm.runtime.node.Node`. A function's length runs from its
``def`` line to its last line (docstring included, decorators not). Exceptions are listed in
``ALLOWED`` below, each with the reason why the code is one piece.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "seahelm"

MAX_MODULE_LINES = 400
MAX_NODE_LINES = 150
MAX_FUNCTION_LINES = 60

# "path relative to src/seahelm" or "path::Qualified.name" -> the reason it may exceed its limit.
ALLOWED: dict[str, str] = {
    "perception/obstacle_map.py::update_map": (
        "its docstring, 39 of its lines, states each rule of the map's filter (association, "
        "velocity gating, closing velocity) for callers; the code itself is 34 lines, the "
        "correction of an entry being _corrected"
    ),
}


@dataclass(frozen=True)
class Excess:
    """One module, node class or function over its limit."""

    key: str
    kind: str
    lines: int
    limit: int

    def __str__(self) -> str:
        return f"{self.key}: {self.kind} of {self.lines} lines (limit {self.limit})"


def _span(node: ast.AST) -> int:
    end = getattr(node, "end_lineno", None)
    start = getattr(node, "lineno", None)
    assert isinstance(end, int) and isinstance(start, int)
    return end - start + 1


def _base_name(base: ast.expr) -> str | None:
    """``Node``, ``Node[S]``, ``node.Node`` and ``node.Node[S]`` -> ``"Node"``."""
    if isinstance(base, ast.Subscript):
        base = base.value
    if isinstance(base, ast.Name):
        return base.id
    if isinstance(base, ast.Attribute):
        return base.attr
    return None


def _modules(root: Path) -> dict[str, ast.Module]:
    return {
        path.relative_to(root).as_posix(): ast.parse(path.read_text(encoding="utf-8"))
        for path in sorted(root.rglob("*.py"))
    }


def _node_class_names(modules: dict[str, ast.Module]) -> set[str]:
    """Names of the package's classes deriving from ``Node``, to a fixed point over the bases."""
    bases: dict[str, set[str]] = {}
    for tree in modules.values():
        for cls in ast.walk(tree):
            if isinstance(cls, ast.ClassDef):
                names = {_base_name(base) for base in cls.bases}
                bases.setdefault(cls.name, set()).update(n for n in names if n is not None)
    nodes = {"Node"}
    grew = True
    while grew:
        grew = False
        for name, parents in bases.items():
            if name not in nodes and parents & nodes:
                nodes.add(name)
                grew = True
    return nodes


def _definitions(
    body: list[ast.stmt], prefix: str
) -> list[tuple[str, ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef]]:
    """Every class and function under ``body`` with its qualified name (``A.f``, ``f.inner``)."""
    found: list[tuple[str, ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef]] = []
    for stmt in body:
        if isinstance(stmt, ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            qualname = f"{prefix}{stmt.name}"
            found.append((qualname, stmt))
            found.extend(_definitions(stmt.body, f"{qualname}."))
    return found


def excesses(root: Path) -> list[Excess]:
    """Every module, node class and function under ``root`` over its limit."""
    modules = _modules(root)
    node_names = _node_class_names(modules) - {"Node"}
    found: list[Excess] = []
    for rel, tree in modules.items():
        n_lines = len((root / rel).read_text(encoding="utf-8").splitlines())
        if n_lines > MAX_MODULE_LINES:
            found.append(Excess(rel, "module", n_lines, MAX_MODULE_LINES))
        for qualname, definition in _definitions(tree.body, ""):
            key = f"{rel}::{qualname}"
            if isinstance(definition, ast.ClassDef):
                if definition.name in node_names and _span(definition) > MAX_NODE_LINES:
                    found.append(Excess(key, "node", _span(definition), MAX_NODE_LINES))
            elif _span(definition) > MAX_FUNCTION_LINES:
                found.append(Excess(key, "function", _span(definition), MAX_FUNCTION_LINES))
    return found


def test_no_module_node_or_function_over_its_limit() -> None:
    over = [excess for excess in excesses(SRC) if excess.key not in ALLOWED]
    assert not over, "over the house limits:\n" + "\n".join(str(excess) for excess in over)


def test_every_allowlisted_entry_exists_and_is_still_over_its_limit() -> None:
    keys = {excess.key for excess in excesses(SRC)}
    stale = sorted(set(ALLOWED) - keys)
    assert not stale, f"allowlisted but within the limits (or gone): {stale}"


def test_every_allowlisted_entry_states_a_reason() -> None:
    unstated = sorted(key for key, reason in ALLOWED.items() if len(reason.split()) < 5)
    assert not unstated, f"allowlisted without a stated reason: {unstated}"


def test_the_check_finds_a_long_module_a_long_node_and_a_long_function(tmp_path: Path) -> None:
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_FUNCTION_LINES))
    (tmp_path / "long_function.py").write_text(f"def f() -> None:\n{body}\n", encoding="utf-8")
    methods = "\n".join(f"    def m{i}(self) -> None:\n        pass\n" for i in range(80))
    (tmp_path / "node.py").write_text(
        f"class Node:\n    pass\n\n\nclass Base(Node):\n    pass\n\n\nclass Big(Base):\n{methods}",
        encoding="utf-8",
    )
    (tmp_path / "long_module.py").write_text("x = 1\n" * (MAX_MODULE_LINES + 1), encoding="utf-8")
    (tmp_path / "fits.py").write_text("def g() -> int:\n    return 1\n", encoding="utf-8")
    found = {(excess.key, excess.kind) for excess in excesses(tmp_path)}
    assert found == {
        ("long_function.py::f", "function"),
        ("node.py::Big", "node"),
        ("long_module.py", "module"),
    }
