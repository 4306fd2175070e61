"""The work a Dask worker runs: read a .blend's frame range (``probe``) and render one
chunk of frames (``render_chunk``), both on the worker's bpy thread (plugin.py)."""
import os
import time

from .frames import done_frames
from .plugin import NAME

TOPIC = "vem-farm-frame"   # one event per frame written, for the client's progress bar


def _plugin():
    from distributed import get_worker

    w = get_worker()
    p = w.plugins.get(NAME)
    if p is None:
        raise RuntimeError(f"worker {w.name}: the vem-lights bpy plugin is not registered")
    return w, p


def _open(blend):
    import bpy

    if not os.path.isfile(blend):
        raise ValueError(f"{blend}: no such file on worker host (the farm needs shared storage)")
    try:
        bpy.ops.wm.open_mainfile(filepath=blend, load_ui=False)
    except RuntimeError as exc:
        raise ValueError(f"{blend}: not a readable .blend ({str(exc).strip()})") from None
    return bpy.context.scene


def _probe(blend):
    from ..blender.render_frames import output_size

    scene = _open(blend)
    return {"frame_start": scene.frame_start, "frame_end": scene.frame_end, "size": output_size(scene),
            "camera": scene.camera.name if scene.camera else None, "scene": scene.name}


def probe(blend):
    _, p = _plugin()
    return {**p.run(_probe, blend), **p.info}


def _render_chunk(blend, frames, out_dir, opts, notify):
    from ..blender import render_frames

    t0, c0, p0 = time.perf_counter(), time.thread_time(), time.process_time()
    scene = _open(blend)
    render_frames.configure(scene, opts["engine"], opts["samples"], opts.get("res"),
                            threads=opts.get("threads", 0), blend=blend)
    size = render_frames.output_size(scene)
    open_s, open_cpu = time.perf_counter() - t0, time.thread_time() - c0
    # A rerun chunk (its worker died) or a rerun command skips what is already whole.
    skip = set(done_frames(out_dir, frames, size))
    times = []
    for f in frames:
        if f in skip:
            continue
        t1 = time.perf_counter()
        render_frames.render_frame(scene, f, out_dir)
        times.append((f, time.perf_counter() - t1))
        notify(f)
    return {"frames": list(frames), "rendered": [f for f, _ in times], "skipped": sorted(skip),
            "open_s": open_s, "open_cpu_s": open_cpu, "frame_s": [t for _, t in times],
            "size": size, "cpu_s": time.process_time() - p0}   # the worker process's CPU, render threads too


def render_chunk(blend, frames, out_dir, opts):
    w, p = _plugin()

    def notify(frame):   # from the bpy thread: hand the event to the worker's event loop
        w.loop.add_callback(w.log_event, TOPIC, {"frame": frame, "worker": w.name})

    t0 = time.perf_counter()
    rep = p.run(_render_chunk, blend, list(frames), out_dir, opts, notify)
    rep.update(worker=w.name, pid=os.getpid(), chunk_s=time.perf_counter() - t0,
               bpy_import_s=p.info.get("bpy_import_s"))
    return rep
