"""The preview's test oracle: a numpy rasteriser and reference renderer with the GLSL engine's
semantics (paper Sections 4.1, 4.2, 5.2), and the parser that checks the shaders' interface."""
