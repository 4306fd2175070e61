"""The wheels of the extension zips, for every platform Blender's extension platforms name and
every Python the supported Blender releases use; writes their list into the staged manifest.

  python scripts/extension_wheels.py STAGE_DIR CACHE_DIR

- vem_native: the C core cross-compiled with zig (the `ziglang` package) into a plain shared
  library per platform, wrapped with the ctypes binding (native/ctypes/vem_native) and the type
  stub into one `py3-none-<platform>` wheel each; rebuilt only when native/ changes.
- OpenEXR and OpenCV: the versions pinned in constraints.txt, downloaded as binary wheels for each
  platform and Python (3.11: Blender 4.5 and 5.0; 3.13: Blender 5.1 to 5.3).
"""
import base64
import hashlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NATIVE = os.path.join(ROOT, "native")

# Blender platform -> (zig target, CPU, library file name, wheel platform tag).
# x86-64-v2 (SSE4.2) is what Blender itself requires; glibc 2.28 is what Blender's Linux builds
# need too, so the library runs wherever Blender does. macOS 11 is Blender's minimum.
PLATFORMS = {
    "windows-x64": ("x86_64-windows-gnu", "x86_64_v2", "vem.dll", "win_amd64"),
    "macos-arm64": ("aarch64-macos.11.0", "apple_m1", "libvem.dylib", "macosx_11_0_arm64"),
    "macos-x64": ("x86_64-macos.11.0", "x86_64_v2", "libvem.dylib", "macosx_11_0_x86_64"),
    "linux-x64": ("x86_64-linux-gnu.2.28", "x86_64_v2", "libvem.so", "manylinux_2_28_x86_64"),
    "linux-arm64": ("aarch64-linux-gnu.2.28", "baseline", "libvem.so", "manylinux_2_28_aarch64"),
}
# pip --platform values per Blender platform: the newest tag first; pip accepts every older one
# of the same family (the OpenCV wheels need macOS 13).
PIP_PLATFORMS = {
    "windows-x64": ["win_amd64"],
    "macos-arm64": ["macosx_14_0_arm64"],
    "macos-x64": ["macosx_14_0_x86_64"],
    "linux-x64": ["manylinux_2_28_x86_64", "manylinux_2_17_x86_64", "manylinux2014_x86_64"],
    "linux-arm64": ["manylinux_2_28_aarch64", "manylinux_2_17_aarch64", "manylinux2014_aarch64"],
}
PYTHONS = ["3.11", "3.13"]
THIRD_PARTY = ["OpenEXR", "opencv-contrib-python-headless"]
# Render on Farm (vem_lights/farm): dask, distributed and everything they import, at the pins;
# pure-Python wheels except psutil, msgpack, PyYAML, MarkupSafe and tornado.
THIRD_PARTY += ["dask", "distributed", "click", "cloudpickle", "fsspec", "importlib_metadata", "Jinja2",
                "lazy-importer", "locket", "packaging", "partd", "sortedcontainers", "tblib", "toolz",
                "zict", "zipp", "psutil", "msgpack", "PyYAML", "MarkupSafe", "tornado"]
# -ffp-contract=off: clang would fuse a · b + c where the target has FMA (arm64, and nowhere
# else: the AVX2 kernels enable no FMA, vem_cpu.h), so every platform rounds as the references do.
CFLAGS = ["-std=c99", "-O3", "-Wall", "-Wextra", "-Werror", "-fno-strict-aliasing", "-ffp-contract=off",
          "-fvisibility=hidden", "-DVEM_BUILD_SHARED", "-Iinclude", "-shared"]


def native_version():
    with open(os.path.join(NATIVE, "include", "vem.h"), encoding="utf-8") as f:
        return re.search(r'#define VEM_VERSION_STRING "([^"]+)"', f.read()).group(1)


def sources_hash():
    h = hashlib.sha256()
    for sub in ("include", "src", "ctypes"):
        for dirpath, dirnames, files in sorted(os.walk(os.path.join(NATIVE, sub))):
            dirnames[:] = sorted(d for d in dirnames if d != "__pycache__")
            for name in sorted(files):
                if name.endswith((".c", ".h", ".py")):
                    path = os.path.join(dirpath, name)
                    h.update(os.path.relpath(path, NATIVE).encode() + b"\0")
                    with open(path, "rb") as f:
                        h.update(f.read())
    with open(os.path.join(NATIVE, "vem_native.pyi"), "rb") as f:
        h.update(f.read())
    h.update(repr(sorted(PLATFORMS.items())).encode() + " ".join(CFLAGS).encode())
    return h.hexdigest()[:16]


def compile_library(platform, out_path):
    """The core as one shared library for `platform`, built with zig's clang."""
    target, cpu, name, _ = PLATFORMS[platform]
    sources = sorted(os.path.join("src", n) for n in os.listdir(os.path.join(NATIVE, "src")) if n.endswith(".c"))
    with tempfile.TemporaryDirectory() as tmp:
        built = os.path.join(tmp, name)
        cmd = [sys.executable, "-m", "ziglang", "cc", "-target", target, "-mcpu=" + cpu, *CFLAGS,
               "-o", built, *sources]
        if "linux" in target:
            cmd.append("-lm")
        if "macos" in target:
            # Found next to the binding that loads it, wherever the wheel is installed.
            cmd.append("-Wl,-install_name,@loader_path/" + name)
        r = subprocess.run(cmd, cwd=NATIVE, capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"extension_wheels: zig cc for {platform} failed:\n{r.stderr}")
        shutil.copy2(built, out_path)   # only the library: no .pdb/.lib beside it


