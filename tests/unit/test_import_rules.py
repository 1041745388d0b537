"""The import rules of ``orchestrator/``, ``analysis/`` and ``fmus/`` (docs/architecture.md,
"Dependencies"), read with ``ast``.

Every ``import`` statement counts, also those inside functions (a lazy import
is still a dependency) and those under ``if TYPE_CHECKING:`` (except for the
circles: an annotation-only import runs for the type checker alone). The rules:

- floors: a module imports only modules of its own package or of a lower floor
  (:data:`FLOORS`), besides the sideways edges of :data:`SIDEWAYS`; nothing but
  ``entry.py`` and ``cli/`` itself imports ``cli/``;
- ``analysis/`` imports ``fmus/`` and itself, never ``orchestrator/``; of the
  orchestrator only the floors from ``engines/`` up import it;
- ``fmus/`` imports neither ``orchestrator/`` nor ``analysis/``; its FMU folders
  import ``common/`` and themselves only (:data:`FMUS_MAY_IMPORT`);
- the orchestrator imports of ``fmus/`` only the contract (:data:`CONTRACT`,
  :data:`CONTRACT_NAMES`);
- no import circle between modules, nor between packages;
- no private name (``_x``) of one railcosim module imported into, or read as an
  attribute of an imported module by, another.

The checker is proven on a small tree written to break each rule once.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ORCHESTRATOR = ROOT / "orchestrator"
PACKAGE = "railcosim.orchestrator"
#: the three top-level packages: folder -> dotted name
TOPS = {"orchestrator": "railcosim.orchestrator", "analysis": "railcosim.analysis",
        "fmus": "railcosim.fmus"}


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


@cache
def _nodes(path: Path) -> tuple[list[ast.AST], frozenset[int]]:
    """The import and attribute nodes of ``path`` in one walk of its tree (cached), and
    the ids of the imports inside ``if TYPE_CHECKING:`` blocks (annotations only)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    found: list[ast.AST] = []
    type_only: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import | ast.ImportFrom | ast.Attribute):
            found.append(node)
        elif isinstance(node, ast.If) and isinstance(node.test, ast.Name) \
                and node.test.id == "TYPE_CHECKING":
            type_only.update(id(n) for n in ast.walk(node)
                             if isinstance(n, ast.Import | ast.ImportFrom))
    return found, frozenset(type_only)


def imports_of(module: str, path: Path, known: set[str], type_only: bool = True
               ) -> Iterator[tuple[str, str | None, int]]:
    """(imported module, imported name or None, line) of every import in ``path``.

    ``from pkg import mod`` yields the submodule ``pkg.mod`` when it is one of ``known``.
    ``type_only=False`` leaves out the imports under ``if TYPE_CHECKING:``: they run
    for the type checker only, so they close no circle at import or run time.
    """
    nodes, annotations = _nodes(path)
    skip = frozenset() if type_only else annotations
    for node in nodes:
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
        nodes, _ = _nodes(path)
        bound: dict[str, str] = {}  # local name -> railcosim module it is bound to
        for node in nodes:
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
        for node in nodes:
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in bound and _private(node.attr)
                    and bound[node.value.id] != m):
                problems.append(f"{rel}:{node.lineno}: {m} reads {node.value.id}.{node.attr} "
                                f"of {bound[node.value.id]}")
    return problems



# ---------------------------------------------------------------------- the rules
#: the orchestrator's floors: a module imports its own package or a lower floor only
FLOORS = {"entry": 7, "cli": 6, "study": 5, "exchange": 5, "engines": 4, "report": 3,
          "cosim": 2, "errors": 1, "interrupt": 1, "": 0}
#: imports between packages of one floor (never both ways)
SIDEWAYS = {("exchange", "study")}  # the exchange formats read scenarios, build systems
#: the lowest floor of the orchestrator that may import railcosim.analysis
ANALYSIS_FLOOR = FLOORS["engines"]
#: fmus/ sub-package -> the fmus/ sub-packages it may import (besides itself)
FMUS_MAY_IMPORT = {"": set(), "common": set(), "runtime": set(), "track": {"common"},
                   "vehicle": {"common"}, "wheelrail": {"common"},
                   "buildtools": {"common", "runtime", "track", "vehicle", "wheelrail"}}
