"""The README's main job (vem_eval/demo_job.py) in parts: its sequence and the floor of that
sequence (sequence.py), the temporal figures of the default against the paper's configuration
(flicker.py), the Cycles render of the world against the rig (compare.py, bpy), and the output
folder's charts and one-page summary (report.py)."""
