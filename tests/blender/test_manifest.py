"""blender_manifest.toml says what the add-on is and does: [permissions] lists exactly the
capabilities the shipped code uses (a table of code patterns per permission, so a new one — the
farm's network access, say — is one row), no placeholder website, the platforms the zips are
built for, and the add-on writes on its own only under its user folder (blender/compat.py)."""
import os
import re
import tomllib

from conftest import ROOT

# Blender's permission names → code in vem_lights/ that needs them.
USES = {
    "files": r"\bopen\([^)]*[\"'][wax]b?[\"']|atomic_write\(|save_as_mainfile\(|np\.save",
    # sockets and HTTP clients, and network streams opened through OpenCV (gated by
    # bpy.app.online_access)
    "network": r"^\s*(import|from)\s+(socket|urllib|http\.client|requests|aiohttp|httpx|dask|distributed|websocket)\b"
               r"|\bbpy\.app\.online_access\b",
    "camera": r"\bVideoCapture\(",
    "clipboard": r"\bwindow_manager\.clipboard\b",
    "microphone": r"^\s*(import|from)\s+(sounddevice|pyaudio)\b",
}
# Writing outside a folder the user chose: the system temp folder or the home directory.
OWN_WRITES = r"\b(gettempdir|expanduser|mkdtemp|gettempprefix)\(|\bPath\.home\(|~/"


def manifest():
    with open(os.path.join(ROOT, "blender_manifest.toml"), "rb") as f:
        return tomllib.load(f)


def shipped_sources():
    for dirpath, dirnames, files in os.walk(os.path.join(ROOT, "vem_lights")):
        dirnames[:] = [d for d in dirnames if d != "__pycache__"]
        for name in files:
            if name.endswith(".py"):
                path = os.path.join(dirpath, name)
                with open(path, encoding="utf-8") as f:
                    yield os.path.relpath(path, ROOT), f.read()


def test_permissions_list_exactly_what_the_code_does():
    used = {}
    for rel, text in shipped_sources():
        for perm, pattern in USES.items():
            if re.search(pattern, text, re.M):
                used.setdefault(perm, []).append(rel)
    declared = manifest().get("permissions", {})
    assert set(declared) <= set(USES), f"permission without a code pattern here: {set(declared) - set(USES)}"
    assert set(declared) == set(used), {"declared, unused": sorted(set(declared) - set(used)),
                                        "used, undeclared": {p: used[p] for p in set(used) - set(declared)}}
    for perm, text in declared.items():
        assert text and len(text) <= 64 and not text.endswith("."), (perm, text)


def test_website_and_platforms():
    m = manifest()
    assert "example" not in m.get("website", "") and "invalid" not in m.get("website", "")
    assert m["platforms"] == ["windows-x64", "macos-arm64", "macos-x64", "linux-x64", "linux-arm64"]
    assert tuple(int(x) for x in m["blender_version_min"].split(".")) >= (4, 4, 0), \
        "the bake's layered actions need Blender 4.4+"


def test_addon_writes_on_its_own_only_under_its_user_folder():
    bad = [(rel, m.group(0)) for rel, text in shipped_sources()
           for m in re.finditer(OWN_WRITES, text)]
    assert not bad, bad
