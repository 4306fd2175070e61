"""Acquisition (paper Section 5.1): frame sources, lens models, orientation and remap tables
to the sampler's 'latlong' / 'polar_hemi' maps.

  open_source.open_source(spec)   EXR/OIIO sequences and stills, cv2 video/devices/streams
  live_capture.LiveCapture        capture thread + drop-oldest queue, reconnects (no bpy)
  camera_models.*                 lat-long, polar, equidistant, equisolid, Kannala–Brandt,
                                  omnidir, mirror ball, angular map
  remap_table.RemapTable          built once per camera; apply(frame) per frame
"""
