"""Submitting a baked rig render to a Flamenco Manager (REST API v3): read the job type
(``GET /api/v3/jobs/type/{name}``) for its etag and settings, then ``POST /api/v3/jobs``.
Standard library only (urllib): nothing to install in Blender for it."""
import getpass
import json
import os
import sys
import urllib.error
import urllib.request

from . import JOB_TYPE_FILE, JOB_TYPE_NAME


class FlamencoError(ValueError):
    """The manager could not be reached, lacks the job type, or refused the job (named)."""


def _platform():
    return {"win32": "windows", "darwin": "darwin"}.get(sys.platform, "linux" if sys.platform.startswith("linux") else sys.platform)


def _request(method, url, body=None, timeout=10.0):
    data = json.dumps(body).encode() if body is not None else None
    req = urllib.request.Request(url, data=data, method=method,
                                 headers={"Accept": "application/json",
                                          **({"Content-Type": "application/json"} if data else {})})
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            raw = r.read()
            return r.status, (json.loads(raw) if raw else {})
    except urllib.error.HTTPError as exc:
        raw = exc.read()
        try:
            payload = json.loads(raw) if raw else {}
        except ValueError:
            payload = {"message": raw.decode(errors="replace")[:300]}
        return exc.code, payload
    except (urllib.error.URLError, OSError, ValueError) as exc:
        reason = getattr(exc, "reason", exc)
        raise FlamencoError(f"--manager {url.split('/api/')[0]}: unreachable ({reason})") from None


def job_settings(blend, frames, chunk, out, engine="cycles", samples=16, res=None):
    from ...blender.render_frames import ENGINES, parse_res

    w, h = parse_res(res) or (0, 0)
    return {"frames": frames, "chunk_size": int(chunk), "render_output_root": out,
            "blendfile": blend, "engine": ENGINES[engine], "samples": int(samples),
            "resolution_x": w, "resolution_y": h}


def submit(blend, manager, frames, chunk=10, out="", engine="cycles", samples=16, res=None,
           name="", priority=50, timeout=10.0, job_type=JOB_TYPE_NAME):
    """Post the job; returns the Manager's Job (id, status, …). Raises FlamencoError."""
    from ..frames import parse_spec

    blend = os.path.abspath(blend)
    if not os.path.isfile(blend):
        raise FlamencoError(f"{blend}: no such file")
    if not frames:
        raise FlamencoError("--frames: required for Flamenco (e.g. 1-240)")
    parse_spec(frames)          # the same frame syntax as the Dask farm; a bad one fails here
    if not out:
        raise FlamencoError("--out: the output folder as the Flamenco workers see it")
    base = manager.rstrip("/")
    if not base.startswith(("http://", "https://")):
        raise FlamencoError(f"--manager {manager}: expected an http:// or https:// URL")
    status, jt = _request("GET", f"{base}/api/v3/jobs/type/{job_type}", timeout=timeout)
    if status == 404 or (status == 200 and not jt.get("etag")):
        raise FlamencoError(f"--manager {base}: has no job type {job_type!r}; copy {JOB_TYPE_FILE} "
                            f"into the 'scripts' folder next to flamenco-manager and restart it")
    if status != 200:
        raise FlamencoError(f"--manager {base}: job type {job_type!r}: HTTP {status} {jt.get('message', '')}")
    settings = job_settings(blend, frames, chunk, out, engine, samples, res)
    known = {s["key"] for s in jt.get("settings", [])}
    unknown = sorted(set(settings) - known)
    if unknown:
        raise FlamencoError(f"--manager {base}: its job type {job_type!r} has no setting(s) {unknown}; "
                            f"install this add-on's {os.path.basename(JOB_TYPE_FILE)} there")
    body = {"name": name or os.path.splitext(os.path.basename(blend))[0],
            "type": job_type, "type_etag": jt["etag"], "priority": int(priority),
            "submitter_platform": _platform(), "settings": settings,
            "metadata": {"user.name": getpass.getuser(), "submitter": "vem_lights farm submit-flamenco"}}
    status, job = _request("POST", f"{base}/api/v3/jobs", body, timeout=timeout)
    if status == 412:
        raise FlamencoError(f"--manager {base}: the job type {job_type!r} changed while submitting "
                            f"(etag mismatch); submit again")
    if status != 200:
        raise FlamencoError(f"--manager {base}: job refused: HTTP {status} {job.get('message', '')}")
    return job
