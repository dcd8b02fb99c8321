"""The public API documents itself: docstrings on every name, all of it in the stubs."""

import ast
import inspect
from pathlib import Path

import hydrohil

PKG = Path(hydrohil.__file__).parent
CONSTANTS = {"COLUMNS", "STATE_NAMES", "__version__"}


def stub_names(path):
    """Top-level names of a .pyi and, per class, its member names."""
    tree = ast.parse(path.read_text())
    names, members = set(), {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        if isinstance(node, ast.ClassDef):
            members[node.name] = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
        if isinstance(node, ast.AnnAssign):
            names.add(node.target.id)
        if isinstance(node, ast.ImportFrom):
            names.update(a.asname or a.name for a in node.names)
    return names, members


def public_members(cls):
    return {n for n in dir(cls) if not n.startswith("_")}


def test_every_public_name_has_a_docstring():
    assert "run" in (hydrohil.__doc__ or "") and "sweep" in hydrohil.__doc__
    for name in hydrohil.__all__:
        if name in CONSTANTS:
            continue
        obj = getattr(hydrohil, name)
        doc = inspect.getdoc(obj)
        assert doc and len(doc) > 20, f"hydrohil.{name} has no docstring"
    for name in public_members(hydrohil.Plant):
        doc = getattr(hydrohil.Plant, name).__doc__
        assert doc and len(doc) > 10, f"Plant.{name} has no docstring"
    for name in hydrohil.valve.__all__:
        assert len(inspect.getdoc(getattr(hydrohil.valve, name)) or "") > 20, name
    # help() shows the arguments of a Rust method
    assert "u1" in str(inspect.signature(hydrohil.Plant.step))


def test_every_public_name_is_in_the_stubs_with_its_signature():
    names, members = stub_names(PKG / "__init__.pyi")
    assert set(hydrohil.__all__) <= names, set(hydrohil.__all__) - names
    assert public_members(hydrohil.Plant) <= members["Plant"] | set(), (
        public_members(hydrohil.Plant) - members["Plant"]
    )
    vnames, _ = stub_names(PKG / "valve.pyi")
    assert set(hydrohil.valve.__all__) <= vnames
    # the stub's parameters are the function's
    tree = ast.parse((PKG / "__init__.pyi").read_text())
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and node.name in ("run", "sweep"):
            stub = [a.arg for a in node.args.args]
            assert stub == list(inspect.signature(getattr(hydrohil, node.name)).parameters), node.name
    assert (PKG / "py.typed").is_file()
