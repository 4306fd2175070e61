"""vem-lights: Blender sun-lamp rigs from captured HDR video environment maps.

Only register()/unregister() live here; the add-on's parts are in ``blender/`` and the
Blender-free core in ``core/``. Importing this package does not import bpy.
"""


def register():
    from .blender import registration

    registration.register()


def unregister():
    from .blender import registration

    registration.unregister()
    # Drop our submodules so a re-enable (or an updated install) loads fresh code.
    import sys

    for name in [m for m in sys.modules if m.startswith(__name__ + ".")]:
        del sys.modules[name]
