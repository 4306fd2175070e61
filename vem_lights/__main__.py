"""``python -m vem_lights …`` — the command-line entry (see ``vem_lights/cli/__init__.py``).
Also runs as ``blender -b -P vem_lights/__main__.py -- bake …`` (no package context there)."""
import sys

if __package__:
    from .cli import main
else:
    import os

    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    from vem_lights.cli import main

# Guarded: the farm's embedded cluster starts worker processes that import the main module.
if __name__ == "__main__":
    sys.exit(main())
