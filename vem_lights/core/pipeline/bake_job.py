"""Collecting a light pipeline's frames for a bake, in steps, with progress, cancel and resume.

    job = BakeJob(pipeline, checkpoint="shot.vemckpt.npz")
    job.resume()                 # picks up a checkpoint written by an earlier, stopped run
    for done, total in job.steps():
        ...                      # progress; job.cancel() stops after the current step
    arrays = job.result()        # core.rig_arrays.RigArrays of every frame collected

The checkpoint (an .npz written atomically every ``checkpoint_every_s`` seconds and when the
job stops) holds the frames collected so far, the pipeline's signature and the pipeline's whole
temporal state at that frame (filter histories, tracked cells, source records: light_stream.py
``state()``, temporal/snapshot.py), so a resumed bake reads no frame twice and is bit-identical
to an uninterrupted one. resume() refuses a checkpoint made by another pipeline. A checkpoint
written after the pipeline itself failed mid-frame holds no state; resuming it replays the done
frames through the filter (exact, slower). Bad frames are held (light_stream.py) and listed in
``errors``, frames used with a remark (repaired pixels, all black) in ``notes``; neither stops
the job, but a bake in which every frame failed fails. ``preflight()`` finds an unwritable
checkpoint folder before the first frame is sampled.
"""
import json
import os
import time
import zipfile


from ..errors import SourceError
from ..rig import arrays as rig_arrays
from ..temporal import snapshot

_STATE = "state__"


def bake_checkpoint_path(output, source, cache_dir):
    """Where a bake keeps its checkpoint: beside its output file when it has one, else in
    ``cache_dir`` under a name unique to the source. Never beside the footage: it is only read."""
    import hashlib

    if output:
        folder, stem = os.path.dirname(os.path.abspath(output)), os.path.splitext(os.path.basename(output))[0]
    else:
        src = os.path.abspath(source or "vem")
        folder = cache_dir
        stem = f"{os.path.splitext(os.path.basename(src))[0]}-{hashlib.sha1(src.encode()).hexdigest()[:10]}"
    return os.path.join(folder, f".{stem.replace('#', '_')}.vem-bake.npz")


def check_writable(folder, what):
    """An OSError naming ``folder`` and ``what`` needs it, unless a file can be created there."""
    folder = os.path.abspath(folder or ".")
    probe = os.path.join(folder, f".vem-write-test-{os.getpid()}")
    above = folder
    while not os.path.exists(above) and os.path.dirname(above) != above:
        above = os.path.dirname(above)
    if not os.path.isdir(above):
        raise OSError(f"{folder}: not writable ({above} is a file, not a folder); the {what} goes "
                      "there — choose another folder")
    try:
        os.makedirs(folder, exist_ok=True)
        with open(probe, "w"):
            pass
        os.unlink(probe)
    except OSError as exc:
        raise OSError(f"{folder}: not writable ({exc.strerror or exc}); the {what} goes there — "
                      "choose another folder") from None


def check_output_file(path, what):
    """An OSError naming ``path`` unless a file can be written there: not a folder, and its
    folder writable (check_writable). Run before any frame is read, so no work is lost to it."""
    path = os.path.abspath(path or ".")
    if os.path.isdir(path):
        raise OSError(f"{path}: is a folder; the {what} needs a file name")
    check_writable(os.path.dirname(path), what)


