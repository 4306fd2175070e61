"""Evaluation of vem-lights: baselines, metrics, test sequences, the preview's numpy oracle and the
README's demo job. Tests and benchmarks import it; the add-on never does, and the extension zip
does not ship it (tests/test_core_without_bpy.py checks both).
"""
