"""The preview shaders' interfaces as plain data (no bpy, no GL), one description for two hosts.

``blender/preview/shaders.py`` builds each shader from a GPUShaderCreateInfo; the standalone
harness (``benchmarks/gpu_harness``) compiles the same .glsl files with plain OpenGL and needs
the declarations that create-info generates. Both follow this table: a test
(tests/blender/test_preview_harness.py) records the create-info calls of shaders.py and compares them
with it, so the two cannot drift apart.

Per shader: vertex_in [(type, name)] at locations 0…; push_constants [(type, name)] (plain
uniforms); typedef [.glsl files] (struct definitions, both stages); uniform_bufs
[(slot, struct type, instance name)] (std140); samplers [(slot, type, name)]; vertex_out
(interface name, [(type, name)] smooth) or None; fragment_out [(slot, type, name)];
vertex_source / fragment_source [.glsl files, concatenated in order].
"""

MAIN_ATTRS = (("VEC3", "pos"), ("VEC3", "nrm"), ("VEC3", "kd"), ("VEC3", "ks"), ("VEC3", "gloss"))
MAIN_SAMPLERS = (("FLOAT_2D", "lut_h"), ("FLOAT_2D", "lut_l"), ("FLOAT_2D", "tex_h"),
                 ("FLOAT_2D", "tex_l"), ("FLOAT_2D", "shadow_dirs"), ("DEPTH_2D", "atlas"),
                 ("FLOAT_2D", "albedo_lut"))

SHADERS = {
    "shadow": dict(
        vertex_in=[("VEC3", "pos")],
        push_constants=[("MAT4", "shadow_proj"), ("VEC3", "light_dir"), ("VEC3", "scene_centre"),
                        ("FLOAT", "scene_radius")],
        typedef=[], uniform_bufs=[], samplers=[], vertex_out=None,
        fragment_out=[(0, "VEC4", "frag")],
        vertex_source=["shadow_common.glsl", "shadow_vert.glsl"],
        fragment_source=["shadow_frag.glsl"]),
    "main": dict(
        vertex_in=list(MAIN_ATTRS),
        push_constants=[],
        typedef=["params.glsl"],
        uniform_bufs=[(0, "VemParams", "vem")],
        samplers=[(slot, typ, name) for slot, (typ, name) in enumerate(MAIN_SAMPLERS)],
        vertex_out=("vem_main_iface", [("VEC3", "v_pos"), ("VEC3", "v_nrm"), ("VEC3", "v_kd"),
                                       ("VEC3", "v_ks"), ("VEC3", "v_gloss")]),
        fragment_out=[(0, "VEC4", "frag")],
        vertex_source=["main_vert.glsl"],
        fragment_source=["regions.glsl", "shadow_common.glsl", "main_frag.glsl"]),
    "tonemap": dict(
        vertex_in=[("VEC2", "pos")],
        push_constants=[("FLOAT", "lavg"), ("FLOAT", "key"), ("FLOAT", "white")],
        typedef=[], uniform_bufs=[],
        samplers=[(0, "FLOAT_2D", "hdr")],
        vertex_out=None,
        fragment_out=[(0, "VEC4", "frag")],
        vertex_source=["tonemap_vert.glsl"],
        fragment_source=["tonemap_frag.glsl"]),
    "background": dict(
        vertex_in=[("VEC2", "pos")],
        push_constants=[("MAT4", "inv_view_proj"), ("VEC2", "size"), ("VEC4", "tint")],
        typedef=[], uniform_bufs=[],
        samplers=[(0, "FLOAT_2D", "env")],
        vertex_out=None,
        fragment_out=[(0, "VEC4", "frag")],
        vertex_source=["tonemap_vert.glsl"],
        fragment_source=["background_frag.glsl"]),
}

GLSL_TYPE = {"FLOAT": "float", "VEC2": "vec2", "VEC3": "vec3", "VEC4": "vec4", "MAT4": "mat4",
             "INT": "int", "IVEC4": "ivec4"}
# Blender's GL backend declares a DEPTH_2D sampler as sampler2D (no compare mode), as here.
GLSL_SAMPLER = {"FLOAT_2D": "sampler2D", "DEPTH_2D": "sampler2D"}


def block_name(instance):
    """Name of the GLSL uniform block that holds the struct instance (for binding it)."""
    return f"{instance}_block"


def declarations(shader, stage, version="330 core"):
    """GLSL text that create-info would put in front of a stage's sources ("vertex"/"fragment"),
    for a plain OpenGL compiler: version, inputs, uniforms, blocks, samplers, interface, outputs.
    The typedef sources are not included (they are files: the caller prepends them)."""
    s = SHADERS[shader]
    out = [f"#version {version}"]
    if stage == "vertex":
        out += [f"layout(location = {k}) in {GLSL_TYPE[t]} {n};" for k, (t, n) in enumerate(s["vertex_in"])]
    return "\n".join(out) + "\n"


def resources(shader):
    """GLSL declarations shared by both stages (after the typedef sources): push constants,
    uniform blocks, samplers."""
    s = SHADERS[shader]
    out = [f"uniform {GLSL_TYPE[t]} {n};" for t, n in s["push_constants"]]
    out += [f"layout(std140) uniform {block_name(n)} {{ {t} {n}; }};" for _, t, n in s["uniform_bufs"]]
    out += [f"uniform {GLSL_SAMPLER[t]} {n};" for _, t, n in s["samplers"]]
    return "\n".join(out) + "\n"


def stage_io(shader, stage):
    """GLSL declarations of a stage's interface variables and fragment outputs."""
    s = SHADERS[shader]
    out = []
    if s["vertex_out"] is not None:
        q = "out" if stage == "vertex" else "in"
        out += [f"smooth {q} {GLSL_TYPE[t]} {n};" for t, n in s["vertex_out"][1]]
    if stage == "fragment":
        out += [f"layout(location = {k}) out {GLSL_TYPE[t]} {n};" for k, t, n in s["fragment_out"]]
    return "\n".join(out) + "\n"


def stage_source(shader, stage, read, version="330 core"):
    """Full GLSL of one stage: declarations, typedef files, resources, interface, then the stage's
    .glsl files; read(name) returns a file's text (as shaders.glsl does, with a marker line)."""
    s = SHADERS[shader]
    files = s["vertex_source"] if stage == "vertex" else s["fragment_source"]
    parts = [declarations(shader, stage, version)]
    parts += [read(f) for f in s["typedef"]]
    parts += [resources(shader), stage_io(shader, stage)]
    parts += [read(f) for f in files]
    return "\n".join(parts)
