"""The dependency rule: a package imports only from the layers below its own.

Every module under src/seahelm belongs to the unit whose name is the longest prefix of its
dotted path (``seahelm.ros.convert.json_codec`` -> ``ros.convert``, ``seahelm.nodes.control`` ->
``nodes``); every import of seahelm found in its AST, lazy imports in functions included, must
name a module of its own unit or of a unit in a lower layer. A new package fails here until it
is given its place in LAYERS.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "seahelm"

#: bottom to top; units of one layer import none of each other
LAYERS: tuple[tuple[str, ...], ...] = (
    ("errors", "messages", "interrupt", "models", "version"),  # models: the detector weights
    ("geometry", "interface"),
    ("runtime",),  # the framework: node contract, executor, check_node
    ("ros.convert",),  # ROS message formats, no middleware: the logs write them too
    ("colreg",),  # the rules of the road: the evaluator, and what the planner classifies by
    ("estimation", "perception", "planning"),
    ("control", "sim", "avoidability"),  # avoidability: scoring by the escapes (colreg, planning)
    ("schema",),  # the scenario's sections, one module per part
    ("scenario", "training"),
    ("nodes", "encounters"),  # encounters: generated scenario files (scenario, colreg)
    ("parameters",),  # each algorithm's parameters from its section
    ("graph", "gemini", "video"),
    ("summary", "run_loop"),
    ("runner",),
    ("plots", "campaign", "campaign_table"),
    ("results", "logs", "campaign_report", "search"),  # the last two: campaigns read, searched
    ("ros",),  # the ROS runtimes, the lock step, the orchestration of `seahelm graph`
    ("bench",),
    ("cli",),
    ("__main__",),
)
RANK = {unit: i for i, layer in enumerate(LAYERS) for unit in layer}


def unit_of(module: str) -> str:
    """The unit of ``module`` (dotted, without ``seahelm.``): its longest prefix in LAYERS."""
    parts = module.split(".")
    for n in range(len(parts), 0, -1):
        prefix = ".".join(parts[:n])
        if prefix in RANK:
            return prefix
    raise AssertionError(f"seahelm.{module}: no layer in LAYERS holds it")


def _module_name(path: Path, root: Path) -> tuple[str, bool]:
    parts = list(path.relative_to(root).with_suffix("").parts)
    package = parts[-1] == "__init__"
    return ".".join(parts[:-1] if package else parts), package


def imports_of(path: Path, root: Path = SRC) -> set[str]:
    """The seahelm modules that ``path`` imports (dotted, without ``seahelm.``)."""
    me, package = _module_name(path, root)
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against this module's package
                base = me.split(".") if package else me.split(".")[:-1]
                base = base[: len(base) - node.level + 1]
                module = ".".join([*base, node.module] if node.module else base)
                names = [f"seahelm.{module}".rstrip(".")]
            else:
                names = [node.module or ""]
            if names[0] == "seahelm":  # from seahelm import interrupt
                names = [f"seahelm.{a.name}" for a in node.names]
        else:
            continue
        found |= {n.removeprefix("seahelm.") for n in names if n.startswith("seahelm.")}
    return found


def violations(root: Path = SRC) -> list[str]:
    """Every import against the rule under ``root`` (the seahelm package), one line each."""
    out = []
    for path in sorted(root.rglob("*.py")):
        me, _ = _module_name(path, root)
        if not me:
            continue  # seahelm/__init__.py
        mine = unit_of(me)
        for module in sorted(imports_of(path, root)):
            theirs = unit_of(module)
            if theirs == mine:
                continue
            if RANK[theirs] >= RANK[mine]:
                out.append(f"seahelm.{me} ({mine}) imports seahelm.{module} ({theirs})")
    return out


def test_no_package_imports_from_a_layer_above_or_beside_it() -> None:
    assert violations() == []


def test_every_unit_in_layers_exists() -> None:
    for unit in RANK:
        path = SRC.joinpath(*unit.split("."))
        assert path.is_dir() or path.with_suffix(".py").is_file(), unit


def test_the_check_finds_upward_sideways_and_relative_imports(tmp_path: Path) -> None:
    root = tmp_path / "seahelm"
    files = {
        "geometry.py": "from seahelm.messages import Obstacle\n",  # downward: allowed
        "runtime/node.py": "def f():\n    from seahelm.runner import run_scenario\n",
        "sim/vessel.py": "from seahelm import control\n",  # beside it, in its own layer
        "nodes/fusion.py": "from ..cli import main\n",
        "ros/convert/json_codec.py": "import seahelm.ros.lockstep\n",
        "planning/local_goal.py": "from seahelm.control.safety_filter import SafetyEllipse\n",
    }
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    assert violations(root) == [
        "seahelm.nodes.fusion (nodes) imports seahelm.cli (cli)",
        "seahelm.planning.local_goal (planning) imports seahelm.control.safety_filter (control)",
        "seahelm.ros.convert.json_codec (ros.convert) imports seahelm.ros.lockstep (ros)",
        "seahelm.runtime.node (runtime) imports seahelm.runner (runner)",
        "seahelm.sim.vessel (sim) imports seahelm.control (control)",
    ]
