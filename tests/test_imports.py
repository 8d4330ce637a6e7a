"""The import graph of cubispec, read from the source (issue 24, item 7).

Data flows one way: a module imports its own folder and the folders before
it in :data:`ORDER`, never one after it, and no chain of imports leads back
to where it started. The graph is built from the syntax tree of every module,
not by importing them, so a cycle that Python happens to tolerate (a name
looked up late) is found as well.

Two graphs are checked: the imports that run when a module is imported (at
module top, in a class body or under a top-level ``if``/``try``), and all
imports, those inside functions included: a function-level import that closes
a cycle only hides it.
"""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: The source folders in the order data flows (README.md, "The folders").
ORDER = ("model", "tools", "hw", "sim", "analysis", "report", "cli")
#: Cycles through function-level imports that are known and not yet broken
#: (none: model/scene <-> model/widths was the last, issue 24). An entry whose
#: cycle is gone fails the test, so that the list stays true.
KNOWN_CYCLES = []


def module_files(root=ROOT):
    """``{module name: path}`` of every module in the source folders of ``root``."""
    found = {}
    for folder in ORDER:
        for path in sorted((root / folder).rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join(("cubispec",) + parts)] = path
    return found


def _local(node, parents):
    """Whether ``node`` runs only when a function it is in is called."""
    while node in parents:
        node = parents[node]
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            return True
    return False


def imports(name, path, known):
    """The cubispec modules that module ``name`` (source ``path``) imports: a
    list of ``(target, line, local)``, ``local`` true for an import inside a
    function. ``from pkg import sub`` names the module ``pkg.sub`` when it is
    one, else ``pkg``; ``known`` is the set of module names."""
    tree = ast.parse(path.read_text(), filename=str(path))
    parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{base}.{node.module}" if node.module else base
            else:
                base = node.module
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base for alias in node.names]
        else:
            continue
        for target in targets:
            while target not in known and "." in target:
                target = target.rpartition(".")[0]
            if target in known and target != name:
                found.append((target, node.lineno, _local(node, parents)))
    return found


def graph(root=ROOT, local=False):
    """``{module: {target: line}}``: the import-time imports of every module,
    and with ``local`` those inside functions too."""
    files = module_files(root)
    edges = {}
    for name, path in files.items():
        edges[name] = {}
        for target, line, is_local in imports(name, path, set(files)):
            if local or not is_local:
                edges[name].setdefault(target, line)
    return edges


def cycles(edges):
    """The strongly connected components of ``edges`` with more than one
    module, as sets, by Tarjan's algorithm."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(component)

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def folder(name):
    """The source folder of module ``name`` (``cubispec.tools.targets.ecp5`` -> ``tools``)."""
    return name.split(".")[1]


def upward(edges):
    """``(module, target, line)`` of every import of a folder after the importer's own in :data:`ORDER`."""
    return [(name, target, line) for name, targets in sorted(edges.items()) for target, line in targets.items()
            if ORDER.index(folder(target)) > ORDER.index(folder(name))]


def describe(component, edges):
    """One line per import inside ``component``: ``a -> b (line n)``."""
    return "\n".join(f"  {a} -> {b} (line {line})" for a in sorted(component)
                     for b, line in sorted(edges[a].items()) if b in component)


# -- the tree ----------------------------------------------------------------

def test_the_tree_has_modules_in_every_folder():
    # A wrong root or pattern would make every other test here pass on nothing.
    files = module_files()
    assert {folder(name) for name in files} == set(ORDER)
    assert "cubispec.tools.targets.ecp5" in files and "cubispec.cli.main" in files


def test_order_is_the_readmes():
    # README.md's table of folders, in the order data flows, is the rule this file checks.
    text = (ROOT / "README.md").read_text().split("## The folders", 1)[1].split("\n## ", 1)[0]
    listed = re.findall(r"^\| `(\w+)/` \|", text, flags=re.M)
    assert tuple(f for f in listed if (ROOT / f / "__init__.py").is_file()) == ORDER


def test_no_cycle_at_import_time():
    edges = graph()
    found = cycles(edges)
    assert not found, "import cycles:\n" + "\n\n".join(describe(c, edges) for c in found)


def test_no_cycle_through_function_level_imports():
    edges = graph(local=True)
    found = cycles(edges)
    unexpected = [c for c in found if c not in KNOWN_CYCLES]
    assert not unexpected, "import cycles:\n" + "\n\n".join(describe(c, edges) for c in unexpected)
    # A known cycle that is gone must leave the list, so that it cannot come back unnoticed.
    assert [c for c in KNOWN_CYCLES if c not in found] == [], "a cycle of KNOWN_CYCLES is gone: delete it there"


def test_no_import_goes_upward():
    bad = upward(graph(local=True))
    assert not bad, "imports against the data flow " + " -> ".join(ORDER) + ":\n" + "\n".join(
        f"  {a} imports {b} (line {line})" for a, b, line in bad)


# -- the checker itself, on a made-up tree -----------------------------------

def _tree(tmp_path, files):
    for folder_name in ORDER:
        (tmp_path / folder_name).mkdir(parents=True)
        (tmp_path / folder_name / "__init__.py").write_text("")
    for rel, text in files.items():
        (tmp_path / rel).parent.mkdir(exist_ok=True)
        (tmp_path / rel).write_text(text)
    return tmp_path


def test_checker_finds_an_import_time_cycle(tmp_path):
    root = _tree(tmp_path, {"hw/a.py": "from .b import f\n",
                            "hw/b.py": "import os\n\nfrom cubispec.hw import a\n"})
    assert cycles(graph(root)) == [{"cubispec.hw.a", "cubispec.hw.b"}]


def test_checker_finds_a_cycle_behind_a_function_level_import(tmp_path):
    root = _tree(tmp_path, {"model/a.py": "from . import b\n",
                            "model/b.py": "def f():\n    from cubispec.model.a import g\n    return g\n"})
    assert cycles(graph(root)) == []
    assert cycles(graph(root, local=True)) == [{"cubispec.model.a", "cubispec.model.b"}]


def test_checker_finds_a_longer_cycle_through_packages(tmp_path):
    root = _tree(tmp_path, {"model/sub/__init__.py": "from .c import C\n",
                            "model/sub/c.py": "from ..a import A\n",
                            "model/a.py": "from cubispec.model.sub import C\n"})
    assert cycles(graph(root)) == [{"cubispec.model.a", "cubispec.model.sub", "cubispec.model.sub.c"}]


@pytest.mark.parametrize("source, target", [("tools/t.py", "hw"), ("hw/h.py", "cli"), ("model/m.py", "tools")])
def test_checker_finds_an_upward_import(tmp_path, source, target):
    for local in (False, True):
        body = f"from cubispec.{target} import x\n"
        text = body if not local else "def f():\n    " + body
        root = _tree(tmp_path / str(local), {source: text})
        assert [(a, b) for a, b, _ in upward(graph(root, local=True))] == [
            ("cubispec." + source[:-3].replace("/", "."), f"cubispec.{target}")]


def test_checker_allows_own_folder_and_earlier_ones(tmp_path):
    root = _tree(tmp_path, {"report/r.py": "from cubispec.model import m\nfrom . import s\nimport cubispec.hw.h\n",
                            "report/s.py": "", "model/m.py": "", "hw/h.py": ""})
    edges = graph(root, local=True)
    assert edges["cubispec.report.r"] == {"cubispec.model.m": 1, "cubispec.report.s": 2, "cubispec.hw.h": 3}
    assert upward(edges) == [] and cycles(edges) == []
