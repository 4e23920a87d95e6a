"""The package's import graph: no cycle between its files, no cycle between its layers, and the
physics never imports the command line.

The graph is read from the source with :mod:`ast`, not from what a run happens to import:
every ``import``/``from ... import`` anywhere in a file counts, at module level, inside
functions and methods (a deferred import only hides a cycle from the interpreter, it does
not remove the dependence), in ``try``/``except`` and in ``if TYPE_CHECKING`` blocks (an
annotation naming a class of another module is a dependence on that module as well; none
of the package's files needs one that would run up a layer).

A registry entry counts as an import too: a string constant that is exactly the name of
one of the package's modules, or ``"module:function"`` (``mjroll.run.MODELS``, the tyre
models' and the subcommands' tables), is what ``importlib.import_module`` loads, so the
vehicle models the run registers that way may not import the run back.

Resolution, file to file: ``import mjroll.a.b`` and ``from mjroll.a import b`` name the file
of ``mjroll.a.b`` when it is a module or package of ours, else (``b`` a name defined in
``mjroll.a``) the file of ``mjroll.a``; relative imports are resolved against the importing
file's package. The parents' ``__init__`` files an import runs on the way (``mjroll``,
``mjroll.a``) are not counted: a package's ``__init__`` is its facade, re-exporting its
parts, and a part that imports a sibling does not go through it. Importing a name from the
facade (``from mjroll.tyre import get_model``) does count as an edge to the facade.

Layers: each sub-package (``mjroll.tyre``, ``mjroll.road``, ``mjroll.multibody``,
``mjroll.cli``, ...) is one node and each top-level module another; an import between two
layers is an arrow between their nodes, and that graph must have no cycle either, so a
layer never reaches into one that uses it (the tyre, which every vehicle model uses, does
not read a tyre property from the multibody layer, even when no file-level cycle closes).
"""

from __future__ import annotations

import ast
from pathlib import Path

import mjroll

PKG = "mjroll"
ROOT = Path(mjroll.__file__).resolve().parent


