"""The farm client: a baked rig's frames go out as contiguous chunks to Dask workers (a
scheduler the user names, or an embedded LocalCluster of worker processes sized to this
machine), land atomically in the output folder, and the report says which frames exist.

The .blend and the output folder must be at the same path on every worker (shared storage),
as on any render farm."""
import logging
import os
import time
import uuid

from . import frames as fr

BLEND_MAGIC = (b"BLENDER", b"\x28\xb5\x2f\xfd", b"\x1f\x8b")   # plain, zstd, gzip .blend


class FarmError(ValueError):
    """Bad input or an unusable farm, named in the message (CLI exit code 1)."""


def check_blend(blend):
    if not os.path.isfile(blend):
        raise FarmError(f"{blend}: no such file")
    with open(blend, "rb") as f:
        head = f.read(8)
    if not head.startswith(BLEND_MAGIC):
        raise FarmError(f"{blend}: not a .blend file (no BLENDER header)")


def check_out(out):
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as exc:
        raise FarmError(f"--out {out}: cannot create the output folder ({exc.strerror})") from None
    if not os.access(out, os.W_OK):
        raise FarmError(f"--out {out}: the output folder is not writable")


def local_workers(mem_per_worker=1.5 * 2**30):
    """Worker processes for the embedded cluster: one per core this process may use (each
    renders single-threaded, so per-chunk set-up overlaps others' rendering), fewer when
    memory would not hold one bpy per worker (``mem_per_worker``, a baked rig at HD)."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    try:
        import psutil

        by_mem = int(psutil.virtual_memory().available // mem_per_worker)
    except Exception:
        by_mem = cores
    return max(1, min(cores, by_mem))


class _Cluster:
    """Client on the named scheduler, or on an embedded LocalCluster (closed on exit)."""

    def __init__(self, scheduler, workers, connect_timeout):
        self.scheduler, self.workers, self.timeout = scheduler, workers, connect_timeout
        self.cluster = self.client = None

    def __enter__(self):
        from distributed import Client, LocalCluster

        if self.scheduler:
            try:
                self.client = Client(self.scheduler, timeout=self.timeout)
            except (OSError, TimeoutError) as exc:
                raise FarmError(f"--scheduler {self.scheduler}: unreachable "
                                f"({type(exc).__name__}: {str(exc).splitlines()[0][:200]})") from None
            try:
                self.client.wait_for_workers(1, timeout=self.timeout)
            except (TimeoutError, OSError):
                self.client.close()
                raise FarmError(f"--scheduler {self.scheduler}: no worker joined within "
                                f"{self.timeout:g} s") from None
        else:
            self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                        dashboard_address=None, silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
        return self.client

    def __exit__(self, *exc):
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def render(blend, out, frames="", chunk=10, scheduler="", workers=0, engine="cycles", samples=16,
           res=None, render_threads=0, connect_timeout=10.0, progress=None, log=None):
    """Render ``frames`` (spec string; '' = the scene range) of ``blend`` into ``out``.
    Returns a report: frames asked for, rendered now, skipped (already whole), missing,
    per-chunk timings and errors. ``progress(done, total)`` is called as frames land."""
    from . import plugin, tasks

    blend, out = os.path.abspath(blend), os.path.abspath(out)
    check_blend(blend)
    check_out(out)
    wanted = fr.parse_spec(frames)
    if chunk < 1:
        raise FarmError(f"--chunk {chunk}: must be at least 1")
    if not scheduler:
        workers = workers or local_workers()
        if not render_threads:
            cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
            render_threads = max(1, cores // workers)
    opts = {"engine": engine, "samples": samples, "res": res, "threads": render_threads}
    t_start = time.perf_counter()
    with _Cluster(scheduler, workers, connect_timeout) as client:
        client.register_plugin(plugin.BpyWorkerPlugin(render_threads, quiet=not scheduler), name=plugin.NAME)
        try:
            info = client.submit(tasks.probe, blend, pure=False).result()
        except ValueError as exc:
            raise FarmError(str(exc)) from None
        lo, hi = info["frame_start"], info["frame_end"]
        if wanted is None:
            wanted = list(range(lo, hi + 1))
        outside = [f for f in wanted if f < lo or f > hi]
        if outside:
            raise FarmError(f"--frames {frames}: frame{'s' if len(outside) > 1 else ''} "
                            f"{fr.format_ranges(outside)} outside scene {info['scene']!r} of {blend} "
                            f"(frames {lo}-{hi})")
        if info["camera"] is None:
            raise FarmError(f"{blend}: scene {info['scene']!r} has no camera to render from")
        size = _size(res, info)
        already = fr.done_frames(out, wanted, size)
        todo = set(wanted) - set(already)
        chunks = fr.chunk_frames(sorted(todo), chunk)
        done = set()
        total = len(wanted)
        if progress:
            progress(len(already), total)

        def on_frame(event):
            _, msg = event
            if msg.get("frame") in todo and msg["frame"] not in done:
                done.add(msg["frame"])
                if progress:
                    progress(len(already) + len(done), total)

        client.subscribe_topic(tasks.TOPIC, on_frame)
        run = uuid.uuid4().hex[:8]
        futures = [client.submit(tasks.render_chunk, blend, c, out, opts, pure=False,
                                 key=f"vem-chunk-{c[0]}-{c[-1]}-{run}") for c in chunks]
        reports, errors = _collect(futures, done, lambda: progress and progress(len(already) + len(done), total))
        client.unsubscribe_topic(tasks.TOPIC)
        wall = time.perf_counter() - t_start
        n_workers = len(client.scheduler_info()["workers"])
    fr.remove_partials(out)
    whole = set(fr.done_frames(out, wanted, size))
    missing = [f for f in wanted if f not in whole]
    return {"blend": blend, "out": out, "frames": wanted, "skipped": already,
            "rendered": sorted(done), "missing": missing, "errors": errors,
            "chunks": reports, "wall_s": wall, "workers": n_workers, "size": size,
            "probe": info}


def _collect(futures, done, tick):
    """Wait for every chunk; returns (reports, errors by key). Polls the futures' states rather
    than as_completed: a chunk whose worker dies after finishing, before its result was read,
    is recomputed by the scheduler (and finds its frames whole), and polling simply sees it
    finish again. Each result is released as soon as it is read so no dead worker holds one."""
    pending = dict((f.key, f) for f in futures)
    reports, errors = [], {}
    while pending:
        for key, fut in list(pending.items()):
            if fut.status not in ("finished", "error", "cancelled"):
                continue
            del pending[key]
            try:
                rep = fut.result()
            except Exception as exc:   # the chunk failed, or its worker died too often
                errors[key] = "cancelled" if fut.status == "cancelled" else f"{type(exc).__name__}: {exc}"
                if isinstance(exc, OSError) and "is full" in str(exc):
                    for other in pending.values():
                        other.cancel()
                continue
            finally:
                fut.release()
            reports.append(rep)
            for f in rep["rendered"]:
                if f not in done:
                    done.add(f)
                    tick()
        if pending:
            time.sleep(0.1)
    return reports, errors


def _size(res, info):
    """The size a whole frame must have: --res, or the file's own (read by a worker)."""
    from ..blender.render_frames import parse_res

    return parse_res(res) or tuple(info["size"])
