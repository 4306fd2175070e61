"""Flamenco CONTRACT tests — not a Flamenco run (Flamenco cannot be installed on these machines).

1. The job type script shipped with the add-on runs in Node.js against a mock of the job
   compiler API as Flamenco 3 documents it (tests/flamenco_author_mock.js): JOB_TYPE is a
   valid AvailableJobType, compileJob cuts any frame list into contiguous blender-render
   tasks that cover it exactly, and the Python it runs in Blender sets what the farm's
   render settings set.
2. ``farm submit-flamenco`` against a local HTTP server that checks the request as the
   Manager's REST API (v3) defines it: GET the job type for its etag, POST /api/v3/jobs
   with a SubmittedJob whose settings compile with the shipped script."""
import hashlib
import json
import os
import random
import shutil
import socket
import subprocess
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest

from conftest import ROOT, run_py
from vem_lights.farm.flamenco import JOB_TYPE_FILE, JOB_TYPE_NAME
from vem_lights.farm.frames import parse_spec

MOCK = os.path.join(ROOT, "tests", "flamenco_author_mock.js")
NODE = shutil.which("node")
pytestmark = pytest.mark.skipif(NODE is None, reason="contract tests need Node.js (node)")

SETTING_TYPES = {"string", "int32", "float", "bool"}
SUBTYPES = {"file_path", "dir_path", "file_name", "hashed_file_path"}
VISIBLE = {"visible", "hidden", "submission", "web"}