#: the fmus/ modules the orchestrator may import: the FMUs' contract
#: (docs/architecture.md, "Dependencies"); a prefix ending in "." takes a whole package
CONTRACT = (
    "railcosim.fmus.common.parameters", "railcosim.fmus.common.variables",
    "railcosim.fmus.common.units", "railcosim.fmus.common.operating_point",
    "railcosim.fmus.common.profiles", "railcosim.fmus.common.stations",
    "railcosim.fmus.track.parameters", "railcosim.fmus.track.interface",
    "railcosim.fmus.track.irregular_interface",
    "railcosim.fmus.vehicle.parameters", "railcosim.fmus.vehicle.interface",
    "railcosim.fmus.vehicle.parameter_set",
    "railcosim.fmus.wheelrail.parameters", "railcosim.fmus.wheelrail.interface",
    "railcosim.fmus.buildtools.",  # the build, validation and interface-document tooling
    "railcosim.fmus.wheelrail.preprocessing.",  # the contact-table build (build tooling)
)
#: modules of which only some names are contract: module -> those names
CONTRACT_NAMES = {
    # the Track's parameter reader (what its configure calls) and the scenario's curve
    "railcosim.fmus.track.geometry": {"layout_from_values", "TrackParameterError",
                                      "radius_from_degrees", "balance_speed"},
    # the contact-table file: where its metadata lies, the error of a bad file
    "railcosim.fmus.wheelrail.geometry_table": {"meta_path", "TableError"},
}
#: package edges that go up a floor on purpose, each with the reason (docs/architecture.md,
#: "Dependencies"); a test fails once an edge is gone, so the list stays true
KNOWN_BREACHES = {
    # libcosim reads a system only as an SSP package: its engine writes one (exchange.ssp)
    ("orchestrator.engines", "orchestrator.exchange"): "libcosim takes an SSP",
}


def room(module: str) -> str:
    """``top.sub`` of a module (``orchestrator.cosim``, ``fmus.vehicle``, ``analysis``)."""
    parts = module.split(".")[1:]
    if parts[0] == "analysis":
        return "analysis"
    return f"{parts[0]}.{parts[1] if len(parts) > 1 else ''}"


def _contract(target: str, name: str | None) -> bool:
    if any(target == c or (c.endswith(".") and target.startswith(c)) for c in CONTRACT):
        return True
    return name is not None and name in CONTRACT_NAMES.get(target, ())


def edge_breach(src: str, target: str, name: str | None) -> str | None:
    """Why the import of ``target`` (``name`` of it) by ``src`` breaks a rule, or None."""
    a, b = room(src), room(target)
    top_a, sub_a = a.partition(".")[::2]
    top_b, sub_b = b.partition(".")[::2]
    if a == b:
        return None
    if top_a == "fmus":
        if top_b != "fmus":
            return f"fmus/ imports {top_b}/"
        if sub_b and sub_b not in FMUS_MAY_IMPORT.get(sub_a, set()):
            return f"fmus/{sub_a}/ imports fmus/{sub_b}/"
        return None
    if top_a == "analysis":
        return "analysis/ imports orchestrator/" if top_b == "orchestrator" else None
    # the orchestrator
    if top_b == "fmus":
        return None if _contract(target, name) else "the orchestrator imports a model module"
    if top_b == "analysis":
        return (None if FLOORS[sub_a] >= ANALYSIS_FLOOR
                else f"{sub_a}/ is below the floor that may use analysis/")
    if sub_b == "cli" and sub_a not in ("cli", "entry"):
        return "only entry.py uses cli/"
    if FLOORS[sub_b] < FLOORS[sub_a] or (sub_a, sub_b) in SIDEWAYS:
        return None
    return f"{sub_a}/ is not above {sub_b}/"


def rule_breaches(mods: dict[str, Path]) -> list[str]:
    """``src imports target (why)`` for every import that breaks a rule (:func:`edge_breach`),
    those of :data:`KNOWN_BREACHES` left out."""
    known = set(mods)
    bad = []
    for m, path in mods.items():
        for target, name, line in imports_of(m, path, known):
            if not target.startswith("railcosim.") or target == "railcosim":
                continue
            why = edge_breach(m, target, name)
            if why and (room(m), room(target)) not in KNOWN_BREACHES:
                what = target + (f".{name}" if name else "")
                bad.append(f"{m}:{line} imports {what} ({why})")
    return bad


def package_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """The module graph folded onto rooms (:func:`room`), self-edges left out."""
    out: dict[str, set[str]] = {}
    for m, targets in graph.items():
        out.setdefault(room(m), set()).update(room(t) for t in targets if room(t) != room(m))
    for targets in list(out.values()):
        for t in targets:
            out.setdefault(t, set())
    return out


# ---------------------------------------------------------------------- the checks
def all_modules(base: Path = ROOT) -> dict[str, Path]:
    mods: dict[str, Path] = {}
    for folder, package in TOPS.items():
        mods.update(modules_of(base / folder, package))
    return mods


@pytest.fixture(scope="module")
def mods() -> dict[str, Path]:
    return all_modules()


def test_every_subpackage_is_a_package_and_installed(mods):
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
                 ["packages"])
    for folder, package in TOPS.items():
        top = ROOT / folder
        packages = {m for m, p in mods.items() if p.name == "__init__.py"
                    and m.startswith(package)}
        folders = {package + "".join("." + part for part in d.relative_to(top).parts)
                   for d in [top, *top.rglob("*")]
                   if d.is_dir() and any(d.glob("*.py")) and "__pycache__" not in d.parts}
        assert folders == packages  # no folder of modules without __init__.py
        assert packages <= listed, sorted(packages - listed)