class BakeJob:
    def __init__(self, pipeline, checkpoint=None, step_frames=32, checkpoint_every_s=10.0, start=0,
                 count=None):
        self.pipeline = pipeline
        self.checkpoint = checkpoint
        self.step_frames = max(1, int(step_frames))
        self.checkpoint_every_s = float(checkpoint_every_s)
        self.start = int(start)
        total = len(pipeline)
        if not 0 <= self.start < max(total, 1):
            raise ValueError(f"start {start}: the recording has {total} frames (0 … {total - 1})")
        if count is not None and int(count) < 1:
            raise ValueError(f"frame count {count}: must be at least 1")
        self.end = total if count is None else min(total, self.start + int(count))
        self.frames = []
        self.errors = {}
        self.notes = {}
        self.cancelled = False
        self.resumed_from = None
        self._consistent = True    # the pipeline's state matches the frames collected
        self._sig = json.dumps(pipeline.signature(), sort_keys=True, default=str)

    @property
    def total(self):
        return self.end - self.start

    @property
    def done(self):
        return len(self.frames)

    def preflight(self):
        """Raise OSError now if the checkpoint cannot be written (not after the first 10 s)."""
        if self.checkpoint:
            check_writable(os.path.dirname(os.path.abspath(self.checkpoint)), "bake checkpoint")

    def resume(self):
        """Load the checkpoint if it belongs to this pipeline; returns the frames it restored."""
        if not self.checkpoint or not os.path.exists(self.checkpoint):
            return 0
        try:
            arr, extra = rig_arrays.load_npz(self.checkpoint, extra=True)
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
            raise ValueError(f"{self.checkpoint}: unreadable bake checkpoint ({exc}); delete it "
                             "(or bake with --restart / Resume off) to start over") from None
        if arr.source.get("signature") != self._sig or arr.source.get("start") != self.start:
            raise ValueError(f"{self.checkpoint}: checkpoint of a different bake "
                             f"(other source, light count or range); delete it to start over")
        self.frames = arr.frames()[: self.total]
        self.errors = dict(arr.errors)
        self.notes = {int(k): v for k, v in arr.source.get("notes", {}).items()}
        tree = arr.source.get("state")
        if hasattr(self.pipeline, "restore_state") and self.frames:
            if tree is None:
                self._replay()
            else:
                st = snapshot.restore(tree, {k[len(_STATE):]: v for k, v in extra.items()
                                             if k.startswith(_STATE)})
                if int(st["next"]) != self.start + len(self.frames):
                    raise ValueError(f"{self.checkpoint}: its filter state is at frame {st['next']}, "
                                     f"its frames end at {self.start + len(self.frames)}; delete it to start over")
                self.pipeline.restore_state(st)
        self.resumed_from = len(self.frames)
        return self.resumed_from

    def _replay(self):
        """Bring the pipeline's state to the end of the restored frames by running them again."""
        it = self.pipeline.frames(self.start)
        for _ in range(len(self.frames)):
            next(it)
        st = self.pipeline.state()
        it.close()
        self.pipeline.restore_state(st)

    def cancel(self):
        """Stop after the frame being sampled (the checkpoint then holds a consistent state)."""
        self.cancelled = True

    def steps(self):
        """Generator: collects up to step_frames frames per step, yields (done, total)."""
        it = self.pipeline.frames(self.start + len(self.frames))
        last_ckpt = time.monotonic()
        try:
            while self.done < self.total and not self.cancelled:
                for _ in range(min(self.step_frames, self.total - self.done)):
                    if self.cancelled:
                        break
                    self._consistent = False
                    try:
                        idx, t, lights = next(it)
                    except StopIteration:
                        self._consistent = True
                        self.end = self.start + self.done
                        break
                    self._consistent = True
                    if "error" in lights.meta:
                        self.errors[int(idx)] = lights.meta["error"]
                    if "note" in lights.meta:
                        self.notes[int(idx)] = lights.meta["note"]
                    self.frames.append((idx, t, lights))
                if self.checkpoint and time.monotonic() - last_ckpt > self.checkpoint_every_s:
                    self.save_checkpoint()
                    last_ckpt = time.monotonic()
                if self.done >= self.total:
                    self._check_some_frame_usable()
                yield self.done, self.total
            if self.done >= self.total or self.end == self.start + self.done:
                self._check_some_frame_usable()
        finally:
            if self.checkpoint and self.done < self.total and self.done:
                self.save_checkpoint()   # cancelled, failed or abandoned: keep the work

    def _check_some_frame_usable(self):
        if self.frames and len(self.errors) >= len(self.frames):
            first = self.errors[min(self.errors)]
            raise SourceError(f"every one of the {len(self.frames)} frames failed, so nothing was baked "
                              f"(first: {first})")

    def run(self, progress=None):
        """Run every step; progress(done, total) after each. Returns result() (None if cancelled)."""
        for done, total in self.steps():
            if progress:
                progress(done, total)
        return None if self.cancelled else self.result()

    def save_checkpoint(self):
        arr = self.result()
        arr.source["signature"] = self._sig
        arr.source["start"] = self.start
        arr.source["notes"] = {str(k): v for k, v in self.notes.items()}
        extra = {}
        arr.source["state"] = None
        if hasattr(self.pipeline, "state") and self._consistent:
            tree, arrays = snapshot.capture(self.pipeline.state())
            arr.source["state"] = tree
            extra = {_STATE + k: v for k, v in arrays.items()}
        rig_arrays.save_npz(self.checkpoint, arr, extra=extra)

    def discard_checkpoint(self):
        if self.checkpoint and os.path.exists(self.checkpoint):
            os.unlink(self.checkpoint)

    def result(self):
        return rig_arrays.from_frames(self.frames, self.pipeline.fps, self.pipeline.delay_frames,
                                      self.errors, {"pipeline": json.loads(self._sig)})
