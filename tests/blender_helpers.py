"""Running a Blender (bpy) script in a fresh interpreter and reading back one JSON result."""
import json
import textwrap

from conftest import ROOT, run_py

PRELUDE = f"""
import json, os, sys
sys.path.insert(0, {ROOT!r})
import bpy
import numpy as np
import vem_lights
vem_lights.register()
def done(obj):
    print("RESULT " + json.dumps(obj))
"""


def run_blender(code, timeout=300, args=()):
    r = run_py(["-c", PRELUDE + textwrap.dedent(code), *args], timeout=timeout)
    lines = [l for l in r.stdout.splitlines() if l.startswith("RESULT ")]
    assert r.returncode == 0 and lines, f"rc={r.returncode}\nstdout:\n{r.stdout[-3000:]}\nstderr:\n{r.stderr[-3000:]}"
    return json.loads(lines[-1][7:])
