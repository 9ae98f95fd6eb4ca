"""The layer order of the package, checked by walking every import in src/recopt.

Rules (README, Layout):

* ``recopt.core`` (the physics) imports nothing of recopt outside ``core``, and
  ``recopt.util`` (helpers of every layer) nothing outside ``util``;
* the models (everything but ``recopt.output``, ``recopt.cli`` and the runners
  ``recopt.batch`` and ``recopt.montecarlo``) import neither output nor the CLI, and nothing
  outside ``recopt.output`` imports matplotlib: printing, plotting and the command line sit
  on top of the models;
* nothing outside ``recopt.cli`` imports the CLI;
* no module imports another module's private (``_underscore``) names, even within one
  package (a name another module needs is shared, so public); the files of one package may
  share its private (``_underscore``) modules;
* heavy libraries (casadi, scipy.integrate, cvxpy, matplotlib, dask, jinja2) are imported
  inside the functions that need them, never at module level;
* no module loads another through ``importlib`` (an import the graph cannot see), except a
  package's lazy API (a PEP 562 ``__getattr__`` in its ``__init__.py``, or the one that
  ``recopt.util.lazy`` builds for it from its table of names and modules);
* no two modules import each other, directly or through others, not even inside functions
  (an import inside a function hides a cycle from Python, not from the reader): a name
  imported through a package is charged to the module that defines it, so a module may
  import a sibling's name from its own package.
"""

import ast
from functools import cache
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
HEAVY = ("casadi", "scipy.integrate", "cvxpy", "matplotlib", "dask", "jinja2")
TOP = ("recopt.output", "recopt.cli")
# runners of many models: they may write files and draw (recopt.output), never the CLI
ORCHESTRATION = ("recopt.batch", "recopt.montecarlo")
# the console entry point imports the CLI by design
ENTRY_POINTS = ("recopt.__main__",)


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _package(module: str, path: Path) -> str:
    return module if path.name == "__init__.py" else module.rpartition(".")[0]


