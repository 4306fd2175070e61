"""Batch renders of a baked rig on a farm: Dask distributed (``dask_farm`` client,
``plugin`` worker plugin that imports bpy once per worker process, ``tasks`` the work each
worker runs) and Flamenco (``flamenco/`` job type script and REST submission).

Nothing here imports bpy or Dask at import time: the CLI parses without them, and a worker
imports bpy only through the plugin."""
