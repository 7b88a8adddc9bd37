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
    "facade",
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


# ---------------------------------------------------------------- the facades (issue 21)


def _subpackages() -> list[str]:
    return sorted(p.name for p in SRC.iterdir() if (p / "__init__.py").exists())


def _public(sub: str) -> set[str]:
    """The public surface of a subpackage: its ``__all__``, read from the source of its ``__init__``."""
    tree = ast.parse((SRC / sub / "__init__.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "__all__" for t in node.targets):
            return set(ast.literal_eval(node.value))
    return set()


def _cross_imports(path: Path) -> list[tuple[str, str, str]]:
    """(importing module, subpackage imported from, name) of every import of another subpackage's name."""
    me = _module_name(path)
    mine = me.split(".")[1] if me.count(".") >= 1 else ""
    subs = set(_subpackages())
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").startswith("drillvib."):
            sub = node.module.split(".")[1]
            if sub in subs and sub != mine:
                out += [(me, sub, a.name) for a in node.names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                parts = a.name.split(".")
                if len(parts) >= 3 and parts[0] == "drillvib" and parts[1] in subs and parts[1] != mine:
                    out.append((me, parts[1], parts[2]))
    return out


def test_every_subpackage_declares_its_public_surface():
    missing = [sub for sub in _subpackages() if not _public(sub)]
    assert not missing, f"no __all__ in the __init__ of {missing}"


def test_a_layer_uses_only_the_public_names_of_another():
    """A module imports from another subpackage only the names its facade declares (``__all__``):
    through the facade (``from drillvib.model import assemble``) or the module that defines them."""
    bad = [
        f"{me} imports {name!r} of drillvib.{sub}, which its facade does not declare public"
        for path in SRC.rglob("*.py")
        for me, sub, name in _cross_imports(path)
        if name not in _public(sub)
    ]
    assert not bad, "\n".join(sorted(set(bad)))


def test_every_public_name_resolves_through_its_facade():
    """Each declared name can be had from the facade (eagerly imported, a submodule, or lazily, PEP 562)."""
    import importlib

    bad = []
    for sub in _subpackages():
        if sub == "verification":
            continue  # its modules need SymPy, an optional dependency (tests/test_derivation.py imports them)
        package = importlib.import_module(f"drillvib.{sub}")
        for name in sorted(_public(sub)):
            try:
                getattr(package, name)
            except AttributeError:
                try:
                    importlib.import_module(f"drillvib.{sub}.{name}")
                except ImportError:
                    bad.append(f"drillvib.{sub}.{name}")
    assert not bad, "declared public but not reachable: " + ", ".join(bad)


def test_the_facade_rule_sees_a_private_reach(tmp_path):
    """The rule itself: an import of a name another subpackage does not declare is reported."""
    src = tmp_path / "drillvib" / "sweep" / "probe.py"
    (tmp_path / "drillvib" / "model").mkdir(parents=True)
    src.parent.mkdir(parents=True)
    (tmp_path / "drillvib" / "model" / "__init__.py").write_text('__all__ = ["assemble"]\n')
    (src.parent / "__init__.py").write_text('__all__ = ["run"]\n')
    src.write_text("from drillvib.model.assembly import assemble, Layout\nimport drillvib.model.kernels\n")
    global SRC
    saved, SRC = SRC, tmp_path / "drillvib"
    try:
        found = [(sub, name) for me, sub, name in _cross_imports(src) if name not in _public(sub)]
    finally:
        SRC = saved
    assert found == [("model", "Layout"), ("model", "kernels")], found
