"""The world shows the map the lamps describe (Settings.world_map), in live mode and in bakes.

The world is an Environment Texture (world_reflections.set_world_image: node "VEM Environment")
seen by camera rays, and by glossy and transmission rays with Reflections from the World;
diffuse and volume rays never see it, so the lamps stay the only light on diffuse surfaces (no
light counted twice; world_reflections.visibility). The lamps' Rotation turns the world too
(a Mapping node, "VEM Rotation").

Bake: the texture plays the recording itself, an image sequence or a movie (Blender reads the
files; nothing is written). Its ImageUser frame offset is keyed once per scene frame (action
"VEM World", constant keys), so at scene frame f it shows the recording position the lamps at f
describe: frame-rate conversion, start offset and the filter's delay included, a bad or missing
frame replaced by the last good one (core/rig/world_frames.py). Maps that are not the files
themselves (a camera image remapped by its calibration preset, a polar hemisphere) are written
once as a half-float EXR sequence (core/pipeline/world_cache.py) in a folder beside the .blend
(the add-on's user folder for an unsaved file), reused by a rerun, and played the same way
(Settings.world_map_remapped; off: the world is left as it was).

Live: the timer writes the map that came with the lights (core/pipeline/map_ring.py: the input
the filter's delay back) into the image "VEM Live Map": one float buffer kept between frames,
``pixels.foreach_set`` and ``update()``; the image's ``vem_generation`` counts the writes, so
the VEM Preview engine knows its background texture is stale.
"""
import os

import bpy
import numpy as np

from ..core.rig import world_frames
from . import world_reflections

LIVE_IMAGE = "VEM Live Map"
ACTION = "VEM World"
ROTATION = "VEM Rotation"
GENERATION = "vem_generation"


def _nodes(scene, image, rotation=0.0):
    """The world's VEM Environment node showing ``image`` with the lamps' rotation."""
    env = world_reflections.set_world_image(scene, image)
    scene.world[world_reflections.MARK] = True
    nt = scene.world.node_tree
    mp = nt.nodes.get(ROTATION)
    if mp is None:
        mp = nt.nodes.new("ShaderNodeMapping")
        mp.name = ROTATION
        tc = nt.nodes.new("ShaderNodeTexCoord")
        nt.links.new(tc.outputs["Generated"], mp.inputs["Vector"])
    if not env.inputs["Vector"].links:
        nt.links.new(mp.outputs["Vector"], env.inputs["Vector"])
    # The lamps' azimuths are φ + rotation: the map is looked up at the direction turned back.
    mp.inputs["Rotation"].default_value = (0.0, 0.0, -float(rotation))
    return env


def remove_animation(scene):
    """Drop the bake's keyed frame offsets (live mode writes the image itself)."""
    w = scene.world
    nt = w.node_tree if w is not None else None
    if nt is not None and nt.animation_data is not None:
        nt.animation_data_clear()
    act = bpy.data.actions.get(ACTION)
    if act is not None and act.users == 0:
        bpy.data.actions.remove(act)


# -- live ------------------------------------------------------------------------------------

class LiveWorld:
    """The live world image of one session: ``show(scene, rgb)`` per lamp update."""

    def __init__(self, layout="latlong", rotation=0.0):
        self.layout, self.rotation = layout, float(rotation)
        self.pixels = world_frames.WorldPixels()
        self._image_name = None
        self.shown = None       # map_frame of the map on screen

    def _image(self, scene, w, h):
        img = bpy.data.images.get(self._image_name) if self._image_name else None
        if img is None:
            img = bpy.data.images.get(LIVE_IMAGE)
        if img is None or img.source != "GENERATED":
            img = bpy.data.images.new(LIVE_IMAGE, w, h, float_buffer=True, alpha=False)
        elif tuple(img.size) != (w, h):
            img.scale(w, h)
        self._image_name = img.name
        env = scene.world.node_tree.nodes.get(world_reflections.NODE) if scene.world else None
        if env is None or env.image != img:
            _nodes(scene, img, self.rotation)
            remove_animation(scene)
            world_reflections.visibility(scene)
        return img

    def show(self, scene, rgb, frame=None):
        """Write one map (H, W, 3) into the world image; False (nothing written) for anything
        that is not a map (a source delivering something else)."""
        if not isinstance(rgb, np.ndarray) or rgb.ndim != 3 or rgb.shape[2] != 3:
            return False
        w, h = world_frames.WorldPixels.image_size(rgb.shape, self.layout)
        img = self._image(scene, w, h)
        img.pixels.foreach_set(self.pixels.fill(rgb, self.layout))
        img.update()
        img[GENERATION] = int(img.get(GENERATION, 0)) + 1
        self.shown = frame
        return True


# -- bake ------------------------------------------------------------------------------------

