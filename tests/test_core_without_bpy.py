"""DESIGN.md: ``vem_lights.core`` never imports bpy (checked in a clean interpreter)."""
import json
import pkgutil

import vem_lights.core
from conftest import run_py


def test_importing_core_does_not_import_bpy():
    mods = ["vem_lights.core." + m.name for m in pkgutil.walk_packages(vem_lights.core.__path__)]
    assert len(mods) >= 8
    code = ("import importlib, json, sys\n"
            f"for m in {mods!r}: importlib.import_module(m)\n"
            "print(json.dumps(sorted(k for k in sys.modules if k == 'bpy' or k.startswith(('bpy.', 'gpu', 'mathutils')))))")
    r = run_py(["-c", code])
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout.strip().splitlines()[-1]) == []


def test_package_import_does_not_import_bpy():
    r = run_py(["-c", "import sys, vem_lights, vem_lights.cli; print('bpy' in sys.modules)"])
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "False"


def test_addon_never_imports_evaluation_code():
    """The extension zip ships vem_lights/ only: no module of it may import the evaluation
    package (baselines, metrics, sequences, the preview oracle, the demo job) or matplotlib,
    at the top or inside a function."""
    import ast
    import os

    root = os.path.dirname(vem_lights.core.__path__[0])
    offenders = []
    for dirpath, _, files in os.walk(root):
        for f in files:
            if not f.endswith(".py"):
                continue
            path = os.path.join(dirpath, f)
            for node in ast.walk(ast.parse(open(path, encoding="utf-8").read())):
                names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                    [node.module or ""] if isinstance(node, ast.ImportFrom) and node.level == 0 else []
                offenders += [f"{os.path.relpath(path, root)}:{node.lineno} imports {n}" for n in names
                              if n.split(".")[0] in ("vem_eval", "matplotlib")]
    assert offenders == []
