"""Render on farm: the saved .blend's scene range goes to a Dask scheduler (a ``farm render``
client process, so Blender stays responsive and the farm's Python needs no bpy) or is
submitted as a job to a Flamenco Manager (one HTTP request, on a thread). Network use only
when Blender allows online access (Preferences › System › Network); nothing is downloaded."""
import os
import subprocess
import sys
import tempfile
import threading

import bpy

_jobs = []   # running farm renders: {"scene", "proc" or "thread", "log", "result"}


def _package_paths():
    """What the client process must import: this package (by its own name, as the farm's
    workers do) and, inside Blender, the extension's bundled wheels (dask, distributed …)."""
    pkg = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    paths = [os.path.dirname(pkg)]
    try:
        import dask

        paths.append(os.path.dirname(os.path.dirname(os.path.abspath(dask.__file__))))
    except ImportError:
        pass
    return pkg, paths


def farm_command(blend, address, out, frames, chunk, samples):
    """The ``farm render`` command line for this Blender: the Blender binary itself in
    background mode, or this Python where bpy is a module (no Blender binary)."""
    pkg, paths = _package_paths()
    verb = ["farm", "render", blend, "--scheduler", address, "--out", out, "--frames", frames,
            "--chunk", str(chunk), "--samples", str(samples)]
    if bpy.app.binary_path:
        cmd = [bpy.app.binary_path, "-b", "--factory-startup", "--python-use-system-env",
               "-P", os.path.join(pkg, "__main__.py"), "--", *verb]
    else:
        cmd = [sys.executable, "-m", os.path.basename(pkg), *verb]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(paths + [os.environ.get("PYTHONPATH", "")]))
    return cmd, env


def _status_from_log(path):
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            lines = [l.strip() for l in f.read().replace("\r", "\n").splitlines() if l.strip()]
    except OSError:
        return ""
    for l in reversed(lines):
        if l.startswith(("farm [", "farm:", "vem_lights farm", "error")):
            return l
    return lines[-1] if lines else ""


def _finish(job):
    if "proc" in job:
        rc = job["proc"].returncode
        last = _status_from_log(job["log"])
        return (f"Farm done: {last}" if rc == 0 else f"Farm failed (exit {rc}): {last} — log {job['log']}")
    return job["result"]


def _poll():
    """Timer: copy each running farm render's progress into its scene's status."""
    for job in list(_jobs):
        scene = bpy.data.scenes.get(job["scene"])
        running = job["proc"].poll() is None if "proc" in job else job["thread"].is_alive()
        text = (_status_from_log(job["log"]) if "proc" in job else "Submitting to Flamenco…") if running else _finish(job)
        if not running:
            _jobs.remove(job)
        if scene is not None and scene.vem_lights.farm_status != text:
            scene.vem_lights.farm_status = text
    wm = getattr(bpy.context, "window_manager", None)
    for window in (wm.windows if wm else []):
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()
    return 1.0 if _jobs else None


def stop():
    """Unregister: end the client processes this session started (the farm keeps what is written)."""
    for job in list(_jobs):
        if "proc" in job and job["proc"].poll() is None:
            job["proc"].terminate()
    _jobs.clear()


class VEM_OT_render_farm(bpy.types.Operator):
    """Render the saved .blend's frame range on the farm: a Dask scheduler address
    (tcp://HOST:8786) or a Flamenco Manager URL (http://HOST:8080)"""
    bl_idname = "vem.render_farm"
    bl_label = "Render on Farm"
    bl_options = {"REGISTER"}

    def _check(self, context):
        s = context.scene.vem_lights
        address = s.farm_address.strip()
        if not address:
            raise ValueError("set Farm to a Dask scheduler (tcp://HOST:8786) or a Flamenco Manager URL")
        if not bpy.app.online_access:
            raise ValueError("Render on farm uses the network: allow online access in "
                             "Preferences › System › Network")
        blend = bpy.data.filepath
        # (is_dirty stays set after a save in background mode, where nobody edits anyway)
        if not blend or (bpy.data.is_dirty and not bpy.app.background):
            raise ValueError("save the .blend first: the farm renders the saved file")
        out = os.path.abspath(bpy.path.abspath(s.farm_output))
        scene = context.scene
        return s, address, blend, out, f"{scene.frame_start}-{scene.frame_end}"

    def execute(self, context):
        try:
            s, address, blend, out, frames = self._check(context)
        except ValueError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        scene = context.scene   # the frames render at the saved file's own resolution
        if address.startswith(("http://", "https://")):
            job = {"scene": scene.name, "result": ""}

            def submit():
                from ..farm.flamenco import submit as fl

                try:
                    j = fl.submit(blend, address, frames, chunk=s_chunk, out=out, samples=s_samples)
                    job["result"] = f"Flamenco job {j.get('id', '?')}: {j.get('status', '?')}"
                except ValueError as exc:
                    job["result"] = f"Flamenco: {exc}"

            s_chunk, s_samples = s.farm_chunk, s.farm_samples
            job["thread"] = threading.Thread(target=submit, daemon=True)
            job["thread"].start()
        else:
            cmd, env = farm_command(blend, address, out, frames, s.farm_chunk, s.farm_samples)
            fd, log = tempfile.mkstemp(prefix="vem_farm_", suffix=".log")
            with os.fdopen(fd, "w") as logf:
                proc = subprocess.Popen(cmd, env=env, stdout=logf, stderr=subprocess.STDOUT,
                                        stdin=subprocess.DEVNULL)
            job = {"scene": scene.name, "proc": proc, "log": log}
        _jobs.append(job)
        if bpy.app.background:   # no UI timers: wait here and report
            (job["proc"].wait() if "proc" in job else job["thread"].join())
            _poll()
            ok = s.farm_status.startswith(("Farm done", "Flamenco job"))
            self.report({"INFO"} if ok else {"ERROR"}, s.farm_status)
            return {"FINISHED"} if ok else {"CANCELLED"}
        s.farm_status = "Farm: starting…"
        if not bpy.app.timers.is_registered(_poll):
            bpy.app.timers.register(_poll, first_interval=1.0)
        return {"FINISHED"}


CLASSES = (VEM_OT_render_farm,)
TIMERS = (_poll,)
