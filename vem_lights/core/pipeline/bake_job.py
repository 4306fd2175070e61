"""Collecting a light pipeline's frames for a bake, in steps, with progress, cancel and resume.

    job = BakeJob(pipeline, checkpoint="shot.vemckpt.npz")
    job.resume()                 # picks up a checkpoint written by an earlier, stopped run
    for done, total in job.steps():
        ...                      # progress; job.cancel() stops after the current step
    arrays = job.result()        # core.rig_arrays.RigArrays of every frame collected

The checkpoint (an .npz written atomically every ``checkpoint_every_s`` seconds and when the
job stops) holds the frames collected so far and the pipeline's signature; resume() refuses a
checkpoint made by another pipeline. Bad frames are held (pipeline.py) and listed in
``errors``; they never stop the job.
"""
import json
import os
import time

from ..rig import arrays as rig_arrays


class BakeJob:
    def __init__(self, pipeline, checkpoint=None, step_frames=32, checkpoint_every_s=10.0, start=0,
                 count=None):
        self.pipeline = pipeline
        self.checkpoint = checkpoint
        self.step_frames = max(1, int(step_frames))
        self.checkpoint_every_s = float(checkpoint_every_s)
        self.start = int(start)
        total = len(pipeline)
        self.end = total if count is None else min(total, self.start + int(count))
        self.frames = []
        self.errors = {}
        self.cancelled = False
        self.resumed_from = None
        self._sig = json.dumps(pipeline.signature(), sort_keys=True, default=str)

    @property
    def total(self):
        return self.end - self.start

    @property
    def done(self):
        return len(self.frames)

    def resume(self):
        """Load the checkpoint if it belongs to this pipeline; returns the frames it restored."""
        if not self.checkpoint or not os.path.exists(self.checkpoint):
            return 0
        arr = rig_arrays.load_npz(self.checkpoint)
        if arr.source.get("signature") != self._sig or arr.source.get("start") != self.start:
            raise ValueError(f"{self.checkpoint}: checkpoint of a different bake "
                             f"(other source, light count or range); delete it to start over")
        self.frames = arr.frames()[: self.total]
        self.errors = dict(arr.errors)
        self.resumed_from = len(self.frames)
        return self.resumed_from

    def cancel(self):
        self.cancelled = True

    def steps(self):
        """Generator: collects up to step_frames frames per step, yields (done, total)."""
        it = self.pipeline.frames(self.start + len(self.frames))
        last_ckpt = time.monotonic()
        try:
            while self.done < self.total and not self.cancelled:
                for _ in range(min(self.step_frames, self.total - self.done)):
                    try:
                        idx, t, lights = next(it)
                    except StopIteration:
                        self.end = self.start + self.done
                        break
                    if "error" in lights.meta:
                        self.errors[int(idx)] = lights.meta["error"]
                    self.frames.append((idx, t, lights))
                if self.checkpoint and time.monotonic() - last_ckpt > self.checkpoint_every_s:
                    self.save_checkpoint()
                    last_ckpt = time.monotonic()
                yield self.done, self.total
        finally:
            if self.checkpoint and self.done < self.total:
                self.save_checkpoint()   # cancelled, failed or abandoned: keep the work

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
        rig_arrays.save_npz(self.checkpoint, arr)

    def discard_checkpoint(self):
        if self.checkpoint and os.path.exists(self.checkpoint):
            os.unlink(self.checkpoint)

    def result(self):
        return rig_arrays.from_frames(self.frames, self.pipeline.fps, self.pipeline.delay_frames,
                                      self.errors, {"pipeline": json.loads(self._sig)})
