"""Without the native module everything still works, on the numpy references behind the same
API: the core suite passes with `import vem_native` made to fail, sampling gives the reference's
lights, and the add-on samples and says in its panel which backend runs and what it costs."""
import json
import os
import subprocess
import sys

from conftest import ROOT, run_py

def native_version():
    from vem_lights.core import native
    return native.NATIVE_VERSION


BLOCK = "import sys; sys.modules['vem_native'] = None\n"  # makes `import vem_native` fail

# The core's suites that go through the public API (the native routines' own tests, which
# compare C with numpy, need both and run with the C core present).
CORE_SUITES = ["core/temporal/test_temporal_sampler.py", "core/temporal/test_share_filter.py",
               "core/sampling/test_sun_extraction.py", "core/temporal/test_stability_tracked.py",
               "core/pipeline/test_bake_job.py", "core/rig/test_rig_core.py",
               "core/sampling/test_pixel_pdf.py", "cli/test_cli.py",
               "core/temporal/test_cluster.py"]


def test_core_suite_passes_with_native_hidden():
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([os.path.join(ROOT, "tests"), ROOT]))
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "hide_native",
                        "-m", "not needs_native", *[os.path.join(ROOT, "tests", s) for s in CORE_SUITES]],
                       env=env, capture_output=True, text=True, timeout=2400, cwd=ROOT)
    assert r.returncode == 0, r.stdout[-5000:] + r.stderr[-2000:]
    assert " passed" in r.stdout and " failed" not in r.stdout


def test_fallback_is_the_reference_and_status_says_so():
    code = BLOCK + (
        "import numpy as np\n"
        "from vem_lights.core import native\n"
        "from vem_lights.core.pixel_pdf import pixel_pdf\n"
        "from vem_lights.core.pixel_pdf_reference import pixel_pdf_reference\n"
        "from vem_lights.core.sampling.sampler import sample_lights\n"
        "from vem_lights.core.sampling.sampler_reference import sample_lights_reference\n"
        "rng = np.random.default_rng(5); m = rng.uniform(0, 3, (16, 32, 3)).astype(np.float32)\n"
        "a, b = pixel_pdf(m), pixel_pdf_reference(m)\n"
        "la, lb = sample_lights(m, 8), sample_lights_reference(m, 8)\n"
        "ok, text = native.status()\n"
        "print(native.available(), native.backend(), ok, float(np.abs(a.weights - b.weights).max()),\n"
        "      float(np.abs(la.rgb - lb.rgb).max()))\n"
        "print(text)\n")
    r = run_py(["-c", code])
    assert r.returncode == 0, r.stderr
    first, text = r.stdout.strip().splitlines()[-2:]
    avail, backend, ok, pdf_err, rgb_err = first.split()
    assert (avail, backend, ok) == ("False", "numpy", "False")
    assert float(pdf_err) == 0.0 and float(rgb_err) == 0.0
    assert "numpy fallback" in text and "slower" in text and "vem_native" in text


def test_addon_samples_and_reports_without_native():
    code = BLOCK + (
        "import json, os, bpy, vem_lights\n"
        "vem_lights.register()\n"
        "from vem_lights.core import native\n"
        "ok, text = native.status()\n"
        "s = bpy.context.scene.vem_lights\n"
        "s.source_path = os.path.join(bpy.utils.system_resource('DATAFILES'), 'studiolights', 'world', 'sunset.exr')\n"
        "s.light_count = 8\n"
        "res = sorted(bpy.ops.vem.sample_image())\n"
        "coll = bpy.data.collections.get('VEM Lights')\n"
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
        "print('RESULT ' + json.dumps({'ok': ok, 'text': text, 'op': res, 'lamps': len(coll.objects) if coll else 0, 'panel': panel}))\n")
    r = run_py(["-c", code], timeout=300)
    line = [l for l in r.stdout.splitlines() if l.startswith("RESULT ")]
    assert line, r.stdout + r.stderr
    res = json.loads(line[0][7:])
    assert res["ok"] is False and "vem_native" in res["text"]
    assert res["op"] == ["FINISHED"] and res["lamps"] == 8, "sampling runs on the numpy references"
    assert res["panel"]["alert"] and "Native core missing: numpy fallback" in res["panel"]["labels"]
    joined = " ".join(res["panel"]["labels"])
    assert "slower" in joined and not res["panel"]["disabled"]


def test_panel_names_the_native_backend():
    code = ("import bpy, vem_lights\nvem_lights.register()\nfrom vem_lights.core import native\n"
            "print(native.backend(), native.status())\n")
    r = run_py(["-c", code], timeout=300)
    assert r.returncode == 0, r.stderr
    want = "native core %d.%d." % native_version()
    assert "c-extension" in r.stdout and want in r.stdout and "(CPython extension)" in r.stdout