@cache
def _imports(path: Path) -> tuple:
    """(imported module, imported name or None, line, at module level) of every import,
    and of every attribute read off an imported recopt module (``cl._name`` after
    ``from recopt.batch import columns as cl`` imports ``_name`` as surely as a from-import)."""
    tree = ast.parse(path.read_text(), str(path))
    module = _module_name(path)
    package = _package(module, path)
    top_level = set(map(id, tree.body))
    modules = {}  # local name -> the recopt module it is bound to
    found, attributes = [], []
    for node in ast.walk(tree):
        level = id(node) in top_level
        if isinstance(node, ast.Attribute):
            if isinstance(node.value, ast.Name):
                attributes.append(node)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.asname:
                    modules[alias.asname] = alias.name
                found.append((alias.name, None, node.lineno, level))
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[:len(anchor) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            for alias in node.names:
                if _is_module(f"{base}.{alias.name}"):
                    modules[alias.asname or alias.name] = f"{base}.{alias.name}"
                found.append((base, alias.name, node.lineno, level))
    found += [(modules[node.value.id], node.attr, node.lineno, False) for node in attributes
              if node.value.id in modules]
    return tuple(found)


def _is_module(dotted: str) -> bool:
    return _is_module_in(SRC, dotted)


@cache
def _is_module_in(src: Path, dotted: str) -> bool:
    here = Path(src, *dotted.split("."))
    return here.is_dir() or here.with_suffix(".py").is_file()


def _within(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


FILES = sorted((SRC / "recopt").rglob("*.py"))


def _violations(path: Path):
    module = _module_name(path)
    package = _package(module, path)
    text = path.read_text()
    if module in ENTRY_POINTS:
        return
    lazy_api = (path.name == "__init__.py" and "\ndef __getattr__(" in text
                or module == "recopt.util.lazy")
    if ("importlib.import_module" in text or "__import__(" in text) and not lazy_api:
        yield f"{module} loads a module through importlib"
    for target, name, line, top in _imports(path):
        where = f"{module}:{line}"
        full = f"{target}.{name}" if name else target
        if top and any(_within(full, h) or _within(target, h) for h in HEAVY):
            yield f"{where} imports {full} at module level"
        if not _within(target, "recopt"):
            if _within(target, "matplotlib") and not _within(module, "recopt.output"):
                yield f"{where} imports matplotlib outside recopt.output"
            continue
        if _within(module, "recopt.core") and not (_within(full, "recopt.core")
                                                   or _within(target, "recopt.core")):
            yield f"{where}: core imports {full}"
        if _within(module, "recopt.util") and not (_within(full, "recopt.util")
                                                   or _within(target, "recopt.util")):
            yield f"{where}: util imports {full}"
        if not any(_within(module, t) for t in TOP + ORCHESTRATION):
            for t in TOP:
                if _within(target, t) or _within(full, t):
                    yield f"{where}: a model imports {full}"
        if not _within(module, "recopt.cli") and (_within(target, "recopt.cli")
                                                   or full == "recopt.cli"):
            yield f"{where}: imports the CLI ({full})"
        owner, shared = _private_owner(full)
        if owner is not None and not (_within(package, owner) if shared else module == owner):
            yield f"{where}: imports the private {full}"


def _private_owner(dotted: str):
    """(owner, shared) of the private name or module that ``dotted`` names: a private
    module belongs to its package, whose files share it (shared True); a private name to
    its module alone (shared False). (None, False) if all of ``dotted`` is public."""
    parts = dotted.split(".")
    for i, part in enumerate(parts):
        if part.startswith("_") and not part.startswith("__"):
            return ".".join(parts[:i]), _is_module(".".join(parts[:i + 1]))
    return None, False


def _module_path(module: str) -> Path:
    here = Path(SRC, *module.split("."))
    return here / "__init__.py" if here.is_dir() else here.with_suffix(".py")


@cache
def _top_level_names(module: str):
    """(name -> (module, name) of a from-import at the top of ``module``, the lazy API
    table there: name -> module)."""
    path = _module_path(module)
    tree = ast.parse(path.read_text(), str(path))
    package = _package(module, path)
    imported, lazy = {}, {}
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            for alias in node.names:
                imported[alias.asname or alias.name] = (base, alias.name)
        elif isinstance(node, ast.Assign) and isinstance(node.value, ast.Dict):
            table = _lazy_table(node.value, package)
            lazy = table if table is not None else lazy
    return imported, lazy


def _lazy_table(node: ast.Dict, package: str):
    """name -> module of a package's lazy API table (a dict literal whose values all name
    modules, in full or within the package), or None for any other dict."""
    table = {}
    for key, value in zip(node.keys, node.values):
        if not (isinstance(key, ast.Constant) and isinstance(value, ast.Constant)
                and isinstance(value.value, str)):
            return None
        home = next((m for m in (value.value, f"{package}.{value.value}") if _is_module(m)),
                    None)
        if home is None:
            return None
        table[key.value] = home
    return table or None


def _home(module: str, name: str) -> str:
    """The module that defines ``name`` as ``module`` gives it: followed through the
    from-imports at its top (a package's re-exports) and its lazy API table."""
    if _is_module(f"{module}.{name}"):
        return f"{module}.{name}"
    imported, lazy = _top_level_names(module)
    if name in imported and _within(imported[name][0], "recopt"):
        return _home(*imported[name])
    if name in lazy:
        return _home(lazy[name], name)
    return module


def _import_graph(files):
    """module -> {module it imports: first line}, every import counted (at the top, in a
    function, an attribute read off an imported module), each name charged to its home."""
    graph = {}
    for path in files:
        module = _module_name(path)
        edges = graph.setdefault(module, {})
        for target, name, line, _ in _imports(path):
            if not _within(target, "recopt") or not _is_module(target):
                continue
            home = target if name is None else _home(target, name)
            if home != module:
                edges.setdefault(home, line)
    return graph


def _cycles(graph):
    """Every import cycle of ``graph``: one path ``[a, b, ..., a]`` per strongly connected
    set of modules (Tarjan's algorithm, written iteratively)."""
    index, low, on_stack, stack, sets = {}, {}, set(), [], []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph.get(root, ()))))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    members = set()
                    while True:
                        m = stack.pop()
                        on_stack.discard(m)
                        members.add(m)
                        if m == node:
                            break
                    if len(members) > 1:
                        sets.append(members)
            elif child not in index:
                index[child] = low[child] = len(index)
                stack.append(child)
                on_stack.add(child)
                work.append((child, iter(sorted(graph.get(child, ())))))
            elif child in on_stack:
                low[node] = min(low[node], index[child])
    return [_cycle_path(graph, members) for members in sets]