def _recording(s):
    """(kind, Blender path, first number, count) of the recording the bake read, or (None, why)."""
    from ..core.acquisition.file_sequence import FileSequence
    from ..core.acquisition.open_source import StillImage
    from ..core.acquisition.video_source import VideoSource
    from ..core.pipeline.build import make_source

    if s.source_kind == "RIG" or s.source_path.lower().endswith(".json"):
        return None, "a rig file holds no maps"
    remapped = s.calibration not in ("", "NONE") or s.projection != "latlong"
    if remapped and not s.world_map_remapped:
        return None, ("the maps are not the files (a camera remap or a polar hemisphere) and "
                      "World Shows Remapped Maps is off")
    src = make_source(s)
    try:
        if remapped:
            return "REMAP", _cache_folder(s, src), 1, len(src)
        if isinstance(src, FileSequence):
            return "SEQUENCE", src.files[0][1], src.first, len(src)
        if isinstance(src, VideoSource):
            return "MOVIE", str(src.target), 1, len(src)     # a movie's first frame is number 1
        if isinstance(src, StillImage):
            return "FILE", src.path, 0, 1
        return None, f"Blender cannot play a {type(src).__name__}"
    finally:
        close = getattr(src, "close", None)
        if close is not None:
            close()


def _cache_folder(s, src):
    """Where the remapped maps of this recording go: vem_world_maps/<key> beside the .blend
    (or the bake's .blend), the add-on's user folder when the file was never saved."""
    from ..core.pipeline import world_cache
    from . import compat

    files = [f[1] if isinstance(f, tuple) else f for f in getattr(src, "files", ())]
    key = world_cache.cache_key(s, files or [s.source_path])
    blend = bpy.data.filepath or s.bake_blend_path
    base = os.path.join(os.path.dirname(blend), "vem_world_maps") if blend else compat.user_folder("world_maps")
    return os.path.join(base, key)


def _fcurve_constant(nt, path, x, y):
    """Keys (x, y) on the node tree's property ``path``, constant, in action ACTION (layered)."""
    act = bpy.data.actions.new(ACTION)
    strip = act.layers.new("VEM").strips.new(type="KEYFRAME")
    slot = act.slots.new(id_type="NODETREE", name=nt.name)
    fc = strip.channelbag(slot, ensure=True).fcurves.new(path, index=0)
    n = len(x)
    kp = fc.keyframe_points
    kp.add(n)
    co = np.empty(2 * n, dtype=np.float32)
    co[0::2], co[1::2] = x, y
    kp.foreach_set("co", co)
    kp.foreach_set("handle_left", co)
    kp.foreach_set("handle_right", co)
    kp.foreach_set("interpolation", np.zeros(n, dtype=np.int32))   # CONSTANT
    ad = nt.animation_data_create()
    ad.action = act
    ad.action_slot = slot
    return act


def follow_recording(scene, s, arr, frame_start):
    """Make the world play the recording of a finished bake (RigArrays ``arr``, keys from scene
    frame ``frame_start``) over the scene's frame range. Returns one line for the report."""
    from .settings import scene_fps

    rec = _recording(s)
    if rec[0] is None:
        return f"world unchanged: {rec[1]}"
    kind, path, first, count = rec
    f0, f1 = int(scene.frame_start), int(scene.frame_end)
    frames = np.arange(f0, f1 + 1)
    if kind != "FILE":
        # rows of the bake (a bake may start inside the recording: arr.index holds the positions)
        index = np.asarray(arr.index, dtype=np.int64)
        bad_rows = [i for i, k in enumerate(index) if int(k) in arr.errors]
        rows = world_frames.world_positions(frames, scene_fps(scene), arr.fps, len(arr), frame_start,
                                            s.time_offset, arr.delay_frames, s.compensate_delay,
                                            s.frame_mapping, bad_rows)
        pos = index[rows]
        if pos.max() >= count:
            raise ValueError(f"{path}: the bake reaches position {int(pos.max())}, past the recording's "
                             f"{count} frames (did the files change since the bake read them?)")
    note = ""
    if kind == "REMAP":
        from ..core.pipeline.build import make_source
        from ..core.pipeline.world_cache import prune_stale, write_maps

        src = make_source(s)
        try:
            path, written, mb = write_maps(src, pos, path, s.projection, source_path=s.source_path)
        finally:
            close = getattr(src, "close", None)
            if close is not None:
                close()
        kind = "SEQUENCE"
        stale = prune_stale(os.path.dirname(path), s.source_path)
        note = (f", remapped maps in {os.path.dirname(path)}: {written} written, {mb:.2f} MB"
                + (f", {len(stale)} older set{'s' * (len(stale) > 1)} of this recording removed" if stale else ""))
    remove_animation(scene)
    img = bpy.data.images.load(path, check_existing=True)
    if kind != "FILE":
        img.source = kind
        img.reload()
    env = _nodes(scene, img, s.rotation_offset)
    world_reflections.visibility(scene)
    if kind == "FILE":
        return f"world shows {os.path.basename(path)}"
    iu = env.image_user
    iu.frame_start = f0
    iu.frame_duration = f1 - f0 + 1
    iu.use_cyclic = False
    iu.use_auto_refresh = True
    # Blender shows number (f − frame_start + 1) + offset at scene frame f (in range).
    offset = (first + pos) - (frames - f0 + 1)
    iu.frame_offset = int(offset[0])
    _fcurve_constant(scene.world.node_tree, iu.path_from_id("frame_offset"), frames, offset)
    held = len(bad_rows)
    return (f"world plays {os.path.basename(path)} ({kind.lower()}, frames {f0}–{f1}"
            + (f", {held} bad frames held" if held else "") + note + ")")
