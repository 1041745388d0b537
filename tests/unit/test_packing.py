"""What the FMUs pack imports only what is packed, and ``fmus/`` has no import circle.

Read from the source tree with :mod:`ast` (every ``import``, those inside functions
included), so a lazy import counts like one at the top of a module. The packed
set is the build's rule (``buildtools/fmu_build.py``): ``fmus/common/`` and each
FMU folder without its ``preprocessing/``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from railcosim.fmus.buildtools.fmu_build import FMUS_DIR, NOT_PACKED
from railcosim.fmus.buildtools.registry import FMUS
from railcosim.fmus.wheelrail.geometry_table import TableError, load_table

#: third-party libraries an FMU may import at run time (the host's Python has them)
RUN_TIME_LIBRARIES = {"numpy", "numba", "pythonfmu"}


def _module_name(path: Path) -> str:
    parts = ("railcosim", "fmus", *path.relative_to(FMUS_DIR).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _sources() -> dict[str, Path]:
    return {_module_name(p): p for p in FMUS_DIR.rglob("*.py") if "__pycache__" not in p.parts}


def _imports(name: str, path: Path) -> set[str]:
    """Every module ``name`` imports (absolute names; ``from . import x`` gives ``pkg.x``)."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([node.module] if node.module else []))
            found.add(base)
            found.update(f"{base}.{a.name}" for a in node.names)
    return found


def _absolute_railcosim_imports(path: Path) -> list[str]:
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.split(".")[0] == "railcosim"]
        elif isinstance(node, ast.ImportFrom) and not node.level:
            found += [node.module] if (node.module or "").split(".")[0] == "railcosim" else []
    return found


def _graph() -> dict[str, set[str]]:
    """Import edges between the modules of ``fmus/``."""
    sources = _sources()
    return {name: {m for m in _imports(name, path) if m in sources and m != name}
            for name, path in sources.items()}


def _packed(package: str) -> dict[str, Path]:
    roots = (FMUS_DIR / "common", FMUS_DIR / package)
    return {_module_name(p): p for r in roots for p in r.rglob("*.py")
            if "__pycache__" not in p.parts
            and not set(p.relative_to(r).parts) & set(NOT_PACKED)}


@pytest.mark.parametrize("package", sorted({s.package for s in FMUS}))
def test_packed_modules_import_only_packed_modules_and_run_time_libraries(package):
    packed = _packed(package)
    sources = _sources()
    wheelrail_pre = "railcosim.fmus.wheelrail.preprocessing"
    assert package != "wheelrail" or not [m for m in packed if m.startswith(wheelrail_pre)]
    for name, path in packed.items():
        assert not _absolute_railcosim_imports(path), \
            f"{path.name}: import packed modules relatively (inside the FMU they are not " \
            "railcosim.fmus.*)"
        for target in _imports(name, path):
            top = target.split(".")[0]
            if target in sources:
                assert target in packed, f"{path.name} imports {target}, which is not packed"
            elif top == "railcosim":
                assert target.rsplit(".", 1)[0] in packed, f"{path.name} imports {target}"
            else:
                # the standard library, or a library every host of the FMU has
                assert top in RUN_TIME_LIBRARIES or top in _stdlib(), \
                    f"{path.name} imports {target} (not available at run time)"


def _stdlib() -> frozenset[str]:
    import sys

    return frozenset(sys.stdlib_module_names) | {"__future__"}


def test_no_import_circle_in_fmus():
    """Formerly ``geometry_table.load_table`` imported the prebuild, which imported the
    geometry, which imported the table: the run time depended on the preprocessing."""
    graph = _graph()
    state: dict[str, int] = {}  # 1 on the current path, 2 done
    path: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycle = path[path.index(nxt):] + [nxt]
                raise AssertionError("import circle: " + " -> ".join(cycle))
            if nxt not in state:
                visit(nxt)
        path.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node)


def test_no_private_name_is_imported_across_modules_of_fmus():
    """A name with a leading underscore stays in its module: ``vehicle/kernels`` once
    imported ``affine._constant_part`` (now ``parameter_matrices``)."""
    found = []
    for path in _sources().values():
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom):
                found += [f"{path.relative_to(FMUS_DIR)}:{node.lineno} imports {a.name}"
                          for a in node.names
                          if a.name.startswith("_") and not a.name.startswith("__")]
    assert not found, "; ".join(found)


def test_the_graph_sees_lazy_imports():
    """The checks above would miss nothing a function imports: the preprocessing's own
    lazy matplotlib import is found."""
    sources = _sources()
    name = "railcosim.fmus.wheelrail.preprocessing.plots"
    assert "matplotlib.pyplot" in _imports(name, sources[name])
    assert "railcosim.fmus.wheelrail.preprocessing.geometry" in _graph()[name]


def test_a_missing_built_in_table_is_an_error_naming_it_not_a_preprocessor_run(tmp_path):
    with pytest.raises(TableError, match=r"profile_pair = 'heumann': its table .*heumann\.csv "
                       r"is missing .*set table_file .*railcosim contact-table --wheel heumann"):
        load_table("heumann", "", tmp_path)
