"""The package's import graph: no circle, and no module importing the package root.

Every ``import`` in ``python/hexfeat`` counts, also those inside functions (lazy) and
under ``if TYPE_CHECKING:``.
"""

from __future__ import annotations

import ast
import importlib.util
import os
from pathlib import Path


def _package_dir() -> Path:
    """The sources to check: ``$HEXFEAT_REPO/python/hexfeat`` when that is set, else the
    repository's ``python/hexfeat`` beside ``tests/``, else (a copy of ``tests/`` run
    against an installed wheel, as CI does) the installed package."""
    repo = os.environ.get("HEXFEAT_REPO")
    src = Path(repo or Path(__file__).resolve().parents[1]) / "python" / "hexfeat"
    if repo or src.is_dir():
        return src
    spec = importlib.util.find_spec("hexfeat")
    assert spec is not None and spec.submodule_search_locations, "hexfeat is not installed"
    return Path(next(iter(spec.submodule_search_locations)))


PKG = _package_dir()


def _modules() -> dict[str, Path]:
    assert (PKG / "__init__.py").is_file(), f"no package sources in {PKG}"
    out = {}
    for p in sorted(PKG.rglob("*.py")):
        parts = ["hexfeat", *p.relative_to(PKG).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = p
    for stub in PKG.glob("*.pyi"):  # the extension module hexfeat._native
        out.setdefault(f"hexfeat.{stub.stem}", stub)
    return out


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """Intra-package modules imported by ``name`` (``hexfeat`` itself for the root)."""
    is_pkg = path.name == "__init__.py"
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.split(".")[0] == "hexfeat")
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: resolve against this module's package
                pkg = name.split(".") if is_pkg else name.split(".")[:-1]
                pkg = pkg[: len(pkg) - node.level + 1]
                base = ".".join([*pkg, base] if base else pkg)
            if base.split(".")[0] != "hexfeat":
                continue
            for a in node.names:
                sub = f"{base}.{a.name}"
                found.add(sub if sub in modules else base)
    return {m for m in found if m in modules or m == "hexfeat"}


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {n: _imports(n, p, modules) - {n} for n, p in modules.items()}


def test_no_module_imports_the_package_root() -> None:
    offenders = sorted(n for n, deps in _graph().items() if n != "hexfeat" and "hexfeat" in deps)
    assert offenders == [], f"modules importing the package root hexfeat: {offenders}"


def test_import_graph_has_no_cycle() -> None:
    graph = _graph()
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    cycles: list[list[str]] = []

    def visit(n: str, path: list[str]) -> None:
        state[n] = 1
        for d in sorted(graph.get(n, ())):
            if d == "hexfeat" and n != "hexfeat":
                continue  # reported by the test above
            if state.get(d) == 1:
                cycles.append([*path[path.index(d) :], d])
            elif d not in state:
                visit(d, [*path, d])
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n, [n])
    assert cycles == [], "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_the_checker_sees_lazy_and_root_imports(tmp_path: Path) -> None:
    p = tmp_path / "m.py"
    p.write_text(
        "def f():\n    import hexfeat\n    from hexfeat import plots, TerrainClassifier\n",
        encoding="utf-8",
    )
    modules = {"hexfeat.plots": Path("plots.py"), "hexfeat.m": p}
    assert _imports("hexfeat.m", p, modules) == {"hexfeat", "hexfeat.plots"}
