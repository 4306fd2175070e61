"""The Bake operator: a recording (or rig file) → keyframes on the lamp pool, with progress
(wm.progress), Esc to cancel (the work so far is kept in a checkpoint and a later Bake
resumes from it), and an atomic .blend save when it ends. In the background (``blender -b``)
it runs to the end in execute()."""
import bpy

from . import bake
from ..core.pipeline.build import make_pipeline
from .settings import from_scene


class VEM_OT_bake(bpy.types.Operator):
    """Bake the source recording into keyframes on the VEM Lights lamps (Esc cancels; Bake
    again resumes)"""
    bl_idname = "vem.bake"
    bl_label = "Bake Rig"
    # No UNDO: an undo step would copy millions of keys; Clear Lamps removes a bake.
    bl_options = {"REGISTER"}

    _timer = None
    _job = None
    _steps = None

    @classmethod
    def poll(cls, context):
        return context.scene is not None and not context.scene.vem_lights.live_running

    def _prepare(self, context):
        s = from_scene(context.scene)
        if not s.source_path:
            raise ValueError("set a source path (sequence or rig file) to bake")
        pipe = make_pipeline(s)
        ckpt = bake.checkpoint_path(s) if s.source_kind != "RIG" else None
        job = bake.make_job(pipe, s, checkpoint=ckpt, scene=context.scene)
        return s, job

    def execute(self, context):
        try:
            s, job = self._prepare(context)
            job.run()
            rep = bake.finish(context.scene, job, s)
        except (ValueError, OSError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self._report_done(context, rep)
        return {"FINISHED"}

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        try:
            self._s, self._job = self._prepare(context)
        except (ValueError, OSError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        if self._job.resumed_from:
            self.report({"INFO"}, f"resuming at frame {self._job.resumed_from} of {self._job.total}")
        self._steps = self._job.steps()
        wm = context.window_manager
        wm.progress_begin(0, max(1, self._job.total))
        self._timer = wm.event_timer_add(0.001, window=context.window)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def _end(self, context):
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()
        if self._steps is not None:
            self._steps.close()   # saves the checkpoint when unfinished
            self._steps = None

    def modal(self, context, event):
        if event.type == "ESC":
            self._job.cancel()
            done, total = self._job.done, self._job.total
            self._end(context)
            self.report({"WARNING"}, f"bake cancelled at frame {done} of {total}; Bake again to resume")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        try:
            done, total = next(self._steps)
            context.window_manager.progress_update(done)
            context.workspace.status_text_set(f"VEM bake: frame {done} / {total} (Esc to cancel)")
            return {"RUNNING_MODAL"}
        except StopIteration:
            pass
        except (ValueError, OSError) as exc:
            self._end(context)
            context.workspace.status_text_set(None)
            self.report({"ERROR"}, f"bake stopped: {exc}; Bake again to resume")
            return {"CANCELLED"}
        context.workspace.status_text_set(None)
        try:
            rep = bake.finish(context.scene, self._job, self._s)
        except (ValueError, OSError) as exc:
            self._end(context)
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self._end(context)
        self._report_done(context, rep)
        return {"FINISHED"}

    def _report_done(self, context, rep):
        msg = f"baked {rep['frames']} frames × {rep['lights']} lights"
        if rep.get("blend"):
            msg += f", saved {rep['blend']}"
        if rep.get("world"):
            msg += f"; {rep['world']}"
        context.scene.vem_lights.last_report = msg
        notes = rep.get("notes") or {}
        if notes:
            msg += f"; {len(notes)} frames with notes (first: {notes[min(notes)]})"
        if rep["bad_frames"]:
            first = rep["errors"][rep["bad_frames"][0]]
            self.report({"WARNING"}, f"{msg}; {len(rep['bad_frames'])} bad frames held (first: {first})")
        else:
            self.report({"INFO"}, msg)


CLASSES = (VEM_OT_bake,)
