"""Camera calibration: geometric (cv2.fisheye from checkerboards), photometric (the paper's
log response from gray patches; Debevec/Robertson from brackets), and camera presets."""
