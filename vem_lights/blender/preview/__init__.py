"""The realtime preview render engine ("VEM Preview"): gpu-module passes and their .glsl files.
Registered through ``classes`` below (listed in blender/registration.py)."""
from .engine import VEM_RE_preview
from .panel import VEM_PT_preview
from .properties import VEM_PG_preview

classes = (VEM_PG_preview, VEM_RE_preview, VEM_PT_preview)
