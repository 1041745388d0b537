"""The import structure of ``orchestrator/`` (docs/orchestrator.md, "Layout"), read with ``ast``.

Every ``import`` statement counts, also those inside functions (a lazy import
is still a dependency). The checks:

- no import circle between orchestrator modules (modules that reach each other
  through their imports);
- no private name (``_x``) of one railcosim module imported into, or read as an
  attribute of an imported module by, another;
- the layers: ``cosim/`` imports nothing of ``engines/``, ``study/``, ``report/``
  or ``cli/``; nothing but ``entry.py`` and ``cli/`` itself imports ``cli/``;

The graph builder is checked on a small package written for the purpose.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ORCHESTRATOR = ROOT / "orchestrator"
PACKAGE = "railcosim.orchestrator"


def modules_of(folder: Path, package: str) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` under ``folder``."""
    mods = {}
    for path in sorted(folder.rglob("*.py")):
        parts = list(path.relative_to(folder).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join([package, *parts])] = path
    return mods


def _absolute(module: str, path: Path, node: ast.ImportFrom) -> str:
    """The absolute module a ``from ... import`` names (relative levels resolved)."""
    if node.level == 0:
        return node.module or ""
    base = module.split(".")
    up = node.level - (1 if path.name == "__init__.py" else 0)
    base = base[: len(base) - up] if up else base
    return ".".join(base + ([node.module] if node.module else []))


def _type_only(tree: ast.AST) -> set[int]:
    """ids of the import nodes inside ``if TYPE_CHECKING:`` blocks (annotations only)."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) \
                and node.test.id == "TYPE_CHECKING":
            out.update(id(n) for n in ast.walk(node) if isinstance(n, ast.Import | ast.ImportFrom))
    return out


def imports_of(module: str, path: Path, known: set[str], type_only: bool = True
               ) -> Iterator[tuple[str, str | None, int]]:
    """(imported module, imported name or None, line) of every import in ``path``.

    ``from pkg import mod`` yields the submodule ``pkg.mod`` when it is one of ``known``.
    ``type_only=False`` leaves out the imports under ``if TYPE_CHECKING:``: they run
    for the type checker only, so they close no circle at import or run time.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skip = set() if type_only else _type_only(tree)
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, None, node.lineno
        elif isinstance(node, ast.ImportFrom):
            target = _absolute(module, path, node)
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                if sub in known:
                    yield sub, None, node.lineno
                else:
                    yield target, alias.name, node.lineno


def module_graph(mods: dict[str, Path]) -> dict[str, set[str]]:
    known = set(mods)
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for m, path in mods.items():
        for target, _name, _line in imports_of(m, path, known, type_only=False):
            if target in known and target != m:
                graph[m].add(target)
    return graph


def reachable(graph: dict[str, set[str]], start: str) -> set[str]:
    """Every module ``start`` imports, directly or through others."""
    seen: set[str] = set()
    todo = list(graph[start])
    while todo:
        m = todo.pop()
        if m not in seen:
            seen.add(m)
            todo.extend(graph[m])
    return seen


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The sets of modules that import each other, directly or through others
    (mutual reachability; not the master's Tarjan, an independent second way)."""
    reach = {m: reachable(graph, m) for m in graph}
    found: list[list[str]] = []
    for m in sorted(graph):
        if m in reach[m] and not any(m in c for c in found):
            found.append(sorted(x for x in reach[m] if m in reach[x]))
    return found


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def private_imports(mods: dict[str, Path]) -> list[str]:
    """``file:line: module imports _name from other`` for every private name taken
    from another railcosim module, by import or as an attribute of an imported module."""
    known = set(mods)
    problems = []
    for m, path in mods.items():
        rel = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
        for target, name, line in imports_of(m, path, known):
            if not target.startswith("railcosim") or target == m:
                continue
            if (name is not None and _private(name)) or _private(target.rsplit(".", 1)[-1]):
                problems.append(f"{rel}:{line}: {m} imports {name or target} from {target}")
        tree = ast.parse(path.read_text(encoding="utf-8"))
        bound: dict[str, str] = {}  # local name -> railcosim module it is bound to
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                target = _absolute(m, path, node)
                for alias in node.names:
                    sub = f"{target}.{alias.name}"
                    if sub in known:
                        bound[alias.asname or alias.name] = sub
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name.startswith("railcosim") and alias.asname:
                        bound[alias.asname] = alias.name
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in bound and _private(node.attr)
                    and bound[node.value.id] != m):
                problems.append(f"{rel}:{node.lineno}: {m} reads {node.value.id}.{node.attr} "
                                f"of {bound[node.value.id]}")
    return problems


