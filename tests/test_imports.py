"""The import graphs: no circle, no module reaching the package root, folders in layers.

Python: every ``import`` in ``python/hexfeat`` counts, also those inside functions (lazy)
and under ``if TYPE_CHECKING:``, and so do ``importlib.import_module("hexfeat...")``,
``__import__`` and ``sys.modules["hexfeat..."]`` with a literal name. Rust: every
``use crate::...`` / ``crate::x::`` path outside a ``#[cfg(test)]`` block of the core and
the bindings crates, by module file.
"""

from __future__ import annotations

import ast
import importlib.util
import os
import re
from pathlib import Path

import pytest

#: The repository: ``$HEXFEAT_REPO`` when set, else the folder above ``tests/``.
ROOT = Path(os.environ.get("HEXFEAT_REPO") or Path(__file__).resolve().parents[1])


def _package_dir() -> Path:
    """The sources to check: ``ROOT/python/hexfeat`` when it exists, else (a copy of
    ``tests/`` run against an installed wheel, as CI does) the installed package."""
    src = ROOT / "python" / "hexfeat"
    if src.is_dir():
        return src
    spec = importlib.util.find_spec("hexfeat")
    assert spec is not None and spec.submodule_search_locations, "hexfeat is not installed"
    return Path(next(iter(spec.submodule_search_locations)))


PKG = _package_dir()

#: The package's layers, bottom up. A module may import its own layer and those below;
#: the package root (``hexfeat/__init__.py``) may import anything.
LAYERS: list[set[str]] = [
    {"hexfeat._native", "hexfeat.errors", "hexfeat._arrays", "hexfeat._progress", "hexfeat._paths"},
    {"hexfeat.synthetic", "hexfeat.features"},
    {"hexfeat.io"},
    {"hexfeat.models"},
    {"hexfeat.streaming"},
    {"hexfeat.evaluation", "hexfeat.robot"},
    {"hexfeat.sim"},
    {"hexfeat.fleet"},
    {"hexfeat.cli", "hexfeat.__main__"},
]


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


def _literal_module(node: ast.Call | ast.Subscript) -> str | None:
    """The literal module name of ``importlib.import_module("x")``, ``__import__("x")``,
    ``sys.modules["x"]`` or ``sys.modules.get("x")``, else ``None``."""
    arg: ast.AST | None = None
    if isinstance(node, ast.Call):
        f = node.func
        name = ast.unparse(f)
        if name in ("importlib.import_module", "import_module", "__import__", "sys.modules.get"):
            arg = node.args[0] if node.args else None
    elif ast.unparse(node.value) == "sys.modules":
        arg = node.slice
    if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
        return arg.value
    return None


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
        elif isinstance(node, (ast.Call, ast.Subscript)):
            lit = _literal_module(node)
            if lit is not None and lit.split(".")[0] == "hexfeat":
                found.add(lit)
    return {m for m in found if m in modules or m == "hexfeat"}


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {n: _imports(n, p, modules) - {n} for n, p in modules.items()}


def _cycles(graph: dict[str, set[str]], skip: str | None = None) -> list[list[str]]:
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    cycles: list[list[str]] = []

    def visit(n: str, path: list[str]) -> None:
        state[n] = 1
        for d in sorted(graph.get(n, ())):
            if d == skip and n != skip:
                continue  # reported by the root test
            if state.get(d) == 1:
                cycles.append([*path[path.index(d) :], d])
            elif d not in state:
                visit(d, [*path, d])
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n, [n])
    return cycles


def _layer(module: str) -> int | None:
    for i, layer in enumerate(LAYERS):
        for top in layer:
            if module == top or module.startswith(top + "."):
                return i
    return None


def test_no_module_imports_the_package_root() -> None:
    offenders = sorted(n for n, deps in _graph().items() if n != "hexfeat" and "hexfeat" in deps)
    assert offenders == [], f"modules importing the package root hexfeat: {offenders}"


def test_import_graph_has_no_cycle() -> None:
    cycles = _cycles(_graph(), skip="hexfeat")
    assert cycles == [], "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_every_module_is_in_a_layer() -> None:
    missing = sorted(n for n in _modules() if n != "hexfeat" and _layer(n) is None)
    assert missing == [], f"modules in no layer of LAYERS: {missing}"


def test_no_module_imports_a_layer_above_its_own() -> None:
    bad = []
    for n, deps in _graph().items():
        if n == "hexfeat":
            continue
        own = _layer(n)
        for d in sorted(deps - {"hexfeat"}):
            theirs = _layer(d)
            if own is not None and theirs is not None and theirs > own:
                bad.append(f"{n} -> {d}")
    assert bad == [], f"imports of a higher layer: {bad}"


