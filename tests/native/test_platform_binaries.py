"""Every native binary the extension zips carry, parsed with LIEF: the object format and
architecture of its platform, exactly the C API of vem.h exported, and no dependency outside the
platform's C runtime (no Python at all: the ctypes binding loads it). Only linux-x64 can run here;
that one is also loaded and compared with the CPython extension. The extension module of the
development build is checked the same way (PyInit_vem_native only, no libpython)."""
import importlib.util
import os
import re
import subprocess
import sys
import zipfile

import lief
import pytest

from conftest import ROOT, run_py

sys.path.insert(0, os.path.join(ROOT, "scripts"))
import extension_wheels  # noqa: E402

EXPECT = {   # platform: (format, architectures LIEF names, allowed dependencies)
    "windows-x64": (lief.Binary.FORMATS.PE, {"AMD64"}, r"(?i)^(kernel32\.dll|api-ms-win-crt-[a-z]+-l1-1-0\.dll)$"),
    "macos-arm64": (lief.Binary.FORMATS.MACHO, {"ARM64"}, r"^/usr/lib/libSystem\.B\.dylib$"),
    "macos-x64": (lief.Binary.FORMATS.MACHO, {"X86_64"}, r"^/usr/lib/libSystem\.B\.dylib$"),
    "linux-x64": (lief.Binary.FORMATS.ELF, {"X86_64"}, r"^(libc\.so\.6|libm\.so\.6)$"),
    "linux-arm64": (lief.Binary.FORMATS.ELF, {"AARCH64"}, r"^(libc\.so\.6|libm\.so\.6)$"),
}
GLIBC_MAX = (2, 28)   # the wheels' manylinux_2_28 tag


def c_api():
    """The names vem.h exports (every VEM_API declaration)."""
    with open(os.path.join(ROOT, "native", "include", "vem.h"), encoding="utf-8") as f:
        text = f.read()
    return set(re.findall(r"^VEM_API\s[^(;]*?\b(vem_\w+)\s*\(", text, re.M))


@pytest.fixture(scope="module")
def wheels():
    paths = extension_wheels.native_wheels(os.path.join(ROOT, "build", "wheel-cache"))
    by_platform = {}
    for p in paths:
        tag = os.path.basename(p)[:-4].split("-")[-1]
        plat = next(k for k, v in extension_wheels.PLATFORMS.items() if v[3] == tag)
        by_platform[plat] = p
    assert sorted(by_platform) == sorted(EXPECT), paths
    return by_platform


def library(wheel, tmp_path):
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        lib = [n for n in names if n.startswith("vem_native/") and n.rsplit(".", 1)[-1] in ("dll", "dylib", "so")]
        assert len(lib) == 1, names
        assert {"vem_native/__init__.py", "vem_native/__init__.pyi"} <= set(names)
        z.extractall(tmp_path)
    return os.path.join(tmp_path, lib[0])


def exported(binary):
    if isinstance(binary, lief.PE.Binary):
        return {e.name for e in binary.get_export().entries}
    if isinstance(binary, lief.MachO.Binary):
        # The linker defines these two in every dylib (the image header, the DSO handle).
        linker = {"__mh_dylib_header", "___dso_handle"}
        return {s.name[1:] for s in binary.exported_symbols if s.name.startswith("_") and s.name not in linker}
    return {s.name for s in binary.exported_symbols}


def dependencies(binary):
    if isinstance(binary, lief.MachO.Binary):
        own = binary.get(lief.MachO.LoadCommand.TYPE.ID_DYLIB)
        return [l.name for l in binary.libraries if own is None or l.name != own.name]
    return list(binary.libraries)


@pytest.mark.parametrize("platform", sorted(EXPECT))
def test_binary_matches_its_platform(platform, wheels, tmp_path):
    fmt, arches, deps = EXPECT[platform]
    path = library(wheels[platform], tmp_path)
    b = lief.parse(path)
    assert b is not None and b.format == fmt, (platform, path)
    if isinstance(b, lief.PE.Binary):
        arch = b.header.machine.name
        assert b.header.has_characteristic(lief.PE.Header.CHARACTERISTICS.DLL)
    elif isinstance(b, lief.MachO.Binary):
        arch = b.header.cpu_type.name
        assert b.header.file_type == lief.MachO.Header.FILE_TYPE.DYLIB
        assert b.get(lief.MachO.LoadCommand.TYPE.ID_DYLIB).name.startswith("@loader_path/")
    else:
        arch = b.header.machine_type.name
        assert b.header.file_type == lief.ELF.Header.FILE_TYPE.DYN
        versions = {str(s.symbol_version.symbol_version_auxiliary.name)
                    for s in b.imported_symbols if s.has_version and s.symbol_version.has_auxiliary_version}
        glibc = [tuple(int(x) for x in v[6:].split(".")) for v in versions if v.startswith("GLIBC_")]
        assert glibc and max(glibc) <= GLIBC_MAX, sorted(versions)
    assert arch in arches, (platform, arch)
    api = c_api()
    assert len(api) >= 30
    assert exported(b) == api, (platform, sorted(exported(b) ^ api))
    bad = [d for d in dependencies(b) if not re.match(deps, d)]
    assert not bad, (platform, bad)


def test_linux_x64_loads_and_matches_the_extension(wheels, tmp_path):
    """The shipped linux-x64 wheel (ctypes binding + zig-built library) runs here and gives the
    same numbers as the CPython extension of the development build."""
    library(wheels["linux-x64"], tmp_path)
    code = (
        "import sys, numpy as np\n"
        f"sys.path.insert(0, {str(tmp_path)!r})\n"
        "import vem_native as shipped\n"
        "sys.path.pop(0); del sys.modules['vem_native']\n"
        "import importlib; ext = importlib.import_module('vem_native')\n"
        "assert shipped.__file__ != ext.__file__\n"
        "rng = np.random.default_rng(3); m = rng.uniform(0, 5, (16, 32, 3)).astype(np.float32)\n"
        "a, b = np.empty((16, 32)), np.empty((16, 32))\n"
        "ta = shipped.pixel_pdf(m, a, 0, False); tb = ext.pixel_pdf(m, b, 0, False)\n"
        "pts = rng.uniform(0, 1, (50, 2)); da, db = np.empty((50, 3)), np.empty((50, 3))\n"
        "for mod, d in ((shipped, da), (ext, db)):\n"
        "    s = mod.sampler_new(32, 16, 64); mod.sampler_build(s, m, 0, 0, False); mod.sampler_warp(s, pts, d, None)\n"
        "print('OK', shipped.version() == ext.version(), abs(ta[0] - tb[0]) / tb[0], float(np.abs(a - b).max()), float(np.abs(da - db).max()))\n")
    r = run_py(["-c", code])
    assert r.returncode == 0, r.stderr
    ok, same_version, total_rel, pdf_err, dir_err = r.stdout.split()[-5:]
    assert same_version == "True"
    assert float(total_rel) < 1e-12 and float(pdf_err) < 1e-12 and float(dir_err) < 1e-9


def test_development_extension_module():
    spec = importlib.util.find_spec("vem_native")
    b = lief.parse(spec.origin)
    assert b.format == lief.Binary.FORMATS.ELF and b.header.machine_type.name == "X86_64"
    assert exported(b) == {"PyInit_vem_native"}, "the C core stays hidden inside the module"
    assert all(re.match(r"^(libc\.so\.6|libm\.so\.6)$", d) for d in dependencies(b)), dependencies(b)
