"""The type stubs describe the module as it is: every class, method and attribute of
the stubs exists at run time and every public one at run time is in the stubs, with a
docstring."""

import ast
import pathlib

import powerbond as pb
from powerbond import _powerbond

STUB = pathlib.Path(pb.__file__).with_name("_powerbond.pyi")


def _stub_classes():
    tree = ast.parse(STUB.read_text())
    out = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            names = set()
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    names.add(item.name)
                elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                    names.add(item.target.id)
            out[node.name] = names
    funcs = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    return out, funcs


def test_stubs_match_the_native_module():
    classes, funcs = _stub_classes()
    for name, members in classes.items():
        cls = getattr(_powerbond, name)
        for m in members:
            assert hasattr(cls, m), f"{name}.{m} is in the stubs but not in the module"
        public = {a for a in dir(cls) if not a.startswith("__")}
        missing = public - members
        assert not missing, f"{name}: not in the stubs: {sorted(missing)}"
        for a in public:
            doc = getattr(getattr(cls, a), "__doc__", None)
            assert doc and doc.strip(), f"{name}.{a} has no docstring"
    for f in funcs:
        assert callable(getattr(_powerbond, f)), f
        assert getattr(_powerbond, f).__doc__, f
    runtime_classes = {n for n in dir(_powerbond) if isinstance(getattr(_powerbond, n), type)}
    assert runtime_classes == set(classes), runtime_classes ^ set(classes)


def test_package_exports():
    for n in pb.__all__:
        assert hasattr(pb, n), n
        assert getattr(pb, n).__doc__, n