def test_no_import_circle_between_modules(mods):
    assert circles(module_graph(mods)) == []


def test_no_import_circle_between_packages(mods):
    graph = package_graph(module_graph(mods))
    for a, b in KNOWN_BREACHES:
        graph[a].discard(b)
    assert circles(graph) == []


def test_no_private_name_is_imported_across_modules(mods):
    assert private_imports(mods) == []


def test_every_import_keeps_the_floors_and_the_contract(mods):
    assert rule_breaches(mods) == []


def test_the_known_breaches_are_real_package_edges(mods):
    """An entry of KNOWN_BREACHES that no import makes any more is to be removed."""
    graph = package_graph(module_graph(mods))
    assert [e for e in KNOWN_BREACHES if e[1] not in graph.get(e[0], ())] == []


# ---------------------------------------------------------------------- the checker
def _write(base: Path, files: dict[str, str]) -> None:
    for rel, text in files.items():
        path = base / rel
        for folder in [path.parent, *path.parent.parents]:
            if folder == base:
                break
            folder.mkdir(parents=True, exist_ok=True)
            (folder / "__init__.py").touch()
        path.write_text(text)


def test_the_checks_find_every_kind_of_breach(tmp_path):
    _write(tmp_path, {
        # a circle of three orchestrator modules, one edge a lazy import
        "orchestrator/study/a.py": "from . import b\n",
        "orchestrator/study/b.py": "def f():\n    from .c import g  # lazy: still an edge\n",
        "orchestrator/study/c.py": "from .a import x\n",
        # a floor breach that also makes a package circle, and a use of cli/
        "orchestrator/cosim/m.py": "from ..study import a\nfrom ..cli import run\n",
        "orchestrator/cli/run.py": "from ..cosim import m\n",
        # an import of a model module, of a non-contract name, of analysis/ too low
        "orchestrator/report/r.py": ("from railcosim.fmus.vehicle import eom\n"
                                     "from railcosim.fmus.track.geometry import curvature\n"
                                     "from railcosim.fmus.track.geometry import balance_speed\n"
                                     "from railcosim.fmus.common.units import FT\n"
                                     "from railcosim.analysis import solver\n"),
        "orchestrator/engines/e.py": "from railcosim.analysis import solver\n",
        # analysis/ importing the orchestrator
        "analysis/solver.py": ("from railcosim.fmus.vehicle.eom import f\n"
                               "from railcosim.orchestrator.errors import E\n"),
        # fmus/: a private name, one FMU folder importing another, fmus/ -> analysis/
        "fmus/vehicle/eom.py": "from .affine import _hidden\n",
        "fmus/vehicle/affine.py": "_hidden = 1\n",
        "fmus/vehicle/kernels.py": "from . import affine\naffine._hidden\n",
        "fmus/track/geometry.py": ("from ..wheelrail import rails\n"
                                   "from railcosim.analysis.solver import f\n"),
        "fmus/wheelrail/rails.py": "from ..common import units\n",
        "fmus/common/units.py": "FT = 0.3048\n",
        "orchestrator/errors.py": "class E(Exception):\n    pass\n",
    })
    mods = all_modules(tmp_path)
    graph = module_graph(mods)
    o, f = "railcosim.orchestrator", "railcosim.fmus"
    assert sorted(circles(graph)) == [[f"{o}.cli.run", f"{o}.cosim.m"],
                                      [f"{o}.study.{x}" for x in ("a", "b", "c")]]
    assert ["orchestrator.cli", "orchestrator.cosim"] in circles(package_graph(graph))
    problems = private_imports(mods)
    assert len(problems) == 2
    assert "imports _hidden from railcosim.fmus.vehicle.affine" in problems[0]
    assert "reads affine._hidden" in problems[1]
    breaches = sorted(rule_breaches(mods))
    assert breaches == sorted([
        f"{o}.cosim.m:1 imports {o}.study.a (cosim/ is not above study/)",
        f"{o}.cosim.m:2 imports {o}.cli.run (only entry.py uses cli/)",
        f"{o}.report.r:1 imports {f}.vehicle.eom (the orchestrator imports a model module)",
        f"{o}.report.r:2 imports {f}.track.geometry.curvature (the orchestrator imports a "
        "model module)",
        f"{o}.report.r:5 imports railcosim.analysis.solver (report/ is below the floor "
        "that may use analysis/)",
        "railcosim.analysis.solver:2 imports railcosim.orchestrator.errors.E (analysis/ "
        "imports orchestrator/)",
        f"{f}.track.geometry:1 imports {f}.wheelrail.rails (fmus/track/ imports "
        "fmus/wheelrail/)",
        f"{f}.track.geometry:2 imports railcosim.analysis.solver.f (fmus/ imports analysis/)",
    ])