def _module_files(root: Path = ROOT, pkg: str = PKG) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` file of the package."""
    out = {}
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).with_suffix("")
        parts = [pkg, *rel.parts]
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _resolve_from(module: str, is_package: bool, node: ast.ImportFrom) -> str | None:
    """The absolute module a ``from X import ...`` names (None: outside the package)."""
    if node.level == 0:
        return node.module
    base = module.split(".") if is_package else module.split(".")[:-1]
    if node.level > 1:
        base = base[:-(node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def import_graph(root: Path = ROOT, pkg: str = PKG) -> dict[str, dict[str, list[tuple]]]:
    """``{importer: {imported: [(line, source text), ...]}}`` between the package's files."""
    files = _module_files(root, pkg)
    graph: dict[str, dict[str, list[tuple]]] = {m: {} for m in files}

    def add(src: str, dst: str, node: ast.AST, text: str) -> None:
        if dst != src:
            graph[src].setdefault(dst, []).append((node.lineno, text))

    for module, path in files.items():
        source = path.read_text(encoding="utf-8")
        tree = ast.parse(source, filename=str(path))
        is_package = path.name == "__init__.py"
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    name = alias.name
                    # the longest prefix that is one of our files
                    while name and name not in files:
                        name = name.rpartition(".")[0]
                    if name:
                        add(module, name, node, ast.get_source_segment(source, node))
            elif (isinstance(node, ast.Constant) and isinstance(node.value, str)
                  and node.value.partition(":")[0] in files
                  and (":" in node.value or node.value != pkg)):
                # a registry's "module:function" (or "module"), imported by importlib; the
                # bare package name is also the distribution's and the cache folder's name
                add(module, node.value.partition(":")[0], node, repr(node.value))
            elif isinstance(node, ast.ImportFrom):
                base = _resolve_from(module, is_package, node)
                if base is None or not (base == pkg or base.startswith(pkg + ".")):
                    continue
                text = ast.get_source_segment(source, node)
                for alias in node.names:
                    sub = f"{base}.{alias.name}"
                    if sub in files:
                        add(module, sub, node, text)
                    elif base in files:
                        add(module, base, node, text)
                    else:
                        raise AssertionError(f"{path}:{node.lineno}: {text!r} names no module "
                                             "of the package")
    return graph


def strongly_connected(graph: dict[str, dict]) -> list[list[str]]:
    """The graph's strongly connected components of more than one node (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:   # the package has ~100 files: recursion depth is no issue
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def shortest_cycle(graph: dict[str, dict], component: list[str]) -> list[str]:
    """A shortest cycle through the component's first node, staying inside it (BFS)."""
    inside = set(component)
    start = component[0]
    parent = {start: None}
    queue = [start]
    while queue:
        nxt = []
        for v in queue:
            for w in sorted(graph[v]):
                if w == start:
                    path = [v]
                    while parent[path[-1]] is not None:
                        path.append(parent[path[-1]])
                    return [*reversed(path), start]
                if w in inside and w not in parent:
                    parent[w] = v
                    nxt.append(w)
        queue = nxt
    raise AssertionError("not a cycle")   # pragma: no cover


def describe_cycles(graph: dict[str, dict[str, list[tuple]]], label: str = "files") -> str:
    """Every cycle of the graph, one block each: the files in the knot, one shortest loop
    through it and then every other arrow inside it, each with the import and its line."""
    blocks = []
    for comp in strongly_connected(graph):
        loop = shortest_cycle(graph, comp)
        lines = [f"cycle between {len(comp)} {label}: {', '.join(comp)}", "  e.g."]
        for a, b in zip(loop, loop[1:]):
            line, text = graph[a][b][0]
            text = " ".join(text.split())
            lines.append(f"    {a} -> {b}    (line {line}: {text})")
        rest = [(a, b) for a in comp for b in sorted(graph[a])
                if b in comp and (a, b) not in zip(loop, loop[1:])]
        if rest:
            lines.append("  and the other imports inside it:")
            for a, b in rest:
                line, text = graph[a][b][0]
                lines.append(f"    {a} -> {b}    (line {line}: {' '.join(text.split())})")
        blocks.append("\n".join(lines))
    return "\n".join(blocks)


def layer_of(module: str) -> str:
    """``mjroll.tyre.ebm`` -> ``mjroll.tyre``; a top-level module is its own layer."""
    parts = module.split(".")
    return ".".join(parts[:2])


def layer_graph(graph: dict[str, dict[str, list[tuple]]]) -> dict[str, dict[str, list[tuple]]]:
    """The file graph collapsed to layers, each arrow with the file-level imports behind it."""
    out: dict[str, dict[str, list[tuple]]] = {}
    for a, targets in graph.items():
        la = layer_of(a)
        out.setdefault(la, {})
        for b, sites in targets.items():
            lb = layer_of(b)
            if lb != la and la != PKG and lb != PKG:   # the root facade re-exports only
                for line, text in sites:
                    out[la].setdefault(lb, []).append((line, f"{a}: {text}"))
    return out


GRAPH = import_graph()


def test_the_graph_reads_every_import():
    # independent checks of the reader on imports written in each of its forms
    assert "mjroll.tyre.base" in GRAPH["mjroll.tyre.ebm"]      # from a module, a name
    assert "mjroll.cli.common" in GRAPH["mjroll.cli.run_cmd"]   # from a package, a module
    assert "mjroll.cli" in GRAPH["mjroll.__main__"]             # the entry point
    assert set(GRAPH) >= {"mjroll", "mjroll.tyre", "mjroll.tyre.thermal", "mjroll.run"}
    # the package's imports of itself, found independently by a plain text search (a line
    # whose first word is import or from, naming mjroll or a relative module): each is an
    # arrow of the graph, at its line, and the graph has no other import
    import re

    pattern = re.compile(r"^[ \t]*(from[ \t]+(mjroll|\.)|import[ \t]+mjroll)", re.M)
    for module, path in _module_files().items():
        text = path.read_text(encoding="utf-8")
        by_text = {text.count("\n", 0, m.start()) + 1 for m in pattern.finditer(text)}
        by_graph = {line for sites in GRAPH[module].values() for line, code in sites
                    if code.startswith(("import", "from"))}
        assert by_graph == by_text, module


def test_resolution_of_relative_and_submodule_imports(tmp_path):
    pkg = tmp_path / "p"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "top.py").write_text("def f():\n    from .sub import leaf\n")
    (pkg / "sub" / "__init__.py").write_text("from .leaf import X\n")
    (pkg / "sub" / "leaf.py").write_text("from typing import TYPE_CHECKING\n"
                                         "X = 1\nif TYPE_CHECKING:\n    from ..top import f\n")
    (pkg / "sub" / "other.py").write_text("import p.sub.leaf as L\nfrom p.sub import X\n"
                                          "REGISTRY = {'a': 'p.top:f', 'b': 'p.top is not'}\n")
    g = import_graph(pkg, "p")
    assert set(g["p.top"]) == {"p.sub.leaf"}          # relative, in a function, a submodule
    assert set(g["p.sub"]) == {"p.sub.leaf"}          # relative from a package's __init__
    assert set(g["p.sub.leaf"]) == {"p.top"}          # two levels up, under TYPE_CHECKING
    assert set(g["p.sub.other"]) == {"p.sub.leaf", "p.sub", "p.top"}   # a name from the
    # facade, and a registry's "module:function" (not any text that starts with a name)
    assert strongly_connected(g) == [["p.sub.leaf", "p.top"]]
    text = describe_cycles(g)
    assert "p.sub.leaf -> p.top    (line 4: from ..top import f)" in text
    assert "p.top -> p.sub.leaf    (line 2: from .sub import leaf)" in text


def test_no_import_cycle_between_files():
    cycles = describe_cycles(GRAPH)
    assert not cycles, "import cycles in the package:\n" + cycles


def test_no_import_cycle_between_layers():
    cycles = describe_cycles(layer_graph(GRAPH), label="layers")
    assert not cycles, "a layer imports one that uses it:\n" + cycles


def test_the_physics_never_imports_the_command_line():
    offenders = [f"{a} (line {sites[0][0]}: {sites[0][1]})"
                 for a, targets in GRAPH.items()
                 if layer_of(a) != "mjroll.cli" and a != "mjroll.__main__"
                 for b, sites in targets.items() if layer_of(b) == "mjroll.cli"]
    assert not offenders, "modules outside mjroll.cli import it: " + "; ".join(offenders)
