"""The light rig: its file formats and the numbers a Blender Sun lamp is given.

``format``      the rig JSON (docs/rig-format.md): read, validate, write.
``arrays``      a whole rig as (frames × lights) arrays, and its .npz checkpoint form.
``usd``         UsdLux DistantLight export/import of a rig's lamps.
``sun_params``  a light's direction, rgb and solid angle → a Sun lamp's rotation, colour,
                strength and angle.
``timing``      VEM frames ↔ scene frames: frame-rate conversion, start offset, filter delay.
"""
