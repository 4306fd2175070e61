"""The Dask worker plugin: each worker process imports bpy once, on one thread of its own,
and every chunk the worker runs goes through that thread.

bpy keeps one open .blend per process, so two chunks must never run in it at once; a
single owning thread serialises them whatever ``--nthreads`` the worker was started with,
and it is the thread that imported bpy (Blender's state is not shared across threads)."""
import asyncio
import os
import time
from concurrent.futures import ThreadPoolExecutor

from distributed import WorkerPlugin

NAME = "vem-bpy"


def _import_bpy():
    t0, c0 = time.perf_counter(), time.thread_time()
    import bpy  # noqa: F401

    return {"bpy_import_s": time.perf_counter() - t0, "bpy_import_cpu_s": time.thread_time() - c0,
            "pid": os.getpid(), "blender": bpy.app.version_string}


class BpyWorkerPlugin(WorkerPlugin):
    """``render_threads``: Cycles threads per worker process (0: Blender's own choice, all
    cores; the embedded cluster sets cores / workers)."""

    name = NAME

    def __init__(self, render_threads=0):
        self.render_threads = int(render_threads)
        self.executor = None
        self.info = {}

    async def setup(self, worker):
        self.executor = ThreadPoolExecutor(1, thread_name_prefix="vem-bpy")
        self.info = await asyncio.wrap_future(self.executor.submit(_import_bpy))
        self.info["worker"] = worker.name

    def teardown(self, worker):
        if self.executor is not None:
            self.executor.shutdown(wait=False)

    def run(self, fn, *args):
        """Run fn(*args) on the bpy thread and wait for it (called from a task thread)."""
        return self.executor.submit(fn, *args).result()