def test_the_checker_sees_lazy_root_and_dynamic_imports(tmp_path: Path) -> None:
    p = tmp_path / "m.py"
    p.write_text(
        "import importlib, sys\n"
        "def f():\n    import hexfeat\n    from hexfeat.evaluation import plots, x\n"
        "def g():\n    return importlib.import_module('hexfeat.io')\n"
        "def h():\n    return sys.modules.get('hexfeat.models'), sys.modules['hexfeat.sim']\n",
        encoding="utf-8",
    )
    modules = {
        "hexfeat.evaluation": Path("evaluation/__init__.py"),
        "hexfeat.evaluation.plots": Path("evaluation/plots.py"),
        "hexfeat.io": Path("io/__init__.py"),
        "hexfeat.models": Path("models/__init__.py"),
        "hexfeat.sim": Path("sim/__init__.py"),
        "hexfeat.m": p,
    }
    assert _imports("hexfeat.m", p, modules) == {
        "hexfeat",
        "hexfeat.evaluation",
        "hexfeat.evaluation.plots",
        "hexfeat.io",
        "hexfeat.models",
        "hexfeat.sim",
    }


# ------------------------------------------------------------------------------ Rust


def _rust_modules(src: Path) -> dict[str, Path]:
    """Module path (``model::svm``) -> file, for every ``.rs`` under ``src`` but test files."""
    out = {}
    for p in sorted(src.rglob("*.rs")):
        rel = p.relative_to(src).with_suffix("").parts
        if rel[-1] == "tests" or rel == ("lib",):
            continue
        parts = list(rel[:-1]) if rel[-1] == "mod" else list(rel)
        out["::".join(parts)] = p
    return out


def _rust_code(text: str) -> str:
    """``text`` without comments and without its ``#[cfg(test)]`` items."""
    text = re.sub(r"//[^\n]*", "", text)
    cut = text.find("#[cfg(test)]")
    return text if cut < 0 else text[:cut]


def _rust_graph(src: Path) -> dict[str, set[str]]:
    mods = _rust_modules(src)
    graph: dict[str, set[str]] = {}
    for name, path in mods.items():
        deps = set()
        code = _rust_code(path.read_text(encoding="utf-8"))
        # `use crate::a::{b, c::d}` names several paths; take each path's longest module.
        for m in re.finditer(r"crate::([A-Za-z0-9_:{}, \n]+)", code):
            head = m.group(1).split("{", 1)
            prefix = head[0].rstrip(":")
            tails = [""] if len(head) == 1 else [t.strip(" \n{}") for t in head[1].split(",")]
            for tail in tails:
                full = f"{prefix}::{tail}".strip(":") if tail else prefix
                parts = full.split("::")
                for k in range(len(parts), 0, -1):
                    cand = "::".join(parts[:k])
                    if cand in mods:
                        deps.add(cand)
                        break
        deps.discard(name)
        # a module may use its own children (its folder) and its parent's re-exports
        graph[name] = {d for d in deps if not d.startswith(name + "::")}
    return graph


@pytest.mark.skipif(
    not (ROOT / "crates").is_dir(), reason="the Rust sources are not beside the tests"
)
def test_rust_core_and_bindings_have_no_module_cycle() -> None:
    for crate in ("hexfeat-core", "hexfeat-py"):
        graph = _rust_graph(ROOT / "crates" / crate / "src")
        assert graph, crate
        cycles = _cycles(graph)
        assert cycles == [], f"{crate}: module cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_the_rust_checker_sees_grouped_uses(tmp_path: Path) -> None:
    (tmp_path / "model").mkdir()
    (tmp_path / "a.rs").write_text(
        "use crate::model::{svm::Label, kernel::K};\n// crate::b is a comment\n"
        "#[cfg(test)]\nmod tests { use crate::b; }\n",
        encoding="utf-8",
    )
    (tmp_path / "b.rs").write_text("use crate::a::X;\n", encoding="utf-8")
    (tmp_path / "model" / "mod.rs").write_text("pub mod svm;\n", encoding="utf-8")
    (tmp_path / "model" / "svm.rs").write_text("use crate::b::Y;\n", encoding="utf-8")
    (tmp_path / "model" / "kernel.rs").write_text("", encoding="utf-8")
    g = _rust_graph(tmp_path)
    assert g["a"] == {"model::svm", "model::kernel"}
    assert _cycles(g) == [["a", "model::svm", "b", "a"]]
