"""The type stub ``stinv/_core.pyi`` against the compiled module: every public function and
class of ``stinv._core`` is declared, and every public method or property of each class."""

from __future__ import annotations

import ast
import pathlib

import stinv
from stinv import _core

STUB = pathlib.Path(stinv.__file__).with_name("_core.pyi")


def _stub() -> tuple[set[str], dict[str, set[str]]]:
    tree = ast.parse(STUB.read_text())
    names: set[str] = set()
    classes: dict[str, set[str]] = {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        if isinstance(node, ast.ClassDef):
            classes[node.name] = {
                item.name for item in node.body if isinstance(item, ast.FunctionDef)
            } | {
                item.target.id
                for item in node.body
                if isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name)
            }
    return names, classes


def test_every_function_and_class_is_declared():
    names, _ = _stub()
    public = {n for n in dir(_core) if not n.startswith("_")}
    missing = sorted(public - names)
    assert not missing, f"stinv/_core.pyi lacks {missing}"


def test_every_method_of_each_class_is_declared():
    _, classes = _stub()
    missing = []
    for name, declared in classes.items():
        runtime = getattr(_core, name, None)
        if not isinstance(runtime, type):
            continue
        for attr in dir(runtime):
            if not attr.startswith("_") and attr not in declared:
                missing.append(f"{name}.{attr}")
    assert not missing, f"stinv/_core.pyi lacks {missing}"
