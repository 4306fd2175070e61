"""Turning one environment-map frame into directional lights (paper, Section 3)."""
