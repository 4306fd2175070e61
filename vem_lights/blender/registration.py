"""Registers the add-on's classes in one loop and removes them in reverse, with the Scene
property, handlers and timers, so that disabling leaves nothing behind."""
import bpy

from . import operators, panel, properties

classes = (
    properties.VEM_PG_settings,
    operators.VEM_OT_sample_image,
    panel.VEM_PT_main,
)

# Handlers and timers this add-on installs: (list in bpy.app.handlers, function). Filled by
# the parts that need them; unregister() removes every one of them.
handlers = []
timers = []


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.vem_lights = bpy.props.PointerProperty(type=properties.VEM_PG_settings)
    for handler_list, fn in handlers:
        if fn not in handler_list:
            handler_list.append(fn)


def unregister():
    for fn in list(timers):
        if bpy.app.timers.is_registered(fn):
            bpy.app.timers.unregister(fn)
    for handler_list, fn in handlers:
        while fn in handler_list:
            handler_list.remove(fn)
    if hasattr(bpy.types.Scene, "vem_lights"):
        del bpy.types.Scene.vem_lights
    for cls in reversed(classes):
        if getattr(cls, "is_registered", True):
            bpy.utils.unregister_class(cls)