LAYERS = {  # sub-package -> sub-packages it must not import
    "cosim": ("engines", "study", "report", "cli"),
}


def layer_violations(graph: dict[str, set[str]]) -> list[str]:
    bad = []
    for m, targets in graph.items():
        rel = m[len(PACKAGE) + 1:]
        top = rel.split(".")[0]
        for t in targets:
            t_top = t[len(PACKAGE) + 1:].split(".")[0]
            if t_top in LAYERS.get(top, ()):
                bad.append(f"{rel} imports {t[len(PACKAGE) + 1:]} ({top}/ is below {t_top}/)")
            if t_top == "cli" and top not in ("cli", "entry"):
                bad.append(f"{rel} imports {t[len(PACKAGE) + 1:]} (only entry.py uses cli/)")
    return bad


# ---------------------------------------------------------------------- the checks
@pytest.fixture(scope="module")
def mods() -> dict[str, Path]:
    return modules_of(ORCHESTRATOR, PACKAGE)


def test_every_subpackage_is_a_package_and_installed(mods):
    import tomllib

    packages = {m for m, p in mods.items() if p.name == "__init__.py"}
    folders = {PACKAGE + "".join("." + part for part in d.relative_to(ORCHESTRATOR).parts)
               for d in [ORCHESTRATOR, *ORCHESTRATOR.rglob("*")]
               if d.is_dir() and any(d.glob("*.py"))}
    assert folders == packages  # no folder of modules without __init__.py
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
                 ["packages"])
    assert packages <= listed, sorted(packages - listed)


def test_no_import_circle_inside_orchestrator(mods):
    assert circles(module_graph(mods)) == []


def test_no_private_name_is_imported_across_modules(mods):
    assert private_imports(mods) == []


def test_the_engine_imports_no_layer_above_it_and_only_entry_uses_the_cli(mods):
    assert layer_violations(module_graph(mods)) == []


# ---------------------------------------------------------------------- the checker
def test_the_checks_find_a_circle_a_private_import_and_a_layer_breach(tmp_path):
    pkg = tmp_path / "orch"
    for folder in (pkg, pkg / "cosim", pkg / "cli"):
        folder.mkdir()
        (folder / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from . import b\n")
    (pkg / "b.py").write_text("def f():\n    from .c import g  # lazy: still an edge\n")
    (pkg / "c.py").write_text("from .a import x\nfrom .cosim.m import _hidden\n")
    (pkg / "cosim" / "m.py").write_text("from ..cli import run\n_hidden = 1\n")
    (pkg / "cosim" / "n.py").write_text("from . import m\nm._hidden\n")
    (pkg / "cli" / "run.py").write_text("from ..cosim import m\n")
    mods = modules_of(pkg, PACKAGE)
    graph = module_graph(mods)
    assert sorted(circles(graph)) == [[f"{PACKAGE}.{x}" for x in ("a", "b", "c")],
                                      [f"{PACKAGE}.cli.run", f"{PACKAGE}.cosim.m"]]
    problems = private_imports(mods)
    assert len(problems) == 2
    assert "imports _hidden from railcosim.orchestrator.cosim.m" in problems[0]
    assert "reads m._hidden" in problems[1]
    assert layer_violations(graph) == ["cosim.m imports cli.run (cosim/ is below cli/)",
                                       "cosim.m imports cli.run (only entry.py uses cli/)"]