def _cycle_path(graph, members):
    """A shortest cycle through the first of ``members`` (breadth first), as a path."""
    start = min(members)
    paths = {start: [start]}
    queue = [start]
    while queue:
        node = queue.pop(0)
        for child in sorted(graph.get(node, ())):
            if child == start:
                return paths[node] + [start]
            if child in members and child not in paths:
                paths[child] = paths[node] + [child]
                queue.append(child)
    return sorted(members)


def _cycle_text(graph, path):
    return " -> ".join(f"{a} (line {graph[a][b]})" for a, b in zip(path, path[1:])) + \
        f" -> {path[-1]}"


@pytest.mark.slow
def test_no_two_modules_import_each_other():
    graph = _import_graph(FILES)
    cycles = [_cycle_text(graph, path) for path in _cycles(graph)]
    assert not cycles, "import cycles (move the shared piece to the lower layer, or pass " \
                       "a callable in):\n" + "\n".join(cycles)


# Known breaks of the order, each with what would fix it; the test fails when one is gone
# (remove it here) or a new one appears.
KNOWN: dict = {}


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(SRC)))
def test_module_keeps_the_layer_order(path):
    module = _module_name(path)
    found = {v.split(": ", 1)[-1] if ": " in v else v for v in _violations(path)}
    known = KNOWN.get(module, set())
    assert found == known, (f"{module}: new breaks of the layer order: {sorted(found - known)}; "
                            f"known breaks no longer found (remove from KNOWN): "
                            f"{sorted(known - found)}")


def test_checker_finds_each_kind_of_break(tmp_path):
    # the rules above only mean something if the checker sees a break of each kind
    pkg = tmp_path / "recopt"
    (pkg / "core").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "core" / "__init__.py").write_text("")
    (pkg / "core" / "phys.py").write_text(
        "import casadi\nfrom recopt.units import convert\n\n"
        "def f():\n    from recopt.procedure import _private\n    import matplotlib\n")
    (pkg / "model.py").write_text("def g():\n    from recopt.output import render\n"
                                  "    from recopt.cli.main import main\n")
    # a sibling's private name is flagged even within one package, a private module is not
    (pkg / "core" / "_shared.py").write_text("")
    (pkg / "core" / "sibling.py").write_text(
        "from recopt.core.phys import _helper\nfrom recopt.core import _shared\n\n"
        "def h():\n    from recopt.core import phys as ph\n    return ph._helper\n")
    globals()["SRC"], old = tmp_path, SRC  # the checker reads the tree from SRC
    try:
        phys = list(_violations(pkg / "core" / "phys.py"))
        model = list(_violations(pkg / "model.py"))
        sibling = list(_violations(pkg / "core" / "sibling.py"))
    finally:
        globals()["SRC"] = old
    assert sibling == [f"recopt.core.sibling:{line}: imports the private recopt.core.phys._helper"
                       for line in (1, 6)], sibling
    text = "\n".join(phys + model)
    for expected in ("imports casadi at module level", "core imports recopt.units.convert",
                     "imports the private recopt.procedure._private",
                     "imports matplotlib outside recopt.output",
                     "a model imports recopt.output.render", "imports the CLI"):
        assert expected in text, f"checker missed {expected!r}:\n{text}"


def test_checker_finds_a_cycle_inside_functions(tmp_path):
    # a cycle that Python never trips on (both imports run inside functions), one side
    # through its package's re-export and the other through a lazy API table
    pkg = tmp_path / "recopt"
    (pkg / "a").mkdir(parents=True)
    (pkg / "b").mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a" / "__init__.py").write_text("from recopt.a.one import f\n")
    (pkg / "a" / "one.py").write_text("def f():\n    from recopt import b\n    return b.g()\n")
    (pkg / "b" / "__init__.py").write_text('_API = {"g": "recopt.b.two"}\n')
    (pkg / "b" / "two.py").write_text("def g():\n    from recopt.a import f\n    return f\n")
    (pkg / "b" / "three.py").write_text("from recopt.b import g\n")  # no cycle: b.two is its home
    globals()["SRC"], old = tmp_path, SRC
    _top_level_names.cache_clear()
    try:
        graph = _import_graph(sorted(pkg.rglob("*.py")))
        cycles = _cycles(graph)
    finally:
        globals()["SRC"] = old
        _top_level_names.cache_clear()
    assert cycles == [["recopt.a.one", "recopt.b.two", "recopt.a.one"]], cycles
    assert _cycle_text(graph, cycles[0]) == ("recopt.a.one (line 3) -> recopt.b.two (line 2) "
                                             "-> recopt.a.one")
