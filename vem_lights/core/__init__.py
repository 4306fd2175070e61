"""Blender-free core of vem-lights: maps, sampling, temporal filtering, rig formats.

Nothing in this package imports ``bpy`` (tests/test_core_without_bpy.py enforces it).
"""
