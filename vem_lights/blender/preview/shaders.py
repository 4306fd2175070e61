"""Builds the preview's GPU shaders from the .glsl files next to this module (loaded by path)."""
import os

import gpu

SHADER_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "shaders")


def glsl(*names):
    """Concatenated text of shaders/<name> files, in order."""
    out = []
    for name in names:
        with open(os.path.join(SHADER_DIR, name), encoding="utf-8") as f:
            out.append(f"/* ---- {name} ---- */\n" + f.read())
    return "\n".join(out)


def _iface(name, smooth):
    iface = gpu.types.GPUStageInterfaceInfo(name)
    for typ, var in smooth:
        iface.smooth(typ, var)
    return iface


def shadow_shader():
    info = gpu.types.GPUShaderCreateInfo()
    info.vertex_in(0, "VEC3", "pos")
    info.push_constant("MAT4", "shadow_proj")
    info.push_constant("VEC3", "light_dir")
    info.push_constant("VEC3", "scene_centre")
    info.push_constant("FLOAT", "scene_radius")
    info.fragment_out(0, "VEC4", "frag")
    info.vertex_source(glsl("shadow_common.glsl", "shadow_vert.glsl"))
    info.fragment_source(glsl("shadow_frag.glsl"))
    return gpu.shader.create_from_info(info)


MAIN_ATTRS = (("VEC3", "pos"), ("VEC3", "nrm"), ("VEC3", "kd"), ("VEC3", "ks"), ("VEC3", "gloss"))
MAIN_SAMPLERS = (("FLOAT_2D", "lut_h"), ("FLOAT_2D", "lut_l"), ("FLOAT_2D", "tex_h"),
                 ("FLOAT_2D", "tex_l"), ("FLOAT_2D", "shadow_dirs"), ("DEPTH_2D", "atlas"),
                 ("FLOAT_2D", "albedo_lut"))


def main_shader():
    info = gpu.types.GPUShaderCreateInfo()
    for k, (typ, name) in enumerate(MAIN_ATTRS):
        info.vertex_in(k, typ, name)
    info.vertex_out(_iface("vem_main_iface", [("VEC3", "v_pos"), ("VEC3", "v_nrm"), ("VEC3", "v_kd"),
                                              ("VEC3", "v_ks"), ("VEC3", "v_gloss")]))
    info.typedef_source(glsl("params.glsl"))
    info.uniform_buf(0, "VemParams", "vem")
    for slot, (typ, name) in enumerate(MAIN_SAMPLERS):
        info.sampler(slot, typ, name)
    info.fragment_out(0, "VEC4", "frag")
    info.vertex_source(glsl("main_vert.glsl"))
    info.fragment_source(glsl("regions.glsl", "shadow_common.glsl", "main_frag.glsl"))
    return gpu.shader.create_from_info(info)


def tonemap_shader():
    info = gpu.types.GPUShaderCreateInfo()
    info.vertex_in(0, "VEC2", "pos")
    info.push_constant("FLOAT", "lavg")
    info.push_constant("FLOAT", "key")
    info.push_constant("FLOAT", "white")
    info.sampler(0, "FLOAT_2D", "hdr")
    info.fragment_out(0, "VEC4", "frag")
    info.vertex_source(glsl("tonemap_vert.glsl"))
    info.fragment_source(glsl("tonemap_frag.glsl"))
    return gpu.shader.create_from_info(info)


def background_shader():
    info = gpu.types.GPUShaderCreateInfo()
    info.vertex_in(0, "VEC2", "pos")
    info.push_constant("MAT4", "inv_view_proj")
    info.push_constant("VEC2", "size")
    info.push_constant("VEC4", "tint")
    info.sampler(0, "FLOAT_2D", "env")
    info.fragment_out(0, "VEC4", "frag")
    info.vertex_source(glsl("tonemap_vert.glsl"))
    info.fragment_source(glsl("background_frag.glsl"))
    return gpu.shader.create_from_info(info)
