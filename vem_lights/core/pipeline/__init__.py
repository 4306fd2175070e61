"""Assembly of one frame's way from a source to lights, and the jobs that run it.

``settings``     the one set of defaults every entry point reads (panel, operators, CLI, Python).
``build``        sources, temporal samplers and light streams made from a Settings.
``light_stream`` a source driven through a temporal sampler (or a rig file): frames(start) → lights.
``bake_job``     collecting a light stream's frames for a bake, with progress, cancel and resume.
``live_worker``  the live probe: capture → lights in a worker thread, read by the add-on's timer.
"""
