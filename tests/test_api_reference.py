"""The API reference builds from the docstrings (pdoc), every module importable and annotated, and
every cross-reference in a docstring names something that exists."""

from __future__ import annotations

import ast
import importlib
import os
import pkgutil
import re
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

PACKAGES = ("robots", "tasks", "wbc")

ROLE = re.compile(r":(?:py:)?(?:func|class|meth|attr|data|mod|obj|exc|const):`([^`]+)`")
"""A Sphinx role, ``:func:`name```."""
PACKAGE_PATH = re.compile(r"(?<![`\w])`((?:robots|tasks|wbc)(?:\.\w+)+)(?:\(\))?`(?!`)")
"""Interpreted text that names one of our objects by its dotted path, ```wbc.hqp.Solver```."""


def _member(obj: object, name: str) -> object:
    """``obj.name``, including a dataclass's or NamedTuple's field declared without a default."""
    if hasattr(obj, name):
        return getattr(obj, name)
    for klass in getattr(obj, "__mro__", ()):
        if name in getattr(klass, "__annotations__", {}):
            return None
    raise AttributeError(name)


def _resolves_from(obj: object, path: str) -> bool:
    try:
        for name in path.split("."):
            obj = _member(obj, name)
    except AttributeError:
        return False
    return True


def _resolves_absolutely(path: str) -> bool:
    parts = path.split(".")
    for i in range(len(parts), 0, -1):
        try:
            module = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        return _resolves_from(module, ".".join(parts[i:])) if i < len(parts) else True
    return False


def broken_references(module: ModuleType, source: str) -> list[tuple[int, str]]:
    """(line, reference) of every cross-reference in ``source``'s docstrings (those of the module,
    its classes, functions and attributes) that names nothing: not a dotted path from the top, not
    a name in ``module``, not a member of the enclosing classes."""
    broken: list[tuple[int, str]] = []

    def visit(node: ast.AST, scopes: list[object]) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.Expr) and isinstance(child.value, ast.Constant) and isinstance(child.value.value, str):
                text = child.value.value
                for ref in ROLE.findall(text) + PACKAGE_PATH.findall(text):
                    target = ref.split("<")[-1].rstrip(">").strip().lstrip("~.").removesuffix("()")
                    if not (_resolves_absolutely(target) or any(_resolves_from(s, target) for s in [module, *scopes])):
                        broken.append((child.lineno, ref))
            if isinstance(child, ast.ClassDef):
                klass = getattr(scopes[-1] if scopes else module, child.name, None)
                visit(child, scopes + [klass] if klass is not None else scopes)
            elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                visit(child, scopes)

    visit(ast.parse(source), [])
    return broken


def _modules() -> list[ModuleType]:
    modules = []
    for package in PACKAGES:
        top = importlib.import_module(package)
        modules.append(top)
        for info in pkgutil.walk_packages(top.__path__, package + "."):
            modules.append(importlib.import_module(info.name))
    return modules


def test_every_docstring_cross_reference_resolves():
    broken = [
        f"{m.__name__}:{line}: {ref}"
        for m in _modules()
        for line, ref in broken_references(m, Path(m.__file__).read_text(encoding="utf-8"))
    ]
    assert not broken, "docstring references that name nothing:\n" + "\n".join(broken)


def test_a_broken_reference_is_found():
    import wbc.controller as module

    source = (
        '"""See :class:`Controller` and `wbc.hqp`."""\n'
        "class Controller:\n"
        '    """Its :meth:`tick`, :attr:`~wbc.controller.Command.warning`; not :func:`tock`."""\n'
        "    def tick(self):\n"
        '        """Unlike `wbc.controller.Ticker`."""\n'
    )
    assert broken_references(module, source) == [(3, "tock"), (5, "wbc.controller.Ticker")]


KNOWN = (
    # typing.NamedTuple makes its __new__ in the collections module's namespace, where pdoc cannot
    # resolve a postponed annotation of the module defining it
    "for wbc.analytic.priorities.TaskLevel.__init__",
    # wbc.viz imports these on first use (so that `python -m wbc.viz.server` does not load
    # Pinocchio); pdoc looks for them in the module's namespace before that
    "in wbc.viz.__all__, but it does not resolve",
)
"""pdoc's warnings that are its own limits, not a broken docstring or annotation."""


def test_the_api_reference_builds_without_new_warnings(tmp_path):
    pytest.importorskip("pdoc")
    env = dict(os.environ, PDOC_ALLOW_EXEC="1")  # mujoco's glfw probe runs a subprocess on import
    out = subprocess.run(
        [sys.executable, "-m", "pdoc", "--docformat", "restructuredtext", "-o", str(tmp_path), "robots", "tasks", "wbc"],
        capture_output=True, text=True, timeout=600, env=env,
    )
    assert out.returncode == 0, out.stderr
    warnings = [line for line in out.stderr.splitlines() if line.startswith("Warn")]
    assert not [w for w in warnings if not any(k in w for k in KNOWN)]
    for page in ("tasks/contact_space.html", "wbc/experiments/teleop.html", "robots.html"):
        assert (tmp_path / page).stat().st_size > 10_000
