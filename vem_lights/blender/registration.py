"""Registers the add-on's classes in one loop and removes them in reverse, with the Scene
property, handlers, timers and menu entries, so that disabling leaves nothing behind."""
import bpy

from . import live, operators, operators_bake, operators_farm, operators_rig, panel, playback, properties
from . import preview

classes = (
    properties.VEM_PG_settings,
    *operators.CLASSES,
    *operators_bake.CLASSES,
    *operators_farm.CLASSES,
    *operators_rig.CLASSES,
    *panel.CLASSES,
    *preview.classes,
)

# Handlers and timers this add-on installs: (list in bpy.app.handlers, function). Filled by
# the parts that need them; unregister() removes every one of them.
handlers = [*playback.HANDLERS, *live.HANDLERS]
timers = [*live.TIMERS, *operators_farm.TIMERS]
menus = [*operators_rig.MENUS]


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.vem_lights = bpy.props.PointerProperty(type=properties.VEM_PG_settings)
    for handler_list, fn in handlers:
        if fn not in handler_list:
            handler_list.append(fn)
    for menu, fn in menus:
        menu.append(fn)


def unregister():
    live.stop()   # joins the worker thread and closes the device
    operators_farm.stop()
    for fn in list(timers):
        if bpy.app.timers.is_registered(fn):
            bpy.app.timers.unregister(fn)
    for handler_list, fn in handlers:
        while fn in handler_list:
            handler_list.remove(fn)
    for menu, fn in menus:
        menu.remove(fn)
    if hasattr(bpy.types.Scene, "vem_lights"):
        del bpy.types.Scene.vem_lights
    for cls in reversed(classes):
        if getattr(cls, "is_registered", True):
            bpy.utils.unregister_class(cls)
