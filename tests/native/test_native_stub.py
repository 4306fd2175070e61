"""native/vem_native.pyi describes both bindings exactly: the same public names, and for every
function the same parameters, in order (the CPython extension's from its docstring signature,
the ctypes binding's from inspect.signature)."""
import ast
import importlib
import inspect
import os
import re
import sys

import pytest

from conftest import ROOT

STUB = os.path.join(ROOT, "native", "vem_native.pyi")


def stub_api():
    tree = ast.parse(open(STUB, encoding="utf-8").read())
    funcs, names = {}, set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            funcs[node.name] = [a.arg for a in node.args.args]
        elif isinstance(node, ast.AnnAssign) and not node.target.id.startswith(("F", "I", "B")) \
                and not isinstance(node.value, ast.AST):
            names.add(node.target.id)
        elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            names.add(node.name)
    return funcs, names


def public(mod):
    return {n for n in dir(mod) if not n.startswith("_")}


def docstring_params(fn):
    """Parameter names of an extension function from its docstring: name(a, b|None, ...)."""
    m = re.match(r"\s*\w+\(([^)]*)\)", fn.__doc__ or "")
    if not m:
        return []
    return [p.split("|")[0].strip() for p in m.group(1).split(",") if p.strip()]


def test_stub_matches_the_extension_module():
    mod = importlib.import_module("vem_native")
    assert mod.__file__.endswith(".so"), "the development build has the CPython extension"
    funcs, names = stub_api()
    assert public(mod) == set(funcs) | names, sorted(public(mod) ^ (set(funcs) | names))
    for name, params in funcs.items():
        doc = docstring_params(getattr(mod, name))
        assert doc == params or (not doc and name == "version"), (name, doc, params)


@pytest.fixture(scope="module")
def ctypes_binding(tmp_path_factory):
    """The ctypes binding with a library built by the host compiler (make -C native shared)."""
    import shutil
    import subprocess

    r = subprocess.run(["make", "-s", "-C", os.path.join(ROOT, "native"), "shared"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    d = tmp_path_factory.mktemp("ctypes")
    shutil.copytree(os.path.join(ROOT, "native", "ctypes", "vem_native"), d / "vem_native")
    shutil.copy(os.path.join(ROOT, "native", "build-c", "libvem.so"), d / "vem_native" / "libvem.so")
    return str(d)


def test_stub_matches_the_ctypes_binding(ctypes_binding):
    saved = sys.modules.pop("vem_native", None)
    sys.path.insert(0, ctypes_binding)
    try:
        mod = importlib.import_module("vem_native")
        assert mod.__file__.startswith(ctypes_binding)
        funcs, names = stub_api()
        assert public(mod) == set(funcs) | names, sorted(public(mod) ^ (set(funcs) | names))
        for name, params in funcs.items():
            assert list(inspect.signature(getattr(mod, name)).parameters) == params, name
    finally:
        sys.path.remove(ctypes_binding)
        sys.modules.pop("vem_native", None)
        if saved is not None:
            sys.modules["vem_native"] = saved
