"""The import graph of the four packages: no cycle between modules, and every import along
``hub`` <- ``model_zoo`` <- ``eval`` <- ``api`` (DESIGN.md). Read with ``ast`` (imports inside functions
count too), so it needs no third-party tool and no import of the code."""

from __future__ import annotations

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
LAYERS = {"hub": 0, "model_zoo": 1, "eval": 2, "api": 3}


def _modules() -> dict[str, Path]:
    """Dotted module name -> file, for every module of the four packages."""
    out = {}
    for package in LAYERS:
        for path in (REPO / package).rglob("*.py"):
            name = ".".join(path.relative_to(REPO).with_suffix("").parts).removesuffix(".__init__")
            out[name] = path
    return out


def _imported(tree: ast.AST, module: str) -> set[str]:
    """Dotted names a module imports (absolute, and relative ones resolved against ``module``)."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = module.split(".")[: -node.level] if node.level else []
                base = ".".join([*parent, base] if base else parent)
            names.add(base)
            names.update(f"{base}.{alias.name}" for alias in node.names)
    return names


def import_graph() -> dict[str, set[str]]:
    """Module -> the modules of the four packages it imports (a name resolved to the longest module it names)."""
    modules = _modules()
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for module, path in modules.items():
        for name in _imported(ast.parse(path.read_text(), str(path)), module):
            while name and name not in modules:
                name = name.rpartition(".")[0]
            if name and name != module and not module.startswith(name + "."):
                graph[module].add(name)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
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
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_graph_is_read():
    graph = import_graph()
    assert "api.main" in graph and "hub.store" in graph["api.main"]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycle_between_modules():
    found = cycles(import_graph())
    assert not found, "import cycles: " + "; ".join(" <-> ".join(c) for c in found)


def test_imports_follow_hub_model_zoo_eval_api():
    wrong = [
        f"{m} imports {t}"
        for m, ts in import_graph().items()
        for t in ts
        if LAYERS[t.split(".")[0]] > LAYERS[m.split(".")[0]]
    ]
    assert not wrong, "against the direction hub <- model_zoo <- eval <- api: " + "; ".join(sorted(wrong))


def test_no_method_is_wired_by_name_into_api_or_generic_eval():
    """A new method is its own folder plus a registration: the service, the CLI and eval's generic modules reach the
    methods only through ``model_zoo.registry`` (the suites of ``eval/suites/`` are a method's own)."""
    wired = [
        f"{m} imports {t}"
        for m, ts in import_graph().items()
        for t in ts
        if t.startswith("model_zoo.")
        and t != "model_zoo.registry"
        and (m.startswith("api") or (m.startswith("eval") and not m.startswith("eval.suites")))
    ]
    assert not wired, "; ".join(sorted(wired))


def _code_strings_and_names(tree: ast.AST) -> list[tuple[int, str]]:
    """(line, text) of every string constant that is not a docstring, and every name, of a module's code."""
    docstrings = {
        id(node.body[0].value)
        for node in ast.walk(tree)
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
        and ast.get_docstring(node, clean=False) is not None
    }
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
            out.append((node.lineno, node.value))
        elif isinstance(node, ast.Name):
            out.append((node.lineno, node.id))
        elif isinstance(node, ast.Attribute):
            out.append((node.lineno, node.attr))
    return out


def test_api_code_names_no_method():
    """The service and the CLI know the methods only through the registry: no method's name, repo or route in their
    code (docstrings and comments may explain; the MANN *dog* is a dataset's skeleton, not the MANN method)."""
    import re

    method = re.compile(r"dogcode|dog code|\bmann\b(?! dog)|mann[-_](?!dog)|lifting|stgnet|videopose|icub-walk", re.I)
    found = [
        f"{path.relative_to(REPO)}:{line}: {text[:80]!r}"
        for name, path in _modules().items()
        if name.startswith("api")
        for line, text in _code_strings_and_names(ast.parse(path.read_text()))
        if method.search(text)
    ]
    assert not found, "; ".join(found)


def test_ray_is_imported_only_when_asked_for():
    """Ray is an optional extra: the CLI (every command registered) and the service load without importing it."""
    import subprocess
    import sys

    code = "import sys, api.cli.main, api.main; api.cli.main.build_parser(); print('ray' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    assert out.stdout.strip() == "False"
