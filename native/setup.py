"""Builds vem_native as one cp311-abi3 wheel (CPython stable ABI, Python >= 3.11)."""
import glob
import os

from setuptools import Extension, setup

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCES = sorted(glob.glob(os.path.join("src", "*.c"))) + sorted(glob.glob(os.path.join("python", "*.c")))

setup(
    name="vem_native",
    version="0.2.0",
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
