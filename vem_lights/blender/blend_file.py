"""Opening a .blend a user named: Blender's own refusal (not a .blend, truncated, from a newer
Blender) becomes one ValueError naming the file and what was wrong, not a RuntimeError from
the operator."""
import os


def open_blend(path, what=".blend"):
    """Open ``path`` as the main file; ``what`` names its role in the message (--template…)."""
    import bpy

    path = os.path.abspath(path)
    if not os.path.isfile(path):
        raise ValueError(f"{what} {path}: no such file")
    try:
        bpy.ops.wm.open_mainfile(filepath=path, load_ui=False)
    except RuntimeError as exc:
        why = str(exc).strip().removeprefix("Error:").strip()
        raise ValueError(f"{what} {path}: not a readable .blend ({why})") from None
    return bpy.context.scene