def _node(*args):
    r = subprocess.run([NODE, MOCK, JOB_TYPE_FILE, *args], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def _compile(tmp_path, settings, name="job"):
    p = tmp_path / f"{name}.json"
    p.write_text(json.dumps({"name": name, "priority": 50, "settings": settings}))
    return _node("compile", str(p))


def _blender_frames(spec):
    """Blender's --render-frame notation ('1..5,7') → frames."""
    return parse_spec(spec.replace("..", "-"))


def _settings(**kw):
    s = {"frames": "1-24", "chunk_size": 5, "render_output_root": "/farm/out", "blendfile": "/farm/rig.blend",
         "engine": "CYCLES", "samples": 4, "resolution_x": 64, "resolution_y": 48}
    s.update(kw)
    return s


def test_job_type_is_an_available_job_type():
    jt = _node("jobtype")
    assert isinstance(jt["label"], str) and jt["label"]
    keys = [s["key"] for s in jt["settings"]]
    assert len(keys) == len(set(keys)), "setting keys are unique"
    for s in jt["settings"]:
        assert s["type"] in SETTING_TYPES, s
        assert s.get("subtype", "file_path") in SUBTYPES, s
        assert s.get("visible", "visible") in VISIBLE, s
        assert "choices" not in s or s["type"] == "string", s
        if "default" in s:
            assert isinstance(s["default"], {"string": str, "int32": int, "float": (int, float), "bool": bool}[s["type"]]), s
    from vem_lights.farm.flamenco.submit import job_settings

    assert set(job_settings("/b.blend", "1-3", 2, "/o")) <= set(keys), "the submitter's settings exist"
    assert JOB_TYPE_NAME == "vem-lights-rig-render"


def test_compile_covers_every_frame_in_contiguous_chunks(tmp_path):
    """A seeded family of frame lists and chunk sizes; the failing seed is in the message."""
    for seed in range(25):
        rng = random.Random(seed)
        parts, f = [], rng.randint(-3, 20)
        for _ in range(rng.randint(1, 4)):
            a = f + rng.randint(0, 6)
            b = a + rng.randint(0, 40)
            parts.append(f"{a}-{b}" if b > a else f"{a}")
            f = b + 1
        spec, chunk = ",".join(parts), rng.randint(1, 12)
        if spec.startswith("-"):
            spec = spec.lstrip("-")   # Flamenco's ranges are of non-negative frames
        got = _compile(tmp_path, _settings(frames=spec, chunk_size=chunk), f"seed{seed}")
        assert "error" not in got, (seed, spec, got)
        want = parse_spec(spec)
        covered = []
        for t in got["tasks"]:
            assert t["type"] == "blender" and len(t["commands"]) == 1, (seed, t)
            cmd = t["commands"][0]
            assert cmd["name"] == "blender-render", (seed, cmd)
            p = cmd["parameters"]
            assert p["exe"] == "{blender}" and p["blendfile"] == "/farm/rig.blend", (seed, p)
            args = p["args"]
            assert args[args.index("--render-output") + 1] == "/farm/out/frame_#####"
            assert args[args.index("--render-format") + 1] == "PNG"
            assert args.index("--python-expr") < args.index("--render-frame"), "settings before rendering"
            fr = _blender_frames(args[args.index("--render-frame") + 1])
            assert len(fr) <= chunk and fr == list(range(fr[0], fr[-1] + 1)), (seed, spec, chunk, fr)
            covered += fr
        assert sorted(covered) == want and len(covered) == len(set(covered)), (seed, spec, chunk)


def test_compile_errors_name_the_setting(tmp_path):
    assert "invalid range" in _compile(tmp_path, _settings(frames="1-x"))["error"]
    assert "chunk_size" in _compile(tmp_path, _settings(chunk_size=-2))["error"]
    assert "engine" in _compile(tmp_path, _settings(engine="LUXCORE"))["error"]
    assert "blendfile" in _compile(tmp_path, _settings(blendfile=""))["error"]


def test_python_expr_sets_what_the_farm_render_sets(tmp_path):
    """The script's --python-expr, run in bpy, gives the scene the same render settings as
    vem_lights.blender.render_frames.configure (the Dask farm's and render verb's)."""
    from blender_helpers import run_blender

    got = _compile(tmp_path, _settings(samples=7, resolution_x=80, resolution_y=60))
    args = got["tasks"][0]["commands"][0]["parameters"]["args"]
    expr = args[args.index("--python-expr") + 1]
    res = run_blender(f"""
        from vem_lights.blender import render_frames
        def state(s):
            r, c = s.render, s.cycles
            return [r.engine, c.device, c.samples, c.use_denoising, c.seed, c.use_animated_seed,
                    r.resolution_x, r.resolution_y, r.resolution_percentage,
                    r.image_settings.file_format, r.use_file_extension]
        bpy.ops.wm.read_factory_settings(use_empty=False)
        s = bpy.context.scene
        s.cycles.samples, s.render.resolution_percentage, s.render.image_settings.file_format = 99, 50, 'JPEG'
        exec({expr!r})
        a = state(s)
        bpy.ops.wm.read_factory_settings(use_empty=False)
        s = bpy.context.scene
        s.cycles.samples, s.render.resolution_percentage, s.render.image_settings.file_format = 99, 50, 'JPEG'
        render_frames.configure(s, "cycles", 7, "80x60")
        done({{"expr": a, "configure": state(s)}})
    """)
    assert res["expr"] == res["configure"], res


class _Manager(BaseHTTPRequestHandler):
    """Checks requests as the Flamenco Manager's API v3 defines them (flamenco-openapi.yaml:
    getJobType, submitJob / SubmittedJob), compiles the posted job with the shipped script."""

    job_type = None       # AvailableJobType served (set by the fixture)
    etag_override = None  # an etag that no longer matches: 412
    received = []

    def log_message(self, *a):
        pass

    def _send(self, code, obj):
        body = json.dumps(obj).encode()
        self.send_response(code)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def do_GET(self):
        if self.path == f"/api/v3/jobs/type/{JOB_TYPE_NAME}" and self.job_type is not None:
            return self._send(200, self.job_type)
        return self._send(404, {"code": 404, "message": f"no such job type: {self.path}"})

    def do_POST(self):
        if self.path != "/api/v3/jobs":
            return self._send(404, {"code": 404, "message": self.path})
        if self.headers.get("Content-Type") != "application/json":
            return self._send(400, {"code": 400, "message": "expected application/json"})
        job = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
        type(self).received.append(job)
        missing = [k for k in ("name", "type", "priority", "submitter_platform") if k not in job]
        if missing:
            return self._send(400, {"code": 400, "message": f"missing {missing}"})
        if job["type"] != self.job_type["name"]:
            return self._send(400, {"code": 400, "message": "unknown job type"})
        etag = self.etag_override or self.job_type["etag"]
        if job.get("type_etag") and job["type_etag"] != etag:
            return self._send(412, {"code": 412, "message": "job type etag does not match"})
        spec = {s["key"]: s for s in self.job_type["settings"]}
        py = {"string": str, "int32": int, "float": (int, float), "bool": bool}
        for k, v in job["settings"].items():
            if k not in spec or not isinstance(v, py[spec[k]["type"]]) or isinstance(v, bool) != (spec[k]["type"] == "bool"):
                return self._send(400, {"code": 400, "message": f"bad setting {k}={v!r}"})
        for k, s in spec.items():
            if s.get("required") and k not in job["settings"]:
                return self._send(400, {"code": 400, "message": f"setting {k} is required"})
        path = os.path.join(self.server.tmp, "posted.json")
        with open(path, "w") as f:
            json.dump(job, f)
        compiled = json.loads(subprocess.run([NODE, MOCK, JOB_TYPE_FILE, "compile", path],
                                             capture_output=True, text=True, timeout=60).stdout)
        if "error" in compiled:
            return self._send(400, {"code": 400, "message": compiled["error"]})
        self._send(200, {**job, "id": "0f5d2a0e-5b6b-4f3a-9a53-2f7bfe1d7c11", "created": "2026-12-17T18:00:00Z",
                         "updated": "2026-12-17T18:00:00Z", "status": "queued",
                         "activity": f"compiled into {len(compiled['tasks'])} tasks"})


@pytest.fixture
def manager(tmp_path):
    jt = _node("jobtype")
    raw = {"name": JOB_TYPE_NAME, "label": jt["label"], "settings": jt["settings"]}
    etag = hashlib.sha1(json.dumps(raw, sort_keys=True).encode()).hexdigest()
    _Manager.job_type, _Manager.etag_override, _Manager.received = {**raw, "etag": etag}, None, []
    srv = ThreadingHTTPServer(("127.0.0.1", 0), _Manager)
    srv.tmp = str(tmp_path)
    t = threading.Thread(target=srv.serve_forever, daemon=True)
    t.start()
    yield f"http://127.0.0.1:{srv.server_address[1]}"
    srv.shutdown()
    srv.server_close()


def _submit(blend, url, *extra):
    return run_py(["-m", "vem_lights", "farm", "submit-flamenco", str(blend), "--manager", url,
                   "--frames", "1-24", "--chunk", "6", "--out", "/farm/out", "--res", "64x48", "--samples", "4",
                   *extra], timeout=120)


def test_submit_posts_a_job_the_manager_accepts(manager, tmp_path):
    blend = tmp_path / "rig.blend"
    blend.write_bytes(b"BLENDER-v500")
    r = _submit(blend, manager)
    assert r.returncode == 0, r.stderr
    assert "submitted Flamenco job 0f5d2a0e" in r.stdout and "status queued" in r.stdout
    (job,) = _Manager.received
    assert job["type"] == JOB_TYPE_NAME and job["type_etag"] == _Manager.job_type["etag"]
    assert job["submitter_platform"] == "linux" and job["name"] == "rig"
    assert job["settings"] == {"frames": "1-24", "chunk_size": 6, "render_output_root": "/farm/out",
                               "blendfile": str(blend), "engine": "CYCLES", "samples": 4,
                               "resolution_x": 64, "resolution_y": 48}


def test_submit_errors(manager, tmp_path):
    blend = tmp_path / "rig.blend"
    blend.write_bytes(b"BLENDER-v500")
    _Manager.etag_override = "changed"
    r = _submit(blend, manager)
    assert r.returncode == 1 and "etag mismatch" in r.stderr, r.stderr
    _Manager.etag_override, _Manager.job_type = None, None
    r = _submit(blend, manager)
    assert r.returncode == 1 and "has no job type 'vem-lights-rig-render'" in r.stderr \
        and "vem_lights_rig_render.js" in r.stderr, r.stderr
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        dead = f"http://127.0.0.1:{s.getsockname()[1]}"
    r = _submit(blend, dead, "--timeout", "3")
    assert r.returncode == 1 and f"--manager {dead}: unreachable" in r.stderr, r.stderr
    r = _submit(tmp_path / "none.blend", manager)
    assert r.returncode == 1 and "none.blend: no such file" in r.stderr


def test_panel_submits_to_flamenco(manager, tmp_path):
    """Render on Farm with a Manager URL: one SubmittedJob for the saved file's scene range."""
    from blender_helpers import run_blender

    blend = str(tmp_path / "shot.blend")
    res = run_blender(f"""
        bpy.ops.wm.read_factory_settings(use_empty=False)
        bpy.context.preferences.system.use_online_access = True
        s = bpy.context.scene
        s.frame_start, s.frame_end = 3, 40
        v = s.vem_lights
        v.farm_address, v.farm_output, v.farm_chunk = {manager!r}, "/farm/out", 8
        bpy.ops.wm.save_as_mainfile(filepath={blend!r})
        r = sorted(bpy.ops.vem.render_farm())
        done({{"r": r, "status": v.farm_status}})
    """)
    assert res["r"] == ["FINISHED"] and res["status"].startswith("Flamenco job 0f5d2a0e"), res
    (job,) = _Manager.received
    assert job["settings"]["frames"] == "3-40" and job["settings"]["chunk_size"] == 8
    assert job["settings"]["blendfile"] == blend and job["settings"]["render_output_root"] == "/farm/out"
