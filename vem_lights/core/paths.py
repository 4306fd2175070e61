"""Where the project's data files live, in a checkout and inside the built extension."""
import importlib.util
import os

_PKG = os.path.dirname(os.path.abspath(__file__ + "/.."))


def presets_dir():
    """The presets folder: ``<extension>/presets`` when installed, ``<repo>/presets`` in a checkout."""
    for cand in (os.path.join(_PKG, "presets"), os.path.join(os.path.dirname(_PKG), "presets")):
        if os.path.isdir(cand):
            return cand
    raise FileNotFoundError(f"vem-lights presets folder not found next to {_PKG}")


def bundled_hdri_dir():
    """Folder of the eight 1024×512 HDRIs shipped in the bpy wheel, located without importing bpy."""
    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        raise FileNotFoundError("the bpy module is not installed, so its bundled HDRIs cannot be found")
    base = list(spec.submodule_search_locations)[0]
    for entry in sorted(os.listdir(base)):
        cand = os.path.join(base, entry, "datafiles", "studiolights", "world")
        if os.path.isdir(cand):
            return cand
    raise FileNotFoundError(f"no datafiles/studiolights/world folder under {base}")


BUNDLED_HDRI_NAMES = ("city", "courtyard", "forest", "interior", "night", "studio", "sunrise", "sunset")


def bundled_hdri(name):
    """Path of one bundled HDRI by name (city, courtyard, forest, interior, night, studio, sunrise, sunset)."""
    if name not in BUNDLED_HDRI_NAMES:
        raise ValueError(f"unknown bundled HDRI {name!r}; choose one of {', '.join(BUNDLED_HDRI_NAMES)}")
    return os.path.join(bundled_hdri_dir(), name + ".exr")
