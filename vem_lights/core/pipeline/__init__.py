"""Assembly of one frame's way from a source to lights, and the jobs that run it.

``settings``     the one set of defaults every entry point reads (panel, operators, CLI, Python).
``build``        sources and light pipelines made from a Settings.
``recording``    a recorded sequence (or a rig file) as a light pipeline: frames(start) → lights.
``bake_job``     collecting a pipeline's frames for a bake, with progress, cancel and resume.
``live_worker``  the live probe: capture → lights in a worker thread, read by the add-on's timer.
"""
