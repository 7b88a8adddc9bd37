"""The import layers: a subpackage imports only the layers below it, and no module imports in a circle.

The order is the data flow of :mod:`drillvib` (its docstring has the table).
Imports are read from the source with :mod:`ast`, so imports inside functions
count too: a late import is still a dependency.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

pytestmark = pytest.mark.unit

SRC = Path(__file__).resolve().parents[1] / "src" / "drillvib"
LAYERS = (
    "_version",
    "files",
    "config",
    "physics",
    "model",
    "integrate",
    "results",
    "simulate",
    "analysis",
    "sweep",
    "plotting",
    "report",
    "paper",
    "verification",
    "cli",
    "__main__",
)


def _module_name(path: Path) -> str:
    rel = path.relative_to(SRC.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """The drillvib modules one file imports (absolute names)."""
    tree = ast.parse(path.read_text())
    me = _module_name(path)
    package = me if path.name == "__init__.py" else me.rsplit(".", 1)[0]
    out: set[str] = set()
    typing_only = {  # imports under "if TYPE_CHECKING:" do not run
        id(n) for blk in ast.walk(tree) if isinstance(blk, ast.If) and "TYPE_CHECKING" in ast.unparse(blk.test)
        for stmt in blk.body for n in ast.walk(stmt)
    }  # fmt: skip
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("drillvib"))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                mod = f"{base}.{node.module}" if node.module else base
            else:
                mod = node.module or ""
            if not mod.startswith("drillvib"):
                continue
            out.add(mod)
            for a in node.names:  # "from drillvib.analysis import metrics" imports a module
                if (SRC.parent / (mod.replace(".", "/") + f"/{a.name}.py")).exists() or (
                    SRC.parent / (mod.replace(".", "/") + f"/{a.name}")
                ).is_dir():
                    out.add(f"{mod}.{a.name}")
    out.discard(me)
    return out


def _graph() -> dict[str, set[str]]:
    return {_module_name(p): _imports(p) for p in SRC.rglob("*.py")}


def _layer(module: str) -> int:
    parts = module.split(".")
    if len(parts) == 1:  # the package itself re-exports the public API from every layer
        return len(LAYERS)
    return LAYERS.index(parts[1])


def test_every_module_has_a_layer():
    for module in _graph():
        if module != "drillvib":
            assert module.split(".")[1] in LAYERS, f"{module}: not in a layer of tests/test_layers.py"


def test_lower_layers_never_import_upper_ones():
    bad = []
    for module, deps in _graph().items():
        for dep in deps:
            if dep == "drillvib" and module != "drillvib":
                bad.append(f"{module} imports the package top (use the module that defines the name)")
            elif dep != "drillvib" and _layer(dep) > _layer(module):
                bad.append(f"{module} ({LAYERS[_layer(module)]}) imports {dep} ({LAYERS[_layer(dep)]})")
    assert not bad, "\n".join(sorted(bad))


def test_no_import_circles():
    graph = _graph()
    cycles = []
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for d in sorted(graph.get(m, ())):
            if d not in graph:
                continue
            if state.get(d) == 1:
                cycles.append(" -> ".join(stack[stack.index(d) :] + [d]))
            elif d not in state:
                visit(d)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert not cycles, "\n".join(cycles)


#: underscored names that are documented public API of their library
DOCUMENTED = {"os._exit"}  # the os docs: exit without cleanup handlers (a forked worker)


def _private_reaches(path: Path) -> list[str]:
    """Private names of other modules that one file reaches: imported, or read as attributes."""
    tree = ast.parse(path.read_text())
    me = _module_name(path)
    out, aliases = [], {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if any(part.startswith("_") and not part.startswith("__") for part in a.name.split(".")):
                    out.append(f"{me}: import {a.name}")
                aliases[(a.asname or a.name).split(".")[0]] = a.name
        elif isinstance(node, ast.ImportFrom) and node.module:
            private = any(part.startswith("_") and not part.startswith("__") for part in node.module.split("."))
            if private and node.module != "drillvib._version":
                out.append(f"{me}: from {node.module}")
            for a in node.names:
                if a.name.startswith("_") and a.name != "__version__" and not a.name.startswith("__"):
                    out.append(f"{me}: from {node.module} import {a.name}")
                else:
                    aliases[a.asname or a.name] = f"{node.module}.{a.name}"
    for node in ast.walk(tree):  # module._name: an attribute of an imported name
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in aliases
            and node.attr.startswith("_")
            and not node.attr.startswith("__")
            and f"{aliases[node.value.id]}.{node.attr}" not in DOCUMENTED
        ):
            out.append(f"{me}: {node.value.id}.{node.attr}")
    return out


def test_no_private_names_across_modules():
    """No module imports or reads another module's private (underscored) name, nor scipy's private modules."""
    bad = [line for path in SRC.rglob("*.py") for line in _private_reaches(path)]
    assert not bad, "\n".join(sorted(bad))


def test_the_private_name_check_sees_each_form(tmp_path):
    """The check itself: each way of reaching a private name is reported (a check that cannot fail proves nothing)."""
    src = tmp_path / "drillvib" / "probe.py"
    src.parent.mkdir()
    src.write_text(
        "import scipy.integrate._ivp\nfrom scipy.integrate._ivp import common\n"
        "from drillvib.analysis.metrics import _helper\nfrom drillvib.analysis import metrics\nmetrics._cache\n"
    )
    global SRC
    saved, SRC = SRC, tmp_path / "drillvib"
    try:
        found = _private_reaches(src)
    finally:
        SRC = saved
    assert len(found) == 4, found
