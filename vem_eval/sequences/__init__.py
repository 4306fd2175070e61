"""Test sequences of moving environment maps with their ground truth."""
from .sequence import Sequence, load_base_map
from .generators import (camera_pan, camera_shake, changing_light_count, fluorescent_flicker,
                         light_switched_on, setting_sun)

__all__ = ["Sequence", "load_base_map", "camera_pan", "camera_shake", "changing_light_count",
           "fluorescent_flicker", "light_switched_on", "setting_sun"]
