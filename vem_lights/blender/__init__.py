"""Everything of vem-lights that touches Blender (bpy, gpu). Registered by registration.py."""