def _record_line(arcname, data):
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
    return f"{arcname},sha256={digest},{len(data)}"


def write_wheel(platform, library, dest_dir):
    """vem_native-<v>-py3-none-<tag>.whl: the ctypes binding, its stub and the library."""
    version, tag = native_version(), PLATFORMS[platform][3]
    dist = f"vem_native-{version}.dist-info"
    with open(os.path.join(NATIVE, "ctypes", "vem_native", "__init__.py"), "rb") as f:
        binding = f.read()
    with open(os.path.join(NATIVE, "vem_native.pyi"), "rb") as f:
        stub = f.read()
    with open(library, "rb") as f:
        lib = f.read()
    files = {
        "vem_native/__init__.py": binding,
        "vem_native/__init__.pyi": stub,
        "vem_native/py.typed": b"",
        "vem_native/" + PLATFORMS[platform][2]: lib,
        f"{dist}/METADATA": (f"Metadata-Version: 2.1\nName: vem_native\nVersion: {version}\n"
                             "Summary: Native core of vem-lights (ctypes binding)\n"
                             "Requires-Python: >=3.11\n").encode(),
        f"{dist}/WHEEL": (f"Wheel-Version: 1.0\nGenerator: vem-lights extension_wheels\n"
                          f"Root-Is-Purelib: false\nTag: py3-none-{tag}\n").encode(),
    }
    record = [_record_line(k, v) for k, v in files.items()] + [f"{dist}/RECORD,,"]
    files[f"{dist}/RECORD"] = ("\n".join(record) + "\n").encode()
    path = os.path.join(dest_dir, f"vem_native-{version}-py3-none-{tag}.whl")
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for arcname, data in files.items():
            info = zipfile.ZipInfo(arcname, date_time=(2020, 1, 1, 0, 0, 0))
            info.external_attr = 0o644 << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, data)
    return path


def native_wheels(cache):
    """One native wheel per platform, cached by the hash of the sources."""
    out = os.path.join(cache, "native-" + sources_hash())
    wheels = [os.path.join(out, n) for n in sorted(os.listdir(out))] if os.path.isdir(out) else []
    if len(wheels) == len(PLATFORMS):
        return wheels
    tmp = out + ".partial"
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    for platform in PLATFORMS:
        lib = os.path.join(tmp, platform + "-" + PLATFORMS[platform][2])
        compile_library(platform, lib)
        write_wheel(platform, lib, tmp)
        os.remove(lib)
    shutil.rmtree(out, ignore_errors=True)
    os.rename(tmp, out)
    return [os.path.join(out, n) for n in sorted(os.listdir(out))]


def pinned(name):
    with open(os.path.join(ROOT, "constraints.txt"), encoding="utf-8") as f:
        for line in f:
            if line.lower().startswith(name.lower() + "=="):
                return line.strip()
    sys.exit(f"extension_wheels: {name} is not pinned in constraints.txt")


def third_party_wheels(cache):
    """The pinned OpenEXR and OpenCV wheels for every platform and Python (downloaded once)."""
    reqs = [pinned(n) for n in THIRD_PARTY]
    out = os.path.join(cache, "third-party")
    stamp = os.path.join(out, ".stamp")
    key = repr((reqs, PIP_PLATFORMS, PYTHONS))
    if not (os.path.exists(stamp) and open(stamp, encoding="utf-8").read() == key):
        os.makedirs(out, exist_ok=True)
        for platform, tags in PIP_PLATFORMS.items():
            for py in PYTHONS:
                cmd = [sys.executable, "-m", "pip", "download", "-q", "--disable-pip-version-check",
                       "--no-deps", "--only-binary=:all:", "--python-version", py, "-d", out]
                for t in tags:
                    cmd += ["--platform", t]
                r = subprocess.run(cmd + reqs, capture_output=True, text=True)
                if r.returncode != 0:
                    sys.exit(f"extension_wheels: no wheel of {reqs} for {platform}, Python {py}:\n{r.stderr}")
        with open(stamp, "w", encoding="utf-8") as f:
            f.write(key)
    names = {r.split("==")[0].lower().replace("-", "_"): r.split("==")[1] for r in reqs}
    keep = []
    for n in sorted(os.listdir(out)):
        dist, _, rest = n.partition("-")
        if n.endswith(".whl") and names.get(dist.lower()) == rest.partition("-")[0]:
            keep.append(os.path.join(out, n))
    return keep


def write_manifest_wheels(stage, wheels):
    """Replace the staged manifest's `wheels = [...]` with the wheels staged."""
    path = os.path.join(stage, "blender_manifest.toml")
    with open(path, encoding="utf-8") as f:
        text = f.read()
    listing = "wheels = [\n" + "".join(f'  "./wheels/{os.path.basename(w)}",\n' for w in wheels) + "]"
    text, n = re.subn(r"(?ms)^wheels = \[.*?^\]", listing, text)
    if n != 1:
        sys.exit("extension_wheels: blender_manifest.toml needs one `wheels = [ ... ]` list")
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


def main(stage, cache):
    os.makedirs(os.path.join(stage, "wheels"), exist_ok=True)
    wheels = native_wheels(cache) + third_party_wheels(cache)
    for w in wheels:
        shutil.copy2(w, os.path.join(stage, "wheels", os.path.basename(w)))
    write_manifest_wheels(stage, sorted(wheels, key=os.path.basename))
    for w in wheels:
        print(os.path.basename(w))


if __name__ == "__main__":
    main(*sys.argv[1:3])
