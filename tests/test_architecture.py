"""The package rules that import-linter does not check: no module takes a private name from another module.

A name starting with one underscore is private to its module; shared internals live in named internal modules
(e.g. :mod:`hinf_lmi._linalg`) under public names.  This test parses every module of the three packages and
reports each ``from X import _name`` and each ``X._name`` where ``X`` was bound by an import.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("hinf_lmi", "weights", "experiments")


def _modules() -> list[Path]:
    return sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py"))


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _ours(module: str | None, level: int) -> bool:
    return level > 0 or (module or "").split(".")[0] in PACKAGES


def private_imports(source: str) -> list[str]:
    """The private names a module's source takes from other modules of the project (``from X import _y`` and
    ``X._y`` with X bound by an import of one of :data:`PACKAGES`); third-party private names are not judged."""
    tree = ast.parse(source)
    found, imported = [], set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and _ours(node.module, node.level):
            for alias in node.names:
                if _private(alias.name):
                    found.append(f"line {node.lineno}: from {'.' * node.level}{node.module or ''} import {alias.name}")
                imported.add(alias.asname or alias.name)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if _ours(alias.name, 0):
                    imported.add(alias.asname or alias.name.split(".")[0])
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and _private(node.attr) and isinstance(node.value, ast.Name)
                and node.value.id in imported):
            found.append(f"line {node.lineno}: {node.value.id}.{node.attr}")
    return found


def test_the_check_sees_both_forms():
    src = ("from .a import _b\nimport hinf_lmi.norms as m\nfrom . import k\nimport os\n"
           "x = m._c + k._d + k.e + m.__name__ + os._exit\n")
    assert private_imports(src) == ["line 1: from .a import _b", "line 5: m._c", "line 5: k._d"]


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_private_name_taken_from_another_module(path):
    assert private_imports(path.read_text()) == []
