"""The package's layers and its import graph: no module imports one of a layer above it, and
no import cycles (imports inside functions included: a deferred import is still a dependency).

LAYERS below lists them top to bottom (docs/design.md, "Layout"); a module may import its own
layer and any below it. The renderer (render/) reads output folders only: the simulator never
imports it.
"""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "warpsph"

#: top to bottom; a module belongs to the first entry that is it or its package
LAYERS = [
    # the package itself re-exports the library's API (load_scene, run, ...) from the top
    ("command line and library API", ["warpsph.__main__", "warpsph.cli", "warpsph.studies"]),
    ("a run", ["warpsph.run", "warpsph.render_hook", "warpsph.plots", "warpsph.progress", "warpsph.results"]),
    ("initial conditions, outputs, verification", ["warpsph.initial", "warpsph.io", "warpsph.verify"]),
    ("time integration", ["warpsph.integrate"]),
    ("the force model", ["warpsph.model.force_model"]),
    ("physics terms", ["warpsph.terms"]),
    ("particle data and launches", ["warpsph.model"]),
    ("kernels", ["warpsph.kernels"]),
    ("configuration", ["warpsph.config"]),
    (
        "utilities",
        ["warpsph.errors", "warpsph.console", "warpsph.argparsing", "warpsph.kernel_cache", "warpsph.version"],
    ),
]


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict:
    return {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def _imports(name: str, path: Path, modules: dict) -> set:
    """The warpsph modules that ``name`` imports (anywhere in the file)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            targets = [f"{target}.{a.name}" for a in node.names] + [target]
        else:
            continue
        for t in targets:
            while t and t not in modules:
                t = t.rpartition(".")[0]
            if t and t != name:
                found.add(t)
    return found


def _graph() -> dict:
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def _layer(name: str) -> int:
    """The index in LAYERS of a module (0: the top), -1 where none."""
    if name == "warpsph":
        return 0  # warpsph/__init__.py: the library's API
    for index, (_, prefixes) in enumerate(LAYERS):
        if any(name == p or name.startswith(p + ".") for p in prefixes):
            return index
    return -1


def test_every_module_has_a_layer():
    assert [m for m in _modules() if _layer(m) < 0] == []


def test_no_module_imports_a_layer_above_it():
    graph = _graph()
    upward = [
        f"{m} ({LAYERS[_layer(m)][0]}) imports {t} ({LAYERS[_layer(t)][0]})"
        for m, targets in graph.items()
        for t in sorted(targets)
        if _layer(t) < _layer(m)
    ]
    assert upward == []


def test_no_import_cycles():
    graph = _graph()
    index, low, stack, on_stack, cycles = {}, {}, [], set(), []

    def visit(v):  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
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
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert cycles == []


def test_the_simulator_never_imports_the_renderer():
    offending = []
    for name, path in _modules().items():
        for node in ast.walk(ast.parse(path.read_text())):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else ([node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else [])
            )
            offending += [f"{name}: {n}" for n in names if n.split(".")[0] in ("render", "pyvista", "vtk")]
    assert offending == []
