"""Temporal processing of per-frame lights (paper, Sections 3.3 and 4.3, and beyond):
filter presets and filter banks, clustering, tracking, the per-frame pipeline object."""
