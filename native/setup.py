"""Builds vem_native as one cp311-abi3 wheel (CPython stable ABI, Python >= 3.11)."""
import glob
import os
import re

from setuptools import Extension, setup

HERE = os.path.dirname(os.path.abspath(__file__))
# The package version is the library's (vem.h), the one vem_lights.core.native checks at load.
with open(os.path.join(HERE, "include", "vem.h"), encoding="utf-8") as _f:
    VERSION = re.search(r'#define VEM_VERSION_STRING "([^"]+)"', _f.read()).group(1)
SOURCES = sorted(glob.glob(os.path.join("src", "*.c"))) + sorted(glob.glob(os.path.join("python", "*.c")))

setup(
    name="vem_native",
    version=VERSION,
    description="Native core of vem-lights: environment-map sampling and temporal filtering.",
    ext_modules=[
        Extension(
            "vem_native",
            sources=SOURCES,
            include_dirs=["include", "python"],
            # VEM_STATIC: the core is linked into the module, its symbols stay hidden.
            define_macros=[("Py_LIMITED_API", "0x030B0000"), ("VEM_STATIC", "1")],
            py_limited_api=True,
            extra_compile_args=["-std=c99", "-O3", "-Wall", "-Wextra", "-Werror",
                                "-fno-strict-aliasing", "-ffp-contract=off", "-fvisibility=hidden"],
            libraries=["m"],
        )
    ],
    options={"bdist_wheel": {"py_limited_api": "cp311"}},
    python_requires=">=3.11",
)
