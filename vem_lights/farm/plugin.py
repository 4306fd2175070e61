"""The Dask worker plugin: each worker process imports bpy once, on one thread of its own,
and every chunk the worker runs goes through that thread, whichever client registered the
plugin (a rerun re-registers it; the thread and the imported bpy stay).

bpy keeps one open .blend per process, so two chunks must never run in it at once; a
single owning thread serialises them whatever ``--nthreads`` the worker was started with,
and it is the thread that imported bpy (Blender's state is not shared across threads)."""
import asyncio
import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor

from distributed import WorkerPlugin

NAME = "vem-bpy"


_lock = threading.Lock()
_executor = None   # the process's one bpy thread: it outlives a re-registered plugin


def bpy_executor():
    global _executor
    with _lock:
        if _executor is None:
            _executor = ThreadPoolExecutor(1, thread_name_prefix="vem-bpy")
        return _executor


_imported = {}


def _import_bpy(quiet=False):
    """Import bpy (once per process; what it cost is kept for the reports). ``quiet``: send
    this process's stdout, where Blender logs every frame it saves, to /dev/null (the
    embedded cluster's workers share the terminal with the progress bar)."""
    if quiet and "quiet" not in _imported:
        fd = os.open(os.devnull, os.O_WRONLY)
        os.dup2(fd, 1)
        os.close(fd)
        _imported["quiet"] = True
    if "pid" not in _imported:
        t0, c0 = time.perf_counter(), time.thread_time()
        import bpy

        _imported.update(bpy_import_s=time.perf_counter() - t0, bpy_import_cpu_s=time.thread_time() - c0,
                         pid=os.getpid(), blender=bpy.app.version_string)
    return dict(_imported)


class BpyWorkerPlugin(WorkerPlugin):
    """``render_threads``: Cycles threads per worker process (0: Blender's own choice, all
    cores; the embedded cluster sets cores / workers)."""

    name = NAME

    def __init__(self, render_threads=0, quiet=False):
        self.render_threads = int(render_threads)
        self.quiet = bool(quiet)
        self.executor = None
        self.info = {}

    async def setup(self, worker):
        # Every client registers the plugin again; the bpy thread stays the same (Blender
        # takes the thread that imported it as its main thread).
        self.executor = bpy_executor()
        self.info = await asyncio.wrap_future(self.executor.submit(_import_bpy, self.quiet))
        self.info["worker"] = worker.name

    def run(self, fn, *args):
        """Run fn(*args) on the bpy thread and wait for it (called from a task thread)."""
        return self.executor.submit(fn, *args).result()
