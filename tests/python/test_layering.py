"""The layering of py/compacta, read from its source with ast (nothing is imported): no import circles, no
module that imports the package's own __init__, one module that loads the compiled engine, and imports inside
functions only for optional or heavy dependencies (or with a comment that says why)."""
import ast
import os

import pytest

PACKAGE = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", "py", "compacta"))
# Third-party packages a function may import where it needs them: optional, or too slow to import for every
# command (scipy, matplotlib).
OPTIONAL = {"matplotlib", "scipy", "tqdm", "distributed", "vtkmodules", "gsd", "ase", "selenium"}


def _modules() -> dict:
    """{dotted name: path} of every module of the package."""
    found = {}
    root = os.path.dirname(PACKAGE)
    for folder, _, files in os.walk(PACKAGE):
        for name in files:
            if name.endswith(".py"):
                path = os.path.join(folder, name)
                dotted = os.path.relpath(path, root)[:-3].replace(os.sep, ".")
                found[dotted.removesuffix(".__init__")] = path
    return found


MODULES = _modules()


def _imports(module: str, path: str):
    """(line, imported dotted name, inside a function, the source line) for every import of the module; a
    `from X import name` gives X.name where that is a module, X otherwise."""
    with open(path) as f:
        source = f.read()
    lines, tree = source.splitlines(), ast.parse(source)
    package = module if path.endswith("__init__.py") else module.rpartition(".")[0]

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inside = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.Import):
                for alias in child.names:
                    yield child.lineno, alias.name, inside, lines[child.lineno - 1]
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")[:len(package.split(".")) - (child.level - 1)]
                    target = ".".join(base + ([child.module] if child.module else []))
                else:
                    target = child.module
                for alias in child.names:
                    name = f"{target}.{alias.name}"
                    yield child.lineno, name if name in MODULES else target, inside, lines[child.lineno - 1]
            yield from visit(child, inside)
    yield from visit(tree, False)


def _graph() -> dict:
    """{module: the package's modules it imports}, at the top or in a function. Importing a.b.c runs a.b's
    __init__ first, so it counts as importing a.b too (unless the importer is inside a.b)."""
    edges = {}
    for module, path in MODULES.items():
        own = module.split(".")
        for _, target, _, _ in _imports(module, path):
            if target.split(".")[0] != "compacta":
                continue
            parts = target.split(".")
            edges.setdefault(module, set()).add(target)
            for k in range(2, len(parts)):
                if own[:k] != parts[:k] and ".".join(parts[:k]) in MODULES:
                    edges[module].add(".".join(parts[:k]))
    return edges


def _cycles(edges: dict) -> list:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def connect(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                connect(w)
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
                found.append(sorted(component))
    for v in sorted(set(edges) | {w for targets in edges.values() for w in targets}):
        if v not in index:
            connect(v)
    return found


# The floors of doc/architecture.md, lowest first (by the first name below compacta): a module imports only
# from its own floor or the ones below.
FLOORS = (("compiled", "version", "atomic", "parameters", "laws", "validation", "writelock", "steps", "progress",
           "bed", "bed_file"),
          ("stats",), ("inspection", "recording"), ("analysis", "interchange", "export_vtk", "render", "viewer"),
          ("engines", "settings", "scene", "thermo", "packing", "presets", "periodic", "compaction", "resume"),
          ("campaign",), ("cli",), ("__main__",))


def _floor(module: str) -> int:
    parts = module.split(".")
    if len(parts) == 1:
        return len(FLOORS)      # the package's __init__ re-exports from every floor
    return next(k for k, names in enumerate(FLOORS) if parts[1] in names)


def test_every_module_has_a_floor():
    assert [m for m in MODULES if m != "compacta" and not any(m.split(".")[1] in f for f in FLOORS)] == []


def test_modules_import_only_from_their_floor_or_below():
    upward = sorted(f"{module} -> {target}" for module, targets in _graph().items() for target in targets
                    if _floor(target) > _floor(module))
    assert upward == []


def test_the_checks_see_the_package():
    assert {"compacta", "compacta.cli.dispatch", "compacta.compiled", "compacta.stats.laguerre"} <= set(MODULES)
    edges = _graph()
    assert "compacta.compiled" in edges["compacta.engines"]
    assert "compacta.stats" in edges["compacta.inspection.state"]   # through compacta.stats.coordination
    # The cycle finder finds a cycle where there is one.
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycles():
    assert _cycles(_graph()) == []


def test_no_module_imports_the_package_init():
    offenders = [f"{module} -> compacta" for module, targets in _graph().items()
                 if module != "compacta" and "compacta" in targets]
    assert offenders == []


def test_one_module_loads_the_compiled_engine():
    """compacta.compiled imports _compacta; the package's __init__ re-exports names of the module it loaded
    (compacta.StorakersPlastic, ...); no other module names _compacta in an import."""
    loaders = sorted({module for module, path in MODULES.items()
                      for _, target, _, text in _imports(module, path) if target.split(".")[0] == "_compacta"
                      and not (module == "compacta" and text.lstrip().startswith("from _compacta import"))})
    assert loaders == ["compacta.compiled"]


def test_imports_inside_functions_are_optional_or_say_why():
    unexplained = [f"{os.path.relpath(path, PACKAGE)}:{line}: {text.strip()}"
                   for module, path in MODULES.items()
                   for line, target, inside, text in _imports(module, path)
                   if inside and target.split(".")[0] not in OPTIONAL and "#" not in text]
    assert unexplained == []


@pytest.mark.parametrize("command", ["run", "compact", "resume", "deposit", "analyze", "export", "render", "view",
                                     "campaign"])
def test_every_subcommand_has_its_module(command):
    assert f"compacta.cli.{command}" in MODULES
