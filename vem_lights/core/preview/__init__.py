"""Numpy side of the realtime preview (paper Sections 4.1, 4.2, 5.2), no bpy.

The angular-region tables, cube-map LUT, light sets H/L, shadow projection and tone-mapping
statistics built here are uploaded as-is by the GLSL renderer (``vem_lights/blender/preview``),
and the reference renderer (``render.render_reference``) is the test oracle for its images.
"""
