"""What differs between the Blender releases the add-on supports (4.5 LTS to 5.3), in one place.

Every other module uses these names instead of testing bpy.app.version itself. The oldest
release is blender_version_min in blender_manifest.toml: the one scripts/blender_matrix.sh
passes (the bake writes layered actions, channelbags per slot, which 4.4 introduced).
"""
import os

import bpy

# EEVEE's engine id: 4.2 to 4.5 ship EEVEE Next under its own id, 5.0 took the old name back.
EEVEE = "BLENDER_EEVEE_NEXT" if bpy.app.version < (5, 0, 0) else "BLENDER_EEVEE"

# The add-on's root package: bl_ext.<repository>.vem_lights when installed as an extension.
_PACKAGE = __package__.rpartition(".")[0]


def user_folder(*parts, create=True):
    """A folder for what the add-on writes on its own (never the user's folders): the
    extension's user directory, or, when run as a plain add-on or module (development, the
    command line), the add-on's folder in Blender's user data files."""
    try:
        base = bpy.utils.extension_path_user(_PACKAGE, path="", create=create)
    except ValueError:   # not installed as an extension
        base = bpy.utils.user_resource("DATAFILES", path="vem_lights", create=create)
    path = os.path.join(base, *parts)
    if create:
        os.makedirs(path, exist_ok=True)
    return path
