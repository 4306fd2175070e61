"""Flamenco 3: the job type script shipped with the add-on (vem_lights_rig_render.js, to be
copied into the Manager's ``scripts`` folder) and its submission over the REST API."""
import os

JOB_TYPE_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "vem_lights_rig_render.js")
# Flamenco names a job type after its script's file name, underscores as dashes.
JOB_TYPE_NAME = os.path.splitext(os.path.basename(JOB_TYPE_FILE))[0].replace("_", "-")
