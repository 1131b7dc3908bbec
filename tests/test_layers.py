"""The house: data flows one way through kingen's layers, with no import cycles.

Every module's imports are parsed (function-local ones included) and each module is
given the layer of its package: model < kinematics < codegen < verify < api < cli.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

from helpers import ROOT

PKG = ROOT / "kingen"
LAYERS = {"kingen.version": 0, "kingen.models": 0, "kingen.model": 0, "kingen.kinematics": 1,
          "kingen.codegen": 2, "kingen.verify": 3, "kingen.api": 4, "kingen.traj": 4,
          "kingen.plot": 4, "kingen.cli": 5, "kingen": 5}
OPTIONAL = {"matplotlib"}  # optional dependencies, imported inside a function


def _modules() -> dict[str, Path]:
    out = {}
    for p in PKG.rglob("*.py"):
        parts = p.relative_to(ROOT).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = p
    return out


def layer(module: str) -> int:
    best = max((k for k in LAYERS if module == k or module.startswith(k + ".")), key=len)
    return LAYERS[best]


def imports(module: str, path: Path) -> list[tuple[str, int, bool]]:
    """(imported kingen module, line, inside a function) for every import in `path`."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    mods = _modules()
    local: set[int] = set()
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            local |= {id(n) for n in ast.walk(fn) if isinstance(n, (ast.Import, ast.ImportFrom))}
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([base] if base else []))
            names = [f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in mods]
            targets = names or [base]
        elif isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        else:
            continue
        for t in targets:
            if t == "kingen" or t.startswith("kingen.") or id(node) in local:
                out.append((t, node.lineno, id(node) in local))
    return out


def test_layers_and_cycles():
    mods = _modules()
    assert {"kingen.model.parse", "kingen.kinematics.fkine", "kingen.codegen.ir",
            "kingen.verify.reference", "kingen.cli"} <= set(mods)
    edges: dict[str, set[str]] = {m: set() for m in mods}
    upward, local = [], []
    for m, p in sorted(mods.items()):
        for t, line, inside in imports(m, p):
            if inside and t.split(".")[0] not in OPTIONAL:
                local.append(f"{p.relative_to(ROOT)}:{line}: {t}")
            if t not in mods or t == m:
                continue
            edges[m].add(t)
            if layer(t) > layer(m):
                upward.append(f"{p.relative_to(ROOT)}:{line}: {m} imports {t}")
    assert not upward, "imports from a layer above:\n" + "\n".join(upward)
    assert not local, "function-local imports:\n" + "\n".join(local)
    # no cycles: depth-first search for a back edge
    state: dict[str, int] = {}

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for t in sorted(edges[m]):
            if state.get(t) == 1:
                raise AssertionError("import cycle: " + " -> ".join(path + [m, t]))
            if t not in state:
                visit(t, path + [m])
        state[m] = 2

    for m in sorted(mods):
        if m not in state:
            visit(m, [])


def test_data_inside_the_repository():
    """The tests read their data from tests/data, never from beside the checkout."""
    outside = ("..", "/shar", "ed")  # spelled apart so that this file does not match itself
    for p in (ROOT / "tests").rglob("*.py"):
        text = p.read_text(encoding="utf-8")
        assert "".join(outside) not in text and 'parent / "' + "sha" + "red" not in text, p
    assert (ROOT / "tests" / "data" / "oracle" / "Puma560.json").is_file()
    assert (ROOT / "tests" / "data" / "kinematics-reference.md").is_file()


def test_every_package_is_installed():
    """pyproject lists every package of kingen/, so a non-editable install has them all."""
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    block = re.search(r"^packages = \[(.*?)\]", text, re.M | re.S)
    assert block, "pyproject.toml: no [tool.setuptools] packages list"
    listed = set(re.findall(r'"([\w.]+)"', block.group(1)))
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in PKG.rglob("__init__.py")}
    assert found <= listed, sorted(found - listed)
