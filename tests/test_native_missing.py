"""Without the native module: a clear ImportError naming the fix, and the add-on still registers."""
import json

from conftest import run_py

BLOCK = "import sys; sys.modules['vem_native'] = None\n"  # makes `import vem_native` fail


def test_core_raises_clear_import_error():
    code = BLOCK + (
        "import numpy as np\n"
        "from vem_lights.core.pixel_pdf import pixel_pdf\n"
        "from vem_lights.core import native\n"
        "print(native.available())\n"
        "try:\n    pixel_pdf(np.ones((4, 8, 3), np.float32))\n"
        "except ImportError as e:\n    print('IMPORTERROR', e)\n")
    r = run_py(["-c", code])
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[0] == "False"
    assert "IMPORTERROR" in r.stdout and "scripts/bootstrap.sh" in r.stdout and "vem_native" in r.stdout


def test_addon_registers_and_reports_without_native():
    code = BLOCK + (
        "import json, bpy, vem_lights\n"
        "vem_lights.register()\n"
        "from vem_lights.core import native\n"
        "ok, text = native.status()\n"
        "s = bpy.context.scene.vem_lights; count = s.light_count\n"
        "res = None\n"
        "try:\n    bpy.ops.vem.sample_image()\nexcept RuntimeError as e:\n    res = str(e)\n"
        "class Rec:\n"
        "    # Records what a panel draws; any other layout call returns a sub-layout.\n"
        "    def __init__(self, root=None): self.root = root or self; self.labels = []; self.alert = False; self.enabled = True; self.kids = []\n"
        "    def label(self, text='', icon='NONE', **k): self.root.labels.append(text)\n"
        "    def __getattr__(self, name):\n"
        "        def sub(*a, **k):\n"
        "            r = Rec(self.root); self.kids.append(r); return r\n"
        "        return sub\n"
        "    def walk(self):\n"
        "        yield self\n"
        "        for k in self.kids: yield from k.walk()\n"
        "class FakePanel: pass\n"
        "fp = FakePanel(); fp.layout = Rec()\n"
        "bpy.types.VEM_PT_main.draw(fp, bpy.context)\n"
        "panel = {'labels': fp.layout.labels, 'alert': any(r.alert for r in fp.layout.walk()), 'disabled': any(r.enabled is False for r in fp.layout.walk())}\n"
        "vem_lights.unregister()\n"
        "print('RESULT ' + json.dumps({'ok': ok, 'text': text, 'op': res, 'count': count, 'panel': panel}))\n")
    r = run_py(["-c", code], timeout=300)
    line = [l for l in r.stdout.splitlines() if l.startswith("RESULT ")]
    assert line, r.stdout + r.stderr
    res = json.loads(line[0][7:])
    assert res["ok"] is False and "vem_native" in res["text"]
    # The operator refuses with the same clear message instead of crashing.
    assert res["op"] and "vem_native" in res["op"]
    # The panel draws an alert with the message and disables the sampling button.
    assert res["panel"]["alert"] and "Native core missing" in res["panel"]["labels"]
    assert "vem_native" in " ".join(res["panel"]["labels"]) and res["panel"]["disabled"]
